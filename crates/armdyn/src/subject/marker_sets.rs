//! Marker sets as data: one table per known lab marker set, each label with its role in the
//! isb-clusters model (a landmark, which names the segment it belongs to, and/or a tracking
//! marker of a segment) and its right and left spellings.
//!
//! The tables are TOML files under `crates/armdyn/marker_sets/`, compiled in with
//! `include_str!` and parsed with serde on first use: they are data a lab can read and extend
//! (the same schema is the subject file's `[marker_set]`, docs/subject.md), each entry says
//! where it comes from, and a new set is a new file, not new code. A test parses every table
//! and checks every role, so a broken table fails the build's tests rather than a user's run.
//!
//! The ISB/canonical spellings that are matched as word patterns (a side letter and a cluster
//! number taken off: `LateralEpicondyleR`, `ArmR2`) stay the rules of
//! [`super::init::SPELLINGS`]; these tables name whole labels.

use crate::kinematics::SegmentKind;
use crate::model::Side;
use crate::vocabulary::ConfigError;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::OnceLock;

/// The model's landmarks a table may name (without the side letter).
pub const LANDMARKS: [&str; 15] = [
    "IJ", "PX", "C7", "T8", "SC", "AC", "GH", "SHA", "SHP", "EL", "EM", "RS", "US", "MH2", "MH5",
];

/// The thorax's landmarks (no side).
pub const THORAX_LANDMARKS: [&str; 4] = ["IJ", "PX", "C7", "T8"];

/// A segment a tracking marker moves with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackedSegment {
    /// The thorax.
    Thorax,
    /// The clavicle.
    Clavicle,
    /// The upper arm.
    UpperArm,
    /// The forearm.
    Forearm,
    /// The hand.
    Hand,
}

impl TrackedSegment {
    /// The subject file's spelling (`upper_arm`).
    pub fn name(self) -> &'static str {
        match self {
            TrackedSegment::Thorax => "thorax",
            TrackedSegment::Clavicle => "clavicle",
            TrackedSegment::UpperArm => "upper_arm",
            TrackedSegment::Forearm => "forearm",
            TrackedSegment::Hand => "hand",
        }
    }

    /// The model's segment.
    pub fn kind(self) -> SegmentKind {
        match self {
            TrackedSegment::Thorax => SegmentKind::Thorax,
            TrackedSegment::Clavicle => SegmentKind::Clavicle,
            TrackedSegment::UpperArm => SegmentKind::UpperArm,
            TrackedSegment::Forearm => SegmentKind::Forearm,
            TrackedSegment::Hand => SegmentKind::Hand,
        }
    }
}

/// One label of a marker set and its roles.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerEntry {
    /// The label as the set spells it on the right arm (or the only spelling of a thorax
    /// marker).
    pub label: String,
    /// The left arm's spelling (arm markers only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub left: Option<String>,
    /// The model landmark it is, without the side letter (`IJ`, `GH`, `EL`, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub landmark: Option<String>,
    /// The segment it tracks as a cluster marker (`thorax`, `clavicle`, `upper_arm`,
    /// `forearm`, `hand`); with `landmark` too, one marker plays both parts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracking: Option<TrackedSegment>,
    /// The marker is a neighbour used in the landmark's place (said in a note).
    #[serde(default)]
    pub stands_in: bool,
    /// What the set's documentation says of it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// A marker set: a name and its labels (a built-in table, or the subject file's
/// `[marker_set]`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerSet {
    /// Short name (`rancho`); a subject file's table defaults to `subject file`.
    #[serde(default = "default_name")]
    pub name: String,
    /// Title for messages.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub title: Option<String>,
    /// The labels.
    #[serde(default, rename = "marker")]
    pub markers: Vec<MarkerEntry>,
}

fn default_name() -> String {
    "subject file".into()
}

/// A role a label plays, as a lookup finds it.
#[derive(Debug, Clone, PartialEq)]
pub struct Role {
    /// The landmark (canonical, without the side letter), if a landmark.
    pub landmark: Option<&'static str>,
    /// The tracked segment, if a tracking marker.
    pub tracking: Option<SegmentKind>,
    /// The side the label names (`None`: a thorax marker).
    pub side: Option<Side>,
    /// A neighbour used in the landmark's place.
    pub stands_in: bool,
    /// The set it comes from.
    pub set: String,
    /// The set's note.
    pub note: Option<String>,
}

impl MarkerSet {
    /// Checks the table: every landmark is one of the model's ([`LANDMARKS`]), every entry
    /// has a role, thorax markers have no left spelling, and no label is listed twice.
    pub fn validate(&self, file: &Path, key: &str) -> Result<(), ConfigError> {
        let mut seen = std::collections::BTreeSet::new();
        for (k, m) in self.markers.iter().enumerate() {
            let at = format!("{key}.marker[{k}]");
            if let Some(l) = &m.landmark
                && !LANDMARKS.contains(&l.as_str())
            {
                let hint = crate::subject::closest_name(l, LANDMARKS)
                    .map_or(String::new(), |c| format!(" (did you mean '{c}'?)"));
                return Err(ConfigError::new(
                    file,
                    format!("{at}.landmark"),
                    format!(
                        "'{l}' is not a landmark of the model{hint}; the landmarks are {}",
                        LANDMARKS.join(", ")
                    ),
                ));
            }
            if m.landmark.is_none() && m.tracking.is_none() {
                return Err(ConfigError::new(
                    file,
                    at,
                    format!(
                        "'{}' has no role: give landmark = \"…\", tracking = \"…\" or both",
                        m.label
                    ),
                ));
            }
            let thorax = m
                .landmark
                .as_deref()
                .is_some_and(|l| THORAX_LANDMARKS.contains(&l))
                || m.tracking == Some(TrackedSegment::Thorax);
            if thorax && m.left.is_some() {
                return Err(ConfigError::new(
                    file,
                    format!("{at}.left"),
                    format!(
                        "'{}' is a thorax marker: the thorax has no left and right spellings",
                        m.label
                    ),
                ));
            }
            if thorax
                && let (Some(l), Some(t)) = (&m.landmark, m.tracking)
                && t != TrackedSegment::Thorax
            {
                return Err(ConfigError::new(
                    file,
                    format!("{at}.tracking"),
                    format!(
                        "'{}' is the thorax landmark {l}: it cannot track the {}",
                        m.label,
                        t.kind().name()
                    ),
                ));
            }
            for l in std::iter::once(&m.label).chain(m.left.as_ref()) {
                if !seen.insert(key_of(l)) {
                    return Err(ConfigError::new(
                        file,
                        format!("{at}.label"),
                        format!(
                            "'{l}' is listed twice: one label has one entry (give both roles in it)"
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The `marker` key's value as the subject file writes it: an array of inline tables, one
    /// per line.
    pub fn inline_markers(&self) -> toml_edit::Value {
        let mut rows = toml_edit::Array::new();
        for m in &self.markers {
            let mut row = toml_edit::InlineTable::new();
            row.insert("label", m.label.as_str().into());
            if let Some(l) = &m.left {
                row.insert("left", l.as_str().into());
            }
            if let Some(l) = &m.landmark {
                row.insert("landmark", l.as_str().into());
            }
            if m.stands_in {
                row.insert("stands_in", true.into());
            }
            if let Some(t) = m.tracking {
                row.insert("tracking", t.name().into());
            }
            if let Some(n) = &m.note {
                row.insert("note", n.as_str().into());
            }
            let mut row = toml_edit::Value::InlineTable(row);
            row.decor_mut().set_prefix("\n  ");
            rows.push_formatted(row);
        }
        rows.set_trailing_comma(true);
        rows.set_trailing(if rows.is_empty() { "\n\n" } else { "\n" });
        toml_edit::Value::Array(rows)
    }

    /// The roles of `label` in this set (matched case-insensitively, a Vicon subject prefix
    /// removed; punctuation counts: Lyon's wheelchair marker `R.FRM` is not Plug-in Gait's
    /// forearm marker `RFRM`).
    pub fn roles(&self, label: &str) -> Option<Role> {
        let k = key_of(super::init::strip_prefix(label));
        self.markers.iter().find_map(|m| {
            let thorax = m
                .landmark
                .as_deref()
                .is_some_and(|l| THORAX_LANDMARKS.contains(&l))
                || m.tracking == Some(TrackedSegment::Thorax);
            let side = if key_of(&m.label) == k {
                if thorax { None } else { Some(Side::Right) }
            } else if m.left.as_deref().is_some_and(|l| key_of(l) == k) {
                Some(Side::Left)
            } else {
                return None;
            };
            Some(Role {
                landmark: m
                    .landmark
                    .as_deref()
                    .and_then(|l| LANDMARKS.iter().find(|x| **x == l).copied()),
                tracking: m.tracking.map(TrackedSegment::kind),
                side,
                stands_in: m.stands_in,
                set: self.name.clone(),
                note: m.note.clone(),
            })
        })
    }
}

/// A label's key: lowercase, without surrounding white space.
fn key_of(label: &str) -> String {
    label.trim().to_lowercase()
}

/// Reads the `[marker_set]` table of a TOML file (a subject file, or a file holding that
/// table alone) and checks it.
pub fn read_table(file: &Path) -> Result<MarkerSet, ConfigError> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| ConfigError::new(file, "(file)", format!("cannot read it: {e}")))?;
    let mut table: toml::Table =
        toml::from_str(&text).map_err(|e| ConfigError::from_toml(file, &e))?;
    let Some(value) = table.remove("marker_set") else {
        return Err(ConfigError::new(
            file,
            "marker_set",
            "the file has no [marker_set] table ([[marker_set.marker]] entries with label, left, landmark, tracking)",
        ));
    };
    let set: MarkerSet = value
        .try_into()
        .map_err(|e: toml::de::Error| ConfigError::new(file, "marker_set", e.message()))?;
    set.validate(file, "marker_set")?;
    Ok(set)
}

/// The built-in tables' sources, in the order they are searched.
const SOURCES: [(&str, &str); 7] = [
    ("lyon.toml", include_str!("../../marker_sets/lyon.toml")),
    ("rancho.toml", include_str!("../../marker_sets/rancho.toml")),
    (
        "rajagopal.toml",
        include_str!("../../marker_sets/rajagopal.toml"),
    ),
    ("arm26.toml", include_str!("../../marker_sets/arm26.toml")),
    (
        "opencap.toml",
        include_str!("../../marker_sets/opencap.toml"),
    ),
    (
        "visual3d.toml",
        include_str!("../../marker_sets/visual3d.toml"),
    ),
    (
        "plug-in-gait.toml",
        include_str!("../../marker_sets/plug-in-gait.toml"),
    ),
];

/// The built-in marker sets (parsed once; a table that does not parse is a bug the tests
/// catch, so it panics with its file and error).
pub fn builtin() -> &'static [MarkerSet] {
    static SETS: OnceLock<Vec<MarkerSet>> = OnceLock::new();
    SETS.get_or_init(|| {
        SOURCES
            .iter()
            .map(|(file, text)| {
                let set: MarkerSet =
                    toml::from_str(text).unwrap_or_else(|e| panic!("marker_sets/{file}: {e}"));
                set.validate(Path::new(file), "marker_set")
                    .unwrap_or_else(|e| panic!("{e}"));
                set
            })
            .collect()
    })
}

/// The roles of `label` in the first built-in set that lists it.
pub fn builtin_roles(label: &str) -> Option<Role> {
    builtin().iter().find_map(|s| s.roles(label))
}

/// The sets that list `label`, and the canonical marker it is in them (for did-you-mean
/// messages: `RLEL` → `REL` in rajagopal).
pub fn canonical_of(label: &str) -> Option<(String, String)> {
    let r = builtin_roles(label)?;
    let letter = r
        .side
        .map_or("", crate::kinematics::calibration::side_letter);
    let name = match (r.landmark, r.tracking) {
        (Some(l), _) => format!("{letter}{l}"),
        (None, Some(k)) => format!("{letter}{}1", k.cluster_prefix()),
        (None, None) => return None,
    };
    Some((name, r.set))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_table_parses_and_names_the_labs_markers() {
        let sets = builtin();
        assert_eq!(sets.len(), SOURCES.len());
        let landmark = |l: &str| builtin_roles(l).and_then(|r| r.landmark.map(|x| (x, r.side)));
        let right = Some(Side::Right);
        let left = Some(Side::Left);
        for (label, want) in [
            ("R.Epi.Lat", ("EL", right)),
            ("L.Epi.Med", ("EM", left)),
            ("R.Wrist.Rad", ("RS", right)),
            ("R.Wrist.Ulna", ("US", right)),
            ("R.D2M1", ("MH2", right)),
            ("R.D5M1", ("MH5", right)),
            ("R.Acromion", ("AC", right)),
            ("RLEL", ("EL", right)),
            ("RMEL", ("EM", right)),
            ("RFAradius", ("RS", right)),
            ("RFAulna", ("US", right)),
            ("RSJC", ("GH", right)),
            ("r_acromion", ("AC", right)),
            ("r_humerus_epicondyle", ("EL", right)),
            ("r_radius_styloid", ("RS", right)),
            ("RLEP", ("EL", right)),
            ("RMEP", ("EM", right)),
            ("RRSP", ("RS", right)),
            ("RUSP", ("US", right)),
            ("RM3", ("MH2", right)),
            ("RTB", ("GH", right)),
            ("MAN", ("IJ", None)),
            ("XIP", ("PX", None)),
            ("r_lelbow_study", ("EL", right)),
            ("r_melbow_study", ("EM", right)),
            ("r_lwrist_study", ("RS", right)),
            ("r_mwrist_study", ("US", right)),
            ("r_shoulder_study", ("AC", right)),
            ("C7_study", ("C7", None)),
            ("RELB", ("EL", right)),
            ("RMELB", ("EM", right)),
            ("RWRA", ("RS", right)),
            ("RWRB", ("US", right)),
            ("RFIN", ("MH2", right)),
            ("STRN", ("PX", None)),
            ("T10", ("T8", None)),
            ("CLAV", ("IJ", None)),
            ("C7", ("C7", None)),
        ] {
            assert_eq!(landmark(label), Some(want), "{label}");
        }
        let tracking = |l: &str| builtin_roles(l).and_then(|r| r.tracking);
        assert_eq!(tracking("RUA"), Some(SegmentKind::UpperArm));
        assert_eq!(tracking("RULN"), Some(SegmentKind::Forearm));
        assert_eq!(tracking("RFAsuperior"), Some(SegmentKind::Forearm));
        assert_eq!(tracking("RUPA"), Some(SegmentKind::UpperArm));
        assert_eq!(tracking("RFRM"), Some(SegmentKind::Forearm));
        // One label in two roles: Rancho's RTB.
        let rtb = builtin_roles("Subject:RTB").unwrap();
        assert_eq!(
            (rtb.landmark, rtb.tracking, rtb.stands_in),
            (Some("GH"), Some(SegmentKind::UpperArm), true)
        );
        // The Lyon forearm marker that its name would misplace is in no table, and Lyon's
        // wheelchair marker R.FRM is not Plug-in Gait's forearm marker RFRM.
        assert_eq!(builtin_roles("R.Arm"), None);
        assert_eq!(builtin_roles("R.FRM"), None);
        assert!(builtin_roles("r.epi.lat").is_some());
        assert_eq!(
            canonical_of("RLEL"),
            Some(("REL".into(), "rajagopal".into()))
        );
        assert_eq!(
            canonical_of("RUPA"),
            Some(("RUA1".into(), "visual3d".into()))
        );
    }

    #[test]
    fn a_table_is_checked() {
        let parse = |t: &str| {
            let s: MarkerSet = toml::from_str(t).unwrap();
            s.validate(Path::new("s.toml"), "marker_set")
        };
        assert!(parse("[[marker]]\nlabel = \"A\"\nleft = \"B\"\nlandmark = \"EL\"\ntracking = \"upper_arm\"\n").is_ok());
        let e = parse("[[marker]]\nlabel = \"A\"\nlandmark = \"ELL\"\n").unwrap_err();
        assert!(
            e.to_string().contains("'ELL' is not a landmark")
                && e.to_string().contains("did you mean 'EL'"),
            "{e}"
        );
        let e = parse("[[marker]]\nlabel = \"A\"\n").unwrap_err();
        assert!(e.to_string().contains("'A' has no role"), "{e}");
        let e = parse("[[marker]]\nlabel = \"A\"\nleft = \"B\"\nlandmark = \"IJ\"\n").unwrap_err();
        assert!(e.to_string().contains("marker_set.marker[0].left"), "{e}");
        let e = parse("[[marker]]\nlabel = \"A\"\nlandmark = \"PX\"\ntracking = \"hand\"\n")
            .unwrap_err();
        assert!(e.to_string().contains("cannot track the hand"), "{e}");
        let e = parse("[[marker]]\nlabel = \"A\"\nlandmark = \"EL\"\n[[marker]]\nlabel = \"a\"\ntracking = \"hand\"\n").unwrap_err();
        assert!(e.to_string().contains("listed twice"), "{e}");
        assert!(
            toml::from_str::<MarkerSet>("[[marker]]\nlabel = \"A\"\ntracking = \"leg\"\n").is_err()
        );
        // As the subject file writes it, it reads back the same.
        let set: MarkerSet = toml::from_str(include_str!("../../marker_sets/rancho.toml")).unwrap();
        let text = format!("name = \"rancho\"\nmarker = {}\n", set.inline_markers());
        let back: MarkerSet = toml::from_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(back.markers, set.markers);
    }
}

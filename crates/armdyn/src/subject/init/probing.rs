//! `armdyn init --probing TRIAL…`: the `[probing]` table proposed from probing trials.
//!
//! - **The probe**: the named probe of [`PRESETS`] whose markers every probing trial holds
//!   (at least 3 of them seen) and whose geometry fits them (median RMS residual of the rigid
//!   fit below [`PROBE_FIT_ERROR_MM`], the limit `analyze` refuses above). None fitting is an
//!   error that lists, per probe, what is missing.
//! - **The landmark of each trial comes from its file name**: the words of its stem
//!   (`kinematics_racing_probing_medial_epicondyle_R` → medial, epicondyle, R) are matched, one
//!   to three words at a time, with the spellings `init` recognises in marker labels
//!   ([`super::SPELLINGS`]: `medial epicondyle` → `EM`, `RS`, `acromion` → `GH`, …), and the
//!   words `R`/`L`/`right`/`left` give the side.
//! - **The probed point's position checks the name** (it never chooses the landmark):
//!   - *side*: in the probing trial, the tip lies nearer the named side's arm clusters than
//!     the other side's (by a factor [`SIDE_RATIO`]); a name without a side takes the side the
//!     position gives;
//!   - *level*: in the probing trial, the tip's distances to the centres of that side's
//!     upper-arm cluster (U) and forearm cluster (F), against their distance U–F, place it at
//!     the shoulder (beyond U: farther from F than U is, and nearer U than F), at the elbow
//!     (nearer both than they are to each other) or distal of the elbow (beyond F). These
//!     relations hold whatever the elbow's flexion up to about 120° for clusters near the
//!     segments' middles (law of cosines); a position that fits none of them checks nothing.
//!     The landmark named must be at that level (GH, SHA, SHP, AC: shoulder; EL, EM: elbow;
//!     RS, US, MH2, MH5: distal). Landmarks of one level (the two
//!     styloids, the epicondyle and the olecranon) cannot be told apart by position: for them
//!     the name decides alone.
//!
//! A trial whose name names no landmark of the model or several, whose position contradicts
//! its name, or that is a second trial of one landmark, is left out and listed with why (an
//! `unused-input` warning, and a comment in the file): it is never guessed. What `analyze`
//! then says of the probed landmarks (tip motion, fits) is `init`'s check of the file.

use super::{InitError, Proposal, Rank, Target, recognise};
use crate::analyze::probing::{PROBE_FIT_ERROR_MM, ProbingConfig, landmark_segment};
use crate::kinematics::SegmentKind;
use crate::kinematics::calibration::side_letter;
use crate::kinematics::cluster::fit_rigid;
use crate::kinematics::markers::MarkerData;
use crate::kinematics::probe::{PRESETS, ProbeGeometry};
use crate::model::Side;
use crate::warning::{Warning, WarningKind};
use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The tip must be this many times nearer one side's arm clusters than the other side's for
/// its position to tell the side (the arms of a seated or standing subject are 0.3–0.5 m
/// apart; the racing set's tips are 3–5 times nearer their own arm).
pub const SIDE_RATIO: f64 = 1.5;

/// Words of landmarks that are not in the model, and what they are.
const NOT_IN_MODEL: &[(&str, &str)] = &[
    ("olecranon", "the olecranon"),
    ("olecrane", "the olecranon"),
    ("coracoid", "the coracoid process"),
];

/// Where an arm landmark lies along the arm: 0 the shoulder, 1 the elbow, 2 distal of it
/// (wrist, hand).
fn level(landmark: &str) -> Option<usize> {
    match landmark {
        "GH" | "SHA" | "SHP" | "AC" => Some(0),
        "EL" | "EM" => Some(1),
        "RS" | "US" | "MH2" | "MH5" => Some(2),
        _ => None,
    }
}

const LEVEL_NAMES: [&str; 3] = [
    "at the shoulder",
    "at the elbow",
    "distal of the elbow (wrist or hand)",
];

/// A probing trial assigned to a landmark.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbedEntry {
    /// The landmark's canonical name (`RGH`, `REM`).
    pub canonical: String,
    /// The trial as the user gave it.
    pub trial: PathBuf,
    /// The path written in the subject file (relative to it, or absolute).
    pub written: String,
    /// How it was assigned, for the file's comment.
    pub note: String,
}

/// A probing trial that is not used, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct LeftOut {
    /// The trial as the user gave it.
    pub trial: PathBuf,
    /// Why it is not used.
    pub why: String,
}

/// What `init` makes of the probing trials.
#[derive(Debug, Clone)]
pub(super) struct Plan {
    /// The named probe.
    pub probe: &'static str,
    /// Its markers' labels (the static trial may hold them too, empty).
    pub probe_labels: Vec<String>,
    /// The assigned trials, by canonical name.
    pub assigned: BTreeMap<String, ProbedEntry>,
    /// The trials left out.
    pub left_out: Vec<LeftOut>,
    /// How the probe and the landmarks were decided.
    pub notes: Vec<String>,
}

impl Plan {
    /// The `[probing]` table of the plan.
    pub fn config(&self) -> ProbingConfig {
        let mut c = ProbingConfig::named(self.probe);
        c.landmarks = self
            .assigned
            .iter()
            .map(|(k, e)| (k.clone(), e.written.clone()))
            .collect();
        c
    }

    /// The trials left out, with why, in one sentence.
    pub fn left_out_text(&self) -> String {
        format!(
            "probing trials not used: {}",
            self.left_out
                .iter()
                .map(|l| format!("{} ({})", l.trial.display(), l.why))
                .collect::<Vec<_>>()
                .join("; ")
        )
    }

    /// Its notes and its left-out trials (as `unused-input` warnings) into the proposal.
    pub fn report(&self, p: &mut Proposal) {
        p.notes.extend(self.notes.iter().cloned());
        for l in &self.left_out {
            p.warnings.push(
                Warning::new(
                    WarningKind::UnusedInput,
                    format!("probing trial {} is not used: {}", l.trial.display(), l.why),
                )
                .file(&l.trial),
            );
        }
    }
}

/// One probing trial as read: its markers and the probe's tip in the lab, per frame (NaN where
/// the probe is not fitted).
struct Trial {
    path: PathBuf,
    data: MarkerData,
}

fn finite(p: &Vector3<f64>) -> bool {
    p.iter().all(|c| c.is_finite())
}

/// The median of the finite values.
fn median(mut v: Vec<f64>) -> Option<f64> {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// The index of the probe marker `label` in `data` (its Vicon subject prefix removed).
fn find_label(data: &MarkerData, label: &str) -> Option<usize> {
    data.labels
        .iter()
        .position(|l| super::strip_prefix(l) == label)
}

/// The probe's tip (lab, m) in each frame of `data`, with the fit's RMS residual (m): NaN
/// where fewer than 3 of its markers are seen.
fn tips(probe: &ProbeGeometry, data: &MarkerData) -> Vec<(Vector3<f64>, f64)> {
    let idx: Vec<Option<usize>> = probe.labels.iter().map(|l| find_label(data, l)).collect();
    let nan = (Vector3::repeat(f64::NAN), f64::NAN);
    (0..data.frame_count())
        .map(|k| {
            let (mut r, mut o) = (Vec::new(), Vec::new());
            for (p, i) in probe.points.iter().zip(&idx) {
                if let Some(x) = i.map(|i| data.positions[i][k]).filter(finite) {
                    r.push(*p);
                    o.push(x);
                }
            }
            fit_rigid(&r, &o).map_or(nan, |f| (f.translation, f.rms_m))
        })
        .collect()
}

/// The named probe that fits every trial, or why none does.
fn recognise_probe(trials: &[Trial]) -> Result<(&'static str, ProbeGeometry, f64), String> {
    let mut why = Vec::new();
    'probe: for (name, _) in PRESETS {
        let Some(g) = ProbeGeometry::preset(name) else {
            continue;
        };
        let mut worst: f64 = 0.0;
        for t in trials {
            let seen: Vec<&str> = g
                .labels
                .iter()
                .filter(|l| {
                    find_label(&t.data, l).is_some_and(|i| t.data.positions[i].iter().any(finite))
                })
                .map(String::as_str)
                .collect();
            if seen.len() < 3 {
                let missing: Vec<&str> = g
                    .labels
                    .iter()
                    .map(String::as_str)
                    .filter(|l| !seen.contains(l))
                    .collect();
                why.push(format!(
                    "{name} ({}): {} holds {} of its markers (not seen: {}; 3 are needed)",
                    g.labels.join(", "),
                    t.path.display(),
                    seen.len(),
                    missing.join(", ")
                ));
                continue 'probe;
            }
            let rms = median(tips(&g, &t.data).iter().map(|x| x.1).collect())
                .unwrap_or(f64::INFINITY)
                * 1000.0;
            if rms > PROBE_FIT_ERROR_MM {
                why.push(format!(
                    "{name}: its markers are in {} but do not fit its geometry (median RMS residual {rms:.1} mm, limit {PROBE_FIT_ERROR_MM} mm)",
                    t.path.display()
                ));
                continue 'probe;
            }
            worst = worst.max(rms);
        }
        return Ok((name, g, worst));
    }
    Err(why.join("; "))
}

/// The words of a file stem: split at every non-alphanumeric character and where a lowercase
/// letter is followed by a capital (`MedialEpicondyleR` → Medial, Epicondyle, R).
fn words(stem: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut prev_lower = false;
    for c in stem.chars() {
        if !c.is_ascii_alphanumeric() {
            if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            prev_lower = false;
            continue;
        }
        if c.is_ascii_uppercase() && prev_lower && !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
        prev_lower = c.is_ascii_lowercase() || c.is_ascii_digit();
        cur.push(c.to_ascii_lowercase());
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// What a trial's file name says: the landmark (without its side), the spelling's rank, the
/// side if the name gives one, and the words that named it.
#[derive(Debug, Clone, PartialEq)]
struct Named {
    landmark: &'static str,
    rank: Rank,
    side: Option<Side>,
    words: String,
}

/// The landmark a probing trial's file name names, or why it names none (or several).
fn landmark_from_name(path: &Path) -> Result<Named, String> {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let w = words(&stem);
    let mut used = vec![false; w.len()];
    let mut found: Vec<Named> = Vec::new();
    let mut other: Vec<&str> = Vec::new();
    for len in (1..=3).rev() {
        for start in 0..w.len().saturating_sub(len - 1) {
            if used[start..start + len].iter().any(|u| *u) {
                continue;
            }
            let joined: String = w[start..start + len].concat();
            if let Some((_, what)) = NOT_IN_MODEL.iter().find(|(k, _)| *k == joined) {
                other.push(what);
                used[start..start + len].fill(true);
                continue;
            }
            let Some((t, side, rank)) = recognise(&joined) else {
                continue;
            };
            let landmark = match t {
                Target::Arm(n) | Target::Thorax(n) => n,
                Target::Cluster(_) => continue,
            };
            used[start..start + len].fill(true);
            found.push(Named {
                landmark,
                rank,
                side,
                words: w[start..start + len].join(" "),
            });
        }
    }
    let mut sides: Vec<Side> = w
        .iter()
        .zip(&used)
        .filter(|(_, u)| !**u)
        .filter_map(|(x, _)| match x.as_str() {
            "r" | "right" => Some(Side::Right),
            "l" | "left" => Some(Side::Left),
            _ => None,
        })
        .chain(found.iter().filter_map(|f| f.side))
        .collect();
    sides.sort_by_key(|s| side_letter(*s));
    sides.dedup();
    found.dedup_by(|a, b| a.landmark == b.landmark);
    let list = |v: &[Named]| {
        v.iter()
            .map(|n| format!("'{}' ({})", n.words, n.landmark))
            .collect::<Vec<_>>()
            .join(", ")
    };
    match (found.as_slice(), sides.as_slice()) {
        ([], _) if !other.is_empty() => Err(format!(
            "its name '{stem}' names {}, which is not a landmark of the model (conventions §2)",
            other.join(", ")
        )),
        ([], _) => Err(format!(
            "its name '{stem}' names no landmark of the model (GH, SHA, SHP, AC, SC, EL, EM, RS, US, MH2, MH5, IJ, PX, C7, T8, or their spellings: acromion, medial epicondyle, radial styloid, …): rename the file, or write its [probing.landmarks] line by hand"
        )),
        ([one], []) => Ok(Named {
            side: None,
            ..one.clone()
        }),
        ([one], [side]) => Ok(Named {
            side: Some(*side),
            ..one.clone()
        }),
        ([_], _) => Err(format!("its name '{stem}' gives both sides (r and l)")),
        (many, _) => Err(format!(
            "its name '{stem}' names several landmarks: {}",
            list(many)
        )),
    }
}

/// The centres (lab, m, mean over the trial) of the arm cluster markers the labels of `data`
/// name with a side, per side and segment.
fn arm_cluster_centres(data: &MarkerData) -> Vec<(Side, SegmentKind, Vector3<f64>)> {
    let mut acc: Vec<(Side, SegmentKind, Vec<Vector3<f64>>)> = Vec::new();
    for (i, l) in data.labels.iter().enumerate() {
        if let Some((Target::Cluster(kind), Some(side), _)) = recognise(l)
            && kind != SegmentKind::Thorax
            && let Some(m) = data.mean(i)
        {
            match acc.iter_mut().find(|(s, k, _)| *s == side && *k == kind) {
                Some((_, _, v)) => v.push(m),
                None => acc.push((side, kind, vec![m])),
            }
        }
    }
    acc.into_iter()
        .map(|(s, k, v)| (s, k, v.iter().sum::<Vector3<f64>>() / v.len() as f64))
        .collect()
}

fn other(side: Side) -> Side {
    match side {
        Side::Right => Side::Left,
        Side::Left => Side::Right,
    }
}

/// The side the tip's position gives, with the distances for the note; `None` when only one
/// side has clusters or the distances do not differ enough.
fn side_by_position(trial: &Trial, probe: &ProbeGeometry) -> Option<(Side, String)> {
    let tip = {
        let t = tips(probe, &trial.data);
        let axis = |a: usize| median(t.iter().map(|x| x.0[a]).collect());
        Vector3::new(axis(0)?, axis(1)?, axis(2)?)
    };
    let centres = arm_cluster_centres(&trial.data);
    let nearest = |side: Side| {
        centres
            .iter()
            .filter(|(s, _, _)| *s == side)
            .map(|(_, k, c)| (*k, (c - tip).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    };
    let (r, l) = (nearest(Side::Right)?, nearest(Side::Left)?);
    let (side, own, far) = if r.1 < l.1 {
        (Side::Right, r, l)
    } else {
        (Side::Left, l, r)
    };
    (far.1 > SIDE_RATIO * own.1).then(|| {
        (
            side,
            format!(
                "its tip lies {:.0} mm from the {side} {} cluster, {:.0} mm from the {} {} cluster",
                own.1 * 1000.0,
                own.0.name(),
                far.1 * 1000.0,
                other(side),
                far.0.name()
            ),
        )
    })
}

/// The level the tip's position gives in its own trial (0 shoulder, 1 elbow, 2 distal), with
/// the distances for the messages; `None` when the side's upper-arm or forearm cluster is not
/// in the trial, or the position fits no level.
fn level_by_position(trial: &Trial, probe: &ProbeGeometry, side: Side) -> Option<(usize, String)> {
    let tip = tips(probe, &trial.data);
    let centre = |kind: SegmentKind| -> Option<Vec<Vector3<f64>>> {
        let idx: Vec<usize> = (0..trial.data.labels.len())
            .filter(|i| {
                recognise(&trial.data.labels[*i]) == Some((Target::Cluster(kind), Some(side), 0))
            })
            .collect();
        (!idx.is_empty()).then(|| {
            (0..trial.data.frame_count())
                .map(|k| {
                    idx.iter()
                        .map(|i| trial.data.positions[*i][k])
                        .sum::<Vector3<f64>>()
                        / idx.len() as f64
                })
                .collect()
        })
    };
    let (u, f) = (
        centre(SegmentKind::UpperArm)?,
        centre(SegmentKind::Forearm)?,
    );
    let d = |a: &[Vector3<f64>], b: &[Vector3<f64>]| {
        median(a.iter().zip(b).map(|(x, y)| (x - y).norm()).collect())
    };
    let t: Vec<Vector3<f64>> = tip.iter().map(|x| x.0).collect();
    let (tu, tf, uf) = (d(&t, &u)?, d(&t, &f)?, d(&u, &f)?);
    let lv = if tf > uf && tu < tf {
        0
    } else if tu < uf && tf < uf {
        1
    } else if tu > uf && tf < tu {
        2
    } else {
        return None;
    };
    Some((
        lv,
        format!(
            "its tip lies {:.0} mm from the {side} upper-arm cluster's centre and {:.0} mm from the forearm cluster's, which are {:.0} mm apart: {}",
            tu * 1000.0,
            tf * 1000.0,
            uf * 1000.0,
            LEVEL_NAMES[lv]
        ),
    ))
}

/// The path of `trial` as the subject file at `subject_path` will read it: as given when the
/// subject file is in the current folder (or the path is absolute), else absolute.
fn written_path(trial: &Path, subject_path: &Path) -> Result<String, String> {
    let here = subject_path
        .parent()
        .is_none_or(|d| d.as_os_str().is_empty() || d == Path::new("."));
    let p = if here || trial.is_absolute() {
        trial.to_path_buf()
    } else {
        std::path::absolute(trial).map_err(|e| format!("cannot make its path absolute: {e}"))?
    };
    p.to_str()
        .map(str::to_string)
        .ok_or_else(|| "its path is not UTF-8, which a TOML file cannot hold".to_string())
}

/// Reads the probing trials, recognises the probe and assigns each trial to a landmark by its
/// name, checked by the side its position gives (see the module's documentation).
pub(super) fn plan(
    paths: &[PathBuf],
    units: Option<&str>,
    subject_path: &Path,
) -> Result<Plan, InitError> {
    let mut trials = Vec::with_capacity(paths.len());
    for p in paths {
        trials.push(Trial {
            path: p.clone(),
            data: MarkerData::read(p, units)?,
        });
    }
    let (probe, geometry, worst) =
        recognise_probe(&trials).map_err(|why| InitError::Probing {
            file: paths[0].clone(),
            message: format!(
                "no known probe fits the probing trials: {why}; give the probe's geometry by hand in [probing.probe_markers] (metres, the tip at the origin) and [probing.landmarks]"
            ),
        })?;
    let mut plan = Plan {
        probe,
        probe_labels: geometry.labels.clone(),
        assigned: BTreeMap::new(),
        left_out: Vec::new(),
        notes: vec![format!(
            "probing: the probe is {probe}: its markers {} are in every probing trial and fit its geometry within {worst:.2} mm RMS (median over frames)",
            geometry.labels.join(", ")
        )],
    };
    for t in &trials {
        let named = match landmark_from_name(&t.path) {
            Ok(n) => n,
            Err(why) => {
                plan.left_out.push(LeftOut {
                    trial: t.path.clone(),
                    why,
                });
                continue;
            }
        };
        let by_position = side_by_position(t, &geometry);
        let (side, how_side) = match (named.side, &by_position) {
            (Some(s), Some((g, why))) if *g != s => {
                plan.left_out.push(LeftOut {
                    trial: t.path.clone(),
                    why: format!(
                        "its name says side {s}, but {why}: the name and the position disagree"
                    ),
                });
                continue;
            }
            (Some(s), Some((_, why))) => (s, format!("side {s} from the name ({why})")),
            (Some(s), None) => (
                s,
                format!("side {s} from the name (the position cannot tell)"),
            ),
            (None, Some((g, why))) => (*g, format!("side {g} from the position: {why}")),
            (None, None) => {
                plan.left_out.push(LeftOut {
                    trial: t.path.clone(),
                    why: "its name gives no side (R, L, right, left), and its position cannot tell (clusters of both arms are needed)".to_string(),
                });
                continue;
            }
        };
        let thorax = SegmentKind::Thorax.landmarks().contains(&named.landmark);
        let name = if thorax {
            named.landmark.to_string()
        } else {
            format!("{}{}", side_letter(side), named.landmark)
        };
        if landmark_segment(&name).is_none() {
            plan.left_out.push(LeftOut {
                trial: t.path.clone(),
                why: format!("'{name}' is not a landmark that can be probed"),
            });
            continue;
        }
        let by_level = level(named.landmark).and_then(|want| {
            level_by_position(t, &geometry, side).map(|(got, why)| (want, got, why))
        });
        let how_level = match by_level {
            Some((want, got, why)) if want != got => {
                plan.left_out.push(LeftOut {
                    trial: t.path.clone(),
                    why: format!(
                        "its name says {name}, which is {}, but {why}: the name and the position disagree",
                        LEVEL_NAMES[want]
                    ),
                });
                continue;
            }
            Some((_, _, why)) => format!("; {why}"),
            None => String::new(),
        };
        if let Some(e) = plan.assigned.get(&name) {
            plan.left_out.push(LeftOut {
                trial: t.path.clone(),
                why: format!(
                    "{name} is already probed in {}: one trial per landmark (write the one you want by hand)",
                    e.trial.display()
                ),
            });
            continue;
        }
        let written = match written_path(&t.path, subject_path) {
            Ok(w) => w,
            Err(why) => {
                plan.left_out.push(LeftOut {
                    trial: t.path.clone(),
                    why,
                });
                continue;
            }
        };
        let stand_in = if named.rank > 0 && named.landmark == "GH" {
            " (the acromion stands in for the shoulder centre, a few cm above it)"
        } else if named.rank > 0 {
            " (a neighbour stands in for it)"
        } else {
            ""
        };
        plan.assigned.insert(
            name.clone(),
            ProbedEntry {
                canonical: name.clone(),
                trial: t.path.clone(),
                written,
                note: format!(
                    "the name says '{}'{stand_in}; {how_side}{how_level}",
                    named.words
                ),
            },
        );
    }
    Ok(plan)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_names_give_the_landmark_and_side() {
        let named = |s: &str| landmark_from_name(Path::new(s));
        let n = named("data/kinematics_racing_probing_medial_epicondyle_R.c3d").unwrap();
        assert_eq!((n.landmark, n.side), ("EM", Some(Side::Right)));
        let n = named("kinematics_racing_probing_acromion_R.c3d").unwrap();
        assert_eq!((n.landmark, n.rank), ("GH", 1));
        let n = named("RadialStyloidLeft.c3d").unwrap();
        assert_eq!((n.landmark, n.side), ("RS", Some(Side::Left)));
        let n = named("probe-RUS.trc").unwrap();
        assert_eq!((n.landmark, n.side), ("US", Some(Side::Right)));
        let n = named("probing_ulnar_styloid.c3d").unwrap();
        assert_eq!((n.landmark, n.side), ("US", None));
        let e = named("kinematics_racing_probing_olecrane_R.c3d").unwrap_err();
        assert!(e.contains("the olecranon, which is not a landmark"), "{e}");
        let e = named("probing_03.c3d").unwrap_err();
        assert!(e.contains("names no landmark"), "{e}");
        let e = named("radial_styloid_and_ulnar_styloid_R.c3d").unwrap_err();
        assert!(e.contains("several landmarks"), "{e}");
        let e = named("radial_styloid_R_L.c3d").unwrap_err();
        assert!(e.contains("both sides"), "{e}");
    }

    #[test]
    fn words_split_at_case_and_punctuation() {
        assert_eq!(
            words("MedialEpicondyleR_trial-2"),
            ["medial", "epicondyle", "r", "trial", "2"]
        );
        assert_eq!(words("RRS"), ["rrs"]);
    }
}

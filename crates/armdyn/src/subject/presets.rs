//! Presets (`preset = "…"` in the subject file): which landmark and segment definitions a
//! recording follows. The label map (`[labels]`) then only renames.
//!
//! - `isb-clusters`: the canonical marker set of docs/conventions.md §2 (thorax `IJ PX C7 T8`,
//!   per arm `SC AC`, `GH` or `SHA`/`SHP`, `EL EM`, `RS US`, `MH2 MH5`, clusters `TH…`, `RCL…`,
//!   `RUA…`, `RFA…`, `RHA…`), calibrated from a static trial. It is what a subject file without
//!   a preset means.
//! - `theia3d`: Theia3D's segment poses (the C3D `ROTATION` group, docs/conventions.md §2.1),
//!   with Theia3D's default model names: `torso_4X4`, `r_clavicle_4X4`, `r_uarm_4X4`,
//!   `r_larm_4X4`, `r_hand_4X4` and the same with `l_` for each analysed side.
//! - `plug-in-gait-upper`: Vicon's Plug-in Gait upper body (docs/conventions.md §2.2): markers
//!   `C7 T10 CLAV STRN`, per arm `SHO ELB WRA WRB FIN` (`UPA FRM`, `RBAK` for labelling), the
//!   joint centres by the chord construction from the subject measurements of
//!   `[plug_in_gait]` or the trials' `PROCESSING` group, in every frame: no static trial.
//!
//! **Explicit keys win.** A key the file gives itself replaces the preset's value for that key
//! only (`preset = "theia3d"` with `[poses] r_hand = "RightHand"` keeps Theia3D's other names).
//! A table that belongs to another model is an error: `preset = "isb-clusters"` with a
//! `[poses]` table.
//!
//! ```
//! use armdyn::subject::SubjectFile;
//! use std::path::Path;
//!
//! let text = "id = \"T\"\nmass_kg = 75.0\nheight_m = 1.78\nsex = \"male\"\nsides = [\"r\"]\npreset = \"theia3d\"\n";
//! let s = SubjectFile::from_toml(text, Path::new("theia.toml"))?;
//! assert_eq!(s.poses.as_ref().unwrap().r_upper_arm.as_deref(), Some("r_uarm_4X4"));
//! # Ok::<(), armdyn::subject::ConfigError>(())
//! ```

use super::{ConfigError, PosesConfig, SubjectFile};
use crate::model::Side;
use std::path::Path;

/// A marker set or segment-pose model with built-in definitions (`preset`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Preset {
    /// The canonical cluster and landmark set of docs/conventions.md §2 (static calibration).
    IsbClusters,
    /// Theia3D's segment poses with its default model's names.
    Theia3d,
    /// Vicon's Plug-in Gait upper body.
    PlugInGaitUpper,
}

/// The presets armdyn supports, in the order it tries them.
pub const SUPPORTED: [Preset; 3] = [
    Preset::IsbClusters,
    Preset::Theia3d,
    Preset::PlugInGaitUpper,
];

/// Presets that are known but not built yet, with the reason.
const NOT_YET: &[(&str, &str)] = &[(
    "plug-in-gait",
    "the full-body Plug-in Gait's lower limbs are outside armdyn's arm model; use plug-in-gait-upper for its upper body",
)];

impl Preset {
    /// Its name in the subject file.
    pub fn name(self) -> &'static str {
        match self {
            Preset::IsbClusters => "isb-clusters",
            Preset::Theia3d => "theia3d",
            Preset::PlugInGaitUpper => "plug-in-gait-upper",
        }
    }

    /// What it selects, for messages and the annotated file.
    pub fn description(self) -> &'static str {
        match self {
            Preset::IsbClusters => {
                "clusters and landmarks of conventions §2, calibrated from a static trial"
            }
            Preset::Theia3d => {
                "Theia3D segment poses (C3D ROTATION group) with Theia3D's default model names"
            }
            Preset::PlugInGaitUpper => {
                "Vicon Plug-in Gait upper body: joint centres by the chord construction from the subject measurements, in every frame"
            }
        }
    }

    /// The supported names, comma-separated.
    pub fn supported_names() -> String {
        SUPPORTED.map(Preset::name).join(", ")
    }

    /// The `[poses]` table of this preset for `sides`, if it is a pose model.
    pub fn poses(self, sides: &[Side]) -> Option<PosesConfig> {
        if self != Preset::Theia3d {
            return None;
        }
        let name = |side: Side, segment: &str| {
            sides
                .contains(&side)
                .then(|| format!("{side}_{segment}_4X4"))
        };
        Some(PosesConfig {
            axes: super::PoseAxes::Theia3d,
            thorax: Some("torso_4X4".into()),
            r_clavicle: name(Side::Right, "clavicle"),
            r_upper_arm: name(Side::Right, "uarm"),
            r_forearm: name(Side::Right, "larm"),
            r_hand: name(Side::Right, "hand"),
            l_clavicle: name(Side::Left, "clavicle"),
            l_upper_arm: name(Side::Left, "uarm"),
            l_forearm: name(Side::Left, "larm"),
            l_hand: name(Side::Left, "hand"),
        })
    }
}

impl std::fmt::Display for Preset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Preset {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        if let Some(p) = SUPPORTED.into_iter().find(|p| p.name() == s) {
            return Ok(p);
        }
        let supported = Preset::supported_names();
        match NOT_YET.iter().find(|(name, _)| *name == s) {
            Some((name, why)) => Err(format!(
                "preset '{name}' is not yet supported ({why}); supported presets: {supported}"
            )),
            None => Err(format!(
                "unknown preset '{s}'; supported presets: {supported}"
            )),
        }
    }
}

impl TryFrom<String> for Preset {
    type Error = String;

    fn try_from(s: String) -> Result<Self, String> {
        s.parse()
    }
}

impl From<Preset> for String {
    fn from(p: Preset) -> String {
        p.name().to_string()
    }
}

/// Expands `subject`'s preset into the keys it stands for; explicit keys win, a table of
/// another model is an error naming it.
pub fn apply(subject: &mut SubjectFile, file: &Path) -> Result<(), ConfigError> {
    match subject.preset {
        None => Ok(()),
        Some(Preset::IsbClusters) => match (&subject.poses, &subject.plug_in_gait) {
            (Some(_), _) => Err(ConfigError::new(
                file,
                "poses",
                "preset = \"isb-clusters\" is the marker model (a static trial and clusters); a [poses] table is the segment-pose model: drop one of them (preset = \"theia3d\" for Theia3D poses)",
            )),
            (None, Some(_)) => Err(ConfigError::new(
                file,
                "plug_in_gait",
                "preset = \"isb-clusters\" is the cluster model (a static trial and clusters); [plug_in_gait] is Plug-in Gait's: drop one of them (preset = \"plug-in-gait-upper\")",
            )),
            (None, None) => Ok(()),
        },
        Some(Preset::PlugInGaitUpper) => {
            if subject.poses.is_some() {
                return Err(ConfigError::new(
                    file,
                    "poses",
                    "preset = \"plug-in-gait-upper\" builds the segments from Plug-in Gait's markers; a [poses] table takes them from ROTATION signals: drop one of them",
                ));
            }
            subject.plug_in_gait.get_or_insert_with(Default::default);
            Ok(())
        }
        Some(p @ Preset::Theia3d) => {
            if subject.plug_in_gait.is_some() {
                return Err(ConfigError::new(
                    file,
                    "plug_in_gait",
                    "preset = \"theia3d\" takes the segments from ROTATION poses; [plug_in_gait] builds them from Plug-in Gait's markers: drop one of them",
                ));
            }
            let preset = p.poses(&subject.sides).unwrap_or_default();
            let explicit = subject.poses.get_or_insert_with(PosesConfig::default);
            for (mine, theirs) in [
                (&mut explicit.thorax, preset.thorax),
                (&mut explicit.r_clavicle, preset.r_clavicle),
                (&mut explicit.r_upper_arm, preset.r_upper_arm),
                (&mut explicit.r_forearm, preset.r_forearm),
                (&mut explicit.r_hand, preset.r_hand),
                (&mut explicit.l_clavicle, preset.l_clavicle),
                (&mut explicit.l_upper_arm, preset.l_upper_arm),
                (&mut explicit.l_forearm, preset.l_forearm),
                (&mut explicit.l_hand, preset.l_hand),
            ] {
                if mine.is_none() {
                    *mine = theirs;
                }
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "id = \"T\"\nmass_kg = 75.0\nheight_m = 1.78\nsex = \"male\"\n";

    fn parse(text: &str) -> Result<SubjectFile, ConfigError> {
        SubjectFile::from_toml(text, Path::new("s.toml"))
    }

    #[test]
    fn theia3d_fills_the_poses_and_explicit_keys_win() {
        let s = parse(&format!(
            "{BASE}sides = [\"r\", \"l\"]\npreset = \"theia3d\"\n[poses]\nr_hand = \"RightHand\"\n"
        ))
        .unwrap();
        let p = s.poses.unwrap();
        assert_eq!(p.thorax.as_deref(), Some("torso_4X4"));
        assert_eq!(p.r_upper_arm.as_deref(), Some("r_uarm_4X4"));
        assert_eq!(p.l_forearm.as_deref(), Some("l_larm_4X4"));
        assert_eq!(p.r_hand.as_deref(), Some("RightHand"), "explicit wins");
        assert_eq!(p.l_hand.as_deref(), Some("l_hand_4X4"));
        // Only the analysed sides are mapped.
        let s = parse(&format!("{BASE}preset = \"theia3d\"\n")).unwrap();
        let p = s.poses.unwrap();
        assert!(p.l_upper_arm.is_none() && p.r_upper_arm.is_some());
    }

    #[test]
    fn isb_clusters_is_the_default_model_and_refuses_poses() {
        let s = parse(&format!("{BASE}preset = \"isb-clusters\"\n")).unwrap();
        assert!(s.poses.is_none());
        assert_eq!(s, {
            let mut d = parse(BASE).unwrap();
            d.preset = Some(Preset::IsbClusters);
            d
        });
        let e = parse(&format!(
            "{BASE}preset = \"isb-clusters\"\n[poses]\nr_upper_arm = \"a\"\nr_forearm = \"b\"\n"
        ))
        .unwrap_err();
        assert_eq!(e.key, "poses", "{e}");
        assert!(e.message.contains("isb-clusters"), "{e}");
    }

    #[test]
    fn full_body_plug_in_gait_and_unknown_presets_are_refused_by_name() {
        let e = parse(&format!("{BASE}preset = \"plug-in-gait\"\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("preset 'plug-in-gait' is not yet supported")
                && e.contains("isb-clusters, theia3d, plug-in-gait-upper"),
            "{e}"
        );
        let e = parse(&format!("{BASE}preset = \"vicon\"\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown preset 'vicon'") && e.contains("isb-clusters, theia3d"),
            "{e}"
        );
    }

    /// The preset makes the Plug-in Gait model; its measurements are checked for range and
    /// unit; another model's table beside it is refused.
    #[test]
    fn plug_in_gait_upper_selects_the_model_and_checks_its_measurements() {
        let s = parse(&format!(
            "{BASE}preset = \"plug-in-gait-upper\"\n[plug_in_gait]\nr_elbow_width_mm = 75.0\n"
        ))
        .unwrap();
        assert!(s.posed_from_trials() && s.poses.is_none());
        assert_eq!(s.plug_in_gait.unwrap().r_elbow_width_mm, Some(75.0));
        let s = parse(&format!("{BASE}preset = \"plug-in-gait-upper\"\n")).unwrap();
        assert!(s.plug_in_gait.is_some(), "the preset alone makes the model");
        let e = parse(&format!(
            "{BASE}preset = \"plug-in-gait-upper\"\n[plug_in_gait]\nr_elbow_width_mm = 0.075\n"
        ))
        .unwrap_err();
        assert_eq!(e.key, "plug_in_gait.r_elbow_width_mm", "{e}");
        assert!(e.message.contains("metres or centimetres given?"), "{e}");
        let e = parse(&format!(
            "{BASE}preset = \"plug-in-gait-upper\"\n[plug_in_gait]\nr_elbow_widht_mm = 75.0\n"
        ))
        .unwrap_err();
        assert!(e.to_string().contains("r_elbow_widht_mm"), "{e}");
        for other in [
            "preset = \"theia3d\"\n[plug_in_gait]\n",
            "preset = \"isb-clusters\"\n[plug_in_gait]\n",
            "preset = \"plug-in-gait-upper\"\n[poses]\nr_upper_arm = \"a\"\nr_forearm = \"b\"\n",
        ] {
            assert!(parse(&format!("{BASE}{other}")).is_err(), "{other}");
        }
    }

    /// Both pose models refuse what needs a static calibration (SCoRE, a functional trial,
    /// Monte Carlo draws), naming the key; Plug-in Gait also refuses probed landmarks.
    #[test]
    fn posed_subjects_refuse_what_needs_a_static_calibration() {
        for model in [
            "preset = \"theia3d\"\n",
            "preset = \"plug-in-gait-upper\"\n",
        ] {
            for (extra, key) in [
                (
                    "[processing]\nshoulder_centre = \"score\"\n",
                    "processing.shoulder_centre",
                ),
                (
                    "[processing]\nfunctional_trial = \"f.c3d\"\n",
                    "processing.shoulder_centre",
                ),
                ("[uncertainty]\ndraws = 5\n", "uncertainty.draws"),
            ] {
                let e = parse(&format!("{BASE}{model}{extra}")).unwrap_err();
                assert_eq!(e.key, key, "{model}{extra}: {e}");
            }
        }
        let e = parse(&format!(
            "{BASE}preset = \"plug-in-gait-upper\"\n[probing]\nprobe = \"ktk-racing\"\n[probing.landmarks]\nREM = \"p.c3d\"\n"
        ))
        .unwrap_err();
        assert_eq!(e.key, "probing", "{e}");
    }

    /// A file parsed without its preset expanded (plain `toml::from_str`) is refused by
    /// `validate`, never analysed as another model.
    #[test]
    fn an_unexpanded_preset_is_refused() {
        let s: SubjectFile = toml::from_str(&format!("{BASE}preset = \"theia3d\"\n")).unwrap();
        let e = s.validate(Path::new("s.toml")).unwrap_err();
        assert_eq!(e.key, "preset", "{e}");
        assert!(e.message.contains("from_toml"), "{e}");
    }

    /// The preset round-trips through serialisation (the JSON methods block, Python).
    #[test]
    fn a_preset_serialises_as_its_name() {
        let s = parse(&format!("{BASE}preset = \"theia3d\"\n")).unwrap();
        let text = toml::to_string(&s).unwrap();
        assert!(text.contains("preset = \"theia3d\""), "{text}");
        assert_eq!(parse(&text).unwrap(), s);
    }
}

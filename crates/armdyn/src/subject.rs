//! The subject file (docs/conventions.md §9): anthropometry, BSP table, label map, explicit segment values,
//! the force/torque sensor and processing options. Unknown keys are an error, so a typo never
//! silently falls back to a default.
//!
//! The sensor's origin is placed in exactly one of three ways: `origin_m` (fixed in the lab),
//! `origin` (a segment, with `origin_offset_m` in its anatomical axes), or `markers` (three
//! markers on the sensor; their frame then also turns the channels into the lab, and
//! `rotation` is the sensor's mounting on that frame). `rotation` is required: there is no
//! default orientation of a sensor.
//!
//! ```
//! use armdyn::subject::SubjectFile;
//! use std::path::Path;
//!
//! let text = r#"
//! id = "S01"
//! mass_kg = 30.0
//! height_m = 1.35
//! sex = "male"
//! sides = ["r"]
//!
//! [sensor]
//! side = "r"
//! markers = ["FT1", "FT2", "FT3"]    # origin, on +X, on the +Y side
//! origin_offset_m = [0.0, 0.0, 0.01] # the measuring origin 1 cm along the markers' Z
//! rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] # axes along the markers'
//! reports = "force_by_hand"
//! "#;
//! let subject: SubjectFile = toml::from_str(text)?;
//! subject.validate(Path::new("subject.toml"))?;
//! let sensor = subject.sensor.as_ref().unwrap();
//! assert_eq!(sensor.rotation.unwrap()[0][0], 1.0); // the identity mounting
//!
//! // Without `rotation`: an error naming the key.
//! let open: SubjectFile = toml::from_str(&text.replace("rotation =", "# rotation ="))?;
//! let e = open.validate(Path::new("subject.toml")).unwrap_err();
//! assert_eq!(e.key, "sensor.rotation");
//!
//! // A typo is an error naming the key.
//! let typo = text.replace("origin_offset_m", "origin_ofset_m");
//! let e = toml::from_str::<SubjectFile>(&typo).unwrap_err();
//! assert!(e.to_string().contains("origin_ofset_m"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod init;
pub mod marker_sets;
pub mod osim;
pub mod presets;
pub mod reference;

pub use crate::config::ForceCsv;
use crate::model::{ArmParameters, Side};
pub use crate::vocabulary::{ConfigError, LoadAxes};
use armdyn_bsp::{
    Anthropometry, BodySegmentParameters, Segment, SegmentLengths, SegmentParameters, Sex, Table,
};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// How the segments get their poses: the one branch point between the pose sources; every
/// stage after posing is the same for all three.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum PoseSource {
    /// Marker clusters tracked on a static calibration (landmarks, joint centres, ISB frames).
    Markers,
    /// The trials' ROTATION segment poses (`[poses]`: Theia3D, Visual3D).
    Rotation,
    /// Plug-in Gait's upper body, constructed from each trial's markers (`[plug_in_gait]`).
    PlugInGait,
    /// An OpenSim model's chain fitted to each trial's markers (`[model]`).
    Model,
}

impl PoseSource {
    /// Whether the trials pose the segments from their files (ROTATION signals, Plug-in
    /// Gait's construction): no static trial, and no in-memory trial.
    pub fn from_trials(self) -> bool {
        matches!(self, PoseSource::Rotation | PoseSource::PlugInGait)
    }

    /// Whether a static trial calibrates the segments (markers on a static calibration).
    pub fn needs_static(self) -> bool {
        self == PoseSource::Markers
    }

    /// The subject-file table that chooses it, for messages.
    pub fn table(self) -> &'static str {
        match self {
            PoseSource::Markers => "no [poses] or [plug_in_gait] (markers on a static calibration)",
            PoseSource::Rotation => "[poses] (the trials' ROTATION segment poses)",
            PoseSource::PlugInGait => {
                "[plug_in_gait] (Plug-in Gait's segments from each trial's markers)"
            }
            PoseSource::Model => {
                "[model] (an OpenSim model's chain fitted to each trial's markers)"
            }
        }
    }

    /// What of a trial file the poses are built from, for messages.
    pub fn trial_data(self) -> &'static str {
        match self {
            PoseSource::Markers => "its markers, on the static calibration",
            PoseSource::Rotation => "its ROTATION group",
            PoseSource::PlugInGait => "its markers and PROCESSING group",
            PoseSource::Model => "its markers, on the model's chain",
        }
    }
}

/// Explicit inertial parameters of one segment (`[segments.r_hand]`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ExplicitSegment {
    /// Mass, kg.
    pub mass_kg: f64,
    /// COM in the anatomical frame from the proximal joint centre, m.
    pub com_m: [f64; 3],
    /// Inertia tensor about the COM, anatomical frame, kg·m² (off-diagonals −∫xy dm).
    pub inertia_kgm2: [[f64; 3]; 3],
}

/// What the sensor's force channels report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SensorReports {
    /// The force exerted on the hand (default).
    #[default]
    ForceOnHand,
    /// The force exerted by the hand on the sensor (negated on input).
    ForceByHand,
}

/// The force/torque sensor at the hand (docs/conventions.md §6).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SensorConfig {
    /// The hand holding the sensor.
    pub side: Side,
    /// Analog labels of Fx Fy Fz Mx My Mz.
    #[serde(default = "default_channels")]
    pub channels: [String; 6],
    /// Per-channel scale (exclusive with `calibration`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<[f64; 6]>,
    /// 6×6 calibration matrix (exclusive with `scale`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<[[f64; 6]; 6]>,
    /// Sensor → lab rotation (`F_lab = rotation · F_sensor`). With `markers`, the sensor →
    /// marker-frame mounting instead. Required ([`SubjectFile::validate`] refuses a
    /// `[sensor]` without it, see [`SensorConfig::missing_rotation`]): it is an `Option` so
    /// that the refusal can say why.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation: Option<[[f64; 3]; 3]>,
    /// The segment the sensor moves with (e.g. `r_hand`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<String>,
    /// Sensor origin fixed in the lab, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin_m: Option<[f64; 3]>,
    /// Offset of the sensor origin from the `origin` segment's origin, its anatomical axes, m
    /// (with `markers`: from the first marker, in the marker frame).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin_offset_m: Option<[f64; 3]>,
    /// The sensor tracked by three markers on it (labels, through `[labels]`): its origin, a
    /// point on its +X axis and a point on the +Y side of its X-Y plane. They carry the marker
    /// frame (X to the second, Z normal to the three, Y = Z × X), and `rotation` is then the
    /// constant sensor → marker-frame mounting: `F_lab(t) = R_markers(t) · rotation · F_sensor`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub markers: Option<[String; 3]>,
    /// Whether the channels give the force on or by the hand.
    #[serde(default)]
    pub reports: SensorReports,
    /// Length of the load-free rest at the start used for bias removal, s.
    #[serde(default = "default_bias_seconds")]
    pub bias_seconds: f64,
    /// The channels come from a separate CSV file instead of the trial's analog data.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub csv: Option<ForceCsv>,
}

fn default_channels() -> [String; 6] {
    ["Fx", "Fy", "Fz", "Mx", "My", "Mz"].map(String::from)
}
impl SensorConfig {
    /// Why a `[sensor]` without `rotation` is refused, and what to state (the message of the
    /// `sensor.rotation` error).
    pub fn missing_rotation(&self) -> String {
        let what = if self.markers.is_some() {
            "the sensor's mounting on its markers' frame (the identity [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] when the three markers lie on the sensor's own origin, +X axis and +Y side)"
        } else {
            "the sensor → lab rotation, F_lab = rotation · F_sensor: row i holds the sensor axes' components along lab axis i (the identity [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] for a sensor whose axes are the lab's; a force platform's axes are in the C3D's FORCE_PLATFORM:CORNERS, which `armdyn init` reads)"
        };
        format!(
            "required with a [sensor]: state {what}. There is no default: a wrong orientation turns the force over without any sign in the results (the diag(-1, -1, 1) once assumed silently flips Fx and Fy of a lab-aligned sensor)"
        )
    }

    /// The rotation as the file states it, or the `sensor.rotation` error's message.
    pub fn stated_rotation(&self) -> Result<[[f64; 3]; 3], String> {
        self.rotation.ok_or_else(|| self.missing_rotation())
    }
}
fn default_bias_seconds() -> f64 {
    1.0
}

/// The sizes of gravity accepted as Earth's, m/s² (9.78 at the equator, 9.83 at the poles,
/// less at altitude): outside them a unit is wrong (cm/s², 98.1) unless the subject file
/// says the gravity is deliberately not Earth's (`gravity_not_earth = true`).
pub const EARTH_GRAVITY_M_S2: std::ops::RangeInclusive<f64> = 9.5..=10.0;

/// A size for messages: plain when ordinary, in scientific notation when absurd.
fn significant(v: f64) -> String {
    if v == 0.0 || (1e-3..1e5).contains(&v.abs()) {
        format!("{}", (v * 1e4).round() / 1e4)
    } else {
        format!("{v:.3e}")
    }
}

/// The body mass and stature ranges accepted (1–650 kg, 0.4–2.6 m): the BSP tables' own,
/// so that `armdyn bsp`, the virtual lab and the simulation refuse what the subject file does.
pub use armdyn_bsp::{MAX_BODY_MASS_KG, MAX_STATURE_M, MIN_BODY_MASS_KG, MIN_STATURE_M};
/// The lowest non-zero low-pass cutoff accepted, Hz: below it the filter removes the
/// movement itself.
pub const MIN_LOWPASS_HZ: f64 = 0.5;

/// Signal processing options.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ProcessingConfig {
    /// Effective low-pass cutoff of the zero-lag 2nd-order Butterworth filter, Hz; 0 turns
    /// the filter off (exact synthetic data).
    #[serde(default = "default_lowpass")]
    pub lowpass_hz: f64,
    /// Longest marker gap filled by interpolation, frames.
    #[serde(default = "default_max_gap")]
    pub max_gap_frames: usize,
    /// How the shoulder centre is found in the static trial.
    #[serde(default)]
    pub shoulder_centre: crate::config::ShoulderCentre,
    /// The axes of the anatomical load components.
    #[serde(default)]
    pub load_axes: LoadAxes,
    /// The movement trial for `shoulder_centre = "score"`, relative to the subject file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub functional_trial: Option<PathBuf>,
    /// The marker unit (`mm`, `cm`, `m`) for files whose own unit is missing or unknown.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point_units: Option<String>,
    /// A cluster marker whose distance to another marker of its cluster differs from the
    /// calibrated distance by more than this, mm, is left out of that frame (a glitch, swap
    /// or ghost) and filled from the rest of the cluster; 0 turns the check off.
    #[serde(default = "default_outlier_mm")]
    pub marker_outlier_mm: f64,
    /// A segment's tracking residual (the RMS distance of its markers from the fitted rigid
    /// body, per frame) above this, mm, is a warning naming the frames; 0 turns it off.
    #[serde(default = "default_tracking_residual_mm")]
    pub max_residual_mm: f64,
    /// A segment's tracking residual above this, mm, leaves the frame without a pose (its
    /// cells empty, and named): no rigid body fits its markers there; 0 turns it off.
    #[serde(default = "default_reject_residual_mm")]
    pub reject_residual_mm: f64,
    /// Also write the loads normalised to body weight: forces in % of `m·|g|` (`_pctBW`),
    /// moments in % of `m·|g|·height` (`_pctBWh`), as Visual3D and OpenCap report them.
    #[serde(default)]
    pub normalise: bool,
    /// Also write the net joint power per joint, W (`{side}_{joint}_power_net_W`).
    #[serde(default)]
    pub power: bool,
}

impl ProcessingConfig {
    /// The segment-wise tracking options these settings give (see
    /// [`SubjectFile::tracking`] for the solver's).
    pub fn tracking(&self) -> crate::config::TrackingOptions {
        crate::config::TrackingOptions {
            lowpass_hz: self.lowpass_hz,
            max_gap_frames: self.max_gap_frames,
            outlier_m: self.marker_outlier_mm / 1000.0,
            warn_residual_m: self.max_residual_mm / 1000.0,
            reject_residual_m: self.reject_residual_mm / 1000.0,
            chain: None,
            coordinate_lowpass_hz: 0.0,
        }
    }
}

/// How the static pose is taken from the static trial (`[static]`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StaticConfig {
    /// Length of the stillest window searched for, s.
    #[serde(default = "default_window_s")]
    pub window_s: f64,
    /// The frames to use instead, first and last (inclusive), as the file counts them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frames: Option<[usize; 2]>,
    /// The most a landmark may move in the static window (RMS about its mean), mm: beyond it
    /// the static trial is refused.
    #[serde(default = "default_max_movement_mm")]
    pub max_movement_mm: f64,
    /// The largest calibration residual per segment (RMS rigid-fit residual over the static
    /// window) that passes without a warning, mm.
    #[serde(default = "default_max_residual_mm")]
    pub max_residual_mm: f64,
    /// The subject is not upright in the static trial (lying, reclined): the check that the
    /// thorax's long axis points against `gravity` is not made.
    #[serde(default)]
    pub lying: bool,
}

impl Default for StaticConfig {
    fn default() -> Self {
        StaticConfig {
            window_s: default_window_s(),
            frames: None,
            max_movement_mm: default_max_movement_mm(),
            max_residual_mm: default_max_residual_mm(),
            lying: false,
        }
    }
}

fn default_window_s() -> f64 {
    1.0
}
fn default_max_movement_mm() -> f64 {
    5.0
}
fn default_max_residual_mm() -> f64 {
    3.0
}
fn default_outlier_mm() -> f64 {
    20.0
}
fn default_tracking_residual_mm() -> f64 {
    10.0
}
fn default_reject_residual_mm() -> f64 {
    25.0
}

impl Default for ProcessingConfig {
    fn default() -> Self {
        ProcessingConfig {
            lowpass_hz: default_lowpass(),
            max_gap_frames: default_max_gap(),
            shoulder_centre: Default::default(),
            load_axes: LoadAxes::Distal,
            functional_trial: None,
            point_units: None,
            marker_outlier_mm: default_outlier_mm(),
            max_residual_mm: default_tracking_residual_mm(),
            reject_residual_mm: default_reject_residual_mm(),
            normalise: false,
            power: false,
        }
    }
}

fn default_max_gap() -> usize {
    10
}

fn default_lowpass() -> f64 {
    6.0
}

/// The subject file (docs/conventions.md §9).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SubjectFile {
    /// Subject identifier.
    pub id: String,
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Stature, m.
    pub height_m: f64,
    /// Sex (selects table rows).
    pub sex: Sex,
    /// Age, years (informative).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub age_years: Option<f64>,
    /// Sides to analyse.
    #[serde(default = "default_sides")]
    pub sides: Vec<Side>,
    /// Gravity in the lab frame, m/s².
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    /// `gravity` is deliberately not Earth's (another planet's, scaled, or zero for a test):
    /// its size is then not held to [`EARTH_GRAVITY_M_S2`], and a warning says so.
    #[serde(default)]
    pub gravity_not_earth: bool,
    /// BSP table (docs/conventions.md §7).
    #[serde(default)]
    pub bsp: Table,
    /// The landmark and segment definitions the recording follows (`preset`, see
    /// [`presets`]); expanded by [`SubjectFile::from_toml`] and [`SubjectFile::read`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<presets::Preset>,
    /// Canonical landmark name (with side prefix) → label in the C3D.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub labels: BTreeMap<String, String>,
    /// The lab's marker set (`[marker_set]`): its labels and their roles, which `armdyn init
    /// --marker-set` reads to propose `[labels]` ([`marker_sets`]); `analyze` checks it and
    /// takes the labels from `[labels]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub marker_set: Option<marker_sets::MarkerSet>,
    /// Explicit segment parameters, keyed `r_upper_arm`, `l_hand`, …
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub segments: BTreeMap<String, ExplicitSegment>,
    /// The force/torque sensor, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor: Option<SensorConfig>,
    /// Processing options.
    #[serde(default)]
    pub processing: ProcessingConfig,
    /// The static pose (`[static]`).
    #[serde(default, rename = "static")]
    pub static_pose: StaticConfig,
    /// Monte Carlo uncertainty bands (`[uncertainty]`; docs/conventions.md §5.2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<crate::config::UncertaintyConfig>,
    /// Segment poses as input (`[poses]`): the trials' C3D `ROTATION` signals give the
    /// segments directly, with no static trial and no marker tracking (docs/conventions.md
    /// §2.1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poses: Option<PosesConfig>,
    /// Probed landmarks (`[probing]`): landmarks taken from probing trials instead of the
    /// static trial (docs/conventions.md §4.1a).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probing: Option<crate::config::ProbingConfig>,
    /// Plug-in Gait upper body (`[plug_in_gait]`, or `preset = "plug-in-gait-upper"`): the
    /// segments built from Vicon's markers and these measurements in every frame, with no
    /// static trial (docs/conventions.md §2.2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plug_in_gait: Option<crate::config::PlugInGaitConfig>,
    /// An OpenSim model as the subject (`[model]`): its chain tracks the trials' markers and its
    /// bodies give the segment parameters; no static trial.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<crate::config::ModelConfig>,
    /// How the poses are found from the markers (`[kinematics]`: the solver and its joints).
    #[serde(default, skip_serializing_if = "is_default_kinematics")]
    pub kinematics: crate::config::KinematicsConfig,
}

fn is_default_kinematics(k: &crate::config::KinematicsConfig) -> bool {
    *k == crate::config::KinematicsConfig::default()
}

/// How a pose signal's axes lie on its segment (`[poses] axes`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PoseAxes {
    /// Theia3D / Visual3D: origin at the proximal joint, Z from the distal end to the
    /// proximal one, X to the subject's right (on both sides), Y anterior (= Z × X).
    #[default]
    Theia3d,
    /// Already the ISB frames of docs/conventions.md §2 (X anterior, Y proximal, Z to the
    /// right for a right segment, to the left for a left one).
    Isb,
}

impl PoseAxes {
    /// Name in the subject file.
    pub fn name(self) -> &'static str {
        match self {
            PoseAxes::Theia3d => "theia3d",
            PoseAxes::Isb => "isb",
        }
    }
}

/// `[poses]`: which `ROTATION` signal (by its label) poses which segment.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PosesConfig {
    /// The signals' axis convention.
    #[serde(default)]
    pub axes: PoseAxes,
    /// The thorax (Theia3D `torso_4X4`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thorax: Option<String>,
    /// Right clavicle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_clavicle: Option<String>,
    /// Right upper arm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_upper_arm: Option<String>,
    /// Right forearm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_forearm: Option<String>,
    /// Right hand.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_hand: Option<String>,
    /// Left clavicle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub l_clavicle: Option<String>,
    /// Left upper arm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub l_upper_arm: Option<String>,
    /// Left forearm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub l_forearm: Option<String>,
    /// Left hand.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub l_hand: Option<String>,
}

impl PosesConfig {
    /// The signal label of `side`'s `kind` segment (the thorax is the same for both sides),
    /// with its key for messages.
    pub fn label(
        &self,
        side: Side,
        kind: crate::vocabulary::SegmentKind,
    ) -> (Option<&str>, &'static str) {
        use crate::vocabulary::SegmentKind as K;
        let right = side == Side::Right;
        let (v, key) = match (kind, right) {
            (K::Thorax, _) => (&self.thorax, "poses.thorax"),
            (K::Clavicle, true) => (&self.r_clavicle, "poses.r_clavicle"),
            (K::UpperArm, true) => (&self.r_upper_arm, "poses.r_upper_arm"),
            (K::Forearm, true) => (&self.r_forearm, "poses.r_forearm"),
            (K::Hand, true) => (&self.r_hand, "poses.r_hand"),
            (K::Clavicle, false) => (&self.l_clavicle, "poses.l_clavicle"),
            (K::UpperArm, false) => (&self.l_upper_arm, "poses.l_upper_arm"),
            (K::Forearm, false) => (&self.l_forearm, "poses.l_forearm"),
            (K::Hand, false) => (&self.l_hand, "poses.l_hand"),
        };
        (v.as_deref(), key)
    }
}

fn default_sides() -> Vec<Side> {
    vec![Side::Right]
}
fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

impl SubjectFile {
    /// The tracking options of `[processing]` and `[kinematics]`: every way in tracks the
    /// markers with these.
    pub fn tracking(&self) -> crate::config::TrackingOptions {
        let mut t = crate::config::TrackingOptions {
            chain: (self.kinematics.solver == crate::config::Solver::Chain || self.model.is_some())
                .then(|| self.kinematics.clone()),
            ..self.processing.tracking()
        };
        if self
            .model
            .as_ref()
            .is_some_and(|m| m.filter == crate::config::ModelFilter::Opensim)
        {
            t.coordinate_lowpass_hz = t.lowpass_hz;
            t.lowpass_hz = 0.0;
        }
        t
    }

    /// The built-in default subject of `armdyn simulate`: a 30 kg, 1.35 m boy (docs/conventions.md §8).
    pub fn default_child() -> Self {
        SubjectFile {
            id: "SIM01".into(),
            mass_kg: 30.0,
            height_m: 1.35,
            sex: Sex::Male,
            age_years: None,
            sides: vec![Side::Right],
            gravity: default_gravity(),
            gravity_not_earth: false,
            bsp: Table::DeLeva,
            preset: None,
            labels: BTreeMap::new(),
            marker_set: None,
            segments: BTreeMap::new(),
            sensor: None,
            processing: ProcessingConfig::default(),
            static_pose: StaticConfig::default(),
            uncertainty: None,
            poses: None,
            probing: None,
            plug_in_gait: None,
            model: None,
            kinematics: Default::default(),
        }
    }

    /// How the segments get their poses: from a static calibration of markers, or from the
    /// trials themselves (`[poses]`: ROTATION signals; `[plug_in_gait]`: Plug-in Gait's
    /// construction from the markers, which wins over `[poses]`).
    pub fn pose_source(&self) -> PoseSource {
        if self.model.is_some() {
            PoseSource::Model
        } else if self.plug_in_gait.is_some() {
            PoseSource::PlugInGait
        } else if self.poses.is_some() {
            PoseSource::Rotation
        } else {
            PoseSource::Markers
        }
    }

    /// True when the trials give the segments' poses themselves: no static trial is
    /// calibrated ([`PoseSource::from_trials`]).
    pub fn posed_from_trials(&self) -> bool {
        self.pose_source().from_trials()
    }

    /// The table that makes the trials pose the segments, for messages
    /// ([`PoseSource::table`]).
    pub fn pose_table(&self) -> &'static str {
        self.pose_source().table()
    }

    /// Reads and validates a subject file.
    pub fn read(path: &Path) -> Result<Self, ConfigError> {
        let text = crate::input::read_config(path, "subject file")
            .map_err(crate::vocabulary::ConfigError::from_input)?;
        Self::from_toml(&text, path)
    }

    /// Parses subject-file text (`path` names it in messages), expands its `preset` (explicit
    /// keys win) and validates it.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let mut s: SubjectFile =
            toml::from_str(text).map_err(|e| ConfigError::from_toml(path, &e))?;
        presets::apply(&mut s, path)?;
        s.validate(path)?;
        Ok(s)
    }

    /// The size of `gravity`, m/s² (without overflow: 1e300 is 1e300).
    pub fn gravity_size(&self) -> f64 {
        let g = Vector3::from(self.gravity);
        let big = g.amax();
        if big == 0.0 || !big.is_finite() {
            return big;
        }
        big * (g / big).norm()
    }

    /// The size of `gravity` is not Earth's ([`EARTH_GRAVITY_M_S2`]) and `gravity_not_earth`
    /// does not say it is deliberate: the error naming `gravity` (a wrong unit, usually).
    pub fn gravity_size_error(&self, file: &Path) -> Option<ConfigError> {
        let g = self.gravity_size();
        (!self.gravity_not_earth && !EARTH_GRAVITY_M_S2.contains(&g)).then(|| {
            ConfigError::new(
                file,
                "gravity",
                format!(
                    "{:?} m/s² has a size of {} m/s², not Earth's ({}–{} m/s²): is the unit wrong (cm/s², or g instead of m/s²)? For a deliberate gravity (another planet's, scaled, or zero) set gravity_not_earth = true",
                    self.gravity,
                    significant(g),
                    EARTH_GRAVITY_M_S2.start(),
                    EARTH_GRAVITY_M_S2.end()
                ),
            )
        })
    }

    /// The warning that `gravity` is deliberately not Earth's (`gravity_not_earth` with a
    /// size outside [`EARTH_GRAVITY_M_S2`]), for every analysis's warnings.
    pub fn gravity_note(&self) -> Option<String> {
        let g = self.gravity_size();
        (self.gravity_not_earth && !EARTH_GRAVITY_M_S2.contains(&g)).then(|| {
            format!(
                "gravity = {:?} m/s² (size {} m/s²) is not Earth's ({}–{} m/s²), as gravity_not_earth = true says: the loads are those under this gravity",
                self.gravity,
                significant(g),
                EARTH_GRAVITY_M_S2.start(),
                EARTH_GRAVITY_M_S2.end()
            )
        })
    }

    /// Checks values serde cannot: finiteness, signs, segment names, sensor consistency.
    pub fn validate(&self, file: &Path) -> Result<(), ConfigError> {
        let err = |key: &str, msg: String| Err(ConfigError::new(file, key, msg));
        if let Some(u) = &self.uncertainty {
            u.validate(file)?;
        }
        if let Some(m) = &self.marker_set {
            m.validate(file, "marker_set")?;
        }
        if self.preset == Some(presets::Preset::Theia3d) && self.poses.is_none() {
            return err(
                "preset",
                "\"theia3d\" has not been expanded into its [poses] table: read the file with SubjectFile::read or SubjectFile::from_toml".into(),
            );
        }
        if let Some(p) = &self.probing {
            p.validate(file, self)?;
        }
        if let Some(p) = &self.plug_in_gait {
            p.validate(file)?;
            if self.poses.is_some() {
                return err(
                    "plug_in_gait",
                    "[plug_in_gait] builds the segments from Plug-in Gait's markers and [poses] takes them from ROTATION signals: give one of them".into(),
                );
            }
            if self.probing.is_some() {
                return err(
                    "probing",
                    "Plug-in Gait builds its joint centres from markers and measurements: probed landmarks do not apply".into(),
                );
            }
        }
        for (key, v) in [("mass_kg", self.mass_kg), ("height_m", self.height_m)] {
            if !v.is_finite() || v <= 0.0 {
                return err(key, format!("{v} must be a finite positive number"));
            }
        }
        if self.height_m > MAX_STATURE_M {
            return err(
                "height_m",
                format!(
                    "{} m is not a human stature in metres (cm given?)",
                    self.height_m
                ),
            );
        }
        if self.height_m < MIN_STATURE_M {
            return err(
                "height_m",
                format!(
                    "{} m is not a human stature (a newborn measures about 0.5 m)",
                    self.height_m
                ),
            );
        }
        if let Some(a) = self.age_years
            && (!a.is_finite() || a < 0.0)
        {
            return err("age_years", format!("{a} must be finite and non-negative"));
        }
        if self.gravity.iter().any(|g| !g.is_finite()) {
            return err("gravity", "must be finite".into());
        }
        if !(MIN_BODY_MASS_KG..=MAX_BODY_MASS_KG).contains(&self.mass_kg) {
            return err(
                "mass_kg",
                format!(
                    "{} kg is not a human body mass ({MIN_BODY_MASS_KG}–{MAX_BODY_MASS_KG} kg; grams or pounds given?)",
                    self.mass_kg
                ),
            );
        }
        if self.processing.normalise && self.gravity.iter().all(|g| *g == 0.0) {
            return err(
                "processing.normalise",
                "body weight m·|g| is 0 with gravity = [0, 0, 0]: nothing to normalise by".into(),
            );
        }
        if let Some(e) = self.gravity_size_error(file) {
            return Err(e);
        }
        if self.sides.is_empty() {
            return err("sides", "name at least one side (r, l)".into());
        }
        if self.sides.len() == 2 && self.sides[0] == self.sides[1] {
            return err(
                "sides",
                format!(
                    "side '{}' is given twice (each arm is analysed once: [\"r\"], [\"l\"] or [\"r\", \"l\"])",
                    self.sides[0]
                ),
            );
        }
        if let Some(p) = &self.poses {
            use crate::vocabulary::SegmentKind as K;
            for &side in &self.sides {
                for kind in [K::UpperArm, K::Forearm] {
                    if let (None, key) = p.label(side, kind) {
                        return err(
                            key,
                            format!(
                                "side '{side}' is analysed from poses: name its {} signal (e.g. Theia3D's {}_{}_4X4)",
                                kind.name(),
                                side,
                                if kind == K::UpperArm { "uarm" } else { "larm" }
                            ),
                        );
                    }
                }
            }
        }
        // Both pose models: the shoulder centre comes with the trials' poses, and there is no
        // static calibration for the Monte Carlo bands to perturb.
        if self.posed_from_trials() {
            if self.processing.shoulder_centre == crate::config::ShoulderCentre::Score
                || self.processing.functional_trial.is_some()
            {
                return err(
                    "processing.shoulder_centre",
                    format!(
                        "with {} the shoulder centre comes from each trial (the upper arm pose's origin, or Plug-in Gait's chord from SHO): SCoRE and a functional trial do not apply",
                        self.pose_table()
                    ),
                );
            }
            if self.uncertainty.as_ref().is_some_and(|u| u.draws > 0) {
                return err(
                    "uncertainty.draws",
                    format!(
                        "the Monte Carlo bands perturb a static calibration, which an analysis with {} does not have: not available yet",
                        self.pose_table()
                    ),
                );
            }
        }
        self.validate_segments(file)?;
        self.validate_kinematics(file)?;
        if let Some(s) = &self.sensor {
            self.validate_sensor(s, file)?;
        }
        if let Some(u) = &self.processing.point_units
            && armdyn_c3d::units_to_metres(u).is_none()
        {
            return err(
                "processing.point_units",
                format!("unknown unit '{u}' (mm, cm or m)"),
            );
        }
        let lp = self.processing.lowpass_hz;
        if !lp.is_finite() || lp < 0.0 {
            return err(
                "processing.lowpass_hz",
                format!("{lp} must be positive (or 0: no filter)"),
            );
        }
        if lp > 0.0 && lp < MIN_LOWPASS_HZ {
            return err(
                "processing.lowpass_hz",
                format!(
                    "{lp} Hz would filter out the movement itself (arm movements carry 1–10 Hz; the lowest cutoff accepted is {MIN_LOWPASS_HZ} Hz, or 0: no filter)"
                ),
            );
        }
        for (key, v, what) in [
            (
                "processing.marker_outlier_mm",
                self.processing.marker_outlier_mm,
                "no outlier check",
            ),
            (
                "processing.max_residual_mm",
                self.processing.max_residual_mm,
                "no residual warning",
            ),
            (
                "processing.reject_residual_mm",
                self.processing.reject_residual_mm,
                "no frame rejected for its residual",
            ),
        ] {
            if !v.is_finite() || v < 0.0 {
                return err(key, format!("{v} must be positive (or 0: {what})"));
            }
        }
        let st = &self.static_pose;
        for (key, v) in [
            ("static.window_s", st.window_s),
            ("static.max_movement_mm", st.max_movement_mm),
            ("static.max_residual_mm", st.max_residual_mm),
        ] {
            if !v.is_finite() || v <= 0.0 {
                return err(key, format!("{v} must be a finite positive number"));
            }
        }
        if let Some([a, b]) = st.frames
            && a > b
        {
            return err(
                "static.frames",
                format!("[{a}, {b}]: the first frame comes after the last"),
            );
        }
        Ok(())
    }

    /// [`Self::validate`]'s `[segments.*]` rules: names, and explicit values that are finite,
    /// positive and physically possible.
    /// The `[kinematics]` rules: the chain's settings apply to the chain solver on markers.
    fn validate_kinematics(&self, file: &Path) -> Result<(), ConfigError> {
        use crate::config::{KinematicsConfig, Solver};
        let err = |key: &str, msg: String| Err(ConfigError::new(file, key, msg));
        let k = &self.kinematics;
        if let Some(m) = &self.model {
            if self.poses.is_some() || self.plug_in_gait.is_some() || self.probing.is_some() {
                return err(
                    "model",
                    "[model] takes the segments, joints and markers from the OpenSim model: [poses], [plug_in_gait] and [probing] do not apply".into(),
                );
            }
            if self.sides != [Side::Right] {
                return err(
                    "sides",
                    "an OpenSim model is analysed as one right arm: give sides = [\"r\"] (a left-arm model is not read yet)".into(),
                );
            }
            if k.joints != crate::config::JointDofs::default() || k.shoulder_translation {
                return err(
                    "kinematics.joints",
                    "with [model] the joints are the model's own; [kinematics.joints] and shoulder_translation do not apply".into(),
                );
            }
            if !m
                .ground_offset_m
                .iter()
                .all(|v| v.is_finite() && v.abs() <= 100.0)
            {
                return err(
                    "model.ground_offset_m",
                    "give the ground's origin in the lab in metres, each within 100 m".into(),
                );
            }
        }
        if k.solver == Solver::Segments && self.model.is_none() {
            let d = KinematicsConfig::default();
            if k.shoulder_translation
                || k.huber_mm != d.huber_mm
                || k.joints != d.joints
                || !k.weights.is_empty()
            {
                return err(
                    "kinematics.solver",
                    "shoulder_translation, huber_mm, [kinematics.joints] and [kinematics.weights] are the chain solver's settings: set solver = \"chain\" or remove them".into(),
                );
            }
            return Ok(());
        }
        if self.poses.is_some() || self.plug_in_gait.is_some() {
            return err(
                "kinematics.solver",
                "the chain solver fits markers to the calibrated segments of a static trial; with [poses] or [plug_in_gait] the poses come from the trials themselves".into(),
            );
        }
        if !(0.0..=100.0).contains(&k.huber_mm) {
            return err(
                "kinematics.huber_mm",
                format!(
                    "{} mm: give 0 (least squares) to 100 mm (a few times the markers' residuals)",
                    significant(k.huber_mm)
                ),
            );
        }
        for (joint, dofs) in [
            ("shoulder", &k.joints.shoulder),
            ("elbow", &k.joints.elbow),
            ("wrist", &k.joints.wrist),
        ] {
            let mut seen = dofs.clone();
            seen.sort();
            seen.dedup();
            if seen.len() != dofs.len() {
                return err(
                    &format!("kinematics.joints.{joint}"),
                    "an angle is listed twice: give each of \"fe\", \"aa\", \"rot\" at most once"
                        .into(),
                );
            }
        }
        for (name, w) in &k.weights {
            if !(w.is_finite() && *w >= 0.0) {
                return err(
                    &format!("kinematics.weights.{name}"),
                    format!("{}: a weight is a finite number ≥ 0", significant(*w)),
                );
            }
        }
        Ok(())
    }

    fn validate_segments(&self, file: &Path) -> Result<(), ConfigError> {
        let err = |key: &str, msg: String| Err(ConfigError::new(file, key, msg));
        for (name, seg) in &self.segments {
            let key = format!("segments.{name}");
            let Some((_, segment)) = parse_segment_key(name) else {
                return err(
                    &key,
                    "unknown segment: expected r_/l_ + upper_arm, forearm, hand or thorax".into(),
                );
            };
            seg.to_parameters(segment)
                .map_err(|e| ConfigError::new(file, &key, e.to_string()))?;
            if seg.mass_kg >= self.mass_kg {
                return err(
                    &format!("{key}.mass_kg"),
                    format!(
                        "{} kg is not less than the body mass ({} kg)",
                        seg.mass_kg, self.mass_kg
                    ),
                );
            }
            let com = Vector3::from(seg.com_m).norm();
            if com > self.height_m / 2.0 {
                return err(
                    &format!("{key}.com_m"),
                    format!(
                        "the centre of mass is {com:.3} m from the joint, more than half the subject's stature ({} m): metres are expected (mm given?)",
                        self.height_m
                    ),
                );
            }
        }
        Ok(())
    }

    /// [`Self::validate`]'s `[sensor]` rules: side, channels, scale or calibration, the
    /// required rotation, origin, CSV, bias window.
    fn validate_sensor(&self, s: &SensorConfig, file: &Path) -> Result<(), ConfigError> {
        let err = |key: &str, msg: String| Err(ConfigError::new(file, key, msg));
        if s.scale.is_some() && s.calibration.is_some() {
            return err(
                "sensor",
                "give either scale or calibration, not both".into(),
            );
        }
        let placements = [
            s.origin.is_some(),
            s.origin_m.is_some(),
            s.markers.is_some(),
        ];
        if placements.iter().filter(|p| **p).count() != 1 {
            return err(
                "sensor",
                "give exactly one of origin (a segment), origin_m (fixed in the lab) and markers (tracked)"
                    .into(),
            );
        }
        if let Some(o) = &s.origin {
            match parse_segment_key(o) {
                None => return err("sensor.origin", format!("unknown segment '{o}'")),
                Some((side, _)) if side != s.side => {
                    return err(
                        "sensor.origin",
                        format!("segment '{o}' is not on the sensor's side '{}'", s.side),
                    );
                }
                _ => {}
            }
        }
        if s.origin_m.is_some() && s.origin_offset_m.is_some() {
            return err(
                "sensor.origin_offset_m",
                "an offset applies to a segment origin, not to origin_m fixed in the lab".into(),
            );
        }
        if !self.sides.contains(&s.side) {
            return err(
                "sensor.side",
                format!("side '{}' is not among the analysed sides", s.side),
            );
        }
        for (i, c) in s.channels.iter().enumerate() {
            if let Some(j) = s.channels[..i].iter().position(|d| d == c) {
                const NAMES: [&str; 6] = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"];
                return err(
                    "sensor.channels",
                    format!(
                        "analog channel '{}' is given twice (for {} and {}): each of Fx Fy Fz Mx My Mz needs its own channel",
                        crate::input::escape_control(c),
                        NAMES[j],
                        NAMES[i]
                    ),
                );
            }
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !s.scale.as_ref().is_none_or(|v| finite(v))
            || !s
                .calibration
                .as_ref()
                .is_none_or(|m| m.iter().all(|r| finite(r)))
            || !s.origin_m.as_ref().is_none_or(|v| finite(v))
            || !s.origin_offset_m.as_ref().is_none_or(|v| finite(v))
        {
            return err(
                "sensor",
                "scale, calibration, origin_m and origin_offset_m must be finite".into(),
            );
        }
        if let Some(c) = &s.csv
            && (!c.rate_hz.is_finite() || c.rate_hz <= 0.0 || !c.time_offset_s.is_finite())
        {
            return err(
                "sensor.csv",
                "rate_hz must be positive and time_offset_s finite".into(),
            );
        }
        if !s.bias_seconds.is_finite() || s.bias_seconds < 0.0 {
            return err(
                "sensor.bias_seconds",
                "must be finite and non-negative".into(),
            );
        }
        let rotation = match s.stated_rotation() {
            Ok(r) => r,
            Err(m) => return err("sensor.rotation", m),
        };
        let r = Matrix3::from_fn(|i, j| rotation[i][j]);
        if !r.iter().all(|x| x.is_finite())
            || (r.transpose() * r - Matrix3::identity()).norm() > 1e-6
            || (r.determinant() - 1.0).abs() > 1e-6
        {
            return err("sensor.rotation", "must be a proper rotation matrix".into());
        }
        Ok(())
    }

    /// The subject's anthropometry.
    pub fn anthropometry(&self) -> Anthropometry {
        Anthropometry {
            mass_kg: self.mass_kg,
            height_m: self.height_m,
            sex: self.sex,
        }
    }

    /// Body segment parameters for `side` with `lengths`, from the table, with any explicit
    /// `[segments.*]` of that side replacing the table's values.
    pub fn body_segment_parameters(
        &self,
        side: Side,
        lengths: &SegmentLengths,
        file: &Path,
    ) -> Result<BodySegmentParameters, ConfigError> {
        let who = self.anthropometry();
        let mut bsp = armdyn_bsp::body_segment_parameters(self.bsp, &who, lengths)
            .map_err(|e| ConfigError::new(file, "bsp", format!("table {}: {e}", self.bsp)))?;
        for (name, seg) in &self.segments {
            if let Some((s, segment)) = parse_segment_key(name)
                && s == side
            {
                let key = format!("segments.{name}");
                let p = seg
                    .to_parameters(segment)
                    .map_err(|e| ConfigError::new(file, &key, e.to_string()))?;
                bsp.replace(segment, p, &who)
                    .map_err(|e| ConfigError::new(file, &key, e.to_string()))?;
            }
        }
        Ok(bsp)
    }
}

impl ExplicitSegment {
    fn to_parameters(&self, segment: Segment) -> Result<SegmentParameters, armdyn_bsp::BspError> {
        SegmentParameters::explicit_for(
            segment,
            self.mass_kg,
            Vector3::from(self.com_m),
            Matrix3::from_fn(|i, j| self.inertia_kgm2[i][j]),
        )
    }
}

/// The name of `known` closest to `name` (Levenshtein distance, case-insensitive) when it is
/// near enough to be a typo of it: at most half its length in edits (at least 2).
pub fn closest_name<'a>(name: &str, known: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let wanted = name.to_ascii_uppercase();
    known
        .into_iter()
        .map(|k| (strsim::levenshtein(&k.to_ascii_uppercase(), &wanted), k))
        .min()
        .filter(|(d, _)| *d <= (name.len() / 2).max(2))
        .map(|(_, k)| k)
}

/// `r_upper_arm` → (Right, UpperArm).
pub fn parse_segment_key(name: &str) -> Option<(Side, Segment)> {
    let (side, rest) = if let Some(r) = name.strip_prefix("r_") {
        (Side::Right, r)
    } else {
        (Side::Left, name.strip_prefix("l_")?)
    };
    let segment = match rest {
        "upper_arm" => Segment::UpperArm,
        "forearm" => Segment::Forearm,
        "hand" => Segment::Hand,
        "thorax" => Segment::Thorax,
        _ => return None,
    };
    Some((side, segment))
}

impl From<&armdyn_bsp::SegmentParameters> for crate::model::InertialParameters {
    fn from(p: &armdyn_bsp::SegmentParameters) -> Self {
        crate::model::InertialParameters {
            mass_kg: p.mass_kg,
            com_m: p.com_m,
            inertia_kgm2: p.inertia_kgm2,
        }
    }
}

impl From<&BodySegmentParameters> for ArmParameters {
    fn from(b: &BodySegmentParameters) -> Self {
        ArmParameters {
            upper_arm: (&b.upper_arm).into(),
            forearm: (&b.forearm).into(),
            hand: (&b.hand).into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<SubjectFile, ConfigError> {
        let p = Path::new("subject.toml");
        let s: SubjectFile = toml::from_str(text).map_err(|e| ConfigError::from_toml(p, &e))?;
        s.validate(p)?;
        Ok(s)
    }

    /// `[poses]`: each analysed side names its upper arm and forearm; SCoRE, a functional
    /// trial and Monte Carlo bands are refused; the axes default to Theia3D's.
    #[test]
    fn poses_tables_are_checked() {
        let base =
            "id = \"T\"\nmass_kg = 70.0\nheight_m = 1.75\nsex = \"male\"\nsides = [\"r\", \"l\"]\n";
        let arms = "[poses]\nr_upper_arm = \"r_uarm_4X4\"\nr_forearm = \"r_larm_4X4\"\nl_upper_arm = \"l_uarm_4X4\"\nl_forearm = \"l_larm_4X4\"\n";
        let s = parse(&format!("{base}{arms}")).unwrap();
        let p = s.poses.unwrap();
        assert_eq!(p.axes, PoseAxes::Theia3d);
        use crate::vocabulary::SegmentKind as K;
        assert_eq!(
            p.label(Side::Left, K::Forearm),
            (Some("l_larm_4X4"), "poses.l_forearm")
        );
        assert_eq!(p.label(Side::Right, K::Hand), (None, "poses.r_hand"));
        let e = parse(&format!(
            "{base}{}",
            arms.replace("l_forearm = \"l_larm_4X4\"\n", "")
        ))
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("poses.l_forearm") && e.contains("l_larm_4X4"),
            "{e}"
        );
        let e = parse(&format!(
            "{base}[processing]\nshoulder_centre = \"score\"\n{arms}"
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("SCoRE"), "{e}");
        let e = parse(&format!("{base}[uncertainty]\ndraws = 10\n{arms}"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("uncertainty.draws") && e.contains("[poses]"),
            "{e}"
        );
        let e = parse(&format!("{base}{arms}r_wrist = \"x\"\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("r_wrist"), "{e}");
        let e = parse(&format!("{base}{arms}axes = \"vicon\"\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("theia3d") && e.contains("isb"), "{e}");
    }

    const SPEC_EXAMPLE: &str = r#"
id = "S01"
mass_kg = 30.0
height_m = 1.35
sex = "male"
age_years = 9.5
sides = ["r"]
gravity = [0.0, 0.0, -9.81]
bsp = "de-leva"

[labels]
RGH = "Child01:RGH"

[segments.r_hand]
mass_kg = 0.18
com_m = [0.0, -0.04, 0.0]
inertia_kgm2 = [[2.1e-4, 0.0, 0.0], [0.0, 1.0e-4, 0.0], [0.0, 0.0, 1.7e-4]]

[sensor]
side = "r"
channels = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
scale = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
rotation = [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]
origin = "r_hand"
origin_offset_m = [0.0, -0.05, 0.02]
reports = "force_on_hand"
bias_seconds = 1.0

[processing]
lowpass_hz = 6.0
"#;

    #[test]
    fn the_spec_example_parses() {
        let s = parse(SPEC_EXAMPLE).unwrap();
        assert_eq!(s.labels["RGH"], "Child01:RGH");
        assert_eq!(
            s.sensor.as_ref().unwrap().reports,
            SensorReports::ForceOnHand
        );
        let bsp = s
            .body_segment_parameters(
                Side::Right,
                &SegmentLengths::from_stature(1.35, Sex::Male).unwrap(),
                Path::new("s"),
            )
            .unwrap();
        assert_eq!(bsp.hand.mass_kg, 0.18);
    }

    #[test]
    fn unknown_key_is_named() {
        let e = parse(&SPEC_EXAMPLE.replace("age_years", "age_yeras")).unwrap_err();
        assert!(e.to_string().starts_with("subject.toml:"), "{e}");
        assert!(e.to_string().contains("age_yeras"), "{e}");
        let e = parse(&SPEC_EXAMPLE.replace("lowpass_hz", "lowpas_hz")).unwrap_err();
        assert!(e.to_string().contains("lowpas_hz"), "{e}");
    }

    #[test]
    fn bad_values_are_named() {
        let e = parse(&SPEC_EXAMPLE.replace("mass_kg = 30.0", "mass_kg = -30.0")).unwrap_err();
        assert_eq!(e.key, "mass_kg");
        let e = parse(&SPEC_EXAMPLE.replace("mass_kg = 0.18", "mass_kg = -0.18")).unwrap_err();
        assert_eq!(e.key, "segments.r_hand", "{e}");
        assert!(e.message.contains("mass"), "{e}");
        let e = parse(&SPEC_EXAMPLE.replace("height_m = 1.35", "height_m = 135")).unwrap_err();
        assert!(e.message.contains("cm given"), "{e}");
        let e = parse(&SPEC_EXAMPLE.replace("[segments.r_hand]", "[segments.r_foot]")).unwrap_err();
        assert_eq!(e.key, "segments.r_foot");
        let e =
            parse(&SPEC_EXAMPLE.replace("origin = \"r_hand\"", "origin = \"l_hand\"")).unwrap_err();
        assert_eq!(e.key, "sensor.origin", "{e}");
        let e = parse(&SPEC_EXAMPLE.replace("scale = [1.0, 1.0", "scale = [nan, 1.0")).unwrap_err();
        assert_eq!(e.key, "sensor", "{e}");
        let e = parse(&SPEC_EXAMPLE.replace("side = \"r\"\nchannels", "side = \"l\"\nchannels"))
            .unwrap_err();
        assert!(e.key.starts_with("sensor"), "{e}");
        let e = parse(&SPEC_EXAMPLE.replace("lowpass_hz = 6.0", "lowpass_hz = nan")).unwrap_err();
        assert_eq!(e.key, "processing.lowpass_hz");
    }

    #[test]
    fn a_sensor_is_placed_exactly_once() {
        let tracked = SPEC_EXAMPLE.replace(
            "origin = \"r_hand\"",
            "markers = [\"FT1\", \"FT2\", \"FT3\"]",
        );
        let s = parse(&tracked).unwrap();
        assert_eq!(s.sensor.unwrap().markers.unwrap()[2], "FT3");
        // Without `rotation`: an error naming the key and what to state, for a sensor in the
        // lab or on a segment (the sensor → lab rotation) and a tracked one (its mounting).
        let no_rotation = |t: &str| {
            let t = t.replace(
                "rotation = [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]\n",
                "",
            );
            parse(&t).unwrap_err()
        };
        let e = no_rotation(SPEC_EXAMPLE);
        assert_eq!(e.key, "sensor.rotation");
        assert!(
            e.message.contains("sensor → lab rotation") && e.message.contains("no default"),
            "{e}"
        );
        let e = no_rotation(&tracked);
        assert_eq!(e.key, "sensor.rotation");
        assert!(e.message.contains("mounting on its markers' frame"), "{e}");
        let both = SPEC_EXAMPLE.replace(
            "origin = \"r_hand\"",
            "origin = \"r_hand\"\nmarkers = [\"FT1\", \"FT2\", \"FT3\"]",
        );
        let e = parse(&both).unwrap_err();
        assert!(
            e.key == "sensor" && e.message.contains("exactly one"),
            "{e}"
        );
        let none = SPEC_EXAMPLE.replace("origin = \"r_hand\"\n", "");
        assert!(parse(&none).unwrap_err().message.contains("exactly one"));
    }
}

//! The configuration layer: the tables of the subject file that algorithm modules read
//! (tracking options, the shoulder-centre method, `[uncertainty]`, `[probing]`,
//! `[plug_in_gait]`, a sensor's CSV), defined here beside the subject schema
//! ([`crate::subject`]) so that the schema does not import the algorithms. Their behaviour
//! (checks, derived values) stays with the algorithm that uses them, in `impl` blocks there;
//! the old paths re-export them.

use armdyn_bsp::Table;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Force data from a separate CSV file (e.g. an instrumented wheelchair wheel).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ForceCsv {
    /// The file, relative to the trial's folder; `{trial}` stands for the trial's file stem.
    pub file: String,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// 0-based columns of Fx, Fy, Fz.
    pub force_columns: [usize; 3],
    /// 0-based columns of Mx, My, Mz about the sensor origin; absent: a pure force there.
    #[serde(default)]
    pub moment_columns: Option<[usize; 3]>,
    /// The sensor's clock at the trial's first frame is `−time_offset_s`: sample time
    /// `t_sensor = t_trial − time_offset_s` (synchronisation).
    #[serde(default)]
    pub time_offset_s: f64,
    /// Lines to skip before the numbers.
    #[serde(default)]
    pub header_rows: usize,
    /// 0-based column of the sample times, s (absent: sample `i` is at `i / rate_hz`). Times
    /// must strictly increase at `rate_hz`; they are then the sensor's clock.
    #[serde(default)]
    pub time_column: Option<usize>,
}

/// How the segments' poses are found from their markers (`[kinematics] solver`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Solver {
    /// Each segment fitted on its own (six degrees of freedom per segment, CAST;
    /// Cappozzo et al. 1995).
    #[default]
    Segments,
    /// All segments of an arm at once, with joint models (global optimisation, Lu &
    /// O'Connor 1999; OpenSim's inverse kinematics): [`crate::kinematics::chain`].
    Chain,
}

/// A rotational degree of freedom of a joint, named by its angle (docs/conventions.md §3.1):
/// about the proximal segment's Z (flexion), the floating X (abduction, carrying angle, wrist
/// deviation) and the distal segment's Y (axial rotation, pronation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Dof {
    /// Flexion–extension, about Z.
    Fe,
    /// Abduction–adduction, carrying angle or deviation, about X.
    Aa,
    /// Axial rotation or pronation–supination, about Y.
    Rot,
}

impl Dof {
    /// The angle's name in column headers: `fe`, `aa`, `rot`.
    pub fn name(self) -> &'static str {
        match self {
            Dof::Fe => "fe",
            Dof::Aa => "aa",
            Dof::Rot => "rot",
        }
    }
}

/// The degrees of freedom of the chain's joints (`[kinematics.joints]`): the angles left
/// free; the others are held at their static-trial values.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct JointDofs {
    /// Humerothoracic joint; all three (the default) is a ball joint about the calibrated
    /// shoulder centre.
    #[serde(default = "all_dofs")]
    pub shoulder: Vec<Dof>,
    /// Elbow: flexion and pronation by default, the carrying angle fixed.
    #[serde(default = "elbow_dofs")]
    pub elbow: Vec<Dof>,
    /// Wrist: flexion and deviation by default.
    #[serde(default = "wrist_dofs")]
    pub wrist: Vec<Dof>,
}

impl Default for JointDofs {
    fn default() -> Self {
        JointDofs {
            shoulder: all_dofs(),
            elbow: elbow_dofs(),
            wrist: wrist_dofs(),
        }
    }
}

fn all_dofs() -> Vec<Dof> {
    vec![Dof::Fe, Dof::Aa, Dof::Rot]
}
fn elbow_dofs() -> Vec<Dof> {
    vec![Dof::Fe, Dof::Rot]
}
fn wrist_dofs() -> Vec<Dof> {
    vec![Dof::Fe, Dof::Aa]
}

/// The `[kinematics]` table: which solver finds the poses, and the chain's settings.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct KinematicsConfig {
    /// `"segments"` (default) or `"chain"`.
    #[serde(default)]
    pub solver: Solver,
    /// The chain's humerothoracic centre may translate (three more unknowns, in the thorax's
    /// axes): the shoulder girdle moves it.
    #[serde(default)]
    pub shoulder_translation: bool,
    /// Huber's threshold of the chain's marker loss, mm: a marker further than this from
    /// where the chain puts it pulls with a bounded force; 0 is plain least squares (as
    /// OpenSim's inverse kinematics).
    #[serde(default = "default_huber_mm")]
    pub huber_mm: f64,
    /// The chain's joints' degrees of freedom.
    #[serde(default)]
    pub joints: JointDofs,
    /// Per-marker weights of the chain's cost (canonical names, as in `[labels]`); 1 where
    /// absent.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub weights: BTreeMap<String, f64>,
}

impl Default for KinematicsConfig {
    fn default() -> Self {
        KinematicsConfig {
            solver: Solver::Segments,
            shoulder_translation: false,
            huber_mm: default_huber_mm(),
            joints: JointDofs::default(),
            weights: BTreeMap::new(),
        }
    }
}

fn default_huber_mm() -> f64 {
    10.0
}

/// An OpenSim model as the subject (`[model]`): its bodies, joints, markers and inertial
/// parameters, and which of its bodies are armdyn's segments (docs/conventions.md §3.3).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// The `.osim` file, relative to the subject file.
    pub osim: std::path::PathBuf,
    /// The body that is the upper arm.
    pub upper_arm: String,
    /// The body that is the forearm.
    pub forearm: String,
    /// The body that is the hand (absent: the forearm's body carries the hand, as arm26's
    /// `r_ulna_radius_hand`; the wrist then transmits only the external load).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hand: Option<String>,
    /// The body that is the thorax (absent: no shoulder angles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thorax: Option<String>,
    /// Where the model's ground origin lies in the trials' lab frame, m (its axes are the
    /// lab's): the markers are taken relative to it.
    #[serde(default, skip_serializing_if = "is_zero3")]
    pub ground_offset_m: [f64; 3],
    /// What `[processing] lowpass_hz` low-passes for this subject.
    #[serde(default)]
    pub filter: ModelFilter,
}

/// What a `[model]` subject's low-pass filter (`[processing] lowpass_hz`) acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelFilter {
    /// The markers, before the chain tracks them (armdyn's filter, as for every subject).
    #[default]
    Markers,
    /// The model's coordinates, after the chain tracks the unfiltered markers, as OpenSim's
    /// Inverse Dynamics Tool filters them (`lowpass_cutoff_frequency_for_coordinates`:
    /// [`armdyn_signal::OpenSimLowPass`]), so that a lab reproduces OpenSim's IK → ID.
    Opensim,
}

fn is_zero3(v: &[f64; 3]) -> bool {
    *v == [0.0; 3]
}

/// Tracking options (from the subject file's `[processing]` and `[kinematics]`).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingOptions {
    /// Effective low-pass cutoff of the zero-lag Butterworth filter, Hz; 0 disables filtering.
    pub lowpass_hz: f64,
    /// Longest marker gap filled by a cubic where the rigid-body fill cannot be used (fewer
    /// than 3 other markers of the cluster visible), frames.
    pub max_gap_frames: usize,
    /// A marker whose distance to another marker of its cluster differs from the calibrated
    /// one by more than this is an outlier in that frame (left out and filled), m; 0 disables
    /// the check.
    pub outlier_m: f64,
    /// A frame whose fit residual (RMS over the segment's markers) exceeds this is named in
    /// a [`crate::warning::WarningKind::TrackingResidual`] warning, m; 0 disables the warning.
    pub warn_residual_m: f64,
    /// A frame whose fit residual exceeds this gets no pose (no rigid body fits the markers
    /// there), m; 0 disables the rejection.
    pub reject_residual_m: f64,
    /// The chain solver's settings (`None`: each segment on its own).
    pub chain: Option<KinematicsConfig>,
    /// Cutoff of OpenSim's coordinate filter ([`armdyn_signal::OpenSimLowPass`]) applied to
    /// a model's coordinates after tracking, Hz; 0: none (`[model] filter = "opensim"` sets
    /// it to `lowpass_hz` and `lowpass_hz`, the markers' filter, to 0).
    pub coordinate_lowpass_hz: f64,
}

impl Default for TrackingOptions {
    fn default() -> Self {
        TrackingOptions {
            lowpass_hz: 6.0,
            max_gap_frames: 10,
            outlier_m: 0.020,
            warn_residual_m: 0.010,
            reject_residual_m: 0.025,
            chain: None,
            coordinate_lowpass_hz: 0.0,
        }
    }
}

/// How the shoulder (glenohumeral) joint centre is found in the static trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShoulderCentre {
    /// `GH` if present, else the midpoint of `SHA` and `SHP`.
    #[default]
    Auto,
    /// The `GH` marker (a virtual or digitised landmark).
    Marker,
    /// The midpoint of the anterior and posterior shoulder markers `SHA`, `SHP`.
    Midpoint,
    /// The functional SCoRE method over a movement trial
    /// ([`crate::kinematics::calibration::calibrate_score`]).
    Score,
}

/// The `[uncertainty]` table of the subject file: the Monte Carlo draws and their spreads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UncertaintyConfig {
    /// Draws per trial (0: no uncertainty bands; `analyze --uncertainty N` overrides it).
    #[serde(default)]
    pub draws: usize,
    /// The seed: the same seed gives the same bands.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// SD of the glenohumeral centre's displacement per lab axis, mm.
    #[serde(default = "default_gh_sd")]
    pub gh_sd_mm: f64,
    /// SD of the elbow centre's displacement per lab axis, mm.
    #[serde(default = "default_ejc_sd")]
    pub ejc_sd_mm: f64,
    /// SD of the wrist centre's displacement per lab axis, mm.
    #[serde(default = "default_wjc_sd")]
    pub wjc_sd_mm: f64,
    /// Half-width of the uniform draw of the low-pass cutoff around the chosen one, Hz.
    #[serde(default = "default_cutoff_half_width")]
    pub cutoff_half_width_hz: f64,
    /// Add marker noise at the measured tracking residual.
    #[serde(default = "default_true")]
    pub marker_noise: bool,
    /// The BSP tables drawn from, uniformly (empty: the subject's table only, no BSP spread).
    #[serde(default = "default_tables")]
    pub bsp_tables: Vec<Table>,
    /// One-at-a-time draws per source for the decomposition (default: a fifth of `draws`, at
    /// least 20; 0: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decomposition_draws: Option<usize>,
}

fn default_seed() -> u64 {
    1
}
fn default_gh_sd() -> f64 {
    5.0
}
fn default_ejc_sd() -> f64 {
    2.5
}
fn default_wjc_sd() -> f64 {
    2.5
}
fn default_cutoff_half_width() -> f64 {
    1.0
}
fn default_true() -> bool {
    true
}
fn default_tables() -> Vec<Table> {
    vec![
        Table::DeLeva,
        Table::ZatsiorskySeluyanovScaled,
        Table::Dumas2007,
    ]
}

impl Default for UncertaintyConfig {
    fn default() -> Self {
        UncertaintyConfig {
            draws: 0,
            seed: default_seed(),
            gh_sd_mm: default_gh_sd(),
            ejc_sd_mm: default_ejc_sd(),
            wjc_sd_mm: default_wjc_sd(),
            cutoff_half_width_hz: default_cutoff_half_width(),
            marker_noise: true,
            bsp_tables: default_tables(),
            decomposition_draws: None,
        }
    }
}

/// The `[probing]` table of the subject file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbingConfig {
    /// A named probe of [`PRESETS`](crate::kinematics::probe::PRESETS) (or `probe_markers`,
    /// not both).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probe: Option<String>,
    /// The probe's markers: label → position in the probe's frame, m, tip at the origin.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub probe_markers: BTreeMap<String, [f64; 3]>,
    /// Landmark (canonical name, e.g. `REM`) → its probing trial, relative to the subject
    /// file.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub landmarks: BTreeMap<String, String>,
    /// The shortest still part, s.
    #[serde(default = "default_window_s")]
    pub window_s: f64,
    /// Warn when the tip moves more than this from its mean, relative to the cluster, over
    /// the stillest window, mm.
    #[serde(default = "default_max_tip_motion_mm")]
    pub max_tip_motion_mm: f64,
    /// Warn when the probe's (or the cluster's) rigid fit has a mean RMS residual above this
    /// over the still part, mm.
    #[serde(default = "default_max_fit_residual_mm")]
    pub max_fit_residual_mm: f64,
}

fn default_window_s() -> f64 {
    0.5
}
fn default_max_tip_motion_mm() -> f64 {
    2.0
}
fn default_max_fit_residual_mm() -> f64 {
    1.0
}

impl ProbingConfig {
    /// A table naming the probe `name` of
    /// [`PRESETS`](crate::kinematics::probe::PRESETS), no landmarks yet, the defaults
    /// elsewhere.
    pub fn named(name: &str) -> Self {
        ProbingConfig {
            probe: Some(name.to_string()),
            probe_markers: BTreeMap::new(),
            landmarks: BTreeMap::new(),
            window_s: default_window_s(),
            max_tip_motion_mm: default_max_tip_motion_mm(),
            max_fit_residual_mm: default_max_fit_residual_mm(),
        }
    }
}

/// The `[plug_in_gait]` table: Plug-in Gait's subject measurements, mm (Vicon's own unit for
/// them). A value the trial's C3D `PROCESSING` group holds is taken from there.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlugInGaitConfig {
    /// Marker diameter, mm (PROCESSING `MarkerDiameter`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub marker_diameter_mm: Option<f64>,
    /// Right shoulder offset: the vertical distance from the glenohumeral centre to the
    /// acromioclavicular marker RSHO, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_shoulder_offset_mm: Option<f64>,
    /// Right elbow width: between the humeral epicondyles, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_elbow_width_mm: Option<f64>,
    /// Right wrist width: the wrist's thickness (anterior–posterior) where the wrist bar is
    /// attached, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_wrist_width_mm: Option<f64>,
    /// Right hand thickness: between the dorsal and palmar surfaces at the metacarpal heads,
    /// mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_hand_thickness_mm: Option<f64>,
    /// Left shoulder offset, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub l_shoulder_offset_mm: Option<f64>,
    /// Left elbow width, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub l_elbow_width_mm: Option<f64>,
    /// Left wrist width, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub l_wrist_width_mm: Option<f64>,
    /// Left hand thickness, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub l_hand_thickness_mm: Option<f64>,
    /// Each frame's segment lengths (the joint-centre distances SJC–EJC, EJC–WJC, WJC–hand
    /// centre, which Plug-in Gait's construction lets vary) scale the segments' COM distance
    /// (and inertia, as the length squared) in that frame, as Nexus does; `false` (default):
    /// one length per segment, the median, a rigid segment.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub per_frame_lengths: bool,
}

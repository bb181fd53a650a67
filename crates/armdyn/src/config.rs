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

/// Tracking options (from the subject file's `[processing]`).
#[derive(Debug, Clone, Copy, PartialEq)]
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
}

impl Default for TrackingOptions {
    fn default() -> Self {
        TrackingOptions {
            lowpass_hz: 6.0,
            max_gap_frames: 10,
            outlier_m: 0.020,
            warn_residual_m: 0.010,
            reject_residual_m: 0.025,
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

//! The virtual lab (`armdyn synth`): a virtual subject performs a prescribed movement through
//! the simulation model, and armdyn writes what a real lab would record — a static C3D with
//! landmarks and clusters, a dynamic C3D with clusters only and the force/torque sensor's
//! analog channels (in the sensor frame, with bias and noise, docs/conventions.md §6), the `subject.toml`
//! (docs/conventions.md §9) — and the truth: joint angles and net loads (docs/conventions.md §8) from the exact motion.
//!
//! Markers sit at fixed places in the ISB segment frames, scaled with stature; the static
//! pose is the anatomical position (every joint angle 0). Noise is Gaussian, per coordinate,
//! seeded (deterministic). `[soft_tissue] amplitude_mm` makes the arm's cluster markers slide
//! on their bones with the joint angles ([`SoftTissue`]), so that the tracking can be judged
//! against a known truth under skin motion: at 10 mm the segment-wise tracking's elbow axial
//! rotation is 10.9° RMS off and the elbow moment 17 % of its peak (test
//! `soft_tissue_artefact_reaches_the_angles_and_loads`).

use crate::dynamics::arm_inverse_dynamics;
use crate::forward::{
    ChainGeometry, ChainTrajectory, JointMotion, ThoraxMotion, simulate_chain_with_thorax,
};
use crate::kinematics::calibration::{canonical, side_letter};
use crate::kinematics::{Mirror, SegmentKind};
use crate::model::{ArmLoads, ArmParameters, ExternalWrench, Side};
use crate::profile::Profile;
use crate::rotation::Sequence;
use crate::simulate::{ExternalForceConfig, JointProfiles, LengthOverrides, upright_thorax};
use crate::subject::{ConfigError, SensorConfig, SensorReports, SubjectFile};
use armdyn_bsp::SegmentLengths;
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The virtual lab's configuration (TOML, every key optional, unknown keys rejected).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynthConfig {
    /// The subject (written to `subject.toml`).
    #[serde(default = "SubjectFile::default_child")]
    pub subject: SubjectFile,
    /// The moving arm.
    #[serde(default = "right")]
    pub side: Side,
    /// Marker frame rate, Hz.
    #[serde(default = "rate")]
    pub point_rate_hz: f64,
    /// Dynamic trial duration, s.
    #[serde(default = "duration")]
    pub duration_s: f64,
    /// Static trial duration, s.
    #[serde(default = "one")]
    pub static_s: f64,
    /// Internal rotation of the shoulder, degrees (added to the rotation profile).
    #[serde(default)]
    pub iro_deg: f64,
    /// Segment lengths overriding those from stature.
    #[serde(default)]
    pub lengths: LengthOverrides,
    /// Shoulder Z-X-Y profiles; default flexion 0 → 150 → 0° over 4 s after a 1 s rest.
    #[serde(default = "seed_shoulder")]
    pub shoulder: JointProfiles,
    /// Elbow profiles.
    #[serde(default)]
    pub elbow: JointProfiles,
    /// Wrist profiles.
    #[serde(default)]
    pub wrist: JointProfiles,
    /// Thorax placement and sway.
    #[serde(default)]
    pub thorax: SynthThorax,
    /// Standard deviation of the marker noise per coordinate, mm.
    #[serde(default)]
    pub marker_noise_mm: f64,
    /// Seed of the noise.
    #[serde(default = "seed")]
    pub seed: u64,
    /// Prefix of every label, e.g. `"Child01:"` (Vicon subject prefix).
    #[serde(default)]
    pub label_prefix: String,
    /// Marker gaps to punch into the dynamic trial.
    #[serde(default)]
    pub gaps: Vec<GapSpec>,
    /// The force/torque sensor at the hand (none if absent).
    #[serde(default = "default_sensor")]
    pub sensor: Option<SynthSensor>,
    /// Soft-tissue artefact of the cluster markers (none if absent).
    #[serde(default)]
    pub soft_tissue: Option<SoftTissue>,
}

/// Soft-tissue artefact: each cluster marker of the upper arm, forearm and hand slides on its
/// bone as a smooth function of the joint proximal to its segment (shoulder, elbow, wrist).
///
/// With `φ` the joint's rotation vector (rad, in the proximal segment's axes; zero in the
/// static trial's anatomical position, so the calibration sees the markers where they are
/// fixed), marker `m` is displaced in its segment's frame by
/// `d_m = amplitude · Σₖ e_{m,k} · sin(φₖ / 2)`, where `e_{m,k}` are unit directions drawn per
/// marker and axis from `seed`: a rotation of 180° about one axis moves every marker by
/// `amplitude_mm`, a flexion of 90° by 0.71 × `amplitude_mm`. The markers of one cluster move
/// differently (the cluster deforms) and all of them move (it also slides as a whole), as skin
/// does over a bone (Leardini et al. 2005, Gait Posture 21:212; Dumas et al. 2014, J Biomech
/// 47:476, model it as a function of the joint angles too). Landmarks, the thorax cluster and
/// a tracked sensor's markers are rigid.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SoftTissue {
    /// The displacement a 180° rotation about one joint axis gives, mm (0–50).
    pub amplitude_mm: f64,
}

/// The largest soft-tissue amplitude accepted, mm: the largest artefacts measured on the
/// upper limb reach 30–40 mm (Cutti et al. 2005, humerus at 130° elevation).
pub const MAX_SOFT_TISSUE_MM: f64 = 50.0;

fn right() -> Side {
    Side::Right
}
fn rate() -> f64 {
    100.0
}
fn duration() -> f64 {
    5.5
}
fn one() -> f64 {
    1.0
}
fn seed() -> u64 {
    1
}
fn seed_shoulder() -> JointProfiles {
    JointProfiles {
        fe: Profile::Cosine {
            from_deg: 0.0,
            to_deg: 150.0,
            period_s: 4.0,
            start_s: 1.0,
        },
        ..JointProfiles::default()
    }
}
fn default_sensor() -> Option<SynthSensor> {
    Some(SynthSensor::default())
}

/// Thorax placement and sinusoidal sway.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynthThorax {
    /// IJ in the lab, m.
    #[serde(default = "thorax_position")]
    pub position_m: [f64; 3],
    /// Z-X-Y tilt from upright (facing lab +X, lab Z up), degrees.
    #[serde(default)]
    pub tilt_deg: [f64; 3],
    /// Sway amplitude per Z-X-Y angle, degrees.
    #[serde(default)]
    pub sway_deg: [f64; 3],
    /// Sway period, s.
    #[serde(default = "sway_period")]
    pub sway_period_s: f64,
}

fn thorax_position() -> [f64; 3] {
    [0.0, 0.0, 1.1]
}
fn sway_period() -> f64 {
    2.5
}

impl Default for SynthThorax {
    fn default() -> Self {
        toml::from_str("").expect("defaults")
    }
}

/// A gap: `marker` (canonical name, e.g. `RUA1`) missing for `frames` frames from `start_frame`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GapSpec {
    /// Canonical marker name.
    pub marker: String,
    /// First missing frame (0-based).
    pub start_frame: usize,
    /// Number of missing frames.
    pub frames: usize,
}

/// The virtual force/torque sensor.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynthSensor {
    /// Analog rate, Hz (an integer multiple of the point rate).
    #[serde(default = "analog_rate")]
    pub analog_rate_hz: f64,
    /// The load on the hand in the lab, applied after the rest (ramped in over 0.5 s when
    /// `rest_s` > 0).
    #[serde(default = "robot_force")]
    pub force: ExternalForceConfig,
    /// Load-free rest at the start (bias estimation), s.
    #[serde(default = "one")]
    pub rest_s: f64,
    /// Channel offsets added (N, N, N, N·m, N·m, N·m); only when `rest_s` > 0, since the
    /// analysis estimates them over that rest.
    #[serde(default = "bias")]
    pub bias: [f64; 6],
    /// Noise standard deviation of the force channels, N.
    #[serde(default)]
    pub force_noise_n: f64,
    /// Noise standard deviation of the moment channels, N·m.
    #[serde(default)]
    pub moment_noise_nm: f64,
    /// Sensor → lab rotation of the simulated sensor (default diag(−1, −1, 1), the original study's);
    /// the lab's `subject.toml` states it (a subject file's `[sensor]` requires it).
    #[serde(default = "sensor_rotation")]
    pub rotation: [[f64; 3]; 3],
    /// Sensor origin in the hand frame, m (default the hand's end point).
    #[serde(default)]
    pub origin_offset_m: Option<[f64; 3]>,
    /// The sensor is fixed to the hand and tracked by three markers on it (`FT1` at its origin,
    /// `FT2` 5 cm along the hand's X axis, `FT3` 5 cm along its Y axis; `R`/`L` prefixed like
    /// the arm's markers): it turns with the hand, `rotation` is then the sensor → marker-frame
    /// mounting, and the subject file names the markers (`[sensor] markers`) instead of a
    /// segment.
    #[serde(default)]
    pub tracked: bool,
}

/// The tracked sensor's markers in the sensor frame, m.
const SENSOR_MARKERS: [(&str, [f64; 3]); 3] = [
    ("FT1", [0.0, 0.0, 0.0]),
    ("FT2", [0.05, 0.0, 0.0]),
    ("FT3", [0.0, 0.05, 0.0]),
];

fn analog_rate() -> f64 {
    1000.0
}
fn robot_force() -> ExternalForceConfig {
    ExternalForceConfig::Constant {
        force_n: [4.0, 0.0, 6.0],
        moment_nm: [0.0, 0.0, 0.0],
    }
}
fn bias() -> [f64; 6] {
    [1.5, -0.8, 2.0, 0.05, -0.03, 0.02]
}
fn sensor_rotation() -> [[f64; 3]; 3] {
    [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]
}

impl Default for SynthSensor {
    fn default() -> Self {
        toml::from_str("").expect("defaults")
    }
}

impl Default for SynthConfig {
    fn default() -> Self {
        toml::from_str("").expect("the empty configuration is valid")
    }
}

/// Memory per marker frame of the virtual lab (measured peak about 2 kB with the default
/// marker set, with a margin), bytes.
pub const SYNTH_BYTES_PER_FRAME: f64 = 2500.0;
/// Memory per analog sample time of the sensor's 6 channels (measured about 94 bytes: the
/// channels in f64, their C3D copy in f32, with a margin), bytes.
pub const SYNTH_BYTES_PER_ANALOG_SAMPLE: f64 = 110.0;

impl SynthConfig {
    /// Reads a configuration file.
    pub fn read(path: &Path) -> Result<Self, ConfigError> {
        let text = crate::input::read_config(path, "synth configuration")
            .map_err(crate::vocabulary::ConfigError::from_input)?;
        toml::from_str(&text).map_err(|e| ConfigError::from_toml(path, &e))
    }
}

/// A marker of the virtual subject: canonical name, segment, local position.
#[derive(Debug, Clone, PartialEq)]
pub struct VirtualMarker {
    /// Canonical name (`RUA1`, `IJ`).
    pub name: String,
    /// The segment it is fixed to.
    pub segment: SegmentKind,
    /// Position in the segment's anatomical frame, m.
    pub local: Vector3<f64>,
    /// Written in the dynamic trial too (clusters), or only in the static one (landmarks).
    pub dynamic: bool,
}

/// The marker set of one arm and the thorax, scaled by stature and segment lengths.
pub fn marker_set(
    side: Side,
    height_m: f64,
    gh_in_thorax: &Vector3<f64>,
    lengths: &SegmentLengths,
) -> Vec<VirtualMarker> {
    let k = height_m / 1.75;
    let v = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
    let (lu, lf, lh) = (lengths.upper_arm_m, lengths.forearm_m, lengths.hand_m);
    let gh = *gh_in_thorax;
    let mut m = Vec::new();
    let mut add = |kind: SegmentKind, name: &str, local: Vector3<f64>, dynamic: bool| {
        m.push(VirtualMarker {
            name: canonical(side, kind, name),
            segment: kind,
            local,
            dynamic,
        });
    };
    use SegmentKind::*;
    // Thorax landmarks (their frame is exactly the thorax frame) and a 3-marker cluster.
    add(Thorax, "IJ", v(0.0, 0.0, 0.0), false);
    add(Thorax, "PX", v(0.02, -0.17, 0.0) * k, false);
    add(Thorax, "C7", v(-0.10, 0.04, 0.0) * k, false);
    add(Thorax, "T8", v(-0.12, -0.15, 0.0) * k, false);
    add(Thorax, "TH1", v(0.03, -0.08, 0.06) * k, true);
    add(Thorax, "TH2", v(0.03, -0.09, -0.06) * k, true);
    add(Thorax, "TH3", v(-0.13, -0.05, 0.01) * k, true);
    // Clavicle (fixed to the thorax in this model): SC, AC and a cluster, in the thorax frame
    // converted below to the clavicle frame.
    let sc = v(0.01, -0.01, 0.02) * k;
    let ac = gh + v(0.0, 0.04, 0.0) * k;
    // Upper arm, forearm and hand: landmarks where the ISB frames need them, clusters off-axis.
    add(UpperArm, "GH", v(0.0, 0.0, 0.0), false);
    add(UpperArm, "SHA", v(0.045, 0.0, 0.0) * k, false);
    add(UpperArm, "SHP", v(-0.045, 0.0, 0.0) * k, false);
    add(UpperArm, "EL", v(0.0, -lu, 0.035 * k), false);
    add(UpperArm, "EM", v(0.0, -lu, -0.035 * k), false);
    add(UpperArm, "UA1", v(0.025 * k, -0.35 * lu, 0.045 * k), true);
    add(UpperArm, "UA2", v(-0.02 * k, -0.5 * lu, 0.05 * k), true);
    add(UpperArm, "UA3", v(0.01 * k, -0.7 * lu, 0.04 * k), true);
    add(UpperArm, "UA4", v(0.04 * k, -0.55 * lu, 0.01 * k), true);
    add(Forearm, "RS", v(0.0, -lf, 0.03 * k), false);
    add(Forearm, "US", v(0.0, -lf, -0.03 * k), false);
    add(Forearm, "FA1", v(0.03 * k, -0.3 * lf, 0.02 * k), true);
    add(Forearm, "FA2", v(0.035 * k, -0.55 * lf, -0.01 * k), true);
    add(Forearm, "FA3", v(0.025 * k, -0.75 * lf, 0.025 * k), true);
    add(Hand, "MH2", v(0.0, -lh, 0.025 * k), false);
    add(Hand, "MH5", v(0.0, -lh, -0.025 * k), false);
    add(Hand, "HA1", v(-0.02 * k, -0.4 * lh, 0.015 * k), true);
    add(Hand, "HA2", v(-0.025 * k, -0.6 * lh, -0.015 * k), true);
    add(Hand, "HA3", v(-0.015 * k, -0.8 * lh, 0.01 * k), true);
    // Clavicle frame from SC, AC and the thorax Y axis (identity thorax here).
    let cf =
        crate::kinematics::frames::clavicle(&sc, &ac, &Vector3::y()).expect("clavicle geometry");
    let to_cl = |p: Vector3<f64>| cf.rotation.transpose() * (p - cf.origin);
    add(Clavicle, "SC", to_cl(sc), false);
    add(Clavicle, "AC", to_cl(ac), false);
    add(
        Clavicle,
        "CL1",
        to_cl(sc + (ac - sc) * 0.3 + v(0.015, 0.01, 0.0) * k),
        true,
    );
    add(
        Clavicle,
        "CL2",
        to_cl(sc + (ac - sc) * 0.6 + v(0.012, 0.012, 0.0) * k),
        true,
    );
    add(
        Clavicle,
        "CL3",
        to_cl(sc + (ac - sc) * 0.5 + v(0.02, -0.01, 0.0) * k),
        true,
    );
    m
}

/// What the virtual lab produced.
#[derive(Debug, Clone)]
pub struct SynthOutputs {
    /// The static trial.
    pub static_c3d: PathBuf,
    /// The dynamic trial.
    pub dynamic_c3d: PathBuf,
    /// The subject file.
    pub subject_toml: PathBuf,
    /// The true angles and loads.
    pub truth_csv: PathBuf,
}

/// The exact movement of the virtual subject: trajectory and loads.
#[derive(Debug, Clone)]
pub struct VirtualTrial {
    /// Kinematics from the motion law.
    pub trajectory: ChainTrajectory,
    /// Exact net joint loads (lab components physical).
    pub loads: ArmLoads,
    /// External force on the hand per frame (lab, physical), N.
    pub external_force: Vec<Vector3<f64>>,
    /// External moment about the sensor origin (lab, physical), N·m.
    pub external_moment: Vec<Vector3<f64>>,
}

/// Why the virtual lab could not run.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// Bad configuration.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Writing a C3D file failed.
    #[error("{}: {source}", path.display())]
    C3d {
        /// The file.
        path: PathBuf,
        /// The writer's error.
        source: armdyn_c3d::Error,
    },
    /// Writing another file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// Dynamics failed (inconsistent arrays; a bug).
    #[error(transparent)]
    Dynamics(#[from] crate::dynamics::DynamicsError),
    /// The output folder could not be prepared or committed.
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
}

/// The soft-tissue artefact of one trial ([`SoftTissue`]): per dynamic marker its directions
/// and the joint that drives it, per frame the joints' rotation vectors.
struct SoftTissueArtefact {
    amplitude_m: f64,
    /// Per dynamic marker: the joint (0 shoulder, 1 elbow, 2 wrist) and the three directions.
    markers: Vec<Option<(usize, [Vector3<f64>; 3])>>,
    /// Per joint and frame: `sin(φ / 2)` per component of the rotation vector.
    half_sines: [Vec<Vector3<f64>>; 3],
}

impl SoftTissueArtefact {
    fn new(cfg: &SynthConfig, markers: &[&VirtualMarker], tr: &ChainTrajectory) -> Self {
        let Some(st) = cfg.soft_tissue.as_ref().filter(|s| s.amplitude_mm > 0.0) else {
            return SoftTissueArtefact {
                amplitude_m: 0.0,
                markers: vec![None; markers.len()],
                half_sines: Default::default(),
            };
        };
        // Its own stream, so that the marker noise does not change with the artefact.
        let mut rng = Noise(cfg.seed.wrapping_mul(0xD1B5_4A32_D192_ED03) | 1);
        let mut direction = || {
            let v = Vector3::new(rng.gauss(), rng.gauss(), rng.gauss());
            v / v.norm().max(f64::MIN_POSITIVE)
        };
        let sensor: Vec<String> = SENSOR_MARKERS
            .iter()
            .map(|(n, _)| canonical(cfg.side, SegmentKind::Hand, n))
            .collect();
        let markers = markers
            .iter()
            .map(|m| {
                let joint = match m.segment {
                    SegmentKind::UpperArm => 0,
                    SegmentKind::Forearm => 1,
                    SegmentKind::Hand if !sensor.contains(&m.name) => 2,
                    _ => return None,
                };
                Some((joint, [direction(), direction(), direction()]))
            })
            .collect();
        let kin = &tr.kinematics;
        let relative = |prox: &[Matrix3<f64>], dist: &[Matrix3<f64>]| -> Vec<Vector3<f64>> {
            prox.iter()
                .zip(dist)
                .map(|(p, d)| {
                    let phi =
                        nalgebra::Rotation3::from_matrix_unchecked(p.transpose() * d).scaled_axis();
                    phi.map(|c| (c / 2.0).sin())
                })
                .collect()
        };
        SoftTissueArtefact {
            amplitude_m: st.amplitude_mm / 1000.0,
            markers,
            half_sines: [
                relative(&tr.thorax_rotation, &kin.upper_arm.rotation),
                relative(&kin.upper_arm.rotation, &kin.forearm.rotation),
                relative(&kin.forearm.rotation, &kin.hand.rotation),
            ],
        }
    }

    /// Marker `i`'s displacement on its bone in frame `f` (segment frame, m; zero for a
    /// rigid marker).
    fn displacement(&self, i: usize, f: usize) -> Vector3<f64> {
        let Some((joint, e)) = self.markers[i].as_ref() else {
            return Vector3::zeros();
        };
        let s = self.half_sines[*joint][f];
        (e[0] * s.x + e[1] * s.y + e[2] * s.z) * self.amplitude_m
    }
}

/// Deterministic Gaussian noise (xorshift64* and Box–Muller).
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        ((x >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gauss(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// The largest marker noise accepted, mm (an SD per coordinate): as the Monte Carlo joint
/// centre SDs' 0–100 mm; more is not noise on a marker but a marker elsewhere.
pub const MAX_MARKER_NOISE_MM: f64 = 100.0;

fn check(cfg: &SynthConfig, file: &Path) -> Result<(), ConfigError> {
    let err = |k: &str, m: String| Err(ConfigError::new(file, k, m));
    cfg.subject.validate(file).map_err(|mut e| {
        e.key = format!("subject.{}", e.key);
        e
    })?;
    for (k, v) in [
        ("point_rate_hz", cfg.point_rate_hz),
        ("duration_s", cfg.duration_s),
        ("static_s", cfg.static_s),
    ] {
        if !v.is_finite() || v <= 0.0 {
            return err(k, format!("{v} must be positive"));
        }
    }
    if cfg.point_rate_hz * cfg.duration_s > 2e7 {
        return err("duration_s", "more than 2·10^7 frames".into());
    }
    // Checked before anything is allocated: about SYNTH_BYTES_PER_FRAME per marker frame
    // (both trials' markers, the exact motion, the truth) and SYNTH_BYTES_PER_ANALOG_SAMPLE
    // per analog sample (measured, with a margin).
    let frames = (cfg.duration_s * cfg.point_rate_hz).round()
        + (cfg.static_s * cfg.point_rate_hz).round()
        + 2.0;
    crate::input::check_memory(
        "duration_s",
        || {
            format!(
                "{frames} marker frames at point_rate_hz = {} Hz",
                cfg.point_rate_hz
            )
        },
        frames,
        SYNTH_BYTES_PER_FRAME,
        "shorten duration_s or static_s, or lower point_rate_hz",
    )
    .map_err(|e| e.in_file(file))?;
    if !(0.0..=MAX_MARKER_NOISE_MM).contains(&cfg.marker_noise_mm) {
        return err(
            "marker_noise_mm",
            format!(
                "{} mm is not a marker noise (an SD per coordinate, 0–{MAX_MARKER_NOISE_MM} mm)",
                armdyn_bsp::value_text(cfg.marker_noise_mm)
            ),
        );
    }
    if let Some(st) = &cfg.soft_tissue
        && !(0.0..=MAX_SOFT_TISSUE_MM).contains(&st.amplitude_mm)
    {
        return err(
            "soft_tissue.amplitude_mm",
            format!(
                "{} mm is not a soft-tissue artefact (0–{MAX_SOFT_TISSUE_MM} mm)",
                armdyn_bsp::value_text(st.amplitude_mm)
            ),
        );
    }
    crate::simulate::check_iro("iro_deg", cfg.iro_deg, file)?;
    if let Some(s) = &cfg.sensor {
        let ratio = s.analog_rate_hz / cfg.point_rate_hz;
        if !ratio.is_finite() || ratio < 1.0 || (ratio - ratio.round()).abs() > 1e-9 {
            return err(
                "sensor.analog_rate_hz",
                format!(
                    "{} Hz is not an integer multiple of the point rate {} Hz",
                    s.analog_rate_hz, cfg.point_rate_hz
                ),
            );
        }
        s.force.validate("sensor.force", file)?;
        if !s
            .bias
            .iter()
            .chain([&s.force_noise_n, &s.moment_noise_nm])
            .all(|x| x.is_finite())
            || s.force_noise_n < 0.0
            || s.moment_noise_nm < 0.0
        {
            return err(
                "sensor",
                "bias and noise must be finite (noise non-negative)".into(),
            );
        }
        if !s.rest_s.is_finite() || s.rest_s < 0.0 {
            return err("sensor.rest_s", "must be finite and non-negative".into());
        }
    }
    if let Some(s) = &cfg.sensor {
        let samples = (cfg.duration_s * cfg.point_rate_hz).round()
            * (s.analog_rate_hz / cfg.point_rate_hz).round();
        crate::input::check_memory(
            "sensor.analog_rate_hz",
            || format!("6 channels × {samples} samples at {} Hz", s.analog_rate_hz),
            samples,
            SYNTH_BYTES_PER_ANALOG_SAMPLE,
            "lower sensor.analog_rate_hz or shorten duration_s",
        )
        .map_err(|e| e.in_file(file))?;
    }
    Ok(())
}

/// Smooth 0 → 1 ramp over 0.5 s after `start` (a minimum-jerk blend).
fn ramp(t: f64, start: f64) -> f64 {
    let s = ((t - start) / 0.5).clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// The geometry, parameters and exact trial of a configuration.
#[derive(Debug, Clone)]
pub struct VirtualSetup {
    /// Chain geometry (base thorax pose, lengths).
    pub geometry: ChainGeometry,
    /// Thorax motion.
    pub thorax: ThoraxMotion,
    /// Segment lengths.
    pub lengths: SegmentLengths,
    /// Inertial parameters.
    pub params: ArmParameters,
    /// The exact trial.
    pub trial: VirtualTrial,
    /// Frame times, s.
    pub times: Vec<f64>,
}

/// Builds the virtual subject and its exact movement.
pub fn virtual_trial(cfg: &SynthConfig, file: &Path) -> Result<VirtualSetup, SynthError> {
    check(cfg, file)?;
    let subject = &cfg.subject;
    let (lengths, bsp) =
        crate::simulate::subject_parameters(subject, &cfg.lengths, cfg.side, file)?;
    let params = ArmParameters::from(&bsp);
    let thorax_rotation = upright_thorax(cfg.thorax.tilt_deg);
    let gh_local = Vector3::from(crate::simulate::GH_IN_THORAX_PER_STATURE) * subject.height_m;
    let geometry = ChainGeometry {
        thorax_rotation,
        shoulder_centre: Vector3::from(cfg.thorax.position_m) + thorax_rotation * gh_local,
        upper_arm_m: lengths.upper_arm_m,
        forearm_m: lengths.forearm_m,
        hand_m: lengths.hand_m,
    };
    let prep = |p: Profile, key: &str| {
        p.prepare()
            .map_err(|e| ConfigError::new(file, key, e.to_string()))
    };
    // Sinusoidal sway about the thorax axes (see `sway_profile`).
    let thorax = ThoraxMotion {
        origin: Vector3::from(cfg.thorax.position_m),
        shoulder_in_thorax: gh_local,
        sway: JointMotion {
            sequence: Sequence::ZXY,
            angles: {
                let sway = |i: usize| {
                    prep(
                        sway_profile(cfg.thorax.sway_deg[i], cfg.thorax.sway_period_s),
                        "thorax.sway_deg",
                    )
                };
                [sway(0)?, sway(1)?, sway(2)?]
            },
        },
    };
    let shoulder = cfg.shoulder.motion("shoulder", cfg.iro_deg, file)?;
    let elbow = cfg.elbow.motion("elbow", 0.0, file)?;
    let wrist = cfg.wrist.motion("wrist", 0.0, file)?;
    let n = (cfg.duration_s * cfg.point_rate_hz).round() as usize + 1;
    let times: Vec<f64> = (0..n).map(|k| k as f64 / cfg.point_rate_hz).collect();
    let trial = exact_trial(
        cfg,
        &geometry,
        &thorax,
        &params,
        &lengths,
        [&shoulder, &elbow, &wrist],
        &times,
    )?;
    Ok(VirtualSetup {
        geometry,
        thorax,
        lengths,
        params,
        trial,
        times,
    })
}

/// The thorax sway angle law `amp·sin(2πt/T)` (smooth, analytic derivatives).
fn sway_profile(amp_deg: f64, period_s: f64) -> Profile {
    if amp_deg == 0.0 {
        return Profile::Constant { value_deg: 0.0 };
    }
    Profile::Sine {
        offset_deg: 0.0,
        amplitude_deg: amp_deg,
        period_s,
        phase_deg: 0.0,
    }
}

fn exact_trial(
    cfg: &SynthConfig,
    geometry: &ChainGeometry,
    thorax: &ThoraxMotion,
    params: &ArmParameters,
    lengths: &SegmentLengths,
    [shoulder, elbow, wrist]: [&JointMotion; 3],
    times: &[f64],
) -> Result<VirtualTrial, SynthError> {
    // The left arm is simulated as its right-equivalent and reflected through the thorax
    // sagittal plane at the end (positions of markers are reflected when written).
    let trajectory =
        simulate_chain_with_thorax(geometry, thorax, params, shoulder, elbow, wrist, times);
    let n = times.len();
    let mirror = mirror_of(cfg, geometry);
    let offset = sensor_offset(cfg, lengths);
    let mut ext = ExternalWrench::none(n);
    let mut force = vec![Vector3::zeros(); n];
    let mut moment = vec![Vector3::zeros(); n];
    if let Some(s) = &cfg.sensor {
        for (k, &t) in times.iter().enumerate() {
            let (f, m) = s.force.at(t);
            // After a load-free rest the load is ramped in; with no rest it acts from the start.
            let w = if s.rest_s > 0.0 {
                ramp(t, s.rest_s)
            } else {
                1.0
            };
            force[k] = f * w;
            moment[k] = m * w;
            // The physical lab (the trajectory is the right-equivalent arm's).
            ext.force[k] = force[k];
            ext.moment[k] = moment[k];
            let hk = &trajectory.kinematics.hand;
            let p = hk.origin[k] + hk.rotation[k] * offset;
            ext.point[k] = mirror.map_or(p, |mi| mi.apply(&p));
        }
    }
    let g = Vector3::from(cfg.subject.gravity);
    let loads = arm_inverse_dynamics(
        params,
        &trajectory.kinematics,
        None,
        &ext,
        &g,
        mirror.as_ref(),
    )?
    .into_lab();
    Ok(VirtualTrial {
        trajectory,
        loads,
        external_force: force,
        external_moment: moment,
    })
}

fn mirror_of(cfg: &SynthConfig, geometry: &ChainGeometry) -> Option<Mirror> {
    (cfg.side == Side::Left).then(|| Mirror {
        point: Vector3::from(cfg.thorax.position_m),
        normal: geometry.thorax_rotation.column(2).into_owned(),
    })
}

fn sensor_offset(cfg: &SynthConfig, lengths: &SegmentLengths) -> Vector3<f64> {
    cfg.sensor
        .as_ref()
        .and_then(|s| s.origin_offset_m)
        .map_or(Vector3::new(0.0, -lengths.hand_m, 0.0), Vector3::from)
}

/// Everything the virtual lab records, in memory (positions in metres, f64).
#[derive(Debug, Clone)]
pub struct VirtualLab {
    /// The static trial's markers (landmarks and clusters).
    pub static_markers: crate::kinematics::markers::MarkerData,
    /// The dynamic trial's markers (clusters only).
    pub dynamic_markers: crate::kinematics::markers::MarkerData,
    /// The sensor's analog channels (sensor frame, with bias and noise).
    pub analogs: crate::analyze::AnalogChannels,
    /// The subject file describing the virtual subject.
    pub subject: SubjectFile,
    /// The exact movement and loads.
    pub trial: VirtualTrial,
}

/// Runs the virtual lab in memory.
pub fn virtual_lab(cfg: &SynthConfig, file: &Path) -> Result<VirtualLab, SynthError> {
    use crate::kinematics::markers::MarkerData;
    let VirtualSetup {
        geometry,
        lengths,
        trial,
        times,
        ..
    } = virtual_trial(cfg, file)?;
    let side = cfg.side;
    let gh_local = Vector3::from(crate::simulate::GH_IN_THORAX_PER_STATURE) * cfg.subject.height_m;
    let mut markers = marker_set(side, cfg.subject.height_m, &gh_local, &lengths);
    // A tracked sensor's markers in the hand frame: along the hand's axes (the sensor is
    // mounted on them by `rotation`).
    let sensor_markers: Option<[Vector3<f64>; 3]> =
        cfg.sensor.as_ref().filter(|s| s.tracked).map(|_| {
            let offset = sensor_offset(cfg, &lengths);
            SENSOR_MARKERS.map(|(_, local)| offset + Vector3::from(local))
        });
    for (local, (name, _)) in sensor_markers.iter().flatten().zip(SENSOR_MARKERS) {
        markers.push(VirtualMarker {
            name: canonical(side, SegmentKind::Hand, name),
            segment: SegmentKind::Hand,
            local: *local,
            dynamic: true,
        });
    }
    let mirror = mirror_of(cfg, &geometry);
    let mut noise = Noise(cfg.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let sigma = cfg.marker_noise_mm / 1000.0;
    let place = |m: &VirtualMarker,
                 slide: Vector3<f64>,
                 poses: &dyn Fn(SegmentKind) -> (Matrix3<f64>, Vector3<f64>),
                 noise: &mut Noise|
     -> Vector3<f64> {
        let (r, o) = poses(m.segment);
        let mut p = o + r * (m.local + slide);
        if let Some(mi) = mirror {
            p = mi.apply(&p);
        }
        p.map(|c| c + sigma * noise.gauss())
    };
    let label = |name: &str| format!("{}{name}", cfg.label_prefix);
    // Clavicle pose: fixed in the thorax (its frame was defined in thorax coordinates).
    let k = cfg.subject.height_m / 1.75;
    let sc = Vector3::new(0.01, -0.01, 0.02) * k;
    let ac = gh_local + Vector3::new(0.0, 0.04, 0.0) * k;
    let cf =
        crate::kinematics::frames::clavicle(&sc, &ac, &Vector3::y()).expect("clavicle geometry");

    // Static trial: anatomical position, base thorax pose.
    let ns = (cfg.static_s * cfg.point_rate_hz).round().max(1.0) as usize;
    let r_t = geometry.thorax_rotation;
    let o_t = Vector3::from(cfg.thorax.position_m);
    let gh = o_t + r_t * gh_local;
    let static_pose = |s: SegmentKind| match s {
        SegmentKind::Thorax => (r_t, o_t),
        SegmentKind::Clavicle => (r_t * cf.rotation, o_t + r_t * cf.origin),
        SegmentKind::UpperArm => (r_t, gh),
        SegmentKind::Forearm => (r_t, gh + r_t * Vector3::new(0.0, -lengths.upper_arm_m, 0.0)),
        SegmentKind::Hand => (
            r_t,
            gh + r_t * Vector3::new(0.0, -lengths.upper_arm_m - lengths.forearm_m, 0.0),
        ),
    };
    let static_markers = MarkerData {
        source: PathBuf::from("static.c3d"),
        first_frame: 1,
        offset: 0,
        start_s: 0.0,
        rate_hz: cfg.point_rate_hz,
        labels: markers.iter().map(|m| label(&m.name)).collect(),
        positions: markers
            .iter()
            .map(|m| {
                (0..ns)
                    .map(|_| place(m, Vector3::zeros(), &static_pose, &mut noise))
                    .collect()
            })
            .collect(),
        warnings: Vec::new(),
        vertical_hint: None,
    };

    // Dynamic trial: clusters only.
    let tr = &trial.trajectory;
    let dyn_markers: Vec<&VirtualMarker> = markers.iter().filter(|m| m.dynamic).collect();
    let artefact = SoftTissueArtefact::new(cfg, &dyn_markers, tr);
    let mut positions: Vec<Vec<Vector3<f64>>> = dyn_markers
        .iter()
        .enumerate()
        .map(|(i, m)| {
            (0..times.len())
                .map(|f| {
                    let pose = |s: SegmentKind| {
                        let kin = &tr.kinematics;
                        match s {
                            SegmentKind::Thorax => (tr.thorax_rotation[f], tr.thorax_origin[f]),
                            SegmentKind::Clavicle => (
                                tr.thorax_rotation[f] * cf.rotation,
                                tr.thorax_origin[f] + tr.thorax_rotation[f] * cf.origin,
                            ),
                            SegmentKind::UpperArm => {
                                (kin.upper_arm.rotation[f], kin.upper_arm.origin[f])
                            }
                            SegmentKind::Forearm => {
                                (kin.forearm.rotation[f], kin.forearm.origin[f])
                            }
                            SegmentKind::Hand => (kin.hand.rotation[f], kin.hand.origin[f]),
                        }
                    };
                    place(m, artefact.displacement(i, f), &pose, &mut noise)
                })
                .collect()
        })
        .collect();
    for g in &cfg.gaps {
        let Some(i) = dyn_markers.iter().position(|m| m.name == g.marker) else {
            return Err(ConfigError::new(
                file,
                "gaps.marker",
                format!("no dynamic marker named {}", g.marker),
            )
            .into());
        };
        let end = (g.start_frame + g.frames).min(times.len());
        for p in positions[i].iter_mut().take(end).skip(g.start_frame) {
            *p = Vector3::repeat(f64::NAN);
        }
    }
    let dynamic_markers = MarkerData {
        source: PathBuf::from("dynamic.c3d"),
        first_frame: 1,
        offset: 0,
        start_s: 0.0,
        rate_hz: cfg.point_rate_hz,
        labels: dyn_markers.iter().map(|m| label(&m.name)).collect(),
        positions,
        warnings: Vec::new(),
        vertical_hint: None,
    };
    let mut subject = cfg.subject.clone();
    subject.sides = vec![side];
    if cfg.label_prefix.is_empty() {
        subject.labels.clear();
    } else {
        subject.labels = markers
            .iter()
            .map(|m| (m.name.clone(), label(&m.name)))
            .collect();
    }
    let mut analogs = crate::analyze::AnalogChannels::default();
    if let Some(s) = &cfg.sensor {
        let per_frame = (s.analog_rate_hz / cfg.point_rate_hz).round() as usize;
        let r = Matrix3::from_fn(|i, j| s.rotation[i][j]);
        let n_analog = times.len() * per_frame;
        let mut channels: Vec<Vec<f64>> = (0..6).map(|_| Vec::with_capacity(n_analog)).collect();
        // Between frames the load is interpolated linearly (the truth is defined at the
        // frames, where the analysis samples the filtered channels).
        // A tracked sensor turns with the hand: sensor → lab is the frame its (noise-free)
        // markers carry, built as the analysis builds it, times the mounting.
        let carried: Vec<Matrix3<f64>> = match &sensor_markers {
            Some(local) => {
                let hand = &trial.trajectory.kinematics.hand;
                (0..times.len())
                    .map(|f| {
                        let p = |i: usize| {
                            let p = hand.origin[f] + hand.rotation[f] * local[i];
                            mirror.map_or(p, |m| m.apply(&p))
                        };
                        crate::kinematics::frames::from_three_markers(&p(0), &p(1), &p(2))
                            .map_or(Matrix3::repeat(f64::NAN), |fr| fr.rotation * r)
                    })
                    .collect()
            }
            None => Vec::new(),
        };
        for a in 0..n_analog {
            let f = a / per_frame;
            let u = (a % per_frame) as f64 / per_frame as f64;
            let g = (f + 1).min(times.len() - 1);
            let fl = trial.external_force[f] * (1.0 - u) + trial.external_force[g] * u;
            let ml = trial.external_moment[f] * (1.0 - u) + trial.external_moment[g] * u;
            let r = carried.get(f).copied().unwrap_or(r);
            let (fs, ms) = (r.transpose() * fl, r.transpose() * ml);
            // The bias is a zero offset the analysis removes over the rest; without a rest
            // (rest_s = 0) the channels are written without it.
            let bias = if s.rest_s > 0.0 { s.bias } else { [0.0; 6] };
            for c in 0..3 {
                channels[c].push(fs[c] + bias[c] + s.force_noise_n * noise.gauss());
                channels[c + 3].push(ms[c] + bias[c + 3] + s.moment_noise_nm * noise.gauss());
            }
        }
        let labels: Vec<String> = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
            .map(String::from)
            .to_vec();
        analogs = crate::analyze::AnalogChannels::from_channels(
            s.analog_rate_hz,
            labels.clone(),
            &channels,
            false,
        );
        subject.sensor = Some(SensorConfig {
            side,
            channels: std::array::from_fn(|i| labels[i].clone()),
            scale: None,
            calibration: None,
            rotation: Some(s.rotation),
            origin: (!s.tracked).then(|| format!("{}_hand", side.prefix())),
            origin_m: None,
            origin_offset_m: (!s.tracked).then(|| sensor_offset(cfg, &lengths).into()),
            markers: s
                .tracked
                .then(|| SENSOR_MARKERS.map(|(name, _)| canonical(side, SegmentKind::Hand, name))),
            reports: SensorReports::ForceOnHand,
            bias_seconds: s.rest_s,
            csv: None,
        });
    }
    Ok(VirtualLab {
        static_markers,
        dynamic_markers,
        analogs,
        subject,
        trial,
    })
}

fn to_mm(m: &crate::kinematics::markers::MarkerData) -> Vec<Vec<[f64; 3]>> {
    m.positions
        .iter()
        .map(|p| {
            p.iter()
                .map(|v| [v.x * 1000.0, v.y * 1000.0, v.z * 1000.0])
                .collect()
        })
        .collect()
}

/// Runs the virtual lab and writes its files into `dir`: all four into a fresh temporary
/// folder inside `dir` first ([`crate::output::StagingDir`]), moved into place only once all
/// are complete, so that a full disk or a kill leaves the previous complete set (or nothing).
pub fn run(cfg: &SynthConfig, file: &Path, dir: &Path) -> Result<SynthOutputs, SynthError> {
    let lab = virtual_lab(cfg, file)?;
    let stage = crate::output::StagingDir::new(dir)?;
    write_set(cfg, &lab, stage.path())?;
    stage.commit()?;
    Ok(SynthOutputs::in_dir(dir))
}

impl SynthOutputs {
    /// The files of `synth` in `dir`.
    pub fn in_dir(dir: &Path) -> Self {
        SynthOutputs {
            static_c3d: dir.join("static.c3d"),
            dynamic_c3d: dir.join("dynamic.c3d"),
            subject_toml: dir.join("subject.toml"),
            truth_csv: dir.join("truth.csv"),
        }
    }

    /// The four paths.
    pub fn all(&self) -> Vec<PathBuf> {
        vec![
            self.static_c3d.clone(),
            self.dynamic_c3d.clone(),
            self.subject_toml.clone(),
            self.truth_csv.clone(),
        ]
    }
}

/// Writes the virtual lab's four files into `dir` (an existing folder).
fn write_set(cfg: &SynthConfig, lab: &VirtualLab, dir: &Path) -> Result<SynthOutputs, SynthError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| SynthError::Io {
            path: path.clone(),
            source,
        }
    };
    let out = SynthOutputs::in_dir(dir);
    armdyn_c3d::C3dWriter::new(cfg.point_rate_hz)
        .points(
            lab.static_markers.labels.clone(),
            "mm",
            to_mm(&lab.static_markers),
        )
        .write_to_path(&out.static_c3d)
        .map_err(|source| SynthError::C3d {
            path: out.static_c3d.clone(),
            source,
        })?;
    let mut writer = armdyn_c3d::C3dWriter::new(cfg.point_rate_hz).points(
        lab.dynamic_markers.labels.clone(),
        "mm",
        to_mm(&lab.dynamic_markers),
    );
    if !lab.analogs.labels.is_empty() {
        writer = writer.analogs(
            lab.analogs.rate_hz,
            lab.analogs.labels.clone(),
            ["N", "N", "N", "N.m", "N.m", "N.m"]
                .map(String::from)
                .to_vec(),
            lab.analogs.to_channels(),
        );
    }
    writer
        .write_to_path(&out.dynamic_c3d)
        .map_err(|source| SynthError::C3d {
            path: out.dynamic_c3d.clone(),
            source,
        })?;
    let text = toml::to_string(&lab.subject).map_err(|e| SynthError::Io {
        path: out.subject_toml.clone(),
        source: std::io::Error::other(e),
    })?;
    let header = format!(
        "# Virtual subject written by armdyn synth: {} arm, labels prefixed '{}' ({}).\n",
        if cfg.side == Side::Right {
            "right"
        } else {
            "left"
        },
        cfg.label_prefix,
        side_letter(cfg.side)
    );
    crate::output::atomic_write(&out.subject_toml, |w| {
        use std::io::Write;
        w.write_all(header.as_bytes())?;
        w.write_all(text.as_bytes())
    })
    .map_err(io(&out.subject_toml))?;
    write_truth(cfg, &lab.trial, &out.truth_csv).map_err(io(&out.truth_csv))?;
    Ok(out)
}

/// The truth table: time, the prescribed angles and the exact loads (docs/conventions.md §8 columns).
fn write_truth(cfg: &SynthConfig, trial: &VirtualTrial, path: &Path) -> std::io::Result<()> {
    use crate::output::{chain_columns, push_chain_row, write_csv_row};
    use std::io::Write;
    let cols = chain_columns(cfg.side);
    crate::output::atomic_write(path, |w| {
        writeln!(w, "{}", cols.join(","))?;
        let mut row = Vec::with_capacity(cols.len());
        for k in 0..trial.trajectory.time_s.len() {
            row.clear();
            push_chain_row(&trial.trajectory, &trial.loads, k, &mut row);
            write_csv_row(w, &row)?;
        }
        Ok(())
    })
}

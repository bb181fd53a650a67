//! The simulation of prescribed movements (docs/conventions.md §8, `armdyn simulate`).
//!
//! With the defaults this is the original study's experiment: a 30 kg, 1.35 m boy flexes the right
//! shoulder 0° → 150° → 0° in 4 s (cosine profile) in the thorax sagittal plane, held at an
//! internal rotation `iro` about the humeral long axis, elbow extended, wrist neutral, 100 Hz,
//! no external force, for `iro` = 0, 10, …, 50°. Segment lengths come from stature (de Leva
//! 1996), the inertial parameters from the subject's BSP table; the chain is driven through
//! [`crate::forward`] and solved by [`crate::dynamics`].
//!
//! The configuration file (TOML, every key optional, unknown keys rejected):
//!
//! ```toml
//! side = "r"                     # r or l
//! sample_rate_hz = 100.0
//! duration_s = 4.0
//! iro_deg = [0, 10, 20, 30, 40, 50]   # added to the shoulder rotation profile
//!
//! [subject]                      # a whole subject file (docs/conventions.md §9); default the 30 kg boy
//! id = "SIM01"
//! mass_kg = 30.0
//! height_m = 1.35
//! sex = "male"
//! bsp = "de-leva"
//!
//! [lengths]                      # optional, m; default from stature (de Leva 1996)
//! upper_arm_m = 0.22
//!
//! [thorax]                       # placement of the static thorax in the lab
//! position_m = [0.0, 0.0, 1.1]   # IJ
//! tilt_deg = [0.0, 0.0, 0.0]     # Z-X-Y angles of the thorax from upright, facing +X
//!
//! [shoulder]                     # Z-X-Y angles: fe, aa, rot (docs/conventions.md §3.1); one profile each
//! fe = { kind = "cosine", from_deg = 0, to_deg = 150, period_s = 4 }
//! aa = { kind = "constant", value_deg = 0 }
//! rot = { kind = "constant", value_deg = 0 }
//! [elbow]
//! fe = { kind = "minimum-jerk", from_deg = 0, to_deg = 90, duration_s = 1, return_s = 2 }
//! [wrist]
//! fe = { kind = "table", time_s = [0, 2, 4], value_deg = [0, 20, 0] }
//!
//! [external_force]               # on the hand at its end point, lab frame
//! kind = "constant"              # none | constant | table
//! force_N = [0.0, 0.0, -10.0]
//! moment_Nm = [0.0, 0.0, 0.0]
//! ```

use crate::dynamics::{DynamicsError, arm_inverse_dynamics};
use crate::forward::{ChainGeometry, ChainTrajectory, JointMotion, simulate_chain};
use crate::model::{ArmLoads, ArmParameters, ExternalWrench, Side};
use crate::profile::Profile;
use crate::rotation::Sequence;
use crate::subject::{ConfigError, SubjectFile};
use armdyn_bsp::{BodySegmentParameters, SegmentLengths};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The simulation's configuration (see the module docs for the file format).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationConfig {
    /// The subject.
    #[serde(default = "SubjectFile::default_child")]
    pub subject: SubjectFile,
    /// The moving arm.
    #[serde(default = "default_side")]
    pub side: Side,
    /// Sample rate, Hz.
    #[serde(default = "default_rate")]
    pub sample_rate_hz: f64,
    /// Duration, s (samples at `k / rate` for `k = 0 ..= duration·rate`).
    #[serde(default = "default_duration")]
    pub duration_s: f64,
    /// Internal-rotation offsets of the shoulder, degrees: one run each.
    #[serde(default = "default_iro")]
    pub iro_deg: Vec<f64>,
    /// Segment lengths overriding those from stature.
    #[serde(default)]
    pub lengths: LengthOverrides,
    /// Thorax placement.
    #[serde(default)]
    pub thorax: ThoraxConfig,
    /// Shoulder angle profiles.
    #[serde(default = "JointProfiles::seed_shoulder")]
    pub shoulder: JointProfiles,
    /// Elbow angle profiles.
    #[serde(default)]
    pub elbow: JointProfiles,
    /// Wrist angle profiles.
    #[serde(default)]
    pub wrist: JointProfiles,
    /// External load on the hand.
    #[serde(default)]
    pub external_force: ExternalForceConfig,
}

fn default_side() -> Side {
    Side::Right
}
fn default_rate() -> f64 {
    100.0
}
fn default_duration() -> f64 {
    4.0
}
fn default_iro() -> Vec<f64> {
    vec![0.0, 10.0, 20.0, 30.0, 40.0, 50.0]
}

/// Optional segment lengths, m.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LengthOverrides {
    /// GH → EJC.
    pub upper_arm_m: Option<f64>,
    /// EJC → WJC.
    pub forearm_m: Option<f64>,
    /// WJC → hand end point.
    pub hand_m: Option<f64>,
}

/// The static thorax's placement.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThoraxConfig {
    /// Position of IJ in the lab, m.
    #[serde(default = "default_thorax_position")]
    pub position_m: [f64; 3],
    /// Z-X-Y angles (degrees) of the thorax frame relative to upright, facing lab +X, with
    /// the lab Z up.
    #[serde(default)]
    pub tilt_deg: [f64; 3],
}

impl Default for ThoraxConfig {
    fn default() -> Self {
        ThoraxConfig {
            position_m: default_thorax_position(),
            tilt_deg: [0.0; 3],
        }
    }
}

fn default_thorax_position() -> [f64; 3] {
    [0.0, 0.0, 1.1]
}

/// Z-X-Y joint-angle profiles (docs/conventions.md §3.1): flexion/extension, ab/adduction, axial rotation.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointProfiles {
    /// Flexion (+) / extension.
    #[serde(default = "zero_profile")]
    pub fe: Profile,
    /// Adduction (+) at the shoulder, ulnar deviation (+) at the wrist.
    #[serde(default = "zero_profile")]
    pub aa: Profile,
    /// Internal rotation (+), pronation (+) at the elbow.
    #[serde(default = "zero_profile")]
    pub rot: Profile,
}

fn zero_profile() -> Profile {
    Profile::Constant { value_deg: 0.0 }
}

impl Default for JointProfiles {
    fn default() -> Self {
        JointProfiles {
            fe: zero_profile(),
            aa: zero_profile(),
            rot: zero_profile(),
        }
    }
}

impl JointProfiles {
    /// The original study's shoulder: flexion 0° → 150° → 0° in 4 s, cosine profile.
    pub fn seed_shoulder() -> Self {
        JointProfiles {
            fe: Profile::Cosine {
                from_deg: 0.0,
                to_deg: 150.0,
                period_s: 4.0,
                start_s: 0.0,
            },
            ..JointProfiles::default()
        }
    }

    pub(crate) fn motion(
        &self,
        key: &str,
        rot_offset_deg: f64,
        file: &Path,
    ) -> Result<JointMotion, ConfigError> {
        let prep = |p: &Profile, name: &str| {
            p.prepare()
                .map_err(|e| ConfigError::new(file, format!("{key}.{name}"), e.to_string()))
        };
        let rot = match &self.rot {
            Profile::Constant { value_deg } => Profile::Constant {
                value_deg: value_deg + rot_offset_deg,
            },
            other if rot_offset_deg == 0.0 => other.clone(),
            _ => {
                return Err(ConfigError::new(
                    file,
                    format!("{key}.rot"),
                    "with iro_deg the shoulder rotation profile must be constant (iro is added to it)",
                ));
            }
        };
        Ok(JointMotion {
            sequence: Sequence::ZXY,
            angles: [
                prep(&self.fe, "fe")?,
                prep(&self.aa, "aa")?,
                prep(&rot, "rot")?,
            ],
        })
    }
}

/// The external load on the hand, applied at the hand's end point, lab frame.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ExternalForceConfig {
    /// No external load.
    #[default]
    None,
    /// A constant force and moment.
    Constant {
        /// Force on the hand, N.
        #[serde(rename = "force_N")]
        force_n: [f64; 3],
        /// Moment on the hand, N·m.
        #[serde(rename = "moment_Nm", default)]
        moment_nm: [f64; 3],
    },
    /// Samples, linearly interpolated (held constant outside the table).
    Table {
        /// Times, s, strictly increasing.
        time_s: Vec<f64>,
        /// Force per time, N.
        #[serde(rename = "force_N")]
        force_n: Vec<[f64; 3]>,
        /// Moment per time, N·m (default zero).
        #[serde(rename = "moment_Nm", default)]
        moment_nm: Option<Vec<[f64; 3]>>,
    },
}

impl Default for SimulationConfig {
    fn default() -> Self {
        toml::from_str("").expect("the empty configuration is valid")
    }
}

/// One simulated movement (one internal-rotation offset).
#[derive(Debug, Clone)]
pub struct SimulationRun {
    /// The internal-rotation offset, degrees.
    pub iro_deg: f64,
    /// Kinematics and prescribed angles.
    pub trajectory: ChainTrajectory,
    /// Net joint loads; lab components physical, anatomical components of the
    /// right-equivalent arm (docs/conventions.md §2).
    pub loads: ArmLoads,
}

/// The result of a simulation.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The configuration used.
    pub config: SimulationConfig,
    /// The body segment parameters used.
    pub bsp: BodySegmentParameters,
    /// The chain geometry used.
    pub geometry: ChainGeometry,
    /// One run per internal rotation.
    pub runs: Vec<SimulationRun>,
}

/// Why a simulation could not run.
#[derive(Debug, thiserror::Error)]
pub enum SimulationError {
    /// A bad configuration.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Inconsistent arrays (a bug, reported rather than panicking).
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
}

/// Memory per sample and internal rotation of a simulation (trajectory, kinematics, loads and
/// the output rows; measured peak 1.2 kB, with a margin), bytes.
pub const SIMULATION_BYTES_PER_SAMPLE: f64 = 1400.0;

impl SimulationConfig {
    /// Reads a configuration file.
    pub fn read(path: &Path) -> Result<Self, ConfigError> {
        let text = crate::input::read_config(path, "simulation configuration")
            .map_err(crate::vocabulary::ConfigError::from_input)?;
        let c: SimulationConfig =
            toml::from_str(&text).map_err(|e| ConfigError::from_toml(path, &e))?;
        Ok(c)
    }

    fn validate(&self, file: &Path) -> Result<(), ConfigError> {
        let err = |k: &str, m: String| Err(ConfigError::new(file, k, m));
        self.subject.validate(file).map_err(|mut e| {
            e.key = format!("subject.{}", e.key);
            e
        })?;
        if !self.sample_rate_hz.is_finite() || self.sample_rate_hz <= 0.0 {
            return err(
                "sample_rate_hz",
                format!("{} must be positive", self.sample_rate_hz),
            );
        }
        if !self.duration_s.is_finite() || self.duration_s <= 0.0 {
            return err(
                "duration_s",
                format!("{} must be positive", self.duration_s),
            );
        }
        if self.duration_s * self.sample_rate_hz > 1e8 {
            return err("duration_s", "more than 10^8 samples requested".into());
        }
        if self.iro_deg.is_empty() {
            return err("iro_deg", "give at least one value".into());
        }
        // Every run keeps its trajectory, kinematics and loads: about
        // SIMULATION_BYTES_PER_SAMPLE per sample and run (measured), before anything is
        // allocated.
        let samples = (self.duration_s * self.sample_rate_hz).round() + 1.0;
        let runs = self.iro_deg.len();
        crate::input::check_memory(
            "duration_s × sample_rate_hz × iro_deg",
            || format!("{runs} internal rotation(s) × {samples} samples"),
            runs as f64 * samples,
            SIMULATION_BYTES_PER_SAMPLE,
            "shorten duration_s, lower sample_rate_hz or give fewer iro_deg values",
        )
        .map_err(|e| e.in_file(file))?;
        for &v in &self.iro_deg {
            check_iro("iro_deg", v, file)?;
        }
        for (k, v) in [
            ("lengths.upper_arm_m", self.lengths.upper_arm_m),
            ("lengths.forearm_m", self.lengths.forearm_m),
            ("lengths.hand_m", self.lengths.hand_m),
        ] {
            if let Some(v) = v
                && (!v.is_finite() || v <= 0.0)
            {
                return err(k, format!("{v} must be positive"));
            }
        }
        let all_finite = |a: &[f64]| a.iter().all(|x| x.is_finite());
        if !all_finite(&self.thorax.position_m) {
            return err("thorax.position_m", "must be finite".into());
        }
        if !all_finite(&self.thorax.tilt_deg) {
            return err("thorax.tilt_deg", "must be finite".into());
        }
        self.external_force.validate("external_force", file)?;
        Ok(())
    }
}

/// The largest internal rotation (either way) accepted, degrees: half a turn of the humerus
/// about its long axis; beyond it the same pose is reached by a smaller angle, and a value
/// like 1e300 is no angle at all.
pub const MAX_IRO_DEG: f64 = 180.0;

/// Refuses an internal rotation outside ±[`MAX_IRO_DEG`] (or not finite) under `key`.
pub(crate) fn check_iro(key: &str, v: f64, file: &Path) -> Result<(), ConfigError> {
    if (-MAX_IRO_DEG..=MAX_IRO_DEG).contains(&v) {
        return Ok(());
    }
    Err(ConfigError::new(
        file,
        key,
        format!(
            "{}° is not an internal rotation (−{MAX_IRO_DEG}° to {MAX_IRO_DEG}°: half a turn either way)",
            armdyn_bsp::value_text(v)
        ),
    ))
}

/// The thorax frame in the lab: upright, facing lab +X, lab Z up (Vicon default), so
/// thorax X (anterior) = lab X, Y (up) = lab Z, Z (right) = −lab Y; then tilted by Z-X-Y
/// angles about the thorax's own axes.
pub fn upright_thorax(tilt_deg: [f64; 3]) -> Matrix3<f64> {
    let upright: Matrix3<f64> =
        Matrix3::from_columns(&[Vector3::x(), Vector3::z(), -Vector3::<f64>::y()]);
    upright * Sequence::ZXY.compose(tilt_deg.map(f64::to_radians))
}

/// Position of GH relative to IJ in the thorax frame, as fractions of stature: 3.5 % posterior,
/// 3 % inferior and 10 % lateral of IJ (an adult GH sits about 60 mm posterior, 50 mm inferior,
/// 175 mm lateral of IJ at 1.75 m; e.g. Meskers et al. 1998, J Biomech 31:93). With a static
/// thorax the placement does not affect the loads.
pub(crate) const GH_IN_THORAX_PER_STATURE: [f64; 3] = [-0.035, -0.03, 0.10];

/// Linear interpolation of 3-vectors sampled at `times` (held constant outside).
pub(crate) fn interpolate(times: &[f64], rows: &[[f64; 3]], t: f64) -> Vector3<f64> {
    let n = times.len();
    if t <= times[0] || n == 1 {
        return Vector3::from(rows[0]);
    }
    if t >= times[n - 1] {
        return Vector3::from(rows[n - 1]);
    }
    let i = times.partition_point(|&x| x <= t) - 1;
    let u = (t - times[i]) / (times[i + 1] - times[i]);
    Vector3::from(rows[i]) * (1.0 - u) + Vector3::from(rows[i + 1]) * u
}

/// Segment lengths (from stature, with overrides) and the body segment parameters of the
/// subject's `side`; errors name the `subject.*` key.
pub(crate) fn subject_parameters(
    subject: &SubjectFile,
    overrides: &LengthOverrides,
    side: Side,
    file: &Path,
) -> Result<(SegmentLengths, BodySegmentParameters), ConfigError> {
    let mut lengths = SegmentLengths::from_stature(subject.height_m, subject.sex)
        .map_err(|e| ConfigError::new(file, "subject.height_m", e.to_string()))?;
    for (slot, v) in [
        (&mut lengths.upper_arm_m, overrides.upper_arm_m),
        (&mut lengths.forearm_m, overrides.forearm_m),
        (&mut lengths.hand_m, overrides.hand_m),
    ] {
        if let Some(v) = v {
            *slot = v;
        }
    }
    let bsp = subject
        .body_segment_parameters(side, &lengths, file)
        .map_err(|mut e| {
            e.key = format!("subject.{}", e.key);
            e
        })?;
    Ok((lengths, bsp))
}

impl ExternalForceConfig {
    /// Checks the values; errors name `key` (e.g. `external_force`) in `file`.
    pub fn validate(&self, key: &str, file: &Path) -> Result<(), ConfigError> {
        let err = |k: &str, m: String| Err(ConfigError::new(file, format!("{key}{k}"), m));
        let all_finite = |a: &[f64]| a.iter().all(|x| x.is_finite());
        match self {
            ExternalForceConfig::None => Ok(()),
            ExternalForceConfig::Constant { force_n, moment_nm } => {
                if !all_finite(force_n) || !all_finite(moment_nm) {
                    return err("", "force_N and moment_Nm must be finite".into());
                }
                Ok(())
            }
            ExternalForceConfig::Table {
                time_s,
                force_n,
                moment_nm,
            } => {
                if time_s.is_empty() || force_n.len() != time_s.len() {
                    return err(
                        ".force_N",
                        format!("{} rows for {} times", force_n.len(), time_s.len()),
                    );
                }
                if let Some(m) = moment_nm
                    && m.len() != time_s.len()
                {
                    return err(
                        ".moment_Nm",
                        format!("{} rows for {} times", m.len(), time_s.len()),
                    );
                }
                if time_s.windows(2).any(|w| w[1] <= w[0]) || !all_finite(time_s) {
                    return err(".time_s", "must be finite and strictly increasing".into());
                }
                if !force_n
                    .iter()
                    .chain(moment_nm.iter().flatten())
                    .all(|r| all_finite(r))
                {
                    return err("", "force_N and moment_Nm must be finite".into());
                }
                Ok(())
            }
        }
    }

    /// The force and moment on the hand at time `t` (lab frame).
    pub fn at(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            ExternalForceConfig::None => (Vector3::zeros(), Vector3::zeros()),
            ExternalForceConfig::Constant { force_n, moment_nm } => {
                (Vector3::from(*force_n), Vector3::from(*moment_nm))
            }
            ExternalForceConfig::Table {
                time_s,
                force_n,
                moment_nm,
            } => (
                interpolate(time_s, force_n, t),
                moment_nm
                    .as_ref()
                    .map_or(Vector3::zeros(), |m| interpolate(time_s, m, t)),
            ),
        }
    }
}

/// Runs the simulation. `file` names the configuration in error messages.
pub fn run(config: &SimulationConfig, file: &Path) -> Result<Simulation, SimulationError> {
    config.validate(file)?;
    let subject = &config.subject;
    let (lengths, bsp) = subject_parameters(subject, &config.lengths, config.side, file)?;
    let params = ArmParameters::from(&bsp);

    // Left arm: simulate the right-equivalent arm, reflected through the thorax sagittal
    // plane (docs/conventions.md §2).
    let thorax = upright_thorax(config.thorax.tilt_deg);
    let mirror = (config.side == Side::Left).then(|| crate::kinematics::Mirror {
        point: Vector3::from(config.thorax.position_m),
        normal: thorax.column(2).into_owned(),
    });

    let h = subject.height_m;
    let ij = Vector3::from(config.thorax.position_m);
    let gh_local = Vector3::from(GH_IN_THORAX_PER_STATURE) * h;
    let geometry = ChainGeometry {
        thorax_rotation: thorax,
        // The right-equivalent GH: reflected position of the physical one for the left arm.
        shoulder_centre: ij + thorax * gh_local,
        upper_arm_m: lengths.upper_arm_m,
        forearm_m: lengths.forearm_m,
        hand_m: lengths.hand_m,
    };
    let n = (config.duration_s * config.sample_rate_hz).round() as usize + 1;
    let times: Vec<f64> = (0..n).map(|k| k as f64 / config.sample_rate_hz).collect();
    let gravity = Vector3::from(subject.gravity);

    let elbow = config.elbow.motion("elbow", 0.0, file)?;
    let wrist = config.wrist.motion("wrist", 0.0, file)?;
    let shoulders: Vec<(f64, JointMotion)> = config
        .iro_deg
        .iter()
        .map(|&iro| Ok((iro, config.shoulder.motion("shoulder", iro, file)?)))
        .collect::<Result<_, ConfigError>>()?;

    let runs = shoulders
        .into_par_iter()
        .map(|(iro_deg, shoulder)| {
            let trajectory = simulate_chain(&geometry, &params, &shoulder, &elbow, &wrist, &times);
            // The external load in the physical lab, at the hand's end (the trajectory is the
            // right-equivalent arm's: reflected back).
            let mut ext = ExternalWrench::none(n);
            for (k, &t) in times.iter().enumerate() {
                let (f, m) = config.external_force.at(t);
                ext.force[k] = f;
                ext.moment[k] = m;
                let p = trajectory.hand_end[k];
                ext.point[k] = mirror.map_or(p, |mi| mi.apply(&p));
            }
            let loads = arm_inverse_dynamics(
                &params,
                &trajectory.kinematics,
                None,
                &ext,
                &gravity,
                mirror.as_ref(),
            )?
            .into_lab();
            Ok(SimulationRun {
                iro_deg,
                trajectory,
                loads,
            })
        })
        .collect::<Result<Vec<_>, DynamicsError>>()?;
    Ok(Simulation {
        config: config.clone(),
        bsp,
        geometry,
        runs,
    })
}

/// Peaks of the shoulder force of one run (the original study's table).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ShoulderForcePeaks {
    /// Internal rotation, degrees.
    pub iro_deg: f64,
    /// Peak |F| along the flexion/extension axis, N.
    pub fe_n: f64,
    /// Peak |F| along the abduction/adduction axis, N.
    pub aa_n: f64,
    /// Peak |F| along the long axis, N.
    pub rot_n: f64,
    /// Peak magnitude |F|, N.
    pub magnitude_n: f64,
}

impl SimulationRun {
    /// Peaks of the shoulder force.
    pub fn shoulder_force_peaks(&self) -> ShoulderForcePeaks {
        let s = &self.loads.shoulder;
        let peak = |f: &dyn Fn(usize) -> f64| (0..s.lab.force.len()).map(f).fold(0.0f64, f64::max);
        ShoulderForcePeaks {
            iro_deg: self.iro_deg,
            fe_n: peak(&|k| s.anatomical.force[k].fe.abs()),
            aa_n: peak(&|k| s.anatomical.force[k].aa.abs()),
            rot_n: peak(&|k| s.anatomical.force[k].rot.abs()),
            magnitude_n: peak(&|k| s.lab.force[k].norm()),
        }
    }
}

impl Simulation {
    /// The column names of `simulation.csv`.
    pub fn columns(&self) -> Vec<String> {
        let mut cols = vec!["iro_deg".to_string()];
        cols.extend(crate::output::chain_columns(self.config.side));
        cols
    }

    /// Writes `simulation.csv` (docs/conventions.md §8, long form with a leading `iro_deg`) atomically.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        use std::io::Write;
        let cols = self.columns();
        crate::output::atomic_write(path, |w| {
            writeln!(w, "{}", cols.join(","))?;
            let mut row = Vec::with_capacity(cols.len());
            for run in &self.runs {
                for k in 0..run.trajectory.time_s.len() {
                    row.clear();
                    row.push(run.iro_deg);
                    crate::output::push_chain_row(&run.trajectory, &run.loads, k, &mut row);
                    crate::output::write_csv_row(w, &row)?;
                }
            }
            Ok(())
        })
    }

    /// The original study's table: per internal rotation the peak |F_fe|, |F_aa| and |F| at the shoulder.
    pub fn peak_table(&self) -> String {
        let mut s = String::from("iro_deg  peak|F_fe| N  peak|F_aa| N  peak|F_rot| N  peak|F| N\n");
        for run in &self.runs {
            let p = run.shoulder_force_peaks();
            s.push_str(&format!(
                "{:>7.1}  {:>12.3}  {:>12.3}  {:>13.3}  {:>9.3}\n",
                p.iro_deg, p.fe_n, p.aa_n, p.rot_n, p.magnitude_n
            ));
        }
        s
    }
}

/// Where the simulation writes its outputs.
#[derive(Debug, Clone)]
pub struct SimulationOutputs {
    /// `simulation.csv`.
    pub csv: PathBuf,
    /// `figure3.svg`.
    pub figure3: PathBuf,
    /// `figure4.svg`.
    pub figure4: PathBuf,
}

impl SimulationOutputs {
    /// The standard file names in `dir`.
    pub fn in_dir(dir: &Path) -> Self {
        SimulationOutputs {
            csv: dir.join("simulation.csv"),
            figure3: dir.join("figure3.svg"),
            figure4: dir.join("figure4.svg"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seed() -> Simulation {
        run(&SimulationConfig::default(), Path::new("<built-in>")).unwrap()
    }

    #[test]
    fn the_default_is_the_seed_experiment() {
        let c = SimulationConfig::default();
        assert_eq!(c.subject.mass_kg, 30.0);
        assert_eq!(c.subject.height_m, 1.35);
        assert_eq!(c.iro_deg, vec![0.0, 10.0, 20.0, 30.0, 40.0, 50.0]);
        let s = seed();
        assert_eq!(s.runs.len(), 6);
        assert_eq!(s.runs[0].trajectory.time_s.len(), 401);
        let peak = s.runs[0]
            .trajectory
            .angles
            .iter()
            .map(|a| a.shoulder[0].angle)
            .fold(0.0, f64::max);
        assert!((peak.to_degrees() - 150.0).abs() < 1e-9);
    }

    /// The original study's finding: the peak shoulder force along the flexion/extension axis grows
    /// strictly with internal rotation, and is negligible (< 1 % of |F|) without it.
    #[test]
    fn shoulder_fe_force_grows_with_internal_rotation() {
        let s = seed();
        let peaks: Vec<ShoulderForcePeaks> =
            s.runs.iter().map(|r| r.shoulder_force_peaks()).collect();
        assert!(peaks[0].fe_n < 0.01 * peaks[0].magnitude_n, "{peaks:?}");
        for w in peaks.windows(2) {
            assert!(w[1].fe_n > w[0].fe_n, "{peaks:?}");
        }
    }

    #[test]
    fn left_arm_mirrors_the_right() {
        let right = seed();
        let left = run(
            &SimulationConfig {
                side: Side::Left,
                ..SimulationConfig::default()
            },
            Path::new("x"),
        )
        .unwrap();
        for (r, l) in right.runs.iter().zip(&left.runs) {
            for k in (0..r.loads.shoulder.lab.force.len()).step_by(37) {
                // Anatomical components equal; lab components reflected across y (thorax Z = −lab Y).
                let (fr, fl) = (r.loads.shoulder.lab.force[k], l.loads.shoulder.lab.force[k]);
                assert!(
                    (r.loads.shoulder.anatomical.force[k] - l.loads.shoulder.anatomical.force[k])
                        .norm()
                        < 1e-9
                );
                assert!(
                    (fr.x - fl.x).abs() < 1e-9
                        && (fr.y + fl.y).abs() < 1e-9
                        && (fr.z - fl.z).abs() < 1e-9
                );
                let (mr, ml) = (
                    r.loads.shoulder.lab.moment[k],
                    l.loads.shoulder.lab.moment[k],
                );
                assert!(
                    (mr.x + ml.x).abs() < 1e-9
                        && (mr.y - ml.y).abs() < 1e-9
                        && (mr.z + ml.z).abs() < 1e-9
                );
            }
        }
    }

    #[test]
    fn external_force_table_is_interpolated() {
        let t = [0.0, 1.0];
        let rows = [[0.0, 0.0, 0.0], [10.0, -20.0, 4.0]];
        assert_eq!(interpolate(&t, &rows, 0.5), Vector3::new(5.0, -10.0, 2.0));
        assert_eq!(interpolate(&t, &rows, 3.0), Vector3::new(10.0, -20.0, 4.0));
    }

    #[test]
    fn bad_configs_name_the_key() {
        let parse = |s: &str| -> Result<Simulation, String> {
            let c: SimulationConfig = toml::from_str(s).map_err(|e| e.to_string())?;
            run(&c, Path::new("sim.toml")).map_err(|e| e.to_string())
        };
        let e = parse("sample_rate_hz = -5").unwrap_err();
        assert!(e.contains("sim.toml: sample_rate_hz"), "{e}");
        let e = parse("iro_deg = []").unwrap_err();
        assert!(e.contains("iro_deg"), "{e}");
        let e = parse(
            "[shoulder]\nfe = { kind = \"cosine\", from_deg = 0, to_deg = 90, period_s = 0 }",
        )
        .unwrap_err();
        assert!(e.contains("shoulder.fe") && e.contains("period_s"), "{e}");
        let e = parse("sample_rat_hz = 5").unwrap_err();
        assert!(e.contains("sample_rat_hz"), "{e}");
        let e = parse("[external_force]\nkind = \"constant\"\nforce_N = [1, 2, nan]").unwrap_err();
        assert!(e.contains("external_force"), "{e}");
    }
}

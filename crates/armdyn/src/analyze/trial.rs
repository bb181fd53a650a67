//! The trial that flows through the stages, and what each stage adds to it: the timeline, the
//! poses, the angles and loads of each arm, and the warnings.

use super::quality::SegmentQuality;
use crate::kinematics::Mirror;
use crate::kinematics::angles::JointAngles;
use crate::kinematics::markers::Timeline;
use crate::kinematics::tracking::{TrialPoses, trim};
use crate::model::{ArmLoads, ArmParameters, Side};
use crate::rotation::Sequence;
use crate::warning::Warning;
use std::path::PathBuf;

/// The joint-angle sequences (docs/conventions.md §3.1 defaults: Y-X-Z for the SC joint, Z-X-Y otherwise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleSequences {
    /// Sternoclavicular.
    pub sc: Sequence,
    /// Shoulder (humerothoracic).
    pub shoulder: Sequence,
    /// Elbow.
    pub elbow: Sequence,
    /// Wrist.
    pub wrist: Sequence,
}

impl Default for AngleSequences {
    fn default() -> Self {
        AngleSequences {
            sc: Sequence::YXZ,
            shoulder: Sequence::ZXY,
            elbow: Sequence::ZXY,
            wrist: Sequence::ZXY,
        }
    }
}

/// The part of a trial to analyse, on the file's own clock: frames as the file counts them
/// (first and last, inclusive), or times in seconds as the outputs' `time_s` gives them (a
/// TRC file's `Time`, a C3D file's `(frame − 1) / rate`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Crop {
    /// Frames `first..=last` as the file counts them.
    Frames {
        /// First frame.
        first: usize,
        /// Last frame (inclusive).
        last: usize,
    },
    /// The frames whose times lie in `start_s..=end_s`.
    Time {
        /// Start, s.
        start_s: f64,
        /// End, s.
        end_s: f64,
    },
}

impl Crop {
    /// Frames `first..=last` as the file counts them, or why not.
    pub fn frames(first: usize, last: usize) -> Result<Crop, String> {
        if first > last {
            return Err(format!(
                "'{first}:{last}': the first frame comes after the last"
            ));
        }
        Ok(Crop::Frames { first, last })
    }

    /// The frames in `start_s..=end_s` on the file's clock, or why not.
    pub fn time(start_s: f64, end_s: f64) -> Result<Crop, String> {
        if !(start_s.is_finite() && end_s.is_finite() && start_s >= 0.0) {
            return Err(format!(
                "{}: times are finite and ≥ 0",
                Crop::Time { start_s, end_s }
            ));
        }
        if start_s > end_s {
            return Err(format!(
                "{}: the start comes after the end",
                Crop::Time { start_s, end_s }
            ));
        }
        Ok(Crop::Time { start_s, end_s })
    }

    /// Parses `A:B` as frames (`--frames`), or as seconds when `time` (`--time`).
    pub fn parse(text: &str, time: bool) -> Result<Crop, String> {
        let (a, b) = text
            .split_once(':')
            .ok_or_else(|| format!("'{text}': expected FIRST:LAST"))?;
        if time {
            let p = |s: &str| {
                s.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite() && *v >= 0.0)
                    .ok_or_else(|| format!("'{s}' is not a time in seconds"))
            };
            Crop::time(p(a)?, p(b)?)
        } else {
            let p = |s: &str| {
                s.trim()
                    .parse::<usize>()
                    .map_err(|_| format!("'{s}' is not a frame number"))
            };
            Crop::frames(p(a)?, p(b)?)
        }
    }

    /// The held-frame indices of `timeline` that this crop selects, or why not: a crop that
    /// reaches outside the file (a frame before its first or after its last, a time more
    /// than half a frame beyond its first or last frame's) is refused, naming the file's
    /// frames and times; one exactly at the file's ends is the whole file.
    pub fn range(&self, timeline: &Timeline) -> Result<std::ops::Range<usize>, String> {
        let n = timeline.frames;
        let first_held = timeline.frame_number(0);
        let last_held = first_held + n.saturating_sub(1);
        let file = || {
            format!(
                "the file's frames {first_held}–{last_held} ({}–{} s)",
                seconds(timeline.time_s(0)),
                seconds(timeline.time_s(n.saturating_sub(1)))
            )
        };
        if n == 0 {
            return Err(format!("{self}: the file holds no frames"));
        }
        let (a, b) = match *self {
            Crop::Frames { first, last } => {
                if first < first_held || last > last_held {
                    return Err(format!("{self} reach outside {}", file()));
                }
                (first - first_held, last - first_held)
            }
            Crop::Time { start_s, end_s } => {
                let r = timeline.rate_hz;
                let half = 0.5 / r;
                if start_s < timeline.time_s(0) - half || end_s > timeline.time_s(n - 1) + half {
                    return Err(format!("{self} reaches outside {}", file()));
                }
                // Indices in the file, a millionth of a frame's rounding allowed (0.07 s at
                // 100 Hz is frame 7, though 0.07 × 100 = 7.000000000000001).
                let tol = 1e-6;
                let file_a = (timeline.file_index_at(start_s) - tol).ceil().max(0.0) as usize;
                let file_b = (timeline.file_index_at(end_s) + tol).floor().max(0.0) as usize;
                let a = file_a.saturating_sub(timeline.offset);
                let b = file_b.saturating_sub(timeline.offset);
                if a >= n || b < a {
                    return Err(format!("{self} holds none of {}", file()));
                }
                (a, b.min(n - 1))
            }
        };
        Ok(a..b + 1)
    }
}

/// A time in seconds for a message: three decimals, or in scientific notation when that
/// would be long (`1e300 s` is not printed with 301 digits).
pub(crate) fn seconds(t: f64) -> String {
    if t.abs() >= 1e6 {
        format!("{t:e}")
    } else {
        format!("{t:.3}")
    }
}

impl std::fmt::Display for Crop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Crop::Frames { first, last } => write!(f, "frames {first}–{last}"),
            Crop::Time { start_s, end_s } => {
                let t = |v: f64| {
                    if v.abs() >= 1e6 {
                        format!("{v:e}")
                    } else {
                        format!("{v}")
                    }
                };
                write!(f, "{}–{} s", t(*start_s), t(*end_s))
            }
        }
    }
}

/// Options of one trial's analysis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrialOptions {
    /// The joint-angle sequences.
    pub sequences: AngleSequences,
    /// Analyse only this part of the trial (times stay those of the uncropped file).
    pub crop: Option<Crop>,
    /// Keep the segment poses in the result ([`ArmResult::poses`]), e.g. for a 3-D view;
    /// otherwise they are freed once the loads are computed.
    pub keep_poses: bool,
}

impl From<AngleSequences> for TrialOptions {
    fn from(sequences: AngleSequences) -> Self {
        TrialOptions {
            sequences,
            crop: None,
            keep_poses: false,
        }
    }
}

/// One arm's results for a trial.
#[derive(Debug, Clone)]
pub struct ArmResult {
    /// The arm.
    pub side: Side,
    /// Joint angles (`None` where a segment was not calibrated).
    pub sc: Option<JointAngles>,
    /// Shoulder angles (`None` without a thorax).
    pub shoulder: Option<JointAngles>,
    /// Elbow angles.
    pub elbow: JointAngles,
    /// Wrist angles.
    pub wrist: Option<JointAngles>,
    /// Net joint loads; lab components physical, anatomical of the right-equivalent arm, in
    /// the axes that [`crate::model::ArmLoads::axes`] names.
    pub loads: ArmLoads,
    /// The segment poses, in the arm's right-equivalent space (see [`ArmResult::mirror`]),
    /// when [`TrialOptions::keep_poses`] asked for them.
    pub poses: Option<TrialPoses>,
    /// The reflection that maps this arm's physical lab data to its right-equivalent space
    /// (left arms; docs/conventions.md §2), and back.
    pub mirror: Option<Mirror>,
    /// The inertial parameters used.
    pub parameters: ArmParameters,
    /// Tracking quality per segment.
    pub quality: Vec<SegmentQuality>,
    /// Winter's residual analysis on the upper-arm markers: the suggested low-pass cutoff, Hz
    /// (the median over their coordinates; `None` if too few samples).
    pub suggested_lowpass_hz: Option<f64>,
    /// The force/torque sensor's load on the hand as the dynamics applied it, physical lab
    /// (`None`: no sensor on this arm).
    pub hand_load: Option<HandLoad>,
    /// An OpenSim model's coordinates and generalized forces (`[model]`).
    pub generalized: Option<super::opensim_model::GeneralizedForces>,
}

/// The external load on an arm's hand from its force/torque sensor, per frame, in the
/// physical lab (a left arm's reflected back from its right-equivalent space).
#[derive(Debug, Clone, PartialEq)]
pub struct HandLoad {
    /// The force on the hand, lab axes, N.
    pub force_n: Vec<nalgebra::Vector3<f64>>,
    /// The moment on the hand about `point_m`, lab axes, N·m.
    pub moment_nm: Vec<nalgebra::Vector3<f64>>,
    /// The point of application (the sensor origin), lab, m.
    pub point_m: Vec<nalgebra::Vector3<f64>>,
    /// The low-pass cutoff applied to the sensor's channels, Hz (0: none, also for channels
    /// the source had already filtered).
    pub lowpass_hz: f64,
}

impl ArmResult {
    /// Keeps the frames `a..a + n` (a crop analysed over a margin).
    pub(crate) fn trim(&mut self, a: usize, n: usize) {
        for ang in [
            self.sc.as_mut(),
            self.shoulder.as_mut(),
            Some(&mut self.elbow),
            self.wrist.as_mut(),
        ]
        .into_iter()
        .flatten()
        {
            trim(&mut ang.angles, a, n);
            trim(&mut ang.gimbal_lock, a, n);
            trim(&mut ang.rewrapped, a, n);
        }
        for j in [
            &mut self.loads.wrist,
            &mut self.loads.elbow,
            &mut self.loads.shoulder,
        ] {
            trim(&mut j.lab.force, a, n);
            trim(&mut j.lab.moment, a, n);
            trim(&mut j.anatomical.force, a, n);
            trim(&mut j.anatomical.moment, a, n);
            trim(&mut j.power_w, a, n);
        }
        if let Some(p) = self.poses.as_mut() {
            p.trim(a, n);
        }
        if let Some(h) = self.hand_load.as_mut() {
            trim(&mut h.force_n, a, n);
            trim(&mut h.moment_nm, a, n);
            trim(&mut h.point_m, a, n);
        }
    }
}

/// A trial's results.
#[derive(Debug, Clone)]
pub struct TrialResult {
    /// Trial name (file stem).
    pub name: String,
    /// The trial file.
    pub file: PathBuf,
    /// The frames' clock (rate as the file states it, the file's frame numbers).
    pub timeline: Timeline,
    /// Frame times on the file's clock, s (`(offset + k) / rate`).
    pub time_s: Vec<f64>,
    /// One entry per analysed side.
    pub arms: Vec<ArmResult>,
    /// Warnings (gaps, fills, outliers, assumptions), in stage order.
    pub warnings: Vec<Warning>,
}

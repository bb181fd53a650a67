//! Segment poses as input (`[poses]`, docs/conventions.md §2.1): the C3D `ROTATION` signals of
//! Theia3D or Visual3D give each segment's pose directly, in place of the static calibration
//! and the marker tracking. Plug-in Gait's segments ([`super::plug_in_gait`], §2.2), built
//! from markers frame by frame, take the same path as [`PoseSource::PlugInGait`] poses.
//!
//! - **Frames.** A signal's 4×4 matrix takes its local coordinates to the lab. With
//!   `axes = "theia3d"` its origin is the segment's proximal joint, Z runs from the distal end
//!   to the proximal one and X points to the subject's right on both sides (Y = Z × X is then
//!   anterior); the ISB frame of §2 is X_isb = Y, Y_isb = Z, Z_isb = X for a right segment
//!   ([`isb_axes`]). A left segment is reflected through the thorax's sagittal plane into the
//!   right-equivalent space as marker data are (§2), its lateral axis being −X.
//! - **Joint centres** are the pose origins: the upper arm's is GH, the forearm's EJC, the
//!   hand's WJC. Segment lengths are the median distances between consecutive origins
//!   ([`pose_subject`]); the hand's from its distal end where the construction gives one
//!   (Plug-in Gait's hand centre), else from stature. The thorax and clavicles give
//!   orientations only.
//! - **Frames without a pose** (a negative `ROTATION` residual) are gaps: filled by a cubic up
//!   to `max_gap_frames`, else left empty, each named in a warning. ROTATION poses are then
//!   low-passed at `lowpass_hz` as marker trajectories are: the origin and three points 0.1 m
//!   along the axes, refitted as a rigid body in each frame. (Plug-in Gait's markers were
//!   low-passed before the construction: its poses are not filtered again.)

use super::AnalyzeError;
use super::calibration::{StaticWindow, SubjectModel, WindowChoice};
use super::external_load::AnalogChannels;
use crate::kinematics::calibration::{Calibration, SegmentCalibration};
use crate::kinematics::cluster::fit_rigid;
use crate::kinematics::frames::AnatomicalFrame;
use crate::kinematics::markers::{MarkerData, MarkerError, Timeline};
use crate::kinematics::tracking::{
    MAX_COORDINATE_M, MarkerPreparation, SegmentTrack, TrialPoses, leave_out_far, marker_filter,
};
use crate::kinematics::{Mirror, SegmentKind};
use crate::model::{ArmParameters, Side};
use crate::subject::{ConfigError, PoseAxes, PosesConfig, SubjectFile};
use crate::warning::{Warning, WarningKind};
use nalgebra::{Matrix3, Vector3};
use std::path::{Path, PathBuf};

/// Distance of the virtual points along each axis that carry a pose through the filter, m.
const AXIS_POINT_M: f64 = 0.1;

/// The largest offset of a segment's distal origin from its proximal neighbour's long axis,
/// as a fraction of their distance, before the axis convention is refused: the next joint
/// centre must lie along −Y_isb.
pub const MAX_OFF_AXIS: f64 = 0.25;

/// A segment order for lengths: proximal → distal.
const KINDS: [SegmentKind; 5] = [
    SegmentKind::Thorax,
    SegmentKind::Clavicle,
    SegmentKind::UpperArm,
    SegmentKind::Forearm,
    SegmentKind::Hand,
];

/// A segment's pose over the whole trial, in the physical lab: origin (its proximal joint
/// centre), anterior, proximal and right axes (NaN where the frame has no pose).
#[derive(Debug, Clone)]
pub struct Signal {
    /// What poses it: the ROTATION signal's label, or a description of its construction.
    pub label: String,
    /// The subject-file key that makes it (for messages).
    pub key: String,
    /// The trial's markers it is built from (indices into its [`MarkerData`]); empty for a
    /// ROTATION signal. A gap names those missing in it.
    pub markers: Vec<usize>,
    /// Origin, m.
    pub origin: Vec<Vector3<f64>>,
    /// ISB X.
    pub anterior: Vec<Vector3<f64>>,
    /// ISB Y.
    pub proximal: Vec<Vector3<f64>>,
    /// The subject's right (ISB Z of a right segment).
    pub right: Vec<Vector3<f64>>,
    /// The segment's distal end where the construction gives it (Plug-in Gait's hand
    /// centre), m.
    pub distal: Option<Vec<Vector3<f64>>>,
}

impl Signal {
    /// A signal of `n` frames without a pose.
    pub fn empty(label: String, key: String, markers: Vec<usize>, n: usize) -> Self {
        let nan = vec![Vector3::repeat(f64::NAN); n];
        Signal {
            label,
            key,
            markers,
            origin: nan.clone(),
            anterior: nan.clone(),
            proximal: nan.clone(),
            right: nan,
            distal: None,
        }
    }

    fn valid(&self, k: usize) -> bool {
        self.origin[k].x.is_finite()
    }
}

/// Where a pose trial's segment poses come from.
#[derive(Debug, Clone, PartialEq)]
pub enum PoseSource {
    /// The C3D `ROTATION` signals, with their axis convention.
    Rotation(PoseAxes),
    /// Plug-in Gait's construction from the markers, with each side's measurements
    /// described.
    PlugInGait(Vec<(Side, String)>),
}

impl PoseSource {
    /// For the calibration note of `side` and messages.
    fn describe(&self, side: Side) -> String {
        match self {
            PoseSource::Rotation(axes) => {
                format!("the ROTATION signals (axes = \"{}\")", axes.name())
            }
            PoseSource::PlugInGait(m) => format!(
                "Plug-in Gait's construction from the markers ({})",
                m.iter()
                    .find(|(s, _)| *s == side)
                    .map_or("", |(_, d)| d.as_str())
            ),
        }
    }
}

/// The ISB axes (anterior, proximal, right) of a pose's rotation block `m` (rows), by the
/// signal's convention.
pub fn isb_axes(axes: PoseAxes, m: &[[f64; 3]; 3]) -> [Vector3<f64>; 3] {
    let col = |c: usize| Vector3::new(m[0][c], m[1][c], m[2][c]);
    match axes {
        PoseAxes::Theia3d => [col(1), col(2), col(0)],
        PoseAxes::Isb => [col(0), col(1), col(2)],
    }
}

/// A trial's segment poses, read from its `ROTATION` group or built by Plug-in Gait.
#[derive(Debug, Clone)]
pub struct PoseTrial {
    /// The trial.
    pub source: PathBuf,
    /// Where the poses come from.
    pub from: PoseSource,
    /// Per side in `sides` order, per segment kind (in [`KINDS`] order) its signal.
    signals: Vec<[Option<Signal>; 5]>,
    sides: Vec<Side>,
    /// Warnings of the construction (Plug-in Gait).
    pub warnings: Vec<Warning>,
}

fn kind_index(kind: SegmentKind) -> usize {
    KINDS.iter().position(|k| *k == kind).unwrap_or(0)
}

impl PoseTrial {
    /// A pose trial from signals built elsewhere: per side of `sides`, its thorax, clavicle,
    /// upper arm, forearm and hand (each optional).
    pub fn new(
        source: PathBuf,
        from: PoseSource,
        sides: Vec<Side>,
        signals: Vec<[Option<Signal>; 5]>,
        warnings: Vec<Warning>,
    ) -> Self {
        PoseTrial {
            source,
            from,
            signals,
            sides,
            warnings,
        }
    }
}

/// Reads trial `path`'s poses (and its analog channels or sensor CSV) as `subject`'s
/// `[poses]` maps them. The returned [`MarkerData`] holds one trajectory per mapped signal
/// (its origin, labelled by the signal), after the file's own points if it has any: it gives
/// the trial's clock, crops and the 3-D view.
///
/// Every pose source's poses then pass [`check_poses`]: gravity against the thorax, and each
/// arm on its side of it.
pub fn read_pose_trial(
    subject: &SubjectFile,
    subject_path: &Path,
    path: &Path,
) -> Result<(MarkerData, AnalogChannels, PoseTrial), AnalyzeError> {
    let (markers, analogs, mut poses) = match subject.pose_source() {
        crate::subject::PoseSource::PlugInGait => {
            super::plug_in_gait::read_trial(subject, subject_path, path)?
        }
        _ => read_rotation_trial(subject, subject_path, path)?,
    };
    check_poses(subject, subject_path, &markers, &mut poses)?;
    Ok((markers, analogs, poses))
}

/// A trial's `ROTATION` poses as `[poses]` maps them (translations beyond
/// [`MAX_COORDINATE_M`] left out, named).
fn read_rotation_trial(
    subject: &SubjectFile,
    subject_path: &Path,
    path: &Path,
) -> Result<(MarkerData, AnalogChannels, PoseTrial), AnalyzeError> {
    let cfg = poses_config(subject, subject_path)?;
    let in_c3d_sensor = subject.sensor.as_ref().is_some_and(|s| s.csv.is_none());
    let opts = armdyn_c3d::ReadOptions {
        point_units: subject.processing.point_units.clone(),
        ..Default::default()
    };
    let mut c3d = if in_c3d_sensor {
        armdyn_c3d::read_file(path, &opts)
    } else {
        armdyn_c3d::read_file_points(path, &opts)
    }
    .map_err(MarkerError::from)?;
    let Some(rot) = c3d.rotations.take() else {
        return Err(ConfigError::new(
            subject_path,
            "poses",
            format!(
                "{}: the file has no ROTATION group (no segment poses): without [poses] the trial is analysed from its markers",
                path.display()
            ),
        )
        .into());
    };
    if rot.to_metres.is_none() {
        return Err(ConfigError::new(
            subject_path,
            "processing.point_units",
            format!(
                "{}: the ROTATION translations' unit {:?} is unknown: state it with [processing] point_units or --units",
                path.display(),
                rot.units
            ),
        )
        .into());
    }
    let n = rot.frame_count;
    let timeline = Timeline {
        rate_hz: rot.rate_hz,
        first_frame: c3d.points.first_frame as usize,
        offset: 0,
        frames: n,
        start_s: crate::kinematics::markers::c3d_start_s(
            c3d.points.first_frame as usize,
            rot.rate_hz,
        ),
    };
    let mut far_warnings = Vec::new();
    let mut signals = Vec::new();
    let mut origins: Vec<(String, Vec<Vector3<f64>>)> = Vec::new();
    for &side in &subject.sides {
        let mut per: [Option<Signal>; 5] = Default::default();
        for kind in KINDS {
            let (Some(label), key) = cfg.label(side, kind) else {
                continue;
            };
            let i = rot.index_of(label).ok_or_else(|| {
                ConfigError::new(
                    subject_path,
                    key,
                    format!(
                        "{}: no ROTATION signal is labelled '{label}'; the file's are: {}",
                        path.display(),
                        rot.labels.join(", ")
                    ),
                )
            })?;
            let mut s = Signal::empty(rot.labels[i].clone(), key.to_string(), Vec::new(), n);
            for k in 0..n {
                if let (Some(m), Some(o)) = (rot.rotation(i, k), rot.origin_m(i, k)) {
                    let [a, p, r] = isb_axes(cfg.axes, &m);
                    s.origin[k] = Vector3::from(o);
                    s.anterior[k] = a;
                    s.proximal[k] = p;
                    s.right[k] = r;
                }
            }
            // A translation no lab can hold: the frame has no pose (named once per signal).
            let far = leave_out_far(&mut s.origin, &timeline);
            if !origins.iter().any(|(l, _)| *l == s.label) {
                let segment = if kind == SegmentKind::Thorax {
                    "thorax".to_string()
                } else {
                    format!("{side} {}", kind.name())
                };
                let mut w = Warning::from_episodes(
                    WarningKind::MarkerOutlier,
                    format!(
                        "{segment}: pose '{}' has a translation beyond {MAX_COORDINATE_M} m (a reconstruction or export fault)",
                        s.label
                    ),
                    "left out there (no pose: a gap)",
                    &far,
                )
                .map(|w| {
                    w.file(path)
                        .segment(kind.name())
                        .markers(std::slice::from_ref(&s.label))
                });
                if kind != SegmentKind::Thorax {
                    w = w.map(|w| w.side(side));
                }
                far_warnings.extend(w);
                origins.push((s.label.clone(), s.origin.clone()));
            }
            per[kind_index(kind)] = Some(s);
        }
        signals.push(per);
    }
    let mut markers = if c3d.points.count() > 0 {
        MarkerData::take_from_c3d(&mut c3d, path, subject.processing.point_units.as_deref())?
    } else {
        MarkerData {
            source: path.to_path_buf(),
            rate_hz: rot.rate_hz,
            first_frame: c3d.points.first_frame as usize,
            offset: 0,
            start_s: timeline.start_s,
            labels: Vec::new(),
            positions: Vec::new(),
            warnings: crate::kinematics::markers::c3d_reader_warnings(
                &c3d,
                subject.processing.point_units.is_some(),
            ),
            vertical_hint: None,
        }
    };
    if markers.frame_count() > 0 && markers.frame_count() != n {
        return Err(AnalyzeError::Crop {
            file: path.to_path_buf(),
            message: format!(
                "the file's points have {} frames and its ROTATION poses {n}: they cannot be analysed together",
                markers.frame_count()
            ),
        });
    }
    for (label, o) in origins {
        markers.labels.push(label);
        markers.positions.push(o);
    }
    let analogs = match subject
        .sensor
        .as_ref()
        .and_then(|s| s.csv.as_ref().map(|c| (s, c)))
    {
        Some((s, c)) => AnalogChannels::from_csv(
            s,
            c,
            path,
            markers.rate_hz,
            markers.frame_count(),
            subject.processing.lowpass_hz,
        )?,
        None => AnalogChannels::take_from_c3d(&mut c3d),
    };
    Ok((
        markers,
        analogs,
        PoseTrial {
            source: path.to_path_buf(),
            from: PoseSource::Rotation(cfg.axes),
            signals,
            sides: subject.sides.clone(),
            warnings: far_warnings,
        },
    ))
}

/// The checks every pose source's poses pass once read (ROTATION signals, Plug-in Gait), as
/// the static calibration's do:
///
/// - **gravity** against the thorax's long axis, its mean over the trial's posed frames
///   (or, without a thorax pose, the markers' heights), by the marker path's own check
///   (`analyze::calibration::check_gravity_against`: its size first, `[static] lying`
///   honoured);
/// - **sides**: each arm's shoulder centre (the upper arm's origin) must lie on its own side
///   of the thorax's sagittal plane (through its origin, normal to its right axis), in the
///   median over the frames where both are posed: refused otherwise (the right and left
///   signals are exchanged; a shoulder cannot cross the midline). The elbow and wrist can
///   (a hand on the other shoulder): a forearm or hand whose median is across is a warning.
pub fn check_poses(
    subject: &SubjectFile,
    subject_path: &Path,
    markers: &MarkerData,
    poses: &mut PoseTrial,
) -> Result<(), AnalyzeError> {
    let trial = poses.source.clone();
    // The axis convention first: a wrong one also turns the thorax's long axis.
    for &side in &poses.sides {
        let sig = |k| poses.signal(side, k);
        let chain = [
            sig(SegmentKind::UpperArm),
            sig(SegmentKind::Forearm),
            sig(SegmentKind::Hand),
        ];
        for (what, pair) in ["upper arm", "forearm"].iter().zip(chain.windows(2)) {
            if let [Some(p), Some(d)] = pair {
                length_between(p, d, what, side, &poses.from, subject_path, &trial)?;
            }
        }
    }
    let thorax = poses
        .sides
        .first()
        .and_then(|&s| poses.signal(s, SegmentKind::Thorax))
        .cloned();
    let up = thorax.as_ref().and_then(|t| {
        let axes: Vec<Vector3<f64>> = (0..t.origin.len())
            .filter(|&k| t.valid(k))
            .filter_map(|k| t.proximal[k].try_normalize(0.0))
            .collect();
        (!axes.is_empty()).then(|| super::calibration::ThoraxUp {
            up: axes.iter().sum::<Vector3<f64>>() / axes.len() as f64,
            what: format!(
                "the thorax pose '{}' of {} (its mean over {} frames)",
                t.label,
                trial.display(),
                axes.len()
            ),
        })
    });
    super::calibration::check_gravity_against(
        subject,
        subject_path,
        up,
        markers,
        &format!("the poses of {}", trial.display()),
        &mut poses.warnings,
    )?;
    let Some(t) = thorax else {
        return Ok(());
    };
    let mut warnings = Vec::new();
    for &side in &poses.sides {
        let own = if side == Side::Right { 1.0 } else { -1.0 };
        let (here, there) = if side == Side::Right {
            ("right", "left")
        } else {
            ("left", "right")
        };
        for kind in [
            SegmentKind::UpperArm,
            SegmentKind::Forearm,
            SegmentKind::Hand,
        ] {
            let Some(s) = poses.signal(side, kind) else {
                continue;
            };
            let lateral: Vec<f64> = (0..s.origin.len().min(t.origin.len()))
                .filter(|&k| s.valid(k) && t.valid(k))
                .filter_map(|k| {
                    let r = t.right[k].try_normalize(0.0)?;
                    Some(own * (s.origin[k] - t.origin[k]).dot(&r))
                })
                .collect();
            let frames = lateral.len();
            let Some(m) = median(lateral) else {
                continue;
            };
            if m >= 0.0 {
                continue;
            }
            let (joint, what) = match kind {
                SegmentKind::UpperArm => ("shoulder centre", "upper arm"),
                SegmentKind::Forearm => ("elbow centre", "forearm"),
                _ => ("wrist centre", "hand"),
            };
            let found = format!(
                "{}: the {side} {what}'s pose '{}' has its origin (the {joint}) on the subject's {there}, {:.0} mm across the thorax's sagittal plane (the plane of '{}' through its origin, normal to its right axis; median over {frames} frames)",
                trial.display(),
                s.label,
                -1000.0 * m,
                t.label
            );
            if kind == SegmentKind::UpperArm {
                return Err(ConfigError::new(
                    subject_path,
                    s.key.as_str(),
                    format!(
                        "{found}: a {here} shoulder cannot lie there. Are the {here} and {there} arms exchanged (the signals or markers mapped to {side} are the {there} arm's)?"
                    ),
                )
                .into());
            }
            warnings.push(
                Warning::new(
                    WarningKind::Calibration,
                    format!(
                        "{found}: the {here} arm reaches across the body for most of the trial, or the {here} and {there} arms are exchanged"
                    ),
                )
                .file(&trial)
                .side(side)
                .segment(kind.name())
                .markers(std::slice::from_ref(&s.label)),
            );
        }
    }
    poses.warnings.extend(warnings);
    Ok(())
}

fn poses_config<'a>(
    subject: &'a SubjectFile,
    subject_path: &Path,
) -> Result<&'a PosesConfig, ConfigError> {
    subject
        .poses
        .as_ref()
        .ok_or_else(|| ConfigError::new(subject_path, "poses", "no [poses] table".to_string()))
}

impl PoseTrial {
    fn side(&self, side: Side) -> &[Option<Signal>; 5] {
        let i = self.sides.iter().position(|s| *s == side).unwrap_or(0);
        &self.signals[i]
    }

    /// Arm `side`'s pose of `kind` (the thorax is the same for both sides), unfiltered.
    pub fn signal(&self, side: Side, kind: SegmentKind) -> Option<&Signal> {
        self.side(side)[kind_index(kind)].as_ref()
    }

    /// The reflection of `side`'s data: none for a right arm; for a left one, through the
    /// thorax's sagittal plane (its origin and right axis) in its first posed frame, else
    /// through the left upper arm's.
    fn mirror(&self, side: Side) -> Option<Mirror> {
        if side == Side::Right {
            return None;
        }
        let s = self
            .signal(side, SegmentKind::Thorax)
            .filter(|s| (0..s.origin.len()).any(|k| s.valid(k)))
            .or(self.signal(side, SegmentKind::UpperArm))?;
        let k = (0..s.origin.len()).find(|&k| s.valid(k))?;
        Some(Mirror {
            point: s.origin[k],
            normal: s.right[k].normalize(),
        })
    }

    /// Each frame's upper-arm, forearm and hand length (SJC–EJC, EJC–WJC, WJC–the hand's
    /// distal end: the pose origins and the hand's `distal`) over `lengths`, for the frames
    /// `range` of the trial; NaN where a pose is missing. `None` without a hand pose or its
    /// distal end (Plug-in Gait's `per_frame_lengths`).
    pub fn length_scales(
        &self,
        side: Side,
        range: std::ops::Range<usize>,
        lengths: &armdyn_bsp::SegmentLengths,
    ) -> Option<[Vec<f64>; 3]> {
        let ua = self.signal(side, SegmentKind::UpperArm)?;
        let fa = self.signal(side, SegmentKind::Forearm)?;
        let ha = self.signal(side, SegmentKind::Hand)?;
        let ho = ha.distal.as_ref()?;
        let ratio = |a: &[Vector3<f64>], b: &[Vector3<f64>], l: f64| -> Vec<f64> {
            range.clone().map(|k| (a[k] - b[k]).norm() / l).collect()
        };
        Some([
            ratio(&ua.origin, &fa.origin, lengths.upper_arm_m),
            ratio(&fa.origin, &ha.origin, lengths.forearm_m),
            ratio(&ha.origin, ho, lengths.hand_m),
        ])
    }

    /// Arm `side`'s poses over `markers`' frames (`markers.offset ..`, a crop of the trial),
    /// in the right-equivalent space: gaps filled up to `max_gap_frames` and low-passed as
    /// marker trajectories are, each gap named in a warning.
    pub fn track_arm(
        &self,
        subject: &SubjectFile,
        cal: &Calibration,
        markers: &MarkerData,
    ) -> Result<TrialPoses, AnalyzeError> {
        let side = cal.side;
        let n = markers.frame_count();
        let range = markers.offset..markers.offset + n;
        let opts = subject.tracking();
        // Plug-in Gait's poses come from markers already filtered (and their construction
        // must hold frame by frame): not filtered again.
        let filter = match self.from {
            PoseSource::PlugInGait(_) => None,
            PoseSource::Rotation(_) => marker_filter(&opts, markers.rate_hz, &markers.source)?,
        };
        let mut prep = MarkerPreparation::new(filter, opts.max_gap_frames, n);
        let timeline = markers.timeline();
        // The thorax is shared: its gaps are named once, with the first side.
        let first_side = self.sides.first() == Some(&side);
        // The construction's own warnings: this side's, and those of no side once.
        let mut warnings: Vec<Warning> = self
            .warnings
            .iter()
            .filter(|w| w.side.map_or(first_side, |s| s == side))
            .cloned()
            .collect();
        let mut track = |kind: SegmentKind| -> Option<SegmentTrack> {
            let s = self.signal(side, kind)?;
            let mut scratch = Vec::new();
            let named = if kind == SegmentKind::Thorax && !first_side {
                &mut scratch
            } else {
                &mut warnings
            };
            Some(track_signal(
                s,
                kind,
                side,
                cal.mirror.as_ref(),
                range.clone(),
                &mut prep,
                &timeline,
                opts.max_gap_frames,
                markers,
                named,
            ))
        };
        let thorax = track(SegmentKind::Thorax);
        let clavicle = track(SegmentKind::Clavicle);
        let upper_arm = track(SegmentKind::UpperArm);
        let forearm = track(SegmentKind::Forearm);
        let hand = track(SegmentKind::Hand);
        let (Some(upper_arm), Some(forearm)) = (upper_arm, forearm) else {
            return Err(ConfigError::new(
                &markers.source,
                "poses",
                format!("side '{side}' needs its upper arm and forearm poses"),
            )
            .into());
        };
        Ok(TrialPoses {
            rate_hz: markers.rate_hz,
            frame_count: n,
            thorax,
            clavicle,
            upper_arm,
            forearm,
            hand,
            warnings,
            coordinates: None,
        })
    }
}

/// One segment's track from its signal over `range`: the origin and three points along the
/// ISB axes (reflected for a left arm, whose lateral axis is −right), gap-filled and
/// low-passed, refitted per frame.
#[allow(clippy::too_many_arguments)]
fn track_signal(
    s: &Signal,
    kind: SegmentKind,
    side: Side,
    mirror: Option<&Mirror>,
    range: std::ops::Range<usize>,
    prep: &mut MarkerPreparation,
    timeline: &Timeline,
    max_gap_frames: usize,
    markers: &MarkerData,
    warnings: &mut Vec<Warning>,
) -> SegmentTrack {
    let file = markers.source.as_path();
    let n = range.len();
    let lateral = if side == Side::Right { 1.0 } else { -1.0 };
    let d = AXIS_POINT_M;
    let point = |j: usize, k: usize| -> Vector3<f64> {
        let o = s.origin[k];
        let p = match j {
            0 => o,
            1 => o + d * s.anterior[k],
            2 => o + d * s.proximal[k],
            _ => o + d * lateral * s.right[k],
        };
        match mirror {
            Some(m) => m.apply(&p),
            None => p,
        }
    };
    let mut cols: [[Vec<f64>; 3]; 4] = std::array::from_fn(|j| {
        std::array::from_fn(|c| range.clone().map(|k| point(j, k)[c]).collect())
    });
    for c in cols.iter_mut() {
        prep.fill_and_smooth(c);
    }
    let local = [
        Vector3::zeros(),
        Vector3::new(d, 0.0, 0.0),
        Vector3::new(0.0, d, 0.0),
        Vector3::new(0.0, 0.0, d),
    ];
    let nan3 = Vector3::repeat(f64::NAN);
    let mut t = SegmentTrack {
        kind,
        rotation: vec![Matrix3::repeat(f64::NAN); n],
        origin: vec![nan3; n],
        rms_m: vec![f64::NAN; n],
        markers: vec![s.label.clone()],
        marker_residual_m: Vec::new(),
        reconstructed: Vec::new(),
    };
    let mut observed = [Vector3::zeros(); 4];
    let frames = t
        .rotation
        .iter_mut()
        .zip(t.origin.iter_mut())
        .zip(t.rms_m.iter_mut())
        .enumerate();
    for (k, ((rotation, origin), rms)) in frames {
        for (o, c) in observed.iter_mut().zip(&cols) {
            *o = Vector3::new(c[0][k], c[1][k], c[2][k]);
        }
        if observed.iter().any(|p| !p.x.is_finite()) {
            continue;
        }
        if let Ok(fit) = fit_rigid(&local, &observed) {
            *rotation = fit.rotation;
            *origin = fit.translation;
            *rms = fit.rms_m;
        }
    }
    // One warning per run of frames without a pose: filled by a cubic, or left empty.
    let segment = kind.name();
    let mut k = 0;
    while k < n {
        if s.valid(range.start + k) {
            k += 1;
            continue;
        }
        let a = k;
        while k < n && !s.valid(range.start + k) {
            k += 1;
        }
        let b = k - 1;
        let span = timeline.span(a, b);
        let frames = b + 1 - a;
        let filled = (a..=b).all(|j| t.tracked(j));
        let (kind_w, how) = if filled {
            (
                WarningKind::GapCubicFilled,
                "filled by a cubic through the neighbouring poses".to_string(),
            )
        } else {
            (
                WarningKind::GapLeftEmpty,
                format!(
                    "left empty (at the trial's edge, or longer than max_gap_frames = {max_gap_frames}): the segment is not tracked there and its cells are empty"
                ),
            )
        };
        // A built pose names the markers missing in the gap; a ROTATION signal, itself.
        let missing: Vec<&str> = s
            .markers
            .iter()
            .filter(|&&i| {
                markers.positions[i][a..=b]
                    .iter()
                    .any(|p| !p.iter().all(|c| c.is_finite()))
            })
            .map(|&i| markers.labels[i].as_str())
            .collect();
        let why = match (s.markers.is_empty(), missing.as_slice()) {
            (true, _) => {
                "the ROTATION residual marks no pose, or its translation was left out".to_string()
            }
            (false, []) => {
                "the construction is degenerate there: coincident or collinear markers".to_string()
            }
            (false, [one]) => format!("marker {one} missing"),
            (false, many) => format!("markers {} missing", many.join(", ")),
        };
        let named: Vec<&str> = if s.markers.is_empty() {
            vec![s.label.as_str()]
        } else {
            missing
        };
        let gap = crate::warning::PoseGap {
            side,
            segment: segment.to_string(),
            pose: s.label.clone(),
            frames,
            why,
            how,
        };
        let mut w = Warning::new(kind_w, gap.message(&span))
            .file(file)
            .side(side)
            .segment(segment)
            .markers(&named)
            .frames(span);
        // Merged with the other segments' over the same frames (`merge_pose_gaps`).
        w.pose_gap = Some(Box::new(gap));
        warnings.push(w);
    }
    t
}

/// The median of `v` (NaN-free), or `None` when empty.
fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    Some(if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    })
}

/// The distance from `p`'s origin to `d`'s over the frames where both are posed (median),
/// checked to lie along −Y_isb of `p` (refused otherwise: the axis convention is wrong).
#[allow(clippy::too_many_arguments)]
fn length_between(
    p: &Signal,
    d: &Signal,
    what: &str,
    side: Side,
    from: &PoseSource,
    subject_path: &Path,
    trial: &Path,
) -> Result<f64, AnalyzeError> {
    let (mut len, mut off, mut along) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..p.origin.len() {
        if !(p.valid(k) && d.valid(k)) {
            continue;
        }
        let v = d.origin[k] - p.origin[k];
        let l = v.norm();
        let y = v.dot(&p.proximal[k]);
        len.push(l);
        along.push(y);
        off.push((l * l - y * y).max(0.0).sqrt());
    }
    let (Some(l), Some(y), Some(o)) = (median(len), median(along), median(off)) else {
        return Err(AnalyzeError::Crop {
            file: trial.to_path_buf(),
            message: format!(
                "'{}' and '{}' are never posed in the same frame: the {what} length cannot be measured",
                p.label, d.label
            ),
        });
    };
    if !(y < 0.0 && o <= MAX_OFF_AXIS * l) {
        return Err(ConfigError::new(
            subject_path,
            d.key.as_str(),
            format!(
                "{}: the origin of '{}' is not along the long axis of '{}' (median {:.1} mm along its proximal axis, {:.1} mm off it, of {:.1} mm): from {} the next joint centre must lie along −Y (ISB); is this the right signal, and the right axes convention?",
                trial.display(),
                d.label,
                p.label,
                1000.0 * y,
                1000.0 * o,
                1000.0 * l,
                from.describe(side)
            ),
        )
        .into());
    }
    Ok(l)
}

/// The subject model of a pose analysis: no static trial; per side the segments `[poses]`
/// maps, the upper arm and forearm lengths from `trial`'s pose origins, the hand's from
/// stature, and the body segment parameters as usual.
pub fn pose_subject(
    subject: &SubjectFile,
    subject_path: &Path,
    trial: &Path,
) -> Result<SubjectModel, AnalyzeError> {
    let (markers, _, poses) = read_pose_trial(subject, subject_path, trial)?;
    let n = markers.frame_count();
    let timeline = markers.timeline();
    let mut model = SubjectModel {
        subject: subject.clone(),
        subject_path: subject_path.to_path_buf(),
        static_window: StaticWindow {
            file: format!(
                "{} ({} poses, no static trial)",
                trial.display(),
                match poses.from {
                    PoseSource::Rotation(_) => "ROTATION",
                    PoseSource::PlugInGait(_) => "Plug-in Gait",
                }
            ),
            choice: WindowChoice::Whole,
            frames: timeline.span(0, n.saturating_sub(1)),
            movement: Vec::new(),
        },
        calibrations: Vec::new(),
        parameters: Vec::new(),
        lengths: Vec::new(),
        residuals: Vec::new(),
        probed: Vec::new(),
        warnings: markers
            .warnings
            .iter()
            .map(|w| Warning::new(WarningKind::Reader, w.clone()).file(trial))
            .collect(),
    };
    model
        .warnings
        .extend(super::calibration::gravity_warning(subject, subject_path));
    model
        .warnings
        .extend(super::external_load::no_sensor_warning(subject, trial));
    for &side in &subject.sides {
        let sig = |k| poses.signal(side, k);
        let (Some(ua), Some(fa)) = (sig(SegmentKind::UpperArm), sig(SegmentKind::Forearm)) else {
            return Err(ConfigError::new(
                subject_path,
                "poses",
                format!("side '{side}' needs its upper arm and forearm poses"),
            )
            .into());
        };
        let mirror = poses.mirror(side);
        let upper_arm_m =
            length_between(ua, fa, "upper arm", side, &poses.from, subject_path, trial)?;
        let hand = sig(SegmentKind::Hand);
        let forearm_m = match hand {
            Some(h) => Some(length_between(
                fa,
                h,
                "forearm",
                side,
                &poses.from,
                subject_path,
                trial,
            )?),
            None => None,
        };
        // The hand's distal end, where the construction gives it (Plug-in Gait's HO).
        let hand_m = hand.and_then(|h| {
            let d = h.distal.as_ref()?;
            median(
                (0..n)
                    .filter(|&k| h.valid(k) && d[k].x.is_finite())
                    .map(|k| (d[k] - h.origin[k]).norm())
                    .collect(),
            )
        });
        let from_stature = armdyn_bsp::SegmentLengths::from_stature(subject.height_m, subject.sex)
            .map_err(|e| ConfigError::new(subject_path, "height_m", e.to_string()))?;
        let lengths = armdyn_bsp::SegmentLengths {
            upper_arm_m,
            forearm_m: forearm_m.unwrap_or(from_stature.forearm_m),
            hand_m: hand_m.unwrap_or(from_stature.hand_m),
            thorax_m: from_stature.thorax_m,
        };
        let note = |w: String| {
            Warning::new(WarningKind::Calibration, format!("{side} {w}"))
                .note()
                .file(trial)
                .side(side)
        };
        model.warnings.push(note(format!(
            "segments posed from {} ({}): joint centres are the pose origins, upper arm {:.3} m (GH → EJC){}{}",
            poses.from.describe(side),
            KINDS
                .iter()
                .filter_map(|k| sig(*k).map(|s| format!("{} '{}'", k.name(), s.label)))
                .collect::<Vec<_>>()
                .join(", "),
            upper_arm_m,
            match forearm_m {
                Some(f) => format!(", forearm {f:.3} m (EJC → WJC)"),
                None => format!(
                    ", forearm from stature ({:.3} m): no hand pose",
                    lengths.forearm_m
                ),
            },
            match hand_m {
                Some(h) => format!(", hand {h:.3} m (WJC → hand centre)"),
                None => format!(
                    "; hand length from stature ({:.3} m): the poses do not give the hand's distal end",
                    lengths.hand_m
                ),
            }
        )));
        let bsp = super::calibration::arm_parameters(
            subject,
            subject_path,
            side,
            &lengths,
            &mut model.warnings,
        )?;
        super::calibration::check_lengths(
            subject,
            subject_path,
            trial,
            side,
            &lengths,
            &from_stature,
        )?;
        // The pose in the first frame where the upper arm is posed stands for the static
        // frame (reports only: nothing is calibrated from it).
        let k0 = (0..n).find(|&k| ua.valid(k)).unwrap_or(0);
        let seg = |kind: SegmentKind| {
            sig(kind).map(|s| {
                let lateral = if side == Side::Right { 1.0 } else { -1.0 };
                let m = |v: Vector3<f64>| match &mirror {
                    Some(m) => m.polar(&v),
                    None => v,
                };
                let o = match &mirror {
                    Some(m) => m.apply(&s.origin[k0]),
                    None => s.origin[k0],
                };
                SegmentCalibration {
                    kind,
                    markers: vec![s.label.clone()],
                    local: Vec::new(),
                    rigid: true,
                    static_frame: AnatomicalFrame {
                        rotation: Matrix3::from_columns(&[
                            m(s.anterior[k0]),
                            m(s.proximal[k0]),
                            m(lateral * s.right[k0]),
                        ]),
                        origin: o,
                    },
                }
            })
        };
        let cal = Calibration {
            side,
            mirror,
            thorax: seg(SegmentKind::Thorax),
            clavicle: seg(SegmentKind::Clavicle),
            upper_arm: seg(SegmentKind::UpperArm).expect("mapped"),
            forearm: seg(SegmentKind::Forearm).expect("mapped"),
            hand: seg(SegmentKind::Hand),
            upper_arm_length_m: lengths.upper_arm_m,
            forearm_length_m: lengths.forearm_m,
            hand_length_m: None,
            warnings: Vec::new(),
            notes: Vec::new(),
            axis_warnings: Vec::new(),
            model_chain: None,
        };
        model.parameters.push(ArmParameters::from(&bsp));
        model.lengths.push(lengths);
        model.calibrations.push(cal);
    }
    Ok(model)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// For any rotation, the ISB axes of a Theia3D pose are a rotation (right-handed),
        /// its columns Y, Z, X; of an ISB pose, its own columns.
        #[test]
        fn theia_axes_map_to_a_right_handed_isb_frame(
            a in -3.1f64..3.1, b in -1.5f64..1.5, c in -3.1f64..3.1
        ) {
            let r = nalgebra::Rotation3::from_euler_angles(a, b, c).into_inner();
            let m: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)]));
            let [x, y, z] = isb_axes(PoseAxes::Theia3d, &m);
            let isb = Matrix3::from_columns(&[x, y, z]);
            prop_assert!((isb.determinant() - 1.0).abs() < 1e-12);
            prop_assert!((isb.transpose() * isb - Matrix3::identity()).amax() < 1e-12);
            prop_assert!((x - r.column(1)).amax() < 1e-15);
            prop_assert!((y - r.column(2)).amax() < 1e-15);
            prop_assert!((z - r.column(0)).amax() < 1e-15);
            let [x, y, z] = isb_axes(PoseAxes::Isb, &m);
            prop_assert!((Matrix3::from_columns(&[x, y, z]) - r).amax() < 1e-15);
        }
    }

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(Vec::new()), None);
    }
}

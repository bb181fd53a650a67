//! Measured trials (`armdyn analyze`): one [`TrialResult`] flows through the stages, each in
//! its own file, in the order of the data's path:
//!
//! 1. [`markers`]: read the trial (points in metres, analog channels or the sensor's CSV);
//!    then crop it ([`Crop`]), keeping the file's frame numbers and clock;
//! 2. [`calibration`]: the static pose (the stillest window of the static trial, refused if
//!    it moves), joint centres, anatomical frames, lengths and body segment parameters;
//! 3. [`tracking`]: outliers left out, gaps filled from the cluster, filtered, fitted;
//! 4. [`rates`]: angular velocities and accelerations, centre-of-mass accelerations;
//! 5. [`external_load`]: the sensor's wrench on the hand, in the lab;
//! 6. [`dynamics`]: Newton–Euler from the hand to the shoulder;
//! 7. [`load_axes`]: the anatomical components in the chosen axes;
//! 8. [`quality`]: residuals, markers used, gimbal lock, the suggested cutoff;
//! 9. [`outputs`]: `<trial>.csv` (docs/conventions.md §8), `<trial>.sto` (OpenSim) and `<trial>.json`, whose
//!    [`methods`] block records how the numbers were made.
//!
//! Every stage reports through typed [`crate::warning::Warning`]s (what, where, frames as the
//! file counts them, times), which end in the JSON summary.
//!
//! Every front end (the CLI's `analyze` and `analyze --study`, the study, Python) enters
//! through [`run`]: an [`run::AnalysisRequest`] whose `validate()` applies every input rule
//! once, then [`run::Analysis::model`] (stage 2, or the trials' poses) and
//! [`run::Analysis::run_trial`] (stages 1 and 3–8, and the Monte Carlo bands on the same
//! data).

pub mod calibration;
pub mod dynamics;
pub mod external_load;
pub mod load_axes;
pub mod marker_positions;
pub mod markers;
pub mod methods;
pub mod opensim_model;
pub mod outputs;
pub mod plug_in_gait;
pub mod poses;
pub mod probing;
pub mod quality;
pub mod rates;
pub mod run;
pub mod tracking;
pub mod trial;
pub mod uncertainty;

pub use calibration::{
    CalibrationResidual, MarkerMovement, StaticTrial, StaticWindow, SubjectModel, WindowChoice,
    calibrate_subject,
};
pub use external_load::AnalogChannels;
pub use load_axes::{
    express_joint, jcs_components, jcs_projection, rotation_axes, sequence_components,
};
pub use markers::read_trial;
pub use outputs::{
    ColumnSummary, ExtraOutputs, TableRows, TrialSummary, check_distinct_outputs, columns,
    output_name, summarize, table, write_outputs, write_outputs_with,
};
pub use quality::SegmentQuality;
pub use trial::{AngleSequences, ArmResult, Crop, HandLoad, TrialOptions, TrialResult};

use crate::kinematics::KinematicsError;
use crate::kinematics::angles::{JointAngles, joint_angles};
use crate::kinematics::markers::{MarkerData, MarkerError};
use crate::model::Joint;
use crate::subject::ConfigError;
use crate::warning::{Warning, WarningKind};
use std::path::{Path, PathBuf};

/// Why a trial could not be analysed.
#[derive(Debug, thiserror::Error)]
pub enum AnalyzeError {
    /// Reading markers.
    #[error(transparent)]
    Markers(#[from] MarkerError),
    /// Kinematics.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// Subject file.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The sensor's channels.
    #[error("{}: sensor: {message}", file.display())]
    Sensor {
        /// The trial.
        file: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Writing outputs.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// Inconsistent arrays (a bug, reported).
    #[error(transparent)]
    Dynamics(#[from] crate::dynamics::DynamicsError),
    /// A text input that could not be read (a special file, too large).
    #[error(transparent)]
    Input(#[from] crate::input::InputError),
    /// The static trial cannot give a static pose.
    #[error("{}: {message}", file.display())]
    Static {
        /// The static trial.
        file: PathBuf,
        /// What is wrong, and what to do.
        message: String,
        /// The frames concerned and the marker at fault, where one is (a static window that
        /// moves).
        at: Option<Box<(crate::warning::FrameSpan, String)>>,
    },
    /// The part of the trial asked for is not in it.
    #[error("{}: {message}", file.display())]
    Crop {
        /// The trial.
        file: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An output that would replace an input or a file that is not armdyn's.
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// Two trials would write the same output files.
    #[error("{} and {} would both write {}.csv/.sto/.json: rename one", first.display(), second.display(), name)]
    SameOutput {
        /// One trial.
        first: PathBuf,
        /// The other.
        second: PathBuf,
        /// Their shared output name.
        name: String,
    },
}

/// Analyses one dynamic trial file ([`read_trial`], then [`analyze_data`]).
pub fn analyze_trial(
    model: &SubjectModel,
    trial: &Path,
    options: &TrialOptions,
) -> Result<TrialResult, AnalyzeError> {
    match model.subject.pose_source() {
        crate::subject::PoseSource::Markers | crate::subject::PoseSource::Model => {
            let (markers, analogs) = read_trial(model, trial)?;
            analyze_data(model, &markers, &analogs, options)
        }
        _ => {
            let (markers, analogs, poses) =
                poses::read_pose_trial(&model.subject, &model.subject_path, trial)?;
            analyze_with(model, &markers, &analogs, options, Some(&poses))
        }
    }
}

/// Frames analysed on each side of a crop and then dropped, so that the filter's and the
/// differences' edges fall outside the part asked for: 1 s, at least 10 frames.
fn crop_margin(rate_hz: f64) -> usize {
    (rate_hz.round() as usize).max(10)
}

/// The fewest frames a trial (or a crop of it) may have: the low-pass filter's edges and the
/// second derivatives of the poses need them; fewer give no loads.
pub const MIN_TRIAL_FRAMES: usize = 10;

/// Analyses one dynamic trial's data (markers in metres and analog channels covering the
/// uncropped trial from `markers.offset = 0`).
pub fn analyze_data(
    model: &SubjectModel,
    markers: &MarkerData,
    analogs: &AnalogChannels,
    options: &TrialOptions,
) -> Result<TrialResult, AnalyzeError> {
    let source = model.subject.pose_source();
    if source.from_trials() {
        return Err(ConfigError::new(
            &model.subject_path,
            "trials",
            format!(
                "'{}' is an in-memory trial and the subject file has {}: the poses are built from the trial's file ({}); analyse the file",
                markers.source.display(),
                source.table(),
                source.trial_data()
            ),
        )
        .into());
    }
    markers::check_labels(model, markers)?;
    analyze_with(model, markers, analogs, options, None)
}

/// [`analyze_data`], the segments posed by `pose_input` (its trial's `ROTATION` signals)
/// where given, else tracked from the markers.
fn analyze_with(
    model: &SubjectModel,
    markers: &MarkerData,
    analogs: &AnalogChannels,
    options: &TrialOptions,
    pose_input: Option<&poses::PoseTrial>,
) -> Result<TrialResult, AnalyzeError> {
    let trial = markers.source.as_path();
    let subject = &model.subject;
    let too_short = |frames: usize, what: &str| AnalyzeError::Crop {
        file: trial.to_path_buf(),
        message: format!(
            "{what} has {frames} frames at {} Hz; at least {MIN_TRIAL_FRAMES} are needed (the filter and the second derivatives of the poses)",
            crate::kinematics::markers::rate_text(markers.rate_hz)
        ),
    };
    if markers.frame_count() < MIN_TRIAL_FRAMES {
        return Err(too_short(markers.frame_count(), "the trial"));
    }
    // Cropping: the part asked for, analysed with a margin that is then dropped.
    let cropped;
    let (markers, keep) = match &options.crop {
        None => (markers, None),
        Some(crop) => {
            let tl = markers.timeline();
            let range = crop.range(&tl).map_err(|message| AnalyzeError::Crop {
                file: trial.to_path_buf(),
                message,
            })?;
            if range.len() < MIN_TRIAL_FRAMES {
                return Err(too_short(range.len(), "the part asked for"));
            }
            let margin = crop_margin(markers.rate_hz);
            let a = range.start.saturating_sub(margin);
            let b = (range.end + margin).min(tl.frames);
            let mut m = markers.clone();
            m.crop(a..b);
            cropped = m;
            (&cropped, Some((range.start - a, range.len())))
        }
    };
    let sequences = &options.sequences;
    let mut warnings: Vec<Warning> = markers
        .warnings
        .iter()
        .map(|w| Warning::new(WarningKind::Reader, w.clone()).file(trial))
        .collect();
    let mut arms = Vec::new();
    // Per arm, per frame: a segment's pose reconstructed there (quality::note_reconstructed).
    let mut reconstructed: Vec<Vec<bool>> = Vec::new();
    for (i, cal) in model.calibrations.iter().enumerate() {
        let side = cal.side;
        let mut poses = match pose_input {
            Some(p) => p.track_arm(subject, cal, markers)?,
            None => tracking::track_arm(model, i, markers)?,
        };
        warnings.append(&mut poses.warnings);
        let params = model.parameters[i];
        // Plug-in Gait's segments, each frame at its own length (`per_frame_lengths`).
        let scales = pose_input
            .filter(|_| {
                subject
                    .plug_in_gait
                    .as_ref()
                    .is_some_and(|p| p.per_frame_lengths)
            })
            .and_then(|p| {
                p.length_scales(
                    side,
                    markers.offset..markers.offset + markers.frame_count(),
                    &model.lengths[i],
                )
            });
        let (loads, ext) = dynamics::arm_chain(
            subject,
            cal,
            &params,
            scales.as_ref(),
            &poses,
            model.lengths[i].forearm_m,
            markers,
            analogs,
            sequences,
            true,
            &mut warnings,
        )?;
        let angles = |p: Option<&crate::kinematics::tracking::SegmentTrack>,
                      d: Option<&crate::kinematics::tracking::SegmentTrack>,
                      seq| {
            p.zip(d)
                .map(|(p, d)| joint_angles(&p.rotation, &d.rotation, seq))
        };
        let mut arm = ArmResult {
            side,
            sc: angles(poses.thorax.as_ref(), poses.clavicle.as_ref(), sequences.sc),
            shoulder: angles(
                poses.thorax.as_ref(),
                Some(&poses.upper_arm),
                sequences.shoulder,
            ),
            elbow: joint_angles(
                &poses.upper_arm.rotation,
                &poses.forearm.rotation,
                sequences.elbow,
            ),
            wrist: angles(Some(&poses.forearm), poses.hand.as_ref(), sequences.wrist),
            loads,
            poses: Some(poses),
            mirror: cal.mirror,
            parameters: params,
            quality: Vec::new(),
            suggested_lowpass_hz: quality::suggest_cutoff(markers, cal, &subject.labels),
            hand_load: hand_load(subject, cal, ext, analogs),
            generalized: None,
        };
        // A segment calibrated but not tracked in this trial keeps its columns, empty.
        let untracked = |sequence| JointAngles {
            sequence,
            angles: vec![[f64::NAN; 3]; markers.frame_count()],
            gimbal_lock: vec![false; markers.frame_count()],
            rewrapped: vec![false; markers.frame_count()],
        };
        if arm.sc.is_none() && cal.clavicle.is_some() && cal.thorax.is_some() {
            arm.sc = Some(untracked(sequences.sc));
        }
        if arm.wrist.is_none() && cal.hand.is_some() {
            arm.wrist = Some(untracked(sequences.wrist));
        }
        if let Some((a, len)) = keep {
            arm.trim(a, len);
        }
        if let Some(p) = &arm.poses {
            let sensed = subject.sensor.as_ref().is_some_and(|s| s.side == side);
            warnings.extend(missing_loads(
                &arm,
                p,
                &timeline_of(markers, keep),
                trial,
                sensed,
            ));
        }
        if let Some(p) = &arm.poses {
            // The joint centres each proximal segment carries, from the static trial.
            use crate::kinematics::calibration::SegmentCalibration as Cal;
            use crate::kinematics::tracking::SegmentTrack as Track;
            let gap = |joint: &str, prox: Option<(&Track, &Cal)>, dist: Option<(&Track, &Cal)>| {
                let ((pt, pc), (dt, dc)) = (prox?, dist?);
                let centre = pc.static_frame.to_local(&dc.static_frame.origin);
                quality::JointGap::between(joint, pt, dt, &centre)
            };
            let ua = Some((&p.upper_arm, &cal.upper_arm));
            let fa = Some((&p.forearm, &cal.forearm));
            let th = p.thorax.as_ref().zip(cal.thorax.as_ref());
            let ha = p.hand.as_ref().zip(cal.hand.as_ref());
            arm.quality = vec![
                quality::quality(side, &p.upper_arm, gap("shoulder", th, ua)),
                quality::quality(side, &p.forearm, gap("elbow", ua, fa)),
            ];
            arm.quality.extend(
                [p.thorax.as_ref(), p.clavicle.as_ref()]
                    .into_iter()
                    .flatten()
                    .map(|t| quality::quality(side, t, None)),
            );
            if let Some(h) = &p.hand {
                arm.quality
                    .push(quality::quality(side, h, gap("wrist", fa, ha)));
            }
        }
        reconstructed.push(arm.poses.as_ref().map_or(Vec::new(), |p| {
            let tracks = [
                Some(&p.upper_arm),
                Some(&p.forearm),
                p.thorax.as_ref(),
                p.clavicle.as_ref(),
                p.hand.as_ref(),
            ];
            let n = p.upper_arm.origin.len();
            (0..n)
                .map(|k| {
                    tracks
                        .iter()
                        .flatten()
                        .any(|t| t.reconstructed.get(k) == Some(&true))
                })
                .collect()
        }));
        // A model's generalized forces, from the joint loads on its joint axes.
        arm.generalized = arm.poses.as_ref().and_then(|p| {
            p.coordinates
                .as_ref()
                .map(|c| opensim_model::generalized_forces(c, p, &arm.loads))
        });
        if !options.keep_poses {
            // Freed here, as the arm's other intermediate arrays are.
            arm.poses = None;
        }
        arms.push(arm);
    }
    let timeline = timeline_of(markers, keep);
    for (arm, recon) in arms.iter().zip(&reconstructed) {
        let from = warnings.len();
        for (joint, a) in outputs::angle_list(arm) {
            if let Some(a) = a {
                warnings.extend(quality::gimbal_warnings(
                    arm.side,
                    joint.name(),
                    a,
                    &timeline,
                    trial,
                ));
                warnings.extend(quality::rewrap_warnings(
                    arm.side,
                    joint.name(),
                    a,
                    &timeline,
                    trial,
                ));
                warnings.extend(quality::angle_jumps(
                    arm.side,
                    joint.name(),
                    a,
                    &timeline,
                    trial,
                ));
                if joint == Joint::Elbow {
                    warnings.extend(quality::elbow_carrying_range(arm.side, a, &timeline, trial));
                }
            }
        }
        for joint in [Joint::Shoulder, Joint::Elbow, Joint::Wrist] {
            if let Some(l) = arm.loads.joint(joint) {
                warnings.extend(quality::load_spikes(
                    arm.side,
                    joint.name(),
                    l,
                    &timeline,
                    trial,
                ));
            }
        }
        for w in &mut warnings[from..] {
            quality::note_reconstructed(w, recon, &timeline);
        }
    }
    if keep.is_some() && timeline.frames > 0 {
        // A marker or tracking warning whose frames (all its episodes) lie in the analysis
        // margin only — a gap there — concerns none of the frames asked for: dropped. One that
        // reaches into them stays, naming the file's frames as they are. Other kinds stay
        // whatever their frames: the sensor's bias window at the recording's start touches
        // every frame.
        let kept = timeline.span(0, timeline.frames - 1);
        warnings.retain(|w| {
            let local = matches!(
                w.kind,
                WarningKind::GapRigidFilled
                    | WarningKind::GapCubicFilled
                    | WarningKind::GapLeftEmpty
                    | WarningKind::MarkerOutlier
                    | WarningKind::Untracked
                    | WarningKind::TrackingResidual
            );
            !local
                || w.frames
                    .is_none_or(|f| f.last >= kept.first && f.first <= kept.last)
        });
    }
    // A posed trial's segments missing over the same frames: one warning, not one each.
    let warnings = crate::warning::merge_pose_gaps(warnings);
    Ok(TrialResult {
        name: output_name(trial),
        file: trial.to_path_buf(),
        timeline,
        time_s: (0..timeline.frames).map(|k| timeline.time_s(k)).collect(),
        arms,
        warnings,
    })
}

/// The timeline of the frames kept: all of `markers`, or `keep = (first, len)` of them.
fn timeline_of(
    markers: &MarkerData,
    keep: Option<(usize, usize)>,
) -> crate::kinematics::markers::Timeline {
    let mut timeline = markers.timeline();
    if let Some((a, len)) = keep {
        timeline.offset += a;
        timeline.frames = len;
    }
    timeline
}

/// Names the frames where the arm is tracked (upper arm and forearm posed) but a joint load
/// is not finite, with the causes that can apply there: the hand not posed, a segment not
/// posed at a neighbouring frame (the accelerations need the frames on each side), a sensor
/// sample missing or out of range (only with a sensor on this arm, `sensed`), or an overflow.
/// (Untracked frames are named by tracking.)
fn missing_loads(
    arm: &ArmResult,
    poses: &crate::kinematics::tracking::TrialPoses,
    timeline: &crate::kinematics::markers::Timeline,
    trial: &Path,
    sensed: bool,
) -> Vec<Warning> {
    let n = arm.loads.shoulder.lab.force.len();
    let finite = |k: usize| {
        [&arm.loads.shoulder, &arm.loads.elbow, &arm.loads.wrist]
            .iter()
            .all(|j| {
                j.lab.force[k].iter().all(|v| v.is_finite())
                    && j.lab.moment[k].iter().all(|v| v.is_finite())
            })
    };
    quality::runs(n, |k| {
        poses.upper_arm.tracked(k) && poses.forearm.tracked(k) && !finite(k)
    })
    .into_iter()
    .map(|r| {
        let span = timeline.span(r.start, r.end - 1);
        let posed = |k: usize| {
            poses.upper_arm.tracked(k)
                && poses.forearm.tracked(k)
                && poses.hand.as_ref().is_none_or(|h| h.tracked(k))
        };
        let mut causes = Vec::new();
        if let Some(h) = &poses.hand
            && r.clone().any(|k| !h.tracked(k))
        {
            causes.push("the hand is not posed there (the loads start from it)".to_string());
        }
        let before = r.start.checked_sub(1);
        let after = (r.end < n).then_some(r.end);
        if [before, after].into_iter().flatten().any(|k| !posed(k)) {
            causes.push(
                "a segment is not posed at a neighbouring frame (the accelerations need the frames on each side)"
                    .to_string(),
            );
        }
        // Where the poses explain it, that is the cause; else what the inputs can do.
        let causes = if !causes.is_empty() {
            causes.join(", and ")
        } else if sensed {
            "a sensor sample missing or out of range (NaN, inf), or a value so large the dynamics overflow".to_string()
        } else {
            "a value so large the dynamics overflow (there is no sensor on this arm)".to_string()
        };
        Warning::new(
            WarningKind::MissingResult,
            format!(
                "{}: the joint loads are missing (not finite) in {span} though the arm is tracked there: {causes}; their cells are empty",
                arm.side
            ),
        )
        .file(trial)
        .side(arm.side)
        .frames(span)
    })
    .collect()
}

/// The sensor's load on `cal`'s hand (physical lab, as the dynamics stage returns it), `None`
/// without a sensor on that arm.
fn hand_load(
    subject: &crate::subject::SubjectFile,
    cal: &crate::kinematics::calibration::Calibration,
    ext: crate::model::ExternalWrench,
    analogs: &AnalogChannels,
) -> Option<trial::HandLoad> {
    subject.sensor.as_ref().filter(|s| s.side == cal.side)?;
    let cutoff = subject.processing.lowpass_hz;
    Some(trial::HandLoad {
        force_n: ext.force,
        moment_nm: ext.moment,
        point_m: ext.point,
        lowpass_hz: if cutoff > 0.0 && !analogs.prefiltered {
            cutoff
        } else {
            0.0
        },
    })
}

//! Tracking stage: the arm's segment poses through a dynamic trial (outliers left out, gaps
//! filled from the cluster, filtered, fitted: [`crate::kinematics::tracking::track`]), and the
//! hand's pose where the hand has no markers of its own.

use super::AnalyzeError;
use super::calibration::SubjectModel;
use crate::kinematics::SegmentKind;
use crate::kinematics::markers::MarkerData;
use crate::kinematics::tracking::{SegmentTrack, TrialPoses, track};
use nalgebra::Vector3;

/// The poses of arm `i` of `model` through `markers`.
pub(crate) fn track_arm(
    model: &SubjectModel,
    i: usize,
    markers: &MarkerData,
) -> Result<TrialPoses, AnalyzeError> {
    let subject = &model.subject;
    Ok(track(
        &model.calibrations[i],
        markers,
        &subject.labels,
        &subject.tracking(),
    )?)
}

/// The hand's track, or — without hand markers — a hand rigid with the forearm, origin at WJC.
pub(crate) fn hand_or_rigid(
    poses: &TrialPoses,
    forearm_m: f64,
) -> std::borrow::Cow<'_, SegmentTrack> {
    match &poses.hand {
        Some(h) => std::borrow::Cow::Borrowed(h),
        None => {
            let f = &poses.forearm;
            std::borrow::Cow::Owned(SegmentTrack {
                kind: SegmentKind::Hand,
                rotation: f.rotation.clone(),
                origin: f
                    .origin
                    .iter()
                    .zip(&f.rotation)
                    .map(|(o, r)| o + r * Vector3::new(0.0, -forearm_m, 0.0))
                    .collect(),
                rms_m: f.rms_m.clone(),
                markers: f.markers.clone(),
                marker_residual_m: Vec::new(),
                reconstructed: f.reconstructed.clone(),
            })
        }
    }
}

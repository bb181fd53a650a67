//! Dynamics stage: the Newton–Euler recursion hand → forearm → upper arm
//! ([`crate::dynamics::inverse_dynamics`]) in the arm's right-equivalent space, with gravity
//! reflected into it.

use super::AnalyzeError;
use crate::dynamics::inverse_dynamics_scaled;
use crate::kinematics::Mirror;
use crate::model::{ArmKinematics, ArmLoads, ArmParameters, ExternalWrench};
use nalgebra::Vector3;

/// The net joint loads, lab components in the right-equivalent space, anatomical components
/// in the distal segments' axes.
pub(crate) fn arm_loads(
    params: &ArmParameters,
    kin: &ArmKinematics,
    scales: Option<&[Vec<f64>; 3]>,
    external: &ExternalWrench,
    gravity: [f64; 3],
    mirror: Option<&Mirror>,
) -> Result<ArmLoads, AnalyzeError> {
    let g = Vector3::from(gravity);
    let g = mirror.map_or(g, |m| m.polar(&g));
    Ok(inverse_dynamics_scaled(params, kin, scales, external, &g)?)
}

/// Stages 4–7 for one arm, as the analysis and every Monte Carlo draw run them: the hand (or a
/// rigid stand-in of `forearm_m`), the rates, the hand's external load (its warnings into
/// `warnings`), Newton–Euler, the load axes and, with `derived`, the normalised loads and the
/// joint power; for a left arm the lab components reflected back into the physical lab.
/// `scales`: each frame's segment lengths over the parameters' (Plug-in Gait's
/// `per_frame_lengths`; `None`: rigid segments).
#[allow(clippy::too_many_arguments)]
pub(crate) fn arm_chain(
    subject: &crate::subject::SubjectFile,
    cal: &crate::kinematics::calibration::Calibration,
    params: &ArmParameters,
    scales: Option<&[Vec<f64>; 3]>,
    poses: &crate::kinematics::tracking::TrialPoses,
    forearm_m: f64,
    markers: &crate::kinematics::markers::MarkerData,
    analogs: &super::AnalogChannels,
    sequences: &super::AngleSequences,
    derived: bool,
    warnings: &mut Vec<crate::warning::Warning>,
) -> Result<ArmLoads, AnalyzeError> {
    arm_chain_with_load(
        subject, cal, params, scales, poses, forearm_m, markers, analogs, sequences, derived,
        warnings,
    )
    .map(|(loads, _)| loads)
}

/// As [`arm_chain`], also returning the hand's external load as applied (right-equivalent
/// space, as the dynamics saw it).
#[allow(clippy::too_many_arguments)]
pub(crate) fn arm_chain_with_load(
    subject: &crate::subject::SubjectFile,
    cal: &crate::kinematics::calibration::Calibration,
    params: &ArmParameters,
    scales: Option<&[Vec<f64>; 3]>,
    poses: &crate::kinematics::tracking::TrialPoses,
    forearm_m: f64,
    markers: &crate::kinematics::markers::MarkerData,
    analogs: &super::AnalogChannels,
    sequences: &super::AngleSequences,
    derived: bool,
    warnings: &mut Vec<crate::warning::Warning>,
) -> Result<(ArmLoads, ExternalWrench), AnalyzeError> {
    let hand = super::tracking::hand_or_rigid(poses, forearm_m);
    let kin = super::rates::arm_rates(poses, &hand, params, scales, markers.rate_hz);
    let ext =
        super::external_load::hand_load(subject, cal, markers, analogs, poses, &hand, warnings)?;
    let mut loads = arm_loads(
        params,
        &kin,
        scales,
        &ext,
        subject.gravity,
        cal.mirror.as_ref(),
    )?;
    super::load_axes::express_loads(
        &mut loads,
        poses,
        &hand,
        subject.processing.load_axes,
        sequences,
    );
    if derived {
        super::load_axes::derived_loads(&mut loads, subject, poses, &kin)?;
    }
    drop(hand);
    if let Some(m) = cal.mirror {
        m.reflect_loads(&mut loads);
    }
    Ok((loads, ext))
}

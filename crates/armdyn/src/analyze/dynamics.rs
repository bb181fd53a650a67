//! Dynamics stage: the Newton–Euler recursion hand → forearm → upper arm
//! ([`crate::dynamics::arm_inverse_dynamics`]; a left arm in its right-equivalent space, the
//! hand's load and gravity reflected into it there), the load axes and the derived loads, and
//! the loads' lab components back in the physical lab.

use super::AnalyzeError;
use crate::dynamics::arm_inverse_dynamics;
use crate::model::{ArmLoads, ArmParameters, ExternalWrench};
use nalgebra::Vector3;

/// Stages 4–7 for one arm, as the analysis and every Monte Carlo draw run them: the hand (or a
/// rigid stand-in of `forearm_m`), the rates, the hand's external load (its warnings into
/// `warnings`), Newton–Euler, the load axes and, with `derived`, the normalised loads and the
/// joint power; for a left arm the lab components reflected back into the physical lab.
/// `scales`: each frame's segment lengths over the parameters' (Plug-in Gait's
/// `per_frame_lengths`; `None`: rigid segments).
/// Returns the loads (lab components in the physical lab) and the hand's external load as
/// applied (physical lab).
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
) -> Result<(ArmLoads, ExternalWrench), AnalyzeError> {
    let hand = super::tracking::hand_or_rigid(poses, forearm_m);
    let kin = super::rates::arm_rates(poses, &hand, params, scales, markers.rate_hz);
    let ext =
        super::external_load::hand_load(subject, cal, markers, analogs, poses, &hand, warnings)?;
    let mut loads = arm_inverse_dynamics(
        params,
        &kin,
        scales,
        &ext,
        &Vector3::from(subject.gravity),
        cal.mirror.as_ref(),
    )?;
    super::load_axes::express_loads(
        loads.in_arm_space(),
        poses,
        &hand,
        subject.processing.load_axes,
        sequences,
    );
    if derived {
        super::load_axes::derived_loads(loads.in_arm_space(), subject, poses, &kin)?;
    }
    drop(hand);
    Ok((loads.into_lab(), ext))
}

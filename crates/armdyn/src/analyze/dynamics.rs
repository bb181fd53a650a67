//! Dynamics stage: the Newton–Euler recursion hand → forearm → upper arm
//! ([`crate::dynamics::inverse_dynamics`]) in the arm's right-equivalent space, with gravity
//! reflected into it.

use super::AnalyzeError;
use crate::dynamics::inverse_dynamics;
use crate::kinematics::Mirror;
use crate::model::{ArmKinematics, ArmLoads, ArmParameters, ExternalWrench};
use nalgebra::Vector3;

/// The net joint loads, lab components in the right-equivalent space, anatomical components
/// in the distal segments' axes.
pub(crate) fn arm_loads(
    params: &ArmParameters,
    kin: &ArmKinematics,
    external: &ExternalWrench,
    gravity: [f64; 3],
    mirror: Option<&Mirror>,
) -> Result<ArmLoads, AnalyzeError> {
    let g = Vector3::from(gravity);
    let g = mirror.map_or(g, |m| m.polar(&g));
    Ok(inverse_dynamics(params, kin, external, &g)?)
}

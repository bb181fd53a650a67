//! Rates stage: each segment's angular velocity and acceleration and its centre of mass's
//! acceleration from its poses ([`crate::kinematics::rates::segment_kinematics`]).

use crate::kinematics::rates::segment_kinematics_scaled;
use crate::kinematics::tracking::{SegmentTrack, TrialPoses};
use crate::model::{ArmKinematics, ArmParameters};

/// The arm's segment kinematics for the dynamics; `scales`: each frame's upper-arm, forearm
/// and hand length over the one their parameters were computed for (`None`: rigid segments).
pub(crate) fn arm_rates(
    poses: &TrialPoses,
    hand: &SegmentTrack,
    params: &ArmParameters,
    scales: Option<&[Vec<f64>; 3]>,
    rate_hz: f64,
) -> ArmKinematics {
    let s = |i: usize| scales.map(|s| s[i].as_slice());
    ArmKinematics {
        upper_arm: segment_kinematics_scaled(
            &poses.upper_arm,
            &params.upper_arm.com_m,
            s(0),
            rate_hz,
        ),
        forearm: segment_kinematics_scaled(&poses.forearm, &params.forearm.com_m, s(1), rate_hz),
        hand: segment_kinematics_scaled(hand, &params.hand.com_m, s(2), rate_hz),
    }
}

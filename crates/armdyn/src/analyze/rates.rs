//! Rates stage: each segment's angular velocity and acceleration and its centre of mass's
//! acceleration from its poses ([`crate::kinematics::rates::segment_kinematics`]).

use crate::kinematics::rates::segment_kinematics;
use crate::kinematics::tracking::{SegmentTrack, TrialPoses};
use crate::model::{ArmKinematics, ArmParameters};

/// The arm's segment kinematics for the dynamics.
pub(crate) fn arm_rates(
    poses: &TrialPoses,
    hand: &SegmentTrack,
    params: &ArmParameters,
    rate_hz: f64,
) -> ArmKinematics {
    ArmKinematics {
        upper_arm: segment_kinematics(&poses.upper_arm, &params.upper_arm.com_m, rate_hz),
        forearm: segment_kinematics(&poses.forearm, &params.forearm.com_m, rate_hz),
        hand: segment_kinematics(hand, &params.hand.com_m, rate_hz),
    }
}

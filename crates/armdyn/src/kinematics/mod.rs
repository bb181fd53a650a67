//! Marker kinematics (docs/conventions.md §2–§3.1): static calibration, cluster tracking, joint centres, ISB
//! anatomical frames, joint angles, and the segment rates for inverse dynamics.
//!
//! The path of the data: [`markers::MarkerData`] (C3D points in metres) →
//! [`calibration::calibrate`] (static trial: landmarks → anatomical frames, tracking markers in
//! those frames) → [`tracking::track`] (dynamic trial: gap fill, zero-lag filter, rigid fits) →
//! [`angles::joint_angles`] and [`rates::segment_kinematics`] (angular velocity and acceleration
//! from `Ṙ·Rᵀ`, centre-of-mass accelerations).

pub mod angles;
pub mod calibration;
pub mod chain;
pub mod cluster;
pub mod frames;
pub mod markers;
pub mod plug_in_gait;
pub mod probe;
pub mod rates;
pub mod score;
pub mod tracking;

use std::path::PathBuf;

pub use crate::vocabulary::SegmentKind;

pub use crate::model::Mirror;

/// Why kinematics could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum KinematicsError {
    /// A landmark the model needs is missing from the static trial.
    #[error("{}: landmark {landmark} (label '{label}') is missing or never visible", file.display())]
    MissingLandmark {
        /// Canonical name.
        landmark: String,
        /// The label looked for.
        label: String,
        /// The static trial.
        file: PathBuf,
    },
    /// A left arm without a thorax: it is mirrored into a right-equivalent arm through the
    /// thorax's sagittal plane.
    #[error("{}: the left arm is mirrored into a right-equivalent arm through the thorax's sagittal plane, and there is no thorax: {missing} missing from the static trial (a thorax is IJ, PX, C7 and T8, or IJ, C7 and both acromia); give them in [labels], or analyse the right arm only (sides = [\"r\"])", file.display())]
    NoThoraxToMirror {
        /// The thorax landmarks missing.
        missing: String,
        /// The static trial.
        file: PathBuf,
    },
    /// Not enough markers to track a segment.
    #[error("{}: {message}", file.display())]
    TooFewMarkers {
        /// What is missing.
        message: String,
        /// The trial.
        file: PathBuf,
    },
    /// Degenerate landmarks.
    #[error("{}: {source}", file.display())]
    Frame {
        /// What is degenerate.
        source: frames::FrameError,
        /// The static trial.
        file: PathBuf,
    },
    /// A processing option is unusable for this trial.
    #[error("{}: {message}", file.display())]
    Processing {
        /// What is wrong.
        message: String,
        /// The trial.
        file: PathBuf,
    },
}

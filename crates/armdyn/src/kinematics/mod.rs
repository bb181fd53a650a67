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

use nalgebra::Vector3;
use std::path::PathBuf;

pub use crate::vocabulary::SegmentKind;

/// The fixed reflection of a left arm's data through the static trial's thorax sagittal plane
/// (docs/conventions.md §2): `p' = p − 2((p − point)·n) n`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mirror {
    /// A point of the plane (IJ), m.
    pub point: Vector3<f64>,
    /// The plane's unit normal (the thorax's lateral axis).
    pub normal: Vector3<f64>,
}

impl Mirror {
    /// Reflects a position.
    pub fn apply(&self, p: &Vector3<f64>) -> Vector3<f64> {
        p - 2.0 * (p - self.point).dot(&self.normal) * self.normal
    }

    /// Reflects a polar vector (force, velocity, gravity).
    pub fn polar(&self, v: &Vector3<f64>) -> Vector3<f64> {
        v - 2.0 * v.dot(&self.normal) * self.normal
    }

    /// Reflects an axial vector (moment, angular velocity): the reflected polar vector negated.
    pub fn axial(&self, v: &Vector3<f64>) -> Vector3<f64> {
        -self.polar(v)
    }

    /// Reflects the lab components of an arm's loads (forces polar, moments axial), from the
    /// right-equivalent space back to the physical lab; anatomical components are left as they
    /// are (those of the right-equivalent arm, docs/conventions.md §2).
    pub fn reflect_loads(&self, loads: &mut crate::model::ArmLoads) {
        for j in [&mut loads.shoulder, &mut loads.elbow, &mut loads.wrist] {
            j.force.iter_mut().for_each(|f| *f = self.polar(f));
            j.moment.iter_mut().for_each(|v| *v = self.axial(v));
        }
    }
}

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

//! # armdyn — personalised upper-extremity inverse dynamics
//!
//! armdyn computes the net joint forces and moments at the wrist, elbow and shoulder
//! (humerothoracic joint) from segment kinematics, body segment parameters and the external
//! load on the hand, and reports them in the lab and in each joint's anatomical axes
//! (flexion/extension, abduction/adduction, axial rotation). The conventions (frames, signs,
//! units) are those of the project's SPEC: SI units, ISB segment frames (Wu et al. 2005),
//! loads exerted by the distal chain on the proximal segment.
//!
//! The crate follows the data's path:
//! - [`rotation`]: the 12 Cardan/Euler sequences, with gimbal lock reported per frame;
//! - [`model`]: sides, joints, segments, and the structure-of-arrays trial data;
//! - [`dynamics`]: the Newton–Euler recursion hand → forearm → upper arm.
#![doc = ""]
pub mod analyze;
pub mod config;
pub mod dynamics;
pub mod forward;
pub mod input;
pub mod kinematics;
pub mod model;
pub mod output;
pub mod profile;
pub mod rotation;
pub mod simulate;
pub mod subject;
pub mod synth;
pub mod vocabulary;
pub mod warning;

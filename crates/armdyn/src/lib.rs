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
//!
//! ## Layers
//!
//! The modules are layered: a module uses only modules of its own layer or of the layers
//! below it, so no import reaches back up (`python3 ../shared/tools/import-circles.py` lists
//! any files that import each other in a loop). From the bottom:
//!
//! 1. **Vocabulary** — [`vocabulary`], [`warning`], [`rotation`]: the words every layer uses
//!    (sides, segment kinds, load axes, [`ConfigError`](vocabulary::ConfigError)), typed
//!    warnings with their frame spans, and the Cardan/Euler sequences.
//! 2. **Configuration and reading** — [`config`], [`input`]: the subject file's tables that
//!    algorithms read (tracking options, the shoulder-centre method, `[uncertainty]`,
//!    `[probing]`, `[plug_in_gait]`, a sensor's CSV), and reading text inputs within limits.
//! 3. **Schema and body model** — [`subject`] (with `presets` and `reference`), [`model`]: the
//!    subject file and its checks; joints, segments, inertial parameters and the
//!    structure-of-arrays trial data.
//! 4. **Algorithms** — [`kinematics`], [`dynamics`], [`forward`], [`profile`]: calibration,
//!    tracking, angles and rates; inverse dynamics; forward kinematics and prescribed profiles.
//! 5. **Adapters** — [`output`] (below the others: atomic writes, output guards, column
//!    names), then [`analyze`] (the measured-trial pipeline), [`subject::init`] (`armdyn init`),
//!    [`simulate`] and [`synth`]: they read inputs, run the algorithms and write results.
//!
//! Items moved down keep their old paths as re-exports (e.g. [`model::Side`],
//! [`subject::ConfigError`], [`kinematics::tracking::TrackingOptions`],
//! [`analyze::uncertainty::UncertaintyConfig`]).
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

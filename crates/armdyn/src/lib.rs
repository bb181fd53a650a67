//! # armdyn — personalised upper-extremity inverse dynamics
//!
//! armdyn computes the net joint forces and moments at the wrist, elbow and shoulder
//! (humerothoracic joint) from segment kinematics, body segment parameters and the external
//! load on the hand, and reports them in the lab and in each joint's anatomical axes
//! (flexion/extension, abduction/adduction, axial rotation). The conventions (frames, signs,
//! units) are those of `docs/conventions.md`: SI units, ISB segment frames (Wu et al. 2005),
//! loads exerted by the distal chain on the proximal segment.
//!
//! The crate follows the data's path:
//! - [`rotation`]: the 12 Cardan/Euler sequences, with gimbal lock reported per frame;
//! - [`model`]: sides, joints, segments, and the structure-of-arrays trial data;
//! - [`dynamics`]: the Newton–Euler recursion hand → forearm → upper arm.
//!
//! ## One trial, end to end
//!
//! The virtual lab records a known movement (markers and a force sensor at the hand) in
//! memory; one trial run ([`analyze::run`]) calibrates on its static trial and analyses the
//! dynamic one; the shoulder load equals the lab's truth. (Without marker noise and the
//! low-pass filter off, exactly: 1e-6 of its peak, but for the four frames at each end, where
//! the five-point differences fall back to one-sided ones.)
//!
//! ```
//! use armdyn::analyze::run::{AnalysisRequest, ArgNames, TrialInput, TrialSource};
//! use std::path::Path;
//!
//! let cfg: armdyn::synth::SynthConfig = toml::from_str(
//!     "duration_s = 2.0\nmarker_noise_mm = 0.0\n\
//!      [shoulder]\nfe = { kind = \"sine\", offset_deg = 60, amplitude_deg = 30, period_s = 2 }\n\
//!      [sensor]\nrest_s = 0.0\nbias = [0, 0, 0, 0, 0, 0]",
//! )?;
//! let lab = armdyn::synth::virtual_lab(&cfg, Path::new("<example>"))?;
//! let mut subject = lab.subject.clone();
//! subject.processing.lowpass_hz = 0.0;
//!
//! let no_analogs = Default::default();
//! let mut request = AnalysisRequest::new(subject, Path::new("subject.toml"), ArgNames::CLI);
//! request.static_trial = Some(TrialSource::Data {
//!     markers: &lab.static_markers,
//!     analogs: &no_analogs,
//! });
//! request.trials = vec![TrialInput {
//!     source: TrialSource::Data {
//!         markers: &lab.dynamic_markers,
//!         analogs: &lab.analogs,
//!     },
//!     crop: None,
//! }];
//! let analysis = request.validate()?; // every input rule, once
//! let model = analysis.model()?; // static calibration: joint centres, frames, BSPs
//! let result = analysis.run_trial(&model, 0)?.result; // tracking → Newton–Euler
//!
//! let ours = &result.arms[0].loads.shoulder.lab.force; // lab axes, N
//! let truth = &lab.trial.loads.shoulder.lab.force;
//! let peak = truth.iter().map(|f| f.norm()).fold(0.0, f64::max);
//! for k in 4..ours.len() - 4 {
//!     assert!((ours[k] - truth[k]).norm() < 1e-6 * peak, "frame {k}");
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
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
//! 3. **Schema and body model** — [`subject`] (with `presets`, `reference` and the OpenSim
//!    reader `osim`), [`model`]: the subject file and its checks; joints, segments, inertial
//!    parameters, the structure-of-arrays trial data, and the chain of bodies
//!    ([`model::chain`]) that the chain solver fits.
//! 4. **Algorithms** — [`kinematics`], [`dynamics`], [`forward`], [`profile`]: calibration,
//!    tracking (segment by segment, or the whole arm at once: [`kinematics::chain`]), angles
//!    and rates; inverse dynamics; forward kinematics and prescribed profiles.
//! 5. **Adapters** — [`output`] (below the others: atomic writes, output guards, column
//!    names), then [`analyze`] (the measured-trial pipeline), [`subject::init`] (`armdyn init`),
//!    [`simulate`] and [`synth`]: they read inputs, run the algorithms and write results.
//! 6. **One error** — [`error`]: [`Error`], each module's typed error as one kind and
//!    location, and the line the command line prints and Python raises (no module uses it).
//!
//! Items moved down keep their old paths as re-exports (e.g. [`model::Side`],
//! [`subject::ConfigError`], [`kinematics::tracking::TrackingOptions`],
//! [`analyze::uncertainty::UncertaintyConfig`]).
#![doc = ""]
pub mod analyze;
pub mod config;
pub mod dynamics;
pub mod error;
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

pub use error::{Error, ErrorKind, Location};

//! # armdyn-study — group studies with armdyn
//!
//! A study compares two groups of subjects (e.g. healthy children and children with an
//! obstetric brachial plexus palsy) doing repeated shoulder flexion/extension, or describes
//! one group (or groups of one subject: mean ± SD, no test, and the report says why):
//!
//! 1. every subject is calibrated from its static trial (or, for a subject file with `[poses]`
//!    or Plug-in Gait, posed from its first trial) and every dynamic trial analysed with
//!    `armdyn::analyze` (in parallel across trials);
//! 2. the movement cycles are found in the shoulder flexion angle ([`repetitions`]) and every
//!    angle and net load component is time-normalised to 0–100 % (101 nodes), with its peaks
//!    per repetition ([`variables`] lists the curves);
//! 3. the repetitions are averaged per subject, the subjects per group (mean ± SD);
//! 4. the groups are compared with a two-sample SPM{t} (random field theory, α = 0.05
//!    two-tailed) and a permutation SPM{t} as the cross-check (`armdyn_stats`); the headline
//!    states both and, where they disagree, leads with the more conservative ([`headline`]);
//!    each variable gets its effect (largest difference of means, 95 % CI, Hedges' g) and a
//!    verdict — difference, no difference, below the meaningful difference, tests disagree —
//!    with the primary outcome and Holm over the secondary ones ([`verdict`]);
//! 5. the tables (CSV, JSON) are written ([`study::write_tables`]).
//!
//! [`analyse_study`] analyses a study file ([`config`] describes it) and returns its results;
//! [`demo::write_cohort`] records a built-in synthetic cohort in armdyn's virtual lab
//! ([`mod@demo`]). The figures, the HTML report and the trial pages are drawn by
//! `armdyn-report`, whose `run_study` and `demo` analyse and write everything.
//!
//! ```no_run
//! let path = std::path::Path::new("study.toml");
//! let study = armdyn_study::StudyFile::read(path)?;
//! let progress = armdyn_study::Progress {
//!     trials: &|done, total| eprintln!("{done}/{total} trials"),
//!     relabelings: &|_, _| {},
//! };
//! let r = armdyn_study::analyse_study(&study, path, std::path::Path::new("out"), &progress)?;
//! print!("{}", r.summary());
//! # Ok::<(), armdyn_study::StudyError>(())
//! ```

pub mod batch;
pub mod config;
pub mod demo;
mod error;
pub mod headline;
pub mod repetitions;
pub mod study;
pub mod uncertainty;
pub mod variables;
pub mod verdict;

pub use batch::{BatchResult, TrialOutcome, TrialPages, analyze_study_trials};
pub use config::StudyFile;
pub use study::{Progress, StudyResult, analyse_study};

use std::path::PathBuf;

/// Why a study (or the demo) could not run. Every variant names the file (and the key or
/// subject) concerned.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A bad study or subject file: file, key, message.
    #[error(transparent)]
    Config(#[from] armdyn::subject::ConfigError),
    /// Calibration or analysis of a subject's trial failed.
    #[error("subject {subject}: {source}")]
    Analyze {
        /// Subject id.
        subject: String,
        /// The analysis error (it names the file).
        #[source]
        source: armdyn::analyze::AnalyzeError,
    },
    /// A trial that cannot be used (e.g. no complete repetition).
    #[error("{}: {message}", file.display())]
    Trial {
        /// The trial.
        file: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Reading or writing a file.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        #[source]
        source: std::io::Error,
    },
    /// Drawing a figure.
    #[error("figure {file}: {message}")]
    Figure {
        /// The figure file.
        file: String,
        /// What failed.
        message: String,
    },
    /// The virtual lab (demo cohort).
    #[error(transparent)]
    Synth(#[from] armdyn::synth::SynthError),
    /// The simulation behind Figures 3 and 4.
    #[error(transparent)]
    Simulation(#[from] armdyn::simulate::SimulationError),
}

impl From<armdyn::output::OutputError> for StudyError {
    /// An output-folder error as a [`StudyError::Io`].
    fn from(e: armdyn::output::OutputError) -> Self {
        let (path, source) = e.into_io();
        StudyError::Io { path, source }
    }
}

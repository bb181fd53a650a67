//! # armdyn-report — armdyn's pages and figures
//!
//! What armdyn shows, drawn from what `armdyn` and `armdyn-study` compute: the quick-look
//! page of one trial ([`mod@trial_page`]), the study's self-contained HTML report
//! ([`report`]), the SVG figures of both ([`plot`]), and the pieces the pages share — style
//! sheet, error catcher, the WebGL 3-D view with three.js included at build time from
//! `assets/` ([`mod@page`]). [`run_study`] analyses a study file and writes its tables, figures and
//! report; [`demo()`] does so for the built-in synthetic cohort ([`mod@demo`]).
//!
//! The HTML is written with `maud`: its templates are Rust, checked when the crate compiles,
//! and every text spliced into them is escaped, so that no subject name, title or path can
//! break a page; the figures' SVG, the pose data and the scripts go in as they are.
//!
//! The crate sits between the analysis and its front ends: it depends on `armdyn-study` and
//! `armdyn`, and the CLI and the Python package call it; nothing below it draws.
//!
//! ```no_run
//! let summary = armdyn_report::demo(std::path::Path::new("demo-out"))?;
//! print!("{}", summary.summary());
//! let (healthy, _) = summary.peak_fe_n(0);
//! let (affected, _) = summary.peak_fe_n(1);
//! assert!(affected > healthy);
//!
//! // A study file of your own, with a progress callback:
//! let r = armdyn_report::run_study(
//!     std::path::Path::new("study.toml"),
//!     &|done, total| eprintln!("{done}/{total} trials"),
//! )?;
//! println!("report: {}", r.report.display());
//! # Ok::<(), armdyn_study::StudyError>(())
//! ```

pub mod demo;
pub mod page;
pub mod plot;
pub mod report;
pub mod trial_page;

pub use demo::{DemoSummary, demo, demo_with_progress};
pub use report::{run_study, run_study_in, run_study_with};
pub use trial_page::{STUDY_PAGES, page, trial_page, trial_page_with};

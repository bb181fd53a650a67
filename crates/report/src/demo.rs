//! `armdyn demo`: the study of the built-in synthetic cohort ([`armdyn_study::demo`]),
//! recorded, analysed and reported into one folder.

use crate::report::run_study;
use armdyn_study::demo::write_cohort;
use armdyn_study::{StudyError, StudyResult};
use std::path::{Path, PathBuf};

/// What the demo produced.
#[derive(Debug, Clone)]
pub struct DemoSummary {
    /// The output directory.
    pub out_dir: PathBuf,
    /// Where the cohort's trials are (`out_dir/cohort`).
    pub cohort_dir: PathBuf,
    /// The study file written for the cohort.
    pub study_file: PathBuf,
    /// The report (`out_dir/report.html`).
    pub report: PathBuf,
    /// The study's results.
    pub study: StudyResult,
}

impl DemoSummary {
    /// Mean and SD over the subjects of group `g` of the peak shoulder |F_fe|, N.
    pub fn peak_fe_n(&self, g: usize) -> (f64, f64) {
        let v = self
            .study
            .variable("shoulder_force_fe_abs_N")
            .expect("built-in variable");
        (
            self.study.groups[g].peak_abs_mean[v],
            self.study.groups[g].peak_abs_sd[v],
        )
    }

    /// Lines for the terminal.
    pub fn summary(&self) -> String {
        format!(
            "demo cohort: {} (study file {})\n{}",
            self.cohort_dir.display(),
            self.study_file.display(),
            self.study.summary()
        )
    }
}

/// Runs the demo into `out_dir`: cohort in `out_dir/cohort`, study results and `report.html`
/// in `out_dir`.
pub fn demo(out_dir: &Path) -> Result<DemoSummary, StudyError> {
    demo_with_progress(out_dir, &|_, _| {})
}

/// As [`demo`], reporting the study's progress (`done`, `total` trials).
pub fn demo_with_progress(
    out_dir: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<DemoSummary, StudyError> {
    // Everything (cohort and results) into a fresh temporary folder inside `out_dir`, moved
    // into place once complete: a full disk or a kill leaves the previous complete demo.
    let stage = armdyn::output::StagingDir::new(out_dir)?;
    let cohort_dir = stage.path().join("cohort");
    std::fs::create_dir_all(&cohort_dir).map_err(|source| StudyError::Io {
        path: cohort_dir.clone(),
        source,
    })?;
    let study_file = write_cohort(&cohort_dir, 1, Some(".."))?;
    let mut study = run_study(&study_file, progress)?;
    let moved = |p: &Path| stage.final_path(p);
    study.out_dir = moved(&study.out_dir);
    study.report = moved(&study.report);
    study.study_file = moved(&study.study_file);
    study.files = study.files.iter().map(|f| moved(f)).collect();
    let summary = DemoSummary {
        out_dir: out_dir.to_path_buf(),
        cohort_dir: moved(&cohort_dir),
        report: study.report.clone(),
        study_file: moved(&study_file),
        study,
    };
    stage.commit()?;
    Ok(summary)
}

//! `armdyn analyze`: the library's trial run over the trials given, or over a study file's.

use crate::args::*;
use crate::print::*;
use std::path::{Path, PathBuf};

pub(crate) fn analyze(
    subject_path: &Path,
    static_trial: Option<&Path>,
    trials: &[PathBuf],
    dir: &Path,
    options: &armdyn::analyze::TrialOptions,
    overrides: Overrides,
    out: &mut String,
) -> Result<()> {
    use armdyn::analyze::run::{AnalysisRequest, ArgNames, Bands, TrialInput, TrialSource};
    use rayon::prelude::*;
    let Overrides {
        load_axes,
        normalise,
        power,
        units,
        static_frames,
        verbose,
        report,
        uncertainty,
        uncertainty_seed,
    } = overrides;
    let subject = armdyn::subject::SubjectFile::read(subject_path)?;
    let mut request = AnalysisRequest::new(subject, subject_path, ArgNames::CLI);
    request.static_trial = static_trial.map(TrialSource::File);
    request.static_frames = static_frames;
    request.trials = trials.iter().map(|t| TrialInput::file(t)).collect();
    request.options = *options;
    request.overrides = armdyn::analyze::run::Overrides {
        load_axes,
        normalise,
        power,
        point_units: units,
    };
    request.bands = Bands::Override {
        draws: uncertainty,
        seed: uncertainty_seed,
    };
    let analysis = request.validate()?;
    analysis.check_outputs(dir, report, &[])?;
    let model = analysis.model()?;
    if verbose {
        print_calibration(out, &model);
    }
    std::fs::create_dir_all(dir).map_err(|e| {
        armdyn::Error::from(e)
            .context(format!("{}: cannot create directory", dir.display()))
            .in_file(dir)
    })?;
    let bar = if trials.len() > 1 {
        progress_bar("trials")
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_length(trials.len() as u64);
    let page: Option<armdyn::analyze::run::Page> =
        report.then_some(armdyn_report::trial_page::page);
    let results: Vec<_> = (0..analysis.len())
        .into_par_iter()
        .map(|i| {
            let r = analysis
                .run_trial(&model, i)
                .and_then(|run| run.write(&model, dir, page));
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    for w in &model.warnings {
        print_warning(w);
    }
    let mut failed = Vec::new();
    for (t, r) in trials.iter().zip(&results) {
        match r {
            Ok(w) => {
                print_trial(out, &t.display().to_string(), &w.summary, dir);
                if verbose {
                    print_segments(out, &w.summary);
                }
                if let Some((s, files)) = &w.bands {
                    print_uncertainty(out, t, s, files);
                }
            }
            Err(e) => failed.push(e.to_string()),
        }
    }
    fail_if_any(&failed, results.len())
}

/// `analyze --study`: every trial of every subject of a study file.
pub(crate) fn analyze_study(
    file: &Path,
    dir: &Path,
    sequences: &armdyn::analyze::AngleSequences,
    pages: bool,
    out: &mut String,
) -> Result<()> {
    let bar = progress_bar("trials");
    // Workers report out of order: the bar only moves forward.
    let shown = std::sync::atomic::AtomicUsize::new(0);
    let r = armdyn_study::analyze_study_trials(
        file,
        dir,
        sequences,
        pages.then_some(armdyn_report::STUDY_PAGES),
        &|done, total| {
            bar.set_length(total as u64);
            let before = shown.fetch_max(done, std::sync::atomic::Ordering::Relaxed);
            bar.set_position(before.max(done) as u64);
        },
    )?;
    bar.finish_and_clear();
    for w in &r.warnings {
        warn(w);
    }
    let mut failed = Vec::new();
    for o in &r.outcomes {
        match &o.result {
            Ok(s) => {
                let what = format!("{} {}", o.subject, o.trial.display());
                print_trial(out, &what, s, &o.out_dir);
                if let Some((s, files)) = &o.uncertainty {
                    print_uncertainty(out, &o.trial, s, files);
                }
            }
            Err(e) => failed.push(e.to_string()),
        }
    }
    fail_if_any(&failed, r.outcomes.len())
}

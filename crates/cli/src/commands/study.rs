//! `armdyn study` and `armdyn demo`.

use crate::print::*;
use std::path::Path;

pub(crate) fn study(file: &Path, dir: Option<&Path>, out: &mut String) -> Result<()> {
    use std::sync::atomic::{AtomicU64, Ordering};
    let bar = progress_bar("trials");
    let trials = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    // Then the permutation tests' relabellings (minutes with max_permutations = 10^7 and
    // 15 subjects per group), on the same bar, with the time left.
    let (work, done) = (AtomicU64::new(0), AtomicU64::new(0));
    let relabelings = |more_total: u64, more_done: u64| {
        let total = work.fetch_add(more_total, Ordering::Relaxed) + more_total;
        let now = done.fetch_add(more_done, Ordering::Relaxed) + more_done;
        if more_total > 0 && now == 0 {
            bar.set_style(relabelings_style());
        }
        bar.set_length(total);
        bar.set_position(now);
    };
    // Before anything is written: no output of the study replaces one of its inputs.
    let spec = armdyn_study::StudyFile::read(file)?;
    let out_dir = dir.map_or_else(
        || armdyn_study::StudyFile::resolve(file, &spec.out),
        Path::to_path_buf,
    );
    let inputs = spec.inputs(file);
    armdyn::output::refuse_inputs_as_outputs(
        &inputs,
        &armdyn_report::report::planned_outputs(&out_dir),
    )?;
    armdyn::input::refuse_special_files(&inputs, "input")?;
    let result = armdyn_report::run_study_with(
        file,
        &out_dir,
        &armdyn_study::Progress {
            trials: &trials,
            relabelings: &relabelings,
        },
    )?;
    bar.finish_and_clear();
    for w in &result.warnings {
        warn(w);
    }
    outln!(
        out,
        "armdyn study: {} — {} subjects in {} groups",
        result.title,
        result.subjects.len(),
        result.groups.len()
    );
    outln!(
        out,
        "wrote {} files; open {}",
        result.files.len(),
        result.report.display()
    );
    Ok(())
}

pub(crate) fn demo(dir: &Path, out: &mut String) -> Result<()> {
    let bar = progress_bar("trials");
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let summary = armdyn_report::demo_with_progress(dir, &progress)?;
    bar.finish_and_clear();
    outln!(out, "{}", summary.summary());
    outln!(out, "open {}", summary.report.display());
    Ok(())
}

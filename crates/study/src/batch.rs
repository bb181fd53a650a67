//! Batch analysis: every trial of every subject of a study file, analysed in parallel (rayon
//! across all trials of all subjects) and written as `armdyn analyze` writes one subject's
//! trials: `<dir>/<subject id>/<trial>.csv`, `.sto` and `.json`, and with [`TrialPages`] the
//! trial's quick-look page `<trial>.html` (`armdyn_report::trial_page` makes them).
//!
//! A subject whose calibration fails, or a trial that cannot be read, fails alone: the other
//! trials still finish, and each outcome says what happened.

use crate::StudyError;
use crate::config::{StudyFile, StudyUncertainty};
use armdyn::analyze::run::{Analysis, Bands};
use armdyn::analyze::uncertainty::{Source, UncertaintyConfig, UncertaintySummary};
use armdyn::analyze::{AngleSequences, SubjectModel, TrialSummary};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// What became of one trial.
#[derive(Debug)]
pub struct TrialOutcome {
    /// The subject's id.
    pub subject: String,
    /// The trial file.
    pub trial: PathBuf,
    /// The folder its outputs went to.
    pub out_dir: PathBuf,
    /// Its summary, or why it failed.
    pub result: Result<TrialSummary, StudyError>,
    /// The trial's Monte Carlo bands, when the study file's `uncertainty` (or the subject
    /// file's `[uncertainty] draws`) asks for draws: their summary and the files written
    /// (`<trial>_mc.csv`, `<trial>_mc.json`), as `armdyn analyze --uncertainty` writes them.
    pub uncertainty: Option<(UncertaintySummary, Vec<PathBuf>)>,
}

/// The per-trial Monte Carlo configuration of a batch subject, `None` without draws: the
/// subject file's `[uncertainty]` (its SDs, half-width and, alone, its draws, as `armdyn
/// analyze` uses them), with the study file's `uncertainty` over it as `--uncertainty N`
/// overrides the subject file's draws: its draws, seed, tables and draws per source alone; a
/// source it does not list is held nominal (no table spread, zero joint-centre SDs, no marker
/// noise, no cutoff spread).
pub fn batch_uncertainty(
    study: Option<&StudyUncertainty>,
    subject: &armdyn::subject::SubjectFile,
) -> Option<UncertaintyConfig> {
    let mut cfg = subject.uncertainty.clone().unwrap_or_default();
    if let Some(u) = study {
        cfg.draws = u.draws;
        cfg.seed = u.seed;
        cfg.decomposition_draws = Some(u.per_source());
        let has = |s: Source| u.sources.contains(&s);
        cfg.bsp_tables = if has(Source::Bsp) {
            u.bsp_tables.clone()
        } else {
            Vec::new()
        };
        if !has(Source::JointCentres) {
            (cfg.gh_sd_mm, cfg.ejc_sd_mm, cfg.wjc_sd_mm) = (0.0, 0.0, 0.0);
        }
        cfg.marker_noise &= has(Source::MarkerNoise);
        if !has(Source::Cutoff) {
            cfg.cutoff_half_width_hz = 0.0;
        }
    }
    (cfg.draws > 0).then_some(cfg)
}

/// All outcomes of a batch, in study-file order, and the subjects' calibration warnings.
#[derive(Debug)]
pub struct BatchResult {
    /// One per trial.
    pub outcomes: Vec<TrialOutcome>,
    /// Calibration warnings, prefixed by the subject id.
    pub warnings: Vec<String>,
}

impl BatchResult {
    /// The number of trials that failed.
    pub fn failed(&self) -> usize {
        self.outcomes.iter().filter(|o| o.result.is_err()).count()
    }
}

/// The trial pages of a batch: each trial's page, and the script they share, written once
/// into the batch folder (not an input, and not someone else's file of that name).
#[derive(Debug, Clone, Copy)]
pub struct TrialPages {
    /// Makes a trial's page.
    pub page: armdyn::analyze::run::Page,
    /// The shared script's file name in the batch folder.
    pub script: &'static str,
    /// Its first line, by which armdyn knows the file as its own.
    pub script_head: &'static str,
    /// Its text.
    pub script_text: fn() -> String,
}

/// Analyses every trial of the study file `file`, writing the per-trial outputs under `dir`.
/// `progress(done, total)` is called as trials finish (from worker threads). `pages`: also
/// write each trial's page `<trial>.html`.
///
/// Errors before any analysis (a bad study or subject file, two subjects with one id, two
/// trials of a subject with one file stem) are returned; failures of single subjects or
/// trials are in their [`TrialOutcome`]s.
pub fn analyze_study_trials(
    file: &Path,
    dir: &Path,
    sequences: &AngleSequences,
    pages: Option<TrialPages>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<BatchResult, StudyError> {
    let study = StudyFile::read_for_batch(file)?;
    let mut prepared = crate::study::prepare(&study, file)?;
    // A subject listed twice (e.g. once per side, in two groups) is analysed once: every side
    // of its subject file is, as `armdyn analyze` does.
    let mut seen: Vec<(String, PathBuf)> = Vec::new();
    let mut keep: Vec<crate::study::Prepared> = Vec::with_capacity(prepared.len());
    for p in prepared.drain(..) {
        let id = p.subject.id.clone();
        if id.is_empty()
            || id == "."
            || id == ".."
            || id.contains(['/', '\\'])
            || Path::new(&id).is_absolute()
        {
            return Err(StudyError::Trial {
                file: p.subject_path.clone(),
                message: format!(
                    "id '{id}' cannot name the subject's output folder (no '/', '\\', '..' or empty id)"
                ),
            });
        }
        match seen.iter().position(|(i, _)| *i == id) {
            Some(k) if seen[k].1 != p.subject_path => {
                return Err(StudyError::Trial {
                    file: file.to_path_buf(),
                    message: format!(
                        "{} and {} both have the id '{id}': their outputs would share {}",
                        seen[k].1.display(),
                        p.subject_path.display(),
                        dir.join(&id).display()
                    ),
                });
            }
            // `seen` and `keep` grow together: the same index.
            Some(k) => {
                for (t, c) in p.trials.into_iter().zip(p.crops) {
                    if !keep[k].trials.contains(&t) {
                        keep[k].trials.push(t);
                        keep[k].crops.push(c);
                    }
                }
            }
            None => {
                seen.push((id, p.subject_path.clone()));
                keep.push(p);
            }
        }
    }
    let prepared = keep;
    if let Some(u) = &study.uncertainty
        && u.draws == 0
        && u.budget(study.groups.len()).0 > 0
    {
        return Err(armdyn::subject::ConfigError::new(
            file,
            "uncertainty.draws",
            "0: analyze --study writes each trial's bands from the draws of all the sources \
             together, so it needs draws > 0 (the draws per source alone only break them down); \
             give draws, or leave the key out",
        )
        .into());
    }
    if study.uncertainty.as_ref().is_some_and(|u| u.draws > 0) {
        crate::study::check_uncertainty(&prepared, &study, file)?;
    }
    // One trial run per subject, through the library's rules; the per-trial Monte Carlo
    // bands are the study's `uncertainty` applied to every trial.
    let analyses: Vec<Analysis<'_>> = prepared
        .iter()
        .map(|p| {
            p.analysis(
                sequences,
                pages.is_some(),
                Bands::Config(batch_uncertainty(study.uncertainty.as_ref(), &p.subject)),
            )
            .map_err(|source| StudyError::Analyze {
                subject: p.subject.id.clone(),
                source,
            })
        })
        .collect::<Result<_, _>>()?;
    // Before anything is written: no output replaces an input of the study (any subject's),
    // and no existing file named like an output is someone else's.
    let mut inputs = vec![file.to_path_buf()];
    for a in &analyses {
        inputs.extend(a.inputs());
    }
    for (p, a) in prepared.iter().zip(&analyses) {
        a.check_outputs(&dir.join(&p.subject.id), pages.is_some(), &inputs)
            .map_err(|e| StudyError::Trial {
                file: file.to_path_buf(),
                message: e.to_string(),
            })?;
    }
    if let Some(pages) = &pages {
        write_shared_script(pages, dir, &inputs, file)?;
    }
    let models: Vec<Result<SubjectModel, String>> = analyses
        .par_iter()
        .map(|a| a.model().map_err(|e| e.to_string()))
        .collect();
    let jobs: Vec<(usize, usize)> = analyses
        .iter()
        .enumerate()
        .flat_map(|(i, a)| (0..a.len()).map(move |j| (i, j)))
        .collect();
    let total = jobs.len();
    let done = AtomicUsize::new(0);
    progress(0, total);
    let page = pages.map(|p| p.page);
    let outcomes = jobs
        .par_iter()
        .map(|&(i, j)| {
            let p = &prepared[i];
            let trial = &p.trials[j];
            let out_dir = dir.join(&p.subject.id);
            let result = match &models[i] {
                Err(e) => Err(StudyError::Trial {
                    file: p.model_file().to_path_buf(),
                    message: format!("subject {} not calibrated: {e}", p.subject.id),
                }),
                Ok(model) => std::fs::create_dir_all(&out_dir)
                    .map_err(|source| StudyError::Io {
                        path: out_dir.clone(),
                        source,
                    })
                    .and_then(|()| {
                        analyses[i]
                            .run_trial(model, j)
                            .and_then(|run| run.write(model, &out_dir, page))
                            .map_err(|source| StudyError::Analyze {
                                subject: p.subject.id.clone(),
                                source,
                            })
                    }),
            };
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            let (result, uncertainty) = match result {
                Ok(w) => (Ok(w.summary), w.bands),
                Err(e) => (Err(e), None),
            };
            TrialOutcome {
                subject: p.subject.id.clone(),
                trial: trial.clone(),
                out_dir,
                result,
                uncertainty,
            }
        })
        .collect();
    let warnings = prepared
        .iter()
        .zip(&models)
        .filter_map(|(p, m)| m.as_ref().ok().map(|m| (p, m)))
        .flat_map(|(p, m)| m.warnings.iter().map(|w| format!("{}: {w}", p.subject.id)))
        .collect();
    Ok(BatchResult { outcomes, warnings })
}

/// Writes the trial pages' shared script into `dir`, refusing it where it would replace one of
/// `inputs` or a file of that name armdyn did not write.
fn write_shared_script(
    pages: &TrialPages,
    dir: &Path,
    inputs: &[PathBuf],
    study: &Path,
) -> Result<(), StudyError> {
    let path = dir.join(pages.script);
    armdyn::output::refuse_inputs_as_outputs(inputs, std::slice::from_ref(&path))?;
    if path.exists() {
        let mut head = vec![0u8; pages.script_head.len()];
        let ours = std::fs::File::open(&path)
            .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head))
            .is_ok()
            && head == pages.script_head.as_bytes();
        if !ours {
            return Err(StudyError::Trial {
                file: study.to_path_buf(),
                message: format!(
                    "{} is not the trial pages' script armdyn writes: move it, or choose another output folder",
                    path.display()
                ),
            });
        }
    }
    std::fs::create_dir_all(dir).map_err(|source| StudyError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    armdyn::output::atomic_write(&path, |w| {
        std::io::Write::write_all(w, (pages.script_text)().as_bytes())
    })
    .map_err(|source| StudyError::Io { path, source })
}

//! Batch analysis: every trial of every subject of a study file, analysed in parallel (rayon
//! across all trials of all subjects) and written as `armdyn analyze` writes one subject's
//! trials: `<dir>/<subject id>/<trial>.csv`, `.sto` and `.json`, and with `pages` the trial's
//! quick-look page `<trial>.html` ([`mod@crate::trial_page`]).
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
    pages: bool,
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
                pages,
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
        a.check_outputs(&dir.join(&p.subject.id), pages, &inputs)
            .map_err(|e| StudyError::Trial {
                file: file.to_path_buf(),
                message: e.to_string(),
            })?;
    }
    // The trial pages share one copy of three.js, `<dir>/armdyn-3d.js`: not an input, and
    // not someone else's file of that name.
    if pages {
        write_shared_script(dir, &inputs, file)?;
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
    let page: Option<armdyn::analyze::run::Page> = pages.then_some(crate::trial_page::study_page);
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

/// Writes the trial pages' shared script, [`crate::page::SHARED_SCRIPT`], into `dir`, refusing
/// it where it would replace one of `inputs` or a file of that name armdyn did not write.
fn write_shared_script(dir: &Path, inputs: &[PathBuf], study: &Path) -> Result<(), StudyError> {
    let path = dir.join(crate::page::SHARED_SCRIPT);
    armdyn::output::refuse_inputs_as_outputs(inputs, std::slice::from_ref(&path))
        .map_err(crate::report::output_error)?;
    if path.exists() {
        let mut head = vec![0u8; crate::page::SHARED_SCRIPT_HEAD.len()];
        let ours = std::fs::File::open(&path)
            .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head))
            .is_ok()
            && head == crate::page::SHARED_SCRIPT_HEAD.as_bytes();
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
        std::io::Write::write_all(w, crate::page::shared_script().as_bytes())
    })
    .map_err(|source| StudyError::Io { path, source })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two subjects of the virtual lab, one trial each plus one unreadable trial: the readable
    /// ones are written per subject, the bad one fails alone.
    #[test]
    fn every_subject_is_written_and_a_bad_trial_fails_alone() {
        let dir = std::env::temp_dir().join(format!("armdyn-batch-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut entries = String::new();
        for (id, iro) in [("A1", 0), ("B1", 30)] {
            let mut cfg: armdyn::synth::SynthConfig =
                toml::from_str(&format!("duration_s = 1.5\niro_deg = {iro}")).unwrap();
            cfg.subject.id = id.into();
            let lab = dir.join(id);
            armdyn::synth::run(&cfg, Path::new("<test>"), &lab).unwrap();
            // A1's trial is cropped to its frames 11–60 (as the file counts them).
            entries.push_str(&format!(
                "[[groups.subjects]]\nsubject = \"{id}/subject.toml\"\nstatic = \"{id}/static.c3d\"\ntrials = [{}]\n",
                if id == "B1" {
                    "\"B1/dynamic.c3d\", \"B1/missing.c3d\""
                } else {
                    "{ file = \"A1/dynamic.c3d\", frames = [11, 60] }"
                }
            ));
        }
        let group = |name: &str, body: &str| format!("[[groups]]\nname = \"{name}\"\n{body}");
        let (a, b) = entries.split_at(entries.find("[[groups.subjects]]\nsubject = \"B1").unwrap());
        std::fs::write(
            dir.join("study.toml"),
            format!("{}\n{}", group("healthy", a), group("affected", b)),
        )
        .unwrap();
        let calls = AtomicUsize::new(0);
        let r = analyze_study_trials(
            &dir.join("study.toml"),
            &dir.join("out"),
            &AngleSequences::default(),
            true,
            &|_, _| {
                calls.fetch_add(1, Ordering::Relaxed);
            },
        )
        .unwrap();
        assert_eq!(r.outcomes.len(), 3);
        assert_eq!(r.failed(), 1);
        assert_eq!(calls.load(Ordering::Relaxed), 4, "start + one per trial");
        for id in ["A1", "B1"] {
            for ext in ["csv", "sto", "json", "html"] {
                assert!(
                    dir.join(format!("out/{id}/dynamic.{ext}")).is_file(),
                    "{id} {ext}"
                );
            }
        }
        let summary = |id: &str| -> serde_json::Value {
            serde_json::from_str(
                &std::fs::read_to_string(dir.join(format!("out/{id}/dynamic.json"))).unwrap(),
            )
            .unwrap()
        };
        assert_eq!(summary("A1")["frames"], 50);
        assert_eq!(summary("A1")["first_frame"], 11);
        assert_eq!(summary("B1")["first_frame"], 1);
        // An id that cannot name a folder is refused before anything runs.
        let sub = dir.join("A1/subject.toml");
        let text = std::fs::read_to_string(&sub).unwrap();
        std::fs::write(&sub, text.replace("id = \"A1\"", "id = \"../escape\"")).unwrap();
        let e = analyze_study_trials(
            &dir.join("study.toml"),
            &dir.join("out2"),
            &AngleSequences::default(),
            false,
            &|_, _| {},
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("../escape") && e.contains("output folder"),
            "{e}"
        );
        assert!(!dir.join("escape").exists() && !dir.join("out2").exists());
        std::fs::write(&sub, text).unwrap();
        let bad = r.outcomes.iter().find(|o| o.result.is_err()).unwrap();
        let msg = bad.result.as_ref().unwrap_err().to_string();
        assert!(msg.contains("B1") && msg.contains("missing.c3d"), "{msg}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

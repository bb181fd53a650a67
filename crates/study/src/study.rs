//! Running a study: calibrate every subject (or pose it from its first trial), analyse every trial (in parallel), cut the
//! repetitions, time-normalise them, average per subject and per group, test the groups with
//! SPM{t}, and write the tables, figures and report.

use crate::StudyError;
use crate::config::StudyFile;
use crate::repetitions::detect_repetitions;
use crate::variables::{CYCLE_VARIABLE, Variable, all_variables};
use armdyn::analyze::{SubjectModel, TrialOptions};
use armdyn::model::Side;
use armdyn::subject::{ConfigError, SubjectFile};
use armdyn_stats::{PermutationSpmT, SpmT, mean_sd, time_normalise, ttest2};
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Nodes of a time-normalised curve (0, 1, …, 100 % of a repetition).
pub const NODES: usize = 101;

/// Peak values of one variable within one repetition (raw, not normalised, samples).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Largest magnitude.
    pub peak_abs: f64,
}

/// One repetition of one trial.
#[derive(Debug, Clone)]
pub struct RepetitionCurves {
    /// Trial name (file stem).
    pub trial: String,
    /// 1-based index within the trial.
    pub index: usize,
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// First and last frame within the analysed trial (as `time_s` counts them).
    pub frames: (usize, usize),
    /// Per variable (in [`StudyResult::variables`] order) the curve at [`NODES`] nodes.
    pub curves: Vec<Vec<f64>>,
    /// Per variable its peaks.
    pub peaks: Vec<Peak>,
}

/// One subject's results.
#[derive(Debug, Clone)]
pub struct SubjectResult {
    /// Subject id (from its subject file).
    pub id: String,
    /// Index of its group.
    pub group: usize,
    /// The arm compared.
    pub side: Side,
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Stature, m.
    pub height_m: f64,
    /// Trials analysed.
    pub trials: Vec<PathBuf>,
    /// All repetitions of all its trials.
    pub repetitions: Vec<RepetitionCurves>,
    /// Per variable the mean curve over the repetitions.
    pub mean: Vec<Vec<f64>>,
    /// Per variable the SD curve over the repetitions.
    pub sd: Vec<Vec<f64>>,
    /// Per variable the mean over repetitions of the peak magnitude.
    pub peak_abs: Vec<f64>,
}

/// One group's results: statistics over its subjects' mean curves.
#[derive(Debug, Clone)]
pub struct GroupResult {
    /// Name.
    pub name: String,
    /// Indices into [`StudyResult::subjects`].
    pub subjects: Vec<usize>,
    /// Per variable the mean of the subjects' mean curves.
    pub mean: Vec<Vec<f64>>,
    /// Per variable the SD between subjects.
    pub sd: Vec<Vec<f64>>,
    /// Per variable the mean over subjects of their peak magnitude.
    pub peak_abs_mean: Vec<f64>,
    /// Per variable the SD over subjects of their peak magnitude.
    pub peak_abs_sd: Vec<f64>,
}

/// The SPM tests of one variable: t = second group − first group.
#[derive(Debug, Clone, Serialize, Default)]
pub struct SpmResult {
    /// Variable name.
    pub variable: String,
    /// Label for display.
    pub label: String,
    /// The group whose mean is subtracted from.
    pub group_a: String,
    /// The group subtracted.
    pub group_b: String,
    /// Parametric SPM{t} with the random-field-theory threshold.
    pub rft: Option<SpmT>,
    /// Permutation SPM{t} (the cross-check).
    pub permutation: Option<PermutationSpmT>,
    /// Why a test could not be computed.
    pub error: Option<String>,
    /// Both tests' verdicts in words, and whether they agree ([`crate::headline`]); its
    /// opening sentence is the [`SpmResult::verdict`] ([`crate::verdict::assess`]).
    pub headline: Option<crate::headline::Headline>,
    /// The largest difference of the group means, its 95 % CI, Hedges' g and whether it
    /// exceeds the study's minimal meaningful difference (`None` if it cannot be computed).
    pub effect: Option<crate::verdict::EffectSummary>,
    /// Primary, secondary (Holm-corrected) or uncorrected (no primary named).
    pub role: crate::verdict::Role,
    /// Each test's smallest cluster p.
    pub p: Option<crate::verdict::TestP>,
    /// The same Holm-corrected over the secondary variables (secondary variables only).
    pub p_holm: Option<crate::verdict::TestP>,
    /// The verdict (`None` when a test or the effect could not be computed).
    pub verdict: Option<crate::verdict::Verdict>,
}

impl SpmResult {
    /// The RFT clusters with p < alpha.
    pub fn significant(&self) -> Vec<&armdyn_stats::Cluster> {
        self.rft
            .iter()
            .flat_map(|s| s.clusters.iter().filter(move |c| c.p < s.alpha))
            .collect()
    }

    /// The permutation test's clusters with p < alpha.
    pub fn significant_permutation(&self) -> Vec<&armdyn_stats::Cluster> {
        self.permutation
            .iter()
            .flat_map(|s| s.clusters.iter().filter(move |c| c.p < s.alpha))
            .collect()
    }
}

/// A representative trial's segment poses for the 3-D view (lab frame, right-equivalent arm).
#[derive(Debug, Clone, Serialize)]
pub struct ViewTrial {
    /// Caption.
    pub label: String,
    /// Group index.
    pub group: usize,
    /// Sample rate of the arrays below, Hz.
    pub rate_hz: f64,
    /// Thorax: IJ.
    pub ij: Vec<[f64; 3]>,
    /// Thorax: a point down its long axis (a fifth of the stature below IJ).
    pub thorax_low: Vec<[f64; 3]>,
    /// Shoulder centre GH.
    pub gh: Vec<[f64; 3]>,
    /// Elbow centre.
    pub ejc: Vec<[f64; 3]>,
    /// Wrist centre.
    pub wjc: Vec<[f64; 3]>,
    /// End of the hand.
    pub hand_end: Vec<[f64; 3]>,
    /// Humeral X axis (anterior) in the lab.
    pub ua_x: Vec<[f64; 3]>,
    /// Humeral Z axis (lateral, the flexion/extension axis) in the lab.
    pub ua_z: Vec<[f64; 3]>,
    /// Shoulder net force in the lab, N.
    pub force: Vec<[f64; 3]>,
    /// Its flexion/extension component, N.
    pub force_fe: Vec<f64>,
}

/// Everything a study computed, and where it was written.
#[derive(Debug, Clone)]
pub struct StudyResult {
    /// Title.
    pub title: String,
    /// The study file.
    pub study_file: PathBuf,
    /// The output directory.
    pub out_dir: PathBuf,
    /// The report.
    pub report: PathBuf,
    /// Every file written.
    pub files: Vec<PathBuf>,
    /// Significance level.
    pub alpha: f64,
    /// The permutation test's cluster metric.
    pub cluster_metric: armdyn_stats::ClusterMetric,
    /// The primary outcome, if the study file names one.
    pub primary: Option<String>,
    /// The minimal meaningful differences.
    pub min_meaningful: crate::config::MinMeaningful,
    /// Whether the figures and tests compare signed curves or magnitudes.
    pub curves: crate::variables::Curves,
    /// The compared variables.
    pub variables: Vec<Variable>,
    /// Subjects, group by group.
    pub subjects: Vec<SubjectResult>,
    /// The groups (one or two).
    pub groups: Vec<GroupResult>,
    /// SPM per tested variable (empty when [`StudyResult::no_test`] says why).
    pub spm: Vec<SpmResult>,
    /// Why the groups were not tested (one group, or a group of one subject): the study is
    /// then descriptive, mean ± SD only.
    pub no_test: Option<String>,
    /// Representative trials (one per group) for the 3-D view.
    pub view: Vec<ViewTrial>,
    /// Warnings from calibration, tracking and the repetition detection.
    pub warnings: Vec<String>,
    /// The Monte Carlo draws (`uncertainty` in the study file).
    pub uncertainty: Option<crate::uncertainty::StudyDraws>,
}

impl StudyResult {
    /// Index of a variable by name.
    pub fn variable(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v.name == name)
    }

    /// The SPM result of a variable.
    pub fn spm_of(&self, name: &str) -> Option<&SpmResult> {
        self.spm.iter().find(|s| s.variable == name)
    }

    /// Number of repetitions analysed.
    pub fn repetition_count(&self) -> usize {
        self.subjects.iter().map(|s| s.repetitions.len()).sum()
    }

    /// A few lines for the terminal: groups, peak |F_fe|, SPM clusters, the report's path.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let trials: usize = self.subjects.iter().map(|x| x.trials.len()).sum();
        s += &format!(
            "{}: {} subjects, {} trials, {} repetitions\n",
            self.title,
            self.subjects.len(),
            trials,
            self.repetition_count()
        );
        if let Some(v) = self.variable("shoulder_force_fe_abs_N") {
            for g in &self.groups {
                s += &format!(
                    "  {:<12} n = {}  peak shoulder |F_fe| = {:.2} ± {:.2} N\n",
                    g.name,
                    g.subjects.len(),
                    g.peak_abs_mean[v],
                    g.peak_abs_sd[v]
                );
            }
        }
        if let Some(why) = &self.no_test {
            s += &format!("  no group comparison: {why}\n");
        }
        for r in &self.spm {
            let clusters = |cs: &[armdyn_stats::Cluster], alpha: f64| -> String {
                if cs.is_empty() {
                    return "no cluster".into();
                }
                cs.iter()
                    .map(|c| {
                        format!(
                            "{} (p {}{})",
                            crate::headline::pct_range(c.start, c.end),
                            crate::headline::fmt_p(c.p),
                            if c.p < alpha { "" } else { ", n.s." }
                        )
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let (Some(rft), Some(perm)) = (&r.rft, &r.permutation) else {
                s += &format!(
                    "  SPM {:<28} not computed: {}\n",
                    r.variable,
                    r.error.as_deref().unwrap_or("?")
                );
                continue;
            };
            s += &format!(
                "  SPM {:<28} RFT t* = {:.2}: {}; permutation t* = {:.2}: {}{}\n",
                r.variable,
                rft.t_critical,
                clusters(&rft.clusters, rft.alpha),
                perm.t_critical,
                clusters(&perm.clusters, perm.alpha),
                r.verdict
                    .map_or(String::new(), |v| format!("  → {}", v.name()))
            );
        }
        if let Some(p) = self.spm.iter().find_map(|r| r.permutation.as_ref()) {
            s += &format!(
                "  permutation SPM: {} of {} relabelings evaluated ({}), smallest possible p = {:.3}\n",
                p.n_permutations,
                p.n_relabelings,
                if p.exact { "exact" } else { "random subset" },
                p.min_p
            );
        }
        if !self.warnings.is_empty() {
            s += &format!("  {} warnings (see the report)\n", self.warnings.len());
        }
        s += &format!("report: {}\n", self.report.display());
        s
    }
}

/// A subject as prepared for analysis.
pub(crate) struct Prepared {
    pub(crate) group: usize,
    /// Its key in the study file, `groups[G].subjects[S]`.
    pub(crate) key: String,
    pub(crate) subject: SubjectFile,
    pub(crate) subject_path: PathBuf,
    /// The static trial; `None` for a posed subject (its model from its first trial).
    pub(crate) static_trial: Option<PathBuf>,
    pub(crate) trials: Vec<PathBuf>,
    /// The part of each trial to analyse.
    pub(crate) crops: Vec<Option<armdyn::analyze::Crop>>,
    pub(crate) side: Side,
}

/// Warnings as `who: what`, one line per kind of message: messages that differ only in
/// their numbers (the same BSP note for every subject, with each one's mass and height) are
/// one line, the numbers that differ shown as `…` (the subjects table has them), naming how
/// many and which (`… (8 subjects or trials: H01, H02, …)`), in the order they first appear.
pub fn merge_warnings(items: Vec<(String, String)>) -> Vec<String> {
    // A message's kind: its text with every run of digits as `#`.
    let kind = |m: &str| {
        let mut k = String::with_capacity(m.len());
        let mut digits = false;
        for c in m.chars() {
            if c.is_ascii_digit() {
                if !digits {
                    k.push('#');
                }
                digits = true;
            } else {
                digits = false;
                k.push(c);
            }
        }
        k
    };
    let mut order: Vec<(String, Vec<String>, Vec<String>)> = Vec::new();
    for (who, what) in items {
        let k = kind(&what);
        match order.iter_mut().find(|(key, ..)| *key == k) {
            Some((_, whos, whats)) => {
                if !whos.contains(&who) {
                    whos.push(who);
                }
                whats.push(what);
            }
            None => order.push((k, vec![who], vec![what])),
        }
    }
    order
        .into_iter()
        .map(|(_, whos, whats)| {
            let what = if whats.iter().all(|w| *w == whats[0]) {
                whats[0].clone()
            } else {
                // Token by token: a token that differs between the messages has its digits
                // (and the decimal point between them) replaced by `…`.
                let split: Vec<Vec<&str>> = whats.iter().map(|w| w.split(' ').collect()).collect();
                split[0]
                    .iter()
                    .enumerate()
                    .map(|(i, tok)| {
                        if split.iter().all(|t| t.get(i) == Some(tok)) {
                            (*tok).to_string()
                        } else {
                            let mut o = String::new();
                            let mut digits = false;
                            for c in tok.chars() {
                                if c.is_ascii_digit() || (digits && c == '.') {
                                    if !digits {
                                        o.push('…');
                                    }
                                    digits = true;
                                } else {
                                    digits = false;
                                    o.push(c);
                                }
                            }
                            o
                        }
                    })
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            match whos.as_slice() {
                [one] if whats.len() == 1 => format!("{one}: {what}"),
                [one] => format!("{one}: {what} ({} times)", whats.len()),
                _ => format!(
                    "{what} ({} subjects or trials: {})",
                    whos.len(),
                    whos.join(", ")
                ),
            }
        })
        .collect()
}

/// One analysed trial, reduced to its repetitions.
struct TrialCurves {
    subject: usize,
    repetitions: Vec<RepetitionCurves>,
    /// Its warnings: who (subject and trial) and what.
    warnings: Vec<(String, String)>,
    /// The 3-D view of the subject's first trial, from its poses (no tracking again).
    view: Option<Result<ViewTrial, String>>,
}

/// What a study reports as it runs, from worker threads: the trials, then the relabellings
/// of the permutation tests (with `max_permutations = 10000000` and 15 subjects per group
/// they take minutes: a front end shows how far they are).
pub struct Progress<'a> {
    /// `(done, total)` trials analysed.
    pub trials: &'a (dyn Fn(usize, usize) + Sync),
    /// `(more_total, more_done)` relabelling evaluations: each permutation test adds its
    /// work ([`armdyn_stats::TTest2::permutation_work`]) to the total as it starts, then
    /// what it has done as it goes; when every test has finished, the two sums are equal.
    pub relabelings: &'a (dyn Fn(u64, u64) + Sync),
}

/// Analyses the study file `study` (read from `path`): every trial, the repetitions, the
/// groups and their comparison, for outputs in `out_dir`. It writes nothing:
/// `armdyn_report::run_study` writes the tables, figures and report.
pub fn analyse_study(
    study: &StudyFile,
    path: &Path,
    out_dir: &Path,
    progress: &Progress<'_>,
) -> Result<StudyResult, StudyError> {
    let mut result = analyse(study, path, progress)?;
    result.out_dir = out_dir.to_path_buf();
    Ok(result)
}

pub(crate) fn prepare(study: &StudyFile, path: &Path) -> Result<Vec<Prepared>, StudyError> {
    let mut out = Vec::new();
    for (g, group) in study.groups.iter().enumerate() {
        for (s, spec) in group.subjects.iter().enumerate() {
            let subject_path = StudyFile::resolve(path, &spec.subject);
            let subject = SubjectFile::read(&subject_path)?;
            let side = match spec.side {
                Some(side) if subject.sides.contains(&side) => side,
                Some(side) => {
                    return Err(ConfigError::new(
                        path,
                        format!("groups[{g}].subjects[{s}].side"),
                        format!(
                            "side '{side}' is not among the sides of {}",
                            subject_path.display()
                        ),
                    )
                    .into());
                }
                None => *subject.sides.first().ok_or_else(|| {
                    ConfigError::new(&subject_path, "sides", "lists no side to analyse")
                })?,
            };
            let key = format!("groups[{g}].subjects[{s}]");
            // As `armdyn analyze` with and without --static.
            match (&spec.static_trial, subject.posed_from_trials()) {
                (Some(_), true) => {
                    return Err(ConfigError::new(
                        path,
                        format!("{key}.static"),
                        format!(
                            "{} has {}: there is no static trial to give (its model is posed \
                             from its first trial); remove the key",
                            subject_path.display(),
                            subject.pose_table()
                        ),
                    )
                    .into());
                }
                (None, false) => {
                    return Err(ConfigError::new(
                        path,
                        format!("{key}.static"),
                        format!(
                            "missing: {} has neither [poses] nor [plug_in_gait], so its segments \
                             are calibrated from a static trial",
                            subject_path.display()
                        ),
                    )
                    .into());
                }
                _ => {}
            }
            out.push(Prepared {
                group: g,
                key,
                static_trial: spec
                    .static_trial
                    .as_ref()
                    .map(|st| StudyFile::resolve(path, st)),
                subject,
                subject_path,
                trials: spec
                    .trials
                    .iter()
                    .map(|t| StudyFile::resolve(path, t.path()))
                    .collect(),
                crops: spec
                    .trials
                    .iter()
                    .enumerate()
                    .map(|(t, c)| {
                        c.crop().map_err(|e| {
                            ConfigError::new(
                                path,
                                format!("groups[{g}].subjects[{s}].trials[{t}]"),
                                e,
                            )
                        })
                    })
                    .collect::<Result<_, _>>()?,
                side,
            });
        }
    }
    Ok(out)
}

/// The cohort of a study must be unambiguous (the file-level rules are
/// [`StudyFile::read`]'s): one id names one subject file, and a subject's arm is compared once.
/// An error names both entries; a subject whose two arms are both in the study is legitimate
/// but the two-sample test then treats them as independent subjects, which a warning says.
pub(crate) fn check_cohort(
    prepared: &[Prepared],
    study: &StudyFile,
    path: &Path,
) -> Result<Vec<String>, StudyError> {
    let same_file = |a: &Path, b: &Path| {
        a == b
            || matches!(
                (std::fs::canonicalize(a), std::fs::canonicalize(b)),
                (Ok(x), Ok(y)) if x == y
            )
    };
    let group = |p: &Prepared| study.groups[p.group].name.as_str();
    let arm = |s: Side| if s == Side::Right { "right" } else { "left" };
    let mut warnings = Vec::new();
    for (j, b) in prepared.iter().enumerate() {
        for a in &prepared[..j] {
            if a.subject.id != b.subject.id {
                continue;
            }
            if !same_file(&a.subject_path, &b.subject_path) {
                return Err(ConfigError::new(
                    path,
                    format!("{}.subject", b.key),
                    format!(
                        "{} and {} ({}.subject) both have the id '{}': a subject id must name one \
                         subject in the tables and the report",
                        b.subject_path.display(),
                        a.subject_path.display(),
                        a.key,
                        b.subject.id
                    ),
                )
                .into());
            }
            let (ga, gb) = (group(a), group(b));
            if a.side == b.side {
                return Err(ConfigError::new(
                    path,
                    b.key.clone(),
                    if a.group == b.group {
                        format!(
                            "subject '{}' ({} arm) is listed twice in group '{gb}' (also as \
                             {}): list each arm once, with all its trials",
                            b.subject.id,
                            arm(b.side),
                            a.key
                        )
                    } else {
                        format!(
                            "subject '{}' ({} arm) is in both groups: '{ga}' ({}) and '{gb}' \
                             ({}); a subject's arm belongs to one group",
                            b.subject.id,
                            arm(b.side),
                            a.key,
                            b.key
                        )
                    },
                )
                .into());
            }
            warnings.push(if a.group == b.group {
                format!(
                    "{}: subject '{}' is in group '{gb}' with both arms ({} as {}, {} as {}): the \
                     group's mean and SD count them as two subjects, which overstates its size",
                    path.display(),
                    b.subject.id,
                    arm(a.side),
                    a.key,
                    arm(b.side),
                    b.key
                )
            } else {
                format!(
                    "{}: subject '{}' is in both groups, its {} arm in '{ga}' ({}) and its {} arm \
                     in '{gb}' ({}): the two-sample test treats the two arms as independent \
                     subjects, where a paired test would be the right one",
                    path.display(),
                    b.subject.id,
                    arm(a.side),
                    a.key,
                    arm(b.side),
                    b.key
                )
            });
        }
    }
    Ok(warnings)
}

impl Prepared {
    /// The file the subject's model comes from: its static trial, or for a posed subject its
    /// first trial.
    pub(crate) fn model_file(&self) -> &Path {
        self.static_trial
            .as_deref()
            .or(self.trials.first().map(PathBuf::as_path))
            .unwrap_or(Path::new(""))
    }

    /// The subject's trial run (the library's rules applied): its static trial, or for a
    /// posed subject (`[poses]`, `[plug_in_gait]`) its first trial's poses as `armdyn analyze`
    /// uses them without `--static` (the whole trial, whatever its crop); its trials with
    /// their crops.
    pub(crate) fn analysis(
        &self,
        sequences: &armdyn::analyze::AngleSequences,
        keep_poses: bool,
        bands: armdyn::analyze::run::Bands,
    ) -> Result<armdyn::analyze::run::Analysis<'_>, armdyn::analyze::AnalyzeError> {
        use armdyn::analyze::run::{AnalysisRequest, ArgNames, TrialInput, TrialSource};
        let mut request =
            AnalysisRequest::new(self.subject.clone(), &self.subject_path, ArgNames::STUDY);
        request.static_trial = self.static_trial.as_deref().map(TrialSource::File);
        request.trials = self
            .trials
            .iter()
            .zip(&self.crops)
            .map(|(t, &crop)| TrialInput {
                source: TrialSource::File(t),
                crop,
            })
            .collect();
        request.options = TrialOptions {
            sequences: *sequences,
            crop: None,
            keep_poses,
        };
        request.bands = bands;
        request.validate()
    }
}

/// The study's Monte Carlo draws perturb each subject's static calibration (its joint
/// centres) and its markers, which a posed subject does not have: refused, naming the key and
/// the first posed subject (as `armdyn analyze --uncertainty` refuses them).
pub(crate) fn check_uncertainty(
    prepared: &[Prepared],
    study: &StudyFile,
    path: &Path,
) -> Result<(), StudyError> {
    let Some(u) = &study.uncertainty else {
        return Ok(());
    };
    if u.budget(study.groups.len()).0 == 0 {
        return Ok(());
    }
    match prepared.iter().find(|p| p.static_trial.is_none()) {
        Some(p) => Err(ConfigError::new(
            path,
            "uncertainty",
            format!(
                "the Monte Carlo draws perturb each subject's markers and its static calibration, \
                 which {} ({}) does not have: its subject file has {}; remove the key, or the \
                 posed subjects",
                p.key,
                p.subject_path.display(),
                p.subject.pose_table()
            ),
        )
        .into()),
        None => Ok(()),
    }
}

/// Every (subject index, trial index, trial) of the prepared subjects, in study-file order.
pub(crate) fn trial_jobs(prepared: &[Prepared]) -> Vec<(usize, usize, &PathBuf)> {
    prepared
        .iter()
        .enumerate()
        .flat_map(|(i, p)| p.trials.iter().enumerate().map(move |(j, t)| (i, j, t)))
        .collect()
}

/// Analyses every trial of a study (no files written).
fn analyse(
    study: &StudyFile,
    path: &Path,
    progress: &Progress<'_>,
) -> Result<StudyResult, StudyError> {
    let relabelings = progress.relabelings;
    let progress = progress.trials;
    let prepared = prepare(study, path)?;
    let cohort_warnings = check_cohort(&prepared, study, path)?;
    check_uncertainty(&prepared, study, path)?;
    let variables = all_variables();
    // One trial run per subject (the library's rules); the poses kept for the 3-D view.
    let analyses: Vec<armdyn::analyze::run::Analysis<'_>> = prepared
        .iter()
        .map(|p| {
            p.analysis(
                &Default::default(),
                true,
                armdyn::analyze::run::Bands::Config(None),
            )
            .map_err(|source| StudyError::Analyze {
                subject: p.subject.id.clone(),
                source,
            })
        })
        .collect::<Result<_, _>>()?;
    let models: Vec<SubjectModel> = prepared
        .par_iter()
        .zip(&analyses)
        .map(|(p, a)| {
            a.model().map_err(|source| StudyError::Analyze {
                subject: p.subject.id.clone(),
                source,
            })
        })
        .collect::<Result<_, _>>()?;
    let jobs = trial_jobs(&prepared);
    let total = jobs.len();
    let done = AtomicUsize::new(0);
    progress(0, total);
    let trials: Vec<TrialCurves> = jobs
        .par_iter()
        .map(|&(i, j, trial)| {
            let r = trial_curves(
                &prepared[i],
                &analyses[i],
                &models[i],
                i,
                j,
                trial,
                &variables,
                study,
            );
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            r
        })
        .collect::<Result<_, _>>()?;

    let mut warnings: Vec<String> = cohort_warnings;
    // The subjects' and trials' warnings, one line per message with who it concerns.
    let mut who_what: Vec<(String, String)> = models
        .iter()
        .flat_map(|m| {
            m.warnings
                .iter()
                .map(|w| (m.subject.id.clone(), w.to_string()))
        })
        .collect();
    let mut subjects: Vec<SubjectResult> = prepared
        .iter()
        .map(|p| SubjectResult {
            id: p.subject.id.clone(),
            group: p.group,
            side: p.side,
            mass_kg: p.subject.mass_kg,
            height_m: p.subject.height_m,
            trials: p.trials.clone(),
            repetitions: Vec::new(),
            mean: Vec::new(),
            sd: Vec::new(),
            peak_abs: Vec::new(),
        })
        .collect();
    let mut views: Vec<Option<Result<ViewTrial, String>>> = vec![None; prepared.len()];
    let repetition_frames: Vec<Vec<(usize, usize)>> = trials
        .iter()
        .map(|t| t.repetitions.iter().map(|r| r.frames).collect())
        .collect();
    for t in trials {
        if t.view.is_some() {
            views[t.subject] = t.view;
        }
        who_what.extend(t.warnings);
        subjects[t.subject].repetitions.extend(t.repetitions);
    }
    warnings.extend(merge_warnings(who_what));
    for s in &mut subjects {
        for v in 0..variables.len() {
            let curves: Vec<Vec<f64>> = s.repetitions.iter().map(|r| r.curves[v].clone()).collect();
            let (m, sd) = mean_sd(&curves);
            s.mean.push(m);
            s.sd.push(sd);
            let peaks: Vec<f64> = s
                .repetitions
                .iter()
                .map(|r| r.peaks[v].peak_abs)
                .filter(|x| x.is_finite())
                .collect();
            s.peak_abs.push(if peaks.is_empty() {
                f64::NAN
            } else {
                peaks.iter().sum::<f64>() / peaks.len() as f64
            });
        }
    }
    let groups: Vec<GroupResult> = study
        .groups
        .iter()
        .enumerate()
        .map(|(g, spec)| {
            let members: Vec<usize> = (0..subjects.len())
                .filter(|&i| subjects[i].group == g)
                .collect();
            let mut gr = GroupResult {
                name: spec.name.clone(),
                subjects: members.clone(),
                mean: Vec::new(),
                sd: Vec::new(),
                peak_abs_mean: Vec::new(),
                peak_abs_sd: Vec::new(),
            };
            for v in 0..variables.len() {
                let curves: Vec<Vec<f64>> = members
                    .iter()
                    .map(|&i| subjects[i].mean[v].clone())
                    .collect();
                let (m, sd) = mean_sd(&curves);
                gr.mean.push(m);
                gr.sd.push(sd);
                let peaks: Vec<Vec<f64>> = members
                    .iter()
                    .map(|&i| vec![subjects[i].peak_abs[v]])
                    .collect();
                let (m, sd) = mean_sd(&peaks);
                gr.peak_abs_mean
                    .push(m.first().copied().unwrap_or(f64::NAN));
                gr.peak_abs_sd.push(sd.first().copied().unwrap_or(f64::NAN));
            }
            gr
        })
        .collect();
    let no_test = no_test_reason(&groups);
    let spm = if no_test.is_some() {
        Vec::new()
    } else {
        let mut spm: Vec<SpmResult> = study
            .curves
            .spm_variables()
            .iter()
            .filter_map(|name| variables.iter().position(|v| v.name == *name))
            .collect::<Vec<_>>()
            .par_iter()
            .map(|&v| spm_test(study, &variables[v], v, &subjects, &groups, relabelings))
            .collect();
        crate::verdict::assess(&mut spm, study.primary.as_deref(), study.alpha);
        spm
    };
    // The 3-D view: the first trial of each group's first subject.
    let mut view = Vec::new();
    for (g, group) in groups.iter().enumerate() {
        let Some(&i) = group.subjects.first() else {
            continue;
        };
        match views[i].take() {
            Some(Ok(mut v)) => {
                v.group = g;
                v.label = format!("{}: {}", group.name, v.label);
                view.push(v);
            }
            Some(Err(e)) => warnings.push(format!("3-D view of {}: {e}", prepared[i].subject.id)),
            None => {}
        }
    }
    let uncertainty = match &study.uncertainty {
        Some(u) if u.budget(study.groups.len()).0 > 0 => {
            let data: Vec<crate::uncertainty::TrialData> = jobs
                .par_iter()
                .zip(repetition_frames)
                .map(|(&(i, j, trial), repetitions)| {
                    let crop = prepared[i].crops[j];
                    let (markers, analogs) = armdyn::analyze::read_trial(&models[i], trial)
                        .map_err(|source| StudyError::Analyze {
                            subject: prepared[i].subject.id.clone(),
                            source,
                        })?;
                    Ok(crate::uncertainty::TrialData {
                        subject: i,
                        file: trial.clone(),
                        options: TrialOptions {
                            crop,
                            ..Default::default()
                        },
                        repetitions,
                        markers,
                        analogs,
                    })
                })
                .collect::<Result<_, StudyError>>()?;
            let draws = crate::uncertainty::run(
                u,
                study,
                &prepared,
                &models,
                &data,
                &variables,
                &spm,
                relabelings,
            )?;
            warnings.extend(draws.warnings.iter().cloned());
            Some(draws)
        }
        _ => None,
    };
    Ok(StudyResult {
        uncertainty,
        title: study.title.clone(),
        study_file: path.to_path_buf(),
        out_dir: PathBuf::new(),
        report: PathBuf::new(),
        files: Vec::new(),
        alpha: study.alpha,
        cluster_metric: study.cluster_metric,
        primary: study.primary.clone(),
        min_meaningful: study.min_meaningful,
        curves: study.curves,
        variables,
        subjects,
        groups,
        spm,
        no_test,
        view,
        warnings,
    })
}

/// Why the groups cannot be compared, if they cannot: a two-sample test needs two groups of
/// at least two subjects each (a between-subject SD in each).
pub(crate) fn no_test_reason(groups: &[GroupResult]) -> Option<String> {
    if groups.len() == 1 {
        let n = groups[0].subjects.len();
        return Some(format!(
            "the study has one group ('{}'): it is described ({}), not tested",
            groups[0].name,
            if n == 1 {
                "one subject: the mean ± SD over its repetitions".to_string()
            } else {
                format!("mean ± SD over its {n} subjects")
            }
        ));
    }
    let small: Vec<String> = groups
        .iter()
        .filter(|g| g.subjects.len() < 2)
        .map(|g| format!("'{}' has {} subject", g.name, g.subjects.len()))
        .collect();
    (!small.is_empty()).then(|| {
        format!(
            "{}: a two-sample t test needs at least two subjects per group (a between-subject \
             SD in each), so the groups are described (mean ± SD), not tested",
            small.join(", ")
        )
    })
}

#[allow(clippy::too_many_arguments)]
fn trial_curves(
    p: &Prepared,
    analysis: &armdyn::analyze::run::Analysis<'_>,
    model: &SubjectModel,
    subject: usize,
    index: usize,
    trial: &Path,
    variables: &[Variable],
    study: &StudyFile,
) -> Result<TrialCurves, StudyError> {
    // The subject's first trial (the first entry: a file may be listed as two crops) also
    // gives the 3-D view, from its poses.
    let first = index == 0;
    let mut result = analysis
        .run_trial(model, index)
        .map_err(|source| StudyError::Analyze {
            subject: p.subject.id.clone(),
            source,
        })?
        .result;
    if !first {
        for arm in &mut result.arms {
            arm.poses = None;
        }
    }
    let arm = result
        .arms
        .iter()
        .find(|a| a.side == p.side)
        .ok_or_else(|| StudyError::Trial {
            file: trial.to_path_buf(),
            message: format!("the {} arm was not analysed", p.side),
        })?;
    let rate = if result.time_s.len() > 1 {
        1.0 / (result.time_s[1] - result.time_s[0])
    } else {
        1.0
    };
    let series: Vec<Option<Vec<f64>>> = variables.iter().map(|v| v.series(arm)).collect();
    let cycle = variables
        .iter()
        .position(|v| v.name == CYCLE_VARIABLE)
        .and_then(|i| series[i].as_ref())
        .ok_or_else(|| StudyError::Trial {
            file: trial.to_path_buf(),
            message: "no shoulder flexion angle".into(),
        })?;
    let reps = detect_repetitions(cycle, rate, &study.repetitions);
    if reps.is_empty() {
        let finite: Vec<f64> = cycle.iter().copied().filter(|v| v.is_finite()).collect();
        let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        return Err(StudyError::Trial {
            file: trial.to_path_buf(),
            message: format!(
                "no complete repetition (extension → flexion → extension) in the shoulder \
                 flexion angle, which ranges {lo:.1}° to {hi:.1}°"
            ),
        });
    }
    let who = format!("{} {}", p.subject.id, result.name);
    let mut warnings: Vec<(String, String)> = result
        .warnings
        .iter()
        .map(|w| (who.clone(), w.to_string()))
        .collect();
    let repetitions = reps
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let mut curves = Vec::with_capacity(variables.len());
            let mut peaks = Vec::with_capacity(variables.len());
            for s in &series {
                match s {
                    Some(s) => {
                        let seg = &s[r.start..=r.end];
                        curves.push(time_normalise(seg, NODES));
                        let f = || seg.iter().copied().filter(|x| x.is_finite());
                        let min = f().fold(f64::INFINITY, f64::min);
                        let max = f().fold(f64::NEG_INFINITY, f64::max);
                        let fin = |x: f64| if x.is_finite() { x } else { f64::NAN };
                        peaks.push(Peak {
                            min: fin(min),
                            max: fin(max),
                            peak_abs: fin(min.abs().max(max.abs())),
                        });
                    }
                    None => {
                        curves.push(vec![f64::NAN; NODES]);
                        peaks.push(Peak {
                            min: f64::NAN,
                            max: f64::NAN,
                            peak_abs: f64::NAN,
                        });
                    }
                }
            }
            RepetitionCurves {
                trial: result.name.clone(),
                index: k + 1,
                // On the file's clock (a cropped trial keeps it).
                start_s: result.time_s[r.start],
                end_s: result.time_s[r.end],
                frames: (r.start, r.end),
                curves,
                peaks,
            }
        })
        .collect();
    if reps.len() < 2 {
        warnings.push((
            trial.display().to_string(),
            format!("only {} complete repetition found", reps.len()),
        ));
    }
    let view = first.then(|| view_trial(p, model, arm, &result.name).map_err(|e| e.to_string()));
    Ok(TrialCurves {
        subject,
        repetitions,
        warnings,
        view,
    })
}

fn spm_test(
    study: &StudyFile,
    var: &Variable,
    v: usize,
    subjects: &[SubjectResult],
    groups: &[GroupResult],
    relabelings: &(dyn Fn(u64, u64) + Sync),
) -> SpmResult {
    let curves = |g: &GroupResult| -> Vec<Vec<f64>> {
        g.subjects
            .iter()
            .map(|&i| subjects[i].mean[v].clone())
            .collect()
    };
    let (a, b) = (curves(&groups[1]), curves(&groups[0]));
    let mut r = SpmResult {
        variable: var.name.clone(),
        label: var.label(),
        group_a: groups[1].name.clone(),
        group_b: groups[0].name.clone(),
        rft: None,
        permutation: None,
        error: None,
        headline: None,
        ..Default::default()
    };
    let unit = var.quantity.unit();
    r.effect = armdyn_stats::effect(&a, &b).ok().map(|e| {
        crate::verdict::EffectSummary::new(&e, unit, study.min_meaningful.of(var.quantity))
    });
    match ttest2(&a, &b) {
        Ok(tt) => {
            match tt.inference_rft(study.alpha, true) {
                Ok(s) => r.rft = Some(s),
                Err(e) => r.error = Some(format!("RFT: {e}")),
            }
            match crate::uncertainty::permutation_test(
                &tt,
                study.alpha,
                study.max_permutations,
                study.cluster_metric,
                relabelings,
            ) {
                Ok(p) => r.permutation = Some(p),
                Err(e) => r.error = Some(format!("permutation: {e}")),
            }
        }
        Err(e) => r.error = Some(e.to_string()),
    }
    r.headline = Some(crate::headline::headline(&r));
    r
}

/// The 3-D view of one analysed arm (group and label completed by the caller), drawn from the
/// poses the analysis tracked, in the arm's right-equivalent space; the force arrow is the lab
/// force reflected into that space, so it does not depend on `load_axes`.
fn view_trial(
    p: &Prepared,
    model: &SubjectModel,
    arm: &armdyn::analyze::ArmResult,
    trial_name: &str,
) -> Result<ViewTrial, StudyError> {
    let label = format!(
        "{} ({} arm, {})",
        p.subject.id,
        if p.side == Side::Right {
            "right"
        } else {
            "left, mirrored"
        },
        trial_name
    );
    arm_view(model, arm, label, usize::MAX).map_err(|message| StudyError::Trial {
        file: p.trials[0].clone(),
        message,
    })
}

/// The 3-D view of `arm` (analysed with its poses kept) at about 50 Hz and at most
/// `max_frames` frames, in the arm's right-equivalent space: see [`ViewTrial`].
pub fn arm_view(
    model: &SubjectModel,
    arm: &armdyn::analyze::ArmResult,
    label: String,
    max_frames: usize,
) -> Result<ViewTrial, String> {
    let i = model
        .calibrations
        .iter()
        .position(|c| c.side == arm.side)
        .ok_or_else(|| format!("the {} arm is not calibrated", arm.side))?;
    let poses = arm
        .poses
        .as_ref()
        .ok_or_else(|| "the trial was analysed without its poses".to_string())?;
    let lengths = &model.lengths[i];
    // Drawn from IJ to about the xiphoid level.
    let thorax_len = 0.2 * model.subject.height_m;
    let n = poses.frame_count;
    let rate = poses.rate_hz;
    let step = ((rate / 50.0).round() as usize)
        .max(n.div_ceil(max_frames.max(1)))
        .max(1);
    let a = |v: Vector3<f64>| [v.x, v.y, v.z];
    let mut view = ViewTrial {
        label,
        group: 0,
        rate_hz: rate / step as f64,
        ij: Vec::new(),
        thorax_low: Vec::new(),
        gh: Vec::new(),
        ejc: Vec::new(),
        wjc: Vec::new(),
        hand_end: Vec::new(),
        ua_x: Vec::new(),
        ua_z: Vec::new(),
        force: Vec::new(),
        force_fe: Vec::new(),
    };
    let loads = &arm.loads.shoulder;
    for k in (0..n).step_by(step) {
        let th = &poses.thorax;
        let ua = &poses.upper_arm;
        let fa = &poses.forearm;
        match th {
            Some(th) => {
                view.ij.push(a(th.origin[k]));
                view.thorax_low.push(a(
                    th.origin[k] + th.rotation[k] * Vector3::new(0.0, -thorax_len, 0.0)
                ));
            }
            None => {
                view.ij.push([f64::NAN; 3]);
                view.thorax_low.push([f64::NAN; 3]);
            }
        }
        view.gh.push(a(ua.origin[k]));
        view.ejc.push(a(fa.origin[k]));
        let (h_origin, h_rot) = match &poses.hand {
            Some(h) => (h.origin[k], h.rotation[k]),
            None => (
                fa.origin[k] + fa.rotation[k] * Vector3::new(0.0, -lengths.forearm_m, 0.0),
                fa.rotation[k],
            ),
        };
        view.wjc.push(a(h_origin));
        view.hand_end
            .push(a(h_origin + h_rot * Vector3::new(0.0, -lengths.hand_m, 0.0)));
        let r = ua.rotation[k];
        view.ua_x.push(a(r.column(0).into_owned()));
        view.ua_z.push(a(r.column(2).into_owned()));
        // The physical lab force, into the right-equivalent space of the drawn poses.
        let f = loads.lab.force[k];
        let f = arm.mirror.map_or(f, |m| m.polar(&f));
        view.force.push(a(f));
        // Its flexion/extension component on the humerus (distal) axes, whatever load_axes.
        view.force_fe
            .push(armdyn::model::anatomical_components(&r, &f).fe);
    }
    Ok(view)
}

/// Writes `text` to `path` atomically, recording the file.
pub fn write_file(files: &mut Vec<PathBuf>, path: &Path, text: &[u8]) -> Result<(), StudyError> {
    armdyn::output::atomic_write(path, |w| w.write_all(text)).map_err(|source| StudyError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    files.push(path.to_path_buf());
    Ok(())
}

/// A CSV number: shortest round-trip form, empty when missing (docs/conventions.md §8).
pub(crate) fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// A CSV table being written: its header, then [`Table::row`]s (the `csv` crate quotes a field
/// that needs it: a comma, a quote or a line break in a group's or subject's name).
pub(crate) struct Table(csv::Writer<Vec<u8>>);

impl Table {
    /// A table with these column names.
    pub(crate) fn new(header: &[&str]) -> Self {
        let mut w = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(Vec::new());
        // Writing into memory cannot fail.
        let _ = w.write_record(header);
        Table(w)
    }

    /// One row.
    pub(crate) fn row<I, T>(&mut self, fields: I)
    where
        I: IntoIterator<Item = T>,
        T: AsRef<[u8]>,
    {
        let _ = self.0.write_record(fields);
    }

    /// The table's bytes.
    pub(crate) fn bytes(self) -> Vec<u8> {
        self.0.into_inner().unwrap_or_default()
    }
}

/// The tables: group curves, subject curves, peaks, peak summary; and the SPM JSON.
pub fn write_tables(r: &mut StudyResult) -> Result<(), StudyError> {
    let mut files = std::mem::take(&mut r.files);
    let dir = r.out_dir.clone();
    let mut t = Table::new(&["group", "variable", "percent", "mean", "sd", "n_subjects"]);
    for g in &r.groups {
        let n = g.subjects.len().to_string();
        for (v, var) in r.variables.iter().enumerate() {
            for i in 0..NODES {
                t.row([
                    g.name.as_str(),
                    &var.name,
                    &i.to_string(),
                    &num(g.mean[v][i]),
                    &num(g.sd[v][i]),
                    &n,
                ]);
            }
        }
    }
    write_file(&mut files, &dir.join("group_curves.csv"), &t.bytes())?;
    let mut t = Table::new(&[
        "group",
        "subject",
        "variable",
        "percent",
        "mean",
        "sd",
        "n_repetitions",
    ]);
    for subj in &r.subjects {
        let (g, n) = (
            &r.groups[subj.group].name,
            subj.repetitions.len().to_string(),
        );
        for (v, var) in r.variables.iter().enumerate() {
            for i in 0..NODES {
                t.row([
                    g.as_str(),
                    &subj.id,
                    &var.name,
                    &i.to_string(),
                    &num(subj.mean[v][i]),
                    &num(subj.sd[v][i]),
                    &n,
                ]);
            }
        }
    }
    write_file(&mut files, &dir.join("subject_curves.csv"), &t.bytes())?;
    let mut t = Table::new(&[
        "group",
        "subject",
        "trial",
        "repetition",
        "start_s",
        "end_s",
        "variable",
        "min",
        "max",
        "peak_abs",
    ]);
    for subj in &r.subjects {
        let g = &r.groups[subj.group].name;
        for rep in &subj.repetitions {
            for (v, var) in r.variables.iter().enumerate() {
                let p = rep.peaks[v];
                t.row([
                    g.as_str(),
                    &subj.id,
                    &rep.trial,
                    &rep.index.to_string(),
                    &num(rep.start_s),
                    &num(rep.end_s),
                    &var.name,
                    &num(p.min),
                    &num(p.max),
                    &num(p.peak_abs),
                ]);
            }
        }
    }
    write_file(&mut files, &dir.join("peaks.csv"), &t.bytes())?;
    let mut t = Table::new(&[
        "group",
        "variable",
        "n_subjects",
        "peak_abs_mean",
        "peak_abs_sd",
    ]);
    for g in &r.groups {
        for (v, var) in r.variables.iter().enumerate() {
            t.row([
                g.name.as_str(),
                &var.name,
                &g.subjects.len().to_string(),
                &num(g.peak_abs_mean[v]),
                &num(g.peak_abs_sd[v]),
            ]);
        }
    }
    write_file(&mut files, &dir.join("peak_summary.csv"), &t.bytes())?;
    #[derive(Serialize)]
    struct MinMeaningfulJson {
        angle_deg: f64,
        #[serde(rename = "force_N")]
        force_n: f64,
        #[serde(rename = "moment_Nm")]
        moment_nm: f64,
    }
    #[derive(Serialize)]
    struct SpmFile<'a> {
        title: &'a str,
        alpha: f64,
        two_tailed: bool,
        /// The permutation test's cluster metric.
        cluster_metric: armdyn_stats::ClusterMetric,
        /// `signed` components or their `magnitude`s.
        curves: crate::variables::Curves,
        /// The primary outcome (`None`: every variable tested at `alpha`, uncorrected).
        primary: Option<&'a str>,
        /// How secondary variables are corrected.
        multiplicity: &'static str,
        /// The minimal meaningful differences.
        min_meaningful: MinMeaningfulJson,
        /// `None` for a descriptive study (`no_test` says why).
        contrast: Option<String>,
        no_test: Option<&'a str>,
        nodes: usize,
        tests: &'a [SpmResult],
        warnings: &'a [String],
    }
    let json = serde_json::to_string_pretty(&SpmFile {
        title: &r.title,
        alpha: r.alpha,
        two_tailed: true,
        cluster_metric: r.cluster_metric,
        curves: r.curves,
        primary: r.primary.as_deref(),
        multiplicity: if r.primary.is_some() {
            "holm over the secondary variables, per test"
        } else {
            "none: no primary outcome named, every variable tested at alpha"
        },
        min_meaningful: MinMeaningfulJson {
            angle_deg: r.min_meaningful.angle_deg,
            force_n: r.min_meaningful.force_n,
            moment_nm: r.min_meaningful.moment_nm,
        },
        contrast: (r.groups.len() == 2 && r.no_test.is_none())
            .then(|| format!("{} minus {}", r.groups[1].name, r.groups[0].name)),
        no_test: r.no_test.as_deref(),
        nodes: NODES,
        tests: &r.spm,
        warnings: &r.warnings,
    })
    .map_err(|e| StudyError::Io {
        path: dir.join("spm.json"),
        source: std::io::Error::other(e),
    })?;
    write_file(&mut files, &dir.join("spm.json"), json.as_bytes())?;
    crate::uncertainty::write_tables(r, &mut files)?;
    r.files = files;
    Ok(())
}

#[cfg(test)]
mod tests {

    /// The same note for eight subjects, differing only in their numbers, is one line with
    /// the count and the subjects; a message for one trial keeps its own line; a different
    /// message is not merged into it.
    #[test]
    fn warnings_of_one_kind_are_merged_with_a_count() {
        let note = |kg: u32, m: f64| {
            format!(
                "de-leva: the subject ({kg} kg, {m} m) is shorter than 1.50 m and lighter than 40 kg"
            )
        };
        let mut items: Vec<(String, String)> = (0..8)
            .map(|i| (format!("S{i}"), note(25 + i, 1.2 + 0.01 * f64::from(i))))
            .collect();
        items.insert(
            3,
            (
                "S1 flexion1".into(),
                "marker RUA2 is missing — frames 4–7".into(),
            ),
        );
        items.push((
            "S9".into(),
            "de-leva: the table is applied unchanged".into(),
        ));
        let w = merge_warnings(items);
        assert_eq!(w.len(), 3, "{w:?}");
        assert_eq!(
            w[0],
            "de-leva: the subject (… kg, … m) is shorter than 1.50 m and lighter than 40 kg \
             (8 subjects or trials: S0, S1, S2, S3, S4, S5, S6, S7)"
        );
        assert_eq!(w[1], "S1 flexion1: marker RUA2 is missing — frames 4–7");
        assert_eq!(w[2], "S9: de-leva: the table is applied unchanged");
        // Identical messages keep their numbers.
        let w = merge_warnings(vec![("a".into(), "x 1".into()), ("b".into(), "x 1".into())]);
        assert_eq!(w, vec!["x 1 (2 subjects or trials: a, b)".to_string()]);
    }

    use super::*;

    /// A name with a comma, a quote or a line break is quoted, as RFC 4180 says; the rest, and
    /// empty cells (missing values), are written as they are.
    #[test]
    fn tables_quote_the_fields_that_need_it() {
        let mut t = Table::new(&["group", "value"]);
        t.row(["a,\"b\"", "1.5"]);
        t.row(["two\nlines", ""]);
        t.row(["plain", &num(f64::NAN)]);
        assert_eq!(
            String::from_utf8(t.bytes()).unwrap(),
            "group,value\n\"a,\"\"b\"\"\",1.5\n\"two\nlines\",\nplain,\n"
        );
    }
    use armdyn::analyze::{StaticTrial, analyze_data, calibrate_subject};
    use armdyn::subject::LoadAxes;

    /// The 3-D view's force arrow is the lab force: the same whatever `load_axes` says (it
    /// used to be drawn from the anatomical components, which change with the axes). Left arm,
    /// so the arrow is also reflected into the drawn (right-equivalent) space.
    #[test]
    fn the_view_force_does_not_depend_on_load_axes() {
        let cfg: armdyn::synth::SynthConfig = toml::from_str(
            "duration_s = 1.0\nside = \"l\"\n[elbow]\nfe = { kind = \"sine\", offset_deg = 45, amplitude_deg = 30, period_s = 1 }",
        )
        .unwrap();
        let lab = armdyn::synth::virtual_lab(&cfg, Path::new("<test>")).unwrap();
        let views: Vec<ViewTrial> = [LoadAxes::Distal, LoadAxes::Jcs]
            .into_iter()
            .map(|axes| {
                let mut subject = lab.subject.clone();
                subject.processing.load_axes = axes;
                let model = calibrate_subject(
                    &subject,
                    Path::new("s.toml"),
                    &StaticTrial::data(&lab.static_markers),
                )
                .unwrap();
                let r = analyze_data(
                    &model,
                    &lab.dynamic_markers,
                    &lab.analogs,
                    &TrialOptions {
                        keep_poses: true,
                        ..Default::default()
                    },
                )
                .unwrap();
                let p = Prepared {
                    group: 0,
                    key: "groups[0].subjects[0]".into(),
                    subject: subject.clone(),
                    subject_path: "s.toml".into(),
                    static_trial: Some("static.c3d".into()),
                    trials: vec!["dynamic.c3d".into()],
                    crops: vec![None],
                    side: Side::Left,
                };
                view_trial(&p, &model, &r.arms[0], "dynamic").unwrap()
            })
            .collect();
        assert!(views[0].force.len() > 10);
        assert_eq!(views[0].force, views[1].force);
        assert_eq!(views[0].force_fe, views[1].force_fe);
        // The arrow is the physical lab force reflected into the drawn space: its magnitude
        // is the lab force's.
        let model = calibrate_subject(
            &lab.subject,
            Path::new("s.toml"),
            &StaticTrial::data(&lab.static_markers),
        )
        .unwrap();
        let r = analyze_data(
            &model,
            &lab.dynamic_markers,
            &lab.analogs,
            &TrialOptions::default(),
        )
        .unwrap();
        let f = r.arms[0].loads.shoulder.lab.force[0];
        let a = Vector3::from(views[0].force[0]);
        assert!((a.norm() - f.norm()).abs() < 1e-9 * f.norm().max(1.0));
    }

    /// A subject's two arms in one study are legitimate, with a warning that names both
    /// entries; the same arm twice is an error (issue 11).
    #[test]
    fn a_subjects_two_arms_warn_and_one_arm_twice_is_an_error() {
        let study: StudyFile = toml::from_str(
            "[[groups]]\nname = \"healthy\"\nsubjects = []\n[[groups]]\nname = \"affected\"\nsubjects = []\n",
        )
        .unwrap();
        let entry = |group: usize, s: usize, side: Side| Prepared {
            group,
            key: format!("groups[{group}].subjects[{s}]"),
            subject: SubjectFile {
                id: "C07".into(),
                ..SubjectFile::default_child()
            },
            subject_path: "C07/subject.toml".into(),
            static_trial: Some("C07/static.c3d".into()),
            trials: vec!["C07/t.c3d".into()],
            crops: vec![None],
            side,
        };
        let path = Path::new("study.toml");
        let w = check_cohort(
            &[entry(0, 0, Side::Right), entry(1, 0, Side::Left)],
            &study,
            path,
        )
        .unwrap();
        assert_eq!(w.len(), 1);
        assert!(
            w[0].contains("'C07' is in both groups")
                && w[0].contains("groups[0].subjects[0]")
                && w[0].contains("groups[1].subjects[0]")
                && w[0].contains("paired test"),
            "{}",
            w[0]
        );
        let w = check_cohort(
            &[entry(0, 0, Side::Right), entry(0, 1, Side::Left)],
            &study,
            path,
        )
        .unwrap();
        assert!(
            w[0].contains("with both arms") && w[0].contains("overstates"),
            "{}",
            w[0]
        );
        let e = check_cohort(
            &[entry(0, 0, Side::Right), entry(1, 0, Side::Right)],
            &study,
            path,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("study.toml") && e.contains("'C07' (right arm) is in both groups"),
            "{e}"
        );
        assert!(
            check_cohort(&[entry(0, 0, Side::Right)], &study, path)
                .unwrap()
                .is_empty()
        );
    }
}

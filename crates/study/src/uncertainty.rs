//! The study's Monte Carlo draws (`uncertainty = N` in the study file,
//! [`crate::config::StudyUncertainty`]): how robust the group comparison is to the inputs.
//!
//! Each draw re-analyses every trial with that draw's inputs ([`armdyn::analyze::uncertainty`]
//! draws them as `analyze --uncertainty` does), cuts the trial's repetitions where the nominal
//! analysis found them, time-normalises, averages per subject and per group, and repeats the
//! two-sample SPM{t} of every compared load variable, random field theory and the permutation
//! test, as the nominal study does. Only each draw's significant clusters (and, over the draws
//! of all sources together, the tails of the group means for the bands) are kept: memory grows
//! with the draws by a few hundred bytes each, not with the curves.
//!
//! **What a draw shares.** An investigator applies one BSP table and one cutoff to the whole
//! cohort, so a draw draws the table and the cutoff once for the cohort (the cutoff as a
//! fraction of each subject's own range, `lowpass_hz ± cutoff_half_width_hz`); each subject's
//! joint centres are displaced once, for all its trials (they come from its one static
//! trial), with its subject file's SDs; the marker noise is drawn per trial.
//!
//! **Survival.** A cluster significant in the nominal study survives a draw when the same test
//! of the draw finds a significant cluster of the same sign that overlaps it. Counted over the
//! draws of all the sources together, over those draws split by the table they drew, and over
//! the draws of each source alone (the BSP alone is every table once, so "by BSP" is exact).
//!
//! **Reproducible.** Draw `d` of a set takes its deviates from ChaCha8 streams keyed by the
//! seed, the set, the subject or trial, and `d` ([`armdyn::analyze::uncertainty::DrawKey`]);
//! draws run in parallel and are merged in draw order, so a seed gives the same files on any
//! number of threads.

use crate::StudyError;
use crate::config::StudyUncertainty;
use crate::headline::Test;
use crate::study::{NODES, Prepared};
use crate::variables::Variable;
use armdyn::analyze::uncertainty::{
    BAND, Deviates, DrawInputs, DrawKey, Source, TailQuantiles, TrialDraws, UncertaintyConfig,
};
use armdyn::analyze::{AnalogChannels, SubjectModel, TrialOptions};
use armdyn::kinematics::markers::MarkerData;
use armdyn_bsp::Table;
use armdyn_stats::{mean_sd, time_normalise, ttest2};
use rayon::prelude::*;
use serde::Serialize;
use std::path::PathBuf;

/// The variables whose comparison is repeated per draw: the tested load variables, signed
/// or magnitudes as the study compares them (the sources are inputs of the loads; the
/// angles' comparison is not redrawn). Each draw's curves are those of the nominal study:
/// signed loads are drawn signed, so that the bands are of the curves the study plots (a
/// band of |M| drawn around a mean near zero lies above the mean's own magnitude).
pub fn mc_variables(curves: crate::variables::Curves) -> [&'static str; 6] {
    let s = curves.spm_variables();
    [s[3], s[4], s[5], s[6], s[7], s[8]]
}

/// The number of redrawn variables.
pub const MC_VARIABLE_COUNT: usize = 6;

/// What a set of draws varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DrawSet {
    /// Every source of the study file together.
    All,
    /// One source alone.
    Alone(Source),
}

impl DrawSet {
    /// Its name in the tables: `all` or the source's.
    pub fn name(self) -> &'static str {
        match self {
            DrawSet::All => "all",
            DrawSet::Alone(s) => s.name(),
        }
    }

    fn stream(self) -> u64 {
        match self {
            DrawSet::All => 0,
            DrawSet::Alone(s) => 1 + Source::ALL.iter().position(|x| *x == s).unwrap_or(0) as u64,
        }
    }

    fn varies(self, s: Source, listed: &[Source]) -> bool {
        listed.contains(&s)
            && match self {
                DrawSet::All => true,
                DrawSet::Alone(x) => x == s,
            }
    }
}

/// A significant cluster of one draw's test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DrawCluster {
    /// Start, % of the movement.
    pub start: f64,
    /// End, %.
    pub end: f64,
    /// +1: the second group above the first.
    pub sign: i8,
    /// The cluster p.
    pub p: f64,
}

impl DrawCluster {
    fn of(c: &armdyn_stats::Cluster) -> Self {
        DrawCluster {
            start: c.start,
            end: c.end,
            sign: c.sign,
            p: c.p,
        }
    }

    /// Whether it is the same finding as `c`: the same sign, overlapping.
    pub fn matches(&self, c: &DrawCluster) -> bool {
        self.sign == c.sign && self.start <= c.end && c.start <= self.end
    }
}

/// The significant clusters of both tests of one variable in one draw (`None`: the test
/// could not be computed).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DrawTests {
    /// Random field theory.
    pub rft: Option<Vec<DrawCluster>>,
    /// The permutation test.
    pub permutation: Option<Vec<DrawCluster>>,
}

impl DrawTests {
    /// The clusters of `test`.
    pub fn of(&self, test: Test) -> Option<&[DrawCluster]> {
        match test {
            Test::Rft => self.rft.as_deref(),
            Test::Permutation => self.permutation.as_deref(),
        }
    }
}

/// One draw's outcome: what it drew and, per [`mc_variables`], both tests' clusters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DrawOutcome {
    /// The set.
    pub set: DrawSet,
    /// Its index in the set.
    pub draw: usize,
    /// The table the cohort drew (`None`: the subjects' own).
    pub table: Option<Table>,
    /// Per variable.
    pub tests: Vec<DrawTests>,
}

/// How many of some draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Count {
    /// Draws where it holds.
    pub of: usize,
    /// Draws.
    pub draws: usize,
}

impl Count {
    fn tally<'a>(
        draws: impl Iterator<Item = &'a DrawOutcome>,
        hit: impl Fn(&DrawOutcome) -> bool,
    ) -> Self {
        let (mut of, mut n) = (0, 0);
        for d in draws {
            n += 1;
            of += usize::from(hit(d));
        }
        Count { of, draws: n }
    }

    /// `962 of 1 000`.
    pub fn text(&self) -> String {
        format!("{} of {}", self.of, self.draws)
    }
}

/// How often one significant cluster of the nominal study survives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Survival {
    /// The test.
    pub test: Test,
    /// The nominal cluster.
    pub cluster: DrawCluster,
    /// Over the draws of all sources together.
    pub all: Option<Count>,
    /// Those draws by the table they drew.
    pub by_table: Vec<(String, Count)>,
    /// Over the draws of each source alone (the BSP: each table once).
    pub alone: Vec<(String, Count)>,
    /// The BSP alone: per table, whether it survives.
    pub tables: Vec<(String, bool)>,
    /// Over the draws of all sources where it survives, where the draws' clusters that match
    /// it lie.
    pub extent: Option<Extent>,
}

/// Where a surviving cluster lies over the draws, %: per draw, from the first start to the
/// last end of the draw's clusters that match it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Extent {
    /// Smallest and largest start.
    pub start: [f64; 2],
    /// Smallest and largest end.
    pub end: [f64; 2],
    /// Draws where more than one cluster matches it (it splits).
    pub split: usize,
}

impl Extent {
    /// `starts 11–15 %, ends 84–88 % (split in 3 draws)`.
    pub fn text(&self) -> String {
        format!(
            "starts {}, ends {}{}",
            crate::headline::pct_range(self.start[0], self.start[1]),
            crate::headline::pct_range(self.end[0], self.end[1]),
            if self.split > 0 {
                format!(
                    " (split into separate clusters in {} draw{})",
                    self.split,
                    if self.split == 1 { "" } else { "s" }
                )
            } else {
                String::new()
            }
        )
    }
}

/// The draws of one variable.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariableDraws {
    /// The variable.
    pub variable: String,
    /// Its label.
    pub label: String,
    /// Per test, the draws of all sources with any significant cluster.
    pub any_significant: Vec<(Test, Count)>,
    /// Per test, the BSP tables alone with which it finds any significant cluster.
    pub any_by_table: Vec<(Test, Vec<(String, bool)>)>,
    /// Per nominal significant cluster, its survival.
    pub clusters: Vec<Survival>,
}

/// One group's band of one variable: the mean and the 2.5 / 97.5 % points over the draws of
/// all sources of the group's mean curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupBand {
    /// The group's index.
    pub group: usize,
    /// The variable.
    pub variable: String,
    /// Mean per node.
    pub mean: Vec<f64>,
    /// The lower edge per node: 2.5 % of the draws, or their minimum below
    /// [`QUANTILE_DRAWS`] draws ([`StudyDraws::band`] names which).
    pub lo: Vec<f64>,
    /// The upper edge per node: 97.5 %, or the maximum.
    pub hi: Vec<f64>,
}

/// The fewest draws whose band is given as the 2.5–97.5 % points: with fewer, the 2.5 % point
/// of the draws rests on one or two of them, so the band is their minimum to maximum (and is
/// labelled so).
pub const QUANTILE_DRAWS: usize = 100;

/// The quantiles a band of `draws` draws spans: [`BAND`], or 0–1 (min–max) below
/// [`QUANTILE_DRAWS`].
pub fn band_quantiles(draws: usize) -> (f64, f64) {
    if draws >= QUANTILE_DRAWS {
        BAND
    } else {
        (0.0, 1.0)
    }
}

/// What a band of `draws` draws spans, in words: `2.5–97.5 %` or `min–max`.
pub fn band_name(draws: usize) -> &'static str {
    if draws >= QUANTILE_DRAWS {
        "2.5–97.5 %"
    } else {
        "min–max"
    }
}

/// What the draws found.
#[derive(Debug, Clone, Serialize)]
pub struct StudyDraws {
    /// What the draws compare: signed loads or their magnitudes, as the nominal study.
    pub curves: crate::variables::Curves,
    /// What the bands span: `2.5–97.5 %` of the draws, or `min–max` below
    /// [`QUANTILE_DRAWS`] draws.
    pub band: &'static str,
    /// Draws of all sources together.
    pub draws: usize,
    /// The seed.
    pub seed: u64,
    /// The sources the study file lists.
    pub sources: Vec<Source>,
    /// The tables drawn from.
    pub bsp_tables: Vec<String>,
    /// Draws per source alone (the BSP alone: one per table).
    pub source_draws: usize,
    /// Per compared load variable.
    pub variables: Vec<VariableDraws>,
    /// The bands of the group means (empty without draws of all sources).
    #[serde(skip)]
    pub bands: Vec<GroupBand>,
    /// Every draw's outcome, in order.
    #[serde(skip)]
    pub outcomes: Vec<DrawOutcome>,
    /// What could not be drawn as asked.
    pub warnings: Vec<String>,
}

impl StudyDraws {
    /// The draws of `variable`.
    pub fn of(&self, variable: &str) -> Option<&VariableDraws> {
        self.variables.iter().find(|v| v.variable == variable)
    }

    /// A group's band of a variable.
    pub fn band(&self, group: usize, variable: &str) -> Option<&GroupBand> {
        self.bands
            .iter()
            .find(|b| b.group == group && b.variable == variable)
    }

    /// What was drawn, in words: `200 draws of the BSP table (de-leva, …), the joint
    /// centres, the marker noise and the cutoff, random seed 1`.
    pub fn method(&self) -> String {
        let names: Vec<String> = self
            .sources
            .iter()
            .map(|s| match s {
                Source::Bsp => format!("the BSP table ({})", self.bsp_tables.join(", ")),
                Source::JointCentres => "the joint centres".into(),
                Source::MarkerNoise => "the marker noise".into(),
                Source::Cutoff => "the cutoff".into(),
            })
            .collect();
        let list = match names.as_slice() {
            [] => String::new(),
            [one] => one.clone(),
            [init @ .., last] => format!("{} and {last}", init.join(", ")),
        };
        format!("{} draws of {list}, random seed {}", self.draws, self.seed)
    }
}

/// A survival in words: `random field theory's 13–86 % cluster is significant in 962 of 1 000
/// draws of all sources (by the table drawn: …); with each of the 3 BSP tables alone; …`.
pub fn survival_text(s: &Survival) -> String {
    let c = &s.cluster;
    let who = match s.test {
        Test::Rft => "random field theory's",
        Test::Permutation => "the permutation test's",
    };
    let mut parts = vec![format!(
        "{who} {} cluster is significant in {}",
        crate::headline::pct_range(c.start, c.end),
        s.all
            .map_or("no draw of all sources (none asked)".into(), |a| {
                let by: Vec<String> = s
                    .by_table
                    .iter()
                    .map(|(n, k)| format!("{n} {}", k.text()))
                    .collect();
                format!(
                    "{} draws of all sources{}",
                    a.text(),
                    if by.len() > 1 {
                        format!(" (by the table drawn: {})", by.join(", "))
                    } else {
                        String::new()
                    }
                )
            })
    )];
    if !s.tables.is_empty() {
        parts.push(format!("with {} alone", tables_text(&s.tables)));
    }
    let alone: Vec<String> = s
        .alone
        .iter()
        .filter(|(n, _)| n != Source::Bsp.name())
        .map(|(n, k)| format!("{n} alone {}", k.text()))
        .collect();
    if !alone.is_empty() {
        parts.push(alone.join(", "));
    }
    parts.join("; ")
}

/// One trial ready for draws.
struct TrialCtx<'a> {
    subject: usize,
    draws: TrialDraws<'a>,
    /// The repetitions' frames (first, last) as the nominal analysis cut them.
    repetitions: Vec<(usize, usize)>,
}

/// A trial's data, read once and borrowed by its [`TrialDraws`].
pub(crate) struct TrialData {
    pub(crate) subject: usize,
    pub(crate) file: PathBuf,
    pub(crate) options: TrialOptions,
    pub(crate) repetitions: Vec<(usize, usize)>,
    pub(crate) markers: MarkerData,
    pub(crate) analogs: AnalogChannels,
}

/// Column of a load variable in an arm's 36 load values ([`armdyn::output::load_columns`]).
fn column(v: &Variable) -> Option<usize> {
    use crate::variables::Quantity;
    use armdyn::model::Joint;
    let j = match v.joint {
        Joint::Shoulder => 0,
        Joint::Elbow => 1,
        Joint::Wrist => 2,
        Joint::Sternoclavicular => return None,
    };
    let q = match v.quantity {
        Quantity::Force => 0,
        Quantity::Moment => 6,
        Quantity::Angle => return None,
    };
    let c = armdyn::output::LOAD_COMPONENTS
        .iter()
        .position(|c| *c == v.component)?;
    Some(12 * j + q + c)
}

/// The cohort's draws: every trial of every subject.
struct Cohort<'a> {
    trials: Vec<TrialCtx<'a>>,
    /// Per subject: group, index of the compared arm among its calibrations, arms, the
    /// joint-centre SDs (mm).
    subjects: Vec<(usize, usize, usize, [f64; 3])>,
    groups: usize,
    /// Per MC variable, its column and whether it is a magnitude.
    columns: Vec<(usize, bool)>,
    alpha: f64,
    max_permutations: usize,
    metric: armdyn_stats::ClusterMetric,
    spec: &'a StudyUncertainty,
    /// Where the permutation tests report their relabellings.
    relabelings: &'a (dyn Fn(u64, u64) + Sync),
}

impl Cohort<'_> {
    /// One draw: its group means (`[g · vars · NODES + v · NODES + i]`) and outcome.
    fn draw(&self, set: DrawSet, d: usize) -> Result<(Vec<f64>, DrawOutcome), StudyError> {
        let spec = self.spec;
        let key = |sub: u64| DrawKey {
            seed: spec.seed,
            stream: (set.stream() << 40) | sub,
            draw: d as u64,
        };
        let varies = |s| set.varies(s, &spec.sources);
        let mut cohort = Deviates::new(key(0));
        let table = match set {
            DrawSet::Alone(Source::Bsp) => Some(spec.bsp_tables[d % spec.bsp_tables.len()]),
            _ if varies(Source::Bsp) => Some(spec.bsp_tables[cohort.index(spec.bsp_tables.len())]),
            _ => None,
        };
        let cutoff_fraction = varies(Source::Cutoff).then(|| cohort.uniform());
        let moves: Vec<Vec<_>> = self
            .subjects
            .iter()
            .enumerate()
            .map(|(i, &(_, _, arms, sd))| {
                if varies(Source::JointCentres) {
                    Deviates::new(key(1 + i as u64)).centre_moves(arms, sd)
                } else {
                    Vec::new()
                }
            })
            .collect();
        let vars = self.columns.len();
        // Per subject, per variable, its repetitions' curves.
        let mut reps: Vec<Vec<Vec<Vec<f64>>>> = vec![vec![Vec::new(); vars]; self.subjects.len()];
        for (t, trial) in self.trials.iter().enumerate() {
            let (_, arm, arms, _) = self.subjects[trial.subject];
            let inputs = DrawInputs {
                table,
                centre_moves: moves[trial.subject].clone(),
                cutoff_fraction,
            };
            let noise = varies(Source::MarkerNoise).then(|| key((1 << 32) | t as u64));
            let loads =
                trial
                    .draws
                    .loads(&inputs, noise)
                    .map_err(|source| StudyError::Analyze {
                        subject: format!("Monte Carlo draw {d} ({})", set.name()),
                        source,
                    })?;
            let width = 36 * arms;
            for (v, &(c, abs)) in self.columns.iter().enumerate() {
                let value = |x: f64| if abs { x.abs() } else { x };
                let series: Vec<f64> = (0..trial.draws.frames())
                    .map(|k| value(loads[k * width + 36 * arm + c]))
                    .collect();
                for &(a, b) in &trial.repetitions {
                    reps[trial.subject][v].push(time_normalise(&series[a..=b], NODES));
                }
            }
        }
        let mut means = vec![f64::NAN; self.groups * vars * NODES];
        let mut tests = Vec::with_capacity(vars);
        for v in 0..vars {
            let mut per_group: Vec<Vec<Vec<f64>>> = vec![Vec::new(); self.groups];
            for (subject, &(g, ..)) in reps.iter().zip(&self.subjects) {
                per_group[g].push(mean_sd(&subject[v]).0);
            }
            for (g, curves) in per_group.iter().enumerate() {
                let m = mean_sd(curves).0;
                let at = g * vars * NODES + v * NODES;
                for (i, x) in m.iter().take(NODES).enumerate() {
                    means[at + i] = *x;
                }
            }
            tests.push(
                if self.groups == 2 && per_group.iter().all(|g| g.len() >= 2) {
                    compare_with(
                        &per_group[1],
                        &per_group[0],
                        self.alpha,
                        self.max_permutations,
                        self.metric,
                        self.relabelings,
                    )
                } else {
                    DrawTests {
                        rft: None,
                        permutation: None,
                    }
                },
            );
        }
        Ok((
            means,
            DrawOutcome {
                set,
                draw: d,
                table,
                tests,
            },
        ))
    }
}

/// The study's two-tailed permutation test (the study's cluster metric, seed 1), its
/// relabelling evaluations reported to `relabelings` (see [`crate::study::Progress`]).
pub(crate) fn permutation_test(
    tt: &armdyn_stats::TTest2,
    alpha: f64,
    max_permutations: usize,
    metric: armdyn_stats::ClusterMetric,
    relabelings: &(dyn Fn(u64, u64) + Sync),
) -> Result<armdyn_stats::PermutationSpmT, armdyn_stats::StatsError> {
    let work = tt.permutation_work(true, max_permutations);
    relabelings(work, 0);
    let r = tt.inference_permutation_progress(alpha, true, max_permutations, 1, metric, &|k| {
        relabelings(0, k)
    });
    if r.is_err() {
        // Refused before it started: its work is done.
        relabelings(0, work);
    }
    r
}

/// Both tests of `a − b` as the study runs them (the default cluster metric, the integral),
/// reduced to their significant clusters.
pub fn compare(a: &[Vec<f64>], b: &[Vec<f64>], alpha: f64, max_permutations: usize) -> DrawTests {
    compare_with(
        a,
        b,
        alpha,
        max_permutations,
        armdyn_stats::ClusterMetric::default(),
        &|_, _| {},
    )
}

/// As [`compare`], reporting the permutation test's relabellings to `relabelings`.
pub(crate) fn compare_with(
    a: &[Vec<f64>],
    b: &[Vec<f64>],
    alpha: f64,
    max_permutations: usize,
    metric: armdyn_stats::ClusterMetric,
    relabelings: &(dyn Fn(u64, u64) + Sync),
) -> DrawTests {
    let sig = |cs: &[armdyn_stats::Cluster], alpha: f64| {
        cs.iter()
            .filter(|c| c.p < alpha)
            .map(DrawCluster::of)
            .collect()
    };
    match ttest2(a, b) {
        Ok(tt) => DrawTests {
            rft: tt
                .inference_rft(alpha, true)
                .ok()
                .map(|s| sig(&s.clusters, s.alpha)),
            permutation: permutation_test(&tt, alpha, max_permutations, metric, relabelings)
                .ok()
                .map(|s| sig(&s.clusters, s.alpha)),
        },
        Err(_) => DrawTests {
            rft: None,
            permutation: None,
        },
    }
}

/// Draws per parallel chunk.
const CHUNK: usize = 8;

/// Every draw of the study: `trials` read once, the nominal results to compare against.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run(
    spec: &StudyUncertainty,
    study: &crate::config::StudyFile,
    prepared: &[Prepared],
    models: &[SubjectModel],
    trials: &[TrialData],
    variables: &[Variable],
    nominal: &[crate::study::SpmResult],
    relabelings: &(dyn Fn(u64, u64) + Sync),
) -> Result<StudyDraws, StudyError> {
    let mut warnings = Vec::new();
    let cfgs: Vec<UncertaintyConfig> = models
        .iter()
        .map(|m| m.subject.uncertainty.clone().unwrap_or_default())
        .collect();
    let mut ctx = Vec::with_capacity(trials.len());
    for t in trials {
        let draws = TrialDraws::new(
            &models[t.subject],
            &t.markers,
            &t.analogs,
            &t.options,
            &cfgs[t.subject],
        )
        .map_err(|source| StudyError::Analyze {
            subject: prepared[t.subject].subject.id.clone(),
            source,
        })?;
        let can = draws.sources(&cfgs[t.subject]);
        for s in &spec.sources {
            if *s != Source::Bsp && !can.contains(s) {
                let why = match s {
                    Source::JointCentres => {
                        "its subject file's joint-centre SDs are 0, or the calibration lacks EL, EM, RS or US"
                    }
                    Source::MarkerNoise => {
                        "its subject file turns marker_noise off, or no segment has a measured residual"
                    }
                    _ => "it is not filtered, or its subject file's cutoff_half_width_hz is 0",
                };
                warnings.push(format!(
                    "{}: the {} cannot be drawn for this trial ({why}), so its draws leave it nominal",
                    t.file.display(),
                    s.name()
                ));
            }
        }
        ctx.push(TrialCtx {
            subject: t.subject,
            draws,
            repetitions: t.repetitions.clone(),
        });
    }
    let names = mc_variables(study.curves);
    let columns: Vec<(usize, bool)> = names
        .iter()
        .map(|n| {
            let v = variables
                .iter()
                .find(|v| v.name == *n)
                .expect("built-in load variable");
            (column(v).expect("a load variable"), v.abs)
        })
        .collect();
    let cohort = Cohort {
        trials: ctx,
        subjects: prepared
            .iter()
            .zip(models)
            .zip(&cfgs)
            .map(|((p, m), c)| {
                let arm = m
                    .calibrations
                    .iter()
                    .position(|cal| cal.side == p.side)
                    .unwrap_or(0);
                (
                    p.group,
                    arm,
                    m.calibrations.len(),
                    [c.gh_sd_mm, c.ejc_sd_mm, c.wjc_sd_mm],
                )
            })
            .collect(),
        groups: study.groups.len(),
        columns,
        alpha: study.alpha,
        max_permutations: study.max_permutations,
        metric: study.cluster_metric,
        spec,
        relabelings,
    };
    // The sets: all sources together, then each source alone.
    let mut sets: Vec<(DrawSet, usize)> = vec![(DrawSet::All, spec.draws)];
    for &s in &spec.sources {
        let n = if s == Source::Bsp {
            spec.bsp_tables.len()
        } else {
            spec.per_source()
        };
        sets.push((DrawSet::Alone(s), n));
    }
    let vars = names.len();
    let cells = cohort.groups * vars * NODES;
    let mut tails: Vec<TailQuantiles> = (0..cells)
        .map(|_| TailQuantiles::new(spec.draws, BAND.0))
        .collect();
    let mut outcomes = Vec::new();
    for &(set, n) in &sets {
        let mut start = 0;
        while start < n {
            let end = (start + CHUNK).min(n);
            let chunk: Vec<(Vec<f64>, DrawOutcome)> = (start..end)
                .into_par_iter()
                .map(|d| cohort.draw(set, d))
                .collect::<Result<_, _>>()?;
            for (means, outcome) in chunk {
                if set == DrawSet::All {
                    for (t, m) in tails.iter_mut().zip(&means) {
                        t.push(*m);
                    }
                }
                outcomes.push(outcome);
            }
            start = end;
        }
    }
    let mut bands = Vec::new();
    if spec.draws > 0 {
        for g in 0..cohort.groups {
            for (v, name) in names.iter().enumerate() {
                let cell = |i: usize| &tails[g * vars * NODES + v * NODES + i];
                let (lo, hi) = band_quantiles(spec.draws);
                bands.push(GroupBand {
                    group: g,
                    variable: name.to_string(),
                    mean: (0..NODES).map(|i| cell(i).mean()).collect(),
                    lo: (0..NODES).map(|i| cell(i).quantile(lo)).collect(),
                    hi: (0..NODES).map(|i| cell(i).quantile(hi)).collect(),
                });
            }
        }
    }
    let variables_out = names
        .iter()
        .enumerate()
        .map(|(v, name)| {
            let nominal = nominal.iter().find(|s| s.variable == *name);
            summarise(v, name, nominal, &outcomes, spec)
        })
        .collect();
    if cohort.groups == 2 {
        warnings.extend(untested_draws(&names, &outcomes));
    }
    Ok(StudyDraws {
        curves: study.curves,
        band: band_name(spec.draws),
        draws: spec.draws,
        seed: spec.seed,
        sources: spec.sources.clone(),
        bsp_tables: spec
            .bsp_tables
            .iter()
            .map(|t| t.name().to_string())
            .collect(),
        source_draws: spec.per_source(),
        variables: variables_out,
        bands,
        outcomes,
        warnings,
    })
}

/// Per variable and test, the draws whose test could not be computed (a drawn input left a
/// subject's curve without a value somewhere): the counts leave them out, which this says.
pub fn untested_draws(names: &[&str], outcomes: &[DrawOutcome]) -> Vec<String> {
    let mut out = Vec::new();
    for (v, name) in names.iter().enumerate() {
        for test in [Test::Rft, Test::Permutation] {
            let failed: Vec<String> = outcomes
                .iter()
                .filter(|o| o.tests.get(v).is_some_and(|t| t.of(test).is_none()))
                .map(|o| format!("{} {}", o.set.name(), o.draw))
                .collect();
            if !failed.is_empty() {
                out.push(format!(
                    "{name}: {} could not be computed in {} of the {} Monte Carlo draws ({}{}): the drawn inputs left a subject's curve without a value; the survival counts are over the other draws",
                    test.name(),
                    failed.len(),
                    outcomes.len(),
                    failed.iter().take(5).cloned().collect::<Vec<_>>().join(", "),
                    if failed.len() > 5 { ", …" } else { "" }
                ));
            }
        }
    }
    out
}

/// The survival counts of variable `v` (index in [`mc_variables`]).
pub fn summarise(
    v: usize,
    name: &str,
    nominal: Option<&crate::study::SpmResult>,
    outcomes: &[DrawOutcome],
    spec: &StudyUncertainty,
) -> VariableDraws {
    // The draws of a set where `test` could be computed (a draw whose test failed, or a
    // descriptive study, is not counted either way).
    let of_set = |set: DrawSet, test: Test| {
        outcomes
            .iter()
            .filter(move |o| o.set == set && o.tests[v].of(test).is_some())
    };
    let any_significant = [Test::Rft, Test::Permutation]
        .into_iter()
        .filter(|_| spec.draws > 0)
        .map(|test| {
            (
                test,
                Count::tally(of_set(DrawSet::All, test), |o| {
                    o.tests[v].of(test).is_some_and(|c| !c.is_empty())
                }),
            )
        })
        .collect();
    let any_by_table = [Test::Rft, Test::Permutation]
        .into_iter()
        .map(|test| {
            (
                test,
                of_set(DrawSet::Alone(Source::Bsp), test)
                    .filter_map(|o| {
                        let any = o.tests[v].of(test).is_some_and(|c| !c.is_empty());
                        Some((o.table?.name().to_string(), any))
                    })
                    .collect(),
            )
        })
        .collect();
    let mut clusters = Vec::new();
    if let Some(s) = nominal {
        for (test, cs) in [
            (Test::Rft, s.significant()),
            (Test::Permutation, s.significant_permutation()),
        ] {
            for c in cs {
                let c = DrawCluster::of(c);
                let hit = |o: &DrawOutcome| {
                    o.tests[v]
                        .of(test)
                        .is_some_and(|d| d.iter().any(|x| x.matches(&c)))
                };
                let by_table = if spec.sources.contains(&Source::Bsp) && spec.draws > 0 {
                    spec.bsp_tables
                        .iter()
                        .map(|t| {
                            (
                                t.name().to_string(),
                                Count::tally(
                                    of_set(DrawSet::All, test).filter(|o| o.table == Some(*t)),
                                    hit,
                                ),
                            )
                        })
                        .collect()
                } else {
                    Vec::new()
                };
                let alone = spec
                    .sources
                    .iter()
                    .map(|&src| {
                        (
                            src.name().to_string(),
                            Count::tally(of_set(DrawSet::Alone(src), test), hit),
                        )
                    })
                    .filter(|(_, k)| k.draws > 0)
                    .collect();
                let tables = of_set(DrawSet::Alone(Source::Bsp), test)
                    .filter_map(|o| Some((o.table?.name().to_string(), hit(o))))
                    .collect();
                let mut extent: Option<Extent> = None;
                for o in of_set(DrawSet::All, test) {
                    let Some(d) = o.tests[v].of(test) else {
                        continue;
                    };
                    let m: Vec<&DrawCluster> = d.iter().filter(|x| x.matches(&c)).collect();
                    if m.is_empty() {
                        continue;
                    }
                    let a = m.iter().map(|x| x.start).fold(f64::INFINITY, f64::min);
                    let b = m.iter().map(|x| x.end).fold(f64::NEG_INFINITY, f64::max);
                    let e = extent.get_or_insert(Extent {
                        start: [a; 2],
                        end: [b; 2],
                        split: 0,
                    });
                    e.start = [e.start[0].min(a), e.start[1].max(a)];
                    e.end = [e.end[0].min(b), e.end[1].max(b)];
                    e.split += usize::from(m.len() > 1);
                }
                clusters.push(Survival {
                    test,
                    cluster: c,
                    all: (spec.draws > 0).then(|| Count::tally(of_set(DrawSet::All, test), hit)),
                    by_table,
                    alone,
                    tables,
                    extent,
                });
            }
        }
    }
    VariableDraws {
        variable: name.to_string(),
        label: nominal.map_or_else(|| name.to_string(), |s| s.label.clone()),
        any_significant,
        any_by_table,
        clusters,
    }
}

/// `1 of 3 BSP tables (dumas-2007)`, `each of the 3 BSP tables`, `none of the 3 BSP tables`.
fn tables_text(tables: &[(String, bool)]) -> String {
    let kept: Vec<&str> = tables
        .iter()
        .filter(|t| t.1)
        .map(|t| t.0.as_str())
        .collect();
    let n = tables.len();
    match kept.len() {
        k if k == n => format!("each of the {n} BSP tables"),
        0 => format!("none of the {n} BSP tables"),
        k => format!("{k} of the {n} BSP tables ({})", kept.join(", ")),
    }
}

/// What one test's draws say of a variable, in words: how often its nominal clusters
/// survive, or, without one, how often a significant cluster appears.
pub fn test_text(v: &VariableDraws, test: Test) -> String {
    let own: Vec<String> = v
        .clusters
        .iter()
        .filter(|s| s.test == test)
        .map(survival_text)
        .collect();
    if !own.is_empty() {
        return own.join("; ");
    }
    let mut parts = vec![format!(
        "{} finds no significant cluster in the nominal study",
        test.name()
    )];
    if let Some((_, c)) = v.any_significant.iter().find(|(t, _)| *t == test) {
        parts.push(format!("it finds one in {} draws of all sources", c.text()));
    }
    if let Some((_, t)) = v
        .any_by_table
        .iter()
        .find(|(t, b)| *t == test && !b.is_empty())
    {
        parts.push(format!("with {} alone", tables_text(t)));
    }
    parts.join("; ")
}

/// Writes `uncertainty.json` (the method and every survival count), `uncertainty_draws.csv`
/// (each draw's significant clusters per variable and test; a draw with none has one row
/// with empty cluster cells) and `group_curves_mc.csv` (the bands of the group means).
pub(crate) fn write_tables(
    r: &crate::study::StudyResult,
    files: &mut Vec<PathBuf>,
) -> Result<(), StudyError> {
    use crate::study::{field, num, write_file};
    let Some(u) = &r.uncertainty else {
        return Ok(());
    };
    let dir = &r.out_dir;
    let json = serde_json::to_string_pretty(u).map_err(|e| StudyError::Io {
        path: dir.join("uncertainty.json"),
        source: std::io::Error::other(e),
    })?;
    write_file(files, &dir.join("uncertainty.json"), json.as_bytes())?;
    let mut s = String::from("set,draw,table,variable,test,n_significant,start,end,sign,p\n");
    for o in &u.outcomes {
        let table = o.table.map_or("", |t| t.name());
        for (v, t) in mc_variables(u.curves).iter().zip(&o.tests) {
            for test in [Test::Rft, Test::Permutation] {
                let name = match test {
                    Test::Rft => "rft",
                    Test::Permutation => "permutation",
                };
                let head = format!("{},{},{table},{v},{name}", o.set.name(), o.draw);
                match t.of(test) {
                    None => s += &format!("{head},,,,,\n"),
                    Some([]) => s += &format!("{head},0,,,,\n"),
                    Some(cs) => {
                        for c in cs {
                            s += &format!(
                                "{head},{},{},{},{},{}\n",
                                cs.len(),
                                num(c.start),
                                num(c.end),
                                c.sign,
                                num(c.p)
                            );
                        }
                    }
                }
            }
        }
    }
    write_file(files, &dir.join("uncertainty_draws.csv"), s.as_bytes())?;
    let mut s = String::from("group,variable,percent,mc_mean,mc_lo,mc_hi,draws\n");
    for b in &u.bands {
        for i in 0..NODES {
            s += &format!(
                "{},{},{i},{},{},{},{}\n",
                field(&r.groups[b.group].name),
                b.variable,
                num(b.mean[i]),
                num(b.lo[i]),
                num(b.hi[i]),
                u.draws
            );
        }
    }
    write_file(files, &dir.join("group_curves_mc.csv"), s.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::SpmResult;

    /// The magnitudes' redrawn variables, as the unit tests' fixtures name them.
    const MC: [&str; 6] = [
        "shoulder_force_fe_abs_N",
        "shoulder_force_aa_abs_N",
        "shoulder_force_rot_abs_N",
        "shoulder_moment_fe_abs_Nm",
        "shoulder_moment_aa_abs_Nm",
        "shoulder_moment_rot_abs_Nm",
    ];

    /// Six smooth subject curves around `10 + 2 sin` (deterministic, different per subject).
    fn subjects(offset: u64) -> Vec<Vec<f64>> {
        (0..6u64)
            .map(|i| {
                let k = (i + offset) as f64;
                (0..NODES)
                    .map(|x| {
                        let x = x as f64 / 100.0;
                        10.0 + 2.0 * (std::f64::consts::TAU * x).sin()
                            + 0.8
                                * (k * 1.7).sin()
                                * (std::f64::consts::PI * x * (1.0 + k % 3.0)).cos()
                            + 0.5 * (k * 0.9).cos()
                    })
                    .collect()
            })
            .collect()
    }

    fn bump(x: usize) -> f64 {
        (-((x as f64 - 50.0) / 15.0).powi(2)).exp()
    }

    /// Group B: the other subjects with `delta · bump` added.
    fn with_difference(delta: f64) -> Vec<Vec<f64>> {
        subjects(11)
            .into_iter()
            .map(|c| {
                c.iter()
                    .enumerate()
                    .map(|(x, v)| v + delta * bump(x))
                    .collect()
            })
            .collect()
    }

    /// The textbook two-sample t (pooled variance) at every node: the reference.
    fn t_by_hand(a: &[Vec<f64>], b: &[Vec<f64>]) -> Vec<f64> {
        let stats = |g: &[Vec<f64>], x: usize| {
            let n = g.len() as f64;
            let m = g.iter().map(|c| c[x]).sum::<f64>() / n;
            let v = g.iter().map(|c| (c[x] - m).powi(2)).sum::<f64>() / (n - 1.0);
            (m, v, n)
        };
        (0..NODES)
            .map(|x| {
                let ((ma, va, na), (mb, vb, nb)) = (stats(a, x), stats(b, x));
                let s2 = ((na - 1.0) * va + (nb - 1.0) * vb) / (na + nb - 2.0);
                (mb - ma) / (s2 * (1.0 / na + 1.0 / nb)).sqrt()
            })
            .collect()
    }

    fn nominal(a: &[Vec<f64>], b: &[Vec<f64>]) -> SpmResult {
        let tt = ttest2(b, a).unwrap();
        SpmResult {
            variable: MC[0].into(),
            label: "shoulder |F_fe| (N)".into(),
            group_a: "b".into(),
            group_b: "a".into(),
            rft: Some(tt.inference_rft(0.05, true).unwrap()),
            permutation: Some(tt.inference_permutation(0.05, true, 10_000, 1).unwrap()),
            error: None,
            headline: None,
            ..Default::default()
        }
    }

    /// Draw `d` of `n` scales the true difference by `f = 0.4 … 1.6` (evenly spread): the
    /// draws' spread of an input that the difference depends on. The residuals, and so the
    /// random-field threshold t*, are the same in every draw, so RFT's cluster survives
    /// exactly where the textbook t exceeds the nominal t* (a cluster above t* has p ≤ α).
    fn draws(delta: f64, n: usize) -> (SpmResult, Vec<DrawOutcome>, usize) {
        let a = subjects(0);
        let nominal = nominal(&a, &with_difference(delta));
        let t_star = nominal.rft.as_ref().unwrap().t_critical;
        let mut expected = 0;
        let outcomes = (0..n)
            .map(|d| {
                let f = 0.4 + 1.2 * (d as f64 + 0.5) / n as f64;
                let b = with_difference(f * delta);
                let t = t_by_hand(&a, &b);
                // The bump's region (the nominal cluster's neighbourhood).
                expected += usize::from(t[25..=75].iter().any(|&t| t > t_star));
                DrawOutcome {
                    set: DrawSet::All,
                    draw: d,
                    table: Some(
                        armdyn::analyze::uncertainty::UncertaintyConfig::default().bsp_tables
                            [d % 3],
                    ),
                    tests: vec![compare(&b, &a, 0.05, 10_000)],
                }
            })
            .collect();
        (nominal, outcomes, expected)
    }

    fn spec(n: usize) -> StudyUncertainty {
        StudyUncertainty {
            source_draws: Some(0),
            ..StudyUncertainty::with_draws(n)
        }
    }

    /// A large real difference survives in every draw; a marginal one (1.25 × the threshold
    /// nominally) in as many draws as the textbook t exceeds t*, neither all nor none; with
    /// no difference there is no nominal cluster to survive.
    #[test]
    fn survival_follows_the_size_of_the_true_difference() {
        let n = 40;
        // The nominal peak t of a unit difference, to size the differences against t*.
        let unit = nominal(&subjects(0), &with_difference(1.0));
        let t_star = unit.rft.as_ref().unwrap().t_critical;
        let t_unit = t_by_hand(&subjects(0), &with_difference(1.0))[50];
        assert!(t_unit > 0.0 && t_star > 2.0, "{t_unit} {t_star}");
        for (delta, large) in [
            (4.0 * t_star / t_unit / 0.4, true),
            (1.25 * t_star / t_unit, false),
        ] {
            let (nom, outcomes, expected) = draws(delta, n);
            assert_eq!(nom.significant().len(), 1, "one nominal RFT cluster");
            let v = summarise(0, MC[0], Some(&nom), &outcomes, &spec(n));
            let rft = v.clusters.iter().find(|s| s.test == Test::Rft).unwrap();
            let all = rft.all.unwrap();
            assert_eq!(all.draws, n);
            assert_eq!(all.of, expected, "delta {delta}");
            // By table: the three tables' counts add up to the whole.
            assert_eq!(rft.by_table.len(), 3);
            assert_eq!(
                rft.by_table.iter().map(|(_, c)| c.of).sum::<usize>(),
                all.of
            );
            assert_eq!(rft.by_table.iter().map(|(_, c)| c.draws).sum::<usize>(), n);
            // The surviving draws' clusters overlap the nominal one, so their extent brackets
            // it: starts before its end, ends after its start.
            let e = rft.extent.unwrap();
            assert!(e.start[0] <= e.start[1] && e.end[0] <= e.end[1], "{e:?}");
            assert!(
                e.start[1] <= rft.cluster.end && e.end[0] >= rft.cluster.start,
                "{e:?}"
            );
            if large {
                assert_eq!(all.of, n, "a large difference survives every draw");
                // A larger difference widens the cluster: the draws' starts and ends spread.
                assert!(e.start[1] - e.start[0] > 1.0, "{e:?}");
                // One bump, one cluster: never split.
                assert_eq!(e.split, 0, "{e:?}");
                assert!(survival_text(rft).contains(&format!("{n} of {n} draws")));
            } else {
                assert!(
                    (n / 5..n * 9 / 10).contains(&all.of),
                    "a marginal difference survives some draws only: {}",
                    all.of
                );
            }
        }
        let (nom, outcomes, _) = draws(0.0, 10);
        assert!(nom.significant().is_empty());
        let v = summarise(0, MC[0], Some(&nom), &outcomes, &spec(10));
        assert!(v.clusters.iter().all(|s| s.test != Test::Rft));
        assert!(
            test_text(&v, Test::Rft).contains("finds no significant cluster in the nominal study")
        );
    }

    /// The redrawn variables are the tested absolute loads, and a load variable's column is
    /// the one `<trial>.csv` names after it.
    #[test]
    fn the_redrawn_variables_are_the_tested_loads_and_their_columns() {
        use crate::variables::{Curves, Quantity, all_variables};
        let vars = all_variables();
        assert_eq!(mc_variables(Curves::Magnitude), MC);
        for curves in [Curves::Signed, Curves::Magnitude] {
            for n in mc_variables(curves) {
                assert!(curves.spm_variables().contains(&n));
                let v = vars.iter().find(|v| v.name == n).unwrap();
                assert!(
                    v.abs == (curves == Curves::Magnitude) && column(v).is_some(),
                    "{n}"
                );
            }
        }
        let cols = armdyn::output::load_columns(armdyn::model::Side::Right);
        let mut seen = 0;
        for v in vars.iter().filter(|v| v.quantity != Quantity::Angle) {
            let c = column(v).unwrap();
            assert_eq!(
                cols[c],
                format!("r_{}", v.name.replace("_abs", "")),
                "{}",
                v.name
            );
            seen += 1;
        }
        assert_eq!(seen, 36 + 18);
        assert!(
            vars.iter()
                .filter(|v| v.quantity == Quantity::Angle)
                .all(|v| column(v).is_none())
        );
    }

    /// A draw whose test failed is named, and left out of the counts.
    #[test]
    fn untested_draws_are_named_and_not_counted() {
        let (nom, mut outcomes, _) = draws(8.0, 6);
        assert!(untested_draws(&MC, &outcomes).is_empty());
        outcomes[2].tests[0].rft = None;
        let w = untested_draws(&MC, &outcomes);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].starts_with("shoulder_force_fe_abs_N: random field theory")
                && w[0].contains("1 of the 6 Monte Carlo draws (all 2)"),
            "{}",
            w[0]
        );
        let v = summarise(0, MC[0], Some(&nom), &outcomes, &spec(6));
        let rft = v.clusters.iter().find(|s| s.test == Test::Rft).unwrap();
        assert_eq!(rft.all.unwrap().draws, 5);
    }

    /// A draw's cluster is the nominal one when it has the same sign and overlaps it.
    #[test]
    fn a_cluster_matches_on_sign_and_overlap() {
        let c = |start, end, sign| DrawCluster {
            start,
            end,
            sign,
            p: 0.01,
        };
        let nominal = c(13.0, 86.0, 1);
        assert!(c(80.0, 99.0, 1).matches(&nominal));
        assert!(c(0.0, 13.0, 1).matches(&nominal));
        assert!(!c(86.5, 99.0, 1).matches(&nominal));
        assert!(!c(20.0, 40.0, -1).matches(&nominal));
    }
}

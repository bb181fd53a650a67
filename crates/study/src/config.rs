//! The study file (TOML): one or two groups of subjects, each subject with its subject file,
//! static trial (none for a subject file whose trials pose the segments: `[poses]`, Plug-in
//! Gait) and dynamic trials. Paths are relative to the study file. Unknown keys are
//! errors. The cohort must be unambiguous: a trial belongs to one subject file and is listed
//! once (or as disjoint crops), a static trial calibrates one subject file; the subjects'
//! ids and arms are checked when the subject files are read ([`crate::study`]).
//!
//! ```toml
//! title = "Healthy vs OBPP, shoulder flexion"   # optional
//! out = "results"            # output directory, relative to this file (default "results")
//! alpha = 0.05               # SPM significance level, two-tailed (default 0.05)
//! max_permutations = 10000   # permutation SPM: exact when the relabelings fit (default 10000)
//! cluster_metric = "integral" # permutation cluster score: "integral" (default, as spm1d),
//!                            # "extent" or "height"
//! curves = "signed"         # what the group figures and tests compare: "signed" components
//!                            # (default) or "magnitude" (|F|, |M|; the angles stay signed)
//! primary = "shoulder_force_fe_N"   # optional: the primary outcome (a compared variable);
//!                            # the others are secondary, their p-values Holm-corrected
//! uncertainty = 200          # optional: Monte Carlo draws, the group comparison per draw
//!                            # (crate::uncertainty; or a table, see [`StudyUncertainty`])
//!
//! [min_meaningful]           # optional: the smallest difference of group means that
//! angle_deg = 5.0            # matters, per kind of variable (these are the defaults; see
//! force_N = 1.5              # [`MinMeaningful`]): a significant difference below it is
//! moment_Nm = 0.2            # reported "below the meaningful difference"
//!
//! [repetitions]              # optional, see armdyn_study::repetitions
//! low = 0.2
//! high = 0.8
//!
//! [[groups]]                 # one group (described) or two (compared: t = second minus first)
//! name = "healthy"
//! [[groups.subjects]]
//! subject = "H01/subject.toml"
//! static = "H01/static.c3d"
//! trials = ["H01/flexion1.c3d", "H01/flexion2.c3d"]
//! side = "r"                 # optional: the arm compared (default the subject file's first side)
//! [[groups.subjects]]
//! subject = "H02/subject.toml"
//! static = "H02/static.c3d"
//! # a trial may be cropped on its file's clock: frames = [FIRST, LAST] as the file counts
//! # them, or time = [T0, T1] in seconds (times stay those of the uncropped file)
//! trials = [{ file = "H02/flexion1.c3d", frames = [120, 900] }, "H02/flexion2.c3d"]
//! [[groups.subjects]]
//! subject = "H03/subject.toml"   # [poses] or Plug-in Gait: no static trial (none may be
//! trials = ["H03/flexion1.c3d"]  # given); the model is posed from its first trial
//!
//! [[groups]]
//! name = "affected"
//! # ...
//! ```

use crate::repetitions::RepetitionOptions;
use armdyn::analyze::uncertainty::Source;
use armdyn::model::Side;
use armdyn::subject::ConfigError;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The largest `max_permutations` a study file may ask for: 10^7 relabellings, 76 MiB for
/// the null distribution and minutes of computing per variable. (The exact test with 8 vs 8
/// subjects has 6 435 relabellings; 10^4 random ones give p to about ±0.002.)
pub const MAX_PERMUTATIONS: usize = 10_000_000;

/// A parsed study file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// Report title.
    #[serde(default = "default_title")]
    pub title: String,
    /// Output directory, relative to the study file.
    #[serde(default = "default_out")]
    pub out: PathBuf,
    /// Significance level of the SPM tests (two-tailed).
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// Largest number of relabelings of the permutation SPM.
    #[serde(default = "default_permutations")]
    pub max_permutations: usize,
    /// The permutation test's cluster metric (default the integral, as spm1d).
    #[serde(default)]
    pub cluster_metric: armdyn_stats::ClusterMetric,
    /// What the group figures and tests compare: the signed components (default) or their
    /// magnitudes ([`crate::variables::Curves`]).
    #[serde(default)]
    pub curves: crate::variables::Curves,
    /// The primary outcome: one of the compared variables
    /// ([`crate::variables::Curves::spm_variables`]). The headline speaks of it; the other variables
    /// are secondary, their p-values Holm-corrected. Without it every variable is tested at
    /// `alpha` uncorrected, and the report says so.
    #[serde(default)]
    pub primary: Option<String>,
    /// The smallest meaningful difference of group means, per kind of variable.
    #[serde(default)]
    pub min_meaningful: MinMeaningful,
    /// Repetition detection.
    #[serde(default)]
    pub repetitions: RepetitionOptions,
    /// Monte Carlo draws of the inputs, the group comparison repeated per draw
    /// (`uncertainty = N`, or a table: [`StudyUncertainty`]).
    #[serde(default, deserialize_with = "uncertainty_key")]
    pub uncertainty: Option<StudyUncertainty>,
    /// The two groups.
    pub groups: Vec<GroupSpec>,
}

/// The smallest difference of two group means that matters (`[min_meaningful]`), per kind
/// of variable: a significant difference whose largest |difference of means| is below it
/// has the verdict "below the meaningful difference" ([`crate::verdict`]).
///
/// The defaults (docs/files.md gives the reasoning):
///
/// * **angles 5°**: the between-session measurement errors reported for upper-limb joint
///   angles by optical motion capture in children are of a few degrees, up to about 5° for
///   the shoulder (Jaspers et al. 2011, *Gait Posture* 33:568–575, children with hemiplegic
///   cerebral palsy), and errors above 5° are commonly taken as a concern (McGinley et al.
///   2009, *Gait Posture* 29:360–369): a smaller difference of means is within what a
///   repeated measurement could change;
/// * **forces 1.5 N** and **moments 0.2 N·m**: no minimal detectable change is published
///   for net shoulder loads in children; these are the load changes a 5° error of the arm's
///   orientation makes for a child's arm (weight ≈ 15 N, centre of mass ≈ 0.15 m from the
///   shoulder): 15 N · sin 5° ≈ 1.3 N and 15 N · 0.15 m · sin 5° ≈ 0.2 N·m.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MinMeaningful {
    /// Joint angles, degrees.
    #[serde(default = "default_mm_angle", rename = "angle_deg")]
    pub angle_deg: f64,
    /// Net joint forces, N.
    #[serde(default = "default_mm_force", rename = "force_N")]
    pub force_n: f64,
    /// Net joint moments, N·m.
    #[serde(default = "default_mm_moment", rename = "moment_Nm")]
    pub moment_nm: f64,
}

impl Default for MinMeaningful {
    fn default() -> Self {
        MinMeaningful {
            angle_deg: default_mm_angle(),
            force_n: default_mm_force(),
            moment_nm: default_mm_moment(),
        }
    }
}

impl MinMeaningful {
    /// The threshold for a kind of variable, in its unit.
    pub fn of(&self, q: crate::variables::Quantity) -> f64 {
        use crate::variables::Quantity;
        match q {
            Quantity::Angle => self.angle_deg,
            Quantity::Force => self.force_n,
            Quantity::Moment => self.moment_nm,
        }
    }
}

fn default_mm_angle() -> f64 {
    5.0
}
fn default_mm_force() -> f64 {
    1.5
}
fn default_mm_moment() -> f64 {
    0.2
}

fn default_title() -> String {
    "armdyn study".into()
}
fn default_out() -> PathBuf {
    PathBuf::from("results")
}
fn default_alpha() -> f64 {
    0.05
}
fn default_permutations() -> usize {
    10_000
}

/// The study's Monte Carlo draws (`uncertainty = N`, or `[uncertainty]` with these keys):
/// every trial re-analysed per draw, the group comparison repeated, and how often each
/// significant cluster survives reported ([`crate::uncertainty`]). The joint-centre SDs and
/// the cutoff's half-width are each subject file's own (`[uncertainty]` there, or its
/// defaults).
///
/// ```toml
/// [uncertainty]
/// draws = 200          # draws of all the sources together (default 100)
/// seed = 1             # the same seed, the same report
/// sources = ["bsp", "joint-centres", "marker-noise", "cutoff"]   # the default: all four
/// bsp_tables = ["de-leva", "zatsiorsky-seluyanov-scaled", "dumas-2007"]   # the default
/// source_draws = 40    # per source alone (default: a fifth of draws, at least 20; 0: none);
///                      # the BSP alone is every table once
/// ```
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyUncertainty {
    /// Draws of all the sources together (default 100: the fewest whose bands are the
    /// 2.5–97.5 % points, [`crate::uncertainty::QUANTILE_DRAWS`]).
    #[serde(default = "default_draws")]
    pub draws: usize,
    /// The seed.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// The sources drawn.
    #[serde(default = "default_sources")]
    pub sources: Vec<Source>,
    /// The BSP tables drawn from, one for the whole cohort per draw.
    #[serde(default = "default_tables")]
    pub bsp_tables: Vec<armdyn_bsp::Table>,
    /// Draws per source alone (the BSP alone: each table once).
    #[serde(default)]
    pub source_draws: Option<usize>,
}

fn default_draws() -> usize {
    crate::uncertainty::QUANTILE_DRAWS
}
fn default_seed() -> u64 {
    1
}
fn default_sources() -> Vec<Source> {
    Source::ALL.to_vec()
}
fn default_tables() -> Vec<armdyn_bsp::Table> {
    armdyn::analyze::uncertainty::UncertaintyConfig::default().bsp_tables
}

impl StudyUncertainty {
    /// `draws` draws of every source, the defaults otherwise.
    pub fn with_draws(draws: usize) -> Self {
        StudyUncertainty {
            draws,
            seed: default_seed(),
            sources: default_sources(),
            bsp_tables: default_tables(),
            source_draws: None,
        }
    }

    /// Draws per source alone.
    pub fn per_source(&self) -> usize {
        self.source_draws.unwrap_or((self.draws / 5).max(20))
    }

    /// The study draws in all, and the bytes they keep: per group, compared load variable
    /// and node the tails of the draws ([`armdyn::analyze::uncertainty::TailQuantiles`], for
    /// the bands), and per draw its clusters (a bound of 64 bytes per test and variable).
    pub fn budget(&self, groups: usize) -> (usize, u64) {
        use armdyn::analyze::uncertainty::{BAND, TailQuantiles};
        let variables = crate::uncertainty::MC_VARIABLE_COUNT as u64;
        let alone = self
            .sources
            .iter()
            .map(|s| match s {
                Source::Bsp => self.bsp_tables.len(),
                _ => self.per_source(),
            })
            .sum::<usize>();
        let total = self.draws + alone;
        let k = TailQuantiles::tail_len(self.draws.max(1), BAND.0) as u64;
        let cells = groups as u64 * variables * crate::study::NODES as u64;
        let bytes = cells * (2 * k + 3) * 8 + total as u64 * variables * 2 * 64;
        (total, bytes)
    }
}

/// The most study draws (all sources together and per source alone) a study file may ask
/// for: each re-analyses every trial.
pub const MAX_STUDY_DRAWS: usize = 1_000_000;

/// The most memory the draws may keep (see [`StudyUncertainty::budget`]).
pub const MAX_UNCERTAINTY_BYTES: u64 = 256 << 20;

/// `uncertainty = N` or a table of [`StudyUncertainty`] keys.
fn uncertainty_key<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<StudyUncertainty>, D::Error> {
    use serde::de::Error;
    match toml::Value::deserialize(d)? {
        toml::Value::Integer(n) => usize::try_from(n).map(|n| Some(StudyUncertainty::with_draws(n))).map_err(|_| {
            D::Error::custom(format!(
                "uncertainty = {n}: give a number of draws (0: none, at most {MAX_STUDY_DRAWS}) or a table of draws, seed, sources, bsp_tables, source_draws"
            ))
        }),
        toml::Value::Table(t) => t.try_into().map(Some).map_err(|e: toml::de::Error| D::Error::custom(format!("[uncertainty]: {}", e.message()))),
        other => Err(D::Error::custom(format!(
            "uncertainty is a {}: give a number of draws (uncertainty = 200) or a table of draws, seed, sources, bsp_tables, source_draws",
            other.type_str()
        ))),
    }
}

/// A group of subjects.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroupSpec {
    /// Group name, e.g. `healthy`.
    pub name: String,
    /// Its subjects.
    pub subjects: Vec<SubjectSpec>,
}

/// One subject of a group.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubjectSpec {
    /// The subject file (docs/conventions.md §9).
    pub subject: PathBuf,
    /// The static (calibration) trial; `None` for a subject file whose trials pose the
    /// segments (`[poses]`, `[plug_in_gait]`: [`armdyn::subject::SubjectFile::posed_from_trials`]),
    /// which must not give one ([`crate::study`] checks both when it reads the subject files).
    #[serde(rename = "static", default)]
    pub static_trial: Option<PathBuf>,
    /// The dynamic trials.
    pub trials: Vec<TrialSpec>,
    /// The arm compared (default: the subject file's first side).
    #[serde(default)]
    pub side: Option<Side>,
}

/// A dynamic trial of a study: a path, or a path with the part to analyse.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum TrialSpec {
    /// The whole trial.
    Whole(PathBuf),
    /// Part of it.
    Cropped(CroppedTrial),
}

/// A trial with the part to analyse (`{ file = "…", frames = [A, B] }` or `time = [T0, T1]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CroppedTrial {
    /// The trial, relative to the study file.
    pub file: PathBuf,
    /// First and last frame, as the file counts them.
    #[serde(default)]
    pub frames: Option<[usize; 2]>,
    /// Start and end, s, on the file's clock.
    #[serde(default)]
    pub time: Option<[f64; 2]>,
}

impl TrialSpec {
    /// The trial's path as written.
    pub fn path(&self) -> &PathBuf {
        match self {
            TrialSpec::Whole(p) => p,
            TrialSpec::Cropped(c) => &c.file,
        }
    }

    /// The part to analyse (`None`: the whole trial), or what is wrong with it.
    pub fn crop(&self) -> Result<Option<armdyn::analyze::Crop>, String> {
        use armdyn::analyze::Crop;
        match self {
            TrialSpec::Whole(_) => Ok(None),
            TrialSpec::Cropped(c) => match (c.frames, c.time) {
                (Some(_), Some(_)) => Err("give frames or time, not both".into()),
                (None, None) => Err("give frames = [FIRST, LAST] or time = [T0, T1]".into()),
                (Some([a, b]), None) => Crop::frames(a, b).map(Some),
                (None, Some([a, b])) => Crop::time(a, b).map(Some),
            },
        }
    }
}

impl StudyFile {
    /// Reads, parses and checks a study file; paths stay as written (see [`StudyFile::resolve`]).
    pub fn read(path: &Path) -> Result<Self, ConfigError> {
        let text = armdyn::input::read_config(path, "study file")
            .map_err(armdyn::vocabulary::ConfigError::from_input)?;
        Self::parse(&text, path)
    }

    /// Reads a study file for a batch analysis ([`crate::batch`]): only the subjects and the
    /// `uncertainty` draws (applied per trial) matter, so
    /// neither the study's rules (one or two groups, each trial of one subject, listed once)
    /// nor the files' existence are checked here (a missing trial fails alone when it is
    /// analysed; a subject listed twice is analysed once, with every trial of its entries).
    pub fn read_for_batch(path: &Path) -> Result<Self, ConfigError> {
        let text = armdyn::input::read_config(path, "study file")
            .map_err(armdyn::vocabulary::ConfigError::from_input)?;
        let s: StudyFile = toml::from_str(&text).map_err(|e| ConfigError::from_toml(path, &e))?;
        if s.groups.iter().all(|g| g.subjects.is_empty()) {
            return Err(ConfigError::new(path, "groups", "lists no subject"));
        }
        // `analyze --study` applies the draws per trial: checked as for a study.
        if let Some(u) = &s.uncertainty {
            s.validate_uncertainty(u, path)?;
        }
        for (g, group) in s.groups.iter().enumerate() {
            for (i, subj) in group.subjects.iter().enumerate() {
                if subj.trials.is_empty() {
                    return Err(ConfigError::new(
                        path,
                        format!("groups[{g}].subjects[{i}].trials"),
                        "lists no dynamic trial",
                    ));
                }
            }
        }
        Ok(s)
    }

    /// Parses and checks study-file text; `path` names the file in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let s: StudyFile = toml::from_str(text).map_err(|e| ConfigError::from_toml(path, &e))?;
        s.validate(path)?;
        Ok(s)
    }

    /// Every input of the study, resolved: the study file, and per subject its subject file,
    /// static trial, dynamic trials, functional trial and sensor CSVs (the last two only when
    /// the subject file can be read; if not, the run reports it).
    pub fn inputs(&self, study_path: &Path) -> Vec<PathBuf> {
        let mut v = vec![study_path.to_path_buf()];
        for g in &self.groups {
            for subj in &g.subjects {
                let sp = Self::resolve(study_path, &subj.subject);
                let st = subj
                    .static_trial
                    .as_ref()
                    .map(|p| Self::resolve(study_path, p));
                let trials: Vec<PathBuf> = subj
                    .trials
                    .iter()
                    .map(|t| Self::resolve(study_path, t.path()))
                    .collect();
                // A posed subject has no static trial: its first trial stands in its place
                // (as for `armdyn analyze`).
                match (
                    armdyn::subject::SubjectFile::read(&sp),
                    st.as_ref().or(trials.first()),
                ) {
                    (Ok(subject), Some(st)) => {
                        v.extend(armdyn::output::analyze_inputs(&subject, &sp, st, &trials))
                    }
                    _ => {
                        v.push(sp);
                        v.extend(st);
                        v.extend(trials);
                    }
                }
            }
        }
        v
    }

    /// A path of the study file resolved against the file's directory (`a/b/../c` is
    /// shortened lexically to `a/c`).
    pub fn resolve(study_path: &Path, p: &Path) -> PathBuf {
        let joined = if p.is_absolute() {
            p.to_path_buf()
        } else {
            study_path
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .unwrap_or(Path::new("."))
                .join(p)
        };
        let mut out = PathBuf::new();
        for c in joined.components() {
            use std::path::Component;
            match c {
                Component::CurDir if out.as_os_str().is_empty() => out.push("."),
                Component::CurDir => {}
                Component::ParentDir
                    if matches!(out.components().next_back(), Some(Component::Normal(_))) =>
                {
                    out.pop();
                }
                other => out.push(other),
            }
        }
        if out.as_os_str().is_empty() {
            out.push(".");
        }
        out
    }

    fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let err = |k: String, m: String| Err(ConfigError::new(path, k, m));
        if !(self.alpha > 0.0 && self.alpha <= 0.5) {
            return err(
                "alpha".into(),
                format!("must be in (0, 0.5], got {}", self.alpha),
            );
        }
        if self.max_permutations < 2 {
            return err("max_permutations".into(), "must be at least 2".into());
        }
        // The permutation test keeps 8 bytes per relabelling (the null distribution of the
        // maximum), and its time grows with the count: checked before anything is allocated.
        if self.max_permutations > MAX_PERMUTATIONS {
            return err(
                "max_permutations".into(),
                format!(
                    "{} relabelings would need {} for the null distribution (8 bytes each) and \
                     hours of computing; at most {MAX_PERMUTATIONS} ({}) are allowed",
                    self.max_permutations,
                    armdyn::input::human_bytes(self.max_permutations as u64 * 8),
                    armdyn::input::human_bytes(MAX_PERMUTATIONS as u64 * 8),
                ),
            );
        }
        for (k, v) in [
            ("min_meaningful.angle_deg", self.min_meaningful.angle_deg),
            ("min_meaningful.force_N", self.min_meaningful.force_n),
            ("min_meaningful.moment_Nm", self.min_meaningful.moment_nm),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return err(k.into(), format!("must be a finite number ≥ 0, got {v}"));
            }
        }
        let compared = self.curves.spm_variables();
        if let Some(p) = &self.primary
            && !compared.contains(&p.as_str())
        {
            return err(
                "primary".into(),
                format!(
                    "'{p}' is not a compared variable with curves = \"{}\"; give one of {}",
                    self.curves.name(),
                    compared.join(", ")
                ),
            );
        }
        if let Some(u) = &self.uncertainty {
            self.validate_uncertainty(u, path)?;
        }
        if let Err((k, m)) = self.repetitions.validate() {
            return err(k.into(), m);
        }
        if !(1..=2).contains(&self.groups.len()) {
            return err(
                "groups".into(),
                format!(
                    "a study describes one group or compares two, found {} groups",
                    self.groups.len()
                ),
            );
        }
        if self.groups.len() == 2 && self.groups[0].name == self.groups[1].name {
            return err(
                "groups[1].name".into(),
                format!("both groups are named '{}'", self.groups[1].name),
            );
        }
        for (g, group) in self.groups.iter().enumerate() {
            if group.name.trim().is_empty() {
                return err(format!("groups[{g}].name"), "must not be empty".into());
            }
            if group.subjects.is_empty() {
                return err(
                    format!("groups[{g}].subjects"),
                    format!("group '{}' lists no subject", group.name),
                );
            }
            for (s, subj) in group.subjects.iter().enumerate() {
                let key = |k: &str| format!("groups[{g}].subjects[{s}].{k}");
                if subj.trials.is_empty() {
                    return err(key("trials"), "lists no dynamic trial".into());
                }
                let files = [(key("subject"), &subj.subject)]
                    .into_iter()
                    .chain(subj.static_trial.iter().map(|p| (key("static"), p)))
                    .chain(
                        subj.trials
                            .iter()
                            .enumerate()
                            .map(|(t, p)| (format!("{}[{t}]", key("trials")), p.path())),
                    );
                for (t, spec) in subj.trials.iter().enumerate() {
                    if let Err(e) = spec.crop() {
                        return err(format!("{}[{t}]", key("trials")), e);
                    }
                }
                for (k, p) in files {
                    let full = Self::resolve(path, p);
                    if !full.is_file() {
                        return err(k, format!("no such file: {}", full.display()));
                    }
                }
            }
        }
        self.check_files_used_once(path)
    }

    fn validate_uncertainty(&self, u: &StudyUncertainty, path: &Path) -> Result<(), ConfigError> {
        let err = |k: &str, m: String| Err(ConfigError::new(path, format!("uncertainty{k}"), m));
        if u.sources.is_empty() {
            return err(
                ".sources",
                "lists no source: leave the key out for all four".into(),
            );
        }
        if let Some(s) = u
            .sources
            .iter()
            .enumerate()
            .find_map(|(i, s)| u.sources[..i].contains(s).then_some(s))
        {
            return err(".sources", format!("lists {} twice", s.name()));
        }
        if u.sources.contains(&Source::Bsp) && u.bsp_tables.is_empty() {
            return err(
                ".bsp_tables",
                "lists no table, but sources draws the BSP".into(),
            );
        }
        if u.draws > MAX_STUDY_DRAWS || u.source_draws.is_some_and(|d| d > MAX_STUDY_DRAWS) {
            return err(
                if u.draws > MAX_STUDY_DRAWS {
                    ""
                } else {
                    ".source_draws"
                },
                format!(
                    "{} draws: at most {MAX_STUDY_DRAWS} (each re-analyses every trial of the study)",
                    u.draws.max(u.source_draws.unwrap_or(0))
                ),
            );
        }
        let (total, bytes) = u.budget(self.groups.len());
        if bytes > MAX_UNCERTAINTY_BYTES {
            return err(
                "",
                format!(
                    "{total} draws would keep {} (the bands' tails and each draw's clusters); at most {} are allowed",
                    armdyn::input::human_bytes(bytes),
                    armdyn::input::human_bytes(MAX_UNCERTAINTY_BYTES)
                ),
            );
        }
        Ok(())
    }

    /// A file as the study names it, for comparisons: resolved, and canonical where it exists
    /// (so `a/../b.c3d`, `./b.c3d` and a symbolic link to it are one file).
    fn identity(study_path: &Path, p: &Path) -> PathBuf {
        let full = Self::resolve(study_path, p);
        std::fs::canonicalize(&full).unwrap_or(full)
    }

    /// Every trial belongs to one subject and counts once; every static trial belongs to one
    /// subject. Two entries of one subject file (its two arms, say) may share their trials and
    /// their static trial; the comparison of those entries is [`crate::study`]'s.
    fn check_files_used_once(&self, path: &Path) -> Result<(), ConfigError> {
        struct Seen {
            key: String,
            subject: PathBuf,
            entry: (usize, usize),
            crop: Option<armdyn::analyze::Crop>,
        }
        let mut trials: Vec<(PathBuf, Seen)> = Vec::new();
        let mut statics: Vec<(PathBuf, Seen)> = Vec::new();
        for (g, group) in self.groups.iter().enumerate() {
            for (s, subj) in group.subjects.iter().enumerate() {
                let subject = Self::identity(path, &subj.subject);
                let key = format!("groups[{g}].subjects[{s}]");
                if let Some(file) = subj.static_trial.as_ref().map(|p| Self::identity(path, p)) {
                    if let Some((_, other)) = statics
                        .iter()
                        .find(|(f, o)| *f == file && o.subject != subject)
                    {
                        return Err(ConfigError::new(
                            path,
                            format!("{key}.static"),
                            format!(
                                "{} is also the static trial of {} ({}), another subject file: a \
                             static trial calibrates one subject",
                                file.display(),
                                other.key,
                                other.subject.display()
                            ),
                        ));
                    }
                    statics.push((
                        file,
                        Seen {
                            key: format!("{key}.static"),
                            subject: subject.clone(),
                            entry: (g, s),
                            crop: None,
                        },
                    ));
                }
                for (t, spec) in subj.trials.iter().enumerate() {
                    let tkey = format!("{key}.trials[{t}]");
                    let file = Self::identity(path, spec.path());
                    let crop = spec.crop().ok().flatten();
                    for (_, other) in trials.iter().filter(|(f, _)| *f == file) {
                        if other.subject != subject {
                            return Err(ConfigError::new(
                                path,
                                tkey,
                                format!(
                                    "{} is also {} of another subject file ({}): a trial \
                                     belongs to one subject",
                                    file.display(),
                                    other.key,
                                    other.subject.display()
                                ),
                            ));
                        }
                        if other.entry == (g, s) && crops_overlap(other.crop, crop) {
                            return Err(ConfigError::new(
                                path,
                                tkey,
                                format!(
                                    "{} is listed again (as {}){}: its repetitions would count \
                                     twice",
                                    file.display(),
                                    other.key,
                                    if other.crop.is_some() || crop.is_some() {
                                        ", with an overlapping part"
                                    } else {
                                        ""
                                    }
                                ),
                            ));
                        }
                    }
                    trials.push((
                        file,
                        Seen {
                            key: tkey,
                            subject: subject.clone(),
                            entry: (g, s),
                            crop,
                        },
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Whether two crops of one file may share frames: the whole trial overlaps everything; two
/// frame ranges or two time ranges overlap when they intersect; a frame range and a time range
/// cannot be compared without the file's rate, and are taken as disjoint (a user who mixes
/// them meant different parts).
fn crops_overlap(a: Option<armdyn::analyze::Crop>, b: Option<armdyn::analyze::Crop>) -> bool {
    use armdyn::analyze::Crop;
    match (a, b) {
        (None, _) | (_, None) => true,
        (
            Some(Crop::Frames {
                first: a0,
                last: a1,
            }),
            Some(Crop::Frames {
                first: b0,
                last: b1,
            }),
        ) => a0 <= b1 && b0 <= a1,
        (
            Some(Crop::Time {
                start_s: a0,
                end_s: a1,
            }),
            Some(Crop::Time {
                start_s: b0,
                end_s: b1,
            }),
        ) => a0 <= b1 && b0 <= a1,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir() -> PathBuf {
        let d = std::env::temp_dir().join(format!("armdyn-study-config-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        for f in ["s.toml", "st.c3d", "t1.c3d", "s2.toml", "st2.c3d", "t2.c3d"] {
            std::fs::write(d.join(f), "x").unwrap();
        }
        d
    }

    fn study(groups: &str) -> String {
        format!("title = \"T\"\n{groups}")
    }

    const SUBJ: &str =
        "[[groups.subjects]]\nsubject = \"s.toml\"\nstatic = \"st.c3d\"\ntrials = [\"t1.c3d\"]\n";

    fn two_groups() -> String {
        format!("[[groups]]\nname = \"a\"\n{SUBJ}{SUBJ}[[groups]]\nname = \"b\"\n{SUBJ}{SUBJ}")
    }

    #[test]
    fn a_good_file_parses_with_defaults() {
        let p = dir().join("study.toml");
        let s = StudyFile::parse(&study(&two_groups()), &p).unwrap();
        assert_eq!(s.groups.len(), 2);
        assert_eq!(s.alpha, 0.05);
        assert_eq!(s.out, PathBuf::from("results"));
        assert_eq!(s.groups[1].subjects[0].side, None);
        let q = |a: &str, b: &str| StudyFile::resolve(Path::new(a), Path::new(b));
        assert_eq!(q("/x/cohort/study.toml", ".."), PathBuf::from("/x"));
        assert_eq!(
            q("/x/cohort/study.toml", "../r/./a.c3d"),
            PathBuf::from("/x/r/a.c3d")
        );
        assert_eq!(q("study.toml", "a.c3d"), PathBuf::from("./a.c3d"));
        assert_eq!(q("study.toml", "../a.c3d"), PathBuf::from("./../a.c3d"));
        assert_eq!(q("/s.toml", "/abs/t.c3d"), PathBuf::from("/abs/t.c3d"));
        assert_eq!(
            StudyFile::resolve(&p, Path::new("x.c3d")),
            p.parent().unwrap().join("x.c3d")
        );
    }

    /// Issue 24: the permutation metric, the primary outcome and the minimal meaningful
    /// differences, with their defaults.
    #[test]
    fn metric_primary_and_min_meaningful() {
        use armdyn_stats::ClusterMetric;
        let p = dir().join("study.toml");
        let s = StudyFile::parse(&study(&two_groups()), &p).unwrap();
        assert_eq!(s.cluster_metric, ClusterMetric::Integral);
        assert_eq!(s.primary, None);
        assert_eq!(s.min_meaningful, MinMeaningful::default());
        assert_eq!(
            (
                s.min_meaningful.angle_deg,
                s.min_meaningful.force_n,
                s.min_meaningful.moment_nm
            ),
            (5.0, 1.5, 0.2)
        );
        let text = format!(
            "cluster_metric = \"extent\"\nprimary = \"shoulder_angle_rot_deg\"\n\
             [min_meaningful]\nforce_N = 3\n{}",
            two_groups()
        );
        let s = StudyFile::parse(&study(&text), &p).unwrap();
        assert_eq!(s.cluster_metric, ClusterMetric::Extent);
        assert_eq!(s.primary.as_deref(), Some("shoulder_angle_rot_deg"));
        assert_eq!(s.min_meaningful.force_n, 3.0);
        assert_eq!(s.min_meaningful.angle_deg, 5.0);
        let m = |q| s.min_meaningful.of(q);
        use crate::variables::Quantity;
        assert_eq!(
            (m(Quantity::Angle), m(Quantity::Force), m(Quantity::Moment)),
            (5.0, 3.0, 0.2)
        );
        let text = format!("cluster_metric = \"height\"\n{}", two_groups());
        assert_eq!(
            StudyFile::parse(&study(&text), &p).unwrap().cluster_metric,
            ClusterMetric::Height
        );
        let text = format!("cluster_metric = \"size\"\n{}", two_groups());
        let e = StudyFile::parse(&study(&text), &p).unwrap_err();
        assert!(
            e.to_string()
                .contains("unknown variant `size`, expected one of `extent`, `integral`, `height`"),
            "{e}"
        );
        let text = format!("primary = \"elbow_angle_fe_deg\"\n{}", two_groups());
        let e = StudyFile::parse(&study(&text), &p).unwrap_err();
        assert_eq!(e.key, "primary");
        assert!(e.message.contains("shoulder_force_fe_N"), "{e}");
        assert!(!e.message.contains("shoulder_force_fe_abs_N"), "{e}");
        // `curves`: signed by default; the magnitudes on request, with their own variables.
        use crate::variables::Curves;
        assert_eq!(
            StudyFile::parse(&study(&two_groups()), &p).unwrap().curves,
            Curves::Signed
        );
        let text = format!(
            "curves = \"magnitude\"\nprimary = \"shoulder_force_fe_abs_N\"\n{}",
            two_groups()
        );
        assert_eq!(
            StudyFile::parse(&study(&text), &p).unwrap().curves,
            Curves::Magnitude
        );
        let text = format!("primary = \"shoulder_force_fe_abs_N\"\n{}", two_groups());
        let e = StudyFile::parse(&study(&text), &p).unwrap_err();
        assert!(e.message.contains("curves = \"signed\""), "{e}");
        let text = format!("curves = \"abs\"\n{}", two_groups());
        let e = StudyFile::parse(&study(&text), &p).unwrap_err();
        assert!(
            e.to_string()
                .contains("unknown variant `abs`, expected `signed` or `magnitude`"),
            "{e}"
        );
        let text = format!("[min_meaningful]\nmoment_Nm = -1\n{}", two_groups());
        let e = StudyFile::parse(&study(&text), &p).unwrap_err();
        assert_eq!(e.key, "min_meaningful.moment_Nm");
        let text = format!("[min_meaningful]\nangle = 2\n{}", two_groups());
        assert!(StudyFile::parse(&study(&text), &p).is_err(), "unknown key");
    }

    #[test]
    fn errors_name_the_file_and_key() {
        let p = dir().join("study.toml");
        let e = StudyFile::parse(&study(&format!("colour = 1\n{}", two_groups())), &p).unwrap_err();
        assert!(e.to_string().contains("study.toml"), "{e}");
        assert!(e.to_string().contains("colour"), "{e}");
        let missing = two_groups().replacen("t1.c3d", "nope.c3d", 3);
        let e = StudyFile::parse(&study(&missing), &p).unwrap_err();
        assert_eq!(e.key, "groups[0].subjects[0].trials[0]", "{e}");
        assert!(e.message.contains("nope.c3d"));
        // One group (descriptive) and a group of one subject are studies too; no group, three
        // groups or an empty group are not.
        let one = format!("[[groups]]\nname = \"a\"\n{SUBJ}");
        assert_eq!(StudyFile::parse(&study(&one), &p).unwrap().groups.len(), 1);
        let small =
            format!("[[groups]]\nname = \"a\"\n{SUBJ}[[groups]]\nname = \"b\"\n{SUBJ}{SUBJ}");
        assert!(StudyFile::parse(&study(&small), &p).is_ok());
        let e = StudyFile::parse(&study("groups = []"), &p).unwrap_err();
        assert_eq!(e.key, "groups", "{e}");
        let three = format!("{}[[groups]]\nname = \"c\"\n{SUBJ}", two_groups());
        let e = StudyFile::parse(&study(&three), &p).unwrap_err();
        assert!(
            e.key == "groups" && e.message.contains("found 3 groups"),
            "{e}"
        );
        let empty = "[[groups]]\nname = \"a\"\nsubjects = []\n";
        let e = StudyFile::parse(&study(empty), &p).unwrap_err();
        assert_eq!(e.key, "groups[0].subjects", "{e}");
        let e = StudyFile::parse(&format!("alpha = 0.7\n{}", two_groups()), &p).unwrap_err();
        assert_eq!(e.key, "alpha");
        let e = StudyFile::parse(&format!("[repetitions]\nlow = 0.9\n{}", two_groups()), &p)
            .unwrap_err();
        assert_eq!(e.key, "repetitions.high");
        let same = two_groups().replace("name = \"b\"", "name = \"a\"");
        assert_eq!(
            StudyFile::parse(&study(&same), &p).unwrap_err().key,
            "groups[1].name"
        );
        let side = two_groups().replacen("trials", "side = \"x\"\ntrials", 1);
        let e = StudyFile::parse(&study(&side), &p).unwrap_err();
        assert!(
            e.to_string().contains("side") || e.to_string().contains('x'),
            "{e}"
        );
    }

    /// An ambiguous cohort (issue 11): a trial listed twice, overlapping crops of one trial,
    /// one trial or one static trial for two subject files. Each error names the key and the
    /// other entry; disjoint crops of one trial and one subject file's two arms sharing
    /// trials are legitimate.
    #[test]
    fn an_ambiguous_cohort_is_refused_with_both_keys() {
        let p = dir().join("study.toml");
        let entry = |subject: &str, st: &str, trials: &str| {
            format!(
                "[[groups.subjects]]\nsubject = \"{subject}\"\nstatic = \"{st}\"\ntrials = [{trials}]\n"
            )
        };
        let one_group =
            |entries: &[String]| format!("[[groups]]\nname = \"a\"\n{}", entries.concat());
        let e = StudyFile::parse(
            &one_group(&[entry("s.toml", "st.c3d", r#""t1.c3d", "./t1.c3d""#)]),
            &p,
        )
        .unwrap_err();
        assert_eq!(e.key, "groups[0].subjects[0].trials[1]", "{e}");
        assert!(
            e.message.contains("t1.c3d")
                && e.message.contains("groups[0].subjects[0].trials[0]")
                && e.message.contains("count twice"),
            "{e}"
        );
        let e = StudyFile::parse(
            &one_group(&[entry(
                "s.toml",
                "st.c3d",
                r#"{ file = "t1.c3d", frames = [1, 200] }, { file = "t1.c3d", frames = [150, 400] }"#,
            )]),
            &p,
        )
        .unwrap_err();
        assert!(e.message.contains("overlapping"), "{e}");
        StudyFile::parse(
            &one_group(&[entry(
                "s.toml",
                "st.c3d",
                r#"{ file = "t1.c3d", frames = [1, 200] }, { file = "t1.c3d", frames = [201, 400] }"#,
            )]),
            &p,
        )
        .expect("disjoint crops of one trial");
        let e = StudyFile::parse(
            &one_group(&[
                entry("s.toml", "st.c3d", r#""t1.c3d""#),
                entry("s2.toml", "st2.c3d", r#""t2.c3d", "t1.c3d""#),
            ]),
            &p,
        )
        .unwrap_err();
        assert_eq!(e.key, "groups[0].subjects[1].trials[1]", "{e}");
        assert!(
            e.message.contains("groups[0].subjects[0].trials[0]") && e.message.contains("s.toml"),
            "{e}"
        );
        let e = StudyFile::parse(
            &one_group(&[
                entry("s.toml", "st.c3d", r#""t1.c3d""#),
                entry("s2.toml", "st.c3d", r#""t2.c3d""#),
            ]),
            &p,
        )
        .unwrap_err();
        assert_eq!(e.key, "groups[0].subjects[1].static", "{e}");
        assert!(e.message.contains("groups[0].subjects[0].static"), "{e}");
        // One subject file's two arms (two entries) may share their trials.
        StudyFile::parse(
            &format!(
                "[[groups]]\nname = \"a\"\n{}[[groups]]\nname = \"b\"\n{}",
                entry("s.toml", "st.c3d", r#""t1.c3d""#),
                entry("s.toml", "st.c3d", r#""t1.c3d""#)
            ),
            &p,
        )
        .expect("one subject file in two entries");
    }

    /// `uncertainty = N` or `[uncertainty]`: accepted with its defaults; every bad value
    /// refused naming the file and the key, before anything runs (issue 14).
    #[test]
    fn the_uncertainty_key_is_checked() {
        let p = dir().join("study.toml");
        let parse = |head: &str| StudyFile::parse(&format!("{head}\n{}", two_groups()), &p);
        assert_eq!(parse("").unwrap().uncertainty, None);
        let u = parse("uncertainty = 200").unwrap().uncertainty.unwrap();
        assert_eq!(u, StudyUncertainty::with_draws(200));
        assert_eq!(u.sources, Source::ALL.to_vec());
        assert_eq!(u.bsp_tables.len(), 3);
        assert_eq!(u.seed, 1);
        assert_eq!(u.per_source(), 40);
        assert_eq!(StudyUncertainty::with_draws(10).per_source(), 20);
        let u = parse(
            "[uncertainty]\ndraws = 5\nseed = 9\nsources = [\"bsp\"]\nbsp_tables = [\"de-leva\", \"dumas-2007\"]\nsource_draws = 0",
        )
        .unwrap()
        .uncertainty
        .unwrap();
        assert_eq!(
            (u.draws, u.seed, u.sources.as_slice(), u.per_source()),
            (5, 9, [Source::Bsp].as_slice(), 0)
        );
        // Both draws sets and the BSP alone (two tables) in the budget.
        assert_eq!(u.budget(2).0, 5 + 2);
        // A table without `draws`: 100, the fewest whose bands are the 2.5–97.5 % points.
        let u = parse("[uncertainty]\nseed = 3")
            .unwrap()
            .uncertainty
            .unwrap();
        assert_eq!(u.draws, 100);
        assert_eq!(crate::uncertainty::band_name(u.draws), "2.5–97.5 %");
        assert_eq!(crate::uncertainty::band_quantiles(99), (0.0, 1.0));
        assert_eq!(crate::uncertainty::band_name(99), "min–max");
        // Refusals: each names the study file, and the key or the bad value.
        let refused = |head: &str, key: &str, words: &[&str]| {
            let e = parse(head).unwrap_err();
            let text = e.to_string();
            assert!(text.contains("study.toml"), "{text}");
            assert!(e.key.contains(key) || text.contains(key), "{key}: {text}");
            for w in words {
                assert!(text.contains(w), "{w}: {text}");
            }
        };
        refused(
            "uncertainty = -5",
            "uncertainty",
            &["-5", "number of draws"],
        );
        refused("uncertainty = \"many\"", "uncertainty", &["string"]);
        refused("uncertainty = 1.5", "uncertainty", &["float"]);
        refused("[uncertainty]\ndraw = 5", "uncertainty", &["draw"]);
        refused(
            "[uncertainty]\nsources = [\"wind\"]",
            "uncertainty",
            &["wind"],
        );
        refused(
            "[uncertainty]\nsources = []",
            "uncertainty.sources",
            &["no source"],
        );
        refused(
            "[uncertainty]\nsources = [\"cutoff\", \"cutoff\"]",
            "uncertainty.sources",
            &["cutoff twice"],
        );
        refused(
            "[uncertainty]\nbsp_tables = []",
            "uncertainty.bsp_tables",
            &["no table"],
        );
        refused(
            "[uncertainty]\nbsp_tables = [\"jensen-1989\"]",
            "uncertainty",
            &["jensen-1989"],
        );
        refused("uncertainty = 2000000", "uncertainty", &["at most 1000000"]);
        refused(
            "[uncertainty]\nsource_draws = 2000000",
            "uncertainty.source_draws",
            &["at most 1000000"],
        );
        // Memory: 900 000 draws keep 2 × 22 501 tail values per group, variable and node
        // (436 MB) — over the bound; 100 000 draws (48 MB of tails, 123 MB for the 160 003 draws'
        // clusters at 64 bytes per variable and test) are accepted.
        refused(
            "uncertainty = 900000",
            "uncertainty",
            &["would keep", "at most 256"],
        );
        let (_, bytes) = StudyUncertainty::with_draws(900_000).budget(2);
        assert!(bytes > MAX_UNCERTAINTY_BYTES, "{bytes}");
        assert!(parse("uncertainty = 100000").is_ok());
        let (_, bytes) = StudyUncertainty::with_draws(100_000).budget(2);
        assert_eq!(bytes, 1212 * (2 * 2501 + 3) * 8 + 160_003 * 6 * 2 * 64);
    }

    #[test]
    fn a_trial_may_be_cropped_by_frames_or_time() {
        let d = std::env::temp_dir().join(format!("armdyn-crop-spec-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let body = |trials: &str| {
            let subj = format!(
                "[[groups.subjects]]\nsubject = \"s.toml\"\nstatic = \"st.c3d\"\ntrials = [{trials}]\n"
            );
            format!("[[groups]]\nname = \"a\"\n{subj}{subj}[[groups]]\nname = \"b\"\n{subj}{subj}")
        };
        for f in ["s.toml", "st.c3d", "t1.c3d", "t2.c3d"] {
            std::fs::write(d.join(f), "x").unwrap();
        }
        let p = d.join("study.toml");
        let s = StudyFile::parse(
            &body(r#"{ file = "t1.c3d", frames = [10, 20] }, "t2.c3d""#),
            &p,
        )
        .unwrap();
        let t = &s.groups[0].subjects[0].trials;
        assert_eq!(
            t[0].crop().unwrap(),
            Some(armdyn::analyze::Crop::Frames {
                first: 10,
                last: 20
            })
        );
        assert_eq!(t[1].crop().unwrap(), None);
        let s = StudyFile::parse(&body(r#"{ file = "t1.c3d", time = [1.5, 2.0] }"#), &p).unwrap();
        assert!(matches!(
            s.groups[0].subjects[0].trials[0].crop().unwrap(),
            Some(armdyn::analyze::Crop::Time { .. })
        ));
        let e = StudyFile::parse(
            &body(r#"{ file = "t1.c3d", frames = [1, 2], time = [0.0, 1.0] }"#),
            &p,
        )
        .unwrap_err();
        assert_eq!(e.key, "groups[0].subjects[0].trials[0]", "{e}");
        assert!(e.message.contains("not both"), "{e}");
        let e =
            StudyFile::parse(&body(r#"{ file = "t1.c3d", frames = [20, 10] }"#), &p).unwrap_err();
        assert!(e.message.contains("after the last"), "{e}");
        std::fs::remove_dir_all(&d).unwrap();
    }
}

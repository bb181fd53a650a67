//! The trial run: the one way into the analysis for every front end (`armdyn analyze`,
//! `analyze --study`, the study's comparison, Python's `armdyn.analyze`).
//!
//! A front end fills in an [`AnalysisRequest`] — the subject file and its overrides, the pose
//! source (a static trial, or the trials' own poses), the trials and their crops, the Monte
//! Carlo bands — and [`AnalysisRequest::validate`] applies every input rule once, naming the
//! argument as that front end spells it ([`ArgNames`]). The [`Analysis`] it returns builds the
//! subject's model ([`Analysis::model`]) and runs each trial ([`Analysis::run_trial`]): the
//! trial is read once, and the analysis and its bands take the same data. No front end keeps
//! a rule of its own.

use super::calibration::{StaticTrial, SubjectModel};
use super::external_load::AnalogChannels;
use super::outputs::{ExtraOutputs, TrialSummary, check_distinct_outputs, output_name};
use super::trial::{Crop, TrialOptions, TrialResult};
use super::uncertainty::{UncertaintyConfig, UncertaintyResult, UncertaintySummary};
use super::{AnalyzeError, analyze_data, poses};
use crate::kinematics::markers::MarkerData;
use crate::subject::{ConfigError, LoadAxes, SubjectFile};
use std::path::{Path, PathBuf};

/// Where a trial's data come from.
#[derive(Debug, Clone, Copy)]
pub enum TrialSource<'a> {
    /// A C3D or TRC file (and the sensor's CSV the subject file names).
    File(&'a Path),
    /// Markers (metres) and analog channels in memory; `markers.source` names them.
    Data {
        /// The markers.
        markers: &'a MarkerData,
        /// The analog channels (empty without a sensor in them).
        analogs: &'a AnalogChannels,
    },
}

impl<'a> TrialSource<'a> {
    /// The file, or the name the data carry.
    pub fn path(&self) -> &'a Path {
        match self {
            TrialSource::File(p) => p,
            TrialSource::Data { markers, .. } => markers.source.as_path(),
        }
    }
}

/// One trial of a request: its data and the part of it to analyse.
#[derive(Debug, Clone, Copy)]
pub struct TrialInput<'a> {
    /// The data.
    pub source: TrialSource<'a>,
    /// Only this part (frames or times on the file's clock); `None`: the whole trial.
    pub crop: Option<Crop>,
}

impl<'a> TrialInput<'a> {
    /// A whole trial file.
    pub fn file(path: &'a Path) -> Self {
        TrialInput {
            source: TrialSource::File(path),
            crop: None,
        }
    }
}

/// How a front end names the request's inputs in its messages: `--static` on the command
/// line, `static` in Python, the study file's keys in a study.
#[derive(Debug, Clone, Copy)]
pub struct ArgNames {
    /// The static trial.
    pub static_trial: &'static str,
    /// How to give no static trial (`drop --static`).
    pub no_static: &'static str,
    /// The static trial's frames.
    pub static_frames: &'static str,
    /// The functional trial of SCoRE.
    pub functional: &'static str,
    /// The trials.
    pub trials: &'static str,
    /// The crops of the trials.
    pub crop: &'static str,
    /// The number of Monte Carlo draws.
    pub uncertainty: &'static str,
    /// The point unit of files without one.
    pub units: &'static str,
}

impl ArgNames {
    /// The command line's flags.
    pub const CLI: ArgNames = ArgNames {
        static_trial: "--static",
        no_static: "drop --static",
        static_frames: "--static-frames",
        functional: "--functional",
        trials: "TRIAL",
        crop: "--frames/--time",
        uncertainty: "--uncertainty",
        units: "--units",
    };
    /// Python's `armdyn.analyze` arguments.
    pub const PYTHON: ArgNames = ArgNames {
        static_trial: "static",
        no_static: "pass static=None",
        static_frames: "static_frames",
        functional: "functional",
        trials: "trials",
        crop: "crop",
        uncertainty: "uncertainty",
        units: "units",
    };
    /// A study file's subject entries.
    pub const STUDY: ArgNames = ArgNames {
        static_trial: "static",
        no_static: "remove the entry's static",
        static_frames: "static_frames",
        functional: "functional",
        trials: "trials",
        crop: "trials.frames/time",
        uncertainty: "uncertainty",
        units: "units",
    };
}

/// Overrides of the subject file's `[processing]`, as the command line's flags give them.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// `--load-axes`.
    pub load_axes: Option<LoadAxes>,
    /// `--normalise` (turns it on).
    pub normalise: bool,
    /// `--power` (turns it on).
    pub power: bool,
    /// `--units`: the point unit for files that state none.
    pub point_units: Option<String>,
}

/// The Monte Carlo bands a request asks for.
#[derive(Debug, Clone, Default)]
pub enum Bands {
    /// The subject file's `[uncertainty]`, its draws and seed overridden where given
    /// (`--uncertainty N`, `--uncertainty-seed S`); none without draws.
    #[default]
    FromSubject,
    /// As [`Bands::FromSubject`], with these draws and seed over the subject file's.
    Override {
        /// Draws (0: none).
        draws: Option<usize>,
        /// Seed.
        seed: Option<u64>,
    },
    /// This configuration (a study's), or none.
    Config(Option<UncertaintyConfig>),
}

/// Everything one analysis run is asked to do, before any rule is applied.
#[derive(Debug, Clone)]
pub struct AnalysisRequest<'a> {
    /// The subject file, as read.
    pub subject: SubjectFile,
    /// Its path (messages, relative paths).
    pub subject_path: PathBuf,
    /// The static trial (the marker model); `None` for a subject posed from the trials.
    pub static_trial: Option<TrialSource<'a>>,
    /// The static trial's frames (first, last), over the subject file's `[static]`.
    pub static_frames: Option<Crop>,
    /// The functional trial of `shoulder_centre = "score"`, over the subject file's
    /// `functional_trial`.
    pub functional: Option<TrialSource<'a>>,
    /// The trials.
    pub trials: Vec<TrialInput<'a>>,
    /// Angle sequences and whether to keep the poses; its `crop` applies to trials without
    /// their own.
    pub options: TrialOptions,
    /// Overrides of `[processing]`.
    pub overrides: Overrides,
    /// The Monte Carlo bands.
    pub bands: Bands,
    /// How the front end names its arguments.
    pub names: ArgNames,
}

impl<'a> AnalysisRequest<'a> {
    /// A request for `trials` with `subject`, everything else as the subject file says.
    pub fn new(subject: SubjectFile, subject_path: &Path, names: ArgNames) -> Self {
        AnalysisRequest {
            subject,
            subject_path: subject_path.to_path_buf(),
            static_trial: None,
            static_frames: None,
            functional: None,
            trials: Vec::new(),
            options: TrialOptions::default(),
            overrides: Overrides::default(),
            bands: Bands::default(),
            names,
        }
    }

    /// Applies every input rule: the overrides, then the subject file's own validation, the
    /// pose source against what was given, distinct output names, the bands. Nothing is read
    /// but the subject file's references' names.
    pub fn validate(self) -> Result<Analysis<'a>, AnalyzeError> {
        let AnalysisRequest {
            mut subject,
            subject_path,
            static_trial,
            static_frames,
            functional,
            trials,
            options,
            overrides,
            bands,
            names,
        } = self;
        let refuse = |key: &str, message: String| -> AnalyzeError {
            ConfigError::new(&subject_path, key, message).into()
        };
        if let Some(axes) = overrides.load_axes {
            subject.processing.load_axes = axes;
        }
        subject.processing.normalise |= overrides.normalise;
        subject.processing.power |= overrides.power;
        // The overrides may turn on what the subject file's own check would refuse.
        subject.validate(&subject_path)?;
        if let Some(u) = overrides.point_units {
            if armdyn_c3d::units_to_metres(&u).is_none() {
                return Err(refuse(
                    names.units,
                    format!("'{u}' is not a length unit (mm, cm or m)"),
                ));
            }
            subject.processing.point_units = Some(u);
        }
        let source = subject.pose_source();
        // No static trial: the trials pose the segments, or a model gives them.
        let posed = !source.needs_static();
        if trials.is_empty() {
            return Err(refuse(
                names.trials,
                "no trial to analyse: give at least one trial".to_string(),
            ));
        }
        if posed {
            let table = source.table();
            if static_trial.is_some() {
                return Err(refuse(
                    names.static_trial,
                    format!(
                        "the subject file has {table}: there is no static trial to give; {}",
                        names.no_static
                    ),
                ));
            }
            if static_frames.is_some() {
                return Err(refuse(
                    names.static_frames,
                    format!(
                        "the subject file has {table}: there is no static trial to take frames from ({} crop the trials)",
                        names.crop
                    ),
                ));
            }
            if functional.is_some() {
                return Err(refuse(
                    names.functional,
                    format!(
                        "the subject file has {table}: the shoulder centres come from the trials' poses, not from SCoRE on a functional trial; drop {}",
                        names.functional
                    ),
                ));
            }
            for (i, t) in trials.iter().enumerate() {
                if let (true, TrialSource::Data { markers, .. }) = (source.from_trials(), t.source)
                {
                    return Err(refuse(
                        &format!("{}[{i}]", names.trials),
                        format!(
                            "'{}' is an in-memory trial and the subject file has {table}: the poses are built from the trial's file ({}); give the file's path",
                            markers.source.display(),
                            source.trial_data()
                        ),
                    ));
                }
            }
        } else if static_trial.is_none() {
            return Err(refuse(
                names.static_trial,
                "a static trial is required (the subject file has neither [poses] nor [plug_in_gait]: the segments are calibrated from a static trial)".to_string(),
            ));
        }
        let static_frames = match static_frames {
            None => None,
            Some(Crop::Frames { first, last }) => Some([first, last]),
            Some(c @ Crop::Time { .. }) => {
                return Err(refuse(
                    names.static_frames,
                    format!("{c}: the static trial's frames are given as FIRST:LAST"),
                ));
            }
        };
        let paths: Vec<PathBuf> = trials
            .iter()
            .map(|t| t.source.path().to_path_buf())
            .collect();
        check_distinct_outputs(&paths)?;
        let bands = match bands {
            Bands::Config(c) => c,
            Bands::FromSubject => bands_for(&subject, None, None),
            Bands::Override { draws, seed } => bands_for(&subject, draws, seed),
        };
        if let Some(cfg) = &bands {
            if posed {
                return Err(refuse(
                    names.uncertainty,
                    format!(
                        "the Monte Carlo bands perturb markers and their static calibration, which an analysis with {} does not have",
                        source.table()
                    ),
                ));
            }
            cfg.validate(&subject_path)?;
        }
        Ok(Analysis {
            subject,
            subject_path,
            static_trial,
            static_frames,
            functional,
            trials,
            paths,
            options,
            bands,
        })
    }
}

/// The subject file's `[uncertainty]` with `draws` and `seed` over it; `None` without draws.
fn bands_for(
    subject: &SubjectFile,
    draws: Option<usize>,
    seed: Option<u64>,
) -> Option<UncertaintyConfig> {
    let mut cfg = subject.uncertainty.clone().unwrap_or_default();
    if let Some(n) = draws {
        cfg.draws = n;
    }
    if let Some(s) = seed {
        cfg.seed = s;
    }
    (cfg.draws > 0).then_some(cfg)
}

/// A validated request: the subject file with its overrides applied, ready to build the model
/// and run the trials.
#[derive(Debug, Clone)]
pub struct Analysis<'a> {
    subject: SubjectFile,
    subject_path: PathBuf,
    static_trial: Option<TrialSource<'a>>,
    static_frames: Option<[usize; 2]>,
    functional: Option<TrialSource<'a>>,
    trials: Vec<TrialInput<'a>>,
    paths: Vec<PathBuf>,
    options: TrialOptions,
    bands: Option<UncertaintyConfig>,
}

/// One trial's run: its result, and its Monte Carlo bands when the request asks for them.
#[derive(Debug, Clone)]
pub struct TrialRun {
    /// The analysis.
    pub result: TrialResult,
    /// The bands.
    pub bands: Option<UncertaintyResult>,
}

/// What [`TrialRun::write`] wrote: the summary, and the bands' summary and files.
#[derive(Debug, Clone)]
pub struct Written {
    /// The trial's JSON summary.
    pub summary: TrialSummary,
    /// The bands' summary and their files (`<trial>_mc.csv`, `_mc.json`).
    pub bands: Option<(UncertaintySummary, Vec<PathBuf>)>,
}

impl<'a> Analysis<'a> {
    /// The subject file, overrides applied.
    pub fn subject(&self) -> &SubjectFile {
        &self.subject
    }

    /// The trials' files (or the names their data carry), in order.
    pub fn trial_paths(&self) -> &[PathBuf] {
        &self.paths
    }

    /// The Monte Carlo configuration, if the run makes bands.
    pub fn bands(&self) -> Option<&UncertaintyConfig> {
        self.bands.as_ref()
    }

    /// Every input file of the run (subject, static or first trial, functional, probing
    /// trials, sensor files, trials): what no output may replace.
    pub fn inputs(&self) -> Vec<PathBuf> {
        let model_file = self
            .static_trial
            .map(|s| s.path())
            .unwrap_or(self.paths[0].as_path());
        crate::output::analyze_inputs(&self.subject, &self.subject_path, model_file, &self.paths)
    }

    /// Before anything is read or written: no output under `dir` (tables, `pages`, the bands'
    /// files) replaces an input, nor a file that is not a previous armdyn output; no input is
    /// a special file. `extra_inputs` (a study file) are inputs too.
    pub fn check_outputs(
        &self,
        dir: &Path,
        pages: bool,
        extra_inputs: &[PathBuf],
    ) -> Result<(), AnalyzeError> {
        let mut inputs = extra_inputs.to_vec();
        inputs.extend(self.inputs());
        crate::output::check_analyze_outputs(&inputs, dir, &self.paths, pages)?;
        if self.bands.is_some() {
            for t in &self.paths {
                let name = output_name(t);
                let (csv, json) = (
                    dir.join(format!("{name}_mc.csv")),
                    dir.join(format!("{name}_mc.json")),
                );
                crate::output::refuse_inputs_as_outputs(&inputs, &[csv.clone(), json.clone()])?;
                crate::output::refuse_foreign_files(&json, &[csv])?;
            }
        }
        crate::input::refuse_special_files(&inputs, "input")?;
        Ok(())
    }

    /// The subject's model: calibrated from the static trial, or for a subject posed from the
    /// trials built from the first trial's poses (its lengths).
    pub fn model(&self) -> Result<SubjectModel, AnalyzeError> {
        let Some(static_trial) = self.static_trial else {
            if self.subject.pose_source() == crate::subject::PoseSource::Model {
                return super::opensim_model::model_subject(&self.subject, &self.subject_path);
            }
            return poses::pose_subject(&self.subject, &self.subject_path, &self.paths[0]);
        };
        let mut input = match static_trial {
            TrialSource::File(p) => StaticTrial::file(p),
            TrialSource::Data { markers, .. } => StaticTrial::data(markers),
        };
        let read;
        match self.functional {
            Some(TrialSource::File(p)) => {
                read = MarkerData::read(p, self.subject.processing.point_units.as_deref())?;
                input = input.functional(&read);
            }
            Some(TrialSource::Data { markers, .. }) => input = input.functional(markers),
            None => {}
        }
        if let Some([first, last]) = self.static_frames {
            input = input.frames(first, last);
        }
        super::calibrate_subject(&self.subject, &self.subject_path, &input)
    }

    /// The number of trials.
    pub fn len(&self) -> usize {
        self.trials.len()
    }

    /// Whether there is no trial (never, once validated).
    pub fn is_empty(&self) -> bool {
        self.trials.is_empty()
    }

    /// Runs trial `i` on `model` (from [`Self::model`]): reads it once, analyses it, and makes
    /// its bands from the same data.
    pub fn run_trial(&self, model: &SubjectModel, i: usize) -> Result<TrialRun, AnalyzeError> {
        let t = &self.trials[i];
        let options = TrialOptions {
            crop: t.crop.or(self.options.crop),
            ..self.options
        };
        let read;
        let (markers, analogs) = match t.source {
            // Posed from the trial itself (no bands: validated).
            TrialSource::File(p) if model.subject.posed_from_trials() => {
                return Ok(TrialRun {
                    result: super::analyze_trial(model, p, &options)?,
                    bands: None,
                });
            }
            TrialSource::File(p) => {
                read = super::read_trial(model, p)?;
                (&read.0, &read.1)
            }
            TrialSource::Data { markers, analogs } => (markers, analogs),
        };
        let result = analyze_data(model, markers, analogs, &options)?;
        let bands = self
            .bands
            .as_ref()
            .map(|cfg| {
                super::uncertainty::uncertainty_bands(model, markers, analogs, &options, cfg)
            })
            .transpose()?;
        Ok(TrialRun { result, bands })
    }
}

/// What makes a trial's extra files (its HTML page, which the presentation crates build) from
/// the model, the result, its bands and its summary.
pub type Page =
    fn(&SubjectModel, &TrialResult, Option<&UncertaintyResult>, &TrialSummary) -> ExtraOutputs;

impl TrialRun {
    /// Writes the trial's tables, JSON summary and the files `page` makes (its HTML page),
    /// then the bands' files, into `dir`.
    pub fn write(
        &self,
        model: &SubjectModel,
        dir: &Path,
        page: Option<Page>,
    ) -> Result<Written, AnalyzeError> {
        let summary = super::write_outputs_with(model, &self.result, dir, |s| match page {
            Some(page) => page(model, &self.result, self.bands.as_ref(), s),
            None => Ok(Vec::new()),
        })?;
        let bands = self
            .bands
            .as_ref()
            .map(|b| {
                let files = super::uncertainty::write_uncertainty(b, dir)?;
                Ok::<_, AnalyzeError>((b.summary.clone(), files))
            })
            .transpose()?;
        Ok(Written { summary, bands })
    }
}

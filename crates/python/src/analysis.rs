//! Every call of the binding into `armdyn::analyze` and `armdyn::kinematics` is in this file,
//! so that a change of the analysis API is re-pointed here only: calibration, the analysis of
//! files and of in-memory arrays, the table columns, the JSON summary, the library writer,
//! and marker data to and from numpy (their errors reach Python as [`armdyn::Error`]).

use crate::convert::{AllocError, to_py, try_vec};
use crate::errors;
use armdyn::analyze::{
    self as an, AnalogChannels, AnalyzeError, AngleSequences, Crop, StaticTrial, SubjectModel,
    TrialOptions, TrialResult, TrialSummary,
};
use armdyn::kinematics::angles::JointAngles;
use armdyn::kinematics::markers::MarkerData;
use armdyn::model::Anatomical;
use armdyn::subject::LoadAxes;
use nalgebra::Vector3;
use numpy::ndarray::{Array2, Array3, ArrayView2, ArrayView3, Axis};
use numpy::{PyArray, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A trial as given from Python: a file, or an in-memory trial already in armdyn's layout.
enum Input<'a> {
    File(PathBuf),
    Data(&'a NativeData),
}

impl Input<'_> {
    /// As the library's trial run takes it.
    fn source(&self) -> an::run::TrialSource<'_> {
        match self {
            Input::File(p) => an::run::TrialSource::File(p),
            Input::Data(d) => an::run::TrialSource::Data {
                markers: &d.markers,
                analogs: &d.analogs,
            },
        }
    }
}

/// An in-memory trial in armdyn's own layout: the marker trajectories (per marker, per frame)
/// and the analog channels (channel after channel), converted once from numpy when
/// `armdyn.TrialData` is made, so `analyze` reads them as the Rust API does.
#[pyclass(module = "armdyn._armdyn", frozen)]
pub struct NativeData {
    markers: MarkerData,
    analogs: AnalogChannels,
}

#[pymethods]
impl NativeData {
    /// Converts (frames × markers × 3) points in metres and (channels × samples) analog
    /// channels, without the GIL.
    #[new]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (name, points, labels, rate, analogs, analog_labels, analog_rate, warnings, first_frame = 1))]
    fn new(
        py: Python<'_>,
        name: String,
        points: PyReadonlyArray3<'_, f64>,
        labels: Vec<String>,
        rate: f64,
        analogs: Option<PyReadonlyArray2<'_, f64>>,
        analog_labels: Vec<String>,
        analog_rate: f64,
        warnings: Vec<String>,
        first_frame: usize,
    ) -> PyResult<Self> {
        let p = points.as_array();
        let a = analogs.as_ref().map(|a| a.as_array());
        py.detach(|| -> Result<Self, AllocError> {
            let (positions, data) = rayon::join(|| positions(&p), || a.as_ref().map(flat));
            let (positions, data) = (positions?, data.transpose()?);
            Ok(NativeData {
                markers: MarkerData {
                    source: PathBuf::from(&name),
                    rate_hz: rate,
                    first_frame,
                    offset: 0,
                    // A recording read in Python (ezc3d, …) is on the C3D clock.
                    start_s: armdyn::kinematics::markers::c3d_start_s(first_frame, rate),
                    labels,
                    positions,
                    warnings,
                    vertical_hint: None,
                },
                analogs: match (a, data) {
                    (Some(a), Some(data)) => AnalogChannels {
                        rate_hz: analog_rate,
                        labels: analog_labels,
                        samples: a.shape()[1],
                        data,
                        prefiltered: false,
                        csv: None,
                    },
                    _ => AnalogChannels::default(),
                },
            })
        })
        .map_err(PyErr::from)
    }

    /// The trial's name (its outputs' name is the file stem of it).
    #[getter]
    fn name(&self) -> String {
        self.markers.source.display().to_string()
    }
}

/// Per-marker trajectories from (frames × markers × 3), one marker per task, allocated
/// fallibly (an array too large for the memory is a `MemoryError`, not an abort).
fn positions(p: &ArrayView3<'_, f64>) -> Result<Vec<Vec<Vector3<f64>>>, AllocError> {
    let (frames, markers) = (p.shape()[0], p.shape()[1]);
    let what = || format!("TrialData: {frames} frames × {markers} markers");
    (0..markers)
        .into_par_iter()
        .map(|i| {
            let mut v = try_vec(frames, &what)?;
            v.extend(
                p.index_axis(Axis(1), i)
                    .rows()
                    .into_iter()
                    .map(|r| Vector3::new(r[0], r[1], r[2])),
            );
            Ok(v)
        })
        .collect()
}

/// (channels × samples) as one flat array, channel after channel, allocated fallibly.
fn flat(a: &ArrayView2<'_, f64>) -> Result<Vec<f64>, AllocError> {
    let mut v = try_vec(a.len(), &|| {
        format!(
            "TrialData: {} analog channels × {} samples",
            a.shape()[0],
            a.shape()[1]
        )
    })?;
    match a.as_slice() {
        Some(s) => v.extend_from_slice(s),
        None => v.extend(a.iter().copied()),
    }
    Ok(v)
}

/// The Python objects behind an [`Input`]: a path or a `NativeData`.
enum Borrowed<'py> {
    File(PathBuf),
    Data(Bound<'py, NativeData>),
}

impl<'py> Borrowed<'py> {
    fn new(obj: &Bound<'py, PyAny>) -> PyResult<Self> {
        if let Ok(d) = obj.cast::<NativeData>() {
            return Ok(Borrowed::Data(d.clone()));
        }
        Ok(Borrowed::File(obj.extract()?))
    }

    fn input(&self) -> Input<'_> {
        match self {
            Borrowed::File(f) => Input::File(f.clone()),
            Borrowed::Data(d) => Input::Data(d.get()),
        }
    }
}

/// Options of `analyze` that override the subject file (as the command line's flags do).
pub struct Options {
    /// Joint → sequence name (`shoulder`, `elbow`, `wrist`, `sc`).
    pub sequences: Vec<(String, String)>,
    /// `distal`, `proximal`, `jcs` or `jcs-projection`.
    pub load_axes: Option<String>,
    /// The point unit for files without a known `POINT:UNITS`.
    pub units: Option<String>,
    /// Analyse only these frames (`"first-last"`, as the file counts them) or times
    /// (`"start-end"`, s): the command line's `--frames` / `--time`.
    pub crop: Option<(String, bool)>,
}

/// The arguments parsed by the library's own parsers (the command line's value parsers), as
/// a request's options and overrides.
fn options(py: Python<'_>, o: Options) -> PyResult<(TrialOptions, an::run::Overrides)> {
    let refuse = |key: &str, message: String| errors::argument(py, key, message);
    let mut seq = AngleSequences::default();
    for (joint, name) in &o.sequences {
        let target = match joint.as_str() {
            "shoulder" => &mut seq.shoulder,
            "elbow" => &mut seq.elbow,
            "wrist" => &mut seq.wrist,
            "sc" => &mut seq.sc,
            other => {
                return Err(refuse(
                    "sequences",
                    format!("'{other}' is not shoulder, elbow, wrist or sc"),
                ));
            }
        };
        *target = name
            .parse::<armdyn::rotation::Sequence>()
            .map_err(|e| refuse(&format!("{joint}_sequence"), e.to_string()))?;
    }
    let load_axes = o
        .load_axes
        .map(|axes| axes.parse::<LoadAxes>())
        .transpose()
        .map_err(|m| refuse("load_axes", m))?;
    let crop = match &o.crop {
        Some((text, time)) => Some(
            Crop::parse(text, *time)
                .map_err(|m| refuse(if *time { "time" } else { "frames" }, m))?,
        ),
        None => None,
    };
    Ok((
        TrialOptions {
            sequences: seq,
            crop,
            keep_poses: false,
        },
        an::run::Overrides {
            load_axes,
            point_units: o.units,
            ..Default::default()
        },
    ))
}

/// Where the values of one table column come from.
enum Source<'a> {
    Time(&'a [f64]),
    /// The file's frame numbers.
    Frame(&'a armdyn::kinematics::markers::Timeline),
    /// An angle series and its component index (radians; written in degrees).
    Angle(&'a JointAngles, usize),
    /// A load series (lab axes) and its component.
    Load(&'a [Vector3<f64>], usize),
    /// A load series (anatomical axes) and its component: 0 fe, 1 aa, 2 rot.
    Anatomical(&'a [Anatomical], usize),
}

/// The source of every column of [`an::columns`], in its order, or `None` if this binding's
/// reading of the column layout (docs/conventions.md §8) disagrees with the library's names (then the
/// library's row filler is used).
fn sources<'a>(result: &'a TrialResult, names: &[String]) -> Option<Vec<Source<'a>>> {
    use armdyn::kinematics::angles::component_names;
    use armdyn::model::Joint;
    use armdyn::output::{LOAD_COMPONENTS, column_name};
    let mut cols = vec![
        ("time_s".to_string(), Source::Time(&result.time_s)),
        ("frame".to_string(), Source::Frame(&result.timeline)),
    ];
    for arm in &result.arms {
        let joints = [
            (Joint::Sternoclavicular, arm.sc.as_ref()),
            (Joint::Shoulder, arm.shoulder.as_ref()),
            (Joint::Elbow, Some(&arm.elbow)),
            (Joint::Wrist, arm.wrist.as_ref()),
        ];
        for (joint, angles) in joints {
            let Some(a) = angles else { continue };
            let names = component_names(a.sequence);
            let written = if a.sequence.is_euler() {
                names
            } else {
                ["fe", "aa", "rot"]
            };
            for w in written {
                let i = names.iter().position(|n| *n == w)?;
                cols.push((
                    column_name(arm.side, joint, "angle", w, "deg"),
                    Source::Angle(a, i),
                ));
            }
        }
        let l = &arm.loads;
        for (joint, j) in [
            (Joint::Shoulder, &l.shoulder),
            (Joint::Elbow, &l.elbow),
            (Joint::Wrist, &l.wrist),
        ] {
            for (q, unit, lab, anat) in [
                ("force", "N", &j.lab.force, &j.anatomical.force),
                ("moment", "Nm", &j.lab.moment, &j.anatomical.moment),
            ] {
                for (c, comp) in LOAD_COMPONENTS.iter().enumerate() {
                    let src = if c < 3 {
                        Source::Load(lab, c)
                    } else {
                        Source::Anatomical(anat, c - 3)
                    };
                    cols.push((column_name(arm.side, joint, q, comp, unit), src));
                }
            }
        }
    }
    let ok = cols.len() == names.len() && cols.iter().zip(names).all(|((a, _), b)| a == b);
    ok.then(|| cols.into_iter().map(|(_, s)| s).collect())
}

/// min, max, peak |value| and count of the finite values of a column.
type Range = (f64, f64, f64, usize);

fn range(col: &[f64]) -> Range {
    col.iter().filter(|v| v.is_finite()).fold(
        (f64::INFINITY, f64::NEG_INFINITY, 0.0f64, 0usize),
        |a, &v| (a.0.min(v), a.1.max(v), a.2.max(v.abs()), a.3 + 1),
    )
}

/// A trial's table in the CSV's column order: the names, the values column after column
/// (columns × frames) and each column's range, filled one column per task.
fn table(result: &TrialResult) -> (Vec<String>, Vec<f64>, Vec<Range>) {
    let names = an::columns(result);
    let n = result.time_s.len();
    let w = names.len();
    let mut data = vec![0.0; n * w];
    if n == 0 {
        return (names, data, vec![range(&[]); w]);
    }
    let ranges = match sources(result, &names) {
        Some(src) => data
            .par_chunks_mut(n)
            .zip(src.par_iter())
            .map(|(col, s)| {
                match *s {
                    Source::Time(t) => col.copy_from_slice(t),
                    Source::Frame(tl) => {
                        for (k, x) in col.iter_mut().enumerate() {
                            *x = tl.frame_number(k) as f64;
                        }
                    }
                    Source::Angle(a, i) => {
                        for (x, v) in col.iter_mut().zip(&a.angles) {
                            *x = v[i].to_degrees();
                        }
                    }
                    Source::Load(l, i) => {
                        for (x, v) in col.iter_mut().zip(l.iter()) {
                            *x = v[i];
                        }
                    }
                    Source::Anatomical(l, i) => {
                        for (x, v) in col.iter_mut().zip(l.iter()) {
                            *x = [v.fe, v.aa, v.rot][i];
                        }
                    }
                }
                range(col)
            })
            .collect(),
        None => {
            let rows = an::TableRows::new(result);
            let mut row = Vec::with_capacity(w);
            for k in 0..n {
                row.clear();
                rows.fill(k, &mut row);
                for (c, v) in row.iter().enumerate() {
                    data[c * n + k] = *v;
                }
            }
            data.chunks(n).map(range).collect()
        }
    };
    (names, data, ranges)
}

/// The JSON summary `write_outputs` writes, from the table's column ranges.
fn summary(
    model: &SubjectModel,
    result: &TrialResult,
    cols: &[String],
    ranges: &[Range],
) -> TrialSummary {
    an::summarize(model, result, cols, ranges)
}

/// An analysed trial kept for [`NativeTrial::write`] (the library's own writer).
#[pyclass(module = "armdyn._armdyn", frozen)]
pub struct NativeTrial {
    model: Arc<SubjectModel>,
    result: TrialResult,
}

#[pymethods]
impl NativeTrial {
    /// Writes `<name>.csv`, `<name>.sto` and `<name>.json` into `dir` (created if needed) with
    /// the command line's writer; returns the JSON summary as a dict.
    fn write<'py>(&self, py: Python<'py>, dir: PathBuf) -> PyResult<Bound<'py, PyAny>> {
        let r = py.detach(|| {
            std::fs::create_dir_all(&dir).map_err(|source| AnalyzeError::Io {
                path: dir.clone(),
                source,
            })?;
            an::write_outputs(&self.model, &self.result, &dir)
        });
        match r {
            Ok(s) => to_py(py, &s),
            Err(e) => Err(errors::py_err(py, e)),
        }
    }
}

/// `armdyn.analyze`: one trial run of the library ([`an::run::AnalysisRequest`], its rules
/// and messages the command line's): calibrates on the static trial (or, for a subject posed
/// from the trials, builds the model from the first trial's poses, `static_trial` being
/// `None`), then analyses every trial in parallel without the GIL. Returns the calibration
/// warnings and, per trial, a dict of its name, file, column names, values (frames ×
/// columns), JSON summary, the Monte Carlo bands' summary (`[uncertainty] draws`, else
/// `None`) and the native result.
#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (subject, static_trial, trials, functional = None, sequences = Vec::new(), load_axes = None, units = None, crop = None, static_frames = None))]
pub fn analyze<'py>(
    py: Python<'py>,
    subject: &crate::subject::Subject,
    static_trial: Option<Bound<'py, PyAny>>,
    trials: Vec<Bound<'py, PyAny>>,
    functional: Option<Bound<'py, PyAny>>,
    sequences: Vec<(String, String)>,
    load_axes: Option<String>,
    units: Option<String>,
    crop: Option<(String, bool)>,
    static_frames: Option<(usize, usize)>,
) -> PyResult<(Bound<'py, PyAny>, Vec<Bound<'py, PyDict>>)> {
    use an::run::{AnalysisRequest, ArgNames, TrialInput};
    let (trial_options, overrides) = options(
        py,
        Options {
            sequences,
            load_axes,
            units,
            crop,
        },
    )?;
    let static_b = static_trial.as_ref().map(Borrowed::new).transpose()?;
    let functional_b = functional.as_ref().map(Borrowed::new).transpose()?;
    let trial_b = trials
        .iter()
        .map(Borrowed::new)
        .collect::<PyResult<Vec<_>>>()?;
    let static_frames = static_frames
        .map(|(first, last)| Crop::frames(first, last))
        .transpose()
        .map_err(|m| errors::argument(py, "static_frames", m))?;
    let static_in = static_b.as_ref().map(|b| b.input());
    let functional_in = functional_b.as_ref().map(|b| b.input());
    let inputs: Vec<Input<'_>> = trial_b.iter().map(|b| b.input()).collect();
    let mut request = AnalysisRequest::new(subject.file.clone(), &subject.path, ArgNames::PYTHON);
    request.static_trial = static_in.as_ref().map(Input::source);
    request.functional = functional_in.as_ref().map(Input::source);
    request.static_frames = static_frames;
    request.trials = inputs
        .iter()
        .map(|t| TrialInput {
            source: t.source(),
            crop: None,
        })
        .collect();
    request.options = trial_options;
    request.overrides = overrides;
    let out = py.detach(|| -> Result<_, AnalyzeError> {
        let analysis = request.validate()?;
        let model = Arc::new(analysis.model()?);
        let results: Vec<Result<_, AnalyzeError>> = (0..analysis.len())
            .into_par_iter()
            .map(|i| {
                let run = analysis.run_trial(&model, i)?;
                let (cols, data, ranges) = table(&run.result);
                let s = summary(&model, &run.result, &cols, &ranges);
                Ok((run, cols, data, s))
            })
            .collect();
        Ok((model, results))
    });
    let (model, results) = out.map_err(|e| errors::py_err(py, e))?;
    let mut dicts = Vec::with_capacity(results.len());
    for r in results {
        let (run, cols, data, s) = r.map_err(|e| errors::py_err(py, e))?;
        let result = run.result;
        let d = PyDict::new(py);
        let n = result.time_s.len();
        d.set_item("name", &result.name)?;
        d.set_item("file", result.file.display().to_string())?;
        let w = cols.len();
        // Columns × frames, seen as frames × columns (each column contiguous).
        let values = Array2::from_shape_vec((w, n), data)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?
            .reversed_axes();
        d.set_item("column_names", cols)?;
        d.set_item("values", PyArray::from_owned_array(py, values))?;
        d.set_item("summary", to_py(py, &s)?)?;
        let bands = run
            .bands
            .as_ref()
            .map(|b| to_py(py, &b.summary))
            .transpose()?;
        d.set_item("uncertainty", bands)?;
        d.set_item(
            "native",
            Py::new(
                py,
                NativeTrial {
                    model: model.clone(),
                    result,
                },
            )?,
        )?;
        dicts.push(d);
    }
    Ok((to_py(py, &model.warnings)?, dicts))
}

/// In-memory marker data (and analog channels) as `armdyn.TrialData`'s parts:
/// `(native, name, points, labels, rate, analogs | None, analog_labels, analog_rate, warnings)`,
/// the native trial taking the data over and the arrays a copy for Python.
pub fn marker_data_to_py(
    py: Python<'_>,
    markers: MarkerData,
    analogs: AnalogChannels,
) -> PyResult<Bound<'_, PyTuple>> {
    let (f, n) = (markers.frame_count(), markers.positions.len());
    let mut xyz = Array3::<f64>::zeros((f, n, 3));
    for (i, p) in markers.positions.iter().enumerate() {
        for (k, v) in p.iter().enumerate() {
            for c in 0..3 {
                xyz[[k, i, c]] = v[c];
            }
        }
    }
    let a = if analogs.labels.is_empty() {
        None
    } else {
        let arr = Array2::from_shape_vec(
            (analogs.labels.len(), analogs.samples),
            analogs.data.clone(),
        )
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        Some(PyArray::from_owned_array(py, arr))
    };
    let fields = (
        markers.source.display().to_string(),
        PyArray::from_owned_array(py, xyz),
        markers.labels.clone(),
        markers.rate_hz,
        a,
        analogs.labels.clone(),
        analogs.rate_hz,
        markers.warnings.clone(),
        markers.first_frame,
    );
    let native = Py::new(py, NativeData { markers, analogs })?;
    (
        native, fields.0, fields.1, fields.2, fields.3, fields.4, fields.5, fields.6, fields.7,
        fields.8,
    )
        .into_pyobject(py)
}

/// The Rust side of the benchmark, timed inside this module (same build, same thread pool):
/// the virtual lab of a configuration in memory, and [`RustBench::run`], one run of
/// calibration + analysis exactly as `crates/armdyn/benches/analyze.rs` measures them.
#[pyclass(module = "armdyn._armdyn", frozen)]
pub struct RustBench {
    lab: armdyn::synth::VirtualLab,
}

#[pymethods]
impl RustBench {
    /// The virtual lab of `config` (TOML text).
    #[new]
    fn new(py: Python<'_>, config: &str) -> PyResult<Self> {
        let path = Path::new("<bench>");
        let cfg: armdyn::synth::SynthConfig = toml::from_str(config)
            .map_err(|e| errors::py_err(py, armdyn::subject::ConfigError::from_toml(path, &e)))?;
        let lab = armdyn::synth::virtual_lab(&cfg, path).map_err(|e| errors::py_err(py, e))?;
        Ok(RustBench { lab })
    }

    /// Frames of the dynamic trial.
    #[getter]
    fn frames(&self) -> usize {
        self.lab.dynamic_markers.frame_count()
    }

    /// Seconds of one calibration + in-memory analysis (the result is dropped untimed).
    fn run(&self, py: Python<'_>) -> PyResult<f64> {
        let lab = &self.lab;
        let r = py.detach(|| -> Result<(f64, TrialResult), AnalyzeError> {
            let t0 = std::time::Instant::now();
            let model = an::calibrate_subject(
                &lab.subject,
                Path::new("subject.toml"),
                &StaticTrial::data(&lab.static_markers),
            )?;
            let r = an::analyze_data(
                &model,
                &lab.dynamic_markers,
                &lab.analogs,
                &TrialOptions::default(),
            )?;
            Ok((t0.elapsed().as_secs_f64(), r))
        });
        r.map(|(t, _)| t).map_err(|e| errors::py_err(py, e))
    }
}

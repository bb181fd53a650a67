//! Every call of the binding into `armdyn::analyze` and `armdyn::kinematics` is in this file,
//! so that a change of the analysis API is re-pointed here only: calibration, the analysis of
//! files and of in-memory arrays, the table columns, the JSON summary, the library writer,
//! marker data to and from numpy, and the mapping of their errors to Python exceptions.

use crate::convert::to_py;
use crate::errors::{self, Attr, one_line, raise};
use armdyn::analyze::{
    self as an, AnalogChannels, AnalyzeError, AngleSequences, ColumnSummary, SubjectModel,
    TrialResult, TrialSummary,
};
use armdyn::kinematics::KinematicsError;
use armdyn::kinematics::markers::{MarkerData, MarkerError};
use armdyn::subject::{LoadAxes, SubjectFile};
use nalgebra::Vector3;
use numpy::ndarray::{Array2, Array3, ArrayView2, ArrayView3, Axis};
use numpy::{PyArray, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A trial as given from Python: a file, or arrays (borrowed from numpy while the analysis
/// runs without the GIL).
enum Input<'a> {
    File(PathBuf),
    Data(DataRef<'a>),
}

/// In-memory marker (and analog) arrays.
struct DataRef<'a> {
    name: String,
    points: ArrayView3<'a, f64>,
    labels: Vec<String>,
    rate_hz: f64,
    analogs: Option<ArrayView2<'a, f64>>,
    analog_labels: Vec<String>,
    analog_rate_hz: f64,
    warnings: Vec<String>,
}

/// The numpy borrows behind an [`Input`].
struct Borrowed<'py> {
    file: Option<PathBuf>,
    tuple: Option<(
        String,
        PyReadonlyArray3<'py, f64>,
        Vec<String>,
        f64,
        Option<PyReadonlyArray2<'py, f64>>,
        Vec<String>,
        f64,
        Vec<String>,
    )>,
}

impl<'py> Borrowed<'py> {
    /// A path (`str`) or the tuple `armdyn.TrialData._native()` makes:
    /// `(name, points, labels, rate, analogs | None, analog_labels, analog_rate, warnings)`.
    fn new(obj: &Bound<'py, PyAny>) -> PyResult<Self> {
        if let Ok(t) = obj.cast::<PyTuple>() {
            return Ok(Borrowed {
                file: None,
                tuple: Some(t.extract()?),
            });
        }
        Ok(Borrowed {
            file: Some(obj.extract()?),
            tuple: None,
        })
    }

    fn input(&self) -> Input<'_> {
        match (&self.file, &self.tuple) {
            (Some(f), _) => Input::File(f.clone()),
            (None, Some((name, p, labels, rate, a, al, ar, w))) => Input::Data(DataRef {
                name: name.clone(),
                points: p.as_array(),
                labels: labels.clone(),
                rate_hz: *rate,
                analogs: a.as_ref().map(|a| a.as_array()),
                analog_labels: al.clone(),
                analog_rate_hz: *ar,
                warnings: w.clone(),
            }),
            (None, None) => Input::File(PathBuf::new()),
        }
    }
}

/// Marker data from (frames × markers × 3) arrays in metres, one marker per thread task.
fn marker_data(d: &DataRef<'_>) -> MarkerData {
    let positions = (0..d.points.shape()[1])
        .into_par_iter()
        .map(|i| {
            d.points
                .index_axis(Axis(1), i)
                .rows()
                .into_iter()
                .map(|r| Vector3::new(r[0], r[1], r[2]))
                .collect()
        })
        .collect();
    MarkerData {
        source: PathBuf::from(&d.name),
        rate_hz: d.rate_hz,
        labels: d.labels.clone(),
        positions,
        warnings: d.warnings.clone(),
    }
}

fn analog_channels(d: &DataRef<'_>) -> AnalogChannels {
    match &d.analogs {
        Some(a) => AnalogChannels {
            rate_hz: d.analog_rate_hz,
            labels: d.analog_labels.clone(),
            samples: a.shape()[1],
            data: match a.as_slice() {
                Some(s) => s.to_vec(),
                None => a.iter().copied().collect(),
            },
            prefiltered: false,
        },
        None => AnalogChannels::default(),
    }
}

fn markers_of(input: &Input<'_>, units: Option<&str>) -> Result<MarkerData, AnalyzeError> {
    match input {
        Input::File(p) => Ok(MarkerData::from_file_with(p, units)?),
        Input::Data(d) => Ok(marker_data(d)),
    }
}

/// Options of `analyze` that override the subject file (as the command line's flags do).
pub struct Options {
    /// Joint → sequence name (`shoulder`, `elbow`, `wrist`, `sc`).
    pub sequences: Vec<(String, String)>,
    /// `distal`, `proximal` or `jcs`.
    pub load_axes: Option<String>,
    /// The point unit for files without a known `POINT:UNITS`.
    pub units: Option<String>,
}

fn options(py: Python<'_>, subject: &mut SubjectFile, o: &Options) -> PyResult<AngleSequences> {
    let mut seq = AngleSequences::default();
    for (joint, name) in &o.sequences {
        let parsed = name.parse::<armdyn::rotation::Sequence>().map_err(|e| {
            raise(
                py,
                "ConfigError",
                format!("{joint}_sequence: {e}"),
                vec![("key", Attr::from(format!("{joint}_sequence").as_str()))],
            )
        });
        let target = match joint.as_str() {
            "shoulder" => &mut seq.shoulder,
            "elbow" => &mut seq.elbow,
            "wrist" => &mut seq.wrist,
            "sc" => &mut seq.sc,
            other => {
                return Err(raise(
                    py,
                    "ConfigError",
                    format!("sequences: '{other}' is not shoulder, elbow, wrist or sc"),
                    vec![("key", "sequences".into())],
                ));
            }
        };
        *target = parsed?;
    }
    if let Some(axes) = &o.load_axes {
        subject.processing.load_axes = match axes.as_str() {
            "distal" => LoadAxes::Distal,
            "proximal" => LoadAxes::Proximal,
            "jcs" => LoadAxes::Jcs,
            other => {
                return Err(raise(
                    py,
                    "ConfigError",
                    format!("load_axes: '{other}' is not distal, proximal or jcs"),
                    vec![("key", "load_axes".into())],
                ));
            }
        };
    }
    if let Some(u) = &o.units {
        if armdyn_c3d::units_to_metres(u).is_none() {
            return Err(raise(
                py,
                "ConfigError",
                format!("units: unknown unit '{u}' (mm, cm or m)"),
                vec![("key", "units".into())],
            ));
        }
        subject.processing.point_units = Some(u.clone());
    }
    Ok(seq)
}

/// Calibrates from the static trial (and the functional trial of `shoulder_centre = "score"`:
/// given, or the subject file's `[processing] functional_trial`).
fn calibrate(
    subject: &SubjectFile,
    subject_path: &Path,
    static_trial: &Input<'_>,
    functional: Option<&Input<'_>>,
) -> Result<SubjectModel, AnalyzeError> {
    let units = subject.processing.point_units.as_deref();
    if let (Input::File(p), None) = (static_trial, functional) {
        return an::calibrate_subject(subject, subject_path, p);
    }
    let markers = markers_of(static_trial, units)?;
    let functional = match functional {
        Some(f) => Some(markers_of(f, units)?),
        None => match &subject.processing.functional_trial {
            Some(f) => {
                let p = subject_path.parent().unwrap_or(Path::new(".")).join(f);
                Some(MarkerData::from_file_with(&p, units)?)
            }
            None => None,
        },
    };
    an::calibrate_subject_functional(subject, subject_path, &markers, functional.as_ref())
}

fn analyze_one(
    model: &SubjectModel,
    trial: &Input<'_>,
    seq: &AngleSequences,
) -> Result<TrialResult, AnalyzeError> {
    match trial {
        Input::File(p) => an::analyze_trial(model, p, seq),
        Input::Data(d) => {
            let (markers, analogs) = rayon::join(|| marker_data(d), || analog_channels(d));
            an::analyze_data(model, &markers, &analogs, seq)
        }
    }
}

/// A trial's table in the CSV's column order: (names, frames × columns values, row-major).
fn table(result: &TrialResult) -> (Vec<String>, Vec<f64>) {
    const BLOCK: usize = 2048;
    let cols = an::columns(result);
    let w = cols.len();
    let n = result.time_s.len();
    let rows = an::TableRows::new(result);
    let mut data = vec![0.0; n * w];
    if w > 0 {
        data.par_chunks_mut(w * BLOCK)
            .enumerate()
            .for_each(|(b, chunk)| {
                let mut row = Vec::with_capacity(w);
                for (j, out) in chunk.chunks_mut(w).enumerate() {
                    row.clear();
                    rows.fill(b * BLOCK + j, &mut row);
                    out.copy_from_slice(&row);
                }
            });
    }
    (cols, data)
}

/// The JSON summary `write_outputs` writes, from the table's values.
fn summary(
    model: &SubjectModel,
    result: &TrialResult,
    cols: &[String],
    data: &[f64],
) -> TrialSummary {
    let w = cols.len();
    let mut acc = vec![(f64::INFINITY, f64::NEG_INFINITY, 0.0f64, 0usize); w];
    for row in data.chunks(w.max(1)) {
        for (a, &v) in acc.iter_mut().zip(row) {
            if v.is_finite() {
                *a = (a.0.min(v), a.1.max(v), a.2.max(v.abs()), a.3 + 1);
            }
        }
    }
    let n = result.time_s.len();
    TrialSummary {
        trial: result.name.clone(),
        file: result.file.display().to_string(),
        frames: n,
        rate_hz: if n > 1 {
            1.0 / (result.time_s[1] - result.time_s[0])
        } else {
            0.0
        },
        subject: model.subject.id.clone(),
        bsp: model.subject.bsp.to_string(),
        lowpass_hz: model.subject.processing.lowpass_hz,
        load_axes: model.subject.processing.load_axes,
        columns: cols
            .iter()
            .zip(&acc)
            .skip(1)
            .map(|(c, &(min, max, peak_abs, valid_frames))| ColumnSummary {
                column: c.clone(),
                min,
                max,
                peak_abs,
                valid_frames,
            })
            .collect(),
        segments: result
            .arms
            .iter()
            .flat_map(|a| a.quality.iter().cloned())
            .collect(),
        suggested_lowpass_hz: result.arms.iter().map(|a| a.suggested_lowpass_hz).collect(),
        warnings: model
            .warnings
            .iter()
            .chain(&result.warnings)
            .cloned()
            .collect(),
    }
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
            Err(e) => Err(error(py, &e)),
        }
    }
}

/// `armdyn.analyze`: calibrates on the static trial, then analyses every trial in parallel
/// without the GIL. Returns the calibration warnings and, per trial, a dict of its name,
/// file, column names, values (frames × columns), JSON summary and the native result.
#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (subject, static_trial, trials, functional = None, sequences = Vec::new(), load_axes = None, units = None))]
pub fn analyze<'py>(
    py: Python<'py>,
    subject: &crate::subject::Subject,
    static_trial: &Bound<'py, PyAny>,
    trials: Vec<Bound<'py, PyAny>>,
    functional: Option<Bound<'py, PyAny>>,
    sequences: Vec<(String, String)>,
    load_axes: Option<String>,
    units: Option<String>,
) -> PyResult<(Vec<String>, Vec<Bound<'py, PyDict>>)> {
    let mut file = subject.file.clone();
    let seq = options(
        py,
        &mut file,
        &Options {
            sequences,
            load_axes,
            units,
        },
    )?;
    let static_b = Borrowed::new(static_trial)?;
    let functional_b = functional.as_ref().map(Borrowed::new).transpose()?;
    let trial_b = trials
        .iter()
        .map(Borrowed::new)
        .collect::<PyResult<Vec<_>>>()?;
    let paths: Vec<PathBuf> = trial_b
        .iter()
        .map(|b| match b.input() {
            Input::File(p) => p,
            Input::Data(d) => PathBuf::from(d.name),
        })
        .collect();
    let subject_path = subject.path.clone();
    let out = {
        let static_in = static_b.input();
        let functional_in = functional_b.as_ref().map(|b| b.input());
        let inputs: Vec<Input<'_>> = trial_b.iter().map(|b| b.input()).collect();
        py.detach(|| -> Result<_, AnalyzeError> {
            an::check_distinct_outputs(&paths)?;
            let model = Arc::new(calibrate(
                &file,
                &subject_path,
                &static_in,
                functional_in.as_ref(),
            )?);
            let results: Vec<Result<_, AnalyzeError>> = inputs
                .par_iter()
                .map(|t| {
                    let r = analyze_one(&model, t, &seq)?;
                    let (cols, data) = table(&r);
                    let s = summary(&model, &r, &cols, &data);
                    Ok((r, cols, data, s))
                })
                .collect();
            Ok((model, results))
        })
    };
    let (model, results) = out.map_err(|e| error(py, &e))?;
    let mut dicts = Vec::with_capacity(results.len());
    for r in results {
        let (result, cols, data, s) = r.map_err(|e| error(py, &e))?;
        let d = PyDict::new(py);
        let n = result.time_s.len();
        d.set_item("name", &result.name)?;
        d.set_item("file", result.file.display().to_string())?;
        let w = cols.len();
        let values = Array2::from_shape_vec((n, w), data)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        d.set_item("column_names", cols)?;
        d.set_item("values", PyArray::from_owned_array(py, values))?;
        d.set_item("calibration_warnings", model.warnings.len())?;
        d.set_item("summary", to_py(py, &s)?)?;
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
    Ok((model.warnings.clone(), dicts))
}

/// Marker data (and analog channels) as the tuple of `armdyn.TrialData`:
/// `(name, points, labels, rate, analogs | None, analog_labels, analog_rate, warnings)`.
pub fn marker_data_to_py<'py>(
    py: Python<'py>,
    m: &MarkerData,
    analogs: Option<&AnalogChannels>,
) -> PyResult<Bound<'py, PyTuple>> {
    let (f, n) = (m.frame_count(), m.positions.len());
    let mut xyz = Array3::<f64>::zeros((f, n, 3));
    for (i, p) in m.positions.iter().enumerate() {
        for (k, v) in p.iter().enumerate() {
            for c in 0..3 {
                xyz[[k, i, c]] = v[c];
            }
        }
    }
    let (a, labels, rate) = match analogs {
        Some(a) if !a.labels.is_empty() => {
            let arr = Array2::from_shape_vec((a.labels.len(), a.samples), a.data.clone())
                .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
            (
                Some(PyArray::from_owned_array(py, arr)),
                a.labels.clone(),
                a.rate_hz,
            )
        }
        _ => (None, Vec::new(), 0.0),
    };
    (
        m.source.display().to_string(),
        PyArray::from_owned_array(py, xyz),
        m.labels.clone(),
        m.rate_hz,
        a,
        labels,
        rate,
        m.warnings.clone(),
    )
        .into_pyobject(py)
}

/// An analysis error as its Python exception.
pub fn error(py: Python<'_>, e: &AnalyzeError) -> PyErr {
    error_with(py, e, one_line(e))
}

/// As [`error`], with the line to show.
pub fn error_with(py: Python<'_>, e: &AnalyzeError, message: String) -> PyErr {
    match e {
        AnalyzeError::Markers(m) => marker_error(py, m, message),
        AnalyzeError::Kinematics(k) => kinematics_error(py, k, message),
        AnalyzeError::Config(c) => raise(
            py,
            "ConfigError",
            message,
            vec![
                ("file", c.file.as_path().into()),
                ("key", c.key.as_str().into()),
            ],
        ),
        AnalyzeError::Sensor { file, .. } => raise(
            py,
            "SensorError",
            message,
            vec![("file", file.as_path().into())],
        ),
        AnalyzeError::Io { path, source } => errors::io(py, path, source, message),
        AnalyzeError::Dynamics(_) => raise(py, "AnalysisError", message, vec![]),
        AnalyzeError::SameOutput { second, .. } => raise(
            py,
            "AnalysisError",
            message,
            vec![("file", second.as_path().into())],
        ),
    }
}

fn marker_error(py: Python<'_>, e: &MarkerError, message: String) -> PyErr {
    match e {
        MarkerError::C3d(c) => errors::c3d_with(py, c, message),
        MarkerError::UnknownUnits { file, units } => raise(
            py,
            "MarkerError",
            message,
            vec![
                ("file", file.as_path().into()),
                ("key", "point_units".into()),
                ("units", units.as_str().into()),
            ],
        ),
        MarkerError::NoRate { file } => raise(
            py,
            "MarkerError",
            message,
            vec![("file", file.as_path().into())],
        ),
        MarkerError::Io { file, source } => errors::io(py, file, source, message),
        MarkerError::Trc { file, line, .. } => raise(
            py,
            "MarkerError",
            message,
            vec![("file", file.as_path().into()), ("line", (*line).into())],
        ),
    }
}

fn kinematics_error(py: Python<'_>, e: &KinematicsError, message: String) -> PyErr {
    match e {
        KinematicsError::MissingLandmark {
            landmark,
            label,
            file,
        } => raise(
            py,
            "KinematicsError",
            message,
            vec![
                ("file", file.as_path().into()),
                ("landmark", landmark.as_str().into()),
                ("label", label.as_str().into()),
            ],
        ),
        KinematicsError::TooFewMarkers { file, .. } | KinematicsError::Processing { file, .. } => {
            raise(
                py,
                "KinematicsError",
                message,
                vec![("file", file.as_path().into())],
            )
        }
        KinematicsError::Frame(f) => raise(
            py,
            "KinematicsError",
            message,
            vec![("segment", f.segment.into())],
        ),
    }
}

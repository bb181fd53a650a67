//! `read_c3d`: a C3D file as numpy arrays, zero-copy where the layout allows.

use crate::{convert, errors};
use numpy::PyArray;
use numpy::ndarray::{Array1, Array2, Array3, IxDyn, ShapeBuilder};
use pyo3::IntoPyObjectExt;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// Reads a C3D file into a dict of plain values and numpy arrays (wrapped by `armdyn.C3d`).
///
/// The samples move into numpy without a copy: points are the reader's per-marker,
/// per-coordinate arrays seen as (frames × markers × 3) through strides; analogs are
/// (channels × samples) as stored; residuals (frames × markers) likewise.
#[pyfunction]
#[pyo3(signature = (path, strict = false, units = None))]
pub fn read_c3d<'py>(
    py: Python<'py>,
    path: PathBuf,
    strict: bool,
    units: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    if let Some(u) = &units {
        errors::units_arg(py, u)?;
    }
    let opts = armdyn_c3d::ReadOptions {
        strict,
        point_units: units,
    };
    let read = py.detach(|| {
        armdyn_c3d::read_file(&path, &opts).map(|mut c3d| {
            // Points to metres in place (NaN stays NaN).
            if let Some(k) = c3d.points.to_metres
                && k != 1.0
            {
                c3d.points.xyz.iter_mut().for_each(|v| *v *= k);
            }
            c3d
        })
    });
    let c3d = read.map_err(|e| errors::py_err(py, e))?;
    let d = PyDict::new(py);
    let armdyn_c3d::C3d {
        header,
        parameters,
        points,
        analogs,
        events,
        force_platforms,
        warnings,
        rotations: _,
    } = c3d;
    let (m, f) = (points.count(), points.frame_count);
    d.set_item("path", path.display().to_string())?;
    d.set_item("labels", &points.labels)?;
    d.set_item("descriptions", &points.descriptions)?;
    d.set_item("point_rate", points.rate_hz)?;
    d.set_item("first_frame", points.first_frame)?;
    d.set_item("point_units", &points.units)?;
    d.set_item("to_metres", points.to_metres)?;
    d.set_item("point_scale", points.scale)?;
    let shape_err = |e: numpy::ndarray::ShapeError| {
        pyo3::exceptions::PyRuntimeError::new_err(format!("C3D arrays: {e}"))
    };
    if points.xyz.len() == m * 3 * f {
        let xyz = Array3::from_shape_vec((m, 3, f), points.xyz)
            .map_err(shape_err)?
            .permuted_axes([2, 0, 1]);
        d.set_item("points", PyArray::from_owned_array(py, xyz))?;
    } else {
        d.set_item(
            "points",
            PyArray::from_owned_array(py, Array3::<f64>::zeros((f, m, 3))),
        )?;
    }
    let residuals = if points.residual.len() == m * f {
        Array2::from_shape_vec((m, f), points.residual)
            .map_err(shape_err)?
            .reversed_axes()
    } else {
        Array2::from_elem((f, m), -1.0f32)
    };
    d.set_item("residuals", PyArray::from_owned_array(py, residuals))?;
    let masks = if points.camera_mask.len() == m * f {
        Array2::from_shape_vec((m, f), points.camera_mask)
            .map_err(shape_err)?
            .reversed_axes()
    } else {
        Array2::zeros((f, m))
    };
    d.set_item("camera_masks", PyArray::from_owned_array(py, masks))?;
    let (c, s) = (analogs.count(), analogs.samples_per_channel());
    let layout_rate = points.rate_hz * analogs.samples_per_frame as f64;
    d.set_item("analog_labels", &analogs.labels)?;
    d.set_item("analog_descriptions", &analogs.descriptions)?;
    d.set_item("analog_units", &analogs.units)?;
    d.set_item("analog_rate", analogs.rate_hz)?;
    d.set_item(
        "analog_layout_rate",
        if layout_rate.is_finite() && layout_rate > 0.0 {
            layout_rate
        } else {
            analogs.rate_hz
        },
    )?;
    d.set_item("analog_samples_per_frame", analogs.samples_per_frame)?;
    let a = if analogs.data.len() == c * s {
        Array2::from_shape_vec((c, s), analogs.data).map_err(shape_err)?
    } else {
        Array2::zeros((c, 0))
    };
    d.set_item("analogs", PyArray::from_owned_array(py, a))?;
    let ev = PyList::empty(py);
    for e in &events {
        let x = PyDict::new(py);
        x.set_item("label", &e.label)?;
        x.set_item("context", &e.context)?;
        x.set_item("description", &e.description)?;
        x.set_item("time", e.time)?;
        x.set_item(
            "source",
            match e.source {
                armdyn_c3d::EventSource::Header => "header",
                armdyn_c3d::EventSource::EventGroup => "event_group",
            },
        )?;
        ev.append(x)?;
    }
    d.set_item("events", ev)?;
    let fps = PyList::empty(py);
    for p in force_platforms {
        fps.append(force_platform(py, p)?)?;
    }
    d.set_item("force_platforms", fps)?;
    d.set_item("parameters", parameters_dict(py, &parameters)?)?;
    d.set_item(
        "warnings",
        warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
    )?;
    let h = PyDict::new(py);
    h.set_item(
        "processor",
        format!("{:?}", header.processor).to_lowercase(),
    )?;
    h.set_item("point_count", header.point_count)?;
    h.set_item(
        "analog_measurements_per_frame",
        header.analog_measurements_per_frame,
    )?;
    h.set_item("first_frame", header.first_frame)?;
    h.set_item("last_frame", header.last_frame)?;
    h.set_item("parameter_block", header.parameter_block)?;
    d.set_item("header", h)?;
    Ok(d)
}

/// Per-sample 3-vectors as an (n × 3) array (no copy: the vector of triples is flattened).
fn triples<'py>(py: Python<'py>, v: Vec<[f64; 3]>) -> PyResult<Bound<'py, PyAny>> {
    let n = v.len();
    let a = Array2::from_shape_vec((n, 3), v.into_flattened())
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    PyArray::from_owned_array(py, a).into_bound_py_any(py)
}

fn force_platform<'py>(
    py: Python<'py>,
    p: armdyn_c3d::ForcePlatform,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("type", p.plate_type)?;
    d.set_item("corners", triples(py, p.corners.to_vec())?)?;
    d.set_item("origin", PyArray::from_vec(py, p.origin.to_vec()))?;
    d.set_item("channels", &p.channels)?;
    match &p.cal_matrix {
        Some(m) => {
            let rows = m.len();
            let cols = m.first().map_or(0, Vec::len);
            let flat: Vec<f64> = m.iter().flatten().copied().collect();
            match Array2::from_shape_vec((rows, cols), flat) {
                Ok(a) => d.set_item("cal_matrix", PyArray::from_owned_array(py, a))?,
                Err(_) => d.set_item("cal_matrix", m)?,
            }
        }
        None => d.set_item("cal_matrix", py.None())?,
    }
    d.set_item("axes", triples(py, p.axes.to_vec())?)?;
    d.set_item("centre", PyArray::from_vec(py, p.centre.to_vec()))?;
    d.set_item("force", triples(py, p.force)?)?;
    d.set_item("moment", triples(py, p.moment)?)?;
    d.set_item("centre_of_pressure", triples(py, p.centre_of_pressure)?)?;
    d.set_item("free_moment", triples(py, p.free_moment)?)?;
    Ok(d)
}

/// `{group: {parameter: value}}`: numbers as numpy arrays shaped by the parameter's
/// dimensions in the file's (Fortran) order, as ezc3d shows them (a scalar for no dimension);
/// characters as a string, or a list of strings for a 2-D parameter.
fn parameters_dict<'py>(
    py: Python<'py>,
    p: &armdyn_c3d::Parameters,
) -> PyResult<Bound<'py, PyDict>> {
    use armdyn_c3d::ParamData;
    let groups = PyDict::new(py);
    for g in &p.groups {
        let gd = PyDict::new(py);
        for q in &g.parameters {
            let dims = q.dimensions.clone();
            let value: Bound<'py, PyAny> = match &q.data {
                ParamData::Char(_) => {
                    if dims.len() <= 1 {
                        q.as_string().unwrap_or_default().into_bound_py_any(py)?
                    } else {
                        q.as_strings().unwrap_or_default().into_bound_py_any(py)?
                    }
                }
                ParamData::Int8(v) => numeric(py, &dims, v.iter().map(|&x| x as i64).collect())?,
                ParamData::Int16(v) => numeric(py, &dims, v.iter().map(|&x| x as i64).collect())?,
                ParamData::Float(v) => numeric(py, &dims, v.iter().map(|&x| x as f64).collect())?,
            };
            gd.set_item(&q.name, value)?;
        }
        groups.set_item(&g.name, gd)?;
    }
    Ok(groups)
}

fn numeric<'py, T: numpy::Element + Copy + for<'a> IntoPyObject<'a>>(
    py: Python<'py>,
    dims: &[usize],
    v: Vec<T>,
) -> PyResult<Bound<'py, PyAny>> {
    if dims.is_empty() {
        return match v.first() {
            Some(&x) => x.into_bound_py_any(py),
            None => PyArray::from_owned_array(py, Array1::<T>::from_vec(v)).into_bound_py_any(py),
        };
    }
    match numpy::ndarray::Array::from_shape_vec(IxDyn(dims).f(), v.clone()) {
        Ok(a) => PyArray::from_owned_array(py, a).into_bound_py_any(py),
        Err(_) => PyArray::from_vec(py, v).into_bound_py_any(py),
    }
}

/// Writes a C3D file (float storage) from (frames × markers × 3) points in metres, written
/// in `units`, and optional (channels × samples) analog channels.
#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (path, points, labels, rate, analogs = None, analog_labels = Vec::new(), analog_units = Vec::new(), analog_rate = None, units = "mm".to_string(), events = Vec::new()))]
pub fn write_c3d(
    py: Python<'_>,
    path: PathBuf,
    points: numpy::PyReadonlyArray3<'_, f64>,
    labels: Vec<String>,
    rate: f64,
    analogs: Option<numpy::PyReadonlyArray2<'_, f64>>,
    analog_labels: Vec<String>,
    analog_units: Vec<String>,
    analog_rate: Option<f64>,
    units: String,
    events: Vec<(String, f64)>,
) -> PyResult<()> {
    let k = errors::units_arg(py, &units)?;
    let p = points.as_array();
    let a = analogs.as_ref().map(|a| a.as_array());
    // The copies in the writer's layout are allocated fallibly: an array too large for the
    // memory raises MemoryError.
    let r = py.detach(
        || -> Result<Result<(), armdyn_c3d::Error>, convert::AllocError> {
            let data = convert::points_per_marker(&p, k)?;
            let mut w = armdyn_c3d::C3dWriter::new(rate).points(labels, &units, data);
            if let Some(a) = a {
                let n = a.shape()[0];
                let mut u = analog_units;
                u.resize(n, String::new());
                w = w.analogs(
                    analog_rate.unwrap_or(rate),
                    analog_labels,
                    u,
                    convert::channels(&a)?,
                );
            }
            for (label, t) in &events {
                w = w.event(label, *t);
            }
            Ok(w.write_to_path(&path))
        },
    );
    r?.map_err(|e| errors::py_err(py, e))
}

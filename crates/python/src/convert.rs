//! Conversions between serde values, TOML and Python objects.

use pyo3::IntoPyObjectExt;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// A JSON value as Python objects (`dict`, `list`, `str`, `float`, `int`, `bool`, `None`).
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value as V;
    Ok(match v {
        V::Null => py.None().into_bound(py),
        V::Bool(b) => b.into_bound_py_any(py)?,
        V::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_bound_py_any(py)?,
            (None, Some(u)) => u.into_bound_py_any(py)?,
            _ => n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py)?,
        },
        V::String(s) => s.into_bound_py_any(py)?,
        V::Array(a) => {
            let list = PyList::empty(py);
            for x in a {
                list.append(json_to_py(py, x)?)?;
            }
            list.into_any()
        }
        V::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// Any serialisable value as Python objects, through JSON (NaN becomes `None`, as in the
/// JSON summary).
pub fn to_py<'py, T: serde::Serialize>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyAny>> {
    let value = serde_json::to_value(v)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    json_to_py(py, &value)
}

/// A Python value (keyword arguments of `Subject(...)`) as a TOML value. numpy arrays and
/// scalars are taken through their `tolist()`.
pub fn py_to_toml(v: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            let k: String = k.str()?.extract()?;
            let sub = if key.is_empty() {
                k.clone()
            } else {
                format!("{key}.{k}")
            };
            if x.is_none() {
                continue;
            }
            t.insert(k, py_to_toml(&x, &sub)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for (i, x) in v.try_iter()?.enumerate() {
            a.push(py_to_toml(&x?, &format!("{key}[{i}]"))?);
        }
        return Ok(toml::Value::Array(a));
    }
    if v.hasattr("tolist")? {
        let l = v.call_method0("tolist")?;
        if !l.is(v) {
            return py_to_toml(&l, key);
        }
    }
    if let Ok(p) = v.call_method0("__fspath__") {
        return py_to_toml(&p, key);
    }
    Err(PyTypeError::new_err(format!(
        "{key}: a {} cannot be written in a subject file",
        v.get_type().name()?
    )))
}

/// A failed allocation: what it was for and its size.
#[derive(Debug)]
pub struct AllocError {
    /// What the memory was for (`points`, `analogs`).
    pub what: String,
    /// The bytes asked for.
    pub bytes: u128,
}

impl From<AllocError> for PyErr {
    fn from(e: AllocError) -> Self {
        crate::errors::memory(&e.what, e.bytes)
    }
}

/// An empty vector with room for `n` elements, or an [`AllocError`] when the memory cannot be
/// had (`Vec::try_reserve_exact`: an array of 10^8 frames from numpy must raise
/// `MemoryError`, not abort the interpreter).
pub fn try_vec<T>(n: usize, what: &dyn Fn() -> String) -> Result<Vec<T>, AllocError> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| AllocError {
        what: what(),
        bytes: n as u128 * std::mem::size_of::<T>() as u128,
    })?;
    Ok(v)
}

/// Checks that `bytes` can be allocated, by reserving them at once and releasing them
/// (nothing is written: no page is touched). For a conversion done by code that allocates
/// infallibly: a `MemoryError` before it starts instead of an abort during it.
pub fn check_allocatable(bytes: u128, what: &dyn Fn() -> String) -> Result<(), AllocError> {
    let fail = || AllocError {
        what: what(),
        bytes,
    };
    let n = usize::try_from(bytes).map_err(|_| fail())?;
    let mut v: Vec<u8> = Vec::new();
    v.try_reserve_exact(n).map_err(|_| fail())?;
    Ok(())
}

/// `(frames × markers × 3)` points in metres as the C3D writer's per-marker triples divided by
/// `k` (metres per stored unit), allocated fallibly.
pub fn points_per_marker(
    p: &numpy::ndarray::ArrayView3<'_, f64>,
    k: f64,
) -> Result<Vec<Vec<[f64; 3]>>, AllocError> {
    let (frames, markers) = (p.shape()[0], p.shape()[1]);
    let what = || format!("points: {frames} frames × {markers} markers");
    // One check of the whole before the first marker is filled.
    check_allocatable(frames as u128 * markers as u128 * 24, &what)?;
    let mut out = try_vec(markers, &what)?;
    for i in 0..markers {
        let mut v = try_vec(frames, &what)?;
        v.extend((0..frames).map(|f| [p[[f, i, 0]] / k, p[[f, i, 1]] / k, p[[f, i, 2]] / k]));
        out.push(v);
    }
    Ok(out)
}

/// `(channels × samples)` analog samples as one vector per channel, allocated fallibly.
pub fn channels(a: &numpy::ndarray::ArrayView2<'_, f64>) -> Result<Vec<Vec<f64>>, AllocError> {
    let (n, samples) = (a.shape()[0], a.shape()[1]);
    let what = || format!("analogs: {n} channels × {samples} samples");
    check_allocatable(n as u128 * samples as u128 * 8, &what)?;
    let mut out = try_vec(n, &what)?;
    for c in a.outer_iter() {
        let mut v = try_vec(samples, &what)?;
        v.extend(c.iter().copied());
        out.push(v);
    }
    Ok(out)
}

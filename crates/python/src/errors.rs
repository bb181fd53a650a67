//! [`armdyn::Error`] as the Python exceptions of `armdyn._errors`: the class from its kind,
//! the message its one line (the command line's `armdyn: error: …`), the attributes its
//! location. Every library error reaches Python through [`to_py`].

use armdyn::{Error, ErrorKind, Location};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The exception of `e`: class by kind, `file` always (`None` when no file is involved), and
/// `key`, `line`, `offset`, `parameter`, `segment`, `marker`, `label`, `landmark`, `subject`,
/// `units` and `errno` where the error names them.
pub fn to_py(py: Python<'_>, e: &Error) -> PyErr {
    let class = match e.kind() {
        ErrorKind::Config => "ConfigError",
        ErrorKind::C3d => "C3dError",
        ErrorKind::File => "FileError",
        ErrorKind::Marker => "MarkerError",
        ErrorKind::Kinematics => "KinematicsError",
        ErrorKind::Sensor => "SensorError",
        ErrorKind::Analysis => "AnalysisError",
        ErrorKind::Simulation => "SimulationError",
        ErrorKind::Study => "StudyError",
        _ => "ArmdynError",
    };
    let build = || -> PyResult<PyErr> {
        let l = e.location();
        let kwargs = PyDict::new(py);
        kwargs.set_item("file", l.file.as_ref().map(|f| f.display().to_string()))?;
        let texts = [
            ("key", &l.key),
            ("parameter", &l.parameter),
            ("segment", &l.segment),
            ("marker", &l.marker),
            ("label", &l.label),
            ("landmark", &l.landmark),
            ("subject", &l.subject),
        ];
        for (name, value) in texts {
            if let Some(v) = value {
                kwargs.set_item(name, v)?;
            }
        }
        let numbers = [("line", l.line), ("offset", l.byte_offset)];
        for (name, value) in numbers {
            if let Some(n) = value {
                kwargs.set_item(name, n)?;
            }
        }
        if let Some(f) = &l.frames {
            // As the file counts them, first and last (inclusive).
            kwargs.set_item("frames", (f.first, f.last))?;
        }
        if let Some(u) = e.units() {
            kwargs.set_item("units", u)?;
        }
        if let Some(n) = e.os_error() {
            kwargs.set_item("errno", n)?;
        }
        let cls = py.import("armdyn._errors")?.getattr(class)?;
        Ok(PyErr::from_value(cls.call((e.message(),), Some(&kwargs))?))
    };
    build().unwrap_or_else(|err| err)
}

/// Any library error as its exception (for `map_err`).
pub fn py_err(py: Python<'_>, e: impl Into<Error>) -> PyErr {
    to_py(py, &e.into())
}

/// A bad argument `key`: a `ConfigError` on it, the message `key: {message}`.
pub fn argument(py: Python<'_>, key: &str, message: impl std::fmt::Display) -> PyErr {
    to_py(py, &Error::argument(key, message))
}

/// A file that could not be written: a `FileError` on it, `message` the whole line.
pub fn file(py: Python<'_>, path: &std::path::Path, message: String) -> PyErr {
    to_py(
        py,
        &Error::new(ErrorKind::File, message).at(Location::default().with_file(path)),
    )
}

/// The `units` argument of `read_c3d` and `write_c3d` as metres per unit, or a `ConfigError`
/// naming the argument.
pub fn units_arg(py: Python<'_>, units: &str) -> PyResult<f64> {
    armdyn_c3d::units_to_metres(units).ok_or_else(|| {
        argument(
            py,
            "units",
            format!(
                "unknown unit '{}' (mm, cm or m)",
                armdyn::input::escape_control(units)
            ),
        )
    })
}

/// Python's `MemoryError` for an allocation of `bytes` that failed (`what` says for what):
/// the interpreter keeps running, where the allocator would abort it.
pub fn memory(what: &str, bytes: u128) -> PyErr {
    pyo3::exceptions::PyMemoryError::new_err(format!(
        "{what}: cannot allocate {} (not enough memory, or the process's limit)",
        armdyn::input::human_bytes(u64::try_from(bytes).unwrap_or(u64::MAX))
    ))
}

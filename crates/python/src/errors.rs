//! The library's typed errors as the Python exceptions of `armdyn._errors`, each carrying the
//! command line's one-line message and the file, key, byte offset or line as attributes.
//!
//! The errors of `armdyn::analyze` and `armdyn::kinematics` are mapped in
//! [`crate::analysis`] (the one file that calls those modules).

use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::Path;

/// The error and its causes on one line, skipping a cause whose text the message before it
/// already contains: the same line as `armdyn: error: …` of the command line.
pub fn one_line(e: &(dyn std::error::Error + 'static)) -> String {
    let mut line = String::new();
    let mut cause: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(c) = cause {
        let text = c.to_string();
        if !line.contains(&text) {
            if !line.is_empty() {
                line.push_str(": ");
            }
            line.push_str(&text);
        }
        cause = c.source();
    }
    line.replace('\n', " ")
}

/// An attribute value of an exception.
pub enum Attr {
    /// A string (or `None`).
    Str(Option<String>),
    /// An integer (or `None`).
    Int(Option<usize>),
}

impl From<&Path> for Attr {
    fn from(p: &Path) -> Self {
        Attr::Str(Some(p.display().to_string()))
    }
}

impl From<&str> for Attr {
    fn from(s: &str) -> Self {
        Attr::Str(Some(s.to_string()))
    }
}

impl From<usize> for Attr {
    fn from(n: usize) -> Self {
        Attr::Int(Some(n))
    }
}

impl From<Option<usize>> for Attr {
    fn from(n: Option<usize>) -> Self {
        Attr::Int(n)
    }
}

/// Builds exception `class` of `armdyn._errors` with `message` and keyword attributes.
pub fn raise(py: Python<'_>, class: &str, message: String, attrs: Vec<(&str, Attr)>) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let cls = py.import("armdyn._errors")?.getattr(class)?;
        let kwargs = PyDict::new(py);
        for (k, v) in attrs {
            match v {
                Attr::Str(s) => kwargs.set_item(k, s)?,
                Attr::Int(n) => kwargs.set_item(k, n)?,
            }
        }
        let value = cls.call((message.clone(),), Some(&kwargs))?;
        Ok(PyErr::from_value(value))
    };
    build().unwrap_or_else(|e| e)
}

/// A subject or configuration file error: file and key.
pub fn config(py: Python<'_>, e: &armdyn::subject::ConfigError) -> PyErr {
    raise(
        py,
        "ConfigError",
        one_line(e),
        vec![
            ("file", e.file.as_path().into()),
            ("key", e.key.as_str().into()),
        ],
    )
}

/// A C3D reader or writer error: file, byte offset and parameter where known. `message` is the
/// line to show (the caller's, when the error is wrapped).
pub fn c3d_with(py: Python<'_>, e: &armdyn_c3d::Error, message: String) -> PyErr {
    use armdyn_c3d::Error as E;
    let mut file = None;
    let mut inner = e;
    loop {
        match inner {
            E::InFile { path, source } => {
                file = Some(path.as_path());
                inner = source;
            }
            E::NotAFile { path, .. } => {
                return raise(
                    py,
                    "FileError",
                    message,
                    vec![("file", path.as_path().into())],
                );
            }
            E::Io { path, source } => {
                return raise(
                    py,
                    "FileError",
                    message,
                    vec![
                        ("file", path.as_path().into()),
                        (
                            "errno",
                            Attr::Int(source.raw_os_error().map(|n| n as usize)),
                        ),
                    ],
                );
            }
            _ => break,
        }
    }
    let (offset, parameter) = match inner {
        E::Truncated { offset, .. } | E::Header { offset, .. } | E::Data { offset, .. } => {
            (Some(*offset), None)
        }
        E::Parameter {
            offset, parameter, ..
        } => (Some(*offset), parameter.clone()),
        E::Strict(w) => (w.offset, None),
        _ => (None, None),
    };
    raise(
        py,
        "C3dError",
        message,
        vec![
            ("file", Attr::Str(file.map(|f| f.display().to_string()))),
            ("offset", offset.into()),
            ("parameter", Attr::Str(parameter)),
        ],
    )
}

/// A C3D error with its own message.
pub fn c3d(py: Python<'_>, e: &armdyn_c3d::Error) -> PyErr {
    c3d_with(py, e, one_line(e))
}

/// An I/O error on a named file.
pub fn io(py: Python<'_>, path: &Path, e: &std::io::Error, message: String) -> PyErr {
    raise(
        py,
        "FileError",
        message,
        vec![
            ("file", path.into()),
            ("errno", Attr::Int(e.raw_os_error().map(|n| n as usize))),
        ],
    )
}

/// A simulation error.
pub fn simulation(py: Python<'_>, e: &armdyn::simulate::SimulationError) -> PyErr {
    match e {
        armdyn::simulate::SimulationError::Config(c) => config(py, c),
        other => raise(py, "SimulationError", one_line(other), vec![]),
    }
}

/// A virtual-lab error.
pub fn synth(py: Python<'_>, e: &armdyn::synth::SynthError) -> PyErr {
    use armdyn::synth::SynthError as S;
    let message = one_line(e);
    match e {
        S::Config(c) => config(py, c),
        S::C3d { source, .. } => c3d_with(py, source, message),
        S::Io { path, source } => io(py, path, source, message),
        _ => raise(py, "SimulationError", message, vec![]),
    }
}

/// A study error.
pub fn study(py: Python<'_>, e: &armdyn_study::StudyError) -> PyErr {
    use armdyn_study::StudyError as S;
    let message = one_line(e);
    match e {
        S::Config(c) => config(py, c),
        S::Analyze { subject, source } => {
            let err = crate::analysis::error_with(py, source, message);
            let _ = err.value(py).setattr("subject", subject);
            err
        }
        S::Trial { file, .. } => raise(
            py,
            "StudyError",
            message,
            vec![("file", file.as_path().into())],
        ),
        S::Io { path, source } => io(py, path, source, message),
        S::Synth(s) => synth(py, s),
        S::Simulation(s) => simulation(py, s),
        _ => raise(py, "StudyError", message, vec![]),
    }
}

/// The `units` argument of `read_c3d` and `write_c3d` as metres per unit, or a `ConfigError`
/// naming the argument.
pub fn units_arg(py: Python<'_>, units: &str) -> PyResult<f64> {
    armdyn_c3d::units_to_metres(units).ok_or_else(|| {
        raise(
            py,
            "ConfigError",
            format!(
                "units: unknown unit '{}' (mm, cm or m)",
                armdyn::input::escape_control(units)
            ),
            vec![("key", "units".into())],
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

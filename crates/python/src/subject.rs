//! `armdyn.Subject`: a validated subject file (docs/conventions.md §9).

use crate::convert::{py_to_toml, to_py};
use crate::errors;
use armdyn::subject::{ConfigError, SubjectFile};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};

/// A subject: anthropometry, marker labels, sensor and processing options, validated with the
/// command line's messages.
///
/// Build one from a file (``Subject.from_file("subject.toml")``), from TOML text
/// (``Subject.from_toml(text)``) or from keyword arguments with the file's keys
/// (``Subject(id="S01", mass_kg=30, height_m=1.35, sex="male", processing={"lowpass_hz": 6})``).
/// A bad value raises ``armdyn.ConfigError`` with ``.file`` and ``.key``.
///
/// A ``preset`` (``"theia3d"``, ``"plug-in-gait-upper"``) is expanded into its tables
/// (``[poses]``, ``[plug_in_gait]``) as the command line expands it, keys given explicitly
/// winning; ``.preset`` names it and ``.posed`` says whether the trials pose the segments
/// (then ``armdyn.analyze`` takes no static trial).
#[pyclass(module = "armdyn", name = "Subject", frozen)]
#[derive(Clone)]
pub struct Subject {
    /// The subject file's contents.
    pub file: SubjectFile,
    /// Where it came from (relative paths in it resolve from its folder).
    pub path: PathBuf,
}

/// Parses and validates subject TOML text as the command line reads a file.
pub fn parse(text: &str, path: &Path) -> Result<SubjectFile, ConfigError> {
    SubjectFile::from_toml(text, path)
}

/// The dotted key of the TOML line holding byte `at` of `text` (tables `[a.b]` and `key =`).
fn key_at(text: &str, at: usize) -> String {
    let mut table = String::new();
    let mut pos = 0;
    for line in text.lines() {
        let t = line.trim();
        if t.starts_with('[') {
            table = t.trim_matches(|c| c == '[' || c == ']').trim().to_string();
        }
        if at < pos + line.len() + 1 {
            return match t.split_once('=') {
                Some((k, _)) if !t.starts_with('[') => {
                    let k = k.trim().trim_matches('"');
                    if table.is_empty() {
                        k.to_string()
                    } else {
                        format!("{table}.{k}")
                    }
                }
                _ if !table.is_empty() => table,
                _ => "(arguments)".to_string(),
            };
        }
        pos += line.len() + 1;
    }
    "(arguments)".to_string()
}

#[pymethods]
impl Subject {
    /// A subject from keyword arguments named as the subject file's keys.
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(py: Python<'_>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let path = PathBuf::from("<keyword arguments>");
        let table = match kwargs {
            Some(k) => py_to_toml(k.as_any(), "")?,
            None => toml::Value::Table(toml::Table::new()),
        };
        let text = toml::to_string(&table).map_err(|e| {
            errors::py_err(py, ConfigError::new(&path, "(arguments)", e.to_string()))
        })?;
        let mut file = match toml::from_str::<SubjectFile>(&text) {
            Ok(f) => f,
            // Name the argument, not a line of the TOML made from the arguments.
            Err(e) => {
                let key = e
                    .span()
                    .map_or_else(|| "(arguments)".to_string(), |s| key_at(&text, s.start));
                return Err(errors::py_err(
                    py,
                    ConfigError::new(&path, key, e.message().to_string()),
                ));
            }
        };
        armdyn::subject::presets::apply(&mut file, &path).map_err(|e| errors::py_err(py, e))?;
        file.validate(&path).map_err(|e| errors::py_err(py, e))?;
        Ok(Subject { file, path })
    }

    /// Reads and validates a subject file.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let file = SubjectFile::read(&path).map_err(|e| errors::py_err(py, e))?;
        Ok(Subject { file, path })
    }

    /// Parses and validates subject TOML text; `path` names it in messages and is where
    /// relative paths in it resolve from (default: the current folder).
    #[staticmethod]
    #[pyo3(signature = (text, path = None))]
    fn from_toml(py: Python<'_>, text: &str, path: Option<PathBuf>) -> PyResult<Self> {
        let path = path.unwrap_or_else(|| PathBuf::from("<string>"));
        let file = parse(text, &path).map_err(|e| errors::py_err(py, e))?;
        Ok(Subject { file, path })
    }

    /// Subject id.
    #[getter]
    fn id(&self) -> String {
        self.file.id.clone()
    }

    /// Body mass, kg.
    #[getter]
    fn mass_kg(&self) -> f64 {
        self.file.mass_kg
    }

    /// Stature, m.
    #[getter]
    fn height_m(&self) -> f64 {
        self.file.height_m
    }

    /// `male` or `female`.
    #[getter]
    fn sex(&self) -> String {
        self.file.sex.to_string()
    }

    /// Analysed sides, `r` and/or `l`.
    #[getter]
    fn sides(&self) -> Vec<String> {
        self.file
            .sides
            .iter()
            .map(|s| match s {
                armdyn::model::Side::Right => "r".to_string(),
                armdyn::model::Side::Left => "l".to_string(),
            })
            .collect()
    }

    /// The body segment parameter table.
    #[getter]
    fn bsp(&self) -> String {
        self.file.bsp.to_string()
    }

    /// The subject file's `preset` (`isb-clusters`, `theia3d`, `plug-in-gait-upper`), `None`
    /// when it names none; already expanded into its tables (`[poses]`, `[plug_in_gait]`)
    /// as the command line reads the file.
    #[getter]
    fn preset(&self) -> Option<&'static str> {
        self.file.preset.map(|p| p.name())
    }

    /// True when the trials pose the segments themselves (`[poses]`: their ROTATION signals;
    /// `[plug_in_gait]`: Plug-in Gait's construction from their markers): `analyze` then takes
    /// no static trial.
    #[getter]
    fn posed(&self) -> bool {
        self.file.posed_from_trials()
    }

    /// Where the subject came from (a file, `<string>` or `<keyword arguments>`).
    #[getter]
    fn path(&self) -> String {
        self.path.display().to_string()
    }

    /// Every key and value, defaults included, as nested dicts.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.file)
    }

    /// The subject as subject-file TOML, defaults included.
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(&self.file)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Subject(id={:?}, mass_kg={}, height_m={}, sex={:?}, sides={:?}, bsp={:?}{})",
            self.file.id,
            self.file.mass_kg,
            self.file.height_m,
            self.file.sex.to_string(),
            self.sides(),
            self.file.bsp.to_string(),
            match (self.preset(), self.posed()) {
                (Some(p), _) => format!(", preset={p:?}"),
                (None, true) => ", posed=True".to_string(),
                (None, false) => String::new(),
            }
        )
    }
}

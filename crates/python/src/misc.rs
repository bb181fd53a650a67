//! `bsp`, `simulate`, `study`, `synth` and `virtual_lab`.

use crate::convert::to_py;
use crate::errors;
use numpy::PyArray;
use numpy::ndarray::Array2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};

/// The segment table of a subject from stature (as `armdyn bsp --json`).
#[pyfunction]
#[pyo3(signature = (mass_kg, height_m, sex, table = "de-leva"))]
pub fn bsp<'py>(
    py: Python<'py>,
    mass_kg: f64,
    height_m: f64,
    sex: &str,
    table: &str,
) -> PyResult<Bound<'py, PyAny>> {
    use armdyn_bsp::{Anthropometry, SegmentLengths, Sex, Table};
    // The argument's key, and what it was given for, lead the library's line.
    let bad = |key: &str, context: &str, e: armdyn_bsp::BspError| {
        let e = armdyn::Error::from(e).context(context);
        errors::to_py(py, &e.at(armdyn::Location::default().with_key(key)))
    };
    let sex: Sex = sex.parse().map_err(|e| bad("sex", "sex", e))?;
    let table: Table = table.parse().map_err(|e| bad("table", "table", e))?;
    let who = Anthropometry {
        mass_kg,
        height_m,
        sex,
    };
    let lengths =
        SegmentLengths::from_stature(height_m, sex).map_err(|e| bad("height_m", "height_m", e))?;
    let b = armdyn_bsp::body_segment_parameters(table, &who, &lengths).map_err(|e| {
        let key = match &e {
            armdyn_bsp::BspError::InvalidInput { quantity, .. } => *quantity,
            _ => "table",
        };
        bad(
            key,
            &format!("table {table} for {mass_kg} kg, {height_m} m, {sex}"),
            e,
        )
    })?;
    to_py(py, &b)
}

/// A configuration as (text, name): a TOML string, or a file's text and path.
fn config_text(py: Python<'_>, config: Option<&str>, is_path: bool) -> PyResult<(String, PathBuf)> {
    match (config, is_path) {
        (None, _) => Ok((String::new(), PathBuf::from("<built-in default>"))),
        (Some(p), true) => {
            let path = PathBuf::from(p);
            let text = std::fs::read_to_string(&path).map_err(|e| {
                errors::py_err(
                    py,
                    armdyn::subject::ConfigError::new(&path, "(file)", format!("cannot read: {e}")),
                )
            })?;
            Ok((text, path))
        }
        (Some(t), false) => Ok((t.to_string(), PathBuf::from("<string>"))),
    }
}

fn parse_config<T: serde::de::DeserializeOwned>(
    py: Python<'_>,
    text: &str,
    path: &Path,
) -> PyResult<T> {
    toml::from_str(text)
        .map_err(|e| errors::py_err(py, armdyn::subject::ConfigError::from_toml(path, &e)))
}

/// Runs a simulation: the original study's (no config) or a configuration's (TOML text, or a file with
/// `is_path`); `iro` overrides its internal rotations. Writes `simulation.csv` and the figures
/// into `out` when given. Returns a dict: column names, values (rows × columns), peaks, BSP.
#[pyfunction]
#[pyo3(signature = (config = None, is_path = false, iro = None, out = None))]
pub fn simulate<'py>(
    py: Python<'py>,
    config: Option<&str>,
    is_path: bool,
    iro: Option<Vec<f64>>,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    use armdyn::simulate::{SimulationConfig, SimulationOutputs};
    let (text, file) = config_text(py, config, is_path)?;
    let mut cfg: SimulationConfig = if config.is_none() {
        SimulationConfig::default()
    } else {
        parse_config(py, &text, &file)?
    };
    if let Some(iro) = iro {
        cfg.iro_deg = iro;
    }
    let sim = py
        .detach(|| armdyn::simulate::run(&cfg, &file))
        .map_err(|e| errors::py_err(py, e))?;
    let cols = sim.columns();
    let mut data = Vec::new();
    let mut rows = 0;
    let mut row = Vec::with_capacity(cols.len());
    for run in &sim.runs {
        for k in 0..run.trajectory.time_s.len() {
            row.clear();
            row.push(run.iro_deg);
            armdyn::output::push_chain_row(&run.trajectory, &run.loads, k, &mut row);
            data.extend_from_slice(&row);
            rows += 1;
        }
    }
    let values = Array2::from_shape_vec((rows, cols.len()), data)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    let d = PyDict::new(py);
    if let Some(dir) = out {
        let paths = SimulationOutputs::in_dir(&dir);
        let written = py.detach(|| -> Result<(), (PathBuf, String)> {
            std::fs::create_dir_all(&dir).map_err(|e| (dir.clone(), e.to_string()))?;
            sim.write_csv(&paths.csv)
                .map_err(|e| (paths.csv.clone(), e.to_string()))?;
            armdyn_report::plot::simulation::figure3(&sim, &paths.figure3)
                .map_err(|e| (paths.figure3.clone(), e.to_string()))?;
            armdyn_report::plot::simulation::figure4(&sim, &paths.figure4)
                .map_err(|e| (paths.figure4.clone(), e.to_string()))?;
            Ok(())
        });
        if let Err((p, m)) = written {
            return Err(errors::file(py, &p, format!("{}: {m}", p.display())));
        }
        d.set_item(
            "files",
            [&paths.csv, &paths.figure3, &paths.figure4]
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>(),
        )?;
    }
    d.set_item("column_names", cols)?;
    d.set_item("values", PyArray::from_owned_array(py, values))?;
    let peaks: Vec<_> = sim.runs.iter().map(|r| r.shoulder_force_peaks()).collect();
    d.set_item("peaks", to_py(py, &peaks)?)?;
    d.set_item("peak_table", sim.peak_table())?;
    d.set_item("bsp", to_py(py, &sim.bsp)?)?;
    d.set_item("warnings", &sim.bsp.warnings)?;
    d.set_item(
        "iro_deg",
        sim.runs.iter().map(|r| r.iro_deg).collect::<Vec<_>>(),
    )?;
    Ok(d)
}

/// Runs a study file (analysis, repetitions, SPM, report); `out` replaces its `out` folder.
#[pyfunction]
#[pyo3(signature = (path, out = None))]
pub fn study<'py>(
    py: Python<'py>,
    path: PathBuf,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let progress = |_: usize, _: usize| {};
    let r = py
        .detach(|| match &out {
            Some(d) => armdyn_report::run_study_in(&path, d, &progress),
            None => armdyn_report::run_study(&path, &progress),
        })
        .map_err(|e| errors::py_err(py, e))?;
    let d = PyDict::new(py);
    d.set_item("title", &r.title)?;
    d.set_item("study_file", r.study_file.display().to_string())?;
    d.set_item("out_dir", r.out_dir.display().to_string())?;
    d.set_item("report", r.report.display().to_string())?;
    d.set_item(
        "files",
        r.files
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>(),
    )?;
    d.set_item("alpha", r.alpha)?;
    d.set_item(
        "variables",
        r.variables
            .iter()
            .map(|v| v.name.clone())
            .collect::<Vec<_>>(),
    )?;
    let groups = pyo3::types::PyList::empty(py);
    for g in &r.groups {
        let x = PyDict::new(py);
        x.set_item("name", &g.name)?;
        x.set_item(
            "subjects",
            g.subjects
                .iter()
                .map(|&i| r.subjects.get(i).map_or(String::new(), |s| s.id.clone()))
                .collect::<Vec<_>>(),
        )?;
        x.set_item("peak_abs_mean", &g.peak_abs_mean)?;
        x.set_item("peak_abs_sd", &g.peak_abs_sd)?;
        groups.append(x)?;
    }
    d.set_item("groups", groups)?;
    d.set_item("spm", to_py(py, &r.spm)?)?;
    d.set_item("warnings", &r.warnings)?;
    d.set_item("summary", r.summary())?;
    Ok(d)
}

/// The virtual lab on disk (`armdyn synth`): writes static.c3d, dynamic.c3d, subject.toml and
/// truth.csv into `out`; returns their paths.
#[pyfunction]
#[pyo3(signature = (out, config = None, is_path = false))]
pub fn synth<'py>(
    py: Python<'py>,
    out: PathBuf,
    config: Option<&str>,
    is_path: bool,
) -> PyResult<Bound<'py, PyDict>> {
    use armdyn::synth::SynthConfig;
    let (text, file) = config_text(py, config, is_path)?;
    let cfg: SynthConfig = parse_config(py, &text, &file)?;
    let o = py
        .detach(|| armdyn::synth::run(&cfg, &file, &out))
        .map_err(|e| errors::py_err(py, e))?;
    let d = PyDict::new(py);
    d.set_item("static", o.static_c3d.display().to_string())?;
    d.set_item("dynamic", o.dynamic_c3d.display().to_string())?;
    d.set_item("subject", o.subject_toml.display().to_string())?;
    d.set_item("truth", o.truth_csv.display().to_string())?;
    Ok(d)
}

/// The virtual lab in memory: the static and dynamic trials as `TrialData` tuples and the
/// subject, with no file written.
#[pyfunction]
#[pyo3(signature = (config = None, is_path = false))]
pub fn virtual_lab<'py>(
    py: Python<'py>,
    config: Option<&str>,
    is_path: bool,
) -> PyResult<Bound<'py, PyDict>> {
    use armdyn::synth::SynthConfig;
    let (text, file) = config_text(py, config, is_path)?;
    let cfg: SynthConfig = parse_config(py, &text, &file)?;
    let lab = py
        .detach(|| armdyn::synth::virtual_lab(&cfg, &file))
        .map_err(|e| errors::py_err(py, e))?;
    let d = PyDict::new(py);
    d.set_item(
        "static",
        crate::analysis::marker_data_to_py(py, lab.static_markers, Default::default())?,
    )?;
    d.set_item(
        "dynamic",
        crate::analysis::marker_data_to_py(py, lab.dynamic_markers, lab.analogs)?,
    )?;
    d.set_item(
        "subject",
        Py::new(
            py,
            crate::subject::Subject {
                file: lab.subject,
                path: PathBuf::from("<virtual lab>"),
            },
        )?,
    )?;
    Ok(d)
}

/// Records the demo's virtual cohort (4 + 4 children, `trials` trials each) into `dir` and
/// writes its study file `dir/study.toml`; returns that file.
#[pyfunction]
#[pyo3(signature = (dir, trials = 1))]
pub fn demo_cohort(py: Python<'_>, dir: PathBuf, trials: usize) -> PyResult<String> {
    py.detach(|| armdyn_study::demo::write_cohort(&dir, trials, None))
        .map(|p| p.display().to_string())
        .map_err(|e| errors::py_err(py, e))
}

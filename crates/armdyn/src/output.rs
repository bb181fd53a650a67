//! Writing results: the output names of a run, the guard against outputs that replace its
//! inputs, and the column names and rows of docs/conventions.md §8. The files themselves are written by
//! [`armdyn_files::write`] (atomic files and sets, staged trees), re-exported here.

use crate::model::{ArmLoads, Joint, Side};
pub use armdyn_files::write::{
    AtomicFile, FolderLock, OutputError, StagingDir, TEMP_PREFIX, atomic_write,
    clean_stale_temporaries, parent_dir, refuse_foreign_files, refuse_inputs_as_outputs,
};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// The inputs of `armdyn analyze` for one subject: the subject file, the static trial, the
/// functional trial (`[processing] functional_trial`, relative to the subject file), the
/// dynamic trials and their sensor CSVs (`[sensor.csv] file` with `{trial}`).
pub fn analyze_inputs(
    subject: &crate::subject::SubjectFile,
    subject_path: &Path,
    static_trial: &Path,
    trials: &[PathBuf],
) -> Vec<PathBuf> {
    let mut v = vec![subject_path.to_path_buf(), static_trial.to_path_buf()];
    if let Some(f) = &subject.processing.functional_trial {
        v.push(parent_dir(subject_path).join(f));
    }
    v.extend(trials.iter().cloned());
    if let Some(csv) = subject.sensor.as_ref().and_then(|s| s.csv.as_ref()) {
        v.extend(trials.iter().map(|t| crate::input::sensor_csv_path(csv, t)));
    }
    v
}

/// The name of a trial's outputs (`<name>.csv`, `.sto`, `.json`): its file stem.
pub fn output_name(trial: &Path) -> String {
    trial
        .file_stem()
        .map_or_else(|| "trial".to_string(), |s| s.to_string_lossy().into_owned())
}

/// The files `armdyn analyze` writes for a trial into `dir`: `<stem>.csv`, `.sto`, `.json`
/// (the `.json` last: it marks a complete set, see [`refuse_foreign_files`]).
pub fn analyze_outputs(dir: &Path, trial: &Path) -> [PathBuf; 3] {
    let name = output_name(trial);
    ["csv", "sto", "json"].map(|ext| dir.join(format!("{name}.{ext}")))
}

/// The trial page `armdyn analyze` writes for a trial into `dir` unless `--no-report`:
/// `<stem>.html`.
pub fn analyze_page(dir: &Path, trial: &Path) -> PathBuf {
    dir.join(format!("{}.html", output_name(trial)))
}

/// The checks before `armdyn analyze` writes anything into `dir`: no output replaces one of
/// `inputs` ([`refuse_inputs_as_outputs`]), and no existing file named like a trial's output
/// is someone else's ([`refuse_foreign_files`]). `page`: the run also writes each trial's
/// page ([`analyze_page`]).
pub fn check_analyze_outputs(
    inputs: &[PathBuf],
    dir: &Path,
    trials: &[PathBuf],
    page: bool,
) -> Result<(), OutputError> {
    let sets: Vec<([PathBuf; 3], Option<PathBuf>)> = trials
        .iter()
        .map(|t| (analyze_outputs(dir, t), page.then(|| analyze_page(dir, t))))
        .collect();
    let all: Vec<PathBuf> = sets
        .iter()
        .flat_map(|(set, page)| set.iter().chain(page))
        .cloned()
        .collect();
    refuse_inputs_as_outputs(inputs, &all)?;
    for ([csv, sto, json], page) in &sets {
        let mut others = vec![csv.clone(), sto.clone()];
        others.extend(page.iter().cloned());
        refuse_foreign_files(json, &others)?;
    }
    Ok(())
}

/// A column name `{side}_{joint}_{quantity}_{component}_{unit}` (docs/conventions.md §8).
pub fn column_name(
    side: Side,
    joint: Joint,
    quantity: &str,
    component: &str,
    unit: &str,
) -> String {
    format!(
        "{}_{}_{quantity}_{component}_{unit}",
        side.prefix(),
        joint.name()
    )
}

/// The lab then anatomical components, in column order.
pub const LOAD_COMPONENTS: [&str; 6] = ["x", "y", "z", "fe", "aa", "rot"];
/// Anatomical angle components, in column order.
pub const ANGLE_COMPONENTS: [&str; 3] = ["fe", "aa", "rot"];

/// The load columns of one arm: per joint (shoulder, elbow, wrist) force then moment, each
/// `x y z fe aa rot`.
pub fn load_columns(side: Side) -> Vec<String> {
    let mut cols = Vec::with_capacity(36);
    for joint in [Joint::Shoulder, Joint::Elbow, Joint::Wrist] {
        for (q, unit) in [("force", "N"), ("moment", "Nm")] {
            for c in LOAD_COMPONENTS {
                cols.push(column_name(side, joint, q, c, unit));
            }
        }
    }
    cols
}

/// Appends frame `k`'s 36 load values in [`load_columns`] order.
pub fn push_load_values(loads: &ArmLoads, k: usize, out: &mut Vec<f64>) {
    for j in [&loads.shoulder, &loads.elbow, &loads.wrist] {
        for (lab, anat) in [
            (&j.lab.force, &j.anatomical.force),
            (&j.lab.moment, &j.anatomical.moment),
        ] {
            out.extend_from_slice(lab[k].as_slice());
            out.extend_from_slice(&anat[k].to_array());
        }
    }
}

/// The columns of a prescribed-motion table (simulation, virtual-lab truth): `time_s`, the
/// Z-X-Y angles of shoulder, elbow and wrist, then [`load_columns`].
pub fn chain_columns(side: Side) -> Vec<String> {
    let mut cols = vec!["time_s".to_string()];
    for joint in [Joint::Shoulder, Joint::Elbow, Joint::Wrist] {
        for c in ANGLE_COMPONENTS {
            cols.push(column_name(side, joint, "angle", c, "deg"));
        }
    }
    cols.extend(load_columns(side));
    cols
}

/// Appends frame `k` of a prescribed motion in [`chain_columns`] order.
pub fn push_chain_row(
    trajectory: &crate::forward::ChainTrajectory,
    loads: &ArmLoads,
    k: usize,
    row: &mut Vec<f64>,
) {
    row.push(trajectory.time_s[k]);
    let a = &trajectory.angles[k];
    for joint in [&a.shoulder, &a.elbow, &a.wrist] {
        row.extend(joint.iter().map(|q| q.angle.to_degrees()));
    }
    push_load_values(loads, k, row);
}

/// Writes one CSV row; NaN values become empty cells (docs/conventions.md §8: missing is empty, never 0).
pub fn write_csv_row(w: &mut impl Write, values: &[f64]) -> io::Result<()> {
    let mut buf = zmij::Buffer::new();
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            w.write_all(b",")?;
        }
        if v.is_finite() {
            let s = buf.format_finite(if *v == 0.0 { 0.0 } else { *v });
            w.write_all(s.strip_suffix(".0").unwrap_or(s).as_bytes())?;
        }
    }
    w.write_all(b"\n")
}

/// Appends one row of a trial table to its CSV and STO bodies at once, each value formatted
/// once: `time_s` (the first value) as the shortest text that reads back to the same f64, the
/// measured quantities as the shortest text that reads back to the same f32 — 7 significant
/// digits, a relative 6e-8, far below any marker or sensor resolution, and half the bytes (the
/// files are tens of MB per trial, so their size is most of a run's time). Missing values are
/// an empty CSV cell and `NaN` in the STO (which OpenSim reads as missing).
pub fn push_table_row(csv: &mut Vec<u8>, sto: &mut Vec<u8>, values: &[f64]) {
    let mut b64 = zmij::Buffer::new();
    let mut b32 = zmij::Buffer::new();
    for (i, &v) in values.iter().enumerate() {
        if i > 0 {
            csv.push(b',');
            sto.push(b'\t');
        }
        if !v.is_finite() {
            sto.extend_from_slice(b"NaN");
            continue;
        }
        let v32 = v as f32;
        // Beyond float32's range (never a physical load) the value is kept whole.
        let text = if i == 0 || !v32.is_finite() {
            b64.format_finite(if v == 0.0 { 0.0 } else { v })
        } else {
            b32.format_finite(if v32 == 0.0 { 0.0 } else { v32 })
        };
        let text = text.strip_suffix(".0").unwrap_or(text).as_bytes();
        csv.extend_from_slice(text);
        sto.extend_from_slice(text);
    }
    csv.push(b'\n');
    sto.push(b'\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_rows_keep_time_exact_and_values_to_float32() {
        let (mut csv, mut sto) = (Vec::new(), Vec::new());
        let t = 12345.0 / 150.0;
        push_table_row(
            &mut csv,
            &mut sto,
            &[t, 1.0, f64::NAN, -0.0, 2.5e-7, 0.1 + 0.2, 1e300],
        );
        let csv = String::from_utf8(csv).unwrap();
        let sto = String::from_utf8(sto).unwrap();
        assert_eq!(csv, format!("{t},1,,0,2.5e-7,0.3,1e+300\n"));
        assert_eq!(sto, format!("{t}\t1\tNaN\t0\t2.5e-7\t0.3\t1e+300\n"));
        let back: f64 = csv.split(',').next().unwrap().parse().unwrap();
        assert_eq!(back, t, "time reads back exactly");
        // Any value reads back within float32 rounding.
        for v in [123.456789012, -0.000123456789, 98765.4321] {
            let (mut c, mut s) = (Vec::new(), Vec::new());
            push_table_row(&mut c, &mut s, &[0.0, v]);
            let text = String::from_utf8(c).unwrap();
            let got: f64 = text.trim().split(',').nth(1).unwrap().parse().unwrap();
            assert!(((got - v) / v).abs() < 6e-8, "{v} → {got}");
        }
    }

    #[test]
    fn rows_have_empty_cells_for_missing_values() {
        let mut v = Vec::new();
        write_csv_row(&mut v, &[1.0, f64::NAN, -0.0, 2.5e-7]).unwrap();
        assert_eq!(String::from_utf8(v).unwrap(), "1,,0,2.5e-7\n");
    }

    #[test]
    fn column_names_follow_the_spec() {
        let cols = load_columns(Side::Right);
        assert_eq!(cols.len(), 36);
        assert_eq!(cols[3], "r_shoulder_force_fe_N");
        assert_eq!(cols[6], "r_shoulder_moment_x_Nm");
        assert_eq!(cols[35], "r_wrist_moment_rot_Nm");
    }
}

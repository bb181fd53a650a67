//! Outputs stage: a trial's table (docs/conventions.md §8 columns) written as `<trial>.csv` and OpenSim's
//! `<trial>.sto`, and its summary `<trial>.json` (peaks, ranges, the static window, residuals,
//! typed warnings), the three replaced together.

use super::AnalyzeError;
use super::calibration::{CalibrationResidual, StaticWindow, SubjectModel};
use super::quality::SegmentQuality;
use super::trial::{ArmResult, TrialResult};
use crate::kinematics::angles::{JointAngles, component_names};
use crate::model::Joint;
use crate::rotation::Sequence;
use crate::subject::LoadAxes;
use crate::warning::Warning;
use serde::Serialize;
use std::path::{Path, PathBuf};

pub use crate::output::output_name;

/// Checks that no two trials of a batch would write the same outputs (same file stem in
/// different folders): they would overwrite each other's results.
pub fn check_distinct_outputs(trials: &[PathBuf]) -> Result<(), AnalyzeError> {
    let mut seen: std::collections::HashMap<String, &PathBuf> = std::collections::HashMap::new();
    for t in trials {
        let name = output_name(t);
        if let Some(first) = seen.insert(name.clone(), t) {
            return Err(AnalyzeError::SameOutput {
                first: first.clone(),
                second: t.clone(),
                name,
            });
        }
    }
    Ok(())
}

/// Column names and values of a trial's table (docs/conventions.md §8).
pub fn table(result: &TrialResult) -> (Vec<String>, Vec<Vec<f64>>) {
    let cols = columns(result);
    let source = TableRows::new(result);
    let rows = (0..result.time_s.len())
        .map(|k| {
            let mut row = Vec::with_capacity(cols.len());
            source.fill(k, &mut row);
            row
        })
        .collect();
    (cols, rows)
}

/// The clock columns that open a trial's table: `time_s` on the file's own clock (a TRC
/// file's `Time`, a C3D file's `(frame − 1) / rate`) and `frame` as the file counts frames.
pub const CLOCK_COLUMNS: [&str; 2] = ["time_s", "frame"];

/// The column names of a trial's table (docs/conventions.md §8): [`CLOCK_COLUMNS`], then per arm its angles
/// and loads.
pub fn columns(result: &TrialResult) -> Vec<String> {
    use crate::output::{column_name, load_columns};
    let mut cols: Vec<String> = CLOCK_COLUMNS.iter().map(|c| c.to_string()).collect();
    for arm in &result.arms {
        for (joint, angles) in angle_list(arm) {
            let Some(a) = angles else { continue };
            for name in ordered_components(a.sequence) {
                cols.push(column_name(arm.side, joint, "angle", name, "deg"));
            }
        }
        cols.extend(load_columns(arm.side));
        cols.extend(derived_load_columns(arm));
        cols.extend(generalized_columns(arm));
    }
    cols
}

/// An OpenSim model's columns (`[model]`): per coordinate its value (`<name>_deg` or `_m`),
/// then per coordinate its generalized force (`<name>_moment_Nm` or `_force_N`, OpenSim's
/// `<name>_moment` / `_force` of its inverse dynamics).
fn generalized_columns(arm: &ArmResult) -> Vec<String> {
    let Some(g) = &arm.generalized else {
        return Vec::new();
    };
    let unit = |r: bool, a: &'static str, b: &'static str| if r { a } else { b };
    g.names
        .iter()
        .zip(&g.rotational)
        .map(|(n, r)| format!("{n}_{}", unit(*r, "deg", "m")))
        .chain(
            g.names
                .iter()
                .zip(&g.rotational)
                .map(|(n, r)| format!("{n}_{}", unit(*r, "moment_Nm", "force_N"))),
        )
        .collect()
}

/// Appends frame `k`'s values of [`generalized_columns`].
fn push_generalized_values(arm: &ArmResult, k: usize, row: &mut Vec<f64>) {
    if let Some(g) = &arm.generalized {
        for (v, r) in g.values.iter().zip(&g.rotational) {
            row.push(if *r { v[k].to_degrees() } else { v[k] });
        }
        row.extend(g.forces.iter().map(|f| f[k]));
    }
}

/// The optional columns after an arm's loads (`[processing] normalise` and `power`): per
/// joint (shoulder, elbow, wrist) the force in % body weight (`…_force_{c}_pctBW`) and the
/// moment in % body weight × height (`…_moment_{c}_pctBWh`), `c` = x y z fe aa rot; then per
/// joint the net joint power (`…_power_net_W`).
fn derived_load_columns(arm: &ArmResult) -> Vec<String> {
    use crate::output::{LOAD_COMPONENTS, column_name};
    let joints = [Joint::Shoulder, Joint::Elbow, Joint::Wrist];
    let mut cols = Vec::new();
    if arm.loads.normalise.is_some() {
        for joint in joints {
            for (q, unit) in [("force", "pctBW"), ("moment", "pctBWh")] {
                for c in LOAD_COMPONENTS {
                    cols.push(column_name(arm.side, joint, q, c, unit));
                }
            }
        }
    }
    if has_power(&arm.loads) {
        for joint in joints {
            cols.push(column_name(arm.side, joint, "power", "net", "W"));
        }
    }
    cols
}

/// Whether the joint powers were computed (`[processing] power`).
fn has_power(loads: &crate::model::ArmLoads) -> bool {
    !loads.shoulder.power_w.is_empty()
}

/// Appends frame `k`'s values of [`derived_load_columns`].
fn push_derived_values(loads: &crate::model::ArmLoads, k: usize, row: &mut Vec<f64>) {
    let joints = [&loads.shoulder, &loads.elbow, &loads.wrist];
    if let Some(scale) = &loads.normalise {
        for j in joints {
            row.extend(j.lab.force[k].iter().map(|f| scale.force_pct_bw(*f)));
            row.extend(
                j.anatomical.force[k]
                    .to_array()
                    .map(|f| scale.force_pct_bw(f)),
            );
            row.extend(j.lab.moment[k].iter().map(|m| scale.moment_pct_bwh(*m)));
            row.extend(
                j.anatomical.moment[k]
                    .to_array()
                    .map(|m| scale.moment_pct_bwh(m)),
            );
        }
    }
    if has_power(loads) {
        row.extend(joints.map(|j| j.power_w[k]));
    }
}

/// The sources of a trial's table columns, resolved once for all its rows.
pub struct TableRows<'a> {
    result: &'a TrialResult,
    /// Per arm: its angle series with, per written column, the index in sequence order.
    angles: Vec<Vec<(&'a JointAngles, [usize; 3])>>,
}

impl<'a> TableRows<'a> {
    /// The column sources of `result`.
    pub fn new(result: &'a TrialResult) -> Self {
        let angles = result
            .arms
            .iter()
            .map(|arm| {
                angle_list(arm)
                    .into_iter()
                    .filter_map(|(_, a)| a.map(|a| (a, column_order(a.sequence))))
                    .collect()
            })
            .collect();
        TableRows { result, angles }
    }

    /// Appends frame `k`'s values in [`columns`] order.
    pub fn fill(&self, k: usize, row: &mut Vec<f64>) {
        row.push(self.result.time_s[k]);
        row.push(self.result.timeline.frame_number(k) as f64);
        for (arm, angles) in self.result.arms.iter().zip(&self.angles) {
            for (a, order) in angles {
                row.extend(order.map(|i| a.angles[k][i].to_degrees()));
            }
            crate::output::push_load_values(&arm.loads, k, row);
            push_derived_values(&arm.loads, k, row);
            push_generalized_values(arm, k, row);
        }
    }
}

/// For each written angle column (see [`ordered_components`]), its index in sequence order.
fn column_order(sequence: Sequence) -> [usize; 3] {
    let names = component_names(sequence);
    let written = ordered_components(sequence);
    written.map(|w| names.iter().position(|n| *n == w).unwrap_or(0))
}

pub(crate) fn angle_list(arm: &ArmResult) -> [(Joint, Option<&JointAngles>); 4] {
    [
        (Joint::Sternoclavicular, arm.sc.as_ref()),
        (Joint::Shoulder, arm.shoulder.as_ref()),
        (Joint::Elbow, Some(&arm.elbow)),
        (Joint::Wrist, arm.wrist.as_ref()),
    ]
}

/// Cardan angles are written in the order fe, aa, rot; Euler angles in sequence order.
fn ordered_components(sequence: Sequence) -> [&'static str; 3] {
    if sequence.is_euler() {
        component_names(sequence)
    } else {
        ["fe", "aa", "rot"]
    }
}

/// min, max, peak |value| and count of the finite values of a column.
type ColumnRange = (f64, f64, f64, usize);

/// One block's CSV and STO text, its row of values and its column ranges.
type RowBuffers = (Vec<u8>, Vec<u8>, Vec<f64>, Vec<ColumnRange>);

/// Peak and range of one output column.
#[derive(Debug, Clone, Serialize)]
pub struct ColumnSummary {
    /// Column name.
    pub column: String,
    /// Smallest value (`null` when no frame has a value).
    pub min: Option<f64>,
    /// Largest value (`null` when no frame has a value).
    pub max: Option<f64>,
    /// Largest magnitude (`null` when no frame has a value: never a 0 that was not measured).
    pub peak_abs: Option<f64>,
    /// Frames with a value.
    pub valid_frames: usize,
}

/// The JSON summary of a trial.
#[derive(Debug, Clone, Serialize)]
pub struct TrialSummary {
    /// Trial name.
    pub trial: String,
    /// The trial file.
    pub file: String,
    /// Frames analysed.
    pub frames: usize,
    /// Frame rate, Hz, as the file states it.
    pub rate_hz: f64,
    /// The file's number of the first frame analysed (after any crop).
    pub first_frame: usize,
    /// The file's number of the last frame analysed.
    pub last_frame: usize,
    /// The time of the first frame analysed on the file's own clock (the table's `time_s`), s.
    pub start_s: f64,
    /// The time of the last frame analysed on the file's own clock, s.
    pub end_s: f64,
    /// The static pose's window.
    pub static_window: StaticWindow,
    /// The calibration residual per segment.
    pub calibration_residuals: Vec<CalibrationResidual>,
    /// Subject id.
    pub subject: String,
    /// BSP table.
    pub bsp: String,
    /// Low-pass cutoff used, Hz (0 = none).
    pub lowpass_hz: f64,
    /// The axes of the `fe aa rot` load components (`distal`, `proximal`, `jcs` or
    /// `jcs-projection`).
    pub load_axes: LoadAxes,
    /// Per column: min, max, peak, valid frames.
    pub columns: Vec<ColumnSummary>,
    /// Tracking quality per segment.
    pub segments: Vec<SegmentQuality>,
    /// Winter's residual analysis: suggested low-pass cutoff per arm, Hz.
    pub suggested_lowpass_hz: Vec<Option<f64>>,
    /// Warnings: the subject's first (`scope = "subject"`), then the trial's.
    pub warnings: Vec<Warning>,
    /// How the numbers were made: version, segment parameters, lengths, joint centres,
    /// filter, sequences and what their columns mean, load axes, gravity, markers.
    pub methods: super::methods::Methods,
}

/// The JSON summary of a trial, from its table's columns (as [`columns`]) and each column's
/// (min, max, peak |value|, finite frames), the [`CLOCK_COLUMNS`] first.
pub fn summarize(
    model: &SubjectModel,
    result: &TrialResult,
    cols: &[String],
    ranges: &[(f64, f64, f64, usize)],
) -> TrialSummary {
    TrialSummary {
        trial: result.name.clone(),
        file: result.file.display().to_string(),
        frames: result.time_s.len(),
        rate_hz: result.timeline.rate_hz,
        first_frame: result.timeline.frame_number(0),
        last_frame: result
            .timeline
            .frame_number(result.timeline.frames.saturating_sub(1)),
        start_s: result.time_s.first().copied().unwrap_or(f64::NAN),
        end_s: result.time_s.last().copied().unwrap_or(f64::NAN),
        static_window: model.static_window.clone(),
        calibration_residuals: model.residuals.clone(),
        subject: model.subject.id.clone(),
        bsp: model.subject.bsp.to_string(),
        lowpass_hz: model.subject.processing.lowpass_hz,
        load_axes: model.subject.processing.load_axes,
        columns: cols
            .iter()
            .zip(ranges)
            .skip(CLOCK_COLUMNS.len())
            .map(|(c, &(min, max, peak_abs, valid_frames))| {
                let measured = |v: f64| (valid_frames > 0).then_some(v);
                ColumnSummary {
                    column: c.clone(),
                    min: measured(min),
                    max: measured(max),
                    peak_abs: measured(peak_abs),
                    valid_frames,
                }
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
            .map(|w| w.clone().subject())
            .chain(result.warnings.iter().cloned())
            .collect(),
        methods: super::methods::methods(model, result),
    }
}

/// Writes `<name>.csv`, `<name>.sto` and `<name>.json` into `dir`, each atomically.
pub fn write_outputs(
    model: &SubjectModel,
    result: &TrialResult,
    dir: &Path,
) -> Result<TrialSummary, AnalyzeError> {
    write_outputs_with(model, result, dir, |_| Ok(Vec::new()))
}

/// Further files of a trial's output set, made from its summary: (file name in the output
/// folder, contents), or (file name, why it could not be made).
pub type ExtraOutputs = Result<Vec<(String, String)>, (String, String)>;

/// As [`write_outputs`], plus the files `extra` makes from the summary (e.g. the trial's
/// HTML page, which the plotting crates build), committed with the three (none if any
/// fails), before the `.json` that marks a complete set.
pub fn write_outputs_with(
    model: &SubjectModel,
    result: &TrialResult,
    dir: &Path,
    extra: impl FnOnce(&TrialSummary) -> ExtraOutputs,
) -> Result<TrialSummary, AnalyzeError> {
    use std::io::Write;
    let cols = columns(result);
    let n = result.time_s.len();
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| AnalyzeError::Io {
            path: path.clone(),
            source,
        }
    };
    let csv = dir.join(format!("{}.csv", result.name));
    let sto = dir.join(format!("{}.sto", result.name));
    let mut csv_file = crate::output::AtomicFile::create(&csv).map_err(io(&csv))?;
    let mut sto_file = crate::output::AtomicFile::create(&sto).map_err(io(&sto))?;
    writeln!(csv_file.writer(), "{}", cols.join(",")).map_err(io(&csv))?;
    {
        let w = sto_file.writer();
        let mut header = cols.clone();
        header[0] = "time".into();
        write!(
            w,
            "{}\nversion=2\nnRows={n}\nnColumns={}\ninDegrees=yes\nendheader\n{}\n",
            result.name,
            cols.len(),
            header.join("\t")
        )
        .map_err(io(&sto))?;
    }
    // Rows are formatted in parallel blocks of BLOCK frames, GROUP blocks at a time (so memory
    // stays bounded), each value once for both the CSV and the STO; a second thread writes one
    // group while the next is formatted, and hands its buffers back (no allocation per group).
    // The column ranges are accumulated on the way.
    use rayon::prelude::*;
    const BLOCK: usize = 1024;
    const GROUP: usize = 8;
    let width = cols.len();
    let source = &TableRows::new(result);
    let mut acc = vec![(f64::INFINITY, f64::NEG_INFINITY, 0.0f64, 0usize); width];
    let blocks: Vec<usize> = (0..n.div_ceil(BLOCK)).collect();
    let new_pool = || -> Vec<RowBuffers> {
        (0..GROUP.min(blocks.len()))
            .map(|_| {
                (
                    Vec::with_capacity(BLOCK * width * 13),
                    Vec::with_capacity(BLOCK * width * 13),
                    Vec::with_capacity(width),
                    Vec::with_capacity(width),
                )
            })
            .collect()
    };
    let (csv_file, sto_file) = std::thread::scope(|scope| {
        let (to_writer, filled) = std::sync::mpsc::sync_channel::<(Vec<RowBuffers>, usize)>(1);
        let (to_formatter, emptied) = std::sync::mpsc::sync_channel::<Vec<RowBuffers>>(2);
        let (csv_path, sto_path) = (&csv, &sto);
        let writer = scope.spawn(move || -> Result<_, AnalyzeError> {
            for (pool, used) in filled {
                for (c, t, _, _) in &pool[..used] {
                    csv_file.write_block(c).map_err(io(csv_path))?;
                    sto_file.write_block(t).map_err(io(sto_path))?;
                }
                // The formatter may have stopped already; the buffers are then dropped.
                let _ = to_formatter.send(pool);
            }
            Ok((csv_file, sto_file))
        });
        let mut spare = vec![new_pool(), new_pool()];
        for group in blocks.chunks(GROUP) {
            // A closed channel means the writer failed: its error is returned by `join`.
            let Some(mut pool) = spare.pop().or_else(|| emptied.recv().ok()) else {
                break;
            };
            pool[..group.len()].par_iter_mut().zip(group).for_each(
                |((body, sto, row, acc), &b)| {
                    body.clear();
                    sto.clear();
                    acc.clear();
                    acc.resize(width, (f64::INFINITY, f64::NEG_INFINITY, 0.0f64, 0usize));
                    for k in b * BLOCK..((b + 1) * BLOCK).min(n) {
                        row.clear();
                        source.fill(k, row);
                        for (a, &v) in acc.iter_mut().zip(row.iter()) {
                            if v.is_finite() {
                                *a = (a.0.min(v), a.1.max(v), a.2.max(v.abs()), a.3 + 1);
                            }
                        }
                        crate::output::push_table_row(body, sto, row);
                    }
                },
            );
            for (_, _, _, a) in &pool[..group.len()] {
                for (x, y) in acc.iter_mut().zip(a) {
                    *x = (x.0.min(y.0), x.1.max(y.1), x.2.max(y.2), x.3 + y.3);
                }
            }
            if to_writer.send((pool, group.len())).is_err() {
                break;
            }
        }
        drop(to_writer);
        writer.join().unwrap_or_else(|_| {
            Err(AnalyzeError::Io {
                path: csv.clone(),
                source: std::io::Error::other("the writing thread panicked"),
            })
        })
    })?;
    let summary = summarize(model, result, &cols, &acc);
    let json = dir.join(format!("{}.json", result.name));
    let text = serde_json::to_string_pretty(&summary).map_err(|e| AnalyzeError::Io {
        path: json.clone(),
        source: std::io::Error::other(e),
    })?;
    let mut files = vec![csv_file, sto_file];
    let extra = extra(&summary).map_err(|(name, message)| AnalyzeError::Io {
        path: dir.join(name),
        source: std::io::Error::other(message),
    })?;
    for (name, contents) in extra {
        let path = dir.join(name);
        let mut f = crate::output::AtomicFile::create(&path).map_err(io(&path))?;
        f.writer()
            .write_all(contents.as_bytes())
            .map_err(io(&path))?;
        files.push(f);
    }
    let mut json_file = crate::output::AtomicFile::create(&json).map_err(io(&json))?;
    json_file
        .writer()
        .write_all(text.as_bytes())
        .map_err(io(&json))?;
    files.push(json_file);
    // The files of a trial are replaced together (none if any of them fails).
    crate::output::AtomicFile::commit_all(files)
        .map_err(|(path, source)| AnalyzeError::Io { path, source })?;
    Ok(summary)
}

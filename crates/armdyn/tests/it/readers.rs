//! The input readers' checks (issues 11 and 12): every malformed or partial input is an error
//! that names the file, the line (or byte) and what is wrong, or a typed warning with the
//! frames as the file counts them and their times.
//!
//! - sensor CSV (the `csv` crate): row widths, decimal commas, non-finite and non-numeric
//!   cells, the time column (strictly increasing, at `rate_hz`, no missing samples), and how
//!   much of the trial the force covers;
//! - TRC: reversed or duplicated times, `Frame#` jumps, the streamed file equal to the text;
//! - duplicate marker labels (an error where the analysis uses the label, else a warning);
//! - NaN analog samples; a missing sensor channel; an unreadable C3D point section.

use armdyn::analyze::{
    AnalogChannels, AnalyzeError, StaticTrial, TrialOptions, analyze_data, analyze_trial,
    calibrate_subject,
};
use armdyn::kinematics::markers::{MarkerData, MarkerError};
use armdyn::subject::{ForceCsv, SensorConfig};
use armdyn::synth::{SynthConfig, VirtualLab, virtual_lab};
use armdyn::warning::{Warning, WarningKind};
use std::path::Path;

fn lab() -> VirtualLab {
    let cfg: SynthConfig = toml::from_str(
        r#"
duration_s = 4.0
static_s = 1.5
marker_noise_mm = 0.0
seed = 3
[elbow]
fe = { kind = "sine", offset_deg = 60, amplitude_deg = 30, period_s = 2 }
"#,
    )
    .unwrap();
    virtual_lab(&cfg, Path::new("<test>")).unwrap()
}

fn csv_settings(file: &str, rate_hz: f64, time_column: Option<usize>) -> ForceCsv {
    ForceCsv {
        file: file.into(),
        rate_hz,
        force_columns: [1, 2, 3],
        moment_columns: None,
        time_offset_s: 0.0,
        header_rows: 1,
        time_column,
    }
}

fn sensor() -> SensorConfig {
    toml::from_str("side = \"r\"\norigin = \"r_hand\"\nrotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]")
        .unwrap()
}

/// Reads `text` as the sensor CSV of trial `t.c3d` (40 frames at 20 Hz).
fn read_csv(dir: &Path, text: &str, csv: &ForceCsv) -> Result<AnalogChannels, String> {
    std::fs::write(dir.join("t.csv"), text).unwrap();
    AnalogChannels::from_csv(&sensor(), csv, &dir.join("t.c3d"), 20.0, 40, 0.0)
        .map_err(|e| e.to_string())
}

fn assert_err(r: Result<AnalogChannels, String>, needles: &[&str]) {
    let e = r.expect_err("an error");
    for n in needles {
        assert!(e.contains(n), "'{n}' not in: {e}");
    }
}

#[test]
fn sensor_csv_rows_cells_and_separators_are_checked() {
    let dir = armdyn_testkit::fresh_dir("readers-csv-cells");
    let csv = csv_settings("t.csv", 10.0, None);
    let ok = "t,fx,fy,fz\n0,1,2,3\n0.1,3,4,5\n0.2,5,6,7\n";
    read_csv(&dir, ok, &csv).unwrap();
    // A row of another width than the header, naming the file, the line and both widths; a
    // longer row suggests decimal commas.
    assert_err(
        read_csv(&dir, "t,fx,fy,fz\n0,1,2,3\n0.1,3,4,5,5\n", &csv),
        &[
            "t.csv",
            "line 3 has 5 fields where the header (line 1) has 4",
            "decimal commas",
        ],
    );
    // Without a header, the first row sets the width.
    let mut no_header = csv.clone();
    no_header.header_rows = 0;
    assert_err(
        read_csv(&dir, "0,1,2,3\n0.1,3,4\n", &no_header),
        &["line 2 has 3 fields where the first row (line 1) has 4"],
    );
    // Decimal commas between semicolons: the cell is named with the hint, not quoted.
    assert_err(
        read_csv(&dir, "t;fx;fy;fz\n0;1,5;2,3;3,25\n", &csv),
        &[
            "line 2, column 1 (Fx): not a number",
            "decimal comma",
            "'.' decimals",
        ],
    );
    // ';' with '.' decimals is read.
    let a = read_csv(&dir, "t;fx;fy;fz\n0;1.5;2;3\n0.1;2.5;2;3\n", &csv).unwrap();
    assert!((a.channel(0)[1] - 2.0).abs() < 1e-12, "{:?}", a.channel(0));
    // Tab-separated with decimal commas.
    assert_err(
        read_csv(&dir, "t\tfx\tfy\tfz\n0\t1,5\t2\t3\n", &csv),
        &["line 2, column 1 (Fx): not a number", "decimal comma"],
    );
    // Non-finite and non-numeric cells, by line and column (counted from 0).
    assert_err(
        read_csv(&dir, "t,fx,fy,fz\n0,1,2,3\n0.1,1,NaN,3\n", &csv),
        &["line 3, column 2 (Fy): not a finite number"],
    );
    assert_err(
        read_csv(&dir, "t,fx,fy,fz\n0,1,2,inf\n", &csv),
        &["line 2, column 3 (Fz): not a finite number"],
    );
    assert_err(
        read_csv(&dir, "t,fx,fy,fz\n0,1,2,3\n0.1,1,secret,3\n", &csv),
        &["line 3, column 2 (Fy): not a number"],
    );
    let e = read_csv(&dir, "t,fx,fy,fz\n0,1,secret,3\n", &csv).unwrap_err();
    assert!(
        !e.contains("secret"),
        "a message never quotes the file: {e}"
    );
    // A column asked for that the rows do not have.
    let mut wide = csv.clone();
    wide.force_columns = [1, 2, 7];
    assert_err(
        read_csv(&dir, ok, &wide),
        &["column 7 (Fz) is not in the file: its rows have 4 fields"],
    );
    // Too few rows.
    assert_err(
        read_csv(&dir, "t,fx,fy,fz\n0,1,2,3\n", &csv),
        &["1 rows of numbers after the 1 header rows"],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sensor_csv_times_must_strictly_increase_at_the_stated_rate() {
    let dir = armdyn_testkit::fresh_dir("readers-csv-times");
    let csv = csv_settings("t.csv", 10.0, Some(0));
    let rows = |times: &[f64]| {
        let mut s = String::from("t,fx,fy,fz\n");
        for (i, t) in times.iter().enumerate() {
            s += &format!("{t},{i},0,0\n");
        }
        s
    };
    // Reversed and duplicated times name both lines.
    assert_err(
        read_csv(&dir, &rows(&[0.0, 0.1, 0.2, 0.15, 0.3]), &csv),
        &[
            "line 5: time 0.15 s is not after 0.2 s on line 4",
            "go backwards",
        ],
    );
    assert_err(
        read_csv(&dir, &rows(&[0.0, 0.1, 0.1, 0.2]), &csv),
        &[
            "line 4: time 0.1 s is not after 0.1 s on line 3",
            "duplicated",
        ],
    );
    // Times at another rate than rate_hz.
    assert_err(
        read_csv(&dir, &rows(&[0.0, 0.01, 0.02, 0.03]), &csv),
        &["100.0000 Hz", "rate_hz = 10"],
    );
    // A dropped stretch (0.3 → 0.6: 3 samples) is named by its lines.
    let times: Vec<f64> = (0..30)
        .map(|i| f64::from(i) / 10.0 + if i > 3 { 0.2 } else { 0.0 })
        .collect();
    let mut fast = csv.clone();
    fast.rate_hz = 29.0 / (times[29] - times[0]);
    assert_err(
        read_csv(&dir, &rows(&times), &fast),
        &[
            "lines 5–6: the time jumps 0.300000 s",
            "samples are missing",
        ],
    );
    // Good times are the sensor's clock: a recording starting at 0.5 s on its clock with
    // time_offset_s = 0 covers the frames from 0.5 s on.
    let a = read_csv(
        &dir,
        &rows(
            &(0..20)
                .map(|i| 0.5 + f64::from(i) / 10.0)
                .collect::<Vec<_>>(),
        ),
        &csv,
    )
    .unwrap();
    let fx = a.channel(0);
    assert!(fx[9].is_nan() && fx[10].abs() < 1e-12, "{fx:?}");
    // Frame 11 at 0.55 s lies halfway between rows 0 and 1 (Fx 0 and 1).
    assert!((fx[11] - 0.5).abs() < 1e-12, "{fx:?}");
    let cov = a.csv.as_ref().unwrap();
    assert_eq!((cov.rows, cov.frames.clone()), (20, 10..40));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Writes the lab's sensor channels (all rates as recorded) for samples `rows` as a CSV with
/// a time column; returns the `[sensor.csv]` settings.
fn lab_csv(lab: &VirtualLab, dir: &Path, rows: std::ops::Range<usize>) -> ForceCsv {
    let a = &lab.analogs;
    let s = lab.subject.sensor.as_ref().unwrap();
    let idx: Vec<usize> = s
        .channels
        .iter()
        .map(|l| a.labels.iter().position(|x| x == l).unwrap())
        .collect();
    let mut text = String::from("time,fx,fy,fz,mx,my,mz\n");
    for k in rows {
        text += &format!("{}", k as f64 / a.rate_hz);
        for &i in &idx {
            text += &format!(",{}", a.channel(i)[k]);
        }
        text.push('\n');
    }
    std::fs::write(dir.join("dynamic-forces.csv"), text).unwrap();
    ForceCsv {
        file: "{trial}-forces.csv".into(),
        rate_hz: a.rate_hz,
        force_columns: [1, 2, 3],
        moment_columns: Some([4, 5, 6]),
        time_offset_s: 0.0,
        header_rows: 1,
        time_column: Some(0),
    }
}

/// The sensor's warnings about its data (this lab's elbow moves from the first frame, so its
/// bias window is also named, as `tests/it/checks.rs` tests: that one is left out here).
fn sensor_warnings(w: &[Warning]) -> Vec<&Warning> {
    w.iter()
        .filter(|w| w.kind == WarningKind::Sensor && !w.message.contains("bias_seconds"))
        .collect()
}

/// A CSV that covers the first 40 % of the trial: the loads after it are empty, and a named
/// warning says how much the force covers and which frames (as the file counts them) and
/// times are left without it. The same CSV covering the whole trial gives the C3D's loads.
#[test]
fn a_short_sensor_csv_is_named_with_the_frames_it_leaves_empty() {
    let lab = lab();
    let dir = armdyn_testkit::fresh_dir("readers-coverage");
    let model = calibrate_subject(
        &lab.subject,
        Path::new("s.toml"),
        &StaticTrial::data(&lab.static_markers),
    )
    .unwrap();
    let m = &lab.dynamic_markers;
    let n = m.frame_count();
    let per_frame = (lab.analogs.rate_hz / m.rate_hz).round() as usize;
    let samples = lab.analogs.samples;
    let trial = dir.join("dynamic.c3d");
    let run = |csv: ForceCsv| {
        let mut model = model.clone();
        model.subject.sensor.as_mut().unwrap().csv = Some(csv.clone());
        let s = model.subject.sensor.as_ref().unwrap();
        let a = AnalogChannels::from_csv(
            s,
            &csv,
            &trial,
            m.rate_hz,
            n,
            model.subject.processing.lowpass_hz,
        )
        .unwrap();
        let mut markers = m.clone();
        markers.source = trial.clone();
        analyze_data(&model, &markers, &a, &TrialOptions::default()).unwrap()
    };
    let whole = run(lab_csv(&lab, &dir, 0..samples));
    assert!(
        sensor_warnings(&whole.warnings).is_empty(),
        "{:?}",
        whole.warnings
    );
    let cut = 2 * n / 5 * per_frame;
    let short = run(lab_csv(&lab, &dir, 0..cut));
    let w = sensor_warnings(&short.warnings);
    assert_eq!(w.len(), 1, "{:?}", short.warnings);
    let span = w[0].frames.unwrap();
    let last_covered = (cut - 1) / per_frame; // held-frame index of the last covered frame
    let tl = m.timeline();
    assert_eq!(span.first, tl.frame_number(last_covered + 1));
    assert_eq!(span.last, tl.frame_number(n - 1));
    assert!((span.start_s - tl.time_s(last_covered + 1)).abs() < 1e-12);
    let pct = format!("{:.1} %", 100.0 * (last_covered + 1) as f64 / n as f64);
    assert!(
        w[0].message.contains(&pct)
            && w[0].message.contains("dynamic-forces.csv")
            && w[0].message.contains(&span.to_string()),
        "{}",
        w[0].message
    );
    // Covered frames carry the whole-file loads (the resampled force is the same away from
    // the end, where the low-pass sees the cut); the rest is empty.
    let (f_whole, f_short) = (
        &whole.arms[0].loads.wrist.lab.force,
        &short.arms[0].loads.wrist.lab.force,
    );
    let peak = f_whole.iter().map(|f| f.norm()).fold(0.0, f64::max);
    for k in 0..last_covered / 2 {
        assert!(
            (f_whole[k] - f_short[k]).norm() < 1e-6 * peak,
            "frame {k}: {} vs {}",
            f_whole[k],
            f_short[k]
        );
    }
    assert!(f_short[last_covered + 1..].iter().all(|f| f.x.is_nan()));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// NaN analog samples blank frames with a named warning: the channel, the frames as the file
/// counts them and their times. A missing channel lists the channels there are.
#[test]
fn nan_analog_samples_and_missing_channels_are_named() {
    let lab = lab();
    let model = calibrate_subject(
        &lab.subject,
        Path::new("s.toml"),
        &StaticTrial::data(&lab.static_markers),
    )
    .unwrap();
    let m = &lab.dynamic_markers;
    let per_frame = (lab.analogs.rate_hz / m.rate_hz).round() as usize;
    let mut a = lab.analogs.clone();
    let fz = a.labels.iter().position(|l| l == "Fz").unwrap();
    // Samples of frames 200–209 (indices into the file), one in three of them.
    for s in (200 * per_frame..210 * per_frame).step_by(3) {
        a.channel_mut(fz)[s] = f64::NAN;
    }
    a.channel_mut(fz)[205 * per_frame] = f64::INFINITY;
    let r = analyze_data(&model, m, &a, &TrialOptions::default()).unwrap();
    let w = sensor_warnings(&r.warnings);
    assert_eq!(w.len(), 1, "{:?}", r.warnings);
    let tl = m.timeline();
    let span = w[0].frames.unwrap();
    assert_eq!(
        (span.first, span.last),
        (tl.frame_number(200), tl.frame_number(209))
    );
    assert!((span.end_s - tl.time_s(209)).abs() < 1e-12);
    assert!(
        w[0].message.contains("'Fz'") && w[0].message.contains("NaN or infinite"),
        "{}",
        w[0].message
    );
    assert!(r.arms[0].loads.wrist.lab.force[205].x.is_nan());
    // A lost packet (all six channels at once): one warning naming them all.
    let mut a = lab.analogs.clone();
    for c in 0..a.labels.len() {
        a.channel_mut(c)[300 * per_frame..302 * per_frame].fill(f64::NAN);
    }
    let r = analyze_data(&model, m, &a, &TrialOptions::default()).unwrap();
    let w = sensor_warnings(&r.warnings);
    assert_eq!(w.len(), 1, "{:?}", r.warnings);
    assert!(
        w[0].message.starts_with(
            "sensor channels 'Fx', 'Fy', 'Fz', 'Mx', 'My', 'Mz': 20 analog samples each"
        ) && w[0].message.contains("empty in 2 frames"),
        "{}",
        w[0].message
    );
    // Without the NaN: no such warning.
    let r = analyze_data(&model, m, &lab.analogs, &TrialOptions::default()).unwrap();
    assert!(sensor_warnings(&r.warnings).is_empty(), "{:?}", r.warnings);
    // A sensor channel that is not there: the channels that exist are listed.
    let mut a = lab.analogs.clone();
    a.labels[fz] = "Force.Fz1".into();
    let e = analyze_data(&model, m, &a, &TrialOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("channel 'Fz' not found among the 6 analog channels")
            && e.contains("Fx, Fy, Force.Fz1, Mx, My, Mz"),
        "{e}"
    );
}

/// The lab's dynamic trial as a C3D with extra markers `extra` (label, copy of marker i).
fn write_trial(lab: &VirtualLab, path: &Path, extra: &[(&str, usize)]) {
    let m = &lab.dynamic_markers;
    let mut labels = m.labels.clone();
    let mut data: Vec<Vec<[f64; 3]>> = m
        .positions
        .iter()
        .map(|p| {
            p.iter()
                .map(|v| [v.x * 1e3, v.y * 1e3, v.z * 1e3])
                .collect()
        })
        .collect();
    for &(l, i) in extra {
        labels.push(l.into());
        data.push(data[i].clone());
    }
    armdyn_c3d::C3dWriter::new(m.rate_hz)
        .points(labels, "mm", data)
        .analogs(
            lab.analogs.rate_hz,
            lab.analogs.labels.clone(),
            vec!["N".into(); lab.analogs.labels.len()],
            lab.analogs.to_channels(),
        )
        .write_to_path(path)
        .unwrap();
}

/// A duplicated label that the analysis tracks is refused, naming both markers; one it does
/// not use is a reader warning naming the label and the markers.
#[test]
fn duplicate_labels_are_refused_where_used_and_warned_otherwise() {
    let lab = lab();
    let dir = armdyn_testkit::fresh_dir("readers-dup");
    let model = calibrate_subject(
        &lab.subject,
        Path::new("s.toml"),
        &StaticTrial::data(&lab.static_markers),
    )
    .unwrap();
    let labels = &lab.dynamic_markers.labels;
    // A forearm tracking marker that the dynamic trial holds.
    let (used, at) = model.calibrations[0]
        .forearm
        .markers
        .iter()
        .find_map(|m| Some((m.clone(), lab.dynamic_markers.find(m, &lab.subject.labels)?)))
        .unwrap();
    let n = labels.len();
    // An unused duplicate: analysed, with a warning.
    let trial = dir.join("extra.c3d");
    write_trial(&lab, &trial, &[("EXTRA", 0), ("EXTRA", 1)]);
    let r = analyze_trial(&model, &trial, &TrialOptions::default()).unwrap();
    let w: Vec<&Warning> = r
        .warnings
        .iter()
        .filter(|w| w.message.contains("'EXTRA'"))
        .collect();
    assert_eq!(w.len(), 1, "{:?}", r.warnings);
    assert_eq!(w[0].kind, WarningKind::Reader);
    assert!(
        w[0].message.contains(&format!(
            "label 'EXTRA' is given to 2 points (#{}, #{}",
            n + 1,
            n + 2
        )),
        "{}",
        w[0].message
    );
    // A used one (a copy of another marker under the forearm's label): refused.
    let trial = dir.join("dup.c3d");
    write_trial(&lab, &trial, &[(labels[at].as_str(), (at + 1) % n)]);
    let e = analyze_trial(&model, &trial, &TrialOptions::default()).unwrap_err();
    assert!(
        matches!(
            &e,
            AnalyzeError::Markers(MarkerError::AmbiguousLabel { indices, .. })
                if indices == &[at, n]
        ),
        "{e:?}"
    );
    let text = e.to_string();
    assert!(
        text.contains("dup.c3d")
            && text.contains(&format!("{used} is ambiguous"))
            && text.contains(&format!("markers #{} and #{}", at + 1, n + 1)),
        "{text}"
    );
    // In a TRC too (a reader warning at least; the same check at analysis).
    let tab = "PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n100\t100\t2\t3\tmm\nFrame#\tTime\tA\t\t\tB\t\t\tA\t\t\nx\t\tX1\tY1\tZ1\tX2\tY2\tZ2\tX3\tY3\tZ3\n1\t0\t1\t2\t3\t4\t5\t6\t7\t8\t9\n2\t0.01\t1\t2\t3\t4\t5\t6\t7\t8\t9\n";
    let t = MarkerData::from_trc(tab, Path::new("x.trc"), None).unwrap();
    assert!(
        t.warnings
            .iter()
            .any(|w| w.contains("label 'A' is given to 2 markers (#1, #3")),
        "{:?}",
        t.warnings
    );
    let map = Default::default();
    let e = t.check_unambiguous(["A"], &map).unwrap_err().to_string();
    assert!(e.contains("markers #1 and #3"), "{e}");
    t.check_unambiguous(["B"], &map).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

const TRC: &str = "PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n100\t100\t4\t1\tmm\nFrame#\tTime\tA\t\t\nx\t\tX1\tY1\tZ1\n";

fn trc(rows: &[(usize, f64)]) -> String {
    let mut s = TRC.to_string();
    for (f, t) in rows {
        s += &format!("{f}\t{t}\t1\t2\t3\n");
    }
    s
}

#[test]
fn trc_times_must_strictly_increase_and_frame_numbers_are_checked() {
    let file = Path::new("x.trc");
    let ok = MarkerData::from_trc(
        &trc(&[(1, 0.0), (2, 0.01), (3, 0.02), (4, 0.03)]),
        file,
        None,
    )
    .unwrap();
    assert!(ok.warnings.is_empty(), "{:?}", ok.warnings);
    let e = MarkerData::from_trc(&trc(&[(1, 0.0), (2, 0.01), (3, 0.005)]), file, None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("x.trc: line 8: Time 0.005 s is not after 0.01 s on line 7")
            && e.contains("backwards"),
        "{e}"
    );
    let e = MarkerData::from_trc(&trc(&[(1, 0.0), (2, 0.01), (3, 0.01)]), file, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 8") && e.contains("duplicated"), "{e}");
    // A Frame# that skips: a warning naming the line; frames are counted on.
    let m = MarkerData::from_trc(
        &trc(&[(1, 0.0), (2, 0.01), (5, 0.02), (6, 0.03)]),
        file,
        None,
    )
    .unwrap();
    assert!(
        m.warnings
            .iter()
            .any(|w| w.contains("first on line 8 (frame 5 after 2)")),
        "{:?}",
        m.warnings
    );
    // A Time column at another rate than DataRate.
    let m =
        MarkerData::from_trc(&trc(&[(1, 0.0), (2, 0.1), (3, 0.2), (4, 0.3)]), file, None).unwrap();
    assert!(
        m.warnings
            .iter()
            .any(|w| w.contains("the Time column spans 0.3000 s")),
        "{:?}",
        m.warnings
    );
    // Rows cut short cannot claim more memory than 64× the text: 10 000 markers named,
    // rows of one cell.
    let mut big = String::from("PathFileType\t4\nDataRate\tUnits\n100\tmm\nFrame#\tTime");
    for i in 0..10_000 {
        big += &format!("\tM{i}\t\t");
    }
    big += "\n\n";
    big += &"1\n".repeat(20_000);
    let e = MarkerData::from_trc(&big, file, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("64 times the file's size"), "{e}");
}

/// The file's clock (issue 23): a TRC's start is its first row's `Time` (0.23 s at `Frame#`
/// 23, not `(23 − 1) / 100`), then one frame per `1 / DataRate`; a first row without a `Time`
/// is one frame before the next row's; a file without any `Time` starts at its first
/// `(Frame# − 1) / DataRate`.
#[test]
fn a_trc_starts_at_its_first_rows_time() {
    let file = Path::new("x.trc");
    let tl = MarkerData::from_trc(&trc(&[(23, 0.23), (24, 0.24), (25, 0.25)]), file, None)
        .unwrap()
        .timeline();
    assert_eq!(
        (tl.frame_number(0), tl.time_s(0), tl.time_s(2)),
        (23, 0.23, 0.25)
    );
    let untimed = trc(&[(23, 0.23), (24, 0.24)]).replace("23\t0.23\t", "23\t\t");
    let tl = MarkerData::from_trc(&untimed, file, None)
        .unwrap()
        .timeline();
    assert_eq!((tl.time_s(0), tl.time_s(1)), (0.23, 0.24));
    let timeless = untimed.replace("24\t0.24\t", "24\t\t");
    let tl = MarkerData::from_trc(&timeless, file, None)
        .unwrap()
        .timeline();
    assert_eq!((tl.time_s(0), tl.time_s(1)), (0.22, 0.23));
}

/// The file is decoded line by line; the result equals parsing the whole text.
#[test]
fn a_trc_file_streams_to_what_its_text_parses_to() {
    let Some(p) = armdyn_testkit::data("fei-nta-wheelchair-propulsion/trial-03/wc3.trc") else {
        return;
    };
    let streamed = MarkerData::read(&p, None).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    let parsed = MarkerData::from_trc(&text, &p, None).unwrap();
    assert_eq!(format!("{streamed:?}"), format!("{parsed:?}"));
    assert_eq!(streamed.frame_count(), 1245);
    // Capacity is trimmed to the frames (no doubling slack left).
    assert!(streamed.positions.iter().all(|p| p.capacity() == p.len()));
}

/// A C3D whose data section is cut off is an unreadable point section, named with the file
/// and the byte offset (it was reported as "sensor: 0 analog samples"); a file that is not a
/// C3D says so.
#[test]
fn an_unreadable_point_section_and_a_non_c3d_file_are_named() {
    let lab = lab();
    let dir = armdyn_testkit::fresh_dir("readers-points");
    let full = dir.join("full.c3d");
    write_trial(&lab, &full, &[]);
    let c3d = armdyn_c3d::read_file(&full, &Default::default()).unwrap();
    let start = c3d.data_start_byte();
    let bytes = std::fs::read(&full).unwrap();
    let cut = dir.join("cut.c3d");
    std::fs::write(&cut, &bytes[..start + 100]).unwrap();
    let e = MarkerData::read(&cut, None).unwrap_err().to_string();
    assert!(
        e.contains("cut.c3d: unreadable point section")
            && e.contains(&format!("byte offset {start}"))
            && e.contains("no frame"),
        "{e}"
    );
    let model = calibrate_subject(
        &lab.subject,
        Path::new("s.toml"),
        &StaticTrial::data(&lab.static_markers),
    )
    .unwrap();
    let e = analyze_trial(&model, &cut, &TrialOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("unreadable point section") && !e.contains("analog samples"),
        "{e}"
    );
    // The points of the whole file, moved or copied, are the same.
    let mut c = c3d.clone();
    let moved = MarkerData::take_from_c3d(&mut c, &full, None).unwrap();
    assert_eq!(moved, MarkerData::from_c3d(&c3d, &full, None).unwrap());
    assert_eq!(moved, MarkerData::read(&full, None).unwrap());
    assert!(c.points.xyz.is_empty() && !c.analogs.data.is_empty());
    // An analog-only recording is not a marker trial.
    let analog_only = dir.join("analog.c3d");
    armdyn_c3d::C3dWriter::new(100.0)
        .analogs(
            1000.0,
            vec!["Fz".into()],
            vec!["N".into()],
            vec![vec![0.0; 1000]],
        )
        .write_to_path(&analog_only)
        .unwrap();
    let e = MarkerData::read(&analog_only, None).unwrap_err();
    assert!(
        matches!(e, MarkerError::NoPoints { .. }) && e.to_string().contains("analog-only"),
        "{e}"
    );
    // A text file named .c3d.
    let text = dir.join("text.c3d");
    std::fs::write(&text, TRC.repeat(100)).unwrap();
    let e = MarkerData::read(&text, None).unwrap_err().to_string();
    assert!(
        e.contains("not a C3D file (first byte 0x50, second byte 0x61") && e.contains("text file"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

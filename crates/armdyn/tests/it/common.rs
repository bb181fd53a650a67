//! Helpers shared by the integration tests.
#![allow(dead_code)]
use std::path::PathBuf;

/// The read-only `shared/` folder beside the project's root (override with `ARMDYN_SHARED`).
pub fn shared() -> PathBuf {
    let p = std::env::var_os("ARMDYN_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared")));
    assert!(
        p.join("reference").is_dir(),
        "shared data not found at {} (set ARMDYN_SHARED)",
        p.display()
    );
    p
}

/// A CSV file as its header and rows of f64.
pub fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|rec| {
            rec.unwrap()
                .iter()
                .map(|s| {
                    if s.is_empty() {
                        f64::NAN
                    } else {
                        s.parse().unwrap()
                    }
                })
                .collect()
        })
        .collect();
    (header, rows)
}

/// Column `name` of a parsed CSV.
pub fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    rows.iter().map(|r| r[i]).collect()
}

/// Writes a TRC file (metres, `rate_hz`) of `labels` and their trajectories.
pub fn write_trc(
    path: &std::path::Path,
    rate_hz: f64,
    labels: &[String],
    positions: &[Vec<nalgebra::Vector3<f64>>],
) {
    write_trc_from(path, rate_hz, labels, positions, 1, 0.0);
}

/// As [`write_trc`], its first row numbered `first_frame` (`Frame#`) at `start_s` (`Time`).
pub fn write_trc_from(
    path: &std::path::Path,
    rate_hz: f64,
    labels: &[String],
    positions: &[Vec<nalgebra::Vector3<f64>>],
    first_frame: usize,
    start_s: f64,
) {
    let n = positions[0].len();
    let mut s = format!(
        "PathFileType\t4\t(X/Y/Z)\tp.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n{rate_hz}\t{rate_hz}\t{n}\t{}\tm\nFrame#\tTime",
        labels.len()
    );
    for l in labels {
        s += &format!("\t{l}\t\t");
    }
    s += "\n\t";
    for i in 1..=labels.len() {
        s += &format!("\tX{i}\tY{i}\tZ{i}");
    }
    s += "\n";
    for k in 0..n {
        let t = if start_s == 0.0 {
            k as f64 / rate_hz
        } else {
            // As a lab's exporter prints it: the time to 6 decimals.
            ((start_s + k as f64 / rate_hz) * 1e6).round() / 1e6
        };
        s += &format!("{}\t{t}", first_frame + k);
        for p in positions {
            s += &format!("\t{}\t{}\t{}", p[k].x, p[k].y, p[k].z);
        }
        s += "\n";
    }
    std::fs::write(path, s).unwrap();
}

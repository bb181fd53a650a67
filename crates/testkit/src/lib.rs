//! The helpers the workspace's integration tests share (`tests/it/*.rs` of `armdyn`,
//! `armdyn-c3d`, `armdyn-study`, `armdyn-signal`, `armdyn-stats` and the command line): where
//! the shared data are and the label maps of its recordings ([`labels`]), fresh temporary
//! folders, JSON and CSV files read back, a TRC file written, a process's output as text. A
//! `[dev-dependencies]` entry only, never published.
//!
//! # Why no armdyn type is here
//!
//! The kit depends on no crate of the workspace, only on `csv` and `serde_json`, so that
//! `cargo test -p armdyn-signal` (or `-p armdyn-c3d`, `-p armdyn-stats`) builds no `armdyn`.
//! A helper that takes or returns an `armdyn` type (the virtual lab calibrated then analysed
//! in memory) would make the kit depend on `armdyn` while `armdyn` dev-depends on the kit.
//! Cargo allows that cycle, and `armdyn`'s integration tests would link one `armdyn`; but
//! `armdyn`'s unit tests (the library compiled again, with `cfg(test)`) would see the kit's
//! `armdyn` as another crate whose types do not unify with theirs. And the split costs
//! nothing: the in-memory helpers serve `armdyn`'s own tests only (the command line's and the
//! study's tests run the binary, or the study, on files; none calibrates in memory), so they
//! stay in `crates/armdyn/tests/it/common.rs`. The TRC writer needs no `MarkerData`: it takes
//! any point indexable by `0..3` (`[f64; 3]`, `nalgebra::Vector3<f64>`). Likewise, the
//! command-line binary's path (`CARGO_BIN_EXE_armdyn`) exists only while the command line's
//! own tests compile, so running it (and reading its user errors) stays in
//! `crates/cli/tests/it/common.rs`.

pub mod labels;

use std::ops::Index;
use std::path::{Path, PathBuf};
use std::process::Output;

/// The read-only `shared/` folder beside the project's root (`ARMDYN_SHARED` overrides),
/// whether or not it is there: for tests that skip, with a message, without it (see [`data`]).
pub fn shared() -> PathBuf {
    std::env::var_os("ARMDYN_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared")))
}

/// [`shared`], asserting that it is there (its `reference/` folder): for tests that need it.
pub fn shared_required() -> PathBuf {
    let p = shared();
    assert!(
        p.join("reference").is_dir(),
        "shared data not found at {} (set ARMDYN_SHARED)",
        p.display()
    );
    p
}

/// The file `shared/<rel>`, or `None`, with a `skipped: … is not here` message on stderr,
/// when it is not there.
pub fn shared_file(rel: &str) -> Option<PathBuf> {
    let p = shared().join(rel);
    if p.is_file() {
        Some(p)
    } else {
        eprintln!("skipped: {} is not here", p.display());
        None
    }
}

/// The recording `shared/data/<rel>`, or `None` (with a message) as [`shared_file`].
pub fn data(rel: &str) -> Option<PathBuf> {
    shared_file(&format!("data/{rel}"))
}

/// `<temp>/armdyn-<name>-<pid>`, removed if it was there and not created: unique to the test
/// process, `name` unique among its tests.
pub fn temp_path(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("armdyn-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// [`temp_path`] created as an empty folder.
pub fn fresh_dir(name: &str) -> PathBuf {
    let d = temp_path(name);
    std::fs::create_dir_all(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display()));
    d
}

/// The JSON file at `path`, parsed; panics naming the file if it is unreadable or not JSON.
pub fn read_json(path: impl AsRef<Path>) -> serde_json::Value {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A CSV file as its header and its rows of numbers: an empty cell is NaN, any other cell
/// must be a number (a test fails on one that is not).
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(number).collect())
        .collect();
    (header, rows)
}

/// A CSV cell as [`read_csv`] reads it: empty is NaN, anything else a number.
fn number(cell: &str) -> f64 {
    if cell.is_empty() {
        f64::NAN
    } else {
        cell.parse()
            .unwrap_or_else(|e| panic!("{cell:?} is not a number: {e}"))
    }
}

/// Column `name` of a CSV parsed by [`read_csv`]; panics if there is none.
pub fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    rows.iter().map(|r| r[i]).collect()
}

/// Column `name` of the CSV file at `path`, read as [`read_csv`] reads its cells (the other
/// columns are not parsed).
pub fn csv_column(path: &Path, name: &str) -> Vec<f64> {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let i = r
        .headers()
        .unwrap()
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name} in {}", path.display()));
    r.records().map(|rec| number(&rec.unwrap()[i])).collect()
}

/// Minimum, maximum and count of the finite values of column `name` of the CSV at `path`
/// (its unit); `(∞, −∞, 0)` when none is finite.
pub fn range_of(path: &Path, name: &str) -> (f64, f64, usize) {
    csv_column(path, name)
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY, 0), |(a, b, n), v| {
            (a.min(v), b.max(v), n + 1)
        })
}

/// The largest change between two consecutive values that are both finite (0 if none), in
/// the values' unit.
pub fn largest_step(v: &[f64]) -> f64 {
    v.windows(2)
        .filter(|w| w[0].is_finite() && w[1].is_finite())
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max)
}

/// Writes a TRC file of `labels` and their trajectories `positions[marker][frame]` (x, y, z
/// in metres; units `m`) at `rate_hz`, rows numbered from 1 at 0 s.
pub fn write_trc<P: Index<usize, Output = f64>>(
    path: &Path,
    rate_hz: f64,
    labels: &[String],
    positions: &[Vec<P>],
) {
    write_trc_from(path, rate_hz, labels, positions, 1, 0.0);
}

/// As [`write_trc`], its first row numbered `first_frame` (`Frame#`) at `start_s` (`Time`,
/// seconds, then printed to 6 decimals as a lab's exporter prints it).
pub fn write_trc_from<P: Index<usize, Output = f64>>(
    path: &Path,
    rate_hz: f64,
    labels: &[String],
    positions: &[Vec<P>],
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
            ((start_s + k as f64 / rate_hz) * 1e6).round() / 1e6
        };
        s += &format!("{}\t{t}", first_frame + k);
        for p in positions {
            s += &format!("\t{}\t{}\t{}", p[k][0], p[k][1], p[k][2]);
        }
        s += "\n";
    }
    std::fs::write(path, s).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

/// A path as a command-line argument (`&str`); panics if it is not UTF-8.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A process's standard error as text (lossy UTF-8).
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A process's standard output as text (lossy UTF-8).
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_cells_empty_are_nan_and_columns_are_found() {
        let d = fresh_dir("testkit-csv");
        let p = d.join("t.csv");
        std::fs::write(&p, "a,b\n1,\n2.5,-3\n").unwrap();
        let (h, rows) = read_csv(&p);
        assert_eq!(h, ["a", "b"]);
        assert_eq!(column(&h, &rows, "a"), [1.0, 2.5]);
        let b = csv_column(&p, "b");
        assert!(b[0].is_nan() && b[1] == -3.0);
        assert_eq!(range_of(&p, "b"), (-3.0, -3.0, 1));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    #[should_panic(expected = "is not a number")]
    fn a_csv_cell_that_is_not_a_number_fails() {
        let d = fresh_dir("testkit-csv-text");
        let p = d.join("t.csv");
        std::fs::write(&p, "a\nx\n").unwrap();
        read_csv(&p);
    }

    #[test]
    fn largest_step_skips_pairs_with_a_gap() {
        assert_eq!(largest_step(&[0.0, 1.0, f64::NAN, 10.0, 12.5]), 2.5);
        assert_eq!(largest_step(&[]), 0.0);
    }

    #[test]
    fn a_trc_has_its_header_frames_and_times() {
        let d = fresh_dir("testkit-trc");
        let p = d.join("t.trc");
        let labels = ["A".to_string()];
        write_trc_from(&p, 100.0, &labels, &[vec![[1.0, 2.0, 3.0]; 2]], 23, 0.23);
        let text = std::fs::read_to_string(&p).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[2], "100\t100\t2\t1\tm");
        assert_eq!(lines[3], "Frame#\tTime\tA\t\t");
        assert_eq!(lines[4], "\t\tX1\tY1\tZ1");
        assert_eq!(lines[5], "23\t0.23\t1\t2\t3");
        assert_eq!(lines[6], "24\t0.24\t1\t2\t3");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_label_map_as_toml() {
        assert_eq!(
            labels::toml(&[("RGH", "RAC"), ("REL", "RLE")]),
            "[labels]\nRGH = \"RAC\"\nREL = \"RLE\"\n"
        );
    }
}

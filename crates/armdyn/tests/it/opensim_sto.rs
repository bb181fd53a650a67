//! The `.sto` armdyn writes, as OpenSim reads it.
//!
//! `dev/sto_fixture/` holds a virtual-lab trial (`synth.toml`) and the `dynamic.sto` and
//! `dynamic.csv` that `armdyn analyze` wrote for it; `dev/verify_sto.py` read that STO with
//! OpenSim (`Storage`, `TimeSeriesTable`, the STO file adapter) and recorded what OpenSim saw
//! in `dev/verify_sto.json`. These tests need no Python: they regenerate the STO from the
//! committed configuration and require it byte-identical to the fixture (so what OpenSim read
//! is what armdyn writes today), then check OpenSim's view against the STO's own content.
//!
//! Byte identity is not fragile here: the virtual lab's noise is armdyn's own seeded xorshift
//! generator, the analysis is deterministic and the values are printed as shortest round-trip
//! float32 text. A change of the writer (header, labels, number format) fails
//! `fixture_is_what_armdyn_writes_today`; the fixture and the JSON must then be regenerated
//! together (commands in `dev/verify_sto.py`).
//!
//! Column indices in the JSON are the file's (0 is `time`), rows are 0-based data rows, and
//! values are exact strings (`"NaN"` for NaN).

use armdyn::analyze::{StaticTrial, TrialOptions, analyze_trial, calibrate_subject, write_outputs};
use armdyn::subject::SubjectFile;
use armdyn::synth::SynthConfig;
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::PathBuf;

fn dev() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/dev"))
}

fn fixture(name: &str) -> PathBuf {
    dev().join("sto_fixture").join(name)
}

/// A parsed STO: header lines before `endheader`, labels, and rows (time first).
struct Sto {
    name: String,
    header: Vec<(String, String)>,
    labels: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Sto {
    fn header(&self, key: &str) -> &str {
        self.header
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
            .unwrap_or_else(|| panic!("STO header has no {key}="))
    }

    fn nan_cells(&self) -> BTreeSet<(usize, usize)> {
        let mut s = BTreeSet::new();
        for (r, row) in self.rows.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                if v.is_nan() {
                    s.insert((r, c));
                }
            }
        }
        s
    }
}

/// Parses armdyn's STO strictly: `<name>`, `key=value` lines, `endheader`, tab-separated labels
/// and rows, every line ending in `\n`, missing values `NaN`.
fn parse_sto(text: &str) -> Sto {
    let body = text
        .strip_suffix('\n')
        .expect("the STO ends with a newline");
    let mut lines = body.split('\n');
    let name = lines.next().expect("name line").to_string();
    assert!(!name.contains('='), "first line is the name, got {name:?}");
    let mut header = Vec::new();
    loop {
        let line = lines.next().expect("endheader");
        if line == "endheader" {
            break;
        }
        let (k, v) = line
            .split_once('=')
            .unwrap_or_else(|| panic!("header line {line:?} is not key=value"));
        header.push((k.to_string(), v.to_string()));
    }
    let labels: Vec<String> = lines
        .next()
        .expect("labels line")
        .split('\t')
        .map(str::to_string)
        .collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            let row: Vec<f64> = l
                .split('\t')
                .map(|s| {
                    assert!(
                        s == "NaN" || s.parse::<f64>().is_ok_and(f64::is_finite),
                        "cell {s:?} is neither a finite number nor NaN"
                    );
                    s.parse().unwrap()
                })
                .collect();
            assert_eq!(row.len(), labels.len(), "row {l:?}");
            row
        })
        .collect();
    Sto {
        name,
        header,
        labels,
        rows,
    }
}

fn committed_sto() -> Sto {
    parse_sto(&std::fs::read_to_string(fixture("dynamic.sto")).unwrap())
}

fn verify_json() -> Value {
    armdyn_testkit::read_json(dev().join("verify_sto.json"))
}

/// An exact value recorded by the script.
fn value(v: &Value) -> f64 {
    let s = v.as_str().expect("values are strings");
    s.parse()
        .unwrap_or_else(|e| panic!("value {s:?} in verify_sto.json: {e}"))
}

fn usize_of(v: &Value) -> usize {
    v.as_u64().expect("a non-negative integer") as usize
}

fn strings(v: &Value) -> Vec<String> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|s| s.as_str().expect("a string").to_string())
        .collect()
}

fn same(a: f64, b: f64) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

fn nan_cells(api: &Value) -> BTreeSet<(usize, usize)> {
    api["nan_cells"]
        .as_array()
        .unwrap()
        .iter()
        .map(|rc| (usize_of(&rc[0]), usize_of(&rc[1])))
        .collect()
}

/// The time vector an API reported equals the STO's first `time_rows` times, and its sampled
/// cells in the first `value_rows` rows equal the STO's.
fn check_values(what: &str, api: &Value, sto: &Sto, time_rows: usize, value_rows: usize) {
    let time: Vec<f64> = api["time"].as_array().unwrap().iter().map(value).collect();
    assert_eq!(time.len(), time_rows, "{what}: length of the time vector");
    for (r, t) in time.iter().enumerate() {
        assert_eq!(*t, sto.rows[r][0], "{what}: time of row {r}");
    }
    let samples = api["samples"].as_array().unwrap();
    let mut checked = 0;
    for s in samples {
        let (r, c, v) = (
            usize_of(&s["row"]),
            usize_of(&s["column"]),
            value(&s["value"]),
        );
        if r >= value_rows {
            continue;
        }
        assert!(
            same(v, sto.rows[r][c]),
            "{what}: row {r} column {c} ({}): OpenSim read {v}, the STO has {}",
            sto.labels[c],
            sto.rows[r][c]
        );
        checked += 1;
    }
    assert!(checked >= 20, "{what}: only {checked} samples checked");
}

#[test]
fn fixture_is_what_armdyn_writes_today() {
    let config = fixture("synth.toml");
    let cfg = SynthConfig::read(&config).unwrap();
    let dir = armdyn_testkit::temp_path("opensim-sto");
    let lab = armdyn::synth::run(&cfg, &config, &dir.join("lab")).unwrap();
    // As `armdyn analyze --subject lab/subject.toml --static lab/static.c3d lab/dynamic.c3d`.
    let subject = SubjectFile::read(&lab.subject_toml).unwrap();
    let model = calibrate_subject(
        &subject,
        &lab.subject_toml,
        &StaticTrial::file(&lab.static_c3d),
    )
    .unwrap();
    let result = analyze_trial(&model, &lab.dynamic_c3d, &TrialOptions::default()).unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    write_outputs(&model, &result, &out).unwrap();
    for name in ["dynamic.sto", "dynamic.csv"] {
        let ours = std::fs::read_to_string(out.join(name)).unwrap();
        let committed = std::fs::read_to_string(fixture(name)).unwrap();
        if ours != committed {
            let line = ours
                .lines()
                .zip(committed.lines())
                .position(|(a, b)| a != b)
                .unwrap_or(ours.lines().count().min(committed.lines().count()));
            panic!(
                "{name}: armdyn now writes a different file than the one OpenSim verified \
                 (first difference at line {}:\n  now:       {:?}\n  committed: {:?})\n\
                 regenerate dev/sto_fixture and dev/verify_sto.json (see dev/verify_sto.py)",
                line + 1,
                ours.lines().nth(line),
                committed.lines().nth(line)
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn fixture_has_gaps_and_matches_its_csv() {
    let sto = committed_sto();
    assert_eq!(sto.labels[0], "time");
    assert_eq!(sto.header("nRows"), sto.rows.len().to_string());
    assert_eq!(sto.header("nColumns"), sto.labels.len().to_string());
    assert_eq!(sto.header("inDegrees"), "yes");
    let nan = sto.nan_cells();
    assert!(
        !nan.is_empty() && nan.len() < sto.rows.len() * sto.labels.len() / 2,
        "the fixture must have some (not mostly) empty cells: {}",
        nan.len()
    );
    assert!(nan.iter().all(|&(_, c)| c > 0), "time is never missing");
    let (header, rows) = armdyn_testkit::read_csv(&fixture("dynamic.csv"));
    assert_eq!(header[0], "time_s");
    assert_eq!(header[1..], sto.labels[1..]);
    assert_eq!(rows.len(), sto.rows.len());
    for (r, (a, b)) in rows.iter().zip(&sto.rows).enumerate() {
        for c in 0..a.len() {
            assert!(
                same(a[c], b[c]),
                "row {r} column {c}: CSV {} STO {}",
                a[c],
                b[c]
            );
        }
    }
}

#[test]
fn opensim_time_series_table_reads_the_sto_exactly() {
    let sto = committed_sto();
    let j = verify_json();
    assert!(
        j["opensim_version"]
            .as_str()
            .is_some_and(|v| v.starts_with('4')),
        "verified with OpenSim {}",
        j["opensim_version"]
    );
    // The script read this very file.
    let file = &j["file"];
    assert_eq!(usize_of(&file["n_data_rows"]), sto.rows.len());
    assert_eq!(strings(&file["labels"]), sto.labels);
    assert_eq!(file["header"]["name"], sto.name.as_str());
    for (k, v) in &sto.header {
        assert_eq!(file["header"][k], v.as_str(), "header {k}");
    }
    assert_eq!(
        file["header"].as_object().unwrap().len(),
        sto.header.len() + 1
    );

    let t = &j["time_series_table"];
    assert_eq!(t["api"], "opensim.TimeSeriesTable(path)");
    assert_eq!(
        usize_of(&t["n_rows"]),
        sto.rows.len(),
        "TimeSeriesTable rows"
    );
    // TimeSeriesTable's columns exclude the independent column `time`.
    assert_eq!(usize_of(&t["n_columns"]), sto.labels.len() - 1);
    assert_eq!(strings(&t["labels"]), sto.labels[1..]);
    check_values("TimeSeriesTable", t, &sto, sto.rows.len(), sto.rows.len());
    assert_eq!(
        nan_cells(t),
        sto.nan_cells(),
        "TimeSeriesTable's NaN cells are the STO's NaN cells"
    );
    assert_eq!(t["reads_file_exactly"], true);
    for cmp in ["vs_sto_text", "vs_csv"] {
        assert_eq!(t[cmp]["same_shape"], true, "{cmp}");
        assert_eq!(t[cmp]["max_abs_diff"].as_f64(), Some(0.0), "{cmp}");
        assert_eq!(t[cmp]["nan_masks_equal"], true, "{cmp}");
    }
    // The header lines arrive as table metadata (the name line as `header`).
    let meta = &t["metadata"];
    assert_eq!(meta["header"], sto.name.as_str());
    for k in ["nRows", "nColumns", "inDegrees"] {
        assert_eq!(meta[k], sto.header(k), "metadata {k}");
    }

    // The STO file adapter (what TimeSeriesTable and, for version > 1, Storage use).
    let a = &j["file_adapter"];
    assert_eq!(usize_of(&a["n_rows"]), sto.rows.len());
    assert_eq!(usize_of(&a["n_columns"]), sto.labels.len() - 1);
    assert_eq!(strings(&a["labels"]), sto.labels[1..]);
    assert_eq!(a["metadata"], *meta);
}

/// Storage reads every row and every NaN of the STO. (armdyn writes `version=2`: with
/// `version=1` Storage takes its legacy reader, which parses rows with C++ `istream >> double`,
/// cannot read `NaN`, and silently dropped every row from the first missing value on — 21 of
/// 51 rows of this fixture.)
#[test]
fn opensim_storage_reads_the_sto_exactly() {
    let sto = committed_sto();
    let j = verify_json();
    let s = &j["storage"];
    assert_eq!(usize_of(&s["n_rows"]), sto.rows.len(), "Storage rows");
    check_values("Storage", s, &sto, sto.rows.len(), sto.rows.len());
    assert_eq!(nan_cells(s), sto.nan_cells(), "Storage's NaN cells");
    assert_eq!(s["reads_file_exactly"], true);
}

/// Why the header says `version=2`: the same file marked `version=1` loses rows in Storage.
#[test]
fn storage_would_lose_rows_with_version_1() {
    let j = verify_json();
    let rows = committed_sto().rows.len();
    let v = &j["storage_header_variants"]["version=1"];
    assert!(
        usize_of(&v["storage_n_rows"]) < rows,
        "the legacy reader read all {rows} rows: version=1 would do"
    );
}

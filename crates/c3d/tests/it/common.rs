//! The helpers of the C3D reader's integration tests: its shared data and its reference JSON
//! files compared with what it reads (the workspace's own helpers are `armdyn-testkit`'s).
#![allow(dead_code)]

use armdyn_testkit::shared;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// A data file under `shared/data/`.
pub fn data(rel: &str) -> PathBuf {
    shared().join("data").join(rel)
}

/// All reference JSON files, sorted.
pub fn reference_jsons() -> Vec<PathBuf> {
    fn walk(d: &Path, out: &mut Vec<PathBuf>) {
        let Ok(rd) = std::fs::read_dir(d) else { return };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "json") {
                out.push(p);
            }
        }
    }
    let mut v = Vec::new();
    walk(&shared().join("reference/c3d"), &mut v);
    v.sort();
    v
}

/// Recursive comparison of `mine` against `reference`: every key of the reference must be
/// present and equal within tolerance (`rel`, `abs`).
pub fn compare(path: &str, mine: &Value, reference: &Value, abs: f64, diffs: &mut Vec<String>) {
    match reference {
        Value::Object(r) => {
            let Some(m) = mine.as_object() else {
                diffs.push(format!("{path}: expected object, got {}", short(mine)));
                return;
            };
            for (k, rv) in r {
                match m.get(k) {
                    Some(mv) => compare(&format!("{path}.{k}"), mv, rv, abs, diffs),
                    None => diffs.push(format!("{path}.{k}: missing (reference {})", short(rv))),
                }
            }
        }
        Value::Array(r) => {
            let Some(m) = mine.as_array() else {
                diffs.push(format!("{path}: expected array, got {}", short(mine)));
                return;
            };
            if m.len() != r.len() {
                diffs.push(format!(
                    "{path}: length {} vs reference {} ({} vs {})",
                    m.len(),
                    r.len(),
                    short(mine),
                    short(reference)
                ));
                return;
            }
            for (i, (mv, rv)) in m.iter().zip(r).enumerate() {
                compare(&format!("{path}[{i}]"), mv, rv, abs, diffs);
            }
        }
        Value::Number(rn) => {
            let b = rn.as_f64().unwrap();
            match mine.as_f64() {
                Some(a) => {
                    if !close(a, b, abs) {
                        diffs.push(format!("{path}: {a} vs reference {b}"));
                    }
                }
                None => diffs.push(format!("{path}: {} vs reference {b}", short(mine))),
            }
        }
        _ => {
            if mine != reference {
                diffs.push(format!(
                    "{path}: {} vs reference {}",
                    short(mine),
                    short(reference)
                ));
            }
        }
    }
}

pub fn close(a: f64, b: f64, abs: f64) -> bool {
    (a - b).abs() <= 1e-5 * a.abs().max(b.abs()) + 1e-6 + abs
}

pub fn short(v: &Value) -> String {
    let s = v.to_string();
    if s.len() > 120 {
        format!("{}…", &s[..120])
    } else {
        s
    }
}

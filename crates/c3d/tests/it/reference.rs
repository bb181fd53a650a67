//! Every C3D file under `shared/data/` against its reference JSON (`shared/reference/c3d/`).

use crate::common;

use armdyn_c3d::{C3d, ReadOptions, read_file};
use armdyn_testkit::{read_json, shared};
use common::*;
use serde_json::Value;

fn without(v: &Value, keys: &[&str]) -> Value {
    let mut v = v.clone();
    if let Some(o) = v.as_object_mut() {
        for k in keys {
            o.remove(*k);
        }
    }
    v
}

fn has_null(v: &Value) -> bool {
    match v {
        Value::Null => true,
        Value::Array(a) => a.iter().any(has_null),
        _ => false,
    }
}

fn compare_parameters(mine: &Value, reference: &Value, diffs: &mut Vec<String>) {
    let mine = mine.as_array().unwrap();
    for rg in reference.as_array().unwrap() {
        let id = rg["id"].as_u64().unwrap();
        let Some(mg) = mine.iter().find(|g| g["id"].as_u64() == Some(id)) else {
            diffs.push(format!(
                "parameters: group id {id} ({}) missing",
                rg["group"]
            ));
            continue;
        };
        let gname = rg["group"].as_str().unwrap_or("<none>");
        compare(
            &format!("parameters.{gname}.group"),
            &mg["group"],
            &rg["group"],
            0.0,
            diffs,
        );
        if rg.get("locked").is_some() {
            compare(
                &format!("parameters.{gname}.locked"),
                &mg["locked"],
                &rg["locked"],
                0.0,
                diffs,
            );
        }
        let mps = mg["parameters"].as_array().unwrap();
        for rp in rg["parameters"].as_array().unwrap() {
            let name = rp["name"].as_str().unwrap();
            let path = format!("parameters.{gname}:{name}");
            let Some(mp) = mps.iter().find(|p| p["name"].as_str() == Some(name)) else {
                diffs.push(format!("{path}: missing"));
                continue;
            };
            let mut rp = rp.clone();
            if rp.get("values").is_some_and(has_null) {
                rp.as_object_mut().unwrap().remove("values");
            }
            compare(&path, mp, &rp, 0.0, diffs);
        }
    }
}

fn compare_file(c: &C3d, r: &Value, diffs: &mut Vec<String>) {
    let s = serde_json::to_value(c.summary()).unwrap();
    if !r["header"].is_null() {
        compare(
            "header",
            &s["header"],
            &without(&r["header"], &["magic_ok"]),
            0.0,
            diffs,
        );
    }
    if r["parameters"].is_array() {
        compare_parameters(&s["parameters"], &r["parameters"], diffs);
    }
    if r["points"].is_object() {
        let rp = &r["points"];
        compare(
            "points",
            &s["points"],
            &without(rp, &["markers", "residuals_note", "note"]),
            0.0,
            diffs,
        );
        let scale = rp["scale_used"].as_f64().unwrap_or(1.0);
        let abs = if scale > 0.0 { 1e-3 * scale.abs() } else { 0.0 };
        compare(
            "points.markers",
            &s["points"]["markers"],
            &rp["markers"],
            abs,
            diffs,
        );
    }
    if r["analogs"].is_object() {
        let ra = &r["analogs"];
        compare(
            "analogs",
            &s["analogs"],
            &without(ra, &["channels", "scaling_formula", "note"]),
            0.0,
            diffs,
        );
        compare(
            "analogs.channels",
            &s["analogs"]["channels"],
            &ra["channels"],
            0.0,
            diffs,
        );
    }
}

#[test]
fn every_reference_file() {
    let jsons = reference_jsons();
    assert_eq!(
        jsons.len(),
        64,
        "expected 64 reference files under {:?}",
        shared()
    );
    let mut failures = Vec::new();
    let (mut full, mut failed_as_expected, mut recovered) = (0, 0, 0);
    for j in &jsons {
        let r = read_json(j);
        let rel = r["file"].as_str().unwrap().to_string();
        let path = data(&rel);
        let expect_error = r.get("expect_error").is_some();
        let lenient = r.get("lenient_read_only").is_some();
        match read_file(&path, &ReadOptions::default()) {
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    msg.contains(path.file_name().unwrap().to_str().unwrap()),
                    "{rel}: error does not name the file: {msg}"
                );
                if expect_error || lenient {
                    failed_as_expected += 1;
                    println!("FAILS (expected)  {rel}: {msg}");
                } else {
                    failures.push(format!("{rel}: read failed: {msg}"));
                }
            }
            Ok(c) => {
                if expect_error {
                    if rel.ends_with("mocap36.c3d") {
                        // Allowed recovery: POINT parameters by following the offsets.
                        let want = &r["expect_error"]["raw_parameter_walk"]["parameters_following_offsets"];
                        let mut d = Vec::new();
                        compare_parameters(&c.summary_parameters(), want, &mut d);
                        if c.points.count() != 36 || c.points.frame_count != 1380 {
                            d.push(format!(
                                "{} points, {} frames",
                                c.points.count(),
                                c.points.frame_count
                            ));
                        }
                        if d.is_empty() {
                            recovered += 1;
                            println!(
                                "RECOVERED         {rel}: {}",
                                c.warnings
                                    .iter()
                                    .map(|w| w.to_string())
                                    .collect::<Vec<_>>()
                                    .join("; ")
                            );
                        } else {
                            failures.push(format!(
                                "{rel}: recovered wrongly:\n    {}",
                                d.join("\n    ")
                            ));
                        }
                    } else {
                        failures.push(format!("{rel}: should fail but was read"));
                    }
                    continue;
                }
                let mut diffs = Vec::new();
                compare_file(&c, &r, &mut diffs);
                if diffs.is_empty() {
                    if lenient {
                        recovered += 1;
                        println!("RECOVERED         {rel} ({} warnings)", c.warnings.len());
                    } else {
                        full += 1;
                        println!("OK                {rel} ({} warnings)", c.warnings.len());
                    }
                } else {
                    let n = diffs.len();
                    diffs.truncate(12);
                    failures.push(format!(
                        "{rel}: {n} differences:\n    {}",
                        diffs.join("\n    ")
                    ));
                }
            }
        }
    }
    println!("{full} match fully, {recovered} recovered, {failed_as_expected} fail as allowed");
    assert!(
        failures.is_empty(),
        "{} files differ:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

trait SummaryParams {
    fn summary_parameters(&self) -> Value;
}
impl SummaryParams for C3d {
    fn summary_parameters(&self) -> Value {
        serde_json::to_value(self.summary()).unwrap()["parameters"].clone()
    }
}

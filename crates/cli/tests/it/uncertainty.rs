//! `armdyn analyze --uncertainty N`: the band files, seeded reproducibility from the command
//! line, and the band around the nominal load column.

use crate::common::{analyze_lab, armdyn};
use armdyn_testkit::{data, fresh_dir, labels, stderr};

#[test]
fn analyze_writes_seeded_uncertainty_bands() {
    let dir = fresh_dir("cli-mc");
    let d = dir.to_str().unwrap();
    let o = armdyn(&["synth", "--out", d]);
    assert!(o.status.success(), "{}", stderr(&o));
    let analyze = |out: &str, extra: &[&str]| {
        let o = analyze_lab(&dir, &dir.join(out), extra);
        assert!(o.status.success(), "{}", stderr(&o));
        String::from_utf8(o.stdout).unwrap()
    };
    let run =
        |out: &str, seed: &str| analyze(out, &["--uncertainty", "40", "--uncertainty-seed", seed]);
    let stdout = run("a", "3");
    assert!(stdout.contains("40 Monte Carlo draws (seed 3"), "{stdout}");
    assert!(
        stdout.contains("shoulder: moment spread dominated by"),
        "{stdout}"
    );
    run("b", "3");
    let read = |p: &str| std::fs::read_to_string(dir.join(p)).unwrap();
    assert_eq!(read("a/dynamic_mc.csv"), read("b/dynamic_mc.csv"));
    // Every load column has its three band columns; the band holds its mean.
    let mut r = csv::Reader::from_path(dir.join("a/dynamic_mc.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    // time_s and frame, then three band columns per load column.
    assert_eq!(h.len(), 2 + 36 * 3);
    assert_eq!((&h[0], &h[1]), ("time_s", "frame"));
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (m, lo, hi) = (
        col("r_shoulder_moment_fe_Nm_mc_mean"),
        col("r_shoulder_moment_fe_Nm_mc_lo"),
        col("r_shoulder_moment_fe_Nm_mc_hi"),
    );
    let mut rows = 0;
    for rec in r.records() {
        let rec = rec.unwrap();
        let v = |i: usize| rec[i].parse::<f64>().unwrap();
        assert!(v(lo) <= v(m) && v(m) <= v(hi), "{rec:?}");
        rows += 1;
    }
    assert_eq!(rows, 551);
    let json: serde_json::Value = serde_json::from_str(&read("a/dynamic_mc.json")).unwrap();
    assert_eq!(json["draws"], 40);
    assert_eq!(json["joints"].as_array().unwrap().len(), 3);
    // The trial page shades the bands on its load curves: one band polygon per force and
    // moment panel (3 joints × fe aa rot × force, moment) more than without the draws, and
    // says what they are.
    let page = read("a/dynamic.html");
    assert!(page.contains("id=\"uncertainty\""), "the bands' note");
    // Below 100 draws a band is the draws' min–max, and says so.
    assert!(
        page.contains("min–max of 40 Monte Carlo draws"),
        "the legend"
    );
    assert!(
        json["percentiles"]
            .as_str()
            .unwrap()
            .starts_with("min–max of the 40 draws"),
        "{}",
        json["percentiles"]
    );
    analyze("c", &[]);
    let plain = read("c/dynamic.html");
    assert!(!plain.contains("Monte Carlo draws"));
    let polygons = |p: &str| p.matches("<polygon").count();
    assert_eq!(polygons(&page), polygons(&plain) + 18);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Real data (skipped without /work/shared/data): the wheelchair TRC's forearm and hand borrow
/// their joints' landmarks (no rigid cluster), so their fit residual, and the marker noise
/// drawn from it, include the landmarks' relative motion: named, on stderr and in the JSON.
#[test]
fn a_non_rigid_segments_marker_noise_is_warned() {
    let Some(data) = data("fei-nta-wheelchair-propulsion/trial-03/wc3.trc") else {
        return;
    };
    let dir = fresh_dir("cli-mc-wc");
    let subject = dir.join("subject.toml");
    std::fs::write(
        &subject,
        format!(
            "id = \"W\"\nmass_kg = 70\nheight_m = 1.75\nsex = \"male\"\ngravity = [0.0, -9.81, 0.0]\n\
             [uncertainty]\ndraws = 30\n[static]\nmax_movement_mm = 15\n{}",
            labels::toml(&labels::WHEELCHAIR)
        ),
    )
    .unwrap();
    let t = data.to_str().unwrap();
    let out = dir.join("out");
    let o = armdyn(&[
        "analyze",
        "--subject",
        subject.to_str().unwrap(),
        "--static",
        t,
        "--static-frames",
        "484:493",
        "--frames",
        "484:1079",
        t,
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(
        e.lines().any(|l| l.starts_with("warning: ")
            && l.contains("r forearm: its markers are not one rigid cluster")),
        "{e}"
    );
    let json: serde_json::Value = armdyn_testkit::read_json(out.join("wc3_mc.json"));
    assert_eq!(json["draws"], 30);
    let w = json["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .find(|w| w["kind"] == "tracking-residual" && w["segment"] == "forearm")
        .unwrap_or_else(|| panic!("{json:#}"));
    assert_eq!(
        w["markers"],
        serde_json::json!(["RRS", "RUS", "REL", "REM"])
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The band files are outputs like the others: a file named `dynamic_mc.csv` in the output
/// folder that is not armdyn's is refused before anything is written, and left as it was.
#[test]
fn a_foreign_file_named_like_the_bands_is_not_replaced() {
    let dir = fresh_dir("cli-mc-guard");
    std::fs::create_dir_all(dir.join("out")).unwrap();
    let d = dir.to_str().unwrap();
    assert!(armdyn(&["synth", "--out", d]).status.success());
    let foreign = dir.join("out/dynamic_mc.csv");
    std::fs::write(&foreign, "someone's data\n").unwrap();
    let o = analyze_lab(&dir, &dir.join("out"), &["--uncertainty", "5"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("dynamic_mc.csv"));
    assert_eq!(
        std::fs::read_to_string(&foreign).unwrap(),
        "someone's data\n"
    );
    assert!(!dir.join("out/dynamic.csv").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

//! The trial page, `<trial>.html` beside `<trial>.csv/.sto/.json`, from the real `armdyn`
//! binary: written by default, self-contained, with the methods and the known gaps shaded;
//! none with `--no-report`; bounded for a long trial; never replacing a file that is not
//! armdyn's.

use std::path::{Path, PathBuf};

use crate::common;
use armdyn_testkit::{data, stderr};
use common::{analyze_lab, armdyn, pyomeca_subject};

/// A virtual-lab subject with `config` (TOML) written into `dir/lab`.
fn synth(dir: &Path, config: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let cfg = dir.join("cfg.toml");
    std::fs::write(&cfg, config).unwrap();
    let lab = dir.join("lab");
    common::synth(&cfg, &lab);
    lab
}

/// Every `src=` / `href=` value (quoted or not) that points at the network.
fn network_references(page: &str) -> Vec<String> {
    let lower = page.to_ascii_lowercase();
    let mut found = Vec::new();
    for attr in ["src=", "href="] {
        let mut from = 0;
        while let Some(i) = lower[from..].find(attr) {
            let at = from + i + attr.len();
            let value = lower[at..].trim_start_matches(['"', '\'', ' ']);
            if value.starts_with("http://")
                || value.starts_with("https://")
                || value.starts_with("//")
            {
                found.push(lower[at..(at + 60).min(lower.len())].to_string());
            }
            from = at;
        }
    }
    found
}

/// The shaded intervals the page lists (`<script id="marked-spans">`).
fn marked_spans(page: &str) -> Vec<serde_json::Value> {
    let open = "<script type=\"application/json\" id=\"marked-spans\">";
    let a = page.find(open).expect("no marked-spans") + open.len();
    let b = a + page[a..].find("</script>").unwrap();
    serde_json::from_str::<serde_json::Value>(&page[a..b])
        .unwrap()
        .as_array()
        .unwrap()
        .clone()
}

/// The points of every polyline of the page's SVG figures.
fn polyline_sizes(page: &str) -> Vec<usize> {
    page.split("<polyline")
        .skip(1)
        .map(|p| {
            let a = p.find("points=\"").unwrap() + 8;
            let b = a + p[a..].find('"').unwrap();
            p[a..b].split_whitespace().count()
        })
        .collect()
}

/// A synth trial with a 40-frame gap of RUA1 (frames 201–240 as the file counts them, from 1):
/// the page is written with the other outputs, is self-contained, holds the methods (BSP table,
/// cutoff, sequences) and the signed axes, and shades the gap as the JSON reports it.
#[test]
fn the_page_is_written_self_contained_with_the_methods_and_the_gap_shaded() {
    let dir = tempfile::tempdir().unwrap();
    let lab = synth(
        dir.path(),
        "duration_s = 6.0\n[[gaps]]\nmarker = \"RUA1\"\nstart_frame = 200\nframes = 40\n",
    );
    let out = dir.path().join("out");
    let o = analyze_lab(&lab, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    for ext in ["csv", "sto", "json", "html"] {
        assert!(out.join(format!("dynamic.{ext}")).is_file(), "{ext}");
    }
    let page = std::fs::read_to_string(out.join("dynamic.html")).unwrap();
    assert!(page.starts_with("<!doctype html>"));
    assert_eq!(network_references(&page), Vec::<String>::new());
    // three.js travels inside the page.
    assert!(page.contains("window.__armdynThreeURL = \"data:text/javascript;base64,"));
    // The methods block, as tables: version, BSP values, cutoff, sequences, load axes.
    let json: serde_json::Value = armdyn_testkit::read_json(out.join("dynamic.json"));
    let m = &json["methods"];
    assert!(page.contains(&format!(
        "armdyn version</th><td class=\"l\">{}",
        m["armdyn_version"].as_str().unwrap()
    )));
    assert!(page.contains("<table class=\"bsp\" id=\"bsp-r\">"));
    let ua_mass = m["arms"][0]["segments"][0]["mass_kg"].as_f64().unwrap();
    assert!(
        page.contains(&format!(
            "<td class=\"l\">upper arm</td><td>{ua_mass:.3}</td>"
        )),
        "upper arm mass {ua_mass:.3} not in the BSP table"
    );
    let cutoff = m["filter"]["cutoff_hz"].as_f64().unwrap();
    assert!(page.contains(&format!("cutoff</th><td class=\"l\">{cutoff:.2} Hz")));
    assert!(page.contains("<table id=\"angles\">") && page.contains("Z-X-Y"));
    assert!(page.contains("<code>distal</code>: the distal segment"));
    // Signed axes.
    for label in [
        "aa angle (deg), + adduction",
        "rot angle (deg), + internal",
        "rot angle (deg), + pronation",
        "F_fe (N), + along lateral Z",
        "M_aa (N·m), + about anterior X",
    ] {
        assert!(page.contains(label), "{label}");
    }
    // The gap: in the JSON, shaded on the curves (its colour in the SVG), listed.
    let gap = json["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .find(|w| w["kind"] == "gap-rigid-filled")
        .expect("the gap is warned")
        .clone();
    assert_eq!(
        (
            gap["frames"]["first"].as_u64(),
            gap["frames"]["last"].as_u64()
        ),
        (Some(201), Some(240))
    );
    let spans = marked_spans(&page);
    let shaded = spans
        .iter()
        .find(|s| s["kind"] == "gap-rigid-filled")
        .unwrap_or_else(|| panic!("{spans:#?}"));
    assert_eq!(
        (shaded["first"].as_u64(), shaded["last"].as_u64()),
        (Some(201), Some(240))
    );
    assert_eq!(shaded["start_s"], gap["frames"]["start_s"]);
    assert_eq!(shaded["end_s"], gap["frames"]["end_s"]);
    // Sky blue (86, 180, 233), translucent: one interval in each of the 39 curve panels (12
    // angles: shoulder, elbow, wrist, sc; 9 forces, 9 moments; the hand load's 9), and the
    // swatch of each figure's legend.
    let fills = page.matches("opacity=\"0.22\" fill=\"#56B4E9\"").count();
    assert_eq!(fills, 39 + 4, "shaded rectangles");
    assert!(page.contains("frames 201–240 (2.000–2.390 s)"));
    // And on the time axis, in its kind's lane (2.00–2.39 s of a 0–6 s trial).
    assert!(page.contains("<div class=\"timeline\" id=\"timeline-r\">"));
    assert!(page.contains(
        "<span style=\"left:33.333%;width:max(6.500%,2px);background:rgb(86,180,233)\" \
         title=\"gap-rigid-filled frames 201–240 (2.000–2.390 s)\">"
    ));
    // The subject's calibration warning (no frames of this trial) is listed, not drawn.
    assert!(page.contains("<td class=\"l kind\">") && page.contains(">bsp</td>"));
    // The 3-D view's poses.
    assert!(page.contains("<script type=\"application/json\" id=\"pose-data\">{\"t0\":0.0,"));
}

/// The hand load: plotted (force, moment about the applied point, the point; lab axes), its
/// settings in the JSON's `methods.sensor` and the methods' sensor table, linked from the
/// Contents; and the page's accessibility: a described 3-D view, a labelled slider, a
/// `<main>` landmark.
#[test]
fn the_hand_load_is_plotted_and_its_settings_stated() {
    let dir = tempfile::tempdir().unwrap();
    let lab = synth(dir.path(), "duration_s = 3.0\n");
    let out = dir.path().join("out");
    let o = analyze_lab(&lab, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let page = std::fs::read_to_string(out.join("dynamic.html")).unwrap();
    let json: serde_json::Value = armdyn_testkit::read_json(out.join("dynamic.json"));
    let s = &json["methods"]["sensor"];
    assert_eq!(s["side"], "r");
    assert_eq!(
        s["channels"],
        serde_json::json!(["Fx", "Fy", "Fz", "Mx", "My", "Mz"])
    );
    assert_eq!(s["calibration"], "none");
    assert_eq!(s["bias_seconds"], 1.0);
    assert_eq!(s["lowpass_hz"], json["methods"]["filter"]["cutoff_hz"]);
    assert_eq!(
        s["rotation"],
        serde_json::json!([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]])
    );
    assert_eq!(s["rotation_from"], "given");
    assert_eq!(s["reports"], "force_on_hand");
    assert!(
        s["point"]
            .as_str()
            .unwrap()
            .starts_with("the r_hand origin + (0.0000, "),
        "{}",
        s["point"]
    );
    // The figure: nine panels with their signed lab axes.
    assert!(page.contains("<figure id=\"fig-r-hand-load\">"));
    for label in [
        "F_x (N), + along lab X",
        "F_z (N), + along lab Z",
        "M_y (N·m), + about lab Y",
        "point Z (m), lab Z",
    ] {
        assert!(page.contains(label), "{label}");
    }
    // The table.
    assert!(page.contains("<table id=\"sensor-methods\">"));
    for cell in [
        "<code>Fx</code>, <code>Fy</code>, <code>Fz</code>, <code>Mx</code>, <code>My</code>, <code>Mz</code>",
        "the mean of the first 1.000 s of the recording (a load-free rest), removed from every frame",
        "zero-lag Butterworth low-pass, 6.00 Hz",
        "[\u{2212}1.0000, 0.0000, 0.0000] [0.0000, \u{2212}1.0000, 0.0000] [0.0000, 0.0000, 1.0000] (given)",
        "none: the channels are in N and N·m",
    ] {
        assert!(page.contains(cell), "{cell}");
    }
    // Contents.
    assert!(page.contains("<a href=\"#fig-r-hand-load\">hand load</a>"));
    assert!(page.contains("<a href=\"#sensor\">sensor</a>"));
    let n = json["warnings"].as_array().unwrap().len();
    assert!(page.contains(&format!("<a href=\"#warnings\">warnings ({n})</a>")));
    // Accessibility: the view described in numbers, the slider labelled, one main landmark.
    assert!(page.contains("aria-describedby=\"view-text\""));
    assert!(
        page.contains("<div id=\"view-text\"><p>What the 3-D view shows, in numbers:</p><ul><li>")
    );
    assert!(page.contains("Shoulder net force |F|: largest "));
    assert!(page.contains("<label for=\"frame\">Frame</label>"));
    assert_eq!(page.matches("<main>").count(), 1);
    assert!(!page.contains("color:#888"));

    // Without a sensor: no figure, and the methods say nothing acts on the hands.
    let lab = synth(&dir.path().join("nosensor"), "duration_s = 2.0\n");
    let sub = lab.join("subject.toml");
    let text = std::fs::read_to_string(&sub).unwrap();
    let a = text.find("[sensor]").unwrap();
    let b = a + text[a..].find("\n\n").unwrap();
    std::fs::write(&sub, format!("{}{}", &text[..a], &text[b + 2..])).unwrap();
    let out = dir.path().join("out2");
    let o = analyze_lab(&lab, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let page = std::fs::read_to_string(out.join("dynamic.html")).unwrap();
    let json: serde_json::Value = armdyn_testkit::read_json(out.join("dynamic.json"));
    assert!(json["methods"]["sensor"].is_null());
    assert!(!page.contains("hand-load"));
    assert!(page.contains("No force/torque sensor (<code>[sensor]</code>)"));
}

/// `analyze --study` writes three.js once, `OUT/armdyn-3d.js`, which the trial pages load
/// instead of each carrying a copy; a file of that name that is not armdyn's is not replaced.
#[test]
fn a_study_s_trial_pages_share_one_script() {
    let dir = tempfile::tempdir().unwrap();
    let mut subjects = String::new();
    for id in ["A1", "B1"] {
        let lab = synth(&dir.path().join(id), "duration_s = 2.0\n");
        let sub = lab.join("subject.toml");
        let text = std::fs::read_to_string(&sub).unwrap();
        let at = text.find("\nid = ").unwrap() + 1;
        let end = at + text[at..].find('\n').unwrap();
        std::fs::write(
            &sub,
            format!("{}id = \"{id}\"{}", &text[..at], &text[end..]),
        )
        .unwrap();
        subjects.push_str(&format!(
            "[[groups]]\nname = \"g{id}\"\n[[groups.subjects]]\nsubject = \"{id}/lab/subject.toml\"\n\
             static = \"{id}/lab/static.c3d\"\ntrials = [\"{id}/lab/dynamic.c3d\"]\n"
        ));
    }
    let study = dir.path().join("study.toml");
    std::fs::write(&study, subjects).unwrap();
    let out = dir.path().join("out");
    let run = || {
        armdyn(&[
            "analyze",
            "--study",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let o = run();
    assert!(o.status.success(), "{}", stderr(&o));
    let shared = std::fs::read_to_string(out.join("armdyn-3d.js")).unwrap();
    assert!(shared.starts_with("/* armdyn: three.js for the 3-D view"));
    assert!(shared.contains("SPDX-License-Identifier: MIT") && shared.contains("WebGLRenderer"));
    for id in ["A1", "B1"] {
        let page = std::fs::read_to_string(out.join(id).join("dynamic.html")).unwrap();
        assert!(page.contains("<script data-three src=\"../armdyn-3d.js\"></script>"));
        assert!(!page.contains("base64,"), "{id} carries its own three.js");
        assert!(
            !page.contains("SPDX-License-Identifier"),
            "{id} carries three.js"
        );
        assert_eq!(network_references(&page), Vec::<String>::new());
    }
    // Someone else's armdyn-3d.js: refused, named, left alone.
    std::fs::write(out.join("armdyn-3d.js"), "my script").unwrap();
    let o = run();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("armdyn-3d.js"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("armdyn-3d.js")).unwrap(),
        "my script"
    );
}

/// `--no-report`: the CSV, STO and JSON, no page; and a `dynamic.html` that is not armdyn's
/// is then left alone, while without the flag the run refuses to replace it.
#[test]
fn no_report_writes_no_page_and_a_foreign_page_is_not_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let lab = synth(dir.path(), "duration_s = 2.0\n");
    let out = dir.path().join("out");
    let o = analyze_lab(&lab, &out, &["--no-report"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for ext in ["csv", "sto", "json"] {
        assert!(out.join(format!("dynamic.{ext}")).is_file(), "{ext}");
    }
    assert!(!out.join("dynamic.html").exists());

    let other = dir.path().join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("dynamic.html"), "my notes").unwrap();
    let o = analyze_lab(&lab, &other, &[]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("dynamic.html"), "{e}");
    assert_eq!(
        std::fs::read_to_string(other.join("dynamic.html")).unwrap(),
        "my notes"
    );
    assert!(!other.join("dynamic.csv").exists());
    let o = analyze_lab(&lab, &other, &["--no-report"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(other.join("dynamic.html")).unwrap(),
        "my notes"
    );
    // Once the set is armdyn's (its JSON is there), the next run writes its page over it.
    std::fs::remove_file(other.join("dynamic.html")).unwrap();
    let o = analyze_lab(&lab, &other, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read_to_string(other.join("dynamic.html"))
            .unwrap()
            .contains("id=\"methods\"")
    );
}

/// A two-minute trial at 100 Hz (12 001 frames): every curve has at most 2 000 points, the
/// 3-D view at most 1 500 frames, and the page stays small.
#[test]
fn a_long_trial_gives_a_bounded_page() {
    let dir = tempfile::tempdir().unwrap();
    let lab = synth(dir.path(), "duration_s = 120.0\n");
    let out = dir.path().join("out");
    let o = analyze_lab(&lab, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let page = std::fs::read_to_string(out.join("dynamic.html")).unwrap();
    let sizes = polyline_sizes(&page);
    assert!(sizes.len() >= 30, "{} polylines", sizes.len());
    let largest = sizes.iter().copied().max().unwrap();
    eprintln!(
        "page {} bytes, {} polylines, largest {largest} points",
        page.len(),
        sizes.len()
    );
    assert!(largest <= 2000 && largest > 1000, "{largest} points");
    let view = page.split("\"frames\":").nth(1).unwrap();
    let frames: usize = view[..view.find(',').unwrap()].parse().unwrap();
    assert!((1000..=1500).contains(&frames), "{frames} view frames");
    // Measured 1.9 MB for this trial (of which 0.9 MB is three.js in base64); its CSV is 6.5 MB.
    assert!(page.len() < 5_000_000, "{} bytes", page.len());
}

/// The real pyomeca box-handling trial (IRSST): its gaps, as the JSON names them, are shaded
/// on the page. Skipped when the shared data are absent.
#[test]
fn pyomeca_gaps_are_shaded() {
    let Some(trial) = data("pyomeca/markers_analogs.c3d") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let subject = dir.path().join("subject.toml");
    std::fs::write(&subject, pyomeca_subject()).unwrap();
    let out = dir.path().join("out");
    let t = trial.to_str().unwrap();
    let o = armdyn(&[
        "analyze",
        "--subject",
        subject.to_str().unwrap(),
        "--static",
        t,
        "--static-frames",
        "1:20",
        t,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let page = std::fs::read_to_string(out.join("markers_analogs.html")).unwrap();
    assert_eq!(network_references(&page), Vec::<String>::new());
    let spans = marked_spans(&page);
    let json: serde_json::Value = armdyn_testkit::read_json(out.join("markers_analogs.json"));
    // Every warned episode (a warning's frames, or each of its episodes) is inside a shaded
    // interval of its kind; and the shading of a kind covers no more than its episodes (and
    // the frame between two that touch): a warning of three gaps does not shade the frames
    // between them.
    let mut checked = 0;
    let mut episode_s = std::collections::BTreeMap::<String, f64>::new();
    for w in json["warnings"].as_array().unwrap() {
        let episodes: Vec<&serde_json::Value> = match w.get("episodes") {
            Some(e) => e.as_array().unwrap().iter().collect(),
            None => w.get("frames").into_iter().collect(),
        };
        for f in episodes {
            let (a, b) = (f["first"].as_u64().unwrap(), f["last"].as_u64().unwrap());
            assert!(
                spans.iter().any(|s| s["kind"] == w["kind"]
                    && s["first"].as_u64().unwrap() <= a
                    && s["last"].as_u64().unwrap() >= b),
                "{w} not shaded"
            );
            *episode_s
                .entry(w["kind"].as_str().unwrap().to_string())
                .or_default() +=
                f["end_s"].as_f64().unwrap() - f["start_s"].as_f64().unwrap() + 0.015;
            checked += 1;
        }
    }
    assert!(checked > 0, "no warning with frames");
    for (kind, total) in &episode_s {
        let shaded: f64 = spans
            .iter()
            .filter(|s| s["kind"] == kind.as_str())
            .map(|s| s["end_s"].as_f64().unwrap() - s["start_s"].as_f64().unwrap())
            .sum();
        assert!(
            shaded <= *total,
            "{kind}: {shaded} s shaded, episodes {total} s"
        );
    }
    let rha3 = json["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .find(|w| w["kind"] == "gap-rigid-filled" && w["markers"][0] == "RHA3")
        .unwrap();
    assert_eq!(rha3["episodes"].as_array().unwrap().len(), 3, "{rha3}");
    assert!(spans.iter().any(|s| s["kind"] == "gap-rigid-filled"));
    assert!(page.contains("frames 138–169 (1.370–1.680 s)"));
}

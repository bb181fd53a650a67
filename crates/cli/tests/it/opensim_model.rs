//! docs/guide.md §11 as written: `armdyn analyze` on OpenSim's arm26 tutorial TRC with the
//! guide's subject file (`[model] osim = "arm26.osim"`), through the real binary.

use armdyn_testkit::{data, stderr};

/// The subject file of the guide's §11, as the guide gives it.
fn guide_model_subject() -> String {
    let guide =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/guide.md"))
            .unwrap();
    let section = guide.split("## 11. ").nth(1).expect("the guide's §11");
    let block = section.split("```toml\n").nth(1).unwrap();
    block.split("```").next().unwrap().to_string()
}

#[test]
fn arm26_from_its_markers_as_the_guide_says() {
    let (Some(osim), Some(trc)) = (
        data("opensim-arm26/arm26.osim"),
        data("opensim-arm26/arm26_elbow_flex.trc"),
    ) else {
        return;
    };
    let dir = armdyn_testkit::fresh_dir("cli-arm26");
    std::fs::copy(&osim, dir.join("arm26.osim")).unwrap();
    std::fs::copy(&trc, dir.join("arm26_elbow_flex.trc")).unwrap();
    std::fs::write(dir.join("arm26.toml"), guide_model_subject()).unwrap();
    let out = std::process::Command::new(crate::common::BIN)
        .current_dir(&dir)
        .args([
            "analyze",
            "--subject",
            "arm26.toml",
            "--out",
            "arm26",
            "arm26_elbow_flex.trc",
        ])
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let (header, rows) = armdyn_testkit::read_csv(&dir.join("arm26/arm26_elbow_flex.csv"));
    for col in [
        "r_shoulder_elev_deg",
        "r_elbow_flex_deg",
        "r_shoulder_elev_moment_Nm",
        "r_elbow_flex_moment_Nm",
    ] {
        let v = armdyn_testkit::column(&header, &rows, col);
        assert_eq!(v.len(), 121, "{col}");
        assert!(v.iter().all(|x| x.is_finite()), "{col}");
    }
    // The elbow flexes to the tutorial's 90°, and the moments are the tutorial's inverse
    // dynamics (the subject filters as OpenSim's ID tool): frames 5–117 within 0.1 % of their
    // peak (measured 0.05 %, as in armdyn's own test of the library, tests/it/osim.rs).
    let flex = armdyn_testkit::column(&header, &rows, "r_elbow_flex_deg");
    assert!(
        (flex.iter().copied().fold(0.0, f64::max) - 90.17).abs() < 0.1,
        "{flex:?}"
    );
    if let Some(sto) = data("opensim-arm26/FilteredResults/arm26_InverseDynamics.sto") {
        let text = std::fs::read_to_string(sto).unwrap();
        let body = text.split("endheader").nth(1).unwrap();
        let mut lines = body.lines().filter(|l| !l.trim().is_empty());
        let cols: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
        let id: Vec<Vec<f64>> = lines
            .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
            .collect();
        assert_eq!(id.len(), 121);
        for coord in ["r_shoulder_elev", "r_elbow_flex"] {
            let theirs = cols
                .iter()
                .position(|c| *c == format!("{coord}_moment"))
                .unwrap();
            let ours = armdyn_testkit::column(&header, &rows, &format!("{coord}_moment_Nm"));
            let peak = id.iter().map(|r| r[theirs].abs()).fold(0.0, f64::max);
            let worst = (5..118)
                .map(|k| (ours[k] - id[k][theirs]).abs())
                .fold(0.0, f64::max);
            assert!(worst < 0.001 * peak, "{coord}: {worst} of peak {peak}");
        }
    }
    // The model's notes are printed, and the outputs never replace the inputs.
    assert!(
        stderr(&out).contains("segments from the OpenSim model"),
        "{}",
        stderr(&out)
    );
    // The trial page counts the model's notes apart from warnings.
    let page = std::fs::read_to_string(dir.join("arm26/arm26_elbow_flex.html")).unwrap();
    // The page draws the model's coordinates and generalized forces, linked from the contents.
    assert!(
        page.contains("<figure id=\"fig-r-model\"")
            && page.contains("href=\"#fig-r-model\"")
            && page.contains("r_elbow_flex generalized moment"),
        "no model figure"
    );
    let quality = page.split("<b>Quality:</b> ").nth(1).unwrap();
    assert!(
        quality.starts_with("0 warnings and 7 notes"),
        "{}",
        &quality[..80]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

//! The input readers through the real binary (issue 11): `armdyn c3d` on a TRC lists its
//! markers, a file that is neither says it is not a C3D, and a sensor CSV shorter than its
//! trial is named once on stderr and in the JSON, with the frames as the file counts them
//! and their times.

use crate::common::armdyn;
use armdyn_testkit::{data, fresh_dir, s, stderr, stdout};

const TRC: &str = "PathFileType\t4\t(X/Y/Z)\tarm.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n59.94\t59.94\t3\t2\tmm\nFrame#\tTime\tRAC\t\t\tREL\t\t\nx\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n10\t0\t1\t2\t3\t4\t5\t6\n11\t0.016683\t1\t2\t3\t4\t5\t6\n12\t0.033367\t1\t2\t3\t4\t5\t6\n";

#[test]
fn c3d_on_a_trc_lists_its_markers_and_other_files_are_not_c3d() {
    let dir = fresh_dir("readers-cli-c3d");
    let trc = dir.join("arm.trc");
    std::fs::write(&trc, TRC).unwrap();
    let o = armdyn(&["c3d", s(&trc)]);
    let out = stdout(&o);
    assert!(o.status.success(), "{}", stderr(&o));
    for needle in [
        "arm.trc",
        "TRC file (not a C3D)",
        "2 markers at 59.94 Hz, 3 frames, numbered 10–12 (0.000–0.033 s); units 'mm'",
        "labels: RAC, REL",
    ] {
        assert!(out.contains(needle), "{needle:?} not in:\n{out}");
    }
    let o = armdyn(&["c3d", s(&trc), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["format"], "trc");
    assert_eq!(j["frames"], 3);
    assert_eq!(j["first_frame"], 10);
    assert_eq!(j["units"], "mm");
    assert_eq!(j["markers"], serde_json::json!(["RAC", "REL"]));
    // --strict refuses a TRC whose header disagrees with its body.
    std::fs::write(&trc, TRC.replace("\t3\t2\tmm", "\t9\t2\tmm")).unwrap();
    let o = armdyn(&["c3d", s(&trc), "--strict"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("strict mode: the header says 9 frames"),
        "{}",
        stderr(&o)
    );
    // A TRC named .c3d, and a binary file: "not a C3D file", never a header field.
    let fake = dir.join("arm.c3d");
    std::fs::write(&fake, TRC.repeat(200)).unwrap();
    let o = armdyn(&["c3d", s(&fake)]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("arm.c3d: not a C3D file (first byte 0x50, second byte 0x61")
            && e.contains("text file")
            && !e.contains("processor"),
        "{e}"
    );
    let bin = dir.join("image.c3d");
    std::fs::write(&bin, [0x89u8, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a]).unwrap();
    let o = armdyn(&["c3d", s(&bin)]);
    let e = stderr(&o);
    // Its second byte is the C3D key: a C3D cut short, said as such.
    assert!(
        o.status.code() == Some(1) && e.contains("truncated file: the 512-byte header"),
        "{e}"
    );
    std::fs::write(&bin, [0x89u8, 0x00, b'N', b'G']).unwrap();
    let e = stderr(&armdyn(&["c3d", s(&bin)]));
    assert!(
        e.contains("not a C3D file (first byte 0x89, second byte 0x00") && !e.contains("text"),
        "{e}"
    );
    // The real OpenSim TRC, where the shared data are present.
    if let Some(real) = data("opensim-arm26/arm26_elbow_flex.trc") {
        let o = armdyn(&["c3d", s(&real)]);
        let out = stdout(&o);
        assert!(
            o.status.success()
                && out.contains("3 markers at 120 Hz, 121 frames")
                && out.contains("r_acromion, r_humerus_epicondyle, r_radius_styloid"),
            "{out}{}",
            stderr(&o)
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A sensor CSV (the synth trial's own channels) covering the first half of the trial: the
/// run succeeds, and one warning on stderr and in the JSON says how much the force covers,
/// with the frames left without it (as the file counts them) and their times.
#[test]
fn a_short_sensor_csv_is_warned_once_on_stderr_and_in_the_json() {
    let dir = fresh_dir("readers-cli-csv");
    let cfg = dir.join("tiny.toml");
    std::fs::write(
        &cfg,
        "duration_s = 1.5\nstatic_s = 0.3\n[sensor]\nrest_s = 0.2\n",
    )
    .unwrap();
    let o = armdyn(&["synth", "--config", s(&cfg), "--out", s(&dir)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let c3d = armdyn_c3d::read_file(dir.join("dynamic.c3d"), &Default::default()).unwrap();
    let a = &c3d.analogs;
    let n = a.samples_per_channel();
    let cols: Vec<&[f64]> = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
        .iter()
        .map(|l| a.channel(a.labels.iter().position(|x| x == l).unwrap()))
        .collect();
    let mut csv = String::from("time,fx,fy,fz,mx,my,mz\n");
    for k in 0..n / 2 {
        csv += &format!("{}", k as f64 / a.rate_hz);
        for c in &cols {
            csv += &format!(",{}", c[k]);
        }
        csv.push('\n');
    }
    let inputs = dir.join("in");
    std::fs::create_dir_all(&inputs).unwrap();
    std::fs::copy(dir.join("dynamic.c3d"), inputs.join("dynamic.c3d")).unwrap();
    std::fs::write(inputs.join("dynamic-forces.csv"), csv).unwrap();
    let subject = dir.join("csv-subject.toml");
    std::fs::write(
        &subject,
        format!(
            "{}\n[sensor.csv]\nfile = \"{{trial}}-forces.csv\"\nrate_hz = {}\nforce_columns = [1, 2, 3]\nmoment_columns = [4, 5, 6]\nheader_rows = 1\ntime_column = 0\n",
            std::fs::read_to_string(dir.join("subject.toml")).unwrap(),
            a.rate_hz
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let o = armdyn(&[
        "analyze",
        "--subject",
        s(&subject),
        "--static",
        s(&dir.join("static.c3d")),
        s(&inputs.join("dynamic.c3d")),
        "--out",
        s(&out),
    ]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    let lines: Vec<&str> = e.lines().filter(|l| l.contains("covers")).collect();
    assert_eq!(lines.len(), 1, "once on stderr: {e}");
    let j: serde_json::Value = armdyn_testkit::read_json(out.join("dynamic.json"));
    let w: Vec<&serde_json::Value> = j["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|w| w["kind"] == "sensor")
        .collect();
    assert_eq!(w.len(), 1, "{:#}", j["warnings"]);
    let frames = &w[0]["frames"];
    let rate = c3d.points.rate_hz;
    let per_frame = (a.rate_hz / rate).round() as usize;
    let last_covered = (n / 2 - 1) / per_frame;
    let first = c3d.points.first_frame as u64;
    let total = c3d.points.frame_count as u64;
    assert_eq!(frames["first"], first + last_covered as u64 + 1, "{w:?}");
    assert_eq!(frames["last"], first + total - 1, "{w:?}");
    let start = frames["start_s"].as_f64().unwrap();
    assert!(
        (start - (last_covered + 1) as f64 / rate).abs() < 1e-9,
        "{w:?}"
    );
    let message = w[0]["message"].as_str().unwrap();
    assert!(
        lines[0].contains(message) && message.contains("have no force"),
        "{}\n{message}",
        lines[0]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

//! End-to-end runs of the real `armdyn` binary, as a user would type them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::common::{analyze_lab, armdyn, assert_user_error};
use armdyn_testkit::{fresh_dir, labels, read_json, shared, stderr, stdout};

#[test]
fn simulate_default_reproduces_the_seed() {
    let dir = fresh_dir("cli-sim");
    let o = armdyn(&["simulate", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8(o.stdout).unwrap();
    assert!(stdout.contains("peak|F_fe|"), "{stdout}");
    for f in ["simulation.csv", "figure3.svg", "figure4.svg"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let svg = std::fs::read_to_string(dir.join("figure3.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("IRO 50°"));
    // Read the table back: the peak |F_fe| per IRO grows strictly, ~0 at IRO 0.
    let mut r = csv::Reader::from_path(dir.join("simulation.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    assert_eq!(&h[0], "iro_deg");
    assert_eq!(&h[1], "time_s");
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let (iro, fe, fx, fy, fz) = (
        col("iro_deg"),
        col("r_shoulder_force_fe_N"),
        col("r_shoulder_force_x_N"),
        col("r_shoulder_force_y_N"),
        col("r_shoulder_force_z_N"),
    );
    let mut peaks: Vec<(f64, f64, f64)> = Vec::new();
    let mut rows = 0;
    for rec in r.records() {
        let rec = rec.unwrap();
        let v = |i: usize| rec[i].parse::<f64>().unwrap();
        let mag = (v(fx).powi(2) + v(fy).powi(2) + v(fz).powi(2)).sqrt();
        match peaks.last_mut() {
            Some(p) if p.0 == v(iro) => {
                p.1 = p.1.max(v(fe).abs());
                p.2 = p.2.max(mag);
            }
            _ => peaks.push((v(iro), v(fe).abs(), mag)),
        }
        rows += 1;
    }
    assert_eq!(rows, 6 * 401);
    assert_eq!(
        peaks.iter().map(|p| p.0).collect::<Vec<_>>(),
        [0.0, 10.0, 20.0, 30.0, 40.0, 50.0]
    );
    assert!(peaks[0].1 < 0.01 * peaks[0].2);
    assert!(peaks.windows(2).all(|w| w[1].1 > w[0].1), "{peaks:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn simulate_accepts_an_iro_list_and_a_config() {
    let dir = fresh_dir("cli-cfg");
    let cfg = dir.join("sim.toml");
    std::fs::write(
        &cfg,
        r#"
side = "l"
duration_s = 2.0
[subject]
id = "A"
mass_kg = 60.0
height_m = 1.70
sex = "female"
bsp = "dumas-2007"
[elbow]
fe = { kind = "minimum-jerk", from_deg = 0, to_deg = 90, duration_s = 1 }
[external_force]
kind = "constant"
force_N = [0.0, 0.0, -20.0]
"#,
    )
    .unwrap();
    let out = dir.join("out");
    let o = armdyn(&[
        "simulate",
        "--config",
        cfg.to_str().unwrap(),
        "--iro",
        "0,25",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.join("simulation.csv")).unwrap();
    assert!(
        text.lines()
            .next()
            .unwrap()
            .contains("l_elbow_angle_fe_deg")
    );
    assert_eq!(text.lines().count(), 1 + 2 * 201);
    // Negative rotations after a space (`--iro=-50,-10` always worked).
    let o = armdyn(&[
        "simulate",
        "--config",
        cfg.to_str().unwrap(),
        "--iro",
        "-50,-10",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("2 runs"), "{text}");
    let csv = std::fs::read_to_string(out.join("simulation.csv")).unwrap();
    assert!(csv.contains("-50"), "{}", &csv[..300.min(csv.len())]);
    std::fs::remove_dir_all(&dir).unwrap();
}

fn write_config(dir: &Path, text: &str) -> String {
    let p = dir.join("bad.toml");
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn bad_configs_exit_1_naming_file_and_key() {
    let dir = fresh_dir("cli-bad");
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    let cases: [(&str, &[&str]); 6] = [
        ("sample_rat_hz = 100", &["bad.toml", "sample_rat_hz"]),
        (
            "[subject]\nid = \"x\"\nmass_kg = -30\nheight_m = 1.35\nsex = \"male\"",
            &["bad.toml", "subject.mass_kg"],
        ),
        ("sample_rate_hz = nan", &["bad.toml", "sample_rate_hz"]),
        (
            "[subject]\nid = \"x\"\nmass_kg = 30\nheight_m = 1.35\nsex = \"male\"\nbsp = \"zatsiorsky-seluyanov\"",
            &["bad.toml", "subject.bsp", "outside the adult sample"],
        ),
        (
            "[subject]\nid = \"x\"\nmass_kg = 30\nheight_m = 1.35\nsex = \"male\"\n[subject.segments.r_hand]\nmass_kg = 0.2\ncom_m = [0, -0.04, 0]\ninertia_kgm2 = [[1e-4, 0, 0], [0, -1e-4, 0], [0, 0, 1e-4]]",
            &["bad.toml", "segments.r_hand"],
        ),
        (
            "[shoulder]\nfe = { kind = \"cosine\", from_deg = 0, to_deg = 150 }",
            &["bad.toml", "period_s"],
        ),
    ];
    for (text, needles) in cases {
        let cfg = write_config(&dir, text);
        let o = armdyn(&["simulate", "--config", &cfg, "--out", out]);
        assert_user_error(&o, needles);
        assert!(
            !Path::new(out).exists(),
            "output written for a bad config: {text}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Absurd magnitudes are refused by the library (bsp tables, virtual lab, simulation) with
/// the value and the plausible range; the values at the limits still run.
#[test]
fn absurd_magnitudes_are_refused_with_the_range() {
    let bsp = |mass: &str, height: &str| {
        armdyn(&["bsp", "--mass", mass, "--height", height, "--sex", "male"])
    };
    assert_user_error(
        &bsp("1e308", "1.75"),
        &["mass_kg = 1e308 kg is not a human body mass (1–650 kg; grams or pounds given?)"],
    );
    assert_user_error(
        &bsp("70", "135"),
        &[
            "--height",
            "height_m = 135 m is not a human stature (0.4–2.6 m; centimetres given?)",
        ],
    );
    for (mass, height) in [("650", "2.6"), ("40", "1.5")] {
        let o = bsp(mass, height);
        assert!(o.status.success(), "{mass} kg, {height} m: {}", stderr(&o));
    }

    let dir = fresh_dir("cli-absurd");
    let synth = |noise: &str| {
        let cfg = dir.join("lab.toml");
        std::fs::write(&cfg, format!("marker_noise_mm = {noise}\n")).unwrap();
        let out = dir.join(format!("lab-{noise}"));
        armdyn(&[
            "synth",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
    };
    assert_user_error(
        &synth("1e300"),
        &[
            "lab.toml",
            "marker_noise_mm",
            "1e300 mm is not a marker noise (an SD per coordinate, 0–100 mm)",
        ],
    );
    let o = synth("100");
    assert!(o.status.success(), "{}", stderr(&o));

    let out = dir.join("sim");
    let simulate = |iro: &str| armdyn(&["simulate", "--iro", iro, "--out", out.to_str().unwrap()]);
    assert_user_error(
        &simulate("1e300"),
        &[
            "iro_deg",
            "1e300° is not an internal rotation (−180° to 180°",
        ],
    );
    assert_user_error(&simulate("0,-181"), &["iro_deg", "-181°"]);
    assert!(!out.exists());
    let o = simulate("-180,180");
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_usage_exits_2() {
    assert_eq!(armdyn(&["simulate"]).status.code(), Some(2));
    assert_eq!(armdyn(&["frobnicate"]).status.code(), Some(2));
    assert_eq!(
        armdyn(&["bsp", "--mass", "x", "--height", "1", "--sex", "male"])
            .status
            .code(),
        Some(2)
    );
}

#[test]
fn bsp_prints_a_table_and_json() {
    let o = armdyn(&["bsp", "--mass", "30", "--height", "1.35", "--sex", "male"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = String::from_utf8(o.stdout).unwrap();
    assert!(t.contains("upper_arm") && t.contains("de-leva"), "{t}");
    let o = armdyn(&[
        "bsp",
        "--mass",
        "75",
        "--height",
        "1.80",
        "--sex",
        "female",
        "--table",
        "dumas-2007",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["table"], "dumas-2007");
    assert!(v["upper_arm"]["mass_kg"].as_f64().unwrap() > 1.0);
    assert_user_error(
        &armdyn(&[
            "bsp",
            "--mass",
            "30",
            "--height",
            "1.35",
            "--sex",
            "male",
            "--table",
            "zatsiorsky-seluyanov",
        ]),
        &["upper_arm", "outside the adult sample"],
    );
    assert_user_error(
        &armdyn(&["bsp", "--mass", "-3", "--height", "1.35", "--sex", "male"]),
        &["mass_kg"],
    );
    // Bad values of --table, --sex, --units, --load-axes and the sequences are bad usage
    // (exit 2), naming the flag and the accepted values.
    for (args, needles) in [
        (
            vec![
                "bsp", "--mass", "30", "--height", "1.35", "--sex", "male", "--table", "winter",
            ],
            vec!["--table", "winter", "de-leva"],
        ),
        (
            vec!["bsp", "--mass", "30", "--height", "1.35", "--sex", "boy"],
            vec!["--sex", "boy"],
        ),
        (
            vec![
                "analyze",
                "--subject",
                "s",
                "--static",
                "s",
                "t",
                "--out",
                "o",
                "--units",
                "furlong",
            ],
            vec!["--units", "furlong", "mm, cm or m"],
        ),
        (
            vec![
                "analyze",
                "--subject",
                "s",
                "--static",
                "s",
                "t",
                "--out",
                "o",
                "--load-axes",
                "jsc",
            ],
            vec!["--load-axes", "distal, proximal, jcs or jcs-projection"],
        ),
        (
            vec![
                "analyze",
                "--subject",
                "s",
                "--static",
                "s",
                "t",
                "--out",
                "o",
                "--shoulder-sequence",
                "yxy",
            ],
            vec!["--shoulder-sequence", "capitals (YXY)"],
        ),
        (
            vec![
                "analyze",
                "--subject",
                "s",
                "--static",
                "s",
                "t",
                "--out",
                "o",
                "--elbow-sequence",
                "XXY",
            ],
            vec!["--elbow-sequence", "XXY"],
        ),
    ] {
        let o = armdyn(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        for n in needles {
            assert!(stderr(&o).contains(n), "{n:?} not in {}", stderr(&o));
        }
    }
}

#[test]
fn c3d_summary_and_json_match_the_oracle() {
    let file = shared().join("data/c3d-org-samples/sample01/Eb015si.c3d");
    let o = armdyn(&["c3d", file.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = String::from_utf8(o.stdout).unwrap();
    assert!(t.contains("sgi") && t.contains("RFT1"), "{t}");
    let o = armdyn(&["c3d", "--json", file.to_str().unwrap()]);
    assert!(o.status.success());
    let ours: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let reference: serde_json::Value = armdyn_testkit::read_json(
        shared().join("reference/c3d/c3d-org-samples/sample01/Eb015si.c3d.json"),
    );
    for key in [
        "point_count",
        "first_frame",
        "last_frame",
        "analog_samples_per_frame",
    ] {
        assert_eq!(
            ours["header"][key], reference["header"][key],
            "header.{key}"
        );
    }
    assert_eq!(ours["points"]["labels"], reference["points"]["labels"]);
    assert_eq!(
        ours["points"]["markers"][0]["valid_frames"],
        reference["points"]["markers"][0]["valid_frames"]
    );
    assert_eq!(ours["analogs"]["count"], reference["analogs"]["count"]);
}

/// Every C3D file of the shared data that reads.
fn shared_c3d_files() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("c3d")) {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    walk(&shared().join("data"), &mut files);
    files.sort();
    files
}

/// `c3d --json` is JSON on every file that reads, control characters in parameter strings
/// included (MACsample.c3d holds a C1 control, U+008F, which the console escaping had written
/// as `\u{8f}`); the summary text keeps the console escaping.
#[test]
fn c3d_json_is_json_on_every_shared_file() {
    let files = shared_c3d_files();
    if files.is_empty() {
        eprintln!("skipped: no shared data");
        return;
    }
    let mut read = 0;
    for f in &files {
        let o = armdyn(&["c3d", "--json", f.to_str().unwrap()]);
        if !o.status.success() {
            continue;
        }
        read += 1;
        let v: Result<serde_json::Value, _> = serde_json::from_slice(&o.stdout);
        assert!(v.is_ok(), "{}: not JSON: {:?}", f.display(), v.err());
        let text = String::from_utf8(o.stdout).unwrap();
        assert!(
            !text.chars().any(|c| c.is_control() && c != '\n'),
            "{}: a raw control character on stdout",
            f.display()
        );
    }
    assert!(read >= 50, "{read} of {} files read", files.len());
    let mac = shared().join("data/c3d-org-samples/sample06/MACsample.c3d");
    let o = armdyn(&["c3d", "--json", mac.to_str().unwrap()]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("\\u008f") && !text.contains("\\u{8f}"),
        "{text}"
    );
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(v.to_string().contains('\u{8f}'));
}

#[test]
fn unreadable_c3d_files_exit_1_with_the_reason() {
    let empty = shared().join("data/btkdata-others/Empty.c3d");
    assert_user_error(
        &armdyn(&["c3d", empty.to_str().unwrap()]),
        &["Empty.c3d", "truncated"],
    );
    let bad = shared().join("data/c3d-org-samples/sample18/bad_parameter_section.c3d");
    assert_user_error(
        &armdyn(&["c3d", bad.to_str().unwrap()]),
        &["bad_parameter_section.c3d", "byte offset"],
    );
    assert_user_error(
        &armdyn(&["c3d", "/nonexistent/x.c3d"]),
        &["/nonexistent/x.c3d"],
    );
}

/// `armdyn c3d` on a FIFO is refused by the reader (as every other input is), and does not
/// block waiting for a writer: run with a timeout so that a regression fails, not hangs.
#[cfg(unix)]
#[test]
fn c3d_on_a_fifo_is_refused() {
    let dir = fresh_dir("cli-fifo");
    let fifo = dir.join("trial.c3d");
    let made = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(made.success());
    let mut child = Command::new(env!("CARGO_BIN_EXE_armdyn"))
        .args(["c3d", fifo.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > std::time::Duration::from_secs(30) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("armdyn c3d blocked on a FIFO for 30 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let o = child.wait_with_output().unwrap();
    assert_user_error(
        &o,
        &[
            "trial.c3d",
            "the C3D file is a FIFO (named pipe), not a regular file",
        ],
    );
    // The neighbour: a regular file at the same path reads.
    std::fs::remove_file(&fifo).unwrap();
    std::fs::copy(
        shared().join("data/c3d-org-samples/sample01/Eb015si.c3d"),
        &fifo,
    )
    .unwrap();
    let o = armdyn(&["c3d", fifo.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// synth → analyze from the command line: the outputs other tools open, close to the truth.
#[test]
fn synth_then_analyze() {
    let dir = fresh_dir("cli-lab");
    let d = dir.to_str().unwrap();
    let o = armdyn(&["synth", "--out", d]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("out");
    let o = analyze_lab(&dir, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    for ext in ["csv", "sto", "json"] {
        assert!(out.join(format!("dynamic.{ext}")).is_file(), "{ext}");
    }
    let sto = std::fs::read_to_string(out.join("dynamic.sto")).unwrap();
    assert!(sto.contains("endheader\ntime\t"), "STO header");
    let json: serde_json::Value = armdyn_testkit::read_json(out.join("dynamic.json"));
    assert_eq!(json["frames"], 551);
    // Shoulder flexion against the truth (0 mm noise, default 6 Hz filter).
    let read = |p: &Path, col: &str| -> Vec<f64> {
        let mut r = csv::Reader::from_path(p).unwrap();
        let i = r.headers().unwrap().iter().position(|h| h == col).unwrap();
        r.records()
            .map(|x| x.unwrap()[i].parse().unwrap())
            .collect()
    };
    let ours = read(&out.join("dynamic.csv"), "r_shoulder_angle_fe_deg");
    let truth = read(&dir.join("truth.csv"), "r_shoulder_angle_fe_deg");
    let rms = (ours
        .iter()
        .zip(&truth)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / ours.len() as f64)
        .sqrt();
    assert!(rms < 0.1, "shoulder flexion RMS error {rms}°");
    let ours = read(&out.join("dynamic.csv"), "r_shoulder_force_z_N");
    let truth = read(&dir.join("truth.csv"), "r_shoulder_force_z_N");
    let peak = truth.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let worst = ours
        .iter()
        .zip(&truth)
        .skip(5)
        .take(ours.len() - 10)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 0.1 * peak,
        "shoulder Fz worst error {worst} N of {peak} N"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A trial whose POINT:RATE (120 Hz) differs from its header's rate (100 Hz), with the
/// sensor's ANALOG:RATE 1000 Hz: the analysis had blamed the sensor ("the analog rate 1000 Hz
/// is not an integer multiple of the marker rate 120 Hz"); the file's rates are what the
/// warnings name, with the rate used, and the analysis runs on the data layout's rates.
#[test]
fn a_point_rate_unlike_the_headers_is_named_not_the_sensor() {
    let dir = fresh_dir("cli-rates");
    let d = dir.to_str().unwrap();
    let o = armdyn(&["synth", "--out", d]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut bytes = std::fs::read(dir.join("dynamic.c3d")).unwrap();
    // POINT:RATE: the parameter record `4, group 1, "RATE", offset (2), type 4, 0 dims, f32`.
    let at = (512..bytes.len() - 12)
        .find(|&j| bytes[j..j + 4] == *b"RATE" && bytes[j - 1] == 1 && bytes[j - 2] == 4)
        .expect("POINT:RATE");
    assert_eq!(bytes[at + 8..at + 12], 100f32.to_le_bytes());
    bytes[at + 8..at + 12].copy_from_slice(&120f32.to_le_bytes());
    let trial = dir.join("rates.c3d");
    std::fs::write(&trial, &bytes).unwrap();
    let out = dir.join("out");
    let o = armdyn(&[
        "analyze",
        "--subject",
        &format!("{d}/subject.toml"),
        "--static",
        &format!("{d}/static.c3d"),
        trial.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-report",
    ]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(!e.contains("not an integer multiple"), "{e}");
    assert!(
        e.contains("the header's frame rate 100 Hz differs from POINT:RATE 120 Hz; POINT:RATE (120 Hz) is used"),
        "{e}"
    );
    assert!(
        e.contains("the analog channels are at 1200 Hz (POINT:RATE × 10)"),
        "{e}"
    );
    let t = String::from_utf8(o.stdout).unwrap();
    assert!(t.contains("at 120 Hz"), "{t}");
    // The file as written (the neighbour): no rate warning.
    let o = armdyn(&["c3d", &format!("{d}/dynamic.c3d")]);
    assert!(!String::from_utf8(o.stdout).unwrap().contains("POINT:RATE"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn analyze_bad_input_is_named_and_nothing_is_half_written() {
    let dir = fresh_dir("cli-badlab");
    let d = dir.to_str().unwrap();
    assert!(armdyn(&["synth", "--out", d]).status.success());
    let subject = std::fs::read_to_string(dir.join("subject.toml")).unwrap();
    let st = format!("{d}/static.c3d");
    let dy = format!("{d}/dynamic.c3d");
    let out = dir.join("out");
    let o_s = out.to_str().unwrap();
    // An unknown subject-file key.
    let bad = dir.join("bad_key.toml");
    std::fs::write(&bad, subject.replace("mass_kg", "mass_kgs")).unwrap();
    let o = armdyn(&[
        "analyze",
        "--subject",
        bad.to_str().unwrap(),
        "--static",
        &st,
        &dy,
        "--out",
        o_s,
    ]);
    assert_user_error(&o, &["bad_key.toml", "mass_kgs"]);
    // A missing sensor channel.
    let bad = dir.join("bad_channel.toml");
    std::fs::write(&bad, subject.replace("\"Mz\"", "\"Mq\"")).unwrap();
    let o = armdyn(&[
        "analyze",
        "--subject",
        bad.to_str().unwrap(),
        "--static",
        &st,
        &dy,
        "--out",
        o_s,
    ]);
    assert_user_error(&o, &["dynamic.c3d", "channel 'Mq' not found"]);
    assert!(
        !out.join("dynamic.csv").exists(),
        "output written for a failed trial"
    );
    // A trial whose markers do not match the static trial, and an unreadable one, among a
    // good one: the good one is written, the exit status says that two failed.
    let gait = shared().join("data/c3d-org-samples/sample01/Eb015pi.c3d");
    let empty = shared().join("data/btkdata-others/Empty.c3d");
    let good = dir.join("subject.toml");
    let o = armdyn(&[
        "analyze",
        "--subject",
        good.to_str().unwrap(),
        "--static",
        &st,
        &dy,
        gait.to_str().unwrap(),
        empty.to_str().unwrap(),
        "--out",
        o_s,
    ]);
    assert_user_error(
        &o,
        &[
            "2 of 3 trials failed",
            "Eb015pi.c3d",
            "match the static trial",
            "Empty.c3d",
        ],
    );
    assert!(out.join("dynamic.csv").is_file());
    assert!(!out.join("Eb015pi.csv").exists() && !out.join("Empty.csv").exists());
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    // A static trial without the landmarks.
    let o = armdyn(&[
        "analyze",
        "--subject",
        good.to_str().unwrap(),
        "--static",
        &dy,
        &dy,
        "--out",
        o_s,
    ]);
    assert_user_error(&o, &["dynamic.c3d", "landmark RGH"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn study_with_a_missing_file_exits_1() {
    assert_user_error(
        &armdyn(&["study", "/nonexistent/study.toml"]),
        &["/nonexistent/study.toml"],
    );
}

/// `analyze --study`: every subject's trials in one run, each into `OUT/<id>/`; a missing trial
/// fails alone (exit 1, one line naming it). Two trials with one file stem are refused before
/// anything is written.
#[test]
fn analyze_a_study_file_and_refuse_colliding_outputs() {
    let dir = fresh_dir("cli-batch");
    for id in ["A1", "A2"] {
        let cfg = write_config(
            &dir,
            &format!(
                "duration_s = 1.5\n[subject]\nid = \"{id}\"\nmass_kg = 30\nheight_m = 1.35\nsex = \"male\"\nsides = [\"r\"]\n"
            ),
        );
        let o = armdyn(&[
            "synth",
            "--config",
            &cfg,
            "--out",
            dir.join(id).to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    std::fs::write(
        dir.join("batch.toml"),
        "[[groups]]\nname = \"all\"\n\
         [[groups.subjects]]\nsubject = \"A1/subject.toml\"\nstatic = \"A1/static.c3d\"\ntrials = [\"A1/dynamic.c3d\", \"A1/nothere.c3d\"]\n\
         [[groups.subjects]]\nsubject = \"A2/subject.toml\"\nstatic = \"A2/static.c3d\"\ntrials = [\"A2/dynamic.c3d\"]\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o = armdyn(&[
        "analyze",
        "--study",
        dir.join("batch.toml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_user_error(&o, &["1 of 3 trials failed", "A1", "nothere.c3d"]);
    // A study's crop that reaches past the trial is refused for that trial, as on the command
    // line (the trial has 151 frames).
    std::fs::write(
        dir.join("crop.toml"),
        "[[groups]]\nname = \"all\"\n\
         [[groups.subjects]]\nsubject = \"A1/subject.toml\"\nstatic = \"A1/static.c3d\"\ntrials = [{ file = \"A1/dynamic.c3d\", frames = [1, 100000] }]\n",
    )
    .unwrap();
    let o = armdyn(&[
        "analyze",
        "--study",
        dir.join("crop.toml").to_str().unwrap(),
        "--out",
        dir.join("crop").to_str().unwrap(),
    ]);
    assert_user_error(
        &o,
        &[
            "dynamic.c3d",
            "frames 1–100000 reach outside the file's frames 1–151",
        ],
    );
    for id in ["A1", "A2"] {
        for ext in ["csv", "sto", "json"] {
            assert!(
                out.join(id).join(format!("dynamic.{ext}")).is_file(),
                "{id} {ext}"
            );
        }
    }
    // One subject, two trials named alike: refused, nothing written.
    let o2 = dir.join("o2");
    let o = armdyn(&[
        "analyze",
        "--subject",
        dir.join("A1/subject.toml").to_str().unwrap(),
        "--static",
        dir.join("A1/static.c3d").to_str().unwrap(),
        dir.join("A1/dynamic.c3d").to_str().unwrap(),
        dir.join("A2/dynamic.c3d").to_str().unwrap(),
        "--out",
        o2.to_str().unwrap(),
    ]);
    assert_user_error(&o, &["would both write dynamic.csv", "rename one"]);
    assert!(!o2.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The virtual lab's files and the `analyze` arguments for them.
fn lab(name: &str) -> (PathBuf, Vec<String>) {
    let dir = fresh_dir(&format!("cli-{name}"));
    let d = dir.to_str().unwrap().to_string();
    let o = armdyn(&["synth", "--out", &d]);
    assert!(o.status.success(), "{}", stderr(&o));
    let args = vec![
        "analyze".to_string(),
        "--subject".into(),
        format!("{d}/subject.toml"),
        "--static".into(),
        format!("{d}/static.c3d"),
        format!("{d}/dynamic.c3d"),
    ];
    (dir, args)
}

fn run(args: &[String], extra: &[&str]) -> Output {
    let mut all: Vec<&str> = args.iter().map(String::as_str).collect();
    all.extend_from_slice(extra);
    armdyn(&all)
}

/// `--units m` on files that state millimetres used to scale every dynamic trial by 1000
/// (215 kN·m) and was ignored on the static trial. One rule now, for every file: the file's own
/// unit wins, the stated unit is for files without one, and the difference is reported.
#[test]
fn a_stated_unit_never_overrides_the_files_own() {
    let (dir, args) = lab("units");
    let plain = dir.join("plain");
    let stated = dir.join("stated");
    let o = run(&args, &["--out", plain.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&args, &["--out", stated.to_str().unwrap(), "--units", "m"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let a = std::fs::read_to_string(plain.join("dynamic.csv")).unwrap();
    let b = std::fs::read_to_string(stated.join("dynamic.csv")).unwrap();
    assert_eq!(a, b, "the same numbers with and without --units m");
    let warnings = stderr(&o);
    assert!(
        warnings.contains("the stated unit 'm' is not applied"),
        "{warnings}"
    );
    let j = read_json(stated.join("dynamic.json"));
    let units: Vec<&serde_json::Value> = j["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|w| w["kind"] == "reader" && w["message"].as_str().unwrap().contains("'m'"))
        .collect();
    // Once for the static trial, once for the dynamic one, each naming its file.
    assert_eq!(units.len(), 2, "{units:?}");
    assert!(
        units
            .iter()
            .any(|w| w["file"].as_str().unwrap().ends_with("static.c3d"))
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--frames` and `--time` analyse part of a trial on the file's clock; `--static-frames`
/// chooses the static pose; the JSON records the frames, the static window and the
/// calibration residuals, and its warnings are typed records.
#[test]
fn cropping_and_static_frames_from_the_command_line() {
    let (dir, args) = lab("crop");
    let out = dir.join("out");
    let o = run(
        &args,
        &[
            "--out",
            out.to_str().unwrap(),
            "--frames",
            "101:300",
            "--static-frames",
            "1:50",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = stdout(&o);
    assert!(stdout.contains("200 frames (101–300)"), "{stdout}");
    let j = read_json(out.join("dynamic.json"));
    assert_eq!(j["frames"], 200);
    assert_eq!(j["first_frame"], 101);
    assert_eq!(j["last_frame"], 300);
    assert_eq!(j["static_window"]["choice"], "given");
    assert_eq!(j["static_window"]["frames"]["first"], 1);
    assert_eq!(j["static_window"]["frames"]["last"], 50);
    assert!(!j["calibration_residuals"].as_array().unwrap().is_empty());
    assert!(j["warnings"][0]["kind"].is_string() && j["warnings"][0]["message"].is_string());
    let mut r = csv::Reader::from_path(out.join("dynamic.csv")).unwrap();
    let first: f64 = r.records().next().unwrap().unwrap()[0].parse().unwrap();
    assert!(
        (first - 1.0).abs() < 1e-12,
        "time_s of the uncropped file: {first}"
    );
    // --time selects the same frames.
    let out2 = dir.join("out2");
    let o = run(
        &args,
        &["--out", out2.to_str().unwrap(), "--time", "1:2.99"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(read_json(out2.join("dynamic.json"))["first_frame"], 101);
    assert_eq!(read_json(out2.join("dynamic.json"))["frames"], 200);
    // Both at once, or a malformed range, is bad usage.
    let o = run(&args, &["--out", "x", "--frames", "1:2", "--time", "0:1"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = run(&args, &["--out", "x", "--frames", "30:10"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("the first frame comes after the last"));
    // A range outside the trial is a user error naming the trial's frames.
    let o = run(
        &args,
        &["--out", out.to_str().unwrap(), "--frames", "9000:9100"],
    );
    assert_user_error(&o, &["dynamic.c3d", "outside the file's frames 1–551"]);
    // A range that reaches past the file's ends is refused too (it used to be clamped without
    // a word), naming the file's frames and times; one exactly at the ends is the whole file.
    for (flag, range) in [
        ("--frames", "500:600"),
        ("--frames", "0:551"),
        ("--time", "0:100"),
        ("--time", "5:5.51"),
    ] {
        let o = run(&args, &["--out", out.to_str().unwrap(), flag, range]);
        assert_user_error(
            &o,
            &[
                "dynamic.c3d",
                "reach",
                "outside the file's frames 1–551 (0.000–5.500 s)",
            ],
        );
    }
    for (flag, range) in [("--frames", "1:551"), ("--time", "0:5.5")] {
        let o = run(&args, &["--out", out.to_str().unwrap(), flag, range]);
        assert!(o.status.success(), "{flag} {range}: {}", stderr(&o));
        assert_eq!(read_json(out.join("dynamic.json"))["frames"], 551);
    }
    // A huge time is printed in scientific notation, not with 301 digits.
    let o = run(
        &args,
        &["--out", out.to_str().unwrap(), "--time", "0:1e300"],
    );
    assert_user_error(&o, &["0–1e300 s reaches outside"]);
    assert!(!stderr(&o).contains("00000000"), "{}", stderr(&o));
    // The static trial's frames: the same rule, naming the key.
    let o = run(
        &args,
        &["--out", out.to_str().unwrap(), "--static-frames", "1:1000"],
    );
    assert_user_error(
        &o,
        &[
            "static.frames",
            "reach outside the file's frames 1–",
            "static.c3d",
        ],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// pyomeca's box-handling trial given as its own static trial (the newcomer's first try: the
/// file has no still static trial) used to give ±90 N at an unloaded shoulder without a word;
/// now it is refused, saying how to choose still frames.
#[test]
fn a_moving_static_trial_is_refused() {
    let dir = fresh_dir("cli-moving-static");
    // pyomeca's map without TH1–2, the clavicle, RUA5, RFA4–5 and the hand.
    let kept = [
        "IJ", "PX", "C7", "T8", "RSHA", "RSHP", "REL", "REM", "RUA1", "RUA2", "RUA3", "RUA4",
        "RRS", "RUS", "RFA1", "RFA2", "RFA3",
    ];
    let map: Vec<_> = labels::PYOMECA
        .into_iter()
        .filter(|(name, _)| kept.contains(name))
        .collect();
    assert_eq!(map.len(), kept.len());
    let text = format!(
        "id = \"P\"\nmass_kg = 60\nheight_m = 1.65\nsex = \"female\"\n{}",
        labels::toml(&map)
    );
    let subject = write_config(&dir, &text);
    let trial = shared().join("data/pyomeca/markers_analogs.c3d");
    let t = trial.to_str().unwrap();
    let out = dir.join("out");
    let o = armdyn(&[
        "analyze",
        "--subject",
        &subject,
        "--static",
        t,
        t,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_user_error(
        &o,
        &[
            "markers_analogs.c3d",
            "not still",
            "stillest 1.00 s",
            "--static-frames",
            "[static] frames",
        ],
    );
    assert!(!out.join("markers_analogs.csv").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Issue 14 item 4: `simulate --config` figures follow the configured motion. With a shoulder
/// abduction config, figure3.svg is titled by the abduction (not the seed's flexion) and plots
/// the ab/adduction angle, signed (+ adduction); the IRO legend is drawn once.
#[test]
fn simulate_figures_follow_an_abduction_config() {
    let dir = fresh_dir("cli-abduction");
    let cfg = write_config(
        &dir,
        "iro_deg = [0, 30]\n[shoulder]\nfe = { kind = \"constant\", value_deg = 0 }\n\
         aa = { kind = \"cosine\", from_deg = 0, to_deg = -90, period_s = 4 }\n",
    );
    let out = dir.join("out");
    let o = armdyn(&["simulate", "--config", &cfg, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(out.join("figure3.svg")).unwrap();
    assert!(
        svg.contains("Shoulder abduction 0° → 90° → 0° in 4 s"),
        "title"
    );
    assert!(!svg.contains("Shoulder flexion"), "the seed's title");
    assert!(
        svg.contains("\naa, + adduction\n"),
        "the abduction angle is plotted"
    );
    assert!(!svg.contains("\nfe, + flexion\n"), "flexion does not move");
    assert_eq!(svg.matches("\nIRO 30°\n").count(), 1, "one legend");
    let svg = std::fs::read_to_string(out.join("figure4.svg")).unwrap();
    assert!(
        svg.contains("shoulder abduction 0° → 90° → 0°"),
        "figure 4's title"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Issue 14 item 1 and issue 11 through the command line: one subject per group runs and the
/// report says why there is no test; a subject's arm in both groups exits 1 naming both.
#[test]
fn study_of_one_subject_per_group_and_an_ambiguous_cohort() {
    let dir = fresh_dir("cli-study-small");
    let o = armdyn(&["demo", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let entry = |base: &str| {
        format!(
            "[[groups.subjects]]\nsubject = \"cohort/{base}/subject.toml\"\n\
             static = \"cohort/{base}/static.c3d\"\ntrials = [\"cohort/{base}/flexion1.c3d\"]\n"
        )
    };
    let small = dir.join("small.toml");
    std::fs::write(
        &small,
        format!(
            "out = \"small\"\n[[groups]]\nname = \"healthy\"\n{}[[groups]]\nname = \"affected\"\n{}",
            entry("healthy/H01"),
            entry("affected/A01")
        ),
    )
    .unwrap();
    let o = armdyn(&["study", small.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(dir.join("small/report.html")).unwrap();
    assert!(html.contains("No statistical test"), "the report says why");
    assert!(html.contains("at least two subjects per group"));
    let both = dir.join("both.toml");
    std::fs::write(
        &both,
        format!(
            "[[groups]]\nname = \"healthy\"\n{}[[groups]]\nname = \"affected\"\n{}",
            entry("healthy/H01"),
            entry("healthy/H01")
        ),
    )
    .unwrap();
    let o = armdyn(&["study", both.to_str().unwrap()]);
    assert_user_error(
        &o,
        &[
            "both.toml",
            "groups[1].subjects[0]",
            "'H01'",
            "in both groups",
        ],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A subject id holding a NUL and a newline (TOML escapes) reaches the study's warnings
/// escaped, on one line, as in the errors: no raw control byte on stderr.
#[test]
fn study_warnings_escape_control_characters_of_ids() {
    let dir = fresh_dir("cli-study-nul");
    let o = armdyn(&["demo", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let base = dir.join("cohort/healthy/H01");
    let subject = std::fs::read_to_string(base.join("subject.toml")).unwrap();
    assert!(subject.contains("id = \"H01\""));
    std::fs::write(
        base.join("nul.toml"),
        subject.replace("id = \"H01\"", "id = \"H\\u000001\\nX\""),
    )
    .unwrap();
    let entry = |base: &str, file: &str| {
        format!(
            "[[groups.subjects]]\nsubject = \"cohort/{base}/{file}\"\n\
             static = \"cohort/{base}/static.c3d\"\ntrials = [\"cohort/{base}/flexion1.c3d\"]\n"
        )
    };
    let study = dir.join("nul.toml");
    std::fs::write(
        &study,
        format!(
            "out = \"nul\"\n[[groups]]\nname = \"healthy\"\n{}[[groups]]\nname = \"affected\"\n{}",
            entry("healthy/H01", "nul.toml"),
            entry("affected/A01", "subject.toml")
        ),
    )
    .unwrap();
    let o = armdyn(&["study", study.to_str().unwrap()]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    // The de Leva note on the (child) subjects is a warning that names the ids (one line
    // for both: the same note with other numbers).
    let line = e
        .lines()
        .find(|l| {
            l.starts_with("warning: de-leva")
                && l.contains("(2 subjects or trials: H\\u{0}01\\nX, A01)")
        })
        .unwrap_or_else(|| panic!("no escaped warning in {e:?}"));
    assert!(line.contains("shorter"), "{line}");
    assert!(!e.contains('\0'), "a raw NUL on stderr: {e:?}");
    assert!(
        e.lines()
            .all(|l| l.starts_with("warning: ") || l.starts_with("note: ")),
        "a warning split over lines: {e:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `armdyn help subject` prints the subject-file reference, which is `docs/subject.md`; an
/// unknown topic is a one-line error listing the commands.
#[test]
fn help_subject_prints_the_reference() {
    let o = armdyn(&["help", "subject"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let committed = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/subject.md"
    ))
    .unwrap();
    assert_eq!(text, committed);
    assert!(
        text.contains("| `reject_residual_mm` | number, mm | `25.0` |"),
        "{text}"
    );
    let o = armdyn(&["help", "analyze"]);
    assert!(o.status.success() && stdout(&o).contains("--static-frames"));
    assert_user_error(
        &armdyn(&["help", "nope"]),
        &["no help on 'nope'", "subject", "analyze"],
    );
}

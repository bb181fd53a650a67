//! The stages' contracts: the static window (stillest, given, refused when moving), the
//! calibration residual, cropping on the file's clock, one unit rule for every file, and the
//! errors that name their file.

use armdyn::analyze::{
    AnalyzeError, Crop, StaticTrial, TrialOptions, WindowChoice, analyze_data, calibrate_subject,
};
use armdyn::synth::{SynthConfig, virtual_lab};
use armdyn::warning::WarningKind;
use nalgebra::Vector3;
use std::path::Path;

fn config() -> SynthConfig {
    toml::from_str(
        r#"
duration_s = 4.0
static_s = 3.0
marker_noise_mm = 0.3
seed = 5
[shoulder]
fe = { kind = "sine", offset_deg = 60, amplitude_deg = 50, period_s = 3 }
[elbow]
fe = { kind = "sine", offset_deg = 45, amplitude_deg = 30, period_s = 2 }
"#,
    )
    .unwrap()
}

/// The virtual lab of [`config`] and its subject calibrated from its static trial.
fn lab_and_model() -> (armdyn::synth::VirtualLab, armdyn::analyze::SubjectModel) {
    let lab = virtual_lab(&config(), Path::new("<test>")).unwrap();
    let model = calibrate_subject(
        &lab.subject,
        Path::new("s.toml"),
        &StaticTrial::data(&lab.static_markers),
    )
    .unwrap();
    (lab, model)
}

/// A static trial whose first second moves (every marker sways by 40 mm): the stillest 1 s
/// window lies in the still part, and the calibration equals the one from a still trial.
#[test]
fn the_static_pose_is_the_stillest_window() {
    let lab = virtual_lab(&config(), Path::new("<test>")).unwrap();
    let still = calibrate_subject(
        &lab.subject,
        Path::new("s.toml"),
        &StaticTrial::data(&lab.static_markers),
    )
    .unwrap();
    let mut moving = lab.static_markers.clone();
    let rate = moving.rate_hz;
    for p in &mut moving.positions {
        for (k, v) in p.iter_mut().enumerate().take(rate as usize) {
            let t = k as f64 / rate;
            // Each marker on its own: a posture change, not a common translation.
            *v += Vector3::new(0.04 * (7.0 * t).sin(), 0.0, 0.04 * (5.0 * t).cos()) * v.x.signum();
        }
    }
    let model = calibrate_subject(
        &lab.subject,
        Path::new("s.toml"),
        &StaticTrial::data(&moving),
    )
    .unwrap();
    let w = &model.static_window;
    assert_eq!(w.choice, WindowChoice::Stillest);
    let n = (rate as usize) * 3;
    assert!(w.frames.first > rate as usize, "{}", w.frames);
    assert_eq!(
        w.frames.last - w.frames.first + 1,
        rate as usize,
        "1 s window"
    );
    assert!(w.frames.last <= n, "{}", w.frames);
    let worst = w.movement.iter().map(|m| m.rms_mm).fold(0.0, f64::max);
    // 0.3 mm of noise per coordinate is 0.52 mm of 3-D RMS distance.
    assert!(
        worst < 0.6,
        "the still part moves {worst} mm (noise 0.52 mm)"
    );
    // The window's frames and times are reported.
    assert!((w.frames.start_s - (w.frames.first - 1) as f64 / rate).abs() < 1e-12);
    // Same calibration as from the still trial, within the noise.
    let (a, b) = (&still.calibrations[0], &model.calibrations[0]);
    for (x, y) in a.upper_arm.local.iter().zip(&b.upper_arm.local) {
        assert!((x - y).norm() < 2e-4, "{x} vs {y}");
    }
    // The calibration residual per segment is reported, at the noise level.
    let ua = model
        .residuals
        .iter()
        .find(|r| r.segment == "r upper arm")
        .unwrap();
    assert!(ua.mean_residual_mm < 0.5, "{ua:?}");
}

/// A trial that moves throughout is refused as a static trial, naming the window, the marker
/// and what to do; frames given explicitly are used as given.
#[test]
fn a_moving_static_trial_is_refused_and_frames_can_be_given() {
    let lab = virtual_lab(&config(), Path::new("<test>")).unwrap();
    let e = calibrate_subject(
        &lab.subject,
        Path::new("s.toml"),
        &StaticTrial::data(&lab.dynamic_markers),
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, AnalyzeError::Static { .. }), "{msg}");
    for needle in [
        "not still",
        "stillest",
        "frames",
        "--static-frames",
        "max_movement_mm",
    ] {
        assert!(msg.contains(needle), "{needle:?} not in {msg}");
    }
    let model = calibrate_subject(
        &lab.subject,
        Path::new("s.toml"),
        &StaticTrial::data(&lab.static_markers).frames(11, 60),
    )
    .unwrap();
    let w = &model.static_window;
    assert_eq!(w.choice, WindowChoice::Given);
    assert_eq!((w.frames.first, w.frames.last), (11, 60));
    assert!((w.frames.start_s - 0.1).abs() < 1e-12);
    // Frames outside the file name the key.
    let e = calibrate_subject(
        &lab.subject,
        Path::new("s.toml"),
        &StaticTrial::data(&lab.static_markers).frames(5000, 6000),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("static.frames") && e.contains("outside"), "{e}");
}

/// A cluster that is not rigid in the static trial (one marker jumps 9 mm every other frame,
/// below the movement limit) is named by its calibration residual.
#[test]
fn a_large_calibration_residual_is_warned() {
    let lab = virtual_lab(&config(), Path::new("<test>")).unwrap();
    let mut s = lab.static_markers.clone();
    let i = s.find("RUA3", &Default::default()).unwrap();
    for (k, v) in s.positions[i].iter_mut().enumerate() {
        if k % 2 == 0 {
            v.x += 0.009;
        }
    }
    let mut subject = lab.subject.clone();
    subject.static_pose.max_residual_mm = 1.0;
    let model = calibrate_subject(&subject, Path::new("s.toml"), &StaticTrial::data(&s)).unwrap();
    let w = model
        .warnings
        .iter()
        .find(|w| w.kind == WarningKind::CalibrationResidual)
        .expect("a residual warning");
    assert_eq!(w.segment.as_deref(), Some("upper arm"));
    assert!(
        w.message.contains("RUA3") && w.message.contains("max_residual_mm"),
        "{w}"
    );
}

/// `time_s` is the file's own time and `frame` its frame number (issue 23): a TRC whose
/// `Time` column starts at 0.23 s on `Frame#` 23 (as OpenSim's Rajagopal running trial;
/// `(23 − 1) / 100` would be one frame off) writes `time_s` 0.23, 0.24, … and `frame` 23, 24, …
/// in its CSV and STO, the JSON keeps both, a time crop is on that clock, and one outside it
/// is refused naming the file's frames and times.
#[test]
fn time_s_and_frame_are_the_files_own_clock() {
    let (lab, _) = lab_and_model();
    // The markers only (a TRC holds no analog channels).
    let mut subject = lab.subject.clone();
    subject.sensor = None;
    let model = calibrate_subject(
        &subject,
        Path::new("s.toml"),
        &StaticTrial::data(&lab.static_markers),
    )
    .unwrap();
    let m = &lab.dynamic_markers;
    let dir = armdyn_testkit::fresh_dir("clock");
    let trc = dir.join("late.trc");
    armdyn_testkit::write_trc_from(&trc, m.rate_hz, &m.labels, &m.positions, 23, 0.23);
    let r = armdyn::analyze::analyze_trial(&model, &trc, &TrialOptions::default()).unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    armdyn::analyze::write_outputs(&model, &r, &out).unwrap();
    let (h, rows) = armdyn_testkit::read_csv(&out.join("late.csv"));
    assert_eq!(h[..2], ["time_s", "frame"]);
    let n = m.frame_count();
    assert_eq!(rows.len(), n);
    for (k, row) in rows.iter().enumerate() {
        let file_time = ((0.23 + k as f64 / m.rate_hz) * 1e6).round() / 1e6;
        assert!((row[0] - file_time).abs() < 1e-12, "row {k}: {}", row[0]);
        assert_eq!(row[1], (23 + k) as f64, "row {k}");
    }
    let sto = std::fs::read_to_string(out.join("late.sto")).unwrap();
    let mut lines = sto.lines().skip_while(|l| *l != "endheader").skip(1);
    assert!(lines.next().unwrap().starts_with("time\tframe\t"));
    assert!(
        lines.next().unwrap().starts_with("0.23\t23\t"),
        "{sto:.400}"
    );
    let json = armdyn_testkit::read_json(out.join("late.json"));
    assert_eq!(json["first_frame"], 23);
    assert_eq!(json["start_s"], 0.23);
    assert_eq!(json["last_frame"], 23 + n - 1);
    assert!(
        json["columns"][0]["column"]
            .as_str()
            .unwrap()
            .ends_with("_deg")
    );
    // A time crop is on the same clock: 0.5–1.0 s is frames 50–100.
    let crop = |c: Crop| {
        armdyn::analyze::analyze_trial(
            &model,
            &trc,
            &TrialOptions {
                crop: Some(c),
                ..Default::default()
            },
        )
    };
    let part = crop(Crop::time(0.5, 1.0).unwrap()).unwrap();
    assert_eq!(part.timeline.frame_number(0), 50);
    assert_eq!(part.time_s.len(), 51);
    assert!((part.time_s[0] - 0.5).abs() < 1e-12, "{}", part.time_s[0]);
    let e = crop(Crop::time(0.1, 1.0).unwrap()).unwrap_err().to_string();
    assert!(e.contains("frames 23–") && e.contains("(0.230–"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
    // The Rajagopal running trial itself: its first row is Frame# 23 at Time 0.23.
    let run =
        armdyn_testkit::shared_required().join("data-labs/opensim-rajagopal/subject01_run.trc");
    if run.is_file() {
        let tl = armdyn::kinematics::markers::MarkerData::read(&run, None)
            .unwrap()
            .timeline();
        assert_eq!((tl.frame_number(0), tl.time_s(0)), (23, 0.23));
        assert_eq!(tl.time_s(1), 0.24);
    }
}

/// A crop keeps the file's frame numbers and clock, and (analysed over a 1 s margin) gives the
/// same values as the uncropped trial at the same frames.
#[test]
fn cropping_keeps_the_file_clock() {
    let (lab, model) = lab_and_model();
    let whole = analyze_data(
        &model,
        &lab.dynamic_markers,
        &lab.analogs,
        &TrialOptions::default(),
    )
    .unwrap();
    let crop = |c: Crop| {
        analyze_data(
            &model,
            &lab.dynamic_markers,
            &lab.analogs,
            &TrialOptions {
                crop: Some(c),
                ..Default::default()
            },
        )
    };
    let by_frames = crop(Crop::Frames {
        first: 151,
        last: 250,
    })
    .unwrap();
    let by_time = crop(Crop::Time {
        start_s: 1.5,
        end_s: 2.495,
    })
    .unwrap();
    for r in [&by_frames, &by_time] {
        assert_eq!(r.time_s.len(), 100);
        assert_eq!(r.timeline.frame_number(0), 151);
        assert!((r.time_s[0] - 1.5).abs() < 1e-12, "{}", r.time_s[0]);
        let mut worst = 0.0f64;
        for k in 0..100 {
            let (a, b) = (&r.arms[0], &whole.arms[0]);
            worst = worst.max((a.elbow.angles[k][0] - b.elbow.angles[150 + k][0]).abs());
            worst = worst.max(
                (a.loads.shoulder.lab.force[k] - b.loads.shoulder.lab.force[150 + k]).norm()
                    / b.loads.shoulder.lab.force[150 + k].norm().max(1.0),
            );
        }
        eprintln!("crop against the whole trial: worst difference {worst:e}");
        // The filter's edge transient, a second (100 frames) before the part asked for, has
        // decayed to rounding: measured 2.9e-13.
        assert!(worst < 1e-9, "crop differs from the whole trial by {worst}");
    }
    // Frames outside the trial: an error naming the file's frames.
    let e = crop(Crop::Frames {
        first: 5000,
        last: 6000,
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("outside the file's frames 1–401"), "{e}");
    assert_eq!(
        Crop::parse("20:10", false).unwrap_err(),
        "'20:10': the first frame comes after the last"
    );
    assert!(Crop::parse("1.5:x", true).is_err());
}

/// A gap in the crop's margin only is not named (it concerns no frame asked for); one that
/// reaches into the part asked for is, with the file's frame numbers.
#[test]
fn a_crop_names_only_the_gaps_that_reach_its_frames() {
    let (lab, model) = lab_and_model();
    let crop = Some(Crop::Frames {
        first: 151,
        last: 250,
    });
    let gaps = |missing: std::ops::Range<usize>, crop: Option<Crop>| -> Vec<String> {
        let mut m = lab.dynamic_markers.clone();
        let ua = m.find("RUA1", &Default::default()).unwrap();
        for k in missing {
            m.positions[ua][k] = nalgebra::Vector3::repeat(f64::NAN);
        }
        let opts = TrialOptions {
            crop,
            ..Default::default()
        };
        analyze_data(&model, &m, &lab.analogs, &opts)
            .unwrap()
            .warnings
            .iter()
            .filter(|w| w.message.contains("marker RUA1 is missing"))
            .map(|w| w.message.clone())
            .collect()
    };
    // 0-based 100..105 is frames 101–105: inside the 1 s margin before frame 151.
    assert_eq!(gaps(100..105, None).len(), 1);
    assert_eq!(gaps(100..105, crop), Vec::<String>::new());
    // Frames 149–154, across the crop's start: named as the file counts them.
    let across = gaps(148..154, crop);
    assert_eq!(across.len(), 1, "{across:#?}");
    assert!(across[0].contains("frames 149–154"), "{}", across[0]);
    // The sensor's bias window (the recording's first second, frames 1–100, outside the
    // analysed 51–350) touches every frame: its warning stays.
    let opts = TrialOptions {
        crop,
        ..Default::default()
    };
    let r = analyze_data(&model, &lab.dynamic_markers, &lab.analogs, &opts).unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|w| w.message.contains("its bias is the mean")),
        "{:#?}",
        r.warnings
    );
}

/// A landmark pair that defines no axis: the error names the static trial.
#[test]
fn a_degenerate_landmark_error_names_its_file() {
    let lab = virtual_lab(&config(), Path::new("<test>")).unwrap();
    let mut s = lab.static_markers.clone();
    s.source = "static-trial.c3d".into();
    let (el, em) = (
        s.find("REL", &Default::default()).unwrap(),
        s.find("REM", &Default::default()).unwrap(),
    );
    s.positions[em] = s.positions[el].clone();
    let e = calibrate_subject(&lab.subject, Path::new("s.toml"), &StaticTrial::data(&s))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("static-trial.c3d: "), "{e}");
}

/// A stature that passes no plausibility check no longer panics the virtual lab.
#[test]
fn a_tiny_stature_is_an_error_not_a_panic() {
    let mut cfg = config();
    cfg.subject.height_m = 1e-9;
    let Err(e) = virtual_lab(&cfg, Path::new("lab.toml")) else {
        panic!("a 1e-9 m stature was accepted");
    };
    assert!(e.to_string().contains("height_m"), "{e}");
}

/// `[labels]` typos are errors that say what was meant; a mapped landmark missing from the
/// static trial is an error, a mapped cluster marker missing from it a warning; one label may
/// not name two markers.
#[test]
fn label_map_mistakes_are_named() {
    let lab = virtual_lab(&config(), Path::new("<test>")).unwrap();
    let calibrate = |pairs: &[(&str, &str)]| {
        let mut s = lab.subject.clone();
        for (k, v) in pairs {
            s.labels.insert(k.to_string(), v.to_string());
        }
        calibrate_subject(
            &s,
            Path::new("s.toml"),
            &StaticTrial::data(&lab.static_markers),
        )
    };
    let e = calibrate(&[("RELBOW", "REL")]).unwrap_err().to_string();
    assert!(
        e.contains("labels.RELBOW") && e.contains("did you mean 'REL'"),
        "{e}"
    );
    let e = calibrate(&[("rua5", "X")]).unwrap_err().to_string();
    assert!(e.contains("did you mean 'RUA5'"), "{e}");
    let e = calibrate(&[("REL", "NOPE")]).unwrap_err().to_string();
    assert!(
        e.contains("labels.REL") && e.contains("'NOPE'") && e.contains("not in"),
        "{e}"
    );
    let e = calibrate(&[("REL", "RUA1"), ("REM", "RUA1")])
        .unwrap_err()
        .to_string();
    assert!(e.contains("also given to"), "{e}");
    // A label that is also another marker's own name: said, not refused (the acromion may be
    // both AC and the shoulder centre).
    let model = calibrate(&[("RGH", "RAC")]).unwrap();
    assert!(
        model
            .warnings
            .iter()
            .any(|w| w.kind == WarningKind::Labels
                && w.message.contains("both RGH (mapped) and RAC"))
    );
    let model = calibrate(&[("RUA9", "NOPE")]).unwrap();
    let w = model
        .warnings
        .iter()
        .find(|w| w.kind == WarningKind::Labels)
        .expect("a warning for the missing cluster marker");
    assert_eq!(w.markers, ["RUA9"]);
    // The other arm's names are known even when only one arm is analysed.
    assert!(calibrate(&[("LUA1", "whatever")]).is_ok());
    // A cluster marker missing from a dynamic trial is named there.
    let mut dynamic = lab.dynamic_markers.clone();
    let i = dynamic.find("RUA2", &Default::default()).unwrap();
    dynamic.labels[i] = "gone".into();
    let model = calibrate(&[]).unwrap();
    let r = analyze_data(&model, &dynamic, &lab.analogs, &TrialOptions::default()).unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|w| w.kind == WarningKind::SegmentMissing && w.markers == ["RUA2"]),
        "{:?}",
        r.warnings
    );
}

/// A gravity the static thorax contradicts (the default −Z in a Y-up lab) is refused, naming
/// the key, the angle and the lab's apparent vertical; `[static] lying` accepts it.
#[test]
fn a_gravity_the_thorax_contradicts_is_refused() {
    let lab = virtual_lab(&config(), Path::new("<test>")).unwrap();
    let mut s = lab.subject.clone();
    s.gravity = [0.0, -9.81, 0.0];
    let e = calibrate_subject(
        &s,
        Path::new("s.toml"),
        &StaticTrial::data(&lab.static_markers),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("s.toml: gravity") && e.contains("90° from") && e.contains("looks like Z"),
        "{e}"
    );
    s.static_pose.lying = true;
    assert!(
        calibrate_subject(
            &s,
            Path::new("s.toml"),
            &StaticTrial::data(&lab.static_markers)
        )
        .is_ok()
    );
}

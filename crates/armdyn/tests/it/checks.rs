//! No silent wrong number: each input that used to give a wrong or missing result with no
//! word (issue "checks that name what is wrong") now gives a clear error or a named warning,
//! with what, where and when. Each case is reproduced on the virtual lab, whose truth is
//! known, so that a warned result can also be checked against it.

use armdyn::analyze::{
    AnalyzeError, StaticTrial, SubjectModel, TrialOptions, TrialResult, analyze_data,
    calibrate_subject, write_outputs,
};
use armdyn::kinematics::markers::MarkerData;
use armdyn::model::Joint;
use armdyn::synth::{SynthConfig, VirtualLab, virtual_lab};
use armdyn::warning::{Warning, WarningKind};
use nalgebra::Vector3;
use std::path::Path;

use crate::common::{analysed_on, analysed_trial, calibrated};

fn config(height_m: f64) -> SynthConfig {
    toml::from_str(&format!(
        r#"
iro_deg = 30
duration_s = 4.0
marker_noise_mm = 0.3
seed = 11
[subject]
id = "S"
mass_kg = 30
height_m = {height_m}
sex = "male"
[shoulder]
fe = {{ kind = "minimum-jerk", from_deg = 0, to_deg = 150, duration_s = 2, start_s = 1, return_s = 3.5 }}
"#
    ))
    .unwrap()
}

fn lab() -> VirtualLab {
    virtual_lab(&config(1.35), Path::new("<test>")).unwrap()
}

fn find<'a>(warnings: &'a [Warning], kind: WarningKind, text: &str) -> &'a Warning {
    warnings
        .iter()
        .find(|w| w.kind == kind && w.message.contains(text))
        .unwrap_or_else(|| panic!("no {kind:?} warning with '{text}' in {warnings:#?}"))
}

/// The largest difference of the shoulder force from the clean trial's, N.
fn shoulder_force_change(a: &TrialResult, b: &TrialResult) -> f64 {
    let (fa, fb) = (
        &a.arms[0].loads.joint(Joint::Shoulder).unwrap().lab.force,
        &b.arms[0].loads.joint(Joint::Shoulder).unwrap().lab.force,
    );
    fa.iter()
        .zip(fb)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max)
}

/// The virtual lab's trial analysed with the ISB shoulder sequence Y-X-Y.
fn with_isb_shoulder() -> (VirtualLab, SubjectModel, TrialResult) {
    let lab = lab();
    let model = calibrated(&lab.subject, &lab.static_markers).unwrap();
    let options = TrialOptions {
        sequences: armdyn::analyze::AngleSequences {
            shoulder: armdyn::rotation::Sequence::YXY,
            ..Default::default()
        },
        ..Default::default()
    };
    let r = analyze_data(&model, &lab.dynamic_markers, &lab.analogs, &options).unwrap();
    (lab, model, r)
}

/// A coordinate of 3e38 mm (3e35 m), a TRC cell of 1e300 and a marker at (0, 0, 0) flagged
/// valid: each is left out, named with its marker and frames, and does not reach the loads
/// (they stay within 1 % of the clean trial's peak: the rigid-body fill of one marker).
#[test]
fn gross_marker_errors_are_left_out_and_named() {
    let lab = lab();
    let clean = analysed_trial(&lab, &lab.dynamic_markers);
    let peak = clean.arms[0]
        .loads
        .joint(Joint::Shoulder)
        .unwrap()
        .lab
        .force
        .iter()
        .fold(0.0f64, |m, f| m.max(f.norm()));
    let i = lab
        .dynamic_markers
        .find("RUA2", &Default::default())
        .unwrap();
    type Case = (
        &'static str,
        Box<dyn Fn(&mut Vec<Vector3<f64>>)>,
        &'static str,
    );
    let cases: Vec<Case> = vec![
        (
            "3e38 mm",
            Box::new(|p| p[200].x = 3e35),
            "beyond 100 m (a reconstruction or export fault) — frame 201 (2.000 s): 3.000e35 m",
        ),
        (
            "1e300",
            Box::new(|p| p[200].y = 1e300),
            "frame 201 (2.000 s): 1.000e300 m",
        ),
        (
            "(0, 0, 0)",
            Box::new(|p| p[200..210].fill(Vector3::zeros())),
            "disagrees with its cluster",
        ),
    ];
    for (what, defect, text) in cases {
        let mut d = lab.dynamic_markers.clone();
        defect(&mut d.positions[i]);
        let r = analysed_trial(&lab, &d);
        let w = find(&r.warnings, WarningKind::MarkerOutlier, text);
        assert_eq!(w.markers, ["RUA2"], "{what}: {w}");
        assert_eq!(w.frames.unwrap().first, 201, "{what}: {w}");
        // Only the defect's marker is named (an overflow once named its neighbour too).
        assert!(
            r.warnings
                .iter()
                .filter(|w| w.kind == WarningKind::MarkerOutlier)
                .all(|w| w.markers == ["RUA2"]),
            "{what}: {:#?}",
            r.warnings
        );
        let change = shoulder_force_change(&r, &clean);
        eprintln!(
            "{what}: {w}\n  shoulder force changed by at most {change:.4} N (peak {peak:.1} N)"
        );
        assert!(change < 0.01 * peak, "{what}: {change} N");
    }
}

/// Another subject's static trial (a taller one, same marker set): the clusters do not fit
/// the trial's markers, and the tracking residual names the segments and the frames.
#[test]
fn another_subjects_static_trial_is_warned() {
    let lab = lab();
    let other = virtual_lab(&config(1.75), Path::new("<other>")).unwrap();
    let r = analysed_on(
        &lab,
        &lab.subject,
        &other.static_markers,
        &lab.dynamic_markers,
        &TrialOptions::default(),
    );
    let w = find(&r.warnings, WarningKind::TrackingResidual, "r thorax");
    let span = w.frames.unwrap();
    assert_eq!((span.first, span.last), (1, 401), "{w}");
    assert!(w.message.contains("max_residual_mm = 10 mm"), "{w}");
    find(&r.warnings, WarningKind::TrackingResidual, "r forearm");
}

/// A cluster that stops being rigid (its markers spread to twice their distances from their
/// centre for 0.5 s). With the outlier check (the default) its markers are left out one by
/// one and the frames are untracked; without it (`marker_outlier_mm = 0`) those frames fit no
/// rigid body (residual above `reject_residual_mm` = 25 mm): either way they are left without
/// a pose and named.
#[test]
fn frames_no_rigid_body_fits_are_left_empty_and_named() {
    let mut lab = lab();
    lab.subject.processing.marker_outlier_mm = 0.0;
    let mut d = lab.dynamic_markers.clone();
    let idx: Vec<usize> = ["RFA1", "RFA2", "RFA3"]
        .iter()
        .map(|n| d.find(n, &Default::default()).unwrap())
        .collect();
    for k in 150..200 {
        let c: Vector3<f64> = idx.iter().map(|&i| d.positions[i][k]).sum::<Vector3<f64>>() / 3.0;
        for &i in &idx {
            let p = d.positions[i][k];
            d.positions[i][k] = c + (p - c) * 2.0;
        }
    }
    let r = analysed_trial(&lab, &d);
    let w = find(
        &r.warnings,
        WarningKind::TrackingResidual,
        "no rigid body fits",
    );
    let span = w.frames.unwrap();
    assert!(span.first >= 140 && span.last <= 210, "{w}");
    let e = &r.arms[0].elbow.angles;
    assert!(e[175][0].is_nan() && e[100][0].is_finite());
}

/// Metres read as millimetres (a static trial 1000× too small): every segment is 1000× shorter
/// than the stature predicts, which is refused, naming the unit keys.
#[test]
fn a_wrong_marker_unit_is_refused() {
    let lab = lab();
    let mut small = lab.static_markers.clone();
    for p in small.positions.iter_mut().flatten() {
        *p /= 1000.0;
    }
    let e = calibrated(&lab.subject, &small).unwrap_err().to_string();
    assert!(
        e.contains("upper arm") && e.contains("point_units") && e.contains("1000."),
        "{e}"
    );
}

/// Landmark pairs that define an axis poorly: the styloids placed along the forearm (as in
/// the wheelchair trial, 10.6° off its long axis) and the metacarpal heads 8 mm apart.
#[test]
fn ill_conditioned_landmark_pairs_are_warned() {
    let lab = lab();
    let mut s = lab.static_markers.clone();
    let at = |s: &MarkerData, n: &str| s.find(n, &Default::default()).unwrap();
    let (rs, us, el, em) = (at(&s, "RRS"), at(&s, "RUS"), at(&s, "REL"), at(&s, "REM"));
    let (mh2, mh5) = (at(&s, "RMH2"), at(&s, "RMH5"));
    for k in 0..s.frame_count() {
        let wjc = (s.positions[rs][k] + s.positions[us][k]) / 2.0;
        let ejc = (s.positions[el][k] + s.positions[em][k]) / 2.0;
        let along = (ejc - wjc).normalize();
        // RS 25 mm towards the elbow and 5 mm aside, US 25 mm towards the hand: ~5.7° off.
        let across = (s.positions[rs][k] - s.positions[us][k]).normalize();
        s.positions[rs][k] = wjc + along * 0.025 + across * 0.0025;
        s.positions[us][k] = wjc - along * 0.025 - across * 0.0025;
        let mid = (s.positions[mh2][k] + s.positions[mh5][k]) / 2.0;
        let d = (s.positions[mh2][k] - s.positions[mh5][k]).normalize();
        s.positions[mh2][k] = mid + d * 0.004;
        s.positions[mh5][k] = mid - d * 0.004;
    }
    let model = calibrated(&lab.subject, &s).unwrap();
    let w = find(&model.warnings, WarningKind::IllConditionedAxis, "RRS–RUS");
    assert!(w.message.contains("from the forearm long axis"), "{w}");
    assert_eq!(w.segment.as_deref(), Some("forearm"));
    let angle: f64 = w.message.split("lies ").nth(1).unwrap()[..3]
        .trim_end_matches('°')
        .parse()
        .unwrap();
    assert!((angle - 5.7).abs() < 0.2, "{w}");
    let w = find(
        &model.warnings,
        WarningKind::IllConditionedAxis,
        "RMH2–RMH5",
    );
    assert!(w.message.contains("8.0 mm long"), "{w}");
    // The unmodified static trial gives no such warning.
    let clean = calibrated(&lab.subject, &lab.static_markers).unwrap();
    assert!(
        !clean
            .warnings
            .iter()
            .any(|w| w.kind == WarningKind::IllConditionedAxis),
        "{:#?}",
        clean.warnings
    );
}

/// The ISB shoulder Y-X-Y through the arm hanging at rest (elevation near 0°): no turns are
/// added to e1 and e3 (they stay within ±180°), and the lock warning covers those frames.
#[test]
fn yxy_near_gimbal_lock_is_flagged_and_not_unwrapped() {
    let (_, _, r) = with_isb_shoulder();
    let a = r.arms[0].shoulder.as_ref().unwrap();
    let flagged = a.gimbal_lock.iter().filter(|&&g| g).count();
    assert!(flagged > 50, "{flagged} frames near the lock");
    for (k, v) in a.angles.iter().enumerate() {
        assert!(
            v[0].abs() <= std::f64::consts::PI + 1e-9 && v[2].abs() <= std::f64::consts::PI + 1e-9,
            "frame {k}: {v:?}"
        );
    }
    let w = find(&r.warnings, WarningKind::GimbalLock, "r shoulder");
    assert!(
        w.message.contains("Y-X-Y") && w.message.contains("within 10°"),
        "{w}"
    );
}

/// A hand calibrated in the static trial whose markers are all missing from the trial keeps
/// its wrist columns, empty; in the JSON those columns have no peak (null, not 0).
#[test]
fn a_segment_absent_from_a_trial_keeps_empty_columns_and_null_peaks() {
    let lab = lab();
    let mut d = lab.dynamic_markers.clone();
    for n in ["RHA1", "RHA2", "RHA3"] {
        let i = d.find(n, &Default::default()).unwrap();
        d.labels.remove(i);
        d.positions.remove(i);
    }
    let model = calibrated(&lab.subject, &lab.static_markers).unwrap();
    let r = analyze_data(&model, &d, &lab.analogs, &TrialOptions::default()).unwrap();
    find(&r.warnings, WarningKind::SegmentMissing, "r hand");
    let dir = tempfile::tempdir().unwrap();
    let summary = write_outputs(&model, &r, dir.path()).unwrap();
    let col = summary
        .columns
        .iter()
        .find(|c| c.column == "r_wrist_angle_fe_deg")
        .expect("the wrist columns are kept");
    assert_eq!(col.valid_frames, 0);
    assert_eq!(col.peak_abs, None);
    let v = armdyn_testkit::read_json(dir.path().join(format!("{}.json", r.name)));
    let c = v["columns"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["column"] == "r_wrist_angle_fe_deg")
        .unwrap();
    assert!(c["peak_abs"].is_null() && c["min"].is_null(), "{c}");
}

/// Sensor samples that are NaN or infinite blank the loads of those frames: the frames are
/// named as missing results, with the side.
#[test]
fn loads_missing_in_tracked_frames_are_named() {
    let lab = lab();
    let mut analogs = lab.analogs.clone();
    let per_frame = analogs.samples / lab.dynamic_markers.frame_count();
    for c in 0..analogs.labels.len() {
        let start = c * analogs.samples + 100 * per_frame;
        analogs.data[start..start + 10 * per_frame].fill(f64::INFINITY);
    }
    let model = calibrated(&lab.subject, &lab.static_markers).unwrap();
    let r = analyze_data(
        &model,
        &lab.dynamic_markers,
        &analogs,
        &TrialOptions::default(),
    )
    .unwrap();
    let w = find(&r.warnings, WarningKind::MissingResult, "loads are missing");
    let span = w.frames.unwrap();
    assert!(span.first <= 101 && span.last >= 110, "{w}");
    assert!(w.message.contains("a sensor sample missing"), "{w}");
}

/// Without a sensor, loads missing where the arm is tracked are not blamed on "a sensor
/// sample": with the hand's markers gone for 20 frames (beyond the gap filling) the message
/// names the hand not posed there.
#[test]
fn loads_missing_without_a_sensor_name_the_real_cause() {
    let mut lab = lab();
    lab.subject.sensor = None;
    let mut d = lab.dynamic_markers.clone();
    for n in ["RHA1", "RHA2", "RHA3"] {
        let i = d.find(n, &Default::default()).unwrap();
        d.positions[i][100..120].fill(Vector3::repeat(f64::NAN));
    }
    let r = analysed_trial(&lab, &d);
    let w = find(&r.warnings, WarningKind::MissingResult, "loads are missing");
    assert!(
        w.message.contains("the hand is not posed there") && !w.message.contains("sensor sample"),
        "{w}"
    );
    let span = w.frames.unwrap();
    assert!(span.first <= 101 && span.last >= 120, "{w}");
}

/// Trials of 1–4 frames used to give empty loads with exit 0: refused, with the count.
#[test]
fn a_trial_too_short_for_loads_is_refused() {
    let lab = lab();
    let model = calibrated(&lab.subject, &lab.static_markers).unwrap();
    let mut d = lab.dynamic_markers.clone();
    d.crop(0..4);
    let e = analyze_data(&model, &d, &lab.analogs, &TrialOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("4 frames") && e.contains("at least 10"), "{e}");
}

/// A hand cluster whose landmarks (MH2, MH5) are missing from the static trial is named as
/// unused, with its markers.
#[test]
fn an_unusable_cluster_is_named() {
    let lab = lab();
    let mut s = lab.static_markers.clone();
    for n in ["RMH2", "RMH5"] {
        let i = s.find(n, &Default::default()).unwrap();
        s.positions[i].fill(Vector3::repeat(f64::NAN));
    }
    let model = calibrated(&lab.subject, &s).unwrap();
    let w = find(&model.warnings, WarningKind::UnusedInput, "r hand");
    assert_eq!(w.markers, ["RHA1", "RHA2", "RHA3"], "{w}");
    assert!(w.message.contains("MH2 and MH5"), "{w}");
}

/// Implausible subject-file values: each refused, naming its key.
#[test]
fn implausible_subject_values_are_refused() {
    let base = r#"
id = "S"
mass_kg = 30
height_m = 1.35
sex = "male"
"#;
    let cases = [
        (
            "mass_kg = 30",
            "mass_kg = 2000",
            "mass_kg",
            "not a human body mass",
        ),
        (
            "mass_kg = 30",
            "mass_kg = 1e308",
            "mass_kg",
            "not a human body mass",
        ),
        (
            "sex = \"male\"",
            "sex = \"male\"\nsides = [\"r\", \"r\"]",
            "sides",
            "given twice",
        ),
        (
            "sex = \"male\"",
            "sex = \"male\"\n[processing]\nlowpass_hz = 1e-9",
            "processing.lowpass_hz",
            "filter out the movement",
        ),
        (
            "sex = \"male\"",
            "sex = \"male\"\n[segments.r_hand]\nmass_kg = 0.2\ncom_m = [0, -40, 0]\ninertia_kgm2 = [[1e-4, 0, 0], [0, 1e-4, 0], [0, 0, 1e-4]]",
            "segments.r_hand.com_m",
            "mm given?",
        ),
        (
            "sex = \"male\"",
            "sex = \"male\"\n[segments.r_hand]\nmass_kg = 31\ncom_m = [0, -0.04, 0]\ninertia_kgm2 = [[1e-4, 0, 0], [0, 1e-4, 0], [0, 0, 1e-4]]",
            "segments.r_hand.mass_kg",
            "not less than the body mass",
        ),
    ];
    for (from, to, key, text) in cases {
        let s: armdyn::subject::SubjectFile = toml::from_str(&base.replace(from, to)).unwrap();
        let e = s.validate(Path::new("subject.toml")).unwrap_err();
        assert_eq!(e.key, key, "{to}: {e}");
        assert!(e.to_string().contains(text), "{to}: {e}");
    }
}

/// The JSON summary's methods block records how the numbers were made: the version, the
/// segment parameters actually used, the lengths and joint centres (checked against the
/// model), the filter, and what each angle column means (`e1 e2 e3` of the ISB Y-X-Y).
#[test]
fn the_json_records_how_the_numbers_were_made() {
    let (_, model, r) = with_isb_shoulder();
    let dir = tempfile::tempdir().unwrap();
    write_outputs(&model, &r, dir.path()).unwrap();
    let v = armdyn_testkit::read_json(dir.path().join(format!("{}.json", r.name)));
    let m = &v["methods"];
    assert_eq!(m["armdyn_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(m["bsp_table"], "de-leva");
    let arm = &m["arms"][0];
    let forearm = &arm["segments"][1];
    assert_eq!(forearm["segment"], "forearm");
    assert_eq!(
        forearm["mass_kg"].as_f64().unwrap(),
        model.parameters[0].forearm.mass_kg
    );
    assert_eq!(
        arm["upper_arm_length_m"].as_f64().unwrap(),
        model.lengths[0].upper_arm_m
    );
    // GH in the static pose, and the upper arm's length between GH and EJC.
    let p = |n: &str| {
        let a = arm["joint_centres_m"][n].as_array().unwrap();
        Vector3::new(
            a[0].as_f64().unwrap(),
            a[1].as_f64().unwrap(),
            a[2].as_f64().unwrap(),
        )
    };
    assert!(((p("GH") - p("EJC")).norm() - model.lengths[0].upper_arm_m).abs() < 1e-12);
    assert_eq!(m["filter"]["cutoff_hz"].as_f64().unwrap(), 6.0);
    assert_eq!(m["filter"]["order"], 2);
    let shoulder = m["angles"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["joint"] == "shoulder")
        .unwrap();
    assert_eq!(shoulder["sequence"], "Y-X-Y");
    assert!(
        shoulder["components"]["e1"]
            .as_str()
            .unwrap()
            .contains("plane of elevation"),
        "{shoulder}"
    );
    assert!(
        m["angles"][2]["components"]["aa"]
            .as_str()
            .unwrap()
            .contains("+ adduction"),
        "{}",
        m["angles"]
    );
    assert_eq!(m["load_axes"], "distal");
    assert_eq!(m["gravity_m_s2"][2].as_f64().unwrap(), -9.81);
    assert_eq!(
        arm["markers"]["forearm"],
        serde_json::json!(["RRS", "RUS", "RFA1", "RFA2", "RFA3"])
    );
}

/// A static trial in which a landmark's label names two markers: which one calibrates is a
/// guess, so it is refused, naming the marker and both places.
#[test]
fn a_duplicate_label_in_the_static_trial_is_refused() {
    let lab = lab();
    let mut s = lab.static_markers.clone();
    let i = s.find("REL", &Default::default()).unwrap();
    s.labels.push("REL".into());
    let copy = s.positions[i].clone();
    s.positions.push(copy);
    let e = calibrated(&lab.subject, &s).unwrap_err();
    assert!(
        matches!(
            &e,
            AnalyzeError::Markers(armdyn::kinematics::markers::MarkerError::AmbiguousLabel { indices, .. })
                if indices == &[i, s.labels.len() - 1]
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("REL is ambiguous"), "{e}");
}

/// The sensor's bias taken while the hand moves (a bias window of 2 s over a movement that
/// starts at 1 s) is named, with the frames; the default 1 s rest before it is not.
#[test]
fn a_bias_window_during_movement_is_warned() {
    let mut lab = lab();
    let quiet = analysed_trial(&lab, &lab.dynamic_markers);
    assert!(
        !quiet
            .warnings
            .iter()
            .any(|w| w.kind == WarningKind::Sensor && w.message.contains("bias")),
        "{:#?}",
        quiet.warnings
    );
    lab.subject.sensor.as_mut().unwrap().bias_seconds = 2.0;
    let r = analysed_trial(&lab, &lab.dynamic_markers);
    let w = find(&r.warnings, WarningKind::Sensor, "bias_seconds");
    assert!(
        w.message.contains("r sensor") && w.message.contains("hand moves"),
        "{w}"
    );
    assert_eq!(w.frames.unwrap().last, 200, "{w}");
}

/// Without a thorax, a C3D's own word on the lab's vertical (`POINT:Y_SCREEN`) checks the
/// gravity: `+Y` against the default −Z gravity is refused, naming the key and the parameter;
/// `+Z` agrees.
#[test]
fn without_a_thorax_the_c3d_vertical_checks_gravity() {
    use armdyn::kinematics::markers::screen_axis;
    assert_eq!(screen_axis("+Y"), Some(Vector3::y()));
    assert_eq!(screen_axis(" -z"), Some(-Vector3::z()));
    assert_eq!(screen_axis("W"), None);
    let lab = lab();
    let mut s = lab.static_markers.clone();
    for n in ["IJ", "PX", "C7", "T8"] {
        let i = s.find(n, &Default::default()).unwrap();
        s.positions[i].fill(Vector3::repeat(f64::NAN));
    }
    s.vertical_hint = screen_axis("+Y");
    let e = calibrated(&lab.subject, &s).unwrap_err().to_string();
    assert!(
        e.contains("subject.toml: gravity") && e.contains("+Y") && e.contains("POINT:Y_SCREEN"),
        "{e}"
    );
    s.vertical_hint = screen_axis("+Z");
    let m = calibrated(&lab.subject, &s).unwrap();
    assert!(
        !m.warnings
            .iter()
            .any(|w| w.message.contains("cannot be checked")),
        "{:#?}",
        m.warnings
    );
}

#[test]
fn a_subject_without_a_sensor_is_warned_that_the_hands_carry_nothing() {
    // A forgotten [sensor] would give loads short of the hand's force, silently.
    let mut lab = lab();
    let with = calibrated(&lab.subject, &lab.static_markers).unwrap();
    assert!(
        !with.warnings.iter().any(|w| w.kind == WarningKind::Sensor),
        "{:?}",
        with.warnings
    );
    lab.subject.sensor = None;
    let without = calibrated(&lab.subject, &lab.static_markers).unwrap();
    let w = find(&without.warnings, WarningKind::Sensor, "no [sensor]");
    assert!(w.message.contains("gravity"), "{w}");
}

/// Gravity's size is checked before its direction, on every path: −98.1 m/s² (a unit slip,
/// shoulder moments 10× too large) and −1e300 are refused, naming the key and the size (not
/// the direction, which −1e300 has right); Mars's −3.71 with `gravity_not_earth = true` is
/// accepted, named in a warning, and its loads are those under Mars's gravity.
#[test]
fn gravity_of_the_wrong_size_is_refused_unless_said_deliberate() {
    let mut lab = lab();
    for (g, size) in [
        (-98.1, "98.1 m/s²"),
        (-0.981, "0.981 m/s²"),
        (-1e300, "1.000e300 m/s²"),
    ] {
        lab.subject.gravity = [0.0, 0.0, g];
        let e = lab
            .subject
            .validate(Path::new("subject.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("subject.toml: gravity")
                && e.contains(&format!("has a size of {size}, not Earth's (9.5–10 m/s²)"))
                && e.contains("gravity_not_earth = true")
                && !e.contains('°'),
            "{e}"
        );
        // The library path, without validate, says the same first.
        let e = calibrated(&lab.subject, &lab.static_markers)
            .unwrap_err()
            .to_string();
        assert!(e.contains(&format!("has a size of {size}")), "{e}");
    }
    lab.subject.gravity = [0.0, 0.0, -9.81];
    lab.subject.validate(Path::new("subject.toml")).unwrap();
    let earth = analysed_trial(&lab, &lab.dynamic_markers);
    lab.subject.gravity = [0.0, 0.0, -3.71];
    lab.subject.gravity_not_earth = true;
    lab.subject.validate(Path::new("subject.toml")).unwrap();
    let m = calibrated(&lab.subject, &lab.static_markers).unwrap();
    let w = find(&m.warnings, WarningKind::Calibration, "gravity_not_earth");
    assert!(w.message.contains("size 3.71 m/s²"), "{w}");
    let mars = analysed_trial(&lab, &lab.dynamic_markers);
    lab.subject.gravity = [0.0, 0.0, 0.0];
    let none = analysed_trial(&lab, &lab.dynamic_markers);
    // The loads are linear in gravity: Mars's are zero gravity's plus 3.71/9.81 of what
    // Earth's gravity adds.
    let at = |r: &TrialResult, k: usize| r.arms[0].loads.shoulder.lab.moment[k];
    let mut worst = 0.0f64;
    for k in 0..earth.arms[0].loads.shoulder.lab.moment.len() {
        let want = at(&none, k) + 3.71 / 9.81 * (at(&earth, k) - at(&none, k));
        if want.iter().all(|v| v.is_finite()) {
            worst = worst.max((at(&mars, k) - want).norm());
        }
    }
    assert!(worst < 1e-9, "{worst}");
    // Gravity's share is not nothing (the arm raised 150°).
    let weight = (0..earth.arms[0].loads.shoulder.lab.moment.len())
        .map(|k| (at(&earth, k) - at(&none, k)).norm())
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    assert!(weight > 1.0, "{weight}");
}

/// A sensor channel named twice (`channels = ["Fx", "Fx", …]`, the wrist force 10 N off) is
/// refused by the subject file, naming the key, the channel and the components; six distinct
/// channels pass.
#[test]
fn a_sensor_channel_named_twice_is_refused() {
    let mut lab = lab();
    lab.subject.validate(Path::new("subject.toml")).unwrap();
    lab.subject.sensor.as_mut().unwrap().channels =
        ["Fx", "Fx", "Fx", "Fx", "Fx", "Fx"].map(String::from);
    let e = lab
        .subject
        .validate(Path::new("subject.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("subject.toml: sensor.channels")
            && e.contains("'Fx' is given twice (for Fx and Fy)"),
        "{e}"
    );
}

/// The virtual lab's static trial reflected through the thorax's sagittal plane: the right
/// arm's markers are then on the subject's left (a right/left exchange of the labels); the
/// calibration refuses it, naming the shoulder and the distance. The trial as it is
/// calibrates.
#[test]
fn a_right_arm_on_the_left_of_the_thorax_is_refused() {
    let lab = lab();
    let m = calibrated(&lab.subject, &lab.static_markers).unwrap();
    let t = m.calibrations[0].thorax.as_ref().unwrap();
    let (o, z) = (
        t.static_frame.origin,
        t.static_frame.rotation.column(2).into_owned(),
    );
    let mut s = lab.static_markers.clone();
    for p in s.positions.iter_mut().flatten() {
        *p -= 2.0 * (*p - o).dot(&z) * z;
    }
    let e = calibrated(&lab.subject, &s).unwrap_err().to_string();
    assert!(
        e.contains("subject.toml: labels")
            && e.contains("the r shoulder centre (GH) lies on the subject's left")
            && e.contains("exchanged"),
        "{e}"
    );
}

/// Issue 23: a cluster marker must lie on the segment it is mapped to. Exchanged between the
/// upper arm and the forearm (RUA4 ↔ RFA1 in `[labels]`), each lies on the other's segment:
/// refused, naming the marker, both segments and the distances. The lab's own map passes
/// with no `off-segment` warning (its markers lie 0.13–0.19 of the length from the axis).
#[test]
fn a_cluster_marker_on_another_segment_is_refused() {
    let lab = lab();
    let clean = calibrated(&lab.subject, &lab.static_markers).unwrap();
    assert!(
        !clean
            .warnings
            .iter()
            .any(|w| matches!(w.kind, WarningKind::OffSegment | WarningKind::FrozenMarker)),
        "{:#?}",
        clean.warnings
    );
    let mut swapped = lab.subject.clone();
    swapped.labels.insert("RUA4".into(), "RFA1".into());
    swapped.labels.insert("RFA1".into(), "RUA4".into());
    let e = calibrate_subject(
        &swapped,
        Path::new("subject.toml"),
        &StaticTrial::data(&lab.static_markers),
    )
    .map(|_| ())
    .unwrap_err();
    let AnalyzeError::Config(c) = &e else {
        panic!("{e}")
    };
    assert_eq!(c.key, "labels.RUA4", "{e}");
    for part in [
        "RUA4 ('RFA1') is mapped to the r upper arm but lies on the r forearm",
        "mm from the r upper arm's axis",
        "mm from the r forearm's axis",
        "map it to the r forearm",
    ] {
        assert!(c.message.contains(part), "{part}: {e}");
    }
}

/// A cluster marker that lies on no segment (moved 0.5 m off along each axis in the static
/// trial) is named in an `off-segment` warning with its segment and distance, not refused.
#[test]
fn a_cluster_marker_on_no_segment_is_warned() {
    let lab = lab();
    let mut st = lab.static_markers.clone();
    let i = st.labels.iter().position(|l| l == "RUA1").unwrap();
    for p in &mut st.positions[i] {
        *p += Vector3::new(0.5, 0.5, 0.5);
    }
    let m = calibrated(&lab.subject, &st).unwrap();
    let w = find(&m.warnings, WarningKind::OffSegment, "RUA1");
    assert!(
        w.message
            .contains("RUA1 lies off the r upper arm, and on no other segment")
            && w.segment.as_deref() == Some("upper arm")
            && w.markers == vec!["RUA1".to_string()],
        "{w:#?}"
    );
}

/// Issue 23: a static marker that does not move while the others do (T8 held at its first
/// position), or that sits at the lab's origin (an extra label at (1, 2, 3) mm), is named in a
/// `frozen-marker` warning and left out of the gravity check: the thorax that rests on T8 is
/// no evidence, and the markers' heights are checked without them. A marker seen in one frame
/// is not called still.
#[test]
fn a_frozen_static_marker_is_named() {
    let lab = lab();
    let mut st = lab.static_markers.clone();
    let t8 = st.labels.iter().position(|l| l == "T8").unwrap();
    let first = st.positions[t8][0];
    st.positions[t8].iter_mut().for_each(|p| *p = first);
    st.labels.push("placeholder".into());
    let n = st.positions[0].len();
    st.positions
        .push(vec![Vector3::new(0.001, 0.002, 0.003); n]);
    // Its valid neighbour: a marker seen in one frame only, away from the origin, is not
    // called still.
    st.labels.push("glimpse".into());
    let mut once = vec![Vector3::from_element(f64::NAN); n];
    once[0] = Vector3::new(0.3, 0.3, 1.0);
    st.positions.push(once);
    let m = calibrated(&lab.subject, &st).unwrap();
    assert!(
        !m.warnings.iter().any(|w| w.message.contains("glimpse")),
        "{:#?}",
        m.warnings
    );
    let w = find(&m.warnings, WarningKind::FrozenMarker, "T8");
    assert!(
        w.message.contains("T8 does not move (0.000 mm RMS")
            && w.message.contains("left out of the gravity check")
            && w.markers == vec!["T8".to_string()],
        "{w:#?}"
    );
    find(
        &m.warnings,
        WarningKind::FrozenMarker,
        "markers 'placeholder' (does not move (0.000 mm RMS over the static trial, while its markers move",
    );
    let g = find(
        &m.warnings,
        WarningKind::Calibration,
        "the static thorax rests on the frozen T8 (left out): gravity = [0.0, 0.0, -9.81] cannot be checked",
    );
    assert!(
        g.message.contains("left out, frozen: 'T8', 'placeholder'"),
        "{g:#?}"
    );
    // Refused when the heights contradict gravity, with the thorax left out.
    let mut up = lab.subject.clone();
    up.gravity = [0.0, 0.0, 9.81];
    let e = calibrate_subject(&up, Path::new("subject.toml"), &StaticTrial::data(&st))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("below the lab's floor")
            && e.contains("the static thorax rests on the frozen T8"),
        "{e}"
    );
}

/// A static trial that moves is refused, and the error's location names the window's frames
/// (as the file counts them, with their times) and the marker that moves most: the command
/// line and Python show the same error (`armdyn::Error`).
#[test]
fn a_moving_static_trial_is_refused_with_its_frames_and_marker() {
    let cfg: SynthConfig = toml::from_str("duration_s = 2.0").unwrap();
    let lab = virtual_lab(&cfg, Path::new("<test>")).unwrap();
    // The elbow's lateral epicondyle slides 30 mm to and fro through the static trial.
    let mut stat = lab.static_markers.clone();
    let i = stat.labels.iter().position(|l| l == "REL").unwrap();
    let n = stat.positions[i].len();
    for (k, p) in stat.positions[i].iter_mut().enumerate() {
        p.x += 0.015 * (std::f64::consts::TAU * 3.0 * k as f64 / n as f64).sin();
    }
    let e = match calibrated(&lab.subject, &stat) {
        Err(e) => armdyn::Error::from(e),
        Ok(_) => panic!("the movement trial as static was accepted"),
    };
    let text = e.to_string();
    assert!(text.contains("the static trial is not still"), "{text}");
    let l = e.location();
    let (frames, marker) = (l.frames.expect("frames"), l.marker.clone().expect("marker"));
    assert_eq!(l.key.as_deref(), Some("static"));
    assert!(frames.last > frames.first, "{frames:?}");
    // The message and the location say the same.
    assert!(text.contains(&frames.to_string()), "{text} / {frames}");
    assert!(text.contains(&format!("marker {marker} moves")), "{text}");
    assert_eq!(marker, "REL");
}

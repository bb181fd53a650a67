//! Plug-in Gait upper body on the kineticstoolkit tennis serve (`shared/data`), against
//! pyCGM2 4.2's CGM1 run on the same file with the same measurements
//! (crates/armdyn/dev/pycgm2_pig/: its dev script, README and outputs).

use armdyn::analyze::plug_in_gait::read_trial;
use armdyn::analyze::poses::pose_subject;
use armdyn::analyze::{TrialOptions, analyze_trial};
use armdyn::kinematics::SegmentKind;
use armdyn::model::Side;
use armdyn::subject::SubjectFile;
use armdyn::warning::WarningKind;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

const SUBJECT: &str = r#"
id = "Derrick"
mass_kg = 75.0
height_m = 1.80
sex = "male"
sides = ["r", "l"]
preset = "plug-in-gait-upper"

[plug_in_gait]
marker_diameter_mm = 14.0
r_shoulder_offset_mm = 50.0
r_elbow_width_mm = 75.0
r_wrist_width_mm = 55.0
r_hand_thickness_mm = 30.0
l_shoulder_offset_mm = 50.0
l_elbow_width_mm = 75.0
l_wrist_width_mm = 55.0
l_hand_thickness_mm = 30.0
"#;

fn serve(name: &str) -> PathBuf {
    armdyn_testkit::shared_required()
        .join("data/kineticstoolkit")
        .join(name)
}

fn reference(name: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    armdyn_testkit::read_csv(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("dev/pycgm2_pig")
            .join(name),
    )
}

fn subject(extra: &str) -> SubjectFile {
    SubjectFile::from_toml(&format!("{SUBJECT}{extra}"), Path::new("derrick.toml")).unwrap()
}

fn point(h: &[String], rows: &[Vec<f64>], name: &str, k: usize) -> Vector3<f64> {
    let c = |a: &str| armdyn_testkit::column(h, rows, &format!("{name}_{a}"))[k];
    Vector3::new(c("x"), c("y"), c("z"))
}

/// Column `axis` (X, Y, Z) of pyCGM2's frame of `seg` at frame k.
fn axis(h: &[String], rows: &[Vec<f64>], seg: &str, axis: &str, k: usize) -> Vector3<f64> {
    let c = |a: &str| armdyn_testkit::column(h, rows, &format!("{seg}_{axis}{a}"))[k];
    Vector3::new(c("x"), c("y"), c("z"))
}

/// Every joint centre and every segment axis of every frame, before any filtering, equals
/// pyCGM2's to about its CSV's 6-decimal rounding (5e-7): the joint centres within 2e-6 m
/// (measured 6.2e-7), the axes within 4e-6 but in four glitching hand frames (unit vectors;
/// pyCGM2's written frames are orthonormal to 1.6e-6).
#[test]
fn joint_centres_and_frames_equal_pycgm2s() {
    // Unfiltered: pyCGM2 does not filter (otherwise the markers are low-passed before the
    // construction, as in Vicon's pipeline).
    let s = subject("[processing]\nlowpass_hz = 0.0\n");
    let (markers, _, poses) = read_trial(
        &s,
        Path::new("derrick.toml"),
        &serve("kinematics_tennis_serve.c3d"),
    )
    .unwrap();
    let n = markers.frame_count();
    assert_eq!(n, 1092);
    let (ph, pr) = reference("serve_points.csv");
    let (fh, fr) = reference("serve_frames.csv");
    assert_eq!(pr.len(), n);
    let (mut centre, mut axes) = (0.0f64, 0.0f64);
    let mut worst = Vec::new();
    for side in [Side::Right, Side::Left] {
        let p = if side == Side::Right { "R" } else { "L" };
        let sig = |k| poses.signal(side, k).unwrap();
        let thorax = sig(SegmentKind::Thorax);
        let (ua, fa, ha) = (
            sig(SegmentKind::UpperArm),
            sig(SegmentKind::Forearm),
            sig(SegmentKind::Hand),
        );
        for k in 0..n {
            for (ours, theirs) in [
                (thorax.origin[k], point(&ph, &pr, "OT", k)),
                (ua.origin[k], point(&ph, &pr, &format!("{p}SJC"), k)),
                (fa.origin[k], point(&ph, &pr, &format!("{p}EJC"), k)),
                (ha.origin[k], point(&ph, &pr, &format!("{p}WJC"), k)),
                (
                    ha.distal.as_ref().unwrap()[k],
                    point(&ph, &pr, &format!("{p}HO"), k),
                ),
            ] {
                centre = centre.max((ours - theirs).amax());
            }
            // pyCGM2's arm frames: X posterior, Y right, Z proximal; its thorax: X anterior,
            // Y right, Z down (its README).
            let arm = |seg: &str, s: &armdyn::analyze::poses::Signal| {
                let a = |x| axis(&fh, &fr, &format!("{p}{seg}"), x, k);
                [
                    (s.anterior[k] + a("X")).amax(),
                    (s.proximal[k] - a("Z")).amax(),
                    (s.right[k] - a("Y")).amax(),
                ]
            };
            let t = |x| axis(&fh, &fr, "Thorax", x, k);
            for (name, d) in ["ua", "fa", "ha", "th"].into_iter().zip([
                arm("UpperArm", ua),
                arm("ForeArm", fa),
                arm("Hand", ha),
                [
                    (thorax.anterior[k] - t("X")).amax(),
                    (thorax.proximal[k] + t("Z")).amax(),
                    (thorax.right[k] - t("Y")).amax(),
                ],
            ]) {
                let m = d.into_iter().fold(0.0, f64::max);
                if m > 4e-6 {
                    worst.push(format!("{p} {name} frame {}", k + 1));
                }
                axes = axes.max(m);
            }
        }
    }
    eprintln!(
        "largest difference from pyCGM2: joint centres {centre:.2e} m, axes {axes:.2e} (above 4e-6: {worst:?})"
    );
    assert!(centre < 2e-6, "{centre}");
    // Four hand frames (the serves' marker glitches, LWRA on LWRB at frame 401) reach
    // 9.6e-6 (0.0006°); every other frame and segment stays below 4e-6.
    assert!(axes < 1.2e-5, "{axes}");
    assert!(
        worst.len() <= 4 && worst.iter().all(|w| w.contains("ha")),
        "{worst:?}"
    );
}

/// RMS of the finite differences of two series.
fn rms(a: &[f64], b: &[f64]) -> (f64, usize) {
    let d: Vec<f64> = a
        .iter()
        .zip(b)
        .map(|(x, y)| x - y)
        .filter(|d| d.is_finite())
        .collect();
    (
        (d.iter().map(|d| d * d).sum::<f64>() / d.len() as f64).sqrt(),
        d.len(),
    )
}

/// The whole analysis: unfiltered, the elbow flexion is pyCGM2's `ElbowAngles_X` (the
/// angle between SJC–EJC and EJC–WJC) to its rounding; with the default 6 Hz filter it
/// differs by the filter alone. Angles stay in physiological
/// ranges; the data's marker spikes in the serves' fast phases are named.
#[test]
fn the_serve_analysed_as_a_user_would() {
    let (ah, ar) = reference("serve_angles.csv");
    let trial = serve("kinematics_tennis_serve.c3d");
    let opts = TrialOptions::default();
    // Measured: unfiltered 1.5e-5° (R) and 1.2e-5° (L) RMS, pyCGM2's rounding; with the
    // markers low-passed at 6 Hz before the construction 1.03° (R, the serving arm's fast
    // phases) and 0.31° (L).
    for (extra, tol) in [("[processing]\nlowpass_hz = 0.0\n", 5e-5), ("", 1.5)] {
        let s = subject(extra);
        let model = pose_subject(&s, Path::new("derrick.toml"), &trial).unwrap();
        let r = analyze_trial(&model, &trial, &opts).unwrap();
        for arm in &r.arms {
            let p = if arm.side == Side::Right { "R" } else { "L" };
            let ours: Vec<f64> = arm.elbow.angles.iter().map(|a| a[0].to_degrees()).collect();
            let theirs = armdyn_testkit::column(&ah, &ar, &format!("{p}ElbowAngles_X"));
            let (d, count) = rms(&ours, &theirs);
            eprintln!("{p} elbow flexion vs pyCGM2 ({extra:?}): RMS {d:.2e}° over {count} frames");
            assert_eq!(count, 1092);
            assert!(d < tol, "{p}: {d}");
            // Physiological ranges: elbow flexion 20–140°, wrist flexion and deviation within
            // ±90°, every angle principal (no winding turns).
            let range = |v: &[f64]| {
                v.iter()
                    .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(*x), b.max(*x)))
            };
            let (lo, hi) = range(&ours);
            assert!(lo > 20.0 && hi < 140.0, "{p} elbow {lo}..{hi}");
            for (joint, a) in [
                ("shoulder", arm.shoulder.as_ref().unwrap()),
                ("wrist", arm.wrist.as_ref().unwrap()),
            ] {
                for i in 0..3 {
                    let v: Vec<f64> = a.angles.iter().map(|x| x[i].to_degrees()).collect();
                    let (lo, hi) = range(&v);
                    assert!(
                        lo >= -180.0 - 1e-9 && hi <= 180.0 + 1e-9,
                        "{p} {joint} {i}: {lo}..{hi}"
                    );
                    if joint == "wrist" && i < 2 {
                        assert!(lo > -90.0 && hi < 90.0, "{p} wrist {i}: {lo}..{hi}");
                    }
                }
            }
        }
        let spikes: Vec<_> = r
            .warnings
            .iter()
            .filter(|w| w.kind == WarningKind::LoadSpike && w.side == Some(Side::Right))
            .collect();
        if extra.is_empty() {
            // pyCGM2's README notes right-arm marker spikes in each serve's fast phase
            // (frames 190–200, 380–385, 556–561, 742–746, 926–931): a spike is named in each.
            // The right shoulder's Z-X-Y angles pass near the lock each serve: their steps back
            // to principal values are named, with the middle angle there.
            let rewrap = r
                .warnings
                .iter()
                .find(|w| w.message.contains("step back by 360°"))
                .unwrap_or_else(|| panic!("{:#?}", r.warnings));
            assert_eq!(rewrap.kind, WarningKind::GimbalLock);
            assert_eq!(rewrap.side, Some(Side::Right));
            assert!(
                rewrap
                    .message
                    .starts_with("r shoulder: fe and rot pass within 30°"),
                "{}",
                rewrap.message
            );
            assert!(rewrap.episodes.len() >= 4, "{}", rewrap.message);
            let named: Vec<usize> = spikes
                .iter()
                .flat_map(|w| w.episodes.iter().chain(w.frames.iter()))
                .flat_map(|f| f.first..=f.last)
                .collect();
            for (a, b) in [(190, 200), (380, 385), (556, 561), (742, 746), (926, 931)] {
                assert!(
                    named.iter().any(|k| (a..=b).contains(k)),
                    "no spike named in frames {a}–{b}: {spikes:#?}"
                );
            }
        }
    }
}

/// The `_nan` variant: RSHO missing in 145 frames (10 runs). Runs up to `max_gap_frames`
/// are filled, longer ones left empty; each is named with the marker and its frames; the
/// left arm is untouched.
#[test]
fn the_gap_in_rsho_is_named_with_its_frames() {
    let trial = serve("kinematics_tennis_serve_nan.c3d");
    let s = subject("");
    let model = pose_subject(&s, Path::new("derrick.toml"), &trial).unwrap();
    let r = analyze_trial(&model, &trial, &TrialOptions::default()).unwrap();
    let gaps: Vec<_> = r
        .warnings
        .iter()
        .filter(|w| {
            matches!(
                w.kind,
                WarningKind::GapCubicFilled | WarningKind::GapLeftEmpty
            )
        })
        .collect();
    // The upper arm, forearm and hand each lose the same 10 runs.
    assert!(!gaps.is_empty());
    for w in &gaps {
        assert_eq!(w.side, Some(Side::Right), "{w:?}");
        assert!(
            w.message.contains("marker Derrick:RSHO missing"),
            "{}",
            w.message
        );
    }
    let long = gaps
        .iter()
        .find(|w| w.message.contains("frames 661–702"))
        .unwrap_or_else(|| panic!("{gaps:#?}"));
    assert_eq!(long.kind, WarningKind::GapLeftEmpty);
    let right = r.arms.iter().find(|a| a.side == Side::Right).unwrap();
    let left = r.arms.iter().find(|a| a.side == Side::Left).unwrap();
    assert!(
        right.elbow.angles[680][0].is_nan(),
        "a 42-frame gap is left empty"
    );
    assert!(right.elbow.angles[650][0].is_finite());
    assert!(left.elbow.angles.iter().all(|a| a[0].is_finite()));
    // With the markers filled and filtered before the construction, the elbow's carrying
    // and rotation angles are 0 in every frame, the filled gaps included (a pose filled or
    // filtered segment by segment gave up to 8° and −17° there, 3° in the fast phases).
    let off_axis = (0..1092)
        .filter(|k| right.elbow.angles[*k][1].is_finite())
        .map(|k| {
            let a = right.elbow.angles[k];
            a[1].to_degrees().abs().max(a[2].to_degrees().abs())
        })
        .fold(0.0, f64::max);
    assert!(off_axis < 1e-6, "{off_axis}");
}

/// Measurements come from the trial's PROCESSING group first; a missing one is an error
/// naming the key and the parameter.
#[test]
fn a_missing_measurement_names_both_places() {
    let s = SubjectFile::from_toml(
        &SUBJECT.replace("r_wrist_width_mm = 55.0\n", ""),
        Path::new("derrick.toml"),
    )
    .unwrap();
    let e = read_trial(
        &s,
        Path::new("derrick.toml"),
        &serve("kinematics_tennis_serve.c3d"),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        e.contains("plug_in_gait.r_wrist_width_mm") && e.contains("PROCESSING:RWristWidth"),
        "{e}"
    );
}

/// The serve rewritten with Nexus's `PROCESSING` measurements (in both of Vicon's
/// spellings): the trial's values are used and said so; a subject-file value that differs
/// is a warning naming both; the joint centres move with them.
#[test]
fn processing_parameters_win_and_a_difference_is_named() {
    use armdyn::kinematics::markers::MarkerData;
    use armdyn_c3d::{C3dWriter, Parameter};
    let src = serve("kinematics_tennis_serve.c3d");
    let m = MarkerData::read(&src, None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let trial = dir.path().join("serve_processing.c3d");
    let f = |name: &str, v: f32| Parameter::floats(name, vec![], vec![v]);
    C3dWriter::new(m.rate_hz)
        .points(
            m.labels.clone(),
            "m",
            m.positions
                .iter()
                .map(|p| p.iter().map(|v| [v.x, v.y, v.z]).collect())
                .collect(),
        )
        .parameter("PROCESSING", f("MarkerDiameter", 14.0))
        .parameter("PROCESSING", f("RShoulderOffset", 60.0))
        .parameter("PROCESSING", f("RightElbowWidth", 75.0))
        .parameter("PROCESSING", f("RWristWidth", 55.0))
        .parameter("PROCESSING", f("RHandThickness", 30.0))
        .write_to_path(&trial)
        .unwrap();
    let s = subject("[processing]\nlowpass_hz = 0.0\n");
    let (_, _, poses) = read_trial(&s, Path::new("derrick.toml"), &trial).unwrap();
    let differs: Vec<_> = poses
        .warnings
        .iter()
        .filter(|w| w.message.contains("differ"))
        .collect();
    assert_eq!(differs.len(), 1, "{differs:#?}");
    assert!(
        differs[0]
            .message
            .contains("PROCESSING:RShoulderOffset = 60.0 mm")
            && differs[0]
                .message
                .contains("plug_in_gait.r_shoulder_offset_mm = 50.0 mm"),
        "{}",
        differs[0].message
    );
    // The shoulder centre is now 60 + 7 mm from RSHO.
    let sho = m.find("RSHO", &s.labels).unwrap();
    let ua = poses.signal(Side::Right, SegmentKind::UpperArm).unwrap();
    let d = (ua.origin[0] - m.positions[sho][0]).norm();
    assert!((d - 0.067).abs() < 1e-9, "{d}");
    // Without the subject-file values, the trial's suffice for the right arm.
    let only_left = SubjectFile::from_toml(
        &SUBJECT
            .lines()
            .filter(|l| !l.starts_with("r_"))
            .collect::<Vec<_>>()
            .join("\n"),
        Path::new("derrick.toml"),
    )
    .unwrap();
    let (_, _, poses) = read_trial(&only_left, Path::new("derrick.toml"), &trial).unwrap();
    assert!(poses.warnings.iter().all(|w| !w.message.contains("differ")));
    // `armdyn init` takes the trial's PROCESSING values into the file it proposes, and
    // leaves the left arm's (not in the trial) to fill in.
    let p = armdyn::subject::init::propose(&armdyn::subject::init::InitOptions {
        static_trial: trial.clone(),
        preset: None,
        mass_kg: Some(75.0),
        height_m: Some(1.8),
        sex: Some(armdyn_bsp::Sex::Male),
        static_frames: None,
        subject_path: None,
        units: None,
        probing: Vec::new(),
        marker_set: None,
    })
    .unwrap();
    let text = p.render();
    for line in [
        "marker_diameter_mm = 14.0  # the trial's PROCESSING",
        "r_shoulder_offset_mm = 60.0  # the trial's PROCESSING",
        "r_elbow_width_mm = 75.0  # the trial's PROCESSING",
        "# l_elbow_width_mm = FILL_IN",
    ] {
        assert!(text.contains(line), "{line}\n{text}");
    }
    assert_eq!(
        p.missing_body(),
        [
            "plug_in_gait.l_shoulder_offset_mm",
            "plug_in_gait.l_elbow_width_mm",
            "plug_in_gait.l_wrist_width_mm",
            "plug_in_gait.l_hand_thickness_mm"
        ]
    );
}

/// A TRC trial (Plug-in Gait from any marker file) of a right elbow extending from 90° to
/// straight: the elbow flexion follows the markers' geometry, and the frames within 10° of
/// straight, where the upper arm's lateral axis is ill-defined, are named.
#[test]
fn a_straightening_elbow_is_named_where_the_upper_arm_axis_fails() {
    let (n, rate) = (200usize, 100.0);
    let flexion = |k: usize| 90f64.to_radians() * (1.0 - (k as f64 / 150.0).min(1.0));
    let fixed = [
        ("CLAV", Vector3::new(0.08, 0.0, 1.45)),
        ("C7", Vector3::new(-0.06, 0.0, 1.52)),
        ("STRN", Vector3::new(0.10, 0.0, 1.25)),
        ("T10", Vector3::new(-0.10, 0.0, 1.22)),
        ("RSHO", Vector3::new(0.0, -0.19, 1.50)),
        ("RELB", Vector3::new(0.0, -0.22, 1.20)),
    ];
    let moving = |k: usize| {
        let t = flexion(k);
        let d = Vector3::new(t.sin(), 0.0, -t.cos());
        let p = Vector3::new(t.cos(), 0.0, t.sin());
        let (elb, lat) = (fixed[5].1, Vector3::zeros());
        [
            ("RWRA", elb + 0.26 * d + 0.025 * p + lat),
            ("RWRB", elb + 0.26 * d - 0.025 * p + lat),
            ("RFIN", elb + 0.34 * d + 0.5 * lat),
        ]
    };
    let labels: Vec<String> = fixed
        .iter()
        .map(|(l, _)| l.to_string())
        .chain(moving(0).iter().map(|(l, _)| l.to_string()))
        .collect();
    let positions: Vec<Vec<Vector3<f64>>> = (0..labels.len())
        .map(|i| {
            (0..n)
                .map(|k| {
                    fixed
                        .iter()
                        .map(|(_, p)| *p)
                        .chain(moving(k).map(|(_, p)| p))
                        .nth(i)
                        .unwrap()
                })
                .collect()
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let trial = dir.path().join("extension.trc");
    armdyn_testkit::write_trc(&trial, rate, &labels, &positions);
    let s = SubjectFile::from_toml(
        &SUBJECT
            .replace("sides = [\"r\", \"l\"]", "sides = [\"r\"]")
            .lines()
            .filter(|l| !l.starts_with("l_"))
            .collect::<Vec<_>>()
            .join("\n"),
        Path::new("s.toml"),
    )
    .unwrap();
    let model = pose_subject(&s, Path::new("s.toml"), &trial).unwrap();
    let r = analyze_trial(&model, &trial, &TrialOptions::default()).unwrap();
    let straight: Vec<_> = r
        .warnings
        .iter()
        .filter(|w| w.message.contains("within 10° of straight"))
        .collect();
    assert_eq!(straight.len(), 1, "{:#?}", r.warnings);
    // The angle at ELB between SJC and the wrist bar reaches 170° at frame 141, where the
    // forearm's own flexion is 6° (SJC lies 4° off the ELB line, on the other side).
    let first: usize = straight[0]
        .message
        .split("frames ")
        .nth(1)
        .unwrap()
        .split('–')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((135..=145).contains(&first), "{}", straight[0].message);
    assert!(
        straight[0].message.contains("–200"),
        "{}",
        straight[0].message
    );
    let fe = &r.arms[0].elbow.angles;
    assert!(
        (fe[20][0].to_degrees() - 78.0).abs() < 3.0,
        "{}",
        fe[20][0].to_degrees()
    );
    // The joint centres' lines lie up to 5° off the markers' (SJC 4° off the ELB line).
    assert!(
        (fe[100][0].to_degrees() - 30.0).abs() < 6.0,
        "{}",
        fe[100][0].to_degrees()
    );
    // Straight, the chord's stick has no plane to be normal to and the elbow centre slides
    // back: the flexion reads 24° where the markers say 0°, inside the warned frames.
    assert!(
        fe[190][0].to_degrees() > 15.0,
        "{}",
        fe[190][0].to_degrees()
    );
}

/// Plug-in Gait's thorax checks the lab's vertical as the static thorax does on the marker
/// path: the serve (a Z-up lab) with `gravity = [0, -9.81, 0]` is refused, naming the key and
/// the thorax that contradicts it (it gave shoulder moments of the wrong size). With every
/// `R…` arm marker mapped to the `L…` one and back, the "right" shoulder lies on the
/// subject's left of the thorax's sagittal plane: refused, naming it. The serve as it is runs
/// (`the_serve_analysed_as_a_user_would`).
#[test]
fn the_serve_checks_gravity_and_sides_against_its_thorax() {
    let trial = serve("kinematics_tennis_serve.c3d");
    let mut s = subject("");
    s.gravity = [0.0, -9.81, 0.0];
    let e = pose_subject(&s, Path::new("derrick.toml"), &trial)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("derrick.toml: gravity")
            && e.contains("from the thorax pose 'Plug-in Gait thorax (CLAV C7 STRN T10)'")
            && e.contains("looks like Z"),
        "{e}"
    );
    let mut s = subject("");
    for m in armdyn::analyze::plug_in_gait::ARM_MARKERS {
        s.labels.insert(format!("R{m}"), format!("L{m}"));
        s.labels.insert(format!("L{m}"), format!("R{m}"));
    }
    let e = pose_subject(&s, Path::new("derrick.toml"), &trial)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("derrick.toml: plug_in_gait")
            && e.contains("the r upper arm's pose 'Plug-in Gait r upper arm")
            && e.contains("on the subject's left")
            && e.contains("exchanged"),
        "{e}"
    );
}

/// A marker coordinate of 3e38 mm in one frame (an export fault) is left out before Plug-in
/// Gait's construction, as on the marker path (`MAX_COORDINATE_M`): named with the marker and
/// the frame as the file counts it, the gap filled; the loads stay those of the clean file
/// (the far sample gave 7.5e40 N).
#[test]
fn a_marker_beyond_100_m_is_left_out_before_the_construction() {
    use armdyn::kinematics::markers::MarkerData;
    let m = MarkerData::read(&serve("kinematics_tennis_serve.c3d"), None).unwrap();
    let i = m.labels.iter().position(|l| l.ends_with(":RWRA")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let write = |far: bool, name: &str| {
        let data: Vec<Vec<[f64; 3]>> = m
            .positions
            .iter()
            .enumerate()
            .map(|(j, p)| {
                p.iter()
                    .enumerate()
                    .map(|(k, v)| {
                        if far && j == i && k == 500 {
                            [3e38, v.y * 1000.0, v.z * 1000.0]
                        } else {
                            [v.x * 1000.0, v.y * 1000.0, v.z * 1000.0]
                        }
                    })
                    .collect()
            })
            .collect();
        let path = dir.path().join(name);
        armdyn_c3d::C3dWriter::new(m.rate_hz)
            .first_frame(m.first_frame as u32)
            .points(m.labels.clone(), "mm", data)
            .write_to_path(&path)
            .unwrap();
        path
    };
    let (clean, far) = (write(false, "clean.c3d"), write(true, "far.c3d"));
    let s = subject("");
    let analyse = |trial: &Path| {
        let model = pose_subject(&s, Path::new("derrick.toml"), trial).unwrap();
        analyze_trial(&model, trial, &TrialOptions::default()).unwrap()
    };
    let (a, b) = (analyse(&clean), analyse(&far));
    let w = b
        .warnings
        .iter()
        .find(|w| w.kind == WarningKind::MarkerOutlier)
        .unwrap_or_else(|| panic!("{:#?}", b.warnings));
    let frame = m.first_frame + 500;
    assert!(
        w.message.contains("RWRA has a coordinate beyond 100 m")
            && w.message.contains(&format!("frame {frame}"))
            && w.side == Some(Side::Right),
        "{}",
        w.message
    );
    assert!(
        !a.warnings
            .iter()
            .any(|w| w.kind == WarningKind::MarkerOutlier)
    );
    let worst = |r: &armdyn::analyze::TrialResult| {
        r.arms[0]
            .loads
            .shoulder
            .lab
            .force
            .iter()
            .map(|f| f.norm())
            .filter(|f| f.is_finite())
            .fold(0.0, f64::max)
    };
    let (fa, fb) = (worst(&a), worst(&b));
    eprintln!("largest right shoulder force: clean {fa:.1} N, with the far sample {fb:.1} N");
    assert!(fb < 1.5 * fa, "{fb} vs {fa}");
}

/// pyCGM's recording holds Nexus's own Plug-in Gait points: armdyn's joint centres are its
/// `CLO` (SJC), `HUO` (EJC) and `RAO` (WJC), and Nexus's hand end `HNO` is WJC + 2·(HO − WJC)
/// (Plug-in Gait's hand length, conventions §7), to the C3D's float precision. The segments'
/// per-frame lengths over their medians (`per_frame_lengths`) are 1 at the median and vary
/// most at the hand (±6 % on the left).
#[test]
fn joint_centres_equal_nexus_and_the_segments_are_not_rigid() {
    let trial = armdyn_testkit::shared_required().join("data-labs/pycgm/Movement_trial.c3d");
    if !trial.is_file() {
        eprintln!("skipped: {} is not here", trial.display());
        return;
    }
    // As `armdyn init` proposes it from Static_trial.c3d (the measurements are the trial's
    // PROCESSING values), the marker diameter filled in, and the Nexus settings.
    let toml = r#"
id = "Test"
mass_kg = 85.0
height_m = 1.679
sex = "male"
sides = ["r", "l"]
gravity = [0.0, 0.0, -9.81]
preset = "plug-in-gait-upper"
bsp = "dempster-plug-in-gait"

[processing]
lowpass_hz = 0.0

[plug_in_gait]
marker_diameter_mm = 14.0
per_frame_lengths = true
"#;
    let s = SubjectFile::from_toml(toml, Path::new("test.toml")).unwrap();
    let (_, _, poses) = read_trial(&s, Path::new("test.toml"), &trial).unwrap();
    let c = armdyn_c3d::read_file(&trial, &Default::default()).unwrap();
    let p = &c.points;
    let nexus = |name: &str, k: usize| {
        let i = p.index_of(name).unwrap();
        Vector3::new(p.x(i)[k], p.y(i)[k], p.z(i)[k]) * 1e-3
    };
    let n = p.frame_count;
    assert_eq!(n, 323);
    let model = pose_subject(&s, Path::new("test.toml"), &trial).unwrap();
    for (i, side) in [Side::Right, Side::Left].into_iter().enumerate() {
        let l = if side == Side::Right { "R" } else { "L" };
        let sig = |k| poses.signal(side, k).unwrap();
        let (ua, fa, ha) = (
            sig(SegmentKind::UpperArm),
            sig(SegmentKind::Forearm),
            sig(SegmentKind::Hand),
        );
        let mut worst = 0.0f64;
        for k in 0..n {
            let ho = ha.distal.as_ref().unwrap()[k];
            for (ours, theirs) in [
                (ua.origin[k], nexus(&format!("{l}CLO"), k)),
                (fa.origin[k], nexus(&format!("{l}HUO"), k)),
                (ha.origin[k], nexus(&format!("{l}RAO"), k)),
                (
                    ha.origin[k] + (ho - ha.origin[k]) * 2.0,
                    nexus(&format!("{l}HNO"), k),
                ),
            ] {
                worst = worst.max((ours - theirs).norm());
            }
        }
        // Measured 1.7e-7 m (the C3D's float32 millimetres).
        assert!(worst < 1e-6, "{l}: {worst}");
        let scales = poses.length_scales(side, 0..n, &model.lengths[i]).unwrap();
        for (seg, s) in ["upper arm", "forearm", "hand"].iter().zip(&scales) {
            let mut v = s.clone();
            v.sort_by(f64::total_cmp);
            let (lo, med, hi) = (v[0], v[n / 2], v[n - 1]);
            eprintln!("{l} {seg}: length / median {lo:.3}–{hi:.3}");
            assert!((med - 1.0).abs() < 1e-9, "{l} {seg}: {med}");
            assert!(lo > 0.9 && hi < 1.1, "{l} {seg}: {lo}..{hi}");
        }
        let (lo, hi) = scales[2]
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
        if side == Side::Left {
            assert!(lo < 0.96 && hi > 1.04, "the left hand varies: {lo}..{hi}");
        }
    }
}

/// The file's clock on Nexus recordings (issue 23): pyCGM's movement trial starts at file
/// frame 695, so its CSV's `time_s` is `(695 + k − 1) / 120` (5.783 s first, not 0) and its
/// `frame` 695 + k; OpenMA's Plug-in Gait motion trial (file frames 307–595 at 100 Hz) holds
/// Nexus's 11 gait events (EVENT:TIMES), and each falls on a frame of the file whose `time_s`
/// is the event's time (to the C3D's float32) — on the old clock (0 at the first frame) they
/// would have been 3.06 s late or past the trial's end.
#[test]
fn time_s_is_nexus_clock_and_its_events_fall_on_their_frames() {
    let trial = armdyn_testkit::shared_required().join("data-labs/pycgm/Movement_trial.c3d");
    let gait = armdyn_testkit::shared_required().join("data-labs/openma/PiG_Motion4_noFF_noHO.c3d");
    if !trial.is_file() || !gait.is_file() {
        eprintln!("skipped: the data-labs recordings are not here");
        return;
    }
    let toml = r#"
id = "Test"
mass_kg = 85.0
height_m = 1.679
sex = "male"
sides = ["r"]
gravity = [0.0, 0.0, -9.81]
preset = "plug-in-gait-upper"

[plug_in_gait]
marker_diameter_mm = 14.0
"#;
    let s = SubjectFile::from_toml(toml, Path::new("test.toml")).unwrap();
    let model = pose_subject(&s, Path::new("test.toml"), &trial).unwrap();
    let r = analyze_trial(&model, &trial, &TrialOptions::default()).unwrap();
    let dir = armdyn_testkit::fresh_dir("nexus-clock");
    armdyn::analyze::write_outputs(&model, &r, &dir).unwrap();
    let (h, rows) = armdyn_testkit::read_csv(&dir.join("Movement_trial.csv"));
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(h[..2], ["time_s", "frame"]);
    assert_eq!(rows.len(), 323);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row[0], (694 + k) as f64 / 120.0, "row {k}");
        assert_eq!(row[1], (695 + k) as f64, "row {k}");
    }
    let tl = armdyn::kinematics::markers::MarkerData::read(&gait, None)
        .unwrap()
        .timeline();
    assert_eq!((tl.frame_number(0), tl.frames), (307, 289));
    let events = armdyn_c3d::read_file(&gait, &Default::default())
        .unwrap()
        .events;
    assert_eq!(events.len(), 11);
    for e in &events {
        let k = ((e.time - tl.time_s(0)) * tl.rate_hz).round();
        assert!(
            k >= 0.0 && (k as usize) < tl.frames,
            "{} at {} s outside the trial",
            e.label,
            e.time
        );
        let k = k as usize;
        assert!(
            (tl.time_s(k) - e.time).abs() < 1e-5,
            "{} at {} s: frame {} is at {} s",
            e.label,
            e.time,
            tl.frame_number(k),
            tl.time_s(k)
        );
        assert_eq!(tl.frame_number(k), (e.time * 100.0).round() as usize + 1);
    }
}

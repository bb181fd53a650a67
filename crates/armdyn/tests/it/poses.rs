//! Segment poses as input, on synthetic Theia3D-style files whose answers are known in closed
//! form: an elbow flexing by a known angle on both arms (the left the mirror image of the
//! right), gaps in the ROTATION validity, the ISB axis convention, and the static loads of a
//! forearm held horizontal.

use armdyn::analyze::poses::pose_subject;
use armdyn::analyze::{TrialOptions, analyze_trial};
use armdyn::subject::SubjectFile;
use armdyn::warning::WarningKind;
use armdyn_c3d::C3dWriter;
use nalgebra::{Matrix3, Matrix4, Vector3};
use std::path::{Path, PathBuf};

const RATE: f64 = 100.0;
const FRAMES: usize = 200;
const L_UA: f64 = 0.30;
const L_FA: f64 = 0.25;

fn rx(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// A 4×4 pose (row-major, mm) from a rotation and an origin in metres.
fn pose(r: &Matrix3<f64>, o: &Vector3<f64>) -> [[f64; 4]; 4] {
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(&(o * 1000.0));
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

/// The Theia3D axes → ISB (columns X_isb = Y, Y_isb = Z, Z_isb = X).
fn to_isb(r: &Matrix3<f64>) -> Matrix3<f64> {
    let c = |i: usize| -> Vector3<f64> { r.column(i).into_owned() };
    Matrix3::from_columns(&[c(1), c(2), c(0)])
}

/// Elbow flexion at frame k, radians.
fn flexion(k: usize, hold: Option<f64>) -> f64 {
    hold.unwrap_or_else(|| {
        let t = k as f64 / RATE;
        (0.8 - 0.7 * (2.0 * std::f64::consts::PI * 0.5 * t).cos()).max(0.0)
    })
}

/// A Theia3D-style file: torso, upper arms hanging (Theia axes = lab axes: X right, Y
/// anterior, Z up), forearms flexed by [`flexion`] about the lateral axis, hands rigid with
/// the forearms; the left arm is the right's mirror image through x = 0. `missing`: (signal,
/// frames) without a pose. `isb`: write the ISB axes instead of Theia3D's.
fn write_trial(
    dir: &Path,
    name: &str,
    missing: &[(&str, std::ops::Range<usize>)],
    isb: bool,
    hold: Option<f64>,
) -> PathBuf {
    write_trial_edited(dir, name, missing, isb, hold, &|_, _| {})
}

/// The poses of each label per frame (`None`: no pose).
type Poses = Vec<Vec<Option<[[f64; 4]; 4]>>>;

/// [`write_trial`], its poses edited by `edit` (the labels, the poses) before writing.
fn write_trial_edited(
    dir: &Path,
    name: &str,
    missing: &[(&str, std::ops::Range<usize>)],
    isb: bool,
    hold: Option<f64>,
    edit: &dyn Fn(&[&str], &mut Poses),
) -> PathBuf {
    let mirror = Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0));
    let flip_x = mirror; // diag(−1, 1, 1) in the local frame too
    let labels = [
        "torso_4X4",
        "r_uarm_4X4",
        "r_larm_4X4",
        "r_hand_4X4",
        "l_uarm_4X4",
        "l_larm_4X4",
        "l_hand_4X4",
    ];
    let mut poses: Poses = vec![Vec::new(); labels.len()];
    for k in 0..FRAMES {
        let torso_o = Vector3::new(0.0, 0.0, 1.45);
        let sh = Vector3::new(0.18, 0.0, 1.40);
        let ua = Matrix3::identity();
        let el = sh - ua * Vector3::new(0.0, 0.0, L_UA);
        let fa = ua * rx(flexion(k, hold));
        let wr = el + fa * Vector3::new(0.0, 0.0, -L_FA);
        // The right arm; the left is M·R·diag(−1, 1, 1) (its X still to the right), M·o.
        let right = [(Matrix3::identity(), torso_o), (ua, sh), (fa, el), (fa, wr)];
        for (i, (r, o)) in right.iter().enumerate() {
            let put = |r: &Matrix3<f64>| if isb { to_isb(r) } else { *r };
            poses[i].push(Some(pose(&put(r), o)));
            if i > 0 {
                let lr = mirror * r * flip_x;
                poses[i + 3].push(Some(pose(&put(&lr), &(mirror * o))));
            }
        }
    }
    for (label, frames) in missing {
        let i = labels.iter().position(|l| l == label).unwrap();
        for k in frames.clone() {
            poses[i][k] = None;
        }
    }
    edit(&labels, &mut poses);
    let path = dir.join(name);
    C3dWriter::new(RATE)
        .points(vec![], "mm", vec![])
        .frames(FRAMES)
        .rotations(labels.iter().map(|s| s.to_string()).collect(), poses)
        .write_to_path(&path)
        .unwrap();
    path
}

fn subject(dir: &Path, extra: &str, axes: &str) -> (SubjectFile, PathBuf) {
    let text = format!(
        "id = \"SYN\"\nmass_kg = 70.0\nheight_m = 1.75\nsex = \"male\"\nsides = [\"r\", \"l\"]\n{extra}\n[poses]\naxes = \"{axes}\"\nthorax = \"torso_4X4\"\nr_upper_arm = \"r_uarm_4X4\"\nr_forearm = \"r_larm_4X4\"\nr_hand = \"r_hand_4X4\"\nl_upper_arm = \"l_uarm_4X4\"\nl_forearm = \"l_larm_4X4\"\nl_hand = \"l_hand_4X4\"\n"
    );
    let p = dir.join("subject.toml");
    std::fs::write(&p, text).unwrap();
    (SubjectFile::read(&p).unwrap(), p)
}

/// `trial` posed with the test subject (Theia3D axes, no extra keys) and analysed.
fn posed(
    dir: &Path,
    trial: &Path,
) -> (armdyn::analyze::SubjectModel, armdyn::analyze::TrialResult) {
    let (s, sp) = subject(dir, "", "theia3d");
    let model = pose_subject(&s, &sp, trial).unwrap();
    let r = analyze_trial(&model, trial, &TrialOptions::default()).unwrap();
    (model, r)
}

#[test]
fn elbow_flexion_is_the_written_angle_on_both_arms_and_gaps_are_named() {
    let dir = armdyn_testkit::fresh_dir("poses-flex");
    let trial = write_trial(
        &dir,
        "flex.c3d",
        &[("r_larm_4X4", 50..55), ("l_hand_4X4", 100..131)],
        false,
        None,
    );
    let (s, sp) = subject(&dir, "[processing]\nlowpass_hz = 0.0\n", "theia3d");
    let model = pose_subject(&s, &sp, &trial).unwrap();
    // Lengths from the origins.
    for l in &model.lengths {
        assert!((l.upper_arm_m - L_UA).abs() < 1e-6, "{l:?}");
        assert!((l.forearm_m - L_FA).abs() < 1e-6, "{l:?}");
    }
    let r = analyze_trial(&model, &trial, &TrialOptions::default()).unwrap();
    // The poses come from the trial's file: in-memory markers cannot pose this model, and the
    // library says so (it used to track them as if calibrated).
    let markers = armdyn::kinematics::markers::MarkerData {
        source: trial.clone(),
        rate_hz: 100.0,
        first_frame: 1,
        offset: 0,
        start_s: 0.0,
        labels: Vec::new(),
        positions: Vec::new(),
        warnings: Vec::new(),
        vertical_hint: None,
    };
    let e = armdyn::analyze::analyze_data(
        &model,
        &markers,
        &Default::default(),
        &TrialOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("in-memory trial") && e.contains("its ROTATION group"),
        "{e}"
    );
    for arm in &r.arms {
        for k in 0..FRAMES {
            let fe = arm.elbow.angles[k][0].to_degrees();
            let want = flexion(k, None).to_degrees();
            if arm.side == armdyn::model::Side::Right && (50..55).contains(&k) {
                // Filled by a cubic through a smooth motion.
                assert!(
                    (fe - want).abs() < 0.05,
                    "{} frame {k}: {fe} vs {want}",
                    arm.side
                );
                continue;
            }
            // f32 storage: 1e-4°.
            assert!(
                (fe - want).abs() < 1e-4,
                "{} frame {k}: {fe} vs {want}",
                arm.side
            );
            assert!(arm.elbow.angles[k][1].abs() < 1e-5 && arm.elbow.angles[k][2].abs() < 1e-5);
            // The upper arm hangs in the thorax's axes: no shoulder angle.
            let sh = arm.shoulder.as_ref().unwrap().angles[k];
            assert!(sh.iter().all(|a| a.abs() < 1e-5), "{sh:?}");
        }
        let wrist = arm.wrist.as_ref().unwrap();
        let untracked = (0..FRAMES).filter(|&k| wrist.angles[k][0].is_nan()).count();
        let want = if arm.side == armdyn::model::Side::Left {
            31
        } else {
            0
        };
        assert_eq!(untracked, want, "{} wrist", arm.side);
    }
    let kinds = |k: WarningKind| r.warnings.iter().filter(move |w| w.kind == k);
    let cubic: Vec<_> = kinds(WarningKind::GapCubicFilled).collect();
    assert_eq!(cubic.len(), 1, "{:?}", r.warnings);
    assert!(
        cubic[0]
            .message
            .contains("r forearm: pose 'r_larm_4X4' missing in frames 51–55"),
        "{}",
        cubic[0].message
    );
    let empty: Vec<_> = kinds(WarningKind::GapLeftEmpty).collect();
    assert_eq!(empty.len(), 1, "{:?}", r.warnings);
    let m = &empty[0].message;
    assert!(
        m.contains("l hand: pose 'l_hand_4X4' missing in frames 101–131")
            && m.contains("(31 frames"),
        "{m}"
    );
    // No sensor: said.
    assert!(model.warnings.iter().any(|w| w.kind == WarningKind::Sensor));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn isb_axes_give_the_same_angles_and_the_wrong_convention_is_refused() {
    let dir = armdyn_testkit::fresh_dir("poses-isb");
    let theia = write_trial(&dir, "theia.c3d", &[], false, None);
    let isb = write_trial(&dir, "isb.c3d", &[], true, None);
    let (s, sp) = subject(&dir, "", "theia3d");
    let a = analyze_trial(
        &pose_subject(&s, &sp, &theia).unwrap(),
        &theia,
        &TrialOptions::default(),
    )
    .unwrap();
    let (s2, sp2) = subject(&dir, "", "isb");
    let b = analyze_trial(
        &pose_subject(&s2, &sp2, &isb).unwrap(),
        &isb,
        &TrialOptions::default(),
    )
    .unwrap();
    for (x, y) in a.arms.iter().zip(&b.arms) {
        for k in 0..FRAMES {
            for c in 0..3 {
                assert!((x.elbow.angles[k][c] - y.elbow.angles[k][c]).abs() < 1e-9);
            }
        }
    }
    // Theia3D axes read as ISB: the elbow is not along −Y of the upper arm.
    let e = pose_subject(&s2, &sp2, &theia).unwrap_err().to_string();
    assert!(
        e.contains("poses.r_forearm") && e.contains("is not along the long axis"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A forearm held horizontal, the upper arm hanging, nothing moving: the elbow's flexion
/// moment is the statics of the forearm and hand, g·(m_fa·|c_fa| + m_h·(L_fa + |c_h|)),
/// with each centre of mass on its segment's long axis; the shoulder's is that plus the
/// upper arm's, whose centre of mass is below the shoulder (no lever).
#[test]
fn a_held_forearm_gives_the_static_moments() {
    let dir = armdyn_testkit::fresh_dir("poses-static");
    let trial = write_trial(
        &dir,
        "hold.c3d",
        &[],
        false,
        Some(std::f64::consts::FRAC_PI_2),
    );
    let (model, r) = posed(&dir, &trial);
    let g = 9.81;
    for (i, arm) in r.arms.iter().enumerate() {
        let p = &model.parameters[i];
        // COM along −Y (the long axis) of its segment.
        assert!(p.forearm.com_m.x.abs() < 1e-12 && p.forearm.com_m.z.abs() < 1e-12);
        let lever =
            p.forearm.mass_kg * (-p.forearm.com_m.y) + p.hand.mass_kg * (L_FA - p.hand.com_m.y);
        let want = g * lever;
        let k = FRAMES / 2;
        let m = arm.loads.elbow.lab.moment[k];
        assert!(
            (m.norm() - want).abs() < 1e-6 * want,
            "{} elbow {m:?} vs {want}",
            arm.side
        );
        let ms = arm.loads.shoulder.lab.moment[k];
        assert!(
            (ms.norm() - want).abs() < 1e-6 * want,
            "{} shoulder {ms:?} vs {want}",
            arm.side
        );
        // The weight below each joint.
        let f = arm.loads.elbow.lab.force[k].norm();
        let w = g * (p.forearm.mass_kg + p.hand.mass_kg);
        assert!((f - w).abs() < 1e-6 * w, "{f} vs {w}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The lab's vertical checks `gravity` on posed subjects as on calibrated ones: this Z-up
/// trial with `gravity = [0, -9.81, 0]` (a Y-up lab's) is refused, naming the key and the
/// thorax pose that contradicts it, where it gave shoulder moments of the wrong size; with
/// `[static] lying` it is taken as given. Gravity's size comes first: −98.1 (a unit slip) is
/// refused by the subject file, Mars's −3.71 is accepted with `gravity_not_earth`, named,
/// and its loads scale with it.
#[test]
fn posed_gravity_is_checked_against_the_thorax_poses() {
    let dir = armdyn_testkit::fresh_dir("poses-gravity");
    let trial = write_trial(
        &dir,
        "hold.c3d",
        &[],
        false,
        Some(std::f64::consts::FRAC_PI_2),
    );
    let (s, sp) = subject(&dir, "gravity = [0.0, -9.81, 0.0]", "theia3d");
    let e = pose_subject(&s, &sp, &trial).unwrap_err().to_string();
    assert!(
        e.contains("subject.toml: gravity")
            && e.contains("90° from the thorax pose 'torso_4X4'")
            && e.contains("looks like Z"),
        "{e}"
    );
    let (lying, lp) = subject(
        &dir,
        "gravity = [0.0, -9.81, 0.0]\n[static]\nlying = true",
        "theia3d",
    );
    assert!(pose_subject(&lying, &lp, &trial).is_ok());
    // Earth's: the elbow moment of the held forearm.
    let (earth, ep) = subject(&dir, "", "theia3d");
    let model = pose_subject(&earth, &ep, &trial).unwrap();
    assert!(
        !model
            .warnings
            .iter()
            .any(|w| w.message.contains("gravity_not_earth"))
    );
    let r = analyze_trial(&model, &trial, &TrialOptions::default()).unwrap();
    let on_earth = r.arms[0].loads.elbow.lab.moment[FRAMES / 2].norm();
    // A unit slip: refused before anything is read, naming the size.
    let p = dir.join("slip.toml");
    std::fs::write(
        &p,
        "id = \"S\"\nmass_kg = 70.0\nheight_m = 1.75\nsex = \"male\"\ngravity = [0.0, 0.0, -98.1]\n",
    )
    .unwrap();
    let e = SubjectFile::read(&p).unwrap_err().to_string();
    assert!(
        e.contains("slip.toml: gravity")
            && e.contains("size of 98.1 m/s², not Earth's (9.5–10 m/s²)")
            && e.contains("gravity_not_earth = true"),
        "{e}"
    );
    let (mars, mp) = subject(
        &dir,
        "gravity = [0.0, 0.0, -3.71]\ngravity_not_earth = true",
        "theia3d",
    );
    let model = pose_subject(&mars, &mp, &trial).unwrap();
    let w = model
        .warnings
        .iter()
        .find(|w| w.message.contains("gravity_not_earth"))
        .unwrap_or_else(|| panic!("{:#?}", model.warnings));
    assert!(w.message.contains("size 3.71 m/s²"), "{}", w.message);
    let r = analyze_trial(&model, &trial, &TrialOptions::default()).unwrap();
    let on_mars = r.arms[0].loads.elbow.lab.moment[FRAMES / 2].norm();
    assert!(
        (on_mars / on_earth - 3.71 / 9.81).abs() < 1e-6,
        "{on_mars} vs {on_earth}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `[poses]` with the right and left signals exchanged (`r_upper_arm = "l_uarm_4X4"`, …):
/// the "right" shoulder lies 180 mm on the subject's left of the thorax's sagittal plane,
/// which no shoulder can: refused, naming the key, the signal and the distance. The same
/// file mapped as it is runs.
#[test]
fn exchanged_arms_are_refused() {
    let dir = armdyn_testkit::fresh_dir("poses-swap");
    let trial = write_trial(&dir, "swap.c3d", &[], false, None);
    let (s, sp) = subject(&dir, "", "theia3d");
    assert!(pose_subject(&s, &sp, &trial).is_ok());
    let mut swapped = s.clone();
    let p = swapped.poses.as_mut().unwrap();
    std::mem::swap(&mut p.r_upper_arm, &mut p.l_upper_arm);
    std::mem::swap(&mut p.r_forearm, &mut p.l_forearm);
    std::mem::swap(&mut p.r_hand, &mut p.l_hand);
    let e = pose_subject(&swapped, &sp, &trial).unwrap_err().to_string();
    assert!(
        e.contains("subject.toml: poses.r_upper_arm")
            && e.contains("the r upper arm's pose 'l_uarm_4X4'")
            && e.contains("on the subject's left, 180 mm across")
            && e.contains("exchanged"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The right arm turned rigidly about the shoulder to point across the body (90° about the
/// anterior axis: the elbow 120 mm left of the midline, the forearm and hand across it for the
/// whole trial): the shoulder is on its side, so it is not refused (an arm can reach across
/// the body), but the forearm and hand across the thorax's sagittal plane are named.
#[test]
fn an_arm_reaching_across_the_midline_is_warned() {
    let dir = armdyn_testkit::fresh_dir("poses-across");
    let clean = write_trial(&dir, "clean.c3d", &[], false, None);
    let across = |w: &armdyn::warning::Warning| w.message.contains("reaches across the body");
    let (model, r) = posed(&dir, &clean);
    assert!(!model.warnings.iter().chain(&r.warnings).any(across));
    let turn = |labels: &[&str], poses: &mut Poses| {
        // Ry(90°) maps the hanging arm's −Z onto −X (to the subject's left).
        let ry = Matrix3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0);
        let sh = Vector3::new(0.18, 0.0, 1.40);
        for name in ["r_uarm_4X4", "r_larm_4X4", "r_hand_4X4"] {
            let i = labels.iter().position(|l| *l == name).unwrap();
            for m in poses[i].iter_mut().flatten() {
                let r = Matrix3::from_fn(|a, b| m[a][b]);
                let o = Vector3::new(m[0][3], m[1][3], m[2][3]) / 1000.0;
                *m = pose(&(ry * r), &(sh + ry * (o - sh)));
            }
        }
    };
    let trial = write_trial_edited(&dir, "across.c3d", &[], false, None, &turn);
    let (model, r) = posed(&dir, &trial);
    let named: Vec<&str> = model
        .warnings
        .iter()
        .chain(&r.warnings)
        .filter(|w| across(w))
        .map(|w| w.message.as_str())
        .collect();
    assert!(
        named.len() == 2
            && named[0].contains(
                "the r forearm's pose 'r_larm_4X4' has its origin (the elbow centre) on the subject's left, 120 mm across"
            )
            && named[1].contains("the r hand's pose 'r_hand_4X4'")
            && named
                .iter()
                .all(|m| m.contains("the right arm reaches across the body")),
        "{named:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Without a thorax pose (no `thorax` in `[poses]`) and no markers, gravity cannot be checked
/// against the posture: the analysis runs and says so in a named warning.
#[test]
fn poses_without_a_thorax_say_gravity_is_unchecked() {
    let dir = armdyn_testkit::fresh_dir("poses-nothorax");
    let trial = write_trial(&dir, "nothorax.c3d", &[], false, None);
    let (s, sp) = subject(&dir, "", "theia3d");
    let text = std::fs::read_to_string(&sp)
        .unwrap()
        .replace("thorax = \"torso_4X4\"\n", "");
    std::fs::write(&sp, &text).unwrap();
    let no_thorax = SubjectFile::read(&sp).unwrap();
    assert!(no_thorax.poses.as_ref().unwrap().thorax.is_none() && s.poses.is_some());
    let model = pose_subject(&no_thorax, &sp, &trial).unwrap();
    let r = analyze_trial(&model, &trial, &TrialOptions::default()).unwrap();
    let w = model
        .warnings
        .iter()
        .chain(&r.warnings)
        .find(|w| {
            w.message
                .contains("gravity = [0.0, 0.0, -9.81] cannot be checked")
        })
        .unwrap_or_else(|| panic!("{:?}", r.warnings));
    assert_eq!(w.kind, armdyn::warning::WarningKind::Calibration);
    assert!(w.message.starts_with("no thorax in"), "{}", w.message);
    std::fs::remove_dir_all(&dir).ok();
}

/// A ROTATION translation of 3e38 mm in one frame (an export fault) is left out of that
/// frame, as a marker coordinate beyond 100 m is on the marker path: named with the signal
/// and the frame as the file counts it, and filled as a gap; the loads stay the held
/// forearm's statics in every frame (they were 1.5e38 N there).
#[test]
fn a_translation_beyond_100_m_is_left_out_and_named() {
    let dir = armdyn_testkit::fresh_dir("poses-far");
    let trial = write_trial_edited(
        &dir,
        "far.c3d",
        &[],
        false,
        Some(std::f64::consts::FRAC_PI_2),
        &|labels, poses| {
            let i = labels.iter().position(|l| *l == "r_larm_4X4").unwrap();
            poses[i][120].as_mut().unwrap()[0][3] = 3e38;
        },
    );
    let (_, r) = posed(&dir, &trial);
    let w = r
        .warnings
        .iter()
        .find(|w| w.kind == WarningKind::MarkerOutlier)
        .unwrap_or_else(|| panic!("{:#?}", r.warnings));
    assert!(
        w.message
            .contains("r forearm: pose 'r_larm_4X4' has a translation beyond 100 m")
            && w.message.contains("frame 121"),
        "{}",
        w.message
    );
    assert_eq!(w.frames.unwrap().first, 121);
    let right = &r.arms[0];
    let f = |k: usize| right.loads.elbow.lab.force[k].norm();
    assert!(
        (f(120) - f(60)).abs() < 1e-3 * f(60),
        "{} vs {}",
        f(120),
        f(60)
    );
    assert!(
        right
            .loads
            .shoulder
            .lab
            .force
            .iter()
            .all(|v| v.norm() < 100.0)
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The Theia3D example (`ezc3d-testfiles/C3DRotationExample.c3d`, a Z-up lab) with the
/// guide's `[poses]` table: as it is, it is posed; with `gravity = [0, -9.81, 0]` (right
/// shoulder moment 17.7 N·m instead of 4.7) it is refused, naming the thorax pose; with
/// every `r_…` signal exchanged for its `l_…` one it is refused, naming the right upper arm.
#[test]
fn the_theia3d_example_checks_gravity_and_sides_against_its_thorax() {
    let trial =
        armdyn_testkit::shared_required().join("data/ezc3d-testfiles/C3DRotationExample.c3d");
    if !trial.is_file() {
        eprintln!("skipped: {} is not here", trial.display());
        return;
    }
    let text = "id = \"THEIA01\"\nmass_kg = 75.0\nheight_m = 1.78\nsex = \"male\"\nsides = [\"r\", \"l\"]\n#EXTRA\n[poses]\naxes = \"theia3d\"\nthorax = \"torso_4X4\"\nr_clavicle = \"r_clavicle_4X4\"\nr_upper_arm = \"r_uarm_4X4\"\nr_forearm = \"r_larm_4X4\"\nr_hand = \"r_hand_4X4\"\nl_clavicle = \"l_clavicle_4X4\"\nl_upper_arm = \"l_uarm_4X4\"\nl_forearm = \"l_larm_4X4\"\nl_hand = \"l_hand_4X4\"\n";
    let p = Path::new("theia.toml");
    let read = |t: &str| SubjectFile::from_toml(t, p).unwrap();
    let model = pose_subject(&read(text), p, &trial).unwrap();
    let r = analyze_trial(&model, &trial, &TrialOptions::default()).unwrap();
    assert!(
        !r.warnings
            .iter()
            .any(|w| w.message.contains("across the thorax")),
        "{:#?}",
        r.warnings
    );
    let e = pose_subject(
        &read(&text.replace("#EXTRA", "gravity = [0.0, -9.81, 0.0]")),
        p,
        &trial,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("theia.toml: gravity") && e.contains("from the thorax pose 'torso_4X4'"),
        "{e}"
    );
    let swapped = text
        .replace("= \"r_", "= \"TMP_")
        .replace("= \"l_", "= \"r_")
        .replace("= \"TMP_", "= \"l_");
    let e = pose_subject(&read(&swapped), p, &trial)
        .unwrap_err()
        .to_string();
    eprintln!("{e}");
    assert!(
        e.contains("theia.toml: poses.r_upper_arm")
            && e.contains("the r upper arm's pose 'l_uarm_4X4'")
            && e.contains("on the subject's left"),
        "{e}"
    );
}

/// One missing frame of every pose, twice, used to give one warning per segment and episode
/// (14 lines here); merged in the library per frame range across segments and arms (issue
/// 23), it is one warning per episode, naming every segment and pose, with the markers of
/// all; a gap of one segment alone keeps its own warning (its side and segment set).
#[test]
fn missing_poses_over_the_same_frames_are_one_warning() {
    let dir = armdyn_testkit::fresh_dir("poses-merged");
    let all = [
        "torso_4X4",
        "r_uarm_4X4",
        "r_larm_4X4",
        "r_hand_4X4",
        "l_uarm_4X4",
        "l_larm_4X4",
        "l_hand_4X4",
    ];
    let mut missing: Vec<(&str, std::ops::Range<usize>)> = Vec::new();
    for l in all {
        missing.push((l, 60..61));
        missing.push((l, 120..121));
    }
    missing.push(("r_hand_4X4", 150..153));
    let trial = write_trial(&dir, "merged.c3d", &missing, false, None);
    let (_, r) = posed(&dir, &trial);
    let gaps: Vec<_> = r
        .warnings
        .iter()
        .filter(|w| w.kind == WarningKind::GapCubicFilled)
        .collect();
    assert_eq!(gaps.len(), 3, "{gaps:#?}");
    for (w, frame) in gaps.iter().zip([61, 121]) {
        assert!(
            w.message.starts_with(
                "r thorax, upper arm, forearm, hand; l upper arm, forearm, hand: poses 'torso_4X4', 'r_uarm_4X4'"
            ) && w.message.contains(&format!("missing in frame {frame} ("))
                && w.message.contains("(1 frame: "),
            "{w}"
        );
        assert_eq!((w.side, w.segment.as_deref()), (None, None), "{w:?}");
        assert_eq!(w.markers.len(), 7, "{w:?}");
        assert_eq!(w.frames.unwrap().first, frame);
    }
    let alone = gaps[2];
    assert!(
        alone
            .message
            .starts_with("r hand: pose 'r_hand_4X4' missing in frames 151–153"),
        "{alone}"
    );
    assert_eq!(alone.segment.as_deref(), Some("hand"));
    std::fs::remove_dir_all(&dir).ok();
}

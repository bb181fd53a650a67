//! Probed landmarks (`[probing]`, conventions §4.1a): every check with the input that
//! triggers it on synthetic probing trials, and on the racing set of kineticstoolkit's data
//! folder, the agreement with kineticstoolkit's own computation (the golden output of
//! `dev/ktk_probing/ktk_probing.py`) and with the file's own reconstructed landmarks.

use armdyn::analyze::probing::{add_probed_landmarks, probe_landmark};
use armdyn::analyze::{AnalyzeError, StaticTrial, calibrate_subject};
use armdyn::kinematics::markers::MarkerData;
use armdyn::kinematics::probe::ProbeGeometry;
use armdyn::subject::SubjectFile;
use armdyn::warning::{Warning, WarningKind};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use std::path::{Path, PathBuf};

const RATE: f64 = 100.0;

/// The cluster (m) on the upper arm, in its reference pose.
fn cluster() -> Vec<Vector3<f64>> {
    vec![
        Vector3::new(0.20, 1.00, 0.30),
        Vector3::new(0.26, 1.01, 0.30),
        Vector3::new(0.21, 1.06, 0.31),
    ]
}

/// The static window: the cluster still, 20 frames.
fn static_window() -> MarkerData {
    MarkerData {
        source: PathBuf::from("static.trc"),
        rate_hz: RATE,
        first_frame: 1,
        offset: 0,
        start_s: 0.0,
        labels: vec!["A1".into(), "A2".into(), "A3".into()],
        positions: cluster().into_iter().map(|p| vec![p; 20]).collect(),
        warnings: Vec::new(),
        vertical_hint: None,
    }
}

/// How the synthetic probing trial goes wrong.
#[derive(Default, Clone, Copy)]
struct Defect {
    /// The tip drifts this far (m) along X of the cluster over the whole trial.
    drift_m: f64,
    /// One probe marker jitters by ± this (m), alternating frames.
    jitter_m: f64,
}

/// A probing trial of 100 frames: the arm turns and moves, the probe's tip rests on
/// `landmark` (in the cluster's reference coordinates) with the defect.
fn probing_trial(dir: &Path, landmark: Vector3<f64>, d: Defect) -> PathBuf {
    let probe = ProbeGeometry::preset("ktk-racing").unwrap();
    let reference = cluster();
    let n = 100;
    let mut labels: Vec<String> = vec!["A1".into(), "A2".into(), "A3".into()];
    labels.extend(probe.labels.iter().cloned());
    let mut pos = vec![Vec::with_capacity(n); labels.len()];
    for k in 0..n {
        let a = k as f64 / n as f64;
        let rc: Matrix3<f64> =
            Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.2, 1.0, 0.1)), 0.6 * a)
                .into_inner();
        let tc = Vector3::new(0.05 * a, 0.02 * a, -0.03 * a);
        for (j, p) in reference.iter().enumerate() {
            pos[j].push(rc * p + tc);
        }
        let tip_ref = landmark + Vector3::new(d.drift_m * a, 0.0, 0.0);
        let tip = rc * tip_ref + tc;
        let rp: Matrix3<f64> =
            Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(1.0, 0.3, -0.2)), 1.0 + a)
                .into_inner();
        for (j, q) in probe.points.iter().enumerate() {
            let jitter = if j == 0 {
                Vector3::new(0.0, 0.0, if k % 2 == 0 { d.jitter_m } else { -d.jitter_m })
            } else {
                Vector3::zeros()
            };
            pos[3 + j].push(rp * q + tip + jitter);
        }
    }
    let path = dir.join("probing_em.trc");
    armdyn_testkit::write_trc(&path, RATE, &labels, &pos);
    path
}

fn subject(dir: &Path, extra: &str) -> (SubjectFile, PathBuf) {
    let text = format!(
        "id = \"S\"\nmass_kg = 70\nheight_m = 1.75\nsex = \"male\"\n[labels]\nRUA1 = \"A1\"\nRUA2 = \"A2\"\nRUA3 = \"A3\"\n[probing]\n{extra}\n[probing.landmarks]\nREM = \"probing_em.trc\"\n"
    );
    let path = dir.join("subject.toml");
    std::fs::write(&path, &text).unwrap();
    (SubjectFile::read(&path).unwrap(), path)
}

const LANDMARK: Vector3<f64> = Vector3::new(0.23, 0.70, 0.28);

fn run(d: Defect, extra: &str) -> (Result<Vector3<f64>, AnalyzeError>, Vec<Warning>) {
    let dir = tempfile::tempdir().unwrap();
    probing_trial(dir.path(), LANDMARK, d);
    let (s, path) = subject(dir.path(), extra);
    let mut w = Vec::new();
    let r = probe_landmark(&s, &path, "REM", &static_window(), &mut w).map(|p| p.position_m);
    (r, w)
}

fn drift(m: f64) -> Defect {
    Defect {
        drift_m: m,
        ..Default::default()
    }
}

fn kinds(w: &[Warning]) -> Vec<WarningKind> {
    w.iter().map(|w| w.kind).collect()
}

/// A clean probing trial: the landmark to rounding, only the calibration note (with the
/// still part's frames), no warning.
#[test]
fn a_clean_probing_trial_gives_the_landmark() {
    let (r, w) = run(Defect::default(), "probe = \"ktk-racing\"");
    let p = r.unwrap();
    assert!((p - LANDMARK).norm() < 1e-9, "{p}");
    assert_eq!(kinds(&w), vec![WarningKind::Calibration], "{w:#?}");
    assert!(w[0].message.contains("frames 1–100"), "{}", w[0].message);
}

/// A tip that slides 10 mm over the trial (5 mm in any 0.5 s): warned, with the still part's
/// frames; its mean is the landmark's estimate (within the drift).
#[test]
fn a_sliding_tip_is_warned() {
    let (r, w) = run(drift(0.010), "probe = \"ktk-racing\"");
    let p = r.unwrap();
    assert!((p - LANDMARK).norm() < 0.010, "{p}");
    let t = w
        .iter()
        .find(|w| w.kind == WarningKind::ProbeTipMotion)
        .unwrap_or_else(|| panic!("{w:#?}"));
    assert!(t.frames.is_some() && t.message.contains("REM"), "{t:?}");
    // Below the threshold, silent.
    let (_, w) = run(
        drift(0.010),
        "probe = \"ktk-racing\"\nmax_tip_motion_mm = 4.0",
    );
    assert!(!kinds(&w).contains(&WarningKind::ProbeTipMotion), "{w:#?}");
}

/// A tip that never rests (200 mm over the trial) is an error naming the file and the frames.
#[test]
fn a_tip_that_never_rests_is_an_error() {
    let (r, _) = run(drift(0.200), "probe = \"ktk-racing\"");
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("probing_em.trc") && e.contains("never rests") && e.contains("frames"),
        "{e}"
    );
}

/// A jittering probe marker: the probe fit's residual is warned.
#[test]
fn a_poor_probe_fit_is_warned() {
    let (r, w) = run(
        Defect {
            jitter_m: 0.005,
            ..Default::default()
        },
        "probe = \"ktk-racing\"",
    );
    r.unwrap();
    let f = w
        .iter()
        .find(|w| w.kind == WarningKind::ProbeFitResidual)
        .unwrap_or_else(|| panic!("{w:#?}"));
    assert!(f.message.contains("probe's markers"), "{}", f.message);
}

/// A geometry that is not the probe's (here 1.5 times too large) is an error.
#[test]
fn a_wrong_probe_geometry_is_an_error() {
    let probe = ProbeGeometry::preset("ktk-racing").unwrap();
    let mut extra = String::from("[probing.probe_markers]\n");
    for (l, p) in probe.labels.iter().zip(&probe.points) {
        let p = p * 1.5;
        extra += &format!("{l} = [{}, {}, {}]\n", p.x, p.y, p.z);
    }
    let (r, _) = run(Defect::default(), &extra);
    let e = r.unwrap_err().to_string();
    assert!(e.contains("not this probe's"), "{e}");
    // The exact geometry given as probe_markers is the preset's.
    let mut exact = String::from("[probing.probe_markers]\n");
    for (l, p) in probe.labels.iter().zip(&probe.points) {
        exact += &format!("{l} = [{}, {}, {}]\n", p.x, p.y, p.z);
    }
    let (r, _) = run(Defect::default(), &exact);
    assert!((r.unwrap() - LANDMARK).norm() < 1e-9);
}

/// A probing trial without the probe's markers, or without the cluster, is an error.
#[test]
fn missing_probe_or_cluster_markers_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    probing_trial(dir.path(), LANDMARK, Defect::default());
    let (mut s, path) = subject(dir.path(), "probe = \"ktk-racing\"");
    let mut w = Vec::new();
    // The cluster: two of its markers mapped to labels the trial does not hold.
    s.labels.insert("RUA2".into(), "B2".into());
    s.labels.insert("RUA3".into(), "B3".into());
    let e = probe_landmark(&s, &path, "REM", &static_window(), &mut w)
        .unwrap_err()
        .to_string();
    assert!(e.contains("1 cluster markers (RUA1)"), "{e}");
    // The probe: a probe whose labels are not in the trial.
    let (s, path) = subject(
        dir.path(),
        "[probing.probe_markers]\nP1 = [0.0, 0.01, 0.1]\nP2 = [0.0, -0.01, 0.1]\nP3 = [0.0, 0.0, 0.15]",
    );
    let e = probe_landmark(&s, &path, "REM", &static_window(), &mut w)
        .unwrap_err()
        .to_string();
    assert!(e.contains("P1, P2, P3 are not in this trial"), "{e}");
}

/// A static trial that has its own marker for the probed landmark is refused (which one to
/// take is a guess).
#[test]
fn a_landmark_in_both_the_static_trial_and_probing_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    probing_trial(dir.path(), LANDMARK, Defect::default());
    let (s, path) = subject(dir.path(), "probe = \"ktk-racing\"");
    let mut st = static_window();
    st.labels.push("REM".into());
    st.positions.push(vec![LANDMARK; 20]);
    let e = add_probed_landmarks(&s, &path, &mut st, &mut Vec::new())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("probing.landmarks.REM") && e.contains("not both"),
        "{e}"
    );
    // Without it, the landmark is added under its canonical name, reconstructed in every
    // frame of the window.
    let mut st = static_window();
    let p = add_probed_landmarks(&s, &path, &mut st, &mut Vec::new()).unwrap();
    assert_eq!(p.len(), 1);
    let i = st.labels.iter().position(|l| l == "REM").unwrap();
    assert_eq!(st.positions[i].len(), 20);
    assert!(st.positions[i].iter().all(|q| (q - LANDMARK).norm() < 1e-9));
}

/// The subject file's `[probing]` checks, each with the input that triggers it.
#[test]
fn probing_tables_are_checked() {
    let base = "id = \"S\"\nmass_kg = 70\nheight_m = 1.75\nsex = \"male\"\n";
    let check = |body: &str| -> String {
        let s: SubjectFile = toml::from_str(&format!("{base}{body}")).unwrap();
        s.validate(Path::new("s.toml"))
            .map(|_| String::new())
            .unwrap_or_else(|e| e.to_string())
    };
    let lm = "[probing.landmarks]\nREM = \"p.c3d\"\n";
    assert_eq!(
        check(&format!("[probing]\nprobe = \"ktk-racing\"\n{lm}")),
        ""
    );
    for (body, wanted) in [
        (
            format!("[probing]\n{lm}"),
            "s.toml: probing: name the probe",
        ),
        (
            format!("[probing]\nprobe = \"nope\"\n{lm}"),
            "probing.probe: unknown probe 'nope' (known: ktk-racing)",
        ),
        (
            format!(
                "[probing]\nprobe = \"ktk-racing\"\n[probing.probe_markers]\nP1 = [0.0, 0.0, 0.1]\n{lm}"
            ),
            "not both",
        ),
        (
            format!(
                "[probing.probe_markers]\nP1 = [0.0, 0.0, 86.4]\nP2 = [0.0, 15.8, 86.4]\nP3 = [0.0, 16.0, 130.9]\n{lm}"
            ),
            "probing.probe_markers.P1: 86.4 m from the tip: metres are expected",
        ),
        (
            format!("[probing.probe_markers]\nP1 = [0.0, 0.0, 0.1]\nP2 = [0.0, 0.01, 0.1]\n{lm}"),
            "a probe needs at least 3",
        ),
        (
            "[probing]\nprobe = \"ktk-racing\"\n[probing.landmarks]\nRUA1 = \"p.c3d\"\n".into(),
            "probing.landmarks.RUA1: 'RUA1' is not a landmark of the model",
        ),
        (
            "[probing]\nprobe = \"ktk-racing\"\n[probing.landmarks]\nLEM = \"p.c3d\"\n".into(),
            "probing.landmarks.LEM: side 'l' is not analysed",
        ),
        (
            format!("[labels]\nREM = \"EPICm\"\n[probing]\nprobe = \"ktk-racing\"\n{lm}"),
            "probing.landmarks.REM: REM is also mapped in [labels]",
        ),
        (
            format!("[probing]\nprobe = \"ktk-racing\"\nwindow_s = 0\n{lm}"),
            "probing.window_s: 0 must be a finite positive number",
        ),
    ] {
        let e = check(&body);
        assert!(e.contains(wanted), "{body}\n→ {e}");
    }
}

// ---- The racing set of kineticstoolkit's data folder ----

/// The racing subject file with the four probed landmarks of kineticstoolkit's tutorial
/// (`dev/ktk_probing/racing.toml`), unfiltered as kineticstoolkit computes.
fn racing_subject(dir: &Path, data: &Path) -> PathBuf {
    let text = include_str!("../../dev/ktk_probing/racing.toml")
        .replace("DATA_DIR", &data.display().to_string())
        .replace("#PROCESSING", "[processing]\nlowpass_hz = 0");
    let path = dir.join("racing.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn golden() -> serde_json::Value {
    armdyn_testkit::read_json(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/dev/ktk_probing/ktk_probing.json"
    ))
}

/// The point `p` (lab) in the frame of three markers: origin the first, X towards the
/// second, XY-plane through the third (kineticstoolkit's `create_cluster` frame), mm.
fn in_frame_mm(m: &[Vector3<f64>], p: &Vector3<f64>) -> Vector3<f64> {
    let x = (m[1] - m[0]).normalize();
    let z = x.cross(&(m[2] - m[0])).normalize();
    let y = z.cross(&x);
    let r = Matrix3::from_columns(&[x, y, z]);
    r.transpose() * (p - m[0]) * 1000.0
}

/// The probed landmarks against kineticstoolkit's (each in its cluster's frame), and against
/// the file's own reconstructed landmarks in the full trial (reconstructed by armdyn from the
/// cluster, frame by frame).
#[test]
fn racing_probed_landmarks_agree_with_kineticstoolkit_and_the_file() {
    let (Some(st), Some(full)) = (
        armdyn_testkit::data("kineticstoolkit/kinematics_racing_static.c3d"),
        armdyn_testkit::data("kineticstoolkit/kinematics_racing_full.c3d"),
    ) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let path = racing_subject(dir.path(), st.parent().unwrap());
    let subject = SubjectFile::read(&path).unwrap();
    let model = calibrate_subject(&subject, &path, &StaticTrial::file(&st)).unwrap();
    let g = golden();
    let full = MarkerData::read(&full, None).unwrap();
    let names = [
        ("RGH", "AcromionR"),
        ("REM", "MedialEpicondyleR"),
        ("RRS", "RadialStyloidR"),
        ("RUS", "UlnarStyloidR"),
    ];
    let (mut worst, mut worst_file, mut tutorial_mm) = (0.0f64, 0.0f64, Vec::new());
    for (name, ktk) in names {
        let p = model.probed.iter().find(|p| p.name == name).unwrap();
        let ours = in_frame_mm(&p.cluster_reference, &p.position_m);
        let get = |key: &str| -> Vector3<f64> {
            let v: Vec<f64> = g["landmarks"][ktk][key]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            Vector3::from_column_slice(&v)
        };
        let same_cluster = (ours - get("local_mm_three_marker_cluster")).norm();
        let tutorial = (ours - get("local_mm")).norm();
        // The file's own landmark against armdyn's, reconstructed in the full trial.
        let observed: Vec<&[Vector3<f64>]> = p
            .cluster
            .iter()
            .map(|c| full.positions[full.find(c, &subject.labels).unwrap()].as_slice())
            .collect();
        let back =
            armdyn::kinematics::probe::reconstruct(&p.position_m, &p.cluster_reference, &observed);
        let file = &full.positions[full.find(ktk, &Default::default()).unwrap()];
        let (sq, n) = back
            .iter()
            .zip(file)
            .filter(|(a, b)| a.x.is_finite() && b.x.is_finite())
            .fold((0.0, 0), |(s, n), (a, b)| {
                (s + (a - b).norm_squared(), n + 1)
            });
        let rms_file = (sq / n as f64).sqrt() * 1000.0;
        eprintln!(
            "{name}: {ours:.2?} mm; |Δ| to ktk with the same cluster {same_cluster:.3} mm, to ktk's tutorial clusters {tutorial:.2} mm; to the file's {ktk}: RMS {rms_file:.3} mm over {n} frames"
        );
        worst = worst.max(same_cluster);
        worst_file = worst_file.max(rms_file);
        tutorial_mm.push(tutorial);
    }
    assert!(worst < TOL_KTK_MM, "{worst:.3} mm from kineticstoolkit's");
    assert!(
        worst_file < TOL_FILE_MM,
        "{worst_file:.3} mm RMS from the file's"
    );
    // With the tutorial's upper-arm cluster (ArmR1-3 and the lateral epicondyle's skin
    // marker) kineticstoolkit's acromion and medial epicondyle move by the epicondyle
    // marker's slide between the static and the probing trials; the forearm's are the same.
    for (d, range) in tutorial_mm.iter().zip(TUTORIAL_MM) {
        assert!(range.contains(d), "{tutorial_mm:.2?}");
    }
}

/// armdyn's probed landmarks against kineticstoolkit's with the same clusters, mm. Measured
/// 0.022 (RGH), 0.007 (REM), 0.73 (RRS), 0.46 (RUS): kineticstoolkit averages the tip over
/// every frame of the probing trial, armdyn over its still part (RRS: frames 15–76, the tip
/// slides beyond 2 mm outside them), and kineticstoolkit's cluster geometry is the mean over
/// the whole static trial, armdyn's over its stillest second.
const TOL_KTK_MM: f64 = 1.0;
/// Against the file's own reconstructed landmarks, RMS over the full trial, mm. Measured
/// 0.000 (RGH, REM), 0.54 (RRS), 0.003 (RUS): the file's landmarks come from the same
/// probing trials through the same three-marker clusters.
const TOL_FILE_MM: f64 = 0.75;
/// The distance to kineticstoolkit's tutorial, whose upper-arm cluster includes the lateral
/// epicondyle's skin marker, per landmark RGH, REM, RRS, RUS, mm. Measured 16.34, 34.22,
/// 0.73, 0.46: that marker slides on the elbow (12 mm RMS, 25 mm at most relative to ArmR1–3
/// over the full trial), so the tutorial's upper-arm landmarks move with it between the
/// static and the probing trials.
const TUTORIAL_MM: [std::ops::Range<f64>; 4] = [15.0..18.0, 32.0..36.0, 0.0..1.0, 0.0..1.0];

/// The racing set with a probing trial in the wrong place: the radial and ulnar styloids'
/// trials exchanged (the forearm turned 180°) are refused, naming both landmarks and trials;
/// the shoulder landmark taken from the radial styloid's trial (elbow flexion 269°) is
/// refused, naming it and its trial. The set as it is calibrates (its landmarks against
/// kineticstoolkit's: `racing_probed_landmarks_agree_with_kineticstoolkit_and_the_file`).
#[test]
fn racing_landmarks_from_the_wrong_probing_trial_are_refused() {
    let Some(st) = armdyn_testkit::data("kineticstoolkit/kinematics_racing_static.c3d") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let path = racing_subject(dir.path(), st.parent().unwrap());
    let text = std::fs::read_to_string(&path).unwrap();
    let calibrate = |text: &str| {
        std::fs::write(&path, text).unwrap();
        let s = SubjectFile::read(&path).unwrap();
        calibrate_subject(&s, &path, &StaticTrial::file(&st)).map(|_| ())
    };
    calibrate(&text).unwrap();
    let swapped = text
        .replace("probing_radial_styloid_R", "SWAP")
        .replace("probing_ulnar_styloid_R", "probing_radial_styloid_R")
        .replace("SWAP", "probing_ulnar_styloid_R");
    let e = calibrate(&swapped).unwrap_err().to_string();
    eprintln!("{e}");
    assert!(
        e.contains("racing.toml: probing.landmarks.RRS")
            && e.contains("radial styloid RRS (probed in")
            && e.contains("kinematics_racing_probing_ulnar_styloid_R.c3d)")
            && e.contains("ulnar styloid RUS (probed in")
            && e.contains("kinematics_racing_probing_radial_styloid_R.c3d)")
            && e.contains("exchanged"),
        "{e}"
    );
    let wrong = text.replace("probing_acromion_R", "probing_radial_styloid_R");
    let e = calibrate(&wrong).unwrap_err().to_string();
    eprintln!("{e}");
    assert!(
        e.contains("racing.toml: probing.landmarks.RGH")
            && e.contains("shoulder landmark RGH (probed in")
            && e.contains("kinematics_racing_probing_radial_styloid_R.c3d)"),
        "{e}"
    );
    // The medial epicondyle and a styloid taken from other landmarks' trials.
    for (from, to, name, what) in [
        (
            "probing_medial_epicondyle_R",
            "probing_ulnar_styloid_R",
            "REM",
            "epicondyle REM",
        ),
        (
            "probing_ulnar_styloid_R",
            "probing_medial_epicondyle_R",
            "RUS",
            "styloid RUS",
        ),
    ] {
        let wrong = text.replacen(from, to, 1);
        let e = calibrate(&wrong).unwrap_err().to_string();
        eprintln!("{e}");
        assert!(
            e.contains(&format!("racing.toml: probing.landmarks.{name}"))
                && e.contains(&format!("{what} (probed in"))
                && e.contains(&format!("kinematics_racing_{to}.c3d)")),
            "{e}"
        );
    }
}

/// The racing set mirrored through x = 0 into a left arm (the probe's geometry mirrored in
/// `[probing.probe_markers]`): the left arm calibrates, its probed landmarks the mirror
/// images of the right's, and the checks of the probed places hold for the left side; its
/// styloid trials exchanged are refused as the right's are.
#[test]
fn a_mirrored_left_probing_set_calibrates_and_its_exchanged_styloids_are_refused() {
    let Some(st) = armdyn_testkit::data("kineticstoolkit/kinematics_racing_static.c3d") else {
        return;
    };
    let data = st.parent().unwrap();
    let dir = tempfile::tempdir().unwrap();
    // The right set's landmarks, and a thorax for the left arm's reflection (the set has
    // none): upright (the lab's +Y), its right along the elbow's EM → EL, its midline 0.18 m
    // medial of the shoulder landmark.
    let rpath = racing_subject(dir.path(), data);
    let right = calibrate_subject(
        &SubjectFile::read(&rpath).unwrap(),
        &rpath,
        &StaticTrial::file(&st),
    )
    .unwrap();
    let probed = |n: &str| {
        right
            .probed
            .iter()
            .find(|p| p.name == n)
            .unwrap()
            .position_m
    };
    let static_r = MarkerData::read(&st, None).unwrap();
    let el = static_r
        .mean(
            static_r
                .find("LateralEpicondyleR", &Default::default())
                .unwrap(),
        )
        .unwrap();
    let up = Vector3::y();
    let lateral = el - probed("REM");
    let r = (lateral - up * lateral.dot(&up)).normalize();
    let anterior = up.cross(&r);
    let ij = probed("RGH") - 0.18 * r;
    let thorax = [
        ("IJ", ij),
        ("PX", ij - 0.18 * up + 0.03 * anterior),
        ("C7", ij + 0.06 * up - 0.12 * anterior),
        ("T8", ij - 0.14 * up - 0.14 * anterior),
    ];
    let mirror = |name: &str, extra: &[(&str, Vector3<f64>)]| {
        let mut m = MarkerData::read(&data.join(name), None).unwrap();
        let n = m.frame_count();
        for (l, p) in extra {
            m.labels.push(l.to_string());
            m.positions.push(vec![*p; n]);
        }
        let pos: Vec<Vec<Vector3<f64>>> = m
            .positions
            .iter()
            .map(|p| p.iter().map(|v| Vector3::new(-v.x, v.y, v.z)).collect())
            .collect();
        let out = dir.path().join(name.replace(".c3d", "_mirrored.trc"));
        armdyn_testkit::write_trc(&out, m.rate_hz, &m.labels, &pos);
        out
    };
    let static_l = mirror("kinematics_racing_static.c3d", &thorax);
    let trial = |what: &str| {
        mirror(&format!("kinematics_racing_probing_{what}_R.c3d"), &[])
            .display()
            .to_string()
    };
    let probe: String = ProbeGeometry::preset("ktk-racing")
        .map(|g| {
            g.labels
                .iter()
                .zip(&g.points)
                .map(|(l, p)| format!("{l} = [{}, {}, {}]\n", -p.x, p.y, p.z))
                .collect()
        })
        .unwrap();
    let (gh, em, rs, us) = (
        trial("acromion"),
        trial("medial_epicondyle"),
        trial("radial_styloid"),
        trial("ulnar_styloid"),
    );
    let text = |rs: &str, us: &str| {
        format!(
            "id = \"L\"\nmass_kg = 65\nheight_m = 1.75\nsex = \"male\"\nsides = [\"l\"]\ngravity = [0.0, -9.81, 0.0]\n[labels]\nLEL = \"LateralEpicondyleR\"\nLUA1 = \"ArmR1\"\nLUA2 = \"ArmR2\"\nLUA3 = \"ArmR3\"\nLFA1 = \"ForearmR1\"\nLFA2 = \"ForearmR2\"\nLFA3 = \"ForearmR3\"\n[probing.probe_markers]\n{probe}[probing.landmarks]\nLGH = \"{gh}\"\nLEM = \"{em}\"\nLRS = \"{rs}\"\nLUS = \"{us}\"\n"
        )
    };
    let path = dir.path().join("left.toml");
    let calibrate = |t: String| {
        std::fs::write(&path, t).unwrap();
        let s = SubjectFile::read(&path).unwrap();
        calibrate_subject(&s, &path, &StaticTrial::file(&static_l))
    };
    let model = calibrate(text(&rs, &us)).unwrap();
    // The right set's landmarks, mirrored.
    for (l, r) in ["LGH", "LEM", "LRS", "LUS"]
        .iter()
        .zip(["RGH", "REM", "RRS", "RUS"])
    {
        let pl = model.probed.iter().find(|p| p.name == *l).unwrap();
        let pr = right.probed.iter().find(|p| p.name == r).unwrap();
        let mirrored = Vector3::new(-pr.position_m.x, pr.position_m.y, pr.position_m.z);
        // TRC text keeps about 1e-6 m.
        assert!(
            (pl.position_m - mirrored).norm() < 1e-4,
            "{l}: {} vs {mirrored}",
            pl.position_m
        );
    }
    let e = calibrate(text(&us, &rs)).unwrap_err().to_string();
    assert!(
        e.contains("left.toml: probing.landmarks.LRS")
            && e.contains("l forearm: the radial styloid LRS")
            && e.contains("exchanged"),
        "{e}"
    );
}

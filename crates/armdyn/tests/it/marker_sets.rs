//! Issue 23, the next lab's recording, on the virtual lab (whose truth is known): the thorax
//! from the landmarks a set has (ISB's four, or IJ, C7 and the acromia), the missing thorax
//! landmarks named exactly, the left arm's need of a thorax named as such, one label in two
//! roles, and a lab's own label written where a model name belongs.

use armdyn::analyze::{
    AnalyzeError, StaticTrial, SubjectModel, TrialOptions, analyze_data, calibrate_subject,
};
use armdyn::kinematics::KinematicsError;
use armdyn::kinematics::markers::MarkerData;
use armdyn::subject::SubjectFile;
use armdyn::synth::{SynthConfig, VirtualLab, virtual_lab};
use nalgebra::Vector3;
use std::path::Path;

fn lab() -> VirtualLab {
    let cfg: SynthConfig = toml::from_str(
        r#"
duration_s = 3.0
marker_noise_mm = 0.3
seed = 5
[subject]
id = "S"
mass_kg = 30
height_m = 1.35
sex = "male"
[shoulder]
fe = { kind = "minimum-jerk", from_deg = 0, to_deg = 90, duration_s = 1.5, start_s = 0.5, return_s = 2.5 }
"#,
    )
    .unwrap();
    virtual_lab(&cfg, Path::new("<test>")).unwrap()
}

fn model(subject: &SubjectFile, s: &MarkerData) -> Result<SubjectModel, AnalyzeError> {
    calibrate_subject(subject, Path::new("subject.toml"), &StaticTrial::data(s))
}

/// `name`'s trajectory left empty (never visible).
fn hide(s: &mut MarkerData, name: &str) {
    let i = s.find(name, &Default::default()).unwrap();
    s.positions[i].fill(Vector3::repeat(f64::NAN));
}

/// The static trial with a left acromion `LAC`: the right one reflected through the thorax's
/// sagittal plane.
fn with_left_acromion(lab: &VirtualLab) -> MarkerData {
    let m = model(&lab.subject, &lab.static_markers).unwrap();
    let f = m.calibrations[0].thorax.as_ref().unwrap().static_frame;
    let (o, z) = (f.origin, f.rotation.column(2).into_owned());
    let mut s = lab.static_markers.clone();
    let i = s.find("RAC", &Default::default()).unwrap();
    let left: Vec<Vector3<f64>> = s.positions[i]
        .iter()
        .map(|p| p - 2.0 * (p - o).dot(&z) * z)
        .collect();
    s.labels.push("LAC".into());
    s.positions.push(left);
    s
}

fn messages(m: &SubjectModel) -> Vec<String> {
    m.warnings.iter().map(|w| w.message.clone()).collect()
}

/// Three of ISB's four thorax landmarks: the right arm runs without a thorax and the warning
/// names the one missing (not "no thorax landmarks (IJ, PX, C7, T8)"); all four: no such
/// warning.
#[test]
fn the_missing_thorax_landmarks_are_named_exactly() {
    let lab = lab();
    let full = model(&lab.subject, &lab.static_markers).unwrap();
    assert!(full.calibrations[0].thorax.is_some());
    assert!(
        !messages(&full).iter().any(|m| m.contains("no thorax")),
        "{:#?}",
        full.warnings
    );
    let mut s = lab.static_markers.clone();
    hide(&mut s, "PX");
    let m = model(&lab.subject, &s).unwrap();
    assert!(m.calibrations[0].thorax.is_none());
    let w = messages(&m)
        .into_iter()
        .find(|w| w.contains("no thorax landmarks"))
        .unwrap_or_else(|| panic!("{:#?}", m.warnings));
    assert!(
        w.contains("no thorax landmarks: PX (or, with IJ and C7, both acromia: LAC (or LGH) missing) missing from the static trial"),
        "{w}"
    );
    assert!(!w.contains("IJ, PX, C7, T8"), "{w}");
}

/// The left arm is mirrored through the thorax's sagittal plane: without a thorax it is
/// refused, and the message says so (not "landmark IJ … missing"), naming the landmarks
/// missing; the same left arm with its thorax is calibrated.
#[test]
fn a_left_arm_without_a_thorax_is_refused_for_its_mirror() {
    let lab = lab();
    let m = model(&lab.subject, &lab.static_markers).unwrap();
    let f = m.calibrations[0].thorax.as_ref().unwrap().static_frame;
    let (o, z) = (f.origin, f.rotation.column(2).into_owned());
    // The whole static trial reflected, the arm's labels R… → L…: a left arm.
    let mut s = lab.static_markers.clone();
    for p in s.positions.iter_mut().flatten() {
        *p -= 2.0 * (*p - o).dot(&z) * z;
    }
    for l in s.labels.iter_mut() {
        if let Some(rest) = l.strip_prefix('R') {
            *l = format!("L{rest}");
        }
    }
    let mut subject = lab.subject.clone();
    subject.sides = vec![armdyn::model::Side::Left];
    subject.sensor = None;
    let left = model(&subject, &s).unwrap();
    assert!(left.calibrations[0].mirror.is_some());
    hide(&mut s, "T8");
    hide(&mut s, "IJ");
    let e = model(&subject, &s).unwrap_err();
    assert!(
        matches!(
            &e,
            AnalyzeError::Kinematics(KinematicsError::NoThoraxToMirror { missing, .. })
                if missing == "IJ, T8"
        ),
        "{e:?}"
    );
    let text = e.to_string();
    assert!(
        text.contains("the left arm is mirrored into a right-equivalent arm through the thorax's sagittal plane, and there is no thorax: IJ, T8 missing")
            && text.contains("sides = [\"r\"]"),
        "{text}"
    );
}

/// Without PX and T8, IJ, C7 and both acromia give the thorax (Z along the acromia, its long
/// axis normal to C7–IJ), said in a warning; the trial is analysed with shoulder angles.
/// Without the left acromion there is no thorax, and the warning names what is missing.
#[test]
fn a_thorax_from_ij_c7_and_the_acromia() {
    let lab = lab();
    let isb = model(&lab.subject, &lab.static_markers).unwrap();
    let isb_frame = isb.calibrations[0].thorax.as_ref().unwrap().static_frame;
    let mut s = with_left_acromion(&lab);
    hide(&mut s, "PX");
    hide(&mut s, "T8");
    let m = model(&lab.subject, &s).unwrap();
    let t = m.calibrations[0]
        .thorax
        .as_ref()
        .unwrap_or_else(|| panic!("{:#?}", m.warnings));
    let w = messages(&m)
        .into_iter()
        .find(|w| w.contains("no PX/T8"))
        .unwrap_or_else(|| panic!("{:#?}", m.warnings));
    assert!(
        w.contains("defined from IJ, C7 and the acromia RAC and LAC")
            && w.contains("axial rotation"),
        "{w}"
    );
    // The acromia are symmetric about ISB's sagittal plane: the same Z; the long axis is
    // normal to C7–IJ, so the frames differ by a rotation about Z only.
    let (zi, za) = (
        isb_frame.rotation.column(2).into_owned(),
        t.static_frame.rotation.column(2).into_owned(),
    );
    assert!(
        zi.angle(&za).to_degrees() < 0.5,
        "{}",
        zi.angle(&za).to_degrees()
    );
    let ij = s.mean(s.find("IJ", &Default::default()).unwrap()).unwrap();
    let c7 = s.mean(s.find("C7", &Default::default()).unwrap()).unwrap();
    let y = t.static_frame.rotation.column(1).into_owned();
    assert!(y.dot(&(ij - c7)).abs() < 1e-9);
    assert!(t.markers.contains(&"RAC".to_string()) && t.markers.contains(&"LAC".to_string()));
    let r = analyze_data(
        &m,
        &lab.dynamic_markers,
        &lab.analogs,
        &TrialOptions::default(),
    )
    .unwrap();
    let shoulder = r.arms[0]
        .shoulder
        .as_ref()
        .expect("shoulder angles relative to the thorax");
    assert!(
        shoulder
            .angles
            .iter()
            .all(|a| a.iter().all(|v| v.is_finite()))
    );
    // The valid neighbour's neighbour: no left acromion, no thorax, and why.
    let mut s = lab.static_markers.clone();
    hide(&mut s, "PX");
    hide(&mut s, "T8");
    let m = model(&lab.subject, &s).unwrap();
    assert!(m.calibrations[0].thorax.is_none());
    assert!(
        messages(&m).iter().any(|w| w.contains(
            "no thorax landmarks: PX, T8 (or, with IJ and C7, both acromia: LAC (or LGH) missing)"
        )),
        "{:#?}",
        m.warnings
    );
}

/// One label as a landmark and a tracking marker (Rancho's RTB: the shoulder centre's
/// stand-in and an upper-arm marker) is taken; one label as two landmarks, or as two tracking
/// markers, is still refused.
#[test]
fn one_label_in_a_landmark_and_a_tracking_role() {
    let lab = lab();
    let mut s = lab.static_markers.clone();
    let i = s.find("RUA1", &Default::default()).unwrap();
    s.labels[i] = "RTB".into();
    let mut subject = lab.subject.clone();
    subject.labels.insert("RUA1".into(), "RTB".into());
    let one = model(&subject, &s).unwrap();
    subject.labels.insert("RGH".into(), "RTB".into());
    let both = model(&subject, &s).unwrap_or_else(|e| panic!("{e}"));
    let (ua1, ua2) = (
        &one.calibrations[0].upper_arm,
        &both.calibrations[0].upper_arm,
    );
    assert!(
        ua2.markers.contains(&"RUA1".to_string()),
        "{:?}",
        ua2.markers
    );
    assert_eq!(ua1.markers, ua2.markers);
    // The shoulder centre is now the marker: the upper arm runs from it.
    let rtb = s.mean(i).unwrap();
    let gh = ua2.static_frame.origin;
    let ejc_to_gh = both.calibrations[0].upper_arm_length_m;
    let el = s.mean(s.find("REL", &Default::default()).unwrap()).unwrap();
    let em = s.mean(s.find("REM", &Default::default()).unwrap()).unwrap();
    assert!(((rtb - (el + em) / 2.0).norm() - ejc_to_gh).abs() < 1e-9);
    assert!((gh - rtb).norm() < 1e-9, "{gh} {rtb}");
    for (a, b) in [("RUA2", "RUA1"), ("REM", "RGH")] {
        let mut bad = subject.clone();
        bad.labels.insert(a.into(), "RTB".into());
        if a == "REM" {
            bad.labels.remove("RUA1");
        }
        let e = model(&bad, &s).unwrap_err().to_string();
        assert!(
            e.contains("label 'RTB' is also given to")
                && e.contains(b)
                && e.contains("(or one landmark and one tracking marker)"),
            "{a}: {e}"
        );
    }
}

/// A lab's label written as the model's name: the marker sets say which name it is.
#[test]
fn a_labs_label_as_a_key_is_answered_with_its_model_name() {
    let lab = lab();
    let mut subject = lab.subject.clone();
    subject.labels.insert("RLEL".into(), "REL".into());
    let e = model(&subject, &lab.static_markers)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("labels.RLEL")
            && e.contains(
                "a label of the rajagopal marker set, where it is REL: write REL = \"RLEL\""
            ),
        "{e}"
    );
    let mut subject = lab.subject.clone();
    subject.labels.insert("RGHH".into(), "RGH".into());
    let e = model(&subject, &lab.static_markers)
        .unwrap_err()
        .to_string();
    assert!(e.contains("did you mean 'RGH'"), "{e}");
}

/// The subject file's `[marker_set]` is checked as the built-in tables are.
#[test]
fn a_subject_files_marker_set_is_checked() {
    let base = "id = \"S\"\nmass_kg = 30.0\nheight_m = 1.35\nsex = \"male\"\n";
    let good = format!(
        "{base}[marker_set]\nname = \"ours\"\n[[marker_set.marker]]\nlabel = \"RTB\"\nleft = \"LTB\"\nlandmark = \"GH\"\ntracking = \"upper_arm\"\n"
    );
    let s = SubjectFile::from_toml(&good, Path::new("s.toml")).unwrap();
    s.validate(Path::new("s.toml")).unwrap();
    assert_eq!(s.marker_set.as_ref().unwrap().markers.len(), 1);
    let bad = good.replace("\"GH\"", "\"GHJ\"");
    let e = SubjectFile::from_toml(&bad, Path::new("s.toml"))
        .and_then(|s| s.validate(Path::new("s.toml")).map(|_| s))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("marker_set.marker[0].landmark") && e.contains("'GHJ' is not a landmark"),
        "{e}"
    );
}

/// Plug-in Gait's thorax markers (CLAV, STRN, C7, T10) in an isb-clusters recording: `init`
/// reads them from the Plug-in Gait table as IJ, PX, C7 and T8 (CLAV was a clavicle cluster
/// marker by its spelling), and the thorax is ISB's construction on them.
#[test]
fn plug_in_gait_thorax_markers_give_the_isb_thorax() {
    let lab = lab();
    let isb = model(&lab.subject, &lab.static_markers).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut labels = lab.static_markers.labels.clone();
    for l in labels.iter_mut() {
        let new = match l.as_str() {
            "IJ" => "CLAV",
            "PX" => "STRN",
            "T8" => "T10",
            _ => continue,
        };
        *l = new.to_string();
    }
    let trc = dir.path().join("static.trc");
    armdyn_testkit::write_trc(
        &trc,
        lab.static_markers.rate_hz,
        &labels,
        &lab.static_markers.positions,
    );
    let p = armdyn::subject::init::propose(&armdyn::subject::init::InitOptions {
        static_trial: trc.clone(),
        preset: None,
        mass_kg: Some(30.0),
        height_m: Some(1.35),
        sex: Some(armdyn_bsp::Sex::Male),
        static_frames: None,
        subject_path: None,
        units: None,
        probing: Vec::new(),
        marker_set: None,
    })
    .unwrap();
    p.check.as_ref().unwrap();
    let get = |k: &str| p.subject.labels.get(k).map(String::as_str);
    assert_eq!(
        (get("IJ"), get("PX"), get("T8")),
        (Some("CLAV"), Some("STRN"), Some("T10"))
    );
    assert!(
        !p.subject
            .labels
            .iter()
            .any(|(k, v)| v == "CLAV" && k != "IJ"),
        "{:?}",
        p.subject.labels
    );
    let data = MarkerData::read(&trc, None).unwrap();
    let mut subject = lab.subject.clone();
    subject.labels = p.subject.labels.clone();
    let pig = model(&subject, &data).unwrap();
    let (a, b) = (
        isb.calibrations[0].thorax.as_ref().unwrap().static_frame,
        pig.calibrations[0].thorax.as_ref().unwrap().static_frame,
    );
    assert!((a.rotation - b.rotation).norm() < 1e-6 && (a.origin - b.origin).norm() < 1e-6);
}

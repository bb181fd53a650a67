//! OpenSim models read as armdyn's chain (`subject::osim`), against OpenSim 4.6.
//!
//! `dev/opensim_ik/` holds what `dev/opensim_ik/opensim_ik.py` recorded with OpenSim 4.6 (no
//! Python is needed here): `arm26/fk.json` and `conventions/fk.json`, the bodies' frames and
//! markers in ground at 20 coordinate sets of arm26 (shared data) and of a conventions model
//! (`conventions/conventions.osim`: non-zero offset orientations, three rotations about
//! non-orthogonal axes, driven and constant translations); `arm26_ground_offset/ik.json`, the
//! inverse kinematics of `arm26_elbow_flex.trc` with its markers moved by the 4.0 model's
//! ground offset (0, 0.8, 0) m (the trial was recorded for the 3.x arm26, which had none).

use armdyn::kinematics::chain::{ChainSolver, SolverOptions};
use armdyn::kinematics::markers::MarkerData;
use armdyn::subject::osim::{MotionType, OsimError, OsimModel, ball_coordinates, ball_rotation};
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn dev(p: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/dev/opensim_ik")).join(p)
}

use armdyn_testkit::shared_file;

fn arm26_path() -> Option<PathBuf> {
    shared_file("data/opensim-arm26/arm26.osim")
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn v3(v: &Value) -> Vector3<f64> {
    Vector3::new(
        v[0].as_f64().unwrap(),
        v[1].as_f64().unwrap(),
        v[2].as_f64().unwrap(),
    )
}

fn transform(v: &Value) -> (Matrix3<f64>, Vector3<f64>) {
    let r = &v["rotation"];
    let m = Matrix3::from_fn(|i, j| r[i][j].as_f64().unwrap());
    (m, v3(&v["origin"]))
}

#[test]
fn arm26_inertial_parameters_and_structure() {
    let Some(p) = arm26_path() else { return };
    let m = OsimModel::read(&p).unwrap();
    assert_eq!(m.name, "arm26");
    // The file's gravity is 9.8066 m/s² (written 9.8065999999999995), not the standard 9.80665.
    assert_eq!(m.gravity_m_s2, Vector3::new(0.0, -9.8066, 0.0));
    let body = |n: &str| m.bodies.iter().find(|b| b.name == n).unwrap();
    let h = body("r_humerus");
    assert_eq!(h.mass_kg, 1.864572);
    assert_eq!(h.mass_center_m, Vector3::new(0.0, -0.180496, 0.0));
    assert_eq!(
        h.inertia_kg_m2,
        Matrix3::from_diagonal(&Vector3::new(0.01481, 0.004551, 0.013193))
    );
    let f = body("r_ulna_radius_hand");
    assert_eq!(f.mass_kg, 1.534315);
    assert_eq!(f.mass_center_m, Vector3::new(0.0, -0.181479, 0.0));
    assert_eq!(
        f.inertia_kg_m2,
        Matrix3::from_diagonal(&Vector3::new(0.019281, 0.001571, 0.020062))
    );
    assert_eq!(body("base").mass_kg, 0.0);
    let seg = m.segment_parameters("r_ulna_radius_hand").unwrap();
    assert_eq!(seg.mass_kg, 1.534315);
    assert_eq!(seg.com_m, Vector3::new(0.0, -0.181479, 0.0));
    assert_eq!(seg.inertia_kgm2, f.inertia_kg_m2);
    assert!(m.segment_parameters("base").is_err());
    let coords: Vec<_> = m.coordinates().map(|c| c.name.as_str()).collect();
    assert_eq!(coords, ["r_shoulder_elev", "r_elbow_flex"]);
    assert!(
        m.coordinates()
            .all(|c| c.motion == MotionType::Rotational && !c.locked)
    );
    let elbow = m.coordinates().nth(1).unwrap();
    assert_eq!(elbow.range, [0.0, 2.26892803]);
    assert_eq!(m.markers.len(), 3);
    assert_eq!(m.markers[0].body.as_deref(), Some("base"));
    assert_eq!(
        m.markers[2].location_m,
        Vector3::new(-0.0011, -0.23559, 0.0943)
    );
    let j = m.joints.iter().find(|j| j.name == "r_elbow").unwrap();
    assert_eq!(j.parent.body.as_deref(), Some("r_humerus"));
    assert_eq!(
        j.parent.translation_m,
        Vector3::new(0.0061, -0.2904, -0.0123)
    );
    // The muscles and the geometry are skipped and said so.
    assert!(
        m.notes
            .iter()
            .any(|n| n.contains("ForceSet") && n.contains("Thelen2003Muscle ×6")),
        "{:#?}",
        m.notes
    );
    let chain = m.chain().unwrap();
    let names: Vec<_> = chain.bodies.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names, ["base", "r_humerus", "r_ulna_radius_hand"]);
    assert_eq!(chain.bodies[0].parent, None);
    assert_eq!(chain.bodies[2].parent, Some(1));
    assert_eq!(chain.coordinates.len(), 2);
    assert_eq!(chain.markers[0].body, 0);
}

/// The largest distances between armdyn's bodies and markers and OpenSim's over every sample
/// of an `fk.json`: (body origins and markers m, rotation matrix entries).
fn fk_errors(model: &OsimModel, fk: &Value) -> (f64, f64, usize) {
    let chain = model.chain().unwrap();
    let mut poses = vec![Isometry3::identity(); chain.bodies.len()];
    let (mut dp, mut dr) = (0.0_f64, 0.0_f64);
    let samples = fk["samples"].as_array().unwrap();
    for s in samples {
        let values: Vec<f64> = model
            .coordinates()
            .map(|c| s["coordinates"][&c.name].as_f64().unwrap())
            .collect();
        let state = model.coordinate_state(&values).unwrap();
        chain.body_poses(&state, &mut poses);
        for (b, pose) in chain.bodies.iter().zip(&poses) {
            let (r, o) = transform(&s["bodies"][&b.name]);
            dp = dp.max((pose.translation.vector - o).amax());
            dr = dr.max((pose.rotation.to_rotation_matrix().matrix() - r).amax());
        }
        for mk in &chain.markers {
            let p = poses[mk.body] * Point3::from(mk.local);
            dp = dp.max((p.coords - v3(&s["markers_in_ground"][&mk.name])).amax());
        }
        // And back: the state's coordinate values give the same state (a ball's angles are
        // the sample's, or the other triple of the same rotation when |b| > π/2).
        let back = model.coordinate_values(&state).unwrap();
        let again = model.coordinate_state(&back).unwrap();
        for (a, b) in again.q.iter().zip(&state.q) {
            assert!((a - b).abs() < 1e-12);
        }
        for (a, b) in again.balls.iter().zip(&state.balls) {
            assert!(a.angle_to(b) < 1e-12);
        }
    }
    (dp, dr, samples.len())
}

#[test]
fn arm26_forward_kinematics_is_opensims() {
    let Some(p) = arm26_path() else { return };
    let m = OsimModel::read(&p).unwrap();
    let (dp, dr, n) = fk_errors(&m, &json(&dev("arm26/fk.json")));
    eprintln!("arm26 FK vs OpenSim 4.6 at {n} samples: positions {dp:.2e} m, rotations {dr:.2e}");
    assert_eq!(n, 20);
    // Measured 4.4e-16 m and 4.4e-16: rounding only.
    assert!(dp < 1e-14 && dr < 1e-14, "{dp:e} m, {dr:e}");
}

#[test]
fn conventions_forward_kinematics_is_opensims() {
    // Offset orientations (body-fixed X-Y-Z), three body-fixed rotations about non-orthogonal
    // axes, coordinate-driven translations along parent-frame axes, a constant translation.
    let m = OsimModel::read(&dev("conventions/conventions.osim")).unwrap();
    let (dp, dr, n) = fk_errors(&m, &json(&dev("conventions/fk.json")));
    eprintln!(
        "conventions FK vs OpenSim 4.6 at {n} samples: positions {dp:.2e} m, rotations {dr:.2e}"
    );
    assert_eq!(n, 20);
    // Measured 1.3e-15 m and 1.4e-15.
    assert!(dp < 1e-14 && dr < 1e-14, "{dp:e} m, {dr:e}");
}

#[test]
fn ball_free_and_universal_joints_are_opensims() {
    // `dev/osim_joints/`: a BallJoint (coordinates: body-fixed X-Y-Z angles), a FreeJoint
    // (those angles, then translations along the parent frame's axes) and a UniversalJoint
    // (X, then the new Y), below offset frames with non-zero orientations; its BodySet lists
    // a child before its parent.
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/dev/osim_joints"));
    let m = OsimModel::read(&p.join("joints.osim")).unwrap();
    let fk = json(&p.join("fk.json"));
    for c in m.coordinates() {
        let opensim = match fk["coordinates"][&c.name].as_i64() {
            Some(1) => MotionType::Rotational,
            Some(2) => MotionType::Translational,
            v => panic!("{}: {v:?}", c.name),
        };
        assert_eq!(c.motion, opensim, "{}", c.name);
    }
    let chain = m.chain().unwrap();
    let order: Vec<_> = chain.bodies.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(order, ["arm", "hand", "f"]);
    assert_eq!(chain.balls, ["gh", "fr"]);
    let (dp, dr, n) = fk_errors(&m, &fk);
    eprintln!("ball/free/universal FK vs OpenSim 4.6 at {n} samples: {dp:.2e} m, {dr:.2e}");
    // Measured 1.9e-16 m and 8.9e-16.
    assert!(dp < 1e-14 && dr < 1e-14, "{dp:e} m, {dr:e}");
}

#[test]
fn written_models_read_back_the_same() {
    let joints = concat!(env!("CARGO_MANIFEST_DIR"), "/dev/osim_joints/joints.osim");
    let mut models = vec![
        OsimModel::read(&dev("conventions/conventions.osim")).unwrap(),
        OsimModel::read(Path::new(joints)).unwrap(),
    ];
    if let Some(p) = arm26_path() {
        models.push(OsimModel::read(&p).unwrap());
    }
    // `ARMDYN_OSIM_WRITTEN=<dir>` keeps the written files (for loading them in OpenSim).
    let keep = std::env::var_os("ARMDYN_OSIM_WRITTEN").map(PathBuf::from);
    for m in models {
        let xml = m.to_xml();
        if let Some(d) = &keep {
            std::fs::write(d.join(format!("{}.osim", m.name)), &xml).unwrap();
        }
        let back = OsimModel::parse(&xml, Path::new("written.osim")).unwrap();
        assert_eq!(back, m, "{xml}");
        assert!(back.notes.is_empty(), "{:?}", back.notes);
        assert_eq!(back.to_xml(), xml);
    }
}

#[test]
fn names_are_escaped_when_written() {
    let mut m = OsimModel::parse(SMALL, Path::new("small.osim")).unwrap();
    m.name = "arm <left> & \"right\"".into();
    m.bodies[0].mass_kg = 1e-300;
    let xml = m.to_xml();
    assert!(xml.contains("&lt;left&gt; &amp;"), "{xml}");
    assert_eq!(OsimModel::parse(&xml, Path::new("w")).unwrap(), m);
}

#[test]
fn ball_joints_are_body_fixed_xyz() {
    // A BallJoint's coordinates: body-fixed X-Y-Z angles, the chain's ball is their rotation.
    let xml = r#"<OpenSimDocument Version="40000"><Model name="b">
      <BodySet><objects><Body name="arm"><mass>1</mass></Body></objects></BodySet>
      <JointSet><objects><BallJoint name="gh">
        <socket_parent_frame>p</socket_parent_frame><socket_child_frame>/bodyset/arm</socket_child_frame>
        <coordinates><Coordinate name="a"/><Coordinate name="b"/><Coordinate name="c"/></coordinates>
        <frames><PhysicalOffsetFrame name="p"><socket_parent>/ground</socket_parent>
          <translation>0.1 0.2 0.3</translation><orientation>0.1 -0.2 0.3</orientation></PhysicalOffsetFrame></frames>
      </BallJoint></objects></JointSet>
      <MarkerSet><objects><Marker name="G"><socket_parent_frame>/ground</socket_parent_frame><location>1 0 0</location></Marker>
      <Marker name="M"><socket_parent_frame>/bodyset/arm</socket_parent_frame><location>0 -0.3 0</location></Marker></objects></MarkerSet>
      </Model></OpenSimDocument>"#;
    let m = OsimModel::parse(xml, Path::new("ball.osim")).unwrap();
    let chain = m.chain().unwrap();
    assert_eq!(chain.balls, ["gh"]);
    assert!(chain.coordinates.is_empty());
    // The ground marker sits on a massless body named after ground, first.
    assert_eq!(chain.bodies[0].name, "ground");
    assert_eq!(chain.markers[0].body, 0);
    let q = [0.4, -0.9, 1.3];
    let state = m.coordinate_state(&q).unwrap();
    let mut poses = vec![Isometry3::identity(); 2];
    chain.body_poses(&state, &mut poses);
    let expected = ball_rotation([0.1, -0.2, 0.3]) * ball_rotation(q);
    assert!(poses[1].rotation.angle_to(&expected) < 1e-14);
    assert!((poses[1].translation.vector - Vector3::new(0.1, 0.2, 0.3)).norm() < 1e-15);
    let back = ball_coordinates(&state.balls[0]);
    for k in 0..3 {
        assert!((back[k] - q[k]).abs() < 1e-12);
    }
    assert_eq!(OsimModel::parse(&m.to_xml(), Path::new("w")).unwrap(), m);
    // A locked ball angle reads (and writes) but is no chain of armdyn's.
    let locked = xml.replace(
        r#"<Coordinate name="b"/>"#,
        r#"<Coordinate name="b"><locked>true</locked></Coordinate>"#,
    );
    let m = OsimModel::parse(&locked, Path::new("ball.osim")).unwrap();
    let e = m.chain().unwrap_err().to_string();
    assert!(e.contains("coordinate b of BallJoint gh is locked"), "{e}");
}

/// A `.mot`/`.sto`: labels after `endheader`, rows of numbers.
fn read_mot(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().skip_while(|l| l.trim() != "endheader").skip(1);
    let labels = lines
        .next()
        .unwrap()
        .split('\t')
        .map(|s| s.trim().to_string())
        .collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    (labels, rows)
}

#[test]
fn arm26_inverse_kinematics_is_opensims() {
    let (Some(model), Some(trc), Some(mot)) = (
        arm26_path(),
        shared_file("data/opensim-arm26/arm26_elbow_flex.trc"),
        shared_file("data/opensim-arm26/arm26_InverseKinematics.mot"),
    ) else {
        return;
    };
    let m = OsimModel::read(&model).unwrap();
    let chain = m.chain().unwrap();
    let (data, units) = MarkerData::read_trc(&trc, None).unwrap();
    assert_eq!(units, "mm");
    // The trial was recorded for OpenSim 3.x's arm26; the 4.0 model hangs 0.8 m higher
    // (its WeldJoint `offset`): the markers are moved onto it, as the golden did.
    let shift = Vector3::new(0.0, 0.8, 0.0);
    let columns: Vec<usize> = chain
        .markers
        .iter()
        .map(|mk| data.labels.iter().position(|l| *l == mk.name).unwrap())
        .collect();
    let golden = json(&dev("arm26_ground_offset/ik.json"));
    let frames = golden["frames"].as_array().unwrap();
    let (labels, shipped) = read_mot(&mot);
    let n = data.positions[0].len();
    assert_eq!(n, 121);
    assert_eq!(shipped.len(), n);
    assert_eq!(frames.len(), n);
    let mut solver = ChainSolver::new(chain.clone(), SolverOptions::default()).unwrap();
    let mut state = m.default_state().unwrap();
    let names: Vec<String> = m.coordinates().map(|c| c.name.clone()).collect();
    let mut ss_shipped = vec![0.0; names.len()];
    let mut ss_golden = vec![0.0; names.len()];
    let mut max_golden = 0.0_f64;
    let mut observed = vec![Vector3::zeros(); chain.markers.len()];
    for k in 0..n {
        for (o, &c) in observed.iter_mut().zip(&columns) {
            *o = data.positions[c][k] + shift;
        }
        // The input is the golden's.
        for (mk, o) in chain.markers.iter().zip(&observed) {
            let g = v3(&frames[k]["markers_observed"][&mk.name]);
            assert!((g - o).amax() < 1e-12, "frame {k} {}: {g} vs {o}", mk.name);
        }
        let fit = solver.solve(&mut state, &observed).unwrap();
        assert!(fit.rms_m < 0.01, "frame {k}: {fit:?}");
        let q = m.coordinate_values(&state).unwrap();
        for (i, name) in names.iter().enumerate() {
            let col = labels.iter().position(|l| l == name).unwrap();
            let d = q[i].to_degrees() - shipped[k][col];
            ss_shipped[i] += d * d;
            let g = frames[k]["coordinates"][name].as_f64().unwrap();
            let d = (q[i] - g).to_degrees();
            ss_golden[i] += d * d;
            max_golden = max_golden.max(d.abs());
        }
    }
    for (i, name) in names.iter().enumerate() {
        let rs = (ss_shipped[i] / n as f64).sqrt();
        let rg = (ss_golden[i] / n as f64).sqrt();
        eprintln!(
            "{name}: RMS vs shipped arm26_InverseKinematics.mot {rs:.5}°, vs OpenSim 4.6 IK {rg:.2e}°"
        );
        // Measured vs the shipped .mot (printed to 8 decimals of a degree by an older
        // OpenSim): 0.0003° and 0.0012°.
        assert!(rs < 0.01, "{name}: {rs}° from the shipped IK");
        // Measured vs the fresh golden (both minimise the same cost, OpenSim to accuracy
        // 1e-8): 9e-7° and 2.5e-6° RMS, 1.2e-5° at most.
        assert!(rg < 1e-4, "{name}: {rg}° from OpenSim 4.6's IK");
    }
    eprintln!("largest difference from OpenSim 4.6's IK: {max_golden:.2e}°");
    assert!(max_golden < 1e-3);
}

fn refusal(e: OsimError) -> (String, u32, String) {
    match e {
        OsimError::Unsupported {
            element,
            line,
            message,
            ..
        } => (element, line, message),
        e => panic!("not a refusal: {e}"),
    }
}

#[test]
fn rajagopal_knee_spline_is_refused_by_element_and_line() {
    let Some(p) = shared_file("data-labs/opensim-rajagopal/subject01_scaled.osim") else {
        return;
    };
    let e = OsimModel::read(&p).unwrap_err();
    let text = e.to_string();
    let (element, line, message) = refusal(e);
    // The first function in a TransformAxis that is not constant or linear: rotation2 of
    // walker_knee_r (an OpenSim 3.x document, joints inside their bodies).
    assert_eq!(element, "SimmSpline");
    assert_eq!(line, 1092);
    assert!(message.contains("LinearFunction"), "{message}");
    assert!(
        text.contains("subject01_scaled.osim: line 1092: <SimmSpline>"),
        "{text}"
    );
}

const SMALL: &str = r#"<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <Model name="small">
    <BodySet name="bodyset"><objects>
      <Body name="arm"><mass>2</mass><mass_center>0 -0.1 0</mass_center><inertia>0.01 0.002 0.01 0 0 0</inertia></Body>
    </objects></BodySet>
    <JointSet name="jointset"><objects>
      <PinJoint name="shoulder">
        <socket_parent_frame>/ground</socket_parent_frame>
        <socket_child_frame>/bodyset/arm</socket_child_frame>
        <coordinates><Coordinate name="elev"/></coordinates>
      </PinJoint>
    </objects></JointSet>
    <ConstraintSet name="constraintset"><objects>
    </objects></ConstraintSet>
  </Model>
</OpenSimDocument>
"#;

#[test]
fn the_small_model_reads() {
    let m = OsimModel::parse(SMALL, Path::new("small.osim")).unwrap();
    assert_eq!(m.chain().unwrap().bodies.len(), 1);
}

#[test]
fn a_body_without_joint_and_a_marker_on_no_body_are_refused_by_line() {
    let xml = SMALL.replace(
        "</objects></BodySet>",
        "<Body name=\"loose\"><mass>1</mass></Body>\n    </objects></BodySet>",
    );
    let (element, line, message) = refusal(OsimModel::parse(&xml, Path::new("s")).unwrap_err());
    assert_eq!((element.as_str(), line), ("Body", 6), "{message}");
    let xml = SMALL.replace(
        "<ConstraintSet",
        "<MarkerSet><objects>\n<Marker name=\"M\"><socket_parent_frame>/bodyset/hand</socket_parent_frame></Marker></objects></MarkerSet>\n    <ConstraintSet",
    );
    let (element, line, message) = refusal(OsimModel::parse(&xml, Path::new("s")).unwrap_err());
    assert_eq!((element.as_str(), line), ("Marker", 15), "{message}");
    assert!(message.contains("hand"), "{message}");
}

#[test]
fn an_unknown_joint_type_is_refused_by_element_and_line() {
    let xml = SMALL
        .replace("<PinJoint name", "<EllipsoidJoint name")
        .replace("</PinJoint>", "</EllipsoidJoint>");
    let e = OsimModel::parse(&xml, Path::new("small.osim")).unwrap_err();
    let text = e.to_string();
    let (element, line, message) = refusal(e);
    assert_eq!((element.as_str(), line), ("EllipsoidJoint", 8));
    assert!(message.contains("CustomJoint"), "{message}");
    assert!(
        text.starts_with("small.osim: line 8: <EllipsoidJoint>"),
        "{text}"
    );
}

#[test]
fn an_enforced_coupler_constraint_is_refused_by_element_and_line() {
    let coupler = r#"<objects>
      <CoordinateCouplerConstraint name="knee_coupling">
        <isEnforced>true</isEnforced>
        <dependent_coordinate_name>elev</dependent_coordinate_name>
      </CoordinateCouplerConstraint>"#;
    let xml = SMALL.replacen(
        "<ConstraintSet name=\"constraintset\"><objects>",
        &format!("<ConstraintSet name=\"constraintset\">{coupler}"),
        1,
    );
    let e = OsimModel::parse(&xml, Path::new("small.osim")).unwrap_err();
    let (element, line, message) = refusal(e);
    assert_eq!(
        (element.as_str(), line),
        ("CoordinateCouplerConstraint", 15)
    );
    assert!(message.contains("knee_coupling"), "{message}");
    // Disabled, it is noted and the model reads.
    let off = xml.replace("<isEnforced>true", "<isEnforced>false");
    let m = OsimModel::parse(&off, Path::new("small.osim")).unwrap();
    assert!(
        m.notes
            .iter()
            .any(|n| n.contains("CoordinateCouplerConstraint") && n.contains("line 15")),
        "{:?}",
        m.notes
    );
}

#[test]
fn a_spline_in_a_custom_joint_is_refused_by_element_and_line() {
    let custom = r#"<CustomJoint name="shoulder">
        <socket_parent_frame>/ground</socket_parent_frame>
        <socket_child_frame>/bodyset/arm</socket_child_frame>
        <coordinates><Coordinate name="elev"/></coordinates>
        <SpatialTransform>
          <TransformAxis name="rotation1"><coordinates>elev</coordinates><axis>0 0 1</axis>
            <NaturalCubicSpline name="function"><x>0 1</x><y>0 1</y></NaturalCubicSpline>
          </TransformAxis>
        </SpatialTransform>
      </CustomJoint>"#;
    let start = SMALL.find("<PinJoint").unwrap();
    let end = SMALL.find("</PinJoint>").unwrap() + "</PinJoint>".len();
    let xml = format!("{}{custom}{}", &SMALL[..start], &SMALL[end..]);
    let (element, line, _) = refusal(OsimModel::parse(&xml, Path::new("s.osim")).unwrap_err());
    assert_eq!((element.as_str(), line), ("NaturalCubicSpline", 14));
}

/// The subject file of OpenSim's arm26 tutorial as the subject: the model's chain, markers and
/// inertial parameters; its ground 0.8 m above the tutorial's markers (the tutorial's TRC was
/// recorded for arm26 before OpenSim 4 added the `offset` weld); gravity the model's.
fn arm26_subject(osim: &Path, lowpass_hz: f64, filter: &str) -> armdyn::subject::SubjectFile {
    let text = format!(
        "id = \"arm26\"\nmass_kg = 70.0\nheight_m = 1.75\nsex = \"male\"\nsides = [\"r\"]\n\
         gravity = [0.0, -9.8066, 0.0]\n\
         [model]\nosim = {:?}\nthorax = \"base\"\nupper_arm = \"r_humerus\"\nforearm = \"r_ulna_radius_hand\"\n\
         ground_offset_m = [0.0, -0.8, 0.0]\nfilter = \"{filter}\"\n\
         [processing]\nlowpass_hz = {lowpass_hz}\n",
        osim.display().to_string()
    );
    armdyn::subject::SubjectFile::from_toml(&text, Path::new("arm26.toml")).unwrap()
}

/// OpenSim's arm26 tutorial from its own markers: `arm26.osim` as the subject, its TRC as the
/// trial, through the one trial run. The joint angles are OpenSim's inverse kinematics (the
/// shipped `.mot`) and the moments its inverse dynamics (the shipped
/// `FilteredResults/arm26_InverseDynamics.sto`, coordinates low-passed at 6 Hz).
#[test]
fn arm26_from_its_markers() {
    let (Some(osim), Some(trc), Some(mot), Some(sto)) = (
        arm26_path(),
        shared_file("data/opensim-arm26/arm26_elbow_flex.trc"),
        shared_file("data/opensim-arm26/arm26_InverseKinematics.mot"),
        shared_file("data/opensim-arm26/FilteredResults/arm26_InverseDynamics.sto"),
    ) else {
        return;
    };
    let (ik_cols, ik) = read_mot(&mot);
    let (id_cols, id) = read_mot(&sto);
    let col = |cols: &[String], name: &str| cols.iter().position(|c| c == name).unwrap();
    let mut report = Vec::new();
    for (lowpass, filter) in [(0.0, "markers"), (6.0, "markers"), (6.0, "opensim")] {
        let subject = arm26_subject(&osim, lowpass, filter);
        let mut request = armdyn::analyze::run::AnalysisRequest::new(
            subject,
            Path::new("arm26.toml"),
            armdyn::analyze::run::ArgNames::CLI,
        );
        request.trials = vec![armdyn::analyze::run::TrialInput::file(&trc)];
        let analysis = request.validate().unwrap();
        let model = analysis.model().unwrap();
        let r = analysis.run_trial(&model, 0).unwrap().result;
        let (cols, rows) = armdyn::analyze::outputs::table(&r);
        assert_eq!(rows.len(), ik.len());
        for (coord, unit, golden, gcols, what) in [
            ("r_shoulder_elev", "deg", &ik, &ik_cols, "angle"),
            ("r_elbow_flex", "deg", &ik, &ik_cols, "angle"),
            ("r_shoulder_elev", "moment_Nm", &id, &id_cols, "moment"),
            ("r_elbow_flex", "moment_Nm", &id, &id_cols, "moment"),
        ] {
            let ours = col(&cols, &format!("{coord}_{unit}"));
            let theirs = col(
                gcols,
                &if what == "angle" {
                    coord.to_string()
                } else {
                    format!("{coord}_moment")
                },
            );
            let peak = golden.iter().map(|r| r[theirs].abs()).fold(0.0, f64::max);
            let diff = |range: std::ops::Range<usize>| {
                let d: Vec<f64> = range
                    .map(|k| (rows[k][ours] - golden[k][theirs]).abs())
                    .collect();
                let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
                (rms, d.iter().copied().fold(0.0, f64::max))
            };
            let (rms_mid, max_mid) = diff(5..118);
            let (rms_all, max_all) = diff(0..rows.len());
            eprintln!(
                "lowpass {lowpass} Hz ({filter}), {coord} {what}: frames 5–117 RMS {rms_mid:.4}, max {max_mid:.4} ({:.2} % of peak {peak:.3}); all frames RMS {rms_all:.4}, max {max_all:.4} ({:.2} %)",
                100.0 * max_mid / peak,
                100.0 * max_all / peak
            );
            let mid = if what == "angle" {
                max_mid
            } else {
                max_mid / peak
            };
            report.push((lowpass, filter, coord, what, mid, rms_mid / peak));
        }
    }
    for (lowpass, filter, coord, what, mid, rms) in &report {
        // The angles, unfiltered: OpenSim's inverse kinematics of the same markers (the shipped
        // file is at OpenSim's default accuracy, 1e-5; measured ≤ 0.0045°).
        if *lowpass == 0.0 && *what == "angle" {
            assert!(*mid < 0.01, "{coord}: {mid}°");
        }
        if *lowpass != 6.0 || *what != "moment" {
            continue;
        }
        if *filter == "opensim" {
            // Filtered as OpenSim's ID tool filters (the coordinates, its 3rd-order IIR after
            // its padding), frames 5–117: measured RMS 0.015 % and 0.008 % of peak, the
            // largest difference 0.05 % (shoulder and elbow). What remains is the derivative:
            // OpenSim differentiates quintic splines through the padded coordinates, armdyn the
            // poses by five-point differences (two-point at the trial's ends, hence 6.3 % and
            // 3.0 % in the first and last frames).
            assert!(*rms < 0.0005, "{coord}: RMS {:.3} % of peak", 100.0 * rms);
            assert!(*mid < 0.001, "{coord}: {:.3} % of peak", 100.0 * mid);
        } else {
            // armdyn's own filter (the markers, 2nd-order Butterworth both ways, Winter's
            // cutoff correction), frames 5–117: RMS within 1 % of peak (measured 0.34 %,
            // 0.25 %), the largest difference within 1.5 % (measured 0.98 %, 1.08 %): the
            // filters differ, not the dynamics.
            assert!(*rms < 0.01, "{coord}: RMS {:.2} % of peak", 100.0 * rms);
            assert!(*mid < 0.015, "{coord}: {:.2} % of peak", 100.0 * mid);
        }
    }
}

/// Every check of a `[model]` subject, with the input that triggers it: the message names the
/// key and what is wrong.
#[test]
fn a_model_subjects_mistakes_are_named() {
    let (Some(osim), Some(trc)) = (
        arm26_path(),
        shared_file("data/opensim-arm26/arm26_elbow_flex.trc"),
    ) else {
        return;
    };
    let good = format!(
        "id = \"arm26\"\nmass_kg = 70.0\nheight_m = 1.75\nsex = \"male\"\nsides = [\"r\"]\n\
         gravity = [0.0, -9.8066, 0.0]\n\
         [model]\nosim = {:?}\nupper_arm = \"r_humerus\"\nforearm = \"r_ulna_radius_hand\"\n\
         ground_offset_m = [0.0, -0.8, 0.0]\n",
        osim.display().to_string()
    );
    let run = |text: &str, with_static: bool| -> Result<(), String> {
        let subject = armdyn::subject::SubjectFile::from_toml(text, Path::new("arm26.toml"))
            .map_err(|e| e.to_string())?;
        let mut request = armdyn::analyze::run::AnalysisRequest::new(
            subject,
            Path::new("arm26.toml"),
            armdyn::analyze::run::ArgNames::CLI,
        );
        request.trials = vec![armdyn::analyze::run::TrialInput::file(&trc)];
        if with_static {
            request.static_trial = Some(armdyn::analyze::run::TrialSource::File(&trc));
        }
        let analysis = request.validate().map_err(|e| e.to_string())?;
        let model = analysis.model().map_err(|e| e.to_string())?;
        analysis.run_trial(&model, 0).map_err(|e| e.to_string())?;
        Ok(())
    };
    run(&good, false).unwrap();
    let joints = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/dev/osim_joints/joints.osim"
    ));
    for (text, static_trial, needles) in [
        (good.clone(), true, vec!["--static", "no static trial"]),
        (
            good.replace(
                "gravity = [0.0, -9.8066, 0.0]",
                "gravity = [0.0, 0.0, -9.81]",
            ),
            false,
            vec!["gravity", "the model's gravity is [0, -9.8066, 0]"],
        ),
        (
            good.replace("\"r_humerus\"", "\"humerus\""),
            false,
            vec!["model.upper_arm", "no body 'humerus'", "r_humerus"],
        ),
        (
            good.replace(
                "forearm = \"r_ulna_radius_hand\"",
                "forearm = \"r_humerus\"",
            ),
            false,
            vec!["model.forearm", "mapped to two segments"],
        ),
        (
            good.replace("sides = [\"r\"]", "sides = [\"r\", \"l\"]"),
            false,
            vec!["sides", "one right arm"],
        ),
        (
            good.replace("arm26.osim", "no-such.osim"),
            false,
            vec!["model.osim", "no-such.osim"],
        ),
        (
            format!("{good}[kinematics.joints]\nelbow = [\"fe\"]\n"),
            false,
            vec!["kinematics.joints", "the model's own"],
        ),
        (
            good.replace("[0.0, -0.8, 0.0]", "[0.0, -800.0, 0.0]"),
            false,
            vec!["model.ground_offset_m", "within 100 m"],
        ),
        (
            good.replace("[0.0, -0.8, 0.0]", "[0.0, -0.8, 0.0]\nfilter = \"smooth\""),
            false,
            vec!["line 12", "unknown variant `smooth`", "markers", "opensim"],
        ),
        (
            good.replace(&osim.display().to_string(), &joints.display().to_string())
                .replace("-9.8066,", "-9.80665,")
                .replace("\"r_humerus\"", "\"arm\"")
                .replace("\"r_ulna_radius_hand\"", "\"hand\"")
                .replace("[0.0, -0.8, 0.0]", "[0.0, -0.8, 0.0]\nfilter = \"opensim\""),
            false,
            vec![
                "model.filter",
                "ball joints (gh, fr)",
                "filter = \"markers\"",
            ],
        ),
    ] {
        let e = run(&text, static_trial).unwrap_err();
        for n in &needles {
            assert!(e.contains(n), "{needles:?}: {e}");
        }
    }
    // Markers recorded without the ground offset (the tutorial's TRC as it is): every frame is
    // off by 0.8 m, beyond reject_residual_mm, so no pose is trusted, and a warning says so.
    let literal = good.replace("ground_offset_m = [0.0, -0.8, 0.0]\n", "");
    let subject =
        armdyn::subject::SubjectFile::from_toml(&literal, Path::new("arm26.toml")).unwrap();
    let mut request = armdyn::analyze::run::AnalysisRequest::new(
        subject,
        Path::new("arm26.toml"),
        armdyn::analyze::run::ArgNames::CLI,
    );
    request.trials = vec![armdyn::analyze::run::TrialInput::file(&trc)];
    let analysis = request.validate().unwrap();
    let model = analysis.model().unwrap();
    match analysis.run_trial(&model, 0) {
        Err(e) => eprintln!("literal markers: {e}"),
        Ok(r) => {
            let w: Vec<&str> = r
                .result
                .warnings
                .iter()
                .map(|w| w.message.as_str())
                .collect();
            assert!(
                w.iter().any(|m| m.contains("not tracked by the chain")),
                "{w:#?}"
            );
        }
    }
}

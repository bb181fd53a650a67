//! `analyze` on real upper-limb recordings nobody here wrote (`shared/data`), with label maps.
//! There is no truth for these trials: the tests check that the whole path runs, that the
//! angles stay in physiological ranges, and that missing data give empty cells, never zeros.

use armdyn::analyze::{
    AnalogChannels, StaticTrial, TrialOptions, analyze_data, calibrate_subject, table,
};
use armdyn::kinematics::markers::MarkerData;
use armdyn::subject::SubjectFile;
use armdyn::warning::WarningKind;
use std::collections::BTreeMap;
use std::path::Path;

use armdyn_testkit::labels;

fn subject(mass: f64, height: f64, sex: &str, labels: &[(&str, &str)]) -> SubjectFile {
    let mut s: SubjectFile = toml::from_str(&format!(
        "id = \"X\"\nmass_kg = {mass}\nheight_m = {height}\nsex = \"{sex}\""
    ))
    .unwrap();
    s.labels = labels
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect::<BTreeMap<_, _>>();
    // None of these recordings has a still static trial: the static pose comes from the
    // stillest 0.2 s of the movement trial itself, which still moves (see each test).
    s.static_pose.window_s = 0.2;
    s.static_pose.max_movement_mm = 1000.0;
    s
}

/// Prints the static window and its most moving markers.
fn report_static(model: &armdyn::analyze::SubjectModel) -> f64 {
    let w = &model.static_window;
    let mut m = w.movement.clone();
    m.sort_by(|a, b| b.rms_mm.total_cmp(&a.rms_mm));
    eprintln!(
        "static window {} ({:?}); most moving: {:?}; residuals {:?}",
        w.frames,
        w.choice,
        &m[..m.len().min(3)],
        model.residuals
    );
    m.first().map_or(0.0, |m| m.rms_mm)
}

/// Calibrates on the stillest 0.2 s of the trial itself and analyses the whole trial (no hand
/// load).
fn analyse(
    s: &SubjectFile,
    name: &str,
    data: &MarkerData,
) -> (armdyn::analyze::SubjectModel, armdyn::analyze::TrialResult) {
    let model = calibrate_subject(s, Path::new(name), &StaticTrial::data(data)).unwrap();
    let result = analyze_data(
        &model,
        data,
        &AnalogChannels::default(),
        &TrialOptions::default(),
    )
    .unwrap();
    (model, result)
}

/// Prints the ranges of `cols` and checks elbow flexion: physiological (−10…160°), moving
/// (> `min_range`°) and present on more than `min_frames` frames.
fn check_elbow(
    result: &armdyn::analyze::TrialResult,
    cols: &[&str],
    min_frames: usize,
    min_range: f64,
) {
    for col in cols {
        eprintln!("{col}: {:?}", range_deg(result, col));
    }
    let (lo, hi, n) = range_deg(result, "r_elbow_angle_fe_deg");
    assert!(
        n > min_frames && lo > -10.0 && hi < 160.0 && hi - lo > min_range,
        "elbow flexion {lo}..{hi} over {n} frames"
    );
}

/// The whole wheelchair trial.
fn wheelchair_full() -> MarkerData {
    let path = armdyn_testkit::shared_required()
        .join("data/fei-nta-wheelchair-propulsion/trial-03/wc3.trc");
    MarkerData::read(&path, None).unwrap()
}

/// The wheelchair trial's window where the whole right chain is visible (its label map:
/// [`labels::WHEELCHAIR`]).
fn wheelchair_window() -> MarkerData {
    let path = armdyn_testkit::shared_required()
        .join("data/fei-nta-wheelchair-propulsion/trial-03/wc3.trc");
    let all = MarkerData::read(&path, None).unwrap();
    assert_eq!(all.rate_hz, 150.0);
    assert!(
        all.warnings.iter().any(|w| w.contains("markers")),
        "header/name count mismatch: {:?}",
        all.warnings
    );
    MarkerData {
        positions: all
            .positions
            .iter()
            .map(|p| p[483..=1078].to_vec())
            .collect(),
        ..all
    }
}

fn range_deg(result: &armdyn::analyze::TrialResult, col: &str) -> (f64, f64, usize) {
    let (cols, rows) = table(result);
    let i = cols
        .iter()
        .position(|c| c == col)
        .unwrap_or_else(|| panic!("no column {col} in {cols:?}"));
    let vals: Vec<f64> = rows
        .iter()
        .map(|r| r[i])
        .filter(|v| v.is_finite())
        .collect();
    (
        vals.iter().copied().fold(f64::INFINITY, f64::min),
        vals.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        vals.len(),
    )
}

/// pyomeca's IRSST box-handling trial (Vicon, "Daphnee:" prefix). Mass and stature are not
/// given: 60 kg, 1.65 m, female are assumed. The shoulder centre is taken as the midpoint of
/// the acromion tip (ACRO_tip) and the acromial angle (SCAP_AA), which sits ~2–3 cm above the
/// true glenohumeral centre; the thorax uses STER/XIPH/T1/T10 for IJ/PX/C7/T8.
#[test]
fn pyomeca_box_handling() {
    let path = armdyn_testkit::shared_required().join("data/pyomeca/markers_analogs.c3d");
    let dynamic = MarkerData::read(&path, None).unwrap();
    let s = subject(60.0, 1.65, "female", &labels::PYOMECA);
    let (model, result) = analyse(&s, "pyomeca.toml", &dynamic);
    let cols = [
        "r_shoulder_angle_fe_deg",
        "r_shoulder_angle_aa_deg",
        "r_shoulder_angle_rot_deg",
        "r_elbow_angle_fe_deg",
        "r_elbow_angle_aa_deg",
        "r_elbow_angle_rot_deg",
        "r_wrist_angle_fe_deg",
        "r_wrist_angle_aa_deg",
        "r_sc_angle_rot_deg",
    ];
    check_elbow(&result, &cols, 579, 20.0);
    let (lo, hi, _) = range_deg(&result, "r_shoulder_angle_fe_deg");
    assert!(
        lo > -60.0 && hi < 180.0 && hi - lo > 10.0,
        "shoulder flexion {lo}..{hi}"
    );
    let (lo, hi, _) = range_deg(&result, "r_wrist_angle_fe_deg");
    assert!(lo > -90.0 && hi < 90.0, "wrist flexion {lo}..{hi}");
    let (_, hi, _) = range_deg(&result, "r_shoulder_force_z_N");
    assert!(
        hi.abs() < 200.0,
        "shoulder force without a hand load {hi} N"
    );

    // A gap longer than the fill limit in three of the five hand markers: those frames have no
    // hand pose, so their wrist cells are empty (NaN), never zero.
    let mut gappy = dynamic.clone();
    for label in ["INDEX", "LASTC", "MEDH"] {
        let i = gappy.find(label, &BTreeMap::new()).unwrap();
        for p in &mut gappy.positions[i][200..260] {
            *p = nalgebra::Vector3::repeat(f64::NAN);
        }
    }
    let r = analyze_data(
        &model,
        &gappy,
        &AnalogChannels::default(),
        &TrialOptions::default(),
    )
    .unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|w| w.message.contains("hand: frames") && w.message.contains("not tracked")),
        "{:?}",
        r.warnings
    );
    let (cols, rows) = table(&r);
    let wrist = cols
        .iter()
        .position(|c| c == "r_wrist_angle_fe_deg")
        .unwrap();
    let elbow = cols
        .iter()
        .position(|c| c == "r_elbow_angle_fe_deg")
        .unwrap();
    for (k, row) in rows.iter().enumerate() {
        if (205..255).contains(&k) {
            assert!(
                row[wrist].is_nan(),
                "frame {k}: wrist angle {} in a gap",
                row[wrist]
            );
        }
        assert!(
            row[elbow].is_finite(),
            "frame {k}: the elbow is still tracked"
        );
    }
    let mut csv = Vec::new();
    armdyn::output::write_csv_row(&mut csv, &rows[230]).unwrap();
    let cells: Vec<String> = String::from_utf8(csv)
        .unwrap()
        .trim_end()
        .split(',')
        .map(str::to_string)
        .collect();
    assert_eq!(cells[wrist], "", "a gap is an empty cell");
}

/// pyomeca's trial with the chain solver: the wrist's axial rotation and the elbow's carrying
/// angle are held by the joints, so the hand cluster's loss of two markers (frames 166–170,
/// where the segment-wise fit swings the wrist's axial rotation by ~50° in 5 frames) makes no
/// step, and the carrying angle keeps its static value.
#[test]
fn pyomeca_box_handling_with_the_chain() {
    let path = armdyn_testkit::shared_required().join("data/pyomeca/markers_analogs.c3d");
    let dynamic = MarkerData::read(&path, None).unwrap();
    let mut s = subject(60.0, 1.65, "female", &labels::PYOMECA);
    let fastest = |r: &armdyn::analyze::TrialResult, col: &str| {
        let (cols, rows) = table(r);
        let c = cols.iter().position(|x| x == col).unwrap();
        let rate = dynamic.rate_hz;
        rows.windows(2)
            .map(|w| (w[1][c] - w[0][c]).abs() * rate)
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max)
    };
    let spread = |r: &armdyn::analyze::TrialResult, col: &str| {
        let (lo, hi, _) = range_deg(r, col);
        hi - lo
    };
    let (_, segments) = analyse(&s, "pyomeca.toml", &dynamic);
    s.kinematics.solver = armdyn::config::Solver::Chain;
    let (model, chain) = analyse(&s, "pyomeca.toml", &dynamic);
    for (name, r) in [("segments", &segments), ("chain", &chain)] {
        eprintln!(
            "{name}: fastest wrist axial rotation {:.0} °/s, elbow carrying angle range {:.2}°, elbow flexion {:?}",
            fastest(r, "r_wrist_angle_rot_deg"),
            spread(r, "r_elbow_angle_aa_deg"),
            range_deg(r, "r_elbow_angle_fe_deg")
        );
    }
    assert!(fastest(&chain, "r_wrist_angle_rot_deg") < 3000.0);
    // The carrying angle within 1° of its static value (here: constant to rounding).
    let (cols, rows) = table(&chain);
    let c = cols
        .iter()
        .position(|x| x == "r_elbow_angle_aa_deg")
        .unwrap();
    let cal = &model.calibrations[0];
    let rel = cal.upper_arm.static_frame.rotation.transpose() * cal.forearm.static_frame.rotation;
    let static_aa = armdyn::rotation::Sequence::ZXY.decompose(&rel).angles[1].to_degrees();
    let off = rows
        .iter()
        .map(|r| (r[c] - static_aa).abs())
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    assert!(
        off < 1e-6,
        "carrying angle {off}° from its static {static_aa}°"
    );
    // The chain still moves the elbow as the segment-wise fit does.
    check_elbow(&chain, &["r_shoulder_angle_fe_deg"], 579, 20.0);
}

/// kineticstoolkit's racing-wheelchair trial (OptiTrack, metres, 70 Hz): right-arm clusters
/// and the five landmarks reconstructed from probing. There are no thorax or metacarpal
/// markers: no shoulder angles, and the hand moves with the forearm. The shoulder centre is
/// taken at the acromion (AcromionR), as the kineticstoolkit tutorial's humerus frame does.
#[test]
fn kineticstoolkit_racing_wheelchair() {
    let path =
        armdyn_testkit::shared_required().join("data/kineticstoolkit/kinematics_racing_full.c3d");
    let dynamic = MarkerData::read(&path, None).unwrap();
    let mut s = subject(65.0, 1.75, "male", &labels::RACING);
    // OptiTrack's lab is Y-up: with the default −Z the markers lie below the floor, which is
    // refused (see the command-line test); the racing trial is analysed with −Y.
    s.gravity = [0.0, -9.81, 0.0];
    let (model, result) = analyse(&s, "racing.toml", &dynamic);
    assert!(
        model
            .warnings
            .iter()
            .any(|w| w.message.contains("no thorax landmarks")),
        "{:?}",
        model.warnings
    );
    check_elbow(
        &result,
        &[
            "r_elbow_angle_fe_deg",
            "r_elbow_angle_aa_deg",
            "r_elbow_angle_rot_deg",
        ],
        690,
        30.0,
    );
    let (cols, _) = table(&result);
    assert!(
        !cols.iter().any(|c| c.starts_with("r_shoulder_angle")),
        "no shoulder angles without a thorax"
    );
}

/// The wheelchair-propulsion TRC of `fei-nta-wheelchair-propulsion/trial-03` (Motion Analysis,
/// tab-separated, 150 Hz, mm), frames 483–1078 where the whole right chain is visible. The
/// acromion marker RAC stands in for the shoulder centre; R3M/R5M are the 3rd/5th metacarpal
/// heads (used as MH2/MH5: only two hand markers, so the hand moves with the forearm). Body
/// mass and stature are not given: 70 kg, 1.75 m assumed. No static trial: the first ten
/// frames of the window calibrate (the anatomical frames come from the landmarks in any pose).
#[test]
fn wheelchair_propulsion_trc() {
    let window = wheelchair_window();
    let mut s = subject(70.0, 1.75, "male", &labels::WHEELCHAIR);
    // The lab is Y-up: the default −Z gravity is refused by the static thorax.
    s.gravity = [0.0, -9.81, 0.0];
    let (_, result) = analyse(&s, "wheelchair.toml", &window);
    check_elbow(
        &result,
        &[
            "r_shoulder_angle_fe_deg",
            "r_shoulder_angle_aa_deg",
            "r_elbow_angle_fe_deg",
        ],
        590,
        30.0,
    );
    let (lo, hi, _) = range_deg(&result, "r_shoulder_angle_fe_deg");
    assert!(lo > -90.0 && hi < 120.0, "shoulder flexion {lo}..{hi}");
}

/// pyomeca's comma-separated TRC: the header claims 652 frames, 93 rows are present.
#[test]
fn comma_separated_truncated_trc() {
    let m = MarkerData::read(
        &armdyn_testkit::shared_required().join("data/pyomeca/markers.trc"),
        None,
    )
    .unwrap();
    assert_eq!(m.labels.len(), 51);
    assert_eq!(m.frame_count(), 93);
    assert!(
        m.warnings.iter().any(|w| w.contains("652 frames")),
        "{:?}",
        m.warnings
    );
}

/// The trigger of the Motion Analysis analog file: the time (s) at which the SmartWheels were
/// started (the pulse rises), in the marker clock.
fn smartwheel_start(anc: &Path) -> f64 {
    let text = std::fs::read_to_string(anc).unwrap();
    let mut rows = text.lines().filter_map(|l| {
        let mut c = l.split_whitespace();
        Some((
            c.next()?.parse::<f64>().ok()?,
            c.next()?.parse::<f64>().ok()?,
        ))
    });
    rows.find(|(_, v)| *v > 16000.0).map(|(t, _)| t).unwrap()
}

/// The right arm's net loads during wheelchair propulsion (fei-nta trial 03): markers from the
/// TRC, the hand load from the right SmartWheel's CSV (240 Hz, columns 18–20 = Fx Fy Fz applied
/// by the hand on the pushrim, wheel frame x forward, y up, z lateral), synchronised by the
/// trigger pulse of `wc3.anc` (rises at 1.19 s).
///
/// Assumptions, none of them given by the data set: the wheel frame is aligned with the lab
/// (the lab here is X forward, Y up, Z right, as the thorax markers show); the hand applies a
/// pure force (the hub moments are not transported to the hand); it acts 4 cm distal to the
/// wrist centre (the hand moves with the forearm: only two hand markers); 70 kg, 1.75 m, male
/// (de Leva); the shoulder centre at the acromion marker.
///
/// Compared with published net loads of manual wheelchair propulsion:
/// - peak resultant shoulder force: Collinger et al. 2008, Arch Phys Med Rehabil 89:667–676
///   (61 users with paraplegia, own chairs on a dynamometer): 54.4 ± 13.5 N at 0.9 m/s and
///   75.7 ± 20.7 N at 1.8 m/s. armdyn must lie within [0.9 m/s mean − 2 SD, 1.8 m/s mean + 2 SD]
///   = [27.4, 117.1] N (the trial's speed is not given, only "normal").
/// - peak shoulder flexion moment: Sabick, Kotajarvi & An 2004, Arch Phys Med Rehabil
///   85:1151–1159 (16 users with paraplegia, up a 2.9° ramp, more demanding than level): the
///   largest joint moment, shoulder flexion, 39.7 ± 13.9 N·m. armdyn must lie within its
///   mean ± 2 SD = [11.9, 67.5] N·m.
/// - peak forearm axial (pronation/supination) moment, the same study: 5.0 and 3.4 N·m (means,
///   on the ramp). armdyn's elbow axial moment must not exceed 5.0 N·m.
///
/// No published elbow flexion/extension moment could be verified; it is only checked to stay
/// below the shoulder's (a shorter lever arm for the same hand force).
#[test]
fn wheelchair_propulsion_loads_from_the_pushrim() {
    use armdyn::subject::{ForceCsv, SensorConfig, SensorReports};
    let dir = armdyn_testkit::shared_required().join("data/fei-nta-wheelchair-propulsion/trial-03");
    let start = smartwheel_start(&dir.join("wc3.anc"));
    assert!((start - 1.19).abs() < 0.01, "trigger at {start} s");
    // The pushes: frames 484–1079 as the file counts them, cropped on the file's clock.
    let full = wheelchair_full();
    let crop = armdyn::analyze::Crop::Frames {
        first: 484,
        last: 1079,
    };
    let mut s = subject(70.0, 1.75, "male", &labels::WHEELCHAIR);
    s.gravity = [0.0, -9.81, 0.0];
    let sensor = SensorConfig {
        side: armdyn::model::Side::Right,
        channels: ["Fx", "Fy", "Fz", "Mx", "My", "Mz"].map(String::from),
        scale: None,
        calibration: None,
        rotation: Some([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        origin: Some("r_hand".into()),
        origin_m: None,
        origin_offset_m: Some([0.0, -0.04, 0.0]),
        markers: None,
        reports: SensorReports::ForceByHand,
        bias_seconds: 0.0,
        csv: Some(ForceCsv {
            file: "SW2-03.csv".into(),
            rate_hz: 240.0,
            force_columns: [18, 19, 20],
            moment_columns: None,
            // The wheel started at `start` on the TRC's clock.
            time_offset_s: start,
            header_rows: 0,
            time_column: None,
        }),
    };
    s.sensor = Some(sensor.clone());
    // Moments on the joint coordinate system (Grood–Suntay): flexion about the proximal
    // segment's medio-lateral axis, axial rotation about the distal long axis, the axes the
    // published values refer to. (In the default distal axes a pronated forearm's Z axis is not
    // the elbow's flexion axis, so the elbow flexion moment would show up as "aa".)
    s.processing.load_axes = armdyn::subject::LoadAxes::Jcs;
    let model = calibrate_subject(
        &s,
        Path::new("wheelchair.toml"),
        &StaticTrial::data(&wheelchair_full()).frames(484, 493),
    )
    .unwrap();
    report_static(&model);
    let analogs = AnalogChannels::from_csv(
        &sensor,
        sensor.csv.as_ref().unwrap(),
        &dir.join("wc3.trc"),
        150.0,
        full.frame_count(),
        s.processing.lowpass_hz,
    )
    .unwrap();
    assert!(
        analogs.channel(1)[483..=1078].iter().all(|v| v.is_finite()),
        "the window lies inside the wheel recording"
    );
    let peak_fy = analogs
        .channel(1)
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        (30.0..120.0).contains(&peak_fy),
        "pushrim |Fy| peak {peak_fy} N"
    );
    let options = TrialOptions {
        crop: Some(crop),
        ..Default::default()
    };
    let result = analyze_data(&model, &full, &analogs, &options).unwrap();
    assert_eq!(result.time_s.len(), 596);
    assert_eq!(result.timeline.frame_number(0), 484);
    assert!(
        (result.time_s[0] - 483.0 / 150.0).abs() < 1e-12,
        "the file's clock"
    );
    let loads = &result.arms[0].loads;
    let peak = |v: &[nalgebra::Vector3<f64>]| {
        v.iter()
            .filter(|x| x.x.is_finite())
            .fold(0.0f64, |m, x| m.max(x.norm()))
    };
    let (sh_m, el_m, sh_f) = (
        peak(&loads.shoulder.lab.moment),
        peak(&loads.elbow.lab.moment),
        peak(&loads.shoulder.lab.force),
    );
    eprintln!(
        "peaks: shoulder |M| {sh_m:.1} N·m, elbow |M| {el_m:.1} N·m, shoulder |F| {sh_f:.1} N, pushrim |Fy| {peak_fy:.1} N"
    );
    let axis_peak = |v: &[armdyn::model::Anatomical], c: usize| {
        v.iter()
            .filter(|x| x[c].is_finite())
            .fold(0.0f64, |m, x| m.max(x[c].abs()))
    };
    for (name, j) in [("shoulder", &loads.shoulder), ("elbow", &loads.elbow)] {
        eprintln!(
            "{name} moment fe/aa/rot peaks {:.1} {:.1} {:.1}; force {:.1} {:.1} {:.1}",
            axis_peak(&j.anatomical.moment, 0),
            axis_peak(&j.anatomical.moment, 1),
            axis_peak(&j.anatomical.moment, 2),
            axis_peak(&j.anatomical.force, 0),
            axis_peak(&j.anatomical.force, 1),
            axis_peak(&j.anatomical.force, 2),
        );
    }
    for (k, w) in loads
        .shoulder
        .lab
        .moment
        .iter()
        .enumerate()
        .skip(5)
        .take(585)
    {
        assert!(w.x.is_finite(), "frame {k}: no shoulder moment");
    }
    let (sh_flex, el_flex, el_axial) = (
        axis_peak(&loads.shoulder.anatomical.moment, 0),
        axis_peak(&loads.elbow.anatomical.moment, 0),
        axis_peak(&loads.elbow.anatomical.moment, 2),
    );
    assert!(
        (27.4..=117.1).contains(&sh_f),
        "shoulder |F| peak {sh_f:.1} N outside Collinger 2008's range"
    );
    assert!(
        (11.9..=67.5).contains(&sh_flex),
        "shoulder flexion moment peak {sh_flex:.1} N·m outside Sabick 2004's range"
    );
    assert!(
        el_axial <= 5.0,
        "elbow axial moment peak {el_axial:.1} N·m above Sabick 2004's"
    );
    assert!(
        el_flex > 2.0 && el_flex < sh_flex,
        "elbow flexion moment peak {el_flex:.1} N·m"
    );
    assert!(el_m < sh_m + 10.0, "elbow |M| peak {el_m}");
}

/// `analyze_trial` reads a TRC trial from disk (no analog channels).
#[test]
fn analyze_trial_reads_trc_files() {
    let mut s = subject(70.0, 1.75, "male", &labels::WHEELCHAIR);
    s.gravity = [0.0, -9.81, 0.0];
    let model = calibrate_subject(
        &s,
        Path::new("wheelchair.toml"),
        &StaticTrial::data(&wheelchair_full()).frames(484, 493),
    )
    .unwrap();
    report_static(&model);
    let path = armdyn_testkit::shared_required()
        .join("data/fei-nta-wheelchair-propulsion/trial-03/wc3.trc");
    let r = armdyn::analyze::analyze_trial(&model, &path, &TrialOptions::default()).unwrap();
    assert_eq!(r.time_s.len(), 1245);
    let (lo, hi, n) = range_deg(&r, "r_elbow_angle_fe_deg");
    assert!(
        n >= 596 && lo > -10.0 && hi < 160.0,
        "elbow flexion {lo}..{hi} over {n} frames"
    );
}

/// The wheelchair TRC's lab is Y-up: with the default gravity (−Z) the arm's weight would land
/// in the wrong axis. The static thorax says so, and the analysis is refused, naming the key.
#[test]
fn a_y_up_lab_with_the_default_gravity_is_refused() {
    let s = subject(70.0, 1.75, "male", &labels::WHEELCHAIR);
    let e = calibrate_subject(
        &s,
        Path::new("wheelchair.toml"),
        &StaticTrial::data(&wheelchair_full()).frames(484, 493),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("wheelchair.toml: gravity") && e.contains("looks like Y"),
        "{e}"
    );
}

/// Where every cluster marker of `model` lies about its own segment, printed: the measure
/// behind `armdyn::analyze::marker_positions::extent`; none may be misplaced.
fn check_places(name: &str, model: &armdyn::analyze::SubjectModel) {
    use armdyn::analyze::marker_positions::{geometry, misplaced};
    let (axes, markers) = geometry(&model.calibrations);
    for m in &markers {
        let own = axes
            .iter()
            .find(|a| {
                a.kind == m.kind
                    && (a.side == m.side || a.kind == armdyn::kinematics::SegmentKind::Thorax)
            })
            .unwrap();
        let (t, r) = own.place(&m.position);
        eprintln!(
            "{name}: {} on the {} ({:.0} mm): t {t:.2}, {:.0} mm = {:.2} of its length from its axis",
            m.marker,
            own.name(),
            own.length_m() * 1000.0,
            r * 1000.0,
            r / own.length_m()
        );
    }
    let off = misplaced(&model.calibrations);
    assert!(off.is_empty(), "{name}: {off:#?}");
    assert!(
        !model
            .warnings
            .iter()
            .any(|w| w.kind == WarningKind::OffSegment || w.kind == WarningKind::FrozenMarker),
        "{name}: {:#?}",
        model.warnings
    );
}

/// A recording of `shared/data-labs`, or `None` (with a message) when it is not here.
fn lab_file(name: &str) -> Option<std::path::PathBuf> {
    armdyn_testkit::shared_required();
    armdyn_testkit::shared_file(&format!("data-labs/{name}"))
}

/// The Lyon ISB set's label map (the renamed file's labels): both arms, `HeadHum` and
/// `Biceps` on the upper arm, and `Arm` — mid-forearm — as `forearm`'s cluster marker
/// (`RFA1`) or, wrongly, as the upper arm's (`RUA3`).
fn lyon_subject(arm_on: &str) -> SubjectFile {
    let mut map = Vec::new();
    for side in ["R", "L"] {
        for (k, v) in [
            ("GH", format!("{side}.Acromion")),
            ("EL", format!("LateralEpicondyle{side}")),
            ("EM", format!("MedialEpicondyle{side}")),
            ("RS", format!("RadialStyloid{side}")),
            ("US", format!("UlnarStyloid{side}")),
            ("MH2", format!("MH2{side}")),
            ("MH5", format!("MH5{side}")),
            ("UA1", format!("{side}.HeadHum")),
            ("UA2", format!("{side}.Biceps")),
            (arm_on, format!("{side}.Arm")),
        ] {
            map.push((format!("{side}{k}"), v));
        }
    }
    let map: Vec<(&str, &str)> = map.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect();
    let mut s = subject(70.0, 1.75, "male", &map);
    s.sides = vec![armdyn::model::Side::Right, armdyn::model::Side::Left];
    s.static_pose = SubjectFile::default_child().static_pose;
    s
}

/// The good recordings' cluster markers all lie on their segments (their distances printed:
/// the limits of `marker_positions::extent` were chosen from them), and none of their static
/// markers is frozen: pyomeca's box handling, the racing wheelchair, the fei-nta wheelchair
/// TRC, the Lyon ISB set (with `Arm` on the forearm), OpenSim's Rajagopal static.
#[test]
fn the_good_recordings_markers_lie_on_their_segments() {
    let path = armdyn_testkit::shared_required().join("data/pyomeca/markers_analogs.c3d");
    let d = MarkerData::read(&path, None).unwrap();
    let s = subject(60.0, 1.65, "female", &labels::PYOMECA);
    let m = calibrate_subject(&s, Path::new("p.toml"), &StaticTrial::data(&d)).unwrap();
    check_places("pyomeca", &m);
    let path =
        armdyn_testkit::shared_required().join("data/kineticstoolkit/kinematics_racing_full.c3d");
    let d = MarkerData::read(&path, None).unwrap();
    let mut s = subject(65.0, 1.75, "male", &labels::RACING);
    s.gravity = [0.0, -9.81, 0.0];
    let m = calibrate_subject(&s, Path::new("r.toml"), &StaticTrial::data(&d)).unwrap();
    check_places("racing", &m);
    let window = wheelchair_window();
    let mut s = subject(70.0, 1.75, "male", &labels::WHEELCHAIR);
    s.gravity = [0.0, -9.81, 0.0];
    let m = calibrate_subject(&s, Path::new("w.toml"), &StaticTrial::data(&window)).unwrap();
    check_places("fei-nta", &m);
    if let Some(p) = lab_file("derived/UpperLimbStatic_renamed.c3d") {
        let m = calibrate_subject(
            &lyon_subject("FA1"),
            Path::new("l.toml"),
            &StaticTrial::file(&p),
        )
        .unwrap();
        check_places("lyon", &m);
    }
    if let Some(p) = lab_file("opensim-rajagopal/subject01_static.trc") {
        let map = [
            ("RGH", "RSJC"),
            ("REL", "RLEL"),
            ("REM", "RMEL"),
            ("RRS", "RFAradius"),
            ("RUS", "RFAulna"),
            ("RUA1", "RUA1"),
            ("RUA2", "RUA2"),
            ("RUA3", "RUA3"),
            ("RFA1", "RFAsuperior"),
        ];
        let mut s = subject(70.0, 1.75, "male", &map);
        s.gravity = [0.0, -9.81, 0.0];
        s.static_pose = SubjectFile::default_child().static_pose;
        let m = calibrate_subject(&s, Path::new("o.toml"), &StaticTrial::file(&p)).unwrap();
        check_places("rajagopal", &m);
    }
}

/// Issue 23, W1: the Lyon set's `R.Arm` sits mid-forearm (139 mm from the elbow centre).
/// Mapped to the upper arm it made the upper arm follow the forearm: on the synthetic flexion
/// (elbow 0 → 80 → 0° with the upper arm still) 0° of elbow motion and 70° of shoulder
/// motion, no warning. Now the calibration refuses it, naming the marker, both segments and
/// the distances; on the forearm, the flexion is right: the forearm turns 80.0° relative to
/// the upper arm (the ISB flexion component 84.3° r, 81.6° l), the shoulder angles stay
/// within 0.01°.
#[test]
fn a_forearm_marker_mapped_to_the_upper_arm_is_refused() {
    let (Some(st), Some(flex)) = (
        lab_file("derived/UpperLimbStatic_renamed.c3d"),
        lab_file("derived/UpperLimbStatic_synthetic_flex.c3d"),
    ) else {
        return;
    };
    let e = calibrate_subject(
        &lyon_subject("UA3"),
        Path::new("lyon.toml"),
        &StaticTrial::file(&st),
    )
    .map(|_| ())
    .unwrap_err()
    .to_string();
    eprintln!("{e}");
    for part in [
        "lyon.toml: labels.RUA3: RUA3 ('R.Arm') is mapped to the r upper arm but lies on the r forearm",
        "130 mm from the r upper arm's axis (radius 103 mm), 49 mm beyond the elbow centre",
        "41 mm from the r forearm's axis (radius 87 mm)",
        "map it to the r forearm",
    ] {
        assert!(e.contains(part), "{part}: {e}");
    }
    let s = lyon_subject("FA1");
    let model = calibrate_subject(&s, Path::new("lyon.toml"), &StaticTrial::file(&st)).unwrap();
    let dynamic = MarkerData::read(&flex, None).unwrap();
    let result = analyze_data(
        &model,
        &dynamic,
        &AnalogChannels::default(),
        &TrialOptions::default(),
    )
    .unwrap();
    let (cols, rows) = table(&result);
    let col = |name: &str| cols.iter().position(|c| c == name).unwrap();
    for side in ["r", "l"] {
        // The forearm's rotation relative to the upper arm, from the first frame: the
        // synthetic flexion's 0 → 80 → 0° about the epicondyle axis.
        let angles = |k: usize| {
            ["fe", "aa", "rot"]
                .map(|c| rows[k][col(&format!("{side}_elbow_angle_{c}_deg"))].to_radians())
        };
        let zxy = armdyn::rotation::Sequence::ZXY;
        let start = zxy.compose(angles(0));
        let turn = (0..rows.len())
            .map(|k| {
                let r = start.transpose() * zxy.compose(angles(k));
                ((r.trace() - 1.0) / 2.0)
                    .clamp(-1.0, 1.0)
                    .acos()
                    .to_degrees()
            })
            .fold(0.0, f64::max);
        let (lo, hi, n) = range_deg(&result, &format!("{side}_elbow_angle_fe_deg"));
        eprintln!(
            "{side} elbow: turns {turn:.3}° about the epicondyle axis; flexion {lo:.2}..{hi:.2}° over {n} frames"
        );
        for c in ["aa", "rot"] {
            let (lo, hi, _) = range_deg(&result, &format!("{side}_elbow_angle_{c}_deg"));
            eprintln!("{side} elbow {c} {lo:.3}..{hi:.3}°");
        }
        // Measured: 80.004° both sides. The ISB flexion component is 84.3° (r) and 81.6°
        // (l): the epicondyle axis, about which the file turns the forearm, is oblique to
        // the humerus's Z (the rest is in aa and rot).
        assert!(
            (turn - 80.0).abs() <= 0.1 && n == 300,
            "{side} elbow turns {turn}°"
        );
        assert!(
            (80.0..=86.0).contains(&(hi - lo)),
            "{side} elbow {lo}..{hi}"
        );
        for c in ["fe", "aa", "rot"] {
            let (lo, hi, _) = range_deg(&result, &format!("{side}_shoulder_angle_{c}_deg"));
            eprintln!("{side} shoulder {c} {lo:.3}..{hi:.3}°");
            assert!(hi - lo <= 0.01, "{side} shoulder {c} moves {lo}..{hi}");
        }
    }
}

/// Issue 23, W2: in the Rancho wheelchair static, `T3` sits at (2.8, 1.3, 1.3) mm in every
/// frame (a placeholder at the lab's origin). Mapped as C7, it turned the static thorax and
/// the gravity check said "the lab's vertical looks like −X"; following it gave the arm's
/// weight horizontal. Now it is named (`frozen-marker`) and left out of the gravity check,
/// which is right about the Z-up lab: −Z passes (the file's POINT:Y_SCREEN, +Z), +X is
/// refused naming +Z. A thorax that is wrong without a frozen marker (C7 moved in memory to
/// 0.1 m from the origin) is refused too, and never with the −X that every marker contradicts.
#[test]
fn a_frozen_static_marker_is_named_and_left_out_of_the_gravity_check() {
    let Some(st) = lab_file("rancho/5858_static.c3d") else {
        return;
    };
    let map = [
        ("IJ", "MAN"),
        ("PX", "XIP"),
        ("C7", "T3"),
        ("T8", "T10"),
        ("RGH", "RTB"),
        ("REL", "RLEP"),
        ("REM", "RMEP"),
        ("RRS", "RRSP"),
        ("RUS", "RUSP"),
        ("RUA1", "RUA"),
        ("RFA1", "RULN"),
    ];
    let mut s = subject(70.0, 1.75, "male", &map);
    s.static_pose = SubjectFile::default_child().static_pose;
    let data = MarkerData::read(&st, None).unwrap();
    let model = calibrate_subject(&s, Path::new("rancho.toml"), &StaticTrial::data(&data)).unwrap();
    let frozen: Vec<&armdyn::warning::Warning> = model
        .warnings
        .iter()
        .filter(|w| w.kind == WarningKind::FrozenMarker)
        .collect();
    eprintln!("{frozen:#?}");
    assert_eq!(frozen.len(), 1, "{:#?}", model.warnings);
    assert_eq!(frozen[0].markers, vec!["C7".to_string()]);
    for part in [
        "C7 ('T3') does not move (0.002 mm RMS",
        "sits 3 mm from the lab's origin",
        "left out of the gravity check",
    ] {
        assert!(
            frozen[0].message.contains(part),
            "{part}: {}",
            frozen[0].message
        );
    }
    // The old advice, followed: refused, naming the file's vertical and the frozen landmark.
    s.gravity = [9.81, 0.0, 0.0];
    let e = calibrate_subject(&s, Path::new("rancho.toml"), &StaticTrial::data(&data))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    eprintln!("{e}");
    assert!(
        e.contains("rancho.toml: gravity")
            && e.contains("90° from the lab's upward axis +Z")
            && e.contains("the static thorax rests on the frozen C7 'T3'"),
        "{e}"
    );
    // A wrong thorax landmark that moves (not frozen, away from the origin): refused, the
    // evidence named, and no vertical proposed along which every marker is below the floor.
    let mut moved = data.clone();
    let t3 = moved.labels.iter().position(|l| l == "T3").unwrap();
    let xip = moved.labels.iter().position(|l| l == "XIP").unwrap();
    let jitter: Vec<nalgebra::Vector3<f64>> = moved.positions[xip]
        .iter()
        .map(|p| p - moved.positions[xip][0] + nalgebra::Vector3::new(0.1, 0.1, 0.1))
        .collect();
    moved.positions[t3] = jitter;
    s.gravity = [0.0, 0.0, -9.81];
    let e = calibrate_subject(&s, Path::new("rancho.toml"), &StaticTrial::data(&moved))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    eprintln!("{e}");
    assert!(
        e.contains(
            "from the static thorax's upward axis (from IJ 'MAN', PX 'XIP', C7 'T3', T8 'T10')"
        ) && e.contains("the thorax landmarks are not where their labels say")
            && e.contains("states that the lab's vertical is +Z")
            && !e.contains("looks like"),
        "{e}"
    );
}

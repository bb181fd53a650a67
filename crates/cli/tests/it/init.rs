//! `armdyn init`, then `armdyn analyze` on the file it wrote, run as a user would: on the
//! virtual lab (always), and on the real recordings of `shared/data` (skipped, with a message,
//! where they are absent): pyomeca's clusters, the fei-nta wheelchair TRC with its pushrim
//! force, the Theia3D poses. Each proposed label map is compared with the hand-written one of
//! the existing tests, each analysis gives physiological angles and the warnings the data
//! deserve.

use armdyn::subject::SubjectFile;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common;
use armdyn_testkit::{
    csv_column, data, labels, largest_step, range_of, s, shared_file, stderr, stdout,
};
use common::{armdyn, pyomeca_subject};

/// `armdyn init --static FILE ARGS…`: the proposed file (stdout) and the run.
fn init(file: &Path, args: &[&str]) -> (String, Output) {
    let mut a = vec!["init", "--static", s(file)];
    a.extend_from_slice(args);
    let o = armdyn(&a);
    (stdout(&o), o)
}

/// Writes `text` as `dir/name` and returns its path.
fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The subject file's parsed contents (preset expanded).
fn parsed(text: &str) -> SubjectFile {
    SubjectFile::from_toml(text, Path::new("subject.toml"))
        .unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// `armdyn analyze --subject DIR/NAME.toml ARGS… --out DIR/NAME --no-report` with `text` as
/// the subject file: it must succeed; returns the output folder.
fn analyze(dir: &Path, name: &str, text: &str, args: &[&str]) -> PathBuf {
    let subject = write(dir, &format!("{name}.toml"), text);
    let out = dir.join(name);
    let mut a = vec!["analyze", "--subject", s(&subject)];
    a.extend_from_slice(args);
    a.extend_from_slice(&["--out", s(&out), "--no-report"]);
    let o = armdyn(&a);
    assert!(o.status.success(), "{}", stderr(&o));
    out
}

fn kinds(json: &Path) -> Vec<String> {
    let v: serde_json::Value = armdyn_testkit::read_json(json);
    v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["kind"].as_str().unwrap().to_string())
        .collect()
}

/// The landmarks of a label map, and its cluster markers as sets per segment (their numbers
/// are arbitrary).
fn by_role(
    labels: &BTreeMap<String, String>,
) -> (BTreeMap<String, String>, BTreeMap<String, Vec<String>>) {
    let mut landmarks = BTreeMap::new();
    let mut clusters: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (k, v) in labels {
        let base = k.trim_end_matches(|c: char| c.is_ascii_digit());
        if base.len() < k.len() && !["RMH", "LMH", "C", "T"].contains(&base) {
            clusters
                .entry(base.to_string())
                .or_default()
                .push(v.clone());
        } else {
            landmarks.insert(k.clone(), v.clone());
        }
    }
    for v in clusters.values_mut() {
        v.sort();
    }
    (landmarks, clusters)
}

/// The virtual lab: init on its static trial (canonical names, Z up) gives a file `analyze`
/// takes as it stands with the body values given; its angles are those of the lab's own
/// subject file. Every key of the reference is in the file, commented with its meaning.
#[test]
fn init_on_the_virtual_lab_gives_the_labs_angles() {
    let dir = tempfile::tempdir().unwrap();
    let lab = dir.path().join("lab");
    assert!(armdyn(&["synth", "--out", s(&lab)]).status.success());
    let (text, o) = init(
        &lab.join("static.c3d"),
        &["--mass", "30", "--height", "1.35", "--sex", "male"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // The comments are wrapped: compare them as one line.
    let flat = text.replace("\n# ", " ");
    for k in armdyn::subject::reference::KEYS {
        let name = k.key.rsplit('.').next().unwrap();
        assert!(
            name == "<NAME>" || text.contains(&format!("{name} = ")),
            "{} is not in the file",
            k.key
        );
        let doc = format!(
            "{} [{}; default: {}]",
            k.meaning.replace('`', ""),
            k.kind,
            k.default
        );
        assert!(
            flat.contains(&doc),
            "{}: its meaning, type and default are not in the file",
            k.key
        );
    }
    let s1 = parsed(&text);
    assert_eq!(s1.gravity, [0.0, 0.0, -9.81]);
    assert!(
        s1.labels.is_empty(),
        "canonical names need no map: {:?}",
        s1.labels
    );
    assert!(
        text.contains("gravity [0.0, 0.0, -9.81]: the static thorax's long axis points along +Z")
    );
    let (st, dy) = (lab.join("static.c3d"), lab.join("dynamic.c3d"));
    let trial = ["--static", s(&st), s(&dy)];
    let mine = analyze(dir.path(), "init", &text, &trial).join("dynamic.csv");
    let lab_subject = std::fs::read_to_string(lab.join("subject.toml")).unwrap();
    let theirs = analyze(dir.path(), "lab", &lab_subject, &trial).join("dynamic.csv");
    for col in [
        "r_shoulder_angle_fe_deg",
        "r_elbow_angle_fe_deg",
        "r_wrist_angle_fe_deg",
    ] {
        assert_eq!(range_of(&mine, col), range_of(&theirs, col), "{col}");
    }
}

/// Without body values, the file asks for them (FILL_IN) and `analyze` names the missing key;
/// filled in, it is accepted.
#[test]
fn the_body_values_are_asked_for() {
    let dir = tempfile::tempdir().unwrap();
    let lab = dir.path().join("lab");
    assert!(armdyn(&["synth", "--out", s(&lab)]).status.success());
    let (text, o) = init(&lab.join("static.c3d"), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("fill in mass_kg, height_m, sex"),
        "{}",
        stderr(&o)
    );
    let subject = write(dir.path(), "s.toml", &text);
    let analyze = |subject: &Path| {
        armdyn(&[
            "analyze",
            "--subject",
            s(subject),
            "--static",
            s(&lab.join("static.c3d")),
            s(&lab.join("dynamic.c3d")),
            "--out",
            s(&dir.path().join("out")),
            "--no-report",
        ])
    };
    let o = analyze(&subject);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("mass_kg"), "{}", stderr(&o));
    let filled = text
        .replace("# mass_kg = FILL_IN", "mass_kg = 30")
        .replace("# height_m = FILL_IN", "height_m = 1.35")
        .replace("# sex = FILL_IN", "sex = \"male\"");
    let o = analyze(&write(dir.path(), "s.toml", &filled));
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Refusals: the full-body Plug-in Gait (not yet supported, naming the supported presets),
/// plug-in-gait-upper without its markers, an `--out` that exists or is the static trial,
/// theia3d without poses, a recording with no arm of the model.
#[test]
fn init_refuses_what_it_cannot_do() {
    let dir = tempfile::tempdir().unwrap();
    let lab = dir.path().join("lab");
    assert!(armdyn(&["synth", "--out", s(&lab)]).status.success());
    let st = lab.join("static.c3d");
    let (_, o) = init(&st, &["--preset", "plug-in-gait"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("--preset")
            && e.contains("'plug-in-gait' is not yet supported")
            && e.contains("isb-clusters, theia3d, plug-in-gait-upper"),
        "{e}"
    );
    let (text, o) = init(&st, &["--preset", "plug-in-gait-upper"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text.is_empty());
    let e = stderr(&o);
    assert!(
        e.contains("preset plug-in-gait-upper needs the thorax markers CLAV C7 STRN T10")
            && e.contains("missing: CLAV"),
        "{e}"
    );
    // The same in a subject file: `analyze` names the file, its line and the key.
    let pig = write(
        dir.path(),
        "pig.toml",
        "id = \"X\"\nmass_kg = 70.0\nheight_m = 1.75\nsex = \"male\"\npreset = \"plug-in-gait\"\n",
    );
    let o = armdyn(&[
        "analyze",
        "--subject",
        s(&pig),
        "--static",
        s(&st),
        s(&st),
        "--out",
        s(&dir.path().join("pig")),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("pig.toml: TOML parse error at line 5")
            && e.contains("preset 'plug-in-gait' is not yet supported")
            && e.contains("supported presets: isb-clusters, theia3d, plug-in-gait-upper"),
        "{e}"
    );
    // --out: never an existing file, never the static trial.
    let existing = write(dir.path(), "subject.toml", "keep me");
    let (_, o) = init(&st, &["--out", s(&existing)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("already exists"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&existing).unwrap(), "keep me");
    let before = std::fs::read(&st).unwrap();
    let (_, o) = init(&st, &["--out", s(&st)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(std::fs::read(&st).unwrap(), before);
    let fresh = dir.path().join("new.toml");
    let (text, o) = init(
        &st,
        &[
            "--out",
            s(&fresh),
            "--mass",
            "30",
            "--height",
            "1.35",
            "--sex",
            "male",
        ],
    );
    assert!(o.status.success() && text.is_empty(), "{}", stderr(&o));
    parsed(&std::fs::read_to_string(&fresh).unwrap());
    // The values given are checked by the rules `analyze` applies to the file it reads: a
    // mass it would refuse is refused here (exit 1, naming the key), the draft still shown.
    for mass in ["2000", "1e308", "0.5"] {
        let (text, o) = init(&st, &["--mass", mass, "--height", "1.35", "--sex", "male"]);
        assert_eq!(o.status.code(), Some(1), "--mass {mass}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("analyze refuses it as it stands") && e.contains("mass_kg"),
            "--mass {mass}: {e}"
        );
        assert!(text.contains("mass_kg"), "the draft is still written");
    }
    // --out on a full disk: the file is written atomically, so nothing is left behind and the
    // next init --out is not refused by a 0-byte file. (A 16 KiB tmpfs; skipped where this
    // process may not mount one.)
    let full = dir.path().join("full");
    std::fs::create_dir(&full).unwrap();
    let mounted = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=16k", "tmpfs", s(&full)])
        .output()
        .is_ok_and(|o| o.status.success());
    if mounted {
        // Fill it up.
        let _ = std::fs::write(full.join("filler"), vec![0u8; 64 * 1024]);
        let out = full.join("subject.toml");
        let (_, o) = init(
            &st,
            &[
                "--out",
                s(&out),
                "--mass",
                "30",
                "--height",
                "1.35",
                "--sex",
                "male",
            ],
        );
        let listing: Vec<String> = std::fs::read_dir(&full)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        let umount = std::process::Command::new("umount").arg(&full).status();
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(stderr(&o).contains("subject.toml"), "{}", stderr(&o));
        assert_eq!(listing, ["filler"], "nothing but the filler is left");
        assert!(umount.is_ok_and(|s| s.success()));
    } else {
        eprintln!("skipped the full-disk case: cannot mount a tmpfs here");
    }
    // theia3d asked of a marker file.
    let (_, o) = init(&st, &["--preset", "theia3d"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no ROTATION group"), "{}", stderr(&o));
    // Markers of no arm: what is missing is listed.
    let (_, o) = init(&lab.join("dynamic.c3d"), &[]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("no arm of the isb-clusters model") && e.contains("RGH, REL, REM"),
        "{e}"
    );
}

/// The virtual lab's static trial (in `lab`) with the labels prefixed `Kid01:` and the analog
/// channels of a force/torque sensor and an EMG, as `dir/prefixed.c3d`.
pub(crate) fn prefixed_trial(dir: &Path, lab: &Path) -> PathBuf {
    let m = armdyn::kinematics::markers::MarkerData::read(&lab.join("static.c3d"), None).unwrap();
    let frames = m.frame_count();
    let labels: Vec<String> = m.labels.iter().map(|l| format!("Kid01:{l}")).collect();
    let points = m
        .positions
        .iter()
        .map(|p| p.iter().map(|v| [v.x, v.y, v.z]).collect())
        .collect();
    let channels = [
        "Force.Fx1",
        "Force.Fy1",
        "Force.Fz1",
        "Moment.Mx1",
        "Moment.My1",
        "Moment.Mz1",
        "EMG1",
    ];
    let st = dir.join("prefixed.c3d");
    armdyn_c3d::C3dWriter::new(m.rate_hz)
        .points(labels, "m", points)
        .analogs(
            m.rate_hz,
            channels.map(String::from).to_vec(),
            vec!["N".into(); 7],
            vec![vec![0.0; frames]; 7],
        )
        .write_to_path(&st)
        .unwrap();
    st
}

/// Force-like analog channels are proposed as the `[sensor]` channels (commented out: the
/// mounting is not in the file), Vicon subject prefixes are removed and give the id.
#[test]
fn sensor_channels_and_subject_prefixes() {
    let dir = tempfile::tempdir().unwrap();
    let lab = dir.path().join("lab");
    assert!(armdyn(&["synth", "--out", s(&lab)]).status.success());
    let st = prefixed_trial(dir.path(), &lab);
    let (text, o) = init(&st, &["--mass", "30", "--height", "1.35", "--sex", "male"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let subject = parsed(&text);
    assert_eq!(subject.id, "Kid01");
    assert!(subject.sensor.is_none(), "the proposal is commented out");
    assert!(
        text.contains("# channels = [\"Force.Fx1\", \"Force.Fy1\", \"Force.Fz1\", \"Moment.Mx1\", \"Moment.My1\", \"Moment.Mz1\"]  # proposed"),
        "{text}"
    );
    // The rotation is required and the channels do not tell the sensor's axes: an open
    // question. Uncommented without it, the proposal is refused naming the key; with the
    // rotation stated, it is a valid [sensor].
    assert!(
        text.contains(
            "# rotation = FILL_IN  # open question: the file does not give the sensor's axes"
        ),
        "{text}"
    );
    let sensor = text
        .replace("# [sensor]\n", "[sensor]\n")
        .replace("# side = \"r\"  # proposed", "side = \"r\"")
        .replace("# channels = [\"Force", "channels = [\"Force")
        .replace("# origin = \"r_hand\"  # proposed", "origin = \"r_hand\"");
    let e = SubjectFile::from_toml(&sensor, Path::new("subject.toml")).unwrap_err();
    assert!(
        e.to_string().contains("sensor.rotation") && e.to_string().contains("no default"),
        "{e}"
    );
    let s2 = parsed(&sensor.replace(
        "# rotation = FILL_IN",
        "rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] #",
    ));
    assert_eq!(s2.sensor.unwrap().channels[5], "Moment.Mz1");
}

/// pyomeca's box handling (Vicon, prefix `Daphnee:`, no side in the arm labels, no still
/// second): init finds the hand-written map of the tests (clusters as sets), the right arm by
/// position, Z up, the stillest 0.2 s; `analyze` takes the file once the body values are
/// filled in, with physiological elbow flexion and the same angles as the hand-written map.
#[test]
fn pyomeca_init_then_analyze() {
    let Some(trial) = data("pyomeca/markers_analogs.c3d") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (text, o) = init(&trial, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = text
        .replace("# mass_kg = FILL_IN", "mass_kg = 60")
        .replace("# height_m = FILL_IN", "height_m = 1.65")
        .replace("# sex = FILL_IN", "sex = \"female\"");
    let mine = parsed(&text);
    let hand = parsed(&pyomeca_subject());
    assert_eq!(by_role(&mine.labels), by_role(&hand.labels));
    assert_eq!(mine.sides, vec![armdyn::model::Side::Right]);
    assert_eq!(mine.gravity, [0.0, 0.0, -9.81]);
    assert_eq!(mine.static_pose.window_s, 0.2);
    assert_eq!(mine.id, "Daphnee");
    assert!(
        text.replace("\n#   ", " ")
            .contains("lie 254 mm right of the static thorax's sagittal plane"),
        "{text}"
    );
    let trial_args = ["--static", s(&trial), s(&trial)];
    let run = |text: &str, name: &str| analyze(dir.path(), name, text, &trial_args);
    let out = run(&text, "init");
    let csv = out.join("markers_analogs.csv");
    let (lo, hi, n) = range_of(&csv, "r_elbow_angle_fe_deg");
    eprintln!("elbow flexion {lo:.1}..{hi:.1}° over {n} frames");
    assert!(
        lo > -10.0 && hi < 160.0 && hi - lo > 20.0 && n > 500,
        "elbow {lo}..{hi}"
    );
    let k = kinds(&out.join("markers_analogs.json"));
    assert!(k.iter().any(|k| k == "gap-rigid-filled"), "{k:?}");
    assert!(!k.iter().any(|k| k == "angle-jump"), "{k:?}");
    // The hand-written map with the same window gives the same angles.
    let hand_out = run(
        &pyomeca_subject().replace(
            "sex = \"female\"",
            "sex = \"female\"\n[static]\nwindow_s = 0.2",
        ),
        "hand",
    );
    for col in [
        "r_shoulder_angle_fe_deg",
        "r_elbow_angle_fe_deg",
        "r_wrist_angle_fe_deg",
    ] {
        let (a, b) = (
            range_of(&csv, col),
            range_of(&hand_out.join("markers_analogs.csv"), col),
        );
        assert!(
            (a.0 - b.0).abs() < 1e-3 && (a.1 - b.1).abs() < 1e-3 && a.2 == b.2,
            "{col}: {a:?} against {b:?}"
        );
    }
}

/// The fei-nta wheelchair TRC (Motion Analysis, Y up, no still static trial): init finds the
/// hand-written map of the tests (`RGH = "RAC"`, the RAS/RPS/RAI/RPI upper-arm cluster, R3M
/// for MH2) on both arms and Y up. The static frames given (484–493) move 10.3 mm: init says
/// analyze refuses them (exit 1), naming max_movement_mm; the user raises it, deliberately.
/// The pushrim force is a headerless SmartWheel CSV, which init cannot recognise: the user adds
/// `[sensor]` and `[sensor.csv]`. Then the shoulder force lies in the published range (as in
/// crates/armdyn/tests/it/real_data.rs).
#[test]
fn wheelchair_init_then_analyze_with_the_pushrim_force() {
    let Some(trial) = data("fei-nta-wheelchair-propulsion/trial-03/wc3.trc") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (text, o) = init(
        &trial,
        &[
            "--mass",
            "70",
            "--height",
            "1.75",
            "--sex",
            "male",
            "--static-frames",
            "484:493",
        ],
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("analyze refuses it") && e.contains("max_movement_mm"),
        "{e}"
    );
    assert!(
        text.contains("# analyze REFUSES this file as it stands"),
        "{text}"
    );
    let mine = parsed(&text);
    assert_eq!(mine.gravity, [0.0, -9.81, 0.0]);
    assert_eq!(mine.static_pose.frames, Some([484, 493]));
    let hand: BTreeMap<String, String> = labels::WHEELCHAIR
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    let right: BTreeMap<String, String> = mine
        .labels
        .iter()
        .filter(|(k, _)| k.starts_with('R'))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    assert_eq!(by_role(&right), by_role(&hand));
    assert!(
        mine.labels.contains_key("LGH"),
        "both arms: {:?}",
        mine.labels
    );
    // The user's two additions: the movement limit, the pushrim force (right wheel, 240 Hz,
    // Fx Fy Fz in columns 18–20, by the hand; the trigger of wc3.anc rises at 1.19 s).
    let text = text.replace("# max_movement_mm = 5.0", "max_movement_mm = 15.0")
        + "\n[sensor]\nside = \"r\"\norigin = \"r_hand\"\norigin_offset_m = [0.0, -0.04, 0.0]\n\
           rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n\
           reports = \"force_by_hand\"\nbias_seconds = 0.0\n\
           [sensor.csv]\nfile = \"SW2-03.csv\"\nrate_hz = 240.0\nforce_columns = [18, 19, 20]\n\
           time_offset_s = 1.19\n";
    let out = analyze(
        dir.path(),
        "wc",
        &text,
        &[
            "--static",
            s(&trial),
            "--frames",
            "484:1079",
            "--load-axes",
            "jcs",
            s(&trial),
        ],
    );
    let csv = out.join("wc3.csv");
    for (col, lo, hi) in [
        ("r_elbow_angle_fe_deg", -10.0, 160.0),
        ("r_shoulder_angle_fe_deg", -90.0, 180.0),
        ("l_elbow_angle_fe_deg", -10.0, 160.0),
    ] {
        let (a, b, n) = range_of(&csv, col);
        eprintln!("{col}: {a:.1}..{b:.1}° over {n} frames");
        assert!(a > lo && b < hi && n > 400, "{col}: {a}..{b} over {n}");
    }
    let k = kinds(&out.join("wc3.json"));
    assert!(k.iter().any(|k| k == "ill-conditioned-axis"), "{k:?}");
    // The published range of the peak resultant shoulder force (Collinger et al. 2008; see
    // crates/armdyn/tests/it/real_data.rs).
    let fx = |c: &str| {
        let mut r = csv::Reader::from_path(&csv).unwrap();
        let i = r.headers().unwrap().iter().position(|h| h == c).unwrap();
        r.records()
            .map(|x| x.unwrap()[i].parse::<f64>().unwrap_or(f64::NAN))
            .collect::<Vec<f64>>()
    };
    let (x, y, z) = (
        fx("r_shoulder_force_x_N"),
        fx("r_shoulder_force_y_N"),
        fx("r_shoulder_force_z_N"),
    );
    let peak = (0..x.len())
        .map(|k| (x[k] * x[k] + y[k] * y[k] + z[k] * z[k]).sqrt())
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    eprintln!("peak shoulder force {peak:.1} N");
    assert!(
        (27.4..=117.1).contains(&peak),
        "shoulder |F| peak {peak:.1} N"
    );
}

/// The Theia3D example (no markers, ROTATION poses): init proposes `preset = "theia3d"`, both
/// arms and Z up (the torso pose), and no [poses] table; the preset expands to the
/// hand-written [poses] of docs/guide.md §7, and `analyze` gives the very same table.
#[test]
fn theia3d_init_then_analyze() {
    let Some(trial) = data("ezc3d-testfiles/C3DRotationExample.c3d") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (text, o) = init(
        &trial,
        &["--mass", "75", "--height", "1.78", "--sex", "male"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        text.contains("preset = \"theia3d\"") && !text.contains("\n[poses]"),
        "{text}"
    );
    let mine = parsed(&text);
    assert_eq!(mine.gravity, [0.0, 0.0, -9.81]);
    // The marker model asked of a poses-only file: refused, naming the preset that fits.
    let (_, o) = init(&trial, &["--preset", "isb-clusters"]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("needs markers") && e.contains("preset theia3d"),
        "{e}"
    );
    let hand_text = common::guide_poses_subject();
    let hand = parsed(&hand_text);
    assert_eq!(mine.poses, hand.poses);
    assert_eq!(mine.sides, hand.sides);
    let run = |text: &str, name: &str| analyze(dir.path(), name, text, &[s(&trial)]);
    let out = run(&text, "init");
    let csv = std::fs::read_to_string(out.join("C3DRotationExample.csv")).unwrap();
    let hand_csv =
        std::fs::read_to_string(run(&hand_text, "hand").join("C3DRotationExample.csv")).unwrap();
    assert!(
        csv == hand_csv,
        "the preset's analysis differs from the hand-written [poses]"
    );
    let (lo, hi, n) = range_of(&out.join("C3DRotationExample.csv"), "r_elbow_angle_fe_deg");
    assert!(
        lo > -10.0 && hi < 160.0 && n > 330,
        "elbow {lo}..{hi} over {n}"
    );
    let k = kinds(&out.join("C3DRotationExample.json"));
    for want in ["sensor", "gap-left-empty", "load-spike"] {
        assert!(k.iter().any(|k| k == want), "{want}: {k:?}");
    }
}

/// A TRC whose `Units` is empty: refused with the unit named unless `--units` states one,
/// which the file then keeps as `[processing] point_units`.
#[test]
fn a_file_without_a_unit_needs_units() {
    let dir = tempfile::tempdir().unwrap();
    let lab = dir.path().join("lab");
    assert!(armdyn(&["synth", "--out", s(&lab)]).status.success());
    let m = armdyn::kinematics::markers::MarkerData::read(&lab.join("static.c3d"), None).unwrap();
    let mut trc = format!(
        "PathFileType\t4\t(X/Y/Z)\tstatic.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n{r}\t{r}\t{n}\t{k}\t\nFrame#\tTime\t{}\n\t\t{}\n",
        m.labels.join("\t\t\t"),
        (1..=m.labels.len())
            .map(|i| format!("X{i}\tY{i}\tZ{i}"))
            .collect::<Vec<_>>()
            .join("\t"),
        r = m.rate_hz,
        n = m.frame_count(),
        k = m.labels.len(),
    );
    for f in 0..m.frame_count() {
        trc.push_str(&format!("{}\t{}", f + 1, f as f64 / m.rate_hz));
        for p in &m.positions {
            let v = p[f] * 1000.0;
            trc.push_str(&format!("\t{}\t{}\t{}", v.x, v.y, v.z));
        }
        trc.push('\n');
    }
    let file = write(dir.path(), "static.trc", &trc);
    let (_, o) = init(&file, &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("unknown point units"), "{}", stderr(&o));
    let (text, o) = init(
        &file,
        &[
            "--units", "mm", "--mass", "30", "--height", "1.35", "--sex", "male",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let subject = parsed(&text);
    assert_eq!(subject.processing.point_units.as_deref(), Some("mm"));
    assert_eq!(subject.gravity, [0.0, 0.0, -9.81]);
}

/// Kineticstoolkit's tennis serve is Plug-in Gait's upper body: init recognises it without
/// --preset (the whole init-then-analyze run is crates/cli/tests/it/plug_in_gait.rs); asked for
/// isb-clusters, it names Plug-in Gait and the preset to use.
#[test]
fn plug_in_gait_recordings_are_named() {
    let Some(trial) = data("kineticstoolkit/kinematics_tennis_serve.c3d") else {
        return;
    };
    let (text, o) = init(&trial, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(text.contains("preset = \"plug-in-gait-upper\""), "{text}");
    let (text, o) = init(&trial, &["--preset", "isb-clusters"]);
    assert_eq!(o.status.code(), Some(1));
    // The refused proposal's draft is written all the same, its open questions as FILL_IN.
    assert!(
        text.contains("# analyze REFUSES this file as it stands")
            && text.contains("# REM = FILL_IN  # r medial epicondyle"),
        "{text}"
    );
    let e = stderr(&o);
    assert!(
        e.contains("the labels are Plug-in Gait's upper body (RSHO, RELB, RWRA, RWRB")
            && e.contains("use --preset plug-in-gait-upper"),
        "{e}"
    );
}

/// The racing-wheelchair set of kineticstoolkit: its static trial, its five probing trials
/// and its full trial (`None`, with a message, when the shared data are not here).
fn racing_files() -> Option<(PathBuf, Vec<PathBuf>, PathBuf)> {
    let k = "kineticstoolkit/kinematics_racing";
    let st = data(&format!("{k}_static.c3d"))?;
    let full = data(&format!("{k}_full.c3d"))?;
    let mut probing = Vec::new();
    for l in [
        "acromion",
        "medial_epicondyle",
        "olecrane",
        "radial_styloid",
        "ulnar_styloid",
    ] {
        probing.push(data(&format!("{k}_probing_{l}_R.c3d"))?);
    }
    Some((st, probing, full))
}

/// A subject file's comments as one line: their wrapping removed.
fn flat(text: &str) -> String {
    text.replace("\n#", " ")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// `armdyn init --static ST --probing P… ARGS…`.
fn init_probing(st: &Path, probing: &[PathBuf], args: &[&str]) -> (String, Output) {
    let mut a: Vec<&str> = vec!["--probing"];
    a.extend(probing.iter().map(|p| s(p)));
    a.extend_from_slice(args);
    init(st, &a)
}

/// The racing set with probed landmarks, run as a user runs it: `armdyn init --static
/// kinematics_racing_static.c3d --probing kinematics_racing_probing_*_R.c3d`, then `armdyn
/// analyze` with the file it wrote, as it stands, on the full trial.
///
/// init recognises the probe (ktk-racing) from its markers, assigns the acromion (standing in
/// for GH), medial epicondyle and styloid trials from their names (each checked by the tip's
/// side and level), lists the olecranon's trial as not used (the olecranon is no landmark of
/// the model), and finds the hand-written file of the tests (crates/armdyn/dev/ktk_probing):
/// the same `[probing.landmarks]`, the same arm clusters and lateral epicondyle, Y up.
///
/// The analysis (wheelchair racing propulsion, 10 pushes in 10 s) has physiological elbow
/// angles and the warnings the data deserve, each judged:
/// - `sensor`: no pushrim force in the file (the loads are gravity and inertia);
/// - `calibration`: one note per probed landmark, no thorax (no shoulder angles), no hand
///   landmarks (the hand is rigid with the forearm, its length from stature);
/// - `unused-input`: the glove cluster (no MH2/MH5 to calibrate the hand);
/// - `load-spike` at the wrist, frame 200 only: real, the first push's extension (106° to 9°
///   in 0.17 s) is the trial's largest acceleration in every forearm and upper-arm marker at
///   once (checked below on the markers themselves), not a one-marker artefact;
/// - `angle-range`: the carrying angle reaches 62° in every push. It is not the elbow's
///   motion: with each segment rigid with its skin cluster (armdyn's method, and
///   kineticstoolkit's own functions with it give −10…64°, crates/armdyn/dev/ktk_probing),
///   the upper-arm cluster slides on the skin during the pushes (the lateral epicondyle's
///   marker moves 12 mm RMS, 25 mm at most, relative to it: crates/cli/tests/it/real_data.rs).
#[test]
fn racing_init_with_probing_then_analyze() {
    let Some((st, probing, full)) = racing_files() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let subject = dir.path().join("racing.toml");
    let (_, o) = init_probing(
        &st,
        &probing,
        &[
            "--mass",
            "65",
            "--height",
            "1.75",
            "--sex",
            "male",
            "--out",
            s(&subject),
        ],
    );
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("kinematics_racing_probing_olecrane_R.c3d is not used")
            && e.contains("names the olecranon, which is not a landmark of the model"),
        "{e}"
    );
    let text = std::fs::read_to_string(&subject).unwrap();
    let flat = flat(&text);
    assert!(
        flat.contains("the probe is ktk-racing: its markers Probe1, Probe2, Probe3, Probe4, Probe5, Probe6 are in every probing trial"),
        "{text}"
    );
    let mine = parsed(&text);
    let hand = parsed(
        &include_str!("../../../armdyn/dev/ktk_probing/racing.toml")
            .replace("DATA_DIR", s(st.parent().unwrap()))
            .replace("#PROCESSING", "")
            .replace("#PROBING", ""),
    );
    assert_eq!(mine.gravity, [0.0, -9.81, 0.0]);
    assert_eq!(mine.sides, vec![armdyn::model::Side::Right]);
    let (mp, hp) = (mine.probing.unwrap(), hand.probing.unwrap());
    assert_eq!(mp.probe.as_deref(), Some("ktk-racing"));
    assert_eq!(mp.landmarks, hp.landmarks);
    for (k, v) in &hand.labels {
        assert_eq!(mine.labels.get(k), Some(v), "{k}");
    }
    // analyze with the file as init wrote it.
    let out = dir.path().join("out");
    let o = armdyn(&[
        "analyze",
        "--subject",
        s(&subject),
        "--static",
        s(&st),
        s(&full),
        "--out",
        s(&out),
        "--no-report",
    ]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    let csv = out.join("kinematics_racing_full.csv");
    // Flexion: racing pushes from near extension to about 110° (measured 7.6–109.3°);
    // physiological 0–150°. Forearm rotation (ISB zero at full supination): the pronated
    // grip of racing, measured 108–182°; 0–180° physiological, 190° allowed for the
    // landmarks' error (as in crates/cli/tests/it/real_data.rs).
    let (lo, hi, n) = range_of(&csv, "r_elbow_angle_fe_deg");
    eprintln!("elbow flexion {lo:.1}..{hi:.1}° over {n} frames");
    assert!(n == 700 && lo > 0.0 && lo < 20.0 && hi > 90.0 && hi < 150.0);
    let (lo, hi, _) = range_of(&csv, "r_elbow_angle_rot_deg");
    eprintln!("forearm rotation {lo:.1}..{hi:.1}°");
    assert!(lo > 90.0 && hi < 190.0, "{lo} {hi}");
    // No angle spike: the largest step is 14.5° per frame (1 000°/s, the push's extension).
    for c in ["r_elbow_angle_fe_deg", "r_elbow_angle_rot_deg"] {
        let d = largest_step(&csv_column(&csv, c));
        eprintln!("{c}: largest step {d:.1}°");
        assert!(d < 20.0, "{c}: {d}");
    }
    // The hand-written file gives the same angles but for the static window: init's map
    // also holds the glove and the sternum marker, whose stillness moves the stillest second
    // by 9 frames (475–544 against 484–553). Measured: 0.031°, 0.022° and 0.030° at most
    // (fe, aa, rot); 0.1° allowed.
    let hand_out = analyze(
        dir.path(),
        "hand",
        &include_str!("../../../armdyn/dev/ktk_probing/racing.toml")
            .replace("DATA_DIR", s(st.parent().unwrap()))
            .replace("#PROCESSING", "")
            .replace("#PROBING", ""),
        &["--static", s(&st), s(&full)],
    );
    let column = |p: &Path, c: &str| -> Vec<f64> {
        let mut r = csv::Reader::from_path(p).unwrap();
        let i = r.headers().unwrap().iter().position(|h| h == c).unwrap();
        r.records()
            .map(|x| x.unwrap()[i].parse::<f64>().unwrap_or(f64::NAN))
            .collect()
    };
    for c in [
        "r_elbow_angle_fe_deg",
        "r_elbow_angle_aa_deg",
        "r_elbow_angle_rot_deg",
    ] {
        let (a, b) = (
            column(&csv, c),
            column(&hand_out.join("kinematics_racing_full.csv"), c),
        );
        let d = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        eprintln!("{c}: {d:.3}° at most from the hand-written file's");
        assert!(d < 0.1, "{c}: {d}");
    }
    // The warnings, each judged (see above).
    let json: serde_json::Value =
        armdyn_testkit::read_json(out.join("kinematics_racing_full.json"));
    let warnings = json["warnings"].as_array().unwrap();
    let mut k = kinds(&out.join("kinematics_racing_full.json"));
    k.sort();
    k.dedup();
    assert_eq!(
        k,
        [
            "angle-range",
            "calibration",
            "load-spike",
            "sensor",
            "unused-input"
        ],
        "{warnings:#?}"
    );
    for name in ["RGH", "REM", "RRS", "RUS"] {
        assert!(e.contains(&format!("note: {name} probed in")), "{e}");
    }
    let spikes: Vec<&serde_json::Value> = warnings
        .iter()
        .filter(|w| w["kind"] == "load-spike")
        .collect();
    assert_eq!(spikes.len(), 1, "{spikes:#?}");
    assert!(spikes[0]["message"].as_str().unwrap().contains("r wrist"));
    let spike_frame = spikes[0]["frames"]["first"].as_u64().unwrap() as usize;
    assert_eq!(spike_frame, 200);
    // Real: each forearm and upper-arm marker has its largest acceleration of the trial within
    // two frames of the spike (the file counts frames from 1).
    let m = armdyn::kinematics::markers::MarkerData::read(&full, None).unwrap();
    for label in [
        "ForearmR1",
        "ForearmR2",
        "ForearmR3",
        "ArmR1",
        "ArmR2",
        "ArmR3",
    ] {
        let i = m.labels.iter().position(|l| l == label).unwrap();
        let x = &m.positions[i];
        let peak = (1..x.len() - 1)
            .map(|k| ((x[k + 1] - 2.0 * x[k] + x[k - 1]).norm(), k + 1))
            .filter(|(a, _)| a.is_finite())
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .unwrap()
            .1;
        assert!(
            peak.abs_diff(spike_frame) <= 2,
            "{label}: largest acceleration at frame {peak}"
        );
    }
    let range: Vec<&serde_json::Value> = warnings
        .iter()
        .filter(|w| w["kind"] == "angle-range")
        .collect();
    assert_eq!(range.len(), 1);
    let msg = range[0]["message"].as_str().unwrap();
    assert!(
        range[0]["side"] == "r"
            && msg.contains("r elbow: the carrying angle (aa) reaches 62°")
            && msg.contains("19 times"),
        "{msg}"
    );
    let unused: Vec<&str> = warnings
        .iter()
        .filter(|w| w["kind"] == "unused-input")
        .map(|w| w["message"].as_str().unwrap())
        .collect();
    assert!(
        unused.len() == 1 && unused[0].contains("r hand: its cluster markers RHA1 ('GloveR1')"),
        "{unused:?}"
    );
    assert!(warnings.iter().any(|w| w["kind"] == "sensor"));
}

/// Each check of init's probing assignment, with the input that triggers it (the racing trials
/// copied under other names into a temporary folder):
/// - a name whose side the position contradicts (the acromion's trial named `_L`): not used,
///   and without a shoulder no arm is left: refused, naming the trial and why;
/// - two names swapped across levels (the medial epicondyle's and the radial styloid's
///   trials): both not used, each with the distances that place it;
/// - a name without a side: the side from the position; a name naming no landmark, and a
///   second trial of one landmark: not used;
/// - trials without the probe's markers: refused, naming what is missing.
#[test]
fn init_probing_checks_each_assignment() {
    let Some((st, probing, _)) = racing_files() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let copy = |from: &Path, name: &str| {
        let to = dir.path().join(name);
        std::fs::copy(from, &to).unwrap();
        to
    };
    let [acromion, epicondyle, olecranon, radial, ulnar] = &probing[..] else {
        unreachable!()
    };
    let body = ["--mass", "65", "--height", "1.75", "--sex", "male"];
    // Side.
    let wrong_side = copy(acromion, "acromion_L.c3d");
    let (_, o) = init_probing(
        &st,
        &[
            wrong_side,
            epicondyle.clone(),
            radial.clone(),
            ulnar.clone(),
        ],
        &body,
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("probing trials not used: ")
            && e.contains("acromion_L.c3d (its name says side l, but its tip lies 123 mm from the r upper arm cluster, 500 mm from the l upper arm cluster: the name and the position disagree)"),
        "{e}"
    );
    // Level: the epicondyle's and the radial styloid's trials swapped.
    let (em, rs) = (
        copy(radial, "medial_epicondyle_R.c3d"),
        copy(epicondyle, "radial_styloid_R.c3d"),
    );
    let (_, o) = init_probing(&st, &[acromion.clone(), em, rs, ulnar.clone()], &body);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("medial_epicondyle_R.c3d (its name says REM, which is at the elbow, but its tip lies 298 mm from the r upper-arm cluster's centre and 150 mm from the forearm cluster's, which are 231 mm apart: distal of the elbow (wrist or hand): the name and the position disagree)")
            && e.contains("radial_styloid_R.c3d (its name says RRS, which is distal of the elbow (wrist or hand), but its tip lies 169 mm from the r upper-arm cluster's centre and 176 mm from the forearm cluster's"),
        "{e}"
    );
    // No side in the name, no landmark in the name, a landmark probed twice.
    let (no_side, unnamed, twice) = (
        copy(ulnar, "ulnar_styloid.c3d"),
        copy(olecranon, "trial_03.c3d"),
        copy(epicondyle, "MedialEpicondyleR.c3d"),
    );
    let (text, o) = init_probing(
        &st,
        &[
            acromion.clone(),
            epicondyle.clone(),
            twice,
            radial.clone(),
            no_side.clone(),
            unnamed,
        ],
        &body,
    );
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("MedialEpicondyleR.c3d is not used: REM is already probed in")
            && e.contains(
                "trial_03.c3d is not used: its name 'trial_03' names no landmark of the model"
            ),
        "{e}"
    );
    let flat = flat(&text);
    assert!(
        flat.contains("the name says 'ulnar styloid'; side r from the position: its tip lies 60 mm from the r hand cluster, 385 mm from the l hand cluster"),
        "{text}"
    );
    let p = parsed(&text).probing.unwrap();
    assert_eq!(p.landmarks["RUS"], s(&no_side));
    assert_eq!(p.landmarks.len(), 4);
    // No probe.
    let (_, o) = init_probing(&st, std::slice::from_ref(&st), &body);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("no known probe fits the probing trials: ktk-racing (Probe1, Probe2, Probe3, Probe4, Probe5, Probe6): ")
            && e.contains("holds 0 of its markers"),
        "{e}"
    );
}

/// Issue 23, W1: on the Lyon ISB set (labels renamed to spellings init knows), `R.Arm` — a
/// marker mid-forearm, 139 mm from the elbow centre — used to be proposed for the upper-arm
/// cluster. init now measures where it lies and proposes it for the forearm, saying why; a
/// subject file that maps it to the upper arm is refused by `analyze`, naming both segments.
#[test]
fn init_puts_the_lyon_forearm_marker_on_the_forearm() {
    let st = armdyn_testkit::shared().join("data-labs/derived/UpperLimbStatic_renamed.c3d");
    let flex =
        armdyn_testkit::shared().join("data-labs/derived/UpperLimbStatic_synthetic_flex.c3d");
    if !st.is_file() || !flex.is_file() {
        eprintln!("skipped: {} is not here", st.display());
        return;
    }
    let (text, o) = init(&st, &["--mass", "70", "--height", "1.75", "--sex", "male"]);
    eprintln!("{}", stderr(&o));
    let mine = parsed(&text);
    for (side, label) in [("R", "R.Arm"), ("L", "L.Arm")] {
        let on: Vec<&String> = mine
            .labels
            .iter()
            .filter(|(_, v)| *v == label)
            .map(|(k, _)| k)
            .collect();
        assert!(
            on.iter().all(|k| k.starts_with(&format!("{side}FA"))),
            "{label} is proposed as {on:?}"
        );
    }
    let flat = flat(&text);
    assert!(
        // Its name in the draft depends on the cluster names the marker-set table takes first.
        flat.contains("'R.Arm' (as RUA")
            && flat.contains(") is mapped to the r upper arm but lies on the r forearm")
            && flat.contains("proposed as RFA1"),
        "{text}"
    );
    // Mapped to the upper arm by hand: refused, naming the marker and both segments.
    let dir = tempfile::tempdir().unwrap();
    let wrong = text
        .replace("RFA1 = \"R.Arm\"", "RUA7 = \"R.Arm\"")
        .replace("LFA1 = \"L.Arm\"", "LUA7 = \"L.Arm\"");
    let subject = write(dir.path(), "lyon.toml", &wrong);
    let o = armdyn(&[
        "analyze",
        "--subject",
        s(&subject),
        "--static",
        s(&st),
        s(&flex),
        "--out",
        s(&dir.path().join("out")),
        "--no-report",
    ]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains(
            "labels.RUA7: RUA7 ('R.Arm') is mapped to the r upper arm but lies on the r forearm"
        ),
        "{e}"
    );
}

// ---- issue 23: the next lab's recording (the data-labs recordings) ----

/// The label map's lines `NAME = "label"` of a proposed file.
fn label_lines(text: &str) -> BTreeMap<String, String> {
    parsed(text).labels
}

/// `armdyn analyze` of `trial` with `static_trial`, the subject file `text`: the output CSV.
fn analyze_trial(dir: &Path, name: &str, text: &str, static_trial: &Path, trial: &Path) -> PathBuf {
    let out = analyze(dir, name, text, &["--static", s(static_trial), s(trial)]);
    let stem = trial.file_stem().unwrap().to_string_lossy().into_owned();
    out.join(format!("{stem}.csv"))
}

/// Largest absolute value of a column.
fn peak(csv: &Path, name: &str) -> f64 {
    let (lo, hi, _) = range_of(csv, name);
    lo.abs().max(hi.abs())
}

/// The Lyon ISB set (OpenMA), with its own labels and renamed: init knows its spellings from
/// the Lyon table, and a user's [marker_set] places `R.Arm` (mid-forearm in this recording)
/// on the forearm, where its name would not. (Without it, init proposes `R.Arm` for the upper
/// arm: the position check of issue 23 item 2 refuses that; here it is placed explicitly.)
/// The synthetic elbow flexion (0 → 80° → 0 about the epicondyle axis, the upper arm still)
/// gives an elbow flexion range near 80° and constant shoulder angles.
#[test]
fn lyon_init_then_analyze() {
    let (Some(original), Some(renamed), Some(flex)) = (
        shared_file("data-labs/openma/UpperLimbStatic.c3d"),
        shared_file("data-labs/derived/UpperLimbStatic_renamed.c3d"),
        shared_file("data-labs/derived/UpperLimbStatic_synthetic_flex.c3d"),
    ) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let set = write(
        dir.path(),
        "lyon_set.toml",
        "[marker_set]\nname = \"lyon, R.Arm on the forearm\"\n[[marker_set.marker]]\nlabel = \"R.Arm\"\nleft = \"L.Arm\"\ntracking = \"forearm\"\n",
    );
    let body = ["--mass", "70", "--height", "1.75", "--sex", "male"];
    let mut args = body.to_vec();
    args.extend(["--marker-set", s(&set)]);
    let (text, o) = init(&original, &args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        text.contains("labels named by the [marker_set] of"),
        "{text}"
    );
    let labels = label_lines(&text);
    for (k, v) in [
        ("REL", "R.Epi.Lat"),
        ("REM", "R.Epi.Med"),
        ("RRS", "R.Wrist.Rad"),
        ("RUS", "R.Wrist.Ulna"),
        ("RMH2", "R.D2M1"),
        ("RMH5", "R.D5M1"),
        ("RGH", "R.Acromion"),
        ("RUA1", "R.Biceps"),
        ("RFA1", "R.Arm"),
        ("LEL", "L.Epi.Lat"),
        ("LFA1", "L.Arm"),
    ] {
        assert_eq!(labels.get(k).map(String::as_str), Some(v), "{k}\n{text}");
    }
    // Lyon's wheelchair markers (R.FRM …) are no one's forearm.
    assert!(!labels.values().any(|v| v.contains("FRM")), "{labels:?}");
    // The draft carries the table: init reads it back from the draft itself.
    assert!(
        text.contains("[marker_set]\n")
            && text.contains("{ label = \"R.Arm\", left = \"L.Arm\", tracking = \"forearm\" },"),
        "{text}"
    );
    let draft = write(dir.path(), "draft.toml", &text);
    let mut again = body.to_vec();
    again.extend(["--marker-set", s(&draft)]);
    let (text2, o) = init(&original, &again);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(label_lines(&text2), labels);
    let csv = analyze_trial(dir.path(), "lyon_original", &text, &original, &original);
    let (lo, hi, n) = range_of(&csv, "r_elbow_angle_fe_deg");
    assert_eq!(n, 146);
    assert!(hi - lo < 2.0 && (60.0..75.0).contains(&lo), "{lo} {hi}");
    // The renamed labels and the synthetic flexion.
    let (text, o) = init(&renamed, &args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let csv = analyze_trial(dir.path(), "lyon_flex", &text, &renamed, &flex);
    for side in ["r", "l"] {
        let (lo, hi, n) = range_of(&csv, &format!("{side}_elbow_angle_fe_deg"));
        assert_eq!(n, 300);
        assert!(
            (78.0..86.0).contains(&(hi - lo)),
            "{side} elbow range {}",
            hi - lo
        );
        for c in ["fe", "aa", "rot"] {
            let (lo, hi, _) = range_of(&csv, &format!("{side}_shoulder_angle_{c}_deg"));
            assert!(hi - lo < 1.0, "{side} shoulder {c} range {}", hi - lo);
        }
    }
}

/// Rancho's wheelchair set: MAN XIP T10 for the thorax, `RTB` both the shoulder centre's
/// stand-in and an upper-arm marker (one label in two roles, no copied trajectory). The
/// static trial's `T3` is a frozen placeholder at the lab origin (issue 23 item 2 names it):
/// here its C7 line is left out by hand and the gravity set to the file's `+Z`, so the arm
/// runs without a thorax. With the pushrim force (lab-aligned, applied at the hand) the
/// shoulder moment grows.
#[test]
fn rancho_init_then_analyze_with_and_without_the_pushrim() {
    let (Some(st), Some(free)) = (
        shared_file("data-labs/rancho/5858_static.c3d"),
        shared_file("data-labs/rancho/5858_free.c3d"),
    ) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (text, o) = init(&st, &["--mass", "70", "--height", "1.75", "--sex", "male"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let labels = label_lines(&text);
    for (k, v) in [
        ("IJ", "MAN"),
        ("PX", "XIP"),
        ("T8", "T10"),
        ("RGH", "RTB"),
        ("RUA1", "RTB"),
        ("RUA2", "RUA"),
        ("REL", "RLEP"),
        ("REM", "RMEP"),
        ("RRS", "RRSP"),
        ("RUS", "RUSP"),
        ("RMH2", "RM3"),
        ("RFA1", "RULN"),
    ] {
        assert_eq!(labels.get(k).map(String::as_str), Some(v), "{k}\n{text}");
    }
    let text: String = text
        .lines()
        .filter(|l| *l != "C7 = \"T3\"  # 'T3' stands in for C7")
        .map(|l| {
            if l.starts_with("gravity = ") {
                "gravity = [0.0, 0.0, -9.81]".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    assert!(!label_lines(&text).contains_key("C7"));
    let csv = analyze_trial(dir.path(), "rancho", &text, &st, &free);
    let (lo, hi, n) = range_of(&csv, "r_elbow_angle_fe_deg");
    assert_eq!(n, 400);
    assert!((50.0..70.0).contains(&(hi - lo)), "elbow range {}", hi - lo);
    let without = peak(&csv, "r_shoulder_moment_fe_Nm");
    let pushrim = text.replacen(
        "# [sensor]\n",
        "[sensor]\nside = \"r\"\nchannels = [\"WHLCHR FX\", \"WHLCHR FY\", \"WHLCHR FZ\", \"WHLCHR TQ\", \"HAND ANGLE\", \"WHL ANGLE\"]\nscale = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]\nrotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\norigin = \"r_hand\"\nbias_seconds = 0.0\n",
        1,
    );
    assert_ne!(pushrim, text);
    let csv = analyze_trial(dir.path(), "rancho_pushrim", &pushrim, &st, &free);
    let with = peak(&csv, "r_shoulder_moment_fe_Nm");
    let force = peak(&csv, "r_shoulder_force_x_N");
    eprintln!(
        "rancho: elbow range {:.1}°, peak shoulder fe moment {without:.2} N·m without, {with:.2} N·m with the pushrim (|Fx| ≤ {force:.1} N)",
        hi - lo
    );
    assert!(with > without + 5.0, "{with} {without}");
}

/// OpenCap's augmented markers: init knows them; there is no IJ, PX or T8, so no thorax, and
/// the left arm, mirrored through the thorax, is refused with that reason (the draft still
/// written). The right arm alone, with OpenCap's Y-up gravity given, is analysed.
#[test]
fn opencap_right_arm_init_then_analyze() {
    let Some(walk) = shared_file("data-labs/opencap/walk.trc") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (text, o) = init(
        &walk,
        &[
            "--mass",
            "83",
            "--height",
            "1.86",
            "--sex",
            "male",
            "--static-frames",
            "100:101",
        ],
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("the left arm is mirrored into a right-equivalent arm through the thorax's sagittal plane, and there is no thorax: IJ, PX, T8 missing"),
        "{e}"
    );
    assert!(
        text.contains("# IJ = FILL_IN  # incisura jugularis: no label of the static trial is it"),
        "{text}"
    );
    let labels = label_lines(&text);
    for (k, v) in [
        ("C7", "C7_study"),
        ("RGH", "r_shoulder_study"),
        ("RUA1", "r_shoulder_study"),
        ("REL", "r_lelbow_study"),
        ("REM", "r_melbow_study"),
        ("RRS", "r_lwrist_study"),
        ("RUS", "r_mwrist_study"),
        ("LEL", "L_lelbow_study"),
    ] {
        assert_eq!(labels.get(k).map(String::as_str), Some(v), "{k}\n{text}");
    }
    let right: String = text
        .lines()
        .map(|l| match l {
            l if l.starts_with("sides = ") => "sides = [\"r\"]".to_string(),
            l if l.starts_with("gravity = ") => "gravity = [0.0, -9.81, 0.0]".to_string(),
            l => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    let csv = analyze_trial(dir.path(), "opencap", &right, &walk, &walk);
    let (lo, hi, n) = range_of(&csv, "r_elbow_angle_fe_deg");
    eprintln!("opencap: r elbow flexion {lo:.1}–{hi:.1}° in {n} of 222 frames");
    assert!(n > 50 && lo > 0.0 && hi < 150.0, "{lo} {hi} {n}");
    // The augmented markers are not rigid: the frames without a pose are named.
    let json = csv.with_extension("json");
    assert!(
        kinds(&json)
            .iter()
            .any(|k| k == "segment-missing" || k == "tracking-residual"),
        "{:?}",
        kinds(&json)
    );
}

/// OpenSim's Rajagopal set: CLAV as IJ and C7 with no PX or T8 give the thorax of IJ, C7 and
/// the acromia (warned); the running trial is analysed with shoulder angles. The running
/// trial as a static trial is refused (not still), its draft written. arm26's three markers
/// are refused, naming the medial epicondyle and ulnar styloid it lacks, with the draft's
/// FILL_IN lines.
#[test]
fn opensim_rajagopal_and_arm26_init() {
    let (Some(st), Some(run)) = (
        shared_file("data-labs/opensim-rajagopal/subject01_static.trc"),
        shared_file("data-labs/opensim-rajagopal/subject01_run.trc"),
    ) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let body = ["--mass", "75", "--height", "1.8", "--sex", "male"];
    let (text, o) = init(&st, &body);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{e}");
    assert!(
        e.contains("defined from IJ, C7 and the acromia RAC and LAC"),
        "{e}"
    );
    let labels = label_lines(&text);
    for (k, v) in [
        ("IJ", "CLAV"),
        ("RAC", "RACR"),
        ("RGH", "RSJC"),
        ("REL", "RLEL"),
        ("REM", "RMEL"),
        ("RRS", "RFAradius"),
        ("RUS", "RFAulna"),
        ("RFA1", "RFAsuperior"),
        ("LAC", "LACR"),
    ] {
        assert_eq!(labels.get(k).map(String::as_str), Some(v), "{k}\n{text}");
    }
    assert_eq!(parsed(&text).gravity, [0.0, -9.81, 0.0]);
    let csv = analyze_trial(dir.path(), "rajagopal", &text, &st, &run);
    let (lo, hi, n) = range_of(&csv, "r_elbow_angle_fe_deg");
    let (slo, shi, sn) = range_of(&csv, "r_shoulder_angle_fe_deg");
    eprintln!(
        "rajagopal run: r elbow {lo:.1}–{hi:.1}°, r shoulder fe {slo:.1}–{shi:.1}°, peak r shoulder fe moment {:.2} N·m",
        peak(&csv, "r_shoulder_moment_fe_Nm")
    );
    assert_eq!((n, sn), (510, 510));
    assert!(
        (35.0..60.0).contains(&(hi - lo)) && (30.0..60.0).contains(&(shi - slo)),
        "{lo} {hi} {slo} {shi}"
    );
    let (text, o) = init(&run, &body);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("the static trial is not still"),
        "{}",
        stderr(&o)
    );
    assert!(
        text.contains("# PX = FILL_IN") && text.contains("IJ = \"CLAV\""),
        "{text}"
    );
    let Some(arm26) = data("opensim-arm26/arm26_elbow_flex.trc") else {
        return;
    };
    let (text, o) = init(&arm26, &body);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("no arm of the isb-clusters model") && e.contains("REM, RUS"),
        "{e}"
    );
    assert!(
        text.contains("# REM = FILL_IN  # r medial epicondyle: no label of the static trial is it")
            && text.contains("# RUS = FILL_IN  # r ulnar styloid")
            && text.contains("# analyze REFUSES this file as it stands"),
        "{text}"
    );
    let labels = label_lines(&text);
    assert_eq!(
        labels.get("REL").map(String::as_str),
        Some("r_humerus_epicondyle")
    );
    assert_eq!(
        labels.get("RRS").map(String::as_str),
        Some("r_radius_styloid")
    );
}

/// A force platform that is not in the floor (a handle at hand height, its axes turned 90°
/// about the vertical) is proposed as the hand's sensor with the rotation and the origin that
/// its FORCE_PLATFORM parameters give (issue 23: no silent sensor default, and the axes read
/// from the file where it holds them); the same plate in the floor is not proposed.
#[test]
fn a_force_platform_off_the_floor_is_proposed_with_its_axes() {
    let dir = tempfile::tempdir().unwrap();
    let lab = dir.path().join("lab");
    let o = armdyn(&["synth", "--out", s(&lab)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let with_plate = |name: &str, centre: [f64; 3]| plate_trial(dir.path(), &lab, name, centre);
    let body = ["--mass", "30", "--height", "1.35", "--sex", "male"];
    let (text, o) = init(&with_plate("handle.c3d", [0.3, 0.2, 1.0]), &body);
    assert!(o.status.success(), "{}", stderr(&o));
    let flat = flat(&text);
    assert!(
        flat.contains("force platform 1 (channels Fx1 Fy1 Fz1 Mx1 My1 Mz1) is not in the floor"),
        "{text}"
    );
    assert!(
        text.contains(
            "# rotation = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]  # proposed"
        ),
        "{text}"
    );
    // The measurement origin: ORIGIN leads from it to the surface centre, along −Z here.
    assert!(
        text.contains("# origin_m = [0.3, 0.2, 1.04]  # proposed"),
        "{text}"
    );
    assert!(
        text.contains("# reports = \"force_by_hand\"  # proposed"),
        "{text}"
    );
    // Uncommented, the proposal is a valid [sensor] with that rotation.
    let mut open = String::new();
    let mut inside = false;
    for l in text.lines() {
        if l.starts_with("# [sensor]") {
            inside = true;
            open.push_str("[sensor]\n");
            continue;
        }
        if inside && (l.starts_with('[') || l.starts_with("# [")) {
            inside = false;
        }
        if inside && l.ends_with("# proposed") {
            open.push_str(l.trim_start_matches("# ").trim_end_matches("  # proposed"));
            open.push('\n');
        } else if !inside {
            open.push_str(l);
            open.push('\n');
        }
    }
    let subject = parsed(&open);
    let sensor = subject.sensor.expect("the uncommented [sensor]");
    assert_eq!(
        sensor.rotation,
        Some([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    );
    // The same plate in the floor is a gait plate: no sensor proposed.
    let (text, o) = init(&with_plate("floor.c3d", [0.3, 0.2, 0.0]), &body);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!flat_text_has_sensor(&text), "{text}");
}

/// The virtual lab's static trial (in `lab`) with a type-2 force platform, as `dir/name`:
/// channels Fx1 … Mz1, its X along lab +Y, Y along lab −X, Z up, its surface centre at
/// `centre`.
pub(crate) fn plate_trial(dir: &Path, lab: &Path, name: &str, centre: [f64; 3]) -> PathBuf {
    use armdyn_c3d::parameters::Parameter;
    let m = armdyn::kinematics::markers::MarkerData::read(&lab.join("static.c3d"), None).unwrap();
    let frames = m.frame_count();
    let points: Vec<Vec<[f64; 3]>> = m
        .positions
        .iter()
        .map(|p| p.iter().map(|v| [v.x, v.y, v.z]).collect())
        .collect();
    // Plate X along lab +Y, Y along lab −X, Z up; corners in its quadrants (+x+y, −x+y, −x−y,
    // +x−y), 0.2 m square, its surface centre at `centre`; ORIGIN 40 mm along −Z.
    let (x, y) = ([0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]);
    let corner = |sx: f64, sy: f64| -> [f64; 3] {
        std::array::from_fn(|i| centre[i] + 0.1 * (sx * x[i] + sy * y[i]))
    };
    let corners: Vec<f32> = [
        corner(1., 1.),
        corner(-1., 1.),
        corner(-1., -1.),
        corner(1., -1.),
    ]
    .iter()
    .flatten()
    .map(|v| *v as f32)
    .collect();
    let path = dir.join(name);
    armdyn_c3d::C3dWriter::new(m.rate_hz)
        .points(m.labels.clone(), "m", points)
        .analogs(
            m.rate_hz,
            ["Fx1", "Fy1", "Fz1", "Mx1", "My1", "Mz1"]
                .map(String::from)
                .to_vec(),
            vec!["N".into(); 6],
            vec![vec![0.0; frames]; 6],
        )
        .parameter("FORCE_PLATFORM", Parameter::ints("USED", vec![], vec![1]))
        .parameter("FORCE_PLATFORM", Parameter::ints("TYPE", vec![1], vec![2]))
        .parameter(
            "FORCE_PLATFORM",
            Parameter::floats("CORNERS", vec![3, 4, 1], corners),
        )
        .parameter(
            "FORCE_PLATFORM",
            Parameter::floats("ORIGIN", vec![3, 1], vec![0.0, 0.0, -0.04]),
        )
        .parameter(
            "FORCE_PLATFORM",
            Parameter::ints("CHANNEL", vec![6, 1], vec![1, 2, 3, 4, 5, 6]),
        )
        .write_to_path(&path)
        .unwrap();
    path
}

/// Whether a draft proposes a `[sensor]` (its channels as a proposed line).
fn flat_text_has_sensor(text: &str) -> bool {
    text.lines()
        .any(|l| l.starts_with("# channels = [") && l.ends_with("# proposed"))
}

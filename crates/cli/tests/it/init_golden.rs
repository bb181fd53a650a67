//! The exact text `armdyn init` writes, pinned: each case's subject file is compared byte
//! for byte with `tests/golden/init/NAME.toml` (the armdyn version in its first line aside).
//! Each case runs in a folder of its own that holds its recordings (linked where they are
//! shared data), so the paths the file names are the same on every machine.
//! `ARMDYN_UPDATE_GOLDEN=1` writes the files anew.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::armdyn;
use crate::init::{plate_trial, prefixed_trial};
use armdyn_testkit::{data, shared, stderr};

const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/init");

/// `armdyn init ARGS…` run in `dir`; its stdout must be `NAME.toml` and its exit code `code`.
fn check(name: &str, dir: &Path, args: &[&str], code: i32) {
    let o = Command::new(env!("CARGO_BIN_EXE_armdyn"))
        .arg("init")
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run armdyn");
    assert_eq!(o.status.code(), Some(code), "{name}: {}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap().replacen(
        concat!("(armdyn ", env!("CARGO_PKG_VERSION"), ")"),
        "(armdyn VERSION)",
        1,
    );
    let path = Path::new(GOLDEN).join(format!("{name}.toml"));
    if std::env::var_os("ARMDYN_UPDATE_GOLDEN").is_some() {
        std::fs::write(&path, &text).unwrap();
    }
    let want = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if text != want {
        let line = text
            .lines()
            .zip(want.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(text.lines().count().min(want.lines().count()));
        panic!(
            "{name}: the text differs from {} at line {}:\n{}",
            path.display(),
            line + 1,
            text
        );
    }
}

/// A folder holding links to `files` (by their names).
fn linked(files: &[PathBuf]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for f in files {
        std::os::unix::fs::symlink(f, dir.path().join(f.file_name().unwrap())).unwrap();
    }
    dir
}

/// The virtual lab: with and without the body values, with a force/torque sensor's analog
/// channels and subject prefixes, and with a force platform off the floor.
#[test]
fn init_writes_the_golden_text_for_the_virtual_lab() {
    let dir = tempfile::tempdir().unwrap();
    let lab = dir.path().join("lab");
    let o = armdyn(&["synth", "--out", lab.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    prefixed_trial(dir.path(), &lab);
    plate_trial(dir.path(), &lab, "handle.c3d", [0.3, 0.2, 1.0]);
    let body = ["--mass", "30", "--height", "1.35", "--sex", "male"];
    let with = |file: &'static str| [&["--static", file][..], &body[..]].concat();
    check("virtual_lab", dir.path(), &with("lab/static.c3d"), 0);
    check(
        "virtual_lab_fill_in",
        dir.path(),
        &["--static", "lab/static.c3d"],
        0,
    );
    check("sensor_channels", dir.path(), &with("prefixed.c3d"), 0);
    check("force_platform", dir.path(), &with("handle.c3d"), 0);
}

/// Real recordings (skipped where the shared data are absent): pyomeca's labels, Plug-in
/// Gait's measurements, its refused isb-clusters draft, Theia3D's poses, the wheelchair TRC's
/// static frames, the racing set's probing trials, Lyon's `--marker-set`.
#[test]
fn init_writes_the_golden_text_for_real_recordings() {
    if let Some(f) = data("pyomeca/markers_analogs.c3d") {
        let d = linked(&[f]);
        check("pyomeca", d.path(), &["--static", "markers_analogs.c3d"], 0);
    }
    if let Some(f) = data("kineticstoolkit/kinematics_tennis_serve.c3d") {
        let d = linked(&[f]);
        let st = ["--static", "kinematics_tennis_serve.c3d"];
        check("tennis_plug_in_gait", d.path(), &st, 0);
        let isb = [&st[..], &["--preset", "isb-clusters"]].concat();
        check("tennis_refused", d.path(), &isb, 1);
    }
    if let Some(f) = data("ezc3d-testfiles/C3DRotationExample.c3d") {
        let d = linked(&[f]);
        let args = ["--static", "C3DRotationExample.c3d", "--mass", "75"];
        check("theia3d", d.path(), &args, 0);
    }
    if let Some(f) = data("fei-nta-wheelchair-propulsion/trial-03/wc3.trc") {
        let d = linked(&[f]);
        let args = ["--static", "wc3.trc", "--static-frames", "484:493"];
        check("wheelchair", d.path(), &args, 1);
    }
    let k = "kineticstoolkit/kinematics_racing";
    let probed = [
        "acromion",
        "medial_epicondyle",
        "olecrane",
        "radial_styloid",
        "ulnar_styloid",
    ]
    .map(|l| format!("{k}_probing_{l}_R.c3d"));
    let files: Option<Vec<PathBuf>> = std::iter::once(format!("{k}_static.c3d"))
        .chain(probed)
        .map(|f| data(&f))
        .collect();
    if let Some(files) = files {
        let d = linked(&files);
        let names: Vec<&str> = files
            .iter()
            .map(|f| f.file_name().unwrap().to_str().unwrap())
            .collect();
        let mut args = vec!["--static", names[0], "--probing"];
        args.extend(&names[1..]);
        args.extend(["--height", "1.75"]);
        check("racing_probing", d.path(), &args, 0);
    }
    let lyon = shared().join("data-labs/openma/UpperLimbStatic.c3d");
    if lyon.is_file() {
        let d = linked(&[lyon]);
        std::fs::write(
            d.path().join("lyon_set.toml"),
            "[marker_set]\nname = \"lyon, R.Arm on the forearm\"\ntitle = \"Lyon's \\\"set\\\"\"\n[[marker_set.marker]]\nlabel = \"R.Arm\"\nleft = \"L.Arm\"\ntracking = \"forearm\"\n",
        )
        .unwrap();
        let args = [
            "--static",
            "UpperLimbStatic.c3d",
            "--marker-set",
            "lyon_set.toml",
        ];
        check("lyon_marker_set", d.path(), &args, 0);
    } else {
        eprintln!("skipped: {} is not here", lyon.display());
    }
}

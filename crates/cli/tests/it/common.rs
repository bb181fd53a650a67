//! What the command-line tests share: the binary run as a user runs it, its user errors, a
//! virtual lab written by `armdyn synth` and analysed by `armdyn analyze`, the pyomeca subject file and the guide's markerless
//! subject. The shared data, temporary folders and CSV columns are `armdyn-testkit`'s.

use armdyn_testkit::{s, stderr};
use std::path::Path;
use std::process::{Command, Output, Stdio};

/// The path of the `armdyn` binary Cargo built for these tests.
pub const BIN: &str = env!("CARGO_BIN_EXE_armdyn");

/// The `armdyn` binary run with `args`, no standard input, to its end.
pub fn armdyn(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("run armdyn")
}

/// Asserts a user error: exit 1 and, besides the `warning: ` and `note: ` lines, exactly one
/// line on stderr, `armdyn: error: …`, containing every `needle`.
pub fn assert_user_error(o: &Output, needles: &[&str]) {
    let all = stderr(o);
    assert_eq!(o.status.code(), Some(1), "stderr: {all}");
    let lines: Vec<&str> = all
        .trim_end()
        .lines()
        .filter(|l| !l.starts_with("warning: ") && !l.starts_with("note: "))
        .collect();
    assert_eq!(lines.len(), 1, "not one error line: {all}");
    let e = lines[0];
    assert!(e.starts_with("armdyn: error: "), "{e}");
    for n in needles {
        assert!(e.contains(n), "{n:?} not in {e:?}");
    }
}

/// `armdyn synth --config CONFIG --out OUT`, asserted to succeed: a virtual lab in `out`
/// (`subject.toml`, `static.c3d`, `dynamic.c3d` and the sensor's files).
pub fn synth(config: &Path, out: &Path) {
    let o = armdyn(&["synth", "--config", s(config), "--out", s(out)]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `armdyn analyze` on the virtual lab in `lab` (its `subject.toml`, `static.c3d` and
/// `dynamic.c3d`) into `out`, with the `extra` arguments after.
pub fn analyze_lab(lab: &Path, out: &Path, extra: &[&str]) -> Output {
    let (subject, st, trial) = (
        lab.join("subject.toml"),
        lab.join("static.c3d"),
        lab.join("dynamic.c3d"),
    );
    let mut args = vec![
        "analyze",
        "--subject",
        s(&subject),
        "--static",
        s(&st),
        s(&trial),
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    armdyn(&args)
}

/// The pyomeca box-handling trial's subject file (IRSST, Vicon): its subject and its label
/// map ([`armdyn_testkit::labels::PYOMECA`]).
pub fn pyomeca_subject() -> String {
    format!(
        "id = \"P\"
mass_kg = 60
height_m = 1.65
sex = \"female\"
{}",
        armdyn_testkit::labels::toml(&armdyn_testkit::labels::PYOMECA)
    )
}

/// The subject file of docs/guide.md §7 (markerless poses), as the guide gives it.
pub fn guide_poses_subject() -> String {
    let guide =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/guide.md"))
            .unwrap();
    let section = guide
        .split("## 7. Markerless poses")
        .nth(1)
        .expect("the guide's markerless section");
    let block = section.split("```toml\n").nth(1).unwrap();
    block.split("```").next().unwrap().to_string()
}

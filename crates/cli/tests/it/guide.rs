//! `docs/guide.md` works as written: every `armdyn` command of its `sh` blocks runs, in order,
//! in a fresh folder, and succeeds; its warning table names every kind of warning there is;
//! and its figures are there, as `docs/figures/markers.py` writes them.
//!
//! A block fenced ```` ```sh data=DIR ```` runs on the real recordings of `shared/data/DIR`:
//! in its own fresh folder holding copies of the files its commands name (an argument with
//! one `*` is a pattern, expanded as a shell would, sorted). It is skipped, with a message,
//! when they are not there.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common;
use armdyn_testkit::stderr;

fn guide() -> String {
    std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/guide.md"))
        .unwrap()
}

/// The guide's ```sh blocks: their data folder (`data=DIR`, if any) and command lines.
fn blocks(text: &str) -> Vec<(Option<String>, Vec<String>)> {
    let mut out: Vec<(Option<String>, Vec<String>)> = Vec::new();
    let mut inside = false;
    for line in text.lines() {
        let t = line.trim();
        if let Some(info) = t.strip_prefix("```") {
            let mut words = info.split_whitespace();
            inside = !inside && words.next() == Some("sh");
            if inside {
                let data = words.find_map(|w| w.strip_prefix("data=").map(str::to_string));
                out.push((data, Vec::new()));
            }
            continue;
        }
        if inside && !t.is_empty() {
            out.last_mut().unwrap().1.push(t.to_string());
        }
    }
    out
}

/// The file names in `dir` that `pattern` (one `*` at most) matches, sorted.
fn expand(pattern: &str, dir: &Path) -> Vec<String> {
    let Some((head, tail)) = pattern.split_once('*') else {
        return vec![pattern.to_string()];
    };
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.len() >= head.len() + tail.len() && n.starts_with(head) && n.ends_with(tail))
        .collect();
    names.sort();
    names
}

/// Runs `commands` in `dir`, each as the guide writes it: all must succeed.
fn run(commands: &[String], dir: &Path) {
    for c in commands {
        let args: Vec<String> = c.split_whitespace().flat_map(|a| expand(a, dir)).collect();
        assert_eq!(args[0], "armdyn", "{c}");
        let o = Command::new(common::BIN)
            .args(&args[1..])
            .current_dir(dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "`{c}` failed: {}", stderr(&o));
    }
}

#[test]
fn the_guides_commands_run_as_written() {
    let dir = tempfile::tempdir().unwrap();
    let all = blocks(&guide());
    let plain: Vec<String> = all
        .iter()
        .filter(|(d, _)| d.is_none())
        .flat_map(|(_, c)| c.clone())
        .collect();
    assert!(plain.len() >= 4, "{plain:?}");
    run(&plain, dir.path());
    for f in [
        "results/dynamic.csv",
        "results/dynamic.json",
        "cropped/dynamic.csv",
        "lab-init.toml",
        "from-init/dynamic.csv",
    ] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
}

/// The blocks on real recordings (§8: `init --probing` on the racing set, then `analyze`).
#[test]
fn the_guides_commands_on_real_data_run_as_written() {
    let all = blocks(&guide());
    let with_data: Vec<&(Option<String>, Vec<String>)> =
        all.iter().filter(|(d, _)| d.is_some()).collect();
    assert!(!with_data.is_empty(), "the guide's racing block");
    for (data, commands) in with_data {
        let data = data.as_deref().unwrap();
        let src = armdyn_testkit::shared().join("data").join(data);
        if !src.is_dir() {
            eprintln!("skipped: {} is not here", src.display());
            continue;
        }
        let dir = tempfile::tempdir().unwrap();
        for c in commands {
            for a in c.split_whitespace() {
                for name in expand(a, &src) {
                    let from = src.join(&name);
                    if from.is_file() && !dir.path().join(&name).exists() {
                        std::fs::copy(&from, dir.path().join(&name)).unwrap();
                    }
                }
            }
        }
        run(commands, dir.path());
        if commands.iter().any(|c| c.contains("tennis_serve")) {
            let text = std::fs::read_to_string(dir.path().join("serve.toml")).unwrap();
            assert!(
                text.contains("preset = \"plug-in-gait-upper\"")
                    && text.contains("# r_elbow_width_mm = FILL_IN"),
                "{text}"
            );
        } else if data == "kineticstoolkit" {
            let text = std::fs::read_to_string(dir.path().join("racing.toml")).unwrap();
            // The paths as the user gave them, relative to the subject file's folder.
            assert!(
                text.contains("RGH = \"kinematics_racing_probing_acromion_R.c3d\""),
                "{text}"
            );
            assert!(
                dir.path()
                    .join("racing/kinematics_racing_full.csv")
                    .is_file()
            );
        }
    }
}

#[test]
fn the_guide_explains_every_warning() {
    let text = guide();
    for (i, k) in armdyn::warning::WarningKind::ALL.iter().enumerate() {
        assert_eq!(k.index(), i);
        let row = format!("| `{}` |", k.name());
        assert!(text.contains(&row), "the guide's table lacks {row}");
    }
}

/// Every figure of the guide is in docs/, and the marker-placement figures are what their
/// generator writes (run with python3; skipped, with a message, without it).
#[test]
fn the_guides_figures_are_there_and_reproducible() {
    let docs = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs");
    let text = guide();
    let figures: Vec<&str> = text
        .split("](figures/")
        .skip(1)
        .filter_map(|s| s.split(')').next())
        .collect();
    for want in [
        "markers-isb-clusters.svg",
        "markers-theia3d.svg",
        "markers-probing.svg",
        "markers-plug-in-gait-upper.svg",
    ] {
        assert!(figures.contains(&want), "the guide does not show {want}");
    }
    for f in &figures {
        assert!(docs.join("figures").join(f).is_file(), "{f}");
    }
    let out = tempfile::tempdir().unwrap();
    let o = Command::new("python3")
        .arg(docs.join("figures/markers.py"))
        .arg(out.path())
        .output();
    let Ok(o) = o else {
        eprintln!("skipped: python3 is not here to regenerate the figures");
        return;
    };
    assert!(o.status.success(), "{}", stderr(&o));
    for f in figures.iter().filter(|f| f.starts_with("markers-")) {
        let made = std::fs::read_to_string(out.path().join(f)).unwrap();
        let committed = std::fs::read_to_string(docs.join("figures").join(f)).unwrap();
        assert!(
            made == committed,
            "docs/figures/{f} is not what docs/figures/markers.py writes: run `python3 docs/figures/markers.py`"
        );
    }
}

/// Guide §9 with the sensor: the draft `init` writes from the virtual lab's static trial has no
/// `[sensor]` (the static trial has no analog channels), and its loads are the arm's alone, as
/// the guide says with their peak; with the `[sensor]` table of `lab/subject.toml` copied in,
/// as the guide says to, the peak is §2's. Both numbers are the guide's own text.
#[test]
fn the_guides_init_section_runs_with_the_sensor() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let guide = guide();
    let section = &guide[guide.find("## 9. Start with `armdyn init`").unwrap()..];
    let section = &section[..section.find("\n## 10.").unwrap()];
    let run_ok = |args: &[&str]| {
        let o = Command::new(common::BIN)
            .args(args)
            .current_dir(d)
            .output()
            .unwrap();
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        stderr(&o)
    };
    run_ok(&["synth", "--out", "lab"]);
    let analyse = |subject: &str, out: &str| {
        let err = run_ok(&[
            "analyze",
            "--subject",
            subject,
            "--static",
            "lab/static.c3d",
            "lab/dynamic.c3d",
            "--out",
            out,
            "--no-report",
        ]);
        let json: serde_json::Value = armdyn_testkit::read_json(d.join(out).join("dynamic.json"));
        let peak = json["columns"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["column"] == "r_shoulder_moment_fe_Nm")
            .unwrap()["peak_abs"]
            .as_f64()
            .unwrap();
        (peak, err)
    };
    let (with_sensor, _) = analyse("lab/subject.toml", "results");
    run_ok(&[
        "init",
        "--static",
        "lab/static.c3d",
        "--mass",
        "30",
        "--height",
        "1.35",
        "--sex",
        "male",
        "--out",
        "lab-init.toml",
    ]);
    let draft = std::fs::read_to_string(d.join("lab-init.toml")).unwrap();
    assert!(!draft.lines().any(|l| l.trim() == "[sensor]"), "{draft}");
    let (alone, err) = analyse("lab-init.toml", "from-init");
    assert!(err.contains("no [sensor]"), "{err}");
    // The guide's figures, to the digits it prints.
    let text = section.replace('\n', " ");
    for (what, v) in [("from-init", alone), ("results", with_sensor)] {
        assert!(
            text.contains(&format!("{v:.2} N·m")),
            "§9 should give {what}'s {v:.2} N·m"
        );
    }
    assert!((alone - with_sensor).abs() > 1.0, "{alone} {with_sensor}");
    // The guide's step: the [sensor] table of lab/subject.toml copied into the draft.
    let lab = std::fs::read_to_string(d.join("lab/subject.toml")).unwrap();
    let start = lab.find("[sensor]").unwrap();
    let end = lab[start + 1..]
        .find("\n[")
        .map_or(lab.len(), |e| start + 1 + e);
    std::fs::write(
        d.join("lab-init.toml"),
        format!("{draft}\n{}\n", &lab[start..end]),
    )
    .unwrap();
    let (copied, err) = analyse("lab-init.toml", "from-init-sensor");
    assert!(!err.contains("no [sensor]"), "{err}");
    assert!(
        (copied - with_sensor).abs() < 0.005,
        "with the sensor copied in: {copied} N·m, §2: {with_sensor} N·m"
    );
}

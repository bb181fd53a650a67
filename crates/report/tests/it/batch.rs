//! The batch (`armdyn analyze --study`): every subject's trials written with their pages, a
//! bad trial failing alone.

use armdyn::analyze::AngleSequences;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Two subjects of the virtual lab, one trial each plus one unreadable trial: the readable
/// ones are written per subject, the bad one fails alone.
#[test]
fn every_subject_is_written_and_a_bad_trial_fails_alone() {
    let dir = std::env::temp_dir().join(format!("armdyn-batch-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut entries = String::new();
    for (id, iro) in [("A1", 0), ("B1", 30)] {
        let mut cfg: armdyn::synth::SynthConfig =
            toml::from_str(&format!("duration_s = 1.5\niro_deg = {iro}")).unwrap();
        cfg.subject.id = id.into();
        let lab = dir.join(id);
        armdyn::synth::run(&cfg, Path::new("<test>"), &lab).unwrap();
        // A1's trial is cropped to its frames 11–60 (as the file counts them).
        entries.push_str(&format!(
            "[[groups.subjects]]\nsubject = \"{id}/subject.toml\"\nstatic = \"{id}/static.c3d\"\ntrials = [{}]\n",
            if id == "B1" {
                "\"B1/dynamic.c3d\", \"B1/missing.c3d\""
            } else {
                "{ file = \"A1/dynamic.c3d\", frames = [11, 60] }"
            }
        ));
    }
    let group = |name: &str, body: &str| format!("[[groups]]\nname = \"{name}\"\n{body}");
    let (a, b) = entries.split_at(entries.find("[[groups.subjects]]\nsubject = \"B1").unwrap());
    std::fs::write(
        dir.join("study.toml"),
        format!("{}\n{}", group("healthy", a), group("affected", b)),
    )
    .unwrap();
    let calls = AtomicUsize::new(0);
    let r = armdyn_study::analyze_study_trials(
        &dir.join("study.toml"),
        &dir.join("out"),
        &AngleSequences::default(),
        Some(armdyn_report::STUDY_PAGES),
        &|_, _| {
            calls.fetch_add(1, Ordering::Relaxed);
        },
    )
    .unwrap();
    assert_eq!(r.outcomes.len(), 3);
    assert_eq!(r.failed(), 1);
    assert_eq!(calls.load(Ordering::Relaxed), 4, "start + one per trial");
    for id in ["A1", "B1"] {
        for ext in ["csv", "sto", "json", "html"] {
            assert!(
                dir.join(format!("out/{id}/dynamic.{ext}")).is_file(),
                "{id} {ext}"
            );
        }
    }
    let summary = |id: &str| -> serde_json::Value {
        serde_json::from_str(
            &std::fs::read_to_string(dir.join(format!("out/{id}/dynamic.json"))).unwrap(),
        )
        .unwrap()
    };
    assert_eq!(summary("A1")["frames"], 50);
    assert_eq!(summary("A1")["first_frame"], 11);
    assert_eq!(summary("B1")["first_frame"], 1);
    // An id that cannot name a folder is refused before anything runs.
    let sub = dir.join("A1/subject.toml");
    let text = std::fs::read_to_string(&sub).unwrap();
    std::fs::write(&sub, text.replace("id = \"A1\"", "id = \"../escape\"")).unwrap();
    let e = armdyn_study::analyze_study_trials(
        &dir.join("study.toml"),
        &dir.join("out2"),
        &AngleSequences::default(),
        None,
        &|_, _| {},
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("../escape") && e.contains("output folder"),
        "{e}"
    );
    assert!(!dir.join("escape").exists() && !dir.join("out2").exists());
    std::fs::write(&sub, text).unwrap();
    let bad = r.outcomes.iter().find(|o| o.result.is_err()).unwrap();
    let msg = bad.result.as_ref().unwrap_err().to_string();
    assert!(msg.contains("B1") && msg.contains("missing.c3d"), "{msg}");
    std::fs::remove_dir_all(&dir).unwrap();
}

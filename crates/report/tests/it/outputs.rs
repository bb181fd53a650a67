//! The demo's files: every file the study reports is one of `planned_outputs` (which the CLI
//! checks against the inputs before writing), every path it returns exists after the move
//! from its temporary folder, and no temporary file or folder is left. A second demo into the
//! same folder replaces the first.

use std::path::{Path, PathBuf};

fn tree(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if e.file_type().unwrap().is_dir() {
            tree(&p, out);
        }
        out.push(p);
    }
}

#[test]
fn the_demo_writes_its_planned_outputs_and_leaves_no_temporary_file() {
    let dir = armdyn_testkit::temp_path("study-outputs");
    for round in 0..2 {
        let s = armdyn_report::demo(&dir).unwrap();
        let planned = armdyn_report::report::planned_outputs(&dir);
        for f in &s.study.files {
            assert!(f.is_file(), "round {round}: {} missing", f.display());
            assert!(
                planned.contains(f),
                "{} is not a planned output",
                f.display()
            );
        }
        for p in [&s.report, &s.study_file, &s.cohort_dir] {
            assert!(p.exists(), "{}", p.display());
        }
        assert!(s.study.files.contains(&s.report));
        let mut all = Vec::new();
        tree(&dir, &mut all);
        let temporary: Vec<_> = all
            .iter()
            .filter(|p| {
                let n = p.file_name().unwrap().to_string_lossy();
                n.starts_with(".armdyn-tmp.") || n.starts_with(".trial")
            })
            .collect();
        assert!(temporary.is_empty(), "round {round}: {temporary:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

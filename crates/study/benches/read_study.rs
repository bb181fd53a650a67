//! Peak memory of reading a study file (as `armdyn`'s `read_inputs` measures the other input
//! kinds, with the same harness): one near the 4 MiB limit, large the way a study file can
//! be, by its subject entries (two groups, each subject with four trials, one of them
//! cropped), and a realistic small one (two groups of four subjects). The decoded bytes are
//! the paths' and the group names' (`peak/dec`); `heap/res` is the heap peak against what
//! the parsed file holds.
//!
//! `cargo bench -p armdyn-study --bench read_study`. Linux only (reads /proc); prints a note
//! elsewhere.

#[path = "../../armdyn/benches/common/peak_memory.rs"]
mod peak_memory;

use armdyn_study::config::StudyFile;
use std::path::{Path, PathBuf};

/// Counts the heap bytes in use and their peak (see `peak_memory`).
#[global_allocator]
static HEAP: peak_memory::Heap = cap::Cap::new(std::alloc::System, usize::MAX);

/// A study file of two groups with `per_group` subjects each.
fn study(per_group: usize) -> String {
    let mut t = String::from("title = \"Bench\"\nalpha = 0.05\n");
    for g in ["healthy", "affected"] {
        t += &format!("\n[[groups]]\nname = \"{g}\"\n");
        for s in 0..per_group {
            let id = format!("{g}_{s:06}");
            t += &format!(
                "[[groups.subjects]]\nsubject = \"{id}/subject.toml\"\nstatic = \"{id}/static.c3d\"\n\
                 trials = [\"{id}/flexion1.c3d\", \"{id}/flexion2.c3d\", \"{id}/abduction1.c3d\", \
                 {{ file = \"{id}/abduction2.c3d\", frames = [120, 900] }}]\n"
            );
        }
    }
    t
}

fn read(kind: &str, dir: &Path) -> (Box<dyn std::any::Any>, usize) {
    let file = match kind {
        "study file" => "study.toml",
        "study file, small" => "study_small.toml",
        other => panic!("unknown kind {other}"),
    };
    // The files it names do not exist: read as the batch analysis reads it (the parse and
    // the checks that need no file).
    let s = StudyFile::read_for_batch(&dir.join(file)).unwrap();
    let n = s
        .groups
        .iter()
        .map(|g| {
            g.name.len()
                + g.subjects
                    .iter()
                    .map(|e| {
                        e.subject.as_os_str().len()
                            + e.static_trial.as_ref().map_or(0, |p| p.as_os_str().len())
                            + e.trials
                                .iter()
                                .map(|t| t.path().as_os_str().len())
                                .sum::<usize>()
                    })
                    .sum::<usize>()
        })
        .sum();
    (Box::new(s), n)
}

fn main() {
    if peak_memory::child(&HEAP, read) {
        return;
    }
    if !peak_memory::supported() {
        println!("read_study: needs Linux /proc to measure peak memory; skipped");
        return;
    }
    let dir: PathBuf =
        std::env::temp_dir().join(format!("armdyn-read-study-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // About 3.8 MB, near the limit.
    let per_subject = study(1).len() - study(0).len();
    std::fs::write(dir.join("study.toml"), study(3_800_000 / per_subject)).unwrap();
    std::fs::write(dir.join("study_small.toml"), study(4)).unwrap();
    peak_memory::header();
    for (kind, file) in [
        ("study file", "study.toml"),
        ("study file, small", "study_small.toml"),
    ] {
        peak_memory::run(kind, &dir, file, &[]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

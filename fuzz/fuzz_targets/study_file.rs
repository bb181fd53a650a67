//! Fuzz the study-file parser (`StudyFile::parse`: TOML, then the checks) and its error
//! message. Paths in it are resolved against a folder that does not exist. Never a panic.
#![no_main]

use armdyn_study::StudyFile;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let file = Path::new("/nonexistent-armdyn-fuzz/study.toml");
    match StudyFile::parse(text, file) {
        Ok(s) => {
            for g in &s.groups {
                for subj in &g.subjects {
                    let _ = StudyFile::resolve(file, &subj.subject);
                }
            }
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
});

//! Fuzz the subject-file parser: what `SubjectFile::read` does after reading the text
//! (TOML into the struct, then `validate`), and the error message. Never a panic.
#![no_main]

use armdyn::subject::{ConfigError, SubjectFile};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let file = Path::new("fuzz/subject.toml");
    match toml::from_str::<SubjectFile>(text) {
        Ok(s) => {
            if let Err(e) = s.validate(file) {
                let _ = e.to_string();
            }
        }
        Err(e) => {
            let _ = ConfigError::from_toml(file, &e).to_string();
        }
    }
});

//! Fuzz the TRC parser (`MarkerData::from_trc`), with and without a unit override.
//! Never a panic; what it decodes stays within a small multiple of the text.
#![no_main]

use armdyn::kinematics::markers::MarkerData;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let file = Path::new("fuzz.trc");
    for units in [None, Some("mm")] {
        match MarkerData::from_trc(text, file, units) {
            Ok(m) => {
                let decoded: usize = m.positions.iter().map(|p| p.len() * 24).sum();
                assert!(
                    decoded <= 64 * text.len() + (1 << 20),
                    "decoded {decoded} bytes from {}",
                    text.len()
                );
            }
            Err(e) => {
                let _ = e.to_string();
            }
        }
    }
});

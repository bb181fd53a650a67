//! Fuzz the sensor CSV reader (`AnalogChannels::from_csv`, which reads a file: the input is
//! written to a file in a private temporary folder first). The first bytes choose the
//! `[sensor.csv]` settings (header rows, columns, time column, rate, low-pass, frames), the
//! rest is the file. Never a panic.
#![no_main]

use armdyn::analyze::AnalogChannels;
use armdyn::subject::SubjectFile;
use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;

const SUBJECT: &str = r#"
id = "F"
mass_kg = 70.0
height_m = 1.75
sex = "male"
sides = ["r"]
[sensor]
side = "r"
origin_m = [0.0, 0.0, 0.0]
rotation = [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]
[sensor.csv]
file = "{trial}.csv"
rate_hz = 240.0
force_columns = [1, 2, 3]
"#;

fn dir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let base = if std::path::Path::new("/dev/shm").is_dir() {
            PathBuf::from("/dev/shm")
        } else {
            std::env::temp_dir()
        };
        let d = base.join(format!("armdyn-fuzz-csv-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("temporary folder");
        d
    })
}

fuzz_target!(|data: &[u8]| {
    if data.len() < 4 {
        return;
    }
    let (head, body) = data.split_at(4);
    let subject: SubjectFile = toml::from_str(SUBJECT).expect("fixed subject");
    let mut sensor = subject.sensor.expect("fixed sensor");
    let mut csv = sensor.csv.take().expect("fixed csv");
    csv.header_rows = usize::from(head[0] % 4);
    csv.time_column = (head[0] & 0x80 != 0).then_some(usize::from(head[0] >> 4) % 8);
    let c = usize::from(head[1] % 8);
    csv.force_columns = [c, (c + 1) % 8, (c + 2) % 8];
    csv.moment_columns = (head[1] & 0x80 != 0).then_some([3, 4, 5]);
    csv.rate_hz = [50.0, 100.0, 240.0, 1000.0][usize::from(head[2] % 4)];
    csv.time_offset_s = f64::from(head[2] >> 4) * 0.01 - 0.05;
    let lowpass = if head[3] & 1 == 0 { 0.0 } else { 6.0 };
    let frames = usize::from(head[3] >> 1);
    let path = dir().join("t.csv");
    std::fs::write(&path, body).expect("write the input");
    let trial = dir().join("t.c3d");
    match AnalogChannels::from_csv(&sensor, &csv, &trial, 100.0, frames, lowpass) {
        Ok(_) => {}
        Err(e) => {
            let _ = e.to_string();
        }
    }
});

//! Peak memory of reading each input kind (C3D trial, as markers alone and as the analysis
//! reads it, TRC trial, sensor CSV, and each configuration kind: a subject file large by its
//! label entries and a realistic 2 kB one, synth and simulate configurations large by a
//! tabulated joint-angle profile) against the data it decodes, two ways (see
//! `common/peak_memory.rs`): the resident-size peak against the decoded arrays or label
//! strings (`peak/dec`), and the heap peak against what the result holds (`heap/res`). For
//! the sensor CSV the result is the channels resampled to the frames, so `peak/dec` (the
//! columns read) is its figure. The study file is measured by `armdyn-study`'s `read_study`.
//!
//! The inputs are written by the parent into a temporary folder.
//! `cargo bench -p armdyn --bench read_inputs`; `ARMDYN_BENCH_FRAMES` overrides the number
//! of frames (default 50 000). Linux only (reads /proc); prints a note elsewhere.

#[path = "common/peak_memory.rs"]
mod peak_memory;

use std::io::Write;
use std::path::{Path, PathBuf};

/// Counts the heap bytes in use and their peak (the system allocator underneath, zeroed
/// allocations included, so the resident-size figures are those without it): the decoded
/// data's own size is what the read leaves allocated (the result: arrays, strings, map
/// nodes), and the read's cost is the peak above what was in use before it.
#[global_allocator]
static HEAP: peak_memory::Heap = cap::Cap::new(std::alloc::System, usize::MAX);

const MARKERS: usize = 40;
const RATE: f64 = 100.0;

fn labels() -> Vec<String> {
    (0..MARKERS).map(|i| format!("M{i:02}")).collect()
}

fn position(i: usize, f: usize) -> [f64; 3] {
    let t = f as f64 / RATE;
    [
        100.0 * i as f64 + (t * 1.3).sin() * 37.123,
        50.0 * (t + i as f64).cos(),
        1000.0 + t * 3.0,
    ]
}

fn write_inputs(dir: &Path, frames: usize) {
    // C3D: markers and 6 analog channels at 10× the frame rate.
    let data: Vec<Vec<[f64; 3]>> = (0..MARKERS)
        .map(|i| (0..frames).map(|f| position(i, f)).collect())
        .collect();
    let an: Vec<Vec<f64>> = (0..6)
        .map(|c| {
            (0..frames * 10)
                .map(|s| ((c * s) as f64 * 1e-3).sin())
                .collect()
        })
        .collect();
    armdyn_c3d::C3dWriter::new(RATE)
        .points(labels(), "mm", data)
        .analogs(
            RATE * 10.0,
            ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
                .map(String::from)
                .to_vec(),
            vec!["N".into(); 6],
            an,
        )
        .write_to_path(dir.join("trial.c3d"))
        .unwrap();
    // TRC: the same markers as text.
    let mut w = std::io::BufWriter::new(std::fs::File::create(dir.join("trial.trc")).unwrap());
    writeln!(w, "PathFileType\t4\t(X/Y/Z)\ttrial.trc").unwrap();
    writeln!(w, "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames").unwrap();
    writeln!(
        w,
        "{RATE}\t{RATE}\t{frames}\t{MARKERS}\tmm\t{RATE}\t1\t{frames}"
    )
    .unwrap();
    let names: Vec<String> = labels().iter().map(|l| format!("{l}\t\t")).collect();
    writeln!(w, "Frame#\tTime\t{}", names.join("\t")).unwrap();
    let axes: Vec<String> = (1..=MARKERS).map(|i| format!("X{i}\tY{i}\tZ{i}")).collect();
    writeln!(w, "\t\t{}", axes.join("\t")).unwrap();
    writeln!(w).unwrap();
    for f in 0..frames {
        write!(w, "{}\t{}", f + 1, f as f64 / RATE).unwrap();
        for i in 0..MARKERS {
            let p = position(i, f);
            write!(w, "\t{:.5}\t{:.5}\t{:.5}", p[0], p[1], p[2]).unwrap();
        }
        writeln!(w).unwrap();
    }
    drop(w);
    // Sensor CSV at 10× the frame rate: time and six channels.
    let mut w = std::io::BufWriter::new(std::fs::File::create(dir.join("trial.csv")).unwrap());
    writeln!(w, "time,fx,fy,fz,mx,my,mz").unwrap();
    for s in 0..frames * 10 {
        let t = s as f64 / (RATE * 10.0);
        writeln!(
            w,
            "{t},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
            t.sin(),
            t.cos(),
            -t.sin(),
            0.1 * t.cos(),
            0.2 * t.sin(),
            0.3
        )
        .unwrap();
    }
    drop(w);
    // Subject file: near its 4 MiB limit, mostly label entries.
    let mut text = String::from(
        "id = \"BENCH\"\nmass_kg = 70.0\nheight_m = 1.75\nsex = \"male\"\nsides = [\"r\"]\n[labels]\n",
    );
    let mut k = 0;
    while text.len() < 3_800_000 {
        text += &format!("Lab_{k:07} = \"Canonical_label_{k:07}\"\n");
        k += 1;
    }
    std::fs::write(dir.join("subject.toml"), text).unwrap();
    std::fs::write(dir.join("subject_small.toml"), small_subject()).unwrap();
    // Synth and simulate configurations: what can make them large is a tabulated joint-angle
    // profile (`kind = "table"`), two float arrays near the 4 MiB limit together.
    let (times, values) = table_profile(250_000);
    std::fs::write(
        dir.join("synth.toml"),
        format!("duration_s = 10.0\n[shoulder.fe]\nkind = \"table\"\ntime_s = [{times}]\nvalue_deg = [{values}]\n"),
    )
    .unwrap();
    std::fs::write(
        dir.join("simulate.toml"),
        format!("duration_s = 10.0\n[elbow.fe]\nkind = \"table\"\ntime_s = [{times}]\nvalue_deg = [{values}]\n"),
    )
    .unwrap();
}

/// A realistic 2 kB subject file: anthropometry, two dozen labels, a calibrated sensor read
/// from a CSV, processing options.
fn small_subject() -> String {
    let mut t = String::from(
        "id = \"S01\"\nmass_kg = 31.5\nheight_m = 1.38\nsex = \"female\"\nage_years = 9.5\n\
         sides = [\"r\"]\nbsp = \"de-leva\"\n\n[labels]\n",
    );
    for (i, l) in [
        "C7", "T8", "IJ", "PX", "SC", "AC", "AA", "TS", "AI", "PC", "EM", "EL", "RS", "US", "MC2",
        "MC5", "UA1", "UA2", "UA3", "FA1", "FA2", "FA3",
    ]
    .iter()
    .enumerate()
    {
        t += &format!("r_{} = \"Subject01:R{l}{i}\"\n", l.to_lowercase());
    }
    t += "\n[sensor]\nside = \"r\"\norigin = \"r_hand\"\norigin_offset_m = [0.0, 0.0, 0.035]\n\
          rotation = [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]\ncalibration = [\n";
    for r in 0..6 {
        let row: Vec<String> = (0..6)
            .map(|c| {
                format!(
                    "{:.6}",
                    if r == c {
                        1.0
                    } else {
                        0.001 * (r * 6 + c) as f64
                    }
                )
            })
            .collect();
        t += &format!("  [{}],\n", row.join(", "));
    }
    t += "]\n\n[sensor.csv]\nfile = \"{trial}_ft.csv\"\nrate_hz = 1000.0\nforce_columns = [1, 2, 3]\n\
          moment_columns = [4, 5, 6]\nheader_rows = 1\ntime_column = 0\n\n[processing]\n\
          lowpass_hz = 6.0\nmax_gap_frames = 10\n";
    t
}

/// A tabulated profile of `n` samples: the times and the angles, as TOML array bodies.
fn table_profile(n: usize) -> (String, String) {
    let times: Vec<String> = (0..n).map(|k| format!("{:.5}", k as f64 * 1e-5)).collect();
    let values: Vec<String> = (0..n)
        .map(|k| format!("{:.2}", 30.0 * (k as f64 * 1e-5).sin()))
        .collect();
    (times.join(","), values.join(","))
}

/// In the child: reads one input kind, returns the result (kept alive while the heap it holds
/// is counted) and the bytes of the decoded arrays or strings.
fn read(kind: &str, dir: &Path, frames: usize) -> (Box<dyn std::any::Any>, usize) {
    use armdyn::kinematics::markers::MarkerData;
    let markers = |m: &MarkerData| m.positions.iter().map(|p| p.len() * 24).sum::<usize>();
    match kind {
        "C3D trial" => {
            let c = armdyn_c3d::read_file(dir.join("trial.c3d"), &Default::default()).unwrap();
            let n = c.points.xyz.len() * 8
                + c.points.residual.len() * 4
                + c.points.camera_mask.len()
                + c.analogs.data.len() * 8;
            (Box::new(c), n)
        }
        "C3D trial → markers" => {
            let m = MarkerData::read(&dir.join("trial.c3d"), None).unwrap();
            let n = markers(&m);
            (Box::new(m), n)
        }
        "C3D trial → markers + analogs" => {
            // What the analysis reads of a C3D trial (`analyze::read_trial`): the points moved
            // into MarkerData, then the analog samples moved out.
            let mut c = armdyn_c3d::read_file(dir.join("trial.c3d"), &Default::default()).unwrap();
            let m = MarkerData::take_from_c3d(&mut c, &dir.join("trial.c3d"), None).unwrap();
            let a = armdyn::analyze::AnalogChannels::take_from_c3d(&mut c);
            drop(c);
            let n = markers(&m) + a.data.len() * 8;
            (Box::new((m, a)), n)
        }
        "TRC trial → markers" => {
            let m = MarkerData::read(&dir.join("trial.trc"), None).unwrap();
            let n = markers(&m);
            (Box::new(m), n)
        }
        "sensor CSV" => {
            let subject: armdyn::subject::SubjectFile = toml::from_str(
                "id = \"B\"\nmass_kg = 70.0\nheight_m = 1.75\nsex = \"male\"\nsides = [\"r\"]\n\
                 [sensor]\nside = \"r\"\norigin_m = [0.0, 0.0, 0.0]\n\
                 rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n\
                 [sensor.csv]\nfile = \"{trial}.csv\"\nrate_hz = 1000.0\nforce_columns = [1, 2, 3]\n\
                 moment_columns = [4, 5, 6]\nheader_rows = 1\ntime_column = 0\n",
            )
            .unwrap();
            let sensor = subject.sensor.unwrap();
            let csv = sensor.csv.clone().unwrap();
            let a = armdyn::analyze::AnalogChannels::from_csv(
                &sensor,
                &csv,
                &dir.join("trial.c3d"),
                RATE,
                frames,
                0.0,
            )
            .unwrap();
            // The seven columns read (time and six channels, 10 samples per frame) plus the
            // resampled channels.
            let n =
                7 * frames * 10 * 8 + a.to_channels().iter().map(|c| c.len() * 8).sum::<usize>();
            (Box::new(a), n)
        }
        "subject file" => {
            let s = armdyn::subject::SubjectFile::read(&dir.join("subject.toml")).unwrap();
            let n = s.labels.iter().map(|(k, v)| k.len() + v.len()).sum();
            (Box::new(s), n)
        }
        "subject file, 2 kB" => {
            let s = armdyn::subject::SubjectFile::read(&dir.join("subject_small.toml")).unwrap();
            let n = s.labels.iter().map(|(k, v)| k.len() + v.len()).sum();
            (Box::new(s), n)
        }
        "synth config" => {
            let c = armdyn::synth::SynthConfig::read(&dir.join("synth.toml")).unwrap();
            let n = profile_floats(&c.shoulder.fe) * 8;
            (Box::new(c), n)
        }
        "simulate config" => {
            let c = armdyn::simulate::SimulationConfig::read(&dir.join("simulate.toml")).unwrap();
            let n = profile_floats(&c.elbow.fe) * 8;
            (Box::new(c), n)
        }
        other => panic!("unknown kind {other}"),
    }
}

/// The samples of a tabulated profile (times and angles).
fn profile_floats(p: &armdyn::profile::Profile) -> usize {
    match p {
        armdyn::profile::Profile::Table { time_s, value_deg } => time_s.len() + value_deg.len(),
        _ => 0,
    }
}

fn main() {
    let frames: usize = std::env::var("ARMDYN_BENCH_FRAMES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(50_000);
    if peak_memory::child(&HEAP, |kind, dir| read(kind, dir, frames)) {
        return;
    }
    if !peak_memory::supported() {
        println!("read_inputs: needs Linux /proc to measure peak memory; skipped");
        return;
    }
    let dir: PathBuf =
        std::env::temp_dir().join(format!("armdyn-read-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    write_inputs(&dir, frames);
    let size = |f: &str| std::fs::metadata(dir.join(f)).map_or(0, |m| m.len());
    println!(
        "read_inputs: {MARKERS} markers × {frames} frames at {RATE} Hz; C3D {:.1} MB, TRC {:.1} MB, \
         CSV {:.1} MB ({} rows), subject file {:.1} MB",
        size("trial.c3d") as f64 / 1e6,
        size("trial.trc") as f64 / 1e6,
        size("trial.csv") as f64 / 1e6,
        frames * 10,
        size("subject.toml") as f64 / 1e6
    );
    peak_memory::header();
    for (kind, file) in [
        ("C3D trial", "trial.c3d"),
        ("C3D trial → markers", "trial.c3d"),
        ("TRC trial → markers", "trial.trc"),
        ("C3D trial → markers + analogs", "trial.c3d"),
        ("sensor CSV", "trial.csv"),
        ("subject file", "subject.toml"),
        ("subject file, 2 kB", "subject_small.toml"),
        ("synth config", "synth.toml"),
        ("simulate config", "simulate.toml"),
    ] {
        peak_memory::run(
            kind,
            &dir,
            file,
            &[("ARMDYN_BENCH_FRAMES", frames.to_string())],
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

//! Benchmark: Monte Carlo uncertainty bands ([`armdyn::analyze::uncertainty`]) of a 15 s,
//! 100 Hz virtual-lab trial: 1 000 draws of all sources (BSP table, joint centres, marker
//! noise, cutoff), then the one-at-a-time draws of each source (200 each by default), on the
//! machine's cores (rayon across draws). Run with `cargo bench -p armdyn --bench uncertainty`;
//! `ARMDYN_BENCH_DRAWS` and `ARMDYN_BENCH_THREADS` change the draws and threads.

use armdyn::analyze::uncertainty::{UncertaintyConfig, uncertainty_bands};
use armdyn::analyze::{StaticTrial, TrialOptions, calibrate_subject};
use armdyn::synth::{SynthConfig, virtual_lab};
use std::path::Path;
use std::time::Instant;

/// This process's CPU time (user + system), s, from `/proc/self/stat` (clock ticks of 10 ms):
/// on a shared machine the wall time depends on the other processes, the CPU time much less.
fn cpu_s() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            // The fields after the command name's closing parenthesis; utime, stime are 14, 15.
            let rest = s.rsplit_once(')')?.1;
            let f: Vec<&str> = rest.split_whitespace().collect();
            Some((f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?) / 100.0)
        })
        .unwrap_or(f64::NAN)
}

fn main() {
    let env = |k: &str| std::env::var(k).ok().and_then(|s| s.parse::<usize>().ok());
    if let Some(t) = env("ARMDYN_BENCH_THREADS") {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()
            .ok();
    }
    let draws = env("ARMDYN_BENCH_DRAWS").unwrap_or(1000);
    // 15 s at 100 Hz: 1 501 frames.
    let cfg: SynthConfig = toml::from_str(
        "duration_s = 15.0\nmarker_noise_mm = 0.3\n[shoulder]\nfe = { kind = \"sine\", offset_deg = 75, amplitude_deg = 75, period_s = 4, phase_deg = -90 }\n[elbow]\nfe = { kind = \"sine\", offset_deg = 45, amplitude_deg = 30, period_s = 3 }",
    )
    .expect("config");
    let lab = virtual_lab(&cfg, Path::new("<bench>")).expect("virtual lab");
    let model = calibrate_subject(
        &lab.subject,
        Path::new("subject.toml"),
        &StaticTrial::data(&lab.static_markers),
    )
    .expect("model");
    let mc = UncertaintyConfig {
        draws,
        ..Default::default()
    };
    let opts = TrialOptions::default();
    let mut best = f64::INFINITY;
    let mut best_cpu = f64::INFINITY;
    let mut peak_width = 0.0;
    for _ in 0..3 {
        let (t0, c0) = (Instant::now(), cpu_s());
        let r = uncertainty_bands(&model, &lab.dynamic_markers, &lab.analogs, &opts, &mc)
            .expect("bands");
        best = best.min(t0.elapsed().as_secs_f64());
        best_cpu = best_cpu.min(cpu_s() - c0);
        peak_width = r
            .summary
            .columns
            .iter()
            .filter_map(|c| c.max_width)
            .fold(0.0, f64::max);
        std::hint::black_box(&r);
    }
    println!(
        "uncertainty bands: {draws} draws + {} one-at-a-time per source of a {}-frame trial on {} thread(s): {best:.2} s wall, {best_cpu:.2} s CPU (best of 3; widest band {peak_width:.2})",
        mc.decomposition(),
        lab.dynamic_markers.frame_count(),
        rayon::current_num_threads()
    );
}

//! Benchmarks (std::time, `cargo bench -p armdyn-study`):
//! - `study`: `run_study` over the demo cohort recorded with 3 trials per subject
//!   (8 subjects × 3 trials × 3 repetitions; 100 Hz, 14 s trials, 1 kHz sensor channels):
//!   calibration, analysis, repetitions, statistics, tables, figures and the report, without
//!   the demo's `[uncertainty]`;
//! - `study with uncertainty`: the same with the demo's `[uncertainty]` (10 draws of all
//!   sources and each of the 3 BSP tables alone, every trial re-analysed per draw);
//! - `demo`: `armdyn_report::demo` end to end (recording the 8-subject cohort in the virtual
//!   lab, writing its C3D files, the study, the report).
//!
//! Each is run a few times after a warm-up; the minimum and median are printed.

use std::time::Instant;

fn time(name: &str, runs: usize, mut f: impl FnMut()) {
    f(); // warm-up (page cache, rayon pool)
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    println!(
        "{name:<40} min {:8.3} s   median {:8.3} s   ({runs} runs, {} rayon threads)",
        t[0],
        t[t.len() / 2],
        rayon::current_num_threads()
    );
}

fn main() {
    let root = std::env::temp_dir().join(format!("armdyn-study-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let cohort = root.join("cohort");
    std::fs::create_dir_all(&cohort).unwrap();
    let s = Instant::now();
    let with_mc = armdyn_study::demo::write_cohort(&cohort, 3, None).unwrap();
    let study = cohort.join("study_plain.toml");
    let text = std::fs::read_to_string(&with_mc).unwrap();
    std::fs::write(
        &study,
        text.replace(armdyn_study::demo::DEMO_UNCERTAINTY, "\n"),
    )
    .unwrap();
    println!(
        "{:<40} {:8.3} s (once)",
        "record cohort 8 subjects × 3 trials",
        s.elapsed().as_secs_f64()
    );
    time("study 8 subjects × 3 trials", 5, || {
        let r = armdyn_report::run_study(&study, &|_, _| {}).unwrap();
        assert_eq!(r.repetition_count(), 8 * 3 * 3);
        assert!(r.uncertainty.is_none());
    });
    time("study 8 subjects × 3 trials, 13 draws", 5, || {
        let r = armdyn_report::run_study(&with_mc, &|_, _| {}).unwrap();
        assert_eq!(r.uncertainty.as_ref().unwrap().outcomes.len(), 10 + 3);
    });
    let demo_dir = root.join("demo");
    time("demo end to end (8 subjects × 1 trial)", 5, || {
        let _ = std::fs::remove_dir_all(&demo_dir);
        armdyn_report::demo(&demo_dir).unwrap();
    });
    std::fs::remove_dir_all(&root).unwrap();
}

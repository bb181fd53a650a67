//! Benchmark: kinematics and `analyze` on a 100 000-frame trial of the virtual lab (one core).
//! Run with `cargo bench -p armdyn --bench analyze`.
//!
//! Reports (best of 3): calibration, tracking (gap fill, 6 Hz zero-lag filter, cluster fits)
//! and joint angles; the whole analysis in memory (adds the segment rates, the sensor and the
//! Newton–Euler loads); and end to end from the C3D file to the written CSV/STO/JSON (the
//! tables are formatted on the rayon thread(s) while one more thread hands the formatted
//! blocks to the kernel).

use armdyn::analyze::{
    StaticTrial, TrialOptions, analyze_data, analyze_trial, calibrate_subject, write_outputs,
};
use armdyn::kinematics::angles::joint_angles;
use armdyn::kinematics::calibration::calibrate;
use armdyn::kinematics::tracking::{TrackingOptions, track};
use armdyn::rotation::Sequence;
use armdyn::synth::{SynthConfig, virtual_lab};
use std::path::Path;
use std::time::Instant;

fn best<T>(reps: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut out = None;
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t0 = Instant::now();
        let r = f();
        best = best.min(t0.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.expect("ran"))
}

fn main() {
    // One thread by default (the one-core figures); ARMDYN_BENCH_THREADS=2 shows what
    // the table formatting gains from a second core.
    let threads: usize = std::env::var("ARMDYN_BENCH_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
        .ok();
    // First, in a fresh process as OpenSim's was: after the 100 000-frame runs below have
    // freed their buffers the same 201 frames run ~35 % slower (the allocator's state).
    opensim_ratio();
    let frames: usize = std::env::var("ARMDYN_BENCH_FRAMES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000);
    let cfg: SynthConfig = toml::from_str(&format!(
        "duration_s = {}\nmarker_noise_mm = 0.3\n[shoulder]\nfe = {{ kind = \"sine\", offset_deg = 75, amplitude_deg = 75, period_s = 4, phase_deg = -90 }}\n[elbow]\nfe = {{ kind = \"sine\", offset_deg = 45, amplitude_deg = 30, period_s = 3 }}",
        (frames - 1) as f64 / 100.0
    ))
    .expect("config");
    let lab = virtual_lab(&cfg, Path::new("<bench>")).expect("virtual lab");
    let n = lab.dynamic_markers.frame_count();
    let opts = TrackingOptions::default();
    let (t_kin, _) = best(3, || {
        let cal = calibrate(
            &lab.static_markers,
            armdyn::model::Side::Right,
            &lab.subject.labels,
            Default::default(),
        )
        .expect("calibrate");
        let poses = track(&cal, &lab.dynamic_markers, &lab.subject.labels, &opts).expect("track");
        let th = poses.thorax.as_ref().expect("thorax");
        let a = [
            joint_angles(&th.rotation, &poses.upper_arm.rotation, Sequence::ZXY),
            joint_angles(
                &poses.upper_arm.rotation,
                &poses.forearm.rotation,
                Sequence::ZXY,
            ),
            joint_angles(
                &poses.forearm.rotation,
                &poses.hand.as_ref().expect("hand").rotation,
                Sequence::ZXY,
            ),
        ];
        std::hint::black_box(a);
    });
    println!(
        "kinematics (calibration + tracking + 6 Hz filter + angles): {n} frames in {:.3} s = {:.0} k frames/s",
        t_kin,
        n as f64 / t_kin / 1e3
    );
    let (t_all, _) = best(3, || {
        let model = calibrate_subject(
            &lab.subject,
            Path::new("subject.toml"),
            &StaticTrial::data(&lab.static_markers),
        )
        .expect("model");
        analyze_data(
            &model,
            &lab.dynamic_markers,
            &lab.analogs,
            &TrialOptions::default(),
        )
        .expect("analyze")
    });
    println!(
        "analyze in memory (kinematics + rates + sensor + loads): {:.3} s = {:.0} k frames/s",
        t_all,
        n as f64 / t_all / 1e3
    );
    // The chain solver (`[kinematics] solver = "chain"`): tracking alone, then the analysis
    // in memory and end to end.
    let mut chain_subject = lab.subject.clone();
    chain_subject.kinematics.solver = armdyn::config::Solver::Chain;
    let chain_opts = chain_subject.tracking();
    let cal = calibrate(
        &lab.static_markers,
        armdyn::model::Side::Right,
        &lab.subject.labels,
        Default::default(),
    )
    .expect("calibrate");
    let (t_chain, _) = best(3, || {
        track(&cal, &lab.dynamic_markers, &lab.subject.labels, &chain_opts).expect("chain")
    });
    println!(
        "chain tracking (gap fill + 6 Hz filter + one least-squares problem per frame): {:.3} s = {:.0} k frames/s",
        t_chain,
        n as f64 / t_chain / 1e3
    );
    let (t_chain_all, _) = best(3, || {
        let model = calibrate_subject(
            &chain_subject,
            Path::new("subject.toml"),
            &StaticTrial::data(&lab.static_markers),
        )
        .expect("model");
        analyze_data(
            &model,
            &lab.dynamic_markers,
            &lab.analogs,
            &TrialOptions::default(),
        )
        .expect("analyze")
    });
    println!(
        "analyze in memory with the chain: {:.3} s = {:.0} k frames/s",
        t_chain_all,
        n as f64 / t_chain_all / 1e3
    );
    if std::env::var_os("ARMDYN_BENCH_NO_FILES").is_some() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("armdyn-bench-{}", std::process::id()));
    let out = armdyn::synth::run(&cfg, Path::new("<bench>"), &dir).expect("synth");
    // Each run writes into a fresh directory: replacing the previous run's 56 MB files would
    // add their deletion (with this disk's `discard`, 40–90 ms) to the rename.
    let mut run = 0;
    let (t_e2e, _) = best(3, || {
        run += 1;
        let fresh = dir.join(format!("run{run}"));
        std::fs::create_dir_all(&fresh).expect("output directory");
        let model = calibrate_subject(
            &lab.subject,
            &out.subject_toml,
            &StaticTrial::file(&out.static_c3d),
        )
        .expect("model");
        let r = analyze_trial(&model, &out.dynamic_c3d, &TrialOptions::default()).expect("analyze");
        write_outputs(&model, &r, &fresh).expect("write")
    });
    {
        let model = calibrate_subject(
            &lab.subject,
            &out.subject_toml,
            &StaticTrial::file(&out.static_c3d),
        )
        .expect("model");
        let t0 = Instant::now();
        let c3d = armdyn_c3d::read_file(&out.dynamic_c3d, &Default::default()).expect("read");
        let t1 = Instant::now();
        let r = analyze_trial(&model, &out.dynamic_c3d, &TrialOptions::default()).expect("analyze");
        let t2 = Instant::now();
        let fresh = dir.join("split");
        std::fs::create_dir_all(&fresh).expect("output directory");
        write_outputs(&model, &r, &fresh).expect("write");
        let t3 = Instant::now();
        std::hint::black_box(c3d);
        println!(
            "  split: read C3D {:.3} s, analyze_trial (incl. its own read) {:.3} s, write outputs {:.3} s",
            (t1 - t0).as_secs_f64(),
            (t2 - t1).as_secs_f64(),
            (t3 - t2).as_secs_f64()
        );
    }
    let size = std::fs::metadata(&out.dynamic_c3d)
        .map(|m| m.len())
        .unwrap_or(0);
    println!(
        "analyze end to end (read {:.1} MB C3D, write CSV/STO/JSON): {:.3} s = {:.0} k frames/s",
        size as f64 / 1e6,
        t_e2e,
        n as f64 / t_e2e / 1e3
    );
    // The same, replacing the files of a previous run.
    let (t_over, _) = best(3, || {
        let model = calibrate_subject(
            &lab.subject,
            &out.subject_toml,
            &StaticTrial::file(&out.static_c3d),
        )
        .expect("model");
        let r = analyze_trial(&model, &out.dynamic_c3d, &TrialOptions::default()).expect("analyze");
        write_outputs(&model, &r, &dir).expect("write")
    });
    println!(
        "  replacing a previous run's outputs: {:.3} s = {:.0} k frames/s",
        t_over,
        n as f64 / t_over / 1e3
    );
    let (t_chain_e2e, _) = best(3, || {
        run += 1;
        let fresh = dir.join(format!("run{run}"));
        std::fs::create_dir_all(&fresh).expect("output directory");
        let model = calibrate_subject(
            &chain_subject,
            &out.subject_toml,
            &StaticTrial::file(&out.static_c3d),
        )
        .expect("model");
        let r = analyze_trial(&model, &out.dynamic_c3d, &TrialOptions::default()).expect("analyze");
        write_outputs(&model, &r, &fresh).expect("write")
    });
    println!(
        "analyze end to end with the chain: {:.3} s = {:.0} k frames/s",
        t_chain_e2e,
        n as f64 / t_chain_e2e / 1e3
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The chain against OpenSim 4.6's inverse kinematics on the same frames: the virtual-lab case
/// of `dev/opensim_ik/` (armdyn's chain built in OpenSim, the same 201 frames of 13 markers,
/// least squares); OpenSim's time is the one its script measured (`ik.json`, the solver alone,
/// best of 3), armdyn's the chain's tracking of the same file (best of 200).
fn opensim_ratio() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("dev/opensim_ik/virtual_lab");
    let Ok(text) = std::fs::read_to_string(dir.join("ik.json")) else {
        return;
    };
    let golden: serde_json::Value = serde_json::from_str(&text).expect("ik.json");
    let opensim = golden["timing"]["frames_per_s"].as_f64().expect("timing");
    let cfg: SynthConfig = toml::from_str(
        "duration_s = 2.0\nmarker_noise_mm = 0.5\niro_deg = 30\n[soft_tissue]\namplitude_mm = 5.0",
    )
    .expect("config");
    let lab = virtual_lab(&cfg, Path::new("<bench>")).expect("virtual lab");
    let mut subject = lab.subject.clone();
    subject.kinematics.solver = armdyn::config::Solver::Chain;
    subject.kinematics.huber_mm = 0.0;
    subject.processing.lowpass_hz = 0.0;
    let opts = subject.tracking();
    let markers = armdyn::kinematics::markers::MarkerData::read(&dir.join("markers.trc"), None)
        .expect("markers.trc");
    let cal = calibrate(
        &lab.static_markers,
        armdyn::model::Side::Right,
        &lab.subject.labels,
        Default::default(),
    )
    .expect("calibrate");
    // Best of 200: one run is ~2.5 ms, short enough for the machine's noise to matter.
    let (t, _) = best(200, || {
        track(&cal, &markers, &lab.subject.labels, &opts).expect("chain")
    });
    let n = markers.frame_count() as f64;
    println!(
        "chain vs OpenSim IK on the same {n} frames: {:.0} frames/s vs {opensim:.0} frames/s (OpenSim 4.6, ik.json) = {:.0}x",
        n / t,
        n / t / opensim
    );
}

//! Benchmark: the Newton–Euler step (wrist → elbow → shoulder, lab and anatomical
//! components) over 1 000 000 frames on one core. Run with `cargo bench -p armdyn`.
//!
//! The kinematics are the original study's simulated movement (IRO 30°) tiled to one million frames;
//! output arrays are preallocated, so the timed loop allocates nothing. Reports the best of
//! several repetitions (the machine is shared).

use armdyn::dynamics::inverse_dynamics_into;
use armdyn::model::{ArmKinematics, ArmLoads, ArmParameters, ExternalWrench, SegmentKinematics};
use armdyn::simulate::{SimulationConfig, run};
use nalgebra::Vector3;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

const FRAMES: usize = 1_000_000;

fn frames() -> usize {
    std::env::var("ARMDYN_BENCH_FRAMES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(FRAMES)
}

fn tile(s: &SegmentKinematics) -> SegmentKinematics {
    let n = s.origin.len();
    let mut out = SegmentKinematics::with_capacity(frames());
    for k in 0..frames() {
        let i = k % n;
        out.origin.push(s.origin[i]);
        out.rotation.push(s.rotation[i]);
        out.angular_velocity.push(s.angular_velocity[i]);
        out.angular_acceleration.push(s.angular_acceleration[i]);
        out.com_acceleration.push(s.com_acceleration[i]);
    }
    out
}

fn main() {
    let config = SimulationConfig {
        iro_deg: vec![30.0],
        ..SimulationConfig::default()
    };
    let sim = run(&config, Path::new("<bench>")).expect("simulation");
    let params = ArmParameters::from(&sim.bsp);
    let k = &sim.runs[0].trajectory.kinematics;
    let kin = ArmKinematics {
        upper_arm: tile(&k.upper_arm),
        forearm: tile(&k.forearm),
        hand: tile(&k.hand),
    };
    let mut ext = ExternalWrench::none(frames());
    for (i, f) in ext.force.iter_mut().enumerate() {
        *f = Vector3::new(1.0, -2.0, 0.5 + (i % 7) as f64);
    }
    let g = Vector3::new(0.0, 0.0, -9.81);
    let mut loads = ArmLoads::default();
    inverse_dynamics_into(&params, &kin, &ext, &g, &mut loads).expect("warm-up");
    let mut best = f64::INFINITY;
    for _ in 0..(7 * (FRAMES / frames()).clamp(1, 100)) {
        let t0 = Instant::now();
        inverse_dynamics_into(&params, black_box(&kin), &ext, &g, &mut loads).expect("run");
        best = best.min(t0.elapsed().as_secs_f64());
        black_box(&loads);
    }
    println!(
        "newton_euler: {} frames in {:.2} ms (best of 7) = {:.1} M frames/s on one core",
        frames(),
        best * 1e3,
        frames() as f64 / best / 1e6
    );
}

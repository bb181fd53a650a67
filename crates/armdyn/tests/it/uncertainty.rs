//! Monte Carlo uncertainty bands (`armdyn::analyze::uncertainty`): the percentile code against
//! closed forms and a full sort, the draw pipeline against `analyze_data`, seeded
//! reproducibility, and bands that contain the truth of a virtual-lab trial whose true
//! parameters (de Leva table, the exact joint centres, its cutoff) are among the draws.

use armdyn::analyze::uncertainty::{
    TailQuantiles, UncertaintyConfig, nominal_loads, percentile_sorted, uncertainty_bands,
};
use armdyn::analyze::{StaticTrial, SubjectModel, TrialOptions, analyze_data, calibrate_subject};
use armdyn::synth::{SynthConfig, VirtualLab, virtual_lab};
use proptest::prelude::*;
use std::path::Path;

fn lab(duration_s: f64) -> (VirtualLab, SubjectModel) {
    let cfg: SynthConfig = toml::from_str(&format!(
        "duration_s = {duration_s}\nmarker_noise_mm = 0.3\n[shoulder]\nfe = {{ kind = \"sine\", offset_deg = 60, amplitude_deg = 40, period_s = 4, phase_deg = -90 }}\n[elbow]\nfe = {{ kind = \"sine\", offset_deg = 45, amplitude_deg = 30, period_s = 3 }}"
    ))
    .unwrap();
    let lab = virtual_lab(&cfg, Path::new("<test>")).unwrap();
    let model = calibrate_subject(
        &lab.subject,
        Path::new("subject.toml"),
        &StaticTrial::data(&lab.static_markers),
    )
    .unwrap();
    (lab, model)
}

/// 0, 1, …, n − 1 in a scrambled order: the type-7 percentile q is q (n − 1) exactly.
#[test]
fn percentiles_of_a_permuted_range_are_closed_form() {
    for n in [1usize, 2, 3, 10, 41, 1000, 1001] {
        let mut t = TailQuantiles::new(n, 0.025);
        for i in 0..n {
            t.push(((i * 7919) % n) as f64);
        }
        assert_eq!(t.count(), n);
        for q in [0.025, 0.975] {
            let want = q * (n - 1) as f64;
            assert!(
                (t.quantile(q) - want).abs() < 1e-9,
                "n {n} q {q}: {}",
                t.quantile(q)
            );
        }
        assert!((t.mean() - (n - 1) as f64 / 2.0).abs() < 1e-9);
    }
    // NaN is not a value.
    let mut t = TailQuantiles::new(5, 0.025);
    for v in [1.0, f64::NAN, 3.0] {
        t.push(v);
    }
    assert_eq!(t.count(), 2);
    assert!((t.quantile(0.975) - (1.0 + 0.975 * 2.0)).abs() < 1e-12);
}

proptest! {
    /// The tails give the same percentiles as sorting every value.
    #[test]
    fn tail_percentiles_equal_the_full_sort(
        values in proptest::collection::vec(-1e3f64..1e3, 1..400),
        extra in 0usize..50,
    ) {
        // Capacity for more values than pushed (NaN draws leave cells short).
        let mut t = TailQuantiles::new(values.len() + extra, 0.025);
        for &v in &values {
            t.push(v);
        }
        let mut sorted = values.clone();
        sorted.sort_by(f64::total_cmp);
        for q in [0.025, 0.975] {
            prop_assert_eq!(t.quantile(q), percentile_sorted(&sorted, q));
        }
    }
}

/// With nothing drawn, the draw pipeline (poses re-used, loads recomputed) gives exactly the
/// load columns of `analyze_data`.
#[test]
fn the_nominal_draw_is_the_analysis() {
    let (lab, model) = lab(3.0);
    for crop in [None, Some(armdyn::analyze::Crop::frames(40, 200).unwrap())] {
        same_as_analysis(
            &lab,
            &model,
            TrialOptions {
                crop,
                ..Default::default()
            },
        );
    }
}

fn same_as_analysis(lab: &VirtualLab, model: &SubjectModel, opts: TrialOptions) {
    let r = analyze_data(model, &lab.dynamic_markers, &lab.analogs, &opts).unwrap();
    let ours = nominal_loads(model, &lab.dynamic_markers, &lab.analogs, &opts).unwrap();
    assert_eq!(ours.len(), r.time_s.len() * 36);
    let mut row = Vec::new();
    let mut worst = 0.0f64;
    for k in 0..r.time_s.len() {
        row.clear();
        armdyn::output::push_load_values(&r.arms[0].loads, k, &mut row);
        for (c, v) in row.iter().enumerate() {
            let o = ours[k * 36 + c];
            assert_eq!(v.is_finite(), o.is_finite(), "frame {k} column {c}");
            if v.is_finite() {
                worst = worst.max((v - o).abs());
            }
        }
    }
    assert_eq!(worst, 0.0);
}

/// The same seed gives identical bands, on one thread as on several; another seed differs.
#[test]
fn a_seed_gives_the_same_bands_on_any_thread_count() {
    let (lab, model) = lab(2.0);
    let opts = TrialOptions::default();
    let mc = UncertaintyConfig {
        draws: 40,
        decomposition_draws: Some(10),
        seed: 7,
        ..Default::default()
    };
    let run = |threads: usize, mc: &UncertaintyConfig| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                uncertainty_bands(&model, &lab.dynamic_markers, &lab.analogs, &opts, mc).unwrap()
            })
    };
    let a = run(1, &mc);
    let b = run(3, &mc);
    let same = |x: &[f64], y: &[f64]| {
        x.len() == y.len()
            && x.iter()
                .zip(y)
                .all(|(p, q)| p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan()))
    };
    assert!(same(&a.lo, &b.lo) && same(&a.hi, &b.hi) && same(&a.mean, &b.mean));
    let other = run(
        2,
        &UncertaintyConfig {
            seed: 8,
            ..mc.clone()
        },
    );
    assert!(!same(&a.hi, &other.hi));
    assert_eq!(a.summary.sources.len(), 4, "{:?}", a.summary.sources);
}

/// The virtual lab's true parameters are among the draws (its table is de Leva, its joint
/// centres are exact, its cutoff is in the range): the 95 % bands contain the true loads at
/// nearly every frame. Away from the filter's edges (10 frames) the truth must lie inside the
/// band at ≥ 90 % of the frames of every anatomical moment column, and outside it by no more
/// than 2 % of the joint's peak |moment component| (the zero-lag filter's own error at the peaks of
/// acceleration is of that order: tests/it/virtual_lab.rs).
#[test]
fn the_bands_contain_the_truth_of_a_virtual_lab_trial() {
    let (lab, model) = lab(6.0);
    let opts = TrialOptions::default();
    let mc = UncertaintyConfig {
        draws: 200,
        decomposition_draws: Some(20),
        ..Default::default()
    };
    let r = uncertainty_bands(&model, &lab.dynamic_markers, &lab.analogs, &opts, &mc).unwrap();
    let n = r.time_s.len();
    let truth = &lab.trial.loads;
    let mut row = Vec::new();
    let skip = 10;
    let width = r.columns.len();
    let mut inside = vec![0usize; width];
    let mut worst_out = vec![0.0f64; width];
    let mut peak = vec![0.0f64; width];
    let mut checked = 0;
    for k in skip..n - skip {
        row.clear();
        armdyn::output::push_load_values(truth, k, &mut row);
        checked += 1;
        for c in 0..width {
            let (lo, hi, t) = (r.lo[k * width + c], r.hi[k * width + c], row[c]);
            assert!(lo <= hi, "{} frame {k}", r.columns[c]);
            peak[c] = peak[c].max(t.abs());
            if (lo..=hi).contains(&t) {
                inside[c] += 1;
            } else {
                worst_out[c] = worst_out[c].max((t - hi).max(lo - t));
            }
        }
    }
    // Per joint, the peak |true moment| over its anatomical components.
    let joint_peak = |c: usize| {
        let j = c / 12;
        (12 * j + 9..12 * j + 12)
            .map(|i| peak[i])
            .fold(0.0, f64::max)
    };
    for c in 0..width {
        let name = &r.columns[c];
        // Anatomical moments: fe aa rot of each joint.
        if !name.contains("_moment_")
            || name.contains("_moment_x")
            || name.contains("_moment_y")
            || name.contains("_moment_z")
        {
            continue;
        }
        let share = inside[c] as f64 / checked as f64;
        eprintln!(
            "{name}: truth inside the band at {:.1} % of frames, worst outside {:.4} N·m ({:.2} % of peak {:.3})",
            100.0 * share,
            worst_out[c],
            100.0 * worst_out[c] / joint_peak(c),
            joint_peak(c)
        );
        assert!(share >= 0.90, "{name}: {share}");
        assert!(
            worst_out[c] <= 0.02 * joint_peak(c),
            "{name}: {} of {}",
            worst_out[c],
            joint_peak(c)
        );
    }
    for j in &r.summary.joints {
        eprintln!("{j:?}");
        assert!(!j.dominant_moment.is_empty());
    }
}

/// With one source left, it is the one named as dominant at every joint, and the others get
/// no spread; with no source at all the bands collapse onto the nominal loads.
#[test]
fn the_decomposition_names_the_only_source_varied() {
    let (lab, model) = lab(2.0);
    let opts = TrialOptions::default();
    let quiet = UncertaintyConfig {
        draws: 30,
        decomposition_draws: Some(10),
        gh_sd_mm: 0.0,
        ejc_sd_mm: 0.0,
        wjc_sd_mm: 0.0,
        cutoff_half_width_hz: 0.0,
        marker_noise: false,
        bsp_tables: vec![armdyn_bsp::Table::DeLeva],
        ..Default::default()
    };
    let none =
        uncertainty_bands(&model, &lab.dynamic_markers, &lab.analogs, &opts, &quiet).unwrap();
    assert!(none.summary.sources.is_empty());
    let nominal = nominal_loads(&model, &lab.dynamic_markers, &lab.analogs, &opts).unwrap();
    for (c, v) in nominal.iter().enumerate() {
        if v.is_finite() {
            assert_eq!((none.lo[c], none.hi[c]), (*v, *v), "cell {c}");
        }
    }
    for (cfg, name) in [
        (
            UncertaintyConfig {
                gh_sd_mm: 5.0,
                ejc_sd_mm: 2.5,
                wjc_sd_mm: 2.5,
                ..quiet.clone()
            },
            "joint-centres",
        ),
        (
            UncertaintyConfig {
                bsp_tables: vec![armdyn_bsp::Table::DeLeva, armdyn_bsp::Table::Dumas2007],
                ..quiet.clone()
            },
            "bsp",
        ),
        (
            UncertaintyConfig {
                cutoff_half_width_hz: 1.0,
                ..quiet.clone()
            },
            "cutoff",
        ),
    ] {
        let r = uncertainty_bands(&model, &lab.dynamic_markers, &lab.analogs, &opts, &cfg).unwrap();
        assert_eq!(r.summary.sources.len(), 1);
        for j in &r.summary.joints {
            assert_eq!(j.dominant_moment, name, "{j:?}");
            assert_eq!(j.moment_sd_nm.len(), 1, "{j:?}");
            assert!(
                j.moment_sd_nm[name] > 0.0 && j.moment_sd_all_nm > 0.0,
                "{j:?}"
            );
        }
    }
}

/// `[uncertainty]`: the defaults are those the subject-file reference states, and bad values
/// are refused with the key named.
#[test]
fn the_uncertainty_table_has_its_documented_defaults_and_refuses_bad_values() {
    let d: UncertaintyConfig = toml::from_str("").unwrap();
    assert_eq!(d, UncertaintyConfig::default());
    assert_eq!(
        (
            d.draws,
            d.seed,
            d.gh_sd_mm,
            d.ejc_sd_mm,
            d.wjc_sd_mm,
            d.cutoff_half_width_hz
        ),
        (0, 1, 5.0, 2.5, 2.5, 1.0)
    );
    assert_eq!(d.decomposition_draws, None);
    assert_eq!(
        UncertaintyConfig {
            draws: 1000,
            ..d.clone()
        }
        .decomposition(),
        200
    );
    assert_eq!(
        UncertaintyConfig {
            draws: 50,
            ..d.clone()
        }
        .decomposition(),
        20
    );
    for (text, key) in [
        ("gh_sd_mm = -1.0", "uncertainty.gh_sd_mm"),
        ("wjc_sd_mm = nan", "uncertainty.wjc_sd_mm"),
        (
            "cutoff_half_width_hz = -0.5",
            "uncertainty.cutoff_half_width_hz",
        ),
        ("draws = 2000000", "uncertainty.draws"),
    ] {
        let c: UncertaintyConfig = toml::from_str(text).unwrap();
        let e = c.validate(Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains(key) && e.contains("s.toml"), "{text}: {e}");
    }
    assert!(toml::from_str::<UncertaintyConfig>("draw = 3").is_err());
}

/// Draws that lose frames the nominal analysis has are named: with the rejection threshold
/// just above the nominal (filtered) fit residual, noisy draws exceed it at some frames, and
/// the bands there are over fewer draws — a MissingResult warning per column names it.
#[test]
fn bands_over_fewer_draws_are_named() {
    let (lab, model) = lab(2.0);
    let opts = TrialOptions::default();
    let base = UncertaintyConfig {
        draws: 20,
        decomposition_draws: Some(0),
        ..Default::default()
    };
    let clean =
        uncertainty_bands(&model, &lab.dynamic_markers, &lab.analogs, &opts, &base).unwrap();
    assert!(
        clean.summary.warnings.is_empty(),
        "{:?}",
        clean.summary.warnings
    );
    // The nominal residual (the draws' filter keeps the same cutoff here).
    let poses = armdyn::kinematics::tracking::track(
        &model.calibrations[0],
        &lab.dynamic_markers,
        &model.subject.labels,
        &model.subject.tracking(),
    )
    .unwrap();
    let worst = poses
        .upper_arm
        .rms_m
        .iter()
        .copied()
        .filter(|r| r.is_finite())
        .fold(0.0, f64::max);
    let mut tight = model.clone();
    tight.subject.processing.reject_residual_mm = worst * 1000.0 * 1.02;
    let cfg = UncertaintyConfig {
        cutoff_half_width_hz: 0.0,
        bsp_tables: vec![],
        gh_sd_mm: 0.0,
        ejc_sd_mm: 0.0,
        wjc_sd_mm: 0.0,
        ..base
    };
    let r = uncertainty_bands(&tight, &lab.dynamic_markers, &lab.analogs, &opts, &cfg).unwrap();
    let named: Vec<_> = r
        .summary
        .warnings
        .iter()
        .filter(|w| w.kind == armdyn::warning::WarningKind::MissingResult)
        .collect();
    assert!(!named.is_empty());
    assert!(
        named.iter().any(|w| w
            .message
            .contains("r_elbow_moment_fe_Nm: at some frames only")),
        "{named:?}"
    );
}

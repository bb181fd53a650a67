//! `uncertainty` in a study file (issue 14, item 5): the group comparison repeated per Monte
//! Carlo draw on the demo cohort, whose truth is known (a large shoulder |F_fe| difference
//! between the groups, from their internal rotation): the per-draw pipeline against the
//! nominal study, the survival of the difference, and seeded reproducibility (on one thread
//! too).

use armdyn::analyze::uncertainty::Source;
use armdyn_report::run_study_in;
use armdyn_study::StudyResult;
use armdyn_study::headline::Test;
use armdyn_study::uncertainty::{DrawSet, mc_variables};
use std::path::{Path, PathBuf};

fn cohort(name: &str, uncertainty: &str) -> PathBuf {
    let dir = armdyn_testkit::fresh_dir(&format!("study-mc-{name}"));
    let study = armdyn_study::demo::write_cohort(&dir, 1, None).unwrap();
    let text = std::fs::read_to_string(&study).unwrap();
    assert!(text.contains(armdyn_study::demo::DEMO_UNCERTAINTY));
    std::fs::write(
        &study,
        text.replace(armdyn_study::demo::DEMO_UNCERTAINTY, uncertainty),
    )
    .unwrap();
    study
}

fn run(study: &Path, out: &str) -> StudyResult {
    let dir = study.parent().unwrap().join(out);
    run_study_in(study, &dir, &|_, _| {}).unwrap()
}

#[test]
fn the_comparison_is_repeated_per_draw_and_reproducible() {
    let spec = "\n[uncertainty]\ndraws = 8\nsource_draws = 2\nseed = 5\n";
    let study = cohort("a", spec);
    let r = run(&study, "one");
    let u = r.uncertainty.as_ref().expect("draws");
    assert_eq!(u.draws, 8);
    // All sources together, each table alone, two draws of each other source alone.
    assert_eq!(u.outcomes.len(), 8 + 3 + 3 * 2);
    assert_eq!(u.sources, Source::ALL.to_vec());

    // The draw that changes nothing (the BSP alone with the subjects' own table, de Leva)
    // is the nominal study: both tests of every load variable find the nominal clusters.
    let own = u
        .outcomes
        .iter()
        .find(|o| {
            o.set == DrawSet::Alone(Source::Bsp) && o.table == Some(armdyn_bsp::Table::DeLeva)
        })
        .unwrap();
    let names = mc_variables(r.curves);
    for (v, name) in names.iter().enumerate() {
        let s = r.spm_of(name).unwrap();
        for (test, nominal) in [
            (Test::Rft, s.significant()),
            (Test::Permutation, s.significant_permutation()),
        ] {
            let drawn = own.tests[v].of(test).unwrap();
            assert_eq!(drawn.len(), nominal.len(), "{name} {test:?}");
            for (d, c) in drawn.iter().zip(&nominal) {
                assert!(
                    (d.start - c.start).abs() < 1e-9 && (d.end - c.end).abs() < 1e-9,
                    "{name} {test:?}: {d:?} vs {c:?}"
                );
                assert!(
                    (d.p - c.p).abs() <= 1e-12 + 1e-9 * c.p,
                    "{name}: {d:?} {c:?}"
                );
            }
        }
    }

    // The large true difference: random field theory's shoulder F_fe cluster (9–90 %)
    // survives every draw, each table alone and each source alone.
    let fe = u.of("shoulder_force_fe_N").unwrap();
    let rft = fe.clusters.iter().find(|s| s.test == Test::Rft).unwrap();
    assert!(
        rft.cluster.start < 20.0 && rft.cluster.end > 80.0,
        "{rft:?}"
    );
    assert_eq!(rft.all.unwrap().of, 8, "{rft:?}");
    // Where it lies over the draws: every draw's matching clusters overlap 9–90 %.
    let e = rft.extent.unwrap();
    assert!(
        e.start[1] < rft.cluster.end && e.end[0] > rft.cluster.start,
        "{e:?}"
    );
    assert_eq!(rft.tables.len(), 3);
    assert!(rft.tables.iter().all(|t| t.1), "{rft:?}");
    for (name, c) in &rft.alone {
        assert_eq!(c.of, c.draws, "{name}: {rft:?}");
    }
    assert_eq!(
        rft.by_table.iter().map(|t| t.1.draws).sum::<usize>(),
        8,
        "the draws split by table"
    );

    // The bands hold the mean of the draws, and have a width.
    assert_eq!(u.bands.len(), 2 * names.len());
    let mut widest = 0.0f64;
    for b in &u.bands {
        for i in 0..b.mean.len() {
            assert!(
                b.lo[i] <= b.mean[i] && b.mean[i] <= b.hi[i],
                "{} {i}",
                b.variable
            );
            widest = widest.max(b.hi[i] - b.lo[i]);
        }
    }
    assert!(widest > 0.01, "{widest}");

    // The report leads with it; the tables are written.
    let html = std::fs::read_to_string(&r.report).unwrap();
    assert!(html.contains("<b>Robustness</b>"), "headline");
    let head = html.split("id=\"headline\"").nth(1).unwrap();
    let head = head.split("</p>").next().unwrap();
    assert!(
        head.contains("RFT 9–90 %: 8 of 8 draws, 3 of 3 tables alone"),
        "robustness sentence: {head}"
    );
    assert!(html.contains("id=\"robustness\""));
    assert!(html.contains("mc_shoulder_forces.svg"));
    let dir = r.out_dir.clone();
    for f in [
        "uncertainty.json",
        "uncertainty_draws.csv",
        "group_curves_mc.csv",
        "figures/mc_shoulder_forces.svg",
        "figures/mc_shoulder_moments.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let draws_csv = std::fs::read_to_string(dir.join("uncertainty_draws.csv")).unwrap();
    // One row per draw, variable and test at least.
    assert!(draws_csv.lines().count() > 17 * 6 * 2);

    // The same seed gives the same files; another seed other draws.
    let again = run(&study, "two");
    let read = |r: &StudyResult, f: &str| std::fs::read(r.out_dir.join(f)).unwrap();
    for f in [
        "uncertainty.json",
        "uncertainty_draws.csv",
        "group_curves_mc.csv",
        "figures/mc_shoulder_forces.svg",
    ] {
        assert_eq!(read(&r, f), read(&again, f), "{f}");
    }
    // On one thread too: the draws are merged in draw order.
    let single = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| run(&study, "three"));
    for f in ["uncertainty_draws.csv", "group_curves_mc.csv"] {
        assert_eq!(read(&r, f), read(&single, f), "{f} on one thread");
    }
    let other = cohort("b", &spec.replace("seed = 5", "seed = 6"));
    let o = run(&other, "one");
    assert_ne!(
        read(&r, "uncertainty_draws.csv"),
        read(&o, "uncertainty_draws.csv")
    );
    let _ = std::fs::remove_dir_all(study.parent().unwrap());
    let _ = std::fs::remove_dir_all(other.parent().unwrap());
}

/// The sources listed are the only ones drawn: BSP tables alone give as many draws as tables,
/// and a study without `uncertainty` has no robustness section.
#[test]
fn only_the_listed_sources_are_drawn() {
    let study = cohort(
        "c",
        "\n[uncertainty]\ndraws = 3\nsources = [\"bsp\"]\nbsp_tables = [\"de-leva\", \"dumas-2007\"]\n",
    );
    // A subject whose cutoff cannot be drawn (no half-width) is named for each of its trials.
    let a01 = study.parent().unwrap().join("affected/A01/subject.toml");
    let text = std::fs::read_to_string(&a01).unwrap();
    std::fs::write(
        &a01,
        format!("{text}\n[uncertainty]\ncutoff_half_width_hz = 0.0\n"),
    )
    .unwrap();
    let r = run(&study, "out");
    let u = r.uncertainty.as_ref().unwrap();
    assert_eq!(u.outcomes.len(), 3 + 2);
    assert!(
        u.warnings.is_empty(),
        "only the BSP is drawn: {:?}",
        u.warnings
    );
    assert!(u.outcomes.iter().all(|o| matches!(
        o.table,
        Some(armdyn_bsp::Table::DeLeva | armdyn_bsp::Table::Dumas2007)
    )));
    let text = std::fs::read_to_string(&study).unwrap().replace(
        "sources = [\"bsp\"]\n",
        "sources = [\"bsp\", \"cutoff\"]\nsource_draws = 1\n",
    );
    std::fs::write(&study, text).unwrap();
    let w = run(&study, "out2").warnings;
    let cutoff: Vec<&String> = w
        .iter()
        .filter(|w| w.contains("the cutoff cannot be drawn"))
        .collect();
    assert_eq!(cutoff.len(), 1, "{w:?}");
    assert!(
        cutoff[0].contains("A01") && cutoff[0].contains("cutoff_half_width_hz is 0"),
        "{}",
        cutoff[0]
    );
    // One group: no test per draw, the bands only (and no count pretends a test ran).
    let one = cohort("e", "\n[uncertainty]\ndraws = 2\nsources = [\"bsp\"]\n");
    let text = std::fs::read_to_string(&one).unwrap();
    let cut = text.match_indices("[[groups]]").nth(1).unwrap().0;
    std::fs::write(&one, &text[..cut]).unwrap();
    let r = run(&one, "out");
    assert!(r.no_test.is_some());
    let u = r.uncertainty.as_ref().unwrap();
    assert_eq!(u.bands.len(), mc_variables(r.curves).len());
    for v in &u.variables {
        assert!(v.clusters.is_empty());
        assert!(v.any_significant.iter().all(|(_, c)| c.draws == 0), "{v:?}");
    }
    let html = std::fs::read_to_string(&r.report).unwrap();
    assert!(
        html.contains("No group test ("),
        "descriptive robustness section"
    );
    let _ = std::fs::remove_dir_all(one.parent().unwrap());
    let none = cohort("d", "");
    let r = run(&none, "out");
    assert!(r.uncertainty.is_none());
    let html = std::fs::read_to_string(&r.report).unwrap();
    assert!(!html.contains("id=\"robustness\""));
    assert!(!r.out_dir.join("uncertainty.json").exists());
    let _ = std::fs::remove_dir_all(study.parent().unwrap());
    let _ = std::fs::remove_dir_all(none.parent().unwrap());
}

//! Agreement with spm1d 0.4.55 (golden values written by `dev/make_golden.py`).
//!
//! Run with `cargo test -p armdyn-stats --test golden -- --nocapture` to print the measured
//! differences per dataset. The permutation test's cluster p with the integral metric is
//! checked against spm1d's `MaxClusterIntegral` in [`integral`].

use armdyn_stats::{ClusterMetric, ttest2};
use serde_json::Value;

fn curves(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|c| {
            c.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn datasets() -> Vec<(String, Value)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let mut out: Vec<(String, Value)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .map(|p| {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            (name, armdyn_testkit::read_json(&p))
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

#[test]
fn at_least_three_two_tailed_and_one_one_tailed_dataset() {
    let d = datasets();
    let two = d
        .iter()
        .filter(|(_, g)| g["two_tailed"].as_bool().unwrap())
        .count();
    assert!(two >= 3, "{two} two-tailed datasets");
    assert!(d.len() > two, "no one-tailed dataset");
    let with_clusters = d
        .iter()
        .filter(|(_, g)| !g["clusters"].as_array().unwrap().is_empty());
    assert!(with_clusters.count() >= 3);
}

#[test]
fn rft_matches_spm1d() {
    for (name, g) in datasets() {
        let a = curves(&g["ya"]);
        let b = curves(&g["yb"]);
        let alpha = f(&g["alpha"]);
        let two_tailed = g["two_tailed"].as_bool().unwrap();
        let tt = ttest2(&a, &b).unwrap();
        let spm = tt.inference_rft(alpha, two_tailed).unwrap();

        let z: Vec<f64> = g["z"].as_array().unwrap().iter().map(f).collect();
        let dt = spm
            .t
            .iter()
            .zip(&z)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        let dfwhm = ((spm.fwhm - f(&g["fwhm"])) / f(&g["fwhm"])).abs();
        let dres = (spm.resels[1] - f(&g["resels"][1])).abs();
        let dz = (spm.t_critical - f(&g["zstar"])).abs();
        assert_eq!(spm.df, f(&g["df"]), "{name}");

        let gc = g["clusters"].as_array().unwrap();
        assert_eq!(spm.clusters.len(), gc.len(), "{name}: number of clusters");
        let (mut dend, mut dp, mut dext) = (0.0_f64, 0.0_f64, 0.0_f64);
        for (c, e) in spm.clusters.iter().zip(gc) {
            assert_eq!(i64::from(c.sign), e["sign"].as_i64().unwrap(), "{name}");
            dend = dend
                .max((c.start - f(&e["endpoints"][0])).abs())
                .max((c.end - f(&e["endpoints"][1])).abs());
            dext = dext.max((c.extent - f(&e["extent"])).abs());
            dp = dp.max((c.p - f(&e["p"])).abs());
        }
        eprintln!(
            "{name:38} max|dt| {dt:.1e}  rel dFWHM {dfwhm:.1e}  dR1 {dres:.1e}  dt* {dz:.1e}  \
             clusters {}  max|d end| {dend:.1e}  max|d extent| {dext:.1e}  max|dp| {dp:.1e}",
            gc.len()
        );
        assert!(dt < 1e-6, "{name}: t differs by {dt}");
        assert!(dfwhm < 1e-6, "{name}: FWHM differs by {dfwhm} (relative)");
        assert!(dz < 1e-3, "{name}: t* differs by {dz}");
        assert!(dend < 1e-3, "{name}: cluster ends differ by {dend}");
        assert!(dp < 1e-3, "{name}: cluster p differs by {dp}");
    }
}

#[test]
fn permutation_threshold_matches_spm1d() {
    let mut compared = 0;
    for (name, g) in datasets() {
        let Some(np) = g.get("nonparam") else {
            continue;
        };
        let a = curves(&g["ya"]);
        let b = curves(&g["yb"]);
        let two_tailed = g["two_tailed"].as_bool().unwrap();
        let tt = ttest2(&a, &b).unwrap();
        let perm = tt
            .inference_permutation(f(&g["alpha"]), two_tailed, 100_000, 0)
            .unwrap();
        assert!(perm.exact, "{name}");
        assert_eq!(
            perm.n_permutations as u64,
            np["n_perm"].as_u64().unwrap(),
            "{name}"
        );
        let dz = (perm.t_critical - f(&np["zstar"])).abs();
        eprintln!(
            "{name:38} permutations {:4} of {:4}  t* {:.6}  |dt*| {dz:.1e}  min p {:.4}  p_max {:.4}",
            perm.n_permutations, perm.n_relabelings, perm.t_critical, perm.min_p, perm.p_max
        );
        assert!(dz < 1e-9, "{name}: permutation t* differs by {dz}");
        // Same threshold and t curve, so the same clusters. Cluster p-values are not compared:
        // spm1d's non-parametric cluster p is capped at alpha and its metric integrates over
        // unit spacing; ours is the plain permutation p of the interpolated metric. Where
        // spm1d's p is below alpha they agree exactly: the `integral` module below.
        let integral = tt
            .inference_permutation_metric(
                f(&g["alpha"]),
                two_tailed,
                100_000,
                0,
                ClusterMetric::Integral,
            )
            .unwrap();
        let gc = np["clusters"].as_array().unwrap();
        assert_eq!(integral.clusters.len(), gc.len(), "{name}");
        for (c, e) in integral.clusters.iter().zip(gc) {
            let d = (c.start - f(&e["endpoints"][0]))
                .abs()
                .max((c.end - f(&e["endpoints"][1])).abs());
            assert!(d < 1e-9, "{name}: cluster ends differ by {d}");
            eprintln!(
                "{:38} cluster [{:.3}, {:.3}]  p {:.4} (spm1d {:.4})",
                "",
                c.start,
                c.end,
                c.p,
                f(&e["p"])
            );
        }
        compared += 1;
    }
    assert!(compared >= 4);
}

/// Permutation cluster p-values with the integral metric against spm1d 0.4.55's
/// `nonparam.ttest2(...).inference(alpha, two_tailed=False, iterations=-1,
/// cluster_metric='MaxClusterIntegral')` (all relabelings: exact, deterministic). The cohorts
/// and spm1d's outputs are written by `dev/spm1d_integral/make.py` (committed beside it).
///
/// `cargo test -p armdyn-stats --test golden integral -- --nocapture` prints the p-values.
///
/// The p-values agree exactly, the metric values do not: spm1d integrates `t − t*` with unit
/// spacing over the interpolated points of the observed cluster and over the nodes alone for
/// the relabelled ones, this crate over the interpolated points with their true spacing for
/// both. On these cohorts (clusters well apart in size) that changes no rank.
///
/// The extent metric is not compared: spm1d's null distribution of the extent counts the
/// nodes above t* while its observed extent is the interpolated length, so the two are on
/// different scales (two_bumps_5v5's small cluster: spm1d p = 0.0159, here 0.0079, both
/// lengths interpolated). The JSON keeps spm1d's extent p-values (`extent_clusters`) for
/// the record.
mod integral {
    use super::{curves, f};
    use armdyn_stats::{ClusterMetric, ttest2};
    use serde_json::Value;

    fn cohorts() -> Vec<Value> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("dev/spm1d_integral/spm1d_integral.json");
        let v = armdyn_testkit::read_json(path);
        v.as_array().unwrap().clone()
    }

    /// spm1d's p: exact below alpha, capped at alpha otherwise (and never below 1/n_perm).
    fn check(g: &Value, metric: ClusterMetric, key: &str) -> usize {
        let name = g["name"].as_str().unwrap();
        let alpha = f(&g["alpha"]);
        let tt = ttest2(&curves(&g["ya"]), &curves(&g["yb"])).unwrap();
        let perm = tt
            .inference_permutation_metric(alpha, false, 1_000_000, 0, metric)
            .unwrap();
        assert!(perm.exact, "{name}");
        assert_eq!(perm.n_permutations as u64, g["n_perm"].as_u64().unwrap());
        assert!(
            (perm.t_critical - f(&g["zstar"])).abs() < 1e-9,
            "{name}: t*"
        );
        let gc = g[key].as_array().unwrap();
        assert_eq!(perm.clusters.len(), gc.len(), "{name}: clusters");
        let mut below_alpha = 0;
        for (c, e) in perm.clusters.iter().zip(gc) {
            let d = (c.start - f(&e["endpoints"][0]))
                .abs()
                .max((c.end - f(&e["endpoints"][1])).abs());
            assert!(d < 1e-9, "{name}: cluster ends differ by {d}");
            let p1d = f(&e["p"]);
            eprintln!(
                "{name:18} {:8} cluster [{:6.2}, {:6.2}]  p {:.5}  spm1d {:.5}",
                metric.name(),
                c.start,
                c.end,
                c.p,
                p1d
            );
            if p1d < alpha {
                assert!(
                    (c.p - p1d).abs() < 1e-12,
                    "{name}: p {} vs spm1d {p1d}",
                    c.p
                );
                below_alpha += 1;
            } else {
                assert!(c.p >= alpha, "{name}: p {} but spm1d {p1d} (capped)", c.p);
            }
        }
        below_alpha
    }

    #[test]
    fn integral_p_matches_spm1d_max_cluster_integral() {
        let n: usize = cohorts()
            .iter()
            .map(|g| check(g, ClusterMetric::Integral, "clusters"))
            .sum();
        assert!(n >= 5, "{n} clusters compared below alpha");
    }

    /// Default metric is the integral, two-tailed too: a whole-domain difference of 4 vs 4
    /// gets the smallest p 35 relabelling pairs allow, 1/35 (with the extent every relabelling
    /// that also covers the domain ties).
    #[test]
    fn whole_domain_two_tailed_reaches_the_smallest_p() {
        let g = cohorts()
            .into_iter()
            .find(|g| g["name"] == "whole_domain_4v4")
            .unwrap();
        let tt = ttest2(&curves(&g["ya"]), &curves(&g["yb"])).unwrap();
        let perm = tt.inference_permutation(0.05, true, 10_000, 0).unwrap();
        assert_eq!(perm.metric, ClusterMetric::Integral);
        assert_eq!(perm.clusters.len(), 1);
        assert!(
            (perm.clusters[0].p - 1.0 / 35.0).abs() < 1e-12,
            "{:?}",
            perm.clusters
        );
    }
}

//! Permutation cluster p-values with the integral metric against spm1d 0.4.55's
//! `nonparam.ttest2(...).inference(alpha, two_tailed=False, iterations=-1,
//! cluster_metric='MaxClusterIntegral')` (all relabelings: exact, deterministic). The cohorts
//! and spm1d's outputs are written by `dev/spm1d_integral/make.py` (committed beside it).
//!
//! `cargo test -p armdyn-stats --test spm1d_integral -- --nocapture` prints the p-values.
//!
//! The p-values agree exactly, the metric values do not: spm1d integrates `t − t*` with unit
//! spacing over the interpolated points of the observed cluster and over the nodes alone for
//! the relabelled ones, this crate over the interpolated points with their true spacing for
//! both. On these cohorts (clusters well apart in size) that changes no rank.
//!
//! The extent metric is not compared: spm1d's null distribution of the extent counts the
//! nodes above t* while its observed extent is the interpolated length, so the two are on
//! different scales (two_bumps_5v5's small cluster: spm1d p = 0.0159, here 0.0079, both
//! lengths interpolated). The JSON keeps spm1d's extent p-values (`extent_clusters`) for
//! the record.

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

fn cohorts() -> Vec<Value> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("dev/spm1d_integral/spm1d_integral.json");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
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

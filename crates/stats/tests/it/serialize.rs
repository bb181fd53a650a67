//! The result types serialise to the JSON the report reads.

use armdyn_stats::ttest2;

#[test]
fn results_serialise_with_the_documented_fields() {
    let a: Vec<Vec<f64>> = (0..4)
        .map(|k| {
            (0..101)
                .map(|i| ((i + 7 * k) as f64 * 0.05).sin())
                .collect()
        })
        .collect();
    let b: Vec<Vec<f64>> = (0..4)
        .map(|k| {
            (0..101)
                .map(|i| {
                    ((i + 5 * k) as f64 * 0.05).cos()
                        + if (40..60).contains(&i) { 3.0 } else { 0.0 }
                })
                .collect()
        })
        .collect();
    let tt = ttest2(&a, &b).unwrap();
    let spm = serde_json::to_value(tt.inference_rft(0.05, true).unwrap()).unwrap();
    for key in [
        "t",
        "df",
        "fwhm",
        "resels",
        "alpha",
        "two_tailed",
        "t_critical",
        "clusters",
    ] {
        assert!(spm.get(key).is_some(), "SpmT lacks {key}");
    }
    assert_eq!(spm["t"].as_array().unwrap().len(), 101);
    let clusters = spm["clusters"].as_array().unwrap();
    assert!(!clusters.is_empty());
    for key in [
        "start",
        "end",
        "extent",
        "extent_resels",
        "peak_t",
        "integral",
        "p",
        "sign",
    ] {
        assert!(clusters[0].get(key).is_some(), "Cluster lacks {key}");
    }
    let perm =
        serde_json::to_value(tt.inference_permutation(0.05, true, 10_000, 3).unwrap()).unwrap();
    for key in [
        "t",
        "t_critical",
        "clusters",
        "metric",
        "p_max",
        "n_permutations",
        "n_relabelings",
        "exact",
        "seed",
        "min_p",
    ] {
        assert!(perm.get(key).is_some(), "PermutationSpmT lacks {key}");
    }
    assert_eq!(perm["n_relabelings"], 70);
    assert_eq!(perm["metric"], "integral");
    assert!(perm["seed"].is_null());
}

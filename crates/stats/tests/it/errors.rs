//! Bad input gives errors, never panics.

use armdyn_stats::{Group, StatsError, ttest2};

fn good() -> Vec<Vec<f64>> {
    vec![
        vec![1.0, 2.0, 3.0],
        vec![2.0, 2.5, 1.0],
        vec![0.0, 1.0, 0.5],
    ]
}

#[test]
fn too_few_curves() {
    let e = ttest2(&good(), &good()[..1]).unwrap_err();
    assert_eq!(
        e,
        StatsError::TooFewCurves {
            group: Group::B,
            n: 1
        }
    );
    assert!(matches!(
        ttest2(&[], &good()),
        Err(StatsError::TooFewCurves {
            group: Group::A,
            n: 0
        })
    ));
}

#[test]
fn unequal_lengths() {
    let mut b = good();
    b[2].push(4.0);
    let e = ttest2(&good(), &b).unwrap_err();
    assert_eq!(
        e,
        StatsError::UnequalLength {
            group: Group::B,
            curve: 2,
            len: 4,
            expected: 3
        }
    );
    assert!(e.to_string().contains("curve 2 of group B"));
}

#[test]
fn non_finite_values() {
    let mut a = good();
    a[1][2] = f64::NAN;
    assert!(matches!(
        ttest2(&a, &good()),
        Err(StatsError::NonFinite {
            group: Group::A,
            curve: 1,
            node: 2,
            ..
        })
    ));
    a[1][2] = f64::INFINITY;
    assert!(matches!(
        ttest2(&good(), &a),
        Err(StatsError::NonFinite {
            group: Group::B,
            ..
        })
    ));
}

#[test]
fn zero_variance_and_too_few_nodes() {
    let mut a = good();
    let mut b = good();
    for c in a.iter_mut().chain(b.iter_mut()) {
        c[0] = 7.0; // every curve equal at 0 %
    }
    assert_eq!(
        ttest2(&a, &b).unwrap_err(),
        StatsError::ZeroVariance { node: 0 }
    );
    let one: Vec<Vec<f64>> = vec![vec![1.0], vec![2.0]];
    assert_eq!(
        ttest2(&one, &one).unwrap_err(),
        StatsError::TooFewNodes { nodes: 1 }
    );
}

#[test]
fn invalid_inference_arguments() {
    let b: Vec<Vec<f64>> = good()
        .iter()
        .map(|c| c.iter().map(|v| v * 2.0 + 1.0).collect())
        .collect();
    let tt = ttest2(&good(), &b).unwrap();
    for alpha in [0.0, -0.1, 0.6, f64::NAN] {
        assert!(matches!(
            tt.inference_rft(alpha, true),
            Err(StatsError::InvalidAlpha(_))
        ));
        assert!(tt.inference_permutation(alpha, true, 100, 0).is_err());
    }
    assert!(matches!(
        tt.inference_permutation(0.05, true, 1, 0),
        Err(StatsError::InvalidArgument(_))
    ));
}

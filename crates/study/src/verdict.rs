//! One verdict per compared variable, from both tests, the size of the difference and the
//! number of variables tested.
//!
//! Each variable is tested twice (random field theory and the permutation test). A test is
//! significant when its smallest cluster p is below α — for a **secondary** variable after
//! Holm's correction over the secondary variables (per test). The verdict:
//!
//! 1. `no difference` — neither test is significant;
//! 2. `below the meaningful difference` — at least one is, but the largest difference of the
//!    group means does not exceed the study's minimal meaningful difference for that kind of
//!    variable (`[min_meaningful]`, [`crate::config::MinMeaningful`]);
//! 3. `difference` — both are, and the difference exceeds it;
//! 4. `tests disagree` — only one is (the difference is not confirmed).
//!
//! Roles: with `primary = "…"` in the study file that variable is `primary` (tested at α)
//! and every other one `secondary` (Holm-corrected); without it every variable is
//! `uncorrected`: tested at α each, which the report states (k variables × 2 tests at α).

use crate::study::SpmResult;
use serde::Serialize;

/// The verdict of one variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Verdict {
    /// Both tests significant, the difference larger than the meaningful difference.
    #[serde(rename = "difference")]
    Difference,
    /// Neither test significant.
    #[serde(rename = "no difference")]
    NoDifference,
    /// Significant, but no larger than the meaningful difference.
    #[serde(rename = "below the meaningful difference")]
    BelowMeaningful,
    /// One test significant, the other not.
    #[serde(rename = "tests disagree")]
    TestsDisagree,
}

impl Verdict {
    /// As written in `spm.json`.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Difference => "difference",
            Verdict::NoDifference => "no difference",
            Verdict::BelowMeaningful => "below the meaningful difference",
            Verdict::TestsDisagree => "tests disagree",
        }
    }
}

/// How a variable's p-values are judged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// The study's primary outcome: tested at α.
    Primary,
    /// Another variable when a primary is named: Holm-corrected over the secondary ones.
    Secondary,
    /// No primary named: tested at α, uncorrected.
    #[default]
    Uncorrected,
}

/// Each test's smallest cluster p (1 when it has no cluster; `None` when not computed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TestP {
    /// Random field theory.
    pub rft: Option<f64>,
    /// The permutation test.
    pub permutation: Option<f64>,
}

/// The largest difference of the group means ([`armdyn_stats::Effect`]) and whether it
/// matters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EffectSummary {
    /// |mean A − mean B| at `at_pct`, in the variable's unit.
    pub max_abs_difference: f64,
    /// mean A − mean B there (the sign of t).
    pub difference: f64,
    /// Where, % of the repetition.
    pub at_pct: f64,
    /// 95 % confidence interval of `difference`.
    pub ci95: [f64; 2],
    /// How `ci95` is computed ([`armdyn_stats::effect::CI_METHOD`]).
    pub ci_method: &'static str,
    /// Hedges' g at `at_pct`.
    pub hedges_g: f64,
    /// The variable's unit (`deg`, `N`, `Nm`).
    pub unit: &'static str,
    /// The study's minimal meaningful difference for this kind of variable.
    pub min_meaningful: f64,
    /// `max_abs_difference > min_meaningful`.
    pub meaningful: bool,
}

impl EffectSummary {
    /// From the effect and the threshold.
    pub fn new(e: &armdyn_stats::Effect, unit: &'static str, min_meaningful: f64) -> Self {
        EffectSummary {
            max_abs_difference: e.max_abs_difference,
            difference: e.difference,
            at_pct: e.at_pct,
            ci95: e.ci95,
            ci_method: armdyn_stats::effect::CI_METHOD,
            hedges_g: e.hedges_g,
            unit,
            min_meaningful,
            meaningful: e.max_abs_difference > min_meaningful,
        }
    }

    /// `24.1 deg at 37 %, 95 % CI 20.3 to 27.9, Hedges' g = 5.10`.
    pub fn text(&self) -> String {
        let unit = if self.unit == "Nm" { "N·m" } else { self.unit };
        format!(
            "{} {unit} at {:.0} %, 95 % CI {} to {}, Hedges' g = {:.2}",
            sig3(self.difference),
            self.at_pct,
            sig3(self.ci95[0]),
            sig3(self.ci95[1]),
            self.hedges_g
        )
    }
}

/// Three significant figures (at most 6 decimals), for effect sizes in text.
pub fn sig3(v: f64) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    let a = v.abs();
    let d = if a >= 100.0 {
        0
    } else if a >= 10.0 {
        1
    } else if a >= 1.0 {
        2
    } else if a == 0.0 {
        3
    } else {
        // Three significant figures, at most 6 decimals.
        (2 - a.log10().floor() as i32).clamp(3, 6) as usize
    };
    format!("{v:.d$}")
}

/// The smallest cluster p of each test.
pub fn test_p(s: &SpmResult) -> TestP {
    let best = |cs: &[armdyn_stats::Cluster]| cs.iter().map(|c| c.p).fold(1.0, f64::min);
    TestP {
        rft: s.rft.as_ref().map(|r| best(&r.clusters)),
        permutation: s.permutation.as_ref().map(|p| best(&p.clusters)),
    }
}

/// The verdict from the two tests' significance and whether the difference is meaningful.
pub fn rule(rft_significant: bool, permutation_significant: bool, meaningful: bool) -> Verdict {
    match (rft_significant, permutation_significant) {
        (false, false) => Verdict::NoDifference,
        _ if !meaningful => Verdict::BelowMeaningful,
        (true, true) => Verdict::Difference,
        _ => Verdict::TestsDisagree,
    }
}

/// Roles, Holm-corrected p-values and verdicts of every variable of a study, and each
/// headline's opening sentence rewritten to say the verdict.
pub fn assess(spm: &mut [SpmResult], primary: Option<&str>, alpha: f64) {
    for s in spm.iter_mut() {
        s.role = match primary {
            None => Role::Uncorrected,
            Some(p) if p == s.variable => Role::Primary,
            Some(_) => Role::Secondary,
        };
        s.p = Some(test_p(s));
    }
    // Holm over the secondary variables, per test.
    let secondary: Vec<usize> = (0..spm.len())
        .filter(|&i| spm[i].role == Role::Secondary)
        .collect();
    let nan = |p: Option<f64>| p.unwrap_or(f64::NAN);
    let rft = armdyn_stats::holm(
        &secondary
            .iter()
            .map(|&i| nan(spm[i].p.and_then(|p| p.rft)))
            .collect::<Vec<_>>(),
    );
    let perm = armdyn_stats::holm(
        &secondary
            .iter()
            .map(|&i| nan(spm[i].p.and_then(|p| p.permutation)))
            .collect::<Vec<_>>(),
    );
    let some = |v: f64| (!v.is_nan()).then_some(v);
    for (k, &i) in secondary.iter().enumerate() {
        spm[i].p_holm = Some(TestP {
            rft: some(rft[k]),
            permutation: some(perm[k]),
        });
    }
    let n_secondary = secondary.len();
    for s in spm.iter_mut() {
        let judged = s.p_holm.or(s.p);
        let (
            Some(TestP {
                rft: Some(pr),
                permutation: Some(pp),
            }),
            Some(e),
        ) = (judged, &s.effect)
        else {
            s.verdict = None;
            continue;
        };
        let v = rule(pr < alpha, pp < alpha, e.meaningful);
        s.verdict = Some(v);
        if let Some(h) = &mut s.headline {
            let old = h.summary.clone();
            let rest = h.text.strip_prefix(old.as_str()).unwrap_or(&h.text).trim();
            let lead = verdict_sentence(v, s.role, e, (pr, pp), n_secondary);
            h.text = if s.role == Role::Secondary {
                format!("{lead} Uncorrected: {rest}")
            } else {
                format!("{lead} {rest}")
            };
            h.summary = lead;
        }
    }
}

/// The verdict in words: what it is, the effect with its CI, and the correction.
fn verdict_sentence(
    v: Verdict,
    role: Role,
    e: &EffectSummary,
    (pr, pp): (f64, f64),
    n_secondary: usize,
) -> String {
    let unit = if e.unit == "Nm" { "N·m" } else { e.unit };
    let what = match v {
        Verdict::Difference => format!(
            "Difference: both tests are significant and the largest difference of means exceeds \
             the meaningful {} {unit}",
            e.min_meaningful
        ),
        Verdict::NoDifference => "No difference: neither test is significant".into(),
        Verdict::BelowMeaningful => format!(
            "Below the meaningful difference: significant, but the largest difference of means \
             is within the meaningful {} {unit}",
            e.min_meaningful
        ),
        Verdict::TestsDisagree => "The tests disagree: the difference is not confirmed".into(),
    };
    let corr = match role {
        Role::Secondary => format!(
            "; secondary outcome, Holm-corrected over {n_secondary} secondary variables: RFT p {}, \
             permutation p {}",
            crate::headline::fmt_p(pr),
            crate::headline::fmt_p(pp)
        ),
        Role::Primary => "; primary outcome".into(),
        Role::Uncorrected => String::new(),
    };
    format!("{what}: {}{corr}.", e.text())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rules() {
        assert_eq!(rule(false, false, true), Verdict::NoDifference);
        assert_eq!(rule(false, false, false), Verdict::NoDifference);
        assert_eq!(rule(true, true, true), Verdict::Difference);
        assert_eq!(rule(true, true, false), Verdict::BelowMeaningful);
        assert_eq!(rule(true, false, false), Verdict::BelowMeaningful);
        assert_eq!(rule(false, true, false), Verdict::BelowMeaningful);
        assert_eq!(rule(true, false, true), Verdict::TestsDisagree);
        assert_eq!(rule(false, true, true), Verdict::TestsDisagree);
        assert_eq!(
            serde_json::to_value(Verdict::BelowMeaningful).unwrap(),
            "below the meaningful difference"
        );
        for v in [
            Verdict::Difference,
            Verdict::NoDifference,
            Verdict::BelowMeaningful,
            Verdict::TestsDisagree,
        ] {
            assert_eq!(serde_json::to_value(v).unwrap(), v.name());
        }
    }

    use armdyn_stats::{Cluster, PermutationSpmT, SpmT};

    fn cluster(p: f64) -> Cluster {
        Cluster {
            start: 10.0,
            end: 90.0,
            extent: 80.0,
            extent_resels: 8.0,
            peak_t: 8.0,
            integral: 100.0,
            p,
            sign: 1,
        }
    }

    /// A variable whose RFT smallest cluster p is `pr` and permutation's `pp` (`None`: no
    /// cluster), with a largest difference of `diff` deg (meaningful above 5).
    fn var(name: &str, pr: Option<f64>, pp: Option<f64>, diff: f64) -> SpmResult {
        let mut s = SpmResult {
            variable: name.into(),
            label: name.into(),
            group_a: "affected".into(),
            group_b: "healthy".into(),
            rft: Some(SpmT {
                t: vec![0.0; 101],
                df: 6.0,
                fwhm: 10.0,
                resels: [1.0, 10.0],
                alpha: 0.05,
                two_tailed: true,
                t_critical: 4.0,
                clusters: pr.into_iter().map(cluster).collect(),
            }),
            permutation: Some(PermutationSpmT {
                t: vec![0.0; 101],
                df: 6.0,
                alpha: 0.05,
                two_tailed: true,
                t_critical: 3.0,
                clusters: pp.into_iter().map(cluster).collect(),
                metric: armdyn_stats::ClusterMetric::Integral,
                p_max: 0.01,
                n_permutations: 1000,
                n_relabelings: 1000,
                exact: true,
                seed: None,
                min_p: 0.001,
            }),
            ..Default::default()
        };
        let e = armdyn_stats::Effect {
            max_abs_difference: diff,
            difference: diff,
            at_pct: 50.0,
            ci95: [diff - 1.0, diff + 1.0],
            hedges_g: 2.0,
        };
        s.effect = Some(EffectSummary::new(&e, "deg", 5.0));
        s.headline = Some(crate::headline::headline(&s));
        s
    }

    /// Holm by hand over 3 secondary variables: RFT p 0.01, 0.02, 0.04 → 0.03, 0.04, 0.04;
    /// permutation p 0.001, 0.03, (none: 1) → 0.003, 0.06, 1.
    #[test]
    fn primary_and_holm_corrected_secondaries() {
        let mut spm = vec![
            var("p", Some(0.04), Some(0.04), 10.0),
            var("s1", Some(0.01), Some(0.001), 10.0),
            var("s2", Some(0.02), Some(0.03), 10.0),
            var("s3", Some(0.04), None, 10.0),
        ];
        assess(&mut spm, Some("p"), 0.05);
        assert_eq!(spm[0].role, Role::Primary);
        assert!(spm[0].p_holm.is_none());
        assert_eq!(
            spm[0].verdict,
            Some(Verdict::Difference),
            "the primary at α"
        );
        let adj: Vec<(f64, f64)> = spm[1..]
            .iter()
            .map(|s| {
                assert_eq!(s.role, Role::Secondary);
                let h = s.p_holm.unwrap();
                (h.rft.unwrap(), h.permutation.unwrap())
            })
            .collect();
        for (got, want) in adj.iter().zip([(0.03, 0.003), (0.04, 0.06), (0.04, 1.0)]) {
            assert!(
                (got.0 - want.0).abs() < 1e-15 && (got.1 - want.1).abs() < 1e-15,
                "{adj:?}"
            );
        }
        assert_eq!(spm[1].verdict, Some(Verdict::Difference));
        // Raw p 0.03 < α, but 0.06 after Holm: only RFT survives.
        assert_eq!(spm[2].verdict, Some(Verdict::TestsDisagree));
        assert_eq!(spm[3].verdict, Some(Verdict::TestsDisagree));
        let h = spm[2].headline.as_ref().unwrap();
        assert!(h.summary.starts_with("The tests disagree"), "{}", h.summary);
        assert!(
            h.summary.contains("Holm-corrected over 3 secondary"),
            "{}",
            h.summary
        );
        assert!(h.text.contains("Uncorrected: "), "{}", h.text);

        // No primary: every variable at α, uncorrected.
        let mut spm = vec![
            var("a", Some(0.02), Some(0.03), 10.0),
            var("b", Some(0.02), Some(0.03), 0.1),
            var("c", None, None, 10.0),
        ];
        assess(&mut spm, None, 0.05);
        assert!(
            spm.iter()
                .all(|s| s.role == Role::Uncorrected && s.p_holm.is_none())
        );
        assert_eq!(spm[0].verdict, Some(Verdict::Difference));
        assert_eq!(spm[1].verdict, Some(Verdict::BelowMeaningful));
        assert_eq!(spm[2].verdict, Some(Verdict::NoDifference));
        let s = &spm[1].headline.as_ref().unwrap().summary;
        assert!(s.starts_with("Below the meaningful difference"), "{s}");
        assert!(s.contains("0.100 deg at 50 %"), "{s}");
        // A test not computed: no verdict.
        let mut spm = vec![var("a", Some(0.02), Some(0.03), 10.0)];
        spm[0].permutation = None;
        assess(&mut spm, None, 0.05);
        assert_eq!(spm[0].verdict, None);
    }

    #[test]
    fn sig3_rounds() {
        assert_eq!(sig3(24.123), "24.1");
        assert_eq!(sig3(0.1084), "0.108");
        assert_eq!(sig3(-3.456), "-3.46");
        assert_eq!(sig3(-0.0000871), "-0.000087");
        assert_eq!(sig3(0.0029), "0.00290");
        assert_eq!(sig3(0.0), "0.000");
        assert_eq!(sig3(f64::NAN), "–");
    }
}

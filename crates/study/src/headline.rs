//! What the two tests of one variable say, in words: the random-field (SPM/RFT) result and the
//! permutation result side by side, each cluster's p-value next to the test's threshold t*.
//! Where the two disagree the text says so and leads with the more conservative test (the one
//! that finds no significant cluster, or, when both do, the one with the larger cluster p), so
//! that a report's headline cannot claim more than its own cross-check supports.

use crate::study::SpmResult;
use armdyn_stats::Cluster;
use serde::Serialize;

/// Which of the two tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Test {
    /// Random field theory (parametric SPM{t}).
    Rft,
    /// The permutation SPM{t}.
    Permutation,
}

impl Test {
    /// Its name in a sentence.
    pub fn name(self) -> &'static str {
        match self {
            Test::Rft => "random field theory (SPM/RFT)",
            Test::Permutation => "the permutation test",
        }
    }
}

/// How the two tests' verdicts compare (a cluster is significant when its p < α).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Agreement {
    /// Both find a significant cluster.
    BothSignificant,
    /// Neither does.
    NeitherSignificant,
    /// Only random field theory does.
    OnlyRft,
    /// Only the permutation test does.
    OnlyPermutation,
    /// One test (or both) could not be computed.
    Incomplete,
}

impl Agreement {
    /// True when the two tests reach different verdicts.
    pub fn disagree(self) -> bool {
        matches!(self, Agreement::OnlyRft | Agreement::OnlyPermutation)
    }
}

/// One test's clusters as the headline uses them.
struct Verdict<'a> {
    test: Test,
    t_critical: f64,
    alpha: f64,
    clusters: &'a [Cluster],
}

impl Verdict<'_> {
    fn significant(&self) -> Vec<&Cluster> {
        self.clusters.iter().filter(|c| c.p < self.alpha).collect()
    }
    /// The smallest cluster p (1 without a cluster).
    fn best_p(&self) -> f64 {
        self.clusters.iter().map(|c| c.p).fold(1.0, f64::min)
    }
}

/// The verdict of both tests of one variable, in words (plain text: escape it for HTML).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Headline {
    /// How the verdicts compare.
    pub agreement: Agreement,
    /// The test the text leads with: the more conservative.
    pub lead: Test,
    /// The opening sentence: whether the tests agree and what they conclude.
    pub summary: String,
    /// The whole text: the summary, then each test's threshold and clusters.
    pub text: String,
}

/// A range of the movement as its ends read, `13–86 %`; one that starts and ends at the
/// same whole percent (a one-node cluster) reads `21 %`, not `21–21 %`.
pub fn pct_range(start: f64, end: f64) -> String {
    let (a, b) = (format!("{start:.0}"), format!("{end:.0}"));
    if a == b {
        format!("{a} %")
    } else {
        format!("{a}–{b} %")
    }
}

/// A p-value for display: `= 0.0123` or `< 0.0001`.
pub fn fmt_p(p: f64) -> String {
    if !p.is_finite() {
        "–".into()
    } else if p < 1e-4 {
        "< 0.0001".into()
    } else {
        format!("= {p:.4}")
    }
}

/// `13–86 % (affected > healthy, cluster p < 0.0001)`: the cluster's p next to it.
fn cluster_text(c: &Cluster, a: &str, b: &str) -> String {
    format!(
        "{} ({} {} {}, cluster p {})",
        pct_range(c.start, c.end),
        a,
        if c.sign > 0 { ">" } else { "<" },
        b,
        fmt_p(c.p)
    )
}

/// One test's sentence, its threshold first and each cluster's p beside it:
/// `random field theory (SPM/RFT) gives t* = 4.87: significant over 13–86 % (…)`.
fn test_text(v: &Verdict, a: &str, b: &str) -> String {
    let sig = v.significant();
    let head = format!("{} gives t* = {:.2}", v.test.name(), v.t_critical);
    let list = |cs: &[&Cluster]| {
        cs.iter()
            .map(|c| cluster_text(c, a, b))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if !sig.is_empty() {
        format!("{head}: significant over {}", list(&sig))
    } else if v.clusters.is_empty() {
        format!("{head}: no cluster above the threshold")
    } else {
        let all: Vec<&Cluster> = v.clusters.iter().collect();
        format!(
            "{head}: not significant at α = {}; above the threshold over {}",
            v.alpha,
            list(&all)
        )
    }
}

/// `s` with its first letter upper-case.
pub fn upper_first(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map_or_else(String::new, |f| f.to_uppercase().chain(c).collect())
}

/// The headline of one variable's tests (t = `group_a` − `group_b`).
pub fn headline(s: &SpmResult) -> Headline {
    let (a, b) = (s.group_a.as_str(), s.group_b.as_str());
    let rft = s.rft.as_ref().map(|r| Verdict {
        test: Test::Rft,
        t_critical: r.t_critical,
        alpha: r.alpha,
        clusters: &r.clusters,
    });
    let perm = s.permutation.as_ref().map(|p| Verdict {
        test: Test::Permutation,
        t_critical: p.t_critical,
        alpha: p.alpha,
        clusters: &p.clusters,
    });
    let (rft, perm) = match (rft, perm) {
        (Some(r), Some(p)) => (r, p),
        (rft, perm) => {
            let lead = if rft.is_some() {
                Test::Rft
            } else {
                Test::Permutation
            };
            let mut text = String::new();
            for (test, v) in [(Test::Rft, rft), (Test::Permutation, perm)] {
                match v {
                    Some(v) => text += &format!("{}. ", upper_first(&test_text(&v, a, b))),
                    None => {
                        text += &format!("{} could not be computed. ", upper_first(test.name()))
                    }
                }
            }
            if let Some(e) = &s.error {
                text += &format!("({e})");
            }
            return Headline {
                agreement: Agreement::Incomplete,
                lead,
                summary: "The two tests cannot be compared.".into(),
                text: text.trim_end().to_string(),
            };
        }
    };
    let (rs, ps) = (
        !rft.significant().is_empty(),
        !perm.significant().is_empty(),
    );
    let agreement = match (rs, ps) {
        (true, true) => Agreement::BothSignificant,
        (false, false) => Agreement::NeitherSignificant,
        (true, false) => Agreement::OnlyRft,
        (false, true) => Agreement::OnlyPermutation,
    };
    // The more conservative test leads: no significant cluster beats one; between two
    // verdicts alike, the larger smallest cluster p.
    let perm_first = match agreement {
        Agreement::OnlyRft => true,
        Agreement::OnlyPermutation => false,
        _ => perm.best_p() > rft.best_p(),
    };
    let (first, second) = if perm_first {
        (&perm, &rft)
    } else {
        (&rft, &perm)
    };
    let summary = match agreement {
        Agreement::BothSignificant => "Both tests find a significant difference.".to_string(),
        Agreement::NeitherSignificant => "Neither test finds a significant difference.".into(),
        _ => format!(
            "The two tests disagree: the difference is not confirmed ({} finds no significant \
             cluster).",
            first.test.name()
        ),
    };
    let text = format!(
        "{summary} {}. {}.",
        upper_first(&test_text(first, a, b)),
        upper_first(&test_text(second, a, b))
    );
    Headline {
        agreement,
        lead: first.test,
        summary,
        text,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armdyn_stats::{ClusterMetric, PermutationSpmT, SpmT};

    fn cluster(start: f64, end: f64, p: f64) -> Cluster {
        Cluster {
            start,
            end,
            extent: end - start,
            extent_resels: (end - start) / 10.0,
            peak_t: 8.0,
            integral: 100.0,
            p,
            sign: 1,
        }
    }

    fn result(rft: Vec<Cluster>, perm: Vec<Cluster>) -> SpmResult {
        SpmResult {
            variable: "shoulder_force_fe_abs_N".into(),
            label: "shoulder |F_fe| (N)".into(),
            group_a: "affected".into(),
            group_b: "healthy".into(),
            rft: Some(SpmT {
                t: vec![0.0; 101],
                df: 6.0,
                fwhm: 10.0,
                resels: [1.0, 10.0],
                alpha: 0.05,
                two_tailed: true,
                t_critical: 4.87,
                clusters: rft,
            }),
            permutation: Some(PermutationSpmT {
                t: vec![0.0; 101],
                df: 6.0,
                alpha: 0.05,
                two_tailed: true,
                t_critical: 2.50,
                clusters: perm,
                metric: ClusterMetric::Extent,
                p_max: 1.0 / 35.0,
                n_permutations: 35,
                n_relabelings: 70,
                exact: true,
                seed: None,
                min_p: 1.0 / 35.0,
            }),
            error: None,
            headline: None,
            ..Default::default()
        }
    }

    /// The demo's case: RFT p < 0.0001 over 13–86 %, permutation p = 0.057 over 2–98 %. The
    /// headline says they disagree, leads with the permutation test, and shows both clusters'
    /// p next to both thresholds.
    #[test]
    fn disagreeing_tests_lead_with_the_conservative_one() {
        let h = headline(&result(
            vec![cluster(12.7, 85.9, 2e-55)],
            vec![cluster(2.3, 97.8, 0.0571)],
        ));
        assert_eq!(h.agreement, Agreement::OnlyRft);
        assert!(h.agreement.disagree());
        assert_eq!(h.lead, Test::Permutation);
        let t = &h.text;
        assert!(t.starts_with("The two tests disagree"), "{t}");
        let perm = t.find("The permutation test gives t* = 2.50").expect(t);
        let rft = t
            .find("Random field theory (SPM/RFT) gives t* = 4.87")
            .expect(t);
        assert!(perm < rft, "the conservative test leads: {t}");
        assert!(
            t.contains("not significant at α = 0.05; above the threshold over 2–98 % (affected > healthy, cluster p = 0.0571)"),
            "{t}"
        );
        assert!(
            t.contains("significant over 13–86 % (affected > healthy, cluster p < 0.0001)"),
            "{t}"
        );
        assert!(t.contains("not confirmed"), "{t}");
    }

    #[test]
    fn the_other_disagreement_and_agreements() {
        let h = headline(&result(vec![], vec![cluster(40.0, 60.0, 0.03)]));
        assert_eq!(h.agreement, Agreement::OnlyPermutation);
        assert_eq!(h.lead, Test::Rft);
        assert!(
            h.text
                .contains("random field theory (SPM/RFT) finds no significant"),
            "{}",
            h.text
        );
        assert!(
            h.text.contains("no cluster above the threshold"),
            "{}",
            h.text
        );
        let h = headline(&result(
            vec![cluster(20.0, 80.0, 0.001)],
            vec![cluster(10.0, 90.0, 0.0286)],
        ));
        assert_eq!(h.agreement, Agreement::BothSignificant);
        assert_eq!(h.lead, Test::Permutation, "the larger p leads");
        assert!(h.text.starts_with("Both tests find"), "{}", h.text);
        let h = headline(&result(vec![], vec![]));
        assert_eq!(h.agreement, Agreement::NeitherSignificant);
        assert!(h.text.starts_with("Neither test"), "{}", h.text);
        let mut r = result(vec![cluster(20.0, 80.0, 0.001)], vec![]);
        r.permutation = None;
        r.error = Some("permutation: too few curves".into());
        let h = headline(&r);
        assert_eq!(h.agreement, Agreement::Incomplete);
        assert!(
            h.text
                .contains("The permutation test could not be computed"),
            "{}",
            h.text
        );
        assert!(h.text.contains("too few curves"), "{}", h.text);
    }
}

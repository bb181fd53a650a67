//! The demo reproduces the seed's finding on the built-in synthetic cohort, and its report is
//! complete and self-contained.

use armdyn_testkit::{read_json, temp_path};
use std::path::PathBuf;

#[test]
fn demo_reproduces_the_seed_finding() {
    let dir = temp_path("study-demo");
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let s = armdyn_report::demo_with_progress(&dir, &|done, total| {
        assert!(done <= total && total == 8);
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(
        calls.into_inner(),
        9,
        "progress at 0 and after each of 8 trials"
    );
    let r = &s.study;
    assert_eq!(r.subjects.len(), 8);
    // Three repetitions 0 → 150 → 0 per trial, about 4 s each.
    for subj in &r.subjects {
        assert_eq!(subj.repetitions.len(), 3, "{}", subj.id);
        for rep in &subj.repetitions {
            let d = rep.end_s - rep.start_s;
            assert!(
                (3.4..=4.1).contains(&d),
                "{} rep {}: {d} s",
                subj.id,
                rep.index
            );
        }
        let fe = r.variable("shoulder_angle_fe_deg").unwrap();
        let peak = subj.mean[fe]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (peak - 150.0).abs() < 1.5,
            "{}: peak flexion {peak}",
            subj.id
        );
    }
    // The seed's finding: shoulder |F_fe| larger in the affected group ...
    let (h, _) = s.peak_fe_n(0);
    let (a, _) = s.peak_fe_n(1);
    assert!(a > 2.0 * h, "peak |F_fe| healthy {h} N, affected {a} N");
    // ... and SPM marks where: a cluster with p < 0.05 through mid-movement, t < 0 (the
    // signed F_fe, positive along lateral Z: the affected group's is the more medial).
    let fe = r.spm_of("shoulder_force_fe_N").unwrap();
    let sig = fe.significant();
    assert!(
        !sig.is_empty(),
        "no significant cluster on |F_fe|: {:?}",
        fe.rft
    );
    assert!(sig.iter().all(|c| c.sign < 0));
    assert!(
        sig.iter()
            .any(|c| c.start < 50.0 && c.end > 50.0 && c.p < 0.05)
    );
    // The permutation test sees the same effect at its resolution (max |t| at its floor).
    let perm = fe.permutation.as_ref().unwrap();
    assert_eq!(perm.n_relabelings, 70);
    assert!((perm.min_p - 1.0 / 35.0).abs() < 1e-12);
    assert!(
        (perm.p_max - perm.min_p).abs() < 1e-12,
        "p_max {}",
        perm.p_max
    );
    // The other force components are similar: no cluster.
    for v in ["shoulder_force_aa_N", "shoulder_force_rot_N"] {
        let t = r.spm_of(v).unwrap();
        assert!(
            t.significant().is_empty(),
            "{v}: {:?}",
            t.rft.as_ref().unwrap().clusters
        );
    }
    // Flexion is the same in both groups; internal rotation differs by design.
    assert!(
        r.spm_of("shoulder_angle_fe_deg")
            .unwrap()
            .significant()
            .is_empty()
    );
    let rot = r.spm_of("shoulder_angle_rot_deg").unwrap().significant();
    assert!(rot.iter().any(|c| c.end - c.start > 90.0));
    // Any difference in the ab/adduction angle is below a tenth of a degree... at most 0.5°.
    let aa = r.variable("shoulder_angle_aa_deg").unwrap();
    for i in 0..101 {
        let d = r.groups[1].mean[aa][i] - r.groups[0].mean[aa][i];
        assert!(d.abs() < 0.5, "aa angle differs by {d}° at {i} %");
    }

    // Files.
    for f in [
        "report.html",
        "group_curves.csv",
        "subject_curves.csv",
        "peaks.csv",
        "peak_summary.csv",
        "spm.json",
        "figures/fig5_shoulder_angles.svg",
        "figures/fig6_shoulder_forces.svg",
        "figures/spm_shoulder_forces.svg",
        "figures/figure3_simulation.svg",
        "figures/figure4_force_direction.svg",
        "cohort/study.toml",
        "cohort/affected/A03/flexion1.c3d",
        "cohort/healthy/H01/static.c3d",
        "cohort/healthy/H01/subject.toml",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.join("group_curves.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * r.variables.len() * 101);
    assert!(csv.contains("\naffected,shoulder_force_fe_N,50,"));
    let json: serde_json::Value = read_json(dir.join("spm.json"));
    assert_eq!(json["tests"].as_array().unwrap().len(), 9);
    assert_eq!(json["contrast"], "affected minus healthy");

    // The report: self-contained (no external resource), figures inline, three.js inlined.
    let html = std::fs::read_to_string(&s.report).unwrap();
    assert!(html.starts_with("<!doctype html>"));
    for bad in [
        "src=\"http",
        "href=\"http",
        "src=\"//",
        "@import",
        "url(http",
    ] {
        assert!(!html.contains(bad), "external reference {bad}");
    }
    assert!(html.contains("data:text/javascript;base64,"));
    assert!(html.matches("<svg").count() >= 10);
    assert!(html.contains("id=\"pose-data\""));
    assert!(html.contains("relabelings"));
    assert!(
        html.contains("p &lt; 0.0001") && !html.contains("p < 0"),
        "escaped p-values"
    );
    assert!(html.contains("<li><code>figures/fig6_shoulder_forces.svg</code></li>"));
    assert!(html.contains("<li><code>peaks.csv</code></li>"));
    // The tables (5, and the Monte Carlo draws' 3), the figures (10, and the bands' 2), the
    // report.
    assert_eq!(r.files.len(), 5 + 3 + 10 + 2 + 1, "{:?}", r.files);
    // How robust the |F_fe| difference is to the BSP table, in the headline: random field
    // theory's cluster with each table alone, for the whole cohort, and over the draws.
    let head = html.split("id=\"headline\"").nth(1).unwrap();
    let head = head.split("</p>").next().unwrap();
    assert!(head.contains("<b>Robustness</b>"), "{head}");
    assert!(
        head.contains("RFT 9–90 %: 10 of 10 draws, 3 of 3 tables alone")
            && head.contains("permutation 3–97 %: 10 of 10 draws"),
        "{head}"
    );
    // The study file re-runs to the same place.
    let again = armdyn_report::run_study(&s.study_file, &|_, _| {}).unwrap();
    assert_eq!(
        again.report.canonicalize().unwrap(),
        s.report.canonicalize().unwrap()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn errors_name_the_file_and_the_problem() {
    let dir = temp_path("study-errors");
    std::fs::create_dir_all(&dir).unwrap();
    let study = armdyn_study::demo::write_cohort(&dir, 1, None).unwrap();
    // The static trial listed as a dynamic trial (no sensor channels, no movement).
    let text = std::fs::read_to_string(&study).unwrap();
    let bad = text.replacen("healthy/H02/flexion1.c3d", "healthy/H02/static.c3d", 1);
    let bad_path = dir.join("bad.toml");
    std::fs::write(&bad_path, bad).unwrap();
    let e = armdyn_report::run_study(&bad_path, &|_, _| {}).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("H02") && msg.contains("static.c3d"), "{msg}");
    // A side the subject file does not analyse.
    let side = text.replacen("trials =", "side = \"l\"\ntrials =", 1);
    std::fs::write(&bad_path, side).unwrap();
    let e = armdyn_report::run_study(&bad_path, &|_, _| {}).unwrap_err();
    assert!(e.to_string().contains("groups[0].subjects[0].side"), "{e}");
    // An unknown key.
    std::fs::write(&bad_path, format!("colour = \"red\"\n{text}")).unwrap();
    let e = armdyn_report::run_study(&bad_path, &|_, _| {}).unwrap_err();
    assert!(
        e.to_string().contains("bad.toml") && e.to_string().contains("colour"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn several_trials_per_subject_are_pooled_per_subject() {
    let dir = temp_path("study-pooled");
    let study = armdyn_study::demo::write_cohort(&dir, 2, Some("out")).unwrap();
    let max_total = std::sync::atomic::AtomicUsize::new(0);
    let r = armdyn_report::run_study(&study, &|_, total| {
        max_total.fetch_max(total, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(max_total.into_inner(), 16);
    assert_eq!(r.out_dir, dir.join("out"));
    for s in &r.subjects {
        assert_eq!(s.trials.len(), 2);
        assert_eq!(s.repetitions.len(), 6, "{}", s.id);
        let trials: std::collections::BTreeSet<&str> =
            s.repetitions.iter().map(|x| x.trial.as_str()).collect();
        assert_eq!(trials.len(), 2);
    }
    // Different noise in the two trials: the subject SD curve is not zero, but small.
    let v = r.variable("shoulder_force_fe_N").unwrap();
    let a01 = r.subjects.iter().find(|s| s.id == "A01").unwrap();
    let sd_max = a01.sd[v].iter().copied().fold(0.0f64, f64::max);
    assert!(sd_max > 0.0 && sd_max < 1.0, "{sd_max}");
    // Figure 6: one line per subject in each of its three panels.
    let svg = std::fs::read_to_string(dir.join("out/figures/fig6_shoulder_forces.svg")).unwrap();
    assert!(
        svg.matches("<polyline").count() >= 3 * 8,
        "{}",
        svg.matches("<polyline").count()
    );
    // The peaks table: one row per repetition and variable.
    let peaks = std::fs::read_to_string(dir.join("out/peaks.csv")).unwrap();
    assert_eq!(peaks.lines().count(), 1 + 8 * 6 * r.variables.len());
    assert!(peaks.contains("\naffected,A01,flexion2,3,"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn left_arms_are_compared_as_right_equivalent_arms() {
    // Two healthy right arms against two affected left arms (mirrored, SPEC §2).
    let dir = temp_path("study-left");
    let members = armdyn_study::demo::cohort();
    let mut s = String::from("[[groups]]\nname = \"healthy\"\n");
    for (k, id) in ["H01", "H03", "A02", "A04"].iter().enumerate() {
        if k == 2 {
            s += "[[groups]]\nname = \"affected\"\n";
        }
        let m = members.iter().find(|m| m.id == *id).unwrap();
        let mut cfg = armdyn_study::demo::synth_config(m, 1);
        if k >= 2 {
            cfg.side = armdyn::model::Side::Left;
        }
        armdyn::synth::run(&cfg, std::path::Path::new("<test>"), &dir.join(id)).unwrap();
        s += &format!(
            "[[groups.subjects]]\nsubject = \"{id}/subject.toml\"\nstatic = \"{id}/static.c3d\"\n\
             trials = [\"{id}/dynamic.c3d\"]\n"
        );
    }
    let study = dir.join("study.toml");
    std::fs::write(&study, s).unwrap();
    let r = armdyn_report::run_study(&study, &|_, _| {}).unwrap();
    assert_eq!(r.subjects[2].side, armdyn::model::Side::Left);
    let fe = r.variable("shoulder_angle_fe_deg").unwrap();
    let rot = r.variable("shoulder_angle_rot_deg").unwrap();
    for subj in &r.subjects {
        assert_eq!(subj.repetitions.len(), 3, "{}", subj.id);
        let peak = subj.mean[fe]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        assert!((peak - 150.0).abs() < 1.5, "{}: {peak}", subj.id);
        // Internal rotation is positive on both sides.
        let iro = members.iter().find(|m| m.id == subj.id).unwrap().iro_deg;
        assert!((subj.mean[rot][50] - iro).abs() < 1.0, "{}", subj.id);
    }
    let v = r.variable("shoulder_force_fe_N").unwrap();
    assert!(r.groups[1].peak_abs_mean[v] > 2.0 * r.groups[0].peak_abs_mean[v]);
    assert_eq!(r.view.len(), 2);
    assert!(r.view[1].label.contains("left, mirrored"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Issue 24 item 1 on the demo cohort. The permutation test scores clusters by their
/// integral (spm1d's default): shoulder F_fe (9–90 % by RFT, p < 0.0001) and the shoulder
/// rotation angle (the cohort's 24° design difference, 0–100 %) reach the smallest p the 35
/// relabelling pairs allow, 1/35 = 0.0286 (with the extent every relabelling covering the
/// whole domain tied: 2/35 = 0.0571), so both tests find them: verdict `difference`. The
/// 0.1° shoulder aa difference is significant but `below the meaningful difference`. Every
/// test in spm.json carries its effect with a CI; the headline and the verdict table say so.
#[test]
fn the_demo_verdicts_follow_its_design() {
    use armdyn_study::verdict::{Role, Verdict};
    let dir = temp_path("study-headline");
    let s = armdyn_report::demo(&dir).unwrap();
    let r = &s.study;
    assert_eq!(r.cluster_metric, armdyn_stats::ClusterMetric::Integral);
    for v in ["shoulder_force_fe_N", "shoulder_angle_rot_deg"] {
        let t = r.spm_of(v).unwrap();
        assert_eq!(
            t.verdict,
            Some(Verdict::Difference),
            "{v}: {:?}",
            t.headline
        );
        let perm = t.permutation.as_ref().unwrap();
        assert_eq!(perm.metric, armdyn_stats::ClusterMetric::Integral);
        assert!(!t.significant_permutation().is_empty(), "{v}");
        assert!((perm.clusters[0].p - 1.0 / 35.0).abs() < 1e-12, "{v}");
        assert!(!t.significant().is_empty(), "{v}");
        let e = t.effect.as_ref().unwrap();
        assert!(e.meaningful);
        assert!(e.ci95[0] < e.difference && e.difference < e.ci95[1]);
        assert!(
            e.ci95[0] > 0.0 || e.ci95[1] < 0.0,
            "{v}: the CI excludes 0: {:?}",
            e.ci95
        );
        assert_eq!(t.role, Role::Uncorrected);
    }
    let rot = r
        .spm_of("shoulder_angle_rot_deg")
        .unwrap()
        .effect
        .as_ref()
        .unwrap();
    assert!(
        (rot.max_abs_difference - 24.0).abs() < 3.0,
        "{}",
        rot.max_abs_difference
    );
    let aa = r.spm_of("shoulder_angle_aa_deg").unwrap();
    assert_eq!(aa.verdict, Some(Verdict::BelowMeaningful));
    let e = aa.effect.as_ref().unwrap();
    assert!(e.max_abs_difference < 0.2 && !e.meaningful && e.min_meaningful == 5.0);
    // Headline box: the verdict first, with the effect and its CI.
    let fe = r.spm_of("shoulder_force_fe_N").unwrap();
    let h = fe.headline.as_ref().unwrap();
    assert!(
        h.summary
            .starts_with("Difference: both tests are significant"),
        "{}",
        h.summary
    );
    assert!(
        h.summary.contains("95 % CI") && h.summary.contains("Hedges' g"),
        "{}",
        h.summary
    );
    assert!(h.text.contains("cluster p = 0.0286") && h.text.contains("cluster p < 0.0001"));
    let html = std::fs::read_to_string(&s.report).unwrap();
    let box_start = html.find("id=\"headline\"").unwrap();
    let headline = &html[box_start..box_start + html[box_start..].find("</p>").unwrap()];
    assert!(headline.contains("Difference: both tests"), "{headline}");
    assert!(
        headline.contains("cannot give a p below 0.0286"),
        "{headline}"
    );
    assert!(!headline.contains("disagree"), "{headline}");
    // Short: the verdict, not each test's thresholds (those are in the SPM section).
    assert!(!headline.contains("t* ="), "{headline}");
    assert!(
        headline.len() < 1_000,
        "{} bytes: {headline}",
        headline.len()
    );
    // The verdict table, with the multiplicity note.
    let table = &html[html.find("id=\"verdicts\"").unwrap()..];
    let table = &table[..table.find("</table>").unwrap()];
    assert!(table.contains("No primary outcome is named"), "{table}");
    assert!(
        table.contains("9 variables are each tested twice"),
        "{table}"
    );
    assert!(
        table.contains("<b>below the meaningful difference</b>"),
        "{table}"
    );
    let summary = s.summary();
    assert!(
        summary
            .lines()
            .any(|l| l.contains("shoulder_force_fe_N") && l.contains("→ difference")),
        "{summary}"
    );
    let json: serde_json::Value = read_json(dir.join("spm.json"));
    assert_eq!(json["cluster_metric"], "integral");
    assert!(json["primary"].is_null());
    assert_eq!(json["min_meaningful"]["angle_deg"], 5.0);
    let tests = json["tests"].as_array().unwrap();
    assert_eq!(tests.len(), 9);
    for t in tests {
        let e = &t["effect"];
        for k in ["max_abs_difference", "at_pct", "hedges_g", "min_meaningful"] {
            assert!(e[k].is_number(), "{}: effect.{k}", t["variable"]);
        }
        let ci = e["ci95"].as_array().unwrap();
        assert!(
            ci.len() == 2 && ci[0].as_f64() <= ci[1].as_f64(),
            "{}",
            t["variable"]
        );
        assert!(e["meaningful"].is_boolean());
        assert!(
            [
                "difference",
                "no difference",
                "below the meaningful difference",
                "tests disagree"
            ]
            .contains(&t["verdict"].as_str().unwrap()),
            "{}",
            t["verdict"]
        );
        assert_eq!(t["permutation"]["metric"], "integral");
    }
    let by = |v: &str| tests.iter().find(|t| t["variable"] == v).unwrap();
    assert_eq!(by("shoulder_force_fe_N")["verdict"], "difference");
    assert_eq!(by("shoulder_angle_rot_deg")["verdict"], "difference");
    assert_eq!(
        by("shoulder_angle_aa_deg")["verdict"],
        "below the meaningful difference"
    );
    // The signed force: the affected group's F_fe is the more negative (a larger force
    // toward medial, −Z), the rotation angle the larger (more internal).
    assert!(fe.effect.as_ref().unwrap().difference < -3.0);
    assert!(rot.difference > 20.0);
    // The SPM figure: one test per panel, each threshold labelled with its t* and each
    // cluster with its p as spm1d prints it.
    let svg = std::fs::read_to_string(dir.join("figures/spm_shoulder_forces.svg")).unwrap();
    for label in ["t* = 4.69", "t* = 2.94", "p &lt; 0.001", "p = 0.029"] {
        assert!(svg.contains(&format!("\n{label}\n")), "{label}");
    }
    assert!(svg.contains("shoulder F on the flexion/extension axis (RFT)"));
    assert!(svg.contains("shoulder F on the flexion/extension axis (permutation)"));
    assert!(svg.contains("SPM{t}, + affected &gt; healthy"));
    assert!(!svg.contains("perm. t*"), "one test per panel");
    let svg = std::fs::read_to_string(dir.join("figures/group_shoulder_angles.svg")).unwrap();
    assert!(svg.contains("healthy mean ± minimal meaningful difference"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A study file with the given groups (name, member ids) over a cohort written by
/// `write_cohort` into `dir`.
fn study_of(dir: &std::path::Path, groups: &[(&str, &[&str])]) -> PathBuf {
    let members = armdyn_study::demo::cohort();
    let mut s = String::new();
    for (name, ids) in groups {
        s += &format!("[[groups]]\nname = \"{name}\"\n");
        for id in *ids {
            let m = members.iter().find(|m| m.id == *id).unwrap();
            let base = format!("{}/{id}", armdyn_study::demo::GROUPS[m.group]);
            s += &format!(
                "[[groups.subjects]]\nsubject = \"{base}/subject.toml\"\nstatic = \"{base}/static.c3d\"\n\
                 trials = [\"{base}/flexion1.c3d\"]\n"
            );
        }
    }
    let path = dir.join(format!("study-{}.toml", groups.len()));
    std::fs::write(&path, s).unwrap();
    path
}

/// Issue 14 item 1: one group, and one subject per group, are described (mean ± SD, the SD of
/// a one-subject group over its repetitions) without a test, and the report says why.
#[test]
fn one_group_or_one_subject_per_group_is_described_without_a_test() {
    let dir = temp_path("study-descriptive");
    armdyn_study::demo::write_cohort(&dir, 1, None).unwrap();
    let one = study_of(&dir, &[("healthy", &["H01", "H02", "H03"])]);
    let r = armdyn_report::run_study_in(&one, &dir.join("one"), &|_, _| {}).unwrap();
    assert_eq!(r.groups.len(), 1);
    assert!(r.spm.is_empty());
    let why = r.no_test.as_deref().unwrap();
    assert!(
        why.contains("one group") && why.contains("not tested"),
        "{why}"
    );
    let v = r.variable("shoulder_force_fe_N").unwrap();
    assert!(
        r.groups[0].sd[v][50] > 0.0,
        "an SD between the three subjects"
    );
    let html = std::fs::read_to_string(&r.report).unwrap();
    assert!(html.contains("No statistical test"), "the report says so");
    assert!(!html.contains("relabelings"), "no permutation test");
    for f in [
        "figures/group_shoulder_forces.svg",
        "figures/fig6_shoulder_forces.svg",
    ] {
        assert!(dir.join("one").join(f).is_file(), "{f}");
    }
    assert!(
        !dir.join("one/figures/spm_shoulder_forces.svg").exists(),
        "no SPM figure without a test"
    );
    let svg = std::fs::read_to_string(dir.join("one/figures/group_shoulder_forces.svg")).unwrap();
    assert!(svg.contains("(no statistical test)") && !svg.contains("clusters shaded"));
    assert!(
        html.contains("3 subjects (3 healthy)"),
        "the header counts one group"
    );
    let json: serde_json::Value = read_json(dir.join("one/spm.json"));
    assert!(json["contrast"].is_null());
    assert!(json["no_test"].as_str().unwrap().contains("one group"));

    let pair = study_of(&dir, &[("healthy", &["H01"]), ("affected", &["A01"])]);
    let r = armdyn_report::run_study_in(&pair, &dir.join("pair"), &|_, _| {}).unwrap();
    assert_eq!(r.groups.len(), 2);
    assert!(r.spm.is_empty());
    let why = r.no_test.as_deref().unwrap();
    assert!(
        why.contains("'healthy' has 1 subject") && why.contains("at least two subjects per group"),
        "{why}"
    );
    // One subject: no SD between subjects; its repetitions' SD is drawn instead.
    assert!(r.groups[0].sd[v].iter().all(|x| x.is_nan()));
    assert!(r.subjects[0].sd[v][50] > 0.0);
    let html = std::fs::read_to_string(&r.report).unwrap();
    assert!(html.contains("(one subject)"), "peaks without an SD");
    let svg = std::fs::read_to_string(dir.join("pair/figures/group_shoulder_forces.svg")).unwrap();
    assert!(svg.contains("a group of one subject: ± SD over its repetitions"));
    assert!(
        svg.matches("<polygon").count() >= 6,
        "a band per group and panel"
    );
    assert!(r.summary().contains("no group comparison"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Issue 11: a subject twice in one group, or in both groups, with the same arm, and two
/// subject files with one id, are errors naming the keys and ids (run as a user would).
#[test]
fn an_ambiguous_cohort_is_an_error_naming_the_entries() {
    let dir = temp_path("study-ambiguous");
    armdyn_study::demo::write_cohort(&dir, 2, None).unwrap();
    let entry = |base: &str, trial: u32| {
        format!(
            "[[groups.subjects]]\nsubject = \"{base}/subject.toml\"\nstatic = \"{base}/static.c3d\"\n\
             trials = [\"{base}/flexion{trial}.c3d\"]\n"
        )
    };
    let write = |name: &str, text: String| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    // H01 twice in one group (with its two trials split over the entries).
    let twice = write(
        "twice.toml",
        format!(
            "[[groups]]\nname = \"healthy\"\n{}{}{}",
            entry("healthy/H01", 1),
            entry("healthy/H01", 2),
            entry("healthy/H02", 1)
        ),
    );
    let e = armdyn_report::run_study(&twice, &|_, _| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("twice.toml")
            && e.contains("groups[0].subjects[1]")
            && e.contains("'H01'")
            && e.contains("listed twice")
            && e.contains("groups[0].subjects[0]"),
        "{e}"
    );
    // H01 in both groups.
    let both = write(
        "both.toml",
        format!(
            "[[groups]]\nname = \"healthy\"\n{}{}[[groups]]\nname = \"affected\"\n{}{}",
            entry("healthy/H01", 1),
            entry("healthy/H02", 1),
            entry("healthy/H01", 2),
            entry("affected/A01", 1)
        ),
    );
    let e = armdyn_report::run_study(&both, &|_, _| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("in both groups") && e.contains("'healthy'") && e.contains("'affected'"),
        "{e}"
    );
    // Another subject file with H01's id.
    let copy = dir.join("copy");
    std::fs::create_dir_all(&copy).unwrap();
    std::fs::copy(
        dir.join("healthy/H01/subject.toml"),
        copy.join("subject.toml"),
    )
    .unwrap();
    std::fs::copy(dir.join("healthy/H02/static.c3d"), copy.join("static.c3d")).unwrap();
    std::fs::copy(
        dir.join("healthy/H02/flexion1.c3d"),
        copy.join("flexion1.c3d"),
    )
    .unwrap();
    let ids = write(
        "ids.toml",
        format!(
            "[[groups]]\nname = \"healthy\"\n{}{}",
            entry("healthy/H01", 1),
            entry("copy", 1)
        ),
    );
    let e = armdyn_report::run_study(&ids, &|_, _| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("groups[0].subjects[1].subject")
            && e.contains("both have the id 'H01'")
            && e.contains("copy/subject.toml"),
        "{e}"
    );
    // The same trial file twice.
    let trial = write(
        "trial.toml",
        format!(
            "[[groups]]\nname = \"healthy\"\n{}",
            entry("healthy/H01", 1).replace(
                "trials = [\"healthy/H01/flexion1.c3d\"]",
                "trials = [\"healthy/H01/flexion1.c3d\", \"healthy/H01/../H01/flexion1.c3d\"]"
            )
        ),
    );
    let e = armdyn_report::run_study(&trial, &|_, _| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("groups[0].subjects[0].trials[1]") && e.contains("count twice"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The permutation tests report their relabellings as they run (`run_study_with`): every
/// test's work (here 30 random relabellings of 4 vs 4, each evaluated twice) is added to the
/// total and all of it is done by the end, the nine SPM variables at least; the results are
/// those of `run_study`.
#[test]
fn permutation_progress_is_reported_and_adds_up() {
    use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
    let dir = temp_path("study-progress");
    let study = armdyn_study::demo::write_cohort(&dir, 1, Some("out")).unwrap();
    let text = std::fs::read_to_string(&study).unwrap();
    std::fs::write(&study, format!("max_permutations = 30\n{text}")).unwrap();
    let (total, done, calls, trials) = (
        AtomicU64::new(0),
        AtomicU64::new(0),
        AtomicUsize::new(0),
        AtomicUsize::new(0),
    );
    let r = armdyn_report::run_study_with(
        &study,
        &dir.join("out"),
        &armdyn_study::Progress {
            trials: &|d, _| {
                trials.fetch_max(d, Ordering::Relaxed);
            },
            relabelings: &|t, d| {
                total.fetch_add(t, Ordering::Relaxed);
                done.fetch_add(d, Ordering::Relaxed);
                calls.fetch_add(1, Ordering::Relaxed);
            },
        },
    )
    .unwrap();
    let (total, done) = (total.into_inner(), done.into_inner());
    assert_eq!(trials.into_inner(), 8);
    assert_eq!(total, done);
    assert!(total >= 9 * 60 && total % 60 == 0, "{total}");
    assert!(calls.into_inner() >= 2 * 9);
    let p = r.spm[0].permutation.as_ref().unwrap();
    assert_eq!((p.n_permutations, p.exact), (30, false));
    let plain = armdyn_report::run_study(&study, &|_, _| {}).unwrap();
    for (a, b) in r.spm.iter().zip(&plain.spm) {
        assert_eq!(a.permutation, b.permutation, "{}", a.variable);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Issue 24 item 3: with `primary` the headline speaks of the primary outcome, tested at α;
/// the other 8 variables are secondary, each test's p Holm-corrected over them. On the demo
/// cohort the permutation p of the rotation angle, 1/35, becomes 8/35 = 0.229: only RFT's
/// p survives, so its verdict is `tests disagree`; shoulder |F_fe| keeps `difference`.
#[test]
fn a_primary_outcome_corrects_the_others() {
    use armdyn_study::verdict::{Role, Verdict};
    let dir = temp_path("study-primary");
    let study = armdyn_study::demo::write_cohort(&dir, 1, None).unwrap();
    let text = std::fs::read_to_string(&study)
        .unwrap()
        .replace(armdyn_study::demo::DEMO_UNCERTAINTY, "")
        .replace(
            "out = \"results\"\n",
            "out = \"results\"\nprimary = \"shoulder_force_fe_N\"\n",
        );
    assert!(text.contains("primary = "));
    let path = dir.join("study-primary.toml");
    std::fs::write(&path, text).unwrap();
    let r = armdyn_report::run_study_in(&path, &dir.join("out"), &|_, _| {}).unwrap();
    assert_eq!(r.primary.as_deref(), Some("shoulder_force_fe_N"));
    let fe = r.spm_of("shoulder_force_fe_N").unwrap();
    assert_eq!(fe.role, Role::Primary);
    assert!(fe.p_holm.is_none());
    assert_eq!(fe.verdict, Some(Verdict::Difference));
    let rot = r.spm_of("shoulder_angle_rot_deg").unwrap();
    assert_eq!(rot.role, Role::Secondary);
    let adj = rot.p_holm.unwrap();
    let raw = rot.p.unwrap();
    assert!((raw.permutation.unwrap() - 1.0 / 35.0).abs() < 1e-12);
    // Holm over 8: the permutation p's of the secondary variables are 1/35 (aa angle,
    // rotation angle, M_aa) and 1 (no cluster): the smallest three become 8/35.
    assert!(
        (adj.permutation.unwrap() - 8.0 / 35.0).abs() < 1e-12,
        "{adj:?}"
    );
    assert!(adj.rft.unwrap() < 0.05, "{adj:?}");
    assert_eq!(rot.verdict, Some(Verdict::TestsDisagree));
    assert!(
        r.spm
            .iter()
            .filter(|s| s.variable != "shoulder_force_fe_N")
            .all(|s| s.role == Role::Secondary)
    );
    let json: serde_json::Value = read_json(dir.join("out/spm.json"));
    assert_eq!(json["primary"], "shoulder_force_fe_N");
    assert_eq!(
        json["multiplicity"],
        "holm over the secondary variables, per test"
    );
    let t = json["tests"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["variable"] == "shoulder_angle_rot_deg")
        .unwrap();
    assert_eq!(t["role"], "secondary");
    assert_eq!(t["verdict"], "tests disagree");
    assert!(t["p_holm"]["permutation"].as_f64().unwrap() > 0.2);
    let html = std::fs::read_to_string(&r.report).unwrap();
    assert!(html.contains("Primary outcome: <b>shoulder F_fe (N)</b>"));
    assert!(html.contains("secondary (Holm)"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Issue 24 items 2, 3, 5 and 6 on the demo. Signed curves: the Monte Carlo band of each
/// group mean holds that mean (at 10 draws, its min–max: at ≥ 90 % of the nodes); with
/// `curves = "magnitude"` the |M_rot| mean lay outside its band at every node (the |·| of
/// each draw biased upward), which is why the default changed, and the verdicts of the
/// magnitudes are those the demo had. The report: the bands labelled min–max below 100 draws
/// in the group colours (not the clusters' grey), one robustness row per variable, the eight
/// de Leva notes one line, no "seed"/"SPEC", and every figure readable and described.
#[test]
fn signed_curves_and_a_readable_report() {
    use armdyn_report::plot::svg_text;
    use armdyn_study::verdict::Verdict;
    let dir = temp_path("study-signed");
    let s = armdyn_report::demo(&dir).unwrap();
    let r = &s.study;
    assert_eq!(r.curves, armdyn_study::variables::Curves::Signed);
    let u = r.uncertainty.as_ref().unwrap();
    assert_eq!((u.draws, u.band), (10, "min–max"));
    let inside = |r: &armdyn_study::StudyResult, name: &str, g: usize| {
        let u = r.uncertainty.as_ref().unwrap();
        let b = u.band(g, name).unwrap();
        let m = &r.groups[g].mean[r.variable(name).unwrap()];
        (0..101)
            .filter(|&i| b.lo[i] <= m[i] && m[i] <= b.hi[i])
            .count()
    };
    for name in armdyn_study::uncertainty::mc_variables(r.curves) {
        assert!(!name.contains("_abs"), "{name}");
        for g in 0..2 {
            let k = inside(r, name, g);
            assert!(
                k >= 91,
                "{name} group {g}: the mean inside its band at {k} of 101 nodes"
            );
        }
    }
    // The magnitudes, as the study file may still ask.
    let text = std::fs::read_to_string(&s.study_file)
        .unwrap()
        .replace("out = \"..\"\n", "out = \"..\"\ncurves = \"magnitude\"\n");
    assert!(text.contains("curves = \"magnitude\""));
    let path = dir.join("cohort/study-magnitude.toml");
    std::fs::write(&path, text).unwrap();
    let m = armdyn_report::run_study_in(&path, &dir.join("magnitude"), &|_, _| {}).unwrap();
    assert_eq!(m.spm[3].variable, "shoulder_force_fe_abs_N");
    for (v, want) in [
        ("shoulder_force_fe_abs_N", Verdict::Difference),
        ("shoulder_angle_rot_deg", Verdict::Difference),
        ("shoulder_angle_aa_deg", Verdict::BelowMeaningful),
    ] {
        assert_eq!(m.spm_of(v).unwrap().verdict, Some(want), "{v}");
    }
    assert_eq!(
        inside(&m, "shoulder_moment_rot_abs_Nm", 0),
        0,
        "the |·| bias"
    );
    let json: serde_json::Value = read_json(dir.join("magnitude/spm.json"));
    assert_eq!(json["curves"], "magnitude");

    let html = std::fs::read_to_string(&s.report).unwrap();
    // The warnings have their section, linked from the Contents, before the file list.
    assert!(html.contains("<a href=\"#warnings\">warnings</a>"));
    let (w, f) = (
        html.find("<h2 id=\"warnings\">").unwrap(),
        html.find("<h2 id=\"files\">").unwrap(),
    );
    assert!(w < f, "warnings after the files");
    // Bands: min–max, in the group colours; never "2.5–97.5 %" at 10 draws.
    assert!(html.contains("healthy: min–max of the mean over 10 draws"));
    assert!(
        !html.contains("2.5–97.5"),
        "a 10-draw band is not a 2.5–97.5 % band"
    );
    // The robustness table: one row per redrawn variable, each cell one line.
    let rob = &html[html.find("id=\"robustness\"").unwrap()..];
    let rob = &rob[rob.find("<table>").unwrap()..rob.find("</table>").unwrap()];
    assert_eq!(rob.matches("<tr>").count(), 1 + 6, "{rob}");
    assert!(!rob.contains("<br>"), "{rob}");
    assert!(
        rob.contains("9–90 %: 10 of 10 draws, 3 of 3 tables alone"),
        "{rob}"
    );
    // The eight de Leva notes: one line naming the eight subjects.
    assert_eq!(html.matches("de-leva: the subject").count(), 1, "merged");
    assert!(html.contains(
        "de-leva: the subject (… kg, … m) is shorter than 1.50 m and lighter than 40 kg"
    ));
    assert!(html.contains("(8 subjects or trials: H01, H02, H03, H04, A01, A02, A03, A04)"));
    // Words users do not have.
    for word in ["seed's", "SPEC", "the seed"] {
        assert!(!html.contains(word), "{word}");
    }
    // The signed axes name their positive sense; single-node clusters read "21 %".
    assert!(html.contains("F_fe (N), + along lateral Z"));
    assert!(html.contains("21 % (t &gt; t*"), "a one-node cluster");
    assert!(!html.contains("21–21 %"));
    // Every figure: a title and a description with its numbers; no label box overlapping
    // another; per panel, y ticks all different.
    for f in armdyn_report::report::FIGURE_FILES {
        let svg = std::fs::read_to_string(dir.join("figures").join(f)).unwrap();
        assert!(svg.contains("<title>") && svg.contains("<desc>"), "{f}");
        let texts = svg_text::texts(&svg);
        let bad = svg_text::overlaps(&texts);
        assert!(bad.is_empty(), "{f}: overlapping labels {bad:?}");
        for ticks in svg_text::y_ticks_per_panel(&svg) {
            let mut d = ticks.clone();
            d.sort();
            d.dedup();
            assert_eq!(d.len(), ticks.len(), "{f}: repeated ticks {ticks:?}");
        }
    }
    let svg = std::fs::read_to_string(dir.join("figures/group_shoulder_forces.svg")).unwrap();
    let desc = &svg[svg.find("<desc>").unwrap()..svg.find("</desc>").unwrap()];
    assert!(
        desc.contains("F_fe (N), + along lateral Z; healthy mean peaks at ")
            && desc.contains("significant RFT clusters 9–90 % (p &lt; 0.001)")
            && desc.contains("verdict: difference"),
        "{desc}"
    );
    // Angles: at least 2° of axis even where the groups' means are flat (the aa angle).
    let svg = std::fs::read_to_string(dir.join("figures/group_shoulder_angles.svg")).unwrap();
    for ticks in svg_text::y_ticks_per_panel(&svg) {
        let v: Vec<f64> = ticks.iter().map(|t| svg_text::value(t)).collect();
        let span = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - v.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(span >= 1.0, "{ticks:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

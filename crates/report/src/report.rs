//! The study's figures and its self-contained HTML report.
//!
//! The report is one file that needs no network when viewed: the SVG figures are inline,
//! and the 3-D view's three.js (MIT licence, header kept) is inlined as a `data:` module in an
//! import map. All text from study files (titles, group and subject names, paths, warnings) is
//! HTML-escaped. The page reports its own state for automated checks: `data-ready="3d"` on
//! `<body>` after the WebGL view has drawn a frame with visible content, `data-ready="no-webgl"`
//! (and a visible message) when WebGL is unavailable, and any script error in `#js-errors`
//! (and `data-js-error` on `<html>`).

use crate::plot::{
    Align, Band, LegendEntry, Line, Note, PERMUTATION, Panel, Span, THRESHOLD, group_colour, render,
};
use armdyn_study::headline::{Test, fmt_p};
use armdyn_study::study::{NODES, StudyResult, write_file, write_tables};
use armdyn_study::{Progress, StudyError, StudyFile};
use maud::{Markup, PreEscaped, html};
use std::fmt::Write as _;
use std::path::Path;

use crate::page::view_json;
pub use crate::page::{THREE_JS, base64};

struct Figure {
    file: &'static str,
    caption: String,
    svg: String,
}

fn pct() -> Vec<f64> {
    (0..NODES).map(|i| i as f64).collect()
}

fn series(y: &[f64]) -> Vec<(f64, f64)> {
    pct().into_iter().zip(y.iter().copied()).collect()
}

fn fig_err(file: &str, e: impl std::fmt::Display) -> StudyError {
    StudyError::Figure {
        file: file.to_string(),
        message: e.to_string(),
    }
}

/// The panel size of the study's figures, px (three to a row: see [`crate::plot`]).
const PANEL: (u32, u32) = (460, 460);

/// The minimal meaningful difference's lines on the group figures.
const MEANINGFUL: plotters::style::RGBColor = plotters::style::RGBColor(110, 110, 110);

/// Shading of the clusters random field theory finds significant.
const RFT_SPAN: plotters::style::RGBColor = plotters::style::RGBColor(150, 150, 150);

/// A panel for variable `v`: its caption and signed axis.
fn panel_for(r: &StudyResult, v: usize) -> Panel {
    Panel::new(
        r.variables[v].caption(),
        "movement (%)",
        r.variables[v].axis_label(),
    )
}

/// What a group panel of variable `v` shows, for its SVG `<desc>`: the axis, each group
/// mean's peak (largest magnitude, where), the significant clusters with their p.
fn group_summary(r: &StudyResult, v: usize) -> String {
    let var = &r.variables[v];
    let mut parts = vec![var.axis_label()];
    for g in &r.groups {
        let m = &g.mean[v];
        if let Some((i, x)) = m
            .iter()
            .enumerate()
            .filter(|(_, x)| x.is_finite())
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        {
            parts.push(format!(
                "{} mean peaks at {} at {i} %",
                g.name,
                crate::plot::sig(*x)
            ));
        }
    }
    if let Some(s) = r.spm_of(&var.name) {
        for (name, inf) in [
            ("RFT", s.rft.as_ref().map(|i| (&i.clusters, i.alpha))),
            (
                "permutation",
                s.permutation.as_ref().map(|i| (&i.clusters, i.alpha)),
            ),
        ] {
            let Some((clusters, alpha)) = inf else {
                continue;
            };
            let sig: Vec<String> = clusters
                .iter()
                .filter(|c| c.p < alpha)
                .map(|c| {
                    format!(
                        "{} ({})",
                        armdyn_study::headline::pct_range(c.start, c.end),
                        spm1d_p(c.p)
                    )
                })
                .collect();
            parts.push(if sig.is_empty() {
                format!("no significant {name} cluster")
            } else {
                format!("significant {name} clusters {}", sig.join(", "))
            });
        }
        if let Some(v) = s.verdict {
            parts.push(format!("verdict: {}", v.name()));
        }
    }
    parts.join("; ")
}

/// The legend entries of the groups, `healthy (n = 4)`.
fn group_legend(r: &StudyResult, suffix: &str) -> Vec<LegendEntry> {
    r.groups
        .iter()
        .enumerate()
        .map(|(g, gr)| {
            LegendEntry::line(
                format!("{} (n = {}){suffix}", gr.name, gr.subjects.len()),
                group_colour(g),
            )
        })
        .collect()
}

/// The significant clusters of variable `name` as shaded spans: random field theory's over
/// the whole height, the permutation test's as a strip along the top, so that a cluster only
/// one test finds significant shows as such.
fn cluster_spans(r: &StudyResult, name: &str) -> Vec<Span> {
    let Some(s) = r.spm_of(name) else {
        return Vec::new();
    };
    let span = |c: &&armdyn_stats::Cluster, colour, height| Span {
        start: c.start,
        end: c.end,
        colour,
        height,
    };
    s.significant()
        .iter()
        .map(|c| span(c, RFT_SPAN, 1.0))
        .chain(
            s.significant_permutation()
                .iter()
                .map(|c| span(c, PERMUTATION, 0.05)),
        )
        .collect()
}

/// The legend entries of the cluster shading, when a figure shows any.
fn span_legend(panels: &[Panel]) -> Vec<LegendEntry> {
    let has = |colour| {
        panels
            .iter()
            .flat_map(|p| &p.spans)
            .any(|s| s.colour == colour)
    };
    let mut v = Vec::new();
    if has(RFT_SPAN) {
        v.push(LegendEntry::fill("significant by RFT", RFT_SPAN, 0.22));
    }
    if has(PERMUTATION) {
        v.push(LegendEntry::fill(
            "significant by permutation (top strip)",
            PERMUTATION,
            0.7,
        ));
    }
    v
}

/// Figures 5/6: one line per subject (mean over its repetitions), coloured by group.
fn per_subject(r: &StudyResult, names: &[&str], title: &str, file: &'static str) -> Figure {
    let panels: Vec<Panel> = names
        .iter()
        .filter_map(|n| r.variable(n))
        .map(|v| {
            let mut p = panel_for(r, v);
            p.summary = Some(group_summary(r, v));
            p.lines = r
                .subjects
                .iter()
                .map(|s| Line {
                    label: None,
                    colour: group_colour(s.group),
                    points: series(&s.mean[v]),
                    width: 2,
                    dashed: false,
                })
                .collect();
            p
        })
        .collect();
    Figure {
        file,
        caption: title.to_string(),
        svg: String::new(),
    }
    .with(render(title, &group_legend(r, ""), &panels, 3, PANEL))
}

/// Group mean ± SD bands (a group of one subject: the SD over its repetitions).
fn group_bands(r: &StudyResult, names: &[&str], title: &str, file: &'static str) -> Figure {
    let panels: Vec<Panel> = names
        .iter()
        .filter_map(|n| r.variable(n))
        .map(|v| {
            let mut p = panel_for(r, v);
            for (g, gr) in r.groups.iter().enumerate() {
                let m = &gr.mean[v];
                let sd = match gr.subjects.as_slice() {
                    [only] => &r.subjects[*only].sd[v],
                    _ => &gr.sd[v],
                };
                p.bands.push(Band {
                    colour: group_colour(g),
                    x: pct(),
                    lower: m.iter().zip(sd).map(|(m, s)| m - s).collect(),
                    upper: m.iter().zip(sd).map(|(m, s)| m + s).collect(),
                });
                p.lines.push(Line {
                    label: None,
                    colour: group_colour(g),
                    points: series(m),
                    width: 2,
                    dashed: false,
                });
            }
            // The minimal meaningful difference as dashed lines around the first group's
            // mean: the second group's mean outside them differs by more than it.
            if r.no_test.is_none() && r.groups.len() == 2 {
                let mm = r.min_meaningful.of(r.variables[v].quantity);
                for sign in [-1.0, 1.0] {
                    p.lines.push(Line {
                        label: None,
                        colour: MEANINGFUL,
                        points: series(
                            &r.groups[0].mean[v]
                                .iter()
                                .map(|m| m + sign * mm)
                                .collect::<Vec<_>>(),
                        ),
                        width: 1,
                        dashed: true,
                    });
                }
            }
            p.spans = cluster_spans(r, &r.variables[v].name);
            p.summary = Some(group_summary(r, v));
            p
        })
        .collect();
    let one = r.groups.iter().any(|g| g.subjects.len() == 1);
    let mut legend = group_legend(r, ", mean ± SD");
    if one {
        legend.push(LegendEntry::fill(
            "a group of one subject: ± SD over its repetitions",
            plotters::style::RGBColor(120, 120, 120),
            0.22,
        ));
    }
    if r.no_test.is_none() && r.groups.len() == 2 {
        legend.push(LegendEntry::dashed(
            format!("{} mean ± minimal meaningful difference", r.groups[0].name),
            MEANINGFUL,
        ));
    }
    legend.extend(span_legend(&panels));
    let title = if r.no_test.is_some() {
        format!("{title} (no statistical test)")
    } else {
        format!("{title} (significant SPM clusters shaded)")
    };
    Figure {
        file,
        caption: title.clone(),
        svg: String::new(),
    }
    .with(render(&title, &legend, &panels, 3, PANEL))
}

/// The group means with their Monte Carlo band (2.5–97.5 % of the draws of all sources of
/// the group's mean curve, or their min–max below 100 draws), the significant clusters shaded as in the group figures.
fn mc_figure(
    r: &StudyResult,
    u: &armdyn_study::uncertainty::StudyDraws,
    names: &[&str],
    title: &str,
    file: &'static str,
) -> Figure {
    let panels: Vec<Panel> = names
        .iter()
        .filter_map(|n| r.variable(n))
        .map(|v| {
            let mut p = panel_for(r, v);
            let name = &r.variables[v].name;
            for (g, gr) in r.groups.iter().enumerate() {
                if let Some(b) = u.band(g, name) {
                    p.bands.push(Band {
                        colour: group_colour(g),
                        x: pct(),
                        lower: b.lo.clone(),
                        upper: b.hi.clone(),
                    });
                }
                p.lines.push(Line {
                    label: None,
                    colour: group_colour(g),
                    points: series(&gr.mean[v]),
                    width: 2,
                    dashed: false,
                });
            }
            p.spans = cluster_spans(r, name);
            let widest = (0..r.groups.len())
                .filter_map(|g| u.band(g, name))
                .flat_map(|b| b.lo.iter().zip(&b.hi).map(|(l, h)| h - l))
                .filter(|w| w.is_finite())
                .fold(0.0f64, f64::max);
            p.summary = Some(format!(
                "{}; the Monte Carlo bands ({} of {} draws) are at most {} wide",
                group_summary(r, v),
                u.band,
                u.draws,
                crate::plot::sig(widest)
            ));
            p
        })
        .collect();
    let mut legend = group_legend(r, ", mean");
    // The bands in their group's colour: distinct from the grey of the significant clusters.
    for (g, gr) in r.groups.iter().enumerate() {
        legend.push(LegendEntry::fill(
            format!("{}: {} of the mean over {} draws", gr.name, u.band, u.draws),
            group_colour(g),
            0.22,
        ));
    }
    legend.extend(span_legend(&panels));
    Figure {
        file,
        caption: format!("{title} ({})", u.method()),
        svg: String::new(),
    }
    .with(render(title, &legend, &panels, 3, PANEL))
}

/// The robustness section: what was drawn, then per compared load variable how often each
/// significant cluster survives, and the bands.
fn uncertainty_section(r: &StudyResult, figs: &[Figure]) -> Markup {
    let Some(u) = &r.uncertainty else {
        return html! {};
    };
    let curves = match u.curves {
        armdyn_study::variables::Curves::Signed => "signed",
        armdyn_study::variables::Curves::Magnitude => "absolute",
    };
    let alone = if u.source_draws > 0 {
        format!(
            "Then {} draws of each source alone (the BSP alone: every table once).",
            u.source_draws
        )
    } else {
        "Then the BSP alone: every table once.".into()
    };
    html! {
        h2 id="robustness" { "Robustness to the inputs (Monte Carlo)" }
        "\n"
        p {
            (armdyn_study::headline::upper_first(&u.method()))
            ". Each draw re-analyses every trial with that draw's inputs (one BSP table and one \
             cutoff for the whole cohort, each subject's joint centres displaced once for all its \
             trials, marker noise per trial), cuts the repetitions where the nominal analysis \
             found them, and repeats both tests of each " (curves) " shoulder load. " (alone)
            " A cluster " i { "survives" } " a draw when the same test finds a significant \
             cluster of the same sign overlapping it. Every draw's clusters are in "
            code { "uncertainty_draws.csv" } ", the counts in " code { "uncertainty.json" }
            ", the bands in " code { "group_curves_mc.csv" }
            ". The angles' comparison is not redrawn."
        }
        "\n"
        @if let Some(why) = &r.no_test {
            p { "No group test (" (why) "): the draws give the bands of the group means only." }
            "\n"
        } @else {
            (survival_table(u))
        }
        (figures_html(figs, &["mc_shoulder_forces.svg", "mc_shoulder_moments.svg"]))
    }
}

/// One line of a test's robustness for the condensed table: per nominal significant
/// cluster `13–86 %: 10 of 10 draws, 3 of 3 tables alone`, or for a test that found none, in
/// how many draws it finds one.
fn survival_cell(v: &armdyn_study::uncertainty::VariableDraws, test: Test) -> String {
    let own: Vec<String> = v
        .clusters
        .iter()
        .filter(|s| s.test == test)
        .map(|s| {
            let mut t = format!(
                "{}: {}",
                armdyn_study::headline::pct_range(s.cluster.start, s.cluster.end),
                s.all.map_or("–".into(), |a| format!("{} draws", a.text()))
            );
            if !s.tables.is_empty() {
                let kept = s.tables.iter().filter(|(_, k)| *k).count();
                let _ = write!(t, ", {kept} of {} tables alone", s.tables.len());
            }
            t
        })
        .collect();
    if !own.is_empty() {
        return own.join("; ");
    }
    match v.any_significant.iter().find(|(t, _)| *t == test) {
        Some((_, c)) => format!("none nominal; any in {} draws", c.text()),
        None => "none nominal".into(),
    }
}

/// Per compared load variable, one row: how often each test's nominal significant clusters
/// survive the draws (the counts by table and by source alone are in `uncertainty.json`).
fn survival_table(u: &armdyn_study::uncertainty::StudyDraws) -> Markup {
    html! {
        table {
            tr {
                th class="l" { "variable" }
                th class="l" { "RFT: nominal clusters, draws significant" }
                th class="l" { "permutation: nominal clusters, draws significant" }
            }
            "\n"
            @for v in &u.variables {
                tr {
                    td class="l" { (v.label) }
                    td class="l" { (survival_cell(v, Test::Rft)) }
                    td class="l" { (survival_cell(v, Test::Permutation)) }
                }
                "\n"
            }
        }
        "\n"
    }
}

/// The headline's robustness sentence for a variable: what the draws of the test the
/// headline leads with say, then the other test's.
fn robustness_sentence(r: &StudyResult, variable: &str) -> Option<Markup> {
    let u = r.uncertainty.as_ref()?;
    let v = u.of(variable)?;
    let lead = r.spm_of(variable)?.headline.as_ref()?.lead;
    let other = match lead {
        Test::Rft => Test::Permutation,
        Test::Permutation => Test::Rft,
    };
    let name = |t: Test| match t {
        Test::Rft => "RFT",
        Test::Permutation => "permutation",
    };
    Some(html! {
        b { "Robustness" } " over " (u.draws) " Monte Carlo draws of the inputs ("
        a href="#robustness" { "details" } "): " (name(lead)) " " (survival_cell(v, lead)) "; "
        (name(other)) " " (survival_cell(v, other)) "."
    })
}

/// A p-value as spm1d's figures print it: `p = 0.029`, or `p < 0.001` below 0.0005.
pub(crate) fn spm1d_p(p: f64) -> String {
    if !p.is_finite() {
        "p –".into()
    } else if p < 0.0005 {
        "p < 0.001".into()
    } else {
        format!("p = {p:.3}")
    }
}

/// SPM{t} curves, one test per panel: a row of random field theory's panels, then a row of
/// the permutation test's, each with its ±t* (labelled) and each cluster's p (as spm1d
/// prints it) beside the threshold it crossed; its significant clusters shaded.
fn spm_figure(r: &StudyResult, names: &[&str], title: &str, file: &'static str) -> Figure {
    use plotters::style::RGBColor;
    let tested: Vec<&armdyn_study::study::SpmResult> =
        names.iter().filter_map(|n| r.spm_of(n)).collect();
    let mut panels = Vec::new();
    for test in [Test::Rft, Test::Permutation] {
        for s in &tested {
            let caption = r
                .variable(&s.variable)
                .map_or_else(|| s.label.clone(), |v| r.variables[v].caption());
            // The test's threshold, clusters and α.
            let (name, colour, inference) = match test {
                Test::Rft => (
                    "RFT",
                    THRESHOLD,
                    s.rft.as_ref().map(|i| (i.t_critical, &i.clusters, i.alpha)),
                ),
                Test::Permutation => (
                    "permutation",
                    PERMUTATION,
                    s.permutation
                        .as_ref()
                        .map(|i| (i.t_critical, &i.clusters, i.alpha)),
                ),
            };
            let mut p = Panel::new(
                format!("{caption} ({name})"),
                "movement (%)",
                format!("SPM{{t}}, + {} > {}", s.group_a, s.group_b),
            );
            p.headroom = 0.12;
            let (Some(rft), Some((t, clusters, alpha))) = (&s.rft, inference) else {
                p.summary = Some(format!("{name} not computed"));
                panels.push(p);
                continue;
            };
            p.lines.push(Line {
                label: None,
                colour: RGBColor(30, 30, 30),
                points: series(&rft.t),
                width: 2,
                dashed: false,
            });
            for sign in [1.0, -1.0] {
                p.lines.push(Line {
                    label: None,
                    colour,
                    points: vec![(0.0, sign * t), (100.0, sign * t)],
                    width: 2,
                    dashed: true,
                });
            }
            // The threshold's label on the side of zero the curve reaches least, each
            // cluster's p at the cluster's middle, both on the threshold's inner side (inside a
            // cluster the curve is beyond it); the figure keeps them off the line and apart.
            let reach = |sign: f64| {
                rft.t
                    .iter()
                    .filter(|x| x.is_finite())
                    .fold(0.0f64, |m, x| m.max(sign * x))
            };
            let side = if reach(1.0) >= reach(-1.0) { -1.0 } else { 1.0 };
            // Toward zero: inside the axes whatever the side.
            p.notes.push(Note {
                x: 1.0,
                y: side * t,
                text: format!("t* = {t:.2}"),
                colour,
                align: Align::Left,
                above: side < 0.0,
            });
            // A cluster narrower than its label gets it beside it, off the curve's peak.
            for c in clusters {
                let (x, align) = if c.end - c.start >= 20.0 {
                    (((c.start + c.end) / 2.0).clamp(12.0, 88.0), Align::Centre)
                } else if c.end < 70.0 {
                    (c.end + 2.0, Align::Left)
                } else {
                    (c.start - 2.0, Align::Right)
                };
                p.notes.push(Note {
                    x,
                    y: f64::from(c.sign) * t,
                    text: spm1d_p(c.p),
                    colour,
                    align,
                    above: c.sign < 0,
                });
            }
            let sig: Vec<&armdyn_stats::Cluster> =
                clusters.iter().filter(|c| c.p < alpha).collect();
            p.spans = sig
                .iter()
                .map(|c| Span {
                    start: c.start,
                    end: c.end,
                    colour: match test {
                        Test::Rft => RFT_SPAN,
                        Test::Permutation => PERMUTATION,
                    },
                    height: 1.0,
                })
                .collect();
            let maxt = reach(1.0).max(reach(-1.0));
            let clusters = if clusters.is_empty() {
                "no cluster".to_string()
            } else {
                clusters
                    .iter()
                    .map(|c| {
                        format!(
                            "cluster {} ({}, {})",
                            armdyn_study::headline::pct_range(c.start, c.end),
                            if c.sign > 0 { "t > t*" } else { "t < −t*" },
                            spm1d_p(c.p)
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("; ")
            };
            p.summary = Some(format!(
                "SPM{{t}} ({} minus {}), max |t| {maxt:.2}, {name} threshold t* = {t:.2}: {clusters}",
                s.group_a, s.group_b
            ));
            panels.push(p);
        }
    }
    let has = |c| panels.iter().flat_map(|p| &p.spans).any(|s| s.colour == c);
    let mut legend = vec![
        LegendEntry::line("SPM{t}", RGBColor(30, 30, 30)),
        LegendEntry::dashed("RFT threshold ±t* (top row)", THRESHOLD),
        LegendEntry::dashed("permutation threshold ±t* (bottom row)", PERMUTATION),
    ];
    if has(RFT_SPAN) {
        legend.push(LegendEntry::fill("significant by RFT", RFT_SPAN, 0.22));
    }
    if has(PERMUTATION) {
        legend.push(LegendEntry::fill(
            "significant by permutation",
            PERMUTATION,
            0.22,
        ));
    }
    Figure {
        file,
        caption: title.to_string(),
        svg: String::new(),
    }
    .with(render(title, &legend, &panels, 3, PANEL))
}

impl Figure {
    fn with(mut self, svg: Result<String, String>) -> Self {
        match svg {
            Ok(s) => self.svg = s,
            Err(e) => self.caption = format!("{} (not drawn: {e})", self.caption),
        }
        self
    }
}

const ANGLES: [&str; 3] = [
    "shoulder_angle_fe_deg",
    "shoulder_angle_aa_deg",
    "shoulder_angle_rot_deg",
];
/// The peaks table's loads: peaks are magnitudes whatever the curves compared.
const ABS_FORCES: [&str; 3] = [
    "shoulder_force_fe_abs_N",
    "shoulder_force_aa_abs_N",
    "shoulder_force_rot_abs_N",
];
const ABS_MOMENTS: [&str; 3] = [
    "shoulder_moment_fe_abs_Nm",
    "shoulder_moment_aa_abs_Nm",
    "shoulder_moment_rot_abs_Nm",
];

type DrawFn =
    fn(&armdyn::simulate::Simulation, &Path) -> Result<(), crate::plot::simulation::FigureError>;

/// The files a study writes into its output folder (tables, SPM JSON, figures, report), for
/// the guard that no output replaces an input.
pub fn planned_outputs(out_dir: &Path) -> Vec<std::path::PathBuf> {
    let mut v: Vec<std::path::PathBuf> = [
        "group_curves.csv",
        "subject_curves.csv",
        "peaks.csv",
        "peak_summary.csv",
        "spm.json",
        "report.html",
        "uncertainty.json",
        "uncertainty_draws.csv",
        "group_curves_mc.csv",
    ]
    .iter()
    .map(|f| out_dir.join(f))
    .collect();
    for f in FIGURE_FILES {
        v.push(out_dir.join("figures").join(f));
    }
    v
}

/// The figures of a study report, in `figures/`.
pub const FIGURE_FILES: [&str; 12] = [
    "fig5_shoulder_angles.svg",
    "fig6_shoulder_forces.svg",
    "group_shoulder_angles.svg",
    "group_shoulder_forces.svg",
    "group_shoulder_moments.svg",
    "spm_shoulder_forces.svg",
    "spm_shoulder_angles.svg",
    "spm_shoulder_moments.svg",
    "figure3_simulation.svg",
    "figure4_force_direction.svg",
    "mc_shoulder_forces.svg",
    "mc_shoulder_moments.svg",
];

/// Runs a study file; results go to the file's `out` directory (default `results` beside it).
/// `progress(done, total)` is called as trials finish (from worker threads).
pub fn run_study(
    path: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<StudyResult, StudyError> {
    let study = StudyFile::read(path)?;
    let out = StudyFile::resolve(path, &study.out);
    run_loaded(&study, path, &out, &trials_only(progress))
}

/// As [`run_study`], writing into `out_dir` instead of the study file's `out`.
pub fn run_study_in(
    path: &Path,
    out_dir: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<StudyResult, StudyError> {
    run_study_with(path, out_dir, &trials_only(progress))
}

/// As [`run_study_in`], reporting the permutation tests' progress too.
pub fn run_study_with(
    path: &Path,
    out_dir: &Path,
    progress: &Progress<'_>,
) -> Result<StudyResult, StudyError> {
    let study = StudyFile::read(path)?;
    run_loaded(&study, path, out_dir, progress)
}

fn trials_only<'a>(trials: &'a (dyn Fn(usize, usize) + Sync)) -> Progress<'a> {
    Progress {
        trials,
        relabelings: &|_, _| {},
    }
}

/// Analyses the study ([`armdyn_study::analyse_study`]) and writes its outputs.
fn run_loaded(
    study: &StudyFile,
    path: &Path,
    out_dir: &Path,
    progress: &Progress<'_>,
) -> Result<StudyResult, StudyError> {
    let mut result = armdyn_study::analyse_study(study, path, out_dir, progress)?;
    write_all(&mut result)?;
    Ok(result)
}

/// Writes the tables, figures and report of a study into `r.out_dir`: all of them into a fresh
/// temporary folder inside it first ([`armdyn::output::StagingDir`]), moved into place once
/// all are complete, so that a full disk or a kill leaves the previous complete result.
pub(crate) fn write_all(r: &mut StudyResult) -> Result<(), StudyError> {
    let final_dir = r.out_dir.clone();
    let stage = armdyn::output::StagingDir::new(&final_dir)?;
    r.out_dir = stage.path().to_path_buf();
    let written = write_staged(r, &final_dir);
    r.out_dir = final_dir;
    written?;
    r.files = r.files.iter().map(|f| stage.final_path(f)).collect();
    r.report = stage.final_path(&r.report);
    stage.commit()?;
    Ok(())
}

fn write_staged(r: &mut StudyResult, final_dir: &Path) -> Result<(), StudyError> {
    let dir = r.out_dir.clone();
    let fig_dir = dir.join("figures");
    for d in [&dir, &fig_dir] {
        std::fs::create_dir_all(d).map_err(|source| StudyError::Io {
            path: d.clone(),
            source,
        })?;
    }
    write_tables(r)?;
    let (forces, moments) = (r.curves.forces(), r.curves.moments());
    let (force_t, moment_t) = match r.curves {
        armdyn_study::variables::Curves::Signed => ("Shoulder net force", "Shoulder net moment"),
        armdyn_study::variables::Curves::Magnitude => (
            "Absolute shoulder net force",
            "Absolute shoulder net moment",
        ),
    };
    let mut figures = vec![
        per_subject(
            r,
            &ANGLES,
            "Figure 5 — shoulder angles per subject (mean of each subject's repetitions)",
            "fig5_shoulder_angles.svg",
        ),
        per_subject(
            r,
            &forces,
            &format!(
                "Figure 6 — {} in the humeral anatomical axes per subject",
                force_t.to_lowercase()
            ),
            "fig6_shoulder_forces.svg",
        ),
        group_bands(
            r,
            &ANGLES,
            "Shoulder angles: group mean ± SD",
            "group_shoulder_angles.svg",
        ),
        group_bands(
            r,
            &forces,
            &format!("{force_t}: group mean ± SD"),
            "group_shoulder_forces.svg",
        ),
        group_bands(
            r,
            &moments,
            &format!("{moment_t}: group mean ± SD"),
            "group_shoulder_moments.svg",
        ),
    ];
    // The SPM figures only when the groups were tested.
    if r.no_test.is_none() {
        figures.extend([
            spm_figure(
                r,
                &forces,
                &format!("SPM{{t}} of the {}", force_t.to_lowercase()),
                "spm_shoulder_forces.svg",
            ),
            spm_figure(
                r,
                &ANGLES,
                "SPM{t} of the shoulder angles",
                "spm_shoulder_angles.svg",
            ),
            spm_figure(
                r,
                &moments,
                &format!("SPM{{t}} of the {}", moment_t.to_lowercase()),
                "spm_shoulder_moments.svg",
            ),
        ]);
    }
    if let Some(u) = &r.uncertainty
        && u.draws > 0
    {
        figures.extend([
            mc_figure(
                r,
                u,
                &forces,
                &format!("{force_t}: group means and their Monte Carlo bands"),
                "mc_shoulder_forces.svg",
            ),
            mc_figure(
                r,
                u,
                &moments,
                &format!("{moment_t}: group means and their Monte Carlo bands"),
                "mc_shoulder_moments.svg",
            ),
        ]);
    }
    let mut files = std::mem::take(&mut r.files);
    for f in &figures {
        if !f.svg.is_empty() {
            write_file(&mut files, &fig_dir.join(f.file), f.svg.as_bytes())?;
        }
    }
    // The original study's simulation (Figures 3 and 4), drawn by crate::plot::simulation.
    let sim = armdyn::simulate::run(
        &armdyn::simulate::SimulationConfig::default(),
        Path::new("<built-in simulation>"),
    )?;
    for (file, caption, draw) in [
        (
            "figure3_simulation.svg",
            "Figure 3 — the simulation of the original study: a 30 kg, 1.35 m boy flexes the shoulder 0° → 150° → 0° \
             in 4 s at internal rotations 0–50°; the absolute shoulder force along the humeral \
             flexion/extension axis grows with internal rotation",
            crate::plot::simulation::figure3 as DrawFn,
        ),
        (
            "figure4_force_direction.svg",
            "Figure 4 — direction of the shoulder force in the humeral frame during the simulated movement",
            crate::plot::simulation::figure4,
        ),
    ] {
        let path = fig_dir.join(file);
        draw(&sim, &path).map_err(|e| fig_err(file, e))?;
        let svg = std::fs::read_to_string(&path).map_err(|source| StudyError::Io {
            path: path.clone(),
            source,
        })?;
        files.push(path);
        figures.push(Figure {
            file,
            caption: caption.to_string(),
            svg,
        });
    }
    r.report = dir.join("report.html");
    r.files = files;
    let html = html(r, &figures, final_dir);
    let mut files = std::mem::take(&mut r.files);
    write_file(&mut files, &r.report.clone(), html.as_bytes())?;
    r.files = files;
    Ok(())
}

/// The SPM section of a comparison of two groups: method, both tests' verdicts per variable,
/// the table (each cluster's p beside its test's t*) and the SPM figures.
fn spm_section(r: &StudyResult, figs: &[Figure]) -> Markup {
    let (ga, gb) = (&r.groups[0], &r.groups[1]);
    let perm = r.spm.iter().find_map(|s| s.permutation.as_ref());
    let metric = match r.cluster_metric {
        armdyn_stats::ClusterMetric::Integral => "integral of |t| − t*, as spm1d's default",
        armdyn_stats::ClusterMetric::Extent => "extent",
        armdyn_stats::ClusterMetric::Height => "height (peak |t|)",
    };
    html! {
        p {
            "Two-sample SPM{t} (equal variances) over the subjects' mean curves, t = " (gb.name)
            " − " (ga.name) ", α = " (r.alpha) " two-tailed. The critical threshold t* and the \
             cluster p-values come from random field theory (1-D t field, smoothness estimated \
             from the residuals). A non-parametric permutation SPM{t} (maximum |t| distribution; \
             clusters scored by their " (metric) ") is the cross-check."
        }
        "\n"
        @if let Some(p) = perm {
            (permutation_note(r, p))
        }
        // Both tests per variable in words; a disagreement is marked.
        p {
            "What the two tests say, per variable (a cluster is significant when its p < α; where \
             the tests disagree, the more conservative leads):"
        }
        "\n"
        ul class="verdicts" {
            "\n"
            @for s in &r.spm {
                @if let Some(v) = &s.headline {
                    @let disagree = s.verdict == Some(armdyn_study::verdict::Verdict::TestsDisagree)
                        || (s.verdict.is_none() && v.agreement.disagree());
                    li class=[disagree.then_some("disagree")] { b { (s.label) } ": " (v.text) }
                    "\n"
                }
            }
        }
        "\n"
        table {
            tr {
                th class="l" { "variable" }
                th { "FWHM (%)" }
                th { "RFT t*" }
                th class="l" { "RFT clusters (p)" }
                th { "permutation t*" }
                th class="l" { "permutation clusters (p)" }
                th { "max |t|" }
                th { "permutation p of max |t|" }
                th { "largest difference of means (95 % CI)" }
                th { "Hedges' g" }
            }
            "\n"
            @for s in &r.spm {
                (spm_row(s))
            }
        }
        "\n"
        (figures_html(
            figs,
            &["spm_shoulder_forces.svg", "spm_shoulder_angles.svg", "spm_shoulder_moments.svg"],
        ))
    }
}

/// How far the permutation test can go with these groups: its relabelings and smallest p.
fn permutation_note(r: &StudyResult, p: &armdyn_stats::PermutationSpmT) -> Markup {
    let (na, nb) = (r.groups[0].subjects.len(), r.groups[1].subjects.len());
    html! {
        p class="note" {
            "Permutation test: " (na) " and " (nb) " subjects give C(" (na + nb) ", " (nb) ") = "
            (p.n_relabelings) " relabelings; " (p.n_permutations) " "
            @if p.exact {
                "(all of them, two-tailed: one per complementary pair when the groups are equal in \
                 size)"
            } @else {
                "random relabelings"
            }
            " evaluated" @if !p.exact { " (seeded)" }
            ". The smallest p-value a permutation test can give here is "
            b { (format!("{:.4}", p.min_p)) }
            @if p.min_p > r.alpha {
                " — larger than α: nothing can be significant by permutation"
            } @else {
                ": with so few subjects it cannot confirm an effect more strongly than that, \
                 whatever the data"
            }
            "."
        }
        "\n"
    }
}

/// A variable's row of the SPM table: both tests' thresholds and clusters, the largest |t|,
/// and the effect's size.
fn spm_row(s: &armdyn_study::study::SpmResult) -> Markup {
    let Some(rft) = &s.rft else {
        return html! {
            tr {
                td class="l" { (s.label) }
                td colspan="9" class="l" { "not computed: " (s.error.as_deref().unwrap_or("")) }
            }
            "\n"
        };
    };
    let clusters = |c: &[armdyn_stats::Cluster], alpha: f64| -> Markup {
        html! {
            @if c.is_empty() { "none" }
            @for (i, c) in c.iter().enumerate() {
                @if i > 0 { br; }
                span class=(if c.p < alpha { "sig" } else { "" }) {
                    (armdyn_study::headline::pct_range(c.start, c.end))
                    " (t " (if c.sign > 0 { "> t*" } else { "< −t*" }) ", p " (fmt_p(c.p)) ")"
                }
            }
        }
    };
    // The effect's size next to its significance: where |mean A − mean B| is largest.
    let (diff, g) = s.effect.as_ref().map_or(("–".into(), "–".into()), |e| {
        (
            format!(
                "{} {} at {:.0} % ({} to {})",
                armdyn_study::verdict::sig3(e.difference),
                if e.unit == "Nm" { "N·m" } else { e.unit },
                e.at_pct,
                armdyn_study::verdict::sig3(e.ci95[0]),
                armdyn_study::verdict::sig3(e.ci95[1])
            ),
            fmt(e.hedges_g, 2),
        )
    });
    let maxt = rft
        .t
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let perm = s.permutation.as_ref();
    html! {
        tr {
            td class="l" { (s.label) }
            td { (fmt(rft.fwhm, 1)) }
            td { (fmt(rft.t_critical, 3)) }
            td class="l" { (clusters(&rft.clusters, rft.alpha)) }
            td { (perm.map_or("–".into(), |p| fmt(p.t_critical, 3))) }
            td class="l" {
                @match perm {
                    Some(p) => { (clusters(&p.clusters, p.alpha)) }
                    None => { "–" }
                }
            }
            td { (fmt(maxt, 2)) }
            td { (perm.map_or("–".into(), |p| fmt(p.p_max, 4))) }
            td { (diff) }
            td { (g) }
        }
        "\n"
    }
}

/// The verdicts, one row per variable: role, verdict, the effect with its CI, both tests' p
/// (Holm-corrected for secondary variables), and how many tests were run.
fn verdict_table(r: &StudyResult) -> Markup {
    let n = r.spm.len();
    let mm = &r.min_meaningful;
    html! {
        p id="verdicts" {
            "Verdicts (" code { "spm.json" } ": " code { "verdict" } ", " code { "effect" } "): "
            i { "difference" }
            " when both tests are significant and the largest difference of the group means \
             exceeds the minimal meaningful difference (" (mm.angle_deg) " deg for angles, "
            (mm.force_n) " N for forces, " (mm.moment_nm) " N·m for moments); "
            i { "below the meaningful difference" }
            " when a test is significant but the difference is no larger; "
            i { "tests disagree" } " when only one test is significant; "
            i { "no difference" }
            " when neither is. The 95 % CI is t-based (pooled SD) at the node of the largest \
             difference; it does not allow for that node having been chosen. "
            @match &r.primary {
                Some(p) => {
                    "Primary outcome: "
                    b {
                        (r.spm.iter().find(|s| &s.variable == p).map_or(p.as_str(), |s| &s.label))
                    }
                    ", tested at α = " (r.alpha) "; the other " (n.saturating_sub(1))
                    " variables are secondary, each test's p Holm-corrected over them."
                }
                None => {
                    b { "No primary outcome is named" } " (" code { "primary" }
                    " in the study file): " (n) " variables are each tested twice at α = "
                    (r.alpha) " without correction, so about "
                    (format!("{:.1}", 2.0 * n as f64 * r.alpha))
                    " significant results are expected by chance alone if nothing differs."
                }
            }
        }
        "\n"
        table {
            tr {
                th class="l" { "variable" }
                th class="l" { "role" }
                th class="l" { "verdict" }
                th class="l" { "largest difference of means (95 % CI; Hedges' g)" }
                th { "meaningful" }
                th { "RFT p" }
                th { "permutation p" }
            }
            "\n"
            @for s in &r.spm {
                (verdict_row(s))
            }
        }
        "\n"
    }
}

/// A variable's row of the verdicts: role, verdict, effect, and both tests' p (Holm-corrected
/// beside the raw p for a secondary variable).
fn verdict_row(s: &armdyn_study::study::SpmResult) -> Markup {
    use armdyn_study::verdict::{Role, TestP, Verdict};
    let style = match s.verdict {
        Some(Verdict::Difference) => Some("background:#e8f5e9"),
        Some(Verdict::TestsDisagree) => Some("background:#fff4e5"),
        Some(Verdict::BelowMeaningful) => Some("background:#f3f3f3"),
        _ => None,
    };
    let role = match s.role {
        Role::Primary => "primary",
        Role::Secondary => "secondary (Holm)",
        Role::Uncorrected => "uncorrected",
    };
    let bare = |p: f64| fmt_p(p).trim_start_matches("= ").to_string();
    // A test's p, or that it found no cluster.
    let ps = |p: Option<f64>, adj: Option<f64>, none: bool| match (p, adj) {
        _ if none => "no cluster".to_string(),
        (Some(p), Some(a)) => format!("{} (raw {})", bare(a), bare(p)),
        (Some(p), None) => bare(p),
        _ => "–".into(),
    };
    let raw = s.p.unwrap_or(TestP {
        rft: None,
        permutation: None,
    });
    let adj = s.p_holm;
    let rft_none = s.rft.as_ref().is_some_and(|t| t.clusters.is_empty());
    let perm_none = s
        .permutation
        .as_ref()
        .is_some_and(|t| t.clusters.is_empty());
    html! {
        tr style=[style] {
            td class="l" { (s.label) }
            td class="l" { (role) }
            td class="l" { b { (s.verdict.map_or("not computed", |v| v.name())) } }
            td class="l" { (s.effect.as_ref().map_or("–".into(), |e| e.text())) }
            td {
                @match &s.effect {
                    Some(e) => {
                        (if e.meaningful { "yes" } else { "no" }) " (> " (e.min_meaningful) " "
                        (if e.unit == "Nm" { "N·m" } else { e.unit }) ")"
                    }
                    None => { "–" }
                }
            }
            td { (ps(raw.rft, adj.and_then(|a| a.rft), rft_none)) }
            td { (ps(raw.permutation, adj.and_then(|a| a.permutation), perm_none)) }
        }
        "\n"
    }
}

fn fmt(v: f64, d: usize) -> String {
    if v.is_finite() {
        format!("{v:.d$}")
    } else {
        "–".into()
    }
}

fn figure_html(f: &Figure) -> Markup {
    html! {
        figure {
            (PreEscaped(&f.svg))
            figcaption { (f.caption) " " span class="file" { "(figures/" (f.file) ")" } }
        }
        "\n"
    }
}

fn find<'a>(figs: &'a [Figure], file: &str) -> Option<&'a Figure> {
    figs.iter().find(|f| f.file == file)
}

fn html(r: &StudyResult, figs: &[Figure], final_dir: &Path) -> String {
    let body = html! {
        (intro_html(r, final_dir))
        @if let Some(v) = r.variable("shoulder_force_fe_abs_N") {
            (headline_html(r, v))
        }
        @if r.no_test.is_none() && !r.spm.is_empty() {
            (verdict_table(r))
        }
        (contents_html())
        (view_section(r))
        (subjects_html(r))
        h2 id="fig5" {
            "Shoulder angles and forces per subject (Figures 5 and 6 of the original study)"
        }
        "\n"
        (figures_html(figs, &["fig5_shoulder_angles.svg", "fig6_shoulder_forces.svg"]))
        h2 id="groups" { "Group curves" }
        "\n"
        (figures_html(
            figs,
            &["group_shoulder_angles.svg", "group_shoulder_forces.svg", "group_shoulder_moments.svg"],
        ))
        h2 id="spm" { "Statistical parametric mapping" }
        "\n"
        @if let Some(why) = &r.no_test {
            p class="note" {
                b { "No statistical test." } " " (why)
                ". The figures above show the curves and mean ± SD only."
            }
            "\n"
        } @else {
            (spm_section(r, figs))
        }
        (uncertainty_section(r, figs))
        (peaks_html(r))
        h2 id="simulation" { "The simulation of the original study (Figures 3 and 4)" }
        "\n"
        p {
            "The model the study's finding rests on: the same movement at increasing internal \
             rotation of the humerus turns the shoulder force in the humeral frame from the \
             ab/adduction axis toward the flexion/extension axis ("
            code { "armdyn simulate" } " defaults)."
        }
        "\n"
        (figures_html(figs, &["figure3_simulation.svg", "figure4_force_direction.svg"]))
        (warnings_html(&r.warnings))
        (files_html(r))
    };
    crate::page::document(
        &r.title,
        "",
        crate::page::Three::Inline,
        "loading",
        body,
        html! {
            "Written by armdyn. The 3-D view uses three.js r170 (MIT licence, \
             Copyright © 2010-2024 three.js authors), embedded in this page."
        },
    )
}

/// The report's title and what the study is: its file, subjects, trials and repetitions, and
/// the conventions of its loads and angles.
fn intro_html(r: &StudyResult, final_dir: &Path) -> Markup {
    let trials: usize = r.subjects.iter().map(|s| s.trials.len()).sum();
    let groups: Vec<String> = r
        .groups
        .iter()
        .map(|g| format!("{} {}", g.subjects.len(), g.name))
        .collect();
    // The study file as the reader finds it: relative to this report's folder when inside it.
    let study_file = r
        .study_file
        .strip_prefix(final_dir)
        .unwrap_or(&r.study_file)
        .display()
        .to_string();
    let plural = |n: usize| if n == 1 { "" } else { "s" };
    html! {
        h1 { (r.title) }
        "\n"
        p {
            "Study file " code { (study_file) } ": " (r.subjects.len()) " subject"
            (plural(r.subjects.len())) " (" (groups.join(", ")) "), " (trials) " trial"
            (plural(trials)) ", " (r.repetition_count())
            " repetitions, each time-normalised to 0–100 % (" (NODES) " nodes). Net joint loads \
             are the loads exerted by the distal chain on the proximal segment, in the distal \
             segment's anatomical axes (fe = flexion/extension, aa = ab/adduction, rot = axial \
             rotation). Angles are positive for flexion, adduction and internal rotation (ISB, \
             right arm and mirrored left arm)."
        }
        "\n"
    }
}

/// The key finding box: the groups' peak shoulder |F_fe| (variable `v`), then the verdict of
/// both tests on the primary outcome (or F_fe), the more conservative first, and how robust
/// it is to the inputs.
fn headline_html(r: &StudyResult, v: usize) -> Markup {
    let peaks: Vec<String> = r
        .groups
        .iter()
        .map(|g| {
            if g.subjects.len() == 1 {
                format!("{} {} N (one subject)", g.name, fmt(g.peak_abs_mean[v], 2))
            } else {
                format!(
                    "{} {} ± {} N",
                    g.name,
                    fmt(g.peak_abs_mean[v], 2),
                    fmt(g.peak_abs_sd[v], 2)
                )
            }
        })
        .collect();
    // The headline speaks of the primary outcome when the study names one.
    let lead_fe = r.curves.forces()[0];
    let lead_var = r.primary.as_deref().unwrap_or(lead_fe);
    html! {
        p class="note" id="headline" {
            b { "Shoulder |F_fe|" }
            " (force along the humeral flexion/extension axis), peak per repetition, mean ± SD \
             over subjects: " (peaks.join(", ")) ". "
            @match (&r.no_test, r.spm_of(lead_var)) {
                (Some(why), _) => { "No statistical test: " (why) "." }
                (None, Some(s)) => { (spm_verdict(r, s, lead_var, lead_var == lead_fe)) }
                (None, None) => {}
            }
            @if let Some(s) = robustness_sentence(r, lead_var) {
                " " (s)
            }
        }
        "\n"
    }
}

/// The headline's verdict of the tests on `lead_var`, `s` (`fe`: the shoulder F_fe, else the
/// primary outcome): its opening sentence in bold, and how far the permutation test can go with so
/// few subjects. Each test's threshold and clusters are in the SPM section.
fn spm_verdict(
    r: &StudyResult,
    s: &armdyn_study::study::SpmResult,
    lead_var: &str,
    fe: bool,
) -> Markup {
    let h = s
        .headline
        .clone()
        .unwrap_or_else(|| armdyn_study::headline::headline(s));
    let floor = s
        .permutation
        .as_ref()
        .filter(|p| p.min_p >= 0.5 * p.alpha)
        .map(|p| {
            format!(
                " With {} relabelings the permutation test cannot give a p below {:.4}.",
                p.n_permutations, p.min_p
            )
        });
    let sense = r.variable(lead_var).and_then(|v| r.variables[v].positive());
    let of = match (fe, r.curves, sense) {
        (true, armdyn_study::variables::Curves::Signed, Some(p)) => {
            format!(" of the signed F_fe (+ {p})")
        }
        (true, ..) => String::new(),
        (false, ..) => format!(" of the primary outcome, {},", s.label),
    };
    html! {
        "SPM{t}" (of) " (" (s.group_a) " − " (s.group_b) "), α = " (r.alpha) ": "
        b { (h.summary.trim_end_matches('.')) }
        " (" a href="#spm" { "both tests" } ")." (floor.unwrap_or_default())
    }
}

/// The report's contents.
fn contents_html() -> Markup {
    const CONTENTS: [(&str, &str); 10] = [
        ("view3d", "3-D view"),
        ("subjects", "subjects"),
        ("fig5", "Figures 5–6"),
        ("groups", "group curves"),
        ("spm", "SPM"),
        ("robustness", "robustness"),
        ("peaks", "peaks"),
        ("simulation", "simulation (Figures 3–4)"),
        ("warnings", "warnings"),
        ("files", "files"),
    ];
    html! {
        nav {
            "Contents: "
            @for (i, (id, text)) in CONTENTS.iter().enumerate() {
                @if i > 0 { " · " }
                a href=(format!("#{id}")) { (text) }
            }
        }
        "\n"
    }
}

/// The 3-D view of one trial per group, with the groups' colours as its legend.
fn view_section(r: &StudyResult) -> Markup {
    let legend = html! {
        @for (g, gr) in r.groups.iter().enumerate() {
            @let c = group_colour(g);
            span class="swatch" aria-hidden="true"
                style=(format!("background:rgb({},{},{})", c.0, c.1, c.2)) {}
            (gr.name)
        }
    };
    html! {
        h2 id="view3d" { "3-D view: segments and the shoulder force" }
        "\n"
        p {
            "One trial per group (the first trial of each group's first subject), lab frame, side \
             by side. Grey: thorax and shoulder girdle; coloured: upper arm, forearm, hand. At the \
             shoulder: the humeral X axis (anterior, red) and Z axis (lateral = flexion/extension \
             axis, dark blue); the shoulder net force (black) and its component along Z, F_fe \
             (magenta), 30 mm per N. Play runs the trial in real time; the slider picks a frame."
        }
        "\n"
        (crate::page::view_html(legend, &r.view, 0.0, &view_json(&r.view, None)))
    }
}

/// One row per subject: group, arm, anthropometry, trials, repetitions, peaks.
fn subjects_html(r: &StudyResult) -> Markup {
    let vi = |n: &str| r.variable(n);
    html! {
        h2 id="subjects" { "Subjects" }
        "\n"
        table {
            tr {
                th class="l" { "subject" }
                th class="l" { "group" }
                @for c in [
                    "arm", "mass (kg)", "height (m)", "trials", "repetitions", "peak |F_fe| (N)",
                    "peak |F_aa| (N)", "peak |F_rot| (N)", "mean rot angle (deg)",
                ] {
                    th { (c) }
                }
            }
            "\n"
            @for s in &r.subjects {
                @let peak = |n: &str| vi(n).map_or("–".into(), |v| fmt(s.peak_abs[v], 2));
                @let rot = vi("shoulder_angle_rot_deg").map_or(f64::NAN, |v| {
                    let c: Vec<f64> = s.mean[v].iter().copied().filter(|x| x.is_finite()).collect();
                    c.iter().sum::<f64>() / c.len().max(1) as f64
                });
                tr {
                    td class="l" { (s.id) }
                    td class="l" { (r.groups[s.group].name) }
                    td { (s.side.to_string()) }
                    td { (fmt(s.mass_kg, 1)) }
                    td { (fmt(s.height_m, 2)) }
                    td { (s.trials.len()) }
                    td { (s.repetitions.len()) }
                    td { (peak("shoulder_force_fe_abs_N")) }
                    td { (peak("shoulder_force_aa_abs_N")) }
                    td { (peak("shoulder_force_rot_abs_N")) }
                    td { (fmt(rot, 1)) }
                }
                "\n"
            }
        }
        "\n"
    }
}

/// The figures named `files`, in that order, of those drawn.
fn figures_html(figs: &[Figure], files: &[&str]) -> Markup {
    html! {
        @for f in files.iter().filter_map(|f| find(figs, f)) {
            (figure_html(f))
        }
    }
}

/// The peaks table: per variable, each group's mean ± SD of the subjects' peaks.
fn peaks_html(r: &StudyResult) -> Markup {
    let shown = ANGLES
        .iter()
        .chain(&ABS_FORCES)
        .chain(&ABS_MOMENTS)
        .chain(&[
            "elbow_force_fe_abs_N",
            "elbow_moment_fe_abs_Nm",
            "wrist_force_fe_abs_N",
        ]);
    html! {
        h2 id="peaks" { "Peaks" }
        "\n"
        p {
            "Per repetition the largest magnitude of each variable; averaged per subject, then \
             mean ± SD over the subjects of each group (all variables in "
            code { "peak_summary.csv" } ", every repetition in " code { "peaks.csv" } ")."
        }
        "\n"
        table {
            tr {
                th class="l" { "variable" }
                @for g in &r.groups {
                    th { (g.name) }
                }
            }
            "\n"
            @for v in shown.filter_map(|n| r.variable(n)) {
                tr {
                    td class="l" {
                        (r.variables[v].label().replace(" angle (deg)", " |angle| (deg)"))
                    }
                    @for g in &r.groups {
                        // One subject: no SD between subjects.
                        @if g.subjects.len() == 1 {
                            td { (fmt(g.peak_abs_mean[v], 2)) }
                        } @else {
                            td { (fmt(g.peak_abs_mean[v], 2)) " ± " (fmt(g.peak_abs_sd[v], 2)) }
                        }
                    }
                }
                "\n"
            }
        }
        "\n"
    }
}

/// The study's warnings (at most 200 listed), linked from the contents.
fn warnings_html(warnings: &[String]) -> Markup {
    html! {
        h2 id="warnings" { "Warnings (" (warnings.len()) ")" }
        "\n"
        @if warnings.is_empty() {
            p { "None." }
            "\n"
        } @else {
            ul {
                "\n"
                @for w in warnings.iter().take(200) {
                    li { (w) }
                    "\n"
                }
                @if warnings.len() > 200 {
                    li { "… and " (warnings.len() - 200) " more" }
                    "\n"
                }
            }
            "\n"
        }
    }
}

/// The files the study wrote, relative to its output folder.
fn files_html(r: &StudyResult) -> Markup {
    html! {
        h2 id="files" { "Files" }
        "\n"
        ul {
            "\n"
            @for f in &r.files {
                li { code { (f.strip_prefix(&r.out_dir).unwrap_or(f).display().to_string()) } }
                "\n"
            }
            li { code { "report.html" } " (this page)" }
            "\n"
        }
        "\n"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_is_rfc_4648() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
        assert_eq!(base64(&[0xff, 0xfe, 0x00, 0x3e]), "//4APg==");
    }
}

//! The study's figures and its self-contained HTML report.
//!
//! The report is one file that needs no network when viewed: the SVG figures are inline,
//! and the 3-D view's three.js (MIT licence, header kept) is inlined as a `data:` module in an
//! import map. All text from study files (titles, group and subject names, paths, warnings) is
//! HTML-escaped. The page reports its own state for automated checks: `data-ready="3d"` on
//! `<body>` after the WebGL view has drawn a frame with visible content, `data-ready="no-webgl"`
//! (and a visible message) when WebGL is unavailable, and any script error in `#js-errors`
//! (and `data-js-error` on `<html>`).

use crate::StudyError;
use crate::headline::Test;
use crate::plot::{
    Align, Band, LegendEntry, Line, Note, PERMUTATION, Panel, Span, THRESHOLD, group_colour, render,
};
use crate::study::{NODES, StudyResult, ViewTrial, write_file, write_tables};
use std::fmt::Write as _;
use std::path::Path;

/// three.js r170 `build/three.module.min.js` (MIT licence; see `assets/three.LICENSE`).
pub const THREE_JS: &str = include_str!("../assets/three.module.min.js");

/// HTML-escapes text for element content and quoted attribute values.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

/// Standard base64 (RFC 4648, with padding).
pub fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut o = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for (i, shift) in [18, 12, 6, 0].into_iter().enumerate() {
            if i <= c.len() {
                o.push(T[((n >> shift) & 63) as usize] as char);
            } else {
                o.push('=');
            }
        }
    }
    o
}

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
                        crate::headline::pct_range(c.start, c.end),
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
    u: &crate::uncertainty::StudyDraws,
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
fn uncertainty_section(h: &mut String, r: &StudyResult, figs: &[Figure]) {
    let Some(u) = &r.uncertainty else {
        return;
    };
    let _ = writeln!(
        h,
        "<h2 id=\"robustness\">Robustness to the inputs (Monte Carlo)</h2>\n<p>{}. Each draw \
         re-analyses every trial with that draw's inputs (one BSP table and one cutoff for the \
         whole cohort, each subject's joint centres displaced once for all its trials, marker \
         noise per trial), cuts the repetitions where the nominal analysis found them, and \
         repeats both tests of each {} shoulder load. {} A cluster <i>survives</i> a draw when the same test \
         finds a significant cluster of the same sign overlapping it. Every draw's clusters are in \
         <code>uncertainty_draws.csv</code>, the counts in <code>uncertainty.json</code>, the bands in \
         <code>group_curves_mc.csv</code>. The angles' comparison is not redrawn.</p>",
        esc(&crate::headline::upper_first(&u.method())),
        match u.curves {
            crate::variables::Curves::Signed => "signed",
            crate::variables::Curves::Magnitude => "absolute",
        },
        if u.source_draws > 0 {
            format!(
                "Then {} draws of each source alone (the BSP alone: every table once).",
                u.source_draws
            )
        } else {
            "Then the BSP alone: every table once.".into()
        }
    );
    if let Some(why) = &r.no_test {
        let _ = writeln!(
            h,
            "<p>No group test ({}): the draws give the bands of the group means only.</p>",
            esc(why)
        );
    } else {
        survival_table(h, u);
    }
    for f in ["mc_shoulder_forces.svg", "mc_shoulder_moments.svg"] {
        if let Some(f) = find(figs, f) {
            *h += &figure_html(f);
        }
    }
}

/// One line of a test's robustness for the condensed table: per nominal significant
/// cluster `13–86 %: 10 of 10 draws, 3 of 3 tables alone`, or for a test that found none, in
/// how many draws it finds one.
fn survival_cell(v: &crate::uncertainty::VariableDraws, test: Test) -> String {
    let own: Vec<String> = v
        .clusters
        .iter()
        .filter(|s| s.test == test)
        .map(|s| {
            let mut t = format!(
                "{}: {}",
                crate::headline::pct_range(s.cluster.start, s.cluster.end),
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
fn survival_table(h: &mut String, u: &crate::uncertainty::StudyDraws) {
    *h += "<table><tr><th class=\"l\">variable</th><th class=\"l\">RFT: nominal clusters, draws significant</th>\
           <th class=\"l\">permutation: nominal clusters, draws significant</th></tr>\n";
    for v in &u.variables {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td></tr>",
            esc(&v.label),
            esc(&survival_cell(v, Test::Rft)),
            esc(&survival_cell(v, Test::Permutation))
        );
    }
    *h += "</table>\n";
}

/// The headline's robustness sentence for a variable: what the draws of the test the
/// headline leads with say, then the other test's.
fn robustness_sentence(r: &StudyResult, variable: &str) -> Option<String> {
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
    Some(format!(
        "<b>Robustness</b> over {} Monte Carlo draws of the inputs (<a href=\"#robustness\">details</a>): \
         {} {}; {} {}.",
        u.draws,
        name(lead),
        esc(&survival_cell(v, lead)),
        name(other),
        esc(&survival_cell(v, other))
    ))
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
    let tested: Vec<&crate::study::SpmResult> = names.iter().filter_map(|n| r.spm_of(n)).collect();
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
                            crate::headline::pct_range(c.start, c.end),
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

/// An output-folder error as a [`StudyError::Io`].
pub(crate) fn output_error(e: armdyn::output::OutputError) -> StudyError {
    let (path, source) = e.into_io();
    StudyError::Io { path, source }
}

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

/// Writes the tables, figures and report of a study into `r.out_dir`: all of them into a fresh
/// temporary folder inside it first ([`armdyn::output::StagingDir`]), moved into place once
/// all are complete, so that a full disk or a kill leaves the previous complete result.
pub(crate) fn write_all(r: &mut StudyResult) -> Result<(), StudyError> {
    let final_dir = r.out_dir.clone();
    let stage = armdyn::output::StagingDir::new(&final_dir).map_err(output_error)?;
    r.out_dir = stage.path().to_path_buf();
    let written = write_staged(r, &final_dir);
    r.out_dir = final_dir;
    written?;
    r.files = r.files.iter().map(|f| stage.final_path(f)).collect();
    r.report = stage.final_path(&r.report);
    stage.commit().map_err(output_error)?;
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
        crate::variables::Curves::Signed => ("Shoulder net force", "Shoulder net moment"),
        crate::variables::Curves::Magnitude => (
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
fn spm_section(h: &mut String, r: &StudyResult, figs: &[Figure]) {
    let (ga, gb) = (&r.groups[0], &r.groups[1]);
    let perm = r.spm.iter().find_map(|s| s.permutation.as_ref());
    let _ = writeln!(
        h,
        "<p>Two-sample SPM{{t}} (equal variances) over the subjects' mean curves, t = {} − {}, \
     α = {} two-tailed. The critical threshold t* and the cluster p-values come from random \
     field theory (1-D t field, smoothness estimated from the residuals). A non-parametric \
     permutation SPM{{t}} (maximum |t| distribution; clusters scored by their {}) is the \
     cross-check.</p>",
        esc(&gb.name),
        esc(&ga.name),
        r.alpha,
        match r.cluster_metric {
            armdyn_stats::ClusterMetric::Integral => "integral of |t| − t*, as spm1d's default",
            armdyn_stats::ClusterMetric::Extent => "extent",
            armdyn_stats::ClusterMetric::Height => "height (peak |t|)",
        }
    );
    if let Some(p) = perm {
        let _ = writeln!(
            h,
            "<p class=\"note\">Permutation test: {} and {} subjects give C({}, {}) = {} relabelings; \
         {} {} evaluated{}. The smallest p-value a permutation test can give here is <b>{:.4}</b>{}.</p>",
            ga.subjects.len(),
            gb.subjects.len(),
            ga.subjects.len() + gb.subjects.len(),
            gb.subjects.len(),
            p.n_relabelings,
            p.n_permutations,
            if p.exact {
                "(all of them, two-tailed: one per complementary pair when the groups are equal in size)"
            } else {
                "random relabelings"
            },
            if p.exact { "" } else { " (seeded)" },
            p.min_p,
            if p.min_p > r.alpha {
                " — larger than α: nothing can be significant by permutation"
            } else {
                ": with so few subjects it cannot confirm an effect more strongly than that, \
             whatever the data"
            }
        );
    }
    // Both tests per variable in words; a disagreement is marked.
    *h += "<p>What the two tests say, per variable (a cluster is significant when its p &lt; α; \
       where the tests disagree, the more conservative leads):</p>\n<ul class=\"verdicts\">\n";
    for s in &r.spm {
        if let Some(v) = &s.headline {
            let _ = writeln!(
                h,
                "<li{}><b>{}</b>: {}</li>",
                if s.verdict == Some(crate::verdict::Verdict::TestsDisagree)
                    || (s.verdict.is_none() && v.agreement.disagree())
                {
                    " class=\"disagree\""
                } else {
                    ""
                },
                esc(&s.label),
                esc(&v.text)
            );
        }
    }
    *h += "</ul>\n";
    *h += "<table><tr><th class=\"l\">variable</th><th>FWHM (%)</th><th>RFT t*</th><th class=\"l\">RFT clusters (p)</th>\
      <th>permutation t*</th><th class=\"l\">permutation clusters (p)</th><th>max |t|</th>\
      <th>permutation p of max |t|</th><th>largest difference of means (95 % CI)</th><th>Hedges' g</th></tr>\n";
    for s in &r.spm {
        let Some(rft) = &s.rft else {
            let _ = writeln!(
                h,
                "<tr><td class=\"l\">{}</td><td colspan=\"9\" class=\"l\">not computed: {}</td></tr>",
                esc(&s.label),
                esc(s.error.as_deref().unwrap_or(""))
            );
            continue;
        };
        let cl = |c: &[armdyn_stats::Cluster], alpha: f64| -> String {
            if c.is_empty() {
                return "none".into();
            }
            c.iter()
                .map(|c| {
                    format!(
                        "<span class=\"{}\">{} (t {}, p {})</span>",
                        if c.p < alpha { "sig" } else { "" },
                        crate::headline::pct_range(c.start, c.end),
                        if c.sign > 0 { "&gt; t*" } else { "&lt; −t*" },
                        esc(&fmt_p(c.p))
                    )
                })
                .collect::<Vec<_>>()
                .join("<br>")
        };
        // The effect's size next to its significance: where |mean A − mean B| is largest.
        let (diff, g) = s.effect.as_ref().map_or(("–".into(), "–".into()), |e| {
            (
                format!(
                    "{} {} at {:.0} % ({} to {})",
                    crate::verdict::sig3(e.difference),
                    if e.unit == "Nm" { "N·m" } else { e.unit },
                    e.at_pct,
                    crate::verdict::sig3(e.ci95[0]),
                    crate::verdict::sig3(e.ci95[1])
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
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td><td>{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&s.label),
            fmt(rft.fwhm, 1),
            fmt(rft.t_critical, 3),
            cl(&rft.clusters, rft.alpha),
            s.permutation
                .as_ref()
                .map_or("–".into(), |p| fmt(p.t_critical, 3)),
            s.permutation
                .as_ref()
                .map_or("–".into(), |p| cl(&p.clusters, p.alpha)),
            fmt(maxt, 2),
            s.permutation
                .as_ref()
                .map_or("–".into(), |p| fmt(p.p_max, 4)),
            esc(&diff),
            g
        );
    }
    *h += "</table>\n";
    for f in [
        "spm_shoulder_forces.svg",
        "spm_shoulder_angles.svg",
        "spm_shoulder_moments.svg",
    ] {
        if let Some(f) = find(figs, f) {
            *h += &figure_html(f);
        }
    }
}

/// The verdicts, one row per variable: role, verdict, the effect with its CI, both tests' p
/// (Holm-corrected for secondary variables), and how many tests were run.
fn verdict_table(h: &mut String, r: &StudyResult) {
    let n = r.spm.len();
    let mm = &r.min_meaningful;
    let _ = writeln!(
        h,
        "<p id=\"verdicts\">Verdicts (<code>spm.json</code>: <code>verdict</code>, <code>effect</code>): \
         <i>difference</i> when both tests are significant and the largest difference of the group \
         means exceeds the minimal meaningful difference ({} deg for angles, {} N for forces, {} N·m \
         for moments); <i>below the meaningful difference</i> when a test is significant but the \
         difference is no larger; <i>tests disagree</i> when only one test is significant; \
         <i>no difference</i> when neither is. The 95 % CI is t-based (pooled SD) at the node of the \
         largest difference; it does not allow for that node having been chosen. {}</p>",
        mm.angle_deg,
        mm.force_n,
        mm.moment_nm,
        match &r.primary {
            Some(p) => format!(
                "Primary outcome: <b>{}</b>, tested at α = {}; the other {} variables are \
                 secondary, each test's p Holm-corrected over them.",
                esc(&r
                    .spm
                    .iter()
                    .find(|s| &s.variable == p)
                    .map_or(p.clone(), |s| s.label.clone())),
                r.alpha,
                n.saturating_sub(1)
            ),
            None => format!(
                "<b>No primary outcome is named</b> (<code>primary</code> in the study file): {n} \
                 variables are each tested twice at α = {} without correction, so about {:.1} \
                 significant results are expected by chance alone if nothing differs.",
                r.alpha,
                2.0 * n as f64 * r.alpha
            ),
        }
    );
    *h += "<table><tr><th class=\"l\">variable</th><th class=\"l\">role</th><th class=\"l\">verdict</th>\
           <th class=\"l\">largest difference of means (95 % CI; Hedges' g)</th><th>meaningful</th>\
           <th>RFT p</th><th>permutation p</th></tr>\n";
    for s in &r.spm {
        let verdict = s.verdict.map_or("not computed", |v| v.name());
        let style = match s.verdict {
            Some(crate::verdict::Verdict::Difference) => " style=\"background:#e8f5e9\"",
            Some(crate::verdict::Verdict::TestsDisagree) => " style=\"background:#fff4e5\"",
            Some(crate::verdict::Verdict::BelowMeaningful) => " style=\"background:#f3f3f3\"",
            _ => "",
        };
        let role = match s.role {
            crate::verdict::Role::Primary => "primary",
            crate::verdict::Role::Secondary => "secondary (Holm)",
            crate::verdict::Role::Uncorrected => "uncorrected",
        };
        let ps = |p: Option<f64>, adj: Option<f64>| match (p, adj) {
            (Some(p), Some(a)) => format!(
                "{} (raw {})",
                esc(fmt_p(a).trim_start_matches("= ")),
                esc(fmt_p(p).trim_start_matches("= "))
            ),
            (Some(p), None) => esc(fmt_p(p).trim_start_matches("= ")),
            _ => "–".into(),
        };
        let none = (
            s.rft.as_ref().is_some_and(|t| t.clusters.is_empty()),
            s.permutation
                .as_ref()
                .is_some_and(|t| t.clusters.is_empty()),
        );
        let ps = |p: Option<f64>, adj: Option<f64>, none: bool| {
            if none {
                "no cluster".to_string()
            } else {
                ps(p, adj)
            }
        };
        let raw = s.p.unwrap_or(crate::verdict::TestP {
            rft: None,
            permutation: None,
        });
        let adj = s.p_holm;
        let _ = writeln!(
            h,
            "<tr{style}><td class=\"l\">{}</td><td class=\"l\">{role}</td><td class=\"l\"><b>{verdict}</b></td>\
             <td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&s.label),
            s.effect.as_ref().map_or("–".into(), |e| esc(&e.text())),
            s.effect.as_ref().map_or("–".into(), |e| format!(
                "{} (&gt; {} {})",
                if e.meaningful { "yes" } else { "no" },
                e.min_meaningful,
                if e.unit == "Nm" { "N·m" } else { e.unit }
            )),
            ps(raw.rft, adj.and_then(|a| a.rft), none.0),
            ps(raw.permutation, adj.and_then(|a| a.permutation), none.1),
        );
    }
    *h += "</table>\n";
}

/// A p-value for display: `= 0.0123` or `< 0.0001`.
pub(crate) fn fmt_p(p: f64) -> String {
    if !p.is_finite() {
        "–".into()
    } else if p < 1e-4 {
        "< 0.0001".into()
    } else {
        format!("= {p:.4}")
    }
}

fn fmt(v: f64, d: usize) -> String {
    if v.is_finite() {
        format!("{v:.d$}")
    } else {
        "–".into()
    }
}

fn figure_html(f: &Figure) -> String {
    format!(
        "<figure>{}<figcaption>{} <span class=\"file\">(figures/{})</span></figcaption></figure>\n",
        f.svg,
        esc(&f.caption),
        esc(f.file)
    )
}

fn find<'a>(figs: &'a [Figure], file: &str) -> Option<&'a Figure> {
    figs.iter().find(|f| f.file == file)
}

pub(crate) fn view_json(view: &[ViewTrial]) -> String {
    fn flat(o: &mut String, name: &str, v: &[[f64; 3]]) {
        let _ = write!(o, "\"{name}\":[");
        for (i, p) in v.iter().flatten().enumerate() {
            if i > 0 {
                o.push(',');
            }
            if p.is_finite() {
                let _ = write!(o, "{}", (p * 1e4).round() / 1e4);
            } else {
                o.push_str("null");
            }
        }
        o.push_str("],");
    }
    let mut o = String::from("{\"subjects\":[");
    for (i, v) in view.iter().enumerate() {
        if i > 0 {
            o.push(',');
        }
        let _ = write!(
            o,
            "{{\"label\":{},\"group\":{},\"rate_hz\":{},\"frames\":{},",
            serde_json::to_string(&v.label).unwrap_or_else(|_| "\"\"".into()),
            v.group,
            v.rate_hz,
            v.ij.len()
        );
        flat(&mut o, "ij", &v.ij);
        flat(&mut o, "thorax_low", &v.thorax_low);
        flat(&mut o, "gh", &v.gh);
        flat(&mut o, "ejc", &v.ejc);
        flat(&mut o, "wjc", &v.wjc);
        flat(&mut o, "hand_end", &v.hand_end);
        flat(&mut o, "ua_x", &v.ua_x);
        flat(&mut o, "ua_z", &v.ua_z);
        flat(&mut o, "force", &v.force);
        let fe: Vec<[f64; 3]> = v.force_fe.iter().map(|f| [*f, 0.0, 0.0]).collect();
        flat(&mut o, "fe3", &fe);
        o.pop();
        o.push('}');
    }
    o.push_str("]}");
    // Inside <script type="application/json">: no "</" may appear.
    o.replace("</", "<\\/")
}

pub(crate) const CSS: &str = r#"
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0 auto;max-width:1600px;padding:0 24px 48px;color:#222;line-height:1.45}
h1{font-size:1.7em;margin:24px 0 4px} h2{margin-top:36px;border-bottom:1px solid #ddd;padding-bottom:4px}
figure{margin:16px 0} figure svg{width:100%;max-width:1100px;height:auto;display:block} figcaption{color:#444;font-size:.92em;margin-top:4px}
.file{color:#888} ul.verdicts li{margin:4px 0} ul.verdicts li.disagree{background:#fff4e5;border-left:4px solid #d55e00;padding:2px 8px} table{border-collapse:collapse;margin:8px 0;font-size:.92em} th,td{border:1px solid #ccc;padding:3px 8px;text-align:right} th{background:#f3f3f3}
td.l,th.l{text-align:left} .sig{background:#fde2d2;font-weight:600} .note{background:#f6f8fa;border-left:4px solid #0072b2;padding:8px 12px}
#js-errors{background:#fee;border:2px solid #c00;color:#900;padding:8px;white-space:pre-wrap;font-family:monospace}
#view-status{font-weight:600;margin:6px 0} #view-status.fail{color:#b00;background:#fee;padding:8px;border:2px solid #c00}
#arm3d{width:100%;max-width:1100px;aspect-ratio:1100/600;border:1px solid #ccc;display:block;background:#f7f7f7}
.controls{margin:6px 0} .controls input[type=range]{width:520px;vertical-align:middle} #readout{font-family:monospace;white-space:pre}
.swatch{display:inline-block;width:12px;height:12px;margin:0 4px 0 12px;vertical-align:middle}
"#;

pub(crate) const ERROR_CATCHER: &str = r#"
window.__armdynErrors = [];
window.__armdynReport = function (msg) {
  window.__armdynErrors.push(msg);
  document.documentElement.setAttribute('data-js-error', 'yes');
  var el = document.getElementById('js-errors');
  if (el) { el.hidden = false; el.textContent = window.__armdynErrors.join('\n'); }
};
window.addEventListener('error', function (e) {
  var where = e.filename ? ' at ' + String(e.filename).slice(0, 80) + ':' + e.lineno : '';
  window.__armdynReport('JavaScript error: ' + (e.message || 'resource failed to load') + where);
}, true);
window.addEventListener('unhandledrejection', function (e) {
  window.__armdynReport('Unhandled promise rejection: ' + (e.reason && e.reason.message ? e.reason.message : e.reason));
});
document.addEventListener('DOMContentLoaded', function () {
  if (window.__armdynErrors.length) { window.__armdynReport('(errors before the page loaded)'); }
});
"#;

pub(crate) const VIEW_JS: &str = r#"
import * as THREE from "three";
const status = document.getElementById('view-status');
const canvas = document.getElementById('arm3d');
function fail(msg) {
  status.textContent = msg;
  status.className = 'fail';
  document.body.dataset.ready = 'no-webgl';
}
function main() {
  const data = JSON.parse(document.getElementById('pose-data').textContent);
  if (!data.subjects.length) { fail('No trial to show in the 3-D view.'); return; }
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    fail('The 3-D view needs WebGL, which this browser does not provide (' + e.message + ').');
    return;
  }
  const W = 1100, H = 600;
  renderer.setPixelRatio(1);
  renderer.setSize(W, H, false);
  THREE.Object3D.DEFAULT_UP.set(0, 0, 1);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf7f7f7);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x888888, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(2, -3, 4);
  scene.add(sun);
  const groupColours = [0x0072b2, 0xd55e00];
  const N = data.subjects.length;
  const spacing = 1.0;
  const parts = data.subjects.map((s, i) => {
    // Centre each subject on its shoulder at the first frame, side by side along lab Y.
    const o = new THREE.Vector3(-(s.gh[0] ?? 0), -(s.gh[1] ?? 0) + (i - (N - 1) / 2) * spacing, 0);
    const colour = groupColours[s.group] ?? 0x444444;
    const mk = (r, c, opacity = 1) => {
      const m = new THREE.Mesh(new THREE.CylinderGeometry(r, r, 1, 20),
        new THREE.MeshStandardMaterial({ color: c, roughness: 0.6, transparent: opacity < 1, opacity }));
      scene.add(m); return m;
    };
    const ball = (r, c) => {
      const m = new THREE.Mesh(new THREE.SphereGeometry(r, 20, 14),
        new THREE.MeshStandardMaterial({ color: c, roughness: 0.5 }));
      scene.add(m); return m;
    };
    const arrow = (c) => {
      const a = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 0.1, c, 0.035, 0.022);
      // Drawn over the body so that no arrow hides inside the thorax.
      for (const part of [a.line, a.cone]) { part.material.depthTest = false; part.renderOrder = 10; }
      scene.add(a); return a;
    };
    return {
      s, o,
      thorax: mk(0.075, 0x9a9a9a, 0.45), girdle: mk(0.015, 0x9a9a9a),
      upper: mk(0.028, colour), fore: mk(0.022, colour), hand: mk(0.016, colour),
      joints: [ball(0.035, 0x555555), ball(0.03, 0x555555), ball(0.024, 0x555555)],
      axX: arrow(0xcc2222), axZ: arrow(0x2244cc), force: arrow(0x111111), fe: arrow(0xcc00cc),
    };
  });
  const grid = new THREE.GridHelper(4, 16, 0xbbbbbb, 0xdddddd);
  grid.rotation.x = Math.PI / 2;
  scene.add(grid);
  const camera = new THREE.PerspectiveCamera(38, W / H, 0.05, 50);
  camera.up.set(0, 0, 1);
  const zc = (data.subjects[0].gh[2] ?? 1.0) - 0.05;
  camera.position.set(1.9, -1.2, zc + 0.95);
  camera.lookAt(0, 0, zc - 0.05);
  const up = new THREE.Vector3(0, 1, 0);
  const v3 = (arr, k) => arr[3 * k] === null || arr[3 * k] === undefined ? null
    : new THREE.Vector3(arr[3 * k], arr[3 * k + 1], arr[3 * k + 2]);
  function segment(m, a, b, o) {
    if (!a || !b) { m.visible = false; return; }
    m.visible = true;
    const d = b.clone().sub(a);
    m.position.copy(a.clone().add(b).multiplyScalar(0.5).add(o));
    m.scale.set(1, Math.max(d.length(), 1e-6), 1);
    m.quaternion.setFromUnitVectors(up, d.normalize());
  }
  function setArrow(a, origin, dir, len) {
    if (!origin || !dir || !(len > 1e-4)) { a.visible = false; return; }
    a.visible = true;
    a.position.copy(origin);
    a.setDirection(dir.clone().normalize());
    a.setLength(len, Math.min(0.04, 0.4 * len), Math.min(0.025, 0.25 * len));
  }
  const slider = document.getElementById('frame');
  const readout = document.getElementById('readout');
  const frames = Math.min(...data.subjects.map(s => s.frames));
  const rate = data.subjects[0].rate_hz;
  slider.max = String(frames - 1);
  const scale = 0.03; // m per N
  function show(k) {
    const lines = ['t = ' + ((data.t0 ?? 0) + k / rate).toFixed(2) + ' s'];
    for (const p of parts) {
      const s = p.s, o = p.o;
      const ij = v3(s.ij, k), low = v3(s.thorax_low, k), gh = v3(s.gh, k), ejc = v3(s.ejc, k),
        wjc = v3(s.wjc, k), end = v3(s.hand_end, k);
      segment(p.thorax, ij, low, o); segment(p.girdle, ij, gh, o);
      segment(p.upper, gh, ejc, o); segment(p.fore, ejc, wjc, o); segment(p.hand, wjc, end, o);
      [gh, ejc, wjc].forEach((q, i) => { p.joints[i].visible = !!q; if (q) p.joints[i].position.copy(q.clone().add(o)); });
      const g = gh ? gh.clone().add(o) : null;
      setArrow(p.axX, g, v3(s.ua_x, k), 0.12);
      const z = v3(s.ua_z, k);
      setArrow(p.axZ, g, z, 0.12);
      const f = v3(s.force, k);
      setArrow(p.force, g, f, f ? f.length() * scale : 0);
      const fe = s.fe3[3 * k];
      setArrow(p.fe, g, z ? z.clone().multiplyScalar(Math.sign(fe) || 1) : null, Math.abs(fe ?? 0) * scale);
      lines.push(s.label + ':  |F| = ' + (f ? f.length().toFixed(1) : '–') + ' N,  F_fe = ' + (fe === null ? '–' : fe.toFixed(1)) + ' N');
    }
    readout.textContent = lines.join('\n');
    slider.value = String(k);
    renderer.render(scene, camera);
  }
  // First frame: the largest |F_fe| of the last subject (the second group) during its first
  // flexion (before the first maximal elevation); then check that it drew something.
  let k0 = 0, best = -1, top = -Infinity;
  const sl = data.subjects[N - 1];
  for (let k = 0; k < frames; k++) {
    const e = sl.ejc[3 * k + 2], fe = sl.fe3[3 * k];
    if (e === null || fe === null) continue;
    if (e < top - 0.05) break;
    top = Math.max(top, e);
    if (Math.abs(fe) > best) { best = Math.abs(fe); k0 = k; }
  }
  show(k0);
  const gl = renderer.getContext();
  const px = new Uint8Array(W * H * 4);
  gl.readPixels(0, 0, W, H, gl.RGBA, gl.UNSIGNED_BYTE, px);
  let drawn = 0;
  for (let i = 0; i < px.length; i += 4) {
    if (Math.abs(px[i] - 247) + Math.abs(px[i + 1] - 247) + Math.abs(px[i + 2] - 247) > 30) drawn++;
  }
  document.body.dataset.drawnPixels = String(drawn);
  document.body.dataset.drawCalls = String(renderer.info.render.calls);
  if (drawn < 2000) { fail('The 3-D view rendered an empty picture (' + drawn + ' pixels drawn).'); return; }
  status.textContent = '3-D view: ' + frames + ' frames at ' + Number(rate.toFixed(2)) + ' Hz (WebGL ' + (renderer.capabilities.isWebGL2 ? '2' : '1') + ').';
  document.body.dataset.ready = '3d';
  let playing = false, t0 = 0, kStart = k0;
  const button = document.getElementById('play');
  button.addEventListener('click', () => {
    playing = !playing; button.textContent = playing ? 'Pause' : 'Play';
    if (playing) { t0 = performance.now(); kStart = Number(slider.value); requestAnimationFrame(tick); }
  });
  slider.addEventListener('input', () => { playing = false; button.textContent = 'Play'; show(Number(slider.value)); });
  function tick(now) {
    if (!playing) return;
    show((kStart + Math.floor((now - t0) / 1000 * rate)) % frames);
    requestAnimationFrame(tick);
  }
}
try { main(); } catch (e) { window.__armdynReport('3-D view: ' + e.message); fail('The 3-D view failed: ' + e.message); }
"#;

fn html(r: &StudyResult, figs: &[Figure], final_dir: &Path) -> String {
    let mut h = String::with_capacity(2_000_000);
    let title = esc(&r.title);
    let _ = writeln!(
        h,
        "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{title}</title>\n<style>{CSS}</style>\n<script>{ERROR_CATCHER}</script>"
    );
    // three.js as a data: module (the licence header travels inside it).
    let _ = writeln!(
        h,
        "<!-- three.js r170 (https://threejs.org), MIT licence, Copyright 2010-2024 Three.js Authors; \
         inlined below as a data: URL module. -->\n<script type=\"importmap\">{{\"imports\":{{\"three\":\"data:text/javascript;base64,{}\"}}}}</script>",
        base64(THREE_JS.as_bytes())
    );
    h += "</head>\n<body data-ready=\"loading\">\n<div id=\"js-errors\" hidden></div>\n";
    let trials: usize = r.subjects.iter().map(|s| s.trials.len()).sum();
    let groups: Vec<String> = r
        .groups
        .iter()
        .map(|g| format!("{} {}", g.subjects.len(), esc(&g.name)))
        .collect();
    // The study file as the reader finds it: relative to this report's folder when inside it.
    let study_file = r
        .study_file
        .strip_prefix(final_dir)
        .unwrap_or(&r.study_file)
        .display()
        .to_string();
    let _ = writeln!(
        h,
        "<h1>{title}</h1>\n<p>Study file <code>{}</code>: {} subject{} ({}), {} trial{}, \
         {} repetitions, each time-normalised to 0–100 % ({NODES} nodes). Net joint loads are the \
         loads exerted by the distal chain on the proximal segment, in the distal segment's \
         anatomical axes (fe = flexion/extension, aa = ab/adduction, rot = axial rotation). \
         Angles are positive for flexion, adduction and internal rotation (ISB, right arm and \
         mirrored left arm).</p>",
        esc(&study_file),
        r.subjects.len(),
        if r.subjects.len() == 1 { "" } else { "s" },
        groups.join(", "),
        trials,
        if trials == 1 { "" } else { "s" },
        r.repetition_count()
    );
    // Key finding box: the peaks, then both tests' verdicts (the more conservative first).
    if let Some(v) = r.variable("shoulder_force_fe_abs_N") {
        let peaks: Vec<String> = r
            .groups
            .iter()
            .map(|g| {
                if g.subjects.len() == 1 {
                    format!(
                        "{} {} N (one subject)",
                        esc(&g.name),
                        fmt(g.peak_abs_mean[v], 2)
                    )
                } else {
                    format!(
                        "{} {} ± {} N",
                        esc(&g.name),
                        fmt(g.peak_abs_mean[v], 2),
                        fmt(g.peak_abs_sd[v], 2)
                    )
                }
            })
            .collect();
        // The headline speaks of the primary outcome when the study names one.
        let lead_fe = r.curves.forces()[0];
        let lead_var = r.primary.as_deref().unwrap_or(lead_fe);
        let verdict = match (&r.no_test, r.spm_of(lead_var)) {
            (Some(why), _) => format!("No statistical test: {}.", esc(why)),
            (None, Some(s)) => {
                let h = s
                    .headline
                    .clone()
                    .unwrap_or_else(|| crate::headline::headline(s));
                // The opening sentence in bold; the detail (thresholds, clusters) after, and
                // how far the permutation test can go with so few subjects.
                let floor = s
                    .permutation
                    .as_ref()
                    .filter(|p| p.min_p >= 0.5 * p.alpha)
                    .map_or(String::new(), |p| {
                        format!(
                            " With {} relabelings the permutation test cannot give a p below \
                             {:.4}.",
                            p.n_permutations, p.min_p
                        )
                    });
                let sense = r.variable(lead_var).and_then(|v| r.variables[v].positive());
                let of = if lead_var == lead_fe {
                    match (r.curves, sense) {
                        (crate::variables::Curves::Signed, Some(p)) => {
                            format!(" of the signed F_fe (+ {p})")
                        }
                        _ => String::new(),
                    }
                } else {
                    format!(" of the primary outcome, {},", esc(&s.label))
                };
                // The verdict only: each test's threshold and clusters are in the SPM section.
                format!(
                    "SPM{{t}}{of} ({} − {}), α = {}: <b>{}</b> (<a href=\"#spm\">both \
                     tests</a>).{floor}",
                    esc(&s.group_a),
                    esc(&s.group_b),
                    r.alpha,
                    esc(h.summary.trim_end_matches('.')),
                )
            }
            (None, None) => String::new(),
        };
        let robust = robustness_sentence(r, lead_var).map_or(String::new(), |s| format!(" {s}"));
        let _ = writeln!(
            h,
            "<p class=\"note\" id=\"headline\"><b>Shoulder |F_fe|</b> (force along the humeral \
             flexion/extension axis), peak per repetition, mean ± SD over subjects: {}. {}{robust}</p>",
            peaks.join(", "),
            verdict
        );
    }
    if r.no_test.is_none() && !r.spm.is_empty() {
        verdict_table(&mut h, r);
    }
    h += "<nav>Contents: <a href=\"#view3d\">3-D view</a> · <a href=\"#subjects\">subjects</a> · <a href=\"#fig5\">Figures 5–6</a> · \
          <a href=\"#groups\">group curves</a> · <a href=\"#spm\">SPM</a> · <a href=\"#robustness\">robustness</a> · <a href=\"#peaks\">peaks</a> · \
          <a href=\"#simulation\">simulation (Figures 3–4)</a> · \
          <a href=\"#files\">files</a></nav>\n";

    // 3-D view.
    h += "<h2 id=\"view3d\">3-D view: segments and the shoulder force</h2>\n\
          <p>One trial per group (the first trial of each group's first subject), lab frame, side by side. \
          Grey: thorax and shoulder girdle; coloured: upper arm, forearm, hand. At the shoulder: the humeral \
          X axis (anterior, red) and Z axis (lateral = flexion/extension axis, dark blue); the shoulder net \
          force (black) and its component along Z, F_fe (magenta), 30 mm per N. Play runs the trial in real time; the slider picks a frame.</p>\n\
          <div id=\"view-status\">Loading the 3-D view… (it needs JavaScript and WebGL)</div>\n\
          <canvas id=\"arm3d\" width=\"1100\" height=\"600\"></canvas>\n<div class=\"controls\">\
          <button id=\"play\" type=\"button\">Play</button> <input id=\"frame\" type=\"range\" min=\"0\" max=\"0\" value=\"0\"> ";
    for (g, gr) in r.groups.iter().enumerate() {
        let c = group_colour(g);
        let _ = write!(
            h,
            "<span class=\"swatch\" style=\"background:rgb({},{},{})\"></span>{}",
            c.0,
            c.1,
            c.2,
            esc(&gr.name)
        );
    }
    h += "</div>\n<div id=\"readout\"></div>\n";
    let _ = writeln!(
        h,
        "<script type=\"application/json\" id=\"pose-data\">{}</script>\n<script type=\"module\">{VIEW_JS}</script>",
        view_json(&r.view)
    );

    // Subjects.
    h += "<h2 id=\"subjects\">Subjects</h2>\n<table><tr><th class=\"l\">subject</th><th class=\"l\">group</th>\
          <th>arm</th><th>mass (kg)</th><th>height (m)</th><th>trials</th><th>repetitions</th>\
          <th>peak |F_fe| (N)</th><th>peak |F_aa| (N)</th><th>peak |F_rot| (N)</th><th>mean rot angle (deg)</th></tr>\n";
    let vi = |n: &str| r.variable(n);
    for s in &r.subjects {
        let peak = |n: &str| vi(n).map_or("–".into(), |v| fmt(s.peak_abs[v], 2));
        let rot = vi("shoulder_angle_rot_deg").map_or(f64::NAN, |v| {
            let c: Vec<f64> = s.mean[v]
                .iter()
                .copied()
                .filter(|x| x.is_finite())
                .collect();
            c.iter().sum::<f64>() / c.len().max(1) as f64
        });
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&s.id),
            esc(&r.groups[s.group].name),
            s.side,
            fmt(s.mass_kg, 1),
            fmt(s.height_m, 2),
            s.trials.len(),
            s.repetitions.len(),
            peak("shoulder_force_fe_abs_N"),
            peak("shoulder_force_aa_abs_N"),
            peak("shoulder_force_rot_abs_N"),
            fmt(rot, 1)
        );
    }
    h += "</table>\n";

    h += "<h2 id=\"fig5\">Shoulder angles and forces per subject (Figures 5 and 6 of the original study)</h2>\n";
    for f in ["fig5_shoulder_angles.svg", "fig6_shoulder_forces.svg"] {
        if let Some(f) = find(figs, f) {
            h += &figure_html(f);
        }
    }
    h += "<h2 id=\"groups\">Group curves</h2>\n";
    for f in [
        "group_shoulder_angles.svg",
        "group_shoulder_forces.svg",
        "group_shoulder_moments.svg",
    ] {
        if let Some(f) = find(figs, f) {
            h += &figure_html(f);
        }
    }

    // SPM.
    h += "<h2 id=\"spm\">Statistical parametric mapping</h2>\n";
    if let Some(why) = &r.no_test {
        let _ = writeln!(
            h,
            "<p class=\"note\"><b>No statistical test.</b> {}. The figures above show the \
             curves and mean ± SD only.</p>",
            esc(why)
        );
    } else {
        spm_section(&mut h, r, figs);
    }
    uncertainty_section(&mut h, r, figs);

    // Peaks.
    h += "<h2 id=\"peaks\">Peaks</h2>\n<p>Per repetition the largest magnitude of each variable; \
          averaged per subject, then mean ± SD over the subjects of each group \
          (all variables in <code>peak_summary.csv</code>, every repetition in <code>peaks.csv</code>).</p>\n";
    h += "<table><tr><th class=\"l\">variable</th>";
    for g in &r.groups {
        let _ = write!(h, "<th>{}</th>", esc(&g.name));
    }
    h += "</tr>\n";
    for n in ANGLES
        .iter()
        .chain(&ABS_FORCES)
        .chain(&ABS_MOMENTS)
        .chain(&[
            "elbow_force_fe_abs_N",
            "elbow_moment_fe_abs_Nm",
            "wrist_force_fe_abs_N",
        ])
    {
        if let Some(v) = vi(n) {
            let _ = write!(
                h,
                "<tr><td class=\"l\">{}</td>",
                esc(&r.variables[v]
                    .label()
                    .replace(" angle (deg)", " |angle| (deg)"))
            );
            for g in &r.groups {
                // One subject: no SD between subjects.
                if g.subjects.len() == 1 {
                    let _ = write!(h, "<td>{}</td>", fmt(g.peak_abs_mean[v], 2));
                } else {
                    let _ = write!(
                        h,
                        "<td>{} ± {}</td>",
                        fmt(g.peak_abs_mean[v], 2),
                        fmt(g.peak_abs_sd[v], 2)
                    );
                }
            }
            h += "</tr>\n";
        }
    }
    h += "</table>\n";

    // Simulation.
    h += "<h2 id=\"simulation\">The simulation of the original study (Figures 3 and 4)</h2>\n\
          <p>The model the study's finding rests on: the same movement at increasing internal rotation of the \
          humerus turns the shoulder force in the humeral frame from the ab/adduction axis toward the \
          flexion/extension axis (<code>armdyn simulate</code> defaults).</p>\n";
    for f in ["figure3_simulation.svg", "figure4_force_direction.svg"] {
        if let Some(f) = find(figs, f) {
            h += &figure_html(f);
        }
    }

    // Files and warnings.
    h += "<h2 id=\"files\">Files</h2>\n<ul>\n";
    for f in &r.files {
        let rel = f.strip_prefix(&r.out_dir).unwrap_or(f);
        let _ = writeln!(
            h,
            "<li><code>{}</code></li>",
            esc(&rel.display().to_string())
        );
    }
    h += "<li><code>report.html</code> (this page)</li>\n</ul>\n";
    let _ = writeln!(h, "<h2>Warnings ({})</h2>", r.warnings.len());
    if r.warnings.is_empty() {
        h += "<p>None.</p>\n";
    } else {
        h += "<ul>\n";
        for w in r.warnings.iter().take(200) {
            let _ = writeln!(h, "<li>{}</li>", esc(w));
        }
        if r.warnings.len() > 200 {
            let _ = writeln!(h, "<li>… and {} more</li>", r.warnings.len() - 200);
        }
        h += "</ul>\n";
    }
    h += "<footer><p>Written by armdyn. The 3-D view uses three.js r170 (MIT licence, \
          Copyright © 2010-2024 three.js authors), embedded in this page.</p></footer>\n</body>\n</html>\n";
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_and_base64() {
        assert_eq!(
            esc("<a href=\"x\">&'"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
        assert_eq!(base64(&[0xff, 0xfe, 0x00, 0x3e]), "//4APg==");
    }

    #[test]
    fn three_js_is_inlined_with_its_licence_header() {
        assert!(THREE_JS.starts_with("/**\n * @license"));
        assert!(THREE_JS.contains("SPDX-License-Identifier: MIT"));
        assert!(THREE_JS.contains("WebGLRenderer"));
    }

    #[test]
    fn pose_json_cannot_close_its_script_element() {
        let v = ViewTrial {
            label: "</script><b>".into(),
            group: 0,
            rate_hz: 50.0,
            ij: vec![[0.0, f64::NAN, 1.23456789]],
            thorax_low: vec![[0.0; 3]],
            gh: vec![[0.0; 3]],
            ejc: vec![[0.0; 3]],
            wjc: vec![[0.0; 3]],
            hand_end: vec![[0.0; 3]],
            ua_x: vec![[1.0, 0.0, 0.0]],
            ua_z: vec![[0.0, 0.0, 1.0]],
            force: vec![[0.0; 3]],
            force_fe: vec![2.5],
        };
        let j = view_json(&[v]);
        assert!(!j.contains("</"));
        let parsed: serde_json::Value = serde_json::from_str(&j).unwrap();
        let s = &parsed["subjects"][0];
        assert_eq!(s["label"], "</script><b>");
        assert_eq!(s["ij"][1], serde_json::Value::Null);
        assert_eq!(s["ij"][2], 1.2346);
        assert_eq!(s["fe3"][0], 2.5);
        assert_eq!(s["frames"], 1);
    }
}

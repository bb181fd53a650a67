//! The quick-look page of one analysed trial, `<trial>.html` beside its `.csv`, `.sto` and
//! `.json` (`armdyn analyze`, unless `--no-report`).
//!
//! One self-contained file, like the study report ([`crate::report`]), from the same building
//! blocks ([`mod@crate::page`]): inline SVG figures ([`crate::plot`]), the WebGL 3-D view with
//! three.js inlined as a `data:` module, and every text HTML-escaped. It holds
//! - per arm, the signed angle, force and moment curves against time, each axis naming its
//!   positive sense;
//! - the frames of every warning that names frames (gaps filled or left empty, outliers,
//!   untracked frames, residuals, gimbal lock, jumps, spikes) shaded on those curves,
//!   coloured by kind, with the list of all warnings;
//! - with a force/torque sensor on an arm, its load on the hand ([`armdyn::analyze::HandLoad`]):
//!   force, moment about the applied point and the point, lab axes;
//! - the 3-D view of the trial from its analysed poses, with its text alternative
//!   ([`crate::page::view_description`]);
//! - the methods block ([`armdyn::analyze::TrialSummary::methods`]) as tables, with the
//!   sensor's settings;
//! - the warnings, merged one line per kind, file and frame range ([`merge_warnings`]).
//!
//! A study's pages (`analyze --study`, [`study_page`]) load three.js from the study's one
//! shared script instead of each carrying it.
//!
//! Its size is bounded whatever the trial's length: each curve is decimated to at most
//! [`MAX_POINTS`] points (per bucket its minimum and maximum, so no peak is lost), the 3-D
//! view to at most [`MAX_VIEW_FRAMES`] frames, the shading to at most [`MAX_SPANS`] intervals
//! per kind, and the list to [`MAX_LISTED_WARNINGS`] warnings. The shaded intervals are also
//! in the page as JSON (`<script type="application/json" id="marked-spans">`), for checks.

use crate::page::{num, view_json};
use crate::plot::{Band, LegendEntry, Line, Panel, Span, decimate, decimate_band, render};
use armdyn::analyze::uncertainty::UncertaintyResult;
use armdyn::analyze::{ArmResult, ExtraOutputs, SubjectModel, TrialResult, TrialSummary};
use armdyn::kinematics::angles::{JointAngles, component_names};
use armdyn::model::{Joint, Side};
use armdyn::rotation::Axis;
use armdyn::subject::LoadAxes;
use armdyn::warning::{Warning, WarningKind};
use armdyn_study::study::{ViewTrial, arm_view};
use armdyn_study::variables::{Quantity, all_variables};
use maud::{Markup, PreEscaped, Render, html};
use plotters::style::RGBColor;

/// Points per curve at most (each bucket of frames gives its minimum and maximum).
pub const MAX_POINTS: usize = 2000;
/// Frames of the 3-D view at most (it plays at about 50 Hz, fewer for long trials).
pub const MAX_VIEW_FRAMES: usize = 1500;
/// Shaded intervals per warning kind and arm at most (closer ones are merged beyond).
pub const MAX_SPANS: usize = 200;
/// Warnings listed at most (the JSON summary has them all).
pub const MAX_LISTED_WARNINGS: usize = 500;

/// The panel size, px (three to a row, as the study's figures: see [`crate::plot`]).
const PANEL: (u32, u32) = (460, 380);

/// The colour a warning kind is shaded in (Okabe–Ito where the palette has room).
pub fn kind_colour(kind: WarningKind) -> RGBColor {
    use WarningKind as K;
    match kind {
        K::GapRigidFilled => RGBColor(86, 180, 233),
        K::GapCubicFilled => RGBColor(0, 158, 115),
        K::GapLeftEmpty => RGBColor(213, 94, 0),
        K::MarkerOutlier => RGBColor(204, 121, 167),
        K::Untracked | K::SegmentMissing => RGBColor(60, 60, 60),
        K::TrackingResidual => RGBColor(230, 159, 0),
        K::GimbalLock => RGBColor(200, 180, 0),
        K::AngleJump => RGBColor(0, 114, 178),
        K::LoadSpike => RGBColor(120, 50, 160),
        K::MissingResult => RGBColor(170, 0, 0),
        _ => RGBColor(150, 150, 150),
    }
}

/// The kind's name as the JSON writes it (`gap-rigid-filled`).
fn kind_name(kind: WarningKind) -> String {
    serde_json::to_value(kind)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_else(|| format!("{kind:?}"))
}

/// One shaded interval: a warning kind over frames `first..=last` of the file (`start_s`,
/// `end_s` their times), merged from one or more warnings.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MarkedSpan {
    /// Warning kind (as the JSON names it).
    pub kind: String,
    /// The arm whose curves show it (`r`, `l`), or none for every arm.
    pub side: Option<String>,
    /// First frame, as the file counts it.
    pub first: usize,
    /// Last frame.
    pub last: usize,
    /// Time of the first frame, s.
    pub start_s: f64,
    /// Time of the last frame, s.
    pub end_s: f64,
    /// Warnings whose first shaded episode it holds (so that the count over all intervals is
    /// the number of warnings with frames).
    pub warnings: usize,
}

/// The shaded intervals of `warnings` on `side`'s curves: per kind, the frame spans of the
/// warnings for that arm (or for no arm in particular), merged where they touch (within one
/// frame at `rate_hz`), and further (within `duration_s / MAX_SPANS`) while more than
/// [`MAX_SPANS`] remain.
pub fn marked_spans(
    warnings: &[Warning],
    side: Side,
    rate_hz: f64,
    duration_s: f64,
) -> Vec<MarkedSpan> {
    let mut kinds: Vec<WarningKind> = Vec::new();
    for w in warnings {
        if w.frames.is_some() && !kinds.contains(&w.kind) {
            kinds.push(w.kind);
        }
    }
    let mut out = Vec::new();
    for kind in kinds {
        let mut v: Vec<MarkedSpan> = warnings
            .iter()
            .filter(|w| w.kind == kind && w.side.is_none_or(|s| s == side))
            .flat_map(|w| {
                // A warning that gathers several episodes is shaded over each of them, not
                // over the frames between.
                let spans: Vec<_> = if w.episodes.is_empty() {
                    w.frames.into_iter().collect()
                } else {
                    w.episodes.clone()
                };
                let n = spans.len();
                spans.into_iter().enumerate().map(move |(i, f)| MarkedSpan {
                    kind: kind_name(kind),
                    side: w.side.map(|s| s.to_string()),
                    first: f.first,
                    last: f.last,
                    start_s: f.start_s,
                    end_s: f.end_s,
                    // The warning counts once, in its first episode.
                    warnings: usize::from(i == 0 && n > 0),
                })
            })
            .collect();
        v.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
        let mut gap = 1.5 / rate_hz.max(1e-9);
        loop {
            let mut merged: Vec<MarkedSpan> = Vec::with_capacity(v.len());
            for s in v {
                match merged.last_mut() {
                    Some(m) if s.start_s <= m.end_s + gap => {
                        if s.end_s > m.end_s {
                            m.end_s = s.end_s;
                            m.last = s.last;
                        }
                        m.first = m.first.min(s.first);
                        m.warnings += s.warnings;
                        if m.side != s.side {
                            m.side = None;
                        }
                    }
                    _ => merged.push(s),
                }
            }
            v = merged;
            if v.len() <= MAX_SPANS || duration_s.is_nan() || duration_s <= 0.0 {
                break;
            }
            gap = (2.0 * gap).max(duration_s / MAX_SPANS as f64);
        }
        out.extend(v);
    }
    out
}

/// The plot spans of `marked`: full height, at least 0.4 % of the trial wide so that a
/// one-frame warning shows.
fn plot_spans(
    marked: &[MarkedSpan],
    kinds: &[(String, WarningKind)],
    duration_s: f64,
) -> Vec<Span> {
    let min = 0.004 * duration_s;
    marked
        .iter()
        .filter_map(|m| {
            let kind = kinds.iter().find(|(n, _)| *n == m.kind)?.1;
            let (mut a, mut b) = (m.start_s, m.end_s);
            if b - a < min {
                let c = 0.5 * (a + b);
                (a, b) = (c - 0.5 * min, c + 0.5 * min);
            }
            Some(Span {
                start: a,
                end: b,
                colour: kind_colour(kind),
                height: 1.0,
            })
        })
        .collect()
}

/// The positive sense of load component `c` in `axes`, for an axis description.
fn load_sense(q: Quantity, c: &str, axes: LoadAxes) -> String {
    let (along, about) = match (axes, c) {
        (LoadAxes::Distal | LoadAxes::Proximal, "fe") => ("along lateral Z", "about lateral Z"),
        (LoadAxes::Distal | LoadAxes::Proximal, "aa") => ("along anterior X", "about anterior X"),
        (LoadAxes::Distal | LoadAxes::Proximal, _) => ("along proximal Y", "about proximal Y"),
        (_, "fe") => ("along proximal Z", "about proximal Z"),
        (_, "aa") => ("along the floating axis", "about the floating axis"),
        (_, _) => ("along distal Y", "about distal Y"),
    };
    if q == Quantity::Force {
        along.into()
    } else {
        about.into()
    }
}

/// The positive sense of angle component `i` of `sequence` at `joint` (the right-hand rule
/// about the component's axis, named anatomically: docs/conventions.md §2 and §3.1).
fn angle_sense(joint: Joint, axis: Axis) -> Option<&'static str> {
    match (joint, axis) {
        (Joint::Sternoclavicular, _) => None,
        (_, Axis::Z) => Some("flexion"),
        (Joint::Wrist, Axis::X) => Some("ulnar deviation"),
        (_, Axis::X) => Some("adduction"),
        (Joint::Elbow, Axis::Y) => Some("pronation"),
        (_, Axis::Y) => Some("internal"),
    }
}

fn axis_name(a: Axis) -> &'static str {
    match a {
        Axis::X => "X",
        Axis::Y => "Y",
        Axis::Z => "Z",
    }
}

/// The joints of an arm that have angles, in page order.
fn angle_joints(arm: &ArmResult) -> Vec<(Joint, &JointAngles)> {
    [
        (Joint::Shoulder, arm.shoulder.as_ref()),
        (Joint::Elbow, Some(&arm.elbow)),
        (Joint::Wrist, arm.wrist.as_ref()),
        (Joint::Sternoclavicular, arm.sc.as_ref()),
    ]
    .into_iter()
    .filter_map(|(j, a)| a.map(|a| (j, a)))
    .collect()
}

fn side_name(side: Side) -> &'static str {
    match side {
        Side::Right => "right arm",
        Side::Left => "left arm (mirrored to a right arm)",
    }
}

/// One figure of an arm: its SVG and caption.
struct Figure {
    id: String,
    caption: String,
    svg: String,
}

/// One curve of a trial page's panel: `y` against `t`, decimated for drawing.
fn curve(t: &[f64], y: &[f64]) -> Line {
    Line {
        label: None,
        colour: crate::plot::GROUP_A,
        points: decimate(t, y, MAX_POINTS),
        width: 2,
        dashed: false,
    }
}

fn figures(
    result: &TrialResult,
    arm: &ArmResult,
    spans: &[Span],
    legend: &[LegendEntry],
    load_axes: LoadAxes,
    bands: Option<&UncertaintyResult>,
) -> Result<Vec<Figure>, String> {
    let t = &result.time_s;
    let colour = crate::plot::GROUP_A;
    let line = |y: Vec<f64>| curve(t, &y);
    let side = arm.side.to_string();
    let mut out = Vec::new();
    // Angles: a row per joint, a panel per component in sequence order.
    let mut panels = Vec::new();
    for (joint, a) in angle_joints(arm) {
        let names = component_names(a.sequence);
        for (i, (name, axis)) in names.iter().zip(a.sequence.axes()).enumerate() {
            // An Euler sequence's angles (e1 e2 e3: the first and third about one axis) are
            // named by their axis only: e.g. Y-X-Y's e2 is the elevation whatever its sign, and
            // the methods table says what each means.
            let sense = angle_sense(joint, axis)
                .filter(|_| !name.starts_with('e'))
                .map_or_else(
                    || format!("+ about {}", axis_name(axis)),
                    |s| format!("+ {s}"),
                );
            let title = if name.starts_with('e') {
                format!(
                    "{} {name} (about {}, {})",
                    joint.name(),
                    axis_name(axis),
                    a.sequence
                )
            } else {
                format!("{} {name} angle ({})", joint.name(), a.sequence)
            };
            let mut p = Panel::new(title, "time (s)", format!("{name} angle (deg), {sense}"));
            p.lines
                .push(line(a.angles.iter().map(|v| v[i].to_degrees()).collect()));
            p.spans = spans.to_vec();
            panels.push(p);
        }
    }
    if !panels.is_empty() {
        out.push(Figure {
            id: format!("{side}-angles"),
            caption: format!(
                "Joint angles of the {}, degrees, against the file's time. Rows: joints; \
                 columns: the angles in their sequence's order. An angle named by its axis \
                 (\"+ about Y\") is positive by the right-hand rule about it.",
                side_name(arm.side)
            ),
            svg: render(
                &format!("Joint angles, {}", side_name(arm.side)),
                legend,
                &panels,
                3,
                PANEL,
            )?,
        });
    }
    let vars = all_variables();
    for (q, what, unit) in [
        (Quantity::Force, "Net joint forces", "N"),
        (Quantity::Moment, "Net joint moments", "N·m"),
    ] {
        let mut panels = Vec::new();
        for joint in [Joint::Shoulder, Joint::Elbow, Joint::Wrist] {
            for c in ["fe", "aa", "rot"] {
                let Some(v) = vars
                    .iter()
                    .find(|v| v.joint == joint && v.quantity == q && v.component == c && !v.abs)
                else {
                    continue;
                };
                let Some(y) = v.series(arm) else { continue };
                let sym = if q == Quantity::Force { "F" } else { "M" };
                let mut p = Panel::new(
                    format!("{} {sym}_{c}", joint.name()),
                    "time (s)",
                    format!("{sym}_{c} ({unit}), + {}", load_sense(q, c, load_axes)),
                );
                p.lines.push(line(y));
                if let Some(b) = bands.and_then(|u| mc_band(u, arm.side, v)) {
                    p.bands.push(b);
                }
                p.spans = spans.to_vec();
                panels.push(p);
            }
        }
        if panels.is_empty() {
            continue;
        }
        let mut legend = legend.to_vec();
        if let Some(u) = bands.filter(|_| panels.iter().any(|p| !p.bands.is_empty())) {
            legend.push(LegendEntry::fill(
                format!(
                    "{} of {} Monte Carlo draws",
                    armdyn::analyze::uncertainty::band_name(u.summary.draws),
                    u.summary.draws
                ),
                colour,
                0.22,
            ));
        }
        out.push(Figure {
            id: format!("{side}-{}", q.name()),
            caption: format!(
                "{what} of the distal chain on the proximal segment, {unit}, {}; {}.",
                axes_phrase(load_axes),
                side_name(arm.side)
            ),
            svg: render(
                &format!("{what}, {}", side_name(arm.side)),
                &legend,
                &panels,
                3,
                PANEL,
            )?,
        });
    }
    if let Some(hl) = &arm.hand_load {
        out.push(hand_load_figure(t, hl, arm.side, spans, legend)?);
    }
    if let Some(g) = &arm.generalized {
        out.push(model_figure(t, g, arm.side, spans, legend)?);
    }
    Ok(out)
}

/// An OpenSim model's coordinates and their generalized forces (`[model]`): a row per
/// coordinate, its value and the force on it, as the table's `<name>_deg` and
/// `<name>_moment_Nm` columns (`_m`, `_force_N` for a translation).
fn model_figure(
    t: &[f64],
    g: &armdyn::analyze::opensim_model::GeneralizedForces,
    side: Side,
    spans: &[Span],
    legend: &[LegendEntry],
) -> Result<Figure, String> {
    let mut panels = Vec::new();
    for (k, name) in g.names.iter().enumerate() {
        let (value, v_unit, force, f_unit) = if g.rotational[k] {
            ("angle", "deg", "moment", "N·m")
        } else {
            ("translation", "m", "force", "N")
        };
        let scale = if g.rotational[k] {
            180.0 / std::f64::consts::PI
        } else {
            1.0
        };
        for (title, unit, y) in [
            (
                format!("{name} {value}"),
                v_unit,
                g.values[k].iter().map(|v| v * scale).collect::<Vec<f64>>(),
            ),
            (
                format!("{name} generalized {force}"),
                f_unit,
                g.forces[k].clone(),
            ),
        ] {
            let mut p = Panel::new(title, "time (s)", format!("{name} ({unit})"));
            p.lines.push(curve(t, &y));
            p.spans = spans.to_vec();
            panels.push(p);
        }
    }
    let arm = side_name(side);
    Ok(Figure {
        id: format!("{side}-model"),
        caption: format!(
            "The OpenSim model's coordinates and their generalized forces, {arm}: per coordinate \
             (rows), its value as the model defines it (degrees, or metres for a translation) and \
             the force on it as OpenSim's inverse dynamics reports it, the load the parent body \
             exerts on the child about (along) the coordinate's axis (N·m, or N), OpenSim's sign; \
             0 for a coordinate of a joint armdyn computes no load at. The table's
             <coordinate>_deg and <coordinate>_moment_Nm columns."
        ),
        svg: render(
            &format!("Model coordinates, {arm}"),
            legend,
            &panels,
            2,
            PANEL,
        )?,
    })
}

/// The sensor's load on the hand as the dynamics applied it: force, moment about the applied
/// point and the point itself, lab axes (a left arm's in the physical lab).
fn hand_load_figure(
    t: &[f64],
    hl: &armdyn::analyze::HandLoad,
    side: Side,
    spans: &[Span],
    legend: &[LegendEntry],
) -> Result<Figure, String> {
    let arm = match side {
        Side::Right => "right arm",
        Side::Left => "left arm",
    };
    let mut panels = Vec::new();
    for (what, v, unit, sense) in [
        ("F", &hl.force_n, "N", "along"),
        ("M", &hl.moment_nm, "N·m", "about"),
        ("point", &hl.point_m, "m", ""),
    ] {
        for (i, c) in ["X", "Y", "Z"].into_iter().enumerate() {
            let y: Vec<f64> = v.iter().map(|p| p[i]).collect();
            let mut p = if what == "point" {
                Panel::new(
                    format!("applied point {c}"),
                    "time (s)",
                    format!("point {c} (m), lab {c}"),
                )
            } else {
                Panel::new(
                    format!("hand {what}_{}", c.to_lowercase()),
                    "time (s)",
                    format!("{what}_{} ({unit}), + {sense} lab {c}", c.to_lowercase()),
                )
            };
            p.lines.push(curve(t, &y));
            p.spans = spans.to_vec();
            panels.push(p);
        }
    }
    Ok(Figure {
        id: format!("{side}-hand-load"),
        caption: format!(
            "The force/torque sensor's load on the hand of the {arm}, as the dynamics applied it \
             (the methods' sensor table says how it was made): the force on the hand (N) and the \
             moment on it about the applied point (N·m), both in the lab axes, and the applied \
             point, the sensor origin (m, lab)."
        ),
        svg: render(&format!("Hand load, {arm}"), legend, &panels, 3, PANEL)?,
    })
}

/// The Monte Carlo band of one load variable of an arm (`<column>_mc_lo` … `_mc_hi` of
/// `<trial>_mc.csv`), decimated as the curves are.
fn mc_band(
    u: &UncertaintyResult,
    side: Side,
    v: &armdyn_study::variables::Variable,
) -> Option<Band> {
    let name = format!("{side}_{}", v.name);
    let c = u.columns.iter().position(|n| *n == name)?;
    let w = u.columns.len();
    let at = |x: &[f64]| -> Vec<f64> { (0..u.time_s.len()).map(|k| x[k * w + c]).collect() };
    let mut b = decimate_band(&u.time_s, &at(&u.lo), &at(&u.hi), MAX_POINTS);
    b.colour = crate::plot::GROUP_A;
    Some(b)
}

fn axes_phrase(axes: LoadAxes) -> &'static str {
    match axes {
        LoadAxes::Distal => "in the distal segment's anatomical axes",
        LoadAxes::Proximal => "in the proximal segment's anatomical axes",
        LoadAxes::Jcs => "as joint-coordinate-system components (G⁻¹·v)",
        LoadAxes::JcsProjection => "as projections on the joint's rotation axes (Gᵀ·v)",
    }
}

/// The warnings on the time axis, one lane per kind (HTML, positioned in % of the trial), with
/// the file's frames in each interval's tooltip, and a time scale.
fn timeline_html(
    side: Side,
    marked: &[MarkedSpan],
    kinds: &[(String, WarningKind)],
    t0: f64,
    duration: f64,
) -> Markup {
    if marked.is_empty() || duration.is_nan() || duration <= 0.0 {
        return html! {};
    }
    let pct = |t: f64| (100.0 * (t - t0) / duration).clamp(0.0, 100.0);
    // The time scale: whole seconds (or a coarser step) from the trial's start.
    let step = [
        0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 30.0, 60.0, 120.0, 300.0, 600.0,
    ]
    .into_iter()
    .find(|s| duration / s <= 12.0)
    .unwrap_or(duration / 10.0);
    let mut ticks = Vec::new();
    let mut t = (t0 / step).ceil() * step;
    while t <= t0 + duration + 1e-9 {
        ticks.push(t);
        t += step;
    }
    let decimals = if step < 1.0 { 1 } else { 0 };
    html! {
        div class="timeline" id=(format!("timeline-{side}")) {
            div class="tl-title" { "Warnings on the time axis, " (side_name(side)) }
            "\n"
            @for (name, kind) in kinds {
                @let lane: Vec<&MarkedSpan> = marked.iter().filter(|m| m.kind == *name).collect();
                @if !lane.is_empty() {
                    @let c = kind_colour(*kind);
                    div class="tl-row" {
                        span class="tl-kind" { (name) }
                        span class="tl-track" {
                            @for m in lane {
                                @let (a, b) = (pct(m.start_s), pct(m.end_s));
                                span
                                    style=(format!(
                                        "left:{a:.3}%;width:max({:.3}%,2px);background:rgb({},{},{})",
                                        b - a, c.0, c.1, c.2
                                    ))
                                    title=(format!(
                                        "{name} frames {}–{} ({:.3}–{:.3} s)",
                                        m.first, m.last, m.start_s, m.end_s
                                    )) {}
                            }
                        }
                    }
                    "\n"
                }
            }
            div class="tl-row" {
                span class="tl-kind" { "time (s)" }
                span class="tl-track tl-axis" {
                    @for t in ticks {
                        span style=(format!("left:{:.3}%", pct(t))) { (num(t, decimals)) }
                    }
                }
            }
        }
        "\n"
    }
}

/// A table row of `head` (a row header) and `cells`, all left-aligned.
fn row(head: impl Render, cells: &[Markup]) -> Markup {
    html! {
        tr {
            th class="l" { (head) }
            @for c in cells {
                td class="l" { (c) }
            }
        }
        "\n"
    }
}

/// A table `id` of one row per key and value.
fn key_values<const N: usize>(id: &str, rows: [(&str, Markup); N]) -> Markup {
    html! {
        table id=(id) {
            "\n"
            @for (k, v) in rows {
                (row(k, &[v]))
            }
        }
        "\n"
    }
}

/// The methods block as tables.
fn methods_html(s: &TrialSummary) -> Markup {
    let m = &s.methods;
    let w = &m.static_window;
    let suggested: Vec<String> = m
        .filter
        .suggested_cutoff_hz
        .iter()
        .map(|c| c.map_or("–".into(), |c| format!("{} Hz", num(c, 1))))
        .collect();
    let load_axes = serde_json::to_value(m.load_axes)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    let general = [
        ("armdyn version", html! { (m.armdyn_version) }),
        (
            "body segment parameters",
            html! {
                code { (m.bsp_table) }
                @if !m.explicit_segments.is_empty() {
                    "; given in the subject file: " (m.explicit_segments.join(", "))
                }
            },
        ),
        ("shoulder centre", html! { (m.shoulder_centre) }),
        ("elbow and wrist centres", html! { (m.elbow_wrist_centres) }),
        (
            "static window",
            html! {
                (w.frames.to_string()) " of " code { (w.file) }
                " (" (format!("{:?}", w.choice).to_lowercase()) ")"
            },
        ),
        ("filter", html! { (m.filter.kind) }),
        (
            "cutoff",
            html! {
                @if m.filter.cutoff_hz > 0.0 { (num(m.filter.cutoff_hz, 2)) " Hz" } @else { "none" }
            },
        ),
        ("filter order (each pass)", html! { (m.filter.order) }),
        (
            "suggested cutoff (Winter's residual analysis, per arm)",
            html! { (suggested.join(", ")) },
        ),
        (
            "load axes",
            html! { code { (load_axes) } ": " (m.load_axes_meaning) },
        ),
        (
            "gravity (lab, m/s²)",
            html! { (m.gravity_m_s2.map(|g| num(g, 3)).join(", ")) },
        ),
    ];
    html! {
        h2 id="methods" { "Methods" }
        "\n"
        (key_values("methods-general", general))
        @for arm in &m.arms {
            (arm_methods_html(arm))
        }
        (angles_html(&m.angles))
        (tracking_html(s))
        (sensor_html(m.sensor.as_ref()))
        @if !m.labels.is_empty() {
            h3 { "Marker labels" }
            "\n"
            table {
                tr { th class="l" { "marker" } th class="l" { "label in the file" } }
                "\n"
                @for (k, v) in &m.labels {
                    (row(k, &[html! { code { (v) } }]))
                }
            }
            "\n"
        }
    }
}

/// One arm's segments, lengths, joint centres and calibration markers.
fn arm_methods_html(arm: &armdyn::analyze::methods::ArmMethods) -> Markup {
    let lengths = [
        ("upper arm (GH → EJC)", arm.upper_arm_length_m),
        ("forearm (EJC → WJC)", arm.forearm_length_m),
        ("hand (WJC → mid MH2–MH5)", arm.hand_length_m),
    ];
    html! {
        h3 { "Segments of the " (side_name(arm.side)) }
        "\n"
        div class="wide" {
            table class="bsp" id=(format!("bsp-{}", arm.side)) {
                tr {
                    th class="l" { "segment" }
                    th { "mass (kg)" }
                    th { "COM X (m)" }
                    th { "COM Y (m)" }
                    th { "COM Z (m)" }
                    th { "I" sub { "xx" } " (kg·m²)" }
                    @for c in ["yy", "zz", "xy", "xz", "yz"] {
                        th { "I" sub { (c) } }
                    }
                }
                "\n"
                @for seg in &arm.segments {
                    @let i = &seg.inertia_kgm2;
                    tr {
                        td class="l" { (seg.segment) }
                        td { (num(seg.mass_kg, 3)) }
                        @for c in seg.com_m {
                            td { (num(c, 4)) }
                        }
                        @for v in [i[0][0], i[1][1], i[2][2], i[0][1], i[0][2], i[1][2]] {
                            td { (num(v, 6)) }
                        }
                    }
                    "\n"
                }
            }
        }
        "\n"
        p class="small" {
            "COM from the proximal joint centre, inertia about the COM, both in the segment's \
             anatomical axes (X anterior, Y proximal, Z lateral)."
        }
        "\n"
        table {
            tr { th class="l" { "length" } th { "m" } }
            @for (name, v) in lengths {
                tr { td class="l" { (name) } td { (num(v, 4)) } }
            }
        }
        "\n"
        table {
            tr {
                th class="l" { "joint centre (static pose)" }
                th { "X (m)" }
                th { "Y (m)" }
                th { "Z (m)" }
            }
            "\n"
            @for (name, p) in &arm.joint_centres_m {
                tr {
                    td class="l" { (name) }
                    @for c in p {
                        td { (num(*c, 4)) }
                    }
                }
                "\n"
            }
        }
        "\n"
        table {
            tr { th class="l" { "segment" } th class="l" { "calibrated with markers" } }
            "\n"
            @for (seg, markers) in &arm.markers {
                (row(seg, &[html! { (markers.join(", ")) }]))
            }
        }
        "\n"
    }
}

/// The columns of an angle sequence in its order (the meanings start with first, second,
/// third).
fn sequence_order(a: &armdyn::analyze::methods::AngleMethods) -> Vec<(&String, &String)> {
    let mut cols: Vec<(&String, &String)> = a.components.iter().collect();
    cols.sort_by_key(|(_, meaning)| {
        ["first", "second", "third"]
            .iter()
            .position(|o| meaning.starts_with(o))
            .unwrap_or(3)
    });
    cols
}

/// The angle sequences: per joint, its columns in the sequence's order with their meaning.
fn angles_html(angles: &[armdyn::analyze::methods::AngleMethods]) -> Markup {
    html! {
        h3 { "Angle sequences" }
        "\n"
        table id="angles" {
            tr {
                th class="l" { "joint" }
                th class="l" { "sequence" }
                th class="l" { "column" }
                th class="l" { "meaning and positive sense" }
            }
            "\n"
            @for a in angles {
                @for (col, meaning) in sequence_order(a) {
                    (row(&a.joint, &[html! { (a.sequence) }, html! { (col) }, html! { (meaning) }]))
                }
            }
        }
        "\n"
        p class="small" { "Sequences are intrinsic (about the moving axes)." }
        "\n"
    }
}

/// Tracking quality per segment, and the static calibration's residuals.
fn tracking_html(s: &TrialSummary) -> Markup {
    html! {
        h3 { "Tracking" }
        "\n"
        table {
            tr {
                th class="l" { "segment" }
                th { "frames tracked" }
                th { "mean residual (mm)" }
                th { "max residual (mm)" }
                th class="l" { "markers" }
            }
            "\n"
            @for q in &s.segments {
                tr {
                    td class="l" { (q.segment) }
                    td { (q.tracked_frames) " of " (s.frames) }
                    td { (num(q.mean_residual_mm, 2)) }
                    td { (num(q.max_residual_mm, 2)) }
                    td class="l" { (q.markers.join(", ")) }
                }
                "\n"
            }
        }
        "\n"
        table {
            tr { th class="l" { "segment" } th { "static calibration residual (mm)" } }
            "\n"
            @for r in &s.calibration_residuals {
                tr { td class="l" { (r.segment) } td { (num(r.mean_residual_mm, 2)) } }
                "\n"
            }
        }
        "\n"
    }
}

/// The sensor's settings (methods' `sensor`), or that nothing acts on the hands.
fn sensor_html(sensor: Option<&armdyn::analyze::methods::SensorMethods>) -> Markup {
    let Some(s) = sensor else {
        return html! {
            h3 id="sensor" { "Hand load" }
            "\n"
            p {
                "No force/torque sensor (" code { "[sensor]" } "): nothing is applied to the hands; \
                 the joint loads are those of gravity and of the segments' own inertia."
            }
            "\n"
        };
    };
    let fmt_row = |v: &[f64]| v.iter().map(|x| num(*x, 4)).collect::<Vec<_>>().join(", ");
    let calibration = match (s.calibration.as_str(), &s.scale, &s.matrix) {
        ("scale", Some(sc), _) => format!("per-channel scale: {}", fmt_row(sc)),
        ("matrix", _, Some(m)) => format!(
            "6×6 matrix, rows: {}",
            m.iter()
                .map(|r| format!("[{}]", fmt_row(r)))
                .collect::<Vec<_>>()
                .join(" ")
        ),
        _ => "none: the channels are in N and N·m".to_string(),
    };
    let rotation = s
        .rotation
        .iter()
        .map(|r| format!("[{}]", fmt_row(r)))
        .collect::<Vec<_>>()
        .join(" ");
    let rows = [
        ("hand", html! { (side_name(s.side)) }),
        ("source", html! { (s.source) }),
        (
            "channels (Fx, Fy, Fz, Mx, My, Mz)",
            html! {
                @for (i, c) in s.channels.iter().enumerate() {
                    @if i > 0 { ", " }
                    code { (c) }
                }
            },
        ),
        ("calibration", html! { (calibration) }),
        (
            "bias window",
            html! {
                @if s.bias_seconds > 0.0 {
                    "the mean of the first " (num(s.bias_seconds, 3))
                    " s of the recording (a load-free rest), removed from every frame"
                } @else {
                    "none: no bias removed"
                }
            },
        ),
        (
            "filter",
            html! {
                @if s.lowpass_hz > 0.0 {
                    "zero-lag Butterworth low-pass, " (num(s.lowpass_hz, 2)) " Hz (as the markers)"
                } @else {
                    "none"
                }
            },
        ),
        (
            "rotation (sensor → lab)",
            html! { (rotation) " (" (s.rotation_from) "): " (s.orientation) },
        ),
        ("applied point", html! { (s.point) }),
        (
            "the channels give",
            html! {
                @match s.reports {
                    armdyn::subject::SensorReports::ForceOnHand => "the force on the hand",
                    armdyn::subject::SensorReports::ForceByHand => "the force by the hand (negated)",
                }
            },
        ),
    ];
    html! {
        h3 id="sensor" { "Hand load" }
        "\n"
        (key_values("sensor-methods", rows))
    }
}

/// Warnings of one kind over one frame range of one file, merged for the list.
#[derive(Debug, Clone, PartialEq)]
pub struct MergedWarning {
    /// The kind.
    pub kind: WarningKind,
    /// The file concerned.
    pub file: Option<String>,
    /// The frames (none: the warning names no frames).
    pub frames: Option<armdyn::warning::FrameSpan>,
    /// How many warnings it stands for.
    pub count: usize,
    /// Their distinct messages, in order.
    pub messages: Vec<String>,
}

/// `warnings` merged: one entry per kind, file and frame range, in the order each first
/// appears.
pub fn merge_warnings(warnings: &[Warning]) -> Vec<MergedWarning> {
    let mut out: Vec<MergedWarning> = Vec::new();
    let key = |f: &Option<armdyn::warning::FrameSpan>| f.map(|f| (f.first, f.last));
    for w in warnings {
        match out
            .iter_mut()
            .find(|m| m.kind == w.kind && m.file == w.file && key(&m.frames) == key(&w.frames))
        {
            Some(m) => {
                m.count += 1;
                if !m.messages.contains(&w.message) {
                    m.messages.push(w.message.clone());
                }
            }
            None => out.push(MergedWarning {
                kind: w.kind,
                file: w.file.clone(),
                frames: w.frames,
                count: 1,
                messages: vec![w.message.clone()],
            }),
        }
    }
    out
}

/// Distinct messages shown per merged line at most.
const MESSAGES_PER_LINE: usize = 3;

fn warnings_html(warnings: &[Warning]) -> Markup {
    if warnings.is_empty() {
        return html! {
            h2 id="warnings" { "Warnings (0)" }
            "\n"
            p { "None." }
            "\n"
        };
    }
    let merged = merge_warnings(warnings);
    let plural = |n: usize| if n == 1 { "" } else { "s" };
    html! {
        h2 id="warnings" { "Warnings (" (warnings.len()) ")" }
        "\n"
        p {
            (merged.len()) " line" (plural(merged.len()))
            ": warnings of one kind over the same frames of the same file are merged \
             (the count says how many; every warning is in the trial's JSON summary)."
        }
        "\n"
        table id="warning-list" {
            tr {
                th class="l" { "kind" }
                th class="l" { "frames (as the file counts them)" }
                th { "count" }
                th class="l" { "message" }
            }
            "\n"
            @for m in merged.iter().take(MAX_LISTED_WARNINGS) {
                @let c = kind_colour(m.kind);
                @let more = m.messages.len().saturating_sub(MESSAGES_PER_LINE);
                tr {
                    td class="l kind" {
                        span class="swatch" aria-hidden="true"
                            style=(format!("background:rgb({},{},{})", c.0, c.1, c.2)) {}
                        (kind_name(m.kind))
                    }
                    td class="l" { (m.frames.map_or("–".into(), |f| f.to_string())) }
                    td { (m.count) }
                    td class="l" {
                        @for (i, t) in m.messages.iter().take(MESSAGES_PER_LINE).enumerate() {
                            @if i > 0 { br; }
                            (t)
                        }
                        @if more > 0 {
                            br;
                            "… and " (more) " other message" (plural(more))
                        }
                    }
                }
                "\n"
            }
        }
        "\n"
        @if merged.len() > MAX_LISTED_WARNINGS {
            p {
                "… and " (merged.len() - MAX_LISTED_WARNINGS)
                " more lines (all the warnings in the trial's JSON summary)."
            }
            "\n"
        }
    }
}

/// The page of one trial: `result` analysed with `model` (with [`armdyn::analyze::TrialOptions::keep_poses`]
/// for the 3-D view; without the poses the page says so and shows no view), `summary` its
/// JSON summary. The error says which figure could not be drawn.
pub fn trial_page(
    model: &SubjectModel,
    result: &TrialResult,
    summary: &TrialSummary,
) -> Result<String, String> {
    trial_page_with(model, result, summary, None)
}

/// As [`trial_page`], with the trial's Monte Carlo bands (`analyze --uncertainty N`) shaded on
/// its load curves and the dominant source per joint listed.
pub fn trial_page_with(
    model: &SubjectModel,
    result: &TrialResult,
    summary: &TrialSummary,
    bands: Option<&UncertaintyResult>,
) -> Result<String, String> {
    trial_page_three(model, result, summary, bands, crate::page::Three::Inline)
}

/// As [`trial_page_with`], with three.js carried as `three` says.
pub fn trial_page_three(
    model: &SubjectModel,
    result: &TrialResult,
    summary: &TrialSummary,
    bands: Option<&UncertaintyResult>,
    three: crate::page::Three<'_>,
) -> Result<String, String> {
    let rate = summary.rate_hz;
    let duration = match (result.time_s.first(), result.time_s.last()) {
        (Some(a), Some(b)) => b - a,
        _ => 0.0,
    };
    let mut kinds: Vec<(String, WarningKind)> = Vec::new();
    for w in &summary.warnings {
        if !kinds.iter().any(|(_, k)| *k == w.kind) {
            kinds.push((kind_name(w.kind), w.kind));
        }
    }
    // The warnings on this trial's clock: the summary lists the subject's calibration
    // warnings first, whose frames are the static trial's (unless it is this file).
    let on_clock: Vec<Warning> = summary
        .warnings
        .iter()
        .enumerate()
        .filter(|(i, w)| *i >= model.warnings.len() || w.file.as_deref() == Some(&summary.file))
        .map(|(_, w)| w.clone())
        .collect();
    let mut figs = Vec::new();
    let mut marked_all = Vec::new();
    let mut timelines = Vec::new();
    for arm in &result.arms {
        let marked = marked_spans(&on_clock, arm.side, rate, duration);
        let spans = plot_spans(&marked, &kinds, duration);
        let mut legend = Vec::new();
        for (name, k) in &kinds {
            if marked.iter().any(|m| m.kind == *name) {
                legend.push(LegendEntry::fill(name.clone(), kind_colour(*k), 0.22));
            }
        }
        figs.extend(figures(
            result,
            arm,
            &spans,
            &legend,
            summary.methods.load_axes,
            bands,
        )?);
        timelines.push((arm.side, marked.clone()));
        marked_all.extend(marked);
    }
    let views: Vec<_> = result
        .arms
        .iter()
        .filter_map(|arm| {
            arm_view(
                model,
                arm,
                format!(
                    "{} ({}, {})",
                    summary.subject,
                    side_name(arm.side),
                    result.name
                ),
                MAX_VIEW_FRAMES,
            )
            .ok()
        })
        .collect();

    let title = format!("{} — {}", result.name, summary.subject);
    let (head_three, ready) = if views.is_empty() {
        (crate::page::Three::None, "no-view")
    } else {
        (three, "loading")
    };
    let t0 = result.time_s.first().copied().unwrap_or(0.0);
    let spans_json = serde_json::to_string(&marked_all).unwrap_or_else(|_| "[]".into());
    let body = html! {
        (intro_html(&title, result, summary, duration))
        (quality_html(summary, &kinds))
        (contents_html(result, summary))
        @if let Some(u) = bands {
            (uncertainty_html(u, &result.name))
        }
        @for (side, marked) in &timelines {
            (timeline_html(*side, marked, &kinds, t0, duration))
        }
        @for f in &figs {
            figure id=(format!("fig-{}", f.id)) {
                (PreEscaped(&f.svg))
                figcaption { (f.caption) }
            }
            "\n"
        }
        script type="application/json" id="marked-spans" {
            (PreEscaped(spans_json.replace("</", "<\\/")))
        }
        "\n"
        (view_section(&views, t0))
        (methods_html(summary))
        (warnings_html(&summary.warnings))
    };
    let footer = html! {
        "Written by armdyn. The 3-D view uses three.js r170 (MIT licence, \
         Copyright © 2010-2024 three.js authors), "
        @match three {
            crate::page::Three::Shared(src) => {
                "loaded from the study's shared script " code { (src) }
            }
            _ => { "embedded in this page" }
        }
        "."
    };
    Ok(crate::page::document(
        &title, EXTRA_CSS, head_three, ready, body, footer,
    ))
}

/// The trial page's style, after the shared style sheet.
const EXTRA_CSS: &str = "\n.small{color:#555;font-size:.88em} h3{margin-top:22px}\
     \ntd.kind{white-space:nowrap} .wide{overflow-x:auto}\
     \n.timeline{max-width:1100px;margin:12px 0 20px} .tl-title{font-weight:600;margin-bottom:4px}\
     \n.tl-row{display:flex;align-items:center;margin:3px 0} .tl-kind{flex:0 0 150px;font-size:.88em}\
     \n.tl-track{position:relative;flex:1;height:16px;background:#f3f3f3} .tl-track span{position:absolute;top:0;bottom:0}\
     \n.tl-axis{background:none;height:18px;border-top:1px solid #999;font-size:.8em} .tl-axis span{transform:translateX(-50%);top:2px}\
     \n@media (max-width:600px){.tl-kind{flex-basis:96px}}";

/// The page's title and what the trial is: its file, frames, arms, load axes and outputs.
fn intro_html(title: &str, result: &TrialResult, summary: &TrialSummary, duration: f64) -> Markup {
    let arms: Vec<&str> = result.arms.iter().map(|a| side_name(a.side)).collect();
    let name = &result.name;
    html! {
        h1 { (title) }
        "\n"
        p {
            "Trial " code { (summary.file) } ": frames " (summary.first_frame) "–"
            (summary.last_frame) " as the file counts them (" (summary.frames) " frames at "
            (num(summary.rate_hz, 2)) " Hz, " (num(duration, 2)) " s), " (arms.join(", "))
            ". Net joint loads are those of the distal chain on the proximal segment ("
            (axes_phrase(summary.methods.load_axes))
            "). Every axis names its positive sense; angles follow the ISB signs (right arm, and \
             the mirrored left arm). All outputs: "
            code { (name) ".csv" } ", " code { (name) ".sto" } ", " code { (name) ".json" } "."
        }
        "\n"
    }
}

/// The warnings at a glance: warnings and notes counted apart, then per kind.
fn quality_html(summary: &TrialSummary, kinds: &[(String, WarningKind)]) -> Markup {
    let notes = summary
        .warnings
        .iter()
        .filter(|w| w.severity == armdyn::warning::Severity::Note)
        .count();
    let warned = summary.warnings.len() - notes;
    html! {
        p class="note" id="quality" {
            b { "Quality:" } " " (warned) " warning" @if warned != 1 { "s" }
            @match notes {
                0 => {}
                1 => { " and 1 note" }
                n => { " and " (n) " notes" }
            }
            @if !kinds.is_empty() {
                ":"
                @for (name, k) in kinds {
                    @let c = kind_colour(*k);
                    @let n = summary.warnings.iter().filter(|w| w.kind == *k).count();
                    " "
                    span class="swatch" style=(format!("background:rgb({},{},{})", c.0, c.1, c.2)) {}
                    (name) " × " (n)
                }
            }
            ". Warnings that name frames of this trial are drawn on its time axis, one lane per \
             kind, and shaded on the curves in their kind's colour (a one-frame warning at least \
             0.4 % of the trial wide; the static trial's are only listed); the list is "
            a href="#warnings" { "below" }
            "."
        }
        "\n"
    }
}

/// The page's contents, and the heading of its curves.
fn contents_html(result: &TrialResult, summary: &TrialSummary) -> Markup {
    let hand_load = result.arms.iter().find(|a| a.hand_load.is_some());
    let model = result.arms.iter().find(|a| a.generalized.is_some());
    html! {
        nav aria-label="Contents" {
            "Contents: " a href="#curves" { "curves" } " · "
            @if let Some(arm) = hand_load {
                a href=(format!("#fig-{}-hand-load", arm.side)) { "hand load" } " · "
            }
            @if let Some(arm) = model {
                a href=(format!("#fig-{}-model", arm.side)) { "model coordinates" } " · "
            }
            a href="#view3d" { "3-D view" } " · "
            a href="#methods" { "methods" } " · "
            a href="#sensor" { "sensor" } " · "
            a href="#warnings" { "warnings (" (summary.warnings.len()) ")" }
        }
        "\n"
        h2 id="curves" { "Curves" }
        "\n"
    }
}

/// The 3-D view of the trial's poses (`views`, the first frame at `t0` s on the file's
/// clock), or why there is none.
fn view_section(views: &[ViewTrial], t0: f64) -> Markup {
    html! {
        h2 id="view3d" { "3-D view" }
        "\n"
        @if views.is_empty() {
            p { "No 3-D view: the trial was analysed without its poses." }
            "\n"
        } @else {
            p {
                "The analysed poses, lab frame (a left arm mirrored to a right arm), at "
                (num(views[0].rate_hz, 1))
                " Hz. Grey: thorax and shoulder girdle; blue: upper arm, forearm, hand. At the \
                 shoulder: the humeral X axis (anterior, red) and Z axis (lateral, dark blue); the \
                 shoulder net force (black) and its component along the humeral Z axis, F_fe \
                 (magenta), 30 mm per N. Play runs the trial in real time; the slider picks a frame."
            }
            "\n"
            (crate::page::view_html(html! {}, views, t0, &view_json(views, Some(t0))))
        }
    }
}

/// What the Monte Carlo bands are, and the dominant source of each joint's spread.
fn uncertainty_html(u: &UncertaintyResult, name: &str) -> Markup {
    let s = &u.summary;
    let sources: Vec<&str> = s.sources.iter().map(|x| x.name()).collect();
    html! {
        p class="note" id="uncertainty" {
            b { "Uncertainty bands:" }
            " the load curves are shaded from the 2.5 % to the 97.5 % point of " (s.draws)
            " Monte Carlo draws (seed " (s.seed) ") of " (sources.join(", "))
            " (" code { (name) "_mc.csv" } ", " code { (name) "_mc.json" }
            "; docs/conventions.md §5.2). Per joint, the source whose draws alone spread the \
             anatomical moment most (" (s.decomposition_draws) " draws each):"
        }
        "\n"
        table {
            tr {
                th class="l" { "joint" }
                th class="l" { "moment spread dominated by" }
                th { "its SD (N·m)" }
                th { "all sources (N·m)" }
                th class="l" { "force spread dominated by" }
            }
            "\n"
            @for j in &s.joints {
                @let sd = j.moment_sd_nm.get(&j.dominant_moment).copied().unwrap_or(f64::NAN);
                (row(
                    format!("{} {}", j.side, j.joint),
                    &[
                        html! { (j.dominant_moment) },
                        html! { (num(sd, 3)) },
                        html! { (num(j.moment_sd_all_nm, 3)) },
                        html! { (j.dominant_force) },
                    ],
                ))
            }
        }
        "\n"
    }
}

/// The trial page as the trial run's extra output ([`armdyn::analyze::run::Page`]):
/// `<trial>.html` with the trial's Monte Carlo bands if any, written and committed with the
/// trial's other files.
pub fn page(
    model: &SubjectModel,
    result: &TrialResult,
    bands: Option<&UncertaintyResult>,
    summary: &TrialSummary,
) -> ExtraOutputs {
    page_three(model, result, bands, summary, crate::page::Three::Inline)
}

/// The trial page of a study's trial (`analyze --study`), written in `<dir>/<subject id>/`:
/// as [`page`], but loading three.js from the study's one shared script,
/// `<dir>/`[`crate::page::SHARED_SCRIPT`], instead of carrying its own copy.
pub fn study_page(
    model: &SubjectModel,
    result: &TrialResult,
    bands: Option<&UncertaintyResult>,
    summary: &TrialSummary,
) -> ExtraOutputs {
    let src = format!("../{}", crate::page::SHARED_SCRIPT);
    page_three(
        model,
        result,
        bands,
        summary,
        crate::page::Three::Shared(&src),
    )
}

/// The trial pages of a study's batch ([`armdyn_study::analyze_study_trials`]): each trial's
/// [`study_page`], and the shared script [`crate::page::SHARED_SCRIPT`] beside the subjects'
/// folders.
pub const STUDY_PAGES: armdyn_study::TrialPages = armdyn_study::TrialPages {
    page: study_page,
    script: crate::page::SHARED_SCRIPT,
    script_head: crate::page::SHARED_SCRIPT_HEAD,
    script_text: crate::page::shared_script,
};

fn page_three(
    model: &SubjectModel,
    result: &TrialResult,
    bands: Option<&UncertaintyResult>,
    summary: &TrialSummary,
    three: crate::page::Three<'_>,
) -> ExtraOutputs {
    let name = format!("{}.html", result.name);
    trial_page_three(model, result, summary, bands, three)
        .map(|page| vec![(name.clone(), page)])
        .map_err(|e| (name, format!("the trial page could not be drawn: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use armdyn::warning::FrameSpan;

    fn w(kind: WarningKind, first: usize, last: usize, side: Option<Side>) -> Warning {
        let mut w = Warning::new(kind, "x").frames(FrameSpan {
            first,
            last,
            start_s: first as f64 / 100.0,
            end_s: last as f64 / 100.0,
        });
        w.side = side;
        w
    }

    #[test]
    fn decimation_keeps_peaks_and_gaps_within_the_bound() {
        let n = 100_000;
        let x: Vec<f64> = (0..n).map(|k| k as f64 / 100.0).collect();
        let mut y: Vec<f64> = x.iter().map(|t| t.sin()).collect();
        y[12_345] = 7.0;
        y[54_321] = -9.0;
        for v in &mut y[70_000..70_500] {
            *v = f64::NAN;
        }
        let d = decimate(&x, &y, MAX_POINTS);
        assert!(d.len() <= MAX_POINTS + MAX_POINTS / 2, "{}", d.len());
        assert!(d.iter().any(|p| p == &(x[12_345], 7.0)));
        assert!(d.iter().any(|p| p == &(x[54_321], -9.0)));
        // The gap stays one: no finite point inside it, a break where it is.
        assert!(!d.iter().any(|p| p.0 > x[70_000] && p.0 < x[70_499]));
        let breaks = d
            .windows(2)
            .filter(|w| w[0].0.is_finite() && w[1].0.is_nan())
            .count();
        assert_eq!(breaks, 1);
        // x stays in order.
        assert!(
            d.windows(2)
                .all(|w| w[0].0.is_nan() || w[1].0.is_nan() || w[0].0 < w[1].0)
        );
        // Short series are kept whole.
        assert_eq!(decimate(&x[..50], &y[..50], MAX_POINTS).len(), 50);
    }

    #[test]
    fn spans_merge_per_kind_and_arm_and_stay_bounded() {
        let ws = vec![
            w(WarningKind::GapRigidFilled, 10, 20, Some(Side::Right)),
            w(WarningKind::GapRigidFilled, 21, 30, Some(Side::Right)),
            w(WarningKind::GapRigidFilled, 50, 60, Some(Side::Right)),
            w(WarningKind::GapRigidFilled, 10, 90, Some(Side::Left)),
            w(WarningKind::GimbalLock, 15, 15, None),
        ];
        let m = marked_spans(&ws, Side::Right, 100.0, 10.0);
        let gaps: Vec<_> = m.iter().filter(|s| s.kind == "gap-rigid-filled").collect();
        assert_eq!(gaps.len(), 2);
        assert_eq!((gaps[0].first, gaps[0].last, gaps[0].warnings), (10, 30, 2));
        assert_eq!((gaps[1].first, gaps[1].last), (50, 60));
        assert!(m.iter().any(|s| s.kind == "gimbal-lock" && s.first == 15));
        // A warning of three episodes is shaded over each, not over the frames between.
        let eps = Warning::from_episodes(
            WarningKind::GapCubicFilled,
            "RUA2 missing".into(),
            "filled",
            &[(10, 12), (40, 44), (90, 90)].map(|(a, b)| {
                (
                    FrameSpan {
                        first: a,
                        last: b,
                        start_s: a as f64 / 100.0,
                        end_s: b as f64 / 100.0,
                    },
                    String::new(),
                )
            }),
        )
        .unwrap();
        assert_eq!(eps.frames.map(|f| (f.first, f.last)), Some((10, 90)));
        let m = marked_spans(&[eps], Side::Right, 100.0, 1.0);
        let got: Vec<_> = m.iter().map(|s| (s.first, s.last, s.warnings)).collect();
        assert_eq!(got, [(10, 12, 1), (40, 44, 0), (90, 90, 0)]);
        // MAX_SPANS separate one-frame warnings stay apart; 10 000 of them, one every 3
        // frames, become at most MAX_SPANS intervals that still cover them all.
        let few: Vec<Warning> = (0..MAX_SPANS)
            .map(|k| w(WarningKind::LoadSpike, 10 * k, 10 * k, None))
            .collect();
        assert_eq!(
            marked_spans(&few, Side::Right, 100.0, 20.0).len(),
            MAX_SPANS
        );
        let many: Vec<Warning> = (0..10_000)
            .map(|k| w(WarningKind::LoadSpike, 3 * k, 3 * k, None))
            .collect();
        let m = marked_spans(&many, Side::Right, 100.0, 300.0);
        assert!(!m.is_empty() && m.len() <= MAX_SPANS, "{}", m.len());
        assert_eq!(m.iter().map(|s| s.warnings).sum::<usize>(), 10_000);
        assert_eq!(m[0].first, 0);
        assert_eq!(m.last().unwrap().last, 29_997);
    }

    #[test]
    fn warnings_merge_per_kind_file_and_frames() {
        let mut ws = vec![
            w(WarningKind::GapRigidFilled, 10, 20, Some(Side::Right)),
            w(WarningKind::GapRigidFilled, 10, 20, Some(Side::Right)),
            w(WarningKind::GapRigidFilled, 10, 21, Some(Side::Right)),
            w(WarningKind::GimbalLock, 10, 20, None),
            Warning::new(WarningKind::Bsp, "de-leva: a child"),
            Warning::new(WarningKind::Bsp, "de-leva: a child"),
            Warning::new(WarningKind::Bsp, "de-leva: another segment"),
        ];
        ws[1].message = "y".into();
        // The same kind and frames in another file is another line.
        let mut other = w(WarningKind::GapRigidFilled, 10, 20, Some(Side::Right));
        other.file = Some("static.c3d".into());
        ws.push(other);
        let m = merge_warnings(&ws);
        let got: Vec<_> = m
            .iter()
            .map(|m| {
                (
                    m.kind,
                    m.frames.map(|f| (f.first, f.last)),
                    m.count,
                    m.messages.len(),
                )
            })
            .collect();
        assert_eq!(
            got,
            [
                (WarningKind::GapRigidFilled, Some((10, 20)), 2, 2),
                (WarningKind::GapRigidFilled, Some((10, 21)), 1, 1),
                (WarningKind::GimbalLock, Some((10, 20)), 1, 1),
                (WarningKind::Bsp, None, 3, 2),
                (WarningKind::GapRigidFilled, Some((10, 20)), 1, 1),
            ]
        );
        assert_eq!(m.iter().map(|m| m.count).sum::<usize>(), ws.len());
        // In the page: one row per line, with the count.
        let h = warnings_html(&ws).into_string();
        assert_eq!(h.matches("<tr><td class=\"l kind\">").count(), 5);
        assert!(h.contains("<h2 id=\"warnings\">Warnings (8)</h2>"));
        assert!(h.contains("5 lines: warnings of one kind"));
        assert!(
            h.contains(
                "bsp</td><td class=\"l\">–</td><td>3</td>\
                 <td class=\"l\">de-leva: a child<br>de-leva: another segment</td>"
            ),
            "{h}"
        );
    }
}

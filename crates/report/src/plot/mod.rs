//! The plotting module: every SVG figure armdyn draws (plotters' SVG backend; text stays SVG
//! `<text>`, escaped by plotters; white background, light grid, the Okabe–Ito colour-blind-safe
//! palette) — the study's group curves here, the simulation's Figures 3 and 4 in
//! [`simulation`]. The core `armdyn` crate draws nothing and does not depend on plotters.
//!
//! One layout for every figure ([`render`]): a title, one legend strip for the entries the
//! panels share (so no panel repeats another's legend), then the panels on a grid. Text is
//! sized for the figure to stay readable when a page scales it down to about 850 px wide (a
//! 900 px window): with three 520 px panels a 20 px tick label is shown at about 11 px. Tick
//! labels carry the decimals their step needs, the same for every tick of an axis ("10", not
//! "10.0"; "0.05" beside "0.10"), never a negative zero, and never two alike.
//!
//! **Readable by rule** (each tested on the SVG text): a y axis spans at least its quantity's
//! minimum ([`Panel::min_span`]: 2° for angles, 1 N, 0.1 N·m, from the unit in the axis
//! description), so float noise is not drawn as a movement pattern; the y tick labels get the
//! room their longest label needs, so they never run into the axis description; a note sits
//! a few pixels clear of the line it labels, and notes that would overlap are moved apart.
//! Every SVG carries a `<title>` (the figure's title) and a `<desc>` (per panel its
//! [`Panel::summary`], or the y range drawn) for readers who cannot see it.

pub mod simulation;

use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Colour of the first group (Okabe–Ito blue).
pub const GROUP_A: RGBColor = RGBColor(0, 114, 178);
/// Colour of the second group (Okabe–Ito vermilion).
pub const GROUP_B: RGBColor = RGBColor(213, 94, 0);
/// Colour of thresholds.
pub const THRESHOLD: RGBColor = RGBColor(204, 0, 0);
/// Colour of the permutation test's threshold and clusters.
pub const PERMUTATION: RGBColor = RGBColor(90, 90, 90);

/// Font sizes as plotters takes them (it writes `size / 1.24` px into the SVG: a tick label
/// of 24 is 19.4 px). See the module docs for why these.
pub mod font {
    /// Figure title.
    pub const TITLE: u32 = 30;
    /// Panel caption.
    pub const CAPTION: u32 = 26;
    /// Tick labels.
    pub const TICK: u32 = 24;
    /// Axis descriptions.
    pub const AXIS: u32 = 24;
    /// Legend entries.
    pub const LEGEND: u32 = 24;
    /// Notes inside a panel, and a panel's own legend.
    pub const NOTE: u32 = 22;
}

/// The colour of group `i`.
pub fn group_colour(i: usize) -> RGBColor {
    if i == 0 { GROUP_A } else { GROUP_B }
}

/// A polyline; NaN points break it.
pub struct Line {
    /// Entry in the panel's own legend, if any (entries all panels share go in the figure's
    /// legend strip instead: see [`render`]).
    pub label: Option<String>,
    /// Colour.
    pub colour: RGBColor,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Stroke width, px.
    pub width: u32,
    /// Dashed.
    pub dashed: bool,
}

/// A filled band between two curves sampled at the same x (mean ± SD).
pub struct Band {
    /// Colour (drawn translucent).
    pub colour: RGBColor,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Lower curve.
    pub lower: Vec<f64>,
    /// Upper curve.
    pub upper: Vec<f64>,
}

/// A shaded x interval (a cluster).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Span {
    /// Start.
    pub start: f64,
    /// End.
    pub end: f64,
    /// Colour (drawn translucent).
    pub colour: RGBColor,
    /// The part of the panel's height it covers, from the top: 1 = the whole height, 0.06 a
    /// strip along the top.
    pub height: f64,
}

/// A text note at data coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Note {
    /// Where (data coordinates).
    pub x: f64,
    /// Where (data coordinates).
    pub y: f64,
    /// What.
    pub text: String,
    /// Colour.
    pub colour: RGBColor,
    /// Where the text sits on `x`.
    pub align: Align,
    /// The text sits above `y` (else below).
    pub above: bool,
}

/// Where a note's text sits on its `x`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// It starts there.
    Left,
    /// It is centred there.
    Centre,
    /// It ends there.
    Right,
}

/// One chart.
pub struct Panel {
    /// Caption.
    pub title: String,
    /// x-axis description.
    pub x_desc: String,
    /// y-axis description, with the sign of the axis ("aa angle (deg), + adduction").
    pub y_desc: String,
    /// Lines, drawn over the bands.
    pub lines: Vec<Line>,
    /// Bands.
    pub bands: Vec<Band>,
    /// Shaded x intervals (clusters), drawn first.
    pub spans: Vec<Span>,
    /// Text notes, drawn last.
    pub notes: Vec<Note>,
    /// Include y = 0 in the range.
    pub include_zero: bool,
    /// Extra room above the data, as a fraction of its range (for the panel's own legend).
    pub headroom: f64,
    /// The smallest y span drawn, in data units (centred on the data): [`Panel::new`] sets it
    /// from the unit in `y_desc` ([`min_span_of`]); 0 leaves the axis to the data.
    pub min_span: f64,
    /// What the panel shows in words, for the SVG's `<desc>` (the numbers a reader needs:
    /// group means' peaks, cluster ranges, p). `None`: its caption, axis and y range.
    pub summary: Option<String>,
}

/// The smallest y span for an axis described as `y_desc`: 2 for degrees `(deg)`, 1 for
/// newtons `(N)`, 0.1 for newton-metres `(N·m)`, else 0 (the data's own range).
pub fn min_span_of(y_desc: &str) -> f64 {
    if y_desc.contains("(deg)") || y_desc.contains("(°)") {
        2.0
    } else if y_desc.contains("(N·m)") || y_desc.contains("(Nm)") {
        0.1
    } else if y_desc.contains("(N)") {
        1.0
    } else {
        0.0
    }
}

impl Panel {
    /// An empty panel with a title and axis descriptions.
    pub fn new(
        title: impl Into<String>,
        x_desc: impl Into<String>,
        y_desc: impl Into<String>,
    ) -> Self {
        let y_desc = y_desc.into();
        Panel {
            title: title.into(),
            x_desc: x_desc.into(),
            min_span: min_span_of(&y_desc),
            summary: None,
            y_desc,
            lines: Vec::new(),
            bands: Vec::new(),
            spans: Vec::new(),
            notes: Vec::new(),
            include_zero: true,
            headroom: 0.0,
        }
    }
}

/// What a legend entry shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Swatch {
    /// A line.
    Line {
        /// Stroke width, px.
        width: u32,
        /// Dashed.
        dashed: bool,
    },
    /// A filled box (a band or a shaded interval), with its opacity.
    Fill(f64),
}

/// One entry of a figure's legend strip.
#[derive(Debug, Clone, PartialEq)]
pub struct LegendEntry {
    /// Text.
    pub label: String,
    /// Colour.
    pub colour: RGBColor,
    /// What it shows.
    pub swatch: Swatch,
}

impl LegendEntry {
    /// A solid line of width 2.
    pub fn line(label: impl Into<String>, colour: RGBColor) -> Self {
        LegendEntry {
            label: label.into(),
            colour,
            swatch: Swatch::Line {
                width: 3,
                dashed: false,
            },
        }
    }
    /// A dashed line.
    pub fn dashed(label: impl Into<String>, colour: RGBColor) -> Self {
        LegendEntry {
            label: label.into(),
            colour,
            swatch: Swatch::Line {
                width: 2,
                dashed: true,
            },
        }
    }
    /// A filled box.
    pub fn fill(label: impl Into<String>, colour: RGBColor, opacity: f64) -> Self {
        LegendEntry {
            label: label.into(),
            colour,
            swatch: Swatch::Fill(opacity),
        }
    }
}

/// The points `(x[k], y[k])` of a long series, at most `max_points` of them (at least 4):
/// the frames are cut into `max_points / 2` buckets and each gives its minimum and its maximum
/// in frame order, so that no peak is lost at any zoom a page shows; a bucket with a
/// non-finite value also gives a NaN point after them, so that a gap stays a gap. Series
/// no longer than `max_points` are returned whole.
pub fn decimate(x: &[f64], y: &[f64], max_points: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= max_points {
        return x.iter().copied().zip(y.iter().copied()).take(n).collect();
    }
    let buckets = (max_points / 2).max(2);
    let mut out = Vec::with_capacity(max_points + buckets);
    for b in 0..buckets {
        let (lo, hi) = (b * n / buckets, (b + 1) * n / buckets);
        let mut min: Option<usize> = None;
        let mut max: Option<usize> = None;
        let mut broken = false;
        for k in lo..hi {
            if !(x[k].is_finite() && y[k].is_finite()) {
                broken = true;
                continue;
            }
            if min.is_none_or(|m| y[k] < y[m]) {
                min = Some(k);
            }
            if max.is_none_or(|m| y[k] > y[m]) {
                max = Some(k);
            }
        }
        if let (Some(a), Some(b)) = (min, max) {
            let (a, b) = (a.min(b), a.max(b));
            out.push((x[a], y[a]));
            if b != a {
                out.push((x[b], y[b]));
            }
        }
        if broken {
            out.push((f64::NAN, f64::NAN));
        }
    }
    out
}

/// A band `lower[k] ≤ y ≤ upper[k]` at `x[k]` as at most `max_points` nodes (at least 4) that
/// enclose it: the frames are cut into `max_points / 2` buckets, each drawn from its first to
/// its last frame at the smallest lower and the largest upper value within it (an envelope, so
/// the band drawn is never narrower than the band); a bucket with a non-finite value ends the
/// run there, so that a gap stays a gap. Bands no longer than `max_points` are returned whole.
pub fn decimate_band(x: &[f64], lower: &[f64], upper: &[f64], max_points: usize) -> Band {
    let n = x.len().min(lower.len()).min(upper.len());
    let mut band = Band {
        colour: GROUP_A,
        x: Vec::new(),
        lower: Vec::new(),
        upper: Vec::new(),
    };
    let push = |b: &mut Band, x: f64, lo: f64, hi: f64| {
        b.x.push(x);
        b.lower.push(lo);
        b.upper.push(hi);
    };
    if n <= max_points {
        for k in 0..n {
            push(&mut band, x[k], lower[k], upper[k]);
        }
        return band;
    }
    let buckets = (max_points / 2).max(2);
    for b in 0..buckets {
        let (a, e) = (b * n / buckets, (b + 1) * n / buckets);
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        let mut first = None;
        let mut last = None;
        let mut broken = false;
        for k in a..e {
            if !(x[k].is_finite() && lower[k].is_finite() && upper[k].is_finite()) {
                broken = true;
                continue;
            }
            lo = lo.min(lower[k]);
            hi = hi.max(upper[k]);
            first.get_or_insert(x[k]);
            last = Some(x[k]);
        }
        if let (Some(f), Some(l)) = (first, last) {
            push(&mut band, f, lo, hi);
            if l != f {
                push(&mut band, l, lo, hi);
            }
        }
        if broken {
            push(&mut band, f64::NAN, f64::NAN, f64::NAN);
        }
    }
    band
}

fn runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![Vec::new()];
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            out.last_mut().expect("non-empty").push((x, y));
        } else if !out.last().expect("non-empty").is_empty() {
            out.push(Vec::new());
        }
    }
    out.retain(|r| !r.is_empty());
    out
}

fn bounds(p: &Panel) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    let mut add = |a: f64, b: f64| {
        if a.is_finite() && b.is_finite() {
            x = (x.0.min(a), x.1.max(a));
            y = (y.0.min(b), y.1.max(b));
        }
    };
    for l in &p.lines {
        for &(a, b) in &l.points {
            add(a, b);
        }
    }
    for b in &p.bands {
        for i in 0..b.x.len() {
            add(b.x[i], b.lower[i]);
            add(b.x[i], b.upper[i]);
        }
    }
    if p.include_zero && y.0.is_finite() {
        y = (y.0.min(0.0), y.1.max(0.0));
    }
    // The quantity's smallest span, centred on the data, from zero when the data start or
    // end there and zero is asked for.
    if y.0.is_finite() && y.1 - y.0 < p.min_span {
        let (span, mid) = (p.min_span, (y.0 + y.1) / 2.0);
        let (mut lo, mut hi) = (mid - span / 2.0, mid + span / 2.0);
        if p.include_zero && !(y.0 == 0.0 && y.1 == 0.0) {
            if y.0 >= 0.0 && lo < 0.0 {
                (lo, hi) = (0.0, span);
            } else if y.1 <= 0.0 && hi > 0.0 {
                (lo, hi) = (-span, 0.0);
            }
        }
        y = (lo, hi);
    }
    let pad = |r: (f64, f64), lo: f64, hi: f64| {
        if !r.0.is_finite() {
            return (0.0, 1.0);
        }
        let d = (r.1 - r.0).max(1e-6 * r.1.abs().max(1.0));
        (r.0 - lo * d, r.1 + hi * d)
    };
    (pad(x, 0.0, 0.0), pad(y, 0.06, 0.06 + p.headroom))
}

/// Tick labels per axis (plotters' default of about ten crowds large text).
const TICKS: usize = 6;

/// The px of a y label area beside its tick labels: plotters' tick mark and gap (about 15 px)
/// and the rotated axis description (its font's 1.2 em line, 23 px), with 14 px to spare.
const Y_DESC_ROOM: i32 = 52;

/// The decimals a tick label needs: those of the step between the ticks plotters puts on
/// `range` when asked for at most `ticks`.
pub fn tick_decimals(range: (f64, f64), ticks: usize) -> usize {
    let coord: RangedCoordf64 = (range.0..range.1).into();
    let k = coord.key_points(ticks);
    let step = k
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(f64::INFINITY, f64::min);
    if !step.is_finite() || step <= 0.0 {
        return 0;
    }
    (0..=9)
        .find(|&d| {
            let s = step * 10f64.powi(d as i32);
            (s - s.round()).abs() < 1e-6 * s.max(1.0)
        })
        .unwrap_or(9)
}

/// The y tick values plotters draws on `range` (at most [`TICKS`]) and the decimals that
/// label them all differently (those of the step, more if rounding makes two alike).
fn ticks_of(range: (f64, f64)) -> (Vec<f64>, usize) {
    let coord: RangedCoordf64 = (range.0..range.1).into();
    let k = coord.key_points(TICKS);
    let mut d = tick_decimals(range, TICKS);
    while d < 9 {
        let mut labels: Vec<String> = k.iter().map(|v| tick_label(*v, d)).collect();
        labels.sort();
        labels.dedup();
        if labels.len() == k.len() {
            break;
        }
        d += 1;
    }
    (k, d)
}

/// A tick label with `decimals` decimals, a typographic minus, and no negative zero.
pub fn tick_label(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        return s.trim_start_matches('-').to_string();
    }
    s.replacen('-', "\u{2212}", 1)
}

/// The px between a note and the point (line) it labels.
const NOTE_GAP: i32 = 6;

/// A text's box on the figure, px.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextBox {
    /// Left edge.
    pub left: i32,
    /// Top edge.
    pub top: i32,
    /// Right edge.
    pub right: i32,
    /// Bottom edge.
    pub bottom: i32,
}

impl TextBox {
    /// Whether the two boxes share any area.
    pub fn overlaps(&self, o: &TextBox) -> bool {
        self.left < o.right && o.left < self.right && self.top < o.bottom && o.top < self.bottom
    }
}

/// The height of a text line at `size` (plotters' size / 1.24 px, and 1.2 em).
fn text_height(size: u32) -> i32 {
    (1.2 * f64::from(size) / 1.24).round() as i32
}

/// Rough width of a text in px (the SVG backend cannot measure; sans-serif averages about
/// 0.55 em per character).
fn text_width(text: &str, size: u32) -> i32 {
    (0.55 * f64::from(size) / 1.24 * text.chars().count() as f64).round() as i32
}

/// Breaks `text` into lines no wider than `width` px at `size`, after a colon where one fits,
/// else between words.
fn wrap(text: &str, size: u32, width: i32) -> Vec<String> {
    if text_width(text, size) <= width {
        return vec![text.to_string()];
    }
    if let Some((a, b)) = text.split_once(": ")
        && text_width(a, size) <= width
        && text_width(b, size) <= width
    {
        return vec![format!("{a}:"), b.to_string()];
    }
    let mut lines: Vec<String> = Vec::new();
    for word in text.split(' ') {
        match lines.last_mut() {
            Some(l) if text_width(&format!("{l} {word}"), size) <= width => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// Lays out legend entries in rows no wider than `width`: per row the entries with their x.
fn legend_rows(entries: &[LegendEntry], width: i32) -> Vec<Vec<(i32, &LegendEntry)>> {
    let mut rows: Vec<Vec<(i32, &LegendEntry)>> = Vec::new();
    let (margin, swatch, gap) = (24, 36, 30);
    let mut x = margin;
    for e in entries {
        let w = swatch + text_width(&e.label, font::LEGEND);
        if rows.is_empty() || (x + w > width - margin && x > margin) {
            rows.push(Vec::new());
            x = margin;
        }
        rows.last_mut().expect("a row").push((x, e));
        x += w + gap;
    }
    rows
}

/// Height of the legend strip for `entries` in a figure `width` px wide.
fn legend_height(entries: &[LegendEntry], width: u32) -> u32 {
    if entries.is_empty() {
        0
    } else {
        legend_rows(entries, width as i32).len() as u32 * 32 + 8
    }
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    entries: &[LegendEntry],
) -> Result<(), String> {
    let width = area.dim_in_pixel().0 as i32;
    let rows = legend_rows(entries, width);
    // Centre each row.
    for (r, row) in rows.iter().enumerate() {
        let used = row
            .last()
            .map_or(0, |(x, e)| x + 36 + text_width(&e.label, font::LEGEND));
        let shift = ((width - used) / 2 - 24).max(0);
        let y = 4 + r as i32 * 32 + 16;
        for &(x, e) in row {
            let x = x + shift;
            match e.swatch {
                Swatch::Line { width, dashed } => {
                    let style = e.colour.stroke_width(width);
                    if dashed {
                        for k in 0..3 {
                            area.draw(&PathElement::new(
                                vec![(x + k * 10, y), (x + k * 10 + 6, y)],
                                style,
                            ))
                            .map_err(|e| e.to_string())?;
                        }
                    } else {
                        area.draw(&PathElement::new(vec![(x, y), (x + 28, y)], style))
                            .map_err(|e| e.to_string())?;
                    }
                }
                Swatch::Fill(opacity) => {
                    area.draw(&Rectangle::new(
                        [(x, y - 9), (x + 28, y + 9)],
                        e.colour.mix(opacity).filled(),
                    ))
                    .map_err(|e| e.to_string())?;
                }
            }
            area.draw_text(
                &e.label,
                &TextStyle::from(("sans-serif", font::LEGEND).into_font())
                    .pos(Pos::new(HPos::Left, VPos::Center)),
                (x + 36, y),
            )
            .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

/// Renders `panels` on a grid of `cols` columns into an SVG string: the title, the legend
/// strip (`legend`: what every panel shares), then the panels. A panel's lines that carry a
/// label get a legend inside that panel, in its emptiest corner.
pub fn render(
    title: &str,
    legend: &[LegendEntry],
    panels: &[Panel],
    cols: usize,
    panel_size: (u32, u32),
) -> Result<String, String> {
    let cols = cols.max(1).min(panels.len().max(1));
    let rows = panels.len().div_ceil(cols).max(1);
    let width = panel_size.0 * cols as u32;
    let strip = legend_height(legend, width);
    let title_lines = wrap(title, font::TITLE, width as i32 - 40);
    let title_height = 12 + 36 * title_lines.len() as u32;
    let size = (width, panel_size.1 * rows as u32 + title_height + strip);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (title_area, root) = root.split_vertically(title_height);
        for (i, line) in title_lines.iter().enumerate() {
            title_area
                .draw_text(
                    line,
                    &TextStyle::from(("sans-serif", font::TITLE).into_font())
                        .pos(Pos::new(HPos::Center, VPos::Top)),
                    (width as i32 / 2, 8 + 36 * i as i32),
                )
                .map_err(|e| e.to_string())?;
        }
        let (strip_area, grid) = root.split_vertically(strip);
        if !legend.is_empty() {
            draw_legend(&strip_area, legend)?;
        }
        let areas = grid.split_evenly((rows, cols));
        for (area, p) in areas.iter().zip(panels) {
            draw_panel(area, p)?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(describe(svg, title, &description(panels)))
}

/// The text alternative of `panels`: per panel its [`Panel::summary`], or its caption, axis
/// and the range of its lines.
pub fn description(panels: &[Panel]) -> String {
    panels
        .iter()
        .map(|p| {
            if let Some(s) = &p.summary {
                return format!("{}: {s}", p.title);
            }
            let ys = p
                .lines
                .iter()
                .flat_map(|l| &l.points)
                .map(|q| q.1)
                .filter(|v| v.is_finite());
            let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            if lo.is_finite() {
                format!("{}: {} from {} to {}", p.title, p.y_desc, sig(lo), sig(hi))
            } else {
                format!("{}: {}, no data", p.title, p.y_desc)
            }
        })
        .collect::<Vec<_>>()
        .join(". ")
}

/// A number for a description: 3 significant digits, a typographic minus.
pub fn sig(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v.is_finite() {
            "0".into()
        } else {
            "–".into()
        };
    }
    let d = (2 - v.abs().log10().floor() as i32).clamp(0, 9) as usize;
    tick_label(v, d)
}

/// `svg` with a `<title>` and a `<desc>` first inside its root element (escaped), and
/// `role="img"`, so that screen readers announce the figure by them.
pub fn describe(svg: String, title: &str, desc: &str) -> String {
    let e = |t: &str| {
        t.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
    };
    let Some(open) = svg.find("<svg") else {
        return svg;
    };
    let Some(end) = svg[open..].find('>').map(|k| open + k) else {
        return svg;
    };
    let mut out = String::with_capacity(svg.len() + desc.len() + title.len() + 64);
    out.push_str(&svg[..end]);
    out.push_str(" role=\"img\">");
    out.push_str(&format!(
        "\n<title>{}</title>\n<desc>{}</desc>",
        e(title),
        e(desc)
    ));
    out.push_str(&svg[end + 1..]);
    out
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    p: &Panel,
) -> Result<(), String> {
    let ((x0, x1), (y0, y1)) = bounds(p);
    let (_, dx) = ticks_of((x0, x1));
    let (yticks, dy) = ticks_of((y0, y1));
    // The y label area holds the longest tick label, the tick mark and the axis description
    // beside it (the description's line is about 1.2 em high), so that they never overlap.
    let longest = yticks
        .iter()
        .map(|v| text_width(&tick_label(*v, dy), font::TICK))
        .max()
        .unwrap_or(0);
    // The caption in its own strip, with room below it for the top tick label (centred on
    // the plot's top edge, it reaches half a line above it).
    // A caption wider than the panel is set smaller (down to 18).
    let width = area.dim_in_pixel().0 as i32;
    let caption_size = (18..=font::CAPTION)
        .rev()
        .find(|&s| text_width(&p.title, s) <= width - 16)
        .unwrap_or(18);
    let caption_h = 12 + text_height(font::CAPTION) + text_height(font::TICK) / 2 + 6;
    let (cap, area) = area.split_vertically(caption_h as u32);
    cap.draw_text(
        &p.title,
        &TextStyle::from(("sans-serif", caption_size).into_font())
            .pos(Pos::new(HPos::Center, VPos::Top)),
        (cap.dim_in_pixel().0 as i32 / 2, 12),
    )
    .map_err(|e| e.to_string())?;
    let area = &area;
    // The y-axis description runs along the plot's height: one too long for it goes on two
    // lines (after its comma: "F_fe (N)," / "+ along lateral Z"), and is set smaller only if
    // even those do not fit (down to 16), so that it stays beside the plot, clear of the
    // caption.
    let plot_h = area.dim_in_pixel().1 as i32 - 70 - 12;
    let fits = |lines: &[&str], size: u32| lines.iter().all(|l| text_width(l, size) <= plot_h - 8);
    let whole = [p.y_desc.as_str()];
    let split: Vec<&str> = match p.y_desc.split_once(", ") {
        Some((a, b)) => vec![a, b],
        None => vec![p.y_desc.as_str()],
    };
    let (y_lines, axis_size): (Vec<String>, u32) = if fits(&whole, font::AXIS) {
        (vec![p.y_desc.clone()], font::AXIS)
    } else {
        let size = (16..=font::AXIS)
            .rev()
            .find(|&s| fits(&split, s))
            .unwrap_or(16);
        let mut lines: Vec<String> = split.iter().map(|l| l.to_string()).collect();
        if lines.len() == 2 {
            lines[0].push(',');
        }
        (lines, size)
    };
    let desc_h = text_height(axis_size);
    let y_area = (longest + Y_DESC_ROOM + desc_h * (y_lines.len() as i32 - 1)).max(70) as u32;
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .margin_top(0)
        .margin_right(22)
        .x_label_area_size(70)
        .y_label_area_size(y_area)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    // The y description, turned a quarter, centred on the plot's height.
    {
        let base = area.get_base_pixel();
        let (_, ys) = chart.plotting_area().get_pixel_range();
        let mid = (ys.start + ys.end) / 2 - base.1;
        let style = TextStyle::from(("sans-serif", axis_size).into_font())
            .transform(FontTransform::Rotate270)
            .pos(Pos::new(HPos::Center, VPos::Top));
        for (i, line) in y_lines.iter().enumerate() {
            area.draw_text(line, &style, (12 + i as i32 * desc_h, mid))
                .map_err(|e| e.to_string())?;
        }
    }
    let xf = move |v: &f64| tick_label(*v, dx);
    let yf = move |v: &f64| tick_label(*v, dy);
    chart
        .configure_mesh()
        .x_labels(TICKS)
        .y_labels(TICKS)
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .label_style(("sans-serif", font::TICK))
        .axis_desc_style(("sans-serif", font::AXIS))
        .x_desc(p.x_desc.as_str())
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(|e| e.to_string())?;
    for s in &p.spans {
        let top = y1 - s.height.clamp(0.0, 1.0) * (y1 - y0);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(s.start, top), (s.end, y1)],
                s.colour
                    .mix(if s.height < 1.0 { 0.7 } else { 0.22 })
                    .filled(),
            )))
            .map_err(|e| e.to_string())?;
    }
    for band in &p.bands {
        // One polygon per run of finite nodes.
        let mut run: Vec<(f64, f64, f64)> = Vec::new();
        let mut polys = Vec::new();
        let pts = (0..band.x.len()).map(|i| (band.x[i], band.lower[i], band.upper[i]));
        for q in pts.chain(std::iter::once((f64::NAN, 0.0, 0.0))) {
            if q.0.is_finite() && q.1.is_finite() && q.2.is_finite() {
                run.push(q);
            } else if !run.is_empty() {
                let mut poly: Vec<(f64, f64)> = run.iter().map(|r| (r.0, r.2)).collect();
                poly.extend(run.iter().rev().map(|r| (r.0, r.1)));
                polys.push(poly);
                run.clear();
            }
        }
        chart
            .draw_series(
                polys
                    .into_iter()
                    .map(|poly| Polygon::new(poly, band.colour.mix(0.22).filled())),
            )
            .map_err(|e| e.to_string())?;
    }
    let mut labelled = false;
    for l in &p.lines {
        let c = l.colour;
        let w = l.width;
        let style = c.stroke_width(w);
        for (i, r) in runs(&l.points).into_iter().enumerate() {
            let anno = if l.dashed {
                chart
                    .draw_series(DashedLineSeries::new(r, 8, 5, style))
                    .map_err(|e| e.to_string())?
            } else {
                chart
                    .draw_series(LineSeries::new(r, style))
                    .map_err(|e| e.to_string())?
            };
            if let (0, Some(label)) = (i, &l.label) {
                labelled = true;
                let dashed = l.dashed;
                anno.label(label.as_str()).legend(move |(x, y)| {
                    let style = c.stroke_width(w.max(2));
                    // A dashed line's swatch is dashed too.
                    let (a, b) = if dashed { (9, 15) } else { (24, 24) };
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (a, 0)], style)
                        + PathElement::new(vec![(b, 0), (24, 0)], style)
                });
            }
        }
    }
    // Notes: a gap of NOTE_GAP px from the point they label (a threshold line), and moved
    // further out, away from it, while they would overlap a note already placed.
    let base = area.get_base_pixel();
    let mut placed: Vec<TextBox> = Vec::new();
    for n in &p.notes {
        let h = match n.align {
            Align::Left => HPos::Left,
            Align::Centre => HPos::Center,
            Align::Right => HPos::Right,
        };
        let (px, py) = chart.backend_coord(&(n.x, n.y));
        let (px, py) = (px - base.0, py - base.1);
        let w = text_width(&n.text, font::NOTE);
        let ht = text_height(font::NOTE);
        let left = match n.align {
            Align::Left => px,
            Align::Centre => px - w / 2,
            Align::Right => px - w,
        };
        let mut top = if n.above {
            py - NOTE_GAP - ht
        } else {
            py + NOTE_GAP
        };
        // Inside the plotting area.
        let (plot_top, plot_bottom) = (
            chart.backend_coord(&(x0, y1)).1 - base.1,
            chart.backend_coord(&(x0, y0)).1 - base.1,
        );
        top = top.clamp(plot_top, (plot_bottom - ht).max(plot_top));
        for _ in 0..20 {
            let b = TextBox {
                left,
                top,
                right: left + w,
                bottom: top + ht,
            };
            match placed.iter().find(|o| o.overlaps(&b)) {
                Some(o) if n.above => top = o.top - ht - 2,
                Some(o) => top = o.bottom + 2,
                None => break,
            }
        }
        placed.push(TextBox {
            left,
            top,
            right: left + w,
            bottom: top + ht,
        });
        area.draw_text(
            &n.text,
            &TextStyle::from(("sans-serif", font::NOTE).into_font())
                .color(&n.colour)
                .pos(Pos::new(h, VPos::Top)),
            (px, top),
        )
        .map_err(|e| e.to_string())?;
    }
    if labelled {
        // The panel's own legend goes to its emptiest corner.
        let (xm, ym) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        let count = |right: bool, upper: bool| {
            p.lines
                .iter()
                .flat_map(|l| &l.points)
                .filter(|(x, y)| (*x > xm) == right && (*y > ym) == upper)
                .count()
        };
        let mut corners = vec![
            (count(false, true), SeriesLabelPosition::UpperLeft),
            (count(true, true), SeriesLabelPosition::UpperRight),
        ];
        // A panel with headroom keeps it for its legend.
        if p.headroom == 0.0 {
            corners.push((count(false, false), SeriesLabelPosition::LowerLeft));
            corners.push((count(true, false), SeriesLabelPosition::LowerRight));
        }
        let position = corners
            .into_iter()
            .min_by_key(|c| c.0)
            .map_or(SeriesLabelPosition::UpperRight, |c| c.1);
        chart
            .configure_series_labels()
            .position(position)
            .background_style(WHITE.mix(0.88))
            .border_style(RGBColor(180, 180, 180))
            .label_font(("sans-serif", font::NOTE))
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

pub mod svg_text {
    //! The `<text>` elements of an SVG plotters wrote, with their boxes estimated as the
    //! figures are laid out (0.55 em per character, 1.2 em high): what the figure rules are
    //! checked on (no label box overlapping another, distinct ticks).
    use super::TextBox;

    /// One `<text>`.
    #[derive(Debug, Clone)]
    pub struct SvgText {
        /// Its content (as written: escaped).
        pub text: String,
        /// Font size, px.
        pub size: f64,
        /// `start`, `middle` or `end`.
        pub anchor: String,
        /// Rotated (the y-axis description).
        pub rotated: bool,
        /// Its box, px.
        pub bbox: TextBox,
        /// Its fill colour.
        pub fill: String,
    }

    fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
        let key = format!(" {name}=\"");
        let at = tag.find(&key)? + key.len();
        Some(&tag[at..at + tag[at..].find('"')?])
    }

    /// Every `<text>` of `svg`.
    pub fn texts(svg: &str) -> Vec<SvgText> {
        let mut out = Vec::new();
        let mut rest = svg;
        while let Some(k) = rest.find("<text") {
            rest = &rest[k..];
            let close = rest.find('>').expect("a text tag ends");
            let tag = &rest[..close];
            let end = rest.find("</text>").expect("a text element ends");
            let text = rest[close + 1..end].trim().to_string();
            rest = &rest[end..];
            let num = |n: &str| attr(tag, n).and_then(|v| v.parse::<f64>().ok());
            let (x, y) = (num("x").unwrap_or(0.0), num("y").unwrap_or(0.0));
            let size = num("font-size").unwrap_or(16.0);
            let anchor = attr(tag, "text-anchor").unwrap_or("start").to_string();
            let rotated = attr(tag, "transform").is_some_and(|t| t.contains("rotate"));
            let w = 0.55
                * size
                * text
                    .replace("&amp;", "&")
                    .replace("&lt;", "<")
                    .replace("&gt;", ">")
                    .chars()
                    .count() as f64;
            let h = 1.2 * size;
            // plotters' dy: 0.76em puts the top at y, 0.5ex centres, −0.5ex or none: baseline.
            let dy = attr(tag, "dy").unwrap_or("");
            let top = if dy.starts_with("0.76em") {
                y
            } else if dy.starts_with("0.5ex") {
                y - 0.65 * size
            } else if dy.starts_with("-0.5ex") {
                y - 1.15 * size
            } else {
                y - 0.9 * size
            };
            let left = match anchor.as_str() {
                "middle" => x - w / 2.0,
                "end" => x - w,
                _ => x,
            };
            let bbox = if rotated {
                // Turned a quarter about (x, y), centred there along y; its line (below y
                // before the turn, by dy = 0.76em) to the right of x.
                TextBox {
                    left: x as i32,
                    top: (y - w / 2.0) as i32,
                    right: (x + h) as i32,
                    bottom: (y + w / 2.0) as i32,
                }
            } else {
                TextBox {
                    left: left as i32,
                    top: top as i32,
                    right: (left + w) as i32,
                    bottom: (top + h) as i32,
                }
            };
            out.push(SvgText {
                text,
                size,
                anchor,
                rotated,
                bbox,
                fill: attr(tag, "fill").unwrap_or("").to_string(),
            });
        }
        out
    }

    /// The pairs of texts whose boxes overlap, each with its box.
    pub fn overlaps(texts: &[SvgText]) -> Vec<String> {
        let mut v = Vec::new();
        for (i, a) in texts.iter().enumerate() {
            for b in &texts[i + 1..] {
                if a.bbox.overlaps(&b.bbox) {
                    v.push(format!(
                        "{:?} {:?} / {:?} {:?}",
                        a.text, a.bbox, b.text, b.bbox
                    ));
                }
            }
        }
        v
    }

    /// The y tick labels: right-aligned, not rotated, at the tick font's size.
    pub fn y_ticks(svg: &str) -> Vec<String> {
        let px = f64::from(super::font::TICK) / 1.24;
        texts(svg)
            .into_iter()
            .filter(|t| t.anchor == "end" && !t.rotated && (t.size - px).abs() < 0.01)
            .map(|t| t.text)
            .collect()
    }

    /// The y tick labels per panel: grouped by their x, split where the gap between two
    /// ticks is more than 1.5 times the smallest (the next panel down).
    pub fn y_ticks_per_panel(svg: &str) -> Vec<Vec<String>> {
        let px = f64::from(super::font::TICK) / 1.24;
        let mut ticks: Vec<(i32, i32, String)> = texts(svg)
            .into_iter()
            .filter(|t| t.anchor == "end" && !t.rotated && (t.size - px).abs() < 0.01)
            .map(|t| (t.bbox.right, t.bbox.top, t.text))
            .collect();
        ticks.sort();
        let mut out: Vec<Vec<String>> = Vec::new();
        let mut i = 0;
        while i < ticks.len() {
            let x = ticks[i].0;
            let col: Vec<&(i32, i32, String)> =
                ticks[i..].iter().take_while(|t| t.0 == x).collect();
            i += col.len();
            let min_gap = col.windows(2).map(|w| w[1].1 - w[0].1).min().unwrap_or(0);
            let mut panel = vec![col[0].2.clone()];
            for w in col.windows(2) {
                if w[1].1 - w[0].1 > min_gap * 3 / 2 {
                    out.push(std::mem::take(&mut panel));
                }
                panel.push(w[1].2.clone());
            }
            out.push(panel);
        }
        out
    }

    /// A tick label's value (a typographic minus read as `-`).
    pub fn value(label: &str) -> f64 {
        label.replace('\u{2212}', "-").parse().expect("a number")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_lines_bands_spans_notes_and_the_legend_strip() {
        let x: Vec<f64> = (0..101).map(|i| i as f64).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|&v| {
                if (40.0..45.0).contains(&v) {
                    f64::NAN
                } else {
                    v.sin()
                }
            })
            .collect();
        let mut panel = Panel::new("a <b> & c", "movement (%)", "t");
        panel.lines.push(Line {
            label: Some("group <1>".into()),
            colour: GROUP_A,
            points: x.iter().copied().zip(y.iter().copied()).collect(),
            width: 2,
            dashed: false,
        });
        panel.bands.push(Band {
            colour: GROUP_B,
            x: x.clone(),
            lower: y.iter().map(|v| v - 0.2).collect(),
            upper: y.iter().map(|v| v + 0.2).collect(),
        });
        panel.spans.push(Span {
            start: 10.0,
            end: 20.0,
            colour: PERMUTATION,
            height: 1.0,
        });
        panel.notes.push(Note {
            x: 15.0,
            y: 0.5,
            text: "p < 0.0001".into(),
            colour: THRESHOLD,
            align: Align::Left,
            above: true,
        });
        let legend = [LegendEntry::line("shared <entry>", GROUP_A)];
        let svg = render("title", &legend, &[panel], 3, (400, 300)).unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("a &lt;b&gt; &amp; c"), "text is escaped");
        assert!(svg.contains("group &lt;1&gt;"));
        assert!(svg.contains("shared &lt;entry&gt;"));
        assert!(svg.contains("p &lt; 0.0001"));
        assert!(
            svg.matches("<polygon").count() >= 2,
            "one band polygon per finite run"
        );
        assert!(
            svg.matches("<polyline").count() >= 2,
            "the line is split at the gap"
        );
        // Tick labels: no "10.0", no negative zero; text at the sizes of `font`.
        assert!(
            !svg.contains("\n10.0\n") && !svg.contains("\n-0") && !svg.contains("\n\u{2212}0\n")
        );
        assert!(
            svg.contains("\n20\n") && svg.contains("\n100\n"),
            "integer ticks on 0–100"
        );
        let px = |size: u32| format!("font-size=\"{}", f64::from(size) / 1.24);
        assert!(
            svg.contains(&px(font::TICK)),
            "tick labels at {}",
            font::TICK
        );
    }

    /// The decimated band encloses every frame's band, keeps its gaps and its size bound.
    #[test]
    fn a_decimated_band_encloses_the_band() {
        let n = 10_000;
        let x: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
        let mid: Vec<f64> = x.iter().map(|t| (3.0 * t).sin() * 10.0).collect();
        let mut lower: Vec<f64> = mid.iter().map(|m| m - 1.0 - (m / 7.0).cos()).collect();
        let upper: Vec<f64> = mid.iter().map(|m| m + 0.5).collect();
        lower[5_000] = f64::NAN;
        let b = decimate_band(&x, &lower, &upper, 400);
        assert!(b.x.len() <= 400 + 200, "{}", b.x.len());
        assert_eq!(b.x.iter().filter(|v| v.is_nan()).count(), 1, "one gap");
        // Every frame's band lies within the drawn band at its time: the drawn nodes are the
        // bucket's first and last frames, so a frame between them is inside a flat segment.
        for k in (0..n).filter(|&k| k != 5_000) {
            let i =
                b.x.iter()
                    .rposition(|&t| t <= x[k])
                    .expect("a node at or before the frame");
            assert!(
                b.lower[i] <= lower[k] && b.upper[i] >= upper[k],
                "frame {k}"
            );
        }
        // A short band is kept whole.
        let s = decimate_band(&x[..10], &lower[..10], &upper[..10], 400);
        assert_eq!(s.lower, lower[..10].to_vec());
    }

    fn flat_panel(y_desc: &str, y: f64, noise: f64) -> Panel {
        let mut p = Panel::new("flat", "time (s)", y_desc);
        p.include_zero = false;
        p.lines.push(Line {
            label: None,
            colour: GROUP_A,
            points: (0..101)
                .map(|i| (i as f64, y + noise * (i as f64 * 0.3).sin()))
                .collect(),
            width: 2,
            dashed: false,
        });
        p
    }

    /// A constant angle with float noise (1e-5°) is drawn on a 2° axis, not as a wave on an
    /// axis of 0.00006…−0.00004; a force on at least 1 N, a moment on 0.1 N·m; the tick
    /// labels are all different (no "0", "0", "0"). A unitless axis keeps the data's range.
    #[test]
    fn axes_span_their_quantity_minimum_with_distinct_ticks() {
        use svg_text::{value, y_ticks};
        for (desc, min, y) in [
            ("fe angle (deg), + flexion", 2.0, 0.0),
            ("fe angle (deg), + flexion", 2.0, 37.0),
            ("F_fe (N), + along lateral Z", 1.0, -3.0),
            ("M_fe (N·m), + about lateral Z", 0.1, 0.5),
        ] {
            let svg = render("t", &[], &[flat_panel(desc, y, 1e-5)], 1, (460, 420)).unwrap();
            let ticks = y_ticks(&svg);
            assert!(ticks.len() >= 3, "{desc}: {ticks:?}");
            let mut d = ticks.clone();
            d.sort();
            d.dedup();
            assert_eq!(d.len(), ticks.len(), "{desc}: repeated ticks {ticks:?}");
            let v: Vec<f64> = ticks.iter().map(|t| value(t)).collect();
            let (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(*x), b.max(*x))
                });
            // The ticks span most of the axis: the axis spans at least the minimum.
            assert!(hi - lo >= 0.5 * min - 1e-12, "{desc}: {ticks:?}");
            assert!(lo <= y && y <= hi, "{desc}: the data {y} inside {ticks:?}");
            assert!(
                ticks.iter().all(|t| t.len() <= 6),
                "{desc}: no float-noise labels {ticks:?}"
            );
        }
        // The rule is a minimum: a wide range is drawn as it is.
        let svg = render(
            "t",
            &[],
            &[flat_panel("fe angle (deg)", 0.0, 60.0)],
            1,
            (460, 420),
        )
        .unwrap();
        let v: Vec<f64> = y_ticks(&svg).iter().map(|t| value(t)).collect();
        assert!(
            v.iter().any(|x| *x <= -40.0) && v.iter().any(|x| *x >= 40.0),
            "{v:?}"
        );
        // Unitless (SPM{t}): the data's own range.
        let svg = render("t", &[], &[flat_panel("SPM{t}", 0.0, 1e-3)], 1, (460, 420)).unwrap();
        let v: Vec<f64> = y_ticks(&svg).iter().map(|t| value(t)).collect();
        assert!(v.iter().all(|x| x.abs() < 0.01), "{v:?}");
        assert_eq!(min_span_of("x (deg)"), 2.0);
        assert_eq!(min_span_of("x (N)"), 1.0);
        assert_eq!(min_span_of("x (N·m)"), 0.1);
        assert_eq!(min_span_of("SPM{t}"), 0.0);
    }

    /// Ticks that plotters would label alike at the step's decimals get more decimals.
    #[test]
    fn tick_labels_are_never_repeated() {
        for range in [(0.0, 1e-7), (1e6, 1e6 + 0.5), (-0.003, 0.004), (0.0, 100.0)] {
            let (k, d) = ticks_of(range);
            let mut labels: Vec<String> = k.iter().map(|v| tick_label(*v, d)).collect();
            let n = labels.len();
            labels.sort();
            labels.dedup();
            assert_eq!(labels.len(), n, "{range:?}: {labels:?}");
        }
    }

    /// Long negative tick labels, an axis description, threshold labels and cluster p-values
    /// near the threshold lines, two panels and a legend strip: no text box overlaps another,
    /// and no note straddles the line it labels.
    #[test]
    fn no_label_box_overlaps_another() {
        let t: Vec<(f64, f64)> = (0..101)
            .map(|i| (i as f64, -12345.5 * (i as f64 * 0.05).sin()))
            .collect();
        let mut panels = Vec::new();
        for k in 0..2 {
            let mut p = Panel::new(
                format!("panel {k}"),
                "movement (%)",
                "SPM{t} (RFT), + affected > healthy",
            );
            p.headroom = 0.12;
            p.lines.push(Line {
                label: None,
                colour: GROUP_A,
                points: t.clone(),
                width: 2,
                dashed: false,
            });
            for sign in [1.0, -1.0] {
                p.lines.push(Line {
                    label: None,
                    colour: THRESHOLD,
                    points: vec![(0.0, sign * 6000.0), (100.0, sign * 6000.0)],
                    width: 2,
                    dashed: true,
                });
            }
            // A threshold label and two cluster p's at the same place: they must be moved
            // apart, and each kept off the line.
            for (x, text, above) in [
                (1.0, "t* = 6000.00", true),
                (2.0, "p < 0.001", true),
                (3.0, "p = 0.029", true),
                (50.0, "p = 0.029", false),
            ] {
                p.notes.push(Note {
                    x,
                    y: if above { 6000.0 } else { -6000.0 },
                    text: text.into(),
                    colour: THRESHOLD,
                    align: Align::Left,
                    above,
                });
            }
            panels.push(p);
        }
        let legend = [
            LegendEntry::line("SPM{t}", GROUP_A),
            LegendEntry::dashed("RFT threshold ±t*", THRESHOLD),
        ];
        let svg = render("A figure", &legend, &panels, 2, (460, 420)).unwrap();
        let texts = svg_text::texts(&svg);
        assert!(
            texts.iter().any(|t| t.text == "\u{2212}10000"),
            "long negative ticks: {:?}",
            svg_text::y_ticks(&svg)
        );
        let bad = svg_text::overlaps(&texts);
        assert!(bad.is_empty(), "overlapping labels: {bad:?}");
        // The threshold lines' pixel heights, from their dashes (horizontal polylines in the
        // threshold's colour).
        let red = "#CC0000";
        let mut lines_y: Vec<i32> = Vec::new();
        for l in svg.split("<polyline").skip(1) {
            let tag = &l[..l.find("/>").unwrap_or(l.len())];
            if !tag.contains(red) {
                continue;
            }
            let pts = tag
                .split("points=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap();
            let ys: Vec<i32> = pts
                .split_whitespace()
                .map(|p| p.split(',').nth(1).unwrap().parse::<f64>().unwrap() as i32)
                .collect();
            if ys.windows(2).all(|w| w[0] == w[1]) {
                lines_y.push(ys[0]);
            }
        }
        assert!(!lines_y.is_empty());
        for n in texts.iter().filter(|t| t.fill == red) {
            for &y in &lines_y {
                assert!(
                    !(n.bbox.top <= y && y <= n.bbox.bottom),
                    "{} ({:?}) straddles the line at y = {y}",
                    n.text,
                    n.bbox
                );
            }
        }
    }

    /// Every figure has a `<title>` and a `<desc>`: the panel's summary when it has one, else
    /// its axis and the range of its lines.
    #[test]
    fn figures_carry_a_title_and_a_description() {
        let mut a = flat_panel("fe angle (deg), + flexion", 10.0, 5.0);
        a.title = "shoulder <fe>".into();
        let mut b = flat_panel("F_fe (N)", 0.0, 1.0);
        b.summary = Some("healthy mean peaks at 2.1 N at 40 %".into());
        let svg = render("Angles & forces", &[], &[a, b], 2, (460, 420)).unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("role=\"img\""));
        assert!(
            svg.contains("<title>Angles &amp; forces</title>"),
            "{}",
            &svg[..400]
        );
        let desc = &svg[svg.find("<desc>").unwrap()..svg.find("</desc>").unwrap()];
        assert!(
            desc.contains("shoulder &lt;fe&gt;: fe angle (deg), + flexion from 5.0")
                && desc.contains(" to 15.0."),
            "{desc}"
        );
        assert!(
            desc.contains("flat: healthy mean peaks at 2.1 N at 40 %"),
            "{desc}"
        );
        // One of each, inside the root element.
        assert_eq!(svg.matches("<title>").count(), 1);
        assert!(svg.find("<title>").unwrap() < svg.find("<rect").unwrap_or(usize::MAX));
    }

    #[test]
    fn long_titles_wrap() {
        let t = "Shoulder abduction 0° → 120° → 0° in 4 s at internal rotation (IRO) 0–40°: \
                 shoulder net force in humeral axes (right arm)";
        let lines = wrap(t, font::TITLE, 1340);
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert!(lines[0].ends_with("0–40°:"), "{lines:?}");
        assert_eq!(wrap("short", font::TITLE, 1340), vec!["short".to_string()]);
        let words = wrap("a b c d e f g h", font::TITLE, 60);
        assert!(
            words.len() > 1
                && words
                    .iter()
                    .all(|l| text_width(l, font::TITLE) <= 60 || !l.contains(' '))
        );
    }

    #[test]
    fn tick_labels_carry_the_decimals_of_their_step() {
        assert_eq!(tick_decimals((0.0, 100.0), TICKS), 0);
        assert_eq!(tick_decimals((-0.22, 0.18), TICKS), 1);
        assert_eq!(tick_decimals((0.0, 0.25), TICKS), 2);
        assert_eq!(tick_decimals((0.0, 10.0), TICKS), 0);
        assert_eq!(tick_decimals((0.0, 2.5), TICKS), 1);
        assert_eq!(tick_label(10.0, 0), "10");
        assert_eq!(tick_label(-0.0, 1), "0.0");
        assert_eq!(tick_label(-1e-17, 2), "0.00");
        assert_eq!(tick_label(-0.05, 2), "\u{2212}0.05");
        assert_eq!(tick_label(0.1, 2), "0.10");
        assert_eq!(tick_label(150.0, 0), "150");
    }
}

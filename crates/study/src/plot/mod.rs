//! The plotting module: every SVG figure armdyn draws (plotters' SVG backend; text stays SVG
//! `<text>`, escaped by plotters; white background, light grid, the Okabe–Ito colour-blind-safe
//! palette) — the study's group curves here, the simulation's Figures 3 and 4 in
//! [`simulation`]. The core `armdyn` crate draws nothing and does not depend on plotters.

pub mod simulation;

use plotters::prelude::*;

/// Colour of the first group (Okabe–Ito blue).
pub const GROUP_A: RGBColor = RGBColor(0, 114, 178);
/// Colour of the second group (Okabe–Ito vermilion).
pub const GROUP_B: RGBColor = RGBColor(213, 94, 0);
/// Colour of thresholds.
pub const THRESHOLD: RGBColor = RGBColor(204, 0, 0);

/// The colour of group `i`.
pub fn group_colour(i: usize) -> RGBColor {
    if i == 0 { GROUP_A } else { GROUP_B }
}

/// A polyline; NaN points break it.
pub struct Line {
    /// Legend entry, if any.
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

/// One chart.
pub struct Panel {
    /// Caption.
    pub title: String,
    /// x-axis description.
    pub x_desc: String,
    /// y-axis description.
    pub y_desc: String,
    /// Lines, drawn over the bands.
    pub lines: Vec<Line>,
    /// Bands.
    pub bands: Vec<Band>,
    /// Shaded x intervals (clusters), drawn first.
    pub spans: Vec<(f64, f64)>,
    /// Include y = 0 in the range.
    pub include_zero: bool,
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
    let pad = |r: (f64, f64), f: f64| {
        if !r.0.is_finite() {
            return (0.0, 1.0);
        }
        let d = (r.1 - r.0).max(1e-6 * r.1.abs().max(1.0));
        (r.0 - f * d, r.1 + f * d)
    };
    (pad(x, 0.0), pad(y, 0.06))
}

/// Renders panels on a grid of `cols` columns into an SVG string.
pub fn render(
    title: &str,
    panels: &[Panel],
    cols: usize,
    panel_size: (u32, u32),
) -> Result<String, String> {
    let cols = cols.max(1).min(panels.len().max(1));
    let rows = panels.len().div_ceil(cols).max(1);
    let size = (panel_size.0 * cols as u32, panel_size.1 * rows as u32 + 36);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(title, ("sans-serif", 19))
            .map_err(|e| e.to_string())?;
        let areas = root.split_evenly((rows, cols));
        for (area, p) in areas.iter().zip(panels) {
            let ((x0, x1), (y0, y1)) = bounds(p);
            let mut chart = ChartBuilder::on(area)
                .caption(&p.title, ("sans-serif", 15))
                .margin(10)
                .x_label_area_size(38)
                .y_label_area_size(56)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc(p.x_desc.as_str())
                .y_desc(p.y_desc.as_str())
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(|e| e.to_string())?;
            for &(a, b) in &p.spans {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(a, y0), (b, y1)],
                        RGBColor(150, 150, 150).mix(0.25).filled(),
                    )))
                    .map_err(|e| e.to_string())?;
            }
            for band in &p.bands {
                let pts: Vec<(f64, f64, f64)> = (0..band.x.len())
                    .map(|i| (band.x[i], band.lower[i], band.upper[i]))
                    .collect();
                // One polygon per run of finite nodes.
                let mut run: Vec<(f64, f64, f64)> = Vec::new();
                let mut polys = Vec::new();
                for q in pts.iter().chain(std::iter::once(&(f64::NAN, 0.0, 0.0))) {
                    if q.0.is_finite() && q.1.is_finite() && q.2.is_finite() {
                        run.push(*q);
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
                            .draw_series(DashedLineSeries::new(r, 6, 4, style))
                            .map_err(|e| e.to_string())?
                    } else {
                        chart
                            .draw_series(LineSeries::new(r, style))
                            .map_err(|e| e.to_string())?
                    };
                    if let (0, Some(label)) = (i, &l.label) {
                        labelled = true;
                        anno.label(label.as_str()).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(w))
                        });
                    }
                }
            }
            if labelled {
                // The legend goes to the emptier of the right-hand corners.
                let (xm, ym) = (x0 + 0.55 * (x1 - x0), (y0 + y1) / 2.0);
                let count = |upper: bool| {
                    p.lines
                        .iter()
                        .flat_map(|l| &l.points)
                        .filter(|(x, y)| *x > xm && if upper { *y > ym } else { *y < ym })
                        .count()
                };
                let position = if count(true) <= count(false) {
                    SeriesLabelPosition::UpperRight
                } else {
                    SeriesLabelPosition::LowerRight
                };
                chart
                    .configure_series_labels()
                    .position(position)
                    .background_style(WHITE.mix(0.85))
                    .border_style(RGBColor(180, 180, 180))
                    .label_font(("sans-serif", 12))
                    .draw()
                    .map_err(|e| e.to_string())?;
            }
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_lines_bands_and_spans_with_gaps() {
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
        let panel = Panel {
            title: "a <b> & c".into(),
            x_desc: "movement (%)".into(),
            y_desc: "t".into(),
            lines: vec![Line {
                label: Some("group <1>".into()),
                colour: GROUP_A,
                points: x.iter().copied().zip(y.iter().copied()).collect(),
                width: 2,
                dashed: false,
            }],
            bands: vec![Band {
                colour: GROUP_B,
                x: x.clone(),
                lower: y.iter().map(|v| v - 0.2).collect(),
                upper: y.iter().map(|v| v + 0.2).collect(),
            }],
            spans: vec![(10.0, 20.0)],
            include_zero: true,
        };
        let svg = render("title", &[panel], 3, (400, 300)).unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("a &lt;b&gt; &amp; c"), "text is escaped");
        assert!(svg.contains("group &lt;1&gt;"));
        assert!(
            svg.matches("<polygon").count() >= 2,
            "one band polygon per finite run"
        );
        assert!(
            svg.matches("<polyline").count() >= 2,
            "the line is split at the gap"
        );
    }
}

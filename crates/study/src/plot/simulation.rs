//! SVG figures of the simulation (the seed's Figures 3 and 4), drawn with plotters' SVG
//! backend (no system fonts needed: text is emitted as SVG `<text>`).

use armdyn::simulate::Simulation;
use plotters::prelude::*;
use std::path::Path;

/// Okabe–Ito colour-blind-safe palette, one colour per internal rotation.
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(213, 94, 0),
    RGBColor(240, 228, 66),
    RGBColor(0, 0, 0),
];

fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A figure error (drawing or writing).
#[derive(Debug, thiserror::Error)]
#[error("figure {file}: {message}")]
pub struct FigureError {
    /// The output file.
    pub file: String,
    /// What failed.
    pub message: String,
}

fn fig_err(file: &Path, e: impl std::fmt::Display) -> FigureError {
    FigureError {
        file: file.display().to_string(),
        message: e.to_string(),
    }
}

struct Series {
    label: String,
    colour: RGBColor,
    points: Vec<(f64, f64)>,
}

struct Panel<'a> {
    title: &'a str,
    x_desc: &'a str,
    y_desc: &'a str,
    series: Vec<Series>,
    legend: SeriesLabelPosition,
    /// Extra room above the data, as a fraction of its range (keeps the legend off the lines).
    headroom: f64,
}

fn bounds(series: &[Series], pad_zero: bool) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &(a, b) in &s.points {
            if a.is_finite() && b.is_finite() {
                x = (x.0.min(a), x.1.max(a));
                y = (y.0.min(b), y.1.max(b));
            }
        }
    }
    if pad_zero {
        y.0 = y.0.min(0.0);
    }
    let pad = |r: (f64, f64)| {
        if !r.0.is_finite() {
            return (0.0, 1.0);
        }
        let d = (r.1 - r.0).max(1e-9);
        (r.0 - 0.04 * d, r.1 + 0.04 * d)
    };
    (pad(x), pad(y))
}

fn draw_panels(
    file: &Path,
    title: &str,
    panels: Vec<Panel>,
    width: u32,
) -> Result<(), FigureError> {
    let mut svg = String::new();
    {
        let height = 460;
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fig_err(file, e))?;
        let root = root
            .titled(title, ("sans-serif", 20))
            .map_err(|e| fig_err(file, e))?;
        let areas = root.split_evenly((1, panels.len()));
        for (area, panel) in areas.iter().zip(&panels) {
            let ((x0, x1), (y0, y1)) = bounds(&panel.series, true);
            let y1 = y1 + panel.headroom * (y1 - y0);
            let mut chart = ChartBuilder::on(area)
                .caption(panel.title, ("sans-serif", 16))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(58)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| fig_err(file, e))?;
            chart
                .configure_mesh()
                .x_desc(panel.x_desc)
                .y_desc(panel.y_desc)
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(|e| fig_err(file, e))?;
            for s in &panel.series {
                let c = s.colour;
                chart
                    .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))
                    .map_err(|e| fig_err(file, e))?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                    });
            }
            if panel.series.len() > 1 {
                chart
                    .configure_series_labels()
                    .position(panel.legend.clone())
                    .background_style(WHITE.mix(0.85))
                    .border_style(RGBColor(180, 180, 180))
                    .label_font(("sans-serif", 12))
                    .draw()
                    .map_err(|e| fig_err(file, e))?;
            }
        }
        root.present().map_err(|e| fig_err(file, e))?;
    }
    armdyn::output::atomic_write(file, |w| {
        use std::io::Write;
        w.write_all(svg.as_bytes())
    })
    .map_err(|e| fig_err(file, e))
}

fn iro_range(sim: &Simulation) -> String {
    let lo = sim
        .runs
        .iter()
        .map(|r| r.iro_deg)
        .fold(f64::INFINITY, f64::min);
    let hi = sim
        .runs
        .iter()
        .map(|r| r.iro_deg)
        .fold(f64::NEG_INFINITY, f64::max);
    if lo == hi {
        format!("{lo:.0}°")
    } else {
        format!("{lo:.0}–{hi:.0}°")
    }
}

/// The seed's Figure 3: shoulder angles over time per internal rotation, and the absolute
/// shoulder force along the flexion/extension and abduction/adduction axes of the humerus.
pub fn figure3(sim: &Simulation, file: &Path) -> Result<(), FigureError> {
    let side = if sim.config.side == armdyn::model::Side::Right {
        "right"
    } else {
        "left"
    };
    let mut angles = Vec::new();
    let mut fe = Vec::new();
    let mut aa = Vec::new();
    for (i, run) in sim.runs.iter().enumerate() {
        let t = &run.trajectory.time_s;
        let c = colour(i);
        let label = format!("IRO {:.0}°", run.iro_deg);
        if i == 0 {
            angles.push(Series {
                label: "flexion (+)".into(),
                colour: RGBColor(60, 60, 60),
                points: t
                    .iter()
                    .zip(&run.trajectory.angles)
                    .map(|(t, a)| (*t, a.shoulder[0].angle.to_degrees()))
                    .collect(),
            });
        }
        angles.push(Series {
            label: format!("internal rotation (+), {label}"),
            colour: c,
            points: t
                .iter()
                .zip(&run.trajectory.angles)
                .map(|(t, a)| (*t, a.shoulder[2].angle.to_degrees()))
                .collect(),
        });
        let f = &run.loads.shoulder.force_anatomical;
        fe.push(Series {
            label: label.clone(),
            colour: c,
            points: t.iter().zip(f).map(|(t, f)| (*t, f.fe.abs())).collect(),
        });
        aa.push(Series {
            label,
            colour: c,
            points: t.iter().zip(f).map(|(t, f)| (*t, f.aa.abs())).collect(),
        });
    }
    draw_panels(
        file,
        &format!(
            "Shoulder flexion held at internal rotation (IRO) {}: shoulder net force in humeral axes ({side} arm)",
            iro_range(sim)
        ),
        vec![
            Panel {
                title: "a. shoulder angles (Z-X-Y)",
                x_desc: "time (s)",
                y_desc: "angle (deg)",
                series: angles,
                legend: SeriesLabelPosition::UpperLeft,
                headroom: 0.55,
            },
            Panel {
                title: "b. |F| along the flexion/extension axis (Z)",
                x_desc: "time (s)",
                y_desc: "|F_fe| (N)",
                series: fe,
                legend: SeriesLabelPosition::UpperLeft,
                headroom: 0.45,
            },
            Panel {
                title: "c. |F| along the ab/adduction axis (X)",
                x_desc: "time (s)",
                y_desc: "|F_aa| (N)",
                series: aa,
                legend: SeriesLabelPosition::UpperLeft,
                headroom: 0.45,
            },
        ],
        1500,
    )
}

/// The seed's Figure 4: how the direction of the shoulder force in the humeral frame turns
/// with internal rotation — (a) the force's path in the humerus' transverse plane
/// (F_aa along X anterior, F_fe along Z lateral) and (b) its direction in that plane.
pub fn figure4(sim: &Simulation, file: &Path) -> Result<(), FigureError> {
    let mut path = Vec::new();
    let mut direction = Vec::new();
    for (i, run) in sim.runs.iter().enumerate() {
        let c = colour(i);
        let label = format!("IRO {:.0}°", run.iro_deg);
        let f = &run.loads.shoulder.force_anatomical;
        path.push(Series {
            label: label.clone(),
            colour: c,
            points: f.iter().map(|f| (f.aa, f.fe)).collect(),
        });
        // Direction from the posterior axis (−X) toward medial (−Z); only where the transverse
        // component is not negligible (arm hanging still).
        direction.push(Series {
            label,
            colour: c,
            points: run
                .trajectory
                .time_s
                .iter()
                .zip(f)
                .filter(|(_, f)| f.fe.hypot(f.aa) > 0.5)
                .map(|(t, f)| (*t, (-f.fe).atan2(-f.aa).to_degrees()))
                .collect(),
        });
    }
    draw_panels(
        file,
        "Direction of the shoulder force in the humeral frame",
        vec![
            Panel {
                title: "a. path of the force in the humeral transverse plane",
                x_desc: "F_aa, along anterior X (N)",
                y_desc: "F_fe, along lateral Z (N)",
                series: path,
                legend: SeriesLabelPosition::LowerLeft,
                headroom: 0.0,
            },
            Panel {
                title: "b. its direction from posterior (−X) toward medial (−Z)",
                x_desc: "time (s)",
                y_desc: "direction (deg)",
                series: direction,
                legend: SeriesLabelPosition::UpperLeft,
                headroom: 0.5,
            },
        ],
        1100,
    )
}

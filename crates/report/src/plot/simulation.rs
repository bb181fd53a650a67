//! SVG figures of the simulation (the original study's Figures 3 and 4), drawn with the layout of
//! [`crate::plot::render`] (no system fonts needed: text is emitted as SVG `<text>`).
//!
//! The figures follow the configured motion: the title names the joint angles the
//! configuration moves (from its profiles: "shoulder flexion 0° → 150° → 0° in 4 s"), and
//! panel (a) plots every angle that moves, signed as ISB reports it (flexion, adduction and
//! internal rotation positive). With the defaults they are the original study's Figures 3 and 4.

use super::{LegendEntry, Line, Panel, render};
use armdyn::profile::Profile;
use armdyn::simulate::{JointProfiles, Simulation};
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

/// A figure that cannot be drawn as [`armdyn::Error`]: a study error on its file.
impl From<FigureError> for armdyn::Error {
    fn from(e: FigureError) -> Self {
        use armdyn::error::{ErrorKind, Location};
        let message = e.to_string();
        armdyn::Error::new(ErrorKind::Study, message).at(Location::default().with_file(e.file))
    }
}

fn fig_err(file: &Path, e: impl std::fmt::Display) -> FigureError {
    FigureError {
        file: file.display().to_string(),
        message: e.to_string(),
    }
}

fn write(file: &Path, svg: Result<String, String>) -> Result<(), FigureError> {
    let svg = svg.map_err(|e| fig_err(file, e))?;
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
        format!("{}°", num(lo))
    } else {
        format!("{}–{}°", num(lo), num(hi))
    }
}

/// A number for a title: `150`, `2.5`, `−30`.
fn num(v: f64) -> String {
    let s = format!("{:.1}", v);
    let s = s.strip_suffix(".0").unwrap_or(&s).to_string();
    if s == "-0" {
        "0".into()
    } else {
        s.replacen('-', "\u{2212}", 1)
    }
}

/// One joint-angle component of the chain: which joint and component, its names, and where
/// its samples are.
struct Component {
    joint: &'static str,
    /// Index in the Z-X-Y angles (fe, aa, rot).
    index: usize,
    /// `fe`, `aa`, `rot`.
    short: &'static str,
    /// Name of the positive direction, of the negative one, and of both.
    names: [&'static str; 3],
}

/// The components of a joint, with ISB's signs (docs/conventions.md §3.1): flexion, adduction (ulnar
/// deviation at the wrist) and internal rotation (pronation at the elbow) positive.
fn components(joint: &'static str) -> [Component; 3] {
    let c = |index, short, names| Component {
        joint,
        index,
        short,
        names,
    };
    let rot = if joint == "elbow" {
        ["pronation", "supination", "pro/supination"]
    } else {
        ["internal rotation", "external rotation", "axial rotation"]
    };
    let aa = if joint == "wrist" {
        [
            "ulnar deviation",
            "radial deviation",
            "radial/ulnar deviation",
        ]
    } else {
        ["adduction", "abduction", "ab/adduction"]
    };
    [
        c(0, "fe", ["flexion", "extension", "flexion/extension"]),
        c(1, "aa", aa),
        c(2, "rot", rot),
    ]
}

fn profile_of(p: &JointProfiles, index: usize) -> &Profile {
    match index {
        0 => &p.fe,
        1 => &p.aa,
        _ => &p.rot,
    }
}

/// A profile in words with its direction's name: `flexion 0° → 150° → 0° in 4 s`,
/// `abduction 0° → 90°`, `adduction held at 10°`; `None` for a constant 0°. Angles of one sign
/// are named by that direction and given as magnitudes; a profile that crosses zero is named
/// by both directions and signed (+ toward the first).
fn describe(profile: &Profile, c: &Component) -> Option<String> {
    let values: Vec<f64> = match profile {
        Profile::Constant { value_deg } => vec![*value_deg],
        Profile::Cosine {
            from_deg, to_deg, ..
        }
        | Profile::MinimumJerk {
            from_deg, to_deg, ..
        } => vec![*from_deg, *to_deg],
        Profile::Sine {
            offset_deg,
            amplitude_deg,
            ..
        } => vec![offset_deg - amplitude_deg, offset_deg + amplitude_deg],
        Profile::Table { value_deg, .. } => value_deg.clone(),
    };
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (name, k) = if lo >= 0.0 {
        (c.names[0].to_string(), 1.0)
    } else if hi <= 0.0 {
        (c.names[1].to_string(), -1.0)
    } else {
        (format!("{} (+ {})", c.names[2], c.names[0]), 1.0)
    };
    let d = |v: f64| format!("{}°", num(k * v));
    let text = match profile {
        Profile::Constant { value_deg } if *value_deg == 0.0 => return None,
        Profile::Constant { value_deg } => format!("{name} held at {}", d(*value_deg)),
        Profile::Cosine {
            from_deg,
            to_deg,
            period_s,
            ..
        } => format!(
            "{name} {} → {} → {} in {} s",
            d(*from_deg),
            d(*to_deg),
            d(*from_deg),
            num(*period_s)
        ),
        Profile::MinimumJerk {
            from_deg,
            to_deg,
            return_s,
            ..
        } => match return_s {
            Some(_) => format!(
                "{name} {} → {} → {}",
                d(*from_deg),
                d(*to_deg),
                d(*from_deg)
            ),
            None => format!("{name} {} → {}", d(*from_deg), d(*to_deg)),
        },
        Profile::Sine {
            offset_deg,
            amplitude_deg,
            period_s,
            ..
        } => format!(
            "{name} {} ± {}° (period {} s)",
            d(*offset_deg),
            num(amplitude_deg.abs()),
            num(*period_s)
        ),
        Profile::Table { .. } => {
            // From the smaller magnitude to the larger (signed, when it crosses zero).
            let (a, b) = if k > 0.0 { (lo, hi) } else { (hi, lo) };
            format!("{name} {} to {} (table)", d(a), d(b))
        }
    };
    Some(text)
}

/// The configured motion in words, joint by joint (the shoulder's rotation is the internal
/// rotation `iro` the runs add; it is named only when its base profile is not 0°):
/// `shoulder flexion 0° → 150° → 0° in 4 s`.
pub fn motion_title(sim: &Simulation) -> String {
    let mut parts = Vec::new();
    for (joint, profiles) in [
        ("shoulder", &sim.config.shoulder),
        ("elbow", &sim.config.elbow),
        ("wrist", &sim.config.wrist),
    ] {
        let described: Vec<String> = components(joint)
            .iter()
            .filter_map(|c| describe(profile_of(profiles, c.index), c))
            .collect();
        if !described.is_empty() {
            parts.push(format!("{joint} {}", described.join(", ")));
        }
    }
    if parts.is_empty() {
        "The arm held still".into()
    } else {
        let s = parts.join("; ");
        let mut c = s.chars();
        c.next()
            .map(|f| f.to_uppercase().chain(c).collect())
            .unwrap_or_default()
    }
}

fn side(sim: &Simulation) -> &'static str {
    if sim.config.side == armdyn::model::Side::Right {
        "right"
    } else {
        "left"
    }
}

/// The legend every panel shares: one colour per internal rotation.
fn iro_legend(sim: &Simulation) -> Vec<LegendEntry> {
    sim.runs
        .iter()
        .enumerate()
        .map(|(i, r)| LegendEntry::line(format!("IRO {}°", num(r.iro_deg)), colour(i)))
        .collect()
}

/// The original study's Figure 3: the joint angles the configuration moves, over time per internal
/// rotation, and the absolute shoulder force along the flexion/extension and
/// abduction/adduction axes of the humerus.
pub fn figure3(sim: &Simulation, file: &Path) -> Result<(), FigureError> {
    let mut angles = Panel::new(
        "a. joint angles (Z-X-Y)",
        "time (s)",
        "angle (deg), + as in the legend",
    );
    let mut fe = Panel::new(
        "b. |F| along the flexion/extension axis (Z)",
        "time (s)",
        "|F_fe| (N), magnitude",
    );
    let mut aa = Panel::new(
        "c. |F| along the ab/adduction axis (X)",
        "time (s)",
        "|F_aa| (N), magnitude",
    );
    let greys = [
        RGBColor(40, 40, 40),
        RGBColor(110, 110, 110),
        RGBColor(160, 160, 160),
    ];
    let mut grey = 0;
    for (i, run) in sim.runs.iter().enumerate() {
        let t = &run.trajectory.time_s;
        let c = colour(i);
        for (joint, pick) in [("shoulder", 0usize), ("elbow", 1), ("wrist", 2)] {
            for comp in components(joint) {
                let values: Vec<f64> = run
                    .trajectory
                    .angles
                    .iter()
                    .map(|a| {
                        let j = match pick {
                            0 => &a.shoulder,
                            1 => &a.elbow,
                            _ => &a.wrist,
                        };
                        j[comp.index].angle.to_degrees()
                    })
                    .collect();
                let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let shoulder_rot = joint == "shoulder" && comp.short == "rot";
                // The shoulder's rotation is drawn per run (it carries the IRO); any other
                // angle once, when it moves or is held away from 0°.
                let shown = shoulder_rot || (i == 0 && (hi - lo > 0.01 || lo.abs() > 0.01));
                if !shown {
                    continue;
                }
                let joint = if comp.joint == "shoulder" {
                    String::new()
                } else {
                    format!("{} ", comp.joint)
                };
                let positive = comp.names[0].trim_end_matches(" rotation");
                let label = format!("{joint}{}, + {positive}", comp.short);
                let (line_colour, label) = if shoulder_rot {
                    // One line per IRO in its colour; the legend entry once.
                    let more = if sim.runs.len() > 1 { " (per IRO)" } else { "" };
                    (c, (i == 0).then(|| format!("{label}{more}")))
                } else {
                    grey += 1;
                    (greys[(grey - 1) % greys.len()], Some(label))
                };
                angles.lines.push(Line {
                    label,
                    colour: line_colour,
                    points: t.iter().copied().zip(values).collect(),
                    width: 2,
                    dashed: !shoulder_rot && comp.short != "fe",
                });
            }
        }
        let f = &run.loads.shoulder.anatomical.force;
        let line = |points: Vec<(f64, f64)>| Line {
            label: None,
            colour: c,
            points,
            width: 2,
            dashed: false,
        };
        fe.lines.push(line(
            t.iter().zip(f).map(|(t, f)| (*t, f.fe.abs())).collect(),
        ));
        aa.lines.push(line(
            t.iter().zip(f).map(|(t, f)| (*t, f.aa.abs())).collect(),
        ));
    }
    // Room above the curves for the panel's legend (one row per labelled line).
    angles.headroom =
        0.05 + 0.15 * angles.lines.iter().filter(|l| l.label.is_some()).count() as f64;
    let title = format!(
        "{} at internal rotation (IRO) {}: shoulder net force in humeral axes ({} arm)",
        motion_title(sim),
        iro_range(sim),
        side(sim)
    );
    write(
        file,
        render(&title, &iro_legend(sim), &[angles, fe, aa], 3, (460, 420)),
    )
}

/// The original study's Figure 4: how the direction of the shoulder force in the humeral frame turns
/// with internal rotation — (a) the force's path in the humerus' transverse plane
/// (F_aa along X anterior, F_fe along Z lateral) and (b) its direction in that plane.
pub fn figure4(sim: &Simulation, file: &Path) -> Result<(), FigureError> {
    let mut path = Panel::new(
        "a. path in the humeral transverse plane",
        "F_aa (N), + along anterior X",
        "F_fe (N), + along lateral Z",
    );
    path.include_zero = false;
    let mut direction = Panel::new(
        "b. direction from −X (posterior) to −Z",
        "time (s)",
        "direction (deg), + toward −Z",
    );
    for (i, run) in sim.runs.iter().enumerate() {
        let c = colour(i);
        let f = &run.loads.shoulder.anatomical.force;
        path.lines.push(Line {
            label: None,
            colour: c,
            points: f.iter().map(|f| (f.aa, f.fe)).collect(),
            width: 2,
            dashed: false,
        });
        // Direction from the posterior axis (−X) toward medial (−Z); only where the transverse
        // component is not negligible (arm hanging still).
        direction.lines.push(Line {
            label: None,
            colour: c,
            points: run
                .trajectory
                .time_s
                .iter()
                .zip(f)
                .filter(|(_, f)| f.fe.hypot(f.aa) > 0.5)
                .map(|(t, f)| (*t, (-f.fe).atan2(-f.aa).to_degrees()))
                .collect(),
            width: 2,
            dashed: false,
        });
    }
    let title = format!(
        "Direction of the shoulder force in the humeral frame: {} ({} arm)",
        motion_title(sim).to_lowercase(),
        side(sim)
    );
    write(
        file,
        render(&title, &iro_legend(sim), &[path, direction], 2, (560, 460)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use armdyn::simulate::SimulationConfig;

    fn sim(toml_text: &str) -> Simulation {
        let cfg: SimulationConfig = toml::from_str(toml_text).unwrap();
        armdyn::simulate::run(&cfg, Path::new("<test>")).unwrap()
    }

    /// The default is the original study's experiment; an abduction config is titled and plotted as
    /// abduction (aa < 0, so named abduction with its magnitudes).
    #[test]
    fn titles_and_angles_follow_the_configured_motion() {
        let seed = sim("iro_deg = [0, 30]\nduration_s = 1.0\nsample_rate_hz = 20.0");
        assert_eq!(
            motion_title(&seed),
            "Shoulder flexion 0° → 150° → 0° in 4 s"
        );
        let abd = sim("iro_deg = [0]\nduration_s = 4.0\nsample_rate_hz = 20.0\n\
             [shoulder]\naa = { kind = \"cosine\", from_deg = 0, to_deg = -90, period_s = 4 }\n\
             [elbow]\nfe = { kind = \"constant\", value_deg = 90 }");
        let t = motion_title(&abd);
        assert_eq!(
            t,
            "Shoulder abduction 0° → 90° → 0° in 4 s; elbow flexion held at 90°"
        );
        let dir = std::env::temp_dir().join(format!("armdyn-simfig-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f3 = dir.join("figure3.svg");
        figure3(&abd, &f3).unwrap();
        let svg = std::fs::read_to_string(&f3).unwrap();
        assert!(svg.contains("Shoulder abduction 0° → 90° → 0°"), "title");
        assert!(
            !svg.contains("Shoulder flexion"),
            "not the original study's title"
        );
        assert!(
            svg.contains("\naa, + adduction\n"),
            "the abduction is plotted"
        );
        assert!(svg.contains("\nelbow fe, + flexion\n"));
        assert!(!svg.contains("\nfe, + flexion\n"), "fe does not move");
        // One legend strip for the IROs, not one per panel.
        assert_eq!(svg.matches("\nIRO 0°\n").count(), 1);
        figure3(&seed, &f3).unwrap();
        let svg = std::fs::read_to_string(&f3).unwrap();
        assert!(
            svg.contains("Shoulder flexion 0° → 150° → 0° in 4 s at internal rotation (IRO) 0–30°")
        );
        assert_eq!(svg.matches("\nIRO 30°\n").count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn profiles_in_words() {
        let c = &components("shoulder")[1];
        let d = |p: &str| {
            describe(
                &toml::from_str::<JointProfiles>(&format!("aa = {p}"))
                    .unwrap()
                    .aa,
                c,
            )
        };
        assert_eq!(d("{ kind = \"constant\", value_deg = 0 }"), None);
        assert_eq!(
            d("{ kind = \"constant\", value_deg = 10 }").unwrap(),
            "adduction held at 10°"
        );
        assert_eq!(
            d("{ kind = \"minimum-jerk\", from_deg = 0, to_deg = -45, duration_s = 1 }").unwrap(),
            "abduction 0° → 45°"
        );
        assert_eq!(
            d("{ kind = \"sine\", offset_deg = 0, amplitude_deg = 20, period_s = 2 }").unwrap(),
            "ab/adduction (+ adduction) 0° ± 20° (period 2 s)"
        );
        assert_eq!(
            d("{ kind = \"table\", time_s = [0, 1, 2], value_deg = [0, -30, -10] }").unwrap(),
            "abduction 0° to 30° (table)"
        );
    }
}

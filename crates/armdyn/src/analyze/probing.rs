//! Probed landmarks (`[probing]`, docs/conventions.md §4.1a): landmarks taken from probing
//! trials instead of the static trial. In each probing trial a digitising probe touches one
//! landmark; its tip is expressed in the frame of the landmark's segment cluster (the
//! cluster's geometry being its markers' mean over the static window), averaged over the
//! still part of the trial, and then reconstructed in the static window from that cluster,
//! where the calibration uses it as if it were a static marker.

use super::AnalyzeError;
use crate::kinematics::SegmentKind;
use crate::kinematics::calibration::{MAX_CLUSTER_MARKERS, canonical};
use crate::kinematics::markers::MarkerData;
use crate::kinematics::probe::{
    PRESETS, ProbeGeometry, StillPart, reconstruct, still_part, track_tip,
};
use crate::model::Side;
use crate::subject::{ConfigError, SubjectFile};
use crate::warning::{FrameSpan, Warning, WarningKind};
use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub use crate::config::ProbingConfig;

/// A tip that moves this much (RMS, mm) even in its stillest window never rested on the
/// landmark: an error.
pub const TIP_MOTION_ERROR_MM: f64 = 10.0;
/// A probe fit residual this large (mean RMS, mm) means the geometry is not this probe's (or
/// is in the wrong unit): an error.
pub const PROBE_FIT_ERROR_MM: f64 = 10.0;

/// The segment a landmark (canonical name) lies on, with its side (`None` for the thorax).
pub fn landmark_segment(name: &str) -> Option<(Option<Side>, SegmentKind)> {
    if SegmentKind::Thorax.landmarks().contains(&name) {
        return Some((None, SegmentKind::Thorax));
    }
    let (side, rest) = match name.split_at_checked(1)? {
        ("R", r) => (Side::Right, r),
        ("L", r) => (Side::Left, r),
        _ => return None,
    };
    let kind = match rest {
        "GH" | "SHA" | "SHP" => SegmentKind::UpperArm,
        _ => [
            SegmentKind::Clavicle,
            SegmentKind::UpperArm,
            SegmentKind::Forearm,
            SegmentKind::Hand,
        ]
        .into_iter()
        .find(|k| k.landmarks().contains(&rest))?,
    };
    Some((Some(side), kind))
}

impl ProbingConfig {
    /// The probe's geometry (from `probe` or `probe_markers`).
    pub fn geometry(&self) -> Option<ProbeGeometry> {
        match &self.probe {
            Some(name) => ProbeGeometry::preset(name),
            None => Some(ProbeGeometry {
                labels: self.probe_markers.keys().cloned().collect(),
                points: self
                    .probe_markers
                    .values()
                    .map(|p| Vector3::from(*p))
                    .collect(),
            }),
        }
    }

    /// Checks the table against the subject file it is in.
    pub fn validate(&self, file: &Path, subject: &SubjectFile) -> Result<(), ConfigError> {
        let err = |key: &str, msg: String| Err(ConfigError::new(file, key, msg));
        for (key, v) in [
            ("probing.window_s", self.window_s),
            ("probing.max_tip_motion_mm", self.max_tip_motion_mm),
            ("probing.max_fit_residual_mm", self.max_fit_residual_mm),
        ] {
            if !v.is_finite() || v <= 0.0 {
                return err(key, format!("{v} must be a finite positive number"));
            }
        }
        match (&self.probe, self.probe_markers.is_empty()) {
            (Some(_), false) => {
                return err(
                    "probing",
                    "give either probe (a named probe) or probe_markers, not both".into(),
                );
            }
            (None, true) if !self.landmarks.is_empty() => {
                return err(
                    "probing",
                    format!(
                        "name the probe: probe = \"{}\", or its geometry in [probing.probe_markers]",
                        PRESETS[0].0
                    ),
                );
            }
            (Some(p), true) if ProbeGeometry::preset(p).is_none() => {
                let names: Vec<&str> = PRESETS.iter().map(|(n, _)| *n).collect();
                return err(
                    "probing.probe",
                    format!("unknown probe '{p}' (known: {})", names.join(", ")),
                );
            }
            _ => {}
        }
        if !self.probe_markers.is_empty() && self.probe_markers.len() < 3 {
            return err(
                "probing.probe_markers",
                format!(
                    "{} markers: a probe needs at least 3 to be fitted",
                    self.probe_markers.len()
                ),
            );
        }
        for (label, p) in &self.probe_markers {
            let key = format!("probing.probe_markers.{label}");
            if p.iter().any(|c| !c.is_finite()) {
                return err(&key, "must be finite".into());
            }
            let d = Vector3::from(*p).norm();
            if d > 1.0 {
                return err(
                    &key,
                    format!(
                        "{:.1} m from the tip: metres are expected, the tip at the origin (mm given?)",
                        d
                    ),
                );
            }
        }
        for name in self.landmarks.keys() {
            let key = format!("probing.landmarks.{name}");
            let Some((side, _)) = landmark_segment(name) else {
                return err(
                    &key,
                    format!(
                        "'{name}' is not a landmark of the model (GH, SHA, SHP, EL, EM, RS, US, MH2, MH5, SC, AC with the side's R or L; IJ, PX, C7, T8)"
                    ),
                );
            };
            if let Some(side) = side
                && !subject.sides.contains(&side)
            {
                return err(&key, format!("side '{side}' is not analysed (sides)"));
            }
            if let Some(label) = subject.labels.get(name) {
                return err(
                    &key,
                    format!(
                        "{name} is also mapped in [labels] (to '{label}'): take it from the static trial or from probing, not both"
                    ),
                );
            }
        }
        Ok(())
    }
}

/// One probed landmark, as it entered the calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbedLandmark {
    /// Canonical name.
    pub name: String,
    /// The probing trial.
    pub trial: PathBuf,
    /// The segment whose cluster carries it.
    pub segment: SegmentKind,
    /// Its cluster markers (canonical names), in the order of `cluster_reference`.
    pub cluster: Vec<String>,
    /// The cluster's geometry: its markers' mean positions over the static window, lab, m.
    pub cluster_reference: Vec<Vector3<f64>>,
    /// The tip in the cluster's reference frame (the static window's lab coordinates), m.
    pub position_m: Vector3<f64>,
    /// The still part it was averaged over.
    pub still: StillPart,
    /// The still part's frames as the probing trial counts them.
    pub frames: FrameSpan,
    /// Mean RMS residual of the probe's fit over the still part, mm.
    pub probe_residual_mm: f64,
    /// Mean RMS residual of the cluster's fit over the still part, mm.
    pub cluster_residual_mm: f64,
}

fn mean_finite(v: &[f64]) -> f64 {
    let (s, n) = v
        .iter()
        .filter(|x| x.is_finite())
        .fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    s / n as f64
}

/// The trajectories of `names` in `data` (canonical names through `labels`); `None` for a
/// marker not in it.
fn trajectories<'a>(
    data: &'a MarkerData,
    names: &[String],
    labels: &BTreeMap<String, String>,
) -> Vec<Option<&'a [Vector3<f64>]>> {
    names
        .iter()
        .map(|n| data.find(n, labels).map(|i| data.positions[i].as_slice()))
        .collect()
}

/// Probes one landmark: the tip in its cluster's frame over the probing trial, its still
/// part, and the checks of §4.1a (warnings into `warnings`; a tip that never rests, a probe
/// geometry that does not fit, a missing cluster or probe are errors).
pub fn probe_landmark(
    subject: &SubjectFile,
    subject_path: &Path,
    name: &str,
    static_window: &MarkerData,
    warnings: &mut Vec<Warning>,
) -> Result<ProbedLandmark, AnalyzeError> {
    let cfg = subject
        .probing
        .as_ref()
        .ok_or_else(|| ConfigError::new(subject_path, "probing", "no [probing] table"))?;
    let key = format!("probing.landmarks.{name}");
    let cfg_err = |msg: String| AnalyzeError::from(ConfigError::new(subject_path, &key, msg));
    let file = cfg
        .landmarks
        .get(name)
        .ok_or_else(|| cfg_err("not in [probing.landmarks]".into()))?;
    let (side, segment) =
        landmark_segment(name).ok_or_else(|| cfg_err(format!("'{name}' is not a landmark")))?;
    let side = side.unwrap_or(subject.sides[0]);
    let probe = cfg
        .geometry()
        .ok_or_else(|| cfg_err("the probe is not defined".into()))?;
    let trial = subject_path.parent().unwrap_or(Path::new(".")).join(file);
    let data = MarkerData::read(&trial, subject.processing.point_units.as_deref())?;
    let labels = &subject.labels;
    // The cluster: its markers that the static window and the probing trial both hold.
    let mut cluster = Vec::new();
    let mut cluster_reference = Vec::new();
    let mut cluster_observed = Vec::new();
    for k in 1..=MAX_CLUSTER_MARKERS {
        let marker = canonical(side, segment, &format!("{}{k}", segment.cluster_prefix()));
        let (Some(i), Some(j)) = (
            static_window.find(&marker, labels),
            data.find(&marker, labels),
        ) else {
            continue;
        };
        let Some(mean) = static_window.mean(i) else {
            continue;
        };
        cluster.push(marker);
        cluster_reference.push(mean);
        cluster_observed.push(data.positions[j].as_slice());
    }
    if cluster.len() < 3 {
        return Err(AnalyzeError::Static {
            at: None,
            file: trial,
            message: format!(
                "probing {name}: its segment ({side} {}) has {} cluster markers ({}) in both the static trial and this probing trial; 3 are needed to carry the landmark",
                segment.name(),
                cluster.len(),
                cluster.join(", ")
            ),
        });
    }
    let probe_observed: Vec<&[Vector3<f64>]> = {
        let found = trajectories(&data, &probe.labels, &BTreeMap::new());
        let missing: Vec<&str> = probe
            .labels
            .iter()
            .zip(&found)
            .filter(|(_, f)| f.is_none())
            .map(|(l, _)| l.as_str())
            .collect();
        if found.iter().flatten().count() < 3 {
            return Err(AnalyzeError::Static {
                at: None,
                file: trial,
                message: format!(
                    "probing {name}: the probe's markers {} are not in this trial (it holds {} of them; 3 are needed)",
                    missing.join(", "),
                    found.iter().flatten().count()
                ),
            });
        }
        found.into_iter().flatten().collect()
    };
    let probe_used = ProbeGeometry {
        labels: Vec::new(),
        points: probe
            .points
            .iter()
            .zip(trajectories(&data, &probe.labels, &BTreeMap::new()))
            .filter(|(_, f)| f.is_some())
            .map(|(p, _)| *p)
            .collect(),
    };
    let track = track_tip(
        &probe_used,
        &probe_observed,
        &cluster_reference,
        &cluster_observed,
    );
    let tl = data.timeline();
    let window = (cfg.window_s * data.rate_hz).round().max(1.0) as usize;
    let max_motion_m = cfg.max_tip_motion_mm / 1000.0;
    let still = still_part(&track.local, window, max_motion_m).ok_or_else(|| AnalyzeError::Static { at: None,
        file: trial.clone(),
        message: format!(
            "probing {name}: no {:.2} s ({window} frames) in which both the probe and the {side} {} cluster are seen ({} of {} frames are): shorten [probing] window_s, or fill the markers",
            cfg.window_s,
            segment.name(),
            track.local.iter().filter(|p| p.x.is_finite()).count(),
            track.local.len()
        ),
    })?;
    let frames = tl.span(still.start, still.end - 1);
    let probe_residual_mm = 1000.0 * mean_finite(&track.probe_rms_m[still.start..still.end]);
    let cluster_residual_mm = 1000.0 * mean_finite(&track.cluster_rms_m[still.start..still.end]);
    if still.rms_m * 1000.0 > TIP_MOTION_ERROR_MM {
        return Err(AnalyzeError::Static {
            at: None,
            file: trial,
            message: format!(
                "probing {name}: the probe tip never rests on the landmark: even in its stillest {:.2} s ({frames}) it moves {:.1} mm RMS relative to the {side} {} cluster (limit {TIP_MOTION_ERROR_MM} mm)",
                (still.end - still.start) as f64 / data.rate_hz,
                still.rms_m * 1000.0,
                segment.name()
            ),
        });
    }
    if probe_residual_mm > PROBE_FIT_ERROR_MM {
        return Err(AnalyzeError::Static {
            at: None,
            file: trial,
            message: format!(
                "probing {name}: the probe's markers fit its geometry with an RMS residual of {probe_residual_mm:.1} mm over {frames} (limit {PROBE_FIT_ERROR_MM} mm): the geometry ([probing] probe or probe_markers, metres) is not this probe's"
            ),
        });
    }
    let base = |kind: WarningKind, message: String| {
        Warning::new(kind, message)
            .file(&trial)
            .side(side)
            .segment(segment.name())
            .markers(&[name])
            .frames(frames)
    };
    if still.max_m * 1000.0 > cfg.max_tip_motion_mm {
        warnings.push(base(
            WarningKind::ProbeTipMotion,
            format!(
                "probing {name}: the probe tip moves up to {:.1} mm ({:.1} mm RMS) relative to the {side} {} cluster over its still part {frames} (above [probing] max_tip_motion_mm = {} mm): the probe slid or the skin moved; the landmark is their mean",
                still.max_m * 1000.0,
                still.rms_m * 1000.0,
                segment.name(),
                cfg.max_tip_motion_mm
            ),
        ));
    }
    for (what, r) in [
        ("probe's markers", probe_residual_mm),
        (
            &*format!("{side} {} cluster", segment.name()),
            cluster_residual_mm,
        ),
    ] {
        if r > cfg.max_fit_residual_mm {
            warnings.push(base(
                WarningKind::ProbeFitResidual,
                format!(
                    "probing {name}: the {what} fit their rigid geometry with a mean RMS residual of {r:.2} mm over {frames} (above [probing] max_fit_residual_mm = {} mm): a marker is mislabelled or the geometry is not exact",
                    cfg.max_fit_residual_mm
                ),
            ));
        }
    }
    // How the landmark was probed: a note (the checks above warn).
    warnings.push(
        base(
        WarningKind::Calibration,
        format!(
            "{name} probed in {}: tip averaged over {frames}, moving {:.2} mm RMS (at most {:.2} mm) relative to the {side} {} cluster ({}); probe fit {probe_residual_mm:.2} mm, cluster fit {cluster_residual_mm:.2} mm RMS",
            trial.display(),
            still.rms_m * 1000.0,
            still.max_m * 1000.0,
            segment.name(),
            cluster.join(", ")
        ),
    )
    .note());
    Ok(ProbedLandmark {
        name: name.to_string(),
        trial,
        segment,
        cluster,
        cluster_reference,
        position_m: still.mean,
        still,
        frames,
        probe_residual_mm,
        cluster_residual_mm,
    })
}

/// Adds every probed landmark of `[probing]` to the static window's markers, reconstructed
/// in each of its frames from the landmark's cluster, under its canonical name: the
/// calibration then takes it as a static marker.
pub fn add_probed_landmarks(
    subject: &SubjectFile,
    subject_path: &Path,
    markers: &mut MarkerData,
    warnings: &mut Vec<Warning>,
) -> Result<Vec<ProbedLandmark>, AnalyzeError> {
    let Some(cfg) = &subject.probing else {
        return Ok(Vec::new());
    };
    let mut out = Vec::with_capacity(cfg.landmarks.len());
    for name in cfg.landmarks.keys() {
        if let Some(i) = markers.find(name, &subject.labels) {
            return Err(ConfigError::new(
                subject_path,
                format!("probing.landmarks.{name}"),
                format!(
                    "the static trial {} has its own marker '{}' for {name}: take the landmark from the static trial or from probing, not both",
                    markers.source.display(),
                    markers.labels[i]
                ),
            )
            .into());
        }
        let p = probe_landmark(subject, subject_path, name, markers, warnings)?;
        let observed: Vec<&[Vector3<f64>]> = trajectories(markers, &p.cluster, &subject.labels)
            .into_iter()
            .flatten()
            .collect();
        let positions = reconstruct(&p.position_m, &p.cluster_reference, &observed);
        markers.labels.push(name.clone());
        markers.positions.push(positions);
        out.push(p);
    }
    Ok(out)
}

/// The largest angle at the elbow between a probed shoulder landmark (or styloid) and its
/// segment's cluster, degrees: a cluster sits on the segment, a few centimetres off its long
/// axis.
pub const MAX_OFF_SEGMENT_DEG: f64 = 45.0;

/// The range of the radial styloid's direction from the ulnar styloid about the forearm's
/// long axis accepted in the static trial, degrees: 0 where it is lateral (the anatomical
/// position, the forearm supinated), 90 anterior (neutral, the thumb forward), up to 150 in
/// pronation beyond neutral; −60 allows some supination beyond the anatomical position.
/// Styloids exchanged put it 180° off: medial-posterior (−90 from neutral, 180 from the
/// anatomical position).
pub const STYLOID_DIRECTION_DEG: std::ops::RangeInclusive<f64> = -60.0..=150.0;

/// Checks that the probed landmarks lie where they can on the static trial's arm (§4.1a),
/// each rule against references the probing does not give (the segments' clusters, the
/// stature's segment lengths):
///
/// - **styloids exchanged**: the radial styloid must lie lateral, anterior or (pronated)
///   medial-anterior of the ulnar styloid about the forearm's long axis, lateral being the
///   elbow's EM → EL for either side ([`STYLOID_DIRECTION_DEG`]);
/// - **a shoulder landmark** (GH, SHA, SHP) must lie farther from the forearm's cluster than
///   the upper arm's cluster does;
/// - **an epicondyle** (EL, EM) must lie within the stature's upper-arm length of the upper
///   arm's cluster and its forearm length of the forearm's;
/// - **a styloid** (RS, US) must lie at the forearm's distal end: farther from the elbow
///   (mid EL–EM) than the forearm's cluster, and within 1.5 forearm lengths of it.
///
/// The places are checked first, then the styloids' direction (which depends on the
/// epicondyles). A landmark that breaks a rule is refused, named with its probing trial (a
/// landmark taken from another landmark's trial). Rules whose references are absent are not
/// made.
pub fn check_probed_places(
    subject: &SubjectFile,
    subject_path: &Path,
    markers: &MarkerData,
    probed: &[ProbedLandmark],
) -> Result<(), AnalyzeError> {
    if probed.is_empty() {
        return Ok(());
    }
    let labels = &subject.labels;
    let stature = armdyn_bsp::SegmentLengths::from_stature(subject.height_m, subject.sex)
        .map_err(|e| ConfigError::new(subject_path, "height_m", e.to_string()))?;
    let at = |name: &str| markers.find(name, labels).and_then(|i| markers.mean(i));
    let trial_of = |name: &str| probed.iter().find(|p| p.name == name).map(|p| &p.trial);
    let described = |name: &str| match trial_of(name) {
        Some(t) => format!("{name} (probed in {})", t.display()),
        None => format!("{name} (from the static trial)"),
    };
    let refuse = |name: &str, message: String| -> AnalyzeError {
        ConfigError::new(
            subject_path,
            format!("probing.landmarks.{name}"),
            format!("{message}? (static trial {})", markers.source.display()),
        )
        .into()
    };
    let mm = |v: f64| format!("{:.0} mm", 1000.0 * v);
    for &side in &subject.sides {
        let name = |l: &str| canonical(side, SegmentKind::UpperArm, l);
        let centroid = |kind: SegmentKind| {
            let v: Vec<Vector3<f64>> = (1..=MAX_CLUSTER_MARKERS)
                .filter_map(|k| {
                    at(&canonical(
                        side,
                        kind,
                        &format!("{}{k}", kind.cluster_prefix()),
                    ))
                })
                .collect();
            (!v.is_empty()).then(|| v.iter().sum::<Vector3<f64>>() / v.len() as f64)
        };
        let (ua, fa) = (
            centroid(SegmentKind::UpperArm),
            centroid(SegmentKind::Forearm),
        );
        let is_probed = |l: &str| trial_of(&name(l)).is_some();
        let (el, em, rs, us) = (
            at(&name("EL")),
            at(&name("EM")),
            at(&name("RS")),
            at(&name("US")),
        );
        let elbow = match (el, em) {
            (Some(a), Some(b)) => Some(0.5 * (a + b)),
            (a, b) => a.or(b),
        };
        for l in ["GH", "SHA", "SHP"] {
            let n = name(l);
            let (Some(p), true) = (at(&n), is_probed(l)) else {
                continue;
            };
            if let (Some(e), Some(ua)) = (elbow, ua) {
                let angle = (p - e).angle(&(ua - e)).to_degrees();
                let (d, cluster) = ((p - e).norm(), (ua - e).norm());
                if angle > MAX_OFF_SEGMENT_DEG || d <= cluster {
                    return Err(refuse(
                        &n,
                        format!(
                            "{side} upper arm: the shoulder landmark {} lies {} from the elbow (mid EL–EM), {angle:.0}° off the line from the elbow through the upper arm's cluster ({} from the elbow; limit {MAX_OFF_SEGMENT_DEG}°): a shoulder lies along the upper arm, beyond its cluster from the elbow. Is its probing trial another landmark's",
                            described(&n),
                            mm(d),
                            mm(cluster)
                        ),
                    ));
                }
            } else if let (Some(ua), Some(fa)) = (ua, fa) {
                let (d, limit) = ((p - fa).norm(), (ua - fa).norm());
                if d <= limit {
                    return Err(refuse(
                        &n,
                        format!(
                            "{side} upper arm: the shoulder landmark {} lies {} from the forearm's cluster, no farther than the upper arm's cluster ({}): a shoulder lies beyond the upper arm from the forearm. Is its probing trial another landmark's",
                            described(&n),
                            mm(d),
                            mm(limit)
                        ),
                    ));
                }
            }
        }
        for (l, p) in [("EL", el), ("EM", em)] {
            let n = name(l);
            let Some(p) = p.filter(|_| is_probed(l)) else {
                continue;
            };
            for (cluster, c, limit, what) in [
                ("upper arm", ua, stature.upper_arm_m, "upper-arm"),
                ("forearm", fa, stature.forearm_m, "forearm"),
            ] {
                let Some(c) = c else {
                    continue;
                };
                let d = (p - c).norm();
                if d > limit {
                    return Err(refuse(
                        &n,
                        format!(
                            "{side} elbow: the epicondyle {} lies {} from the {cluster}'s cluster, farther than the {what} length a stature of {} m gives ({}): an epicondyle lies at the elbow, between the upper arm's and the forearm's clusters. Is its probing trial another landmark's",
                            described(&n),
                            mm(d),
                            subject.height_m,
                            mm(limit)
                        ),
                    ));
                }
            }
        }
        for (l, p) in [("RS", rs), ("US", us)] {
            let n = name(l);
            let (Some(p), Some(e), Some(fa), true) = (p, elbow, fa, is_probed(l)) else {
                continue;
            };
            let (d, cluster) = ((p - e).norm(), (fa - e).norm());
            let angle = (p - e).angle(&(fa - e)).to_degrees();
            let far = 1.5 * stature.forearm_m;
            if d <= cluster || (p - fa).norm() > far || angle > MAX_OFF_SEGMENT_DEG {
                return Err(refuse(
                    &n,
                    format!(
                        "{side} forearm: the styloid {} lies {} from the elbow (mid EL–EM), {angle:.0}° off the line from the elbow through the forearm's cluster ({} from the elbow), and {} from that cluster: a styloid lies at the forearm's distal end, beyond its cluster from the elbow, within {MAX_OFF_SEGMENT_DEG}° of that line and {} of the cluster. Is its probing trial another landmark's",
                        described(&n),
                        mm(d),
                        mm(cluster),
                        mm((p - fa).norm()),
                        mm(far)
                    ),
                ));
            }
        }
        // Styloids exchanged (their places checked): their direction about the forearm's
        // long axis.
        if let (Some(el), Some(em), Some(rs), Some(us)) = (el, em, rs, us)
            && (is_probed("RS") || is_probed("US"))
        {
            let axis = (0.5 * (el + em) - 0.5 * (rs + us)).try_normalize(1e-9);
            let flat = |v: Vector3<f64>, a: &Vector3<f64>| v - a * v.dot(a);
            if let Some(y) = axis
                && let Some(lateral) = flat(el - em, &y).try_normalize(1e-9)
            {
                let own = if side == Side::Right { 1.0 } else { -1.0 };
                let anterior = own * y.cross(&lateral);
                let d = flat(rs - us, &y);
                let phi = d.dot(&anterior).atan2(d.dot(&lateral)).to_degrees();
                if d.norm() > 1e-6 && !STYLOID_DIRECTION_DEG.contains(&phi) {
                    let (rs_name, us_name) = (name("RS"), name("US"));
                    return Err(refuse(
                        if is_probed("RS") { &rs_name } else { &us_name },
                        format!(
                            "{side} forearm: the radial styloid {} lies at {:.0}° of the ulnar styloid {} about the forearm's long axis (0° lateral, the anatomical position; 90° anterior, neutral; a forearm in a static trial reaches {}° to {}°), where no forearm turns; exchanged, they would lie at {:.0}°. Are the radial and ulnar styloids' trials (or labels) exchanged",
                            described(&rs_name),
                            phi,
                            described(&us_name),
                            STYLOID_DIRECTION_DEG.start(),
                            STYLOID_DIRECTION_DEG.end(),
                            if phi > 0.0 { phi - 180.0 } else { phi + 180.0 }
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

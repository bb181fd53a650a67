//! Where the static trial's tracking markers lie (part of the calibration stage): every
//! cluster marker must lie on the segment it is mapped to — between that segment's joint
//! centres (or the landmarks that define it), within a radius scaled by the segment's length.
//! A marker that lies on another segment instead is refused, naming both; one that lies on
//! none is named in an `off-segment` warning. `armdyn init` runs the same measure on its
//! proposal ([`place_proposed`]) and moves such a marker to the segment it lies on.
//!
//! Also here: the static trial's frozen markers ([`frozen_markers`]), placeholders that do
//! not move while the others do, or that sit at the lab's origin, which the gravity check
//! leaves out (`calibration::check_gravity`).

use crate::kinematics::SegmentKind;
use crate::kinematics::calibration::{Calibration, SegmentCalibration, canonical};
use crate::kinematics::markers::MarkerData;
use crate::model::Side;
use crate::warning::{Warning, WarningKind};
use nalgebra::Vector3;

/// Where a segment's cluster markers may lie about its axis: their axial position `t` (0 at
/// the proximal joint centre, 1 at the distal one, [`SegmentAxis::place`]) within `axial`, and
/// their distance from the axis within `radius` × the segment's length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extent {
    /// The range of `t`.
    pub axial: [f64; 2],
    /// The radius, as a fraction of the segment's length.
    pub radius: f64,
}

/// Each segment's [`Extent`], from the static trials of the good recordings (pyomeca's box
/// handling, kineticstoolkit's racing wheelchair, the fei-nta wheelchair TRC, the Lyon ISB
/// set, OpenSim's Rajagopal static, the virtual lab), whose cluster markers lie at:
/// - thorax (mid(IJ, C7) → mid(PX, T8), 139–171 mm): `t` −0.08…0.61, radius 0.45–0.56 L;
/// - clavicle (SC → AC, 123–132 mm): `t` 0.24…0.77, radius 0.06–0.19 L;
/// - upper arm (GH → elbow centre, 218–329 mm): `t` 0.12…0.81, radius 0.08–0.22 L (≤ 56 mm);
/// - forearm (elbow → wrist centre, 209–303 mm): `t` 0.13…0.89, radius 0.08–0.25 L (≤ 61 mm);
/// - hand (wrist centre → mid(MH2, MH5), 49–98 mm): `t` −0.30…0.80, radius 0.18–0.43 L.
///
/// The limb segments' limits (`t` −0.1…1.1, a third of the length) leave out the Lyon set's
/// mid-forearm marker `R.Arm` as an upper-arm marker (`t` 1.16, 0.42 L) and keep it as a
/// forearm one (`t` 0.51, 0.16 L); the thorax's and the hand's, whose markers lie far from
/// their short axes, are wider.
pub fn extent(kind: SegmentKind) -> Extent {
    let (axial, radius) = match kind {
        SegmentKind::Thorax => ([-0.5, 1.5], 0.8),
        SegmentKind::Clavicle => ([-0.25, 1.25], 0.4),
        SegmentKind::UpperArm | SegmentKind::Forearm => ([-0.1, 1.1], 1.0 / 3.0),
        SegmentKind::Hand => ([-0.6, 2.0], 0.8),
    };
    Extent { axial, radius }
}

/// One segment's axis in the lab (the physical one, not the left arm's reflection).
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentAxis {
    /// The arm (the thorax: the first side calibrated).
    pub side: Side,
    /// The segment.
    pub kind: SegmentKind,
    /// Its proximal end: GH, EJC, WJC, SC, or mid(IJ, C7) for the thorax.
    pub proximal: Vector3<f64>,
    /// Its distal end: EJC, WJC, mid(MH2, MH5), AC, or mid(PX, T8).
    pub distal: Vector3<f64>,
}

impl SegmentAxis {
    /// Its length, m.
    pub fn length_m(&self) -> f64 {
        (self.distal - self.proximal).norm()
    }

    /// `p`'s place about the axis: its axial position (0 at the proximal end, 1 at the
    /// distal one) and its distance from the axis's line, m.
    pub fn place(&self, p: &Vector3<f64>) -> (f64, f64) {
        let d = self.distal - self.proximal;
        let t = (p - self.proximal).dot(&d) / d.norm_squared();
        let r = (p - (self.proximal + t * d)).norm();
        (t, r)
    }

    /// Its radius ([`extent`]), m.
    pub fn radius_m(&self) -> f64 {
        extent(self.kind).radius * self.length_m()
    }

    /// Whether `p` lies on the segment ([`extent`]).
    pub fn holds(&self, p: &Vector3<f64>) -> bool {
        let (t, r) = self.place(p);
        let [lo, hi] = extent(self.kind).axial;
        (lo..=hi).contains(&t) && r <= self.radius_m()
    }

    /// How far `p` lies outside the segment's extent, relative to it: at most 1 inside.
    fn excess(&self, p: &Vector3<f64>) -> f64 {
        let (t, r) = self.place(p);
        let [lo, hi] = extent(self.kind).axial;
        let half = (hi - lo) / 2.0;
        let axial = (t - (lo + hi) / 2.0).abs() / half;
        axial.max(r / self.radius_m())
    }

    /// `side upper arm` (the thorax without a side).
    pub fn name(&self) -> String {
        match self.kind {
            SegmentKind::Thorax => "thorax".into(),
            k => format!("{} {}", self.side, k.name()),
        }
    }

    /// How `p` lies about it, for a message: "129 mm from the r upper arm's axis (radius 103
    /// mm), 49 mm beyond the elbow centre (limits: 10 % of its 309 mm short of GH or beyond
    /// the elbow centre)".
    pub fn describe(&self, p: &Vector3<f64>) -> String {
        let (t, r) = self.place(p);
        let (a, b) = self.ends();
        let l = self.length_m();
        let along = if t > 1.0 {
            format!("{:.0} mm beyond {b}", (t - 1.0) * l * 1000.0)
        } else if t < 0.0 {
            format!("{:.0} mm short of {a}", -t * l * 1000.0)
        } else {
            format!("at {:.0} % of the way from {a} to {b}", t * 100.0)
        };
        let [lo, hi] = extent(self.kind).axial;
        format!(
            "{:.0} mm from the {}'s axis (radius {:.0} mm), {along} (limits: {:.0} % of its {:.0} mm short of {a}, {:.0} % beyond {b})",
            r * 1000.0,
            self.name(),
            self.radius_m() * 1000.0,
            -lo * 100.0,
            l * 1000.0,
            (hi - 1.0) * 100.0
        )
    }

    /// The names of its ends.
    pub fn ends(&self) -> (&'static str, &'static str) {
        match self.kind {
            SegmentKind::Thorax => ("mid(IJ, C7)", "mid(PX, T8)"),
            SegmentKind::Clavicle => ("SC", "AC"),
            SegmentKind::UpperArm => ("GH", "the elbow centre"),
            SegmentKind::Forearm => ("the elbow centre", "the wrist centre"),
            SegmentKind::Hand => ("the wrist centre", "mid(MH2, MH5)"),
        }
    }
}

/// A cluster marker's position in the lab, and the segment it is mapped to.
#[derive(Debug, Clone, PartialEq)]
pub struct ClusterMarker {
    /// Canonical name (`RUA1`).
    pub marker: String,
    /// The arm whose calibration holds it.
    pub side: Side,
    /// The segment it is mapped to.
    pub kind: SegmentKind,
    /// Its static position in the lab, m.
    pub position: Vector3<f64>,
}

/// The segments' axes and the cluster markers of the calibrated arms, in the lab.
pub fn geometry(calibrations: &[Calibration]) -> (Vec<SegmentAxis>, Vec<ClusterMarker>) {
    let mut axes = Vec::new();
    let mut markers = Vec::new();
    for (n, cal) in calibrations.iter().enumerate() {
        let lab = |p: Vector3<f64>| cal.mirror.map_or(p, |m| m.apply(&p));
        let at = |s: &SegmentCalibration, name: &str| {
            s.markers
                .iter()
                .position(|m| m == name)
                .map(|i| s.static_frame.rotation * s.local[i] + s.static_frame.origin)
        };
        let along = |s: &SegmentCalibration, length: f64| {
            s.static_frame.origin - s.static_frame.rotation.column(1) * length
        };
        let mut push = |kind, a: Vector3<f64>, b: Vector3<f64>| {
            axes.push(SegmentAxis {
                side: cal.side,
                kind,
                proximal: lab(a),
                distal: lab(b),
            })
        };
        if let Some(t) = cal.thorax.as_ref().filter(|_| n == 0)
            && let (Some(ij), Some(px), Some(c7), Some(t8)) =
                (at(t, "IJ"), at(t, "PX"), at(t, "C7"), at(t, "T8"))
        {
            push(SegmentKind::Thorax, (ij + c7) / 2.0, (px + t8) / 2.0);
        }
        if let Some(c) = cal.clavicle.as_ref()
            && let Some(ac) = at(c, &canonical(cal.side, SegmentKind::Clavicle, "AC"))
        {
            push(SegmentKind::Clavicle, c.static_frame.origin, ac);
        }
        let ua = &cal.upper_arm;
        push(
            SegmentKind::UpperArm,
            ua.static_frame.origin,
            along(ua, cal.upper_arm_length_m),
        );
        let fa = &cal.forearm;
        push(
            SegmentKind::Forearm,
            fa.static_frame.origin,
            along(fa, cal.forearm_length_m),
        );
        if let (Some(h), Some(l)) = (cal.hand.as_ref(), cal.hand_length_m) {
            push(SegmentKind::Hand, h.static_frame.origin, along(h, l));
        }
        for s in cal.segments() {
            if s.kind == SegmentKind::Thorax && n > 0 {
                continue;
            }
            for (name, local) in s.markers.iter().zip(&s.local) {
                if s.kind.is_cluster_marker(name) {
                    markers.push(ClusterMarker {
                        marker: name.clone(),
                        side: cal.side,
                        kind: s.kind,
                        position: lab(s.static_frame.rotation * local + s.static_frame.origin),
                    });
                }
            }
        }
    }
    (axes, markers)
}

/// A cluster marker that does not lie on its segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Misplaced {
    /// Canonical name (`RUA1`).
    pub marker: String,
    /// The segment it is mapped to.
    pub segment: SegmentAxis,
    /// The segment it lies on instead (the one whose axis it is nearest, relative to its
    /// radius), if any.
    pub lies_on: Option<SegmentAxis>,
    /// What it is: where it lies about both.
    pub message: String,
}

/// The cluster markers of `calibrations` that do not lie on their segment.
pub fn misplaced(calibrations: &[Calibration]) -> Vec<Misplaced> {
    let (axes, markers) = geometry(calibrations);
    let mut out = Vec::new();
    for m in &markers {
        let Some(own) = axes
            .iter()
            .find(|a| a.kind == m.kind && (a.side == m.side || a.kind == SegmentKind::Thorax))
        else {
            continue;
        };
        if own.holds(&m.position) {
            continue;
        }
        let lies_on = axes
            .iter()
            .filter(|a| *a != own && a.holds(&m.position))
            .min_by(|a, b| a.excess(&m.position).total_cmp(&b.excess(&m.position)))
            .cloned();
        let message = match &lies_on {
            Some(o) => format!(
                "{} is mapped to the {} but lies on the {}: {}; {}",
                m.marker,
                own.name(),
                o.name(),
                own.describe(&m.position),
                o.describe(&m.position),
            ),
            None => format!(
                "{} lies off the {}, and on no other segment: {}",
                m.marker,
                own.name(),
                own.describe(&m.position)
            ),
        };
        out.push(Misplaced {
            marker: m.marker.clone(),
            segment: own.clone(),
            lies_on,
            message,
        });
    }
    out
}

/// The calibration's check of `model`'s cluster markers ([`misplaced`]): a marker that lies on
/// another segment than its own is refused, naming both; one that lies on none is warned
/// (`off-segment`).
pub(crate) fn check(
    model: &super::SubjectModel,
    file: &std::path::Path,
) -> Result<Vec<Warning>, super::AnalyzeError> {
    let mut warnings = Vec::new();
    for m in misplaced(&model.calibrations) {
        let message = match model.subject.labels.get(&m.marker) {
            Some(label) => m
                .message
                .replacen(&m.marker, &format!("{} ('{label}')", m.marker), 1),
            None => m.message.clone(),
        };
        match &m.lies_on {
            Some(other) => {
                return Err(crate::subject::ConfigError::new(
                    &model.subject_path,
                    format!("labels.{}", m.marker),
                    format!(
                        "{message}, in the static trial {}: map it to the {} (or check its label)",
                        file.display(),
                        other.name()
                    ),
                )
                .into());
            }
            None => warnings.push(
                Warning::new(
                    WarningKind::OffSegment,
                    format!("{message}: check its label, or that it is fixed to this segment"),
                )
                .file(file)
                .side(m.segment.side)
                .segment(m.segment.kind.name())
                .markers(std::slice::from_ref(&m.marker)),
            ),
        }
    }
    Ok(warnings)
}

/// A static marker that sits still while the others move ([`FROZEN_RMS_MM`]), or at the lab's
/// origin ([`ORIGIN_RADIUS_MM`]): a placeholder, not a marker on the subject.
#[derive(Debug, Clone, PartialEq)]
pub struct FrozenMarker {
    /// Its index in the static trial.
    pub index: usize,
    /// Its label.
    pub label: String,
    /// Its RMS distance from its mean position over the static trial, mm.
    pub rms_mm: f64,
    /// Its mean position, m.
    pub mean: Vector3<f64>,
}

/// A static marker that moves less than this (RMS about its mean over the whole static
/// trial, seen in at least [`FROZEN_MIN_FRAMES`] frames), mm, while the others move
/// ([`MOVING_RMS_MM`]), is frozen. Measured: the Rancho static's placeholder `T3`, 0.002 mm;
/// the stillest real markers, on a wheelchair's frame, 0.015 mm (racing static) and 0.08 mm
/// (Lyon); on a subject, 1 mm and more.
pub const FROZEN_RMS_MM: f64 = 0.01;

/// A marker seen in fewer frames than this is never called still (one frame does not move).
pub const FROZEN_MIN_FRAMES: usize = 10;

/// The median movement of the static trial's markers above which a marker that does not move
/// is frozen, mm.
pub const MOVING_RMS_MM: f64 = 0.1;

/// A static marker whose mean position lies this close to the lab's origin is a placeholder,
/// mm.
pub const ORIGIN_RADIUS_MM: f64 = 50.0;

/// Each marker's RMS distance from its mean over its seen frames, m (`None`: never seen).
pub fn movement(data: &MarkerData) -> Vec<Option<(f64, Vector3<f64>)>> {
    (0..data.labels.len())
        .map(|i| {
            let mean = data.mean(i)?;
            let (sq, n) = data.positions[i]
                .iter()
                .filter(|p| p.iter().all(|c| c.is_finite()))
                .fold((0.0, 0usize), |(s, n), p| {
                    (s + (p - mean).norm_squared(), n + 1)
                });
            Some(((sq / n as f64).sqrt(), mean))
        })
        .collect()
}

/// The static trial's frozen markers ([`FrozenMarker`]).
pub fn frozen_markers(data: &MarkerData) -> Vec<FrozenMarker> {
    let moves = movement(data);
    let mut rms: Vec<f64> = moves.iter().flatten().map(|(r, _)| *r).collect();
    if rms.is_empty() {
        return Vec::new();
    }
    let mid = rms.len() / 2;
    let median = *rms.select_nth_unstable_by(mid, f64::total_cmp).1;
    moves
        .iter()
        .enumerate()
        .filter_map(|(index, m)| {
            let (r, mean) = (*m)?;
            let seen = data.positions[index]
                .iter()
                .filter(|p| p.iter().all(|c| c.is_finite()))
                .count();
            let still = r * 1000.0 < FROZEN_RMS_MM
                && median * 1000.0 > MOVING_RMS_MM
                && seen >= FROZEN_MIN_FRAMES;
            (still || mean.norm() * 1000.0 < ORIGIN_RADIUS_MM).then(|| FrozenMarker {
                index,
                label: data.labels[index].clone(),
                rms_mm: r * 1000.0,
                mean,
            })
        })
        .collect()
}

/// A proposed cluster marker that lies on another segment ([`place_proposed`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Moved {
    /// Its proposed canonical name (`RUA1`).
    pub from: String,
    /// Its new canonical name on the segment it lies on (`RFA1`); `None`: left out.
    pub to: Option<String>,
    /// Its label.
    pub label: String,
    /// Why, for the proposal: where it lies about both segments.
    pub note: String,
}

/// For `armdyn init`: moves each cluster marker of `subject`'s label map that lies on another
/// segment than the one proposed ([`misplaced`], on the static trial's mean positions, each
/// side calibrated as `analyze` calibrates it) to that segment's first free cluster name, or
/// leaves it out when it has none; `subject.labels` is updated. A side that cannot be
/// calibrated as proposed is not checked (the proposal's check says why).
pub fn place_proposed(
    subject: &mut crate::subject::SubjectFile,
    markers: &MarkerData,
) -> Vec<Moved> {
    let calibrations: Vec<Calibration> = subject
        .sides
        .iter()
        .filter_map(|&side| {
            crate::kinematics::calibration::calibrate(
                markers,
                side,
                &subject.labels,
                subject.processing.shoulder_centre,
            )
            .ok()
        })
        .collect();
    let mut out = Vec::new();
    for m in misplaced(&calibrations) {
        let (Some(other), Some(label)) = (&m.lies_on, subject.labels.get(&m.marker).cloned())
        else {
            continue;
        };
        let to = (1..=crate::kinematics::calibration::MAX_CLUSTER_MARKERS)
            .map(|k| {
                canonical(
                    other.side,
                    other.kind,
                    &format!("{}{k}", other.kind.cluster_prefix()),
                )
            })
            .find(|n| {
                !subject.labels.contains_key(n) && markers.find(n, &subject.labels).is_none()
            });
        subject.labels.remove(&m.marker);
        if let Some(to) = &to {
            subject.labels.insert(to.clone(), label.clone());
        }
        let message = m
            .message
            .replacen(&m.marker, &format!("'{label}' (as {})", m.marker), 1);
        out.push(Moved {
            note: match &to {
                Some(to) => format!("{message}: proposed as {to}"),
                None => format!(
                    "{message}: left out ({} has no free cluster name)",
                    other.name()
                ),
            },
            from: m.marker,
            to,
            label,
        });
    }
    out
}

//! Quality stage: what the analysis can say about its own result — tracking residuals per
//! segment, the markers used, gimbal lock, and Winter's suggested cutoff.

use crate::kinematics::angles::JointAngles;
use crate::kinematics::calibration::Calibration;
use crate::kinematics::markers::{MarkerData, Timeline};
use crate::kinematics::tracking::SegmentTrack;
use crate::model::Side;
use crate::warning::{Warning, WarningKind};
use serde::Serialize;

/// Winter's residual analysis (Winter 2009, §3.4.4.3) over the coordinates of the upper-arm
/// tracking markers (their longest gap-free run, at most 3 000 frames), cutoffs 1–20 Hz in
/// 0.5 Hz steps below Nyquist: the median of the suggested cutoffs.
pub(crate) fn suggest_cutoff(
    markers: &MarkerData,
    cal: &Calibration,
    labels: &std::collections::BTreeMap<String, String>,
) -> Option<f64> {
    let nyquist = markers.rate_hz / 2.0;
    let cutoffs: Vec<f64> = (2..=40)
        .map(|k| k as f64 * 0.5)
        .filter(|f| *f < 0.9 * nyquist)
        .collect();
    let mut found = Vec::new();
    for name in &cal.upper_arm.markers {
        let Some(i) = markers.find(name, labels) else {
            continue;
        };
        for c in 0..3 {
            let x: Vec<f64> = markers.positions[i].iter().map(|p| p[c]).collect();
            let Some(run) = armdyn_signal::finite_runs(&x)
                .into_iter()
                .max_by_key(|r| r.len)
            else {
                continue;
            };
            if run.len < 50 {
                continue;
            }
            let seg = &x[run.start..run.start + run.len.min(3_000)];
            if let Ok(r) = armdyn_signal::residual_analysis(seg, markers.rate_hz, &cutoffs)
                && let Some(fc) = r.suggested_cutoff_hz
            {
                found.push(fc);
            }
        }
    }
    if found.is_empty() {
        return None;
    }
    found.sort_by(f64::total_cmp);
    Some(found[found.len() / 2])
}

/// How well a segment's markers fitted a rigid body over a trial.
#[derive(Debug, Clone, Serialize)]
pub struct SegmentQuality {
    /// Side and segment, e.g. `r upper arm`.
    pub segment: String,
    /// Frames with a pose.
    pub tracked_frames: usize,
    /// Mean RMS residual of the cluster fit, mm.
    pub mean_residual_mm: f64,
    /// Largest RMS residual, mm.
    pub max_residual_mm: f64,
    /// The markers that tracked it (canonical names).
    pub markers: Vec<String>,
}

/// A segment's tracking quality over a trial.
pub(crate) fn quality(side: Side, t: &SegmentTrack) -> SegmentQuality {
    let v: Vec<f64> = t.rms_m.iter().copied().filter(|x| x.is_finite()).collect();
    SegmentQuality {
        segment: format!("{side} {}", t.kind.name()),
        tracked_frames: v.len(),
        mean_residual_mm: if v.is_empty() {
            f64::NAN
        } else {
            1000.0 * v.iter().sum::<f64>() / v.len() as f64
        },
        max_residual_mm: if v.is_empty() {
            f64::NAN
        } else {
            1000.0 * v.iter().copied().fold(0.0, f64::max)
        },
        markers: t.markers.clone(),
    }
}

/// One warning per frame range where a joint's sequence is at gimbal lock.
pub(crate) fn gimbal_warnings(
    side: Side,
    joint: &str,
    a: &JointAngles,
    timeline: &Timeline,
    file: &std::path::Path,
) -> Vec<Warning> {
    let mut out = Vec::new();
    let mut start = None;
    for (k, &g) in a
        .gimbal_lock
        .iter()
        .chain(std::iter::once(&false))
        .enumerate()
    {
        match (g, start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                let span = timeline.span(s, k - 1);
                out.push(
                    Warning::new(
                        WarningKind::GimbalLock,
                        format!(
                            "{side} {joint}: the {} sequence is at gimbal lock in {span} (first and third angles not separable there; try another sequence)",
                            a.sequence
                        ),
                    )
                    .file(file)
                    .side(side)
                    .frames(span),
                );
                start = None;
            }
            _ => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::Sequence;
    use std::path::Path;
    #[test]
    fn gimbal_lock_ranges_are_named() {
        let a = JointAngles {
            sequence: Sequence::ZXY,
            angles: vec![[0.0; 3]; 6],
            gimbal_lock: vec![false, true, true, false, false, true],
        };
        let tl = Timeline {
            rate_hz: 100.0,
            first_frame: 1,
            offset: 0,
            frames: 6,
        };
        let w = gimbal_warnings(Side::Right, "shoulder", &a, &tl, Path::new("t.c3d"));
        assert_eq!(w.len(), 2);
        assert!(
            w[0].message.contains("frames 2–3 (0.010–0.020 s)") && w[0].message.contains("Z-X-Y"),
            "{}",
            w[0]
        );
        assert_eq!(w[1].frames.unwrap().first, 6);
        let none = JointAngles {
            gimbal_lock: vec![false; 6],
            ..a
        };
        assert!(
            gimbal_warnings(Side::Right, "shoulder", &none, &tl, Path::new("t.c3d")).is_empty()
        );
    }
}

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
    let mut analyser = armdyn_signal::ResidualAnalyser::new(markers.rate_hz, &cutoffs).ok()?;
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
            if let Ok(r) = analyser.analyse(seg)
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
    /// Frames whose pose was fitted from fewer than 3 of the segment's own measured markers
    /// (the rest filled by a cubic, or a 3-marker cluster's pose left out and bridged): a
    /// reconstruction, not a measurement.
    pub reconstructed_frames: usize,
    /// Each marker's distance from where the pose puts it, over the frames it was seen.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub marker_residuals: Vec<MarkerResidual>,
    /// The segment's proximal joint: the distance between its centre as this segment carries
    /// it and as the proximal segment does (0 with the chain solver, by construction; the
    /// segment-wise fit lets skin motion pull them apart).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joint_gap: Option<JointGap>,
}

/// One marker's fit residual over a trial.
#[derive(Debug, Clone, Serialize)]
pub struct MarkerResidual {
    /// Canonical name.
    pub marker: String,
    /// RMS over the frames it was seen, mm.
    pub rms_mm: f64,
    /// Largest, mm.
    pub max_mm: f64,
}

/// The gap at a joint between the centre two segments carry (`|o_distal − T_proximal·c|`,
/// with `c` the centre in the proximal segment's frame from the static trial).
#[derive(Debug, Clone, Serialize)]
pub struct JointGap {
    /// `shoulder`, `elbow` or `wrist`.
    pub joint: String,
    /// RMS over the frames both segments have a pose, mm.
    pub rms_mm: f64,
    /// Largest, mm.
    pub max_mm: f64,
}

impl JointGap {
    /// The gap at `joint` between `proximal` (carrying the centre at `centre_m`, its own
    /// frame) and `distal` (whose origin is the centre).
    pub(crate) fn between(
        joint: &str,
        proximal: &SegmentTrack,
        distal: &SegmentTrack,
        centre_m: &nalgebra::Vector3<f64>,
    ) -> Option<JointGap> {
        let d = proximal
            .rotation
            .iter()
            .zip(&proximal.origin)
            .zip(&distal.origin)
            .map(|((r, o), od)| (o + r * centre_m - od).norm());
        rms_max_mm(d).map(|(rms_mm, max_mm)| JointGap {
            joint: joint.to_string(),
            rms_mm,
            max_mm,
        })
    }
}

/// The RMS and largest of the finite distances `d` (m), in mm; `None` when none is finite.
fn rms_max_mm(d: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut n, mut ss, mut max) = (0usize, 0.0, 0.0f64);
    for x in d.filter(|x| x.is_finite()) {
        n += 1;
        ss += x * x;
        max = max.max(x);
    }
    (n > 0).then(|| (1000.0 * (ss / n as f64).sqrt(), 1000.0 * max))
}

/// A segment's tracking quality over a trial (`gap`: at its proximal joint).
pub(crate) fn quality(side: Side, t: &SegmentTrack, gap: Option<JointGap>) -> SegmentQuality {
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
        reconstructed_frames: t.reconstructed.iter().filter(|&&r| r).count(),
        marker_residuals: t
            .markers
            .iter()
            .zip(&t.marker_residual_m)
            .filter_map(|(m, r)| {
                rms_max_mm(r.iter().copied()).map(|(rms_mm, max_mm)| MarkerResidual {
                    marker: m.clone(),
                    rms_mm,
                    max_mm,
                })
            })
            .collect(),
        joint_gap: gap,
    }
}

/// The maximal runs of frames `0..n` where `hit` holds.
pub(crate) fn runs(n: usize, hit: impl Fn(usize) -> bool) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = None;
    for k in 0..=n {
        match (k < n && hit(k), start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                out.push(s..k);
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// One `gimbal-lock` warning for the runs of frames that `flags` marks, each run's detail
/// from `detail`.
fn flagged_runs(
    side: Side,
    flags: &[bool],
    timeline: &Timeline,
    file: &std::path::Path,
    what: String,
    advice: &str,
    detail: impl Fn(std::ops::Range<usize>) -> String,
) -> Vec<Warning> {
    let episodes: Vec<_> = runs(flags.len(), |k| flags[k])
        .into_iter()
        .map(|r| (timeline.span(r.start, r.end - 1), detail(r)))
        .collect();
    crate::warning::Warning::from_episodes(WarningKind::GimbalLock, what, advice, &episodes)
        .map(|w| w.file(file).side(side))
        .into_iter()
        .collect()
}

/// One warning for the frame ranges where a joint's sequence is at or near gimbal lock.
pub(crate) fn gimbal_warnings(
    side: Side,
    joint: &str,
    a: &JointAngles,
    timeline: &Timeline,
    file: &std::path::Path,
) -> Vec<Warning> {
    flagged_runs(
        side,
        &a.gimbal_lock,
        timeline,
        file,
        format!(
            "{side} {joint}: the {} sequence is at or near gimbal lock (its middle angle within {}° of the singular value)",
            a.sequence,
            crate::kinematics::angles::NEAR_LOCK_DEG
        ),
        "the first and third angles are unreliable there, only their combination is meaningful; try another sequence",
        |r| {
            let worst = r
                .map(|k| a.angles[k][1].to_degrees())
                .map(|b| {
                    if a.sequence.is_euler() {
                        b.min(180.0 - b)
                    } else {
                        90.0 - b.abs()
                    }
                })
                .fold(f64::INFINITY, f64::min);
            format!("{worst:.1}° from the lock")
        },
    )
}

/// One warning for the frames where a joint's first and third angles were brought back to
/// their principal values near the lock (a 360° step in each, [`crate::kinematics::angles::REWRAP_DEG`]).
pub(crate) fn rewrap_warnings(
    side: Side,
    joint: &str,
    a: &JointAngles,
    timeline: &Timeline,
    file: &std::path::Path,
) -> Vec<Warning> {
    let names = crate::kinematics::angles::component_names(a.sequence);
    flagged_runs(
        side,
        &a.rewrapped,
        timeline,
        file,
        format!(
            "{side} {joint}: {} and {} pass within {}° of the {} sequence's lock and had gathered a full turn: they step back by 360° to their principal values",
            names[0],
            names[2],
            crate::kinematics::angles::REWRAP_DEG,
            a.sequence
        ),
        "near the lock the two angles swing together and only their combination is meaningful; a sequence whose lock the movement avoids reads more easily",
        |r| {
            format!(
                "{} {:.1}° there",
                names[1],
                a.angles[r.start][1].to_degrees()
            )
        },
    )
}

/// The fastest joint rotation accepted between two frames, °/s: beyond it an angle has
/// jumped (a swapped or glitching marker, a frame flip) rather than moved. The fastest
/// recorded upper-limb rotations, the shoulder's internal rotation in a baseball pitch, reach
/// about 7 000°/s (Fleisig et al. 1995, Am J Sports Med 23:233); everyday and clinical tasks
/// stay under 1 000°/s.
pub const MAX_ANGULAR_SPEED_DEG_S: f64 = 3000.0;

/// One warning per run of frames where a joint angle changes faster than
/// [`MAX_ANGULAR_SPEED_DEG_S`] between consecutive frames (frames near gimbal lock, already
/// named, are left out).
pub(crate) fn angle_jumps(
    side: Side,
    joint: &str,
    a: &JointAngles,
    timeline: &Timeline,
    file: &std::path::Path,
) -> Vec<Warning> {
    let limit = MAX_ANGULAR_SPEED_DEG_S.to_radians() / timeline.rate_hz;
    let names = crate::kinematics::angles::component_names(a.sequence);
    let n = a.angles.len();
    // Per frame k ≥ 1: the largest step from k − 1, and which angle made it.
    let step = |k: usize| -> Option<(f64, usize)> {
        if a.gimbal_lock[k] || a.gimbal_lock[k - 1] || a.rewrapped[k] {
            return None;
        }
        (0..3)
            .map(|i| ((a.angles[k][i] - a.angles[k - 1][i]).abs(), i))
            .filter(|(d, _)| d.is_finite())
            .max_by(|x, y| x.0.total_cmp(&y.0))
    };
    // Branch-free comparisons find the (rare) jumps: one pass over the trial says whether
    // there are any, and only then are the frames examined.
    let jumps_at = |p: &[f64; 3], q: &[f64; 3]| {
        let jump = |i: usize| {
            let d = (q[i] - p[i]).abs();
            (d > limit) & (d < f64::INFINITY)
        };
        jump(0) | jump(1) | jump(2)
    };
    let any = a
        .angles
        .windows(2)
        .fold(false, |any, w| any | jumps_at(&w[0], &w[1]));
    let jumps = (1..if any { n } else { 1 }).filter(|&k| jumps_at(&a.angles[k - 1], &a.angles[k]));
    let mut episodes = Vec::new();
    let mut run: Option<(usize, usize, f64, usize)> = None;
    for hit in jumps
        .filter_map(|k| step(k).filter(|s| s.0 > limit).map(|(d, i)| (k, d, i)))
        .map(Some)
        .chain([None])
    {
        match (hit, &mut run) {
            (Some((k, d, i)), Some((_, last, worst, which))) if k - *last <= 5 => {
                *last = k;
                if d > *worst {
                    (*worst, *which) = (d, i);
                }
            }
            (hit, r) => {
                if let Some((first, last, worst, which)) = r.take() {
                    episodes.push((
                        timeline.span(first - 1, last),
                        format!(
                            "{} by {:.1}° ({:.0}°/s)",
                            names[which],
                            worst.to_degrees(),
                            worst.to_degrees() * timeline.rate_hz
                        ),
                    ));
                }
                if let Some((k, d, i)) = hit {
                    *r = Some((k, k, d, i));
                }
            }
        }
    }
    crate::warning::Warning::from_episodes(
        WarningKind::AngleJump,
        format!("{side} {joint}: an angle jumps between frames, faster than {MAX_ANGULAR_SPEED_DEG_S}°/s"),
        "a swapped or glitching marker, or a frame flip; the loads there are suspect",
        &episodes,
    )
    .map(|w| w.file(file).side(side))
    .into_iter()
    .collect()
}

/// The largest elbow carrying angle (its abduction–adduction, the X angle of a Cardan
/// sequence) a result may show, degrees, either way. In life the carrying angle is 5–20° at
/// full extension and the elbow's varus–valgus laxity a few degrees; skin markers add a few
/// more. Beyond 30° the angle is not the bones' motion: a flexion axis (EL–EM) that is off the
/// true one turns flexion into carrying angle (kinematic cross-talk), or a cluster slides on
/// the skin.
pub const MAX_ELBOW_CARRYING_DEG: f64 = 30.0;

/// One warning for the runs of frames where the elbow's carrying angle is beyond
/// ±[`MAX_ELBOW_CARRYING_DEG`] (Euler sequences, which have no carrying angle, are not
/// checked).
pub(crate) fn elbow_carrying_range(
    side: Side,
    a: &JointAngles,
    timeline: &Timeline,
    file: &std::path::Path,
) -> Vec<Warning> {
    if a.sequence.is_euler() {
        return Vec::new();
    }
    let Some(i) = crate::kinematics::angles::component_names(a.sequence)
        .iter()
        .position(|c| *c == "aa")
    else {
        return Vec::new();
    };
    let limit = MAX_ELBOW_CARRYING_DEG.to_radians();
    let out = |k: usize| a.angles[k][i].abs() > limit && a.angles[k][i].is_finite();
    let runs = runs(a.angles.len(), out);
    let episodes: Vec<(crate::warning::FrameSpan, String)> = runs
        .iter()
        .map(|r| {
            let worst = a.angles[r.clone()]
                .iter()
                .map(|x| x[i])
                .max_by(|x, y| x.abs().total_cmp(&y.abs()))
                .unwrap_or(f64::NAN);
            (
                timeline.span(r.start, r.end - 1),
                format!("up to {:.0}°", worst.to_degrees()),
            )
        })
        .collect();
    let worst = episodes_worst(a, &runs, i);
    crate::warning::Warning::from_episodes(
        WarningKind::AngleRange,
        format!(
            "{side} elbow: the carrying angle (aa) reaches {worst:.0}°, beyond ±{MAX_ELBOW_CARRYING_DEG}° (it is 5–20° at full extension, with a few degrees of laxity)"
        ),
        "not the bones' motion: a flexion axis (EL–EM) off the true one turns flexion into carrying angle, or a cluster slides on the skin; the elbow's aa and rot there, and the elbow and wrist loads in anatomical axes, are suspect: check the epicondyles (markers or probed points)",
        &episodes,
    )
    .map(|w| w.file(file).side(side).segment("forearm"))
    .into_iter()
    .collect()
}

/// The carrying angle of largest magnitude over `runs`, degrees (signed).
fn episodes_worst(a: &JointAngles, runs: &[std::ops::Range<usize>], i: usize) -> f64 {
    runs.iter()
        .flat_map(|r| a.angles[r.clone()].iter().map(|x| x[i]))
        .max_by(|x, y| x.abs().total_cmp(&y.abs()))
        .unwrap_or(f64::NAN)
        .to_degrees()
}

/// A load with three significant digits (0.0123, 1.23, 123).
fn significant(x: f64) -> String {
    let digits = (2 - x.abs().log10().floor() as i32).clamp(0, 6) as usize;
    format!("{x:.digits$}")
}

/// A load that departs from the median of its ±[`SPIKE_HALF_WINDOW`] neighbouring frames by
/// more than this fraction of its trial's peak (and by [`SPIKE_MAD_FACTOR`] of its typical
/// departure) is a spike: a real load rises and falls over more frames than that.
pub const SPIKE_FRACTION_OF_PEAK: f64 = 0.25;
/// Half the width of the running median that a spike is measured against, frames.
pub const SPIKE_HALF_WINDOW: usize = 5;
/// A spike departs from the running median by at least this many times the trial's typical
/// roughness (the median departure of a frame from the line through its two neighbours).
pub const SPIKE_MAD_FACTOR: f64 = 20.0;

/// An angle jump or load spike over frames where a segment's pose is reconstructed (fitted
/// from fewer than 3 of its own markers: a cubic fill, a 3-marker pose left out and bridged)
/// says so: a step of the fill, not a marker artefact.
pub(crate) fn note_reconstructed(w: &mut Warning, reconstructed: &[bool], timeline: &Timeline) {
    if !matches!(w.kind, WarningKind::AngleJump | WarningKind::LoadSpike) {
        return;
    }
    let Some(span) = w.frames else { return };
    let first = timeline.frame_number(0);
    let (a, b) = (
        span.first.saturating_sub(first),
        span.last.saturating_sub(first),
    );
    let count = (a..=b.min(reconstructed.len().saturating_sub(1)))
        .filter(|&k| reconstructed.get(k) == Some(&true))
        .count();
    if count > 0 {
        w.message.push_str(&format!(
            " ({count} of these frames have a reconstructed pose, fitted from fewer than 3 of its segment's own markers: a step of the fill, not a marker artefact)"
        ));
    }
}

/// One warning per run of frames where a joint's force or moment magnitude spikes.
pub(crate) fn load_spikes(
    side: Side,
    joint: &str,
    loads: &crate::model::JointLoads,
    timeline: &Timeline,
    file: &std::path::Path,
) -> Vec<Warning> {
    let mut out = Vec::new();
    for (what, unit, series) in [
        ("force", "N", &loads.lab.force),
        ("moment", "N·m", &loads.lab.moment),
    ] {
        let x: Vec<f64> = series.iter().map(|v| v.norm()).collect();
        let n = x.len();
        if n < 2 * SPIKE_HALF_WINDOW + 1 {
            continue;
        }
        let peak = x
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        if peak <= 0.0 {
            continue;
        }
        // The departure from the line through the neighbours, |x_k − (x_{k−1} + x_{k+1})/2|:
        // its median is the trial's typical roughness, and a spike's edges stand out in it by
        // at least half the spike's height, so only those frames need the running median.
        let edge = |k: usize| -> f64 {
            let d = match (k.checked_sub(1).map(|j| x[j]), x.get(k + 1).copied()) {
                (Some(a), Some(b)) => x[k] - 0.5 * (a + b),
                (Some(a), None) | (None, Some(a)) => x[k] - a,
                (None, None) => 0.0,
            };
            d.abs()
        };
        let edges: Vec<f64> = (0..n).map(edge).collect();
        let mut roughness: Vec<f64> = edges.iter().copied().filter(|v| v.is_finite()).collect();
        if roughness.is_empty() {
            continue;
        }
        let mid = roughness.len() / 2;
        let typical = *roughness.select_nth_unstable_by(mid, f64::total_cmp).1;
        drop(roughness);
        let limit = (SPIKE_FRACTION_OF_PEAK * peak).max(SPIKE_MAD_FACTOR * typical);
        let mut window = Vec::with_capacity(2 * SPIKE_HALF_WINDOW + 1);
        // Signed: the load minus its running median, at the candidate frames only (the rest
        // cannot be spikes).
        let departures = (0..n)
            .filter(|&k| x[k].is_finite() && edges[k] > 0.5 * limit)
            .map(|k| {
                let (a, b) = (
                    k.saturating_sub(SPIKE_HALF_WINDOW),
                    (k + SPIKE_HALF_WINDOW + 1).min(n),
                );
                window.clear();
                window.extend(x[a..b].iter().copied().filter(|v| v.is_finite()));
                let mid = window.len() / 2;
                let median = *window.select_nth_unstable_by(mid, f64::total_cmp).1;
                (k, x[k] - median)
            })
            // Upward only: a magnitude dips towards 0 in a V wherever the vector passes near
            // zero (its components change sign), which is motion, not an artefact.
            .filter(|(_, d)| *d > limit);
        let mut episodes = Vec::new();
        // (first, last, worst frame, its departure)
        let mut run: Option<(usize, usize, usize, f64)> = None;
        for hit in departures.map(Some).chain([None]) {
            match (&mut run, hit) {
                (Some((_, last, worst, worst_d)), Some((k, d)))
                    if k - *last <= SPIKE_HALF_WINDOW =>
                {
                    *last = k;
                    if d > *worst_d {
                        (*worst, *worst_d) = (k, d);
                    }
                }
                (r, hit) => {
                    if let Some((first, last, worst, worst_d)) = r.take() {
                        episodes.push((
                            timeline.span(first, last),
                            format!(
                                "{} {unit} against {} {unit} around it",
                                significant(x[worst]),
                                significant(x[worst] - worst_d)
                            ),
                        ));
                    }
                    if let Some((k, d)) = hit {
                        *r = Some((k, k, k, d));
                    }
                }
            }
        }
        out.extend(
            crate::warning::Warning::from_episodes(
                WarningKind::LoadSpike,
                format!(
                    "{side} {joint}: the {what} magnitude spikes (the trial's peak is {} {unit})",
                    significant(peak)
                ),
                "a marker artefact differentiated twice, or a real impact: check the markers there",
                &episodes,
            )
            .map(|w| w.file(file).side(side)),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::JointLoads;
    use nalgebra::Vector3;

    fn timeline(frames: usize) -> Timeline {
        Timeline {
            rate_hz: 100.0,
            first_frame: 1,
            offset: 0,
            start_s: 0.0,
            frames,
        }
    }

    /// A load spike over reconstructed frames says so; one elsewhere, or another kind, not.
    #[test]
    fn a_spike_over_a_reconstructed_pose_is_named_as_such() {
        let tl = timeline(100);
        let mut recon = vec![false; 100];
        recon[40..45].fill(true);
        let spike = |a: usize, b: usize, kind: WarningKind| {
            Warning::new(kind, "r elbow: force spikes".to_string()).frames(tl.span(a, b))
        };
        let mut w = spike(41, 43, WarningKind::LoadSpike);
        note_reconstructed(&mut w, &recon, &tl);
        assert!(
            w.message
                .contains("3 of these frames have a reconstructed pose"),
            "{w}"
        );
        let mut w = spike(60, 62, WarningKind::AngleJump);
        note_reconstructed(&mut w, &recon, &tl);
        assert!(!w.message.contains("reconstructed"), "{w}");
        let mut w = spike(41, 43, WarningKind::MarkerOutlier);
        note_reconstructed(&mut w, &recon, &tl);
        assert!(!w.message.contains("reconstructed"), "{w}");
        let mut w = spike(41, 43, WarningKind::LoadSpike);
        note_reconstructed(&mut w, &[], &tl);
        assert!(!w.message.contains("reconstructed"), "{w}");
    }

    /// A carrying angle that swings to 45° in two pushes (frames 21–40 and 121–140 of 200 at
    /// 100 Hz) is named once with both runs and its worst value; one that stays within 25° is
    /// not, nor is an Euler sequence (which has no carrying angle).
    #[test]
    fn an_elbow_carrying_angle_out_of_range_is_named() {
        let n = 200;
        let angles: Vec<[f64; 3]> = (0..n)
            .map(|k| {
                let aa = if (20..40).contains(&k) || (120..140).contains(&k) {
                    45.0
                } else {
                    12.0
                };
                [1.0, f64::to_radians(aa), 2.0]
            })
            .collect();
        let a = JointAngles {
            sequence: Sequence::ZXY,
            angles,
            gimbal_lock: vec![false; n],
            rewrapped: vec![false; n],
        };
        let w = elbow_carrying_range(Side::Right, &a, &timeline(n), Path::new("t.c3d"));
        assert_eq!(w.len(), 1, "{w:?}");
        assert_eq!(w[0].kind, WarningKind::AngleRange);
        let span = w[0].frames.unwrap();
        assert_eq!((span.first, span.last), (21, 140), "{}", w[0]);
        assert!(
            w[0].message
                .contains("r elbow: the carrying angle (aa) reaches 45°")
                && w[0].message.contains(" 2 times"),
            "{}",
            w[0]
        );
        let within = JointAngles {
            angles: a
                .angles
                .iter()
                .map(|v| [v[0], v[1].min(25f64.to_radians()), v[2]])
                .collect(),
            ..a.clone()
        };
        assert!(
            elbow_carrying_range(Side::Right, &within, &timeline(n), Path::new("t.c3d")).is_empty()
        );
        let euler = JointAngles {
            sequence: Sequence::YXY,
            ..a
        };
        assert!(
            elbow_carrying_range(Side::Right, &euler, &timeline(n), Path::new("t.c3d")).is_empty()
        );
    }

    /// A smooth angle with one 2-frame glitch of 40° (4 000°/s at 100 Hz): named once, with
    /// its frames; the smooth part (up to 300°/s) is not.
    #[test]
    fn an_angle_jump_is_named() {
        let n = 200;
        let mut angles: Vec<[f64; 3]> = (0..n)
            .map(|k| {
                let t = k as f64 / 100.0;
                [(60.0 * (3.0 * t).sin()).to_radians(), 0.1, 0.2]
            })
            .collect();
        for a in &mut angles[100..102] {
            a[0] += 40f64.to_radians();
        }
        let a = JointAngles {
            sequence: Sequence::ZXY,
            angles,
            gimbal_lock: vec![false; n],
            rewrapped: vec![false; n],
        };
        let w = angle_jumps(Side::Left, "wrist", &a, &timeline(n), Path::new("t.c3d"));
        assert_eq!(w.len(), 1, "{w:?}");
        let span = w[0].frames.unwrap();
        assert_eq!((span.first, span.last), (100, 103), "{}", w[0]);
        // The jump out (frame 100) and back (102), 2 frames apart: one episode.
        assert!(
            w[0].episodes.is_empty() && !w[0].message.contains(" times"),
            "{}",
            w[0]
        );
        assert!(
            w[0].message.contains("l wrist") && w[0].message.contains("fe by"),
            "{}",
            w[0]
        );
        let smooth = JointAngles {
            angles: a
                .angles
                .iter()
                .enumerate()
                .map(|(k, v)| {
                    if (100..102).contains(&k) {
                        [v[0] - 40f64.to_radians(), v[1], v[2]]
                    } else {
                        *v
                    }
                })
                .collect(),
            ..a
        };
        assert!(
            angle_jumps(
                Side::Left,
                "wrist",
                &smooth,
                &timeline(n),
                Path::new("t.c3d")
            )
            .is_empty()
        );
    }

    /// A smooth load with a 3-frame spike at 60 % of the peak: named once, with its frames; a
    /// load that rises over 30 frames to the same height is not.
    /// The load-spike warnings of a right elbow with these lab-frame loads.
    fn elbow_spikes(force: Vec<Vector3<f64>>, moment: Vec<Vector3<f64>>) -> Vec<Warning> {
        let n = force.len();
        let loads = JointLoads {
            lab: crate::model::LabLoads { force, moment },
            ..Default::default()
        };
        load_spikes(
            Side::Right,
            "elbow",
            &loads,
            &timeline(n),
            Path::new("t.c3d"),
        )
    }

    #[test]
    fn a_load_spike_is_named() {
        let n = 300;
        let smooth: Vec<Vector3<f64>> = (0..n)
            .map(|k| Vector3::new(20.0 + 10.0 * (k as f64 / 30.0).sin(), 5.0, 0.0))
            .collect();
        let mut force = smooth.clone();
        for f in &mut force[150..153] {
            f.x += 18.0;
        }
        // A real push: 30 frames up and down.
        for (k, f) in force[40..70].iter_mut().enumerate() {
            f.x += 18.0 * (std::f64::consts::PI * k as f64 / 30.0).sin();
        }
        let w = elbow_spikes(force, smooth.clone());
        assert_eq!(w.len(), 1, "{w:?}");
        let span = w[0].frames.unwrap();
        assert_eq!((span.first, span.last), (151, 153), "{}", w[0]);
        assert!(
            w[0].episodes.is_empty() && !w[0].message.contains(" times"),
            "{}",
            w[0]
        );
        assert!(w[0].message.contains("r elbow: the force"), "{}", w[0]);
        // A moment passing near zero: its magnitude dips in a V (one frame at 0.2 against
        // ~5 around it). Motion, not a spike.
        let dip: Vec<Vector3<f64>> = (0..n)
            .map(|k| Vector3::new(5.0 * ((k as f64 - 150.0) / 4.0).tanh(), 0.2, 0.0))
            .collect();
        let w = elbow_spikes(smooth, dip);
        assert!(w.is_empty(), "{w:?}");
    }
    use crate::rotation::Sequence;
    use std::path::Path;
    #[test]
    fn gimbal_lock_ranges_are_named() {
        let a = JointAngles {
            sequence: Sequence::ZXY,
            angles: vec![[0.0; 3]; 6],
            gimbal_lock: vec![false, true, true, false, false, true],
            rewrapped: vec![false; 6],
        };
        let tl = Timeline {
            rate_hz: 100.0,
            first_frame: 1,
            offset: 0,
            start_s: 0.0,
            frames: 6,
        };
        let w = gimbal_warnings(Side::Right, "shoulder", &a, &tl, Path::new("t.c3d"));
        // One warning for the joint, naming each range.
        assert_eq!(w.len(), 1);
        assert!(
            w[0].message.contains("frames 2–3 (0.010–0.020 s)")
                && w[0].message.contains("frame 6 (0.050 s)")
                && w[0].message.contains("2 times")
                && w[0].message.contains("Z-X-Y"),
            "{}",
            w[0]
        );
        let span = w[0].frames.unwrap();
        assert_eq!((span.first, span.last), (2, 6));
        let none = JointAngles {
            gimbal_lock: vec![false; 6],
            rewrapped: vec![false; 6],
            ..a
        };
        assert!(
            gimbal_warnings(Side::Right, "shoulder", &none, &tl, Path::new("t.c3d")).is_empty()
        );
    }
}

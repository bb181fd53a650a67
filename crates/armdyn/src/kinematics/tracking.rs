//! Tracking a dynamic trial (docs/conventions.md §3): marker outliers left out, gaps filled from the rest of
//! the cluster (rigid body) or by short cubics, the zero-lag low-pass, then per frame the
//! least-squares rigid fit of each segment's calibrated markers, which gives the anatomical
//! pose directly. See [`track`] for the steps; every gap and outlier is reported as a typed
//! [`Warning`] with the frames as the file counts them.

use super::calibration::{Calibration, SegmentCalibration};
use super::cluster::fit_rigid;
use super::markers::MarkerData;
use super::{KinematicsError, SegmentKind};
use crate::warning::{Warning, WarningKind};
use armdyn_signal::{LowPass, fill_gaps_cubic};
use nalgebra::{Matrix3, Vector3};
use std::collections::BTreeMap;

pub use crate::config::TrackingOptions;

/// A marker coordinate farther than this from the lab's origin, m, is a reconstruction or
/// export fault (3e38 mm, 1e300): no motion-capture volume is that large. It is left out as
/// an outlier, whatever `outlier_m`.
pub const MAX_COORDINATE_M: f64 = 100.0;

/// Leaves out the samples of one trajectory (a marker, a pose's origin) with a coordinate
/// beyond [`MAX_COORDINATE_M`] (set to NaN, a gap), as the marker path does for every pose
/// source: the episodes left out, as the file counts its frames, each with its farthest
/// coordinate (for [`Warning::from_episodes`]); none in the usual trial.
pub fn leave_out_far(
    positions: &mut [Vector3<f64>],
    timeline: &super::markers::Timeline,
) -> Vec<(crate::warning::FrameSpan, String)> {
    let far = |v: &Vector3<f64>| {
        v.iter().all(|c| c.is_finite()) && v.iter().any(|c| c.abs() > MAX_COORDINATE_M)
    };
    if !positions.iter().any(far) {
        return Vec::new();
    }
    let state: Vec<Sample> = positions
        .iter()
        .map(|v| {
            if far(v) {
                Sample::Gross
            } else {
                Sample::Measured
            }
        })
        .collect();
    let found = episodes(&state, |s| s == Sample::Gross)
        .into_iter()
        .map(|(a, b)| {
            let hits: Vec<usize> = (a..=b).filter(|&k| state[k] == Sample::Gross).collect();
            let far_m = hits
                .iter()
                .map(|&k| positions[k].amax())
                .fold(0.0f64, f64::max);
            let span = timeline.span(a, b);
            (
                span,
                frames_detail(hits.len(), span, format!("{far_m:.3e} m")),
            )
        })
        .collect();
    for (p, s) in positions.iter_mut().zip(&state) {
        if *s == Sample::Gross {
            *p = Vector3::repeat(f64::NAN);
        }
    }
    found
}

/// The poses of one segment over a trial (NaN where untracked).
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentTrack {
    /// The segment.
    pub kind: SegmentKind,
    /// Anatomical → lab rotation per frame.
    pub rotation: Vec<Matrix3<f64>>,
    /// Anatomical origin per frame, m.
    pub origin: Vec<Vector3<f64>>,
    /// RMS residual of the cluster fit per frame, m.
    pub rms_m: Vec<f64>,
    /// The markers that tracked it (canonical names).
    pub markers: Vec<String>,
    /// Per marker (in `markers`' order) and frame, its distance from where the pose puts it,
    /// m (NaN where it was not seen; empty where not computed).
    pub marker_residual_m: Vec<Vec<f64>>,
    /// Per frame, whether the pose was fitted from fewer than 3 of the segment's own measured
    /// markers (the rest filled by a cubic, or the pose left out and bridged); empty where no
    /// frame was.
    pub reconstructed: Vec<bool>,
}

impl SegmentTrack {
    /// True where the segment has a pose.
    pub fn tracked(&self, k: usize) -> bool {
        self.origin[k].x.is_finite()
    }

    /// Keeps the frames `a..a + n` (see [`TrialPoses::trim`]).
    pub fn trim(&mut self, a: usize, n: usize) {
        trim(&mut self.rotation, a, n);
        trim(&mut self.origin, a, n);
        trim(&mut self.rms_m, a, n);
        for r in &mut self.marker_residual_m {
            trim(r, a, n);
        }
        if !self.reconstructed.is_empty() {
            trim(&mut self.reconstructed, a, n);
        }
    }
}

/// Keeps `v[a..a + n]`.
pub(crate) fn trim<T>(v: &mut Vec<T>, a: usize, n: usize) {
    v.truncate(a + n);
    v.drain(..a.min(v.len()));
}

/// Segment poses of a trial, in the arm's right-equivalent space.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialPoses {
    /// Frame rate, Hz.
    pub rate_hz: f64,
    /// Number of frames.
    pub frame_count: usize,
    /// Thorax, if calibrated.
    pub thorax: Option<SegmentTrack>,
    /// Clavicle, if calibrated.
    pub clavicle: Option<SegmentTrack>,
    /// Upper arm.
    pub upper_arm: SegmentTrack,
    /// Forearm.
    pub forearm: SegmentTrack,
    /// Hand, if calibrated.
    pub hand: Option<SegmentTrack>,
    /// What was filled, left out or could not be tracked.
    pub warnings: Vec<Warning>,
    /// The model's coordinates and joint axes per frame (an OpenSim model as the subject).
    pub coordinates: Option<CoordinateTrack>,
}

/// A model's coordinates over a trial, with the lab axes of the joint steps they drive (for
/// the generalized forces).
#[derive(Debug, Clone, PartialEq)]
pub struct CoordinateTrack {
    /// Coordinate names, the model's order.
    pub names: Vec<String>,
    /// Rotational (rad) or translational (m), per coordinate.
    pub rotational: Vec<bool>,
    /// Values per coordinate and frame, rad or m (NaN where untracked).
    pub values: Vec<Vec<f64>>,
    /// The steps the coordinates drive.
    pub steps: Vec<DrivenStep>,
}

/// One joint step driven by a coordinate, over a trial.
#[derive(Debug, Clone, PartialEq)]
pub struct DrivenStep {
    /// The coordinate.
    pub coordinate: usize,
    /// The segment whose proximal joint the step belongs to.
    pub segment: SegmentKind,
    /// d(step)/d(coordinate).
    pub scale: f64,
    /// A rotation (about `axis` through `point`) or a translation (along `axis`).
    pub rotation: bool,
    /// The step's unit axis per frame, lab.
    pub axis: Vec<Vector3<f64>>,
    /// A point of the axis per frame, lab, m.
    pub point: Vec<Vector3<f64>>,
}

impl TrialPoses {
    /// The segments tracked, proximal first: thorax, clavicle, upper arm, forearm, hand.
    pub fn segments(&self) -> impl Iterator<Item = &SegmentTrack> {
        [
            self.thorax.as_ref(),
            self.clavicle.as_ref(),
            Some(&self.upper_arm),
            Some(&self.forearm),
            self.hand.as_ref(),
        ]
        .into_iter()
        .flatten()
    }

    /// Keeps the frames `a..a + n` of every segment (cropping after an analysis over a margin).
    pub fn trim(&mut self, a: usize, n: usize) {
        if let Some(c) = &mut self.coordinates {
            for v in &mut c.values {
                trim(v, a, n);
            }
            for s in &mut c.steps {
                trim(&mut s.axis, a, n);
                trim(&mut s.point, a, n);
            }
        }
        for t in [
            self.thorax.as_mut(),
            self.clavicle.as_mut(),
            Some(&mut self.upper_arm),
            Some(&mut self.forearm),
            self.hand.as_mut(),
        ]
        .into_iter()
        .flatten()
        {
            t.trim(a, n);
        }
        self.frame_count = n;
    }
}

/// Prepares marker trajectories: reflection (left arms), cubic filling of gaps up to a limit,
/// then the zero-lag low-pass, through one reused scratch space. (Cluster markers are first
/// filled from their cluster by [`track`]; this is what remains for them, and all there is for
/// markers outside a cluster, such as a sensor's.)
pub struct MarkerPreparation {
    filter: Option<LowPass>,
    max_gap_frames: usize,
    scratch: armdyn_signal::Scratch,
    filtered: Vec<f64>,
}

impl MarkerPreparation {
    /// For trials of `frames` frames.
    pub fn new(filter: Option<LowPass>, max_gap_frames: usize, frames: usize) -> Self {
        MarkerPreparation {
            filter,
            max_gap_frames,
            scratch: armdyn_signal::Scratch::with_capacity(frames),
            filtered: vec![f64::NAN; frames],
        }
    }

    /// The x, y, z columns of trajectory `raw`, reflected by `mirror` if any.
    pub fn columns(raw: &[Vector3<f64>], mirror: Option<&super::Mirror>) -> [Vec<f64>; 3] {
        std::array::from_fn(|c| match mirror {
            Some(m) => raw.iter().map(|p| m.apply(p)[c]).collect(),
            None => raw.iter().map(|p| p[c]).collect(),
        })
    }

    /// Fills the gaps of `coords` up to `max_gap_frames` by cubics, then low-passes them.
    /// Returns the frames filled.
    pub fn fill_and_smooth(&mut self, coords: &mut [Vec<f64>; 3]) -> Vec<armdyn_signal::Gap> {
        let mut filled = Vec::new();
        for (c, x) in coords.iter_mut().enumerate() {
            let report = fill_gaps_cubic(x, self.max_gap_frames);
            if c == 0 {
                filled = report.filled;
            }
            if let Some(f) = &self.filter {
                // filtfilt_into writes the finite runs only: the rest must read NaN.
                self.filtered.resize(x.len(), f64::NAN);
                self.filtered.fill(f64::NAN);
                f.filtfilt_into(x, &mut self.filtered, &mut self.scratch);
                std::mem::swap(x, &mut self.filtered);
            }
        }
        filled
    }

    /// One marker's trajectory `raw`, gap-filled and low-passed as [`Self::fill_and_smooth`]
    /// does, as x, y, z columns, with the frames of each gap filled (`timeline`'s
    /// numbering).
    pub fn prepare_marker(
        &mut self,
        raw: &[Vector3<f64>],
        timeline: &super::markers::Timeline,
    ) -> ([Vec<f64>; 3], Vec<crate::warning::FrameSpan>) {
        let mut cols = Self::columns(raw, None);
        let filled = self
            .fill_and_smooth(&mut cols)
            .into_iter()
            .map(|g| timeline.span(g.start, g.start + g.len - 1))
            .collect();
        (cols, filled)
    }
}

/// The low-pass filter of `opts` at `rate_hz` (none for a cutoff of 0).
pub fn marker_filter(
    opts: &TrackingOptions,
    rate_hz: f64,
    file: &std::path::Path,
) -> Result<Option<LowPass>, KinematicsError> {
    if opts.lowpass_hz > 0.0 {
        LowPass::winter(opts.lowpass_hz, rate_hz)
            .map(Some)
            .map_err(|e| KinematicsError::Processing {
                message: format!("lowpass_hz = {}: {e}", opts.lowpass_hz),
                file: file.to_path_buf(),
            })
    } else {
        Ok(None)
    }
}

/// Tracks one arm through a dynamic trial.
///
/// Per segment, over its calibrated markers present in the trial:
/// 1. **Outliers.** In every frame, each pair of visible markers is compared with its
///    distance in this trial; where one is off by half of `outlier_m`, with four or more
///    markers the one whose removal leaves the others rigid (no pair of theirs off) is left
///    out of that frame when the fit of the others puts it more than half of `outlier_m` away
///    (a reconstruction glitch, a swap, a ghost); when no one marker leaves the others rigid,
///    the one whose removal fits the others best, if further than `outlier_m`. With three
///    markers, a distance off by more than half of `outlier_m` cannot be blamed on one of
///    them: the pose is left out of that frame (all three markers, a gap).
/// 2. **Rigid-body fill.** A marker missing (or left out) in a frame where at least 3 others
///    are visible is put where the cluster says it is: the least-squares fit of the visible
///    markers' calibrated positions, applied to its own. The set of markers behind a pose then
///    never changes abruptly, so a gap makes no step in the pose and no spike in the loads.
/// 3. **Cubic fill** of what remains, up to `max_gap_frames`.
/// 4. The zero-lag low-pass of every marker, then the per-frame least-squares fit.
///
/// Every gap is reported as a [`Warning`] with its segment, marker, frames and times: filled
/// from the cluster, by a cubic, or left empty.
pub fn track(
    cal: &Calibration,
    trial: &MarkerData,
    labels: &BTreeMap<String, String>,
    opts: &TrackingOptions,
) -> Result<TrialPoses, KinematicsError> {
    let n = trial.frame_count();
    let filter = marker_filter(opts, trial.rate_hz, &trial.source)?;
    let mut warnings = Vec::new();
    let mut prep = MarkerPreparation::new(filter, opts.max_gap_frames, n);
    let ctx = SegmentContext {
        cal,
        trial,
        labels,
        opts,
        timeline: trial.timeline(),
        min_markers: if opts.chain.is_some() { 1 } else { 3 },
    };
    let mut coordinates = None;
    let (thorax, upper_arm, forearm, hand) = if let Some(cfg) = &opts.chain {
        let c = ctx.track_chain(cfg, &mut prep, &mut warnings)?;
        coordinates = c.coordinates;
        (c.thorax, c.upper_arm, c.forearm, c.hand)
    } else {
        let thorax = match &cal.thorax {
            Some(t) => ctx.track_segment(t, true, &mut prep, &mut warnings)?,
            None => None,
        };
        let upper_arm = ctx
            .track_segment(&cal.upper_arm, true, &mut prep, &mut warnings)?
            .expect("required");
        let forearm = ctx
            .track_segment(&cal.forearm, true, &mut prep, &mut warnings)?
            .expect("required");
        let hand = match &cal.hand {
            Some(h) => ctx.track_segment(h, false, &mut prep, &mut warnings)?,
            None => None,
        };
        (thorax, upper_arm, forearm, hand)
    };
    // The clavicle has angles only: always fitted on its own.
    let clavicle = match &cal.clavicle {
        Some(c) => {
            let own = SegmentContext {
                min_markers: 3,
                ..ctx
            };
            own.track_segment(c, false, &mut prep, &mut warnings)?
        }
        None => None,
    };
    Ok(TrialPoses {
        rate_hz: trial.rate_hz,
        frame_count: n,
        thorax,
        clavicle,
        upper_arm,
        forearm,
        hand,
        warnings,
        coordinates,
    })
}

mod chain;
pub use chain::calibrated_chain;

/// What every segment of one arm's tracking shares.
struct SegmentContext<'a> {
    cal: &'a Calibration,
    trial: &'a MarkerData,
    labels: &'a BTreeMap<String, String>,
    opts: &'a TrackingOptions,
    timeline: super::markers::Timeline,
    /// The fewest markers a segment is tracked with: 3 for its own fit, 1 in the chain.
    min_markers: usize,
}

/// How a marker's sample was obtained.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Sample {
    /// Measured and consistent with its cluster.
    Measured,
    /// Missing in the file.
    Missing,
    /// Present but disagreeing with its cluster: left out.
    Outlier,
    /// Present but beyond [`MAX_COORDINATE_M`]: left out.
    Gross,
    /// Present in a frame where its 3-marker cluster is not rigid and distances cannot tell
    /// which marker moved: left out with the others (the pose has a gap).
    Ambiguous,
}

/// The markers of one segment present in a trial, prepared step by step by
/// [`SegmentContext::track_segment`].
struct Cluster {
    /// Canonical names.
    names: Vec<String>,
    /// Calibrated positions in the anatomical frame, m.
    local: Vec<Vector3<f64>>,
    /// x, y, z columns (mirrored for a left arm), m.
    coords: Vec<[Vec<f64>; 3]>,
    /// Per marker and frame, how the sample was obtained.
    state: Vec<Vec<Sample>>,
}

/// Marker `j`'s position in frame `k`.
fn at(coords: &[[Vec<f64>; 3]], j: usize, k: usize) -> Vector3<f64> {
    Vector3::new(coords[j][0][k], coords[j][1][k], coords[j][2][k])
}

/// Step 2: the rigid-body fill from the cluster's visible markers (before filtering): per
/// marker, the frames filled (empty where none).
fn fill_from_cluster(cluster: &mut Cluster) -> Vec<Vec<bool>> {
    let m = cluster.names.len();
    let n = cluster.state.first().map_or(0, Vec::len);
    let Cluster {
        local,
        coords,
        state,
        ..
    } = cluster;
    let mut rigid_filled: Vec<Vec<bool>> = vec![Vec::new(); m];
    let (mut l_buf, mut o_buf) = (Vec::with_capacity(m), Vec::with_capacity(m));
    let mut missing = vec![0u8; n];
    for st in state.iter() {
        for (c, s) in missing.iter_mut().zip(st) {
            *c += u8::from(*s != Sample::Measured);
        }
    }
    for k in 0..n {
        let absent = usize::from(missing[k]);
        if absent == 0 || m - absent.min(m) < 3 {
            continue;
        }
        l_buf.clear();
        o_buf.clear();
        for j in 0..m {
            if state[j][k] == Sample::Measured {
                l_buf.push(local[j]);
                o_buf.push(at(coords, j, k));
            }
        }
        let Ok(fit) = fit_rigid(&l_buf, &o_buf) else {
            continue;
        };
        for j in 0..m {
            if state[j][k] != Sample::Measured {
                let p = fit.rotation * local[j] + fit.translation;
                for c in 0..3 {
                    coords[j][c][k] = p[c];
                }
                if rigid_filled[j].is_empty() {
                    rigid_filled[j] = vec![false; n];
                }
                rigid_filled[j][k] = true;
            }
        }
    }
    rigid_filled
}

/// Two runs of missing frames closer than this are reported as one episode (a flickering
/// marker is one warning, not one per frame).
const EPISODE_JOIN_FRAMES: usize = 5;

impl SegmentContext<'_> {
    fn track_segment(
        &self,
        seg: &SegmentCalibration,
        required: bool,
        prep: &mut MarkerPreparation,
        warnings: &mut Vec<Warning>,
    ) -> Result<Option<SegmentTrack>, KinematicsError> {
        let Some(mut cluster) = self.gather(seg, required, warnings)? else {
            return Ok(None);
        };
        self.leave_out_gross(&mut cluster, seg.kind, warnings);
        if self.opts.outlier_m > 0.0 && seg.rigid {
            self.leave_out_outliers(&mut cluster, seg.kind, warnings);
        }
        let rigid_filled = fill_from_cluster(&mut cluster);
        self.fill_smooth_and_report(&mut cluster, &rigid_filled, prep, seg.kind, warnings);
        let t = self.fit_poses(&cluster, seg.kind, warnings);
        self.residual_warnings(&t, warnings);
        Ok(Some(t))
    }

    /// The segment's calibrated markers present in the trial, as x, y, z columns (mirrored),
    /// with each sample's state; `None` (a warning) or an error (`required`) with fewer than 3.
    fn gather(
        &self,
        seg: &SegmentCalibration,
        required: bool,
        warnings: &mut Vec<Warning>,
    ) -> Result<Option<Cluster>, KinematicsError> {
        let (cal, trial) = (self.cal, self.trial);
        let segment = seg.kind.name();
        // Markers of this segment present in the trial, as x, y, z columns (mirrored).
        let mut local = Vec::new();
        let mut coords: Vec<[Vec<f64>; 3]> = Vec::new();
        let mut names = Vec::new();
        for (name, l) in seg.markers.iter().zip(&seg.local) {
            let Some(i) = trial.find(name, self.labels) else {
                // Landmarks are usually in the static trial only; a cluster marker should be
                // in every trial.
                if !seg.kind.is_cluster_marker(name) {
                    continue;
                }
                warnings.push(
                    Warning::new(
                        WarningKind::SegmentMissing,
                        format!(
                            "{} {segment}: calibrated marker {name}{} is not in the trial; the segment is tracked without it",
                            cal.side,
                            self.labels
                                .get(name)
                                .map_or(String::new(), |l| format!(" (label '{l}')"))
                        ),
                    )
                    .file(&trial.source)
                    .side(cal.side)
                    .segment(segment)
                    .markers(std::slice::from_ref(name)),
                );
                continue;
            };
            coords.push(MarkerPreparation::columns(
                &trial.positions[i],
                cal.mirror.as_ref(),
            ));
            local.push(*l);
            names.push(name.clone());
        }
        if names.len() < self.min_markers {
            let msg = format!(
                "{} {}: {} of its {} calibrated markers are in the trial ({}); at least {} {} needed — do the trial's markers match the static trial?",
                cal.side,
                segment,
                names.len(),
                seg.markers.len(),
                seg.markers.join(", "),
                self.min_markers,
                if self.min_markers == 1 { "is" } else { "are" }
            );
            if required {
                return Err(KinematicsError::TooFewMarkers {
                    message: msg,
                    file: trial.source.clone(),
                });
            }
            warnings.push(
                Warning::new(WarningKind::SegmentMissing, msg)
                    .file(&trial.source)
                    .side(cal.side)
                    .segment(segment)
                    .markers(&seg.markers),
            );
            return Ok(None);
        }
        // Tight loops over each marker's columns (this runs on every frame of every trial).
        // One test for the usual sample: a NaN fails the comparisons too. (Measured with
        // callgrind, this costs the least of the forms tried: a separate pass per column, a
        // running maximum and a flag of `|`-ed comparisons all cost more.)
        let state: Vec<Vec<Sample>> = coords
            .iter()
            .map(|[x, y, z]| {
                x.iter()
                    .zip(y)
                    .zip(z)
                    .map(|((x, y), z)| {
                        if x.abs() <= MAX_COORDINATE_M
                            && y.abs() <= MAX_COORDINATE_M
                            && z.abs() <= MAX_COORDINATE_M
                        {
                            Sample::Measured
                        } else if x.is_finite() && y.is_finite() && z.is_finite() {
                            Sample::Gross
                        } else {
                            Sample::Missing
                        }
                    })
                    .collect()
            })
            .collect();
        Ok(Some(Cluster {
            names,
            local,
            coords,
            state,
        }))
    }

    /// Step 0: coordinates no lab can hold, left out and named (the usual trial has none).
    fn leave_out_gross(
        &self,
        cluster: &mut Cluster,
        kind: SegmentKind,
        warnings: &mut Vec<Warning>,
    ) {
        let n = self.trial.frame_count();
        let segment = kind.name();
        let Cluster {
            names,
            coords,
            state,
            ..
        } = cluster;
        for (j, st) in state.iter().enumerate() {
            if !st.contains(&Sample::Gross) {
                continue;
            }
            let found: Vec<_> = episodes(st, |s| s == Sample::Gross)
                .into_iter()
                .map(|(a, b)| {
                    let count = st[a..=b].iter().filter(|&&s| s == Sample::Gross).count();
                    let far = (a..=b)
                        .filter(|&k| st[k] == Sample::Gross)
                        .map(|k| at(coords, j, k).amax())
                        .fold(0.0f64, f64::max);
                    let span = self.timeline.span(a, b);
                    (span, frames_detail(count, span, format!("{far:.3e} m")))
                })
                .collect();
            warnings.extend(self.marker_warning(
                WarningKind::MarkerOutlier,
                segment,
                &names[j],
                format!("has a coordinate beyond {MAX_COORDINATE_M} m (a reconstruction or export fault)"),
                "left out there and filled",
                &found,
            ));
            for k in (0..n).filter(|&k| st[k] == Sample::Gross) {
                for c in coords[j].iter_mut() {
                    c[k] = f64::NAN;
                }
            }
        }
    }

    /// Step 1: outliers by the inter-marker distances, left out and named; a 3-marker
    /// cluster that cannot tell which marker moved loses its pose in those frames.
    fn leave_out_outliers(
        &self,
        cluster: &mut Cluster,
        kind: SegmentKind,
        warnings: &mut Vec<Warning>,
    ) {
        let (outlier_excess, ambiguous_excess) = self.find_outliers(cluster);
        self.report_outliers(cluster, &outlier_excess, kind, warnings);
        if !ambiguous_excess.is_empty() {
            self.report_ambiguous(cluster, &ambiguous_excess, kind, warnings);
        }
    }

    /// Marks the outliers (and the ambiguous 3-marker frames) in the cluster's states, and
    /// returns per marker and frame the excess of its worst distance (NaN elsewhere, empty
    /// where none), and per frame the ambiguous frames' excess.
    ///
    /// Each pair's calibrated distance plus its typical offset in this trial (the median over
    /// up to 2 000 frames: soft tissue and a static posture that differs from the trial's
    /// shift a pair's distance for the whole trial; a glitch, swap or ghost departs from it).
    /// Squared bounds: no sqrt.
    fn find_outliers(&self, cluster: &mut Cluster) -> (Vec<Vec<f64>>, Vec<f64>) {
        let n = self.trial.frame_count();
        let m = cluster.names.len();
        let Cluster {
            local,
            coords,
            state,
            ..
        } = cluster;
        let mut outlier_excess: Vec<Vec<f64>> = vec![Vec::new(); m];
        let mut ambiguous_excess: Vec<f64> = Vec::new();
        let tol = self.opts.outlier_m;
        let stride = n.div_ceil(2000).max(1);
        let mut sample = Vec::with_capacity(n / stride + 1);
        let pairs: Vec<(usize, usize, f64, f64, f64)> = (0..m)
            .flat_map(|i| (i + 1..m).map(move |j| (i, j)))
            .map(|(i, j)| {
                sample.clear();
                sample.extend((0..n).step_by(stride).filter_map(|k| {
                    let d = (at(coords, i, k) - at(coords, j, k)).norm();
                    d.is_finite().then_some(d)
                }));
                let cal = (local[i] - local[j]).norm();
                let d = if sample.is_empty() {
                    cal
                } else {
                    let mid = sample.len() / 2;
                    *sample.select_nth_unstable_by(mid, f64::total_cmp).1
                };
                let lo = (d - 0.5 * tol).max(0.0);
                (i, j, d, lo * lo, (d + 0.5 * tol) * (d + 0.5 * tol))
            })
            .collect();
        let mut included = vec![false; m];
        let (mut l_fit, mut o_fit) = (Vec::with_capacity(m), Vec::with_capacity(m));
        // A cheap trigger, pair by pair over whole columns: a pair off its distance by half
        // the tolerance (a missing marker gives NaN, which never triggers).
        let mut triggered = vec![false; n];
        for &(i, j, _, lo2, hi2) in &pairs {
            // Slices of exactly `n` let the compiler drop the bounds checks (and vectorise).
            let ([xi, yi, zi], [xj, yj, zj]) = (&coords[i], &coords[j]);
            let (xi, yi, zi, xj, yj, zj) =
                (&xi[..n], &yi[..n], &zi[..n], &xj[..n], &yj[..n], &zj[..n]);
            let t = &mut triggered[..n];
            for k in 0..n {
                let (dx, dy, dz) = (xi[k] - xj[k], yi[k] - yj[k], zi[k] - zj[k]);
                let d2 = dx * dx + dy * dy + dz * dz;
                t[k] |= d2 < lo2 || d2 > hi2;
            }
        }
        for k in (0..n).filter(|&k| triggered[k]) {
            for (inc, st) in included.iter_mut().zip(state.iter()) {
                *inc = st[k] == Sample::Measured;
            }
            loop {
                let counted: Vec<usize> = (0..m).filter(|&j| included[j]).collect();
                // The pairs of the counted markers off their typical distance (by more
                // than half the tolerance), and by how much.
                let off: Vec<(usize, usize, f64)> = pairs
                    .iter()
                    .filter(|p| included[p.0] && included[p.1])
                    .filter_map(|&(i, j, d, lo2, hi2)| {
                        let d2 = (at(coords, i, k) - at(coords, j, k)).norm_squared();
                        (!(lo2..=hi2).contains(&d2)).then(|| (i, j, (d2.sqrt() - d).abs()))
                    })
                    .collect();
                if off.is_empty() {
                    break;
                }
                let (worst, excess) = if counted.len() >= 4 {
                    // Leave one out: the marker whose removal leaves the others rigid (no
                    // pair of theirs off) and, among those, the best fit of the others.
                    // Not the marker the all-marker fit puts farthest: that fit smears a
                    // displaced marker's error onto its neighbours, and a neighbour with
                    // the longer lever then looks the worst.
                    let mut best: Option<(usize, usize, f64, f64)> = None;
                    for &j in &counted {
                        let rest_off = off.iter().filter(|p| p.0 != j && p.1 != j).count();
                        let own_off = off.len() - rest_off;
                        if own_off == 0 {
                            continue;
                        }
                        l_fit.clear();
                        o_fit.clear();
                        for &i in counted.iter().filter(|&&i| i != j) {
                            l_fit.push(local[i]);
                            o_fit.push(at(coords, i, k));
                        }
                        let Ok(fit) = fit_rigid(&l_fit, &o_fit) else {
                            continue;
                        };
                        let r =
                            (fit.rotation * local[j] + fit.translation - at(coords, j, k)).norm();
                        // Overflow (a NaN residual) is as far off as can be.
                        let r = if r.is_nan() { f64::INFINITY } else { r };
                        let rms = if fit.rms_m.is_nan() {
                            f64::INFINITY
                        } else {
                            fit.rms_m
                        };
                        let better = best
                            .is_none_or(|(_, b_off, b_rms, _)| (rest_off, rms) < (b_off, b_rms));
                        if better {
                            best = Some((j, rest_off, rms, r));
                        }
                    }
                    match best {
                        // The others are rigid without it: it is the one that moved,
                        // left out when they put it more than half the tolerance away.
                        Some((j, 0, _, r)) if r > 0.5 * tol => (j, r),
                        // No one marker explains it (two moved, or soft tissue): the
                        // one whose removal fits the others best, if it is far off.
                        Some((j, _, _, r)) if r > tol => (j, r),
                        _ => break,
                    }
                } else if counted.len() == 3 {
                    // Three markers: distances alone cannot tell a displaced marker from
                    // its two neighbours (the two others moved together would change
                    // the same distances). The pose is left out of the frame, a gap.
                    let excess = off.iter().map(|p| p.2).fold(0.0f64, f64::max);
                    if excess <= 0.5 * tol {
                        break;
                    }
                    for &j in &counted {
                        state[j][k] = Sample::Ambiguous;
                    }
                    note_excess(&mut ambiguous_excess, n, k, excess);
                    break;
                } else {
                    break;
                };
                included[worst] = false;
                state[worst][k] = Sample::Outlier;
                note_excess(&mut outlier_excess[worst], n, k, excess);
            }
        }
        (outlier_excess, ambiguous_excess)
    }

    /// Leaves the outliers out (NaN) and names them, one warning per marker.
    fn report_outliers(
        &self,
        cluster: &mut Cluster,
        outlier_excess: &[Vec<f64>],
        kind: SegmentKind,
        warnings: &mut Vec<Warning>,
    ) {
        let segment = kind.name();
        let Cluster {
            names,
            coords,
            state,
            ..
        } = cluster;
        for (j, st) in state.iter().enumerate() {
            let mut found = Vec::new();
            for (a, b) in episodes(st, |s| s == Sample::Outlier) {
                for k in (a..=b).filter(|&k| st[k] == Sample::Outlier) {
                    for c in coords[j].iter_mut() {
                        c[k] = f64::NAN;
                    }
                }
                let count = st[a..=b].iter().filter(|&&s| s == Sample::Outlier).count();
                let worst_mm = outlier_excess[j][a..=b]
                    .iter()
                    .copied()
                    .filter(|x| x.is_finite())
                    .fold(0.0f64, f64::max)
                    * 1000.0;
                let span = self.timeline.span(a, b);
                found.push((
                    span,
                    frames_detail(count, span, format!("up to {}", millimetres(worst_mm))),
                ));
            }
            warnings.extend(self.marker_warning(
                WarningKind::MarkerOutlier,
                segment,
                &names[j],
                "disagrees with its cluster".to_string(),
                "left out there and filled",
                &found,
            ));
        }
    }

    /// Leaves the ambiguous 3-marker frames out (NaN in all their markers): one warning for
    /// the segment with its markers.
    fn report_ambiguous(
        &self,
        cluster: &mut Cluster,
        ambiguous_excess: &[f64],
        kind: SegmentKind,
        warnings: &mut Vec<Warning>,
    ) {
        let (cal, trial) = (self.cal, self.trial);
        let n = trial.frame_count();
        let segment = kind.name();
        let Cluster {
            names,
            coords,
            state,
            ..
        } = cluster;
        let amb: Vec<Sample> = ambiguous_excess
            .iter()
            .map(|x| {
                if x.is_nan() {
                    Sample::Measured
                } else {
                    Sample::Ambiguous
                }
            })
            .collect();
        for (j, st) in state.iter().enumerate() {
            for k in (0..n).filter(|&k| st[k] == Sample::Ambiguous) {
                for c in coords[j].iter_mut() {
                    c[k] = f64::NAN;
                }
            }
        }
        let found: Vec<_> = episodes(&amb, |s| s == Sample::Ambiguous)
            .into_iter()
            .map(|(a, b)| {
                let count = amb[a..=b]
                    .iter()
                    .filter(|&&s| s == Sample::Ambiguous)
                    .count();
                let worst_mm = 1000.0
                    * ambiguous_excess[a..=b]
                        .iter()
                        .copied()
                        .filter(|x| x.is_finite())
                        .fold(0.0f64, f64::max);
                let span = self.timeline.span(a, b);
                (
                    span,
                    frames_detail(
                        count,
                        span,
                        format!("a distance off by up to {}", millimetres(worst_mm)),
                    ),
                )
            })
            .collect();
        let in_frame: Vec<&String> = names
            .iter()
            .enumerate()
            .filter(|&(j, _)| state[j].contains(&Sample::Ambiguous))
            .map(|(_, name)| name)
            .collect();
        let list = in_frame
            .iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join(", ");
        warnings.extend(
            Warning::from_episodes(
                WarningKind::ClusterAmbiguous,
                format!(
                    "{} {segment}: its cluster of 3 markers ({list}) is not rigid, and three distances cannot tell which marker moved",
                    cal.side
                ),
                "the pose is left out there (a gap in all its markers, filled as gaps are); check the labelling, or add a fourth marker to the cluster",
                &found,
            )
            .map(|w| {
                w.file(&trial.source)
                    .side(cal.side)
                    .segment(segment)
                    .markers(&in_frame)
            }),
        );
    }

    /// Steps 3–4: the cubic fill of what remains and the low-pass; every gap episode
    /// reported, one warning per marker and way of filling.
    fn fill_smooth_and_report(
        &self,
        cluster: &mut Cluster,
        rigid_filled: &[Vec<bool>],
        prep: &mut MarkerPreparation,
        kind: SegmentKind,
        warnings: &mut Vec<Warning>,
    ) {
        let segment = kind.name();
        let m = cluster.names.len();
        let Cluster {
            names,
            coords,
            state,
            ..
        } = cluster;
        for j in 0..m {
            prep.fill_and_smooth(&mut coords[j]);
            let (mut rigid, mut cubic, mut empty) = (Vec::new(), Vec::new(), Vec::new());
            for (a, b) in episodes(&state[j], |s| s != Sample::Measured) {
                let gap = (a..=b).filter(|&k| state[j][k] != Sample::Measured);
                let (mut by_rigid, mut by_cubic, mut left, mut total) = (0, 0, 0, 0);
                for k in gap {
                    total += 1;
                    if rigid_filled[j].get(k).copied().unwrap_or(false) {
                        by_rigid += 1;
                    } else if coords[j][0][k].is_finite() {
                        by_cubic += 1;
                    } else {
                        left += 1;
                    }
                }
                let span = self.timeline.span(a, b);
                let missing = if total == b + 1 - a {
                    String::new()
                } else {
                    format!("{total} frames missing")
                };
                if left > 0 {
                    empty.push((
                        span,
                        format!(
                            "{left} left empty, {by_rigid} filled from the cluster, {by_cubic} by a cubic{}",
                            if missing.is_empty() { String::new() } else { format!(" ({missing})") }
                        ),
                    ));
                } else if by_cubic > 0 {
                    cubic.push((
                        span,
                        format!("{by_cubic} by a cubic, {by_rigid} from the cluster"),
                    ));
                } else {
                    rigid.push((span, missing));
                }
            }
            for (kind, how, found) in [
                (
                    WarningKind::GapLeftEmpty,
                    format!(
                        "frames left empty where fewer than 3 other markers of the cluster are visible and the gap is longer than max_gap_frames = {}",
                        self.opts.max_gap_frames
                    ),
                    empty,
                ),
                (
                    WarningKind::GapCubicFilled,
                    "filled by a cubic through the neighbouring samples".to_string(),
                    cubic,
                ),
                (
                    WarningKind::GapRigidFilled,
                    "filled from the other markers of its cluster (rigid body)".to_string(),
                    rigid,
                ),
            ] {
                warnings.extend(self.marker_warning(
                    kind,
                    segment,
                    &names[j],
                    "is missing".to_string(),
                    &how,
                    &found,
                ));
            }
        }
    }

    /// The per-frame fit of the prepared markers; frames without a pose are one warning per
    /// episode.
    fn fit_poses(
        &self,
        cluster: &Cluster,
        kind: SegmentKind,
        warnings: &mut Vec<Warning>,
    ) -> SegmentTrack {
        let (cal, trial) = (self.cal, self.trial);
        let n = trial.frame_count();
        let segment = kind.name();
        let Cluster {
            names,
            local,
            coords,
            state,
        } = cluster;
        let m = names.len();
        let (mut l_buf, mut o_buf) = (Vec::with_capacity(m), Vec::with_capacity(m));
        let nan3 = Vector3::repeat(f64::NAN);
        let mut t = SegmentTrack {
            kind,
            rotation: vec![Matrix3::repeat(f64::NAN); n],
            origin: vec![nan3; n],
            rms_m: vec![f64::NAN; n],
            markers: names.clone(),
            marker_residual_m: vec![vec![f64::NAN; n]; m],
            reconstructed: Vec::new(),
        };
        let mut untracked_from: Option<usize> = None;
        for k in 0..=n {
            let ok = k < n && {
                l_buf.clear();
                o_buf.clear();
                for (j, l) in local.iter().enumerate() {
                    let p = at(coords, j, k);
                    if p.x.is_finite() && p.y.is_finite() && p.z.is_finite() {
                        l_buf.push(*l);
                        o_buf.push(p);
                    }
                }
                match fit_rigid(&l_buf, &o_buf) {
                    Ok(fit) => {
                        t.rms_m[k] = fit.rms_m;
                        let rejected = self.opts.reject_residual_m > 0.0
                            && fit.rms_m > self.opts.reject_residual_m;
                        if !rejected {
                            t.rotation[k] = fit.rotation;
                            t.origin[k] = fit.translation;
                            for (j, l) in local.iter().enumerate() {
                                let p = at(coords, j, k);
                                t.marker_residual_m[j][k] =
                                    (fit.rotation * l + fit.translation - p).norm();
                            }
                            let own = state.iter().filter(|st| st[k] == Sample::Measured).count();
                            if own < 3 {
                                if t.reconstructed.is_empty() {
                                    t.reconstructed = vec![false; n];
                                }
                                t.reconstructed[k] = true;
                            }
                        }
                        !rejected
                    }
                    Err(_) => false,
                }
            };
            match (ok, untracked_from) {
                (false, None) if k < n => untracked_from = Some(k),
                (true, Some(s)) | (false, Some(s)) if ok || k == n => {
                    let span = self.timeline.span(s, k - 1);
                    warnings.push(
                        Warning::new(
                            WarningKind::Untracked,
                            format!(
                                "{} {segment}: {span} not tracked (fewer than 3 of {} usable, or a residual above reject_residual_mm); their cells are empty",
                                cal.side,
                                names.join(", ")
                            ),
                        )
                        .file(&trial.source)
                        .side(cal.side)
                        .segment(segment)
                        .markers(names)
                        .frames(span),
                    );
                    untracked_from = None;
                }
                _ => {}
            }
        }
        t
    }

    /// One warning for the `episodes` of one problem (`what`) with marker `name`.
    fn marker_warning(
        &self,
        kind: WarningKind,
        segment: &str,
        name: &str,
        what: String,
        advice: &str,
        episodes: &[(crate::warning::FrameSpan, String)],
    ) -> Option<Warning> {
        let cal = self.cal;
        Warning::from_episodes(
            kind,
            format!("{} {segment}: marker {name} {what}", cal.side),
            advice,
            episodes,
        )
        .map(|w| {
            w.file(&self.trial.source)
                .side(cal.side)
                .segment(segment)
                .markers(&[name])
        })
    }

    /// Names the frames whose fit residual is above the warning limit, and those above the
    /// rejection limit (left without a pose).
    fn residual_warnings(&self, t: &SegmentTrack, warnings: &mut Vec<Warning>) {
        let (cal, trial) = (self.cal, self.trial);
        let segment = t.kind.name();
        // The usual segment stays under both limits: one pass tells.
        let worst = t
            .rms_m
            .iter()
            .copied()
            .filter(|r| r.is_finite())
            .fold(0.0f64, f64::max);
        for (limit_m, rejected) in [
            (self.opts.reject_residual_m, true),
            (self.opts.warn_residual_m, false),
        ] {
            if limit_m <= 0.0 || worst <= limit_m {
                continue;
            }
            let above: Vec<Sample> = t
                .rms_m
                .iter()
                .map(|&r| {
                    let reject =
                        self.opts.reject_residual_m > 0.0 && r > self.opts.reject_residual_m;
                    // A rejected frame is named once, as rejected.
                    if r > limit_m && (rejected || !reject) {
                        Sample::Outlier
                    } else {
                        Sample::Measured
                    }
                })
                .collect();
            let found: Vec<_> = episodes(&above, |s| s == Sample::Outlier)
                .into_iter()
                .map(|(a, b)| {
                    let span = self.timeline.span(a, b);
                    let count = above[a..=b]
                        .iter()
                        .filter(|&&s| s == Sample::Outlier)
                        .count();
                    let worst_mm = 1000.0
                        * (a..=b)
                            .map(|k| t.rms_m[k])
                            .filter(|r| r.is_finite())
                            .fold(0.0f64, f64::max);
                    (
                        span,
                        frames_detail(count, span, format!("up to {}", millimetres(worst_mm))),
                    )
                })
                .collect();
            let markers = t.markers.join(", ");
            let (what, advice) = if rejected {
                (
                    format!(
                        "{} {segment}: no rigid body fits its markers ({markers}): residual above reject_residual_mm = {} mm",
                        cal.side,
                        limit_m * 1000.0
                    ),
                    "those frames are left without a pose, their cells empty",
                )
            } else {
                (
                    format!(
                        "{} {segment}: its markers ({markers}) fit the rigid body with a residual above max_residual_mm = {} mm",
                        cal.side,
                        limit_m * 1000.0
                    ),
                    "soft-tissue motion, a loose or mislabelled marker, or a static trial that is not this session's",
                )
            };
            warnings.extend(
                Warning::from_episodes(WarningKind::TrackingResidual, what, advice, &found).map(
                    |w| {
                        w.file(&trial.source)
                            .side(cal.side)
                            .segment(segment)
                            .markers(&t.markers)
                    },
                ),
            );
        }
    }
}

/// An episode's detail: `detail`, with how many of its frames are concerned when not all.
fn frames_detail(count: usize, span: crate::warning::FrameSpan, detail: String) -> String {
    if count == span.last + 1 - span.first {
        detail
    } else {
        format!("{detail} in {count} of its frames")
    }
}

/// A distance in mm, in scientific notation when it is absurdly large.
fn millimetres(mm: f64) -> String {
    if mm.abs() < 1e6 {
        format!("{mm:.1} mm")
    } else {
        format!("{mm:.3e} mm")
    }
}

/// Records how far an outlier was from its cluster at frame `k` (allocated on first use).
fn note_excess(v: &mut Vec<f64>, n: usize, k: usize, excess_m: f64) {
    if v.is_empty() {
        *v = vec![f64::NAN; n];
    }
    v[k] = excess_m;
}

/// The episodes of frames where `hit` holds, as inclusive index ranges; runs closer than
/// [`EPISODE_JOIN_FRAMES`] are joined.
fn episodes(state: &[Sample], hit: impl Fn(Sample) -> bool) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = Vec::new();
    for (k, &s) in state.iter().enumerate() {
        if !hit(s) {
            continue;
        }
        match out.last_mut() {
            Some((_, b)) if k - *b <= EPISODE_JOIN_FRAMES => *b = k,
            _ => out.push((k, k)),
        }
    }
    out
}

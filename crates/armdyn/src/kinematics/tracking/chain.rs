//! Tracking with the chain solver (`[kinematics] solver = "chain"`).
//!
//! The markers are prepared as for the segment-wise fit (gross coordinates and outliers left
//! out, the rigid-body and cubic fills, the zero-lag low-pass; the same warnings). Then, per
//! frame, one weighted least-squares problem over all markers of the arm
//! ([`crate::kinematics::chain`]) gives every segment's pose at once, with these joints:
//! - thorax free (three translations in the lab, a ball);
//! - shoulder: the calibrated shoulder centre, fixed in the thorax (or translating in the
//!   thorax's axes with `shoulder_translation`), and the rotations of `[kinematics.joints]`
//!   (all three: a ball; fewer: the Z-X-Y angles chosen, the others at their static values);
//! - elbow: the calibrated elbow centre, fixed in the upper arm; flexion about the upper arm's
//!   Z and pronation about the forearm's Y by default, the carrying angle at its static value
//!   (constant by construction: `R = R_Z(fe)·R_X(aa₀)·R_Y(rot)`);
//! - wrist: the calibrated wrist centre, fixed in the forearm; flexion and deviation.
//!
//! A segment with one or two markers is solved where the joints make it so; where they do
//! not, the error names the unknowns without an equation.

use super::{Cluster, Sample, SegmentContext, SegmentTrack, fill_from_cluster};
use crate::config::{Dof, KinematicsConfig};
use crate::kinematics::calibration::SegmentCalibration;
use crate::kinematics::chain::{
    Body, ChainMarker, ChainModel, ChainSolver, ChainState, Coordinate, Drive, SolverOptions, Step,
};
use crate::kinematics::cluster::fit_rigid;
use crate::kinematics::{KinematicsError, SegmentKind};
use crate::rotation::Sequence;
use crate::warning::{Warning, WarningKind};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// One segment of the chain: its calibration, its prepared markers and its body.
struct Link<'a> {
    seg: &'a SegmentCalibration,
    cluster: Cluster,
    /// The chain's markers of this segment: `first..first + cluster.names.len()`.
    first: usize,
    /// The joint's free angles (by Z-X-Y index) and coordinates, when not a ball.
    angles: Option<[Option<usize>; 3]>,
    /// The joint's ball, when it has all three rotations (or is the root).
    ball: Option<usize>,
}

/// The poses the chain gives: thorax, upper arm, forearm, hand.
pub(super) struct ChainTracks {
    pub thorax: Option<SegmentTrack>,
    pub upper_arm: SegmentTrack,
    pub forearm: SegmentTrack,
    pub hand: Option<SegmentTrack>,
    /// A model's coordinates (an OpenSim model as the subject).
    pub coordinates: Option<super::CoordinateTrack>,
}

/// Where each link's segment sits in the chain: its body and its anatomical frame there.
type Placement = Vec<(usize, Isometry3<f64>)>;

/// The index of a segment in [`crate::kinematics::chain::ModelChain::segments`].
fn slot(kind: SegmentKind) -> usize {
    match kind {
        SegmentKind::Thorax => 0,
        SegmentKind::UpperArm => 1,
        SegmentKind::Forearm => 2,
        _ => 3,
    }
}

fn rotation_step(axis: usize, drive: Drive) -> Step {
    Step::Rotation {
        axis: nalgebra::Unit::new_unchecked(Vector3::ith(axis, 1.0)),
        drive,
    }
}

/// Z, X, Y: the joint angles' axes (docs/conventions.md §3.1).
const ZXY: [(usize, Dof); 3] = [(2, Dof::Fe), (0, Dof::Aa), (1, Dof::Rot)];

impl SegmentContext<'_> {
    /// The segments' markers prepared for the chain (fewer than 3 allowed).
    fn prepare_link(
        &self,
        seg: &SegmentCalibration,
        required: bool,
        prep: &mut super::MarkerPreparation,
        warnings: &mut Vec<Warning>,
    ) -> Result<Option<Cluster>, KinematicsError> {
        let Some(mut cluster) = self.gather(seg, required, warnings)? else {
            return Ok(None);
        };
        self.leave_out_gross(&mut cluster, seg.kind, warnings);
        if self.opts.outlier_m > 0.0 && seg.rigid && cluster.names.len() >= 3 {
            self.leave_out_outliers(&mut cluster, seg.kind, warnings);
        }
        let rigid_filled = fill_from_cluster(&mut cluster);
        self.fill_smooth_and_report(&mut cluster, &rigid_filled, prep, seg.kind, warnings);
        Ok(Some(cluster))
    }

    /// Tracks the thorax, upper arm, forearm and hand with the chain solver.
    pub(super) fn track_chain(
        &self,
        cfg: &KinematicsConfig,
        prep: &mut super::MarkerPreparation,
        warnings: &mut Vec<Warning>,
    ) -> Result<ChainTracks, KinematicsError> {
        let cal = self.cal;
        let mut links: Vec<Link> = Vec::new();
        let mut taken: Vec<String> = Vec::new();
        let segs = [
            (cal.thorax.as_ref(), true),
            (Some(&cal.upper_arm), true),
            (Some(&cal.forearm), true),
            (cal.hand.as_ref(), false),
        ];
        for (seg, required) in segs {
            let Some(seg) = seg else { continue };
            let own = own_markers(seg, &taken);
            let Some(cluster) = self.prepare_link(&own, required, prep, warnings)? else {
                continue;
            };
            taken.extend(own.markers);
            links.push(Link {
                seg,
                cluster,
                first: 0,
                angles: None,
                ball: None,
            });
        }
        let (model, state0, placement) = match &self.cal.model_chain {
            Some(mc) => self.model_chain(mc, &mut links)?,
            None => {
                let (m, s) = self.chain_model(cfg, &mut links);
                let p = (0..links.len())
                    .map(|i| (i, Isometry3::identity()))
                    .collect();
                (m, s, p)
            }
        };
        let mut solver = ChainSolver::new(
            model,
            SolverOptions {
                huber_m: (cfg.huber_mm > 0.0).then_some(cfg.huber_mm / 1000.0),
                ..Default::default()
            },
        )
        .map_err(|e| self.chain_error(e.to_string()))?;
        solver.check_observable(&state0).map_err(|e| {
            self.chain_error(format!(
                "the trial's markers (all of them seen) leave {e}; give the segment more markers, or fewer degrees of freedom in [kinematics.joints]"
            ))
        })?;
        self.solve_frames(&mut solver, &links, &placement, state0, warnings)
    }

    /// The model's chain with the links' markers on their segments' bodies.
    fn model_chain(
        &self,
        mc: &crate::kinematics::chain::ModelChain,
        links: &mut [Link],
    ) -> Result<(ChainModel, ChainState, Placement), KinematicsError> {
        let mut model = mc.chain.clone();
        model.markers.clear();
        let mut placement = Vec::with_capacity(links.len());
        for link in links.iter_mut() {
            let Some((body, frame)) = mc.segments[slot(link.seg.kind)] else {
                return Err(self.chain_error(format!(
                    "the model maps no body to the {}",
                    link.seg.kind.name()
                )));
            };
            link.first = model.markers.len();
            for (n, l) in link.cluster.names.iter().zip(&link.cluster.local) {
                model.markers.push(ChainMarker {
                    name: n.clone(),
                    body,
                    local: (frame * nalgebra::Point3::from(*l)).coords,
                    weight: 1.0,
                });
            }
            placement.push((body, frame));
        }
        Ok((model, mc.state.clone(), placement))
    }

    fn chain_error(&self, message: String) -> KinematicsError {
        KinematicsError::Processing {
            message: format!(
                "{} arm, [kinematics] solver = \"chain\": {message}",
                self.cal.side
            ),
            file: self.trial.source.clone(),
        }
    }

    /// The chain of `links` (proximal first) and its static-trial state.
    fn chain_model(&self, cfg: &KinematicsConfig, links: &mut [Link]) -> (ChainModel, ChainState) {
        let mut model = ChainModel::default();
        let mut q0: Vec<f64> = Vec::new();
        let mut balls0: Vec<UnitQuaternion<f64>> = Vec::new();
        let mut coordinate = |model: &mut ChainModel, name: String, rotational: bool, v: f64| {
            model.coordinates.push(Coordinate {
                name,
                rotational,
                free: true,
            });
            q0.push(v);
            model.coordinates.len() - 1
        };
        let mut parent: Option<(usize, &SegmentCalibration)> = None;
        for (i, link) in links.iter_mut().enumerate() {
            let seg = link.seg;
            let name = seg.kind.name().to_string();
            let f0 = &seg.static_frame;
            let mut steps = Vec::new();
            let joint;
            match parent {
                None => {
                    // The root moves freely in the lab.
                    joint = format!("{name} (free)");
                    for (a, axis) in ["x", "y", "z"].iter().enumerate() {
                        let c =
                            coordinate(&mut model, format!("{name}_{axis}"), false, f0.origin[a]);
                        steps.push(Step::Translation {
                            axis: nalgebra::Unit::new_unchecked(Vector3::ith(a, 1.0)),
                            drive: Drive::coordinate(c),
                        });
                    }
                    model.balls.push(name.clone());
                    balls0.push(quaternion(&f0.rotation));
                    link.ball = Some(model.balls.len() - 1);
                    steps.push(Step::Ball {
                        index: model.balls.len() - 1,
                    });
                }
                Some((_, p)) => {
                    let p0 = &p.static_frame;
                    let (jname, dofs) = match seg.kind {
                        SegmentKind::UpperArm => ("shoulder", &cfg.joints.shoulder),
                        SegmentKind::Forearm => ("elbow", &cfg.joints.elbow),
                        _ => ("wrist", &cfg.joints.wrist),
                    };
                    joint = jname.to_string();
                    let centre = p0.to_local(&f0.origin);
                    steps.push(Step::Fixed(Isometry3::from_parts(
                        Translation3::from(centre),
                        UnitQuaternion::identity(),
                    )));
                    if seg.kind == SegmentKind::UpperArm && cfg.shoulder_translation {
                        for (a, axis) in ["x", "y", "z"].iter().enumerate() {
                            let c = coordinate(&mut model, format!("shoulder_t{axis}"), false, 0.0);
                            steps.push(Step::Translation {
                                axis: nalgebra::Unit::new_unchecked(Vector3::ith(a, 1.0)),
                                drive: Drive::coordinate(c),
                            });
                        }
                    }
                    let rel = p0.rotation.transpose() * f0.rotation;
                    if dofs.len() == 3 {
                        model.balls.push(jname.to_string());
                        balls0.push(quaternion(&rel));
                        link.ball = Some(model.balls.len() - 1);
                        steps.push(Step::Ball {
                            index: model.balls.len() - 1,
                        });
                    } else {
                        let static_angles = Sequence::ZXY.decompose(&rel).angles;
                        let mut free = [None; 3];
                        for (k, (axis, dof)) in ZXY.iter().enumerate() {
                            let drive = if dofs.contains(dof) {
                                let c = coordinate(
                                    &mut model,
                                    format!("{jname}_{}", dof.name()),
                                    true,
                                    static_angles[k],
                                );
                                free[k] = Some(c);
                                Drive::coordinate(c)
                            } else {
                                Drive::Constant(static_angles[k])
                            };
                            steps.push(rotation_step(*axis, drive));
                        }
                        link.angles = Some(free);
                    }
                }
            }
            model.bodies.push(Body {
                name: name.clone(),
                parent: parent.map(|(b, _)| b),
                joint,
                steps,
            });
            link.first = model.markers.len();
            for (n, l) in link.cluster.names.iter().zip(&link.cluster.local) {
                model.markers.push(ChainMarker {
                    name: n.clone(),
                    body: i,
                    local: *l,
                    weight: cfg.weights.get(n).copied().unwrap_or(1.0),
                });
            }
            parent = Some((i, seg));
        }
        (
            model,
            ChainState {
                q: q0,
                balls: balls0,
            },
        )
    }

    /// Re-seeds `state` from the segments' own rigid fits in frame `k` where they have three
    /// markers (the first frame, and after a frame the chain could not solve).
    fn seed(&self, links: &[Link], state: &mut ChainState, k: usize) {
        let mut fitted: Vec<Option<Matrix3<f64>>> = Vec::with_capacity(links.len());
        for (i, link) in links.iter().enumerate() {
            let c = &link.cluster;
            let (mut l, mut o) = (Vec::new(), Vec::new());
            for (j, loc) in c.local.iter().enumerate() {
                let p = super::at(&c.coords, j, k);
                if p.iter().all(|v| v.is_finite()) {
                    l.push(*loc);
                    o.push(p);
                }
            }
            let fit = fit_rigid(&l, &o).ok();
            if let (0, Some(f)) = (i, &fit) {
                state.q[..3].copy_from_slice(f.translation.as_slice());
            }
            let r = fit.map(|f| f.rotation);
            if let (Some(r), Some(b)) = (r, link.ball) {
                let rel = match i {
                    0 => Some(r),
                    _ => fitted[i - 1].map(|p| p.transpose() * r),
                };
                if let Some(rel) = rel {
                    state.balls[b] = quaternion(&rel);
                }
            }
            if let (Some(r), Some(Some(p)), Some(free)) =
                (r, fitted.get(i.wrapping_sub(1)), link.angles)
            {
                let a = Sequence::ZXY.decompose(&(p.transpose() * r)).angles;
                for (k, c) in free.iter().enumerate() {
                    if let Some(c) = c {
                        state.q[*c] = a[k];
                    }
                }
            }
            fitted.push(r);
        }
    }

    /// Solves every frame; the poses, residuals and warnings per segment.
    fn solve_frames(
        &self,
        solver: &mut ChainSolver,
        links: &[Link],
        placement: &[(usize, Isometry3<f64>)],
        state0: ChainState,
        warnings: &mut Vec<Warning>,
    ) -> Result<ChainTracks, KinematicsError> {
        let model_chain = self.cal.model_chain.is_some();
        let n = self.trial.frame_count();
        let nan3 = Vector3::repeat(f64::NAN);
        let mut tracks: Vec<SegmentTrack> = links
            .iter()
            .map(|l| SegmentTrack {
                kind: l.seg.kind,
                rotation: vec![Matrix3::repeat(f64::NAN); n],
                origin: vec![nan3; n],
                rms_m: vec![f64::NAN; n],
                markers: l.cluster.names.clone(),
                marker_residual_m: vec![vec![f64::NAN; n]; l.cluster.names.len()],
                reconstructed: Vec::new(),
            })
            .collect();
        let nm = solver.model().markers.len();
        let mut observed = vec![nan3; nm];
        let mut state = state0.clone();
        let mut previous = state0.clone();
        let mut reseed = true;
        let mut coordinates = model_chain.then(|| coordinate_track(solver, links, placement, n));
        let mut failed: Vec<usize> = Vec::new();
        for k in 0..n {
            for l in links {
                for j in 0..l.cluster.names.len() {
                    observed[l.first + j] = super::at(&l.cluster.coords, j, k);
                }
            }
            if reseed {
                state.clone_from(&state0);
                if !model_chain {
                    self.seed(links, &mut state, k);
                }
            }
            previous.clone_from(&state);
            let fit = solver.solve(&mut state, &observed);
            let ok = match fit {
                Ok(f) => {
                    !(self.opts.reject_residual_m > 0.0 && f.rms_m > self.opts.reject_residual_m)
                        && f.rms_m.is_finite()
                }
                Err(_) => false,
            };
            if !ok {
                failed.push(k);
                state.clone_from(&previous);
                reseed = true;
                continue;
            }
            reseed = false;
            let predicted = solver.predicted();
            if let Some(c) = &mut coordinates {
                record(solver, links, placement, &state, c, k);
            }
            for (i, (l, t)) in links.iter().zip(tracks.iter_mut()).enumerate() {
                set_pose(solver, placement[i], t, k);
                let (mut ss, mut m) = (0.0, 0usize);
                for j in 0..l.cluster.names.len() {
                    let o = observed[l.first + j];
                    if o.x.is_finite() {
                        let d = (predicted[l.first + j] - o).norm();
                        t.marker_residual_m[j][k] = d;
                        ss += d * d;
                        m += 1;
                    }
                }
                t.rms_m[k] = if m > 0 { (ss / m as f64).sqrt() } else { 0.0 };
                let own = l
                    .cluster
                    .state
                    .iter()
                    .filter(|st| st[k] == Sample::Measured)
                    .count();
                if own < l.cluster.names.len().min(3) {
                    if t.reconstructed.is_empty() {
                        t.reconstructed = vec![false; n];
                    }
                    t.reconstructed[k] = true;
                }
            }
        }
        if let Some(c) = &mut coordinates {
            self.filter_coordinates(solver, links, placement, &state0, c, &mut tracks)?;
        }
        for (a, b) in runs(&failed) {
            let span = self.timeline.span(a, b);
            let names: Vec<String> = links
                .iter()
                .flat_map(|l| l.cluster.names.iter().cloned())
                .collect();
            warnings.push(
                Warning::new(
                    WarningKind::Untracked,
                    format!(
                        "{} arm: {span} not tracked by the chain (too few markers for its degrees of freedom, or a residual above reject_residual_mm); their cells are empty",
                        self.cal.side
                    ),
                )
                .file(&self.trial.source)
                .side(self.cal.side)
                .markers(&names)
                .frames(span),
            );
        }
        for t in &tracks {
            self.residual_warnings(t, warnings);
        }
        let mut it = tracks.into_iter();
        let thorax = if self.cal.thorax.is_some() {
            it.next()
        } else {
            None
        };
        let upper_arm = it.next().expect("the upper arm is required");
        let forearm = it.next().expect("the forearm is required");
        Ok(ChainTracks {
            thorax,
            upper_arm,
            forearm,
            hand: it.next(),
            coordinates,
        })
    }
}

impl SegmentContext<'_> {
    /// A model's coordinates low-passed as OpenSim's Inverse Dynamics Tool does
    /// (`opts.coordinate_lowpass_hz`, [`armdyn_signal::OpenSimLowPass`]), and the links' poses
    /// and driven steps of every tracked frame made again from them. The marker residuals
    /// stay those of the fit.
    fn filter_coordinates(
        &self,
        solver: &mut ChainSolver,
        links: &[Link],
        placement: &[(usize, Isometry3<f64>)],
        state0: &ChainState,
        c: &mut super::CoordinateTrack,
        tracks: &mut [SegmentTrack],
    ) -> Result<(), KinematicsError> {
        let cutoff = self.opts.coordinate_lowpass_hz;
        if cutoff <= 0.0 {
            return Ok(());
        }
        if !state0.balls.is_empty() {
            return Err(self.chain_error(format!(
                "[model] filter = \"opensim\" low-passes the model's coordinates, and the ball joints of {} have none: filter the markers (filter = \"markers\")",
                solver.model().balls.join(", ")
            )));
        }
        let f = armdyn_signal::OpenSimLowPass::new(cutoff, self.trial.rate_hz).map_err(|e| {
            KinematicsError::Processing {
                message: format!("lowpass_hz = {cutoff}: {e}"),
                file: self.trial.source.clone(),
            }
        })?;
        for v in &mut c.values {
            *v = f.filter(v);
        }
        let mut state = state0.clone();
        for k in 0..self.trial.frame_count() {
            if !c.values.iter().all(|v| v[k].is_finite()) {
                continue;
            }
            for (q, v) in state.q.iter_mut().zip(&c.values) {
                *q = v[k];
            }
            solver.evaluate(&state);
            record(solver, links, placement, &state, c, k);
            for (t, &p) in tracks.iter_mut().zip(placement) {
                set_pose(solver, p, t, k);
            }
        }
        Ok(())
    }
}

/// Frame `k` of a link's track: its body's pose at the solver's last evaluation, times the
/// segment's frame in that body (`placement`).
fn set_pose(
    solver: &ChainSolver,
    (b, frame): (usize, Isometry3<f64>),
    t: &mut SegmentTrack,
    k: usize,
) {
    let body = solver.poses()[b] * frame;
    t.rotation[k] = body.rotation.to_rotation_matrix().into_inner();
    t.origin[k] = body.translation.vector;
}

/// An empty (NaN) track of the model's coordinates and of the joint steps they drive on the
/// links' bodies (the steps of other bodies carry no load armdyn computes).
fn coordinate_track(
    solver: &ChainSolver,
    links: &[Link],
    placement: &[(usize, Isometry3<f64>)],
    n: usize,
) -> super::CoordinateTrack {
    let m = solver.model();
    let mut steps = Vec::new();
    for (l, (b, _)) in links.iter().zip(placement) {
        for (param, scale, rotation, _, _) in solver.joint_axes(*b) {
            if scale == 0.0 {
                continue;
            }
            if let Some(c) = solver.coordinate_of(param) {
                steps.push(super::DrivenStep {
                    coordinate: c,
                    segment: l.seg.kind,
                    scale,
                    rotation,
                    axis: vec![Vector3::repeat(f64::NAN); n],
                    point: vec![Vector3::repeat(f64::NAN); n],
                });
            }
        }
    }
    super::CoordinateTrack {
        names: m.coordinates.iter().map(|c| c.name.clone()).collect(),
        rotational: m.coordinates.iter().map(|c| c.rotational).collect(),
        values: vec![vec![f64::NAN; n]; m.coordinates.len()],
        steps,
    }
}

/// Frame `k`'s coordinates and driven steps (in [`coordinate_track`]'s order).
fn record(
    solver: &ChainSolver,
    links: &[Link],
    placement: &[(usize, Isometry3<f64>)],
    state: &ChainState,
    c: &mut super::CoordinateTrack,
    k: usize,
) {
    for (v, q) in c.values.iter_mut().zip(&state.q) {
        v[k] = *q;
    }
    let mut i = 0;
    for (_, (b, _)) in links.iter().zip(placement) {
        for (param, scale, _, axis, point) in solver.joint_axes(*b) {
            if scale == 0.0 || solver.coordinate_of(param).is_none() {
                continue;
            }
            c.steps[i].axis[k] = axis;
            c.steps[i].point[k] = point;
            i += 1;
        }
    }
}

/// Consecutive runs `(first, last)` of sorted frame indices.
fn runs(frames: &[usize]) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = Vec::new();
    for &k in frames {
        match out.last_mut() {
            Some((_, b)) if *b + 1 == k => *b = k,
            _ => out.push((k, k)),
        }
    }
    out
}

/// The chain of an arm's calibration with `cfg`'s joints, and its static-trial state: every
/// calibrated marker of the thorax, upper arm, forearm and hand (a landmark borrowed from the
/// proximal segment stays with that segment), as [`crate::kinematics::tracking::track`] builds
/// it for a trial where every marker is present (for exporting the model, e.g. to OpenSim).
pub fn calibrated_chain(
    cal: &crate::kinematics::calibration::Calibration,
    trial: &crate::kinematics::markers::MarkerData,
    cfg: &KinematicsConfig,
) -> (ChainModel, ChainState) {
    let labels = std::collections::BTreeMap::new();
    let opts = crate::config::TrackingOptions::default();
    let ctx = SegmentContext {
        cal,
        trial,
        labels: &labels,
        opts: &opts,
        timeline: trial.timeline(),
        min_markers: 1,
    };
    let mut links = Vec::new();
    let mut taken: Vec<String> = Vec::new();
    for seg in [
        cal.thorax.as_ref(),
        Some(&cal.upper_arm),
        Some(&cal.forearm),
        cal.hand.as_ref(),
    ]
    .into_iter()
    .flatten()
    {
        let own = own_markers(seg, &taken);
        taken.extend(own.markers.iter().cloned());
        links.push(Link {
            seg,
            cluster: Cluster {
                names: own.markers,
                local: own.local,
                coords: Vec::new(),
                state: Vec::new(),
            },
            first: 0,
            angles: None,
            ball: None,
        });
    }
    ctx.chain_model(cfg, &mut links)
}

/// `seg` without the markers the chain's proximal links already carry: a landmark borrowed
/// from the proximal segment (a forearm tracked with the epicondyles) belongs to that segment
/// in the chain.
fn own_markers(seg: &SegmentCalibration, taken: &[String]) -> SegmentCalibration {
    let (markers, local) = seg
        .markers
        .iter()
        .zip(&seg.local)
        .filter(|(n, _)| !taken.contains(n))
        .map(|(n, l)| (n.clone(), *l))
        .unzip();
    SegmentCalibration {
        markers,
        local,
        ..seg.clone()
    }
}

fn quaternion(r: &Matrix3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r))
}

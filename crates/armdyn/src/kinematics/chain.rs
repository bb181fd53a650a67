//! Global inverse kinematics: all segments of an arm solved at once, with joint models
//! (`[kinematics] solver = "chain"`, docs/conventions.md §3.2).
//!
//! A [`ChainModel`] is a tree of bodies. Each body hangs from its parent by a joint written as
//! a sequence of [`Step`]s: fixed transforms, rotations about and translations along constant
//! axes by a coordinate (or a linear function of one, as OpenSim's `CustomJoint` allows), and
//! ball joints (three rotations with no sequence, hence no gimbal lock). Markers sit at fixed
//! points of their bodies.
//!
//! Per frame, [`ChainSolver::solve`] minimises the weighted sum of the markers' losses,
//! `Σ wᵢ ρ(‖pᵢ(q) − xᵢ‖)`, where `ρ` is the square (`ρ(r) = r²/2`, OpenSim's inverse
//! kinematics cost, Lu & O'Connor 1999) or Huber's loss (quadratic up to `δ`, linear beyond:
//! one marker far off pulls the chain with a bounded force; Huber 1964). The method is
//! Levenberg–Marquardt (Nocedal & Wright 2006, §10.3) on the Gauss–Newton normal equations,
//! with Huber's loss as iteratively reweighted least squares, warm-started from the previous
//! frame. The Jacobian is analytic: a marker at `p` moves by `a × (p − o)` per radian of a
//! rotation about the world axis `a` through `o`, and by `a` per metre of a translation along
//! `a` (the columns of the geometric Jacobian, Murray, Li & Sastry 1994, §3.2). A ball joint's
//! rotation is updated on the manifold, `R ← R·exp([δ]×)`, so its three columns are the axes of
//! the frame after the joint.
//!
//! Nothing is allocated per frame: the solver keeps its normal equations and the bodies'
//! poses in buffers sized by the model.

use nalgebra::{Cholesky, DMatrix, DVector, Isometry3, UnitQuaternion, Vector3};

use crate::model::chain::apply_step;
pub use crate::model::chain::{
    Body, ChainError, ChainMarker, ChainModel, ChainState, Coordinate, Drive, ModelChain, Step,
};

/// A degree of freedom of the solver: a column of the Jacobian.
#[derive(Debug, Clone, Copy)]
struct Column {
    /// The unknown it belongs to.
    param: usize,
    /// d(step value)/d(unknown).
    scale: f64,
    /// A rotation (true) or a translation.
    rotation: bool,
}

/// An accepted step below this (rad or m) keeps its factorisation for the next iteration.
const REUSE_BELOW: f64 = 0.05;

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// Huber's threshold, m (`None`: least squares, as OpenSim).
    pub huber_m: Option<f64>,
    /// Iterations per frame at most.
    pub max_iterations: usize,
    /// Stop when no unknown moves by more than this (rad or m).
    pub tolerance: f64,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            huber_m: None,
            max_iterations: 50,
            tolerance: 1e-6,
        }
    }
}

/// What one frame's solve reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameFit {
    /// The cost `Σ wᵢ ρ(rᵢ)` at the solution, m².
    pub cost: f64,
    /// RMS of the markers' distances (observed ones), m.
    pub rms_m: f64,
    /// Iterations taken.
    pub iterations: usize,
    /// Markers observed in the frame.
    pub observed: usize,
}

/// The per-frame solver of one [`ChainModel`], with its buffers.
#[derive(Debug, Clone)]
pub struct ChainSolver {
    model: ChainModel,
    options: SolverOptions,
    /// Unknown of each coordinate (`None`: not free).
    param_of: Vec<Option<usize>>,
    params: usize,
    /// Every body's own columns (`own[b]`), in step order, and every body's columns with
    /// its ancestors' and their unknowns (`chain_params[b]`: `(index into columns, unknown)`).
    columns: Vec<Column>,
    own: Vec<std::ops::Range<usize>>,
    chain_params: Vec<Vec<(usize, usize)>>,
    // Buffers.
    h_lower: Vec<f64>,
    poses: Vec<Isometry3<f64>>,
    axis: Vec<Vector3<f64>>,
    point: Vec<Vector3<f64>>,
    /// Marker positions at the current state, lab, m.
    predicted: Vec<Vector3<f64>>,
    h: DMatrix<f64>,
    g: DVector<f64>,
    g0: DVector<f64>,
    /// The last factorisation of the damped normal equations.
    factor: Option<Cholesky<f64, nalgebra::Dyn>>,
    jm: Vec<Vector3<f64>>,
    trial: ChainState,
}

impl ChainSolver {
    /// A solver for `model`.
    pub fn new(model: ChainModel, options: SolverOptions) -> Result<Self, ChainError> {
        model.check()?;
        let mut param_of = Vec::with_capacity(model.coordinates.len());
        let mut params = 0;
        for c in &model.coordinates {
            param_of.push(c.free.then(|| {
                params += 1;
                params - 1
            }));
        }
        let ball0 = params;
        params += 3 * model.balls.len();
        let mut columns = Vec::new();
        let mut own = Vec::with_capacity(model.bodies.len());
        let mut chain: Vec<Vec<usize>> = Vec::with_capacity(model.bodies.len());
        for b in &model.bodies {
            let start = columns.len();
            for s in &b.steps {
                match s {
                    Step::Fixed(_) => {}
                    Step::Rotation { drive, .. } | Step::Translation { drive, .. } => {
                        let rotation = matches!(s, Step::Rotation { .. });
                        // A constant or locked drive still takes a column slot (so that the
                        // forward pass writes columns in step order); its scale is 0.
                        let (param, scale) = match *drive {
                            Drive::Coordinate { index, scale, .. } => match param_of[index] {
                                Some(p) => (p, scale),
                                None => (0, 0.0),
                            },
                            Drive::Constant(_) => (0, 0.0),
                        };
                        columns.push(Column {
                            param,
                            scale,
                            rotation,
                        });
                    }
                    Step::Ball { index } => {
                        for k in 0..3 {
                            columns.push(Column {
                                param: ball0 + 3 * index + k,
                                scale: 1.0,
                                rotation: true,
                            });
                        }
                    }
                }
            }
            own.push(start..columns.len());
            let mut c: Vec<usize> = b.parent.map_or(Vec::new(), |p| chain[p].clone());
            c.extend((start..columns.len()).filter(|&i| columns[i].scale != 0.0));
            chain.push(c);
        }
        let nb = model.bodies.len();
        let nc = columns.len();
        let nm = model.markers.len();
        let trial = model.zero_state();
        let chain_params = chain
            .iter()
            .map(|c| c.iter().map(|&i| (i, columns[i].param)).collect())
            .collect();
        Ok(ChainSolver {
            options,
            chain_params,
            h_lower: vec![0.0; params * params],
            param_of,
            params,
            own,
            poses: vec![Isometry3::identity(); nb],
            axis: vec![Vector3::zeros(); nc],
            point: vec![Vector3::zeros(); nc],
            predicted: vec![Vector3::zeros(); nm],
            h: DMatrix::zeros(params, params),
            g: DVector::zeros(params),
            g0: DVector::zeros(params),
            factor: None,
            jm: Vec::with_capacity(nc),
            columns,
            trial,
            model,
        })
    }

    /// The model.
    pub fn model(&self) -> &ChainModel {
        &self.model
    }

    /// The number of unknowns (free coordinates and three per ball).
    pub fn unknowns(&self) -> usize {
        self.params
    }

    /// The bodies' frames (body → lab) of the last state evaluated.
    pub fn poses(&self) -> &[Isometry3<f64>] {
        &self.poses
    }

    /// The markers' positions of the last state evaluated, lab, m.
    pub fn predicted(&self) -> &[Vector3<f64>] {
        &self.predicted
    }

    /// Forward pass: bodies' poses, the columns' axes and points, the markers' positions.
    fn forward(&mut self, state: &ChainState) {
        let ChainSolver {
            model,
            poses,
            axis,
            point,
            own,
            predicted,
            ..
        } = self;
        for (i, b) in model.bodies.iter().enumerate() {
            let mut t = b.parent.map_or(Isometry3::identity(), |p| poses[p]);
            let mut c = own[i].start;
            for s in &b.steps {
                apply_step(&mut t, s, state, |a, o| {
                    axis[c] = a;
                    point[c] = o;
                    c += 1;
                });
            }
            poses[i] = t;
        }
        for (p, m) in predicted.iter_mut().zip(&model.markers) {
            *p = (poses[m.body] * nalgebra::Point3::from(m.local)).coords;
        }
    }

    /// Huber's (or the square's) loss of a distance `r` and its IRLS weight.
    fn loss(&self, r: f64) -> (f64, f64) {
        match self.options.huber_m {
            Some(d) if r > d => (d * (r - 0.5 * d), d / r),
            _ => (0.5 * r * r, 1.0),
        }
    }

    /// The cost at the state of the last forward pass.
    fn cost(&self, observed: &[Vector3<f64>]) -> f64 {
        let mut c = 0.0;
        for ((m, p), x) in self.model.markers.iter().zip(&self.predicted).zip(observed) {
            if x.x.is_finite() {
                c += m.weight * self.loss((p - x).norm()).0;
            }
        }
        c
    }

    /// The normal equations `H = Σ w JᵀJ`, `g = Σ w Jᵀr` at the last forward pass. Only the
    /// lower triangle is accumulated (into `h_lower`, column-major), then mirrored.
    fn normal_equations(&mut self, observed: &[Vector3<f64>]) {
        let n = self.params;
        self.h_lower.fill(0.0);
        self.g.fill(0.0);
        for (mi, m) in self.model.markers.iter().enumerate() {
            let Some((p, r, w)) = self.residual(mi, observed) else {
                continue;
            };
            let cols = &self.chain_params[m.body];
            self.jm.clear();
            for &(c, _) in cols {
                let j = self.column(c, &p);
                self.jm.push(w * j);
            }
            for (a, (&(_, pa), ja)) in cols.iter().zip(&self.jm).enumerate() {
                self.g[pa] += ja.dot(&r);
                let ja = ja / w;
                for (b, (&(_, pb), jb)) in cols.iter().zip(&self.jm).enumerate().take(a + 1) {
                    let v = ja.dot(jb);
                    let (i, k) = if pa >= pb { (pa, pb) } else { (pb, pa) };
                    // The pair (b, a) once more, on the diagonal when one coordinate drives
                    // both columns (a coupling).
                    self.h_lower[k * n + i] += if pa == pb && a != b { 2.0 * v } else { v };
                }
            }
        }
        for k in 0..n {
            for i in k..n {
                let v = self.h_lower[k * n + i];
                self.h[(i, k)] = v;
                self.h[(k, i)] = v;
            }
        }
    }

    /// Factorises `H + λ·diag(H)` into `self.factor`; an unknown without an equation (a pivot
    /// left with the damping only) is an error.
    fn factorise(&mut self, lambda: f64) -> Result<(), ChainError> {
        let mut a = match self.factor.take() {
            Some(f) => f.unpack(),
            None => self.h.clone(),
        };
        a.copy_from(&self.h);
        for i in 0..self.params {
            a[(i, i)] += lambda * self.h[(i, i)].max(1e-12);
        }
        let Some(ch) = Cholesky::new(a) else {
            return Err(self.unobservable());
        };
        let l = ch.l_dirty();
        let top = (0..self.params).fold(0.0f64, |m, i| m.max(self.h[(i, i)]));
        let degenerate = (0..self.params).any(|i| l[(i, i)] * l[(i, i)] < 1e-10 * top);
        self.factor = Some(ch);
        if degenerate {
            return Err(self.unobservable());
        }
        Ok(())
    }

    /// The gradient `g = Σ w Jᵀr` alone at the last forward pass.
    fn gradient(&mut self, observed: &[Vector3<f64>]) {
        self.g.fill(0.0);
        for (mi, m) in self.model.markers.iter().enumerate() {
            let Some((p, r, w)) = self.residual(mi, observed) else {
                continue;
            };
            for &(c, pa) in &self.chain_params[m.body] {
                self.g[pa] += w * self.column(c, &p).dot(&r);
            }
        }
    }

    /// Marker `mi`'s predicted position, its residual to the observed one and its weight
    /// (the marker's times the loss's IRLS weight); `None` where it is not seen or weighs 0.
    fn residual(
        &self,
        mi: usize,
        observed: &[Vector3<f64>],
    ) -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
        let (m, x) = (&self.model.markers[mi], observed[mi]);
        if !x.x.is_finite() || m.weight == 0.0 {
            return None;
        }
        let p = self.predicted[mi];
        let r = p - x;
        Some((p, r, m.weight * self.loss(r.norm()).1))
    }

    /// Column `c` of the Jacobian at the point `p`: `d p / d unknown`, the step's axis ×
    /// (p − a point of it) for a rotation, the axis for a translation, times the drive's scale.
    fn column(&self, c: usize, p: &Vector3<f64>) -> Vector3<f64> {
        let col = self.columns[c];
        let j = if col.rotation {
            self.axis[c].cross(&(p - self.point[c]))
        } else {
            self.axis[c]
        };
        col.scale * j
    }

    /// `trial = state + step`.
    fn step_state(&mut self, state: &ChainState) {
        self.trial.q.copy_from_slice(&state.q);
        self.trial.balls.copy_from_slice(&state.balls);
        for (i, p) in self.param_of.iter().enumerate() {
            if let Some(p) = p {
                self.trial.q[i] += self.g[*p];
            }
        }
        let ball0 = self.params - 3 * self.model.balls.len();
        for (b, r) in self.trial.balls.iter_mut().enumerate() {
            let d = Vector3::new(
                self.g[ball0 + 3 * b],
                self.g[ball0 + 3 * b + 1],
                self.g[ball0 + 3 * b + 2],
            );
            *r *= UnitQuaternion::from_scaled_axis(d);
        }
    }

    /// Solves one frame from `state` (the previous frame's solution, or a first guess),
    /// leaving the solution in `state`. `observed[i]` is marker `i`'s position, lab, m (NaN
    /// where it is not seen).
    pub fn solve(
        &mut self,
        state: &mut ChainState,
        observed: &[Vector3<f64>],
    ) -> Result<FrameFit, ChainError> {
        let seen = observed.iter().filter(|x| x.x.is_finite()).count();
        self.forward(state);
        let mut cost = self.cost(observed);
        let mut lambda = 1e-9;
        let mut iterations = 0;
        // After a small accepted step the last factorisation is kept and only the gradient is
        // made again (a simplified Gauss–Newton step: the fixed point is the same, `g = 0`, and
        // on noisy markers Gauss–Newton converges only linearly anyway).
        let mut reuse = false;
        while iterations < self.options.max_iterations {
            iterations += 1;
            if reuse {
                self.gradient(observed);
            } else {
                self.normal_equations(observed);
            }
            self.g0.copy_from(&self.g);
            let mut moved = false;
            let mut small = false;
            for _ in 0..12 {
                if !reuse {
                    self.factorise(lambda)?;
                }
                self.g.copy_from(&self.g0);
                self.g.neg_mut();
                self.factor
                    .as_ref()
                    .expect("factorised")
                    .solve_mut(&mut self.g);
                let step = self.g.amax();
                self.step_state(state);
                if step < self.options.tolerance && reuse {
                    // Small on the kept factorisation: take it, then one fresh Gauss–Newton step
                    // decides (its convergence is quadratic where the residual is zero).
                    std::mem::swap(state, &mut self.trial);
                    self.forward(state);
                    cost = self.cost(observed);
                    moved = true;
                    reuse = false;
                    break;
                }
                small = step < self.options.tolerance;
                if small {
                    // Converged: the step is below the tolerance; take it unchecked.
                    std::mem::swap(state, &mut self.trial);
                    moved = true;
                    break;
                }
                let mut trial = std::mem::take(&mut self.trial);
                self.forward(&trial);
                let c = self.cost(observed);
                if c <= cost {
                    cost = c;
                    std::mem::swap(state, &mut trial);
                    self.trial = trial;
                    lambda = (lambda * 0.1).max(1e-12);
                    moved = true;
                    reuse = step < REUSE_BELOW;
                    break;
                }
                self.trial = trial;
                if reuse {
                    // The kept factorisation did not descend: fresh normal equations.
                    self.forward(state);
                    self.normal_equations(observed);
                    self.g0.copy_from(&self.g);
                    reuse = false;
                } else {
                    lambda *= 10.0;
                }
            }
            if !moved {
                self.forward(state);
                break;
            }
            if small {
                break;
            }
        }
        self.forward(state);
        cost = self.cost(observed);
        let mut ss = 0.0;
        for (p, x) in self.predicted.iter().zip(observed) {
            if x.x.is_finite() {
                ss += (p - x).norm_squared();
            }
        }
        Ok(FrameFit {
            cost,
            rms_m: if seen > 0 {
                (ss / seen as f64).sqrt()
            } else {
                f64::NAN
            },
            iterations,
            observed: seen,
        })
    }

    /// The error for a singular system: how many degrees of freedom have no equation, and
    /// which unknowns they involve.
    fn unobservable(&self) -> ChainError {
        let (missing, names) = self.null_unknowns();
        ChainError::Unobservable(format!(
            "{} without an equation, in: {}",
            match missing {
                0 | 1 => "1 degree of freedom".to_string(),
                n => format!("{n} degrees of freedom"),
            },
            if names.is_empty() {
                "the chain".to_string()
            } else {
                names.join(", ")
            }
        ))
    }

    /// The near-null space of the last normal equations: its dimension, and the unknowns it
    /// involves by name (a ball once, as `<joint> rotation`).
    fn null_unknowns(&self) -> (usize, Vec<String>) {
        let eig = self.h.clone().symmetric_eigen();
        let top = eig.eigenvalues.amax().max(1e-300);
        let mut out = Vec::new();
        let mut missing = 0;
        for (k, &l) in eig.eigenvalues.iter().enumerate() {
            if l > 1e-10 * top {
                continue;
            }
            missing += 1;
            let v = eig.eigenvectors.column(k);
            for p in 0..self.params {
                if v[p].abs() > 0.3 {
                    let name = self.unknown_name(p);
                    if !out.contains(&name) {
                        out.push(name);
                    }
                }
            }
        }
        (missing, out)
    }

    /// The coordinate unknown `p` solves for (`None`: a ball's).
    pub fn coordinate_of(&self, p: usize) -> Option<usize> {
        self.param_of.iter().position(|&q| q == Some(p))
    }

    /// The name of unknown `p`: its coordinate's, or `<ball> rotation`.
    pub fn unknown_name(&self, p: usize) -> String {
        if let Some(i) = self.param_of.iter().position(|&q| q == Some(p)) {
            return self.model.coordinates[i].name.clone();
        }
        let ball0 = self.params - 3 * self.model.balls.len();
        format!("{} rotation", self.model.balls[(p - ball0) / 3])
    }

    /// Checks that every unknown has an equation when all markers are seen, at `state`
    /// (the error names the unknowns that have none).
    pub fn check_observable(&mut self, state: &ChainState) -> Result<(), ChainError> {
        self.forward(state);
        // Unit residuals are irrelevant to H; any finite observation will do.
        let observed = self.predicted.clone();
        self.normal_equations(&observed);
        if self.null_unknowns().0 == 0 {
            Ok(())
        } else {
            Err(self.unobservable())
        }
    }

    /// The lab axes and points of the columns of body `b`'s own joint at the last state
    /// evaluated (for the generalized forces): `(coordinate or ball unknown, scale, rotation,
    /// axis, point)`.
    pub fn joint_axes(
        &self,
        b: usize,
    ) -> impl Iterator<Item = (usize, f64, bool, Vector3<f64>, Vector3<f64>)> + '_ {
        self.own[b].clone().map(move |c| {
            let col = self.columns[c];
            (
                col.param,
                col.scale,
                col.rotation,
                self.axis[c],
                self.point[c],
            )
        })
    }

    /// Evaluates `state` (poses, marker positions, joint axes) without solving.
    pub fn evaluate(&mut self, state: &ChainState) {
        self.forward(state);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A planar two-link arm: shoulder rotation about Z at the origin, elbow rotation about Z
    /// at 0.3 m down the upper arm; one marker at each distal end.
    fn two_link() -> ChainModel {
        let z = Vector3::z_axis();
        ChainModel {
            bodies: vec![
                Body {
                    name: "upper".into(),
                    parent: None,
                    joint: "shoulder".into(),
                    steps: vec![Step::Rotation {
                        axis: z,
                        drive: Drive::coordinate(0),
                    }],
                },
                Body {
                    name: "fore".into(),
                    parent: Some(0),
                    joint: "elbow".into(),
                    steps: vec![
                        Step::Fixed(Isometry3::translation(0.0, -0.3, 0.0)),
                        Step::Rotation {
                            axis: z,
                            drive: Drive::coordinate(1),
                        },
                    ],
                },
            ],
            coordinates: vec![
                Coordinate {
                    name: "shoulder_fe".into(),
                    rotational: true,
                    free: true,
                },
                Coordinate {
                    name: "elbow_fe".into(),
                    rotational: true,
                    free: true,
                },
            ],
            balls: vec![],
            markers: vec![
                ChainMarker {
                    name: "EL".into(),
                    body: 0,
                    local: Vector3::new(0.0, -0.3, 0.0),
                    weight: 1.0,
                },
                ChainMarker {
                    name: "US".into(),
                    body: 1,
                    local: Vector3::new(0.0, -0.25, 0.0),
                    weight: 1.0,
                },
            ],
        }
    }

    #[test]
    fn two_link_closed_form() {
        // Elbow at 0.3(sin a, −cos a); wrist 0.25 further at angle a + b.
        let (a, b) = (0.4_f64, 1.1_f64);
        let el = Vector3::new(0.3 * a.sin(), -0.3 * a.cos(), 0.0);
        let us = el + Vector3::new(0.25 * (a + b).sin(), -0.25 * (a + b).cos(), 0.0);
        let mut s = ChainSolver::new(two_link(), SolverOptions::default()).unwrap();
        let mut st = s.model().zero_state();
        let fit = s.solve(&mut st, &[el, us]).unwrap();
        assert_relative_eq!(st.q[0], a, epsilon = 1e-12);
        assert_relative_eq!(st.q[1], b, epsilon = 1e-12);
        assert!(fit.rms_m < 1e-12, "{fit:?}");
    }

    #[test]
    fn a_free_body_with_a_ball_recovers_any_pose() {
        // A free body (translation + ball) with four markers: the fit is the exact pose.
        let mut m = ChainModel {
            bodies: vec![Body {
                name: "thorax".into(),
                parent: None,
                joint: "free".into(),
                steps: vec![
                    Step::Translation {
                        axis: Vector3::x_axis(),
                        drive: Drive::coordinate(0),
                    },
                    Step::Translation {
                        axis: Vector3::y_axis(),
                        drive: Drive::coordinate(1),
                    },
                    Step::Translation {
                        axis: Vector3::z_axis(),
                        drive: Drive::coordinate(2),
                    },
                    Step::Ball { index: 0 },
                ],
            }],
            coordinates: ["x", "y", "z"]
                .iter()
                .map(|n| Coordinate {
                    name: n.to_string(),
                    rotational: false,
                    free: true,
                })
                .collect(),
            balls: vec!["thorax".into()],
            markers: vec![],
        };
        for (i, p) in [
            [0.1, 0.0, 0.0],
            [0.0, 0.2, 0.0],
            [0.0, 0.0, 0.15],
            [0.05, 0.05, 0.05],
        ]
        .iter()
        .enumerate()
        {
            m.markers.push(ChainMarker {
                name: format!("M{i}"),
                body: 0,
                local: Vector3::from(*p),
                weight: 1.0,
            });
        }
        let truth = Isometry3::new(Vector3::new(0.3, 1.2, -0.4), Vector3::new(2.0, -1.0, 0.5));
        let obs: Vec<_> = m
            .markers
            .iter()
            .map(|mk| (truth * nalgebra::Point3::from(mk.local)).coords)
            .collect();
        let mut s = ChainSolver::new(m, SolverOptions::default()).unwrap();
        let mut st = s.model().zero_state();
        s.solve(&mut st, &obs).unwrap();
        let mut poses = [Isometry3::identity()];
        s.model().body_poses(&st, &mut poses);
        assert_relative_eq!(
            poses[0].to_homogeneous(),
            truth.to_homogeneous(),
            epsilon = 1e-10
        );
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let mut s = ChainSolver::new(two_link(), SolverOptions::default()).unwrap();
        let st = ChainState {
            q: vec![0.3, -0.7],
            balls: vec![],
        };
        s.forward(&st);
        let p0 = s.predicted.clone();
        // Observations at the prediction + (1,0,0) for the wrist marker: g = Jᵀ r.
        let mut obs = p0.clone();
        obs[1] -= Vector3::new(1.0, 0.0, 0.0);
        s.normal_equations(&obs);
        for p in 0..2 {
            let mut st2 = st.clone();
            let h = 1e-7;
            st2.q[p] += h;
            s.forward(&st2);
            let fd = (s.predicted[1] - p0[1]) / h;
            assert_relative_eq!(s.g[p], fd.x, epsilon = 1e-6);
        }
    }

    #[test]
    fn a_coupled_coordinate_counts_both_of_its_columns() {
        // One coordinate turns the body about Z and, at half the rate, about X (a linear
        // coupling, OpenSim's LinearFunction): H = |dp/dq|² for the one marker.
        let m = ChainModel {
            bodies: vec![Body {
                name: "b".into(),
                parent: None,
                joint: "j".into(),
                steps: vec![
                    Step::Rotation {
                        axis: Vector3::z_axis(),
                        drive: Drive::coordinate(0),
                    },
                    Step::Rotation {
                        axis: Vector3::x_axis(),
                        drive: Drive::Coordinate {
                            index: 0,
                            scale: 0.5,
                            offset: 0.1,
                        },
                    },
                ],
            }],
            coordinates: vec![Coordinate {
                name: "q".into(),
                rotational: true,
                free: true,
            }],
            balls: vec![],
            markers: vec![ChainMarker {
                name: "M".into(),
                body: 0,
                local: Vector3::new(0.1, -0.3, 0.05),
                weight: 1.0,
            }],
        };
        let mut s = ChainSolver::new(m, SolverOptions::default()).unwrap();
        let st = ChainState {
            q: vec![0.4],
            balls: vec![],
        };
        s.forward(&st);
        let p0 = s.predicted[0];
        s.normal_equations(&[p0]);
        let h = 1e-7;
        s.forward(&ChainState {
            q: vec![0.4 + h],
            balls: vec![],
        });
        let fd = (s.predicted[0] - p0) / h;
        assert_relative_eq!(s.h[(0, 0)], fd.norm_squared(), max_relative = 1e-6);
    }

    #[test]
    fn an_unobservable_joint_is_named() {
        // The wrist marker on the elbow axis: the elbow angle has no equation.
        let mut m = two_link();
        m.markers[1].local = Vector3::zeros();
        let mut s = ChainSolver::new(m, SolverOptions::default()).unwrap();
        let st = s.model().zero_state();
        let e = s.check_observable(&st).unwrap_err().to_string();
        assert!(e.contains("elbow_fe") && !e.contains("shoulder_fe"), "{e}");
    }

    #[test]
    fn huber_bounds_the_pull_of_a_far_marker() {
        // Three markers on the forearm, one 50 mm off: least squares moves the elbow angle
        // by much more than Huber's loss with δ = 5 mm.
        let mut m = two_link();
        for (i, y) in [-0.1, -0.2].iter().enumerate() {
            m.markers.push(ChainMarker {
                name: format!("F{i}"),
                body: 1,
                local: Vector3::new(0.02, *y, 0.0),
                weight: 1.0,
            });
        }
        let truth = ChainState {
            q: vec![0.2, 0.9],
            balls: vec![],
        };
        let mut s = ChainSolver::new(m.clone(), SolverOptions::default()).unwrap();
        s.forward(&truth);
        let mut obs = s.predicted.clone();
        obs[1] += Vector3::new(0.05, 0.0, 0.0);
        let mut ls = m.zero_state();
        s.solve(&mut ls, &obs).unwrap();
        let mut hub = ChainSolver::new(
            m.clone(),
            SolverOptions {
                huber_m: Some(0.005),
                ..Default::default()
            },
        )
        .unwrap();
        let mut hs = m.zero_state();
        hub.solve(&mut hs, &obs).unwrap();
        let e_ls = (ls.q[1] - truth.q[1]).abs();
        let e_h = (hs.q[1] - truth.q[1]).abs();
        assert!(e_h < 0.5 * e_ls, "huber {e_h} vs least squares {e_ls}");
    }
}

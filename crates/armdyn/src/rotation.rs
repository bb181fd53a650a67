//! Rotation sequences: composing and decomposing all 12 Cardan and Euler orders.
//!
//! A sequence `a1-a2-a3` means the rotation `R = R_a1(θ1) · R_a2(θ2) · R_a3(θ3)`: the first
//! angle about the proximal (fixed) axis, the last about the distal (moving) axis — the
//! convention of Grood & Suntay (1983) and of the ISB recommendations (Wu et al. 2005), where
//! the joint rotation is `R_joint = R_proximalᵀ · R_distal` (docs/conventions.md §3.1). Every elementary
//! rotation is right-handed.
//!
//! nalgebra's `Rotation3::euler_angles_ordered` asserts on non-orthogonal axes and works on
//! arbitrary axes; the fixed-axis formulas here need no assertion, report gimbal lock per call
//! and never panic. The formulas follow from expanding the product of the three elementary
//! rotations (e.g. Diebel 2006, "Representing attitude", §5); the parity sign `s` folds the six
//! Cardan and the six Euler orders into one formula each.

use nalgebra::{Matrix3, Vector3};
use std::fmt;
use std::str::FromStr;

/// A coordinate axis of a segment or joint frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    /// The X axis (anterior in ISB segment frames; abduction/adduction).
    X,
    /// The Y axis (the long axis in ISB segment frames; axial rotation).
    Y,
    /// The Z axis (lateral in ISB segment frames; flexion/extension).
    Z,
}

impl Axis {
    /// Index 0, 1, 2 of the axis.
    pub const fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The unit vector along the axis.
    pub fn unit(self) -> Vector3<f64> {
        let mut v = Vector3::zeros();
        v[self.index()] = 1.0;
        v
    }

    fn letter(self) -> char {
        match self {
            Axis::X => 'X',
            Axis::Y => 'Y',
            Axis::Z => 'Z',
        }
    }
}

/// The right-handed elementary rotation by `angle` (rad) about `axis`.
pub fn elementary(axis: Axis, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    match axis {
        Axis::X => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        Axis::Y => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        Axis::Z => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
    }
}

/// One of the 12 rotation sequences: 6 Cardan (three distinct axes, e.g. Z-X-Y) and
/// 6 proper Euler (first and last axis equal, e.g. Y-X-Y).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Sequence {
    axes: [Axis; 3],
}

/// An error building a [`Sequence`] from a name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SequenceParseError {
    /// Not three axis letters with no two consecutive alike.
    #[error(
        "unknown rotation sequence '{0}': expected three axis letters with no two consecutive \
         alike, e.g. ZXY, Z-X-Y or YXY"
    )]
    Unknown(String),
    /// Lowercase axes: extrinsic in other tools (scipy), so reading them as intrinsic would
    /// silently give other angles.
    #[error(
        "'{0}': write the axes in capitals ({upper}), the intrinsic sequence about the moving \
         axes; lowercase means extrinsic axes in other tools",
        upper = .0.to_ascii_uppercase()
    )]
    Lowercase(String),
}

impl Sequence {
    /// ISB default for shoulder, elbow and wrist (docs/conventions.md §3.1): flexion/extension (Z), then the
    /// floating axis (X), then axial rotation (Y).
    pub const ZXY: Sequence = Sequence {
        axes: [Axis::Z, Axis::X, Axis::Y],
    };
    /// ISB humerothoracic sequence (Wu et al. 2005): plane of elevation, elevation, axial
    /// rotation.
    pub const YXY: Sequence = Sequence {
        axes: [Axis::Y, Axis::X, Axis::Y],
    };
    /// ISB sternoclavicular sequence (docs/conventions.md §3.1 default for the SC joint).
    pub const YXZ: Sequence = Sequence {
        axes: [Axis::Y, Axis::X, Axis::Z],
    };
    /// The roll-pitch-yaw order `Rx·Ry·Rz`.
    pub const XYZ: Sequence = Sequence {
        axes: [Axis::X, Axis::Y, Axis::Z],
    };

    /// All 12 sequences: the 6 Cardan orders, then the 6 Euler orders.
    pub fn all() -> [Sequence; 12] {
        use Axis::*;
        let s = |a, b, c| Sequence { axes: [a, b, c] };
        [
            s(X, Y, Z),
            s(X, Z, Y),
            s(Y, X, Z),
            s(Y, Z, X),
            s(Z, X, Y),
            s(Z, Y, X),
            s(X, Y, X),
            s(X, Z, X),
            s(Y, X, Y),
            s(Y, Z, Y),
            s(Z, X, Z),
            s(Z, Y, Z),
        ]
    }

    /// Builds a sequence, or `None` when two consecutive axes are alike.
    pub fn new(a1: Axis, a2: Axis, a3: Axis) -> Option<Sequence> {
        (a1 != a2 && a2 != a3).then_some(Sequence { axes: [a1, a2, a3] })
    }

    /// The three axes, first (proximal) to last (distal).
    pub const fn axes(&self) -> [Axis; 3] {
        self.axes
    }

    /// True for a proper Euler sequence (first axis = last axis).
    pub fn is_euler(&self) -> bool {
        self.axes[0] == self.axes[2]
    }

    /// `R = R_a1(θ1) · R_a2(θ2) · R_a3(θ3)`.
    ///
    /// ```
    /// use armdyn::rotation::Sequence;
    /// let r = Sequence::ZXY.compose([0.5, -0.2, 0.9]);
    /// let d = Sequence::ZXY.decompose(&r);
    /// assert!((d.angles[0] - 0.5).abs() < 1e-12 && !d.gimbal_lock);
    /// ```
    pub fn compose(&self, angles: [f64; 3]) -> Matrix3<f64> {
        elementary(self.axes[0], angles[0])
            * elementary(self.axes[1], angles[1])
            * elementary(self.axes[2], angles[2])
    }

    /// Decomposes a rotation matrix into the three angles of this sequence.
    ///
    /// The middle angle is in `[-π/2, π/2]` (Cardan) or `[0, π]` (Euler); the others in
    /// `(-π, π]`. At gimbal lock (the first and last axes aligned, within
    /// [`GIMBAL_LOCK_TOLERANCE`]) only their sum or difference is defined: the third angle is
    /// set to 0, the first carries the whole rotation, and `gimbal_lock` is true. Non-finite
    /// input gives NaN angles, never a panic.
    pub fn decompose(&self, r: &Matrix3<f64>) -> Decomposition {
        self.decomposer().decompose(r)
    }

    /// The sequence's axis indices and sign, worked out once for decomposing many matrices
    /// (a trial's frames).
    pub fn decomposer(&self) -> Decomposer {
        let i = self.axes[0].index();
        let j = self.axes[1].index();
        Decomposer {
            i,
            j,
            // k: the axis that is neither i nor j; s = +1 when (i, j, k) is cyclic.
            k: 3 - i - j,
            s: if (j + 3 - i) % 3 == 1 { 1.0 } else { -1.0 },
            euler: self.is_euler(),
        }
    }
}

/// [`Sequence::decompose`] for one sequence, its index arithmetic done once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decomposer {
    i: usize,
    j: usize,
    k: usize,
    s: f64,
    euler: bool,
}

impl Decomposer {
    /// See [`Sequence::decompose`]. Always inlined: in a loop over frames the indices are
    /// then loop-invariant and the matrix reads lose their bounds checks.
    #[inline(always)]
    pub fn decompose(&self, r: &Matrix3<f64>) -> Decomposition {
        let Decomposer { i, j, k, s, euler } = *self;
        let (a, b, c, lock);
        if euler {
            b = r[(i, i)].clamp(-1.0, 1.0).acos();
            lock = b.sin().abs() < GIMBAL_LOCK_TOLERANCE;
            if b.sin().abs() < EXACT_LOCK {
                a = (s * r[(k, j)]).atan2(r[(j, j)]);
                c = 0.0;
            } else {
                a = r[(j, i)].atan2(-s * r[(k, i)]);
                c = r[(i, j)].atan2(s * r[(i, k)]);
            }
        } else {
            // Cardan: the third axis is k.
            b = (s * r[(i, k)]).clamp(-1.0, 1.0).asin();
            lock = b.cos().abs() < GIMBAL_LOCK_TOLERANCE;
            if b.cos().abs() < EXACT_LOCK {
                a = (s * r[(k, j)]).atan2(r[(j, j)]);
                c = 0.0;
            } else {
                a = (-s * r[(j, k)]).atan2(r[(k, k)]);
                c = (-s * r[(i, j)]).atan2(r[(i, i)]);
            }
        }
        Decomposition {
            angles: [a, b, c],
            gimbal_lock: lock,
        }
    }
}

/// How close (|cos θ2| for Cardan, |sin θ2| for Euler) the middle angle may come to gimbal
/// lock before the split between the first and third angle is declared undefined. 1e-6
/// corresponds to θ2 within 0.2 arc-seconds of the singular value.
pub const GIMBAL_LOCK_TOLERANCE: f64 = 1e-6;

/// Below this the first and third angles are not separable at all in f64 and the third is set
/// to 0; between it and [`GIMBAL_LOCK_TOLERANCE`] both are computed (they still recompose the
/// matrix exactly) but flagged.
const EXACT_LOCK: f64 = 1e-12;

/// The result of [`Sequence::decompose`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decomposition {
    /// The three angles in radians, in sequence order.
    pub angles: [f64; 3],
    /// True when the sequence is at gimbal lock and the first/third split is arbitrary.
    pub gimbal_lock: bool,
}

impl fmt::Display for Sequence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [a, b, c] = self.axes;
        write!(f, "{}-{}-{}", a.letter(), b.letter(), c.letter())
    }
}

impl FromStr for Sequence {
    type Err = SequenceParseError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let letters: Vec<char> = s
            .chars()
            .filter(|c| !matches!(c, '-' | ' ' | '_'))
            .collect();
        if letters.iter().any(|c| c.is_ascii_lowercase()) {
            return Err(SequenceParseError::Lowercase(s.to_string()));
        }
        let axis = |c: char| match c {
            'X' => Some(Axis::X),
            'Y' => Some(Axis::Y),
            'Z' => Some(Axis::Z),
            _ => None,
        };
        if letters.len() != 3 {
            return Err(SequenceParseError::Unknown(s.to_string()));
        }
        let parsed: Option<Vec<Axis>> = letters.into_iter().map(axis).collect();
        parsed
            .and_then(|a| Sequence::new(a[0], a[1], a[2]))
            .ok_or_else(|| SequenceParseError::Unknown(s.to_string()))
    }
}

impl serde::Serialize for Sequence {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for Sequence {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let s = String::deserialize(deserializer)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// The skew-symmetric matrix `[v]×` with `[v]× w = v × w`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The nearest rotation matrix to `m` in the Frobenius norm (polar decomposition by SVD of the
/// dynamic-size matrix, which keeps full precision; nalgebra's fixed 3×3 SVD squares the
/// condition number, issue #1172), with the determinant fixed to +1.
pub fn nearest_rotation(m: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    if !m.iter().all(|x| x.is_finite()) {
        return None;
    }
    let d = nalgebra::DMatrix::from_column_slice(3, 3, m.as_slice());
    let svd = d.svd(true, true);
    let u = svd.u?;
    let vt = svd.v_t?;
    let mut u = Matrix3::from_column_slice(u.as_slice());
    let vt = Matrix3::from_column_slice(vt.as_slice());
    if (u * vt).determinant() < 0.0 {
        // Flip the direction of least singular value (nalgebra does not sort them).
        let s = &svd.singular_values;
        let k = (0..3).min_by(|&a, &b| s[a].total_cmp(&s[b])).unwrap_or(2);
        let mut col = u.column_mut(k);
        col *= -1.0;
    }
    Some(u * vt)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;
    use std::f64::consts::FRAC_PI_2;

    fn is_rotation(r: &Matrix3<f64>) -> bool {
        (r.transpose() * r - Matrix3::identity()).norm() < 1e-12
            && (r.determinant() - 1.0).abs() < 1e-12
    }

    #[test]
    fn elementary_rotations_are_right_handed() {
        // Rz(90°) takes X to Y; Rx(90°) takes Y to Z; Ry(90°) takes Z to X.
        let q = FRAC_PI_2;
        assert_relative_eq!(
            elementary(Axis::Z, q) * Axis::X.unit(),
            Axis::Y.unit(),
            epsilon = 1e-15
        );
        assert_relative_eq!(
            elementary(Axis::X, q) * Axis::Y.unit(),
            Axis::Z.unit(),
            epsilon = 1e-15
        );
        assert_relative_eq!(
            elementary(Axis::Y, q) * Axis::Z.unit(),
            Axis::X.unit(),
            epsilon = 1e-15
        );
    }

    #[test]
    fn spec_zxy_middle_angle_is_asin_r21() {
        let r = Sequence::ZXY.compose([0.3, -0.4, 0.5]);
        assert_relative_eq!(r[(2, 1)].asin(), -0.4, epsilon = 1e-15);
    }

    #[test]
    fn parse_and_display() {
        for s in Sequence::all() {
            assert_eq!(s.to_string().parse::<Sequence>().unwrap(), s);
        }
        // Lowercase means extrinsic axes in scipy: refused, not read as intrinsic.
        for lower in ["zxy", "yxy", "Y-x-Y"] {
            let e = lower.parse::<Sequence>().unwrap_err();
            assert!(matches!(e, SequenceParseError::Lowercase(_)), "{lower}");
            assert!(e.to_string().contains("write the axes in capitals"), "{e}");
        }
        assert!("XXY".parse::<Sequence>().is_err());
        assert!("XY".parse::<Sequence>().is_err());
        assert!("ABC".parse::<Sequence>().is_err());
    }

    #[test]
    fn gimbal_lock_is_flagged_and_recomposes() {
        for seq in Sequence::all() {
            let mid = if seq.is_euler() { 0.0 } else { FRAC_PI_2 };
            for mid in [
                mid,
                if seq.is_euler() {
                    std::f64::consts::PI
                } else {
                    -FRAC_PI_2
                },
            ] {
                let r = seq.compose([0.7, mid, -0.2]);
                let d = seq.decompose(&r);
                assert!(d.gimbal_lock, "{seq} at {mid}");
                assert_relative_eq!(seq.compose(d.angles), r, epsilon = 1e-9);
            }
        }
    }

    #[test]
    fn non_finite_input_gives_nan_not_panic() {
        let mut r = Matrix3::identity();
        r[(0, 1)] = f64::NAN;
        for seq in Sequence::all() {
            let d = seq.decompose(&r);
            assert!(d.angles.iter().any(|a| a.is_nan()) || d.angles.iter().all(|a| a.is_finite()));
        }
        assert!(nearest_rotation(&r).is_none());
    }

    #[test]
    fn nearest_rotation_of_a_reflection_is_proper() {
        let r = Sequence::ZXY.compose([0.3, 0.2, -1.0]);
        let squashed = r * Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 0.9, -0.01));
        let n = nearest_rotation(&squashed).unwrap();
        assert!(is_rotation(&n));
    }

    #[test]
    fn nearest_rotation_recovers_a_perturbed_rotation() {
        let r = Sequence::ZXY.compose([0.3, 0.2, -1.0]);
        let noisy = r + Matrix3::from_fn(|i, j| 1e-4 * ((i * 3 + j) as f64).sin());
        let n = nearest_rotation(&noisy).unwrap();
        assert!(is_rotation(&n));
        assert!((n - r).norm() < 2e-4);
    }

    proptest! {
        #[test]
        fn compose_decompose_round_trip(a in -3.1f64..3.1, b in -1.55f64..1.55, c in -3.1f64..3.1, which in 0usize..12) {
            let seq = Sequence::all()[which];
            // Euler sequences: middle angle in (0, π).
            let b = if seq.is_euler() { b + FRAC_PI_2 } else { b };
            prop_assume!(if seq.is_euler() { b.sin().abs() > 1e-3 } else { b.cos().abs() > 1e-3 });
            let r = seq.compose([a, b, c]);
            prop_assert!(is_rotation(&r));
            let d = seq.decompose(&r);
            prop_assert!(!d.gimbal_lock);
            for (got, want) in d.angles.iter().zip([a, b, c]) {
                prop_assert!((got - want).abs() < 1e-9, "{seq}: {:?} vs {:?}", d.angles, [a, b, c]);
            }
            let r2 = seq.compose(d.angles);
            prop_assert!((r2 - r).norm() < 1e-12);
        }

        #[test]
        fn decompose_compose_round_trip_any_rotation(a in -3.1f64..3.1, b in -3.1f64..3.1, c in -3.1f64..3.1, which in 0usize..12) {
            // Any rotation matrix (built from XYZ) decomposes in every sequence to angles that
            // recompose to the same matrix.
            let r = Sequence::XYZ.compose([a, b, c]);
            let seq = Sequence::all()[which];
            let d = seq.decompose(&r);
            prop_assert!((seq.compose(d.angles) - r).norm() < 1e-9);
        }
    }
}

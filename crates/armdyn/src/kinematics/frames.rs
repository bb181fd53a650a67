//! Anatomical segment frames from landmarks (docs/conventions.md §2, after Wu et al. 2005, J Biomech
//! 38:981–992): origin at the proximal joint centre, Y proximal along the long axis, X
//! anterior, Z to the right. Each axis is normalised and the frame re-orthogonalised in the
//! order of the definition.

use nalgebra::{Matrix3, Vector3};

/// An anatomical frame: orientation (columns X, Y, Z in the lab) and origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnatomicalFrame {
    /// Anatomical → lab rotation; columns are the X, Y, Z axes.
    pub rotation: Matrix3<f64>,
    /// Origin (the proximal joint centre), m.
    pub origin: Vector3<f64>,
}

impl AnatomicalFrame {
    /// Lab point `p` in this frame's axes, from its origin.
    pub fn to_local(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation.transpose() * (p - self.origin)
    }
}

/// Two landmarks too close, or three collinear: the axis is undefined.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{segment} frame: {what} is degenerate (coincident or collinear landmarks)")]
pub struct FrameError {
    /// The segment.
    pub segment: &'static str,
    /// The axis or plane concerned.
    pub what: &'static str,
}

fn unit(
    v: Vector3<f64>,
    segment: &'static str,
    what: &'static str,
) -> Result<Vector3<f64>, FrameError> {
    let n = v.norm();
    if n > 1e-9 && n.is_finite() {
        Ok(v / n)
    } else {
        Err(FrameError { segment, what })
    }
}

fn frame(
    x: Vector3<f64>,
    y: Vector3<f64>,
    z: Vector3<f64>,
    origin: Vector3<f64>,
) -> AnatomicalFrame {
    AnatomicalFrame {
        rotation: Matrix3::from_columns(&[x, y, z]),
        origin,
    }
}

/// A frame carried by three markers (e.g. on a force sensor): origin at `origin`, X towards
/// `on_x`, Z normal to the plane of the three (X × (in_xy − origin)), Y = Z × X, so `in_xy`
/// lies on the +Y side of the X-Y plane.
pub fn from_three_markers(
    origin: &Vector3<f64>,
    on_x: &Vector3<f64>,
    in_xy: &Vector3<f64>,
) -> Result<AnatomicalFrame, FrameError> {
    let x = unit(on_x - origin, "marker", "the origin → X marker axis")?;
    let z = unit(
        x.cross(&(in_xy - origin)),
        "marker",
        "the plane of the three markers",
    )?;
    Ok(frame(x, z.cross(&x), z, *origin))
}

/// The midpoint of two points.
pub fn mid(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    (a + b) * 0.5
}

/// Thorax: origin IJ; Y = mid(IJ, C7) − mid(PX, T8); Z normal to the plane (IJ, C7,
/// mid(PX, T8)) pointing right; X = Y × Z; Z = X × Y.
pub fn thorax(
    ij: &Vector3<f64>,
    px: &Vector3<f64>,
    c7: &Vector3<f64>,
    t8: &Vector3<f64>,
) -> Result<AnatomicalFrame, FrameError> {
    let low = mid(px, t8);
    let y = unit(mid(ij, c7) - low, "thorax", "Y (mid(IJ,C7) − mid(PX,T8))")?;
    // (C7 − IJ) points back, (low − IJ) down: back × down = right.
    let z = unit(
        (c7 - ij).cross(&(low - ij)),
        "thorax",
        "plane IJ-C7-mid(PX,T8)",
    )?;
    let x = unit(y.cross(&z), "thorax", "X")?;
    let z = x.cross(&y);
    Ok(frame(x, y, z, *ij))
}

/// Thorax without PX and T8 (docs/conventions.md §2): origin IJ; Z from the left acromion to
/// the right one; X from C7 to IJ, made normal to Z; Y = Z × X (proximal). The long axis is
/// then normal to the acromion line and to the C7–IJ line, so that the thorax's axial rotation
/// and lateral bending follow the acromia (which move with the shoulder girdle) and its
/// flexion differs from ISB's by the inclination of the C7–IJ line.
pub fn thorax_from_acromia(
    ij: &Vector3<f64>,
    c7: &Vector3<f64>,
    right_acromion: &Vector3<f64>,
    left_acromion: &Vector3<f64>,
) -> Result<AnatomicalFrame, FrameError> {
    let z = unit(
        right_acromion - left_acromion,
        "thorax",
        "Z (right acromion − left acromion)",
    )?;
    let x = unit(ij - c7, "thorax", "X (IJ − C7)")?;
    let x = unit(x - z * x.dot(&z), "thorax", "X (IJ − C7 normal to Z)")?;
    let y = z.cross(&x);
    Ok(frame(x, y, z, *ij))
}

/// Clavicle: origin SC; Z = AC − SC; X = Y_thorax × Z; Y = Z × X.
pub fn clavicle(
    sc: &Vector3<f64>,
    ac: &Vector3<f64>,
    thorax_y: &Vector3<f64>,
) -> Result<AnatomicalFrame, FrameError> {
    let z = unit(ac - sc, "clavicle", "Z (AC − SC)")?;
    let x = unit(thorax_y.cross(&z), "clavicle", "X (Y_thorax × Z)")?;
    let y = z.cross(&x);
    Ok(frame(x, y, z, *sc))
}

/// Upper arm: origin GH; Y = GH − EJC; X = Y × (EL − EM); Z = X × Y (ISB option 1).
pub fn upper_arm(
    gh: &Vector3<f64>,
    el: &Vector3<f64>,
    em: &Vector3<f64>,
) -> Result<AnatomicalFrame, FrameError> {
    let y = unit(gh - mid(el, em), "upper arm", "Y (GH − EJC)")?;
    let x = unit(y.cross(&(el - em)), "upper arm", "X (Y × (EL − EM))")?;
    let z = x.cross(&y);
    Ok(frame(x, y, z, *gh))
}

/// Forearm: origin EJC = mid(EL, EM); Y = EJC − WJC with WJC = mid(RS, US);
/// X = Y × (RS − US); Z = X × Y.
pub fn forearm(
    el: &Vector3<f64>,
    em: &Vector3<f64>,
    rs: &Vector3<f64>,
    us: &Vector3<f64>,
) -> Result<AnatomicalFrame, FrameError> {
    let ejc = mid(el, em);
    let y = unit(ejc - mid(rs, us), "forearm", "Y (EJC − WJC)")?;
    let x = unit(y.cross(&(rs - us)), "forearm", "X (Y × (RS − US))")?;
    let z = x.cross(&y);
    Ok(frame(x, y, z, ejc))
}

/// Hand: origin WJC; Y = WJC − mid(MH2, MH5); X = Y × (MH2 − MH5); Z = X × Y.
pub fn hand(
    rs: &Vector3<f64>,
    us: &Vector3<f64>,
    mh2: &Vector3<f64>,
    mh5: &Vector3<f64>,
) -> Result<AnatomicalFrame, FrameError> {
    let wjc = mid(rs, us);
    let y = unit(wjc - mid(mh2, mh5), "hand", "Y (WJC − mid(MH2, MH5))")?;
    let x = unit(y.cross(&(mh2 - mh5)), "hand", "X (Y × (MH2 − MH5))")?;
    let z = x.cross(&y);
    Ok(frame(x, y, z, wjc))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Landmarks of a right arm hanging in anatomical position in a lab aligned with the
    /// thorax (X anterior, Y up, Z right): every frame is the identity.
    #[test]
    fn anatomical_position_gives_identity_frames() {
        let v = Vector3::new;
        let t = thorax(
            &v(0.0, 1.4, 0.0),
            &v(0.02, 1.2, 0.0),
            &v(-0.12, 1.45, 0.0),
            &v(-0.14, 1.22, 0.0),
        )
        .unwrap();
        // Y is not exactly vertical for this thorax: check orthonormality and Z.
        assert_relative_eq!(
            t.rotation.transpose() * t.rotation,
            Matrix3::identity(),
            epsilon = 1e-12
        );
        assert_relative_eq!(
            t.rotation.column(2).into_owned(),
            Vector3::z(),
            epsilon = 1e-12
        );
        let ua = upper_arm(
            &v(0.0, 1.35, 0.18),
            &v(0.0, 1.05, 0.21),
            &v(0.0, 1.05, 0.15),
        )
        .unwrap();
        assert_relative_eq!(ua.rotation, Matrix3::identity(), epsilon = 1e-12);
        let fa = forearm(
            &v(0.0, 1.05, 0.21),
            &v(0.0, 1.05, 0.15),
            &v(0.0, 0.8, 0.21),
            &v(0.0, 0.8, 0.15),
        )
        .unwrap();
        assert_relative_eq!(fa.rotation, Matrix3::identity(), epsilon = 1e-12);
        assert_relative_eq!(fa.origin, v(0.0, 1.05, 0.18), epsilon = 1e-12);
        let h = hand(
            &v(0.0, 0.8, 0.21),
            &v(0.0, 0.8, 0.15),
            &v(0.0, 0.72, 0.20),
            &v(0.0, 0.72, 0.16),
        )
        .unwrap();
        assert_relative_eq!(h.rotation, Matrix3::identity(), epsilon = 1e-12);
        let c = clavicle(&v(0.02, 1.4, 0.02), &v(0.02, 1.4, 0.17), &Vector3::y()).unwrap();
        assert_relative_eq!(c.rotation, Matrix3::identity(), epsilon = 1e-12);
    }

    #[test]
    fn thorax_from_acromia_is_normal_to_both_lines() {
        let v = Vector3::new;
        // Upright, Z right: IJ in front of and below C7, acromia level.
        let (ij, c7) = (v(0.06, 1.40, 0.0), v(-0.06, 1.46, 0.0));
        let (r, l) = (v(-0.01, 1.45, 0.19), v(-0.01, 1.45, -0.19));
        let f = thorax_from_acromia(&ij, &c7, &r, &l).unwrap();
        assert_relative_eq!(
            f.rotation.column(2).into_owned(),
            Vector3::z(),
            epsilon = 1e-12
        );
        // The long axis is normal to C7–IJ: tilted back from the lab's vertical by its slope.
        let y = f.rotation.column(1).into_owned();
        assert_relative_eq!(y.dot(&(ij - c7)), 0.0, epsilon = 1e-12);
        assert_relative_eq!(
            y.angle(&Vector3::y()),
            (0.06f64 / 0.12).atan(),
            epsilon = 1e-12
        );
        assert_eq!(f.origin, ij);
        assert_relative_eq!(f.rotation.determinant(), 1.0, epsilon = 1e-12);
        // Acromia on the C7–IJ line's direction: no frame.
        let e = thorax_from_acromia(&ij, &c7, &ij, &c7).unwrap_err();
        assert!(e.to_string().contains("normal to Z"), "{e}");
    }

    #[test]
    fn degenerate_landmarks_are_named() {
        let p = Vector3::new(0.1, 0.2, 0.3);
        let e = upper_arm(&p, &p, &p).unwrap_err();
        assert_eq!(e.segment, "upper arm");
        assert!(e.to_string().contains("GH − EJC"), "{e}");
    }
}

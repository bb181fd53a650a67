//! Plug-in Gait upper body (Vicon): joint centres and segment frames of one frame, from the
//! markers alone and the subject measurements, with no static calibration.
//!
//! Sources: Vicon, *Plug-in Gait Reference Guide*, "Upper body kinematics" (Nexus 2.12,
//! docs.vicon.com/display/Nexus212/Upper+body+kinematics): "A shoulder offset value is
//! calculated from the Subject measurement value entered, plus half the marker diameter.
//! Elbow, wrist and hand offset values are also calculated from the sum of the respective
//! thickness with the marker diameter divided by two"; the thorax from the midpoints of
//! CLAV–C7 and STRN–T10. Where Vicon's text is silent (which side of a plane a centre lies,
//! the exact vectors of each frame) the constructions are those of pyCGM2 4.2's CGM1
//! (`pyCGM2/Model/CGM2/cgm.py`: `_thorax_motion`, `_constructArmVirtualMarkers`,
//! `_upperArm_motion`, `_foreArm_motion`, `_hand_motion`; `modelDecorator.VCMJointCentre`),
//! an independent implementation of Plug-in Gait, against whose output armdyn is tested
//! (crates/armdyn/dev/pycgm2_pig/). The chord construction is Vicon Clinical Manager's (Kadaba,
//! Ramakrishnan & Wootten 1990, J Orthop Res 8:383–392), see [`chord`].
//!
//! **Frames.** pyCGM2's segment frames are X posterior, Y to the subject's right (both sides),
//! Z proximal for the upper arm, forearm and hand, and X anterior, Y right, Z down for the
//! thorax. armdyn's ISB axes (docs/conventions.md §2) are taken from them as
//! (anterior, proximal, right) = (−X, Z, Y) for the arm and (X, −Z, Y) for the thorax: the
//! same lines, renamed ([`IsbAxes`]). Plug-in Gait's forearm takes its flexion axis from the
//! upper arm, so its frame holds no pronation: the elbow shows flexion only, and forearm
//! rotation appears at the wrist (as in Vicon's own outputs).

use crate::model::Side;
use nalgebra::Vector3;

/// The thorax markers of Plug-in Gait.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThoraxMarkers {
    /// Jugular notch (incisura jugularis).
    pub clav: Vector3<f64>,
    /// Spinous process of C7.
    pub c7: Vector3<f64>,
    /// Xiphoid process.
    pub strn: Vector3<f64>,
    /// Spinous process of T10.
    pub t10: Vector3<f64>,
}

/// One arm's markers of Plug-in Gait (UPA and FRM serve labelling only and are not used).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmMarkers {
    /// Acromioclavicular joint.
    pub sho: Vector3<f64>,
    /// Lateral epicondyle.
    pub elb: Vector3<f64>,
    /// Wrist bar, thumb side (radial styloid).
    pub wra: Vector3<f64>,
    /// Wrist bar, little-finger side (ulnar styloid).
    pub wrb: Vector3<f64>,
    /// Just proximal to the head of the second metacarpal.
    pub fin: Vector3<f64>,
}

/// One side's subject measurements, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SideMeasurements {
    /// Shoulder offset: from the glenohumeral centre up to the SHO marker.
    pub shoulder_offset_m: f64,
    /// Elbow width (between the epicondyles).
    pub elbow_width_m: f64,
    /// Wrist width (thickness at the wrist bar).
    pub wrist_width_m: f64,
    /// Hand thickness (at the metacarpal heads).
    pub hand_thickness_m: f64,
    /// Marker diameter.
    pub marker_diameter_m: f64,
}

/// A segment's ISB axes in the lab (unit, right-handed): X anterior, Y proximal, and the
/// subject's right (docs/conventions.md §2; a left segment's lateral axis is −`right`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsbAxes {
    /// Anterior (ISB X).
    pub anterior: Vector3<f64>,
    /// Proximal (ISB Y).
    pub proximal: Vector3<f64>,
    /// The subject's right (ISB Z of a right segment).
    pub right: Vector3<f64>,
}

/// The Plug-in Gait thorax of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thorax {
    /// Its origin OT: CLAV moved back by the marker radius along the anterior axis.
    pub origin: Vector3<f64>,
    /// Its axes.
    pub axes: IsbAxes,
}

/// One arm of one frame: Plug-in Gait's joint centres and segment axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arm {
    /// Shoulder joint centre SJC.
    pub sjc: Vector3<f64>,
    /// Elbow joint centre EJC.
    pub ejc: Vector3<f64>,
    /// Wrist joint centre WJC.
    pub wjc: Vector3<f64>,
    /// Hand centre HO (Plug-in Gait's hand origin, the hand's distal end here).
    pub hand_centre: Vector3<f64>,
    /// Upper arm (humerus): Y from EJC to SJC, right normal to the plane of the upper arm
    /// and the forearm.
    pub upper_arm: IsbAxes,
    /// Forearm (radius): Y from WJC to EJC, sharing the upper arm's flexion axis.
    pub forearm: IsbAxes,
    /// Hand: Y from HO to WJC, in the plane of HO, WJC and the wrist bar's midpoint.
    pub hand: IsbAxes,
    /// The angle at ELB between SJC and the wrist bar's midpoint, rad (π when the elbow is
    /// straight): as it nears π the plane of the three, which sets the elbow chord's stick
    /// and the upper arm's lateral axis, is undefined.
    pub elbow_included_rad: f64,
}

fn unit(v: Vector3<f64>) -> Option<Vector3<f64>> {
    let n = v.norm();
    (n > 1e-9 && n.is_finite()).then(|| v / n)
}

/// The chord construction (Vicon Clinical Manager; pyCGM2 `VCMJointCentre` with β = 0): the
/// joint centre J at distance |`offset`| from `marker`, seen from `marker` and `centre` (the
/// proximal joint centre) at a right angle — on the circle of diameter marker–centre — in
/// the plane of `marker`, `centre` and `stick`, on the side away from `stick` for a positive
/// `offset` and towards it for a negative one. With X = centre − marker and E the unit vector
/// in the plane, normal to X, away from `stick`:
/// J = marker + (h²/|X|²)·X + h·√(1 − h²/|X|²)·E.
/// `None` when the points are collinear or |`offset`| ≥ |X| (no such point).
///
/// ```
/// use armdyn::kinematics::plug_in_gait::chord;
/// use nalgebra::Vector3;
/// let (marker, centre, stick) = (Vector3::zeros(), Vector3::new(0.0, 0.0, 0.4), Vector3::new(0.1, 0.0, 0.0));
/// let j = chord(0.05, &marker, &centre, &stick).unwrap();
/// assert!(((j - marker).norm() - 0.05).abs() < 1e-15);
/// assert!((j - marker).dot(&(j - centre)).abs() < 1e-15); // the right angle
/// assert!(j.x < 0.0); // away from the stick
/// ```
pub fn chord(
    offset: f64,
    marker: &Vector3<f64>,
    centre: &Vector3<f64>,
    stick: &Vector3<f64>,
) -> Option<Vector3<f64>> {
    let x = centre - marker;
    let t = stick - marker;
    let e = unit(x.cross(&x.cross(&t)))?;
    let x2 = x.norm_squared();
    let m = 1.0 - offset * offset / x2;
    // NaN (non-finite points) and m ≤ 0 alike: no such point.
    if m.is_nan() || m <= 0.0 {
        return None;
    }
    Some(marker + x * (offset * offset / x2) + e * (offset * m.sqrt()))
}

/// The thorax: proximal from mid(STRN, T10) to mid(CLAV, C7); right normal to the plane of
/// those midpoints and mid(CLAV, STRN) (the four midpoints are coplanar, so this is Vicon's
/// plane of the long axis and the line from mid(C7, T10) to mid(CLAV, STRN)); anterior =
/// proximal × right; origin CLAV − (marker diameter / 2)·anterior.
pub fn thorax(m: &ThoraxMarkers, marker_diameter_m: f64) -> Option<Thorax> {
    let top = (m.clav + m.c7) * 0.5;
    let bottom = (m.strn + m.t10) * 0.5;
    let front = (m.strn + m.clav) * 0.5;
    let down = unit(bottom - top)?;
    let v = unit(front - top)?;
    let right = unit(down.cross(&v))?;
    let anterior = right.cross(&down);
    Some(Thorax {
        origin: m.clav - 0.5 * marker_diameter_m * anterior,
        axes: IsbAxes {
            anterior,
            proximal: -down,
            right,
        },
    })
}

/// Arm `side`'s joint centres and axes in one frame, from its markers, the frame's thorax
/// and the measurements; `None` where a construction is degenerate (coincident or collinear
/// points, an offset longer than its segment).
pub fn arm(side: Side, thorax: &Thorax, m: &ArmMarkers, s: &SideMeasurements) -> Option<Arm> {
    let r = 0.5 * s.marker_diameter_m;
    let sign = if side == Side::Right { 1.0 } else { -1.0 };
    // Shoulder: a virtual wand from SHO normal to (SHO − OT) and the thorax's anterior axis
    // (above SHO on the right, below on the left, hence the sign of the offset).
    let ot = thorax.origin;
    let wand = (m.sho - ot).cross(&thorax.axes.anterior) + m.sho;
    let sjc = chord(sign * (s.shoulder_offset_m + r), &m.sho, &ot, &wand)?;
    // Elbow: the stick is normal to the arm's plane (SHO's centre, ELB, the wrist bar),
    // lateral on both sides; the centre lies medial of ELB.
    let mwp = (m.wra + m.wrb) * 0.5;
    let normal = unit(sign * (mwp - m.elb).cross(&(sjc - m.elb)))?;
    let ejc = chord(
        0.5 * (s.elbow_width_m + s.marker_diameter_m),
        &m.elb,
        &sjc,
        &(m.elb + 0.05 * normal),
    )?;
    // Wrist: from the wrist bar's midpoint, normal to the bar and to the forearm's line.
    let palmar = unit((m.wrb - m.wra).cross(&(ejc - mwp)))? * sign;
    let wjc = mwp + 0.5 * (s.wrist_width_m + s.marker_diameter_m) * palmar;
    // Hand centre: the chord from FIN towards WJC, away from the wrist bar's midpoint.
    let hand_centre = chord(
        0.5 * (s.hand_thickness_m + s.marker_diameter_m),
        &m.fin,
        &wjc,
        &mwp,
    )?;
    // Upper arm: pyCGM2 Z = EJC → SJC, Y = (WJC − EJC) × Z (right), X = Y × Z (posterior).
    let z_ua = unit(sjc - ejc)?;
    let forearm_dir = unit(wjc - ejc)?;
    let y_ua = unit(forearm_dir.cross(&z_ua))?;
    let upper_arm = IsbAxes {
        anterior: -(y_ua.cross(&z_ua)),
        proximal: z_ua,
        right: y_ua,
    };
    // Forearm: Z = WJC → EJC, X = Y_upper_arm × Z (posterior), Y = Z × X.
    let z_fa = unit(ejc - wjc)?;
    let x_fa = unit(y_ua.cross(&z_fa))?;
    let forearm = IsbAxes {
        anterior: -x_fa,
        proximal: z_fa,
        right: z_fa.cross(&x_fa),
    };
    // Hand: Z = HO → WJC, Y = Z × (MWP − HO) (right), X = Y × Z (dorsal).
    let z_ha = unit(wjc - hand_centre)?;
    let y_ha = unit(z_ha.cross(&unit(mwp - hand_centre)?))?;
    let hand = IsbAxes {
        anterior: -(y_ha.cross(&z_ha)),
        proximal: z_ha,
        right: y_ha,
    };
    Some(Arm {
        sjc,
        ejc,
        wjc,
        hand_centre,
        upper_arm,
        forearm,
        hand,
        elbow_included_rad: (sjc - m.elb).angle(&(mwp - m.elb)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn v() -> impl Strategy<Value = Vector3<f64>> {
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0).prop_map(|(x, y, z)| Vector3::new(x, y, z))
    }

    proptest! {
        /// The chord's centre is |offset| from the marker, at a right angle to the proximal
        /// centre, in the plane of the three points, on the side its sign says.
        #[test]
        fn chord_properties(marker in v(), centre in v(), stick in v(), h in -0.2f64..0.2) {
            let x = centre - marker;
            let t = stick - marker;
            prop_assume!(x.norm() > 0.3 && x.cross(&t).norm() > 0.05 * x.norm() * t.norm());
            let j = chord(h, &marker, &centre, &stick).unwrap();
            let scale = x.norm();
            prop_assert!(((j - marker).norm() - h.abs()).abs() < 1e-12 * scale);
            prop_assert!((j - marker).dot(&(j - centre)).abs() < 1e-12 * scale * scale);
            let normal = x.cross(&t).normalize();
            prop_assert!((j - marker).dot(&normal).abs() < 1e-12 * scale);
            // The side: the component normal to X, against the stick's for h > 0.
            let perp = |p: Vector3<f64>| p - x * (p.dot(&x) / x.norm_squared());
            let side = perp(j - marker).dot(&perp(t));
            let on_its_side = if h > 1e-6 {
                side < 0.0
            } else if h < -1e-6 {
                side > 0.0
            } else {
                true
            };
            prop_assert!(on_its_side, "h {h}, side {side}");
        }
    }

    #[test]
    fn chord_refuses_an_offset_longer_than_the_segment_and_collinear_points() {
        let (a, b) = (Vector3::zeros(), Vector3::new(0.0, 0.0, 0.1));
        assert!(chord(0.2, &a, &b, &Vector3::new(1.0, 0.0, 0.0)).is_none());
        assert!(chord(0.01, &a, &b, &Vector3::new(0.0, 0.0, 1.0)).is_none());
    }

    /// A subject standing in the lab (X forward, Y left, Z up), arms hanging, elbows flexed
    /// 90° forward, palms facing each other (thumbs up): each centre where anatomy puts it.
    fn standing() -> (ThoraxMarkers, ArmMarkers, ArmMarkers) {
        let t = ThoraxMarkers {
            clav: Vector3::new(0.08, 0.0, 1.45),
            c7: Vector3::new(-0.06, 0.0, 1.52),
            strn: Vector3::new(0.10, 0.0, 1.25),
            t10: Vector3::new(-0.10, 0.0, 1.22),
        };
        let arm = |y: f64| ArmMarkers {
            sho: Vector3::new(0.0, y * 0.19, 1.50),
            elb: Vector3::new(0.0, y * 0.22, 1.20),
            // The bar across the wrist's back (dorsal = lateral with thumbs up), forearm forward.
            wra: Vector3::new(0.26, y * 0.21, 1.225),
            wrb: Vector3::new(0.26, y * 0.21, 1.175),
            fin: Vector3::new(0.34, y * 0.205, 1.20),
        };
        (t, arm(-1.0), arm(1.0))
    }

    #[test]
    fn a_standing_subject_has_its_centres_where_anatomy_puts_them() {
        let (t, r, l) = standing();
        let th = thorax(&t, 0.014).unwrap();
        assert!((th.axes.proximal.z - 1.0).abs() < 0.1 && th.axes.anterior.x > 0.95);
        assert!(th.axes.right.y < -0.99, "right is −Y in this lab");
        assert!((th.origin - (t.clav - Vector3::new(0.007, 0.0, 0.0))).norm() < 2e-3);
        let s = SideMeasurements {
            shoulder_offset_m: 0.05,
            elbow_width_m: 0.075,
            wrist_width_m: 0.055,
            hand_thickness_m: 0.03,
            marker_diameter_m: 0.014,
        };
        for (side, m) in [(Side::Right, r), (Side::Left, l)] {
            let a = arm(side, &th, &m, &s).unwrap();
            let lateral = if side == Side::Right { -1.0 } else { 1.0 };
            // SJC below SHO by about the offset plus the marker radius.
            assert!((m.sho - a.sjc).z > 0.045, "{side}: {:?}", a.sjc);
            assert!(((a.sjc - m.sho).norm() - 0.057).abs() < 1e-12);
            // EJC medial of ELB by half the elbow width plus the marker radius.
            assert!(((a.ejc - m.elb).norm() - 0.0445).abs() < 1e-12);
            assert!((m.elb - a.ejc).y * lateral > 0.04, "{side}: EJC medial");
            // WJC on the palmar (here medial) side of the bar's midpoint.
            let mwp = (m.wra + m.wrb) * 0.5;
            assert!(((a.wjc - mwp).norm() - 0.0345).abs() < 1e-12);
            assert!(
                (mwp - a.wjc).y * lateral > 0.034,
                "{side}: WJC medial of the bar"
            );
            // ISB axes: the upper arm's proximal is up, its lateral axis lateral, anterior
            // forward; the forearm's proximal points back.
            let lat = |ax: &IsbAxes| ax.right * if side == Side::Right { 1.0 } else { -1.0 };
            assert!(a.upper_arm.proximal.z > 0.99 && a.upper_arm.anterior.x > 0.99);
            assert!(lat(&a.upper_arm).y * lateral > 0.99);
            assert!(a.forearm.proximal.x < -0.99 && a.forearm.anterior.z > 0.99);
            assert!((a.elbow_included_rad.to_degrees() - 90.0).abs() < 3.0);
            for ax in [a.upper_arm, a.forearm, a.hand] {
                let r = nalgebra::Matrix3::from_columns(&[ax.anterior, ax.proximal, ax.right]);
                assert!((r.transpose() * r - nalgebra::Matrix3::identity()).amax() < 1e-12);
                assert!((r.determinant() - 1.0).abs() < 1e-12);
            }
        }
    }
}

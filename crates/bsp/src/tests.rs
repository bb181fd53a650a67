//! Unit tests: closed forms, published values, shared-table cross-checks, validation.

use super::*;
use approx::assert_relative_eq;
use proptest::prelude::*;
use std::path::PathBuf;

fn male(mass_kg: f64, height_m: f64) -> Anthropometry {
    Anthropometry {
        mass_kg,
        height_m,
        sex: Sex::Male,
    }
}

fn reference_lengths(sex: Sex) -> SegmentLengths {
    let r = tables::de_leva(sex);
    SegmentLengths {
        upper_arm_m: r.upper_arm.length_m,
        forearm_m: r.forearm.length_m,
        hand_m: r.hand.length_m,
        thorax_m: r.upper_trunk.length_m,
    }
}

// ---------------------------------------------------------------- de Leva

#[test]
fn de_leva_male_reference_subject_reproduces_table4() {
    // de Leva (1996) Table 4, male, at the mean subject (73.0 kg, own segment lengths).
    let bsp = body_segment_parameters(
        Table::DeLeva,
        &male(73.0, 1.741),
        &reference_lengths(Sex::Male),
    )
    .unwrap();
    let ua = &bsp.upper_arm;
    assert_relative_eq!(ua.mass_kg, 0.0271 * 73.0, max_relative = 1e-14);
    assert_relative_eq!(ua.mass_kg, 1.9783, max_relative = 1e-12);
    assert_relative_eq!(ua.com_m.y, -0.5772 * 0.2817, max_relative = 1e-14);
    assert_eq!((ua.com_m.x, ua.com_m.z), (0.0, 0.0));
    assert_relative_eq!(ua.length_m, 0.2817);
    // I = m (r L)^2: sagittal about X, longitudinal about Y, transverse about Z.
    assert_relative_eq!(
        ua.inertia_kgm2[(0, 0)],
        1.9783 * (0.285 * 0.2817f64).powi(2),
        max_relative = 1e-12
    );
    assert_relative_eq!(
        ua.inertia_kgm2[(1, 1)],
        1.9783 * (0.158 * 0.2817f64).powi(2),
        max_relative = 1e-12
    );
    assert_relative_eq!(
        ua.inertia_kgm2[(2, 2)],
        1.9783 * (0.269 * 0.2817f64).powi(2),
        max_relative = 1e-12
    );
    assert_eq!(ua.inertia_kgm2[(0, 1)], 0.0);

    let h = &bsp.hand;
    assert_relative_eq!(h.mass_kg, 0.0061 * 73.0, max_relative = 1e-14);
    assert_relative_eq!(h.com_m.y, -0.79 * 0.0862, max_relative = 1e-14);
    assert_relative_eq!(
        h.inertia_kgm2[(0, 0)],
        0.4453 * (0.628 * 0.0862f64).powi(2),
        max_relative = 1e-12
    );

    let f = &bsp.forearm;
    assert_relative_eq!(f.mass_kg, 1.1826, max_relative = 1e-12);
    assert_relative_eq!(f.com_m.y, -0.4574 * 0.2689, max_relative = 1e-14);
    assert_relative_eq!(
        f.inertia_kgm2[(2, 2)],
        1.1826 * (0.265 * 0.2689f64).powi(2),
        max_relative = 1e-12
    );

    let t = &bsp.thorax;
    assert_relative_eq!(t.mass_kg, 0.1596 * 73.0, max_relative = 1e-14);
    assert_relative_eq!(t.com_m.y, -0.2999 * 0.1707, max_relative = 1e-14);
    assert!(bsp.warnings.is_empty(), "{:?}", bsp.warnings);
}

#[test]
fn de_leva_female_reference_subject_reproduces_table4() {
    let who = Anthropometry {
        mass_kg: 61.9,
        height_m: 1.735,
        sex: Sex::Female,
    };
    let bsp =
        body_segment_parameters(Table::DeLeva, &who, &reference_lengths(Sex::Female)).unwrap();
    assert_relative_eq!(bsp.upper_arm.mass_kg, 0.0255 * 61.9, max_relative = 1e-14);
    assert_relative_eq!(bsp.forearm.com_m.y, -0.4559 * 0.2643, max_relative = 1e-14);
    let m = 0.0056 * 61.9;
    assert_relative_eq!(
        bsp.hand.inertia_kgm2[(1, 1)],
        m * (0.335 * 0.078f64).powi(2),
        max_relative = 1e-12
    );
    assert_relative_eq!(
        bsp.hand.inertia_kgm2[(2, 2)],
        m * (0.454 * 0.078f64).powi(2),
        max_relative = 1e-12
    );
}

#[test]
fn default_boy_de_leva_is_sane() {
    // armdyn simulate's default subject: a 30 kg, 1.35 m boy.
    let boy = male(30.0, 1.35);
    let lengths = SegmentLengths::from_stature(1.35, Sex::Male).unwrap();
    assert_relative_eq!(
        lengths.upper_arm_m,
        0.2817 * 1.35 / 1.741,
        max_relative = 1e-14
    );
    let bsp = body_segment_parameters(Table::DeLeva, &boy, &lengths).unwrap();
    assert_relative_eq!(bsp.upper_arm.mass_kg, 0.813, epsilon = 1e-9);
    assert!((0.75..0.85).contains(&bsp.upper_arm.mass_kg));
    assert!((-0.14..-0.11).contains(&bsp.upper_arm.com_m.y));
    assert_relative_eq!(bsp.forearm.mass_kg, 0.486, epsilon = 1e-9);
    assert_relative_eq!(bsp.hand.mass_kg, 0.183, epsilon = 1e-9);
    // Upper arm about the flexion axis: ~ 0.81 kg × (0.269 × 0.218 m)² ≈ 2.8e-3 kg·m².
    assert!((2.0e-3..3.5e-3).contains(&bsp.upper_arm.inertia_kgm2[(2, 2)]));
    assert!(
        bsp.warnings.iter().any(|w| w.contains(
            "the subject (30 kg, 1.35 m) is shorter than 1.50 m and lighter than 40 kg, unlike the adults"
        )),
        "{:?}",
        bsp.warnings
    );
}

/// The de Leva note names what is below the adults' sample: a short, heavy subject is
/// short (it had been called "smaller than the adults" at any mass); an adult-sized one gets
/// no note.
#[test]
fn the_adult_size_note_names_what_is_below_the_adults() {
    let note = |mass: f64, height: f64| -> Vec<String> {
        let lengths = SegmentLengths::from_stature(height, Sex::Male).unwrap();
        body_segment_parameters(Table::DeLeva, &male(mass, height), &lengths)
            .unwrap()
            .warnings
            .into_iter()
            .filter(|w| w.contains("unlike the adults"))
            .collect()
    };
    let heavy = note(200.0, 1.45);
    assert_eq!(heavy.len(), 1, "{heavy:?}");
    assert!(
        heavy[0].contains("(200 kg, 1.45 m) is shorter than 1.50 m, unlike")
            && !heavy[0].contains("lighter")
            && !heavy[0].contains("smaller"),
        "{heavy:?}"
    );
    let light = note(35.0, 1.70);
    assert!(
        light[0].contains("is lighter than 40 kg, unlike"),
        "{light:?}"
    );
    assert!(note(70.0, 1.75).is_empty());
}

/// Body masses and statures outside the subject file's ranges (1–650 kg, 0.4–2.6 m) are
/// refused by the table itself, naming the value and the range; the limits are accepted.
#[test]
fn absurd_body_measures_are_refused() {
    let bsp = |mass: f64, height: f64| {
        let lengths = SegmentLengths {
            upper_arm_m: 0.3,
            forearm_m: 0.27,
            hand_m: 0.09,
            thorax_m: 0.17,
        };
        body_segment_parameters(Table::DeLeva, &male(mass, height), &lengths)
    };
    let e = bsp(1e308, 1.75).unwrap_err().to_string();
    assert_eq!(
        e,
        "mass_kg = 1e308 kg is not a human body mass (1–650 kg; grams or pounds given?)"
    );
    let e = bsp(70.0, 135.0).unwrap_err().to_string();
    assert_eq!(
        e,
        "height_m = 135 m is not a human stature (0.4–2.6 m; centimetres given?)"
    );
    assert!(bsp(0.5, 1.75).unwrap_err().to_string().contains("0.5 kg"));
    assert!(bsp(70.0, 0.3).unwrap_err().to_string().contains("newborn"));
    let e = SegmentLengths::from_stature(135.0, Sex::Female).unwrap_err();
    assert!(matches!(e, BspError::Implausible { .. }), "{e}");
    // The limits themselves (the arm-mass check passes with these lengths).
    assert!(SegmentLengths::from_stature(MAX_STATURE_M, Sex::Male).is_ok());
    assert!(SegmentLengths::from_stature(MIN_STATURE_M, Sex::Male).is_ok());
    assert!(bsp(MAX_BODY_MASS_KG, 1.75).is_ok());
    assert!(bsp(MIN_BODY_MASS_KG, 0.5).is_ok());
}

#[test]
fn from_stature_at_reference_gives_reference_lengths() {
    for sex in [Sex::Male, Sex::Female] {
        let r = tables::de_leva(sex);
        let l = SegmentLengths::from_stature(r.stature_m, sex).unwrap();
        let e = reference_lengths(sex);
        for seg in Segment::ALL {
            assert_relative_eq!(l.get(seg), e.get(seg), max_relative = 1e-14);
        }
    }
    assert!(SegmentLengths::from_stature(f64::NAN, Sex::Male).is_err());
    assert!(SegmentLengths::from_stature(-1.0, Sex::Female).is_err());
}

// ------------------------------------------------------ Zatsiorsky–Seluyanov

#[test]
fn zs_refuses_child_with_negative_inertia() {
    // The known trap: upper arm, antero-posterior axis, −250.7 + 1.56·20 + 1.512·115 = −45.62.
    let who = male(20.0, 1.15);
    let l = SegmentLengths::from_stature(1.15, Sex::Male).unwrap();
    let err = body_segment_parameters(Table::ZatsiorskySeluyanov, &who, &l).unwrap_err();
    match &err {
        BspError::OutsideSample {
            segment,
            quantity,
            value,
            unit,
            ..
        } => {
            assert_eq!(*segment, Segment::UpperArm);
            assert!(quantity.contains("antero-posterior"), "{quantity}");
            assert_relative_eq!(*value, -45.62, epsilon = 1e-9);
            assert_eq!(*unit, "kg·cm²");
        }
        other => panic!("unexpected error {other:?}"),
    }
    let msg = err.to_string();
    for needle in [
        "upper_arm",
        "antero-posterior",
        "-45.6",
        "outside the adult sample",
    ] {
        assert!(msg.contains(needle), "{msg}");
    }
    // The default 30 kg / 1.35 m boy is refused too (medio-lateral axis: −232 + 1.525·30 + 1.343·135 = −4.945 kg·cm²) …
    let boy = male(30.0, 1.35);
    let l = SegmentLengths::from_stature(1.35, Sex::Male).unwrap();
    let err = body_segment_parameters(Table::ZatsiorskySeluyanov, &boy, &l).unwrap_err();
    assert!(
        matches!(err, BspError::OutsideSample { segment: Segment::UpperArm, value, .. } if (value + 4.945).abs() < 1e-9)
    );
    // … while the scaled adult values are fine for him.
    assert!(body_segment_parameters(Table::ZatsiorskySeluyanovScaled, &boy, &l).is_ok());
}

#[test]
fn zs_worked_example_at_mean_subject() {
    // Hand-computed from the published coefficients at 73 kg, 174.1 cm.
    let who = male(73.0, 1.741);
    let bsp = body_segment_parameters(
        Table::ZatsiorskySeluyanov,
        &who,
        &reference_lengths(Sex::Male),
    )
    .unwrap();
    // upper arm mass 0.250 + 0.03012·73 − 0.0027·174.1 = 1.97869 kg
    assert_relative_eq!(bsp.upper_arm.mass_kg, 1.97869, max_relative = 1e-12);
    // I_ap = −250.7 + 1.56·73 + 1.512·174.1 = 126.4192 kg·cm²
    assert_relative_eq!(
        bsp.upper_arm.inertia_kgm2[(0, 0)],
        126.4192e-4,
        max_relative = 1e-12
    );
    // I_ml = −232 + 1.525·73 + 1.343·174.1 = 113.1413 kg·cm²
    assert_relative_eq!(
        bsp.upper_arm.inertia_kgm2[(2, 2)],
        113.1413e-4,
        max_relative = 1e-12
    );
    // I_long = −16.9 + 0.662·73 + 0.0435·174.1 = 38.99935 kg·cm²
    assert_relative_eq!(
        bsp.upper_arm.inertia_kgm2[(1, 1)],
        38.99935e-4,
        max_relative = 1e-12
    );
    // forearm mass 0.3185 + 0.01445·73 − 0.00114·174.1 = 1.174876 kg
    assert_relative_eq!(bsp.forearm.mass_kg, 1.174876, max_relative = 1e-12);
    // hand mass −0.1165 + 0.0036·73 + 0.00175·174.1 = 0.450975 kg
    assert_relative_eq!(bsp.hand.mass_kg, 0.450975, max_relative = 1e-12);
    // COM from de Leva's joint-centre fraction.
    assert_relative_eq!(
        bsp.upper_arm.com_m.y,
        -0.5772 * 0.2817,
        max_relative = 1e-14
    );
    assert!(bsp.warnings.is_empty(), "{:?}", bsp.warnings);
}

#[test]
fn zs_regressions_reproduce_de_leva_at_mean_subject_and_fix_the_axis_mapping() {
    // de Leva's Table 4 was derived from Zatsiorsky's mean male (73 kg, 1.741 m): the 1983
    // regressions at that subject must agree with it, and only with "sagittal" = X (AP axis),
    // "transverse" = Z (ML axis).
    let who = male(73.0, 1.741);
    let zs = body_segment_parameters(
        Table::ZatsiorskySeluyanov,
        &who,
        &reference_lengths(Sex::Male),
    )
    .unwrap();
    let dl = body_segment_parameters(Table::DeLeva, &who, &reference_lengths(Sex::Male)).unwrap();
    for seg in Segment::ALL {
        let (a, b) = (zs.get(seg), dl.get(seg));
        let rel = |x: f64, y: f64| (x - y).abs() / y;
        assert!(
            rel(a.mass_kg, b.mass_kg) < 0.015,
            "{seg} mass {} vs {}",
            a.mass_kg,
            b.mass_kg
        );
        for k in 0..3 {
            let (x, y) = (a.inertia_kgm2[(k, k)], b.inertia_kgm2[(k, k)]);
            assert!(rel(x, y) < 0.025, "{seg} I[{k}] {x} vs {y}");
        }
        // The swapped mapping (sagittal ↔ transverse) is clearly worse.
        let swapped = rel(a.inertia_kgm2[(0, 0)], b.inertia_kgm2[(2, 2)]);
        assert!(swapped > 0.05, "{seg}: swapped mapping only {swapped} off");
    }
}

#[test]
fn zs_warns_for_female_and_out_of_range() {
    let who = Anthropometry {
        mass_kg: 61.9,
        height_m: 1.735,
        sex: Sex::Female,
    };
    let bsp = body_segment_parameters(
        Table::ZatsiorskySeluyanov,
        &who,
        &reference_lengths(Sex::Female),
    )
    .unwrap();
    assert!(bsp.warnings.iter().any(|w| w.contains("100 men")));
    let big = male(110.0, 1.95);
    let l = SegmentLengths::from_stature(1.95, Sex::Male).unwrap();
    let bsp = body_segment_parameters(Table::ZatsiorskySeluyanov, &big, &l).unwrap();
    assert!(bsp.warnings.iter().any(|w| w.contains("extrapolated")));
}

#[test]
fn zs_scaled_at_reference_subject_equals_regression() {
    let who = male(73.0, 1.741);
    let l = reference_lengths(Sex::Male);
    let a = body_segment_parameters(Table::ZatsiorskySeluyanovScaled, &who, &l).unwrap();
    let b = body_segment_parameters(Table::ZatsiorskySeluyanov, &who, &l).unwrap();
    for seg in Segment::ALL {
        assert_relative_eq!(a.get(seg).mass_kg, b.get(seg).mass_kg, max_relative = 1e-12);
        assert_relative_eq!(
            a.get(seg).inertia_kgm2,
            b.get(seg).inertia_kgm2,
            max_relative = 1e-12
        );
        assert_relative_eq!(a.get(seg).com_m, b.get(seg).com_m, max_relative = 1e-12);
    }
    // Female: de Leva's female values are the reference, so it equals de-leva.
    let who = Anthropometry {
        mass_kg: 50.0,
        height_m: 1.60,
        sex: Sex::Female,
    };
    let l = SegmentLengths::from_stature(1.60, Sex::Female).unwrap();
    let a = body_segment_parameters(Table::ZatsiorskySeluyanovScaled, &who, &l).unwrap();
    let b = body_segment_parameters(Table::DeLeva, &who, &l).unwrap();
    for seg in Segment::ALL {
        assert_relative_eq!(
            a.get(seg).inertia_kgm2,
            b.get(seg).inertia_kgm2,
            max_relative = 1e-12
        );
    }
}

proptest! {
    #[test]
    fn zs_scaled_obeys_scaling_laws(
        mass in 15.0f64..150.0,
        height in 0.9f64..2.1,
        k_mass in 0.3f64..3.0,
        k_len in 0.5f64..2.0,
        female in any::<bool>(),
    ) {
        let sex = if female { Sex::Female } else { Sex::Male };
        let who = Anthropometry { mass_kg: mass, height_m: height, sex };
        let l = SegmentLengths::from_stature(height, sex).unwrap();
        let a = body_segment_parameters(Table::ZatsiorskySeluyanovScaled, &who, &l).unwrap();
        let who2 = Anthropometry { mass_kg: mass * k_mass, ..who };
        let l2 = SegmentLengths {
            upper_arm_m: l.upper_arm_m * k_len,
            forearm_m: l.forearm_m * k_len,
            hand_m: l.hand_m * k_len,
            thorax_m: l.thorax_m * k_len,
        };
        let b = body_segment_parameters(Table::ZatsiorskySeluyanovScaled, &who2, &l2).unwrap();
        for seg in Segment::ALL {
            let (p, q) = (a.get(seg), b.get(seg));
            // m ∝ M
            prop_assert!((q.mass_kg - p.mass_kg * k_mass).abs() <= 1e-12 * q.mass_kg);
            // COM ∝ L
            prop_assert!((q.com_m - p.com_m * k_len).norm() <= 1e-12 * q.com_m.norm());
            // I ∝ m L²
            let expect = p.inertia_kgm2 * (k_mass * k_len * k_len);
            prop_assert!((q.inertia_kgm2 - expect).amax() <= 1e-12 * q.inertia_kgm2.amax());
        }
    }
}

// ------------------------------------------------------------- Dumas 2007

#[test]
fn dumas_hand_computed_values_and_product_signs() {
    // Hand-computed from the CSV rows (male): 80 kg, upper arm 0.30 m, forearm 0.25 m, hand 0.08 m.
    let who = male(80.0, 1.77);
    let l = SegmentLengths {
        upper_arm_m: 0.30,
        forearm_m: 0.25,
        hand_m: 0.08,
        thorax_m: 0.17,
    };
    let bsp = body_segment_parameters(Table::Dumas2007, &who, &l).unwrap();
    let ua = &bsp.upper_arm;
    assert_relative_eq!(ua.mass_kg, 1.92, max_relative = 1e-14); // 0.024 × 80
    assert_relative_eq!(
        ua.com_m,
        Vector3::new(0.0051, -0.1356, -0.0078),
        max_relative = 1e-12
    );
    assert_relative_eq!(ua.inertia_kgm2[(0, 0)], 0.01660608, max_relative = 1e-12); // 1.92 (0.31·0.3)²
    assert_relative_eq!(ua.inertia_kgm2[(0, 1)], 0.00062208, max_relative = 1e-12); // +1.92 (0.06·0.3)²
    let fa = &bsp.forearm;
    assert_relative_eq!(fa.mass_kg, 1.36, max_relative = 1e-14);
    // r_yz = 0.08j: negative entry −1.36 (0.08·0.25)² = −5.44e-4
    assert_relative_eq!(fa.inertia_kgm2[(1, 2)], -0.000544, max_relative = 1e-12);
    assert_relative_eq!(fa.inertia_kgm2[(2, 1)], -0.000544, max_relative = 1e-12);
    assert!(fa.inertia_kgm2[(0, 1)] > 0.0 && fa.inertia_kgm2[(0, 2)] > 0.0);
    let h = &bsp.hand;
    assert_relative_eq!(h.com_m.x, 0.082 * 0.08, max_relative = 1e-12);
    assert!(h.inertia_kgm2[(1, 2)] < 0.0); // 0.20j
    assert!(bsp.warnings.iter().any(|w| w.contains("thorax")));
    // Positive-definite with products: all principal moments > 0, triangle inequality holds.
    for sex in [Sex::Male, Sex::Female] {
        let who = Anthropometry {
            mass_kg: 70.0,
            height_m: 1.70,
            sex,
        };
        let l = SegmentLengths::from_stature(1.70, sex).unwrap();
        let bsp = body_segment_parameters(Table::Dumas2007, &who, &l).unwrap();
        for seg in Segment::ALL {
            let p = bsp.get(seg).principal_moments();
            assert!(p[0] > 0.0, "{sex} {seg} {p:?}");
            assert!(p[0] + p[1] >= p[2], "{sex} {seg} {p:?}");
            assert_eq!(
                bsp.get(seg).inertia_kgm2,
                bsp.get(seg).inertia_kgm2.transpose()
            );
        }
    }
    // Female arm: xz is 0.05j (negative), yz 0.14 (positive).
    let who = Anthropometry {
        mass_kg: 60.0,
        height_m: 1.65,
        sex: Sex::Female,
    };
    let l = SegmentLengths::from_stature(1.65, Sex::Female).unwrap();
    let bsp = body_segment_parameters(Table::Dumas2007, &who, &l).unwrap();
    let i = bsp.upper_arm.inertia_kgm2;
    let ml2 = bsp.upper_arm.mass_kg * l.upper_arm_m.powi(2);
    assert_relative_eq!(i[(0, 2)], -ml2 * 0.05 * 0.05, max_relative = 1e-12);
    assert_relative_eq!(i[(1, 2)], ml2 * 0.14 * 0.14, max_relative = 1e-12);
}

#[test]
fn dumas_female_thorax_products_dropped_with_warning() {
    // The printed female thorax tensor is not a rigid-body inertia under either sign reading.
    let row = &tables::DUMAS_FEMALE.thorax_ij;
    for sign in [1.0, -1.0] {
        let mut p = dumas_segment(row, 60.0, 0.125);
        for (a, b) in [(0, 1), (0, 2), (1, 2)] {
            p.inertia_kgm2[(a, b)] *= sign;
            p.inertia_kgm2[(b, a)] *= sign;
        }
        assert!(matches!(
            p.validate(Segment::Thorax),
            Err(BspError::TriangleInequality { .. })
        ));
    }
    // The female hand is valid only with the printed values as tensor entries (our reading).
    let hand = dumas_segment(&tables::DUMAS_FEMALE.hand, 60.0, 0.07);
    assert!(hand.validate(Segment::Hand).is_ok());
    let mut flipped = hand;
    for (a, b) in [(0, 1), (0, 2), (1, 2)] {
        flipped.inertia_kgm2[(a, b)] *= -1.0;
        flipped.inertia_kgm2[(b, a)] *= -1.0;
    }
    assert!(matches!(
        flipped.validate(Segment::Hand),
        Err(BspError::TriangleInequality { .. })
    ));

    let who = Anthropometry {
        mass_kg: 60.0,
        height_m: 1.65,
        sex: Sex::Female,
    };
    let l = SegmentLengths::from_stature(1.65, Sex::Female).unwrap();
    let bsp = body_segment_parameters(Table::Dumas2007, &who, &l).unwrap();
    let t = &bsp.thorax;
    assert_eq!(t.inertia_kgm2[(0, 1)], 0.0);
    let len = t.length_m;
    assert_relative_eq!(
        t.inertia_kgm2[(0, 0)],
        0.304 * 60.0 * (0.98 * len).powi(2),
        max_relative = 1e-12
    );
    assert!(
        bsp.warnings
            .iter()
            .any(|w| w.contains("thorax (female)") && w.contains("dropped"))
    );
    // Male thorax keeps its products.
    let who = Anthropometry {
        sex: Sex::Male,
        ..who
    };
    let bsp = body_segment_parameters(Table::Dumas2007, &who, &l).unwrap();
    assert!(bsp.thorax.inertia_kgm2[(0, 1)] > 0.0);
    assert!(!bsp.warnings.iter().any(|w| w.contains("dropped")));
}

// ------------------------------------------------- shared-table cross-checks

fn shared_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("ARMDYN_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared")));
    if dir.join("data").is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "shared data not found at {}: cross-check skipped",
            dir.display()
        );
        None
    }
}

fn read_rows(path: &std::path::Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .map(|l| l.split('\t').map(|c| c.trim().to_string()).collect())
        .collect()
}

fn num(s: &str) -> f64 {
    s.trim()
        .parse()
        .unwrap_or_else(|_| panic!("not a number: {s:?}"))
}

#[test]
fn embedded_numbers_match_shared_de_leva() {
    let Some(dir) = shared_dir() else { return };
    let dir = dir.join("data/bmclab-bsp-tables");
    let names = [
        ("Upper arm", "UpperArm", Segment::UpperArm),
        ("Forearm", "Forearm", Segment::Forearm),
        ("Hand", "Hand", Segment::Hand),
        ("Upper trunk", "UpperTrunk", Segment::Thorax),
    ];
    let row_of = |s: &tables::DeLevaSubject, seg: Segment| match seg {
        Segment::UpperArm => s.upper_arm,
        Segment::Forearm => s.forearm,
        Segment::Hand => s.hand,
        Segment::Thorax => s.upper_trunk,
    };
    let combined = read_rows(&dir.join("BSP_ZdeLeva.txt"));
    let mut checked = 0;
    for (sex, file, col) in [
        (Sex::Male, "BSPmale_ZdeLeva.txt", 1usize),
        (Sex::Female, "BSPfemale_ZdeLeva.txt", 0usize),
    ] {
        let rows = read_rows(&dir.join(file));
        for (name, combined_name, seg) in names {
            let ours = row_of(tables::de_leva(sex), seg);
            let r = rows.iter().find(|r| r[0] == name).expect(name);
            let got = [num(&r[2]), num(&r[3]), num(&r[4]), num(&r[5]), num(&r[6])];
            let want = [ours.mass, ours.com, ours.r_sag, ours.r_trans, ours.r_long];
            for (g, w) in got.iter().zip(want) {
                assert!((g - w).abs() < 1e-12, "{file} {name}: {got:?} vs {want:?}");
            }
            // The combined file, in percent: Mass, CM Long, Rg Sag, Rg Trans, Rg Long × (F, M).
            let c = combined
                .iter()
                .find(|r| r[0] == combined_name)
                .expect(combined_name);
            for (k, w) in want.iter().enumerate() {
                let g = num(&c[3 + 2 * k + col]) / 100.0;
                assert!(
                    (g - w).abs() < 1e-12,
                    "BSP_ZdeLeva {combined_name} col {k}: {g} vs {w}"
                );
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 8);
}

/// Parses a Dumas CSV product: `0.06` → (0.06, +1), `0.05j` → (0.05, −1).
fn product(s: &str) -> (f64, f64) {
    match s.strip_suffix('j') {
        Some(r) => (num(r), -1.0),
        None => (num(s), 1.0),
    }
}

#[test]
fn embedded_numbers_match_shared_dumas() {
    let Some(dir) = shared_dir() else { return };
    let path = dir.join("data/kineticstoolkit/anthropometrics_dumas_2007.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let text = text.trim_start_matches('\u{feff}');
    let mut checked = 0;
    for line in text.lines().skip(1) {
        let c: Vec<&str> = line.split(',').map(str::trim).collect();
        let sex = match c[4] {
            "M" => Sex::Male,
            "F" => Sex::Female,
            other => panic!("sex {other}"),
        };
        let d = tables::dumas(sex);
        let ours = match c[0] {
            "Arm" => &d.arm,
            "Forearm" => &d.forearm,
            "Hand" => &d.hand,
            "AltThorax" => &d.thorax_ij,
            _ => continue,
        };
        let eq = |a: f64, b: f64| assert!((a - b).abs() < 1e-12, "{line}: {a} vs {b}");
        eq(num(c[5]), ours.length_m);
        eq(num(c[6]), ours.mass);
        for k in 0..3 {
            eq(num(c[7 + k]), ours.com[k]);
            eq(num(c[10 + k]), ours.r[k]);
            let (r, sign) = product(c[13 + k]);
            eq(r, ours.r_prod[k].0);
            eq(sign, ours.r_prod[k].1);
        }
        checked += 1;
    }
    assert_eq!(checked, 8);
}

// ------------------------------------------------------------- validation

fn ok_params() -> SegmentParameters {
    SegmentParameters {
        mass_kg: 1.0,
        com_m: Vector3::new(0.0, -0.1, 0.0),
        inertia_kgm2: Matrix3::from_diagonal(&Vector3::new(5e-3, 1e-3, 5e-3)),
        length_m: 0.3,
    }
}

#[test]
fn validation_errors_name_segment_and_quantity() {
    assert!(ok_params().validate(Segment::Forearm).is_ok());

    let mut p = ok_params();
    p.mass_kg = -0.5;
    let e = p.validate(Segment::Hand).unwrap_err();
    assert!(matches!(e, BspError::NonPositiveMass { .. }));
    let msg = e.to_string();
    assert!(msg.contains("hand") && msg.contains("mass_kg"), "{msg}");

    let mut p = ok_params();
    p.com_m.y = f64::NAN;
    let msg = p.validate(Segment::UpperArm).unwrap_err().to_string();
    assert!(msg.contains("upper_arm") && msg.contains("com_m"), "{msg}");

    let mut p = ok_params();
    p.inertia_kgm2[(1, 1)] = f64::INFINITY;
    let msg = p.validate(Segment::Thorax).unwrap_err().to_string();
    assert!(
        msg.contains("thorax") && msg.contains("inertia_kgm2"),
        "{msg}"
    );

    let mut p = ok_params();
    p.mass_kg = f64::NAN;
    assert!(matches!(
        p.validate(Segment::Hand),
        Err(BspError::NonFinite {
            quantity: "mass_kg",
            ..
        })
    ));

    // Not positive-definite.
    let mut p = ok_params();
    p.inertia_kgm2 = Matrix3::from_diagonal(&Vector3::new(5e-3, -1e-3, 5e-3));
    let e = p.validate(Segment::Forearm).unwrap_err();
    assert!(matches!(e, BspError::NotPositiveDefinite { .. }), "{e:?}");
    assert!(e.to_string().contains("forearm") && e.to_string().contains("positive-definite"));
    // Indefinite through a large product of inertia.
    let mut p = ok_params();
    p.inertia_kgm2[(0, 1)] = 4e-3;
    p.inertia_kgm2[(1, 0)] = 4e-3;
    assert!(matches!(
        p.validate(Segment::Forearm),
        Err(BspError::NotPositiveDefinite { .. })
    ));

    // Positive-definite but no rigid body: 1 + 1 < 3.
    let mut p = ok_params();
    p.inertia_kgm2 = Matrix3::from_diagonal(&Vector3::new(1e-3, 1e-3, 3e-3));
    let e = p.validate(Segment::UpperArm).unwrap_err();
    assert!(matches!(e, BspError::TriangleInequality { .. }), "{e:?}");
    assert!(e.to_string().contains("upper_arm") && e.to_string().contains("triangle"));
    // A thin rod (I1 + I2 = I3 exactly, I_long → 0 is excluded by PD) at the limit passes.
    let mut p = ok_params();
    p.inertia_kgm2 = Matrix3::from_diagonal(&Vector3::new(2e-3, 1e-3, 3e-3));
    assert!(p.validate(Segment::UpperArm).is_ok());

    // Not symmetric.
    let mut p = ok_params();
    p.inertia_kgm2[(0, 2)] = 1e-4;
    let e = p.validate(Segment::Hand).unwrap_err();
    assert!(matches!(e, BspError::NotSymmetric { .. }), "{e:?}");
}

#[test]
fn explicit_values_validate() {
    // docs/conventions.md §9 example hand.
    let hand = SegmentParameters::explicit(
        0.18,
        Vector3::new(0.0, -0.04, 0.0),
        Matrix3::from_diagonal(&Vector3::new(2.1e-4, 1.0e-4, 1.7e-4)),
    )
    .unwrap();
    assert_eq!(hand.length_m, 0.0);
    let e = SegmentParameters::explicit(-1.0, Vector3::zeros(), Matrix3::identity()).unwrap_err();
    assert!(e.to_string().contains("explicit segment"));
    let e = SegmentParameters::explicit_for(Segment::Hand, 0.2, Vector3::zeros(), Matrix3::zeros())
        .unwrap_err();
    assert!(e.to_string().starts_with("hand:"), "{e}");

    let boy = male(30.0, 1.35);
    let l = SegmentLengths::from_stature(1.35, Sex::Male).unwrap();
    let mut bsp = body_segment_parameters(Table::DeLeva, &boy, &l).unwrap();
    bsp.replace(Segment::Hand, hand, &boy).unwrap();
    assert_eq!(bsp.hand, hand);
    assert!(bsp.warnings.iter().any(|w| w.contains("explicit")));
    // A 5 kg hand on a 30 kg boy: the arm would be 21 % of body mass.
    let heavy = SegmentParameters {
        mass_kg: 5.0,
        ..hand
    };
    let e = bsp.replace(Segment::Hand, heavy, &boy).unwrap_err();
    assert!(matches!(e, BspError::ImplausibleArmMass { .. }), "{e:?}");
    assert_eq!(bsp.hand, hand, "unchanged on error");
}

#[test]
fn inputs_are_checked() {
    let l = SegmentLengths::from_stature(1.7, Sex::Male).unwrap();
    for (m, h) in [
        (f64::NAN, 1.7),
        (0.0, 1.7),
        (70.0, -1.7),
        (70.0, f64::INFINITY),
    ] {
        for table in Table::ALL {
            let e = body_segment_parameters(table, &male(m, h), &l).unwrap_err();
            assert!(matches!(e, BspError::InvalidInput { .. }), "{e:?}");
        }
    }
    let bad = SegmentLengths {
        forearm_m: 0.0,
        ..l
    };
    let e = body_segment_parameters(Table::DeLeva, &male(70.0, 1.7), &bad).unwrap_err();
    assert_eq!(
        e.to_string(),
        "forearm: length_m = 0 must be finite and positive"
    );
    // A wrong joint centre (upper arm twice as long as expected) gives a warning.
    let long = SegmentLengths {
        upper_arm_m: 0.6,
        ..l
    };
    let bsp = body_segment_parameters(Table::DeLeva, &male(70.0, 1.7), &long).unwrap();
    assert!(
        bsp.warnings
            .iter()
            .any(|w| w.starts_with("upper_arm: length"))
    );
}

#[test]
fn names_parse_and_display() {
    for (t, n) in Table::ALL.iter().zip(Table::NAMES) {
        assert_eq!(t.to_string(), n);
        assert_eq!(n.parse::<Table>().unwrap(), *t);
    }
    assert_eq!(Table::default(), Table::DeLeva);
    let e = "deleva".parse::<Table>().unwrap_err().to_string();
    assert!(e.contains("deleva") && e.contains("de-leva"), "{e}");
    assert_eq!("male".parse::<Sex>().unwrap(), Sex::Male);
    assert_eq!("Female".parse::<Sex>().unwrap(), Sex::Female);
    assert!("x".parse::<Sex>().is_err());
    assert_eq!("l".parse::<Side>().unwrap(), Side::Left);
    for s in Segment::ALL {
        assert_eq!(s.to_string().parse::<Segment>().unwrap(), s);
    }
    assert_eq!(Segment::UpperArm.to_string(), "upper_arm");
    // Serialize is implemented for every public type (compile-time check).
    fn is_serialize<T: Serialize>() {}
    is_serialize::<BodySegmentParameters>();
    is_serialize::<SegmentLengths>();
    is_serialize::<Anthropometry>();
    is_serialize::<Side>();
}

#[test]
fn render_table_is_readable() {
    let boy = male(30.0, 1.35);
    let l = SegmentLengths::from_stature(1.35, Sex::Male).unwrap();
    let bsp = body_segment_parameters(Table::DeLeva, &boy, &l).unwrap();
    let s = render_table(&bsp);
    for needle in [
        "de-leva",
        "upper_arm",
        "forearm",
        "hand",
        "thorax",
        "Ixx",
        "Iyz",
        "Warnings:",
        "0.8130",
    ] {
        assert!(s.contains(needle), "{needle} missing in\n{s}");
    }
    // Fixed width: the header and the four segment rows have the same length, also with
    // negative COM components and products (Dumas).
    let dumas = render_table(&body_segment_parameters(Table::Dumas2007, &boy, &l).unwrap());
    for s in [s, dumas] {
        let widths: Vec<usize> = s
            .lines()
            .filter(|l| {
                l.starts_with("segment ")
                    || Segment::ALL.iter().any(|seg| l.starts_with(seg.name()))
            })
            .map(|l| l.chars().count())
            .collect();
        assert_eq!(widths.len(), 5);
        assert!(widths.iter().all(|w| *w == widths[0]), "{widths:?}\n{s}");
    }
}

#[test]
fn every_table_succeeds_for_adults() {
    for sex in [Sex::Male, Sex::Female] {
        for (m, h) in [(55.0, 1.62), (73.0, 1.741), (95.0, 1.88)] {
            let who = Anthropometry {
                mass_kg: m,
                height_m: h,
                sex,
            };
            let l = SegmentLengths::from_stature(h, sex).unwrap();
            for table in Table::ALL {
                let bsp = body_segment_parameters(table, &who, &l)
                    .unwrap_or_else(|e| panic!("{table} {sex} {m} {h}: {e}"));
                assert_eq!(bsp.table, table);
                let arm = bsp.upper_arm.mass_kg + bsp.forearm.mass_kg + bsp.hand.mass_kg;
                assert!(
                    (0.035..0.06).contains(&(arm / m)),
                    "{table} {sex}: {}",
                    arm / m
                );
            }
        }
    }
}

// ------------------------------------------------- Dempster (Winter 2009, Table 4.1)

#[test]
fn embedded_numbers_match_shared_dempster_winter() {
    let Some(dir) = shared_dir() else { return };
    let rows = read_rows(&dir.join("data/bmclab-bsp-tables/BSP_DempsterWinter.txt"));
    assert_eq!(
        rows[0][..8],
        [
            "Segment",
            "Definition",
            "Mass",
            "CM prox",
            "CM dist",
            "Rg CM",
            "Rg prox",
            "Rg dist"
        ]
    );
    for (name, ours) in [
        ("Upper arm", tables::DEMPSTER_UPPER_ARM),
        ("Forearm", tables::DEMPSTER_FOREARM),
        ("Hand", tables::DEMPSTER_HAND),
    ] {
        let r = rows.iter().find(|r| r[0] == name).expect(name);
        let got = [num(&r[2]), num(&r[3]), num(&r[5]), num(&r[6])];
        let want = [ours.mass, ours.com, ours.r_com, ours.r_proximal];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-12, "{name}: {got:?} vs {want:?}");
        }
        // Winter's columns are consistent: COM distal = 1 − proximal, and the parallel-axis
        // theorem r_prox² = r_com² + com² to the table's three decimals.
        assert!((num(&r[4]) - (1.0 - ours.com)).abs() < 1e-9, "{name}");
        let parallel = (ours.r_com.powi(2) + ours.com.powi(2)).sqrt();
        assert!(
            (parallel - ours.r_proximal).abs() < 2e-3,
            "{name}: {parallel}"
        );
    }
}

/// pyCGM2 4.2's Dempster table and its `Bsp.setParameters` evaluated at 85 kg with the pyCGM
/// recording's right-arm lengths (crates/bsp/dev/dempster/, its script and JSON) equal armdyn's
/// `dempster-plug-in-gait`: the same masses, COM and transverse moments, and pyCGM2's zero
/// long-axis moment is armdyn's slender rod.
#[test]
fn dempster_plug_in_gait_matches_pycgm2() {
    let text = include_str!("../dev/dempster/pycgm2_dempster.json");
    let j: serde_json::Value = serde_json::from_str(text).unwrap();
    assert_eq!(j["pycgm2_version"], "4.2");
    let ev = j["evaluated"].as_array().unwrap();
    let get = |label: &str| ev.iter().find(|e| e["label"] == label).unwrap();
    let mm = |e: &serde_json::Value| e["length_mm"].as_f64().unwrap() * 1e-3;
    let (ua, fa, ha) = (get("UpperArm"), get("ForeArm"), get("Hand"));
    let who = male(ua["bodymass_kg"].as_f64().unwrap(), 1.679);
    let lengths = SegmentLengths {
        upper_arm_m: mm(ua),
        forearm_m: mm(fa),
        // pyCGM2's hand length is 2·|WJC − HO|; armdyn's model hand length is |WJC − HO|.
        hand_m: mm(ha) / 2.0,
        thorax_m: 0.17,
    };
    let bsp = body_segment_parameters(Table::DempsterPlugInGait, &who, &lengths).unwrap();
    for (seg, e) in [
        (Segment::UpperArm, ua),
        (Segment::Forearm, fa),
        (Segment::Hand, ha),
    ] {
        let p = bsp.get(seg);
        let mass = e["mass_kg"].as_f64().unwrap();
        let com: Vec<f64> = e["com_mm"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap() * 1e-3)
            .collect();
        let i: Vec<f64> = e["inertia_kgmm2"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap() * 1e-6)
            .collect();
        assert!(
            (p.mass_kg - mass).abs() < 1e-12,
            "{seg}: {} vs {mass}",
            p.mass_kg
        );
        // pyCGM2: COM on its Z (proximal) axis, negative; armdyn: on Y (proximal).
        assert!(com[0] == 0.0 && com[1] == 0.0, "{seg}: {com:?}");
        assert!(
            (p.com_m.y - com[2]).abs() < 1e-12,
            "{seg}: {} vs {}",
            p.com_m.y,
            com[2]
        );
        assert!(p.com_m.x == 0.0 && p.com_m.z == 0.0);
        // Transverse: pyCGM2's Ixx = Iyy (its X posterior, Y lateral) are armdyn's X and Z.
        let ii = &p.inertia_kgm2;
        for (ours, theirs) in [(ii[(0, 0)], i[0]), (ii[(2, 2)], i[1])] {
            assert!(
                (ours / theirs - 1.0).abs() < 1e-12,
                "{seg}: {ours} vs {theirs}"
            );
        }
        assert_eq!(i[2], 0.0, "{seg}: pyCGM2's long-axis moment");
        assert!((ii[(1, 1)] / ii[(0, 0)] - crate::DEMPSTER_AXIAL_FRACTION).abs() < 1e-15);
    }
    // The table itself: mass %, COM % and radius % of pyCGM2's TABLE are Winter's numbers,
    // the hand's scaled by Plug-in Gait's 0.75 (knuckle II at 0.75 of the 2·|WJC − HO| hand).
    let t = &j["table"];
    for (label, row, k) in [
        ("UpperArm", tables::DEMPSTER_UPPER_ARM, 1.0),
        ("ForeArm", tables::DEMPSTER_FOREARM, 1.0),
        ("Hand", tables::DEMPSTER_HAND, 0.75),
    ] {
        let r = &t[label];
        let f = |key: &str, i: usize| r[key][i].as_f64().unwrap() / 100.0;
        assert!((r["mass_percent"].as_f64().unwrap() / 100.0 - row.mass).abs() < 1e-12);
        assert!((f("com_percent", 2) - row.com * k).abs() < 1e-12, "{label}");
        assert!(
            (f("radius_percent", 0) - row.r_proximal * k).abs() < 1e-12,
            "{label}"
        );
        assert!(
            (f("radius_percent", 1) - row.r_proximal * k).abs() < 1e-12,
            "{label}"
        );
        assert_eq!(f("radius_percent", 2), 0.0);
    }
}

/// `dempster` uses Winter's radii about the COM (a smaller tensor than Plug-in Gait's), the same
/// masses and COM; the hand's COM at 0.506 of 1.5 × the model's hand length.
#[test]
fn dempster_uses_the_radii_about_the_com() {
    let who = male(80.0, 1.80);
    let l = SegmentLengths {
        upper_arm_m: 0.30,
        forearm_m: 0.26,
        hand_m: 0.09,
        thorax_m: 0.18,
    };
    let d = body_segment_parameters(Table::Dempster, &who, &l).unwrap();
    let p = body_segment_parameters(Table::DempsterPlugInGait, &who, &l).unwrap();
    assert!((d.upper_arm.mass_kg - 0.028 * 80.0).abs() < 1e-12);
    assert!((d.upper_arm.com_m.y + 0.436 * 0.30).abs() < 1e-12);
    let m = 0.028 * 80.0;
    assert!((d.upper_arm.inertia_kgm2[(0, 0)] - m * (0.322f64 * 0.30).powi(2)).abs() < 1e-12);
    assert!((d.upper_arm.inertia_kgm2[(2, 2)] - m * (0.322f64 * 0.30).powi(2)).abs() < 1e-12);
    assert!((p.upper_arm.inertia_kgm2[(2, 2)] - m * (0.542f64 * 0.30).powi(2)).abs() < 1e-12);
    assert!((d.hand.com_m.y + 0.506 * 1.5 * 0.09).abs() < 1e-12);
    assert!((d.hand.length_m - 0.135).abs() < 1e-12);
    assert_eq!(d.hand.com_m, p.hand.com_m);
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    assert_eq!("dempster".parse::<Table>().unwrap(), Table::Dempster);
    assert_eq!(
        "dempster-plug-in-gait".parse::<Table>().unwrap(),
        Table::DempsterPlugInGait
    );
}

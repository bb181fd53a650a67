//! Named conformance tests on real files: encodings, pointers, force platforms, labels,
//! malformed files.

use crate::common;

use armdyn_c3d::{C3d, Error, ReadOptions, read_file};
use armdyn_testkit::{read_json, shared};
use common::*;

fn read(rel: &str) -> C3d {
    read_file(data(rel), &ReadOptions::default()).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// Same points (validity and coordinates within `tol`) and analog values within `atol`.
fn assert_same_data(a: &C3d, b: &C3d, tol: f64, atol: f64, what: &str) {
    let (pa, pb) = (&a.points, &b.points);
    assert_eq!(pa.labels, pb.labels, "{what}: labels");
    assert_eq!(pa.frame_count, pb.frame_count, "{what}: frames");
    for i in 0..pa.count() {
        for f in 0..pa.frame_count {
            let (x, y) = (pa.position(i, f), pb.position(i, f));
            match (x, y) {
                (Some(x), Some(y)) => {
                    for k in 0..3 {
                        assert!(
                            (x[k] - y[k]).abs() <= tol,
                            "{what}: marker {} frame {f}: {x:?} vs {y:?}",
                            pa.labels[i]
                        );
                    }
                }
                (None, None) => {}
                _ => panic!(
                    "{what}: marker {} frame {f}: validity {x:?} vs {y:?}",
                    pa.labels[i]
                ),
            }
        }
    }
    assert_eq!(a.analogs.labels, b.analogs.labels, "{what}: analog labels");
    assert_eq!(
        a.analogs.data.len(),
        b.analogs.data.len(),
        "{what}: analog samples"
    );
    for (k, (x, y)) in a.analogs.data.iter().zip(&b.analogs.data).enumerate() {
        assert!((x - y).abs() <= atol, "{what}: analog word {k}: {x} vs {y}");
    }
}

#[test]
fn sample01_six_encodings_agree() {
    let base = read("c3d-org-samples/sample01/Eb015pi.c3d");
    assert_eq!(base.points.count(), 26);
    assert_eq!(base.points.frame_count, 450);
    let scale = base.points.scale.abs();
    for f in ["Eb015pr", "Eb015si", "Eb015sr", "Eb015vi", "Eb015vr"] {
        let c = read(&format!("c3d-org-samples/sample01/{f}.c3d"));
        // Float files hold the same integers × scale: agree to the integer resolution.
        assert_same_data(&base, &c, 1e-3 * scale + 1e-4, 1e-3, f);
        assert_eq!(c.events.len(), 3, "{f}: header events");
    }
    let si = read("c3d-org-samples/sample01/Eb015si.c3d");
    assert_eq!(si.header.processor, armdyn_c3d::Processor::Sgi);
    let vi = read("c3d-org-samples/sample01/Eb015vi.c3d");
    assert_eq!(vi.header.processor, armdyn_c3d::Processor::Dec);
    // DEC zero parameters decode to 0.0.
    let tr = vi
        .parameters
        .get("SUBJECT", "TARGET_RADIUS")
        .and_then(|p| p.first_f64());
    assert_eq!(tr, Some(0.0));
}

#[test]
fn sample02_six_encodings_agree() {
    let base = read("c3d-org-samples/sample02/pc_int.c3d");
    assert_eq!(base.points.count(), 36);
    assert_eq!(base.points.frame_count, 89);
    for f in [
        "pc_real.c3d",
        "DEC_INT.C3D",
        "Dec_real.c3d",
        "sgi_int.c3d",
        "sgi_real.c3d",
    ] {
        let c = read(&format!("c3d-org-samples/sample02/{f}"));
        // int vs real differ by at most one integer step (POINT:SCALE = 0.28 mm).
        assert_same_data(&base, &c, 1.01 * base.points.scale.abs(), 0.05, f);
    }
}

#[test]
fn sample08_pointer_variants_agree() {
    let base = read("c3d-org-samples/sample01/Eb015pi.c3d");
    for f in ["TESTAPI", "TESTBPI", "TESTCPI", "TESTDPI"] {
        let c = read(&format!("c3d-org-samples/sample08/{f}.c3d"));
        assert_same_data(&base, &c, 0.0, 0.0, f);
        assert_eq!(
            c.parameters.groups.len(),
            base.parameters.groups.len(),
            "{f}: groups"
        );
    }
    let b = read("c3d-org-samples/sample08/TESTBPI.c3d");
    assert_eq!(b.header.parameter_block, 11);
    assert_eq!(b.header.data_start_block, 20);
}

fn max_abs_diff(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| (0..3).map(move |k| (x[k] - y[k]).abs()))
        .filter(|d| d.is_finite())
        .fold(0.0, f64::max)
}

fn peak(f: &[[f64; 3]]) -> f64 {
    f.iter()
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .filter(|x| x.is_finite())
        .fold(0.0, f64::max)
}

#[test]
fn sample10_type2_and_type4_give_the_same_forces() {
    for (a, b) in [("TYPE-2.C3D", "TYPE-4.C3D"), ("type-2a.c3d", "type-4a.c3d")] {
        let c2 = read(&format!("c3d-org-samples/sample10/{a}"));
        let c4 = read(&format!("c3d-org-samples/sample10/{b}"));
        assert!(!c2.force_platforms.is_empty());
        assert_eq!(c2.force_platforms.len(), c4.force_platforms.len());
        for (p2, p4) in c2.force_platforms.iter().zip(&c4.force_platforms) {
            assert_eq!(p2.plate_type, 2);
            assert_eq!(p4.plate_type, 4);
            assert!(p4.cal_matrix.is_some());
            assert_eq!(p2.force.len(), c2.analogs.samples_per_channel());
            let pk = peak(&p2.force);
            assert!(pk > 100.0, "{a}: peak force {pk} N");
            // The TYPE-2 file's per-channel scales approximate the TYPE-4 calibration
            // (diagonal and cross-talk); forces agree to 2.5 % of the peak (measured 1.9 %
            // with CAL_MATRIX read first-index-as-row; its transpose gives 160 %).
            let d = max_abs_diff(&p2.force, &p4.force);
            assert!(
                d <= 0.025 * pk,
                "{a} vs {b}: force differs by {d} (peak {pk})"
            );
        }
        for (c, f) in [(&c2, a), (&c4, b)] {
            assert_cop_on_plate(c, f, 20.0);
        }
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// While the plate is loaded, the centre of pressure lies on the plate (within `margin`),
/// checked in the plate's own axes.
fn assert_cop_on_plate(c: &C3d, what: &str, margin: f64) {
    assert!(!c.force_platforms.is_empty(), "{what}: no force platform");
    let mut loaded_any = false;
    for (n, fp) in c.force_platforms.iter().enumerate() {
        let pk = peak(&fp.force);
        if fp.force.is_empty() || pk < 50.0 {
            continue;
        }
        let [ax, ay, az] = fp.axes;
        let local = |p: [f64; 3]| {
            let d = [
                p[0] - fp.centre[0],
                p[1] - fp.centre[1],
                p[2] - fp.centre[2],
            ];
            (dot(d, ax), dot(d, ay), dot(d, az))
        };
        let hx = fp
            .corners
            .iter()
            .map(|&c| local(c).0.abs())
            .fold(0.0, f64::max);
        let hy = fp
            .corners
            .iter()
            .map(|&c| local(c).1.abs())
            .fold(0.0, f64::max);
        let mut inside = 0;
        let mut loaded = 0;
        for (f, cop) in fp.force.iter().zip(&fp.centre_of_pressure) {
            if dot(*f, az).abs() < 0.3 * pk || !cop[0].is_finite() {
                continue;
            }
            loaded += 1;
            let (x, y, z) = local(*cop);
            if x.abs() <= hx + margin && y.abs() <= hy + margin && z.abs() <= margin {
                inside += 1;
            }
        }
        if loaded > 0 {
            loaded_any = true;
            assert!(
                inside as f64 >= 0.95 * loaded as f64,
                "{what} plate {}: COP on the plate in {inside}/{loaded} loaded samples",
                n + 1
            );
        }
    }
    assert!(loaded_any, "{what}: no plate was loaded");
}

#[test]
fn type1_plates() {
    let t = read("c3d-org-samples/sample28/type1.C3D");
    assert!(t.force_platforms.iter().all(|p| p.plate_type == 1));
    assert_cop_on_plate(&t, "type1.C3D", 20.0);
    // The analog rate comes from the header when ANALOG:RATE is absent.
    assert_eq!(t.analogs.rate_hz, 100.0);
    assert_eq!(t.analogs.count(), 6);
    // dynamic.C3D is the same trial: identical plate forces.
    let d = read("c3d-org-samples/sample28/dynamic.C3D");
    assert_eq!(
        max_abs_diff(&t.force_platforms[0].force, &d.force_platforms[0].force),
        0.0
    );
    // FP_Type1: 4 unloaded BTS plates whose CHANNEL maps (FX FY FZ PX PY MZ) to analog
    // channels 3 4 5 1 2 6: the lab force has the magnitude of the mapped channels.
    let c = read("ezc3d-testfiles/FP_Type1.c3d");
    assert_eq!(c.force_platforms.len(), 4);
    let fp = &c.force_platforms[0];
    assert_eq!(fp.channels[..3], [Some(2), Some(3), Some(4)]);
    assert_eq!(c.analogs.labels[2], "FX1");
    for s in [0, 500, 1000] {
        let ch = |k: usize| c.analogs.channel(fp.channels[k].unwrap())[s];
        let want = (ch(0).powi(2) + ch(1).powi(2) + ch(2).powi(2)).sqrt();
        let f = fp.force[s];
        let got = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        assert!(
            (got - want).abs() < 1e-9 * (1.0 + want),
            "sample {s}: {got} vs {want}"
        );
    }
}

#[test]
fn type3_plates() {
    for f in [
        "ezc3d-testfiles/FP_Type3.c3d",
        "c3d-org-samples/sample15/FP1.C3D",
        "btkdata-others/ADemo1_rewrite_c3d_pc_float.c3d",
        "btkdata-others/ADemo1_rewrite_c3d_pc_integer.c3d",
        "ezc3d-testfiles/Kistler.c3d",
    ] {
        let c = read(f);
        assert!(c.force_platforms.iter().any(|p| p.plate_type == 3), "{f}");
        for p in &c.force_platforms {
            assert_eq!(p.channels.len(), 8, "{f}");
            assert_eq!(p.force.len(), c.analogs.samples_per_channel(), "{f}");
        }
        if !f.contains("FP_Type3") && !f.contains("Kistler") {
            let m = if c.points.units.starts_with('m') && c.points.units != "mm" {
                0.02
            } else {
                20.0
            };
            assert_cop_on_plate(&c, f, m);
        }
    }
    // Type 3: Fz is the sum of the four vertical channels.
    let c = read("ezc3d-testfiles/Kistler.c3d");
    let fp = &c.force_platforms[0];
    let ch: Vec<&[f64]> = fp
        .channels
        .iter()
        .map(|k| c3d_channel(&c, k.unwrap()))
        .collect();
    for s in [0, 100, 1000] {
        let fz = ch[4][s] + ch[5][s] + ch[6][s] + ch[7][s];
        let lab = fp.force[s];
        let mag = (lab[0] * lab[0] + lab[1] * lab[1] + lab[2] * lab[2]).sqrt();
        let plate =
            (fz * fz + (ch[0][s] + ch[1][s]).powi(2) + (ch[2][s] + ch[3][s]).powi(2)).sqrt();
        assert!((mag - plate).abs() < 1e-9 * (1.0 + plate), "sample {s}");
    }
    // ADemo1 integer and float agree.
    let i = read("btkdata-others/ADemo1_rewrite_c3d_pc_integer.c3d");
    let f = read("btkdata-others/ADemo1_rewrite_c3d_pc_float.c3d");
    let pk = peak(&f.force_platforms[0].force);
    let d = max_abs_diff(&i.force_platforms[0].force, &f.force_platforms[0].force);
    assert!(d < 0.01 * pk, "ADemo1 int vs float force: {d} (peak {pk})");
}

fn c3d_channel(c: &C3d, i: usize) -> &[f64] {
    c.analogs.channel(i)
}

#[test]
fn many_analogs_continued_labels() {
    let c = read("kineticstoolkit/many_analogs.c3d");
    assert_eq!(c.analogs.count(), 922);
    let r = read_json(shared().join("reference/c3d/kineticstoolkit/many_analogs.c3d.json"));
    let want: Vec<String> = r["analogs"]["labels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    assert_eq!(c.analogs.labels, want);
    assert!(c.parameters.get("ANALOG", "LABELS4").is_some());
    assert_eq!(c.analogs.index_of(&want[900]), Some(900));
}

#[test]
fn subject_prefixes_units_and_unsigned_offsets() {
    let c = read("btkdata-others/shd01.c3d");
    let i = c
        .points
        .index_of("RSHO")
        .expect("RSHO resolves without prefix");
    assert_eq!(c.points.labels[i], "AbcdeFghijk:RSHO");
    assert_eq!(c.points.index_of("AbcdeFghijk:RSHO"), Some(i));
    assert_eq!(c.points.index_of("Other:RSHO"), Some(i));
    assert_eq!(c.points.first_frame, 91);
    assert!(c.analogs.unsigned);
    // Stored int16 -32752 is applied as uint16 32784.
    assert_eq!(c.analogs.offset[0], 32784.0, "{:?}", c.analogs.offset);
    assert!(c.analogs.offset.iter().all(|&o| o > 32767.0 - 200.0));
    assert!(c.warnings.iter().any(|w| w.message.contains("CHANNEL")));
    let fp1 = read("c3d-org-samples/sample15/FP1.C3D");
    assert_eq!(fp1.points.units, "mete");
    assert_eq!(fp1.points.to_metres, Some(1.0));
    let sub = read("c3d-org-samples/sample04/sub_labels.c3d");
    assert!(sub.points.index_of("C7").is_some());
    assert!(
        sub.events
            .iter()
            .filter(|e| e.source == armdyn_c3d::EventSource::EventGroup)
            .count()
            == 8
    );
    // Metres from a position.
    let e = read("c3d-org-samples/sample01/Eb015pr.c3d");
    let p = e.points.position(0, 0).unwrap();
    let pm = e.points.position_m(0, 0).unwrap();
    assert!((pm[0] - p[0] / 1000.0).abs() < 1e-12);
}

#[test]
fn nan_with_valid_residual_is_missing() {
    let c = read("kineticstoolkit/kinematics_tennis_serve_nan.c3d");
    let i = c.points.index_of("RSHO").unwrap();
    let missing = (0..c.points.frame_count)
        .filter(|&f| c.points.position(i, f).is_none())
        .count();
    assert!(missing >= 145, "{missing}");
}

fn err(rel: &str) -> Error {
    match read_file(data(rel), &ReadOptions::default()) {
        Ok(_) => panic!("{rel} should fail"),
        Err(e) => e,
    }
}

#[test]
fn malformed_files_fail_clearly_or_recover() {
    let e = err("btkdata-others/Empty.c3d").to_string();
    assert!(e.contains("Empty.c3d") && e.contains("empty"), "{e}");
    let e = err("btkdata-others/badParameterOffset.c3d").to_string();
    assert!(
        e.contains("ANALOG:UNITS") && e.contains("byte offset"),
        "{e}"
    );
    let e = err("c3d-org-samples/sample18/bad_parameter_section.c3d").to_string();
    assert!(
        e.contains("byte offset 5564") && e.contains("LABELS"),
        "{e}"
    );
    // mocap36: recovered by following the next-record offset, with a warning.
    let m = read("btkdata-others/mocap36.c3d");
    assert_eq!(m.points.count(), 36);
    assert_eq!(m.points.frame_count, 1380);
    assert!(
        m.warnings
            .iter()
            .any(|w| w.message.contains("POINT:LABELS"))
    );
    let strict = ReadOptions {
        strict: true,
        ..Default::default()
    };
    assert!(matches!(
        read_file(data("btkdata-others/mocap36.c3d"), &strict),
        Err(Error::InFile { .. })
    ));
    // Recoverable files: warnings in lenient mode, errors in strict mode.
    for f in [
        "c3d-org-samples/sample13/Dance.c3d",
        "c3d-org-samples/sample13/golfswing.c3d",
        "c3d-org-samples/sample20/phasespace_sample.c3d",
        "c3d-org-samples/sample28/dynamic.C3D",
        "c3d-org-samples/sample06/MACsample.c3d",
        "ezc3d-testfiles/Optotrak.c3d",
    ] {
        let c = read(f);
        assert!(!c.warnings.is_empty(), "{f}: no warning");
        let e = read_file(data(f), &strict).unwrap_err().to_string();
        assert!(e.contains("strict mode"), "{f}: {e}");
    }
    let d = read("c3d-org-samples/sample13/Dance.c3d");
    assert_eq!(d.points.frame_count, 499);
    assert!(
        d.warnings
            .iter()
            .any(|w| w.message.contains("ANALOG:OFFSET is stored as float"))
    );
    let o = read("ezc3d-testfiles/Optotrak.c3d");
    assert_eq!(o.points.frame_count, 29);
    assert!(
        o.warnings
            .iter()
            .any(|w| w.kind == armdyn_c3d::WarningKind::Truncated)
    );
    let ph = read("c3d-org-samples/sample20/phasespace_sample.c3d");
    assert_eq!((ph.points.count(), ph.points.frame_count), (40, 701));
    // A clean file passes strict mode.
    read_file(data("c3d-org-samples/sample01/Eb015pi.c3d"), &strict).unwrap();
    // Unknown units can be overridden.
    let dynamic = read("c3d-org-samples/sample28/dynamic.C3D");
    assert_eq!(dynamic.points.to_metres, None);
    let o = ReadOptions {
        point_units: Some("mm".into()),
        ..Default::default()
    };
    let dynamic = read_file(data("c3d-org-samples/sample28/dynamic.C3D"), &o).unwrap();
    assert_eq!(dynamic.points.to_metres, Some(1e-3));
}

#[test]
fn from_bytes_equals_read_file() {
    for f in [
        "c3d-org-samples/sample01/Eb015vr.c3d",
        "c3d-org-samples/sample08/TESTDPI.c3d",
        "pyomeca/markers_analogs.c3d",
    ] {
        let bytes = std::fs::read(data(f)).unwrap();
        let a = C3d::from_bytes(&bytes, &ReadOptions::default()).unwrap();
        let b = read(f);
        // NaN != NaN: compare through the summary JSON.
        assert_eq!(a.summary().to_json(), b.summary().to_json(), "{f}");
    }
}

#[test]
fn summary_display_lists_everything() {
    let c = read("c3d-org-samples/sample04/sub_labels.c3d");
    let s = c.summary().to_string();
    for want in [
        "Header",
        "Groups",
        "POINT",
        "Points: 114",
        "Analog: 36",
        "Force platforms: 2",
        "Events:",
        "Warnings:",
    ] {
        assert!(s.contains(want), "missing {want:?} in\n{s}");
    }
}

//! The ROTATION group: the Theia3D example against ezc3d's reading of it
//! (`dev/verify_rotations.py` → `dev/verify_rotations.json`), and malformed sections built
//! here, each refused (or warned about) with its byte offset.

use crate::common;

use armdyn_c3d::{C3d, C3dWriter, Error, Parameter, ReadOptions, WarningKind, read_file};
use common::*;
use serde_json::Value;

const GOLDEN: &str = include_str!("../../dev/verify_rotations.json");

#[test]
fn theia_example_matches_ezc3d() {
    let path = data("ezc3d-testfiles/C3DRotationExample.c3d");
    if !path.exists() {
        eprintln!("skipped: {} is absent", path.display());
        return;
    }
    let g: Value = serde_json::from_str(GOLDEN).unwrap();
    // The streaming file reader and the in-memory reader give the same poses.
    let c = read_file(&path, &ReadOptions::default()).unwrap();
    let mem = C3d::from_bytes(&std::fs::read(&path).unwrap(), &ReadOptions::default()).unwrap();
    let (a, b) = (
        c.rotations.as_ref().unwrap(),
        mem.rotations.as_ref().unwrap(),
    );
    assert_eq!(a.labels, b.labels);
    for i in 0..a.count() {
        assert_eq!(a.residual(i), b.residual(i));
        for e in 0..9 {
            let bits = |r: &armdyn_c3d::Rotations| -> Vec<u64> {
                r.entry(i, e / 3, e % 3)
                    .iter()
                    .map(|x| x.to_bits())
                    .collect()
            };
            assert_eq!(bits(a), bits(b));
        }
    }
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    let r = c.rotations.as_ref().expect("a ROTATION group");
    assert_eq!(r.rate_hz, g["rate_hz"].as_f64().unwrap());
    assert_eq!(r.frame_count as u64, g["frames"].as_u64().unwrap());
    assert_eq!(r.units, g["units"].as_str().unwrap());
    assert_eq!(r.to_metres, Some(1e-3));
    assert_eq!(r.data_start, 5 * 512);
    let picked: Vec<usize> = g["picked_frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    let signals = g["signals"].as_array().unwrap();
    assert_eq!(r.count(), signals.len());
    let mut compared = 0;
    let mut worst: f64 = 0.0;
    for (i, s) in signals.iter().enumerate() {
        assert_eq!(r.labels[i], s["label"].as_str().unwrap());
        assert_eq!(r.index_of(&r.labels[i]), Some(i));
        assert_eq!(r.valid_count(i) as u64, s["valid_frames"].as_u64().unwrap());
        let invalid: Vec<usize> = (0..r.frame_count).filter(|&k| !r.valid(i, k)).collect();
        let want: Vec<usize> = s["invalid"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as usize)
            .collect();
        assert_eq!(invalid, want, "{}: frames without a pose", r.labels[i]);
        // Row-major r00 r01 r02 t0 r10 … t2, as the golden file writes them.
        let entry = |e: usize| -> &[f64] {
            let (row, col) = (e / 4, e % 4);
            if col == 3 {
                r.translation(i, row)
            } else {
                r.entry(i, row, col)
            }
        };
        for e in 0..12 {
            let v: Vec<f64> = (0..r.frame_count)
                .filter(|&k| r.valid(i, k))
                .map(|k| entry(e)[k])
                .collect();
            let sum: f64 = v.iter().sum();
            let sq: f64 = v.iter().map(|x| x * x).sum();
            for (got, key) in [(sum, "sum"), (sq, "sum_sq")] {
                let want = s[key][e].as_f64().unwrap();
                assert!(
                    (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                    "{} entry {e} {key}: {got} vs ezc3d {want}",
                    r.labels[i]
                );
            }
        }
        for (j, &k) in picked.iter().enumerate() {
            for e in 0..12 {
                let want = &s["samples"][j][e];
                let got = entry(e)[k];
                match want.as_f64() {
                    // armdyn-c3d widens the stored f32 exactly; ezc3d's double differs from
                    // it by at most 1 ulp (measured: see `worst`).
                    Some(w) => {
                        let d = (got - w).abs() / w.abs().max(1e-300);
                        worst = worst.max(d);
                        assert!(
                            d <= 2.3e-16,
                            "{} frame {k} entry {e}: {got} vs ezc3d {w}",
                            r.labels[i]
                        );
                    }
                    None => assert!(got.is_nan(), "{} frame {k} entry {e}", r.labels[i]),
                }
                compared += 1;
            }
        }
        // Metres, and the accessor agrees with the arrays.
        if let (Some(o), Some(rot)) = (r.origin_m(i, 100), r.rotation(i, 100)) {
            assert_eq!(o[2], r.translation(i, 2)[100] * 1e-3);
            assert_eq!(rot[1][2], r.entry(i, 1, 2)[100]);
        }
    }
    assert_eq!(compared, 21 * 21 * 12);
    eprintln!("largest relative difference from ezc3d over {compared} samples: {worst:.2e}");
    // Theia3D marks frames without a pose with residual −1.
    let torso = r.index_of("torso_4X4").unwrap();
    assert_eq!(r.residual(torso)[0], -1.0);
    assert_eq!(r.residual(torso)[100], 0.0);
    assert!(r.rotation(torso, 0).is_none() && r.origin_m(torso, 0).is_none());
    // The summary lists the segments.
    let text = c.summary().to_string();
    assert!(text.contains("Rotations: 21 segments"), "{text}");
    assert!(text.contains("r_uarm_4X4"), "{text}");
}

/// A file with `signals` ROTATION signals over `frames` frames at 100 Hz, whose sample
/// `(frame, signal)` is `pose(frame, signal)` (17 floats, column-major + residual), with the
/// data after the parameters, unless `data_start` names another block; the last
/// `truncate_bytes` bytes are cut.
fn rotation_file(
    frames: usize,
    signals: usize,
    pose: impl Fn(usize, usize) -> [f32; 17],
    data_start: Option<i16>,
    truncate_bytes: usize,
) -> Vec<u8> {
    let build = |block: i16| {
        let labels: Vec<String> = (0..signals).map(|i| format!("seg{i}_4X4")).collect();
        C3dWriter::new(100.0)
            .frames(frames)
            .parameter("POINT", Parameter::string("UNITS", "mm"))
            .parameter(
                "ROTATION",
                Parameter::ints("USED", vec![], vec![signals as i16]),
            )
            .parameter(
                "ROTATION",
                Parameter::ints("DATA_START", vec![], vec![block]),
            )
            .parameter("ROTATION", Parameter::floats("RATE", vec![], vec![100.0]))
            .parameter("ROTATION", Parameter::ints("RATIO", vec![], vec![1]))
            .parameter("ROTATION", Parameter::strings("LABELS", &labels))
            .write_to_vec()
            .unwrap()
    };
    let first = build(1);
    let block = (first.len().div_ceil(512) + 1) as i32;
    let mut bytes = build(data_start.unwrap_or(block as i16));
    assert_eq!(bytes.len(), first.len());
    bytes.resize((block as usize - 1) * 512, 0);
    for k in 0..frames {
        for i in 0..signals {
            for v in pose(k, i) {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    bytes.truncate(bytes.len() - truncate_bytes);
    bytes
}

/// A rotation of `a` rad about Z with translation (k, 2i, 1000) mm, residual 0.
fn good(k: usize, i: usize) -> [f32; 17] {
    let a = 0.01 * k as f32;
    let (s, c) = a.sin_cos();
    [
        c,
        s,
        0.0,
        0.0,
        -s,
        c,
        0.0,
        0.0,
        0.0,
        0.0,
        1.0,
        0.0,
        k as f32,
        2.0 * i as f32,
        1000.0,
        1.0,
        0.0,
    ]
}

#[test]
fn a_built_section_round_trips_with_invalid_frames() {
    let bytes = rotation_file(
        30,
        2,
        |k, i| {
            let mut p = good(k, i);
            if k == 7 && i == 1 {
                p = [f32::NAN; 17];
                p[16] = -1.0;
            }
            if k == 9 && i == 0 {
                // Negative residual alone marks the frame without a pose.
                p[16] = -1.0;
            }
            p
        },
        None,
        0,
    );
    let c = C3d::from_bytes(&bytes, &ReadOptions::default()).unwrap();
    let r = c.rotations.unwrap();
    assert_eq!((r.count(), r.frame_count, r.rate_hz), (2, 30, 100.0));
    assert_eq!(r.labels, ["seg0_4X4", "seg1_4X4"]);
    let rot = r.rotation(0, 10).unwrap();
    let a = 0.01f32 * 10.0;
    // Column-major storage: entry (row 0, col 1) is −sin.
    assert_eq!(rot[0][1], f64::from(-a.sin()));
    assert_eq!(rot[1][0], f64::from(a.sin()));
    assert_eq!(r.origin_m(1, 10).unwrap(), [0.010, 0.002, 1.0]);
    assert!(!r.valid(1, 7) && r.rotation(1, 7).is_none() && r.entry(1, 0, 0)[7].is_nan());
    assert!(!r.valid(0, 9) && r.origin_m(0, 9).is_none());
    assert_eq!(r.valid_count(0), 29);
}

fn data_error(bytes: &[u8]) -> (usize, String) {
    match C3d::from_bytes(bytes, &ReadOptions::default()) {
        Err(Error::Data { offset, message }) => (offset, message),
        other => panic!("expected a data error, got {other:?}"),
    }
}

#[test]
fn a_valid_frame_that_is_not_a_pose_is_refused_with_its_offset() {
    let (frames, signals) = (20, 3);
    type Spoil = fn(&mut [f32; 17]);
    // (frame, signal, how the pose is spoilt, what the error says)
    let cases: [(usize, usize, Spoil, &str); 4] = [
        (5, 2, |p| p[0] *= 1.01, "not a rotation"),
        (3, 0, |p| p[10] = -1.0, "determinant -1"),
        (0, 1, |p| p[3] = 0.5, "bottom row"),
        (19, 2, |p| p[13] = f32::INFINITY, "infinite"),
    ];
    for (frame, signal, spoil, says) in cases {
        let bytes = rotation_file(
            frames,
            signals,
            |k, i| {
                let mut p = good(k, i);
                if (k, i) == (frame, signal) {
                    spoil(&mut p);
                }
                p
            },
            None,
            0,
        );
        let (offset, message) = data_error(&bytes);
        let start = bytes.len() - frames * signals * 68;
        assert_eq!(offset, start + (frame * signals + signal) * 68, "{message}");
        assert!(message.contains(says), "{message}");
        let named = format!("'seg{signal}_4X4', frame {}", frame + 1);
        assert!(message.contains(&named), "{message}");
    }
}

#[test]
fn data_start_inside_the_parameters_is_refused() {
    let bytes = rotation_file(10, 1, good, Some(2), 0);
    match C3d::from_bytes(&bytes, &ReadOptions::default()) {
        Err(e @ Error::Parameter { .. }) => {
            let m = e.to_string();
            assert!(m.contains("ROTATION:DATA_START"), "{m}");
            assert!(
                m.contains("inside the header or the parameter section"),
                "{m}"
            );
        }
        other => panic!("expected a parameter error, got {other:?}"),
    }
}

#[test]
fn a_truncated_section_keeps_its_whole_frames_and_says_so() {
    // 10 frames declared, the last one cut by 30 bytes.
    let bytes = rotation_file(10, 2, good, None, 30);
    let c = C3d::from_bytes(&bytes, &ReadOptions::default()).unwrap();
    let r = c.rotations.as_ref().unwrap();
    assert_eq!(r.frame_count, 9);
    let w = c
        .warnings
        .iter()
        .find(|w| w.kind == WarningKind::Truncated)
        .expect("a truncation warning");
    assert!(w.message.contains("holds 9 of its 10 frames"), "{w}");
    assert_eq!(w.offset, Some(r.data_start + 9 * 2 * 68));
    // Strict mode refuses it.
    let strict = ReadOptions {
        strict: true,
        ..Default::default()
    };
    assert!(matches!(
        C3d::from_bytes(&bytes, &strict),
        Err(Error::Strict(_))
    ));
}

#[test]
fn the_writer_round_trips_poses() {
    let frames = 40;
    let pose = |k: usize, i: usize| -> Option<[[f64; 4]; 4]> {
        if i == 1 && (10..13).contains(&k) {
            return None;
        }
        let a = 0.05 * k as f64 + i as f64;
        let (s, c) = a.sin_cos();
        Some([
            [c, 0.0, s, 10.0 * k as f64],
            [0.0, 1.0, 0.0, -250.0],
            [-s, 0.0, c, 1000.0 + i as f64],
            [0.0, 0.0, 0.0, 1.0],
        ])
    };
    let poses: Vec<Vec<_>> = (0..2)
        .map(|i| (0..frames).map(|k| pose(k, i)).collect())
        .collect();
    let bytes = C3dWriter::new(85.0)
        .points(vec![], "mm", vec![])
        .frames(frames)
        .rotations(vec!["a_4X4".into(), "b_4X4".into()], poses)
        .write_to_vec()
        .unwrap();
    let strict = ReadOptions {
        strict: true,
        ..Default::default()
    };
    let c = C3d::from_bytes(&bytes, &strict).unwrap();
    let r = c.rotations.unwrap();
    assert_eq!((r.count(), r.frame_count, r.rate_hz), (2, frames, 85.0));
    assert_eq!(r.labels, ["a_4X4", "b_4X4"]);
    for i in 0..2 {
        for k in 0..frames {
            match pose(k, i) {
                None => assert!(!r.valid(i, k)),
                Some(m) => {
                    let got = r.rotation(i, k).unwrap();
                    let o = r.origin_m(i, k).unwrap();
                    for row in 0..3 {
                        for col in 0..3 {
                            // f32 storage.
                            assert!((got[row][col] - m[row][col]).abs() < 1e-7);
                        }
                        assert!((o[row] - 1e-3 * m[row][3]).abs() < 1e-7);
                    }
                }
            }
        }
    }
}

#[test]
fn data_start_past_the_end_is_refused() {
    let bytes = rotation_file(10, 1, good, Some(3000), 0);
    let m = C3d::from_bytes(&bytes, &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(m.contains("past the end of the file"), "{m}");
}

#[test]
fn missing_data_start_is_refused() {
    let bytes = C3dWriter::new(100.0)
        .frames(5)
        .parameter("ROTATION", Parameter::ints("USED", vec![], vec![2]))
        .write_to_vec()
        .unwrap();
    let e = C3d::from_bytes(&bytes, &ReadOptions::default()).unwrap_err();
    let m = e.to_string();
    assert!(m.contains("ROTATION:DATA_START is absent"), "{m}");
    assert!(m.contains("byte offset"), "{m}");
}

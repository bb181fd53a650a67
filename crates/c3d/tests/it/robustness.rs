//! Mutated real files: truncation at every 512-byte block boundary and seeded random byte
//! flips in the header and parameter section. Every read must give an error or a result,
//! never a panic, and never decode more than a small multiple of the file size.

use crate::common;

use armdyn_c3d::{C3d, ReadOptions};

const FILES: &[&str] = &[
    "c3d-org-samples/sample01/Eb015pi.c3d",
    "c3d-org-samples/sample01/Eb015vr.c3d",
    "c3d-org-samples/sample02/sgi_int.c3d",
    "c3d-org-samples/sample02/sgi_real.c3d",
    "c3d-org-samples/sample10/TYPE-4.C3D",
    "c3d-org-samples/sample13/golfswing.c3d",
    "c3d-org-samples/sample28/type1.C3D",
    "btkdata-others/Analysis.c3d",
    "btkdata-others/MyCube.c3d",
    "btkdata-others/shd01.c3d",
    "ezc3d-testfiles/FP_Type3.c3d",
    "ezc3d-testfiles/Optotrak.c3d",
];

struct XorShift(u64);
impl XorShift {
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Bytes held by the decoded arrays.
fn decoded_bytes(c: &C3d) -> usize {
    let p = &c.points;
    let plates: usize = c
        .force_platforms
        .iter()
        .map(|f| 4 * 24 * f.force.len())
        .sum();
    p.xyz.len() * 8 + p.residual.len() * 4 + p.camera_mask.len() + c.analogs.data.len() * 8 + plates
}

fn check(bytes: &[u8], what: &str) -> bool {
    let opts = ReadOptions::default();
    match C3d::from_bytes(bytes, &opts) {
        Ok(c) => {
            let d = decoded_bytes(&c);
            assert!(
                d <= 16 * bytes.len() + (1 << 20),
                "{what}: decoded {d} bytes from a {}-byte file",
                bytes.len()
            );
            assert!(
                c.points.count() <= 65535 && c.analogs.count() <= 65535,
                "{what}"
            );
            // The summary must not panic either.
            let _ = c.summary().to_string();
            true
        }
        Err(e) => {
            assert!(!e.to_string().is_empty());
            false
        }
    }
}

#[test]
fn truncation_at_every_block_boundary() {
    let (mut ok, mut err) = (0, 0);
    for f in FILES {
        let bytes = std::fs::read(common::data(f)).unwrap();
        let mut cut = 0;
        while cut < bytes.len() {
            for c in [cut, cut + 1, cut + 511] {
                if c < bytes.len() {
                    if check(&bytes[..c], &format!("{f} cut at {c}")) {
                        ok += 1;
                    } else {
                        err += 1;
                    }
                }
            }
            cut += 512;
        }
    }
    println!("truncations: {ok} read, {err} errors");
    assert!(ok > 0 && err > 0);
}

#[test]
fn random_byte_flips_in_header_and_parameters() {
    let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
    let (mut ok, mut err) = (0, 0);
    for f in FILES {
        let orig = std::fs::read(common::data(f)).unwrap();
        let c = C3d::from_bytes(&orig, &ReadOptions::default()).unwrap();
        // Header + parameter section.
        let meta_end = ((usize::from(c.header.data_start_block).max(2) - 1) * 512).min(orig.len());
        for round in 0..400 {
            let mut b = orig.clone();
            let flips = 1 + rng.below(8);
            for _ in 0..flips {
                let at = if round % 4 == 0 {
                    rng.below(512)
                } else {
                    rng.below(meta_end)
                };
                let v = rng.next() as u8;
                // Half of the flips set extreme values, which reach the edge cases faster.
                b[at] = match rng.below(4) {
                    0 => 0xFF,
                    1 => 0x00,
                    2 => 0x7F,
                    _ => b[at] ^ v.max(1),
                };
            }
            if check(&b, &format!("{f} round {round}")) {
                ok += 1;
            } else {
                err += 1;
            }
        }
    }
    println!("byte flips: {ok} read, {err} errors");
    assert!(ok > 0 && err > 0);
}

#[test]
fn huge_float_counts_are_not_trusted() {
    // POINT:USED and ANALOG:USED stored as float 4e9: must not allocate 4e9 labels.
    let bytes = armdyn_c3d::C3dWriter::new(100.0)
        .points(vec!["A".into()], "mm", vec![vec![[1.0, 2.0, 3.0]; 4]])
        .parameter(
            "POINT",
            armdyn_c3d::Parameter::floats("USED", vec![], vec![4.0e9]),
        )
        .parameter(
            "ANALOG",
            armdyn_c3d::Parameter::floats("USED", vec![], vec![3.9e9]),
        )
        .write_to_vec()
        .unwrap();
    let c = C3d::from_bytes(&bytes, &ReadOptions::default()).unwrap();
    assert_eq!(c.points.count(), 1);
    assert_eq!(c.analogs.count(), 0);
    assert!(
        c.warnings
            .iter()
            .any(|w| w.message.contains("exceeds 65535"))
    );
}

#[test]
fn undescribed_analog_words_are_skipped_using_the_header_stride() {
    // ANALOG:USED overridden to 0 while the frames hold 2 channels × 4 samples.
    let m: Vec<[f64; 3]> = (0..30).map(|f| [f as f64, 1.0, 2.0]).collect();
    let bytes = armdyn_c3d::C3dWriter::new(100.0)
        .points(vec!["A".into()], "mm", vec![m])
        .analogs(
            400.0,
            vec!["X".into(), "Y".into()],
            vec!["V".into(); 2],
            vec![vec![7.0; 120]; 2],
        )
        .parameter(
            "ANALOG",
            armdyn_c3d::Parameter::ints("USED", vec![], vec![0]),
        )
        .write_to_vec()
        .unwrap();
    let c = C3d::from_bytes(&bytes, &ReadOptions::default()).unwrap();
    assert_eq!(c.analogs.count(), 0);
    assert_eq!(c.points.frame_count, 30);
    assert_eq!(c.points.x(0)[29], 29.0, "frames stay aligned");
    assert!(
        c.warnings
            .iter()
            .any(|w| w.message.contains("undescribed words are skipped"))
    );
}

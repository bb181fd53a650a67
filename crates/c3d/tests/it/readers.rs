//! What the reader says of odd inputs (issue 11): duplicate point labels are warned, a file
//! that is not a C3D is named as such, and a points-only read decodes no analog samples.

use crate::common;

use armdyn_c3d::{C3dWriter, Error, ReadOptions, WarningKind, read_file, read_file_points};

fn trial(labels: &[&str]) -> Vec<u8> {
    let frames = 20;
    let data: Vec<Vec<[f64; 3]>> = (0..labels.len())
        .map(|i| (0..frames).map(|f| [i as f64, f as f64, 1.0]).collect())
        .collect();
    C3dWriter::new(100.0)
        .points(labels.iter().map(|s| s.to_string()).collect(), "mm", data)
        .analogs(
            1000.0,
            vec!["Fz".into()],
            vec!["N".into()],
            vec![(0..frames * 10).map(f64::from).collect()],
        )
        .write_to_vec()
        .unwrap()
}

#[test]
fn duplicate_point_labels_are_warned_with_their_places() {
    let c =
        armdyn_c3d::C3d::from_bytes(&trial(&["A", "B", "A", "C", "B", "A"]), &Default::default())
            .unwrap();
    let w: Vec<String> = c
        .warnings
        .iter()
        .filter(|w| w.kind == WarningKind::Labels)
        .map(|w| w.message.clone())
        .collect();
    assert_eq!(
        w,
        [
            "POINT:LABELS: label 'A' is given to 3 points (#1, #3, #6, in the file's order, from 1)",
            "POINT:LABELS: label 'B' is given to 2 points (#2, #5, in the file's order, from 1)"
        ]
    );
    let unique = armdyn_c3d::C3d::from_bytes(&trial(&["A", "B"]), &Default::default()).unwrap();
    assert!(unique.warnings.is_empty(), "{:?}", unique.warnings);
    // The real file with duplicates (kineticstoolkit's duplicate_labels.c3d).
    let p = common::data("kineticstoolkit/duplicate_labels.c3d");
    if p.exists() {
        let c = read_file(&p, &Default::default()).unwrap();
        let w: Vec<&str> = c
            .warnings
            .iter()
            .filter(|w| w.kind == WarningKind::Labels)
            .map(|w| w.message.as_str())
            .collect();
        assert!(
            w.iter()
                .any(|m| m.contains("'MTTETE' is given to 2 points")),
            "{w:?}"
        );
    } else {
        eprintln!("skipped the real file: {} is absent", p.display());
    }
}

#[test]
fn a_file_that_is_not_a_c3d_says_so() {
    let dir = armdyn_testkit::fresh_dir("c3d-readers-not");
    let trc = "PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tCameraRate\n".repeat(400);
    let p = dir.join("x.c3d");
    std::fs::write(&p, &trc).unwrap();
    let e = read_file(&p, &Default::default()).unwrap_err();
    let Error::InFile { source, .. } = &e else {
        panic!("{e:?}")
    };
    assert!(
        matches!(
            **source,
            Error::NotC3d {
                first: b'P',
                second: b'a',
                text: true
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .ends_with("not a C3D file (first byte 0x50, second byte 0x61: a C3D file's second byte is 0x50); it starts like a text file (a TRC or CSV file?)"),
        "{e}"
    );
    // Short and binary: still not a C3D, without the text hint.
    std::fs::write(&p, [7u8, 0x8a, 0, 1]).unwrap();
    let e = read_file(&p, &Default::default()).unwrap_err().to_string();
    assert!(
        e.contains("not a C3D file (first byte 0x07, second byte 0x8a") && !e.contains("text"),
        "{e}"
    );
    // A real C3D with its parameter section's processor byte spoiled keeps the header's error.
    let mut bytes = trial(&["A"]);
    let ps = (usize::from(bytes[0]) - 1) * 512;
    bytes[ps + 3] = 9;
    let e = armdyn_c3d::C3d::from_bytes(&bytes, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown processor type 9"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_points_only_read_decodes_no_analog_samples() {
    let dir = armdyn_testkit::fresh_dir("c3d-readers-points");
    let p = dir.join("t.c3d");
    std::fs::write(&p, trial(&["A", "B"])).unwrap();
    let opts = ReadOptions::default();
    let all = read_file(&p, &opts).unwrap();
    let points = read_file_points(&p, &opts).unwrap();
    assert_eq!(points.points, all.points);
    assert!(points.analogs.data.is_empty() && all.analogs.data.len() == 200);
    assert_eq!(points.analogs.labels, all.analogs.labels);
    assert_eq!(points.analogs.rate_hz, all.analogs.rate_hz);
    assert_eq!(
        all.data_start_byte(),
        (usize::from(all.header.data_start_block) - 1) * 512
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

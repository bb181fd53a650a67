//! Writer: write → read round trips (strict mode), label continuation, long files, atomic
//! writes.

use crate::common;

use armdyn_c3d::{C3d, C3dWriter, Event, EventSource, Parameter, ReadOptions, read_file};

fn strict() -> ReadOptions {
    ReadOptions {
        strict: true,
        ..Default::default()
    }
}

fn f32r(v: f64) -> f64 {
    f64::from(v as f32)
}

#[test]
fn round_trip_points_residuals_analogs_events_parameters() {
    let frames = 250;
    let labels: Vec<String> = ["Child01:RGH", "REL", "REM", "RRS"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut data = Vec::new();
    let mut res = Vec::new();
    for i in 0..labels.len() {
        let mut m = Vec::new();
        let mut r = Vec::new();
        for f in 0..frames {
            let t = f as f64 / 100.0;
            m.push([
                100.0 * i as f64 + t.sin() * 50.0,
                500.0 + t,
                1000.0 - 3.3 * t,
            ]);
            r.push(0.1 + 0.01 * (f % 50) as f32);
        }
        data.push(m);
        res.push(r);
    }
    data[1][7] = [f64::NAN; 3]; // gap
    data[2][100] = [1.0, f64::NAN, 2.0]; // partially NaN counts as missing
    res[3][42] = -1.0; // explicitly invalid
    let channels: Vec<Vec<f64>> = (0..6)
        .map(|c| {
            (0..frames * 5)
                .map(|s| (c as f64 + 1.0) * (s as f64 * 0.01).cos())
                .collect()
        })
        .collect();
    let alabels: Vec<String> = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let aunits: Vec<String> = ["N", "N", "N", "Nm", "Nm", "Nm"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut ev = Event::new("Foot Strike", 1.2345);
    ev.context = "Right".into();
    ev.description = "heel contact".into();
    let w = C3dWriter::new(100.0)
        .first_frame(17)
        .points(labels.clone(), "mm", data.clone())
        .residuals(res.clone())
        .descriptions(vec!["glenohumeral".into()])
        .analogs(500.0, alabels.clone(), aunits.clone(), channels.clone())
        .event_full(ev)
        .event("Stop", 61.5)
        .parameter("SUBJECT", Parameter::floats("MASS", vec![], vec![30.0]))
        .parameter("SUBJECT", Parameter::string("NAME", "boy"));
    let bytes = w.write_to_vec().unwrap();
    assert_eq!(bytes.len() % 512, 0);
    let c = C3d::from_bytes(&bytes, &strict()).unwrap();
    let p = &c.points;
    assert_eq!(p.labels, labels);
    assert_eq!(p.units, "mm");
    assert_eq!(p.to_metres, Some(1e-3));
    assert_eq!(p.rate_hz, 100.0);
    assert_eq!(p.frame_count, frames);
    assert_eq!(p.first_frame, 17);
    assert_eq!(p.descriptions[0], "glenohumeral");
    let scale = p.scale.abs() as f32;
    for i in 0..labels.len() {
        for f in 0..frames {
            let want = data[i][f];
            let ok = want.iter().all(|v| v.is_finite()) && res[i][f] >= 0.0;
            match p.position(i, f) {
                Some(got) => {
                    assert!(ok, "marker {i} frame {f} should be missing");
                    for k in 0..3 {
                        assert_eq!(got[k], f32r(want[k]));
                    }
                    assert!((p.residual(i)[f] - res[i][f]).abs() <= scale / 2.0 + 1e-6);
                }
                None => {
                    assert!(!ok, "marker {i} frame {f} lost");
                    assert_eq!(p.residual(i)[f], -1.0);
                    assert!(p.x(i)[f].is_nan(), "invalid sample must be NaN, never 0");
                }
            }
        }
    }
    assert_eq!(p.index_of("RGH"), Some(0));
    let a = &c.analogs;
    assert_eq!(a.labels, alabels);
    assert_eq!(a.units, aunits);
    assert_eq!(a.rate_hz, 500.0);
    assert_eq!(a.samples_per_frame, 5);
    for (ci, ch) in channels.iter().enumerate() {
        let got = a.channel(ci);
        assert_eq!(got.len(), ch.len());
        for (g, w) in got.iter().zip(ch) {
            assert_eq!(*g, f32r(*w));
        }
    }
    let group: Vec<&Event> = c
        .events
        .iter()
        .filter(|e| e.source == EventSource::EventGroup)
        .collect();
    assert_eq!(group.len(), 2);
    assert_eq!(
        (group[0].label.as_str(), group[0].context.as_str()),
        ("Foot Strike", "Right")
    );
    assert_eq!(group[0].description, "heel contact");
    assert!((group[0].time - 1.2345).abs() < 1e-5);
    assert!((group[1].time - 61.5).abs() < 1e-5);
    let header: Vec<&Event> = c
        .events
        .iter()
        .filter(|e| e.source == EventSource::Header)
        .collect();
    assert_eq!(header.len(), 2);
    assert_eq!(header[0].label, "Foot");
    assert_eq!(
        c.parameters
            .get("subject", "mass")
            .and_then(|p| p.first_f64()),
        Some(30.0)
    );
    assert_eq!(
        c.parameters
            .get("SUBJECT", "NAME")
            .and_then(|p| p.as_string())
            .as_deref(),
        Some("boy")
    );
    assert!(c.warnings.is_empty());
    // Writing what was read gives the same bytes.
    let again = C3dWriter::new(p.rate_hz)
        .first_frame(p.first_frame)
        .points(
            p.labels.clone(),
            &p.units,
            (0..p.count())
                .map(|i| {
                    (0..frames)
                        .map(|f| p.position(i, f).unwrap_or([f64::NAN; 3]))
                        .collect()
                })
                .collect(),
        )
        .residuals((0..p.count()).map(|i| p.residual(i).to_vec()).collect())
        .point_scale(p.scale as f32)
        .descriptions(vec!["glenohumeral".into()])
        .analogs(
            a.rate_hz,
            a.labels.clone(),
            a.units.clone(),
            (0..a.count()).map(|i| a.channel(i).to_vec()).collect(),
        );
    let c2 = C3d::from_bytes(&again.write_to_vec().unwrap(), &strict()).unwrap();
    assert_eq!(c2.points.residual, c.points.residual);
    assert_eq!(c2.analogs.data, c.analogs.data);
}

#[test]
fn more_than_255_labels_use_continuation() {
    let n = 600;
    let frames = 3;
    let labels: Vec<String> = (0..n).map(|i| format!("M{i:04}")).collect();
    let data: Vec<Vec<[f64; 3]>> = (0..n).map(|i| vec![[i as f64, 1.0, 2.0]; frames]).collect();
    let alabels: Vec<String> = (0..300).map(|i| format!("EMG{i}")).collect();
    let chans = vec![vec![0.5; frames * 2]; 300];
    let bytes = C3dWriter::new(50.0)
        .points(labels.clone(), "m", data)
        .analogs(100.0, alabels.clone(), vec!["V".into(); 300], chans)
        .write_to_vec()
        .unwrap();
    let c = C3d::from_bytes(&bytes, &strict()).unwrap();
    assert_eq!(c.points.labels, labels);
    assert_eq!(c.analogs.labels, alabels);
    assert!(c.parameters.get("POINT", "LABELS3").is_some());
    assert!(c.parameters.get("ANALOG", "LABELS2").is_some());
    assert!(c.parameters.get("ANALOG", "SCALE2").is_some());
    assert_eq!(c.points.x(599)[2], 599.0);
    assert_eq!(c.analogs.channel(299)[5], 0.5);
}

#[test]
fn more_than_65535_frames() {
    let frames = 70_001;
    let m: Vec<[f64; 3]> = (0..frames).map(|f| [f as f64, 0.0, 1.0]).collect();
    let ch: Vec<f64> = (0..frames * 2).map(|s| s as f64).collect();
    let bytes = C3dWriter::new(1000.0)
        .points(vec!["A".into()], "mm", vec![m])
        .analogs(2000.0, vec!["X".into()], vec!["V".into()], vec![ch])
        .write_to_vec()
        .unwrap();
    let c = C3d::from_bytes(&bytes, &strict()).unwrap();
    assert_eq!(c.header.last_frame, 65535);
    assert_eq!(c.points.frame_count, frames);
    assert_eq!(c.points.x(0)[frames - 1], (frames - 1) as f64);
    assert_eq!(
        c.analogs.channel(0)[2 * frames - 1],
        (2 * frames - 1) as f64
    );
}

#[test]
fn atomic_write_to_path() {
    let d = armdyn_testkit::fresh_dir("c3d-atomic");
    let path = d.join("trial.c3d");
    let w = C3dWriter::new(100.0).points(vec!["A".into()], "mm", vec![vec![[1.0, 2.0, 3.0]; 10]]);
    w.write_to_path(&path).unwrap();
    let c = read_file(&path, &strict()).unwrap();
    assert_eq!(c.points.frame_count, 10);
    let names: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(names.len(), 1, "temporary file left behind: {names:?}");
    // Inconsistent input: an error naming the file, and the old file is untouched.
    let bad =
        C3dWriter::new(100.0).points(vec!["A".into(), "B".into()], "mm", vec![vec![[0.0; 3]; 10]]);
    let e = bad.write_to_path(&path).unwrap_err().to_string();
    assert!(e.contains("trial.c3d") && e.contains("labels"), "{e}");
    assert_eq!(read_file(&path, &strict()).unwrap().points.frame_count, 10);
    let bad_path = d.join("new.c3d");
    assert!(bad.write_to_path(&bad_path).is_err());
    assert!(!bad_path.exists());
    // Analog rate must be a multiple of the point rate.
    let e = C3dWriter::new(100.0)
        .frames(2)
        .analogs(
            150.0,
            vec!["X".into()],
            vec!["V".into()],
            vec![vec![0.0; 3]],
        )
        .write_to_vec()
        .unwrap_err()
        .to_string();
    assert!(e.contains("integer multiple"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// A point rate that is no frame rate (1e300 Hz stored infinity in the header and
/// POINT:RATE) is refused with the value and the range; the highest rate accepted writes and
/// reads back.
#[test]
fn absurd_rates_are_refused() {
    let one = |rate: f64| {
        C3dWriter::new(rate)
            .points(vec!["A".into()], "mm", vec![vec![[1.0, 2.0, 3.0]; 4]])
            .write_to_vec()
    };
    for (rate, shown) in [
        (1e300, "1e300"),
        (2e6, "2e6"),
        (f64::INFINITY, "inf"),
        (0.0, "0"),
        (-100.0, "-100"),
    ] {
        let e = one(rate).unwrap_err().to_string();
        assert!(
            e.contains(&format!("point rate {shown} Hz")) && e.contains("at most 1e6 Hz"),
            "{e}"
        );
    }
    let bytes = one(armdyn_c3d::MAX_POINT_RATE_HZ).unwrap();
    let c = armdyn_c3d::C3d::from_bytes(&bytes, &strict()).unwrap();
    assert_eq!(c.points.rate_hz, 1e6);
    assert_eq!(c.header.frame_rate, 1e6);
    // An analog rate past the header's 16-bit samples per frame.
    let e = C3dWriter::new(100.0)
        .frames(2)
        .analogs(
            1e300,
            vec!["X".into()],
            vec!["V".into()],
            vec![vec![0.0; 3]],
        )
        .write_to_vec()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("analog rate 1e300 Hz") && e.contains("65535"),
        "{e}"
    );
}

#[test]
fn rewrite_a_real_file() {
    let src = read_file(
        common::data("c3d-org-samples/sample01/Eb015pr.c3d"),
        &ReadOptions::default(),
    )
    .unwrap();
    let p = &src.points;
    let a = &src.analogs;
    let n = p.frame_count;
    let w = C3dWriter::new(p.rate_hz)
        .points(
            p.labels.clone(),
            &p.units,
            (0..p.count())
                .map(|i| {
                    (0..n)
                        .map(|f| p.position(i, f).unwrap_or([f64::NAN; 3]))
                        .collect()
                })
                .collect(),
        )
        .analogs(
            a.rate_hz,
            a.labels.clone(),
            a.units.clone(),
            (0..a.count()).map(|i| a.channel(i).to_vec()).collect(),
        );
    let c = C3d::from_bytes(&w.write_to_vec().unwrap(), &strict()).unwrap();
    for i in 0..p.count() {
        for f in 0..n {
            assert_eq!(c.points.position(i, f), p.position(i, f));
        }
    }
    for (x, y) in c.analogs.data.iter().zip(&a.data) {
        assert!((x - y).abs() <= 1e-6 * y.abs().max(1.0));
    }
}

#[test]
fn large_file_decodes_every_value_across_threads_and_chunks() {
    // 24 markers × 20 channels × 6000 frames ≈ 4.6 MB: several chunks, each split over threads.
    let (nm, nc, frames) = (24, 20, 6000);
    let value = |i: usize, f: usize, k: usize| (i * 20_000 + f * 3 + k) as f64 * 0.25;
    let data: Vec<Vec<[f64; 3]>> = (0..nm)
        .map(|i| {
            (0..frames)
                .map(|f| {
                    if (f + i) % 11 == 0 {
                        [f64::NAN; 3]
                    } else {
                        [value(i, f, 0), value(i, f, 1), value(i, f, 2)]
                    }
                })
                .collect()
        })
        .collect();
    let chans: Vec<Vec<f64>> = (0..nc)
        .map(|c| (0..frames * 2).map(|s| (c * 100_000 + s) as f64).collect())
        .collect();
    let d = armdyn_testkit::fresh_dir("c3d-large");
    let path = d.join("large.c3d");
    C3dWriter::new(100.0)
        .points((0..nm).map(|i| format!("M{i}")).collect(), "mm", data)
        .analogs(
            200.0,
            (0..nc).map(|c| format!("A{c}")).collect(),
            vec!["V".into(); nc],
            chans,
        )
        .write_to_path(&path)
        .unwrap();
    let from_file = read_file(&path, &strict()).unwrap();
    let from_bytes = C3d::from_bytes(&std::fs::read(&path).unwrap(), &strict()).unwrap();
    for c in [&from_file, &from_bytes] {
        let p = &c.points;
        for i in 0..nm {
            for f in 0..frames {
                match p.position(i, f) {
                    Some(x) => assert_eq!(
                        x,
                        [value(i, f, 0), value(i, f, 1), value(i, f, 2)],
                        "marker {i} frame {f}"
                    ),
                    None => assert_eq!((f + i) % 11, 0, "marker {i} frame {f} lost"),
                }
            }
        }
        for ch in 0..nc {
            for (s, v) in c.analogs.channel(ch).iter().enumerate() {
                assert_eq!(*v, (ch * 100_000 + s) as f64, "channel {ch} sample {s}");
            }
        }
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// The old temporary name (`.<name>.tmp-<pid>`) was predictable and opened with
/// `File::create`, which follows a planted link and truncates its target. The temporary file
/// is now fresh (`O_EXCL`, random name): the link's target is untouched.
#[cfg(unix)]
#[test]
fn a_planted_link_at_a_temporary_name_is_never_followed() {
    let d = armdyn_testkit::fresh_dir("c3d-planted");
    let victim = d.join("victim.txt");
    std::fs::write(&victim, "precious\n").unwrap();
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let old_name = format!(".trial.c3d.tmp-{}", std::process::id());
    std::os::unix::fs::symlink(&victim, out.join(&old_name)).unwrap();
    std::os::unix::fs::symlink(&victim, out.join("trial.c3d")).unwrap();
    let w = C3dWriter::new(100.0).points(vec!["A".into()], "mm", vec![vec![[1.0, 2.0, 3.0]; 10]]);
    w.write_to_path(out.join("trial.c3d")).unwrap();
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious\n");
    assert!(
        std::fs::symlink_metadata(out.join("trial.c3d"))
            .unwrap()
            .is_file()
    );
    assert_eq!(
        read_file(out.join("trial.c3d"), &strict())
            .unwrap()
            .points
            .frame_count,
        10
    );
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, vec![old_name, "trial.c3d".to_string()]);
}

//! The command line prints the library's `armdyn::Error` (issue 20): its one line, whole,
//! after `armdyn: error: `, for errors of each reader; the kind and location come from the
//! same typed error, so Python (which raises them) cannot say it otherwise.

use crate::common::armdyn;
use armdyn::{Error, ErrorKind};
use armdyn_testkit::{fresh_dir, s, shared_required, stderr};
use std::path::Path;

/// The one line the binary printed on stderr (no warnings come before it here).
fn printed(args: &[&str]) -> String {
    let o = armdyn(args);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    stderr(&o).trim_end().to_string()
}

fn line(e: &Error) -> String {
    format!(
        "armdyn: error: {}",
        armdyn::input::escape_control(&e.to_string())
    )
}

#[test]
fn the_command_line_prints_the_library_error_whole() {
    // A C3D parameter record past its block: the byte offset and the parameter.
    let c3d = shared_required().join("data/c3d-org-samples/sample18/bad_parameter_section.c3d");
    let e =
        Error::from(armdyn_c3d::read_file(&c3d, &armdyn_c3d::ReadOptions::default()).unwrap_err());
    assert_eq!(printed(&["c3d", s(&c3d)]), line(&e));
    assert_eq!(e.kind(), ErrorKind::C3d);
    assert_eq!(e.location().byte_offset, Some(5564));
    assert_eq!(e.location().parameter.as_deref(), Some("EVENT:LABELS"));
    assert_eq!(e.location().file.as_deref(), Some(c3d.as_path()));

    // A TRC value that is not a number: the line.
    let dir = fresh_dir("errors-cli-line");
    let trc = dir.join("bad.trc");
    std::fs::write(
        &trc,
        "PathFileType\t4\t(X/Y/Z)\tarm.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n\
         59.94\t59.94\t2\t1\tmm\nFrame#\tTime\tRAC\t\t\nx\t\tX1\tY1\tZ1\n\
         1\t0\t1\t2\t3\n2\t0.016683\t1\tabc\t3\n",
    )
    .unwrap();
    let e = Error::from(armdyn::kinematics::markers::MarkerData::read_trc(&trc, None).unwrap_err());
    assert_eq!(printed(&["c3d", s(&trc)]), line(&e));
    assert_eq!((e.kind(), e.location().line), (ErrorKind::Marker, Some(7)));

    // A subject file without a required key: the file and the TOML location as the key.
    let subject = dir.join("subject.toml");
    std::fs::write(&subject, "id = \"x\"\nmass_kg = 70\n").unwrap();
    let e = Error::from(armdyn::subject::SubjectFile::read(&subject).unwrap_err());
    let out = dir.join("out");
    assert_eq!(
        printed(&[
            "analyze",
            "--subject",
            s(&subject),
            "t.c3d",
            "--out",
            s(&out)
        ]),
        line(&e)
    );
    assert_eq!(e.kind(), ErrorKind::Config);
    assert_eq!(e.location().file.as_deref(), Some(subject.as_path()));
    assert!(
        e.location().key.is_some() && e.to_string().contains("height_m"),
        "{e}"
    );

    // A missing file named as the C3D: a file error with the OS's error number.
    let missing = dir.join("missing.c3d");
    let e = Error::from(
        armdyn_c3d::read_file(&missing, &armdyn_c3d::ReadOptions::default()).unwrap_err(),
    );
    assert_eq!(printed(&["c3d", s(&missing)]), line(&e));
    assert_eq!(
        (e.kind(), e.os_error()),
        (
            ErrorKind::File,
            std::fs::metadata(&missing).unwrap_err().raw_os_error()
        )
    );
    assert_eq!(e.location().file.as_deref(), Some(Path::new(&missing)));
    std::fs::remove_dir_all(&dir).unwrap();
}

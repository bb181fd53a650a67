//! The study's errors as [`armdyn::Error`]: the kind and location of the error inside (a
//! subject's analysis keeps its own, with the subject), the line of the study's.

use crate::StudyError;
use armdyn::error::{Error, ErrorKind, Location, one_line};

impl From<StudyError> for Error {
    fn from(e: StudyError) -> Self {
        let message = one_line(&e);
        match e {
            StudyError::Config(c) => Error::from(c),
            StudyError::Analyze { subject, source } => {
                let inner = Error::from(source);
                let location = inner.location().clone().with_subject(subject);
                inner.at(location).with_message(message)
            }
            StudyError::Trial { file, .. } => {
                Error::new(ErrorKind::Study, message).at(Location::default().with_file(file))
            }
            StudyError::Io { path, source } => Error::from(source)
                .at(Location::default().with_file(path))
                .with_message(message),
            StudyError::Figure { file, .. } => {
                Error::new(ErrorKind::Study, message).at(Location::default().with_file(file))
            }
            StudyError::Synth(s) => Error::from(s),
            StudyError::Simulation(s) => Error::from(s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn a_subjects_analysis_error_keeps_its_kind_and_location_with_the_subject() {
        let e = Error::from(StudyError::Analyze {
            subject: "P03".into(),
            source: armdyn::analyze::AnalyzeError::Sensor {
                file: "P03/t1.c3d".into(),
                message: "no channel Fx".into(),
            },
        });
        assert_eq!(e.kind(), ErrorKind::Sensor);
        assert_eq!(
            e.to_string(),
            "subject P03: P03/t1.c3d: sensor: no channel Fx"
        );
        assert_eq!(e.location().subject.as_deref(), Some("P03"));
        assert_eq!(e.location().file.as_deref(), Some(Path::new("P03/t1.c3d")));
        let t = Error::from(StudyError::Trial {
            file: "t2.c3d".into(),
            message: "no complete repetition".into(),
        });
        assert_eq!(
            (t.kind(), t.to_string().as_str()),
            (ErrorKind::Study, "t2.c3d: no complete repetition")
        );
    }
}

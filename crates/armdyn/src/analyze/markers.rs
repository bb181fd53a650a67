//! Markers stage: a dynamic trial read from its file — the points in metres (the file's own
//! unit, or the one stated where the file has none), the analog channels of a C3D or the
//! sensor's `[sensor.csv]` file — ready for cropping and tracking.

use super::AnalyzeError;
use super::calibration::SubjectModel;
use super::external_load::AnalogChannels;
use crate::kinematics::markers::{MarkerData, MarkerError};
use crate::subject::SubjectFile;
use std::path::Path;

/// Reads a dynamic trial (its labels are checked by the analysis that takes it, file or
/// in-memory alike): C3D (points, and the analog channels when the subject's sensor
/// takes them from the C3D; none otherwise), or TRC markers (with the sensor from
/// `[sensor.csv]` if any; a TRC has no analog channels).
pub fn read_trial(
    model: &SubjectModel,
    trial: &Path,
) -> Result<(MarkerData, AnalogChannels), AnalyzeError> {
    let (markers, analogs, _) = read_trial_files(&model.subject, trial)?;
    Ok((markers, analogs))
}

/// As [`read_trial`] for `subject`, before any check against a calibration, also returning
/// the C3D's parameter section (`None` for a TRC trial).
pub fn read_trial_files(
    subject: &SubjectFile,
    trial: &Path,
) -> Result<(MarkerData, AnalogChannels, Option<armdyn_c3d::Parameters>), AnalyzeError> {
    let units = subject.processing.point_units.as_deref();
    let csv_sensor = subject
        .sensor
        .as_ref()
        .and_then(|s| s.csv.as_ref().map(|c| (s, c)));
    let from_csv = |markers: &MarkerData| match csv_sensor {
        Some((s, c)) => AnalogChannels::from_csv(
            s,
            c,
            trial,
            markers.rate_hz,
            markers.frame_count(),
            subject.processing.lowpass_hz,
        )
        .map(Some),
        None => Ok(None),
    };
    if trial
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("trc"))
    {
        let markers = MarkerData::read(trial, units)?;
        let analogs = from_csv(&markers)?.unwrap_or_default();
        return Ok((markers, analogs, None));
    }
    // The analog samples are decoded only when the sensor is in the C3D.
    let opts = armdyn_c3d::ReadOptions::default();
    let mut c3d = if csv_sensor.is_some() || subject.sensor.is_none() {
        armdyn_c3d::read_file_points(trial, &opts)
    } else {
        armdyn_c3d::read_file(trial, &opts)
    }
    .map_err(MarkerError::from)?;
    // The points are moved out marker by marker: never two copies of them.
    let markers = MarkerData::take_from_c3d(&mut c3d, trial, units)?;
    let analogs = match from_csv(&markers)? {
        Some(a) => a,
        None => AnalogChannels::take_from_c3d(&mut c3d),
    };
    Ok((markers, analogs, Some(std::mem::take(&mut c3d.parameters))))
}

/// Refuses a dynamic trial in which a marker the analysis tracks (a calibrated segment's
/// marker, a sensor marker) names more than one marker: a duplicated label, or a `Subject:`
/// suffix shared by two labels. Duplicates the analysis does not use are the reader's
/// warnings.
pub(crate) fn check_labels(model: &SubjectModel, markers: &MarkerData) -> Result<(), MarkerError> {
    let segments = model.calibrations.iter().flat_map(|c| c.segments());
    let sensor = model
        .subject
        .sensor
        .as_ref()
        .and_then(|s| s.markers.as_ref())
        .into_iter()
        .flatten();
    markers.check_unambiguous(
        segments
            .flat_map(|s| s.markers.iter())
            .chain(sensor)
            .map(String::as_str),
        &model.subject.labels,
    )
}

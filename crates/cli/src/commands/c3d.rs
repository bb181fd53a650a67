//! `armdyn c3d`: what a C3D (or TRC) file holds.

use crate::print::*;
use std::path::Path;

pub(crate) fn c3d(
    file: &Path,
    json: bool,
    strict: bool,
    units: Option<String>,
    out: &mut String,
) -> Result<()> {
    if file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("trc"))
    {
        return trc(file, json, strict, units.as_deref(), out);
    }
    let opts = armdyn_c3d::ReadOptions {
        strict,
        point_units: units,
    };
    let c3d = armdyn_c3d::read_file(file, &opts)?;
    let summary = c3d.summary();
    if json {
        outln!(out, "{}", to_json(&summary)?);
    } else {
        outln!(out, "{}", file.display());
        outp!(out, "{summary}");
    }
    Ok(())
}

/// `armdyn c3d` on a TRC file: what it holds, as for a C3D (rate, frames, markers, units).
pub(crate) fn trc(
    file: &Path,
    json: bool,
    strict: bool,
    units: Option<&str>,
    out: &mut String,
) -> Result<()> {
    use armdyn::input::escape_control;
    let (m, stored) = armdyn::kinematics::markers::MarkerData::read_trc(file, units)?;
    if strict && let Some(w) = m.warnings.first() {
        return Err(armdyn::Error::new(
            armdyn::ErrorKind::Marker,
            format!("{}: strict mode: {}", file.display(), escape_control(w)),
        )
        .in_file(file));
    }
    let tl = m.timeline();
    let frames = tl.frames;
    if json {
        let summary = serde_json::json!({
            "format": "trc",
            "file": file.display().to_string(),
            "rate_hz": m.rate_hz,
            "frames": frames,
            "first_frame": m.first_frame,
            "duration_s": frames.saturating_sub(1) as f64 / m.rate_hz,
            "units": stored,
            "markers": m.labels,
            "warnings": m.warnings,
        });
        outln!(out, "{}", to_json(&summary)?);
        return Ok(());
    }
    outln!(out, "{}", file.display());
    outln!(
        out,
        "TRC file (not a C3D): point data only, no analog channels"
    );
    outln!(
        out,
        "points: {} markers at {} Hz, {frames} frames{}; units {}",
        m.labels.len(),
        tl.rate_text(),
        if frames > 0 {
            let s = tl.span(0, frames - 1);
            format!(
                ", numbered {}–{} ({:.3}–{:.3} s)",
                s.first, s.last, s.start_s, s.end_s
            )
        } else {
            String::new()
        },
        if stored.is_empty() {
            "not stated".to_string()
        } else {
            format!("'{}'", escape_control(&stored))
        }
    );
    let labels: Vec<String> = m.labels.iter().map(|l| escape_control(l)).collect();
    outln!(out, "labels: {}", labels.join(", "));
    if !m.warnings.is_empty() {
        outln!(out, "warnings:");
        for w in &m.warnings {
            outln!(out, "  {}", escape_control(w));
        }
    }
    Ok(())
}

//! `armdyn init` for Plug-in Gait's upper body (`plug-in-gait-upper`): the labels matched to
//! Vicon's marker names (after the `Subject:` prefix), the sides whose five arm markers are
//! all there, gravity from the PiG thorax, and the subject measurements from the trial's
//! `PROCESSING` group where it holds them (else left to fill in). The check poses the trial
//! as `analyze` will, with placeholder measurements for those still to fill in.

use super::{InitError, InitOptions, LabelEntry, Proposal, no_preset, strip_prefix};
use crate::analyze::plug_in_gait::{
    ARM_MARKERS, LABELLING_MARKERS, Measurement, THORAX_MARKERS, measurements,
};
use crate::kinematics::markers::MarkerData;
use crate::model::Side;
use crate::subject::SubjectFile;
use crate::subject::presets::Preset;
use std::path::Path;

/// Typical adult measurements (mm) that stand in, for the check only, for those still to
/// fill in: they move the joint centres by millimetres, never whether `analyze` accepts the
/// file.
const PLACEHOLDER_MM: [(Measurement, f64); 5] = [
    (Measurement::MarkerDiameter, 14.0),
    (Measurement::ShoulderOffset, 45.0),
    (Measurement::ElbowWidth, 70.0),
    (Measurement::WristWidth, 50.0),
    (Measurement::HandThickness, 25.0),
];

/// The label of canonical marker `name`: one whose part after a `Subject:` prefix is it,
/// case-insensitively.
fn label_of<'a>(markers: &'a MarkerData, name: &str) -> Option<&'a str> {
    markers
        .labels
        .iter()
        .find(|l| strip_prefix(l).eq_ignore_ascii_case(name))
        .map(String::as_str)
}

/// The proposal for a Plug-in Gait recording.
pub(super) fn propose(
    opts: &InitOptions,
    markers: &MarkerData,
    processing: Option<&armdyn_c3d::Parameters>,
    mut subject: SubjectFile,
    mut p: Proposal,
    subject_path: &Path,
) -> Result<Proposal, InitError> {
    let path = &opts.static_trial;
    if let Some(first) = opts.probing.first() {
        return Err(InitError::Probing {
            file: first.clone(),
            message: "probing trials give landmarks for the isb-clusters model; Plug-in Gait builds its joint centres from its own markers".into(),
        });
    }
    let missing_thorax: Vec<&str> = THORAX_MARKERS
        .into_iter()
        .filter(|m| label_of(markers, m).is_none())
        .collect();
    let arm_missing = |side: Side| -> Vec<String> {
        let s = if side == Side::Right { "R" } else { "L" };
        ARM_MARKERS
            .iter()
            .map(|m| format!("{s}{m}"))
            .filter(|m| label_of(markers, m).is_none())
            .collect()
    };
    let sides: Vec<Side> = [Side::Right, Side::Left]
        .into_iter()
        .filter(|s| arm_missing(*s).is_empty())
        .collect();
    if !missing_thorax.is_empty() || sides.is_empty() {
        let mut missing: Vec<String> = missing_thorax.iter().map(|s| s.to_string()).collect();
        if sides.is_empty() {
            let (r, l) = (arm_missing(Side::Right), arm_missing(Side::Left));
            missing.extend(if r.len() <= l.len() { r } else { l });
        }
        return Err(no_preset(
            path,
            format!(
                "preset plug-in-gait-upper needs the thorax markers {} and, per arm, R/L + {}; missing: {}; the labels are {}",
                THORAX_MARKERS.join(" "),
                ARM_MARKERS.join(" "),
                missing.join(", "),
                markers.labels.join(", ")
            ),
        ));
    }
    for side in [Side::Right, Side::Left] {
        let m = arm_missing(side);
        if !sides.contains(&side) && m.len() < ARM_MARKERS.len() {
            p.notes.push(format!(
                "side {side} left out: its markers {} are missing",
                m.join(", ")
            ));
        }
    }
    subject.preset = Some(Preset::PlugInGaitUpper);
    subject.sides = sides.clone();
    // Labels that are the canonical name (after a subject prefix) need no entry; others do.
    let mut names: Vec<String> = THORAX_MARKERS.iter().map(|s| s.to_string()).collect();
    names.push("RBAK".into());
    for side in &sides {
        let s = if *side == Side::Right { "R" } else { "L" };
        names.extend(
            ARM_MARKERS
                .iter()
                .chain(&LABELLING_MARKERS)
                .map(|m| format!("{s}{m}")),
        );
    }
    let mut found = Vec::new();
    for name in &names {
        if let Some(label) = label_of(markers, name) {
            found.push(name.clone());
            if strip_prefix(label) != name {
                p.labels.push(LabelEntry {
                    canonical: name.clone(),
                    label: label.to_string(),
                    note: None,
                });
            }
        }
    }
    subject.labels = p
        .labels
        .iter()
        .map(|e| (e.canonical.clone(), e.label.clone()))
        .collect();
    p.notes.push(format!(
        "preset plug-in-gait-upper: the labels are Plug-in Gait's upper body ({}); each frame's joint centres come from these markers and the subject measurements (conventions §2.2); analyse the trials without --static",
        found.join(" ")
    ));
    // Gravity: the PiG thorax's long axis, mid(STRN, T10) → mid(CLAV, C7), in the mean pose.
    let mean = |m: &str| {
        let l = label_of(markers, m)?;
        markers.mean(markers.labels.iter().position(|x| x == l)?)
    };
    if let (Some(clav), Some(c7), Some(strn), Some(t10)) =
        (mean("CLAV"), mean("C7"), mean("STRN"), mean("T10"))
        && let Some(up) = ((clav + c7) / 2.0 - (strn + t10) / 2.0).try_normalize(1e-9)
    {
        subject.gravity = super::thorax_gravity(&up, markers, &mut p);
    }
    // Measurements: the trial's PROCESSING values, else to fill in.
    let mut check = subject.clone();
    let mut cfg = crate::analyze::plug_in_gait::PlugInGaitConfig::default();
    for (m, side) in measurements(&sides) {
        // The reference's own `'static` key, which the rendered file lists.
        let key = m.key(side);
        let Some(k) = super::KEYS.iter().find(|k| k.key == key) else {
            continue;
        };
        let given = processing.and_then(|pr| m.from_processing(pr, side));
        let placeholder = PLACEHOLDER_MM
            .iter()
            .find(|(p, _)| *p == m)
            .map_or(0.0, |(_, v)| *v);
        let value = given.as_ref().map_or(placeholder, |(_, v)| *v);
        match given {
            Some((name, v)) => {
                p.notes
                    .push(format!("{} = {v} mm: the trial's PROCESSING:{name}", k.key));
                p.plug_in_gait.push((k.key, Some(v)));
            }
            None => p.plug_in_gait.push((k.key, None)),
        }
        *cfg.slot_mut(m, side) = Some(value);
    }
    check.plug_in_gait = Some(cfg);
    let placeholders: Vec<&str> = p
        .plug_in_gait
        .iter()
        .filter(|(_, v)| v.is_none())
        .map(|(k, _)| *k)
        .collect();
    if !placeholders.is_empty() {
        p.notes.push(format!(
            "the check below posed the trial with typical adult measurements in place of those to fill in ({}: {}): its lengths move with the real ones",
            placeholders.join(", "),
            PLACEHOLDER_MM
                .iter()
                .map(|(m, v)| format!("{} {v}", m.vicon_name()))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    p.check = crate::analyze::poses::pose_subject(&check, subject_path, path)
        .map(|m| p.warnings.extend(m.warnings))
        .map_err(|e| e.to_string());
    subject.plug_in_gait = Some(Default::default());
    p.subject = subject;
    Ok(p)
}

//! The `[labels]` map of the isb-clusters model ([`isb_labels`]): per label what it names
//! (its roles), the sides it gives, the canonical names found and missing. Its steps: the
//! labels' roles and sides ([`Labelling::new`]), the thorax ([`Labelling::thorax`]), each arm
//! ([`Labelling::arm`]), the labels left over ([`Labelling::leftovers`]).

use super::{
    InitError, LabelEntry, Probed, Proposal, Rank, Sides, Target, landmark_name, no_preset,
    plug_in_gait, recognise_all, side_from_position, strip_prefix, thorax_axes,
};
use crate::kinematics::SegmentKind;
use crate::kinematics::calibration::{MAX_CLUSTER_MARKERS, canonical, side_letter};
use crate::kinematics::markers::MarkerData;
use crate::model::Side;
use crate::subject::marker_sets::MarkerSet;
use crate::warning::{Warning, WarningKind};
use nalgebra::Vector3;
use std::collections::BTreeMap;

/// A label's landmark role is taken (bit of [`Labelling::used`]).
const LANDMARK: u8 = 1;
/// A label's tracking-marker role is taken.
const TRACKING: u8 = 2;

/// The thorax landmarks.
const THORAX: [&str; 4] = ["IJ", "PX", "C7", "T8"];

/// An arm's landmarks, without the side letter.
const ARM: [&str; 11] = [
    "SC", "AC", "GH", "SHA", "SHP", "EL", "EM", "RS", "US", "MH2", "MH5",
];

/// The label map of the isb-clusters model: per label what it names, the sides, the canonical
/// names found and missing (in `p`'s labels, notes, warnings and open questions).
/// Returns the sides and the static thorax's upward axis (when its four landmarks are found).
pub(super) fn isb_labels(
    markers: &MarkerData,
    p: &mut Proposal,
    probed: &Probed,
    user: Option<&MarkerSet>,
) -> Result<Sides, InitError> {
    let (mut l, thorax) = Labelling::new(markers, probed, user, p);
    l.thorax(p);
    let mut sides = Vec::new();
    let mut report = Vec::new();
    for side in [Side::Right, Side::Left] {
        if l.arm(side, p, &mut report) {
            sides.push(side);
        }
    }
    p.notes.extend(report);
    l.leftovers(p);
    p.labels = l.entries;
    if sides.is_empty() {
        return Err(no_arm(markers, p));
    }
    Ok((sides, thorax.map(|t| t.0)))
}

/// The labels of a static trial as they are assigned: their roles, and those taken so far.
struct Labelling<'a> {
    markers: &'a MarkerData,
    probed: &'a Probed,
    /// The labels without their subject prefix.
    bare: Vec<&'a str>,
    /// Per role of a label (a label may play two: a landmark and a tracking marker): its
    /// index, target, side (`None`: not in the label) and rank.
    found: Vec<(usize, Target, Option<Side>, Rank)>,
    /// The side of the labels without a side mark, from their position.
    geometric: Option<Side>,
    /// Per label, the roles taken: LANDMARK, TRACKING.
    used: Vec<u8>,
    /// The `[labels]` entries so far.
    entries: Vec<LabelEntry>,
}

/// The static thorax's upward, rightward and third axes, as [`thorax_axes`] gives them.
type ThoraxAxes = Option<(Vector3<f64>, Vector3<f64>, Vector3<f64>)>;

/// An arm's landmarks (without the side letter) → their static marker (`None`: probed).
type Landmarks = BTreeMap<&'static str, Option<usize>>;

impl<'a> Labelling<'a> {
    /// Every label's roles, and the side of those without a side mark from their position
    /// (with the static thorax's axes, also returned).
    fn new(
        markers: &'a MarkerData,
        probed: &'a Probed,
        user: Option<&MarkerSet>,
        p: &mut Proposal,
    ) -> (Self, ThoraxAxes) {
        let found: Vec<(usize, Target, Option<Side>, Rank)> = (0..markers.labels.len())
            .flat_map(|i| {
                recognise_all(&markers.labels[i], user)
                    .into_iter()
                    .map(move |(t, s, r)| (i, t, s, r))
            })
            .collect();
        // Labels without a side mark take the side their position gives.
        let unsided: Vec<usize> = found
            .iter()
            .filter(|(_, t, s, _)| s.is_none() && !matches!(t, Target::Thorax(_)))
            .filter(|(_, t, _, _)| *t != Target::Cluster(SegmentKind::Thorax))
            .map(|(i, ..)| *i)
            .collect();
        let thorax = thorax_axes(markers, &found);
        let geometric =
            (!unsided.is_empty()).then(|| side_from_position(markers, thorax, &unsided, p));
        let l = Labelling {
            markers,
            probed,
            bare: markers.labels.iter().map(|l| strip_prefix(l)).collect(),
            found,
            geometric,
            used: vec![0; markers.labels.len()],
            entries: Vec::new(),
        };
        (l, thorax)
    }

    /// Label `i` as the file writes it: without its subject prefix where that names one
    /// marker.
    fn written(&self, i: usize) -> String {
        let bare = &self.bare;
        if bare.iter().filter(|b| **b == bare[i]).count() == 1 {
            bare[i].to_string()
        } else {
            self.markers.labels[i].clone()
        }
    }

    fn side_of(&self, s: Option<Side>) -> Option<Side> {
        s.or(self.geometric)
    }

    /// The label that is landmark `name` (`want`: its target and side), its landmark role
    /// taken: the best-ranked one, none (said in a warning) when several tie.
    fn pick(
        &mut self,
        name: &str,
        want: impl Fn(&Target, Option<Side>) -> bool,
        p: &mut Proposal,
    ) -> Option<(usize, Rank)> {
        let mut c: Vec<(usize, Rank)> = self
            .found
            .iter()
            .filter(|(i, t, s, _)| self.used[*i] & LANDMARK == 0 && want(t, self.side_of(*s)))
            .map(|(i, _, _, r)| (*i, *r))
            .collect();
        c.sort_by_key(|(_, r)| *r);
        let best = c.first().copied()?;
        let ties: Vec<String> = c
            .iter()
            .filter(|(_, r)| *r == best.1)
            .map(|(i, _)| format!("'{}'", self.markers.labels[*i]))
            .collect();
        if ties.len() > 1 {
            p.warnings.push(Warning::new(
                WarningKind::Labels,
                format!(
                    "{name}: the labels {} could each be it; none is mapped: add {name} = \"…\" to [labels]",
                    ties.join(", ")
                ),
            ));
            return None;
        }
        self.used[best.0] |= LANDMARK;
        Some(best)
    }

    /// The entry of landmark `canonical` for the label `found` picked; the label's index.
    fn landmark(&mut self, canonical: String, found: Option<(usize, Rank)>) -> Option<usize> {
        let (i, rank) = found?;
        let label = self.written(i);
        let note = (rank > 0).then(|| format!("'{label}' stands in for {canonical}"));
        // A label that is the canonical name itself is found without a map.
        if label != canonical || note.is_some() {
            self.entries.push(LabelEntry {
                canonical,
                label,
                note,
            });
        }
        Some(i)
    }

    /// A landmark that is probed takes no static marker: the marker that would be it is noted.
    fn probed_instead(&self, name: &str, f: Option<(usize, Rank)>, p: &mut Proposal) {
        if let Some((i, _)) = f {
            p.notes.push(format!(
                "'{}' would be {name}, which is probed instead: not used",
                self.markers.labels[i]
            ));
        }
    }

    /// The cluster markers of `side`'s `kind` segment (their tracking role taken), numbered;
    /// their count.
    fn cluster(&mut self, side: Side, kind: SegmentKind) -> usize {
        let members: Vec<usize> = self
            .found
            .iter()
            .filter(|(i, t, s, _)| {
                self.used[*i] & TRACKING == 0
                    && *t == Target::Cluster(kind)
                    && (kind == SegmentKind::Thorax || self.side_of(*s) == Some(side))
            })
            .map(|(i, ..)| *i)
            .take(MAX_CLUSTER_MARKERS)
            .collect();
        // Labels already in canonical form keep their number.
        let name = |k: usize| canonical(side, kind, &format!("{}{k}", kind.cluster_prefix()));
        let own: Vec<usize> = (1..=MAX_CLUSTER_MARKERS)
            .filter(|k| members.iter().any(|i| self.written(*i) == name(*k)))
            .collect();
        let mut free = (1..=MAX_CLUSTER_MARKERS).filter(|k| !own.contains(k));
        for &i in &members {
            self.used[i] |= TRACKING;
            if own.iter().any(|k| self.written(i) == name(*k)) {
                continue;
            }
            if let Some(k) = free.next() {
                self.entries.push(LabelEntry {
                    canonical: name(k),
                    label: self.written(i),
                    note: None,
                });
            }
        }
        members.len()
    }

    /// Thorax landmarks and cluster; the missing landmarks in a warning and as open
    /// questions.
    fn thorax(&mut self, p: &mut Proposal) {
        let mut thorax_found = Vec::new();
        for name in THORAX {
            let f = self.pick(name, |t, _| *t == Target::Thorax(name), p);
            if self.probed.names.contains(name) {
                self.probed_instead(name, f, p);
                thorax_found.push(name);
                continue;
            }
            if self.landmark(name.to_string(), f).is_some() {
                thorax_found.push(name);
            }
        }
        let th = self.cluster(Side::Right, SegmentKind::Thorax);
        if thorax_found.len() == 4 {
            return;
        }
        let missing: Vec<&str> = THORAX
            .into_iter()
            .filter(|n| !thorax_found.contains(n))
            .collect();
        let acromia = missing.iter().all(|n| ["PX", "T8"].contains(n));
        p.warnings.push(Warning::new(
            WarningKind::Calibration,
            format!(
                "thorax: {} not found among the labels{}: {}",
                missing.join(", "),
                if th > 0 { format!(" ({th} cluster markers found)") } else { String::new() },
                if acromia {
                    "the thorax is then defined from IJ, C7 and the two acromia (AC, or the shoulder centres) where both arms have them, its axial rotation from the acromia; else there is no thorax (no shoulder angles relative to it)"
                } else {
                    "without IJ and C7 (with PX and T8, or with both acromia) there is no thorax (no shoulder angles relative to it)"
                }
            ),
        ));
        for n in &missing {
            p.open.push((
                n.to_string(),
                format!(
                    "{}: no label of the static trial is it{}",
                    landmark_name(n),
                    if acromia {
                        " (without PX and T8 the thorax is IJ, C7 and the acromia)"
                    } else {
                        ""
                    }
                ),
            ));
        }
    }

    /// `side`'s landmarks → their static marker (`None`: probed), and whether they give the
    /// shoulder centre (GH, or SHA and SHP); an acromion marker stands in for one that they
    /// do not give.
    fn arm_landmarks(&mut self, side: Side, p: &mut Proposal) -> (Landmarks, bool) {
        let letter = side_letter(side);
        let mut have = BTreeMap::new();
        for name in ARM {
            let cname = format!("{letter}{name}");
            let f = self.pick(&cname, |t, s| *t == Target::Arm(name) && s == Some(side), p);
            if self.probed.names.contains(&cname) {
                self.probed_instead(&cname, f, p);
                have.insert(name, None);
                continue;
            }
            if let Some(i) = self.landmark(cname, f) {
                have.insert(name, Some(i));
            }
        }
        let shoulder =
            have.contains_key("GH") || (have.contains_key("SHA") && have.contains_key("SHP"));
        if !shoulder && let Some(&Some(i)) = have.get("AC") {
            let label = self.written(i);
            // One label cannot be two keys: the shoulder centre matters more than the
            // clavicle's AC.
            self.entries
                .retain(|e| e.canonical != format!("{letter}AC"));
            self.entries.push(LabelEntry {
                canonical: format!("{letter}GH"),
                label: label.clone(),
                note: Some(format!(
                    "the acromion marker '{label}' stands in for the shoulder centre (a few cm above it: shoulder_centre = \"score\" with a functional trial is better)"
                )),
            });
            have.insert("GH", Some(i));
        }
        (have, shoulder)
    }

    /// One arm: its landmarks and clusters, what is missing (open questions, a warning) and
    /// a line of `report`. Whether the arm is analysed (a shoulder centre and both
    /// epicondyles).
    fn arm(&mut self, side: Side, p: &mut Proposal, report: &mut Vec<String>) -> bool {
        let letter = side_letter(side);
        let (have, shoulder) = self.arm_landmarks(side, p);
        let counts: Vec<(SegmentKind, usize)> = [
            SegmentKind::Clavicle,
            SegmentKind::UpperArm,
            SegmentKind::Forearm,
            SegmentKind::Hand,
        ]
        .into_iter()
        .map(|k| (k, self.cluster(side, k)))
        .collect();
        let arm = shoulder || have.contains_key("GH");
        let elbow = have.contains_key("EL") && have.contains_key("EM");
        if !arm && !elbow && counts.iter().all(|(_, n)| *n == 0) {
            return false;
        }
        let missing: Vec<String> = ["GH", "EL", "EM", "RS", "US", "MH2", "MH5"]
            .into_iter()
            .filter(|n| !have.contains_key(n))
            .filter(|n| *n != "GH" || !shoulder)
            .map(|n| format!("{letter}{n}"))
            .collect();
        p.open_sides.push(side);
        for n in &missing {
            p.open.push((
                n.clone(),
                format!(
                    "{side} {}: no label of the static trial is it",
                    landmark_name(&n[1..])
                ),
            ));
        }
        let few: Vec<String> = counts
            .iter()
            .filter(|(k, n)| *n < 3 && *k != SegmentKind::Clavicle)
            .map(|(k, n)| format!("{} {n}", k.name()))
            .collect();
        report.push(format!(
            "{side} arm: landmarks {}; cluster markers {}{}",
            ARM.iter()
                .filter_map(|n| have.get(n).map(|i| if i.is_some() {
                    n.to_string()
                } else {
                    format!("{n} (probed)")
                }))
                .collect::<Vec<_>>()
                .join(" "),
            counts
                .iter()
                .map(|(k, n)| format!("{} {n}", k.name()))
                .collect::<Vec<_>>()
                .join(", "),
            if missing.is_empty() {
                String::new()
            } else {
                format!("; not found: {}", missing.join(" "))
            }
        ));
        if !missing.is_empty() || !few.is_empty() {
            p.warnings.push(Warning::new(
                WarningKind::Labels,
                format!(
                    "{side} arm: {}{}{}",
                    if missing.is_empty() { String::new() } else { format!("{} not found among the labels", missing.join(", ")) },
                    if missing.is_empty() || few.is_empty() { "" } else { "; " },
                    if few.is_empty() { String::new() } else { format!("fewer than 3 cluster markers ({}): such a segment is tracked by its landmarks, or not at all", few.join(", ")) }
                ),
            ));
        }
        arm && elbow
    }

    /// The labels no role took: the probe's markers, and those not in the model, noted.
    fn leftovers(&self, p: &mut Proposal) {
        let labels = &self.markers.labels;
        let probe_markers: Vec<&str> = (0..labels.len())
            .filter(|i| {
                self.used[*i] == 0
                    && self
                        .probed
                        .probe_labels
                        .iter()
                        .any(|l| l == strip_prefix(&labels[*i]))
            })
            .map(|i| labels[i].as_str())
            .collect();
        if !probe_markers.is_empty() {
            p.notes.push(format!(
                "the probe's markers (not used in the static trial): {}",
                probe_markers.join(", ")
            ));
        }
        let unknown: Vec<&str> = (0..labels.len())
            .filter(|i| self.used[*i] == 0 && !probe_markers.contains(&labels[*i].as_str()))
            .map(|i| labels[i].as_str())
            .collect();
        if !unknown.is_empty() {
            p.notes.push(format!(
                "not in the model (left out): {}",
                unknown.join(", ")
            ));
        }
    }
}

/// No arm of the model among the labels: Plug-in Gait's named where the labels are its, else
/// what each arm needs, the warnings so far and the labels.
fn no_arm(markers: &MarkerData, p: &Proposal) -> InitError {
    if let Some(pig) = plug_in_gait(markers) {
        return no_preset(&markers.source, pig);
    }
    no_preset(
        &markers.source,
        format!(
            "no arm of the isb-clusters model is found: each needs a shoulder centre (GH, SHA and SHP, or an acromion marker) and the epicondyles EL and EM{}; the labels are {} (and no Theia3D ROTATION poses); name them in [labels] of a subject file by hand (`armdyn help subject`)",
            if p.warnings.is_empty() {
                String::new()
            } else {
                format!(
                    " ({})",
                    p.warnings
                        .iter()
                        .map(|w| w.message.clone())
                        .collect::<Vec<_>>()
                        .join("; ")
                )
            },
            markers.labels.join(", ")
        ),
    )
}

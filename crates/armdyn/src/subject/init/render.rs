//! The annotated subject file [`Proposal::render`] writes: a [`toml_edit`] document of the
//! proposed keys and tables, the comments (each key's meaning, unit and default, the keys and
//! tables left commented out, the notes of how init decided) held as the decor of the item
//! that follows them. The crate quotes and escapes the values; the floats keep Rust's shortest
//! round-trip form (`1e-7`), as [`num`] writes them in the notes.

use super::{KEYS, KeyDoc, Proposal, num};
use crate::model::Side;
use std::collections::BTreeMap;
use toml_edit::{DocumentMut, Item, Table, Value};

/// Tables whose mere presence changes the analysis stay commented out unless a key of theirs
/// is set; these are always open.
const ALWAYS_OPEN: [&str; 2] = ["processing", "static"];

/// A document being written: the comment lines not yet attached to an item wait in `pending`.
struct Draft {
    doc: DocumentMut,
    pending: String,
    /// Tables opened so far (the order of their headers).
    tables: isize,
}

impl Draft {
    /// A comment (or blank) line above the next item.
    fn line(&mut self, text: &str) {
        self.pending.push_str(text);
        self.pending.push('\n');
    }

    /// The table at the dotted `path` (`""`: the root), created implicit where absent.
    fn table(&mut self, path: &str) -> &mut Table {
        let mut t = self.doc.as_table_mut();
        for part in path.split('.').filter(|p| !p.is_empty()) {
            t = t
                .entry(part)
                .or_insert_with(|| {
                    let mut new = Table::new();
                    new.set_implicit(true);
                    Item::Table(new)
                })
                .as_table_mut()
                .unwrap_or_else(|| unreachable!("[{path}] is a table"));
        }
        t
    }

    /// Opens `[path]`: its header written after the pending lines.
    fn open(&mut self, path: &str) {
        let prefix = std::mem::take(&mut self.pending);
        self.tables += 1;
        let position = self.tables;
        let t = self.table(path);
        t.set_implicit(false);
        t.set_position(Some(position));
        t.decor_mut().set_prefix(prefix);
    }

    /// `name = value` in table `path` after the pending lines, `comment` (`  # …`) after it.
    fn key(&mut self, path: &str, name: &str, mut value: Value, comment: Option<&str>) {
        let prefix = std::mem::take(&mut self.pending);
        if let Some(c) = comment {
            value.decor_mut().set_suffix(c);
        }
        let t = self.table(path);
        t.insert(name, Item::Value(value));
        if let Some(mut k) = t.key_mut(name) {
            k.leaf_decor_mut().set_prefix(prefix);
        }
    }

    /// The text, the lines left pending at its end.
    fn finish(mut self) -> String {
        let trailing = std::mem::take(&mut self.pending);
        self.doc.set_trailing(trailing);
        self.doc.to_string()
    }
}

/// A float as [`num`] writes it (toml_edit alone would write `1e-7` as `0.0000001`).
fn float(v: f64) -> Value {
    num(v).parse().unwrap_or_else(|_| Value::from(v))
}

fn floats(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|x| float(*x)).collect())
}

fn strings<S: AsRef<str>>(v: &[S]) -> Value {
    Value::Array(v.iter().map(|x| x.as_ref()).collect())
}

impl Proposal {
    /// The annotated subject file: the proposed keys set, every other key of [`KEYS`]
    /// commented out at its default (or an example), each with its meaning, unit and default.
    pub fn render(&self) -> String {
        let mut d = Draft {
            doc: DocumentMut::new(),
            pending: String::new(),
            tables: 0,
        };
        self.head(&mut d);
        let active = self.active();
        let proposed = self.proposed();
        let mut table = "";
        for k in KEYS {
            let t = k.key.rsplit_once('.').map_or("", |(t, _)| t);
            // Top-level keys come first (KEYS is in the file's order): no header for them.
            if t != table && !t.is_empty() {
                table = t;
                let open = ALWAYS_OPEN.contains(&t)
                    || active
                        .keys()
                        .any(|a| a.rsplit_once('.').is_some_and(|(x, _)| x == t))
                    || (t == "labels" && !self.labels.is_empty())
                    || (t == "plug_in_gait" && !self.plug_in_gait.is_empty())
                    || (t == "probing.landmarks" && !self.probed.is_empty());
                self.header(&mut d, t, open);
            }
            doc_line(&mut d, k);
            if t == "labels" {
                self.label_entries(&mut d);
            } else if t == "probing.landmarks"
                && (!self.probed.is_empty() || !self.probing_left_out.is_empty())
            {
                self.probed_entries(&mut d);
            } else {
                self.entry(&mut d, k, t, &active, &proposed);
            }
        }
        d.finish()
    }

    /// The file's head: what wrote it, what to fill in, the check's refusal, the notes.
    fn head(&self, d: &mut Draft) {
        d.line(&format!(
            "# Subject file proposed by `armdyn init` (armdyn {}) from {}.",
            env!("CARGO_PKG_VERSION"),
            self.static_trial.display()
        ));
        d.line("# Every key is listed with its type and unit, its default and what it does; a key");
        d.line("# commented out takes its default. Reference: `armdyn help subject`.");
        if !self.missing_body().is_empty() {
            d.line(&format!(
                "# FILL IN before analysing: {} (the lines marked FILL_IN below).",
                self.missing_body().join(", ")
            ));
        }
        if let Err(e) = &self.check {
            d.line("# analyze REFUSES this file as it stands:");
            for l in wrap(e, 86) {
                d.line(&format!("#   {l}"));
            }
        }
        d.line("#");
        d.line("# How armdyn init decided:");
        let warnings = self
            .warnings
            .iter()
            .map(|w| format!("warning ({}): {}", w.kind.name(), w.message));
        for n in self.notes.iter().cloned().chain(warnings) {
            for (k, l) in wrap(&n, 86).into_iter().enumerate() {
                d.line(&format!("#{}{l}", if k == 0 { " - " } else { "   " }));
            }
        }
        d.line("");
    }

    /// The keys set, by their path in [`KEYS`].
    fn active(&self) -> BTreeMap<&'static str, Value> {
        let s = &self.subject;
        let mut active = BTreeMap::new();
        active.insert("id", Value::from(&s.id));
        for (key, given, value) in [
            ("mass_kg", self.body_given[0], float(s.mass_kg)),
            ("height_m", self.body_given[1], float(s.height_m)),
            ("sex", self.body_given[2], Value::from(s.sex.to_string())),
        ] {
            if given {
                active.insert(key, value);
            }
        }
        let sides: Vec<String> = s.sides.iter().map(ToString::to_string).collect();
        active.insert("sides", strings(&sides));
        active.insert("gravity", floats(&s.gravity));
        if let Some(p) = s.preset {
            active.insert("preset", Value::from(p.name()));
        }
        if let Some(m) = &s.marker_set {
            active.insert("marker_set.name", Value::from(&m.name));
            if let Some(t) = &m.title {
                active.insert("marker_set.title", Value::from(t));
            }
            active.insert("marker_set.marker", m.inline_markers());
        }
        if let Some(probe) = s.probing.as_ref().and_then(|p| p.probe.as_ref()) {
            active.insert("probing.probe", Value::from(probe));
        }
        if let Some(u) = &s.processing.point_units {
            active.insert("processing.point_units", Value::from(u));
        }
        if let Some(frames) = s.static_pose.frames {
            let frames = frames.map(|f| i64::try_from(f).unwrap_or(i64::MAX));
            active.insert("static.frames", Value::Array(frames.into_iter().collect()));
        } else if s.static_pose.window_s != 1.0 {
            active.insert("static.window_s", float(s.static_pose.window_s));
        }
        active
    }

    /// The `[sensor]` keys proposed (written commented out), by their path in [`KEYS`].
    fn proposed(&self) -> BTreeMap<&'static str, Value> {
        let mut proposed = BTreeMap::new();
        let Some(sensor) = &self.sensor else {
            return proposed;
        };
        proposed.insert("sensor.channels", strings(&sensor.channels));
        let side = self.subject.sides.first().copied().unwrap_or(Side::Right);
        proposed.insert("sensor.side", Value::from(side.to_string()));
        match &sensor.plate {
            // A plate is fixed in the lab, and measures what the hand applies to it.
            Some(plate) => {
                let rows = plate.rotation.iter().map(|r| floats(r));
                proposed.insert("sensor.rotation", Value::Array(rows.collect()));
                proposed.insert("sensor.origin_m", floats(&plate.origin_m));
                proposed.insert("sensor.reports", Value::from("force_by_hand"));
            }
            None => {
                proposed.insert("sensor.origin", Value::from(format!("{side}_hand")));
            }
        }
        proposed
    }

    /// The header of table `t`, commented out unless `open`.
    fn header(&self, d: &mut Draft, t: &str, open: bool) {
        d.line("");
        // The sensor proposal's note belongs above its own table only.
        let sensor = if t == "sensor" {
            self.sensor.as_ref()
        } else {
            None
        };
        match sensor.map(|s| s.plate.as_ref()) {
            Some(Some(plate)) => d.line(&format!(
                "# Proposed from force platform {} (not in the floor): its channels, and its axes and origin from FORCE_PLATFORM:CORNERS and ORIGIN; check the side, then uncomment.",
                plate.number
            )),
            Some(None) => d.line(
                "# Proposed from the analog channels: state the sensor's rotation (FILL_IN) and origin, then uncomment.",
            ),
            None => {}
        }
        if open {
            d.open(t);
        } else if t.starts_with("segments.") {
            d.line("# [segments.r_hand]");
        } else {
            d.line(&format!("# [{t}]"));
        }
    }

    /// The `[labels]` entries (a refused proposal's open questions first, as `FILL_IN`).
    fn label_entries(&self, d: &mut Draft) {
        if self.check.is_err() {
            for (name, why) in &self.open {
                d.line(&format!("# {name} = FILL_IN  # {why}"));
            }
        }
        for e in &self.labels {
            let note = e.note.as_ref().map(|n| format!("  # {n}"));
            d.key(
                "labels",
                &e.canonical,
                Value::from(&e.label),
                note.as_deref(),
            );
        }
    }

    /// The `[probing.landmarks]` entries, each after its trial and why, then the trials left
    /// out.
    fn probed_entries(&self, d: &mut Draft) {
        for e in &self.probed {
            for l in wrap(&format!("{}: {}", e.trial.display(), e.note), 88) {
                d.line(&format!("# {l}"));
            }
            d.key(
                "probing.landmarks",
                &e.canonical,
                Value::from(&e.written),
                None,
            );
        }
        for l in &self.probing_left_out {
            let why = format!("not used: {}: {}", l.trial.display(), l.why);
            for (k, l) in wrap(&why, 88).into_iter().enumerate() {
                d.line(&format!("#{}{l}", if k == 0 { " " } else { "   " }));
            }
        }
    }

    /// Key `k` of table `t`: set, to fill in, proposed, or commented out at its default.
    fn entry(
        &self,
        d: &mut Draft,
        k: &KeyDoc,
        t: &str,
        active: &BTreeMap<&str, Value>,
        proposed: &BTreeMap<&str, Value>,
    ) {
        let name = k.key.rsplit('.').next().unwrap_or(k.key);
        if let Some(v) = active.get(k.key) {
            d.key(t, name, v.clone(), None);
        } else if ["mass_kg", "height_m", "sex"].contains(&k.key) {
            d.line(&format!("# {name} = FILL_IN"));
        } else if let Some((_, v)) = self.plug_in_gait.iter().find(|(key, _)| *key == k.key) {
            match v {
                Some(v) => d.key(t, name, float(*v), Some("  # the trial's PROCESSING")),
                None => d.line(&format!("# {name} = FILL_IN")),
            }
        } else if let Some(v) = proposed.get(k.key) {
            d.line(&format!("# {name} = {v}  # proposed"));
        } else if k.key == "sensor.rotation" && self.sensor.is_some() {
            // Required, and analog channels alone do not tell the sensor's axes.
            d.line(&format!(
                "# {name} = FILL_IN  # open question: the file does not give the sensor's axes (no FORCE_PLATFORM corners, no markers on it); state the sensor → lab rotation"
            ));
        } else {
            d.line(&format!("# {name} = {}", value_of(k)));
        }
    }
}

/// The comment above a key: meaning, then type/unit and default.
fn doc_line(d: &mut Draft, k: &KeyDoc) {
    let text = format!(
        "{} [{}; default: {}]",
        k.meaning.replace('`', ""),
        k.kind,
        k.default
    );
    for l in wrap(&text, 90) {
        d.line(&format!("# {l}"));
    }
}

/// The value a commented-out key shows: its default where that is a value, else its example.
fn value_of(k: &KeyDoc) -> String {
    let d = k.default;
    if d.starts_with("required") || d.starts_with("none") {
        format!("{}  # e.g.", k.example)
    } else {
        d.to_string()
    }
}

/// `text` in lines of at most `width` characters (words are not split).
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for word in text.split_whitespace() {
        let last = lines.last_mut().unwrap_or_else(|| unreachable!());
        if !last.is_empty() && last.chars().count() + 1 + word.chars().count() > width {
            lines.push(word.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::super::{LabelEntry, SubjectFile};
    use super::*;
    use std::path::Path;

    /// Quotes, backslashes, line breaks and non-ASCII text are escaped by toml_edit, floats
    /// keep their shortest round-trip form: the file reads back to the proposed subject.
    #[test]
    fn the_file_reads_back_to_the_proposal() {
        let id = "S\"01\\ é\n'";
        let label = "Kid:R \"GH\"\t";
        let text = format!(
            "id = {}\nmass_kg = 30.000000000000004\nheight_m = 1.35\nsex = \"male\"\n[labels]\nRGH = {}\n",
            Value::from(id),
            Value::from(label)
        );
        let path = Path::new("subject.toml");
        let subject = SubjectFile::from_toml(&text, path).unwrap();
        let p = Proposal {
            static_trial: "static.c3d".into(),
            subject: subject.clone(),
            body_given: [true; 3],
            labels: vec![LabelEntry {
                canonical: "RGH".into(),
                label: label.into(),
                note: Some("a note".into()),
            }],
            notes: vec!["a note with \"quotes\"".into()],
            warnings: Vec::new(),
            sensor: None,
            check: Ok(()),
            plug_in_gait: Vec::new(),
            probed: Vec::new(),
            probing_left_out: Vec::new(),
            open: Vec::new(),
            open_sides: Vec::new(),
        };
        let written = p.render();
        assert!(
            written.contains("\nmass_kg = 30.000000000000004\n"),
            "{written}"
        );
        assert!(written.contains("  # a note\n"), "{written}");
        let back =
            SubjectFile::from_toml(&written, path).unwrap_or_else(|e| panic!("{e}\n{written}"));
        assert_eq!(back.id, id);
        assert_eq!(back.mass_kg, subject.mass_kg);
        assert_eq!(back.labels, subject.labels);
        assert_eq!(back.gravity, subject.gravity);
        assert_eq!(back.sides, subject.sides);
    }

    #[test]
    fn wrap_keeps_words_whole() {
        assert_eq!(wrap("a bb ccc", 4), vec!["a bb", "ccc"]);
        assert_eq!(wrap("", 4), vec![""]);
    }
}

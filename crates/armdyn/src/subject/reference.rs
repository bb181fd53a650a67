//! The subject-file reference: every key of [`SubjectFile`](super::SubjectFile), its type and
//! unit, its default and what it does, in one table that `armdyn help subject` prints and
//! `docs/subject.md` holds. Tests check the table against the code's own definitions (every
//! key the file accepts is here, every key here is accepted, every default is the code's), so
//! the two cannot drift.

/// One key of the subject file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeyDoc {
    /// The key's path, `[table].key` as `table.key` (`<NAME>` for a free-form part).
    pub key: &'static str,
    /// Its type and unit.
    pub kind: &'static str,
    /// Its default as TOML, or `required` / `none` (absent unless given).
    pub default: &'static str,
    /// What it does.
    pub meaning: &'static str,
    /// A value it accepts, as TOML (the tests parse it).
    pub example: &'static str,
}

/// Every key of the subject file, in the order of the file.
pub const KEYS: &[KeyDoc] = &[
    KeyDoc {
        key: "id",
        kind: "text",
        default: "required",
        meaning: "Subject identifier (names the outputs of a study).",
        example: "\"S01\"",
    },
    KeyDoc {
        key: "mass_kg",
        kind: "number, kg",
        default: "required",
        meaning: "Body mass (1–650 kg).",
        example: "30.0",
    },
    KeyDoc {
        key: "height_m",
        kind: "number, m",
        default: "required",
        meaning: "Stature (0.4–2.6 m): scales the segment lengths that landmarks do not give.",
        example: "1.35",
    },
    KeyDoc {
        key: "sex",
        kind: "\"male\" | \"female\"",
        default: "required",
        meaning: "Selects the rows of the body segment parameter table.",
        example: "\"male\"",
    },
    KeyDoc {
        key: "age_years",
        kind: "number, years",
        default: "none",
        meaning: "Informative.",
        example: "9.5",
    },
    KeyDoc {
        key: "sides",
        kind: "list of \"r\" | \"l\"",
        default: "[\"r\"]",
        meaning: "The arms analysed (each once).",
        example: "[\"r\", \"l\"]",
    },
    KeyDoc {
        key: "gravity",
        kind: "[x, y, z], m/s², lab axes",
        default: "[0.0, 0.0, -9.81]",
        meaning: "Gravity in the lab: its size must be Earth's (9.5–10.0 m/s²) and its direction is checked against the thorax (the static trial's, or the trials' poses) or the markers' heights (a Y-up lab needs [0, -9.81, 0]).",
        example: "[0.0, -9.81, 0.0]",
    },
    KeyDoc {
        key: "gravity_not_earth",
        kind: "true | false",
        default: "false",
        meaning: "The gravity is deliberately not Earth's (another planet's, scaled, or zero): its size is not checked, and a warning says so.",
        example: "true",
    },
    KeyDoc {
        key: "bsp",
        kind: "\"de-leva\" | \"zatsiorsky-seluyanov\" | \"zatsiorsky-seluyanov-scaled\" | \"dumas-2007\" | \"dempster\" | \"dempster-plug-in-gait\"",
        default: "\"de-leva\"",
        meaning: "Body segment parameter table (conventions §7). dempster-plug-in-gait is Dempster's table as Vicon's Plug-in Gait applies it: with the plug-in-gait-upper preset and [processing] lowpass_hz = 0 it reproduces the kinetics Nexus writes (guide, Plug-in Gait).",
        example: "\"dumas-2007\"",
    },
    KeyDoc {
        key: "preset",
        kind: "\"isb-clusters\" | \"theia3d\" | \"plug-in-gait-upper\"",
        default: "none (the isb-clusters model)",
        meaning: "The landmark and segment definitions the recording follows: isb-clusters (the canonical markers of conventions §2, from a static trial), theia3d (Theia3D's ROTATION poses with its default names: torso_4X4, r_uarm_4X4, … for the analysed sides) or plug-in-gait-upper (Vicon's Plug-in Gait upper body, conventions §2.2: markers C7 T10 CLAV STRN, per arm SHO ELB WRA WRB FIN, the measurements of [plug_in_gait]; no static trial). Keys the file gives itself win over the preset's; a table of another model (isb-clusters with [poses], theia3d with [plug_in_gait], …) is an error. [labels] then only renames.",
        example: "\"theia3d\"",
    },
    KeyDoc {
        key: "labels.<NAME>",
        kind: "text",
        default: "none",
        meaning: "The file's label for canonical marker NAME (RGH, REL, RUA1, TH1, …); unmapped names are looked up as they are.",
        example: "\"Child01:RGH\"",
    },
    KeyDoc {
        key: "marker_set.name",
        kind: "text",
        default: "none (\"subject file\")",
        meaning: "The lab's own marker set, named in init's notes. `armdyn init --marker-set FILE` reads the [marker_set] table of FILE (this file, or one holding that table alone) and looks the static trial's labels up in it before its built-in sets (ISB clusters, Plug-in Gait, Lyon, OpenSim Rajagopal, arm26, Rancho, OpenCap, Visual3D-style; guide, init); `analyze` checks the table and takes the labels from [labels].",
        example: "\"our lab\"",
    },
    KeyDoc {
        key: "marker_set.title",
        kind: "text",
        default: "none",
        meaning: "A longer title of the marker set.",
        example: "\"Our lab's upper-limb set, 2026\"",
    },
    KeyDoc {
        key: "marker_set.marker",
        kind: "array of tables: label, left, landmark, tracking, stands_in, note",
        default: "none",
        meaning: "One entry per label: label (the right arm's spelling, or a thorax marker's), left (the left arm's spelling), landmark (IJ, PX, C7, T8, SC, AC, GH, SHA, SHP, EL, EM, RS, US, MH2, MH5: the segment follows), tracking (thorax, clavicle, upper_arm, forearm, hand: a tracking marker of that segment); both landmark and tracking: one marker in two roles (Rancho's RTB: the shoulder centre's stand-in and an upper-arm marker). stands_in = true: a neighbour used in the landmark's place (said in a note). Labels match case-insensitively (punctuation counts), a Vicon subject prefix removed.",
        example: "[{ label = \"RTB\", left = \"LTB\", landmark = \"GH\", stands_in = true, tracking = \"upper_arm\" }, { label = \"RLEP\", left = \"LLEP\", landmark = \"EL\" }]",
    },
    KeyDoc {
        key: "segments.<SEGMENT>.mass_kg",
        kind: "number, kg",
        default: "required in the table",
        meaning: "Explicit mass of SEGMENT (r_ or l_ + upper_arm, forearm, hand, thorax), instead of the table's.",
        example: "0.18",
    },
    KeyDoc {
        key: "segments.<SEGMENT>.com_m",
        kind: "[x, y, z], m, anatomical axes",
        default: "required in the table",
        meaning: "Its centre of mass from the proximal joint centre.",
        example: "[0.0, -0.04, 0.0]",
    },
    KeyDoc {
        key: "segments.<SEGMENT>.inertia_kgm2",
        kind: "3×3, kg·m², anatomical axes",
        default: "required in the table",
        meaning: "Its inertia tensor about the centre of mass (off-diagonals −∫xy dm).",
        example: "[[2.1e-4, 0.0, 0.0], [0.0, 1.0e-4, 0.0], [0.0, 0.0, 1.7e-4]]",
    },
    KeyDoc {
        key: "sensor.side",
        kind: "\"r\" | \"l\"",
        default: "required in [sensor]",
        meaning: "The hand holding the force/torque sensor.",
        example: "\"r\"",
    },
    KeyDoc {
        key: "sensor.channels",
        kind: "6 analog labels",
        default: "[\"Fx\", \"Fy\", \"Fz\", \"Mx\", \"My\", \"Mz\"]",
        meaning: "The analog channels of Fx Fy Fz Mx My Mz, in the sensor's frame.",
        example: "[\"F1\", \"F2\", \"F3\", \"M1\", \"M2\", \"M3\"]",
    },
    KeyDoc {
        key: "sensor.scale",
        kind: "6 numbers",
        default: "none (1)",
        meaning: "Per-channel scale to N and N·m (or calibration, not both).",
        example: "[1.0, 1.0, 1.0, 0.001, 0.001, 0.001]",
    },
    KeyDoc {
        key: "sensor.calibration",
        kind: "6×6 matrix",
        default: "none",
        meaning: "Calibration matrix from channels to Fx…Mz (or scale, not both).",
        example: "[[1,0,0,0,0,0],[0,1,0,0,0,0],[0,0,1,0,0,0],[0,0,0,1,0,0],[0,0,0,0,1,0],[0,0,0,0,0,1]]",
    },
    KeyDoc {
        key: "sensor.rotation",
        kind: "3×3 rotation",
        default: "required in the table",
        meaning: "Sensor → lab rotation (F_lab = rotation · F_sensor); with markers, the sensor → marker-frame mounting. No default: a wrong orientation turns the force over silently.",
        example: "[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
    },
    KeyDoc {
        key: "sensor.origin",
        kind: "segment name",
        default: "none",
        meaning: "The segment the sensor moves with (r_hand, …): one of origin, origin_m, markers.",
        example: "\"r_hand\"",
    },
    KeyDoc {
        key: "sensor.origin_m",
        kind: "[x, y, z], m, lab axes",
        default: "none",
        meaning: "The sensor's origin fixed in the lab.",
        example: "[0.5, 0.2, 1.0]",
    },
    KeyDoc {
        key: "sensor.origin_offset_m",
        kind: "[x, y, z], m",
        default: "none (0)",
        meaning: "The sensor's origin from the origin segment's, in its anatomical axes (with markers: from the first marker, in the marker frame).",
        example: "[0.0, -0.05, 0.02]",
    },
    KeyDoc {
        key: "sensor.markers",
        kind: "3 marker names",
        default: "none",
        meaning: "The sensor tracked by three markers on it: its origin, a point on +X, a point on the +Y side.",
        example: "[\"S0\", \"SX\", \"SY\"]",
    },
    KeyDoc {
        key: "sensor.reports",
        kind: "\"force_on_hand\" | \"force_by_hand\"",
        default: "\"force_on_hand\"",
        meaning: "Whether the channels give the force on the hand or by it (negated).",
        example: "\"force_by_hand\"",
    },
    KeyDoc {
        key: "sensor.bias_seconds",
        kind: "number, s",
        default: "1.0",
        meaning: "The load-free rest at the start whose mean is removed as the bias.",
        example: "0.5",
    },
    KeyDoc {
        key: "sensor.csv.file",
        kind: "path",
        default: "required in [sensor.csv]",
        meaning: "The force from a CSV instead of the trial's analogs, relative to the trial's folder; {trial} is the trial's file stem.",
        example: "\"{trial}-forces.csv\"",
    },
    KeyDoc {
        key: "sensor.csv.rate_hz",
        kind: "number, Hz",
        default: "required in [sensor.csv]",
        meaning: "The CSV's sample rate.",
        example: "240.0",
    },
    KeyDoc {
        key: "sensor.csv.force_columns",
        kind: "3 column indices (from 0)",
        default: "required in [sensor.csv]",
        meaning: "The columns of Fx, Fy, Fz.",
        example: "[1, 2, 3]",
    },
    KeyDoc {
        key: "sensor.csv.moment_columns",
        kind: "3 column indices (from 0)",
        default: "none (a pure force)",
        meaning: "The columns of Mx, My, Mz about the sensor's origin.",
        example: "[4, 5, 6]",
    },
    KeyDoc {
        key: "sensor.csv.time_offset_s",
        kind: "number, s",
        default: "0.0",
        meaning: "Synchronisation: the CSV's time of a sample is the trial's time minus this.",
        example: "0.25",
    },
    KeyDoc {
        key: "sensor.csv.header_rows",
        kind: "count",
        default: "0",
        meaning: "Lines skipped before the numbers.",
        example: "1",
    },
    KeyDoc {
        key: "sensor.csv.time_column",
        kind: "column index (from 0), s",
        default: "none (sample i at i / rate_hz)",
        meaning: "The column of the sample times: they must strictly increase at rate_hz, and are then the sensor's clock.",
        example: "0",
    },
    KeyDoc {
        key: "processing.lowpass_hz",
        kind: "number, Hz",
        default: "6.0",
        meaning: "Effective cutoff of the zero-lag 2nd-order Butterworth on markers and analogs; 0: no filter (0.5 Hz at least otherwise).",
        example: "8.0",
    },
    KeyDoc {
        key: "processing.max_gap_frames",
        kind: "frames",
        default: "10",
        meaning: "Longest gap filled by a cubic where the cluster cannot fill it.",
        example: "20",
    },
    KeyDoc {
        key: "processing.shoulder_centre",
        kind: "\"auto\" | \"marker\" | \"midpoint\" | \"score\"",
        default: "\"auto\"",
        meaning: "The shoulder centre: GH, else mid(SHA, SHP) (auto); the GH marker; mid(SHA, SHP); SCoRE over functional_trial.",
        example: "\"score\"",
    },
    KeyDoc {
        key: "processing.load_axes",
        kind: "\"distal\" | \"proximal\" | \"jcs\" | \"jcs-projection\"",
        default: "\"distal\"",
        meaning: "The axes of the fe aa rot load components (jcs-projection: OpenSim's generalized forces).",
        example: "\"jcs-projection\"",
    },
    KeyDoc {
        key: "processing.functional_trial",
        kind: "path",
        default: "none",
        meaning: "The movement trial of shoulder_centre = \"score\", relative to the subject file.",
        example: "\"rom.c3d\"",
    },
    KeyDoc {
        key: "processing.point_units",
        kind: "\"mm\" | \"cm\" | \"m\"",
        default: "none",
        meaning: "The marker unit of files whose own unit is missing or unknown (a file's known unit wins).",
        example: "\"mm\"",
    },
    KeyDoc {
        key: "processing.marker_outlier_mm",
        kind: "number, mm",
        default: "20.0",
        meaning: "A cluster marker this far from where the others put it is left out of that frame and filled; 0: no check.",
        example: "30.0",
    },
    KeyDoc {
        key: "processing.max_residual_mm",
        kind: "number, mm",
        default: "10.0",
        meaning: "Warn where a segment's tracking residual is above this; 0: no warning.",
        example: "15.0",
    },
    KeyDoc {
        key: "processing.reject_residual_mm",
        kind: "number, mm",
        default: "25.0",
        meaning: "Frames whose tracking residual is above this get no pose; 0: none rejected.",
        example: "40.0",
    },
    KeyDoc {
        key: "processing.normalise",
        kind: "true | false",
        default: "false",
        meaning: "Also write the loads in % body weight (_pctBW) and % body weight × height (_pctBWh).",
        example: "true",
    },
    KeyDoc {
        key: "processing.power",
        kind: "true | false",
        default: "false",
        meaning: "Also write each joint's net power, W (_power_net_W).",
        example: "true",
    },
    KeyDoc {
        key: "model.osim",
        kind: "path",
        default: "none (no model: markers on a static calibration, [poses] or [plug_in_gait])",
        meaning: "An OpenSim model as the subject (conventions §3.3): the .osim file, relative to the subject file. Its chain (joints and axes: Weld, Pin, Universal, Ball, Free and CustomJoints with constant or linear functions) tracks each trial's markers with the chain solver, its markers are the trial's labels, and its bodies give the segment parameters; no static trial. The outputs add each coordinate (<name>_deg) and its generalized force (<name>_moment_Nm, OpenSim's sign). One right arm: sides = [\"r\"]; gravity must be the model's.",
        example: "\"arm26.osim\"",
    },
    KeyDoc {
        key: "model.upper_arm",
        kind: "text",
        default: "required with [model]",
        meaning: "The model's body that is the upper arm (its joint is the shoulder).",
        example: "\"r_humerus\"",
    },
    KeyDoc {
        key: "model.forearm",
        kind: "text",
        default: "required with [model]",
        meaning: "The model's body that is the forearm (its joint is the elbow).",
        example: "\"r_ulna_radius_hand\"",
    },
    KeyDoc {
        key: "model.hand",
        kind: "text",
        default: "none (the forearm's body carries the hand)",
        meaning: "The model's body that is the hand (its joint is the wrist). Without one, the wrist transmits only the external load.",
        example: "\"r_hand\"",
    },
    KeyDoc {
        key: "model.thorax",
        kind: "text",
        default: "none (no shoulder angles)",
        meaning: "The model's body that is the thorax.",
        example: "\"base\"",
    },
    KeyDoc {
        key: "model.ground_offset_m",
        kind: "[x, y, z], m",
        default: "none (0, 0, 0: the model's ground is the lab's origin)",
        meaning: "Where the model's ground origin lies in the trials' lab frame (the axes are the lab's): markers recorded in a lab whose origin is not the model's ground (arm26's tutorial markers lie 0.8 m below the model's ground: [0.0, -0.8, 0.0]).",
        example: "[0.0, -0.8, 0.0]",
    },
    KeyDoc {
        key: "model.filter",
        kind: "\"markers\" | \"opensim\"",
        default: "\"markers\"",
        meaning: "What [processing] lowpass_hz low-passes. \"markers\": the markers, before the chain tracks them (armdyn's filter, as for every subject). \"opensim\": the markers are not filtered; the model's coordinates are, after tracking, as OpenSim's Inverse Dynamics Tool filters them with lowpass_cutoff_frequency_for_coordinates (a 3rd-order Butterworth run both ways after padding, -6 dB at the cutoff; conventions §3.3), so that OpenSim's IK then ID is reproduced. Not with ball joints (they have no coordinates armdyn filters).",
        example: "\"opensim\"",
    },
    KeyDoc {
        key: "kinematics.solver",
        kind: "text",
        default: "\"segments\"",
        meaning: "How the segments' poses are found from their markers: \"segments\" fits each segment on its own (six degrees of freedom each, CAST); \"chain\" solves all segments of an arm at once, per frame, with joint models (thorax free; the shoulder a ball about the calibrated centre; the elbow flexion and pronation with the carrying angle at its static value; the wrist flexion and deviation), minimising the markers' weighted distances (Huber's loss) as OpenSim's inverse kinematics does. The chain keeps skin motion out of the angles the joints fix, tracks a segment with one or two markers where the joints make it solvable, and is refused, naming the joint, where they do not (conventions §3.2).",
        example: "\"chain\"",
    },
    KeyDoc {
        key: "kinematics.shoulder_translation",
        kind: "true/false",
        default: "false",
        meaning: "With the chain: the humerothoracic centre may also translate in the thorax's axes (three more unknowns: the shoulder girdle moves it).",
        example: "true",
    },
    KeyDoc {
        key: "kinematics.huber_mm",
        kind: "number, mm",
        default: "10",
        meaning: "With the chain: Huber's threshold of the marker loss. A marker further than this from where the chain puts it pulls with a bounded force, so one displaced marker cannot drag the chain; 0 is plain least squares (OpenSim's cost). 0–100.",
        example: "0",
    },
    KeyDoc {
        key: "kinematics.joints.shoulder",
        kind: "list of \"fe\", \"aa\", \"rot\"",
        default: "[\"fe\", \"aa\", \"rot\"]",
        meaning: "With the chain: the shoulder's free angles (Z-X-Y: flexion, abduction, axial rotation); all three is a ball joint with no gimbal lock. An angle left out is held at its static-trial value (e.g. [\"fe\"], a one-degree-of-freedom shoulder as in OpenSim's arm26).",
        example: "[\"fe\"]",
    },
    KeyDoc {
        key: "kinematics.joints.elbow",
        kind: "list of \"fe\", \"aa\", \"rot\"",
        default: "[\"fe\", \"rot\"]",
        meaning: "With the chain: the elbow's free angles; by default flexion and pronation, the carrying angle (aa) held at its static value.",
        example: "[\"fe\", \"aa\", \"rot\"]",
    },
    KeyDoc {
        key: "kinematics.joints.wrist",
        kind: "list of \"fe\", \"aa\", \"rot\"",
        default: "[\"fe\", \"aa\"]",
        meaning: "With the chain: the wrist's free angles; by default flexion and deviation.",
        example: "[\"fe\"]",
    },
    KeyDoc {
        key: "kinematics.weights.<NAME>",
        kind: "number ≥ 0",
        default: "1",
        meaning: "With the chain: the weight of canonical marker NAME in the cost (OpenSim's marker weight); 0 leaves it out.",
        example: "0.5",
    },
    KeyDoc {
        key: "static.window_s",
        kind: "number, s",
        default: "1.0",
        meaning: "Length of the stillest window of the static trial taken as the static pose.",
        example: "0.5",
    },
    KeyDoc {
        key: "static.frames",
        kind: "[first, last], frames as the file counts them",
        default: "none",
        meaning: "These frames as the static pose instead of the stillest window.",
        example: "[120, 220]",
    },
    KeyDoc {
        key: "static.max_movement_mm",
        kind: "number, mm",
        default: "5.0",
        meaning: "Refuse a static pose in which a marker moves more than this (RMS).",
        example: "8.0",
    },
    KeyDoc {
        key: "static.max_residual_mm",
        kind: "number, mm",
        default: "3.0",
        meaning: "Warn above this calibration residual per segment.",
        example: "4.0",
    },
    KeyDoc {
        key: "static.lying",
        kind: "true | false",
        default: "false",
        meaning: "The subject is not upright: gravity is not checked against the posture.",
        example: "true",
    },
    KeyDoc {
        key: "uncertainty.draws",
        kind: "integer",
        default: "none (0)",
        meaning: "Monte Carlo draws per trial (0: none; `analyze --uncertainty N` overrides): writes `<trial>_mc.csv` and `<trial>_mc.json` (conventions §5.2).",
        example: "200",
    },
    KeyDoc {
        key: "uncertainty.seed",
        kind: "integer",
        default: "none (1)",
        meaning: "The draws' seed: the same seed gives the same bands (`--uncertainty-seed` overrides).",
        example: "7",
    },
    KeyDoc {
        key: "uncertainty.gh_sd_mm",
        kind: "number, mm",
        default: "none (5.0)",
        meaning: "SD of the glenohumeral centre's displacement per lab axis.",
        example: "8.0",
    },
    KeyDoc {
        key: "uncertainty.ejc_sd_mm",
        kind: "number, mm",
        default: "none (2.5)",
        meaning: "SD of the elbow centre's displacement per lab axis.",
        example: "3.0",
    },
    KeyDoc {
        key: "uncertainty.wjc_sd_mm",
        kind: "number, mm",
        default: "none (2.5)",
        meaning: "SD of the wrist centre's displacement per lab axis.",
        example: "3.0",
    },
    KeyDoc {
        key: "uncertainty.cutoff_half_width_hz",
        kind: "number, Hz",
        default: "none (1.0)",
        meaning: "The low-pass cutoff is drawn uniformly within ± this of the chosen one.",
        example: "0.5",
    },
    KeyDoc {
        key: "uncertainty.marker_noise",
        kind: "true | false",
        default: "none (true)",
        meaning: "Add marker noise at each segment's measured (unfiltered) tracking residual.",
        example: "false",
    },
    KeyDoc {
        key: "uncertainty.bsp_tables",
        kind: "list of table names",
        default: "none ([\"de-leva\", \"zatsiorsky-seluyanov-scaled\", \"dumas-2007\"])",
        meaning: "The body segment parameter tables drawn from, uniformly.",
        example: "[\"de-leva\", \"dumas-2007\"]",
    },
    KeyDoc {
        key: "uncertainty.decomposition_draws",
        kind: "integer",
        default: "none (draws / 5, at least 20)",
        meaning: "One-at-a-time draws per source, to name the source that dominates each joint's spread (0: none).",
        example: "40",
    },
    KeyDoc {
        key: "poses.axes",
        kind: "\"theia3d\" | \"isb\"",
        default: "none (\"theia3d\")",
        meaning: "How the ROTATION signals' axes lie on their segments: theia3d (Theia3D/Visual3D: origin at the proximal joint, Z distal → proximal, X to the subject's right, Y anterior) or isb (already the ISB frames of conventions §2). With a [poses] table, `analyze` takes the segment poses from each trial's C3D ROTATION group: no static trial (`--static` is not needed), no marker tracking; segment lengths are the distances between the pose origins (conventions §2.1).",
        example: "\"isb\"",
    },
    KeyDoc {
        key: "poses.thorax",
        kind: "text (a ROTATION:LABELS entry)",
        default: "none",
        meaning: "The signal that poses the thorax (Theia3D `torso_4X4`; its origin, the base of the neck, is not used: the thorax gives orientations only).",
        example: "\"torso_4X4\"",
    },
    KeyDoc {
        key: "poses.r_clavicle",
        kind: "text (a ROTATION:LABELS entry)",
        default: "none",
        meaning: "The signal that poses the right clavicle (Theia3D `r_clavicle_4X4`).",
        example: "\"r_clavicle_4X4\"",
    },
    KeyDoc {
        key: "poses.r_upper_arm",
        kind: "text (a ROTATION:LABELS entry)",
        default: "none",
        meaning: "The signal that poses the right upper arm, origin GH (Theia3D `r_uarm_4X4`); required for side r.",
        example: "\"r_uarm_4X4\"",
    },
    KeyDoc {
        key: "poses.r_forearm",
        kind: "text (a ROTATION:LABELS entry)",
        default: "none",
        meaning: "The signal that poses the right forearm, origin EJC (Theia3D `r_larm_4X4`); required for side r.",
        example: "\"r_larm_4X4\"",
    },
    KeyDoc {
        key: "poses.r_hand",
        kind: "text (a ROTATION:LABELS entry)",
        default: "none",
        meaning: "The signal that poses the right hand, origin WJC (Theia3D `r_hand_4X4`); without it the hand is rigid with the forearm.",
        example: "\"r_hand_4X4\"",
    },
    KeyDoc {
        key: "poses.l_clavicle",
        kind: "text (a ROTATION:LABELS entry)",
        default: "none",
        meaning: "The signal that poses the left clavicle (Theia3D `l_clavicle_4X4`).",
        example: "\"l_clavicle_4X4\"",
    },
    KeyDoc {
        key: "poses.l_upper_arm",
        kind: "text (a ROTATION:LABELS entry)",
        default: "none",
        meaning: "The signal that poses the left upper arm (Theia3D `l_uarm_4X4`); required for side l.",
        example: "\"l_uarm_4X4\"",
    },
    KeyDoc {
        key: "poses.l_forearm",
        kind: "text (a ROTATION:LABELS entry)",
        default: "none",
        meaning: "The signal that poses the left forearm (Theia3D `l_larm_4X4`); required for side l.",
        example: "\"l_larm_4X4\"",
    },
    KeyDoc {
        key: "poses.l_hand",
        kind: "text (a ROTATION:LABELS entry)",
        default: "none",
        meaning: "The signal that poses the left hand (Theia3D `l_hand_4X4`).",
        example: "\"l_hand_4X4\"",
    },
    KeyDoc {
        key: "probing.probe",
        kind: "\"ktk-racing\"",
        default: "none",
        meaning: "A named probe whose datasheet geometry armdyn knows (ktk-racing: the racing-wheelchair set's probe, markers Probe1–Probe6), or give probe_markers; not both. With [probing.landmarks], those landmarks come from probing trials instead of the static trial (conventions §4.1a).",
        example: "\"ktk-racing\"",
    },
    KeyDoc {
        key: "probing.window_s",
        kind: "number, s",
        default: "none (0.5)",
        meaning: "The shortest still part of a probing trial: the stillest window this long, grown while the tip stays within max_tip_motion_mm, gives the tip's mean.",
        example: "0.5",
    },
    KeyDoc {
        key: "probing.max_tip_motion_mm",
        kind: "number, mm",
        default: "none (2.0)",
        meaning: "Warn (probe-tip-motion) when the tip moves more than this from its mean, relative to the segment's cluster, over the still part; above 10 mm RMS it is an error.",
        example: "2.0",
    },
    KeyDoc {
        key: "probing.max_fit_residual_mm",
        kind: "number, mm",
        default: "none (1.0)",
        meaning: "Warn (probe-fit-residual) when the probe's or the cluster's rigid fit has a mean RMS residual above this over the still part; a probe residual above 10 mm is an error (not this probe's geometry).",
        example: "1.0",
    },
    KeyDoc {
        key: "probing.probe_markers.<LABEL>",
        kind: "[x, y, z], m, the probe's frame",
        default: "none",
        meaning: "The probe's marker LABEL (as the probing trials label it) in the probe's own frame, the tip at the origin (at least 3 markers).",
        example: "[0.0021213, -0.0158328, 0.0864285]",
    },
    KeyDoc {
        key: "probing.landmarks.<NAME>",
        kind: "path",
        default: "none",
        meaning: "Landmark NAME (RGH, REM, RRS, …; not also in [labels]) from this probing trial, relative to the subject file: the tip is expressed in the cluster of NAME's segment (GH, SHA, SHP, EL, EM: upper arm; RS, US: forearm; MH2, MH5: hand; SC, AC: clavicle; IJ, PX, C7, T8: thorax).",
        example: "\"probing_EM.c3d\"",
    },
    KeyDoc {
        key: "plug_in_gait.marker_diameter_mm",
        kind: "number, mm",
        default: "none",
        meaning: "Plug-in Gait's marker diameter. With [plug_in_gait] (or preset = \"plug-in-gait-upper\"), `analyze` builds each frame's joint centres and segments from the Plug-in Gait markers (no static trial, no --static; conventions §2.2). Each measurement is taken from the trial's C3D PROCESSING group when it holds it (MarkerDiameter, RShoulderOffset or RightShoulderOffset, …), else from here; a difference above 0.5 mm is a warning; one neither gives is an error.",
        example: "14.0",
    },
    KeyDoc {
        key: "plug_in_gait.r_shoulder_offset_mm",
        kind: "number, mm",
        default: "none",
        meaning: "Right shoulder offset: the vertical distance from the glenohumeral centre to the RSHO marker (PROCESSING RShoulderOffset). The shoulder centre lies this plus the marker radius from RSHO.",
        example: "50.0",
    },
    KeyDoc {
        key: "plug_in_gait.r_elbow_width_mm",
        kind: "number, mm",
        default: "none",
        meaning: "Right elbow width, between the epicondyles (PROCESSING RElbowWidth). The elbow centre lies (width + marker diameter)/2 medial of RELB.",
        example: "75.0",
    },
    KeyDoc {
        key: "plug_in_gait.r_wrist_width_mm",
        kind: "number, mm",
        default: "none",
        meaning: "Right wrist width: the wrist's thickness where the bar is attached (PROCESSING RWristWidth). The wrist centre lies (width + marker diameter)/2 palmar of the RWRA–RWRB midpoint.",
        example: "55.0",
    },
    KeyDoc {
        key: "plug_in_gait.r_hand_thickness_mm",
        kind: "number, mm",
        default: "none",
        meaning: "Right hand thickness at the metacarpal heads (PROCESSING RHandThickness). The hand centre lies (thickness + marker diameter)/2 palmar of RFIN; its distance to the wrist centre is the hand's length.",
        example: "30.0",
    },
    KeyDoc {
        key: "plug_in_gait.l_shoulder_offset_mm",
        kind: "number, mm",
        default: "none",
        meaning: "Left shoulder offset (PROCESSING LShoulderOffset).",
        example: "50.0",
    },
    KeyDoc {
        key: "plug_in_gait.l_elbow_width_mm",
        kind: "number, mm",
        default: "none",
        meaning: "Left elbow width (PROCESSING LElbowWidth).",
        example: "75.0",
    },
    KeyDoc {
        key: "plug_in_gait.l_wrist_width_mm",
        kind: "number, mm",
        default: "none",
        meaning: "Left wrist width (PROCESSING LWristWidth).",
        example: "55.0",
    },
    KeyDoc {
        key: "plug_in_gait.l_hand_thickness_mm",
        kind: "number, mm",
        default: "none",
        meaning: "Left hand thickness (PROCESSING LHandThickness).",
        example: "30.0",
    },
    KeyDoc {
        key: "plug_in_gait.per_frame_lengths",
        kind: "true | false",
        default: "none (false)",
        meaning: "Each frame's segment lengths (SJC–EJC, EJC–WJC, WJC–hand centre, which Plug-in Gait's construction lets vary) scale the segments' centre of mass and inertia in that frame, as Nexus does; false: one length per segment (the median), rigid segments. With bsp = \"dempster-plug-in-gait\" and [processing] lowpass_hz = 0 it reproduces the kinetics Nexus writes (guide, Plug-in Gait).",
        example: "true",
    },
];

/// The reference as Markdown: one table per section of the file.
pub fn markdown() -> String {
    let mut out = String::from(
        "# Subject file reference\n\n\
         The subject file is TOML. Unknown keys are errors (a typo must not fall back to a \
         default). This page is generated from the code (`armdyn help subject` prints it), \
         and a test fails when the two disagree. Conventions (frames, signs, units): \
         [conventions.md](conventions.md).\n",
    );
    let section = |key: &str| -> &'static str {
        match key.split('.').next() {
            _ if key.starts_with("sensor.csv.") => "[sensor.csv]",
            Some("labels") => "[labels]",
            Some("marker_set") => "[marker_set]",
            Some("segments") => "[segments.<SEGMENT>]",
            Some("sensor") => "[sensor]",
            Some("processing") => "[processing]",
            Some("static") => "[static]",
            Some("uncertainty") => "[uncertainty]",
            Some("poses") => "[poses]",
            _ if key.starts_with("probing.landmarks.") => "[probing.landmarks]",
            _ if key.starts_with("probing.probe_markers.") => "[probing.probe_markers]",
            Some("probing") => "[probing]",
            Some("plug_in_gait") => "[plug_in_gait]",
            _ => "Top level",
        }
    };
    let mut current = "";
    for k in KEYS {
        let s = section(k.key);
        if s != current {
            current = s;
            out.push_str(&format!(
                "\n## {s}\n\n| key | type, unit | default | meaning |\n|---|---|---|---|\n"
            ));
        }
        let name = k.key.rsplit('.').next().unwrap_or(k.key);
        let name = if k.key.starts_with("labels.") {
            "<NAME>"
        } else {
            name
        };
        out.push_str(&format!(
            "| `{name}` | {} | {} | {} |\n",
            k.kind.replace('|', "\\|"),
            if k.default.starts_with("required") || k.default.starts_with("none") {
                k.default.to_string()
            } else {
                format!("`{}`", k.default)
            },
            k.meaning.replace('|', "\\|")
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::subject::SubjectFile;
    use std::collections::BTreeMap;

    /// Flattens a TOML table into `a.b.c` → value, with the free-form parts named as in
    /// [`KEYS`].
    fn flatten(prefix: &str, v: &toml::Value, out: &mut BTreeMap<String, toml::Value>) {
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let k = match prefix {
                        "labels" | "probing.landmarks" | "kinematics.weights" => "<NAME>",
                        "probing.probe_markers" => "<LABEL>",
                        "segments" => "<SEGMENT>",
                        _ => k.as_str(),
                    };
                    let key = if prefix.is_empty() {
                        k.to_string()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    flatten(&key, v, out);
                }
            }
            other => {
                out.insert(prefix.to_string(), other.clone());
            }
        }
    }

    const BASE: &str = "id = \"S\"\nmass_kg = 30.0\nheight_m = 1.35\nsex = \"male\"\n";
    const ROTATION: &str = "rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n";

    /// A subject file with every key set to its example.
    fn full() -> String {
        let mut top = String::from(BASE);
        let mut tables: BTreeMap<&str, String> = BTreeMap::new();
        for k in KEYS {
            let (table, key) = match k.key.rsplit_once('.') {
                Some((t, key)) => (t, key),
                None => ("", k.key),
            };
            if ["id", "mass_kg", "height_m", "sex"].contains(&key) && table.is_empty() {
                continue;
            }
            let (table, key) = match table {
                "labels" => ("labels", "RGH"),
                t if t.starts_with("segments") => ("segments.r_hand", key),
                _ if k.key.starts_with("labels.") => ("labels", "RGH"),
                "probing.landmarks" => ("probing.landmarks", "REM"),
                "kinematics.weights" => ("kinematics.weights", "REL"),
                "probing.probe_markers" => ("probing.probe_markers", "Probe1"),
                t => (t, key),
            };
            let line = format!("{key} = {}\n", k.example);
            if table.is_empty() {
                top.push_str(&line);
            } else {
                tables.entry(table).or_default().push_str(&line);
            }
        }
        for (t, body) in tables {
            top.push_str(&format!("[{t}]\n{body}"));
        }
        top
    }

    /// Every key of the reference is accepted (the file denies unknown keys), and every key
    /// the code writes is in the reference: the key sets are equal.
    #[test]
    fn the_reference_lists_exactly_the_keys_of_the_code() {
        let text = full();
        let parsed: SubjectFile = toml::from_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        let written = toml::Value::try_from(&parsed).unwrap();
        let mut keys = BTreeMap::new();
        flatten("", &written, &mut keys);
        let code: Vec<&String> = keys.keys().collect();
        let mut reference: Vec<String> = KEYS.iter().map(|k| k.key.to_string()).collect();
        reference.sort();
        let mut code: Vec<String> = code.into_iter().cloned().collect();
        code.sort();
        assert_eq!(
            code, reference,
            "the subject file's keys and the reference differ"
        );
    }

    /// The fields each table of the subject file accepts, as the code's own deserializer
    /// lists them when it refuses an unknown key (`expected one of …`).
    fn accepted_fields(table: &str) -> Vec<String> {
        let base = format!("{BASE}[sensor]\nside = \"r\"\norigin = \"r_hand\"\n{ROTATION}");
        let text = match table {
            "" => format!("zzz_unknown = 1\n{base}"),
            "sensor" => format!("{base}zzz_unknown = 1\n"),
            "sensor.csv" => format!(
                "{base}[sensor.csv]\nfile = \"f.csv\"\nrate_hz = 100.0\nforce_columns = [0, 1, 2]\nzzz_unknown = 1\n"
            ),
            "segments.<SEGMENT>" => format!(
                "{base}[segments.r_hand]\nmass_kg = 0.2\ncom_m = [0.0, 0.0, 0.0]\ninertia_kgm2 = [[1e-4, 0.0, 0.0], [0.0, 1e-4, 0.0], [0.0, 0.0, 1e-4]]\nzzz_unknown = 1\n"
            ),
            t => format!("{base}[{t}]\nzzz_unknown = 1\n"),
        };
        let e = toml::from_str::<SubjectFile>(&text)
            .unwrap_err()
            .to_string();
        let list = e
            .split("expected one of ")
            .nth(1)
            .unwrap_or_else(|| panic!("{table}: {e}"));
        list.lines()
            .next()
            .unwrap()
            .split(", ")
            .map(|f| f.trim().trim_matches('`').to_string())
            .collect()
    }

    /// Every field of every table of the code is in the reference (the fields are listed by
    /// the code's deserializer itself, so a new key cannot be missed).
    #[test]
    fn every_field_the_code_accepts_is_in_the_reference() {
        for table in [
            "",
            "sensor",
            "sensor.csv",
            "processing",
            "static",
            "segments.<SEGMENT>",
            "poses",
            "probing",
            "plug_in_gait",
            "marker_set",
        ] {
            for field in accepted_fields(table) {
                let key = if table.is_empty() {
                    field.clone()
                } else {
                    format!("{table}.{field}")
                };
                // Tables of the top level and of [sensor] are sections of their own.
                if [
                    "labels",
                    "segments",
                    "sensor",
                    "processing",
                    "static",
                    "uncertainty",
                    "sensor.csv",
                    "poses",
                    "probing",
                    "probing.landmarks",
                    "probing.probe_markers",
                    "plug_in_gait",
                    "marker_set",
                    "kinematics",
                    "model",
                    "kinematics.joints",
                    "kinematics.weights",
                ]
                .contains(&key.as_str())
                {
                    continue;
                }
                assert!(
                    KEYS.iter().any(|k| k.key == key),
                    "the subject file accepts `{key}`, which the reference does not list"
                );
            }
        }
    }

    /// Every default the reference states is the code's.
    #[test]
    fn the_reference_defaults_are_the_codes() {
        let minimal: SubjectFile = toml::from_str(&format!("{BASE}[sensor]\nside = \"r\"\norigin = \"r_hand\"\n{ROTATION}[sensor.csv]\nfile = \"f.csv\"\nrate_hz = 100.0\nforce_columns = [0, 1, 2]\n")).unwrap();
        let written = toml::Value::try_from(&minimal).unwrap();
        let mut values = BTreeMap::new();
        flatten("", &written, &mut values);
        // [kinematics] is written only when it differs from its defaults.
        let kinematics = toml::Value::try_from(crate::config::KinematicsConfig::default()).unwrap();
        flatten("kinematics", &kinematics, &mut values);
        // [model]'s one default (its other keys are required or absent by default).
        values.insert(
            "model.filter".to_string(),
            toml::Value::try_from(crate::config::ModelFilter::default()).unwrap(),
        );
        let mut checked = 0;
        for k in KEYS {
            if k.default.starts_with("required")
                || k.key == "sensor.origin"
                || k.key == "kinematics.weights.<NAME>"
            {
                continue;
            }
            // sensor.origin is given in the minimal file (one placement is required).
            if k.default.starts_with("none") && k.key != "sensor.origin" {
                assert!(
                    !values.contains_key(k.key),
                    "{} has a default in the code: {:?}",
                    k.key,
                    values.get(k.key)
                );
                continue;
            }
            let stated: toml::Value = toml::from_str::<toml::Table>(&format!("v = {}", k.default))
                .unwrap_or_else(|e| panic!("{}: {e}", k.key))["v"]
                .clone();
            let code = values
                .get(k.key)
                .unwrap_or_else(|| panic!("{}: no default in the code", k.key));
            let same = match (&stated, code) {
                (toml::Value::Integer(a), toml::Value::Float(b)) => *a as f64 == *b,
                (toml::Value::Array(a), toml::Value::Array(b)) => {
                    a.len() == b.len()
                        && a.iter().zip(b).all(|(x, y)| match (x, y) {
                            (toml::Value::Integer(a), toml::Value::Float(b)) => *a as f64 == *b,
                            _ => x == y,
                        })
                }
                _ => &stated == code,
            };
            assert!(
                same,
                "{}: the reference says {}, the code {}",
                k.key, k.default, code
            );
            checked += 1;
        }
        assert!(checked >= 20, "{checked}");
    }

    /// `docs/subject.md` is the reference as the code prints it (regenerate it with
    /// `cargo run -- help subject > docs/subject.md`).
    #[test]
    fn docs_subject_md_is_up_to_date() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/subject.md");
        let committed = std::fs::read_to_string(path).unwrap_or_default();
        assert!(
            committed == markdown(),
            "docs/subject.md is not the reference the code prints: run `cargo run -- help subject > docs/subject.md`"
        );
    }
}

//! Error reporting of the problem language: each file of
//! `tests/fixtures/bad_yaml/` breaks the minimal Solo12 problem
//! (`tests/fixtures/good_yaml/minimal.yaml`) in one way, and
//! `crocus::dsl::load` must reject it at the exact line and column of the
//! cause, with a message that says what is wrong (and, for a misspelt name,
//! what was meant). Errors render as `file:line:column: message` followed by
//! the offending line and a caret under the column.

use std::path::{Path, PathBuf};

/// `(file, line, column, a characteristic fragment of the message)`.
const CASES: &[(&str, u32, u32, &str)] = &[
    // YAML syntax.
    ("bad_indentation", 10, 6, "check the indentation of this line"),
    ("unclosed_bracket", 9, 15, "unclosed '[': this list has no closing ']'"),
    ("tab", 9, 1, "a tab character: YAML indents with spaces only"),
    ("duplicate_key", 10, 1, "the key 'dt' is given twice (first at line 6)"),
    // Unknown keys, at every level, with a "did you mean".
    ("unknown_top_key", 9, 1, "unknown key 'slover'; did you mean 'solver'?"),
    (
        "unknown_robot_key",
        2,
        3,
        "robot: unknown key 'urfd'; did you mean 'urdf'?",
    ),
    (
        "unknown_phase_key",
        9,
        5,
        "phases[0]: unknown key 'contact'; did you mean 'contacts'?",
    ),
    (
        "unknown_cost_key",
        10,
        29,
        "phases[0].costs[0]: unknown key 'wieght'; did you mean 'weight'?",
    ),
    (
        "unknown_activation",
        11,
        22,
        "unknown activation 'weighted_qaud'; did you mean 'weighted_quad'?",
    ),
    (
        "unknown_activation_key",
        11,
        37,
        "activation.smooth1_norm: unknown key 'epsilon'; known keys: eps",
    ),
    (
        "unknown_solver_key",
        11,
        3,
        "solver: unknown key 'max_iters'; did you mean 'max_iter'?",
    ),
    (
        "unknown_residual",
        10,
        20,
        "residual: unknown value 'stat'; did you mean 'state'?",
    ),
    (
        "unknown_for_each",
        11,
        45,
        "for_each: unknown value 'contacts'; did you mean 'contact'?",
    ),
    // Wrong types.
    (
        "string_for_number",
        6,
        5,
        "dt: expected a number, found the string 'fast'",
    ),
    (
        "number_for_list",
        9,
        15,
        "phases[0].contacts: expected a list, found the number 4",
    ),
    ("map_for_list", 8, 3, "phases: expected a list, found a mapping"),
    (
        "string_for_bool",
        9,
        15,
        "output.csv: expected true or false, found the string 'yes'",
    ),
    // Missing keys.
    ("missing_x0", 1, 1, "the key 'x0' is missing"),
    ("missing_phases", 1, 1, "the key 'phases' is missing"),
    ("missing_knots", 8, 5, "phases[0]: the key 'knots' is missing"),
    (
        "missing_residual",
        10,
        9,
        "phases[0].costs[0]: the key 'residual' is missing",
    ),
    ("missing_mu", 11, 9, "phases[0].costs[0]: the key 'mu' is missing"),
    // Names the robot does not have.
    (
        "unknown_contact_frame",
        9,
        25,
        "phases[0].contacts[1]: the robot has no frame named 'FR_FOT'; did you mean 'FR_FOOT'?",
    ),
    (
        "unknown_swing_frame",
        10,
        22,
        "phases[0].swing: the robot has no frame named 'HR_FOTO'; did you mean 'HR_FOOT'?",
    ),
    (
        "unknown_cost_frame",
        10,
        46,
        "no frame named 'hl_foot'; did you mean 'HL_FOOT'?",
    ),
    (
        "unknown_impulse_frame",
        9,
        24,
        "phases[1].impulse[1]: the robot has no frame named 'FR_FOOTT'; did you mean 'FR_FOOT'?",
    ),
    (
        "unknown_posture",
        5,
        5,
        "x0: no posture named 'standin'; did you mean 'standing'?",
    ),
    // Names the file does not define.
    (
        "unknown_template",
        10,
        10,
        "phases[0].use: no template named 'suport'; did you mean 'support'?",
    ),
    (
        "unknown_library_cost",
        12,
        23,
        "no cost in the `costs:` library named 'ctrlRge'; did you mean 'ctrlReg'?",
    ),
    (
        "unknown_model",
        3,
        12,
        "phases[0].model: no model named 'unicylce'; did you mean 'unicycle'?",
    ),
    // Lengths the robot does not agree with.
    (
        "x0_length",
        5,
        5,
        "x0 has 7 entries; this robot needs nq + nv = 19 + 18 = 37",
    ),
    (
        "control_reference_length",
        10,
        40,
        "the reference has 3 entries; expected nu = 12",
    ),
    (
        "force_reference_length",
        11,
        62,
        "the reference has 6 entries; the contact has 3",
    ),
    ("weights_length", 11, 37, "4 weights for a residual of dimension 12"),
    (
        "group_weights_length",
        12,
        74,
        "'joints' has 12 coordinates; give one weight or 12, not 3",
    ),
    (
        "barrier_bounds_length",
        11,
        31,
        "2 bounds for a residual of dimension 12",
    ),
    (
        "x0_quaternion",
        4,
        5,
        "x0[3..7]: the orientation quaternion (qx, qy, qz, qw) of the joint 'root_joint' has norm 0; it must be 1",
    ),
    (
        "model_state",
        1,
        5,
        "x0 has 2 entries, but the model 'unicycle' of phases[0] has nx = 3",
    ),
    (
        "model_after_robot",
        9,
        5,
        "phases[1]: the model 'lqr' has a state of tangent dimension ndx = 37, the knots before it 36",
    ),
    // Numbers out of range.
    ("nan_weight", 10, 37, "phases[0].costs[0].weight: NaN is not a number"),
    ("inf_dt", 6, 5, "dt: inf is not a finite number"),
    ("inf_gain", 7, 19, "contact.gains[0]: inf is not a finite number"),
    ("inf_in_x0", 5, 12, "x0[2]: inf is not a finite number"),
    ("negative_weight", 10, 37, "phases[0].costs[0].weight: -0.1 is negative"),
    ("negative_gain", 7, 35, "contact.gains[1]: -50 is negative"),
    ("negative_dt", 6, 5, "dt: -0.01 must be positive"),
    ("negative_damping", 7, 20, "contact.damping: -0.000001 is negative"),
    ("zero_knots", 8, 12, "phases[0].knots: must be at least 1, found 0"),
    (
        "too_many_knots",
        9,
        12,
        "phases[1]: the horizon reaches 10000020 knots here; a problem has at most 100000",
    ),
    (
        "huge_repeat",
        8,
        13,
        "phases[0].repeat: 1000000000 repetitions of 1 phases make 1000000000 phases",
    ),
    ("empty_phases", 7, 9, "phases: the problem has no phases"),
    // An error in a cost of the library is reported there, by its name.
    ("library_cost_weight", 8, 40, "costs.ctrlReg.weight: -0.1 is negative"),
    ("odd_facets", 11, 68, "facets: 3 facets; the cone needs an even number"),
    // Phases that contradict themselves.
    (
        "contact_and_swing",
        10,
        31,
        "phases[0].swing: 'FL_FOOT' is also in the phase's contacts",
    ),
    (
        "contact_twice",
        9,
        34,
        "phases[0].contacts[2]: the contact 'FL_FOOT' is listed twice",
    ),
    (
        "cost_twice",
        11,
        22,
        "phases[0].costs[1]: a cost named 'ctrlReg' is already in this list",
    ),
    // Hard constraints (the constrained solver's).
    (
        "constraint_unknown_frame",
        11,
        44,
        "the robot has no frame named 'FL_FOTO'; did you mean 'FL_FOOT'?",
    ),
    (
        "constraint_negative_mu",
        11,
        60,
        "constraints[0].mu: -0.7 must be positive",
    ),
    (
        "constraint_lower_above_upper",
        11,
        45,
        "lower bound 1 is above upper bound -1 (row 0)",
    ),
    (
        "constraint_bounds_length",
        11,
        85,
        "2 bounds for a residual of dimension 3; give one per residual row",
    ),
    (
        "constraint_cone_not_in_contact",
        11,
        44,
        "'HL_FOOT' is not in contact in this phase (contacts: FL_FOOT, FR_FOOT)",
    ),
    (
        "constraint_unknown_kind",
        11,
        22,
        "unknown value 'torque_limits'; expected one of 'friction_cone', 'control_bounds'",
    ),
    ("constraint_unknown_key", 11, 50, "constraints[0]: unknown key 'weight'"),
    (
        "constraint_qp_without_sqp",
        12,
        26,
        "`qp` is a setting of the constrained solver (`kind: sqp`)",
    ),
    (
        "cone_not_in_contact",
        11,
        42,
        "'HL_FOOT' is not in contact in this phase (contacts: FL_FOOT, FR_FOOT)",
    ),
    (
        "com_without_reference",
        11,
        20,
        "phases[0].costs[0] ('com_position'): no CoM reference",
    ),
    (
        "swing_cost_in_impulse",
        11,
        20,
        "phases[1].costs[0] ('frame_translation'): `for_each: swing` in an impulse",
    ),
    (
        "impulse_and_impact",
        11,
        5,
        "phases[1]: an explicit impulse phase conflicts with the `impact:` section",
    ),
    // The risk-sensitive solver's settings and noise (`solver.noise`).
    (
        "risk_unknown_noise_key",
        20,
        11,
        "solver.noise: unknown key 'proces'; did you mean 'process'?",
    ),
    (
        "risk_contact_under_noise",
        22,
        5,
        "solver.noise: unknown key 'contact'; the contact-uncertainty models add to the measurement noise",
    ),
    (
        "risk_unknown_form",
        22,
        25,
        "solver.noise.measurement.form: unknown value 'filterd'; did you mean 'filtered'?",
    ),
    (
        "risk_unknown_contact_model",
        24,
        24,
        "solver.noise.measurement.contact.model: unknown value 'contatc'; did you mean 'contact'?",
    ),
    (
        "risk_unknown_state_part",
        21,
        15,
        "solver.noise.process: unknown key 'joint'; did you mean 'joints'?",
    ),
    (
        "risk_negative_variance",
        21,
        14,
        "solver.noise.process: -0.000001 is negative; variances must be ≥ 0",
    ),
    (
        "risk_nan_variance",
        22,
        40,
        "solver.noise.measurement.full_state[1]: NaN is not a number",
    ),
    ("risk_inf_sigma", 19, 10, "solver.sigma: inf is not a finite number"),
    (
        "risk_variances_length",
        21,
        14,
        "solver.noise.process: 3 variances, but the state has ndx = 36 tangent coordinates",
    ),
    (
        "risk_state_part_length",
        21,
        23,
        "solver.noise.process: 'joints' has 12 coordinates; give one variance or 12, not 2",
    ),
    (
        "risk_foot_variances_length",
        24,
        49,
        "solver.noise.measurement.contact.position: 2 numbers; give one variance or three (x, y, z)",
    ),
    (
        "risk_contact_without_swing",
        24,
        24,
        "solver.noise.measurement.contact.model: the contact models describe the uncertainty of a swing foot's \
         landing, but no phase of this problem swings a frame",
    ),
    (
        "risk_without_noise",
        18,
        9,
        "solver.kind: the risk-sensitive solver needs a `noise:` section",
    ),
    (
        "risk_without_sigma",
        18,
        9,
        "solver.kind: the risk-sensitive solver needs `sigma:`",
    ),
    (
        "risk_sigma_without_noise",
        19,
        10,
        "solver.sigma: `sigma` is a setting of the risk-sensitive solver, but the solver section has no `noise:`",
    ),
    (
        "risk_unknown_recursion",
        20,
        14,
        "solver.recursion: unknown value 'ral2012'; did you mean 'ral2021'?",
    ),
    (
        "risk_recursion_not_a_word",
        20,
        14,
        "solver.recursion: expected one of 'exact', 'ral2021' or 'whittle', found a mapping",
    ),
    (
        "risk_keep_last_gains_exact",
        21,
        17,
        "solver.on_breakdown: `keep_last_gains` is what the `ral2021` recursion can do at its regularisation cap",
    ),
    (
        "risk_recursion_without_noise",
        19,
        14,
        "solver.recursion: `recursion` is a setting of the risk-sensitive solver, but the solver section has no \
         `noise:`",
    ),
    // The robot's model: subtrees, armature.
    (
        "remove_unknown_subtree",
        5,
        29,
        "robot.remove_subtrees: no joint `FL_HIP`",
    ),
    (
        "armature_srdf_without_srdf",
        4,
        13,
        "robot.armature: `srdf` needs `robot.srdf`, which names none",
    ),
    (
        "armature_length",
        4,
        13,
        "robot.armature: the armature needs nv = 18 numbers, got 2",
    ),
    (
        "armature_without_rotors",
        5,
        13,
        "no <rotor_params> to read the armature from",
    ),
    (
        "placement_reference_and_rotation",
        8,
        124,
        "costs.foot.rotation: `reference` already gives the rotation; give one or the other",
    ),
    // Files that are not there.
    ("missing_urdf", 2, 9, "robot.urdf: no URDF file at"),
    ("missing_srdf", 3, 9, "robot.srdf: no SRDF file at"),
];

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

#[test]
fn the_minimal_problem_is_valid() {
    let p = crocus::dsl::load(fixtures().join("good_yaml/minimal.yaml")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(p.problem.horizon(), 2);
}

#[test]
fn each_bad_file_is_rejected_at_its_cause() {
    let mut failures = Vec::new();
    for &(name, line, column, fragment) in CASES {
        let path = fixtures().join("bad_yaml").join(format!("{name}.yaml"));
        let e = match crocus::dsl::load(&path) {
            Ok(_) => {
                failures.push(format!("{name}: accepted"));
                continue;
            }
            Err(e) => e,
        };
        let at = e.position.map(|p| (p.line, p.column));
        if at != Some((line, column)) || !e.message.contains(fragment) {
            failures.push(format!(
                "{name}: expected {line}:{column} and '{fragment}', found {at:?}:\n{e}"
            ));
            continue;
        }
        // Rendering: `path:line:column: message`, then the line and a caret under the column.
        let rendered = e.to_string();
        let head = format!("{}:{line}:{column}: ", path.display());
        let text = std::fs::read_to_string(&path).unwrap();
        let source_line = text.lines().nth(line as usize - 1).unwrap();
        let pad = " ".repeat(line.to_string().len());
        let snippet = format!("\n{line} | {source_line}\n{pad} | {}^", " ".repeat(column as usize - 1));
        if !rendered.starts_with(&head) || !rendered.contains(&snippet) {
            failures.push(format!(
                "{name}: rendered as\n{rendered}\nexpected it to start with {head:?} and show {snippet:?}"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

/// Every fixture is a case of the table, and the table has no duplicates.
#[test]
fn the_table_covers_every_fixture() {
    let mut files: Vec<String> = std::fs::read_dir(fixtures().join("bad_yaml"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let mut names: Vec<String> = CASES.iter().map(|c| c.0.to_string()).collect();
    names.sort();
    let before = names.len();
    names.dedup();
    assert_eq!(names.len(), before, "a case is listed twice");
    assert_eq!(files, names);
    assert!(CASES.len() >= 30);
}

/// A file that cannot be read is an error naming it, without a position.
#[test]
fn a_missing_problem_file() {
    let path = fixtures().join("bad_yaml/no_such_problem.yaml");
    let e = crocus::dsl::load(&path).err().expect("no such file");
    assert_eq!(e.position, None);
    assert!(
        e.to_string()
            .starts_with(&format!("{}: cannot read the file", path.display())),
        "{e}"
    );
}

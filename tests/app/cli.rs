//! The `crocus` binary: exit codes and output.

use std::process::Command;

fn crocus(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_crocus")).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn solve_unicycle_prints_the_iteration_table_and_succeeds() {
    for solver in ["ddp", "fddp"] {
        let (code, out, err) = crocus(&["solve", "unicycle", "--solver", solver]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("iter") && out.contains("||ffeas||") && out.contains("dV-exp"));
        assert!(out.contains("converged in 8 iterations"), "{out}");
        assert!(out.contains("2.495609e+02"), "{out}");
        // Where the time went: one derivative evaluation per iteration, at
        // least one backward pass and one rollout each.
        let line = out
            .lines()
            .find(|l| l.trim_start().starts_with("time: "))
            .unwrap_or_else(|| panic!("{out}"));
        let counts: Vec<usize> = line
            .split(['×', ','])
            .filter_map(|w| w.split_whitespace().last()?.parse().ok())
            .collect();
        assert_eq!(counts.len(), 3, "{line}");
        assert_eq!(counts[0], 8, "{line}");
        assert!(counts[1] >= 8 && counts[2] >= 8, "{line}");
        assert!(line.contains("rest "), "{line}");
    }
}

#[test]
fn every_bundled_problem_is_listed_and_fddp_solves_it() {
    let (code, out, _) = crocus(&["list"]);
    assert_eq!(code, 0);
    for name in ["unicycle", "cartpole", "lqr"] {
        assert!(out.contains(name));
        let (code, out, err) = crocus(&["solve", name, "--quiet"]);
        assert_eq!(code, 0, "{name}: {out}{err}");
        assert!(!out.contains("iter  "), "--quiet prints no table");
    }
}

#[test]
fn unknown_problem_is_a_usage_error_with_a_hint() {
    let (code, _, err) = crocus(&["solve", "unicycel"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown problem `unicycel`"), "{err}");
    assert!(err.contains("did you mean `unicycle`"), "{err}");
}

#[test]
fn a_failing_solve_exits_with_one_and_says_so() {
    // DDP from the cart-pole's infeasible guess diverges (FDDP is the right tool there).
    let (code, out, err) = crocus(&["solve", "cartpole", "--solver", "ddp", "--quiet"]);
    assert_eq!(code, 1, "{out}");
    assert!(
        err.contains("DDP failed") || out.contains("DDP: not converged"),
        "{out}{err}"
    );
    let (code, out, _) = crocus(&["solve", "cartpole", "--max-iter", "3", "--quiet"]);
    assert_eq!(code, 1);
    assert!(out.contains("not converged in 3 iterations"), "{out}");
}

#[test]
fn bad_arguments_are_rejected_by_the_parser() {
    let (code, _, err) = crocus(&["solve", "unicycle", "--solver", "ilqr"]);
    assert_eq!(code, 2);
    assert!(err.contains("ilqr"));
}

fn join(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:.17e}")).collect::<Vec<_>>().join(",")
}

#[test]
fn inspect_json_matches_pinocchio() {
    let root = env!("CARGO_MANIFEST_DIR");
    let fx: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{root}/tests/fixtures/pinocchio_solo12.json")).unwrap())
            .unwrap();
    let p = &fx["points"][0];
    let vec = |k: &str| -> Vec<f64> { serde_json::from_value(p[k].clone()).unwrap() };
    let urdf = format!("{root}/problems/robots/solo12.urdf");
    let (code, out, err) = crocus(&[
        "inspect",
        &urdf,
        "--free-flyer",
        "--q",
        &join(&vec("q")),
        "--v",
        &join(&vec("v")),
        "--a",
        &join(&vec("a")),
        "--tau",
        &join(&vec("tau")),
        "--frames",
        "FL_FOOT,HR_FOOT",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["nq"], 19);
    assert_eq!(j["nv"], 18);
    let close = |a: &serde_json::Value, b: &serde_json::Value, what: &str| {
        let a: Vec<f64> = flatten(a);
        let b: Vec<f64> = flatten(b);
        assert_eq!(a.len(), b.len(), "{what}");
        let scale = b.iter().fold(1.0f64, |s, x| s.max(x.abs()));
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() <= 1e-9 * scale, "{what}: {x} vs {y}");
        }
    };
    close(&j["M"], &p["crba"], "M");
    close(&j["nle"], &p["nle"], "nle");
    close(&j["rnea"], &p["rnea"], "rnea");
    close(&j["aba"], &p["aba"], "aba");
    close(&j["drnea_dq"], &p["dtau_dq"], "drnea_dq");
    close(&j["drnea_dv"], &p["dtau_dv"], "drnea_dv");
    close(&j["daba_dq"], &p["ddq_dq"], "daba_dq");
    close(&j["daba_dv"], &p["ddq_dv"], "daba_dv");
    close(&j["com"], &p["com"], "com");
    close(
        &j["frames"]["FL_FOOT"]["jacobian"],
        &p["frames"]["FL_FOOT"]["J_LOCAL_WORLD_ALIGNED"],
        "J FL_FOOT",
    );
    assert_eq!(j["frames"]["HR_FOOT"]["placement"][3][3], 1.0);
}

fn flatten(v: &serde_json::Value) -> Vec<f64> {
    match v {
        serde_json::Value::Array(a) => a.iter().flat_map(flatten).collect(),
        serde_json::Value::Number(n) => vec![n.as_f64().unwrap()],
        _ => panic!("not numeric: {v}"),
    }
}

#[test]
fn inspect_rejects_bad_input_with_exit_code_2() {
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf");
    let q_bad = "0 0 0.235 0 0 0 1.1 0.1 0.8 -1.6 -0.1 0.8 -1.6 0.1 -0.8 1.6 -0.1 -0.8 1.6";
    let cases: [(&[&str], &str); 6] = [
        (&["--frames", "FL_FOT"], "did you mean `FL_FOOT`"),
        (&["--q", q_bad], "has norm 1.1"),
        (&["--v", "1,2"], "--v has 2 entries, but the model needs 18"),
        (&["--a", &"nan ".repeat(18)], "--a: entry 0 is not finite"),
        (&["--tau", &"x ".repeat(18)], "--tau: entry 0 (`x`) is not a number"),
        (&["--q", "1 2 3"], "--q has 3 entries, but the model needs 19"),
    ];
    for (extra, expected) in cases {
        let mut args = vec!["inspect", urdf, "--free-flyer"];
        args.extend_from_slice(extra);
        let (code, _, err) = crocus(&args);
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(err.contains(expected), "{extra:?}: {err}");
    }
    let (code, _, err) = crocus(&["inspect", "/nonexistent.urdf"]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent.urdf: cannot read the file"), "{err}");
}

fn problem_file(name: &str) -> String {
    format!("{}/problems/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// The README's main command: the YAML trot converges, and `--out` writes
/// the solution with every documented key, K as T matrices of nu × ndx.
#[test]
fn solve_a_problem_file_writes_the_solution() {
    let out_dir = std::env::temp_dir().join(format!("crocus-cli-{}", std::process::id()));
    let out_arg = out_dir.display().to_string();
    let (code, out, err) = crocus(&["solve", &problem_file("solo12/trot.yaml"), "--out", &out_arg]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("problem `solo12-trot`: T = 124"), "{out}");
    assert!(out.contains("iter") && out.contains("||ffeas||"), "{out}");
    assert!(out.contains("FDDP: converged in"), "{out}");
    let text = std::fs::read_to_string(out_dir.join("solution.json")).unwrap();
    let j: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in [
        "problem",
        "solver",
        "converged",
        "iterations",
        "cost",
        "stop",
        "xs",
        "us",
        "K",
        "k",
        "history",
    ] {
        assert!(j.get(key).is_some(), "solution.json has no `{key}`");
    }
    assert_eq!(j["problem"], "solo12-trot");
    assert_eq!(j["solver"], "FDDP");
    assert_eq!(j["converged"], true);
    assert_eq!(j["xs"].as_array().unwrap().len(), 125);
    let gains = j["K"].as_array().unwrap();
    assert_eq!(gains.len(), 124);
    let k0 = gains[0].as_array().unwrap();
    assert_eq!((k0.len(), k0[0].as_array().unwrap().len()), (12, 36));
    // Impulse knots have no control: 0 × ndx gains.
    assert_eq!(gains[30].as_array().unwrap().len(), 0);
    assert_eq!(
        j["history"].as_array().unwrap().len() as u64,
        j["iterations"].as_u64().unwrap()
    );
    let xs = std::fs::read_to_string(out_dir.join("xs.csv")).unwrap();
    assert_eq!(xs.lines().count(), 126);
    assert!(xs.starts_with("knot,x0,x1,"));
    let us = std::fs::read_to_string(out_dir.join("us.csv")).unwrap();
    assert_eq!(us.lines().count(), 125);
    std::fs::remove_dir_all(&out_dir).unwrap();
    // Overrides from the command line.
    let (code, out, _) = crocus(&[
        "solve",
        &problem_file("solo12/swing.yaml"),
        "--solver",
        "ddp",
        "--max-iter",
        "2",
        "--quiet",
    ]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("DDP: not converged in 2 iterations"), "{out}");
}

#[test]
fn check_prints_the_phases() {
    let (code, out, err) = crocus(&["check", &problem_file("solo12/jump.yaml")]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("problem `solo12-jump` is valid"), "{out}");
    assert!(out.contains("T = 60 running + terminal"), "{out}");
    for fragment in [
        "ground",
        "rising",
        "falling",
        "impact before landed",
        "frictionCone×4",
        "impulse",
    ] {
        assert!(out.contains(fragment), "no `{fragment}` in\n{out}");
    }
}

/// A problem file with a mistake: exit code 2, `file:line:column: message`
/// and the offending line with a caret.
#[test]
fn a_bad_problem_file_is_reported_at_its_line() {
    let dir = std::env::temp_dir().join(format!("crocus-cli-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = problem_file("robots/solo12.urdf");
    let file = dir.join("bad.yaml");
    std::fs::write(
        &file,
        format!(
            "robot: {{urdf: {urdf}, base: free_flyer}}\nx0: neutral\ndt: 0.01\nphases:\n  - knots: 3\n    contacts: [FL_FOT]\n"
        ),
    )
    .unwrap();
    let path = file.display().to_string();
    for cmd in ["check", "solve"] {
        let (code, out, err) = crocus(&[cmd, &path]);
        assert_eq!(code, 2, "{out}{err}");
        assert!(err.contains(&format!("{path}:6:16:")), "{err}");
        assert!(
            err.contains("phases[0].contacts[0]: the robot has no frame named 'FL_FOT'; did you mean 'FL_FOOT'?"),
            "{err}"
        );
        assert!(err.contains("6 |     contacts: [FL_FOT]"), "{err}");
        assert!(err.contains('^'), "{err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every malformed file of `tests/fixtures/bad_yaml/` (positions checked in
/// `tests/language/dsl_errors.rs`), through both commands: exit code 2, nothing on
/// stdout, and on stderr `error: FILE:LINE:COLUMN: message` followed by the
/// offending line and a caret.
#[test]
fn every_bad_fixture_exits_with_2_and_a_positioned_message() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/bad_yaml");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    files.sort();
    assert!(files.len() >= 60, "only {} fixtures", files.len());
    for file in &files {
        let path = file.display().to_string();
        for cmd in ["check", "solve"] {
            let (code, out, err) = crocus(&[cmd, &path]);
            assert_eq!(code, 2, "crocus {cmd} {path}: exit {code}\n{out}{err}");
            assert!(out.is_empty(), "crocus {cmd} {path} printed on stdout:\n{out}");
            let first = err.lines().next().unwrap_or_default();
            let rest = first
                .strip_prefix(&format!("error: {path}:"))
                .unwrap_or_else(|| panic!("crocus {cmd} {path}: first line {first:?}"));
            // LINE:COLUMN: message
            let mut parts = rest.splitn(3, ':');
            let line: u32 = parts.next().unwrap().parse().unwrap_or_else(|_| panic!("{first}"));
            let column: u32 = parts.next().unwrap_or("").parse().unwrap_or_else(|_| panic!("{first}"));
            assert!(line >= 1 && column >= 1, "{first}");
            assert!(parts.next().is_some_and(|m| m.len() > 3), "{first}");
            let shown = format!("{line} | ");
            assert!(err.contains(&shown), "crocus {cmd} {path}: no source line\n{err}");
            assert!(
                err.lines()
                    .any(|l| l.trim_start().starts_with("| ") && l.ends_with('^')),
                "{err}"
            );
        }
    }
}

/// `crocus check FILE` succeeds and its description holds every fragment.
fn check_describes(file: &str, fragments: &[&str]) {
    let (code, out, err) = crocus(&["check", file]);
    assert_eq!(code, 0, "{err}");
    for fragment in fragments {
        assert!(out.contains(fragment), "no `{fragment}` in\n{out}");
    }
}

/// `crocus solve FILE --out DIR` (a fresh temporary DIR named by `tag`)
/// succeeds: its output and the solution.json it wrote.
fn solve_to_json(file: &str, tag: &str) -> (String, serde_json::Value) {
    let out_dir = std::env::temp_dir().join(format!("crocus-cli-{tag}-{}", std::process::id()));
    let out_arg = out_dir.display().to_string();
    let (code, out, err) = crocus(&["solve", file, "--out", &out_arg]);
    assert_eq!(code, 0, "{out}{err}");
    let j = serde_json::from_str(&std::fs::read_to_string(out_dir.join("solution.json")).unwrap()).unwrap();
    std::fs::remove_dir_all(&out_dir).unwrap();
    (out, j)
}

/// The risk-sensitive swing (`problems/solo12/swing_risk.yaml`): `check`
/// describes its noise; `solve` runs FDDP then the risk-sensitive solver and
/// writes solution.json with the impedance schedule (`Kp_norm`, `Kd_norm`:
/// the norms of the file's own K) and the risk-sensitive part (`sigma`,
/// `objective`, the filter's `covariances` and `filter_gains`), all finite
/// and of the documented shapes; the schedule is the one the library
/// computes with the same protocol.
#[test]
fn solve_the_risk_sensitive_swing_writes_the_impedance_schedule() {
    let file = problem_file("solo12/swing_risk.yaml");
    check_describes(
        &file,
        &[
            "solver: risk_sensitive",
            "risk-sensitive: σ = 1e-3, warm start fddp",
            "process Ω = 1e-6·I",
            "predictor form, Γ_fs = 5e-3·I",
            "contact model `contact` (position 5e-4, velocity 1e-4) on 29 knots",
        ],
    );
    let (out, j) = solve_to_json(&file, "risk");
    assert!(out.contains("warm start: FDDP"), "{out}");
    assert!(out.contains("FDDP: converged in"), "{out}");
    assert!(out.contains("RiskSensitive: converged in"), "{out}");
    assert_eq!(j["solver"], "RiskSensitive");
    assert_eq!(j["converged"], true);
    assert_eq!(j["sigma"], 1e-3);
    assert_eq!(j["recursion"], "exact");
    let objective = j["objective"].as_f64().expect("a finite objective");
    assert!(objective > j["cost"].as_f64().unwrap(), "{objective}");
    let (horizon, ndx, nv) = (61, 36, 18);
    let matrices = |key: &str, count: usize, rows: usize, cols: usize| -> Vec<Vec<Vec<f64>>> {
        let m: Vec<Vec<Vec<f64>>> = serde_json::from_value(j[key].clone())
            .unwrap_or_else(|e| panic!("`{key}` is not an array of finite matrices: {e}"));
        assert_eq!(m.len(), count, "{key}");
        for (t, a) in m.iter().enumerate() {
            let r = if t == 55 && key == "K" { 0 } else { rows }; // the impulse knot has no control
            assert_eq!(a.len(), r, "{key}[{t}]");
            assert!(a.iter().all(|row| row.len() == cols), "{key}[{t}]");
            assert!(a.iter().flatten().all(|x| x.is_finite()), "{key}[{t}]");
        }
        m
    };
    let gains = matrices("K", horizon, 12, ndx);
    let covariances = matrices("covariances", horizon + 1, ndx, ndx);
    matrices("filter_gains", horizon, ndx, ndx);
    // Σ₀ = P₀ = 0, then the filter's covariances are positive.
    assert!(covariances[0].iter().flatten().all(|&x| x == 0.0));
    assert!((0..ndx).all(|i| covariances[30][i][i] > 0.0));
    let kp: Vec<f64> = serde_json::from_value(j["Kp_norm"].clone()).unwrap();
    let kd: Vec<f64> = serde_json::from_value(j["Kd_norm"].clone()).unwrap();
    assert_eq!((kp.len(), kd.len()), (horizon, horizon));
    let norm = |k: &[Vec<f64>], cols: std::ops::Range<usize>| -> f64 {
        k.iter()
            .flat_map(|row| row[cols.clone()].iter())
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt()
    };
    for t in 0..horizon {
        let (p, d) = (norm(&gains[t], 0..nv), norm(&gains[t], nv..ndx));
        assert!((kp[t] - p).abs() <= 1e-12 * p.max(1.0), "Kp_norm[{t}] {} vs {p}", kp[t]);
        assert!((kd[t] - d).abs() <= 1e-12 * d.max(1.0), "Kd_norm[{t}] {} vs {d}", kd[t]);
    }
    assert_eq!((kp[55], kd[55]), (0.0, 0.0));
    assert!(kp[54] > 0.0 && kd[54] > 0.0);

    // The library, with the protocol of `crocus solve`.
    use crocus::solver::{Fddp, RiskSensitive, Solver};
    let p = crocus::dsl::load(&file).unwrap();
    let noise = p.noise.as_ref().unwrap();
    let (xs, us) = p.guess.clone().unwrap();
    let options = p.solver_options();
    let mut fddp = Fddp::with_options(p.problem, options.clone());
    assert!(fddp.solve_from(&xs, &us, false).unwrap().converged());
    let (xs, us) = (fddp.xs().to_vec(), fddp.us().to_vec());
    let mut rs = RiskSensitive::with_options(
        fddp.into_problem(),
        noise.noise(&xs).unwrap(),
        noise.sigma().unwrap(),
        options,
    )
    .unwrap();
    assert!(rs.solve_from(&xs, &us, true).unwrap().converged());
    for t in 0..horizon {
        let (p, _) = crocus::report::impedance(&rs.K()[t], nv);
        assert!(
            (kp[t] - p).abs() <= 1e-9 * p.max(1.0),
            "knot {t}: |Kp| {} in the file, {p} from the library",
            kp[t]
        );
    }
    assert!((objective - rs.objective()).abs() <= 1e-9 * objective.abs());
}

/// The `ral2021` swing (`problems/solo12/swing_ral2021.yaml`): `check`
/// names the recursion; `solve` runs FDDP then the `ral2021` variant and
/// writes solution.json with `sigma`, `recursion`, the filter's
/// `covariances` and `filter_gains`, and `objective: null`; its `Kp_norm`
/// is the one of the library's variant solved in-process with the noise
/// built by hand (the RA-L code's experiment-1 Contact covariances, filtered
/// form, the landing window from the apex to 4 knots after touchdown).
#[test]
fn solve_the_ral2021_swing() {
    let file = problem_file("solo12/swing_ral2021.yaml");
    check_describes(
        &file,
        &[
            "risk-sensitive: σ = 1e1, warm start fddp, recursion ral2021",
            "process Ω = 1e-11·I; initial P₀ = 1e-7·I",
            "filtered form, Γ_fs = 1e-7·I",
            "contact model `contact` (position 5e-5, velocity 1e-5) on 29 knots",
        ],
    );
    let (out, j) = solve_to_json(&file, "ral2021");
    assert!(out.contains("FDDP: converged in"), "{out}");
    assert!(out.contains("ral2021 recursion"), "{out}");
    assert!(out.contains("RiskSensitiveRal2021: converged in"), "{out}");
    assert_eq!(j["solver"], "RiskSensitiveRal2021");
    assert_eq!(j["converged"], true);
    assert_eq!(j["sigma"], 10.0);
    assert_eq!(j["recursion"], "ral2021");
    assert!(
        j.get("objective").is_some_and(|o| o.is_null()),
        "{:?}",
        j.get("objective")
    );
    let (horizon, ndx, nv) = (61, 36, 18);
    let matrices = |key: &str, count: usize| -> Vec<Vec<Vec<f64>>> {
        let m: Vec<Vec<Vec<f64>>> = serde_json::from_value(j[key].clone())
            .unwrap_or_else(|e| panic!("`{key}` is not an array of finite matrices: {e}"));
        assert_eq!(m.len(), count, "{key}");
        for (t, a) in m.iter().enumerate() {
            assert_eq!(a.len(), ndx, "{key}[{t}]");
            assert!(a.iter().all(|row| row.len() == ndx), "{key}[{t}]");
        }
        m
    };
    let covariances = matrices("covariances", horizon + 1);
    let gains = matrices("filter_gains", horizon);
    // Σ₀ = P₀ = 1e-7·I; the filter runs (nonzero gains).
    let p0 = |i: usize, c: usize| if i == c { 1e-7 } else { 0.0 };
    assert!((0..ndx).all(|i| (0..ndx).all(|c| (covariances[0][i][c] - p0(i, c)).abs() <= 1e-20)));
    assert!((0..ndx).all(|i| covariances[30][i][i] > 0.0));
    assert!(gains[30].iter().flatten().any(|&x| x != 0.0));
    let kp: Vec<f64> = serde_json::from_value(j["Kp_norm"].clone()).unwrap();
    assert_eq!(kp.len(), horizon);

    // The library: FDDP from the file's guess, then the variant with the noise built by hand.
    use crocus::noise::contact::{landing_window, ContactModel, ContactNoise, FootVariances, KnotContacts};
    use crocus::noise::{Channel, MeasurementForm, Noise};
    use crocus::solver::{Fddp, RiskSensitive, Solver};
    let p = crocus::dsl::load(&file).unwrap();
    let model = p.model.clone().unwrap();
    let ids = |names: &[String]| names.iter().map(|n| model.frame_id(n).unwrap()).collect::<Vec<_>>();
    let mut plan = vec![];
    for ph in p.phases.iter().filter(|ph| ph.kind != "terminal") {
        plan.extend(std::iter::repeat_n(
            KnotContacts {
                stance: ids(&ph.contacts),
                swing: ids(&ph.swing),
            },
            ph.knots,
        ));
    }
    let schedule = landing_window(&plan, 4);
    let on: Vec<usize> = (0..horizon).filter(|&t| !schedule[t].swing.is_empty()).collect();
    assert_eq!((on[0], on.len()), (30, 29));
    let (xs, us) = p.guess.clone().unwrap();
    let mut fddp = Fddp::new(p.problem); // the file's settings are the defaults
    assert!(fddp.solve_from(&xs, &us, false).unwrap().converged());
    let (xs, us) = (fddp.xs().to_vec(), fddp.us().to_vec());
    let full = Channel::isotropic("Γ_fs", ndx, 1e-7).unwrap();
    let ms = ContactNoise::new(full, ContactModel::Contact(FootVariances::isotropic(5e-5, 1e-5)))
        .measurements(&model, &xs[..horizon], &schedule)
        .unwrap();
    let noise = Noise {
        process: vec![Channel::isotropic("Ω", ndx, 1e-11).unwrap(); horizon],
        measurement: Some((MeasurementForm::Filtered, ms)),
        initial: Channel::isotropic("Σ0", ndx, 1e-7).unwrap(),
    };
    let mut rs = RiskSensitive::ral2021(fddp.into_problem(), noise, 10.0).unwrap();
    rs.options_mut().max_iter = 100;
    assert!(rs.solve_from(&xs, &us, true).unwrap().converged());
    for t in 0..horizon {
        let (p, _) = crocus::report::impedance(&rs.K()[t], nv);
        assert!(
            (kp[t] - p).abs() <= 1e-9 * p.max(1.0),
            "knot {t}: |Kp| {} in the file, {p} from the library",
            kp[t]
        );
    }
}

/// `--solver` and `--sigma` overrides of the risk-sensitive settings.
#[test]
fn risk_sensitive_overrides() {
    let (swing, risk) = (
        problem_file("solo12/swing.yaml"),
        problem_file("solo12/swing_risk.yaml"),
    );
    // Without a noise section there is nothing to be risk-sensitive about.
    let (code, out, err) = crocus(&["solve", &swing, "--solver", "risk_sensitive"]);
    assert_eq!(code, 2, "{out}{err}");
    assert!(err.contains("has no `solver.noise` section"), "{err}");
    let (code, _, err) = crocus(&["solve", "unicycle", "--solver", "risk-sensitive"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("needs a problem file with a `solver.noise` section"),
        "{err}"
    );
    // σ belongs to the risk-sensitive solver.
    let (code, _, err) = crocus(&["solve", &risk, "--solver", "fddp", "--sigma", "1e-5"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--sigma is a setting of the risk-sensitive solver"),
        "{err}"
    );
    // So does the recursion.
    let (code, _, err) = crocus(&["solve", &risk, "--solver", "fddp", "--recursion", "ral2021"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--recursion is a setting of the risk-sensitive solver"),
        "{err}"
    );
    let (code, _, err) = crocus(&["solve", "unicycle", "--recursion", "ral2021"]);
    assert_eq!(code, 2);
    assert!(err.contains("needs a problem file"), "{err}");
    let (code, _, err) = crocus(&["solve", &risk, "--recursion", "ral2012"]);
    assert_eq!(code, 2);
    assert!(err.contains("ral2021"), "{err}");
    // The `ral2021` recursion on the same file (the paper's covariances, the
    // file's σ): the variant's part of solution.json.
    let out_dir = std::env::temp_dir().join(format!("crocus-cli-risk-ral-{}", std::process::id()));
    let out_arg = out_dir.display().to_string();
    let (code, out, err) = crocus(&["solve", &risk, "--recursion", "ral2021", "--quiet", "--out", &out_arg]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("RiskSensitiveRal2021: converged"), "{out}");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("solution.json")).unwrap()).unwrap();
    std::fs::remove_dir_all(&out_dir).unwrap();
    assert_eq!(
        (&j["recursion"], &j["sigma"]),
        (&serde_json::json!("ral2021"), &serde_json::json!(1e-3))
    );
    assert!(j["objective"].is_null());
    // At σ = 0.01 its first-order Quu is indefinite beyond what the
    // regularisation repairs: a solver failure, exit code 1.
    let (code, out, err) = crocus(&["solve", &risk, "--recursion", "ral2021", "--sigma", "0.01", "--quiet"]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(
        err.contains("RiskSensitiveRal2021 failed") && err.contains("Quu"),
        "{err}"
    );
    // Another solver on the same file: the impedance schedule, no risk part.
    let out_dir = std::env::temp_dir().join(format!("crocus-cli-risk-fddp-{}", std::process::id()));
    let out_arg = out_dir.display().to_string();
    let (code, out, err) = crocus(&["solve", &risk, "--solver", "fddp", "--quiet", "--out", &out_arg]);
    assert_eq!(code, 0, "{out}{err}");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("solution.json")).unwrap()).unwrap();
    std::fs::remove_dir_all(&out_dir).unwrap();
    assert_eq!(j["solver"], "FDDP");
    assert_eq!(j["Kp_norm"].as_array().unwrap().len(), 61);
    assert!(j.get("sigma").is_none() && j.get("covariances").is_none());
    // A σ too large for the noise: the expectation does not exist.
    let (code, out, err) = crocus(&["solve", &risk, "--sigma", "0.01", "--quiet"]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(err.contains("risk breakdown") && err.contains("σ = 0.01"), "{err}");
    // A negative σ (risk-seeking) solves.
    let (code, out, err) = crocus(&["solve", &risk, "--sigma", "-5e-5", "--quiet"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("RiskSensitive: converged"), "{out}");
}

/// `--on-breakdown keep-last-gains` on the ral2021 swing at σ = 100, where
/// every backward pass of iteration 0 fails at knot 27: the solve keeps
/// its last arrays as the RA-L code did, says so (even with `--quiet`),
/// exits 1 (not converged) and writes solution.json with
/// `status: kept_last_gains` and the per-knot record; without the flag it
/// is the typed error; with the exact recursion the flag is refused.
#[test]
fn ral2021_keeps_its_last_gains_when_asked() {
    let file = problem_file("solo12/swing_ral2021.yaml");
    let dir = std::env::temp_dir().join(format!("crocus-cli-kept-{}", std::process::id()));
    let out_arg = dir.display().to_string();
    let (code, out, err) = crocus(&[
        "solve",
        &file,
        "--sigma",
        "100",
        "--on-breakdown",
        "keep-last-gains",
        "--quiet",
        "--out",
        &out_arg,
    ]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(out.contains("kept its last gains"), "{out}");
    assert!(
        err.contains("warning: kept the last gains (Quu is not positive definite at knot 27 (iteration 0)"),
        "{err}"
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("solution.json")).unwrap()).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(j["status"], "kept_last_gains");
    assert_eq!(j["converged"], false);
    let kept = &j["kept_gains"];
    assert!(kept["cause"].as_str().unwrap().contains("knot 27"), "{kept}");
    let preg: Vec<Option<f64>> = serde_json::from_value(kept["preg"].clone()).unwrap();
    let failed: Vec<bool> = serde_json::from_value(kept["from_failed_pass"].clone()).unwrap();
    assert_eq!(preg.len(), 61);
    // Knots after 27 come from the last, failed, pass; knots never reached are null.
    assert!(preg[28..].iter().all(|p| p.is_some()) && failed[28..].iter().all(|&f| f));
    assert!(preg[0].is_none());
    let knots: Vec<usize> = serde_json::from_value(kept["failed_knots"].clone()).unwrap();
    assert_eq!(knots, (0..61).collect::<Vec<_>>());
    // The K of a knot no pass reached is zero; of a kept knot, not.
    let k: Vec<Vec<Vec<f64>>> = serde_json::from_value(j["K"].clone()).unwrap();
    assert!(k[0].iter().flatten().all(|&v| v == 0.0));
    assert!(k[40].iter().flatten().any(|&v| v != 0.0));

    let (code, _, err) = crocus(&["solve", &file, "--sigma", "100", "--quiet"]);
    assert_eq!(code, 1);
    assert!(err.contains("Quu is not positive definite at knot 27"), "{err}");
    let (code, _, err) = crocus(&[
        "solve",
        &file,
        "--recursion",
        "exact",
        "--on-breakdown",
        "keep-last-gains",
        "--quiet",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("a setting of the ral2021 recursion"), "{err}");
}

/// `crocus evaluate` on the bundled risk-sensitive solutions (the exact,
/// the ral2021 and the whittle swing): it prints `J(σ)` and `E[L]` of the policy, with
/// `J ≥ E[L]` for σ > 0 and `J ≤ E[L]` for σ < 0 (Jensen), the same as the
/// library's `evaluate_policy`; a DDP solution of the same motion is
/// evaluated against the risk file's noise (`--problem`). A σ past the
/// breakdown is exit 1 naming the knot; a simulation log, a solution
/// without its problem file, a problem without noise and a file that is not
/// JSON are exit 2, never a panic.
#[test]
fn evaluate_prints_the_exact_objective_of_a_policy() {
    let dir = std::env::temp_dir().join(format!("crocus-cli-evaluate-{}", std::process::id()));
    let out = |name: &str| dir.join(name).display().to_string();
    let number = |text: &str, key: &str| -> f64 {
        let line = text
            .lines()
            .find(|l| l.contains(key))
            .unwrap_or_else(|| panic!("no `{key}` in\n{text}"));
        line.rsplit("= ").next().unwrap().trim().parse().unwrap()
    };
    for (name, stem, recursion) in [
        ("swing_risk", "swing_risk", None),
        ("swing_ral2021", "swing_ral2021", None),
        ("swing_whittle", "swing_risk", Some("whittle")),
    ] {
        let file = problem_file(&format!("solo12/{stem}.yaml"));
        let mut solve = vec!["solve", file.as_str(), "--quiet"];
        if let Some(r) = recursion {
            solve.extend(["--recursion", r]);
        }
        let dir_out = out(name);
        solve.extend(["--out", dir_out.as_str()]);
        let (code, _, err) = crocus(&solve);
        assert_eq!(code, 0, "{err}");
        let solution = format!("{}/solution.json", out(name));
        for sigma in [None, Some("-0.5")] {
            let mut args = vec!["evaluate", solution.as_str()];
            if let Some(s) = sigma {
                args.extend(["--sigma", s]);
            }
            let (code, text, err) = crocus(&args);
            assert_eq!(code, 0, "{name}: {err}");
            let (j, el) = (number(&text, "J(σ"), number(&text, "E[L]"));
            let s: f64 = match sigma {
                Some(s) => s.parse().unwrap(),
                None => {
                    if stem == "swing_risk" {
                        1e-3
                    } else {
                        10.0
                    }
                }
            };
            assert!(
                if s > 0.0 { j >= el } else { j <= el },
                "{name} σ = {s}: J {j}, E[L] {el}"
            );
            // The library's evaluation of the same policy.
            let p = crocus::dsl::load(&file).unwrap();
            let s_file = crocus::report::read::read(std::path::Path::new(&solution)).unwrap();
            let crocus::report::read::ResultsFile::Solution(sol) = s_file else {
                panic!()
            };
            let horizon = p.problem.horizon();
            let noise = p.noise.as_ref().unwrap().noise(&sol.xs[..horizon]).unwrap();
            let e = if recursion == Some("whittle") {
                assert!(text.contains("its risk-sensitive filter (whittle)"), "{text}");
                let mut w = crocus::solver::RiskSensitiveWhittle::new(p.problem, noise, s).unwrap();
                w.evaluate_policy(&sol.xs, &sol.us, &sol.K).unwrap()
            } else {
                let mut rs = crocus::solver::RiskSensitive::new(p.problem, noise, s).unwrap();
                rs.evaluate_policy(&sol.xs, &sol.us, &sol.K).unwrap()
            };
            assert!(
                (e.objective - j).abs() <= 1e-9 * j.abs(),
                "{name}: {} vs {j}",
                e.objective
            );
            assert!(
                (e.expected - el).abs() <= 1e-9 * el.abs(),
                "{name}: {} vs {el}",
                e.expected
            );
        }
    }
    // DDP's policy for the same swing, against the risk file's noise.
    let (code, _, err) = crocus(&[
        "solve",
        &problem_file("solo12/swing.yaml"),
        "--quiet",
        "--out",
        &out("ddp"),
    ]);
    assert_eq!(code, 0, "{err}");
    let ddp = format!("{}/solution.json", out("ddp"));
    let risk_file = problem_file("solo12/swing_risk.yaml");
    let (code, text, err) = crocus(&["evaluate", &ddp, "--problem", &risk_file]);
    assert_eq!(code, 0, "{err}");
    assert!(text.contains("(FDDP)") && text.contains("E[L] = "), "{text}");
    // Errors.
    let risk = format!("{}/solution.json", out("swing_risk"));
    let (code, _, err) = crocus(&["evaluate", &risk, "--sigma", "1"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("risk breakdown at knot"), "{err}");
    let whittle = format!("{}/solution.json", out("swing_whittle"));
    let (code, _, err) = crocus(&["evaluate", &whittle, "--sigma", "1"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("risk breakdown at"), "{err}");
    let (code, _, err) = crocus(&["evaluate", &whittle, "--sigma", "inf"]);
    assert_eq!(code, 2, "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let (code, _, err) = crocus(&["evaluate", &ddp]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no `solver.noise` section"), "{err}");
    let bare = dir.join("bare.json");
    let text = std::fs::read_to_string(&ddp).unwrap();
    let mut j: serde_json::Value = serde_json::from_str(&text).unwrap();
    j.as_object_mut().unwrap().remove("problem_file");
    std::fs::write(&bare, j.to_string()).unwrap();
    let (code, _, err) = crocus(&["evaluate", &bare.display().to_string()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("give the problem file with --problem"), "{err}");
    std::fs::write(&bare, "{ not json").unwrap();
    let (code, _, err) = crocus(&["evaluate", &bare.display().to_string()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bare.json:1:"), "{err}");
    assert!(!err.contains("panicked"));
    std::fs::remove_dir_all(&dir).ok();
}

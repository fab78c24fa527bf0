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

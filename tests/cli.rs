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

//! Helpers shared by the integration tests.
#![allow(dead_code, non_snake_case)]

use crocus::action::numdiff::NumDiff;
use crocus::action::{ActionData, ActionModel};
use crocus::linalg::{Mat, MatRef};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn random_vec(rng: &mut ChaCha8Rng, n: usize, scale: f64) -> Vec<f64> {
    (0..n).map(|_| scale * rng.random_range(-1.0..1.0)).collect()
}

/// max |a − b| ≤ tol · max(1, max |b|)
pub fn assert_mat_close(what: &str, a: MatRef<'_, f64>, b: MatRef<'_, f64>, tol: f64) {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()), "{what}: shapes differ");
    let mut scale: f64 = 1.0;
    let mut err: f64 = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            scale = scale.max(b[(i, j)].abs());
            err = err.max((a[(i, j)] - b[(i, j)]).abs());
        }
    }
    assert!(
        err <= tol * scale,
        "{what}: max error {err:e} > {tol:e}·{scale:e}\nanalytic {a:?}\nnumeric {b:?}"
    );
}

pub fn assert_vec_close(what: &str, a: &[f64], b: &[f64], tol: f64) {
    let am = Mat::from_fn(a.len(), 1, |i, _| a[i]);
    let bm = Mat::from_fn(b.len(), 1, |i, _| b[i]);
    assert_mat_close(what, am.as_ref(), bm.as_ref(), tol);
}

/// Compares every derivative of `model` with the finite-difference wrapper at
/// `(x, u)` (running) and at `x` (terminal).
pub fn check_action_derivatives<M: ActionModel + Clone>(model: &M, x: &[f64], u: &[f64], tol: f64, hessians: bool) {
    let nd = NumDiff::new(model.clone());
    let mut da = model.create_data();
    let mut wa = model.create_workspace();
    let mut dn: ActionData = nd.create_data();
    let mut wn = nd.create_workspace();
    model.calc(&mut da, &mut wa, x, u);
    model.calc_diff(&mut da, &mut wa, x, u);
    nd.calc(&mut dn, &mut wn, x, u);
    nd.calc_diff(&mut dn, &mut wn, x, u);
    let name = model.name();
    assert_vec_close(&format!("{name}: xnext"), &da.xnext, &dn.xnext, 1e-14);
    assert_mat_close(&format!("{name}: Fx"), da.Fx.as_ref(), dn.Fx.as_ref(), tol);
    assert_mat_close(&format!("{name}: Fu"), da.Fu.as_ref(), dn.Fu.as_ref(), tol);
    assert_vec_close(&format!("{name}: Lx"), &da.Lx, &dn.Lx, tol);
    assert_vec_close(&format!("{name}: Lu"), &da.Lu, &dn.Lu, tol);
    if hessians {
        assert_mat_close(&format!("{name}: Lxx"), da.Lxx.as_ref(), dn.Lxx.as_ref(), tol);
        assert_mat_close(&format!("{name}: Lxu"), da.Lxu.as_ref(), dn.Lxu.as_ref(), tol);
        assert_mat_close(&format!("{name}: Luu"), da.Luu.as_ref(), dn.Luu.as_ref(), tol);
    }
    // Terminal.
    model.calc_terminal(&mut da, &mut wa, x);
    model.calc_diff_terminal(&mut da, &mut wa, x);
    nd.calc_terminal(&mut dn, &mut wn, x);
    nd.calc_diff_terminal(&mut dn, &mut wn, x);
    assert_vec_close(&format!("{name} (terminal): Lx"), &da.Lx, &dn.Lx, tol);
    assert_mat_close(
        &format!("{name} (terminal): Lxx"),
        da.Lxx.as_ref(),
        dn.Lxx.as_ref(),
        tol,
    );
}

/// A number of a reference fixture: a JSON number or one of the strings
/// `"inf"`, `"-inf"`, `"nan"` (how the references store non-finite values).
pub fn json_num(v: &serde_json::Value) -> f64 {
    match v {
        serde_json::Value::Number(n) => n.as_f64().unwrap(),
        serde_json::Value::String(s) => match s.as_str() {
            "inf" => f64::INFINITY,
            "-inf" => f64::NEG_INFINITY,
            "nan" => f64::NAN,
            _ => panic!("not a number: {s}"),
        },
        _ => panic!("not a number: {v}"),
    }
}

/// An array of [`json_num`]s.
pub fn json_nums(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(json_num).collect()
}

/// A Crocoddyl Solo12 reference (`tests/fixtures/crocoddyl_solo12/<name>.json`).
pub fn solo12_reference(name: &str) -> serde_json::Value {
    let path = format!(
        "{}/tests/fixtures/crocoddyl_solo12/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Asserts that a solve matches a Crocoddyl reference entry (`final_cost`,
/// `iterations` = callback calls = iter + 1 at convergence): converged, cost
/// to 1e-6 relative, iterations ±1.
pub fn assert_matches_crocoddyl(what: &str, report: &crocus::solver::SolveReport, reference: &serde_json::Value) {
    let cost = json_num(&reference["final_cost"]);
    let iterations = reference["iterations"].as_u64().unwrap() as i64;
    assert!(report.converged(), "{what} did not converge: {report:?}");
    assert!(
        (report.cost - cost).abs() / cost < 1e-6,
        "{what}: final cost {} vs Crocoddyl {cost}",
        report.cost
    );
    assert!(
        (report.iter as i64 + 1 - iterations).abs() <= 1,
        "{what}: {} iterations vs Crocoddyl's {iterations}",
        report.iter + 1
    );
}

/// The node of knot `k` of `p`: running for `k < T`, the terminal one at `k = T`.
pub fn knot(p: &crocus::problem::ShootingProblem, k: usize) -> &dyn crocus::problem::Node {
    if k < p.horizon() {
        p.node(k)
    } else {
        p.terminal()
    }
}

/// Asserts that the quasi-static controls `us` match `reference` knot by knot:
/// the same sizes, and `close(u, reference_u)` for every entry.
pub fn assert_quasi_static_controls(
    name: &str,
    us: &[Vec<f64>],
    reference: &[Vec<f64>],
    close: impl Fn(f64, f64) -> bool,
) {
    for (k, (a, b)) in us.iter().zip(reference).enumerate() {
        assert_eq!(a.len(), b.len(), "{name}: knot {k} nu");
        for (x, z) in a.iter().zip(b) {
            assert!(close(*x, *z), "{name}: quasi-static u at knot {k}: {a:?} vs {b:?}");
        }
    }
}

/// One `#[test]` for each of the four Solo12 reference problems (`trot`,
/// `trot_stock`, `jump`, `swing`), each calling `$check(name)`.
#[macro_export]
macro_rules! solo12_tests {
    ($check:ident) => {
        #[test]
        fn trot() {
            $check("trot");
        }

        #[test]
        fn trot_stock() {
            $check("trot_stock");
        }

        #[test]
        fn jump() {
            $check("jump");
        }

        #[test]
        fn swing() {
            $check("swing");
        }
    };
}

/// Runs the `crocus` binary: (exit code, stdout, stderr).
pub fn crocus_cli(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_crocus"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A fresh directory `crocus-<tag>-<pid>-<name>` under the system's temporary directory.
pub fn fresh_dir(tag: &str, name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("crocus-{tag}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

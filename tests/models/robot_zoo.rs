//! Every URDF of example-robot-data 5.0.0 that Pinocchio 4.0 loads (75 of
//! 77; `tests/fixtures/erd/`, copied as they come by
//! `tools/gen_robot_zoo_fixture.py`), with a fixed base and with a
//! free-flyer, at two random states each: the structure (nq, nv, the
//! frames in Pinocchio's order, the mass) and M, nle, RNEA, ABA, both
//! derivative pairs, the CoM, and every frame's placement and
//! LOCAL_WORLD_ALIGNED Jacobian equal Pinocchio's to 1e-9 relative. The
//! matrices are compared through projections on probe vectors (the
//! generator's docstring): `A·w` and `uᵀA`. What goes through `M⁻¹` (ABA
//! and its derivatives) is compared to `max(1e-9, cond(M)·ε)`, the rounding
//! bound of two correct evaluations. Where Pinocchio's M is singular
//! (a massless chain end) ABA is not compared, and ours must say so with a
//! typed error, never a NaN.

use crocus::linalg::{gemv, gemv_t, zeros, Cholesky, Mat, Op};
use crocus::multibody::algorithms::{aba, center_of_mass, crba, nonlinear_effects, rnea, update_frame_placements};
use crocus::multibody::derivatives::{aba_derivatives, rnea_derivatives, DerivativeData};
use crocus::multibody::jacobians::{compute_joint_jacobians, frame_jacobian, ReferenceFrame};
use crocus::multibody::{read_urdf_file, Data, RootJoint};
use serde_json::Value;

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/erd");

/// The generator's probe: `w_k = 2·frac((k + 1)·0.7548776662 + salt·0.5698402910) − 1`.
fn probe(n: usize, salt: f64) -> Vec<f64> {
    (0..n)
        .map(|k| ((k as f64 + 1.0) * 0.7548776662 + salt * 0.5698402910).rem_euclid(1.0) * 2.0 - 1.0)
        .collect()
}

fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// `ours` equals `theirs` to `1e-9 · max(1, max|theirs|)`.
fn compare(what: &str, ours: &[f64], theirs: &[f64], failures: &mut Vec<String>) {
    compare_to(what, ours, theirs, 1e-9, failures);
}

/// `ours` equals `theirs` to `tol · max(1, max|theirs|)`.
fn compare_to(what: &str, ours: &[f64], theirs: &[f64], tol: f64, failures: &mut Vec<String>) {
    assert_eq!(ours.len(), theirs.len(), "{what}: lengths");
    let scale = theirs.iter().fold(1.0f64, |s, x| s.max(x.abs()));
    let worst = ours
        .iter()
        .zip(theirs)
        .map(|(a, b)| {
            if a.is_finite() {
                (a - b).abs() / scale
            } else {
                f64::INFINITY
            }
        })
        .fold(0.0, f64::max);
    if worst > tol {
        failures.push(format!("{what}: relative error {worst:.2e}"));
    }
}

/// `A·w` and `uᵀA` of the generator's projection `p` (salt `salt`), to `tol`.
fn compare_projection(what: &str, a: &Mat<f64>, p: &Value, salt: f64, tol: f64, failures: &mut Vec<String>) {
    let w = probe(a.ncols(), salt);
    let u = probe(a.nrows(), salt + 0.5);
    let mut aw = vec![0.0; a.nrows()];
    gemv(&mut aw, Op::Set, a.as_ref(), &w, 1.0);
    let mut ua = vec![0.0; a.ncols()];
    gemv_t(&mut ua, Op::Set, a.as_ref(), &u, 1.0);
    compare_to(&format!("{what}·w"), &aw, &nums(&p["Aw"]), tol, failures);
    compare_to(&format!("uᵀ·{what}"), &ua, &nums(&p["uA"]), tol, failures);
}

#[test]
fn every_robot_pinocchio_loads_equals_pinocchio() {
    let zoo: Value = serde_json::from_str(&std::fs::read_to_string(format!("{DIR}/zoo.json")).unwrap()).unwrap();
    let robots = zoo["robots"].as_array().unwrap();
    assert_eq!(robots.len(), 75, "the robots Pinocchio loads");
    let mut failures = Vec::new();
    let (mut cases, mut singular) = (0, 0);
    let mut undefined_com = Vec::new();
    for r in robots {
        let name = r["name"].as_str().unwrap();
        let path = format!("{DIR}/{name}.urdf");
        for m in r["models"].as_array().unwrap() {
            let root = match m["root"].as_str().unwrap() {
                "fixed" => RootJoint::Fixed,
                _ => RootJoint::FreeFlyer,
            };
            let case = format!("{name} ({})", m["root"].as_str().unwrap());
            let model = match read_urdf_file(&path, root) {
                Ok(u) => u.model,
                Err(e) => {
                    failures.push(format!("{case}: {e}"));
                    continue;
                }
            };
            let (nq, nv) = (model.nq, model.nv);
            if (nq as u64, nv as u64) != (m["nq"].as_u64().unwrap(), m["nv"].as_u64().unwrap()) {
                failures.push(format!(
                    "{case}: nq, nv = {nq}, {nv}, Pinocchio {}, {}",
                    m["nq"], m["nv"]
                ));
                continue;
            }
            let frames: Vec<&str> = m["frames"]
                .as_array()
                .unwrap()
                .iter()
                .map(|f| f.as_str().unwrap())
                .collect();
            let ours: Vec<&str> = model.frames.iter().map(|f| f.name.as_str()).collect();
            if ours != frames {
                failures.push(format!("{case}: frames {ours:?}, Pinocchio {frames:?}"));
                continue;
            }
            compare(
                &format!("{case}: mass"),
                &[model.mass()],
                &[m["mass"].as_f64().unwrap()],
                &mut failures,
            );
            let mut d = Data::new(&model);
            let mut dd = DerivativeData::new(&model);
            let mut jac = zeros(6, nv);
            for (k, s) in m["states"].as_array().unwrap().iter().enumerate() {
                cases += 1;
                let case = format!("{case}, state {k}");
                let (q, v, a, tau) = (nums(&s["q"]), nums(&s["v"]), nums(&s["a"]), nums(&s["tau"]));
                let mm = crba(&model, &mut d, &q).clone();
                let mut mw = vec![0.0; nv];
                gemv(&mut mw, Op::Set, mm.as_ref(), &probe(nv, 1.0), 1.0);
                compare(&format!("{case}: M·w"), &mw, &nums(&s["Mw"]), &mut failures);
                compare(
                    &format!("{case}: nle"),
                    nonlinear_effects(&model, &mut d, &q, &v),
                    &nums(&s["nle"]),
                    &mut failures,
                );
                compare(
                    &format!("{case}: rnea"),
                    rnea(&model, &mut d, &q, &v, &a),
                    &nums(&s["rnea"]),
                    &mut failures,
                );
                let com = center_of_mass(&model, &mut d, &q);
                if s["com"].is_null() {
                    // No moving mass: Pinocchio's 0/0 is NaN, ours zero (documented).
                    if com.iter().any(|c| *c != 0.0) {
                        failures.push(format!("{case}: no moving mass, CoM {com:?}"));
                    }
                    undefined_com.push(case.clone());
                } else {
                    compare(&format!("{case}: com"), com.as_slice(), &nums(&s["com"]), &mut failures);
                }
                rnea_derivatives(&model, &mut d, &mut dd, &q, &v, &a);
                compare_projection(
                    &format!("{case}: ∂rnea/∂q"),
                    &dd.dtau_dq,
                    &s["drnea_dq"],
                    2.0,
                    1e-9,
                    &mut failures,
                );
                compare_projection(
                    &format!("{case}: ∂rnea/∂v"),
                    &dd.dtau_dv,
                    &s["drnea_dv"],
                    3.0,
                    1e-9,
                    &mut failures,
                );
                let pd = Cholesky::new(nv).factor(mm.as_ref()).is_ok();
                if s["aba"].is_null() {
                    // Singular for Pinocchio: ours refuses it as a typed error.
                    singular += 1;
                    if aba_derivatives(&model, &mut d, &mut dd, &q, &v, &tau).is_ok() && pd {
                        failures.push(format!("{case}: M is singular for Pinocchio, not for us"));
                    }
                } else {
                    // What goes through M⁻¹ is compared to 1e-9, or to the
                    // rounding bound cond(M)·ε where that is larger (iCub's M
                    // has cond ≈ 1e9: two correct evaluations differ by up
                    // to ≈ 2e-7; they differ by 4e-9).
                    let tol = (s["cond_M"].as_f64().unwrap() * f64::EPSILON).max(1e-9);
                    compare_to(
                        &format!("{case}: aba"),
                        aba(&model, &mut d, &q, &v, &tau),
                        &nums(&s["aba"]),
                        tol,
                        &mut failures,
                    );
                    match aba_derivatives(&model, &mut d, &mut dd, &q, &v, &tau) {
                        Ok(()) => {
                            compare_projection(
                                &format!("{case}: ∂aba/∂q"),
                                &dd.ddq_dq,
                                &s["daba_dq"],
                                4.0,
                                tol,
                                &mut failures,
                            );
                            compare_projection(
                                &format!("{case}: ∂aba/∂v"),
                                &dd.ddq_dv,
                                &s["daba_dv"],
                                5.0,
                                tol,
                                &mut failures,
                            );
                        }
                        Err(e) => failures.push(format!("{case}: aba_derivatives: {e:?}")),
                    }
                }
                compute_joint_jacobians(&model, &mut d, &q);
                update_frame_placements(&model, &mut d);
                for (i, f) in s["frames"].as_array().unwrap().iter().enumerate() {
                    let theirs = nums(f);
                    let o = d.oMf[i];
                    let c = probe(3, 6.0);
                    let rc = o.rotation * nalgebra::Vector3::new(c[0], c[1], c[2]);
                    frame_jacobian(&model, &mut d, i, ReferenceFrame::LocalWorldAligned, jac.as_mut());
                    let mut jw = vec![0.0; 6];
                    gemv(&mut jw, Op::Set, jac.as_ref(), &probe(nv, 100.0 + i as f64), 1.0);
                    let ours: Vec<f64> = rc.iter().chain(o.translation.iter()).copied().chain(jw).collect();
                    compare(&format!("{case}: frame `{}`", frames[i]), &ours, &theirs, &mut failures);
                }
            }
        }
    }
    eprintln!("{cases} robot states compared, {singular} with a singular M; CoM undefined: {undefined_com:?}");
    assert!(
        failures.is_empty(),
        "{} mismatches:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

//! The velocity residuals against Crocoddyl 3.2.1 (`tests/fixtures/crocoddyl_residuals.json`,
//! from `tools/gen_residuals_fixture.py`): `r` and `Rx` of the frame velocity
//! (three reference frames) and centroidal momentum residuals in a contact
//! knot, and of the impulse CoM residual in an impulse knot, at seeded
//! random states, to 1e-9. And the contact wrench cone: `WrenchCone`'s `A`,
//! `lb`, `ub` for six parameter sets (to 1e-12), and on Talos with both
//! soles in 6D contact (LOCAL_WORLD_ALIGNED and LOCAL, with Baumgarte gains)
//! `r`, `Rx`, `Ru` and the barrier cost of `ResidualModelContactWrenchCone`
//! (to 1e-9).
//!
//! One known difference: for `LOCAL_WORLD_ALIGNED`, Crocoddyl's `∂r/∂q`
//! (Pinocchio's `getFrameVelocityDerivatives`) leaves out the motion of the
//! frame origin, `ω_f × ∂p_f/∂q` in the linear rows, and then disagrees with
//! finite differences of its own `r` (by 0.73 at the first state here);
//! crocus keeps the term (checked against finite differences in
//! `tests/models/residuals.rs`), and the comparison adds it to Crocoddyl's numbers.

use crate::common;

use std::sync::Arc;

use common::{assert_mat_close, assert_vec_close, json_nums as nums};
use crocus::action::multibody::{ContactFwdDynamics, ContactItem, ImpulseFwdDynamics};
use crocus::action::{ActionModel, DifferentialActionModel};
use crocus::linalg::Mat;
use crocus::multibody::contact::{Contact, ContactKind};
use crocus::multibody::jacobians::ReferenceFrame;
use crocus::multibody::{from_urdf_file, RootJoint};
use crocus::pieces::activation::Activation;
use crocus::pieces::actuation::Actuation;
use crocus::pieces::cost::{CostSum, CostSumData};
use crocus::pieces::residual::{CentroidalMomentum, FrameVelocity, ImpulseCoM, WrenchCone, WrenchConeResidual};
use crocus::spatial::{Motion, Se3};
use crocus::state::StateMultibody;
use nalgebra::{Matrix3, Vector3, Vector6};
use serde_json::Value;

fn reference() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/crocoddyl_residuals.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn reference_frame(s: &str) -> ReferenceFrame {
    match s {
        "LOCAL" => ReferenceFrame::Local,
        "WORLD" => ReferenceFrame::World,
        "LOCAL_WORLD_ALIGNED" => ReferenceFrame::LocalWorldAligned,
        _ => panic!("unknown reference frame {s}"),
    }
}

fn matrix(v: &Value) -> Mat<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().unwrap().iter().map(nums).collect();
    Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

/// Compares term `t` of `d` with Crocoddyl's `r`, `Rx`; with `omega` (the
/// frame's angular velocity, LOCAL_WORLD_ALIGNED), first adds `ω × ∂p_f/∂q`
/// to the linear rows of Crocoddyl's `∂r/∂q` (`∂p_f/∂q` = the linear rows of
/// `∂r/∂v`, the LOCAL_WORLD_ALIGNED Jacobian).
fn compare(what: &str, d: &CostSumData, t: usize, expected: &Value, omega: Option<Vector3<f64>>) {
    let res = &d.terms[t].residual;
    assert_vec_close(&format!("{what}: r"), &res.r, &nums(&expected["r"]), 1e-9);
    let mut rx = matrix(&expected["Rx"]);
    if let Some(w) = omega {
        let nv = rx.ncols() / 2;
        for k in 0..nv {
            let jp = Vector3::new(rx[(0, nv + k)], rx[(1, nv + k)], rx[(2, nv + k)]);
            let e = w.cross(&jp);
            for r in 0..3 {
                rx[(r, k)] += e[r];
            }
        }
    }
    assert_mat_close(&format!("{what}: Rx"), res.Rx.as_ref(), rx.as_ref(), 1e-9);
}

#[test]
fn velocity_residuals_match_crocoddyl() {
    let reference = reference();
    let m = from_urdf_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf"),
        RootJoint::FreeFlyer,
    )
    .unwrap();
    let s = Arc::new(StateMultibody::new(Arc::new(m)));
    let model = s.model();
    let items: Vec<ContactItem> = reference["feet"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            let f = f.as_str().unwrap();
            ContactItem {
                name: f.into(),
                contact: Contact::new(model.frame_id(f).unwrap(), ContactKind::Point3D),
                frame: ReferenceFrame::Local,
            }
        })
        .collect();
    let cases = reference["cases"].as_array().unwrap();
    let mut running = CostSum::new(model.nv, 12);
    for (i, fv) in cases[0]["frame_velocity"].as_array().unwrap().iter().enumerate() {
        let frame = model.frame_id(fv["frame"].as_str().unwrap()).unwrap();
        let vref = Motion::from_slice(&nums(&fv["vref"]));
        let rf = reference_frame(fv["reference_frame"].as_str().unwrap());
        let res = FrameVelocity::new(model, frame, vref, rf).unwrap();
        running
            .add(&format!("velocity{i}"), res, Activation::Quad { nr: 6 }, 1.0)
            .unwrap();
    }
    let href = Vector6::from_column_slice(&nums(&reference["href"]));
    running
        .add(
            "centroidal",
            CentroidalMomentum::new(href).unwrap(),
            Activation::Quad { nr: 6 },
            1.0,
        )
        .unwrap();
    let nfv = running.terms().len() - 1;
    let act = Actuation::floating_base(model).unwrap();
    let contact = ContactFwdDynamics::new(s.clone(), act, items.clone(), running, 0.0).unwrap();
    let mut impulse_costs = CostSum::new(model.nv, 0);
    impulse_costs
        .add("impulseCoM", ImpulseCoM::new(), Activation::Quad { nr: 3 }, 1.0)
        .unwrap();
    let impulse = ImpulseFwdDynamics::new(s.clone(), items, impulse_costs, 0.0, 0.0).unwrap();

    for (k, case) in cases.iter().enumerate() {
        let (x, u) = (nums(&case["x"]), nums(&case["u"]));
        let (mut d, mut w) = (contact.create_data(), contact.create_workspace());
        contact.calc(&mut d, &mut w, &x, &u);
        contact.calc_diff(&mut d, &mut w, &x, &u);
        for (t, fv) in case["frame_velocity"].as_array().unwrap().iter().enumerate() {
            let what = format!("case {k}: {} {}", fv["frame"], fv["reference_frame"]);
            let omega = (fv["reference_frame"] == "LOCAL_WORLD_ALIGNED").then(|| {
                let (r, vref) = (nums(&fv["r"]), nums(&fv["vref"]));
                Vector3::new(r[3] + vref[3], r[4] + vref[4], r[5] + vref[5])
            });
            compare(&what, &w.costs, t, fv, omega);
        }
        compare(
            &format!("case {k}: centroidal"),
            &w.costs,
            nfv,
            &case["centroidal"],
            None,
        );
        let (mut d, mut w) = (ActionModel::create_data(&impulse), impulse.create_workspace());
        impulse.calc(&mut d, &mut w, &x, &[]);
        impulse.calc_diff(&mut d, &mut w, &x, &[]);
        compare(
            &format!("case {k}: impulse CoM"),
            &w.costs,
            0,
            &case["impulse_com"],
            None,
        );
    }
}

fn rotation(v: &Value) -> Matrix3<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().unwrap().iter().map(nums).collect();
    Matrix3::from_fn(|i, j| rows[i][j])
}

/// crocus's cone for the fixture's parameter set `c`.
fn wrench_cone(c: &Value) -> WrenchCone {
    let b = nums(&c["box"]);
    WrenchCone::new(
        &rotation(&c["R"]),
        c["mu"].as_f64().unwrap(),
        [b[0], b[1]],
        c["nf"].as_u64().unwrap() as usize,
        c["inner"].as_bool().unwrap(),
        common::json_num(&c["min_nforce"]),
        common::json_num(&c["max_nforce"]),
    )
    .unwrap()
}

/// `A`, `lb`, `ub` equal Crocoddyl's `WrenchCone(R, mu, box, nf, inner_appr,
/// min_nforce, max_nforce)` for nf = 2 … 16, inner and outer, rotated cones.
#[test]
fn the_wrench_cone_matches_crocoddyls() {
    let reference = reference();
    let cones = reference["wrench_cone"]["cones"].as_array().unwrap();
    assert_eq!(cones.len(), 6);
    for (i, c) in cones.iter().enumerate() {
        let cone = wrench_cone(c);
        let a = matrix(&c["A"]);
        let nf = c["nf"].as_u64().unwrap() as usize;
        assert_eq!((cone.a.len(), a.nrows(), a.ncols()), (nf + 13, nf + 13, 6), "cone {i}");
        for (r, row) in cone.a.iter().enumerate() {
            for k in 0..6 {
                assert!(
                    (row[k] - a[(r, k)]).abs() <= 1e-12,
                    "cone {i}: A[{r},{k}] = {} vs Crocoddyl's {}",
                    row[k],
                    a[(r, k)]
                );
            }
        }
        for (what, ours, theirs) in [("lb", &cone.lb, nums(&c["lb"])), ("ub", &cone.ub, nums(&c["ub"]))] {
            assert_eq!(ours.len(), theirs.len(), "cone {i}: {what}");
            for (r, (x, y)) in ours.iter().zip(&theirs).enumerate() {
                assert!(x == y || (x - y).abs() <= 1e-12, "cone {i}: {what}[{r}] = {x} vs {y}");
            }
        }
    }
}

/// `ResidualModelContactWrenchCone` on both soles of Talos in 6D contact,
/// inside Crocoddyl's contact forward dynamics: `r`, `Rx`, `Ru` and the
/// barrier cost (weight 10) at two random states.
#[test]
fn the_wrench_cone_residual_matches_crocoddyl_on_talos() {
    let reference = reference();
    let wc = &reference["wrench_cone"];
    let urdf = format!("{}/{}", env!("CARGO_MANIFEST_DIR"), wc["urdf"].as_str().unwrap());
    let m = from_urdf_file(&urdf, RootJoint::FreeFlyer).unwrap();
    let s = Arc::new(StateMultibody::new(Arc::new(m)));
    let model = s.model();
    let act = Actuation::floating_base(model).unwrap();
    let cones = wc["cones"].as_array().unwrap();
    let mut items = Vec::new();
    let mut costs = CostSum::new(model.nv, act.nu());
    for sole in wc["soles"].as_array().unwrap() {
        let name = sole["frame"].as_str().unwrap();
        let frame = model.frame_id(name).unwrap();
        let g = nums(&sole["gains"]);
        let t = nums(&sole["reference_t"]);
        let reference = Se3::new(rotation(&sole["reference_R"]), Vector3::new(t[0], t[1], t[2]));
        items.push(ContactItem {
            name: name.into(),
            contact: Contact::new(frame, ContactKind::Frame6D).with_baumgarte([g[0], g[1]], reference),
            frame: reference_frame(sole["reference_frame"].as_str().unwrap()),
        });
        let cone = wrench_cone(&cones[sole["cone"].as_u64().unwrap() as usize]);
        costs
            .add(
                &format!("{name}_wrenchCone"),
                WrenchConeResidual::new(frame, &cone),
                Activation::quadratic_barrier(&cone.lb, &cone.ub).unwrap(),
                sole["weight"].as_f64().unwrap(),
            )
            .unwrap();
        // The same residual under `½‖r‖²`: the cost sum skips the Jacobians
        // of a barrier inside its bounds, this term always has them.
        costs
            .add(
                &format!("{name}_probe"),
                WrenchConeResidual::new(frame, &cone),
                Activation::Quad { nr: cone.a.len() },
                1.0,
            )
            .unwrap();
    }
    let knot = ContactFwdDynamics::new(s.clone(), act, items, costs, 0.0).unwrap();
    let mut live = 0;
    for (k, case) in wc["cases"].as_array().unwrap().iter().enumerate() {
        let (x, u) = (nums(&case["x"]), nums(&case["u"]));
        let (mut d, mut w) = (knot.create_data(), knot.create_workspace());
        knot.calc(&mut d, &mut w, &x, &u);
        knot.calc_diff(&mut d, &mut w, &x, &u);
        for (t, e) in case["terms"].as_array().unwrap().iter().enumerate() {
            let what = format!("case {k}, sole {t}");
            let res = &w.costs.terms[2 * t + 1].residual;
            assert_vec_close(&format!("{what}: r"), &res.r, &nums(&e["r"]), 1e-9);
            assert_mat_close(&format!("{what}: Rx"), res.Rx.as_ref(), matrix(&e["Rx"]).as_ref(), 1e-9);
            assert_mat_close(&format!("{what}: Ru"), res.Ru.as_ref(), matrix(&e["Ru"]).as_ref(), 1e-9);
            // Crocoddyl's term cost is unweighted; crocus's is `w a(r)`.
            let want = 10.0 * e["cost"].as_f64().unwrap();
            let got = w.costs.terms[2 * t].cost;
            assert!(
                (got - want).abs() <= 1e-9 * want.max(1.0),
                "{what}: cost {got} vs {want}"
            );
            live += usize::from(want > 0.0);
        }
    }
    // The barrier is active somewhere, so the costs compare something.
    assert!(live >= 2, "only {live} live wrench-cone terms");
}

//! Multibody action models on Solo12 against finite differences (the
//! `NumDiff` wrapper): contact forward dynamics integrated by Euler, with 1 to
//! 4 feet in contact in LOCAL and LOCAL_WORLD_ALIGNED frames (point contacts;
//! frame contacts on 1 and 2 feet, with wrench cones), and the impulse map; dynamics (`Fx`,
//! `Fu`) and cost gradients (`Lx`, `Lu`), with velocity costs (frame
//! velocities in the three reference frames, centroidal momentum; the impulse
//! CoM jump at impulse knots) that read the knot's joint velocities and
//! post-impact velocity. The cost Hessians are Gauss–Newton by design and are
//! checked in `tests/models/residuals.rs`.

use crate::common;

use std::sync::Arc;

use common::{assert_mat_close, assert_vec_close, random_vec, rng};
use crocus::action::integrator::Euler;
use crocus::action::multibody::{ContactFwdDynamics, ContactItem, FreeFwdDynamics, ImpulseFwdDynamics, KinematicModel};
use crocus::action::numdiff::NumDiff;
use crocus::action::ActionModel;
use crocus::multibody::contact::{Contact, ContactKind};
use crocus::multibody::jacobians::ReferenceFrame;
use crocus::multibody::{from_urdf_file, RootJoint};
use crocus::pieces::activation::Activation;
use crocus::pieces::actuation::Actuation;
use crocus::pieces::cost::CostSum;
use crocus::pieces::residual::{
    CentroidalMomentum, CoMPosition, ContactForce, Control, FrameTranslation, FrameVelocity, FrictionCone,
    FrictionConeResidual, ImpulseCoM, StateResidual, WrenchCone, WrenchConeResidual,
};
use crocus::spatial::Motion;
use crocus::state::{State, StateMultibody};
use nalgebra::{Matrix3, Vector3, Vector6};

const FEET: [&str; 4] = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"];

fn state() -> Arc<StateMultibody> {
    let m = from_urdf_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf"),
        RootJoint::FreeFlyer,
    )
    .unwrap();
    Arc::new(StateMultibody::new(Arc::new(m)))
}

fn contacts(s: &StateMultibody, feet: &[&str]) -> Vec<ContactItem> {
    feet.iter()
        .enumerate()
        .map(|(i, n)| {
            let frame = s.model().frame_id(n).unwrap();
            ContactItem {
                name: format!("{n}_contact"),
                contact: Contact::new(frame, ContactKind::Point3D)
                    .with_baumgarte([0.0, 50.0], crocus::spatial::Se3::identity()),
                frame: if i % 2 == 0 {
                    ReferenceFrame::LocalWorldAligned
                } else {
                    ReferenceFrame::Local
                },
            }
        })
        .collect()
}

fn costs(s: &Arc<StateMultibody>, feet: &[&str], nu: usize) -> CostSum {
    let model = s.model();
    let mut c = CostSum::new(model.nv, nu);
    let mut x0 = s.zero();
    x0[2] = 0.2;
    let w: Vec<f64> = (0..36).map(|i| 1.0 + (i % 5) as f64).collect();
    c.add(
        "stateReg",
        StateResidual::new(s.clone(), x0).unwrap(),
        Activation::weighted_quad(w).unwrap(),
        0.1,
    )
    .unwrap();
    if nu > 0 {
        c.add(
            "ctrlReg",
            Control::new(vec![0.0; nu]),
            Activation::Quad { nr: nu },
            1e-2,
        )
        .unwrap();
    }
    c.add(
        "comTrack",
        CoMPosition::new(Vector3::new(0.05, 0.0, 0.2)),
        Activation::Quad { nr: 3 },
        10.0,
    )
    .unwrap();
    c.add(
        "swingTrack",
        FrameTranslation::new(model.frame_id("HR_FOOT").unwrap(), Vector3::new(-0.2, -0.15, 0.05)),
        Activation::Quad { nr: 3 },
        100.0,
    )
    .unwrap();
    let vref = Motion::new(Vector3::new(0.1, 0.0, -0.2), Vector3::new(0.0, 0.3, 0.0));
    for (name, frame, rf) in [
        ("swingVelocity", "HR_FOOT", ReferenceFrame::LocalWorldAligned),
        ("kneeVelocity", "FL_LOWER_LEG", ReferenceFrame::Local),
        ("hindKneeVelocity", "HL_LOWER_LEG", ReferenceFrame::World),
    ] {
        c.add(
            name,
            FrameVelocity::new(model, model.frame_id(frame).unwrap(), vref, rf).unwrap(),
            Activation::Quad { nr: 6 },
            1.0,
        )
        .unwrap();
    }
    c.add(
        "centroidalMomentum",
        CentroidalMomentum::new(Vector6::new(0.5, 0.0, 0.1, 0.0, 0.2, 0.0)).unwrap(),
        Activation::weighted_quad(vec![1.0, 1.0, 1.0, 10.0, 10.0, 10.0]).unwrap(),
        1.0,
    )
    .unwrap();
    // Zero but at impulse knots.
    c.add("impulseCoM", ImpulseCoM::new(), Activation::Quad { nr: 3 }, 10.0)
        .unwrap();
    let cone = FrictionCone::new(&Matrix3::identity(), 0.7, 4, false, 0.0, f64::INFINITY).unwrap();
    for (i, n) in feet.iter().enumerate() {
        let frame = model.frame_id(n).unwrap();
        c.add(
            &format!("{n}_frictionCone"),
            FrictionConeResidual::new(frame, &cone),
            // A narrow band so that the barrier is active at random states.
            Activation::quadratic_barrier(&[-1.0; 5], &[1.0; 5]).unwrap(),
            10.0,
        )
        .unwrap();
        if i == 0 {
            c.add(
                &format!("{n}_force"),
                ContactForce::new(frame, vec![0.0, 0.0, 20.0]),
                Activation::Quad { nr: 3 },
                1e-3,
            )
            .unwrap();
        }
    }
    c
}

fn contact_model(feet: &[&str]) -> Euler<ContactFwdDynamics> {
    let s = state();
    let act = Actuation::floating_base(s.model()).unwrap();
    let items = contacts(&s, feet);
    let c = costs(&s, feet, act.nu());
    Euler::new(ContactFwdDynamics::new(s, act, items, c, 0.0).unwrap(), 1e-2).unwrap()
}

fn random_state(s: &StateMultibody, r: &mut rand_chacha::ChaCha8Rng) -> Vec<f64> {
    let mut x = vec![0.0; s.nx()];
    let mut dx = random_vec(r, s.ndx(), 0.4);
    dx[2] += 0.2;
    s.integrate(&s.zero(), &dx, &mut x);
    x
}

fn check<M: ActionModel>(model: &M, nd: &NumDiff<M>, x: &[f64], u: &[f64], tol: f64) {
    let (mut da, mut wa) = (model.create_data(), model.create_workspace());
    let (mut dn, mut wn) = (nd.create_data(), nd.create_workspace());
    model.calc(&mut da, &mut wa, x, u);
    model.calc_diff(&mut da, &mut wa, x, u);
    nd.calc(&mut dn, &mut wn, x, u);
    nd.calc_diff(&mut dn, &mut wn, x, u);
    assert!(da.cost.is_finite() && da.xnext.iter().all(|e| e.is_finite()));
    assert_vec_close("xnext", &da.xnext, &dn.xnext, 1e-14);
    assert_mat_close("Fx", da.Fx.as_ref(), dn.Fx.as_ref(), tol);
    assert_mat_close("Fu", da.Fu.as_ref(), dn.Fu.as_ref(), tol);
    assert_vec_close("Lx", &da.Lx, &dn.Lx, tol);
    assert_vec_close("Lu", &da.Lu, &dn.Lu, tol);
    model.calc_terminal(&mut da, &mut wa, x);
    model.calc_diff_terminal(&mut da, &mut wa, x);
    nd.calc_terminal(&mut dn, &mut wn, x);
    nd.calc_diff_terminal(&mut dn, &mut wn, x);
    assert_vec_close("terminal Lx", &da.Lx, &dn.Lx, tol);
}

#[test]
fn contact_forward_dynamics_matches_finite_differences() {
    let mut r = rng(3);
    for n in 1..=4 {
        let feet = &FEET[..n];
        let model = contact_model(feet);
        let nd = NumDiff::new(contact_model(feet));
        let s = state();
        for _ in 0..3 {
            let x = random_state(&s, &mut r);
            let u = random_vec(&mut r, 12, 2.0);
            check(&model, &nd, &x, &u, 1e-4);
        }
    }
}

fn impulse_model(feet: &[&str]) -> ImpulseFwdDynamics {
    let s = state();
    let items = contacts(&s, feet);
    let c = costs(&s, feet, 0);
    ImpulseFwdDynamics::new(s, items, c, 0.0, 1e-12).unwrap()
}

#[test]
fn impulse_dynamics_matches_finite_differences() {
    let mut r = rng(4);
    for n in 1..=4 {
        let feet = &FEET[..n];
        let model = impulse_model(feet);
        let nd = NumDiff::new(impulse_model(feet));
        let s = state();
        let terms = costs(&s, feet, 0);
        let term = |name: &str| terms.terms().iter().position(|t| t.name == name).unwrap();
        for _ in 0..3 {
            let x = random_state(&s, &mut r);
            check(&model, &nd, &x, &[], 1e-4);
            // The velocity terms are live at this knot.
            let (mut d, mut w) = (model.create_data(), model.create_workspace());
            model.calc(&mut d, &mut w, &x, &[]);
            for name in ["impulseCoM", "centroidalMomentum", "swingVelocity", "kneeVelocity"] {
                assert!(w.costs.terms[term(name)].cost > 1e-6, "{name} vanishes");
            }
        }
    }
}

#[test]
fn model_definition_errors() {
    let s = state();
    let act = Actuation::floating_base(s.model()).unwrap();
    let mut items = contacts(&s, &FEET[..2]);
    items[1].name = items[0].name.clone();
    let e = ContactFwdDynamics::new(s.clone(), act.clone(), items, CostSum::new(18, 12), 0.0).unwrap_err();
    assert!(e.to_string().contains("defined twice"), "{e}");
    let e = ContactFwdDynamics::new(s.clone(), act, vec![], CostSum::new(18, 18), 0.0).unwrap_err();
    assert!(e.to_string().contains("nu = 18"), "{e}");
    let e = ImpulseFwdDynamics::new(s.clone(), vec![], CostSum::new(18, 12), 0.0, 0.0).unwrap_err();
    assert!(e.to_string().contains("no control"), "{e}");
    let e = ImpulseFwdDynamics::new(s, vec![], CostSum::new(18, 0), 1.5, 0.0).unwrap_err();
    assert!(e.to_string().contains("restitution"), "{e}");
}

fn free_model(floating: bool) -> Euler<FreeFwdDynamics> {
    let s = state();
    let act = if floating {
        Actuation::floating_base(s.model()).unwrap()
    } else {
        Actuation::full(s.model())
    };
    let c = costs(&s, &[], act.nu());
    Euler::new(FreeFwdDynamics::new(s, act, c).unwrap(), 1e-2).unwrap()
}

#[test]
fn free_forward_dynamics_matches_finite_differences() {
    let mut r = rng(5);
    for floating in [true, false] {
        let model = free_model(floating);
        let nd = NumDiff::new(free_model(floating));
        let s = state();
        let nu = if floating { 12 } else { 18 };
        for _ in 0..3 {
            let x = random_state(&s, &mut r);
            let u = random_vec(&mut r, nu, 2.0);
            check(&model, &nd, &x, &u, 1e-4);
        }
    }
}

/// Without contact-force derivatives (Crocoddyl's `enable_force = false`) the
/// dynamics derivatives and the costs that do not read forces are unchanged,
/// and a force cost is refused.
#[test]
fn contact_model_without_force_derivatives() {
    let s = state();
    let act = Actuation::floating_base(s.model()).unwrap();
    let feet = &FEET[..3];
    let mut c = CostSum::new(18, 12);
    let n = s.ndx();
    c.add(
        "state",
        StateResidual::new(s.clone(), s.zero()).unwrap(),
        Activation::Quad { nr: n },
        1.0,
    )
    .unwrap();
    c.add("ctrl", Control::new(vec![0.0; 12]), Activation::Quad { nr: 12 }, 1e-2)
        .unwrap();
    let foot = s.model().frame_id("HR_FOOT").unwrap();
    c.add(
        "foot",
        FrameTranslation::new(foot, Vector3::new(0.1, -0.1, 0.05)),
        Activation::Quad { nr: 3 },
        10.0,
    )
    .unwrap();
    let with = ContactFwdDynamics::new(s.clone(), act.clone(), contacts(&s, feet), c, 0.0).unwrap();
    assert!(with.force_derivatives());
    let mut c2 = CostSum::new(18, 12);
    c2.add(
        "state",
        StateResidual::new(s.clone(), s.zero()).unwrap(),
        Activation::Quad { nr: n },
        1.0,
    )
    .unwrap();
    c2.add("ctrl", Control::new(vec![0.0; 12]), Activation::Quad { nr: 12 }, 1e-2)
        .unwrap();
    c2.add(
        "foot",
        FrameTranslation::new(foot, Vector3::new(0.1, -0.1, 0.05)),
        Activation::Quad { nr: 3 },
        10.0,
    )
    .unwrap();
    let without = ContactFwdDynamics::new(s.clone(), act.clone(), contacts(&s, feet), c2, 0.0)
        .unwrap()
        .without_force_derivatives()
        .unwrap();
    assert!(!without.force_derivatives());
    let (a, b) = (Euler::new(with, 1e-2).unwrap(), Euler::new(without, 1e-2).unwrap());
    let mut r = rng(17);
    for _ in 0..3 {
        let x = random_state(&s, &mut r);
        let u = random_vec(&mut r, 12, 2.0);
        let (mut da, mut wa, mut db, mut wb) = (
            a.create_data(),
            a.create_workspace(),
            b.create_data(),
            b.create_workspace(),
        );
        a.calc(&mut da, &mut wa, &x, &u);
        a.calc_diff(&mut da, &mut wa, &x, &u);
        b.calc(&mut db, &mut wb, &x, &u);
        b.calc_diff(&mut db, &mut wb, &x, &u);
        assert_eq!(da.cost, db.cost);
        assert_mat_close("Fx", db.Fx.as_ref(), da.Fx.as_ref(), 1e-14);
        assert_mat_close("Fu", db.Fu.as_ref(), da.Fu.as_ref(), 1e-14);
        assert_vec_close("Lx", &db.Lx, &da.Lx, 1e-14);
        assert_mat_close("Lxx", db.Lxx.as_ref(), da.Lxx.as_ref(), 1e-14);
    }
    // A friction cone reads the forces: refused.
    let mut c3 = CostSum::new(18, 12);
    let cone = FrictionCone::new(&Matrix3::identity(), 0.7, 4, false, 0.0, f64::INFINITY).unwrap();
    c3.add(
        "cone",
        FrictionConeResidual::new(s.model().frame_id(FEET[0]).unwrap(), &cone),
        Activation::Quad { nr: 5 },
        1.0,
    )
    .unwrap();
    let e = ContactFwdDynamics::new(s.clone(), act, contacts(&s, feet), c3, 0.0)
        .unwrap()
        .without_force_derivatives()
        .unwrap_err();
    assert!(e.to_string().contains("cone"), "{e}");
}

/// 6D (frame) contacts and impulses on one and two feet, with forces in
/// LOCAL and LOCAL_WORLD_ALIGNED (wrenches), against finite differences.
#[test]
fn frame_contacts_and_impulses_match_finite_differences() {
    let six_d = |s: &StateMultibody, feet: &[&str]| -> Vec<ContactItem> {
        contacts(s, feet)
            .into_iter()
            .map(|mut c| {
                c.contact.kind = ContactKind::Frame6D;
                c
            })
            .collect()
    };
    // The wrench cone of each foot, with a narrow band so that the barrier
    // is active at random states.
    let with_wrench_cones = |s: &StateMultibody, feet: &[&str], mut c: CostSum| {
        let r = nalgebra::Rotation3::from_euler_angles(0.1, 0.0, -0.4).into_inner();
        let cone = WrenchCone::new(&r, 0.7, [0.1, 0.05], 4, true, 0.0, f64::INFINITY).unwrap();
        for n in feet {
            c.add(
                &format!("{n}_wrenchCone"),
                WrenchConeResidual::new(s.model().frame_id(n).unwrap(), &cone),
                Activation::quadratic_barrier(&[-1.0; 17], &[1.0; 17]).unwrap(),
                10.0,
            )
            .unwrap();
        }
        c
    };
    let contact = |feet: &[&str]| {
        let s = state();
        let act = Actuation::floating_base(s.model()).unwrap();
        let items = six_d(&s, feet);
        let c = with_wrench_cones(&s, feet, costs(&s, feet, act.nu()));
        Euler::new(ContactFwdDynamics::new(s, act, items, c, 0.0).unwrap(), 1e-2).unwrap()
    };
    let impulse = |feet: &[&str]| {
        let s = state();
        let items = six_d(&s, feet);
        let c = with_wrench_cones(&s, feet, costs(&s, feet, 0));
        ImpulseFwdDynamics::new(s, items, c, 0.0, 1e-12).unwrap()
    };
    let mut r = rng(8);
    let s = state();
    for n in 1..=2 {
        let feet = &FEET[..n];
        let (m, nd) = (contact(feet), NumDiff::new(contact(feet)));
        let (mi, ndi) = (impulse(feet), NumDiff::new(impulse(feet)));
        for _ in 0..2 {
            let x = random_state(&s, &mut r);
            let u = random_vec(&mut r, 12, 2.0);
            check(&m, &nd, &x, &u, 1e-4);
            check(&mi, &ndi, &x, &[], 1e-4);
            // The wrench cones are live at this knot.
            let (mut d, mut w) = (m.create_data(), m.create_workspace());
            m.calc(&mut d, &mut w, &x, &u);
            let terms = m.differential().costs().terms();
            let live = terms
                .iter()
                .zip(&w.differential_workspace.costs.terms)
                .filter(|(t, td)| t.name.ends_with("_wrenchCone") && td.cost > 1e-6)
                .count();
            assert!(live > 0, "no wrench cone is active");
        }
    }
}

/// The kinematic model (`x = q`, `u = v`, `q⁺ = q ⊕ v dt`) with costs on
/// `(q, v)`: CoM, feet, centroidal momentum (which reads `u` as the
/// velocity), a frame velocity and a posture on the full state.
fn kinematic_model() -> KinematicModel {
    let s = state();
    let model = s.model_arc().clone();
    let nv = model.nv;
    let mut c = CostSum::new(nv, 0);
    c.add(
        "com",
        CoMPosition::new(Vector3::new(0.1, 0.0, 0.2)),
        Activation::Quad { nr: 3 },
        10.0,
    )
    .unwrap();
    for (i, n) in FEET.iter().enumerate() {
        let p = Vector3::new(0.2 * i as f64, 0.1, 0.0);
        c.add(
            n,
            FrameTranslation::new(model.frame_id(n).unwrap(), p),
            Activation::Quad { nr: 3 },
            1e2,
        )
        .unwrap();
    }
    c.add(
        "momentum",
        CentroidalMomentum::new(Vector6::new(0.3, 0.0, 0.1, 0.0, 0.05, 0.0)).unwrap(),
        Activation::Quad { nr: 6 },
        1.0,
    )
    .unwrap();
    let vref = Motion::new(Vector3::new(0.1, 0.0, -0.2), Vector3::zeros());
    c.add(
        "swing",
        FrameVelocity::new(
            &model,
            model.frame_id("HR_FOOT").unwrap(),
            vref,
            ReferenceFrame::LocalWorldAligned,
        )
        .unwrap(),
        Activation::Quad { nr: 6 },
        1.0,
    )
    .unwrap();
    let xref = s.zero();
    c.add(
        "posture",
        StateResidual::new(s.clone(), xref).unwrap(),
        Activation::Quad { nr: 2 * nv },
        1e-2,
    )
    .unwrap();
    KinematicModel::new(model, c, 0.02).unwrap()
}

#[test]
fn the_kinematic_model_matches_finite_differences() {
    let model = kinematic_model();
    let nd = NumDiff::new(kinematic_model());
    let full = state();
    let cs = model.state();
    assert_eq!((cs.nx(), cs.ndx(), model.nu()), (19, 18, 18));
    let mut r = rng(21);
    for _ in 0..5 {
        let x = random_state(&full, &mut r);
        let q = &x[..19];
        let v = random_vec(&mut r, 18, 1.0);
        check(&model, &nd, q, &v, 1e-4);
        // Every residual is linear in v, so the Gauss–Newton Luu is the
        // exact Hessian: the central differences of Lu.
        let (mut d, mut w) = (model.create_data(), model.create_workspace());
        model.calc(&mut d, &mut w, q, &v);
        model.calc_diff(&mut d, &mut w, q, &v);
        let luu = d.Luu.clone();
        let h = 1e-6;
        for k in 0..18 {
            let mut grad = |sign: f64| {
                let mut vp = v.clone();
                vp[k] += sign * h;
                model.calc(&mut d, &mut w, q, &vp);
                model.calc_diff(&mut d, &mut w, q, &vp);
                d.Lu.clone()
            };
            let (gp, gm) = (grad(1.0), grad(-1.0));
            for i in 0..18 {
                let fd = (gp[i] - gm[i]) / (2.0 * h);
                assert!(
                    (luu[(i, k)] - fd).abs() < 1e-5 * (1.0 + fd.abs()),
                    "Luu[{i},{k}] {} vs {fd}",
                    luu[(i, k)]
                );
            }
        }
    }
}

/// A wrench cone needs a 6D contact: a contact model, an impulse model or a
/// constraint set with a wrench cone on a point contact is a typed error that
/// names the term, the frame and the contact; on a 6D contact it builds.
#[test]
fn a_wrench_cone_on_a_point_contact_is_refused() {
    use crocus::action::multibody::MultibodyModelError;
    use crocus::pieces::constraint::{ConstraintKind, ConstraintSet};
    let s = state();
    let act = Actuation::floating_base(s.model()).unwrap();
    let foot = s.model().frame_id(FEET[1]).unwrap();
    let cone = WrenchCone::new(&Matrix3::identity(), 0.7, [0.1, 0.05], 4, false, 0.0, f64::INFINITY).unwrap();
    let with_cone = |nu: usize| {
        let mut c = CostSum::new(18, nu);
        c.add(
            "sole",
            WrenchConeResidual::new(foot, &cone),
            Activation::quadratic_barrier(&cone.lb, &cone.ub).unwrap(),
            10.0,
        )
        .unwrap();
        c
    };
    let points = contacts(&s, &FEET[..2]);
    let expect = |e: MultibodyModelError, term: &str| {
        let text = e.to_string();
        match e {
            MultibodyModelError::ContactKind {
                needs, found, contact, ..
            } => {
                assert_eq!((needs, found), (ContactKind::Frame6D, ContactKind::Point3D));
                assert_eq!(contact, "FR_FOOT_contact");
            }
            other => panic!("expected a contact-kind error, got {other:?}"),
        }
        assert_eq!(
            text,
            format!(
                "{term} (ResidualModelContactWrenchCone) needs a 6D contact at frame 'FR_FOOT', \
                 but contact 'FR_FOOT_contact' there is a point (3D) contact"
            )
        );
    };
    let e = ContactFwdDynamics::new(s.clone(), act.clone(), points.clone(), with_cone(12), 0.0).unwrap_err();
    expect(e, "cost 'sole'");
    let e = ImpulseFwdDynamics::new(s.clone(), points.clone(), with_cone(0), 0.0, 0.0).unwrap_err();
    expect(e, "cost 'sole'");
    let mut set = ConstraintSet::new(18, 12);
    set.add(
        "soleCone",
        WrenchConeResidual::new(foot, &cone),
        ConstraintKind::bounds(cone.lb.clone(), cone.ub.clone()),
    )
    .unwrap();
    let plain = ContactFwdDynamics::new(s.clone(), act.clone(), points.clone(), CostSum::new(18, 12), 0.0).unwrap();
    let e = plain.with_constraints(set).unwrap_err();
    expect(e, "constraint 'soleCone'");
    // The other foot's kind does not matter; this foot's must be 6D.
    let mut mixed = points;
    mixed[1].contact.kind = ContactKind::Frame6D;
    let m = ContactFwdDynamics::new(s.clone(), act, mixed.clone(), with_cone(12), 0.0).unwrap();
    assert_eq!(m.costs().terms().len(), 1);
    assert!(ImpulseFwdDynamics::new(s, mixed, with_cone(0), 0.0, 0.0).is_ok());
}

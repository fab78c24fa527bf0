//! The penalty-contact simulator: the external forces in the ABA, the
//! static deflection on the floor, sticking and sliding on an incline, and
//! the energy of an undamped drop.

use std::sync::Arc;

use crocus::linalg::Mat;
use crocus::multibody::algorithms::{aba, aba_with_forces};
use crocus::multibody::configuration::integrate;
use crocus::multibody::jacobians::{compute_joint_jacobians, get_frame_jacobian, ReferenceFrame};
use crocus::multibody::{from_urdf_file, Data, FrameKind, JointKind, Model, RootJoint};
use crocus::sim::{ContactParams, Integrator, SimParams, Simulator, Terrain};
use crocus::spatial::{Force, Inertia, Se3};
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const G: f64 = 9.81;

/// A free-floating box of mass `m` (0.2 × 0.1 × 0.05 m) with contact
/// points at its four bottom corners.
fn box_model(m: f64, gravity: Vector3<f64>) -> Arc<Model> {
    let mut model = Model::new("box");
    let j = model.add_joint("root", JointKind::FreeFlyer, 0, Se3::identity());
    let (a, b, c) = (0.1, 0.05, 0.025);
    let inertia = Matrix3::from_diagonal(&Vector3::new(
        m * (4.0 * b * b + 4.0 * c * c) / 12.0,
        m * (4.0 * a * a + 4.0 * c * c) / 12.0,
        m * (4.0 * a * a + 4.0 * b * b) / 12.0,
    ));
    model.inertias[j] = Inertia::new(m, Vector3::zeros(), inertia);
    for (k, (sx, sy)) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
        .into_iter()
        .enumerate()
    {
        let p = Se3::new(Matrix3::identity(), Vector3::new(sx * a, sy * b, -c));
        model.add_frame(&format!("corner{k}"), j, p, FrameKind::Body);
    }
    model.gravity.linear = gravity;
    Arc::new(model)
}

const CORNERS: [&str; 4] = ["corner0", "corner1", "corner2", "corner3"];

fn box_at(model: &Arc<Model>, z: f64, params: SimParams) -> Simulator {
    let mut sim = Simulator::new(model.clone(), &CORNERS, Terrain::flat(), params).unwrap();
    let mut q = model.neutral();
    q[2] = z;
    sim.reset(&q, &vec![0.0; model.nv]).unwrap();
    sim
}

fn run(sim: &mut Simulator, seconds: f64) {
    let tau = vec![0.0; sim.model().nv];
    let steps = (seconds / sim.params().dt).round() as usize;
    for _ in 0..steps {
        sim.step(&tau).unwrap();
    }
}

#[test]
fn external_forces_enter_the_aba_as_jacobian_transposes() {
    let model = from_urdf_file("problems/robots/solo12.urdf", RootJoint::FreeFlyer).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut data = Data::new(&model);
    let frame = model.frame_id("FL_FOOT").unwrap();
    for _ in 0..5 {
        let dq: Vec<f64> = (0..model.nv).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut q = vec![0.0; model.nq];
        integrate(&model, &model.neutral(), &dq, &mut q);
        let v: Vec<f64> = (0..model.nv).map(|_| rng.random_range(-1.0..1.0)).collect();
        let tau: Vec<f64> = (0..model.nv).map(|_| rng.random_range(-1.0..1.0)).collect();
        let f = Vector3::new(rng.random_range(-20.0..20.0), rng.random_range(-20.0..20.0), 30.0);
        // The point force at the foot, in the frame of its joint.
        let fr = &model.frames[frame];
        let mut fext = vec![Force::zero(); model.njoints()];
        let a_ext = {
            crocus::multibody::algorithms::forward_kinematics(&model, &mut data, &q);
            let fl = data.oMi[fr.parent_joint].rotation.transpose() * f;
            fext[fr.parent_joint] = Force::new(fl, fr.placement.translation.cross(&fl));
            aba_with_forces(&model, &mut data, &q, &v, &tau, &fext).to_vec()
        };
        compute_joint_jacobians(&model, &mut data, &q);
        let mut jac = Mat::<f64>::zeros(6, model.nv);
        get_frame_jacobian(&model, &data, frame, ReferenceFrame::LocalWorldAligned, jac.as_mut());
        let tau_f: Vec<f64> = (0..model.nv)
            .map(|k| tau[k] + (0..3).map(|r| jac[(r, k)] * f[r]).sum::<f64>())
            .collect();
        let a_ref = aba(&model, &mut data, &q, &v, &tau_f).to_vec();
        let err = a_ext.iter().zip(&a_ref).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(
            err < 1e-9,
            "ABA with the foot force differs from ABA(τ + Jᵀf) by {err:e}"
        );
    }
}

#[test]
fn a_box_settles_at_the_static_spring_deflection() {
    let m = 2.0;
    let model = box_model(m, Vector3::new(0.0, 0.0, -G));
    let mut sim = box_at(&model, 0.025 + 1e-3, SimParams::default());
    run(&mut sim, 1.5);
    let k = ContactParams::default().stiffness;
    let deflection = m * G / (4.0 * k);
    let z = sim.q()[2];
    assert!(
        (z - (0.025 - deflection)).abs() < 1e-8,
        "base height {z}, expected {} (deflection {deflection:e})",
        0.025 - deflection
    );
    assert!(sim.v().iter().all(|v| v.abs() < 1e-6), "not at rest: {:?}", sim.v());
    for c in sim.contacts() {
        assert!((c.force.z - m * G / 4.0).abs() < 1e-5, "corner force {}", c.force);
        assert!(c.force.x.abs() < 1e-6 && c.force.y.abs() < 1e-6);
    }
}

/// The box on a slope of angle θ, as a tilted gravity on the floor: its
/// base position along the slope at 0.5, 0.75 and 1 s.
fn slope(tan: f64) -> [f64; 3] {
    let th = tan.atan();
    let model = box_model(2.0, Vector3::new(G * th.sin(), 0.0, -G * th.cos()));
    let mut sim = box_at(&model, 0.025, SimParams::default());
    let mut xs = [0.0; 3];
    run(&mut sim, 0.5);
    xs[0] = sim.q()[0];
    run(&mut sim, 0.25);
    xs[1] = sim.q()[0];
    run(&mut sim, 0.25);
    xs[2] = sim.q()[0];
    xs
}

#[test]
fn on_a_slope_the_box_sticks_below_the_friction_angle_and_slides_above() {
    let mu = ContactParams::default().friction;
    // tan θ = 0.5 < μ: it stays (the tangential springs' deflection only).
    let xs = slope(0.5);
    assert!(xs[2].abs() < 1e-4, "moved {} m on a slope it should stick to", xs[2]);
    assert!((xs[2] - xs[0]).abs() < 1e-7, "still creeping: {xs:?}");
    // tan θ = 0.9 > μ: it slides with a = g (sin θ − μ cos θ).
    let th = 0.9f64.atan();
    let expected = G * (th.sin() - mu * th.cos());
    let xs = slope(0.9);
    let a = (xs[2] - 2.0 * xs[1] + xs[0]) / (0.25 * 0.25);
    assert!(
        (a - expected).abs() < 0.01 * expected,
        "sliding acceleration {a}, Coulomb's {expected}"
    );
}

#[test]
fn an_undamped_drop_does_not_gain_energy() {
    let model = Arc::new(from_urdf_file("problems/robots/solo12.urdf", RootJoint::FreeFlyer).unwrap());
    let (_, x0) = crocus::bundled::solo12();
    let params = SimParams {
        contact: ContactParams {
            damping: 0.0,
            ..ContactParams::default()
        },
        ..SimParams::default()
    };
    let feet = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"];
    let mut sim = Simulator::new(model.clone(), &feet, Terrain::flat(), params).unwrap();
    let mut q = x0[..model.nq].to_vec();
    q[2] += 0.03;
    sim.reset(&q, &vec![0.0; model.nv]).unwrap();
    let e0 = sim.energy();
    let tau = vec![0.0; model.nv];
    let mut worst: f64 = 0.0;
    for step in 0..10_000 {
        sim.step(&tau).unwrap();
        if step % 10 == 0 {
            worst = worst.max(sim.energy() - e0);
        }
    }
    // Against the drop's energy m g h (the robot also loses energy to its
    // sliding feet and to springs released while stretched).
    let drop = model.mass() * G * 0.03;
    assert!(worst < 5e-3 * drop, "energy gained {worst:e} J (the drop: {drop} J)");
    assert!(sim.energy() < e0, "more energy after 1 s than at the start");
}

/// The box dropped flat from 2 cm onto undamped springs bounces (seven
/// times in 1 s). Between contacts, where the energy is exactly kinetic
/// plus potential, the semi-implicit step has gained only its O(dt)
/// discretisation error at the contact transitions — a small fraction of
/// the drop's energy, shrinking with `dt` (first order) — while the
/// explicit step gains an order of magnitude more at every bounce (which is
/// why it is not the default).
#[test]
fn an_undamped_bouncing_box_keeps_its_energy() {
    let (m, h) = (2.0, 0.02);
    let model = box_model(m, Vector3::new(0.0, 0.0, -G));
    let gain = |integrator, dt: f64| {
        let params = SimParams {
            contact: ContactParams {
                damping: 0.0,
                ..ContactParams::default()
            },
            integrator,
            dt,
        };
        let mut sim = box_at(&model, 0.025 + h, params);
        let e0 = sim.energy();
        let tau = vec![0.0; model.nv];
        let (mut worst, mut bounces, mut in_contact) = (f64::NEG_INFINITY, 0, false);
        for _ in 0..(1.0 / dt).round() as usize {
            sim.step(&tau).unwrap();
            let touching = sim.contacts().iter().any(|c| c.anchor.is_some());
            if touching && !in_contact {
                bounces += 1;
            }
            in_contact = touching;
            if !touching {
                worst = worst.max(sim.energy() - e0);
            }
        }
        assert!(bounces >= 5, "{bounces} bounces in 1 s");
        worst / (m * G * h)
    };
    let semi = gain(Integrator::SemiImplicit, 1e-4);
    assert!(semi < 5e-3, "semi-implicit: energy gain {semi:e} of the drop's energy");
    let fine = gain(Integrator::SemiImplicit, 1e-5);
    assert!(
        fine < semi / 5.0,
        "the gain does not shrink with dt: {semi:e} at 1e-4 s, {fine:e} at 1e-5 s"
    );
    let explicit = gain(Integrator::Explicit, 1e-4);
    assert!(
        explicit > 10.0 * semi,
        "explicit Euler gains {explicit:e}, semi-implicit {semi:e}"
    );
}

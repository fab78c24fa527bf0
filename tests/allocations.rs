//! A counting global allocator proves that `calc`, `calc_diff` and every solver
//! iteration after the first allocate nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use crocus::action::integrator::{Euler, Rk4};
use crocus::action::toy::{CartPole, CartPoleParams, Lqr, StateControlCost, Unicycle};
use crocus::bundled;
use crocus::noise::{Channel, Measurement, MeasurementForm, Noise};
use crocus::problem::ShootingProblem;
use crocus::solver::{BoxFddp, Callback, Ddp, Fddp, IterationRecord, RiskSensitive, RiskSensitiveWhittle, Solver};

/// The ral2021 variant's noise: full state measured in the filtered form.
fn ral2021_noise(t: usize, ndx: usize) -> Noise {
    Noise::with_measurement(
        t,
        Channel::isotropic("Ω", ndx, 1e-6).unwrap(),
        MeasurementForm::Filtered,
        Measurement::full_state(Channel::isotropic("Γ", ndx, 5e-3).unwrap()),
    )
    .with_initial(Channel::isotropic("Σ0", ndx, 1e-6).unwrap())
}

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded unchanged to the system allocator, which
// upholds `GlobalAlloc`'s contract; the counter has no effect on memory.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: the caller's `layout`, as `GlobalAlloc::alloc` requires.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System` with this `layout` (the caller's contract).
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: as for `dealloc`, with the caller's valid `new_size`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// One 2-thread pool for the whole program, created before any measurement
/// (thread start-up and tear-down allocate, so pools are never dropped here).
static POOL: std::sync::OnceLock<rayon::ThreadPool> = std::sync::OnceLock::new();

fn pool() -> &'static rayon::ThreadPool {
    POOL.get().expect("created in main")
}

fn count() -> usize {
    ALLOCATIONS.load(Ordering::SeqCst)
}

/// Records the allocation counter after each iteration, into preallocated storage.
struct Probe(Arc<Mutex<Vec<usize>>>);

impl Callback for Probe {
    fn on_iteration(&mut self, _: &IterationRecord) {
        let mut v = self.0.lock().unwrap();
        if v.len() < v.capacity() {
            v.push(count());
        }
    }
}

fn check_solver(name: &str, mut solver: Box<dyn Solver>, guess: Option<bundled::Guess>) {
    let marks = Arc::new(Mutex::new(Vec::with_capacity(1000)));
    solver.add_callback(Box::new(Probe(marks.clone())));
    let report = match &guess {
        Some((xs, us, f)) => solver.solve_from(xs, us, *f),
        None => solver.solve(),
    }
    .unwrap();
    let marks = marks.lock().unwrap();
    assert!(marks.len() >= 3, "{name}: want several iterations, got {}", marks.len());
    assert_eq!(marks.len(), report.history.len());
    for (i, w) in marks.windows(2).enumerate() {
        assert_eq!(
            w[1] - w[0],
            0,
            "{name}: iteration {} allocated {} times",
            i + 1,
            w[1] - w[0]
        );
    }
}

fn cartpole_rk4() -> ShootingProblem {
    let cost = StateControlCost {
        x_ref: vec![0.0; 4],
        x_weights: vec![1.0; 4],
        u_weight: 0.1,
    };
    let r = Arc::new(Rk4::new(CartPole::new(CartPoleParams::default(), cost.clone()).unwrap(), 0.02).unwrap());
    ShootingProblem::new(vec![0.1, 0.3, 0.0, 0.0], vec![r.clone(); 40], r).unwrap()
}

fn run_all(parallel: bool) {
    let mk = |mut p: ShootingProblem| {
        p.set_parallel(parallel);
        p
    };
    check_solver("DDP unicycle", Box::new(Ddp::new(mk(bundled::unicycle()))), None);
    check_solver("FDDP unicycle", Box::new(Fddp::new(mk(bundled::unicycle()))), None);
    let p = mk(bundled::cartpole());
    let g = bundled::cartpole_guess(&p);
    check_solver(
        "FDDP cartpole (Euler, infeasible start)",
        Box::new(Fddp::new(p)),
        Some(g),
    );
    check_solver("DDP cartpole (RK4)", Box::new(Ddp::new(mk(cartpole_rk4()))), None);
    let m = Arc::new(Lqr::random(10, 4, 3));
    let mut ddp = Ddp::new(mk(ShootingProblem::new(vec![1.0; 10], vec![m.clone(); 30], m).unwrap()));
    ddp.options_mut().th_stop = 1e-300; // keep iterating after convergence
    ddp.options_mut().max_iter = 5;
    check_solver("DDP lqr", Box::new(ddp), None);
    // Box-FDDP with active bounds: the box QP at every knot once feasible,
    // clamped trial controls.
    let m = Arc::new(
        Unicycle::new()
            .with_control_limits(vec![-0.3, -1.0], vec![0.8, 0.4])
            .unwrap(),
    );
    let p = mk(ShootingProblem::new(vec![-1.0, -1.0, 1.0], vec![m.clone(); 20], m).unwrap());
    check_solver("BoxFDDP unicycle (active bounds)", Box::new(BoxFddp::new(p)), None);
    let m = Arc::new(
        Lqr::random(10, 4, 3)
            .with_control_limits(vec![-0.2; 4], vec![0.1; 4])
            .unwrap(),
    );
    let p = mk(ShootingProblem::new(vec![1.0; 10], vec![m.clone(); 30], m).unwrap());
    let mut boxed = BoxFddp::new(p);
    boxed.options_mut().th_stop = 1e-300;
    boxed.options_mut().max_iter = 6;
    check_solver("BoxFDDP lqr (active bounds)", Box::new(boxed), None);
    // The Solo12 trot: contact and impulse knots, friction cones, 125 knots.
    for solver in ["DDP", "FDDP"] {
        let (gait, gp) = bundled::solo12_gait("trot");
        let (xs, us) = gp.initial_guess(&gait);
        let p = mk(gp.build().unwrap());
        let s: Box<dyn Solver> = if solver == "DDP" {
            Box::new(Ddp::new(p))
        } else {
            Box::new(Fddp::new(p))
        };
        check_solver(&format!("{solver} Solo12 trot"), s, Some((xs, us, false)));
    }
    // The risk-sensitive solver: output feedback (predictor and filtered
    // forms, general noise) on a random LQR kept iterating, and the Solo12
    // trot with the paper's uniform noise (full-state predictor, the fast paths).
    for form in [MeasurementForm::Predictor, MeasurementForm::Filtered] {
        let m = Arc::new(Lqr::random(6, 3, 5));
        let p = mk(ShootingProblem::new(vec![1.0; 6], vec![m.clone(); 20], m.clone()).unwrap());
        let map = crocus::linalg::Mat::from_fn(6, 6, |i, j| if i == j { 1.0 } else { 0.1 * (i + j) as f64 / 6.0 });
        let cov = crocus::linalg::Mat::from_fn(6, 6, |i, j| if i == j { 0.02 } else { 0.001 });
        let process = Channel::new("Ω", &map, &cov).unwrap();
        let ny = 4;
        let jac = crocus::linalg::Mat::from_fn(ny, 6, |i, j| if i == j { 1.0 } else { 0.05 * j as f64 });
        let meas = Measurement::new(jac, Channel::isotropic("Γ", ny, 0.01).unwrap()).unwrap();
        let noise =
            Noise::with_measurement(20, process, form, meas).with_initial(Channel::isotropic("P0", 6, 0.01).unwrap());
        let mut rs = RiskSensitive::new(p, noise.clone(), 0.01).unwrap();
        rs.options_mut().th_stop = 1e-300;
        rs.options_mut().max_iter = 5;
        check_solver(&format!("RiskSensitive lqr ({form:?})"), Box::new(rs), None);
        // The whittle recursion (one step solves a linear-quadratic problem:
        // on the nonlinear cart-pole, iterating).
        let p = mk(cartpole_rk4());
        let (t, ndx) = (p.horizon(), p.ndx());
        let ny = 3;
        let jac = crocus::linalg::Mat::from_fn(ny, ndx, |i, j| if i == j { 1.0 } else { 0.05 * j as f64 });
        let meas = Measurement::new(jac, Channel::isotropic("Γ", ny, 0.01).unwrap()).unwrap();
        let noise = Noise::with_measurement(t, Channel::isotropic("Ω", ndx, 1e-4).unwrap(), form, meas)
            .with_initial(Channel::isotropic("P0", ndx, 1e-4).unwrap());
        let mut w = RiskSensitiveWhittle::new(p, noise, 0.01).unwrap();
        w.options_mut().th_stop = 1e-300;
        w.options_mut().max_iter = 5;
        check_solver(&format!("RiskSensitiveWhittle cart-pole ({form:?})"), Box::new(w), None);
    }
    {
        let (gait, gp) = bundled::solo12_gait("trot");
        let (xs, us) = gp.initial_guess(&gait);
        let p = mk(gp.build().unwrap());
        let (t, ndx) = (p.horizon(), p.ndx());
        let noise = Noise::with_measurement(
            t,
            Channel::isotropic("Ω", ndx, 1e-6).unwrap(),
            MeasurementForm::Predictor,
            Measurement::full_state(Channel::isotropic("Γ", ndx, 5e-3).unwrap()),
        );
        let mut rs = RiskSensitive::new(p, noise.clone(), 1e-6).unwrap();
        rs.options_mut().max_iter = 6;
        check_solver(
            "RiskSensitive Solo12 trot",
            Box::new(rs),
            Some((xs.clone(), us.clone(), false)),
        );
        let p = mk(gp.build().unwrap());
        let mut w = RiskSensitiveWhittle::new(p, noise, 1e-6).unwrap();
        w.options_mut().max_iter = 6;
        check_solver("RiskSensitiveWhittle Solo12 trot", Box::new(w), Some((xs, us, false)));
    }
    // The ral2021 variant: with and without a measurement on a random LQR
    // (kept iterating), and on the Solo12 trot.
    for measured in [true, false] {
        let m = Arc::new(Lqr::random(6, 3, 5));
        let p = mk(ShootingProblem::new(vec![1.0; 6], vec![m.clone(); 20], m).unwrap());
        let mut noise = ral2021_noise(20, 6);
        if !measured {
            noise.measurement = None;
        }
        let mut rs = RiskSensitive::ral2021(p, noise, 0.01).unwrap();
        rs.options_mut().th_stop = 1e-300;
        rs.options_mut().max_iter = 5;
        check_solver(
            &format!("RiskSensitiveRal2021 lqr (measured {measured})"),
            Box::new(rs),
            None,
        );
    }
    {
        let (gait, gp) = bundled::solo12_gait("trot");
        let (xs, us) = gp.initial_guess(&gait);
        let p = mk(gp.build().unwrap());
        let (t, ndx) = (p.horizon(), p.ndx());
        let mut rs = RiskSensitive::ral2021(p, ral2021_noise(t, ndx), 1e-6).unwrap();
        rs.options_mut().max_iter = 6;
        check_solver("RiskSensitiveRal2021 Solo12 trot", Box::new(rs), Some((xs, us, false)));
    }
    // The Solo12 jump with 20 N·m leg torque limits (active), a few iterations.
    let (xs, us, p) = solo12_jump_limited(20.0);
    let mut boxed = BoxFddp::new(mk(p));
    boxed.options_mut().max_iter = 20;
    check_solver("BoxFDDP Solo12 jump (20 N·m)", Box::new(boxed), Some((xs, us, false)));
}

fn solo12_jump_limited(effort: f64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>, ShootingProblem) {
    use crocus::gait::QuadrupedGait;
    use crocus::state::StateMultibody;
    let (gait, x0) = bundled::solo12();
    let mut model = gait.state().model().clone();
    for j in model.joints.iter_mut().skip(2) {
        j.effort.iter_mut().for_each(|v| *v = effort);
    }
    let state = Arc::new(StateMultibody::new(Arc::new(model)));
    let g = QuadrupedGait::new(state, ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"], x0.clone()).unwrap();
    let gp = g
        .jumping(&x0, 0.15, nalgebra::Vector3::new(0.3, 0.0, 0.0), 1e-2, 10, 20)
        .unwrap();
    let (xs, us) = gp.initial_guess(&g);
    (xs, us, gp.build().unwrap())
}

fn solver_iterations_do_not_allocate_serial() {
    run_all(false);
}

fn solver_iterations_do_not_allocate_parallel() {
    pool().install(|| run_all(true));
    // And from outside any pool: the solver enters the global pool once per solve.
    run_all(true);
}

fn calc_and_calc_diff_do_not_allocate() {
    let m = Arc::new(Unicycle::new());
    let e = Arc::new(
        Euler::new(
            CartPole::new(
                CartPoleParams::default(),
                StateControlCost {
                    x_ref: vec![0.0; 4],
                    x_weights: vec![1.0; 4],
                    u_weight: 1.0,
                },
            )
            .unwrap(),
            0.01,
        )
        .unwrap(),
    );
    let mut problems = [
        ShootingProblem::new(vec![1.0, 0.0, 0.5], vec![m.clone(); 50], m).unwrap(),
        ShootingProblem::new(vec![0.0, 0.1, 0.0, 0.0], vec![e.clone(); 50], e).unwrap(),
        cartpole_rk4(),
    ];
    let pool = pool();
    for (k, p) in problems.iter_mut().enumerate() {
        for parallel in [false, true] {
            p.set_parallel(parallel);
            let (xs, us) = p.zero_trajectory();
            pool.install(|| {
                for _ in 0..3 {
                    p.calc(&xs, &us);
                    p.calc_diff(&xs, &us);
                }
                let before = count();
                for _ in 0..10 {
                    p.calc(&xs, &us);
                    p.calc_diff(&xs, &us);
                }
                assert_eq!(
                    count() - before,
                    0,
                    "problem {k}: calc/calc_diff allocated (parallel = {parallel})"
                );
            });
        }
    }
}

fn multibody_algorithms_do_not_allocate() {
    use crocus::multibody::algorithms::*;
    use crocus::multibody::configuration::{self, Argument};
    use crocus::multibody::contact::*;
    use crocus::multibody::derivatives::*;
    use crocus::multibody::jacobians::*;
    use crocus::multibody::{from_urdf_file, Data, RootJoint};
    let m = from_urdf_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf"),
        RootJoint::FreeFlyer,
    )
    .unwrap();
    let feet: Vec<Contact> = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
        .iter()
        .map(|n| Contact::new(m.frame_id(n).unwrap(), ContactKind::Point3D))
        .collect();
    let mut d = Data::new(&m);
    let mut dd = DerivativeData::new(&m);
    let mut cd = ContactDynamicsData::new(&m, &feet);
    let mut cen = crocus::multibody::centroidal::CentroidalData::new(&m);
    let mut j6 = crocus::linalg::zeros(6, m.nv);
    let mut j6b = crocus::linalg::zeros(6, m.nv);
    let mut j6c = crocus::linalg::zeros(6, m.nv);
    let mut jn = crocus::linalg::zeros(m.nv, m.nv);
    let dv: Vec<f64> = (0..m.nv).map(|i| (i as f64).sin() * 0.3).collect();
    let mut q = vec![0.0; m.nq];
    configuration::integrate(&m, &m.neutral(), &dv, &mut q);
    let v: Vec<f64> = (0..m.nv).map(|i| (i as f64).cos()).collect();
    let mut qo = vec![0.0; m.nq];
    let mut vo = vec![0.0; m.nv];
    let mut scratch = vec![0.0; m.nv];
    let mut qi = vec![0.0; m.nq];
    let fid = m.frame_id("FL_FOOT").unwrap();
    let mut run = || {
        forward_kinematics_v(&m, &mut d, &q, &v);
        forward_kinematics_va(&m, &mut d, &q, &v, &v);
        update_frame_placements(&m, &mut d);
        rnea(&m, &mut d, &q, &v, &v);
        nonlinear_effects(&m, &mut d, &q, &v);
        crba(&m, &mut d, &q);
        aba(&m, &mut d, &q, &v, &v);
        center_of_mass(&m, &mut d, &q);
        com_jacobian(&m, &mut d, &q);
        com_velocity_derivatives(&m, &d, &v, j6.as_mut().subrows_mut(0, 3));
        compute_minverse(&m, &mut d, &q).unwrap();
        compute_joint_jacobians(&m, &mut d, &q);
        for rf in [
            ReferenceFrame::Local,
            ReferenceFrame::World,
            ReferenceFrame::LocalWorldAligned,
        ] {
            frame_jacobian(&m, &mut d, fid, rf, j6.as_mut());
        }
        rnea_derivatives(&m, &mut d, &mut dd, &q, &v, &v);
        aba_derivatives(&m, &mut d, &mut dd, &q, &v, &v).unwrap();
        forward_kinematics_derivatives(&m, &mut d, &mut dd, &q, &v, &v);
        frame_velocity_derivatives(
            &m,
            &d,
            &dd,
            fid,
            ReferenceFrame::LocalWorldAligned,
            j6.as_mut(),
            j6b.as_mut(),
        );
        frame_acceleration_derivatives(
            &m,
            &d,
            &dd,
            fid,
            ReferenceFrame::Local,
            true,
            j6.as_mut(),
            j6b.as_mut(),
            j6c.as_mut(),
        );
        contact_dynamics(&m, &mut d, &mut cd, &q, &v, &v, 0.0).unwrap();
        contact_dynamics_derivatives(&m, &mut d, &mut cd, &v);
        impulse_dynamics(&m, &mut d, &mut cd, &q, &v, 0.2, 0.0).unwrap();
        impulse_dynamics_derivatives(&m, &mut d, &mut cd, &q, &v, 0.2);
        crocus::multibody::centroidal::centroidal_momentum_matrix(&m, &mut d, &mut cen, &q, &v);
        crocus::multibody::centroidal::centroidal_momentum_derivatives(&m, &mut d, &mut cen, &q, &v);
        configuration::integrate(&m, &q, &v, &mut qo);
        configuration::difference(&m, &q, &qo, &mut vo);
        configuration::interpolate(&m, &q, &qo, 0.3, &mut scratch, &mut qi);
        configuration::d_integrate(&m, &v, Argument::First, jn.as_mut());
        configuration::d_difference(&m, &q, &qo, Argument::Second, jn.as_mut());
    };
    run();
    let before = count();
    run();
    let after = count();
    assert_eq!(
        after - before,
        0,
        "multibody algorithms allocated {} times",
        after - before
    );
}

fn multibody_action_models_do_not_allocate() {
    use crocus::action::multibody::{ContactFwdDynamics, ContactItem, ImpulseFwdDynamics};
    use crocus::multibody::contact::{Contact, ContactKind};
    use crocus::multibody::jacobians::ReferenceFrame;
    use crocus::pieces::activation::Activation;
    use crocus::pieces::actuation::Actuation;
    use crocus::pieces::cost::CostSum;
    use crocus::pieces::residual::{
        CentroidalMomentum, CoMPosition, Control, FrameTranslation, FrameVelocity, FrictionCone, FrictionConeResidual,
        ImpulseCoM, StateResidual, WrenchCone, WrenchConeResidual,
    };
    use crocus::state::{State, StateMultibody};
    let m = crocus::multibody::from_urdf_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf"),
        crocus::multibody::RootJoint::FreeFlyer,
    )
    .unwrap();
    let s = Arc::new(StateMultibody::new(Arc::new(m)));
    let model = s.model();
    let feet = ["FR_FOOT", "HL_FOOT"];
    // A point contact and a 6D one (with a wrench cone).
    let items: Vec<ContactItem> = feet
        .iter()
        .zip([ContactKind::Point3D, ContactKind::Frame6D])
        .map(|(n, kind)| ContactItem {
            name: n.to_string(),
            contact: Contact::new(model.frame_id(n).unwrap(), kind)
                .with_baumgarte([0.0, 50.0], crocus::spatial::Se3::identity()),
            frame: ReferenceFrame::LocalWorldAligned,
        })
        .collect();
    let mut x0 = s.zero();
    x0[2] = 0.2;
    let (cone_frame, wrench_frame) = (items[0].contact.frame, items[1].contact.frame);
    let costs = |nu: usize| {
        let mut c = CostSum::new(18, nu);
        c.add(
            "stateReg",
            StateResidual::new(s.clone(), x0.clone()).unwrap(),
            Activation::Quad { nr: 36 },
            1.0,
        )
        .unwrap();
        c.add(
            "com",
            CoMPosition::new(nalgebra::Vector3::new(0.0, 0.0, 0.2)),
            Activation::Quad { nr: 3 },
            1.0,
        )
        .unwrap();
        c.add(
            "foot",
            FrameTranslation::new(model.frame_id("FL_FOOT").unwrap(), nalgebra::Vector3::zeros()),
            Activation::Quad { nr: 3 },
            1.0,
        )
        .unwrap();
        for (name, rf) in [
            ("footVelocityLocal", ReferenceFrame::Local),
            ("footVelocityWorld", ReferenceFrame::World),
            ("footVelocityAligned", ReferenceFrame::LocalWorldAligned),
        ] {
            let frame = model.frame_id("HR_FOOT").unwrap();
            let v = crocus::spatial::Motion::zero();
            c.add(
                name,
                FrameVelocity::new(model, frame, v, rf).unwrap(),
                Activation::Quad { nr: 6 },
                1.0,
            )
            .unwrap();
        }
        let h = CentroidalMomentum::new(nalgebra::Vector6::zeros()).unwrap();
        c.add("momentum", h, Activation::Quad { nr: 6 }, 1.0).unwrap();
        c.add("impulseCoM", ImpulseCoM::new(), Activation::Quad { nr: 3 }, 1.0)
            .unwrap();
        if nu > 0 {
            c.add("ctrl", Control::new(vec![0.0; nu]), Activation::Quad { nr: nu }, 1.0)
                .unwrap();
            let cone = FrictionCone::new(&nalgebra::Matrix3::identity(), 0.7, 4, false, 0.0, f64::INFINITY).unwrap();
            c.add(
                "cone",
                FrictionConeResidual::new(cone_frame, &cone),
                Activation::quadratic_barrier(&cone.lb, &cone.ub).unwrap(),
                1.0,
            )
            .unwrap();
            let wrench = WrenchCone::new(
                &nalgebra::Matrix3::identity(),
                0.7,
                [0.1, 0.05],
                4,
                true,
                0.0,
                f64::INFINITY,
            )
            .unwrap();
            // `½‖r‖²`, so that its Jacobians are always evaluated.
            c.add(
                "wrenchCone",
                WrenchConeResidual::new(wrench_frame, &wrench),
                Activation::Quad { nr: 17 },
                1.0,
            )
            .unwrap();
        }
        c
    };
    let act = Actuation::floating_base(model).unwrap();
    let running = Arc::new(
        Euler::new(
            ContactFwdDynamics::new(s.clone(), act, items.clone(), costs(12), 0.0).unwrap(),
            1e-2,
        )
        .unwrap(),
    );
    let impulse = Arc::new(ImpulseFwdDynamics::new(s.clone(), items, costs(0), 0.0, 1e-12).unwrap());
    let mut p = ShootingProblem::builder(x0.clone())
        .running_n(running.clone(), 5)
        .running(impulse)
        .running_n(running.clone(), 3)
        .terminal(running)
        .unwrap();
    let pool = pool();
    for parallel in [false, true] {
        p.set_parallel(parallel);
        let xs = vec![x0.clone(); p.horizon() + 1];
        let us: Vec<Vec<f64>> = (0..p.horizon()).map(|t| vec![0.1; p.node(t).nu()]).collect();
        pool.install(|| {
            // Warm up every worker (faer's per-thread packing buffers grow on
            // a thread's first products): which worker runs which knot varies.
            for _ in 0..5 {
                p.calc(&xs, &us);
                p.calc_diff(&xs, &us);
            }
            let before = count();
            for _ in 0..5 {
                p.calc(&xs, &us);
                p.calc_diff(&xs, &us);
            }
            assert_eq!(count() - before, 0, "multibody knots allocated (parallel = {parallel})");
        });
    }
}

/// A receding-horizon tick (`crocus::mpc`): shifting the window, the warm
/// start, the solve and the kept policy allocate nothing after the first
/// ticks, on random LQR knots and on Solo12's tracking trot (serial).
fn mpc_ticks_do_not_allocate() {
    use crocus::mpc::{Mpc, MpcSettings};
    use crocus::solver::{SolverChoice, SolverOptions};
    let lqr = {
        let mut b = ShootingProblem::builder(vec![0.3, -0.2, 0.1, 0.5]);
        for k in 0..60 {
            b = b.running(Arc::new(Lqr::random(4, 2, 100 + k)));
        }
        b.terminal(Arc::new(Lqr::random(4, 2, 7))).unwrap()
    };
    let (lx, lu) = lqr.zero_trajectory();
    let trot = crocus::dsl::load(format!(
        "{}/problems/solo12/trot_tracking.yaml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let (tx, tu) = trot.guess.clone().unwrap();
    for (name, mut plan, (xs, us), horizon, max_iter) in [
        ("LQR", lqr, (lx, lu), 20, 3),
        ("Solo12 tracking trot", trot.problem, (tx, tu), 40, 2),
    ] {
        plan.set_parallel(false);
        let x0 = plan.x0().to_vec();
        let settings = MpcSettings {
            horizon,
            max_iter,
            time_budget: None,
        };
        let mut m = Mpc::new(
            plan,
            (&xs, &us),
            SolverChoice::Fddp,
            SolverOptions::default(),
            &settings,
        )
        .unwrap();
        let mut x = x0;
        let ticks = |m: &mut Mpc, x: &mut Vec<f64>, n: usize| {
            for _ in 0..n {
                let t = if m.solved() { m.tick() + 1 } else { m.tick() };
                m.step(t, x).unwrap();
                x.copy_from_slice(&m.policy().xs[1]);
            }
        };
        ticks(&mut m, &mut x, 3);
        let before = count();
        ticks(&mut m, &mut x, 10);
        assert_eq!(count() - before, 0, "{name}: MPC ticks allocated");
    }
}

fn main() {
    let tests: [(&str, fn()); 6] = [
        ("mpc_ticks_do_not_allocate", mpc_ticks_do_not_allocate),
        (
            "multibody_action_models_do_not_allocate",
            multibody_action_models_do_not_allocate,
        ),
        (
            "multibody_algorithms_do_not_allocate",
            multibody_algorithms_do_not_allocate,
        ),
        ("calc_and_calc_diff_do_not_allocate", calc_and_calc_diff_do_not_allocate),
        (
            "solver_iterations_do_not_allocate_serial",
            solver_iterations_do_not_allocate_serial,
        ),
        (
            "solver_iterations_do_not_allocate_parallel",
            solver_iterations_do_not_allocate_parallel,
        ),
    ];
    POOL.set(rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap())
        .ok();
    rayon::ThreadPoolBuilder::new().num_threads(2).build_global().unwrap();
    // Let the pools' threads finish starting up.
    pool().install(|| rayon::join(|| (), || ()));
    rayon::join(|| (), || ());
    std::thread::sleep(std::time::Duration::from_millis(200));
    let mut failed = 0;
    for (name, f) in tests {
        match std::panic::catch_unwind(f) {
            Ok(()) => println!("test {name} ... ok"),
            Err(_) => {
                println!("test {name} ... FAILED");
                failed += 1;
            }
        }
    }
    println!("{} passed, {failed} failed", tests.len() - failed);
    if failed > 0 {
        std::process::exit(1);
    }
}

//! Residuals and cost sums on Solo12: Jacobians against central differences
//! in the tangent space at random states, contact-force residuals on a
//! synthetic force field (two 3D contacts, or one 6D contact for the wrench
//! cone) and the impulse CoM residual on a synthetic post-impact velocity,
//! both with known derivatives, and the cost sum's gradient (finite
//! differences) and Gauss–Newton Hessian (dense formula).

use crate::common;

use std::sync::Arc;

use common::{random_vec, rng};
use crocus::linalg::{zeros, Mat};
use crocus::multibody::algorithms::{forward_kinematics_va, update_frame_placements};
use crocus::multibody::jacobians::{com_jacobian, ReferenceFrame};
use crocus::multibody::{from_urdf_file, Data, Model, RootJoint};
use crocus::pieces::activation::Activation;
use crocus::pieces::cost::{CostError, CostSum};
use crocus::pieces::residual::{
    CentroidalMomentum, CoMPosition, Collector, ContactForce, ContactView, Control, FramePlacement, FrameRotation,
    FrameTranslation, FrameVelocity, FrictionCone, FrictionConeResidual, ImpulseCoM, ImpulseView, Residual,
    ResidualData, StateResidual, WrenchCone, WrenchConeResidual,
};
use crocus::spatial::{Motion, Se3};
use crocus::state::{State, StateMultibody};
use nalgebra::{Matrix3, Vector3, Vector6};

const H: f64 = 1e-6;

struct Fixture {
    model: Arc<Model>,
    state: Arc<StateMultibody>,
    /// A synthetic force field λ(x, u) = L (x ⊖ x0) + N u + λ0 on two contacts.
    l: Mat<f64>,
    n: Mat<f64>,
    lambda0: Vec<f64>,
    /// A synthetic post-impact velocity v⁺(x) = P (x ⊖ x0) + w0.
    p: Mat<f64>,
    w0: Vec<f64>,
    x0: Vec<f64>,
    frames: Vec<usize>,
    /// The first row of each contact in λ (and 6 at the end).
    offsets: Vec<usize>,
}

impl Fixture {
    fn new() -> Self {
        let model = Arc::new(
            from_urdf_file(
                concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf"),
                RootJoint::FreeFlyer,
            )
            .unwrap(),
        );
        let state = Arc::new(StateMultibody::new(model.clone()));
        let mut g = rng(5);
        let nc = 6;
        let mut l = zeros(nc, 36);
        let mut n = zeros(nc, 12);
        for i in 0..nc {
            for (k, e) in random_vec(&mut g, 36, 1.0).into_iter().enumerate() {
                l[(i, k)] = e;
            }
            for (k, e) in random_vec(&mut g, 12, 1.0).into_iter().enumerate() {
                n[(i, k)] = e;
            }
        }
        let frames = vec![model.frame_id("FR_FOOT").unwrap(), model.frame_id("HL_FOOT").unwrap()];
        let mut p = zeros(18, 36);
        for i in 0..18 {
            for (k, e) in random_vec(&mut g, 36, 1.0).into_iter().enumerate() {
                p[(i, k)] = e;
            }
        }
        Self {
            x0: state.zero(),
            lambda0: random_vec(&mut g, nc, 5.0),
            w0: random_vec(&mut g, 18, 1.0),
            p,
            model,
            state,
            l,
            n,
            frames,
            offsets: vec![0, 3, 6],
        }
    }

    /// The same force field as the wrench `(f, τ)` of one 6D contact at `frames[0]`.
    fn six_d(mut self) -> Self {
        self.frames.truncate(1);
        self.offsets = vec![0, 6];
        self
    }

    fn forces(&self, x: &[f64], u: &[f64]) -> Vec<f64> {
        let mut dx = vec![0.0; 36];
        self.state.diff(&self.x0, x, &mut dx);
        (0..6)
            .map(|i| {
                self.lambda0[i]
                    + (0..36).map(|k| self.l[(i, k)] * dx[k]).sum::<f64>()
                    + (0..12).map(|k| self.n[(i, k)] * u[k]).sum::<f64>()
            })
            .collect()
    }

    /// ∂λ/∂x = L · ∂(x ⊖ x0)/∂x.
    fn dforces_dx(&self, x: &[f64]) -> Mat<f64> {
        let mut j = zeros(36, 36);
        self.state.jdiff(&self.x0, x, None, Some(j.as_mut()));
        let mut out = zeros(6, 36);
        crocus::linalg::gemm(out.as_mut(), crocus::linalg::Op::Set, self.l.as_ref(), j.as_ref(), 1.0);
        out
    }

    fn vnext(&self, x: &[f64]) -> Vec<f64> {
        let mut dx = vec![0.0; 36];
        self.state.diff(&self.x0, x, &mut dx);
        (0..18)
            .map(|i| self.w0[i] + (0..36).map(|k| self.p[(i, k)] * dx[k]).sum::<f64>())
            .collect()
    }

    /// ∂v⁺/∂x = P · ∂(x ⊖ x0)/∂x.
    fn dvnext_dx(&self, x: &[f64]) -> Mat<f64> {
        let mut j = zeros(36, 36);
        self.state.jdiff(&self.x0, x, None, Some(j.as_mut()));
        let mut out = zeros(18, 36);
        crocus::linalg::gemm(out.as_mut(), crocus::linalg::Op::Set, self.p.as_ref(), j.as_ref(), 1.0);
        out
    }

    /// Placements, joint velocities at `v`, frame placements, joint and CoM Jacobians.
    fn data_at(&self, x: &[f64]) -> Data {
        let mut d = Data::new(&self.model);
        forward_kinematics_va(&self.model, &mut d, &x[..19], &x[19..], &[0.0; 18]);
        update_frame_placements(&self.model, &mut d);
        com_jacobian(&self.model, &mut d, &x[..19]);
        d
    }
}

/// Evaluates `f(collector)` at `(x, u)` with all the knot's shared data.
fn with_collector<T>(fx: &Fixture, x: &[f64], u: &[f64], f: impl FnOnce(&Collector<'_>) -> T) -> T {
    let data = fx.data_at(x);
    let force = fx.forces(x, u);
    let dfdx = fx.dforces_dx(x);
    let vnext = fx.vnext(x);
    let dvdx = fx.dvnext_dx(x);
    let c = Collector {
        model: &fx.model,
        data: &data,
        x,
        u,
        contacts: Some(ContactView {
            frames: &fx.frames,
            offsets: &fx.offsets,
            force: &force,
            dforce_dx: dfdx.as_ref(),
            dforce_du: fx.n.as_ref(),
        }),
        impulse: Some(ImpulseView {
            vnext: &vnext,
            dvnext_dq: dvdx.as_ref().subcols(0, 18),
            dvnext_dv: dvdx.as_ref().subcols(18, 18),
        }),
        terminal: false,
    };
    f(&c)
}

fn random_point(fx: &Fixture, g: &mut rand_chacha::ChaCha8Rng) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; 37];
    fx.state.integrate(&fx.x0, &random_vec(g, 36, 0.5), &mut x);
    (x, random_vec(g, 12, 1.0))
}

fn check_residual(fx: &Fixture, res: &dyn Residual, g: &mut rand_chacha::ChaCha8Rng) {
    let nr = res.nr();
    for _ in 0..5 {
        let (x, u) = random_point(fx, g);
        let mut d = ResidualData::new(nr, 18, 12);
        with_collector(fx, &x, &u, |c| {
            res.calc(&mut d, c);
            res.calc_diff(&mut d, c);
        });
        let dep = res.dependence();
        let eval = |x: &[f64], u: &[f64]| {
            let mut e = ResidualData::new(nr, 18, 12);
            with_collector(fx, x, u, |c| res.calc(&mut e, c));
            e.r
        };
        for k in 0..36 {
            let in_dep = if k < 18 { dep.q } else { dep.v };
            let (mut dp, mut xp, mut xm) = (vec![0.0; 36], vec![0.0; 37], vec![0.0; 37]);
            dp[k] = H;
            fx.state.integrate(&x, &dp, &mut xp);
            dp[k] = -H;
            fx.state.integrate(&x, &dp, &mut xm);
            let (rp, rm) = (eval(&xp, &u), eval(&xm, &u));
            for i in 0..nr {
                let fd = (rp[i] - rm[i]) / (2.0 * H);
                if in_dep {
                    let an = d.Rx[(i, k)];
                    assert!(
                        (fd - an).abs() < 1e-5 * (1.0 + fd.abs()),
                        "{}: Rx[{i},{k}] {an} vs {fd}",
                        res.name()
                    );
                } else {
                    assert!(fd.abs() < 1e-8, "{}: depends on x[{k}] but says not", res.name());
                }
            }
        }
        for k in 0..12 {
            let (mut up, mut um) = (u.clone(), u.clone());
            up[k] += H;
            um[k] -= H;
            let (rp, rm) = (eval(&x, &up), eval(&x, &um));
            for i in 0..nr {
                let fd = (rp[i] - rm[i]) / (2.0 * H);
                if dep.u {
                    let an = d.Ru[(i, k)];
                    assert!(
                        (fd - an).abs() < 1e-5 * (1.0 + fd.abs()),
                        "{}: Ru[{i},{k}] {an} vs {fd}",
                        res.name()
                    );
                } else {
                    assert!(fd.abs() < 1e-8, "{}: depends on u but says not", res.name());
                }
            }
        }
    }
}

fn catalogue(fx: &Fixture) -> Vec<Box<dyn Residual>> {
    let foot = fx.model.frame_id("FL_FOOT").unwrap();
    let knee = fx.model.frame_id("HR_LOWER_LEG").unwrap();
    let mut g = rng(9);
    let mut xref = vec![0.0; 37];
    fx.state.integrate(&fx.x0, &random_vec(&mut g, 36, 0.3), &mut xref);
    let mref = Se3::from_rpy_xyz([0.1, -0.2, 0.3], [0.2, 0.1, 0.05]);
    let cone = FrictionCone::new(&Matrix3::identity(), 0.7, 4, false, 0.0, f64::INFINITY).unwrap();
    let vref = Motion::new(Vector3::new(0.3, -0.1, 0.2), Vector3::new(-0.5, 0.4, 0.1));
    vec![
        Box::new(StateResidual::new(fx.state.clone(), xref).unwrap()),
        Box::new(Control::new(random_vec(&mut g, 12, 1.0))),
        Box::new(FrameTranslation::new(foot, Vector3::new(0.2, 0.1, 0.0))),
        Box::new(FramePlacement::new(knee, mref)),
        Box::new(FrameRotation::new(foot, mref.rotation)),
        Box::new(CoMPosition::new(Vector3::new(0.0, 0.0, 0.2))),
        Box::new(ContactForce::new(fx.frames[1], vec![1.0, -2.0, 30.0])),
        Box::new(FrictionConeResidual::new(fx.frames[0], &cone)),
        Box::new(FrameVelocity::new(&fx.model, foot, vref, ReferenceFrame::Local).unwrap()),
        Box::new(FrameVelocity::new(&fx.model, knee, vref, ReferenceFrame::World).unwrap()),
        Box::new(FrameVelocity::new(&fx.model, fx.frames[0], vref, ReferenceFrame::LocalWorldAligned).unwrap()),
        Box::new(CentroidalMomentum::new(Vector6::new(0.1, -0.2, 0.3, 0.05, 0.0, -0.1)).unwrap()),
        Box::new(ImpulseCoM::new()),
    ]
}

#[test]
fn residual_jacobians_match_finite_differences() {
    let fx = Fixture::new();
    let mut g = rng(21);
    for res in catalogue(&fx) {
        check_residual(&fx, res.as_ref(), &mut g);
    }
}

#[test]
fn the_friction_cone_matches_crocoddyls_rows() {
    let cone = FrictionCone::new(&Matrix3::identity(), 0.7, 4, false, 0.0, f64::INFINITY).unwrap();
    // Crocoddyl 3.2.1's stored A for Solo12 (trot spec): θ = 0, π/2.
    let expected = [
        [1.0, 0.0, -0.7],
        [-1.0, -0.0, -0.7],
        [6.123233995736766e-17, 1.0, -0.7],
        [-6.123233995736766e-17, -1.0, -0.7],
        [0.0, 0.0, 1.0],
    ];
    for (row, e) in cone.a.iter().zip(expected) {
        assert_eq!(row.as_slice(), &e[..]);
    }
    assert_eq!(cone.lb[..4], [f64::NEG_INFINITY; 4]);
    assert_eq!((cone.lb[4], cone.ub[4]), (0.0, f64::INFINITY));
    let inner = FrictionCone::new(&Matrix3::identity(), 0.7, 4, true, 0.0, 100.0).unwrap();
    assert!((inner.a[0][2] + 0.7 * (std::f64::consts::PI / 4.0).cos()).abs() < 1e-15);
    assert!(FrictionCone::new(&Matrix3::identity(), 0.7, 3, false, 0.0, 1.0).is_err());
    assert!(FrictionCone::new(&Matrix3::identity(), -0.7, 4, false, 0.0, 1.0).is_err());
    assert!(FrictionCone::new(&Matrix3::identity(), 0.7, 4, false, 2.0, 1.0).is_err());
}

/// The wrench cone (a rotated cone, 8 facets, a rectangular sole) on the
/// wrench of a 6D contact: `r = A w` and its Jacobians against finite
/// differences; on the 3D contacts of the other fixture it reads nothing.
#[test]
fn the_wrench_cone_residual_matches_finite_differences() {
    let fx = Fixture::new().six_d();
    let r = nalgebra::Rotation3::from_euler_angles(0.2, -0.3, 0.8).into_inner();
    let cone = WrenchCone::new(&r, 0.6, [0.2, 0.12], 8, true, 1.0, 500.0).unwrap();
    let res = WrenchConeResidual::new(fx.frames[0], &cone);
    assert_eq!(res.nr(), 21);
    let mut g = rng(33);
    check_residual(&fx, &res, &mut g);
    // r = A w at a random point, row by row (not zero: the check above can fail).
    let (x, u) = random_point(&fx, &mut g);
    let w = fx.forces(&x, &u);
    let mut d = ResidualData::new(21, 18, 12);
    with_collector(&fx, &x, &u, |c| res.calc(&mut d, c));
    for (i, row) in cone.a.iter().enumerate() {
        let want: f64 = (0..6).map(|k| row[k] * w[k]).sum();
        assert!(
            (d.r[i] - want).abs() < 1e-12 * (1.0 + want.abs()),
            "row {i}: {} vs {want}",
            d.r[i]
        );
    }
    assert!(d.r.iter().any(|v| v.abs() > 0.1));
    // On a point contact's force (3 rows) it is zero, never out of bounds.
    let fx3 = Fixture::new();
    let res3 = WrenchConeResidual::new(fx3.frames[0], &cone);
    let mut d = ResidualData::new(21, 18, 12);
    d.Rx.fill(1.0);
    with_collector(&fx3, &x, &u, |c| {
        res3.calc(&mut d, c);
        res3.calc_diff(&mut d, c);
    });
    assert!(d.r.iter().all(|v| *v == 0.0));
    assert!((0..21).all(|i| (0..36).all(|k| d.Rx[(i, k)] == 0.0)));
}

#[test]
fn the_wrench_cone_refuses_bad_parameters() {
    let i = Matrix3::identity();
    let ok = WrenchCone::new(&i, 0.7, [0.2, 0.1], 4, false, 0.0, f64::INFINITY).unwrap();
    assert_eq!((ok.a.len(), ok.lb[4], ok.ub[4]), (17, 0.0, f64::INFINITY));
    /// `(R, μ, sole, nf, f_min, f_max, what the error says)`.
    type Case = (Matrix3<f64>, f64, [f64; 2], usize, f64, f64, &'static str);
    let cases: [Case; 8] = [
        (i, 0.7, [0.2, 0.1], 3, 0.0, 1.0, "nf = 3"),
        (i, 0.7, [0.2, 0.1], 0, 0.0, 1.0, "nf = 0"),
        (i, -0.7, [0.2, 0.1], 4, 0.0, 1.0, "mu = -0.7"),
        (i, f64::NAN, [0.2, 0.1], 4, 0.0, 1.0, "mu = NaN"),
        (i, 0.7, [0.0, 0.1], 4, 0.0, 1.0, "sole"),
        (i, 0.7, [0.2, f64::INFINITY], 4, 0.0, 1.0, "sole"),
        (i, 0.7, [0.2, 0.1], 4, 2.0, 1.0, "normal-force bounds [2, 1]"),
        (2.0 * i, 0.7, [0.2, 0.1], 4, 0.0, 1.0, "not a rotation"),
    ];
    for (r, mu, sole, nf, lo, hi, want) in cases {
        let e = WrenchCone::new(&r, mu, sole, nf, false, lo, hi).unwrap_err();
        assert!(e.starts_with("wrench cone: ") && e.contains(want), "{want}: {e}");
    }
    let flip = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
    assert!(WrenchCone::new(&flip, 0.7, [0.2, 0.1], 4, false, 0.0, 1.0).is_err());
}

#[test]
fn cost_sum_gradient_and_gauss_newton_hessian() {
    // Each residual under each activation kind: the structured products
    // (block-diagonal state, identity control, gathered barrier rows) against
    // finite differences and full unrestricted products.
    let fx = Fixture::new();
    for shift in 0..4 {
        let mut costs = CostSum::new(18, 12);
        let acts = |nr: usize, i: usize| -> Activation {
            match (i + shift) % 4 {
                0 => Activation::Quad { nr },
                1 => Activation::weighted_quad((0..nr).map(|k| 1.0 + k as f64).collect()).unwrap(),
                2 => Activation::smooth_2norm(nr, 0.5).unwrap(),
                _ => Activation::quadratic_barrier(&vec![-0.05; nr], &vec![0.05; nr]).unwrap(),
            }
        };
        for (i, res) in catalogue(&fx).into_iter().enumerate() {
            let nr = res.nr();
            costs
                .add_boxed(&format!("term{i}"), res, acts(nr, i), 0.5 + i as f64)
                .unwrap();
        }
        // Errors: duplicates, dimensions, weights, unknown names.
        assert!(matches!(
            costs.add("term0", Control::new(vec![0.0; 12]), Activation::Quad { nr: 12 }, 1.0),
            Err(CostError::Duplicate(_))
        ));
        assert!(matches!(
            costs.add("bad", Control::new(vec![0.0; 12]), Activation::Quad { nr: 3 }, 1.0),
            Err(CostError::Dimension { nr: 12, na: 3, .. })
        ));
        assert!(matches!(
            costs.add("neg", Control::new(vec![0.0; 12]), Activation::Quad { nr: 12 }, -1.0),
            Err(CostError::Weight { .. })
        ));
        assert!(matches!(costs.set_active("nope", false), Err(CostError::Unknown(_))));
        costs.set_active("term4", false).unwrap();
        let names: Vec<&str> = costs.terms().iter().map(|t| t.name.as_str()).collect();
        assert_eq!(names[..3], ["term0", "term1", "term2"]);

        let mut g = rng(33);
        let (x, u) = random_point(&fx, &mut g);
        let mut d = costs.create_data();
        with_collector(&fx, &x, &u, |c| {
            costs.calc(&mut d, c);
            costs.calc_diff(&mut d, c);
        });
        assert_eq!(d.terms[4].cost, 0.0, "an inactive term costs nothing");
        let total: f64 = d.terms.iter().map(|t| t.cost).sum();
        assert_eq!(d.cost, total);
        let cost_at = |x: &[f64], u: &[f64]| {
            let mut e = costs.create_data();
            with_collector(&fx, x, u, |c| costs.calc(&mut e, c))
        };
        for k in 0..36 {
            let (mut dp, mut xp, mut xm) = (vec![0.0; 36], vec![0.0; 37], vec![0.0; 37]);
            dp[k] = H;
            fx.state.integrate(&x, &dp, &mut xp);
            dp[k] = -H;
            fx.state.integrate(&x, &dp, &mut xm);
            let fd = (cost_at(&xp, &u) - cost_at(&xm, &u)) / (2.0 * H);
            assert!(
                (fd - d.Lx[k]).abs() < 1e-5 * (1.0 + fd.abs()),
                "Lx[{k}] {} vs {fd}",
                d.Lx[k]
            );
        }
        for k in 0..12 {
            let (mut up, mut um) = (u.clone(), u.clone());
            up[k] += H;
            um[k] -= H;
            let fd = (cost_at(&x, &up) - cost_at(&x, &um)) / (2.0 * H);
            assert!(
                (fd - d.Lu[k]).abs() < 1e-5 * (1.0 + fd.abs()),
                "Lu[{k}] {} vs {fd}",
                d.Lu[k]
            );
        }
        // The Gauss–Newton Hessian, term by term, with full (unrestricted) products.
        let mut lxx = zeros(36, 36);
        let mut lxu = zeros(36, 12);
        let mut luu = zeros(12, 12);
        for (t, td) in costs.terms().iter().zip(&d.terms) {
            if !t.active {
                continue;
            }
            let nr = t.residual.nr();
            let h = |i: usize, j: usize| {
                if t.activation.hessian_is_diagonal() {
                    if i == j {
                        td.activation.Arr_diag[i]
                    } else {
                        0.0
                    }
                } else {
                    td.activation.Arr[(i, j)]
                }
            };
            let (rx, ru) = (&td.residual.Rx, &td.residual.Ru);
            let dep = t.residual.dependence();
            let colx = |k: usize| if k < 18 { dep.q } else { dep.v };
            for a in 0..36 {
                for b in 0..36 {
                    if !(colx(a) && colx(b)) {
                        continue;
                    }
                    let mut s = 0.0;
                    for i in 0..nr {
                        for j in 0..nr {
                            s += rx[(i, a)] * h(i, j) * rx[(j, b)];
                        }
                    }
                    lxx[(a, b)] += t.weight * s;
                }
                for b in 0..12 {
                    if !(colx(a) && dep.u) {
                        continue;
                    }
                    let mut s = 0.0;
                    for i in 0..nr {
                        for j in 0..nr {
                            s += rx[(i, a)] * h(i, j) * ru[(j, b)];
                        }
                    }
                    lxu[(a, b)] += t.weight * s;
                }
            }
            if dep.u {
                for a in 0..12 {
                    for b in 0..12 {
                        let mut s = 0.0;
                        for i in 0..nr {
                            for j in 0..nr {
                                s += ru[(i, a)] * h(i, j) * ru[(j, b)];
                            }
                        }
                        luu[(a, b)] += t.weight * s;
                    }
                }
            }
        }
        common::assert_mat_close("Lxx", d.Lxx.as_ref(), lxx.as_ref(), 1e-9);
        common::assert_mat_close("Lxu", d.Lxu.as_ref(), lxu.as_ref(), 1e-9);
        common::assert_mat_close("Luu", d.Luu.as_ref(), luu.as_ref(), 1e-9);

        // At a terminal knot, control terms vanish.
        let mut dt = costs.create_data();
        let data = fx.data_at(&x);
        let c = Collector {
            model: &fx.model,
            data: &data,
            x: &x,
            u: &[],
            contacts: None,
            impulse: None,
            terminal: true,
        };
        costs.calc(&mut dt, &c);
        assert_eq!(dt.terms[1].cost, 0.0);
        assert!(dt.terms[0].cost > 0.0);
    }
}

#[test]
fn new_residuals_validate_and_impulse_com_vanishes_off_impulse_knots() {
    let fx = Fixture::new();
    let nf = fx.model.frames.len();
    let v0 = Motion::zero();
    assert!(FrameVelocity::new(&fx.model, nf, v0, ReferenceFrame::Local)
        .unwrap_err()
        .contains("not in the model"));
    let nan = Motion::new(Vector3::new(f64::NAN, 0.0, 0.0), Vector3::zeros());
    assert!(FrameVelocity::new(&fx.model, 0, nan, ReferenceFrame::World).is_err());
    assert!(CentroidalMomentum::new(Vector6::new(0.0, 0.0, f64::INFINITY, 0.0, 0.0, 0.0)).is_err());

    // Without an impulse view: r = 0, Rx = 0, whatever the buffers held.
    let mut g = rng(41);
    let (x, u) = random_point(&fx, &mut g);
    let res = ImpulseCoM::new();
    let mut d = ResidualData::new(3, 18, 12);
    with_collector(&fx, &x, &u, |c| {
        res.calc(&mut d, c);
        res.calc_diff(&mut d, c);
    });
    assert!(d.r.iter().any(|e| *e != 0.0));
    let data = fx.data_at(&x);
    let c = Collector {
        model: &fx.model,
        data: &data,
        x: &x,
        u: &u,
        contacts: None,
        impulse: None,
        terminal: false,
    };
    res.calc(&mut d, &c);
    res.calc_diff(&mut d, &c);
    assert!(d.r.iter().all(|e| *e == 0.0));
    assert!((0..3).all(|i| (0..36).all(|k| d.Rx[(i, k)] == 0.0)));
}

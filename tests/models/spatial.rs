//! Spatial algebra: identities, exp/log round trips, and the exp/log Jacobians
//! against finite differences and dual numbers, at random points.

use crate::common;

use common::{random_vec, rng};
use crocus::spatial::explog::{exp3, exp6, jexp3, jexp6, jlog3, jlog6, log3, log6};
use crocus::spatial::{Force, Inertia, Motion, Se3};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use num_dual::Dual64;

fn v3(r: &mut rand_chacha::ChaCha8Rng, s: f64) -> Vector3<f64> {
    Vector3::from_column_slice(&random_vec(r, 3, s))
}

fn motion(r: &mut rand_chacha::ChaCha8Rng, s: f64) -> Motion<f64> {
    Motion::new(v3(r, s), v3(r, s))
}

/// A random inertia of mass `m`, centre of mass within `c`, and a
/// positive-definite rotational inertia `L Lᵀ`.
fn random_inertia(r: &mut rand_chacha::ChaCha8Rng, m: f64, c: f64) -> Inertia<f64> {
    let a = random_vec(r, 6, 1.0);
    let l = Matrix3::new(
        a[0].abs() + 0.5,
        0.0,
        0.0,
        a[1],
        a[2].abs() + 0.5,
        0.0,
        a[3],
        a[4],
        a[5].abs() + 0.5,
    );
    Inertia::new(m, v3(r, c), l * l.transpose())
}

fn se3(r: &mut rand_chacha::ChaCha8Rng) -> Se3<f64> {
    Se3::new(exp3(&v3(r, 2.0)), v3(r, 1.0))
}

fn close6(a: &Matrix6<f64>, b: &Matrix6<f64>, tol: f64, what: &str) {
    let e = (a - b).abs().max();
    assert!(e < tol, "{what}: error {e:e}\n{a}\n{b}");
}

fn close3(a: &Matrix3<f64>, b: &Matrix3<f64>, tol: f64, what: &str) {
    let e = (a - b).abs().max();
    assert!(e < tol, "{what}: error {e:e}\n{a}\n{b}");
}

#[test]
fn actions_match_their_matrices() {
    let mut r = rng(1);
    for _ in 0..50 {
        let m = se3(&mut r);
        let v = motion(&mut r, 1.0);
        let f = Force::new(v3(&mut r, 1.0), v3(&mut r, 1.0));
        let av = v.act(&m).to_vector();
        assert!((m.action_matrix() * v.to_vector() - av).norm() < 1e-12);
        assert!((m.action_matrix_inverse() * v.to_vector() - v.act_inv(&m).to_vector()).norm() < 1e-12);
        assert!((m.dual_action_matrix() * f.to_vector() - f.act(&m).to_vector()).norm() < 1e-12);
        assert!((v.act(&m).act_inv(&m).to_vector() - v.to_vector()).norm() < 1e-12);
        assert!((f.act(&m).act_inv(&m).to_vector() - f.to_vector()).norm() < 1e-12);
        // Power is frame-independent.
        assert!((v.act(&m).dot(&f.act(&m)) - v.dot(&f)).abs() < 1e-12);
        // Composition and inverse.
        let n = se3(&mut r);
        let mn = m.compose(&n);
        assert!((v.act(&n).act(&m).to_vector() - v.act(&mn).to_vector()).norm() < 1e-12);
        let id = m.compose(&m.inverse());
        close3(&id.rotation, &Matrix3::identity(), 1e-12, "M M⁻¹");
        assert!(id.translation.norm() < 1e-12);
        let mi = m.inverse_compose(&n);
        let mi2 = m.inverse().compose(&n);
        close3(&mi.rotation, &mi2.rotation, 1e-12, "M⁻¹N");
    }
}

#[test]
fn inertia_operations_match_the_6x6_matrix() {
    let mut r = rng(2);
    for _ in 0..50 {
        let i = random_inertia(&mut r, 1.3, 0.3);
        let v = motion(&mut r, 1.0);
        assert!((i.matrix() * v.to_vector() - i.mul_motion(&v).to_vector()).norm() < 1e-12);
        let m = se3(&mut r);
        // I expressed in the parent: I_p = X* I X⁻¹.
        let ip = m.dual_action_matrix() * i.matrix() * m.action_matrix_inverse();
        close6(&i.act(&m).matrix(), &ip, 1e-12, "act");
        close6(&i.act(&m).act_inv(&m).matrix(), &i.matrix(), 1e-12, "act_inv");
        let j = Inertia::new(0.4, v3(&mut r, 0.5), Matrix3::identity() * 0.01);
        close6(&i.add(&j).matrix(), &(i.matrix() + j.matrix()), 1e-12, "sum");
        // Cross products: (v ×* I v) is the dual of (v ×) .
        let w = motion(&mut r, 1.0);
        let f = i.mul_motion(&w);
        assert!((v.cross(&w).dot(&f) + w.dot(&v.cross_force(&f))).abs() < 1e-12);
    }
}

#[test]
fn exp_log_round_trips_including_small_and_near_pi_angles() {
    let mut r = rng(3);
    let mut cases: Vec<Vector3<f64>> = (0..100).map(|_| v3(&mut r, 2.0)).collect();
    for s in [1e-12, 1e-8, 1e-5, 1e-3, 0.999e-3, 1.001e-3] {
        cases.push(v3(&mut r, 1.0).normalize() * s);
    }
    for eps in [1e-2, 1e-4, 1e-7] {
        cases.push(v3(&mut r, 1.0).normalize() * (std::f64::consts::PI - eps));
    }
    for w in cases {
        let w2 = log3(&exp3(&w));
        assert!((w2 - w).norm() < 1e-9 * (1.0 + w.norm()), "log3(exp3({w})) = {w2}");
        let rm = exp3(&w);
        assert!((rm * rm.transpose() - Matrix3::identity()).norm() < 1e-12);
        let xi = Motion::new(v3(&mut r, 1.0), w);
        let xi2 = log6(&exp6(&xi));
        if w.norm() < 3.1 {
            assert!((xi2.to_vector() - xi.to_vector()).norm() < 1e-8, "log6(exp6(ξ))");
        }
    }
}

/// Central difference of `f` along the 3 (or 6) tangent directions.
fn fd_so3(w: &Vector3<f64>) -> Matrix3<f64> {
    // Jexp3: exp3(w)ᵀ exp3(w + h e_j) ≈ exp3(h J e_j).
    let h = 1e-6;
    let r0 = exp3(w);
    let mut j = Matrix3::zeros();
    for k in 0..3 {
        let mut e = Vector3::zeros();
        e[k] = h;
        let p = log3(&(r0.transpose() * exp3(&(w + e))));
        let m = log3(&(r0.transpose() * exp3(&(w - e))));
        j.set_column(k, &((p - m) / (2.0 * h)));
    }
    j
}

#[test]
fn so3_jacobians_match_finite_differences() {
    let mut r = rng(4);
    for k in 0..50 {
        let w = if k < 5 { v3(&mut r, 1.0) * 1e-4 } else { v3(&mut r, 1.5) };
        close3(&jexp3(&w), &fd_so3(&w), 1e-7, "Jexp3");
        // Jlog3(R): log3(R exp3(δ)) ≈ log3(R) + Jlog3 δ.
        let rm = exp3(&w);
        let h = 1e-6;
        let mut j = Matrix3::zeros();
        for c in 0..3 {
            let mut e = Vector3::zeros();
            e[c] = h;
            let p = log3(&(rm * exp3(&e)));
            let m = log3(&(rm * exp3(&(-e))));
            j.set_column(c, &((p - m) / (2.0 * h)));
        }
        close3(&jlog3(&rm), &j, 1e-7, "Jlog3");
        close3(&(jlog3(&rm) * jexp3(&w)), &Matrix3::identity(), 1e-10, "Jlog3·Jexp3");
    }
}

#[test]
fn se3_jacobians_match_finite_differences() {
    let mut r = rng(5);
    for k in 0..50 {
        let s = if k < 5 { 1e-4 } else { 1.0 };
        let xi = motion(&mut r, s);
        let m0 = exp6(&xi);
        let h = 1e-6;
        let mut je = Matrix6::zeros();
        let mut jl = Matrix6::zeros();
        for c in 0..6 {
            let mut e = Vector6::zeros();
            e[c] = h;
            let ep = Motion::from_slice(e.as_slice());
            let em = -ep;
            let p = log6(&m0.inverse_compose(&exp6(&(xi + ep)))).to_vector();
            let m = log6(&m0.inverse_compose(&exp6(&(xi + em)))).to_vector();
            je.set_column(c, &((p - m) / (2.0 * h)));
            let p = log6(&m0.compose(&exp6(&ep))).to_vector();
            let m = log6(&m0.compose(&exp6(&em))).to_vector();
            jl.set_column(c, &((p - m) / (2.0 * h)));
        }
        close6(&jexp6(&xi), &je, 1e-7, "Jexp6");
        close6(&jlog6(&m0), &jl, 1e-7, "Jlog6");
    }
}

#[test]
fn exp3_is_exact_on_dual_numbers() {
    // d/ds exp3(w + s e) at s = 0 equals exp3(w) [Jexp3(w) e]×, exactly (AD, no step).
    let mut r = rng(6);
    for _ in 0..20 {
        let w = v3(&mut r, 1.5);
        for k in 0..3 {
            let wd: Vector3<Dual64> = Vector3::from_fn(|i, _| Dual64::new(w[i], if i == k { 1.0 } else { 0.0 }));
            let rd = exp3(&wd);
            let d = Matrix3::from_fn(|i, j| rd[(i, j)].eps);
            let mut e = Vector3::zeros();
            e[k] = 1.0;
            let expected = exp3(&w) * crocus::spatial::skew(&(jexp3(&w) * e));
            assert!((d - expected).abs().max() < 1e-12);
        }
    }
}

#[test]
fn origin_form_inertia_matches_the_centre_of_mass_form() {
    use crocus::spatial::OriginInertia;
    let mut r = rng(7);
    for _ in 0..50 {
        let i = random_inertia(&mut r, 0.7, 0.4);
        let j = Inertia::new(1.9, v3(&mut r, 0.4), Matrix3::identity() * 0.02);
        let (oi, oj) = (OriginInertia::from_inertia(&i), OriginInertia::from_inertia(&j));
        let v = motion(&mut r, 1.0);
        assert!((oi.mul_motion(&v).to_vector() - i.mul_motion(&v).to_vector()).norm() < 1e-12);
        let m = se3(&mut r);
        close6(&oi.act(&m).to_inertia().matrix(), &i.act(&m).matrix(), 1e-12, "act");
        close6(&oi.add(&oj).to_inertia().matrix(), &i.add(&j).matrix(), 1e-12, "add");
    }
}

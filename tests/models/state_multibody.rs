//! `StateMultibody`: Jacobians of `diff` and `integrate` against central
//! differences, and the transport of Jacobians, on Solo12 (free-flyer) and on
//! a fixed-base branched tree.

use crate::common;

use std::sync::Arc;

use common::{assert_mat_close, random_vec, rng};
use crocus::linalg::{gemm, zeros, Op};
use crocus::multibody::{from_urdf_file, RootJoint};
use crocus::state::{numdiff, Jacobian, JacobianOp, State, StateMultibody};

const TOL: f64 = 1e-6;

fn random_state(s: &StateMultibody, r: &mut rand_chacha::ChaCha8Rng) -> Vec<f64> {
    let mut x = vec![0.0; s.nx()];
    let dx = random_vec(r, s.ndx(), 1.0);
    s.integrate(&s.zero(), &dx, &mut x);
    x
}

fn check(path: &str, root: RootJoint, seed: u64) {
    let model = Arc::new(from_urdf_file(path, root).unwrap());
    let nv = model.nv;
    check_state(&StateMultibody::new(model.clone()), seed);
    assert_eq!(StateMultibody::new(model.clone()).ndx(), 2 * nv);
    // The configuration alone (the state of kinematic models).
    let s = StateMultibody::configuration(model);
    assert!(s.is_configuration());
    assert_eq!((s.nx(), s.ndx(), s.nv()), (s.nq(), nv, 0));
    check_state(&s, seed + 100);
}

fn check_state(s: &StateMultibody, seed: u64) {
    let s = s.clone();
    let (nx, ndx) = (s.nx(), s.ndx());
    assert_eq!(nx, s.nq() + s.nv());
    let mut r = rng(seed);
    for _ in 0..10 {
        let x0 = random_state(&s, &mut r);
        let x1 = random_state(&s, &mut r);
        // diff and integrate are inverse to each other.
        let mut d = vec![0.0; ndx];
        let mut x2 = vec![0.0; nx];
        s.diff(&x0, &x1, &mut d);
        s.integrate(&x0, &d, &mut x2);
        let mut back = vec![0.0; ndx];
        s.diff(&x1, &x2, &mut back);
        assert!(back.iter().all(|e| e.abs() < 1e-10), "x0 ⊕ (x1 ⊖ x0) ≠ x1: {back:?}");

        let (n1, n2) = numdiff::jdiff(&s, &x0, &x1);
        let mut j1 = zeros(ndx, ndx);
        let mut j2 = zeros(ndx, ndx);
        s.jdiff(&x0, &x1, Some(j1.as_mut()), Some(j2.as_mut()));
        assert_mat_close("Jdiff first", j1.as_ref(), n1.as_ref(), TOL);
        assert_mat_close("Jdiff second", j2.as_ref(), n2.as_ref(), TOL);

        let dx = random_vec(&mut r, ndx, 0.5);
        let (n1, n2) = numdiff::jintegrate(&s, &x0, &dx);
        s.jintegrate(&x0, &dx, Some(j1.as_mut()), Some(j2.as_mut()), JacobianOp::Set);
        assert_mat_close("Jintegrate first", j1.as_ref(), n1.as_ref(), TOL);
        assert_mat_close("Jintegrate second", j2.as_ref(), n2.as_ref(), TOL);
        // Add and Remove accumulate onto what is there.
        let mut acc = j1.clone();
        s.jintegrate(&x0, &dx, Some(acc.as_mut()), None, JacobianOp::Add);
        s.jintegrate(&x0, &dx, Some(acc.as_mut()), None, JacobianOp::Remove);
        assert_mat_close("Add then Remove", acc.as_ref(), j1.as_ref(), 1e-14);

        // Transport: jin ← J · jin.
        for (which, j) in [(Jacobian::First, &j1), (Jacobian::Second, &j2)] {
            let mut jin = zeros(ndx, 7);
            for c in 0..7 {
                for (i, e) in random_vec(&mut r, ndx, 1.0).into_iter().enumerate() {
                    jin[(i, c)] = e;
                }
            }
            let mut expected = zeros(ndx, 7);
            gemm(expected.as_mut(), Op::Set, j.as_ref(), jin.as_ref(), 1.0);
            s.jintegrate_transport(&x0, &dx, jin.as_mut(), which);
            assert_mat_close("transport", jin.as_ref(), expected.as_ref(), 1e-12);
        }
    }
}

#[test]
fn solo12_with_a_free_flyer() {
    check(
        concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf"),
        RootJoint::FreeFlyer,
        1,
    );
}

#[test]
fn fixed_base_branched_tree() {
    check(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/robots/branched.urdf"),
        RootJoint::Fixed,
        2,
    );
}

#[test]
fn free_flyer_with_an_unbounded_revolute_joint() {
    check(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/robots/testbot.urdf"),
        RootJoint::FreeFlyer,
        3,
    );
}

/// Planar and floating joints inside the tree: `⊕`, `⊖` and their
/// Jacobians against finite differences.
#[test]
fn planar_and_floating_joints_inside_the_tree() {
    check(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/robots/jointzoo.urdf"),
        RootJoint::Fixed,
        17,
    );
}

//! Activations: gradients and Hessians against central differences at
//! random residuals, the barrier's conventions, parameter validation; and the
//! actuation models.

use crate::common;

use common::{random_vec, rng};
use crocus::multibody::{from_urdf_file, RootJoint};
use crocus::pieces::activation::{Activation, ActivationError};
use crocus::pieces::actuation::{Actuation, ActuationError};

const H: f64 = 1e-6;

fn all(nr: usize, r: &mut rand_chacha::ChaCha8Rng) -> Vec<Activation> {
    let w: Vec<f64> = random_vec(r, nr, 1.0).iter().map(|x| x.abs() + 0.1).collect();
    let lb: Vec<f64> = (0..nr)
        .map(|i| if i % 3 == 0 { f64::NEG_INFINITY } else { -0.3 })
        .collect();
    let ub: Vec<f64> = (0..nr).map(|i| if i % 4 == 1 { f64::INFINITY } else { 0.4 }).collect();
    vec![
        Activation::Quad { nr },
        Activation::weighted_quad(w.clone()).unwrap(),
        Activation::quadratic_barrier(&lb, &ub).unwrap(),
        Activation::weighted_quadratic_barrier(&lb, &ub, w).unwrap(),
        Activation::smooth_1norm(nr, 0.3).unwrap(),
        Activation::smooth_2norm(nr, 0.3).unwrap(),
    ]
}

#[test]
fn gradients_and_hessians_match_finite_differences() {
    let nr = 7;
    let mut g = rng(11);
    for act in all(nr, &mut g) {
        let mut d = act.create_data();
        let mut dp = act.create_data();
        let mut dm = act.create_data();
        for _ in 0..20 {
            let r = random_vec(&mut g, nr, 1.0);
            act.calc(&mut d, &r);
            act.calc_diff(&mut d, &r);
            for i in 0..nr {
                let (mut rp, mut rm) = (r.clone(), r.clone());
                rp[i] += H;
                rm[i] -= H;
                act.calc(&mut dp, &rp);
                act.calc(&mut dm, &rm);
                let fd = (dp.a - dm.a) / (2.0 * H);
                assert!((fd - d.Ar[i]).abs() < 1e-6, "{act:?}: Ar[{i}] {} vs {fd}", d.Ar[i]);
                act.calc_diff(&mut dp, &rp);
                act.calc_diff(&mut dm, &rm);
                for k in 0..nr {
                    let fd = (dp.Ar[k] - dm.Ar[k]) / (2.0 * H);
                    let an = if act.hessian_is_diagonal() {
                        if k == i {
                            d.Arr_diag[i]
                        } else {
                            0.0
                        }
                    } else {
                        d.Arr[(k, i)]
                    };
                    assert!((fd - an).abs() < 1e-5, "{act:?}: Arr[{k},{i}] {an} vs {fd}");
                }
            }
        }
    }
}

#[test]
fn the_barrier_follows_crocoddyl() {
    let act = Activation::quadratic_barrier(&[-1.0, f64::NEG_INFINITY], &[1.0, f64::NAN]).unwrap();
    // Non-finite bounds are stored as ∓f64::MAX.
    assert_eq!(
        act,
        Activation::QuadraticBarrier {
            lb: vec![-1.0, -f64::MAX],
            ub: vec![1.0, f64::MAX]
        }
    );
    let mut d = act.create_data();
    act.calc(&mut d, &[1.5, 1e6]);
    assert_eq!(d.a, 0.5 * 0.25);
    act.calc(&mut d, &[-3.0, 0.0]);
    assert_eq!(d.a, 0.5 * 4.0);
    // On the bound itself the Hessian diagonal is 1, the gradient 0.
    act.calc(&mut d, &[1.0, 0.0]);
    act.calc_diff(&mut d, &[1.0, 0.0]);
    assert_eq!(d.Ar, vec![0.0, 0.0]);
    assert_eq!(d.Arr_diag, vec![1.0, 0.0]);
}

#[test]
fn bad_parameters_are_errors() {
    assert!(matches!(
        Activation::quadratic_barrier(&[1.0], &[0.0]),
        Err(ActivationError::Invalid(m)) if m.contains("lower 1 above upper 0")
    ));
    assert!(matches!(
        Activation::quadratic_barrier(&[1.0, 2.0], &[3.0]),
        Err(ActivationError::Dimension {
            what: "ub",
            got: 1,
            expected: 2
        })
    ));
    assert!(
        matches!(Activation::weighted_quad(vec![1.0, -2.0]), Err(ActivationError::Invalid(m)) if m.contains("weight 1"))
    );
    assert!(Activation::weighted_quad(vec![f64::NAN]).is_err());
    assert!(Activation::smooth_1norm(3, 0.0).is_err());
    assert!(Activation::smooth_2norm(3, f64::NAN).is_err());
    assert!(matches!(
        Activation::weighted_quadratic_barrier(&[0.0], &[1.0], vec![1.0, 1.0]),
        Err(ActivationError::Dimension { what: "weights", .. })
    ));
}

#[test]
fn actuation_models() {
    let solo = from_urdf_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf"),
        RootJoint::FreeFlyer,
    )
    .unwrap();
    let fb = Actuation::floating_base(&solo).unwrap();
    assert_eq!((fb.nv(), fb.nu()), (18, 12));
    let u: Vec<f64> = (0..12).map(|i| i as f64 + 1.0).collect();
    let mut tau = vec![9.0; 18];
    fb.calc(&mut tau, &u);
    assert_eq!(&tau[..6], &[0.0; 6]);
    assert_eq!(&tau[6..], &u[..]);
    let s = fb.dtau_du();
    assert_eq!((s.nrows(), s.ncols()), (18, 12));
    assert_eq!((s[(6, 0)], s[(17, 11)], s[(0, 0)]), (1.0, 1.0, 0.0));

    let fixed = from_urdf_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf"),
        RootJoint::Fixed,
    )
    .unwrap();
    assert!(matches!(
        Actuation::floating_base(&fixed),
        Err(ActuationError::NoFreeFlyer(_))
    ));
    let full = Actuation::full(&fixed);
    assert_eq!((full.nv(), full.nu()), (12, 12));
    let mut tau = vec![0.0; 12];
    full.calc(&mut tau, &u);
    assert_eq!(tau, u);
}

//! Every analytical multibody derivative against central finite differences
//! in the tangent space, at random points, on Solo12 and the test robot.

use crate::common;

use common::{random_vec, rng};
use crocus::linalg::{zeros, Mat};
use crocus::multibody::algorithms::{aba, center_of_mass, forward_kinematics, rnea, update_frame_placements};
use crocus::multibody::centroidal::{centroidal_momentum_derivatives, centroidal_momentum_matrix, CentroidalData};
use crocus::multibody::configuration::{self, Argument};
use crocus::multibody::derivatives::{aba_derivatives, rnea_derivatives, DerivativeData};
use crocus::multibody::jacobians::{
    com_jacobian, com_velocity_derivatives, compute_joint_jacobians, frame_jacobian, ReferenceFrame,
};
use crocus::multibody::{from_urdf_file, Data, Model, RootJoint};
use crocus::spatial::explog::log6;

const H: f64 = 1e-6;

fn robots() -> Vec<Model> {
    let root = env!("CARGO_MANIFEST_DIR");
    vec![
        from_urdf_file(format!("{root}/problems/robots/solo12.urdf"), RootJoint::FreeFlyer).unwrap(),
        from_urdf_file(format!("{root}/tests/fixtures/robots/testbot.urdf"), RootJoint::Fixed).unwrap(),
        from_urdf_file(format!("{root}/tests/fixtures/robots/arm7.urdf"), RootJoint::Fixed).unwrap(),
        from_urdf_file(
            format!("{root}/tests/fixtures/robots/branched.urdf"),
            RootJoint::FreeFlyer,
        )
        .unwrap(),
        // Planar and floating joints inside the tree.
        from_urdf_file(format!("{root}/tests/fixtures/robots/jointzoo.urdf"), RootJoint::Fixed).unwrap(),
    ]
}

fn random_q(m: &Model, r: &mut rand_chacha::ChaCha8Rng) -> Vec<f64> {
    let mut q = vec![0.0; m.nq];
    configuration::integrate(m, &m.neutral(), &random_vec(r, m.nv, 1.0), &mut q);
    q
}

fn perturb(m: &Model, q: &[f64], c: usize, h: f64) -> Vec<f64> {
    let mut e = vec![0.0; m.nv];
    e[c] = h;
    let mut out = vec![0.0; m.nq];
    configuration::integrate(m, q, &e, &mut out);
    out
}

/// Central differences of `f: R^nv-tangent → R^n`, column by column.
fn fd(n: usize, nv: usize, f: impl FnMut(usize, f64) -> Vec<f64>) -> Mat<f64> {
    fd_step(n, nv, H, f)
}

/// The same with step `h` (the KKT solves are worse conditioned: round-off
/// dominates below h = 1e-5 there).
fn fd_step(n: usize, nv: usize, h: f64, mut f: impl FnMut(usize, f64) -> Vec<f64>) -> Mat<f64> {
    let mut j = zeros(n, nv);
    for c in 0..nv {
        let p = f(c, h);
        let m = f(c, -h);
        for r in 0..n {
            j[(r, c)] = (p[r] - m[r]) / (2.0 * h);
        }
    }
    j
}

fn assert_close(what: &str, a: &Mat<f64>, b: &Mat<f64>) {
    let mut scale: f64 = 1.0;
    let mut err: f64 = 0.0;
    for i in 0..a.nrows() {
        for j in 0..a.ncols() {
            scale = scale.max(b[(i, j)].abs());
            err = err.max((a[(i, j)] - b[(i, j)]).abs());
        }
    }
    assert!(err < 1e-6 * scale, "{what}: error {err:e} (scale {scale:e})");
}

#[test]
fn rnea_and_aba_derivatives_match_finite_differences() {
    for m in robots() {
        let mut r = rng(7);
        let mut d = Data::new(&m);
        let mut dd = DerivativeData::new(&m);
        for _ in 0..5 {
            let q = random_q(&m, &mut r);
            let v = random_vec(&mut r, m.nv, 2.0);
            let a = random_vec(&mut r, m.nv, 2.0);
            let tau = random_vec(&mut r, m.nv, 2.0);
            rnea_derivatives(&m, &mut d, &mut dd, &q, &v, &a);
            let mut d2 = Data::new(&m);
            let n_dq = fd(m.nv, m.nv, |c, h| {
                rnea(&m, &mut d2, &perturb(&m, &q, c, h), &v, &a).to_vec()
            });
            assert_close(&format!("{}: dtau/dq", m.name), &dd.dtau_dq, &n_dq);
            let n_dv = fd(m.nv, m.nv, |c, h| {
                let mut vp = v.clone();
                vp[c] += h;
                rnea(&m, &mut d2, &q, &vp, &a).to_vec()
            });
            assert_close(&format!("{}: dtau/dv", m.name), &dd.dtau_dv, &n_dv);

            aba_derivatives(&m, &mut d, &mut dd, &q, &v, &tau).unwrap();
            let n_dq = fd(m.nv, m.nv, |c, h| {
                aba(&m, &mut d2, &perturb(&m, &q, c, h), &v, &tau).to_vec()
            });
            assert_close(&format!("{}: dqdd/dq", m.name), &dd.ddq_dq, &n_dq);
            let n_dv = fd(m.nv, m.nv, |c, h| {
                let mut vp = v.clone();
                vp[c] += h;
                aba(&m, &mut d2, &q, &vp, &tau).to_vec()
            });
            assert_close(&format!("{}: dqdd/dv", m.name), &dd.ddq_dv, &n_dv);
            let n_dt = fd(m.nv, m.nv, |c, h| {
                let mut tp = tau.clone();
                tp[c] += h;
                aba(&m, &mut d2, &q, &v, &tp).to_vec()
            });
            assert_close(&format!("{}: dqdd/dtau", m.name), &dd.ddq_dtau, &n_dt);
        }
    }
}

#[test]
fn configuration_jacobians_match_finite_differences() {
    for m in robots() {
        let mut r = rng(8);
        for _ in 0..5 {
            let q = random_q(&m, &mut r);
            let q1 = random_q(&m, &mut r);
            let v = random_vec(&mut r, m.nv, 1.0);
            let mut qv = vec![0.0; m.nq];
            configuration::integrate(&m, &q, &v, &mut qv);
            let mut j = zeros(m.nv, m.nv);
            // d(q ⊕ v)/dq, expressed at q ⊕ v: (q⊕v)(q ⊕ δ) ⊖ (q ⊕ v).
            configuration::d_integrate(&m, &v, Argument::First, j.as_mut());
            let n = fd(m.nv, m.nv, |c, h| {
                let mut o = vec![0.0; m.nq];
                configuration::integrate(&m, &perturb(&m, &q, c, h), &v, &mut o);
                let mut dv = vec![0.0; m.nv];
                configuration::difference(&m, &qv, &o, &mut dv);
                dv
            });
            assert_close(&format!("{}: dIntegrate/dq", m.name), &j, &n);
            configuration::d_integrate(&m, &v, Argument::Second, j.as_mut());
            let n = fd(m.nv, m.nv, |c, h| {
                let mut vp = v.clone();
                vp[c] += h;
                let mut o = vec![0.0; m.nq];
                configuration::integrate(&m, &q, &vp, &mut o);
                let mut dv = vec![0.0; m.nv];
                configuration::difference(&m, &qv, &o, &mut dv);
                dv
            });
            assert_close(&format!("{}: dIntegrate/dv", m.name), &j, &n);
            for (arg, which) in [(Argument::First, 0), (Argument::Second, 1)] {
                configuration::d_difference(&m, &q, &q1, arg, j.as_mut());
                let n = fd(m.nv, m.nv, |c, h| {
                    let (a, b) = if which == 0 {
                        (perturb(&m, &q, c, h), q1.clone())
                    } else {
                        (q.clone(), perturb(&m, &q1, c, h))
                    };
                    let mut dv = vec![0.0; m.nv];
                    configuration::difference(&m, &a, &b, &mut dv);
                    dv
                });
                assert_close(&format!("{}: dDifference {arg:?}", m.name), &j, &n);
            }
        }
    }
}

#[test]
fn frame_and_com_jacobians_match_finite_differences() {
    for m in robots() {
        let mut r = rng(9);
        let mut d = Data::new(&m);
        let mut d2 = Data::new(&m);
        for _ in 0..5 {
            let q = random_q(&m, &mut r);
            compute_joint_jacobians(&m, &mut d, &q);
            let mut j = zeros(6, m.nv);
            for frame in 0..m.frames.len() {
                frame_jacobian(&m, &mut d, frame, ReferenceFrame::Local, j.as_mut());
                let o0 = d.oMf[frame];
                let n = fd(6, m.nv, |c, h| {
                    forward_kinematics(&m, &mut d2, &perturb(&m, &q, c, h));
                    update_frame_placements(&m, &mut d2);
                    log6(&o0.inverse_compose(&d2.oMf[frame]))
                        .to_vector()
                        .as_slice()
                        .to_vec()
                });
                assert_close(&format!("{}: J_local of {}", m.name, m.frames[frame].name), &j, &n);
            }
            com_jacobian(&m, &mut d, &q);
            let n = fd(3, m.nv, |c, h| {
                center_of_mass(&m, &mut d2, &perturb(&m, &q, c, h)).as_slice().to_vec()
            });
            assert_close(&format!("{}: Jcom", m.name), &d.Jcom, &n);
        }
    }
}

#[test]
fn com_velocity_derivatives_match_finite_differences() {
    // ∂(J_com(q) w)/∂q at a fixed joint velocity w.
    for m in robots() {
        let mut r = rng(10);
        let mut d = Data::new(&m);
        let mut d2 = Data::new(&m);
        let mut out = zeros(3, m.nv);
        for _ in 0..5 {
            let q = random_q(&m, &mut r);
            let w = random_vec(&mut r, m.nv, 2.0);
            com_jacobian(&m, &mut d, &q);
            com_velocity_derivatives(&m, &d, &w, out.as_mut());
            let n = fd(3, m.nv, |c, h| {
                com_jacobian(&m, &mut d2, &perturb(&m, &q, c, h));
                (0..3)
                    .map(|i| (0..m.nv).map(|k| d2.Jcom[(i, k)] * w[k]).sum())
                    .collect()
            });
            assert_close(&format!("{}: ∂(Jcom w)/∂q", m.name), &out, &n);
        }
    }
}

#[test]
fn centroidal_momentum_derivatives_match_finite_differences() {
    // ∂h_g/∂q at fixed v, and ∂h_g/∂v = A_g.
    for m in robots() {
        let mut r = rng(12);
        let mut d = Data::new(&m);
        let mut cd = CentroidalData::new(&m);
        let mut d2 = Data::new(&m);
        let mut cd2 = CentroidalData::new(&m);
        for _ in 0..5 {
            let q = random_q(&m, &mut r);
            let v = random_vec(&mut r, m.nv, 2.0);
            centroidal_momentum_derivatives(&m, &mut d, &mut cd, &q, &v);
            let dq = fd(6, m.nv, |c, h| {
                centroidal_momentum_matrix(&m, &mut d2, &mut cd2, &perturb(&m, &q, c, h), &v);
                cd2.hg.to_vector().as_slice().to_vec()
            });
            assert_close(&format!("{}: ∂h_g/∂q", m.name), &cd.dh_dq, &dq);
            let dv = fd(6, m.nv, |c, h| {
                let mut vp = v.clone();
                vp[c] += h;
                centroidal_momentum_matrix(&m, &mut d2, &mut cd2, &q, &vp);
                cd2.hg.to_vector().as_slice().to_vec()
            });
            assert_close(&format!("{}: ∂h_g/∂v", m.name), &cd.Ag, &dv);
        }
    }
}

#[test]
fn frame_velocity_and_acceleration_derivatives_match_finite_differences() {
    use crocus::multibody::algorithms::forward_kinematics_va;
    use crocus::multibody::derivatives::{
        forward_kinematics_derivatives, frame_acceleration_derivatives, frame_velocity_derivatives,
    };
    use crocus::multibody::jacobians::{frame_acceleration, frame_classical_acceleration, frame_velocity};
    for m in robots() {
        let mut r = rng(10);
        let mut d = Data::new(&m);
        let mut d2 = Data::new(&m);
        let mut dd = DerivativeData::new(&m);
        let frames: Vec<usize> = (0..m.frames.len()).step_by(3).collect();
        for _ in 0..3 {
            let q = random_q(&m, &mut r);
            let v = random_vec(&mut r, m.nv, 1.5);
            let a = random_vec(&mut r, m.nv, 1.5);
            forward_kinematics_derivatives(&m, &mut d, &mut dd, &q, &v, &a);
            let (mut vq, mut vv) = (zeros(6, m.nv), zeros(6, m.nv));
            let (mut aq, mut av, mut aa) = (zeros(6, m.nv), zeros(6, m.nv), zeros(6, m.nv));
            for &frame in &frames {
                for rf in [ReferenceFrame::Local, ReferenceFrame::LocalWorldAligned] {
                    let name = format!("{} {} {rf:?}", m.name, m.frames[frame].name);
                    frame_velocity_derivatives(&m, &d, &dd, frame, rf, vq.as_mut(), vv.as_mut());
                    let mut eval = |qq: &[f64], vvv: &[f64], aaa: &[f64], what: u8| -> Vec<f64> {
                        forward_kinematics_va(&m, &mut d2, qq, vvv, aaa);
                        let x = match what {
                            0 => frame_velocity(&m, &d2, frame, rf),
                            1 => frame_acceleration(&m, &d2, frame, rf),
                            _ => frame_classical_acceleration(&m, &d2, frame, rf),
                        };
                        x.to_vector().as_slice().to_vec()
                    };
                    let nq = fd(6, m.nv, |c, h| eval(&perturb(&m, &q, c, h), &v, &a, 0));
                    assert_close(&format!("{name}: dv/dq"), &vq, &nq);
                    let nv_ = fd(6, m.nv, |c, h| {
                        let mut vp = v.clone();
                        vp[c] += h;
                        eval(&q, &vp, &a, 0)
                    });
                    assert_close(&format!("{name}: dv/dv"), &vv, &nv_);
                    for (classical, what) in [(false, 1u8), (true, 2u8)] {
                        frame_acceleration_derivatives(
                            &m,
                            &d,
                            &dd,
                            frame,
                            rf,
                            classical,
                            aq.as_mut(),
                            av.as_mut(),
                            aa.as_mut(),
                        );
                        let n1 = fd(6, m.nv, |c, h| eval(&perturb(&m, &q, c, h), &v, &a, what));
                        assert_close(&format!("{name} classical={classical}: da/dq"), &aq, &n1);
                        let n2 = fd(6, m.nv, |c, h| {
                            let mut vp = v.clone();
                            vp[c] += h;
                            eval(&q, &vp, &a, what)
                        });
                        assert_close(&format!("{name} classical={classical}: da/dv"), &av, &n2);
                        let n3 = fd(6, m.nv, |c, h| {
                            let mut ap = a.clone();
                            ap[c] += h;
                            eval(&q, &v, &ap, what)
                        });
                        assert_close(&format!("{name} classical={classical}: da/da"), &aa, &n3);
                    }
                }
            }
        }
    }
}

fn contact_sets(m: &Model) -> Vec<Vec<crocus::multibody::contact::Contact>> {
    use crocus::multibody::contact::{Contact, ContactKind};
    let c = |n: &str, kind| Contact::new(m.frame_id(n).unwrap(), kind);
    let reference = crocus::spatial::Se3::from_rpy_xyz([0.3, -0.2, 0.5], [0.1, 0.2, -0.1]);
    if m.frame_id("FL_FOOT").is_some() {
        vec![
            vec![c("FL_FOOT", ContactKind::Point3D)],
            vec![c("FL_FOOT", ContactKind::Point3D), c("HR_FOOT", ContactKind::Point3D)],
            ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
                .iter()
                .map(|n| c(n, ContactKind::Point3D))
                .collect(),
            vec![c("FR_FOOT", ContactKind::Frame6D)],
            vec![c("FR_FOOT", ContactKind::Frame6D), c("HL_FOOT", ContactKind::Frame6D)],
            // Baumgarte stabilisation, position and velocity gains.
            vec![
                c("FL_FOOT", ContactKind::Point3D).with_baumgarte([30.0, 50.0], reference),
                c("HR_FOOT", ContactKind::Frame6D).with_baumgarte([20.0, 10.0], reference),
            ],
        ]
    } else if m.frame_id("tip").is_some() {
        vec![vec![c("tip", ContactKind::Point3D)]]
    } else if m.frame_id("camera").is_some() {
        vec![
            vec![c("camera", ContactKind::Point3D), c("slider", ContactKind::Point3D)],
            vec![c("camera", ContactKind::Frame6D)],
        ]
    } else if m.frame_id("tool0").is_some() {
        vec![
            vec![c("tool0", ContactKind::Point3D)],
            vec![c("tool0", ContactKind::Frame6D)],
            vec![c("tool0", ContactKind::Frame6D).with_baumgarte([15.0, 4.0], reference)],
        ]
    } else {
        vec![
            vec![
                c("left_sole", ContactKind::Point3D),
                c("right_sole", ContactKind::Point3D),
            ],
            vec![c("left_sole", ContactKind::Frame6D)],
        ]
    }
}

#[test]
fn contact_and_impulse_dynamics_derivatives_match_finite_differences() {
    use crocus::multibody::contact::{
        contact_dynamics, contact_dynamics_derivatives, impulse_dynamics, impulse_dynamics_derivatives,
        ContactDynamicsData,
    };
    for m in robots() {
        let mut r = rng(11);
        let mut d = Data::new(&m);
        let mut d2 = Data::new(&m);
        for contacts in contact_sets(&m) {
            let mut cd = ContactDynamicsData::new(&m, &contacts);
            let mut cd2 = ContactDynamicsData::new(&m, &contacts);
            let nc = cd.nc();
            let name = format!("{} with {} constraint rows", m.name, nc);
            for _ in 0..3 {
                let q = random_q(&m, &mut r);
                let v = random_vec(&mut r, m.nv, 1.0);
                let tau = random_vec(&mut r, m.nv, 1.0);
                contact_dynamics(&m, &mut d, &mut cd, &q, &v, &tau, 0.0).unwrap();
                contact_dynamics_derivatives(&m, &mut d, &mut cd, &v);
                let mut both = |qq: &[f64], vv: &[f64], tt: &[f64]| -> Vec<f64> {
                    contact_dynamics(&m, &mut d2, &mut cd2, qq, vv, tt, 0.0).unwrap();
                    cd2.out.iter().chain(&cd2.lambda).copied().collect()
                };
                let stack = |a: &Mat<f64>, b: &Mat<f64>| {
                    Mat::from_fn(a.nrows() + b.nrows(), a.ncols(), |i, j| {
                        if i < a.nrows() {
                            a[(i, j)]
                        } else {
                            b[(i - a.nrows(), j)]
                        }
                    })
                };
                let n = fd_step(m.nv + nc, m.nv, 1e-5, |c, h| both(&perturb(&m, &q, c, h), &v, &tau));
                assert_close(
                    &format!("{name}: contact d/dq"),
                    &stack(&cd.dout_dq, &cd.dlambda_dq),
                    &n,
                );
                let n = fd_step(m.nv + nc, m.nv, 1e-5, |c, h| {
                    let mut vp = v.clone();
                    vp[c] += h;
                    both(&q, &vp, &tau)
                });
                assert_close(
                    &format!("{name}: contact d/dv"),
                    &stack(&cd.dout_dv, &cd.dlambda_dv),
                    &n,
                );
                let n = fd_step(m.nv + nc, m.nv, 1e-5, |c, h| {
                    let mut tp = tau.clone();
                    tp[c] += h;
                    both(&q, &v, &tp)
                });
                assert_close(
                    &format!("{name}: contact d/dtau"),
                    &stack(&cd.dout_dtau, &cd.dlambda_dtau),
                    &n,
                );

                let e = 0.4;
                impulse_dynamics(&m, &mut d, &mut cd, &q, &v, e, 0.0).unwrap();
                impulse_dynamics_derivatives(&m, &mut d, &mut cd, &q, &v, e);
                let mut imp = |qq: &[f64], vv: &[f64]| -> Vec<f64> {
                    impulse_dynamics(&m, &mut d2, &mut cd2, qq, vv, e, 0.0).unwrap();
                    cd2.out.iter().chain(&cd2.lambda).copied().collect()
                };
                let n = fd_step(m.nv + nc, m.nv, 1e-5, |c, h| imp(&perturb(&m, &q, c, h), &v));
                assert_close(
                    &format!("{name}: impulse d/dq"),
                    &stack(&cd.dout_dq, &cd.dlambda_dq),
                    &n,
                );
                let n = fd_step(m.nv + nc, m.nv, 1e-5, |c, h| {
                    let mut vp = v.clone();
                    vp[c] += h;
                    imp(&q, &vp)
                });
                assert_close(
                    &format!("{name}: impulse d/dv"),
                    &stack(&cd.dout_dv, &cd.dlambda_dv),
                    &n,
                );
            }
        }
    }
}

#[test]
fn frame_jacobian_time_variation_matches_finite_differences_along_v() {
    use crocus::multibody::jacobians::{compute_joint_jacobians_time_variation, frame_jacobian_time_variation};
    for m in robots() {
        let mut r = rng(12);
        let mut d = Data::new(&m);
        let mut d2 = Data::new(&m);
        for _ in 0..5 {
            let q = random_q(&m, &mut r);
            let v = random_vec(&mut r, m.nv, 1.0);
            compute_joint_jacobians_time_variation(&m, &mut d, &q, &v);
            let mut dj = zeros(6, m.nv);
            let (mut jp, mut jm) = (zeros(6, m.nv), zeros(6, m.nv));
            for frame in (0..m.frames.len()).step_by(2) {
                for rf in [
                    ReferenceFrame::Local,
                    ReferenceFrame::World,
                    ReferenceFrame::LocalWorldAligned,
                ] {
                    frame_jacobian_time_variation(&m, &d, frame, rf, dj.as_mut());
                    // J(q ⊕ hv) − J(q ⊕ −hv), over 2h.
                    for (sign, out) in [(1.0, &mut jp), (-1.0, &mut jm)] {
                        let step: Vec<f64> = v.iter().map(|x| sign * H * x).collect();
                        let mut qs = vec![0.0; m.nq];
                        configuration::integrate(&m, &q, &step, &mut qs);
                        compute_joint_jacobians(&m, &mut d2, &qs);
                        frame_jacobian(&m, &mut d2, frame, rf, out.as_mut());
                    }
                    let n = Mat::from_fn(6, m.nv, |i, j| (jp[(i, j)] - jm[(i, j)]) / (2.0 * H));
                    assert_close(&format!("{} {} {rf:?}: dJ/dt", m.name, m.frames[frame].name), &dj, &n);
                }
            }
        }
    }
}

#[test]
fn interpolation_jacobians_match_finite_differences() {
    for m in robots() {
        let mut r = rng(13);
        for _ in 0..5 {
            let q0 = random_q(&m, &mut r);
            let q1 = random_q(&m, &mut r);
            let alpha = 0.37;
            let mut scratch = vec![0.0; m.nv];
            let mut work = zeros(m.nv, m.nv);
            let mut j = zeros(m.nv, m.nv);
            let mut qa = vec![0.0; m.nq];
            configuration::interpolate(&m, &q0, &q1, alpha, &mut scratch, &mut qa);
            for (arg, which) in [(Argument::First, 0), (Argument::Second, 1)] {
                configuration::d_interpolate(&m, &q0, &q1, alpha, arg, &mut scratch, &mut work, j.as_mut());
                let n = fd(m.nv, m.nv, |c, h| {
                    let (a, b) = if which == 0 {
                        (perturb(&m, &q0, c, h), q1.clone())
                    } else {
                        (q0.clone(), perturb(&m, &q1, c, h))
                    };
                    let mut s = vec![0.0; m.nv];
                    let mut o = vec![0.0; m.nq];
                    configuration::interpolate(&m, &a, &b, alpha, &mut s, &mut o);
                    let mut dv = vec![0.0; m.nv];
                    configuration::difference(&m, &qa, &o, &mut dv);
                    dv
                });
                assert_close(&format!("{}: dInterpolate {arg:?}", m.name), &j, &n);
            }
        }
    }
}

//! The contact-uncertainty noise models (paper §III-C, eqs. 21–24) on Solo12
//! at random states: the minimum-norm map and the null-space projector
//! against an SVD, the first-order invariance of the stance feet (also by
//! finite differences of the kinematics), the factor of the measurement
//! channel against the dense eq. (24), the landing-window schedule, and the
//! errors on bad input.

use crate::common;

use std::sync::Arc;

use common::{assert_mat_close, random_vec, rng};
use crocus::linalg::{gemm, zeros, Mat, Op};
use crocus::multibody::algorithms::{forward_kinematics, forward_kinematics_v, update_frame_placements};
use crocus::multibody::jacobians::{frame_velocity, ReferenceFrame};
use crocus::multibody::{from_urdf_file, Data, Model, RootJoint};
use crocus::noise::contact::{frame_id, frame_ids, leg_dofs, min_norm_inverse, null_space_projector, state_jacobian};
use crocus::noise::{
    airborne, landing_window, swing_window, Channel, ContactModel, ContactNoise, ContactNoiseError, FootVariances,
    KnotContacts, NoiseError, WindowStart,
};
use crocus::state::{State, StateMultibody};
use nalgebra::{DMatrix, DVector, Vector3};
use rand_chacha::ChaCha8Rng;

const TOL: f64 = 1e-9;

fn solo12() -> StateMultibody {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf");
    StateMultibody::new(Arc::new(from_urdf_file(path, RootJoint::FreeFlyer).unwrap()))
}

fn random_state(s: &StateMultibody, r: &mut ChaCha8Rng) -> Vec<f64> {
    let mut x = vec![0.0; s.nx()];
    let dx = random_vec(r, s.ndx(), 0.8);
    s.integrate(&s.zero(), &dx, &mut x);
    x
}

/// Runs `check` at `n` random states of `s` (seeded), with one `Data`.
fn at_random_states(
    s: &StateMultibody,
    seed: u64,
    n: usize,
    mut check: impl FnMut(&mut Data, &[f64], &mut ChaCha8Rng),
) {
    let mut data = Data::new(s.model());
    let mut r = rng(seed);
    for _ in 0..n {
        let x = random_state(s, &mut r);
        check(&mut data, &x, &mut r);
    }
}

/// `x ⊕ ε·dx`.
fn nudge(s: &StateMultibody, x: &[f64], dx: &DVector<f64>, eps: f64) -> Vec<f64> {
    let step: Vec<f64> = dx.iter().map(|e| eps * e).collect();
    let mut xe = vec![0.0; s.nx()];
    s.integrate(x, &step, &mut xe);
    xe
}

fn to_na(a: &Mat<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
}

fn from_na(a: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
}

/// The Moore–Penrose inverse and the null-space projector `I − V_r V_rᵀ`
/// from an SVD (independent of the Cholesky route of the library).
fn svd_pinv_and_projector(a: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.ncols();
    let svd = a.clone().svd(true, true);
    let u = svd.u.as_ref().unwrap();
    let vt = svd.v_t.as_ref().unwrap();
    let smax = svd.singular_values.max();
    let mut pinv = DMatrix::zeros(n, a.nrows());
    let mut proj = DMatrix::identity(n, n);
    for (k, &s) in svd.singular_values.iter().enumerate() {
        assert!(s > 1e-10 * smax, "rank-deficient test matrix");
        let v = vt.row(k).transpose();
        pinv += &v * u.column(k).transpose() / s;
        proj -= &v * v.transpose();
    }
    (pinv, proj)
}

fn ids(m: &Model, names: &[&str]) -> Vec<usize> {
    frame_ids(m, names).unwrap()
}

/// The cases of the brief: one swing foot and three stance feet, two and two.
fn cases(m: &Model) -> Vec<(Vec<usize>, Vec<usize>)> {
    vec![
        (ids(m, &["FL_FOOT"]), ids(m, &["FR_FOOT", "HL_FOOT", "HR_FOOT"])),
        (ids(m, &["FL_FOOT", "HR_FOOT"]), ids(m, &["FR_FOOT", "HL_FOOT"])),
    ]
}

fn foot_positions(s: &StateMultibody, data: &mut Data, x: &[f64], frames: &[usize]) -> Vec<Vector3<f64>> {
    let m = s.model();
    forward_kinematics(m, data, &x[..m.nq]);
    update_frame_placements(m, data);
    frames.iter().map(|&f| data.oMf[f].translation).collect()
}

fn foot_velocities(s: &StateMultibody, data: &mut Data, x: &[f64], frames: &[usize]) -> Vec<Vector3<f64>> {
    let m = s.model();
    forward_kinematics_v(m, data, &x[..m.nq], &x[m.nq..]);
    frames
        .iter()
        .map(|&f| frame_velocity(m, data, f, ReferenceFrame::LocalWorldAligned).linear)
        .collect()
}

fn max_change(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p - q).norm()).fold(0.0, f64::max)
}

/// `P_c A_s†` for one swing frame.
fn projected_map(s: &StateMultibody, data: &mut Data, x: &[f64], swing: usize, stance: &[usize]) -> DMatrix<f64> {
    let m = s.model();
    let a_s = state_jacobian(m, data, x, &[swing]).unwrap();
    let a_c = state_jacobian(m, data, x, stance).unwrap();
    let p = null_space_projector("stance", &a_c).unwrap();
    to_na(&p) * to_na(&min_norm_inverse("swing", &a_s).unwrap())
}

#[test]
fn min_norm_inverse_and_projector_match_an_svd() {
    let s = solo12();
    let m = s.model();
    at_random_states(&s, 1, 6, |data, x, _| {
        for (swing, stance) in cases(m) {
            for &f in &swing {
                let a_s = state_jacobian(m, data, x, &[f]).unwrap();
                assert_eq!((a_s.nrows(), a_s.ncols()), (6, s.ndx()));
                let (pinv, _) = svd_pinv_and_projector(&to_na(&a_s));
                let ours = min_norm_inverse("A_s", &a_s).unwrap();
                assert_mat_close("A_s†", ours.as_ref(), from_na(&pinv).as_ref(), TOL);
            }
            let a_c = state_jacobian(m, data, x, &stance).unwrap();
            assert_eq!(a_c.nrows(), 6 * stance.len());
            let (pinv, proj) = svd_pinv_and_projector(&to_na(&a_c));
            let ours = min_norm_inverse("A_c", &a_c).unwrap();
            assert_mat_close("A_c†", ours.as_ref(), from_na(&pinv).as_ref(), TOL);
            let p = null_space_projector("A_c", &a_c).unwrap();
            assert_mat_close("P_c", p.as_ref(), from_na(&proj).as_ref(), TOL);
            // P_c is an orthogonal projector.
            let p = to_na(&p);
            assert!((&p * &p - &p).amax() < TOL && (&p - p.transpose()).amax() < TOL);
        }
    });
    // No stance frames: P_c = I.
    let none = zeros(0, s.ndx());
    let p = null_space_projector("none", &none).unwrap();
    assert_mat_close(
        "P = I",
        p.as_ref(),
        Mat::<f64>::identity(s.ndx(), s.ndx()).as_ref(),
        0.0,
    );
}

/// Eq. (21) against central differences of the kinematics along each
/// tangent coordinate. The position rows `δp = J δq` are the exact
/// derivative; the velocity rows `δṗ = J̇ δq + J δv` are exact along the
/// joints and `δv`, but not along the free-flyer's `δq` (its `v` is in the
/// base frame, so `∂ṗ/∂q ≠ J̇` there): the stance feet's *velocities* are
/// kept to first order only up to that difference, their positions exactly.
/// This pins the paper's model as written.
#[test]
fn the_state_jacobian_is_the_derivative_of_the_foot_kinematics() {
    let s = solo12();
    let m = s.model();
    let feet = ids(m, &["FL_FOOT", "HR_FOOT"]);
    at_random_states(&s, 2, 3, |data, x, _| {
        let a = state_jacobian(m, data, x, &feet).unwrap();
        let h = 1e-6;
        let mut base_gap: f64 = 0.0;
        for c in 0..s.ndx() {
            let (mut xp, mut xm) = (vec![0.0; s.nx()], vec![0.0; s.nx()]);
            let mut dx = vec![0.0; s.ndx()];
            dx[c] = h;
            s.integrate(x, &dx, &mut xp);
            dx[c] = -h;
            s.integrate(x, &dx, &mut xm);
            let measures = [
                (
                    foot_positions(&s, data, &xp, &feet),
                    foot_positions(&s, data, &xm, &feet),
                ),
                (
                    foot_velocities(&s, data, &xp, &feet),
                    foot_velocities(&s, data, &xm, &feet),
                ),
            ];
            for (row, (plus, minus)) in measures.iter().enumerate() {
                for (i, (a_p, a_m)) in plus.iter().zip(minus).enumerate() {
                    let fd = (a_p - a_m) / (2.0 * h);
                    let err = (0..3)
                        .map(|k| (fd[k] - a[(6 * i + 3 * row + k, c)]).abs())
                        .fold(0.0, f64::max);
                    if row == 1 && c < 6 {
                        base_gap = base_gap.max(err);
                    } else {
                        assert!(err < 1e-6, "frame {i}, rows {row}, column {c}: error {err:e}");
                    }
                }
            }
        }
        assert!(
            base_gap > 1e-3,
            "J̇ now matches ∂ṗ/∂q on the base too ({base_gap:e}): update the docs"
        );
    });
}

#[test]
fn the_contact_deviation_leaves_the_stance_feet_in_place() {
    let s = solo12();
    let m = s.model();
    at_random_states(&s, 3, 5, |data, x, r| {
        for (swing, stance) in cases(m) {
            let a_c = to_na(&state_jacobian(m, data, x, &stance).unwrap());
            for &f in &swing {
                let map = projected_map(&s, data, x, f, &stance);
                let delta = DVector::from_vec(random_vec(r, 6, 1.0));
                let dx = &map * &delta;
                // First order, exactly: A_c · P_c A_s† δ = 0.
                let residual = (&a_c * &dx).amax();
                assert!(
                    residual <= TOL * a_c.amax() * dx.amax(),
                    "A_c P_c A_s† δ = {residual:e}"
                );
                // By finite differences: the stance feet move by O(ε²).
                let p0 = foot_positions(&s, data, x, &stance);
                let mut moved = [0.0; 2];
                for (k, eps) in [1e-4, 1e-5].into_iter().enumerate() {
                    let xe = nudge(&s, x, &dx, eps);
                    moved[k] = max_change(&foot_positions(&s, data, &xe, &stance), &p0);
                }
                let scale = dx.norm();
                assert!(
                    moved[0] < 1e-6 * scale * scale,
                    "stance feet moved by {:e} at ε = 1e-4",
                    moved[0]
                );
                let ratio = moved[0] / moved[1];
                assert!(ratio > 50.0, "position change not O(ε²): ratio {ratio} ({moved:?})");
            }
        }
    });
    // The feet's velocities: see `the_state_jacobian_is_the_derivative_of_the_foot_kinematics`.
}

#[test]
fn the_min_norm_map_recovers_the_foot_deviation() {
    let s = solo12();
    let m = s.model();
    let fl = frame_id(m, "FL_FOOT").unwrap();
    at_random_states(&s, 4, 5, |data, x, r| {
        let a_s = state_jacobian(m, data, x, &[fl]).unwrap();
        let pinv = min_norm_inverse("A_s", &a_s).unwrap();
        let mut prod = zeros(6, 6);
        gemm(prod.as_mut(), Op::Set, a_s.as_ref(), pinv.as_ref(), 1.0);
        assert_mat_close("A_s A_s†", prod.as_ref(), Mat::<f64>::identity(6, 6).as_ref(), TOL);
        // The unconstrained model moves the swing foot by ε δp at first order.
        let delta = DVector::from_vec(random_vec(r, 6, 1.0));
        let dx = to_na(&pinv) * &delta;
        let p0 = foot_positions(&s, data, x, &[fl])[0];
        let eps = 1e-6;
        let xe = nudge(&s, x, &dx, eps);
        let dp = (foot_positions(&s, data, &xe, &[fl])[0] - p0) / eps;
        let want = Vector3::new(delta[0], delta[1], delta[2]);
        assert!((dp - want).norm() < 1e-4 * want.norm(), "δp {dp:?}, expected {want:?}");
    });
}

/// The dense eq. (24), independent of the library's factor.
fn dense_gamma(
    s: &StateMultibody,
    data: &mut Data,
    x: &[f64],
    fs: &[f64],
    model: ContactModel,
    knot: &KnotContacts,
) -> DMatrix<f64> {
    let m = s.model();
    let (nv, ndx) = (s.nv(), s.ndx());
    let mut g = DMatrix::from_diagonal(&DVector::from_column_slice(fs));
    match model {
        ContactModel::Uniform => {}
        ContactModel::SwingJoints { position, velocity } => {
            let mut idx = std::collections::BTreeSet::new();
            for &f in &knot.swing {
                let leg = &m.frames[f].name[..2];
                for j in ["HAA", "HFE", "KFE"] {
                    let jid = m.joint_id(&format!("{leg}_{j}")).unwrap();
                    idx.insert(m.joints[jid].idx_v);
                }
            }
            for d in idx {
                g[(d, d)] += position;
                g[(nv + d, nv + d)] += velocity;
            }
        }
        ContactModel::Unconstrained(foot) | ContactModel::Contact(foot) => {
            let gc = DMatrix::from_diagonal(&DVector::from_iterator(
                6,
                foot.position.iter().chain(&foot.velocity).copied(),
            ));
            let p = match model {
                ContactModel::Contact(_) if !knot.stance.is_empty() => {
                    svd_pinv_and_projector(&to_na(&state_jacobian(m, data, x, &knot.stance).unwrap())).1
                }
                _ => DMatrix::identity(ndx, ndx),
            };
            for &f in &knot.swing {
                let (pinv, _) = svd_pinv_and_projector(&to_na(&state_jacobian(m, data, x, &[f]).unwrap()));
                let t = &p * pinv;
                g += &t * &gc * t.transpose();
            }
        }
    }
    g
}

#[test]
fn the_channel_factor_gives_eq_24() {
    let s = solo12();
    let m = s.model();
    let foot = FootVariances {
        position: [5e-4, 3e-4, 7e-4],
        velocity: [1e-4, 2e-4, 0.5e-4],
    };
    let models = [
        ContactModel::Uniform,
        ContactModel::SwingJoints {
            position: 5e-2,
            velocity: 1e-2,
        },
        ContactModel::Unconstrained(foot),
        ContactModel::Contact(foot),
        ContactModel::Contact(FootVariances::paper()),
    ];
    at_random_states(&s, 5, 4, |data, x, r| {
        let fs: Vec<f64> = random_vec(r, s.ndx(), 1e-3).iter().map(|e| 5e-3 + e).collect();
        let full = Channel::diagonal("Γ_fs", &fs).unwrap();
        let mut knots: Vec<KnotContacts> = cases(m)
            .into_iter()
            .map(|(swing, stance)| KnotContacts { stance, swing })
            .collect();
        knots.push(KnotContacts {
            stance: vec![],
            swing: ids(m, &["HL_FOOT"]),
        });
        knots.push(KnotContacts::default());
        for model in models {
            let noise = ContactNoise::new(full.clone(), model);
            for knot in &knots {
                let ch = noise.channel(m, data, x, knot).unwrap();
                assert_eq!(ch.rows(), s.ndx());
                let want = dense_gamma(&s, data, x, &fs, model, knot);
                assert_mat_close(
                    &format!("Γ of {model:?} at {knot:?}"),
                    ch.covariance_matrix().as_ref(),
                    from_na(&want).as_ref(),
                    TOL,
                );
            }
        }
    });
}

#[test]
fn swing_leg_dofs_exclude_the_free_flyer() {
    let s = solo12();
    let m = s.model();
    let fl = frame_id(m, "FL_FOOT").unwrap();
    let want: Vec<usize> = ["FL_HAA", "FL_HFE", "FL_KFE"]
        .iter()
        .map(|j| m.joints[m.joint_id(j).unwrap()].idx_v)
        .collect();
    assert_eq!(leg_dofs(m, fl).unwrap(), want);
    assert!(want.iter().all(|&d| d >= 6));
    // A frame on the base: no leg joints.
    let base = frame_id(m, "base_link").unwrap();
    assert!(leg_dofs(m, base).unwrap().is_empty());
}

#[test]
fn the_landing_window_runs_from_the_apex_to_after_touchdown() {
    // Frames 1..4 stand for four feet; foot 1 swings on knots 2..8 (apex 5,
    // touchdown 8) and again on 11..13; foot 2 swings on 0..3 (cut by the start).
    let all = [1, 2, 3, 4];
    let plan: Vec<KnotContacts> = (0..14)
        .map(|t| {
            let mut swing = vec![];
            if (2..8).contains(&t) || (11..13).contains(&t) {
                swing.push(1);
            }
            if t < 3 {
                swing.push(2);
            }
            let stance = all.iter().copied().filter(|f| !swing.contains(f)).collect();
            KnotContacts { stance, swing }
        })
        .collect();
    let w = landing_window(&plan, 4);
    let on = |f: usize| -> Vec<usize> { (0..14).filter(|&t| w[t].swing.contains(&f)).collect() };
    // Foot 1: apex 5 → touchdown 8 → +4 stopped by the lift-off at 11; then
    // apex 12 → end of horizon (touchdown 13, +4 cut at 14).
    assert_eq!(on(1), vec![5, 6, 7, 8, 9, 10, 12, 13]);
    // Foot 2: phase 0..3, apex 1, touchdown 3, +4 → 7.
    assert_eq!(on(2), vec![1, 2, 3, 4, 5, 6]);
    // An active frame is not a stance frame; the others keep the plan.
    assert_eq!(w[9].stance, vec![2, 3, 4]);
    assert_eq!(w[4].stance, vec![3, 4]);
    assert_eq!(
        w[0],
        KnotContacts {
            stance: vec![1, 3, 4],
            swing: vec![]
        }
    );
    // after = 0: the landing half of the swing only.
    let w0 = landing_window(&plan, 0);
    assert_eq!(
        (0..14).filter(|&t| w0[t].swing.contains(&1)).collect::<Vec<_>>(),
        vec![5, 6, 7, 12]
    );
    assert!(landing_window(&[], 3).is_empty());
}

#[test]
fn a_lift_off_window_covers_the_whole_swing_and_airborne_counts_every_lifted_foot() {
    // Feet 1..4; knots 3..9 have no stance foot, and the plan names only
    // feet 1, 2 as swinging on 6..9 (a ballistic phase, then a swing).
    let feet = [1, 2, 3, 4];
    let plan: Vec<KnotContacts> = (0..12)
        .map(|t| match t {
            3..=5 => KnotContacts {
                stance: vec![],
                swing: vec![],
            },
            6..=8 => KnotContacts {
                stance: vec![],
                swing: vec![1, 2],
            },
            _ => KnotContacts {
                stance: feet.to_vec(),
                swing: vec![],
            },
        })
        .collect();
    let air = airborne(&plan, &feet);
    assert_eq!(air[4].swing, feet.to_vec());
    assert_eq!(air[7].swing, feet.to_vec());
    assert!(air[2].swing.is_empty() && air[9].swing.is_empty());
    assert_eq!(air[10].stance, feet.to_vec());
    let on = |w: &[KnotContacts], f: usize| -> Vec<usize> { (0..12).filter(|&t| w[t].swing.contains(&f)).collect() };
    // From lift-off (knot 3) to touchdown (9) plus one knot.
    let w = swing_window(&air, WindowStart::LiftOff, 1);
    for f in feet {
        assert_eq!(on(&w, f), vec![3, 4, 5, 6, 7, 8, 9]);
    }
    assert_eq!(w[9].stance, Vec::<usize>::new());
    assert_eq!(w[10].stance, feet.to_vec());
    // From the apex (3 + 6/2 = 6): the landing half.
    let w = swing_window(&air, WindowStart::Apex, 0);
    assert_eq!(on(&w, 3), vec![6, 7, 8]);
    assert_eq!(w, landing_window(&air, 0));
    // On the plan as written, feet 3 and 4 never swing.
    assert!(on(&swing_window(&plan, WindowStart::LiftOff, 0), 3).is_empty());
}

#[test]
fn measurements_over_a_horizon() {
    let s = solo12();
    let m = s.model();
    let mut r = rng(6);
    let (fl, others) = (ids(m, &["FL_FOOT"]), ids(m, &["FR_FOOT", "HL_FOOT", "HR_FOOT"]));
    let mut all = others.clone();
    all.extend(&fl);
    let plan: Vec<KnotContacts> = (0..10)
        .map(|t| {
            if (2..6).contains(&t) {
                KnotContacts {
                    stance: others.clone(),
                    swing: fl.clone(),
                }
            } else {
                KnotContacts {
                    stance: all.clone(),
                    swing: vec![],
                }
            }
        })
        .collect();
    let schedule = landing_window(&plan, 2);
    let xs: Vec<Vec<f64>> = (0..10).map(|_| random_state(&s, &mut r)).collect();
    let full = Channel::isotropic("Γ_fs", s.ndx(), 5e-3).unwrap();
    let noise = ContactNoise::new(full.clone(), ContactModel::Contact(FootVariances::paper()));
    let ms = noise.measurements(m, &xs, &schedule).unwrap();
    assert_eq!(ms.len(), 10);
    let mut data = Data::new(m);
    for (t, meas) in ms.iter().enumerate() {
        assert_mat_close(
            "H = I",
            meas.jacobian.as_ref(),
            Mat::<f64>::identity(36, 36).as_ref(),
            0.0,
        );
        let on = (4..8).contains(&t);
        assert_eq!(meas.noise.sources(), 36 + if on { 6 } else { 0 }, "knot {t}");
        let want = noise.channel(m, &mut data, &xs[t], &schedule[t]).unwrap();
        assert_eq!(meas.noise, want);
    }
    // The noise description the solver takes accepts them.
    let n = crocus::noise::Noise {
        process: vec![Channel::isotropic("Ω", 36, 1e-6).unwrap(); 10],
        measurement: Some((crocus::noise::MeasurementForm::Filtered, ms)),
        initial: Channel::none(36),
    };
    n.check(10, 36).unwrap();
}

#[test]
fn bad_input_is_a_typed_error() {
    let s = solo12();
    let m = s.model();
    let mut data = Data::new(m);
    let x = s.zero();
    // Unknown frame names: a suggestion, or the list.
    let e = frame_id(m, "FL_FOTO").unwrap_err();
    assert!(matches!(&e, ContactNoiseError::UnknownFrame { name, .. } if name == "FL_FOTO"));
    let msg = e.to_string();
    assert!(
        msg.contains("'FL_FOTO'") && msg.contains("did you mean 'FL_FOOT'"),
        "{msg}"
    );
    let msg = KnotContacts::named(m, &["FR_FOOT"], &["left_hand"])
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("'left_hand'") && msg.contains("frames are") && msg.contains("HR_FOOT"),
        "{msg}"
    );
    let both = KnotContacts::named(m, &["FR_FOOT", "FL_FOOT"], &["FL_FOOT"]).unwrap();
    let uniform = ContactNoise::new(
        Channel::isotropic("Γ_fs", s.ndx(), 5e-3).unwrap(),
        ContactModel::Uniform,
    );
    let e = uniform.channel(m, &mut data, &x, &both).unwrap_err();
    assert_eq!(e.to_string(), "frame 'FL_FOOT' is both a stance and a swing frame");
    // Wrong-length and non-finite states.
    let fl = ids(m, &["FL_FOOT"]);
    let e = state_jacobian(m, &mut data, &x[..s.nx() - 1], &fl).unwrap_err();
    assert_eq!(
        e,
        ContactNoiseError::Length {
            what: "state x = (q, v)".into(),
            got: s.nx() - 1,
            expected: s.nx()
        }
    );
    let mut bad = x.clone();
    bad[3] = f64::NAN;
    assert!(matches!(
        state_jacobian(m, &mut data, &bad, &fl),
        Err(ContactNoiseError::NonFinite { index: 3, .. })
    ));
    // A frame index out of range.
    let e = state_jacobian(m, &mut data, &x, &[m.frames.len()]).unwrap_err();
    assert!(matches!(e, ContactNoiseError::FrameIndex { .. }), "{e}");
    // A frame no joint moves (the universe) and the same stance foot twice: singular.
    let full = Channel::isotropic("Γ_fs", s.ndx(), 5e-3).unwrap();
    let contact = ContactNoise::new(full.clone(), ContactModel::Contact(FootVariances::paper()));
    let knot = KnotContacts {
        stance: vec![],
        swing: vec![0],
    };
    let e = contact.channel(m, &mut data, &x, &knot).unwrap_err();
    assert!(matches!(e, ContactNoiseError::Singular { .. }), "{e}");
    assert!(e.to_string().contains("universe"), "{e}");
    let fr = ids(m, &["FR_FOOT"])[0];
    let knot = KnotContacts {
        stance: vec![fr, fr],
        swing: fl.clone(),
    };
    let e = contact.channel(m, &mut data, &x, &knot).unwrap_err();
    assert!(matches!(e, ContactNoiseError::Singular { .. }), "{e}");
    // Bad variances and a full-state noise of the wrong size.
    let neg = ContactNoise::new(
        full.clone(),
        ContactModel::Contact(FootVariances::isotropic(-1.0, 1e-4)),
    );
    let knot = KnotContacts {
        stance: vec![fr],
        swing: fl.clone(),
    };
    assert!(matches!(
        neg.channel(m, &mut data, &x, &knot),
        Err(ContactNoiseError::Noise(NoiseError::NotCovariance { .. }))
    ));
    let nan = ContactNoise::new(
        full.clone(),
        ContactModel::SwingJoints {
            position: f64::NAN,
            velocity: 0.0,
        },
    );
    assert!(nan.channel(m, &mut data, &x, &knot).is_err());
    let small = ContactNoise::new(Channel::isotropic("Γ_fs", 12, 1.0).unwrap(), ContactModel::Uniform);
    assert!(matches!(
        small.channel(m, &mut data, &x, &knot),
        Err(ContactNoiseError::Noise(NoiseError::Shape { .. }))
    ));
    // A horizon: as many states as knots, and errors name the knot.
    let e = contact
        .measurements(m, std::slice::from_ref(&x), &[knot.clone(), knot.clone()])
        .unwrap_err();
    assert!(
        matches!(
            e,
            ContactNoiseError::Length {
                got: 1,
                expected: 2,
                ..
            }
        ),
        "{e}"
    );
    let e = contact
        .measurements(m, &[x.clone(), x[..5].to_vec()], &[knot.clone(), knot.clone()])
        .unwrap_err();
    assert!(matches!(e, ContactNoiseError::AtKnot { knot: 1, .. }), "{e}");
    assert!(e.to_string().starts_with("knot 1: state x = (q, v): length 5"), "{e}");
    // An empty A: no rows to invert is fine for the projector, a singular A is not.
    assert!(min_norm_inverse("zero", &zeros(6, 36)).is_err());
}

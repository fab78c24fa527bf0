//! The multibody layer against Pinocchio 4.0.0 (fixtures from
//! `tools/gen_pinocchio_fixture.py`): model structure, frame placements,
//! RNEA, nonlinear effects, CRBA, ABA, centre of mass, integrate, difference.

use crocus::linalg::zeros;
use crocus::multibody::algorithms::{
    aba, center_of_mass, crba, forward_kinematics, forward_kinematics_va, nonlinear_effects, rnea,
    update_frame_placements,
};
use crocus::multibody::centroidal::{centroidal_momentum_derivatives, centroidal_momentum_matrix, CentroidalData};
use crocus::multibody::configuration::Argument;
use crocus::multibody::contact::{contact_dynamics, impulse_dynamics, Contact, ContactDynamicsData, ContactKind};
use crocus::multibody::derivatives::{aba_derivatives, rnea_derivatives, DerivativeData};
use crocus::multibody::jacobians::{
    com_jacobian, compute_joint_jacobians, compute_joint_jacobians_time_variation, compute_minverse,
    frame_acceleration, frame_classical_acceleration, frame_jacobian, frame_jacobian_time_variation, frame_velocity,
    ReferenceFrame,
};
use crocus::multibody::{configuration, from_urdf_file, Data, FrameKind, Model, RootJoint};
use serde::Deserialize;

#[derive(Deserialize)]
struct Fixture {
    pinocchio_version: String,
    urdf: String,
    free_flyer: bool,
    nq: usize,
    nv: usize,
    mass: f64,
    joints: Vec<JointRow>,
    contacts: Vec<String>,
    frames: Vec<FrameRow>,
    #[serde(default)]
    armature: Option<Vec<f64>>,
    points: Vec<Point>,
}

#[derive(Deserialize)]
struct JointRow {
    name: String,
    idx_q: i64,
    idx_v: i64,
    parent: usize,
}

#[derive(Deserialize)]
struct FrameRow {
    name: String,
    parent_joint: usize,
    #[serde(rename = "type")]
    kind: String,
}

#[derive(Deserialize)]
struct Pose {
    #[serde(rename = "R")]
    r: Vec<Vec<f64>>,
    p: Vec<f64>,
}

#[derive(Deserialize)]
struct Point {
    q: Vec<f64>,
    q1: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    tau: Vec<f64>,
    #[serde(rename = "oMf")]
    omf: Vec<Pose>,
    rnea: Vec<f64>,
    nle: Vec<f64>,
    crba: Vec<Vec<f64>>,
    aba: Vec<f64>,
    com: Vec<f64>,
    integrate: Vec<f64>,
    difference: Vec<f64>,
    #[serde(rename = "Jcom")]
    jcom: Vec<Vec<f64>>,
    #[serde(rename = "Minv")]
    minv: Vec<Vec<f64>>,
    frames: std::collections::BTreeMap<String, std::collections::BTreeMap<String, serde_json::Value>>,
    contact_ddq: Vec<f64>,
    contact_lambda: Vec<f64>,
    impulse_v_after: Vec<f64>,
    impulse_lambda: Vec<f64>,
    dtau_dq: Vec<Vec<f64>>,
    dtau_dv: Vec<Vec<f64>>,
    ddq_dq: Vec<Vec<f64>>,
    ddq_dv: Vec<Vec<f64>>,
    #[serde(rename = "Ag")]
    ag: Vec<Vec<f64>>,
    hg: Vec<f64>,
    dh_dq: Vec<Vec<f64>>,
    dintegrate_dq: Vec<Vec<f64>>,
    dintegrate_dv: Vec<Vec<f64>>,
    ddifference_dq0: Vec<Vec<f64>>,
    ddifference_dq1: Vec<Vec<f64>>,
}

const TOL: f64 = 1e-9;

fn load(name: &str) -> (Fixture, Model) {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/tests/fixtures/pinocchio_{name}.json")).unwrap();
    let f: Fixture = serde_json::from_str(&text).unwrap();
    let rj = if f.free_flyer {
        RootJoint::FreeFlyer
    } else {
        RootJoint::Fixed
    };
    let mut m = from_urdf_file(format!("{root}/{}", f.urdf), rj).unwrap();
    if let Some(a) = &f.armature {
        m.set_armature(a).unwrap();
    }
    (f, m)
}

fn close(what: &str, a: &[f64], b: &[f64], scale: f64) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let e = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(
        e <= TOL * scale.max(1.0),
        "{what}: max error {e:e}\nours   {a:?}\ntheirs {b:?}"
    );
}

fn flat(m: &crocus::linalg::Mat<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| (i, j)))
        .map(|(i, j)| m[(i, j)])
        .collect()
}

fn check_structure(f: &Fixture, m: &Model) {
    assert_eq!(f.pinocchio_version, "4.0.0");
    assert_eq!((m.nq, m.nv), (f.nq, f.nv));
    assert!((m.mass() - f.mass).abs() < 1e-12);
    assert_eq!(m.njoints(), f.joints.len());
    for (j, r) in m.joints.iter().zip(&f.joints).skip(1) {
        assert_eq!(j.name, r.name);
        assert_eq!(j.parent, r.parent, "{}", j.name);
        assert_eq!(j.idx_q as i64, r.idx_q, "{}", j.name);
        assert_eq!(j.idx_v as i64, r.idx_v, "{}", j.name);
    }
    assert_eq!(m.frames.len(), f.frames.len());
    for (fr, r) in m.frames.iter().zip(&f.frames) {
        assert_eq!(fr.name, r.name);
        assert_eq!(fr.parent_joint, r.parent_joint, "{}", fr.name);
        let kind = match fr.kind {
            FrameKind::Universe | FrameKind::FixedJoint => "FIXED_JOINT",
            FrameKind::Joint => "JOINT",
            FrameKind::Body => "BODY",
        };
        assert_eq!(kind, r.kind, "{}", fr.name);
    }
}

fn check_points(f: &Fixture, m: &Model) {
    let mut d = Data::new(m);
    for (k, p) in f.points.iter().enumerate() {
        forward_kinematics(m, &mut d, &p.q);
        update_frame_placements(m, &mut d);
        for (i, pose) in p.omf.iter().enumerate() {
            let o = &d.oMf[i];
            let r: Vec<f64> = (0..3)
                .flat_map(|a| (0..3).map(move |b| (a, b)))
                .map(|(a, b)| o.rotation[(a, b)])
                .collect();
            let rr: Vec<f64> = pose.r.iter().flatten().copied().collect();
            close(&format!("point {k}: oMf[{}].R", m.frames[i].name), &r, &rr, 1.0);
            close(
                &format!("point {k}: oMf[{}].p", m.frames[i].name),
                o.translation.as_slice(),
                &pose.p,
                1.0,
            );
        }
        let scale = p.rnea.iter().fold(1.0f64, |s, x| s.max(x.abs()));
        close(
            &format!("point {k}: rnea"),
            rnea(m, &mut d, &p.q, &p.v, &p.a),
            &p.rnea,
            scale,
        );
        close(
            &format!("point {k}: nle"),
            nonlinear_effects(m, &mut d, &p.q, &p.v),
            &p.nle,
            scale,
        );
        let mm = crba(m, &mut d, &p.q);
        let ours: Vec<f64> = (0..m.nv)
            .flat_map(|i| (0..m.nv).map(move |j| (i, j)))
            .map(|(i, j)| mm[(i, j)])
            .collect();
        let theirs: Vec<f64> = p.crba.iter().flatten().copied().collect();
        close(&format!("point {k}: crba"), &ours, &theirs, 1.0);
        let scale = p.aba.iter().fold(1.0f64, |s, x| s.max(x.abs()));
        close(
            &format!("point {k}: aba"),
            aba(m, &mut d, &p.q, &p.v, &p.tau),
            &p.aba,
            scale,
        );
        close(
            &format!("point {k}: com"),
            center_of_mass(m, &mut d, &p.q).as_slice(),
            &p.com,
            1.0,
        );
        let mut qo = vec![0.0; m.nq];
        configuration::integrate(m, &p.q, &p.v, &mut qo);
        close(&format!("point {k}: integrate"), &qo, &p.integrate, 1.0);
        let mut vo = vec![0.0; m.nv];
        configuration::difference(m, &p.q, &p.q1, &mut vo);
        close(&format!("point {k}: difference"), &vo, &p.difference, 1.0);
        // Contact and impulse dynamics (point contacts, LOCAL; restitution 0.3).
        let contacts: Vec<Contact> = f
            .contacts
            .iter()
            .map(|n| Contact::new(m.frame_id(n).unwrap(), ContactKind::Point3D))
            .collect();
        let mut cd = ContactDynamicsData::new(m, &contacts);
        contact_dynamics(m, &mut d, &mut cd, &p.q, &p.v, &p.tau, 0.0).unwrap();
        let s1 = p.contact_ddq.iter().fold(1.0f64, |s, x| s.max(x.abs()));
        close(&format!("point {k}: contact ddq"), &cd.out, &p.contact_ddq, s1);
        let s2 = p.contact_lambda.iter().fold(1.0f64, |s, x| s.max(x.abs()));
        close(&format!("point {k}: contact lambda"), &cd.lambda, &p.contact_lambda, s2);
        impulse_dynamics(m, &mut d, &mut cd, &p.q, &p.v, 0.3, 0.0).unwrap();
        close(&format!("point {k}: impulse v+"), &cd.out, &p.impulse_v_after, 1.0);
        close(&format!("point {k}: impulse"), &cd.lambda, &p.impulse_lambda, 1.0);
        // Dynamics derivatives.
        let mut dd = DerivativeData::new(m);
        rnea_derivatives(m, &mut d, &mut dd, &p.q, &p.v, &p.a);
        let sc = |x: &Vec<Vec<f64>>| x.iter().flatten().fold(1.0f64, |s, v| s.max(v.abs()));
        close(
            &format!("point {k}: dtau_dq"),
            &flat(&dd.dtau_dq),
            &p.dtau_dq.concat(),
            sc(&p.dtau_dq),
        );
        close(
            &format!("point {k}: dtau_dv"),
            &flat(&dd.dtau_dv),
            &p.dtau_dv.concat(),
            sc(&p.dtau_dv),
        );
        aba_derivatives(m, &mut d, &mut dd, &p.q, &p.v, &p.tau).unwrap();
        close(
            &format!("point {k}: ddq_dq"),
            &flat(&dd.ddq_dq),
            &p.ddq_dq.concat(),
            sc(&p.ddq_dq),
        );
        close(
            &format!("point {k}: ddq_dv"),
            &flat(&dd.ddq_dv),
            &p.ddq_dv.concat(),
            sc(&p.ddq_dv),
        );
        // Centroidal momentum matrix, momentum and its configuration derivative.
        let mut cd = CentroidalData::new(m);
        centroidal_momentum_matrix(m, &mut d, &mut cd, &p.q, &p.v);
        close(&format!("point {k}: Ag"), &flat(&cd.Ag), &p.ag.concat(), sc(&p.ag));
        close(&format!("point {k}: hg"), cd.hg.to_vector().as_slice(), &p.hg, 1.0);
        cd.dh_dq.fill(f64::NAN);
        centroidal_momentum_derivatives(m, &mut d, &mut cd, &p.q, &p.v);
        close(
            &format!("point {k}: dh_dq"),
            &flat(&cd.dh_dq),
            &p.dh_dq.concat(),
            sc(&p.dh_dq),
        );
        // Jacobians, frame kinematics, CoM Jacobian, M⁻¹.
        com_jacobian(m, &mut d, &p.q);
        close(&format!("point {k}: Jcom"), &flat(&d.Jcom), &p.jcom.concat(), 1.0);
        compute_minverse(m, &mut d, &p.q).unwrap();
        let scale = p.minv.iter().flatten().fold(1.0f64, |s, x| s.max(x.abs()));
        close(&format!("point {k}: Minv"), &flat(&d.Minv), &p.minv.concat(), scale);
        compute_joint_jacobians(m, &mut d, &p.q);
        forward_kinematics_va(m, &mut d, &p.q, &p.v, &p.a);
        let mut jf = zeros(6, m.nv);
        assert_eq!(p.frames.len(), 3);
        assert!(f.points.len() >= 20);
        for (fname, entry) in &p.frames {
            let fid = m.frame_id(fname).unwrap();
            for (rname, rf) in [
                ("LOCAL", ReferenceFrame::Local),
                ("WORLD", ReferenceFrame::World),
                ("LOCAL_WORLD_ALIGNED", ReferenceFrame::LocalWorldAligned),
            ] {
                compute_joint_jacobians_time_variation(m, &mut d, &p.q, &p.v);
                frame_jacobian_time_variation(m, &d, fid, rf, jf.as_mut());
                let theirs: Vec<Vec<f64>> = serde_json::from_value(entry[&format!("dJ_{rname}")].clone()).unwrap();
                close(
                    &format!("point {k}: dJ {fname} {rname}"),
                    &flat(&jf),
                    &theirs.concat(),
                    10.0,
                );
                compute_joint_jacobians(m, &mut d, &p.q);
                forward_kinematics_va(m, &mut d, &p.q, &p.v, &p.a);
                frame_jacobian(m, &mut d, fid, rf, jf.as_mut());
                let theirs: Vec<Vec<f64>> = serde_json::from_value(entry[&format!("J_{rname}")].clone()).unwrap();
                close(
                    &format!("point {k}: J {fname} {rname}"),
                    &flat(&jf),
                    &theirs.concat(),
                    1.0,
                );
                let vec = |key: &str| -> Vec<f64> { serde_json::from_value(entry[key].clone()).unwrap() };
                let v = frame_velocity(m, &d, fid, rf).to_vector();
                close(
                    &format!("point {k}: v {fname} {rname}"),
                    v.as_slice(),
                    &vec(&format!("v_{rname}")),
                    1.0,
                );
                let a = frame_acceleration(m, &d, fid, rf).to_vector();
                close(
                    &format!("point {k}: a {fname} {rname}"),
                    a.as_slice(),
                    &vec(&format!("a_{rname}")),
                    10.0,
                );
                if rf != ReferenceFrame::World {
                    let ac = frame_classical_acceleration(m, &d, fid, rf).to_vector();
                    close(
                        &format!("point {k}: ac {fname} {rname}"),
                        ac.as_slice(),
                        &vec(&format!("ac_{rname}")),
                        10.0,
                    );
                }
            }
        }
        let mut jm = zeros(m.nv, m.nv);
        for (arg, which, theirs) in [
            (0, Argument::First, &p.dintegrate_dq),
            (0, Argument::Second, &p.dintegrate_dv),
            (1, Argument::First, &p.ddifference_dq0),
            (1, Argument::Second, &p.ddifference_dq1),
        ] {
            if arg == 0 {
                configuration::d_integrate(m, &p.v, which, jm.as_mut());
            } else {
                configuration::d_difference(m, &p.q, &p.q1, which, jm.as_mut());
            }
            let ours: Vec<f64> = (0..m.nv)
                .flat_map(|i| (0..m.nv).map(move |j| (i, j)))
                .map(|(i, j)| jm[(i, j)])
                .collect();
            let theirs: Vec<f64> = theirs.iter().flatten().copied().collect();
            close(
                &format!(
                    "point {k}: d{} {which:?}",
                    if arg == 0 { "Integrate" } else { "Difference" }
                ),
                &ours,
                &theirs,
                1.0,
            );
        }
    }
}

#[test]
fn solo12_matches_pinocchio() {
    let (f, m) = load("solo12");
    check_structure(&f, &m);
    assert_eq!(m.frame_id("FL_FOOT"), Some(10));
    assert_eq!(m.frame_id("HR_FOOT"), Some(34));
    check_points(&f, &m);
}

#[test]
fn testbot_matches_pinocchio() {
    let (f, m) = load("testbot");
    check_structure(&f, &m);
    check_points(&f, &m);
}

#[test]
fn arm7_matches_pinocchio() {
    let (f, m) = load("arm7");
    check_structure(&f, &m);
    check_points(&f, &m);
}

#[test]
fn branched_tree_matches_pinocchio() {
    let (f, m) = load("branched");
    check_structure(&f, &m);
    check_points(&f, &m);
}

/// Planar and floating joints inside the tree (with revolute, continuous,
/// prismatic and fixed ones around them): every quantity of the fixture,
/// integrate and difference with their Jacobians included.
#[test]
fn planar_and_floating_joints_match_pinocchio() {
    let (f, m) = load("jointzoo");
    check_structure(&f, &m);
    assert_eq!((m.nq, m.nv), (15, 12));
    check_points(&f, &m);
}

/// The same robot with an armature on every dof (the planar and floating
/// joints' included): Pinocchio adds it to M in every algorithm (RNEA,
/// CRBA, ABA, their derivatives, contact and impulse dynamics), and so
/// does crocus.
#[test]
fn armature_matches_pinocchio() {
    let (f, m) = load("jointzoo_armature");
    check_structure(&f, &m);
    assert!(m.armature().iter().all(|a| *a > 0.0));
    check_points(&f, &m);
    let (_, plain) = load("jointzoo");
    let mut data = crocus::multibody::Data::new(&plain);
    let p = &f.points[0];
    let tau = crocus::multibody::algorithms::rnea(&plain, &mut data, &p.q, &p.v, &p.a).to_vec();
    let e = tau.iter().zip(&p.rnea).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(e > 1e-3, "the armature changes τ: {e}");
}

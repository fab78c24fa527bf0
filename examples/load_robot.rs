//! Loading a robot from URDF and evaluating its dynamics: frames, inverse and
//! forward dynamics, derivatives, and contact dynamics on the four feet.
//!
//! `cargo run --release --example load_robot`

use crocus::multibody::algorithms::{aba, forward_kinematics, rnea, update_frame_placements};
use crocus::multibody::configuration;
use crocus::multibody::contact::{
    contact_dynamics, contact_dynamics_derivatives, Contact, ContactDynamicsData, ContactKind,
};
use crocus::multibody::derivatives::{rnea_derivatives, DerivativeData};
use crocus::multibody::{from_urdf_file, srdf, Data, RootJoint};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // A free-flyer root makes the base floating: q = (x, y, z, qx, qy, qz, qw, joints…).
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf");
    let model = from_urdf_file(path, RootJoint::FreeFlyer)?;
    println!(
        "{}: nq = {}, nv = {}, mass = {:.4} kg",
        model.name,
        model.nq,
        model.nv,
        model.mass()
    );

    // Named postures come from the SRDF: the standing posture.
    let srdf = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.srdf");
    let postures = srdf::read_postures(&model, srdf)?;
    let q = postures
        .iter()
        .find(|(name, _)| name == "standing")
        .ok_or("no standing posture")?
        .1
        .clone();
    let v = vec![0.0; model.nv];

    // One Data per thread or per knot; algorithms are free functions.
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &q);
    update_frame_placements(&model, &mut data);
    let fl = model.frame_id("FL_FOOT").ok_or("no FL_FOOT frame")?;
    println!("FL_FOOT at {:?}", data.oMf[fl].translation.as_slice());

    // Gravity compensation: τ = rnea(q, 0, 0); ABA gives back zero acceleration.
    let zero = vec![0.0; model.nv];
    let tau = rnea(&model, &mut data, &q, &v, &zero).to_vec();
    let ddq = aba(&model, &mut data, &q, &v, &tau);
    println!(
        "|aba(q, 0, rnea(q, 0, 0))| = {:.2e}",
        ddq.iter().fold(0.0f64, |m, x| m.max(x.abs()))
    );

    // Analytical derivatives (tangent space: perturbations of q are nv-dimensional).
    let mut dd = DerivativeData::new(&model);
    rnea_derivatives(&model, &mut data, &mut dd, &q, &v, &zero);
    println!("∂τ/∂q is {}×{}", dd.dtau_dq.nrows(), dd.dtau_dq.ncols());

    // Four point contacts, zero torque: the contact forces λ (in each foot
    // frame) and the constrained accelerations of the collapsing legs.
    let feet: Vec<Contact> = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
        .iter()
        .map(|n| Contact::new(model.frame_id(n).unwrap(), ContactKind::Point3D))
        .collect();
    let mut cd = ContactDynamicsData::new(&model, &feet);
    contact_dynamics(&model, &mut data, &mut cd, &q, &v, &zero, 0.0)?;
    contact_dynamics_derivatives(&model, &mut data, &mut cd, &v);
    let fz: f64 = (0..4).map(|k| cd.lambda[3 * k + 2]).sum();
    println!(
        "zero torque: Σ λz = {fz:.3} N (weight {:.3} N), base acceleration z {:.3} m/s²",
        model.mass() * 9.81,
        cd.out[2]
    );

    // Integrate on the configuration manifold (free-flyer: SE(3) exponential).
    let mut q1 = vec![0.0; model.nq];
    let mut dq = vec![0.0; model.nv];
    dq[5] = 0.1; // yaw rate × 1 s
    configuration::integrate(&model, &q, &dq, &mut q1);
    println!("after a 0.1 rad yaw: quaternion {:?}", &q1[3..7]);
    Ok(())
}

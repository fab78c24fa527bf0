//! The penalty-contact simulator: Solo12 held by a joint PD controller at
//! its standing posture, dropped 2 cm onto the floor with a 3 cm block under
//! the front-left foot. Prints the base height and the feet's normal forces.
//!
//! `cargo run --release --example simulate_stance`

use std::sync::Arc;

use crocus::multibody::{from_urdf_file, srdf, RootJoint};
use crocus::sim::{Block, SimParams, Simulator, Terrain};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots");
    let model = Arc::new(from_urdf_file(format!("{dir}/solo12.urdf"), RootJoint::FreeFlyer)?);
    let postures = srdf::read_postures(&model, format!("{dir}/solo12.srdf"))?;
    let standing = &postures
        .iter()
        .find(|(n, _)| n == "standing")
        .ok_or("no standing posture")?
        .1;

    // ANCHOR: setup
    // The floor z = 0 and a 10 × 10 × 3 cm block under the front-left foot.
    let feet = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"];
    let mut q = standing.clone();
    q[2] += 0.02;
    let mut sim = Simulator::new(model.clone(), &feet, Terrain::flat(), SimParams::default())?;
    sim.reset(&q, &vec![0.0; model.nv])?;
    let fl = sim.frame_position(model.frame_id("FL_FOOT").ok_or("no FL_FOOT")?);
    let terrain = Terrain {
        floor: 0.0,
        blocks: vec![Block::on_floor(fl.x, fl.y, 0.1, 0.1, 0.03, 0.0)],
    };
    // Defaults: k = 1e5 N/m, b = 3e2 N·s/m, μ = 0.7, dt = 1e-4 s.
    let mut sim = Simulator::new(model.clone(), &feet, terrain, SimParams::default())?;
    sim.reset(&q, &vec![0.0; model.nv])?;
    // ANCHOR_END: setup

    // ANCHOR: loop
    // τ = Kp (q* − q) − Kd v on the twelve joints (the base is unactuated).
    let (kp, kd) = (3.0, 0.1);
    let mut tau = vec![0.0; model.nv];
    for step in 1..=10_000 {
        for j in 0..12 {
            tau[6 + j] = kp * (standing[7 + j] - sim.q()[7 + j]) - kd * sim.v()[6 + j];
        }
        sim.step(&tau)?;
        if step % 1000 == 0 {
            let fz: Vec<String> = sim.contacts().iter().map(|c| format!("{:6.2}", c.force.z)).collect();
            println!(
                "t = {:.1} s  base z = {:.4} m  feet f_z [N] = {}",
                sim.time(),
                sim.q()[2],
                fz.join(" ")
            );
        }
    }
    // ANCHOR_END: loop
    let total: f64 = sim.contacts().iter().map(|c| c.force.z).sum();
    let weight = model.mass() * 9.81;
    println!("total normal force {total:.2} N against the weight {weight:.2} N");
    if !sim.q()[2].is_finite() || (total - weight).abs() > 0.05 * weight {
        return Err("the robot did not come to rest on its feet".into());
    }
    Ok(())
}

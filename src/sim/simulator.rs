//! Time stepping: contact forces, the articulated-body algorithm with them
//! as external forces, and a first-order Euler step.

use std::sync::Arc;

use nalgebra::Vector3;

use super::contact::{ContactParams, ContactPoint};
use super::terrain::{Terrain, TerrainError};
use crate::multibody::algorithms::{
    aba_solve, aba_velocity_pass, center_of_mass, forward_kinematics, forward_kinematics_v, update_frame_placements,
};
use crate::multibody::configuration::integrate;
use crate::multibody::{Data, Model};
use crate::spatial::Force;

/// The Euler scheme of a step of length `dt`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Integrator {
    /// `v⁺ = v + dt·v̇`, then `q⁺ = q ⊕ dt·v⁺` (symplectic Euler, the
    /// default): the energy of the undamped penalty springs stays bounded.
    #[default]
    SemiImplicit,
    /// `q⁺ = q ⊕ dt·v`, `v⁺ = v + dt·v̇`: each step of a contact spring of
    /// frequency `ω` multiplies its energy by `1 + (ω dt)²`.
    Explicit,
}

/// The simulator's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimParams {
    /// Step length (s); 1e-4 by default.
    pub dt: f64,
    pub contact: ContactParams,
    pub integrator: Integrator,
}

impl Default for SimParams {
    fn default() -> Self {
        Self {
            dt: 1e-4,
            contact: ContactParams::default(),
            integrator: Integrator::default(),
        }
    }
}

/// Why a simulation cannot be set up or go on.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("unknown contact frame `{0}`")]
    UnknownFrame(String),
    #[error("{what} has {got} entries, the model needs {expected}")]
    Dimension {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    #[error("{0} is not finite")]
    NonFiniteInput(&'static str),
    #[error("invalid simulator setting: {0}")]
    Setting(String),
    #[error(transparent)]
    Terrain(#[from] TerrainError),
    #[error("the state is no longer finite at t = {time:.4} s (step {step})")]
    Diverged { time: f64, step: usize },
    /// The controller could not give a law for a knot.
    #[error("knot {knot}: the controller: {message}")]
    Controller { knot: usize, message: String },
}

/// A robot on a terrain, with penalty contacts at some of its frames.
pub struct Simulator {
    model: Arc<Model>,
    data: Data,
    params: SimParams,
    terrain: Terrain,
    contacts: Vec<ContactPoint>,
    q: Vec<f64>,
    v: Vec<f64>,
    q_next: Vec<f64>,
    dq: Vec<f64>,
    fext: Vec<Force<f64>>,
    time: f64,
    steps: usize,
}

impl Simulator {
    /// A simulator with contact points at the named frames, the robot at its
    /// neutral configuration and at rest.
    pub fn new(model: Arc<Model>, frames: &[&str], terrain: Terrain, params: SimParams) -> Result<Self, SimError> {
        terrain.validate()?;
        let c = &params.contact;
        if !(params.dt.is_finite() && params.dt > 0.0) {
            return Err(SimError::Setting(format!("dt must be positive (got {})", params.dt)));
        }
        for (name, value) in [
            ("stiffness", c.stiffness),
            ("damping", c.damping),
            ("friction", c.friction),
        ] {
            if !(value.is_finite() && value >= 0.0) || (name == "stiffness" && value == 0.0) {
                return Err(SimError::Setting(format!(
                    "contact {name} must be {} (got {value})",
                    if name == "stiffness" {
                        "positive"
                    } else {
                        "non-negative"
                    }
                )));
            }
        }
        let contacts = frames
            .iter()
            .map(|name| {
                model
                    .frame_id(name)
                    .map(ContactPoint::new)
                    .ok_or_else(|| SimError::UnknownFrame(name.to_string()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let (nq, nv) = (model.nq, model.nv);
        Ok(Self {
            data: Data::new(&model),
            q: model.neutral(),
            v: vec![0.0; nv],
            q_next: vec![0.0; nq],
            dq: vec![0.0; nv],
            fext: vec![Force::zero(); model.njoints()],
            model,
            params,
            terrain,
            contacts,
            time: 0.0,
            steps: 0,
        })
    }

    /// Replaces the terrain (an obstacle appearing during a run). Contacts
    /// keep their anchors; a point that is now inside a solid makes contact
    /// at the next step.
    pub fn set_terrain(&mut self, terrain: Terrain) -> Result<(), SimError> {
        terrain.validate()?;
        self.terrain = terrain;
        Ok(())
    }

    /// The terrain.
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// Restarts at `(q, v)`, time 0, every contact released.
    pub fn reset(&mut self, q: &[f64], v: &[f64]) -> Result<(), SimError> {
        check("q", q, self.model.nq)?;
        check("v", v, self.model.nv)?;
        self.q.copy_from_slice(q);
        self.v.copy_from_slice(v);
        self.contacts.iter_mut().for_each(|c| *c = ContactPoint::new(c.frame));
        self.time = 0.0;
        self.steps = 0;
        Ok(())
    }

    /// One step of `dt` under the joint torques `tau` (`nv` entries; those
    /// of an unactuated base are zeros).
    pub fn step(&mut self, tau: &[f64]) -> Result<(), SimError> {
        check("tau", tau, self.model.nv)?;
        let (model, data) = (&*self.model, &mut self.data);
        // One kinematics pass: the placements and the ABA's velocity pass
        // serve the contact points and the rest of the ABA.
        forward_kinematics(model, data, &self.q);
        aba_velocity_pass(model, data, &self.v);
        self.fext.iter_mut().for_each(|f| *f = Force::zero());
        for c in &mut self.contacts {
            // The point r (in its joint's frame) and its velocity, in world
            // axes: p = oMi r, ṗ = R (v + ω × r).
            let frame = &model.frames[c.frame];
            let j = frame.parent_joint;
            let (m, vj, r) = (&data.oMi[j], &data.v[j], frame.placement.translation);
            let p = m.act_point(&r);
            let pd = m.rotation * (vj.linear + vj.angular.cross(&r));
            c.update(&self.params.contact, &self.terrain, &p, &pd);
            if c.force == Vector3::zeros() {
                continue;
            }
            // The point force in the frame of the joint that carries it.
            let f = m.rotation.transpose() * c.force;
            self.fext[j] += Force::new(f, r.cross(&f));
        }
        let dt = self.params.dt;
        let a = aba_solve(model, data, tau, Some(&self.fext));
        match self.params.integrator {
            Integrator::SemiImplicit => {
                for ((v, a), d) in self.v.iter_mut().zip(a).zip(&mut self.dq) {
                    *v += dt * a;
                    *d = dt * *v;
                }
                integrate(model, &self.q, &self.dq, &mut self.q_next);
            }
            Integrator::Explicit => {
                for (d, v) in self.dq.iter_mut().zip(&self.v) {
                    *d = dt * v;
                }
                integrate(model, &self.q, &self.dq, &mut self.q_next);
                for (v, a) in self.v.iter_mut().zip(a) {
                    *v += dt * a;
                }
            }
        }
        std::mem::swap(&mut self.q, &mut self.q_next);
        self.steps += 1;
        self.time = self.steps as f64 * dt;
        if !(self.q.iter().all(|x| x.is_finite()) && self.v.iter().all(|x| x.is_finite())) {
            return Err(SimError::Diverged {
                time: self.time,
                step: self.steps,
            });
        }
        Ok(())
    }

    /// The total energy: kinetic `½vᵀM(q)v`, gravitational `−m g·c` and the
    /// contact springs' `½k‖a − p‖²` (at the current state and anchors).
    pub fn energy(&mut self) -> f64 {
        let (model, data) = (&*self.model, &mut self.data);
        forward_kinematics_v(model, data, &self.q, &self.v);
        update_frame_placements(model, data);
        let kinetic: f64 = (1..model.njoints())
            .map(|i| 0.5 * data.v[i].dot(&model.inertias[i].mul_motion(&data.v[i])))
            .sum();
        let springs: f64 = self
            .contacts
            .iter()
            .map(|c| c.spring_energy(&self.params.contact, &data.oMf[c.frame].translation))
            .sum();
        let com = center_of_mass(model, data, &self.q);
        kinetic - model.mass() * model.gravity.linear.dot(&com) + springs
    }

    pub fn q(&self) -> &[f64] {
        &self.q
    }

    pub fn v(&self) -> &[f64] {
        &self.v
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn params(&self) -> &SimParams {
        &self.params
    }

    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The contact points, with the forces of the last step.
    pub fn contacts(&self) -> &[ContactPoint] {
        &self.contacts
    }

    /// The world position of a frame at the current state.
    pub fn frame_position(&mut self, frame: usize) -> Vector3<f64> {
        forward_kinematics_v(&self.model, &mut self.data, &self.q, &self.v);
        update_frame_placements(&self.model, &mut self.data);
        self.data.oMf[frame].translation
    }
}

fn check(what: &'static str, x: &[f64], expected: usize) -> Result<(), SimError> {
    if x.len() != expected {
        return Err(SimError::Dimension {
            what,
            got: x.len(),
            expected,
        });
    }
    if !x.iter().all(|v| v.is_finite()) {
        return Err(SimError::NonFiniteInput(what));
    }
    Ok(())
}

//! A solution played on the ground it was planned for, as `crocus simulate`
//! and the Python package's `crocus.simulate` play it.

use std::sync::Arc;

use super::playback::{play, Playback, PlaybackOptions, Policy};
use super::simulator::{SimError, SimParams, Simulator};
use super::terrain::{Block, Terrain};
use crate::linalg::Mat;
use crate::multibody::Model;

/// What to play: a solution's policy, its contact frames and the blocks to
/// put on the floor.
#[derive(Clone, Copy, Debug)]
pub struct SolutionPlay<'a> {
    /// Nominal states, controls and feedback gains (`T + 1`, `T`, `T`).
    pub xs: &'a [Vec<f64>],
    pub us: &'a [Vec<f64>],
    pub gains: &'a [Mat<f64>],
    /// The knots' durations (s).
    pub durations: &'a [f64],
    /// Every frame in contact in some phase: the simulator's contact points.
    pub feet: &'a [String],
    /// The frames in stance at the first knot: the floor is put under the
    /// lowest of them, so that the plan starts on the ground.
    pub stance: &'a [String],
    /// Boxes `(x, y, sx, sy, h)` (m) standing on that floor
    /// ([`block_is_valid`]).
    pub blocks: &'a [[f64; 5]],
    /// A symmetric torque limit on every actuated joint.
    pub torque_limit: Option<f64>,
}

/// Whether `(x, y, sx, sy, h)` describes a block: finite, its sizes and height positive.
pub fn block_is_valid(b: &[f64; 5]) -> bool {
    b.iter().all(|x| x.is_finite()) && b[2] > 0.0 && b[3] > 0.0 && b[4] > 0.0
}

/// The control period of the playback (s): 1 kHz.
pub const CONTROL_DT: f64 = 1e-3;

/// Plays `s` on `model` in the penalty-contact simulator (default
/// parameters, control at [`CONTROL_DT`], every simulator step logged);
/// returns the log and the floor's height.
pub fn play_solution(model: Arc<Model>, s: &SolutionPlay<'_>) -> Result<(Playback, f64), SimError> {
    let names: Vec<&str> = s.feet.iter().map(String::as_str).collect();
    let mut probe = Simulator::new(model.clone(), &names, Terrain::flat(), SimParams::default())?;
    let x0 = &s.xs[0];
    probe.reset(&x0[..model.nq], &x0[model.nq..])?;
    let floor = s
        .stance
        .iter()
        .filter_map(|n| model.frame_id(n))
        .map(|f| probe.frame_position(f).z)
        .fold(f64::INFINITY, f64::min);
    let floor = if floor.is_finite() { floor } else { 0.0 };
    let blocks = s
        .blocks
        .iter()
        .map(|b| Block::on_floor(b[0], b[1], b[2], b[3], b[4], floor))
        .collect();
    let options = PlaybackOptions {
        control_dt: CONTROL_DT,
        torque_limit: s
            .torque_limit
            .map(|l| vec![l; s.us.iter().map(Vec::len).max().unwrap_or(0)]),
        log_every: 1,
    };
    let mut sim = Simulator::new(model, &names, Terrain { floor, blocks }, SimParams::default())?;
    let policy = Policy {
        xs: s.xs,
        us: s.us,
        gains: s.gains,
        durations: s.durations,
    };
    Ok((play(&mut sim, &policy, &options)?, floor))
}

//! Playing solved policies back in the simulator: FDDP policies of Solo12
//! standing and stepping (the problem of the paper's first experiment) track
//! their plans at 1 kHz on flat ground, and the step meets a 3 cm block under
//! its landing spot before the planned touchdown.

use crocus::report::Solution;
use crocus::sim::{play, Block, Playback, PlaybackOptions, Policy, SimParams, Simulator, Terrain};
use crocus::solver::{Fddp, Solver};

const FEET: [&str; 4] = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"];

fn single_step() -> (Solution, Vec<f64>, std::sync::Arc<crocus::multibody::Model>) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/single_step.yaml");
    let p = crocus::dsl::load(path).unwrap_or_else(|e| panic!("{e}"));
    let model = p.model.clone().expect("a multibody problem");
    let (xs, us) = p.guess.clone().expect("a guess");
    let durations = p.knot_durations().expect("contact and impulse phases");
    let mut fddp = Fddp::new(p.problem);
    let report = fddp.solve_from(&xs, &us, false).unwrap();
    assert!(report.converged());
    (Solution::from_solver("single_step", &fddp, &report), durations, model)
}

/// Plays `policy` from `x0` on a flat floor at the height of the FL foot in `x0`.
fn play_on_the_feet_floor(
    model: &std::sync::Arc<crocus::multibody::Model>,
    x0: &[f64],
    policy: &Policy<'_>,
) -> Playback {
    let mut sim = Simulator::new(model.clone(), &FEET, Terrain::flat(), SimParams::default()).unwrap();
    sim.reset(&x0[..model.nq], &x0[model.nq..]).unwrap();
    let floor = sim.frame_position(model.frame_id("FL_FOOT").unwrap()).z;
    let terrain = Terrain { floor, blocks: vec![] };
    let mut sim = Simulator::new(model.clone(), &FEET, terrain, SimParams::default()).unwrap();
    play(&mut sim, policy, &PlaybackOptions::default()).unwrap()
}

fn first_contact_after(log: &Playback, foot: usize, after: f64) -> Option<f64> {
    (0..log.len())
        .find(|&i| log.t[i] > after && log.forces(i)[foot][2] > 0.0)
        .map(|i| log.t[i])
}

/// Solo12 standing still for 0.4 s on its four feet (FDDP), played back at
/// 1 kHz on a floor at the plan's foot height: it stays on the plan, every
/// foot loaded.
#[test]
fn a_standing_policy_tracks_its_plan_at_1_khz() {
    let robots = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots");
    let yaml = format!(
        "name: stand\nrobot: {{urdf: {robots}/solo12.urdf, srdf: {robots}/solo12.srdf, base: free_flyer}}\n\
         x0: standing\ndt: 0.01\ncontact: {{type: point, force_frame: local_world_aligned, gains: [0, 50]}}\n\
         costs:\n  friction: {{residual: friction_cone, for_each: contact, mu: 0.7, facets: 4, weight: 10}}\n\
         \x20 stateReg: {{residual: state, weight: 10}}\n  ctrlReg: {{residual: control, weight: 0.1}}\n\
         phases:\n  - {{knots: 40, contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT], costs: [friction, stateReg, ctrlReg]}}\n\
         terminal: {{contacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT], costs: [stateReg]}}\n"
    );
    let dir = std::env::temp_dir().join(format!("crocus-stand-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("stand.yaml");
    std::fs::write(&path, yaml).unwrap();
    let p = crocus::dsl::load(&path).unwrap_or_else(|e| panic!("{e}"));
    std::fs::remove_dir_all(&dir).ok();
    let model = p.model.clone().unwrap();
    let durations = p.knot_durations().unwrap();
    assert!(durations.iter().all(|d| *d == 0.01));
    let (xs, us) = p.guess.clone().unwrap();
    let mut fddp = Fddp::new(p.problem);
    let report = fddp.solve_from(&xs, &us, false).unwrap();
    assert!(report.converged());
    let sol = Solution::from_solver("stand", &fddp, &report);
    let policy = sol.policy(&durations);
    let log = play_on_the_feet_floor(&model, &sol.xs[0], &policy);
    assert_eq!(log.diverged_at, None);
    assert_eq!((log.knots_played(), log.len()), (40, 4000));
    let nv = model.nv;
    let mut worst = [0.0f64; 3];
    for k in 0..40 {
        let e = log.error(k);
        let base = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
        let joints = e[6..nv].iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let vel = e[nv..].iter().fold(0.0f64, |a, x| a.max(x.abs()));
        worst = [worst[0].max(base), worst[1].max(joints), worst[2].max(vel)];
    }
    eprintln!(
        "stand: worst base {:.2e} m, joints {:.2e} rad, velocities {:.2e}",
        worst[0], worst[1], worst[2]
    );
    assert!(
        worst[0] < 1e-3 && worst[1] < 1e-2 && worst[2] < 0.1,
        "off the plan: {worst:?}"
    );
    // Every foot carries load after the first millisecond, and the weight
    // is carried on average.
    let weight = model.mass() * 9.81;
    let mut mean = 0.0;
    for i in 10..log.len() {
        let f = log.forces(i);
        assert!(
            f.iter().all(|f| f[2] > 0.0),
            "a foot unloaded at t = {}: {f:?}",
            log.t[i]
        );
        mean += f.iter().map(|f| f[2]).sum::<f64>();
    }
    mean /= (log.len() - 10) as f64;
    assert!(
        (mean - weight).abs() < 0.02 * weight,
        "mean normal force {mean} N, weight {weight} N"
    );
}

/// The single step (`problems/solo12/single_step.yaml`) at 1 kHz: on flat
/// ground it tracks its plan and lands near the planned 0.56 s; a playback is
/// reproducible to the bit; with a 3 cm block under the landing spot the
/// front-left foot meets it well before.
#[test]
fn the_single_step_tracks_and_meets_the_block_early() {
    let (sol, durations, model) = single_step();
    let policy = sol.policy(&durations);
    let options = PlaybackOptions::default();
    let mut sim = Simulator::new(model.clone(), &FEET, Terrain::flat(), SimParams::default()).unwrap();
    sim.reset(&sol.xs[0][..model.nq], &sol.xs[0][model.nq..]).unwrap();
    let fl = sim.frame_position(model.frame_id("FL_FOOT").unwrap());
    let flat_ground = Terrain {
        floor: fl.z,
        blocks: vec![],
    };
    let mut sim = Simulator::new(model.clone(), &FEET, flat_ground, SimParams::default()).unwrap();
    let flat = play(&mut sim, &policy, &options).unwrap();
    assert_eq!(flat.diverged_at, None);
    assert_eq!(flat.len(), policy.horizon() * 100);
    assert!((0..flat.len()).all(|i| flat.forces(i).iter().all(|f| f[2] >= 0.0)));
    let base = (0..flat.knots_played())
        .map(|k| flat.error(k)[..3].iter().map(|e| e * e).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    assert!(base < 2e-3, "the base is {base} m off its plan");
    let mid = (0..flat.len()).find(|&i| flat.t[i] >= 0.3).unwrap();
    assert_eq!(
        flat.forces(mid)[0],
        [0.0; 3],
        "the front-left foot is in the air mid-swing"
    );
    let landing = first_contact_after(&flat, 0, 0.15).expect("the foot lands");
    assert!((0.53..0.6).contains(&landing), "landed at {landing} s");

    let again = play(&mut sim, &policy, &options).unwrap();
    assert_eq!(again.t, flat.t);
    assert!((0..flat.len()).all(|i| again.q(i) == flat.q(i) && again.forces(i) == flat.forces(i)));

    let terrain = Terrain {
        floor: fl.z,
        blocks: vec![Block::on_floor(fl.x + 0.08, fl.y, 0.1, 0.1, 0.03, fl.z)],
    };
    let mut sim = Simulator::new(model.clone(), &FEET, terrain, SimParams::default()).unwrap();
    let block = play(&mut sim, &policy, &options).unwrap();
    let early = first_contact_after(&block, 0, 0.15).expect("the foot meets the block");
    eprintln!("flat landing {landing} s, block contact {early} s, base error {base:.2e} m");
    assert!(
        early < landing - 0.05,
        "met the block at {early} s, flat ground at {landing} s"
    );
}

#[test]
fn bad_policies_and_rates_are_errors() {
    let (sol, durations, model) = single_step();
    let mut sim = Simulator::new(model.clone(), &FEET, Terrain::flat(), SimParams::default()).unwrap();
    let policy = sol.policy(&durations);
    let odd = PlaybackOptions {
        control_dt: 1.5e-4,
        ..PlaybackOptions::default()
    };
    assert!(play(&mut sim, &policy, &odd)
        .unwrap_err()
        .to_string()
        .contains("whole number"));
    let limits = PlaybackOptions {
        torque_limit: Some(vec![1.0; 3]),
        ..PlaybackOptions::default()
    };
    assert!(play(&mut sim, &policy, &limits).is_err());
    let short = Policy {
        xs: &sol.xs[..10],
        ..policy
    };
    assert!(play(&mut sim, &short, &PlaybackOptions::default()).is_err());
    let mut bad = sol.us.clone();
    bad[3][2] = f64::NAN;
    let nan = Policy { us: &bad, ..policy };
    assert!(play(&mut sim, &nan, &PlaybackOptions::default())
        .unwrap_err()
        .to_string()
        .contains("not finite"));
    // With tight torque limits the policy still plays (clamped controls).
    let clamped = PlaybackOptions {
        torque_limit: Some(vec![0.5; 12]),
        log_every: 10,
        ..PlaybackOptions::default()
    };
    let log = play(&mut sim, &policy, &clamped).unwrap();
    assert!((0..log.len()).all(|i| log.u(i).iter().all(|u| u.abs() <= 0.5)));
    assert_eq!(log.len(), policy.horizon() * 10);
}

/// A small Monte Carlo study of the single step (a block of random height
/// under the landing spot per sample) gives the same results, to the bit,
/// with one thread, two threads and two shards merged.
#[test]
fn a_monte_carlo_study_is_the_same_whatever_the_threads() {
    use crocus::sim::monte_carlo::{merge, run_samples, uniform, Shard};
    let (sol, durations, model) = single_step();
    let policy = sol.policy(&durations);
    let mut sim = Simulator::new(model.clone(), &FEET, Terrain::flat(), SimParams::default()).unwrap();
    sim.reset(&sol.xs[0][..model.nq], &sol.xs[0][model.nq..]).unwrap();
    let fl = sim.frame_position(model.frame_id("FL_FOOT").unwrap());
    let options = PlaybackOptions {
        log_every: 10,
        ..PlaybackOptions::default()
    };
    let run = |_: usize, rng: &mut rand_chacha::ChaCha8Rng| {
        let h = 0.005 + 0.04 * uniform(rng);
        let terrain = Terrain {
            floor: fl.z,
            blocks: vec![Block::on_floor(fl.x + 0.08, fl.y, 0.1, 0.1, h, fl.z)],
        };
        let mut sim = Simulator::new(model.clone(), &FEET, terrain, SimParams::default()).unwrap();
        let log = play(&mut sim, &policy, &options).unwrap();
        let touch = first_contact_after(&log, 0, 0.15);
        let last = log.len() - 1;
        (h, touch, log.diverged_at, log.q(last).to_vec())
    };
    let with = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run_samples(6, 42, Shard::ALL, run, &|_| {}))
    };
    let one: Vec<_> = with(1).into_iter().map(|x| x.1).collect();
    let two: Vec<_> = with(2).into_iter().map(|x| x.1).collect();
    assert_eq!(one, two);
    let shards = (0..2)
        .map(|index| run_samples(6, 42, Shard { index, count: 2 }, run, &|_| {}))
        .collect();
    assert_eq!(merge(shards, 6).unwrap(), one);
    // Higher blocks are met earlier.
    let mut by_height: Vec<_> = one.iter().map(|(h, t, _, _)| (*h, t.expect("a contact"))).collect();
    by_height.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert!(by_height.windows(2).all(|w| w[1].1 <= w[0].1), "{by_height:?}");
}

/// The paper's tracking setting (`problems/solo12/trot_tracking.yaml`: the
/// kino-dynamic reference of `problems/plans/solo12_trot.yaml`, tracked with
/// weight 1e5): DDP's policy plays the whole 3 s trot on flat ground at
/// 1 kHz, its worst base linear-velocity error after a knot below 0.1 m/s
/// (the paper's failure threshold is 0.3 m/s).
#[test]
fn the_tracking_trot_plays_on_flat_ground_under_ddp() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/trot_tracking.yaml");
    let p = crocus::dsl::load(path).unwrap_or_else(|e| panic!("{e}"));
    let model = p.model.clone().unwrap();
    let durations = p.knot_durations().unwrap();
    let (xs, us) = p.guess.clone().unwrap();
    let mut ddp = crocus::solver::Ddp::new(p.problem);
    let report = ddp.solve_from(&xs, &us, false).unwrap();
    assert!(report.converged());
    let sol = Solution::from_solver("trot_tracking", &ddp, &report);
    let policy = sol.policy(&durations);
    let log = play_on_the_feet_floor(&model, &sol.xs[0], &policy);
    assert_eq!(log.diverged_at, None);
    assert_eq!(log.knots_played(), 300);
    let nv = model.nv;
    let worst = (0..300)
        .map(|k| log.error(k)[nv..nv + 3].iter().map(|e| e * e).sum::<f64>().sqrt())
        .fold(0.0f64, f64::max);
    eprintln!("tracking trot under DDP: worst base linear-velocity error {worst:.4} m/s");
    assert!(worst < 0.1, "worst base linear-velocity error {worst} m/s");
}

/// A controller of one's own (`sim::Controller`): the fixed policy played
/// through `play_controlled` is `play` to the bit, and a law of the wrong
/// size is an error at its knot, not a panic.
#[test]
fn a_custom_controller_plays_and_bad_laws_are_errors() {
    use crocus::sim::{play_controlled, Controller, KnotLaw, SimError};

    /// The policy's law, its nominal state cut short from knot `bad` on.
    struct Wrapped<'a> {
        policy: Policy<'a>,
        bad: usize,
    }
    impl Controller for Wrapped<'_> {
        fn knots(&self) -> usize {
            self.policy.horizon()
        }
        fn duration(&self, k: usize) -> f64 {
            self.policy.durations[k]
        }
        fn nu(&self) -> usize {
            Controller::nu(&self.policy)
        }
        fn start(&self) -> &[f64] {
            &self.policy.xs[0]
        }
        fn law(&mut self, k: usize, _x: &[f64]) -> Result<KnotLaw<'_>, SimError> {
            let p = &self.policy;
            let from = if k >= self.bad { &p.xs[k][..3] } else { &p.xs[k][..] };
            Ok(KnotLaw {
                from,
                to: &p.xs[k + 1],
                u: &p.us[k],
                gain: &p.gains[k],
            })
        }
        fn target(&self, k: usize) -> &[f64] {
            &self.policy.xs[k + 1]
        }
    }
    let (sol, durations, model) = single_step();
    let policy = sol.policy(&durations);
    let options = PlaybackOptions {
        log_every: 10,
        ..PlaybackOptions::default()
    };
    let new_sim = || Simulator::new(model.clone(), &FEET, Terrain::flat(), SimParams::default()).unwrap();
    let reference = play(&mut new_sim(), &policy, &options).unwrap();
    let mut same = Wrapped {
        policy,
        bad: usize::MAX,
    };
    let log = play_controlled(&mut new_sim(), &mut same, &options, &mut ()).unwrap();
    assert_eq!(log.knots_played(), reference.knots_played());
    for k in 0..log.knots_played() {
        assert_eq!(log.error(k), reference.error(k), "knot {k}");
    }
    let mut broken = Wrapped { policy, bad: 5 };
    let e = play_controlled(&mut new_sim(), &mut broken, &options, &mut ()).unwrap_err();
    assert!(
        e.to_string()
            .contains("knot 5: the nominal states need 37 entries (got 3 and 37)"),
        "{e}"
    );
}

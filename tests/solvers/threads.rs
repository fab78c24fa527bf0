//! `calc`/`calc_diff` and whole solves give bit-identical results on 1 and 2 threads.

use crocus::bundled;
use crocus::problem::ShootingProblem;
use crocus::solver::{Fddp, Solver};

fn snapshot(p: &ShootingProblem) -> Vec<u64> {
    let mut bits = Vec::new();
    let mut push_node = |d: &crocus::action::ActionData| {
        bits.push(d.cost.to_bits());
        bits.extend(d.xnext.iter().map(|v| v.to_bits()));
        for m in [&d.Fx, &d.Fu, &d.Lxx, &d.Lxu, &d.Luu] {
            for j in 0..m.ncols() {
                for i in 0..m.nrows() {
                    bits.push(m[(i, j)].to_bits());
                }
            }
        }
        bits.extend(d.Lx.iter().chain(&d.Lu).map(|v| v.to_bits()));
    };
    for t in 0..p.horizon() {
        push_node(p.node(t).data());
    }
    push_node(p.terminal().data());
    bits
}

fn with_threads<R: Send>(n: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn calc_and_calc_diff_are_bit_identical_across_thread_counts() {
    let run = |n: usize| {
        with_threads(n, || {
            let mut p = bundled::cartpole();
            let (xs, us, _) = bundled::cartpole_guess(&p);
            let c = p.calc(&xs, &us);
            let cd = p.calc_diff(&xs, &us);
            let mut s = snapshot(&p);
            s.push(c.to_bits());
            s.push(cd.to_bits());
            s
        })
    };
    let one = run(1);
    assert_eq!(one, run(2));
    // And the serial path gives the same bits.
    let mut p = bundled::cartpole();
    p.set_parallel(false);
    let (xs, us, _) = bundled::cartpole_guess(&p);
    p.calc(&xs, &us);
    p.calc_diff(&xs, &us);
    assert_eq!(&one[..one.len() - 2], &snapshot(&p)[..]);
}

#[test]
fn solves_are_bit_identical_across_thread_counts() {
    let run = |n: usize| {
        with_threads(n, || {
            let p = bundled::cartpole();
            let (xs, us, f) = bundled::cartpole_guess(&p);
            let mut s = Fddp::new(p);
            let r = s.solve_from(&xs, &us, f).unwrap();
            let mut bits: Vec<u64> = s.xs().iter().flatten().map(|v| v.to_bits()).collect();
            bits.push(r.cost.to_bits());
            bits.push(r.iter as u64);
            bits
        })
    };
    assert_eq!(run(1), run(2));
}

/// A clone shares the models and owns its data: it evaluates and solves to
/// the same bits as the original, and leaves the original's data alone.
#[test]
fn a_cloned_problem_is_independent_and_identical() {
    let (mut p, (xs, us, _)) = {
        let b = bundled::find("solo12-jump").unwrap();
        let p = (b.build)();
        let g = (b.guess.unwrap())(&p);
        (p, g)
    };
    p.calc(&xs, &us);
    p.calc_diff(&xs, &us);
    let before = snapshot(&p);
    let mut c = p.clone();
    assert_eq!(
        (c.horizon(), c.nx(), c.ndx(), c.nu_max()),
        (p.horizon(), p.nx(), p.ndx(), p.nu_max())
    );
    assert_eq!(c.x0(), p.x0());
    assert_eq!(c.parallel(), p.parallel());
    // The clone's data is new: evaluating it elsewhere does not touch the original's.
    let us2: Vec<Vec<f64>> = us.iter().map(|u| u.iter().map(|v| v + 0.1).collect()).collect();
    c.calc(&xs, &us2);
    c.calc_diff(&xs, &us2);
    assert_eq!(snapshot(&p), before);
    c.calc(&xs, &us);
    c.calc_diff(&xs, &us);
    assert_eq!(snapshot(&c), before);
    // Solves from the same guess agree to the bit.
    let mut a = Fddp::new(p);
    let mut b = Fddp::new(c);
    let (ra, rb) = (
        a.solve_from(&xs, &us, false).unwrap(),
        b.solve_from(&xs, &us, false).unwrap(),
    );
    assert_eq!(ra.cost.to_bits(), rb.cost.to_bits());
    assert_eq!(ra.history.len(), rb.history.len());
    assert_eq!(a.xs(), b.xs());
}

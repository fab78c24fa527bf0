//! crocus's rigid-body algorithms on any URDF, timed the way
//! `tools/pinocchio_timings.cpp` times Pinocchio's (same state, same
//! batches), for `tools/perf_multibody.py`, which runs both interleaved.
//!
//! `cargo bench --bench multibody_robots -- URDF [--free-flyer] [--batches B] [--calls N]`
//! prints one JSON object: microseconds per call, the median over B batches
//! of N calls, for each algorithm. Without a URDF it times Solo12.

use std::time::Instant;

use crocus::multibody::algorithms::{aba, crba, forward_kinematics, rnea, update_frame_placements};
use crocus::multibody::configuration;
use crocus::multibody::derivatives::{aba_derivatives, rnea_derivatives, DerivativeData};
use crocus::multibody::jacobians::compute_joint_jacobians;
use crocus::multibody::{from_urdf_file, Data, RootJoint};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    let urdf = args
        .iter()
        .find(|a| a.ends_with(".urdf"))
        .cloned()
        .unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/problems/robots/solo12.urdf").into());
    let ff = args.iter().any(|a| a == "--free-flyer") || !args.iter().any(|a| a.ends_with(".urdf"));
    let opt = |k: &str, d: usize| {
        args.iter()
            .position(|a| a == k)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    let (batches, calls) = (opt("--batches", 30), opt("--calls", 200));
    let root = if ff { RootJoint::FreeFlyer } else { RootJoint::Fixed };
    let m = from_urdf_file(&urdf, root).unwrap_or_else(|e| panic!("{e}"));
    let mut d = Data::new(&m);
    let mut dd = DerivativeData::new(&m);
    let dq: Vec<f64> = (0..m.nv).map(|i| 0.5 * (0.37 * i as f64).sin()).collect();
    let v: Vec<f64> = (0..m.nv).map(|i| (0.71 * i as f64).cos()).collect();
    let a: Vec<f64> = (0..m.nv).map(|i| (1.3 * i as f64).sin()).collect();
    let mut q = vec![0.0; m.nq];
    configuration::integrate(&m, &m.neutral(), &dq, &mut q);
    let time = |f: &mut dyn FnMut()| {
        for _ in 0..calls {
            f();
        }
        let mut t: Vec<f64> = (0..batches)
            .map(|_| {
                let t0 = Instant::now();
                for _ in 0..calls {
                    f();
                }
                t0.elapsed().as_secs_f64() * 1e6 / calls as f64
            })
            .collect();
        t.sort_by(|x, y| x.total_cmp(y));
        t[t.len() / 2]
    };
    let mut out = vec![("nv".to_string(), m.nv as f64)];
    out.push((
        "rnea".into(),
        time(&mut || {
            std::hint::black_box(rnea(&m, &mut d, &q, &v, &a)[0]);
        }),
    ));
    out.push((
        "crba".into(),
        time(&mut || {
            std::hint::black_box(crba(&m, &mut d, &q)[(0, 0)]);
        }),
    ));
    out.push((
        "aba".into(),
        time(&mut || {
            std::hint::black_box(aba(&m, &mut d, &q, &v, &a)[0]);
        }),
    ));
    out.push((
        "rnea_derivatives".into(),
        time(&mut || rnea_derivatives(&m, &mut d, &mut dd, &q, &v, &a)),
    ));
    out.push((
        "aba_derivatives".into(),
        time(&mut || {
            let _ = std::hint::black_box(aba_derivatives(&m, &mut d, &mut dd, &q, &v, &a));
        }),
    ));
    out.push((
        "fk_and_frames".into(),
        time(&mut || {
            forward_kinematics(&m, &mut d, &q);
            update_frame_placements(&m, &mut d);
        }),
    ));
    out.push((
        "joint_jacobians".into(),
        time(&mut || compute_joint_jacobians(&m, &mut d, &q)),
    ));
    let body: Vec<String> = out.iter().map(|(k, v)| format!("\"{k}\": {v:.4}")).collect();
    println!("{{{}}}", body.join(", "));
}

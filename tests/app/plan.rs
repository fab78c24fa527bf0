//! `crocus plan`: the bundled Solo12 trot plan, checked from the written
//! `reference.json` alone (cones, unilaterality, centroidal dynamics, the
//! whole-body motion's momentum and feet); bad plan files are located errors.

use crate::common;

use common::{crocus_cli, fresh_dir, json_num, json_nums};
use crocus::multibody::algorithms::update_frame_placements;
use crocus::multibody::centroidal::{centroidal_momentum_matrix, CentroidalData};
use crocus::multibody::{from_urdf_file, Data, RootJoint};
use serde_json::Value;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// The bundled plan's friction coefficient.
const MU: f64 = 0.7;

fn rows(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(json_nums).collect()
}

fn cross(a: &[f64], b: &[f64]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[test]
fn the_bundled_trot_plan_meets_its_constraints_in_the_written_file() {
    let out = fresh_dir("plan", "trot");
    let plan = format!("{ROOT}/problems/plans/solo12_trot.yaml");
    let (code, stdout, stderr) = crocus_cli(&["plan", &plan, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(stdout.contains("planned in"), "{stdout}");
    for f in ["reference.json", "motion.json", "plan.svg", "plan.png"] {
        assert!(out.join(f).is_file(), "{f} not written");
    }
    let r: Value = serde_json::from_str(&std::fs::read_to_string(out.join("reference.json")).unwrap()).unwrap();
    assert_eq!(r["format"], "crocus-reference");
    let n = r["knots"].as_u64().unwrap() as usize;
    let dt = json_num(&r["dt"]);
    assert_eq!((n, dt), (300, 0.01));
    let feet: Vec<String> = r["feet"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    let (q, v) = (rows(&r["q"]), rows(&r["v"]));
    assert_eq!((q.len(), q[0].len(), v.len(), v[0].len()), (n + 1, 19, n + 1, 18));
    let contact: Vec<Vec<bool>> = r["contact"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_array().unwrap().iter().map(|b| b.as_bool().unwrap()).collect())
        .collect();
    let forces: Vec<Vec<Vec<f64>>> = r["forces"].as_array().unwrap().iter().map(rows).collect();
    assert_eq!((forces.len(), forces[0].len()), (n, 4));
    // The original schedule: FR and HL in the air over [26, 50).
    assert!(!contact[30][1] && !contact[30][2] && contact[30][0] && contact[30][3]);
    // Friction cones and unilaterality to 1e-9; no force off contact.
    for t in 0..n {
        for (f, fv) in forces[t].iter().enumerate() {
            if !contact[t][f] {
                assert_eq!(fv, &[0.0, 0.0, 0.0], "knot {t} {}", feet[f]);
                continue;
            }
            assert!(fv[2] >= -1e-9, "knot {t} {}: f_z {}", feet[f], fv[2]);
            let ft = (fv[0] * fv[0] + fv[1] * fv[1]).sqrt();
            assert!(ft <= MU * fv[2] + 1e-9, "knot {t} {}: outside the cone", feet[f]);
        }
    }
    // The centroidal dynamics, recomputed from the file (mass from the URDF).
    let robot = from_urdf_file(format!("{ROOT}/problems/robots/solo12.urdf"), RootJoint::FreeFlyer).unwrap();
    let m: f64 = robot.inertias[1..].iter().map(|y| y.mass).sum();
    let c = &r["centroidal"];
    let (com, l, k) = (rows(&c["com"]), rows(&c["lmom"]), rows(&c["amom"]));
    let mut foothold = vec![vec![[0.0; 3]; 4]; n];
    for s in r["stances"].as_array().unwrap() {
        let f = feet.iter().position(|x| x == s["foot"].as_str().unwrap()).unwrap();
        let p = json_nums(&s["position"]);
        for t in s["start"].as_u64().unwrap() as usize..s["end"].as_u64().unwrap() as usize {
            foothold[t][f] = [p[0], p[1], p[2]];
        }
    }
    let mut residual = 0.0f64;
    for t in 0..n {
        let mut fsum = [0.0; 3];
        let mut tau = [0.0; 3];
        for f in 0..4 {
            let arm = [0, 1, 2].map(|a| foothold[t][f][a] - com[t][a]);
            let tf = cross(&arm, &forces[t][f]);
            for a in 0..3 {
                fsum[a] += forces[t][f][a];
                tau[a] += tf[a];
            }
        }
        let g = [0.0, 0.0, -9.81];
        for a in 0..3 {
            residual = residual
                .max((l[t + 1][a] - l[t][a] - dt * (m * g[a] + fsum[a])).abs())
                .max((com[t + 1][a] - com[t][a] - dt * l[t + 1][a] / m).abs())
                .max((k[t + 1][a] - k[t][a] - dt * tau[a]).abs());
        }
    }
    assert!(residual < 1e-9, "centroidal dynamics residual {residual:e}");
    // The whole-body motion: its momentum A_g(q_t) v_t against the plan's
    // (l, k)_{t+1}, its stance feet on their footholds.
    let mut data = Data::new(&robot);
    let mut cd = CentroidalData::new(&robot);
    let (mut dh, mut df) = (0.0f64, 0.0f64);
    for t in 0..n {
        centroidal_momentum_matrix(&robot, &mut data, &mut cd, &q[t], &v[t]);
        update_frame_placements(&robot, &mut data);
        let h = cd.hg.to_vector();
        for a in 0..3 {
            dh = dh.max((h[a] - l[t + 1][a]).abs()).max((h[3 + a] - k[t + 1][a]).abs());
        }
        for f in 0..4 {
            if contact[t][f] {
                let p = data.oMf[robot.frame_id(&feet[f]).unwrap()].translation;
                for a in 0..3 {
                    df = df.max((p[a] - foothold[t][f][a]).abs());
                }
            }
        }
    }
    assert!(dh <= 1e-3, "whole-body momentum against the plan: {dh:e}");
    assert!(df <= 1e-3, "stance feet off their footholds by {df:e} m");
    // The CoM moved 0.605 m forward.
    let wc = rows(&r["whole_body"]["com"]);
    assert!(
        (wc[n][0] - wc[0][0] - 0.605).abs() < 0.01,
        "CoM x {} → {}",
        wc[0][0],
        wc[n][0]
    );
    // And the motion is a page of `crocus view`.
    let page = out.join("motion.html");
    let (code, _, stderr) = crocus_cli(&[
        "view",
        out.join("motion.json").to_str().unwrap(),
        "--out",
        page.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    // A motion without gains cannot be simulated (it says so).
    let (code, _, stderr) = crocus_cli(&["simulate", out.join("motion.json").to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(stderr.contains("without feedback gains"), "{stderr}");
}

/// Writes the bundled plan with `from` replaced by `to` into a fresh file.
fn variant(name: &str, from: &str, to: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(format!("{ROOT}/problems/plans/solo12_trot.yaml")).unwrap();
    assert!(text.contains(from), "{from}");
    let text = text
        .replace(from, to)
        .replace("../robots/", &format!("{ROOT}/problems/robots/"));
    let dir = fresh_dir("plan", name);
    let p = dir.join("plan.yaml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn bad_plan_files_are_located_errors() {
    for (name, from, to, code, expect) in [
        (
            "frame",
            "feet: [FL_FOOT,",
            "feet: [FL_FOT,",
            2,
            "plan.feet[0]: the robot has no frame 'FL_FOT'; did you mean 'FL_FOOT'?",
        ),
        (
            "horizon",
            "knots: [235, 259]",
            "knots: [235, 359]",
            2,
            "plan.swings[6].knots: [235, 359) is empty or outside the 300 knots",
        ),
        (
            "swing-foot",
            "{feet: [FL_FOOT, HR_FOOT], knots: [61, 85]}",
            "{feet: [FL_FOOT, HX_FOOT], knots: [61, 85]}",
            2,
            "plan.swings[1].feet[1]: not one of plan.feet: 'HX_FOOT'",
        ),
        ("dt", "dt: 0.01", "dt: -0.01", 2, "plan.dt"),
        ("key", "friction: 0.7", "fricton: 0.7", 2, "unknown key 'fricton'"),
        (
            "posture",
            "posture: standing",
            "posture: sitting",
            2,
            "no posture named 'sitting'",
        ),
        (
            "mass",
            "urdf: ../robots/solo12.urdf",
            "urdf: NEGATIVE_MASS",
            2,
            "has a negative mass",
        ),
        ("reach", "reach: 0.45", "reach: 0.1", 1, "knot 0: the initial CoM is"),
    ] {
        let to = to.replace(
            "NEGATIVE_MASS",
            &format!("{ROOT}/tests/fixtures/bad_urdf/negative_mass.urdf"),
        );
        let file = variant(name, from, &to);
        let (c, out, err) = crocus_cli(&["plan", file.to_str().unwrap()]);
        assert_eq!(c, code, "{name}: {out}{err}");
        assert!(err.contains(expect), "{name}: expected «{expect}» in\n{err}");
        if code == 2 {
            // file:line:column: message
            let located = err.lines().next().unwrap_or("");
            assert!(
                located.contains("plan.yaml:") && located.split(':').count() >= 4,
                "{name}: {located}"
            );
        }
    }
}

//! `crocus mpc` and `experiment: mpc`: the receding horizon over the 3 s
//! tracking trot in the simulator, beside the fixed DDP policy; its outputs
//! and logs; bad settings are located errors.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crocus-mpc-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn crocus(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_crocus")).args(args).output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const EXPERIMENT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/problems/experiments/mpc_trot_tracking.yaml"
);
const TROT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/solo12/trot_tracking.yaml");

/// With an exact model and no disturbance, MPC (N = 100, one FDDP iteration
/// per 10 ms tick) plays the 3 s trot to the end, keeps the base position at
/// least as close to the plan as the fixed policy does, and plays the
/// converged receding horizon's control to 1 % on ≥ 99 % of the ticks;
/// `crocus mpc` writes the table, the per-tick reports and timings, both
/// figures, and two logs that `crocus view` shows.
#[test]
fn mpc_on_the_tracking_trot_tracks_the_base_at_least_as_well_as_the_fixed_policy() {
    let dir = temp("trot");
    let out = dir.join("out");
    let (code, stdout, err) = crocus(&["mpc", TROT, "--out", s(&out), "--quiet", "--against-converged"]);
    assert_eq!(code, 0, "{stdout}{err}");
    for f in [
        "table.md",
        "summary.json",
        "ticks.json",
        "timing.md",
        "timing.json",
        "timing.svg",
        "tracking.svg",
        "logs/ddp.json",
        "logs/mpc-fddp-n-100-1-iteration.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing: {stdout}");
    }
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["ticks"], 300);
    assert_eq!(summary["failures"].as_array().unwrap().len(), 0);
    // Beside every tick the window solved to convergence from the same
    // state: the control the one-iteration tick plays is within 1 % of the
    // converged tick's on at least 99 % of the ticks.
    let gaps = &summary["against_converged"];
    assert_eq!(
        (gaps["ticks"].as_u64(), gaps["reference_converged"].as_u64()),
        (Some(300), Some(300)),
        "{gaps}"
    );
    let (fixed, mpc) = (&summary["fixed"], &summary["mpc"]);
    assert_eq!((fixed["knots"].as_u64(), mpc["knots"].as_u64()), (Some(300), Some(300)));
    let f = |v: &Value, k: &str| v[k].as_f64().unwrap();
    assert!(
        f(mpc, "position_rms") <= f(fixed, "position_rms") && f(mpc, "position_max") <= f(fixed, "position_max"),
        "{summary}"
    );
    // Velocity tracking is reported, not claimed (MPC's is worse after touchdowns).
    assert!(
        f(mpc, "velocity_rms").is_finite() && f(mpc, "velocity_rms") < 0.05,
        "{summary}"
    );
    let ticks: Value = serde_json::from_str(&std::fs::read_to_string(out.join("ticks.json")).unwrap()).unwrap();
    let ticks = ticks.as_array().unwrap();
    assert_eq!(ticks.len(), 300);
    assert!(ticks
        .iter()
        .enumerate()
        .all(|(i, t)| t["tick"] == i && t["iterations"] == 1));
    let close = ticks
        .iter()
        .filter(|t| t["against_converged"]["control"].as_f64().unwrap() <= 1e-2)
        .count();
    assert!(
        close * 100 >= 99 * 300,
        "{close} of 300 ticks within 1 % of the converged control"
    );
    let timing: Value = serde_json::from_str(&std::fs::read_to_string(out.join("timing.json")).unwrap()).unwrap();
    assert_eq!(timing["ms_per_tick"].as_array().unwrap().len(), 300);
    assert!(timing["timing"]["median_ms"].as_f64().unwrap() > 0.0);
    // Both logs on one page.
    let page = dir.join("page.html");
    let (code, o, err) = crocus(&[
        "view",
        s(&out.join("logs/ddp.json")),
        s(&out.join("logs/mpc-fddp-n-100-1-iteration.json")),
        "--out",
        s(&page),
    ]);
    assert_eq!(code, 0, "{o}{err}");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("MPC (FDDP, N = 100, 1 iteration)"));
    std::fs::remove_dir_all(&dir).ok();
}

/// The experiment file with every tick re-solved one knot late and a 20 ms
/// period, against a converged receding horizon: it runs, and its label and
/// summary say so, with every tick's gaps to the converged one; without
/// `--logs` it writes no logs.
#[test]
fn the_mpc_experiment_runs_with_a_period_and_a_delay() {
    let dir = temp("delay");
    let text = std::fs::read_to_string(EXPERIMENT)
        .unwrap()
        .replace(
            "../solo12/",
            &format!("{}/problems/solo12/", env!("CARGO_MANIFEST_DIR")),
        )
        .replace("horizon: 100 ", "horizon: 40 ")
        .replace("period: 0.01 ", "period: 0.02 ")
        .replace("delay: false", "delay: true")
        + "against_converged: true\n";
    let path = dir.join("e.yaml");
    std::fs::write(&path, text).unwrap();
    let out = dir.join("out");
    let (code, o, err) = crocus(&["experiment", s(&path), "--out", s(&out), "--quiet"]);
    assert_eq!(code, 0, "{o}{err}");
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        summary["controller"],
        "MPC (FDDP, N = 40, 1 iteration, every 20 ms, delay)"
    );
    assert_eq!(
        (summary["every"].as_u64(), summary["delay"].as_bool()),
        (Some(2), Some(true))
    );
    assert_eq!(summary["ticks"], 150);
    assert_eq!(summary["mpc"]["knots"], 300);
    let gaps = &summary["against_converged"];
    assert_eq!(
        (gaps["ticks"].as_u64(), gaps["reference_converged"].as_u64()),
        (Some(150), Some(150)),
        "{gaps}"
    );
    let (median, max) = (
        gaps["control"]["median"].as_f64().unwrap(),
        gaps["control"]["max"].as_f64().unwrap(),
    );
    assert!(
        0.0 < median && median < 1e-2 && median <= max && max.is_finite(),
        "{gaps}"
    );
    let ticks: Value = serde_json::from_str(&std::fs::read_to_string(out.join("ticks.json")).unwrap()).unwrap();
    assert!(ticks
        .as_array()
        .unwrap()
        .iter()
        .all(|t| t["against_converged"]["iterations"].as_u64() >= Some(1)));
    assert!(std::fs::read_to_string(out.join("table.md"))
        .unwrap()
        .contains("Against a converged receding horizon"));
    assert!(!out.join("logs").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_mpc_settings_are_located_errors() {
    let base = std::fs::read_to_string(EXPERIMENT).unwrap().replace(
        "../solo12/",
        &format!("{}/problems/solo12/", env!("CARGO_MANIFEST_DIR")),
    );
    let line = |key: &str| 1 + base.lines().position(|l| l.trim_start().starts_with(key)).unwrap();
    let dir = temp("bad");
    for (edit, expected) in [
        (
            ("horizon: 100 ", "horizon: 301 "),
            format!("e.yaml:{}:12: mpc.horizon: 301 knots is longer than the plan's 300", line("horizon")),
        ),
        (
            ("period: 0.01 ", "period: 0.015 "),
            format!(
                "e.yaml:{}:11: mpc.period: 0.015 s is not a whole number of the plan's 0.01 s knots",
                line("period")
            ),
        ),
        (
            ("period: 0.01 ", "period: 0.005 "),
            "mpc.period: 0.005 s is not a whole number".to_string(),
        ),
        (
            (
                "horizon: 100      # knots in the window\n  max_iter: 1       # FDDP iterations per tick\n  period: 0.01 ",
                "horizon: 10\n  max_iter: 1\n  period: 0.2 ",
            ),
            "mpc.period: re-solving every 20 knots needs a window longer than that (horizon 10)".to_string(),
        ),
        (
            ("delay: false", "delay: false\n  time_budget: 0"),
            format!("e.yaml:{}:16: mpc.time_budget", line("delay") + 1),
        ),
        (("max_iter: 1 ", "max_iter: 0 "), format!("e.yaml:{}:13: mpc.max_iter", line("max_iter"))),
        (("delay: false", "delay: 3"), "mpc.delay".to_string()),
        (
            ("delay: false", "delay: false\n  recursion: exact\n  sigma: 1.0"),
            "mpc.recursion: a risk-sensitive receding horizon needs a noise".to_string(),
        ),
        (("period: 0.01 ", "periods: 0.01 "), "unknown key 'periods'; did you mean 'period'?".to_string()),
    ] {
        let text = base.replace(edit.0, edit.1);
        assert_ne!(text, base, "{edit:?} changed nothing");
        let path = dir.join("e.yaml");
        std::fs::write(&path, text).unwrap();
        for command in ["experiment", "mpc"] {
            let (code, _, err) = crocus(&[command, s(&path), "--out", s(&dir.join("out")), "--quiet"]);
            assert_eq!(code, 1, "{edit:?}: {err}");
            assert!(err.contains(&expected), "{command} {edit:?}: expected `{expected}` in\n{err}");
            assert!(!err.contains("panicked"), "{err}");
        }
    }
    // On the command line: a horizon longer than the plan, a zero budget.
    let (code, _, err) = crocus(&["mpc", TROT, "--out", s(&dir.join("out")), "--horizon", "400"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("mpc.horizon: 400 knots is longer than the plan's 300"),
        "{err}"
    );
    let (code, _, err) = crocus(&["mpc", TROT, "--out", s(&dir.join("out")), "--time-budget", "0"]);
    assert_eq!(code, 1);
    assert!(err.contains("--time-budget 0: a positive number of seconds"), "{err}");
    // Another experiment is not for `crocus mpc`.
    let other = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/experiments/jump.yaml");
    let (code, _, err) = crocus(&["mpc", other, "--out", s(&dir.join("out"))]);
    assert_eq!(code, 1);
    assert!(
        err.contains("`crocus mpc` runs an `experiment: mpc` file or a problem file"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

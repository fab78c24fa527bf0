//! `crocus experiment`: the first experiment runs from its file and writes
//! finite, consistent outputs, the same on any thread count; bad files are
//! located errors.

use std::path::PathBuf;
use std::process::Command;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crocus-exp-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/experiments/noise_models.yaml");

#[test]
fn the_noise_models_experiment_writes_its_outputs() {
    let out = temp("nm");
    let o = Command::new(env!("CARGO_BIN_EXE_crocus"))
        .args(["experiment", FILE, "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "table.md",
        "summary.json",
        "front_feet_forces.svg",
        "schedules.svg",
        "gains_at_impact.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let runs = s["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 9, "DDP and 4 models × 2 recursions");
    assert_eq!(runs[0]["controller"], "DDP");
    assert_eq!(runs[0]["kp_ratio"], 1.0);
    for r in runs {
        for key in [
            "kp",
            "kd",
            "kp_ratio",
            "kd_ratio",
            "peak_force",
            "max_base_error",
            "first_contact",
        ] {
            let v = r[key]
                .as_f64()
                .unwrap_or_else(|| panic!("{key} of {}", r["controller"]));
            assert!(v.is_finite() && v >= 0.0, "{key} = {v}");
        }
        // The block is met before the planned touchdown (0.56 s).
        assert!(r["first_contact"].as_f64().unwrap() < 0.53, "{r}");
    }
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert_eq!(table.lines().count(), 2 + 9);
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn bad_experiment_files_are_located_errors() {
    let base = std::fs::read_to_string(FILE).unwrap().replace(
        "../solo12/",
        &format!("{}/problems/solo12/", env!("CARGO_MANIFEST_DIR")),
    );
    let dir = temp("bad");
    for (edit, expected) in [
        (
            ("experiment: noise_models", "experiment: noise_model"),
            "e.yaml:9:13: experiment",
        ),
        (
            ("impact_time: 0.43", "impact_tim: 0.43"),
            "e.yaml:34:1: the experiment: unknown key 'impact_tim'; did you mean 'impact_time'?",
        ),
        (
            ("under: FL_FOOT", "under: FL_FOOTT"),
            "block.under: no frame 'FL_FOOTT'",
        ),
        (
            ("under: FL_FOOT", "under: FR_FOOT"),
            "block.under: 'FR_FOOT' never swings",
        ),
        (("recursion: exact", "recursion: exactly"), "controllers[0].recursion"),
        (
            (
                "{recursion: exact, sigma: 1.0}",
                "{recursion: exact, sigma: {of_breakdown: 0}}",
            ),
            "controllers[0].sigma.of_breakdown: a non-zero fraction of σ*",
        ),
        (
            (
                "{recursion: exact, sigma: 1.0}",
                "{recursion: exact, sigma: {of_breakdwn: 0.5}}",
            ),
            "unknown key 'of_breakdwn'",
        ),
        (
            (
                "{recursion: ral2021, sigma: -7.5}",
                "{recursion: ral2021, sigma: {of_breakdown: 0.5}}",
            ),
            "the ral2021 recursion has no breakdown check",
        ),
        (
            (
                "{recursion: exact, sigma: 1.0}",
                "{recursion: whittle, measurement: none, sigma: 1.0}",
            ),
            "give `recursion: exact`",
        ),
        (
            ("{recursion: exact, sigma: 1.0}", "{scaled_ddp: -1}"),
            "controllers[0].scaled_ddp",
        ),
        (("height: 0.03}", "height: -0.03}"), "block.height"),
        (("stiffness: 1.0e5", "stiffness: 0"), "simulator.stiffness"),
    ] {
        let text = base.replace(edit.0, edit.1);
        assert_ne!(text, base, "{edit:?} changed nothing");
        let path = dir.join("e.yaml");
        std::fs::write(&path, text).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_crocus"))
            .args(["experiment"])
            .arg(&path)
            .arg("--out")
            .arg(dir.join("out"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{edit:?}: {err}");
        assert!(err.contains(expected), "{edit:?}: expected `{expected}` in\n{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let o = Command::new(env!("CARGO_BIN_EXE_crocus"))
        .args(["experiment", "no/such/file.yaml", "--out"])
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/file.yaml"));
    std::fs::remove_dir_all(&dir).ok();
}

/// The experiment gives the same numbers and figures on one thread and on
/// two (the solvers evaluate knots in parallel).
#[test]
fn the_noise_models_experiment_does_not_depend_on_the_thread_count() {
    let run = |threads: usize| {
        let out = temp(&format!("nm-threads-{threads}"));
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| crocus::experiment::run_file(std::path::Path::new(FILE), &out))
            .unwrap();
        out
    };
    let (one, two) = (run(1), run(2));
    for f in ["table.md", "summary.json", "schedules.svg", "gains_at_impact.svg"] {
        let read = |d: &PathBuf| std::fs::read_to_string(d.join(f)).unwrap();
        assert_eq!(read(&one), read(&two), "{f} differs between 1 and 2 threads");
    }
    std::fs::remove_dir_all(&one).ok();
    std::fs::remove_dir_all(&two).ok();
}

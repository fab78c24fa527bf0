//! `crocus experiment` on the jump (the paper's experiment 2): it runs from
//! its file and writes finite, physical outputs (SVG and PNG figures), the
//! same on any thread count; bad files are located errors.

use std::path::{Path, PathBuf};
use std::process::Command;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/experiments/jump.yaml");

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crocus-jump-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn crocus(args: &[&str], file: &Path, out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_crocus"))
        .arg("experiment")
        .arg(file)
        .arg("--out")
        .arg(out)
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn the_jump_experiment_writes_finite_physical_outputs() {
    let out = temp("run");
    let o = crocus(&[], Path::new(FILE), &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for stem in ["gains_and_errors", "landing_force", "heights"] {
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{stem}.svg"
        );
        let png = std::fs::read(out.join(format!("{stem}.png"))).unwrap();
        assert!(
            png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 10_000,
            "{stem}.png"
        );
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["experiment"], "jump");
    let flight: Vec<f64> = s["flight"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!((flight[1] - flight[0] - 0.5).abs() < 1e-9, "a 0.5 s flight: {flight:?}");
    let plate_time = s["plate"]["time"].as_f64().unwrap();
    assert!(flight[0] < plate_time && plate_time < flight[1]);
    let runs = s["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 3, "DDP and Risk-Contact under both recursions");
    assert_eq!(runs[0]["controller"], "DDP");
    assert_eq!(runs[0]["peak_force_ratio"], 1.0);
    for r in runs {
        let get = |key: &str| {
            let v = r[key]
                .as_f64()
                .unwrap_or_else(|| panic!("{key} of {}", r["controller"]));
            assert!(v.is_finite(), "{key} = {v}");
            v
        };
        // Unilateral contacts: no foot ever pulls.
        assert!(get("min_normal_force") >= 0.0, "{r}");
        // A landing: a large but bounded impact (the robot weighs ~25 N).
        assert!(get("peak_force") > 100.0 && get("peak_force") < 1e5, "{r}");
        assert!(get("peak_force_flat") > 100.0, "{r}");
        // The impulse of the first 20 ms: at least the foot's share of the
        // robot's weight over that time, less than its peak over all of it.
        let impulse = get("impulse_20ms");
        assert!(impulse > 0.02 * 2.0 && impulse < 0.02 * get("peak_force"), "{r}");
        // The plate is met before the floor would have been, after the
        // plate appeared.
        let (touch, flat) = (get("first_contact"), get("first_contact_flat"));
        assert!(plate_time < touch && touch < flat, "{r}");
        assert!(flat > flight[1] - 0.05, "{r}");
        // The robot reaches the planned height (0.3 m up) and lands.
        assert!((get("base_apex") - 0.3).abs() < 0.03, "{r}");
        assert_eq!(r["upright_flat"], true, "{r}");
        for key in ["stance_ratio_base", "stance_ratio_joints"] {
            assert!(get(key) > 0.0);
        }
    }
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert_eq!(table.lines().count(), 2 + 3);
    std::fs::remove_dir_all(&out).ok();
}

/// The same numbers and figures on one thread and on two.
#[test]
fn the_jump_experiment_does_not_depend_on_the_thread_count() {
    let run = |threads: usize| {
        let out = temp(&format!("threads-{threads}"));
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| crocus::experiment::run_file(Path::new(FILE), &out))
            .unwrap();
        out
    };
    let (one, two) = (run(1), run(2));
    for f in [
        "table.md",
        "summary.json",
        "gains_and_errors.svg",
        "landing_force.svg",
        "heights.png",
    ] {
        let read = |d: &PathBuf| std::fs::read(d.join(f)).unwrap();
        assert!(read(&one) == read(&two), "{f} differs between 1 and 2 threads");
    }
    std::fs::remove_dir_all(&one).ok();
    std::fs::remove_dir_all(&two).ok();
}

#[test]
fn bad_jump_files_are_located_errors() {
    let base = std::fs::read_to_string(FILE).unwrap().replace(
        "../solo12/",
        &format!("{}/problems/solo12/", env!("CARGO_MANIFEST_DIR")),
    );
    let dir = temp("bad");
    let path = dir.join("e.yaml");
    let line = |needle: &str| base.lines().position(|l| l.starts_with(needle)).unwrap() + 1;
    for (edit, expected) in [
        (
            ("watch: FL_FOOT", "watch: FL_FOOTT"),
            format!("e.yaml:{}:8: watch: 'FL_FOOTT' is not a contact frame", line("watch:")),
        ),
        (
            ("height: 0.03}", "height: 0.03, at: 0.1}"),
            "plate.at: 0.1 s is not in the flight (0.300 s to 0.800 s)".into(),
        ),
        (("size: [1.5, 1.5]", "size: [1.5]"), "plate.size".into()),
        (("from: lift_off", "from: liftoff"), "noise.from".into()),
        (("nominal: shared", "nominal: mine"), "nominal".into()),
        (
            ("jump_flight.yaml", "single_step.yaml"),
            "the problem has no flight phase".into(),
        ),
        (
            (
                "sigma: 1.0}\n  - {recursion: ral2021",
                "sigma: 100.0}\n  - {recursion: ral2021",
            ),
            "Risk-Contact (exact, σ = 100): risk breakdown".into(),
        ),
    ] {
        let text = base.replace(edit.0, edit.1);
        assert_ne!(text, base, "{edit:?} changed nothing");
        std::fs::write(&path, text).unwrap();
        let o = crocus(&[], &path, &dir.join("out"));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{edit:?}: {err}");
        assert!(err.contains(&expected), "{edit:?}: expected `{expected}` in\n{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // The Monte Carlo overrides are for trot_monte_carlo.
    let o = crocus(&["--samples", "3"], Path::new(FILE), &dir.join("out"));
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("a jump experiment has no samples"));
    std::fs::remove_dir_all(&dir).ok();
}

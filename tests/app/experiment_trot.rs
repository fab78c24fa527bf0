//! `crocus experiment` on the trot Monte Carlo study (experiment 3), reduced
//! to a few samples: the outputs exist and are finite, contact forces are
//! non-negative, the results are the same on one and on two threads and
//! when run as two shards then merged; bad files, overrides and merges are
//! clear errors.

use std::path::{Path, PathBuf};
use std::process::Command;

use crocus::experiment::{run_file_with, trot_monte_carlo, RunOptions};
use crocus::sim::monte_carlo::Shard;

const FILE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/problems/experiments/trot_monte_carlo.yaml"
);

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crocus-trot-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The bundled file with absolute paths, edited by `edits`.
fn file(dir: &Path, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(FILE).unwrap().replace(
        "../solo12/",
        &format!("{}/problems/solo12/", env!("CARGO_MANIFEST_DIR")),
    );
    for (a, b) in edits {
        assert!(text.contains(a), "`{a}` is not in the file");
        text = text.replace(a, b);
    }
    let path = dir.join("trot.yaml");
    std::fs::write(&path, text).unwrap();
    path
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap()
}

#[test]
fn the_trot_study_does_not_depend_on_threads_or_shards() {
    let dir = temp("study");
    // Three samples per batch, DDP and the exact recursion only.
    let path = file(&dir, &[("  - {recursion: ral2021, sigma: -1.0}\n", "")]);
    let options = |shard| RunOptions {
        samples: Some(3),
        seed: Some(7),
        shard,
        progress: false,
        logs: false,
    };
    let one = dir.join("one");
    let o = pool(1)
        .install(|| run_file_with(&path, &one, &options(Shard::ALL)))
        .unwrap();
    let two = dir.join("two");
    pool(2)
        .install(|| run_file_with(&path, &two, &options(Shard::ALL)))
        .unwrap();
    for f in [
        "table.md",
        "summary.json",
        "samples.json",
        "tracking_45mm.svg",
        "tracking_34mm.svg",
    ] {
        assert!(one.join(f).is_file(), "{f} missing");
    }
    for f in ["table.md", "summary.json", "samples.json"] {
        assert_eq!(read(&one.join(f)), read(&two.join(f)), "{f}: 1 and 2 threads differ");
    }

    // The summary: two batches of three samples, DDP and one risk controller.
    let s = &o.summary;
    let batches = s["batches"].as_array().unwrap();
    assert_eq!(batches.len(), 2);
    assert_eq!(s["seed"], 7);
    for (b, h) in batches.iter().zip([0.045, 0.034]) {
        assert_eq!(b["h_max"], h);
        assert_eq!(b["samples"], 3);
        for c in ["ddp", "risk"] {
            assert!(b["success"][c].as_u64().unwrap() <= 3, "{b}");
        }
        assert_eq!(b["success_by_controller"].as_array().unwrap().len(), 2);
    }
    // The samples: blocks within the bounds at planned footholds, finite
    // errors, non-negative contact forces.
    let samples: serde_json::Value = serde_json::from_str(&read(&one.join("samples.json"))).unwrap();
    let footholds = samples["study"]["footholds"].as_array().unwrap();
    assert_eq!(footholds.len(), 14, "7 steps of two feet");
    let records = samples["records"].as_array().unwrap();
    assert_eq!(records.len(), 6);
    for r in records {
        let blocks = r["blocks"].as_array().unwrap();
        assert!((1..=13).contains(&blocks.len()), "{r}");
        let hmax = [0.045, 0.034][r["batch"].as_u64().unwrap() as usize];
        for b in blocks {
            let h = b[2].as_f64().unwrap();
            assert!((0.005..hmax).contains(&h), "{b}");
            let at_foothold = footholds.iter().any(|f| {
                (f[0].as_f64().unwrap() - b[0].as_f64().unwrap()).abs() < 1e-12
                    && (f[1].as_f64().unwrap() - b[1].as_f64().unwrap()).abs() < 1e-12
            });
            assert!(at_foothold, "{b} is not at a planned foothold");
        }
        for run in r["runs"].as_array().unwrap() {
            let [hi, lo] = [0, 1].map(|i| run["normal_force"][i].as_f64().unwrap());
            assert!(lo >= 0.0 && hi.is_finite() && hi >= lo, "{run}");
            if let Some(v) = run["worst_velocity_error"].as_f64() {
                assert!(v.is_finite() && v >= 0.0);
                assert_eq!(run["success"].as_bool().unwrap(), v < 0.3, "{run}");
            } else {
                assert_eq!(run["success"], false);
            }
        }
    }
    // Flat ground: DDP's policy trots to the end.
    assert_eq!(samples["study"]["flat"][0]["success"], true);

    // Two shards (in separate processes in practice), then a merge.
    let shards = dir.join("shards");
    for index in 0..2 {
        let o = pool(2)
            .install(|| run_file_with(&path, &shards, &options(Shard { index, count: 2 })))
            .unwrap();
        assert_eq!(o.files, vec![shards.join(format!("shard-{index}-of-2.json"))]);
    }
    let merged = dir.join("merged");
    let parts = [shards.join("shard-1-of-2.json"), shards.join("shard-0-of-2.json")];
    trot_monte_carlo::merge(&parts, &merged).unwrap();
    for f in ["table.md", "summary.json", "samples.json", "tracking_45mm.svg"] {
        assert_eq!(read(&one.join(f)), read(&merged.join(f)), "{f}: the merge differs");
    }

    // Merges that cannot be.
    let missing = trot_monte_carlo::merge(&parts[..1], &merged).unwrap_err().to_string();
    assert!(missing.contains("shard 0/2 is missing"), "{missing}");
    let twice = trot_monte_carlo::merge(&[parts[0].clone(), parts[0].clone()], &merged)
        .unwrap_err()
        .to_string();
    assert!(twice.contains("shard 1/2 is also"), "{twice}");
    let other = dir.join("other");
    pool(2)
        .install(|| {
            run_file_with(
                &path,
                &other,
                &RunOptions {
                    seed: Some(8),
                    ..options(Shard { index: 0, count: 2 })
                },
            )
        })
        .unwrap();
    let mixed = trot_monte_carlo::merge(&[other.join("shard-0-of-2.json"), parts[0].clone()], &merged)
        .unwrap_err()
        .to_string();
    assert!(mixed.contains("not the same study"), "{mixed}");
    let junk = dir.join("junk.json");
    std::fs::write(&junk, "{\"experiment\": 1}").unwrap();
    let bad = trot_monte_carlo::merge(&[junk], &merged).unwrap_err().to_string();
    assert!(
        bad.contains("junk.json") && bad.contains("not a trot_monte_carlo shard"),
        "{bad}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The trot script's σ = 10 with the original recursion breaks down at
/// iteration 0 on this trot; told to keep its last gains, the controller
/// plays them, the table and the summary say which knots' gains came from a
/// failed pass, and the per-knot gains (`knot_gains`, the `gains` figure)
/// show the zero gains it played; played around its own nominal
/// (`nominal: own`, which here is DDP's: no step was accepted).
#[test]
fn a_controller_that_keeps_its_last_gains_is_reported() {
    let dir = temp("kept");
    let path = file(
        &dir,
        &[
            (
                "  - {recursion: exact, sigma: 1.0}\n",
                "  - {recursion: ral2021, sigma: 10.0, on_breakdown: keep_last_gains, nominal: own}\n",
            ),
            ("  - {recursion: ral2021, sigma: -1.0}\n", ""),
        ],
    );
    let options = RunOptions {
        samples: Some(1),
        seed: Some(7),
        shard: Shard::ALL,
        progress: false,
        logs: false,
    };
    let out = dir.join("out");
    let o = run_file_with(&path, &out, &options).unwrap();
    let name = "Risk-Contact (ral2021, σ = 10, last gains, own nominal)";
    assert_eq!(o.summary["controllers"][1], name);
    let kept = o.summary["kept_gains"][1].as_str().expect("a kept-gains record");
    assert!(o.summary["kept_gains"][0].is_null());
    assert!(
        kept.starts_with("kept the last gains (Quu is not positive definite at knot"),
        "{kept}"
    );
    assert!(kept.contains(": no pass (zero gains)"), "{kept}");
    assert!(o.table.contains(&format!("{name}: {kept}")), "{}", o.table);
    assert!(out.join("gains.svg").is_file());
    let samples: serde_json::Value = serde_json::from_str(&read(&out.join("samples.json"))).unwrap();
    let gains: Vec<Vec<[f64; 2]>> = serde_json::from_value(samples["study"]["knot_gains"].clone()).unwrap();
    assert_eq!(gains.len(), 2);
    assert_eq!(gains[0].len(), gains[1].len());
    assert!(gains[0].iter().all(|g| g[0] > 0.0 && g[1] > 0.0), "DDP's gains");
    assert_eq!(gains[1][0], [0.0, 0.0], "no pass reached knot 0");
    std::fs::remove_dir_all(&dir).ok();
}

/// Receding horizons beside the fixed policies: they meet the same blocks
/// (the samples' records are those of the study without them, plus one run
/// each), they are named last, their impedance is what they applied on flat
/// ground, their solve times go to `timing.md`, and two shards merged are
/// the whole study.
#[test]
fn mpc_controllers_run_beside_the_fixed_policies_on_the_same_samples() {
    let dir = temp("mpc");
    let fixed_only = file(&dir, &[("  - {recursion: ral2021, sigma: -1.0}\n", "")]);
    let fixed_text = read(&fixed_only);
    let with_mpc = dir.join("mpc.yaml");
    std::fs::write(
        &with_mpc,
        fixed_text.replace(
            "success: {",
            "mpc:\n  - {horizon: 40, max_iter: 1}\n  - {horizon: 40, max_iter: 1, recursion: exact, sigma: 1.0}\nsuccess: {",
        ),
    )
    .unwrap();
    let options = |shard| RunOptions {
        samples: Some(2),
        seed: Some(7),
        shard,
        progress: false,
        logs: false,
    };
    let base = run_file_with(&fixed_only, &dir.join("fixed"), &options(Shard::ALL)).unwrap();
    let whole = dir.join("whole");
    let o = run_file_with(&with_mpc, &whole, &options(Shard::ALL)).unwrap();
    let names: Vec<String> = serde_json::from_value(o.summary["controllers"].clone()).unwrap();
    assert_eq!(
        names[2..],
        [
            "MPC (FDDP, N = 40, 1 iteration)".to_string(),
            "MPC (Risk-Contact exact, σ = 1, N = 40, 1 iteration)".to_string()
        ]
    );
    let samples = |d: &Path| -> serde_json::Value { serde_json::from_str(&read(&d.join("samples.json"))).unwrap() };
    let (fixed, mpc) = (samples(&dir.join("fixed")), samples(&whole));
    assert_eq!(mpc["study"]["mpc"], 2);
    let (fr, mr) = (fixed["records"].as_array().unwrap(), mpc["records"].as_array().unwrap());
    assert_eq!(fr.len(), mr.len());
    for (f, m) in fr.iter().zip(mr) {
        assert_eq!(f["blocks"], m["blocks"], "the same blocks");
        let (fruns, mruns) = (f["runs"].as_array().unwrap(), m["runs"].as_array().unwrap());
        assert_eq!(mruns.len(), 4);
        assert_eq!(fruns[..], mruns[..2], "the fixed policies' runs are unchanged");
    }
    let gains: Vec<Vec<[f64; 2]>> = serde_json::from_value(mpc["study"]["knot_gains"].clone()).unwrap();
    assert_eq!(gains.len(), 4);
    assert!(gains[2].iter().chain(&gains[3]).all(|g| g[0] > 0.0 && g[1] > 0.0));
    assert_ne!(gains[2], gains[0], "MPC's gains change from tick to tick");
    let timing = read(&whole.join("timing.md"));
    assert!(timing.contains(&names[2]) && timing.contains(&names[3]), "{timing}");
    assert!(o.table.contains(&names[3]), "{}", o.table);
    assert!(base.table.lines().count() < o.table.lines().count());
    // Two shards, merged.
    let sharded = dir.join("sharded");
    for i in 0..2 {
        run_file_with(&with_mpc, &sharded, &options(Shard { index: i, count: 2 })).unwrap();
    }
    assert!(sharded.join("timing-shard-1-of-2.md").is_file());
    let shards: Vec<PathBuf> = (0..2).map(|i| sharded.join(format!("shard-{i}-of-2.json"))).collect();
    trot_monte_carlo::merge(&shards, &sharded).unwrap();
    for f in ["table.md", "summary.json", "samples.json", "gains.svg"] {
        assert_eq!(read(&whole.join(f)), read(&sharded.join(f)), "{f}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `blocks.at` puts the blocks at the footholds given (here two, with the
/// original draw: only the second can be disturbed) on the floor, instead
/// of at the planned touchdowns.
#[test]
fn blocks_can_go_where_the_file_says() {
    let dir = temp("at");
    let path = file(
        &dir,
        &[
            (
                "min_height: 0.005}",
                "min_height: 0.005, draw: original, at: [[0.1, 0.2], [0.3, -0.2]]}",
            ),
            ("  - {recursion: ral2021, sigma: -1.0}\n", ""),
        ],
    );
    let options = RunOptions {
        samples: Some(2),
        seed: Some(7),
        shard: Shard::ALL,
        progress: false,
        logs: false,
    };
    let out = dir.join("out");
    run_file_with(&path, &out, &options).unwrap();
    let samples: serde_json::Value = serde_json::from_str(&read(&out.join("samples.json"))).unwrap();
    let floor = samples["study"]["floor"].as_f64().unwrap();
    let footholds: Vec<[f64; 3]> = serde_json::from_value(samples["study"]["footholds"].clone()).unwrap();
    assert_eq!(footholds, vec![[0.1, 0.2, floor], [0.3, -0.2, floor]]);
    for r in samples["records"].as_array().unwrap() {
        let blocks: Vec<[f64; 3]> = serde_json::from_value(r["blocks"].clone()).unwrap();
        assert!(!blocks.is_empty());
        assert!(blocks.iter().all(|b| b[0] == 0.3 && b[1] == -0.2), "{blocks:?}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_trot_files_and_options_are_clear_errors() {
    let dir = temp("bad");
    let crocus = |args: &[&std::ffi::OsStr]| {
        let o = Command::new(env!("CARGO_BIN_EXE_crocus")).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(!err.contains("panicked"), "{err}");
        (o.status.code(), err)
    };
    let out = dir.join("out");
    for (edit, expected) in [
        (
            ("max_height: 0.045", "max_height: 0.004"),
            "must exceed blocks.min_height",
        ),
        (("count: [1, 13]", "count: [3, 2]"), "trot.yaml:23:17: blocks.count"),
        (("samples: 500", "sample: 500"), "did you mean 'samples'?"),
        (("recursion: exact", "recursion: exakt"), "controllers[0].recursion"),
        (
            ("base_velocity_error: 0.3", "base_velocity_error: -0.3"),
            "success.base_velocity_error",
        ),
        (("problem: ../solo12/", "problem: ../solo13/"), "solo13"),
        (
            (
                "{recursion: exact, sigma: 1.0}",
                "{recursion: exact, sigma: 1.0, on_breakdown: keep_last_gains}",
            ),
            "controllers[0].on_breakdown: `keep_last_gains` is what the ral2021 recursion can do",
        ),
        (
            (
                "{recursion: ral2021, sigma: -1.0}",
                "{recursion: ral2021, sigma: -1.0, nominal: mine}",
            ),
            "controllers[1].nominal",
        ),
        (
            (
                "{recursion: ral2021, sigma: -1.0}",
                "{recursion: ral2021, sigma: -1.0, form: later}",
            ),
            "controllers[1].form",
        ),
        (
            ("  after_touchdown: 0\n", "  after_touchdown: 0\n  from: sideways\n"),
            "noise.from",
        ),
        (
            ("min_height: 0.005}", "min_height: 0.005, at: []}"),
            "blocks.at: at least one foothold",
        ),
        (
            ("min_height: 0.005}", "min_height: 0.005, at: [[0.1, 0.2, 0.0]]}"),
            "blocks.at[0]",
        ),
        (
            ("control_dt: 1.0e-3}", "control_dt: 1.0e-3, integrator: rk4}"),
            "simulator.integrator",
        ),
        (
            ("success: {", "mpc: []\nsuccess: {"),
            "mpc: a list of receding horizons",
        ),
        (
            ("success: {", "mpc:\n  - {horizon: 301}\nsuccess: {"),
            "mpc[0].horizon: 301 knots is longer than the plan's 300",
        ),
        (
            ("success: {", "mpc:\n  - {horizon: 50, recursion: exact}\nsuccess: {"),
            "mpc[0]: `recursion` needs its `sigma`",
        ),
        (
            ("success: {", "mpc:\n  - {horizon: 50, period: 0.015}\nsuccess: {"),
            "mpc[0].period: 0.015 s is not a whole number",
        ),
    ] {
        // Edit the relative path before making it absolute.
        let text = std::fs::read_to_string(FILE).unwrap().replace(edit.0, edit.1).replace(
            "../solo12/",
            &format!("{}/problems/solo12/", env!("CARGO_MANIFEST_DIR")),
        );
        let path = dir.join("trot.yaml");
        std::fs::write(&path, text).unwrap();
        let (code, err) = crocus(&[
            "experiment".as_ref(),
            path.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        assert_eq!(code, Some(1), "{edit:?}: {err}");
        assert!(err.contains(expected), "{edit:?}: expected `{expected}` in\n{err}");
    }
    let nm = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/experiments/noise_models.yaml");
    let (code, err) = crocus(&[
        "experiment".as_ref(),
        nm.as_ref(),
        "--samples".as_ref(),
        "3".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, Some(1));
    assert!(err.contains("has no samples"), "{err}");
    let (code, err) = crocus(&[
        "experiment".as_ref(),
        FILE.as_ref(),
        "--shard".as_ref(),
        "2/2".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, Some(2), "a usage error: {err}");
    assert!(err.contains("0 ≤ I < N"), "{err}");
    let (code, err) = crocus(&[
        "experiment".as_ref(),
        "merge".as_ref(),
        "no/such/shard.json".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, Some(1));
    assert!(err.contains("no/such/shard.json"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

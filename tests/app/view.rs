//! `crocus view` and `crocus simulate` from the command line: what the files
//! record, the page's size, and every bad input as a message (and, for a
//! file that cannot be shown, a page that shows the message).

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common;

fn crocus(args: &[&str]) -> (i32, String, String) {
    common::crocus_cli(args)
}

fn temp(name: &str) -> PathBuf {
    common::fresh_dir("view", name)
}

fn repo(p: &str) -> String {
    format!("{}/{p}", env!("CARGO_MANIFEST_DIR"))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The data inlined in a page.
fn page_data(html: &str) -> Value {
    let tag = "id=\"crocus-data\">";
    let start = html.find(tag).unwrap() + tag.len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

fn solve(problem: &str, dir: &Path) -> PathBuf {
    let (code, out, err) = crocus(&["solve", &repo(problem), "--out", s(dir), "--quiet"]);
    assert_eq!(code, 0, "{out}{err}");
    dir.join("solution.json")
}

#[test]
fn a_solution_records_its_robot_times_and_phases() {
    let dir = temp("trot");
    let file = solve("problems/solo12/trot.yaml", &dir);
    let j: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let urdf = PathBuf::from(j["robot"]["urdf"].as_str().unwrap());
    assert!(
        urdf.is_absolute() && urdf.ends_with("problems/robots/solo12.urdf"),
        "{urdf:?}"
    );
    assert_eq!(j["robot"]["base"], "free_flyer");
    let times: Vec<f64> = j["times"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_f64().unwrap())
        .collect();
    assert_eq!(times.len(), j["xs"].as_array().unwrap().len());
    let problem = crocus::dsl::load(Path::new(&repo("problems/solo12/trot.yaml"))).unwrap();
    let total: f64 = problem.knot_durations().unwrap().iter().sum();
    assert!((times.last().unwrap() - total).abs() < 1e-12);
    assert!(times.windows(2).all(|w| w[1] >= w[0]));
    let phases = j["phases"].as_array().unwrap();
    assert_eq!(phases.len(), problem.phases.len());
    assert!(phases.iter().any(|p| p["kind"] == "impulse"));
    assert!(phases.iter().all(|p| p["contacts"].is_array()));
    // A file without times (an older crocus) is shown, with a note.
    let mut old = j.clone();
    old.as_object_mut().unwrap().remove("times");
    let older = dir.join("older.json");
    std::fs::write(&older, old.to_string()).unwrap();
    let (code, out, err) = crocus(&["view", s(&older)]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(err.contains("note:") && err.contains("no `times` recorded"), "{err}");
    let data = page_data(&std::fs::read_to_string(dir.join("older.html")).unwrap());
    assert_eq!(data["runs"][0]["notes"].as_array().unwrap().len(), 1);
}

#[test]
fn a_three_second_simulation_at_1_khz_makes_a_page_under_5_mb() {
    let dir = temp("trot3s");
    let file = solve("problems/solo12/trot_3s.yaml", &dir);
    let (code, out, err) = crocus(&["simulate", s(&file)]);
    assert_eq!(code, 0, "{out}{err}");
    let log = dir.join("simulation.json");
    assert!(out.contains("played 300 of 300 knots"), "{out}");
    let j: Value = serde_json::from_str(&std::fs::read_to_string(&log).unwrap()).unwrap();
    assert_eq!(j["kind"], "simulation");
    let t = j["t"].as_array().unwrap();
    assert_eq!(t.len(), 3000, "1 kHz over 3 s");
    assert!((t[0].as_f64().unwrap() - 1e-3).abs() < 1e-12 && (t[2999].as_f64().unwrap() - 3.0).abs() < 1e-9);
    assert!((j["dt"].as_f64().unwrap() - 1e-3).abs() < 1e-12);
    assert_eq!(j["contacts"].as_array().unwrap().len(), 4);
    // The window maxima are at least the sampled forces.
    let (fz, forces) = (j["fz_max"].as_array().unwrap(), j["forces"].as_array().unwrap());
    for (m, f) in fz.iter().zip(forces) {
        for c in 0..4 {
            assert!(m[c].as_f64().unwrap() >= f[3 * c + 2].as_f64().unwrap());
        }
    }
    let page = dir.join("trot.html");
    let (code, out, err) = crocus(&["view", s(&log), "--out", s(&page)]);
    assert_eq!(code, 0, "{out}{err}");
    let size = std::fs::metadata(&page).unwrap().len();
    assert!(size < 5_000_000, "{size} bytes");
    let html = std::fs::read_to_string(&page).unwrap();
    // Self-contained: nothing fetched.
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http") && !html.contains("<script src"));
    let data = page_data(&html);
    let run = &data["runs"][0];
    assert_eq!(run["kind"], "simulation");
    // Poses decimated to 200 per second (and the last sample), the normal
    // forces of the plot kept at 1 kHz.
    assert_eq!(run["t"].as_array().unwrap().len(), 601);
    assert_eq!(run["plot"]["t"].as_array().unwrap().len(), 3000);
    let bodies = run["robot"]["bodies"].as_array().unwrap().len();
    assert_eq!(bodies, 13, "the base and 12 leg bodies");
    assert_eq!(run["poses"][0].as_array().unwrap().len(), 7 * bodies);
    assert!(
        run["robot"]["sticks"].as_bool().unwrap(),
        "Solo12's URDF has no geometry"
    );
}

#[test]
fn two_experiment_logs_make_one_page() {
    let dir = temp("exp1");
    let (code, out, err) = crocus(&[
        "experiment",
        &repo("problems/experiments/noise_models.yaml"),
        "--out",
        s(&dir),
        "--logs",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let (a, b) = (
        dir.join("logs/ddp.json"),
        dir.join("logs/risk-contact-ral2021-minus7.5.json"),
    );
    assert!(a.is_file() && b.is_file(), "{out}");
    let page = dir.join("exp1.html");
    let (code, out, err) = crocus(&["view", s(&a), s(&b), "--layout", "side-by-side", "--out", s(&page)]);
    assert_eq!(code, 0, "{out}{err}");
    let data = page_data(&std::fs::read_to_string(&page).unwrap());
    assert_eq!(data["layout"], "side");
    assert_eq!(data["runs"].as_array().unwrap().len(), 2);
    assert_eq!(data["runs"][1]["label"], "Risk-Contact (ral2021, σ = -7.5)");
    // The block under the swinging foot is in the terrain.
    assert_eq!(data["runs"][0]["terrain"][0]["blocks"].as_array().unwrap().len(), 1);
    // Trot studies have no logs (a usage error, not silence).
    let (code, _, err) = crocus(&[
        "experiment",
        &repo("problems/experiments/trot_monte_carlo.yaml"),
        "--out",
        s(&dir),
        "--logs",
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("--logs is for the noise_models, jump and mpc experiments"),
        "{err}"
    );
}

#[test]
fn files_that_cannot_be_shown_give_messages_and_error_pages() {
    let dir = temp("errors");
    // Missing: a message, no page.
    let missing = dir.join("missing.json");
    let (code, _, err) = crocus(&["view", s(&missing)]);
    assert_eq!(code, 2);
    assert!(err.contains("missing.json: no such file"), "{err}");
    assert!(!dir.join("missing.html").exists());
    let cases: &[(&str, &str, &str)] = &[
        (
            "malformed.json",
            "{\n  \"xs\": [[1, 2],\n}",
            "malformed.json:3:1: not valid JSON",
        ),
        ("schema.json", "{\"hello\": 1}", "not a crocus solution or simulation"),
        ("array.json", "[1, 2]", "expected a JSON object"),
        (
            "ragged.json",
            r#"{"xs": [[0, 1], [0]], "us": [[0]], "K": [[[0, 0]]]}"#,
            "`xs[1]`: expected 2 numbers (like xs[0]), got 1",
        ),
        (
            "norobot.json",
            r#"{"xs": [[0, 1], [0, 1]], "us": [[0]], "K": [[[0, 0]]]}"#,
            "give the robot with --robot URDF",
        ),
        (
            "gone.json",
            r#"{"xs": [[0, 1], [0, 1]], "us": [[0]], "K": [[[0, 0]]], "robot": {"urdf": "/nonexistent/r.urdf", "base": "fixed"}}"#,
            "its robot's URDF /nonexistent/r.urdf does not exist",
        ),
        (
            "badsim.json",
            r#"{"kind": "simulation", "t": [0, 0.001], "q": [[0], [0]], "contacts": ["F"], "forces": [[0, 0, 1], [0, 0]]}"#,
            "`forces[1]`: expected 3 numbers",
        ),
    ];
    for (name, text, message) in cases {
        let file = dir.join(name);
        std::fs::write(&file, text).unwrap();
        let (code, _, err) = crocus(&["view", s(&file)]);
        assert_eq!(code, 1, "{name}: {err}");
        assert!(err.contains(message), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        // The page shows the same message.
        let html = std::fs::read_to_string(file.with_extension("html")).unwrap();
        let data = page_data(&html);
        assert!(data["error"].as_str().unwrap().contains(message), "{name}: {data}");
    }
    // The wrong state size for the robot.
    let file = dir.join("size.json");
    let urdf = repo("problems/robots/solo12.urdf");
    std::fs::write(
        &file,
        format!(r#"{{"xs": [[0, 1], [0, 1]], "us": [[0]], "K": [[[0, 0]]], "robot": {{"urdf": "{urdf}", "base": "free_flyer"}}}}"#),
    )
    .unwrap();
    let (code, _, err) = crocus(&["view", s(&file)]);
    assert_eq!(code, 1);
    assert!(err.contains("has nq = 19"), "{err}");
    // Usage errors.
    let (code, _, err) = crocus(&["view", s(&file), "--rate", "0"]);
    assert_eq!(code, 2);
    assert!(err.contains("--rate 0"), "{err}");
}

#[test]
fn simulate_refuses_what_it_cannot_play() {
    let dir = temp("simulate");
    let sim = dir.join("sim.json");
    std::fs::write(
        &sim,
        r#"{"kind": "simulation", "t": [0], "q": [[0]], "contacts": [], "forces": [[]]}"#,
    )
    .unwrap();
    let (code, _, err) = crocus(&["simulate", s(&sim)]);
    assert_eq!(code, 1);
    assert!(err.contains("this is a simulation already"), "{err}");
    let file = solve("problems/solo12/single_step.yaml", &dir);
    for (block, message) in [
        ("1,2,3", "five numbers x,y,sx,sy,h"),
        ("0,0,-1,1,1", "the sizes and height positive"),
        ("a,b,c,d,e", "five numbers"),
    ] {
        let (code, _, err) = crocus(&["simulate", s(&file), "--block", block]);
        assert_eq!(code, 1, "{block}");
        assert!(err.contains(message), "{block}: {err}");
    }
    // A block under the robot is in the log's terrain.
    let out = dir.join("blocked.json");
    let (code, o, err) = crocus(&[
        "simulate",
        s(&file),
        "--block",
        "0.5,0,0.1,0.1,0.02",
        "--out",
        s(&out),
        "--quiet",
    ]);
    assert!(code == 0 || code == 1, "{o}{err}");
    let j: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let block = &j["terrain"][0]["blocks"][0];
    assert_eq!(block["size"][2].as_f64().unwrap(), 0.02);
    assert!((block["center"][0].as_f64().unwrap() - 0.5).abs() < 1e-12);
}

#[test]
fn the_jump_logs_record_the_plate_that_appears_mid_flight() {
    let dir = temp("jump");
    let (code, out, err) = crocus(&[
        "experiment",
        &repo("problems/experiments/jump.yaml"),
        "--out",
        s(&dir),
        "--logs",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let log = dir.join("logs/ddp.json");
    let j: Value = serde_json::from_str(&std::fs::read_to_string(&log).unwrap()).unwrap();
    let terrain = j["terrain"].as_array().unwrap();
    assert_eq!(terrain.len(), 2, "flat, then with the plate: {terrain:?}");
    assert_eq!(terrain[0]["blocks"].as_array().unwrap().len(), 0);
    assert_eq!(terrain[1]["blocks"].as_array().unwrap().len(), 1);
    let (t0, t1) = (
        terrain[0]["from"].as_f64().unwrap(),
        terrain[1]["from"].as_f64().unwrap(),
    );
    assert!(t0 == 0.0 && t1 > 0.3, "the plate appears mid-flight, at {t1} s");
    // The page carries the same timeline.
    let page = dir.join("jump.html");
    let (code, out, err) = crocus(&["view", s(&log), "--out", s(&page)]);
    assert_eq!(code, 0, "{out}{err}");
    let data = page_data(&std::fs::read_to_string(&page).unwrap());
    assert_eq!(data["runs"][0]["terrain"], j["terrain"]);
}

#[test]
fn a_fixed_base_robot_without_contacts_hangs_above_its_floor() {
    let dir = temp("pendulum");
    let file = solve("problems/pendulum.yaml", &dir);
    let (code, out, err) = crocus(&["view", s(&file)]);
    assert_eq!(code, 0, "{out}{err}");
    let data = page_data(&std::fs::read_to_string(dir.join("solution.html")).unwrap());
    let run = &data["runs"][0];
    assert_eq!(run["robot"]["feet"].as_array().unwrap().len(), 0);
    // The pole hangs 0.5 m below the hinge at the start: the floor is lower.
    let floor = run["terrain"][0]["floor"].as_f64().unwrap();
    assert!(floor < -0.5 && floor > -0.6, "floor at {floor}");
    assert!((run["robot"]["extent"].as_f64().unwrap() - 0.5).abs() < 1e-9);
}

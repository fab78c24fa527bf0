//! The viewer in a real browser: headless Chromium (Debian's `chromium`;
//! `.ci/run` installs it) opens the page of the Solo12 trot, which must load
//! without a console message and draw the robot in different places at two
//! slider positions; the pages of files that cannot be shown must show the
//! error instead of a blank canvas.
//!
//! Opt-in, since it needs more than a Rust toolchain: `cargo test` reports it
//! as ignored; `cargo test --test app -- --ignored view_browser` runs it (CI
//! does). The browser is `$CROCUS_CHROMIUM`, else the first of `chromium`,
//! `chromium-browser`, `google-chrome` on the path. Asked for without one,
//! the test fails and says how to install it.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common;

fn crocus(args: &[&str]) -> (i32, String, String) {
    common::crocus_cli(args)
}

fn temp(name: &str) -> PathBuf {
    common::fresh_dir("browser", name)
}

fn browser() -> String {
    if let Ok(b) = std::env::var("CROCUS_CHROMIUM") {
        return b;
    }
    for b in ["chromium", "chromium-browser", "google-chrome"] {
        if Command::new(b)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
        {
            return b.to_string();
        }
    }
    panic!(
        "the viewer's browser test needs headless Chromium: install it (Debian/Ubuntu: `apt-get install chromium`) \
         or point CROCUS_CHROMIUM at a Chromium or Chrome binary"
    );
}

/// What Chromium printed to the console, and its output.
struct Visit {
    console: Vec<String>,
    stdout: String,
}

/// Opens `url` headless, with `extra` arguments (`--screenshot=…`, `--dump-dom`).
fn visit(url: &str, extra: &[&str]) -> Visit {
    let profile = temp(&format!("profile-{}", url.len() + extra.len()));
    let out = Command::new(browser())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            // WebGL on the CPU, without the deprecation warning of the implicit fallback.
            "--enable-unsafe-swiftshader",
            "--enable-logging=stderr",
            "--v=0",
            "--hide-scrollbars",
            "--window-size=1200,800",
            &format!("--user-data-dir={}", profile.display()),
        ])
        .args(extra)
        .arg(url)
        .output()
        .expect("chromium runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let console = stderr
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        // The software rasteriser's performance notes are not the page's.
        .filter(|l| !l.contains("GL Driver Message"))
        .map(str::to_string)
        .collect();
    Visit {
        console,
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
    }
}

fn url(page: &Path, fragment: &str) -> String {
    format!("file://{}#{fragment}", page.display())
}

/// The attribute `data-status` of the page's body.
fn status(dom: &str) -> String {
    let at = dom.find("<body").expect("a body");
    let tag = &dom[at..at + dom[at..].find('>').unwrap()];
    let key = "data-status=\"";
    let s = tag.find(key).map(|i| i + key.len()).expect("data-status");
    tag[s..s + tag[s..].find('"').unwrap()].to_string()
}

fn screenshot(page: &Path, fragment: &str, png: &Path) -> image::RgbaImage {
    let v = visit(&url(page, fragment), &[&format!("--screenshot={}", png.display())]);
    assert!(
        v.console.is_empty(),
        "console messages at #{fragment}: {:#?}",
        v.console
    );
    image::open(png).expect("a PNG screenshot").to_rgba8()
}

#[test]
#[ignore = "needs headless Chromium: cargo test --test app -- --ignored view_browser"]
fn the_trot_plays_in_a_browser_and_bad_files_show_their_error() {
    let dir = temp("trot");
    let problem = format!("{}/problems/solo12/trot.yaml", env!("CARGO_MANIFEST_DIR"));
    let (code, out, err) = crocus(&["solve", &problem, "--out", dir.to_str().unwrap(), "--quiet"]);
    assert_eq!(code, 0, "{out}{err}");
    let page = dir.join("trot.html");
    let solution = dir.join("solution.json");
    let (code, out, err) = crocus(&["view", solution.to_str().unwrap(), "--out", page.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");

    // Loaded, no console message, the player ready and no error shown.
    let v = visit(&url(&page, "t=0.1"), &["--dump-dom"]);
    assert!(v.console.is_empty(), "console messages: {:#?}", v.console);
    assert_eq!(status(&v.stdout), "ready", "{}", &v.stdout[..v.stdout.len().min(2000)]);
    assert!(v.stdout.contains("<div id=\"error\" hidden"), "the error box is hidden");
    assert!(v.stdout.contains("t = 0.100 s"), "the slider is at 0.1 s");

    // Two slider positions: the 3D view differs (the robot moved).
    let a = screenshot(&page, "t=0.1", &dir.join("a.png"));
    let b = screenshot(&page, "t=0.7", &dir.join("b.png"));
    assert_eq!(a.dimensions(), b.dimensions());
    let (w, h) = a.dimensions();
    assert!(w >= 1000 && h >= 700, "{w} × {h}");
    // The 3D view: below the header, above the controls.
    let mut changed = 0;
    let mut drawn = 0;
    for y in 60..460 {
        for x in 0..w {
            let (p, q) = (a.get_pixel(x, y), b.get_pixel(x, y));
            if p.0[..3].iter().zip(&q.0[..3]).any(|(u, v)| u.abs_diff(*v) > 24) {
                changed += 1;
            }
            // The robot's dark blue base, the legs' grey-blue: not floor grey.
            if u16::from(p.0[2]) > u16::from(p.0[0]) + 40 {
                drawn += 1;
            }
        }
    }
    assert!(drawn > 2_000, "the robot is drawn ({drawn} bluish pixels)");
    assert!(
        changed > 2_000,
        "the robot moved between 0.1 s and 0.7 s ({changed} pixels changed)"
    );
    // The same position twice draws the same picture.
    let c = screenshot(&page, "t=0.7", &dir.join("c.png"));
    let same = (60..460).all(|y| (0..w).all(|x| b.get_pixel(x, y) == c.get_pixel(x, y)));
    assert!(same, "the rendering of one time is deterministic");

    // A file with a wrong schema: the page says why.
    let wrong = dir.join("wrong.json");
    std::fs::write(&wrong, r#"{"hello": "world"}"#).unwrap();
    let (code, _, err) = crocus(&["view", wrong.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    let v = visit(&url(&wrong.with_extension("html"), ""), &["--dump-dom"]);
    assert!(v.console.is_empty(), "console messages: {:#?}", v.console);
    assert_eq!(status(&v.stdout), "error");
    assert!(v.stdout.contains("crocus view cannot show this file"), "{}", v.stdout);
    assert!(v.stdout.contains("not a crocus solution or simulation"), "{}", v.stdout);
    assert!(!v.stdout.contains("<div id=\"error\" hidden"), "the error box is shown");

    // Page data the player cannot draw (a pose of the wrong length): the
    // player's own check shows the error too.
    let broken = crocus::view::page_html(
        "broken",
        &serde_json::json!({"version": 1, "runs": [{
            "t": [0.0, 0.1], "poses": [[0, 0, 0, 0, 0, 0, 1], [0, 0]], "feet": [[], []],
            "robot": {"bodies": [{"body": 1, "shapes": []}], "feet": []},
            "forces": null, "gains": null, "terrain": [{"from": 0, "floor": 0, "blocks": []}]
        }], "error": null}),
    );
    let page = dir.join("broken.html");
    std::fs::write(&page, broken).unwrap();
    let v = visit(&url(&page, ""), &["--dump-dom"]);
    assert_eq!(status(&v.stdout), "error");
    assert!(
        v.stdout.contains("runs[0].poses[1]: expected 7 finite numbers"),
        "{}",
        v.stdout
    );
}

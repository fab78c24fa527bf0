//! The browser viewer (layer 12, on top of the report layer): one
//! self-contained HTML page that animates solutions and simulations, for
//! `crocus view`.
//!
//! The page is generated here from a template under version control
//! (`template/viewer.html`, `viewer.css`, `viewer.js`: hand-written WebGL,
//! no dependency, nothing fetched at view time), with the data inlined as
//! JSON. Forward kinematics runs here, with the same algorithms as the
//! solvers: the page receives each drawn body's world pose per sample (at
//! most `rate` per second; the page interpolates between them), the feet's
//! positions, the contact forces (simulations) or planned contact phases
//! (solutions), the impedance schedule `|Kp|`, `|Kd|` per knot and the
//! terrain. A file that cannot be shown gives an error, and a page that
//! shows that error instead of a blank canvas ([`error_page`]).

mod figure;
mod page;
mod run;

use std::path::{Path, PathBuf};

pub use figure::{Figure, Placed, Shape};
pub use page::{error_page, page_html};

use crate::dsl::RobotSource;
use crate::report::read::ReadError;

/// How two files are shown together.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// In one view, the second robot tinted.
    Overlay,
    /// Two views side by side, with one camera.
    SideBySide,
}

/// The settings of a page.
#[derive(Clone, Debug)]
pub struct ViewOptions {
    /// Two files: overlaid (default) or side by side.
    pub layout: Layout,
    /// The robot, instead of the one the files record.
    pub robot: Option<RobotSource>,
    /// The largest number of poses per second kept from a file (the page
    /// interpolates between them); 200 by default.
    pub rate: f64,
    /// The page's title (default: the files' labels).
    pub title: Option<String>,
}

impl Default for ViewOptions {
    fn default() -> Self {
        Self {
            layout: Layout::Overlay,
            robot: None,
            rate: 200.0,
            title: None,
        }
    }
}

/// A file that cannot be shown.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error("{file}: {message}")]
    Schema { file: PathBuf, message: String },
    #[error("{0}")]
    Usage(String),
}

/// A page and what its reader should know about it.
#[derive(Clone, Debug)]
pub struct Page {
    /// The HTML.
    pub html: String,
    /// Notes on what was assumed (shown in the page too): e.g. the knot
    /// times of an older solution file.
    pub notes: Vec<String>,
}

/// The page showing `files` (one, or two to compare).
pub fn page(files: &[PathBuf], options: &ViewOptions) -> Result<Page, ViewError> {
    if files.is_empty() || files.len() > 2 {
        return Err(ViewError::Usage(format!(
            "one file to show, or two to compare (got {})",
            files.len()
        )));
    }
    if !(options.rate.is_finite() && options.rate > 0.0) {
        return Err(ViewError::Usage(format!(
            "--rate {}: a positive number of poses per second",
            options.rate
        )));
    }
    let runs = files
        .iter()
        .map(|f| run::run(f, options.robot.as_ref(), options.rate))
        .collect::<Result<Vec<_>, _>>()?;
    let title = options.title.clone().unwrap_or_else(|| {
        let text = |r: &serde_json::Value, k: &str| r[k].as_str().unwrap_or("").to_string();
        let labels: Vec<String> = runs.iter().map(|r| text(r, "label")).collect();
        let problems: Vec<String> = runs.iter().map(|r| text(r, "problem")).collect();
        let same = problems.iter().all(|p| *p == problems[0]);
        if same && !problems[0].is_empty() {
            format!("{} — {}", problems[0], labels.join(" vs "))
        } else {
            runs.iter()
                .map(|r| match text(r, "problem") {
                    p if p.is_empty() => text(r, "label"),
                    p => format!("{p} — {}", text(r, "label")),
                })
                .collect::<Vec<_>>()
                .join(" vs ")
        }
    });
    let data = serde_json::json!({
        "version": 1,
        "title": title,
        "layout": match options.layout { Layout::Overlay => "overlay", Layout::SideBySide => "side" },
        "runs": runs,
        "error": null,
    });
    let notes = data["runs"]
        .as_array()
        .into_iter()
        .flatten()
        .flat_map(|r| r["notes"].as_array().cloned().unwrap_or_default())
        .filter_map(|n| n.as_str().map(str::to_string))
        .collect();
    Ok(Page {
        html: page_html(&title, &data),
        notes,
    })
}

/// The default page of `file`: `FILE.html` beside it (`solution.json` →
/// `solution.html`).
pub fn default_out(file: &Path) -> PathBuf {
    file.with_extension("html")
}

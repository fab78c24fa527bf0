//! `crocus view FILE [FILE2]`: writes the self-contained HTML page of a
//! solution or simulation (or of two, to compare).

use std::path::PathBuf;
use std::process::ExitCode;

use crocus::view::{self, ViewError, ViewOptions};

/// The command's arguments.
pub struct Args {
    pub files: Vec<PathBuf>,
    pub out: Option<PathBuf>,
    pub open: bool,
    pub options: ViewOptions,
}

/// Writes the page (an error page if a file cannot be shown, so that the
/// link never shows a blank canvas); the exit code.
pub fn run(args: &Args) -> ExitCode {
    let out = args.out.clone().unwrap_or_else(|| view::default_out(&args.files[0]));
    if let Some(missing) = args.files.iter().find(|f| !f.is_file()) {
        eprintln!(
            "error: {}: no such file (give a solution.json or a simulation log)",
            missing.display()
        );
        return ExitCode::from(2);
    }
    let (html, failure) = match view::page(&args.files, &args.options) {
        Ok(page) => {
            for n in &page.notes {
                eprintln!("note: {n}");
            }
            (page.html, None)
        }
        Err(e) => {
            let code = if matches!(e, ViewError::Usage(_)) { 2 } else { 1 };
            if code == 2 {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
            (view::error_page(&e.to_string()), Some(e))
        }
    };
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        if let Err(e) = std::fs::create_dir_all(dir) {
            eprintln!("error: cannot create {}: {e}", dir.display());
            return ExitCode::from(1);
        }
    }
    if let Err(e) = std::fs::write(&out, html.as_bytes()) {
        eprintln!("error: cannot write {}: {e}", out.display());
        return ExitCode::from(1);
    }
    if let Some(e) = failure {
        eprintln!("error: {e}");
        eprintln!("(wrote {}, which shows this error)", out.display());
        return ExitCode::from(1);
    }
    println!("wrote {} ({:.1} kB)", out.display(), html.len() as f64 / 1e3);
    if args.open {
        open(&out);
    }
    ExitCode::SUCCESS
}

/// Opens `page` in the desktop's browser; a note if there is none.
fn open(page: &std::path::Path) {
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else if cfg!(target_os = "windows") {
        "explorer"
    } else {
        "xdg-open"
    };
    match std::process::Command::new(opener).arg(page).spawn() {
        Ok(_) => {}
        Err(e) => eprintln!(
            "note: cannot open a browser ({opener}: {e}); open {} yourself",
            page.display()
        ),
    }
}

//! YAML sources of problem files. This is the only module that knows the
//! YAML crate (serde-saphyr: a memory-safe parser that reports source
//! positions); everything else sees [`Source`], [`Spanned`] and [`SpecError`].
//!
//! Syntax and type errors carry the line and column the parser reports;
//! semantic checks made later (an unknown frame, a negative weight) point at
//! the [`Spanned`] value they reject with [`Source::error_at`]. Errors render
//! as `file:line:column: message` followed by the offending line and a caret.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

/// A value with the line and column of the YAML node it came from.
pub use serde_saphyr::Spanned;

/// The text of a problem file and its path (for messages and relative paths).
#[derive(Clone, Debug)]
pub struct Source {
    path: PathBuf,
    text: String,
}

/// A line and column in a source (1-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Position {
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1 (characters).
    pub column: usize,
}

/// An error in a problem file, with its position when known.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub struct SpecError {
    /// The file (as given).
    pub file: String,
    /// Where, when the error can be placed.
    pub position: Option<Position>,
    /// What is wrong.
    pub message: String,
    /// The source line at `position` with a caret under the column.
    pub snippet: Option<String>,
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.position {
            Some(p) => write!(f, "{}:{}:{}: {}", self.file, p.line, p.column, self.message)?,
            None => write!(f, "{}: {}", self.file, self.message)?,
        }
        if let Some(s) = &self.snippet {
            write!(f, "\n{s}")?;
        }
        Ok(())
    }
}

impl Source {
    /// Reads `path`; a missing or unreadable file is a [`SpecError`] naming it.
    pub fn read(path: impl AsRef<Path>) -> Result<Self, SpecError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| SpecError {
            file: path.display().to_string(),
            position: None,
            message: format!("cannot read the file: {e}"),
            snippet: None,
        })?;
        Ok(Self {
            path: path.to_path_buf(),
            text,
        })
    }

    /// A source from text in memory; `path` names it in messages and anchors relative paths.
    pub fn from_text(path: impl Into<PathBuf>, text: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            text: text.into(),
        }
    }

    /// The path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// `relative` resolved against the directory of this file (absolute paths unchanged).
    pub fn resolve(&self, relative: &str) -> PathBuf {
        let p = Path::new(relative);
        if p.is_absolute() {
            return p.to_path_buf();
        }
        self.path.parent().unwrap_or(Path::new("")).join(p)
    }

    /// Deserialises the whole document into `T`.
    pub fn parse<T: DeserializeOwned>(&self) -> Result<T, SpecError> {
        serde_saphyr::from_str(&self.text).map_err(|e| {
            let position = e.location().and_then(|l| {
                let (line, column) = (l.line() as usize, l.column() as usize);
                (line > 0).then_some(Position {
                    line,
                    column: column.max(1),
                })
            });
            self.error(position, first_line(&e.to_string()))
        })
    }

    /// An error at the node of `value`.
    pub fn error_at<T>(&self, value: &Spanned<T>, message: impl Into<String>) -> SpecError {
        let l = value.referenced;
        let position = (l.line() > 0).then_some(Position {
            line: l.line() as usize,
            column: (l.column() as usize).max(1),
        });
        self.error(position, message.into())
    }

    /// An error at `position` (or for the whole file).
    pub fn error(&self, position: Option<Position>, message: impl Into<String>) -> SpecError {
        SpecError {
            file: self.path.display().to_string(),
            position,
            message: message.into(),
            snippet: position.and_then(|p| self.snippet(p)),
        }
    }

    /// The line at `p` with a caret under its column.
    fn snippet(&self, p: Position) -> Option<String> {
        let line = self.text.lines().nth(p.line.checked_sub(1)?)?;
        let number = p.line.to_string();
        let pad = " ".repeat(number.len());
        let caret = " ".repeat(p.column.saturating_sub(1).min(line.chars().count()));
        Some(format!("{pad} |\n{number} | {line}\n{pad} | {caret}^"))
    }
}

/// The parser's message without its own `error: line L column C:` prefix
/// and rendering (the position is reported separately).
fn first_line(message: &str) -> String {
    let mut line = message.lines().next().unwrap_or(message).trim();
    line = line.strip_prefix("error:").unwrap_or(line).trim_start();
    if let Some(rest) = line.strip_prefix("line ") {
        if let Some((_, after)) = rest.split_once(": ") {
            line = after;
        }
    }
    line.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Solver {
        kind: String,
        max_iter: usize,
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Doc {
        dt: f64,
        solver: Solver,
        frame: Spanned<String>,
    }

    fn parse(text: &str) -> Result<Doc, SpecError> {
        Source::from_text("p.yaml", text).parse()
    }

    #[test]
    fn valid_document_and_spans() {
        let d = parse("dt: 0.01\nsolver:\n  kind: fddp\n  max_iter: 10\nframe: FL_FOOT\n").unwrap();
        assert_eq!(d.solver.max_iter, 10);
        let src = Source::from_text("p.yaml", "");
        let e = Source::from_text(
            "p.yaml",
            "dt: 0.01\nsolver:\n  kind: fddp\n  max_iter: 10\nframe: FL_FOOT\n",
        )
        .error_at(&d.frame, "no frame named 'FL_FOOT'");
        assert_eq!(e.position, Some(Position { line: 5, column: 8 }));
        assert!(e.to_string().starts_with("p.yaml:5:8: no frame named 'FL_FOOT'"), "{e}");
        assert!(e.to_string().contains("5 | frame: FL_FOOT\n  |        ^"), "{e}");
        assert_eq!(src.resolve("robots/a.urdf"), Path::new("robots/a.urdf"));
        assert_eq!(
            Source::from_text("dir/p.yaml", "").resolve("a.urdf"),
            Path::new("dir/a.urdf")
        );
        assert_eq!(
            Source::from_text("dir/p.yaml", "").resolve("/x/a.urdf"),
            Path::new("/x/a.urdf")
        );
    }

    #[test]
    fn syntax_and_type_errors_have_positions() {
        let cases: [(&str, usize, usize, &str); 4] = [
            (
                "dt: 0.01\nsolver:\n  kind: fddp\n  max_iter: lots\nframe: a\n",
                4,
                13,
                "u64",
            ),
            (
                "dt: 0.01\nsolvr:\n  kind: fddp\n  max_iter: 3\nframe: a\n",
                2,
                1,
                "solvr",
            ),
            (
                "dt: 0.01\nsolver:\n  kind: fddp\nframe: a\n",
                3,
                3,
                "missing field `max_iter`",
            ),
            ("dt: 0.01\nsolver:\n  kind: fddp\n   max_iter: 3\nframe: a\n", 4, 0, ""),
        ];
        for (text, line, column, word) in cases {
            let e = parse(text).unwrap_err();
            let p = e.position.unwrap_or_else(|| panic!("no position for {text:?}: {e}"));
            assert_eq!(p.line, line, "{e}");
            if column > 0 {
                assert_eq!(p.column, column, "{e}");
            }
            assert!(e.message.contains(word), "{e}");
            assert!(e.snippet.is_some(), "{e}");
        }
        let e = Source::read("/no/such/file.yaml").unwrap_err();
        assert!(
            e.to_string().starts_with("/no/such/file.yaml: cannot read the file"),
            "{e}"
        );
    }

    /// Deleting or duplicating any character or line of a valid document
    /// gives a value or an error, never a panic; errors stay inside the text.
    #[test]
    fn mutations_never_panic() {
        let text = "dt: 0.01\nsolver:\n  kind: fddp\n  max_iter: 10\nframe: FL_FOOT\n";
        let chars: Vec<char> = text.chars().collect();
        let lines: Vec<&str> = text.lines().collect();
        let mut mutants = Vec::new();
        for i in 0..chars.len() {
            let mut c = chars.clone();
            c.remove(i);
            mutants.push(c.iter().collect::<String>());
            let mut c = chars.clone();
            c.insert(i, chars[i]);
            mutants.push(c.iter().collect::<String>());
        }
        for i in 0..lines.len() {
            let mut l = lines.clone();
            l.remove(i);
            mutants.push(l.join("\n"));
            let mut l = lines.clone();
            l.insert(i, lines[i]);
            mutants.push(l.join("\n"));
        }
        for m in &mutants {
            if let Err(e) = parse(m) {
                if let Some(p) = e.position {
                    assert!(p.line <= m.lines().count().max(1) + 1, "{e} for {m:?}");
                }
            }
        }
    }
}

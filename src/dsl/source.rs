//! YAML sources of problem files. This is the only module that knows the
//! YAML crate (serde-saphyr: a memory-safe parser that reports source
//! positions); everything else sees [`Source`], the position-carrying
//! [`Node`] tree and [`SpecError`].
//!
//! Syntax errors carry the line and column the parser reports; every later
//! check (a wrong type, an unknown frame, a negative weight) points at the
//! node it rejects ([`Source::error_at`]). Errors render as
//! `file:line:column: message` followed by the offending line and a caret.
//! Anchors, aliases and merge keys (`<<: *base`) are YAML's own and work;
//! duplicate keys are errors; `.inf` is accepted where bounds allow it.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::{Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_saphyr::{Location, Spanned};

use super::tree::{Key, Node, Pos, TreeError, Value};

/// The text of a problem file and its path (for messages and relative paths).
#[derive(Clone, Debug)]
pub struct Source {
    path: PathBuf,
    text: String,
    /// The directory relative paths are resolved against.
    base: PathBuf,
}

/// A line and column in a source (1-based).
pub type Position = Pos;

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
        Ok(Self::from_text(path, text))
    }

    /// A source from text in memory; `path` names it in messages and anchors relative paths.
    pub fn from_text(path: impl Into<PathBuf>, text: impl Into<String>) -> Self {
        let path = path.into();
        let base = path.parent().unwrap_or(Path::new("")).to_path_buf();
        Self {
            path,
            text: text.into(),
            base,
        }
    }

    /// The origin of a `problem!` written in `file` of the crate at
    /// `manifest_dir`: messages name the file, relative paths start at the
    /// crate's root.
    pub fn for_macro(manifest_dir: &str, file: &str) -> Self {
        Self {
            path: PathBuf::from(file),
            text: String::new(),
            base: PathBuf::from(manifest_dir),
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

    /// `relative` resolved against the directory of this file (or the crate
    /// root of a `problem!`); absolute paths unchanged.
    pub fn resolve(&self, relative: &str) -> PathBuf {
        let p = Path::new(relative);
        if p.is_absolute() {
            return p.to_path_buf();
        }
        self.base.join(p)
    }

    /// The document tree, with the position of every node. Syntax errors
    /// (bad indentation, unclosed brackets, duplicate keys, tabs) carry
    /// the parser's line and column.
    pub fn tree(&self) -> Result<Node, SpecError> {
        let mut options = serde_saphyr::Options::default();
        options.non_finite_float_policy = serde_saphyr::NonFiniteFloatPolicy::PassThrough;
        options.duplicate_keys = serde_saphyr::DuplicateKeyPolicy::Error;
        // YAML 1.2 booleans only: `on`, `no`, `y` are strings (frame names, axes).
        options.strict_booleans = true;
        let root: Spanned<YamlNode> = serde_saphyr::from_str_with_options(&self.text, options).map_err(|e| {
            let position = e
                .location()
                .and_then(|l| (l.line() > 0).then(|| Pos::new(l.line() as u32, (l.column() as u32).max(1))));
            let (position, message) = explain(&self.text, position, first_line(&e.to_string()));
            self.error(position, message)
        })?;
        let mut node = into_node(root);
        if matches!(node.value, Value::Null) {
            node.pos = Pos::new(1, 1);
        }
        Ok(node)
    }

    /// An error at `pos` (unknown positions give an error for the whole file).
    pub fn error_at(&self, pos: Pos, message: impl Into<String>) -> SpecError {
        self.error(pos.is_known().then_some(pos), message.into())
    }

    /// A tree error as an error of this file.
    pub fn tree_error(&self, e: TreeError) -> SpecError {
        self.error_at(e.pos, e.message)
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
        let line = self.text.lines().nth((p.line as usize).checked_sub(1)?)?;
        let number = p.line.to_string();
        let pad = " ".repeat(number.len());
        let caret = " ".repeat((p.column as usize).saturating_sub(1).min(line.chars().count()));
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

/// The parser's message made clearer where it is terse, and moved to the
/// cause where the parser notices a problem later than it is made: a tab
/// is reported where it is, an unclosed bracket where it opens, a
/// duplicate key with the line of its first occurrence.
fn explain(text: &str, pos: Option<Pos>, message: String) -> (Option<Pos>, String) {
    let Some(p) = pos else { return (pos, message) };
    if message.contains("tab") {
        // The parser reports the scalar before the tab, or the column after it.
        let first = text
            .lines()
            .enumerate()
            .skip(p.line as usize - 1)
            .take(2)
            .find_map(|(i, l)| {
                l.chars()
                    .position(|c| c == '\t')
                    .map(|c| Pos::new(i as u32 + 1, c as u32 + 1))
            });
        if let Some(t) = first {
            return (Some(t), "a tab character: YAML indents with spaces only".to_string());
        }
    }
    if let Some(rest) = message.strip_prefix("duplicate mapping key: ") {
        let key = rest.split(", set DuplicateKeyPolicy").next().unwrap_or(rest);
        let first = first_occurrence(text, p, key).map_or_else(String::new, |l| format!(" (first at line {l})"));
        return (pos, format!("the key '{key}' is given twice{first}"));
    }
    let bracket_error = message.starts_with("unclosed bracket") || message.starts_with("mismatched bracket");
    if let Some((open, at)) = unclosed_bracket(text, p).filter(|_| !bracket_error) {
        let (kind, close) = if open == '[' { ("list", ']') } else { ("mapping", '}') };
        let message = format!(
            "unclosed '{open}': this {kind} has no closing '{close}' (the parser stopped at line {}, column {}: {message})",
            p.line, p.column
        );
        return (Some(at), message);
    }
    let hint = if message.contains("did not find expected key") || message.contains("expected '-' indicator") {
        "; check the indentation of this line (the keys of a mapping, and the items of a list, line up)"
    } else if message.contains("mapping values are not allowed") {
        "; check the indentation of this line, or quote a value that contains ': '"
    } else {
        ""
    };
    (pos, format!("{message}{hint}"))
}

/// The line of the first `key:` of the block mapping that repeats it at `dup`
/// (same indentation, no shallower line between them).
fn first_occurrence(text: &str, dup: Pos, key: &str) -> Option<usize> {
    let lines: Vec<&str> = text.lines().collect();
    let line = lines.get((dup.line as usize).checked_sub(1)?)?;
    let indent = line.len() - line.trim_start_matches(' ').len();
    if line.trim_start().starts_with('{') || dup.column as usize != indent + 1 {
        return None; // a flow mapping: no line to give
    }
    for i in (0..dup.line as usize - 1).rev() {
        let l = lines[i];
        let t = l.trim_start_matches(' ');
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let d = l.len() - t.len();
        if d < indent {
            return None;
        }
        if d == indent && t.strip_prefix(key).is_some_and(|r| r.starts_with(':')) {
            return Some(i + 1);
        }
    }
    None
}

/// The innermost flow bracket opened before `before` and never closed in
/// `text`, if any: its character and position. An approximate scan of YAML's
/// flow syntax: brackets count where a node starts (and everywhere inside
/// flow collections); quoted scalars, comments and block scalars are skipped.
fn unclosed_bracket(text: &str, before: Pos) -> Option<(char, Pos)> {
    let mut stack: Vec<(char, Pos)> = Vec::new();
    let mut unclosed: Vec<(char, Pos)> = Vec::new();
    let mut node_start = true;
    let mut block_scalar: Option<usize> = None;
    let mut quote: Option<char> = None;
    for (i, line) in text.lines().enumerate() {
        let indent = line.len() - line.trim_start_matches(' ').len();
        if let Some(d) = block_scalar {
            if line.trim().is_empty() || indent > d {
                continue;
            }
            block_scalar = None;
        }
        if stack.is_empty() && quote.is_none() {
            node_start = true;
        }
        let chars: Vec<char> = line.chars().collect();
        let mut j = 0;
        while j < chars.len() {
            let c = chars[j];
            let pos = Pos::new(i as u32 + 1, j as u32 + 1);
            let next = chars.get(j + 1).copied();
            if let Some(q) = quote {
                if c == '\\' && q == '"' {
                    j += 1;
                } else if c == q && !(q == '\'' && next == Some('\'')) {
                    quote = None;
                    node_start = false;
                } else if c == q {
                    j += 1;
                }
                j += 1;
                continue;
            }
            let flow = !stack.is_empty();
            match c {
                ' ' | '\t' => {}
                '#' if j == 0 || chars[j - 1] == ' ' || chars[j - 1] == '\t' => break,
                '[' | '{' if node_start || flow => stack.push((c, pos)),
                ']' | '}' if flow => {
                    if let Some((open, at)) = stack.pop() {
                        if (open == '[') != (c == ']') {
                            unclosed.push((open, at));
                        }
                    }
                    node_start = false;
                }
                ',' if flow => node_start = true,
                ':' if next.is_none_or(|n| n == ' ' || (flow && ",]}".contains(n))) => node_start = true,
                '-' | '?' if node_start && !flow && next.is_none_or(|n| n == ' ') => {}
                '\'' | '"' if node_start => quote = Some(c),
                '|' | '>' if node_start && !flow => {
                    block_scalar = Some(indent);
                    break;
                }
                _ => node_start = false,
            }
            j += 1;
        }
    }
    unclosed.extend(stack);
    unclosed
        .into_iter()
        .filter(|(_, at)| *at < before)
        .max_by_key(|(_, at)| *at)
}

/// The parser's view of a node: what serde-saphyr hands to a visitor,
/// with the [`Spanned`] location of every child (keys included).
enum YamlNode {
    Null,
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(String),
    Seq(Vec<Spanned<YamlNode>>),
    Map(Vec<(Spanned<String>, Spanned<YamlNode>)>),
}

fn pos_of(l: &Location) -> Pos {
    if l.line() == 0 {
        Pos::default()
    } else {
        Pos::new(l.line() as u32, (l.column() as u32).max(1))
    }
}

fn into_node(s: Spanned<YamlNode>) -> Node {
    let pos = pos_of(&s.referenced);
    let value = match s.value {
        YamlNode::Null => Value::Null,
        YamlNode::Bool(b) => Value::Bool(b),
        YamlNode::Int(i) => Value::Int(i),
        YamlNode::Float(x) => Value::Float(x),
        YamlNode::Str(t) => Value::Str(t),
        YamlNode::Seq(items) => Value::Seq(items.into_iter().map(into_node).collect()),
        YamlNode::Map(entries) => Value::Map(
            entries
                .into_iter()
                .map(|(k, v)| {
                    let key = Key {
                        pos: pos_of(&k.referenced),
                        name: k.value,
                    };
                    (key, into_node(v))
                })
                .collect(),
        ),
    };
    Node::new(value, pos)
}

impl<'de> Deserialize<'de> for YamlNode {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = YamlNode;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a YAML value")
            }
            fn visit_unit<E>(self) -> Result<YamlNode, E> {
                Ok(YamlNode::Null)
            }
            fn visit_none<E>(self) -> Result<YamlNode, E> {
                Ok(YamlNode::Null)
            }
            fn visit_some<D2: Deserializer<'de>>(self, d: D2) -> Result<YamlNode, D2::Error> {
                YamlNode::deserialize(d)
            }
            fn visit_bool<E>(self, b: bool) -> Result<YamlNode, E> {
                Ok(YamlNode::Bool(b))
            }
            fn visit_i64<E>(self, i: i64) -> Result<YamlNode, E> {
                Ok(YamlNode::Int(i))
            }
            fn visit_u64<E>(self, u: u64) -> Result<YamlNode, E> {
                Ok(i64::try_from(u).map_or(YamlNode::Float(u as f64), YamlNode::Int))
            }
            fn visit_i128<E>(self, i: i128) -> Result<YamlNode, E> {
                Ok(i64::try_from(i).map_or(YamlNode::Float(i as f64), YamlNode::Int))
            }
            fn visit_u128<E>(self, u: u128) -> Result<YamlNode, E> {
                Ok(i64::try_from(u).map_or(YamlNode::Float(u as f64), YamlNode::Int))
            }
            fn visit_f64<E>(self, x: f64) -> Result<YamlNode, E> {
                Ok(YamlNode::Float(x))
            }
            fn visit_str<E>(self, s: &str) -> Result<YamlNode, E> {
                Ok(YamlNode::Str(s.to_string()))
            }
            fn visit_string<E>(self, s: String) -> Result<YamlNode, E> {
                Ok(YamlNode::Str(s))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<YamlNode, A::Error> {
                let mut items = Vec::new();
                while let Some(x) = a.next_element()? {
                    items.push(x);
                }
                Ok(YamlNode::Seq(items))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<YamlNode, A::Error> {
                let mut entries = Vec::new();
                while let Some(k) = a.next_key::<Spanned<String>>()? {
                    entries.push((k, a.next_value()?));
                }
                Ok(YamlNode::Map(entries))
            }
        }
        d.deserialize_any(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree(text: &str) -> Result<Node, SpecError> {
        Source::from_text("p.yaml", text).tree()
    }

    #[test]
    fn positions_of_keys_and_values() {
        let text = "dt: 0.01\nsolver:\n  kind: fddp\n  max_iter: 10\nframe: FL_FOOT\nw: [1, .inf]\n";
        let root = tree(text).unwrap();
        let Value::Map(entries) = &root.value else {
            panic!("not a map")
        };
        assert_eq!(entries[2].0.name, "frame");
        assert_eq!(entries[2].0.pos, Pos::new(5, 1));
        assert_eq!(entries[2].1.pos, Pos::new(5, 8));
        let Value::Seq(w) = &entries[3].1.value else {
            panic!("not a list")
        };
        assert!(matches!(w[1].value, Value::Float(x) if x == f64::INFINITY));
        let src = Source::from_text("p.yaml", text);
        let e = src.error_at(entries[2].1.pos, "no frame named 'FL_FOOT'");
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
    fn booleans_are_yaml_1_2() {
        let root = tree("a: true\nb: on\nc: y\nd: False\n").unwrap();
        let Value::Map(e) = &root.value else {
            panic!("not a map")
        };
        assert!(matches!(e[0].1.value, Value::Bool(true)));
        assert!(matches!(&e[1].1.value, Value::Str(s) if s == "on"));
        assert!(matches!(&e[2].1.value, Value::Str(s) if s == "y"));
        assert!(matches!(e[3].1.value, Value::Bool(false)));
    }

    #[test]
    fn anchors_and_merge_keys() {
        let root = tree("a: &w {x: 1}\nb: {<<: *w, y: 2}\n").unwrap();
        let Value::Map(entries) = &root.value else {
            panic!("not a map")
        };
        let Value::Map(b) = &entries[1].1.value else {
            panic!("not a map")
        };
        let keys: Vec<&str> = b.iter().map(|(k, _)| k.name.as_str()).collect();
        assert!(keys.contains(&"x") && keys.contains(&"y"), "{keys:?}");
    }

    #[test]
    fn syntax_errors_have_positions() {
        let cases: [(&str, u32, &str); 3] = [
            ("dt: 0.01\nsolver:\n  kind: fddp\n   max_iter: 3\n", 4, ""),
            ("a: 1\nb: 2\na: 3\n", 3, "the key 'a' is given twice (first at line 1)"),
            ("a: [1, 2\nb: 3\n", 1, "unclosed '['"),
        ];
        for (text, line, word) in cases {
            let e = tree(text).unwrap_err();
            let p = e.position.unwrap_or_else(|| panic!("no position for {text:?}: {e}"));
            assert_eq!(p.line, line, "{e}");
            assert!(e.message.contains(word), "{e}");
            assert!(e.snippet.is_some(), "{e}");
        }
        let e = Source::read("/no/such/file.yaml").unwrap_err();
        assert!(
            e.to_string().starts_with("/no/such/file.yaml: cannot read the file"),
            "{e}"
        );
    }

    /// The parser's terse messages, explained at their cause.
    #[test]
    fn syntax_errors_are_explained() {
        let cases: [(&str, (u32, u32), &str); 7] = [
            ("a: 1\n\tb: 2\n", (2, 1), "a tab character"),
            ("a:\n\tb: 2\n", (2, 1), "a tab character"),
            (
                "a: {x: 1\nb: 3\n",
                (1, 4),
                "unclosed '{': this mapping has no closing '}'",
            ),
            ("a: [1, 'x]'\n  , [2]\nb: 3\n", (1, 4), "unclosed '['"),
            (
                "x:\n  a: 1\n  b: 2\n  a: 3\n",
                (4, 3),
                "the key 'a' is given twice (first at line 2)",
            ),
            ("k: {a: 1, a: 2}\n", (1, 11), "the key 'a' is given twice"),
            ("a:\n  b: 1\n c: 2\n", (3, 2), "check the indentation"),
        ];
        for (text, (line, column), fragment) in cases {
            let e = tree(text).unwrap_err();
            assert_eq!(e.position, Some(Pos::new(line, column)), "{text:?}: {e}");
            assert!(e.message.contains(fragment), "{text:?}: {e}");
        }
        // Brackets inside plain and quoted scalars, comments and block scalars are text.
        for text in [
            "a: x[1\nb: [1, 2\n",
            "a: 'x[1'\nb: [1, 2\n",
            "a: 1 # [\nb: [1, 2\n",
            "a: |\n  [x\nb: [1, 2\n",
        ] {
            let e = tree(text).unwrap_err();
            let last = text.lines().count() as u32;
            assert_eq!(e.position, Some(Pos::new(last, 4)), "{text:?}: {e}");
        }
    }

    /// Deleting or duplicating any character or line of a valid document
    /// gives a tree or an error, never a panic; errors stay inside the text.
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
            if let Err(e) = tree(m) {
                if let Some(p) = e.position {
                    assert!(p.line as usize <= m.lines().count().max(1) + 1, "{e} for {m:?}");
                }
            }
        }
    }
}

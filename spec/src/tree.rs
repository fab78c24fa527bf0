//! The document tree every problem description is read from: scalars,
//! sequences and mappings, each with the position it came from.
//!
//! A YAML file becomes a tree in crocus's `dsl::source`; the `problem!`
//! macro builds the same tree from Rust tokens. [`crate::spec`] then reads
//! the typed specification from either, so both front ends accept exactly
//! the same language and report the same errors.

use std::fmt;

pub use crate::names::{closest, edit_distance, hint, hint_or_list, nearest, one_of};

/// A position in a source, 1-based; `line == 0` when unknown. In a
/// `problem!` macro the line and column are those of the Rust token.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Pos {
    /// Line, from 1 (0: unknown).
    pub line: u32,
    /// Column, from 1 (characters).
    pub column: u32,
}

impl Pos {
    /// A known position.
    pub fn new(line: u32, column: u32) -> Self {
        Self { line, column }
    }

    /// Whether the position is known.
    pub fn is_known(&self) -> bool {
        self.line > 0
    }
}

/// A node of the tree.
#[derive(Clone, Debug)]
pub struct Node {
    /// What the node holds.
    pub value: Value,
    /// Where it starts.
    pub pos: Pos,
}

/// The value of a node.
#[derive(Clone, Debug)]
pub enum Value {
    /// An empty value (`~`, `null`, or nothing).
    Null,
    /// `true` or `false`.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// A floating-point number (may be `.inf`; `.nan` is rejected when read).
    Float(f64),
    /// A string (quoted or plain).
    Str(String),
    /// A sequence.
    Seq(Vec<Node>),
    /// A mapping with string keys, in source order.
    Map(Vec<(Key, Node)>),
}

/// A mapping key.
#[derive(Clone, Debug)]
pub struct Key {
    /// The key.
    pub name: String,
    /// Where it is.
    pub pos: Pos,
}

impl Key {
    /// A key.
    pub fn new(name: impl Into<String>, pos: Pos) -> Self {
        Self { name: name.into(), pos }
    }
}

/// An error at a position of the tree.
#[derive(Clone, Debug, PartialEq)]
pub struct TreeError {
    /// Where.
    pub pos: Pos,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for TreeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.pos.is_known() {
            write!(f, "{}:{}: {}", self.pos.line, self.pos.column, self.message)
        } else {
            f.write_str(&self.message)
        }
    }
}

/// What the whole document is called in messages. Keys read from it are
/// named by themselves (`dt`, not `the problem.dt`).
pub const ROOT: &str = "the problem";

/// Results of reading the tree.
pub type Read<T> = Result<T, TreeError>;

/// An error at `pos`.
pub fn error<T>(pos: Pos, message: impl Into<String>) -> Read<T> {
    Err(TreeError {
        pos,
        message: message.into(),
    })
}

/// A value with the position of the node it was read from. Equality and
/// hashing ignore the position, so that two specifications written in
/// different places compare equal when they say the same thing.
#[derive(Clone, Debug, Default)]
pub struct At<T> {
    /// The value.
    pub value: T,
    /// Where it was written.
    pub pos: Pos,
}

impl<T: PartialEq> PartialEq for At<T> {
    fn eq(&self, other: &Self) -> bool {
        self.value == other.value
    }
}

impl<T> At<T> {
    /// `value` at `pos`.
    pub fn new(value: T, pos: Pos) -> Self {
        Self { value, pos }
    }

    /// `value` at no known position (a default).
    pub fn unplaced(value: T) -> Self {
        Self {
            value,
            pos: Pos::default(),
        }
    }

    /// An error at this value.
    pub fn error<U>(&self, message: impl Into<String>) -> Read<U> {
        error(self.pos, message)
    }
}

impl Node {
    /// A node.
    pub fn new(value: Value, pos: Pos) -> Self {
        Self { value, pos }
    }

    /// "a number", "a mapping", … for messages.
    pub fn kind(&self) -> &'static str {
        match self.value {
            Value::Null => "nothing",
            Value::Bool(_) => "a boolean",
            Value::Int(_) | Value::Float(_) => "a number",
            Value::Str(_) => "a string",
            Value::Seq(_) => "a list",
            Value::Map(_) => "a mapping",
        }
    }

    fn expected<T>(&self, what: &str, expected: &str) -> Read<T> {
        let found = match &self.value {
            Value::Str(s) => format!("the string '{s}'"),
            Value::Int(i) => format!("the number {i}"),
            Value::Float(x) => format!("the number {x}"),
            Value::Bool(b) => format!("`{b}`"),
            _ => self.kind().to_string(),
        };
        error(self.pos, format!("{what}: expected {expected}, found {found}"))
    }

    /// A finite number.
    pub fn f64(&self, what: &str) -> Read<At<f64>> {
        let x = self.number(what)?;
        if !x.value.is_finite() {
            return error(self.pos, format!("{what}: {} is not a finite number", x.value));
        }
        Ok(x)
    }

    /// A number, possibly infinite (bounds), never NaN.
    pub fn number(&self, what: &str) -> Read<At<f64>> {
        let x = match self.value {
            Value::Int(i) => i as f64,
            Value::Float(x) => x,
            _ => return self.expected(what, "a number"),
        };
        if x.is_nan() {
            return error(self.pos, format!("{what}: NaN is not a number"));
        }
        Ok(At::new(x, self.pos))
    }

    /// A finite number ≥ 0.
    pub fn non_negative(&self, what: &str) -> Read<At<f64>> {
        let x = self.f64(what)?;
        if x.value < 0.0 {
            return error(self.pos, format!("{what}: {} is negative; it must be ≥ 0", x.value));
        }
        Ok(x)
    }

    /// A finite number > 0.
    pub fn positive(&self, what: &str) -> Read<At<f64>> {
        let x = self.f64(what)?;
        if x.value <= 0.0 {
            return error(self.pos, format!("{what}: {} must be positive", x.value));
        }
        Ok(x)
    }

    /// A non-negative integer.
    pub fn count(&self, what: &str) -> Read<At<usize>> {
        match self.value {
            Value::Int(i) if i >= 0 => Ok(At::new(i as usize, self.pos)),
            Value::Int(i) => error(self.pos, format!("{what}: {i} is negative; expected a count ≥ 0")),
            Value::Float(x) if x.fract() == 0.0 && (0.0..1e15).contains(&x) => Ok(At::new(x as usize, self.pos)),
            _ => self.expected(what, "a whole number"),
        }
    }

    /// A positive integer.
    pub fn positive_count(&self, what: &str) -> Read<At<usize>> {
        let n = self.count(what)?;
        if n.value == 0 {
            return error(self.pos, format!("{what}: must be at least 1, found 0"));
        }
        Ok(n)
    }

    /// `true` or `false`.
    pub fn bool(&self, what: &str) -> Read<At<bool>> {
        match self.value {
            Value::Bool(b) => Ok(At::new(b, self.pos)),
            _ => self.expected(what, "true or false"),
        }
    }

    /// A string (a number is not a string).
    pub fn string(&self, what: &str) -> Read<At<String>> {
        match &self.value {
            Value::Str(s) if !s.is_empty() => Ok(At::new(s.clone(), self.pos)),
            Value::Str(_) => error(self.pos, format!("{what}: the string is empty")),
            _ => self.expected(what, "a string"),
        }
    }

    /// One of `words`, with a "did you mean" for near misses.
    pub fn word(&self, what: &str, words: &[&str]) -> Read<At<String>> {
        let s = match &self.value {
            Value::Str(s) => s,
            _ => return self.expected(what, &one_of(words)),
        };
        if words.contains(&s.as_str()) {
            return Ok(At::new(s.clone(), self.pos));
        }
        error(self.pos, format!("{what}: unknown value '{s}'{}", hint(s, words)))
    }

    /// The items of a list.
    pub fn seq(&self, what: &str) -> Read<&[Node]> {
        match &self.value {
            Value::Seq(items) => Ok(items),
            _ => self.expected(what, "a list"),
        }
    }

    /// Whether the node is a list.
    pub fn is_seq(&self) -> bool {
        matches!(self.value, Value::Seq(_))
    }

    /// Whether the node is a string.
    pub fn is_str(&self) -> bool {
        matches!(self.value, Value::Str(_))
    }

    /// Whether the node is a mapping.
    pub fn is_map(&self) -> bool {
        matches!(self.value, Value::Map(_))
    }

    /// A list of finite numbers.
    pub fn vector(&self, what: &str) -> Read<At<Vec<f64>>> {
        self.numbers(what, true)
    }

    /// A matrix: a list of rows of finite numbers, all of one length.
    pub fn rows(&self, what: &str) -> Read<At<Vec<Vec<f64>>>> {
        let items = self.seq(what)?;
        let mut m: Vec<Vec<f64>> = Vec::with_capacity(items.len());
        for (i, r) in items.iter().enumerate() {
            let v = r.vector(&format!("{what}[{i}]"))?;
            if let Some(first) = m.first() {
                if v.value.len() != first.len() {
                    return v.error(format!(
                        "{what}[{i}]: {} numbers, but row 0 has {}",
                        v.value.len(),
                        first.len()
                    ));
                }
            }
            m.push(v.value);
        }
        Ok(At::new(m, self.pos))
    }

    /// A list of numbers, infinities allowed (bounds).
    pub fn bounds(&self, what: &str) -> Read<At<Vec<f64>>> {
        self.numbers(what, false)
    }

    fn numbers(&self, what: &str, finite: bool) -> Read<At<Vec<f64>>> {
        let items = self.seq(what)?;
        let mut v = Vec::with_capacity(items.len());
        for (i, n) in items.iter().enumerate() {
            let w = format!("{what}[{i}]");
            v.push(if finite { n.f64(&w)? } else { n.number(&w)? }.value);
        }
        Ok(At::new(v, self.pos))
    }

    /// A list of exactly `n` finite numbers.
    pub fn fixed<const N: usize>(&self, what: &str) -> Read<At<[f64; N]>> {
        let v = self.vector(what)?;
        let len = v.value.len();
        match <[f64; N]>::try_from(v.value) {
            Ok(a) => Ok(At::new(a, self.pos)),
            Err(_) => error(self.pos, format!("{what}: expected {N} numbers, found {len}")),
        }
    }

    /// The entries of a mapping whose keys must be among `known` (an
    /// unknown key is an error at the key, with a "did you mean").
    pub fn fields<'a>(&'a self, what: &str, known: &[&'static str]) -> Read<Fields<'a>> {
        let entries = match &self.value {
            Value::Map(e) => e,
            _ => return self.expected(what, "a mapping"),
        };
        for (i, (k, _)) in entries.iter().enumerate() {
            if !known.contains(&k.name.as_str()) {
                return error(
                    k.pos,
                    format!("{what}: unknown key '{}'{}", k.name, hint_or_list(&k.name, known)),
                );
            }
            if entries[..i].iter().any(|(j, _)| j.name == k.name) {
                return error(k.pos, format!("{what}: the key '{}' is given twice", k.name));
            }
        }
        Ok(Fields {
            what: what.to_string(),
            pos: self.pos,
            entries,
        })
    }

    /// The entries of a mapping with arbitrary (user-chosen) keys.
    pub fn entries(&self, what: &str) -> Read<&[(Key, Node)]> {
        match &self.value {
            Value::Map(e) => {
                for (i, (k, _)) in e.iter().enumerate() {
                    if e[..i].iter().any(|(j, _)| j.name == k.name) {
                        return error(k.pos, format!("{what}: the key '{}' is given twice", k.name));
                    }
                }
                Ok(e)
            }
            _ => self.expected(what, "a mapping"),
        }
    }
}

/// The entries of a mapping being read (see [`Node::fields`]).
pub struct Fields<'a> {
    what: String,
    pos: Pos,
    entries: &'a [(Key, Node)],
}

impl<'a> Fields<'a> {
    /// What the mapping is (for messages).
    pub fn what(&self) -> &str {
        &self.what
    }

    /// Where the mapping is.
    pub fn pos(&self) -> Pos {
        self.pos
    }

    /// The value of `key`, if given.
    pub fn get(&self, key: &str) -> Option<&'a Node> {
        self.entries.iter().find(|(k, _)| k.name == key).map(|(_, n)| n)
    }

    /// Whether `key` is given.
    pub fn has(&self, key: &str) -> bool {
        self.get(key).is_some()
    }

    /// The value of a required `key`.
    pub fn req(&self, key: &str) -> Read<&'a Node> {
        self.get(key).ok_or_else(|| TreeError {
            pos: self.pos,
            message: format!("{}: the key '{key}' is missing", self.what),
        })
    }

    /// `"what.key"` for messages about the value of `key` (`"key"` at the
    /// top level, [`ROOT`]).
    pub fn name(&self, key: &str) -> String {
        if self.what == ROOT {
            key.to_string()
        } else {
            format!("{}.{key}", self.what)
        }
    }

    /// Reads `key` with `f` when given.
    pub fn opt<T>(&self, key: &str, f: impl FnOnce(&'a Node, &str) -> Read<T>) -> Read<Option<T>> {
        match self.get(key) {
            None => Ok(None),
            Some(n) => f(n, &self.name(key)).map(Some),
        }
    }

    /// Reads the required `key` with `f`.
    pub fn with<T>(&self, key: &str, f: impl FnOnce(&'a Node, &str) -> Read<T>) -> Read<T> {
        let n = self.req(key)?;
        f(n, &self.name(key))
    }

    /// At most one of `keys` may be given: an error at the second one.
    pub fn exclusive(&self, keys: &[&str]) -> Read<()> {
        let given: Vec<&Key> = self
            .entries
            .iter()
            .filter(|(k, _)| keys.contains(&k.name.as_str()))
            .map(|(k, _)| k)
            .collect();
        if given.len() > 1 {
            return error(
                given[1].pos,
                format!(
                    "{}: '{}' and '{}' cannot be given together",
                    self.what, given[0].name, given[1].name
                ),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn n(value: Value) -> Node {
        Node::new(value, Pos::new(3, 4))
    }

    #[test]
    fn scalars_and_their_errors() {
        assert_eq!(n(Value::Int(3)).f64("dt").unwrap().value, 3.0);
        let e = n(Value::Str("x".into())).f64("dt").unwrap_err();
        assert_eq!(e.message, "dt: expected a number, found the string 'x'");
        assert_eq!(e.pos, Pos::new(3, 4));
        assert!(n(Value::Float(f64::INFINITY)).f64("w").is_err());
        assert!(n(Value::Float(f64::INFINITY)).number("ub").is_ok());
        assert!(n(Value::Float(f64::NAN)).number("ub").is_err());
        assert!(n(Value::Float(-1.0))
            .non_negative("w")
            .unwrap_err()
            .message
            .contains("negative"));
        assert!(n(Value::Int(-2)).count("knots").is_err());
        assert_eq!(n(Value::Float(4.0)).count("knots").unwrap().value, 4);
        assert!(n(Value::Float(4.5)).count("knots").is_err());
        assert!(n(Value::Int(0)).positive_count("knots").is_err());
        let e = n(Value::Str("fdp".into())).word("kind", &["ddp", "fddp"]).unwrap_err();
        assert!(e.message.contains("did you mean 'ddp'?"), "{}", e.message);
    }

    #[test]
    fn mappings() {
        let map = n(Value::Map(vec![
            (
                Key {
                    name: "knots".into(),
                    pos: Pos::new(1, 1),
                },
                n(Value::Int(3)),
            ),
            (
                Key {
                    name: "cost".into(),
                    pos: Pos::new(2, 1),
                },
                n(Value::Null),
            ),
        ]));
        let e = map.fields("phase", &["knots", "costs"]).err().unwrap();
        assert_eq!(e.pos, Pos::new(2, 1));
        assert_eq!(e.message, "phase: unknown key 'cost'; did you mean 'costs'?");
        let f = map.fields("phase", &["knots", "cost", "x"]).unwrap();
        assert_eq!(f.with("knots", |n, w| n.count(w)).unwrap().value, 3);
        assert!(f.req("x").unwrap_err().message.contains("the key 'x' is missing"));
        assert!(f.exclusive(&["knots", "cost"]).is_err());
        assert_eq!(f.name("knots"), "phase.knots");
        let root = map.fields(ROOT, &["knots", "cost"]).unwrap();
        assert_eq!(root.name("knots"), "knots");
        assert_eq!(closest("fl_foot", &["FL_FOOT", "FR_FOOT"]), Some("FL_FOOT"));
        assert_eq!(closest("banana", &["FL_FOOT"]), None);
        assert_eq!(nearest("unicycel", ["cartpole", "unicycle"], 3), Some("unicycle"));
        assert_eq!(nearest("fl_foot", ["FL_FOOT"], 3), None);
        assert_eq!(one_of(&["a", "b", "c"]), "one of 'a', 'b' or 'c'");
    }

    #[test]
    fn at_ignores_positions_in_equality() {
        assert_eq!(At::new(1.0, Pos::new(1, 1)), At::new(1.0, Pos::new(9, 9)));
        assert_ne!(At::new(1.0, Pos::new(1, 1)), At::new(2.0, Pos::new(1, 1)));
    }
}

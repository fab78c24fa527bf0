//! The `problem!` macro of crocus: a problem description written as Rust
//! tokens, in the problem language of crocus's YAML files (flow style),
//! checked at compile time. Use it through `crocus::problem!`; the book's
//! chapter *The problem! macro* describes it.
//!
//! The macro reads its tokens into the same position-carrying tree the YAML
//! reader produces (`crocus_spec::tree`, also `crocus::dsl::tree`), every
//! node at the line and column of its token, and reads the specification
//! from it with the schema code the YAML reader uses (`crocus_spec::spec`):
//! a problem that compiles is one the YAML reader would accept,
//! and an error is a compile error at the offending token. The expansion
//! constructs the tree and hands it to `crocus::dsl::Document::from_macro`.
//!
//! Its one dependency is crocus-spec (itself without dependencies); it
//! reads `proc_macro` tokens directly.

#![forbid(unsafe_code)]

use crocus_spec::{spec, tree};

mod scalar;

use std::collections::HashMap;
use std::fmt::Write;

use proc_macro::{token_stream, Delimiter, Group, Ident, Literal, Punct, Spacing, Span, TokenStream, TokenTree};

use tree::{Key, Node, Pos, Value};

/// A problem description in crocus's problem language, written as Rust
/// tokens; see `crocus::problem!`.
#[proc_macro]
pub fn problem(input: TokenStream) -> TokenStream {
    let mut reader = Reader::default();
    let root = match reader.document(input) {
        Ok(root) => root,
        Err((span, message)) => return compile_error((span, span), &message),
    };
    match spec::Spec::from_tree(&root) {
        Ok(_) => expansion(&root),
        Err(e) => compile_error(reader.span_at(e.pos), &e.message),
    }
}

/// A syntax or schema error: where and what.
type Parse<T> = Result<T, (Span, String)>;

/// How deep lists and mappings may nest.
const MAX_DEPTH: usize = 64;

/// Reads tokens into a tree, remembering the tokens (first and last) of
/// the value at each position, so that an error at a position can be
/// reported at its tokens.
#[derive(Default)]
struct Reader {
    spans: HashMap<Pos, (Span, Span)>,
}

/// The tokens of a group being read, and where its end is (for "expected
/// … after" errors).
struct Tokens {
    iter: token_stream::IntoIter,
    end: Span,
}

impl Tokens {
    fn new(stream: TokenStream, end: Span) -> Self {
        Self {
            iter: stream.into_iter(),
            end,
        }
    }

    fn next(&mut self) -> Option<TokenTree> {
        self.iter.next()
    }
}

impl Reader {
    /// The position of the token at `span` (1-based line and column), remembered.
    fn pos(&mut self, span: Span) -> Pos {
        self.place(span, span)
    }

    /// The position of a value from the token at `start` to the one at
    /// `end` (`-1`, `.inf`), remembered.
    fn place(&mut self, start: Span, end: Span) -> Pos {
        let clamp = |x: usize| u32::try_from(x).unwrap_or(u32::MAX);
        let pos = Pos::new(clamp(start.line()), clamp(start.column()));
        self.spans.entry(pos).or_insert((start, end));
        pos
    }

    /// The tokens at `pos`, or the whole macro call.
    fn span_at(&self, pos: Pos) -> (Span, Span) {
        self.spans
            .get(&pos)
            .copied()
            .unwrap_or_else(|| (Span::call_site(), Span::call_site()))
    }

    /// The macro's body: the top-level mapping, placed at the macro call
    /// (errors about the whole problem, like a missing `x0`, point there).
    fn document(&mut self, input: TokenStream) -> Parse<Node> {
        let call = Span::call_site();
        let pos = self.pos(call);
        let entries = self.mapping(Tokens::new(input, call), 0)?;
        Ok(Node::new(Value::Map(entries), pos))
    }

    /// `key: value, …` (a trailing comma allowed).
    fn mapping(&mut self, mut t: Tokens, depth: usize) -> Parse<Vec<(Key, Node)>> {
        let mut entries = Vec::new();
        while let Some(tt) = t.next() {
            let key = self.key(tt)?;
            match t.next() {
                Some(TokenTree::Punct(p)) if p.as_char() == ':' => {}
                Some(other) => {
                    return Err((
                        other.span(),
                        format!("expected `:` after the key `{}`, found {}", key.name, describe(&other)),
                    ))
                }
                None => return Err((t.end, format!("expected `:` and a value after the key `{}`", key.name))),
            }
            let Some(tt) = t.next() else {
                return Err((t.end, format!("expected a value after `{}:`", key.name)));
            };
            let (value, word) = self.value(tt, &mut t, depth)?;
            let after = format!("the value of `{}`", key.name);
            entries.push((key, value));
            separator(&mut t, &after, word)?;
        }
        Ok(entries)
    }

    /// `value, …` (a trailing comma allowed).
    fn sequence(&mut self, mut t: Tokens, depth: usize) -> Parse<Vec<Node>> {
        let mut items = Vec::new();
        while let Some(tt) = t.next() {
            let (value, word) = self.value(tt, &mut t, depth)?;
            items.push(value);
            separator(&mut t, "a list item", word)?;
        }
        Ok(items)
    }

    /// A key: a name (keywords included; `r#` stripped) or a string literal.
    fn key(&mut self, tt: TokenTree) -> Parse<Key> {
        let name = match &tt {
            TokenTree::Ident(i) => {
                let s = i.to_string();
                s.strip_prefix("r#").map(str::to_string).unwrap_or(s)
            }
            TokenTree::Literal(l) => match scalar::string(&l.to_string()) {
                Ok(Some(s)) => s,
                Ok(None) => return Err((l.span(), format!("expected a key (a name or a string), found `{l}`"))),
                Err(m) => return Err((l.span(), m)),
            },
            TokenTree::Punct(p) if p.as_char() == '#' => {
                return Err((
                    p.span(),
                    "expected a key, found `#`; write comments with `//`, not `///`".to_string(),
                ))
            }
            other => {
                return Err((
                    other.span(),
                    format!("expected a key (a name or a string), found {}", describe(other)),
                ))
            }
        };
        Ok(Key::new(name, self.pos(tt.span())))
    }

    /// A value starting with `tt`; the flag says whether it is a bare word
    /// (for the hint to quote strings with punctuation).
    fn value(&mut self, tt: TokenTree, t: &mut Tokens, depth: usize) -> Parse<(Node, bool)> {
        let span = tt.span();
        let (value, end, word) = match tt {
            TokenTree::Group(g) => return self.group(g, depth),
            TokenTree::Ident(i) => {
                let (value, word) = word_value(&i);
                (value, span, word)
            }
            TokenTree::Literal(l) => (literal_value(&l)?, span, false),
            TokenTree::Punct(p) => {
                let (value, end) = punct_value(&p, t)?;
                (value, end, false)
            }
        };
        Ok((Node::new(value, self.place(span, end)), word))
    }

    /// `{…}`, `[…]`, or the invisible group of a `macro_rules!` fragment.
    fn group(&mut self, g: Group, depth: usize) -> Parse<(Node, bool)> {
        let span = g.span();
        if depth >= MAX_DEPTH {
            return Err((span, "lists and mappings are nested too deeply".to_string()));
        }
        let inner = Tokens::new(g.stream(), g.span_close());
        let value = match g.delimiter() {
            Delimiter::Brace => Value::Map(self.mapping(inner, depth + 1)?),
            Delimiter::Bracket => Value::Seq(self.sequence(inner, depth + 1)?),
            Delimiter::Parenthesis => {
                return Err((
                    span,
                    "parentheses have no meaning here: write lists as `[a, b]` and mappings as `{key: value}`"
                        .to_string(),
                ))
            }
            Delimiter::None => return self.single(g, depth + 1),
        };
        Ok((Node::new(value, self.pos(span)), false))
    }

    /// The one value inside an invisible group.
    fn single(&mut self, g: Group, depth: usize) -> Parse<(Node, bool)> {
        let mut inner = Tokens::new(g.stream(), g.span());
        let Some(first) = inner.next() else {
            return Err((g.span(), "expected a value".to_string()));
        };
        let value = self.value(first, &mut inner, depth)?;
        match inner.next() {
            None => Ok(value),
            Some(extra) => Err((extra.span(), format!("unexpected {} after the value", describe(&extra)))),
        }
    }
}

/// A bare word: a boolean, null, `inf` or a string (raw identifiers are
/// always strings); the flag says whether it is a string.
fn word_value(i: &Ident) -> (Value, bool) {
    let s = i.to_string();
    match s.strip_prefix("r#") {
        Some(raw) => (Value::Str(raw.to_string()), false),
        None => {
            let v = scalar::ident(&s);
            let word = matches!(v, Value::Str(_));
            (v, word)
        }
    }
}

/// A string or number literal.
fn literal_value(l: &Literal) -> Parse<Value> {
    let text = l.to_string();
    match scalar::string(&text) {
        Ok(Some(s)) => Ok(Value::Str(s)),
        Ok(None) => scalar::number(&text, false).map_err(|m| (l.span(), m)),
        Err(m) => Err((l.span(), m)),
    }
}

/// A value starting with punctuation: `~`, `-1`, `-inf`, `.inf`, `-.inf`;
/// with the span of its last token.
fn punct_value(p: &Punct, t: &mut Tokens) -> Parse<(Value, Span)> {
    let span = p.span();
    match p.as_char() {
        '~' => Ok((Value::Null, span)),
        '-' => match t.next() {
            Some(TokenTree::Literal(l)) if matches!(scalar::string(&l.to_string()), Ok(None)) => {
                let value = scalar::number(&l.to_string(), true).map_err(|m| (l.span(), m))?;
                Ok((value, l.span()))
            }
            Some(TokenTree::Ident(i)) if i.to_string() == "inf" => Ok((Value::Float(f64::NEG_INFINITY), i.span())),
            Some(TokenTree::Punct(d)) if d.as_char() == '.' => {
                let (x, last) = dotted(d.span(), t)?;
                Ok((Value::Float(-x), last))
            }
            Some(other) => Err((
                other.span(),
                format!("expected a number after `-`, found {}", describe(&other)),
            )),
            None => Err((span, "expected a number after `-`".to_string())),
        },
        '.' => {
            let (x, last) = dotted(span, t)?;
            Ok((Value::Float(x), last))
        }
        _ => Err((span, format!("expected a value, found `{p}`"))),
    }
}

/// After a `.`: `inf` or `nan` (YAML's `.inf`, `.nan`), and the word's span.
fn dotted(dot: Span, t: &mut Tokens) -> Parse<(f64, Span)> {
    match t.next() {
        Some(TokenTree::Ident(i)) => scalar::dotted(&i.to_string())
            .map(|x| (x, i.span()))
            .ok_or_else(|| (dot, format!("expected a value, found `.{i}`; did you mean `.inf`?"))),
        Some(TokenTree::Literal(l)) => Err((dot, format!("expected a value, found `.{l}`; write `0.{l}`"))),
        _ => Err((dot, "expected a value, found `.`".to_string())),
    }
}

/// The `,` between entries or items, or the end of the group.
fn separator(t: &mut Tokens, after: &str, word: bool) -> Parse<()> {
    match t.next() {
        None => Ok(()),
        Some(TokenTree::Punct(p)) if p.as_char() == ',' => Ok(()),
        Some(other) => {
            let hint = if word {
                "; write strings with spaces or punctuation in quotes (\"…\")"
            } else {
                ""
            };
            Err((
                other.span(),
                format!("expected `,` after {after}, found {}{hint}", describe(&other)),
            ))
        }
    }
}

/// A token, for messages.
fn describe(tt: &TokenTree) -> String {
    match tt {
        TokenTree::Group(g) => match g.delimiter() {
            Delimiter::Brace => "`{`".to_string(),
            Delimiter::Bracket => "`[`".to_string(),
            Delimiter::Parenthesis => "`(`".to_string(),
            Delimiter::None => format!("`{}`", g.stream()),
        },
        other => format!("`{other}`"),
    }
}

/// `::core::compile_error!("message")` over the tokens from `start` to
/// `end`: the macro's path carries the first span and its arguments the
/// last, so the compiler reports the error across both.
fn compile_error((start, end): (Span, Span), message: &str) -> TokenStream {
    let punct = |c: char, spacing: Spacing| {
        let mut p = Punct::new(c, spacing);
        p.set_span(start);
        TokenTree::Punct(p)
    };
    let mut lit = Literal::string(message);
    lit.set_span(end);
    let mut args = Group::new(Delimiter::Parenthesis, TokenTree::Literal(lit).into());
    args.set_span(end);
    [
        punct(':', Spacing::Joint),
        punct(':', Spacing::Alone),
        TokenTree::Ident(Ident::new("core", start)),
        punct(':', Spacing::Joint),
        punct(':', Spacing::Alone),
        TokenTree::Ident(Ident::new("compile_error", start)),
        punct('!', Spacing::Alone),
        TokenTree::Group(args),
    ]
    .into_iter()
    .collect()
}

/// The expression that constructs `root` and the document.
fn expansion(root: &Node) -> TokenStream {
    let mut tree = String::new();
    emit(root, &mut tree);
    let code = format!(
        "{{ #[allow(unused_imports)] use ::crocus::dsl::{{tree::Key as K, Node as N, Pos as P, Value as V}}; \
         ::crocus::dsl::Document::from_macro({tree}, ::core::env!(\"CARGO_MANIFEST_DIR\"), ::core::file!()) }}"
    );
    code.parse().unwrap_or_else(|_| {
        let call = Span::call_site();
        compile_error((call, call), "problem!: internal error: the expansion does not parse")
    })
}

/// `N::new(value, P::new(line, column))`.
fn emit(n: &Node, out: &mut String) {
    out.push_str("N::new(");
    match &n.value {
        Value::Null => out.push_str("V::Null"),
        Value::Bool(b) => {
            let _ = write!(out, "V::Bool({b})");
        }
        Value::Int(i64::MIN) => out.push_str("V::Int(<i64>::MIN)"),
        Value::Int(i) => {
            let _ = write!(out, "V::Int({i}i64)");
        }
        Value::Float(x) if x.is_nan() => out.push_str("V::Float(<f64>::NAN)"),
        Value::Float(x) if x.is_infinite() => out.push_str(if *x > 0.0 {
            "V::Float(<f64>::INFINITY)"
        } else {
            "V::Float(<f64>::NEG_INFINITY)"
        }),
        Value::Float(x) => {
            // `{:?}` is the shortest text that reads back to the same f64.
            let _ = write!(out, "V::Float({x:?}f64)");
        }
        Value::Str(s) => {
            let _ = write!(out, "V::Str(::std::string::String::from({s:?}))");
        }
        Value::Seq(items) => {
            out.push_str("V::Seq(::std::vec![");
            for item in items {
                emit(item, out);
                out.push(',');
            }
            out.push_str("])");
        }
        Value::Map(entries) => {
            out.push_str("V::Map(::std::vec![");
            for (k, v) in entries {
                let _ = write!(out, "(K::new({:?}, P::new({}, {})), ", k.name, k.pos.line, k.pos.column);
                emit(v, out);
                out.push_str("),");
            }
            out.push_str("])");
        }
    }
    let _ = write!(out, ", P::new({}, {}))", n.pos.line, n.pos.column);
}

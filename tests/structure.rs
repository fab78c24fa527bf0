//! The source tree's structure, read from `src/` itself:
//!
//! - no import cycle among modules: a reference from module `a::x` to
//!   `a::y::z` is a dependency of `a`'s child `x` on its sibling `y`, and at
//!   every level the siblings' dependencies must form a directed acyclic
//!   graph (a module's references to its own ancestors or descendants are
//!   containment, not dependencies);
//! - the solver engine names no solver family (`solver::risk`, `solver::sqp`,
//!   the DDP/FDDP/Box-FDDP directions): families plug into it, not it into them;
//! - the solver core has no `expect(` outside its tests.
//!
//! References are `crate::…`, `super::…` and `self::…` paths in code (use
//! trees included), after comments and string literals are removed. The
//! library (`src/lib.rs`) and the binary (`src/main.rs`) are two crates.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The source with comments, string and character literals blanked out.
fn code_only(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if c == b'/' && b.get(i + 1) == Some(&b'*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                    depth += 1;
                    i += 2;
                } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if c == b'r' && matches!(b.get(i + 1), Some(b'"') | Some(b'#')) && !ident_byte(b, i) {
            // Raw string r"…" or r#"…"#.
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&b'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&b'"') {
                out.push('r');
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= b.len() {
                    break;
                }
                if b[j] == b'"' && (0..hashes).all(|h| b.get(j + 1 + h) == Some(&b'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                if b[i] == b'\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c == b'\'' {
            // A character literal ('a', '\n', '\u{..}') or a lifetime ('a).
            if b.get(i + 1) == Some(&b'\\') {
                i += 2;
                while i < b.len() && b[i] != b'\'' {
                    i += 1;
                }
                i += 1;
                out.push_str("' '");
            } else {
                let ch_len = src[i + 1..].chars().next().map_or(1, char::len_utf8);
                if b.get(i + 1 + ch_len) == Some(&b'\'') {
                    i += 2 + ch_len;
                    out.push_str("' '");
                } else {
                    out.push('\'');
                    i += 1;
                }
            }
        } else {
            let ch = src[i..].chars().next().unwrap();
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    out
}

/// `code` without its `#[cfg(test)]` items (unit tests may use any layer).
fn without_tests(code: &str) -> String {
    let mut out = code.to_string();
    while let Some(at) = out.find("#[cfg(test)]") {
        let rest = &out[at..];
        let end = match rest.find(['{', ';']) {
            Some(i) if rest.as_bytes()[i] == b'{' => {
                let mut depth = 0;
                let mut end = rest.len();
                for (j, c) in rest[i..].char_indices() {
                    match c {
                        '{' => depth += 1,
                        '}' => {
                            depth -= 1;
                            if depth == 0 {
                                end = i + j + 1;
                                break;
                            }
                        }
                        _ => {}
                    }
                }
                end
            }
            Some(i) => i + 1,
            None => rest.len(),
        };
        out.replace_range(at..at + end, "");
    }
    out
}

/// Whether the byte before `i` continues an identifier.
fn ident_byte(b: &[u8], i: usize) -> bool {
    i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')
}

/// The paths of a use tree or path expression starting at `s` (after
/// `crate::`, `super::` or `self::`), as lists of segments.
fn paths_at(s: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let chars: Vec<char> = s.chars().collect();
    let mut pos = 0;
    tree(&chars, &mut pos, Vec::new(), &mut out);
    out
}

fn skip_ws(c: &[char], pos: &mut usize) {
    while *pos < c.len() && c[*pos].is_whitespace() {
        *pos += 1;
    }
}

fn tree(c: &[char], pos: &mut usize, prefix: Vec<String>, out: &mut Vec<Vec<String>>) {
    let mut path = prefix;
    loop {
        skip_ws(c, pos);
        if *pos < c.len() && c[*pos] == '{' {
            *pos += 1;
            loop {
                skip_ws(c, pos);
                if *pos >= c.len() {
                    return;
                }
                if c[*pos] == '}' {
                    *pos += 1;
                    return;
                }
                if c[*pos] == ',' {
                    *pos += 1;
                    continue;
                }
                let before = *pos;
                tree(c, pos, path.clone(), out);
                if *pos == before {
                    *pos += 1;
                }
            }
        }
        let start = *pos;
        while *pos < c.len() && (c[*pos].is_alphanumeric() || c[*pos] == '_') {
            *pos += 1;
        }
        if *pos == start {
            // `*` or the end of the path.
            out.push(path);
            return;
        }
        let seg: String = c[start..*pos].iter().collect();
        if seg != "self" {
            path.push(seg);
        }
        skip_ws(c, pos);
        if c.get(*pos) == Some(&':') && c.get(*pos + 1) == Some(&':') {
            *pos += 2;
            continue;
        }
        out.push(path);
        return;
    }
}

/// One crate's modules: module path (segments) → its file's code.
struct Crate {
    modules: BTreeMap<Vec<String>, String>,
}

fn collect(root_file: &Path) -> Crate {
    let mut modules = BTreeMap::new();
    let src = std::fs::read_to_string(root_file).unwrap();
    add_module(
        &mut modules,
        Vec::new(),
        root_file.parent().unwrap().to_path_buf(),
        &src,
    );
    Crate { modules }
}

/// Adds module `path` with source `src` whose children live in `dir`, and
/// its `mod name;` children (inline `mod name { … }` stay part of it).
fn add_module(modules: &mut BTreeMap<Vec<String>, String>, path: Vec<String>, dir: PathBuf, src: &str) {
    let code = without_tests(&code_only(src));
    for line in code.lines() {
        let t = line.trim_start();
        let t = t
            .strip_prefix("pub(crate) ")
            .or_else(|| t.strip_prefix("pub "))
            .unwrap_or(t);
        if let Some(rest) = t.strip_prefix("mod ") {
            let rest = rest.trim();
            if let Some(name) = rest.strip_suffix(';') {
                let name = name.trim().to_string();
                let file = dir.join(format!("{name}.rs"));
                let (file, child_dir) = if file.exists() {
                    (file, dir.join(&name))
                } else {
                    (dir.join(&name).join("mod.rs"), dir.join(&name))
                };
                let child_src = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
                let mut child = path.clone();
                child.push(name);
                add_module(modules, child, child_dir, &child_src);
            }
        }
    }
    modules.insert(path, code);
}

impl Crate {
    /// The deepest known module that `path` starts with.
    fn resolve(&self, path: &[String]) -> Vec<String> {
        (0..=path.len())
            .rev()
            .map(|n| path[..n].to_vec())
            .find(|p| self.modules.contains_key(p))
            .unwrap_or_default()
    }

    /// Every module each module refers to.
    fn references(&self) -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
        let mut refs = BTreeMap::new();
        for (m, code) in &self.modules {
            let mut set = BTreeSet::new();
            let b = code.as_bytes();
            for (kw, base) in [("crate::", Vec::new()), ("super::", parent(m)), ("self::", m.clone())] {
                let mut from = 0;
                while let Some(k) = code[from..].find(kw) {
                    let at = from + k;
                    from = at + kw.len();
                    if ident_byte(b, at) {
                        continue;
                    }
                    let mut base = base.clone();
                    let mut rest = &code[at + kw.len()..];
                    // super::super::…
                    while let Some(r) = rest.strip_prefix("super::") {
                        base = parent(&base);
                        rest = r;
                    }
                    for p in paths_at(rest) {
                        let mut full = base.clone();
                        full.extend(p);
                        let target = self.resolve(&full);
                        if target != *m {
                            set.insert(target);
                        }
                    }
                }
            }
            refs.insert(m.clone(), set);
        }
        refs
    }

    /// At every module, the dependencies among its children: child → siblings.
    fn sibling_graphs(&self) -> BTreeMap<Vec<String>, BTreeMap<String, BTreeSet<String>>> {
        let mut graphs: BTreeMap<Vec<String>, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
        for (from, targets) in self.references() {
            for to in targets {
                let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
                if common == from.len() || common == to.len() {
                    continue; // ancestor or descendant
                }
                graphs
                    .entry(from[..common].to_vec())
                    .or_default()
                    .entry(from[common].clone())
                    .or_default()
                    .insert(to[common].clone());
            }
        }
        graphs
    }
}

fn parent(m: &[String]) -> Vec<String> {
    m[..m.len().saturating_sub(1)].to_vec()
}

/// The strongly connected components of `graph` with more than one node
/// (Tarjan): each is a set of modules that import each other in a cycle.
fn cyclic_components(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct Tarjan<'g> {
        graph: &'g BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'g str, (usize, usize)>,
        stack: Vec<&'g str>,
        on_stack: BTreeSet<&'g str>,
        out: Vec<Vec<String>>,
    }
    impl<'g> Tarjan<'g> {
        fn visit(&mut self, n: &'g str) {
            let i = self.index.len();
            self.index.insert(n, (i, i));
            self.stack.push(n);
            self.on_stack.insert(n);
            for m in self.graph.get(n).into_iter().flatten() {
                let m = m.as_str();
                if !self.index.contains_key(m) {
                    self.visit(m);
                    let low = self.index[m].1.min(self.index[n].1);
                    self.index.get_mut(n).unwrap().1 = low;
                } else if self.on_stack.contains(m) {
                    let low = self.index[m].0.min(self.index[n].1);
                    self.index.get_mut(n).unwrap().1 = low;
                }
            }
            let (i, low) = self.index[n];
            if i == low {
                let mut comp = Vec::new();
                loop {
                    let m = self.stack.pop().unwrap();
                    self.on_stack.remove(m);
                    comp.push(m.to_string());
                    if m == n {
                        break;
                    }
                }
                if comp.len() > 1 {
                    comp.sort();
                    self.out.push(comp);
                }
            }
        }
    }
    let mut t = Tarjan {
        graph,
        index: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        out: Vec::new(),
    };
    for n in graph.keys() {
        if !t.index.contains_key(n.as_str()) {
            t.visit(n);
        }
    }
    t.out
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every cycle of every level, with the references that make it.
fn cycles(krate: &Crate, name: &str) -> Vec<String> {
    let refs = krate.references();
    let mut found = Vec::new();
    for (at, graph) in krate.sibling_graphs() {
        for comp in cyclic_components(&graph) {
            let prefix = if at.is_empty() {
                name.to_string()
            } else {
                format!("{name}::{}", at.join("::"))
            };
            let mut why = Vec::new();
            for (from, targets) in &refs {
                let Some(f) = from.get(at.len()) else { continue };
                if from[..at.len()] != at[..] || !comp.contains(f) {
                    continue;
                }
                for to in targets {
                    let Some(t) = to.get(at.len()) else { continue };
                    let sibling = to[..at.len()] == at[..] && t != f && comp.contains(t);
                    if sibling && !why.iter().any(|(a, b, _)| a == f && b == t) {
                        why.push((
                            f.clone(),
                            t.clone(),
                            format!("{} uses {}", from.join("::"), to.join("::")),
                        ));
                    }
                }
            }
            let why: Vec<String> = why.into_iter().map(|(_, _, w)| w).collect();
            found.push(format!("{prefix}: {{{}}} ({})", comp.join(", "), why.join("; ")));
        }
    }
    found
}

#[test]
fn no_import_cycle_among_modules() {
    let mut found = cycles(&collect(&src().join("lib.rs")), "crocus");
    found.extend(cycles(&collect(&src().join("main.rs")), "crocus (binary)"));
    assert!(
        found.is_empty(),
        "import cycles among sibling modules:\n  {}",
        found.join("\n  ")
    );
}

#[test]
fn the_checker_sees_cycles_and_use_trees() {
    let code = code_only("use crate::{a::{b, c::D}, e}; // crate::f\nlet s = \"crate::g\"; super::h::I; 'x'; 'a;");
    assert!(!code.contains("crate::f") && !code.contains("crate::g"));
    let code = without_tests(
        "use crate::a;\n#[cfg(test)]\nmod tests { fn f() { crate::b::c(); } }\n#[cfg(test)]\nmod more;\nuse crate::d;",
    );
    assert_eq!(code, "use crate::a;\n\n\nuse crate::d;");
    let paths = paths_at("{a::{b, c::D}, e};");
    let want: Vec<Vec<String>> = [vec!["a", "b"], vec!["a", "c", "D"], vec!["e"]]
        .iter()
        .map(|p| p.iter().map(|s| s.to_string()).collect())
        .collect();
    assert_eq!(paths, want);
    let mut g = BTreeMap::new();
    g.insert("x".to_string(), BTreeSet::from(["y".to_string()]));
    g.insert("y".to_string(), BTreeSet::from(["z".to_string(), "w".to_string()]));
    assert!(cyclic_components(&g).is_empty());
    g.insert("z".to_string(), BTreeSet::from(["x".to_string()]));
    assert_eq!(cyclic_components(&g), [["x", "y", "z"]]);
}

/// The files of the solver core: the engine, the shared kernel, options,
/// reports and callbacks.
fn solver_core() -> Vec<PathBuf> {
    [
        "engine.rs",
        "options.rs",
        "report.rs",
        "callback.rs",
        "workspace.rs",
        "mod.rs",
    ]
    .iter()
    .map(|f| src().join("solver").join(f))
    .filter(|p| p.exists())
    .collect()
}

/// The code before a file's `#[cfg(test)]` module.
fn non_test_code(path: &Path) -> String {
    let code = code_only(&std::fs::read_to_string(path).unwrap());
    match code.find("#[cfg(test)]") {
        Some(i) => code[..i].to_string(),
        None => code,
    }
}

#[test]
fn the_engine_names_no_solver_family() {
    let engine = non_test_code(&src().join("solver/engine.rs"));
    for family in [
        "risk",
        "sqp",
        "ral2021",
        "boxqp",
        "RiskSensitive",
        "Ral2021",
        "Sqp",
        "BoxFddp",
    ] {
        assert!(
            !engine
                .split(|c: char| !c.is_alphanumeric() && c != '_')
                .any(|w| w == family),
            "src/solver/engine.rs names the solver family `{family}`"
        );
    }
}

#[test]
fn the_solver_core_has_no_expect() {
    for f in solver_core() {
        let n = non_test_code(&f).matches(".expect(").count();
        assert_eq!(n, 0, "{}: {n} `.expect(` outside tests", f.display());
    }
}

/// faer is crocus's private matrix library: no module but `linalg` names it,
/// and no public item of `linalg` has it in its signature (a faer upgrade is
/// not a breaking change for users).
#[test]
fn faer_stays_inside_linalg() {
    let krate = collect(&src().join("lib.rs"));
    let mut found = Vec::new();
    for (path, code) in &krate.modules {
        let name = path.join("::");
        let words = |s: &str| s.split(|c: char| !c.is_alphanumeric() && c != '_').any(|w| w == "faer");
        if path.first().map(String::as_str) != Some("linalg") {
            if words(code) {
                found.push(format!("crate::{name} names faer"));
            }
            continue;
        }
        // A public item's signature: from `pub ` to its first `{` or `;`.
        for (i, _) in code.match_indices("pub ") {
            if i > 0 && !code[..i].ends_with(|c: char| c.is_whitespace()) {
                continue;
            }
            let rest = &code[i..];
            let end = rest.find(['{', ';']).unwrap_or(rest.len());
            if words(&rest[..end]) {
                found.push(format!("crate::{name}: `{}`", rest[..end].trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "faer outside linalg's private code:\n  {}",
        found.join("\n  ")
    );
}

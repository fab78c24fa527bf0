//! Mutation testing of the problem language: every valid problem file
//! (`problems/**/*.yaml` and the minimal fixture) is broken in thousands
//! of small ways — a line deleted, duplicated or swapped, a key renamed, a
//! value replaced by one of another type, a block replaced by a scalar,
//! characters deleted or inserted — and each mutant goes the CLI's way,
//! [`Document::from_text`] then [`Document::build`]. None may panic, and
//! every error that has a position must point inside the mutant's text
//! (with a snippet showing it).
//!
//! Mutants come from a seeded RNG, one seed per mutant, so a failure names
//! the seed and the mutant's text, and reruns reproduce it. A mutant that
//! hangs or exhausts the memory cannot be caught: `CROCUS_MUTANTS_TRACE=1`
//! prints `mutant FILE:INDEX` before each run, and `CROCUS_MUTANT=FILE:INDEX`
//! prints that mutant instead of running the test. `CROCUS_MUTANTS=N` runs
//! N mutants per file (a longer hunt).

use std::ops::Range;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crocus::dsl::{Document, Source, SpecError};
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Mutants per file. A mutant that survives the schema takes a few
/// milliseconds to build (up to ~0.3 s for a long Solo12 horizon); 2000 per
/// file keep the release run near 15 s on two cores.
const MUTANTS_PER_FILE: u64 = 2000;
const SEED: u64 = 0x6372_6f63_7573;

/// The valid files: `problems/**/*.yaml` and the minimal Solo12 fixture.
fn valid_files() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else { return };
        for e in entries.flatten() {
            let p = e.path();
            // Plan files (problems/plans/) are not problem files.
            if p.is_dir() && !p.ends_with("plans") {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "yaml" || x == "yml") {
                out.push(p);
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    walk(&root.join("problems"), &mut files);
    files.sort();
    files.push(root.join("tests/fixtures/good_yaml/minimal.yaml"));
    files
}

/// Values of every type, substituted for the values of a file.
const VALUES: &[&str] = &[
    "0",
    "-1",
    "3",
    "2.5",
    "-0.0",
    "1.0e300",
    ".nan",
    ".inf",
    "-.inf",
    "fddp",
    "FL_FOOT",
    "standing",
    "x0",
    "\"\"",
    "'quoted'",
    "[]",
    "[1, 2, 3]",
    "[FL_FOOT, FL_FOOT]",
    "[.inf, 1]",
    "[[1], {}]",
    "{}",
    "{a: 1}",
    "{weighted_quad: [1]}",
    "true",
    "false",
    "~",
    "",
    "é",
    "&a 1",
    "*a",
    "!!str 3",
    "|\n  text",
    "base_link",
    "universe",
    "[0, 0, 0.3, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]",
    "[0, 0, 0.3, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]",
    "{type: unicycle}",
];

/// Characters inserted at random.
const CHARS: &[char] = &[
    ' ', ':', '-', '[', ']', '{', '}', ',', '\t', '#', '"', '\'', '&', '*', '!', '|', '>', '%', '@', '?', '0', '9',
    '.', 'a', 'Z', '_', '\n', 'é', '∞',
];

/// The byte ranges of the values in `text`: after `key: `, after `- `,
/// and the items of flow collections. A value that opens a bracket ends at
/// the matching one. Comments are skipped (roughly: from ` #` to the end of the line).
fn value_slots(text: &str) -> Vec<Range<usize>> {
    let b = text.as_bytes();
    let mut slots = Vec::new();
    let mut in_comment = false;
    for i in 0..b.len() {
        match b[i] {
            b'\n' => in_comment = false,
            b'#' if i == 0 || b[i - 1] == b' ' || b[i - 1] == b'\n' => in_comment = true,
            _ => {}
        }
        if in_comment {
            continue;
        }
        let start = match b[i] {
            b':' | b',' | b'-' if b.get(i + 1) == Some(&b' ') => i + 2,
            b'[' | b'{' => i + 1,
            _ => continue,
        };
        let mut s = start;
        while s < b.len() && b[s] == b' ' {
            s += 1;
        }
        let mut e = s;
        let mut depth = 0usize;
        while e < b.len() {
            match b[e] {
                b'[' | b'{' => depth += 1,
                b']' | b'}' if depth == 0 => break,
                b']' | b'}' => {
                    depth -= 1;
                    if depth == 0 {
                        e += 1;
                        break;
                    }
                }
                b',' | b'\n' | b'#' if depth == 0 => break,
                _ => {}
            }
            e += 1;
        }
        while e > s && b[e - 1] == b' ' {
            e -= 1;
        }
        if e > s {
            slots.push(s..e);
        }
    }
    slots
}

/// The byte ranges of the keys: a name followed by `:` and a space or a line end.
fn key_slots(text: &str) -> Vec<Range<usize>> {
    let b = text.as_bytes();
    let mut slots = Vec::new();
    for i in 0..b.len() {
        let is_end = b[i] == b':' && matches!(b.get(i + 1), None | Some(b' ') | Some(b'\n'));
        if !is_end {
            continue;
        }
        let mut s = i;
        while s > 0 && (b[s - 1].is_ascii_alphanumeric() || b[s - 1] == b'_') {
            s -= 1;
        }
        if s < i {
            slots.push(s..i);
        }
    }
    slots
}

/// A misspelling of `key`, another key of the file, or a new name.
fn rename(rng: &mut ChaCha8Rng, key: &str, keys: &[&str]) -> String {
    let mut c: Vec<char> = key.chars().collect();
    match rng.random_range(0..6) {
        0 if c.len() > 1 => {
            c.remove(rng.random_range(0..c.len()));
        }
        1 => {
            let i = rng.random_range(0..c.len());
            c.insert(i, c[i]);
        }
        2 if c.len() > 1 => {
            let i = rng.random_range(0..c.len() - 1);
            c.swap(i, i + 1);
        }
        3 => return key.to_uppercase(),
        4 => return keys.choose(rng).copied().unwrap_or("x").to_string(),
        _ => {
            return ["use", "repeat", "impulse", "model", "type", "frame", "<<", "phases"]
                .choose(rng)
                .unwrap()
                .to_string()
        }
    }
    c.into_iter().collect()
}

fn lines_of(text: &str) -> Vec<&str> {
    text.split_inclusive('\n').collect()
}

fn indent(line: &str) -> usize {
    line.len() - line.trim_start_matches(' ').len()
}

/// One mutation of `text`; returns the mutant and what was done.
fn mutate_once(rng: &mut ChaCha8Rng, text: &str) -> (String, String) {
    let lines = lines_of(text);
    let n = lines.len().max(1);
    let op = rng.random_range(0..100);
    match op {
        // Delete, duplicate or swap lines.
        0..=9 => {
            let i = rng.random_range(0..n);
            let mut l = lines.clone();
            l.remove(i.min(l.len().saturating_sub(1)));
            (l.concat(), format!("delete line {}", i + 1))
        }
        10..=17 => {
            let i = rng.random_range(0..n);
            let mut l = lines.clone();
            if let Some(&line) = l.get(i) {
                l.insert(i + usize::from(rng.random_bool(0.5)), line);
            }
            (l.concat(), format!("duplicate line {}", i + 1))
        }
        18..=23 => {
            let (i, j) = (rng.random_range(0..n), rng.random_range(0..n));
            let mut l = lines.clone();
            if i < l.len() && j < l.len() {
                l.swap(i, j);
            }
            (l.concat(), format!("swap lines {} and {}", i + 1, j + 1))
        }
        // Replace a value by another value of the file (a frame by a
        // posture, a number by another number…): mutants that often pass
        // the schema and reach the builder.
        24..=37 => {
            let slots = value_slots(text);
            let (Some(r), Some(s)) = (slots.choose(rng), slots.choose(rng)) else {
                return (text.to_string(), "no value".into());
            };
            let v = &text[s.clone()];
            let mut m = text.to_string();
            m.replace_range(r.clone(), v);
            (m, format!("value {:?} at byte {} -> {v:?}", &text[r.clone()], r.start))
        }
        // Replace a value by one of another type.
        38..=59 => {
            let slots = value_slots(text);
            let Some(r) = slots.choose(rng) else {
                return (text.to_string(), "no value".into());
            };
            let v = VALUES.choose(rng).unwrap();
            let mut m = text.to_string();
            m.replace_range(r.clone(), v);
            (m, format!("value {:?} at byte {} -> {v:?}", &text[r.clone()], r.start))
        }
        // Replace a block (a key ending its line, and the lines indented under it) by a value.
        60..=65 => {
            let blocks: Vec<usize> = (0..lines.len())
                .filter(|&i| lines[i].trim_end().ends_with(':') && !lines[i].trim_start().starts_with('#'))
                .collect();
            let Some(&i) = blocks.choose(rng) else {
                return (text.to_string(), "no block".into());
            };
            let mut j = i + 1;
            while j < lines.len() && (lines[j].trim().is_empty() || indent(lines[j]) > indent(lines[i])) {
                j += 1;
            }
            let v = VALUES.choose(rng).unwrap();
            let head = format!("{} {v}\n", lines[i].trim_end());
            let m = [lines[..i].concat(), head, lines[j..].concat()].concat();
            (m, format!("block at line {} -> {v:?}", i + 1))
        }
        // Rename a key.
        66..=77 => {
            let slots = key_slots(text);
            let keys: Vec<&str> = slots.iter().map(|r| &text[r.clone()]).collect();
            let Some(r) = slots.choose(rng) else {
                return (text.to_string(), "no key".into());
            };
            let new = rename(rng, &text[r.clone()], &keys);
            let mut m = text.to_string();
            m.replace_range(r.clone(), &new);
            (m, format!("key {:?} -> {new:?}", &text[r.clone()]))
        }
        // Delete a key line, or a key with its block.
        78..=83 => {
            let keyed: Vec<usize> = (0..lines.len())
                .filter(|&i| lines[i].contains(": ") || lines[i].trim_end().ends_with(':'))
                .collect();
            let Some(&i) = keyed.choose(rng) else {
                return (text.to_string(), "no key line".into());
            };
            let mut j = i + 1;
            if rng.random_bool(0.5) {
                while j < lines.len() && (lines[j].trim().is_empty() || indent(lines[j]) > indent(lines[i])) {
                    j += 1;
                }
            }
            let m = [lines[..i].concat(), lines[j..].concat()].concat();
            (m, format!("delete lines {}..{}", i + 1, j))
        }
        // Delete or insert characters.
        84..=91 => {
            let chars: Vec<char> = text.chars().collect();
            if chars.is_empty() {
                return (String::new(), "empty".into());
            }
            let i = rng.random_range(0..chars.len());
            let k = rng.random_range(1..=3).min(chars.len() - i);
            let m: String = chars[..i].iter().chain(&chars[i + k..]).collect();
            (m, format!("delete {k} chars at char {i}"))
        }
        _ => {
            let chars: Vec<char> = text.chars().collect();
            let i = rng.random_range(0..=chars.len());
            let c = *CHARS.choose(rng).unwrap();
            let m: String = chars[..i].iter().chain([&c]).chain(&chars[i..]).collect();
            (m, format!("insert {c:?} at char {i}"))
        }
    }
}

/// One to three mutations of `text`.
fn mutant(seed: u64, text: &str) -> (String, Vec<String>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut m = text.to_string();
    let mut ops = Vec::new();
    let count = [1, 1, 1, 2, 2, 3].choose(&mut rng).copied().unwrap();
    for _ in 0..count {
        let (next, op) = mutate_once(&mut rng, &m);
        m = next;
        ops.push(op);
    }
    (m, ops)
}

/// How a mutant ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Outcome {
    /// Not YAML.
    SyntaxError,
    /// YAML, but not a problem.
    SchemaError,
    /// A problem the robot does not agree with.
    BuildError,
    /// Still a problem.
    Built,
}

/// `Err` describes a broken promise: a position outside the text, a missing snippet.
fn check_error(e: &SpecError, text: &str) -> Result<(), String> {
    let rendered = e.to_string();
    if e.message.trim().is_empty() {
        return Err(format!("empty message: {rendered}"));
    }
    let Some(p) = e.position else { return Ok(()) };
    let lines: Vec<&str> = text.split('\n').collect();
    let line = (p.line as usize)
        .checked_sub(1)
        .and_then(|i| lines.get(i))
        .ok_or_else(|| format!("line {} outside the text ({} lines): {rendered}", p.line, lines.len()))?;
    let width = line.trim_end_matches('\r').chars().count();
    if p.column == 0 || p.column as usize > width + 1 {
        return Err(format!(
            "column {} outside line {} ({width} characters): {rendered}",
            p.column, p.line
        ));
    }
    if e.snippet.as_deref().is_none_or(|s| !s.contains('^')) {
        return Err(format!("no snippet: {rendered}"));
    }
    Ok(())
}

fn run(path: &Path, text: &str) -> Result<Outcome, String> {
    let doc = match Document::from_text(path, text) {
        Ok(d) => d,
        Err(e) => {
            let syntax = Source::from_text(path, text).tree().is_err();
            let outcome = if syntax {
                Outcome::SyntaxError
            } else {
                Outcome::SchemaError
            };
            return check_error(&e, text).map(|()| outcome);
        }
    };
    match doc.build() {
        Ok(_) => Ok(Outcome::Built),
        Err(e) => check_error(&e, text).map(|()| Outcome::BuildError),
    }
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".into())
}

/// What a worker saw.
#[derive(Default)]
struct Tally {
    /// Broken promises, with their mutants.
    failures: Vec<String>,
    /// Mutants per [`Outcome`].
    counts: [usize; 4],
    /// The slowest mutant: its time, file and index.
    slowest: (Duration, usize, u64),
}

impl Tally {
    fn merge(&mut self, other: Tally) {
        self.failures.extend(other.failures);
        for (a, b) in self.counts.iter_mut().zip(other.counts) {
            *a += b;
        }
        if other.slowest.0 > self.slowest.0 {
            self.slowest = other.slowest;
        }
    }
}

/// Runs the mutants `jobs` (file, index) of `texts`.
fn work(texts: &[(PathBuf, String)], jobs: impl Iterator<Item = (usize, u64)>, trace: bool) -> Tally {
    let mut tally = Tally::default();
    for (f, i) in jobs {
        let (path, text) = &texts[f];
        let (m, ops) = mutant(SEED ^ ((f as u64) << 32) ^ i, text);
        if trace {
            eprintln!("mutant {f}:{i}");
        }
        let t = Instant::now();
        let r = catch_unwind(AssertUnwindSafe(|| run(path, &m)));
        let dt = t.elapsed();
        if dt > tally.slowest.0 {
            tally.slowest = (dt, f, i);
        }
        let why = match r {
            Ok(Ok(o)) => {
                tally.counts[o as usize] += 1;
                continue;
            }
            Ok(Err(e)) => e,
            Err(p) => format!("panic: {}", panic_message(&*p)),
        };
        tally.failures.push(format!(
            "{} mutant {f}:{i} ({}):\n{why}\n--- mutant ---\n{m}\n--------------",
            path.display(),
            ops.join("; ")
        ));
    }
    tally
}

#[test]
fn mutants_never_panic_and_errors_point_inside_the_text() {
    let files = valid_files();
    assert!(files.len() >= 5, "{files:?}");
    let texts: Vec<(PathBuf, String)> = files
        .iter()
        .map(|p| (p.clone(), std::fs::read_to_string(p).unwrap()))
        .collect();
    if let Ok(v) = std::env::var("CROCUS_MUTANT") {
        let parsed = v
            .split_once(':')
            .and_then(|(f, i)| Some((f.parse::<usize>().ok()?, i.parse::<u64>().ok()?)));
        let (f, i) = parsed.expect("CROCUS_MUTANT=FILE:INDEX");
        let (m, ops) = mutant(SEED ^ ((f as u64) << 32) ^ i, &texts[f].1);
        println!("{} mutant {f}:{i} ({}):\n{m}", texts[f].0.display(), ops.join("; "));
        return;
    }
    for (p, t) in &texts {
        run(p, t).unwrap_or_else(|e| panic!("{} is not valid: {e}", p.display()));
    }
    let trace = std::env::var_os("CROCUS_MUTANTS_TRACE").is_some();
    let per_file = std::env::var("CROCUS_MUTANTS")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(MUTANTS_PER_FILE);
    let jobs: Vec<(usize, u64)> = (0..texts.len())
        .flat_map(|f| (0..per_file).map(move |i| (f, i)))
        .collect();
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get()).min(4);
    let start = Instant::now();
    let mut tally = Tally::default();
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                let (jobs, texts) = (&jobs, &texts);
                s.spawn(move || work(texts, jobs.iter().copied().skip(w).step_by(workers), trace))
            })
            .collect();
        for h in handles {
            tally.merge(h.join().unwrap());
        }
    });
    let (c, (slowest, f, i)) = (tally.counts, tally.slowest);
    println!(
        "{} mutants of {} files in {:.1?} on {workers} threads: {} syntax errors, {} schema errors, \
         {} build errors, {} built; the slowest, mutant {f}:{i}, took {slowest:.1?}",
        jobs.len(),
        texts.len(),
        start.elapsed(),
        c[0],
        c[1],
        c[2],
        c[3],
    );
    assert!(
        tally.failures.is_empty(),
        "{} of {} mutants failed; the first ones:\n{}",
        tally.failures.len(),
        jobs.len(),
        tally.failures.iter().take(5).cloned().collect::<Vec<_>>().join("\n\n")
    );
    // The mutants exercise every stage: some are rejected by the parser,
    // some by the schema or the builder, and some still build.
    assert!(c.iter().all(|&n| n > 0), "{c:?}");
}

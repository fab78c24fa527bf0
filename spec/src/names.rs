//! Names and near misses: the "did you mean" of every error message about
//! an unknown key, frame, cost or model.

/// Levenshtein distance between two strings (by characters).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, &cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The known name nearest to `name` by edit distance, case-sensitive, if at
/// most `max` edits away (on a tie, the first in alphabetical order).
pub fn nearest<'a>(name: &str, known: impl IntoIterator<Item = &'a str>, max: usize) -> Option<&'a str> {
    known
        .into_iter()
        .map(|k| (edit_distance(name, k), k))
        .filter(|&(d, _)| d <= max)
        .min()
        .map(|(_, k)| k)
}

/// The known name closest to `name`, if it is close enough to be a typo
/// (edit distance at most 3, or a third of its length), ignoring case.
pub fn closest<'a>(name: &str, known: &[&'a str]) -> Option<&'a str> {
    let lower = name.to_lowercase();
    known
        .iter()
        .map(|k| (edit_distance(&lower, &k.to_lowercase()), *k))
        .filter(|&(d, k)| d <= 3.max(k.chars().count() / 3))
        .min()
        .map(|(_, k)| k)
}

/// "; did you mean 'x'?" or nothing.
pub fn hint(name: &str, known: &[&str]) -> String {
    match closest(name, known) {
        Some(k) => format!("; did you mean '{k}'?"),
        None => format!("; expected {}", one_of(known)),
    }
}

/// "; did you mean 'x'?" or the list of known names.
pub fn hint_or_list(name: &str, known: &[&str]) -> String {
    match closest(name, known) {
        Some(k) => format!("; did you mean '{k}'?"),
        None if known.is_empty() => " (none are defined)".to_string(),
        None => format!("; known keys: {}", known.join(", ")),
    }
}

/// "one of a, b or c".
pub fn one_of(words: &[&str]) -> String {
    match words {
        [] => "nothing".to_string(),
        [w] => format!("'{w}'"),
        [init @ .., last] => format!(
            "one of {} or '{last}'",
            init.iter().map(|w| format!("'{w}'")).collect::<Vec<_>>().join(", ")
        ),
    }
}

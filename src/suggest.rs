//! "Did you mean": the nearest of a list of names, for every error that rejects a name
//! (components, variants, problems, keys).

/// The candidate closest to `name` by edit distance, if it is plausibly a misspelling.
pub fn nearest(name: &str, candidates: &[&str]) -> Option<String> {
    // A misspelling is short; a long input is not compared (edit distance is quadratic).
    if name.len() > 100 {
        return None;
    }
    candidates
        .iter()
        .map(|c| (levenshtein(name, c), *c))
        .min()
        .filter(|(d, c)| *d <= 3.max(c.len() / 3))
        .map(|(_, c)| c.to_string())
}

fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, &cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

//! "Did you mean …?": the edit distance between a typed word and the names a program knows, and
//! the closest name within a limit, so every error message suggests by the same rule.
//!
//! ```
//! use ferrobot_core::suggest::{closest, edit_distance};
//!
//! assert_eq!(edit_distance("pcik", "pick"), 1); // a swap of neighbours is one typo
//! assert_eq!(closest("folowpath", ["FollowPath", "followpath", "Spin"], 2), Some("followpath"));
//! assert_eq!(closest("xyz", ["pick", "place"], 1), None);
//! ```

/// Optimal-string-alignment distance over chars: Levenshtein's insertions, deletions and
/// substitutions plus swaps of two neighbouring characters, each costing 1 (a swap is one
/// typo, where Levenshtein counts two).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let w = b.len() + 1;
    let mut d = vec![0usize; (a.len() + 1) * w];
    for i in 0..=a.len() {
        d[i * w] = i;
    }
    for (j, cell) in d.iter_mut().enumerate().take(w) {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (d[(i - 1) * w + j] + 1).min(d[i * w + j - 1] + 1).min(d[(i - 1) * w + j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(d[(i - 2) * w + j - 2] + 1);
            }
            d[i * w + j] = v;
        }
    }
    d[a.len() * w + b.len()]
}

/// The candidate nearest to `word` by [`edit_distance`] when it is at most `limit` edits away;
/// the first of equally near candidates wins, so callers order them by preference.
pub fn closest<'c>(word: &str, candidates: impl IntoIterator<Item = &'c str>, limit: usize) -> Option<&'c str> {
    let mut best: Option<(usize, &'c str)> = None;
    for candidate in candidates {
        let d = edit_distance(word, candidate);
        if d <= limit && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, candidate));
        }
    }
    best.map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swaps_count_once_and_lengths_are_not_a_shortcut() {
        assert_eq!(edit_distance("pcik", "pick"), 1);
        assert_eq!(edit_distance("pik", "pick"), 1);
        assert_eq!(edit_distance("ball", "ball"), 0);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        // The exact distance, not the length difference (3) as a shortcut would give.
        assert_eq!(edit_distance("abcdef", "xyz"), 6);
        // Chars, not bytes.
        assert_eq!(edit_distance("grün", "grun"), 1);
    }

    #[test]
    fn closest_keeps_the_first_of_equals_and_respects_the_limit() {
        assert_eq!(closest("pik", ["pick", "pink"], 1), Some("pick"));
        assert_eq!(closest("pik", ["pink", "pick"], 1), Some("pink"));
        assert_eq!(closest("pck", ["pick", "pc"], 1), Some("pick"));
        assert_eq!(closest("place", ["pick"], 2), None);
    }
}

//! "Did you mean" suggestions for misspelt names.

/// The edit distance between two strings, ignoring case: insertions, deletions,
/// substitutions and swaps of neighbouring characters each count one (optimal string
/// alignment distance).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.to_lowercase().chars().collect();
    let b: Vec<char> = b.to_lowercase().chars().collect();
    // d[i][j] = distance between a[..i] and b[..j]
    let mut d = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut best = (d[i - 1][j] + 1).min(d[i][j - 1] + 1).min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = best;
        }
    }
    d[a.len()][b.len()]
}

/// The closest of `candidates` to `name`, if it is close enough to be a likely typo.
pub fn closest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    // One edit per three characters: short names get no guesses ("Z" is not a typo of "A").
    let limit = (name.chars().count() + 1) / 3;
    candidates
        .into_iter()
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// `; did you mean "X"?` or nothing.
pub fn did_you_mean<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    suggestion(closest(name, candidates))
}

/// `; did you mean "X"?` for a likely word already found, or nothing for none.
pub fn suggestion(likely: Option<&str>) -> String {
    match likely {
        Some(c) => format!("; did you mean \"{c}\"?"),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_names_are_suggested_and_far_ones_not() {
        assert_eq!(edit_distance("Interecpt", "Intercept"), 1);
        assert_eq!(edit_distance("Wiat", "Wait"), 1);
        assert_eq!(closest("Z", ["A"]), None);
        assert_eq!(closest("Interecpt", ["GoTo", "Intercept"]), Some("Intercept"));
        assert_eq!(closest("Fly", ["GoTo", "Intercept"]), None);
        assert_eq!(did_you_mean("stop", ["Stop"]), "; did you mean \"Stop\"?");
    }
}

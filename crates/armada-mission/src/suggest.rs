//! "Did you mean" suggestions for misspelt names.

/// The edit distance between two strings, ignoring case: insertions, deletions,
/// substitutions and swaps of neighbouring characters each count one (optimal string
/// alignment distance).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.to_lowercase().chars().collect();
    let b: Vec<char> = b.to_lowercase().chars().collect();
    distance(&a, &b)
}

/// [`edit_distance`] of lower-cased characters, keeping three rows of the table (the swap
/// looks two rows back), so memory is linear in the shorter string whatever the longer.
fn distance(a: &[char], b: &[char]) -> usize {
    let (a, b) = if a.len() < b.len() { (b, a) } else { (a, b) };
    // rows[i % 3][j] = distance between a[..i] and b[..j]
    let mut rows = vec![vec![0usize; b.len() + 1]; 3];
    for (j, cell) in rows[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=a.len() {
        let (cur, prev, back) = (i % 3, (i + 2) % 3, (i + 1) % 3);
        rows[cur][0] = i;
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut best = (rows[prev][j] + 1).min(rows[cur][j - 1] + 1).min(rows[prev][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(rows[back][j - 2] + 1);
            }
            rows[cur][j] = best;
        }
    }
    rows[a.len() % 3][b.len()]
}

/// The closest of `candidates` to `name`, if it is close enough to be a likely typo. A
/// candidate whose length differs by more than the edits allowed is never measured (the
/// distance is at least the difference), so a name megabytes long costs no more than reading it.
pub fn closest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    // One edit per three characters: short names get no guesses ("Z" is not a typo of "A").
    let limit = (name.chars().count() + 1) / 3;
    let lowered: Vec<char> = name.to_lowercase().chars().collect();
    candidates
        .into_iter()
        .filter_map(|c| {
            let other: Vec<char> = c.to_lowercase().chars().collect();
            (lowered.len().abs_diff(other.len()) <= limit).then(|| (distance(&lowered, &other), c))
        })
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
    fn the_rolling_rows_give_the_full_tables_distances() {
        for (a, b, d) in [
            ("", "", 0),
            ("abc", "", 3),
            ("Intercept", "intercpet", 1),
            ("kitten", "sitting", 3),
            ("ca", "abc", 3),
            ("MaxVelocity", "MaxVelocty", 1),
            ("abcdef", "badcfe", 3),
        ] {
            assert_eq!(edit_distance(a, b), d, "{a} / {b}");
            assert_eq!(edit_distance(b, a), d, "{b} / {a}");
        }
    }

    #[test]
    fn a_name_megabytes_long_is_no_typo_of_a_short_one() {
        let long = "InterceptTask".repeat(300_000);
        assert_eq!(closest(&long, ["InterceptTask", "EODTask"]), None);
    }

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

//! Column widths for the text tables armada prints (plans, reports, summaries, case lists): a
//! column is as wide as its widest cell, but no wider than [`MAX_COLUMN`]. A longer cell is
//! printed whole and pushes the rest of its row right, rather than padding every row to it;
//! and no width reaches the formatter's limit (`{:w$}` panics above 65,535).

/// The widest a column is padded to, in characters.
pub const MAX_COLUMN: usize = 64;

/// The width of a column whose cells are `cells` characters wide, at least `least`.
pub fn width(cells: impl IntoIterator<Item = usize>, least: usize) -> usize {
    cells.into_iter().fold(least, usize::max).min(MAX_COLUMN.max(least))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_column_fits_its_widest_cell_up_to_the_cap() {
        assert_eq!(width([3, 7, 2], 4), 7);
        assert_eq!(width([], 4), 4);
        assert_eq!(width([70_000], 4), MAX_COLUMN);
        let w = width([70_000], 4);
        let row = format!("{:w$}|", "x".repeat(70_000));
        assert_eq!(row.len(), 70_001, "a longer cell is printed whole");
    }
}

//! What an experiment gives: its tables (Markdown), a CSV of every run, the charts to draw and
//! a JSON summary. Values only; [`crate::output`] writes them into a directory.

use crate::plot::Chart;
use std::fmt::Write as _;

/// A table: a title, a header and rows of cells, for Markdown and CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Its title (a Markdown heading).
    pub title: String,
    /// The column names (the CSV's first line).
    pub header: Vec<String>,
    /// The rows, each as long as the header.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these columns and no rows.
    pub fn new(title: impl Into<String>, header: &[&str]) -> Table {
        Table {
            title: title.into(),
            header: header.iter().map(|h| h.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Adds a row, as long as the header.
    pub fn push(&mut self, row: Vec<String>) {
        self.rows.push(row);
    }

    /// The table in GitHub Markdown (numbers right-aligned: a column is right-aligned when
    /// every cell of it starts with a digit, a sign or `-`).
    pub fn to_markdown(&self) -> String {
        let mut out = String::new();
        let numeric: Vec<bool> = (0..self.header.len())
            .map(|c| {
                self.rows.iter().all(|r| {
                    r.get(c).is_some_and(|s| {
                        s.starts_with(|ch: char| ch.is_ascii_digit() || ch == '-' || ch == '+')
                    })
                })
            })
            .collect();
        let _ = writeln!(out, "| {} |", self.header.join(" | "));
        let rule: Vec<&str> = numeric.iter().map(|n| if *n { "---:" } else { "---" }).collect();
        let _ = writeln!(out, "|{}|", rule.join("|"));
        for r in &self.rows {
            let cells: Vec<String> = r.iter().map(|c| c.replace('|', "\\|")).collect();
            let _ = writeln!(out, "| {} |", cells.join(" | "));
        }
        out
    }

    /// The table as CSV (RFC 4180: a cell with a comma, quote or line break is quoted).
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        csv_line(&mut out, &self.header);
        for r in &self.rows {
            csv_line(&mut out, r);
        }
        out
    }
}

fn csv_line(out: &mut String, cells: &[String]) {
    let cells: Vec<String> = cells
        .iter()
        .map(|c| {
            if c.contains([',', '"', '\n', '\r']) {
                format!("\"{}\"", c.replace('"', "\"\""))
            } else {
                c.clone()
            }
        })
        .collect();
    out.push_str(&cells.join(","));
    out.push('\n');
}

/// An experiment's outcome.
#[derive(Debug, Clone)]
pub struct Report {
    /// The experiment's name (`allocation-quality`, `goms`, `runtime-vs-lesioned`).
    pub experiment: String,
    /// A heading for people.
    pub title: String,
    /// What a reader must know first (the method in brief, caveats), one paragraph each.
    pub notes: Vec<String>,
    /// The tables, in order.
    pub tables: Vec<Table>,
    /// Every run, one line each (`runs.csv`; its title is not written).
    pub runs: Table,
    /// The charts, each written as `NAME.svg` and `NAME.png`.
    pub charts: Vec<Chart>,
    /// The summary: `summary.json`, and what `--json` prints.
    pub json: serde_json::Value,
}

impl Report {
    /// The report in Markdown: heading, notes, tables.
    pub fn to_markdown(&self) -> String {
        let mut out = format!("# {}\n\n", self.title);
        for n in &self.notes {
            let _ = writeln!(out, "{n}\n");
        }
        for t in &self.tables {
            let _ = writeln!(out, "## {}\n\n{}", t.title, t.to_markdown());
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_right_aligns_numbers_and_escapes_bars() {
        let mut t = Table::new("t", &["name", "value"]);
        t.push(vec!["a|b".into(), "1.5".into()]);
        t.push(vec!["c".into(), "-".into()]);
        assert_eq!(t.to_markdown(), "| name | value |\n|---|---:|\n| a\\|b | 1.5 |\n| c | - |\n");
    }

    #[test]
    fn csv_quotes_what_needs_quoting() {
        let mut t = Table::new("t", &["a", "b"]);
        t.push(vec!["x, y".into(), "say \"hi\"".into()]);
        assert_eq!(t.to_csv(), "a,b\n\"x, y\",\"say \"\"hi\"\"\"\n");
    }
}

//! Reading a bid matrix from CSV: one row per task in auction order, one column per robot,
//! each cell a bid from 0 (refuse) to 1.

use super::{BidMatrix, MatrixError};
use armada_mission::error::excerpt;

/// A bid matrix's CSV could not be read: the line and column, and what was wrong there.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{line}:{column}: {problem}")]
pub struct CsvError {
    /// The line, from 1.
    pub line: usize,
    /// The column, from 1, in characters.
    pub column: usize,
    /// What was expected there and what was found.
    pub problem: CsvProblem,
}

/// What was wrong at a [`CsvError`]'s place.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CsvProblem {
    /// The file holds no row.
    #[error("expected rows of bids, found an empty file")]
    EmptyFile,
    /// A blank line comes between rows.
    #[error("expected a row of bids, found an empty line")]
    EmptyLine,
    /// A row has more cells than the first.
    #[error("expected {expected} bids as on line 1, found more")]
    MoreBids {
        /// The first row's width.
        expected: usize,
    },
    /// A row has fewer cells than the first.
    #[error("expected {expected} bids as on line 1, found {found}")]
    FewerBids {
        /// The first row's width.
        expected: usize,
        /// This row's width.
        found: usize,
    },
    /// A cell holds nothing.
    #[error("expected a bid from 0 to 1, found an empty cell")]
    EmptyCell,
    /// A cell holds a number outside 0 to 1, as written.
    #[error("expected a bid from 0 to 1, found {found}")]
    OutOfRange {
        /// The cell's text (its start, if long: `armada_mission::error::excerpt`).
        found: String,
    },
    /// A cell holds something not written as a number (`nan` and `inf` among them), as written.
    #[error("expected a bid from 0 to 1, found `{found}`")]
    NotANumber {
        /// The cell's text (its start, if long: `armada_mission::error::excerpt`).
        found: String,
    },
    /// The rows read do not make a bid matrix.
    #[error(transparent)]
    Matrix(#[from] MatrixError),
}

/// Parses the CSV text of a bid matrix. Cells are separated by commas, with any spaces or
/// tabs around them; blank lines may end the file but not come between rows.
pub fn parse(text: &str) -> Result<BidMatrix, CsvError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let lines: Vec<&str> = text.split('\n').map(|l| l.strip_suffix('\r').unwrap_or(l)).collect();
    let last_row = lines.iter().rposition(|l| !l.trim().is_empty());
    let Some(last_row) = last_row else {
        return Err(CsvError { line: 1, column: 1, problem: CsvProblem::EmptyFile });
    };
    let mut width: Option<usize> = None;
    let mut bids: Vec<f64> = Vec::new();
    for (n, line) in lines[..=last_row].iter().enumerate() {
        let line_no = n + 1;
        if line.trim().is_empty() {
            return Err(CsvError { line: line_no, column: 1, problem: CsvProblem::EmptyLine });
        }
        let mut count = 0;
        let mut col_chars = 0; // characters before the current cell
        for cell in line.split(',') {
            count += 1;
            let lead = cell.chars().take_while(|c| *c == ' ' || *c == '\t').count();
            let column = col_chars + lead + 1;
            let value = cell.trim_matches(|c| c == ' ' || c == '\t');
            if let Some(w) = width {
                if count > w {
                    return Err(CsvError {
                        line: line_no,
                        column,
                        problem: CsvProblem::MoreBids { expected: w },
                    });
                }
            }
            let bid = parse_bid(value).map_err(|problem| CsvError { line: line_no, column, problem })?;
            bids.push(bid);
            col_chars += cell.chars().count() + 1;
        }
        match width {
            None => width = Some(count),
            Some(w) if count < w => {
                return Err(CsvError {
                    line: line_no,
                    column: line.chars().count() + 1,
                    problem: CsvProblem::FewerBids { expected: w, found: count },
                });
            }
            Some(_) => {}
        }
    }
    let robots = width.unwrap_or(0);
    let tasks = last_row + 1;
    BidMatrix::new(tasks, robots, bids).map_err(|e| CsvError { line: 1, column: 1, problem: e.into() })
}

fn parse_bid(value: &str) -> Result<f64, CsvProblem> {
    if value.is_empty() {
        return Err(CsvProblem::EmptyCell);
    }
    let numeric = value.chars().all(|c| c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E'));
    match value.parse::<f64>() {
        Ok(b) if numeric && (0.0..=1.0).contains(&b) => Ok(if b == 0.0 { 0.0 } else { b }),
        Ok(_) if numeric => Err(CsvProblem::OutOfRange { found: excerpt(value).into_owned() }),
        _ => Err(CsvProblem::NotANumber { found: excerpt(value).into_owned() }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        parse(text).unwrap_err().to_string()
    }

    #[test]
    fn a_matrix_reads_row_by_row() {
        let m = parse("0.5, 0, 1\n0.25,0.75 ,0\r\n\n").unwrap();
        assert_eq!((m.tasks(), m.robots()), (2, 3));
        assert_eq!(m.get(0, 0), 0.5);
        assert_eq!(m.get(1, 1), 0.75);
        assert_eq!(m.get(1, 2), 0.0);
    }

    #[test]
    fn errors_name_line_and_column() {
        assert_eq!(err("0.5,0.2\n0.1, abc\n"), "2:6: expected a bid from 0 to 1, found `abc`");
        assert_eq!(err("0.5,0.2\n0.1,1.5\n"), "2:5: expected a bid from 0 to 1, found 1.5");
        assert_eq!(err("0.5,0.2\n0.1,0.2,0.3\n"), "2:9: expected 2 bids as on line 1, found more");
        assert_eq!(err("0.5,0.2\n0.1\n"), "2:4: expected 2 bids as on line 1, found 1");
        assert_eq!(err("0.5,,0.2\n"), "1:5: expected a bid from 0 to 1, found an empty cell");
        assert_eq!(err("0.5\n\n0.2\n"), "2:1: expected a row of bids, found an empty line");
        assert_eq!(err("\n \n"), "1:1: expected rows of bids, found an empty file");
        assert_eq!(err("nan\n"), "1:1: expected a bid from 0 to 1, found `nan`");
        assert_eq!(err("-0.1\n"), "1:1: expected a bid from 0 to 1, found -0.1");
    }
}

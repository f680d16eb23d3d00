//! Text for people: retrieval rankings and case summaries as the command line prints them.
//! Pure: values in, text out.

use crate::index::{Branch, FeatureMatch, Match};
use crate::store::CaseSummary;
use std::fmt::Write as _;

fn number(x: f64) -> String {
    format!("{x:.3}")
}

fn feature(f: &FeatureMatch, matched: bool) -> String {
    if matched {
        return format!("{}={}", f.feature, f.found.as_deref().unwrap_or(&f.asked));
    }
    match &f.found {
        None => format!("{} (asked {}, the case does not say)", f.feature, f.asked),
        Some(v) if f.similarity > 0.0 => {
            format!("{} (asked {}, case {}, similarity {})", f.feature, f.asked, v, number(f.similarity))
        }
        Some(v) => format!("{} (asked {}, case {})", f.feature, f.asked, v),
    }
}

/// A ranking, one block per result:
///
/// ```text
/// 1. intercept-surface  score 0.900  similarity 1.000  rating 0.50 (0 good, 0 bad)  exact branch
///    Intercept a vessel on the surface
///    matched: Task=InterceptTask, ENVIRONMENT=SURFACE
///    unmatched: none
/// ```
pub fn matches(found: &[Match]) -> String {
    if found.is_empty() {
        return "no case of that kind in the library\n".to_string();
    }
    let mut out = String::new();
    for m in found {
        let branch = match &m.branch {
            Branch::Exact => "exact branch".to_string(),
            Branch::Nearest { at } => format!("nearest branch at {at}"),
        };
        let _ = writeln!(
            out,
            "{}. {}  score {}  similarity {}  rating {}  {}",
            m.rank,
            m.case_id,
            number(m.score),
            number(m.similarity),
            m.rating,
            branch
        );
        let _ = writeln!(out, "   {} ({})", m.name, m.kind);
        let list = |fs: &[FeatureMatch], matched: bool| {
            if fs.is_empty() {
                "none".to_string()
            } else {
                fs.iter().map(|f| feature(f, matched)).collect::<Vec<_>>().join(", ")
            }
        };
        let _ = writeln!(out, "   matched: {}", list(&m.matched, true));
        let _ = writeln!(out, "   unmatched: {}", list(&m.unmatched, false));
    }
    out
}

/// The library as a table: id, kind, what it is for, rating, name.
pub fn summaries(cases: &[CaseSummary]) -> String {
    let rows: Vec<[String; 5]> = cases
        .iter()
        .map(|c| {
            [
                c.id.clone(),
                c.kind.to_string(),
                c.key.clone().unwrap_or_else(|| "-".to_string()),
                format!("{:.2}", c.rating.value()),
                c.name.clone(),
            ]
        })
        .collect();
    let header = ["ID", "KIND", "FOR", "RATING", "NAME"].map(str::to_string);
    let mut widths = header.clone().map(|h| h.len());
    for r in &rows {
        for (w, cell) in widths.iter_mut().zip(r) {
            *w = armada_mission::columns::width([*w, cell.chars().count()], 0);
        }
    }
    let mut out = String::new();
    for r in std::iter::once(&header).chain(&rows) {
        let mut line = String::new();
        for (i, (cell, w)) in r.iter().zip(widths).enumerate() {
            if i + 1 == r.len() {
                line.push_str(cell);
            } else {
                let _ = write!(line, "{cell:<w$}  ");
            }
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

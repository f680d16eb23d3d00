//! The growth plots: for each measured quantity, armada's value and its peer's against size,
//! one SVG per quantity (drawn by armada-experiment's charts).

use crate::report::Figure;
use anyhow::Context;
use armada_experiment::plot::{Chart, Point, Series, Style, to_svg};
use std::path::Path;

/// The quantity a figure measures: its name up to the size ("cnp time, 25 tasks ..." is
/// "cnp time").
fn quantity(f: &Figure) -> &str {
    f.name.split(',').next().unwrap_or(&f.name).trim()
}

fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('-') {
            out.push('-');
        }
    }
    out.trim_matches('-').to_string()
}

/// The figures of one quantity of one section, in the order measured: one chart.
struct Group<'f> {
    section: &'static str,
    quantity: String,
    figures: Vec<&'f Figure>,
}

/// The charts: one per (section, quantity) measured at two sizes or more.
pub fn charts(figures: &[Figure]) -> Vec<Chart> {
    let mut groups: Vec<Group> = Vec::new();
    for f in figures {
        let q = quantity(f).to_string();
        match groups.iter_mut().find(|g| g.section == f.section && g.quantity == q) {
            Some(g) => g.figures.push(f),
            None => groups.push(Group { section: f.section, quantity: q, figures: vec![f] }),
        }
    }
    groups
        .into_iter()
        .filter(|g| g.figures.len() >= 2)
        .map(|Group { section, quantity: q, figures: v }| {
            let ours = v.iter().map(|f| Point::at(f.size as f64, f.value)).collect();
            let peers: Vec<Point> =
                v.iter().filter_map(|f| f.peer_value.map(|p| Point::at(f.size as f64, p))).collect();
            let peer_name = v.iter().rev().find(|f| f.peer_value.is_some()).map(|f| f.peer.clone());
            let mut series =
                vec![Series { name: "armada".into(), points: ours, style: Style::Line, colour: Some(0) }];
            if let Some(name) = peer_name.filter(|_| peers.len() >= 2) {
                series.push(Series { name, points: peers, style: Style::Dashed, colour: Some(1) });
            }
            let section_short = section.split(':').next().unwrap_or(section);
            Chart {
                name: slug(&format!("{} {q}", section.split('(').next().unwrap_or(section))),
                title: format!("{section_short}: {q}"),
                subtitle: Some(section.split(':').nth(1).unwrap_or("").trim().to_string()),
                x_label: "size (log2)".into(),
                y_label: v[0].unit.to_string(),
                x_log2: true,
                y_range: None,
                series,
            }
        })
        .collect()
}

/// Writes every chart as `DIR/NAME.svg` (DIR made if missing), giving the paths written.
pub fn write(figures: &[Figure], dir: &Path) -> anyhow::Result<Vec<String>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut written = Vec::new();
    for chart in charts(figures) {
        let svg = to_svg(&chart).map_err(|e| anyhow::anyhow!("cannot draw {}: {e}", chart.name))?;
        let path = dir.join(format!("{}.svg", chart.name));
        std::fs::write(&path, svg).with_context(|| format!("cannot write {}", path.display()))?;
        written.push(path.display().to_string());
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_chart_per_quantity_with_two_sizes() {
        let f =
            |name: &str, n| Figure::new("s: x", name, n, "ms").measured(n as f64, "p", Some(2.0 * n as f64));
        let figs = vec![f("cnp time, 1", 1), f("cnp time, 2", 2), f("lonely, 3", 3)];
        let charts = charts(&figs);
        assert_eq!(charts.len(), 1);
        assert_eq!(charts[0].name, "s-x-cnp-time");
        assert_eq!(charts[0].series.len(), 2);
        let dir = std::env::temp_dir().join(format!("armada-bench-plot-{}", std::process::id()));
        let written = write(&figs, &dir).unwrap();
        assert_eq!(written.len(), 1);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

//! An SVG chart draws with no font registered: this test binary (its own process) never asks
//! for one, so plotters' `ab_glyph` text has no font at all, as on a machine without fonts.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_experiment::{goms, plot, runtime_vs_lesioned as rvl};

#[test]
fn svg_charts_need_no_font() {
    let (_, report) = goms::run().unwrap();
    let svg = plot::to_svg(&report.charts[0]).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("editor, robots = tasks") && svg.contains("minutes"));
    let config =
        rvl::Config { scenarios: vec!["intercept".into()], runs: 2, fault_rates: vec![0.0], seed: 1 };
    let (_, report) = rvl::run(&config, &|| {}).unwrap();
    for chart in &report.charts {
        plot::to_svg(chart).unwrap();
    }
}

//! Writing a report: the table, the CSV of every run, the summary and each chart as SVG (and
//! PNG where a font is found) land in the directory, whole; without a font, SVG only, said.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use armada_experiment::output::{Formats, write_report, write_report_with};
use armada_experiment::{goms, plot};

#[test]
fn a_report_is_written_whole_into_its_directory() {
    let (_, report) = goms::run().unwrap();
    let dir = std::env::temp_dir().join(format!("armada-experiment-outputs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let written = write_report(&report, &dir, Formats::default()).unwrap();
    let names: Vec<String> =
        written.files.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    for must in ["table.md", "runs.csv", "summary.json", "time.svg", "ratio.svg"] {
        assert!(names.iter().any(|n| n == must), "{must} not in {names:?}");
    }
    match plot::font() {
        plot::FontStatus::Registered { .. } => {
            assert!(names.iter().any(|n| n == "time.png"), "{names:?}");
            let png = std::fs::read(dir.join("time.png")).unwrap();
            assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
            assert!(written.warnings.is_empty());
        }
        plot::FontStatus::Missing { .. } => {
            assert!(!names.iter().any(|n| n.ends_with(".png")), "{names:?}");
            assert!(written.warnings[0].contains("SVG only"), "{:?}", written.warnings);
        }
    }
    assert_eq!(std::fs::read_to_string(dir.join("runs.csv")).unwrap(), report.runs.to_csv());
    assert_eq!(std::fs::read_to_string(dir.join("table.md")).unwrap(), report.to_markdown());
    // No temporary file is left beside them.
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().contains("armada-tmp"))
        .collect();
    assert!(leftovers.is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_directory_that_cannot_be_made_is_named() {
    let (_, report) = goms::run().unwrap();
    let file = std::env::temp_dir().join(format!("armada-experiment-not-a-dir-{}", std::process::id()));
    std::fs::write(&file, "x").unwrap();
    let e = write_report(&report, &file.join("out"), Formats::default()).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}: cannot write: ", file.join("out").display())), "{e}");
    std::fs::remove_file(&file).unwrap();
}

#[test]
fn without_a_font_the_charts_are_written_as_svg_only_and_it_says_so() {
    let (_, report) = goms::run().unwrap();
    let dir = std::env::temp_dir().join(format!("armada-experiment-no-font-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let missing = plot::FontStatus::Missing { searched: "nowhere".into() };
    let written = write_report_with(&report, &dir, Formats::default(), &missing).unwrap();
    assert!(written.files.iter().all(|p| p.extension().is_none_or(|x| x != "png")), "{:?}", written.files);
    assert!(written.files.iter().any(|p| p.ends_with("time.svg")));
    assert_eq!(
        written.warnings,
        vec![
            "no TrueType font found, so the charts are written as SVG only (PNG text needs a font; searched nowhere)"
        ]
    );
    // Asked for PNG alone, it still writes the SVGs rather than nothing.
    let png_only = Formats { svg: false, png: true };
    let written = write_report_with(&report, &dir, png_only, &missing).unwrap();
    assert!(written.files.iter().any(|p| p.ends_with("ratio.svg")));
    std::fs::remove_dir_all(&dir).unwrap();
}

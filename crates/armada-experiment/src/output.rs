//! Writing a report into a directory: `table.md` (the notes and tables), `runs.csv` (every
//! run), `summary.json`, and each chart as `NAME.svg` and `NAME.png`. This is the crate's IO,
//! and the only module that touches files (and the font search in [`crate::plot::font`]).
//! A file is written whole (to a temporary name, then renamed over), so a failed write never
//! leaves half a file.

use crate::plot;
use crate::report::Report;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// What was written, and what was not and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Written {
    /// The files written, in order.
    pub files: Vec<PathBuf>,
    /// What the reader must know: PNGs skipped for want of a font, and the like.
    pub warnings: Vec<String>,
}

/// Why a report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The directory or a file cannot be written.
    #[error("{path}: cannot write: {}", reason(.source))]
    Write {
        /// The directory or file, as given (joined with the file's name).
        path: String,
        /// What the system said.
        source: std::io::Error,
    },
    /// A chart cannot be drawn.
    #[error("{0}")]
    Chart(#[from] plot::PlotError),
    /// The summary cannot be written as JSON.
    #[error("{0}")]
    Summary(#[source] serde_json::Error),
}

fn write_whole(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let err = |source| OutputError::Write { path: path.display().to_string(), source };
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.armada-tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(err)
}

fn reason(e: &std::io::Error) -> String {
    let s = e.to_string();
    match s.find(" (os error") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

/// Which chart formats to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Formats {
    /// SVG (needs no font).
    pub svg: bool,
    /// PNG (needs a TTF; skipped with a warning if none is found).
    pub png: bool,
}

impl Default for Formats {
    fn default() -> Self {
        Formats { svg: true, png: true }
    }
}

/// Writes the report into `dir` (made if missing). PNG charts need a font ([`plot::font`]);
/// without one they are skipped with a warning and the SVGs written.
pub fn write_report(report: &Report, dir: &Path, formats: Formats) -> Result<Written, OutputError> {
    write_report_with(report, dir, formats, plot::font())
}

/// [`write_report`] with the font search's outcome given.
pub fn write_report_with(
    report: &Report,
    dir: &Path,
    formats: Formats,
    font: &plot::FontStatus,
) -> Result<Written, OutputError> {
    std::fs::create_dir_all(dir)
        .map_err(|source| OutputError::Write { path: dir.display().to_string(), source })?;
    let mut written = Written { files: Vec::new(), warnings: Vec::new() };
    let put = |name: &str, bytes: &[u8], written: &mut Written| -> Result<(), OutputError> {
        let p = dir.join(name);
        write_whole(&p, bytes)?;
        written.files.push(p);
        Ok(())
    };
    put("table.md", report.to_markdown().as_bytes(), &mut written)?;
    put("runs.csv", report.runs.to_csv().as_bytes(), &mut written)?;
    let json = serde_json::to_string_pretty(&report.json).map_err(OutputError::Summary)?;
    put("summary.json", (json + "\n").as_bytes(), &mut written)?;
    let png_ok = formats.png
        && match font {
            plot::FontStatus::Registered { .. } => true,
            plot::FontStatus::Missing { searched } => {
                written.warnings.push(format!(
                    "no TrueType font found, so the charts are written as SVG only (PNG text needs a font; searched {searched})"
                ));
                false
            }
        };
    for chart in &report.charts {
        if formats.svg || !png_ok {
            let svg = plot::to_svg(chart)?;
            put(&format!("{}.svg", chart.name), svg.as_bytes(), &mut written)?;
        }
        if png_ok {
            let png = plot::to_png(chart)?;
            put(&format!("{}.png", chart.name), &png, &mut written)?;
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::{Chart, Point, Series, Style};
    use crate::report::Table;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("armada-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    fn report() -> Report {
        let mut runs = Table::new("runs", &["trial", "value"]);
        runs.push(vec!["0".into(), "1.5".into()]);
        Report {
            experiment: "t".into(),
            title: "A test".into(),
            notes: vec!["a note".into()],
            tables: vec![runs.clone()],
            runs,
            charts: vec![Chart {
                name: "c".into(),
                title: "a chart".into(),
                subtitle: None,
                x_label: "x".into(),
                y_label: "y".into(),
                x_log2: false,
                y_range: None,
                series: vec![Series {
                    name: "s".into(),
                    points: vec![Point::at(0.0, 1.0), Point::at(1.0, 2.0)],
                    style: Style::Line,
                    colour: None,
                }],
            }],
            json: serde_json::json!({ "experiment": "t" }),
        }
    }

    #[test]
    fn without_a_font_the_charts_are_written_as_svg_and_a_warning_says_why() {
        let dir = scratch("nofont");
        let missing = plot::FontStatus::Missing { searched: "nowhere".into() };
        let w = write_report_with(&report(), &dir.join("out"), Formats { svg: false, png: true }, &missing)
            .unwrap();
        let names: Vec<String> =
            w.files.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
        assert_eq!(names, ["table.md", "runs.csv", "summary.json", "c.svg"]);
        assert_eq!(w.warnings.len(), 1);
        assert!(w.warnings[0].contains("searched nowhere"), "{}", w.warnings[0]);
        let read = |n: &str| std::fs::read_to_string(dir.join("out").join(n)).unwrap();
        assert_eq!(read("runs.csv"), "trial,value\n0,1.5\n");
        assert_eq!(read("summary.json"), "{\n  \"experiment\": \"t\"\n}\n");
        assert!(read("table.md").starts_with("# A test\n\na note\n\n## runs\n"));
        let left: Vec<_> = std::fs::read_dir(dir.join("out")).unwrap().collect();
        assert_eq!(left.len(), 4, "no temporary file is left behind");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_directory_that_cannot_be_made_is_named_with_the_reason() {
        let dir = scratch("blocked");
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("a-file");
        std::fs::write(&file, "").unwrap();
        let missing = plot::FontStatus::Missing { searched: String::new() };
        let e = write_report_with(&report(), &file.join("out"), Formats::default(), &missing)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(&format!("{}: cannot write: ", file.join("out").display())), "{e}");
        assert!(!e.contains("os error"), "the reason without the OS's error number: {e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

//! `armada export FILE --format ...`: converts a document to another format.

use super::validate::{counts, diagnostic_lines, load};
use crate::failure::Failure;
use crate::io::write_output;
use armada_mission::document::Document;
use armada_mission::export::{dot, scxml};
use armada_mission::request::{feature_data, toml_form};
use armada_mission::validate::has_errors;

/// The formats `export` writes.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum ExportFormat {
    /// Graphviz DOT (missions and plans): states as circles, transitions as arrows.
    Dot,
    /// W3C SCXML (missions and plans).
    Scxml,
    /// armada's TOML (any document).
    Toml,
    /// JSON (any document).
    Json,
    /// MissionLab's .feature.data (requests).
    FeatureData,
}

/// Arguments of `armada export`.
#[derive(clap::Args)]
pub struct Args {
    /// The document to convert; `-` reads stdin.
    pub file: String,
    /// The format to write.
    #[arg(long, value_enum)]
    pub format: ExportFormat,
    /// Where to write it (default: stdout).
    #[arg(short, long)]
    pub output: Option<String>,
}

/// Runs `armada export`.
pub fn run(args: Args) -> Result<(), Failure> {
    let (input, _, doc) = load(&args.file)?;
    let diagnostics = doc.validate();
    if has_errors(&diagnostics) {
        return Err(Failure::BadInput(format!(
            "{}{}: not exported: {} (`armada validate {}` lists them)",
            diagnostic_lines(&input.name, &diagnostics),
            input.name,
            counts(&diagnostics),
            args.file
        )));
    }
    let wrong = |what: &str| {
        Failure::bad_input(format!("{}: a {} cannot be exported as {what}", input.name, doc.kind()))
    };
    let text = match (args.format, &doc) {
        (ExportFormat::Dot, Document::Mission(m)) => dot::to_dot(m),
        (ExportFormat::Dot, Document::Plan(p)) => dot::to_dot(&p.mission()),
        (ExportFormat::Scxml, Document::Plan(p)) => scxml::to_scxml(&p.mission()),
        (ExportFormat::Toml, Document::Plan(p)) => p.to_toml(),
        (ExportFormat::Json, Document::Plan(p)) => p.to_json() + "\n",
        (ExportFormat::Dot, _) => return Err(wrong("DOT: DOT draws missions")),
        (ExportFormat::Scxml, Document::Mission(m)) => scxml::to_scxml(m),
        (ExportFormat::Scxml, _) => return Err(wrong("SCXML: SCXML holds missions")),
        (ExportFormat::FeatureData, Document::Request(r)) => {
            feature_data::write(r).map_err(|e| Failure::bad_input(format!("{}: {e}", input.name)))?
        }
        (ExportFormat::FeatureData, _) => return Err(wrong(".feature.data: it holds requests")),
        (ExportFormat::Toml, Document::Request(r)) => toml_form::write(r),
        (ExportFormat::Toml, Document::Team(t)) => t.to_toml(),
        (ExportFormat::Toml, Document::Mission(m)) => m.to_toml(),
        (ExportFormat::Json, Document::Request(r)) => r.to_json() + "\n",
        (ExportFormat::Json, Document::Team(t)) => t.to_json() + "\n",
        (ExportFormat::Json, Document::Mission(m)) => m.to_json() + "\n",
    };
    write_output(args.output.as_deref(), &text)
}

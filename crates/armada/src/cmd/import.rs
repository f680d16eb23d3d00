//! `armada import FILE.cdl`: imports a MissionLab CDL mission as an armada mission.

use super::validate::{counts, diagnostic_lines, mission_name};
use crate::failure::Failure;
use crate::io::{read_input, write_output};
use armada_mission::cdl;
use armada_mission::validate::{has_errors, validate_mission};

/// The formats `import` writes.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum MissionFormat {
    /// armada's mission TOML.
    Toml,
    /// armada's mission JSON.
    Json,
}

/// Arguments of `armada import`.
#[derive(clap::Args)]
pub struct Args {
    /// The CDL file; `-` reads stdin.
    pub file: String,
    /// Where to write the mission (default: stdout).
    #[arg(short, long)]
    pub output: Option<String>,
    /// The format to write (default: from the output's extension, else TOML).
    #[arg(long, value_enum)]
    pub format: Option<MissionFormat>,
}

/// Runs `armada import`.
pub fn run(args: Args) -> Result<(), Failure> {
    let input = read_input(&args.file)?;
    let mission = cdl::import(&mission_name(&input.path), &input.text)
        .map_err(|e| Failure::bad_input(format!("{}:{e}", input.name)))?;
    let format = args.format.unwrap_or(match &args.output {
        Some(o) if o.to_ascii_lowercase().ends_with(".json") => MissionFormat::Json,
        _ => MissionFormat::Toml,
    });
    let text = match format {
        MissionFormat::Toml => mission.to_toml(),
        MissionFormat::Json => mission.to_json() + "\n",
    };
    let diagnostics = validate_mission(&mission);
    if has_errors(&diagnostics) {
        return Err(Failure::BadInput(format!(
            "{}{}: not imported: the mission has {}",
            diagnostic_lines(&input.name, &diagnostics),
            input.name,
            counts(&diagnostics)
        )));
    }
    write_output(args.output.as_deref(), &text)?;
    if !diagnostics.is_empty() {
        #[allow(clippy::print_stderr)]
        for line in diagnostic_lines(&input.name, &diagnostics).lines() {
            eprintln!("armada: {line}");
        }
    }
    Ok(())
}

//! `armada primitives`: the catalogue of behaviours, triggers and global parameters.

use crate::failure::Failure;
use crate::io::write_output;
use armada_mission::catalogue::{Origin, ParamSpec, ParamType, Primitive, catalogue};
use armada_mission::value::fmt_number;
use std::fmt::Write as _;

/// Arguments of `armada primitives`.
#[derive(clap::Args)]
pub struct Args {
    /// Print the catalogue as JSON.
    #[arg(long)]
    pub json: bool,
}

fn allowed(p: &ParamSpec) -> String {
    let unit = p.unit.as_deref().filter(|u| !matches!(*u, "gain" | "fraction" | "map"));
    let unit = unit.map(|u| format!(" {u}")).unwrap_or_default();
    let range = match &p.ty {
        ParamType::Number { min, max } => format!("{} to {}{unit}", fmt_number(*min), fmt_number(*max)),
        ParamType::Integer { min, max } => format!("{min} to {max}"),
        ParamType::Choice { options } => options.join(" | "),
        _ => String::new(),
    };
    let default = match &p.default {
        Some(d) => format!("default {d}"),
        None => "required".to_string(),
    };
    if range.is_empty() { default } else { format!("{range}, {default}") }
}

fn table(out: &mut String, title: &str, list: &[Primitive]) {
    let _ = writeln!(out, "{title} ({}):", list.len());
    for p in list {
        let mark = if p.origin == Origin::Armada { " [armada]" } else { "" };
        let _ = writeln!(out, "  {}{mark}: {}", p.name, p.description);
        params(out, &p.params, 6);
    }
}

fn params(out: &mut String, list: &[ParamSpec], indent: usize) {
    let name_w = list.iter().map(|p| p.name.len()).max().unwrap_or(0);
    let type_w = list.iter().map(|p| p.ty.name().len()).max().unwrap_or(0);
    for p in list {
        let _ = writeln!(
            out,
            "{:indent$}{:name_w$}  {:type_w$}  {}; {}",
            "",
            p.name,
            p.ty.name(),
            allowed(p),
            p.description
        );
    }
}

/// Runs `armada primitives`.
pub fn run(args: Args) -> Result<(), Failure> {
    let cat = catalogue();
    if args.json {
        let text = serde_json::to_string_pretty(cat).map_err(|e| Failure::Internal(e.to_string()))?;
        return write_output(None, &(text + "\n"));
    }
    let mut out = String::new();
    table(&mut out, "Behaviours", &cat.behaviors);
    out.push('\n');
    table(&mut out, "Triggers", &cat.triggers);
    out.push('\n');
    let _ = writeln!(out, "Global parameters ({}):", cat.globals.len());
    params(&mut out, &cat.globals, 2);
    out.push('\n');
    let _ = writeln!(out, "Actuator settings ({}):", cat.actuator.len());
    params(&mut out, &cat.actuator, 2);
    write_output(None, &out)
}

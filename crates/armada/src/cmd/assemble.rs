//! `armada assemble --mission-type TYPE --team TEAM`: the runtime design. Retrieves the leader
//! and bidder FSAs for the mission type from the case library, adapts them to the team (the
//! bidders' deployment points), builds the FSAs of the tasks a bidder may win, and writes the
//! plan.

use crate::failure::Failure;
use crate::io::{read_input, write_output};
use armada_mission::catalogue::{ParamType, catalogue};
use armada_mission::fsa::Params;
use armada_mission::team::Team;
use armada_mission::value::Value;
use armada_planner::{RuntimeRequest, assemble_runtime, render};
use std::collections::BTreeMap;

/// Arguments of `armada assemble`.
#[derive(clap::Args)]
pub struct Args {
    /// The mission type: nmc, intercept, track or inspect.
    #[arg(long)]
    pub mission_type: String,
    /// The team file. A robot with `leader = true` leads; else a notional
    /// command-and-control UAV "leader" is added.
    #[arg(long)]
    pub team: String,
    /// Where a robot deploys (waits for auctions): ROBOT=X,Y. Default: where it starts.
    #[arg(long, value_name = "ROBOT=X,Y")]
    pub deploy: Vec<String>,
    /// A global parameter of the mission: NAME=VALUE (MaxVelocity=8, Aggressiveness=0.7).
    #[arg(long, value_name = "NAME=VALUE")]
    pub global: Vec<String>,
    /// The case library (default: $ARMADA_DB, else the XDG data directory).
    #[arg(long)]
    pub db: Option<String>,
    /// Print the plan as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write the plan document here (JSON, or TOML for a `.toml` name).
    #[arg(short, long)]
    pub output: Option<String>,
}

/// `ROBOT=X,Y` as a robot and a point.
fn parse_deploy(arg: &str) -> Result<(String, [f64; 2]), Failure> {
    let bad = || {
        Failure::bad_input(format!("--deploy: expected ROBOT=X,Y (such as usv1=600,120), found \"{arg}\""))
    };
    let (robot, at) = arg.split_once('=').ok_or_else(bad)?;
    let (x, y) = at.split_once(',').ok_or_else(bad)?;
    let (x, y): (f64, f64) = (x.trim().parse().map_err(|_| bad())?, y.trim().parse().map_err(|_| bad())?);
    if robot.trim().is_empty() || !x.is_finite() || !y.is_finite() {
        return Err(bad());
    }
    Ok((robot.trim().to_string(), [x, y]))
}

/// `NAME=VALUE` as a global parameter of the catalogue, checked against its type.
fn parse_global(arg: &str) -> Result<(String, Value), Failure> {
    let cat = catalogue();
    let names = || cat.globals.iter().map(|g| g.name.as_str()).collect::<Vec<_>>().join(", ");
    let Some((name, raw)) = arg.split_once('=') else {
        return Err(Failure::bad_input(format!(
            "--global: expected NAME=VALUE ({}), found \"{arg}\"",
            names()
        )));
    };
    let Some(spec) = cat.globals.iter().find(|g| g.name.eq_ignore_ascii_case(name.trim())) else {
        return Err(Failure::bad_input(format!(
            "--global: expected a global parameter ({}), found \"{}\"",
            names(),
            name.trim()
        )));
    };
    let wrong = || {
        Failure::bad_input(format!(
            "--global {}: expected {}, found \"{}\"",
            spec.name,
            spec.ty.expectation(spec.unit.as_deref()),
            raw.trim()
        ))
    };
    let value = match &spec.ty {
        ParamType::Number { min, max } => {
            let v: f64 = raw.trim().parse().map_err(|_| wrong())?;
            if !(v >= *min && v <= *max) {
                return Err(wrong());
            }
            Value::Float(v)
        }
        ParamType::Integer { min, max } => {
            let v: i64 = raw.trim().parse().map_err(|_| wrong())?;
            if v < *min || v > *max {
                return Err(wrong());
            }
            Value::Int(v)
        }
        ParamType::Bool => Value::Bool(raw.trim().parse().map_err(|_| wrong())?),
        ParamType::Text => Value::Text(raw.trim().to_string()),
        _ => return Err(wrong()),
    };
    Ok((spec.name.clone(), value))
}

/// Runs `armada assemble`.
pub fn run(args: Args) -> Result<(), Failure> {
    let mut deploy = BTreeMap::new();
    for d in &args.deploy {
        let (robot, at) = parse_deploy(d)?;
        if deploy.insert(robot.clone(), at).is_some() {
            return Err(Failure::bad_input(format!("--deploy: robot \"{robot}\" is deployed twice")));
        }
    }
    let mut globals = Params::new();
    for g in &args.global {
        let (name, value) = parse_global(g)?;
        globals.insert(name, value);
    }
    let team_input = read_input(&args.team)?;
    let team = Team::from_toml(&team_input.text)
        .map_err(|e| Failure::bad_input(format!("{}:{e}", team_input.name)))?;
    let store = super::cases::open(args.db.as_deref())?;
    let request = RuntimeRequest { mission_type: args.mission_type.clone(), deploy, globals };
    let plan = assemble_runtime(&request, &team, &store).map_err(|e| match e {
        armada_planner::PlanError::NoRuntimeCase { .. } | armada_planner::PlanError::NoCase { .. } => {
            Failure::PlanFailed(e.to_string())
        }
        e => Failure::bad_input(format!("{}: {e}", team_input.name)),
    })?;
    if let Some(path) = &args.output {
        let text =
            if path.to_ascii_lowercase().ends_with(".toml") { plan.to_toml() } else { plan.to_json() + "\n" };
        write_output(Some(path), &text)?;
    }
    if args.json {
        write_output(None, &(plan.to_json() + "\n"))
    } else {
        write_output(None, &render::plan_text(&plan))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deployments_and_globals_parse_or_say_what_was_expected() {
        assert_eq!(parse_deploy("usv1=600, 120").ok(), Some(("usv1".into(), [600.0, 120.0])));
        assert!(parse_deploy("usv1=600").is_err());
        assert!(parse_deploy("=1,2").is_err());
        assert_eq!(parse_global("MaxVelocity=8").ok(), Some(("MaxVelocity".into(), Value::Float(8.0))));
        let Err(Failure::BadInput(m)) = parse_global("Speed=8") else { panic!() };
        assert!(m.starts_with("--global: expected a global parameter (NumberOfRobots, MaxVelocity"), "{m}");
        let Err(Failure::BadInput(m)) = parse_global("Aggressiveness=7") else { panic!() };
        assert_eq!(m, "--global Aggressiveness: expected a number from 0.1 to 1, found \"7\"");
    }
}

//! `armada plan REQUEST --team TEAM`: the pre-mission design. Allocates the request's tasks to
//! the team by Contract Net, retrieves and adapts a case per task, and writes the plan.

use super::validate::load;
use crate::failure::Failure;
use crate::io::{read_input, write_output};
use armada_cnp::Allocator;
use armada_mission::document::Document;
use armada_mission::plan::PlanStatus;
use armada_mission::request::CnpMode;
use armada_mission::team::Team;
use armada_planner::{Options, plan_hybrid, plan_premission, render};

/// The allocators `plan` offers.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum AllocatorArg {
    /// The paper's: one auction per task, in request order; the highest bid wins.
    Cnp,
    /// The most tasks allocated, then the greatest total bid (a linear assignment).
    Optimal,
}

/// Arguments of `armada plan`.
#[derive(clap::Args)]
pub struct Args {
    /// The request: MissionLab `.feature.data`, or armada's TOML or JSON.
    pub request: String,
    /// The team file: a [[robot]] table per robot (id, vehicle, position ...).
    #[arg(long)]
    pub team: String,
    /// How tasks are allocated: cnp, one auction per task in request order (the paper's), or
    /// optimal, the most tasks and then the greatest total bid.
    #[arg(long, value_enum, default_value = "cnp")]
    pub allocator: AllocatorArg,
    /// The case library (default: $ARMADA_DB, else the XDG data directory).
    #[arg(long)]
    pub db: Option<String>,
    /// The hybrid design: the pre-mission plan whose robots keep the bidder role, so that a
    /// failed robot's task is auctioned again while the mission runs (also when the request
    /// says `cnp CNP_MODE_PREMISSION_AND_RUNTIME`).
    #[arg(long)]
    pub hybrid: bool,
    /// Print the plan as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write the plan document here (JSON, or TOML for a `.toml` name).
    #[arg(short, long)]
    pub output: Option<String>,
}

/// Runs `armada plan`.
pub fn run(args: Args) -> Result<(), Failure> {
    let (input, _, doc) = load(&args.request)?;
    let Document::Request(request) = doc else {
        return Err(Failure::bad_input(format!(
            "{}: expected a mission request, found a {}",
            input.name,
            doc.kind()
        )));
    };
    let team_input = read_input(&args.team)?;
    let team = Team::from_toml(&team_input.text)
        .map_err(|e| Failure::bad_input(format!("{}:{e}", team_input.name)))?;
    let store = super::cases::open(args.db.as_deref())?;
    let allocator = match args.allocator {
        AllocatorArg::Cnp => Allocator::Cnp,
        AllocatorArg::Optimal => Allocator::Optimal,
    };
    let hybrid = args.hybrid || request.cnp == Some(CnpMode::Hybrid);
    let options = Options { allocator };
    let plan = if hybrid {
        plan_hybrid(&request, &team, &store, &options)
    } else {
        plan_premission(&request, &team, &store, &options)
    }
    .map_err(|e| Failure::bad_input(format!("{}: {e}", input.name)))?;
    if let Some(path) = &args.output {
        let text =
            if path.to_ascii_lowercase().ends_with(".toml") { plan.to_toml() } else { plan.to_json() + "\n" };
        write_output(Some(path), &text)?;
    }
    if args.json {
        write_output(None, &(plan.to_json() + "\n"))?;
    } else {
        write_output(None, &render::plan_text(&plan))?;
    }
    match plan.status {
        PlanStatus::Ok => Ok(()),
        PlanStatus::Failed => {
            let mut lines: Vec<String> = plan
                .failures
                .iter()
                .map(|f| {
                    let fixes = if f.fixes.is_empty() {
                        String::new()
                    } else {
                        format!("; fix: {}", f.fixes.join("; or "))
                    };
                    format!("{}: task {} {}: {}{fixes}", input.name, f.task_id, f.task, f.reason)
                })
                .collect();
            lines.push(format!(
                "{}: no plan: {} of {} tasks have no robot",
                input.name,
                plan.failures.len(),
                plan.failures.len() + plan.assignments.len()
            ));
            Err(Failure::PlanFailed(lines.join("\n")))
        }
    }
}

//! `armada allocate --bids BIDS.csv [--allocator cnp|optimal] [--json]`: allocates the tasks
//! of a bid matrix that came from elsewhere (rows are tasks in auction order, columns robots,
//! 0 a refusal; ties go to the lower column) and prints the assignments, the tasks left
//! unassigned and the total. A task left unassigned makes the exit status 3, with the reason
//! on stderr.

use crate::failure::Failure;
use crate::io::{read_input, write_output};
use armada_cnp::{Allocator, BidMatrix, allocate_matrix};

/// Arguments of `armada allocate`.
#[derive(clap::Args)]
pub struct Args {
    /// The bid matrix as CSV: one line per task in auction order, one bid per robot from 0
    /// (refuse) to 1; `-` reads stdin.
    #[arg(long, value_name = "BIDS.csv")]
    pub bids: String,
    /// cnp (the paper's sequential auction) or optimal (the most tasks, then the largest
    /// total).
    #[arg(long, default_value = "cnp", value_parser = ["cnp", "optimal"])]
    pub allocator: String,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// A total without the noise of binary fractions (0.1 + 0.2 prints as 0.3).
fn tidy_total(x: f64) -> f64 {
    let r = (x * 1e12).round() / 1e12;
    if r.is_finite() { r } else { x }
}

/// Runs `armada allocate`.
pub fn run(args: Args) -> Result<(), Failure> {
    let input = read_input(&args.bids)?;
    let matrix =
        BidMatrix::from_csv(&input.text).map_err(|e| Failure::bad_input(format!("{}:{e}", input.name)))?;
    let allocator: Allocator = args.allocator.parse().map_err(Failure::bad_input)?;
    let a = allocate_matrix(&matrix, allocator);
    let total = tidy_total(a.total);
    let out = if args.json {
        // Written by hand so the keys keep this order whatever serde_json's features.
        let assignments: Vec<String> = a
            .assignments
            .iter()
            .map(|x| {
                format!("    {{\"task\": {}, \"robot\": {}, \"bid\": {}}}", x.task, x.robot, x.bid.value)
            })
            .collect();
        let unassigned: Vec<String> = a.unassigned.iter().map(|u| u.task.to_string()).collect();
        let list = if assignments.is_empty() {
            "[]".to_string()
        } else {
            format!("[\n{}\n  ]", assignments.join(",\n"))
        };
        format!(
            "{{\n  \"assignments\": {list},\n  \"unassigned\": [{}],\n  \"total\": {total}\n}}\n",
            unassigned.join(", ")
        )
    } else {
        let mut text = String::new();
        for x in &a.assignments {
            text.push_str(&format!("task {} -> robot {} (bid {})\n", x.task, x.robot, x.bid.value));
        }
        for u in &a.unassigned {
            text.push_str(&format!("task {}: unassigned ({})\n", u.task, u.reason));
        }
        text.push_str(&format!(
            "total {total} ({} of {} tasks allocated by {})\n",
            a.assignments.len(),
            matrix.tasks(),
            allocator.name()
        ));
        text
    };
    write_output(None, &out)?;
    if a.unassigned.is_empty() {
        return Ok(());
    }
    let reasons: Vec<String> = a
        .unassigned
        .iter()
        .map(|u| format!("{}: task {} is unassigned: {}", input.name, u.task, u.reason))
        .collect();
    Err(Failure::PlanFailed(reasons.join("\n")))
}

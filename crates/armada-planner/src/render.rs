//! A plan as a person reads it: who does what and why, each robot's FSA, what failed and how
//! to fix it.

use armada_mission::columns;
use armada_mission::fsa::{Fsa, Params};
use armada_mission::plan::{Plan, PlanStatus};
use armada_mission::value::fmt_number;
use std::fmt::Write as _;

/// ` {k=v, k=v}`, or nothing for no parameters.
fn braced(params: &Params) -> String {
    if params.is_empty() {
        return String::new();
    }
    let pairs: Vec<String> = params.iter().map(|(k, v)| format!("{k}={v}")).collect();
    format!(" {{{}}}", pairs.join(", "))
}

fn fsa_lines(out: &mut String, fsa: &Fsa, indent: &str) {
    for s in &fsa.states {
        let start = if s.id == fsa.start { " (start)" } else { "" };
        let run = s.run.as_ref().map(|r| format!(", runs {r}")).unwrap_or_default();
        let _ = writeln!(out, "{indent}{}{start}: {}{}{run}", s.id, s.behavior, braced(&s.params));
        for t in fsa.outgoing(&s.id) {
            let _ = writeln!(out, "{indent}  -> {} when {}{}", t.to, t.trigger, braced(&t.params));
        }
    }
}

/// The plan as text.
pub fn plan_text(plan: &Plan) -> String {
    let mut out = String::new();
    let verdict = match plan.status {
        PlanStatus::Ok => "every task has a robot",
        PlanStatus::Failed => "not every task has a robot",
    };
    let tasks = plan.assignments.len() + plan.failures.len();
    if plan.design == armada_mission::plan::Design::Runtime {
        let leader = plan.provenance.iter().find(|(_, p)| p.role == "leader").map(|(r, _)| r.as_str());
        let bidders = plan.provenance.values().filter(|p| p.role == "bidder").count();
        let _ = writeln!(
            out,
            "{}: runtime design, leader {}, {bidders} bidder{}: the leader auctions tasks as the mission finds them",
            plan.name,
            leader.unwrap_or("-"),
            if bidders == 1 { "" } else { "s" },
        );
    } else {
        let _ = writeln!(
            out,
            "{}: {} task{}, {} robot{}, allocator {}: {verdict}",
            plan.name,
            tasks,
            if tasks == 1 { "" } else { "s" },
            plan.team.robots.len(),
            if plan.team.robots.len() == 1 { "" } else { "s" },
            plan.allocator.as_deref().unwrap_or("-")
        );
    }
    if !plan.assignments.is_empty() {
        let tw =
            columns::width(plan.assignments.iter().map(|a| format!("{} {}", a.task_id, a.task).len()), 4);
        let rw = columns::width(plan.assignments.iter().map(|a| a.robot.len()), 5);
        let _ = writeln!(out, "\n  {:tw$}  {:rw$}  {:5}  why", "task", "robot", "bid");
        for a in &plan.assignments {
            let _ = writeln!(
                out,
                "  {:tw$}  {:rw$}  {:.3}  {}",
                format!("{} {}", a.task_id, a.task),
                a.robot,
                a.bid,
                a.why
            );
        }
    }
    for f in &plan.failures {
        let _ = writeln!(out, "\n  task {} {}: {}", f.task_id, f.task, f.reason);
        if !f.unmet.is_empty() {
            let _ = writeln!(out, "    no robot meets: {}", f.unmet.join(", "));
        }
        for c in &f.closest {
            let _ = writeln!(out, "    closest: {} lacks {}", c.robot, c.lacks.join(", "));
        }
        for fix in &f.fixes {
            let _ = writeln!(out, "    fix: {fix}");
        }
    }
    if !plan.warnings.is_empty() {
        out.push('\n');
    }
    for w in &plan.warnings {
        let _ = writeln!(out, "  warning: {w}");
    }
    for (robot, fsa) in &plan.robots {
        let p = plan.provenance.get(robot);
        let what = match p {
            Some(p) => {
                let task = p.task_id.and_then(|t| plan.assignments.iter().find(|a| a.task_id == t));
                let task = task.map(|a| format!("task {} {}, ", a.task_id, a.task)).unwrap_or_default();
                let case = p.case_id.as_deref().unwrap_or("-");
                let sim = p
                    .similarity
                    .map(|s| format!(" (similarity {})", fmt_number((s * 1000.0).round() / 1000.0)))
                    .unwrap_or_default();
                format!("{task}case {case}{sim}")
            }
            None => String::new(),
        };
        let _ = writeln!(out, "\nrobot {robot}: {what}");
        if let Some(p) = p {
            for m in &p.mismatched {
                let _ = writeln!(out, "  not as asked: {m}");
            }
            for a in &p.adaptations {
                let _ = writeln!(out, "  adapted: {a}");
            }
        }
        fsa_lines(&mut out, fsa, "  ");
    }
    for (name, fsa) in &plan.sub_fsas {
        match (plan.provenance.get(name), fsa.anchor) {
            (Some(p), Some(a)) => {
                let sim = p.similarity.map(|s| fmt_number((s * 1000.0).round() / 1000.0)).unwrap_or_default();
                let _ = writeln!(
                    out,
                    "\nsub-FSA {name}: case {} (similarity {sim}); [{}, {}] stands for the won task's place",
                    p.case_id.as_deref().unwrap_or("-"),
                    fmt_number(a[0]),
                    fmt_number(a[1])
                );
                for a in &p.adaptations {
                    let _ = writeln!(out, "  adapted: {a}");
                }
            }
            _ => {
                let _ = writeln!(out, "\nsub-FSA {name}:");
            }
        }
        fsa_lines(&mut out, fsa, "  ");
    }
    out
}

//! Perceptual triggers: whether a transition's condition holds this tick.

use crate::args::Args;
use crate::executor::Local;
use crate::world::{Notice, Perception};

/// What a trigger looks at.
pub struct TriggerCtx<'a> {
    /// The current time.
    pub now: f64,
    /// What the robot perceives.
    pub p: &'a Perception,
    /// The memory of the state the transition leaves.
    pub local: &'a Local,
    /// Notices received and not yet taken by a `Notified` transition.
    pub mailbox: &'a [Notice],
    /// Whether the state runs a sub-FSA that has come to its end.
    pub sub_done: bool,
    /// Whether the state runs a sub-FSA.
    pub has_sub: bool,
}

/// The outcome of a trigger that holds: whether it takes a notice from the mailbox.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fired {
    /// It holds.
    Yes,
    /// It holds on the notice at this index of the mailbox, which it takes.
    TakesNotice(usize),
}

/// Whether trigger `name` with `args` holds.
pub fn holds(name: &str, args: Args<'_>, cx: &TriggerCtx<'_>) -> Option<Fired> {
    let yes = |b: bool| b.then_some(Fired::Yes);
    let p = cx.p;
    match name {
        "Immediate" => yes(true),
        "Never" => None,
        "AtGoal" => {
            let goal = args.point("Goal_Location")?;
            yes(goal.dist(p.position) <= args.num("Goal_Tolerance"))
        }
        "Detect" | "TrackTarget" => yes(p.nearest(&args.classes("Objects")).is_some()),
        "NotDetected" | "TargetUntrackable" => yes(p.nearest(&args.classes("Objects")).is_none()),
        "Near" => {
            let d = args.num("Distance");
            yes(p.nearest(&args.classes("Objects")).is_some_and(|o| o.position.dist(p.position) <= d))
        }
        "AwayFrom" => {
            let d = args.num("Distance");
            let classes = args.classes("Objects");
            yes(!p.objects.iter().any(|o| classes.matches(&o.class) && o.position.dist(p.position) <= d))
        }
        "Wait" => yes(cx.now - cx.local.entered_at >= args.num("Delay") - 1e-9),
        "MessageSent" | "Alerted" => yes(cx.local.acted),
        "Notified" => {
            let want = args.text("notify_message");
            cx.mailbox.iter().position(|n| want.is_empty() || n.text == want).map(Fired::TakesNotice)
        }
        "TaskExited" => yes(cx.sub_done),
        "SubMissionReady" => yes(cx.has_sub),
        "TestPositive" | "TestNegative" => {
            let want = name == "TestPositive";
            let tested = cx.local.tested.as_deref()?;
            yes(p.test_results.iter().any(|(id, r)| id == tested && *r == want))
        }
        "MovedDistance" => yes(cx.local.travelled >= args.num("Distance")),
        "Holding" => yes(p.holding.as_ref().is_some_and(|h| args.classes("Objects").matches(&h.class))),
        "NotHolding" => yes(!p.holding.as_ref().is_some_and(|h| args.classes("Objects").matches(&h.class))),
        "NoProgress" => {
            let window = args.num("Delay");
            if cx.now - cx.local.entered_at < window {
                return None;
            }
            let then = cx.local.history.iter().rev().find(|(t, _)| *t <= cx.now - window)?;
            yes(then.1.dist(p.position) < args.num("Distance"))
        }
        "FuelLow" => yes(p.fuel <= args.num("fuel_fraction")),
        "FaultDetected" => yes(!p.faults.is_empty()),
        "SurveyComplete" => {
            yes(cx.local.waypoints.as_ref().is_some_and(|w| cx.local.next_waypoint >= w.len()))
        }
        // CNP triggers need a Contract Net role, which the executor refuses to run without.
        _ => None,
    }
}

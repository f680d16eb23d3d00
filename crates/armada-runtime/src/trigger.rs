//! Perceptual triggers: whether a transition's condition holds this tick.

use crate::executor::Local;
use crate::params::{P, Resolved};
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
    /// The robot's part in the Contract Net, if it has one.
    pub role: Option<&'a crate::cnp_role::Role>,
}

/// The outcome of a trigger that holds: whether it takes a notice from the mailbox.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fired {
    /// It holds.
    Yes,
    /// It holds on the notice at this index of the mailbox, which it takes.
    TakesNotice(usize),
    /// A Contract Net trigger holds and takes this news with it.
    TakesCnp(crate::cnp_role::Consume),
}

/// The triggers the runtime evaluates, resolved from their names once, when an FSA is compiled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TriggerKind {
    /// Immediate.
    Immediate,
    /// Never.
    Never,
    /// AtGoal.
    AtGoal,
    /// Detect.
    Detect,
    /// TrackTarget.
    TrackTarget,
    /// NotDetected.
    NotDetected,
    /// TargetUntrackable.
    TargetUntrackable,
    /// Near.
    Near,
    /// AwayFrom.
    AwayFrom,
    /// Wait.
    Wait,
    /// MessageSent.
    MessageSent,
    /// Alerted.
    Alerted,
    /// Notified.
    Notified,
    /// TaskExited.
    TaskExited,
    /// SubMissionReady.
    SubMissionReady,
    /// TestPositive.
    TestPositive,
    /// TestNegative.
    TestNegative,
    /// MovedDistance.
    MovedDistance,
    /// Holding.
    Holding,
    /// NotHolding.
    NotHolding,
    /// NoProgress.
    NoProgress,
    /// FuelLow.
    FuelLow,
    /// FaultDetected.
    FaultDetected,
    /// SurveyComplete.
    SurveyComplete,
    /// PathComplete.
    PathComplete,
    /// A Contract Net trigger (CNP_AuctionReady, CNP_WonTask ...), answered by the robot's
    /// CNP role.
    Cnp(CnpTrigger),
}

/// The Contract Net triggers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CnpTrigger {
    /// CNP_AuctionReady.
    AuctionReady,
    /// CNP_IsAuctionEnded.
    IsAuctionEnded,
    /// CNP_IsAuctionFailed.
    IsAuctionFailed,
    /// CNP_WonTask.
    WonTask,
    /// CNP_WonTaskIs.
    WonTaskIs,
    /// CNP_LostTask.
    LostTask,
    /// CNP_TaskChanged.
    TaskChanged,
    /// CNP_TaskCompletionNotified.
    TaskCompletionNotified,
    /// CNP_TaskRenegingNotified.
    TaskRenegingNotified,
}

impl CnpTrigger {
    fn name(self) -> &'static str {
        match self {
            CnpTrigger::AuctionReady => "CNP_AuctionReady",
            CnpTrigger::IsAuctionEnded => "CNP_IsAuctionEnded",
            CnpTrigger::IsAuctionFailed => "CNP_IsAuctionFailed",
            CnpTrigger::WonTask => "CNP_WonTask",
            CnpTrigger::WonTaskIs => "CNP_WonTaskIs",
            CnpTrigger::LostTask => "CNP_LostTask",
            CnpTrigger::TaskChanged => "CNP_TaskChanged",
            CnpTrigger::TaskCompletionNotified => "CNP_TaskCompletionNotified",
            CnpTrigger::TaskRenegingNotified => "CNP_TaskRenegingNotified",
        }
    }
}

impl TriggerKind {
    /// The kind of a catalogue trigger, if the runtime evaluates it.
    pub fn of(name: &str) -> Option<TriggerKind> {
        use TriggerKind as T;
        Some(match name {
            "Immediate" => T::Immediate,
            "Never" => T::Never,
            "AtGoal" => T::AtGoal,
            "Detect" => T::Detect,
            "TrackTarget" => T::TrackTarget,
            "NotDetected" => T::NotDetected,
            "TargetUntrackable" => T::TargetUntrackable,
            "Near" => T::Near,
            "AwayFrom" => T::AwayFrom,
            "Wait" => T::Wait,
            "MessageSent" => T::MessageSent,
            "Alerted" => T::Alerted,
            "Notified" => T::Notified,
            "TaskExited" => T::TaskExited,
            "SubMissionReady" => T::SubMissionReady,
            "TestPositive" => T::TestPositive,
            "TestNegative" => T::TestNegative,
            "MovedDistance" => T::MovedDistance,
            "Holding" => T::Holding,
            "NotHolding" => T::NotHolding,
            "NoProgress" => T::NoProgress,
            "FuelLow" => T::FuelLow,
            "FaultDetected" => T::FaultDetected,
            "SurveyComplete" => T::SurveyComplete,
            "PathComplete" => T::PathComplete,
            "CNP_AuctionReady" => T::Cnp(CnpTrigger::AuctionReady),
            "CNP_IsAuctionEnded" => T::Cnp(CnpTrigger::IsAuctionEnded),
            "CNP_IsAuctionFailed" => T::Cnp(CnpTrigger::IsAuctionFailed),
            "CNP_WonTask" => T::Cnp(CnpTrigger::WonTask),
            "CNP_WonTaskIs" => T::Cnp(CnpTrigger::WonTaskIs),
            "CNP_LostTask" => T::Cnp(CnpTrigger::LostTask),
            "CNP_TaskChanged" => T::Cnp(CnpTrigger::TaskChanged),
            "CNP_TaskCompletionNotified" => T::Cnp(CnpTrigger::TaskCompletionNotified),
            "CNP_TaskRenegingNotified" => T::Cnp(CnpTrigger::TaskRenegingNotified),
            _ => return None,
        })
    }
}

/// Whether trigger `kind` with `args` holds.
pub fn holds(kind: TriggerKind, args: &Resolved, cx: &TriggerCtx<'_>) -> Option<Fired> {
    use TriggerKind as T;
    let yes = |b: bool| b.then_some(Fired::Yes);
    let p = cx.p;
    match kind {
        T::Immediate => yes(true),
        T::Never => None,
        T::AtGoal => {
            let goal = args.point?;
            yes(goal.dist(p.position) <= args.num(P::GoalTolerance))
        }
        T::Detect | T::TrackTarget => yes(p.nearest(&args.objects).is_some()),
        T::NotDetected | T::TargetUntrackable => yes(p.nearest(&args.objects).is_none()),
        T::Near => {
            let d = args.num(P::Distance);
            yes(p.nearest(&args.objects).is_some_and(|o| o.position.dist(p.position) <= d))
        }
        T::AwayFrom => {
            let d = args.num(P::Distance);
            let classes = &args.objects;
            yes(!classes.select(&p.objects).any(|o| o.position.dist(p.position) <= d))
        }
        T::Wait => yes(cx.now - cx.local.entered_at >= args.num(P::Delay) - 1e-9),
        T::MessageSent | T::Alerted => yes(cx.local.acted),
        T::Notified => {
            let want = args.text("notify_message");
            cx.mailbox.iter().position(|n| want.is_empty() || n.text == want).map(Fired::TakesNotice)
        }
        T::TaskExited => yes(cx.sub_done),
        T::SubMissionReady => yes(cx.has_sub),
        T::TestPositive | T::TestNegative => {
            let want = kind == T::TestPositive;
            let tested = cx.local.tested.as_deref()?;
            yes(p.test_results.iter().any(|(id, r)| id == tested && *r == want))
        }
        T::MovedDistance => yes(cx.local.travelled >= args.num(P::Distance)),
        T::Holding => yes(p.holding.as_ref().is_some_and(|h| args.objects.matches(&h.class))),
        T::NotHolding => yes(!p.holding.as_ref().is_some_and(|h| args.objects.matches(&h.class))),
        T::NoProgress => {
            let window = args.num(P::Delay);
            if cx.now - cx.local.entered_at < window {
                return None;
            }
            let then = cx.local.history.iter().rev().find(|(t, _)| *t <= cx.now - window)?;
            yes(then.1.dist(p.position) < args.num(P::Distance))
        }
        T::FuelLow => yes(p.fuel <= args.num(P::FuelFraction)),
        T::FaultDetected => yes(!p.faults.is_empty()),
        T::SurveyComplete | T::PathComplete => {
            yes(cx.local.waypoints.as_ref().is_some_and(|w| cx.local.next_waypoint >= w.len()))
        }
        T::Cnp(t) => {
            let specific = args.text("cnp_task") == "CHECK_SPECIFIC_CNP_TASK";
            match cx.role?.holds(t.name(), args.text("task_name"), specific)? {
                Some(c) => Some(Fired::TakesCnp(c)),
                None => Some(Fired::Yes),
            }
        }
    }
}

//! Perceptual triggers: whether a transition's condition holds this tick.

use crate::cnp_role::{Consume, Role};
use crate::memory::StateMemory;
use crate::params::{P, Resolved};
use crate::world::{Notice, Perception};

pub use crate::cnp_role::CnpTrigger;

/// What a trigger looks at.
pub struct TriggerCtx<'a> {
    /// The tick's time, mission seconds.
    pub now: f64,
    /// What the robot perceives this tick (taken before any transition fired).
    pub p: &'a Perception,
    /// The memory of the state the transition leaves.
    pub memory: &'a StateMemory,
    /// Notices received and not yet taken by a `Notified` transition, oldest first.
    pub mailbox: &'a [Notice],
    /// Whether the state runs a sub-FSA whose innermost state is a dead end (TaskExited).
    pub sub_done: bool,
    /// Whether the state runs a sub-FSA (SubMissionReady).
    pub has_sub: bool,
    /// The robot's part in the Contract Net; `None` for a robot without one, on which every
    /// CNP trigger fails.
    pub role: Option<&'a Role>,
}

/// The outcome of a trigger that holds: whether it takes a notice from the mailbox.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fired {
    /// It holds and takes nothing.
    Yes,
    /// It holds on the notice at this index of the mailbox, which it takes.
    TakesNotice(usize),
    /// A Contract Net trigger holds and takes this news with it.
    TakesCnp(Consume),
}

/// The triggers the runtime evaluates, resolved from their names once, when an FSA is compiled.
/// "The state's objects" are those of the transition's `Objects` classes; distances are map
/// units, times mission seconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TriggerKind {
    /// Immediate: holds at once, so transitions chain within a tick (up to the hop limit).
    Immediate,
    /// Never: never holds (a state only a parent's transition leaves).
    Never,
    /// AtGoal: within `Goal_Tolerance` of `Goal_Location`; never without a location.
    AtGoal,
    /// Detect: an object of the classes is in view.
    Detect,
    /// TrackTarget: as Detect, for a target being tracked.
    TrackTarget,
    /// NotDetected: no object of the classes is in view.
    NotDetected,
    /// TargetUntrackable: as NotDetected, for a target being tracked.
    TargetUntrackable,
    /// Near: the nearest object of the classes is within `Distance`.
    Near,
    /// AwayFrom: no object of the classes is within `Distance`.
    AwayFrom,
    /// Wait: `Delay` seconds since the state was entered.
    Wait,
    /// MessageSent: the state's one act (its broadcast or notice) has been taken.
    MessageSent,
    /// Alerted: the state's one act (its alert) has been taken.
    Alerted,
    /// Notified: a notice whose text is `notify_message` (any notice, if empty) has come; it
    /// is taken from the mailbox.
    Notified,
    /// TaskExited: the sub-FSA the state runs has come to a dead end.
    TaskExited,
    /// SubMissionReady: the state runs a sub-FSA.
    SubMissionReady,
    /// TestPositive: the world answered the state's object test positive.
    TestPositive,
    /// TestNegative: the world answered the state's object test negative.
    TestNegative,
    /// MovedDistance: the path travelled since entry is at least `Distance`.
    MovedDistance,
    /// Holding: the robot holds an object of the classes.
    Holding,
    /// NotHolding: the robot holds nothing of the classes.
    NotHolding,
    /// NoProgress: the robot is less than `Distance` from where it was `Delay` seconds ago
    /// (never in the state's first `Delay` seconds).
    NoProgress,
    /// FuelLow: fuel at or below `fuel_fraction` of a full tank.
    FuelLow,
    /// FaultDetected: the robot's self-monitoring reports any fault.
    FaultDetected,
    /// SurveyComplete: the state's survey has reached its last lane's end.
    SurveyComplete,
    /// PathComplete: the state's path has reached its last waypoint.
    PathComplete,
    /// A Contract Net trigger (CNP_AuctionReady, CNP_WonTask ...), answered by the robot's
    /// CNP role.
    Cnp(CnpTrigger),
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
        T::Wait => yes(cx.now - cx.memory.track.entered_at() >= args.num(P::Delay) - 1e-9),
        T::MessageSent | T::Alerted => yes(cx.memory.act.is_taken()),
        T::Notified => {
            let want = args.text("notify_message");
            cx.mailbox.iter().position(|n| want.is_empty() || n.text == want).map(Fired::TakesNotice)
        }
        T::TaskExited => yes(cx.sub_done),
        T::SubMissionReady => yes(cx.has_sub),
        T::TestPositive | T::TestNegative => {
            let want = kind == T::TestPositive;
            let tested = cx.memory.behavior.tested.as_deref()?;
            yes(p.test_results.iter().any(|(id, r)| id == tested && *r == want))
        }
        T::MovedDistance => yes(cx.memory.track.travelled() >= args.num(P::Distance)),
        T::Holding => yes(p.holding.as_ref().is_some_and(|h| args.objects.matches(&h.class))),
        T::NotHolding => yes(!p.holding.as_ref().is_some_and(|h| args.objects.matches(&h.class))),
        T::NoProgress => {
            let window = args.num(P::Delay);
            if cx.now - cx.memory.track.entered_at() < window {
                return None;
            }
            let then = cx.memory.track.position_at_or_before(cx.now - window)?;
            yes(then.dist(p.position) < args.num(P::Distance))
        }
        T::FuelLow => yes(p.fuel <= args.num(P::FuelFraction)),
        T::FaultDetected => yes(!p.faults.is_empty()),
        T::SurveyComplete | T::PathComplete => {
            yes(cx.memory.behavior.route.as_ref().is_some_and(|route| route.is_done()))
        }
        T::Cnp(t) => {
            let specific = args.text("cnp_task") == "CHECK_SPECIFIC_CNP_TASK";
            match cx.role?.holds(t, args.text("task_name"), specific)? {
                Consume::Nothing => Some(Fired::Yes),
                c => Some(Fired::TakesCnp(c)),
            }
        }
    }
}

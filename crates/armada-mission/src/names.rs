//! The names one crate writes into a mission and another reads back: the sub-FSA that holds a
//! task's FSA (`task:NAME`, `task:NAME#ID`), the notice a task's end posts (`NAME completed.`,
//! `NAME reneged.`), and the assemblage that runs a task type (`Run_NAME`). Each is a type with
//! `Display` and `FromStr`, so the planner, the simulator and the executor cannot disagree on
//! the spelling.

use std::fmt;
use std::str::FromStr;

/// The name of the sub-FSA that holds a task's FSA in a plan: `task:NAME` for a task type a
/// runtime bidder may win (moved to the won task's place when it runs), `task:NAME#ID` for one
/// planned task of a hybrid plan.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct TaskFsaName {
    /// The task type (`InterceptTask`).
    pub task: String,
    /// The planned task's id, for a hybrid plan's own task FSA.
    pub id: Option<u32>,
}

impl TaskFsaName {
    const PREFIX: &'static str = "task:";

    /// The FSA of a task type (`task:NAME`).
    pub fn of_type(task: &str) -> TaskFsaName {
        TaskFsaName { task: task.to_string(), id: None }
    }

    /// The FSA of one planned task (`task:NAME#ID`).
    pub fn of_task(task: &str, id: u32) -> TaskFsaName {
        TaskFsaName { task: task.to_string(), id: Some(id) }
    }
}

impl fmt::Display for TaskFsaName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.id {
            Some(id) => write!(f, "{}{}#{id}", Self::PREFIX, self.task),
            None => write!(f, "{}{}", Self::PREFIX, self.task),
        }
    }
}

/// Why a name is not one of these names.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("expected {expected}, found \"{found}\"")]
pub struct NameError {
    /// The form the name should have.
    pub expected: &'static str,
    /// The name as given, which is not of that form.
    pub found: String,
}

impl NameError {
    fn new(expected: &'static str, found: &str) -> NameError {
        NameError { expected, found: found.to_string() }
    }
}

impl FromStr for TaskFsaName {
    type Err = NameError;

    fn from_str(s: &str) -> Result<TaskFsaName, NameError> {
        let bad = || NameError::new("a task FSA's name, task:NAME or task:NAME#ID", s);
        let rest = s.strip_prefix(Self::PREFIX).ok_or_else(bad)?;
        let (task, id) = match rest.split_once('#') {
            Some((task, id)) => (task, Some(id.parse::<u32>().map_err(|_| bad())?)),
            None => (rest, None),
        };
        if task.is_empty() {
            return Err(bad());
        }
        Ok(TaskFsaName { task: task.to_string(), id })
    }
}

/// How a task's run ended, as its notice says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TaskEnd {
    /// The task's FSA reached its end.
    Completed,
    /// The robot gave the task up.
    Reneged,
}

impl TaskEnd {
    fn word(self) -> &'static str {
        match self {
            TaskEnd::Completed => "completed",
            TaskEnd::Reneged => "reneged",
        }
    }
}

/// The notice a contractor's task run posts when it ends (`InterceptTask completed.`): what
/// MissionLab's won-task sub-FSA waits for with a `Notified` trigger.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TaskNotice {
    /// The task type whose run ended, as the notice writes it (`InterceptTask`).
    pub task: String,
    /// Whether the run completed the task or reneged on it.
    pub end: TaskEnd,
}

impl TaskNotice {
    /// `NAME completed.`
    pub fn completed(task: &str) -> TaskNotice {
        TaskNotice { task: task.to_string(), end: TaskEnd::Completed }
    }

    /// `NAME reneged.`
    pub fn reneged(task: &str) -> TaskNotice {
        TaskNotice { task: task.to_string(), end: TaskEnd::Reneged }
    }
}

impl fmt::Display for TaskNotice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}.", self.task, self.end.word())
    }
}

impl FromStr for TaskNotice {
    type Err = NameError;

    fn from_str(s: &str) -> Result<TaskNotice, NameError> {
        let bad = || NameError::new("a task's notice, \"NAME completed.\" or \"NAME reneged.\"", s);
        let body = s.strip_suffix('.').ok_or_else(bad)?;
        let (task, word) = body.rsplit_once(' ').ok_or_else(bad)?;
        let end =
            [TaskEnd::Completed, TaskEnd::Reneged].into_iter().find(|e| e.word() == word).ok_or_else(bad)?;
        if task.is_empty() || task.contains(' ') {
            return Err(bad());
        }
        Ok(TaskNotice { task: task.to_string(), end })
    }
}

/// The assemblage behaviour that runs a task type's FSA (`Run_InterceptTask`): the runtime
/// design's won-task sub-FSA has one per task type a bidder may win.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct RunTask {
    /// The task type (`InterceptTask`).
    pub task: String,
}

impl RunTask {
    const PREFIX: &'static str = "Run_";

    /// The behaviour that runs `task`.
    pub fn of(task: &str) -> RunTask {
        RunTask { task: task.to_string() }
    }

    /// The task type a behaviour runs, if it is a `Run_NAME` behaviour.
    pub fn task_of(behavior: &str) -> Option<&str> {
        behavior.strip_prefix(Self::PREFIX).filter(|t| !t.is_empty())
    }
}

impl fmt::Display for RunTask {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}{}", Self::PREFIX, self.task)
    }
}

impl FromStr for RunTask {
    type Err = NameError;

    fn from_str(s: &str) -> Result<RunTask, NameError> {
        RunTask::task_of(s).map(RunTask::of).ok_or_else(|| NameError::new("a task run, Run_NAME", s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_task_fsa_name_reads_back_what_it_writes() {
        for name in [TaskFsaName::of_type("EODTask"), TaskFsaName::of_task("InterceptTask", 2)] {
            assert_eq!(name.to_string().parse::<TaskFsaName>(), Ok(name));
        }
        assert_eq!(TaskFsaName::of_task("InspectTask", 7).to_string(), "task:InspectTask#7");
        assert_eq!(TaskFsaName::of_type("TrackTask").to_string(), "task:TrackTask");
    }

    #[test]
    fn names_of_other_forms_are_refused_saying_what_was_expected() {
        for bad in ["task:", "InterceptTask", "task:X#", "task:X#two", "task:#3"] {
            let e = bad.parse::<TaskFsaName>().unwrap_err();
            assert_eq!(
                e.to_string(),
                format!("expected a task FSA's name, task:NAME or task:NAME#ID, found \"{bad}\"")
            );
        }
        assert!("EODTask finished.".parse::<TaskNotice>().is_err());
        assert!("completed.".parse::<TaskNotice>().is_err());
        assert!("Run_".parse::<RunTask>().is_err());
        assert!("StartSubMission".parse::<RunTask>().is_err());
    }

    #[test]
    fn a_task_notice_reads_back_what_it_writes() {
        assert_eq!(TaskNotice::completed("EODTask").to_string(), "EODTask completed.");
        assert_eq!(TaskNotice::reneged("TrackTask").to_string(), "TrackTask reneged.");
        for n in [TaskNotice::completed("EODTask"), TaskNotice::reneged("InterceptTask")] {
            assert_eq!(n.to_string().parse::<TaskNotice>(), Ok(n));
        }
    }

    #[test]
    fn a_task_run_names_its_task_type() {
        assert_eq!(RunTask::of("EODTask").to_string(), "Run_EODTask");
        assert_eq!("Run_TrackTask".parse::<RunTask>().map(|r| r.task), Ok("TrackTask".to_string()));
        assert_eq!(RunTask::task_of("Run_InspectTask"), Some("InspectTask"));
        assert_eq!(RunTask::task_of("CNP_ExecuteWonTask"), None);
    }
}

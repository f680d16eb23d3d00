//! The report: a figure is a value measured next to its peer (or floor) in the same run, and
//! their ratio; the report prints them as a table or as one JSON object.

use serde::{Serialize, Serializer};
use std::fmt::Write as _;

/// Which way a ratio is good.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Better {
    /// A smaller ratio is better (times).
    Lower,
    /// A larger ratio is better (speed-ups, utilities, rates).
    Higher,
}

/// A goal an earlier issue set for a ratio.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Goal {
    pub bound: f64,
    /// Which side of the bound meets the goal (the bound itself does).
    pub better: Better,
}

/// Whether a figure meets its goal. In the JSON it is `met`: true, false, or null when
/// there is no goal or no ratio to judge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// No goal, or no ratio (the peer could not run).
    Unjudged,
    Met,
    Missed,
}

impl Serialize for Verdict {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Verdict::Unjudged => s.serialize_none(),
            Verdict::Met => s.serialize_some(&true),
            Verdict::Missed => s.serialize_some(&false),
        }
    }
}

impl Goal {
    /// The ratio must be at most `bound`.
    pub fn at_most(bound: f64) -> Goal {
        Goal { bound, better: Better::Lower }
    }

    /// The ratio must be at least `bound`.
    pub fn at_least(bound: f64) -> Goal {
        Goal { bound, better: Better::Higher }
    }

    /// Whether `ratio` meets the goal.
    pub fn met(&self, ratio: f64) -> bool {
        match self.better {
            Better::Lower => ratio <= self.bound,
            Better::Higher => ratio >= self.bound,
        }
    }

    fn describe(&self) -> String {
        match self.better {
            Better::Lower => format!("<= {}", self.bound),
            Better::Higher => format!(">= {}", self.bound),
        }
    }
}

/// One measured figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure {
    /// The section's heading; figures of one section are listed together, in order.
    pub section: &'static str,
    /// What was measured: the quantity, a comma, the size ("cnp time, 25 tasks ...").
    pub name: String,
    /// The size measured at (tasks, cases, robots, agents), the plots' x.
    pub size: usize,
    pub unit: &'static str,
    /// armada's value; NaN until measured.
    pub value: f64,
    pub peer: String,
    /// The peer's value in the same run, in the same unit; none when the peer could not run
    /// (python3 without scipy): the note says why.
    pub peer_value: Option<f64>,
    /// How the ratio is formed: "value / peer", or "peer / value" for a speed-up.
    pub ratio_of: &'static str,
    /// None without a peer value, or when it would divide by 0.
    pub ratio: Option<f64>,
    /// The goal an earlier issue set, if any.
    pub goal: Option<Goal>,
    pub met: Verdict,
    /// Anything a reader needs to trust the figure (same optimum, rankings equal ...).
    pub note: String,
}

impl Figure {
    /// A figure with no goal; `ratio_of` says how the ratio is formed ("value / peer" or
    /// "peer / value").
    pub fn new(section: &'static str, name: impl Into<String>, size: usize, unit: &'static str) -> Figure {
        Figure {
            section,
            name: name.into(),
            size,
            unit,
            value: f64::NAN,
            peer: String::new(),
            peer_value: None,
            ratio_of: "value / peer",
            ratio: None,
            goal: None,
            met: Verdict::Unjudged,
            note: String::new(),
        }
    }

    /// Sets the value and its peer; the ratio is value / peer.
    pub fn measured(mut self, value: f64, peer: impl Into<String>, peer_value: Option<f64>) -> Figure {
        self.value = value;
        self.peer = peer.into();
        self.peer_value = peer_value;
        self.ratio = peer_value.filter(|p| *p != 0.0).map(|p| value / p);
        self.update_met();
        self
    }

    /// Forms the ratio the other way: peer / value (a speed-up of armada over its peer).
    pub fn inverted(mut self) -> Figure {
        self.ratio_of = "peer / value";
        self.ratio = self.peer_value.filter(|_| self.value != 0.0).map(|p| p / self.value);
        self.update_met();
        self
    }

    pub fn goal(mut self, goal: Goal) -> Figure {
        self.goal = Some(goal);
        self.update_met();
        self
    }

    pub fn note(mut self, note: impl Into<String>) -> Figure {
        self.note = note.into();
        self
    }

    fn update_met(&mut self) {
        self.met = match (self.goal, self.ratio) {
            (Some(g), Some(r)) if g.met(r) => Verdict::Met,
            (Some(_), Some(_)) => Verdict::Missed,
            _ => Verdict::Unjudged,
        };
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub machine: Machine,
    /// Whether it ran in quick mode (smaller sizes, fewer repetitions).
    pub quick: bool,
    /// Every figure, in the order measured.
    pub figures: Vec<Figure>,
    /// The wall time of the whole run, in seconds.
    pub seconds: f64,
}

/// What the figures were measured on.
#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    /// The CPU model, from /proc/cpuinfo where there is one.
    pub cpu: String,
    /// Logical cores, as the OS reports them.
    pub cores: usize,
    pub os: String,
    /// The load average when the run started (the machine is shared), where known.
    pub load: Option<f64>,
}

impl Machine {
    pub fn this() -> Machine {
        let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let cpu = cpuinfo
            .lines()
            .find_map(|l| {
                l.strip_prefix("model name")
                    .and_then(|r| r.split_once(':'))
                    .map(|(_, v)| v.trim().to_string())
            })
            .unwrap_or_else(|| "unknown".into());
        let load = std::fs::read_to_string("/proc/loadavg")
            .ok()
            .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()));
        Machine {
            cpu,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            os: format!("{} {}", std::env::consts::OS, std::env::consts::ARCH),
            load,
        }
    }
}

/// The ratio's cell: two decimals, and an "x" for a speed-up (peer / value).
fn ratio_cell(f: &Figure) -> Option<String> {
    f.ratio.map(|r| format!("{r:.2}{}", if f.ratio_of == "peer / value" { "x" } else { "" }))
}

/// The goal's cell: the bound and the verdict, a miss written as `missed`.
fn goal_cell(f: &Figure, missed: &str) -> String {
    let Some(g) = f.goal else { return String::new() };
    match f.met {
        Verdict::Met => format!("{} met", g.describe()),
        Verdict::Missed => format!("{} {missed}", g.describe()),
        Verdict::Unjudged => format!("{} (no peer)", g.describe()),
    }
}

fn number(v: f64) -> String {
    if !v.is_finite() {
        "-".into()
    } else if v.abs() >= 1e6 {
        format!("{:.3e}", v)
    } else if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.4}")
    }
}

impl Report {
    /// The report as a table for a person, a section at a time.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let m = &self.machine;
        let _ = writeln!(
            out,
            "armada benchmark report ({}): {}, {} cores, {}{}",
            if self.quick { "quick" } else { "full" },
            m.cpu,
            m.cores,
            m.os,
            m.load.map(|l| format!(", load {l:.2} at start")).unwrap_or_default()
        );
        let mut section = "";
        for f in &self.figures {
            if f.section != section {
                section = f.section;
                let _ = writeln!(out, "\n{section}");
                let _ = writeln!(
                    out,
                    "  {:<44} {:>12} {:<10} {:<34} {:>12} {:>9}  goal",
                    "figure", "armada", "unit", "peer", "peer value", "ratio"
                );
            }
            let (ratio, goal) = (ratio_cell(f), goal_cell(f, "MISSED"));
            let _ = writeln!(
                out,
                "  {:<44} {:>12} {:<10} {:<34} {:>12} {:>9}  {goal}",
                f.name,
                number(f.value),
                f.unit,
                f.peer,
                f.peer_value.map_or("-".into(), number),
                ratio.unwrap_or_else(|| "-".into()),
            );
            if !f.note.is_empty() {
                let _ = writeln!(out, "  {:<44} {}", "", f.note);
            }
        }
        let _ = writeln!(
            out,
            "\nratios: \"x\" marks a speed-up (peer / armada); the others are armada / peer. {:.0} s in all.",
            self.seconds
        );
        out
    }
}

impl Report {
    /// The report as Markdown tables, a section at a time (for BENCHMARKS.md).
    pub fn markdown(&self) -> String {
        let mut out = String::new();
        let mut section = "";
        for f in &self.figures {
            if f.section != section {
                section = f.section;
                let _ = writeln!(out, "\n**{section}**\n");
                let _ = writeln!(out, "| figure | armada | peer | peer value | ratio | goal | note |");
                let _ = writeln!(out, "|---|---:|---|---:|---:|---|---|");
            }
            let ratio = ratio_cell(f).unwrap_or_else(|| "-".into());
            let goal = goal_cell(f, "**missed**");
            let _ = writeln!(
                out,
                "| {} | {} {} | {} | {} | {ratio} | {goal} | {} |",
                f.name,
                number(f.value),
                f.unit,
                f.peer,
                f.peer_value.map_or("-".into(), number),
                f.note.replace('|', "/")
            );
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ratios_and_goals() {
        let f = Figure::new("s", "a", 1, "ms").measured(2.0, "p", Some(4.0)).goal(Goal::at_most(0.6));
        assert_eq!(f.ratio, Some(0.5));
        assert_eq!(f.met, Verdict::Met);
        let f = Figure::new("s", "a", 1, "ms")
            .measured(2.0, "p", Some(4.0))
            .inverted()
            .goal(Goal::at_least(50.0));
        assert_eq!(f.ratio, Some(2.0));
        assert_eq!(f.met, Verdict::Missed);
        let f = Figure::new("s", "a", 1, "ms").measured(2.0, "p", None).goal(Goal::at_most(1.0));
        assert_eq!((f.ratio, f.met), (None, Verdict::Unjudged));
        let r = Report { machine: Machine::this(), quick: true, figures: vec![f], seconds: 1.0 };
        assert!(r.table().contains("(no peer)"));
        assert!(r.markdown().contains("| a | 2.00 ms | p | - | - | <= 1 (no peer) |  |"));
    }
}

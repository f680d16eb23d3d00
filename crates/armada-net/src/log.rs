//! The processes' log: one line per event on stderr, each starting with the process's name
//! (`armada agent usv1: ...`), so that the lines of a mission's processes can be told apart.
//!
//! Dropped messages are logged at a bounded rate ([`DropLimiter`], a pure type given the time):
//! the first [`FULL_LINES`] of each [`DropKind`] in full, then at most one line per
//! [`SUMMARY_INTERVAL_MS`] per kind counting the rest, and when the process's log goes away a
//! last count of what was not yet told and the totals. A flood of forged messages makes a
//! handful of lines, not one per message.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// How many drops of each kind are logged in full before they are counted instead.
pub const FULL_LINES: u64 = 10;

/// The least time between two counting lines of one kind, in milliseconds.
pub const SUMMARY_INTERVAL_MS: u64 = 10_000;

/// How many senders a counting line names (the others are counted).
const SENDERS_NAMED: usize = 3;

/// Why a message was dropped, as the log groups drops.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum DropKind {
    /// Not an armada envelope: truncated, other bytes, an unknown kind, trailing bytes.
    NotArmada,
    /// An envelope of another version.
    Version,
    /// No tag, and the mission has a key.
    Untagged,
    /// A tag that does not hold: forged or altered.
    BadTag,
    /// From a process that is not one of this mission's.
    Stranger,
    /// A replay: a number seen already, or an earlier life of its sender.
    Replay,
    /// A sound envelope this process does not take: the wrong sender or kind for its key, or
    /// content that does not read.
    NotTaken,
}

impl DropKind {
    /// The words after "dropped N messages" in a counting line.
    pub fn what(self) -> &'static str {
        match self {
            DropKind::NotArmada => "that were not armada messages",
            DropKind::Version => "of another envelope version",
            DropKind::Untagged => "without a tag",
            DropKind::BadTag => "with a bad tag",
            DropKind::Stranger => "from processes not of this mission",
            DropKind::Replay => "that were replays",
            DropKind::NotTaken => {
                "that this process does not take (the wrong sender, kind or content for their key)"
            }
        }
    }
}

/// One kind's drops so far.
#[derive(Debug, Default)]
struct KindCount {
    /// Every drop of the kind.
    total: u64,
    /// Drops counted, not yet told in a line.
    untold: u64,
    /// When the first untold drop came, in milliseconds.
    since: Option<u64>,
    /// When the kind's last counting line was written, in milliseconds.
    last_line: Option<u64>,
    /// The first senders of the untold drops.
    senders: BTreeSet<String>,
    /// How many of the untold drops came from other senders than those (messages, not
    /// senders: forged names are not kept).
    more_senders: u64,
}

/// Decides which dropped messages are logged: sans-IO, the time given in milliseconds (any
/// origin, never decreasing). Call [`DropLimiter::dropped`] for each drop and write the lines
/// it gives; [`DropLimiter::finish`] at the end gives the last lines.
#[derive(Debug)]
pub struct DropLimiter {
    full: u64,
    interval_ms: u64,
    kinds: BTreeMap<DropKind, KindCount>,
}

/// `12345` as `12,345`.
fn thousands(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::with_capacity(digits.len() + digits.len() / 3);
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

impl DropLimiter {
    /// Logs the first `full` drops of each kind in full, then at most one counting line per
    /// `interval_ms` per kind.
    pub fn new(full: u64, interval_ms: u64) -> DropLimiter {
        DropLimiter { full, interval_ms, kinds: BTreeMap::new() }
    }

    /// A message of `kind` from `from` was dropped at `now`: the lines to write (none, the
    /// drop's own line made by `line`, or a counting line).
    pub fn dropped(
        &mut self,
        now: u64,
        kind: DropKind,
        from: &str,
        line: impl FnOnce() -> String,
    ) -> Option<String> {
        let full = self.full;
        let interval = self.interval_ms;
        let k = self.kinds.entry(kind).or_default();
        k.total += 1;
        if k.total <= full {
            return Some(line());
        }
        k.untold += 1;
        let since = *k.since.get_or_insert(now);
        if k.senders.len() < SENDERS_NAMED || k.senders.contains(from) {
            k.senders.insert(from.to_string());
        } else {
            k.more_senders += 1;
        }
        let window_start = k.last_line.unwrap_or(since);
        if now.saturating_sub(window_start) >= interval {
            return Some(Self::tell(kind, k, now));
        }
        None
    }

    /// The counting line of a kind's untold drops, which are then told.
    fn tell(kind: DropKind, k: &mut KindCount, now: u64) -> String {
        let window_start = k.last_line.unwrap_or(k.since.unwrap_or(now));
        let secs = now.saturating_sub(window_start) as f64 / 1000.0;
        let mut senders: Vec<String> =
            k.senders
                .iter()
                .map(|s| {
                    if s.is_empty() { "messages that name no sender".to_string() } else { format!("\"{s}\"") }
                })
                .collect();
        if k.more_senders > 0 {
            senders.push(format!("{} from other senders", thousands(k.more_senders)));
        }
        let from = match senders.split_last() {
            Some((last, [])) => last.clone(),
            Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
            None => String::new(),
        };
        let line = format!(
            "dropped {} more message{} {} in the last {secs:.1} s (from {from})",
            thousands(k.untold),
            if k.untold == 1 { "" } else { "s" },
            kind.what()
        );
        k.untold = 0;
        k.since = None;
        k.last_line = Some(now);
        k.senders.clear();
        k.more_senders = 0;
        line
    }

    /// The last lines, at `now`: a counting line for each kind with drops untold, then, if any
    /// drop was counted rather than logged, the totals.
    pub fn finish(&mut self, now: u64) -> Vec<String> {
        let mut lines = Vec::new();
        for (&kind, k) in self.kinds.iter_mut() {
            if k.untold > 0 {
                lines.push(Self::tell(kind, k, now));
            }
        }
        if self.kinds.values().any(|k| k.total > self.full) {
            let all: u64 = self.kinds.values().map(|k| k.total).sum();
            let each: Vec<String> = self
                .kinds
                .iter()
                .map(|(kind, k)| format!("{} {}", thousands(k.total), kind.what()))
                .collect();
            lines.push(format!("dropped {} messages in all: {}", thousands(all), each.join("; ")));
        }
        lines
    }
}

/// A process's drop limiter and its clock; the last lines are written when the last copy of
/// the log goes away.
#[derive(Debug)]
struct Drops {
    name: String,
    start: Instant,
    limiter: DropLimiter,
}

impl Drops {
    fn now(&self) -> u64 {
        u64::try_from(self.start.elapsed().as_millis()).unwrap_or(u64::MAX)
    }
}

impl Drop for Drops {
    fn drop(&mut self) {
        let now = self.now();
        for line in self.limiter.finish(now) {
            write_line(&self.name, &line);
        }
    }
}

/// Where a process logs.
#[derive(Debug, Clone)]
pub struct Log {
    name: String,
    quiet: bool,
    drops: Arc<Mutex<Drops>>,
}

/// One write per line, so that the lines of processes sharing a stderr (the children of
/// `armada run`) never interleave.
fn write_line(name: &str, text: &str) {
    use std::io::Write;
    let _ = std::io::stderr().lock().write_all(line(name, text).as_bytes());
}

/// The line as written: the process's name, a colon, the text.
fn line(name: &str, text: &str) -> String {
    format!("{name}: {text}\n")
}

impl Log {
    /// The log of process `name`.
    pub fn new(name: impl Into<String>) -> Log {
        Log::with(name.into(), false)
    }

    /// A log that says nothing but warnings (for benchmarks).
    pub fn quiet(name: impl Into<String>) -> Log {
        Log::with(name.into(), true)
    }

    fn with(name: String, quiet: bool) -> Log {
        let drops = Drops {
            name: name.clone(),
            start: Instant::now(),
            limiter: DropLimiter::new(FULL_LINES, SUMMARY_INTERVAL_MS),
        };
        Log { name, quiet, drops: Arc::new(Mutex::new(drops)) }
    }

    /// The process's name, the start of each of its lines.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Something that happened (not written by a quiet log).
    pub fn info(&self, line: &str) {
        if !self.quiet {
            self.write(line);
        }
    }

    /// Something that went wrong (a robot that missed a step, a mismatched process).
    pub fn warn(&self, line: &str) {
        self.write(line);
    }

    /// A message of `kind` from `from` was dropped; `line` says so in full. Written at a
    /// bounded rate (see the module's doc), quiet or not.
    pub fn dropped(&self, kind: DropKind, from: &str, line: impl FnOnce() -> String) {
        // A poisoned lock only means another thread panicked while logging: the counts stand.
        let mut drops = self.drops.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let now = drops.now();
        if let Some(text) = drops.limiter.dropped(now, kind, from, line) {
            write_line(&self.name, &text);
        }
    }

    fn write(&self, text: &str) {
        write_line(&self.name, text);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_line_starts_with_the_process_name() {
        let log = Log::quiet("armada agent usv1");
        assert_eq!(log.name(), "armada agent usv1");
        assert_eq!(
            line(log.name(), "the world left the network"),
            "armada agent usv1: the world left the network\n"
        );
    }

    /// The count a counting or totals line gives first ("dropped 12,345 ...").
    fn count(line: &str) -> u64 {
        let n = line.strip_prefix("dropped ").unwrap().split(' ').next().unwrap();
        n.replace(',', "").parse().unwrap()
    }

    #[test]
    fn two_hundred_thousand_forgeries_make_a_few_lines_whose_counts_add_up() {
        let mut limiter = DropLimiter::new(FULL_LINES, SUMMARY_INTERVAL_MS);
        let mut lines = Vec::new();
        // 200,000 forged messages over 60 s of simulated time (one each 0.3 ms), from two
        // forgers, and 7 replays early on.
        for i in 0..200_000u64 {
            let now = i * 3 / 10;
            let from = if i % 2 == 0 { "mallory" } else { "trudy" };
            lines.extend(
                limiter.dropped(now, DropKind::BadTag, from, || format!("dropped a message {i}: bad tag")),
            );
            if i < 7 {
                lines.extend(
                    limiter.dropped(now, DropKind::Replay, "usv2", || format!("dropped a replay {i}")),
                );
            }
        }
        let end = 200_000 * 3 / 10;
        lines.extend(limiter.finish(end));
        let full: Vec<&String> =
            lines.iter().filter(|l| !l.contains(" more message") && !l.contains(" in all: ")).collect();
        assert_eq!(full.len(), 10 + 7, "the first ten forgeries and the seven replays in full");
        let counting: Vec<&String> = lines.iter().filter(|l| l.contains(" more message")).collect();
        // One counting line per 10 s of forgeries (at 10 s, 20 s ... 50 s), one at the end.
        assert_eq!(counting.len(), 6, "{counting:#?}");
        assert_eq!(counting.iter().map(|l| count(l)).sum::<u64>(), 200_000 - 10);
        assert_eq!(
            counting[0],
            "dropped 33,335 more messages with a bad tag in the last 10.0 s (from \"mallory\" and \"trudy\")"
        );
        let totals = lines.last().unwrap();
        assert_eq!(totals, "dropped 200,007 messages in all: 200,000 with a bad tag; 7 that were replays");
        assert_eq!(lines.len(), 10 + 7 + 6 + 1);
        let bytes: usize = lines.iter().map(|l| l.len() + 1).sum();
        println!("200,000 forgeries and 7 replays over 60 s: {} lines, {bytes} bytes", lines.len());
    }

    #[test]
    fn a_counting_line_names_three_senders_and_counts_the_others() {
        let mut limiter = DropLimiter::new(0, 1000);
        for (t, from) in ["a", "b", "c", "d", "e", "a"].into_iter().enumerate() {
            assert_eq!(limiter.dropped(t as u64, DropKind::Stranger, from, String::new), None);
        }
        let line = limiter.dropped(1000, DropKind::Stranger, "f", String::new).unwrap();
        assert_eq!(
            line,
            "dropped 7 more messages from processes not of this mission in the last 1.0 s (from \"a\", \"b\", \"c\" and 3 from other senders)"
        );
        assert_eq!(limiter.finish(1500), ["dropped 7 messages in all: 7 from processes not of this mission"]);
    }

    #[test]
    fn drops_within_the_full_allowance_need_no_totals() {
        let mut limiter = DropLimiter::new(3, 1000);
        for t in 0..3 {
            assert!(limiter.dropped(t, DropKind::Untagged, "x", || "in full".into()).is_some());
        }
        assert!(limiter.finish(10).is_empty());
    }

    #[test]
    fn thousands_are_separated() {
        assert_eq!(thousands(0), "0");
        assert_eq!(thousands(999), "999");
        assert_eq!(thousands(1000), "1,000");
        assert_eq!(thousands(1_234_567), "1,234,567");
    }
}

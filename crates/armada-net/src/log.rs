//! The processes' log: one line per event on stderr, each starting with the process's name
//! (`armada agent usv1: ...`), so that the lines of a mission's processes can be told apart.

/// Where a process logs.
#[derive(Debug, Clone)]
pub struct Log {
    name: String,
    quiet: bool,
}

impl Log {
    /// The log of process `name`.
    pub fn new(name: impl Into<String>) -> Log {
        Log { name: name.into(), quiet: false }
    }

    /// A log that says nothing but warnings (for benchmarks).
    pub fn quiet(name: impl Into<String>) -> Log {
        Log { name: name.into(), quiet: true }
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

    /// Something that went wrong (a dropped message, a robot that missed a step).
    pub fn warn(&self, line: &str) {
        self.write(line);
    }

    /// One write per line, so that the lines of processes sharing a stderr (the children of
    /// `armada run`) never interleave.
    fn write(&self, line: &str) {
        use std::io::Write;
        let _ = std::io::stderr().lock().write_all(self.line(line).as_bytes());
    }

    /// The line as written: the process's name, a colon, the text.
    fn line(&self, text: &str) -> String {
        format!("{}: {text}\n", self.name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_line_starts_with_the_process_name() {
        let log = Log::quiet("armada agent usv1");
        assert_eq!(log.name(), "armada agent usv1");
        assert_eq!(log.line("the world left the network"), "armada agent usv1: the world left the network\n");
    }
}

//! How a command fails: the message for the user and the exit status it maps to (0 success,
//! 1 a failure outside the input, 2 bad input, 3 a plan or allocation that cannot be made).

use std::fmt;
use std::process::ExitCode;

/// A command's failure.
#[derive(Debug)]
pub enum Failure {
    /// The input was wrong (exit 2): the message names the file, place and problem.
    BadInput(String),
    /// A plan or allocation cannot be made (exit 3): the message says why and what would fix it.
    PlanFailed(String),
    /// Something outside the input went wrong, such as writing the output (exit 1).
    Internal(String),
    /// The failure has been reported already (for instance as JSON on stdout); exit with
    /// this status and print nothing more.
    Reported(u8),
}

impl Failure {
    /// Bad input, with its message.
    pub fn bad_input(msg: impl fmt::Display) -> Failure {
        Failure::BadInput(msg.to_string())
    }

    /// Prints the message on stderr and gives the exit status.
    #[allow(clippy::print_stderr)]
    pub fn report(self) -> ExitCode {
        let (code, msg) = match self {
            Failure::BadInput(m) => (2, m),
            Failure::PlanFailed(m) => (3, m),
            Failure::Internal(m) => (1, m),
            Failure::Reported(code) => return ExitCode::from(code),
        };
        for line in msg.lines() {
            eprintln!("armada: {line}");
        }
        ExitCode::from(code)
    }
}

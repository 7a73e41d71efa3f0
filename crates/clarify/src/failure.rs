//! How a command fails: bad input (exit 2, the message names the place and the problem) or an
//! internal error (exit 1), per the command-line contract (DESIGN §9).

use std::process::ExitCode;

/// A failed command, classified for its exit status.
#[derive(Debug)]
pub enum Failure {
    /// The user's input was wrong; exit status 2.
    BadInput(anyhow::Error),
    /// Something went wrong inside Clarify; exit status 1.
    Internal(anyhow::Error),
}

impl Failure {
    /// Prints the error chain to stderr and returns the contract's exit status.
    pub fn report(self) -> ExitCode {
        let (err, code, label) = match self {
            Failure::BadInput(e) => (e, 2, "error"),
            Failure::Internal(e) => (e, 1, "internal error"),
        };
        eprintln!("{label}: {err}");
        for cause in err.chain().skip(1) {
            eprintln!("  caused by: {cause}");
        }
        ExitCode::from(code)
    }
}

/// Wraps any error as bad input (exit 2).
pub fn bad_input(e: impl Into<anyhow::Error>) -> Failure {
    Failure::BadInput(e.into())
}

/// Wraps any error as an internal failure (exit 1).
pub fn internal(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Internal(e.into())
}

/// The result type every command returns.
pub type CmdResult = Result<(), Failure>;

//! What the command-line tests share: the built binary, and running it for one JSON object.

#![allow(dead_code)] // each test binary uses its own subset

use assert_cmd::Command;
use serde_json::Value;

/// The `clarify` binary of this build.
pub fn clarify() -> Command {
    Command::cargo_bin("clarify").expect("the clarify binary is built")
}

/// Runs `clarify ARGS`, requires success (showing stderr otherwise) and returns its stdout.
pub fn stdout_of(args: &[&str]) -> Vec<u8> {
    let out = clarify().args(args).output().expect("runs");
    assert!(
        out.status.success(),
        "clarify {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// Runs `clarify ARGS` and parses its stdout as the one JSON object the contract promises.
pub fn json_of(args: &[&str]) -> Value {
    parse_json(&stdout_of(args))
}

/// Parses a command's stdout as one JSON object.
pub fn parse_json(stdout: &[u8]) -> Value {
    serde_json::from_slice(stdout).unwrap_or_else(|e| {
        panic!(
            "stdout is not one JSON object ({e}): {}",
            String::from_utf8_lossy(stdout)
        )
    })
}

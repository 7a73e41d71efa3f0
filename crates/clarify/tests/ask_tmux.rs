//! `clarify ask` in a real terminal: a detached tmux session (200×50) runs the dialogue, the
//! test types into it as a person would (a typo corrected with Left, Ctrl-A and Backspace),
//! reads the screen with `capture-pane`, interrupts with Ctrl-C, and checks that the journal is
//! intact and that `--resume` finishes the episode from it.
//!
//! Needs `tmux` (`.ci/run` installs it); without it the test says so on stderr and passes.

use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use assert_cmd::Command as Cli;

const INSTRUCTION: &str = "touch the green cube, but mind the ball";
/// How long one dialogue step may take on a loaded two-core machine.
const STEP_TIMEOUT: Duration = Duration::from_secs(180);

/// A private tmux server (its own socket), killed when the test ends however it ends.
struct Tmux {
    socket: String,
}

impl Tmux {
    fn new() -> Self {
        Tmux {
            socket: format!("clarify-ask-test-{}", std::process::id()),
        }
    }

    fn run(&self, args: &[&str]) -> Output {
        Command::new("tmux")
            .args(["-L", &self.socket, "-f", "/dev/null"])
            .args(args)
            .output()
            .expect("tmux runs")
    }

    fn ok(&self, args: &[&str]) {
        let out = self.run(args);
        assert!(
            out.status.success(),
            "tmux {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }

    /// Sends keys by tmux name (`C-a`, `Left`, `BSpace`, `Enter`, `C-c`).
    fn keys(&self, keys: &[&str]) {
        let mut args = vec!["send-keys", "-t", "ask"];
        args.extend_from_slice(keys);
        self.ok(&args);
    }

    /// Types text literally (no key-name lookup).
    fn type_text(&self, text: &str) {
        self.ok(&["send-keys", "-t", "ask", "-l", text]);
    }

    fn screen(&self) -> String {
        let out = self.run(&["capture-pane", "-p", "-J", "-S", "-200", "-t", "ask"]);
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    /// Waits until the screen holds `text` at least `count` times; returns the screen.
    fn wait_for(&self, text: &str, count: usize) -> String {
        let deadline = Instant::now() + STEP_TIMEOUT;
        loop {
            let screen = self.screen();
            if screen.matches(text).count() >= count {
                return screen;
            }
            assert!(
                Instant::now() < deadline,
                "'{text}' (×{count}) never appeared:\n{screen}"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.run(&["kill-server"]);
    }
}

fn tmux_missing() -> bool {
    let found = Command::new("tmux")
        .arg("-V")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !found {
        eprintln!("skipped: install tmux (see .ci/run) to run the terminal test of clarify ask");
    }
    !found
}

fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn start_ask(tmux: &Tmux, journal: &Path) {
    // The shell reports the exit status and keeps the pane open for capture-pane.
    let command = format!(
        "{} ask --scene panda:3 {} --journal {}; echo \"[exit $?]\"; sleep 600",
        shell_quote(env!("CARGO_BIN_EXE_clarify")),
        shell_quote(INSTRUCTION),
        shell_quote(&journal.display().to_string()),
    );
    tmux.ok(&[
        "new-session",
        "-d",
        "-x",
        "200",
        "-y",
        "50",
        "-s",
        "ask",
        &command,
    ]);
}

#[test]
fn ask_in_tmux_edits_lines_and_ctrl_c_leaves_a_resumable_journal() {
    if tmux_missing() {
        return;
    }
    let started = Instant::now();
    let dir = tempfile::tempdir().expect("a scratch folder");
    let journal = dir.path().join("ep.jsonl");
    let tmux = Tmux::new();
    start_ask(&tmux, &journal);

    // The first prompt is a plan to approve or a question; decline a plan to reach a question.
    let deadline = Instant::now() + STEP_TIMEOUT;
    loop {
        let screen = tmux.screen();
        if screen.contains("You: ") {
            break;
        }
        if screen.contains("Approve this plan? [y/N]") {
            tmux.type_text("no");
            tmux.keys(&["Enter"]);
            tmux.wait_for("You: ", 1);
            break;
        }
        assert!(Instant::now() < deadline, "no first prompt:\n{screen}");
        std::thread::sleep(Duration::from_millis(100));
    }

    // "the gren cube", then Left ×6 to put the missing 'e' in; Ctrl-A, a stray 'X' and
    // Backspace at the start of the line: the submitted line is "the green cube".
    tmux.type_text("the gren cube");
    tmux.keys(&["Left", "Left", "Left", "Left", "Left", "Left"]);
    tmux.type_text("e");
    tmux.keys(&["C-a"]);
    tmux.type_text("X");
    tmux.keys(&["BSpace", "Enter"]);
    let screen = tmux.wait_for("You: the green cube", 1);
    assert!(
        !screen.contains("gren"),
        "the typo reached the screen:\n{screen}"
    );

    // The next prompt (a question or a plan to approve), then Ctrl-C at it.
    let deadline = Instant::now() + STEP_TIMEOUT;
    loop {
        let screen = tmux.screen();
        let after = screen
            .rsplit_once("You: the green cube")
            .map_or("", |(_, rest)| rest);
        if after.contains("You: ") || after.contains("Approve this plan?") {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "no prompt after the answer:\n{screen}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    tmux.keys(&["C-c"]);
    let screen = tmux.wait_for("[exit ", 1);
    assert!(
        screen.contains("[exit 0]"),
        "Ctrl-C is not a clean stop:\n{screen}"
    );
    assert!(
        screen.contains("continue with --resume"),
        "Ctrl-C did not say how to go on:\n{screen}"
    );

    // Every line of the journal parses, and it holds the corrected answer.
    let contents = clarify_bal::read_journal(&journal).expect("an intact journal");
    assert!(
        contents.end.is_none(),
        "an interrupted episode has no end record"
    );
    let answers: Vec<&str> = contents
        .rounds
        .iter()
        .filter_map(|r| r.answer.as_deref())
        .collect();
    assert_eq!(answers, ["the green cube"], "{answers:?}");

    // --resume continues from the journal: approve whatever it asks until it is done.
    let out = Cli::new(env!("CARGO_BIN_EXE_clarify"))
        .args(["ask", "--scene", "panda:3", "--resume"])
        .arg(&journal)
        .write_stdin("y\n".repeat(12))
        .timeout(STEP_TIMEOUT * 2)
        .output()
        .expect("clarify ask --resume runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("Done"), "{text}");
    let resumed = clarify_bal::read_journal(&journal).expect("the resumed journal");
    assert_eq!(
        resumed.rounds.iter().find_map(|r| r.answer.as_deref()),
        Some("the green cube"),
        "resuming lost the answered round"
    );
    // The approval is journaled with the round it closes.
    assert_eq!(
        resumed.rounds.last().and_then(|r| r.approved),
        Some(true),
        "the resumed episode's approval is not in the journal"
    );
    eprintln!("ask under tmux: {:.1} s", started.elapsed().as_secs_f64());
}

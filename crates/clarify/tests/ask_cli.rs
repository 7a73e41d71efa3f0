//! `clarify ask` driven through piped input, as a script or a person at a prompt would.

mod common;
use common::clarify;

const INSTRUCTION: &str = "touch the green cube, but mind the ball";

#[test]
fn approving_the_first_plan_ends_the_dialogue_and_keeps_a_journal() {
    let dir = tempfile::tempdir().unwrap();
    let journal = dir.path().join("ep.jsonl");
    let out = clarify()
        .args(["ask", "--scene", "panda:3", INSTRUCTION, "--journal"])
        .arg(&journal)
        .write_stdin("y\n")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("I think you mean"), "{text}");
    assert!(text.contains("Done (you approved the plan)"), "{text}");
    let lines = std::fs::read_to_string(&journal).unwrap();
    assert!(lines.lines().count() >= 2, "{lines}");
}

#[test]
fn an_interrupted_dialogue_resumes_from_its_journal() {
    let dir = tempfile::tempdir().unwrap();
    let journal = dir.path().join("ep.jsonl");
    // Decline the plan, then the input ends (as Ctrl-D or Ctrl-C would) at the question.
    let out = clarify()
        .args(["ask", "--scene", "panda:3", INSTRUCTION, "--journal"])
        .arg(&journal)
        .write_stdin("no\n")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("Robot:"));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--resume"));
    let out = clarify()
        .args(["ask", "--scene", "panda:3", "--resume"])
        .arg(&journal)
        .write_stdin("no\nthe green cube\ny\n")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("Done"), "{text}");
}

#[test]
fn ask_without_an_instruction_is_bad_input() {
    let out = clarify()
        .args(["ask", "--scene", "panda"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

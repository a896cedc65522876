//! The controller's behaviour without a node: one clear line and the documented exit code.
//! (With a live node it is tested in `crates/rt-node/tests/service_controller.rs`, which needs
//! rt-node's binary; this test also makes `cargo test` build the controller's binary for it.)

use std::process::{Command, Output};

fn controller(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_elbow-controller"))
        .args(args)
        .output()
        .expect("the controller starts")
}

fn stderr_line(output: &Output) -> String {
    let text = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(text.lines().count(), 1, "not one line on stderr:\n{text}");
    text
}

#[test]
fn a_bad_command_line_is_one_line_and_exit_code_2() {
    let output = controller(&["--samples", "many"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr_line(&output).contains("--samples many"));
}

#[test]
fn a_service_that_never_appears_ends_at_the_time_limit_with_exit_code_1() {
    let service = format!("elbow-controller-test-{}/torque", std::process::id());
    let output = controller(&[&service, "--seconds", "0.3"]);
    assert_eq!(output.status.code(), Some(1));
    let line = stderr_line(&output);
    assert!(line.contains(&service), "{line}");
    assert!(line.contains("rt-node run"), "{line}");
    assert!(output.stdout.is_empty(), "printed samples from nowhere");
}

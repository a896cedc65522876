//! Issue 15 #21: errors quote the files they are about, and the quote once passed a terminal
//! escape or a bell straight to the terminal. Every error now reaches stderr as one line with
//! any control character escaped.

use std::process::Command;

#[test]
fn a_control_character_quoted_from_a_file_reaches_stderr_escaped() {
    let dir = std::env::temp_dir().join(format!("error-line-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let layer = dir.join("escape.toml");
    std::fs::write(&layer, "[model]\npreset = \"\u{1b}[2J\u{7}x\r\"\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rt-node"))
        .args(["offline", "--input", "unused.csv", "--output"])
        .arg(dir.join("out.csv"))
        .arg("--config")
        .arg(&layer)
        .output()
        .unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{stderr:?}");
    let line = stderr.strip_suffix('\n').unwrap_or(&stderr);
    assert!(line.contains("escape.toml"), "{line:?}");
    assert!(!line.chars().any(char::is_control), "{line:?}");
    assert!(line.contains("\\u{1b}"), "{line:?}");
}

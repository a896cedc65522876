//! Input files through the binary (issue 15, defects 12, 13 and 23): a command never writes over
//! a file it reads, never reads without bound, never blocks on a FIFO, and says when a recording
//! has more channels than a frame carries. Every refusal is one line with exit code 2.

#[path = "../../../tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs `rt-node args`, killing it after `limit` so that a hang fails the test instead of
/// blocking the suite.
fn rt_node_within(limit: Duration, args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rt-node"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the rt-node binary runs");
    let start = Instant::now();
    while child.try_wait().expect("try_wait").is_none() {
        if start.elapsed() > limit {
            child.kill().expect("kill");
            let output = child.wait_with_output().expect("reap");
            panic!(
                "rt-node {args:?} still ran after {limit:?}; stderr: {}",
                String::from_utf8_lossy(&output.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

fn rt_node(args: &[&str]) -> Output {
    rt_node_within(Duration::from_secs(60), args)
}

/// A temp directory removed when dropped, also when the test fails.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let dir =
            std::env::temp_dir().join(format!("rt-node-inputs-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }

    fn file(&self, name: &str, text: &str) -> PathBuf {
        let path = self.0.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Exit code 2 and one stderr line that contains every one of `needles`.
fn assert_refused(output: &Output, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "stderr: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    for needle in needles {
        assert!(stderr.contains(needle), "`{needle}` not in: {stderr}");
    }
}

/// `simulate`'s input: angles and activations on a 1 ms grid.
fn model_input() -> String {
    let mut text = String::from("time_s,elbow_angle_deg");
    for m in ["TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA"] {
        text += &format!(",{m}_activation");
    }
    text.push('\n');
    for k in 0..20 {
        text += &format!("{},{},0.1,0.1,0.1,0.2,0.2,0.2\n", k as f64 / 1000.0, 30 + k);
    }
    text
}

const DEMO: &str = include_str!("../data/demo_flexion.csv");

/// Defect 13: the output names the input, as the same path, another spelling, a symlink or a
/// hard link; the command refuses before reading and the input is unchanged.
#[test]
fn offline_refuses_to_overwrite_its_input_under_any_name() {
    let dir = TempDir::new("offline-same");
    let input = dir.file("rec.csv", DEMO);
    std::fs::create_dir(dir.0.join("sub")).unwrap();
    let spelled = dir.0.join("sub/../rec.csv");
    let symlink = dir.0.join("link.csv");
    std::os::unix::fs::symlink(&input, &symlink).unwrap();
    let hard = dir.0.join("hard.csv");
    std::fs::hard_link(&input, &hard).unwrap();
    for output in [&input, &spelled, &symlink, &hard] {
        let run = rt_node(&["offline", "--input", s(&input), "--output", s(output)]);
        assert_refused(&run, &[s(output), "overwrite"]);
        assert_eq!(std::fs::read_to_string(&input).unwrap(), DEMO, "{output:?}");
    }
    // The config is an input too.
    let config = dir.file("layer.toml", "");
    let out = dir.0.join("out.csv");
    let run = rt_node(&[
        "offline",
        "--input",
        s(&input),
        "--config",
        s(&config),
        "--output",
        s(&config),
    ]);
    assert_refused(&run, &[s(&config), "overwrite"]);
    assert!(!out.exists());
    // A distinct output is still written.
    let run = rt_node(&["offline", "--input", s(&symlink), "--output", s(&out)]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}

/// Defect 13 in the other commands that read one file and write another.
#[test]
fn simulate_calibrate_and_record_refuse_to_overwrite_an_input() {
    let dir = TempDir::new("others-same");
    let text = model_input();
    let input = dir.file("in.csv", &text);
    let link = dir.0.join("link.csv");
    std::os::unix::fs::symlink(&input, &link).unwrap();
    let run = rt_node(&[
        "simulate",
        "--model",
        "paper",
        "--input",
        s(&input),
        "--output",
        s(&link),
    ]);
    assert_refused(&run, &[s(&link), "overwrite"]);
    let run = rt_node(&["calibrate", "--input", s(&input), "--output", s(&link)]);
    assert_refused(&run, &[s(&link), "overwrite"]);
    assert_eq!(std::fs::read_to_string(&input).unwrap(), text);
    let config = dir.file("layer.toml", "");
    for command in ["calibrate", "record"] {
        let mut args = vec![command, "--config", s(&config), "--output", s(&config)];
        if command == "calibrate" {
            args.extend(["--input", s(&input)]);
        }
        let run = rt_node_within(Duration::from_secs(20), &args);
        assert_refused(&run, &[s(&config), "overwrite"]);
        assert_eq!(std::fs::read_to_string(&config).unwrap(), "", "{command}");
    }
}

/// Defect 13 for `validate --plot`: neither of the two plots may land on the reference.
#[test]
fn validate_refuses_to_plot_over_its_reference() {
    let Some(shared) = common::shared_file("reference/opensim/paper_flexion.csv") else {
        return;
    };
    let dir = TempDir::new("validate-same");
    let reference = dir.0.join("ref.csv");
    std::fs::copy(&shared, &reference).unwrap();
    let before = std::fs::read(&reference).unwrap();
    let run = rt_node(&[
        "validate",
        "--reference",
        s(&reference),
        "--plot",
        s(&reference),
    ]);
    assert_refused(&run, &[s(&reference), "overwrite"]);
    // The muscle plot goes beside the given one: `--plot fig.svg` also writes `fig_muscles.svg`.
    let beside = dir.0.join("fig_muscles.svg");
    std::fs::hard_link(&reference, &beside).unwrap();
    let plot = dir.0.join("fig.svg");
    let run = rt_node(&["validate", "--reference", s(&reference), "--plot", s(&plot)]);
    assert_refused(&run, &[s(&beside), "overwrite"]);
    assert!(!plot.exists());
    assert_eq!(std::fs::read(&reference).unwrap(), before);
}

/// Defect 12: an 8 GB sparse file and `/dev/zero`, as every input of every command that reads
/// one whole, are refused with the limit (before, `simulate`, `validate` and `calibrate` died of
/// an allocation failure, rc 134).
#[test]
fn inputs_past_the_size_limit_are_refused_naming_file_and_limit() {
    let dir = TempDir::new("too-large");
    let sparse = dir.0.join("sparse.csv");
    std::fs::File::create(&sparse)
        .unwrap()
        .set_len(8 << 30)
        .unwrap();
    let good = dir.file("in.csv", &model_input());
    let out = dir.0.join("out.csv");
    let toml = dir.0.join("out.toml");
    for big in [s(&sparse), "/dev/zero"] {
        let runs: [&[&str]; 6] = [
            &["offline", "--input", big, "--output", s(&out)],
            &[
                "offline",
                "--input",
                s(&good),
                "--config",
                big,
                "--output",
                s(&out),
            ],
            &[
                "simulate",
                "--model",
                "paper",
                "--input",
                big,
                "--output",
                s(&out),
            ],
            &[
                "simulate",
                "--model",
                "arm26",
                "--osim",
                big,
                "--input",
                s(&good),
                "--output",
                s(&out),
            ],
            &["validate", "--reference", big],
            &["calibrate", "--input", big, "--output", s(&toml)],
        ];
        for args in runs {
            let run = rt_node(args);
            assert_refused(&run, &[big, "1073741824 bytes"]);
        }
    }
    assert!(!out.exists() && !toml.exists());
}

/// Defect 23 (a): a FIFO without a writer used to block `offline` forever in `open`; now it
/// reads as an empty file, refused in one line. `rt_node_within` kills a hung child, so a
/// regression fails here instead of hanging the suite.
#[test]
fn a_fifo_without_a_writer_is_refused_not_waited_for() {
    let dir = TempDir::new("fifo");
    let fifo = dir.0.join("rec.csv");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success());
    let out = dir.0.join("out.csv");
    let runs: [&[&str]; 2] = [
        &["offline", "--input", s(&fifo), "--output", s(&out)],
        &[
            "simulate",
            "--model",
            "paper",
            "--input",
            s(&fifo),
            "--output",
            s(&out),
        ],
    ];
    for args in runs {
        let run = rt_node_within(Duration::from_secs(20), args);
        assert_refused(&run, &[s(&fifo)]);
    }
    assert!(!out.exists());
}

/// Defect 23 (b): a frame carries 16 channels; a CSV with 1000 EMG columns used the first 16
/// without a word. The output is still written, and one warning line says how many were left out.
#[test]
fn channels_past_a_frame_are_named_in_one_warning() {
    let dir = TempDir::new("wide");
    let columns = 1000;
    let mut text = String::from("time_s");
    for c in 0..columns {
        text += &format!(",ch{c}");
    }
    text.push('\n');
    for row in 0..100 {
        text += &format!("{}", row as f64 / 2000.0);
        for c in 0..columns {
            text += &format!(",{}", 1e-4 * ((row * 7 + c * 3) % 11) as f64 - 5e-4);
        }
        text.push('\n');
    }
    let input = dir.file("wide.csv", &text);
    let out = dir.0.join("out.csv");
    let run = rt_node(&["offline", "--input", s(&input), "--output", s(&out)]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    let warnings: Vec<&str> = stderr.lines().filter(|l| l.contains("984 of")).collect();
    assert_eq!(warnings.len(), 1, "{stderr}");
    assert!(
        warnings[0].starts_with(&format!("warning: {}:", s(&input))),
        "{stderr}"
    );
    assert!(std::fs::read_to_string(&out).unwrap().lines().count() > 10);
}

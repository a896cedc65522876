//! One rule for `[model] tendon` in every command (issue 12): a layer that sets only
//! `preset = "paper"` inherits `tendon = "compliant"` from the defaults. `offline` once ran it
//! silently with a rigid tendon while `calibrate` refused it; now both refuse it with the same
//! line and exit code 2, and with `tendon = "rigid"` both run.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use nms_core::Muscle;

fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("model-rule-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn rt_node(args: &[&str], layer: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rt-node"))
        .args(args)
        .arg("--config")
        .arg(layer)
        .output()
        .unwrap()
}

/// A short activation-driven calibration trial: 2 s of a slow flexion, the biceps heads active.
fn write_trial(path: &Path) {
    let mut text = String::from("time_s,elbow_angle_deg,torque_nm");
    for m in Muscle::ALL {
        text += &format!(",{}_activation", m.name());
    }
    text.push('\n');
    for k in 0..2000 {
        let t = k as f64 / 1000.0;
        let flexor = 0.2 + 0.2 * (t * std::f64::consts::PI).sin();
        text += &format!("{t},{},{}", 30.0 + 60.0 * t / 2.0, 20.0 * flexor);
        for m in Muscle::ALL {
            let a = if m.name().starts_with("BIC") || m.name() == "BRA" {
                flexor
            } else {
                0.02
            };
            text += &format!(",{a}");
        }
        text.push('\n');
    }
    std::fs::write(path, text).unwrap();
}

fn one_line(stderr: &[u8]) -> String {
    let text = String::from_utf8_lossy(stderr).trim().to_owned();
    assert_eq!(text.lines().count(), 1, "one line expected: {text}");
    text
}

#[test]
fn offline_and_calibrate_refuse_a_compliant_paper_model_alike_and_run_a_rigid_one() {
    let dir = temp_dir("paper");
    let trial = dir.join("trial.csv");
    write_trial(&trial);
    let trial = trial.to_str().unwrap();
    let paper_only = dir.join("paper.toml");
    std::fs::write(&paper_only, "[model]\npreset = \"paper\"\n").unwrap();
    let offline_out = dir.join("offline.csv");
    let offline_out = offline_out.to_str().unwrap();
    let layer_out = dir.join("fitted.toml");
    let layer_out = layer_out.to_str().unwrap();
    let offline = ["offline", "--input", trial, "--output", offline_out];
    let calibrate = ["calibrate", "--input", trial, "--output", layer_out];

    let refused_offline = rt_node(&offline, &paper_only);
    let refused_calibrate = rt_node(&calibrate, &paper_only);
    assert_eq!(refused_offline.status.code(), Some(2));
    assert_eq!(refused_calibrate.status.code(), Some(2));
    let line = one_line(&refused_offline.stderr);
    assert_eq!(line, one_line(&refused_calibrate.stderr));
    assert!(
        line.contains("[model] tendon = \"compliant\"") && line.contains("tendon = \"rigid\""),
        "{line}"
    );
    // A refused run leaves no output behind.
    assert!(!Path::new(offline_out).exists());

    let paper_rigid = dir.join("paper_rigid.toml");
    std::fs::write(
        &paper_rigid,
        "[model]\npreset = \"paper\"\ntendon = \"rigid\"\n[calibration]\nfree = [\"strength\"]\nstarts = 1\n",
    )
    .unwrap();
    let ran_offline = rt_node(&offline, &paper_rigid);
    assert!(ran_offline.status.success(), "{:?}", ran_offline);
    let ran_calibrate = rt_node(&calibrate, &paper_rigid);
    assert!(ran_calibrate.status.success(), "{:?}", ran_calibrate);
    std::fs::remove_dir_all(&dir).unwrap();
}

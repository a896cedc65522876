//! The pyomeca box-lifting C3D through `rt-node offline` with config/pyomeca_c3d.toml: a real
//! recording (one biceps and one triceps electrode, the elbow angle from markers) end to end.

#[path = "../../../tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use rt_node::columns::Columns;
use rt_node::messages::status;

fn config_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/pyomeca_c3d.toml")
}

#[test]
fn pyomeca_c3d_gives_the_marker_angle_valid_torque_and_one_biceps_excitation() {
    let Some(input) =
        common::shared_file("data/emg/pyomeca_shoulder_elbow_c3d/markers_analogs.c3d")
    else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("front-pyomeca-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let output = dir.join("out.csv");
    let run = Command::new(env!("CARGO_BIN_EXE_rt-node"))
        .arg("offline")
        .arg("--input")
        .arg(&input)
        .arg("--output")
        .arg(&output)
        .arg("--config")
        .arg(config_file())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "offline failed: {stderr}");
    // The STYLu gap is reported, not hidden.
    assert!(stderr.contains("STYLu"), "no marker-gap warning: {stderr}");

    let wanted = [
        "time_s",
        "elbow_angle_deg",
        "net_torque_nm",
        "status",
        "BIClong_excitation",
        "BICshort_excitation",
        "BRA_excitation",
        "TRIlong_excitation",
        "TRImed_excitation",
    ];
    let table = Columns::read(&output, &wanted).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    // 11,600 samples at 2 kHz = 5.8 s = 5800 ticks of 1 ms.
    assert_eq!(table.rows(), 5800);

    // The dataset README measured 25-138 deg from the same markers with numpy/ezc3d; ±1 deg
    // allows for the linear bridge of the STYLu gap and the 1 ms resampling of 100 Hz markers.
    let angle = table.column(1);
    let (lo, hi) = angle
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    assert!((24.0..=26.0).contains(&lo), "smallest angle {lo} deg");
    assert!((137.0..=139.0).contains(&hi), "largest angle {hi} deg");

    // After the 200 ms warm-up nothing is stale, unnormalised or faulty on this clean file:
    // at least 99 % of those ticks must be VALID (the margin is for isolated faults only).
    let statuses = table.column(3);
    let after_warmup = &statuses[200..];
    let valid = after_warmup
        .iter()
        .filter(|&&s| s as u32 & status::VALID != 0)
        .count();
    assert!(
        valid * 100 >= after_warmup.len() * 99,
        "{valid} of {} ticks after warm-up are VALID",
        after_warmup.len()
    );
    let torque = table.column(2);
    assert!(torque.iter().all(|t| t.is_finite()), "non-finite torque");
    // The lift moves the elbow, so the torque must too (a dead channel mapping gives ~0).
    let span = torque.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - torque.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(span > 1.0, "net torque spans only {span} N·m");

    // BIClong, BICshort and BRA are driven by the one biceps channel with one MVC: bit-identical.
    let (bic_long, bic_short, bra) = (table.column(4), table.column(5), table.column(6));
    assert_eq!(bic_long, bic_short);
    assert_eq!(bic_long, bra);
    assert_eq!(table.column(7), table.column(8), "TRIlong vs TRImed");
    assert_ne!(
        bic_long,
        table.column(7),
        "biceps and triceps on one channel"
    );

    // The MVC values are this trial's peak envelopes, so each excitation reaches 1 once. The
    // pipeline samples the envelope once per 1 ms tick (2 samples here); a 6 Hz envelope moves
    // far less than 1 % in 0.5 ms, hence >= 0.99.
    for (name, column) in [("BIClong", bic_long), ("TRIlong", table.column(7))] {
        let peak = column.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (0.99..=1.0).contains(&peak),
            "{name} peak excitation {peak}"
        );
    }
}

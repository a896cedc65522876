//! Bad files through `rt-node offline` (issue 3, acceptance 6): each gives a one-line error with
//! the file and the position at fault and exit code 2, or, where the data are still usable, a
//! warning and an output (a cut native file) or status bits on the ticks concerned (a NaN burst).
//! Never a panic. The native and CSV files are made here; the C3D ones are cut from a copy of
//! the pyomeca file in a temporary folder.

#[path = "../../../tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use nms_core::Muscle;
use rt_node::columns::Columns;
use rt_node::messages::status;
use rt_node::recording::native::{EmgBlock, JointRecord, NativeHeader, NativeRecord, NativeWriter};

const FS_HZ: f64 = 2000.0;

/// A fresh folder per test, removed by the test at the end.
fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("front-bad-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

struct Outcome {
    code: Option<i32>,
    stderr: String,
}

fn offline(input: &Path, output: &Path) -> Outcome {
    let run = Command::new(env!("CARGO_BIN_EXE_rt-node"))
        .arg("offline")
        .arg("--input")
        .arg(input)
        .arg("--output")
        .arg(output)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    Outcome {
        code: run.status.code(),
        stderr,
    }
}

/// Exit code 2 and exactly one line, `error: <file>...`; returns that line.
fn one_line_error(outcome: &Outcome, file: &Path) -> String {
    assert_eq!(outcome.code, Some(2), "stderr: {}", outcome.stderr);
    let lines: Vec<&str> = outcome.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "not one line: {:?}", outcome.stderr);
    let line = lines[0];
    assert!(line.starts_with("error: "), "{line}");
    assert!(
        line.contains(&file.display().to_string()),
        "no file: {line}"
    );
    println!("offline said: {line}");
    line.to_owned()
}

/// A band-limited-looking test signal per channel (volts), in the 20-450 Hz pass band.
fn emg_value(sample: usize, channel: usize) -> f64 {
    let t = sample as f64 / FS_HZ;
    let f_hz = 60.0 + 37.0 * channel as f64;
    1e-4 * (std::f64::consts::TAU * f_hz * t).sin()
}

fn emg_labels() -> Vec<String> {
    Muscle::ALL
        .iter()
        .map(|m| format!("{}_emg_v", m.name()))
        .collect()
}

/// An interface CSV (time_s, elbow_angle_deg, <M>_emg_v) of `n` samples at 2 kHz, as text
/// lines; line 1 is the header, sample s is on line s + 2.
fn csv_lines(n: usize) -> Vec<String> {
    let mut lines = vec![format!("time_s,elbow_angle_deg,{}", emg_labels().join(","))];
    for s in 0..n {
        let cells: Vec<String> = (0..6).map(|c| emg_value(s, c).to_string()).collect();
        lines.push(format!("{},90,{}", s as f64 / FS_HZ, cells.join(",")));
    }
    lines
}

fn write_lines(path: &Path, lines: &[String]) {
    std::fs::write(path, lines.join("\n") + "\n").unwrap();
}

/// A native file of `ticks` ms: per ms a joint state, then an EMG block of 2 samples.
fn write_native(path: &Path, ticks: usize) {
    let header = NativeHeader::new(FS_HZ, emg_labels(), vec!["V".into(); 6]);
    let mut writer = NativeWriter::create(path, &header).unwrap();
    let base_ns = 1_000_000_000_u64;
    for k in 0..ticks {
        let t_ns = base_ns + k as u64 * 1_000_000;
        writer
            .write_frame(&NativeRecord::Joint(JointRecord {
                t_ns,
                angle_rad: 1.5,
                velocity_rad_s: 0.0,
            }))
            .unwrap();
        let samples = (2 * k..2 * k + 2)
            .flat_map(|s| (0..6).map(move |c| emg_value(s, c) as f32))
            .collect();
        writer
            .write_frame(&NativeRecord::Emg(EmgBlock {
                t_ns,
                sample_rate_hz: FS_HZ as f32,
                n_channels: 6,
                samples,
            }))
            .unwrap();
    }
    writer.finish().unwrap();
}

#[test]
fn truncated_native_file_warns_and_outputs_up_to_the_last_whole_frame() {
    let dir = temp_dir("native-cut");
    let (input, output) = (dir.join("cut.emgrec"), dir.join("out.csv"));
    write_native(&input, 400);
    let whole = offline(&input, &output);
    assert_eq!(whole.code, Some(0), "{}", whole.stderr);
    assert_eq!(Columns::read(&output, &["time_s"]).unwrap().rows(), 400);

    // Cut 5 bytes off: the last EMG block (tick 399) is incomplete.
    let bytes = std::fs::read(&input).unwrap();
    std::fs::write(&input, &bytes[..bytes.len() - 5]).unwrap();
    let cut = offline(&input, &output);
    assert_eq!(cut.code, Some(0), "{}", cut.stderr);
    let lines: Vec<&str> = cut.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{:?}", cut.stderr);
    assert!(lines[0].starts_with("warning: "), "{}", lines[0]);
    println!("offline said: {}", lines[0]);
    assert!(
        lines[0].contains(&input.display().to_string()),
        "{}",
        lines[0]
    );
    // 400 joint + 399 EMG frames are whole.
    assert!(lines[0].contains("read 799 whole frames"), "{}", lines[0]);
    let rows = Columns::read(&output, &["time_s"]).unwrap().rows();
    assert_eq!(rows, 399, "ticks of the whole frames");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn corrupt_native_frame_is_an_error_naming_frame_and_byte() {
    let dir = temp_dir("native-corrupt");
    let (input, output) = (dir.join("corrupt.emgrec"), dir.join("out.csv"));
    write_native(&input, 400);
    let mut bytes = std::fs::read(&input).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x5a;
    std::fs::write(&input, &bytes).unwrap();
    let line = one_line_error(&offline(&input, &output), &input);
    assert!(line.contains("native frame "), "{line}");
    assert!(line.contains(" at byte "), "{line}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A copy of the pyomeca C3D with `damage` applied, in `dir`; `None` (skipped) without shared/.
fn damaged_c3d(dir: &Path, name: &str, damage: impl FnOnce(&mut Vec<u8>)) -> Option<PathBuf> {
    let source = common::shared_file("data/emg/pyomeca_shoulder_elbow_c3d/markers_analogs.c3d")?;
    let mut bytes = std::fs::read(source).unwrap();
    damage(&mut bytes);
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    Some(path)
}

#[test]
fn truncated_c3d_is_an_error_naming_the_byte() {
    let dir = temp_dir("c3d-cut");
    // Cut in the middle of the data section (it starts at block 29, byte 14,336).
    let Some(input) = damaged_c3d(&dir, "cut.c3d", |b| b.truncate(b.len() / 2)) else {
        return;
    };
    let line = one_line_error(&offline(&input, &dir.join("out.csv")), &input);
    assert!(line.contains("C3D byte "), "{line}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn corrupt_c3d_parameter_section_is_an_error_naming_the_byte() {
    let dir = temp_dir("c3d-corrupt");
    // The parameter section starts at block 2 (byte 512): a deterministic byte pattern over
    // bytes 600..1600 lands in the first parameters' headers.
    let Some(input) = damaged_c3d(&dir, "corrupt.c3d", |b| {
        for (i, byte) in b.iter_mut().enumerate().take(1600).skip(600) {
            *byte = ((i * 151 + 7) % 256) as u8;
        }
    }) else {
        return;
    };
    let line = one_line_error(&offline(&input, &dir.join("out.csv")), &input);
    assert!(line.contains("C3D byte "), "{line}");
    assert!(line.contains("parameter"), "{line}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn csv_bad_rows_are_errors_naming_line_and_column() {
    let dir = temp_dir("csv-bad");
    let output = dir.join("out.csv");

    let mut lines = csv_lines(1000);
    // Line 123 (sample 121): BRA_emg_v, the last column, is not a number.
    let mut cells: Vec<String> = lines[122].split(',').map(str::to_owned).collect();
    *cells.last_mut().unwrap() = "1.2.3".into();
    lines[122] = cells.join(",");
    let input = dir.join("bad_cell.csv");
    write_lines(&input, &lines);
    let line = one_line_error(&offline(&input, &output), &input);
    assert!(line.contains("line 123"), "{line}");
    assert!(line.contains("BRA_emg_v"), "{line}");

    // Line 500: a row with two cells missing.
    let mut lines = csv_lines(1000);
    let short: Vec<&str> = lines[499].split(',').take(6).collect();
    lines[499] = short.join(",");
    let input = dir.join("short_row.csv");
    write_lines(&input, &lines);
    let line = one_line_error(&offline(&input, &output), &input);
    assert!(line.contains("line 500"), "{line}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn nan_burst_in_a_csv_channel_sets_channel_fault_and_clears_valid_on_those_ticks() {
    let dir = temp_dir("csv-nan");
    let (input, output) = (dir.join("nan.csv"), dir.join("out.csv"));
    let mut lines = csv_lines(2000);
    // BIClong_emg_v (column 6) is NaN for samples 1000..1040, i.e. t = 0.5 .. 0.5195 s
    // (sample s is lines[s + 1]).
    for line in &mut lines[1001..1041] {
        let mut cells: Vec<String> = line.split(',').map(str::to_owned).collect();
        cells[5] = "NaN".into();
        *line = cells.join(",");
    }
    write_lines(&input, &lines);
    let outcome = offline(&input, &output);
    assert_eq!(outcome.code, Some(0), "{}", outcome.stderr);
    let table = Columns::read(&output, &["time_s", "status", "net_torque_nm"]).unwrap();
    assert_eq!(table.rows(), 1000);
    // Tick k takes the samples with time <= k ms: 2k-1 and 2k. Samples 1000..=1039 fall in
    // ticks 500..=520; emg-filter holds a fault 0.2 s (400 samples) past its last sample, while
    // the filters still carry the disturbance, i.e. through sample 1439, tick 720.
    let faulty: Vec<usize> = (0..table.rows())
        .filter(|&k| table.column(1)[k] as u32 & status::CHANNEL_FAULT != 0)
        .collect();
    assert_eq!(faulty, (500..=720).collect::<Vec<_>>());
    for k in 200..table.rows() {
        let bits = table.column(1)[k] as u32;
        let valid = bits & status::VALID != 0;
        assert_eq!(valid, !faulty.contains(&k), "tick {k}: status {bits:#x}");
        if !valid {
            assert_eq!(table.column(2)[k], 0.0, "tick {k}: torque when not VALID");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

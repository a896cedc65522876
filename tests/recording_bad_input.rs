//! Generated recordings, good and damaged: the C3D scaling and marker angle come out right,
//! and every damaged file gives one clear line naming file and position, never a panic.

mod recording_support;

use std::path::{Path, PathBuf};

use recording_support::{example_csv, C3dSpec};
use rt_node::config::Config;
use rt_node::recording::{Format, LoadWarning, Recording, RecordingError};

fn temp_file(name: &str, contents: &[u8]) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("recording_bad_input");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

fn load_error(name: &str, contents: &[u8]) -> String {
    let path = temp_file(name, contents);
    let e = Recording::load(&path).expect_err("damaged file must not load");
    let message = e.to_string();
    assert!(!message.contains('\n'), "one line: {message}");
    assert!(
        message.starts_with(&path.display().to_string()),
        "names the file: {message}"
    );
    message[path.display().to_string().len()..].to_string()
}

fn test_markers() -> rt_node::config::Markers {
    let mut m = Config::default().markers;
    (m.shoulder, m.elbow, m.wrist) = ("SHO".into(), "ELB".into(), "WRI".into());
    m
}

#[test]
fn generated_c3d_gives_volts_after_offset_scale_and_gen_scale() {
    let spec = C3dSpec::example();
    let path = temp_file("good.c3d", &spec.build());
    let r = Recording::load_with_markers(&path, &test_markers()).unwrap();
    assert_eq!(r.emg.sample_rate_hz, 400.0); // 100 Hz × 4 samples per frame
    assert_eq!(r.emg.n_samples(), 40);
    assert_eq!(r.emg.labels, ["Biceps.EMG1", "Triceps.EMG2"]);
    assert_eq!(r.emg.units, ["V", "V"]);
    for (i, pair) in r.emg.samples.chunks(2).enumerate() {
        let (raw0, raw1) = (spec.analog[2 * i] as f64, spec.analog[2 * i + 1] as f64);
        // (raw − OFFSET) × SCALE × GEN_SCALE; the second channel is in mV.
        assert_eq!(pair[0], (raw0 - 1.0) * 2.0 * 0.5);
        assert_eq!(pair[1], raw1 * 1.0 * 0.5 * 1e-3);
    }
    let angle = r.angle.unwrap();
    let expected: Vec<f64> = (0..10).map(|f| 90.0 * f as f64 / 9.0).collect();
    for (a, e) in angle.elbow_angle_deg.iter().zip(&expected) {
        // The spec's f32 coordinates limit the angle to about 1e-4°.
        assert!((a - e).abs() < 1e-3, "{a} vs {e}");
    }
    assert!(r.warnings.is_empty());
}

#[test]
fn c3d_marker_gaps_are_bridged_linearly_and_reported() {
    let mut spec = C3dSpec::example();
    for f in 3..=5 {
        spec.points[f * 3 + 2][3] = -1.0; // wrist invalid (negative residual)
    }
    spec.points[7 * 3 + 2] = [f32::NAN, f32::NAN, f32::NAN, 0.0]; // NaN, as the pyomeca file marks gaps
    let path = temp_file("gaps.c3d", &spec.build());
    let r = Recording::load_with_markers(&path, &test_markers()).unwrap();
    assert_eq!(
        r.warnings,
        [LoadWarning::MarkerGaps {
            label: "S:WRI".into(),
            missing_frames: 4,
            longest_gap_frames: 3
        }]
    );
    let angle = r.angle.unwrap();
    // The wrist moves on a circle, so the chord between frames 2 and 6 is shorter than the
    // arm: the bridged angle differs from the true 40° at frame 4, but lies between its ends.
    let a4 = angle.elbow_angle_deg[4];
    assert!(
        a4 > angle.elbow_angle_deg[2] && a4 < angle.elbow_angle_deg[6],
        "{a4}"
    );
    assert!((a4 - 40.0).abs() < 0.5, "{a4}");
}

#[test]
fn c3d_without_the_configured_markers_loads_the_emg_and_says_why_there_is_no_angle() {
    let path = temp_file("other_markers.c3d", &C3dSpec::example().build());
    let r = Recording::load(&path).unwrap(); // default labels: ACRO_tip, …
    assert!(r.angle.is_none());
    assert_eq!(
        r.warnings[0].to_string(),
        "no elbow angle: shoulder marker `ACRO_tip`: not in the file"
    );
}

#[test]
fn truncated_c3d_is_an_error_naming_the_byte_and_never_panics() {
    let bytes = C3dSpec::example().build();
    let message = load_error("cut.c3d", &bytes[..bytes.len() - 10]);
    assert!(message.contains("C3D byte"), "{message}");
    assert!(message.contains("data frame 10"), "{message}");
    let path = Path::new("cut.c3d");
    let markers = test_markers();
    for cut in 0..bytes.len() {
        let e = Recording::from_bytes(&bytes[..cut], path, Format::C3d, &markers).unwrap_err();
        assert!(matches!(e, RecordingError::C3d { .. }), "cut at {cut}: {e}");
    }
}

#[test]
fn corrupt_c3d_bytes_never_panic() {
    let bytes = C3dSpec::example().build();
    let markers = test_markers();
    let mut errors = 0;
    for at in 0..bytes.len() {
        for value in [0x00, 0x7f, 0x80, 0xff] {
            let mut damaged = bytes.clone();
            damaged[at] = value;
            if let Err(e) =
                Recording::from_bytes(&damaged, Path::new("x.c3d"), Format::C3d, &markers)
            {
                assert!(!e.to_string().contains('\n'), "byte {at} = {value}: {e}");
                errors += 1;
            }
        }
    }
    assert!(errors > 0);
    let mut wrong_processor = bytes.clone();
    wrong_processor[512 + 3] = 99;
    let message = load_error("processor.c3d", &wrong_processor);
    assert_eq!(
        message,
        ": C3D byte 515, processor type: 99, expected 84, 85 or 86"
    );
    let mut wrong_key = bytes;
    wrong_key[1] = 0x51;
    let message = load_error("key.c3d", &wrong_key);
    assert_eq!(message, ": C3D byte 1, header key: 0x51, expected 0x50");
}

#[test]
fn c3d_with_an_erased_or_foreign_parameter_section_is_an_error() {
    let bytes = C3dSpec::example().build();
    // Erased flash reads 0xFF: keep the 4-byte section header (processor type), blank the rest
    // of the first parameter block. It used to load from the header alone with no angle.
    let mut erased = bytes.clone();
    erased[512 + 4..1024].fill(0xff);
    assert_eq!(
        load_error("erased.c3d", &erased),
        ": C3D byte 519, parameter offset to next: -1: records only point forward"
    );
    // The same bytes with the POINT group renamed: well formed, but not a file a writer makes.
    let at = bytes
        .windows(5)
        .position(|w| w == b"POINT")
        .expect("the example has a POINT group");
    let mut foreign = bytes;
    foreign[at..at + 5].copy_from_slice(b"PUNKT");
    assert_eq!(
        load_error("foreign.c3d", &foreign),
        ": C3D byte 512, parameter section: no POINT group"
    );
}

#[test]
fn csv_non_numeric_cell_names_line_and_column() {
    let mut text = example_csv();
    text = text.replacen("0.003,33,", "0.003,33,abc", 1);
    let line = text.lines().position(|l| l.contains("abc")).unwrap() + 1;
    let cell = text
        .lines()
        .nth(line - 1)
        .unwrap()
        .split(',')
        .nth(2)
        .unwrap()
        .to_string();
    let message = load_error("bad_cell.csv", text.as_bytes());
    assert_eq!(
        message,
        format!(": line {line}, column 3 (`BIClong_emg_v`): `{cell}` is not a number")
    );
}

#[test]
fn csv_missing_time_column_names_the_header_line() {
    let text = example_csv().replacen("time_s", "t", 1);
    assert_eq!(
        load_error("no_time.csv", text.as_bytes()),
        ": line 1: missing column `time_s`"
    );
}

#[test]
fn csv_missing_cell_names_line_and_count() {
    let mut lines: Vec<String> = example_csv().lines().map(str::to_string).collect();
    lines[5] = lines[5].rsplit_once(',').unwrap().0.to_string(); // drop the last cell
    let message = load_error("short_row.csv", lines.join("\n").as_bytes());
    assert_eq!(message, ": line 6: 3 cells, expected 4");
}

#[test]
fn csv_empty_emg_cell_names_line_and_column() {
    let mut lines: Vec<String> = example_csv().lines().map(str::to_string).collect();
    let cells: Vec<&str> = lines[9].split(',').collect();
    lines[9] = format!("{},{},,{}", cells[0], cells[1], cells[3]);
    let message = load_error("empty_cell.csv", lines.join("\n").as_bytes());
    assert_eq!(message, ": line 10, column 3 (`BIClong_emg_v`): empty cell");
}

#[test]
fn sto_bad_cell_names_line_and_column() {
    let text = "version=1\nnRows=2\nnColumns=2\ninDegrees=yes\nendheader\ntime\tr_elbow_flex\n0\t1\n0.01\t1..5\n";
    assert_eq!(
        load_error("bad.sto", text.as_bytes()),
        ": line 8, column 2 (`r_elbow_flex`): `1..5` is not a number"
    );
    let text = "version=1\ninDegrees=yes\ntime\tx\n0\t1\n";
    assert_eq!(
        load_error("no_end.sto", text.as_bytes()),
        ": line 4: no `endheader` line"
    );
}

#[test]
fn unknown_format_and_missing_file_are_one_line_errors() {
    assert!(load_error("data.bin", b"\x01\x02\x03").contains("unknown recording format"));
    let missing = Path::new(env!("CARGO_TARGET_TMPDIR")).join("does_not_exist.csv");
    let e = Recording::load(&missing).unwrap_err();
    assert!(
        e.to_string()
            .starts_with(&format!("{}: cannot read:", missing.display())),
        "{e}"
    );
}

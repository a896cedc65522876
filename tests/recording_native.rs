//! The native format: bit-exact round trip, truncation read up to the last whole frame and
//! reported, any flipped byte an error naming the frame.

use std::path::{Path, PathBuf};

use rt_node::messages::TorqueSample;
use rt_node::recording::native::{
    EmgBlock, JointRecord, NativeFile, NativeHeader, NativeRecord, NativeWriter,
};
use rt_node::recording::{LoadWarning, Recording, RecordingError};

fn temp_path(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("recording_native");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn header() -> NativeHeader {
    NativeHeader::new(
        2000.0,
        vec!["BIClong_emg_v".into(), "TRIlong_emg_v".into()],
        vec!["V".into(), "V".into()],
    )
}

/// EMG blocks of 2 channels (4 samples each, contiguous at 2 kHz), joint states and torques,
/// with values whose bits a lossy encoding would change.
fn records() -> Vec<NativeRecord> {
    let t0_ns = 1_000_000_000u64;
    let mut out = Vec::new();
    for k in 0..6u64 {
        let samples = (0..8)
            .map(|i| ((k * 8 + i) as f32 * 0.37).sin() * 1e-3 + f32::EPSILON * i as f32)
            .collect();
        out.push(NativeRecord::Emg(EmgBlock {
            t_ns: t0_ns + k * 2_000_000,
            sample_rate_hz: 2000.0,
            n_channels: 2,
            samples,
        }));
        out.push(NativeRecord::Joint(JointRecord {
            t_ns: t0_ns + k * 2_000_000,
            angle_rad: 0.1 + k as f64 * 0.123456789012345,
            velocity_rad_s: -1.0 / 3.0,
        }));
        out.push(NativeRecord::Torque(TorqueSample {
            seq: k,
            t_ns: t0_ns + k * 1_000_000,
            emg_t_ns: t0_ns,
            torque_nm: 1.0 / 7.0,
            flexor_nm: 5e-324, // subnormal
            extensor_nm: -0.0,
            angle_rad: std::f64::consts::PI,
            status: 0x81,
            n_muscles: 6,
            activation: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.0, 0.0],
            force_n: [f32::MAX, f32::MIN_POSITIVE, 1.5, 2.5, 3.5, 4.5, 0.0, 0.0],
        }));
    }
    out
}

fn write(path: &Path, records: &[NativeRecord]) -> Vec<u8> {
    let mut writer = NativeWriter::create(path, &header()).unwrap();
    for r in records {
        writer.write_frame(r).unwrap();
    }
    assert_eq!(writer.finish().unwrap(), records.len() as u64);
    std::fs::read(path).unwrap()
}

/// Byte offset where each frame starts, and the end of the file, found by walking lengths.
fn frame_offsets(bytes: &[u8]) -> Vec<usize> {
    let header_len = u32::from_le_bytes(bytes[10..14].try_into().unwrap()) as usize;
    let mut offsets = vec![18 + header_len];
    while *offsets.last().unwrap() < bytes.len() {
        let at = *offsets.last().unwrap();
        let len = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        offsets.push(at + 12 + len);
    }
    offsets
}

#[test]
fn round_trip_is_bit_exact() {
    let path = temp_path("round_trip.emgrec");
    let written = records();
    let bytes = write(&path, &written);
    let file = NativeFile::read(&path).unwrap();
    assert_eq!(file.header, header());
    assert_eq!(file.truncation, None);
    assert_eq!(file.records, written);
    // Bit-exact, including -0.0 and the subnormal that == would not tell apart: writing the
    // read records again gives the same bytes.
    let again = write(&temp_path("round_trip_again.emgrec"), &file.records);
    assert_eq!(again, bytes);
    // A NaN with a payload survives too.
    let nan = f32::from_bits(0x7fc0_1234);
    let block = NativeRecord::Emg(EmgBlock {
        t_ns: 5,
        sample_rate_hz: 2000.0,
        n_channels: 2,
        samples: vec![nan, -0.0],
    });
    let path = temp_path("nan.emgrec");
    write(&path, std::slice::from_ref(&block));
    let NativeRecord::Emg(read) = &NativeFile::read(&path).unwrap().records[0] else {
        panic!("not EMG")
    };
    assert_eq!(read.samples[0].to_bits(), 0x7fc0_1234);
    assert_eq!(read.samples[1].to_bits(), (-0.0f32).to_bits());
}

#[test]
fn recording_from_native_concatenates_emg_and_reads_the_angle() {
    let path = temp_path("recording.emgrec");
    write(&path, &records());
    let r = Recording::load(&path).unwrap();
    assert_eq!(r.emg.n_channels(), 2);
    assert_eq!(r.emg.n_samples(), 24);
    assert_eq!(r.emg.t0_s, 1.0);
    let NativeRecord::Emg(first) = &records()[0] else {
        unreachable!()
    };
    assert_eq!(r.emg.samples[3], first.samples[3] as f64);
    let angle = r.angle.unwrap();
    assert_eq!(angle.times_s.len(), 6);
    assert!((angle.elbow_angle_deg[0] - 0.1f64.to_degrees()).abs() < 1e-12);
    assert!(r.warnings.is_empty());
}

#[test]
fn a_gap_between_emg_blocks_is_filled_with_nan_and_reported() {
    let mut recs: Vec<NativeRecord> = records()
        .into_iter()
        .filter(|r| matches!(r, NativeRecord::Emg(_)))
        .collect();
    recs.remove(2); // 4 samples missing before what is now frame 2
    let path = temp_path("gap.emgrec");
    write(&path, &recs);
    let r = Recording::load(&path).unwrap();
    assert_eq!(r.emg.n_samples(), 24);
    assert!(r.emg.samples[16..24].iter().all(|v| v.is_nan()));
    assert_eq!(
        r.warnings,
        [LoadWarning::EmgGap {
            frame_index: 2,
            missing_samples: 4
        }]
    );
}

/// Issue 15, defect 6: the bound is on all gaps together. With 2 channels it is 2^23 samples;
/// gaps of 3 000 000 samples each pass twice, and the third, which would bring the filling to
/// 9 000 000, is refused, naming that frame's own byte offset.
#[test]
fn emg_gaps_are_bounded_in_total_not_each() {
    let gap_samples = 3_000_000_u64;
    let recs: Vec<NativeRecord> = (0..4_u64)
        .map(|k| {
            NativeRecord::Emg(EmgBlock {
                // Each block is 2 samples (1 ms) long at 2 kHz.
                t_ns: 1_000_000_000 + k * (gap_samples + 2) * 500_000,
                sample_rate_hz: 2000.0,
                n_channels: 2,
                samples: vec![1e-4; 4],
            })
        })
        .collect();
    let path = temp_path("gaps_in_total.emgrec");
    let bytes = write(&path, &recs);
    let err = Recording::load(&path).unwrap_err().to_string();
    let frame_3 = frame_offsets(&bytes)[3];
    assert!(
        err.contains(&format!("native frame 3 at byte {frame_3}:")),
        "{err}"
    );
    assert!(err.contains("(3000000 samples at 2000 Hz)"), "{err}");
    assert!(err.contains("bounded by 8388608 samples"), "{err}");
    // One gap fewer is within the bound: filled with NaN and reported per gap.
    write(&path, &recs[..3]);
    let r = Recording::load(&path).unwrap();
    assert_eq!(r.emg.n_samples() as u64, 3 * 2 + 2 * gap_samples);
    assert_eq!(r.warnings.len(), 2);
}

#[test]
fn a_cut_file_reads_up_to_the_last_whole_frame_and_says_so() {
    let path = temp_path("whole.emgrec");
    let bytes = write(&path, &records());
    let offsets = frame_offsets(&bytes);
    let cut_path = temp_path("cut.emgrec");
    for cut in offsets[0]..bytes.len() {
        let whole_frames = offsets.iter().filter(|&&o| o <= cut).count() - 1;
        let file = NativeFile::parse(&bytes[..cut], &cut_path)
            .unwrap_or_else(|e| panic!("cut at {cut}: {e}"));
        assert_eq!(file.records.len(), whole_frames, "cut at {cut}");
        assert_eq!(file.records[..], records()[..whole_frames]);
        let at_boundary = offsets.contains(&cut);
        assert_eq!(file.truncation.is_some(), !at_boundary, "cut at {cut}");
        if let Some(t) = file.truncation {
            assert_eq!(
                (t.frames_read as usize, t.byte_offset as usize),
                (whole_frames, offsets[whole_frames])
            );
            assert_eq!(t.bytes_ignored as usize, cut - offsets[whole_frames]);
        }
    }
    // Through Recording::load the truncation is a warning, never silent.
    std::fs::write(&cut_path, &bytes[..bytes.len() - 3]).unwrap();
    let r = Recording::load(&cut_path).unwrap();
    let last = offsets.len() - 2;
    assert_eq!(
        r.warnings,
        [LoadWarning::Truncated {
            frames_read: last as u64,
            byte_offset: offsets[last] as u64,
            bytes_ignored: (bytes.len() - 3 - offsets[last]) as u64
        }]
    );
    assert!(
        r.warnings[0]
            .to_string()
            .starts_with("truncated: read 17 whole frames"),
        "{}",
        r.warnings[0]
    );
}

#[test]
fn a_flipped_byte_is_an_error_naming_its_frame() {
    let path = temp_path("flip.emgrec");
    let bytes = write(&path, &records());
    let offsets = frame_offsets(&bytes);
    for at in 0..bytes.len() {
        let mut damaged = bytes.clone();
        damaged[at] ^= 0x10;
        let result = NativeFile::parse(&damaged, &path);
        if at < offsets[0] {
            assert!(
                matches!(result, Err(RecordingError::NativeHeader { .. })),
                "byte {at}: {result:?}"
            );
            continue;
        }
        let frame = offsets.iter().rposition(|&o| o <= at).unwrap();
        let e = result.expect_err("every flipped byte is detected");
        let expected = format!("native frame {frame} at byte {}: ", offsets[frame]);
        assert!(
            matches!(e, RecordingError::NativeFrame { .. }) && e.to_string().contains(&expected),
            "byte {at}: {e}"
        );
    }
}

#[test]
fn the_writer_refuses_a_block_that_does_not_fill_whole_samples() {
    let path = temp_path("refused.emgrec");
    let mut writer = NativeWriter::create(&path, &header()).unwrap();
    let bad = NativeRecord::Emg(EmgBlock {
        t_ns: 0,
        sample_rate_hz: 2000.0,
        n_channels: 2,
        samples: vec![1.0; 3],
    });
    let e = writer.write_frame(&bad).unwrap_err();
    assert!(
        e.to_string()
            .contains("frame 0: 3 values do not fill samples of 2 channels"),
        "{e}"
    );
    assert_eq!(writer.finish().unwrap(), 0);
}

/// MSG_VERSION 2 only added status bits, so a file recorded under version 1 reads; a version
/// this build does not know is refused, naming the field.
#[test]
fn a_file_of_an_older_message_version_with_the_same_layouts_reads() {
    for (version, readable) in [
        (1, true),
        (rt_node::messages::MSG_VERSION, true),
        (99, false),
    ] {
        let path = temp_path(&format!("version{version}.emgrec"));
        let header = NativeHeader {
            msg_version: version,
            ..header()
        };
        let mut writer = NativeWriter::create(&path, &header).unwrap();
        for r in &records() {
            writer.write_frame(r).unwrap();
        }
        writer.finish().unwrap();
        let result = NativeFile::parse(&std::fs::read(&path).unwrap(), &path);
        match (readable, result) {
            (true, Ok(file)) => assert_eq!(file.records.len(), records().len()),
            (false, Err(e)) => assert!(e.to_string().contains("msg_version"), "{e}"),
            (_, other) => panic!("version {version}: {other:?}"),
        }
    }
}

//! Recordings through the binary (issue 15, defects 6, 14, 20 and 23): a hostile native file is
//! refused in bounded memory with one line naming file, frame, byte, the gap and the bound;
//! `record` checks its output at once, and a stream its file could not hold readably stops it
//! with one line, leaving a file that reads back (or none); rate, I/O and frame errors say
//! where and why; and `offline` on a large CSV peaks well below the file's size in memory.

mod support;

use std::fs::File;
use std::os::unix::process::CommandExt as _;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

use rt_node::ipc::{NotifyingPublisher, PublisherRole, ServiceSettings};
use rt_node::messages::{EmgFrame, JointState, TorqueSample};
use rt_node::recording::native::{EmgBlock, NativeHeader, NativeRecord, NativeWriter};
use rt_node::recording::Recording;
use support::{port_counts, test_node, wait_for, Proc, TestEnv};

/// Hang guard for a process expected to end by itself; it ends in well under a second.
const ENDS_BY_ITSELF: Duration = Duration::from_secs(20);

const FS_HZ: f64 = 2000.0;
const N_CHANNELS: usize = 6;

/// How a finished `rt-node` ended, what it printed on stderr and its peak resident memory.
struct Finished {
    code: Option<i32>,
    stderr: String,
    max_rss_bytes: u64,
}

/// Runs `rt-node args` (with the test's config where the command takes one) to its end, within
/// `address_space_bytes` of virtual memory (RLIMIT_AS), so an unbounded allocation fails fast
/// instead of taking the machine's memory; returns its peak RSS from wait4(2).
fn run_bounded(env: &TestEnv, args: &[&str], address_space_bytes: u64) -> Finished {
    support::watchdog(300);
    let stderr_path = env.path(&format!("{}.stderr", args[0]));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rt-node"));
    cmd.args(args)
        .stdout(File::create(env.path(&format!("{}.stdout", args[0]))).unwrap())
        .stderr(File::create(&stderr_path).unwrap());
    if matches!(args[0], "replay" | "record") {
        cmd.arg("--config").arg(&env.config);
    }
    // SAFETY: setrlimit(2) only, between fork and exec; it allocates nothing.
    unsafe {
        cmd.pre_exec(move || {
            let limit = libc::rlimit {
                rlim_cur: address_space_bytes,
                rlim_max: address_space_bytes,
            };
            if libc::setrlimit(libc::RLIMIT_AS, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    // Only the pid: std never reaps it, so wait4 can, and report this child's own rusage.
    let pid = cmd.spawn().expect("rt-node starts").id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: an all-zero rusage is a valid value for wait4 to overwrite.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: wait4 on our own unreaped child, with valid pointers to locals.
    let reaped = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(reaped, pid, "wait4 failed");
    let stderr = std::fs::read_to_string(&stderr_path).unwrap();
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    Finished {
        code: libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status)),
        stderr,
        max_rss_bytes: usage.ru_maxrss as u64 * 1024,
    }
}

/// Exit code 2 and one line, `error: …`, that contains every one of `needles`; returns it.
fn refused(finished: &Finished, needles: &[&str]) -> String {
    assert_eq!(finished.code, Some(2), "stderr: {}", finished.stderr);
    let lines: Vec<&str> = finished.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "not one line: {:?}", finished.stderr);
    for needle in needles {
        assert!(lines[0].contains(needle), "`{needle}` not in: {}", lines[0]);
    }
    println!("rt-node said: {}", lines[0]);
    lines[0].to_owned()
}

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Byte offset of each frame of a native file the project wrote (after the preamble and
/// header): the length field and its CRC, the payload CRC, the payload.
fn frame_offsets(bytes: &[u8]) -> Vec<u64> {
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap()) as usize;
    let mut offset = 18 + u32_at(10);
    let mut offsets = Vec::new();
    while offset < bytes.len() {
        offsets.push(offset as u64);
        offset += 12 + u32_at(offset);
    }
    offsets
}

/// Defect 6: twelve 2-sample EMG blocks whose stamps jump 4 999 s each (under 1 KB). Filling
/// each gap with NaN would take 11 × 4 999 s × 2 kHz × 6 channels × 8 B = 5.3 GB; the loader
/// must refuse at the first gap that would take the NaN filling past its total bound.
#[test]
fn emg_gaps_past_the_total_fill_bound_are_refused_naming_frame_byte_gap_and_bound() {
    let env = TestEnv::new("gap-bound");
    let input = env.path("jumps.emgrec");
    let header = NativeHeader::new(
        FS_HZ,
        (0..N_CHANNELS).map(|c| format!("ch{c}")).collect(),
        vec!["V".into(); N_CHANNELS],
    );
    let mut writer = NativeWriter::create(&input, &header).unwrap();
    for k in 0..12_u64 {
        writer
            .write_frame(&NativeRecord::Emg(EmgBlock {
                t_ns: 1_000_000_000 + k * 4_999_000_000_000,
                sample_rate_hz: FS_HZ as f32,
                n_channels: N_CHANNELS as u32,
                samples: vec![1e-4; 2 * N_CHANNELS],
            }))
            .unwrap();
    }
    writer.finish().unwrap();
    let bytes = std::fs::read(&input).unwrap();
    assert!(bytes.len() < 1100, "{} bytes", bytes.len());
    // The bound is 2^24 values = 2 796 202 samples of 6 channels, under one gap: the second
    // block (frame 1) starts 4 999 s after the first, which is 1 ms (2 samples) long, so
    // 9 997 998 samples (4 998.999 s) are missing before it, and it is the one refused.
    let frame_1 = frame_offsets(&bytes)[1].to_string();
    let output = env.path("out.csv");
    // 1 GiB of address space: far above what refusing needs, far below one gap's 480 MB × 11.
    let address_space = 1 << 30;
    for args in [
        vec!["offline", "--input", s(&input), "--output", s(&output)],
        vec!["replay", "--input", s(&input)],
    ] {
        let finished = run_bounded(&env, &args, address_space);
        // Refusing reads a 1 KB file: the process stays near its own size (about 10 MB), a
        // small fraction of this, and of one gap's 480 MB of NaN.
        assert!(
            finished.max_rss_bytes < 64 << 20,
            "peak RSS {} bytes",
            finished.max_rss_bytes
        );
        refused(
            &finished,
            &[
                s(&input),
                "native frame 1",
                &format!("at byte {frame_1}"),
                "4998.999 s",
                "9997998 samples",
                "2796202 samples",
            ],
        );
    }
    assert!(!output.exists(), "a refused offline left an output");
}

/// The one stderr line of a process that ended with exit code 2.
fn one_error_line(proc: &mut Proc) -> String {
    let status = proc.wait(ENDS_BY_ITSELF);
    let stderr = proc.stderr_text();
    assert_eq!(status.code(), Some(2), "stderr: {stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "not one line: {stderr:?}");
    println!("rt-node said: {}", lines[0]);
    lines[0].to_owned()
}

/// A running `rt-node record` on a test's own services, subscribed to all three, and the test
/// process's node to publish to it.
struct LiveRecord {
    env: TestEnv,
    node: rt_node::ipc::IpcNode,
    out: std::path::PathBuf,
    record: Proc,
}

impl LiveRecord {
    fn start(name: &str) -> Self {
        support::watchdog(300);
        let mut env = TestEnv::new(name);
        let node = test_node(name);
        let out = env.path("out.emgrec");
        let record = env.spawn("record", &["record", "--output", s(&out)]);
        let subscribers = |env: &TestEnv| {
            [
                port_counts::<TorqueSample>(&node, &env.torque_service, &ServiceSettings::TORQUE).0,
                port_counts::<EmgFrame>(&node, &env.emg_service, &ServiceSettings::EMG).0,
                port_counts::<JointState>(&node, &env.joint_service, &ServiceSettings::JOINT_STATE)
                    .0,
            ]
        };
        assert!(
            wait_for(ENDS_BY_ITSELF, || subscribers(&env) == [1, 1, 1]),
            "record never subscribed"
        );
        Self {
            env,
            node,
            out,
            record,
        }
    }

    /// A publisher of `T` on `service`, next to `record`'s subscriber.
    fn publisher<T: core::fmt::Debug + Copy + iceoryx2::prelude::ZeroCopySend>(
        &self,
        service: &str,
        settings: &ServiceSettings,
    ) -> NotifyingPublisher<T> {
        NotifyingPublisher::create(&self.node, service, settings, PublisherRole::Shared).unwrap()
    }
}

/// Defect 14: a bad `--output` is reported at the start, not when the recording ends: with no
/// `--seconds`, the old `record` ran until signalled.
#[test]
fn record_refuses_a_bad_output_at_once() {
    support::watchdog(300);
    let mut env = TestEnv::new("rec-bad-output");
    let missing = env.path("no-such-dir/out.emgrec");
    let mut record = env.spawn("record", &["record", "--output", s(&missing)]);
    let line = one_error_line(&mut record);
    assert!(line.contains(s(&missing)), "{line}");
    // Defect 20: the OS error once, not once per link of the error chain.
    assert_eq!(
        line.matches("No such file or directory").count(),
        1,
        "{line}"
    );
    let is_dir = env.path("");
    let mut record = env.spawn("record", &["record", "--output", s(&is_dir)]);
    let line = one_error_line(&mut record);
    assert_eq!(line.matches("Is a directory").count(), 1, "{line}");
}

/// Defect 14: a change of rate mid-stream cannot go into one native file; `record` stops at the
/// frame with one line, and the file holds the frames before it and reads back.
#[test]
fn record_stops_at_a_rate_change_and_its_file_reads_back() {
    let _serial = support::serial();
    let mut live = LiveRecord::start("rec-rate-change");
    let emg = live.publisher::<EmgFrame>(&live.env.emg_service, &ServiceSettings::EMG);
    // 10 contiguous frames of 2 samples at 2 kHz (1 ms each), then one at 4 kHz.
    for seq in 0..11_u64 {
        let mut frame = EmgFrame::zeroed();
        frame.seq = seq;
        frame.t_ns = 1_000_000_000 + seq * 1_000_000;
        frame.sample_rate_hz = if seq < 10 { 2000.0 } else { 4000.0 };
        (frame.n_channels, frame.n_samples) = (N_CHANNELS as u32, 2);
        emg.publish(&frame).unwrap();
    }
    let line = one_error_line(&mut live.record);
    for needle in [
        s(&live.out),
        "recording stopped at EMG frame seq 10",
        "4000 Hz",
        "the file holds the 10 frames before it",
    ] {
        assert!(line.contains(needle), "`{needle}` not in: {line}");
    }
    let read = Recording::load(&live.out).expect("the recording reads back");
    assert_eq!(read.emg.n_samples(), 20);
}

/// Defect 14: torque samples and no EMG gave a file whose header says rate 0, which the reader
/// refuses, and exit code 0. Now it is an error, and no file is left.
#[test]
fn record_of_torque_without_emg_is_an_error_and_leaves_no_file() {
    let _serial = support::serial();
    let mut live = LiveRecord::start("rec-no-emg");
    let torque = live.publisher::<TorqueSample>(&live.env.torque_service, &ServiceSettings::TORQUE);
    for seq in 0..5 {
        torque
            .publish(&TorqueSample {
                seq,
                ..TorqueSample::default()
            })
            .unwrap();
    }
    // Queued before the signal, so received: `record` drains once more after a stop.
    live.record.signal(libc::SIGTERM);
    let line = one_error_line(&mut live.record);
    assert!(line.contains("no EMG frame arrived"), "{line}");
    assert!(line.contains("5 joint states and torque samples"), "{line}");
    assert!(!live.out.exists(), "an unreadable file was left");
}

/// An interface CSV of `rows` samples at `rate_hz`, all channels at 0.1 mV, the elbow at 90°.
fn write_csv(path: &Path, rate_hz: f64, rows: usize) {
    let mut text = String::from("time_s,elbow_angle_deg");
    for m in support::MUSCLES {
        text += &format!(",{m}_emg_v");
    }
    text.push('\n');
    for i in 0..rows {
        text += &format!("{},90{}\n", i as f64 / rate_hz, ",0.0001".repeat(6));
    }
    std::fs::write(path, text).unwrap();
}

/// Defect 20: a rate the 1 ms ticks cannot carry, and one the default band-pass (20–450 Hz)
/// does not fit under its Nyquist frequency, each name the file, the rate and the cause.
/// Before, offline at 500 Hz said only `[filter] at 500 Hz: band-pass: …`.
#[test]
fn rate_errors_name_the_file_and_the_cause() {
    let env = TestEnv::new("rate-errors");
    let (slow, nyquist) = (env.path("100hz.csv"), env.path("500hz.csv"));
    write_csv(&slow, 100.0, 200);
    write_csv(&nyquist, 500.0, 200);
    let output = env.path("out.csv");
    for args in [
        vec!["offline", "--input", s(&slow), "--output", s(&output)],
        vec!["replay", "--input", s(&slow)],
    ] {
        refused(
            &run_bounded(&env, &args, 1 << 30),
            &[s(&slow), "100 Hz", "500..=10000 Hz", "1 ms ticks can carry"],
        );
    }
    let args = ["offline", "--input", s(&nyquist), "--output", s(&output)];
    refused(
        &run_bounded(&env, &args, 1 << 30),
        &[
            s(&nyquist),
            "EMG at 500 Hz does not fit the configured filters",
            "cut-off 450 Hz",
            "Nyquist",
        ],
    );
    assert!(!output.exists(), "a refused offline left an output");
}

/// Defect 20: a missing input gave `cannot read: No such file or directory (os error 2): No
/// such file or directory (os error 2)`.
#[test]
fn io_errors_give_the_os_error_once() {
    let env = TestEnv::new("io-once");
    let missing = env.path("missing.csv");
    let output = env.path("out.csv");
    let args = ["offline", "--input", s(&missing), "--output", s(&output)];
    let line = refused(
        &run_bounded(&env, &args, 1 << 30),
        &[s(&missing), "cannot read"],
    );
    assert_eq!(line.matches("(os error 2)").count(), 1, "{line}");
}

/// Defect 20: errors about a native frame found while turning the frames into a recording
/// said `at byte 0`; they give that frame's own offset.
#[test]
fn native_frame_errors_give_the_frames_byte_offset() {
    let env = TestEnv::new("native-offsets");
    let labels: Vec<String> = (0..N_CHANNELS).map(|c| format!("ch{c}")).collect();
    let block = |t_ns: u64, n_channels: usize| {
        NativeRecord::Emg(EmgBlock {
            t_ns,
            sample_rate_hz: FS_HZ as f32,
            n_channels: n_channels as u32,
            samples: vec![1e-4; 2 * n_channels],
        })
    };
    let joint = |t_ns: u64| {
        NativeRecord::Joint(rt_node::recording::native::JointRecord {
            t_ns,
            angle_rad: 1.0,
            velocity_rad_s: 0.0,
        })
    };
    let ms = 1_000_000;
    let cases = [
        (
            "joint-repeats",
            vec![block(0, 6), joint(ms), block(ms, 6), joint(ms)],
            3,
            "does not advance",
        ),
        (
            "channels",
            vec![block(0, 6), joint(ms), block(ms, 4)],
            2,
            "the header has 6 channels",
        ),
    ];
    for (name, records, bad_frame, problem) in cases {
        let input = env.path(&format!("{name}.emgrec"));
        let header = NativeHeader::new(FS_HZ, labels.clone(), vec!["V".into(); N_CHANNELS]);
        let mut writer = NativeWriter::create(&input, &header).unwrap();
        for record in &records {
            writer.write_frame(record).unwrap();
        }
        writer.finish().unwrap();
        let offset = frame_offsets(&std::fs::read(&input).unwrap())[bad_frame];
        assert!(offset > 0);
        let output = env.path("out.csv");
        let args = ["offline", "--input", s(&input), "--output", s(&output)];
        refused(
            &run_bounded(&env, &args, 1 << 30),
            &[
                s(&input),
                &format!("native frame {bad_frame} at byte {offset}: "),
                problem,
            ],
        );
    }
}

/// Defect 23: `offline` on a 39 MB CSV (120 s of 6 channels at 2 kHz, values printed in full
/// as any exporter does) held the text, a row of cells per line and then the samples: a peak
/// of 2.7 times the file. The CSV is now streamed and only its numbers kept (8 bytes per cell
/// of about 20 characters, so under half the file), on top of the process's own ~8 MB. The
/// bound, 1.0 times the file, is what reading the text whole would take before parsing a single
/// number; it leaves a third of the file as margin over the 0.63 measured.
#[test]
fn offline_on_a_large_csv_peaks_below_the_file_size() {
    let env = TestEnv::new("csv-peak");
    let input = env.path("large.csv");
    let mut text = String::from("time_s,elbow_angle_deg");
    for m in support::MUSCLES {
        text += &format!(",{m}_emg_v");
    }
    text.push('\n');
    let n_samples = 240_000;
    for i in 0..n_samples {
        let t = i as f64 / FS_HZ;
        text += &format!("{t},{}", 90.0 + 30.0 * t.sin());
        for c in 0..6 {
            let f_hz = 60.0 + 37.0 * c as f64;
            text += &format!(",{}", 1e-4 * (std::f64::consts::TAU * f_hz * t).sin());
        }
        text.push('\n');
    }
    std::fs::write(&input, &text).unwrap();
    let file_bytes = text.len() as u64;
    drop(text);
    let output = env.path("out.csv");
    let args = ["offline", "--input", s(&input), "--output", s(&output)];
    let finished = run_bounded(&env, &args, 4 << 30);
    assert_eq!(finished.code, Some(0), "{}", finished.stderr);
    let ratio = finished.max_rss_bytes as f64 / file_bytes as f64;
    println!(
        "offline on a {file_bytes}-byte CSV: peak RSS {} bytes, {ratio:.2} times the file",
        finished.max_rss_bytes
    );
    assert!(ratio < 1.0, "peak RSS {ratio:.2} times the file size");
    // Every tick of the 120 s is in the output: one row per ms, and the header.
    let rows = std::fs::read_to_string(&output).unwrap().lines().count();
    assert_eq!(rows, n_samples / 2 + 1);
}

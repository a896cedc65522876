//! Recordings through the binary (issue 15, defects 6, 14, 20 and 23): a hostile native file is
//! refused in bounded memory with one line naming file, frame, byte, the gap and the bound.

mod support;

use std::fs::File;
use std::os::unix::process::CommandExt as _;
use std::path::Path;
use std::process::Command;

use rt_node::recording::native::{EmgBlock, NativeHeader, NativeRecord, NativeWriter};
use support::TestEnv;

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

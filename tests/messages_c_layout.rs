//! The C header `crates/elbow-msgs/include/rt_node_messages.h` must describe exactly the Rust
//! layouts: a C program compiled against it prints every size, alignment and field offset,
//! and each must equal what Rust computes.

use std::collections::BTreeMap;
use std::mem::{align_of, offset_of, size_of};
use std::path::PathBuf;
use std::process::Command;

use rt_node::messages::{status, EmgFrame, JointState, TorqueSample, MAX_CHANNELS};
use rt_node::messages::{MAX_MUSCLES, MAX_SAMPLES_PER_FRAME, MSG_VERSION};

const FIELDS: &[(&str, &[&str])] = &[
    (
        "EmgFrame",
        &[
            "seq",
            "t_ns",
            "sample_rate_hz",
            "n_channels",
            "n_samples",
            "reserved",
            "samples",
        ],
    ),
    (
        "JointState",
        &["seq", "t_ns", "angle_rad", "velocity_rad_s"],
    ),
    (
        "TorqueSample",
        &[
            "seq",
            "t_ns",
            "emg_t_ns",
            "torque_nm",
            "flexor_nm",
            "extensor_nm",
            "angle_rad",
            "status",
            "n_muscles",
            "activation",
            "force_n",
        ],
    ),
];

const CONSTANTS: &[&str] = &[
    "RT_NODE_MSG_VERSION",
    "RT_NODE_MAX_CHANNELS",
    "RT_NODE_MAX_SAMPLES_PER_FRAME",
    "RT_NODE_MAX_MUSCLES",
    "RT_NODE_STATUS_VALID",
    "RT_NODE_STATUS_EMG_STALE",
    "RT_NODE_STATUS_ANGLE_STALE",
    "RT_NODE_STATUS_CHANNEL_FAULT",
    "RT_NODE_STATUS_CLAMPED",
    "RT_NODE_STATUS_OVERRUN",
    "RT_NODE_STATUS_NOT_NORMALIZED",
    "RT_NODE_STATUS_WARMUP",
    "RT_NODE_STATUS_ANGLE_FAULT",
    "RT_NODE_STATUS_CLOCK_SKEW",
    "RT_NODE_STATUS_EMG_OVERFLOW",
];

/// The C program: one `key value` line per size, alignment, offset, field size and constant.
fn c_program() -> String {
    let mut c = String::from(
        "#include <stdio.h>\n#include <stddef.h>\n#include \"rt_node_messages.h\"\nint main(void) {\n",
    );
    for (ty, fields) in FIELDS {
        c += &format!("printf(\"{ty}.size %zu\\n\", sizeof({ty}));\n");
        c += &format!("printf(\"{ty}.align %zu\\n\", _Alignof({ty}));\n");
        for f in *fields {
            c += &format!("printf(\"{ty}.{f}.offset %zu\\n\", offsetof({ty}, {f}));\n");
            c += &format!("printf(\"{ty}.{f}.size %zu\\n\", sizeof((({ty}*)0)->{f}));\n");
        }
    }
    for k in CONSTANTS {
        c += &format!("printf(\"{k} %llu\\n\", (unsigned long long)({k}));\n");
    }
    c + "return 0;\n}\n"
}

fn rust_layout() -> BTreeMap<String, usize> {
    let mut m = BTreeMap::new();
    macro_rules! record {
        ($ty:ident: $($f:ident),+) => {
            m.insert(format!("{}.size", stringify!($ty)), size_of::<$ty>());
            m.insert(format!("{}.align", stringify!($ty)), align_of::<$ty>());
            let zero = $ty::default();
            $(
                m.insert(format!("{}.{}.offset", stringify!($ty), stringify!($f)), offset_of!($ty, $f));
                m.insert(format!("{}.{}.size", stringify!($ty), stringify!($f)), std::mem::size_of_val(&zero.$f));
            )+
        };
    }
    record!(EmgFrame: seq, t_ns, sample_rate_hz, n_channels, n_samples, reserved, samples);
    record!(JointState: seq, t_ns, angle_rad, velocity_rad_s);
    record!(TorqueSample: seq, t_ns, emg_t_ns, torque_nm, flexor_nm, extensor_nm, angle_rad, status, n_muscles, activation, force_n);
    let constants = [
        MSG_VERSION as usize,
        MAX_CHANNELS,
        MAX_SAMPLES_PER_FRAME,
        MAX_MUSCLES,
        status::VALID as usize,
        status::EMG_STALE as usize,
        status::ANGLE_STALE as usize,
        status::CHANNEL_FAULT as usize,
        status::CLAMPED as usize,
        status::OVERRUN as usize,
        status::NOT_NORMALIZED as usize,
        status::WARMUP as usize,
        status::ANGLE_FAULT as usize,
        status::CLOCK_SKEW as usize,
        status::EMG_OVERFLOW as usize,
    ];
    for (k, v) in CONSTANTS.iter().zip(constants) {
        m.insert((*k).to_owned(), v);
    }
    m
}

#[test]
fn c_header_matches_rust_sizes_offsets_and_constants() {
    let workdir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("messages_c_layout");
    std::fs::create_dir_all(&workdir).unwrap();
    let source = workdir.join("layout.c");
    let binary = workdir.join("layout");
    std::fs::write(&source, c_program()).unwrap();
    let include = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("crates/elbow-msgs/include");
    let compiled = Command::new("cc")
        .args(["-std=c11", "-Wall", "-Werror", "-I"])
        .arg(&include)
        .arg(&source)
        .arg("-o")
        .arg(&binary)
        .output()
        .expect("a C compiler `cc` must be installed to check the C header");
    assert!(
        compiled.status.success(),
        "the header does not compile:\n{}",
        String::from_utf8_lossy(&compiled.stderr)
    );
    let run = Command::new(&binary).output().unwrap();
    assert!(run.status.success());
    let c: BTreeMap<String, usize> = String::from_utf8(run.stdout)
        .unwrap()
        .lines()
        .map(|line| {
            let (k, v) = line.split_once(' ').unwrap();
            (k.to_owned(), v.parse().unwrap())
        })
        .collect();
    let rust = rust_layout();
    assert_eq!(
        c.len(),
        rust.len(),
        "the C program printed another set of keys"
    );
    for (key, rust_value) in &rust {
        assert_eq!(c.get(key), Some(rust_value), "{key}: C differs from Rust");
    }
    // The interface spec's sizes, written out: a change here is a change of the contract.
    assert_eq!(rust["EmgFrame.size"], 32 + 4 * 32 * 16);
    assert_eq!(rust["JointState.size"], 32);
    assert_eq!(rust["TorqueSample.size"], 64 + 2 * 4 * 8);
}

//! What `rt-node offline` writes, read back, and how a published sample compares with it: the
//! check behind "a live run gives the torques of offline".

use std::path::Path;

use rt_node::messages::TorqueSample;

use super::{MUSCLES, NS_PER_MS};

/// One row of `rt-node offline`'s CSV (the columns of interfaces.md), values exact: the CSV
/// prints them with Rust's `{}`, which round-trips.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OfflineRow {
    pub time_s: f64,
    pub elbow_angle_deg: f64,
    pub net_torque_nm: f64,
    pub status: u32,
    pub activation: [f64; 6],
    pub force_n: [f64; 6],
}

pub fn read_offline_csv(path: &Path) -> Vec<OfflineRow> {
    let mut reader = csv::Reader::from_path(path).expect("offline CSV");
    let header = reader.headers().expect("header").clone();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("{}: no column {name}", path.display()))
    };
    let (t, angle, torque, status) = (
        col("time_s"),
        col("elbow_angle_deg"),
        col("net_torque_nm"),
        col("status"),
    );
    let act = MUSCLES.map(|m| col(&format!("{m}_activation")));
    let force = MUSCLES.map(|m| col(&format!("{m}_force_n")));
    reader
        .records()
        .map(|r| {
            let r = r.expect("row");
            let f = |c: usize| r[c].parse::<f64>().expect("number");
            OfflineRow {
                time_s: f(t),
                elbow_angle_deg: f(angle),
                net_torque_nm: f(torque),
                status: r[status].parse().expect("status"),
                activation: act.map(f),
                force_n: force.map(f),
            }
        })
        .collect()
}

/// Index of the stream tick whose newest sample is stamped `emg_t_ns`, for a stream whose first
/// sample is stamped `t0_ns`: tick j ends with the sample at t0 + j ms (2 kHz, 1 kHz, ...).
pub fn stream_tick(emg_t_ns: u64, t0_ns: u64) -> Option<usize> {
    let offset = emg_t_ns.checked_sub(t0_ns)?;
    (offset % NS_PER_MS == 0).then_some((offset / NS_PER_MS) as usize)
}

/// How a published sample compares with `offline`'s row of the same stream tick.
#[derive(Debug, Default, Clone, Copy)]
pub struct Comparison {
    /// Samples compared field by field.
    pub compared: usize,
    /// ...of which VALID with a non-zero torque equal to offline's.
    pub valid_equal: usize,
    /// Samples flagged EMG_STALE or ANGLE_STALE at publication (inputs arrived late on a
    /// loaded machine): torque must be the fail-safe 0.0, activations and forces still equal.
    pub stale: usize,
    pub mismatches: usize,
}

/// Compares a published sample with offline's row for the same stream tick: activations and
/// forces (as the f32 the message carries) and the angle always; status (but OVERRUN, which is
/// about the live tick's timing) and torque unless staleness at publication explains a
/// difference. Returns a description of the first difference, if any.
pub fn compare(sample: &TorqueSample, row: &OfflineRow) -> Result<bool, String> {
    use rt_node::messages::status::{ANGLE_STALE, EMG_STALE, OVERRUN, VALID};
    if sample.angle_rad.to_degrees() != row.elbow_angle_deg {
        return Err(format!(
            "angle {} deg vs offline {}",
            sample.angle_rad.to_degrees(),
            row.elbow_angle_deg
        ));
    }
    for (m, muscle) in MUSCLES.iter().enumerate() {
        if sample.activation[m] != row.activation[m] as f32 {
            return Err(format!(
                "{muscle} activation {} vs offline {}",
                sample.activation[m], row.activation[m]
            ));
        }
        if sample.force_n[m] != row.force_n[m] as f32 {
            return Err(format!(
                "{muscle} force {} vs offline {}",
                sample.force_n[m], row.force_n[m]
            ));
        }
    }
    let live = sample.status & !OVERRUN;
    let stale = live & (EMG_STALE | ANGLE_STALE) != 0;
    if stale {
        if live & VALID != 0 || sample.torque_nm != 0.0 {
            return Err(format!(
                "stale but status {live:#x}, torque {}",
                sample.torque_nm
            ));
        }
        // The bits the tick itself set must be offline's (VALID aside).
        if live & !(EMG_STALE | ANGLE_STALE) != row.status & !VALID {
            return Err(format!("status {live:#x} vs offline {:#x}", row.status));
        }
        return Ok(true);
    }
    if live != row.status {
        return Err(format!("status {live:#x} vs offline {:#x}", row.status));
    }
    if sample.torque_nm != row.net_torque_nm {
        return Err(format!(
            "torque {} vs offline {}",
            sample.torque_nm, row.net_torque_nm
        ));
    }
    Ok(false)
}

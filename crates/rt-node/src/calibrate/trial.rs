//! A calibration trial: angle, muscle drive and measured torque on the same rows, resampled to
//! the model's fixed ticks the way `offline` does (tick k at t0 + k·dt uses the newest row with
//! time ≤ t). The guard rails on the data itself (too short, flat) live here.

use std::path::{Path, PathBuf};

use nms_core::{Muscle, N_MUSCLES};

use crate::columns::{header_names, Columns, ColumnsError};
use crate::config::PerMuscle;
use crate::input_file;

/// What drives the muscles in a trial file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Drive {
    /// Raw sEMG, `<M>_emg_v` columns (volts): filtered to an envelope, then MVC-normalised.
    Emg,
    /// `<M>_activation` columns: the activation itself, or the excitation u when activation
    /// parameters are fitted (see `params::ParamSpace::activation_input`).
    Activation,
}

/// Why a trial cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum TrialError {
    #[error(transparent)]
    Columns(#[from] ColumnsError),
    #[error("{path}: has neither raw EMG columns (`{emg}`) nor activation columns (`{act}`)")]
    NoDrive {
        path: PathBuf,
        emg: String,
        act: String,
    },
    #[error("{path}, line {line}: time_s {time_s} does not increase")]
    TimeNotIncreasing {
        path: PathBuf,
        line: u64,
        time_s: f64,
    },
    #[error("{path}: too short to calibrate on: {duration_s:.3} s, need at least {min_s} s (calibration.min_duration_s)")]
    TooShort {
        path: PathBuf,
        duration_s: f64,
        min_s: f64,
    },
    #[error("{path}: torque_nm is flat: it spans {range_nm:.3} N·m, need at least {min_nm} N·m (calibration.min_torque_range_nm)")]
    FlatTorque {
        path: PathBuf,
        range_nm: f64,
        min_nm: f64,
    },
}

/// The raw rows of a trial file.
#[derive(Debug, Clone)]
pub struct TrialRows {
    pub path: PathBuf,
    pub drive: Drive,
    pub time_s: Vec<f64>,
    pub angle_rad: Vec<f64>,
    /// Per row, per muscle: EMG volts (of the muscle's channel) or activation.
    pub drive_values: Vec<[f64; N_MUSCLES]>,
    pub torque_nm: Vec<f64>,
}

/// A trial on the model's ticks.
#[derive(Debug, Clone)]
pub struct Trial {
    pub path: PathBuf,
    pub drive: Drive,
    pub dt_s: f64,
    pub angle_rad: Vec<f64>,
    /// Per tick, per muscle: the drive after its own preprocessing (EMG envelope in volts, or
    /// the activation column).
    pub drive_values: Vec<[f64; N_MUSCLES]>,
    pub torque_nm: Vec<f64>,
}

impl TrialRows {
    /// Reads a trial file. For raw EMG, muscle m reads the column of the channel `channels[m]`
    /// drives (channel c is the column of muscle c, as `replay` publishes them), so muscles that
    /// share an electrode share its column.
    pub fn read(path: &Path, channels: &PerMuscle<u32>) -> Result<Self, TrialError> {
        let bytes = input_file::read(path).map_err(ColumnsError::from)?;
        let header = header_names(&bytes, path)?;
        let has = |name: &str| header.iter().any(|h| h == name);
        let emg_names: Vec<String> = Muscle::ALL
            .iter()
            .map(|m| format!("{}_emg_v", m.name()))
            .collect();
        let act_names: Vec<String> = Muscle::ALL
            .iter()
            .map(|m| format!("{}_activation", m.name()))
            .collect();
        let channels = channels.to_array();
        let drive = if emg_names.iter().any(|n| has(n)) {
            Drive::Emg
        } else if act_names.iter().any(|n| has(n)) {
            Drive::Activation
        } else {
            return Err(TrialError::NoDrive {
                path: path.to_path_buf(),
                emg: emg_names.join("`, `"),
                act: act_names.join("`, `"),
            });
        };
        // Column read for each muscle.
        let drive_columns: Vec<String> = match drive {
            Drive::Emg => channels
                .iter()
                .map(|&c| {
                    Muscle::ALL.get(c as usize).map_or_else(
                        || format!("channel{c}_emg_v"),
                        |m| emg_names[m.index()].clone(),
                    )
                })
                .collect(),
            Drive::Activation => act_names,
        };
        let mut wanted: Vec<&str> = vec!["time_s", "elbow_angle_deg", "torque_nm"];
        wanted.extend(drive_columns.iter().map(String::as_str));
        let cols = Columns::parse(&bytes, path, &wanted)?;
        for k in 0..wanted.len() {
            cols.require_finite(k)?;
        }
        let time_s = cols.column(0).to_vec();
        for i in 1..time_s.len() {
            if time_s[i] <= time_s[i - 1] {
                return Err(TrialError::TimeNotIncreasing {
                    path: path.to_path_buf(),
                    line: cols.lines[i],
                    time_s: time_s[i],
                });
            }
        }
        let drive_values = (0..cols.rows())
            .map(|row| std::array::from_fn(|m| cols.column(3 + m)[row]))
            .collect();
        Ok(Self {
            path: path.to_path_buf(),
            drive,
            time_s,
            angle_rad: cols.column(1).iter().map(|d| d.to_radians()).collect(),
            drive_values,
            torque_nm: cols.column(2).to_vec(),
        })
    }

    /// Refuses a trial too short or too flat to say anything about the parameters.
    pub fn check(&self, min_duration_s: f64, min_torque_range_nm: f64) -> Result<(), TrialError> {
        let duration_s = self.time_s[self.time_s.len() - 1] - self.time_s[0];
        if duration_s < min_duration_s {
            return Err(TrialError::TooShort {
                path: self.path.clone(),
                duration_s,
                min_s: min_duration_s,
            });
        }
        let (lo, hi) = min_max(&self.torque_nm);
        if hi - lo < min_torque_range_nm {
            return Err(TrialError::FlatTorque {
                path: self.path.clone(),
                range_nm: hi - lo,
                min_nm: min_torque_range_nm,
            });
        }
        Ok(())
    }

    /// Mean sample rate of the rows, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        let n = self.time_s.len();
        (n - 1) as f64 / (self.time_s[n - 1] - self.time_s[0])
    }

    /// Resamples to ticks of `dt_s`, after replacing the drive by `preprocessed` (one value per
    /// row and muscle, e.g. the EMG envelope).
    pub fn to_ticks(&self, dt_s: f64, preprocessed: &[[f64; N_MUSCLES]]) -> Trial {
        let t0 = self.time_s[0];
        let last = self.time_s[self.time_s.len() - 1];
        let n_ticks = ((last - t0) / dt_s + 1e-9).floor() as usize + 1;
        let mut trial = Trial {
            path: self.path.clone(),
            drive: self.drive,
            dt_s,
            angle_rad: Vec::with_capacity(n_ticks),
            drive_values: Vec::with_capacity(n_ticks),
            torque_nm: Vec::with_capacity(n_ticks),
        };
        let mut row = 0;
        for k in 0..n_ticks {
            // 1 ns of slack so that a row written at exactly the tick time is taken.
            let t = t0 + k as f64 * dt_s + 1e-9;
            while row + 1 < self.time_s.len() && self.time_s[row + 1] <= t {
                row += 1;
            }
            trial.angle_rad.push(self.angle_rad[row]);
            trial.drive_values.push(preprocessed[row]);
            trial.torque_nm.push(self.torque_nm[row]);
        }
        trial
    }
}

pub(crate) fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    fn write(name: &str, text: &str) -> PathBuf {
        let path = std::env::temp_dir().join(format!("trial-{}-{name}.csv", std::process::id()));
        std::fs::write(&path, text).unwrap();
        path
    }

    const EMG_HEADER: &str = "time_s,elbow_angle_deg,TRIlong_emg_v,TRIlat_emg_v,TRImed_emg_v,BIClong_emg_v,BICshort_emg_v,BRA_emg_v,torque_nm";

    #[test]
    fn a_file_without_drive_columns_says_which_it_wants() {
        let p = write("nodrive", "time_s,elbow_angle_deg,torque_nm\n0,10,1\n");
        let e = TrialRows::read(&p, &Config::default().channels)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("neither raw EMG")
                && e.contains("BRA_emg_v")
                && e.contains("BRA_activation"),
            "{e}"
        );
    }

    #[test]
    fn time_going_back_names_the_line() {
        let p = write(
            "time",
            &format!(
                "{EMG_HEADER}\n0,1,0,0,0,0,0,0,1\n0.001,1,0,0,0,0,0,0,1\n0.0005,1,0,0,0,0,0,0,1\n"
            ),
        );
        let e = TrialRows::read(&p, &Config::default().channels)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 4") && e.contains("does not increase"),
            "{e}"
        );
    }

    #[test]
    fn a_muscle_reads_the_column_of_its_channel_and_ticks_hold_the_last_row() {
        // BICshort on channel 3 (BIClong's electrode); rows at 2 kHz.
        let p = write(
            "channels",
            &format!("{EMG_HEADER}\n0,0,1,2,3,4,5,6,10\n0.0005,0,1,2,3,7,5,6,11\n0.001,0,1,2,3,8,5,6,12\n"),
        );
        let mut channels = Config::default().channels;
        channels.bic_short = 3;
        let rows = TrialRows::read(&p, &channels).unwrap();
        assert_eq!(rows.drive, Drive::Emg);
        assert_eq!(rows.drive_values[1][Muscle::BicShort.index()], 7.0);
        let trial = rows.to_ticks(1e-3, &rows.drive_values);
        assert_eq!(trial.torque_nm, [10.0, 12.0]);
        assert_eq!(trial.drive_values[1][Muscle::BicLong.index()], 8.0);
    }
}

//! The model alone, driven by given angles and activations: what `simulate` writes, what
//! `validate` compares and what `calibrate` fits. One row in, one model tick, one row out.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use nms_core::{ElbowModel, ModelConfig, ModelOutput, Muscle, N_MUSCLES};

use crate::columns::{Columns, ColumnsError};

/// Angles and activations, one row per model tick.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelInput {
    pub time_s: Vec<f64>,
    pub elbow_angle_deg: Vec<f64>,
    pub activation: Vec<[f64; N_MUSCLES]>,
}

impl ModelInput {
    /// Reads `time_s`, `elbow_angle_deg` and `<M>_activation` for every muscle; every value must
    /// be finite (a NaN angle is an error naming its line).
    pub fn read_csv(path: &Path) -> Result<Self, ColumnsError> {
        let activation_names: Vec<String> = Muscle::ALL
            .iter()
            .map(|m| format!("{}_activation", m.name()))
            .collect();
        let mut wanted = vec!["time_s", "elbow_angle_deg"];
        wanted.extend(activation_names.iter().map(String::as_str));
        let table = Columns::read(path, &wanted)?;
        for k in 0..wanted.len() {
            table.require_finite(k)?;
        }
        let activation = (0..table.rows())
            .map(|row| std::array::from_fn(|m| table.column(2 + m)[row]))
            .collect();
        Ok(Self {
            time_s: table.column(0).to_vec(),
            elbow_angle_deg: table.column(1).to_vec(),
            activation,
        })
    }

    /// The fixed step of the rows, s; the rows must be evenly spaced to 1e-6 of a step.
    pub fn step_s(&self, path: &Path) -> anyhow::Result<f64> {
        anyhow::ensure!(
            self.time_s.len() >= 2,
            "{}: needs at least two rows to know the model step",
            path.display()
        );
        let n = self.time_s.len() - 1;
        let dt = (self.time_s[n] - self.time_s[0]) / n as f64;
        anyhow::ensure!(dt > 0.0, "{}: `time_s` does not increase", path.display());
        for (k, pair) in self.time_s.windows(2).enumerate() {
            let step = pair[1] - pair[0];
            anyhow::ensure!(
                (step - dt).abs() <= 1e-6 * dt,
                "{}, row {}: `time_s` step {step} s differs from the mean step {dt} s (the model runs at a fixed step)",
                path.display(),
                k + 2
            );
        }
        Ok(dt)
    }
}

/// Runs the model over every row, from a fresh state.
pub fn simulate(config: &ModelConfig, input: &ModelInput) -> anyhow::Result<Vec<ModelOutput>> {
    let mut model = ElbowModel::new(config).context("model")?;
    Ok(input
        .elbow_angle_deg
        .iter()
        .zip(&input.activation)
        .map(|(angle_deg, activation)| model.tick(angle_deg.to_radians(), activation))
        .collect())
}

/// Writes the CSV of `simulate` (columns fixed by `shared/spec/interfaces.md`).
pub fn write_csv(path: &Path, input: &ModelInput, outputs: &[ModelOutput]) -> anyhow::Result<()> {
    let file = std::fs::File::create(path)
        .with_context(|| format!("{}: cannot create", path.display()))?;
    let mut w = std::io::BufWriter::new(file);
    let write = |w: &mut std::io::BufWriter<std::fs::File>| -> std::io::Result<()> {
        write!(
            w,
            "time_s,elbow_angle_deg,net_torque_nm,flexor_torque_nm,extensor_torque_nm"
        )?;
        for m in Muscle::ALL {
            let n = m.name();
            write!(
                w,
                ",{n}_activation,{n}_force_n,{n}_moment_arm_m,{n}_fiber_length_m,{n}_mtu_length_m"
            )?;
        }
        writeln!(w)?;
        for (row, out) in outputs.iter().enumerate() {
            write!(
                w,
                "{},{},{},{},{}",
                input.time_s[row],
                input.elbow_angle_deg[row],
                out.net_torque_nm,
                out.flexor_torque_nm,
                out.extensor_torque_nm
            )?;
            for (m, muscle) in out.muscles.iter().enumerate() {
                write!(
                    w,
                    ",{},{},{},{},{}",
                    input.activation[row][m],
                    muscle.force_n,
                    muscle.moment_arm_m,
                    muscle.fiber_length_m,
                    muscle.mtu_length_m
                )?;
            }
            writeln!(w)?;
        }
        w.flush()
    };
    write(&mut w).with_context(|| format!("{}: cannot write", path.display()))
}

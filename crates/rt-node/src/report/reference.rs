//! The OpenSim reference of `validate`: per-muscle tendon forces and elbow moments and the net
//! moment, read from a CSV with OpenSim's `MuscleAnalysis` column names (see
//! `shared/reference/opensim/README.md`).

use std::path::Path;

use nms_core::{Muscle, N_MUSCLES};

use crate::columns::{Columns, ColumnsError};

/// The net-moment column.
const NET_MOMENT: &str = "net_elbow_muscle_moment_Nm";

/// OpenSim's per-muscle tendon forces and moments and the net moment, one value per row.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenSimReference {
    /// `tendon_force_n[m]`: muscle `m` in [`Muscle::ALL`] order, newtons.
    pub tendon_force_n: Vec<Vec<f64>>,
    /// `muscle_moment_nm[m]`: muscle `m`'s elbow moment, N·m.
    pub muscle_moment_nm: Vec<Vec<f64>>,
    pub net_moment_nm: Vec<f64>,
}

impl OpenSimReference {
    /// Reads `<M>_tendon_force_N`, `<M>_elbow_moment_Nm` and the net moment; every value must be
    /// finite, since a statistic over a NaN means nothing.
    pub fn read(path: &Path) -> Result<Self, ColumnsError> {
        let force_names: Vec<String> = Muscle::ALL
            .iter()
            .map(|m| format!("{}_tendon_force_N", m.name()))
            .collect();
        let moment_names: Vec<String> = Muscle::ALL
            .iter()
            .map(|m| format!("{}_elbow_moment_Nm", m.name()))
            .collect();
        let mut wanted: Vec<&str> = force_names
            .iter()
            .chain(&moment_names)
            .map(String::as_str)
            .collect();
        wanted.push(NET_MOMENT);
        let table = Columns::read(path, &wanted)?;
        for k in 0..wanted.len() {
            table.require_finite(k)?;
        }
        Ok(Self {
            tendon_force_n: (0..N_MUSCLES).map(|m| table.column(m).to_vec()).collect(),
            muscle_moment_nm: (0..N_MUSCLES)
                .map(|m| table.column(N_MUSCLES + m).to_vec())
                .collect(),
            net_moment_nm: table.column(2 * N_MUSCLES).to_vec(),
        })
    }
}

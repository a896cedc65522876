//! The project's elbow model (nms-core `ElbowModel`, the service's fixed-step code) behind the
//! calibration's [`TorqueModel`] view.

use nms_core::{ElbowModel, ModelConfig, MuscleParams, N_MUSCLES};

use crate::config::{design, Config};

use super::evaluate::TorqueModel;

/// The configured preset and tendon, rebuilt with candidate muscle parameters per evaluation.
#[derive(Debug, Clone)]
pub struct ElbowTorqueModel {
    base: ModelConfig,
}

impl ElbowTorqueModel {
    /// The `[model]` preset of `config`, built by the same rule as every other command
    /// (`config::design`); fails if it makes no valid model or a value is out of its range.
    pub fn new(config: &Config) -> anyhow::Result<Self> {
        design::check_ranges(config)?;
        let base = design::preset_model(&config.model)?;
        ElbowModel::new(&base).map_err(|e| anyhow::anyhow!("[model]: {e}"))?;
        Ok(Self { base })
    }

    /// The model an evaluation with candidate `muscles` runs.
    pub fn with_muscles(&self, muscles: &[MuscleParams; N_MUSCLES]) -> ModelConfig {
        ModelConfig {
            muscles: *muscles,
            ..self.base.clone()
        }
    }
}

impl TorqueModel for ElbowTorqueModel {
    fn dt_s(&self) -> f64 {
        self.base.dt_s
    }

    fn preset_muscles(&self) -> [MuscleParams; N_MUSCLES] {
        self.base.muscles
    }

    fn simulate(
        &mut self,
        muscles: &[MuscleParams; N_MUSCLES],
        angle_rad: &[f64],
        activation: &[[f64; N_MUSCLES]],
        torque_nm: &mut Vec<f64>,
    ) -> Result<(), String> {
        let mut model = ElbowModel::new(&self.with_muscles(muscles)).map_err(|e| e.to_string())?;
        torque_nm.clear();
        torque_nm.extend(
            angle_rad
                .iter()
                .zip(activation)
                .map(|(&angle, a)| model.tick(angle, a).net_torque_nm),
        );
        Ok(())
    }
}

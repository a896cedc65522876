//! The running model: six Hill-type muscles on one of three geometries, ticked at a fixed
//! step. [`ElbowModel::new`] validates and allocates; [`ElbowModel::tick`] never fails, never
//! allocates, never locks.
//!
//! # Conventions
//! Angles in radians at this interface, flexion positive, 0 = full extension. Moment arms are
//! signed as in OpenSim (extensors negative); a muscle's torque is r·F. `flexor_torque_nm` is
//! the sum over BIClong, BICshort, BRA, `extensor_torque_nm` the *magnitude* of the sum over
//! the triceps heads (usually positive), and `net_torque_nm = flexor − extensor` (paper
//! eq. 16 / P15).

use super::preset::{ModelConfig, Preset, Tendon};
use super::validation::ModelError;
use crate::curves::ForceVelocityVariant;
use crate::geometry::{Arm26Geometry, DoubleGeometry, MusclePath, PaperGeometry};
use crate::hill::HillMuscle;
use crate::muscle::{Muscle, N_MUSCLES};

/// One muscle's share of a tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MuscleOutput {
    /// Activation used, after clamping to [0, 1] (non-finite input counts as 0).
    pub activation: f64,
    /// Force along the tendon, N.
    pub force_n: f64,
    /// Signed moment arm as in OpenSim (extensors negative), m.
    pub moment_arm_m: f64,
    /// moment_arm_m · force_n, N·m, flexion positive.
    pub torque_nm: f64,
    pub fiber_length_m: f64,
    pub mtu_length_m: f64,
    pub tendon_length_m: f64,
    pub pennation_rad: f64,
    /// Backward difference of the fibre length over dt (positive lengthening), m/s.
    pub fiber_velocity_m_s: f64,
    /// Backward difference of the muscle–tendon length over dt, m/s.
    pub mtu_velocity_m_s: f64,
}

/// Result of one tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ModelOutput {
    /// flexor_torque_nm − extensor_torque_nm, N·m, flexion positive.
    pub net_torque_nm: f64,
    /// Σ r·F over BIClong, BICshort, BRA, N·m.
    pub flexor_torque_nm: f64,
    /// −Σ r·F over the triceps heads: the extensor torque as a (normally positive) magnitude.
    pub extensor_torque_nm: f64,
    pub muscles: [MuscleOutput; N_MUSCLES],
    /// `ModelOutput::FLAG_*` bits.
    pub flags: u32,
}

impl ModelOutput {
    /// A non-finite angle (the previous one was used) or activation (0 was used) was given.
    pub const FLAG_INPUT_REPLACED: u32 = 0x1;
    /// The angle lay outside the arm26 geometry's fitted range (lengths continued linearly).
    pub const FLAG_ANGLE_EXTRAPOLATED: u32 = 0x2;
    /// A compliant-tendon solve stopped at its iteration limit.
    pub const FLAG_NOT_CONVERGED: u32 = 0x4;
}

#[derive(Debug, Clone)]
enum Geometry {
    Paper(PaperGeometry),
    Double(DoubleGeometry),
    Arm26(Arm26Geometry),
}

impl Geometry {
    fn paths(&self, angle_rad: f64) -> ([MusclePath; N_MUSCLES], bool) {
        match self {
            Geometry::Paper(g) => (g.paths(angle_rad), false),
            Geometry::Double(g) => (g.paths(angle_rad), false),
            Geometry::Arm26(g) => g.paths(angle_rad),
        }
    }
}

/// The running model. Build with [`ElbowModel::new`], call [`ElbowModel::tick`] once per step.
#[derive(Debug, Clone)]
pub struct ElbowModel {
    config: ModelConfig,
    geometry: Geometry,
    muscles: [HillMuscle; N_MUSCLES],
    /// Muscles that carry force in this preset (double: BIClong and TRIlong).
    in_use: [bool; N_MUSCLES],
    /// False after construction or `reset`: `state` and `last_angle_rad` hold no history.
    has_history: bool,
    last_angle_rad: f64,
    /// Each muscle's values at the previous tick, updated in place.
    state: [MuscleState; N_MUSCLES],
}

#[derive(Debug, Clone, Copy, Default)]
struct MuscleState {
    fiber_length_m: f64,
    fiber_velocity_m_s: f64,
    mtu_length_m: f64,
}

impl ElbowModel {
    /// Validates `config` and builds the model (the only allocating, failing step).
    pub fn new(config: &ModelConfig) -> Result<ElbowModel, ModelError> {
        config.validate()?;
        let k = config.rigid_tendon_length_factor;
        let (geometry, variant) = match config.preset {
            Preset::Paper => (
                Geometry::Paper(PaperGeometry::new(config.paper, &config.muscles, k)),
                ForceVelocityVariant::Paper,
            ),
            Preset::Double => (
                Geometry::Double(DoubleGeometry::new(config.double, &config.muscles, k)),
                ForceVelocityVariant::Paper,
            ),
            Preset::Arm26 => (
                Geometry::Arm26(Arm26Geometry::builtin()?),
                ForceVelocityVariant::OpenSim,
            ),
        };
        let in_use = match config.preset {
            Preset::Double => Muscle::ALL.map(|m| matches!(m, Muscle::BicLong | Muscle::TriLong)),
            Preset::Paper | Preset::Arm26 => [true; N_MUSCLES],
        };
        Ok(ElbowModel {
            config: config.clone(),
            geometry,
            muscles: config.muscles.map(|p| HillMuscle::new(&p, variant, k)),
            in_use,
            has_history: false,
            last_angle_rad: 0.0,
            state: [MuscleState::default(); N_MUSCLES],
        })
    }

    /// The configuration this model was built from.
    pub fn config(&self) -> &ModelConfig {
        &self.config
    }

    /// Forgets the history: the next tick starts again (velocities 0, compliant fibres from
    /// static equilibrium).
    pub fn reset(&mut self) {
        self.has_history = false;
    }

    /// One model step at elbow angle `angle_rad` with the given activations (interface
    /// order). Non-finite inputs are replaced (flagged); the result is always finite for
    /// finite, in-range configuration.
    pub fn tick(&mut self, angle_rad: f64, activation: &[f64; N_MUSCLES]) -> ModelOutput {
        let mut flags = 0;
        let angle_rad = if angle_rad.is_finite() {
            angle_rad
        } else {
            flags |= ModelOutput::FLAG_INPUT_REPLACED;
            if self.has_history {
                self.last_angle_rad
            } else {
                0.0
            }
        };
        let (paths, extrapolated) = self.geometry.paths(angle_rad);
        if extrapolated {
            flags |= ModelOutput::FLAG_ANGLE_EXTRAPOLATED;
        }
        let dt = self.config.dt_s;
        let history = self.has_history;
        let mut out = ModelOutput::default();
        for m in Muscle::ALL {
            let i = m.index();
            let a = if activation[i].is_finite() {
                activation[i].clamp(0.0, 1.0)
            } else {
                flags |= ModelOutput::FLAG_INPUT_REPLACED;
                0.0
            };
            let muscle_out = &mut out.muscles[i];
            muscle_out.activation = a;
            if !self.in_use[i] {
                continue;
            }
            let path = paths[i];
            let state = &mut self.state[i];
            let previous_fiber = history.then_some(state.fiber_length_m);
            let s = match self.config.tendon {
                Tendon::Rigid => self.muscles[i].rigid(path.mtu_length_m, a, previous_fiber, dt),
                Tendon::Compliant => {
                    // Seed Newton with the fibre continuing at its last velocity.
                    let guess = if history {
                        state.fiber_length_m + state.fiber_velocity_m_s * dt
                    } else {
                        self.config.muscles[i].optimal_fiber_length
                    };
                    self.muscles[i].compliant(path.mtu_length_m, a, previous_fiber, guess, dt)
                }
            };
            if !s.converged {
                flags |= ModelOutput::FLAG_NOT_CONVERGED;
            }
            *muscle_out = MuscleOutput {
                activation: a,
                force_n: s.force_n,
                moment_arm_m: path.moment_arm_m,
                torque_nm: path.moment_arm_m * s.force_n,
                fiber_length_m: s.fiber_length_m,
                mtu_length_m: path.mtu_length_m,
                tendon_length_m: s.tendon_length_m,
                pennation_rad: s.pennation_rad,
                fiber_velocity_m_s: s.fiber_velocity_m_s,
                mtu_velocity_m_s: if history {
                    (path.mtu_length_m - state.mtu_length_m) / dt
                } else {
                    0.0
                },
            };
            *state = MuscleState {
                fiber_length_m: s.fiber_length_m,
                fiber_velocity_m_s: s.fiber_velocity_m_s,
                mtu_length_m: path.mtu_length_m,
            };
            if m.is_flexor() {
                out.flexor_torque_nm += muscle_out.torque_nm;
            } else {
                out.extensor_torque_nm -= muscle_out.torque_nm;
            }
        }
        out.net_torque_nm = out.flexor_torque_nm - out.extensor_torque_nm;
        out.flags = flags;
        self.has_history = true;
        self.last_angle_rad = angle_rad;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn new_refuses_what_validation_refuses() {
        let compliant_paper = ModelConfig::preset(Preset::Paper, Tendon::Compliant);
        assert_eq!(
            ElbowModel::new(&compliant_paper).unwrap_err(),
            compliant_paper.validate().unwrap_err()
        );
        let mut bad_muscle = ModelConfig::preset(Preset::Arm26, Tendon::Rigid);
        bad_muscle.muscles[Muscle::Bra.index()].optimal_fiber_length = -0.1;
        assert_eq!(
            ElbowModel::new(&bad_muscle).unwrap_err(),
            bad_muscle.validate().unwrap_err()
        );
    }

    #[test]
    fn non_finite_inputs_are_replaced_and_flagged() {
        for tendon in [Tendon::Rigid, Tendon::Compliant] {
            let mut model = ElbowModel::new(&ModelConfig::preset(Preset::Arm26, tendon)).unwrap();
            let ok = model.tick(0.5, &[0.1; N_MUSCLES]);
            assert_eq!(ok.flags, 0);
            let mut a = [0.1; N_MUSCLES];
            a[2] = f64::NAN;
            let out = model.tick(f64::NAN, &a);
            assert_eq!(
                out.flags & ModelOutput::FLAG_INPUT_REPLACED,
                ModelOutput::FLAG_INPUT_REPLACED
            );
            assert_eq!(out.muscles[2].activation, 0.0);
            assert!(out.net_torque_nm.is_finite());
            // The angle was held, so the MTU did not move.
            assert_eq!(out.muscles[0].mtu_velocity_m_s, 0.0);
            let out = model.tick(2.6, &[0.1; N_MUSCLES]);
            assert_eq!(out.flags, ModelOutput::FLAG_ANGLE_EXTRAPOLATED);
        }
    }

    #[test]
    fn torques_add_up_and_double_uses_two_muscles() {
        let mut model =
            ElbowModel::new(&ModelConfig::preset(Preset::Double, Tendon::Rigid)).unwrap();
        let out = model.tick(1.0, &[0.3; N_MUSCLES]);
        for m in Muscle::ALL {
            let o = out.muscles[m.index()];
            assert_eq!(
                o.force_n > 0.0,
                matches!(m, Muscle::BicLong | Muscle::TriLong),
                "{m}"
            );
            assert_eq!(o.activation, 0.3);
        }
        let tri = out.muscles[Muscle::TriLong.index()];
        let bic = out.muscles[Muscle::BicLong.index()];
        assert!(tri.moment_arm_m < 0.0 && bic.moment_arm_m > 0.0);
        assert_eq!(out.extensor_torque_nm, -tri.torque_nm);
        assert_eq!(out.net_torque_nm, bic.torque_nm + tri.torque_nm);
    }

    #[test]
    fn reset_restarts_velocities_and_equilibrium() {
        let mut model =
            ElbowModel::new(&ModelConfig::preset(Preset::Arm26, Tendon::Compliant)).unwrap();
        let first = model.tick(0.3, &[0.2; N_MUSCLES]);
        for k in 1..200 {
            model.tick(0.3 + 0.002 * k as f64, &[0.2; N_MUSCLES]);
        }
        model.reset();
        let again = model.tick(0.3, &[0.2; N_MUSCLES]);
        assert_eq!(first, again);
        assert!(first
            .muscles
            .iter()
            .all(|m| m.fiber_velocity_m_s == 0.0 && m.mtu_velocity_m_s == 0.0));
    }

    #[test]
    fn wild_inputs_give_finite_outputs() {
        // A fixed linear congruential sequence: angles far outside the joint range, jumps,
        // activations outside [0, 1]. Every preset must stay finite and keep its state sane.
        let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
        let mut uniform = move || {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for (preset, tendon) in [
            (Preset::Paper, Tendon::Rigid),
            (Preset::Double, Tendon::Rigid),
            (Preset::Arm26, Tendon::Rigid),
            (Preset::Arm26, Tendon::Compliant),
        ] {
            let mut model = ElbowModel::new(&ModelConfig::preset(preset, tendon)).unwrap();
            for k in 0..5000 {
                let angle = if k % 100 < 50 {
                    6.0 * uniform() - 3.0
                } else {
                    0.02 * k as f64 % 2.2
                };
                let activation = std::array::from_fn(|_| 3.0 * uniform() - 1.0);
                let out = model.tick(angle, &activation);
                assert!(out.net_torque_nm.is_finite(), "{preset}/{tendon} tick {k}");
                for m in out.muscles {
                    assert!(
                        m.force_n.is_finite() && m.force_n >= -1e-9,
                        "{preset}/{tendon} tick {k}: {m:?}"
                    );
                    assert!(m.fiber_length_m.is_finite() && m.fiber_velocity_m_s.is_finite());
                }
                assert_eq!(
                    out.flags & ModelOutput::FLAG_NOT_CONVERGED,
                    0,
                    "{preset}/{tendon} tick {k}: angle {angle}, activations {activation:?}"
                );
            }
        }
    }
}

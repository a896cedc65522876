//! What a model is built from: the preset, the tendon and every parameter, in one
//! [`ModelConfig`] that [`ModelConfig::preset`] fills with a preset's defaults.
//!
//! # Presets and how each deviates from its source
//!
//! **`paper`** — the seed paper (Hu et al. 2021, §2.1–2.3) in the reading of
//! `shared/spec/paper-model.md`. Against the printed paper:
//! * Table 2 (P1) and Table 3 as the reference vectors in `shared/reference/paper_model/`
//!   use them (see `PAPER_TABLE_2`).
//! * Eq. 6: v_max = 8·l_mopt/s, no activation scaling (P4), f_v = 0 for v_n < −1 (P5),
//!   A_s = 0.25, f_M = 1.8; eq. 8 with k_PE = 4, ε0 = 0.5 (P6).
//! * Eq. 12: rigid tendon l_t = 1.02·l_topt (P8); compliant tendons are refused.
//! * Eq. 13 is replaced by the distance-to-line form, which equals −dl_mt/dθ (P10); eq. 15
//!   by the product form l_mt = l_mopt cos φ0 + l_t + r(θ)·θ·π/180 (P12). The triceps moment
//!   arm of eq. 14 (P11) is therefore *not* −dl_mt/dθ: that is the paper's model.
//! * Fibre velocity by backward difference at dt, v[0] = 0 (P13); no damping, F_VE = 0 (P14).
//! * Activation (eq. 4) is not part of this model: `tick` takes activations.
//!
//! **`double`** — the paper's double-muscle baseline (Fig. 3a) in the reading of P16:
//! BIClong and TRIlong carry the biceps and triceps lines with their `paper` Hill parameters;
//! the other four muscles report zero force, length and moment arm (their activation is
//! echoed). Deviations from P16 as printed, both as in the reference vectors: the triceps
//! l_0 is computed from the condition P16 states (l_m = l_mopt at θ = 0), 0.18193178 m, not
//! the printed 0.1819385 m; the biceps distances are |A| and |B| of Table 3's biceps points
//! unrounded, not the printed 0.117277 m and 0.047518 m.
//!
//! **`arm26`** — OpenSim 4.6 Arm26 (`shared/reference/opensim/arm26.osim`, shoulder at 0),
//! `Thelen2003Muscle` curves as in `shared/spec/arm26-model.md`. Against OpenSim:
//! * Geometry is a cubic-spline fit of OpenSim's length sweep, not OpenSim's path and wrap
//!   computation (within 0.1 mm / 0.2 mm of it, see
//!   `crates/nms-core/data/arm26_geometry.toml`); outside 0–130° the lengths continue linearly
//!   and the output is flagged.
//! * Compliant tendon: one backward-Euler step per tick (OpenSim integrates the fibre ODE with
//!   an error-controlled integrator); initial state from static equilibrium with v = 0
//!   (OpenSim's `computeInitialFiberEquilibrium` shares the MTU velocity between fibre and
//!   tendon by stiffness). Activation is floored at `minimum_activation` inside the solve.
//! * Rigid tendon: l_t = l_ts (OpenSim's `ignore_tendon_compliance`), activation as given,
//!   f_v floored at 0 below v_n = −1 (OpenSim's linear continuation would let the fibre push).
//! * No activation dynamics here (that is the activation stage's job). The compliant fibre
//!   is kept at cos φ ≥ 0.1 (OpenSim's maximum pennation) and ≥ 0.01·l_opt instead of
//!   OpenSim's exception when a fibre collapses.

use crate::geometry::{DoubleGeometryParams, PaperGeometryParams};
use crate::muscle::{MuscleParams, N_MUSCLES};

/// Which model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    Paper,
    Double,
    Arm26,
}

impl Preset {
    /// The config-file spelling ("paper", "double", "arm26").
    pub const fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Double => "double",
            Preset::Arm26 => "arm26",
        }
    }
}

impl std::fmt::Display for Preset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Tendon model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Tendon {
    /// Constant tendon length; the fibre follows the path.
    Rigid,
    /// Thelen tendon curve, fibre length a state (arm26 only).
    Compliant,
}

impl Tendon {
    /// The config-file spelling ("rigid", "compliant").
    pub const fn name(self) -> &'static str {
        match self {
            Tendon::Rigid => "rigid",
            Tendon::Compliant => "compliant",
        }
    }
}

impl std::fmt::Display for Tendon {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Everything a model is built from; start from [`ModelConfig::preset`] and change fields
/// (a calibration scales `max_isometric_force`, `optimal_fiber_length`,
/// `tendon_slack_length` per muscle).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelConfig {
    pub preset: Preset,
    pub tendon: Tendon,
    /// Fixed model step, s (the tick period; 0.001 at 1 kHz).
    pub dt_s: f64,
    /// Hill parameters in interface order (`Muscle::index`).
    pub muscles: [MuscleParams; N_MUSCLES],
    /// Rigid tendon length as a multiple of `tendon_slack_length` (paper P8: 1.02; arm26 1.0).
    pub rigid_tendon_length_factor: f64,
    /// Table 3 and eq. 14 constants (`paper` preset), including r0 and k_s.
    pub paper: PaperGeometryParams,
    /// Bone-axis attachment distances of the `double` preset.
    pub double: DoubleGeometryParams,
}

/// Seed paper Table 2 (P1) per muscle: F0 (N), l_mopt (m), l_topt (m), φ0 (deg), in
/// interface order. Only Table 3 of the paper was at hand in text form, so these numbers were
/// read back from the reference vectors (F0 = force/((a f_l f_v + f_PE) cos φ),
/// l_topt = l_t/1.02, l_mopt from f_l and v_n, φ0 from the fibre width); they agree with the
/// values P1 names (TRIlat l_topt 0.091, TRImed 0.098) and reproduce the vectors to 1e-9.
const PAPER_TABLE_2: [(f64, f64, f64, f64); N_MUSCLES] = [
    (798.5, 0.134, 0.143, 12.0), // TRIlong
    (624.3, 0.114, 0.091, 9.0),  // TRIlat
    (624.3, 0.114, 0.098, 9.0),  // TRImed
    (624.3, 0.116, 0.272, 0.0),  // BIClong
    (435.6, 0.132, 0.192, 0.0),  // BICshort
    (987.3, 0.086, 0.054, 0.0),  // BRA
];

/// arm26.osim `Thelen2003Muscle` sizes per muscle: max_isometric_force, optimal_fiber_length,
/// tendon_slack_length, pennation_angle_at_optimal (rad), in interface order. Every muscle
/// of the file also sets max_contraction_velocity 10, FmaxTendonStrain 0.033,
/// FmaxMuscleStrain 0.6, KshapeActive 0.5, KshapePassive 4, Af 0.3, Flen 1.8,
/// activation/deactivation time constants 0.01/0.04 s (shared/reference/opensim/arm26.osim,
/// the six `Thelen2003Muscle` elements, lines 992–1550).
const ARM26_SIZES: [(f64, f64, f64, f64); N_MUSCLES] = [
    (798.52, 0.134, 0.143, 0.20943951),  // TRIlong
    (624.3, 0.1138, 0.098, 0.15707963),  // TRIlat
    (624.3, 0.1138, 0.0908, 0.15707963), // TRImed
    (624.3, 0.1157, 0.2723, 0.0),        // BIClong
    (435.56, 0.1321, 0.1923, 0.0),       // BICshort
    (987.26, 0.0858, 0.0535, 0.0),       // BRA
];

impl ModelConfig {
    /// The defaults of a preset with the given tendon (an unsupported combination is kept
    /// and refused by [`ModelConfig::validate`]), dt = 1 ms.
    pub fn preset(preset: Preset, tendon: Tendon) -> ModelConfig {
        let muscles = match preset {
            Preset::Paper | Preset::Double => {
                PAPER_TABLE_2.map(|(f0, lopt, lt, phi_deg)| MuscleParams {
                    max_isometric_force: f0,
                    optimal_fiber_length: lopt,
                    tendon_slack_length: lt,
                    pennation_angle_at_optimal: f64::to_radians(phi_deg),
                    // Table 1: v_max = 8 l_mopt/s (P4), A_s = 0.25, f_M = 1.8 (P5),
                    // γ = 0.5 (P3), k_PE = 4, ε0 = 0.5 (P6).
                    max_contraction_velocity: 8.0,
                    af: 0.25,
                    flen: 1.8,
                    kshape_active: 0.5,
                    kshape_passive: 4.0,
                    fmax_muscle_strain: 0.5,
                    ..MuscleParams::default()
                })
            }
            Preset::Arm26 => ARM26_SIZES.map(|(f0, lopt, lts, phi)| MuscleParams {
                max_isometric_force: f0,
                optimal_fiber_length: lopt,
                tendon_slack_length: lts,
                pennation_angle_at_optimal: phi,
                max_contraction_velocity: 10.0,
                fmax_tendon_strain: 0.033,
                fmax_muscle_strain: 0.6,
                kshape_active: 0.5,
                kshape_passive: 4.0,
                af: 0.3,
                flen: 1.8,
                activation_time_constant: 0.01,
                deactivation_time_constant: 0.04,
                ..MuscleParams::default()
            }),
        };
        ModelConfig {
            preset,
            tendon,
            dt_s: 0.001,
            muscles,
            rigid_tendon_length_factor: match preset {
                Preset::Paper | Preset::Double => 1.02,
                Preset::Arm26 => 1.0,
            },
            paper: PaperGeometryParams::default(),
            double: DoubleGeometryParams::default(),
        }
    }
}

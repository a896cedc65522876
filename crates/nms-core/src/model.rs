//! The elbow model: six Hill-type muscles on one of three geometries, ticked at a fixed
//! step. [`ElbowModel::new`] validates and allocates; [`ElbowModel::tick`] never fails, never
//! allocates, never locks.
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
//!
//! # Conventions
//! Angles in radians at this interface, flexion positive, 0 = full extension. Moment arms are
//! signed as in OpenSim (extensors negative); a muscle's torque is r·F. `flexor_torque_nm` is
//! the sum over BIClong, BICshort, BRA, `extensor_torque_nm` the *magnitude* of the sum over
//! the triceps heads (usually positive), and `net_torque_nm = flexor − extensor` (paper
//! eq. 16 / P15).

use thiserror::Error;

use crate::curves::ForceVelocityVariant;
use crate::geometry::{
    Arm26Geometry, DoubleGeometry, DoubleGeometryParams, FlexorLine, GeometryError, MusclePath,
    PaperGeometry, PaperGeometryParams,
};
use crate::hill::HillMuscle;
use crate::muscle::{Muscle, MuscleParams, N_MUSCLES};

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

/// Why a configuration was refused: one variant per kind of bound, naming what is at fault.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    #[error("muscle {muscle}: {property} = {value} is out of range (must be {bound})")]
    MuscleParam {
        muscle: Muscle,
        property: &'static str,
        value: f64,
        bound: &'static str,
    },
    #[error("model: {field} = {value} is out of range (must be {bound})")]
    Setting {
        field: &'static str,
        value: f64,
        bound: &'static str,
    },
    #[error(
        "model: tendon = \"compliant\" is only available with preset \"arm26\", not \"{preset}\""
    )]
    CompliantNeedsArm26 { preset: Preset },
    #[error(transparent)]
    Arm26Geometry(#[from] GeometryError),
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
    /// and refused by [`ElbowModel::new`]), dt = 1 ms.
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

    /// Every bound this configuration violates, one error each (empty when valid).
    pub fn validation_errors(&self) -> Vec<ModelError> {
        let mut errors = Vec::new();
        if self.tendon == Tendon::Compliant && self.preset != Preset::Arm26 {
            errors.push(ModelError::CompliantNeedsArm26 {
                preset: self.preset,
            });
        }
        let mut setting = |field: &'static str, value: f64, ok: bool, bound: &'static str| {
            if !ok {
                errors.push(ModelError::Setting {
                    field,
                    value,
                    bound,
                });
            }
        };
        setting(
            "dt_s",
            self.dt_s,
            self.dt_s > 0.0 && self.dt_s.is_finite(),
            "> 0 and finite",
        );
        let k = self.rigid_tendon_length_factor;
        setting(
            "rigid_tendon_length_factor",
            k,
            k > 0.0 && k.is_finite(),
            "> 0 and finite",
        );
        let p = &self.paper;
        for (field, line) in [
            ("paper.bic_long", &p.bic_long),
            ("paper.bic_short", &p.bic_short),
            ("paper.bra", &p.bra),
        ] {
            let all_finite = line
                .origin_m
                .iter()
                .chain(&line.insertion_m)
                .all(|x| x.is_finite())
                && line.extra_length_m.is_finite();
            setting(field, f64::NAN, all_finite, "finite points and l_0");
            let gap = line_radius_gap(line);
            setting(
                field,
                gap,
                gap > 1e-6,
                "origin and insertion at different distances from the elbow (> 1 µm)",
            );
        }
        setting(
            "paper.extensor_r0_m",
            p.extensor_r0_m,
            p.extensor_r0_m.is_finite(),
            "finite",
        );
        setting(
            "paper.extensor_ks_m",
            p.extensor_ks_m,
            p.extensor_ks_m.is_finite(),
            "finite",
        );
        let d = &self.double;
        for (field, value) in [
            ("double.biceps_origin_m", d.biceps_origin_m),
            ("double.biceps_insertion_m", d.biceps_insertion_m),
            ("double.triceps_insertion_m", d.triceps_insertion_m),
        ] {
            setting(
                field,
                value,
                value > 0.0 && value.is_finite(),
                "> 0 and finite",
            );
        }
        setting(
            "double.triceps_origin_m",
            d.triceps_origin_m,
            d.triceps_origin_m > d.triceps_insertion_m && d.triceps_origin_m.is_finite(),
            "> double.triceps_insertion_m and finite",
        );
        setting(
            "double.biceps_extra_length_m",
            d.biceps_extra_length_m,
            d.biceps_extra_length_m.is_finite(),
            "finite",
        );
        for m in Muscle::ALL {
            validate_muscle(m, &self.muscles[m.index()], &mut errors);
        }
        errors
    }

    /// The first violated bound, if any.
    pub fn validate(&self) -> Result<(), ModelError> {
        match self.validation_errors().into_iter().next() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

/// ||A|| − ||B|| in the xz plane: zero would let the flexor line pass through its origin.
fn line_radius_gap(line: &FlexorLine) -> f64 {
    let [xa, _, za] = line.origin_m;
    let [xb, _, zb] = line.insertion_m;
    (xa.hypot(za) - xb.hypot(zb)).abs()
}

fn validate_muscle(m: Muscle, p: &MuscleParams, errors: &mut Vec<ModelError>) {
    let mut check = |property: &'static str, value: f64, ok: bool, bound: &'static str| {
        if !ok {
            errors.push(ModelError::MuscleParam {
                muscle: m,
                property,
                value,
                bound,
            });
        }
    };
    let positive = |x: f64| x > 0.0 && x.is_finite();
    check(
        "max_isometric_force",
        p.max_isometric_force,
        positive(p.max_isometric_force),
        "> 0 N",
    );
    check(
        "optimal_fiber_length",
        p.optimal_fiber_length,
        positive(p.optimal_fiber_length),
        "> 0 m",
    );
    check(
        "tendon_slack_length",
        p.tendon_slack_length,
        positive(p.tendon_slack_length),
        "> 0 m",
    );
    let phi = p.pennation_angle_at_optimal;
    check(
        "pennation_angle_at_optimal",
        phi,
        (0.0..1.4).contains(&phi),
        "in [0, 1.4) rad",
    );
    check(
        "max_contraction_velocity",
        p.max_contraction_velocity,
        positive(p.max_contraction_velocity),
        "> 0 optimal lengths/s",
    );
    check(
        "FmaxTendonStrain",
        p.fmax_tendon_strain,
        positive(p.fmax_tendon_strain),
        "> 0",
    );
    check(
        "FmaxMuscleStrain",
        p.fmax_muscle_strain,
        positive(p.fmax_muscle_strain),
        "> 0",
    );
    check(
        "KshapeActive",
        p.kshape_active,
        positive(p.kshape_active),
        "> 0",
    );
    check(
        "KshapePassive",
        p.kshape_passive,
        positive(p.kshape_passive),
        "> 0",
    );
    check("Af", p.af, positive(p.af), "> 0");
    check("Flen", p.flen, p.flen > 1.0 && p.flen.is_finite(), "> 1");
    let th = p.fv_linear_extrap_threshold;
    check(
        "fv_linear_extrap_threshold",
        th,
        th > 1.0 / p.flen && th < 1.0,
        "in (1/Flen, 1)",
    );
    check(
        "activation_time_constant",
        p.activation_time_constant,
        positive(p.activation_time_constant),
        "> 0 s",
    );
    check(
        "deactivation_time_constant",
        p.deactivation_time_constant,
        positive(p.deactivation_time_constant),
        "> 0 s",
    );
    check(
        "minimum_activation",
        p.minimum_activation,
        p.minimum_activation > 0.0 && p.minimum_activation < 1.0,
        "in (0, 1)",
    );
}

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
    fn every_preset_default_is_valid_and_compliant_needs_arm26() {
        for preset in [Preset::Paper, Preset::Double, Preset::Arm26] {
            assert_eq!(
                ModelConfig::preset(preset, Tendon::Rigid).validate(),
                Ok(())
            );
        }
        assert_eq!(
            ModelConfig::preset(Preset::Arm26, Tendon::Compliant).validate(),
            Ok(())
        );
        let err =
            ElbowModel::new(&ModelConfig::preset(Preset::Paper, Tendon::Compliant)).unwrap_err();
        assert_eq!(
            err,
            ModelError::CompliantNeedsArm26 {
                preset: Preset::Paper
            }
        );
        assert!(err.to_string().contains("\"paper\""), "{err}");
    }

    #[test]
    fn validation_names_every_bad_muscle_property() {
        let mut c = ModelConfig::preset(Preset::Arm26, Tendon::Rigid);
        c.muscles[Muscle::Bra.index()].optimal_fiber_length = -0.1;
        c.muscles[Muscle::TriLat.index()].flen = 0.9;
        c.dt_s = 0.0;
        let errors = c.validation_errors();
        let texts: Vec<String> = errors.iter().map(ToString::to_string).collect();
        assert!(
            texts
                .iter()
                .any(|t| t.starts_with("muscle BRA: optimal_fiber_length = -0.1")),
            "{texts:?}"
        );
        assert!(
            texts
                .iter()
                .any(|t| t.starts_with("muscle TRIlat: Flen = 0.9")),
            "{texts:?}"
        );
        assert!(
            texts.iter().any(|t| t.starts_with("model: dt_s = 0")),
            "{texts:?}"
        );
        // Flen 0.9 also breaks the extrapolation threshold bound: four errors in all.
        assert_eq!(errors.len(), 4, "{texts:?}");
        assert!(ElbowModel::new(&c).is_err());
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

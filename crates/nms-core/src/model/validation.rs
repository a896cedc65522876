//! Validation of a [`ModelConfig`]: every bound a configuration must meet before a model is
//! built from it, each violation reported as one [`ModelError`] naming what is at fault.

use thiserror::Error;

use super::preset::{ModelConfig, Preset, Tendon};
use crate::geometry::{FlexorLine, GeometryError};
use crate::muscle::{Muscle, MuscleParams};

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

impl ModelConfig {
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
        let err = ModelConfig::preset(Preset::Paper, Tendon::Compliant)
            .validate()
            .unwrap_err();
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
    }
}

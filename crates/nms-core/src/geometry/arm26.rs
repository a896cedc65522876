//! OpenSim Arm26 muscle paths (`arm26-model.md`, Geometry): one uniform cubic B-spline of
//! l_mt(θ) per muscle, least-squares fitted to OpenSim's own sweep
//! (`shared/reference/opensim/geometry_sweep.csv`: `Muscle::getLength` and
//! `computeMomentArm` every degree, shoulder 0) by `fit-arm26-geometry`. The moment arm is
//! the spline's r = −dl_mt/dθ, so virtual work holds by construction. The coefficients live
//! in `crates/nms-core/data/arm26_geometry.toml` and are compiled in.
//!
//! Outside the fitted range (0–130°, Arm26's `r_elbow_flex` range) the lengths continue
//! linearly with the end moment arm; callers learn of it through `paths`' flag.

use serde::Deserialize;
use thiserror::Error;

use super::muscle_path::MusclePath;
use crate::muscle::{Muscle, N_MUSCLES};
use crate::spline::{fit_values_and_derivatives, FitError, UniformKnots};

/// The fitted coefficients shipped with the crate.
const BUILTIN_TOML: &str = include_str!("../../data/arm26_geometry.toml");

/// Why an Arm26 geometry could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GeometryError {
    #[error("arm26 geometry: {0}")]
    Toml(String),
    #[error("arm26 geometry: muscle {muscle}: {found} coefficients, the knots need {expected}")]
    CoefficientCount {
        muscle: &'static str,
        found: usize,
        expected: usize,
    },
    #[error("arm26 geometry: muscle {muscle}: coefficient {index} is not finite")]
    NonFiniteCoefficient { muscle: &'static str, index: usize },
    #[error("arm26 geometry: knot_step_rad and angle_start_rad must be finite, the step > 0, intervals >= 1")]
    BadKnots,
    #[error("arm26 geometry fit: muscle {muscle}: {source}")]
    Fit {
        muscle: &'static str,
        source: FitError,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GeometryFile {
    angle_start_rad: f64,
    knot_step_rad: f64,
    intervals: usize,
    muscles: CoefficientTable,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CoefficientTable {
    #[serde(rename = "TRIlong")]
    tri_long: Vec<f64>,
    #[serde(rename = "TRIlat")]
    tri_lat: Vec<f64>,
    #[serde(rename = "TRImed")]
    tri_med: Vec<f64>,
    #[serde(rename = "BIClong")]
    bic_long: Vec<f64>,
    #[serde(rename = "BICshort")]
    bic_short: Vec<f64>,
    #[serde(rename = "BRA")]
    bra: Vec<f64>,
}

/// Spline muscle paths of Arm26; all six muscles share the knots.
#[derive(Debug, Clone, PartialEq)]
pub struct Arm26Geometry {
    knots: UniformKnots,
    /// Length-spline coefficients (m) per muscle, in interface order.
    coefficients: [Vec<f64>; N_MUSCLES],
}

impl Arm26Geometry {
    /// The geometry compiled in from `crates/nms-core/data/arm26_geometry.toml`.
    pub fn builtin() -> Result<Self, GeometryError> {
        Self::from_toml_str(BUILTIN_TOML)
    }

    /// Parses the format `fit-arm26-geometry` writes.
    pub fn from_toml_str(text: &str) -> Result<Self, GeometryError> {
        let file: GeometryFile =
            toml::from_str(text).map_err(|e| GeometryError::Toml(e.message().to_string()))?;
        let knots_ok = file.knot_step_rad.is_finite()
            && file.knot_step_rad > 0.0
            && file.angle_start_rad.is_finite()
            && file.intervals > 0;
        if !knots_ok {
            return Err(GeometryError::BadKnots);
        }
        let knots = UniformKnots {
            start: file.angle_start_rad,
            step: file.knot_step_rad,
            intervals: file.intervals,
        };
        let t = file.muscles;
        let coefficients = [
            t.tri_long,
            t.tri_lat,
            t.tri_med,
            t.bic_long,
            t.bic_short,
            t.bra,
        ];
        for (m, c) in Muscle::ALL.into_iter().zip(&coefficients) {
            if c.len() != knots.n_coefficients() {
                return Err(GeometryError::CoefficientCount {
                    muscle: m.name(),
                    found: c.len(),
                    expected: knots.n_coefficients(),
                });
            }
            if let Some(index) = c.iter().position(|x| !x.is_finite()) {
                return Err(GeometryError::NonFiniteCoefficient {
                    muscle: m.name(),
                    index,
                });
            }
        }
        Ok(Self {
            knots,
            coefficients,
        })
    }

    /// Fits one length spline per muscle to sampled lengths and OpenSim-signed moment arms
    /// (`lengths_m[muscle][sample]`), each weighted by its tolerance.
    pub fn fit(
        knots: UniformKnots,
        angles_rad: &[f64],
        lengths_m: &[Vec<f64>; N_MUSCLES],
        moment_arms_m: &[Vec<f64>; N_MUSCLES],
        length_tolerance_m: f64,
        moment_arm_tolerance_m: f64,
    ) -> Result<Self, GeometryError> {
        let mut coefficients: [Vec<f64>; N_MUSCLES] = Default::default();
        for m in Muscle::ALL {
            let i = m.index();
            // r = −dl/dθ: the derivative samples are −r.
            let slopes: Vec<f64> = moment_arms_m[i].iter().map(|r| -r).collect();
            coefficients[i] = fit_values_and_derivatives(
                knots,
                angles_rad,
                &lengths_m[i],
                &slopes,
                length_tolerance_m,
                moment_arm_tolerance_m,
            )
            .map_err(|source| GeometryError::Fit {
                muscle: m.name(),
                source,
            })?;
        }
        Ok(Self {
            knots,
            coefficients,
        })
    }

    /// The file `from_toml_str` reads, `header` (already `#`-commented) first.
    pub fn to_toml_string(&self, header: &str) -> String {
        let mut out = String::from(header);
        out.push_str(&format!(
            "angle_start_rad = {:?}\nknot_step_rad = {:?}\nintervals = {}\n\n[muscles]\n",
            self.knots.start, self.knots.step, self.knots.intervals
        ));
        for m in Muscle::ALL {
            out.push_str(&format!("{} = [\n", m.name()));
            for c in &self.coefficients[m.index()] {
                out.push_str(&format!("    {c:?},\n"));
            }
            out.push_str("]\n");
        }
        out
    }

    /// The shared knots.
    pub fn knots(&self) -> UniformKnots {
        self.knots
    }

    /// Paths of all six muscles at `angle_rad`, and whether the angle lay outside the fitted
    /// range (the lengths are then continued linearly).
    pub fn paths(&self, angle_rad: f64) -> ([MusclePath; N_MUSCLES], bool) {
        let w = self.knots.weights(angle_rad);
        let mut out = [MusclePath::default(); N_MUSCLES];
        for (path, c) in out.iter_mut().zip(&self.coefficients) {
            let (length, slope) = w.apply(c);
            *path = MusclePath {
                mtu_length_m: length,
                moment_arm_m: -slope,
            };
        }
        (out, w.extrapolated())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_geometry_loads_and_has_opensim_signs() {
        let g = Arm26Geometry::builtin().unwrap();
        let (paths, extrapolated) = g.paths(60f64.to_radians());
        assert!(!extrapolated);
        for m in Muscle::ALL {
            let r = paths[m.index()].moment_arm_m;
            assert_eq!(r > 0.0, m.is_flexor(), "{} moment arm {r}", m.name());
            assert!(r.abs() > 0.005 && r.abs() < 0.06);
        }
        assert!(g.paths(-0.1).1 && g.paths(2.5).1);
    }

    #[test]
    fn toml_round_trip_is_exact() {
        let g = Arm26Geometry::builtin().unwrap();
        let again = Arm26Geometry::from_toml_str(&g.to_toml_string("# test\n")).unwrap();
        assert_eq!(g, again);
    }

    #[test]
    fn malformed_files_name_the_muscle() {
        let g = Arm26Geometry::builtin().unwrap();
        let text = g
            .to_toml_string("")
            .replacen("BRA = [\n", "BRA = [\n    1.0,\n", 1);
        let err = Arm26Geometry::from_toml_str(&text).unwrap_err();
        assert!(err.to_string().contains("BRA"), "{err}");
        let err = Arm26Geometry::from_toml_str("intervals = 3").unwrap_err();
        assert!(matches!(err, GeometryError::Toml(_)), "{err}");
    }
}

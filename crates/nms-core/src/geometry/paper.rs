//! The seed paper's six-muscle geometry (§2.2, eqs. 10–15, Table 3) in the reading of
//! `paper-model.md` P9–P12: straight lines for the flexors, the linear moment-arm law with the
//! product-form length for the triceps heads.
//!
//! Coordinates (paper §2.2): origin at the elbow centre, x forward, y medial, z up along the
//! upper arm; the forearm rotates about y by the flexion angle θ (eq. 10).

use super::muscle_path::MusclePath;
use crate::muscle::{Muscle, MuscleParams, N_MUSCLES};

/// One flexor line of Table 3: origin A on the upper arm, insertion B on the forearm (given
/// at θ = 0), and the constant length l_0 added to |AC| (eq. 11).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlexorLine {
    pub origin_m: [f64; 3],
    pub insertion_m: [f64; 3],
    pub extra_length_m: f64,
}

/// The paper's geometry constants; `Default` is Table 3 and eq. 14 (P11).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperGeometryParams {
    pub bic_long: FlexorLine,
    pub bic_short: FlexorLine,
    pub bra: FlexorLine,
    /// Triceps moment arm at full extension, r0 of eq. 14 (0.020 m).
    pub extensor_r0_m: f64,
    /// Decrease of the triceps moment arm per 90° of flexion, k_s of eq. 14 (0.004 m).
    pub extensor_ks_m: f64,
}

impl Default for PaperGeometryParams {
    fn default() -> Self {
        // Table 3 (Hu et al. 2021): both biceps heads share A and B; l_0 differs.
        let biceps = |extra_length_m| FlexorLine {
            origin_m: [0.023, 0.0, 0.115],
            insertion_m: [0.007, 0.0, -0.047],
            extra_length_m,
        };
        Self {
            bic_long: biceps(0.263),
            bic_short: biceps(0.178),
            bra: FlexorLine {
                origin_m: [0.008, 0.0, 0.115],
                insertion_m: [0.007, 0.0, -0.023],
                extra_length_m: 0.010,
            },
            extensor_r0_m: 0.020,
            extensor_ks_m: 0.004,
        }
    }
}

/// The paper geometry, with the per-muscle constants of eq. 15 precomputed.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperGeometry {
    params: PaperGeometryParams,
    /// l_mopt·cos φ0 + l_t of each triceps head (P12); 0 for the flexors.
    extensor_base_length_m: [f64; N_MUSCLES],
}

impl FlexorLine {
    /// Eqs. 10, 11 and 13 (P9, P10): C = R(θ)·B, l_mt = |AC| + l_0,
    /// r = (z_A·x_C − x_A·z_C)/|AC|, which is exactly −dl_mt/dθ. (P10 divides by the xz part
    /// of |AC|; Table 3 has y = 0 throughout, where the two agree, and the 3-D length keeps
    /// r = −dl/dθ for any y.)
    pub fn path(&self, sin_theta: f64, cos_theta: f64) -> MusclePath {
        let [xa, ya, za] = self.origin_m;
        let [xb, yb, zb] = self.insertion_m;
        let xc = xb * cos_theta - zb * sin_theta;
        let zc = xb * sin_theta + zb * cos_theta;
        let (dx, dy, dz) = (xc - xa, yb - ya, zc - za);
        let length = (dx * dx + dy * dy + dz * dz).sqrt();
        MusclePath {
            mtu_length_m: length + self.extra_length_m,
            moment_arm_m: (za * xc - xa * zc) / length,
        }
    }
}

impl PaperGeometry {
    /// `muscles` supply l_mopt, φ0 and l_topt of the triceps heads; the tendon of eq. 15 is
    /// `rigid_tendon_length_factor`·l_topt (P8: 1.02).
    pub fn new(
        params: PaperGeometryParams,
        muscles: &[MuscleParams; N_MUSCLES],
        rigid_tendon_length_factor: f64,
    ) -> Self {
        let mut extensor_base_length_m = [0.0; N_MUSCLES];
        for m in Muscle::ALL.into_iter().filter(|m| !m.is_flexor()) {
            let p = &muscles[m.index()];
            extensor_base_length_m[m.index()] = p.optimal_fiber_length
                * p.pennation_angle_at_optimal.cos()
                + rigid_tendon_length_factor * p.tendon_slack_length;
        }
        Self {
            params,
            extensor_base_length_m,
        }
    }

    /// Paths of all six muscles at `angle_rad`.
    pub fn paths(&self, angle_rad: f64) -> [MusclePath; N_MUSCLES] {
        let (sin_theta, cos_theta) = angle_rad.sin_cos();
        let angle_deg = angle_rad.to_degrees();
        // Eq. 14 (P11): one moment arm for all three heads, θ in degrees.
        let r = self.params.extensor_r0_m - self.params.extensor_ks_m * angle_deg / 90.0;
        let mut out = [MusclePath::default(); N_MUSCLES];
        for m in Muscle::ALL {
            out[m.index()] = match m {
                Muscle::BicLong => self.params.bic_long.path(sin_theta, cos_theta),
                Muscle::BicShort => self.params.bic_short.path(sin_theta, cos_theta),
                Muscle::Bra => self.params.bra.path(sin_theta, cos_theta),
                // Eq. 15 (P12), product form: l_mt = l_mopt cos φ0 + l_t + r(θ)·θ·π/180.
                Muscle::TriLong | Muscle::TriLat | Muscle::TriMed => MusclePath {
                    mtu_length_m: self.extensor_base_length_m[m.index()]
                        + r * angle_deg * std::f64::consts::PI / 180.0,
                    moment_arm_m: -r,
                },
            };
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flexor_moment_arm_is_minus_length_derivative() {
        let line = PaperGeometryParams::default().bic_long;
        for deg in [0.0f64, 20.48, 45.0, 90.0, 120.0] {
            let th = deg.to_radians();
            let h = 1e-6;
            let l = |t: f64| line.path(t.sin(), t.cos()).mtu_length_m;
            let numeric = -(l(th + h) - l(th - h)) / (2.0 * h);
            let r = line.path(th.sin(), th.cos()).moment_arm_m;
            // Central difference with h = 1e-6 rad: error ~1e-12 m here.
            assert!(
                (numeric - r).abs() < 1e-9,
                "θ = {deg}°: r {r}, −dl/dθ {numeric}"
            );
        }
    }

    #[test]
    fn triceps_heads_start_at_their_rest_length() {
        let mut muscles = [MuscleParams::default(); N_MUSCLES];
        let p = &mut muscles[Muscle::TriLong.index()];
        p.optimal_fiber_length = 0.134;
        p.tendon_slack_length = 0.143;
        p.pennation_angle_at_optimal = 12f64.to_radians();
        let g = PaperGeometry::new(PaperGeometryParams::default(), &muscles, 1.02);
        let at0 = g.paths(0.0)[Muscle::TriLong.index()];
        let expected = 0.134 * 12f64.to_radians().cos() + 1.02 * 0.143;
        assert!((at0.mtu_length_m - expected).abs() < 1e-15);
        assert_eq!(at0.moment_arm_m, -0.020);
        // At 90°: r = 0.016, l grows by r·π/2.
        let at90 = g.paths(90f64.to_radians())[Muscle::TriLong.index()];
        assert!((at90.moment_arm_m + 0.016).abs() < 1e-15);
        assert!((at90.mtu_length_m - expected - 0.016 * std::f64::consts::FRAC_PI_2).abs() < 1e-14);
    }
}

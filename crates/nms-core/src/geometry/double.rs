//! The double-muscle baseline of the seed paper (Fig. 3a) in the reading of `paper-model.md`
//! P16: one biceps and one triceps, each a straight line between points on the two bone axes.

use super::muscle_path::MusclePath;
use crate::muscle::{Muscle, MuscleParams, N_MUSCLES};

/// Distances of the attachment points from the elbow centre along the bone axes (P16).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoubleGeometryParams {
    /// |OA|: biceps origin on the upper arm (0.117277 m).
    pub biceps_origin_m: f64,
    /// |OB|: biceps insertion on the forearm (0.047518 m).
    pub biceps_insertion_m: f64,
    /// l_0 added to |AC| (0.263 m).
    pub biceps_extra_length_m: f64,
    /// |OD|: triceps origin on the upper arm (0.115 m).
    pub triceps_origin_m: f64,
    /// |OE|: triceps insertion behind the elbow, on the forearm's extension (0.020 m).
    pub triceps_insertion_m: f64,
}

impl Default for DoubleGeometryParams {
    /// P16's values. Its 0.117277 m and 0.047518 m are |A| and |B| of Table 3's biceps points
    /// rounded; the reference vectors use the unrounded distances, and so does this.
    fn default() -> Self {
        Self {
            biceps_origin_m: f64::hypot(0.023, 0.115),
            biceps_insertion_m: f64::hypot(0.007, 0.047),
            biceps_extra_length_m: 0.263,
            triceps_origin_m: 0.115,
            triceps_insertion_m: 0.020,
        }
    }
}

/// The double-muscle geometry: BIClong carries the biceps line, TRIlong the triceps line;
/// the other four muscles get a zero path.
#[derive(Debug, Clone, PartialEq)]
pub struct DoubleGeometry {
    params: DoubleGeometryParams,
    /// l_0 of the triceps line, chosen so that its fibre is at l_mopt at θ = 0 (P16).
    triceps_extra_length_m: f64,
}

impl DoubleGeometry {
    /// `muscles[TRIlong]` fixes the triceps l_0 = l_mopt cos φ0 + l_t − (d − e), with
    /// l_t = `rigid_tendon_length_factor`·l_topt. (P16 prints l_0 = 0.1819385 m; the
    /// condition it states, l_m = l_mopt at θ = 0, gives 0.18193178 m with Table 2's
    /// TRIlong, and that is what the reference vectors use.)
    pub fn new(
        params: DoubleGeometryParams,
        muscles: &[MuscleParams; N_MUSCLES],
        rigid_tendon_length_factor: f64,
    ) -> Self {
        let p = &muscles[Muscle::TriLong.index()];
        let rest_mtu_length_m = p.optimal_fiber_length * p.pennation_angle_at_optimal.cos()
            + rigid_tendon_length_factor * p.tendon_slack_length;
        Self {
            params,
            triceps_extra_length_m: rest_mtu_length_m
                - (params.triceps_origin_m - params.triceps_insertion_m),
        }
    }

    /// Paths at `angle_rad`: BIClong and TRIlong set, the rest zero.
    pub fn paths(&self, angle_rad: f64) -> [MusclePath; N_MUSCLES] {
        let (sin_theta, cos_theta) = angle_rad.sin_cos();
        let (a, b) = (self.params.biceps_origin_m, self.params.biceps_insertion_m);
        let (d, e) = (
            self.params.triceps_origin_m,
            self.params.triceps_insertion_m,
        );
        // B hangs below the elbow: |AC|² = a² + b² + 2ab cos θ, r = ab sin θ/|AC|.
        let biceps = (a * a + b * b + 2.0 * a * b * cos_theta).sqrt();
        // E sits above the elbow: |DF|² = d² + e² − 2de cos θ, r = de sin θ/|DF|.
        let triceps = (d * d + e * e - 2.0 * d * e * cos_theta).sqrt();
        let mut out = [MusclePath::default(); N_MUSCLES];
        out[Muscle::BicLong.index()] = MusclePath {
            mtu_length_m: biceps + self.params.biceps_extra_length_m,
            moment_arm_m: a * b * sin_theta / biceps,
        };
        out[Muscle::TriLong.index()] = MusclePath {
            mtu_length_m: triceps + self.triceps_extra_length_m,
            moment_arm_m: -d * e * sin_theta / triceps,
        };
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moment_arms_are_minus_length_derivatives() {
        let g = DoubleGeometry::new(
            DoubleGeometryParams::default(),
            &[MuscleParams::default(); N_MUSCLES],
            1.02,
        );
        for deg in [5.0f64, 45.0, 90.0, 125.0] {
            let th = deg.to_radians();
            let h = 1e-6;
            for m in [Muscle::BicLong, Muscle::TriLong] {
                let l = |t: f64| g.paths(t)[m.index()].mtu_length_m;
                let numeric = -(l(th + h) - l(th - h)) / (2.0 * h);
                let r = g.paths(th)[m.index()].moment_arm_m;
                // Central difference, h = 1e-6 rad: error well below 1e-9 m.
                assert!((numeric - r).abs() < 1e-9, "{} at {deg}°", m.name());
            }
        }
        assert_eq!(g.paths(1.0)[Muscle::Bra.index()], MusclePath::default());
    }
}

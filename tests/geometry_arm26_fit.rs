//! The compiled-in `arm26` geometry (`crates/nms-core/data/arm26_geometry.toml`) against
//! OpenSim's sweep (`shared/reference/opensim/geometry_sweep.csv`, every degree 0–130°).

mod common;

use nms_core::geometry::Arm26Geometry;
use nms_core::{Muscle, N_MUSCLES};

/// Acceptance bounds of `arm26-model.md`: length within 0.1 mm, moment arm within 0.2 mm.
const LENGTH_BOUND_M: f64 = 1e-4;
const MOMENT_ARM_BOUND_M: f64 = 2e-4;

struct Sweep {
    angles_rad: Vec<f64>,
    lengths_m: [Vec<f64>; N_MUSCLES],
    moment_arms_m: [Vec<f64>; N_MUSCLES],
}

fn read_sweep() -> Option<Sweep> {
    let path = common::shared_file("reference/opensim/geometry_sweep.csv")?;
    let table = common::CsvTable::read(&path);
    let per_muscle =
        |suffix: &str| Muscle::ALL.map(|m| table.column(&format!("{}_{suffix}", m.name())));
    Some(Sweep {
        angles_rad: table
            .column("elbow_angle_deg")
            .into_iter()
            .map(f64::to_radians)
            .collect(),
        lengths_m: per_muscle("mtu_length_m"),
        moment_arms_m: per_muscle("moment_arm_elbow_m"),
    })
}

#[test]
fn builtin_geometry_is_within_bounds_at_every_sampled_angle() {
    let Some(sweep) = read_sweep() else {
        return;
    };
    assert_eq!(sweep.angles_rad.len(), 131);
    let geometry = Arm26Geometry::builtin().unwrap();
    for m in Muscle::ALL {
        let i = m.index();
        let (mut dl, mut dr) = (0.0f64, 0.0f64);
        for (k, &angle) in sweep.angles_rad.iter().enumerate() {
            let (paths, extrapolated) = geometry.paths(angle);
            assert!(
                !extrapolated,
                "{}° lies in the fitted range",
                angle.to_degrees()
            );
            dl = dl.max((paths[i].mtu_length_m - sweep.lengths_m[i][k]).abs());
            dr = dr.max((paths[i].moment_arm_m - sweep.moment_arms_m[i][k]).abs());
        }
        println!(
            "{:<8} max |Δl_mt| = {dl:.3e} m, max |Δr| = {dr:.3e} m",
            m.name()
        );
        assert!(dl <= LENGTH_BOUND_M, "{}: length error {dl} m", m.name());
        assert!(
            dr <= MOMENT_ARM_BOUND_M,
            "{}: moment arm error {dr} m",
            m.name()
        );
    }
}

#[test]
fn builtin_geometry_is_what_the_fit_tool_makes_from_the_sweep() {
    let Some(sweep) = read_sweep() else {
        return;
    };
    let builtin = Arm26Geometry::builtin().unwrap();
    let refit = Arm26Geometry::fit(
        builtin.knots(),
        &sweep.angles_rad,
        &sweep.lengths_m,
        &sweep.moment_arms_m,
        LENGTH_BOUND_M,
        MOMENT_ARM_BOUND_M,
    )
    .unwrap();
    // Same data, same solver: only rounding differs (SVD on another CPU, say). 1e-12 m is
    // a millionth of the length bound; a stale config file would differ far more.
    for k in 0..=1300 {
        let angle = (k as f64 * 0.1).to_radians();
        let (a, _) = builtin.paths(angle);
        let (b, _) = refit.paths(angle);
        for m in Muscle::ALL {
            let (a, b) = (a[m.index()], b[m.index()]);
            assert!(
                (a.mtu_length_m - b.mtu_length_m).abs() < 1e-12,
                "{} at {k}",
                m.name()
            );
            assert!(
                (a.moment_arm_m - b.moment_arm_m).abs() < 1e-10,
                "{} at {k}",
                m.name()
            );
        }
    }
}

#[test]
fn moment_arm_is_minus_the_length_derivative_everywhere() {
    let geometry = Arm26Geometry::builtin().unwrap();
    // Between and beyond the knots, including the linear continuation past 0° and 130°.
    let h = 1e-6;
    for k in -20..=1420 {
        let angle = (k as f64 * 0.0917).to_radians();
        let l = |t: f64| geometry.paths(t).0;
        let (plus, minus, here) = (l(angle + h), l(angle - h), l(angle));
        for m in Muscle::ALL {
            let i = m.index();
            let numeric = -(plus[i].mtu_length_m - minus[i].mtu_length_m) / (2.0 * h);
            // Central difference of a C² cubic with h = 1e-6 rad: error ~1e-12 m; 1e-8 m
            // also absorbs the slope kinks at the range ends.
            assert!(
                (numeric - here[i].moment_arm_m).abs() < 1e-8,
                "{} at {:.3}°: r {} vs −dl/dθ {numeric}",
                m.name(),
                angle.to_degrees(),
                here[i].moment_arm_m
            );
        }
    }
}

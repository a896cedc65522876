//! Static geometry of the `paper` and `double` presets against
//! `shared/reference/paper_model/geometry_vs_angle.csv` (0–120° in 0.5° steps): l_mt, fibre
//! length on the rigid tendon, moment arm and pennation per muscle.

mod common;

use nms_core::{ElbowModel, ModelConfig, Muscle, Preset, Tendon, N_MUSCLES};

/// Same float64 formulas on both sides; the README promises about 1e-12 relative. 1e-10
/// relative plus 1e-13 absolute (moment arms that vanish at θ = 0) catches any wrong
/// constant while allowing a different operation order.
fn close(ours: f64, reference: f64) -> bool {
    (ours - reference).abs() <= 1e-10 * reference.abs() + 1e-13
}

#[test]
fn paper_and_double_geometry_match_the_reference() {
    let Some(path) = common::shared_file("reference/paper_model/geometry_vs_angle.csv") else {
        return;
    };
    let table = common::CsvTable::read(&path);
    let six = [
        (Muscle::BicLong, "biceps_long"),
        (Muscle::BicShort, "biceps_short"),
        (Muscle::Bra, "brachialis"),
        (Muscle::TriLong, "triceps_long"),
        (Muscle::TriLat, "triceps_lateral"),
        (Muscle::TriMed, "triceps_medial"),
    ];
    let two = [
        (Muscle::BicLong, "double_biceps"),
        (Muscle::TriLong, "double_triceps"),
    ];
    let mut paper = ElbowModel::new(&ModelConfig::preset(Preset::Paper, Tendon::Rigid)).unwrap();
    let mut double = ElbowModel::new(&ModelConfig::preset(Preset::Double, Tendon::Rigid)).unwrap();
    for row in 0..table.len() {
        let value = |name: &str| table.get(row, name);
        let angle_rad = value("theta_deg").to_radians();
        for (model, keys, with_pennation) in
            [(&mut paper, &six[..], true), (&mut double, &two[..], false)]
        {
            model.reset();
            let out = model.tick(angle_rad, &[0.1; N_MUSCLES]);
            for &(m, key) in keys {
                let o = out.muscles[m.index()];
                let sign = if m.is_flexor() { 1.0 } else { -1.0 };
                let checks = [
                    ("l_mt", o.mtu_length_m, value(&format!("{key}.l_mt"))),
                    ("l_m", o.fiber_length_m, value(&format!("{key}.l_m"))),
                    (
                        "moment_arm",
                        o.moment_arm_m,
                        sign * value(&format!("{key}.moment_arm")),
                    ),
                ];
                for (what, ours, reference) in checks {
                    assert!(
                        close(ours, reference),
                        "θ = {}°, {key}.{what}: ours {ours}, reference {reference}",
                        value("theta_deg")
                    );
                }
                if with_pennation {
                    let reference = value(&format!("{key}.phi_deg"));
                    let ours = o.pennation_rad.to_degrees();
                    assert!(
                        close(ours, reference),
                        "θ = {}°, {key}.phi_deg: ours {ours}, reference {reference}",
                        value("theta_deg")
                    );
                }
            }
        }
    }
    assert_eq!(table.len(), 241, "0–120° in 0.5° steps");
}

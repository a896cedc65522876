//! Regenerates `crates/nms-core/data/arm26_geometry.toml` from OpenSim's geometry sweep:
//!
//! ```text
//! cargo run -p nms-core --release --features fit-geometry --bin fit-arm26-geometry -- \
//!     <geometry_sweep.csv> crates/nms-core/data/arm26_geometry.toml [knot_step_deg]
//! ```
//!
//! Reads `elbow_angle_deg` and `<M>_mtu_length_m`, `<M>_moment_arm_elbow_m` for each muscle,
//! fits one uniform cubic B-spline of length per muscle to lengths and moment arms together
//! (residuals weighted by the acceptance bounds, 0.1 mm and 0.2 mm), refuses to write a fit
//! that misses either bound at any sample, and prints the largest errors.

use std::path::Path;

use anyhow::{bail, Context, Result};
use nms_core::geometry::Arm26Geometry;
use nms_core::spline::UniformKnots;
use nms_core::{Muscle, N_MUSCLES};

/// Acceptance bounds (`arm26-model.md`, Geometry).
const LENGTH_TOLERANCE_M: f64 = 1e-4;
const MOMENT_ARM_TOLERANCE_M: f64 = 2e-4;
/// Knot spacing: 2.5° keeps the largest errors at about a third of the bounds.
const DEFAULT_KNOT_STEP_DEG: f64 = 2.5;

struct Sweep {
    angles_deg: Vec<f64>,
    lengths_m: [Vec<f64>; N_MUSCLES],
    moment_arms_m: [Vec<f64>; N_MUSCLES],
}

fn read_sweep(path: &Path) -> Result<Sweep> {
    let mut reader =
        csv::Reader::from_path(path).with_context(|| format!("{}: cannot open", path.display()))?;
    let headers = reader
        .headers()
        .with_context(|| format!("{}: no header row", path.display()))?
        .clone();
    let column = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("{}: no column `{name}`", path.display()))
    };
    let angle_col = column("elbow_angle_deg")?;
    let mut length_cols = [0; N_MUSCLES];
    let mut arm_cols = [0; N_MUSCLES];
    for m in Muscle::ALL {
        length_cols[m.index()] = column(&format!("{}_mtu_length_m", m.name()))?;
        arm_cols[m.index()] = column(&format!("{}_moment_arm_elbow_m", m.name()))?;
    }
    let mut sweep = Sweep {
        angles_deg: Vec::new(),
        lengths_m: Default::default(),
        moment_arms_m: Default::default(),
    };
    for (row, record) in reader.records().enumerate() {
        let line = row + 2;
        let record = record.with_context(|| format!("{}: line {line}", path.display()))?;
        let field = |col: usize| -> Result<f64> {
            let text = record.get(col).unwrap_or("");
            let value: f64 = text.trim().parse().with_context(|| {
                format!(
                    "{}: line {line}, column `{}`: `{text}` is not a number",
                    path.display(),
                    &headers[col]
                )
            })?;
            if !value.is_finite() {
                bail!(
                    "{}: line {line}, column `{}`: not finite",
                    path.display(),
                    &headers[col]
                );
            }
            Ok(value)
        };
        sweep.angles_deg.push(field(angle_col)?);
        for i in 0..N_MUSCLES {
            sweep.lengths_m[i].push(field(length_cols[i])?);
            sweep.moment_arms_m[i].push(field(arm_cols[i])?);
        }
    }
    if sweep.angles_deg.len() < 4 {
        bail!(
            "{}: {} rows, a fit needs at least 4",
            path.display(),
            sweep.angles_deg.len()
        );
    }
    if sweep.angles_deg.windows(2).any(|w| w[1] <= w[0]) {
        bail!(
            "{}: elbow_angle_deg must increase from row to row",
            path.display()
        );
    }
    Ok(sweep)
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 || args.len() > 4 {
        bail!("usage: fit-arm26-geometry <geometry_sweep.csv> <output.toml> [knot_step_deg]");
    }
    let input = Path::new(&args[1]);
    let output = Path::new(&args[2]);
    let knot_step_deg: f64 = match args.get(3) {
        Some(s) => s
            .parse()
            .with_context(|| format!("knot_step_deg: `{s}` is not a number"))?,
        None => DEFAULT_KNOT_STEP_DEG,
    };
    if !knot_step_deg.is_finite() || knot_step_deg <= 0.0 {
        bail!("knot_step_deg {knot_step_deg} must be a positive number of degrees");
    }
    let sweep = read_sweep(input)?;
    let first = sweep.angles_deg[0];
    let last = *sweep.angles_deg.last().unwrap_or(&first);
    let intervals = ((last - first) / knot_step_deg).round() as usize;
    if intervals == 0 || ((last - first) / intervals as f64 - knot_step_deg).abs() > 1e-9 {
        bail!("knot_step_deg {knot_step_deg} must divide the sweep range {first}..{last} deg");
    }
    let knots = UniformKnots {
        start: first.to_radians(),
        step: knot_step_deg.to_radians(),
        intervals,
    };
    let angles_rad: Vec<f64> = sweep.angles_deg.iter().map(|d| d.to_radians()).collect();
    let geometry = Arm26Geometry::fit(
        knots,
        &angles_rad,
        &sweep.lengths_m,
        &sweep.moment_arms_m,
        LENGTH_TOLERANCE_M,
        MOMENT_ARM_TOLERANCE_M,
    )?;

    let mut report = String::new();
    let mut failed = false;
    for m in Muscle::ALL {
        let i = m.index();
        let (mut dl, mut dr) = (0.0f64, 0.0f64);
        for (k, &angle) in angles_rad.iter().enumerate() {
            let p = geometry.paths(angle).0[i];
            dl = dl.max((p.mtu_length_m - sweep.lengths_m[i][k]).abs());
            dr = dr.max((p.moment_arm_m - sweep.moment_arms_m[i][k]).abs());
        }
        failed |= dl > LENGTH_TOLERANCE_M || dr > MOMENT_ARM_TOLERANCE_M;
        report.push_str(&format!(
            "#   {:<8} length {:.3e} m, moment arm {:.3e} m\n",
            m.name(),
            dl,
            dr
        ));
    }
    print!(
        "largest errors at the {} sweep angles:\n{report}",
        angles_rad.len()
    );
    if failed {
        bail!("the fit misses the 0.1 mm / 0.2 mm bounds; try a smaller knot_step_deg");
    }
    let source = input.file_name().map_or_else(
        || input.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let header = format!(
        "# OpenSim Arm26 muscle–tendon lengths l_mt(θ) as uniform cubic B-splines (θ in rad,\n\
         # lengths in m; moment arm r = −dl_mt/dθ, extensors negative). Generated, do not edit:\n\
         #   cargo run -p nms-core --release --features fit-geometry --bin fit-arm26-geometry -- \\\n\
         #     ../shared/reference/opensim/{source} \\\n\
         #     crates/nms-core/data/arm26_geometry.toml {knot_step_deg}\n\
         # from shared/reference/opensim/{source} (OpenSim 4.6, arm26.osim, shoulder 0, elbow\n\
         # {first}..{last} deg every degree): least squares on lengths and moment arms together,\n\
         # each residual divided by its bound (0.1 mm, 0.2 mm). Largest errors at the samples:\n\
         {report}\n"
    );
    std::fs::write(output, geometry.to_toml_string(&header))
        .with_context(|| format!("{}: cannot write", output.display()))?;
    println!("wrote {}", output.display());
    Ok(())
}

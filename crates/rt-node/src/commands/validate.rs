//! `rt-node validate`: the seed paper's comparison (its Tables 4/6 and Figures 11/12) of a model
//! preset, and of the double-muscle baseline, against a reference CSV with OpenSim's columns.

use std::path::{Path, PathBuf};

use nms_core::{ModelOutput, Muscle, N_MUSCLES};

use crate::cli::ValidateArgs;
use crate::columns::Columns;
use crate::config::design::command_line_model;
use crate::config::PresetName;
use crate::report::{
    comparison_table, plot_muscle_torques, plot_net_moment, Panel, Series, TableRow,
};
use crate::simulation::{simulate, ModelInput};

/// Reference columns: OpenSim's `MuscleAnalysis` names (see `shared/reference/opensim/README.md`).
const NET_MOMENT: &str = "net_elbow_muscle_moment_Nm";

pub fn run(args: ValidateArgs) -> anyhow::Result<()> {
    let input = ModelInput::read_csv(&args.reference)?;
    let reference = Reference::read(&args.reference)?;
    let dt_s = input.step_s(&args.reference)?;

    let run = |mut config: nms_core::ModelConfig| -> anyhow::Result<Vec<ModelOutput>> {
        config.dt_s = dt_s;
        simulate(&config, &input)
    };
    let model = run(command_line_model(
        args.model,
        args.tendon,
        args.osim.as_deref(),
    )?)?;
    let double = run(command_line_model(PresetName::Double, None, None)?)?;
    let model_name = format!("{:?}", args.model).to_lowercase();
    let names = [model_name.as_str(), "double"];

    let net = |outs: &[ModelOutput]| outs.iter().map(|o| o.net_torque_nm).collect::<Vec<_>>();
    let force = |outs: &[ModelOutput], m: usize| {
        outs.iter()
            .map(|o| o.muscles[m].force_n)
            .collect::<Vec<_>>()
    };
    let model_net = net(&model);
    let double_net = net(&double);
    let model_forces: Vec<Vec<f64>> = (0..N_MUSCLES).map(|m| force(&model, m)).collect();
    let double_forces: Vec<Vec<f64>> = (0..N_MUSCLES).map(|m| force(&double, m)).collect();
    let force_labels: Vec<String> = Muscle::ALL
        .iter()
        .map(|m| format!("{} force (N)", m.name()))
        .collect();

    let mut rows: Vec<TableRow> = Muscle::ALL
        .iter()
        .map(|&m| {
            let i = m.index();
            let in_double = matches!(m, Muscle::BicLong | Muscle::TriLong);
            TableRow {
                quantity: &force_labels[i],
                reference: &reference.tendon_force_n[i],
                estimates: vec![
                    Some(model_forces[i].as_slice()),
                    in_double.then_some(double_forces[i].as_slice()),
                ],
            }
        })
        .collect();
    rows.push(TableRow {
        quantity: "net moment (N·m)",
        reference: &reference.net_moment_nm,
        estimates: vec![Some(model_net.as_slice()), Some(double_net.as_slice())],
    });
    println!("{} vs {}", names.join(" and "), args.reference.display());
    print!("{}", comparison_table(&names, &rows)?);

    if let Some(path) = &args.plot {
        plot_net_moment(
            path,
            "Net elbow muscle moment",
            &input.time_s,
            &[
                Series {
                    label: "OpenSim",
                    values: &reference.net_moment_nm,
                },
                Series {
                    label: names[0],
                    values: &model_net,
                },
                Series {
                    label: "double",
                    values: &double_net,
                },
            ],
        )?;
        let model_torque: Vec<Vec<f64>> = (0..N_MUSCLES)
            .map(|m| {
                model
                    .iter()
                    .map(|o| o.muscles[m].moment_arm_m * o.muscles[m].force_n)
                    .collect()
            })
            .collect();
        let series: Vec<[Series; 2]> = (0..N_MUSCLES)
            .map(|m| {
                [
                    Series {
                        label: "OpenSim",
                        values: &reference.muscle_moment_nm[m],
                    },
                    Series {
                        label: names[0],
                        values: &model_torque[m],
                    },
                ]
            })
            .collect();
        let panels: Vec<Panel> = Muscle::ALL
            .iter()
            .map(|m| Panel {
                title: m.name(),
                series: &series[m.index()],
            })
            .collect();
        let muscles_path = muscles_plot_path(path);
        plot_muscle_torques(&muscles_path, &input.time_s, &panels)?;
        println!("plots: {} and {}", path.display(), muscles_path.display());
    }
    Ok(())
}

/// Figure 12 goes beside Figure 11: `fig.svg` → `fig_muscles.svg`.
fn muscles_plot_path(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!("{stem}_muscles.svg"))
}

/// OpenSim's per-muscle tendon forces and moments and the net moment.
struct Reference {
    tendon_force_n: Vec<Vec<f64>>,
    muscle_moment_nm: Vec<Vec<f64>>,
    net_moment_nm: Vec<f64>,
}

impl Reference {
    fn read(path: &Path) -> anyhow::Result<Self> {
        let force_names: Vec<String> = Muscle::ALL
            .iter()
            .map(|m| format!("{}_tendon_force_N", m.name()))
            .collect();
        let moment_names: Vec<String> = Muscle::ALL
            .iter()
            .map(|m| format!("{}_elbow_moment_Nm", m.name()))
            .collect();
        let mut wanted: Vec<&str> = force_names
            .iter()
            .chain(&moment_names)
            .map(String::as_str)
            .collect();
        wanted.push(NET_MOMENT);
        let table = Columns::read(path, &wanted)?;
        for k in 0..wanted.len() {
            table.require_finite(k)?;
        }
        Ok(Self {
            tendon_force_n: (0..N_MUSCLES).map(|m| table.column(m).to_vec()).collect(),
            muscle_moment_nm: (0..N_MUSCLES)
                .map(|m| table.column(N_MUSCLES + m).to_vec())
                .collect(),
            net_moment_nm: table.column(2 * N_MUSCLES).to_vec(),
        })
    }
}

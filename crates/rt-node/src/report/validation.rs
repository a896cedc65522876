//! The seed paper's validation of a model preset, with the double-muscle baseline beside it,
//! against OpenSim: the rows of its Tables 4/6 and the curves of its Figures 11/12, assembled
//! from the two models' outputs and the [`OpenSimReference`].

use std::path::{Path, PathBuf};

use nms_core::{ModelOutput, Muscle, N_MUSCLES};

use super::comparison_table::{comparison_table, ComparisonError, TableRow};
use super::plot::{plot_muscle_torques, plot_net_moment, Panel, PlotError, Series};
use super::reference::OpenSimReference;

/// Legend and column name of the double-muscle baseline.
const DOUBLE: &str = "double";

/// Both models' outputs, one per reference row, at the reference's times.
#[derive(Debug, Clone, Copy)]
pub struct PaperValidation<'a> {
    pub reference: &'a OpenSimReference,
    pub time_s: &'a [f64],
    /// The preset's name in legends and column names, e.g. `"arm26"`.
    pub model_name: &'a str,
    pub model: &'a [ModelOutput],
    pub double: &'a [ModelOutput],
}

impl PaperValidation<'_> {
    /// The model names in table order: the preset, then the baseline.
    pub fn model_names(&self) -> [&str; 2] {
        [self.model_name, DOUBLE]
    }

    /// Tables 4/6: one row per muscle force (the double-muscle model has only BIClong and
    /// TRIlong) and one for the net moment.
    pub fn table(&self) -> Result<String, ComparisonError> {
        let model_forces: Vec<Vec<f64>> = (0..N_MUSCLES).map(|m| force(self.model, m)).collect();
        let double_forces: Vec<Vec<f64>> = (0..N_MUSCLES).map(|m| force(self.double, m)).collect();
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
                    reference: &self.reference.tendon_force_n[i],
                    estimates: vec![
                        Some(model_forces[i].as_slice()),
                        in_double.then_some(double_forces[i].as_slice()),
                    ],
                }
            })
            .collect();
        let (model_net, double_net) = (net(self.model), net(self.double));
        rows.push(TableRow {
            quantity: "net moment (N·m)",
            reference: &self.reference.net_moment_nm,
            estimates: vec![Some(model_net.as_slice()), Some(double_net.as_slice())],
        });
        comparison_table(&self.model_names(), &rows)
    }

    /// Figure 11 (net moment: OpenSim and both models) at `path`, and Figure 12 (each muscle's
    /// torque: OpenSim and the preset) beside it, whose path is returned.
    pub fn plot(&self, path: &Path) -> Result<PathBuf, PlotError> {
        let (model_net, double_net) = (net(self.model), net(self.double));
        plot_net_moment(
            path,
            "Net elbow muscle moment",
            self.time_s,
            &[
                Series {
                    label: "OpenSim",
                    values: &self.reference.net_moment_nm,
                },
                Series {
                    label: self.model_name,
                    values: &model_net,
                },
                Series {
                    label: DOUBLE,
                    values: &double_net,
                },
            ],
        )?;
        let model_torque: Vec<Vec<f64>> = (0..N_MUSCLES)
            .map(|m| {
                self.model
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
                        values: &self.reference.muscle_moment_nm[m],
                    },
                    Series {
                        label: self.model_name,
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
        plot_muscle_torques(&muscles_path, self.time_s, &panels)?;
        Ok(muscles_path)
    }
}

fn net(outputs: &[ModelOutput]) -> Vec<f64> {
    outputs.iter().map(|o| o.net_torque_nm).collect()
}

fn force(outputs: &[ModelOutput], muscle: usize) -> Vec<f64> {
    outputs.iter().map(|o| o.muscles[muscle].force_n).collect()
}

/// Figure 12 goes beside Figure 11: `fig.svg` → `fig_muscles.svg`.
pub fn muscles_plot_path(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!("{stem}_muscles.svg"))
}

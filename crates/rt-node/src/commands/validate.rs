//! `rt-node validate`: the seed paper's comparison (its Tables 4/6 and Figures 11/12) of a model
//! preset, and of the double-muscle baseline, against a reference CSV with OpenSim's columns.

use std::path::PathBuf;

use nms_core::ModelOutput;

use crate::cli::ValidateArgs;
use crate::config::design::command_line_model;
use crate::config::PresetName;
use crate::input_file::refuse_overwrite;
use crate::report::{muscles_plot_path, OpenSimReference, PaperValidation};
use crate::simulation::{simulate, ModelInput};

pub fn run(args: ValidateArgs) -> anyhow::Result<()> {
    if let Some(plot) = &args.plot {
        for output in [plot.clone(), muscles_plot_path(plot)] {
            let inputs = [&args.reference].into_iter().chain(&args.osim);
            refuse_overwrite(&output, inputs.map(PathBuf::as_path))?;
        }
    }
    let input = ModelInput::read_csv(&args.reference)?;
    let reference = OpenSimReference::read(&args.reference)?;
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
    let model_name = args.model.name();
    let validation = PaperValidation {
        reference: &reference,
        time_s: &input.time_s,
        model_name,
        model: &model,
        double: &double,
    };

    let names = validation.model_names();
    println!("{} vs {}", names.join(" and "), args.reference.display());
    print!("{}", validation.table()?);
    if let Some(path) = &args.plot {
        let muscles_path = validation.plot(path)?;
        println!("plots: {} and {}", path.display(), muscles_path.display());
    }
    Ok(())
}

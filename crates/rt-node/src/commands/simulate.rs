//! `rt-node simulate`: the model alone, from a CSV of angles and activations.

use std::path::PathBuf;

use crate::cli::SimulateArgs;
use crate::config::design::command_line_model;
use crate::input_file::refuse_overwrite;
use crate::simulation::{simulate, write_csv, ModelInput};

pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    refuse_overwrite(
        &args.output,
        [&args.input]
            .into_iter()
            .chain(&args.osim)
            .map(PathBuf::as_path),
    )?;
    let input = ModelInput::read_csv(&args.input)?;
    let mut config = command_line_model(args.model, args.tendon, args.osim.as_deref())?;
    config.dt_s = input.step_s(&args.input)?;
    let outputs = simulate(&config, &input)?;
    write_csv(&args.output, &input, &outputs)
}

//! `rt-node calibrate`: load the configuration and trials, fit with a progress bar, print the
//! before/after table and write the config layer.

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::Context as _;
use indicatif::{ProgressBar, ProgressStyle};

use crate::calibrate::{self, elbow::ElbowTorqueModel, evaluate::TorqueModel as _, report};
use crate::cli::CalibrateArgs;
use crate::config::Config;
use crate::input_file::refuse_overwrite;

pub fn run(args: CalibrateArgs) -> anyhow::Result<()> {
    let inputs = args.config.config.iter().chain(&args.input);
    refuse_overwrite(&args.output, inputs.map(PathBuf::as_path))?;
    let config = Config::load(&args.config.config)?;
    let mut model = ElbowTorqueModel::new(&config)?;
    let trials = calibrate::load_trials(&args.input, &config, model.dt_s())?;
    let progress = ProgressBar::new(0).with_style(
        ProgressStyle::with_template(
            "calibrating {bar:30} {pos}/{len} iterations {msg} [{elapsed}]",
        )
        .expect("the template is valid"),
    );
    let result = calibrate::calibrate(&config, &trials, &mut model, &progress)?;
    progress.finish_and_clear();
    std::fs::write(&args.output, report::config_layer(&result))
        .with_context(|| format!("{}: cannot write", args.output.display()))?;
    let mut out = std::io::stdout().lock();
    write!(out, "{}", report::table(&result))
        .and_then(|()| writeln!(out, "wrote {}", args.output.display()))
        .context("cannot write to standard output")?;
    Ok(())
}

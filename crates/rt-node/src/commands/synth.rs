//! `rt-node synth`: writes the seeded synthetic recording (see `crate::synth`).

use anyhow::Context;

use crate::cli::SynthArgs;
use crate::synth::{generate, write_csv, SynthSpec};

pub fn run(args: SynthArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.rate_hz >= 1000.0 && args.rate_hz <= 10_000.0,
        "--rate-hz {}: must be within 1000..=10000 Hz (the band-pass reaches 450 Hz)",
        args.rate_hz
    );
    let spec = SynthSpec {
        sample_rate_hz: args.rate_hz,
        seconds: args.seconds,
        seed: args.seed,
        ..SynthSpec::default()
    };
    let file = std::fs::File::create(&args.output)
        .with_context(|| format!("{}: cannot create", args.output.display()))?;
    write_csv(&generate(&spec), file)
        .with_context(|| format!("{}: cannot write", args.output.display()))
}

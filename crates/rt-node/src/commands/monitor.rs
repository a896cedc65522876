//! `rt-node monitor`: the live view of `crate::monitor`, with the services of `--config`.

use crate::cli::MonitorArgs;
use crate::config::Config;
use crate::monitor::{self, MonitorOptions};

pub fn run(args: MonitorArgs) -> anyhow::Result<()> {
    let config = Config::load(&args.config.config)?;
    monitor::run(&MonitorOptions {
        http: args.http,
        foxglove: args.foxglove,
        udp: args.udp,
        input: args.input.map(|path| (path, args.speed)),
        config,
    })
}

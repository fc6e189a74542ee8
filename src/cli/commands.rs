//! The subcommand dispatch: each command's arguments to its file under [`super::cmd`].

use anyhow::Result;

use super::args::{Cli, Command};
use super::cmd;

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Modes(a) => cmd::modes::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        Command::Sweep(a) => cmd::sweep::run(a),
        Command::Merge(a) => cmd::merge::run(a),
        Command::Bench(a) => cmd::bench::run(a),
        Command::Reproduce(a) => cmd::reproduce::run(a),
        Command::Calibrate(a) => cmd::calibrate::run(a),
        Command::Plot(a) => cmd::plot::run(a),
        Command::Sensitivity(a) => cmd::sensitivity::run(a),
        Command::Params(a) => cmd::params::run(a),
        Command::Query(a) => cmd::query::run(a),
    }
}

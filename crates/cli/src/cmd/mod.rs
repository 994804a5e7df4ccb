//! One module per command family.

mod analysis;
mod device;
pub mod gripper;
mod identify;
mod pil;
mod reproduce;
mod show;
pub mod simulate;
mod tune;
mod r#virtual;

use crate::args::{Cli, Command};
use crate::error::Result;

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    crate::args::preflight(&cli.command)?;
    let loaded = gripper::load(cli.gripper.as_deref())?;
    let mut command = cli.command;
    gripper::apply(&mut command, &loaded)?;
    match command {
        Command::Reproduce(a) => reproduce::run(a),
        Command::Step(a) => analysis::step(a),
        Command::Margins(a) => analysis::margins(a),
        Command::Rlocus(a) => analysis::rlocus(a),
        Command::Tune(a) => tune::tune(a),
        Command::Sweep(a) => tune::sweep(a),
        Command::Simulate(a) => simulate::simulate(a),
        Command::Experiments(a) => simulate::experiments(a),
        Command::Digital(a) => simulate::digital(a),
        Command::Apparatus(a) => simulate::apparatus(a),
        Command::Init(a) => gripper::init(a, &loaded),
        Command::Linearize(a) => gripper::linearize(a),
        Command::FirmwareConfig(a) => gripper::firmware_config(a, &loaded),
        Command::Identify(c) => identify::run(c),
        Command::Pil(a) => pil::run(a),
        Command::Virtual(a) => r#virtual::run(a),
        Command::Device(a) => device::run(a),
        Command::Figures(a) => show::figures_cmd(a),
        Command::Report(a) => show::report_cmd(a),
        Command::Dashboard(a) => {
            let rt = tokio::runtime::Runtime::new()
                .map_err(crate::error::failure("cannot start the runtime"))?;
            let served = a
                .gripper
                .map_or_else(piezogrip_dashboard::Served::rhino_xr1, |g| *g);
            rt.block_on(piezogrip_dashboard::serve_gripper(a.port, served))
                .map_err(crate::error::failure("dashboard"))
        }
    }
}

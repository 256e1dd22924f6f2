//! `compound-sitl`: the command line of the compound-helicopter simulator.
//!
//! Raw arguments are parsed by clap into [`cli::Cli`], validated into the library's types, and
//! handed to one module per subcommand. `main` returns an exit code: 0 when the job did what
//! it says, 1 on any error (printed with its cause chain), 2 on bad usage (clap's own).

mod aircraft_arg;
mod batch;
mod bench;
mod cli;
mod design_gains;
mod linearize;
mod loads;
mod lpv;
mod lpv_cache;
mod lpv_check;
mod lpv_check_output;
mod lpv_doublets;
mod modes;
mod plant_arg;
mod plot;
mod progress;
mod rotor_speed_arg;
mod scas_check;
mod scenario_command;
mod scenario_output;
mod sitl;
mod step_accuracy;
mod sweep_arg;
mod trim;
mod validate;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    let Some(command) = cli.command else {
        return exit_code(sitl::run(&cli.sitl));
    };
    let result = match command {
        cli::Command::Loads(args) => loads::run(&args),
        cli::Command::Trim(args) => trim::run(&args),
        cli::Command::Linearize(args) => linearize::run(&args),
        cli::Command::Modes(args) => modes::run(&args),
        cli::Command::Lpv(cli::LpvCommand::Build(args)) => lpv::build(&args),
        cli::Command::Lpv(cli::LpvCommand::Check(args)) => lpv::check(&args),
        cli::Command::Bench(args) => bench::run(&args),
        cli::Command::DesignGains(args) => design_gains::run(&args),
        cli::Command::Scas(cli::ScasCommand::Check(args)) => scas_check::run(&args),
        cli::Command::Scenario(args) => scenario_command::run(&args),
        cli::Command::Batch(args) => match &args.command {
            Some(cli::BatchCommand::Merge(m)) => batch::merge(m),
            None => batch::run(&args),
        },
        cli::Command::Validate(args) => validate::run(&args),
        cli::Command::Sitl(args) => sitl::run(&args),
    };
    exit_code(result)
}

fn exit_code(result: anyhow::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

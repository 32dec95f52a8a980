//! `gairl`: train, evaluate and export policies and learned rewards. `gairl --help` lists
//! the commands; each has its own `--help`.

use anyhow::{Context, Result};
use clap::{Args, CommandFactory, FromArgMatches, Parser, Subcommand};
use gairl_trainer::grad::cpu;
use gairl_trainer::{cli, limits, par};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "gairl", version, about = "Adversarial inverse RL from expert states: GAIRL, MixGan, OptionGan, TRPO experts and behavioural cloning", long_about = None)]
struct Cli {
    /// Worker threads (0 = one per core; at most 256). Results do not depend on it.
    #[arg(long, global = true, default_value_t = 0)]
    threads: usize,
    /// Instruction set of the batched kernels: auto (the widest this CPU runs), portable
    /// or avx2; overrides the GAIRL_CPU environment variable. Results do not depend on it.
    /// [default: auto]
    #[arg(long, global = true, value_name = "PATH", value_parser = ["auto", "portable", "avx2"])]
    cpu: Option<String>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The whole path on defaults: expert, demonstrations, learned reward and policy, evaluation.
    Quickstart(cli::QuickstartArgs),
    /// Train an expert policy with TRPO on the true reward.
    Expert(cli::ExpertArgs),
    /// Record demonstrations from a policy, or convert them to and from NumPy .npz.
    Demos(cli::DemosArgs),
    /// Behavioural cloning from demonstrations (uses their actions).
    Bc(cli::BcArgs),
    /// Evaluate a policy on the true reward.
    Eval(cli::EvalArgs),
    /// Learn a reward and a policy from expert states: GAIRL, MixGan or OptionGan.
    Train(cli::TrainArgs),
    /// Train a fresh TRPO policy on a frozen learned reward, in its task or a variant.
    TrainOnReward(cli::TrainOnRewardArgs),
    /// Write a model file as a C header or a Rust source file for firmware.
    Export(cli::ExportArgs),
    /// Print what a model file holds and check it.
    Inspect(InspectArgs),
    /// Run one of the paper's experiments (or all): many runs, resumable, with tables and plots.
    Experiment(gairl_trainer::experiment::ExperimentArgs),
    /// An int8 model from a float one, calibrated on demonstrations, and what it costs.
    Quantize(cli::QuantizeArgs),
    /// Regenerate the golden fixtures (models and expected outputs) deterministically.
    Fixtures(FixturesArgs),
}

#[derive(Args)]
struct FixturesArgs {
    /// Output folder (the repository's is `fixtures/`).
    #[arg(long)]
    out: PathBuf,
}

#[derive(Args)]
struct InspectArgs {
    /// The model file.
    file: PathBuf,
}

/// `gairl ... | head` closes our stdout early, and `println!` then panics. Exit quietly
/// with the status a shell expects of a process killed by SIGPIPE (128 + 13) instead of
/// printing a panic; any other panic keeps the default report.
fn exit_quietly_on_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe") {
            std::process::exit(141);
        }
        default(info);
    }));
}

/// A value our own parser refused (an unknown environment, say) already carries its whole
/// explanation: one line, as every other bad input gets. clap's other errors (and --help)
/// keep clap's rendering, with usage and suggestions.
fn exit_on_parse_error(e: clap::Error) -> ! {
    if e.kind() == clap::error::ErrorKind::ValueValidation {
        let rendered = e.to_string();
        eprintln!("{}", rendered.lines().next().unwrap_or_default());
        std::process::exit(2);
    }
    e.exit()
}

fn main() -> ExitCode {
    exit_quietly_on_broken_pipe();
    let matches = cli::with_defaults(Cli::command())
        .try_get_matches()
        .unwrap_or_else(|e| exit_on_parse_error(e));
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    let threads = limits::check_count("--threads", cli.threads, limits::MAX_THREADS);
    let cpu = cpu::choose(cli.cpu.as_deref())
        .map(drop)
        .map_err(anyhow::Error::msg);
    let result: Result<()> = threads.and(cpu).and_then(|()| {
        par::with_threads(cli.threads, || match cli.command {
            Command::Quickstart(a) => cli::quickstart(a),
            Command::Expert(a) => cli::expert(a),
            Command::Demos(a) => cli::demos(a),
            Command::Bc(a) => cli::bc(a),
            Command::Eval(a) => cli::eval(a),
            Command::Train(a) => cli::train(a),
            Command::TrainOnReward(a) => cli::train_on_reward(a),
            Command::Export(a) => cli::export(a),
            Command::Quantize(a) => cli::quantize(a),
            Command::Experiment(a) => gairl_trainer::experiment::run_cli(a),
            Command::Inspect(a) => cli::inspect(&a.file).context("inspect"),
            Command::Fixtures(a) => gairl_trainer::fixtures::generate(&a.out).map(|files| {
                println!(
                    "wrote {} files to {}: {}",
                    files.len(),
                    a.out.display(),
                    files.join(", ")
                );
            }),
        })
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", cli::one_line(&e));
            ExitCode::FAILURE
        }
    }
}

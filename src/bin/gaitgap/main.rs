//! The `gaitgap` command line.
#![deny(unsafe_code)]

mod act;
mod bench;
mod bench_camera;
mod bench_episode_start;
mod bench_log;
mod dataset;
mod demo;
mod eval;
mod generate;
mod layout;
mod log_args;
mod log_tools;
#[allow(unsafe_code)]
mod malloc_policy;
mod merge;
mod policy_args;
mod progress;
mod run_args;
mod serve_policy;
mod soak;
mod stand;
mod sweep;
mod train;
mod view;
mod walk;

use clap::{Parser, Subcommand, ValueEnum};
use gaitgap::bridge::WaitStrategy;
use std::time::Duration;

/// Physics-embodiment evaluation for vision-and-language navigation on MuJoCo.
#[derive(Parser)]
#[command(name = "gaitgap", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Hold the home pose with joint PD through the bridge; report base-height drift and speed.
    Stand(stand::StandArgs),
    /// Walk with a velocity command: distance, yaw, tracking error, fall/stuck outcome, real-time factor.
    Walk(walk::WalkArgs),
    /// Execute discrete VLN actions (F, L, R, S) closed-loop, VLN-PE-style or by teleport.
    Act(act::ActArgs),
    /// Evaluate a policy on an episode file with one embodiment (resumable).
    Eval(eval::EvalArgs),
    /// Scene tools.
    Scenes {
        #[command(subcommand)]
        which: generate::ScenesCommand,
    },
    /// Episode tools.
    Episodes {
        #[command(subcommand)]
        which: generate::EpisodesCommand,
    },
    /// The main job: the built-in episodes with the oracle in three embodiments (flash, Go2, H1), one table.
    Demo(demo::DemoArgs),
    /// Noise sweep: a parameter grid × robots × episodes × seeds on parallel pairs (resumable), with plots.
    Sweep(sweep::SweepArgs),
    /// Training data for learned policies (frames, expert actions, poses).
    Dataset {
        #[command(subcommand)]
        which: dataset::DatasetCommand,
    },
    /// Train LatentPilot: imitation of the oracle with future privilege, then `--pilotloop` rounds.
    Train(train::TrainArgs),
    /// Put the run directories of `eval|sweep … --shard K/N` runs together into the one a single run writes.
    Merge(merge::MergeArgs),
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        which: bench::BenchCommand,
    },
    /// Episode-log tools: validate, recover a killed run's file.
    Log {
        #[command(subcommand)]
        which: log_tools::LogCommand,
    },
    /// Open episode logs (MCAP) in Rerun with a ready layout, or save them as .rrd.
    View(view::ViewArgs),
    /// Serve a Python policy (`module:Class`) as a VLN model server (streamvln or internvla protocol).
    ServePolicy(serve_policy::ServePolicyArgs),
    /// Print the shared-memory layout this build uses.
    Layout(layout::LayoutArgs),
    /// A long evaluation sampled every few episodes: memory, file descriptors, sims, shared-memory segments.
    Soak(soak::SoakArgs),
}

/// How the two processes wait for each other.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum WaitArg {
    /// Busy-wait (two cores).
    Spin,
    /// Block in the kernel (one shared core).
    Futex,
    /// Spin for --spin-budget-us, then block.
    Hybrid,
}

impl WaitArg {
    /// The strategy, with the hybrid spin budget.
    pub fn strategy(self, spin_budget_us: f64) -> WaitStrategy {
        match self {
            WaitArg::Spin => WaitStrategy::Spin,
            WaitArg::Futex => WaitStrategy::Futex,
            WaitArg::Hybrid => WaitStrategy::Hybrid {
                spin_budget: Duration::from_secs_f64(spin_budget_us.max(0.0) * 1e-6),
            },
        }
    }
}

fn main() {
    let cli = Cli::parse();
    malloc_policy::apply(match cli.command {
        Command::Train(_) => malloc_policy::MallocPolicy::Tensors,
        _ => malloc_policy::MallocPolicy::Streams,
    });
    if let Err(err) = gaitgap::bridge::interrupt::install() {
        eprintln!("gaitgap: warning: cannot install the Ctrl-C handler: {err}");
    }
    let result = match cli.command {
        Command::Stand(args) => stand::run(&args),
        Command::Demo(args) => demo::run(&args),
        Command::Walk(args) => walk::walk(&args),
        Command::Eval(args) => eval::run(&args),
        Command::Dataset { which } => dataset::run(&which),
        Command::Train(args) => train::run_train(&args),
        Command::ServePolicy(args) => serve_policy::run(&args),
        Command::Scenes { which } => generate::scenes(&which),
        Command::Episodes { which } => generate::episodes(&which),
        Command::Act(args) => act::run(&args),
        Command::Sweep(args) => sweep::run(&args),
        Command::Merge(args) => merge::run(&args),
        Command::Bench { which } => bench::run(&which),
        Command::Layout(args) => layout::run(&args),
        Command::View(args) => view::run(&args),
        Command::Log { which } => log_tools::run(&which),
        Command::Soak(args) => soak::run(&args),
    };
    // A run stopped by a signal exits with the shell's code for it (130 SIGINT, 143 SIGTERM), even where the command
    // itself returned normally: a scheduler must not record a stopped run as a success.
    let interrupted = gaitgap::bridge::interrupt::signal();
    match (result, interrupted) {
        (Err(err), _) => eprintln!("gaitgap: error: {err:#}"),
        (Ok(()), Some(signal)) => eprintln!(
            "gaitgap: stopped by {}",
            gaitgap::bridge::interrupt::describe(signal)
        ),
        (Ok(()), None) => return,
    }
    std::process::exit(gaitgap::bridge::interrupt::exit_code().unwrap_or(1));
}

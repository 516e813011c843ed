//! `selfother`: robot self/other distinction (Lanillos, Pagès & Cheng, ECAI 2020).

mod cli;
mod launch;
mod monitor;
mod report;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "selfother", version, about, long_about = None)]
struct Cli {
    /// Log filter, as RUST_LOG (e.g. `info`, `bus=debug`, `info,zenoh=info`).
    #[arg(
        long,
        global = true,
        default_value = "info,zenoh=warn",
        env = "SELFOTHER_LOG"
    )]
    log: String,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// One trial with every actor in this process: the verdict, figures and summary.json.
    Demo(cli::demo::Args),
    /// The paper's experiments: many trials per condition, a table of verdicts and times.
    Experiment(cli::experiment::Args),
    /// Record a bus to an LCM event log (the format lcm-logger writes).
    Record(cli::record::Args),
    /// Replay an LCM event log onto a bus.
    Replay(cli::replay::Args),
    /// Summarise an LCM event log: channels, counts, rates, duration, types.
    LogInfo(cli::log_info::Args),
    /// The simulated TIAGo without a bus: the arm waves; writes frames, a contact sheet, truth.
    Sim(cli::sim::Args),
    /// Regenerate the contingency classifier's data and weights from a seed (actors/data/contingency.json).
    TrainContingency(cli::train_contingency::Args),
    /// Print the algorithms' parameters (defaults), or check a TOML configuration file.
    Config(cli::config::Args),
    /// Start a launch file's nodes as supervised processes.
    Launch(cli::launch::Args),
    /// The actors and the channels between them (text or Graphviz); checks every input has a writer.
    Graph(cli::graph::Args),
    /// A Zenoh router in this process, for actors on several machines (feature `zenoh`).
    Router(cli::router::Args),
    /// Bridge two buses both ways (LCM <-> Zenoh), without echo loops.
    Bridge(cli::bridge::Args),
    /// A live view of a running system: actors, channels, evidence and verdict.
    Monitor(cli::monitor::Args),
    /// Run one actor as this process, on a bus.
    #[command(subcommand)]
    Actor(cli::actor::Actor),
    /// Benchmarks that print a table.
    #[command(subcommand)]
    Bench(cli::bench::Bench),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::new(&cli.log))
        .with_writer(std::io::stderr)
        .init();
    let result = match cli.command {
        Command::Demo(a) => cli::demo::run(a),
        Command::Experiment(a) => cli::experiment::run(a),
        Command::Record(a) => cli::record::run(a),
        Command::Replay(a) => cli::replay::run(a),
        Command::LogInfo(a) => cli::log_info::run(a),
        Command::Config(a) => cli::config::run(a),
        Command::TrainContingency(a) => cli::train_contingency::run(a),
        Command::Launch(a) => cli::launch::run(a),
        Command::Graph(a) => cli::graph::run(a),
        Command::Router(a) => cli::router::run(a),
        Command::Bridge(a) => cli::bridge::run(a),
        Command::Monitor(a) => cli::monitor::run(a),
        Command::Actor(a) => cli::actor::run(a),
        Command::Bench(b) => cli::bench::run(b),
        Command::Sim(a) => cli::sim::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

//! The `sonnplan` command: a thin layer over the library. Each subcommand
//! lives in `src/cli/<name>.rs`; errors become `anyhow` only here.

mod cli;

use clap::{Parser, Subcommand};

/// sonnplan: motion planning for robot arms on a configuration space reduced
/// by self-organizing neural networks (SOM, NG, MNG, MSOM, γ-SOM, GNG, MGNG,
/// γ-GNG, SGNG), served in real time over iceoryx2 shared memory.
#[derive(Parser)]
#[command(name = "sonnplan", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the whole pipeline on embedded defaults and say what it did.
    Demo(cli::demo::Args),
    /// Forward kinematics of a frame at a joint configuration.
    Fk(cli::fk::Args),
    /// Generate training trajectories like the paper's (table, barrier, 5 cm grids).
    Generate(cli::generate::Args),
    /// Validate a trajectory CSV and report collisions per trajectory.
    Check(cli::check::Args),
    /// Draw data, networks or planned paths as PNG pictures.
    #[command(subcommand)]
    Plot(cli::plot::Command),
    /// Train a network on trajectories.
    Train(cli::train::Args),
    /// Evaluate a trained network: QE, C-measure, TE, edges, path metrics (JSON).
    Eval(cli::eval::Args),
    /// Reproduce the paper's GNG parameter study and SONN comparison: train, evaluate, tabulate vs the paper.
    Study(cli::study::Args),
    /// Export a trained network as a memory-mappable `.sonn` graph file.
    Export(cli::export::Args),
    /// Print the header and statistics of a `.sonn` file.
    Inspect(cli::inspect::Args),
    /// Validate a `.sonn` file; exits non-zero with the reason on any defect.
    Verify(cli::verify::Args),
    /// Plan one query: in process on a `.sonn` file, or with `--service` against the running service.
    Plan(cli::plan::Args),
    /// Serve plan requests over iceoryx2 from a `.sonn` graph.
    Serve(cli::serve::Args),
    /// Latency test client against a running service.
    Bench(cli::bench::Args),
    /// Print the running service's state.
    Status(cli::status::Args),
    /// Announce an existing `.sonn` file to the running service.
    Publish(cli::publish::Args),
    /// Retrain on new trajectories, publish, and wait for the service to take the graph.
    #[command(mut_arg("graph_dir", |a| a.help(cli::retrain::RETRAIN_GRAPH_DIR_HELP)))]
    Retrain(cli::retrain::Args),
}

fn main() -> std::process::ExitCode {
    // Rust ignores SIGPIPE, so a closed stdout (`sonnplan inspect | head`)
    // makes `println!` panic. The default action ends the process quietly, like
    // any Unix filter, for every command and every write (catching
    // `BrokenPipe` in the error handler below would miss `println!`).
    // iceoryx2 sends on its sockets with MSG_NOSIGNAL, so only a closed
    // stdout or stderr can raise it.
    // SAFETY: called before any thread starts; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Demo(a) => cli::demo::run(a),
        Command::Fk(a) => cli::fk::run(a),
        Command::Generate(a) => cli::generate::run(a),
        Command::Check(a) => cli::check::run(a),
        Command::Plot(c) => cli::plot::run(c),
        Command::Train(a) => cli::train::run(a),
        Command::Eval(a) => cli::eval::run(a),
        Command::Study(a) => cli::study::run(a),
        Command::Export(a) => cli::export::run(a),
        Command::Inspect(a) => cli::inspect::run(a),
        Command::Verify(a) => cli::verify::run(a),
        Command::Plan(a) => cli::plan::run(a),
        Command::Serve(a) => cli::serve::run(a),
        Command::Bench(a) => {
            cli::status::init_tracing();
            cli::bench::run(a)
        }
        Command::Status(a) => cli::status::run(a),
        Command::Publish(a) => cli::publish::run(a),
        Command::Retrain(a) => {
            cli::status::init_tracing();
            cli::retrain::run(a)
        }
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", chain(&e));
            std::process::ExitCode::FAILURE
        }
    }
}

/// `e` and its sources joined by `: ` (like `{:#}`), leaving out a source
/// whose text the message before it already says: the library's messages
/// name their source ("cannot read graph g.json: No such file ...") and
/// keep it as `source()` too, which `{:#}` would print twice.
fn chain(e: &anyhow::Error) -> String {
    let mut out = e.to_string();
    let mut prev = out.clone();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !prev.contains(&c) {
            out.push_str(": ");
            out.push_str(&c);
        }
        prev = c;
    }
    out
}

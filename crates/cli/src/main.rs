//! `inkine`: the command line over the whole pipeline.
//!
//! Every subcommand takes `--db PATH` (default `inkine.db`); those whose
//! output is data take `--json`. Errors are one line on stderr with a
//! non-zero exit code, and never leave a half-written database: every
//! write the store makes is a transaction.

mod args;
mod calibrate;
mod demo;
mod eval;
mod export;
mod fuse;
mod import;
mod inspect;
mod orient;
mod output;
mod people;
mod plot;
mod simulate;
mod stats;

use args::{Cli, Command};
use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            // clap's usage errors are several lines; keep the first one
            let text = e.to_string();
            let first = text.lines().next().unwrap_or("invalid arguments");
            let first = first.strip_prefix("error: ").unwrap_or(first);
            eprintln!("inkine: error: {first} (see --help)");
            return ExitCode::from(2);
        }
        Err(e) => {
            // --help and --version
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // one line: the error chain joined by ": "
            let msg = format!("{e:#}").replace('\n', " ");
            eprintln!("inkine: error: {msg}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let db = cli.db;
    match cli.command {
        Command::Init => people::init(&db),
        Command::Player(c) => people::player(&db, c),
        Command::Session(c) => people::session(&db, c),
        Command::Node(c) => people::node(&db, c),
        Command::Log(args::LogCommand::Inspect(a)) => inspect::run(&a),
        Command::Import(a) => import::run(&db, &a),
        Command::Sim(a) => simulate::run(&a),
        Command::Calibrate(a) => calibrate::run(&db, &a),
        Command::Orient(a) => orient::run(&a),
        Command::Export(a) => export::run(&db, &a),
        Command::Fuse(a) => fuse::run(&db, &a),
        Command::Stats(a) => stats::run(&db, &a),
        Command::Demo(a) => demo::run(&a),
        Command::Plot(a) => plot::run(&db, &a),
        Command::Eval(a) => eval::run(&db, &a),
    }
}

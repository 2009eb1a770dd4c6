//! The `pvi` command line. Exit codes: 0 success, 1 the job ran and
//! failed, 2 a usage error (one line on standard error); a closed standard
//! output ends the program quietly.

// the same terminal conventions as pvi-codegen's, from one file
#[path = "../../pvi-codegen/src/bin/pvi-codegen/terminal.rs"]
mod terminal;

use clap::Parser;
use std::process::ExitCode;
use terminal::{print_out, usage};

fn main() -> ExitCode {
    let cli = match pvi::cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return usage(&e),
    };
    match pvi::cli::run(cli) {
        Ok(out) => {
            print_out(&format!("{out}\n"));
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

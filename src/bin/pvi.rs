//! The `pvi` command line. Exit codes: 0 success, 1 the job ran and
//! failed, 2 a usage error (one line on standard error); a closed standard
//! output ends the program quietly.

use clap::error::ErrorKind;
use clap::Parser;
use std::io::Write as _;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match pvi::cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => {
            print_out(&e.to_string());
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            // clap's first line, with the argument it names when that is on the next
            let text = e.to_string();
            let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
            let mut first = lines.next().unwrap_or("error").to_owned();
            if first.ends_with(':') {
                first = format!("{first} {}", lines.next().unwrap_or_default());
            }
            eprintln!("{first} (see --help)");
            return ExitCode::from(2);
        }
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

/// Text to standard output; a closed pipe ends the program quietly.
fn print_out(text: &str) {
    let mut out = std::io::stdout().lock();
    if out
        .write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .is_err()
    {
        std::process::exit(0);
    }
}

//! What a command line shows a person, shared by `pvi-codegen` and `pvi`
//! (src/bin/pvi.rs includes this file): help and version on standard
//! output, a usage error as one line with exit code 2, and output that ends
//! quietly when the reader goes away.

use clap::error::ErrorKind;
use std::io::{IsTerminal as _, Write as _};
use std::process::ExitCode;

/// The usage error's exit code.
pub(crate) const USAGE: u8 = 2;

/// `--help` and `--version` on standard output, exit 0; a usage error as
/// one line on standard error, exit 2.
pub(crate) fn usage(e: &clap::Error) -> ExitCode {
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            print_out(&e.to_string());
            ExitCode::SUCCESS
        }
        _ => {
            // clap's first line, with the argument it names when that is on the next
            let text = e.to_string();
            let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
            let mut first = lines.next().unwrap_or("error").to_owned();
            if first.ends_with(':') {
                first = format!("{first} {}", lines.next().unwrap_or_default());
            }
            eprintln!("{first} (see --help)");
            ExitCode::from(USAGE)
        }
    }
}

/// A progress line on standard error, only when a person watches it (a
/// terminal): a log or a pipe gets the results alone.
#[allow(dead_code)] // `pvi` prints its own progress
pub(crate) fn progress(line: &str) {
    if std::io::stderr().is_terminal() {
        eprintln!("{line}");
    }
}

/// Text to standard output; a closed pipe ends the program quietly.
pub(crate) fn print_out(text: &str) {
    let mut out = std::io::stdout().lock();
    if out
        .write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .is_err()
    {
        std::process::exit(0);
    }
}

//! `pvi-codegen generate SPEC -o FILE`, `pvi-codegen check SPEC`,
//! `pvi-codegen verify SPEC [...]` and `pvi-codegen scaling [...]`.

mod scaling;
mod verify;

use std::process::ExitCode;

pub(crate) const USAGE: &str = "usage: pvi-codegen generate SPEC -o FILE | pvi-codegen check SPEC | pvi-codegen verify SPEC [--instances N] [--seed S] [--params FILE] [--out REPORT] [--allow-weak] | pvi-codegen scaling [--horizons 5,10,20,40] [--instances N] [--ordering auto|min_degree|stagewise|schur|range_space] [--code auto|unrolled|looped]";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(code) => code,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

/// `--instances`: a positive integer.
pub(crate) fn instance_count(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if n > 0 => Ok(n),
        _ => Err(format!("--instances: `{text}` is not a positive integer")),
    }
}

pub(crate) fn flag_value<'a>(
    args: &'a [String],
    i: &mut usize,
    flag: &str,
) -> Result<&'a str, String> {
    *i += 1;
    args.get(*i)
        .map(String::as_str)
        .ok_or(format!("{flag} needs a value"))
}

fn run(args: &[String]) -> Result<ExitCode, String> {
    match args.first().map(String::as_str) {
        Some("check") => {
            let [_, spec] = args else {
                return Err(format!("`check` takes one spec path; {USAGE}"));
            };
            let problem = pvi_codegen::load(spec).map_err(|e| e.to_string())?;
            println!("{}", pvi_codegen::generate(&problem).summary);
            Ok(ExitCode::SUCCESS)
        }
        Some("generate") => {
            let (spec, out) = match args {
                [_, spec, flag, out] if flag == "-o" || flag == "--output" => (spec, out),
                [_, flag, out, spec] if flag == "-o" || flag == "--output" => (spec, out),
                _ => return Err(format!("`generate` takes SPEC -o FILE; {USAGE}")),
            };
            let problem = pvi_codegen::load(spec).map_err(|e| e.to_string())?;
            let generated = pvi_codegen::generate(&problem);
            pvi_codegen::write_if_changed(std::path::Path::new(out), &generated.source)
                .map_err(|e| e.to_string())?;
            let first = generated.summary.to_string();
            eprintln!("wrote {out}: {}", first.lines().next().unwrap_or_default());
            Ok(ExitCode::SUCCESS)
        }
        Some("verify") => verify::verify(&args[1..]),
        Some("scaling") => scaling::scaling(&args[1..]),
        Some("-h" | "--help") => {
            println!("{USAGE}");
            Ok(ExitCode::SUCCESS)
        }
        Some(other) => Err(format!("unknown command `{other}`; {USAGE}")),
        None => Err(USAGE.to_owned()),
    }
}

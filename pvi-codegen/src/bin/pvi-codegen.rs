//! `pvi-codegen generate SPEC -o FILE` and `pvi-codegen check SPEC`.

use std::process::ExitCode;

const USAGE: &str = "usage: pvi-codegen generate SPEC -o FILE | pvi-codegen check SPEC";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &[String]) -> Result<(), String> {
    match args.first().map(String::as_str) {
        Some("check") => {
            let [_, spec] = args else {
                return Err(format!("`check` takes one spec path; {USAGE}"));
            };
            let problem = pvi_codegen::load(spec).map_err(|e| e.to_string())?;
            println!("{}", pvi_codegen::generate(&problem).summary);
            Ok(())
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
            eprintln!(
                "wrote {out}: {}",
                generated
                    .summary
                    .to_string()
                    .lines()
                    .next()
                    .unwrap_or_default()
            );
            Ok(())
        }
        Some("-h" | "--help") => {
            println!("{USAGE}");
            Ok(())
        }
        Some(other) => Err(format!("unknown command `{other}`; {USAGE}")),
        None => Err(USAGE.to_owned()),
    }
}

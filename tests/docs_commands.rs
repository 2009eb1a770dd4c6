//! Every command line that README.md and docs/ print, checked as written.
//!
//! - A synopsis (with `[..]`, `...`, `|` or a placeholder such as SPEC, or a
//!   subcommand named alone in a sentence) must
//!   name an existing subcommand, and each of its flags must be one of that
//!   subcommand's arguments.
//! - A concrete `pvi` or `pvi-codegen` command must parse with the binary's
//!   own argument definitions, every file it reads must exist, and the quick
//!   ones run: `pvi panda` as the binary, `pvi-codegen check` and `generate`
//!   through the library calls they make.
//! - A `cargo` command's examples, benches, tests, packages, features and
//!   (for `cargo mutants`) files must exist; `cargo run` passes its
//!   arguments on to the checks above.
//! - `pip install` and `cargo install` lines install tools; they are not run.
//!
//! The long commands themselves (`simulate --all`, `verify`, `scaling`,
//! `cargo bench`) are run by the suites that test what they do, not here.

use clap::{CommandFactory, Parser};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// (file, line, command) for every command in a shell block or in inline code.
fn documented_commands() -> Vec<(String, usize, String)> {
    let mut files = vec![root().join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    let mut out = Vec::new();
    for file in files {
        let name = file.strip_prefix(root()).unwrap().display().to_string();
        let mut block: Option<String> = None;
        // inline code can break across the lines of a paragraph: read each paragraph whole
        let mut paragraph: Option<(usize, String)> = None;
        let flush = |paragraph: &mut Option<(usize, String)>, out: &mut Vec<_>| {
            if let Some((start, text)) = paragraph.take() {
                for span in text.split('`').skip(1).step_by(2) {
                    if is_command(span) {
                        out.push((name.clone(), start, span.to_owned()));
                    }
                }
            }
        };
        for (n, line) in std::fs::read_to_string(&file).unwrap().lines().enumerate() {
            let trimmed = line.trim();
            if let Some(lang) = trimmed.strip_prefix("```") {
                flush(&mut paragraph, &mut out);
                block = match block {
                    None => Some(lang.to_owned()),
                    Some(_) => None,
                };
                continue;
            }
            match block.as_deref() {
                Some("sh" | "bash" | "console" | "shell") => {
                    let command = trimmed.trim_start_matches("$ ");
                    if !command.is_empty() && !command.starts_with('#') {
                        out.push((name.clone(), n + 1, command.to_owned()));
                    }
                }
                Some(_) => {}
                None if trimmed.is_empty() => flush(&mut paragraph, &mut out),
                None => {
                    let (_, text) = paragraph.get_or_insert_with(|| (n + 1, String::new()));
                    text.push(' ');
                    text.push_str(trimmed);
                }
            }
        }
        flush(&mut paragraph, &mut out);
    }
    out
}

fn is_command(span: &str) -> bool {
    let words: Vec<&str> = span
        .split_whitespace()
        .skip_while(|w| w.contains('=') && !w.starts_with('-'))
        .collect();
    match words.as_slice() {
        ["cargo", sub, ..] => !sub.starts_with('='),
        ["pvi", sub, ..] => matches!(*sub, "simulate" | "panda" | "--help" | "--version"),
        ["pvi-codegen", sub, ..] => {
            matches!(
                *sub,
                "generate" | "check" | "verify" | "scaling" | "--help" | "--version"
            )
        }
        ["pip" | "python3", ..] => true,
        _ => false,
    }
}

/// Words, with a trailing `# comment` dropped and `\|` read as `|`.
fn words(command: &str) -> Vec<String> {
    let command = command.split(" # ").next().unwrap();
    command
        .replace("\\|", "|")
        .split_whitespace()
        .map(|w| w.trim_matches('"').to_owned())
        // an environment assignment before the program (`VAR=1 cargo bench`)
        .skip_while(|w| w.contains('=') && !w.starts_with('-'))
        .collect()
}

fn is_placeholder(word: &str) -> bool {
    let bare = word.trim_start_matches('-');
    let bare = bare.split('=').next_back().unwrap_or(bare);
    bare.len() > 1 && bare.chars().all(|c| c.is_ascii_uppercase() || c == '_')
}

fn is_synopsis(args: &[String]) -> bool {
    args.iter()
        .any(|w| w.contains(['[', '<', '|']) || w.contains("...") || is_placeholder(w))
}

/// A file argument: a path with a directory or a spec/scenario/params extension.
fn is_file_argument(word: &str) -> bool {
    !word.starts_with('-')
        && (word.contains('/') || [".toml", ".json", ".rs"].iter().any(|e| word.ends_with(e)))
}

/// Checks a `pvi` or `pvi-codegen` command line (after the program name).
fn check_tool(tool: &str, args: &[String], at: &str) {
    let command = match tool {
        "pvi" => pvi::cli::Cli::command(),
        _ => pvi_codegen::command_line::Cli::command(),
    };
    // `pvi-codegen verify` in a sentence names the subcommand: a synopsis
    if is_synopsis(args) || args.len() == 1 {
        let Some(sub) = args.first().filter(|a| !a.starts_with('-')) else {
            return;
        };
        let sub = command
            .find_subcommand(sub)
            .unwrap_or_else(|| panic!("{at}: `{tool} {sub}` is not a subcommand"));
        for flag in args.iter().filter(|w| w.starts_with('-')) {
            let flag = flag
                .trim_start_matches(['[', '('])
                .trim_end_matches([']', ')', ',']);
            let name = flag.split('=').next().unwrap();
            if name == "--help" || name == "--version" || name.is_empty() || name == "-" {
                continue;
            }
            let known = sub.get_arguments().any(|a| {
                a.get_long().is_some_and(|l| format!("--{l}") == name)
                    || a.get_short().is_some_and(|s| format!("-{s}") == name)
            });
            assert!(
                known,
                "{at}: `{tool} {}` has no argument {name}",
                sub.get_name()
            );
        }
        return;
    }
    let argv = std::iter::once(tool.to_owned()).chain(args.iter().cloned());
    let parsed = match tool {
        "pvi" => pvi::cli::Cli::try_parse_from(argv).map(|_| ()),
        _ => pvi_codegen::command_line::Cli::try_parse_from(argv).map(|_| ()),
    };
    if let Err(e) = parsed {
        if !matches!(
            e.kind(),
            clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion
        ) {
            panic!("{at}: `{tool} {}` does not parse: {e}", args.join(" "));
        }
    }
    let outputs = ["--out", "-o", "--output"];
    for (i, word) in args.iter().enumerate() {
        let is_output = i > 0 && outputs.contains(&args[i - 1].as_str());
        if is_file_argument(word) && !is_output {
            assert!(root().join(word).exists(), "{at}: {word} does not exist");
        }
    }
    run_quick(tool, args, at);
}

/// Runs what takes a moment: `pvi panda`, `pvi-codegen check` and `generate`.
fn run_quick(tool: &str, args: &[String], at: &str) {
    match (tool, args.first().map(String::as_str)) {
        ("pvi", Some("panda")) => {
            let out = Command::new(env!("CARGO_BIN_EXE_pvi"))
                .args(args)
                .current_dir(root())
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{at}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        ("pvi-codegen", Some("check" | "generate")) => {
            let problem =
                pvi_codegen::load(root().join(&args[1])).unwrap_or_else(|e| panic!("{at}: {e}"));
            assert!(!pvi_codegen::generate(&problem).source.is_empty());
        }
        _ => {}
    }
}

/// The workspace's packages and the features their manifests declare.
fn manifests() -> Vec<(String, PathBuf, String)> {
    [
        "Cargo.toml",
        "pvi-codegen/Cargo.toml",
        "pvi-macros/Cargo.toml",
        "pvi-stats/Cargo.toml",
        "generated/Cargo.toml",
        "examples/franka/Cargo.toml",
    ]
    .iter()
    .map(|m| {
        let text = std::fs::read_to_string(root().join(m)).unwrap();
        let value: toml::Table = toml::from_str(&text).unwrap();
        let name = value
            .get("package")
            .and_then(|p| p.get("name"))
            .and_then(|n| n.as_str())
            .unwrap()
            .to_owned();
        (name, root().join(m).parent().unwrap().to_owned(), text)
    })
    .collect()
}

fn check_cargo(args: &[String], at: &str) {
    let packages = manifests();
    let (cargo_args, tool_args) = match args.iter().position(|a| a == "--") {
        Some(i) => (&args[..i], &args[i + 1..]),
        None => (args, &args[args.len()..]),
    };
    let sub = cargo_args[0].as_str();
    if sub == "install" {
        return;
    }
    let value = |flag: &str| -> Option<&String> {
        let i = cargo_args.iter().position(|a| a == flag)?;
        let v = cargo_args.get(i + 1);
        Some(v.unwrap_or_else(|| panic!("{at}: {flag} without a value")))
    };
    let package = value("-p").map(String::as_str).unwrap_or("pvi");
    let (_, dir, manifest) = packages
        .iter()
        .find(|(name, _, _)| name == package)
        .unwrap_or_else(|| panic!("{at}: no package {package}"));
    if let Some(example) = value("--example") {
        assert!(
            dir.join("examples").join(format!("{example}.rs")).exists(),
            "{at}: no example {example}"
        );
    }
    if let Some(bench) = value("--bench") {
        assert!(
            manifest.contains(&format!("name = \"{bench}\"")),
            "{at}: no bench {bench}"
        );
    }
    if let Some(test) = value("--test") {
        assert!(
            dir.join("tests").join(format!("{test}.rs")).exists(),
            "{at}: no test {test}"
        );
    }
    if let Some(features) = value("--features") {
        for f in features.split(',') {
            assert!(
                packages
                    .iter()
                    .any(|(_, _, m)| m.contains(&format!("\n{f} = "))),
                "{at}: no feature {f}"
            );
        }
    }
    if sub == "mutants" {
        for (i, a) in cargo_args.iter().enumerate() {
            if a == "-f" {
                assert!(
                    root().join(&cargo_args[i + 1]).exists(),
                    "{at}: {} does not exist",
                    cargo_args[i + 1]
                );
            }
        }
    }
    // pvi-franka's command line is its own (tested by its dry run)
    if sub == "run"
        && value("--example").is_none()
        && !tool_args.is_empty()
        && package != "pvi-franka"
    {
        let tool = if package == "pvi-codegen" {
            "pvi-codegen"
        } else {
            "pvi"
        };
        check_tool(tool, tool_args, at);
    }
}

#[test]
fn every_documented_command_is_true() {
    let commands = documented_commands();
    assert!(
        commands.len() > 40,
        "found only {} commands",
        commands.len()
    );
    let mut checked = 0;
    for (file, line, command) in &commands {
        let at = format!("{file}:{line}: `{command}`");
        let w = words(command);
        match w[0].as_str() {
            "cargo" => check_cargo(&w[1..], &at),
            "pvi" | "pvi-codegen" => check_tool(&w[0], &w[1..], &at),
            "python3" | "python" if w.get(1).map(String::as_str) == Some("-m") => {
                // a module (pip, pytest): every path it is given is in the repository
                for a in w.iter().skip(3).filter(|a| a.contains('/')) {
                    assert!(
                        root().join(a).exists(),
                        "{at}: {a} is not in the repository"
                    );
                }
            }
            "python3" | "python" => {
                let script = w
                    .iter()
                    .skip(1)
                    .find(|a| !a.starts_with('-'))
                    .expect("a script");
                assert!(
                    Path::new(&root().join(script)).exists(),
                    "{at}: {script} is not in the repository"
                );
            }
            "pip" => assert_eq!(w[1], "install", "{at}"),
            other => panic!("{at}: unexpected program {other}"),
        }
        checked += 1;
    }
    println!("{checked} documented commands checked");
}

//! The `pvi` binary: help at every level, the version, usage errors as one
//! line with exit code 2, and a closed standard output without a panic.

use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_pvi"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const Q: &str = "0,-0.785,0,-2.356,0,1.571,0.785";

#[test]
fn help_and_version_exit_0() {
    for args in [
        &["--help"][..],
        &["--version"],
        &["simulate", "--help"],
        &["panda", "--help"],
        &["help", "simulate"],
    ] {
        let (code, stdout, stderr) = run(args);
        assert_eq!(code, 0, "{args:?}: {stderr}");
        assert!(!stdout.trim().is_empty(), "{args:?}");
    }
    assert!(run(&["--version"]).1.starts_with("pvi "));
}

#[test]
fn usage_errors_are_one_line_and_exit_2() {
    for args in [
        &["frobnicate"][..],
        &[],
        &["simulate", "free-gamma-5", "--timing-runs", "0"],
        &["simulate", "free-gamma-5", "--pace", "fast"],
        &["simulate", "free-gamma-5", "--all"],
        &["panda"],
        &["panda", "--q", "0,x,0"],
    ] {
        let (code, _, stderr) = run(args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{args:?}: {stderr}");
    }
    // `--flag=value` is accepted
    let (code, stdout, stderr) = run(&["panda", &format!("--q={Q}"), "--locked"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("\"mass_matrix\""));
    // a job that fails: one line, exit 1
    let (code, _, stderr) = run(&["panda", "--q", "9,0,0,0,0,0,0"]);
    assert_eq!((code, stderr.trim().lines().count()), (1, 1), "{stderr}");
}

#[path = "../pvi-codegen/tests/common/closed_pipe.rs"]
mod closed_pipe;

#[test]
fn a_closed_pipe_ends_quietly() {
    closed_pipe::assert_quiet_into_a_closed_pipe(
        env!("CARGO_BIN_EXE_pvi"),
        &["panda", "--q", Q],
        env!("CARGO_MANIFEST_DIR"),
        200,
    );
}

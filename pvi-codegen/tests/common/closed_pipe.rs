//! Shared by the command-line tests of pvi-codegen and pvi (tests/cli.rs
//! includes this file): a binary whose reader goes away after one byte ends
//! quietly, with no panic and exit code 0.

/// Runs `binary ARGS` in `dir` `runs` times, closing its standard output
/// after the first byte each time.
pub fn assert_quiet_into_a_closed_pipe(binary: &str, args: &[&str], dir: &str, runs: usize) {
    for _ in 0..runs {
        let mut child = std::process::Command::new(binary)
            .args(args)
            .current_dir(dir)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("runs");
        let mut first = [0u8; 1];
        std::io::Read::read_exact(child.stdout.as_mut().expect("piped"), &mut first)
            .expect("a first byte");
        drop(child.stdout.take());
        let out = child.wait_with_output().expect("ends");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert_eq!(out.status.code(), Some(0), "{stderr}");
    }
}

//! `pvi soak`: a short soak writes a log row per control period, a row per
//! minute, and keeps the safety distance; a bad length is a usage error.

use std::process::Command;

#[path = "common/temp_dir.rs"]
mod temp_dir;
use temp_dir::TempDir;

#[test]
fn a_short_soak_logs_every_tick_and_every_minute() {
    let temp = TempDir::new("soak-test");
    let dir = temp.path();
    let out = Command::new(env!("CARGO_BIN_EXE_pvi"))
        .args(["soak", "--minutes", "1.5", "--log", "--out"])
        .arg(dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    assert_eq!(
        log.lines().count(),
        1 + 90_000,
        "a header and a row per tick"
    );
    let last: Vec<&str> = log.lines().last().unwrap().split(',').collect();
    assert_eq!(
        last[0], "89.999",
        "the clock does not drift: tick k is at k ms"
    );
    let minutes = std::fs::read_to_string(dir.join("minutes.csv")).unwrap();
    let rows: Vec<Vec<f64>> = minutes
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 2, "{minutes}");
    assert_eq!((rows[0][1], rows[1][1]), (60_000.0, 30_000.0));
    for r in &rows {
        // no plan missing, no violation, every tick solved within the bound
        assert_eq!((r[8], r[10], r[11]), (0.0, 0.0, 0.0), "{minutes}");
        // every joint within its velocity limit and its range
        assert!(r[15] <= 1.0 && r[16] == 0.0, "{minutes}");
    }
    assert!(
        stdout.contains("90000 ticks, 0 violation samples"),
        "{stdout}"
    );
}

#[test]
fn a_bad_length_is_a_usage_error() {
    for m in ["0", "-1", "x", "2000"] {
        let out = Command::new(env!("CARGO_BIN_EXE_pvi"))
            .args(["soak", "--minutes", m])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{m}");
    }
}

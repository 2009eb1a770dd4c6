//! One control tick's model evaluation for the locked arm (FK, J, Jdot, M, C,
//! G, Lambda_inv, Xi): median and p99 over many states.
//!
//! `cargo run --release --example model_tick`

use nalgebra::SVector;
use pvi::panda::{OperationalSpace, Panda};
use std::time::Instant;

fn main() {
    let model = Panda::locked();
    let mut times = Vec::new();
    let mut failures = 0;
    for i in 0..20_000 {
        let t = i as f64 * 1e-3;
        let q = SVector::<f64, 6>::from([
            0.1 * t.sin(),
            -0.6 + 0.1 * t.cos(),
            0.05,
            -2.2 + 0.1 * t.sin(),
            0.02,
            1.6,
        ]);
        let qd = SVector::<f64, 6>::from([0.1, -0.1, 0.05, 0.1, 0.0, 0.02]);
        let start = Instant::now();
        let s = model.evaluate(std::hint::black_box(&q), std::hint::black_box(&qd));
        let op = OperationalSpace::compute(&s, OperationalSpace::DEFAULT_MIN_SIGMA);
        let elapsed = start.elapsed().as_secs_f64() * 1e6;
        if std::hint::black_box(op).is_err() {
            failures += 1;
        }
        times.push(elapsed);
    }
    let t = pvi_stats::Summary::of(&times);
    println!(
        "model tick (locked Panda, {} states): median {:.2} us, p99 {:.2} us, max {:.2} us, singular {failures}",
        t.count, t.median, t.p99, t.max
    );
}

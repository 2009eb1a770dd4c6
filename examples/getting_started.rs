//! Getting started: fill a generated solver's `Params`, solve, read the
//! `Solution` and its `Info`. `cargo run --release --example getting_started`
//! (the solver is `generated/specs/panda_pvi.toml`, built by `cargo build`).

use pvi_generated::panda_pvi::{Params, Solver, Status, N, NX};

fn main() {
    // x_{j+1} = Phi x_j + Gamma u_j: a unit mass per axis, 0.1 s steps
    let (dt, mut p) = (0.1, Params::default());
    for i in 0..3 {
        p.phi[i][i] = 1.0;
        p.phi[i][3 + i] = dt;
        p.phi[3 + i][3 + i] = 1.0;
        p.gamma[i][i] = 0.5 * dt * dt;
        p.gamma[3 + i][i] = dt;
    }
    p.x0 = [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]; // start 10 cm off along x
                                           // one half-space row per stage, x-position <= 0.05 (an obstacle's tangent plane)
    p.a[0] = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    p.b = [[0.05]; N];
    // x_ref and u_ref stay 0: steer to the origin with no force

    let mut solver = Solver::new(); // fixed-size workspace, no allocation from here on
    let solution = solver.solve(&p);
    let info = solution.info;
    assert_eq!(info.status, Status::Solved, "{info:?}");
    println!(
        "{:?} in {} iterations; primal residual {:.1e}, dual {:.1e}, gap {:.1e}",
        info.status, info.iterations, info.primal_residual, info.dual_residual, info.gap
    );
    println!("first input u_0 = {:?}", solution.u[0]);
    println!("x_1 = {:?} (row: x <= 0.05)", &solution.x[0][..NX / 2]);
    println!("row multipliers y_1..y_3 = {:?}", &solution.y[..3]);
    println!("objective {:.6}", solution.objective);
}

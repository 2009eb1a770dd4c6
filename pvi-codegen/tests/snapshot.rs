//! The emitted code of a tiny spec, diffed against a stored expectation so that
//! every change to the generator's output is visible in review.
//! Accept a deliberate change with `PVI_SNAPSHOT_OVERWRITE=1 cargo test -p pvi-codegen --test snapshot`.

#[test]
fn tiny_spec_output_is_unchanged() {
    let dir = env!("CARGO_MANIFEST_DIR");
    let problem = pvi_codegen::load(format!("{dir}/tests/specs/tiny.toml")).expect("valid spec");
    let source = pvi_codegen::generate(&problem).source;
    let expected_path = format!("{dir}/tests/snapshots/tiny.rs");
    if std::env::var_os("PVI_SNAPSHOT_OVERWRITE").is_some() {
        std::fs::write(&expected_path, &source).expect("writable");
        return;
    }
    let expected = std::fs::read_to_string(&expected_path).expect("stored snapshot");
    assert!(
        source == expected,
        "generated code for tiny.toml changed; review and accept with PVI_SNAPSHOT_OVERWRITE=1"
    );
}

// The stored snapshot is compiled too, and solves a small instance.
include!("snapshots/tiny.rs");

#[test]
fn tiny_snapshot_compiles_and_solves() {
    // x_{j+1} = Phi x_j + Gamma u_j, x_0 = (1, 0), |u| <= 1: x_1[0] lies in [0.995, 1.005].
    let mut p = tiny::Params {
        phi: [[1.0, 0.1], [0.0, 1.0]],
        gamma: [[0.005], [0.1]],
        x0: [1.0, 0.0],
        a: [[1.0, 0.0]],
        b: [[0.999], [0.985]],
        ..Default::default()
    };
    let mut solver = tiny::Solver::new();
    let sol = solver.solve(&p);
    assert_eq!(
        sol.info.status,
        tiny::Status::Solved,
        "{:?} {:?} {:?}",
        sol.info,
        sol.u,
        sol.x
    );
    assert!(
        sol.x[0][0] <= 0.999 + 1e-7 && sol.x[1][0] <= 0.985 + 1e-7,
        "{:?}",
        sol.x
    );
    assert!(sol
        .u
        .iter()
        .all(|u| (-1.0 - 1e-7..=1.0 + 1e-7).contains(&u[0])));
    // No input within the bounds reaches x_1[0] <= 0.9.
    p.b[0][0] = 0.9;
    assert_eq!(solver.solve(&p).info.status, tiny::Status::Infeasible);
    p.x0[1] = f64::NAN;
    assert_eq!(solver.solve(&p).info.status, tiny::Status::InvalidInput);
}

//! Both macro forms give working solvers, and the same answer for the same QP.

use pvi_macro_user::{inline_robot, user_robot};

#[test]
fn file_and_inline_forms_solve_the_same_qp() {
    // A damped double integrator per axis, a reference moving away, one row pushing back.
    let mut p = user_robot::Params::default();
    let mut q = inline_robot::Params::default();
    for i in 0..3 {
        p.phi[i][i] = 1.0;
        p.phi[i][i + 3] = 0.1;
        p.phi[i + 3][i + 3] = 0.9;
        p.gamma[i + 3][i] = -0.1;
        p.gamma[i][i] = -0.005;
    }
    p.x0 = [0.05, 0.0, -0.02, 0.0, 0.1, 0.0];
    for j in 0..10 {
        p.x_ref[j] = [0.01 * j as f64, 0.0, 0.0, 0.0, 0.0, 0.0];
        p.b[j] = [0.02];
    }
    p.a = [[1.0, 0.0, 0.0, 0.2, 0.0, 0.0]];
    q.phi = p.phi;
    q.gamma = p.gamma;
    q.x0 = p.x0;
    q.x_ref = p.x_ref;
    q.a = p.a;
    q.b = p.b;
    let mut s1 = user_robot::Solver::new();
    let mut s2 = inline_robot::Solver::new();
    let (a, b) = (s1.solve(&p), s2.solve(&q));
    assert_eq!(a.info.status, user_robot::Status::Solved);
    assert_eq!(b.info.status, inline_robot::Status::Solved);
    assert!((a.objective - b.objective).abs() < 1e-12);
    for j in 0..10 {
        for i in 0..3 {
            assert!((a.u[j][i] - b.u[j][i]).abs() < 1e-12);
        }
        let ax: f64 = (0..6).map(|k| p.a[0][k] * a.x[j][k]).sum();
        assert!(ax <= p.b[j][0] + 1e-8, "row violated at stage {}", j + 1);
    }
    p.x0[0] = f64::NAN;
    assert_eq!(s1.solve(&p).info.status, user_robot::Status::InvalidInput);
}

#[test]
fn inline_rate_rows_bound_every_change_of_the_input() {
    use pvi_macro_user::slew_robot::{Params, Solver, Status, INPUT_RATE, INPUT_RATE_FIRST, N};
    assert_eq!((INPUT_RATE, INPUT_RATE_FIRST), (Some([0.5]), Some([0.1])));
    // a unit mass 1 m off the origin, at rest: the unconstrained plan pushes hard
    let mut p = Params {
        phi: [[1.0, 0.1], [0.0, 1.0]],
        gamma: [[0.005], [0.1]],
        x0: [1.0, 0.0],
        u_prev: [0.3],
        ..Default::default()
    };
    let mut solver = Solver::new();
    let s = solver.solve(&p);
    assert_eq!(s.info.status, Status::Solved, "{:?}", s.info);
    assert!((s.u[0][0] - p.u_prev[0]).abs() <= 0.1 + 1e-9, "{:?}", s.u);
    for j in 1..N {
        assert!((s.u[j][0] - s.u[j - 1][0]).abs() <= 0.5 + 1e-9, "{:?}", s.u);
    }
    // the first row binds: u_0 = u_prev - 0.1, its multiplier positive
    assert!((s.u[0][0] - 0.2).abs() < 1e-7, "{:?}", s.u);
    let (lower, _) = s.rate_multipliers().expect("rate rows");
    assert!(lower[0][0] > 0.0, "{lower:?}");
    p.u_prev = [f64::NAN];
    assert_eq!(solver.solve(&p).info.status, Status::InvalidInput);
}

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

//! The controller's step against its definition (pvi-math.md sections 1-5).

use super::*;
use crate::qp::Di2dQp;
use nalgebra::{Matrix2, Vector2};

fn mpc_with(absolute_damping: bool, acceleration_metric: bool) -> CartesianMpc<Di2dQp, 2, 4, 6> {
    let settings = Settings {
        gains: Gains::critically_damped(4.0),
        gamma: 1.5,
        prediction_step: 0.1,
        predictor: Predictor::Zero,
        f_mod_limit: 100.0,
        planning_margin: 0.0,
        stale_force_ticks: 0,
        absolute_damping,
        acceleration_metric,
        f_mod_rate_limit: 0.0,
        barrier: Default::default(),
        gain_variation: false,
        warm_start: true,
        model_error_time_constant: 0.0,
    };
    let reference = Trajectory::line(Vector2::zeros(), Vector2::new(4.0, 2.0), 0.0, 10.0);
    CartesianMpc::new(Di2dQp::default(), settings, reference, &[]).unwrap()
}

fn mpc(absolute_damping: bool) -> CartesianMpc<Di2dQp, 2, 4, 6> {
    mpc_with(absolute_damping, false)
}

#[test]
fn the_acceleration_metric_changes_the_weighting_not_the_free_plan() {
    let (p, pdot) = (Vector2::new(0.5, 0.1), Vector2::new(0.3, 0.2));
    let lambda_inv = Matrix2::new(2.0, 0.3, 0.3, 0.5);
    let f_ext = Vector2::new(1.0, -2.0);
    let mut m = mpc_with(false, true);
    // u_ref = F_ext: the transforms to and from the acceleration input must cancel.
    m.predictor = ForcePredictor::new(Predictor::Constant);
    let r = m.step(1.0, &p, &pdot, &lambda_inv, &Matrix2::zeros(), &f_ext);
    assert_eq!(r.status, QpStatus::Solved);
    // Without obstacles u = u_ref in either metric, so F_mod = u_0 - F_ext = 0.
    assert!(r.f_mod.norm() < 1e-6, "F_mod {:?}", r.f_mod);
}

#[test]
fn absolute_damping_is_the_papers_law_and_leaves_the_free_plan_nominal() {
    let (p, pdot) = (Vector2::new(0.5, 0.1), Vector2::new(0.3, 0.2));
    let t = 1.0;
    let (p_d, _) = mpc(false).reference.at(t);
    let paper = (p_d - p) * 4.0 - pdot * 4.0; // K dp - D pdot, D = 2 sqrt(4)
    let mut absolute = mpc(true);
    assert!((absolute.impedance_force(t, &p, &pdot) - paper).norm() < 1e-12);
    // Without obstacles the MPC keeps the nominal behaviour: F_mod = 0 either way.
    for m in [&mut absolute, &mut mpc(false)] {
        let r = m.step(
            t,
            &p,
            &pdot,
            &Matrix2::identity(),
            &Matrix2::zeros(),
            &Vector2::zeros(),
        );
        assert_eq!(r.status, QpStatus::Solved);
        assert!(r.f_mod.norm() < 1e-6, "F_mod {:?}", r.f_mod);
    }
}

/// A QP that records what the controller loads and answers with a set
/// status and plan: the step's wiring checked entry by entry.
#[derive(Clone)]
struct RecordingQp {
    phi: [[f64; 4]; 4],
    gamma: [[f64; 2]; 4],
    x0: [f64; 4],
    /// x_ref[j] is xr_j, j = 1..=N (index 0 unused).
    x_ref: [[f64; 4]; H + 1],
    u_ref: [[f64; 2]; H],
    rows: [[f64; 4]; 2],
    /// rhs[j][row], j = 1..=N (index 0 unused).
    rhs: [[f64; 2]; H + 1],
    answer: (QpStatus, u32),
    plan: [[f64; 2]; H],
    /// How long `solve` busy-waits (us).
    spin_us: f64,
}

const H: usize = 5;

impl RecordingQp {
    fn answering(status: QpStatus, plan: [[f64; 2]; H]) -> Self {
        RecordingQp {
            phi: [[f64::NAN; 4]; 4],
            gamma: [[f64::NAN; 2]; 4],
            x0: [f64::NAN; 4],
            x_ref: [[f64::NAN; 4]; H + 1],
            u_ref: [[f64::NAN; 2]; H],
            rows: [[f64::NAN; 4]; 2],
            rhs: [[f64::NAN; 2]; H + 1],
            answer: (status, 7),
            plan,
            spin_us: 0.0,
        }
    }
}

impl MpcQp for RecordingQp {
    fn dims(&self) -> (usize, usize, usize, usize) {
        (H, 4, 2, 2)
    }
    fn set_phi(&mut self, r: usize, c: usize, v: f64) {
        self.phi[r][c] = v;
    }
    fn set_gamma(&mut self, r: usize, c: usize, v: f64) {
        self.gamma[r][c] = v;
    }
    fn set_x0(&mut self, i: usize, v: f64) {
        self.x0[i] = v;
    }
    fn set_x_ref(&mut self, j: usize, i: usize, v: f64) {
        self.x_ref[j][i] = v;
    }
    fn set_u_ref(&mut self, j: usize, i: usize, v: f64) {
        self.u_ref[j][i] = v;
    }
    fn set_row(&mut self, row: usize, k: usize, v: f64) {
        self.rows[row][k] = v;
    }
    fn set_rhs(&mut self, j: usize, row: usize, v: f64) {
        self.rhs[j][row] = v;
    }
    fn solve(&mut self) -> (QpStatus, u32) {
        let start = Instant::now();
        while start.elapsed().as_secs_f64() * 1e6 < self.spin_us {}
        self.answer
    }
    fn input(&self, j: usize, i: usize) -> f64 {
        self.plan[j][i]
    }
    fn state(&self, _j: usize, _i: usize) -> f64 {
        0.0
    }
}

const TS: f64 = 0.1;
const LIMIT: f64 = 50.0;

/// Axes with different gains, a moving obstacle, a planning margin: every
/// quantity the step loads differs from its neighbours.
fn recording(
    status: QpStatus,
    absolute_damping: bool,
    acceleration_metric: bool,
) -> CartesianMpc<RecordingQp, 2, 4, 6> {
    let settings = Settings {
        gains: Gains {
            stiffness: Vector2::new(4.0, 9.0),
            damping: Vector2::new(3.0, 5.0),
        },
        gamma: 1.5,
        prediction_step: TS,
        predictor: Predictor::Linear,
        f_mod_limit: LIMIT,
        planning_margin: 0.02,
        stale_force_ticks: 3,
        absolute_damping,
        acceleration_metric,
        f_mod_rate_limit: 0.0,
        barrier: Default::default(),
        gain_variation: false,
        warm_start: true,
        model_error_time_constant: 0.0,
    };
    let reference = Trajectory::new(&[
        (0.0, Vector2::new(0.0, 0.0)),
        (1.2, Vector2::new(0.6, 0.3)),
        (2.0, Vector2::new(0.6, 0.9)),
    ])
    .unwrap();
    let obstacle = Obstacle {
        centre: Vector2::new(0.5, 0.6),
        velocity: Vector2::new(-0.1, 0.05),
        radius: 0.2,
    };
    let plan = core::array::from_fn(|j| [10.0 + j as f64, -4.0 + 2.0 * j as f64]);
    CartesianMpc::new(
        RecordingQp::answering(status, plan),
        settings,
        reference,
        &[obstacle],
    )
    .unwrap()
}

struct Measurement {
    t: f64,
    p: Vector2<f64>,
    pdot: Vector2<f64>,
    lambda_inv: Matrix2<f64>,
    xi: Matrix2<f64>,
    f_ext: Vector2<f64>,
}

fn measurement(t: f64) -> Measurement {
    Measurement {
        t,
        p: Vector2::new(0.3, 0.2),
        pdot: Vector2::new(0.1, -0.2),
        lambda_inv: Matrix2::new(0.8, 0.1, 0.1, 0.5),
        xi: Matrix2::new(0.3, 0.05, 0.05, 0.2),
        f_ext: Vector2::new(1.5, -0.7) * (1.0 + t),
    }
}

fn step(m: &mut CartesianMpc<RecordingQp, 2, 4, 6>, s: &Measurement) -> Record<2> {
    m.step(s.t, &s.p, &s.pdot, &s.lambda_inv, &s.xi, &s.f_ext)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

/// Loads the QP (44) as pvi-math.md sections 1-4 define it.
fn assert_loaded_as_defined(m: &CartesianMpc<RecordingQp, 2, 4, 6>, s: &Measurement) {
    let (a, b) = continuous_model::<2, 4>(&s.lambda_inv, &s.xi, &m.settings.gains);
    let (phi, gamma) = discretise::<4, 2, 6>(&a, &b, TS).unwrap();
    let (to_qp, to_force) = if m.settings.acceleration_metric {
        (s.lambda_inv, s.lambda_inv.try_inverse().unwrap())
    } else {
        (Matrix2::identity(), Matrix2::identity())
    };
    let qp = &m.qp;
    let gamma_qp = gamma * to_force;
    for r in 0..4 {
        for c in 0..4 {
            assert!(close(qp.phi[r][c], phi[(r, c)]), "Phi({r}, {c})");
        }
        for c in 0..2 {
            assert!(close(qp.gamma[r][c], gamma_qp[(r, c)]), "Gamma({r}, {c})");
        }
    }
    let (p_d, v_d) = m.reference.at(s.t);
    let x0 = [
        p_d[0] - s.p[0],
        p_d[1] - s.p[1],
        v_d[0] - s.pdot[0],
        v_d[1] - s.pdot[1],
    ];
    for (i, (loaded, defined)) in qp.x0.iter().zip(&x0).enumerate() {
        assert!(close(*loaded, *defined), "x0[{i}] {loaded} != {defined}");
    }
    // ur_j = F_hat(t + j Ts) + the damping offset, xr_{j+1} = Phi xr_j + Gamma ur_j (force units).
    let mut xr = nalgebra::Vector4::from(x0);
    for j in 0..H {
        let lead = j as f64 * TS;
        let ur = m.predictor.predict(lead) + m.damping_offset(s.t + lead);
        let ur_qp = to_qp * ur;
        for i in 0..2 {
            assert!(close(qp.u_ref[j][i], ur_qp[i]), "u_ref[{j}][{i}]");
        }
        xr = phi * xr + gamma * ur;
        for i in 0..4 {
            assert!(close(qp.x_ref[j + 1][i], xr[i]), "x_ref[{}][{i}]", j + 1);
        }
    }
    // Row 0: the obstacle's barrier, planned against D_s + margin; row 1 unused: 0 <= 1.
    let o = m.obstacles()[0];
    let normal = o.normal(&s.p, s.t).unwrap() * ((o.radius + 0.02) / o.radius);
    let row = BarrierRow {
        normal,
        gamma: 1.5,
        velocity_term: true,
    };
    for k in 0..4 {
        assert!(close(qp.rows[0][k], row.a(k)), "row 0, entry {k}");
        assert_eq!(qp.rows[1][k], 0.0, "unused row, entry {k}");
    }
    for j in 1..=H {
        let tj = s.t + j as f64 * TS;
        let (pdj, vdj) = m.reference.at(tj);
        // the row guards [t_{j-1}, t_j]: the centre furthest toward the robot then
        let centre = [o.centre_at(tj - TS), o.centre_at(tj)]
            .into_iter()
            .max_by(|a, b| normal.dot(a).total_cmp(&normal.dot(b)))
            .unwrap();
        let b = row.b(&pdj, &vdj, &centre, &o.velocity);
        assert!(close(qp.rhs[j][0], b), "b_{j} {} != {b}", qp.rhs[j][0]);
        assert_eq!(qp.rhs[j][1], 1.0, "unused row's b_{j}");
    }
}

/// A force history with a slope, so that every stage's prediction differs.
fn with_history(m: &mut CartesianMpc<RecordingQp, 2, 4, 6>, t: f64) {
    for i in 1..=40 {
        let s = measurement(t - 0.4 + 0.01 * i as f64);
        step(m, &s);
    }
}

#[test]
fn step_loads_the_model_references_and_barrier_as_defined() {
    for (absolute, acceleration) in [(false, false), (true, false), (false, true), (true, true)] {
        let mut m = recording(QpStatus::Solved, absolute, acceleration);
        // the horizon (0.5 s) crosses the waypoint at 1.2 s: the reference's velocity changes in it
        with_history(&mut m, 1.0);
        let s = measurement(1.01);
        let r = step(&mut m, &s);
        assert_eq!((r.status, r.iterations), (QpStatus::Solved, 7));
        assert!(
            m.predictor.predict(TS) != m.predictor.predict(0.0),
            "a sloped history"
        );
        assert_loaded_as_defined(&m, &s);
    }
}

#[test]
fn a_solved_plan_gives_f_mod_from_its_first_input() {
    for absolute in [false, true] {
        let mut m = recording(QpStatus::Solved, absolute, false);
        let s = measurement(0.5);
        let r = step(&mut m, &s);
        let u0 = Vector2::new(10.0, -4.0);
        let expected = u0 - s.f_ext - m.damping_offset(s.t);
        assert!(expected.norm() < LIMIT);
        assert!((r.f_mod - expected).norm() < 1e-12, "{:?}", r.f_mod);
        assert!(!r.fallback);
        assert_eq!(r.faults, Faults::default());
        assert!(close(r.h, m.obstacles()[0].h(&s.p, s.t)));
        assert_eq!(m.non_solved, 0);
    }
}

#[test]
fn f_mod_is_clipped_to_its_limit_along_its_direction() {
    let mut m = recording(QpStatus::Solved, false, false);
    m.qp.plan[0] = [300.0, 400.0];
    let s = measurement(0.5);
    let r = step(&mut m, &s);
    let raw = Vector2::new(300.0, 400.0) - s.f_ext;
    assert!(close(r.f_mod.norm(), LIMIT), "|F_mod| {}", r.f_mod.norm());
    assert!((r.f_mod.normalize() - raw.normalize()).norm() < 1e-12);
    // the acceleration metric plans in Lambda^-1 F and maps the plan back to force
    let mut a = recording(QpStatus::Solved, false, true);
    let r = step(&mut a, &s);
    let u0 = s.lambda_inv.try_inverse().unwrap() * Vector2::new(10.0, -4.0);
    assert!((r.f_mod - (u0 - s.f_ext)).norm() < 1e-9, "{:?}", r.f_mod);
}

#[test]
fn a_failed_solve_follows_the_previous_plan_while_it_lasts() {
    let mut m = recording(QpStatus::Solved, true, false);
    let t0 = 0.5;
    step(&mut m, &measurement(t0));
    for failure in [QpStatus::MaxIterations, QpStatus::Infeasible] {
        m.qp.answer = (failure, 30);
        m.qp.plan = [[f64::NAN; 2]; H];
        for (elapsed, stage) in [(0.0, 0), (0.25, 2), (0.49, 4)] {
            let s = measurement(t0 + elapsed);
            let r = step(&mut m, &s);
            let planned = Vector2::new(10.0 + stage as f64, -4.0 + 2.0 * stage as f64);
            let expected = planned - s.f_ext - m.damping_offset(s.t);
            assert!(r.fallback && r.status == failure);
            assert!(
                (r.f_mod - expected).norm() < 1e-12,
                "stage {stage}: {:?}",
                r.f_mod
            );
        }
        // past the plan's end, and before its start: the nominal impedance
        for elapsed in [0.51, -0.05] {
            let r = step(&mut m, &measurement(t0 + elapsed));
            assert_eq!(r.f_mod, Vector2::zeros(), "elapsed {elapsed}");
        }
    }
    assert_eq!(m.non_solved, 10);
    assert_eq!(m.soft_solved, 0);
}

#[test]
fn a_soft_solve_is_used_and_counted() {
    let mut m = recording(QpStatus::SoftSolved, false, false);
    let s = measurement(0.5);
    let r = step(&mut m, &s);
    assert!(!r.fallback);
    assert_eq!(r.faults, Faults::HARD_INFEASIBLE);
    assert!((r.f_mod - (Vector2::new(10.0, -4.0) - s.f_ext)).norm() < 1e-12);
    assert_eq!((m.non_solved, m.soft_solved), (1, 1));
}

#[test]
fn non_finite_measurements_skip_the_solve() {
    for bad in 0..5 {
        let mut m = recording(QpStatus::Solved, false, false);
        let mut s = measurement(0.5);
        match bad {
            0 => s.p[1] = f64::NAN,
            1 => s.pdot[0] = f64::INFINITY,
            2 => s.lambda_inv[(1, 0)] = f64::NAN,
            3 => s.xi[(0, 1)] = f64::NEG_INFINITY,
            _ => s.f_ext[1] = f64::NAN,
        }
        let r = step(&mut m, &s);
        assert_eq!(r.faults, Faults::NON_FINITE_INPUT, "case {bad}");
        assert!(r.fallback && r.status == QpStatus::InvalidInput);
        assert_eq!(r.f_mod, Vector2::zeros(), "no plan yet: nominal");
        assert!(m.qp.x0[0].is_nan(), "case {bad}: nothing loaded");
    }
}

#[test]
fn inside_the_safety_distance_is_flagged_and_planned() {
    let mut m = recording(QpStatus::Solved, false, false);
    let mut s = measurement(0.5);
    s.p = m.obstacles()[0].centre_at(s.t) + Vector2::new(0.05, 0.0);
    let r = step(&mut m, &s);
    assert_eq!(r.faults, Faults::INSIDE_SAFETY);
    assert!(close(r.h, 0.05 * 0.05 - 0.2 * 0.2));
    assert!(!r.fallback);
    assert_loaded_as_defined(&m, &s);
}

#[test]
fn a_frozen_reading_is_held_not_extrapolated() {
    let mut m = recording(QpStatus::Solved, false, false);
    with_history(&mut m, 0.4);
    let mut s = measurement(0.41);
    s.f_ext = Vector2::new(2.0, 1.0);
    let mut flagged = Vec::new();
    for tick in 0..5 {
        s.t = 0.41 + 0.01 * tick as f64;
        let r = step(&mut m, &s);
        flagged.push(r.faults.contains(Faults::STALE_FORCE));
    }
    // stale once unchanged for stale_force_ticks = 3 periods after its first reading
    assert_eq!(flagged, [false, false, false, true, true]);
    for j in 0..H {
        for i in 0..2 {
            assert!(
                close(m.qp.u_ref[j][i], m.predictor.latest()[i]),
                "u_ref[{j}]"
            );
        }
    }
    assert_eq!(m.predictor.latest(), s.f_ext);
}

#[test]
fn an_unusable_model_falls_back() {
    let mut m = recording(QpStatus::Solved, false, false);
    let mut s = measurement(0.5);
    s.lambda_inv = Matrix2::new(1e306, 0.0, 0.0, 1e306);
    let r = step(&mut m, &s);
    assert_eq!(r.faults, Faults::MODEL);
    assert!(r.fallback && r.status == QpStatus::InvalidInput);
    assert_eq!(r.f_mod, Vector2::zeros());
}

#[test]
fn an_obstacle_at_the_position_itself_gets_the_unused_row() {
    let mut m = recording(QpStatus::Solved, false, false);
    let mut s = measurement(0.5);
    s.p = m.obstacles()[0].centre_at(s.t);
    step(&mut m, &s);
    assert_eq!(m.qp.rows[0], [0.0; 4]);
    assert!((1..=H).all(|j| m.qp.rhs[j][0] == 1.0));
}

#[test]
fn the_boundary_of_the_safety_distance_is_safe() {
    let mut m = recording(QpStatus::Solved, false, false);
    assert!(m.update_obstacle(0, Obstacle::fixed(Vector2::zeros(), 0.25)));
    assert!(!m.update_obstacle(1, Obstacle::fixed(Vector2::zeros(), 0.25)));
    let mut s = measurement(0.5);
    s.p = Vector2::new(0.25, 0.0);
    let r = step(&mut m, &s);
    assert_eq!(r.h, 0.0);
    assert_eq!(r.faults, Faults::default(), "h = 0 is on the safe side");
}

#[test]
fn the_solve_time_is_reported_in_microseconds() {
    let mut m = recording(QpStatus::Solved, false, false);
    m.qp.spin_us = 300.0;
    let r = step(&mut m, &measurement(0.5));
    // a units check, not a timing bar: at least the spin, far below a second
    assert!(r.solve_us >= 300.0 && r.solve_us < 5e5, "{} us", r.solve_us);
}

//! A user's crate: two solvers from `pvi_solver!`, one from a spec file and
//! one written inline, with no build script.
#![no_std]

pvi_macros::pvi_solver!("specs/user_robot.toml");

pvi_macros::pvi_solver!(InlineRobot<horizon = 10, states = 6, inputs = 3> {
    cost.state = diag(1, 1, 1, 1, 1, 1),
    cost.input = diag(0.1, 0.1, 0.1),
    constraints.state_rows = 1,
});

// Input-rate rows inline (contract 1.3): |u_j - u_{j-1}| <= 0.5, the first
// change from `u_prev` at most 0.1.
pvi_macros::pvi_solver!(SlewRobot<horizon = 5, states = 2, inputs = 1> {
    cost.state = diag(1, 1),
    cost.input = diag(0.1),
    constraints.input_rate = [0.5],
    constraints.input_rate_first = [0.1],
});

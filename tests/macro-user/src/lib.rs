//! A user's crate: two solvers from `pvi_solver!`, one from a spec file and
//! one written inline, with no build script.
#![no_std]

pvi_macros::pvi_solver!("specs/user_robot.toml");

pvi_macros::pvi_solver!(InlineRobot<horizon = 10, states = 6, inputs = 3> {
    cost.state = diag(1, 1, 1, 1, 1, 1),
    cost.input = diag(0.1, 0.1, 0.1),
    constraints.state_rows = 1,
});

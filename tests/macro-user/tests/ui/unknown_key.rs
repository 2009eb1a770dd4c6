pvi_macros::pvi_solver!(Robot<horizon = 10, states = 6, inputs = 3> {
    state_weight = diag(1, 1, 1, 1, 1, 1),
    input_weight = diag(0.1, 0.1, 0.1),
    stiffness = 150,
});
fn main() {}

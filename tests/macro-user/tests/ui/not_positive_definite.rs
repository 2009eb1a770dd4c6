pvi_macros::pvi_solver!(Robot<horizon = 10, states = 2, inputs = 1> {
    state_weight = [[1, 2], [2, 1]],
    input_weight = diag(0.1),
});
fn main() {}

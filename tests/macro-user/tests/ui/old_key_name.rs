pvi_macros::pvi_solver!(Robot<horizon = 10, states = 2, inputs = 1> {
    state_weight = diag(1, 1),
    cost.input = diag(0.1),
});
fn main() {}

pvi_macros::pvi_solver!(Loop<horizon = 10, states = 2, inputs = 1> {
    state_weight = diag(1, 1),
    input_weight = diag(0.1),
});
fn main() {}

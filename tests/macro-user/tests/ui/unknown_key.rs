pvi_macros::pvi_solver!(Robot<horizon = 10, states = 6, inputs = 3> {
    cost.state = diag(1, 1, 1, 1, 1, 1),
    cost.input = diag(0.1, 0.1, 0.1),
    stiffness = 150,
});
fn main() {}

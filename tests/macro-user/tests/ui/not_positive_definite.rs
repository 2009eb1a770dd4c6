pvi_macros::pvi_solver!(Robot<horizon = 10, states = 2, inputs = 1> {
    cost.state = [[1, 2], [2, 1]],
    cost.input = diag(0.1),
});
fn main() {}

pvi_macros::pvi_solver!(Loop<horizon = 10, states = 2, inputs = 1> {
    cost.state = diag(1, 1),
    cost.input = diag(0.1),
});
fn main() {}

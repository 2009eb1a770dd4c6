pvi_macros::pvi_solver!("specs/no_such_spec.toml");
fn main() {}

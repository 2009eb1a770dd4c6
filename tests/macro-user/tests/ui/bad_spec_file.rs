// trybuild builds this from target/tests/trybuild/pvi-macro-user: the path
// climbs back to this folder's broken_spec.toml.
pvi_macros::pvi_solver!("../../../../tests/macro-user/tests/ui/broken_spec.toml");
fn main() {}

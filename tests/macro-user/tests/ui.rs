//! Compile errors that point at the mistake (trybuild; accept a deliberate
//! change of wording with TRYBUILD=overwrite).

#[test]
fn ui() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}

//! The workspace size that `check` and every generated header state is the
//! size of the generated `Solver`, for every spec of the project.

macro_rules! check {
    ($($spec:literal => $module:path),* $(,)?) => {{
        let mut checked = 0;
        $(
            let problem = pvi_codegen::load(concat!(env!("CARGO_MANIFEST_DIR"), "/generated/specs/", $spec))
                .expect("valid spec");
            let stated = pvi_codegen::generate(&problem).summary.workspace_bytes;
            let actual = {
                use $module as m;
                core::mem::size_of::<m::Solver>()
            };
            assert_eq!(stated, actual, "{}: the header states {stated} bytes, Solver has {actual}", $spec);
            checked += 1;
        )*
        checked
    }};
}

#[test]
fn stated_workspace_is_the_solvers_size() {
    use pvi_generated::test_specs;
    let checked = check!(
        "panda_pvi.toml" => pvi_generated::panda_pvi,
        "panda_one_step.toml" => pvi_generated::panda_one_step,
        "di2d.toml" => pvi_generated::di2d,
        "panda_pvi_soft.toml" => pvi_generated::panda_pvi_soft,
        "tests/bounded_rows.toml" => test_specs::bounded_rows,
        "tests/full_weights_terminal.toml" => test_specs::full_weights_terminal,
        "tests/time_varying_affine.toml" => test_specs::time_varying_affine,
        "tests/per_stage_bounded.toml" => test_specs::per_stage_bounded,
        "tests/soft_rows.toml" => test_specs::soft_rows,
        "tests/extreme_weights.toml" => test_specs::extreme_weights,
        "tests/looped_stagewise.toml" => test_specs::looped_stagewise,
        "tests/unrolled_stagewise.toml" => test_specs::unrolled_stagewise,
        "tests/looped_schur.toml" => test_specs::looped_schur,
        "tests/box_only.toml" => test_specs::box_only,
        "tests/rate_rows.toml" => test_specs::rate_rows,
        "tests/rate_only.toml" => test_specs::rate_only,
    );
    assert_eq!(checked, 16);
}

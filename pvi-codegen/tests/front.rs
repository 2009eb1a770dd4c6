//! The macro front end: the same module as the build-time generator, token
//! for token, and an error (never a panic) for bad input.

use proc_macro2::TokenStream;
use quote::{quote, ToTokens};

#[test]
fn macro_expansion_equals_the_generated_file() {
    let dir = env!("CARGO_MANIFEST_DIR");
    let spec = "../generated/specs/panda_pvi.toml";
    let expanded: syn::File = syn::parse2(pvi_codegen::front::expand(quote!(#spec), dir)).unwrap();
    let problem = pvi_codegen::load(format!("{dir}/{spec}")).unwrap();
    let file: syn::File = syn::parse_file(&pvi_codegen::generate(&problem).source).unwrap();
    assert_eq!(file.items.len(), 1);
    assert_eq!(expanded.items.len(), 2, "the module and the tracking item");
    // the same module: formatted alike, item by item (the file's comments
    // are not tokens; its doc comments and trailing commas are layout)
    let tracking = expanded.items[1].to_token_stream().to_string();
    let formatted = |item: syn::Item| {
        prettyplease::unparse(&syn::File {
            shebang: None,
            attrs: Vec::new(),
            items: vec![item],
        })
    };
    let (mut expanded, mut file) = (expanded, file);
    assert!(
        formatted(expanded.items.remove(0)) == formatted(file.items.remove(0)),
        "the macro's module differs from the generated file's"
    );
    assert!(tracking.contains("include_bytes"), "{tracking}");
}

#[test]
fn inline_form_lowers_to_the_same_problem() {
    let inline = pvi_codegen::front::expand(
        quote!(PandaPvi<horizon = 10, states = 6, inputs = 3> {
            cost.state = diag(1, 1, 1, 1, 1, 1),
            cost.input = diag(0.1, 0.1, 0.1),
            constraints.state_rows = 1,
            constraints.state_matrix = "shared",
            solver.max_iterations = 30,
            solver.tolerance = 1e-9,
            solver.infeasibility_radius = 1e3,
        }),
        ".",
    )
    .to_string();
    let dir = env!("CARGO_MANIFEST_DIR");
    let problem = pvi_codegen::load(format!("{dir}/../generated/specs/panda_pvi.toml")).unwrap();
    assert_eq!(
        inline,
        pvi_codegen::front::module_tokens(&problem).to_string()
    );
    assert!(!inline.contains(pvi_codegen::COMMENT_MARKER));
}

#[test]
fn bad_input_is_a_compile_error_not_a_panic() {
    let inputs: Vec<TokenStream> = vec![
        quote!(),
        quote!(123),
        quote!(Foo),
        quote!(Foo { x = }),
        quote!(Foo<horizon = 0, states = 1, inputs = 1> { cost.state = diag(1), cost.input = diag(1) }),
        quote!(Foo<horizon = 2, states = 1, inputs = 1> { cost.state = diag(x), cost.input = diag(1) }),
        quote!(Foo<horizon = 2, states = 1, inputs = 1> { cost.state = diag(-1), cost.input = [[1]] }),
        quote!("no/such/file.toml"),
    ];
    for input in inputs {
        let out = pvi_codegen::front::expand(input.clone(), ".").to_string();
        assert!(out.contains("compile_error"), "{input}: {out}");
    }
}

#[test]
fn inline_code_mode_reaches_the_generator() {
    let looped = pvi_codegen::front::expand(
        quote!(Tiny<horizon = 6, states = 2, inputs = 1> {
            cost.state = diag(1, 1),
            cost.input = diag(0.1),
            constraints.state_rows = 1,
            solver.ordering = "stagewise",
            solver.code = "looped",
        }),
        ".",
    )
    .to_string();
    assert!(looped.contains("for rep in 0"), "{looped}");
    let bad = pvi_codegen::front::expand(
        quote!(Tiny<horizon = 6, states = 2, inputs = 1> {
            cost.state = diag(1, 1),
            cost.input = diag(0.1),
            solver.code = "rolled",
        }),
        ".",
    )
    .to_string();
    assert!(bad.contains("compile_error"), "{bad}");
    assert!(
        bad.contains("`solver.code`") && bad.contains("rolled"),
        "{bad}"
    );
}

#[test]
fn inline_keys_are_the_spec_files_key_paths_and_old_names_get_a_hint() {
    let expand = |body: TokenStream| {
        pvi_codegen::front::expand(
            quote!(Tiny<horizon = 2, states = 1, inputs = 1> { #body }),
            ".",
        )
        .to_string()
    };
    let good = expand(quote!(
        cost.state = diag(1),
        cost.input = diag(1),
        dynamics.affine = true
    ));
    assert!(!good.contains("compile_error"), "{good}");
    assert!(good.contains("pub mod tiny"), "{good}");
    for (old, new) in [
        (quote!(state_weight = diag(1)), "cost.state"),
        (quote!(input_weight = diag(1)), "cost.input"),
        (quote!(terminal_weight = diag(1)), "cost.terminal"),
        (quote!(state_rows = 1), "constraints.state_rows"),
        (quote!(tolerance = 1e-8), "solver.tolerance"),
        (quote!(affine = true), "dynamics.affine"),
    ] {
        let out = expand(quote!(cost.state = diag(1), cost.input = diag(1), #old));
        assert!(out.contains(&format!("is spelled `{new}`")), "{old}: {out}");
    }
    let unknown = expand(quote!(
        cost.state = diag(1),
        cost.input = diag(1),
        cost.stiffness = 1
    ));
    assert!(
        unknown.contains("unknown key `cost.stiffness`"),
        "{unknown}"
    );
    // a spec problem names the key path written
    let wrong = expand(quote!(cost.state = diag(1, 2), cost.input = diag(1)));
    assert!(
        wrong.contains("`cost.state`: expected 1 numbers, found 2"),
        "{wrong}"
    );
}

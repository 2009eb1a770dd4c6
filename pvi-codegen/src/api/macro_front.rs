//! The proc-macro front end (`pvi_macros::pvi_solver!`), kept here so that
//! the macro crate is one screen: parse, call [`expand`], done.
//!
//! Two forms lower to the same [`Problem`] through the same checks as a spec
//! file:
//!
//! ```text
//! pvi_solver!("specs/panda_pvi.toml")                       // relative to CARGO_MANIFEST_DIR
//! pvi_solver!(PandaPvi<horizon = 10, states = 6, inputs = 3> {
//!     cost.state = diag(1, 1, 1, 1, 1, 1),
//!     cost.input = diag(0.1, 0.1, 0.1),
//!     constraints.state_rows = 1,
//! })
//! ```
//!
//! Inline keys are the spec file's key paths (`cost.state` is `[cost] state`),
//! one spelling for both forms; the names of the first inline form
//! (`state_weight`, ...) are refused with the path to write instead. The
//! inline form is written out as spec text, one key per line, so every
//! diagnostic of the check pass maps back to the span of its key.
//!
//! *Semver exempt*: an implementation detail of `pvi-macros`.

use crate::Problem;
use proc_macro2::{Span, TokenStream};
use quote::quote;
use syn::ext::IdentExt;
use syn::parse::{Parse, ParseStream};
use syn::punctuated::Punctuated;
use syn::{Expr, Ident, LitStr, Token};

/// The module for a macro input, or `compile_error!`s pointing at the mistakes.
pub fn expand(input: TokenStream, manifest_dir: &str) -> TokenStream {
    match expand_inner(input, manifest_dir) {
        Ok(tokens) => tokens,
        Err(e) => e.to_compile_error(),
    }
}

/// The generated module's tokens: the file the build-time generator writes,
/// comments dropped, without rendering it.
pub fn module_tokens(problem: &Problem) -> TokenStream {
    let (tokens, _) = crate::pipeline::emit_module(problem);
    crate::render::without_comments(&tokens)
}

fn expand_inner(input: TokenStream, manifest_dir: &str) -> syn::Result<TokenStream> {
    if let Ok(path) = syn::parse2::<LitStr>(input.clone()) {
        return expand_file(&path, manifest_dir);
    }
    let inline: Inline = syn::parse2(input)?;
    let problem = inline.problem()?;
    Ok(module_tokens(&problem))
}

fn expand_file(lit: &LitStr, manifest_dir: &str) -> syn::Result<TokenStream> {
    let path = std::path::Path::new(manifest_dir).join(lit.value());
    let text = std::fs::read_to_string(&path).map_err(|e| {
        syn::Error::new(
            lit.span(),
            format!("cannot read spec {}: {e}", path.display()),
        )
    })?;
    let problem = crate::parse_spec(&text, &lit.value())
        .map_err(|e| syn::Error::new(lit.span(), e.to_string()))?;
    let module = module_tokens(&problem);
    let tracked = path.display().to_string();
    // Rebuilds follow the spec: include_bytes! makes cargo track the file.
    Ok(quote! {
        #module
        const _: &[u8] = include_bytes!(#tracked);
    })
}

/// `key = value` or `section.key = value` in the inline form.
struct Entry {
    section: Option<Ident>,
    key: Ident,
    value: Expr,
}

impl Entry {
    /// The key path as the spec file's diagnostics spell it (`cost.state`).
    fn path(&self) -> String {
        match &self.section {
            Some(s) => format!("{s}.{}", self.key),
            None => self.key.to_string(),
        }
    }

    /// The span of the whole key path.
    fn span(&self) -> Span {
        let first = self.section.as_ref().unwrap_or(&self.key).span();
        first.join(self.key.span()).unwrap_or(first)
    }
}

impl Parse for Entry {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let first = Ident::parse_any(input)?;
        let (section, key) = if input.peek(Token![.]) {
            input.parse::<Token![.]>()?;
            (Some(first), Ident::parse_any(input)?)
        } else {
            (None, first)
        };
        input.parse::<Token![=]>()?;
        let value: Expr = input.parse()?;
        Ok(Entry {
            section,
            key,
            value,
        })
    }
}

/// `Name<header entries> { body entries }`.
struct Inline {
    name: Ident,
    header: Vec<Entry>,
    body: Vec<Entry>,
}

impl Parse for Inline {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let name: Ident = input.parse()?;
        let mut header = Vec::new();
        if input.peek(Token![<]) {
            input.parse::<Token![<]>()?;
            while !input.peek(Token![>]) {
                let key: Ident = input.parse()?;
                input.parse::<Token![=]>()?;
                let lit: syn::Lit = input.parse()?;
                header.push(Entry {
                    section: None,
                    key,
                    value: Expr::Lit(syn::ExprLit { attrs: vec![], lit }),
                });
                if !input.peek(Token![>]) {
                    input.parse::<Token![,]>()?;
                }
            }
            input.parse::<Token![>]>()?;
        }
        let content;
        syn::braced!(content in input);
        let body = Punctuated::<Entry, Token![,]>::parse_terminated(&content)?
            .into_iter()
            .collect();
        Ok(Inline { name, header, body })
    }
}

/// The spec's keys: (TOML section, TOML key); "" is the top level.
const KEYS: &[(&str, &str)] = &[
    ("", "horizon"),
    ("", "states"),
    ("", "inputs"),
    ("cost", "state"),
    ("cost", "input"),
    ("cost", "terminal"),
    ("dynamics", "time_varying"),
    ("dynamics", "affine"),
    ("constraints", "state_rows"),
    ("constraints", "state_matrix"),
    ("constraints", "input_lower"),
    ("constraints", "input_upper"),
    ("constraints", "soft_penalty"),
    ("constraints", "soft_quadratic"),
    ("constraints", "input_rate"),
    ("constraints", "input_rate_first"),
    ("solver", "max_iterations"),
    ("solver", "tolerance"),
    ("solver", "refinement_steps"),
    ("solver", "regularisation"),
    ("solver", "infeasibility_radius"),
    ("solver", "ordering"),
    ("solver", "code"),
];

/// The key path of a name the first inline form used, for the hint.
fn renamed(old: &str) -> Option<String> {
    let new = match old {
        "state_weight" => "cost.state",
        "input_weight" => "cost.input",
        "terminal_weight" => "cost.terminal",
        _ => {
            return KEYS
                .iter()
                .find(|(s, k)| !s.is_empty() && *k == old)
                .map(|(s, k)| format!("{s}.{k}"))
        }
    };
    Some(new.to_owned())
}

fn key_path(section: &str, key: &str) -> String {
    if section.is_empty() {
        key.to_owned()
    } else {
        format!("{section}.{key}")
    }
}

/// CamelCase to snake_case (`PandaPvi` -> `panda_pvi`); snake_case is kept.
fn snake(name: &str) -> String {
    let mut out = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_ascii_uppercase() {
            if i > 0 {
                out.push('_');
            }
            out.push(c.to_ascii_lowercase());
        } else {
            out.push(c);
        }
    }
    out
}

/// A TOML value from an inline value: numbers, `-x`, `true`/`false`,
/// strings, `[..]` lists (nested for matrices) and `diag(..)`.
fn toml_value(e: &Expr) -> Result<String, syn::Error> {
    let bad = || {
        syn::Error::new_spanned(
            e,
            "expected a number, a string, true/false, [..] or diag(..)",
        )
    };
    match e {
        Expr::Lit(l) => match &l.lit {
            syn::Lit::Int(i) => Ok(i.base10_digits().to_owned()),
            syn::Lit::Float(f) => Ok(f.base10_digits().to_owned()),
            syn::Lit::Bool(b) => Ok(b.value.to_string()),
            syn::Lit::Str(s) => Ok(format!("{:?}", s.value())),
            _ => Err(bad()),
        },
        Expr::Unary(u) if matches!(u.op, syn::UnOp::Neg(_)) => match &*u.expr {
            Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Int(_) | syn::Lit::Float(_),
                ..
            }) => Ok(format!("-{}", toml_value(&u.expr)?)),
            _ => Err(bad()),
        },
        Expr::Array(a) => Ok(format!(
            "[{}]",
            a.elems
                .iter()
                .map(toml_value)
                .collect::<Result<Vec<_>, _>>()?
                .join(", ")
        )),
        Expr::Call(c) if matches!(&*c.func, Expr::Path(p) if p.path.is_ident("diag")) => {
            Ok(format!(
                "[{}]",
                c.args
                    .iter()
                    .map(toml_value)
                    .collect::<Result<Vec<_>, _>>()?
                    .join(", ")
            ))
        }
        Expr::Path(p) if p.path.is_ident("true") || p.path.is_ident("false") => {
            Ok(quote!(#p).to_string())
        }
        Expr::Group(g) => toml_value(&g.expr),
        _ => Err(bad()),
    }
}

impl Inline {
    /// Writes the spec text (remembering which line holds which key) and runs
    /// the file front end's checks on it.
    fn problem(&self) -> syn::Result<Problem> {
        let mut sections: Vec<(&str, Vec<(&Entry, &str)>)> = vec![
            ("", vec![]),
            ("cost", vec![]),
            ("dynamics", vec![]),
            ("constraints", vec![]),
            ("solver", vec![]),
        ];
        let mut errors: Option<syn::Error> = None;
        let mut push_err = |e: syn::Error| match &mut errors {
            Some(all) => all.combine(e),
            None => errors = Some(e),
        };
        for entry in self.header.iter().chain(&self.body) {
            let path = entry.path();
            match KEYS.iter().find(|(s, k)| key_path(s, k) == path) {
                Some((section, toml_key)) => {
                    let slot = sections
                        .iter_mut()
                        .find(|(s, _)| s == section)
                        .expect("known section");
                    slot.1.push((entry, toml_key));
                }
                None => {
                    let message = match renamed(&path) {
                        Some(new) => {
                            format!("`{path}` is spelled `{new}`, the spec file's key path")
                        }
                        None => {
                            let known: Vec<String> =
                                KEYS.iter().map(|(s, k)| key_path(s, k)).collect();
                            format!("unknown key `{path}`; expected one of {}", known.join(", "))
                        }
                    };
                    push_err(syn::Error::new(entry.span(), message));
                }
            }
        }
        let name = snake(&self.name.to_string());
        let mut text = format!("name = {name:?}\n");
        let mut lines: Vec<Span> = vec![self.name.span()];
        for (section, entries) in &sections {
            if entries.is_empty() {
                continue;
            }
            if !section.is_empty() {
                text.push_str(&format!("[{section}]\n"));
                lines.push(Span::call_site());
            }
            for (entry, toml_key) in entries {
                match toml_value(&entry.value) {
                    Ok(v) => {
                        text.push_str(&format!("{toml_key} = {v}\n"));
                        lines.push(entry.span());
                    }
                    Err(e) => push_err(e),
                }
            }
        }
        if let Some(e) = errors {
            return Err(e);
        }
        crate::parse_spec(&text, &self.name.to_string()).map_err(|errs| {
            let mut all: Option<syn::Error> = None;
            for d in &errs.diagnostics {
                let span = d
                    .line
                    .and_then(|l| lines.get(l - 1))
                    .copied()
                    .unwrap_or_else(Span::call_site);
                // the diagnostic's key is the inline key path itself
                let e = syn::Error::new(span, format!("`{}`: {}", d.key, d.message));
                match &mut all {
                    Some(a) => a.combine(e),
                    None => all = Some(e),
                }
            }
            all.unwrap_or_else(|| syn::Error::new(Span::call_site(), errs.to_string()))
        })
    }
}

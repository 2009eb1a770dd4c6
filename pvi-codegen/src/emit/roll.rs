//! Loop rolling: consecutive stage bodies that differ only in their array
//! indices, each index moving by a constant stride from one stage to the
//! next, become one `for` loop over the stages with the body written once.
//!
//! The emitter produces the factorisation, the solves and the KKT product as
//! straight-line code, one chunk per stage. On a time-invariant spec the
//! interior stages are the same computation shifted along the arrays, so
//! `for rep in 0..R { body(v0 + stride * rep) }` performs exactly the
//! operations of the unrolled chunks, in the same order: the rolled solver
//! gives bit-identical results with a fraction of the code (see the tests).
//!
//! Chunks are compared token by token. Integer literals are the only tokens
//! allowed to differ (every integer the emitter writes inside a chunk is an
//! index); layout comments are ignored and dropped from rolled bodies.

use crate::render::COMMENT_MARKER;
use proc_macro2::{Delimiter, Group, Literal, TokenStream, TokenTree};
use quote::quote;

/// Runs shorter than this stay unrolled: a loop over two stages saves little.
const MIN_RUN: usize = 3;

/// A chunk flattened for comparison: its non-integer tokens as text and its
/// integer literals, in order.
struct Shape {
    text: Vec<String>,
    ints: Vec<u64>,
}

fn flatten(ts: &TokenStream, s: &mut Shape) {
    for tt in ts.clone() {
        match tt {
            TokenTree::Group(g) => {
                let (open, close) = match g.delimiter() {
                    Delimiter::Parenthesis => ("(", ")"),
                    Delimiter::Bracket => ("[", "]"),
                    Delimiter::Brace => ("{", "}"),
                    Delimiter::None => ("", ""),
                };
                s.text.push(open.into());
                flatten(&g.stream(), s);
                s.text.push(close.into());
            }
            TokenTree::Literal(l) => match integer(&l) {
                Some(v) => {
                    s.text.push("#".into());
                    s.ints.push(v);
                }
                None => s.text.push(l.to_string()),
            },
            TokenTree::Ident(i) => s.text.push(i.to_string()),
            TokenTree::Punct(p) => s.text.push(p.as_char().into()),
        }
    }
}

/// The value of an unsuffixed integer literal.
fn integer(l: &Literal) -> Option<u64> {
    let text = l.to_string();
    if !text.is_empty() && text.bytes().all(|b| b.is_ascii_digit()) {
        text.parse().ok()
    } else {
        None
    }
}

/// The chunk without its top-level layout comments (`__pvi_comment!("..");`).
fn strip_comments(ts: &TokenStream) -> TokenStream {
    let tokens: Vec<TokenTree> = ts.clone().into_iter().collect();
    let mut out = TokenStream::new();
    let mut i = 0;
    while i < tokens.len() {
        if let TokenTree::Ident(id) = &tokens[i] {
            if id == COMMENT_MARKER {
                // the statement `marker ! ( "text" ) ;`: four tokens
                i += 4;
                continue;
            }
        }
        out.extend(std::iter::once(tokens[i].clone()));
        i += 1;
    }
    out
}

/// The chunk's tokens with the k-th integer literal replaced by `with(k)`,
/// in parentheses unless it is the whole of an index (`v[3]`).
fn substitute(
    ts: &TokenStream,
    next: &mut usize,
    with: &dyn Fn(usize) -> TokenStream,
) -> TokenStream {
    let mut out = TokenStream::new();
    for tt in ts.clone() {
        match tt {
            TokenTree::Group(g) => {
                let items: Vec<TokenTree> = g.stream().into_iter().collect();
                let stream = match items.as_slice() {
                    [TokenTree::Literal(l)]
                        if g.delimiter() == Delimiter::Bracket && integer(l).is_some() =>
                    {
                        *next += 1;
                        with(*next - 1)
                    }
                    _ => substitute(&g.stream(), next, with),
                };
                let mut inner = Group::new(g.delimiter(), stream);
                inner.set_span(g.span());
                out.extend(std::iter::once(TokenTree::Group(inner)));
            }
            TokenTree::Literal(l) if integer(&l).is_some() => {
                let e = with(*next);
                if e.clone().into_iter().count() == 1 {
                    out.extend(e);
                } else {
                    out.extend(quote!((#e)));
                }
                *next += 1;
            }
            other => out.extend(std::iter::once(other)),
        }
    }
    out
}

/// The chunks in order, runs of at least `MIN_RUN` congruent stages rolled
/// into loops. Returns the code and the number of loops made.
pub fn roll(chunks: &[TokenStream]) -> (TokenStream, usize) {
    let bodies: Vec<TokenStream> = chunks.iter().map(strip_comments).collect();
    let shapes: Vec<Shape> = bodies
        .iter()
        .map(|b| {
            let mut s = Shape {
                text: Vec::new(),
                ints: Vec::new(),
            };
            flatten(b, &mut s);
            s
        })
        .collect();
    let mut out = TokenStream::new();
    let mut loops = 0;
    let mut i = 0;
    while i < chunks.len() {
        let run = run_length(&shapes, i);
        if run < MIN_RUN {
            out.extend(chunks[i].clone());
            i += 1;
            continue;
        }
        let (first, second) = (&shapes[i].ints, &shapes[i + 1].ints);
        let count = crate::emit::expr::ix(run);
        let with = |k: usize| -> TokenStream {
            let (v0, v1) = (first[k], second[k]);
            let base = crate::emit::expr::ix(v0 as usize);
            if v1 == v0 {
                quote!(#base)
            } else if v1 > v0 {
                let stride = crate::emit::expr::ix((v1 - v0) as usize);
                if v1 - v0 == 1 {
                    quote!(#base + rep)
                } else {
                    quote!(#base + #stride * rep)
                }
            } else {
                let stride = crate::emit::expr::ix((v0 - v1) as usize);
                quote!(#base - #stride * rep)
            }
        };
        let body = substitute(&bodies[i], &mut 0, &with);
        let note = format!("{run} stages with one body: indices move by a fixed stride per stage");
        let marker = proc_macro2::Ident::new(COMMENT_MARKER, proc_macro2::Span::call_site());
        out.extend(quote! {
            #marker!(#note);
            for rep in 0..#count { #body }
        });
        loops += 1;
        i += run;
    }
    (out, loops)
}

/// How many chunks from `i` on share chunk i's shape with every integer in
/// arithmetic progression (1 when chunk i starts no run).
fn run_length(shapes: &[Shape], i: usize) -> usize {
    let base = &shapes[i];
    let mut run = 1;
    while i + run < shapes.len() {
        let s = &shapes[i + run];
        if s.text != base.text || s.ints.len() != base.ints.len() {
            break;
        }
        let on_progression = if run == 1 {
            true
        } else {
            let step = &shapes[i + 1].ints;
            base.ints
                .iter()
                .zip(step)
                .zip(&s.ints)
                .all(|((&v0, &v1), &v)| {
                    let stride = v1 as i128 - v0 as i128;
                    v as i128 == v0 as i128 + stride * run as i128
                })
        };
        if !on_progression {
            break;
        }
        run += 1;
    }
    run
}

/// Emitted statements grouped into one chunk per run of the same stage key,
/// concatenated or rolled into loops over the stages ([`roll`]).
#[derive(Default)]
pub(crate) struct StageChunks {
    chunks: Vec<TokenStream>,
    key: Option<usize>,
}

impl StageChunks {
    pub(crate) fn push(&mut self, key: usize, code: TokenStream) {
        if self.key != Some(key) {
            self.chunks.push(TokenStream::new());
            self.key = Some(key);
        }
        self.chunks.last_mut().expect("pushed").extend(code);
    }

    pub(crate) fn finish(self, looped: bool) -> TokenStream {
        if looped {
            roll(&self.chunks).0
        } else {
            self.chunks.into_iter().collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chunk(k: usize) -> TokenStream {
        let (a, b, c) = (
            crate::emit::expr::ix(10 + 6 * k),
            crate::emit::expr::ix(40 - 2 * k),
            crate::emit::expr::ix(3),
        );
        let note = format!("stage {k}");
        quote! {
            __pvi_comment!(#note);
            { let t1 = l[#a] * d[#c]; y[#b] = b[#a] - t1 * 0.5; }
        }
    }

    #[test]
    fn rolls_a_progression_and_keeps_the_rest() {
        let mut chunks: Vec<TokenStream> = (0..5).map(chunk).collect();
        chunks.push(quote!(out[7] = v[1];));
        let (code, loops) = roll(&chunks);
        assert_eq!(loops, 1);
        let text = code.to_string();
        assert!(text.contains("for rep in 0 .. 5"), "{text}");
        assert!(text.contains("[10 + 6 * rep]"), "{text}");
        assert!(text.contains("[40 - 2 * rep]"), "{text}");
        assert!(text.contains("d [3]"), "{text}");
        assert!(text.contains("out [7] = v [1]"), "{text}");
        assert!(
            !text.contains("stage 1"),
            "per-stage comments are dropped: {text}"
        );
    }

    #[test]
    fn broken_progressions_and_short_runs_stay_unrolled() {
        let chunks = vec![chunk(0), chunk(1), chunk(3), chunk(4)];
        let (code, loops) = roll(&chunks);
        assert_eq!(loops, 0);
        assert!(code.to_string().contains("stage 3"));
        // different shapes never roll
        let chunks = vec![
            quote!(a[1] = 0.0;),
            quote!(a[2] = 1.0;),
            quote!(a[3] = 0.0;),
        ];
        assert_eq!(roll(&chunks).1, 0);
    }
}

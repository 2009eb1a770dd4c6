//! Generation-time arithmetic: sums of monomials whose constant parts are
//! folded, so that multiplications by structural zeros and ones disappear
//! from the emitted code and constant-only entries are computed here.

use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// `coef * f_1 * f_2 * ...` where each `f_i` is a runtime expression.
#[derive(Clone, Debug)]
pub struct Mono {
    pub coef: f64,
    pub factors: Vec<TokenStream>,
}

impl Mono {
    pub fn constant(coef: f64) -> Mono {
        Mono {
            coef,
            factors: Vec::new(),
        }
    }

    /// A runtime value with coefficient `coef` (1 or -1 for a plain reference).
    pub fn atom(coef: f64, value: TokenStream) -> Mono {
        Mono {
            coef,
            factors: vec![value],
        }
    }

    pub fn value(&self) -> Option<f64> {
        self.factors.is_empty().then_some(self.coef)
    }

    pub fn mul(&self, other: &Mono) -> Mono {
        let mut factors = self.factors.clone();
        factors.extend(other.factors.iter().cloned());
        Mono {
            coef: self.coef * other.coef,
            factors,
        }
    }

    /// Runtime multiplications this monomial costs.
    pub fn mults(&self) -> usize {
        let k = self.factors.len();
        k.saturating_sub(1) + usize::from(k > 0 && self.coef.abs() != 1.0)
    }
}

/// A sum of monomials with the constants folded into one.
#[derive(Clone, Debug, Default)]
pub struct Sum {
    constant: f64,
    terms: Vec<Mono>,
}

impl Sum {
    pub fn from(m: Mono) -> Sum {
        let mut s = Sum::default();
        s.add(m);
        s
    }

    pub fn add(&mut self, m: Mono) {
        if m.coef == 0.0 {
            return;
        }
        match m.value() {
            Some(c) => self.constant += c,
            None => self.terms.push(m),
        }
    }

    pub fn sub(&mut self, m: Mono) {
        self.add(Mono {
            coef: -m.coef,
            factors: m.factors,
        });
    }

    /// Adds every term of `other`, its constant included.
    pub fn add_sum(&mut self, other: &Sum) {
        self.constant += other.constant;
        self.terms.extend(other.terms.iter().cloned());
    }

    /// The folded value, when nothing runtime is left.
    pub fn value(&self) -> Option<f64> {
        self.terms.is_empty().then_some(self.constant)
    }

    /// Runtime flops (adds and multiplications).
    pub fn flops(&self) -> usize {
        let adds = (self.terms.len() + usize::from(self.constant != 0.0)).saturating_sub(1);
        adds + self.terms.iter().map(Mono::mults).sum::<usize>()
    }

    /// Tokens that can stand as a factor of a product (parenthesised if a sum).
    pub fn to_factor_tokens(&self) -> TokenStream {
        let t = self.to_tokens();
        if self.terms.len() + usize::from(self.constant != 0.0) > 1 {
            quote!((#t))
        } else {
            t
        }
    }

    pub fn to_tokens(&self) -> TokenStream {
        let mut out = TokenStream::new();
        let mut first = true;
        if self.constant != 0.0 || self.terms.is_empty() {
            out.extend(lit(self.constant));
            first = false;
        }
        for t in &self.terms {
            let negative = t.coef < 0.0;
            let magnitude = t.coef.abs();
            let mut body = TokenStream::new();
            if magnitude != 1.0 {
                body.extend(lit(magnitude));
            }
            for f in &t.factors {
                if !body.is_empty() {
                    body.extend(quote!(*));
                }
                body.extend(f.clone());
            }
            match (first, negative) {
                (true, false) => out.extend(body),
                (true, true) => out.extend(quote!(-#body)),
                (false, false) => out.extend(quote!(+ #body)),
                (false, true) => out.extend(quote!(- #body)),
            }
            first = false;
        }
        out
    }
}

/// An index literal without the `usize` suffix.
pub fn ix(i: usize) -> proc_macro2::Literal {
    Literal::usize_unsuffixed(i)
}

/// An `f64` literal; negative values parenthesised so they can stand anywhere.
pub fn lit(v: f64) -> TokenStream {
    let l = Literal::f64_unsuffixed(v.abs());
    if v.is_sign_negative() && v != 0.0 {
        quote!((-#l))
    } else {
        quote!(#l)
    }
}

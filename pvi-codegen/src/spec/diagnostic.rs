//! Diagnostics: every problem found in a spec, each naming its key and line.

use std::fmt;

/// One problem in a spec.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// The key, dotted from the top of the file: `cost.state`, `constraints.input_lower[2]`.
    pub key: String,
    /// 1-based line in the spec file, when the spec came from a file.
    pub line: Option<usize>,
    /// Byte range in the source, for front ends that point at it.
    pub span: Option<std::ops::Range<usize>>,
    /// What is wrong, and what would be right.
    pub message: String,
}

/// All problems found in one spec, in source order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpecErrors {
    /// Where the spec came from (a path, or `<inline>`), used as the message prefix.
    pub origin: String,
    /// Every problem found, in the order of the file.
    pub diagnostics: Vec<Diagnostic>,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "line {line}: `{}`: {}", self.key, self.message),
            None => write!(f, "`{}`: {}", self.key, self.message),
        }
    }
}

impl fmt::Display for SpecErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let count = self.diagnostics.len();
        let plural = if count == 1 { "" } else { "s" };
        write!(f, "{}: {count} problem{plural} in spec", self.origin)?;
        for d in &self.diagnostics {
            write!(f, "\n  {}: {d}", self.origin)?;
        }
        Ok(())
    }
}

impl std::error::Error for SpecErrors {}

/// Collects diagnostics during one pass (cf. serde_derive's `Ctxt`).
#[derive(Default)]
pub(crate) struct Report {
    pub(crate) diagnostics: Vec<Diagnostic>,
    source: Option<String>,
}

impl Report {
    pub(crate) fn new(source: Option<&str>) -> Self {
        Report {
            diagnostics: Vec::new(),
            source: source.map(str::to_owned),
        }
    }

    /// 1-based line of a byte offset in the source.
    pub(crate) fn line_of(&self, offset: usize) -> Option<usize> {
        self.source
            .as_ref()
            .map(|s| s[..offset.min(s.len())].matches('\n').count() + 1)
    }

    pub(crate) fn error(
        &mut self,
        key: impl Into<String>,
        span: Option<std::ops::Range<usize>>,
        message: impl Into<String>,
    ) {
        let line = span.as_ref().and_then(|s| self.line_of(s.start));
        self.diagnostics.push(Diagnostic {
            key: key.into(),
            line,
            span,
            message: message.into(),
        });
    }
}

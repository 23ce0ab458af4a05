//! Spec errors: what is wrong, where in which file, what was expected, and how to fix it.
//!
//! Rendered three ways: by miette with the YAML line and a caret (people), as JSON (tools), and
//! as GitHub Actions `::error` annotations (CI).

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use miette::{Diagnostic, GraphicalReportHandler, GraphicalTheme, LabeledSpan, NamedSource};
use serde::Serialize;

use super::source_map::{Place, SourceMap};

/// The kind of a spec error; its code is stable (`cylrun::dsl::<code>`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorKind {
    /// A file could not be read.
    MissingFile,
    /// Not YAML.
    Syntax,
    /// The document does not match the JSON Schema.
    Schema,
    /// The document does not match the serde types.
    Type,
    /// `.inf` or `.nan` where a number is expected.
    NonFinite,
    /// A direction of zero length.
    ZeroAxis,
    /// Inner diameter not smaller than the outer one.
    DiameterOrder,
    /// A length, count or weight that must be positive is not.
    NonPositive,
    /// Standoff bounds out of order.
    StandoffOrder,
    /// A value outside its allowed range.
    OutOfRange,
    /// A joint vector of the wrong length.
    JointCount,
    /// A joint value outside the joint's limits.
    JointLimit,
    /// A name that refers to nothing.
    UnknownName,
    /// A name used twice.
    Duplicate,
    /// A robot description cylrun cannot use.
    Robot,
}

impl ErrorKind {
    /// The stable code.
    pub fn code(self) -> &'static str {
        match self {
            Self::MissingFile => "missing_file",
            Self::Syntax => "syntax",
            Self::Schema => "schema",
            Self::Type => "type",
            Self::NonFinite => "non_finite",
            Self::ZeroAxis => "zero_axis",
            Self::DiameterOrder => "diameter_order",
            Self::NonPositive => "non_positive",
            Self::StandoffOrder => "standoff_order",
            Self::OutOfRange => "out_of_range",
            Self::JointCount => "joint_count",
            Self::JointLimit => "joint_limit",
            Self::UnknownName => "unknown_name",
            Self::Duplicate => "duplicate",
            Self::Robot => "robot",
        }
    }
}

/// One loaded source file, shared by the errors that point into it.
#[derive(Clone, Debug)]
pub struct SourceFile {
    /// The path as the user gave it (or as it was resolved).
    pub path: PathBuf,
    /// The text.
    pub text: Arc<String>,
    /// Its source map.
    pub map: Arc<SourceMap>,
}

/// A spec error with its place.
#[derive(Clone, Debug, Serialize)]
pub struct SpecError {
    /// What kind of error.
    pub kind: ErrorKind,
    /// File the error is in.
    pub file: PathBuf,
    /// JSON pointer of the offending node (empty for the whole document).
    pub pointer: String,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// 1-based column, when known.
    pub column: Option<usize>,
    /// What is wrong.
    pub message: String,
    /// What was expected, shown under the caret.
    pub expected: String,
    /// How to fix it, when there is something useful to say.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub help: Option<String>,
    #[serde(skip)]
    source: Option<NamedSource<Arc<String>>>,
    #[serde(skip)]
    bytes: Option<(usize, usize)>,
}

/// Where an error points: at a node's value or at its key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// The node's value.
    Value,
    /// The mapping key naming the node.
    Key,
}

impl SpecError {
    /// An error at a node of a loaded file.
    pub fn at(
        kind: ErrorKind,
        file: &SourceFile,
        pointer: &str,
        anchor: Anchor,
        message: impl Into<String>,
        expected: impl Into<String>,
    ) -> Self {
        let place = match anchor {
            Anchor::Value => file.map.value(pointer),
            Anchor::Key => file.map.key(pointer),
        };
        Self::at_place(kind, file, pointer, place.cloned(), message, expected)
    }

    /// An error at a known place of a loaded file.
    pub fn at_place(
        kind: ErrorKind,
        file: &SourceFile,
        pointer: &str,
        place: Option<Place>,
        message: impl Into<String>,
        expected: impl Into<String>,
    ) -> Self {
        let name = file.path.display().to_string();
        Self {
            kind,
            file: file.path.clone(),
            pointer: pointer.to_owned(),
            line: place.as_ref().map(|p| p.line),
            column: place.as_ref().map(|p| p.column),
            message: message.into(),
            expected: expected.into(),
            help: None,
            source: Some(NamedSource::new(name, file.text.clone()).with_language("yaml")),
            bytes: place.map(|p| (p.bytes.start, p.bytes.len())),
        }
    }

    /// An error about a whole file that has no text to show (e.g. it does not exist).
    pub fn file(kind: ErrorKind, path: &Path, message: impl Into<String>) -> Self {
        Self {
            kind,
            file: path.to_owned(),
            pointer: String::new(),
            line: None,
            column: None,
            message: message.into(),
            expected: String::new(),
            help: None,
            source: None,
            bytes: None,
        }
    }

    /// Adds a hint.
    #[must_use]
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// `file:line:col` (or just the file).
    pub fn location(&self) -> String {
        match (self.line, self.column) {
            (Some(l), Some(c)) => format!("{}:{l}:{c}", self.file.display()),
            _ => self.file.display().to_string(),
        }
    }
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.location(), self.message)
    }
}

impl std::error::Error for SpecError {}

impl Diagnostic for SpecError {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(format!("cylrun::dsl::{}", self.kind.code())))
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display + 'a>)
    }

    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        self.source.as_ref().map(|s| s as &dyn miette::SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let (start, len) = self.bytes?;
        let label = (!self.expected.is_empty()).then(|| self.expected.clone());
        Some(Box::new(std::iter::once(LabeledSpan::new(
            label, start, len,
        ))))
    }
}

/// Renders errors for people; `color` selects ANSI colours.
pub fn render_human(errors: &[SpecError], color: bool) -> String {
    let theme = if color {
        GraphicalTheme::unicode()
    } else {
        GraphicalTheme::unicode_nocolor()
    };
    let handler = GraphicalReportHandler::new_themed(theme)
        .with_width(100)
        .with_links(false);
    let mut out = String::new();
    for error in errors {
        let mut one = String::new();
        if handler.render_report(&mut one, error).is_err() {
            one = format!("{error}\n");
        }
        // miette shows the snippet's place; keep `file:line:col` on the first line as well.
        out.push_str(&format!("{}\n{one}", error.location()));
    }
    out
}

/// Renders errors as a JSON array.
pub fn render_json(errors: &[SpecError]) -> String {
    serde_json::to_string_pretty(errors).unwrap_or_else(|_| "[]".to_owned())
}

/// Renders errors as GitHub Actions annotations, one per line.
pub fn render_github(errors: &[SpecError]) -> String {
    let escape = |s: &str| {
        s.replace('%', "%25")
            .replace('\r', "%0D")
            .replace('\n', "%0A")
    };
    let escape_property = |s: &str| escape(s).replace(':', "%3A").replace(',', "%2C");
    let mut out = String::new();
    for e in errors {
        let mut props = format!("file={}", escape_property(&e.file.display().to_string()));
        if let (Some(l), Some(c)) = (e.line, e.column) {
            props.push_str(&format!(",line={l},col={c}"));
        }
        props.push_str(&format!(",title=cylrun::dsl::{}", e.kind.code()));
        let mut text = e.message.clone();
        if !e.expected.is_empty() {
            text.push_str(&format!(" (expected {})", e.expected));
        }
        out.push_str(&format!("::error {props}::{}\n", escape(&text)));
    }
    out
}

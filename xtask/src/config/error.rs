//! Errors in an experiment file: file, line, column, the field, what is wrong and a hint.

use std::fmt;
use std::ops::Range;
use std::path::PathBuf;

/// What kind of mistake a [`ConfigError`] reports (tests match on it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConfigErrorKind {
    /// The file cannot be read.
    Io,
    /// Not valid TOML.
    Syntax,
    /// A field the schema does not know.
    UnknownField,
    /// A value of the wrong type (a string where a number belongs, ...).
    WrongType,
    /// A required field is absent.
    MissingField,
    /// A record file that does not exist or cannot be read.
    MissingRecord,
    /// A mass, stiffness, height, weight or step that must be positive is not.
    NonPositive,
    /// A floor or story number outside 1..=n.
    FloorOutOfRange,
    /// Regulated-output weights that leave D12 without full column rank.
    RankDeficientWeights,
    /// Lists whose lengths disagree (masses vs stiffnesses, alpha per story, Bf, ...).
    Length,
    /// A name that refers to no controller or excitation, or a duplicate name.
    Reference,
    /// A keyword (kind, model, quantity) the schema does not know.
    UnknownKeyword,
    /// Any other value out of its range.
    Invalid,
}

/// An error in an experiment file, located by line and column (1-based).
#[derive(Debug, Clone)]
pub struct ConfigError {
    pub file: PathBuf,
    pub line: usize,
    pub column: usize,
    /// Dotted path of the field, e.g. `structure.masses_kg`.
    pub field: String,
    pub kind: ConfigErrorKind,
    pub message: String,
    pub hint: Option<String>,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: field `{}`: {}",
            self.file.display(),
            self.line,
            self.column,
            self.field,
            self.message
        )?;
        if let Some(h) = &self.hint {
            write!(f, "\n  hint: {h}")?;
        }
        Ok(())
    }
}

impl std::error::Error for ConfigError {}

/// Converts byte offsets in a source text to 1-based (line, column).
#[derive(Debug, Clone)]
pub struct Locator {
    pub file: PathBuf,
    pub text: String,
}

impl Locator {
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let col = before.rfind('\n').map_or(offset, |p| offset - p - 1) + 1;
        (line, col)
    }

    /// An error at `span` of the file.
    pub fn error(
        &self,
        span: Range<usize>,
        field: impl Into<String>,
        kind: ConfigErrorKind,
        message: impl Into<String>,
        hint: Option<&str>,
    ) -> ConfigError {
        let (line, column) = self.line_col(span.start);
        ConfigError {
            file: self.file.clone(),
            line,
            column,
            field: field.into(),
            kind,
            message: message.into(),
            hint: hint.map(str::to_owned),
        }
    }

    /// The dotted key path of the value starting at `offset`: the enclosing `[table]` header
    /// (or `[[array]]`) followed by the key on the same line.
    pub fn key_path_at(&self, offset: usize) -> String {
        let offset = offset.min(self.text.len());
        let line_start = self.text[..offset].rfind('\n').map_or(0, |p| p + 1);
        let line_end = self.text[offset..]
            .find('\n')
            .map_or(self.text.len(), |p| offset + p);
        let line = &self.text[line_start..line_end];
        let key = line
            .split_once('=')
            .map(|(k, _)| k.trim().to_owned())
            .filter(|k| !k.starts_with('['));
        let mut table = String::new();
        for l in self.text[..line_start].lines().rev() {
            let t = l.trim();
            if t.starts_with('[') {
                table = t
                    .trim_start_matches('[')
                    .trim_end_matches(']')
                    .trim()
                    .to_owned();
                break;
            }
        }
        if line.trim().starts_with('[') {
            return line
                .trim()
                .trim_start_matches('[')
                .trim_end_matches(']')
                .trim()
                .to_owned();
        }
        match (table.is_empty(), key) {
            (true, Some(k)) => k,
            (false, Some(k)) => format!("{table}.{k}"),
            (_, None) => table,
        }
    }

    /// Converts a serde/TOML error to a located [`ConfigError`] with a kind and a hint.
    pub fn from_toml(&self, e: &toml::de::Error) -> ConfigError {
        let msg = e.message().trim().to_owned();
        let span = e.span().unwrap_or(0..0);
        let mut field = self.key_path_at(span.start);
        let backtick = |m: &str| m.split('`').nth(1).map(str::to_owned);
        let (kind, hint): (ConfigErrorKind, Option<String>) = if msg.starts_with("unknown field") {
            if let Some(f) = backtick(&msg) {
                field = if field.ends_with(&f) {
                    field
                } else if field.is_empty() {
                    f.clone()
                } else {
                    format!("{field}.{f}")
                };
            }
            let expected = msg
                .split_once("expected")
                .map(|(_, r)| format!("the fields allowed here are {}", r.trim()))
                .unwrap_or_else(|| "see configs/README.md".into());
            (ConfigErrorKind::UnknownField, Some(expected))
        } else if msg.starts_with("missing field") {
            if let Some(f) = backtick(&msg) {
                field = if field.is_empty() {
                    f
                } else {
                    format!("{field}.{f}")
                };
            }
            (
                ConfigErrorKind::MissingField,
                Some("this field is required; see configs/README.md".into()),
            )
        } else if msg.starts_with("invalid type")
            || msg.starts_with("data did not match any variant")
            || msg.starts_with("invalid value")
        {
            let hint = if msg.contains("untagged enum") {
                "expected a number or a list of numbers (alpha also takes a matrix: a list of rows)"
                    .to_owned()
            } else {
                "check the type: numbers without quotes, lists in [ ], names in quotes".to_owned()
            };
            (ConfigErrorKind::WrongType, Some(hint))
        } else {
            (ConfigErrorKind::Syntax, None)
        };
        let mut err = self.error(span, field, kind, msg, None);
        err.hint = hint;
        err
    }
}

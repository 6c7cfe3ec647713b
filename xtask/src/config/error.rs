//! Errors in an experiment file: file, line, column, the field, what is wrong and a hint.

use std::fmt;
use std::ops::Range;
use std::path::PathBuf;

use super::suggest::did_you_mean;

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
        // line 0: the file as a whole (it cannot be read), no position and no field to name
        write!(f, "{}", self.file.display())?;
        if self.line > 0 {
            write!(f, ":{}:{}", self.line, self.column)?;
        }
        if !self.field.is_empty() {
            write!(f, ": field `{}`", self.field)?;
        }
        write!(f, ": {}", self.message)?;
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
    /// (or `[[array]]`, with the element's index: `controllers[2]`) followed by the key on the
    /// same line.
    pub fn key_path_at(&self, offset: usize) -> String {
        let offset = offset.min(self.text.len());
        let line_start = self.text[..offset].rfind('\n').map_or(0, |p| p + 1);
        let line_end = self.text[offset..]
            .find('\n')
            .map_or(self.text.len(), |p| offset + p);
        let line = &self.text[line_start..line_end];
        if line.trim().starts_with('[') {
            return self.header_path(line_start, line.trim());
        }
        let key = line
            .split_once('=')
            .map(|(k, _)| k.trim().to_owned())
            .filter(|k| !k.starts_with('['));
        let mut table = String::new();
        let mut end = line_start;
        while end > 0 {
            let start = self.text[..end - 1].rfind('\n').map_or(0, |p| p + 1);
            let t = self.text[start..end - 1].trim();
            if t.starts_with('[') {
                table = self.header_path(start, t);
                break;
            }
            end = start;
        }
        match (table.is_empty(), key) {
            (true, Some(k)) => k,
            (false, Some(k)) => format!("{table}.{k}"),
            (_, None) => table,
        }
    }

    /// The path of a table header at byte `at`: `structure.damping` for `[structure.damping]`,
    /// `controllers[2]` for the third `[[controllers]]`.
    fn header_path(&self, at: usize, header: &str) -> String {
        let header = header.split('#').next().unwrap_or(header).trim();
        if let Some(name) = header.strip_prefix("[[").and_then(|h| h.strip_suffix("]]")) {
            let name = name.trim();
            let index = self.text[..at]
                .lines()
                .filter(|l| {
                    let t = l.trim();
                    t.strip_prefix("[[")
                        .and_then(|h| h.split("]]").next())
                        .is_some_and(|h| h.trim() == name)
                })
                .count();
            return format!("{name}[{index}]");
        }
        header
            .trim_start_matches('[')
            .trim_end_matches(']')
            .trim()
            .to_owned()
    }

    /// The 1-based line of the first header `[name]` (or `[[name]]`), 0 if there is none.
    pub fn header_line(&self, name: &str) -> usize {
        self.text
            .lines()
            .position(|l| {
                let t = l.trim();
                t.trim_start_matches('[')
                    .split(']')
                    .next()
                    .is_some_and(|h| t.starts_with('[') && h.trim() == name)
            })
            .map_or(0, |i| i + 1)
    }

    /// Converts a serde/TOML error to a located [`ConfigError`] with a kind and a hint; an
    /// unknown field or keyword names the nearest known one.
    pub fn from_toml(&self, e: &toml::de::Error) -> ConfigError {
        let msg = e.message().trim().to_owned();
        let span = e.span().unwrap_or(0..0);
        let mut field = self.key_path_at(span.start);
        let quoted: Vec<&str> = msg.split('`').skip(1).step_by(2).collect();
        let given = quoted.first().copied().unwrap_or("");
        let allowed: Vec<&str> = msg
            .split_once("expected")
            .map(|(_, r)| r.split('`').skip(1).step_by(2).collect())
            .unwrap_or_default();
        let (kind, message, hint) = if msg.starts_with("unknown field") {
            if !field.ends_with(given) {
                field = if field.is_empty() {
                    given.to_owned()
                } else {
                    format!("{field}.{given}")
                };
            }
            let hint = if allowed.is_empty() {
                "see configs/README.md".to_owned()
            } else {
                format!(
                    "{}the fields allowed here are {}",
                    did_you_mean(given, &allowed),
                    list(&allowed)
                )
            };
            (ConfigErrorKind::UnknownField, msg, Some(hint))
        } else if msg.starts_with("unknown variant") {
            (
                ConfigErrorKind::UnknownKeyword,
                format!("unknown value `{given}`"),
                Some(format!(
                    "{}one of: {}",
                    did_you_mean(given, &allowed),
                    allowed.join(", ")
                )),
            )
        } else if msg.starts_with("missing field") {
            field = if field.is_empty() {
                given.to_owned()
            } else {
                format!("{field}.{given}")
            };
            (
                ConfigErrorKind::MissingField,
                msg,
                Some("this field is required; see configs/README.md".into()),
            )
        } else if msg.starts_with("invalid type")
            || msg.starts_with("data did not match any variant")
            || msg.starts_with("invalid value")
            || msg.starts_with("wanted ")
        {
            let hint = if msg.contains("untagged enum") {
                "expected a number or a list of numbers (alpha also takes a matrix: a list of rows)"
            } else {
                "check the type: numbers without quotes, lists in [ ], names in quotes"
            };
            (ConfigErrorKind::WrongType, msg, Some(hint.to_owned()))
        } else {
            (ConfigErrorKind::Syntax, msg, None)
        };
        let mut err = self.error(span, field, kind, message, None);
        err.hint = hint;
        err
    }
}

/// `a`, `b` and `c` as "`a`, `b`, `c`".
fn list(words: &[&str]) -> String {
    words
        .iter()
        .map(|w| format!("`{w}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Where a table of the experiment file starts, named as the user wrote it
/// (`[[controllers]] name = "hinf"`): errors raised while running name it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Origin {
    pub file: PathBuf,
    /// 1-based line (0 when unknown).
    pub line: usize,
    /// The table, e.g. `[[controllers]] name = "hinf"` or `[tradeoff]`.
    pub table: String,
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.file.display(), self.line, self.table)
    }
}

/// A value that is valid but almost surely a slip (units, typing): printed, listed in the
/// report and in summary.json, never an error.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Warning {
    /// Dotted path of the field, when the warning is about one.
    pub field: Option<String>,
    /// 1-based line of the field (or table), when known.
    pub line: Option<usize>,
    pub message: String,
    pub hint: Option<String>,
}

impl Warning {
    /// The warning as printed on the terminal: `file:line: warning: field `x`: message`.
    pub fn display(&self, file: &std::path::Path) -> String {
        let mut s = format!("{}", file.display());
        if let Some(l) = self.line {
            s.push_str(&format!(":{l}"));
        }
        s.push_str(": warning: ");
        if let Some(f) = &self.field {
            s.push_str(&format!("field `{f}`: "));
        }
        s.push_str(&self.message);
        if let Some(h) = &self.hint {
            s.push_str(&format!("\n  hint: {h}"));
        }
        s
    }
}

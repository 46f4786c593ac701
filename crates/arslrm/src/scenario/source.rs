//! Where a field is in the file: spans from `toml_edit`, line and column,
//! and the scan for NaN and infinities (which TOML allows).

use std::ops::Range;

use toml_edit::{ImDocument, Item, Table, Value};

use super::ScenarioError;

/// 1-based line and column (in characters) of a byte offset.
pub(super) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

pub(super) fn parse_error(
    text: &str,
    origin: &str,
    span: Option<Range<usize>>,
    message: &str,
) -> ScenarioError {
    let at = span.as_ref().map_or(0, |s| s.start);
    let (line, column) = line_column(text, at);
    let mut message = message
        .trim()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ");
    // The TOML parser says nothing at some errors (e.g. `key =` at the end).
    if message.is_empty() {
        message = if text.get(at..).unwrap_or("").trim().is_empty() {
            "the text ends here, in the middle of an entry (a value, a closing bracket or quote is missing)"
        } else {
            "this is not valid TOML"
        }
        .into();
    }
    ScenarioError::Parse {
        origin: origin.to_string(),
        line,
        column,
        message,
    }
}

/// The parsed text, for turning field paths into lines.
pub(super) struct Source<'a> {
    pub(super) text: &'a str,
    pub(super) doc: ImDocument<&'a str>,
    pub(super) origin: &'a str,
}

impl Source<'_> {
    /// Span of the deepest element of `path` present in the file
    /// (`a.b[2].c`: keys separated by dots, array indices in brackets).
    fn span_of(&self, path: &str) -> Option<Range<usize>> {
        let mut item: &Item = self.doc.as_item();
        let mut best = None;
        for piece in path.split('.') {
            let (key, indices) = match piece.find('[') {
                Some(i) => (&piece[..i], &piece[i..]),
                None => (piece, ""),
            };
            let key_span = item
                .as_table_like()
                .and_then(|t| t.key(key))
                .and_then(|k| k.span());
            let Some(next) = item.get(key) else {
                return best;
            };
            best = key_span.or_else(|| next.span()).or(best);
            item = next;
            for index in indices
                .split(['[', ']'])
                .filter(|s| !s.is_empty())
                .filter_map(|s| s.parse::<usize>().ok())
            {
                let Some(next) = item.get(index) else {
                    return best;
                };
                best = next.span().or(best);
                item = next;
            }
        }
        best
    }

    pub(super) fn line_of(&self, path: &str) -> Option<usize> {
        self.span_of(path)
            .map(|s| line_column(self.text, s.start).0)
    }

    pub(super) fn invalid(
        &self,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> ScenarioError {
        let field = field.into();
        ScenarioError::Invalid {
            origin: self.origin.to_string(),
            line: self.line_of(&field),
            field,
            message: message.into(),
        }
    }

    /// A configuration check's error, located at its field's line.
    pub(super) fn field_error(&self, e: crate::error::FieldError) -> ScenarioError {
        let line = self.line_of(&e.field);
        self.with_line(e, line)
    }

    /// A configuration check's error at a given line.
    pub(super) fn with_line(
        &self,
        e: crate::error::FieldError,
        line: Option<usize>,
    ) -> ScenarioError {
        ScenarioError::Invalid {
            origin: self.origin.to_string(),
            field: e.field,
            line,
            message: e.message,
        }
    }

    pub(super) fn invalid_at(
        &self,
        field: impl Into<String>,
        span: Option<Range<usize>>,
        message: impl Into<String>,
    ) -> ScenarioError {
        let field = field.into();
        let line = match span {
            Some(s) => Some(line_column(self.text, s.start).0),
            None => self.line_of(&field),
        };
        ScenarioError::Invalid {
            origin: self.origin.to_string(),
            field,
            line,
            message: message.into(),
        }
    }
}

/// The first key of the `[planner]` table (in file order) that an earlier
/// format had there and this one keeps elsewhere
/// ([`crate::params::MOVED_PLANNER_KEYS`]): refused with its new place.
pub(super) fn moved_key(text: &str, doc: &ImDocument<&str>, origin: &str) -> Option<ScenarioError> {
    let planner = doc.as_table().get("planner")?.as_table_like()?;
    planner.iter().find_map(|(key, item)| {
        let (_, new) = crate::params::MOVED_PLANNER_KEYS
            .iter()
            .find(|(old, _)| *old == key)?;
        let span = planner
            .key(key)
            .and_then(|k| k.span())
            .or_else(|| item.span());
        Some(ScenarioError::Invalid {
            origin: origin.to_string(),
            field: format!("planner.{key}"),
            line: span.map(|s| line_column(text, s.start).0),
            message: format!("moved to {new}"),
        })
    })
}

/// The dotted path of the deepest key whose value spans `offset` (for
/// naming the field of a type error), e.g. `planner.iterations`.
pub(super) fn key_at(table: &Table, path: &str, offset: usize) -> Option<String> {
    table.iter().find_map(|(key, item)| {
        let here = join(path, key);
        match item {
            Item::Table(t) => key_at(t, &here, offset),
            Item::ArrayOfTables(a) => a
                .iter()
                .enumerate()
                .find_map(|(i, t)| key_at(t, &format!("{here}[{i}]"), offset)),
            Item::Value(v) => value_key_at(v, &here, offset),
            Item::None => None,
        }
    })
}

fn value_key_at(v: &Value, path: &str, offset: usize) -> Option<String> {
    if !v.span().is_some_and(|s| s.contains(&offset)) {
        return None;
    }
    match v {
        Value::InlineTable(t) => t
            .iter()
            .find_map(|(key, v)| value_key_at(v, &join(path, key), offset))
            .or_else(|| Some(path.to_string())),
        _ => Some(path.to_string()),
    }
}

/// serde's type names in a message, in the words of the file format.
pub(super) fn plain_types(message: &str) -> String {
    [
        ("struct RawRect", "a table `{ x = [x0, x1], z = [z0, z1] }`"),
        ("struct RawObstacle", "an [[obstacles]] table"),
        ("expected usize", "expected a whole number >= 0"),
        ("expected u64", "expected a whole number >= 0"),
        ("expected u32", "expected a whole number >= 0"),
        ("expected f64", "expected a number"),
    ]
    .iter()
    .fold(message.to_string(), |m, (a, b)| m.replace(a, b))
}

/// A non-finite float found in the document: field path, span, message.
type NonFinite = (String, Option<Range<usize>>, String);

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

pub(super) fn non_finite_in_table(table: &Table, path: &str) -> Option<NonFinite> {
    table
        .iter()
        .find_map(|(key, item)| non_finite_in_item(item, &join(path, key)))
}

fn non_finite_in_item(item: &Item, path: &str) -> Option<NonFinite> {
    match item {
        Item::None => None,
        Item::Table(t) => non_finite_in_table(t, path),
        Item::ArrayOfTables(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, t)| non_finite_in_table(t, &format!("{path}[{i}]"))),
        Item::Value(v) => non_finite_in_value(v, path, ""),
    }
}

/// `element` locates a scalar inside (nested) inline arrays, e.g. `[2][0]`;
/// arrays of inline tables extend the path instead.
fn non_finite_in_value(value: &Value, path: &str, element: &str) -> Option<NonFinite> {
    match value {
        Value::Float(f) => {
            let v = *f.value();
            (!v.is_finite()).then(|| {
                let what = if element.is_empty() {
                    String::new()
                } else {
                    format!("element {element} ")
                };
                (
                    path.to_string(),
                    value.span(),
                    format!("{what}must be a finite number, got {v}"),
                )
            })
        }
        Value::Array(a) => a.iter().enumerate().find_map(|(i, v)| {
            if v.is_inline_table() {
                non_finite_in_value(v, &format!("{path}[{i}]"), "")
            } else {
                non_finite_in_value(v, path, &format!("{element}[{i}]"))
            }
        }),
        Value::InlineTable(t) => t
            .iter()
            .find_map(|(key, v)| non_finite_in_value(v, &join(path, key), "")),
        _ => None,
    }
}

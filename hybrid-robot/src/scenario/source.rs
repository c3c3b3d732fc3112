//! The text of a scenario file indexed for messages: every key's dotted
//! path and line, and serde's errors turned into [`ScenarioError`]s that
//! name the field.

use super::error::{Location, ScenarioError};
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::de::{DeTable, DeValue};

/// One key or array element of the parsed file and its byte spans.
#[derive(Debug, Clone)]
struct Entry {
    path: String,
    key: Option<Range<usize>>,
    value: Range<usize>,
}

/// The text of a scenario file reduced to what error messages need: the
/// file name and, for every key and array element, its dotted path and line.
#[derive(Debug, Clone, Default)]
pub struct Source {
    file: PathBuf,
    entries: Vec<Entry>,
    line_starts: Vec<usize>,
    len: usize,
}

impl Source {
    /// A source with no text (for overrides built in code): errors name
    /// `name` and no line.
    pub fn inline(name: &str) -> Source {
        Source {
            file: PathBuf::from(name),
            ..Source::default()
        }
    }

    /// Parses `text` (as the contents of `file`), indexes every key, and
    /// rejects non-finite floats anywhere in it.
    pub(super) fn parse(file: &Path, text: &str) -> Result<Source, ScenarioError> {
        Source::parse_checked(file, text, true)
    }

    /// [`Source::parse`], optionally accepting non-finite floats (in text
    /// generated from a default, which may hold e.g. an infinite bound).
    pub(super) fn parse_checked(
        file: &Path,
        text: &str,
        finite_only: bool,
    ) -> Result<Source, ScenarioError> {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        let mut source = Source {
            file: file.to_path_buf(),
            entries: Vec::new(),
            line_starts,
            len: text.len(),
        };
        let doc = DeTable::parse(text).map_err(|e| ScenarioError::Syntax {
            at: source.at_span(e.span()),
            message: e.message().trim().to_string(),
        })?;
        let mut non_finite = None;
        index_table(doc.get_ref(), "", &mut source.entries, &mut non_finite);
        if let Some((field, span, value)) = non_finite.filter(|_| finite_only) {
            return Err(ScenarioError::NonFinite {
                at: source.at_span(Some(span)),
                field,
                value,
            });
        }
        Ok(source)
    }

    /// The file name used in messages.
    pub fn file(&self) -> &Path {
        &self.file
    }

    /// 1-based line of `offset` in the text.
    fn line_at(&self, offset: usize) -> Option<usize> {
        if self.line_starts.is_empty() || offset > self.len {
            return None;
        }
        Some(self.line_starts.partition_point(|&s| s <= offset))
    }

    /// The location of a byte span; a span of the whole document (serde
    /// reports a missing top-level key at `0..0`) has no line.
    fn at_span(&self, span: Option<Range<usize>>) -> Location {
        let line = span
            .filter(|s| s.end > 0 && !(s.start == 0 && s.end >= self.len))
            .and_then(|s| self.line_at(s.start));
        Location {
            file: self.file.clone(),
            line,
        }
    }

    /// The line where `field` (a dotted path such as `controller.r_th` or
    /// `path.generator[2].size`) is written; when the key itself is not in
    /// the file, the line of the nearest enclosing table or array that is.
    pub fn line_of(&self, field: &str) -> Option<usize> {
        let mut path = field;
        loop {
            if let Some(e) = self.entries.iter().find(|e| e.path == path) {
                let span = e.key.clone().unwrap_or_else(|| e.value.clone());
                return self.line_at(span.start);
            }
            let cut = path.rfind(['.', '['])?;
            path = &path[..cut];
        }
    }

    /// The location of `field` (see [`Source::line_of`]).
    pub fn locate(&self, field: &str) -> Location {
        Location {
            file: self.file.clone(),
            line: self.line_of(field),
        }
    }

    /// The dotted path of the innermost key or element whose key or value
    /// contains the whole `span` (none: the top level).
    fn path_at(&self, span: &Range<usize>) -> Option<&str> {
        if span.end == 0 {
            return None; // serde's span for the document itself
        }
        let contains = |r: &Range<usize>| r.start <= span.start && span.end <= r.end;
        self.entries
            .iter()
            .filter_map(|e| {
                let key_hit = e.key.as_ref().filter(|k| contains(k));
                let hit = key_hit.or(Some(&e.value).filter(|v| contains(v)))?;
                Some((hit.end - hit.start, e.path.as_str()))
            })
            .min_by_key(|(width, path)| (*width, std::cmp::Reverse(path.len())))
            .map(|(_, path)| path)
    }

    /// Wraps a validation message about `field` (for instance the message of
    /// `ArmConfig::validate()` about `arm.theta_min`) with the file and, when
    /// the key (or its table) is in the file, its line.
    pub fn invalid(&self, field: &str, message: impl fmt::Display) -> ScenarioError {
        ScenarioError::Invalid {
            at: self.locate(field),
            field: field.to_string(),
            message: message.to_string(),
        }
    }

    /// Turns a serde error from deserialising this text (or, with `prefix`,
    /// a section of it) into a [`ScenarioError`] naming the field.
    pub(super) fn serde_error(
        &self,
        err: &toml::de::Error,
        prefix: &str,
        lines: &Source,
    ) -> ScenarioError {
        let message = err.message().trim().to_string();
        let at_path = err
            .span()
            .and_then(|s| self.path_at(&s))
            .map(str::to_string);
        let join = |tail: &str| -> String {
            match (prefix.is_empty(), tail.is_empty()) {
                (true, _) => tail.to_string(),
                (false, true) => prefix.to_string(),
                (false, false) => format!("{prefix}.{tail}"),
            }
        };
        let field_here = join(at_path.as_deref().unwrap_or(""));
        let at = if prefix.is_empty() {
            self.at_span(err.span())
        } else {
            lines.locate(&field_here)
        };
        if let Some(rest) = message.strip_prefix("unknown field `") {
            let (_, expected) = rest.split_once('`').unwrap_or((rest, ""));
            let expected = expected
                .trim_start_matches(',')
                .trim()
                .trim_start_matches("expected one of ")
                .trim_start_matches("expected ")
                .replace("` or `", "`, `");
            return ScenarioError::UnknownKey {
                at,
                field: shown_key(field_here),
                expected,
            };
        }
        if let Some(rest) = message.strip_prefix("missing field `") {
            let name = rest.split('`').next().unwrap_or(rest);
            let table = at_path.unwrap_or_default();
            let field = join(&if table.is_empty() {
                name.to_string()
            } else {
                format!("{table}.{name}")
            });
            return ScenarioError::Missing { at, field };
        }
        let field = if field_here.is_empty() {
            "(top level)".to_string()
        } else {
            field_here
        };
        ScenarioError::WrongType { at, field, message }
    }
}

/// The dotted path of `key` in the table at `prefix`, the key written as
/// TOML would: bare when it is a bare key, quoted otherwise (so that `' '`,
/// `'a.b'` and `"a\nb"` are named unambiguously, on one line).
pub(super) fn join_key(prefix: &str, key: &str) -> String {
    let bare = !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    let key = if bare {
        key.to_string()
    } else {
        let mut quoted = String::from("\"");
        for c in key.chars() {
            match c {
                '"' => quoted.push_str("\\\""),
                '\\' => quoted.push_str("\\\\"),
                '\n' => quoted.push_str("\\n"),
                '\t' => quoted.push_str("\\t"),
                '\r' => quoted.push_str("\\r"),
                c if c.is_control() => quoted.push_str(&format!("\\u{:04X}", c as u32)),
                c => quoted.push(c),
            }
        }
        quoted.push('"');
        quoted
    };
    if prefix.is_empty() {
        key
    } else {
        format!("{prefix}.{key}")
    }
}

type NonFiniteHit = Option<(String, Range<usize>, String)>;

fn index_table(table: &DeTable<'_>, prefix: &str, out: &mut Vec<Entry>, bad: &mut NonFiniteHit) {
    for (key, value) in table.iter() {
        let path = join_key(prefix, key.get_ref());
        out.push(Entry {
            path: path.clone(),
            key: Some(key.span()),
            value: value.span(),
        });
        index_value(value.get_ref(), value.span(), &path, out, bad);
    }
}

fn index_value(
    value: &DeValue<'_>,
    span: Range<usize>,
    path: &str,
    out: &mut Vec<Entry>,
    bad: &mut NonFiniteHit,
) {
    match value {
        DeValue::Table(t) => index_table(t, path, out, bad),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                let p = format!("{path}[{}]", i + 1);
                out.push(Entry {
                    path: p.clone(),
                    key: None,
                    value: item.span(),
                });
                index_value(item.get_ref(), item.span(), &p, out, bad);
            }
        }
        DeValue::Float(f) => {
            let finite = f.as_str().parse::<f64>().is_ok_and(f64::is_finite);
            if !finite && bad.is_none() {
                *bad = Some((path.to_string(), span, f.as_str().to_string()));
            }
        }
        _ => {}
    }
}

/// A field path as a message shows it: an empty one is spelt `""`, as TOML
/// writes an empty key, so that the message still names a field.
pub(super) fn shown_key(field: String) -> String {
    if field.is_empty() {
        "\"\"".to_string()
    } else if let Some(parent) = field.strip_suffix('.') {
        format!("{parent}.\"\"")
    } else {
        field
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_that_are_not_bare_are_quoted_in_paths() {
        assert_eq!(join_key("", "controller"), "controller");
        assert_eq!(join_key("arm", "link-1_b"), "arm.link-1_b");
        assert_eq!(join_key("", ""), "\"\"");
        assert_eq!(join_key("arm", " "), "arm.\" \"");
        assert_eq!(join_key("", "a.b"), "\"a.b\"");
        assert_eq!(join_key("", "a\nb\"\\"), "\"a\\nb\\\"\\\\\"");
        assert_eq!(join_key("", "\u{7}é"), "\"\\u0007é\"");
    }

    #[test]
    fn line_at_counts_lines_from_one() {
        let s = Source::parse(Path::new("x.toml"), "a = 1\nb = 2\n\nc = 3\n").unwrap();
        assert_eq!(s.line_of("a"), Some(1));
        assert_eq!(s.line_of("b"), Some(2));
        assert_eq!(s.line_of("c"), Some(4));
        assert_eq!(s.line_of("c.d"), Some(4), "falls back to the parent");
        assert_eq!(s.line_of("zzz"), None);
    }
}

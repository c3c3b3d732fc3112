//! Where things are in an SX or `.cfg` file: byte offsets, their line and
//! column, and the decoded text of an element with the file offset of each
//! of its bytes (an entity such as `&lt;` decodes to one byte but takes four
//! in the file, so offsets in the decoded text are not offsets in the file).

use std::fmt;
use std::sync::Arc;

/// A 1-based line and column (columns count characters).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Position {
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1.
    pub column: usize,
}

impl fmt::Display for Position {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

/// A file's name (as the user gave it) and text, with the byte offset of
/// the start of each line.
#[derive(Debug)]
pub(crate) struct Source {
    name: String,
    text: String,
    line_starts: Vec<usize>,
}

impl Source {
    pub(crate) fn new(name: &str, text: String) -> Arc<Source> {
        let line_starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        Arc::new(Source {
            name: name.to_string(),
            text,
            line_starts,
        })
    }

    pub(crate) fn name(&self) -> &str {
        &self.name
    }

    pub(crate) fn text(&self) -> &str {
        &self.text
    }

    /// The line and column of byte `offset` (clamped to the text, moved to
    /// the next character boundary).
    pub(crate) fn position(&self, offset: usize) -> Position {
        let mut offset = offset.min(self.text.len());
        while !self.text.is_char_boundary(offset) {
            offset += 1;
        }
        let line = self.line_starts.partition_point(|&s| s <= offset);
        let start = self.line_starts[line - 1];
        Position {
            line,
            column: self.text[start..offset].chars().count() + 1,
        }
    }
}

/// The decoded text of an XML element (a guard, a flow, a map's value…)
/// or of a `.cfg` value, with the file offset of each of its bytes, so that
/// an error found by the expression parser at byte `i` of the text is
/// reported at its line and column in the file.
#[derive(Clone, PartialEq, Eq)]
pub struct SxText {
    text: String,
    /// `at[i]` is the file offset of byte `i` of `text`; one more entry for
    /// the end.
    at: Vec<usize>,
}

impl fmt::Debug for SxText {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}@{}", self.text, self.at[0])
    }
}

impl SxText {
    /// Text that is not from a file (every byte at offset 0).
    pub fn plain(text: &str) -> SxText {
        SxText {
            text: text.to_string(),
            at: vec![0; text.len() + 1],
        }
    }

    /// Text that stands in a file at `start` byte for byte (a `.cfg`
    /// value, which knows no entities).
    pub(crate) fn verbatim(text: &str, start: usize) -> SxText {
        SxText {
            text: text.to_string(),
            at: (start..=start + text.len()).collect(),
        }
    }

    /// The text.
    pub fn as_str(&self) -> &str {
        &self.text
    }

    /// The file offset of byte `i` of the text (the end for `i` past it).
    pub fn file_offset(&self, i: usize) -> usize {
        self.at[i.min(self.text.len())]
    }

    /// The text of XML character data `raw` that starts at file offset
    /// `start`, as the XML parser decoded it into `decoded`. Entities and
    /// line ends are decoded here again to learn where each byte came from;
    /// where that does not reproduce `decoded` (CDATA, say), every byte is
    /// placed at `start`.
    pub(crate) fn from_xml(raw: &str, start: usize, decoded: &str) -> SxText {
        let mut text = String::with_capacity(raw.len());
        let mut at = Vec::with_capacity(raw.len() + 1);
        let mut i = 0;
        let bytes = raw.as_bytes();
        while i < raw.len() {
            let (piece, used): (Option<char>, usize) = match bytes[i] {
                b'&' => match raw[i..].find(';') {
                    Some(end) => (entity(&raw[i + 1..i + end]), end + 1),
                    None => (None, raw.len() - i),
                },
                b'\r' if bytes.get(i + 1) == Some(&b'\n') => (Some('\n'), 2),
                b'\r' => (Some('\n'), 1),
                _ => {
                    let c = raw[i..].chars().next().unwrap_or(' ');
                    (Some(c), c.len_utf8())
                }
            };
            let Some(c) = piece else { break };
            text.push(c);
            at.resize(text.len(), start + i);
            i += used;
        }
        at.push(start + raw.len());
        if text != decoded {
            return SxText {
                text: decoded.to_string(),
                at: vec![start; decoded.len() + 1],
            };
        }
        SxText { text, at }
    }

    /// The text with bytes `range` replaced by `with`, whose bytes are
    /// placed where the replaced ones began (so an error in the rest of the
    /// text keeps its position).
    pub(crate) fn replaced(&self, range: std::ops::Range<usize>, with: &str) -> SxText {
        let mut text = String::with_capacity(self.text.len() + with.len());
        text.push_str(&self.text[..range.start]);
        text.push_str(with);
        text.push_str(&self.text[range.end..]);
        let mut at = self.at[..range.start].to_vec();
        at.extend(std::iter::repeat_n(self.at[range.start], with.len()));
        at.extend_from_slice(&self.at[range.end..]);
        SxText { text, at }
    }

    /// `self` followed by `other`.
    pub(crate) fn append(&mut self, other: &SxText) {
        self.at.pop();
        self.text.push_str(&other.text);
        self.at.extend_from_slice(&other.at);
    }

    /// The same text without leading and trailing white space.
    pub(crate) fn trimmed(&self) -> SxText {
        let start = self.text.len() - self.text.trim_start().len();
        let end = self.text.trim_end().len().max(start);
        SxText {
            text: self.text[start..end].to_string(),
            at: self.at[start..=end].to_vec(),
        }
    }
}

/// The character of an XML entity (`lt`, `#60`, `#x3C`…), if it is one.
fn entity(name: &str) -> Option<char> {
    match name {
        "lt" => Some('<'),
        "gt" => Some('>'),
        "amp" => Some('&'),
        "quot" => Some('"'),
        "apos" => Some('\''),
        _ => {
            let code = match name.strip_prefix("#x") {
                Some(hex) => u32::from_str_radix(hex, 16).ok()?,
                None => name.strip_prefix('#')?.parse().ok()?,
            };
            char::from_u32(code)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_are_one_based_and_count_characters() {
        let s = Source::new("f", "ab\ncé\nx".to_string());
        assert_eq!(s.position(0), Position { line: 1, column: 1 });
        assert_eq!(s.position(3), Position { line: 2, column: 1 });
        assert_eq!(s.position(6), Position { line: 2, column: 3 });
        assert_eq!(s.position(7), Position { line: 3, column: 1 });
        assert_eq!(s.position(99), Position { line: 3, column: 2 });
    }

    #[test]
    fn entities_map_back_to_where_they_stand() {
        let raw = "x &lt;= 1 &amp; v&#62;0";
        let t = SxText::from_xml(raw, 100, "x <= 1 & v>0");
        assert_eq!(t.as_str(), "x <= 1 & v>0");
        assert_eq!(t.file_offset(0), 100);
        assert_eq!(t.file_offset(2), 102, "the `<` is the `&lt;`");
        assert_eq!(t.file_offset(3), 106, "the `=` after it");
        assert_eq!(t.file_offset(7), 110, "`&` is `&amp;`");
        assert_eq!(t.file_offset(10), 117, "`>` is `&#62;`");
        assert_eq!(t.file_offset(99), 100 + raw.len());
    }

    #[test]
    fn a_decoding_that_disagrees_falls_back_to_the_start() {
        let t = SxText::from_xml("<![CDATA[x < 1]]>", 5, "x < 1");
        assert_eq!(t.as_str(), "x < 1");
        assert_eq!(t.file_offset(3), 5);
    }

    #[test]
    fn trimming_keeps_the_offsets() {
        let t = SxText::verbatim("  a b ", 10).trimmed();
        assert_eq!(t.as_str(), "a b");
        assert_eq!(t.file_offset(0), 12);
        assert_eq!(t.file_offset(3), 15);
        let mut u = SxText::verbatim("x", 0);
        u.append(&SxText::verbatim("y", 7));
        assert_eq!((u.as_str(), u.file_offset(1)), ("xy", 7));
    }
}

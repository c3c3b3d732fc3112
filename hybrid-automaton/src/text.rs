//! Text helpers for errors that quote a user's file.

use std::borrow::Cow;

/// `text` with every control character escaped (a newline as `\n`), so
/// that an error quoting a file's keys or strings stays on one line.
pub fn one_line(text: &str) -> Cow<'_, str> {
    if !text.chars().any(char::is_control) {
        return text.into();
    }
    let mut escaped = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        if c.is_control() {
            escaped.extend(c.escape_default());
        } else {
            escaped.push(c);
        }
    }
    escaped.into()
}

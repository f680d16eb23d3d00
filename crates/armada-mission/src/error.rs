//! Errors of reading a document: where (line and column) and what was expected and found.

use std::fmt;

/// A document could not be read: the place and what was wrong there.
///
/// Lines and columns count from 1; a column counts characters, not bytes.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct ParseError {
    /// The line, from 1.
    pub line: usize,
    /// The column, from 1, in characters.
    pub column: usize,
    /// What was wrong: what was expected and what was found.
    pub message: String,
}

impl ParseError {
    /// An error at a line and column.
    pub fn new(line: usize, column: usize, message: impl Into<String>) -> Self {
        ParseError { line, column, message: message.into() }
    }

    /// An error at a byte offset of `text`.
    pub fn at_offset(text: &str, offset: usize, message: impl Into<String>) -> Self {
        let (line, column) = line_col(text, offset);
        ParseError::new(line, column, message)
    }

    /// Bytes read as UTF-8 text, or the line and column of the first byte that is not.
    pub fn utf8(bytes: Vec<u8>) -> Result<String, ParseError> {
        String::from_utf8(bytes).map_err(|e| {
            let good = e.utf8_error().valid_up_to();
            let bytes = e.as_bytes();
            // Only the valid part is text; `valid_up_to` is a boundary of it.
            let before = String::from_utf8_lossy(&bytes[..good]);
            let (line, column) = line_col(&before, good);
            ParseError::new(
                line,
                column,
                format!("expected UTF-8 text, found the byte 0x{:02x}, which is not", bytes[good]),
            )
        })
    }

    /// The error of a TOML parser (syntax or a serde mismatch), placed where toml says.
    pub fn from_toml(text: &str, err: &toml::de::Error) -> Self {
        let offset = err.span().map_or(0, |s| s.start);
        ParseError::at_offset(text, offset, plain_serde_message(err.message().trim_end()))
    }

    /// The error of the JSON parser, placed where serde_json says.
    pub fn from_json(err: &serde_json::Error) -> Self {
        // serde_json's message ends with " at line L column C"; we carry those apart.
        let msg = err.to_string();
        let msg = match msg.rfind(" at line ") {
            Some(i) => msg[..i].to_string(),
            None => msg,
        };
        ParseError::new(err.line().max(1), err.column().max(1), plain_serde_message(&msg))
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.line, self.column, self.message)
    }
}

/// The line and column (both from 1; the column in characters) of a byte offset into `text`.
/// An offset past the end is placed at the end.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = text[line_start..offset].chars().count() + 1;
    (line, column)
}

/// Rewrites serde's messages into armada's "expected ..., found ..." form, in plain words:
/// `invalid type: string "a", expected a sequence` becomes
/// `expected a list, found the string "a"`.
pub fn plain_serde_message(msg: &str) -> String {
    let words = |s: &str| {
        s.replace("a sequence", "a list")
            .replace("struct ", "")
            .replace("a map", "a table")
            .replace("map", "table")
            .replace("floating point", "number")
            .replace("integer", "whole number")
    };
    if let Some(rest) = msg.strip_prefix("invalid type: ") {
        if let Some((found, expected)) = rest.split_once(", expected ") {
            return format!("expected {}, found {}", words(expected), words(found));
        }
    }
    if let Some(rest) = msg.strip_prefix("invalid length ") {
        if let Some((n, expected)) = rest.split_once(", expected ") {
            return format!("expected {}, found a list of {n}", words(expected));
        }
    }
    if let Some(rest) = msg.strip_prefix("missing field ") {
        return format!("expected the field {rest} in this table, found none");
    }
    if let Some(rest) = msg.strip_prefix("unknown variant ") {
        if let Some((found, expected)) = rest.split_once(", expected ") {
            return format!("expected {expected}, found {found}");
        }
    }
    msg.to_string()
}

/// The most characters of found text a message repeats: a line of 100,000 brackets is named
/// by its start and its length, not echoed whole.
pub const MAX_EXCERPT: usize = 80;

/// Found text as a message repeats it: whole up to [`MAX_EXCERPT`] characters, else its first
/// 60 and how many more there are.
pub fn excerpt(text: &str) -> std::borrow::Cow<'_, str> {
    match text.char_indices().nth(MAX_EXCERPT) {
        None => std::borrow::Cow::Borrowed(text),
        Some(_) => {
            let cut = text.char_indices().nth(60).map_or(text.len(), |(i, _)| i);
            let more = text[cut..].chars().count();
            std::borrow::Cow::Owned(format!("{}... ({more} more characters)", &text[..cut]))
        }
    }
}

/// Describes a piece of found text for a message: `"abc"`, or `end of file`.
pub fn found(text: Option<&str>) -> String {
    match text {
        Some(t) => format!("`{}`", excerpt(t)),
        None => "end of file".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_found_text_is_shortened_to_its_start_and_length() {
        assert_eq!(excerpt("GoTo"), "GoTo");
        let eighty = "é".repeat(80);
        assert_eq!(excerpt(&eighty), eighty.as_str());
        let long = "[".repeat(100_000);
        assert_eq!(excerpt(&long), format!("{}... (99940 more characters)", "[".repeat(60)));
        assert_eq!(found(Some(&long)).len(), 60 + "``... (99940 more characters)".len());
    }

    #[test]
    fn line_and_column_count_characters_from_one() {
        let t = "ab\ncdé\nf";
        assert_eq!(line_col(t, 0), (1, 1));
        assert_eq!(line_col(t, 1), (1, 2));
        assert_eq!(line_col(t, 3), (2, 1));
        // 'é' is two bytes; the 'f' after the next newline is on line 3, column 1.
        assert_eq!(line_col(t, t.find('f').unwrap()), (3, 1));
        assert_eq!(line_col(t, 1000), (3, 2));
    }

    #[test]
    fn serde_messages_read_as_expected_and_found() {
        assert_eq!(
            plain_serde_message("invalid type: string \"120, 80\", expected a sequence"),
            "expected a list, found string \"120, 80\""
        );
        assert_eq!(
            plain_serde_message("missing field `position`"),
            "expected the field `position` in this table, found none"
        );
        assert_eq!(plain_serde_message("unknown field `x`, expected `y`"), "unknown field `x`, expected `y`");
    }

    #[test]
    fn toml_errors_keep_their_place() {
        let text = "a = 1\nb = \n";
        let err = toml::from_str::<toml::Table>(text).unwrap_err();
        let e = ParseError::from_toml(text, &err);
        assert_eq!(e.line, 2);
    }
}

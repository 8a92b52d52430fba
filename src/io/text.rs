//! Helpers shared by the text readers: text checks, numbered lines, snippets.

/// How many leading bytes the cheap text check looks at.
pub(super) const SNIFF_BYTES: usize = 64 * 1024;

/// Offset of the first byte that makes `bytes` not text (a NUL, or invalid UTF-8).
pub(super) fn first_non_text(bytes: &[u8]) -> Option<usize> {
    let utf8_end = match std::str::from_utf8(bytes) {
        Ok(_) => None,
        Err(e) => Some(e.valid_up_to()),
    };
    let nul = bytes[..utf8_end.unwrap_or(bytes.len())]
        .iter()
        .position(|&b| b == 0);
    nul.or(utf8_end)
}

/// [`first_non_text`] over the first [`SNIFF_BYTES`] only (a UTF-8 sequence cut by the limit
/// does not count).
pub(super) fn head_non_text(bytes: &[u8]) -> Option<usize> {
    let head = &bytes[..bytes.len().min(SNIFF_BYTES)];
    if let Some(nul) = head.iter().position(|&b| b == 0) {
        return Some(nul);
    }
    match std::str::from_utf8(head) {
        Ok(_) => None,
        Err(e) if e.error_len().is_none() && head.len() < bytes.len() => None,
        Err(e) => Some(e.valid_up_to()),
    }
}

/// The first few dozen characters of `s`, for error messages.
pub(super) fn snippet(s: &str) -> String {
    const MAX: usize = 48;
    let s = s.trim();
    match s.char_indices().nth(MAX) {
        Some((cut, _)) => format!("{}…", &s[..cut]),
        None => s.to_string(),
    }
}

/// The text of `bytes` up to the first non-text byte, and that offset if any.
pub(super) fn as_text(bytes: &[u8]) -> (&str, Option<usize>) {
    match first_non_text(bytes) {
        None => (std::str::from_utf8(bytes).unwrap_or(""), None),
        Some(end) => (std::str::from_utf8(&bytes[..end]).unwrap_or(""), Some(end)),
    }
}

/// Lines numbered from 1, with `#` comments removed and surrounding white space trimmed; blank
/// lines are skipped.
pub(super) fn content_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines().enumerate().filter_map(|(i, line)| {
        let line = match line.find('#') {
            Some(hash) => &line[..hash],
            None => line,
        };
        let line = line.trim();
        (!line.is_empty()).then_some((i + 1, line))
    })
}

/// Number of the last line of `text` (1-based; 1 for an empty text).
pub(super) fn last_line(text: &str) -> usize {
    text.lines().count().max(1)
}

/// Whitespace-separated words with their line numbers.
pub(super) struct Words<'a> {
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    current: std::str::SplitWhitespace<'a>,
    line: usize,
}

impl<'a> Words<'a> {
    pub(super) fn new(text: &'a str) -> Self {
        Words {
            lines: text.lines().enumerate(),
            current: "".split_whitespace(),
            line: 0,
        }
    }

    pub(super) fn next_word(&mut self) -> Option<(usize, &'a str)> {
        loop {
            if let Some(w) = self.current.next() {
                return Some((self.line, w));
            }
            let (i, line) = self.lines.next()?;
            self.line = i + 1;
            self.current = line.split_whitespace();
        }
    }

    pub(super) fn skip_rest_of_line(&mut self) {
        self.current = "".split_whitespace();
    }
}

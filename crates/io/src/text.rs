//! A whitespace tokenizer over text that knows the line of every token, shared by the text
//! readers (ascii PLY, ascii STL).

/// Tokens of a text, with their 1-based line numbers.
pub(crate) struct Tokens<'a> {
    bytes: &'a [u8],
    at: usize,
    line: usize,
}

impl<'a> Tokens<'a> {
    /// Tokens of `bytes` starting at byte `at`, which is on line `line`.
    pub(crate) fn new(bytes: &'a [u8], at: usize, line: usize) -> Self {
        Tokens { bytes, at, line }
    }

    /// The line the next token is on (or the last line, at the end).
    pub(crate) fn line(&mut self) -> usize {
        self.skip_space();
        self.line
    }

    fn skip_space(&mut self) {
        while let Some(&b) = self.bytes.get(self.at) {
            match b {
                b'\n' => {
                    self.line += 1;
                    self.at += 1;
                }
                b' ' | b'\t' | b'\r' | 0x0c => self.at += 1,
                _ => break,
            }
        }
    }

    /// The next token and its line, or `None` at the end of the text.
    pub(crate) fn next_token(&mut self) -> Option<(&'a str, usize)> {
        self.skip_space();
        let start = self.at;
        while self
            .bytes
            .get(self.at)
            .is_some_and(|&b| !b.is_ascii_whitespace())
        {
            self.at += 1;
        }
        if start == self.at {
            return None;
        }
        // Invalid UTF-8 cannot be a number or a keyword: show it lossily in the error instead.
        let token = std::str::from_utf8(&self.bytes[start..self.at]).unwrap_or("\u{fffd}");
        Some((token, self.line))
    }

    /// The rest of the current line (after the last token taken), trimmed.
    pub(crate) fn rest_of_line(&mut self) -> &'a str {
        let start = self.at;
        while self.bytes.get(self.at).is_some_and(|&b| b != b'\n') {
            self.at += 1;
        }
        std::str::from_utf8(&self.bytes[start..self.at])
            .unwrap_or("")
            .trim()
    }
}

/// Parses `token` as a number of type `T`, or says what it is instead.
pub(crate) fn number<T: std::str::FromStr>(token: &str, what: &str) -> Result<T, String> {
    token
        .parse::<T>()
        .map_err(|_| format!("expected {what}, found {token:?}"))
}

/// The name of a well-known non-mesh file type whose signature `bytes` begin with.
pub(crate) fn known_signature(bytes: &[u8]) -> Option<&'static str> {
    const SIGNATURES: &[(&[u8], &str)] = &[
        (b"\x89PNG", "PNG image data"),
        (b"\xff\xd8\xff", "JPEG image data"),
        (b"GIF8", "GIF image data"),
        (b"PK\x03\x04", "a zip archive"),
        (b"%PDF", "a PDF document"),
        (b"\x1f\x8b", "gzip data"),
        (b"glTF", "binary glTF data"),
    ];
    SIGNATURES
        .iter()
        .find(|(magic, _)| bytes.starts_with(magic))
        .map(|(_, name)| *name)
}

/// A short, printable description of what binary or unknown content starts with, for errors
/// about a file that is not the format its name promises.
pub(crate) fn describe_content(bytes: &[u8]) -> String {
    if let Some(name) = known_signature(bytes) {
        return name.to_string();
    }
    let head: String = String::from_utf8_lossy(&bytes[..bytes.len().min(24)])
        .chars()
        .map(|c| if c.is_control() { '.' } else { c })
        .collect();
    format!("content starts with {head:?}")
}

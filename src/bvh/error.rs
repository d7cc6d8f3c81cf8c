//! Errors and warnings of reading, each with the line and column it points at.

use std::fmt;
use std::path::PathBuf;

/// A position in a file: 1-based line and column (columns count characters; a tab is one).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Location {
    /// 1-based line number.
    pub line: u32,
    /// 1-based column number.
    pub column: u32,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

/// Input that cannot be read as BVH; displays as `LINE:COL: error: MESSAGE`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{location}: error: {message}")]
pub struct BvhError {
    /// Where the problem is.
    pub location: Location,
    /// What was expected and what was found.
    pub message: String,
}

/// A defect the reader worked around; the file still loads. Displays as
/// `LINE:COL: warning: MESSAGE`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warning {
    /// Where the defect is.
    pub location: Location,
    /// What was wrong and what the reader did about it.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: warning: {}", self.location, self.message)
    }
}

/// Why a file could not be loaded; displays as `FILE:LINE:COL: error: MESSAGE`.
#[derive(Debug, thiserror::Error)]
pub enum ReadFileError {
    /// The file could not be read at all.
    #[error("{}: error: cannot read the file: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file is not valid BVH.
    #[error("{}:{error}", path.display())]
    Bvh {
        /// The file.
        path: PathBuf,
        /// What is wrong and where.
        error: BvhError,
    },
}

/// Most characters of the file's text quoted in one message.
const MAX_QUOTED_CHARACTERS: usize = 40;

/// The file's `text` in backquotes for a message, cut to its first few characters (with `…`)
/// so that a message about a megabyte-long token stays one short line.
pub(crate) fn quoted_excerpt(text: &[u8]) -> String {
    format!("`{}`", excerpt(text))
}

/// The first few characters of the file's `text`, with `…` when there are more.
pub(crate) fn excerpt(text: &[u8]) -> String {
    let lossy = String::from_utf8_lossy(&text[..text.len().min(4 * MAX_QUOTED_CHARACTERS)]);
    let mut characters = lossy.chars();
    let mut shown: String = characters.by_ref().take(MAX_QUOTED_CHARACTERS).collect();
    if characters.next().is_some() || text.len() > 4 * MAX_QUOTED_CHARACTERS {
        shown.push('…');
    }
    shown
}

#[cfg(test)]
mod tests {
    use super::quoted_excerpt;

    #[test]
    fn a_long_token_is_quoted_cut_to_forty_characters() {
        assert_eq!(quoted_excerpt(b"nan"), "`nan`");
        let long = "é".repeat(1000);
        let quoted = quoted_excerpt(long.as_bytes());
        assert_eq!(quoted, format!("`{}…`", "é".repeat(40)));
        assert_eq!(quoted_excerpt(&[b'7'; 40]), format!("`{}`", "7".repeat(40)));
        assert_eq!(
            quoted_excerpt(&[b'7'; 41]),
            format!("`{}…`", "7".repeat(40))
        );
    }
}

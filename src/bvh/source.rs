//! What the writer needs to reproduce a file it read: the original bytes and where each
//! editable piece of text lies in them.

use std::ops::Range;

use crate::motion::Skeleton;

/// The line break a file uses most, kept for lines the writer adds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LineEnding {
    /// `\n`
    #[default]
    Lf,
    /// `\r\n`
    CrLf,
    /// `\r`
    Cr,
}

impl LineEnding {
    /// The bytes of this line break.
    pub fn as_str(self) -> &'static str {
        match self {
            LineEnding::Lf => "\n",
            LineEnding::CrLf => "\r\n",
            LineEnding::Cr => "\r",
        }
    }

    /// The line break ending most lines of `bytes` (LF when there are none).
    pub fn most_common_in(bytes: &[u8]) -> LineEnding {
        let line_feeds = memchr::memchr_iter(b'\n', bytes).count();
        let carriage_returns = memchr::memchr_iter(b'\r', bytes).count();
        let pairs = memchr::memmem::find_iter(bytes, b"\r\n").count();
        let lone_returns = carriage_returns - pairs;
        let lone_feeds = line_feeds - pairs;
        if pairs >= lone_feeds && pairs >= lone_returns && pairs > 0 {
            LineEnding::CrLf
        } else if lone_returns > lone_feeds {
            LineEnding::Cr
        } else {
            LineEnding::Lf
        }
    }
}

/// Where one joint's editable text lies in the source.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct JointText {
    /// The name after `ROOT`/`JOINT` (End Sites have none).
    pub name: Option<Range<usize>>,
    /// The three OFFSET numbers (absent when the file left OFFSET out).
    pub offset: Option<[Range<usize>; 3]>,
}

/// The bytes of a file that was read, with the spans of its editable text.
///
/// Frame `n` is the text `bytes[frame_starts[n]..frame_starts[n + 1]]`, line breaks included;
/// everything after the last frame (`bytes[frame_starts[frame_count]..]`) is the tail, kept as
/// it was (trailing blank lines, or lines the reader ignored).
#[derive(Clone, Debug)]
pub struct SourceText {
    pub(crate) bytes: Vec<u8>,
    pub(crate) skeleton: Skeleton,
    pub(crate) joints: Vec<JointText>,
    pub(crate) frame_count_text: Option<Range<usize>>,
    pub(crate) frame_count: usize,
    pub(crate) frame_time_text: Option<Range<usize>>,
    pub(crate) frame_time_secs: f64,
    pub(crate) frame_starts: Vec<usize>,
    /// Where the frame rows begin (after the Frame Time line and blank lines); up to
    /// `frame_starts[0]` lie only rows the reader ignored, which go with frame 0.
    pub(crate) rows_start: usize,
    pub(crate) line_ending: LineEnding,
}

impl SourceText {
    /// The file as it was read.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// The `Frame Time:` value as the file wrote it (`0.0333333`), when it wrote one.
    pub fn frame_time_text(&self) -> Option<&str> {
        let range = self.frame_time_text.clone()?;
        std::str::from_utf8(self.bytes.get(range)?).ok()
    }

    /// The skeleton as it was read.
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// Number of frames that were read.
    pub fn frame_count(&self) -> usize {
        self.frame_count
    }

    /// The text of one frame as read, with its line break(s).
    pub fn frame_text(&self, frame: usize) -> &[u8] {
        &self.bytes[self.frame_starts[frame]..self.frame_starts[frame + 1]]
    }

    /// Where the frame rows start (the end of the header).
    pub fn header_end(&self) -> usize {
        self.frame_starts[0]
    }

    /// Where the text before the frames ends when frame 0 is not written from the file: the
    /// rows the reader ignored before frame 0 go with it (they would join other rows).
    pub fn rows_start(&self) -> usize {
        self.rows_start.min(self.frame_starts[0])
    }

    /// The line break the file uses most.
    pub fn line_ending(&self) -> LineEnding {
        self.line_ending
    }
}

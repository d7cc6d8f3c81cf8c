//! Reading BVH: a tolerant parser of the hierarchy and a parallel parser of the motion rows.
//!
//! The reader accepts the dialects real exporters write (any line breaks, any letter case, a
//! byte-order mark, names with spaces, braces on the keyword's line, leaf joints without End
//! Site, `JOINT` where `ROOT` belongs, several roots, wrapped or glued numbers) and turns the
//! defects it can work around into [`Warning`]s. It never sizes an allocation by a number in
//! the file and never recurses, so hostile input cannot exhaust memory or the stack.

use std::ops::Range;
use std::path::Path;

use glam::Vec3;
use rayon::prelude::*;

use crate::bvh::error::{BvhError, Location, ReadFileError, Warning, excerpt, quoted_excerpt};
use crate::bvh::number::{Scanned, ends_number, is_inline_space, scan_number, word_end};
use crate::bvh::source::{JointText, LineEnding, SourceText};
use crate::motion::skeleton::MAX_JOINT_NAME_BYTES;
use crate::motion::{Channel, Clip, Joint, JointId, Motion, Skeleton};

/// Frame time used when a file gives none, or zero.
pub const DEFAULT_FRAME_TIME_SECS: f64 = 1.0 / 30.0;

/// Most warnings kept for one file; the rest are counted in a last warning.
const MAX_WARNINGS: usize = 100;

/// Motion blocks smaller than this are parsed on one thread.
const PARALLEL_MIN_BYTES: usize = 256 * 1024;

/// Choices for reading.
#[derive(Clone, Debug)]
pub struct ReadOptions {
    /// Parse the motion rows of large files on all cores.
    pub parallel: bool,
}

impl Default for ReadOptions {
    fn default() -> ReadOptions {
        ReadOptions { parallel: true }
    }
}

/// A file that was read: the clip, what the writer needs to save it faithfully, and the
/// defects that were worked around.
#[derive(Clone, Debug)]
pub struct LoadedBvh {
    /// Skeleton and motion.
    pub clip: Clip,
    /// The original text and its spans.
    pub source: SourceText,
    /// Recoverable defects, in file order.
    pub warnings: Vec<Warning>,
}

/// Reads a BVH file from disk.
pub fn read_file(path: &Path) -> Result<LoadedBvh, ReadFileError> {
    let bytes = std::fs::read(path).map_err(|source| ReadFileError::Io {
        path: path.to_owned(),
        source,
    })?;
    read_bvh(bytes).map_err(|error| ReadFileError::Bvh {
        path: path.to_owned(),
        error,
    })
}

/// Reads BVH text with the default options.
pub fn read_bvh(bytes: impl Into<Vec<u8>>) -> Result<LoadedBvh, BvhError> {
    read_bvh_with(bytes.into(), &ReadOptions::default())
}

/// Reads BVH text.
pub fn read_bvh_with(bytes: Vec<u8>, options: &ReadOptions) -> Result<LoadedBvh, BvhError> {
    let mut warnings = Warnings::default();
    let header = parse_header(&bytes, &mut warnings)?;
    let channel_count = header.skeleton.channel_count();
    let rows = parse_rows(&bytes, &header, options, &mut warnings)?;
    let frame_count = rows.frame_starts.len().saturating_sub(1);
    let motion =
        Motion::new(header.frame_time_secs, channel_count, rows.values).map_err(|error| {
            BvhError {
                location: header.frame_count_location,
                message: format!("motion does not fit the skeleton: {error}"),
            }
        })?;
    let clip = Clip::new(header.skeleton.clone(), motion).map_err(|error| BvhError {
        location: header.frame_count_location,
        message: format!("motion does not fit the skeleton: {error}"),
    })?;
    let line_ending = LineEnding::most_common_in(&bytes[..bytes.len().min(64 * 1024)]);
    let source = SourceText {
        skeleton: header.skeleton,
        joints: header.joint_texts,
        frame_count_text: header.frame_count_text,
        frame_count,
        frame_time_text: header.frame_time_text,
        frame_time_secs: header.frame_time_secs,
        frame_starts: rows.frame_starts,
        rows_start: header.rows_start,
        line_ending,
        bytes,
    };
    Ok(LoadedBvh {
        clip,
        source,
        warnings: warnings.finish(),
    })
}

#[derive(Default)]
struct Warnings {
    kept: Vec<Warning>,
    dropped: usize,
}

impl Warnings {
    fn push(&mut self, location: Location, message: String) {
        if self.kept.len() < MAX_WARNINGS {
            self.kept.push(Warning { location, message });
        } else {
            self.dropped += 1;
        }
    }

    fn finish(mut self) -> Vec<Warning> {
        self.kept.sort_by_key(|warning| warning.location);
        if self.dropped > 0 {
            let location = self
                .kept
                .last()
                .map_or(Location { line: 1, column: 1 }, |w| w.location);
            self.kept.push(Warning {
                location,
                message: format!("{} more warnings like the ones above", self.dropped),
            });
        }
        self.kept
    }
}

/// A position in the bytes that knows its line.
struct Cursor<'a> {
    bytes: &'a [u8],
    position: usize,
    line: u32,
    line_start: usize,
}

impl<'a> Cursor<'a> {
    fn new(bytes: &'a [u8]) -> Cursor<'a> {
        let start = if bytes.starts_with(b"\xEF\xBB\xBF") {
            3
        } else {
            0
        };
        Cursor {
            bytes,
            position: start,
            line: 1,
            line_start: start,
        }
    }

    fn location(&self) -> Location {
        let before = &self.bytes[self.line_start..self.position];
        let characters = before.iter().filter(|&&byte| byte & 0xC0 != 0x80).count();
        Location {
            line: self.line,
            column: characters as u32 + 1,
        }
    }

    fn peek(&self) -> Option<u8> {
        self.bytes.get(self.position).copied()
    }

    fn at_end(&self) -> bool {
        self.position >= self.bytes.len()
    }

    /// Consumes one line break at the cursor, if there is one.
    fn take_line_break(&mut self) -> bool {
        match self.peek() {
            Some(b'\r') => {
                self.position += 1;
                if self.peek() == Some(b'\n') {
                    self.position += 1;
                }
            }
            Some(b'\n') => self.position += 1,
            _ => return false,
        }
        self.line += 1;
        self.line_start = self.position;
        true
    }

    fn skip_inline_space(&mut self) {
        while self.peek().is_some_and(is_inline_space) {
            self.position += 1;
        }
    }

    /// Skips spaces, tabs and line breaks.
    fn skip_space(&mut self) {
        loop {
            self.skip_inline_space();
            if !self.take_line_break() {
                return;
            }
        }
    }

    fn at_line_end(&self) -> bool {
        matches!(self.peek(), None | Some(b'\r' | b'\n'))
    }

    /// A word: a single brace, or a run of bytes up to whitespace or a brace.
    fn word(&mut self) -> Range<usize> {
        let start = self.position;
        if matches!(self.peek(), Some(b'{' | b'}')) {
            self.position += 1;
        } else {
            while self
                .peek()
                .is_some_and(|byte| !byte.is_ascii_whitespace() && byte != b'{' && byte != b'}')
            {
                self.position += 1;
            }
        }
        start..self.position
    }

    fn text(&self, range: &Range<usize>) -> String {
        String::from_utf8_lossy(&self.bytes[range.clone()]).into_owned()
    }

    /// Whether the bytes at the cursor start with `keyword`, in any letter case.
    fn looking_at(&self, keyword: &str) -> bool {
        self.bytes[self.position..]
            .get(..keyword.len())
            .is_some_and(|text| text.eq_ignore_ascii_case(keyword.as_bytes()))
    }

    fn error(&self, message: impl Into<String>) -> BvhError {
        BvhError {
            location: self.location(),
            message: message.into(),
        }
    }

    /// Describes what is at the cursor for an error message.
    fn found(&self) -> String {
        if self.at_end() {
            return "the end of the file".to_owned();
        }
        let end = word_end(self.bytes, self.position, self.bytes.len()).max(self.position + 1);
        quoted_excerpt(&self.bytes[self.position..end.min(self.bytes.len())])
    }

    /// A finite number, possibly after line breaks.
    fn number(&mut self, what: &str) -> Result<(f32, Range<usize>), BvhError> {
        self.skip_space();
        if self.at_end() {
            return Err(self.error(format!("expected {what}, found the end of the file")));
        }
        let start = self.position;
        match scan_number(self.bytes, start, self.bytes.len()) {
            Scanned::Number(value, end) => {
                self.position = end;
                Ok((value, start..end))
            }
            Scanned::NotFinite(_) => Err(self.error(format!(
                "expected {what}, found {} which is not a finite number",
                self.found()
            ))),
            Scanned::NotANumber(_) => {
                Err(self.error(format!("expected {what}, found {}", self.found())))
            }
        }
    }

    /// A finite number with `f64`'s precision and range (a frame time beyond `f32`'s is still
    /// finite), possibly after line breaks.
    fn number_f64(&mut self, what: &str) -> Result<(f64, Range<usize>), BvhError> {
        self.skip_space();
        let start = self.position;
        if let Ok((value, length)) = fast_float2::parse_partial::<f64, _>(&self.bytes[start..])
            && length > 0
            && value.is_finite()
            && self
                .bytes
                .get(start + length)
                .is_none_or(|&byte| ends_number(byte))
        {
            self.position = start + length;
            return Ok((value, start..start + length));
        }
        // Not a finite number: the `f32` reading says why.
        self.number(what)
            .map(|(value, text)| (f64::from(value), text))
    }

    /// A whole number such as a frame or channel count (saturating at `u64::MAX`).
    fn whole_number(&mut self, what: &str) -> Result<(u64, Range<usize>), BvhError> {
        self.skip_inline_space();
        let start = self.position;
        let location = self.location();
        let mut value: u64 = 0;
        while let Some(digit) = self.peek().filter(u8::is_ascii_digit) {
            value = value
                .saturating_mul(10)
                .saturating_add(u64::from(digit - b'0'));
            self.position += 1;
        }
        let followed_by_space = self.peek().is_none_or(|byte| byte.is_ascii_whitespace());
        if self.position == start || !followed_by_space {
            self.position = start;
            return Err(BvhError {
                location,
                message: format!("expected {what} (a whole number), found {}", self.found()),
            });
        }
        Ok((value, start..self.position))
    }
}

/// The hierarchy and the MOTION header lines.
struct Header {
    skeleton: Skeleton,
    joint_texts: Vec<JointText>,
    declared_frames: u64,
    frame_count_text: Option<Range<usize>>,
    frame_count_location: Location,
    frame_time_secs: f64,
    frame_time_text: Option<Range<usize>>,
    /// Where the first frame row may start, and its line number.
    rows_start: usize,
    rows_start_line: u32,
}

struct OpenJoint {
    index: usize,
    opened_at: Location,
    has_offset: bool,
    has_children: bool,
    /// Named `Site`: an End Site written as `JOINT Site` when it closes without channels or
    /// children.
    maybe_end_site: bool,
}

fn parse_header(bytes: &[u8], warnings: &mut Warnings) -> Result<Header, BvhError> {
    let mut cursor = Cursor::new(bytes);
    let mut joints: Vec<Joint> = Vec::new();
    let mut joint_texts: Vec<JointText> = Vec::new();

    cursor.skip_space();
    if cursor.looking_at("HIERARCHY") {
        cursor.word();
    } else if cursor.looking_at("ROOT") || cursor.looking_at("JOINT") {
        warnings.push(
            cursor.location(),
            "the file does not start with HIERARCHY; reading the skeleton anyway".to_owned(),
        );
    } else {
        return Err(cursor.error(format!("expected HIERARCHY, found {}", cursor.found())));
    }

    loop {
        cursor.skip_space();
        if cursor.at_end() {
            if joints.is_empty() {
                return Err(cursor.error("expected ROOT, found the end of the file"));
            }
            warnings.push(
                cursor.location(),
                "the file has no MOTION section; reading the skeleton with no frames".to_owned(),
            );
            let skeleton = build_skeleton(joints, &cursor)?;
            return Ok(Header {
                skeleton,
                joint_texts,
                declared_frames: 0,
                frame_count_text: None,
                frame_count_location: cursor.location(),
                frame_time_secs: DEFAULT_FRAME_TIME_SECS,
                frame_time_text: None,
                rows_start: bytes.len(),
                rows_start_line: cursor.line,
            });
        }
        let location = cursor.location();
        let word = cursor.word();
        let keyword = &bytes[word.clone()];
        if keyword.eq_ignore_ascii_case(b"ROOT") {
            parse_joint_tree(&mut cursor, &mut joints, &mut joint_texts, warnings)?;
        } else if keyword.eq_ignore_ascii_case(b"JOINT") {
            warnings.push(
                location,
                "JOINT where ROOT belongs; read as ROOT".to_owned(),
            );
            parse_joint_tree(&mut cursor, &mut joints, &mut joint_texts, warnings)?;
        } else if keyword.eq_ignore_ascii_case(b"MOTION") {
            if joints.is_empty() {
                return Err(BvhError {
                    location,
                    message: "expected ROOT before MOTION; the file has no skeleton".to_owned(),
                });
            }
            break;
        } else {
            cursor.position = word.start;
            return Err(cursor.error(format!("expected ROOT or MOTION, found {}", cursor.found())));
        }
    }

    let skeleton = build_skeleton(joints, &cursor)?;

    // Frames: N
    cursor.skip_space();
    let frame_count_location = cursor.location();
    if !cursor.looking_at("Frames") {
        return Err(cursor.error(format!("expected `Frames:`, found {}", cursor.found())));
    }
    cursor.position += "Frames".len();
    cursor.skip_inline_space();
    if cursor.peek() == Some(b':') {
        cursor.position += 1;
    }
    let (declared_frames, frame_count_text) = cursor.whole_number("the number of frames")?;
    cursor.skip_inline_space();

    // Frame Time: T
    cursor.skip_space();
    let mut frame_time_secs = DEFAULT_FRAME_TIME_SECS;
    let mut frame_time_text = None;
    if cursor.looking_at("Frame") {
        cursor.position += "Frame".len();
        cursor.skip_inline_space();
        if !cursor.looking_at("Time") {
            return Err(cursor.error(format!("expected `Frame Time:`, found {}", cursor.found())));
        }
        cursor.position += "Time".len();
        cursor.skip_inline_space();
        if cursor.peek() == Some(b':') {
            cursor.position += 1;
        }
        cursor.skip_inline_space();
        let location = cursor.location();
        // Read as f64: frame times like 0.0083333 deserve full precision.
        let (precise, text) = cursor.number_f64("the frame time in seconds")?;
        if precise > 0.0 && precise.is_finite() {
            frame_time_secs = precise;
        } else {
            warnings.push(
                location,
                format!(
                    "Frame Time is {}; using 1/30 s (30 frames per second)",
                    excerpt(&bytes[text.clone()]),
                ),
            );
        }
        frame_time_text = Some(text);
        cursor.skip_inline_space();
        if !cursor.at_line_end() {
            return Err(cursor.error(format!(
                "expected the end of the Frame Time line, found {}",
                cursor.found()
            )));
        }
        cursor.take_line_break();
    } else if declared_frames > 0 {
        warnings.push(
            cursor.location(),
            "no `Frame Time:` line; using 1/30 s (30 frames per second)".to_owned(),
        );
    }

    // Rows start at the first line holding something.
    loop {
        let line_start = cursor.position;
        cursor.skip_inline_space();
        if !cursor.take_line_break() {
            cursor.position = line_start;
            break;
        }
    }
    Ok(Header {
        skeleton,
        joint_texts,
        declared_frames,
        frame_count_text: Some(frame_count_text),
        frame_count_location,
        frame_time_secs,
        frame_time_text,
        rows_start: cursor.position,
        rows_start_line: cursor.line,
    })
}

fn build_skeleton(joints: Vec<Joint>, cursor: &Cursor) -> Result<Skeleton, BvhError> {
    Skeleton::new(joints).map_err(|error| cursor.error(format!("invalid skeleton: {error}")))
}

/// Reads the name after `ROOT`/`JOINT`: the rest of the line up to a `{`.
fn read_joint_name(
    cursor: &mut Cursor,
    joint_index: usize,
    warnings: &mut Warnings,
) -> Result<(String, Option<Range<usize>>), BvhError> {
    cursor.skip_inline_space();
    let start = cursor.position;
    let start_location = cursor.location();
    while !cursor.at_line_end() && cursor.peek() != Some(b'{') {
        cursor.position += 1;
    }
    let mut end = cursor.position;
    while end > start && cursor.bytes[end - 1].is_ascii_whitespace() {
        end -= 1;
    }
    // The limit holds for the name as kept (invalid UTF-8 becomes longer `U+FFFD`s), so that
    // the name a clean save writes reads back; a longer raw name cannot be shorter as kept.
    let too_long = |length: usize| BvhError {
        location: start_location,
        message: format!(
            "a joint name of {length} bytes ({}); names are at most {MAX_JOINT_NAME_BYTES} bytes",
            quoted_excerpt(&cursor.bytes[start..end]),
        ),
    };
    if end - start > MAX_JOINT_NAME_BYTES {
        return Err(too_long(end - start));
    }
    if end == start {
        let name = format!("Joint{joint_index}");
        warnings.push(
            cursor.location(),
            format!("a joint has no name; calling it {name}"),
        );
        return Ok((name, None));
    }
    let name = cursor.text(&(start..end));
    if name.len() > MAX_JOINT_NAME_BYTES {
        return Err(too_long(name.len()));
    }
    Ok((name, Some(start..end)))
}

fn expect_open_brace(cursor: &mut Cursor, after: &str) -> Result<(), BvhError> {
    cursor.skip_space();
    if cursor.peek() == Some(b'{') {
        cursor.position += 1;
        Ok(())
    } else {
        Err(cursor.error(format!(
            "expected `{{` after {after}, found {}",
            cursor.found()
        )))
    }
}

/// Parses one ROOT block (the keyword already read) without recursion.
fn parse_joint_tree(
    cursor: &mut Cursor,
    joints: &mut Vec<Joint>,
    texts: &mut Vec<JointText>,
    warnings: &mut Warnings,
) -> Result<(), BvhError> {
    let mut open: Vec<OpenJoint> = Vec::new();
    let mut names_seen: std::collections::HashSet<String> = joints
        .iter()
        .filter(|j| !j.is_end_site)
        .map(|j| j.name.clone())
        .collect();

    let start_joint = |cursor: &mut Cursor,
                       joints: &mut Vec<Joint>,
                       texts: &mut Vec<JointText>,
                       open: &mut Vec<OpenJoint>,
                       names_seen: &mut std::collections::HashSet<String>,
                       warnings: &mut Warnings|
     -> Result<(), BvhError> {
        let opened_at = cursor.location();
        let index = joints.len();
        let (name, name_text) = read_joint_name(cursor, index, warnings)?;
        // A `Site` is checked when it closes: as an End Site its name does not count.
        let maybe_end_site = name.eq_ignore_ascii_case("Site") && !open.is_empty();
        if !maybe_end_site && !names_seen.insert(name.clone()) {
            warnings.push(opened_at, format!("joint name `{name}` is used twice"));
        }
        expect_open_brace(cursor, &format!("joint `{name}`"))?;
        let parent = open.last().map(|parent| JointId(parent.index as u32));
        if let Some(parent) = open.last_mut() {
            parent.has_children = true;
        }
        joints.push(Joint {
            name: sanitize_name(name),
            parent,
            offset: Vec3::ZERO,
            channels: Vec::new(),
            is_end_site: false,
        });
        texts.push(JointText {
            name: name_text,
            offset: None,
        });
        open.push(OpenJoint {
            index,
            opened_at,
            has_offset: false,
            has_children: false,
            maybe_end_site,
        });
        Ok(())
    };

    start_joint(cursor, joints, texts, &mut open, &mut names_seen, warnings)?;

    while let Some(current) = open.last() {
        cursor.skip_space();
        let current_index = current.index;
        if cursor.at_end() {
            return Err(cursor.error(format!(
                "expected `}}` closing joint `{}` (opened at {}), found the end of the file",
                joints[current_index].name, current.opened_at
            )));
        }
        let location = cursor.location();
        let word = cursor.word();
        let keyword = &cursor.bytes[word.clone()];
        if keyword == b"}" {
            let closed = open.pop().expect("the loop holds an open joint");
            if closed.maybe_end_site {
                close_site_joint(&closed, joints, texts, &mut names_seen, warnings);
            }
            if !closed.has_offset {
                warnings.push(
                    closed.opened_at,
                    format!(
                        "joint `{}` has no OFFSET; using 0 0 0",
                        joints[closed.index].name
                    ),
                );
            }
        } else if keyword.eq_ignore_ascii_case(b"OFFSET") {
            let (offset, spans) = read_offset(cursor)?;
            if current.has_offset {
                warnings.push(location, "a second OFFSET replaces the first".to_owned());
            }
            joints[current_index].offset = offset;
            texts[current_index].offset = Some(spans);
            if let Some(current) = open.last_mut() {
                current.has_offset = true;
            }
        } else if keyword.eq_ignore_ascii_case(b"CHANNELS") {
            if current.has_children {
                return Err(BvhError {
                    location,
                    message: format!(
                        "CHANNELS of joint `{}` must come before its children",
                        joints[current_index].name
                    ),
                });
            }
            if !joints[current_index].channels.is_empty() {
                return Err(BvhError {
                    location,
                    message: format!(
                        "joint `{}` has a second CHANNELS line",
                        joints[current_index].name
                    ),
                });
            }
            joints[current_index].channels = read_channels(cursor)?;
        } else if keyword.eq_ignore_ascii_case(b"JOINT") {
            start_joint(cursor, joints, texts, &mut open, &mut names_seen, warnings)?;
        } else if keyword.eq_ignore_ascii_case(b"End") || keyword.eq_ignore_ascii_case(b"EndSite") {
            if keyword.eq_ignore_ascii_case(b"End") {
                cursor.skip_inline_space();
                if !cursor.looking_at("Site") {
                    return Err(cursor.error(format!(
                        "expected `Site` after `End`, found {}",
                        cursor.found()
                    )));
                }
                cursor.position += "Site".len();
            }
            // Some exporters write a name or comment after End Site; it carries nothing.
            while !cursor.at_line_end() && cursor.peek() != Some(b'{') {
                cursor.position += 1;
            }
            expect_open_brace(cursor, "End Site")?;
            let parent_name = joints[current_index].name.clone();
            if let Some(current) = open.last_mut() {
                current.has_children = true;
            }
            cursor.skip_space();
            let mut offset = Vec3::ZERO;
            let mut spans = None;
            if cursor.looking_at("OFFSET") {
                cursor.word();
                let (value, text) = read_offset(cursor)?;
                offset = value;
                spans = Some(text);
            } else {
                warnings.push(
                    location,
                    format!("End Site of `{parent_name}` has no OFFSET; using 0 0 0"),
                );
            }
            cursor.skip_space();
            if cursor.peek() != Some(b'}') {
                return Err(cursor.error(format!(
                    "expected `}}` closing End Site, found {}",
                    cursor.found()
                )));
            }
            cursor.position += 1;
            joints.push(Joint {
                name: format!("{parent_name} End"),
                parent: Some(JointId(current_index as u32)),
                offset,
                channels: Vec::new(),
                is_end_site: true,
            });
            texts.push(JointText {
                name: None,
                offset: spans,
            });
        } else {
            cursor.position = word.start;
            let closes_early =
                keyword.eq_ignore_ascii_case(b"MOTION") || keyword.eq_ignore_ascii_case(b"ROOT");
            let expected = if closes_early {
                format!(
                    "expected `}}` closing joint `{}` (opened at {})",
                    joints[current_index].name, current.opened_at
                )
            } else {
                format!(
                    "expected OFFSET, CHANNELS, JOINT, End Site or `}}` in joint `{}`",
                    joints[current_index].name
                )
            };
            return Err(cursor.error(format!("{expected}, found {}", cursor.found())));
        }
    }
    Ok(())
}

/// Closes a joint named `Site`: without channels or children it is an End Site some exporters
/// write as `JOINT Site` with `CHANNELS 0`, and becomes one (named after its parent, as End
/// Sites are); otherwise it stays a joint and its name is checked like any other.
fn close_site_joint(
    closed: &OpenJoint,
    joints: &mut [Joint],
    texts: &mut [JointText],
    names_seen: &mut std::collections::HashSet<String>,
    warnings: &mut Warnings,
) {
    let index = closed.index;
    let parent = joints[index].parent;
    match parent {
        Some(parent) if joints[index].channels.is_empty() && !closed.has_children => {
            let parent_name = joints[parent.index()].name.clone();
            let joint = &mut joints[index];
            joint.is_end_site = true;
            joint.name = format!("{parent_name} End");
            texts[index].name = None;
            warnings.push(
                closed.opened_at,
                format!(
                    "`JOINT Site` without channels or children under `{parent_name}`; read as \
                     its End Site"
                ),
            );
        }
        _ => {
            let name = joints[index].name.clone();
            if !names_seen.insert(name.clone()) {
                warnings.push(
                    closed.opened_at,
                    format!("joint name `{name}` is used twice"),
                );
            }
        }
    }
}

/// Makes a name from the file safe to keep (it came from one line, so only edges matter).
fn sanitize_name(name: String) -> String {
    if crate::motion::skeleton::is_writable_name(&name) {
        name
    } else {
        let cleaned: String = name
            .chars()
            .map(|c| {
                if matches!(c, '{' | '}' | '\r' | '\n') {
                    '_'
                } else {
                    c
                }
            })
            .collect();
        let cleaned = cleaned.trim().to_owned();
        if cleaned.is_empty() {
            "Joint".to_owned()
        } else {
            cleaned
        }
    }
}

fn read_offset(cursor: &mut Cursor) -> Result<(Vec3, [Range<usize>; 3]), BvhError> {
    let (x, x_text) = cursor.number("the OFFSET's x")?;
    let (y, y_text) = cursor.number("the OFFSET's y")?;
    let (z, z_text) = cursor.number("the OFFSET's z")?;
    Ok((Vec3::new(x, y, z), [x_text, y_text, z_text]))
}

fn read_channels(cursor: &mut Cursor) -> Result<Vec<Channel>, BvhError> {
    let count_location = cursor.location();
    let (count, _) = cursor.whole_number("the number of channels")?;
    if count > 6 {
        return Err(BvhError {
            location: count_location,
            message: format!("CHANNELS lists {count} channels; a joint has at most 6"),
        });
    }
    let mut channels = Vec::with_capacity(count as usize);
    for _ in 0..count {
        cursor.skip_space();
        let location = cursor.location();
        let word = cursor.word();
        let name = String::from_utf8_lossy(&cursor.bytes[word.clone()]);
        let Some(channel) = Channel::from_bvh_name(&name) else {
            cursor.position = word.start;
            return Err(BvhError {
                location,
                message: format!(
                    "expected a channel name (Xposition, Yposition, Zposition, Xrotation, \
                     Yrotation or Zrotation), found {}",
                    cursor.found()
                ),
            });
        };
        if channels.contains(&channel) {
            return Err(BvhError {
                location,
                message: format!("channel {} is listed twice", channel.bvh_name()),
            });
        }
        channels.push(channel);
    }
    Ok(channels)
}

/// `1 frame`, `2 frames`.
fn plural(count: u64, noun: &str) -> String {
    if count == 1 {
        format!("1 {noun}")
    } else {
        format!("{count} {noun}s")
    }
}

/// The parsed frame rows.
struct Rows {
    values: Vec<f32>,
    /// Start of each frame's text, then the end of the last frame's text.
    frame_starts: Vec<usize>,
}

fn parse_rows(
    bytes: &[u8],
    header: &Header,
    options: &ReadOptions,
    warnings: &mut Warnings,
) -> Result<Rows, BvhError> {
    let channel_count = header.skeleton.channel_count();
    let start = header.rows_start;
    if channel_count == 0 {
        if header.declared_frames > 0 {
            warnings.push(
                header.frame_count_location,
                "the skeleton has no channels, so its frames hold nothing".to_owned(),
            );
        }
        return Ok(Rows {
            values: Vec::new(),
            frame_starts: vec![start],
        });
    }
    let chunk_count = if options.parallel && bytes.len() - start >= PARALLEL_MIN_BYTES {
        rayon::current_num_threads().max(1)
    } else {
        1
    };
    let rows = parse_rows_fast(bytes, start, channel_count, chunk_count)
        .map_or_else(|| parse_rows_tolerant(bytes, header, warnings), Ok)?;
    let frames = rows.frame_starts.len() - 1;
    if frames as u64 != header.declared_frames {
        warnings.push(
            header.frame_count_location,
            format!(
                "the file declares {} but holds {}; reading {frames}",
                plural(header.declared_frames, "frame"),
                plural(frames as u64, "frame row"),
            ),
        );
    }
    Ok(rows)
}

/// Rows of exactly `channel_count` numbers, one per line, parsed in parallel chunks. Gives
/// `None` at the first line that is anything else, so that the tolerant parser takes over.
fn parse_rows_fast(
    bytes: &[u8],
    start: usize,
    channel_count: usize,
    chunk_count: usize,
) -> Option<Rows> {
    let block = &bytes[start..];
    // Chunk boundaries just after a line feed.
    let mut bounds = vec![start];
    for k in 1..chunk_count {
        let guess = start + block.len() * k / chunk_count;
        let previous = *bounds.last().expect("bounds start with the block start");
        let cut = memchr::memchr(b'\n', &bytes[guess.max(previous)..])
            .map_or(bytes.len(), |offset| guess.max(previous) + offset + 1);
        bounds.push(cut);
    }
    bounds.push(bytes.len());
    bounds.dedup();
    let chunks: Vec<Range<usize>> = bounds.windows(2).map(|pair| pair[0]..pair[1]).collect();
    // Rows each chunk can hold: one per line at most, and never more than its bytes can
    // spell (a value takes at least one byte), so that blank lines under a wide header cannot
    // size the array.
    let row_capacities: Vec<usize> = chunks
        .par_iter()
        .map(|chunk| {
            let text = &bytes[chunk.clone()];
            let lines = memchr::memchr_iter(b'\n', text).count()
                + usize::from(text.last().is_some_and(|&b| b != b'\n'));
            lines.min(text.len() / channel_count + 1)
        })
        .collect();
    let capacity = row_capacities
        .iter()
        .sum::<usize>()
        .checked_mul(channel_count)?;
    let mut values = vec![0.0f32; capacity];
    let mut regions: Vec<&mut [f32]> = Vec::with_capacity(chunks.len());
    let mut rest: &mut [f32] = &mut values;
    for &rows in &row_capacities {
        let (region, tail) = rest.split_at_mut(rows * channel_count);
        regions.push(region);
        rest = tail;
    }
    let chunk_rows: Vec<Option<(usize, Vec<usize>, usize)>> = regions
        .into_par_iter()
        .zip(chunks.par_iter())
        .map(|(region, chunk)| parse_chunk_fast(bytes, chunk.clone(), channel_count, region))
        .collect();
    let mut frame_starts = Vec::new();
    let mut written = 0;
    let mut region_start = 0;
    let mut end_of_last_row = start;
    for (rows, &row_capacity) in chunk_rows.into_iter().zip(&row_capacities) {
        let (frames, starts, last_row_end) = rows?;
        if frames > 0 {
            if region_start != written {
                values.copy_within(region_start..region_start + frames * channel_count, written);
            }
            written += frames * channel_count;
            end_of_last_row = last_row_end;
        }
        frame_starts.extend(starts);
        region_start += row_capacity * channel_count;
    }
    values.truncate(written);
    frame_starts.push(end_of_last_row);
    Some(Rows {
        values,
        frame_starts,
    })
}

/// Parses one chunk of whole lines into `out`; `(frames, frame starts, end of the last row)`.
fn parse_chunk_fast(
    bytes: &[u8],
    chunk: Range<usize>,
    channel_count: usize,
    out: &mut [f32],
) -> Option<(usize, Vec<usize>, usize)> {
    let mut frame_starts = Vec::new();
    let mut frames = 0;
    let mut line_start = chunk.start;
    let mut last_row_end = chunk.start;
    while line_start < chunk.end {
        let line_end = memchr::memchr(b'\n', &bytes[line_start..chunk.end])
            .map_or(chunk.end, |offset| line_start + offset);
        let row = out.get_mut(frames * channel_count..(frames + 1) * channel_count);
        let mut count = 0;
        let mut position = line_start;
        if let Some(row) = row {
            loop {
                while position < line_end {
                    match bytes[position] {
                        b' ' | b'\t' => position += 1,
                        // The CR of a CRLF, or of a last line without LF.
                        b'\r' if position + 1 == line_end => position += 1,
                        // A lone CR is a line break, as in the tolerant parser: leave it that.
                        b'\r' => return None,
                        _ => break,
                    }
                }
                if position >= line_end {
                    break;
                }
                if count == channel_count {
                    return None;
                }
                match scan_number(bytes, position, line_end) {
                    Scanned::Number(value, end) => {
                        row[count] = value;
                        count += 1;
                        position = end;
                    }
                    _ => return None,
                }
            }
        } else if bytes[line_start..line_end]
            .iter()
            .any(|b| !b.is_ascii_whitespace())
        {
            return None;
        }
        let next = (line_end + 1).min(chunk.end);
        if count == channel_count {
            frame_starts.push(line_start);
            frames += 1;
            last_row_end = next;
        } else if count != 0 {
            return None;
        }
        line_start = next;
        if line_end == chunk.end {
            break;
        }
    }
    Some((frames, frame_starts, last_row_end))
}

/// Parses rows one line at a time, accepting frames wrapped over several lines and turning
/// short, long and trailing rows into warnings.
fn parse_rows_tolerant(
    bytes: &[u8],
    header: &Header,
    warnings: &mut Warnings,
) -> Result<Rows, BvhError> {
    let channel_count = header.skeleton.channel_count();
    let mut values: Vec<f32> = Vec::new();
    let mut frame_starts: Vec<usize> = Vec::new();
    let mut line_values: Vec<f32> = Vec::new();
    // The frame being gathered: its first line's start and location, and its value count.
    let mut pending: Option<(usize, Location)> = None;
    let mut pending_count = 0;
    let mut end_of_last_row = header.rows_start;
    let mut line_number = header.rows_start_line;
    let mut line_start = header.rows_start;

    let location_of = |line_start: usize, line: u32, position: usize| Location {
        line,
        column: bytes[line_start..position]
            .iter()
            .filter(|&&byte| byte & 0xC0 != 0x80)
            .count() as u32
            + 1,
    };

    while line_start < bytes.len() {
        let line_end = memchr::memchr2(b'\n', b'\r', &bytes[line_start..])
            .map_or(bytes.len(), |offset| line_start + offset);
        let next_line = match bytes.get(line_end) {
            Some(b'\r') if bytes.get(line_end + 1) == Some(&b'\n') => line_end + 2,
            Some(_) => line_end + 1,
            None => line_end,
        };
        let frames_so_far = frame_starts.len() as u64;
        let expecting_frames = frames_so_far < header.declared_frames || pending.is_some();

        line_values.clear();
        let mut position = line_start;
        let mut junk: Option<usize> = None;
        loop {
            while position < line_end && is_inline_space(bytes[position]) {
                position += 1;
            }
            if position >= line_end {
                break;
            }
            match scan_number(bytes, position, line_end) {
                Scanned::Number(value, end) => {
                    line_values.push(value);
                    position = end;
                }
                Scanned::NotFinite(end) => {
                    if expecting_frames {
                        return Err(BvhError {
                            location: location_of(line_start, line_number, position),
                            message: format!(
                                "frame {} holds {}; motion values must be finite numbers",
                                frames_so_far + 1,
                                quoted_excerpt(&bytes[position..end])
                            ),
                        });
                    }
                    junk = Some(position);
                    break;
                }
                Scanned::NotANumber(end) => {
                    if expecting_frames {
                        return Err(BvhError {
                            location: location_of(line_start, line_number, position),
                            message: format!(
                                "expected a number in frame {}, found {}",
                                frames_so_far + 1,
                                quoted_excerpt(&bytes[position..end])
                            ),
                        });
                    }
                    junk = Some(position);
                    break;
                }
            }
        }
        let count = line_values.len();
        if junk.is_none() && count == 0 {
            line_start = next_line;
            line_number += 1;
            continue;
        }
        let line_location = location_of(line_start, line_number, line_start);
        if !expecting_frames && (junk.is_some() || count != channel_count) {
            warnings.push(
                line_location,
                format!(
                    "text after the last frame is ignored (this line holds {}, a frame has {channel_count} values)",
                    if junk.is_some() { "words".to_owned() } else { format!("{count} values") }
                ),
            );
            break;
        }
        // A row that overflows an unfinished frame means that frame's row was short.
        if let Some((_, location)) = pending
            && pending_count + count > channel_count
        {
            warnings.push(
                location,
                format!("a frame row has {pending_count} of {channel_count} values; it is ignored"),
            );
            values.truncate(frame_starts.len() * channel_count);
            pending = None;
            pending_count = 0;
        }
        if pending.is_none() {
            pending = Some((line_start, line_location));
        }
        let room = channel_count - pending_count;
        if count > room {
            warnings.push(
                line_location,
                format!(
                    "a frame row has {count} values where a frame has {channel_count}; ignoring the last {}",
                    count - room
                ),
            );
        }
        values.extend_from_slice(&line_values[..count.min(room)]);
        pending_count += count.min(room);
        if pending_count == channel_count {
            let (start, _) = pending.take().expect("a frame is being gathered");
            frame_starts.push(start);
            pending_count = 0;
            end_of_last_row = next_line;
        }
        line_start = next_line;
        line_number += 1;
    }
    if let Some((_, location)) = pending {
        warnings.push(
            location,
            format!(
                "the last frame row has {pending_count} of {channel_count} values; it is ignored"
            ),
        );
        values.truncate(frame_starts.len() * channel_count);
    }
    frame_starts.push(end_of_last_row);
    Ok(Rows {
        values,
        frame_starts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIMPLE: &str = "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n\tJOINT Spine\n\t{\n\t\tOFFSET 0 10 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 5 0\n\t\t}\n\t}\n}\nMOTION\nFrames: 2\nFrame Time: 0.5\n1 2 3 4 5 6 7 8 9\n10 11 12 13 14 15 16 17 18\n";

    #[test]
    fn a_simple_file_reads_its_skeleton_and_frames() {
        let loaded = read_bvh(SIMPLE).expect("valid");
        assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
        let skeleton = &loaded.clip.skeleton;
        assert_eq!(skeleton.joints().len(), 3);
        assert_eq!(skeleton.channel_count(), 9);
        assert_eq!(loaded.clip.motion.frame_count(), 2);
        assert_eq!(loaded.clip.motion.frame(1)[8], 18.0);
        assert_eq!(loaded.clip.motion.frame_time_secs(), 0.5);
        assert!(skeleton.joints()[2].is_end_site);
        assert_eq!(loaded.source.frame_text(1), b"10 11 12 13 14 15 16 17 18\n");
    }

    #[test]
    fn a_joint_name_is_at_most_a_kibibyte_as_kept_so_a_clean_save_reads_back() {
        let file = |name: &[u8]| {
            let mut bytes = b"HIERARCHY\nROOT ".to_vec();
            bytes.extend_from_slice(name);
            bytes.extend_from_slice(
                b"\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n\
                  MOTION\nFrames: 1\nFrame Time: 0.1\n5\n",
            );
            bytes
        };
        let longest = read_bvh(file(&[b'N'; 1024])).expect("1024 bytes is a name");
        let clean = crate::bvh::write_bvh(&longest.clip, None, crate::bvh::FrameOrigin::New);
        assert_eq!(read_bvh(clean).expect("reads back").clip, longest.clip);
        assert!(read_bvh(file(&[b'N'; 1025])).is_err());
        // 400 bytes of invalid UTF-8 are 1200 bytes of U+FFFD as kept: too long to write back.
        let error = read_bvh(file(&[0xFF; 400])).expect_err("too long as kept");
        assert!(
            error.message.contains("a joint name of 1200 bytes"),
            "{error}"
        );
    }

    #[test]
    fn a_frame_time_beyond_f32_reads_back_as_written() {
        // The editor takes any positive finite Frame Time; a saved file must read back.
        let mut clip = read_bvh(SIMPLE).expect("valid").clip;
        clip.motion.set_frame_time_secs(1.0e300).expect("finite");
        let written = crate::bvh::write_bvh(&clip, None, crate::bvh::FrameOrigin::New);
        let reread = read_bvh(written).expect("a written file reads back");
        assert_eq!(reread.clip, clip);
        let text = SIMPLE.replace("Frame Time: 0.5", "Frame Time: 1e39");
        let loaded = read_bvh(text).expect("finite in f64");
        assert_eq!(loaded.clip.motion.frame_time_secs(), 1.0e39);
        let text = SIMPLE.replace("Frame Time: 0.5", "Frame Time: 1e400");
        let error = read_bvh(text).expect_err("not finite");
        assert!(error.to_string().contains("not a finite number"), "{error}");
    }

    #[test]
    fn a_lone_carriage_return_in_frame_rows_is_a_line_break() {
        // Clean rows take the fast parser; a CR inside one must not read as a space there.
        let header = SIMPLE.split("1 2 3").next().expect("header");
        let text = format!("{header}1 2 3 4 5 6 7 8 9\n10 11 12 13 14 15\r16 17 18\n")
            .replace("Frames: 2", "Frames: 1");
        let loaded = read_bvh(text.clone()).expect("valid");
        assert_eq!(
            loaded.clip.motion.frame_count(),
            1,
            "the rest is text after the frames"
        );
        assert!(
            loaded.warnings[0]
                .to_string()
                .contains("text after the last frame"),
            "{:?}",
            loaded.warnings
        );
        // With two frames declared, the two lines are one wrapped frame.
        let two = read_bvh(text.replace("Frames: 1", "Frames: 2")).expect("valid");
        assert!(two.warnings.is_empty(), "{:?}", two.warnings);
        let second: Vec<f32> = (10..19).map(|value| value as f32).collect();
        assert_eq!(two.clip.motion.frame(1), &second[..]);
    }

    #[test]
    fn fast_and_tolerant_row_parsers_agree() {
        let mut text = String::from(SIMPLE.split("MOTION").next().expect("header"));
        text.push_str("MOTION\nFrames: 3000\nFrame Time: 0.01\n");
        for frame in 0..3000 {
            let row: Vec<String> = (0..9).map(|c| format!("{}.{c}5", frame % 97)).collect();
            text.push_str(&row.join(" "));
            text.push_str(if frame % 3 == 0 { "\r\n" } else { "\n" });
        }
        let fast = read_bvh(text.clone()).expect("valid");
        let header = parse_header(text.as_bytes(), &mut Warnings::default()).expect("header");
        let tolerant =
            parse_rows_tolerant(text.as_bytes(), &header, &mut Warnings::default()).expect("rows");
        assert_eq!(fast.clip.motion.values(), &tolerant.values[..]);
        assert_eq!(fast.source.frame_starts, tolerant.frame_starts);
        for chunks in [1, 2, 3, 7] {
            let rows =
                parse_rows_fast(text.as_bytes(), header.rows_start, 9, chunks).expect("regular");
            assert_eq!(rows.values, tolerant.values, "{chunks} chunks");
            assert_eq!(rows.frame_starts, tolerant.frame_starts, "{chunks} chunks");
        }
    }
}

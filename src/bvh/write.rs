//! Writing BVH: faithful to the file a clip was read from, clean and standard otherwise.
//!
//! With the source text at hand and the same skeleton structure, the writer copies the file
//! and replaces only the text of what changed: a renamed joint's name, an edited OFFSET
//! number, the frame count or frame time, and in a changed frame row only the numbers whose
//! value changed. An unedited clip is written back byte for byte. Otherwise it writes a clean
//! layout (tabs, `End Site`, shortest exact numbers) that Blender, three.js and this reader
//! accept.

use std::io::Write;
use std::ops::Range;
use std::path::Path;

use crate::bvh::number::{Scanned, format_f32, format_f64, is_inline_space, scan_number};
use crate::bvh::source::{LineEnding, SourceText};
use crate::motion::{Clip, Skeleton};

/// Deepest indentation the clean layout writes; deeper joints are not indented further.
const MAX_INDENT: usize = 64;

/// Which source frame each written frame comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameOrigin {
    /// Frame `n` is source frame `n`.
    Same,
    /// Frame `n` is source frame `n + first` (a trimmed clip).
    From(usize),
    /// No frame comes from the source (resampled or new motion).
    New,
}

/// The BVH text of `clip`, faithful to `source` where there is one.
pub fn write_bvh(clip: &Clip, source: Option<&SourceText>, origin: FrameOrigin) -> Vec<u8> {
    match source.and_then(|source| FaithfulPlan::new(clip, source)) {
        Some(plan) => plan.write(clip, origin),
        None => write_clean(clip, source.map_or(LineEnding::Lf, SourceText::line_ending)),
    }
}

/// Writes `bytes` to `path` without ever leaving a half-written file: the data goes to a new
/// file beside it, is flushed to disk, and then replaces the target in one rename.
pub fn save_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let directory = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent.to_owned(),
        _ => std::path::PathBuf::from("."),
    };
    let file_name = path
        .file_name()
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file path"))?;
    let permissions = std::fs::metadata(path)
        .ok()
        .map(|metadata| metadata.permissions());
    let mut attempt = 0u32;
    let (temporary_path, mut file) = loop {
        let mut name = std::ffi::OsString::from(".");
        name.push(file_name);
        name.push(format!(".{}-{attempt}.tmp", std::process::id()));
        let candidate = directory.join(name);
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&candidate)
        {
            Ok(file) => break (candidate, file),
            Err(error) if error.kind() == std::io::ErrorKind::AlreadyExists && attempt < 100 => {
                attempt += 1;
            }
            Err(error) => return Err(error),
        }
    };
    let result = (|| {
        file.write_all(bytes)?;
        file.sync_all()?;
        if let Some(permissions) = permissions {
            std::fs::set_permissions(&temporary_path, permissions)?;
        }
        drop(file);
        std::fs::rename(&temporary_path, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary_path);
    }
    result
}

/// The header replacements of a faithful write.
struct FaithfulPlan<'a> {
    source: &'a SourceText,
    header_patches: Vec<(Range<usize>, String)>,
}

impl<'a> FaithfulPlan<'a> {
    /// Plans a faithful write, or `None` when the text cannot express the clip by patching.
    fn new(clip: &Clip, source: &'a SourceText) -> Option<FaithfulPlan<'a>> {
        let original = source.skeleton();
        if !clip.skeleton.same_structure(original) {
            return None;
        }
        let mut patches = Vec::new();
        for ((now, before), text) in clip
            .skeleton
            .joints()
            .iter()
            .zip(original.joints())
            .zip(&source.joints)
        {
            if now.name != before.name && !now.is_end_site {
                patches.push((text.name.clone()?, now.name.clone()));
            }
            for axis in 0..3 {
                if now.offset[axis].to_bits() != before.offset[axis].to_bits() {
                    let spans = text.offset.as_ref()?;
                    patches.push((spans[axis].clone(), format_f32(now.offset[axis])));
                }
            }
        }
        let frame_count = clip.motion.frame_count();
        if frame_count != source.frame_count {
            patches.push((source.frame_count_text.clone()?, frame_count.to_string()));
        }
        let frame_time = clip.motion.frame_time_secs();
        if frame_time != source.frame_time_secs {
            patches.push((source.frame_time_text.clone()?, format_f64(frame_time)));
        }
        patches.sort_by_key(|(range, _)| range.start);
        Some(FaithfulPlan {
            source,
            header_patches: patches,
        })
    }

    fn write(&self, clip: &Clip, origin: FrameOrigin) -> Vec<u8> {
        let source = self.source;
        let bytes = source.bytes();
        let mut out = Vec::with_capacity(bytes.len());
        let motion = &clip.motion;
        let frame_count = motion.frame_count();
        // Rows ignored before frame 0 stay only before frame 0 itself (before another frame
        // they would join its rows).
        let first_is_source_first = frame_count > 0
            && source.frame_count > 0
            && matches!(origin, FrameOrigin::Same | FrameOrigin::From(0));
        let header_end = if first_is_source_first {
            source.header_end()
        } else {
            source.rows_start()
        };
        let mut copied_to = 0;
        for (range, text) in &self.header_patches {
            out.extend_from_slice(&bytes[copied_to..range.start]);
            push_token(&mut out, text);
            copied_to = range.end;
        }
        out.extend_from_slice(&bytes[copied_to..header_end]);

        let line_ending = source.line_ending().as_str().as_bytes();
        for frame in 0..frame_count {
            let source_frame = match origin {
                FrameOrigin::Same => Some(frame),
                FrameOrigin::From(first) => first.checked_add(frame),
                FrameOrigin::New => None,
            }
            .filter(|&source_frame| source_frame < source.frame_count);
            let values = motion.frame(frame);
            match source_frame {
                Some(source_frame) => {
                    rewrite_row(source.frame_text(source_frame), values, &mut out);
                }
                None => write_row(values, &mut out),
            }
            let ends_line = matches!(out.last(), Some(b'\n' | b'\r'));
            if !ends_line && frame + 1 < frame_count {
                out.extend_from_slice(line_ending);
            }
            if source_frame.is_none() && frame + 1 == frame_count {
                out.extend_from_slice(line_ending);
            }
        }
        out.extend_from_slice(&bytes[source.frame_starts[source.frame_count]..]);
        out
    }
}

/// Appends a replacement token. A number glued to the one before it (`0.0-7.5`) was told apart
/// by its sign; a replacement without a sign gets a space, or the two would read as one.
fn push_token(out: &mut Vec<u8>, text: &str) {
    let glued = out
        .last()
        .is_some_and(|&byte| byte.is_ascii_digit() || byte == b'.');
    if glued && !text.starts_with(['-', '+']) {
        out.push(b' ');
    }
    out.extend_from_slice(text.as_bytes());
}

/// Copies a frame's text, replacing only the numbers whose value changed.
fn rewrite_row(text: &[u8], values: &[f32], out: &mut Vec<u8>) {
    let mut copied_to = 0;
    let mut position = 0;
    let mut channel = 0;
    let start_length = out.len();
    while position < text.len() && channel < values.len() {
        if is_inline_space(text[position]) || matches!(text[position], b'\n' | b'\r') {
            position += 1;
            continue;
        }
        match scan_number(text, position, text.len()) {
            Scanned::Number(value, end) => {
                if value.to_bits() != values[channel].to_bits() {
                    out.extend_from_slice(&text[copied_to..position]);
                    push_token(out, &format_f32(values[channel]));
                    copied_to = end;
                }
                channel += 1;
                position = end;
            }
            _ => break,
        }
    }
    if channel < values.len() {
        // Not a row this reader produced; write the values cleanly instead.
        out.truncate(start_length);
        write_row(values, out);
        let line_break = text
            .iter()
            .rposition(|&b| b != b'\n' && b != b'\r')
            .map_or(0, |p| p + 1);
        out.extend_from_slice(&text[line_break..]);
        return;
    }
    out.extend_from_slice(&text[copied_to..]);
}

/// Values separated by spaces, without a line break.
fn write_row(values: &[f32], out: &mut Vec<u8>) {
    for (index, value) in values.iter().enumerate() {
        if index > 0 {
            out.push(b' ');
        }
        out.extend_from_slice(format_f32(*value).as_bytes());
    }
}

fn indent(out: &mut Vec<u8>, depth: usize) {
    out.extend(std::iter::repeat_n(b'\t', depth.min(MAX_INDENT)));
}

fn write_offset(out: &mut Vec<u8>, offset: glam::Vec3) {
    let text = format!(
        "OFFSET {} {} {}",
        format_f32(offset.x),
        format_f32(offset.y),
        format_f32(offset.z)
    );
    out.extend_from_slice(text.as_bytes());
}

/// Writes the hierarchy in a standard layout, iteratively (skeletons can be very deep).
fn write_hierarchy(skeleton: &Skeleton, out: &mut Vec<u8>, newline: &[u8]) {
    out.extend_from_slice(b"HIERARCHY");
    out.extend_from_slice(newline);
    // Open joints, innermost last.
    let mut open: Vec<usize> = Vec::new();
    for (index, joint) in skeleton.joints().iter().enumerate() {
        let parent = joint.parent.map(|parent| parent.index());
        while open.last().copied() != parent {
            let Some(_) = open.pop() else { break };
            indent(out, open.len());
            out.push(b'}');
            out.extend_from_slice(newline);
        }
        let depth = open.len();
        indent(out, depth);
        if joint.is_end_site {
            out.extend_from_slice(b"End Site");
        } else if parent.is_none() {
            out.extend_from_slice(b"ROOT ");
            out.extend_from_slice(joint.name.as_bytes());
        } else {
            out.extend_from_slice(b"JOINT ");
            out.extend_from_slice(joint.name.as_bytes());
        }
        out.extend_from_slice(newline);
        indent(out, depth);
        out.push(b'{');
        out.extend_from_slice(newline);
        indent(out, depth + 1);
        write_offset(out, joint.offset);
        out.extend_from_slice(newline);
        if !joint.is_end_site {
            indent(out, depth + 1);
            out.extend_from_slice(format!("CHANNELS {}", joint.channels.len()).as_bytes());
            for channel in &joint.channels {
                out.push(b' ');
                out.extend_from_slice(channel.bvh_name().as_bytes());
            }
            out.extend_from_slice(newline);
        }
        open.push(index);
    }
    while open.pop().is_some() {
        indent(out, open.len());
        out.push(b'}');
        out.extend_from_slice(newline);
    }
}

/// The clean, standard layout of a clip.
fn write_clean(clip: &Clip, line_ending: LineEnding) -> Vec<u8> {
    let newline = line_ending.as_str().as_bytes();
    let motion = &clip.motion;
    let mut out = Vec::with_capacity(motion.values().len() * 10 + 4096);
    write_hierarchy(&clip.skeleton, &mut out, newline);
    out.extend_from_slice(b"MOTION");
    out.extend_from_slice(newline);
    out.extend_from_slice(format!("Frames: {}", motion.frame_count()).as_bytes());
    out.extend_from_slice(newline);
    out.extend_from_slice(
        format!("Frame Time: {}", format_f64(motion.frame_time_secs())).as_bytes(),
    );
    out.extend_from_slice(newline);
    for frame in 0..motion.frame_count() {
        write_row(motion.frame(frame), &mut out);
        out.extend_from_slice(newline);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::read::read_bvh;

    const FILE: &str = "HIERARCHY\r\nROOT Hips {\r\n  OFFSET 0.0 0.0 0.0\r\n  CHANNELS 3 Xposition Yposition Zposition\r\n  End Site {\r\n    OFFSET 0 1.50 0\r\n  }\r\n}\r\nMOTION\r\nFrames: 2\r\nFrame Time: .5\r\n1.000 2.000 -0\r\n4.0\t5.0 6.0";

    #[test]
    fn an_unedited_clip_is_written_back_byte_for_byte() {
        let loaded = read_bvh(FILE).expect("valid");
        let written = write_bvh(&loaded.clip, Some(&loaded.source), FrameOrigin::Same);
        assert_eq!(String::from_utf8_lossy(&written), FILE);
    }

    #[test]
    fn an_edit_changes_only_the_numbers_it_touched() {
        let loaded = read_bvh(FILE).expect("valid");
        let mut clip = loaded.clip.clone();
        clip.motion.frame_mut(1)[1] = 7.25;
        let written = write_bvh(&clip, Some(&loaded.source), FrameOrigin::Same);
        assert_eq!(
            String::from_utf8_lossy(&written),
            FILE.replace("4.0\t5.0 6.0", "4.0\t7.25 6.0")
        );
    }

    #[test]
    fn an_edited_number_glued_to_the_one_before_stays_a_separate_number() {
        let file = FILE
            .replace("OFFSET 0 1.50 0", "OFFSET 0 1.50-2")
            .replace("1.000 2.000 -0", "1.000 2.000-0");
        let loaded = read_bvh(file).expect("valid");
        let mut clip = loaded.clip.clone();
        clip.motion.frame_mut(0)[2] = 3.0;
        let mut joints = clip.skeleton.joints().to_vec();
        joints[1].offset.z = 4.0;
        clip.skeleton = crate::motion::Skeleton::new(joints).expect("valid");
        let written = write_bvh(&clip, Some(&loaded.source), FrameOrigin::Same);
        let text = String::from_utf8_lossy(&written);
        assert!(
            text.contains("OFFSET 0 1.50 4") && text.contains("1.000 2.000 3\r\n"),
            "{text}"
        );
        assert_eq!(read_bvh(written).expect("reads back").clip, clip);
    }

    #[test]
    fn a_trimmed_clip_keeps_its_rows_and_fixes_the_frame_count() {
        let loaded = read_bvh(FILE).expect("valid");
        let clip = Clip::new(
            loaded.clip.skeleton.clone(),
            crate::motion::Motion::new(0.5, 3, loaded.clip.motion.frame(1).to_vec())
                .expect("one frame"),
        )
        .expect("fits");
        let written = write_bvh(&clip, Some(&loaded.source), FrameOrigin::From(1));
        let text = String::from_utf8_lossy(&written);
        assert!(
            text.ends_with("Frames: 1\r\nFrame Time: .5\r\n4.0\t5.0 6.0"),
            "{text}"
        );
    }

    #[test]
    fn rows_ignored_before_the_first_frame_go_with_it_when_trimmed() {
        // `1 2` is a short row the reader ignores (the next row overflows it); before the
        // wrapped second frame it would join that frame's rows.
        let file = FILE.replace(
            "Frames: 2\r\nFrame Time: .5\r\n1.000 2.000 -0\r\n4.0\t5.0 6.0",
            "Frames: 3\r\nFrame Time: .5\r\n1 2\r\n1 2 3\r\n4\r\n5 6\r\n7 8 9\r\n",
        );
        let loaded = read_bvh(file.clone()).expect("valid");
        assert_eq!(
            loaded.clip.motion.values(),
            [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]
        );
        let unedited = write_bvh(&loaded.clip, Some(&loaded.source), FrameOrigin::Same);
        assert_eq!(String::from_utf8_lossy(&unedited), file);
        let trimmed = crate::motion::operations::trim(&loaded.clip, 1..3);
        let written = write_bvh(&trimmed, Some(&loaded.source), FrameOrigin::From(1));
        let text = String::from_utf8_lossy(&written).into_owned();
        assert!(
            text.ends_with("Frames: 2\r\nFrame Time: .5\r\n4\r\n5 6\r\n7 8 9\r\n"),
            "{text}"
        );
        assert_eq!(read_bvh(written).expect("reads back").clip, trimmed);
    }

    #[test]
    fn the_clean_layout_reads_back_to_the_same_clip() {
        let loaded = read_bvh(FILE).expect("valid");
        let written = write_bvh(&loaded.clip, None, FrameOrigin::New);
        let text = String::from_utf8_lossy(&written);
        assert!(
            text.starts_with("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xposition"),
            "{text}"
        );
        assert!(text.contains("\tEnd Site\n\t{\n\t\tOFFSET 0 1.5 0\n\t}\n}\nMOTION\nFrames: 2\nFrame Time: 0.5\n1 2 -0\n"), "{text}");
        let again = read_bvh(written).expect("valid");
        assert_eq!(again.clip, loaded.clip);
        assert!(again.warnings.is_empty());
    }

    #[test]
    fn saving_replaces_the_target_and_leaves_no_temporary_file() {
        let directory = tempfile::tempdir().expect("temporary directory");
        let path = directory.path().join("take.bvh");
        std::fs::write(&path, "old").expect("write");
        save_atomically(&path, b"new contents").expect("save");
        assert_eq!(std::fs::read(&path).expect("read"), b"new contents");
        let names: Vec<_> = std::fs::read_dir(directory.path()).expect("list").collect();
        assert_eq!(names.len(), 1);
        let missing = directory.path().join("no such folder").join("take.bvh");
        assert!(save_atomically(&missing, b"x").is_err());
    }
}

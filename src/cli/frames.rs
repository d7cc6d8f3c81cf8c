//! Frame selections given on the command line: `0,10,20`, `0..100`, `0..=99`, `10..`, `..`.

use std::ops::Range;
use std::str::FromStr;

/// A set of frames named on the command line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FrameSelection {
    /// Listed frames, in the order given.
    List(Vec<usize>),
    /// A range; `end` is excluded, `None` means up to the last frame.
    Range {
        /// First frame.
        start: usize,
        /// One past the last frame, or `None` for the end of the clip.
        end: Option<usize>,
    },
}

impl FromStr for FrameSelection {
    type Err = String;

    fn from_str(text: &str) -> Result<FrameSelection, String> {
        let text = text.trim();
        let number = |part: &str| -> Result<usize, String> {
            part.trim()
                .parse::<usize>()
                .map_err(|_| format!("`{part}` is not a frame number"))
        };
        if let Some((start, end)) = text.split_once("..") {
            let start = if start.trim().is_empty() {
                0
            } else {
                number(start)?
            };
            let end = if let Some(inclusive) = end.strip_prefix('=') {
                Some(number(inclusive)? + 1)
            } else if end.trim().is_empty() {
                None
            } else {
                Some(number(end)?)
            };
            if end.is_some_and(|end| end < start) {
                return Err(format!("the range `{text}` ends before it starts"));
            }
            return Ok(FrameSelection::Range { start, end });
        }
        let frames = text.split(',').map(number).collect::<Result<Vec<_>, _>>()?;
        Ok(FrameSelection::List(frames))
    }
}

impl FrameSelection {
    /// The frames of a clip with `frame_count` frames; a range is clipped to the clip, a listed
    /// frame past the end is an error.
    pub fn frames(&self, frame_count: usize) -> Result<Vec<usize>, String> {
        match self {
            FrameSelection::List(frames) => {
                if let Some(&frame) = frames.iter().find(|&&frame| frame >= frame_count) {
                    return Err(format!(
                        "frame {frame} is past the last frame ({})",
                        last_frame_text(frame_count)
                    ));
                }
                Ok(frames.clone())
            }
            FrameSelection::Range { .. } => Ok(self.range(frame_count)?.collect()),
        }
    }

    /// The selection as one range within a clip of `frame_count` frames.
    pub fn range(&self, frame_count: usize) -> Result<Range<usize>, String> {
        match *self {
            FrameSelection::Range { start, end } => {
                let end = end.unwrap_or(frame_count).min(frame_count);
                Ok(start.min(end)..end)
            }
            FrameSelection::List(ref frames) if frames.len() == 1 => {
                let frame = frames[0];
                if frame >= frame_count {
                    return Err(format!(
                        "frame {frame} is past the last frame ({})",
                        last_frame_text(frame_count)
                    ));
                }
                Ok(frame..frame + 1)
            }
            FrameSelection::List(_) => Err("expected a range like `10..20`, not a list".to_owned()),
        }
    }
}

fn last_frame_text(frame_count: usize) -> String {
    match frame_count {
        0 => "the file has no frames".to_owned(),
        count => (count - 1).to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_and_ranges_parse() {
        assert_eq!("0,10,20".parse(), Ok(FrameSelection::List(vec![0, 10, 20])));
        assert_eq!(
            "0..100".parse(),
            Ok(FrameSelection::Range {
                start: 0,
                end: Some(100)
            })
        );
        assert_eq!(
            "0..=99".parse(),
            Ok(FrameSelection::Range {
                start: 0,
                end: Some(100)
            })
        );
        assert_eq!(
            "10..".parse(),
            Ok(FrameSelection::Range {
                start: 10,
                end: None
            })
        );
        assert!("5..2".parse::<FrameSelection>().is_err());
        assert!("a,b".parse::<FrameSelection>().is_err());
    }

    #[test]
    fn ranges_clip_to_the_clip_and_lists_do_not() {
        let all: FrameSelection = "..".parse().expect("valid");
        assert_eq!(all.frames(3), Ok(vec![0, 1, 2]));
        let long: FrameSelection = "1..100".parse().expect("valid");
        assert_eq!(long.range(5), Ok(1..5));
        let listed: FrameSelection = "1,7".parse().expect("valid");
        assert!(listed.frames(5).is_err());
    }
}

//! Videos through `ffmpeg`: rendered pictures piped into it as raw RGBA, encoded as the file's
//! extension says (H.264 in an MP4) in `yuv420p`, which players everywhere open. A writer
//! dropped before [`VideoWriter::finish`] stops `ffmpeg`.

use std::collections::VecDeque;
use std::io::{BufRead, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};

use crate::render::Picture;

/// How many of the last lines `ffmpeg` wrote on its error output a failure reports.
const KEPT_MESSAGE_LINES: usize = 3;

/// Why a video could not be written.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    /// `ffmpeg` could not be started (most often: it is not installed).
    #[error("cannot run ffmpeg ({0}); install ffmpeg to write a video, or write a .gif")]
    NoFfmpeg(std::io::Error),
    /// A picture was not the size the video was started with.
    #[error("a video frame must be {0}x{1} pixels, as the first was")]
    Size(u32, u32),
    /// `ffmpeg` stopped or ended with an error.
    #[error("ffmpeg could not write the video: {0}")]
    Failed(String),
}

/// Writes pictures as the frames of a video, through `ffmpeg`.
pub struct VideoWriter {
    child: Child,
    input: Option<ChildStdin>,
    /// The last lines `ffmpeg` wrote on its error output, read on a thread of their own.
    messages: Option<std::thread::JoinHandle<VecDeque<String>>>,
    size: (u32, u32),
    /// Whether `ffmpeg` was waited for.
    ended: bool,
}

impl VideoWriter {
    /// Starts `ffmpeg` writing `path` (replacing it) from `width` by `height` pictures shown
    /// `fps` a second.
    pub fn start(
        path: &Path,
        width: u32,
        height: u32,
        fps: f64,
    ) -> Result<VideoWriter, VideoError> {
        let mut child = Command::new("ffmpeg")
            .args(["-y", "-nostats", "-loglevel", "error"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgba", "-s"])
            .arg(format!("{width}x{height}"))
            .arg("-r")
            .arg(format!("{fps}"))
            .args(["-i", "-", "-pix_fmt", "yuv420p"])
            // Even sides, which yuv420p needs.
            .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
            .arg(path)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(VideoError::NoFfmpeg)?;
        let input = child.stdin.take();
        let messages = child.stderr.take().map(|error_output| {
            std::thread::spawn(move || {
                let mut lines = VecDeque::new();
                for line in std::io::BufReader::new(error_output)
                    .lines()
                    .map_while(Result::ok)
                {
                    if lines.len() == KEPT_MESSAGE_LINES {
                        lines.pop_front();
                    }
                    lines.push_back(line);
                }
                lines
            })
        });
        Ok(VideoWriter {
            child,
            input,
            messages,
            size: (width, height),
            ended: false,
        })
    }

    /// Adds `picture` as the next frame.
    pub fn push(&mut self, picture: &Picture) -> Result<(), VideoError> {
        if (picture.width, picture.height) != self.size {
            return Err(VideoError::Size(self.size.0, self.size.1));
        }
        let written = match self.input.as_mut() {
            Some(input) => input.write_all(&picture.rgba),
            None => Err(std::io::ErrorKind::BrokenPipe.into()),
        };
        match written {
            Ok(()) => Ok(()),
            // ffmpeg stopped reading: what it said says why.
            Err(error) => Err(self.end().err().unwrap_or(VideoError::Failed(format!(
                "it stopped reading the frames ({error})"
            )))),
        }
    }

    /// Ends the video: `ffmpeg` writes what it holds and stops.
    pub fn finish(mut self) -> Result<(), VideoError> {
        self.end()
    }

    /// Closes `ffmpeg`'s input and waits for it, failing when it did.
    fn end(&mut self) -> Result<(), VideoError> {
        drop(self.input.take());
        let status = self.child.wait();
        self.ended = true;
        let said: Vec<String> = self
            .messages
            .take()
            .and_then(|messages| messages.join().ok())
            .map(Vec::from)
            .unwrap_or_default();
        match status {
            Ok(status) if status.success() => Ok(()),
            Ok(status) if said.is_empty() => Err(VideoError::Failed(status.to_string())),
            Ok(_) => Err(VideoError::Failed(said.join("; "))),
            Err(error) => Err(VideoError::Failed(error.to_string())),
        }
    }
}

impl Drop for VideoWriter {
    fn drop(&mut self) {
        if !self.ended {
            drop(self.input.take());
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

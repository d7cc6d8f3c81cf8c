//! Animations of the view, as a GIF or a video: a session drawn headless at a list of times,
//! the file written as the pictures come back, with progress and cancelling. The window runs it
//! on a worker thread over a copy of its session (characters, edits, camera, trails, ghosts,
//! comparison as they are); `bvh-studio render -o OUT.gif` (or `OUT.mp4`) runs it in place.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::render::{
    ContextOptions, GifWriter, HeadlessRenderer, PaletteSamples, Picture, RenderError, VideoWriter,
    palette_sample_frames,
};
use crate::session::{PlaybackCommand, Session};

/// The times of an animation from `first_secs` to `last_secs` (both drawn when they fall on
/// the rate) at `fps` frames a second, at most `most` of them.
pub fn animation_times(first_secs: f64, last_secs: f64, fps: f64, most: usize) -> Vec<f64> {
    let ordered = first_secs.is_finite() && last_secs.is_finite() && last_secs >= first_secs;
    if !(fps.is_finite() && fps > 0.0 && ordered) {
        return vec![first_secs.max(0.0)];
    }
    let most = most.max(1);
    let steps = ((last_secs - first_secs) * fps + 1e-6)
        .floor()
        .clamp(0.0, (most - 1) as f64) as usize;
    (0..=steps)
        .map(|index| first_secs + index as f64 / fps)
        .collect()
}

/// What an animation is written as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnimationFormat {
    /// An animated GIF, each picture shown until the next one's time.
    Gif,
    /// A video through `ffmpeg`, of the kind the file's extension names (`.mp4`: H.264).
    Video,
}

impl AnimationFormat {
    /// What the window calls it: `GIF` or `video`.
    pub fn noun(self) -> &'static str {
        match self {
            AnimationFormat::Gif => "GIF",
            AnimationFormat::Video => "video",
        }
    }
}

/// An animation to draw and write.
#[derive(Clone, Debug)]
pub struct Animation {
    /// The file to write.
    pub path: PathBuf,
    /// What it is written as.
    pub format: AnimationFormat,
    /// The pictures' width and height in pixels.
    pub size: (u32, u32),
    /// The session's times drawn, in seconds, increasing.
    pub times_secs: Vec<f64>,
    /// Frames a second the video plays at (a GIF's delays come from the times).
    pub fps: f64,
}

/// Why an animation was not written.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// Cancelled before the end; nothing was written.
    #[error("cancelled")]
    Cancelled,
    /// No frames were asked for.
    #[error("no frames to draw")]
    NoFrames,
    /// The renderer failed.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// Encoding the GIF failed.
    #[error(transparent)]
    Gif(#[from] crate::render::GifError),
    /// `ffmpeg` is missing or failed.
    #[error(transparent)]
    Video(#[from] crate::render::VideoError),
    /// The file could not be written.
    #[error("cannot write the file: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// The file an animation for `path` is written into until it is whole: hidden beside it, with
/// the same extension (which tells `ffmpeg` the kind of video).
fn partial_path(path: &Path) -> PathBuf {
    let stem = path.file_stem().map_or_else(
        || "export".into(),
        |stem| stem.to_string_lossy().into_owned(),
    );
    match path.extension() {
        Some(extension) => {
            path.with_file_name(format!(".{stem}.partial.{}", extension.to_string_lossy()))
        }
        None => path.with_file_name(format!(".{stem}.partial")),
    }
}

/// The encoder an animation's pictures go to.
enum Encoder {
    /// Boxed: the GIF writer's tables are large beside a pipe to `ffmpeg`.
    Gif(Box<GifWriter<std::io::BufWriter<std::fs::File>>>),
    Video(VideoWriter),
}

/// Draws `session` at each of `animation`'s times with `renderer` and writes the pictures as
/// they come back (a GIF's palette made first from a few pictures spread over the times), into
/// a file beside the animation's that takes its name only when the animation is whole (a
/// cancelled or failed export leaves no file). `on_frame(done)` is told each picture written
/// and stops the export by returning `false`.
pub fn write_animation(
    session: &mut Session,
    renderer: &mut HeadlessRenderer,
    animation: &Animation,
    mut on_frame: impl FnMut(usize) -> bool,
) -> Result<(), ExportError> {
    let times = &animation.times_secs;
    let Some(&start) = times.first() else {
        return Err(ExportError::NoFrames);
    };
    let path = &animation.path;
    let write_error = |source| ExportError::Write {
        path: path.to_owned(),
        source,
    };
    let (width, height) = animation.size;
    let aspect = width as f32 / height.max(1) as f32;
    let mut view_at = |time_secs: f64| {
        session.apply(PlaybackCommand::SeekTime(time_secs));
        session.update_poses();
        session.scene_view(aspect)
    };
    let partial = partial_path(path);
    let written = (|| {
        let mut encoder = match animation.format {
            AnimationFormat::Gif => {
                let sampled = palette_sample_frames(times.len());
                let mut samples = PaletteSamples::default();
                renderer.render_sequence(
                    sampled.len(),
                    |job| view_at(times[sampled[job]]),
                    |_, picture: Picture| {
                        samples.add(&picture);
                        Ok::<(), ExportError>(())
                    },
                )?;
                let file = std::fs::File::create(&partial).map_err(write_error)?;
                let output = std::io::BufWriter::new(file);
                Encoder::Gif(Box::new(GifWriter::new(output, width, height, samples)?))
            }
            AnimationFormat::Video => {
                Encoder::Video(VideoWriter::start(&partial, width, height, animation.fps)?)
            }
        };
        renderer.render_sequence(
            times.len(),
            |job| view_at(times[job]),
            |job, picture: Picture| {
                match &mut encoder {
                    Encoder::Gif(writer) => writer.push(&picture, times[job] - start)?,
                    Encoder::Video(writer) => writer.push(&picture)?,
                }
                if on_frame(job + 1) {
                    Ok(())
                } else {
                    Err(ExportError::Cancelled)
                }
            },
        )?;
        match encoder {
            Encoder::Gif(writer) => {
                if let Some(mut output) = writer.finish()? {
                    std::io::Write::flush(&mut output).map_err(write_error)?;
                }
            }
            Encoder::Video(writer) => writer.finish()?,
        }
        std::fs::rename(&partial, path).map_err(write_error)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    written
}

/// An animation being written on a worker thread.
pub struct Export {
    /// Where.
    pub path: PathBuf,
    /// What it is written as.
    pub format: AnimationFormat,
    /// How many frames it has.
    pub frames: usize,
    written: Arc<AtomicUsize>,
    cancel: Arc<AtomicBool>,
    worker: Option<std::thread::JoinHandle<Result<(), ExportError>>>,
}

impl Export {
    /// Starts writing `session` (a copy of the window's) as `animation`, with a renderer of
    /// its own made with `options`.
    pub fn start(mut session: Session, options: ContextOptions, animation: Animation) -> Export {
        let written = Arc::new(AtomicUsize::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let (path, format, frames) = (
            animation.path.clone(),
            animation.format,
            animation.times_secs.len(),
        );
        let worker = {
            let (written, cancel) = (written.clone(), cancel.clone());
            std::thread::spawn(move || {
                let (width, height) = animation.size;
                let mut renderer = HeadlessRenderer::new(&options, width, height)?;
                write_animation(&mut session, &mut renderer, &animation, |done| {
                    written.store(done, Ordering::Relaxed);
                    !cancel.load(Ordering::Relaxed)
                })
            })
        };
        Export {
            path,
            format,
            frames,
            written,
            cancel,
            worker: Some(worker),
        }
    }

    /// How many frames are written so far.
    pub fn written(&self) -> usize {
        self.written.load(Ordering::Relaxed)
    }

    /// Asks the worker to stop; [`Export::finished`] then says it was cancelled.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Whether it was asked to stop.
    pub fn is_cancelling(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// The outcome, once the worker has ended (a panic in it is an error, not a crash).
    pub fn finished(&mut self) -> Option<Result<(), String>> {
        if !self.worker.as_ref()?.is_finished() {
            return None;
        }
        let worker = self.worker.take()?;
        Some(match worker.join() {
            Ok(Ok(())) => Ok(()),
            Ok(Err(error)) => Err(error.to_string()),
            Err(_) => Err("the export stopped unexpectedly".to_owned()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_animation_is_written_beside_its_file_under_a_hidden_name_with_its_extension() {
        assert_eq!(
            partial_path(Path::new("/takes/walk.mp4")),
            Path::new("/takes/.walk.partial.mp4")
        );
        assert_eq!(
            partial_path(Path::new("walk.gif")),
            Path::new(".walk.partial.gif")
        );
        assert_eq!(partial_path(Path::new("walk")), Path::new(".walk.partial"));
    }

    #[test]
    fn an_animation_has_a_picture_per_step_from_its_first_time_to_its_last() {
        assert_eq!(
            animation_times(0.0, 1.0, 4.0, 100),
            vec![0.0, 0.25, 0.5, 0.75, 1.0]
        );
        assert_eq!(animation_times(1.0, 1.2, 10.0, 100).len(), 3);
        assert_eq!(animation_times(0.0, 10.0, 30.0, 50).len(), 50);
        assert_eq!(animation_times(2.0, 1.0, 30.0, 50), vec![2.0]);
        assert_eq!(animation_times(0.0, 1.0, f64::NAN, 50), vec![0.0]);
        assert_eq!(animation_times(0.0, 1e300, 30.0, 50).len(), 50);
    }
}

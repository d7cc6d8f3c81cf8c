//! Animated GIFs of the view: a session drawn headless at a list of times, the GIF written as
//! the pictures come back, with progress and cancelling. The window runs it on a worker thread
//! over a copy of its session (characters, edits, camera, trails, ghosts, comparison as they
//! are); `bvh-studio render -o OUT.gif` runs it in place.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::render::{ContextOptions, GifWriter, HeadlessRenderer, Picture, RenderError};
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

/// Why a GIF was not written.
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
    /// Encoding failed.
    #[error(transparent)]
    Gif(#[from] crate::render::GifError),
    /// The file could not be written.
    #[error("cannot write the GIF: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// Draws `session` at each of `times` with `renderer` into a GIF at `path`, streamed into a
/// file beside it that takes its name only when the GIF is whole (a cancelled or failed export
/// leaves no file). `on_frame(done)` is told each picture written and stops the export by
/// returning `false`.
pub fn write_gif(
    session: &mut Session,
    renderer: &mut HeadlessRenderer,
    (width, height): (u32, u32),
    times: &[f64],
    path: &Path,
    mut on_frame: impl FnMut(usize) -> bool,
) -> Result<(), ExportError> {
    if times.is_empty() {
        return Err(ExportError::NoFrames);
    }
    let write_error = |source| ExportError::Write {
        path: path.to_owned(),
        source,
    };
    let name = path.file_name().map_or_else(
        || "export.gif".into(),
        |name| name.to_string_lossy().into_owned(),
    );
    let partial = path.with_file_name(format!(".{name}.partial"));
    let file = std::fs::File::create(&partial).map_err(write_error)?;
    let aspect = width as f32 / height.max(1) as f32;
    let start = times[0];
    let written = (|| {
        let mut writer = GifWriter::new(std::io::BufWriter::new(file), width, height)?;
        renderer.render_sequence(
            times.len(),
            |job| {
                session.apply(PlaybackCommand::SeekTime(times[job]));
                session.update_poses();
                session.scene_view(aspect)
            },
            |job, picture: Picture| {
                writer.push(&picture, times[job] - start)?;
                if on_frame(job + 1) {
                    Ok(())
                } else {
                    Err(ExportError::Cancelled)
                }
            },
        )?;
        if let Some(mut output) = writer.finish()? {
            std::io::Write::flush(&mut output).map_err(write_error)?;
        }
        std::fs::rename(&partial, path).map_err(write_error)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    written
}

/// A GIF being written on a worker thread.
pub struct GifExport {
    /// Where.
    pub path: PathBuf,
    /// How many frames it has.
    pub frames: usize,
    written: Arc<AtomicUsize>,
    cancel: Arc<AtomicBool>,
    worker: Option<std::thread::JoinHandle<Result<(), ExportError>>>,
}

impl GifExport {
    /// Starts writing `session` (a copy of the window's) at `times` as a `width` by `height`
    /// GIF at `path`, with a renderer of its own made with `options`.
    pub fn start(
        mut session: Session,
        options: ContextOptions,
        size: (u32, u32),
        times: Vec<f64>,
        path: PathBuf,
    ) -> GifExport {
        let written = Arc::new(AtomicUsize::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let frames = times.len();
        let worker = {
            let (written, cancel, path) = (written.clone(), cancel.clone(), path.clone());
            std::thread::spawn(move || {
                let mut renderer = HeadlessRenderer::new(&options, size.0, size.1)?;
                write_gif(&mut session, &mut renderer, size, &times, &path, |done| {
                    written.store(done, Ordering::Relaxed);
                    !cancel.load(Ordering::Relaxed)
                })
            })
        };
        GifExport {
            path,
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

    /// Asks the worker to stop; [`GifExport::finished`] then says it was cancelled.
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

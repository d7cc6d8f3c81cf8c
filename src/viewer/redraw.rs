//! When the window draws its next frame (at once, at a set time, or when an event wakes it),
//! and how fast it has been drawing. Pure decisions, so that they can be tested without a
//! window; the window's swapchain paces presentation to the display, so a redraw asked for at
//! once is never faster than the display.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// How often the window wakes to show loading progress.
pub const LOADING_POLL: Duration = Duration::from_millis(50);
/// A redraw for a frame change waits this much past the change, so that the clock has
/// surely reached the new frame when the window wakes.
pub const FRAME_CHANGE_SLACK: Duration = Duration::from_millis(1);

/// What the next redraw waits for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NextRedraw {
    /// Draw again as soon as the display takes a frame.
    Now,
    /// Draw at this time (or earlier, if an event comes first).
    At(Instant),
    /// Draw when an event (input, a resize) asks for it.
    WhenWoken,
}

/// What the next redraw depends on, as the last frame left it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RedrawState {
    /// The window has no area to draw into.
    pub no_area: bool,
    /// There is no renderer (a new one is being started).
    pub renderer_missing: bool,
    /// Something changes every frame: a held arrow key, or playback with poses interpolated
    /// between frames.
    pub changes_every_frame: bool,
    /// While playing with raw frames: wall-clock seconds until the shown frame changes.
    pub secs_until_shown_frame_changes: Option<f64>,
    /// A file is loading (its progress is shown).
    pub loading: bool,
    /// How soon egui wants to draw again (`Duration::MAX` when it does not).
    pub egui_repaint_delay: Duration,
    /// When a recovery copy is due to be written.
    pub recovery_due: Option<Instant>,
}

/// The next redraw after a frame drawn at `now`: at once while something changes every frame,
/// else at the earliest of the next shown frame, loading's progress, egui's wish and the next
/// recovery copy; nothing at all while the window has no area (but loading's progress).
pub fn next_redraw(now: Instant, state: &RedrawState) -> NextRedraw {
    if state.no_area {
        // Nothing to draw into: wait for the Resized event that gives the window an area.
        return if state.loading {
            NextRedraw::At(now + LOADING_POLL)
        } else {
            NextRedraw::WhenWoken
        };
    }
    if state.changes_every_frame
        || state.renderer_missing
        || state.egui_repaint_delay == Duration::ZERO
    {
        return NextRedraw::Now;
    }
    let frame_change = state
        .secs_until_shown_frame_changes
        .filter(|secs| secs.is_finite())
        .map(|secs| {
            Duration::try_from_secs_f64(secs.max(0.0)).unwrap_or(Duration::MAX) + FRAME_CHANGE_SLACK
        });
    let candidates = [
        frame_change.and_then(|delay| now.checked_add(delay)),
        state.loading.then(|| now + LOADING_POLL),
        now.checked_add(state.egui_repaint_delay),
        state.recovery_due,
    ];
    match candidates.into_iter().flatten().min() {
        Some(at) if at <= now => NextRedraw::Now,
        Some(at) => NextRedraw::At(at),
        None => NextRedraw::WhenWoken,
    }
}

/// How many frames a second were drawn, over the last [`RateMeter::WINDOW`].
#[derive(Clone, Debug, Default)]
pub struct RateMeter {
    drawn_at: VecDeque<Instant>,
}

impl RateMeter {
    /// The span of recent frames the rate is taken over.
    pub const WINDOW: Duration = Duration::from_secs(2);
    /// At most this many frames are remembered (a very fast display needs no more).
    const MAX_FRAMES: usize = 1024;

    /// A frame was drawn at `at`.
    pub fn record(&mut self, at: Instant) {
        while self
            .drawn_at
            .front()
            .is_some_and(|&first| at.duration_since(first) > Self::WINDOW)
            || self.drawn_at.len() >= Self::MAX_FRAMES
        {
            self.drawn_at.pop_front();
        }
        self.drawn_at.push_back(at);
    }

    /// Frames per second over the frames remembered; none before two frames.
    pub fn per_sec(&self) -> Option<f32> {
        let (first, last) = (self.drawn_at.front()?, self.drawn_at.back()?);
        let span = last.duration_since(*first).as_secs_f32();
        (span > 0.0).then(|| (self.drawn_at.len() - 1) as f32 / span)
    }

    /// Forgets every frame (nothing moves: the next rate starts afresh).
    pub fn clear(&mut self) {
        self.drawn_at.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn still() -> RedrawState {
        RedrawState {
            no_area: false,
            renderer_missing: false,
            changes_every_frame: false,
            secs_until_shown_frame_changes: None,
            loading: false,
            egui_repaint_delay: Duration::MAX,
            recovery_due: None,
        }
    }

    #[test]
    fn raw_frames_redraw_when_the_shown_frame_changes_and_interpolation_every_frame() {
        let now = Instant::now();
        assert_eq!(next_redraw(now, &still()), NextRedraw::WhenWoken);
        // A 30 fps clip at 0.1x: the next frame comes in a third of a second.
        let raw = RedrawState {
            secs_until_shown_frame_changes: Some(1.0 / 3.0),
            ..still()
        };
        let NextRedraw::At(at) = next_redraw(now, &raw) else {
            panic!("{:?}", next_redraw(now, &raw));
        };
        let wait = at.duration_since(now).as_secs_f64();
        assert!((wait - 1.0 / 3.0).abs() < 0.002, "{wait}");
        // A change already due, faster than the display: at once, and the swapchain paces it.
        let due = RedrawState {
            secs_until_shown_frame_changes: Some(0.0),
            ..still()
        };
        let NextRedraw::At(at) = next_redraw(now, &due) else {
            panic!("a frame change waits for its slack");
        };
        assert!(at.duration_since(now) <= FRAME_CHANGE_SLACK);
        // Sooner wishes win: egui's, loading's progress, a recovery copy.
        let egui_soon = RedrawState {
            egui_repaint_delay: Duration::from_millis(10),
            ..raw
        };
        assert_eq!(
            next_redraw(now, &egui_soon),
            NextRedraw::At(now + Duration::from_millis(10))
        );
        let loading = RedrawState {
            loading: true,
            ..raw
        };
        assert_eq!(
            next_redraw(now, &loading),
            NextRedraw::At(now + LOADING_POLL)
        );
        let copy_due = RedrawState {
            recovery_due: Some(now),
            ..raw
        };
        assert_eq!(next_redraw(now, &copy_due), NextRedraw::Now);
        // Interpolated playback or a held key: every frame.
        let interpolated = RedrawState {
            changes_every_frame: true,
            ..still()
        };
        assert_eq!(next_redraw(now, &interpolated), NextRedraw::Now);
        // No area: only loading's progress wakes it.
        let hidden = RedrawState {
            no_area: true,
            ..interpolated
        };
        assert_eq!(next_redraw(now, &hidden), NextRedraw::WhenWoken);
    }

    #[test]
    fn the_rate_meter_counts_frames_over_its_window() {
        let start = Instant::now();
        let mut meter = RateMeter::default();
        assert_eq!(meter.per_sec(), None);
        meter.record(start);
        assert_eq!(meter.per_sec(), None);
        // Three frames a second for five seconds.
        for index in 1..=15 {
            meter.record(start + Duration::from_secs_f64(index as f64 / 3.0));
        }
        let rate = meter.per_sec().expect("frames");
        assert!((rate - 3.0).abs() < 0.01, "{rate}");
        // 60 a second for a while: the old frames leave the window.
        let later = start + Duration::from_secs(5);
        for index in 1..=240 {
            meter.record(later + Duration::from_secs_f64(index as f64 / 60.0));
        }
        let rate = meter.per_sec().expect("frames");
        assert!((rate - 60.0).abs() < 0.1, "{rate}");
        meter.clear();
        assert_eq!(meter.per_sec(), None);
    }
}

//! The playback clock: real-time play and pause, speed, looping, stepping and seeking, in
//! seconds, independent of how often the screen is drawn.

/// Slowest playback speed factor.
pub const MIN_SPEED: f64 = 0.1;
/// Fastest playback speed factor.
pub const MAX_SPEED: f64 = 4.0;
/// The speed factors that stepping slower or faster goes through.
pub const SPEED_STEPS: [f64; 9] = [0.1, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0];

/// The next speed step below `speed`.
pub fn slower_speed(speed: f64) -> f64 {
    SPEED_STEPS
        .iter()
        .rev()
        .copied()
        .find(|&step| step < speed - 1e-9)
        .unwrap_or(SPEED_STEPS[0])
}

/// The next speed step above `speed`.
pub fn faster_speed(speed: f64) -> f64 {
    SPEED_STEPS
        .iter()
        .copied()
        .find(|&step| step > speed + 1e-9)
        .unwrap_or(SPEED_STEPS[SPEED_STEPS.len() - 1])
}

/// The frames playback keeps to: from `first` to `last`, both shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlaybackRange {
    /// The in point: the first frame played.
    pub first: usize,
    /// The out point: the last frame played.
    pub last: usize,
}

/// Where playback is in a clip, advanced by elapsed wall-clock seconds.
///
/// Frame `n` is shown from `n * frame_time_secs` until the next frame starts; the clip lasts
/// `frame_count * frame_time_secs` and playback wraps to 0 at that time when looping.
///
/// A playback range keeps playing and looping between its in and out points: playback from
/// outside it starts at the in point, and wraps (or stops) at the end of the out point's
/// frame. Seeking and stepping still reach every frame, so that any frame can be looked at.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaybackClock {
    time_secs: f64,
    frame_time_secs: f64,
    frame_count: usize,
    playing: bool,
    looping: bool,
    speed: f64,
    range: Option<PlaybackRange>,
}

impl PlaybackClock {
    /// A paused clock at frame 0, looping, at normal speed.
    pub fn new(frame_time_secs: f64, frame_count: usize) -> PlaybackClock {
        let frame_time_secs = if frame_time_secs.is_finite() && frame_time_secs > 0.0 {
            frame_time_secs
        } else {
            1.0 / 30.0
        };
        PlaybackClock {
            time_secs: 0.0,
            frame_time_secs,
            frame_count,
            playing: false,
            looping: true,
            speed: 1.0,
            range: None,
        }
    }

    /// Seconds into the clip.
    pub fn time_secs(&self) -> f64 {
        self.time_secs
    }

    /// Seconds between frames.
    pub fn frame_time_secs(&self) -> f64 {
        self.frame_time_secs
    }

    /// Number of frames in the clip.
    pub fn frame_count(&self) -> usize {
        self.frame_count
    }

    /// Length of the clip in seconds.
    pub fn duration_secs(&self) -> f64 {
        self.frame_count as f64 * self.frame_time_secs
    }

    /// The frame shown now.
    pub fn frame(&self) -> usize {
        // A little slack so that a time reached by adding frame times lands on its frame.
        let frame = (self.time_secs / self.frame_time_secs + 1e-9).floor() as usize;
        frame.min(self.frame_count.saturating_sub(1))
    }

    /// Whether time advances.
    pub fn is_playing(&self) -> bool {
        self.playing
    }

    /// Whether playback wraps to the start at the end.
    pub fn is_looping(&self) -> bool {
        self.looping
    }

    /// Playback speed factor, between [`MIN_SPEED`] and [`MAX_SPEED`].
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// The playback range, if one is set.
    pub fn range(&self) -> Option<PlaybackRange> {
        self.range
    }

    /// The frames played: the range, or the whole clip.
    pub fn played_frames(&self) -> PlaybackRange {
        self.range.unwrap_or(PlaybackRange {
            first: 0,
            last: self.frame_count.saturating_sub(1),
        })
    }

    /// Start and end of the played frames in seconds: from the in point's start to the end
    /// of the out point's frame.
    fn played_span_secs(&self) -> (f64, f64) {
        let played = self.played_frames();
        (
            played.first as f64 * self.frame_time_secs,
            (played.last + 1) as f64 * self.frame_time_secs,
        )
    }

    /// Sets the in point at `frame` (clamped to the clip), keeping the out point when it is
    /// not before it, else moving it to the last frame.
    pub fn set_range_start(&mut self, frame: usize) {
        let first = frame.min(self.frame_count.saturating_sub(1));
        let last = match self.range {
            Some(range) if range.last >= first => range.last,
            _ => self.frame_count.saturating_sub(1),
        };
        self.range = Some(PlaybackRange { first, last });
    }

    /// Sets the out point at `frame` (clamped to the clip), keeping the in point when it is
    /// not after it, else moving it to frame 0.
    pub fn set_range_end(&mut self, frame: usize) {
        let last = frame.min(self.frame_count.saturating_sub(1));
        let first = match self.range {
            Some(range) if range.first <= last => range.first,
            _ => 0,
        };
        self.range = Some(PlaybackRange { first, last });
    }

    /// Sets the range as given (clamped to the clip; an empty one is none).
    pub fn set_range(&mut self, range: Option<PlaybackRange>) {
        let last_frame = self.frame_count.saturating_sub(1);
        self.range = range
            .map(|range| PlaybackRange {
                first: range.first.min(last_frame),
                last: range.last.min(last_frame),
            })
            .filter(|range| range.first <= range.last);
    }

    /// Plays the whole clip again.
    pub fn clear_range(&mut self) {
        self.range = None;
    }

    /// Starts playback; from outside the range, or from the end when not looping, it starts
    /// at the in point (frame 0 without a range).
    pub fn play(&mut self) {
        let played = self.played_frames();
        let frame = self.frame();
        let at_end = !self.looping && frame >= played.last;
        if frame < played.first || frame > played.last || at_end {
            self.time_secs = played.first as f64 * self.frame_time_secs;
        }
        self.playing = self.frame_count > 0;
    }

    /// Stops time where it is.
    pub fn pause(&mut self) {
        self.playing = false;
    }

    /// Plays when paused, pauses when playing.
    pub fn toggle_playing(&mut self) {
        if self.playing {
            self.pause();
        } else {
            self.play();
        }
    }

    /// Turns looping on or off.
    pub fn set_looping(&mut self, looping: bool) {
        self.looping = looping;
    }

    /// Moves the speed by whole [`SPEED_STEPS`]: negative slower, positive faster.
    pub fn step_speed(&mut self, steps: i32) {
        for _ in 0..steps.unsigned_abs().min(SPEED_STEPS.len() as u32) {
            self.speed = if steps < 0 {
                slower_speed(self.speed)
            } else {
                faster_speed(self.speed)
            };
        }
    }

    /// Sets the speed factor, clamped to [`MIN_SPEED`]..=[`MAX_SPEED`].
    pub fn set_speed(&mut self, speed: f64) {
        if speed.is_finite() {
            self.speed = speed.clamp(MIN_SPEED, MAX_SPEED);
        }
    }

    /// Advances by real elapsed seconds when playing; wraps to the in point or stops on the
    /// out point at the end of the played frames. A time outside them (a seek while playing)
    /// goes back to the in point first.
    pub fn advance(&mut self, elapsed_secs: f64) {
        if !self.playing || !elapsed_secs.is_finite() || elapsed_secs <= 0.0 {
            return;
        }
        let (start, end) = self.played_span_secs();
        let frame = self.frame();
        let played = self.played_frames();
        if frame < played.first || frame > played.last {
            self.time_secs = start;
        }
        let time = self.time_secs + elapsed_secs * self.speed;
        if time < end {
            self.time_secs = time;
        } else if self.looping {
            self.time_secs = start + (time - start).rem_euclid(end - start);
        } else {
            self.time_secs = played.last as f64 * self.frame_time_secs;
            self.playing = false;
        }
    }

    /// Clock seconds until the frame shown now gives way to the next (the end of the played
    /// frames included), or `None` when paused.
    pub fn secs_until_next_frame(&self) -> Option<f64> {
        if !self.playing {
            return None;
        }
        let next_start = (self.frame() + 1) as f64 * self.frame_time_secs;
        Some((next_start - self.time_secs).max(0.0))
    }

    /// Moves by whole frames (negative goes back), wrapping when looping, and pauses. Inside
    /// the range it wraps (or stops) at the range's ends; outside, at the clip's.
    pub fn step(&mut self, frames: i64) {
        self.playing = false;
        if self.frame_count == 0 {
            return;
        }
        let frame = self.frame();
        let played = self
            .range
            .filter(|range| (range.first..=range.last).contains(&frame))
            .unwrap_or(PlaybackRange {
                first: 0,
                last: self.frame_count - 1,
            });
        let (first, last) = (played.first as i64, played.last as i64);
        let target = frame as i64 + frames;
        let target = if self.looping {
            first + (target - first).rem_euclid(last - first + 1)
        } else {
            target.clamp(first, last)
        };
        self.time_secs = target as f64 * self.frame_time_secs;
    }

    /// Jumps to the start of a frame (clamped to the clip); keeps playing or paused.
    pub fn seek_frame(&mut self, frame: usize) {
        let frame = frame.min(self.frame_count.saturating_sub(1));
        self.time_secs = frame as f64 * self.frame_time_secs;
    }

    /// Jumps to a time in seconds (clamped to the clip); keeps playing or paused.
    pub fn seek_time(&mut self, time_secs: f64) {
        if !time_secs.is_finite() {
            return;
        }
        self.time_secs = if time_secs >= self.duration_secs() {
            self.frame_count.saturating_sub(1) as f64 * self.frame_time_secs
        } else {
            time_secs.max(0.0)
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_clock_is_paused_at_frame_zero() {
        let mut clock = PlaybackClock::new(1.0 / 30.0, 100);
        assert!(!clock.is_playing());
        clock.advance(5.0);
        assert_eq!(clock.frame(), 0);
    }

    #[test]
    fn playing_advances_in_real_time_at_the_frame_time() {
        let mut clock = PlaybackClock::new(0.01, 1000);
        clock.play();
        clock.advance(0.255);
        assert_eq!(clock.frame(), 25);
    }

    #[test]
    fn playing_past_the_end_loops_to_frame_zero() {
        let mut clock = PlaybackClock::new(0.1, 10);
        clock.play();
        clock.advance(1.05);
        assert_eq!(clock.frame(), 0);
        assert!(clock.is_playing());
    }

    #[test]
    fn without_looping_playback_stops_on_the_last_frame() {
        let mut clock = PlaybackClock::new(0.1, 10);
        clock.set_looping(false);
        clock.play();
        clock.advance(3.0);
        assert_eq!(clock.frame(), 9);
        assert!(!clock.is_playing());
        clock.play();
        assert_eq!(clock.frame(), 0);
    }

    #[test]
    fn many_small_steps_do_not_drift() {
        let frame_time = 1.0 / 120.0;
        let frames = 997;
        let mut clock = PlaybackClock::new(frame_time, frames);
        clock.play();
        let tick = 1.0 / 144.0;
        let ticks = 144 * 60 * 10; // ten minutes of display refreshes
        for _ in 0..ticks {
            clock.advance(tick);
        }
        let elapsed = ticks as f64 * tick;
        let expected = (elapsed / frame_time).floor() as i64 % frames as i64;
        let difference = (clock.frame() as i64 - expected).rem_euclid(frames as i64);
        assert!(
            difference <= 1 || difference >= frames as i64 - 1,
            "{} vs {expected}",
            clock.frame()
        );
    }

    #[test]
    fn speed_scales_time_and_is_clamped() {
        let mut clock = PlaybackClock::new(0.1, 100);
        clock.set_speed(2.0);
        clock.play();
        clock.advance(1.0);
        assert_eq!(clock.frame(), 20);
        clock.set_speed(100.0);
        assert_eq!(clock.speed(), MAX_SPEED);
        clock.set_speed(0.0);
        assert_eq!(clock.speed(), MIN_SPEED);
    }

    #[test]
    fn stepping_pauses_and_wraps_when_looping() {
        let mut clock = PlaybackClock::new(0.1, 10);
        clock.play();
        clock.step(-1);
        assert_eq!(clock.frame(), 9);
        assert!(!clock.is_playing());
        clock.step(2);
        assert_eq!(clock.frame(), 1);
        clock.set_looping(false);
        clock.step(-5);
        assert_eq!(clock.frame(), 0);
    }

    #[test]
    fn seeking_clamps_to_the_clip() {
        let mut clock = PlaybackClock::new(0.1, 10);
        clock.seek_frame(50);
        assert_eq!(clock.frame(), 9);
        clock.seek_time(-3.0);
        assert_eq!(clock.frame(), 0);
        clock.seek_time(0.55);
        assert_eq!(clock.frame(), 5);
    }

    #[test]
    fn speed_steps_count_every_step() {
        let mut clock = PlaybackClock::new(0.1, 10);
        clock.step_speed(-4);
        assert_eq!(clock.speed(), 0.1);
        clock.step_speed(2);
        assert_eq!(clock.speed(), 0.5);
        clock.step_speed(100);
        assert_eq!(clock.speed(), MAX_SPEED);
        assert_eq!(slower_speed(0.3), 0.25);
        assert_eq!(faster_speed(4.0), 4.0);
    }

    #[test]
    fn playback_loops_inside_the_range() {
        let mut clock = PlaybackClock::new(0.1, 100);
        clock.set_range_start(20);
        clock.set_range_end(29);
        assert_eq!(
            clock.range(),
            Some(PlaybackRange {
                first: 20,
                last: 29
            })
        );
        // Playing from before the range starts at its in point.
        clock.play();
        assert_eq!(clock.frame(), 20);
        clock.advance(0.95);
        assert_eq!(clock.frame(), 29, "the out point is played");
        clock.advance(0.1);
        assert_eq!(clock.frame(), 20, "and wraps to the in point");
        // Ten seconds later it is still inside.
        for _ in 0..1000 {
            clock.advance(0.0101);
            assert!((20..=29).contains(&clock.frame()), "{}", clock.frame());
        }
        clock.set_looping(false);
        clock.advance(5.0);
        assert_eq!(clock.frame(), 29);
        assert!(!clock.is_playing());
        clock.play();
        assert_eq!(clock.frame(), 20);
        clock.clear_range();
        clock.advance(1.5);
        assert_eq!(clock.frame(), 35, "without a range the whole clip plays");
    }

    #[test]
    fn seeking_outside_the_range_shows_the_frame_and_playing_comes_back_to_it() {
        let mut clock = PlaybackClock::new(0.1, 100);
        clock.set_range_end(50);
        clock.set_range_start(40);
        clock.seek_frame(70);
        assert_eq!(clock.frame(), 70, "any frame can be looked at");
        clock.play();
        assert_eq!(clock.frame(), 40);
        // A seek while playing goes back into the range on the next advance.
        clock.seek_frame(5);
        clock.advance(0.01);
        assert_eq!(clock.frame(), 40);
        // An in point after the out point moves the out point to the end, and the other
        // way round.
        clock.set_range_start(60);
        assert_eq!(
            clock.played_frames(),
            PlaybackRange {
                first: 60,
                last: 99
            }
        );
        clock.set_range_end(10);
        assert_eq!(clock.played_frames(), PlaybackRange { first: 0, last: 10 });
        clock.set_range(Some(PlaybackRange { first: 9, last: 3 }));
        assert_eq!(clock.range(), None);
    }

    #[test]
    fn stepping_wraps_inside_the_range_and_moves_freely_outside_it() {
        let mut clock = PlaybackClock::new(0.1, 100);
        clock.set_range(Some(PlaybackRange {
            first: 10,
            last: 12,
        }));
        clock.seek_frame(12);
        clock.step(1);
        assert_eq!(clock.frame(), 10);
        clock.step(-1);
        assert_eq!(clock.frame(), 12);
        clock.seek_frame(50);
        clock.step(1);
        assert_eq!(clock.frame(), 51);
        clock.set_looping(false);
        clock.seek_frame(11);
        clock.step(5);
        assert_eq!(clock.frame(), 12);
    }

    #[test]
    fn the_time_to_the_next_frame_is_known_while_playing() {
        let mut clock = PlaybackClock::new(0.1, 10);
        assert_eq!(clock.secs_until_next_frame(), None);
        clock.play();
        clock.advance(0.03);
        let left = clock.secs_until_next_frame().expect("playing");
        assert!((left - 0.07).abs() < 1e-9, "{left}");
    }
}

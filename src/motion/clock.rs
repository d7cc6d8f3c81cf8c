//! The playback clock: real-time play and pause, speed, looping, stepping and seeking, in
//! seconds, independent of how often the screen is drawn.

/// Slowest playback speed factor.
pub const MIN_SPEED: f64 = 0.1;
/// Fastest playback speed factor.
pub const MAX_SPEED: f64 = 4.0;

/// Where playback is in a clip, advanced by elapsed wall-clock seconds.
///
/// Frame `n` is shown from `n * frame_time_secs` until the next frame starts; the clip lasts
/// `frame_count * frame_time_secs` and playback wraps to 0 at that time when looping.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaybackClock {
    time_secs: f64,
    frame_time_secs: f64,
    frame_count: usize,
    playing: bool,
    looping: bool,
    speed: f64,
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

    /// Starts playback; from the end of a non-looping clip it starts again at frame 0.
    pub fn play(&mut self) {
        if !self.looping && self.frame() + 1 >= self.frame_count {
            self.time_secs = 0.0;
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

    /// Sets the speed factor, clamped to [`MIN_SPEED`]..=[`MAX_SPEED`].
    pub fn set_speed(&mut self, speed: f64) {
        if speed.is_finite() {
            self.speed = speed.clamp(MIN_SPEED, MAX_SPEED);
        }
    }

    /// Advances by real elapsed seconds when playing; wraps or stops at the end.
    pub fn advance(&mut self, elapsed_secs: f64) {
        if !self.playing || !elapsed_secs.is_finite() || elapsed_secs <= 0.0 {
            return;
        }
        let duration = self.duration_secs();
        let time = self.time_secs + elapsed_secs * self.speed;
        if time < duration {
            self.time_secs = time;
        } else if self.looping {
            self.time_secs = time.rem_euclid(duration);
        } else {
            self.time_secs = self.frame_count.saturating_sub(1) as f64 * self.frame_time_secs;
            self.playing = false;
        }
    }

    /// Moves by whole frames (negative goes back), wrapping when looping, and pauses.
    pub fn step(&mut self, frames: i64) {
        self.playing = false;
        if self.frame_count == 0 {
            return;
        }
        let count = self.frame_count as i64;
        let target = self.frame() as i64 + frames;
        let target = if self.looping {
            target.rem_euclid(count)
        } else {
            target.clamp(0, count - 1)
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
}

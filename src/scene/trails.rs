//! Motion trails and ghosts (onion skins) as limb instances: a joint's path through the world
//! as thin boxes from frame to frame with a tick at each, fading with distance in time from the
//! current frame, and a character's limbs at other frames, see-through.

use std::ops::Range;

use glam::{Mat4, Vec3, Vec4};
use serde::{Deserialize, Serialize};

use crate::scene::limbs::{LimbInstance, thin_box};

/// The most points one trail is drawn with: a longer span is sampled every few frames.
pub const MAX_TRAIL_POINTS: usize = 1024;
/// The most ghosts one character is drawn with: over a long clip they are spaced further.
pub const MAX_GHOSTS: usize = 48;
/// The most frames a trail reaches either side of the current frame.
pub const MAX_TRAIL_FRAMES: usize = 10_000;
/// The most ghosts either side of the current frame.
pub const MAX_GHOSTS_EACH_SIDE: usize = 8;

/// Thickness of a trail's line, as a fraction of the character's height.
const TRAIL_THICKNESS_FRACTION: f32 = 0.004;
/// Side of a trail's tick at each frame, as a fraction of the character's height.
const TICK_SIZE_FRACTION: f32 = 0.011;
/// The colour a trail fades into at the far end of its span (linear RGB): a light grey.
const FADED: Vec4 = Vec4::new(0.62, 0.62, 0.62, 1.0);
/// How see-through the ghosts nearest the current frame and farthest from it are (the share of
/// pixels they cover).
const GHOST_COVER: Range<f32> = 0.55..0.2;

/// Which joints the trails follow.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum TrailJoints {
    /// The selected joint.
    #[default]
    Selected,
    /// Both hands and both feet (found by name).
    HandsAndFeet,
    /// The joints named in the session's list (the command line's `--trail A,B`).
    Named,
}

/// Trails as a View option.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct TrailSettings {
    /// Whether trails are drawn.
    pub shown: bool,
    /// Which joints.
    pub joints: TrailJoints,
    /// Frames either side of the current one; `None`: the whole clip.
    pub frames_each_side: Option<usize>,
}

impl Default for TrailSettings {
    fn default() -> TrailSettings {
        TrailSettings {
            shown: false,
            joints: TrailJoints::HandsAndFeet,
            frames_each_side: Some(30),
        }
    }
}

/// Which other frames ghosts show.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum GhostSpan {
    /// `count` ghosts before and as many after the current frame, `spacing` frames apart.
    Around {
        /// Ghosts on each side.
        count: usize,
        /// Frames between them.
        spacing: usize,
    },
    /// A ghost every `spacing` frames over the whole clip.
    OverClip {
        /// Frames between them.
        spacing: usize,
    },
}

/// Ghosts as a View option.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct GhostSettings {
    /// Whether ghosts are drawn.
    pub shown: bool,
    /// Which frames.
    pub span: GhostSpan,
}

impl Default for GhostSettings {
    fn default() -> GhostSettings {
        GhostSettings {
            shown: false,
            span: GhostSpan::Around {
                count: 2,
                spacing: 10,
            },
        }
    }
}

/// The frames a trail over `frames_each_side` (the whole clip when `None`) around `current`
/// is drawn through, in a clip of `frame_count` frames, in order: every frame of the span, or
/// when it has more than [`MAX_TRAIL_POINTS`] every few (whole multiples of the step, so that
/// they stay the same while the current frame moves) and the current frame.
pub fn trail_frames(
    frames_each_side: Option<usize>,
    current: usize,
    frame_count: usize,
) -> Vec<usize> {
    if frame_count == 0 {
        return Vec::new();
    }
    let last = frame_count - 1;
    let current = current.min(last);
    let span = match frames_each_side {
        Some(each_side) => {
            let each_side = each_side.min(MAX_TRAIL_FRAMES);
            current.saturating_sub(each_side)..(current + each_side).min(last) + 1
        }
        None => 0..frame_count,
    };
    let step = span.len().div_ceil(MAX_TRAIL_POINTS).max(1);
    let first = span.start.div_ceil(step) * step;
    let mut frames: Vec<usize> = (first..span.end).step_by(step).collect();
    if let Err(at) = frames.binary_search(&current) {
        frames.insert(at, current);
    }
    frames
}

/// The frames ghosts show around `current` (the current one left out), nearest first for
/// [`GhostSpan::Around`], with how far from the current frame each is (0 near to 1 far).
pub fn ghost_frames(span: GhostSpan, current: usize, frame_count: usize) -> Vec<(usize, f32)> {
    let mut frames = Vec::new();
    if frame_count == 0 {
        return frames;
    }
    let last = frame_count - 1;
    match span {
        GhostSpan::Around { count, spacing } => {
            let (count, spacing) = (count.min(MAX_GHOSTS_EACH_SIDE), spacing.max(1));
            for step in 1..=count {
                let far = if count > 1 {
                    (step - 1) as f32 / (count - 1) as f32
                } else {
                    0.0
                };
                let Some(reach) = step.checked_mul(spacing) else {
                    break;
                };
                if let Some(before) = current.checked_sub(reach) {
                    frames.push((before, far));
                }
                if let Some(after) = current.checked_add(reach).filter(|&after| after <= last) {
                    frames.push((after, far));
                }
            }
        }
        GhostSpan::OverClip { spacing } => {
            let spacing = spacing.max(1).max(frame_count.div_ceil(MAX_GHOSTS));
            let reach = (last as f32).max(1.0);
            for frame in (0..frame_count).step_by(spacing) {
                if frame != current {
                    let far = (frame as f32 - current as f32).abs() / reach;
                    frames.push((frame, far));
                }
            }
        }
    }
    frames
}

/// The colour of a ghost of a character coloured `color`, `far` (0 to 1) from the current
/// frame: lighter, and covering fewer pixels the farther it is.
pub fn ghost_color(color: Vec4, far: f32) -> Vec4 {
    let far = far.clamp(0.0, 1.0);
    let lighter = color.truncate().lerp(Vec3::ONE, 0.35);
    lighter.extend(GHOST_COVER.start + (GHOST_COVER.end - GHOST_COVER.start) * far)
}

/// Adds a trail through `points` (`(frame, world position)` in frame order) to `out`: a thin
/// box between each two points and a tick at each, coloured `color` near `current_frame` and
/// fading to grey `fade_frames` from it, sized for a character `height` tall.
pub fn trail_instances(
    points: &[(usize, Vec3)],
    current_frame: f64,
    fade_frames: f64,
    color: Vec4,
    height: f32,
    out: &mut Vec<LimbInstance>,
) {
    let fade_frames = fade_frames.max(1.0);
    let color_at = |frame: usize| {
        let far = ((frame as f64 - current_frame).abs() / fade_frames).clamp(0.0, 1.0) as f32;
        color.lerp(FADED, far * 0.9).truncate().extend(1.0)
    };
    let (thickness, tick) = (
        height * TRAIL_THICKNESS_FRACTION,
        height * TICK_SIZE_FRACTION,
    );
    for pair in points.windows(2) {
        let ((frame, start), (_, end)) = (pair[0], pair[1]);
        if let Some(world_from_box) = thin_box(start, end, thickness) {
            out.push(LimbInstance {
                world_from_box,
                color: color_at(frame),
            });
        }
    }
    for &(frame, position) in points {
        if position.is_finite() {
            out.push(LimbInstance {
                world_from_box: Mat4::from_scale_rotation_translation(
                    Vec3::splat(tick),
                    glam::Quat::IDENTITY,
                    position,
                ),
                color: color_at(frame) * Vec4::new(0.7, 0.7, 0.7, 1.0),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_trail_spans_the_frames_around_the_current_one_and_samples_long_spans() {
        assert_eq!(trail_frames(Some(3), 10, 100), (7..=13).collect::<Vec<_>>());
        // At the clip's ends the span is cut short.
        assert_eq!(trail_frames(Some(3), 1, 5), vec![0, 1, 2, 3, 4]);
        // The whole of a long clip: at most the cap (and the current frame), through the
        // current frame, the others staying as it moves.
        let frames = trail_frames(None, 5001, 65_000);
        assert!(frames.len() <= MAX_TRAIL_POINTS + 1 && frames.len() > MAX_TRAIL_POINTS / 2);
        assert!(frames.contains(&5001));
        assert!(frames.windows(2).all(|pair| pair[0] < pair[1]));
        let later = trail_frames(None, 5002, 65_000);
        let kept = frames.iter().filter(|frame| later.contains(frame)).count();
        assert!(kept >= frames.len() - 1);
        assert!(trail_frames(None, 0, 0).is_empty());
        assert_eq!(trail_frames(Some(usize::MAX), 3, 10).len(), 10);
    }

    #[test]
    fn ghosts_lie_either_side_or_over_the_clip_and_never_on_the_current_frame() {
        let around = ghost_frames(
            GhostSpan::Around {
                count: 2,
                spacing: 5,
            },
            7,
            100,
        );
        assert_eq!(around, vec![(2, 0.0), (12, 0.0), (17, 1.0)]);
        let over = ghost_frames(GhostSpan::OverClip { spacing: 1 }, 0, 65_000);
        assert!(over.len() <= MAX_GHOSTS && over.len() >= MAX_GHOSTS - 2);
        assert!(over.iter().all(|&(frame, _)| frame != 0));
        assert!(ghost_frames(GhostSpan::OverClip { spacing: 0 }, 0, 0).is_empty());
        // Spacings past any clip give no ghost rather than wrapping round.
        let far_apart = GhostSpan::Around {
            count: 3,
            spacing: usize::MAX,
        };
        assert!(ghost_frames(far_apart, 5, 10).is_empty());
        let near = ghost_color(Vec4::new(0.2, 0.3, 0.8, 1.0), 0.0);
        let far = ghost_color(Vec4::new(0.2, 0.3, 0.8, 1.0), 1.0);
        assert!(near.w > far.w && near.w < 1.0 && far.w > 0.0);
    }

    #[test]
    fn a_trail_is_a_box_between_points_and_a_tick_at_each_fading_from_the_current_frame() {
        let points: Vec<(usize, Vec3)> = (0..5)
            .map(|frame| (frame, Vec3::new(frame as f32, 1.0, 0.0)))
            .collect();
        let mut out = Vec::new();
        let color = Vec4::new(1.0, 0.0, 0.0, 1.0);
        trail_instances(&points, 2.0, 2.0, color, 1.7, &mut out);
        assert_eq!(out.len(), 4 + 5);
        // The first segment runs from frame 0's point to frame 1's.
        let segment = out[0].world_from_box;
        let from = segment.transform_point3(Vec3::new(0.0, -0.5, 0.0));
        let to = segment.transform_point3(Vec3::new(0.0, 0.5, 0.0));
        assert!(from.distance(Vec3::new(0.0, 1.0, 0.0)) < 1e-5);
        assert!(to.distance(Vec3::new(1.0, 1.0, 0.0)) < 1e-5);
        // The tick at the current frame has the colour, darkened; the far ones fade to grey.
        let ticks = &out[4..];
        assert!(ticks[2].color.x > ticks[0].color.x);
        assert!((ticks[0].color.y - ticks[0].color.x).abs() < ticks[2].color.x);
        assert!(out.iter().all(|instance| instance.color.w == 1.0));
        // Repeated points make no segment.
        let mut out = Vec::new();
        trail_instances(
            &[(0, Vec3::ONE), (1, Vec3::ONE)],
            0.0,
            1.0,
            color,
            1.0,
            &mut out,
        );
        assert_eq!(out.len(), 2);
    }
}

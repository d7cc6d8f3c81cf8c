//! Axis-aligned bounds of poses and whole clips, in file units, for framing the camera.

use glam::Vec3;

use crate::motion::{Clip, ForwardKinematics, Pose, PositionChannels};
use crate::scene::camera::UpAxis;
use crate::scene::figure::{ClipFigure, FigureLinks};
use crate::scene::placement::InPlace;

/// The most frames [`clip_bounds`] evaluates; longer clips are sampled evenly.
pub const MAX_BOUNDS_FRAMES: usize = 10_000;

/// An axis-aligned box, in file units. Empty when any `min` component exceeds its `max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// The smallest coordinate along each axis.
    pub min: Vec3,
    /// The largest coordinate along each axis.
    pub max: Vec3,
}

impl Default for Bounds {
    /// The empty bounds.
    fn default() -> Bounds {
        Bounds::empty()
    }
}

impl Bounds {
    /// Bounds that contain nothing: `min` is +∞ and `max` is −∞, so that including any point
    /// gives the bounds of that point.
    pub fn empty() -> Bounds {
        Bounds {
            min: Vec3::INFINITY,
            max: Vec3::NEG_INFINITY,
        }
    }

    /// The bounds of some points (non-finite points are ignored).
    pub fn from_points(points: impl IntoIterator<Item = Vec3>) -> Bounds {
        let mut bounds = Bounds::empty();
        for point in points {
            bounds.include(point);
        }
        bounds
    }

    /// Grows the bounds to contain `point`. A point with a NaN or infinite coordinate is
    /// ignored, so one bad value cannot spoil the bounds.
    pub fn include(&mut self, point: Vec3) {
        if point.is_finite() {
            self.min = self.min.min(point);
            self.max = self.max.max(point);
        }
    }

    /// Grows the bounds to contain every joint (End Sites included) of `pose`.
    pub fn include_pose(&mut self, pose: &Pose) {
        for position in pose.positions() {
            self.include(position);
        }
    }

    /// The smallest bounds containing both.
    pub fn union(self, other: Bounds) -> Bounds {
        if self.is_empty() {
            other
        } else if other.is_empty() {
            self
        } else {
            Bounds {
                min: self.min.min(other.min),
                max: self.max.max(other.max),
            }
        }
    }

    /// Whether the bounds contain no point at all (a single point is not empty).
    pub fn is_empty(&self) -> bool {
        !self.min.cmple(self.max).all()
    }

    /// Whether `point` lies inside or on the bounds.
    pub fn contains(&self, point: Vec3) -> bool {
        self.min.cmple(point).all() && point.cmple(self.max).all()
    }

    /// The middle of the box; the origin for empty bounds.
    pub fn center(&self) -> Vec3 {
        if self.is_empty() {
            Vec3::ZERO
        } else {
            (self.min + self.max) * 0.5
        }
    }

    /// The extent along each axis; zero for empty bounds.
    pub fn size(&self) -> Vec3 {
        if self.is_empty() {
            Vec3::ZERO
        } else {
            self.max - self.min
        }
    }

    /// Half the diagonal: the radius of the smallest sphere about [`Bounds::center`] that holds
    /// the box. Zero for empty bounds.
    pub fn radius(&self) -> f32 {
        self.size().length() * 0.5
    }

    /// The bounds grown by `margin` on every side (shrunk for a negative margin, which may
    /// leave them empty). Empty bounds stay empty.
    pub fn expanded(self, margin: f32) -> Bounds {
        if self.is_empty() {
            self
        } else {
            Bounds {
                min: self.min - Vec3::splat(margin),
                max: self.max + Vec3::splat(margin),
            }
        }
    }

    /// The bounds of the box scaled about the origin by `factor` (positive) and then moved by
    /// `shift`. Empty bounds stay empty.
    pub fn scaled_and_moved(self, factor: f32, shift: Vec3) -> Bounds {
        if self.is_empty() {
            self
        } else {
            Bounds {
                min: self.min * factor + shift,
                max: self.max * factor + shift,
            }
        }
    }

    /// The eight corners, `min` first and `max` last (bit 0 of the index picks x, bit 1 y,
    /// bit 2 z from `max`). Meaningless for empty bounds.
    pub fn corners(&self) -> [Vec3; 8] {
        std::array::from_fn(|index| {
            Vec3::new(
                if index & 1 == 0 {
                    self.min.x
                } else {
                    self.max.x
                },
                if index & 2 == 0 {
                    self.min.y
                } else {
                    self.max.y
                },
                if index & 4 == 0 {
                    self.min.z
                } else {
                    self.max.z
                },
            )
        })
    }
}

/// Bounds of every joint, End Sites included, over the whole clip, in file units.
///
/// Clips of up to [`MAX_BOUNDS_FRAMES`] frames are evaluated frame by frame; longer ones at
/// that many evenly spaced frames, always including the first and the last. A clip without
/// frames gives the bounds of the rest pose; a skeleton without joints gives empty bounds.
pub fn clip_bounds(clip: &Clip, position_channels: PositionChannels) -> Bounds {
    clip_bounds_shown(clip, position_channels, UpAxis::Y)
}

/// [`clip_bounds`] of the clip as shown Y up, when the file's own up axis is `file_up`.
pub fn clip_bounds_shown(
    clip: &Clip,
    position_channels: PositionChannels,
    file_up: UpAxis,
) -> Bounds {
    clip_bounds_of_body(clip, position_channels, file_up, FigureLinks::rigid())
}

/// [`clip_bounds_shown`] of the joints `links` counts as the body (a ground root cut off by
/// a varying link is left out).
pub fn clip_bounds_of_body(
    clip: &Clip,
    position_channels: PositionChannels,
    file_up: UpAxis,
    links: &FigureLinks,
) -> Bounds {
    clip_bounds_of_body_in_place(clip, position_channels, file_up, links, None)
}

/// [`clip_bounds_of_body`] of the clip shown in place by `in_place` (each pose shifted by it
/// once turned Y up), or as it moves with `None`.
pub fn clip_bounds_of_body_in_place(
    clip: &Clip,
    position_channels: PositionChannels,
    file_up: UpAxis,
    links: &FigureLinks,
    in_place: Option<&InPlace>,
) -> Bounds {
    let display_from_file = file_up.display_from_file();
    let mut kinematics = ForwardKinematics::new(&clip.skeleton, position_channels);
    let mut pose = Pose::default();
    let mut bounds = Bounds::empty();
    for frame in sampled_frames(clip.motion.frame_count(), MAX_BOUNDS_FRAMES) {
        // With no frames, frame 0 evaluates to the rest pose.
        kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
        if file_up != UpAxis::Y {
            pose.transform_world(&display_from_file);
        }
        if let Some(in_place) = in_place {
            in_place.apply(&mut pose);
        }
        for (index, position) in pose.positions().enumerate() {
            if !links.is_detached(index) {
                bounds.include(position);
            }
        }
    }
    bounds
}

/// The bounds a camera frames for `clip` shown with `file_up` turned Y up: the body's
/// bounds over the clip ([`clip_bounds_of_body`]), grown to hold a joint marker
/// ([`crate::scene::limbs::MARKER_FRACTION`] of `figure.height`) when they are smaller, so
/// that a lone still joint is framed as its marker.
pub fn framed_clip_bounds(
    clip: &Clip,
    position_channels: PositionChannels,
    file_up: UpAxis,
    figure: &ClipFigure,
) -> Bounds {
    framed_clip_bounds_in_place(clip, position_channels, file_up, figure, None)
}

/// [`framed_clip_bounds`] of the clip shown in place by `in_place`, or as it moves with
/// `None`.
pub fn framed_clip_bounds_in_place(
    clip: &Clip,
    position_channels: PositionChannels,
    file_up: UpAxis,
    figure: &ClipFigure,
    in_place: Option<&InPlace>,
) -> Bounds {
    let bounds =
        clip_bounds_of_body_in_place(clip, position_channels, file_up, &figure.links, in_place);
    let marker = figure.height * crate::scene::limbs::MARKER_FRACTION;
    if !bounds.is_empty() && bounds.radius() < marker {
        bounds.expanded(marker)
    } else {
        bounds
    }
}

/// At most `max_samples` (at least 2) evenly spaced, increasing frame indices of a clip of
/// `frame_count` frames, including the first and the last; just frame 0 for no frames.
pub(crate) fn sampled_frames(
    frame_count: usize,
    max_samples: usize,
) -> impl Iterator<Item = usize> {
    let frame_count = frame_count.max(1);
    let samples = frame_count.min(max_samples.max(2));
    let last = frame_count - 1;
    (0..samples).map(move |sample| {
        if samples == frame_count {
            sample
        } else {
            // `samples >= 2` here; 128 bits so the product cannot overflow.
            (sample as u128 * last as u128 / (samples - 1) as u128) as usize
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::demo_clip;
    use crate::motion::{Channel, Joint, JointId, Motion, Skeleton};

    #[test]
    fn empty_bounds_are_empty_until_a_point_is_included() {
        let mut bounds = Bounds::empty();
        assert!(bounds.is_empty());
        assert_eq!(bounds.size(), Vec3::ZERO);
        assert_eq!(bounds.center(), Vec3::ZERO);
        assert_eq!(bounds.radius(), 0.0);
        bounds.include(Vec3::new(1.0, 2.0, 3.0));
        assert!(!bounds.is_empty());
        assert_eq!(bounds.size(), Vec3::ZERO);
        assert_eq!(bounds.center(), Vec3::new(1.0, 2.0, 3.0));
        bounds.include(Vec3::new(f32::NAN, 0.0, 0.0));
        bounds.include(Vec3::new(0.0, f32::INFINITY, 0.0));
        assert_eq!(bounds.min, Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(bounds.max, Vec3::new(1.0, 2.0, 3.0));
    }

    #[test]
    fn union_centre_size_and_radius_describe_the_box() {
        let a = Bounds::from_points([Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0)]);
        let b = Bounds::from_points([Vec3::new(0.0, 4.0, 4.0)]);
        let both = a.union(b);
        assert_eq!(both.min, Vec3::ZERO);
        assert_eq!(both.max, Vec3::new(2.0, 4.0, 4.0));
        assert_eq!(both.center(), Vec3::new(1.0, 2.0, 2.0));
        assert_eq!(both.size(), Vec3::new(2.0, 4.0, 4.0));
        assert_eq!(both.radius(), 3.0);
        assert_eq!(a.union(Bounds::empty()), a);
        assert_eq!(Bounds::empty().union(b), b);
        assert!(both.corners().iter().all(|&corner| both.contains(corner)));
        assert!(!both.contains(Vec3::new(0.0, 0.0, 5.0)));
        assert!(Bounds::empty().expanded(1.0).is_empty());
        assert_eq!(both.expanded(1.0).size(), Vec3::new(4.0, 6.0, 6.0));
    }

    #[test]
    fn demo_bounds_hold_every_joint_of_every_frame_and_a_person_of_177_cm() {
        let clip = demo_clip();
        let bounds = clip_bounds(&clip, PositionChannels::Replace);
        let mut kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
        let mut pose = Pose::default();
        let mut exact = Bounds::empty();
        for frame in 0..clip.motion.frame_count() {
            kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
            for position in pose.positions() {
                assert!(bounds.contains(position), "frame {frame}: {position}");
                exact.include(position);
            }
        }
        assert_eq!(bounds, exact);
        let height = bounds.size().y;
        assert!((170.0..=182.0).contains(&height), "height {height} cm");
        // Walking round a circle of 1.2 m radius: well over 2.4 m across the floor.
        assert!(
            bounds.size().x > 240.0 && bounds.size().z > 240.0,
            "{bounds:?}"
        );
    }

    fn sliding_root(frame_count: usize) -> Clip {
        let skeleton = Skeleton::new(vec![
            Joint {
                name: "Root".into(),
                parent: None,
                offset: Vec3::ZERO,
                channels: vec![Channel::PositionX],
                is_end_site: false,
            },
            Joint {
                name: "Root End".into(),
                parent: Some(JointId(0)),
                offset: Vec3::new(0.0, 3.0, 0.0),
                channels: vec![],
                is_end_site: true,
            },
        ])
        .expect("valid skeleton");
        let values = (0..frame_count).map(|frame| frame as f32).collect();
        let motion = Motion::new(0.01, 1, values).expect("whole frames");
        Clip::new(skeleton, motion).expect("matching channels")
    }

    #[test]
    fn a_clip_without_frames_has_the_bounds_of_its_rest_pose() {
        let mut clip = sliding_root(0);
        clip.skeleton = demo_clip().skeleton;
        clip.motion = Motion::new(0.01, clip.skeleton.channel_count(), vec![]).expect("no frames");
        let bounds = clip_bounds(&clip, PositionChannels::Replace);
        assert_eq!(bounds, Bounds::from_points(clip.skeleton.rest_positions()));
        assert!(!bounds.is_empty());
    }

    #[test]
    fn long_clips_are_sampled_but_keep_their_first_and_last_frame() {
        let clip = sliding_root(3 * MAX_BOUNDS_FRAMES + 7);
        let bounds = clip_bounds(&clip, PositionChannels::Replace);
        assert_eq!(bounds.min, Vec3::ZERO);
        assert_eq!(
            bounds.max,
            Vec3::new((3 * MAX_BOUNDS_FRAMES + 6) as f32, 3.0, 0.0)
        );
    }

    #[test]
    fn sampled_frames_are_even_increasing_and_include_both_ends() {
        for (frame_count, max_samples) in [
            (0, 10),
            (1, 10),
            (2, 10),
            (10, 10),
            (11, 10),
            (1_000_003, 10_000),
            (5, 1),
        ] {
            let frames: Vec<usize> = sampled_frames(frame_count, max_samples).collect();
            assert!(
                frames.len() <= max_samples.max(2),
                "{frame_count}: {}",
                frames.len()
            );
            assert_eq!(frames.first(), Some(&0));
            assert_eq!(frames.last(), Some(&frame_count.max(1).saturating_sub(1)));
            assert!(frames.windows(2).all(|pair| pair[0] < pair[1]));
            if frame_count <= max_samples {
                assert_eq!(frames.len(), frame_count.max(1));
            }
        }
        let gaps: Vec<usize> = sampled_frames(1_000_003, 10_000)
            .collect::<Vec<_>>()
            .windows(2)
            .map(|pair| pair[1] - pair[0])
            .collect();
        assert!(gaps.iter().all(|&gap| gap == 100 || gap == 101));
    }
}

//! Starting points for a new character: a lone root, the demo's humanoid or a single chain,
//! each standing in its rest pose on the floor for a chosen number of frames, ready to be
//! built on with the document's skeleton commands and animated with keys. Pure data; it
//! knows nothing of files, Vulkan, egui or winit.
#![forbid(unsafe_code)]

use glam::Vec3;

use crate::demo;
use crate::edit::document::{EditError, check_frame_count, check_frame_time};
use crate::motion::clip::{Clip, Motion};
use crate::motion::skeleton::{Channel, ChannelLayout, Joint, JointId, Skeleton};

/// Frames of a new character when nothing else is chosen: 2 s at 30 frames per second.
pub const DEFAULT_FRAME_COUNT: usize = 60;
/// Seconds between frames of a new character when nothing else is chosen.
pub const DEFAULT_FRAME_TIME_SECS: f64 = 1.0 / 30.0;
/// Joints after the root in the chain template.
pub const CHAIN_SEGMENTS: usize = 4;
/// Length of each bone of the chain template (and of the lone root's End Site), in file
/// units: centimetres, like the humanoid.
pub const SEGMENT_LENGTH: f32 = 10.0;

/// How many frames a new character has and how far apart they are.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Frames; at least one.
    pub frame_count: usize,
    /// Seconds between frames; positive and finite.
    pub frame_time_secs: f64,
}

impl Default for Timing {
    /// 60 frames at 1/30 s: 2 s at 30 frames per second.
    fn default() -> Timing {
        Timing {
            frame_count: DEFAULT_FRAME_COUNT,
            frame_time_secs: DEFAULT_FRAME_TIME_SECS,
        }
    }
}

/// The skeleton a new character starts from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Template {
    /// One root joint, `Root`, with position and rotation channels and an End Site above it.
    #[default]
    Root,
    /// The demo's humanoid ([`demo::humanoid_skeleton`]): the same joints, names, offsets and
    /// channels, standing with its toes on the floor.
    Humanoid,
    /// `Root` (positions and rotations) and [`CHAIN_SEGMENTS`] joints `Segment1`... above it
    /// in a straight line up, [`SEGMENT_LENGTH`] apart, with an End Site at the top.
    Chain,
}

impl Template {
    /// Every template.
    pub const ALL: [Template; 3] = [Template::Root, Template::Humanoid, Template::Chain];

    /// Its name, as the command line takes it: `root`, `humanoid` or `chain`.
    pub fn name(self) -> &'static str {
        match self {
            Template::Root => "root",
            Template::Humanoid => "humanoid",
            Template::Chain => "chain",
        }
    }

    /// The template's skeleton.
    pub fn skeleton(self) -> Skeleton {
        match self {
            Template::Humanoid => demo::humanoid_skeleton(),
            Template::Root => chain_skeleton(0),
            Template::Chain => chain_skeleton(CHAIN_SEGMENTS),
        }
    }
}

/// `Root` and `segments` joints above it, then an End Site.
fn chain_skeleton(segments: usize) -> Skeleton {
    let mut joints = vec![Joint {
        name: "Root".to_owned(),
        parent: None,
        offset: Vec3::ZERO,
        channels: ChannelLayout::ROOT.channels(),
        is_end_site: false,
    }];
    for segment in 1..=segments {
        joints.push(Joint {
            name: format!("Segment{segment}"),
            parent: Some(JointId(segment as u32 - 1)),
            offset: Vec3::Y * SEGMENT_LENGTH,
            channels: ChannelLayout::JOINT.channels(),
            is_end_site: false,
        });
    }
    joints.push(Joint {
        name: format!("{} End", joints[segments].name),
        parent: Some(JointId(segments as u32)),
        offset: Vec3::Y * SEGMENT_LENGTH,
        channels: Vec::new(),
        is_end_site: true,
    });
    Skeleton::new(joints).expect("a chain is a well formed skeleton")
}

/// The template's skeleton in its rest pose for `timing`'s frames (see [`rest_clip`]).
pub fn template_clip(template: Template, timing: Timing) -> Result<Clip, EditError> {
    rest_clip(template.skeleton(), timing)
}

/// `skeleton` standing still in its rest pose: every frame has rotations at zero and position
/// channels at the joint's OFFSET (they replace it, this program's convention), except each
/// root's `Yposition`, which lifts its skeleton until the lowest joint or End Site is at
/// y = 0. Refuses a frame count of zero, more than [`crate::edit::MAX_MOTION_VALUES`]
/// values, a skeleton without channels and a frame time that is not a positive number.
pub fn rest_clip(skeleton: Skeleton, timing: Timing) -> Result<Clip, EditError> {
    let channel_count = skeleton.channel_count();
    check_frame_count(timing.frame_count, channel_count)?;
    check_frame_time(timing.frame_time_secs)?;
    let mut row = vec![0.0f32; channel_count];
    for id in skeleton.ids() {
        let joint = skeleton.joint(id);
        let first = skeleton.first_channel(id);
        for (column, channel) in (first..).zip(&joint.channels) {
            if !channel.is_rotation() {
                row[column] = joint.offset[channel.axis()];
            }
        }
    }
    let rest = skeleton.rest_positions();
    let roots: Vec<JointId> = skeleton.roots().collect();
    for (index, &root) in roots.iter().enumerate() {
        // A root's subtree runs up to the next root (joints are in depth-first order).
        let end = roots.get(index + 1).map_or(rest.len(), |next| next.index());
        let lowest = rest[root.index()..end]
            .iter()
            .map(|position| position.y)
            .fold(f32::INFINITY, f32::min);
        if let Some(column) = skeleton.channel_index(root, Channel::PositionY) {
            row[column] = skeleton.joint(root).offset.y - lowest;
        }
    }
    let mut values = Vec::with_capacity(timing.frame_count * channel_count);
    for _ in 0..timing.frame_count {
        values.extend_from_slice(&row);
    }
    let motion = Motion::new(timing.frame_time_secs, channel_count, values)
        .map_err(|_| EditError::NoChannels)?;
    Ok(Clip::new(skeleton, motion).expect("the rows are laid out for the skeleton"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::pose::{ForwardKinematics, Pose, PositionChannels};

    fn lowest_and_highest(clip: &Clip, position_channels: PositionChannels) -> (f32, f32) {
        let mut kinematics = ForwardKinematics::new(&clip.skeleton, position_channels);
        let mut pose = Pose::default();
        kinematics.evaluate_frame(&clip.motion, 0, &mut pose);
        pose.positions()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(low, high), p| {
                (low.min(p.y), high.max(p.y))
            })
    }

    #[test]
    fn the_humanoid_is_the_demo_skeleton_standing_on_the_floor() {
        let clip = template_clip(Template::Humanoid, Timing::default()).expect("valid timing");
        assert_eq!(clip.skeleton, demo::demo_clip().skeleton);
        assert_eq!(clip.motion.frame_count(), DEFAULT_FRAME_COUNT);
        assert_eq!(clip.motion.frame_time_secs(), 1.0 / 30.0);
        let hips = clip.skeleton.find("Hips").expect("hips");
        let height = clip
            .skeleton
            .channel_index(hips, Channel::PositionY)
            .expect("a Yposition");
        // Hip drop, thigh, shin and ankle height: 5 + 43 + 42 + 8 cm.
        assert_eq!(clip.motion.frame(0)[height], 98.0);
        for position_channels in [PositionChannels::Replace, PositionChannels::Add] {
            let (low, high) = lowest_and_highest(&clip, position_channels);
            assert!(low.abs() < 1e-4, "{low}");
            assert!((high - clip.skeleton.rest_height()).abs() < 1e-3);
        }
        // Every frame is the same rest pose, all rotations zero.
        for frame in 0..clip.motion.frame_count() {
            assert_eq!(clip.motion.frame(frame), clip.motion.frame(0));
        }
        let rotations = clip
            .skeleton
            .ids()
            .flat_map(|id| {
                let first = clip.skeleton.first_channel(id);
                let joint = clip.skeleton.joint(id);
                (first..)
                    .zip(&joint.channels)
                    .filter(|(_, channel)| channel.is_rotation())
                    .map(|(column, _)| column)
                    .collect::<Vec<_>>()
            })
            .map(|column| clip.motion.frame(0)[column]);
        assert!(rotations.into_iter().all(|angle| angle == 0.0));
    }

    #[test]
    fn the_chain_and_the_root_stand_up_from_the_floor() {
        let chain = template_clip(Template::Chain, Timing::default()).expect("valid");
        let names: Vec<&str> = chain
            .skeleton
            .joints()
            .iter()
            .map(|joint| joint.name.as_str())
            .collect();
        assert_eq!(
            names,
            [
                "Root",
                "Segment1",
                "Segment2",
                "Segment3",
                "Segment4",
                "Segment4 End"
            ]
        );
        assert!(chain.skeleton.joints()[5].is_end_site);
        assert_eq!(chain.skeleton.channel_count(), 6 + 3 * CHAIN_SEGMENTS);
        assert_eq!(
            lowest_and_highest(&chain, PositionChannels::Replace),
            (0.0, 50.0)
        );
        let root = template_clip(Template::Root, Timing::default()).expect("valid");
        assert_eq!(root.skeleton.joints().len(), 2);
        assert_eq!(root.motion.values(), vec![0.0; 6 * DEFAULT_FRAME_COUNT]);
    }

    #[test]
    fn bad_timings_are_refused() {
        let timing = |frame_count, frame_time_secs| Timing {
            frame_count,
            frame_time_secs,
        };
        assert_eq!(
            template_clip(Template::Chain, timing(0, 0.1)),
            Err(EditError::NoFrames)
        );
        for secs in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                template_clip(Template::Chain, timing(5, secs)),
                Err(EditError::BadFrameTime { .. })
            ));
        }
        assert!(matches!(
            template_clip(Template::Humanoid, timing(usize::MAX / 2, 0.1)),
            Err(EditError::TooManyFrames { .. })
        ));
        let one = template_clip(Template::Root, timing(1, 0.5)).expect("one frame");
        assert_eq!(one.motion.frame_count(), 1);
        assert_eq!(one.motion.frame_time_secs(), 0.5);
    }
}

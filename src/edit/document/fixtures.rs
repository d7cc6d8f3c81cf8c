//! A small capture and helpers shared by the document's tests.

use glam::Vec3;

use crate::edit::document::{Document, EditCommand};
use crate::edit::keys::{Falloff, Interpolation, Key};
use crate::motion::clip::{Clip, Motion};
use crate::motion::skeleton::{Channel, Joint, JointId, Skeleton};

pub(super) const FRAMES: usize = 40;
/// Hips: PositionX, PositionY, RotationZ (columns 0 to 2); Spine: RotationX, RotationY
/// (columns 3 and 4); then Spine's End Site.
pub(super) const CHANNELS: usize = 5;
pub(super) const SPINE: JointId = JointId(1);
pub(super) const SPINE_END: JointId = JointId(2);

pub(super) fn skeleton() -> Skeleton {
    let joint = |name: &str, parent: Option<u32>, channels: Vec<Channel>| Joint {
        name: name.to_owned(),
        parent: parent.map(JointId),
        offset: Vec3::new(0.0, 10.0, 0.0),
        channels,
        is_end_site: false,
    };
    Skeleton::new(vec![
        joint(
            "Hips",
            None,
            vec![Channel::PositionX, Channel::PositionY, Channel::RotationZ],
        ),
        joint(
            "Spine",
            Some(0),
            vec![Channel::RotationX, Channel::RotationY],
        ),
        Joint {
            is_end_site: true,
            ..joint("Spine End", Some(1), vec![])
        },
    ])
    .expect("valid skeleton")
}

pub(super) fn clip_of(frame_count: usize, value: impl Fn(usize, usize) -> f32) -> Clip {
    let values = (0..frame_count)
        .flat_map(|frame| (0..CHANNELS).map(move |channel| (frame, channel)))
        .map(|(frame, channel)| value(frame, channel))
        .collect();
    let motion = Motion::new(1.0 / 30.0, CHANNELS, values).expect("whole frames");
    Clip::new(skeleton(), motion).expect("matching channels")
}

/// A capture where every channel moves: channel `c` at frame `f` is `f + 100 c + 0.1`,
/// except frames 34 and 36, which hold `-0.0` (bits a careless copy would lose).
pub(super) fn captured_clip() -> Clip {
    clip_of(FRAMES, |frame, channel| {
        if frame == 34 || frame == 36 {
            -0.0
        } else {
            frame as f32 + 100.0 * channel as f32 + 0.1
        }
    })
}

pub(super) fn rest_clip() -> Clip {
    clip_of(FRAMES, |_, _| 0.0)
}

pub(super) fn set_key(
    channel: usize,
    frame: usize,
    value: f32,
    interpolation: Interpolation,
) -> EditCommand {
    EditCommand::SetKey {
        channel,
        frame,
        value,
        interpolation,
    }
}

pub(super) fn value(document: &Document, channel: usize, frame: usize) -> f32 {
    document.value_at(channel, frame).expect("inside the clip")
}

pub(super) fn captured(document: &Document, channel: usize, frame: usize) -> f32 {
    document
        .captured_value(channel, frame)
        .expect("inside the clip")
}

pub(super) fn assert_close(actual: f32, expected: f64) {
    assert!(
        (f64::from(actual) - expected).abs() < 1e-3,
        "{actual} != {expected}"
    );
}

/// Everything a document shows: every evaluated row (as bits), names, falloff and keys.
#[derive(Debug, PartialEq)]
pub(super) struct Snapshot {
    rows: Vec<Vec<u32>>,
    names: Vec<String>,
    falloff: Falloff,
    keys: Vec<Vec<Key>>,
    skeleton: Skeleton,
    frame_time_bits: u64,
}

pub(super) fn snapshot(document: &Document) -> Snapshot {
    let mut row = Vec::new();
    let rows = (0..document.frame_count())
        .map(|frame| {
            document.evaluated_row(frame, &mut row);
            row.iter().map(|value| value.to_bits()).collect()
        })
        .collect();
    let names = document
        .skeleton()
        .ids()
        .map(|joint| document.joint_name(joint).expect("joint").to_owned())
        .collect();
    let keys = (0..document.channel_count())
        .map(|channel| document.keys(channel).to_vec())
        .collect();
    Snapshot {
        rows,
        names,
        falloff: document.falloff(),
        keys,
        skeleton: document.skeleton().clone(),
        frame_time_bits: document.captured().motion.frame_time_secs().to_bits(),
    }
}

//! Property tests over random captures and random commands, skeleton commands included:
//! undo gives back the original, redo the edited state, the journal replays the document
//! and its history, skeleton commands keep End Sites on leaves and names unique, and baking
//! matches evaluation.

use std::collections::BTreeSet;

use glam::Vec3;
use proptest::prelude::*;

use super::fixtures::*;
use crate::edit::document::{Document, EditCommand};
use crate::edit::keys::{Falloff, FrameFalloff, Interpolation};
use crate::motion::clip::{Clip, Motion};
use crate::motion::skeleton::{ChannelLayout, JointId, RotationOrder, is_writable_name};

/// A command as random testing makes it: often valid, sometimes not.
fn command() -> impl Strategy<Value = EditCommand> {
    key_command().prop_recursive(2, 12, 4, |inner| {
        proptest::collection::vec(inner, 0..4).prop_map(EditCommand::Batch)
    })
}

/// A key, falloff or rename command, no batch.
fn key_command() -> BoxedStrategy<EditCommand> {
    let channel = 0..CHANNELS + 1;
    let frame = 0..FRAMES + 2;
    let interpolation = prop_oneof![
        Just(Interpolation::Linear),
        Just(Interpolation::Smooth),
        Just(Interpolation::Curve)
    ];
    let value = prop_oneof![-200.0f32..200.0, Just(0.0f32), Just(-0.0f32)];
    let leaf = prop_oneof![
        4 => (channel.clone(), frame.clone(), value, interpolation.clone()).prop_map(
            |(channel, frame, value, interpolation)| EditCommand::SetKey {
                channel,
                frame,
                value,
                interpolation,
            }
        ),
        2 => (channel.clone(), frame.clone(), frame.clone()).prop_map(
            |(channel, from_frame, to_frame)| EditCommand::MoveKey {
                channel,
                from_frame,
                to_frame,
            }
        ),
        2 => (channel.clone(), frame.clone())
            .prop_map(|(channel, frame)| EditCommand::DeleteKey { channel, frame }),
        1 => (channel.clone(), frame.clone(), 0..8usize, proptest::collection::btree_map(0..FRAMES + 2, -50.0f32..50.0, 0..4))
            .prop_map(|(channel, start, length, keys)| EditCommand::ReplaceKeys {
                channel,
                frames: start..start + length,
                keys: keys.into_iter().collect(),
                interpolation: Interpolation::Curve,
            }),
        1 => (channel.clone(), frame, interpolation.clone()).prop_map(|(channel, frame, interpolation)| {
            EditCommand::SetKeyInterpolation {
                channel,
                frame,
                interpolation,
            }
        }),
        1 => prop_oneof![
            (0..6usize).prop_map(Falloff::Frames),
            (0.0..0.3f64).prop_map(Falloff::Seconds),
            Just(Falloff::Hold)
        ]
            .prop_map(EditCommand::SetFalloff),
        1 => (
            0..4u32,
            proptest::sample::select(vec!["Hips", "Spine", "Chest", "Neck", "", "A\nB", " x"])
        )
            .prop_map(|(joint, name)| EditCommand::RenameJoint {
                joint: JointId(joint),
                name: name.to_owned(),
            }),
        1 => (
            0..3usize,
            0..4u32,
            0..3usize,
            0..FRAMES + 2,
            0..FRAMES / 2,
            0..4usize,
            prop_oneof![
                (-30.0f32..30.0, -30.0f32..30.0, -30.0f32..30.0).prop_map(|(x, y, z)| Vec3::new(x, y, z)),
                Just(Vec3::new(f32::INFINITY, 0.0, 0.0)),
            ],
        )
            .prop_map(|(index, joint, bones, start, length, blend, target)| EditCommand::SetPin {
                index,
                pin: crate::edit::document::Pin {
                    joint: JointId(joint),
                    bones,
                    frames: start..start + length,
                    blend_in_frames: blend,
                    blend_out_frames: blend,
                    target,
                },
            }),
        1 => (0..3usize).prop_map(|index| EditCommand::RemovePin { index }),
        1 => (
            channel.clone(),
            proptest::collection::vec((0..FRAMES + 2, -200.0f32..200.0), 0..6),
            interpolation.clone(),
        )
            .prop_map(|(channel, mut keys, interpolation)| {
                // Mostly in order, sometimes not (refused).
                if keys.len() % 3 != 2 {
                    keys.sort_by_key(|&(frame, _)| frame);
                    keys.dedup_by_key(|&mut (frame, _)| frame);
                }
                EditCommand::SetKeys {
                    channel,
                    keys,
                    interpolation,
                }
            }),
        1 => Just(EditCommand::BakePins),
    ];
    leaf.boxed()
}

/// A skeleton command as random testing makes it: often valid, sometimes not.
fn skeleton_command() -> BoxedStrategy<EditCommand> {
    let joint = (0..6u32).prop_map(JointId);
    let name = proptest::sample::select(vec!["Hips", "Spine", "Arm", "Leg", "Tail", "", "x}"])
        .prop_map(str::to_owned);
    let offset = prop_oneof![
        Just(Vec3::ZERO),
        (-20.0f32..20.0, -20.0f32..20.0, -20.0f32..20.0).prop_map(|(x, y, z)| Vec3::new(x, y, z)),
        Just(Vec3::new(f32::NAN, 0.0, 0.0)),
    ];
    let layout = (
        any::<bool>(),
        proptest::sample::select(RotationOrder::ALL.to_vec()),
    )
        .prop_map(|(positions, rotation_order)| ChannelLayout {
            positions,
            rotation_order,
        });
    prop_oneof![
        3 => (joint.clone(), name.clone(), offset.clone(), layout.clone()).prop_map(
            |(parent, name, offset, channels)| EditCommand::AddJoint {
                parent,
                name,
                offset,
                channels,
            }
        ),
        1 => (joint.clone(), name)
            .prop_map(|(above, name)| EditCommand::InsertJoint { above, name }),
        2 => joint.clone().prop_map(|joint| EditCommand::DeleteJoint { joint }),
        1 => (joint.clone(), offset)
            .prop_map(|(joint, offset)| EditCommand::SetOffset { joint, offset }),
        1 => (joint.clone(), layout)
            .prop_map(|(joint, channels)| EditCommand::SetChannels { joint, channels }),
        1 => (joint, 0..3usize)
            .prop_map(|(joint, to_index)| EditCommand::MoveJoint { joint, to_index }),
        1 => (0..FRAMES + 5).prop_map(EditCommand::SetFrameCount),
        1 => prop_oneof![Just(0.01f64), Just(0.5), Just(0.0)].prop_map(EditCommand::SetFrameTime),
    ]
    .boxed()
}

/// Any command, skeleton commands included, in batches too.
fn any_command() -> impl Strategy<Value = EditCommand> {
    prop_oneof![3 => key_command(), 2 => skeleton_command()].prop_recursive(2, 12, 4, |inner| {
        proptest::collection::vec(inner, 0..4).prop_map(EditCommand::Batch)
    })
}

/// What random testing does to a document.
#[derive(Clone, Debug)]
enum Action {
    Apply(EditCommand),
    BeginGroup,
    EndGroup,
    Undo,
    Redo,
}

fn action() -> impl Strategy<Value = Action> {
    prop_oneof![
        8 => any_command().prop_map(Action::Apply),
        1 => Just(Action::BeginGroup),
        1 => Just(Action::EndGroup),
        1 => Just(Action::Undo),
        1 => Just(Action::Redo),
    ]
}

fn perform(document: &mut Document, action: &Action) {
    match action {
        Action::Apply(command) => {
            let _ = document.apply(command.clone());
        }
        Action::BeginGroup => document.begin_group(),
        Action::EndGroup => document.end_group(),
        Action::Undo => {
            document.undo();
        }
        Action::Redo => {
            document.redo();
        }
    }
}

fn random_capture() -> impl Strategy<Value = Clip> {
    proptest::collection::vec(
        prop_oneof![-1000.0f32..1000.0, Just(0.0f32), Just(-0.0f32)],
        FRAMES * CHANNELS,
    )
    .prop_map(|values| {
        let motion = Motion::new(1.0 / 30.0, CHANNELS, values).expect("whole frames");
        Clip::new(skeleton(), motion).expect("matching channels")
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn as_many_undos_as_commands_give_back_the_original(
        clip in random_capture(),
        actions in proptest::collection::vec(action(), 0..30),
    ) {
        let mut document = Document::new(clip);
        let original = snapshot(&document);
        let original_layer = document.layer.clone();
        for action in &actions {
            perform(&mut document, action);
        }
        for _ in &actions {
            document.undo();
        }
        prop_assert_eq!(snapshot(&document), original);
        prop_assert_eq!(&document.layer, &original_layer);
        prop_assert!(!document.is_dirty());
        prop_assert!(!document.can_undo());
    }

    #[test]
    fn redo_after_undo_restores_the_same_state(
        clip in random_capture(),
        actions in proptest::collection::vec(action(), 0..30),
    ) {
        let mut document = Document::new(clip);
        for action in &actions {
            perform(&mut document, action);
        }
        document.end_group();
        let edited = snapshot(&document);
        let baked = document.baked_clip();
        let mut undone = 0;
        while document.undo() {
            undone += 1;
        }
        for _ in 0..undone {
            prop_assert!(document.redo());
        }
        prop_assert_eq!(snapshot(&document), edited);
        prop_assert_eq!(document.baked_clip(), baked);
    }

    #[test]
    fn replaying_the_journal_rebuilds_the_document_and_its_history(
        clip in random_capture(),
        actions in proptest::collection::vec(action(), 0..30),
        save_after in 0usize..30,
    ) {
        let mut document = Document::new(clip.clone());
        for (index, action) in actions.iter().enumerate() {
            perform(&mut document, action);
            if index == save_after {
                document.mark_saved();
            }
        }
        let mut replayed = Document::new(clip);
        for entry in &document.journal().entries {
            prop_assert_eq!(replayed.replay(entry), Ok(()));
        }
        prop_assert_eq!(replayed.journal(), document.journal());
        prop_assert_eq!(replayed.is_grouping(), document.is_grouping());
        document.end_group();
        replayed.end_group();
        prop_assert_eq!(snapshot(&replayed), snapshot(&document));
        prop_assert_eq!(replayed.is_dirty(), document.is_dirty());
        prop_assert_eq!(replayed.redo_step_count(), document.redo_step_count());
        // Every state of the history, back and forth, is the same in both.
        while document.undo() {
            prop_assert!(replayed.undo());
            prop_assert_eq!(snapshot(&replayed), snapshot(&document));
            prop_assert_eq!(replayed.is_dirty(), document.is_dirty());
        }
        prop_assert!(!replayed.can_undo());
        while document.redo() {
            prop_assert!(replayed.redo());
            prop_assert_eq!(snapshot(&replayed), snapshot(&document));
        }
        prop_assert!(!replayed.can_redo());
    }

    #[test]
    fn skeleton_commands_keep_end_sites_on_leaves_and_names_unique(
        clip in random_capture(),
        actions in proptest::collection::vec(action(), 0..30),
    ) {
        let mut document = Document::new(clip);
        for action in &actions {
            perform(&mut document, action);
        }
        let skeleton = document.skeleton();
        let mut names = BTreeSet::new();
        for joint in skeleton.ids().filter(|&joint| !skeleton.joint(joint).is_end_site) {
            let (end_sites, joints): (Vec<JointId>, Vec<JointId>) = skeleton
                .children(joint)
                .partition(|&child| skeleton.joint(child).is_end_site);
            prop_assert_eq!(end_sites.len(), usize::from(joints.is_empty()));
            let name = document.joint_name(joint).expect("joint").to_owned();
            prop_assert!(is_writable_name(&name));
            prop_assert!(names.insert(name));
        }
        // The keys sit on channels and frames that exist.
        for (channel, keys) in document.keyed_channels() {
            prop_assert!(channel < document.channel_count());
            for key in keys.keys() {
                prop_assert!(key.frame < document.frame_count());
            }
        }
        prop_assert_eq!(document.baked_clip().skeleton, document.renamed_skeleton());
    }

    #[test]
    fn baking_matches_evaluation_and_leaves_unreached_frames_alone(
        clip in random_capture(),
        actions in proptest::collection::vec(command(), 0..12),
    ) {
        let mut document = Document::new(clip);
        for command in actions {
            let _ = document.apply(command);
        }
        let baked = document.baked_clip();
        let reach = match document.falloff_frames() {
            FrameFalloff::Frames(frames) => Some(frames),
            FrameFalloff::Hold => None,
        };
        let mut row = Vec::new();
        let mut kinematics = crate::motion::pose::ForwardKinematics::new(
            document.skeleton(),
            crate::motion::pose::PositionChannels::Replace,
        );
        let mut pose = crate::motion::pose::Pose::default();
        for frame in 0..document.frame_count() {
            document.evaluated_row(frame, &mut row);
            // Pins sit on top of the keys, in the save as in the view.
            let pinned = document.apply_pins(frame, &mut kinematics, &mut pose, &mut row);
            for (channel, evaluated) in row.iter().enumerate() {
                let baked_value = baked.motion.frame(frame)[channel];
                prop_assert_eq!(baked_value.to_bits(), evaluated.to_bits());
                let keys = document.keys(channel);
                let unreached = match (reach, keys.first(), keys.last()) {
                    (_, None, _) | (_, _, None) => true,
                    (Some(reach), Some(first), Some(last)) => {
                        frame + reach <= first.frame && frame != first.frame
                            || frame >= last.frame + reach && frame != last.frame
                    }
                    (None, _, _) => false,
                };
                if unreached && !pinned {
                    prop_assert_eq!(
                        baked_value.to_bits(),
                        document.captured().motion.frame(frame)[channel].to_bits()
                    );
                }
            }
        }
    }
}

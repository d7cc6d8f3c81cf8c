//! Property tests: random skeletons and motions survive writing and reading, and edits through
//! the faithful writer change only the text of what was edited.

use bvh_studio::bvh::{FrameOrigin, read_bvh, write_bvh};
use bvh_studio::motion::{Channel, Clip, Joint, JointId, Motion, Skeleton};
use glam::Vec3;
use proptest::prelude::*;

/// A joint before it is placed: its parent as "how many open joints to close first".
#[derive(Clone, Debug)]
struct JointPlan {
    name: String,
    pops: usize,
    offset: [f32; 3],
    channels: Vec<Channel>,
    end_site: Option<[f32; 3]>,
}

fn finite() -> impl Strategy<Value = f32> {
    prop_oneof![
        -1000.0f32..1000.0,
        Just(0.0f32),
        Just(-0.0f32),
        (-1e-6f32..1e-6),
        (-1e7f32..1e7),
    ]
}

fn channels() -> impl Strategy<Value = Vec<Channel>> {
    Just(Channel::ALL.to_vec())
        .prop_shuffle()
        .prop_flat_map(|all| (0..=6usize).prop_map(move |count| all[..count].to_vec()))
}

fn name() -> impl Strategy<Value = String> {
    "[A-Za-z][A-Za-z0-9_:.\\- ]{0,12}[A-Za-z0-9]"
}

fn joint_plan() -> impl Strategy<Value = JointPlan> {
    (
        name(),
        0..3usize,
        [finite(), finite(), finite()],
        channels(),
        proptest::option::of([finite(), finite(), finite()]),
    )
        .prop_map(|(name, pops, offset, channels, end_site)| JointPlan {
            name,
            pops,
            offset,
            channels,
            end_site,
        })
}

/// Builds a depth-first skeleton (a forest when pops close every open joint).
fn build(plans: &[JointPlan]) -> Skeleton {
    let mut joints: Vec<Joint> = Vec::new();
    let mut open: Vec<usize> = Vec::new();
    for plan in plans {
        for _ in 0..plan.pops {
            open.pop();
        }
        let index = joints.len();
        joints.push(Joint {
            name: plan.name.clone(),
            parent: open.last().map(|&parent| JointId(parent as u32)),
            offset: Vec3::from(plan.offset),
            channels: plan.channels.clone(),
            is_end_site: false,
        });
        if let Some(end) = plan.end_site {
            joints.push(Joint {
                name: format!("{} End", plan.name),
                parent: Some(JointId(index as u32)),
                offset: Vec3::from(end),
                channels: vec![],
                is_end_site: true,
            });
        } else {
            open.push(index);
        }
    }
    Skeleton::new(joints).expect("plans build depth-first skeletons")
}

fn clip() -> impl Strategy<Value = Clip> {
    (
        proptest::collection::vec(joint_plan(), 1..8),
        0..5usize,
        prop_oneof![Just(1.0 / 30.0), Just(0.0083333), 0.001f64..2.0],
    )
        .prop_flat_map(|(plans, frames, frame_time)| {
            let skeleton = build(&plans);
            let count = skeleton.channel_count() * frames;
            proptest::collection::vec(finite(), count).prop_map(move |values| {
                let motion =
                    Motion::new(frame_time, skeleton.channel_count(), values).expect("finite");
                Clip::new(skeleton.clone(), motion).expect("fits")
            })
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn a_written_clip_reads_back_exactly(clip in clip()) {
        let written = write_bvh(&clip, None, FrameOrigin::New);
        let loaded = read_bvh(written.clone()).map_err(|e| TestCaseError::fail(format!("{e}\n{}", String::from_utf8_lossy(&written))))?;
        prop_assert_eq!(&loaded.clip.motion, &clip.motion);
        prop_assert_eq!(&loaded.clip.skeleton, &clip.skeleton);
        // Writing what was read gives the same bytes.
        prop_assert!(write_bvh(&loaded.clip, Some(&loaded.source), FrameOrigin::Same) == written);
    }

    #[test]
    fn an_edit_rewrites_only_the_changed_numbers(
        clip in clip(),
        edits in proptest::collection::vec((any::<proptest::sample::Index>(), finite()), 1..4),
    ) {
        let written = write_bvh(&clip, None, FrameOrigin::New);
        let loaded = read_bvh(written.clone()).expect("reads");
        let mut edited = loaded.clip.clone();
        let channel_count = edited.motion.channel_count();
        let frame_count = edited.motion.frame_count();
        prop_assume!(channel_count > 0 && frame_count > 0);
        let mut touched_frames = std::collections::BTreeSet::new();
        for (index, value) in &edits {
            let slot = index.index(channel_count * frame_count);
            edited.motion.frame_mut(slot / channel_count)[slot % channel_count] = *value;
            touched_frames.insert(slot / channel_count);
        }
        let saved = write_bvh(&edited, Some(&loaded.source), FrameOrigin::Same);
        let again = read_bvh(saved.clone()).expect("reads");
        prop_assert_eq!(&again.clip, &edited);
        // Header and untouched frames are the same lines as before.
        let before: Vec<&[u8]> = written.split(|&b| b == b'\n').collect();
        let after: Vec<&[u8]> = saved.split(|&b| b == b'\n').collect();
        prop_assert_eq!(before.len(), after.len());
        let first_row = before.len() - 1 - frame_count;
        for (line, (a, b)) in before.iter().zip(&after).enumerate() {
            let is_touched_row = line >= first_row && touched_frames.contains(&(line - first_row));
            if !is_touched_row {
                prop_assert_eq!(a, b, "line {} changed", line + 1);
            }
        }
    }
}

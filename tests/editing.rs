//! Saving an edited document through the faithful writer: untouched frame lines keep their
//! text, edited values read back exactly, and the saved file poses like the editor did.

use bvh_studio::bvh::{FrameOrigin, read_bvh, write_bvh};
use bvh_studio::edit::{Document, EditCommand, Falloff, Interpolation};
use bvh_studio::motion::{ForwardKinematics, Pose, PositionChannels};

/// The demo walk as a BVH file, read back with its source text.
fn demo_file() -> (Vec<u8>, bvh_studio::bvh::LoadedBvh) {
    let clip = bvh_studio::demo::demo_clip();
    let bytes = write_bvh(&clip, None, FrameOrigin::New);
    let loaded = read_bvh(bytes.clone()).expect("the written demo reads back");
    (bytes, loaded)
}

fn frame_lines(text: &str) -> Vec<&str> {
    let motion = text.find("Frame Time").expect("a motion section");
    text[motion..].lines().skip(1).collect()
}

#[test]
fn an_edited_file_keeps_untouched_frames_and_reads_back_as_the_editor_showed() {
    let (original, loaded) = demo_file();
    let skeleton = &loaded.clip.skeleton;
    let joint = skeleton
        .find("LeftForeArm")
        .expect("the demo has a left forearm");
    let channel = skeleton.first_channel(joint) + 1;
    let mut document = Document::with_falloff(loaded.clip.clone(), Falloff::Frames(12));
    for (frame, value) in [(100, 35.5f32), (130, -20.25)] {
        document
            .apply(EditCommand::SetKey {
                channel,
                frame,
                value,
                interpolation: Interpolation::Smooth,
            })
            .expect("a valid key");
    }
    let saved = write_bvh(
        &document.baked_clip(),
        Some(&loaded.source),
        FrameOrigin::Same,
    );

    // Frame lines farther than the falloff from the keys are the original text.
    let (original_text, saved_text) = (
        String::from_utf8(original).expect("text"),
        String::from_utf8(saved.clone()).expect("text"),
    );
    let (before, after) = (frame_lines(&original_text), frame_lines(&saved_text));
    assert_eq!(before.len(), after.len());
    for (frame, (old, new)) in before.iter().zip(&after).enumerate() {
        let touched = (100 - 12..=130 + 12).contains(&frame);
        if !touched {
            assert_eq!(old, new, "frame {frame} changed");
        }
    }
    assert_ne!(before[100], after[100]);
    // Only the edited channel's number changed on a keyed frame.
    let changed: Vec<usize> = before[100]
        .split_whitespace()
        .zip(after[100].split_whitespace())
        .enumerate()
        .filter(|(_, (old, new))| old != new)
        .map(|(index, _)| index)
        .collect();
    assert_eq!(changed, vec![channel]);

    // The file reads back to exactly what the editor evaluated, and poses the same.
    let reread = read_bvh(saved).expect("the saved file reads");
    let mut row = Vec::new();
    let mut kinematics = ForwardKinematics::new(&reread.clip.skeleton, PositionChannels::Replace);
    let (mut saved_pose, mut editor_pose) = (Pose::default(), Pose::default());
    for frame in [0, 95, 100, 115, 130, 142, 200] {
        document.evaluated_row(frame, &mut row);
        assert_eq!(reread.clip.motion.frame(frame), &row[..], "frame {frame}");
        kinematics.evaluate_frame(&reread.clip.motion, frame, &mut saved_pose);
        let mut editor_kinematics =
            ForwardKinematics::new(document.skeleton(), PositionChannels::Replace);
        document.evaluate_frame(frame, &mut editor_kinematics, &mut editor_pose);
        assert_eq!(saved_pose.world_from_joint, editor_pose.world_from_joint);
    }
    assert_eq!(reread.clip.motion.frame(100)[channel], 35.5);
    assert_eq!(reread.clip.motion.frame(130)[channel], -20.25);
}

#[test]
fn a_renamed_joint_is_saved_under_its_new_name() {
    let (_, loaded) = demo_file();
    let joint = loaded.clip.skeleton.find("Head").expect("a head");
    let mut document = Document::new(loaded.clip.clone());
    document
        .apply(EditCommand::RenameJoint {
            joint,
            name: "Skull".to_owned(),
        })
        .expect("a valid name");
    let saved = write_bvh(
        &document.baked_clip(),
        Some(&loaded.source),
        FrameOrigin::Same,
    );
    let reread = read_bvh(saved).expect("reads");
    assert_eq!(reread.clip.skeleton.find("Skull"), Some(joint));
    assert_eq!(reread.clip.skeleton.find("Head"), None);
    assert_eq!(reread.clip.motion.values(), loaded.clip.motion.values());
}

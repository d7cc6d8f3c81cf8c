//! Fuzz target for the window's load path: arbitrary bytes go through the same function an
//! Open runs on a file's bytes, and what reads is put on stage as the window does (session,
//! document, pose, limb boxes and bounds) at the first and last frame, Y up and Z up, with
//! and without joint spheres and axes. Loading returns a character or a
//! `FILE:LINE:COL: error: ...` and never panics.
#![no_main]

use std::path::Path;

use bvh_studio::scene::UpAxis;
use bvh_studio::session::{DisplayCommand, PlaybackCommand, Session};
use bvh_studio::viewer::loading::character_from_bytes;
use libfuzzer_sys::fuzz_target;

/// Width over height of the view drawn.
const ASPECT: f32 = 16.0 / 9.0;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzzed.bvh");
    let character = match character_from_bytes(path, data.to_vec()) {
        Ok(character) => character,
        Err(error) => {
            let message = error.to_string();
            assert!(
                message.starts_with("fuzzed.bvh:") && message.contains("error: "),
                "not a FILE:LINE:COL: error: message: {message}"
            );
            return;
        }
    };
    let joint_count = character.clip.skeleton.joints().len();
    let mut session = Session::new(vec![character], ASPECT);
    assert_eq!(session.characters().len(), 1);
    // The second pass also draws joint spheres and axes.
    for (up, extras) in [(UpAxis::Y, false), (UpAxis::Z, true)] {
        session.apply(DisplayCommand::SetUpOverride(Some(up)));
        session.apply(DisplayCommand::SetShowJoints(extras));
        session.apply(DisplayCommand::SetShowAxes(extras));
        for jump in [PlaybackCommand::JumpToStart, PlaybackCommand::JumpToEnd] {
            session.apply(jump);
            session.update_poses();
            let pose = session.characters()[0].pose();
            assert_eq!(
                pose.world_from_joint.len(),
                joint_count,
                "one transform per joint"
            );
            let view = session.scene_view(ASPECT);
            // One box per bone at most, plus three axes per joint when drawn.
            assert!(
                view.limbs.len() <= 4 * joint_count,
                "{} limbs",
                view.limbs.len()
            );
            let _ = session.bounds();
        }
    }
});

//! Fuzz target for the BVH reader and writer: reading never panics, an unedited file is
//! written back byte for byte, the clean layout reads back to the same clip, and forward
//! kinematics of the first and last frame does not panic.
#![no_main]

use bvh_studio::bvh::{FrameOrigin, read_bvh, write_bvh};
use bvh_studio::motion::{ForwardKinematics, Pose, PositionChannels};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(loaded) = read_bvh(data) else {
        return;
    };
    let clip = &loaded.clip;

    // (a) The faithful writer reproduces an unedited file exactly.
    let faithful = write_bvh(clip, Some(&loaded.source), FrameOrigin::Same);
    assert!(
        faithful == data,
        "faithful write differs from the input:\n input: {:?}\noutput: {:?}",
        String::from_utf8_lossy(data),
        String::from_utf8_lossy(&faithful),
    );

    // (b) The clean layout reads back to the same clip.
    let clean = write_bvh(clip, None, FrameOrigin::New);
    let reread = match read_bvh(clean.clone()) {
        Ok(reread) => reread,
        Err(error) => panic!(
            "clean write does not read back: {error:?}\nclean text: {:?}",
            String::from_utf8_lossy(&clean),
        ),
    };
    assert_eq!(reread.clip.skeleton, clip.skeleton, "skeleton changed in clean round trip");
    assert_eq!(reread.clip.motion, clip.motion, "motion changed in clean round trip");

    // (c) Forward kinematics of the first and last frame.
    let mut kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
    let mut pose = Pose::default();
    kinematics.evaluate_frame(&clip.motion, 0, &mut pose);
    let last = clip.motion.frame_count().saturating_sub(1);
    kinematics.evaluate_frame(&clip.motion, last, &mut pose);
});

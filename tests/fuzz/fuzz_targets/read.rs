//! Fuzz target for the BVH reader and writer: reading never panics, an unedited file is
//! written back byte for byte, the clean layout reads back to the same clip, `convert`'s
//! trim, scale and resample write files that read back as made, and forward kinematics of the
//! first and last frame does not panic.
#![no_main]

use bvh_studio::bvh::{FrameOrigin, read_bvh, write_bvh};
use bvh_studio::motion::{ForwardKinematics, Pose, PositionChannels, operations};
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

    // (c) `convert`'s operations never panic, and what they write reads back as they made it.
    let frames = clip.motion.frame_count();
    let trimmed = operations::trim(clip, frames / 3..frames);
    let trimmed_text = write_bvh(&trimmed, Some(&loaded.source), FrameOrigin::From(frames / 3));
    let reread = read_bvh(trimmed_text).expect("a trimmed file reads back");
    assert_eq!(reread.clip.motion, trimmed.motion, "trimmed motion changed on the way back");
    if let Ok(scaled) = operations::scale(clip, 2.54) {
        let scaled_text = write_bvh(&scaled, Some(&loaded.source), FrameOrigin::Same);
        let reread = read_bvh(scaled_text).expect("a scaled file reads back");
        assert_eq!(reread.clip.motion, scaled.motion, "scaled motion changed on the way back");
    }
    // Bounded: resampling may multiply the frames by at most 4.
    if operations::resampled_frame_count(&clip.motion, clip.motion.frame_time_secs() / 4.0) < 20_000.0 {
        if let Ok(resampled) = operations::resample(clip, clip.motion.frame_time_secs() / 4.0) {
            let resampled_text = write_bvh(&resampled, Some(&loaded.source), FrameOrigin::New);
            let reread = read_bvh(resampled_text).expect("a resampled file reads back");
            assert_eq!(reread.clip.motion, resampled.motion, "resampled motion changed on the way back");
        }
    }

    // (d) Forward kinematics of the first and last frame.
    let mut kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
    let mut pose = Pose::default();
    kinematics.evaluate_frame(&clip.motion, 0, &mut pose);
    let last = clip.motion.frame_count().saturating_sub(1);
    kinematics.evaluate_frame(&clip.motion, last, &mut pose);
});

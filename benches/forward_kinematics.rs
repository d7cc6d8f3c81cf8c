//! Forward kinematics of every frame of a 50 MB CMU-style file (31 joints) on one core, and
//! the pose halfway between every pair of frames (as playback between frames shows it).

mod common;

use bvh_studio::motion::{ForwardKinematics, Pose, PositionChannels};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn forward_kinematics(c: &mut Criterion) {
    let loaded =
        bvh_studio::bvh::read_bvh(common::cmu_style_file(50 * 1024 * 1024)).expect("valid");
    let clip = loaded.clip;
    let frames = clip.motion.frame_count();
    let joints = clip
        .skeleton
        .joints()
        .iter()
        .filter(|joint| !joint.is_end_site)
        .count();
    let mut group = c.benchmark_group("forward kinematics");
    group.sample_size(10);
    // Throughput in joint-frames: 1 / throughput is the time per joint per frame.
    group.throughput(Throughput::Elements((frames * joints) as u64));
    group.bench_function(
        format!("every frame of 50 MB ({frames} frames x {joints} joints)"),
        |b| {
            let mut kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
            let mut pose = Pose::default();
            b.iter(|| {
                for frame in 0..frames {
                    kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
                    std::hint::black_box(&pose);
                }
            })
        },
    );
    group.bench_function(
        format!(
            "halfway between every pair of frames of 50 MB ({frames} frames x {joints} joints)"
        ),
        |b| {
            let mut kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
            let mut pose = Pose::default();
            b.iter(|| {
                for frame in 0..frames {
                    let next = (frame + 1).min(frames - 1);
                    kinematics.evaluate_blend(
                        clip.motion.frame(frame),
                        clip.motion.frame(next),
                        0.5,
                        &mut pose,
                    );
                    std::hint::black_box(&pose);
                }
            })
        },
    );
    group.finish();
}

criterion_group!(benches, forward_kinematics);
criterion_main!(benches);

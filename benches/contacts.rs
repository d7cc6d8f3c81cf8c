//! Foot contacts and clean-up of a long capture: a 50 MB CMU-style file (65 486 frames, more
//! than nine minutes at 120 fps), two feet and two toes, forward kinematics of every frame
//! included; the clean-up pins both feet on every contact, keys and all.

mod common;

use bvh_studio::motion::UpAxis;
use bvh_studio::motion::contacts::{ContactSettings, find_contacts, find_feet};
use criterion::{Criterion, criterion_group, criterion_main};

fn contacts(c: &mut Criterion) {
    let loaded =
        bvh_studio::bvh::read_bvh(common::cmu_style_file(50 * 1024 * 1024)).expect("valid");
    let clip = loaded.clip;
    let feet = find_feet(&clip.skeleton);
    let frames = clip.motion.frame_count();
    let mut group = c.benchmark_group("foot contacts");
    group.sample_size(10);
    group.bench_function(
        format!("{frames} frames, {} feet and toes", feet.len()),
        |b| {
            b.iter(|| {
                std::hint::black_box(find_contacts(
                    &clip,
                    &feet,
                    UpAxis::Y,
                    &ContactSettings::default(),
                ))
            })
        },
    );
    let locked_feet = bvh_studio::edit::cleanup::feet_to_lock(&clip.skeleton);
    group.bench_function(
        format!("lock {} feet over {frames} frames", locked_feet.len()),
        |b| {
            b.iter(|| {
                let mut document = bvh_studio::edit::Document::new(clip.clone());
                std::hint::black_box(bvh_studio::edit::cleanup::lock_feet(
                    &mut document,
                    &locked_feet,
                    UpAxis::Y,
                    &bvh_studio::edit::cleanup::CleanupSettings::default(),
                ))
            })
        },
    );
    group.finish();
}

criterion_group!(benches, contacts);
criterion_main!(benches);

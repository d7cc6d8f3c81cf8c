//! Foot contacts and clean-up of ten minutes at 120 fps (about 72 000 frames), forward
//! kinematics included: the contacts of a 55 MB CMU-style file's two feet and two toes (its
//! generated motion never rests a foot, so there is nothing to clean up), and, on a walk that
//! rests its feet (the demo's 6 s loop brought to 120 fps and repeated a hundred times), its
//! two feet's contacts alone and their whole clean-up (contacts, a leg solve on every pinned
//! frame, the keys into the document and the sliding after) as one figure.

mod common;

use bvh_studio::edit::Document;
use bvh_studio::edit::cleanup::{CleanupSettings, feet_to_lock, lock_feet};
use bvh_studio::motion::contacts::{ContactSettings, find_contacts, find_feet, find_foot_contacts};
use bvh_studio::motion::{Clip, Motion, UpAxis};
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};

/// The demo walk at 120 fps (each pair of frames with the pose halfway between them, angles
/// the short way round), repeated `loops` times: `loops` x 6 s.
fn long_walk(loops: usize) -> Clip {
    let demo = bvh_studio::demo::demo_clip();
    let channels = demo.motion.channel_count();
    let frames = demo.motion.frame_count();
    let mut walk = Vec::with_capacity(2 * frames * channels);
    for frame in 0..frames {
        let (row, next) = (
            demo.motion.frame(frame),
            demo.motion.frame((frame + 1) % frames),
        );
        walk.extend_from_slice(row);
        walk.extend(row.iter().zip(next).map(|(&a, &b)| {
            let step = b - a;
            let step = step - 360.0 * (step / 360.0).round();
            a + step / 2.0
        }));
    }
    let values = walk.repeat(loops);
    let motion =
        Motion::new(demo.motion.frame_time_secs() / 2.0, channels, values).expect("whole frames");
    Clip::new(demo.skeleton, motion).expect("the demo's layout")
}

fn contacts(c: &mut Criterion) {
    let loaded =
        bvh_studio::bvh::read_bvh(common::cmu_style_file(55 * 1024 * 1024)).expect("valid");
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
    let clip = long_walk(100);
    let frames = clip.motion.frame_count();
    let locked_feet = feet_to_lock(&clip.skeleton);
    group.bench_function(
        format!("walk of {frames} frames, {} feet", locked_feet.len()),
        |b| {
            b.iter(|| {
                std::hint::black_box(find_foot_contacts(
                    &clip,
                    &locked_feet,
                    UpAxis::Y,
                    &ContactSettings::default(),
                ))
            })
        },
    );
    group.bench_function(
        format!(
            "walk of {frames} frames, contacts and clean-up of {} feet",
            locked_feet.len()
        ),
        |b| {
            // The document is made outside the measurement: opening a file makes one anyway.
            b.iter_batched(
                || Document::new(clip.clone()),
                |mut document| {
                    let report = lock_feet(
                        &mut document,
                        &locked_feet,
                        UpAxis::Y,
                        &CleanupSettings::default(),
                    );
                    (document, std::hint::black_box(report))
                },
                BatchSize::LargeInput,
            )
        },
    );
    group.finish();
}

criterion_group!(benches, contacts);
criterion_main!(benches);

//! Filters over every channel of a 50 MB CMU-style capture (65 000 frames of 96 channels),
//! through the document as the editor and `bvh-studio filter` run them: the Euler filter
//! alone, and a zero-phase Butterworth at 8 Hz (order 2, rotations on continuous curves), each
//! with the keys going into the document in one undo step.

mod common;

use bvh_studio::edit::Document;
use bvh_studio::edit::filters::{ButterworthOrder, FilterSettings, Smoothing, filter_document};
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};

fn filters(c: &mut Criterion) {
    let loaded =
        bvh_studio::bvh::read_bvh(common::cmu_style_file(50 * 1024 * 1024)).expect("valid");
    let clip = loaded.clip;
    let (frames, channels) = (clip.motion.frame_count(), clip.motion.channel_count());
    let mut group = c.benchmark_group("filters");
    group.sample_size(10);
    for (name, settings) in [
        (
            "Euler filter",
            FilterSettings {
                euler: true,
                smoothing: None,
                ..Default::default()
            },
        ),
        (
            "Butterworth 8 Hz",
            FilterSettings {
                euler: false,
                smoothing: Some(Smoothing::Butterworth {
                    cutoff_hz: 8.0,
                    order: ButterworthOrder::Two,
                }),
                ..Default::default()
            },
        ),
    ] {
        group.bench_function(
            format!("{name}, {frames} frames x {channels} channels"),
            |b| {
                // The document is made outside the measurement: opening a file makes one.
                b.iter_batched(
                    || Document::new(clip.clone()),
                    |mut document| {
                        let report = filter_document(&mut document, &[], 0..frames, &settings);
                        (document, std::hint::black_box(report))
                    },
                    BatchSize::LargeInput,
                )
            },
        );
    }
    group.finish();
}

criterion_group!(benches, filters);
criterion_main!(benches);

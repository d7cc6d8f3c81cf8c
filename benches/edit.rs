//! The editor's costs: evaluating one frame of an edited 10 000-frame document with a
//! hundred keys (what scrubbing does each frame), saving an edited 50 MB file (baking the keys
//! into the frames and writing through the faithful writer to disk), and adding a joint to
//! that file's skeleton (its motion and keys carried over to the new layout) and undoing it.

mod common;

use bvh_studio::bvh::{FrameOrigin, read_bvh, save_atomically, write_bvh};
use bvh_studio::edit::{Document, EditCommand, Interpolation};
use bvh_studio::motion::{ChannelLayout, ForwardKinematics, Pose, PositionChannels};
use criterion::{Criterion, criterion_group, criterion_main};

/// A hundred keys: five on each of twenty channels, spread over the clip.
fn keyed(document: &mut Document) {
    let frames = document.frame_count();
    let channels = document.channel_count();
    for key in 0..100 {
        let channel = (key % 20) * channels / 20 + 3;
        let frame = (key / 20 + 1) * frames / 6 + key;
        document
            .apply(EditCommand::SetKey {
                channel: channel.min(channels - 1),
                frame: frame.min(frames - 1),
                value: 10.0 + key as f32,
                interpolation: Interpolation::Smooth,
            })
            .expect("a valid key");
    }
}

fn editing(c: &mut Criterion) {
    let mut group = c.benchmark_group("edit");

    // About 10 000 frames of 96 channels.
    let loaded = read_bvh(common::cmu_style_file(8 * 1024 * 1024)).expect("valid");
    let mut document = Document::new(loaded.clip);
    keyed(&mut document);
    let frame_count = document.frame_count();
    let mut kinematics = ForwardKinematics::new(document.skeleton(), PositionChannels::Replace);
    let mut pose = Pose::default();
    let mut frame = 0;
    group.bench_function(
        format!("evaluate one frame of {frame_count} with 100 keys (row and FK)"),
        |b| {
            b.iter(|| {
                frame = (frame + 997) % frame_count;
                document.evaluate_frame(frame, &mut kinematics, &mut pose);
            })
        },
    );

    let bytes = common::cmu_style_file(50 * 1024 * 1024);
    let loaded = read_bvh(bytes).expect("valid");
    let mut big = Document::new(loaded.clip.clone());
    keyed(&mut big);
    let folder = tempfile::tempdir().expect("a temporary folder");
    let path = folder.path().join("edited.bvh");
    group.sample_size(10);
    group.bench_function(
        "save an edited 50 MB file (bake, write, save to disk)",
        |b| {
            b.iter(|| {
                let text = write_bvh(&big.baked_clip(), Some(&loaded.source), FrameOrigin::Same);
                save_atomically(&path, &text).expect("saved");
            })
        },
    );
    let parent = big
        .skeleton()
        .ids()
        .skip(1)
        .find(|&joint| !big.skeleton().joint(joint).is_end_site)
        .expect("a joint under the root");
    let frames = big.frame_count();
    group.bench_function(
        format!("add a joint to the edited 50 MB file ({frames} frames) and undo it"),
        |b| {
            b.iter(|| {
                big.apply(EditCommand::AddJoint {
                    parent,
                    name: "Added".into(),
                    offset: glam::Vec3::new(0.0, 5.0, 0.0),
                    channels: ChannelLayout::JOINT,
                })
                .expect("a joint added");
                big.undo();
            })
        },
    );
    group.finish();
}

criterion_group!(benches, editing);
criterion_main!(benches);

//! Cleaning a folder of takes (`bvh-studio cleanup FOLDER -o OUT --lock-feet`): 100 generated
//! walks of 1 080 frames (the demo's 6 s loop three times over, about 0.6 MB each), read,
//! locked and written, on all cores and on one.

use std::path::Path;

use bvh_studio::cli::{CleanupRequest, run_cleanup};
use bvh_studio::motion::{Clip, Motion};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const FILES: usize = 100;

/// `FILES` walks in ten subfolders of `folder`.
fn write_takes(folder: &Path) {
    let demo = bvh_studio::demo::demo_clip();
    let motion = Motion::new(
        demo.motion.frame_time_secs(),
        demo.motion.channel_count(),
        demo.motion.values().repeat(3),
    )
    .expect("whole frames");
    let clip = Clip::new(demo.skeleton, motion).expect("the demo's layout");
    let bytes = bvh_studio::bvh::write_bvh(&clip, None, bvh_studio::bvh::FrameOrigin::New);
    for file in 0..FILES {
        let subfolder = folder.join(format!("session_{}", file % 10));
        std::fs::create_dir_all(&subfolder).expect("a folder");
        std::fs::write(subfolder.join(format!("take_{file:03}.bvh")), &bytes).expect("written");
    }
}

fn cleanup_folder(c: &mut Criterion) {
    let temp = tempfile::tempdir().expect("a temporary folder");
    let input = temp.path().join("takes");
    let output = temp.path().join("clean");
    write_takes(&input);
    let request = CleanupRequest {
        lock_feet: true,
        feet: Vec::new(),
        blend_frames: 5,
        fix_ground: false,
    };
    let clean = || {
        run_cleanup(&input, &output, &request, &mut std::io::sink()).expect("cleaned");
    };
    let mut group = c.benchmark_group("clean-up of a folder");
    group.sample_size(10);
    group.throughput(Throughput::Elements(FILES as u64));
    let cores = std::thread::available_parallelism().map_or(1, |cores| cores.get());
    group.bench_function(
        format!("{FILES} walks of 1080 frames, {cores} cores"),
        |b| b.iter(clean),
    );
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool of one thread");
    group.bench_function(format!("{FILES} walks of 1080 frames, one core"), |b| {
        b.iter(|| one.install(clean))
    });
    group.finish();
}

criterion_group!(benches, cleanup_folder);
criterion_main!(benches);

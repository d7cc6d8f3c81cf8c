//! Loading a 50 MB CMU-style file (31 joints, 96 channels): this reader against `bvh_anim`.

mod common;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};

fn loading(c: &mut Criterion) {
    let bytes = common::cmu_style_file(50 * 1024 * 1024);
    let mut group = c.benchmark_group("load 50 MB CMU-style file");
    group.sample_size(10);
    group.throughput(Throughput::Bytes(bytes.len() as u64));
    group.bench_function("bvh-studio (all cores)", |b| {
        b.iter_batched(
            || bytes.clone(),
            |bytes| bvh_studio::bvh::read_bvh(bytes).expect("valid"),
            BatchSize::PerIteration,
        )
    });
    group.bench_function("bvh-studio (one core)", |b| {
        let options = bvh_studio::bvh::ReadOptions { parallel: false };
        b.iter_batched(
            || bytes.clone(),
            |bytes| bvh_studio::bvh::read_bvh_with(bytes, &options).expect("valid"),
            BatchSize::PerIteration,
        )
    });
    group.bench_function("bvh_anim", |b| {
        b.iter(|| bvh_anim::from_bytes(&bytes[..]).expect("valid"))
    });
    group.finish();
}

criterion_group!(benches, loading);
criterion_main!(benches);

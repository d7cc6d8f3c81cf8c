//! Peak heap while loading a 50 MB CMU-style file from disk, against the budget of the file
//! size plus the `f32` motion array plus 10%. Exits non-zero when over budget.

mod common;

#[global_allocator]
static ALLOCATOR: dhat::Alloc = dhat::Alloc;

fn main() {
    let directory = tempfile::tempdir().expect("temporary folder");
    let path = directory.path().join("cmu-style-50MB.bvh");
    let file_bytes = {
        let bytes = common::cmu_style_file(50 * 1024 * 1024);
        std::fs::write(&path, &bytes).expect("write the file");
        bytes.len()
    };
    // Only allocations from here on count.
    let profiler = dhat::Profiler::builder().testing().build();
    let loaded = bvh_studio::bvh::read_file(&path).expect("valid file");
    let stats = dhat::HeapStats::get();
    drop(profiler);
    let motion_bytes = std::mem::size_of_val(loaded.clip.motion.values());
    let budget = ((file_bytes + motion_bytes) as f64 * 1.1) as usize;
    let mib = |bytes: usize| bytes as f64 / (1024.0 * 1024.0);
    println!(
        "load peak heap: {:.1} MiB for a {:.1} MiB file with a {:.1} MiB motion array \
         ({:.3}x file + motion; budget 1.1x = {:.1} MiB)",
        mib(stats.max_bytes),
        mib(file_bytes),
        mib(motion_bytes),
        stats.max_bytes as f64 / (file_bytes + motion_bytes) as f64,
        mib(budget),
    );
    if stats.max_bytes > budget {
        eprintln!("over budget");
        std::process::exit(1);
    }
}

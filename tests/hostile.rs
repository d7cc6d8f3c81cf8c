//! Hostile files against the reader and the command line: every one is read within a memory
//! bound set by its size (never by what it says), and `check` and `info` survive each under a
//! 2 GB address-space limit, printing an error or the file, never aborting.

mod hostile_files;

use hostile_files as hostile;

use std::alloc::{GlobalAlloc, Layout, System};
use std::process::Command;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use bvh_studio::bvh::read_bvh;

/// Counts the bytes allocated now and the most at any time, to bound what reading costs.
struct PeakCountingAllocator;

static ALLOCATED_BYTES: AtomicUsize = AtomicUsize::new(0);
static PEAK_ALLOCATED_BYTES: AtomicUsize = AtomicUsize::new(0);
/// Measurements take turns: the counters are global.
static MEASURING: Mutex<()> = Mutex::new(());

// SAFETY: every call is passed straight to the system allocator; the counters only observe.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for PeakCountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's layout is passed on unchanged.
        let pointer = unsafe { System.alloc(layout) };
        if !pointer.is_null() {
            let now = ALLOCATED_BYTES.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK_ALLOCATED_BYTES.fetch_max(now, Ordering::Relaxed);
        }
        pointer
    }

    unsafe fn dealloc(&self, pointer: *mut u8, layout: Layout) {
        // SAFETY: the pointer came from `alloc` with this layout.
        unsafe { System.dealloc(pointer, layout) };
        ALLOCATED_BYTES.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOCATOR: PeakCountingAllocator = PeakCountingAllocator;

/// The most bytes held at once while `work` runs, above what was held before it.
fn peak_heap_bytes_during(work: impl FnOnce()) -> usize {
    let _turn = MEASURING
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let before = ALLOCATED_BYTES.load(Ordering::Relaxed);
    PEAK_ALLOCATED_BYTES.store(before, Ordering::Relaxed);
    work();
    PEAK_ALLOCATED_BYTES
        .load(Ordering::Relaxed)
        .saturating_sub(before)
}

#[test]
fn reading_a_hostile_file_costs_memory_in_proportion_to_its_size() {
    for file in hostile::all() {
        let size = file.bytes.len();
        let mut outcome = String::new();
        let peak = peak_heap_bytes_during(|| {
            outcome = match read_bvh(file.bytes) {
                Ok(loaded) => format!("read, {} frames", loaded.clip.motion.frame_count()),
                Err(error) => format!("error {error}"),
            };
        });
        // The text itself, the skeleton's joints (about 100 bytes each in a file that spends
        // at least 20 bytes on each) and the motion (4 bytes per value, 2 bytes of text per
        // value at the least) stay within a few times the file's size.
        assert!(
            peak < 8 * size + (16 << 20),
            "{}: reading {size} bytes held {peak} bytes at the peak ({outcome})",
            file.name
        );
        assert!(
            outcome.len() < 2000,
            "{}: the outcome is short enough to show: {} bytes",
            file.name,
            outcome.len()
        );
    }
}

#[test]
fn check_and_info_survive_every_hostile_file_within_two_gigabytes() {
    // This test's own allocations (the files, the programs' output) would count in the other
    // test's measured peak: the two take turns.
    let _turn = MEASURING
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let folder = tempfile::tempdir().expect("a temporary folder");
    for file in hostile::all() {
        let path = file.write_into(folder.path());
        for subcommand in ["check", "info"] {
            let output = Command::new("sh")
                .arg("-c")
                .arg("ulimit -v 2000000 && exec \"$0\" \"$1\" \"$2\"")
                .arg(env!("CARGO_BIN_EXE_bvh-studio"))
                .arg(subcommand)
                .arg(&path)
                .output()
                .expect("the program runs");
            let stderr = String::from_utf8_lossy(&output.stderr);
            let code = output.status.code();
            assert!(
                code == Some(0) || code == Some(1),
                "{subcommand} {}: exit {:?} (a signal or an abort), stderr: {}",
                file.name,
                output.status,
                &stderr[..stderr.len().min(2000)]
            );
            assert!(
                stderr.len() < 20_000,
                "{subcommand} {}: {} bytes of messages",
                file.name,
                stderr.len()
            );
            if code == Some(1) {
                assert!(
                    stderr.contains(": error: "),
                    "{subcommand} {}: an error is named: {stderr}",
                    file.name
                );
            }
        }
    }
}

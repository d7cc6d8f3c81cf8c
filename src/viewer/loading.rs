//! Opening files off the interface thread: a job reads each file in chunks (reporting the
//! bytes read so far) and parses it, each file on its own: it hands back every character
//! that loaded and the error of each file that did not. The window keeps drawing meanwhile,
//! shows a progress bar, and can cancel the job. A file whose loading panics gives an error
//! instead ([`run_guarded`]), so the window, its scene and the other files stay.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;

use crate::bvh::{ReadFileError, read_bvh};
use crate::session::NewCharacter;

/// Bytes read between progress updates and cancellation checks.
const CHUNK_BYTES: usize = 4 << 20;

/// Environment variable naming a file whose loading panics, to test that a panicking job
/// becomes an error in the window.
pub const PANIC_ON_LOAD_VARIABLE: &str = "BVH_STUDIO_PANIC_ON_LOAD";

/// Runs `job`, catching a panic in it: `Err` then says `what` stopped and why (the panic's
/// message), so that the caller can show it and carry on.
pub fn run_guarded<T>(what: &str, job: impl FnOnce() -> T) -> Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(job)).map_err(|payload| {
        format!(
            "error: {what} stopped on an internal error: {}",
            panic_message(payload.as_ref())
        )
    })
}

/// The text a panic was raised with, when it has one.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(text) = payload.downcast_ref::<&str>() {
        (*text).to_owned()
    } else if let Some(text) = payload.downcast_ref::<String>() {
        text.clone()
    } else {
        "no message".to_owned()
    }
}

/// What a finished job produced.
#[derive(Debug)]
pub enum LoadOutcome {
    /// Every file was read, well or not: the characters of those that loaded, in order, and
    /// the error of each that did not (`FILE:LINE:COL: error: ...`), in order.
    Loaded {
        /// The files that loaded.
        characters: Vec<NewCharacter>,
        /// One message per file that did not.
        errors: Vec<String>,
    },
    /// The job was cancelled.
    Cancelled,
}

impl LoadOutcome {
    /// A job that could not report: the one error `message`, no character.
    fn failed(message: String) -> LoadOutcome {
        LoadOutcome::Loaded {
            characters: Vec::new(),
            errors: vec![message],
        }
    }
}

/// A job loading files in the background.
pub struct LoadJob {
    /// Replace the characters on stage (Open) rather than adding to them (Add).
    pub replace: bool,
    /// The files, in order.
    pub paths: Vec<PathBuf>,
    bytes_read: Arc<AtomicU64>,
    total_bytes: u64,
    cancel: Arc<AtomicBool>,
    outcome: mpsc::Receiver<LoadOutcome>,
}

impl LoadJob {
    /// Starts loading `paths`.
    pub fn start(paths: Vec<PathBuf>, replace: bool) -> LoadJob {
        let total_bytes = paths
            .iter()
            .filter_map(|path| std::fs::metadata(path).ok())
            .map(|metadata| metadata.len())
            .sum();
        let bytes_read = Arc::new(AtomicU64::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let (sender, outcome) = mpsc::channel();
        let job_paths = paths.clone();
        let job_bytes = Arc::clone(&bytes_read);
        let job_cancel = Arc::clone(&cancel);
        std::thread::spawn(move || {
            let result = load_all(&job_paths, &job_bytes, &job_cancel);
            // The window may have gone; nobody is waiting then.
            let _ = sender.send(result);
        });
        LoadJob {
            replace,
            paths,
            bytes_read,
            total_bytes,
            cancel,
            outcome,
        }
    }

    /// Fraction of the bytes read so far (parsing follows reading).
    pub fn fraction(&self) -> f32 {
        if self.total_bytes == 0 {
            return 0.0;
        }
        (self.bytes_read.load(Ordering::Relaxed) as f64 / self.total_bytes as f64).min(1.0) as f32
    }

    /// Asks the job to stop; [`LoadJob::poll`] then reports [`LoadOutcome::Cancelled`].
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// The outcome once the job has finished.
    pub fn poll(&self) -> Option<LoadOutcome> {
        match self.outcome.try_recv() {
            Ok(_) if self.cancel.load(Ordering::Relaxed) => Some(LoadOutcome::Cancelled),
            Ok(outcome) => Some(outcome),
            Err(mpsc::TryRecvError::Empty) => None,
            Err(mpsc::TryRecvError::Disconnected) => Some(LoadOutcome::failed(
                "error: the loading thread stopped unexpectedly".to_owned(),
            )),
        }
    }

    /// Waits for the outcome (for tests and the command line).
    pub fn wait(self) -> LoadOutcome {
        let cancelled = Arc::clone(&self.cancel);
        match self.outcome.recv() {
            Ok(_) if cancelled.load(Ordering::Relaxed) => LoadOutcome::Cancelled,
            Ok(outcome) => outcome,
            Err(_) => LoadOutcome::failed("error: the loading thread stopped".to_owned()),
        }
    }
}

/// Loads each of `paths` on its own: a file that fails (or panics) is an error in the list and
/// the next one is read all the same.
fn load_all(paths: &[PathBuf], bytes_read: &AtomicU64, cancel: &AtomicBool) -> LoadOutcome {
    let mut characters = Vec::new();
    let mut errors = Vec::new();
    for path in paths {
        let loaded = run_guarded("loading", || load_one(path, bytes_read, cancel));
        match loaded {
            Ok(Ok(Some(character))) => characters.push(character),
            Ok(Ok(None)) => return LoadOutcome::Cancelled,
            Ok(Err(error)) => errors.push(error.to_string()),
            Err(message) => errors.push(format!("{}: {message}", path.display())),
        }
    }
    LoadOutcome::Loaded { characters, errors }
}

fn load_one(
    path: &Path,
    bytes_read: &AtomicU64,
    cancel: &AtomicBool,
) -> Result<Option<NewCharacter>, ReadFileError> {
    let io_error = |source| ReadFileError::Io {
        path: path.to_owned(),
        source,
    };
    if let Some(name) = std::env::var_os(PANIC_ON_LOAD_VARIABLE)
        && path.file_name() == Some(name.as_os_str())
    {
        panic!("{PANIC_ON_LOAD_VARIABLE} names {}", path.display());
    }
    let mut file = std::fs::File::open(path).map_err(io_error)?;
    let mut bytes = Vec::new();
    if let Ok(metadata) = file.metadata() {
        bytes.reserve_exact(metadata.len() as usize);
    }
    let mut chunk = vec![0u8; CHUNK_BYTES];
    loop {
        if cancel.load(Ordering::Relaxed) {
            return Ok(None);
        }
        let count = file.read(&mut chunk).map_err(io_error)?;
        if count == 0 {
            break;
        }
        bytes.extend_from_slice(&chunk[..count]);
        bytes_read.fetch_add(count as u64, Ordering::Relaxed);
    }
    character_from_bytes(path, bytes).map(Some)
}

/// The character an Open or Add puts on stage for `bytes` read from `path`: the clip, the
/// text kept for faithful saving, and the reader's warnings as `PATH:LINE:COL: warning: ...`.
/// A file that does not read gives its `PATH:LINE:COL: error: ...`.
pub fn character_from_bytes(path: &Path, bytes: Vec<u8>) -> Result<NewCharacter, ReadFileError> {
    let loaded = read_bvh(bytes).map_err(|error| ReadFileError::Bvh {
        path: path.to_owned(),
        error,
    })?;
    let name = path
        .file_name()
        .map(|name| name.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string());
    Ok(NewCharacter {
        name,
        path: Some(path.to_owned()),
        warnings: loaded
            .warnings
            .iter()
            .map(|warning| format!("{}:{warning}", path.display()))
            .collect(),
        clip: loaded.clip,
        source: Some(std::sync::Arc::new(loaded.source)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture(name: &str) -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data")
            .join(name)
    }

    #[test]
    fn a_job_loads_files_in_order() {
        let paths = vec![fixture("channel_orders.bvh"), fixture("z_up_figure.bvh")];
        let job = LoadJob::start(paths, false);
        match job.wait() {
            LoadOutcome::Loaded { characters, errors } => {
                assert_eq!(characters.len(), 2);
                assert_eq!(characters[0].name, "channel_orders.bvh");
                assert!(errors.is_empty(), "{errors:?}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn every_good_file_loads_and_each_bad_or_missing_one_has_its_error() {
        let folder = tempfile::tempdir().expect("temp");
        let bad = folder.path().join("bad.bvh");
        std::fs::write(&bad, "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 zero 0\n").expect("written");
        let missing = folder.path().join("missing.bvh");
        let paths = vec![
            missing.clone(),
            fixture("channel_orders.bvh"),
            bad.clone(),
            fixture("z_up_figure.bvh"),
        ];
        match LoadJob::start(paths, true).wait() {
            LoadOutcome::Loaded { characters, errors } => {
                let names: Vec<&str> = characters.iter().map(|c| c.name.as_str()).collect();
                assert_eq!(names, ["channel_orders.bvh", "z_up_figure.bvh"]);
                assert_eq!(errors.len(), 2, "{errors:?}");
                assert!(
                    errors[0].starts_with(&missing.display().to_string())
                        && errors[0].contains("cannot read"),
                    "{}",
                    errors[0]
                );
                assert!(
                    errors[1].starts_with(&format!("{}:4:", bad.display()))
                        && errors[1].contains("error"),
                    "{}",
                    errors[1]
                );
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_panicking_job_becomes_an_error_with_its_message() {
        assert_eq!(run_guarded("adding", || 2 + 2), Ok(4));
        let message = run_guarded("saving walk.bvh", || -> u32 {
            panic!("index out of range")
        })
        .expect_err("a panic is an error");
        assert_eq!(
            message,
            "error: saving walk.bvh stopped on an internal error: index out of range"
        );
        let number = 7;
        let formatted =
            run_guarded("loading", || -> u32 { panic!("bad joint {number}") }).expect_err("");
        assert!(formatted.ends_with("bad joint 7"), "{formatted}");
        let odd = run_guarded("loading", || std::panic::panic_any(5u8)).expect_err("");
        assert!(odd.ends_with("no message"), "{odd}");
    }

    #[test]
    fn bytes_become_the_character_a_job_loads() {
        let path = fixture("channel_orders.bvh");
        let bytes = std::fs::read(&path).expect("fixture");
        let character = character_from_bytes(&path, bytes).expect("reads");
        match LoadJob::start(vec![path.clone()], true).wait() {
            LoadOutcome::Loaded { characters, .. } => {
                let job = &characters[0];
                assert_eq!(
                    (&character.name, &character.path, &character.clip),
                    (&job.name, &job.path, &job.clip)
                );
                assert_eq!(character.warnings, job.warnings);
            }
            other => panic!("{other:?}"),
        }
        let bad = Path::new("bad.bvh");
        let error = character_from_bytes(
            bad,
            b"HIERARCHY\nROOT Hips\n{\n  OFFSET 0 zero 0\n".to_vec(),
        )
        .expect_err("not a number");
        assert!(error.to_string().starts_with("bad.bvh:4:"), "{error}");
    }

    #[test]
    fn a_cancelled_job_reports_cancelled() {
        let job = LoadJob::start(vec![fixture("channel_orders.bvh")], true);
        job.cancel();
        assert!(matches!(job.wait(), LoadOutcome::Cancelled));
    }
}

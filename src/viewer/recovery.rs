//! Keeping recovery copies while the window runs, and offering them after a crash. A worker
//! thread writes a document's copy (see [`crate::session::recovery`]) a moment after its
//! history stops changing ([`QUIET_BEFORE_WRITE`], and at most [`LONGEST_WAIT`] after a
//! change during continuous editing), removes it when the document is saved, discarded or
//! closed, and touches this process's `.alive` file. Copies are named after the process that
//! wrote them (`PID-STARTMILLIS-...`), so two instances never write each other's; at start a
//! job claims the copies of processes that are gone (renaming them, so that only one instance
//! offers each), checks and replays them, and the window offers them. Every job runs under
//! [`run_guarded`]: a panic in one is an error shown in the window.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc;
use std::time::{Duration, Instant, SystemTime};

use crate::bvh::SourceText;
use crate::edit::{DocumentOrigin, Falloff, Journal, JournalEntry};
use crate::session::recovery::{
    COPY_SUFFIX, RecoveryBase, RecoveryCopy, RestoredDocument, SourceFingerprint, base_path_of,
    remove_copy, set_aside,
};
use crate::session::{CharacterState, Session};
use crate::viewer::loading::run_guarded;

/// How long a document's history must stay unchanged before its copy is written.
pub const QUIET_BEFORE_WRITE: Duration = Duration::from_millis(800);
/// The longest a change waits for its copy while the history keeps changing.
pub const LONGEST_WAIT: Duration = Duration::from_secs(3);
/// How often the worker touches this process's `.alive` file.
const HEARTBEAT: Duration = Duration::from_secs(10);
/// An `.alive` file untouched for this long belongs to a process that is gone (or, on Linux,
/// to one whose number was taken by another).
const ALIVE_STALE: Duration = Duration::from_secs(if cfg!(target_os = "linux") { 600 } else { 60 });
/// How an instance's liveness file ends.
const ALIVE_SUFFIX: &str = ".alive";

/// This process's name in the recovery folder: its id and when it started, in milliseconds
/// since 1970.
fn instance_name() -> String {
    let millis = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |since| since.as_millis());
    format!("{}-{millis}", std::process::id())
}

/// The instance that wrote a copy or `.alive` file, from its name (`PID-STARTMILLIS-...`).
fn instance_of(file_name: &str) -> Option<&str> {
    let mut dashes = file_name.match_indices('-').map(|(index, _)| index);
    let _after_pid = dashes.next()?;
    let end = dashes
        .next()
        .or_else(|| file_name.find('.'))
        .unwrap_or(file_name.len());
    let instance = &file_name[..end];
    let (pid, millis) = instance.split_once('-')?;
    let digits = |text: &str| !text.is_empty() && text.bytes().all(|byte| byte.is_ascii_digit());
    (digits(pid) && digits(millis)).then_some(instance)
}

/// Whether the instance that wrote files named `instance-...` in `folder` is still running:
/// its `.alive` file is there and fresh, and (on Linux) its process exists.
fn instance_is_running(folder: &Path, instance: &str) -> bool {
    let alive = folder.join(format!("{instance}{ALIVE_SUFFIX}"));
    let fresh = std::fs::metadata(&alive)
        .and_then(|metadata| metadata.modified())
        .is_ok_and(|modified| modified.elapsed().unwrap_or(Duration::ZERO) < ALIVE_STALE);
    if !fresh {
        return false;
    }
    if cfg!(target_os = "linux") {
        let pid = instance.split('-').next().unwrap_or_default();
        Path::new("/proc").join(pid).exists()
    } else {
        true
    }
}

/// Seconds since 1970 now.
fn unix_secs_now() -> u64 {
    SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |since| since.as_secs())
}

/// `YYYY-MM-DD HH:MM UTC` for seconds since 1970.
pub fn utc_time_text(unix_secs: u64) -> String {
    let days = (unix_secs / 86_400) as i64;
    let secs_of_day = unix_secs % 86_400;
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let day_of_era = z.rem_euclid(146_097);
    let year_of_era =
        (day_of_era - day_of_era / 1460 + day_of_era / 36_524 - day_of_era / 146_096) / 365;
    let day_of_year = day_of_era - (365 * year_of_era + year_of_era / 4 - year_of_era / 100);
    let month_index = (5 * day_of_year + 2) / 153;
    let day = day_of_year - (153 * month_index + 2) / 5 + 1;
    let month = if month_index < 10 {
        month_index + 3
    } else {
        month_index - 9
    };
    let year = year_of_era + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02} UTC",
        secs_of_day / 3600,
        secs_of_day % 3600 / 60
    )
}

/// What a document's copy is built on, as the worker needs it.
enum PendingBase {
    /// A file: where it was read from and its text.
    File {
        path: PathBuf,
        source: Arc<SourceText>,
    },
    Template,
    Demo,
}

/// One copy to write.
struct WriteJob {
    document_id: u64,
    file: PathBuf,
    name: String,
    path: Option<PathBuf>,
    base: PendingBase,
    last_change_unix_secs: u64,
    undo_steps: usize,
    redo_steps: usize,
    origin: DocumentOrigin,
    initial_falloff: Falloff,
    /// The journal entries made since the last job for this document (the worker keeps the
    /// ones before), so that the window copies only what is new.
    new_entries: Vec<JournalEntry>,
    /// A claimed copy this one takes over from, removed once this one is written.
    replaces: Option<PathBuf>,
}

enum Job {
    Write(Box<WriteJob>),
    /// Removes a copy; `forget` when the document is gone (not only clean).
    Remove {
        document_id: u64,
        file: PathBuf,
        forget: bool,
    },
    Stop,
}

/// What the worker knows of a document's source file.
#[derive(Default)]
struct SourceCheck {
    fingerprint: Option<SourceFingerprint>,
    /// The file's length and time when it last held the source bytes.
    verified: Option<(u64, Option<SystemTime>)>,
    /// Whether the source bytes are stored beside the copy.
    stored: bool,
}

/// The worker thread's state.
struct Worker {
    folder: PathBuf,
    alive: PathBuf,
    checks: BTreeMap<u64, SourceCheck>,
    /// Each document's journal as sent so far.
    journals: BTreeMap<u64, Journal>,
    reports: mpsc::Sender<String>,
}

impl Worker {
    fn run(mut self, jobs: mpsc::Receiver<Job>) {
        self.touch_alive();
        loop {
            match jobs.recv_timeout(HEARTBEAT) {
                Ok(Job::Stop) | Err(mpsc::RecvTimeoutError::Disconnected) => break,
                Ok(job) => {
                    let outcome = run_guarded("keeping a recovery copy", || self.carry_out(job));
                    let failure = match outcome {
                        Ok(Ok(())) => None,
                        Ok(Err(message)) => Some(message),
                        Err(message) => Some(message),
                    };
                    if let Some(message) = failure {
                        // The window may be gone; nobody is listening then.
                        let _ = self.reports.send(message);
                    }
                }
                Err(mpsc::RecvTimeoutError::Timeout) => self.touch_alive(),
            }
        }
        let _ = std::fs::remove_file(&self.alive);
    }

    fn touch_alive(&self) {
        let _ = std::fs::create_dir_all(&self.folder);
        // A fresh file each time: its time is what other instances read.
        if let Err(error) = std::fs::write(&self.alive, b"") {
            let _ = self.reports.send(format!(
                "{}: error: cannot mark this window as running: {error}",
                self.alive.display()
            ));
        }
    }

    fn carry_out(&mut self, job: Job) -> Result<(), String> {
        match job {
            Job::Write(job) => self.write(*job),
            Job::Remove {
                document_id,
                file,
                forget,
            } => {
                if forget {
                    self.checks.remove(&document_id);
                    self.journals.remove(&document_id);
                }
                remove_copy(&file).map_err(|error| {
                    format!(
                        "{}: error: cannot remove the recovery copy: {error}",
                        file.display()
                    )
                })
            }
            Job::Stop => Ok(()),
        }
    }

    fn write(&mut self, job: WriteJob) -> Result<(), String> {
        let failed = |error: std::io::Error| {
            format!(
                "{}: error: cannot write the recovery copy: {error}",
                job.file.display()
            )
        };
        let journal = self
            .journals
            .entry(job.document_id)
            .or_insert_with(|| Journal {
                origin: job.origin,
                initial_falloff: job.initial_falloff,
                entries: Vec::new(),
            });
        journal.entries.extend(job.new_entries);
        let journal = journal.clone();
        std::fs::create_dir_all(&self.folder).map_err(failed)?;
        let base = match &job.base {
            PendingBase::File { path, source } => {
                let check = self.checks.entry(job.document_id).or_default();
                let bytes = source.bytes();
                let fingerprint = *check
                    .fingerprint
                    .get_or_insert_with(|| SourceFingerprint::of(bytes));
                if !check.stored && !file_holds(path, bytes, &mut check.verified) {
                    // The file no longer holds what the edits were made on (saved over, or
                    // changed by another program): keep those bytes beside the copy.
                    if let Some(base_file) = base_path_of(&job.file) {
                        crate::bvh::save_atomically(&base_file, bytes).map_err(failed)?;
                        check.stored = true;
                    }
                }
                RecoveryBase::File {
                    path: path.clone(),
                    fingerprint,
                }
            }
            PendingBase::Template => RecoveryBase::Template,
            PendingBase::Demo => RecoveryBase::Demo,
        };
        let copy = RecoveryCopy {
            name: job.name,
            path: job.path,
            base,
            last_change_unix_secs: job.last_change_unix_secs,
            undo_steps: job.undo_steps,
            redo_steps: job.redo_steps,
            journal,
        };
        copy.write(&job.file).map_err(failed)?;
        if let Some(old) = job.replaces {
            remove_copy(&old).map_err(|error| {
                format!(
                    "{}: error: cannot remove the recovered copy: {error}",
                    old.display()
                )
            })?;
        }
        Ok(())
    }
}

/// Whether the file at `path` holds `bytes`, reading it only when its length or time changed
/// since it last did (`verified`).
fn file_holds(path: &Path, bytes: &[u8], verified: &mut Option<(u64, Option<SystemTime>)>) -> bool {
    let Ok(metadata) = std::fs::metadata(path) else {
        return false;
    };
    let seen = (metadata.len(), metadata.modified().ok());
    if *verified == Some(seen) {
        return true;
    }
    let holds = metadata.len() == bytes.len() as u64
        && std::fs::read(path).is_ok_and(|on_disk| on_disk == bytes);
    *verified = holds.then_some(seen);
    holds
}

/// What the start found in the recovery folder.
pub enum Found {
    /// A copy that replays: offered until the user recovers or discards it.
    Offer(Box<Offer>),
    /// A copy that cannot be used, set aside.
    Unreadable {
        /// The copy's file name.
        file: String,
        /// Why it cannot be used, and where it went.
        message: String,
    },
}

/// A recoverable document.
pub struct Offer {
    /// The claimed copy.
    pub file: PathBuf,
    /// What the copy said.
    pub name: String,
    /// When its last change was made.
    pub last_change_unix_secs: u64,
    /// Undo and redo steps.
    pub edit_count: usize,
    /// Where its source was read from (for the copies that follow).
    pub base_path: Option<PathBuf>,
    /// The document, replayed.
    pub restored: RestoredDocument,
}

/// Claims, reads and replays the copies in `folder` left by processes that are gone, naming
/// the claimed ones after `own_instance`. Copies that cannot be used are set aside.
pub fn scan(folder: &Path, own_instance: &str) -> Vec<Found> {
    let Ok(entries) = std::fs::read_dir(folder) else {
        return Vec::new();
    };
    let mut names: Vec<String> = entries
        .filter_map(Result::ok)
        .filter_map(|entry| entry.file_name().into_string().ok())
        .collect();
    names.sort();
    let mut found = Vec::new();
    let mut claimed_count = 0usize;
    let mut dead_instances = Vec::new();
    for name in &names {
        let Some(instance) = instance_of(name) else {
            continue;
        };
        if instance == own_instance {
            continue;
        }
        if name.ends_with(ALIVE_SUFFIX) {
            if !instance_is_running(folder, instance) {
                dead_instances.push(name.clone());
            }
            continue;
        }
        if !name.ends_with(COPY_SUFFIX) || instance_is_running(folder, instance) {
            continue;
        }
        let original = folder.join(name);
        let claimed = loop {
            let candidate = folder.join(format!("{own_instance}-r{claimed_count}{COPY_SUFFIX}"));
            claimed_count += 1;
            if !candidate.exists() {
                break candidate;
            }
        };
        // Another instance starting now may take it first; then it is theirs to offer.
        if std::fs::rename(&original, &claimed).is_err() {
            continue;
        }
        if let (Some(old_base), Some(new_base)) = (base_path_of(&original), base_path_of(&claimed))
            && old_base.exists()
        {
            let _ = std::fs::rename(old_base, new_base);
        }
        let outcome = run_guarded("reading a recovery copy", || {
            let copy = RecoveryCopy::read(&claimed)?;
            let stored_base = base_path_of(&claimed).filter(|base| base.exists());
            let restored = copy.restore(stored_base.as_deref())?;
            Ok::<_, crate::session::recovery::RecoveryError>((copy, restored))
        });
        match outcome {
            Ok(Ok((copy, restored))) => found.push(Found::Offer(Box::new(Offer {
                file: claimed,
                name: copy.name.clone(),
                last_change_unix_secs: copy.last_change_unix_secs,
                edit_count: copy.edit_count(),
                base_path: match &copy.base {
                    RecoveryBase::File { path, .. } => Some(path.clone()),
                    _ => None,
                },
                restored,
            }))),
            Ok(Err(error)) => found.push(unreadable(name, &original, &claimed, error.to_string())),
            Err(message) => found.push(unreadable(name, &original, &claimed, message)),
        }
    }
    for alive in dead_instances {
        let _ = std::fs::remove_file(folder.join(alive));
    }
    found
}

/// Sets a claimed copy aside under its first name and says why.
fn unreadable(name: &str, original: &Path, claimed: &Path, why: String) -> Found {
    let named_back = std::fs::rename(claimed, original).is_ok();
    if named_back
        && let (Some(claimed_base), Some(base)) = (base_path_of(claimed), base_path_of(original))
        && claimed_base.exists()
    {
        let _ = std::fs::rename(claimed_base, base);
    }
    let copy = if named_back { original } else { claimed };
    let message = match set_aside(copy) {
        Ok(aside) => format!("{why}\nIt was set aside as {}.", aside.display()),
        Err(error) => format!(
            "{why}\nIt could not be set aside ({error}); it stays as {}.",
            claimed.display()
        ),
    };
    Found::Unreadable {
        file: name.to_owned(),
        message,
    }
}

/// What the keeper knows of one document on stage.
struct Tracked {
    file: PathBuf,
    /// Where the document's source was read from.
    base_path: Option<PathBuf>,
    journal_len: usize,
    /// Journal entries sent to the worker so far.
    sent_len: usize,
    last_change_at: Instant,
    last_change_unix_secs: u64,
    /// The first change not yet written, if any.
    pending_since: Option<Instant>,
    has_copy: bool,
    replaces: Option<PathBuf>,
}

/// The user's answer in the recovery window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Choice {
    /// Put the offered document on stage.
    Recover(usize),
    /// Remove its copy.
    Discard(usize),
    /// Close the list of copies that could not be used.
    Dismiss,
}

/// Keeps the recovery copies of this window's documents.
pub struct RecoveryKeeper {
    folder: PathBuf,
    instance: String,
    jobs: mpsc::Sender<Job>,
    reports: mpsc::Receiver<String>,
    worker: Option<std::thread::JoinHandle<()>>,
    tracked: BTreeMap<u64, Tracked>,
    scan: Option<mpsc::Receiver<Result<Vec<Found>, String>>>,
    /// Documents offered for recovery, until answered.
    pub offers: Vec<Offer>,
    /// Copies that could not be used: file name and why.
    pub problems: Vec<(String, String)>,
    next_file: usize,
}

impl RecoveryKeeper {
    /// Starts keeping copies in `folder` and looks there for copies of processes that are
    /// gone.
    pub fn start(folder: PathBuf) -> RecoveryKeeper {
        let instance = instance_name();
        let (jobs, job_receiver) = mpsc::channel();
        let (report_sender, reports) = mpsc::channel();
        let worker = Worker {
            alive: folder.join(format!("{instance}{ALIVE_SUFFIX}")),
            folder: folder.clone(),
            checks: BTreeMap::new(),
            journals: BTreeMap::new(),
            reports: report_sender,
        };
        let worker = std::thread::Builder::new()
            .name("recovery copies".to_owned())
            .spawn(move || worker.run(job_receiver))
            .ok();
        let (scan_sender, scan_receiver) = mpsc::channel();
        let scan_folder = folder.clone();
        let scan_instance = instance.clone();
        std::thread::spawn(move || {
            let found = run_guarded("looking for recovery copies", || {
                scan(&scan_folder, &scan_instance)
            });
            let _ = scan_sender.send(found);
        });
        RecoveryKeeper {
            folder,
            instance,
            jobs,
            reports,
            worker,
            tracked: BTreeMap::new(),
            scan: Some(scan_receiver),
            offers: Vec::new(),
            problems: Vec::new(),
            next_file: 0,
        }
    }

    /// Whether the start's look for copies is still going on.
    pub fn is_scanning(&self) -> bool {
        self.scan.is_some()
    }

    /// When the next frame should come so that a pending copy is written on time (or the
    /// start's look for copies is taken in).
    pub fn next_due(&self, now: Instant) -> Option<Instant> {
        let scanning = self
            .scan
            .is_some()
            .then(|| now + Duration::from_millis(100));
        self.tracked
            .values()
            .filter_map(|tracked| {
                let since = tracked.pending_since?;
                Some((tracked.last_change_at + QUIET_BEFORE_WRITE).min(since + LONGEST_WAIT))
            })
            .chain(scanning)
            .min()
    }

    /// Whether the recovery window has something to show.
    pub fn has_dialog(&self) -> bool {
        !self.offers.is_empty() || !self.problems.is_empty()
    }

    /// Once per frame: takes in what the start found, and writes or removes copies for the
    /// documents whose history changed. Returns errors to show.
    pub fn tick(&mut self, session: &Session, now: Instant) -> Vec<String> {
        let mut errors: Vec<String> = self.reports.try_iter().collect();
        if let Some(scan) = &self.scan {
            match scan.try_recv() {
                Ok(Ok(found)) => {
                    self.scan = None;
                    for item in found {
                        match item {
                            Found::Offer(offer) => self.offers.push(*offer),
                            Found::Unreadable { file, message } => {
                                self.problems.push((file, message))
                            }
                        }
                    }
                }
                Ok(Err(message)) => {
                    self.scan = None;
                    errors.push(message);
                }
                Err(mpsc::TryRecvError::Empty) => {}
                Err(mpsc::TryRecvError::Disconnected) => self.scan = None,
            }
        }
        let mut on_stage = std::collections::HashSet::with_capacity(session.characters().len());
        for character in session.characters() {
            let id = character.document.id();
            on_stage.insert(id);
            if !self.tracked.contains_key(&id) {
                let tracked = self.new_tracked(character, None, None, now);
                self.tracked.insert(id, tracked);
            }
            let Some(tracked) = self.tracked.get_mut(&id) else {
                continue;
            };
            let journal_len = character.document.journal().entries.len();
            if journal_len != tracked.journal_len {
                tracked.journal_len = journal_len;
                tracked.last_change_at = now;
                tracked.last_change_unix_secs = unix_secs_now();
                tracked.pending_since.get_or_insert(now);
            }
            if character.document.is_dirty() {
                let due = tracked.pending_since.is_some_and(|since| {
                    now.duration_since(tracked.last_change_at) >= QUIET_BEFORE_WRITE
                        || now.duration_since(since) >= LONGEST_WAIT
                });
                if due {
                    tracked.pending_since = None;
                    tracked.has_copy = true;
                    let job = write_job(character, tracked);
                    tracked.sent_len = journal_len;
                    // The worker removes the copy this one takes over from once it is written.
                    tracked.replaces = None;
                    if self.jobs.send(Job::Write(Box::new(job))).is_err() {
                        errors.push("error: the recovery copies' thread stopped".to_owned());
                    }
                }
            } else if tracked.has_copy || tracked.replaces.is_some() {
                tracked.pending_since = None;
                tracked.has_copy = false;
                let _ = self.jobs.send(Job::Remove {
                    document_id: id,
                    file: tracked.file.clone(),
                    forget: false,
                });
                if let Some(old) = tracked.replaces.take() {
                    let _ = self.jobs.send(Job::Remove {
                        document_id: id,
                        file: old,
                        forget: false,
                    });
                }
            }
        }
        let gone: Vec<u64> = self
            .tracked
            .keys()
            .copied()
            .filter(|id| !on_stage.contains(id))
            .collect();
        for id in gone {
            if let Some(tracked) = self.tracked.remove(&id) {
                self.remove_copies(id, tracked);
            }
        }
        errors
    }

    fn remove_copies(&self, id: u64, tracked: Tracked) {
        if let Some(old) = tracked.replaces {
            let _ = self.jobs.send(Job::Remove {
                document_id: id,
                file: old,
                forget: false,
            });
        }
        // The worker forgets the document even when it had no copy.
        let _ = self.jobs.send(Job::Remove {
            document_id: id,
            file: tracked.file,
            forget: true,
        });
    }

    fn new_tracked(
        &mut self,
        character: &CharacterState,
        base_path: Option<PathBuf>,
        replaces: Option<PathBuf>,
        now: Instant,
    ) -> Tracked {
        let file = self.folder.join(format!(
            "{}-d{}{COPY_SUFFIX}",
            self.instance, self.next_file
        ));
        self.next_file += 1;
        let dirty = character.document.is_dirty();
        Tracked {
            file,
            base_path: base_path.or_else(|| character.path.clone()),
            journal_len: character.document.journal().entries.len(),
            sent_len: 0,
            last_change_at: now,
            last_change_unix_secs: unix_secs_now(),
            pending_since: dirty.then_some(now),
            has_copy: false,
            replaces,
        }
    }

    /// Takes offer `index` for the caller to put on stage; its copy is replaced by the new
    /// document's own once that is written.
    pub fn take_offer(&mut self, index: usize) -> Option<RestoredDocument> {
        if index >= self.offers.len() {
            return None;
        }
        let offer = self.offers.remove(index);
        let restored = offer.restored;
        let now = Instant::now();
        let file = self.folder.join(format!(
            "{}-d{}{COPY_SUFFIX}",
            self.instance, self.next_file
        ));
        self.next_file += 1;
        self.tracked.insert(
            restored.document.id(),
            Tracked {
                file,
                base_path: offer.base_path,
                journal_len: restored.document.journal().entries.len(),
                sent_len: 0,
                last_change_at: now,
                last_change_unix_secs: offer.last_change_unix_secs,
                // Written at once, under this process's name.
                pending_since: Some(now - LONGEST_WAIT),
                has_copy: false,
                replaces: Some(offer.file),
            },
        );
        Some(restored)
    }

    /// Removes offer `index` and its copy.
    pub fn discard_offer(&mut self, index: usize) {
        if index < self.offers.len() {
            let offer = self.offers.remove(index);
            let _ = self.jobs.send(Job::Remove {
                document_id: 0,
                file: offer.file,
                forget: false,
            });
        }
    }

    /// Carries out a choice made in the recovery window; a recovered document is returned for
    /// the session.
    pub fn choose(&mut self, choice: Choice) -> Option<RestoredDocument> {
        match choice {
            Choice::Recover(index) => self.take_offer(index),
            Choice::Discard(index) => {
                self.discard_offer(index);
                None
            }
            Choice::Dismiss => {
                self.problems.clear();
                None
            }
        }
    }

    /// Stops the worker after the jobs sent so far. On a clean stop (`clean`: every document
    /// saved or its edits given up) this window's copies are removed first; otherwise they
    /// stay for the next start. Offers not answered stay either way.
    pub fn finish(&mut self, clean: bool) {
        if clean {
            let tracked = std::mem::take(&mut self.tracked);
            for (id, tracked) in tracked {
                self.remove_copies(id, tracked);
            }
        }
        let _ = self.jobs.send(Job::Stop);
        if let Some(worker) = self.worker.take()
            && worker.join().is_err()
        {
            eprintln!("error: the recovery copies' thread stopped on an internal error");
        }
        for message in self.reports.try_iter() {
            eprintln!("{message}");
        }
    }

    /// The recovery window: each document that can be recovered, with Recover and Discard,
    /// and the copies that could not be used.
    pub fn show(&self, ctx: &egui::Context, choices: &mut Vec<Choice>) {
        if !self.has_dialog() {
            return;
        }
        egui::Window::new("Recover unsaved work")
            .collapsible(false)
            .resizable(false)
            .anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0])
            .show(ctx, |ui| {
                if !self.offers.is_empty() {
                    ui.label("The program stopped with unsaved edits in:");
                    egui::Grid::new("recovery offers")
                        .num_columns(3)
                        .show(ui, |ui| {
                            for (index, offer) in self.offers.iter().enumerate() {
                                let edits = match offer.edit_count {
                                    1 => "1 edit".to_owned(),
                                    count => format!("{count} edits"),
                                };
                                ui.label(format!(
                                    "{}\nlast changed {}, {edits}",
                                    offer.name,
                                    utc_time_text(offer.last_change_unix_secs)
                                ));
                                if ui.button("Recover").clicked() {
                                    choices.push(Choice::Recover(index));
                                }
                                if ui.button("Discard").clicked() {
                                    choices.push(Choice::Discard(index));
                                }
                                ui.end_row();
                            }
                        });
                }
                if !self.problems.is_empty() {
                    ui.separator();
                    for (file, message) in &self.problems {
                        ui.label(format!(
                            "The recovery copy {file} cannot be used: {message}"
                        ));
                    }
                    if ui.button("OK").clicked() {
                        choices.push(Choice::Dismiss);
                    }
                }
            });
    }
}

impl Drop for RecoveryKeeper {
    fn drop(&mut self) {
        if self.worker.is_some() {
            self.finish(false);
        }
    }
}

/// The job writing `character`'s copy.
fn write_job(character: &CharacterState, tracked: &Tracked) -> WriteJob {
    let document = &character.document;
    let base = match (&character.source, document.journal().origin) {
        (Some(source), _) => PendingBase::File {
            path: tracked
                .base_path
                .clone()
                .or_else(|| character.path.clone())
                .unwrap_or_default(),
            source: Arc::clone(source),
        },
        (None, DocumentOrigin::Template { .. }) => PendingBase::Template,
        (None, DocumentOrigin::Clip) => PendingBase::Demo,
    };
    WriteJob {
        document_id: document.id(),
        file: tracked.file.clone(),
        name: character.name.clone(),
        path: character.path.clone(),
        base,
        last_change_unix_secs: tracked.last_change_unix_secs,
        undo_steps: document.undo_step_count(),
        redo_steps: document.redo_step_count(),
        origin: document.journal().origin,
        initial_falloff: document.journal().initial_falloff,
        new_entries: document
            .journal()
            .entries
            .get(tracked.sent_len..)
            .unwrap_or_default()
            .to_vec(),
        replaces: tracked.replaces.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::session::recovery::BASE_SUFFIX;

    #[test]
    fn names_give_their_instance() {
        assert_eq!(instance_of("123-456-d0.recovery.json"), Some("123-456"));
        assert_eq!(instance_of("123-456.alive"), Some("123-456"));
        assert_eq!(instance_of("123-456-r2.base.bvh"), Some("123-456"));
        assert_eq!(instance_of("notes.txt"), None);
        assert_eq!(instance_of("12-ab-d0.recovery.json"), None);
        assert_eq!(BASE_SUFFIX, ".base.bvh");
    }

    fn demo_session() -> Session {
        Session::new(
            vec![crate::session::NewCharacter::without_file(
                "demo",
                crate::demo::demo_clip(),
            )],
            1.0,
        )
    }

    fn key_command(value: f32) -> crate::session::Command {
        crate::session::Command::Editing(crate::session::EditingCommand::Edit {
            character: 0,
            command: crate::edit::EditCommand::SetKey {
                channel: 10,
                frame: 3,
                value,
                interpolation: crate::edit::Interpolation::Smooth,
            },
        })
    }

    fn copies_in(folder: &Path) -> Vec<PathBuf> {
        let mut copies: Vec<PathBuf> = std::fs::read_dir(folder)
            .map(|entries| {
                entries
                    .filter_map(Result::ok)
                    .map(|entry| entry.path())
                    .filter(|path| path.to_string_lossy().ends_with(COPY_SUFFIX))
                    .collect()
            })
            .unwrap_or_default();
        copies.sort();
        copies
    }

    /// Ticks the keeper (as frames do, time moving on) until `done` holds.
    fn tick_until(
        keeper: &mut RecoveryKeeper,
        session: &Session,
        done: impl Fn(&RecoveryKeeper) -> bool,
    ) {
        let started = Instant::now();
        let mut now = Instant::now();
        while !done(keeper) {
            assert!(started.elapsed() < Duration::from_secs(20), "timed out");
            now += Duration::from_millis(500);
            let errors = keeper.tick(session, now);
            assert!(errors.is_empty(), "{errors:?}");
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    #[test]
    fn a_copy_is_written_after_a_change_and_removed_once_saved() {
        let folder = tempfile::tempdir().expect("temp");
        let recovery = folder.path().join("recovery");
        let mut session = demo_session();
        let mut keeper = RecoveryKeeper::start(recovery.clone());
        tick_until(&mut keeper, &session, |keeper| !keeper.is_scanning());
        let now = Instant::now();
        assert!(keeper.tick(&session, now).is_empty());
        assert_eq!(keeper.next_due(now), None, "nothing to write while clean");
        session.apply(key_command(5.0));
        assert!(keeper.tick(&session, now).is_empty());
        assert!(keeper.next_due(now).is_some_and(|due| due > now));
        std::thread::sleep(Duration::from_millis(200));
        assert!(
            copies_in(&recovery).is_empty(),
            "written before the change settled"
        );
        let folder_path = recovery.clone();
        tick_until(&mut keeper, &session, move |_| {
            copies_in(&folder_path).len() == 1
        });
        let copy = RecoveryCopy::read(&copies_in(&recovery)[0]).expect("a copy");
        assert_eq!((copy.name.as_str(), copy.undo_steps), ("demo", 1));
        assert_eq!(copy.base, RecoveryBase::Demo);
        // Saving removes it; the next change writes it again; a clean stop removes it.
        session.apply(crate::session::CharactersCommand::Saved {
            character: 0,
            path: folder.path().join("demo.bvh"),
        });
        let folder_path = recovery.clone();
        tick_until(&mut keeper, &session, move |_| {
            copies_in(&folder_path).is_empty()
        });
        session.apply(key_command(6.0));
        let folder_path = recovery.clone();
        tick_until(&mut keeper, &session, move |_| {
            copies_in(&folder_path).len() == 1
        });
        keeper.finish(true);
        assert!(copies_in(&recovery).is_empty());
        let leftovers: Vec<_> = std::fs::read_dir(&recovery).expect("folder").collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
    }

    #[test]
    fn a_file_saved_over_keeps_its_bytes_beside_the_copy() {
        let folder = tempfile::tempdir().expect("temp");
        let recovery = folder.path().join("recovery");
        let take = folder.path().join("take.bvh");
        let text = crate::bvh::write_bvh(
            &crate::demo::demo_clip(),
            None,
            crate::bvh::FrameOrigin::New,
        );
        std::fs::write(&take, &text).expect("written");
        let loaded = crate::bvh::read_bvh(text.clone()).expect("reads");
        let mut session = Session::new(
            vec![crate::session::NewCharacter {
                name: "take.bvh".to_owned(),
                path: Some(take.clone()),
                clip: loaded.clip,
                source: Some(Arc::new(loaded.source)),
                warnings: Vec::new(),
            }],
            1.0,
        );
        let mut keeper = RecoveryKeeper::start(recovery.clone());
        session.apply(key_command(5.0));
        let folder_path = recovery.clone();
        tick_until(&mut keeper, &session, move |_| {
            copies_in(&folder_path).len() == 1
        });
        let base = base_path_of(&copies_in(&recovery)[0]).expect("a base name");
        assert!(!base.exists(), "the file still holds its bytes");
        // Saved over with other bytes, then edited again.
        std::fs::write(&take, b"HIERARCHY\n").expect("saved over");
        session.apply(key_command(6.0));
        let kept = base.clone();
        tick_until(&mut keeper, &session, move |_| kept.exists());
        let folder_path = recovery.clone();
        tick_until(&mut keeper, &session, move |_| {
            copies_in(&folder_path)
                .first()
                .and_then(|copy| RecoveryCopy::read(copy).ok())
                .is_some_and(|copy| copy.journal.entries.len() == 2)
        });
        // Stopped without a clean close, as a crash would leave it.
        keeper.finish(false);
        let found = scan(&recovery, "1-2");
        let [Found::Offer(offer)] = found.as_slice() else {
            panic!("one offer expected");
        };
        assert_eq!(offer.base_path.as_deref(), Some(take.as_path()));
        let restored = &offer.restored;
        let mut state =
            CharacterState::with_document(restored.name.clone(), restored.document.clone(), None);
        state.source = restored.source.clone();
        assert_eq!(state.saved_bytes(), session.characters()[0].saved_bytes());
    }

    #[test]
    fn the_start_offers_copies_of_processes_that_are_gone_and_sets_aside_bad_ones() {
        let folder = tempfile::tempdir().expect("temp");
        let recovery = folder.path().to_owned();
        let mut document = crate::edit::Document::new(crate::demo::demo_clip());
        document
            .apply(crate::edit::EditCommand::SetFalloff(
                crate::edit::Falloff::Hold,
            ))
            .expect("an edit");
        let copy = RecoveryCopy::of_document(
            "demo".to_owned(),
            None,
            RecoveryBase::Demo,
            &document,
            1_800_000_000,
        );
        // A process that is gone (no .alive file), one still running (this one, under
        // another start time), and a damaged copy of a gone one.
        let gone = recovery.join(format!("4000000000-1-d0{COPY_SUFFIX}"));
        copy.write(&gone).expect("written");
        let running_instance = format!("{}-5", std::process::id());
        std::fs::write(
            recovery.join(format!("{running_instance}{ALIVE_SUFFIX}")),
            b"",
        )
        .expect("alive");
        let running = recovery.join(format!("{running_instance}-d0{COPY_SUFFIX}"));
        copy.write(&running).expect("written");
        let damaged = recovery.join(format!("4000000000-1-d1{COPY_SUFFIX}"));
        std::fs::write(&damaged, &copy.to_bytes()[..40]).expect("written");

        let found = scan(&recovery, "7-8");
        assert_eq!(found.len(), 2);
        let Found::Offer(offer) = &found[0] else {
            panic!("no offer first");
        };
        assert_eq!((offer.name.as_str(), offer.edit_count), ("demo", 1));
        assert_eq!(
            offer.restored.document.falloff(),
            crate::edit::Falloff::Hold
        );
        assert!(offer.file.starts_with(&recovery) && offer.file.exists());
        assert_eq!(
            instance_of(&offer.file.file_name().expect("name").to_string_lossy()),
            Some("7-8")
        );
        assert!(!gone.exists(), "claimed under the new name");
        let Found::Unreadable { file, message } = &found[1] else {
            panic!("no problem second");
        };
        assert_eq!(file, &format!("4000000000-1-d1{COPY_SUFFIX}"));
        assert!(
            message.contains("damaged") && message.contains("set aside"),
            "{message}"
        );
        assert!(
            recovery
                .join(format!("4000000000-1-d1{COPY_SUFFIX}.unreadable"))
                .exists()
        );
        assert!(running.exists(), "a running instance's copy was taken");
        // The copy claimed by "7-8", which is not running either, is offered again; the
        // running instance's and the one set aside are not.
        let again = scan(&recovery, "9-10");
        assert_eq!(again.len(), 1);
        assert!(matches!(&again[0], Found::Offer(_)));
    }

    #[test]
    fn times_read_as_utc_dates() {
        assert_eq!(utc_time_text(0), "1970-01-01 00:00 UTC");
        assert_eq!(utc_time_text(951_782_400 + 3_661), "2000-02-29 01:01 UTC");
        assert_eq!(utc_time_text(1_798_761_600), "2027-01-01 00:00 UTC");
    }
}

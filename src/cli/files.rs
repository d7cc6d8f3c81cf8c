//! Files named on the command line: folders walked for every `.bvh` below them, and each
//! file read on all cores, its error printed and counted rather than stopping the others.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

/// The `.bvh` files among `inputs`, folders replaced by every `.bvh` below them (sorted),
/// walked with an explicit list rather than recursion.
pub fn bvh_files(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    for input in inputs {
        if !input.is_dir() {
            files.push(input.clone());
            continue;
        }
        let mut found = Vec::new();
        let mut folders = vec![input.clone()];
        while let Some(folder) = folders.pop() {
            let entries = std::fs::read_dir(&folder).map_err(|error| {
                format!(
                    "{}: error: cannot read the folder: {error}",
                    folder.display()
                )
            })?;
            for entry in entries.flatten() {
                let path = entry.path();
                if entry.file_type().is_ok_and(|kind| kind.is_dir()) {
                    folders.push(path);
                } else if path
                    .extension()
                    .is_some_and(|extension| extension.eq_ignore_ascii_case("bvh"))
                {
                    found.push(path);
                }
            }
        }
        found.sort();
        files.extend(found);
    }
    Ok(files)
}

/// What [`read_each`] read.
pub struct EachFile<T> {
    /// Every file found, in order.
    pub files: Vec<PathBuf>,
    /// Each file that was read, with what it gave, in order.
    pub read: Vec<(PathBuf, T)>,
    /// How many failed (each error already printed on standard error).
    pub failed: usize,
    /// Whether one file was named (not a folder): its result is written alone.
    pub single: bool,
}

/// Runs `read` on every `.bvh` among `inputs` (folders walked) on all cores; an error, a
/// `FILE: error: ...` line, is printed and counted and the others go on.
pub fn read_each<T: Send>(
    inputs: &[PathBuf],
    read: impl Fn(&Path) -> Result<T, String> + Sync,
) -> Result<EachFile<T>, super::InputError> {
    let files = bvh_files(inputs).map_err(super::InputError)?;
    let results: Vec<Result<T, String>> = files.par_iter().map(|file| read(file)).collect();
    let single = files.len() == 1 && inputs.len() == 1 && !inputs[0].is_dir();
    let mut done = Vec::new();
    let mut failed = 0;
    for (file, result) in files.iter().zip(results) {
        match result {
            Ok(value) => done.push((file.clone(), value)),
            Err(error) => {
                failed += 1;
                eprintln!("{error}");
            }
        }
    }
    Ok(EachFile {
        files,
        read: done,
        failed,
        single,
    })
}

impl<T> EachFile<T> {
    /// Writes what was read: with `json`, `as_json(file, value)` of each (the file's name
    /// given when several were asked for), alone for one file and as a list for several;
    /// else `as_text` of each, and for several a line of how many failed. Exit status 1 when
    /// any failed.
    pub fn write<W: Write, J: serde::Serialize>(
        &self,
        out: &mut W,
        json: bool,
        as_json: impl Fn(Option<String>, &T) -> J,
        as_text: impl Fn(&mut W, &Path, &T) -> std::io::Result<()>,
    ) -> anyhow::Result<ExitCode> {
        if json {
            let documents: Vec<J> = self
                .read
                .iter()
                .map(|(file, value)| {
                    as_json((!self.single).then(|| file.display().to_string()), value)
                })
                .collect();
            if self.single
                && let Some(document) = documents.first()
            {
                serde_json::to_writer_pretty(&mut *out, document)?;
            } else {
                serde_json::to_writer_pretty(&mut *out, &documents)?;
            }
            writeln!(out)?;
        } else {
            for (file, value) in &self.read {
                as_text(out, file, value)?;
            }
            if !self.single {
                writeln!(
                    out,
                    "{} files, {} with errors",
                    self.files.len(),
                    self.failed
                )?;
            }
        }
        finish(out, self.failed)
    }
}

/// What [`each_file`] did: one file, or a folder's files.
pub enum Ran<T> {
    /// `input` was a file, done.
    One,
    /// `input` was a folder: the reports of the files that worked, and how many failed.
    Folder {
        /// The reports, in the files' order.
        reports: Vec<T>,
        /// Files that failed (each error already printed).
        failed: usize,
    },
}

/// Runs `process(file, target)` on the file `input` into `output`, or on every `.bvh` below
/// the folder `input` into its place under `output` (see [`each_into_folder`]), writing each
/// report with `write_report` (after the file's name, for a folder) and each failure to
/// standard error. A single file's failure is the error.
pub fn each_file<T: Send, W: Write>(
    input: &Path,
    output: &Path,
    out: &mut W,
    process: impl Fn(&Path, &Path) -> Result<T, String> + Sync,
    write_report: impl Fn(&mut W, &T) -> std::io::Result<()>,
) -> anyhow::Result<Ran<T>> {
    if !input.is_dir() {
        let report = process(input, output).map_err(super::InputError)?;
        write_report(out, &report)?;
        out.flush()?;
        return Ok(Ran::One);
    }
    let (files, results) = each_into_folder(input, output, process)?;
    let (mut reports, mut failed) = (Vec::new(), 0);
    for (file, result) in files.iter().zip(results) {
        match result {
            Ok(report) => {
                write!(out, "{}: ", file.display())?;
                write_report(out, &report)?;
                reports.push(report);
            }
            Err(error) => {
                failed += 1;
                eprintln!("{error}");
            }
        }
    }
    Ok(Ran::Folder { reports, failed })
}

/// Flushes `out`; the exit status: 1 when any of the files failed.
pub fn finish(out: &mut impl Write, failed: usize) -> anyhow::Result<ExitCode> {
    out.flush()?;
    Ok(if failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// A file's first lines in the text reports: its name, then the character's height and the
/// ground's level.
pub fn write_heading(
    out: &mut impl Write,
    file: &Path,
    height: f32,
    ground: f32,
) -> std::io::Result<()> {
    writeln!(out, "{}", file.display())?;
    writeln!(
        out,
        "  height {height:.3}, ground at {ground:.3} (file units)"
    )
}

/// `path` made absolute with its existing part resolved (links, `..`), so that two spellings
/// of one folder compare equal even before the rest exists.
fn resolved(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut existing = absolute.as_path();
    let mut rest = Vec::new();
    loop {
        if let Ok(found) = existing.canonicalize() {
            return rest.iter().rev().fold(found, |path, part| path.join(part));
        }
        match (existing.parent(), existing.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_owned());
                existing = parent;
            }
            _ => return absolute,
        }
    }
}

/// The files a folder run found, and each one's result (or its `FILE: error: ...`) in the
/// same order.
pub type FolderResults<T> = (Vec<PathBuf>, Vec<Result<T, String>>);

/// Runs `process(file, target)` on every `.bvh` below the folder `input`, on all cores, each
/// `target` the file's place under the folder `output` (its folders made as needed), with a
/// progress line on a terminal; refuses an `output` that is `input` or inside it. The files
/// found, and each one's result in the same order.
pub fn each_into_folder<T: Send>(
    input: &Path,
    output: &Path,
    process: impl Fn(&Path, &Path) -> Result<T, String> + Sync,
) -> Result<FolderResults<T>, super::InputError> {
    let (from, to) = (resolved(input), resolved(output));
    if to.starts_with(&from) {
        let place = if to == from { "is" } else { "is inside" };
        return Err(super::InputError(format!(
            "{}: error: the output folder {place} the input folder; give a folder outside it",
            output.display()
        )));
    }
    let files = bvh_files(&[input.to_path_buf()]).map_err(super::InputError)?;
    let done = AtomicUsize::new(0);
    let progress = std::io::stderr()
        .is_terminal()
        .then_some(Progress { total: files.len() });
    let results: Vec<Result<T, String>> = files
        .par_iter()
        .map(|file| {
            let relative = file.strip_prefix(input).unwrap_or(file);
            let target = output.join(relative);
            let result = match target.parent() {
                Some(folder) => std::fs::create_dir_all(folder).map_err(|error| {
                    format!(
                        "{}: error: cannot make the folder: {error}",
                        folder.display()
                    )
                }),
                None => Ok(()),
            }
            .and_then(|()| process(file, &target));
            let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(progress) = &progress {
                progress.show(finished);
            }
            result
        })
        .collect();
    if progress.is_some() {
        eprintln!();
    }
    Ok((files, results))
}

/// A one-line progress bar on a terminal's stderr.
struct Progress {
    total: usize,
}

impl Progress {
    const WIDTH: usize = 30;

    fn show(&self, done: usize) {
        let filled = (done * Self::WIDTH)
            .checked_div(self.total)
            .unwrap_or(Self::WIDTH);
        let mut stderr = std::io::stderr().lock();
        // A progress line that cannot be drawn is no reason to stop.
        let _ = write!(
            stderr,
            "\r[{}{}] {done}/{} files",
            "#".repeat(filled),
            " ".repeat(Self::WIDTH - filled.min(Self::WIDTH)),
            self.total
        );
        let _ = stderr.flush();
    }
}

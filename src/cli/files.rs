//! Files named on the command line: folders walked for every `.bvh` below them, and each
//! file read on all cores, its error printed and counted rather than stopping the others.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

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
        out.flush()?;
        Ok(if self.failed > 0 {
            ExitCode::from(1)
        } else {
            ExitCode::SUCCESS
        })
    }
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

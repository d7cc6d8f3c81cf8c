//! `bvh-studio filter`: the Euler filter and low-pass smoothing of chosen joints over a frame
//! range, through the same document and faithful writer as the editor, so that channels and
//! frames outside the selection keep their text; a folder is filtered file by file on all
//! cores into the same places under the output folder.

use std::io::Write;
use std::ops::Range;
use std::path::Path;
use std::process::ExitCode;

use super::frames::FrameSelection;
use crate::bvh;
use crate::edit::Document;
use crate::edit::filters::{FilterReport, FilterSettings, filter_document};
use crate::motion::JointId;

/// What `filter` is asked to do.
#[derive(Clone, Debug, PartialEq)]
pub struct FilterRequest {
    /// The filters.
    pub settings: FilterSettings,
    /// The joints, by name; none: every joint.
    pub joints: Vec<String>,
    /// The frames.
    pub frames: FrameSelection,
}

/// Runs `filter`: a file is read, filtered and `output` saved, with a line saying what
/// changed; a folder has every `.bvh` below it filtered into the same place under the folder
/// `output`, with a summary, and exits 1 if any file failed.
pub fn run(
    input: &Path,
    output: &Path,
    request: &FilterRequest,
    out: &mut impl Write,
) -> anyhow::Result<ExitCode> {
    if !request.settings.euler && request.settings.smoothing.is_none() {
        return Err(crate::cli::InputError(format!(
            "{}: error: nothing to do: give --euler, --butterworth or --gaussian",
            input.display()
        ))
        .into());
    }
    if !input.is_dir() {
        let report = filter_file(input, output, request).map_err(crate::cli::InputError)?;
        write_report(out, &report)?;
        out.flush()?;
        return Ok(ExitCode::SUCCESS);
    }
    let (files, results) = super::files::each_into_folder(input, output, |file, target| {
        filter_file(file, target, request)
    })?;
    let (mut done, mut failed, mut jumps_before, mut jumps_after) = (0, 0, 0, 0);
    for (file, result) in files.iter().zip(results) {
        match result {
            Ok(report) => {
                done += 1;
                jumps_before += report.jumps_before;
                jumps_after += report.jumps_after;
                write!(out, "{}: ", file.display())?;
                write_report(out, &report)?;
            }
            Err(error) => {
                failed += 1;
                eprintln!("{error}");
            }
        }
    }
    writeln!(
        out,
        "{done} files filtered, {failed} failed; jumps over 180 degrees {jumps_before} -> {jumps_after}"
    )?;
    super::files::finish(out, failed)
}

/// A file read with its warnings printed, as a document, and the joints and frames chosen
/// in it.
pub(super) struct Selection {
    /// The file's text, for the faithful writer.
    pub source: bvh::SourceText,
    /// Its document.
    pub document: Document,
    /// The joints named (none: every joint).
    pub joints: Vec<JointId>,
    /// The frames chosen.
    pub frames: Range<usize>,
}

/// Reads `input` and finds `joint_names` and `frames` in it; errors as `FILE: error: ...`.
pub(super) fn read_selection(
    input: &Path,
    joint_names: &[String],
    frames: &FrameSelection,
) -> Result<Selection, String> {
    let fail = |message: String| format!("{}: error: {message}", input.display());
    let loaded = bvh::read_file(input).map_err(|error| error.to_string())?;
    crate::cli::print_warnings(input, &loaded.warnings);
    let skeleton = &loaded.clip.skeleton;
    let joints: Vec<JointId> = joint_names
        .iter()
        .map(|name| {
            skeleton
                .find(name)
                .ok_or_else(|| fail(format!("there is no joint named `{name}`")))
        })
        .collect::<Result<_, _>>()?;
    let frames = frames
        .range(loaded.clip.motion.frame_count())
        .map_err(fail)?;
    Ok(Selection {
        source: loaded.source,
        document: Document::new(loaded.clip),
        joints,
        frames,
    })
}

/// Reads `input`, filters it and saves `output`; errors as `FILE: error: ...`.
fn filter_file(
    input: &Path,
    output: &Path,
    request: &FilterRequest,
) -> Result<FilterReport, String> {
    let Selection {
        source,
        mut document,
        joints,
        frames,
    } = read_selection(input, &request.joints, &request.frames)?;
    let report = filter_document(&mut document, &joints, frames, &request.settings)
        .map_err(|error| format!("{}: error: {error}", input.display()))?;
    super::save_document(&document, &source, output)?;
    Ok(report)
}

fn write_report(out: &mut impl Write, report: &FilterReport) -> std::io::Result<()> {
    writeln!(
        out,
        "{} channels changed over frames {}..{}; jumps over 180 degrees {} -> {}",
        report.channels,
        report.frames.start,
        report.frames.end,
        report.jumps_before,
        report.jumps_after
    )
}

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

/// The curves `filter` and `simplify` reach: which joints, frames and kinds of channel.
#[derive(Clone, Debug, PartialEq, clap::Args)]
pub struct CurveSelection {
    /// The joints, by name (`Hips,Spine`); by default every joint.
    #[arg(long, value_delimiter = ',')]
    pub joints: Vec<String>,
    /// The frames: `100..200` (end excluded), `100..=199`, `100..`; by default all.
    #[arg(long = "range", value_name = "RANGE", default_value = "..")]
    pub frames: FrameSelection,
    /// The kinds of channel: `all`, `rotations`, `positions` or names
    /// (`Xrotation,Yrotation`); the chosen joints' other channels keep their text.
    #[arg(long, default_value = "all", value_parser = crate::edit::ChannelChoice::parse)]
    pub channels: crate::edit::ChannelChoice,
}

/// What `filter` is asked to do.
#[derive(Clone, Debug, PartialEq)]
pub struct FilterRequest {
    /// The filters (their channel choice is the selection's).
    pub settings: FilterSettings,
    /// The curves.
    pub selection: CurveSelection,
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
    let ran = super::files::each_file(
        input,
        output,
        out,
        |file, target| filter_file(file, target, request),
        write_report,
    )?;
    let super::files::Ran::Folder { reports, failed } = ran else {
        return Ok(ExitCode::SUCCESS);
    };
    let jumps_before: usize = reports.iter().map(|report| report.jumps_before).sum();
    let jumps_after: usize = reports.iter().map(|report| report.jumps_after).sum();
    writeln!(
        out,
        "{} files filtered, {failed} failed; jumps over 180 degrees {jumps_before} -> {jumps_after}",
        reports.len()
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
    } = read_selection(input, &request.selection.joints, &request.selection.frames)?;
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

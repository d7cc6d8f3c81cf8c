//! `bvh-studio simplify`: chosen joints' curves over a frame range turned into the fewest
//! curve keys within a tolerance, through the same document and faithful writer as the
//! editor (channels and frames outside the selection keep their text); a folder is simplified
//! file by file on all cores into the same places under the output folder.

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use super::filter::{Selection, read_selection};
use crate::edit::simplify::{
    DEFAULT_TOLERANCE_HEIGHT_SHARE, SimplifyReport, SimplifyTolerance, simplify_document,
};
use crate::motion::PositionChannels;

/// What `simplify` is asked to do.
#[derive(Clone, Debug, PartialEq)]
pub struct SimplifyRequest {
    /// The largest difference left on rotation channels, in degrees.
    pub degrees: f32,
    /// The largest on position channels, in file units; `None`: a share of each file's
    /// character height ([`DEFAULT_TOLERANCE_HEIGHT_SHARE`]).
    pub units: Option<f32>,
    /// The curves.
    pub selection: super::filter::CurveSelection,
}

/// Runs `simplify` on a file (a line saying what it made) or a folder (a line per file and a
/// summary; exits 1 if any file failed).
pub fn run(
    input: &Path,
    output: &Path,
    request: &SimplifyRequest,
    out: &mut impl Write,
) -> anyhow::Result<ExitCode> {
    if !(request.degrees.is_finite() && request.degrees > 0.0)
        || request
            .units
            .is_some_and(|units| !(units.is_finite() && units >= 0.0))
    {
        return Err(crate::cli::InputError(format!(
            "{}: error: the tolerances must be finite, the one in degrees above 0",
            input.display()
        ))
        .into());
    }
    let ran = super::files::each_file(
        input,
        output,
        out,
        |file, target| simplify_file(file, target, request),
        write_report,
    )?;
    let super::files::Ran::Folder { reports, failed } = ran else {
        return Ok(ExitCode::SUCCESS);
    };
    let before: usize = reports
        .iter()
        .map(|report| report.frames.len() * report.channels)
        .sum();
    let made: usize = reports.iter().map(|report| report.keys_made).sum();
    writeln!(
        out,
        "{} files simplified, {failed} failed; {made} keys for {before} channel frames",
        reports.len()
    )?;
    super::files::finish(out, failed)
}

/// Reads `input`, simplifies it and saves `output`; errors as `FILE: error: ...`.
fn simplify_file(
    input: &Path,
    output: &Path,
    request: &SimplifyRequest,
) -> Result<SimplifyReport, String> {
    let Selection {
        source,
        mut document,
        joints,
        frames,
    } = read_selection(input, &request.selection.joints, &request.selection.frames)?;
    let units = request.units.unwrap_or_else(|| {
        let clip = document.captured();
        let up = crate::motion::up_axis::guess_up_axis(clip, PositionChannels::Replace).up;
        crate::motion::analysis::character_height_of(clip, up) * DEFAULT_TOLERANCE_HEIGHT_SHARE
    });
    let tolerance = SimplifyTolerance {
        degrees: request.degrees,
        units,
    };
    let report = simplify_document(
        &mut document,
        &joints,
        frames,
        request.selection.channels,
        tolerance,
    )
    .map_err(|error| format!("{}: error: {error}", input.display()))?;
    super::save_document(&document, &source, output)?;
    Ok(report)
}

fn write_report(out: &mut impl Write, report: &SimplifyReport) -> std::io::Result<()> {
    writeln!(
        out,
        "{} channels over frames {}..{}: {} keys made ({} keys there before); largest \
         difference {:.4} degrees, {:.5} units; joints moved at most {:.5} units",
        report.channels,
        report.frames.start,
        report.frames.end,
        report.keys_made,
        report.keys_before,
        report.largest_rotation_error_degrees,
        report.largest_position_error,
        report.largest_joint_movement
    )
}

//! `bvh-studio analyze`: where a capture needs cleaning, per joint its Euler flips and its
//! jitter, and for the clip its ground level and height; files or every `.bvh` below a
//! folder, as text or JSON.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use super::files::{read_each, write_heading};
use crate::motion::analysis::{ClipAnalysis, analyze};
use crate::motion::{PositionChannels, guess_up_axis};

/// How many joints the text lists as the worst.
const WORST_LISTED: usize = 10;

/// One file's figures, as `--json` writes them.
#[derive(Debug, serde::Serialize)]
struct FileAnalysis {
    #[serde(skip_serializing_if = "Option::is_none")]
    file: Option<String>,
    joints: Vec<JointFigures>,
    /// The ground's level along the up axis, in file units.
    ground: f32,
    /// The character's height, in file units.
    height: f32,
}

#[derive(Debug, serde::Serialize)]
struct JointFigures {
    joint: String,
    flips: usize,
    jitter: f64,
}

/// The figures of one file with its joints' names, or its `FILE: error: ...`.
fn analysis_of(path: &Path) -> Result<(ClipAnalysis, Vec<String>), String> {
    let loaded = crate::bvh::read_file(path).map_err(|error| error.to_string())?;
    let clip = &loaded.clip;
    let up = guess_up_axis(clip, PositionChannels::Replace).up;
    let analysis = analyze(clip, up);
    let names = analysis
        .joints
        .iter()
        .map(|figures| clip.skeleton.joint(figures.joint).name.clone())
        .collect();
    Ok((analysis, names))
}

/// Runs `analyze` over `inputs`: every file is read, bad ones reported and counted; exit 1
/// when any failed.
pub fn run(inputs: &[PathBuf], json: bool, out: &mut impl Write) -> anyhow::Result<ExitCode> {
    read_each(inputs, analysis_of)?.write(
        out,
        json,
        |file, (analysis, names)| FileAnalysis {
            file,
            joints: analysis
                .joints
                .iter()
                .zip(names)
                .map(|(figures, name)| JointFigures {
                    joint: name.clone(),
                    flips: figures.flips,
                    jitter: figures.jitter,
                })
                .collect(),
            ground: analysis.ground,
            height: analysis.height,
        },
        |out, file, (analysis, names)| write_text(out, file, analysis, names),
    )
}

fn write_text(
    out: &mut impl Write,
    file: &Path,
    analysis: &ClipAnalysis,
    names: &[String],
) -> std::io::Result<()> {
    write_heading(out, file, analysis.height, analysis.ground)?;
    let flips: usize = analysis.joints.iter().map(|figures| figures.flips).sum();
    let flipped = analysis
        .joints
        .iter()
        .filter(|figures| figures.flips > 0)
        .count();
    writeln!(
        out,
        "  {flips} Euler flips on {flipped} of {} joints; jitter is the mean squared second \
         difference of a joint's position over the height squared",
        analysis.joints.len()
    )?;
    writeln!(out, "  worst joints:")?;
    for figures in analysis.worst(WORST_LISTED) {
        let index = analysis
            .joints
            .iter()
            .position(|other| other.joint == figures.joint);
        let name = index
            .and_then(|index| names.get(index))
            .map_or("?", String::as_str);
        writeln!(
            out,
            "    {name}: {} flips, jitter {:.3e}",
            figures.flips, figures.jitter
        )?;
    }
    Ok(())
}

//! `bvh-studio diff`: two takes compared joint by joint, as text or JSON.

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use crate::motion::compare::{CompareSettings, Comparison, compare_clips};
use crate::motion::{Clip, PositionChannels};
use crate::scene::UnitGuess;

/// The comparison as `--json` writes it.
#[derive(Debug, serde::Serialize)]
struct DiffJson {
    joints: Vec<JointJson>,
    matched: usize,
    only_in_a: Vec<String>,
    only_in_b: Vec<String>,
    mean: f32,
    max: f32,
    /// A's frames in the overlap.
    frames: usize,
    /// Every how many of them one was compared (1 but for very long clips).
    frame_stride: usize,
    /// What B's lengths were multiplied by to be in A's units.
    b_units_in_a: f32,
}

#[derive(Debug, serde::Serialize)]
struct JointJson {
    joint: String,
    mean: f32,
    max: f32,
    frame: usize,
}

/// The unit a clip's figure seems to be in, as the window guesses it.
fn unit_of(clip: &Clip) -> UnitGuess {
    UnitGuess::from_height(crate::scene::clip_figure(clip, PositionChannels::Replace).height)
}

/// What B's lengths are multiplied by to be in A's units: 1 unless both units are guessed
/// and differ.
fn b_units_in_a(a: &Clip, b: &Clip) -> f32 {
    UnitGuess::ratio(unit_of(a), unit_of(b))
}

/// Runs `diff`: both files read (an error as `FILE:LINE:COL: error: ...`), compared, and the
/// figures written.
pub fn run(
    a_path: &Path,
    b_path: &Path,
    json: bool,
    align_root: bool,
    out: &mut impl Write,
) -> anyhow::Result<ExitCode> {
    let read = |path: &Path| {
        crate::bvh::read_file(path)
            .map(|loaded| loaded.clip)
            .map_err(|error| crate::cli::InputError(error.to_string()))
    };
    let (a, b) = (read(a_path)?, read(b_path)?);
    // Each stood up by its guessed up axis, as the window shows it.
    let turn = |clip: &Clip| {
        crate::motion::guess_up_axis(clip, PositionChannels::Replace)
            .up
            .display_from_file()
            .rotation
    };
    let settings = CompareSettings {
        align_roots: align_root,
        b_units_in_a: b_units_in_a(&a, &b),
        a_turn: turn(&a),
        b_turn: turn(&b),
    };
    let comparison = compare_clips(&a, &b, &settings);
    if json {
        serde_json::to_writer_pretty(&mut *out, &to_json(&a, &b, &comparison, &settings))?;
        writeln!(out)?;
    } else {
        write_text(out, (a_path, &a), (b_path, &b), &comparison, &settings)?;
    }
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}

fn to_json(a: &Clip, b: &Clip, comparison: &Comparison, settings: &CompareSettings) -> DiffJson {
    let name_a = |joint: crate::motion::JointId| a.skeleton.joint(joint).name.clone();
    let name_b = |joint: crate::motion::JointId| b.skeleton.joint(joint).name.clone();
    DiffJson {
        joints: comparison
            .joints
            .iter()
            .map(|joint| JointJson {
                joint: name_a(joint.a),
                mean: joint.mean,
                max: joint.max,
                frame: joint.frame,
            })
            .collect(),
        matched: comparison.matching.pairs.len(),
        only_in_a: comparison
            .matching
            .only_in_a
            .iter()
            .map(|&joint| name_a(joint))
            .collect(),
        only_in_b: comparison
            .matching
            .only_in_b
            .iter()
            .map(|&joint| name_b(joint))
            .collect(),
        mean: comparison.mean,
        max: comparison.max,
        frames: comparison.frames,
        frame_stride: comparison.frame_stride,
        b_units_in_a: settings.b_units_in_a,
    }
}

fn write_text(
    out: &mut impl Write,
    (a_path, a): (&Path, &Clip),
    (b_path, b): (&Path, &Clip),
    comparison: &Comparison,
    settings: &CompareSettings,
) -> std::io::Result<()> {
    for (label, path, clip) in [("A", a_path, a), ("B", b_path, b)] {
        writeln!(
            out,
            "{label}: {} ({} frames at {})",
            path.display(),
            clip.motion.frame_count(),
            crate::motion::frame_rate_text(clip.motion.frame_time_secs())
        )?;
    }
    if settings.b_units_in_a != 1.0 {
        writeln!(
            out,
            "B's lengths are in {} and A's in {}: B's multiplied by {}",
            unit_of(b).name(),
            unit_of(a).name(),
            settings.b_units_in_a
        )?;
    }
    let width = comparison
        .joints
        .iter()
        .map(|joint| a.skeleton.joint(joint.a).name.chars().count())
        .max()
        .unwrap_or(5)
        .max(5);
    writeln!(
        out,
        "{:width$}  {:>10}  {:>10}  {:>6}",
        "joint", "mean", "max", "frame"
    )?;
    for joint in &comparison.joints {
        writeln!(
            out,
            "{:width$}  {:>10.4}  {:>10.4}  {:>6}",
            a.skeleton.joint(joint.a).name,
            joint.mean,
            joint.max,
            joint.frame
        )?;
    }
    let names = |clip: &Clip, joints: &[crate::motion::JointId]| {
        joints
            .iter()
            .map(|&joint| clip.skeleton.joint(joint).name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    writeln!(
        out,
        "{} joints matched over {} frames{}{}; mean {:.4}, max {:.4} (A's units)",
        comparison.matching.pairs.len(),
        comparison.frames,
        if comparison.frame_stride > 1 {
            format!(" (every {}th compared)", comparison.frame_stride)
        } else {
            String::new()
        },
        if settings.align_roots {
            ", roots aligned at frame 0"
        } else {
            ""
        },
        comparison.mean,
        comparison.max
    )?;
    if !comparison.matching.only_in_a.is_empty() {
        writeln!(
            out,
            "only in A: {}",
            names(a, &comparison.matching.only_in_a)
        )?;
    }
    if !comparison.matching.only_in_b.is_empty() {
        writeln!(
            out,
            "only in B: {}",
            names(b, &comparison.matching.only_in_b)
        )?;
    }
    Ok(())
}

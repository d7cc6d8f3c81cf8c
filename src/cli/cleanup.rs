//! `bvh-studio cleanup`: locks a file's feet where they rest (and lifts them out of the floor
//! with `--fix-ground`), through the same document and faithful writer as the editor, and says
//! how much each foot slid before and after; a folder is cleaned file by file on all cores
//! into the same places under the output folder.

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use crate::bvh;
use crate::edit::Document;
use crate::edit::cleanup::{CleanupReport, CleanupSettings, feet_to_lock, lock_feet};
use crate::motion::contacts::{FootPoints, name_feet};
use crate::motion::{PositionChannels, guess_up_axis};

/// What `cleanup` is asked to do.
#[derive(Clone, Debug, PartialEq)]
pub struct CleanupRequest {
    /// Pin every foot contact.
    pub lock_feet: bool,
    /// The feet, by name; none: every joint named like a foot or an ankle.
    pub feet: Vec<String>,
    /// Frames a pin blends in and out over.
    pub blend_frames: usize,
    /// Lift feet out of the floor, raising the root where a leg cannot.
    pub fix_ground: bool,
}

/// One file's clean-up: the report and the feet's names.
struct Cleaned {
    report: CleanupReport,
    /// Each foot's heel and toe point names.
    names: Vec<(String, Option<String>)>,
}

/// Runs `cleanup`: a file is read, its feet locked and `output` saved, with a line per foot;
/// a folder has every `.bvh` below it cleaned into the same place under the folder `output`,
/// with a summary, and exits 1 if any file failed.
pub fn run(
    input: &Path,
    output: &Path,
    request: &CleanupRequest,
    out: &mut impl Write,
) -> anyhow::Result<ExitCode> {
    if !request.lock_feet {
        return Err(crate::cli::InputError(format!(
            "{}: error: nothing to do: give --lock-feet",
            input.display()
        ))
        .into());
    }
    if input.is_dir() {
        return run_folder(input, output, request, out);
    }
    let cleaned = clean_file(input, output, request).map_err(crate::cli::InputError)?;
    write_file_report(out, &cleaned)?;
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}

/// Reads `input`, cleans it up and saves `output`; errors as `FILE: error: ...`.
fn clean_file(input: &Path, output: &Path, request: &CleanupRequest) -> Result<Cleaned, String> {
    let fail = |message: String| format!("{}: error: {message}", input.display());
    let loaded = bvh::read_file(input).map_err(|error| error.to_string())?;
    crate::cli::print_warnings(input, &loaded.warnings);
    let skeleton = &loaded.clip.skeleton;
    let feet: Vec<FootPoints> = if request.feet.is_empty() {
        feet_to_lock(skeleton)
    } else {
        name_feet(skeleton, &request.feet).map_err(|error| fail(error.to_string()))?
    };
    if feet.is_empty() {
        return Err(fail(
            "no joint is named like a foot or an ankle; name them with --feet".to_owned(),
        ));
    }
    let names = feet
        .iter()
        .map(|foot| {
            let name_of = |joint| skeleton.joint(joint).name.clone();
            (name_of(foot.heel), foot.toe.map(name_of))
        })
        .collect();
    let up = guess_up_axis(&loaded.clip, PositionChannels::Replace).up;
    let mut document = Document::new(loaded.clip);
    let settings = CleanupSettings {
        blend_frames: request.blend_frames,
        fix_ground: request.fix_ground,
        ..CleanupSettings::default()
    };
    let report =
        lock_feet(&mut document, &feet, up, &settings).map_err(|error| fail(error.to_string()))?;
    super::save_document(&document, &loaded.source, output)?;
    Ok(Cleaned { report, names })
}

/// A speed as a share of the character's height per second, in percent.
fn share(speed: f32, height: f32) -> f32 {
    if height > 0.0 {
        100.0 * speed / height
    } else {
        0.0
    }
}

fn write_file_report(out: &mut impl Write, cleaned: &Cleaned) -> std::io::Result<()> {
    let report = &cleaned.report;
    // One point's line: its contacts and its sliding before and after.
    let line = |out: &mut dyn Write, label: &str, contacts: usize, before: f32, after: f32| {
        writeln!(
            out,
            "{label}: {contacts} contacts, sliding {before:.3} -> {after:.3} units/s ({:.2}% -> {:.2}% of the height per second)",
            share(before, report.height),
            share(after, report.height),
        )
    };
    for (foot, (name, toe_name)) in report.feet.iter().zip(&cleaned.names) {
        line(
            out,
            name,
            foot.contacts,
            foot.sliding_before,
            foot.sliding_after,
        )?;
        if let (Some(toe), Some(toe_name)) = (&foot.toe, toe_name) {
            line(
                out,
                &format!("  toe {toe_name}"),
                toe.contacts,
                toe.sliding_before,
                toe.sliding_after,
            )?;
        }
    }
    if let Some(ground) = &report.ground {
        writeln!(
            out,
            "ground at {:.3}: {} frames with a foot below it -> {} (the root raised on {} frames)",
            ground.floor, ground.frames_below_before, ground.frames_below_after, ground.root_frames,
        )?;
    }
    Ok(())
}

/// Cleans every `.bvh` below the folder `input` into the same place under `output`.
fn run_folder(
    input: &Path,
    output: &Path,
    request: &CleanupRequest,
    out: &mut impl Write,
) -> anyhow::Result<ExitCode> {
    let (files, results) = super::files::each_into_folder(input, output, |file, target| {
        clean_file(file, target, request)
    })?;
    let (mut failed, mut cleaned) = (0usize, 0usize);
    // Sliding as a share of each character's height, over every foot's contacts.
    let (mut before, mut after, mut contacts) = (0.0f64, 0.0f64, 0usize);
    for (file, result) in files.iter().zip(results) {
        match result {
            Ok(file_cleaned) => {
                cleaned += 1;
                let report = &file_cleaned.report;
                for foot in &report.feet {
                    before +=
                        f64::from(share(foot.sliding_before, report.height)) * foot.contacts as f64;
                    after +=
                        f64::from(share(foot.sliding_after, report.height)) * foot.contacts as f64;
                    contacts += foot.contacts;
                }
                writeln!(out, "{}", file.display())?;
                let mut lines = Vec::new();
                write_file_report(&mut lines, &file_cleaned)?;
                for line in String::from_utf8_lossy(&lines).lines() {
                    writeln!(out, "  {line}")?;
                }
            }
            Err(error) => {
                failed += 1;
                eprintln!("{error}");
            }
        }
    }
    let mean = |sum: f64| {
        if contacts > 0 {
            sum / contacts as f64
        } else {
            0.0
        }
    };
    writeln!(
        out,
        "{cleaned} files cleaned, {failed} failed; sliding {:.2}% -> {:.2}% of the height per second over {contacts} contacts",
        mean(before),
        mean(after),
    )?;
    super::files::finish(out, failed)
}

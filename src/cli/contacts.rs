//! `bvh-studio contacts`: the frames each foot rests on and how much it slides then, for
//! files or every `.bvh` below a folder, as text or JSON.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use rayon::prelude::*;

use crate::motion::contacts::{ContactReport, ContactSettings, find_contacts, find_feet};
use crate::motion::{JointId, PositionChannels, guess_up_axis};

/// One file's contacts, as `--json` writes them.
#[derive(Debug, serde::Serialize)]
struct FileContacts {
    #[serde(skip_serializing_if = "Option::is_none")]
    file: Option<String>,
    feet: Vec<FootSummary>,
    height: f32,
}

#[derive(Debug, serde::Serialize)]
struct FootSummary {
    joint: String,
    /// `[start, end)` frame ranges.
    contacts: Vec<[usize; 2]>,
    /// Mean speed across the floor over the contact frames, in file units per second.
    sliding: f32,
}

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

/// The contacts of one file, or its `FILE: error: ...`.
fn contacts_of(path: &Path, feet: &[String]) -> Result<(ContactReport, Vec<String>), String> {
    let loaded = crate::bvh::read_file(path).map_err(|error| error.to_string())?;
    let clip = &loaded.clip;
    let skeleton = &clip.skeleton;
    let joints: Vec<JointId> = if feet.is_empty() {
        find_feet(skeleton)
    } else {
        feet.iter()
            .map(|name| {
                skeleton.find(name).ok_or_else(|| {
                    format!(
                        "{}: error: there is no joint named `{name}`",
                        path.display()
                    )
                })
            })
            .collect::<Result<_, _>>()?
    };
    if joints.is_empty() {
        return Err(format!(
            "{}: error: no joint is named like a foot or a toe; name them with --feet",
            path.display()
        ));
    }
    let up = guess_up_axis(clip, PositionChannels::Replace).up;
    let report = find_contacts(clip, &joints, up, &ContactSettings::default());
    let names = joints
        .iter()
        .map(|&joint| skeleton.joint(joint).name.clone())
        .collect();
    Ok((report, names))
}

/// Runs `contacts` over `inputs`: every file is read, bad ones reported and counted; exit 1
/// when any failed.
pub fn run(
    inputs: &[PathBuf],
    feet: &[String],
    json: bool,
    out: &mut impl Write,
) -> anyhow::Result<ExitCode> {
    let files = bvh_files(inputs).map_err(crate::cli::InputError)?;
    let results: Vec<Result<(ContactReport, Vec<String>), String>> = files
        .par_iter()
        .map(|file| contacts_of(file, feet))
        .collect();
    let single = files.len() == 1 && inputs.len() == 1 && !inputs[0].is_dir();
    let mut summaries = Vec::new();
    let mut failed = 0;
    for (file, result) in files.iter().zip(results) {
        match result {
            Ok((report, names)) => summaries.push((file, report, names)),
            Err(error) => {
                failed += 1;
                eprintln!("{error}");
            }
        }
    }
    if json {
        let documents: Vec<FileContacts> = summaries
            .iter()
            .map(|(file, report, names)| FileContacts {
                file: (!single).then(|| file.display().to_string()),
                feet: report
                    .feet
                    .iter()
                    .zip(names)
                    .map(|(foot, name)| FootSummary {
                        joint: name.clone(),
                        contacts: foot
                            .spans
                            .iter()
                            .map(|span| [span.start, span.end])
                            .collect(),
                        sliding: foot.sliding,
                    })
                    .collect(),
                height: report.height,
            })
            .collect();
        if single && let Some(document) = documents.first() {
            serde_json::to_writer_pretty(&mut *out, document)?;
        } else {
            serde_json::to_writer_pretty(&mut *out, &documents)?;
        }
        writeln!(out)?;
    } else {
        for (file, report, names) in &summaries {
            write_text(out, file, report, names)?;
        }
        if !single {
            writeln!(out, "{} files, {failed} with errors", files.len())?;
        }
    }
    out.flush()?;
    Ok(if failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

fn write_text(
    out: &mut impl Write,
    file: &Path,
    report: &ContactReport,
    names: &[String],
) -> std::io::Result<()> {
    writeln!(out, "{}", file.display())?;
    writeln!(
        out,
        "  height {:.3}, ground at {:.3} (file units)",
        report.height, report.ground
    )?;
    for (foot, name) in report.feet.iter().zip(names) {
        let share = if report.height > 0.0 {
            100.0 * foot.sliding / report.height
        } else {
            0.0
        };
        writeln!(
            out,
            "  {name}: {} contacts over {} frames, sliding {:.3} units/s ({share:.2}% of the height per second)",
            foot.spans.len(),
            foot.contact_frames(),
            foot.sliding,
        )?;
        if !foot.spans.is_empty() {
            let spans: Vec<String> = foot
                .spans
                .iter()
                .map(|span| format!("{}..{}", span.start, span.end))
                .collect();
            writeln!(out, "    frames {}", spans.join(", "))?;
        }
    }
    Ok(())
}

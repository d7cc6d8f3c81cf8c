//! `bvh-studio contacts`: the frames each foot rests on and how much it slides then, for
//! files or every `.bvh` below a folder, as text or JSON.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::files::{read_each, write_heading};
use std::process::ExitCode;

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
    read_each(inputs, |file| contacts_of(file, feet))?.write(
        out,
        json,
        |file, (report, names)| FileContacts {
            file,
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
        },
        |out, file, (report, names)| write_text(out, file, report, names),
    )
}

fn write_text(
    out: &mut impl Write,
    file: &Path,
    report: &ContactReport,
    names: &[String],
) -> std::io::Result<()> {
    write_heading(out, file, report.height, report.ground)?;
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

//! `bvh-studio contacts`: the frames each foot rests on and how much it slides then, for
//! files or every `.bvh` below a folder, as text or JSON.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::files::{read_each, write_heading};
use std::process::ExitCode;

use crate::motion::contacts::{
    ContactReport, ContactSettings, FootContacts, FootPhase, FootPoints, find_foot_contacts,
    find_foot_points, name_feet,
};
use crate::motion::{PositionChannels, guess_up_axis};

/// One file's contacts, as `--json` writes them.
#[derive(Debug, serde::Serialize)]
struct FileContacts {
    #[serde(skip_serializing_if = "Option::is_none")]
    file: Option<String>,
    feet: Vec<FootSummary>,
    height: f32,
}

/// A foot: its heel point's contacts, and its toe point's (`null` without a toe point).
#[derive(Debug, serde::Serialize)]
struct FootSummary {
    joint: String,
    /// `[start, end)` frame ranges.
    contacts: Vec<[usize; 2]>,
    /// Mean speed across the floor over the contact frames, in file units per second.
    sliding: f32,
    toe: Option<PointSummary>,
    /// The whole foot's contacts (heel or toe down), each in its phases.
    steps: Vec<StepSummary>,
}

/// One contact of a whole foot: its frames, and its phases (`heel`, `flat`, `toe`) in order.
#[derive(Debug, serde::Serialize)]
struct StepSummary {
    frames: [usize; 2],
    phases: Vec<(&'static str, [usize; 2])>,
}

/// `foot`'s steps as `--json` writes them.
fn steps_of(foot: &FootContacts) -> Vec<StepSummary> {
    foot.phases()
        .into_iter()
        .map(|step| StepSummary {
            frames: [step.frames.start, step.frames.end],
            phases: step
                .phases
                .iter()
                .map(|(phase, frames)| {
                    let name = match phase {
                        FootPhase::Heel => "heel",
                        FootPhase::Flat => "flat",
                        FootPhase::Toe => "toe",
                    };
                    (name, [frames.start, frames.end])
                })
                .collect(),
        })
        .collect()
}

/// A foot's toe point.
#[derive(Debug, serde::Serialize)]
struct PointSummary {
    joint: String,
    /// `[start, end)` frame ranges.
    contacts: Vec<[usize; 2]>,
    /// Mean speed across the floor over the contact frames, in file units per second.
    sliding: f32,
}

/// Spans as `[start, end)` pairs.
fn pairs(spans: &[std::ops::Range<usize>]) -> Vec<[usize; 2]> {
    spans.iter().map(|span| [span.start, span.end]).collect()
}

/// One file's report and the names of every joint it names (heels and toes).
type Named = (ContactReport, Vec<String>);

/// The contacts of one file, or its `FILE: error: ...`.
fn contacts_of(path: &Path, feet: &[String]) -> Result<Named, String> {
    let loaded = crate::bvh::read_file(path).map_err(|error| error.to_string())?;
    let clip = &loaded.clip;
    let skeleton = &clip.skeleton;
    let points: Vec<FootPoints> = if feet.is_empty() {
        find_foot_points(skeleton)
    } else {
        name_feet(skeleton, feet).map_err(|error| format!("{}: error: {error}", path.display()))?
    };
    if points.is_empty() {
        return Err(format!(
            "{}: error: no joint is named like a foot or a toe; name them with --feet",
            path.display()
        ));
    }
    let up = guess_up_axis(clip, PositionChannels::Replace).up;
    let report = find_foot_contacts(clip, &points, up, &ContactSettings::default());
    // Names by joint, for the joints the report names only.
    let mut names = Vec::new();
    for foot in &report.feet {
        names.push(skeleton.joint(foot.joint).name.clone());
        if let Some(toe) = &foot.toe {
            names.push(skeleton.joint(toe.joint).name.clone());
        }
    }
    Ok((report, names))
}

/// Each foot of `report` with its heel's name and its toe's, from `names` (in the order
/// [`contacts_of`] made them).
fn named_feet<'a>(
    report: &'a ContactReport,
    names: &'a [String],
) -> impl Iterator<Item = (&'a FootContacts, &'a str, Option<&'a str>)> {
    let mut names = names.iter().map(String::as_str);
    report.feet.iter().map(move |foot| {
        let heel = names.next().unwrap_or_default();
        let toe = foot.toe.as_ref().and_then(|_| names.next());
        (foot, heel, toe)
    })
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
            feet: named_feet(report, names)
                .map(|(foot, name, toe_name)| FootSummary {
                    joint: name.to_owned(),
                    contacts: pairs(&foot.spans),
                    sliding: foot.sliding,
                    toe: foot.toe.as_ref().map(|toe| PointSummary {
                        joint: toe_name.unwrap_or_default().to_owned(),
                        contacts: pairs(&toe.spans),
                        sliding: toe.sliding,
                    }),
                    steps: steps_of(foot),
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
    for (foot, name, toe_name) in named_feet(report, names) {
        write_point(out, name, &foot.spans, foot.sliding, report.height, "  ")?;
        if let (Some(toe), Some(toe_name)) = (&foot.toe, toe_name) {
            write_point(
                out,
                &format!("toe {toe_name}"),
                &toe.spans,
                toe.sliding,
                report.height,
                "    ",
            )?;
        }
    }
    Ok(())
}

/// One point's line and its frames, indented by `indent`.
fn write_point(
    out: &mut impl Write,
    name: &str,
    spans: &[std::ops::Range<usize>],
    sliding: f32,
    height: f32,
    indent: &str,
) -> std::io::Result<()> {
    let share = if height > 0.0 {
        100.0 * sliding / height
    } else {
        0.0
    };
    let frames: usize = spans.iter().map(|span| span.len()).sum();
    writeln!(
        out,
        "{indent}{name}: {} contacts over {frames} frames, sliding {sliding:.3} units/s ({share:.2}% of the height per second)",
        spans.len(),
    )?;
    if !spans.is_empty() {
        let spans: Vec<String> = spans
            .iter()
            .map(|span| format!("{}..{}", span.start, span.end))
            .collect();
        writeln!(out, "{indent}  frames {}", spans.join(", "))?;
    }
    Ok(())
}

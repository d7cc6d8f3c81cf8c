//! `bvh-studio cleanup`: locks a file's feet where they rest, through the same document and
//! faithful writer as the editor, and says how much each foot slid before and after.

use std::io::Write;
use std::path::Path;

use crate::bvh::{self, FrameOrigin};
use crate::edit::Document;
use crate::edit::cleanup::{CleanupSettings, feet_to_lock, lock_feet};
use crate::motion::{JointId, PositionChannels, guess_up_axis};

/// What `cleanup` is asked to do.
#[derive(Clone, Debug, PartialEq)]
pub struct CleanupRequest {
    /// Pin every foot contact.
    pub lock_feet: bool,
    /// The feet, by name; none: every joint named like a foot or an ankle.
    pub feet: Vec<String>,
    /// Frames a pin blends in and out over.
    pub blend_frames: usize,
}

/// Runs `cleanup`: reads `input`, locks its feet, saves `output`, and reports per foot.
pub fn run(
    input: &Path,
    output: &Path,
    request: &CleanupRequest,
    out: &mut impl Write,
) -> anyhow::Result<()> {
    let fail =
        |message: String| crate::cli::InputError(format!("{}: error: {message}", input.display()));
    if !request.lock_feet {
        return Err(fail("nothing to do: give --lock-feet".to_owned()).into());
    }
    let loaded = crate::cli::load(input)?;
    crate::cli::print_warnings(input, &loaded.warnings);
    let skeleton = &loaded.clip.skeleton;
    let feet: Vec<JointId> = if request.feet.is_empty() {
        feet_to_lock(skeleton)
    } else {
        request
            .feet
            .iter()
            .map(|name| {
                skeleton
                    .find(name)
                    .ok_or_else(|| fail(format!("there is no joint named `{name}`")))
            })
            .collect::<Result<_, _>>()?
    };
    if feet.is_empty() {
        return Err(fail(
            "no joint is named like a foot or an ankle; name them with --feet".to_owned(),
        )
        .into());
    }
    let up = guess_up_axis(&loaded.clip, PositionChannels::Replace).up;
    let mut document = Document::new(loaded.clip.clone());
    let settings = CleanupSettings {
        blend_frames: request.blend_frames,
        ..CleanupSettings::default()
    };
    let report =
        lock_feet(&mut document, &feet, up, &settings).map_err(|error| fail(error.to_string()))?;
    let bytes = bvh::write_bvh(
        &document.baked_clip(),
        Some(&loaded.source),
        FrameOrigin::Same,
    );
    bvh::save_atomically(output, &bytes).map_err(|error| {
        crate::cli::InputError(format!(
            "{}: error: cannot write the file: {error}",
            output.display()
        ))
    })?;
    let share = |speed: f32| {
        if report.height > 0.0 {
            100.0 * speed / report.height
        } else {
            0.0
        }
    };
    for foot in &report.feet {
        writeln!(
            out,
            "{}: {} contacts, sliding {:.3} -> {:.3} units/s ({:.2}% -> {:.2}% of the height per second)",
            skeleton.joint(foot.joint).name,
            foot.contacts,
            foot.sliding_before,
            foot.sliding_after,
            share(foot.sliding_before),
            share(foot.sliding_after),
        )?;
    }
    out.flush()?;
    Ok(())
}

//! `bvh-studio new`: writes a new character from a template in its rest pose, as the editor
//! makes one (the same document), ready for `bvh-studio edit` or the editor.

use std::path::Path;

use clap::ValueEnum;

use crate::bvh::{self, FrameOrigin};
use crate::edit::{Document, Template, Timing};

/// The templates the command line offers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TemplateArg {
    /// The demo's humanoid: 21 joints and 5 End Sites, centimetres, standing on the floor.
    Humanoid,
    /// A root and four segments in a straight line up, with an End Site at the top.
    Chain,
}

impl From<TemplateArg> for Template {
    fn from(template: TemplateArg) -> Template {
        match template {
            TemplateArg::Humanoid => Template::Humanoid,
            TemplateArg::Chain => Template::Chain,
        }
    }
}

/// The BVH text of a new character: `frames` frames (at least one) at `fps` frames per
/// second (positive and finite), written in the clean standard layout.
pub fn new_character_bytes(
    template: TemplateArg,
    frames: usize,
    fps: f64,
) -> Result<Vec<u8>, String> {
    if frames == 0 {
        return Err("--frames must be at least 1".to_owned());
    }
    if !(fps.is_finite() && fps > 0.0) {
        return Err(format!("--fps must be a positive number, not {fps}"));
    }
    let timing = Timing {
        frame_count: frames,
        frame_time_secs: 1.0 / fps,
    };
    let document =
        Document::new_character(template.into(), timing).map_err(|error| error.to_string())?;
    Ok(bvh::write_bvh(
        &document.baked_clip(),
        None,
        FrameOrigin::New,
    ))
}

/// Runs `new`: builds the character and saves `output`.
pub fn run(template: TemplateArg, frames: usize, fps: f64, output: &Path) -> anyhow::Result<()> {
    let report =
        |message: String| crate::cli::InputError(format!("{}: error: {message}", output.display()));
    let bytes = new_character_bytes(template, frames, fps).map_err(report)?;
    bvh::save_atomically(output, &bytes)
        .map_err(|error| report(format!("cannot write the file: {error}")))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_character_reads_back_as_its_template() {
        let bytes = new_character_bytes(TemplateArg::Chain, 3, 25.0).expect("valid");
        let loaded = bvh::read_bvh(bytes).expect("reads");
        assert!(loaded.warnings.is_empty());
        assert_eq!(loaded.clip.skeleton, Template::Chain.skeleton());
        assert_eq!(loaded.clip.motion.frame_count(), 3);
        assert_eq!(loaded.clip.motion.frame_time_secs(), 0.04);
        assert!(new_character_bytes(TemplateArg::Chain, 0, 25.0).is_err());
        for fps in [0.0, -30.0, f64::NAN, f64::INFINITY] {
            assert!(new_character_bytes(TemplateArg::Humanoid, 10, fps).is_err());
        }
        let too_many = new_character_bytes(TemplateArg::Humanoid, usize::MAX, 30.0);
        assert!(too_many.is_err_and(|message| message.contains("more than")));
    }
}

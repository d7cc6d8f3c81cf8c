//! `bvh-studio edit`: applies keys to a file exactly as the editor does (the same document
//! and commands) and saves it through the faithful writer.

use std::path::Path;
use std::str::FromStr;

use crate::bvh::{self, FrameOrigin, LoadedBvh};
use crate::edit::{Document, EditCommand, Falloff, Interpolation};
use crate::motion::Channel;

/// One `--key JOINT.CHANNEL@FRAME=VALUE`.
#[derive(Clone, Debug, PartialEq)]
pub struct KeySpec {
    /// The joint's name (it may hold dots, colons and spaces).
    pub joint: String,
    /// The channel.
    pub channel: Channel,
    /// The frame.
    pub frame: usize,
    /// The channel's value there (degrees or file units).
    pub value: f32,
}

impl FromStr for KeySpec {
    type Err = String;

    fn from_str(text: &str) -> Result<KeySpec, String> {
        let form =
            || format!("`{text}` is not JOINT.CHANNEL@FRAME=VALUE (e.g. Hips.Yrotation@10=45)");
        let (target, value) = text.rsplit_once('=').ok_or_else(form)?;
        let (joint_channel, frame) = target.rsplit_once('@').ok_or_else(form)?;
        let (joint, channel) = joint_channel.rsplit_once('.').ok_or_else(form)?;
        let channel = Channel::from_bvh_name(channel.trim())
            .ok_or_else(|| format!("`{channel}` is not a channel (Xposition ... Zrotation)"))?;
        let frame = frame
            .trim()
            .parse::<usize>()
            .map_err(|_| format!("`{frame}` is not a frame number"))?;
        let value = value
            .trim()
            .parse::<f32>()
            .ok()
            .filter(|value| value.is_finite())
            .ok_or_else(|| format!("`{value}` is not a finite number"))?;
        if joint.is_empty() {
            return Err(form());
        }
        Ok(KeySpec {
            joint: joint.to_owned(),
            channel,
            frame,
            value,
        })
    }
}

/// `--falloff N` frames or `--falloff hold`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FalloffArg(pub Falloff);

impl FromStr for FalloffArg {
    type Err = String;

    fn from_str(text: &str) -> Result<FalloffArg, String> {
        if text.eq_ignore_ascii_case("hold") {
            return Ok(FalloffArg(Falloff::Hold));
        }
        text.parse::<usize>()
            .map(|frames| FalloffArg(Falloff::Frames(frames)))
            .map_err(|_| format!("`{text}` is not a number of frames or `hold`"))
    }
}

/// The saved text of `loaded` with `keys` applied as one edit.
pub fn edited_bytes(
    loaded: &LoadedBvh,
    keys: &[KeySpec],
    falloff: Falloff,
    interpolation: Interpolation,
) -> Result<Vec<u8>, String> {
    let skeleton = &loaded.clip.skeleton;
    let mut commands = vec![EditCommand::SetFalloff(falloff)];
    for key in keys {
        let joint = skeleton
            .find(&key.joint)
            .ok_or_else(|| format!("there is no joint named `{}`", key.joint))?;
        let channel = skeleton.channel_index(joint, key.channel).ok_or_else(|| {
            format!(
                "joint `{}` has no {} channel",
                key.joint,
                key.channel.bvh_name()
            )
        })?;
        commands.push(EditCommand::SetKey {
            channel,
            frame: key.frame,
            value: key.value,
            interpolation,
        });
    }
    let mut document = Document::new(loaded.clip.clone());
    document
        .apply(EditCommand::Batch(commands))
        .map_err(|error| error.to_string())?;
    Ok(bvh::write_bvh(
        &document.baked_clip(),
        Some(&loaded.source),
        FrameOrigin::Same,
    ))
}

/// Runs `edit`: reads `input`, applies the keys, saves `output`.
pub fn run(
    input: &Path,
    output: &Path,
    keys: &[KeySpec],
    falloff: Falloff,
    interpolation: Interpolation,
) -> anyhow::Result<()> {
    let loaded = crate::cli::load(input)?;
    crate::cli::print_warnings(input, &loaded.warnings);
    let bytes = edited_bytes(&loaded, keys, falloff, interpolation).map_err(|message| {
        crate::cli::InputError(format!("{}: error: {message}", input.display()))
    })?;
    bvh::save_atomically(output, &bytes).map_err(|error| {
        crate::cli::InputError(format!(
            "{}: error: cannot write the file: {error}",
            output.display()
        ))
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_specs_read_from_the_right_so_names_may_hold_dots() {
        let key: KeySpec = "mixamorig:Left.Arm.Zrotation@12=-7.5"
            .parse()
            .expect("valid");
        assert_eq!(
            key,
            KeySpec {
                joint: "mixamorig:Left.Arm".to_owned(),
                channel: Channel::RotationZ,
                frame: 12,
                value: -7.5
            }
        );
        assert!("Hips.Yrotation@10".parse::<KeySpec>().is_err());
        assert!("Hips.Wrotation@10=1".parse::<KeySpec>().is_err());
        assert!("Hips.Yrotation@x=1".parse::<KeySpec>().is_err());
        assert!("Hips.Yrotation@1=nan".parse::<KeySpec>().is_err());
        assert_eq!("hold".parse::<FalloffArg>(), Ok(FalloffArg(Falloff::Hold)));
        assert_eq!(
            "8".parse::<FalloffArg>(),
            Ok(FalloffArg(Falloff::Frames(8)))
        );
        assert!("soon".parse::<FalloffArg>().is_err());
    }
}

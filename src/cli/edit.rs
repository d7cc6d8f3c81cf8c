//! `bvh-studio edit`: applies keys, reaches solved by inverse kinematics and pins to a file
//! exactly as the editor does (the same document and commands) and saves it through the
//! faithful writer.

use std::path::Path;
use std::str::FromStr;

use crate::bvh::{self, FrameOrigin, LoadedBvh};
use crate::cli::frames::FrameSelection;
use crate::edit::ik::{EndOrientation, IkGoal};
use crate::edit::{Document, EditCommand, Falloff, Interpolation, Pin};
use crate::motion::{Channel, ForwardKinematics, JointId, Pose, PositionChannels, Skeleton};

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

/// One `--reach JOINT@FRAME=X,Y,Z`: the joint should be at the world point X, Y, Z (file
/// units and axes) at the frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ReachSpec {
    /// The joint's name (it may hold dots, colons, spaces and `@`).
    pub joint: String,
    /// The frame.
    pub frame: usize,
    /// The world point.
    pub target: glam::Vec3,
}

impl FromStr for ReachSpec {
    type Err = String;

    fn from_str(text: &str) -> Result<ReachSpec, String> {
        let form = || format!("`{text}` is not JOINT@FRAME=X,Y,Z (e.g. LeftFoot@40=12,0,30)");
        let (joint_frame, point) = text.rsplit_once('=').ok_or_else(form)?;
        let (joint, frame) = joint_frame.rsplit_once('@').ok_or_else(form)?;
        let frame = frame
            .trim()
            .parse::<usize>()
            .map_err(|_| format!("`{frame}` is not a frame number"))?;
        let coordinates: Vec<f32> = point
            .split(',')
            .map(|value| {
                value
                    .trim()
                    .parse::<f32>()
                    .ok()
                    .filter(|value| value.is_finite())
                    .ok_or_else(|| format!("`{value}` is not a finite number"))
            })
            .collect::<Result<_, _>>()?;
        let [x, y, z] = coordinates[..] else {
            return Err(form());
        };
        if joint.is_empty() {
            return Err(form());
        }
        Ok(ReachSpec {
            joint: joint.to_owned(),
            frame,
            target: glam::Vec3::new(x, y, z),
        })
    }
}

/// One `--pin JOINT@FRAMES`: the joint held where it is on the first of the frames
/// (`40..60`, `40..=59`, `40..`), by the chain above it.
#[derive(Clone, Debug, PartialEq)]
pub struct PinSpec {
    /// The joint's name (it may hold dots, colons, spaces and `@`).
    pub joint: String,
    /// The frames it is held over.
    pub frames: FrameSelection,
}

impl FromStr for PinSpec {
    type Err = String;

    fn from_str(text: &str) -> Result<PinSpec, String> {
        let form = || format!("`{text}` is not JOINT@FIRST..END (e.g. LeftFoot@40..60)");
        let (joint, frames) = text.rsplit_once('@').ok_or_else(form)?;
        let frames: FrameSelection = frames.parse()?;
        if joint.is_empty() || !matches!(frames, FrameSelection::Range { .. }) {
            return Err(form());
        }
        Ok(PinSpec {
            joint: joint.to_owned(),
            frames,
        })
    }
}

/// What `edit` does to a file: keys, then reaches, then pins, then how they blend.
#[derive(Clone, Debug, PartialEq)]
pub struct EditRequest {
    /// Keys set as given.
    pub keys: Vec<KeySpec>,
    /// Joints to bring to points, each keying the chain above it.
    pub reaches: Vec<ReachSpec>,
    /// Joints to hold where they are over frames.
    pub pins: Vec<PinSpec>,
    /// Bones above each reaching or pinned joint that turn (fewer where the chain would
    /// reach the root without `chain_includes_root`).
    pub chain_bones: usize,
    /// Whether the chain may turn the root.
    pub chain_includes_root: bool,
    /// Frames a pin eases in and out over.
    pub pin_blend_frames: usize,
    /// How a change fades back to the capture: over a time, over frames, or held.
    pub falloff: Falloff,
    /// How a change blends from one key to the next.
    pub interpolation: Interpolation,
}

/// `--falloff 0.2s` (seconds), `--falloff 12` (frames) or `--falloff hold`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FalloffArg(pub Falloff);

impl FromStr for FalloffArg {
    type Err = String;

    fn from_str(text: &str) -> Result<FalloffArg, String> {
        let text = text.trim();
        if text.eq_ignore_ascii_case("hold") {
            return Ok(FalloffArg(Falloff::Hold));
        }
        if let Some(secs) = text.strip_suffix(['s', 'S']) {
            return secs
                .trim()
                .parse::<f64>()
                .ok()
                .map(Falloff::Seconds)
                .filter(|falloff| falloff.is_valid())
                .map(FalloffArg)
                .ok_or_else(|| {
                    format!(
                        "`{text}` is not a time from 0s to {}s",
                        crate::edit::keys::MAX_FALLOFF_SECS
                    )
                });
        }
        text.parse::<usize>()
            .map(|frames| FalloffArg(Falloff::Frames(frames)))
            .map_err(|_| {
                format!(
                    "`{text}` is not a time (`0.2s`), a whole number of frames (`12`) or `hold`"
                )
            })
    }
}

/// The saved text of `loaded` with the request's keys and reaches applied, with the warnings
/// to print (a reach out of range is keyed as near as the chain gets, and said).
pub fn edited_bytes(
    loaded: &LoadedBvh,
    request: &EditRequest,
) -> Result<(Vec<u8>, Vec<String>), String> {
    let EditRequest {
        keys,
        falloff,
        interpolation,
        ..
    } = request;
    let (falloff, interpolation) = (*falloff, *interpolation);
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
    let mut warnings = Vec::new();
    for reach in &request.reaches {
        if let Some(warning) = apply_reach(&mut document, reach, request)? {
            warnings.push(warning);
        }
    }
    for pin in &request.pins {
        apply_pin(&mut document, pin, request)?;
    }
    let bytes = bvh::write_bvh(
        &document.baked_clip(),
        Some(&loaded.source),
        FrameOrigin::Same,
    );
    Ok((bytes, warnings))
}

/// How far, as a share of the chain's length, a reach may miss before `edit` says so.
const REACH_TOLERANCE: f32 = 1e-4;

/// Keys the chain above the reach's joint at its frame so that the joint is at the target,
/// in the document as edited so far; a warning when the target is out of reach.
fn apply_reach(
    document: &mut Document,
    reach: &ReachSpec,
    request: &EditRequest,
) -> Result<Option<String>, String> {
    let skeleton = document.skeleton().clone();
    let joint = skeleton
        .find(&reach.joint)
        .ok_or_else(|| format!("there is no joint named `{}`", reach.joint))?;
    if reach.frame >= document.frame_count() {
        return Err(format!(
            "frame {} is past the last frame, {}",
            reach.frame,
            document.frame_count().saturating_sub(1)
        ));
    }
    let mut row = Vec::new();
    document.evaluated_row(reach.frame, &mut row);
    let mut pose = Pose::default();
    ForwardKinematics::new(&skeleton, PositionChannels::Replace).evaluate_row(&row, &mut pose);
    let goal = IkGoal {
        end: joint,
        bones: chain_bones(&skeleton, joint, &reach.joint, request)?,
        target: reach.target,
        pole: None,
        end_orientation: EndOrientation::Keep,
    };
    let solution = crate::edit::ik::solve(&skeleton, &pose, &row, &goal)
        .map_err(|error| format!("`{}`: {error}", reach.joint))?;
    let commands = solution
        .values
        .iter()
        .map(|&(channel, value)| EditCommand::SetKey {
            channel,
            frame: reach.frame,
            value,
            interpolation: request.interpolation,
        })
        .collect();
    document
        .apply(EditCommand::Batch(commands))
        .map_err(|error| error.to_string())?;
    let chain_length = solution.chain_length;
    let miss = solution.miss(reach.target);
    Ok(
        (miss > REACH_TOLERANCE * chain_length.max(f32::MIN_POSITIVE)).then(|| {
            format!(
                "`{}` at frame {} stays {miss:.4} units from the target, out of the chain's reach; \
             it points at it",
                reach.joint, reach.frame
            )
        }),
    )
}

/// The bones of the request's chain above `joint` (called `name`) that turn: the chain asked
/// for, stopping below the root unless it is included, or why there is none.
fn chain_bones(
    skeleton: &Skeleton,
    joint: JointId,
    name: &str,
    request: &EditRequest,
) -> Result<usize, String> {
    let above = skeleton.ancestors(joint).take(request.chain_bones).count();
    if above < request.chain_bones {
        let error = crate::edit::ik::IkError::ChainTooLong {
            bones: request.chain_bones,
            above,
        };
        return Err(format!("`{name}`: {error}"));
    }
    match crate::edit::ik::chain_bones(
        skeleton,
        joint,
        request.chain_bones,
        request.chain_includes_root,
    ) {
        0 => Err(format!(
            "`{name}` has only the root above it; --chain-root lets the chain turn the root"
        )),
        bones => Ok(bones),
    }
}

/// Pins the joint where it is, in the document as edited so far, on the first of its frames.
fn apply_pin(document: &mut Document, pin: &PinSpec, request: &EditRequest) -> Result<(), String> {
    let joint = document
        .skeleton()
        .find(&pin.joint)
        .ok_or_else(|| format!("there is no joint named `{}`", pin.joint))?;
    let bones = chain_bones(document.skeleton(), joint, &pin.joint, request)?;
    let frames = match pin.frames {
        FrameSelection::Range { .. } => pin.frames.range(document.frame_count())?,
        FrameSelection::List(_) => return Err(format!("`{}` needs a range of frames", pin.joint)),
    };
    if frames.is_empty() {
        return Err(format!(
            "the pin of `{}` holds no frame of the {} there are",
            pin.joint,
            document.frame_count()
        ));
    }
    let mut kinematics = ForwardKinematics::new(document.skeleton(), PositionChannels::Replace);
    let mut pose = Pose::default();
    let mut row = Vec::new();
    document.evaluate_frame_with_row(frames.start, &mut kinematics, &mut pose, &mut row);
    let target = pose.world_from_joint[joint.index()].translation.into();
    let index = document.pins().len();
    document
        .apply(EditCommand::SetPin {
            index,
            pin: Pin {
                joint,
                bones,
                frames,
                blend_in_frames: request.pin_blend_frames,
                blend_out_frames: request.pin_blend_frames,
                target,
            },
        })
        .map_err(|error| format!("`{}`: {error}", pin.joint))
}

/// Runs `edit`: reads `input`, applies the keys, reaches and pins, saves `output`.
pub fn run(input: &Path, output: &Path, request: &EditRequest) -> anyhow::Result<()> {
    let loaded = crate::cli::load(input)?;
    crate::cli::print_warnings(input, &loaded.warnings);
    let (bytes, warnings) = edited_bytes(&loaded, request).map_err(|message| {
        crate::cli::InputError(format!("{}: error: {message}", input.display()))
    })?;
    for warning in warnings {
        eprintln!("{}: warning: {warning}", input.display());
    }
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
    }

    #[test]
    fn falloffs_are_a_time_in_seconds_a_number_of_frames_or_hold() {
        let parsed = |text: &str| text.parse::<FalloffArg>().map(|falloff| falloff.0);
        assert_eq!(parsed("hold"), Ok(Falloff::Hold));
        assert_eq!(parsed("Hold"), Ok(Falloff::Hold));
        assert_eq!(parsed("8"), Ok(Falloff::Frames(8)));
        assert_eq!(parsed("0"), Ok(Falloff::Frames(0)));
        assert_eq!(parsed("0.2s"), Ok(Falloff::Seconds(0.2)));
        assert_eq!(parsed("1S"), Ok(Falloff::Seconds(1.0)));
        assert_eq!(parsed("0.5 s"), Ok(Falloff::Seconds(0.5)));
        assert_eq!(parsed("0s"), Ok(Falloff::Seconds(0.0)));
        for refused in [
            "soon", "", "0.2", "-3", "s", "-0.1s", "nans", "infs", "4000s", "2ms",
        ] {
            assert!(parsed(refused).is_err(), "{refused}");
        }
        assert_eq!(
            parsed("0.2"),
            Err(
                "`0.2` is not a time (`0.2s`), a whole number of frames (`12`) or `hold`"
                    .to_owned()
            )
        );
        assert_eq!(
            parsed("-1s"),
            Err("`-1s` is not a time from 0s to 3600s".to_owned())
        );
    }

    #[test]
    fn reach_specs_read_from_the_right_and_need_three_finite_numbers() {
        let reach: ReachSpec = "Beta:Left@Foot@12=1.5, -2,3e1".parse().expect("valid");
        assert_eq!(
            reach,
            ReachSpec {
                joint: "Beta:Left@Foot".to_owned(),
                frame: 12,
                target: glam::Vec3::new(1.5, -2.0, 30.0)
            }
        );
        assert!("Foot@12=1,2".parse::<ReachSpec>().is_err());
        assert!("Foot@12=1,2,3,4".parse::<ReachSpec>().is_err());
        assert!("Foot@12=1,nan,3".parse::<ReachSpec>().is_err());
        assert!("Foot@x=1,2,3".parse::<ReachSpec>().is_err());
        assert!("@1=1,2,3".parse::<ReachSpec>().is_err());
    }
}

//! `bvh-studio render`: draws files (or the demo clip) headless to a PNG, or to a numbered
//! image sequence, through the same renderer as the window.

use std::path::PathBuf;
use std::str::FromStr;

use anyhow::Context;

use crate::cli::{FrameSelection, InputError, load};
use crate::motion::{Clip, ForwardKinematics, Pose, PositionChannels, Sampling, guess_up_axis};
use crate::render::{HeadlessRenderer, Picture};
use crate::scene::{
    Bounds, Character, ClipFigure, DrawOptions, OrbitCamera, SceneView, UpAxis, character_color,
    clip_figure, framed_clip_bounds,
};

/// A picture size `WIDTHxHEIGHT`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PictureSize {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl FromStr for PictureSize {
    type Err = String;

    fn from_str(text: &str) -> Result<PictureSize, String> {
        let (width, height) = text
            .split_once(['x', 'X'])
            .ok_or_else(|| format!("`{text}` is not a size like 1280x720"))?;
        let parse = |part: &str| {
            part.trim()
                .parse::<u32>()
                .ok()
                .filter(|&pixels| (1..=16384).contains(&pixels))
                .ok_or_else(|| format!("`{part}` is not a width or height from 1 to 16384"))
        };
        Ok(PictureSize {
            width: parse(width)?,
            height: parse(height)?,
        })
    }
}

/// A camera `AZIMUTH,ELEVATION,DISTANCE` (degrees, degrees, file units) around the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraPlacement {
    /// Degrees around the vertical axis; 0 looks from +Z towards -Z.
    pub azimuth_degrees: f32,
    /// Degrees above the horizon.
    pub elevation_degrees: f32,
    /// Distance from the scene's centre, in file units.
    pub distance: f32,
}

impl FromStr for CameraPlacement {
    type Err = String;

    fn from_str(text: &str) -> Result<CameraPlacement, String> {
        let parts: Vec<&str> = text.split(',').collect();
        let numbers: Vec<f32> = parts
            .iter()
            .map(|part| part.trim().parse::<f32>().ok().filter(|n| n.is_finite()))
            .collect::<Option<_>>()
            .filter(|numbers: &Vec<f32>| numbers.len() == 3)
            .ok_or_else(|| format!("`{text}` is not AZIMUTH,ELEVATION,DISTANCE"))?;
        if numbers[2] <= 0.0 {
            return Err("the camera distance must be positive".to_owned());
        }
        Ok(CameraPlacement {
            azimuth_degrees: numbers[0],
            elevation_degrees: numbers[1],
            distance: numbers[2],
        })
    }
}

/// What to render.
pub struct RenderRequest {
    /// Files to draw as characters; none draws the demo clip.
    pub files: Vec<PathBuf>,
    /// Frame of the first file to draw.
    pub frame: Option<usize>,
    /// Time in seconds to draw.
    pub time_secs: Option<f64>,
    /// Frames to draw as an image sequence into the output folder.
    pub frames: Option<FrameSelection>,
    /// Picture size.
    pub size: PictureSize,
    /// Camera placement; framed automatically when absent.
    pub camera: Option<CameraPlacement>,
    /// The PNG to write, or the folder of the sequence.
    pub output: PathBuf,
    /// What to draw of each character (the selection is resolved by name).
    pub options: DrawOptions,
    /// A joint of the first character to highlight.
    pub selected_joint: Option<String>,
    /// The up axis every file is drawn with (Z-up files are turned to stand Y up); `None`
    /// uses each file's guessed up axis, as the viewer does.
    pub up_override: Option<UpAxis>,
}

/// A loaded character and its per-frame state.
struct Loaded {
    clip: Clip,
    kinematics: ForwardKinematics,
    pose: Pose,
    figure: ClipFigure,
    up: UpAxis,
}

/// Runs `render`.
pub fn run(request: &RenderRequest) -> anyhow::Result<()> {
    let mut characters: Vec<Loaded> = Vec::new();
    if request.files.is_empty() {
        characters.push(prepare(crate::demo::demo_clip(), request.up_override));
    }
    for file in &request.files {
        let loaded = load(file)?;
        for warning in &loaded.warnings {
            eprintln!("{}:{warning}", file.display());
        }
        characters.push(prepare(loaded.clip, request.up_override));
    }
    let mut draw_options = request.options;
    if let Some(name) = &request.selected_joint {
        let joint = characters[0].clip.skeleton.find(name).ok_or_else(|| {
            InputError(format!(
                "error: the first character has no joint named `{name}`"
            ))
        })?;
        draw_options.selected = Some((0, joint));
    }
    let bounds = characters
        .iter()
        .map(|character| {
            framed_clip_bounds(
                &character.clip,
                PositionChannels::Replace,
                character.up,
                &character.figure,
            )
        })
        .fold(Bounds::empty(), Bounds::union);
    let aspect = request.size.width as f32 / request.size.height as f32;
    let mut camera = OrbitCamera::framing(&bounds, aspect, UpAxis::Y);
    if let Some(placement) = request.camera {
        camera.azimuth_degrees = placement.azimuth_degrees;
        camera.elevation_degrees = placement.elevation_degrees;
        camera.distance = placement.distance;
    }
    let frame_time_secs = characters[0].clip.motion.frame_time_secs();
    // The timeline spans the longest clip, counted in the first clip's frames.
    let frame_count = characters
        .iter()
        .map(|character| (character.clip.motion.duration_secs() / frame_time_secs).round() as usize)
        .max()
        .unwrap_or(0);
    let options = crate::cli::device::context_options()?;
    let mut renderer = HeadlessRenderer::new(&options, request.size.width, request.size.height)
        .context("cannot start the renderer")?;
    // The pictures to draw: (time in seconds, file to write).
    let jobs: Vec<(f64, PathBuf)> = match &request.frames {
        Some(selection) => {
            std::fs::create_dir_all(&request.output).map_err(|error| {
                InputError(format!(
                    "{}: error: cannot create the folder: {error}",
                    request.output.display()
                ))
            })?;
            selection
                .frames(frame_count)
                .map_err(|message| InputError(format!("error: {message}")))?
                .into_iter()
                .map(|frame| {
                    let path = request.output.join(format!("frame_{frame:05}.png"));
                    (frame as f64 * frame_time_secs, path)
                })
                .collect()
        }
        None => {
            let time_secs = request
                .time_secs
                .unwrap_or(request.frame.unwrap_or(0) as f64 * frame_time_secs);
            vec![(time_secs, request.output.clone())]
        }
    };
    let view_at = |job: usize| {
        for character in &mut characters {
            character.kinematics.evaluate_time(
                &character.clip.motion,
                jobs[job].0,
                Sampling::Linear,
                &mut character.pose,
            );
            if character.up != UpAxis::Y {
                character
                    .pose
                    .transform_world(&character.up.display_from_file());
            }
        }
        let drawn: Vec<Character<'_>> = characters
            .iter()
            .enumerate()
            .map(|(index, character)| Character {
                skeleton: &character.clip.skeleton,
                pose: &character.pose,
                height: character.figure.height,
                color: character_color(index),
                links: &character.figure.links,
                joint_colors: None,
            })
            .collect();
        SceneView::new(&camera, aspect, &bounds, &drawn, &draw_options)
    };
    let write = |job: usize, picture: Picture| -> anyhow::Result<()> {
        let path = &jobs[job].1;
        picture.write_png(path).map_err(|error| {
            InputError(format!(
                "{}: error: cannot write the picture: {error}",
                path.display()
            ))
        })?;
        Ok(())
    };
    renderer.render_sequence(jobs.len(), view_at, write)?;
    crate::render::validation_failure(renderer.validation_messages())?;
    Ok(())
}

/// A character ready to draw, shown with `up_override` or its guessed up axis.
fn prepare(clip: Clip, up_override: Option<UpAxis>) -> Loaded {
    let kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
    let figure = clip_figure(&clip, PositionChannels::Replace);
    let up = up_override.unwrap_or_else(|| guess_up_axis(&clip, PositionChannels::Replace).up);
    Loaded {
        clip,
        kinematics,
        pose: Pose::default(),
        figure,
        up,
    }
}

//! `bvh-studio render`: draws files (or the demo clip) headless, as the window's session shows
//! them (trails, ghosts and a comparison's colours included), to a PNG, a numbered image
//! sequence, an animated GIF at the motion's own timing, or a video through `ffmpeg`.

use std::path::PathBuf;
use std::str::FromStr;

use anyhow::Context;

use crate::cli::{FrameSelection, InputError, load};
use crate::render::{HeadlessRenderer, MAX_GIF_FPS, Picture, gif_fps_for};
use crate::scene::trails::{GhostSettings, GhostSpan, TrailJoints, TrailSettings};
use crate::scene::{DrawOptions, UpAxis};
use crate::session::compare::{CompareChoice, CompareWith};
use crate::session::{
    CameraCommand, DisplayCommand, NewCharacter, PlaybackCommand, SelectionCommand, Session,
};
use crate::viewer::export::{Animation, AnimationFormat, write_animation};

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
    /// Frames to draw: as an image sequence into the output folder, or as the frames of a GIF
    /// or video (all of them when absent).
    pub frames: Option<FrameSelection>,
    /// Picture size.
    pub size: PictureSize,
    /// Camera placement; framed as the window frames it when absent.
    pub camera: Option<CameraPlacement>,
    /// The PNG, the folder of the sequence, or the `.gif` or `.mp4` to write.
    pub output: PathBuf,
    /// What to draw of each character (the selection is resolved by name).
    pub options: DrawOptions,
    /// A joint of the first character to highlight.
    pub selected_joint: Option<String>,
    /// The up axis every file is drawn with (Z-up files are turned to stand Y up); `None`
    /// uses each file's guessed up axis, as the viewer does.
    pub up_override: Option<UpAxis>,
    /// Frames a second of a GIF or video; by default the clip's own (a GIF at most
    /// [`MAX_GIF_FPS`]).
    pub fps: Option<f64>,
    /// Trails of these joints (by name; none named: both hands and feet).
    pub trail: Option<Vec<String>>,
    /// This many ghosts before and after each frame.
    pub ghosts: Option<usize>,
    /// Colour the first two characters' limbs by how far apart they are (with one file, the
    /// file against itself).
    pub compare: bool,
}

/// What the pictures become.
enum Sink {
    /// One PNG.
    Png(PathBuf),
    /// `frame_NNNNN.png` in a folder.
    Sequence(PathBuf),
    /// An animated GIF.
    Gif(PathBuf),
    /// A video through `ffmpeg`.
    Video(PathBuf),
}

impl Sink {
    fn for_request(request: &RenderRequest) -> Sink {
        let extension = request
            .output
            .extension()
            .and_then(|extension| extension.to_str())
            .map(str::to_ascii_lowercase);
        match extension.as_deref() {
            Some("gif") => Sink::Gif(request.output.clone()),
            Some("mp4" | "mov" | "mkv" | "webm") => Sink::Video(request.output.clone()),
            _ if request.frames.is_some() => Sink::Sequence(request.output.clone()),
            _ => Sink::Png(request.output.clone()),
        }
    }
}

/// The characters of `request` on stage in a session, drawn as asked.
fn session_for(request: &RenderRequest) -> anyhow::Result<Session> {
    let mut characters = Vec::new();
    if request.files.is_empty() {
        characters.push(NewCharacter::without_file("demo", crate::demo::demo_clip()));
    }
    for file in &request.files {
        let loaded = load(file)?;
        for warning in &loaded.warnings {
            eprintln!("{}:{warning}", file.display());
        }
        let name = file.file_name().map_or_else(
            || file.display().to_string(),
            |name| name.to_string_lossy().into_owned(),
        );
        let mut character = NewCharacter::without_file(name, loaded.clip);
        character.path = Some(file.clone());
        characters.push(character);
    }
    let aspect = request.size.width as f32 / request.size.height as f32;
    let mut session = Session::new(characters, aspect);
    let options = request.options;
    for command in [
        DisplayCommand::SetFigure(options.figure),
        DisplayCommand::SetShowJoints(options.joints),
        DisplayCommand::SetShowEndSites(options.end_sites),
        DisplayCommand::SetShowAxes(options.axes),
        DisplayCommand::SetUpOverride(request.up_override),
    ] {
        session.apply(command);
    }
    if let Some(name) = &request.selected_joint {
        if session.characters()[0].document.find_joint(name).is_none() {
            return Err(InputError(format!(
                "error: the first character has no joint named `{name}`"
            ))
            .into());
        }
        session.apply(SelectionCommand::SelectJointNamed {
            character: 0,
            name: name.clone(),
        });
    }
    if let Some(names) = &request.trail {
        for name in names {
            if !session
                .characters()
                .iter()
                .any(|character| character.document.find_joint(name).is_some())
            {
                return Err(
                    InputError(format!("error: no file has a joint named `{name}`")).into(),
                );
            }
        }
        session.apply(DisplayCommand::SetTrailNames(names.clone()));
        session.apply(DisplayCommand::SetTrails(TrailSettings {
            shown: true,
            joints: if names.is_empty() {
                TrailJoints::HandsAndFeet
            } else {
                TrailJoints::Named
            },
            frames_each_side: Some(
                (TRAIL_SECS / session.frame_time_secs()).round().max(1.0) as usize
            ),
        }));
    }
    if let Some(count) = request.ghosts {
        session.apply(DisplayCommand::SetGhosts(GhostSettings {
            shown: count > 0,
            span: GhostSpan::Around {
                count,
                spacing: (GHOST_SPACING_SECS / session.frame_time_secs())
                    .round()
                    .max(1.0) as usize,
            },
        }));
    }
    if request.compare {
        session.apply(DisplayCommand::SetComparison(Some(CompareChoice {
            a: 0,
            b: if session.characters().len() > 1 {
                CompareWith::Character(1)
            } else {
                CompareWith::AsLoaded
            },
            align_roots: false,
        })));
    }
    if let Some(placement) = request.camera {
        let camera = session.camera().camera();
        session.apply(CameraCommand::Orbit {
            azimuth_degrees: placement.azimuth_degrees - camera.azimuth_degrees,
            elevation_degrees: placement.elevation_degrees - camera.elevation_degrees,
        });
        session.apply(CameraCommand::Zoom(
            placement.distance / camera.distance.max(f32::MIN_POSITIVE),
        ));
    }
    Ok(session)
}

/// How long a trail reaches either side of the frame drawn, in seconds.
const TRAIL_SECS: f64 = 0.5;
/// Time between ghosts, in seconds.
const GHOST_SPACING_SECS: f64 = 0.2;

/// Runs `render`: the files on stage as the window shows them, drawn headless.
pub fn run(request: &RenderRequest) -> anyhow::Result<()> {
    let mut session = session_for(request)?;
    let sink = Sink::for_request(request);
    let frame_time_secs = session.frame_time_secs();
    let frame_count = session.clock().frame_count();
    let frames = |selection: &Option<FrameSelection>| -> anyhow::Result<Vec<usize>> {
        let selection = selection.clone().unwrap_or(FrameSelection::Range {
            start: 0,
            end: None,
        });
        selection
            .frames(frame_count)
            .map_err(|message| InputError(format!("error: {message}")).into())
    };
    // The times to draw, in seconds.
    let times: Vec<f64> = match &sink {
        Sink::Png(_) => vec![
            request
                .time_secs
                .unwrap_or(request.frame.unwrap_or(0) as f64 * frame_time_secs),
        ],
        Sink::Sequence(_) => frames(&request.frames)?
            .into_iter()
            .map(|frame| frame as f64 * frame_time_secs)
            .collect(),
        Sink::Gif(_) | Sink::Video(_) => {
            if matches!(request.frames, Some(FrameSelection::List(_))) {
                return Err(InputError(
                    "error: a GIF or video takes a range of frames (`--frames 0..300`), not a list"
                        .to_owned(),
                )
                .into());
            }
            let frames = frames(&request.frames)?;
            let (Some(&first), Some(&last)) = (frames.first(), frames.last()) else {
                return Err(InputError("error: no frames to draw".to_owned()).into());
            };
            let clip_fps = 1.0 / frame_time_secs;
            let fps = match (request.fps, &sink) {
                (Some(fps), _) if !(fps.is_finite() && fps > 0.0 && fps <= 1000.0) => {
                    return Err(InputError(format!(
                        "error: --fps takes a rate above 0 and at most 1000, not {fps}"
                    ))
                    .into());
                }
                (Some(fps), Sink::Gif(_)) => fps.min(MAX_GIF_FPS),
                (Some(fps), _) => fps,
                (None, Sink::Gif(_)) => gif_fps_for(clip_fps),
                (None, _) => clip_fps,
            };
            crate::viewer::export::animation_times(
                first as f64 * frame_time_secs,
                last as f64 * frame_time_secs,
                fps,
                MAX_ANIMATION_FRAMES,
            )
        }
    };
    if let Sink::Sequence(folder) = &sink {
        std::fs::create_dir_all(folder).map_err(|error| {
            InputError(format!(
                "{}: error: cannot create the folder: {error}",
                folder.display()
            ))
        })?;
    }
    let options = crate::cli::device::context_options()?;
    let mut renderer = HeadlessRenderer::new(&options, request.size.width, request.size.height)
        .context("cannot start the renderer")?;
    let aspect = request.size.width as f32 / request.size.height as f32;
    let view_at = |job: usize| {
        session.apply(PlaybackCommand::SeekTime(times[job]));
        session.update_poses();
        session.scene_view(aspect)
    };
    let cannot_write = |path: &std::path::Path, error: &dyn std::fmt::Display| {
        InputError(format!(
            "{}: error: cannot write the picture: {error}",
            path.display()
        ))
    };
    match &sink {
        Sink::Png(path) => {
            renderer.render_sequence(times.len(), view_at, |_, picture: Picture| {
                picture
                    .write_png(path)
                    .map_err(|error| anyhow::Error::from(cannot_write(path, &error)))
            })?;
        }
        Sink::Sequence(folder) => {
            renderer.render_sequence(times.len(), view_at, |job, picture: Picture| {
                let frame = (times[job] / frame_time_secs).round() as usize;
                let path = folder.join(format!("frame_{frame:05}.png"));
                picture
                    .write_png(&path)
                    .map_err(|error| anyhow::Error::from(cannot_write(&path, &error)))
            })?;
        }
        Sink::Gif(path) | Sink::Video(path) => {
            let animation = Animation {
                path: path.clone(),
                format: if matches!(sink, Sink::Gif(_)) {
                    AnimationFormat::Gif
                } else {
                    AnimationFormat::Video
                },
                size: (request.size.width, request.size.height),
                fps: if times.len() > 1 {
                    1.0 / (times[1] - times[0])
                } else {
                    1.0 / frame_time_secs
                },
                times_secs: times,
            };
            write_animation(&mut session, &mut renderer, &animation, |_| true)
                .map_err(|error| InputError(format!("{}: error: {error}", path.display())))?;
        }
    }
    crate::render::validation_failure(renderer.validation_messages())?;
    Ok(())
}

/// The most frames a GIF or video is drawn with.
const MAX_ANIMATION_FRAMES: usize = 100_000;

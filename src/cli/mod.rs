//! The command line: `info`, `check`, `positions`, `convert`, `edit`, `new` and `render` over
//! the same library the program uses. Errors in the input print as `FILE:LINE:COL: error: MESSAGE` and exit 1;
//! bad usage exits 2 (clap's convention).

#![forbid(unsafe_code)]

mod analyze;
mod cleanup;
mod contacts;
mod device;
mod diff;
mod edit;
mod files;
mod filter;
mod frames;
mod new;
mod render;
mod simplify;

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::builder::TypedValueParser;
use clap::{Parser, Subcommand, ValueEnum};
use rayon::prelude::*;

use crate::bvh::{self, FrameOrigin, LoadedBvh, Warning};
use crate::motion::{Clip, ForwardKinematics, Pose, PositionChannels, operations};
use crate::scene::{DrawOptions, FigureStyle, UpAxis};

pub use cleanup::{CleanupRequest, run as run_cleanup};
pub use frames::FrameSelection;

/// bvh-studio: open, play, edit and save BVH motion capture.
#[derive(Debug, Parser)]
#[command(
    name = "bvh-studio",
    version,
    about,
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// BVH files to open (with no file, the built-in demo clip).
    files: Vec<PathBuf>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Summarise a file: skeleton, channels, frames, timing, warnings.
    Info {
        /// The BVH file.
        file: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Compare two takes: joints matched by name (exporter namespaces such as `mixamorig:`
    /// aside), per joint the mean and largest world position error over the frames both
    /// cover (on the clock in seconds when their frame rates differ) and the frame of the
    /// largest, in A's file units (B's converted when its unit guess differs).
    Diff {
        /// The first take (its units and frames are the ones reported).
        a: PathBuf,
        /// The second take.
        b: PathBuf,
        /// Write JSON: `{"joints": [{"joint", "mean", "max", "frame"}], "matched",
        /// "only_in_a", "only_in_b", "mean", "max", "frames", "frame_stride",
        /// "b_units_in_a"}`.
        #[arg(long)]
        json: bool,
        /// Move B so that its root is where A's is at frame 0 before comparing.
        #[arg(long)]
        align_root: bool,
    },
    /// Load files and report their warnings and errors; exit 1 if any has an error.
    Check {
        /// The BVH files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// World positions of every joint (End Sites excluded), in file units and axes.
    Positions {
        /// The BVH file.
        file: PathBuf,
        /// Frames: a list `0,10,20` or a range `0..100` (end excluded), `0..=99`, `10..`.
        #[arg(long, default_value = "..")]
        frames: FrameSelection,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Csv)]
        format: Format,
        /// Whether position channels replace or add to the joint's OFFSET.
        #[arg(long, value_enum, default_value_t = PositionMode::Replace)]
        position_channels: PositionMode,
    },
    /// Foot contacts: the frames each foot (and toe) rests on the ground, and how much it
    /// slides then; files, or every `.bvh` below a folder.
    Contacts {
        /// BVH files or folders.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// The joints to look at, by name (`LeftFoot,RightFoot`); by default every joint
        /// named like a foot, an ankle or a toe.
        #[arg(long, value_delimiter = ',')]
        feet: Vec<String>,
        /// Write JSON: `{"feet": [{"joint", "contacts": [[START, END], ...], "sliding"}],
        /// "height"}` (END excluded, sliding in file units per second); a list of those,
        /// each with its "file", for several files.
        #[arg(long)]
        json: bool,
    },
    /// Where a capture needs cleaning: per joint its Euler flips (a rotation channel jumping
    /// more than 180 degrees in a frame) and its jitter (the mean squared second difference of
    /// its world position over the character's height squared), the worst listed first, and
    /// the clip's ground level and height; files, or every `.bvh` below a folder.
    Analyze {
        /// BVH files or folders.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Write JSON: `{"joints": [{"joint", "flips", "jitter"}], "ground", "height"}` (in
        /// skeleton order, ground and height in file units); a list of those, each with its
        /// "file", for several files.
        #[arg(long)]
        json: bool,
    },
    /// Filter curves: the Euler filter (rotation curves made continuous, every pose kept)
    /// and zero-phase low-pass smoothing, on chosen joints over a frame range, saved through
    /// the faithful writer so that channels and frames outside keep their text; a folder is
    /// filtered file by file on all cores.
    Filter {
        /// The BVH file to read, or a folder: every `.bvh` below it.
        input: PathBuf,
        /// Where to write (it may be the input); for a folder, the folder to write into (not
        /// the input folder nor inside it), each file at its place there.
        #[arg(short, long)]
        output: PathBuf,
        /// Make rotation curves continuous: no jump over 180 degrees, the same poses.
        #[arg(long)]
        euler: bool,
        /// Smooth with a zero-phase Butterworth low-pass at HZ (8 when no value is given,
        /// kept below the clip's Nyquist rate), rotations on continuous curves.
        #[arg(long, value_name = "HZ", num_args = 0..=1, default_missing_value = "8", conflicts_with = "gaussian")]
        butterworth: Option<f64>,
        /// The Butterworth's order.
        #[arg(long, value_enum, default_value_t = PolesArg::Two, requires = "butterworth")]
        order: PolesArg,
        /// Smooth with a Gaussian of SIGMA frames (at most 100), rotations on continuous
        /// curves.
        #[arg(long, value_name = "SIGMA")]
        gaussian: Option<f64>,
        /// The curves reached.
        #[command(flatten)]
        selection: filter::CurveSelection,
    },
    /// Simplify curves to keys: chosen joints' channels over a frame range turned into the
    /// fewest curve keys within a tolerance (to edit the move through them), saved through
    /// the faithful writer so that channels and frames outside keep their text; a folder is
    /// simplified file by file on all cores.
    Simplify {
        /// The BVH file to read, or a folder: every `.bvh` below it.
        input: PathBuf,
        /// Where to write (it may be the input); for a folder, the folder to write into (not
        /// the input folder nor inside it), each file at its place there.
        #[arg(short, long)]
        output: PathBuf,
        /// The largest difference left on a rotation channel, in degrees.
        #[arg(long, value_name = "DEGREES", default_value_t = crate::edit::simplify::DEFAULT_TOLERANCE_DEGREES)]
        tolerance: f32,
        /// The largest difference left on a position channel, in file units; by default a
        /// fifth of a percent of the character's height.
        #[arg(long, value_name = "UNITS")]
        position_tolerance: Option<f32>,
        /// The curves reached.
        #[command(flatten)]
        selection: filter::CurveSelection,
    },
    /// Clean up foot sliding: every contact of each foot pinned where it rests by leg
    /// inverse kinematics (the root left alone unless --fix-ground needs it), saved through
    /// the faithful writer; a folder is cleaned file by file on all cores.
    Cleanup {
        /// The BVH file to read, or a folder: every `.bvh` below it.
        input: PathBuf,
        /// Where to write (it may be the input); for a folder, the folder to write into (not
        /// the input folder nor inside it), each file at its place there.
        #[arg(short, long)]
        output: PathBuf,
        /// Pin every foot contact.
        #[arg(long)]
        lock_feet: bool,
        /// The feet, by name (`LeftFoot,RightFoot`); by default every joint named like a foot
        /// or an ankle.
        #[arg(long, value_delimiter = ',')]
        feet: Vec<String>,
        /// Frames each pin blends in before its contact and out after it (at most 1000).
        #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(0..=crate::edit::MAX_BLEND_FRAMES as i64))]
        blend: u32,
        /// After pinning, lift feet and toes out of the floor by the legs, raising the root
        /// where a leg cannot reach.
        #[arg(long)]
        fix_ground: bool,
    },
    /// Rewrite a file through the editor's writer; with no option the output is identical.
    Convert {
        /// The BVH file to read.
        input: PathBuf,
        /// Where to write: a `.bvh` file (convert writes BVH text and nothing else).
        #[arg(short, long, value_parser = clap::builder::PathBufValueParser::new().try_map(bvh_output))]
        output: PathBuf,
        /// Multiply every length (offsets and position channels) by this factor.
        #[arg(long)]
        scale: Option<f64>,
        /// Keep only these frames: `A..B` (end excluded) or `A..=B`.
        #[arg(long)]
        trim: Option<FrameSelection>,
        /// Resample to this many frames per second.
        #[arg(long)]
        fps: Option<f64>,
    },
    /// Set keys on a file's channels exactly as the editor does, and save it.
    Edit {
        /// The BVH file to read.
        input: PathBuf,
        /// Where to write (it may be the input).
        #[arg(short, long)]
        output: PathBuf,
        /// A key: `JOINT.CHANNEL@FRAME=VALUE`, e.g. `LeftArm.Zrotation@120=35` (degrees for
        /// rotations, file units for positions). Repeat for more keys.
        #[arg(
            long = "key",
            required_unless_present_any = ["reaches", "pins"],
            allow_hyphen_values = true
        )]
        keys: Vec<edit::KeySpec>,
        /// Bring a joint to a world point: `JOINT@FRAME=X,Y,Z` (file units and axes), keying
        /// the chain above it (see --chain) by inverse kinematics; the joint keeps its world
        /// orientation. Repeat for more; they apply after the keys, in order.
        #[arg(long = "reach", allow_hyphen_values = true)]
        reaches: Vec<edit::ReachSpec>,
        /// Hold a joint where it is on the first frame over frames: `JOINT@FIRST..END`
        /// (`LeftFoot@40..60`, `40..=59`, `40..`), turning the chain above it (see --chain)
        /// with eased blends (see --pin-blend). Repeat for more; they apply after the reaches.
        #[arg(long = "pin")]
        pins: Vec<edit::PinSpec>,
        /// Frames each pin eases in before its first frame and out after its last (at most
        /// 1000).
        #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(0..=crate::edit::MAX_BLEND_FRAMES as i64))]
        pin_blend: u32,
        /// Bones above each reaching or pinned joint that turn: 2 for a limb (solved exactly),
        /// more for spines, tails and chains. The chain stops at the joint below the root (a
        /// knee's 2 bones turn its thigh, not the hips) unless --chain-root.
        #[arg(long = "chain", default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=crate::edit::ik::MAX_CHAIN_BONES as i64))]
        chain: u32,
        /// Let the chain turn the root too (the hips: the whole body swings with it).
        #[arg(long)]
        chain_root: bool,
        /// How a change fades back to the capture before the first and after the last key of
        /// a channel: over a time (`0.2s`, the frames it covers at the file's frame rate),
        /// over a number of frames (`12`), or `hold` to keep it.
        #[arg(long, default_value = "0.2s", allow_hyphen_values = true)]
        falloff: edit::FalloffArg,
        /// How a change blends from one key to the next.
        #[arg(long, value_enum, default_value_t = InterpolationArg::Smooth)]
        interpolation: InterpolationArg,
    },
    /// Write a new character from a template, in its rest pose, ready for `edit` or the
    /// editor.
    New {
        /// The skeleton to start from.
        #[arg(long, value_enum)]
        template: new::TemplateArg,
        /// Number of frames (at least 1).
        #[arg(long, default_value_t = crate::edit::templates::DEFAULT_FRAME_COUNT)]
        frames: usize,
        /// Frames per second (a positive number).
        #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
        fps: f64,
        /// Where to write.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Render files (or the demo clip) headless, as the output's extension says: one picture
    /// to a `.png`, frames to a numbered sequence of PNGs in a folder (`--frames`), an
    /// animated `.gif`, or a video (`.mp4`, `.mov`, `.mkv` or `.webm`) through ffmpeg.
    Render {
        /// BVH files, one character each (none: the demo clip).
        files: Vec<PathBuf>,
        /// Frame of the first file to draw (default 0).
        #[arg(long, conflicts_with_all = ["time", "frames"])]
        frame: Option<usize>,
        /// Time in seconds to draw.
        #[arg(long, conflicts_with = "frames")]
        time: Option<f64>,
        /// Frames to draw, e.g. `0..300`: as `frame_NNNNN.png` into the output folder, or as a
        /// range the `.gif` or video plays (all of them by default).
        #[arg(long)]
        frames: Option<FrameSelection>,
        /// Picture size.
        #[arg(long, default_value = "1280x720")]
        size: render::PictureSize,
        /// Camera as AZIMUTH,ELEVATION,DISTANCE (degrees, degrees, file units).
        #[arg(long, allow_hyphen_values = true)]
        camera: Option<render::CameraPlacement>,
        /// What to write, by its extension: a `.png` picture; with `--frames`, a folder for the
        /// numbered sequence (`frame_00000.png`, `frame_00001.png`...); an animated `.gif`; or
        /// a video, `.mp4`, `.mov`, `.mkv` or `.webm`, written by ffmpeg (which must be
        /// installed).
        #[arg(short, long)]
        output: PathBuf,
        /// How characters are drawn.
        #[arg(long, value_enum, default_value_t = Style::Boxes)]
        style: Style,
        /// Draw spheres at the joints.
        #[arg(long)]
        joints: bool,
        /// Draw each joint's local axes (x red, y green, z blue).
        #[arg(long)]
        axes: bool,
        /// Leave out the bones to End Sites.
        #[arg(long = "no-end-sites", action = clap::ArgAction::SetFalse)]
        end_sites: bool,
        /// Highlight this joint of the first character.
        #[arg(long, value_name = "JOINT")]
        select: Option<String>,
        /// The files' up axis, overriding the guess `info` reports for each file: z turns
        /// Z-up files (some 3ds Max and robotics exports) upright.
        #[arg(long, value_enum)]
        up: Option<Up>,
        /// Frames a second of a `.gif` or video (by default the clip's own; a GIF plays at
        /// most 50).
        #[arg(long)]
        fps: Option<f64>,
        /// Draw the motion trails of these joints (`LeftHand,RightFoot`; with no names, both
        /// hands and feet) over half a second either side of each frame.
        #[arg(long, value_name = "JOINT,...", num_args = 0..=1, default_missing_value = "", value_delimiter = ',')]
        trail: Option<Vec<String>>,
        /// Draw N ghosts before and after each frame, a fifth of a second apart.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(0..=8))]
        ghosts: Option<u32>,
        /// Colour the limbs of the first two files by how far apart their joints are (one
        /// file: against itself).
        #[arg(long)]
        compare: bool,
    },
}

/// A Butterworth's order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum PolesArg {
    /// Two poles.
    #[value(name = "2")]
    Two,
    /// Four poles.
    #[value(name = "4")]
    Four,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Up {
    Y,
    Z,
}

/// How a change blends between keys.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum InterpolationArg {
    /// At a constant rate.
    Linear,
    /// Easing in and out (smoothstep).
    Smooth,
    /// A cubic through the keys' values, in place of the capture between them.
    Curve,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Style {
    /// A shaded box along every bone.
    Boxes,
    /// Spheres at the joints with thin sticks between them.
    Stick,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Format {
    Csv,
    Json,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum PositionMode {
    Replace,
    Add,
}

impl From<PositionMode> for PositionChannels {
    fn from(mode: PositionMode) -> PositionChannels {
        match mode {
            PositionMode::Replace => PositionChannels::Replace,
            PositionMode::Add => PositionChannels::Add,
        }
    }
}

/// A failure already reported to the user in the `FILE:LINE:COL: error:` form.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub(crate) String);

/// Saves the document baked, through the faithful writer over `source` (the text it was read
/// from), atomically at `output`; the error as `FILE: error: ...`.
fn save_document(
    document: &crate::edit::Document,
    source: &bvh::SourceText,
    output: &Path,
) -> Result<(), String> {
    let bytes = bvh::write_bvh(&document.baked_clip(), Some(source), FrameOrigin::Same);
    bvh::save_atomically(output, &bytes).map_err(|error| {
        format!(
            "{}: error: cannot write the file: {error}",
            output.display()
        )
    })
}

/// Parses the command line and runs it.
pub fn run() -> ExitCode {
    let cli = Cli::parse();
    match execute(cli) {
        Ok(code) => code,
        Err(error) => {
            let closed_pipe = error
                .downcast_ref::<std::io::Error>()
                .is_some_and(|error| error.kind() == std::io::ErrorKind::BrokenPipe);
            if closed_pipe {
                // The reader of our output (`| head`) has seen enough.
                return ExitCode::SUCCESS;
            }
            if error.downcast_ref::<InputError>().is_some() {
                eprintln!("{error}");
            } else {
                eprintln!("error: {error:#}");
            }
            ExitCode::from(1)
        }
    }
}

fn execute(cli: Cli) -> anyhow::Result<ExitCode> {
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    match cli.command {
        None => {
            drop(out);
            let context = device::context_options()?;
            crate::viewer::run(crate::viewer::ViewerOptions {
                files: cli.files,
                validation: context.validation,
                preferred_device: context.preferred_device,
                simulate_device_loss_after_frames: device::number_from_environment(
                    "BVH_STUDIO_SIMULATE_DEVICE_LOSS",
                ),
                fail_at_step: context.fail_at_step,
                simulate_frame_failure_after_frames: device::number_from_environment(
                    "BVH_STUDIO_SIMULATE_FRAME_FAILURE",
                ),
            })?;
            return Ok(ExitCode::SUCCESS);
        }
        Some(Command::Info { file, json }) => {
            let loaded = load(&file)?;
            let mut summary = summarise(&loaded.clip, &loaded.warnings);
            // As written, unless the reader replaced a bad value.
            if let Some(written) = loaded.source.frame_time_text()
                && written.parse::<f64>().ok() == Some(loaded.clip.motion.frame_time_secs())
            {
                summary.frame_time_text = written.to_owned();
            }
            if json {
                serde_json::to_writer_pretty(&mut out, &summary)?;
                writeln!(out)?;
            } else {
                writeln!(out, "{}", file.display())?;
                write_summary(&mut out, &summary)?;
                print_warnings(&file, &loaded.warnings);
            }
        }
        Some(Command::Filter {
            input,
            output,
            euler,
            butterworth,
            order,
            gaussian,
            selection,
        }) => {
            use crate::edit::filters::{ButterworthOrder, MAX_GAUSSIAN_SIGMA_FRAMES, Smoothing};
            let smoothing = match (butterworth, gaussian) {
                (Some(cutoff_hz), _) if !(cutoff_hz.is_finite() && cutoff_hz > 0.0) => {
                    return Err(InputError(format!(
                        "error: --butterworth takes a cutoff above 0 Hz, not {cutoff_hz}"
                    ))
                    .into());
                }
                (Some(cutoff_hz), _) => Some(Smoothing::Butterworth {
                    cutoff_hz,
                    order: match order {
                        PolesArg::Two => ButterworthOrder::Two,
                        PolesArg::Four => ButterworthOrder::Four,
                    },
                }),
                (None, Some(sigma_frames))
                    if !(sigma_frames > 0.0 && sigma_frames <= MAX_GAUSSIAN_SIGMA_FRAMES) =>
                {
                    return Err(InputError(format!(
                        "error: --gaussian takes a sigma above 0 and at most {MAX_GAUSSIAN_SIGMA_FRAMES} frames, not {sigma_frames}"
                    ))
                    .into());
                }
                (None, Some(sigma_frames)) => Some(Smoothing::Gaussian { sigma_frames }),
                (None, None) => None,
            };
            return filter::run(
                &input,
                &output,
                &filter::FilterRequest {
                    settings: crate::edit::filters::FilterSettings {
                        euler,
                        smoothing,
                        channels: selection.channels,
                    },
                    selection,
                },
                &mut out,
            );
        }
        Some(Command::Simplify {
            input,
            output,
            tolerance,
            position_tolerance,
            selection,
        }) => {
            return simplify::run(
                &input,
                &output,
                &simplify::SimplifyRequest {
                    degrees: tolerance,
                    units: position_tolerance,
                    selection,
                },
                &mut out,
            );
        }
        Some(Command::Cleanup {
            input,
            output,
            lock_feet,
            feet,
            blend,
            fix_ground,
        }) => {
            return cleanup::run(
                &input,
                &output,
                &cleanup::CleanupRequest {
                    lock_feet,
                    feet,
                    blend_frames: blend as usize,
                    fix_ground,
                },
                &mut out,
            );
        }
        Some(Command::Contacts { files, feet, json }) => {
            return contacts::run(&files, &feet, json, &mut out);
        }
        Some(Command::Analyze { files, json }) => {
            return analyze::run(&files, json, &mut out);
        }
        Some(Command::Diff {
            a,
            b,
            json,
            align_root,
        }) => {
            return diff::run(&a, &b, json, align_root, &mut out);
        }
        Some(Command::Check { files }) => {
            let results: Vec<Result<Vec<Warning>, String>> = files
                .par_iter()
                .map(|file| match bvh::read_file(file) {
                    Ok(loaded) => Ok(loaded.warnings),
                    Err(error) => Err(error.to_string()),
                })
                .collect();
            let mut failed = 0;
            // Every file's errors and warnings first, in the order given (standard error is
            // unbuffered), then the summary.
            for (file, result) in files.iter().zip(results) {
                match result {
                    Ok(warnings) => print_warnings(file, &warnings),
                    Err(error) => {
                        failed += 1;
                        eprintln!("{error}");
                    }
                }
            }
            writeln!(out, "{} files checked, {failed} with errors", files.len())?;
            out.flush()?;
            return Ok(if failed > 0 {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            });
        }
        Some(Command::Positions {
            file,
            frames,
            format,
            position_channels,
        }) => {
            let loaded = load(&file)?;
            print_warnings(&file, &loaded.warnings);
            let frame_list = frames
                .frames(loaded.clip.motion.frame_count())
                .map_err(|message| InputError(format!("{}: error: {message}", file.display())))?;
            write_positions(
                &mut out,
                &loaded.clip,
                &frame_list,
                format,
                position_channels.into(),
            )?;
        }
        Some(Command::Convert {
            input,
            output,
            scale,
            trim,
            fps,
        }) => {
            let loaded = load(&input)?;
            print_warnings(&input, &loaded.warnings);
            let bytes = convert(&loaded, scale, trim, fps)
                .map_err(|message| InputError(format!("{}: error: {message}", input.display())))?;
            bvh::save_atomically(&output, &bytes).map_err(|error| {
                InputError(format!(
                    "{}: error: cannot write the file: {error}",
                    output.display()
                ))
            })?;
        }
        Some(Command::Edit {
            input,
            output,
            keys,
            reaches,
            pins,
            pin_blend,
            chain,
            chain_root,
            falloff,
            interpolation,
        }) => edit::run(
            &input,
            &output,
            &edit::EditRequest {
                keys,
                reaches,
                pins,
                chain_bones: chain as usize,
                chain_includes_root: chain_root,
                pin_blend_frames: pin_blend as usize,
                falloff: falloff.0,
                interpolation: match interpolation {
                    InterpolationArg::Linear => crate::edit::Interpolation::Linear,
                    InterpolationArg::Smooth => crate::edit::Interpolation::Smooth,
                    InterpolationArg::Curve => crate::edit::Interpolation::Curve,
                },
            },
        )?,
        Some(Command::New {
            template,
            frames,
            fps,
            output,
        }) => new::run(template, frames, fps, &output)?,
        Some(Command::Render {
            files,
            frame,
            time,
            frames,
            size,
            camera,
            output,
            style,
            joints,
            axes,
            end_sites,
            select,
            up,
            fps,
            trail,
            ghosts,
            compare,
        }) => render::run(&render::RenderRequest {
            files,
            frame,
            time_secs: time,
            frames,
            size,
            camera,
            output,
            options: DrawOptions {
                figure: match style {
                    Style::Boxes => FigureStyle::Boxes,
                    Style::Stick => FigureStyle::Stick,
                },
                joints,
                end_sites,
                axes,
                selected: None,
            },
            selected_joint: select,
            up_override: up.map(|up| match up {
                Up::Y => UpAxis::Y,
                Up::Z => UpAxis::Z,
            }),
            fps,
            trail: trail.map(|names| names.into_iter().filter(|name| !name.is_empty()).collect()),
            ghosts: ghosts.map(|count| count as usize),
            compare,
        })?,
    }
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}

pub(crate) fn load(path: &Path) -> anyhow::Result<LoadedBvh> {
    bvh::read_file(path).map_err(|error| InputError(error.to_string()).into())
}

pub(crate) fn print_warnings(path: &Path, warnings: &[Warning]) {
    for warning in warnings {
        eprintln!("{}:{warning}", path.display());
    }
}

/// `convert -o`'s path, when it names a `.bvh` file (in any case): BVH text is all `convert`
/// writes, so another extension is refused before anything is read or written.
fn bvh_output(path: PathBuf) -> Result<PathBuf, String> {
    match path.extension() {
        Some(extension) if extension.eq_ignore_ascii_case("bvh") => Ok(path),
        Some(extension) => Err(format!(
            "convert writes BVH text, to a .bvh file; it does not write .{}",
            extension.to_string_lossy()
        )),
        None => {
            Err("convert writes BVH text, to a .bvh file; name the output with .bvh".to_owned())
        }
    }
}

/// Most channel values `convert --fps` may create (1 GiB of `f32`).
const MAX_RESAMPLED_VALUES: f64 = (1u64 << 28) as f64;

/// Applies `convert`'s options and writes the result through the faithful writer.
fn convert(
    loaded: &LoadedBvh,
    scale: Option<f64>,
    trim: Option<FrameSelection>,
    fps: Option<f64>,
) -> Result<Vec<u8>, String> {
    let mut clip = loaded.clip.clone();
    let mut origin = FrameOrigin::Same;
    if let Some(trim) = trim {
        let range = trim.range(clip.motion.frame_count())?;
        origin = FrameOrigin::From(range.start);
        clip = operations::trim(&clip, range);
    }
    if let Some(fps) = fps {
        if !(fps.is_finite() && fps > 0.0) {
            return Err(format!("--fps must be a positive number, not {fps}"));
        }
        let frames = operations::resampled_frame_count(&clip.motion, 1.0 / fps);
        if frames * clip.motion.channel_count() as f64 > MAX_RESAMPLED_VALUES {
            return Err(format!(
                "resampling to {fps} frames per second would make {frames} frames; that is too many"
            ));
        }
        clip = operations::resample(&clip, 1.0 / fps).map_err(|error| error.to_string())?;
        origin = FrameOrigin::New;
    }
    if let Some(scale) = scale {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(format!("--scale must be a positive number, not {scale}"));
        }
        clip = operations::scale(&clip, scale).map_err(|error| error.to_string())?;
    }
    Ok(bvh::write_bvh(&clip, Some(&loaded.source), origin))
}

/// What `info` reports.
#[derive(Debug, serde::Serialize)]
struct Summary {
    roots: usize,
    root_names: Vec<String>,
    joints: usize,
    end_sites: usize,
    channels: usize,
    frames: usize,
    frame_time: f64,
    /// The Frame Time as the file wrote it (or as the shortest text of the value).
    frame_time_text: String,
    fps: f64,
    /// The rate as people say it: `60 fps` for 0.016667.
    frame_rate_text: String,
    duration: f64,
    rotation_orders: Vec<(String, usize)>,
    height: f32,
    /// The guessed up axis, `"y"` or `"z"`.
    up: &'static str,
    /// What the guess went by: `legs`, `head`, `path` or `default`.
    up_reason: &'static str,
    #[serde(skip)]
    up_description: &'static str,
    names: Vec<String>,
    warnings: Vec<WarningSummary>,
}

#[derive(Debug, serde::Serialize)]
struct WarningSummary {
    line: u32,
    column: u32,
    message: String,
}

fn summarise(clip: &Clip, warnings: &[Warning]) -> Summary {
    let skeleton = &clip.skeleton;
    let up_guess = crate::motion::guess_up_axis(clip, PositionChannels::Replace);
    let mut rotation_orders: Vec<(String, usize)> = Vec::new();
    for id in skeleton.ids().filter(|&id| !skeleton.joint(id).is_end_site) {
        let order = skeleton.rotation_order(id);
        if order.is_empty() {
            continue;
        }
        match rotation_orders
            .iter_mut()
            .find(|(known, _)| *known == order)
        {
            Some((_, count)) => *count += 1,
            None => rotation_orders.push((order, 1)),
        }
    }
    rotation_orders.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    let joints: Vec<&crate::motion::Joint> = skeleton
        .joints()
        .iter()
        .filter(|joint| !joint.is_end_site)
        .collect();
    Summary {
        roots: skeleton.roots().count(),
        root_names: skeleton
            .roots()
            .map(|id| skeleton.joint(id).name.clone())
            .collect(),
        joints: joints.len(),
        end_sites: skeleton.joints().len() - joints.len(),
        channels: skeleton.channel_count(),
        frames: clip.motion.frame_count(),
        frame_time: clip.motion.frame_time_secs(),
        frame_time_text: clip.motion.frame_time_secs().to_string(),
        fps: 1.0 / clip.motion.frame_time_secs(),
        frame_rate_text: crate::motion::frame_rate_text(clip.motion.frame_time_secs()),
        duration: clip.motion.duration_secs(),
        rotation_orders,
        height: skeleton.rest_height(),
        up: up_guess.up.name(),
        up_reason: up_guess.reason.name(),
        up_description: up_guess.reason.describe(),
        names: joints.iter().map(|joint| joint.name.clone()).collect(),
        warnings: warnings
            .iter()
            .map(|warning| WarningSummary {
                line: warning.location.line,
                column: warning.location.column,
                message: warning.message.clone(),
            })
            .collect(),
    }
}

fn write_summary(out: &mut impl Write, summary: &Summary) -> std::io::Result<()> {
    let orders: Vec<String> = summary
        .rotation_orders
        .iter()
        .map(|(order, count)| format!("{order} x{count}"))
        .collect();
    writeln!(
        out,
        "  roots            {} ({})",
        summary.roots,
        summary.root_names.join(", ")
    )?;
    writeln!(out, "  joints           {}", summary.joints)?;
    writeln!(out, "  end sites        {}", summary.end_sites)?;
    writeln!(out, "  channels         {}", summary.channels)?;
    writeln!(out, "  frames           {}", summary.frames)?;
    writeln!(
        out,
        "  frame time       {} s ({})",
        summary.frame_time_text, summary.frame_rate_text
    )?;
    writeln!(out, "  duration         {:.3} s", summary.duration)?;
    writeln!(
        out,
        "  rotation orders  {}",
        if orders.is_empty() {
            "none".to_owned()
        } else {
            orders.join(", ")
        }
    )?;
    writeln!(
        out,
        "  height           {:.3} (file units, rest pose)",
        summary.height
    )?;
    writeln!(
        out,
        "  up axis          {} (guessed {})",
        summary.up.to_ascii_uppercase(),
        summary.up_description
    )?;
    writeln!(out, "  warnings         {}", summary.warnings.len())
}

fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_owned()
    }
}

fn write_positions(
    out: &mut impl Write,
    clip: &Clip,
    frames: &[usize],
    format: Format,
    position_channels: PositionChannels,
) -> anyhow::Result<()> {
    let skeleton = &clip.skeleton;
    let joints: Vec<usize> = skeleton
        .joints()
        .iter()
        .enumerate()
        .filter(|(_, joint)| !joint.is_end_site)
        .map(|(index, _)| index)
        .collect();
    let mut kinematics = ForwardKinematics::new(skeleton, position_channels);
    let mut pose = Pose::default();
    match format {
        Format::Csv => {
            writeln!(out, "frame,joint,x,y,z")?;
            let names: Vec<String> = joints
                .iter()
                .map(|&j| csv_field(&skeleton.joints()[j].name))
                .collect();
            for &frame in frames {
                kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
                for (&joint, name) in joints.iter().zip(&names) {
                    let p = pose.world_from_joint[joint].translation;
                    writeln!(out, "{frame},{name},{},{},{}", p.x, p.y, p.z)?;
                }
            }
        }
        Format::Json => {
            let names: Vec<&str> = joints
                .iter()
                .map(|&j| skeleton.joints()[j].name.as_str())
                .collect();
            write!(
                out,
                "{{\"joints\": {}, \"frames\": [",
                serde_json::to_string(&names)?
            )?;
            for (index, &frame) in frames.iter().enumerate() {
                kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
                if index > 0 {
                    write!(out, ",")?;
                }
                write!(out, "\n  {{\"frame\": {frame}, \"positions\": [")?;
                for (k, &joint) in joints.iter().enumerate() {
                    let p = pose.world_from_joint[joint].translation;
                    let separator = if k > 0 { ", " } else { "" };
                    write!(
                        out,
                        "{separator}[{}, {}, {}]",
                        json_number(p.x),
                        json_number(p.y),
                        json_number(p.z)
                    )?;
                }
                write!(out, "]}}")?;
            }
            writeln!(out, "\n]}}")?;
        }
    }
    Ok(())
}

/// A finite float as a JSON number (always with a digit before any point).
fn json_number(value: f32) -> String {
    if value.is_finite() {
        format!("{value}")
    } else {
        "null".to_owned()
    }
}

//! The renderer on lavapipe (the golden images were blessed there; `BVH_STUDIO_GPU=NAME`
//! picks another device) with validation required: golden images with a tolerance, and
//! structural checks a stale golden cannot fool. Any validation message fails the test; so
//! do a missing Vulkan device and a missing validation layer. Construction is failed at each
//! of its steps in turn to show that nothing is leaked (the window's own steps are failed in
//! `tests/window_faults.rs`).

use std::path::{Path, PathBuf};

use bvh_studio::motion::{Clip, ForwardKinematics, Pose, PositionChannels, operations};
use bvh_studio::render::{ContextOptions, HeadlessRenderer, Picture, RenderError, ValidationLog};
use glam::Vec3;

use bvh_studio::viewer::export::{Animation, AnimationFormat, Export, animation_times};

use bvh_studio::scene::{
    Bounds, Character, DrawOptions, FigureLinks, LimbStyle, OrbitCamera, SceneView, UpAxis,
    character_color, clip_bounds, clip_height, skeleton_height,
};

const WIDTH: u32 = 320;
const HEIGHT: u32 = 240;

/// The device the tests render on: `BVH_STUDIO_GPU`, or lavapipe (`llvmpipe`), on which the
/// golden images were blessed.
fn test_device() -> String {
    std::env::var("BVH_STUDIO_GPU").unwrap_or_else(|_| "llvmpipe".to_owned())
}

/// Validation required, on the test device.
fn test_options() -> ContextOptions {
    ContextOptions {
        validation: true,
        preferred_device: Some(test_device()),
        ..ContextOptions::default()
    }
}

fn renderer() -> HeadlessRenderer {
    let renderer = HeadlessRenderer::new(&test_options(), WIDTH, HEIGHT)
        .unwrap_or_else(|error| panic!("a Vulkan device with validation is required: {error}"));
    let wanted = test_device();
    assert!(
        renderer
            .device_name()
            .to_lowercase()
            .contains(&wanted.to_lowercase()),
        "the tests render on `{wanted}` (lavapipe, from mesa-vulkan-drivers, unless \
         BVH_STUDIO_GPU names another device), but only `{}` was found",
        renderer.device_name()
    );
    renderer
}

fn assert_no_validation_messages(renderer: &HeadlessRenderer) {
    let messages = renderer.validation_messages();
    assert!(
        messages.is_empty(),
        "validation reported:\n{}",
        messages.join("\n")
    );
}

/// A frame of `clip` framed as the viewer frames it.
fn view_of(clip: &Clip, frame: usize) -> SceneView {
    view_with_sun(clip, frame, bvh_studio::scene::view::DEFAULT_SUN_DIRECTION)
}

/// [`view_of`] with the sun towards `towards_sun`.
fn view_with_sun(clip: &Clip, frame: usize, towards_sun: Vec3) -> SceneView {
    view_from(clip, frame, towards_sun, |_| {}).0
}

/// A frame of `clip` seen by the viewer's framing camera changed by `adjust_camera`, with the
/// sun towards `towards_sun`; and the camera.
fn view_from(
    clip: &Clip,
    frame: usize,
    towards_sun: Vec3,
    adjust_camera: impl FnOnce(&mut OrbitCamera),
) -> (SceneView, OrbitCamera) {
    let mut kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
    let mut pose = Pose::default();
    kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
    let bounds = clip_bounds(clip, PositionChannels::Replace);
    let aspect = WIDTH as f32 / HEIGHT as f32;
    let mut camera = OrbitCamera::framing(&bounds, aspect, UpAxis::Y);
    adjust_camera(&mut camera);
    let characters = [Character {
        skeleton: &clip.skeleton,
        pose: &pose,
        height: clip_height(clip, PositionChannels::Replace),
        color: character_color(0),
        links: FigureLinks::rigid(),
        joint_colors: None,
    }];
    let view = SceneView::with_sun(
        &camera,
        aspect,
        &bounds,
        &characters,
        &DrawOptions::default(),
        towards_sun,
    );
    (view, camera)
}

/// Whether `BVH_STUDIO_BLESS` (here `value`) asks to write the golden images: only `1` does.
fn blessing(value: Option<&std::ffi::OsStr>) -> bool {
    value.is_some_and(|value| value == "1")
}

#[test]
fn only_bless_1_blesses_the_golden_images() {
    use std::ffi::OsStr;
    assert!(blessing(Some(OsStr::new("1"))));
    for not_asked in [None, Some("0"), Some(""), Some("no"), Some("true")] {
        assert!(!blessing(not_asked.map(OsStr::new)), "{not_asked:?}");
    }
}

fn golden_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{name}.png"))
}

/// Compares with the golden image (perceptual tolerance: a channel may differ by 24 levels,
/// and at most 0.5% of pixels by more). On failure writes `NAME-actual.png` and
/// `NAME-diff.png` beside the golden. `BVH_STUDIO_BLESS=1` writes the golden instead.
fn assert_matches_golden(name: &str, picture: &Picture) {
    let path = golden_path(name);
    let sibling = |suffix: &str| path.with_file_name(format!("{name}-{suffix}.png"));
    if blessing(std::env::var_os("BVH_STUDIO_BLESS").as_deref()) {
        picture.write_png(&path).expect("write the golden image");
        return;
    }
    let golden = match Picture::read_png(&path) {
        Ok(golden) => golden,
        Err(error) => {
            picture
                .write_png(&sibling("actual"))
                .expect("write the actual image");
            panic!(
                "no golden image {} ({error}); look at {name}-actual.png and bless it",
                path.display()
            );
        }
    };
    let (share, diff) = golden.difference(picture, 24);
    if share > 0.005 {
        picture
            .write_png(&sibling("actual"))
            .expect("write the actual image");
        diff.write_png(&sibling("diff"))
            .expect("write the diff image");
        panic!(
            "{name}: {:.2}% of pixels differ from the golden image",
            share * 100.0
        );
    }
}

/// The smallest rectangle holding the pixels where two pictures differ and `a` is coloured
/// (not grey like the floor and the shadows on it).
fn differing_rectangle(a: &Picture, b: &Picture) -> Option<(u32, u32, u32, u32)> {
    let mut rectangle: Option<(u32, u32, u32, u32)> = None;
    for y in 0..a.height {
        for x in 0..a.width {
            let (p, q) = (a.pixel(x, y), b.pixel(x, y));
            let saturation = p[..3].iter().max().unwrap_or(&0) - p[..3].iter().min().unwrap_or(&0);
            if saturation > 40 && (0..3).any(|c| p[c].abs_diff(q[c]) > 8) {
                rectangle = Some(match rectangle {
                    None => (x, y, x, y),
                    Some((x0, y0, x1, y1)) => (x0.min(x), y0.min(y), x1.max(x), y1.max(y)),
                });
            }
        }
    }
    rectangle
}

#[test]
fn the_demo_clip_renders_as_its_golden_image() {
    let mut renderer = renderer();
    let clip = bvh_studio::demo::demo_clip();
    let picture = renderer.render(&view_of(&clip, 0)).expect("renders");
    assert_eq!((picture.width, picture.height), (WIDTH, HEIGHT));
    assert_matches_golden("demo_boxes", &picture);
    assert_no_validation_messages(&renderer);
}

#[test]
fn two_renders_of_the_same_frame_are_identical() {
    let mut renderer = renderer();
    let clip = bvh_studio::demo::demo_clip();
    let first = renderer.render(&view_of(&clip, 30)).expect("renders");
    let second = renderer.render(&view_of(&clip, 30)).expect("renders");
    assert!(first == second, "the same frame rendered twice differs");
    let later = renderer.render(&view_of(&clip, 60)).expect("renders");
    assert!(
        first != later,
        "a different frame rendered the same picture"
    );
    assert_no_validation_messages(&renderer);
}

#[test]
fn the_characters_pixels_fall_inside_its_projected_bounds() {
    let mut renderer = renderer();
    let clip = bvh_studio::demo::demo_clip();
    let frame = 90;
    let with = renderer.render(&view_of(&clip, frame)).expect("renders");
    let mut empty = view_of(&clip, frame);
    empty.limbs.clear();
    let without = renderer.render(&empty).expect("renders");
    let (x0, y0, x1, y1) = differing_rectangle(&with, &without).expect("the character is visible");

    // Project the pose's bounds, grown by the limb thickness, to pixels.
    let mut kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
    let mut pose = Pose::default();
    kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
    let thickness = skeleton_height(&clip.skeleton) * LimbStyle::default().thickness_fraction;
    let pose_bounds = Bounds::from_points(pose.positions()).expanded(thickness);
    let view = view_of(&clip, frame);
    let (mut left, mut top, mut right, mut bottom) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for corner in pose_bounds.corners() {
        let clip_position = view.clip_from_world * corner.extend(1.0);
        let ndc = clip_position.truncate() / clip_position.w;
        let (px, py) = (
            (ndc.x + 1.0) * 0.5 * WIDTH as f32,
            (ndc.y + 1.0) * 0.5 * HEIGHT as f32,
        );
        (left, top, right, bottom) = (left.min(px), top.min(py), right.max(px), bottom.max(py));
    }
    let slack = 2.0;
    assert!(
        x0 as f32 >= left - slack
            && x1 as f32 <= right + slack
            && y0 as f32 >= top - slack
            && y1 as f32 <= bottom + slack,
        "character pixels ({x0},{y0})-({x1},{y1}) outside its projected bounds ({left},{top})-({right},{bottom})"
    );
    // And it covers a fair part of that rectangle's height (it is not a speck).
    assert!(
        (y1 - y0) as f32 > 0.6 * (bottom - top),
        "{y0}..{y1} vs {top}..{bottom}"
    );
    assert_no_validation_messages(&renderer);
}

#[test]
fn metres_centimetres_and_inches_render_the_same_picture() {
    let mut renderer = renderer();
    let centimetres = bvh_studio::demo::demo_clip();
    let reference = renderer
        .render(&view_of(&centimetres, 45))
        .expect("renders");
    for (unit, factor) in [("metres", 0.01), ("inches", 1.0 / 2.54)] {
        let scaled = operations::scale(&centimetres, factor).expect("scales");
        let picture = renderer.render(&view_of(&scaled, 45)).expect("renders");
        let (share, _) = reference.difference(&picture, 24);
        assert!(
            share < 0.002,
            "{unit}: {:.2}% of pixels differ from centimetres",
            share * 100.0
        );
    }
    assert_no_validation_messages(&renderer);
}

/// Runs `bvh-studio render ARGUMENTS -o OUTPUT` and asserts it succeeds.
fn run_render(arguments: &[&str], output: &Path) {
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_bvh-studio"))
        .env("BVH_STUDIO_VALIDATION", "1")
        .env("BVH_STUDIO_GPU", test_device())
        .arg("render")
        .args(arguments)
        .arg("-o")
        .arg(output)
        .output()
        .expect("the program runs");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}

#[test]
fn the_render_command_writes_a_gif_at_the_motions_own_timing_with_trails_and_ghosts() {
    let directory = tempfile::tempdir().expect("temporary folder");
    let output = directory.path().join("walk.gif");
    // The demo walk is 60 fps: a GIF plays at 30, each frame 3 or 4 hundredths, 0.5 s long.
    run_render(
        &[
            "--size", "96x54", "--frames", "0..=30", "--trail", "--ghosts", "1",
        ],
        &output,
    );
    let bytes = std::fs::read(&output).expect("the GIF");
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(&bytes[..]).expect("a GIF");
    assert_eq!((decoder.width(), decoder.height()), (96, 54));
    let mut delays = Vec::new();
    while let Some(frame) = decoder.read_next_frame().expect("a frame") {
        delays.push(u32::from(frame.delay));
    }
    assert_eq!(delays.len(), 16, "frames 0 to 30 at 30 fps");
    assert!(
        delays.iter().all(|delay| (3..=4).contains(delay)),
        "{delays:?}"
    );
    assert_eq!(delays[..15].iter().sum::<u32>(), 50);
    // `--fps` resamples.
    let slow = directory.path().join("slow.gif");
    run_render(
        &["--size", "32x24", "--frames", "0..=30", "--fps", "10"],
        &slow,
    );
    let bytes = std::fs::read(&slow).expect("the GIF");
    let mut decoder = gif::DecodeOptions::new()
        .read_info(&bytes[..])
        .expect("a GIF");
    let mut count = 0;
    while let Some(frame) = decoder.read_next_frame().expect("a frame") {
        assert_eq!(frame.delay, 10);
        count += 1;
    }
    assert_eq!(count, 6);
    // A list of frames is no animation.
    let listed = std::process::Command::new(env!("CARGO_BIN_EXE_bvh-studio"))
        .env("BVH_STUDIO_GPU", test_device())
        .args(["render", "--frames", "0,5", "-o"])
        .arg(directory.path().join("listed.gif"))
        .output()
        .expect("the program runs");
    assert_eq!(listed.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&listed.stderr).contains("takes a range of frames"));
    // A joint no file has is an error, as is a video without ffmpeg.
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_bvh-studio"))
        .env("BVH_STUDIO_GPU", test_device())
        .args(["render", "--trail", "Tail", "-o"])
        .arg(directory.path().join("tail.png"))
        .output()
        .expect("the program runs");
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("no file has a joint named `Tail`"));
    // Without ffmpeg on the path, a video is a clear error and no file.
    let no_programs = tempfile::tempdir().expect("an empty folder");
    let missing = directory.path().join("missing.mp4");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_bvh-studio"))
        .env("BVH_STUDIO_GPU", test_device())
        .env("PATH", no_programs.path())
        .args(["render", "--size", "32x24", "--frames", "0..10", "-o"])
        .arg(&missing)
        .output()
        .expect("the program runs");
    assert_eq!(run.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("missing.mp4: error: cannot run ffmpeg")
            && stderr.contains("install ffmpeg to write a video"),
        "{stderr}"
    );
    assert!(!missing.exists());
    let has_ffmpeg = has_ffmpeg();
    let video = directory.path().join("walk.mp4");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_bvh-studio"))
        .env("BVH_STUDIO_GPU", test_device())
        .args(["render", "--size", "32x24", "--frames", "0..10", "-o"])
        .arg(&video)
        .output()
        .expect("the program runs");
    if has_ffmpeg {
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        assert!(video.is_file());
    } else {
        assert_eq!(run.status.code(), Some(1));
        assert!(
            String::from_utf8_lossy(&run.stderr).contains("cannot run ffmpeg"),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
    }
}

/// Whether `ffmpeg` runs.
fn has_ffmpeg() -> bool {
    std::process::Command::new("ffmpeg")
        .arg("-version")
        .output()
        .is_ok_and(|run| run.status.success())
}

/// Waits for `export` to end, at most a minute.
fn outcome_of(mut export: Export) -> Result<(), String> {
    let started = std::time::Instant::now();
    loop {
        if let Some(outcome) = export.finished() {
            return outcome;
        }
        assert!(
            started.elapsed() < std::time::Duration::from_secs(60),
            "the export did not end"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[test]
fn the_windows_video_export_writes_an_mp4_when_ffmpeg_is_found() {
    let directory = tempfile::tempdir().expect("temporary folder");
    let session = demo_session(16.0 / 9.0);
    // Half a second of the 60 fps walk at its own rate: 31 frames.
    let animation = Animation {
        path: directory.path().join("walk.mp4"),
        format: AnimationFormat::Video,
        size: (96, 54),
        times_secs: animation_times(0.0, 0.5, 60.0, 100),
        fps: 60.0,
    };
    assert_eq!(animation.times_secs.len(), 31);
    let outcome = outcome_of(Export::start(
        session.clone(),
        test_options(),
        animation.clone(),
    ));
    let left_in_folder = || {
        std::fs::read_dir(directory.path())
            .expect("the folder")
            .map(|entry| entry.expect("an entry").file_name())
            .collect::<Vec<_>>()
    };
    if !has_ffmpeg() {
        let error = outcome.expect_err("no video without ffmpeg");
        assert!(error.contains("cannot run ffmpeg"), "{error}");
        assert!(left_in_folder().is_empty());
        eprintln!(
            "ffmpeg is not installed: checked only the missing-ffmpeg error, no video was written"
        );
        return;
    }
    outcome.expect("the video is written");
    assert_eq!(left_in_folder(), vec![std::ffi::OsString::from("walk.mp4")]);
    let probe = std::process::Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=codec_name,width,height,nb_read_frames",
        ])
        .args(["-of", "csv=p=0"])
        .arg(&animation.path)
        .output()
        .expect("ffprobe runs beside ffmpeg");
    assert_eq!(
        String::from_utf8_lossy(&probe.stdout).trim(),
        "h264,96,54,31",
        "{}",
        String::from_utf8_lossy(&probe.stderr)
    );
    // Cancelled, it writes nothing.
    let cancelled = Animation {
        path: directory.path().join("cancelled.mp4"),
        ..animation
    };
    let export = Export::start(session, test_options(), cancelled);
    export.cancel();
    assert!(outcome_of(export).is_err());
    assert_eq!(left_in_folder(), vec![std::ffi::OsString::from("walk.mp4")]);
}

#[test]
fn the_render_command_writes_a_png_of_the_asked_size() {
    let directory = tempfile::tempdir().expect("temporary folder");
    let output = directory.path().join("demo.png");
    run_render(&["--size", "200x100", "--frame", "10"], &output);
    let picture = Picture::read_png(&output).expect("a PNG");
    assert_eq!((picture.width, picture.height), (200, 100));
    let sequence = directory.path().join("frames");
    run_render(&["--size", "64x48", "--frames", "0..3"], &sequence);
    for frame in 0..3 {
        assert!(sequence.join(format!("frame_{frame:05}.png")).is_file());
    }
}

/// The pixel where the shadow of `joint` falls on the floor, for the sun towards `towards_sun`.
fn shadow_pixel(
    clip: &Clip,
    frame: usize,
    joint: &str,
    view: &SceneView,
    towards_sun: Vec3,
) -> (u32, u32) {
    let mut kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
    let mut pose = Pose::default();
    kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
    let id = clip.skeleton.find(joint).expect("the demo has this joint");
    let position = pose.world_from_joint[id.index()].transform_point(Vec3::ZERO);
    let travel = -towards_sun.normalize();
    let on_floor = position + travel * ((position.y - view.floor.height) / -travel.y);
    let clip_position = view.clip_from_world * on_floor.extend(1.0);
    let ndc = clip_position.truncate() / clip_position.w;
    (
        ((ndc.x + 1.0) * 0.5 * WIDTH as f32) as u32,
        ((ndc.y + 1.0) * 0.5 * HEIGHT as f32) as u32,
    )
}

fn brightness(picture: &Picture, (x, y): (u32, u32)) -> f32 {
    // Average over a 3 x 3 block, so one texel of the checker does not decide.
    let mut total = 0.0;
    for dy in 0..3 {
        for dx in 0..3 {
            let pixel = picture.pixel((x + dx).saturating_sub(1), (y + dy).saturating_sub(1));
            total += f32::from(pixel[0]) + f32::from(pixel[1]) + f32::from(pixel[2]);
        }
    }
    total / 27.0
}

#[test]
fn the_floor_is_darker_in_the_characters_shadow_and_the_shadow_follows_the_sun() {
    let mut renderer = renderer();
    let clip = bvh_studio::demo::demo_clip();
    let frame = 0;
    let sun_a = bvh_studio::scene::view::DEFAULT_SUN_DIRECTION;
    let sun_b = Vec3::new(0.6, 0.8, -0.3);
    let view_a = view_with_sun(&clip, frame, sun_a);
    let mut empty = view_a.clone();
    empty.limbs.clear();
    let with_a = renderer.render(&view_a).expect("renders");
    let without = renderer.render(&empty).expect("renders");
    let with_b = renderer
        .render(&view_with_sun(&clip, frame, sun_b))
        .expect("renders");
    for joint in ["Chest", "Spine"] {
        let shadow_a = shadow_pixel(&clip, frame, joint, &view_a, sun_a);
        let lit = brightness(&without, shadow_a);
        let shadowed = brightness(&with_a, shadow_a);
        assert!(
            shadowed < 0.85 * lit,
            "{joint}: floor at {shadow_a:?} is {shadowed} in shadow, {lit} without the character"
        );
        // With the sun elsewhere, that spot of floor is lit again.
        let moved = brightness(&with_b, shadow_a);
        assert!(
            moved > 0.95 * lit,
            "{joint}: the shadow stayed at {shadow_a:?} when the sun moved ({moved} vs {lit})"
        );
    }
    assert_no_validation_messages(&renderer);
}

/// A view of several clips at one frame each, framed together, drawn with `options`.
fn view_of_characters(clips: &[(&Clip, usize)], options: &DrawOptions) -> SceneView {
    let mut poses = Vec::new();
    for (clip, frame) in clips {
        let mut kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
        let mut pose = Pose::default();
        kinematics.evaluate_frame(&clip.motion, *frame, &mut pose);
        poses.push(pose);
    }
    let bounds = clips
        .iter()
        .map(|(clip, _)| clip_bounds(clip, PositionChannels::Replace))
        .fold(Bounds::empty(), Bounds::union);
    let aspect = WIDTH as f32 / HEIGHT as f32;
    let camera = OrbitCamera::framing(&bounds, aspect, UpAxis::Y);
    let characters: Vec<Character<'_>> = clips
        .iter()
        .zip(&poses)
        .enumerate()
        .map(|(index, ((clip, _), pose))| Character {
            skeleton: &clip.skeleton,
            pose,
            height: clip_height(clip, PositionChannels::Replace),
            color: character_color(index),
            links: FigureLinks::rigid(),
            joint_colors: None,
        })
        .collect();
    SceneView::new(&camera, aspect, &bounds, &characters, options)
}

#[test]
fn the_stick_figure_renders_as_its_golden_image() {
    let mut renderer = renderer();
    let clip = bvh_studio::demo::demo_clip();
    let options = DrawOptions {
        figure: bvh_studio::scene::FigureStyle::Stick,
        ..DrawOptions::default()
    };
    let view = view_of_characters(&[(&clip, 0)], &options);
    assert!(
        !view.spheres.is_empty(),
        "the stick figure has joint spheres"
    );
    let picture = renderer.render(&view).expect("renders");
    assert_matches_golden("demo_stick", &picture);
    assert_no_validation_messages(&renderer);
}

#[test]
fn two_characters_render_in_their_own_colours() {
    let mut renderer = renderer();
    let first = bvh_studio::demo::demo_clip();
    let second = operations::scale(&first, 0.9).expect("scales");
    let view = view_of_characters(&[(&first, 0), (&second, 180)], &DrawOptions::default());
    let picture = renderer.render(&view).expect("renders");
    assert_matches_golden("two_characters", &picture);
    // Both characters' colours are on screen.
    for index in 0..2 {
        let color = character_color(index);
        let wanted = [color.x, color.y, color.z];
        let seen = picture.rgba.chunks_exact(4).any(|pixel| {
            // The lit colour keeps the order of the channels of its base colour.
            let order = |c: [f32; 3]| {
                let mut channels = [0usize, 1, 2];
                channels.sort_by(|&a, &b| c[b].total_cmp(&c[a]));
                channels
            };
            let pixel = [
                f32::from(pixel[0]),
                f32::from(pixel[1]),
                f32::from(pixel[2]),
            ];
            let spread = pixel.iter().copied().fold(f32::MIN, f32::max)
                - pixel.iter().copied().fold(f32::MAX, f32::min);
            spread > 60.0 && order(pixel) == order(wanted)
        });
        assert!(seen, "character {index} is not visible in its colour");
    }
    assert_no_validation_messages(&renderer);
}

#[test]
fn a_selected_joint_is_highlighted() {
    let mut renderer = renderer();
    let clip = bvh_studio::demo::demo_clip();
    let joint = clip
        .skeleton
        .find("LeftForeArm")
        .expect("the demo has a left forearm");
    let plain = renderer
        .render(&view_of_characters(&[(&clip, 0)], &DrawOptions::default()))
        .expect("renders");
    let options = DrawOptions {
        selected: Some((0, joint)),
        ..DrawOptions::default()
    };
    let picture = renderer
        .render(&view_of_characters(&[(&clip, 0)], &options))
        .expect("renders");
    assert_matches_golden("selected_joint", &picture);
    // The selection's yellow: red and green high, blue well below them (the floor's greys
    // have all three equal, the sky more blue than green, the IK chain's magenta more blue
    // than green).
    let yellow = |picture: &Picture| {
        picture
            .rgba
            .chunks_exact(4)
            .filter(|p| {
                p[0] > 120 && p[1] > 80 && (p[2] as u16) * 3 < (p[1] as u16) && p[0] >= p[1]
            })
            .count()
    };
    if let Some(folder) = std::env::var_os("BVH_STUDIO_SCREENSHOTS") {
        picture
            .write_png(&Path::new(&folder).join("selected.png"))
            .expect("written");
    }
    assert_eq!(
        yellow(&plain),
        0,
        "nothing is highlighted without a selection"
    );
    assert!(yellow(&picture) > 20, "the selected forearm is highlighted");
    assert_no_validation_messages(&renderer);
}

#[test]
fn an_empty_stage_shows_a_lit_checker_floor_with_no_dark_patch() {
    use bvh_studio::session::{CharactersCommand, Session};
    let mut renderer = renderer();
    let aspect = WIDTH as f32 / HEIGHT as f32;
    // Empty from the start, and empty once the demo is removed (the camera where it was).
    let mut removed = demo_session(aspect);
    removed.apply(CharactersCommand::RemoveCharacter(0));
    for (name, mut session) in [
        ("empty", Session::new(Vec::new(), aspect)),
        ("removed", removed),
    ] {
        session.update_poses();
        let picture = renderer
            .render(&session.scene_view(aspect))
            .expect("renders");
        // Nothing dark anywhere: the floor's grey squares are the darkest thing in view.
        let darkest = (1..HEIGHT - 1)
            .flat_map(|y| (1..WIDTH - 1).map(move |x| (x, y)))
            .map(|at| brightness(&picture, at))
            .fold(f32::MAX, f32::min);
        assert!(darkest > 100.0, "{name}: a pixel as dark as {darkest}");
        // The floor near the camera is a checker of two clear shades, not one grey: the
        // squares are laid out at a size that shows.
        let bottom: Vec<f32> = (HEIGHT * 4 / 5..HEIGHT - 1)
            .flat_map(|y| (1..WIDTH - 1).map(move |x| (x, y)))
            .map(|at| brightness(&picture, at))
            .collect();
        let (low, high) = bottom
            .iter()
            .fold((f32::MAX, f32::MIN), |(low, high), &value| {
                (low.min(value), high.max(value))
            });
        let middle = 0.5 * (low + high);
        let light = bottom
            .iter()
            .filter(|&&value| value > middle + 10.0)
            .count();
        let dark = bottom
            .iter()
            .filter(|&&value| value < middle - 10.0)
            .count();
        assert!(high - low > 40.0, "{name}: one shade, {low} to {high}");
        assert!(
            light * 10 > bottom.len() && dark * 10 > bottom.len(),
            "{name}: {light} light and {dark} dark of {}",
            bottom.len()
        );
        if let Some(folder) = std::env::var_os("BVH_STUDIO_SCREENSHOTS") {
            picture
                .write_png(&Path::new(&folder).join(format!("empty_stage_{name}.png")))
                .expect("written");
        }
    }
    assert_no_validation_messages(&renderer);
}

#[test]
fn a_sequence_with_frames_in_flight_gives_the_pictures_of_single_renders_in_order() {
    let mut renderer = renderer();
    let clip = bvh_studio::demo::demo_clip();
    let frames = [0, 40, 80, 120, 160];
    let mut sequence: Vec<(usize, Picture)> = Vec::new();
    renderer
        .render_sequence(
            frames.len(),
            |index| view_of(&clip, frames[index]),
            |index, picture| -> Result<(), bvh_studio::render::RenderError> {
                sequence.push((index, picture));
                Ok(())
            },
        )
        .expect("renders");
    assert_eq!(
        sequence.iter().map(|(index, _)| *index).collect::<Vec<_>>(),
        [0, 1, 2, 3, 4]
    );
    for (index, picture) in &sequence {
        let single = renderer
            .render(&view_of(&clip, frames[*index]))
            .expect("renders");
        assert!(
            single == *picture,
            "frame {} differs from its single render",
            frames[*index]
        );
    }
    assert!(sequence[0].1 != sequence[1].1);
    assert_no_validation_messages(&renderer);
}

#[test]
fn the_egui_layer_is_drawn_over_the_scene_in_the_same_frame() {
    use bvh_studio::render::OverlayFrame;
    let mut renderer = renderer();
    let clip = bvh_studio::demo::demo_clip();
    let view = view_of(&clip, 0);
    let plain = renderer.render(&view).expect("renders");
    let egui_context = egui::Context::default();
    // A still picture has no time for windows to fade in.
    egui_context.all_styles_mut(|style| style.animation_time = 0.0);
    let mut overlay = OverlayFrame::run(&egui_context, WIDTH, HEIGHT, 1.0, |ui| {
        egui::Window::new("Playback")
            .fixed_pos(egui::pos2(10.0, 10.0))
            .show(ui.ctx(), |ui| {
                ui.label("frame 0 / 360");
                let _ = ui.button("Play");
            });
    });
    assert!(
        !overlay.primitives.is_empty(),
        "egui produced something to draw"
    );
    let layered = renderer
        .render_with_overlay(&view, &mut overlay)
        .expect("renders");
    assert_matches_golden("overlay", &layered);
    // The window covers the top-left corner and nothing far from it changed.
    let changed = |x: u32, y: u32| {
        let (a, b) = (plain.pixel(x, y), layered.pixel(x, y));
        (0..3).any(|c| a[c].abs_diff(b[c]) > 8)
    };
    assert!(changed(20, 40), "the egui window is drawn");
    assert!(
        !changed(WIDTH - 5, HEIGHT - 5),
        "the scene far from the window is untouched"
    );
    // The same scene without a layer is unchanged by having drawn one.
    assert!(renderer.render(&view).expect("renders") == plain);
    assert_no_validation_messages(&renderer);
}

/// The rectangle of the character's saturated-blue pixels.
fn blue_rectangle(picture: &Picture) -> (u32, u32, u32, u32) {
    let (mut left, mut top, mut right, mut bottom) = (picture.width, picture.height, 0, 0);
    for y in 0..picture.height {
        for x in 0..picture.width {
            let [r, g, b, _] = picture.pixel(x, y);
            if b > 100 && u16::from(b) > u16::from(r) * 2 && b > g + 40 {
                (left, top, right, bottom) = (left.min(x), top.min(y), right.max(x), bottom.max(y));
            }
        }
    }
    (left, top, right, bottom)
}

#[test]
fn a_z_up_file_stands_upright_with_the_z_up_option() {
    let directory = tempfile::tempdir().expect("temporary folder");
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/z_up_figure.bvh");
    let file = file.to_str().expect("a UTF-8 path");
    let lying = directory.path().join("y.png");
    let standing = directory.path().join("z.png");
    run_render(&[file, "--size", "320x240", "--up", "y"], &lying);
    run_render(&[file, "--size", "320x240", "--up", "z"], &standing);
    let (left, top, right, bottom) = blue_rectangle(&Picture::read_png(&standing).expect("a PNG"));
    assert!(
        bottom - top > 2 * (right - left),
        "with --up z the figure stands: {left},{top}-{right},{bottom}"
    );
    let (left, top, right, bottom) = blue_rectangle(&Picture::read_png(&lying).expect("a PNG"));
    assert!(
        bottom - top < right - left,
        "read Y up, the Z-up figure lies down: {left},{top}-{right},{bottom}"
    );
}

#[test]
fn dropping_the_renderer_destroys_every_vulkan_object() {
    let mut renderer = renderer();
    let clip = bvh_studio::demo::demo_clip();
    renderer.render(&view_of(&clip, 0)).expect("renders");
    let log = renderer.validation_log();
    drop(renderer);
    // The validation layer reports objects still alive when the device is destroyed.
    let messages = log.messages();
    assert!(
        messages.is_empty(),
        "destruction reported:\n{}",
        messages.join("\n")
    );
}

/// Pixels of the character's blue in `picture`.
fn blue_pixels(picture: &Picture) -> usize {
    let mut count = 0;
    for y in 0..picture.height {
        for x in 0..picture.width {
            let [r, g, b, _] = picture.pixel(x, y);
            if b > 100 && u16::from(b) > u16::from(r) * 2 && b > g + 40 {
                count += 1;
            }
        }
    }
    count
}

#[test]
fn render_stands_a_z_up_file_up_by_its_guess_and_up_overrides_it() {
    let directory = tempfile::tempdir().expect("temporary folder");
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/z_up_figure.bvh");
    let file = file.to_str().expect("a UTF-8 path");
    let guessed = directory.path().join("guessed.png");
    let overridden = directory.path().join("y.png");
    run_render(&[file, "--size", "320x240"], &guessed);
    run_render(&[file, "--size", "320x240", "--up", "y"], &overridden);
    let (left, top, right, bottom) = blue_rectangle(&Picture::read_png(&guessed).expect("a PNG"));
    assert!(
        bottom - top > 2 * (right - left),
        "guessed Z up, the figure stands: {left},{top}-{right},{bottom}"
    );
    let (left, top, right, bottom) =
        blue_rectangle(&Picture::read_png(&overridden).expect("a PNG"));
    assert!(
        bottom - top < right - left,
        "--up y overrides the guess: {left},{top}-{right},{bottom}"
    );
}

#[test]
fn a_ground_root_draws_no_long_box_and_a_tracked_object_draws_its_marker() {
    // The pictures are kept for looking at.
    let pictures = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("odd-file-renders");
    std::fs::create_dir_all(&pictures).expect("a folder for the pictures");
    // `bvh-studio render` of a fixture's frame at 320x240, kept as `picture.png`.
    let render_frame = |fixture: &str, frame: &str, picture: &str| {
        let file = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data")
            .join(fixture);
        let out = pictures.join(picture);
        run_render(
            &[
                file.to_str().expect("UTF-8"),
                "--size",
                "320x240",
                "--frame",
                frame,
            ],
            &out,
        );
        Picture::read_png(&out).expect("a PNG")
    };
    // Frame 30: the hips are 4 m from the ground root at the origin.
    let (left, top, right, bottom) =
        blue_rectangle(&render_frame("ground_root.bvh", "30", "ground_root.png"));
    assert!(
        bottom - top > right - left,
        "only the walker is drawn, standing: {left},{top}-{right},{bottom}"
    );
    let picture = render_frame("trajectory.bvh", "20", "trajectory.png");
    let count = blue_pixels(&picture);
    assert!(count > 20, "the cup's marker shows ({count} pixels)");
    let (left, top, right, bottom) = blue_rectangle(&picture);
    assert!(
        right - left < picture.width / 4 && bottom - top < picture.height / 4,
        "a small marker: {left},{top}-{right},{bottom}"
    );
}

/// Builds with `build` failing at step 1, 2, 3... until it succeeds, and asserts that each
/// failure is the simulated one and that the validation layer saw nothing (an object not
/// destroyed shows up when its device or instance is destroyed). Returns how many failed.
fn fail_every_step<T>(
    what: &str,
    build: impl Fn(&ContextOptions) -> Result<T, RenderError>,
) -> u64 {
    for step in 1..1000 {
        let log = ValidationLog::default();
        let options = ContextOptions {
            validation_log: Some(log.clone()),
            fail_at_step: Some(step),
            ..test_options()
        };
        match build(&options) {
            Err(RenderError::Simulated {
                step: failed,
                doing,
            }) => {
                assert_eq!(failed, step, "{what}: the wrong step failed ({doing})");
                let messages = log.messages();
                assert!(
                    messages.is_empty(),
                    "{what}: failing step {step} ({doing}) left:\n{}",
                    messages.join("\n")
                );
            }
            Err(error) => panic!("{what}: step {step}: {error}"),
            Ok(built) => {
                drop(built);
                assert!(log.messages().is_empty(), "{:?}", log.messages());
                return step - 1;
            }
        }
    }
    panic!("{what} never finished building");
}

#[test]
fn a_headless_renderer_that_fails_at_any_step_of_its_construction_leaks_nothing() {
    let steps = fail_every_step("headless renderer", |options| {
        HeadlessRenderer::new(options, WIDTH, HEIGHT)
    });
    // The instance, the device, the pipelines, the shadow map, the target, the ring...
    assert!(steps > 40, "only {steps} steps were failed");
}

#[test]
fn without_the_validation_layer_a_debug_build_warns_once_and_a_required_layer_fails_loudly() {
    let directory = tempfile::tempdir().expect("temporary folder");
    let output = directory.path().join("demo.png");
    // The loader hides every layer, as on a machine without vulkan-validationlayers.
    let run = |validation: Option<&str>| {
        let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_bvh-studio"));
        command
            .env("VK_LOADER_LAYERS_DISABLE", "~all~")
            .env("BVH_STUDIO_GPU", test_device())
            .env_remove("BVH_STUDIO_VALIDATION")
            .args(["render", "--size", "64x48", "-o"])
            .arg(&output);
        if let Some(value) = validation {
            command.env("BVH_STUDIO_VALIDATION", value);
        }
        let run = command.output().expect("the program runs");
        (
            run.status,
            String::from_utf8_lossy(&run.stderr).into_owned(),
        )
    };
    let (status, stderr) = run(None);
    assert!(status.success(), "{stderr}");
    if cfg!(debug_assertions) {
        assert_eq!(
            stderr.trim_end(),
            "warning: the Vulkan validation layer is not installed (package \
             vulkan-validationlayers); running without it"
        );
    } else {
        assert_eq!(stderr, "");
    }
    let (status, stderr) = run(Some("0"));
    assert!(status.success() && stderr.is_empty(), "{stderr}");
    let (status, stderr) = run(Some("1"));
    assert_eq!(
        status.code(),
        Some(1),
        "with every layer hidden (a loader that honours VK_LOADER_LAYERS_DISABLE, 1.3.234 or \
         later, is needed), a required layer must fail: {stderr}"
    );
    assert!(
        stderr.contains("VK_LAYER_KHRONOS_validation is not installed"),
        "{stderr}"
    );
}

#[test]
fn zoomed_out_the_floor_reaches_the_horizon_and_fades_into_the_sky_without_an_edge() {
    let mut renderer = renderer();
    let clip = bvh_studio::demo::demo_clip();
    let (view, camera) = view_from(
        &clip,
        0,
        bvh_studio::scene::view::DEFAULT_SUN_DIRECTION,
        |camera| {
            // Far enough out that any floor of limited size would end well short of the
            // horizon.
            camera.distance *= 60.0;
            camera.elevation_degrees = 6.0;
        },
    );
    let picture = renderer.render(&view).expect("renders");
    // The horizon is where the view's level direction vanishes.
    let forward = (camera.target - camera.eye()).with_y(0.0).normalize();
    let vanishing = view.clip_from_world * forward.extend(0.0);
    let horizon_row = ((vanishing.y / vanishing.w + 1.0) * 0.5 * HEIGHT as f32) as u32;
    assert!((20..HEIGHT - 20).contains(&horizon_row), "{horizon_row}");
    let level = |x: u32, y: u32| picture.pixel(x, y).map(i32::from);
    for x in (0..WIDTH).step_by(7) {
        // Across the horizon the picture changes smoothly: no row steps by more than the
        // sky's own gradient does there (an edge of the floor against the sky steps by tens).
        for y in horizon_row - 20..horizon_row + 20 {
            let (above, below) = (level(x, y), level(x, y + 1));
            let step = (0..3)
                .map(|c| (above[c] - below[c]).abs())
                .max()
                .unwrap_or(0);
            assert!(
                step <= 10,
                "an edge at ({x}, {y}): {above:?} then {below:?}"
            );
        }
    }
    // And it is the floor, not the sky, that reaches down to the bottom: its checker shows.
    let bottom: Vec<i32> = (0..WIDTH).map(|x| level(x, HEIGHT - 1)[1]).collect();
    let (darkest, lightest) = (bottom.iter().min(), bottom.iter().max());
    assert!(
        lightest
            .zip(darkest)
            .is_some_and(|(light, dark)| light - dark > 40),
        "no checker at the bottom: {darkest:?}..{lightest:?}"
    );
    assert_no_validation_messages(&renderer);
}

/// A session of the demo walk alone, as the window starts it.
fn demo_session(aspect: f32) -> bvh_studio::session::Session {
    bvh_studio::session::Session::new(
        vec![bvh_studio::session::NewCharacter::without_file(
            "demo",
            bvh_studio::demo::demo_clip(),
        )],
        aspect,
    )
}

/// The demo walk at frame 90 as the viewer's session draws it, with `trails` and `ghosts`.
fn session_view(
    trails: bvh_studio::scene::trails::TrailSettings,
    ghosts: bvh_studio::scene::trails::GhostSettings,
) -> SceneView {
    use bvh_studio::session::{DisplayCommand, PlaybackCommand};
    let aspect = WIDTH as f32 / HEIGHT as f32;
    let mut session = demo_session(aspect);
    session.apply(DisplayCommand::SetTrails(trails));
    session.apply(DisplayCommand::SetGhosts(ghosts));
    session.apply(PlaybackCommand::SeekFrame(90));
    session.update_poses();
    session.scene_view(aspect)
}

#[test]
fn trails_and_ghosts_render_as_their_golden_image_and_add_to_the_plain_picture() {
    use bvh_studio::scene::trails::{GhostSettings, GhostSpan, TrailJoints, TrailSettings};
    let mut renderer = renderer();
    let plain = renderer
        .render(&session_view(
            TrailSettings::default(),
            GhostSettings::default(),
        ))
        .expect("renders");
    let trails = TrailSettings {
        shown: true,
        joints: TrailJoints::HandsAndFeet,
        frames_each_side: Some(40),
    };
    let ghosts = GhostSettings {
        shown: true,
        span: GhostSpan::Around {
            count: 2,
            spacing: 15,
        },
    };
    let with_trails = renderer
        .render(&session_view(trails, GhostSettings::default()))
        .expect("renders");
    let with_ghosts = renderer
        .render(&session_view(TrailSettings::default(), ghosts))
        .expect("renders");
    let both = renderer
        .render(&session_view(trails, ghosts))
        .expect("renders");
    // Each adds pixels of its own to the plain picture; the ghosts leave some of the pixels
    // they cross showing what is behind (the dither), so they add less than solid limbs would.
    let (trail_share, _) = plain.difference(&with_trails, 24);
    let (ghost_share, _) = plain.difference(&with_ghosts, 24);
    assert!(trail_share > 0.002, "the trails change {trail_share}");
    assert!(ghost_share > 0.005, "the ghosts change {ghost_share}");
    let (both_share, _) = plain.difference(&both, 24);
    assert!(both_share >= trail_share.max(ghost_share));
    assert_matches_golden("trails_and_ghosts", &both);
    assert_no_validation_messages(&renderer);
}

#[test]
fn a_comparison_colours_the_limbs_as_its_golden_image() {
    use bvh_studio::session::compare::{CompareChoice, CompareWith};
    use bvh_studio::session::{DisplayCommand, NewCharacter, PlaybackCommand, Session};
    let mut renderer = renderer();
    let demo = bvh_studio::demo::demo_clip();
    // A take whose left thigh turns 30 degrees more, beside the walk.
    let mut take = demo.clone();
    let thigh = take.skeleton.find("LeftUpLeg").expect("a thigh");
    let column = take.skeleton.first_channel(thigh) + 1;
    for frame in 0..take.motion.frame_count() {
        take.motion.frame_mut(frame)[column] += 30.0;
    }
    let aspect = WIDTH as f32 / HEIGHT as f32;
    let mut session = Session::new(
        vec![
            NewCharacter::without_file("walk", demo),
            NewCharacter::without_file("take", take),
        ],
        aspect,
    );
    session.apply(PlaybackCommand::SeekFrame(60));
    session.update_poses();
    let plain = renderer
        .render(&session.scene_view(aspect))
        .expect("renders");
    session.apply(DisplayCommand::SetComparison(Some(CompareChoice {
        a: 0,
        b: CompareWith::Character(1),
        align_roots: false,
    })));
    session.update_poses();
    let coloured = renderer
        .render(&session.scene_view(aspect))
        .expect("renders");
    // Green limbs where the takes agree, red on the turned leg.
    let (mut green, mut red) = (0, 0);
    for y in 0..HEIGHT {
        for x in 0..WIDTH {
            let [r, g, b, _] = coloured.pixel(x, y);
            let (r, g, b) = (i32::from(r), i32::from(g), i32::from(b));
            green += usize::from(g > r + 40 && g > b + 40);
            red += usize::from(r > g + 60 && r > b + 60);
        }
    }
    assert!(green > 100 && red > 10, "{green} green, {red} red pixels");
    let (changed, _) = plain.difference(&coloured, 24);
    assert!(changed > 0.002, "{changed}");
    assert_matches_golden("compare_colours", &coloured);
    assert_no_validation_messages(&renderer);
}

//! End-to-end tests of the viewer window: the real program under Xvfb on lavapipe, driven by
//! real key and mouse events from xdotool and checked on screenshots of its window. Every
//! run has validation on; a validation message or a non-zero exit fails the test.

mod desktop;
mod hostile_files;

use std::path::PathBuf;
use std::time::Duration;

use desktop::{Display, Viewer, changed_fraction, character_pixels};

const SETTLE: Duration = Duration::from_millis(600);

fn data(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
        .display()
        .to_string()
}

/// A settings folder whose window size is `width` x `height`.
fn sized_config(width: u32, height: u32) -> tempfile::TempDir {
    let config = tempfile::tempdir().expect("temp folder");
    let folder = config.path().join("bvh-studio");
    std::fs::create_dir_all(&folder).expect("settings folder");
    std::fs::write(
        folder.join("settings.json"),
        format!(r#"{{"window_size": [{width}, {height}], "show_editor_panel": false}}"#),
    )
    .expect("settings written");
    config
}

/// A viewer whose window starts at `width` x `height` (through its remembered settings).
fn start_sized<'a>(display: &'a Display, args: &[&str], width: u32, height: u32) -> Viewer<'a> {
    Viewer::start_with_config(display, args, sized_config(width, height))
}

fn assert_clean_exit(viewer: Viewer<'_>) -> tempfile::TempDir {
    let (stderr, config) = viewer.close();
    assert!(
        !stderr.contains("validation"),
        "validation messages:\n{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    config
}

#[test]
fn it_starts_paused_and_space_plays_and_pauses() {
    let display = Display::start(1024, 768);
    let viewer = start_sized(&display, &[], 800, 600);
    let first = viewer.settled_screenshot(SETTLE);
    viewer.keep(&first, "paused");
    std::thread::sleep(Duration::from_secs(1));
    let second = viewer.screenshot();
    assert_eq!(
        changed_fraction(&first, &second, 0),
        0.0,
        "the picture changed while paused"
    );

    viewer.key("space");
    std::thread::sleep(Duration::from_millis(700));
    let playing_a = viewer.screenshot();
    std::thread::sleep(Duration::from_secs(1));
    let playing_b = viewer.screenshot();
    viewer.keep(&playing_b, "viewer");
    assert!(
        changed_fraction(&playing_a, &playing_b, 8) > 0.001,
        "nothing moved after Space"
    );

    viewer.key("space");
    let paused_again = viewer.settled_screenshot(SETTLE);
    std::thread::sleep(Duration::from_secs(1));
    assert_eq!(
        changed_fraction(&paused_again, &viewer.screenshot(), 0),
        0.0
    );
    assert!(
        changed_fraction(&first, &paused_again, 8) > 0.001,
        "playback did not move on"
    );
    assert_clean_exit(viewer);
}

#[test]
fn the_arrow_keys_zoom_and_orbit_the_camera() {
    let display = Display::start(1024, 768);
    let viewer = start_sized(&display, &[], 800, 600);
    let (width, height) = (viewer.screenshot().width, viewer.screenshot().height);
    let view = (width / 4, 40, width * 3 / 4 - 10, height - 160);
    let base = viewer.settled_screenshot(SETTLE);
    let base_area = character_pixels(&base, view);
    assert!(base_area > 200, "no character in view ({base_area} pixels)");

    viewer.key("Up");
    let closer = viewer.settled_screenshot(SETTLE);
    viewer.keep(&closer, "zoomed_in");
    let closer_area = character_pixels(&closer, view);
    assert!(
        closer_area as f64 > base_area as f64 * 1.08,
        "Up did not zoom in: {base_area} -> {closer_area} pixels"
    );
    viewer.key("Down");
    viewer.key("Down");
    let further = viewer.settled_screenshot(SETTLE);
    let further_area = character_pixels(&further, view);
    assert!(
        (further_area as f64) < base_area as f64 * 0.95,
        "Down did not zoom out: {base_area} -> {further_area} pixels"
    );
    viewer.key("Up");
    let back = viewer.settled_screenshot(SETTLE);
    assert!(
        changed_fraction(&base, &back, 40) < 0.01,
        "Up and Down do not cancel"
    );

    viewer.key("Right");
    let orbited = viewer.settled_screenshot(SETTLE);
    viewer.keep(&orbited, "orbited");
    assert!(
        changed_fraction(&base, &orbited, 8) > 0.01,
        "Right did not orbit"
    );
    viewer.key("Left");
    let returned = viewer.settled_screenshot(SETTLE);
    assert!(
        changed_fraction(&base, &returned, 40) < 0.01,
        "Left did not undo Right"
    );
    assert_clean_exit(viewer);
}

/// The part of `picture` at `(x, y, width, height)`.
fn crop(
    picture: &bvh_studio::render::Picture,
    (x0, y0, width, height): (u32, u32, u32, u32),
) -> bvh_studio::render::Picture {
    let mut rgba = Vec::with_capacity((width * height * 4) as usize);
    for y in y0..y0 + height {
        for x in x0..x0 + width {
            rgba.extend_from_slice(&picture.pixel(x, y));
        }
    }
    bvh_studio::render::Picture {
        width,
        height,
        rgba,
    }
}

/// Picks `path` in the file dialog opened by the button at `button` (window points): opens
/// the dialog's path field with `/`, replaces its text and submits it.
fn choose_in_dialog(viewer: &Viewer<'_>, button: (u32, u32), path: &str) {
    let before = viewer.settled_screenshot(SETTLE);
    viewer.click(button.0, button.1, 1);
    let dialog = viewer.wait_for_change(&before, 0.1);
    viewer.key("slash");
    viewer.wait_for_change(&dialog, 0.0005);
    viewer.key("ctrl+a");
    viewer.type_text(path);
    viewer.settled_screenshot(SETTLE);
    viewer.key("Return");
}

fn window_name(viewer: &Viewer<'_>) -> String {
    viewer
        .display
        .xdotool(&["getwindowname", &viewer.window.to_string()])
        .trim()
        .to_owned()
}

fn wait_for_name(viewer: &Viewer<'_>, expected: &str) {
    let started = std::time::Instant::now();
    while started.elapsed() < Duration::from_secs(30) {
        if window_name(viewer) == expected {
            return;
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    panic!(
        "the window is called `{}`, not `{expected}`: {}",
        window_name(viewer),
        viewer.stderr()
    );
}

/// Where the top bar's buttons are (the window's scale is 1 under Xvfb).
const CHOOSE_FILE_BUTTON: (u32, u32) = (48, 11);
const ADD_FILE_BUTTON: (u32, u32) = (133, 11);

#[test]
fn a_chosen_file_replaces_the_character_and_an_added_one_joins_it() {
    let display = Display::start(1024, 768);
    let viewer = start_sized(&display, &[], 800, 600);
    wait_for_name(&viewer, "bvh-studio — demo");
    let demo = viewer.settled_screenshot(SETTLE);
    choose_in_dialog(&viewer, CHOOSE_FILE_BUTTON, &data("z_up_figure.bvh"));
    wait_for_name(&viewer, "bvh-studio — z_up_figure.bvh");
    let chosen = viewer.settled_screenshot(SETTLE);
    viewer.keep(&chosen, "chosen_file");
    assert!(changed_fraction(&demo, &chosen, 8) > 0.01);
    choose_in_dialog(&viewer, ADD_FILE_BUTTON, &data("channel_orders.bvh"));
    wait_for_name(&viewer, "bvh-studio — z_up_figure.bvh, channel_orders.bvh");
    assert_clean_exit(viewer);
}

#[test]
fn a_bad_file_shows_its_error_and_keeps_the_scene() {
    let display = Display::start(1024, 768);
    let viewer = start_sized(&display, &[], 800, 600);
    wait_for_name(&viewer, "bvh-studio — demo");
    let before = viewer.settled_screenshot(SETTLE);
    viewer.keep(&before, "before_error");
    let bad = data("error_nan.bvh");
    choose_in_dialog(&viewer, CHOOSE_FILE_BUTTON, &bad);
    let started = std::time::Instant::now();
    while !viewer.stderr().contains("error") {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "no error reported"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    let with_error = viewer.settled_screenshot(SETTLE);
    viewer.keep(&with_error, "error_shown");
    assert!(
        changed_fraction(&before, &with_error, 8) > 0.005,
        "no error window"
    );
    let stderr = viewer.stderr();
    assert!(
        stderr.contains(&format!("{bad}:")) && stderr.contains(": error: "),
        "{stderr}"
    );
    assert_eq!(window_name(&viewer), "bvh-studio — demo");
    viewer.key("Escape");
    let after = viewer.settled_screenshot(SETTLE);
    viewer.keep(&after, "error_dismissed");
    // The 3D view is as it was (below the tooltip the pointer left on the button it clicked).
    let view = (240, 80, 540, 440);
    assert!(
        changed_fraction(&crop(&before, view), &crop(&after, view), 8) < 0.001,
        "the scene changed after a failed load"
    );
    assert_clean_exit(viewer);
}

/// Writes the demo walk into `folder` as `name`, its lengths times `scale` and its ground
/// `drop` (in the file's units) below zero.
fn write_walk(folder: &std::path::Path, name: &str, scale: f64, drop: f32) -> String {
    let clip = bvh_studio::motion::operations::scale(&bvh_studio::demo::demo_clip(), scale)
        .expect("a scale");
    let mut clip = clip;
    let root_y = clip
        .skeleton
        .channel_index(
            bvh_studio::motion::JointId::ROOT,
            bvh_studio::motion::Channel::PositionY,
        )
        .expect("a root height");
    for frame in 0..clip.motion.frame_count() {
        clip.motion.frame_mut(frame)[root_y] -= drop;
    }
    let path = folder.join(name);
    let text = bvh_studio::bvh::write_bvh(&clip, None, bvh_studio::bvh::FrameOrigin::New);
    std::fs::write(&path, text).expect("written");
    path.display().to_string()
}

#[test]
fn files_on_the_command_line_open_each_on_its_own_paused_and_framed_as_shown() {
    let display = Display::start(1024, 768);
    let folder = tempfile::tempdir().expect("temp");
    // A walk in metres, a missing file, the walk in centimetres with its ground 95 cm below
    // zero (as a Kinect take has it), and a bad file: the two walks open, side by side on the
    // floor at the first one's height, and both errors are listed.
    let metres = write_walk(folder.path(), "walk_m.bvh", 0.01, 0.0);
    let missing = folder.path().join("missing.bvh").display().to_string();
    let low = write_walk(folder.path(), "kinect_cm.bvh", 1.0, 95.0);
    let bad = data("error_nan.bvh");
    let viewer = start_sized(&display, &[&metres, &missing, &low, &bad], 800, 600);
    wait_for_name(&viewer, "bvh-studio — walk_m.bvh, kinect_cm.bvh");
    let with_errors = viewer.settled_screenshot(SETTLE);
    viewer.keep(&with_errors, "command_line_errors");
    let stderr = viewer.stderr();
    assert!(
        stderr.contains(&format!("{missing}: error: cannot read")),
        "{stderr}"
    );
    assert!(stderr.contains(&format!("{bad}:")), "{stderr}");
    viewer.key("Escape");
    let first = viewer.settled_screenshot(SETTLE);
    viewer.keep(&first, "command_line_stage");
    std::thread::sleep(Duration::from_secs(1));
    assert_eq!(
        changed_fraction(&first, &viewer.screenshot(), 0),
        0.0,
        "paused at frame 0"
    );
    // Framed as shown: the walks, a person's height at the common height, are drawn large
    // from the start (the second, orange, over the first), not as the few pixels the metres
    // make when framed by the centimetres' numbers.
    let (width, height) = (first.width, first.height);
    let mut orange = 0;
    for y in 40..height - 160 {
        for x in width / 4..width {
            let [r, g, b, _] = first.pixel(x, y);
            if r as i32 > g as i32 + 40 && r as i32 > b as i32 + 80 {
                orange += 1;
            }
        }
    }
    assert!(orange > 300, "the walks cover only {orange} pixels");
    assert_clean_exit(viewer);
}

/// The viewport's top middle shows the sky: drawn, not black or stale. The view starts
/// below the top bar, which a narrow window wraps onto more rows.
fn shows_sky(picture: &bvh_studio::render::Picture) -> bool {
    (30..picture.height / 2).any(|y| {
        let [r, g, b, _] = picture.pixel(picture.width * 2 / 3, y);
        b > 150 && b > r && r > 60 && g > 60
    })
}

#[test]
fn resizing_and_hiding_the_window_keep_it_drawing() {
    let display = Display::start(1024, 768);
    let viewer = start_sized(&display, &[], 800, 600);
    for (width, height) in [(640, 420), (1000, 720), (400, 300)] {
        viewer.resize(width, height);
        let started = std::time::Instant::now();
        let picture = loop {
            let picture = viewer.settled_screenshot(SETTLE);
            if (picture.width, picture.height) == (width, height) && shows_sky(&picture) {
                break picture;
            }
            assert!(
                started.elapsed() < Duration::from_secs(30),
                "not redrawn at {width}x{height}: {}",
                viewer.stderr()
            );
        };
        viewer.keep(&picture, &format!("resized_{width}x{height}"));
    }
    let id = viewer.window.to_string();
    display.xdotool(&["windowunmap", "--sync", &id]);
    std::thread::sleep(Duration::from_millis(500));
    display.xdotool(&["windowmap", "--sync", &id]);
    viewer.key("space");
    std::thread::sleep(Duration::from_millis(800));
    let a = viewer.screenshot();
    std::thread::sleep(Duration::from_millis(800));
    let b = viewer.screenshot();
    assert!(shows_sky(&b));
    assert!(
        changed_fraction(&a, &b, 8) > 0.001,
        "not playing after being shown again"
    );
    assert_clean_exit(viewer);
}

#[test]
fn a_lost_device_is_rebuilt_and_drawing_goes_on() {
    let display = Display::start(1024, 768);
    let viewer = Viewer::start_with_env(
        &display,
        &[],
        sized_config(800, 600),
        &[("BVH_STUDIO_SIMULATE_DEVICE_LOSS", "10")],
    );
    // Playing draws frame after frame; the tenth finds the device lost.
    viewer.key("space");
    let started = std::time::Instant::now();
    while !viewer.stderr().contains("the GPU device was lost") {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "no device loss"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    std::thread::sleep(Duration::from_millis(500));
    let a = viewer.screenshot();
    std::thread::sleep(Duration::from_millis(800));
    let b = viewer.screenshot();
    viewer.keep(&b, "after_device_loss");
    assert!(shows_sky(&b), "nothing drawn after the device was rebuilt");
    assert!(
        changed_fraction(&a, &b, 8) > 0.001,
        "playback stopped with the device"
    );
    assert_clean_exit(viewer);
}

#[test]
fn the_characters_panel_hides_and_removes_a_character() {
    let display = Display::start(1024, 768);
    let viewer = start_sized(&display, &[], 800, 600);
    let view = (240, 40, 540, 460);
    let shown = viewer.settled_screenshot(SETTLE);
    assert!(character_pixels(&shown, view) > 200);
    // The character's first row (under the common-height box): the visibility box, then
    // (below the Scale and the Up rows) the Remove button, under a top bar of two rows at this
    // width.
    viewer.click(15, 100, 1);
    let hidden = viewer.wait_for_change(&shown, 0.001);
    assert_eq!(
        character_pixels(&hidden, view),
        0,
        "still drawn when hidden"
    );
    viewer.click(15, 100, 1);
    let again = viewer.wait_for_change(&hidden, 0.001);
    assert!(
        character_pixels(&again, view) > 200,
        "not drawn when shown again"
    );
    viewer.click(129, 163, 1);
    wait_for_name(&viewer, "bvh-studio");
    let removed = viewer.settled_screenshot(SETTLE);
    assert_eq!(character_pixels(&removed, view), 0);
    assert_clean_exit(viewer);
}

/// Where the editor panel's tree lists LeftUpLeg (second): points left of the window's right
/// edge, and down from its top.
const TREE_LEFT_UP_LEG: (u32, u32) = (311, 151);
/// Where the inspector's second channel row (Xrotation) has the result's drag value, the same
/// way.
const X_ROTATION_RESULT: (u32, u32) = (180, 563);
/// The editor panel's handle choices "Rotate" and "Off", the same way.
const ROTATE_HANDLE: (u32, u32) = (210, 79);
const NO_HANDLE: (u32, u32) = (111, 79);

/// A settings folder for a window of `width` x `height` with the editor panel open.
fn editor_config(width: u32, height: u32) -> tempfile::TempDir {
    let config = sized_config(width, height);
    std::fs::write(
        config.path().join("bvh-studio/settings.json"),
        format!(r#"{{"window_size": [{width}, {height}], "show_editor_panel": true}}"#),
    )
    .expect("settings written");
    config
}

/// The window size of the editing tests (the constants above are for it).
const EDITOR_WINDOW: (u32, u32) = (1200, 760);

/// Opens the demo in an [`EDITOR_WINDOW`] with the editor panel and selects LeftUpLeg in its
/// tree; returns the viewer and what it shows then.
fn editing_left_thigh(display: &Display) -> (Viewer<'_>, bvh_studio::render::Picture) {
    let (width, height) = EDITOR_WINDOW;
    let viewer = Viewer::start_with_config(display, &[], editor_config(width, height));
    wait_for_name(&viewer, "bvh-studio — demo");
    let before = viewer.settled_screenshot(SETTLE);
    viewer.click(width - TREE_LEFT_UP_LEG.0, TREE_LEFT_UP_LEG.1, 1);
    let selected = viewer.wait_for_change(&before, 0.001);
    (viewer, selected)
}

/// Drags the selected joint's Xrotation result in the inspector of an [`EDITOR_WINDOW`]
/// showing `selected`, then moves the pointer away, onto the status line (a click in the view
/// would pick).
fn tweak_thigh_x_rotation(viewer: &Viewer<'_>, selected: &bvh_studio::render::Picture) {
    let (width, height) = EDITOR_WINDOW;
    viewer.drag(
        (width - X_ROTATION_RESULT.0, X_ROTATION_RESULT.1),
        (width - X_ROTATION_RESULT.0 + 80, X_ROTATION_RESULT.1),
        1,
    );
    viewer.wait_for_change(selected, 0.001);
    viewer.click(400, height - 10, 1);
}

/// Asserts that `saved` is the demo with LeftUpLeg's Xrotation keyed away from the capture at
/// frame 0, and the capture past the falloff.
fn assert_thigh_keyed_at_frame_zero(saved: &std::path::Path) {
    let reread = bvh_studio::bvh::read_file(saved).expect("the saved file reads");
    let demo = bvh_studio::demo::demo_clip();
    let skeleton = &reread.clip.skeleton;
    let joint = skeleton.find("LeftUpLeg").expect("joint");
    let channel = skeleton
        .channel_index(joint, bvh_studio::motion::Channel::RotationX)
        .expect("channel");
    assert!(
        (reread.clip.motion.frame(0)[channel] - demo.motion.frame(0)[channel]).abs() > 1.0,
        "the key did not reach the file"
    );
    assert_eq!(reread.clip.motion.frame(100), demo.motion.frame(100));
}

/// How long a file dialog is given, once it shows, to focus its name field.
const DIALOG_FOCUS_WAIT: Duration = Duration::from_millis(400);

/// Types `path` into the save dialog that a key or click has just opened over a window
/// showing `shown`, once the dialog has drawn, read its folder and settled (a window that is
/// slow with large files draws a few frames a second), and presses Return.
fn name_in_save_dialog(
    viewer: &Viewer<'_>,
    path: &std::path::Path,
    shown: &bvh_studio::render::Picture,
) {
    viewer.wait_for_change(shown, 0.05);
    std::thread::sleep(DIALOG_FOCUS_WAIT);
    let dialog = viewer.settled_screenshot(SETTLE);
    viewer.key("ctrl+a");
    viewer.type_text(&path.display().to_string());
    viewer.wait_for_change(&dialog, 0.0005);
    viewer.key("Return");
}

/// Saves the active character with Ctrl+Shift+S through the file dialog to `path`, from a
/// window showing `shown`, and waits until the title names the new file.
fn save_as(viewer: &Viewer<'_>, path: &std::path::Path, shown: &bvh_studio::render::Picture) {
    viewer.key("ctrl+shift+s");
    name_in_save_dialog(viewer, path, shown);
    let name = path.file_name().expect("a file name").to_string_lossy();
    wait_for_name(viewer, &format!("bvh-studio — {name}"));
}

/// The pixels that differ clearly between `a` and `b` within `area` (`left, top, right,
/// bottom`).
fn differing(
    a: &bvh_studio::render::Picture,
    b: &bvh_studio::render::Picture,
    area: (u32, u32, u32, u32),
) -> impl Iterator<Item = (u32, u32)> {
    (area.1..area.3)
        .flat_map(move |y| (area.0..area.2).map(move |x| (x, y)))
        .filter(move |&(x, y)| {
            let (p, q) = (a.pixel(x, y), b.pixel(x, y));
            p.iter().zip(q).any(|(p, q)| p.abs_diff(q) > 24)
        })
}

/// How many pixels differ clearly between `a` and `b` within `area`.
fn differing_pixels(
    a: &bvh_studio::render::Picture,
    b: &bvh_studio::render::Picture,
    area: (u32, u32, u32, u32),
) -> usize {
    differing(a, b, area).count()
}

/// The box `(left, top, right, bottom)` around the pixels that differ between `a` and `b`
/// within `area`.
fn changed_box(
    a: &bvh_studio::render::Picture,
    b: &bvh_studio::render::Picture,
    area: (u32, u32, u32, u32),
) -> (u32, u32, u32, u32) {
    let found = differing(a, b, area).fold((u32::MAX, u32::MAX, 0, 0), |found, (x, y)| {
        (
            found.0.min(x),
            found.1.min(y),
            found.2.max(x),
            found.3.max(y),
        )
    });
    assert!(
        found.0 < found.2 && found.1 < found.3,
        "nothing changed in {area:?}"
    );
    found
}

#[test]
fn the_rotation_handle_turns_a_joint_and_its_key_moves_along_the_timeline() {
    let display = Display::start(1280, 800);
    let (width, height) = EDITOR_WINDOW;
    let (viewer, _) = editing_left_thigh(&display);
    viewer.click(400, height - 10, 1);
    let with_handle = viewer.settled_screenshot(SETTLE);
    // Hiding the handle shows where its rings are: the outer one is the view ring.
    viewer.click(width - NO_HANDLE.0, NO_HANDLE.1, 1);
    viewer.wait_for_change(&with_handle, 0.001);
    viewer.click(400, height - 10, 1);
    let without = viewer.settled_screenshot(SETTLE);
    let view = (0, 30, width - 400, height - 110);
    let (left, top, right, bottom) = changed_box(&with_handle, &without, view);
    viewer.click(width - ROTATE_HANDLE.0, ROTATE_HANDLE.1, 1);
    viewer.wait_for_change(&without, 0.001);
    let centre = ((left + right) as f32 / 2.0, (top + bottom) as f32 / 2.0);
    let radius = (right - left) as f32 / 2.0 - 1.0;
    assert!((60.0..120.0).contains(&radius), "ring radius {radius}");
    // A quarter turn counter-clockwise along the view ring, from its right-hand point up to
    // its top: the thigh turns a quarter turn about the line of sight.
    let path: Vec<(f32, f32)> = (0..=18)
        .map(|step| {
            let angle = step as f32 / 18.0 * std::f32::consts::FRAC_PI_2;
            (
                centre.0 + radius * angle.cos(),
                centre.1 - radius * angle.sin(),
            )
        })
        .collect();
    let shown = viewer.settled_screenshot(SETTLE);
    viewer.drag_along(&path, 1);
    let turned = viewer.wait_for_change(&shown, 0.001);
    viewer.click(400, height - 10, 1);
    viewer.key("k");
    wait_for_name(&viewer, "bvh-studio — demo •");
    // The key's marker is at frame 0 of the timeline: drag it about a third of the way on.
    let marker_y = height - 32;
    viewer.drag((12, marker_y), (width / 3, marker_y), 1);
    let moved = viewer.wait_for_change(&turned, 0.0005);

    let folder = tempfile::tempdir().expect("temp");
    let saved = folder.path().join("turned.bvh");
    save_as(&viewer, &saved, &moved);
    let reread = bvh_studio::bvh::read_file(&saved).expect("the saved file reads");
    let demo = bvh_studio::demo::demo_clip();
    let skeleton = &reread.clip.skeleton;
    let thigh = skeleton.find("LeftUpLeg").expect("joint");
    let first = skeleton.first_channel(thigh);
    let rotation_of = |row: &[f32]| {
        let channels: Vec<(usize, f32)> = skeleton
            .joint(thigh)
            .channels
            .iter()
            .enumerate()
            .map(|(offset, channel)| (channel.axis(), row[first + offset]))
            .collect();
        bvh_studio::motion::rotation::quat_from_rotation_channels(&channels)
    };
    let turn_at = |frame: usize| {
        rotation_of(reread.clip.motion.frame(frame))
            .angle_between(rotation_of(demo.motion.frame(frame)))
            .to_degrees()
    };
    // The key left frame 0 for about frame 120, where the thigh is turned a quarter turn.
    assert_eq!(reread.clip.motion.frame(0), demo.motion.frame(0));
    let key_frame = (0..reread.clip.motion.frame_count())
        .max_by(|&a, &b| turn_at(a).total_cmp(&turn_at(b)))
        .expect("frames");
    assert!(
        (100..140).contains(&key_frame),
        "the key is at frame {key_frame}"
    );
    let turn = turn_at(key_frame);
    assert!((60.0..120.0).contains(&turn), "turned {turn} degrees");
    assert_clean_exit(viewer);
}

#[test]
fn a_new_character_gets_a_joint_from_the_tree_and_is_saved() {
    let display = Display::start(1280, 800);
    let (width, height) = EDITOR_WINDOW;
    let viewer = Viewer::start_with_config(&display, &[], editor_config(width, height));
    wait_for_name(&viewer, "bvh-studio — demo");
    // New… in the top bar, then Create in the window that opens in the middle.
    let before = viewer.settled_screenshot(SETTLE);
    viewer.click(197, 11, 1);
    viewer.wait_for_change(&before, 0.005);
    viewer.click(width / 2 - 140, height / 2 + 58, 1);
    wait_for_name(&viewer, "bvh-studio — new humanoid");
    // Right-click LeftToeBase (fourth in the tree) and choose Add child.
    let (toe_x, toe_y) = (width - 270, 214);
    let created = viewer.settled_screenshot(SETTLE);
    viewer.click(toe_x, toe_y, 3);
    viewer.wait_for_change(&created, 0.0005);
    viewer.click(toe_x + 35, toe_y + 16, 1);
    wait_for_name(&viewer, "bvh-studio — new humanoid •");
    viewer.click(400, height - 10, 1);
    viewer.key("ctrl+z");
    wait_for_name(&viewer, "bvh-studio — new humanoid");
    viewer.key("ctrl+y");
    wait_for_name(&viewer, "bvh-studio — new humanoid •");
    let added = viewer.settled_screenshot(SETTLE);
    viewer.keep(&added, "creator");

    let folder = tempfile::tempdir().expect("temp");
    let saved = folder.path().join("built.bvh");
    save_as(&viewer, &saved, &added);
    let reread = bvh_studio::bvh::read_file(&saved).expect("the saved file reads");
    let skeleton = &reread.clip.skeleton;
    let template = bvh_studio::edit::Template::Humanoid.skeleton();
    assert_eq!(skeleton.joints().len(), template.joints().len() + 1);
    let joint = skeleton.find("Joint").expect("the added joint");
    let toe = skeleton.find("LeftToeBase").expect("the toe");
    assert_eq!(skeleton.joint(joint).parent, Some(toe));
    assert!(
        skeleton
            .children(joint)
            .any(|child| skeleton.joint(child).is_end_site),
        "the new leaf has no End Site"
    );
    assert!(
        !skeleton
            .children(toe)
            .any(|child| skeleton.joint(child).is_end_site),
        "the toe kept its End Site"
    );
    assert_eq!(reread.clip.motion.frame_count(), 60);
    assert!((reread.clip.motion.frame_time_secs() - 1.0 / 30.0).abs() < 1e-6);
    assert_clean_exit(viewer);
}

#[test]
fn a_joint_is_edited_keyed_undone_redone_and_saved_as_a_new_file() {
    let display = Display::start(1280, 800);
    let (_, height) = EDITOR_WINDOW;
    let (viewer, selected) = editing_left_thigh(&display);
    tweak_thigh_x_rotation(&viewer, &selected);
    let unkeyed = viewer.settled_screenshot(SETTLE);
    // The start of the timeline, where frame 0's key marker goes.
    let marker_area = (0, height - 50, 60, height - 20);
    let marker_pixels =
        |picture: &bvh_studio::render::Picture| differing_pixels(picture, &unkeyed, marker_area);
    viewer.key("k");
    wait_for_name(&viewer, "bvh-studio — demo •");
    let keyed = viewer.settled_screenshot(SETTLE);
    assert!(marker_pixels(&keyed) > 10, "no key marker on the timeline");
    viewer.key("ctrl+z");
    wait_for_name(&viewer, "bvh-studio — demo");
    let undone = viewer.settled_screenshot(SETTLE);
    assert_eq!(marker_pixels(&undone), 0, "the marker stayed after undo");
    viewer.key("ctrl+y");
    wait_for_name(&viewer, "bvh-studio — demo •");
    let keyed = viewer.settled_screenshot(SETTLE);
    assert!(marker_pixels(&keyed) > 10, "no key marker after redo");
    viewer.keep(&keyed, "editor");

    let folder = tempfile::tempdir().expect("temp");
    let saved = folder.path().join("edited.bvh");
    save_as(&viewer, &saved, &keyed);
    assert_thigh_keyed_at_frame_zero(&saved);
    // The file saved is in Recent at once, while the window is still open.
    let settings = viewer
        .config
        .path()
        .join("state")
        .join("bvh-studio")
        .join("settings.json");
    let remembered = std::fs::read_to_string(&settings).expect("the settings, written at once");
    let saved_as_json = serde_json::to_string(&saved).expect("a path in JSON");
    assert!(
        remembered.contains(&saved_as_json),
        "{} is not in Recent: {remembered}",
        saved.display()
    );
    assert_clean_exit(viewer);
}

/// Where the characters panel lists the second character's name, in an [`EDITOR_WINDOW`]:
/// points right of the window's left edge and down from its top.
const SECOND_CHARACTER_NAME: (u32, u32) = (105, 208);

#[test]
fn a_click_on_nothing_keeps_the_second_characters_edits_in_reach() {
    let display = Display::start(1280, 800);
    let (width, height) = EDITOR_WINDOW;
    // Two takes of the demo as files, the second to be edited.
    let folder = tempfile::tempdir().expect("temp");
    let demo = bvh_studio::bvh::write_bvh(
        &bvh_studio::demo::demo_clip(),
        None,
        bvh_studio::bvh::FrameOrigin::New,
    );
    let (first, second) = (folder.path().join("a.bvh"), folder.path().join("b.bvh"));
    std::fs::write(&first, &demo).expect("written");
    std::fs::write(&second, &demo).expect("written");
    let viewer = Viewer::start_with_config(
        &display,
        &[&first.display().to_string(), &second.display().to_string()],
        editor_config(width, height),
    );
    wait_for_name(&viewer, "bvh-studio — a.bvh, b.bvh");
    let both = viewer.settled_screenshot(SETTLE);
    // Edit the second: its name in the characters panel, its thigh in the tree, K.
    viewer.click(SECOND_CHARACTER_NAME.0, SECOND_CHARACTER_NAME.1, 1);
    let second_active = viewer.wait_for_change(&both, 0.0005);
    viewer.click(width - TREE_LEFT_UP_LEG.0, TREE_LEFT_UP_LEG.1, 1);
    viewer.wait_for_change(&second_active, 0.0005);
    viewer.click(400, height - 10, 1);
    viewer.key("k");
    wait_for_name(&viewer, "bvh-studio — a.bvh, b.bvh •");
    let keyed = viewer.settled_screenshot(SETTLE);
    viewer.keep(&keyed, "second_character_edited");
    // A click on the sky lets the joint go; the second stays the one edited, so Undo undoes
    // its key (it once switched to the first, where Undo had nothing to do).
    viewer.click(420, 60, 1);
    viewer.wait_for_change(&keyed, 0.0005);
    viewer.key("ctrl+z");
    wait_for_name(&viewer, "bvh-studio — a.bvh, b.bvh");
    viewer.key("ctrl+y");
    wait_for_name(&viewer, "bvh-studio — a.bvh, b.bvh •");
    let redone = viewer.settled_screenshot(SETTLE);
    // Save As saves the second (the first keeps its name and its file).
    let saved = folder.path().join("b edited.bvh");
    viewer.key("ctrl+shift+s");
    let dialog = viewer.wait_for_change(&redone, 0.05);
    viewer.key("ctrl+a");
    viewer.type_text(&saved.display().to_string());
    viewer.wait_for_change(&dialog, 0.0005);
    viewer.key("Return");
    wait_for_name(&viewer, "bvh-studio — a.bvh, b edited.bvh");
    assert_eq!(std::fs::read(&first).expect("a.bvh"), demo);
    assert!(bvh_studio::bvh::read_file(&saved).is_ok());
    assert_clean_exit(viewer);
}

#[test]
fn closing_with_unsaved_edits_asks_first() {
    let display = Display::start(1280, 800);
    let (width, height) = EDITOR_WINDOW;
    let (mut viewer, _) = editing_left_thigh(&display);
    viewer.click(400, height - 10, 1);
    // Key every channel of the selected joint: an edit, though no value changed.
    viewer.key("k");
    wait_for_name(&viewer, "bvh-studio — demo •");
    let copies = recovery_folder(viewer.config.path());
    wait_until("no recovery copy of the edit", &viewer, || {
        recovery_copies(&copies).len() == 1
    });
    let edited = viewer.settled_screenshot(SETTLE);
    viewer.request_close();
    let asked = viewer.wait_for_change(&edited, 0.005);
    viewer.keep(&asked, "unsaved_edits_question");
    std::thread::sleep(Duration::from_secs(1));
    assert!(viewer.is_running(), "the window closed without asking");
    // The question's buttons: Save and go on (no file yet), Discard edits, Cancel.
    viewer.click(width / 2 - 20, height / 2 + 26, 1);
    let (stderr, _config) = viewer.wait_for_exit();
    assert!(!stderr.contains("validation"), "{stderr}");
    assert!(
        recovery_copies(&copies).is_empty(),
        "Discard left the recovery copy"
    );
}

#[test]
fn clicking_a_limb_in_the_view_selects_its_joint() {
    let display = Display::start(1280, 800);
    let (width, height) = (1200, 760);
    let viewer = Viewer::start_with_config(&display, &[], editor_config(width, height));
    wait_for_name(&viewer, "bvh-studio — demo");
    let before = viewer.settled_screenshot(SETTLE);
    // The character's blue pixels: click the middle of them.
    let view = (230, 24, 580, 660);
    let (mut sum_x, mut sum_y, mut count) = (0u64, 0u64, 0u64);
    for y in view.1..view.1 + view.3 {
        for x in view.0..view.0 + view.2 {
            let [r, _, b, _] = before.pixel(x, y);
            if r < 115 && b as i32 > r as i32 + 30 {
                sum_x += u64::from(x);
                sum_y += u64::from(y);
                count += 1;
            }
        }
    }
    assert!(count > 200, "no character in view");
    let centre = ((sum_x / count) as u32, (sum_y / count) as u32);
    viewer.click(centre.0, centre.1, 1);
    let picked = viewer.wait_for_change(&before, 0.001);
    viewer.keep(&picked, "picked");
    // The inspector opened: its heading and channel grid fill the panel's lower half.
    let panel = crop(&picked, (width - 380, 380, 370, 200));
    let empty = crop(&before, (width - 380, 380, 370, 200));
    assert!(
        changed_fraction(&panel, &empty, 8) > 0.02,
        "nothing was selected"
    );
    // A click on empty sky clears the selection again.
    viewer.click(300, 60, 1);
    let cleared = viewer.wait_for_change(&picked, 0.001);
    let panel = crop(&cleared, (width - 380, 380, 370, 200));
    assert!(
        changed_fraction(&panel, &empty, 8) < 0.001,
        "the selection stayed"
    );
    assert_clean_exit(viewer);
}

/// Waits until the window's title is `loaded` or its messages gain an error (then dismissed
/// with Escape); says which.
fn wait_for_load_or_error(viewer: &Viewer<'_>, loaded: &str, errors_before: usize) -> bool {
    let started = std::time::Instant::now();
    while started.elapsed() < Duration::from_secs(120) {
        if window_name(viewer) == loaded {
            return true;
        }
        if viewer.stderr().matches(": error: ").count() > errors_before {
            viewer.settled_screenshot(SETTLE);
            viewer.key("Escape");
            return false;
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    panic!(
        "neither `{loaded}` nor an error after two minutes: `{}` {}",
        window_name(viewer),
        viewer.stderr()
    );
}

#[test]
fn hostile_files_on_the_command_line_open_or_show_an_error_and_the_window_draws_on() {
    let display = Display::start(1280, 800);
    let folder = tempfile::tempdir().expect("temp");
    for file in [
        hostile_files::deep_skeleton(200_000),
        hostile_files::wide_header_over_near_empty_rows(10_000, 2_000_000),
        hostile_files::long_number_token(20 << 20),
    ] {
        let path = file.write_into(folder.path()).display().to_string();
        let (width, height) = EDITOR_WINDOW;
        // Within 2 GB of address space, as the issue that found these files asks.
        let mut viewer = Viewer::start_with_memory_limit(
            &display,
            &[&path],
            editor_config(width, height),
            2_000_000,
        );
        let loaded = wait_for_load_or_error(&viewer, &format!("bvh-studio — {}.bvh", file.name), 0);
        // The window still draws and answers: Right orbits the view.
        let shown = viewer.settled_screenshot(SETTLE);
        viewer.keep(&shown, &format!("hostile_{}", file.name));
        // A file on stage orbits on Right (a frame of 200 000 joints takes a second in a
        // debug build on lavapipe); an empty stage opens the file dialog.
        if loaded {
            viewer.key("Right");
            viewer.wait_for_change(&shown, 0.01);
        } else {
            viewer.click(CHOOSE_FILE_BUTTON.0, CHOOSE_FILE_BUTTON.1, 1);
            viewer.wait_for_change(&shown, 0.05);
            viewer.key("Escape");
        }
        assert!(viewer.is_running(), "{}: the window went down", file.name);
        let stderr = viewer.stderr();
        assert!(!stderr.contains("panicked"), "{}: {stderr}", file.name);
        if !loaded {
            assert!(stderr.contains(&format!("{path}:")), "{stderr}");
        }
        assert_clean_exit(viewer);
    }
}

#[test]
fn hostile_files_added_beside_unsaved_edits_leave_the_edits_intact() {
    let display = Display::start(1280, 800);
    let (width, _) = EDITOR_WINDOW;
    let (viewer, selected) = editing_left_thigh(&display);
    tweak_thigh_x_rotation(&viewer, &selected);
    viewer.key("k");
    wait_for_name(&viewer, "bvh-studio — demo •");

    let folder = tempfile::tempdir().expect("temp");
    let mut title_names = vec!["demo".to_owned()];
    for file in [
        hostile_files::long_joint_name(20 << 20),
        hostile_files::deep_skeleton(200_000),
        hostile_files::long_keyword_token(20 << 20),
        hostile_files::wide_header_over_near_empty_rows(10_000, 2_000_000),
    ] {
        let path = file.write_into(folder.path()).display().to_string();
        let errors_before = viewer.stderr().matches(": error: ").count();
        choose_in_dialog(&viewer, ADD_FILE_BUTTON, &path);
        let mut expected = title_names.clone();
        expected.push(format!("{}.bvh", file.name));
        let expected_title = format!("bvh-studio — {} •", expected.join(", "));
        if wait_for_load_or_error(&viewer, &expected_title, errors_before) {
            title_names = expected;
        }
        wait_for_name(
            &viewer,
            &format!("bvh-studio — {} •", title_names.join(", ")),
        );
    }
    assert_eq!(
        title_names.len(),
        3,
        "the deep and the wide file open, the others are errors: {title_names:?}"
    );
    // The demo's edits are still there: select its thigh again and save it.
    let shown = viewer.settled_screenshot(SETTLE);
    viewer.keep(&shown, "hostile_added");
    let saved = folder.path().join("edited.bvh");
    viewer.click(width - TREE_LEFT_UP_LEG.0, TREE_LEFT_UP_LEG.1, 1);
    let reselected = viewer.settled_screenshot(SETTLE);
    viewer.key("ctrl+shift+s");
    name_in_save_dialog(&viewer, &saved, &reselected);
    title_names[0] = "edited.bvh".to_owned();
    wait_for_name(&viewer, &format!("bvh-studio — {}", title_names.join(", ")));
    assert_thigh_keyed_at_frame_zero(&saved);
    // Saved, nothing is left unsaved: the window closes without asking.
    assert_clean_exit(viewer);
}

/// The recovery folder of a settings folder made by the harness (Linux: the state folder).
fn recovery_folder(config: &std::path::Path) -> PathBuf {
    config.join("state/bvh-studio/recovery")
}

/// The recovery copies (not those set aside) in `folder`.
fn recovery_copies(folder: &std::path::Path) -> Vec<PathBuf> {
    let mut copies: Vec<PathBuf> = std::fs::read_dir(folder)
        .map(|entries| {
            entries
                .filter_map(Result::ok)
                .map(|entry| entry.path())
                .filter(|path| path.to_string_lossy().ends_with(".recovery.json"))
                .collect()
        })
        .unwrap_or_default();
    copies.sort();
    copies
}

/// Waits until `done` holds, for up to 30 s.
fn wait_until(what: &str, viewer: &Viewer<'_>, done: impl Fn() -> bool) {
    let started = std::time::Instant::now();
    while !done() {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "{what}: {}",
            viewer.stderr()
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// Where the recovery window's buttons are when it offers one document: Recover, Discard
/// (window points from the window's centre).
const RECOVER_BUTTON: (i32, i32) = (96, 26);
const DISCARD_BUTTON: (i32, i32) = (157, 26);
/// Its OK button under the copies that cannot be used, with one offer above them.
const PROBLEMS_OK_BUTTON: (i32, i32) = (-171, 94);

fn from_centre(viewer: &Viewer<'_>, (dx, dy): (i32, i32)) -> (u32, u32) {
    let picture = viewer.screenshot();
    (
        (picture.width as i32 / 2 + dx) as u32,
        (picture.height as i32 / 2 + dy) as u32,
    )
}

#[test]
fn the_recovery_window_discards_a_copy_and_sets_aside_an_unreadable_one() {
    use bvh_studio::session::recovery::{RecoveryBase, RecoveryCopy};
    let display = Display::start(1280, 800);
    let (width, height) = EDITOR_WINDOW;
    let config = editor_config(width, height);
    let folder = recovery_folder(config.path());
    std::fs::create_dir_all(&folder).expect("recovery folder");
    // A copy of the demo with one key, left by a process that is gone, and a damaged one.
    let mut document = bvh_studio::edit::Document::new(bvh_studio::demo::demo_clip());
    document
        .apply(bvh_studio::edit::EditCommand::SetKey {
            channel: 10,
            frame: 3,
            value: 20.0,
            interpolation: bvh_studio::edit::Interpolation::Smooth,
        })
        .expect("a key");
    let copy = RecoveryCopy::of_document(
        "demo".to_owned(),
        None,
        RecoveryBase::Demo,
        &document,
        1_800_000_000,
    );
    copy.write(&folder.join("4000000000-1-d0.recovery.json"))
        .expect("written");
    let damaged = folder.join("4000000000-1-d1.recovery.json");
    std::fs::write(&damaged, &copy.to_bytes()[..60]).expect("written");

    let viewer = Viewer::start_with_config(&display, &[], config);
    wait_for_name(&viewer, "bvh-studio — demo");
    let asked = viewer.settled_screenshot(SETTLE);
    viewer.keep(&asked, "recovery_window");
    let aside = folder.join("4000000000-1-d1.recovery.json.unreadable");
    wait_until("the damaged copy was not set aside", &viewer, || {
        aside.exists()
    });
    assert!(!damaged.exists());
    let ok = from_centre(&viewer, PROBLEMS_OK_BUTTON);
    viewer.click(ok.0, ok.1, 1);
    let dismissed = viewer.wait_for_change(&asked, 0.001);
    viewer.keep(&dismissed, "recovery_window_dismissed");
    let discard = from_centre(&viewer, DISCARD_BUTTON);
    viewer.click(discard.0, discard.1, 1);
    wait_until("Discard left the copy", &viewer, || {
        recovery_copies(&folder).is_empty()
    });
    let discarded = viewer.wait_for_change(&dismissed, 0.005);
    viewer.keep(&discarded, "recovery_window_discarded");
    assert_eq!(window_name(&viewer), "bvh-studio — demo");
    assert!(aside.exists(), "the unreadable copy was deleted");
    assert_clean_exit(viewer);
}

/// Makes the same edits in a window showing `take.bvh` (the demo's skeleton): types a value
/// into LeftUpLeg's X rotation and keys it, adds a joint under LeftToeBase from the tree's
/// menu, and undoes that, leaving it to redo.
fn edit_take(viewer: &Viewer<'_>) {
    let (width, height) = EDITOR_WINDOW;
    let before = viewer.settled_screenshot(SETTLE);
    viewer.click(width - TREE_LEFT_UP_LEG.0, TREE_LEFT_UP_LEG.1, 1);
    let selected = viewer.wait_for_change(&before, 0.001);
    // A click on the drag value edits it as text.
    viewer.click(width - X_ROTATION_RESULT.0, X_ROTATION_RESULT.1, 1);
    let editing = viewer.wait_for_change(&selected, 0.0001);
    viewer.key("ctrl+a");
    viewer.type_text("37.25");
    viewer.wait_for_change(&editing, 0.0001);
    viewer.key("Return");
    viewer.click(400, height - 10, 1);
    viewer.key("k");
    wait_for_name(viewer, "bvh-studio — take.bvh •");
    let keyed = viewer.settled_screenshot(SETTLE);
    let (toe_x, toe_y) = (width - 270, 214);
    viewer.click(toe_x, toe_y, 3);
    let menu = viewer.wait_for_change(&keyed, 0.0005);
    viewer.click(toe_x + 35, toe_y + 16, 1);
    let added = viewer.wait_for_change(&menu, 0.0005);
    viewer.keep(&added, "recovery_edits");
    viewer.click(400, height - 10, 1);
    viewer.key("ctrl+z");
    viewer.wait_for_change(&added, 0.0005);
}

#[test]
fn unsaved_edits_survive_a_kill_and_come_back_exactly() {
    let display = Display::start(1280, 800);
    let (width, height) = EDITOR_WINDOW;
    let folder = tempfile::tempdir().expect("temp");
    let take = bvh_studio::bvh::write_bvh(
        &bvh_studio::demo::demo_clip(),
        None,
        bvh_studio::bvh::FrameOrigin::New,
    );
    for run in ["crashed", "direct"] {
        std::fs::create_dir_all(folder.path().join(run)).expect("folder");
        std::fs::write(folder.path().join(run).join("take.bvh"), &take).expect("written");
    }

    // Edited, then killed once the copy holds the undo.
    let crashed_take = folder.path().join("crashed/take.bvh");
    let viewer = Viewer::start_with_config(
        &display,
        &[&crashed_take.display().to_string()],
        editor_config(width, height),
    );
    wait_for_name(&viewer, "bvh-studio — take.bvh");
    edit_take(&viewer);
    let copies = recovery_folder(viewer.config.path());
    wait_until("no recovery copy with the undo", &viewer, || {
        recovery_copies(&copies)
            .iter()
            .any(|copy| std::fs::read_to_string(copy).is_ok_and(|text| text.contains("\"Undo\"")))
    });
    let (_, config) = viewer.kill();
    assert_eq!(
        recovery_copies(&copies).len(),
        1,
        "the copy went with the process"
    );

    // Started again: recovered in place of the demo, the undone joint redone, saved.
    let viewer = Viewer::start_with_config(&display, &[], config);
    wait_for_name(&viewer, "bvh-studio — demo");
    let offered = viewer.settled_screenshot(SETTLE);
    viewer.keep(&offered, "recovery_offer");
    let recover = from_centre(&viewer, RECOVER_BUTTON);
    viewer.click(recover.0, recover.1, 1);
    wait_for_name(&viewer, "bvh-studio — take.bvh •");
    viewer.click(400, height - 10, 1);
    let recovered = viewer.settled_screenshot(SETTLE);
    viewer.key("ctrl+y");
    let redone = viewer.wait_for_change(&recovered, 0.0005);
    let recovered_file = folder.path().join("recovered.bvh");
    save_as(&viewer, &recovered_file, &redone);
    wait_until("the copy stayed after the save", &viewer, || {
        recovery_copies(&copies).is_empty()
    });
    assert_clean_exit(viewer);

    // The same edits without the crash, saved directly.
    let direct_take = folder.path().join("direct/take.bvh");
    let viewer = Viewer::start_with_config(
        &display,
        &[&direct_take.display().to_string()],
        editor_config(width, height),
    );
    wait_for_name(&viewer, "bvh-studio — take.bvh");
    edit_take(&viewer);
    let undone = viewer.settled_screenshot(SETTLE);
    viewer.key("ctrl+y");
    let redone = viewer.wait_for_change(&undone, 0.0005);
    let direct_file = folder.path().join("direct.bvh");
    save_as(&viewer, &direct_file, &redone);
    assert_clean_exit(viewer);

    let recovered = std::fs::read(&recovered_file).expect("recovered save");
    let direct = std::fs::read(&direct_file).expect("direct save");
    assert!(
        recovered == direct,
        "the recovered save differs from the direct one"
    );
    let reread = bvh_studio::bvh::read_bvh(recovered).expect("the saved file reads");
    let skeleton = &reread.clip.skeleton;
    let added = skeleton
        .find("Joint")
        .expect("the added joint came back with redo");
    assert_eq!(skeleton.joint(added).parent, skeleton.find("LeftToeBase"));
    let thigh = skeleton.find("LeftUpLeg").expect("thigh");
    let channel = skeleton
        .channel_index(thigh, bvh_studio::motion::Channel::RotationX)
        .expect("channel");
    assert_eq!(
        reread.clip.motion.frame(0)[channel],
        37.25,
        "the key came back"
    );
}

#[test]
fn a_load_that_panics_is_an_error_and_the_scene_stays() {
    let display = Display::start(1024, 768);
    let viewer = Viewer::start_with_env(
        &display,
        &[],
        sized_config(800, 600),
        &[("BVH_STUDIO_PANIC_ON_LOAD", "z_up_figure.bvh")],
    );
    wait_for_name(&viewer, "bvh-studio — demo");
    let before = viewer.settled_screenshot(SETTLE);
    choose_in_dialog(&viewer, CHOOSE_FILE_BUTTON, &data("z_up_figure.bvh"));
    wait_until("no error for the panic", &viewer, || {
        viewer.stderr().contains("stopped on an internal error")
    });
    let with_error = viewer.wait_for_change(&before, 0.005);
    viewer.keep(&with_error, "load_panic_error");
    let stderr = viewer.stderr();
    assert!(
        stderr.contains("z_up_figure.bvh: error: loading stopped on an internal error"),
        "{stderr}"
    );
    assert_eq!(window_name(&viewer), "bvh-studio — demo");
    viewer.key("Escape");
    // The window carries on: another file opens.
    choose_in_dialog(&viewer, CHOOSE_FILE_BUTTON, &data("channel_orders.bvh"));
    wait_for_name(&viewer, "bvh-studio — channel_orders.bvh");
    let (stderr, _) = viewer.close();
    assert!(!stderr.contains("validation"), "{stderr}");
}

/// The part of an [`EDITOR_WINDOW`] the graph editor takes when open: between the side
/// panels, above the transport bar (`left, top, right, bottom`).
const GRAPH_AREA: (u32, u32, u32, u32) = (215, 470, 805, 675);

#[test]
fn the_graph_editor_opens_with_c_and_a_dragged_key_is_undone() {
    let display = Display::start(1280, 800);
    let (width, height) = EDITOR_WINDOW;
    let (viewer, selected) = editing_left_thigh(&display);
    // C opens the graph editor with the thigh's curves.
    viewer.click(400, height - 10, 1);
    viewer.key("c");
    let curves = viewer.wait_for_change(&selected, 0.01);
    assert!(
        differing_pixels(&selected, &curves, GRAPH_AREA) > 2_000,
        "no curves drawn"
    );
    // K keys the thigh at frame 0: its keys show as points on the curves.
    viewer.key("k");
    wait_for_name(&viewer, "bvh-studio — demo •");
    let keyed = viewer.settled_screenshot(SETTLE);
    let (left, top, right, _) = changed_box(&curves, &keyed, GRAPH_AREA);
    assert!(
        right - left < 20,
        "the keys are not at one frame: {left}..{right}"
    );
    // The topmost key, dragged 40 points up, slowly.
    let key_x = (left + right) / 2;
    let key = (key_x, top + 3);
    viewer.drag(key, (key_x, top + 3 - 40), 1);
    let dragged = viewer.wait_for_change(&keyed, 0.0005);
    let moved = differing_pixels(&keyed, &dragged, GRAPH_AREA);
    assert!(
        moved > 100,
        "the curve did not follow the key: {moved} pixels"
    );
    viewer.keep(&dragged, "graph_editor");
    // One undo puts the key back where it was; the keys stay.
    viewer.click(400, height - 10, 1);
    viewer.key("ctrl+z");
    let undone = viewer.wait_for_change(&dragged, 0.0005);
    // A click on the plot away from the keys lets the key go, as it was before the drag.
    viewer.click(GRAPH_AREA.2 - 10, GRAPH_AREA.3 - 5, 1);
    let undone = viewer.wait_for_change(&undone, 0.0002);
    let left_moved = differing_pixels(&keyed, &undone, GRAPH_AREA);
    assert!(
        left_moved * 10 < moved,
        "the undo left the curve moved: {left_moved} of {moved} pixels"
    );
    assert_eq!(window_name(&viewer), "bvh-studio — demo •");
    // Redone and saved: the thigh's channel at frame 0 is the dragged value.
    viewer.key("ctrl+y");
    let redone = viewer.wait_for_change(&undone, 0.0005);
    let folder = tempfile::tempdir().expect("temp");
    let saved = folder.path().join("dragged.bvh");
    save_as(&viewer, &saved, &redone);
    let reread = bvh_studio::bvh::read_file(&saved).expect("the saved file reads");
    let demo = bvh_studio::demo::demo_clip();
    let skeleton = &reread.clip.skeleton;
    let thigh = skeleton.find("LeftUpLeg").expect("joint");
    let first = skeleton.first_channel(thigh);
    let changed: Vec<usize> = (first..first + 3)
        .filter(|&channel| {
            (reread.clip.motion.frame(0)[channel] - demo.motion.frame(0)[channel]).abs() > 1.0
        })
        .collect();
    assert_eq!(changed.len(), 1, "one channel's key moved: {changed:?}");
    assert_eq!(reread.clip.motion.frame(100), demo.motion.frame(100));
    let _ = width;
    assert_clean_exit(viewer);
}

/// Where the View menu opens and its Trails and Ghosts checkboxes, in a 1280-point window
/// without the editor panel.
const VIEW_MENU: (u32, u32) = (624, 11);
const TRAILS_CHECKBOX: (u32, u32) = (621, 342);
const GHOSTS_CHECKBOX: (u32, u32) = (621, 456);
/// The Characters panel's Compare section and its checkbox, with two characters.
const COMPARE_HEADER: (u32, u32) = (60, 337);
const COMPARE_CHECKBOX: (u32, u32) = (34, 358);
const EXPORT_GIF_BUTTON: (u32, u32) = (440, 11);
/// The 3D view's area in that window (left, top, right, bottom).
const VIEW_AREA: (u32, u32, u32, u32) = (300, 30, 1270, 700);

/// Ticks `checkbox` in the View menu, which stays open until a click outside it; returns what
/// the window shows then.
fn tick_in_view_menu(
    viewer: &Viewer<'_>,
    checkbox: (u32, u32),
    shown: &bvh_studio::render::Picture,
) -> bvh_studio::render::Picture {
    viewer.click(VIEW_MENU.0, VIEW_MENU.1, 1);
    let menu = viewer.wait_for_change(shown, 0.01);
    viewer.click(checkbox.0, checkbox.1, 1);
    let ticked = viewer.wait_for_change(&menu, 0.0002);
    // Still open: a click on the status line closes it.
    viewer.click(400, 790, 1);
    viewer.wait_for_change(&ticked, 0.01);
    viewer.settled_screenshot(SETTLE)
}

#[test]
fn trails_ghosts_and_a_comparison_show_in_the_view_and_a_gif_is_exported() {
    let display = Display::start(1280, 800);
    let folder = tempfile::tempdir().expect("temp");
    // The demo walk, and a copy whose left thigh turns 25 degrees more from frame 20 on.
    let walk = folder.path().join("walk.bvh");
    let demo = bvh_studio::demo::demo_clip();
    std::fs::write(
        &walk,
        bvh_studio::bvh::write_bvh(&demo, None, bvh_studio::bvh::FrameOrigin::New),
    )
    .expect("written");
    let mut edited = demo.clone();
    let thigh = edited.skeleton.find("LeftUpLeg").expect("a thigh");
    let column = edited.skeleton.first_channel(thigh) + 1;
    for frame in 20..edited.motion.frame_count() {
        edited.motion.frame_mut(frame)[column] += 25.0;
    }
    let take = folder.path().join("take.bvh");
    std::fs::write(
        &take,
        bvh_studio::bvh::write_bvh(&edited, None, bvh_studio::bvh::FrameOrigin::New),
    )
    .expect("written");
    let viewer = start_sized(
        &display,
        &[&walk.display().to_string(), &take.display().to_string()],
        1280,
        800,
    );
    wait_for_name(&viewer, "bvh-studio — walk.bvh, take.bvh");
    let start = viewer.settled_screenshot(SETTLE);
    // Thirty frames on, the playback range from there to frame 60.
    viewer.click(640, 790, 1);
    for _ in 0..30 {
        viewer.key("period");
    }
    viewer.key("i");
    let plain = viewer.wait_for_change(&start, 0.001);
    // Trails: thin paths by the hands and feet.
    let trails = tick_in_view_menu(&viewer, TRAILS_CHECKBOX, &plain);
    let trail_pixels = differing_pixels(&plain, &trails, VIEW_AREA);
    assert!(trail_pixels > 300, "trails drew {trail_pixels} pixels");
    // Ghosts: the figures before and after, see-through.
    let ghosts = tick_in_view_menu(&viewer, GHOSTS_CHECKBOX, &trails);
    let ghost_pixels = differing_pixels(&trails, &ghosts, VIEW_AREA);
    assert!(ghost_pixels > 1_000, "ghosts drew {ghost_pixels} pixels");
    // The comparison colours the limbs: the take's left leg, thirty frames into its edit,
    // in warm colours; the rest green.
    viewer.click(COMPARE_HEADER.0, COMPARE_HEADER.1, 1);
    let section = viewer.wait_for_change(&ghosts, 0.001);
    viewer.click(COMPARE_CHECKBOX.0, COMPARE_CHECKBOX.1, 1);
    let compared = viewer.wait_for_change(&section, 0.002);
    let (left, top, right, bottom) = VIEW_AREA;
    let (mut green, mut warm) = (0, 0);
    for y in top..bottom {
        for x in left..right {
            let [r, g, b, _] = compared.pixel(x, y);
            let (r, g, b) = (i32::from(r), i32::from(g), i32::from(b));
            if g > r + 40 && g > b + 40 {
                green += 1;
            }
            if r > g + 60 && r > b + 60 {
                warm += 1;
            }
        }
    }
    assert!(green > 300, "{green} green pixels");
    assert!(warm > 20, "{warm} red or orange pixels");
    // Closer, for the README's picture.
    viewer.click(640, 790, 1);
    for _ in 0..6 {
        viewer.key("Up");
    }
    let closer = viewer.wait_for_change(&compared, 0.01);
    viewer.keep(&viewer.settled_screenshot(SETTLE), "trails_ghosts_compare");
    let compared = closer;
    // Out at frame 60, and a GIF of those frames at 30 frames a second.
    for _ in 0..30 {
        viewer.key("period");
    }
    viewer.key("o");
    let ranged = viewer.wait_for_change(&compared, 0.0005);
    viewer.click(EXPORT_GIF_BUTTON.0, EXPORT_GIF_BUTTON.1, 1);
    let gif = folder.path().join("walk.gif");
    name_in_save_dialog(&viewer, &gif, &ranged);
    wait_until("the GIF is written", &viewer, || gif.is_file());
    let bytes = std::fs::read(&gif).expect("the GIF");
    let mut decoder = gif::DecodeOptions::new()
        .read_info(&bytes[..])
        .expect("a GIF");
    let mut frames = 0;
    while decoder.read_next_frame().expect("a frame").is_some() {
        frames += 1;
    }
    assert_eq!(frames, 16, "frames 30 to 60 of a 60 fps walk at 30 fps");
    assert_clean_exit(viewer);
}

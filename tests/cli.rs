//! The command line as a user runs it: output formats, exit codes (0 success, 1 an error in
//! the input, 2 bad usage) and `FILE:LINE:COL:` messages.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use bvh_studio::bvh::read_file;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn run(arguments: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bvh-studio"))
        .args(arguments)
        .output()
        .expect("the program runs")
}

fn run_str(arguments: &[&str]) -> Output {
    let arguments: Vec<&std::ffi::OsStr> = arguments.iter().map(std::ffi::OsStr::new).collect();
    run(&arguments)
}

fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

fn path_str(path: &Path) -> &str {
    path.to_str().expect("test paths are UTF-8")
}

#[test]
fn info_json_reports_the_skeleton_and_timing() {
    let file = data("two_roots.bvh");
    let output = run_str(&["info", path_str(&file), "--json"]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON");
    assert_eq!(json["roots"], 2);
    assert_eq!(json["joints"], 3);
    assert_eq!(json["end_sites"], 2);
    assert_eq!(json["channels"], 12);
    assert_eq!(json["frames"], 2);
    assert_eq!(json["frame_time"], 0.1);
    assert_eq!(
        json["names"],
        serde_json::json!(["Hips", "Chest", "Partner"])
    );
    assert_eq!(json["warnings"], serde_json::json!([]));
    assert_eq!(json["rotation_orders"], serde_json::json!([["ZXY", 2]]));
    assert_eq!(json["height"], 50.0);
}

#[test]
fn info_lists_warnings_with_their_location() {
    let file = data("junk_after_frames.bvh");
    let output = run_str(&["info", path_str(&file), "--json"]);
    assert_eq!(output.status.code(), Some(0));
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON");
    assert_eq!(json["warnings"][0]["line"], 21);
    assert_eq!(json["warnings"][0]["column"], 1);
    let text = run_str(&["info", path_str(&file)]);
    assert!(
        stdout(&text).contains("frames           2"),
        "{}",
        stdout(&text)
    );
    assert!(stderr(&text).contains(&format!("{}:21:1: warning:", file.display())));
}

#[test]
fn info_prints_the_frame_time_as_written_and_the_rate_as_people_say_it() {
    let file = data("number_forms.bvh");
    let text = run_str(&["info", path_str(&file)]);
    assert_eq!(text.status.code(), Some(0), "{}", stderr(&text));
    assert!(
        stdout(&text).contains("frame time       .0333 s (30 fps)\n"),
        "{}",
        stdout(&text)
    );
    let json = run_str(&["info", path_str(&file), "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&json.stdout).expect("JSON");
    assert_eq!(json["frame_time_text"], ".0333");
    assert_eq!(json["frame_rate_text"], "30 fps");
    // A Frame Time the reader replaced is printed as the value used.
    let zero = run_str(&["info", path_str(&data("zero_frame_time.bvh"))]);
    assert!(
        stdout(&zero).contains(&format!("frame time       {} s (30 fps)\n", 1.0 / 30.0)),
        "{}",
        stdout(&zero)
    );
}

#[test]
fn check_reports_every_file_and_fails_if_any_has_an_error() {
    let good = data("two_roots.bvh");
    let warned = data("duplicate_names.bvh");
    let bad = data("error_nan.bvh");
    let output = run_str(&["check", path_str(&good), path_str(&warned)]);
    assert_eq!(output.status.code(), Some(0));
    assert!(stderr(&output).contains(&format!(
        "{}:6:7: warning: joint name `Hips` is used twice",
        warned.display()
    )));
    let output = run_str(&["check", path_str(&good), path_str(&bad), path_str(&warned)]);
    assert_eq!(output.status.code(), Some(1));
    assert!(stderr(&output).contains(&format!(
        "{}:20:7: error: frame 2 holds `nan`",
        bad.display()
    )));
    assert!(stdout(&output).contains("3 files checked, 1 with errors"));
}

#[test]
fn check_prints_every_files_errors_and_warnings_before_its_summary() {
    let folder = tempfile::tempdir().expect("temporary folder");
    let log = folder.path().join("log.txt");
    // Standard output and error into one file, as a terminal or `2>&1` shows them.
    let file = std::fs::File::create(&log).expect("a log");
    let files = [
        data("error_nan.bvh"),
        data("joint_site.bvh"),
        data("two_roots.bvh"),
        data("error_truncated.bvh"),
    ];
    let status = Command::new(env!("CARGO_BIN_EXE_bvh-studio"))
        .arg("check")
        .args(&files)
        .stdout(file.try_clone().expect("a second handle"))
        .stderr(file)
        .status()
        .expect("the program runs");
    assert_eq!(status.code(), Some(1));
    let text = std::fs::read_to_string(&log).expect("the log");
    let lines: Vec<&str> = text.lines().collect();
    let expected_starts = [
        format!("{}:20:7: error:", files[0].display()),
        format!("{}:10:10: warning:", files[1].display()),
        format!("{}:20:10: warning:", files[1].display()),
        format!("{}:30:10: warning:", files[1].display()),
        format!("{}:10:11: error:", files[3].display()),
        "4 files checked, 2 with errors".to_owned(),
    ];
    assert_eq!(lines.len(), expected_starts.len(), "{text}");
    for (line, start) in lines.iter().zip(&expected_starts) {
        assert!(
            line.starts_with(start.as_str()),
            "{line:?} for {start:?} in\n{text}"
        );
    }
}

#[test]
fn render_help_names_every_kind_of_output() {
    let help = run_str(&["render", "--help"]);
    assert_eq!(help.status.code(), Some(0), "{}", stderr(&help));
    let text = stdout(&help);
    for kind in [
        ".png",
        "numbered sequence",
        "frame_00000.png",
        ".gif",
        ".mp4",
        ".mov",
        ".mkv",
        ".webm",
        "ffmpeg",
    ] {
        assert!(
            text.contains(kind),
            "`render --help` does not name {kind}:\n{text}"
        );
    }
}

#[test]
fn an_input_error_exits_one_and_bad_usage_exits_two() {
    let output = run_str(&["info", path_str(&data("error_bad_channel.bvh"))]);
    assert_eq!(output.status.code(), Some(1));
    assert!(stderr(&output).starts_with(&format!(
        "{}:9:24: error: expected a channel name",
        data("error_bad_channel.bvh").display()
    )));
    let missing = run_str(&["info", "no-such-file.bvh"]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(
        stderr(&missing).starts_with("no-such-file.bvh: error: cannot read the file"),
        "{}",
        stderr(&missing)
    );
    assert_eq!(run_str(&["info"]).status.code(), Some(2));
    assert_eq!(
        run_str(&["positions", "x.bvh", "--format", "xml"])
            .status
            .code(),
        Some(2)
    );
    assert_eq!(
        run_str(&["positions", "x.bvh", "--frames", "5..2"])
            .status
            .code(),
        Some(2)
    );
    assert_eq!(run_str(&["--no-such-flag"]).status.code(), Some(2));
}

#[test]
fn positions_as_csv_and_json_in_both_position_modes() {
    let file = data("nonroot_positions.bvh");
    let csv = run_str(&["positions", path_str(&file)]);
    assert_eq!(csv.status.code(), Some(0), "{}", stderr(&csv));
    assert_eq!(
        stdout(&csv),
        "frame,joint,x,y,z\n0,Hips,0,100,0\n0,Chest,2,103,4\n"
    );
    let added = run_str(&[
        "positions",
        path_str(&file),
        "--position-channels",
        "add",
        "--format",
        "json",
    ]);
    let json: serde_json::Value = serde_json::from_slice(&added.stdout).expect("JSON");
    assert_eq!(json["joints"], serde_json::json!(["Hips", "Chest"]));
    assert_eq!(json["frames"][0]["frame"], 0);
    let positions: Vec<Vec<f64>> =
        serde_json::from_value(json["frames"][0]["positions"].clone()).expect("numbers");
    assert_eq!(positions, [[0.0, 100.0, 0.0], [3.0, 113.0, 5.0]]);
}

#[test]
fn positions_selects_frames_by_list_or_range() {
    let file = data("two_roots.bvh");
    let listed = run_str(&[
        "positions",
        path_str(&file),
        "--frames",
        "1",
        "--format",
        "json",
    ]);
    let json: serde_json::Value = serde_json::from_slice(&listed.stdout).expect("JSON");
    assert_eq!(json["frames"].as_array().map(Vec::len), Some(1));
    assert_eq!(json["frames"][0]["frame"], 1);
    let ranged = run_str(&["positions", path_str(&file), "--frames", "0..100"]);
    assert_eq!(stdout(&ranged).lines().count(), 1 + 2 * 3);
    let past = run_str(&["positions", path_str(&file), "--frames", "0,7"]);
    assert_eq!(past.status.code(), Some(1));
    assert!(
        stderr(&past).contains("frame 7 is past the last frame (1)"),
        "{}",
        stderr(&past)
    );
}

#[test]
fn convert_without_options_is_byte_identical() {
    let directory = tempfile::tempdir().expect("temporary folder");
    for name in [
        "line_endings_mixed.bvh",
        "no_final_newline.bvh",
        "junk_after_frames.bvh",
        "bom.bvh",
    ] {
        let output = directory.path().join(name);
        let status = run(&[
            "convert".as_ref(),
            data(name).as_os_str(),
            "-o".as_ref(),
            output.as_os_str(),
        ]);
        assert_eq!(status.status.code(), Some(0), "{}", stderr(&status));
        assert_eq!(
            std::fs::read(&output).expect("written"),
            std::fs::read(data(name)).expect("read"),
            "{name}"
        );
    }
}

#[test]
fn convert_scales_trims_and_resamples() {
    let directory = tempfile::tempdir().expect("temporary folder");
    let input = data("two_roots.bvh");
    let scaled = directory.path().join("scaled.bvh");
    let output = run(&[
        "convert".as_ref(),
        input.as_os_str(),
        "-o".as_ref(),
        scaled.as_os_str(),
        "--scale".as_ref(),
        "0.01".as_ref(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let original = read_file(&input).expect("reads");
    let result = read_file(&scaled).expect("reads");
    let chest = &result.clip.skeleton.joints()[1];
    assert!((chest.offset.y - 0.1).abs() < 1e-6);
    // Position channels scale, rotations do not.
    assert!((result.clip.motion.frame(1)[0] - 0.1).abs() < 1e-6);
    assert_eq!(
        result.clip.motion.frame(1)[3],
        original.clip.motion.frame(1)[3]
    );
    // Only numbers that changed were rewritten: the rotation text is the original.
    let text = std::fs::read_to_string(&scaled).expect("text");
    assert!(
        text.contains("\n0.1 0.11 0.12 13 14 15 16 17 18 0.04 0.05 0.06\n"),
        "{text}"
    );

    let trimmed = directory.path().join("trimmed.bvh");
    let output = run(&[
        "convert".as_ref(),
        input.as_os_str(),
        "-o".as_ref(),
        trimmed.as_os_str(),
        "--trim".as_ref(),
        "1..2".as_ref(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let result = read_file(&trimmed).expect("reads");
    assert!(result.warnings.is_empty());
    assert_eq!(result.clip.motion.values(), original.clip.motion.frame(1));

    let resampled = directory.path().join("resampled.bvh");
    let output = run(&[
        "convert".as_ref(),
        input.as_os_str(),
        "-o".as_ref(),
        resampled.as_os_str(),
        "--fps".as_ref(),
        "20".as_ref(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let result = read_file(&resampled).expect("reads");
    assert!(result.warnings.is_empty(), "{:?}", result.warnings);
    assert_eq!(result.clip.motion.frame_count(), 3);
    assert!((result.clip.motion.frame_time_secs() - 0.05).abs() < 1e-12);
    assert!((result.clip.motion.frame(1)[0] - 5.5).abs() < 1e-5);
}

#[test]
fn convert_writes_only_bvh_and_refuses_another_extension_before_writing() {
    let folder = tempfile::tempdir().expect("temporary folder");
    let convert = |output: &Path| {
        run(&[
            "convert".as_ref(),
            data("two_roots.bvh").as_os_str(),
            "-o".as_ref(),
            output.as_os_str(),
        ])
    };
    for name in ["x.glb", "take.fbx", "take.bvh.txt", "no_extension"] {
        let refused = convert(&folder.path().join(name));
        assert_eq!(
            refused.status.code(),
            Some(2),
            "{name}: {}",
            stderr(&refused)
        );
        let message = stderr(&refused);
        assert!(message.starts_with("error: "), "{message}");
        assert!(message.contains("convert writes BVH text"), "{message}");
        if let Some((_, extension)) = name.rsplit_once('.') {
            assert!(
                message.contains(&format!("does not write .{extension}")),
                "{message}"
            );
        }
    }
    assert_eq!(
        std::fs::read_dir(folder.path()).expect("list").count(),
        0,
        "nothing written"
    );
    // `.bvh` in any case is BVH.
    let upper = folder.path().join("TAKE.BVH");
    let written = convert(&upper);
    assert_eq!(written.status.code(), Some(0), "{}", stderr(&written));
    assert_eq!(
        std::fs::read(&upper).expect("written"),
        std::fs::read(data("two_roots.bvh")).expect("read")
    );
}

#[test]
fn convert_reports_an_unwritable_output_and_leaves_nothing_behind() {
    let directory = tempfile::tempdir().expect("temporary folder");
    let target = directory.path().join("missing folder").join("out.bvh");
    let output = run(&[
        "convert".as_ref(),
        data("two_roots.bvh").as_os_str(),
        "-o".as_ref(),
        target.as_os_str(),
    ]);
    assert_eq!(output.status.code(), Some(1));
    assert!(
        stderr(&output).starts_with(&format!(
            "{}: error: cannot write the file",
            target.display()
        )),
        "{}",
        stderr(&output)
    );
    assert_eq!(
        std::fs::read_dir(directory.path()).expect("list").count(),
        0
    );
    let bad_scale = run(&[
        "convert".as_ref(),
        data("two_roots.bvh").as_os_str(),
        "-o".as_ref(),
        directory.path().join("x.bvh").as_os_str(),
        "--scale=-2".as_ref(),
    ]);
    assert_eq!(bad_scale.status.code(), Some(1), "{}", stderr(&bad_scale));
    assert!(stderr(&bad_scale).contains("--scale must be a positive number"));
    let absurd_fps = run(&[
        "convert".as_ref(),
        data("two_roots.bvh").as_os_str(),
        "-o".as_ref(),
        directory.path().join("x.bvh").as_os_str(),
        "--fps".as_ref(),
        "1e15".as_ref(),
    ]);
    assert_eq!(absurd_fps.status.code(), Some(1), "{}", stderr(&absurd_fps));
    assert!(
        stderr(&absurd_fps).contains("that is too many"),
        "{}",
        stderr(&absurd_fps)
    );
}

#[test]
fn without_a_display_the_viewer_says_so_and_fails() {
    let output = Command::new(env!("CARGO_BIN_EXE_bvh-studio"))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("WAYLAND_SOCKET")
        .output()
        .expect("the program runs");
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    assert!(
        stderr(&output).starts_with("error: cannot open a window: no display was found"),
        "{}",
        stderr(&output)
    );
}

#[test]
fn edit_sets_keys_as_the_editor_does_and_reports_bad_keys() {
    let (folder, input) = demo_file();
    let output = folder.path().join("edited.bvh");
    let edited = run_str(&[
        "edit",
        path_str(&input),
        "-o",
        path_str(&output),
        "--key",
        "LeftForeArm.Xrotation@100=-40",
        "--key",
        "LeftForeArm.Xrotation@140=30",
        "--falloff",
        "hold",
        "--interpolation",
        "linear",
    ]);
    assert_eq!(edited.status.code(), Some(0), "{}", stderr(&edited));
    let before = read_file(&input).expect("reads");
    let after = read_file(&output).expect("reads");
    let skeleton = &after.clip.skeleton;
    let joint = skeleton.find("LeftForeArm").expect("joint");
    let channel = skeleton
        .channel_index(joint, bvh_studio::motion::Channel::RotationX)
        .expect("channel");
    assert_eq!(after.clip.motion.frame(100)[channel], -40.0);
    assert_eq!(after.clip.motion.frame(140)[channel], 30.0);
    // Hold keeps the first key's change before it: every frame of that channel changed.
    assert_ne!(
        after.clip.motion.frame(0)[channel],
        before.clip.motion.frame(0)[channel]
    );
    // Other channels are untouched.
    assert_eq!(
        after.clip.motion.frame(0)[channel + 1],
        before.clip.motion.frame(0)[channel + 1]
    );

    let no_joint = run_str(&[
        "edit",
        path_str(&input),
        "-o",
        path_str(&output),
        "--key",
        "Tail.Xrotation@1=5",
    ]);
    assert_eq!(no_joint.status.code(), Some(1));
    assert_eq!(
        stderr(&no_joint).trim(),
        format!("{}: error: there is no joint named `Tail`", input.display())
    );
    let no_channel = run_str(&[
        "edit",
        path_str(&input),
        "-o",
        path_str(&output),
        "--key",
        "LeftForeArm.Xposition@1=5",
    ]);
    assert_eq!(no_channel.status.code(), Some(1));
    assert!(stderr(&no_channel).contains("has no Xposition channel"));
    let past_the_end = run_str(&[
        "edit",
        path_str(&input),
        "-o",
        path_str(&output),
        "--key",
        "Hips.Yrotation@100000=5",
    ]);
    assert_eq!(
        past_the_end.status.code(),
        Some(1),
        "{}",
        stderr(&past_the_end)
    );
    let malformed = run_str(&[
        "edit",
        path_str(&input),
        "-o",
        path_str(&output),
        "--key",
        "Hips",
    ]);
    assert_eq!(malformed.status.code(), Some(2));
}

#[test]
fn info_reports_the_guessed_up_axis_in_text_and_json() {
    for (name, up, reason) in [
        ("z_up_figure.bvh", "z", "legs"),
        ("two_roots.bvh", "y", "default"),
        ("joint_site.bvh", "y", "legs"),
    ] {
        let file = data(name);
        let output = run_str(&["info", path_str(&file), "--json"]);
        assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
        let json: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON");
        assert_eq!(json["up"], up, "{name}");
        assert_eq!(json["up_reason"], reason, "{name}");
    }
    let output = run_str(&["info", path_str(&data("z_up_figure.bvh"))]);
    assert!(
        stdout(&output).contains("  up axis          Z (guessed from the legs)\n"),
        "{}",
        stdout(&output)
    );
}

#[test]
fn info_counts_joint_site_ends_as_end_sites_and_warns_where_they_are() {
    let file = data("joint_site.bvh");
    let output = run_str(&["info", path_str(&file), "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON");
    assert_eq!(json["joints"], 4);
    assert_eq!(json["end_sites"], 3);
    assert_eq!(
        json["names"],
        serde_json::json!(["Hips", "LeftLeg", "RightLeg", "Head"])
    );
    assert_eq!(json["warnings"][0]["line"], 10);
    assert_eq!(json["warnings"][0]["column"], 10);
}

/// A folder holding the demo walk as `walk.bvh`, and that file's path.
fn demo_file() -> (tempfile::TempDir, PathBuf) {
    let folder = tempfile::tempdir().expect("temp");
    let input = folder.path().join("walk.bvh");
    let demo = bvh_studio::demo::demo_clip();
    std::fs::write(
        &input,
        bvh_studio::bvh::write_bvh(&demo, None, bvh_studio::bvh::FrameOrigin::New),
    )
    .expect("written");
    (folder, input)
}

/// The world position of `joint` at `frame` of the file at `path`.
fn joint_position(path: &Path, joint: &str, frame: usize) -> glam::Vec3 {
    use bvh_studio::motion::{ForwardKinematics, Pose, PositionChannels};
    let clip = read_file(path).expect("reads").clip;
    let id = clip.skeleton.find(joint).expect("the joint");
    let mut pose = Pose::default();
    ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace).evaluate_frame(
        &clip.motion,
        frame,
        &mut pose,
    );
    pose.world_from_joint[id.index()].translation.into()
}

#[test]
fn edit_reach_keys_a_leg_so_the_foot_is_at_the_point_and_leaves_the_rest() {
    let (folder, input) = demo_file();
    let output = folder.path().join("reached.bvh");
    let demo = bvh_studio::demo::demo_clip();
    let foot = joint_position(&input, "LeftFoot", 40);
    let target = foot + glam::Vec3::new(4.0, 9.0, 6.0);
    let reach = format!("LeftFoot@40={},{},{}", target.x, target.y, target.z);
    let edit = |reach: &str, more: &[&str]| {
        let mut arguments = vec![
            "edit",
            path_str(&input),
            "-o",
            path_str(&output),
            "--reach",
            reach,
        ];
        arguments.extend_from_slice(more);
        run_str(&arguments)
    };
    let edited = edit(&reach, &[]);
    assert_eq!(edited.status.code(), Some(0), "{}", stderr(&edited));
    assert_eq!(stderr(&edited), "", "reachable: no warning");
    let reached = joint_position(&output, "LeftFoot", 40);
    let height = demo.skeleton.rest_height();
    assert!(
        reached.distance(target) < 1e-4 * height,
        "{reached} for {target}"
    );
    // The other leg, the frames past the falloff and their text are as they were.
    assert_eq!(
        joint_position(&output, "RightFoot", 40),
        joint_position(&input, "RightFoot", 40)
    );
    let (before, after) = (
        std::fs::read_to_string(&input).expect("input"),
        std::fs::read_to_string(&output).expect("output"),
    );
    let frame_line = |text: &str, frame: usize| -> String {
        let rows = text.split_once("Frame Time:").expect("motion").1;
        rows.lines().nth(1 + frame).expect("a row").to_owned()
    };
    assert_eq!(frame_line(&after, 100), frame_line(&before, 100));
    assert_ne!(frame_line(&after, 40), frame_line(&before, 40));

    // Out of reach: keyed as near as the leg gets, and said.
    let far = foot + glam::Vec3::new(0.0, -500.0, 0.0);
    let far = format!("LeftFoot@40={},{},{}", far.x, far.y, far.z);
    let stretched = edit(&far, &[]);
    assert_eq!(stretched.status.code(), Some(0), "{}", stderr(&stretched));
    assert!(
        stderr(&stretched).contains("warning: `LeftFoot` at frame 40 stays"),
        "{}",
        stderr(&stretched)
    );
    // A longer chain, a missing joint and a chain longer than the skeleton are refused
    // clearly or solved.
    let spine = edit(&reach, &["--chain", "3"]);
    assert_eq!(spine.status.code(), Some(0), "{}", stderr(&spine));
    let missing = edit("LeftPaw@40=0,0,0", &[]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(stderr(&missing).contains(&format!(
        "{}: error: there is no joint named `LeftPaw`",
        input.display()
    )));
    let too_long = edit(&reach, &["--chain", "9"]);
    assert_eq!(too_long.status.code(), Some(1));
    assert!(
        stderr(&too_long).contains("a chain of 9 bones needs 9 joints above the end joint"),
        "{}",
        stderr(&too_long)
    );
}

/// The frames whose row text differs between the BVH files at `a` and `b`.
fn changed_rows(a: &Path, b: &Path) -> Vec<usize> {
    let rows = |path: &Path| -> Vec<String> {
        let text = std::fs::read_to_string(path).expect("a file");
        let rows = text.split_once("Frame Time:").expect("motion").1.to_owned();
        rows.lines().skip(1).map(str::to_owned).collect()
    };
    let (a, b) = (rows(a), rows(b));
    assert_eq!(a.len(), b.len());
    (0..a.len()).filter(|&frame| a[frame] != b[frame]).collect()
}

#[test]
fn edit_falloff_is_a_time_in_seconds_a_number_of_frames_or_hold() {
    let (folder, input) = demo_file();
    let output = folder.path().join("edited.bvh");
    let key_at_100 = |input: &Path, falloff: Option<&str>| {
        let mut arguments = vec![
            "edit",
            path_str(input),
            "-o",
            path_str(&output),
            "--key",
            "LeftForeArm.Xrotation@100=-60",
        ];
        if let Some(falloff) = falloff {
            arguments.extend(["--falloff", falloff]);
        }
        run_str(&arguments)
    };
    // Frames the change reaches on both sides of frame 100 over `reach` frames.
    let reached = |reach: usize| -> Vec<usize> { (101 - reach..100 + reach).collect() };
    // The demo plays at 60 fps: the default 0.2 s is 12 frames, 0.1 s is 6.
    for (falloff, reach) in [
        (None, 12),
        (Some("0.2s"), 12),
        (Some("0.1s"), 6),
        (Some("9"), 9),
    ] {
        let edited = key_at_100(&input, falloff);
        assert_eq!(
            edited.status.code(),
            Some(0),
            "{falloff:?}: {}",
            stderr(&edited)
        );
        assert_eq!(changed_rows(&input, &output), reached(reach), "{falloff:?}");
    }
    let held = key_at_100(&input, Some("hold"));
    assert_eq!(held.status.code(), Some(0), "{}", stderr(&held));
    let frame_count = read_file(&input).expect("reads").clip.motion.frame_count();
    assert_eq!(changed_rows(&input, &output).len(), frame_count);
    // At 30 fps the same 0.2 s is 6 frames; 9 frames stay 9.
    let slower = folder.path().join("slower.bvh");
    let converted = run_str(&[
        "convert",
        path_str(&input),
        "-o",
        path_str(&slower),
        "--fps",
        "30",
    ]);
    assert_eq!(converted.status.code(), Some(0), "{}", stderr(&converted));
    for (falloff, reach) in [(None, 6), (Some("9"), 9)] {
        let edited = key_at_100(&slower, falloff);
        assert_eq!(edited.status.code(), Some(0), "{}", stderr(&edited));
        assert_eq!(
            changed_rows(&slower, &output),
            reached(reach),
            "{falloff:?}"
        );
    }
    for refused in ["0.2", "soon", "-1s"] {
        let bad = key_at_100(&input, Some(refused));
        assert_eq!(bad.status.code(), Some(2), "{refused}");
        assert!(
            stderr(&bad).contains(&format!("`{refused}` is not a time")),
            "{}",
            stderr(&bad)
        );
    }
}

#[test]
fn edit_reach_on_a_knee_turns_the_thigh_and_the_root_only_with_chain_root() {
    let (folder, input) = demo_file();
    let output = folder.path().join("reached.bvh");
    // The thigh turned forward: a point the knee reaches by the thigh alone.
    let (hip, knee) = (
        joint_position(&input, "LeftUpLeg", 40),
        joint_position(&input, "LeftLeg", 40),
    );
    let target = hip + glam::Quat::from_rotation_x(-0.4) * (knee - hip);
    let reach = format!("LeftLeg@40={},{},{}", target.x, target.y, target.z);
    let before = read_file(&input).expect("reads").clip;
    let skeleton = &before.skeleton;
    let root_channels = 0..skeleton.joints()[0].channels.len();
    let thigh = skeleton.find("LeftUpLeg").expect("a thigh");
    let thigh_x = skeleton
        .channel_index(thigh, bvh_studio::motion::Channel::RotationX)
        .expect("a channel");
    let reached = |more: &[&str]| -> Vec<f32> {
        let mut arguments = vec![
            "edit",
            path_str(&input),
            "-o",
            path_str(&output),
            "--reach",
            &reach,
        ];
        arguments.extend_from_slice(more);
        let edited = run_str(&arguments);
        assert_eq!(edited.status.code(), Some(0), "{}", stderr(&edited));
        assert!(joint_position(&output, "LeftLeg", 40).distance(target) < 1e-2);
        read_file(&output)
            .expect("reads")
            .clip
            .motion
            .frame(40)
            .to_vec()
    };
    let row = reached(&[]);
    let captured = before.motion.frame(40);
    assert_ne!(row[thigh_x], captured[thigh_x]);
    for channel in root_channels.clone() {
        assert_eq!(
            row[channel].to_bits(),
            captured[channel].to_bits(),
            "root channel {channel}"
        );
    }
    let row = reached(&["--chain-root"]);
    assert!(
        root_channels
            .into_iter()
            .any(|channel| row[channel] != captured[channel]),
        "the root did not turn"
    );
    // Right below the root, the chain has nothing else to turn.
    let thigh_reach = edit_thigh(&input, &output, &[]);
    assert_eq!(thigh_reach.status.code(), Some(1));
    assert!(
        stderr(&thigh_reach).contains("--chain-root"),
        "{}",
        stderr(&thigh_reach)
    );
    let with_root = edit_thigh(&input, &output, &["--chain-root"]);
    assert_eq!(with_root.status.code(), Some(0), "{}", stderr(&with_root));
}

/// `edit` pinning the demo's left thigh over a few frames, with `more` arguments.
fn edit_thigh(input: &Path, output: &Path, more: &[&str]) -> Output {
    let mut arguments = vec![
        "edit",
        path_str(input),
        "-o",
        path_str(output),
        "--pin",
        "LeftUpLeg@40..46",
        "--chain",
        "1",
    ];
    arguments.extend_from_slice(more);
    run_str(&arguments)
}

#[test]
fn edit_pin_holds_a_foot_where_it_is_over_the_frames_and_eases_back() {
    let (folder, input) = demo_file();
    let output = folder.path().join("pinned.bvh");
    // Frames over which the capture's foot travels with the body.
    let (first, last) = (40, 46);
    let held = joint_position(&input, "LeftFoot", first);
    assert!(joint_position(&input, "LeftFoot", last).distance(held) > 1.0);
    let pin = format!("LeftFoot@{first}..={last}");
    let pinned = run_str(&[
        "edit",
        path_str(&input),
        "-o",
        path_str(&output),
        "--pin",
        &pin,
        "--pin-blend",
        "3",
    ]);
    assert_eq!(pinned.status.code(), Some(0), "{}", stderr(&pinned));
    for frame in first..=last {
        let now = joint_position(&output, "LeftFoot", frame);
        assert!(
            now.distance(held) < 1e-2,
            "frame {frame}: {now} from {held}"
        );
    }
    // Past the blends the rows keep their text.
    let (before, after) = (
        std::fs::read_to_string(&input).expect("input"),
        std::fs::read_to_string(&output).expect("output"),
    );
    let rows = |text: &str| -> Vec<String> {
        let rows = text.split_once("Frame Time:").expect("motion").1;
        rows.lines().skip(1).map(str::to_owned).collect()
    };
    let (before, after) = (rows(&before), rows(&after));
    assert_eq!(before.len(), after.len());
    for (frame, (a, b)) in before.iter().zip(&after).enumerate() {
        let reached = (first - 3..=last + 3).contains(&frame);
        assert!(reached || a == b, "frame {frame} changed");
    }
    // A list of frames is not a range, and a missing joint says so.
    let listed = run_str(&[
        "edit",
        path_str(&input),
        "-o",
        path_str(&output),
        "--pin",
        "LeftFoot@1,2",
    ]);
    assert_eq!(listed.status.code(), Some(2), "{}", stderr(&listed));
    let missing = run_str(&[
        "edit",
        path_str(&input),
        "-o",
        path_str(&output),
        "--pin",
        "Paw@1..4",
    ]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(stderr(&missing).contains("there is no joint named `Paw`"));
}

#[test]
fn contacts_lists_each_foots_spans_and_sliding_and_goes_through_folders() {
    let (folder, walk) = demo_file();
    let json = run_str(&["contacts", path_str(&walk), "--json"]);
    assert_eq!(json.status.code(), Some(0), "{}", stderr(&json));
    let report: serde_json::Value = serde_json::from_slice(&json.stdout).expect("JSON");
    let feet = report["feet"].as_array().expect("feet");
    let names: Vec<&str> = feet
        .iter()
        .map(|foot| foot["joint"].as_str().expect("a name"))
        .collect();
    assert!(
        names.contains(&"LeftFoot") && names.contains(&"RightFoot"),
        "{names:?}"
    );
    assert!(report["height"].as_f64().expect("a height") > 100.0);
    for foot in feet {
        let contacts = foot["contacts"].as_array().expect("contacts");
        for span in contacts {
            let (start, end) = (
                span[0].as_u64().expect("start"),
                span[1].as_u64().expect("end"),
            );
            assert!(start < end && end <= 360, "{span}");
        }
        assert!(foot["sliding"].as_f64().expect("sliding") >= 0.0);
    }
    let left = &feet[names
        .iter()
        .position(|name| *name == "LeftFoot")
        .expect("left")];
    assert!(
        left["contacts"].as_array().expect("contacts").len() >= 2,
        "the demo walk plants its left foot: {left}"
    );
    // Each foot has its toe point, with contacts of its own; the toes are not feet.
    assert_eq!(names, ["LeftFoot", "RightFoot"]);
    let toe = &left["toe"];
    assert_eq!(toe["joint"], "LeftToeBase", "{left}");
    assert!(
        toe["contacts"].as_array().expect("contacts").len() >= 2,
        "{toe}"
    );
    assert!(toe["sliding"].as_f64().expect("sliding") >= 0.0);
    // The whole foot's steps, each in phases from heel to toe that cover it.
    let steps = left["steps"].as_array().expect("steps");
    assert!(steps.len() >= 2, "{left}");
    let mut seen = std::collections::BTreeSet::new();
    for step in steps {
        let frames = &step["frames"];
        let mut at = frames[0].as_u64().expect("a start");
        for phase in step["phases"].as_array().expect("phases") {
            seen.insert(phase[0].as_str().expect("a phase").to_owned());
            assert_eq!(phase[1][0].as_u64(), Some(at), "{step}");
            at = phase[1][1].as_u64().expect("an end");
        }
        assert_eq!(frames[1].as_u64(), Some(at), "{step}");
    }
    assert!(
        seen.iter()
            .all(|phase| ["heel", "flat", "toe"].contains(&phase.as_str()))
    );
    assert!(seen.contains("flat"), "a walk puts its feet flat: {seen:?}");
    // Toes named with their feet are the feet's toe points, and a toe named alone brings its
    // foot; a joint that is neither a foot nor a toe is an error naming it.
    let with_toes = run_str(&[
        "contacts",
        path_str(&walk),
        "--json",
        "--feet",
        "LeftFoot,RightFoot,LeftToeBase,RightToeBase",
    ]);
    let report: serde_json::Value = serde_json::from_slice(&with_toes.stdout).expect("JSON");
    let feet: Vec<(&str, &str)> = report["feet"]
        .as_array()
        .expect("feet")
        .iter()
        .map(|foot| {
            (
                foot["joint"].as_str().expect("a name"),
                foot["toe"]["joint"].as_str().expect("a toe"),
            )
        })
        .collect();
    assert_eq!(
        feet,
        [("LeftFoot", "LeftToeBase"), ("RightFoot", "RightToeBase")]
    );
    let toe_alone = run_str(&["contacts", path_str(&walk), "--feet", "LeftToeBase"]);
    let text = stdout(&toe_alone);
    assert!(
        text.contains("  LeftFoot: ") && text.contains("    toe LeftToeBase: "),
        "{text}"
    );
    let knee = run_str(&["contacts", path_str(&walk), "--feet", "LeftFoot,LeftLeg"]);
    assert_eq!(knee.status.code(), Some(1));
    assert!(
        stderr(&knee).contains("error: `LeftLeg` is neither a foot nor a toe"),
        "{}",
        stderr(&knee)
    );
    // Named feet; a name that is not there is an error.
    let named = run_str(&["contacts", path_str(&walk), "--feet", "LeftFoot"]);
    assert_eq!(named.status.code(), Some(0), "{}", stderr(&named));
    assert!(stdout(&named).contains("LeftFoot: "), "{}", stdout(&named));
    assert!(!stdout(&named).contains("RightFoot"), "{}", stdout(&named));
    let missing = run_str(&["contacts", path_str(&walk), "--feet", "LeftPaw"]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(stderr(&missing).contains("error: there is no joint named `LeftPaw`"));
    // A folder: every file below it, a bad one reported without stopping the others.
    let nested = folder.path().join("takes").join("day 2");
    std::fs::create_dir_all(&nested).expect("folders");
    std::fs::copy(&walk, nested.join("again.BVH")).expect("copied");
    std::fs::copy(data("error_nan.bvh"), nested.join("broken.bvh")).expect("copied");
    let all = run_str(&["contacts", path_str(folder.path()), "--json"]);
    assert_eq!(all.status.code(), Some(1), "one file is bad");
    let reports: serde_json::Value = serde_json::from_slice(&all.stdout).expect("JSON");
    assert_eq!(reports.as_array().expect("a list").len(), 2);
    assert!(stderr(&all).contains("broken.bvh"), "{}", stderr(&all));
    let text = run_str(&["contacts", path_str(folder.path())]);
    assert!(
        stdout(&text).contains("3 files, 1 with errors"),
        "{}",
        stdout(&text)
    );
}

#[test]
fn analyze_counts_euler_flips_per_joint_and_goes_through_folders() {
    let flipped = data("euler_flip.bvh");
    let json = run_str(&["analyze", path_str(&flipped), "--json"]);
    assert_eq!(json.status.code(), Some(0), "{}", stderr(&json));
    let report: serde_json::Value = serde_json::from_slice(&json.stdout).expect("JSON");
    let joints = report["joints"].as_array().expect("joints");
    let names: Vec<&str> = joints
        .iter()
        .map(|joint| joint["joint"].as_str().expect("a name"))
        .collect();
    assert_eq!(names, ["Hips", "Spine", "Head"]);
    let flips: Vec<u64> = joints
        .iter()
        .map(|joint| joint["flips"].as_u64().expect("flips"))
        .collect();
    // The spine's Zrotation wraps from 178 to -180 once.
    assert_eq!(flips, [0, 1, 0]);
    for joint in joints {
        assert!(joint["jitter"].as_f64().expect("jitter") >= 0.0);
    }
    assert!((report["height"].as_f64().expect("a height") - 21.0).abs() < 1e-4);
    assert!(report["ground"].as_f64().is_some());
    let text = run_str(&["analyze", path_str(&flipped)]);
    assert!(
        stdout(&text).contains("1 Euler flips on 1 of 3 joints"),
        "{}",
        stdout(&text)
    );
    assert!(
        stdout(&text).contains("    Spine: 1 flips"),
        "{}",
        stdout(&text)
    );
    // A folder with a bad file: the others are analysed, the bad one reported, exit 1.
    let folder = tempfile::tempdir().expect("a folder");
    std::fs::copy(&flipped, folder.path().join("flip.bvh")).expect("copied");
    std::fs::copy(data("error_nan.bvh"), folder.path().join("broken.bvh")).expect("copied");
    let all = run_str(&["analyze", path_str(folder.path()), "--json"]);
    assert_eq!(all.status.code(), Some(1), "one file is bad");
    let reports: serde_json::Value = serde_json::from_slice(&all.stdout).expect("JSON");
    assert_eq!(reports.as_array().expect("a list").len(), 1);
    assert!(stderr(&all).contains("broken.bvh"), "{}", stderr(&all));
}

#[test]
fn filter_removes_euler_flips_and_smooths_a_range_keeping_the_rest_of_the_text() {
    let folder = tempfile::tempdir().expect("a folder");
    let flipped = data("euler_flip.bvh");
    let output = folder.path().join("continuous.bvh");
    let euler = run_str(&[
        "filter",
        path_str(&flipped),
        "-o",
        path_str(&output),
        "--euler",
    ]);
    assert_eq!(euler.status.code(), Some(0), "{}", stderr(&euler));
    assert!(
        stdout(&euler)
            .contains("1 channels changed over frames 0..20; jumps over 180 degrees 1 -> 0"),
        "{}",
        stdout(&euler)
    );
    let (before, after) = (
        std::fs::read_to_string(&flipped).expect("read"),
        std::fs::read_to_string(&output).expect("read"),
    );
    let (before, after): (Vec<&str>, Vec<&str>) =
        (before.lines().collect(), after.lines().collect());
    assert_eq!(before.len(), after.len());
    // The header and the frames before the wrap keep their text; after it only the spine's
    // Zrotation changes, by a whole turn.
    let first_frame = before
        .iter()
        .position(|line| line.starts_with("Frame Time"))
        .expect("motion")
        + 1;
    for (index, (was, now)) in before.iter().zip(&after).enumerate() {
        let frame = index.checked_sub(first_frame);
        if frame.is_none_or(|frame| frame < 11) {
            assert_eq!(was, now, "line {index}");
        } else {
            let (was, now): (Vec<&str>, Vec<&str>) = (
                was.split_whitespace().collect(),
                now.split_whitespace().collect(),
            );
            for (column, (a, b)) in was.iter().zip(&now).enumerate() {
                if column == 6 {
                    let (a, b): (f32, f32) =
                        (a.parse().expect("a number"), b.parse().expect("a number"));
                    assert_eq!(b, a + 360.0, "line {index}");
                } else {
                    assert_eq!(a, b, "line {index} column {column}");
                }
            }
        }
    }
    let analysed = run_str(&["analyze", path_str(&output), "--json"]);
    let report: serde_json::Value = serde_json::from_slice(&analysed.stdout).expect("JSON");
    assert!(
        report["joints"]
            .as_array()
            .expect("joints")
            .iter()
            .all(|joint| joint["flips"] == 0)
    );
    // A Butterworth over a range of the demo walk: the frames outside keep their text.
    let (demo_folder, walk) = demo_file();
    let smoothed = demo_folder.path().join("smoothed.bvh");
    let run = run_str(&[
        "filter",
        path_str(&walk),
        "-o",
        path_str(&smoothed),
        "--butterworth",
        "3",
        "--order",
        "4",
        "--range",
        "40..80",
        "--joints",
        "Hips,LeftUpLeg,LeftLeg",
    ]);
    assert_eq!(run.status.code(), Some(0), "{}", stderr(&run));
    let (before, after) = (
        std::fs::read_to_string(&walk).expect("read"),
        std::fs::read_to_string(&smoothed).expect("read"),
    );
    let first_frame = before
        .lines()
        .position(|line| line.starts_with("Frame Time"))
        .expect("motion")
        + 1;
    let mut changed = 0;
    for (index, (was, now)) in before.lines().zip(after.lines()).enumerate() {
        let inside = index >= first_frame + 40 && index < first_frame + 80;
        if inside {
            changed += usize::from(was != now);
        } else {
            assert_eq!(was, now, "line {index} is outside the range");
        }
    }
    assert!(changed >= 35, "{changed} frames changed");
    // Rotations only: the hips' positions (the first three numbers) keep their text.
    let rotations = run_str(&[
        "filter",
        path_str(&walk),
        "-o",
        path_str(&smoothed),
        "--butterworth",
        "3",
        "--channels",
        "rotations",
    ]);
    assert_eq!(rotations.status.code(), Some(0), "{}", stderr(&rotations));
    let after = std::fs::read_to_string(&smoothed).expect("read");
    let mut rotations_changed = 0;
    for (was, now) in before.lines().zip(after.lines()).skip(first_frame) {
        let (was, now): (Vec<&str>, Vec<&str>) = (
            was.split_whitespace().collect(),
            now.split_whitespace().collect(),
        );
        assert_eq!(was[..3], now[..3]);
        rotations_changed += usize::from(was[3..] != now[3..]);
    }
    assert!(rotations_changed > 35, "{rotations_changed}");
    let unknown = run_str(&[
        "filter",
        path_str(&walk),
        "-o",
        path_str(&smoothed),
        "--euler",
        "--channels",
        "Wrotation",
    ]);
    assert_ne!(unknown.status.code(), Some(0));
    assert!(
        stderr(&unknown).contains("`Wrotation` is not a channel"),
        "{}",
        stderr(&unknown)
    );
    // Bad requests are errors; a folder with a bad file goes on and exits 1.
    let nothing = run_str(&["filter", path_str(&walk), "-o", path_str(&smoothed)]);
    assert_eq!(nothing.status.code(), Some(1));
    assert!(
        stderr(&nothing).contains("nothing to do"),
        "{}",
        stderr(&nothing)
    );
    let wide = run_str(&[
        "filter",
        path_str(&walk),
        "-o",
        path_str(&smoothed),
        "--gaussian",
        "1e9",
    ]);
    assert_eq!(wide.status.code(), Some(1));
    let missing = run_str(&[
        "filter",
        path_str(&walk),
        "-o",
        path_str(&smoothed),
        "--euler",
        "--joints",
        "Tail",
    ]);
    assert!(
        stderr(&missing).contains("there is no joint named `Tail`"),
        "{}",
        stderr(&missing)
    );
    let takes = folder.path().join("takes");
    std::fs::create_dir_all(takes.join("day 1")).expect("folders");
    std::fs::copy(&flipped, takes.join("day 1").join("flip.bvh")).expect("copied");
    std::fs::copy(data("error_nan.bvh"), takes.join("broken.bvh")).expect("copied");
    let filtered = folder.path().join("filtered");
    let all = run_str(&[
        "filter",
        path_str(&takes),
        "-o",
        path_str(&filtered),
        "--euler",
    ]);
    assert_eq!(all.status.code(), Some(1), "one file is bad");
    assert!(filtered.join("day 1").join("flip.bvh").is_file());
    assert!(
        stdout(&all).contains("1 files filtered, 1 failed; jumps over 180 degrees 1 -> 0"),
        "{}",
        stdout(&all)
    );
}

#[test]
fn cleanup_locks_the_feet_and_says_how_much_each_slid_before_and_after() {
    let (folder, walk) = demo_file();
    let output = folder.path().join("locked.bvh");
    let locked = run_str(&[
        "cleanup",
        path_str(&walk),
        "-o",
        path_str(&output),
        "--lock-feet",
    ]);
    assert_eq!(locked.status.code(), Some(0), "{}", stderr(&locked));
    for foot in ["LeftFoot", "RightFoot"] {
        assert!(
            stdout(&locked).contains(&format!("{foot}: ")) && stdout(&locked).contains("sliding"),
            "{}",
            stdout(&locked)
        );
    }
    assert!(read_file(&output).is_ok());
    // Each foot's toe point is reported under it, before and after.
    for toe in ["LeftToeBase", "RightToeBase"] {
        assert!(
            stdout(&locked).contains(&format!("\n  toe {toe}: ")),
            "{}",
            stdout(&locked)
        );
    }
    assert_eq!(stdout(&locked).matches(" -> ").count(), 4 * 2);
    // Toes named beside their feet are their toe points, not feet pinned against their own
    // ankles: the same clean-up, byte for byte.
    let named = folder.path().join("named.bvh");
    let with_toes = run_str(&[
        "cleanup",
        path_str(&walk),
        "-o",
        path_str(&named),
        "--lock-feet",
        "--feet",
        "LeftFoot,RightFoot,LeftToeBase,RightToeBase",
    ]);
    assert_eq!(with_toes.status.code(), Some(0), "{}", stderr(&with_toes));
    assert_eq!(stdout(&with_toes), stdout(&locked));
    assert_eq!(
        std::fs::read(&named).expect("written"),
        std::fs::read(&output).expect("written")
    );
    let knee = run_str(&[
        "cleanup",
        path_str(&walk),
        "-o",
        path_str(&named),
        "--lock-feet",
        "--feet",
        "LeftLeg",
    ]);
    assert_eq!(knee.status.code(), Some(1));
    assert!(
        stderr(&knee).contains("`LeftLeg` is neither a foot nor a toe"),
        "{}",
        stderr(&knee)
    );
    let nothing = run_str(&["cleanup", path_str(&walk), "-o", path_str(&output)]);
    assert_eq!(nothing.status.code(), Some(1));
    assert!(stderr(&nothing).contains("error: nothing to do: give --lock-feet"));
    let missing = run_str(&[
        "cleanup",
        path_str(&walk),
        "-o",
        path_str(&output),
        "--lock-feet",
        "--feet",
        "LeftPaw",
    ]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(stderr(&missing).contains("there is no joint named `LeftPaw`"));
}

#[test]
fn cleanup_fix_ground_says_how_many_frames_had_a_foot_below_the_floor() {
    let (folder, walk) = demo_file();
    let output = folder.path().join("grounded.bvh");
    let fixed = run_str(&[
        "cleanup",
        path_str(&walk),
        "-o",
        path_str(&output),
        "--lock-feet",
        "--fix-ground",
    ]);
    assert_eq!(fixed.status.code(), Some(0), "{}", stderr(&fixed));
    let text = stdout(&fixed);
    assert!(
        text.contains("frames with a foot below it ->") && text.contains("the root raised on"),
        "{text}"
    );
    assert!(read_file(&output).is_ok());
}

#[test]
fn cleanup_of_a_folder_cleans_every_file_into_the_output_folder_and_names_the_bad_one() {
    let folder = tempfile::tempdir().expect("temp");
    let input = folder.path().join("takes");
    std::fs::create_dir_all(input.join("a")).expect("folder");
    std::fs::create_dir_all(input.join("b/c")).expect("folder");
    std::fs::copy(data("z_up_one_frame.bvh"), input.join("a/one.bvh")).expect("copied");
    std::fs::copy(data("z_up_t_pose.bvh"), input.join("b/c/pose.bvh")).expect("copied");
    std::fs::copy(data("error_missing_brace.bvh"), input.join("broken.bvh")).expect("copied");
    let output = folder.path().join("clean");
    let cleaned = run_str(&[
        "cleanup",
        path_str(&input),
        "-o",
        path_str(&output),
        "--lock-feet",
    ]);
    assert_eq!(cleaned.status.code(), Some(1), "{}", stderr(&cleaned));
    assert!(read_file(&output.join("a/one.bvh")).is_ok());
    assert!(read_file(&output.join("b/c/pose.bvh")).is_ok());
    assert!(!output.join("broken.bvh").exists());
    let errors = stderr(&cleaned);
    assert!(
        errors.contains(&format!("{}:", input.join("broken.bvh").display()))
            && errors.contains("error:"),
        "{errors}"
    );
    assert!(
        stdout(&cleaned).contains("2 files cleaned, 1 failed; sliding"),
        "{}",
        stdout(&cleaned)
    );
    // The output may not be the input folder or inside it.
    for inside in [input.clone(), input.join("a/clean")] {
        let refused = run_str(&[
            "cleanup",
            path_str(&input),
            "-o",
            path_str(&inside),
            "--lock-feet",
        ]);
        assert_eq!(refused.status.code(), Some(1));
        assert!(
            stderr(&refused).contains("error: the output folder is"),
            "{}",
            stderr(&refused)
        );
    }
    assert!(!input.join("a/clean").exists());
}

#[test]
fn simplify_keys_a_range_of_one_joint_within_the_tolerance_and_keeps_the_rest_of_the_text() {
    let (folder, input) = demo_file();
    let output = folder.path().join("keys.bvh");
    let simplified = run_str(&[
        "simplify",
        path_str(&input),
        "-o",
        path_str(&output),
        "--joints",
        "LeftUpLeg",
        "--range",
        "20..200",
        "--tolerance",
        "0.5",
    ]);
    assert_eq!(simplified.status.code(), Some(0), "{}", stderr(&simplified));
    let said = stdout(&simplified);
    assert!(
        said.starts_with("3 channels over frames 20..200: "),
        "{said}"
    );
    let before = bvh_studio::bvh::read_file(&input).expect("reads");
    let after = bvh_studio::bvh::read_file(&output).expect("reads");
    let skeleton = &before.clip.skeleton;
    let thigh = skeleton.find("LeftUpLeg").expect("joint");
    let first = skeleton.first_channel(thigh);
    let thigh_columns = first..first + skeleton.joint(thigh).channels.len();
    let (text_before, text_after) = (
        std::fs::read_to_string(&input).expect("read"),
        std::fs::read_to_string(&output).expect("read"),
    );
    let text_before: Vec<&str> = text_before.lines().collect();
    let text_after: Vec<&str> = text_after.lines().collect();
    assert_eq!(text_before.len(), text_after.len());
    let first_frame_line = text_before
        .iter()
        .position(|line| line.starts_with("Frame Time"))
        .expect("motion")
        + 1;
    for (index, (was, now)) in text_before.iter().zip(&text_after).enumerate() {
        let frame = index.checked_sub(first_frame_line);
        if frame.is_none_or(|frame| !(20..200).contains(&frame)) {
            assert_eq!(was, now, "line {index}");
            continue;
        }
        let frame = frame.expect("a frame");
        for (column, (a, b)) in before
            .clip
            .motion
            .frame(frame)
            .iter()
            .zip(after.clip.motion.frame(frame))
            .enumerate()
        {
            if thigh_columns.contains(&column) {
                assert!((a - b).abs() <= 0.5 + 1e-3, "frame {frame} column {column}");
            } else {
                assert_eq!(a.to_bits(), b.to_bits(), "frame {frame} column {column}");
            }
        }
    }
    let missing = run_str(&[
        "simplify",
        path_str(&input),
        "-o",
        path_str(&output),
        "--joints",
        "Tail",
    ]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(stderr(&missing).contains("error: there is no joint named `Tail`"));
}

/// Every joint's world position at every frame of `clip`, worked out here on its own (in
/// f64, a matrix per channel in the order listed, position channels replacing the OFFSET's
/// components) rather than by the library's forward kinematics.
fn positions_by_hand(clip: &bvh_studio::motion::Clip) -> Vec<Vec<glam::DVec3>> {
    use bvh_studio::motion::Channel;
    use glam::{DMat4, DVec3};
    let skeleton = &clip.skeleton;
    (0..clip.motion.frame_count())
        .map(|frame| {
            let row = clip.motion.frame(frame);
            let mut world: Vec<DMat4> = Vec::new();
            for (index, joint) in skeleton.joints().iter().enumerate() {
                let first = skeleton.first_channel(bvh_studio::motion::JointId(index as u32));
                let mut translation = joint.offset.as_dvec3();
                let mut rotation = DMat4::IDENTITY;
                for (offset, channel) in joint.channels.iter().enumerate() {
                    let value = f64::from(row[first + offset]);
                    match channel {
                        Channel::PositionX => translation.x = value,
                        Channel::PositionY => translation.y = value,
                        Channel::PositionZ => translation.z = value,
                        Channel::RotationX => {
                            rotation *= DMat4::from_rotation_x(value.to_radians())
                        }
                        Channel::RotationY => {
                            rotation *= DMat4::from_rotation_y(value.to_radians())
                        }
                        Channel::RotationZ => {
                            rotation *= DMat4::from_rotation_z(value.to_radians())
                        }
                    }
                }
                let local = DMat4::from_translation(translation) * rotation;
                let parent = joint
                    .parent
                    .map_or(DMat4::IDENTITY, |parent| world[parent.index()]);
                world.push(parent * local);
            }
            world
                .iter()
                .map(|matrix| matrix.transform_point3(DVec3::ZERO))
                .collect()
        })
        .collect()
}

#[test]
fn diff_of_a_take_with_itself_is_zero_and_with_an_edit_is_the_edit_alone() {
    let (folder, walk) = demo_file();
    let same = run_str(&["diff", path_str(&walk), path_str(&walk), "--json"]);
    assert_eq!(same.status.code(), Some(0), "{}", stderr(&same));
    let report: serde_json::Value = serde_json::from_slice(&same.stdout).expect("JSON");
    assert_eq!(report["mean"], 0.0);
    assert_eq!(report["max"], 0.0);
    let clip = read_file(&walk).expect("loads").clip;
    assert_eq!(report["matched"], clip.skeleton.joints().len());
    assert!(report["only_in_a"].as_array().expect("a list").is_empty());
    // The left thigh turned 20 degrees more over frames 10 to 19, in the text.
    let thigh = clip
        .skeleton
        .ids()
        .find(|&joint| clip.skeleton.joint(joint).name == "LeftUpLeg")
        .expect("a thigh");
    let column = clip.skeleton.first_channel(thigh) + 1;
    let text = std::fs::read_to_string(&walk).expect("read");
    let first_frame = text
        .lines()
        .position(|line| line.starts_with("Frame Time"))
        .expect("motion")
        + 1;
    let edited_text: String = text
        .lines()
        .enumerate()
        .map(|(index, line)| {
            let frame = index.checked_sub(first_frame);
            if frame.is_some_and(|frame| (10..20).contains(&frame)) {
                let mut numbers: Vec<String> = line.split_whitespace().map(str::to_owned).collect();
                let value: f32 = numbers[column].parse().expect("a number");
                numbers[column] = format!("{}", value + 20.0);
                numbers.join(" ") + "\n"
            } else {
                format!("{line}\n")
            }
        })
        .collect();
    let edited = folder.path().join("edited.bvh");
    std::fs::write(&edited, edited_text).expect("written");
    let diff = run_str(&["diff", path_str(&walk), path_str(&edited), "--json"]);
    assert_eq!(diff.status.code(), Some(0), "{}", stderr(&diff));
    let report: serde_json::Value = serde_json::from_slice(&diff.stdout).expect("JSON");
    let edited_clip = read_file(&edited).expect("loads").clip;
    let (before, after) = (positions_by_hand(&clip), positions_by_hand(&edited_clip));
    let below_thigh: Vec<bool> = clip
        .skeleton
        .ids()
        .map(|joint| clip.skeleton.ancestors(joint).any(|above| above == thigh))
        .collect();
    let joints = report["joints"].as_array().expect("joints");
    assert_eq!(joints.len(), clip.skeleton.joints().len());
    let mut moved = 0;
    for (index, figures) in joints.iter().enumerate() {
        assert_eq!(
            figures["joint"],
            clip.skeleton.joints()[index].name.as_str()
        );
        let distances: Vec<f64> = before
            .iter()
            .zip(&after)
            .map(|(a, b)| a[index].distance(b[index]))
            .collect();
        let mean = distances.iter().sum::<f64>() / distances.len() as f64;
        let (frame, max) =
            distances.iter().enumerate().fold(
                (0, 0.0),
                |best, (frame, &d)| if d > best.1 { (frame, d) } else { best },
            );
        let (reported_mean, reported_max) = (
            figures["mean"].as_f64().expect("a mean"),
            figures["max"].as_f64().expect("a max"),
        );
        assert!(
            (reported_mean - mean).abs() < 1e-3,
            "{figures} against {mean}"
        );
        assert!((reported_max - max).abs() < 1e-3, "{figures} against {max}");
        if below_thigh[index] {
            assert!(max > 1.0, "{figures}");
            assert!((10..20).contains(&figures["frame"].as_u64().expect("a frame")));
            assert!((10..20).contains(&frame));
            moved += 1;
        } else {
            assert_eq!(reported_max, 0.0, "{figures} is not below the thigh");
        }
    }
    assert!(moved >= 3, "{moved}");
    // The text: a table and a summary; a bad file is its error.
    let text = run_str(&["diff", path_str(&walk), path_str(&edited), "--align-root"]);
    assert_eq!(text.status.code(), Some(0), "{}", stderr(&text));
    assert!(
        stdout(&text).contains(&format!(
            "{} joints matched over {} frames, roots aligned at frame 0",
            clip.skeleton.joints().len(),
            clip.motion.frame_count()
        )),
        "{}",
        stdout(&text)
    );
    let bad = run_str(&["diff", path_str(&walk), path_str(&data("error_nan.bvh"))]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(stderr(&bad).contains("error_nan.bvh:"), "{}", stderr(&bad));
}

//! The character creator's core: characters built and animated by commands save to standard
//! BVH files that read back with the same skeleton and poses, templates round trip, a captured
//! file keeps its motion when its skeleton changes, and `bvh-studio new` as a user runs it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use bvh_studio::bvh::{FrameOrigin, read_bvh, read_file, write_bvh};
use bvh_studio::edit::{Document, EditCommand, Falloff, Interpolation, Template, Timing};
use bvh_studio::motion::{
    Channel, ChannelLayout, Clip, ForwardKinematics, JointId, Pose, PositionChannels, Skeleton,
};
use glam::Vec3;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// World positions of every joint and End Site of a clip at a frame.
fn clip_positions(clip: &Clip, frame: usize, position_channels: PositionChannels) -> Vec<Vec3> {
    let mut kinematics = ForwardKinematics::new(&clip.skeleton, position_channels);
    let mut pose = Pose::default();
    kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
    pose.positions().collect()
}

/// World positions of every joint and End Site as the editor shows the document at a frame.
fn document_positions(document: &mut Document, frame: usize) -> Vec<Vec3> {
    let mut kinematics = ForwardKinematics::new(document.skeleton(), PositionChannels::Replace);
    let mut pose = Pose::default();
    document.evaluate_frame(frame, &mut kinematics, &mut pose);
    pose.positions().collect()
}

fn assert_close(actual: &[Vec3], expected: &[Vec3], what: &str) {
    assert_eq!(actual.len(), expected.len(), "{what}");
    for (joint, (a, e)) in actual.iter().zip(expected).enumerate() {
        assert!(
            a.distance(*e) < 1e-3,
            "{what}: joint {joint} at {a}, expected {e}"
        );
    }
}

fn joint(document: &Document, name: &str) -> JointId {
    document
        .find_joint(name)
        .unwrap_or_else(|| panic!("no joint {name}"))
}

fn column(document: &Document, name: &str, channel: Channel) -> usize {
    document
        .skeleton()
        .channel_index(joint(document, name), channel)
        .unwrap_or_else(|| panic!("{name} has no {channel:?}"))
}

fn key(channel: usize, frame: usize, value: f32, interpolation: Interpolation) -> EditCommand {
    EditCommand::SetKey {
        channel,
        frame,
        value,
        interpolation,
    }
}

/// Checks `text` against the strict BVH grammar that other importers (Blender's, three.js's
/// BVHLoader) expect, independently of this program's tolerant reader: exact keywords, one
/// item per line, an OFFSET and (for joints) a CHANNELS line in every node, an End Site in
/// every leaf, and exactly one value per channel on each of `Frames` motion lines. Returns
/// the joint names (End Sites left out) in file order.
fn assert_strict_bvh(text: &str) -> Vec<String> {
    let mut lines = text.lines().map(str::trim);
    assert_eq!(lines.next(), Some("HIERARCHY"));
    let mut names = Vec::new();
    let mut channel_total = 0;
    // Each open node: whether it is an End Site, and whether it has a child.
    let mut open: Vec<(bool, bool)> = Vec::new();
    let mut expect_open_brace = false;
    loop {
        let line = lines.next().expect("the hierarchy ends with MOTION");
        if expect_open_brace {
            assert_eq!(line, "{", "a node's name is followed by a brace alone");
            expect_open_brace = false;
            // OFFSET comes first in every node, then CHANNELS in joints.
            let offset: Vec<&str> = lines.next().expect("OFFSET").split_whitespace().collect();
            assert_eq!(offset.len(), 4, "{offset:?}");
            assert_eq!(offset[0], "OFFSET");
            for number in &offset[1..] {
                number.parse::<f64>().expect("an OFFSET number");
            }
            if !open.last().expect("a node").0 {
                let channels: Vec<&str> =
                    lines.next().expect("CHANNELS").split_whitespace().collect();
                assert_eq!(channels[0], "CHANNELS", "{channels:?}");
                let count: usize = channels[1].parse().expect("a channel count");
                assert_eq!(channels.len(), count + 2, "{channels:?}");
                for channel in &channels[2..] {
                    assert!(
                        [
                            "Xposition",
                            "Yposition",
                            "Zposition",
                            "Xrotation",
                            "Yrotation",
                            "Zrotation"
                        ]
                        .contains(channel),
                        "{channel}"
                    );
                }
                channel_total += count;
            }
            continue;
        }
        if line == "MOTION" {
            assert!(open.is_empty(), "braces left open");
            break;
        }
        if line == "}" {
            let (is_end_site, has_child) = open.pop().expect("a node to close");
            assert!(is_end_site || has_child, "a leaf joint without an End Site");
            continue;
        }
        let (keyword, name) = line.split_once(' ').unwrap_or((line, ""));
        match keyword {
            "ROOT" => assert!(open.is_empty(), "ROOT inside a node"),
            "JOINT" => assert!(!open.is_empty(), "JOINT outside a node"),
            "End" => assert_eq!(name, "Site", "{line}"),
            _ => panic!("unexpected hierarchy line {line:?}"),
        }
        if let Some(parent) = open.last_mut() {
            assert!(!parent.0, "an End Site has no children");
            parent.1 = true;
        }
        if keyword != "End" {
            assert!(
                !name.is_empty() && !name.contains(char::is_whitespace),
                "{line}"
            );
            names.push(name.to_owned());
        }
        open.push((keyword == "End", false));
        expect_open_brace = true;
    }
    let frames = lines.next().expect("Frames:");
    let frame_count: usize = frames
        .strip_prefix("Frames:")
        .expect("Frames:")
        .trim()
        .parse()
        .expect("a frame count");
    let frame_time = lines.next().expect("Frame Time:");
    let seconds: f64 = frame_time
        .strip_prefix("Frame Time:")
        .expect("Frame Time:")
        .trim()
        .parse()
        .expect("a frame time");
    assert!(seconds > 0.0);
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), frame_count, "one line per frame");
    for row in rows {
        let values: Vec<f64> = row
            .split_whitespace()
            .map(|number| number.parse().expect("a motion number"))
            .collect();
        assert_eq!(values.len(), channel_total, "{row}");
        assert!(values.iter().all(|value| value.is_finite()));
    }
    names
}

#[test]
fn a_three_joint_arm_built_by_commands_saves_and_reads_back_with_the_same_poses() {
    let mut document =
        Document::new_character(Template::Root, Timing::default()).expect("a new character");
    assert_eq!(document.falloff(), Falloff::Hold);
    let bones = [
        ("Root", "UpperArm", Vec3::new(5.0, 0.0, 0.0)),
        ("UpperArm", "ForeArm", Vec3::new(30.0, 0.0, 0.0)),
        ("ForeArm", "Hand", Vec3::new(25.0, 0.0, 2.0)),
    ];
    for (parent, name, offset) in bones {
        document
            .apply(EditCommand::AddJoint {
                parent: joint(&document, parent),
                name: name.to_owned(),
                offset,
                channels: ChannelLayout::JOINT,
            })
            .expect("a valid joint");
    }
    let names: Vec<&str> = document
        .skeleton()
        .joints()
        .iter()
        .map(|joint| joint.name.as_str())
        .collect();
    assert_eq!(names, ["Root", "UpperArm", "ForeArm", "Hand", "Hand End"]);

    // Two keys per animated channel, at frames 10 and 40.
    let (first, last) = (10, 40);
    let keys = [
        (
            "UpperArm",
            Channel::RotationZ,
            30.0,
            -45.0,
            Interpolation::Smooth,
        ),
        (
            "UpperArm",
            Channel::RotationY,
            0.0,
            60.0,
            Interpolation::Linear,
        ),
        (
            "ForeArm",
            Channel::RotationZ,
            90.0,
            10.0,
            Interpolation::Linear,
        ),
        (
            "Hand",
            Channel::RotationX,
            -20.0,
            35.0,
            Interpolation::Smooth,
        ),
        (
            "Root",
            Channel::PositionY,
            100.0,
            120.0,
            Interpolation::Linear,
        ),
    ];
    let mut commands = Vec::new();
    for (name, channel, at_first, at_last, interpolation) in keys {
        let channel = column(&document, name, channel);
        commands.push(key(channel, first, at_first, interpolation));
        commands.push(key(channel, last, at_last, interpolation));
    }
    document
        .apply(EditCommand::Batch(commands))
        .expect("valid keys");

    let baked = document.baked_clip();
    let saved = write_bvh(&baked, None, FrameOrigin::New);
    let text = String::from_utf8(saved.clone()).expect("text");
    for line in [
        "ROOT Root",
        "JOINT UpperArm",
        "JOINT ForeArm",
        "JOINT Hand",
        "End Site",
        "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
        "CHANNELS 3 Zrotation Xrotation Yrotation",
        "Frames: 60",
    ] {
        assert!(text.contains(line), "{line} missing from\n{text}");
    }
    assert_eq!(
        assert_strict_bvh(&text),
        ["Root", "UpperArm", "ForeArm", "Hand"]
    );
    let reread = read_bvh(saved).expect("the saved file reads");
    assert!(reread.warnings.is_empty(), "{:?}", reread.warnings);
    assert_eq!(reread.clip.skeleton, *document.skeleton());
    assert_eq!(reread.clip.motion.frame_count(), 60);

    let halfway = (first + last) / 2;
    for frame in [first, halfway, last] {
        let editor = document_positions(&mut document, frame);
        // This program and Blender replace the OFFSET by position channels, three.js adds
        // them: with the root's OFFSET at zero both read the same pose.
        for position_channels in [PositionChannels::Replace, PositionChannels::Add] {
            let read = clip_positions(&reread.clip, frame, position_channels);
            assert_close(
                &read,
                &editor,
                &format!("frame {frame} {position_channels:?}"),
            );
        }
    }
    // The keys really move the arm, and halfway is between the keys.
    let at_first = document_positions(&mut document, first);
    let at_half = document_positions(&mut document, halfway);
    let at_last = document_positions(&mut document, last);
    let hand = joint(&document, "Hand").index();
    assert!(at_first[hand].distance(at_half[hand]) > 1.0);
    assert!(at_half[hand].distance(at_last[hand]) > 1.0);
    assert!(
        (at_half[0].y - 110.0).abs() < 1e-4,
        "root halfway up: {}",
        at_half[0]
    );
    // Hold keeps the outer keys before and after them.
    assert_close(
        &document_positions(&mut document, 0),
        &at_first,
        "before the first key",
    );
    assert_close(
        &document_positions(&mut document, 59),
        &at_last,
        "after the last key",
    );
}

#[test]
fn the_humanoid_template_round_trips_with_its_skeleton_and_rest_pose() {
    let document =
        Document::new_character(Template::Humanoid, Timing::default()).expect("a new character");
    let clip = document.baked_clip();
    assert_eq!(clip.skeleton, bvh_studio::demo::demo_clip().skeleton);
    let text = write_bvh(&clip, None, FrameOrigin::New);
    let names = assert_strict_bvh(std::str::from_utf8(&text).expect("text"));
    assert_eq!(names.len(), 21);
    let reread = read_bvh(text).expect("reads");
    assert!(reread.warnings.is_empty(), "{:?}", reread.warnings);
    assert_eq!(reread.clip, clip);
    for position_channels in [PositionChannels::Replace, PositionChannels::Add] {
        let rest = clip_positions(&reread.clip, 30, position_channels);
        assert_close(
            &rest,
            &clip_positions(&clip, 0, PositionChannels::Replace),
            "rest pose",
        );
        let lowest = rest.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
        assert!(lowest.abs() < 1e-4, "the feet touch the floor: {lowest}");
    }
}

/// Each joint's channel values at a frame, by joint name and channel.
fn values_by_channel(clip: &Clip, frame: usize) -> Vec<(String, Channel, f32)> {
    let skeleton: &Skeleton = &clip.skeleton;
    skeleton
        .ids()
        .flat_map(|id| {
            let joint = skeleton.joint(id);
            let first = skeleton.first_channel(id);
            joint
                .channels
                .iter()
                .enumerate()
                .map(move |(k, &channel)| {
                    (
                        joint.name.clone(),
                        channel,
                        clip.motion.frame(frame)[first + k],
                    )
                })
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn a_captured_file_keeps_its_motion_when_its_skeleton_changes() {
    let file = data("two_roots.bvh");
    let original = std::fs::read(&file).expect("the fixture");
    let loaded = read_file(&file).expect("reads");
    let mut document = Document::new(loaded.clip.clone());
    let chest = joint(&document, "Chest");
    document
        .apply(EditCommand::AddJoint {
            parent: chest,
            name: "Head".into(),
            offset: Vec3::new(0.0, 8.0, 0.0),
            channels: ChannelLayout::JOINT,
        })
        .expect("a new joint");
    document
        .apply(EditCommand::DeleteJoint {
            joint: joint(&document, "Chest"),
        })
        .expect("Chest can go");
    document
        .apply(EditCommand::SetChannels {
            joint: joint(&document, "Partner"),
            channels: ChannelLayout::ROOT,
        })
        .expect("the partner turns too");
    let names: Vec<&str> = document
        .skeleton()
        .joints()
        .iter()
        .map(|joint| joint.name.as_str())
        .collect();
    assert_eq!(
        names,
        ["Hips", "Head", "Head End", "Partner", "Partner End"]
    );
    let head = joint(&document, "Head");
    // Chest's offset went to Head, so Head is where it was at rest.
    assert_eq!(
        document.skeleton().joint(head).offset,
        Vec3::new(0.0, 18.0, 0.0)
    );

    // Saved through the faithful writer, which falls back to the clean layout because the
    // skeleton is not the file's any more.
    let saved = write_bvh(
        &document.baked_clip(),
        Some(&loaded.source),
        FrameOrigin::Same,
    );
    let reread = read_bvh(saved).expect("reads");
    assert!(reread.warnings.is_empty(), "{:?}", reread.warnings);
    assert_eq!(reread.clip, document.baked_clip());
    for frame in 0..loaded.clip.motion.frame_count() {
        let before = values_by_channel(&loaded.clip, frame);
        let after = values_by_channel(&reread.clip, frame);
        for (name, channel, value) in &before {
            if name == "Chest" {
                assert!(!after.iter().any(|(other, _, _)| other == name));
                continue;
            }
            let kept = after
                .iter()
                .find(|(other, other_channel, _)| other == name && other_channel == channel)
                .map(|(_, _, value)| *value);
            assert_eq!(kept, Some(*value), "{name} {channel:?} at frame {frame}");
        }
        // The new channels are at rest.
        for (name, channel, value) in &after {
            let new = !before
                .iter()
                .any(|(other, other_channel, _)| other == name && other_channel == channel);
            if new {
                assert!(channel.is_rotation(), "{name} {channel:?}");
                assert_eq!(*value, 0.0, "{name} {channel:?}");
            }
        }
    }

    // Undone back to the file's skeleton, the faithful writer gives the file again.
    while document.undo() {}
    assert!(!document.is_dirty());
    let unchanged = write_bvh(
        &document.baked_clip(),
        Some(&loaded.source),
        FrameOrigin::Same,
    );
    assert_eq!(unchanged, original);
}

#[test]
fn the_roots_of_a_file_with_two_skeletons_can_change_places() {
    let loaded = read_file(&data("two_roots.bvh")).expect("reads");
    let mut document = Document::new(loaded.clip.clone());
    let partner = joint(&document, "Partner");
    assert_eq!(document.sibling_place(partner), Some((1, 2)));
    document
        .apply(EditCommand::MoveJoint {
            joint: partner,
            to_index: 0,
        })
        .expect("a valid place");
    let names: Vec<&str> = document
        .skeleton()
        .joints()
        .iter()
        .map(|joint| joint.name.as_str())
        .collect();
    assert_eq!(
        names,
        ["Partner", "Partner End", "Hips", "Chest", "Chest End"]
    );
    // Rows are now the partner's three values, then the first skeleton's nine.
    let baked = document.baked_clip();
    for frame in 0..2 {
        let before = loaded.clip.motion.frame(frame);
        let after = baked.motion.frame(frame);
        assert_eq!(after[..3], before[9..]);
        assert_eq!(after[3..], before[..9]);
    }
    let reread =
        read_bvh(write_bvh(&baked, Some(&loaded.source), FrameOrigin::Same)).expect("reads");
    assert_eq!(reread.clip, baked);
}

#[test]
fn an_offset_change_is_saved_faithfully_and_a_new_rotation_order_keeps_each_axis() {
    let file = data("channel_orders.bvh");
    let original = String::from_utf8(std::fs::read(&file).expect("the fixture")).expect("text");
    let loaded = read_file(&file).expect("reads");
    let mut document = Document::new(loaded.clip.clone());
    document
        .apply(EditCommand::SetOffset {
            joint: joint(&document, "Yzx"),
            offset: Vec3::new(0.0, 2.5, 0.0),
        })
        .expect("an offset");
    let saved = write_bvh(
        &document.baked_clip(),
        Some(&loaded.source),
        FrameOrigin::Same,
    );
    let saved = String::from_utf8(saved).expect("text");
    let changed: Vec<(&str, &str)> = original
        .lines()
        .zip(saved.lines())
        .filter(|(before, after)| before != after)
        .collect();
    assert_eq!(
        changed,
        [("\t\t\t\t\tOFFSET 0 1 0", "\t\t\t\t\tOFFSET 0 2.5 0")]
    );

    // Xyz becomes ZYX: its x, y and z angles keep their values (10, 20 and 30 degrees).
    let xyz = joint(&document, "Xyz");
    document
        .apply(EditCommand::SetChannels {
            joint: xyz,
            channels: ChannelLayout {
                positions: false,
                rotation_order: bvh_studio::motion::RotationOrder::Zyx,
            },
        })
        .expect("a layout");
    let saved = write_bvh(
        &document.baked_clip(),
        Some(&loaded.source),
        FrameOrigin::Same,
    );
    let reread = read_bvh(saved).expect("reads");
    assert_eq!(reread.clip, document.baked_clip());
    let skeleton = &reread.clip.skeleton;
    let xyz = skeleton.find("Xyz").expect("joint");
    assert_eq!(skeleton.rotation_order(xyz), "ZYX");
    let row = reread.clip.motion.frame(0);
    for (channel, value) in [
        (Channel::RotationX, 10.0),
        (Channel::RotationY, 20.0),
        (Channel::RotationZ, 30.0),
    ] {
        let column = skeleton.channel_index(xyz, channel).expect("channel");
        assert_eq!(row[column], value);
    }
    // The joint without channels and the one without an End Site are as they were.
    assert!(
        skeleton
            .joint(skeleton.find("NoChannels").expect("joint"))
            .channels
            .is_empty()
    );
    let missing = skeleton.find("Missing").expect("joint");
    assert!(skeleton.joint(missing).channels.is_empty());
}

// The command line.

fn run(arguments: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bvh-studio"))
        .args(arguments)
        .output()
        .expect("the program runs")
}

fn run_with(arguments: &[&str], output: &Path) -> Output {
    let mut all: Vec<&std::ffi::OsStr> = arguments.iter().map(std::ffi::OsStr::new).collect();
    all.push("-o".as_ref());
    all.push(output.as_os_str());
    run(&all)
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

#[test]
fn new_writes_a_template_in_its_rest_pose_ready_for_edit() {
    let folder = tempfile::tempdir().expect("temp");
    let humanoid = folder.path().join("humanoid.bvh");
    let output = run_with(&["new", "--template", "humanoid"], &humanoid);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(output.stdout.is_empty() && output.stderr.is_empty());
    let loaded = read_file(&humanoid).expect("reads");
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    assert_eq!(loaded.clip.skeleton, Template::Humanoid.skeleton());
    assert_eq!(loaded.clip.motion.frame_count(), 60);
    assert!((loaded.clip.motion.frame_time_secs() - 1.0 / 30.0).abs() < 1e-12);
    let text = std::fs::read_to_string(&humanoid).expect("text");
    assert!(text.starts_with("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 "));
    // Every joint has its CHANNELS line (three.js and Blender need one).
    let joints = text.matches("JOINT ").count() + text.matches("ROOT ").count();
    assert_eq!(joints, 21);
    assert_eq!(text.matches("CHANNELS ").count(), joints);
    assert_eq!(text.matches("End Site").count(), 5);

    let chain = folder.path().join("chain.bvh");
    let output = run_with(
        &["new", "--template", "chain", "--frames", "5", "--fps", "24"],
        &chain,
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let loaded = read_file(&chain).expect("reads");
    assert_eq!(loaded.clip.skeleton, Template::Chain.skeleton());
    assert_eq!(loaded.clip.motion.frame_count(), 5);
    assert!((loaded.clip.motion.frame_time_secs() - 1.0 / 24.0).abs() < 1e-12);

    // Ready for `edit`.
    let keyed = folder.path().join("keyed.bvh");
    let output = run_with(
        &[
            "edit",
            chain.to_str().expect("UTF-8"),
            "--key",
            "Segment2.Zrotation@4=30",
            "--falloff",
            "hold",
        ],
        &keyed,
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let edited = read_file(&keyed).expect("reads");
    let segment = edited.clip.skeleton.find("Segment2").expect("joint");
    let column = edited
        .clip
        .skeleton
        .channel_index(segment, Channel::RotationZ)
        .expect("channel");
    for frame in 0..5 {
        assert_eq!(edited.clip.motion.frame(frame)[column], 30.0);
    }
}

#[test]
fn new_reports_bad_settings_and_unwritable_outputs() {
    let folder = tempfile::tempdir().expect("temp");
    let target = folder.path().join("out.bvh");
    let shown = target.display().to_string();
    for (arguments, message) in [
        (
            vec!["--frames", "0"],
            "--frames must be at least 1".to_owned(),
        ),
        (
            vec!["--fps", "0"],
            "--fps must be a positive number, not 0".to_owned(),
        ),
        (
            vec!["--fps", "-24"],
            "--fps must be a positive number, not -24".to_owned(),
        ),
        (
            vec!["--fps", "nan"],
            "--fps must be a positive number, not NaN".to_owned(),
        ),
        (
            vec!["--fps", "inf"],
            "--fps must be a positive number, not inf".to_owned(),
        ),
        (
            vec!["--frames", "99999999999"],
            "99999999999 frames of 66 channels are more than 268435456 values".to_owned(),
        ),
    ] {
        let mut all = vec!["new", "--template", "humanoid"];
        all.extend(&arguments);
        let output = run_with(&all, &target);
        assert_eq!(
            output.status.code(),
            Some(1),
            "{arguments:?}: {}",
            stderr(&output)
        );
        assert_eq!(stderr(&output).trim(), format!("{shown}: error: {message}"));
    }
    assert_eq!(std::fs::read_dir(folder.path()).expect("list").count(), 0);

    let unwritable = folder.path().join("missing folder").join("out.bvh");
    let output = run_with(&["new", "--template", "chain"], &unwritable);
    assert_eq!(output.status.code(), Some(1));
    assert!(
        stderr(&output).starts_with(&format!(
            "{}: error: cannot write the file",
            unwritable.display()
        )),
        "{}",
        stderr(&output)
    );
    assert_eq!(std::fs::read_dir(folder.path()).expect("list").count(), 0);

    // Usage errors exit 2.
    for arguments in [
        vec!["new", "--template", "robot"],
        vec!["new", "--template", "chain", "--frames", "many"],
        vec!["new", "--template", "chain", "--frames", "-3"],
    ] {
        let output = run_with(&arguments, &target);
        assert_eq!(output.status.code(), Some(2), "{arguments:?}");
    }
    let no_output = run(&["new".as_ref(), "--template".as_ref(), "chain".as_ref()]);
    assert_eq!(no_output.status.code(), Some(2));
    let no_template = run_with(&["new"], &target);
    assert_eq!(no_template.status.code(), Some(2));
}

//! One small fixture in `tests/data/` per dialect quirk and defect the reader handles, with
//! the exact `line:col` of every warning and error, forward kinematics against hand-computed
//! poses, and a read → write → read round trip of every fixture.

mod hostile_files;

use std::path::{Path, PathBuf};

use bvh_studio::bvh::{FrameOrigin, LoadedBvh, read_bvh, read_file, write_bvh};
use bvh_studio::motion::{ForwardKinematics, Pose, PositionChannels};
use glam::Vec3;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn load(name: &str) -> LoadedBvh {
    read_file(&data(name)).unwrap_or_else(|error| panic!("{error}"))
}

fn load_clean(name: &str) -> LoadedBvh {
    let loaded = load(name);
    assert!(loaded.warnings.is_empty(), "{name}: {:?}", loaded.warnings);
    loaded
}

/// `LINE:COL: warning: MESSAGE` lines of a fixture.
fn warnings(name: &str) -> Vec<String> {
    load(name)
        .warnings
        .iter()
        .map(ToString::to_string)
        .collect()
}

fn error(name: &str) -> String {
    match read_file(&data(name)) {
        Ok(_) => panic!("{name} loaded"),
        Err(error) => error.to_string(),
    }
}

fn names(loaded: &LoadedBvh) -> Vec<&str> {
    loaded
        .clip
        .skeleton
        .joints()
        .iter()
        .map(|joint| joint.name.as_str())
        .collect()
}

fn positions(loaded: &LoadedBvh, frame: usize, mode: PositionChannels) -> Vec<Vec3> {
    let mut kinematics = ForwardKinematics::new(&loaded.clip.skeleton, mode);
    let mut pose = Pose::default();
    kinematics.evaluate_frame(&loaded.clip.motion, frame, &mut pose);
    pose.positions().collect()
}

fn assert_near(actual: Vec3, expected: Vec3) {
    assert!(
        (actual - expected).length() < 1e-3,
        "{actual} is not {expected}"
    );
}

/// The standard two-frame fixture every line-ending and layout variant must equal.
fn reference() -> LoadedBvh {
    load_clean("braces_on_keyword_lines.bvh")
}

#[test]
fn every_line_ending_style_reads_the_same_clip() {
    for name in [
        "line_endings_mixed.bvh",
        "line_endings_cr.bvh",
        "bom.bvh",
        "blank_lines.bvh",
    ] {
        let loaded = load_clean(name);
        assert_eq!(loaded.clip, reference().clip, "{name}");
    }
}

#[test]
fn keywords_in_any_case_and_free_layout_read_the_same_clip() {
    assert_eq!(load_clean("lowercase_keywords.bvh").clip, reference().clip);
    assert_eq!(reference().clip.motion.frame(1)[8], 18.0);
}

#[test]
fn names_keep_spaces_colons_dots_and_dashes_and_text_after_end_site_is_ignored() {
    let loaded = load_clean("names_with_spaces.bvh");
    assert_eq!(
        names(&loaded),
        [
            "Bip01",
            "Bip01 Neck",
            "mixamorig:Head.L-1",
            "mixamorig:Head.L-1 End"
        ]
    );
    assert!(loaded.clip.skeleton.joints()[3].is_end_site);
}

#[test]
fn joints_may_have_zero_to_six_channels_in_any_order() {
    let loaded = load_clean("channel_orders.bvh");
    let skeleton = &loaded.clip.skeleton;
    let counts: Vec<usize> = skeleton
        .joints()
        .iter()
        .map(|joint| joint.channels.len())
        .collect();
    assert_eq!(counts, [6, 0, 1, 3, 3, 0, 0]);
    let orders: Vec<String> = skeleton
        .ids()
        .map(|id| skeleton.rotation_order(id))
        .collect();
    assert_eq!(orders, ["ZYX", "", "X", "XYZ", "YZX", "", ""]);
    // Root: Zrotation 90, Xposition 1, Yrotation 0, Yposition 2, Xrotation 0, Zposition 3.
    let world = positions(&loaded, 0, PositionChannels::Replace);
    assert_near(world[0], Vec3::new(1.0, 2.0, 3.0));
    // A 90 degree turn about z takes the child's +y offset to -x.
    assert_near(world[1], Vec3::new(0.0, 2.0, 3.0));
}

#[test]
fn forward_kinematics_matches_hand_computed_poses_in_every_rotation_order() {
    // Root at OFFSET (10, 20, 30) rotated by 30, 45 and 60 degrees about the listed axes in
    // order; its End Site at (1, 2, 3). Expected tips computed from explicit rotation matrices
    // R = R(first) * R(second) * R(third).
    let expected = [
        ("XYZ", Vec3::new(11.25013, 20.11977, 33.5246)),
        ("XZY", Vec3::new(10.77646, 22.80493, 32.35148)),
        ("YXZ", Vec3::new(10.65341, 19.19816, 33.59585)),
        ("YZX", Vec3::new(13.20702, 19.5771, 31.88048)),
        ("ZXY", Vec3::new(12.20005, 22.38555, 31.8625)),
        ("ZYX", Vec3::new(13.39063, 20.11228, 31.5783)),
    ];
    for (order, tip) in expected {
        let channels: Vec<String> = order
            .chars()
            .map(|axis| format!("{axis}rotation"))
            .collect();
        let text = format!(
            "HIERARCHY\nROOT Root\n{{\n\tOFFSET 10 20 30\n\tCHANNELS 3 {}\n\tEnd Site\n\t{{\n\t\tOFFSET 1 2 3\n\t}}\n}}\nMOTION\nFrames: 1\nFrame Time: 0.1\n30 45 60\n",
            channels.join(" ")
        );
        let loaded = read_bvh(text).expect("valid");
        let world = positions(&loaded, 0, PositionChannels::Replace);
        assert_near(world[0], Vec3::new(10.0, 20.0, 30.0));
        assert_near(world[1], tip);
    }
}

#[test]
fn position_channels_on_any_joint_replace_or_add_to_the_offset() {
    let loaded = load_clean("nonroot_positions.bvh");
    // Root: positions (0, 100, 0). Chest: OFFSET (1, 10, 1), positions (2, 3, 4).
    let replaced = positions(&loaded, 0, PositionChannels::Replace);
    assert_near(replaced[0], Vec3::new(0.0, 100.0, 0.0));
    assert_near(replaced[1], Vec3::new(2.0, 103.0, 4.0));
    assert_near(replaced[2], Vec3::new(2.0, 108.0, 4.0));
    let added = positions(&loaded, 0, PositionChannels::Add);
    assert_near(added[0], Vec3::new(0.0, 100.0, 0.0));
    assert_near(added[1], Vec3::new(3.0, 113.0, 5.0));
}

#[test]
fn leaf_joints_need_no_end_site() {
    let loaded = load_clean("leaf_without_end_site.bvh");
    assert_eq!(names(&loaded), ["Hips", "Left", "Right"]);
    assert!(
        loaded
            .clip
            .skeleton
            .joints()
            .iter()
            .all(|joint| !joint.is_end_site)
    );
}

#[test]
fn joint_where_root_belongs_is_read_as_root_with_a_warning() {
    assert_eq!(
        warnings("joint_as_root.bvh"),
        ["2:1: warning: JOINT where ROOT belongs; read as ROOT"]
    );
    let loaded = load("joint_as_root.bvh");
    assert_eq!(loaded.clip.skeleton.roots().count(), 1);
}

#[test]
fn several_roots_make_a_forest() {
    let loaded = load_clean("two_roots.bvh");
    let skeleton = &loaded.clip.skeleton;
    let roots: Vec<&str> = skeleton
        .roots()
        .map(|id| skeleton.joint(id).name.as_str())
        .collect();
    assert_eq!(roots, ["Hips", "Partner"]);
    assert_eq!(skeleton.channel_count(), 12);
    let world = positions(&loaded, 1, PositionChannels::Replace);
    assert_near(world[3], Vec3::new(4.0, 5.0, 6.0));
    assert_near(world[4], Vec3::new(4.0, 55.0, 6.0));
}

#[test]
fn a_file_with_zero_frames_loads() {
    let loaded = load_clean("zero_frames.bvh");
    assert_eq!(loaded.clip.motion.frame_count(), 0);
    assert!((loaded.clip.motion.frame_time_secs() - 0.0333333).abs() < 1e-12);
    // The rest pose stands in for the missing frames.
    let world = positions(&loaded, 0, PositionChannels::Replace);
    assert_near(world[2], Vec3::new(0.0, 15.0, 0.0));
}

#[test]
fn numbers_with_exponents_signs_and_glued_negatives_read() {
    let loaded = load_clean("number_forms.bvh");
    let motion = &loaded.clip.motion;
    assert_eq!(
        motion.frame(0),
        [15.0, -0.0, 0.5, -0.5, 2.0, 0.01, 0.0, -7.5, 3.0]
    );
    assert!(motion.frame(0)[1].is_sign_negative());
    assert_eq!(motion.frame(1)[..3], [-0.0, 10.0, 7.0]);
    assert!((motion.frame_time_secs() - 0.0333).abs() < 1e-12);
}

#[test]
fn frames_wrapped_over_several_lines_read_whole() {
    let loaded = load_clean("wrapped_frames.bvh");
    assert_eq!(
        loaded.clip.motion.values(),
        reference().clip.motion.values()
    );
}

#[test]
fn a_wrong_frame_count_is_a_warning_and_the_rows_present_load() {
    assert_eq!(
        warnings("frame_count_too_high.bvh"),
        ["17:1: warning: the file declares 5 frames but holds 2 frame rows; reading 2"]
    );
    assert_eq!(
        load("frame_count_too_high.bvh").clip.motion.frame_count(),
        2
    );
    assert_eq!(
        warnings("frame_count_too_low.bvh"),
        ["17:1: warning: the file declares 1 frame but holds 2 frame rows; reading 2"]
    );
    assert_eq!(load("frame_count_too_low.bvh").clip.motion.frame_count(), 2);
}

#[test]
fn a_huge_declared_frame_count_allocates_nothing_and_warns() {
    let loaded = load("huge_frame_count.bvh");
    assert_eq!(loaded.clip.motion.frame_count(), 1);
    assert_eq!(loaded.warnings.len(), 1);
    assert!(loaded.warnings[0].message.contains("999999999999"));
}

#[test]
fn short_and_long_last_rows_are_warnings() {
    assert_eq!(
        warnings("short_last_row.bvh"),
        [
            "17:1: warning: the file declares 2 frames but holds 1 frame row; reading 1",
            "20:1: warning: the last frame row has 4 of 9 values; it is ignored",
        ]
    );
    assert_eq!(
        warnings("long_last_row.bvh"),
        ["20:1: warning: a frame row has 11 values where a frame has 9; ignoring the last 2"]
    );
    assert_eq!(
        load("long_last_row.bvh").clip.motion.values(),
        reference().clip.motion.values()
    );
}

#[test]
fn junk_after_the_frames_is_a_warning() {
    assert_eq!(
        warnings("junk_after_frames.bvh"),
        [
            "21:1: warning: text after the last frame is ignored (this line holds 3 values, a frame has 9 values)"
        ]
    );
    assert_eq!(load("junk_after_frames.bvh").clip.motion.frame_count(), 2);
}

#[test]
fn duplicate_joint_names_are_a_warning() {
    assert_eq!(
        warnings("duplicate_names.bvh"),
        ["6:7: warning: joint name `Hips` is used twice"]
    );
}

#[test]
fn a_frame_time_of_zero_is_a_warning_and_becomes_thirty_fps() {
    assert_eq!(
        warnings("zero_frame_time.bvh"),
        ["18:13: warning: Frame Time is 0; using 1/30 s (30 frames per second)"]
    );
    assert!((load("zero_frame_time.bvh").clip.motion.frame_time_secs() - 1.0 / 30.0).abs() < 1e-12);
}

#[test]
fn unrecoverable_input_names_the_file_line_column_and_what_was_expected() {
    let path = |name: &str| data(name).display().to_string();
    for (name, expected) in [
        (
            "error_missing_brace.bvh",
            "15:1: error: expected `}` closing joint `Hips` (opened at 2:5), found `MOTION`",
        ),
        (
            "error_bad_channel.bvh",
            "9:24: error: expected a channel name (Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation), found `Xrot`",
        ),
        (
            "error_nan.bvh",
            "20:7: error: frame 2 holds `nan`; motion values must be finite numbers",
        ),
        (
            "error_infinity.bvh",
            "19:11: error: frame 1 holds `inf`; motion values must be finite numbers",
        ),
        (
            "error_not_a_number.bvh",
            "20:13: error: expected a number in frame 2, found `1,5`",
        ),
        (
            "error_truncated.bvh",
            "10:11: error: expected `{` after End Site, found the end of the file",
        ),
        (
            "error_offset.bvh",
            "8:12: error: expected the OFFSET's y, found `ten`",
        ),
        (
            "error_too_many_channels.bvh",
            "9:11: error: CHANNELS lists 7 channels; a joint has at most 6",
        ),
        (
            "error_no_hierarchy.bvh",
            "1:1: error: expected HIERARCHY, found `MOTION`",
        ),
    ] {
        assert_eq!(error(name), format!("{}:{expected}", path(name)));
    }
}

#[test]
fn two_hundred_thousand_nested_joints_neither_overflow_the_stack_nor_hang() {
    let depth = 200_000;
    let text = String::from_utf8(hostile_files::deep_skeleton(depth).bytes).expect("UTF-8");
    let loaded = read_bvh(text.clone()).expect("deep but valid");
    assert_eq!(loaded.clip.skeleton.joints().len(), depth + 1);
    let world = positions(&loaded, 0, PositionChannels::Replace);
    assert_near(world[depth], Vec3::new(0.0, depth as f32, 0.0));
    let written = write_bvh(&loaded.clip, None, FrameOrigin::New);
    assert!(
        written.len() < 100 * text.len(),
        "clean layout of a deep skeleton stays small"
    );
    assert_eq!(read_bvh(written).expect("reads back").clip, loaded.clip);
    // Unclosed: an error, not a crash.
    let unclosed = text.split("End Site").next().expect("prefix").to_owned();
    assert!(read_bvh(unclosed).is_err());
}

#[test]
fn every_fixture_round_trips_through_both_writers() {
    let mut count = 0;
    for entry in std::fs::read_dir(data("")).expect("tests/data") {
        let path = entry.expect("entry").path();
        let Ok(loaded) = read_file(&path) else {
            assert!(
                path.display().to_string().contains("error_"),
                "{}",
                path.display()
            );
            continue;
        };
        let original = std::fs::read(&path).expect("readable");
        let faithful = write_bvh(&loaded.clip, Some(&loaded.source), FrameOrigin::Same);
        assert!(
            faithful == original,
            "{} is not reproduced byte for byte",
            path.display()
        );
        let clean = write_bvh(&loaded.clip, None, FrameOrigin::New);
        let again = read_bvh(clean).unwrap_or_else(|error| panic!("{}: {error}", path.display()));
        // The clean layout fixes every defect except those of the skeleton itself.
        for warning in &again.warnings {
            let original_warned = loaded.warnings.iter().any(|w| w.message == warning.message);
            assert!(original_warned, "{}: new warning {warning}", path.display());
        }
        assert_eq!(again.clip, loaded.clip, "{}", path.display());
        count += 1;
    }
    assert!(count >= 20, "only {count} fixtures loaded");
}

#[test]
fn a_channel_less_joint_site_is_read_as_an_end_site_with_a_warning() {
    let loaded = load("joint_site.bvh");
    let skeleton = &loaded.clip.skeleton;
    let names: Vec<&str> = skeleton
        .joints()
        .iter()
        .map(|joint| joint.name.as_str())
        .collect();
    assert_eq!(
        names,
        [
            "Hips",
            "LeftLeg",
            "LeftLeg End",
            "RightLeg",
            "RightLeg End",
            "Head",
            "Head End"
        ]
    );
    let end_sites: Vec<bool> = skeleton.joints().iter().map(|j| j.is_end_site).collect();
    assert_eq!(end_sites, [false, false, true, false, true, false, true]);
    assert_eq!(skeleton.joints()[2].offset, Vec3::new(0.0, -90.0, 0.0));
    assert_eq!(
        warnings("joint_site.bvh"),
        [
            "10:10: warning: `JOINT Site` without channels or children under `LeftLeg`; read as its End Site",
            "20:10: warning: `JOINT Site` without channels or children under `RightLeg`; read as its End Site",
            "30:10: warning: `JOINT Site` without channels or children under `Head`; read as its End Site",
        ]
    );
    // Saved unedited, the file is the same bytes; written clean, they are `End Site`s.
    let bytes = std::fs::read(data("joint_site.bvh")).expect("the fixture");
    assert_eq!(
        write_bvh(&loaded.clip, Some(&loaded.source), FrameOrigin::Same),
        bytes
    );
    let clean = String::from_utf8(write_bvh(&loaded.clip, None, FrameOrigin::New)).expect("UTF-8");
    assert_eq!(clean.matches("End Site").count(), 3, "{clean}");
    assert!(!clean.contains("JOINT Site"), "{clean}");
    let reread = read_bvh(clean.into_bytes()).expect("the clean text reads");
    assert!(reread.warnings.is_empty(), "{:?}", reread.warnings);
    assert_eq!(reread.clip.skeleton, *skeleton);
    // An edited offset of such an End Site is patched in place.
    let mut joints = skeleton.joints().to_vec();
    joints[2].offset.y = -88.5;
    let edited = bvh_studio::motion::Clip::new(
        bvh_studio::motion::Skeleton::new(joints).expect("same structure"),
        loaded.clip.motion.clone(),
    )
    .expect("fits");
    let text = String::from_utf8(write_bvh(&edited, Some(&loaded.source), FrameOrigin::Same))
        .expect("UTF-8");
    assert_eq!(text.matches("JOINT Site").count(), 3);
    assert!(text.contains("OFFSET 0 -88.5 0"), "{text}");
}

#[test]
fn a_joint_site_with_channels_or_children_stays_a_joint() {
    let text = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n \
                JOINT Site\n {\n  OFFSET 0 1 0\n  CHANNELS 1 Xrotation\n }\n JOINT Site\n {\n  \
                OFFSET 0 2 0\n  JOINT Tip\n  {\n   OFFSET 0 1 0\n  }\n }\n}\nMOTION\nFrames: 1\n\
                Frame Time: 0.1\n0 0 0 5\n";
    let loaded = read_bvh(text).expect("reads");
    let skeleton = &loaded.clip.skeleton;
    assert_eq!(skeleton.joints()[1].name, "Site");
    assert!(!skeleton.joints()[1].is_end_site);
    assert_eq!(skeleton.joints()[2].name, "Site");
    assert!(!skeleton.joints()[2].is_end_site);
    let messages: Vec<String> = loaded.warnings.iter().map(ToString::to_string).collect();
    assert!(
        messages
            .iter()
            .any(|m| m.contains("joint name `Site` is used twice")),
        "{messages:?}"
    );
    assert!(!messages.iter().any(|m| m.contains("read as its End Site")));
}

/// The clip's figure, up-axis guess and the scene of frame `frame` (`joints`: spheres and
/// varying links shown).
fn scene_of(name: &str, frame: usize, joints: bool) -> (bvh_studio::scene::SceneView, f32) {
    use bvh_studio::scene::{
        Character, DrawOptions, OrbitCamera, SceneView, UpAxis, clip_figure, framed_clip_bounds,
    };
    let clip = load(name).clip;
    let figure = clip_figure(&clip, PositionChannels::Replace);
    let bounds = framed_clip_bounds(&clip, PositionChannels::Replace, UpAxis::Y, &figure);
    let mut pose = Pose::default();
    ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace).evaluate_frame(
        &clip.motion,
        frame,
        &mut pose,
    );
    let camera = OrbitCamera::framing(&bounds, 1.5, UpAxis::Y);
    let characters = [Character {
        skeleton: &clip.skeleton,
        pose: &pose,
        height: figure.height,
        color: glam::Vec4::ONE,
        links: &figure.links,
        joint_colors: None,
    }];
    let options = DrawOptions {
        joints,
        ..DrawOptions::default()
    };
    (
        SceneView::new(&camera, 1.5, &bounds, &characters, &options),
        figure.height,
    )
}

#[test]
fn a_tracked_object_draws_a_marker_sized_by_its_path_and_is_framed() {
    use bvh_studio::scene::{UpAxis, clip_figure, framed_clip_bounds};
    let (view, height) = scene_of("trajectory.bvh", 20, false);
    // The path spans 120 cm across; a pose is a point.
    assert!((100.0..=125.0).contains(&height), "{height}");
    assert_eq!(view.limbs.len(), 1, "one marker for the one joint");
    let marker = view.limbs[0].world_from_box;
    let side = marker.x_axis.truncate().length();
    assert!((side - height * 0.05).abs() < 1e-3, "{side}");
    let clip = load("trajectory.bvh").clip;
    let figure = clip_figure(&clip, PositionChannels::Replace);
    let bounds = framed_clip_bounds(&clip, PositionChannels::Replace, UpAxis::Y, &figure);
    assert!(
        bounds.size().x > 115.0 && bounds.size().z > 35.0,
        "{bounds:?}"
    );
    assert!(bounds.contains(marker.w_axis.truncate()));
}

#[test]
fn a_link_that_stretches_is_no_limb_box_and_is_left_out_of_the_bounds() {
    use bvh_studio::scene::{UpAxis, clip_bounds, clip_figure, framed_clip_bounds};
    let clip = load("ground_root.bvh").clip;
    let figure = clip_figure(&clip, PositionChannels::Replace);
    let hips = clip.skeleton.find("Hips").expect("hips");
    assert!(figure.links.is_varying(hips.index()));
    assert_eq!(figure.links.varying_count(), 1);
    assert!(
        figure.links.is_detached(0),
        "the ground root is not the body"
    );
    // The body is about 1.8 m tall, not the 4 m from the ground root to the far hips.
    assert!(
        (170.0..=200.0).contains(&figure.height),
        "{}",
        figure.height
    );
    let body = framed_clip_bounds(&clip, PositionChannels::Replace, UpAxis::Y, &figure);
    assert!(body.min.x > 50.0, "the origin is not framed: {body:?}");
    assert!(clip_bounds(&clip, PositionChannels::Replace).min.x <= 0.0);
    // Frame 30: the hips are 4 m from the origin. No box reaches back to it.
    let (view, _) = scene_of("ground_root.bvh", 30, false);
    let boxes = clip.skeleton.joints().len() - 1 - 1;
    assert_eq!(view.limbs.len(), boxes, "every bone but the ground link");
    assert_eq!(view.shadow_casting_limbs, boxes);
    for limb in &view.limbs {
        let centre = limb.world_from_box.w_axis.truncate();
        assert!(centre.x > 300.0, "a box near the ground root: {centre}");
    }
    // With joints shown, the link is a thin line that casts no shadow.
    let (view, height) = scene_of("ground_root.bvh", 30, true);
    assert_eq!(view.limbs.len(), boxes + 1);
    assert_eq!(view.shadow_casting_limbs, boxes);
    let line = view.limbs[boxes].world_from_box;
    assert!(line.x_axis.truncate().length() < 0.01 * height);
    // From the origin to the hips at (400, 92, 0).
    let reach = Vec3::new(400.0, 92.0, 0.0).length();
    assert!((line.y_axis.truncate().length() - reach).abs() < 1.0);
}

#[test]
fn the_up_axis_is_guessed_from_the_skeleton_and_its_motion() {
    use bvh_studio::motion::{UpAxis, UpReason, guess_up_axis};
    for (name, up, reason) in [
        ("z_up_figure.bvh", UpAxis::Z, UpReason::Legs),
        ("z_up_t_pose.bvh", UpAxis::Z, UpReason::Legs),
        ("z_up_one_frame.bvh", UpAxis::Z, UpReason::Legs),
        ("z_up_quadruped.bvh", UpAxis::Z, UpReason::Legs),
        ("y_up_quadruped.bvh", UpAxis::Y, UpReason::Legs),
        ("z_up_upper_body.bvh", UpAxis::Z, UpReason::Head),
        ("ground_root.bvh", UpAxis::Y, UpReason::Legs),
        ("joint_site.bvh", UpAxis::Y, UpReason::Legs),
        ("trajectory.bvh", UpAxis::Y, UpReason::Convention),
    ] {
        let guess = guess_up_axis(&load(name).clip, PositionChannels::Replace);
        assert_eq!((guess.up, guess.reason), (up, reason), "{name}");
    }
}

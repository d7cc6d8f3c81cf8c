//! Every real file in the shared corpus (`BVH_CORPUS`) loads, matches its MANIFEST.tsv counts,
//! and is written back byte for byte by `convert` with no option.

use std::path::PathBuf;

use bvh_studio::bvh::{FrameOrigin, read_file, write_bvh};

fn corpus_dir() -> PathBuf {
    let dir = std::env::var_os("BVH_CORPUS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus"));
    assert!(
        dir.join("MANIFEST.tsv").is_file(),
        "the BVH corpus was not found at {}; set BVH_CORPUS to the folder holding MANIFEST.tsv",
        dir.display()
    );
    dir
}

struct Row {
    relpath: String,
    roots: usize,
    joints: usize,
    end_sites: usize,
    channels: usize,
    frame_lines: usize,
    mismatch: String,
}

fn manifest() -> Vec<Row> {
    let text = std::fs::read_to_string(corpus_dir().join("MANIFEST.tsv")).expect("MANIFEST.tsv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split('\t').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (relpath, roots, joints, end_sites, channels, frame_lines, mismatch) = (
        column("relpath"),
        column("roots"),
        column("joints"),
        column("end_sites"),
        column("channels"),
        column("frame_lines"),
        column("mismatch"),
    );
    lines
        .filter(|line| !line.trim().is_empty())
        .map(|line| {
            let fields: Vec<&str> = line.split('\t').collect();
            let number = |index: usize| fields[index].parse::<usize>().expect("a count");
            Row {
                relpath: fields[relpath].to_owned(),
                roots: number(roots),
                joints: number(joints),
                end_sites: number(end_sites),
                channels: number(channels),
                frame_lines: number(frame_lines),
                mismatch: fields.get(mismatch).map_or("", |m| m.trim()).to_owned(),
            }
        })
        .collect()
}

fn is_clean(row: &Row) -> bool {
    row.mismatch.is_empty() || row.mismatch == "ok"
}

#[test]
fn every_corpus_file_loads_with_the_manifest_counts() {
    let rows = manifest();
    assert!(rows.len() >= 50, "the manifest lists {} files", rows.len());
    let mut checked = 0;
    for row in rows.iter().filter(|row| is_clean(row)) {
        let path = corpus_dir().join(&row.relpath);
        let loaded = read_file(&path).unwrap_or_else(|error| panic!("{error}"));
        let skeleton = &loaded.clip.skeleton;
        let end_sites = skeleton.joints().iter().filter(|j| j.is_end_site).count();
        let summary = (
            skeleton.roots().count(),
            skeleton.joints().len() - end_sites,
            end_sites,
            skeleton.channel_count(),
            loaded.clip.motion.frame_count(),
        );
        let expected = (
            row.roots,
            row.joints,
            row.end_sites,
            row.channels,
            row.frame_lines,
        );
        assert_eq!(
            summary, expected,
            "{}: (roots, joints, end sites, channels, frames)",
            row.relpath
        );
        assert!(
            loaded.warnings.is_empty(),
            "{} has no defect but warned: {:?}",
            row.relpath,
            loaded.warnings
        );
        checked += 1;
    }
    assert_eq!(checked, rows.iter().filter(|row| is_clean(row)).count());
}

#[test]
fn corpus_files_with_defects_load_with_warnings_or_fail_clearly() {
    let defective: Vec<Row> = manifest()
        .into_iter()
        .filter(|row| !is_clean(row))
        .collect();
    assert_eq!(
        defective.len(),
        3,
        "the manifest names three defective files"
    );
    for row in defective {
        let path = corpus_dir().join(&row.relpath);
        match read_file(&path) {
            Ok(loaded) => {
                assert!(
                    !loaded.warnings.is_empty(),
                    "{} loaded without a warning",
                    row.relpath
                );
                assert!(
                    loaded.clip.motion.frame_count() > 0,
                    "{} lost its frames",
                    row.relpath
                );
            }
            Err(error) => {
                let message = error.to_string();
                assert!(row.relpath.contains("kinect"), "{message}");
                assert!(
                    message.contains(":126:") && message.contains("nan"),
                    "{message}"
                );
            }
        }
    }
}

#[test]
fn convert_with_no_option_reproduces_every_corpus_file_byte_for_byte() {
    let output_dir = tempfile::tempdir().expect("temporary folder");
    for (index, row) in manifest().into_iter().enumerate() {
        let path = corpus_dir().join(&row.relpath);
        if read_file(&path).is_err() {
            continue;
        }
        let output = output_dir.path().join(format!("{index}.bvh"));
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_bvh-studio"))
            .arg("convert")
            .arg(&path)
            .arg("-o")
            .arg(&output)
            .stderr(std::process::Stdio::null())
            .status()
            .expect("the program runs");
        assert!(status.success(), "convert failed on {}", row.relpath);
        let original = std::fs::read(&path).expect("readable");
        let written = std::fs::read(&output).expect("written");
        assert!(
            written == original,
            "{} changed when converted",
            row.relpath
        );
        // The library's writer gives the same bytes.
        let loaded = read_file(&path).expect("loads");
        assert!(write_bvh(&loaded.clip, Some(&loaded.source), FrameOrigin::Same) == original);
    }
}

#[test]
fn corpus_characters_render_upright_and_whole() {
    use bvh_studio::motion::{ForwardKinematics, Pose, PositionChannels};
    use bvh_studio::render::{ContextOptions, HeadlessRenderer};
    use bvh_studio::scene::{
        Character, DrawOptions, FigureLinks, OrbitCamera, SceneView, UpAxis, character_color,
        clip_bounds, clip_height,
    };
    let (width, height) = (320, 240);
    // On lavapipe unless BVH_STUDIO_GPU names another device, as the other render tests.
    let options = ContextOptions {
        validation: true,
        preferred_device: Some(
            std::env::var("BVH_STUDIO_GPU").unwrap_or_else(|_| "llvmpipe".to_owned()),
        ),
        ..ContextOptions::default()
    };
    let mut renderer = HeadlessRenderer::new(&options, width, height)
        .unwrap_or_else(|error| panic!("a Vulkan device with validation is required: {error}"));
    // The pictures are kept for looking at.
    let pictures = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("corpus-renders");
    std::fs::create_dir_all(&pictures).expect("a folder for the pictures");
    for relpath in [
        "assimp/cmu_cgspeed_mb_01_01.bvh",
        "mixamo-beta/mia_acknowledging.bvh",
        "perception-neuron/Boxe.bvh",
        "bandai-namco/dataset-1_bow_active_001.bvh",
        "opencollar-sl/obeisance.bvh",
    ] {
        let clip = read_file(&corpus_dir().join(relpath)).expect("loads").clip;
        let mut kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
        let mut pose = Pose::default();
        kinematics.evaluate_frame(&clip.motion, 0, &mut pose);
        let bounds = clip_bounds(&clip, PositionChannels::Replace);
        let aspect = width as f32 / height as f32;
        let camera = OrbitCamera::framing(&bounds, aspect, UpAxis::Y);
        let character = [Character {
            skeleton: &clip.skeleton,
            pose: &pose,
            height: clip_height(&clip, PositionChannels::Replace),
            color: character_color(0),
            links: FigureLinks::rigid(),
            joint_colors: None,
        }];
        let view = SceneView::new(
            &camera,
            aspect,
            &bounds,
            &character,
            &DrawOptions::default(),
        );
        let picture = renderer.render(&view).expect("renders");
        let name = relpath.replace('/', "_").replace(".bvh", ".png");
        picture
            .write_png(&pictures.join(name))
            .expect("write the picture");
        // The character's pixels: saturated blue, unlike the grey floor and pale sky.
        let (mut left, mut top, mut right, mut bottom, mut count) = (width, height, 0, 0, 0);
        for y in 0..height {
            for x in 0..width {
                let [r, g, b, _] = picture.pixel(x, y);
                if b > 100 && u16::from(b) > u16::from(r) * 2 && b > g + 40 {
                    (left, top, right, bottom) =
                        (left.min(x), top.min(y), right.max(x), bottom.max(y));
                    count += 1;
                }
            }
        }
        assert!(
            count > 50,
            "{relpath}: the character is not visible ({count} pixels)"
        );
        assert!(
            left > 0 && top > 0 && right < width - 1 && bottom < height - 1,
            "{relpath}: the character is cut off"
        );
        assert!(
            (bottom - top) as f32 > 0.5 * (right - left) as f32,
            "{relpath}: the character is not upright"
        );
        // Its lowest point is on the floor: the floor lies at the lowest point of the clip,
        // and this frame's lowest point is within a tenth of the character's height of it.
        let lowest = pose.positions().map(|p| p.y).fold(f32::MAX, f32::min);
        let tolerance = 0.1 * clip_height(&clip, PositionChannels::Replace);
        assert!(
            lowest - view.floor.height < tolerance,
            "{relpath}: floats {} above the floor",
            lowest - view.floor.height
        );
    }
    let messages = renderer.validation_messages();
    assert!(
        messages.is_empty(),
        "validation reported:\n{}",
        messages.join("\n")
    );
}

/// The up axis a person sees each corpus file stand along. Every file was rendered with the
/// guess and looked at; none of them stands Z up (the 3ds Max-friendly CMU release included:
/// its offsets hang the legs along -Y), so the Z-up cases are the fixtures in tests/data.
fn expected_up(relpath: &str) -> bvh_studio::motion::UpAxis {
    let _ = relpath;
    bvh_studio::motion::UpAxis::Y
}

#[test]
fn the_up_axis_guess_matches_every_corpus_file() {
    use bvh_studio::motion::{PositionChannels, UpAxis, UpReason, guess_up_axis};
    let mut from_legs = 0;
    let mut loaded_count = 0;
    for row in manifest() {
        let Ok(loaded) = read_file(&corpus_dir().join(&row.relpath)) else {
            continue;
        };
        loaded_count += 1;
        let guess = guess_up_axis(&loaded.clip, PositionChannels::Replace);
        assert_eq!(guess.up, expected_up(&row.relpath), "{}", row.relpath);
        if guess.reason == UpReason::Legs {
            from_legs += 1;
        }
        // Turned Z up, a file is guessed Z up: the guess reads the figure, not a habit.
        let turned = turned_z_up(&loaded.clip);
        let turned_guess = guess_up_axis(&turned, PositionChannels::Replace);
        if guess.reason == UpReason::Legs {
            assert_eq!(turned_guess.up, UpAxis::Z, "{} turned Z up", row.relpath);
        }
    }
    assert!(loaded_count >= 50);
    // Most are read from the legs; hands, a crab and test files fall back further.
    assert!(from_legs >= 40, "{from_legs} guessed from the legs");
}

/// `clip` turned +90° about x (Y up becomes Z up): every root's offset and position channels
/// and every joint's offset turn, and each root's rotation is composed with the turn, written
/// back in the root's own rotation order.
fn turned_z_up(clip: &bvh_studio::motion::Clip) -> bvh_studio::motion::Clip {
    use bvh_studio::motion::{Clip, Motion, Skeleton};
    use glam::{EulerRot, Quat, Vec3};
    let turn = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
    let skeleton = &clip.skeleton;
    let joints: Vec<_> = skeleton
        .joints()
        .iter()
        .map(|joint| {
            let mut joint = joint.clone();
            joint.offset = turn * joint.offset;
            joint
        })
        .collect();
    let turned_skeleton = Skeleton::new(joints).expect("same structure");
    let mut values = clip.motion.values().to_vec();
    let width = clip.motion.channel_count().max(1);
    for row in values.chunks_mut(width) {
        for id in skeleton.ids() {
            let joint = skeleton.joint(id);
            let first = skeleton.first_channel(id);
            let channels = &joint.channels;
            let mut position = Vec3::ZERO;
            let mut has_position = [false; 3];
            let mut rotation = Quat::IDENTITY;
            for (slot, channel) in channels.iter().enumerate() {
                let value = row[first + slot];
                if channel.is_rotation() {
                    let axis = [Vec3::X, Vec3::Y, Vec3::Z][channel.axis()];
                    rotation *= Quat::from_axis_angle(axis, value.to_radians());
                } else {
                    position[channel.axis()] = value;
                    has_position[channel.axis()] = true;
                }
            }
            // Position channels hold a translation in the parent's space: turn it as the
            // offsets turn (all three are present in every corpus file that has any).
            if has_position.iter().all(|&present| present) {
                let turned = turn * position;
                for (slot, channel) in channels.iter().enumerate() {
                    if !channel.is_rotation() {
                        row[first + slot] = turned[channel.axis()];
                    }
                }
            }
            // A rotation in turned space: turn · R · turn⁻¹ (roots and joints alike, since
            // every offset turned too).
            let rotations: Vec<usize> = channels
                .iter()
                .enumerate()
                .filter(|(_, channel)| channel.is_rotation())
                .map(|(slot, _)| slot)
                .collect();
            if rotations.len() == 3 {
                let turned = turn * rotation * turn.inverse();
                let order: String = rotations
                    .iter()
                    .map(|&slot| ['X', 'Y', 'Z'][channels[slot].axis()])
                    .collect();
                let euler = match order.as_str() {
                    "XYZ" => EulerRot::XYZ,
                    "XZY" => EulerRot::XZY,
                    "YXZ" => EulerRot::YXZ,
                    "YZX" => EulerRot::YZX,
                    "ZXY" => EulerRot::ZXY,
                    _ => EulerRot::ZYX,
                };
                let (a, b, c) = turned.to_euler(euler);
                for (&slot, angle) in rotations.iter().zip([a, b, c]) {
                    row[first + slot] = angle.to_degrees();
                }
            }
        }
    }
    let motion = Motion::new(clip.motion.frame_time_secs(), width, values).expect("finite");
    Clip::new(turned_skeleton, motion).expect("same channels")
}

#[test]
fn only_the_bandai_namco_takes_have_a_link_that_is_no_limb() {
    use bvh_studio::motion::PositionChannels;
    use bvh_studio::scene::clip_figure;
    for row in manifest() {
        let Ok(loaded) = read_file(&corpus_dir().join(&row.relpath)) else {
            continue;
        };
        let figure = clip_figure(&loaded.clip, PositionChannels::Replace);
        let expected = usize::from(row.relpath.starts_with("bandai-namco/"));
        assert_eq!(figure.links.varying_count(), expected, "{}", row.relpath);
    }
}

#[test]
fn a_bandai_namco_ground_root_is_no_limb_and_is_left_out_of_the_framing() {
    use bvh_studio::motion::{ForwardKinematics, Pose, PositionChannels};
    use bvh_studio::scene::{
        Character, DrawOptions, LimbStyle, OrbitCamera, SceneView, UpAxis, clip_figure,
        framed_clip_bounds,
    };
    for relpath in [
        "bandai-namco/dataset-1_dance-short_normal_001.bvh",
        "bandai-namco/dataset-2_walk_elderly_002.bvh",
        // Bowing in place: the link hardly changes length, but the hips move in the ground
        // root's frame.
        "bandai-namco/dataset-1_bow_active_001.bvh",
    ] {
        let clip = read_file(&corpus_dir().join(relpath)).expect("loads").clip;
        let figure = clip_figure(&clip, PositionChannels::Replace);
        let hips = clip.skeleton.find("Hips").expect("hips");
        assert!(figure.links.is_varying(hips.index()), "{relpath}");
        assert_eq!(figure.links.varying_count(), 1, "{relpath}");
        assert!(figure.links.is_detached(0), "{relpath}: the ground root");
        // A person in centimetres, not the distance walked from the origin.
        assert!(
            (130.0..=200.0).contains(&figure.height),
            "{relpath}: {}",
            figure.height
        );
        let bounds = framed_clip_bounds(&clip, PositionChannels::Replace, UpAxis::Y, &figure);
        let mut kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
        let mut pose = Pose::default();
        let last = clip.motion.frame_count() - 1;
        for frame in [0, last / 2, last] {
            kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
            let characters = [Character {
                skeleton: &clip.skeleton,
                pose: &pose,
                height: figure.height,
                color: glam::Vec4::ONE,
                links: &figure.links,
                joint_colors: None,
            }];
            let camera = OrbitCamera::framing(&bounds, 1.5, UpAxis::Y);
            let view = SceneView::new(&camera, 1.5, &bounds, &characters, &DrawOptions::default());
            let hips_position = glam::Vec3::from(pose.world_from_joint[hips.index()].translation);
            // Every box lies within a body's reach of the hips: none runs to the origin.
            for limb in &view.limbs {
                let centre = limb.world_from_box.w_axis.truncate();
                assert!(
                    centre.distance(hips_position) < figure.height,
                    "{relpath} frame {frame}: a box at {centre}, hips at {hips_position}"
                );
            }
            let boxes = bvh_studio::scene::limbs::limb_boxes(
                &clip.skeleton,
                &pose,
                figure.height,
                &LimbStyle::default(),
                &figure.links,
            );
            assert!(boxes.iter().all(|(joint, _)| joint.index() != 0));
        }
    }
}

#[test]
fn walks_in_the_corpus_plant_each_foot_and_turned_z_up_they_plant_it_the_same() {
    use bvh_studio::motion::contacts::{ContactSettings, find_contacts, find_feet};
    use bvh_studio::motion::{PositionChannels, UpAxis, guess_up_axis};
    // Walks from three exporters: each foot rests on the ground several times.
    for relpath in [
        "cmu-3dsmax/cmu_max_131_01.bvh",
        "deep-motion-editing/xia_neutral_01_000.bvh",
        "rokoko/anxiety.bvh",
    ] {
        let clip = read_file(&corpus_dir().join(relpath)).expect("reads").clip;
        let feet = find_feet(&clip.skeleton);
        let up = guess_up_axis(&clip, PositionChannels::Replace).up;
        let report = find_contacts(&clip, &feet, up, &ContactSettings::default());
        let resting = report
            .feet
            .iter()
            .filter(|foot| !foot.spans.is_empty())
            .count();
        assert!(resting >= 2, "{relpath}: {resting} feet rest");
        for foot in &report.feet {
            for span in &foot.spans {
                assert!(span.len() >= 3 && span.end <= clip.motion.frame_count());
            }
        }
        // The same walk turned Z up has the same contacts when read Z up.
        let turned = turned_z_up(&clip);
        let turned_report = find_contacts(&turned, &feet, UpAxis::Z, &ContactSettings::default());
        for (foot, turned_foot) in report.feet.iter().zip(&turned_report.feet) {
            assert_eq!(foot.spans, turned_foot.spans, "{relpath} turned Z up");
        }
    }
    // Every loadable file with feet gets a report: spans in range, sliding finite.
    for row in manifest() {
        let Ok(loaded) = read_file(&corpus_dir().join(&row.relpath)) else {
            continue;
        };
        let feet = find_feet(&loaded.clip.skeleton);
        let report = find_contacts(&loaded.clip, &feet, UpAxis::Y, &ContactSettings::default());
        for foot in &report.feet {
            assert!(foot.sliding.is_finite(), "{}", row.relpath);
            assert!(
                foot.spans
                    .iter()
                    .all(|span| span.end <= loaded.clip.motion.frame_count())
            );
        }
    }
}

#[test]
fn locking_the_feet_of_a_sliding_cmu_walk_removes_most_of_the_sliding_and_leaves_the_root() {
    use bvh_studio::edit::Document;
    use bvh_studio::edit::cleanup::{CleanupSettings, feet_to_lock, lock_feet};
    use bvh_studio::motion::{PositionChannels, guess_up_axis};
    let clip = read_file(&corpus_dir().join("cmu-3dsmax/cmu_max_131_01.bvh"))
        .expect("reads")
        .clip;
    let feet = feet_to_lock(&clip.skeleton);
    let up = guess_up_axis(&clip, PositionChannels::Replace).up;
    let mut document = Document::new(clip.clone());
    let report = lock_feet(&mut document, &feet, up, &CleanupSettings::default()).expect("locks");
    let (mut before, mut after) = (0.0f32, 0.0f32);
    for foot in &report.feet {
        before += foot.sliding_before * foot.contacts as f32;
        after += foot.sliding_after * foot.contacts as f32;
    }
    assert!(before > 0.0, "{report:?}");
    assert!(
        after <= before * 0.1,
        "sliding {before} -> {after}: {report:?}"
    );
    // What remains is under 3 cm per second on a person (the height here is 24 units).
    for foot in &report.feet {
        assert!(
            foot.sliding_after < 0.03 / 1.7 * report.height,
            "{foot:?} of {}",
            report.height
        );
    }
    // The root's channels are untouched.
    let baked = document.baked_clip();
    let root_channels = clip
        .skeleton
        .joint(bvh_studio::motion::JointId::ROOT)
        .channels
        .len();
    for frame in 0..clip.motion.frame_count() {
        assert_eq!(
            baked.motion.frame(frame)[..root_channels],
            clip.motion.frame(frame)[..root_channels],
            "frame {frame}"
        );
    }
}

/// The MOTION section's frame lines of a BVH text.
fn frame_lines(text: &str) -> Vec<&str> {
    let mut lines = text.lines();
    for line in lines.by_ref() {
        if line
            .trim_start()
            .to_ascii_lowercase()
            .starts_with("frame time")
        {
            break;
        }
    }
    lines.collect()
}

/// The largest frame-to-frame turn of `joint`'s local rotation over `clip`, in degrees.
fn largest_local_turn_degrees(
    clip: &bvh_studio::motion::Clip,
    joint: bvh_studio::motion::JointId,
) -> f32 {
    use bvh_studio::motion::{ForwardKinematics, Pose, PositionChannels};
    let parent = clip
        .skeleton
        .joint(joint)
        .parent
        .expect("a knee has a parent");
    let mut kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
    let mut pose = Pose::default();
    let mut previous: Option<glam::Quat> = None;
    let mut largest = 0.0f32;
    for frame in 0..clip.motion.frame_count() {
        kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
        let local = pose.world_from_joint[parent.index()].rotation.inverse()
            * pose.world_from_joint[joint.index()].rotation;
        if let Some(previous) = previous {
            largest = largest.max(previous.angle_between(local).to_degrees());
        }
        previous = Some(local);
    }
    largest
}

#[test]
fn cleaning_up_sliding_corpus_takes_removes_nine_tenths_of_it_and_changes_nothing_else() {
    use bvh_studio::edit::Document;
    use bvh_studio::edit::cleanup::{CleanupSettings, LEG_BONES, feet_to_lock, lock_feet};
    use bvh_studio::motion::contacts::find_foot_contacts;
    use bvh_studio::motion::{JointId, PositionChannels, guess_up_axis};
    // A walk and forward jumps (CMU, two releases) and a dance (the three.js pirouette).
    for relpath in [
        "assimp/cmu_cgspeed_mb_01_01.bvh",
        "cmu-3dsmax/cmu_max_131_01.bvh",
        "threejs-pirouette/pirouette.bvh",
    ] {
        let path = corpus_dir().join(relpath);
        let loaded = read_file(&path).expect("reads");
        let clip = loaded.clip.clone();
        let feet = feet_to_lock(&clip.skeleton);
        let up = guess_up_axis(&clip, PositionChannels::Replace).up;
        let settings = CleanupSettings::default();
        let mut document = Document::new(clip.clone());
        let report = lock_feet(&mut document, &feet, up, &settings).expect("locks");
        let (mut before, mut after) = (0.0f32, 0.0f32);
        for foot in &report.feet {
            before += foot.sliding_before * foot.contacts as f32;
            after += foot.sliding_after * foot.contacts as f32;
            // Under 3 cm/s on a person of 1.7 m.
            let metres_per_sec = foot.sliding_after / report.height * 1.7;
            assert!(
                metres_per_sec < 0.03,
                "{relpath}: {foot:?}, {metres_per_sec} m/s"
            );
        }
        assert!(before > 0.0, "{relpath}: {report:?}");
        assert!(after <= 0.1 * before, "{relpath}: {before} -> {after}");
        // Only the legs' rotation channels change: never the root.
        let leg_columns: Vec<usize> = feet
            .iter()
            .flat_map(|foot| {
                std::iter::once(foot.heel)
                    .chain(clip.skeleton.ancestors(foot.heel))
                    .take(LEG_BONES + 1)
                    .collect::<Vec<_>>()
            })
            .flat_map(|joint| {
                clip.skeleton
                    .rotation_channels(joint)
                    .map(|(column, _)| column)
                    .collect::<Vec<_>>()
            })
            .collect();
        let baked = document.baked_clip();
        for frame in 0..clip.motion.frame_count() {
            for (column, (was, now)) in clip
                .motion
                .frame(frame)
                .iter()
                .zip(baked.motion.frame(frame))
                .enumerate()
            {
                if was.to_bits() != now.to_bits() {
                    assert!(
                        leg_columns.contains(&column),
                        "{relpath}: column {column} changed at frame {frame}"
                    );
                }
            }
        }
        assert!(
            clip.skeleton
                .joint(JointId::ROOT)
                .channels
                .iter()
                .enumerate()
                .all(|(column, _)| !leg_columns.contains(&column))
        );
        // Frames out of every contact's reach keep their text byte for byte.
        let contacts = find_foot_contacts(&clip, &feet, up, &settings.contacts);
        let blend = settings.blend_frames;
        let reached = |frame: usize| {
            contacts.feet.iter().any(|foot| {
                foot.spans
                    .iter()
                    .any(|span| frame + blend + 1 >= span.start && frame <= span.end + blend)
            })
        };
        let written = write_bvh(&baked, Some(&loaded.source), FrameOrigin::Same);
        let original = std::fs::read(&path).expect("reads");
        let (written, original) = (
            String::from_utf8_lossy(&written).into_owned(),
            String::from_utf8_lossy(&original).into_owned(),
        );
        let (written_lines, original_lines) = (frame_lines(&written), frame_lines(&original));
        assert_eq!(written_lines.len(), original_lines.len(), "{relpath}");
        let mut kept = 0;
        for (frame, (now, was)) in written_lines.iter().zip(&original_lines).enumerate() {
            if !reached(frame) {
                assert_eq!(now, was, "{relpath}: frame {frame}");
                kept += 1;
            }
        }
        assert!(kept > 0, "{relpath}: every frame is near a contact");
    }
}

#[test]
fn cleaning_up_corpus_takes_pops_no_knee() {
    use bvh_studio::edit::Document;
    use bvh_studio::edit::cleanup::{CleanupSettings, feet_to_lock, lock_feet};
    use bvh_studio::motion::{PositionChannels, guess_up_axis};
    for relpath in [
        "assimp/cmu_cgspeed_mb_01_01.bvh",
        "cmu-3dsmax/cmu_max_131_01.bvh",
        "threejs-pirouette/pirouette.bvh",
    ] {
        let clip = read_file(&corpus_dir().join(relpath)).expect("reads").clip;
        let feet = feet_to_lock(&clip.skeleton);
        let up = guess_up_axis(&clip, PositionChannels::Replace).up;
        let mut document = Document::new(clip.clone());
        lock_feet(&mut document, &feet, up, &CleanupSettings::default()).expect("locks");
        let baked = document.baked_clip();
        // No frame-to-frame knee turn beyond the capture's largest and 5 degrees.
        for foot in &feet {
            let knee = clip.skeleton.joint(foot.heel).parent.expect("a knee");
            let (was, now) = (
                largest_local_turn_degrees(&clip, knee),
                largest_local_turn_degrees(&baked, knee),
            );
            assert!(
                now <= was + 5.0,
                "{relpath}: knee turns {was} -> {now} degrees"
            );
        }
    }
}

#[test]
fn fixing_the_ground_of_corpus_takes_leaves_a_foot_below_the_floor_on_few_frames() {
    use bvh_studio::edit::Document;
    use bvh_studio::edit::cleanup::{CleanupSettings, feet_to_lock, lock_feet};
    use bvh_studio::motion::{PositionChannels, guess_up_axis};
    for relpath in [
        "assimp/cmu_cgspeed_mb_01_01.bvh",
        "cmu-3dsmax/cmu_max_131_01.bvh",
        "deep-motion-editing/xia_neutral_01_000.bvh",
        "rokoko/anxiety.bvh",
    ] {
        let clip = read_file(&corpus_dir().join(relpath)).expect("reads").clip;
        let feet = feet_to_lock(&clip.skeleton);
        let up = guess_up_axis(&clip, PositionChannels::Replace).up;
        let settings = CleanupSettings {
            fix_ground: true,
            ..CleanupSettings::default()
        };
        let mut document = Document::new(clip.clone());
        let report = lock_feet(&mut document, &feet, up, &settings).expect("locks");
        let ground = report.ground.expect("a ground fix");
        let frames = clip.motion.frame_count();
        assert!(
            ground.frames_below_after * 50 <= frames,
            "{relpath}: {ground:?} of {frames} frames"
        );
        eprintln!(
            "{relpath}: {ground:?} of {frames} frames; {:?}",
            report.feet
        );
    }
}

#[test]
fn the_euler_filter_leaves_no_jump_over_half_a_turn_and_every_pose_as_it_was() {
    use bvh_studio::edit::filters::{FilterSettings, filter_clip};
    use bvh_studio::motion::{Clip, ForwardKinematics, Motion, Pose, PositionChannels};
    let settings = FilterSettings {
        euler: true,
        smoothing: None,
        ..Default::default()
    };
    let (mut files, mut jumps_before) = (0, 0usize);
    for row in manifest() {
        let path = corpus_dir().join(&row.relpath);
        let Ok(loaded) = read_file(&path) else {
            continue;
        };
        let clip = loaded.clip;
        let (skeleton, motion) = (&clip.skeleton, &clip.motion);
        let joints: Vec<_> = skeleton.ids().collect();
        let frame_count = motion.frame_count();
        let changed = filter_clip(&clip, &joints, 0..frame_count, &settings).changed;
        let channels = motion.channel_count();
        let mut values = motion.values().to_vec();
        for (column, curve) in &changed {
            for (frame, &value) in curve.iter().enumerate() {
                values[frame * channels + column] = value;
            }
        }
        let filtered = Clip::new(
            skeleton.clone(),
            Motion::new(motion.frame_time_secs(), channels, values).expect("whole rows"),
        )
        .expect("the same layout");
        let rotation_columns: Vec<usize> = joints
            .iter()
            .flat_map(|&joint| skeleton.rotation_channels(joint).map(|(column, _)| column))
            .collect();
        for frame in 1..frame_count {
            for &column in &rotation_columns {
                let jump = |motion: &Motion| {
                    (motion.frame(frame)[column] - motion.frame(frame - 1)[column]).abs()
                };
                jumps_before += usize::from(jump(motion) > 180.0);
                assert!(
                    jump(&filtered.motion) <= 180.0,
                    "{}: column {column} jumps at frame {frame}",
                    row.relpath
                );
            }
        }
        // Every pose as it was, on about 200 frames of each file.
        // The rest pose's extent along y or z, whichever is up.
        let rest = skeleton.rest_positions();
        let extent = |axis: usize| {
            let (low, high) = rest
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(low, high), p| {
                    (low.min(p[axis]), high.max(p[axis]))
                });
            high - low
        };
        let height = extent(1).max(extent(2)).max(1e-3);
        let mut kinematics = ForwardKinematics::new(skeleton, PositionChannels::Replace);
        let (mut before, mut after) = (Pose::default(), Pose::default());
        for frame in (0..frame_count).step_by((frame_count / 200).max(1)) {
            kinematics.evaluate_frame(motion, frame, &mut before);
            kinematics.evaluate_frame(&filtered.motion, frame, &mut after);
            for (a, b) in before.world_from_joint.iter().zip(&after.world_from_joint) {
                let moved = glam::Vec3::from(a.translation).distance(b.translation.into());
                assert!(
                    moved <= 1e-5 * height,
                    "{}: frame {frame} moved {moved} of a height {height}",
                    row.relpath
                );
            }
        }
        files += 1;
    }
    assert!(files >= 45, "{files} files filtered");
    assert!(jumps_before > 0, "the corpus has flips to remove");
}

/// The lowest and highest of each joint's world position along each axis over every frame.
fn position_ranges(clip: &bvh_studio::motion::Clip) -> Vec<(glam::Vec3, glam::Vec3)> {
    use bvh_studio::motion::{ForwardKinematics, Pose, PositionChannels};
    let mut kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
    let mut pose = Pose::default();
    let mut ranges =
        vec![(glam::Vec3::INFINITY, glam::Vec3::NEG_INFINITY); clip.skeleton.joints().len()];
    for frame in 0..clip.motion.frame_count() {
        kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
        for ((low, high), transform) in ranges.iter_mut().zip(&pose.world_from_joint) {
            let position = glam::Vec3::from(transform.translation);
            *low = low.min(position);
            *high = high.max(position);
        }
    }
    ranges
}

#[test]
fn butterworth_smoothing_removes_added_noise_and_keeps_the_range_of_motion() {
    use bvh_studio::edit::filters::{ButterworthOrder, FilterSettings, Smoothing, filter_clip};
    use bvh_studio::motion::analysis::analyze;
    use bvh_studio::motion::{Clip, Motion, UpAxis};
    let settings = FilterSettings {
        euler: false,
        smoothing: Some(Smoothing::Butterworth {
            cutoff_hz: 8.0,
            order: ButterworthOrder::Two,
        }),
        ..Default::default()
    };
    let with_values = |clip: &Clip, values: Vec<f32>| {
        Clip::new(
            clip.skeleton.clone(),
            Motion::new(
                clip.motion.frame_time_secs(),
                clip.motion.channel_count(),
                values,
            )
            .expect("whole rows"),
        )
        .expect("the same layout")
    };
    let filtered = |clip: &Clip| {
        let joints: Vec<_> = clip.skeleton.ids().collect();
        let channels = clip.motion.channel_count();
        let mut values = clip.motion.values().to_vec();
        for (column, curve) in
            filter_clip(clip, &joints, 0..clip.motion.frame_count(), &settings).changed
        {
            for (frame, value) in curve.into_iter().enumerate() {
                values[frame * channels + column] = value;
            }
        }
        with_values(clip, values)
    };
    for file in [
        "assimp/cmu_cgspeed_mb_01_01.bvh",
        "cmu-3dsmax/cmu_max_131_01.bvh",
    ] {
        // Without the T-pose CMU takes start with, a jump no smoothing should keep.
        let clip = read_file(&corpus_dir().join(file)).expect("loads").clip;
        let channels = clip.motion.channel_count();
        let clean = with_values(&clip, clip.motion.values()[channels..].to_vec());
        // Half a degree of noise on every rotation, a millimetre-scale one on positions.
        let mut state = 0x9e37_79b9_u32;
        let mut noise = || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state as f32 / u32::MAX as f32 - 0.5
        };
        let rotation: Vec<bool> = clean
            .skeleton
            .joints()
            .iter()
            .flat_map(|joint| joint.channels.iter().map(|channel| channel.is_rotation()))
            .collect();
        let noisy_values: Vec<f32> = clean
            .motion
            .values()
            .iter()
            .enumerate()
            .map(|(index, &value)| {
                value + noise() * if rotation[index % channels] { 1.0 } else { 0.1 }
            })
            .collect();
        let noisy = with_values(&clean, noisy_values);
        let smoothed = filtered(&noisy);
        // Measured on the poses (joint positions), which equivalent angle sets share.
        let squared_error = |clip: &Clip| -> f64 {
            use bvh_studio::motion::{ForwardKinematics, Pose, PositionChannels};
            let mut kinematics = ForwardKinematics::new(&clean.skeleton, PositionChannels::Replace);
            let (mut pose, mut clean_pose) = (Pose::default(), Pose::default());
            let mut sum = 0.0;
            for frame in 0..clean.motion.frame_count() {
                kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
                kinematics.evaluate_frame(&clean.motion, frame, &mut clean_pose);
                for (a, b) in pose
                    .world_from_joint
                    .iter()
                    .zip(&clean_pose.world_from_joint)
                {
                    sum += f64::from(
                        glam::Vec3::from(a.translation).distance_squared(b.translation.into()),
                    );
                }
            }
            sum
        };
        let (before, after) = (squared_error(&noisy), squared_error(&smoothed));
        assert!(
            after * 4.0 < before,
            "{file}: squared error {before} -> {after}"
        );
        let jitter = |clip: &Clip| -> f64 {
            analyze(clip, UpAxis::Y)
                .joints
                .iter()
                .map(|joint| joint.jitter)
                .sum()
        };
        let (noisy_jitter, smoothed_jitter) = (jitter(&noisy), jitter(&smoothed));
        assert!(
            smoothed_jitter <= 0.2 * noisy_jitter,
            "{file}: jitter {noisy_jitter} -> {smoothed_jitter}"
        );
        // The clean capture smoothed keeps each joint's range of motion within 5%.
        let (ranges, smoothed_ranges) =
            (position_ranges(&clean), position_ranges(&filtered(&clean)));
        let height = analyze(&clean, UpAxis::Y).height;
        for (index, ((low, high), (smoothed_low, smoothed_high))) in
            ranges.iter().zip(&smoothed_ranges).enumerate()
        {
            for axis in 0..3 {
                let (span, smoothed_span) = (
                    high[axis] - low[axis],
                    smoothed_high[axis] - smoothed_low[axis],
                );
                // Joints that hardly move on an axis are measured against a hundredth of the height.
                let scale = span.max(0.01 * height);
                assert!(
                    (span - smoothed_span).abs() <= 0.05 * scale,
                    "{file}: joint {index} axis {axis}: {span} -> {smoothed_span}"
                );
            }
        }
    }
}

#[test]
fn simplifying_capture_to_keys_stays_within_the_tolerance_with_a_fraction_of_the_frames() {
    use bvh_studio::edit::Document;
    use bvh_studio::edit::simplify::{SimplifyTolerance, simplify_document};
    for file in [
        "assimp/cmu_cgspeed_mb_01_01.bvh",
        "bandai-namco/dataset-2_walk_elderly_002.bvh",
        "rokoko/anxiety.bvh",
    ] {
        let clip = read_file(&corpus_dir().join(file)).expect("loads").clip;
        let (frames, channels) = (clip.motion.frame_count(), clip.motion.channel_count());
        let mut document = Document::new(clip.clone());
        let range = frames / 10..frames - frames / 10;
        let tolerance = SimplifyTolerance {
            degrees: 0.5,
            units: 0.01,
        };
        let report = simplify_document(
            &mut document,
            &[],
            range.clone(),
            bvh_studio::edit::ChannelChoice::ALL,
            tolerance,
        )
        .expect("simplified");
        assert!(
            report.largest_rotation_error_degrees <= 0.5 + 1e-3,
            "{file}: {report:?}"
        );
        assert!(
            report.largest_position_error <= 0.01 + 1e-4,
            "{file}: {report:?}"
        );
        // A quarter of the channel frames at most, most of them far fewer.
        assert!(
            report.keys_made * 4 < range.len() * channels,
            "{file}: {} keys for {} channel frames",
            report.keys_made,
            range.len() * channels
        );
        // Frames outside the range are the capture's, bit for bit.
        let baked = document.baked_clip();
        for frame in (0..range.start).chain(range.end..frames) {
            let same = baked
                .motion
                .frame(frame)
                .iter()
                .zip(clip.motion.frame(frame))
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "{file}: frame {frame} moved");
        }
        assert!(document.undo());
        assert_eq!(document.baked_clip().motion.values(), clip.motion.values());
    }
}

#[test]
fn takes_from_four_exporters_on_one_stage_each_rest_their_feet_on_the_floor() {
    use bvh_studio::motion::contacts::{find_contacts, find_feet};
    use bvh_studio::session::{NewCharacter, PlaybackCommand, Session};
    // A CMU walk in its own units, an iClone take and a DAZ-style pose whose ground is 80 to
    // 100 centimetres below zero, and a Mixamo walk: shown together at the common height.
    let files = [
        "assimp/cmu_cgspeed_mb_01_01.bvh",
        "iclone-cmu/005_18.bvh",
        "rgbdacquisition/DAZFriendlyCMU.bvh",
        "ganimator-mixamo/Walk-In-Circle.bvh",
    ];
    let characters: Vec<NewCharacter> = files
        .iter()
        .map(|relpath| {
            let loaded = read_file(&corpus_dir().join(relpath)).expect("loads");
            NewCharacter::without_file(*relpath, loaded.clip)
        })
        .collect();
    let mut session = Session::new(characters, 1.5);
    assert!(session.common_height());
    session.update_poses();
    assert_eq!(session.scene_view(1.5).floor.height, 0.0);
    for (index, relpath) in files.iter().enumerate() {
        let character = &session.characters()[index];
        let clip = character.clip().clone();
        let feet = find_feet(&clip.skeleton);
        let report = find_contacts(&clip, &feet, character.up, &Default::default());
        let frame_time_secs = clip.motion.frame_time_secs();
        let height = character.shown_height();
        // Per foot joint its mean height as shown over (every fifth frame of) its contacts;
        // the lowest of those is where the character's feet rest.
        let mut resting = f32::INFINITY;
        for foot in &report.feet {
            // A still pose (DAZ's single frame) stands where it is.
            let frames: Vec<usize> = if clip.motion.frame_count() < 3 {
                (0..clip.motion.frame_count()).collect()
            } else {
                foot.spans
                    .iter()
                    .flat_map(|span| span.clone())
                    .step_by(5)
                    .collect()
            };
            if frames.is_empty() {
                continue;
            }
            let mut sum = 0.0;
            for &frame in &frames {
                session.apply(PlaybackCommand::SeekTime(frame as f64 * frame_time_secs));
                session.update_poses();
                sum += session.characters()[index].pose().world_from_joint[foot.joint.index()]
                    .translation
                    .y;
            }
            resting = resting.min(sum / frames.len() as f32);
        }
        assert!(resting.is_finite(), "{relpath}: no resting foot");
        assert!(
            resting.abs() < 0.01 * height,
            "{relpath}: the feet rest {:.2} % of the height off the floor",
            100.0 * resting / height
        );
    }
}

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
        Character, DrawOptions, OrbitCamera, SceneView, UpAxis, character_color, clip_bounds,
        clip_height,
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

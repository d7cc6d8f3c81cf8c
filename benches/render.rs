//! The renderer's costs: CPU work per frame for 10 characters, and whole frames on the
//! machine's Vulkan device (lavapipe here) at 1280x720: one character with shadows against a
//! frame of only floor and sky, and 50 characters against one (instancing).

use bvh_studio::motion::{Clip, ForwardKinematics, Pose, PositionChannels, operations};
use bvh_studio::render::{ContextOptions, HeadlessRenderer, OverlayFrame};
use bvh_studio::scene::{
    Bounds, Character, DrawOptions, OrbitCamera, SceneView, UpAxis, character_color, clip_bounds,
    clip_height,
};
use criterion::{Criterion, criterion_group, criterion_main};

const CMU_FILE: &str = "assimp/cmu_cgspeed_mb_01_01.bvh";

/// A 31-joint CMU clip from the corpus when it is there, else the demo clip.
fn sample_clip() -> Clip {
    let corpus = std::env::var_os("BVH_CORPUS")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus")
        });
    bvh_studio::bvh::read_file(&corpus.join(CMU_FILE))
        .map(|loaded| loaded.clip)
        .unwrap_or_else(|_| bvh_studio::demo::demo_clip())
}

/// `count` characters side by side, each with its evaluator and pose.
struct Crowd {
    clips: Vec<Clip>,
    kinematics: Vec<ForwardKinematics>,
    poses: Vec<Pose>,
    heights: Vec<f32>,
    bounds: Bounds,
}

impl Crowd {
    fn new(count: usize) -> Crowd {
        let base = sample_clip();
        let height = clip_height(&base, PositionChannels::Replace);
        let mut clips = Vec::new();
        for index in 0..count {
            // Spread the characters sideways on a grid by shifting their root offsets.
            let mut joints = base.skeleton.joints().to_vec();
            joints[0].offset.x += (index % 10) as f32 * height * 0.6;
            joints[0].offset.z += (index / 10) as f32 * height * 0.6;
            let skeleton = bvh_studio::motion::Skeleton::new(joints).expect("valid");
            let shifted = Clip::new(skeleton, base.motion.clone()).expect("fits");
            clips.push(operations::trim(&shifted, 0..base.motion.frame_count()));
        }
        let kinematics = clips
            .iter()
            .map(|clip| ForwardKinematics::new(&clip.skeleton, PositionChannels::Add))
            .collect();
        let bounds = clips
            .iter()
            .map(|clip| clip_bounds(clip, PositionChannels::Add))
            .fold(Bounds::empty(), Bounds::union);
        Crowd {
            poses: vec![Pose::default(); count],
            heights: vec![height; count],
            clips,
            kinematics,
            bounds,
        }
    }

    /// Forward kinematics of every character and the frame's scene.
    fn view(&mut self, frame: usize, limbs: bool) -> SceneView {
        self.view_of_first(self.clips.len(), frame, limbs)
    }

    /// The frame's scene with only the first `count` characters, framed (camera and floor)
    /// as the whole crowd.
    fn view_of_first(&mut self, count: usize, frame: usize, limbs: bool) -> SceneView {
        for ((clip, kinematics), pose) in self
            .clips
            .iter()
            .zip(&mut self.kinematics)
            .zip(&mut self.poses)
        {
            kinematics.evaluate_frame(&clip.motion, frame, pose);
        }
        let characters: Vec<Character<'_>> = self
            .clips
            .iter()
            .take(count)
            .zip(&self.poses)
            .zip(&self.heights)
            .enumerate()
            .map(|(index, ((clip, pose), height))| Character {
                skeleton: &clip.skeleton,
                pose,
                height: *height,
                color: character_color(index),
                links: bvh_studio::scene::FigureLinks::rigid(),
                joint_colors: None,
            })
            .collect();
        let camera = OrbitCamera::framing(&self.bounds, 16.0 / 9.0, UpAxis::Y);
        let mut view = SceneView::new(
            &camera,
            16.0 / 9.0,
            &self.bounds,
            &characters,
            &DrawOptions::default(),
        );
        if !limbs {
            view.limbs.clear();
            view.spheres.clear();
        }
        view
    }
}

fn rendering(c: &mut Criterion) {
    let mut group = c.benchmark_group("render");
    group.sample_size(20);

    let mut ten = Crowd::new(10);
    let mut frame = 0;
    group.bench_function(
        "CPU per frame, 10 characters of 31 joints (FK + scene)",
        |b| {
            b.iter(|| {
                frame = (frame + 1) % 100;
                ten.view(frame, true)
            })
        },
    );

    let options = ContextOptions::default();
    let mut renderer =
        HeadlessRenderer::new(&options, 1280, 720).expect("a Vulkan device is required");
    group.bench_function(
        "CPU per frame, 10 characters of 31 joints (FK + scene + upload + recording)",
        |b| {
            b.iter(|| {
                frame = (frame + 1) % 100;
                let view = ten.view(frame, true);
                renderer.record_without_submitting(&view).expect("records")
            })
        },
    );
    let mut one = Crowd::new(1);
    let mut fifty = Crowd::new(50);
    let floor_only = one.view(0, false);
    let one_view = one.view(0, true);
    let fifty_view = fifty.view(0, true);
    group.bench_function("1280x720 frame: floor and sky only", |b| {
        b.iter(|| renderer.render(&floor_only).expect("renders"))
    });
    group.bench_function("1280x720 frame: one character with shadows", |b| {
        b.iter(|| renderer.render(&one_view).expect("renders"))
    });
    let egui_context = egui::Context::default();
    egui_context.all_styles_mut(|style| style.animation_time = 0.0);
    let playback_panel = |ui: &mut egui::Ui| {
        egui::Window::new("Playback").show(ui.ctx(), |ui| {
            ui.label("frame 0 / 2752 · 120 fps");
            let _ = ui.button("Play");
        });
    };
    group.bench_function(
        "1280x720 frame: one character with shadows and the egui layer",
        |b| {
            b.iter(|| {
                let mut overlay = OverlayFrame::run(&egui_context, 1280, 720, 1.0, playback_panel);
                renderer
                    .render_with_overlay(&one_view, &mut overlay)
                    .expect("renders")
            })
        },
    );
    group.bench_function("1280x720 frame: 50 characters with shadows", |b| {
        b.iter(|| renderer.render(&fifty_view).expect("renders"))
    });
    // Instancing alone: one character against the fifty in the same view (the camera and
    // floor framed for the fifty), so the floor, sky and camera cost the same in both.
    let one_in_crowd_view = fifty.view_of_first(1, 0, true);
    group.bench_function(
        "1280x720 frame: one character in the 50 characters' view",
        |b| b.iter(|| renderer.render(&one_in_crowd_view).expect("renders")),
    );
    // The same frame with the sun's view moved off the scene: no shadow lookups pass the
    // frustum test, which shows what the shadow filtering costs.
    let mut fifty_unshadowed = fifty_view.clone();
    fifty_unshadowed.light_from_world = glam::Mat4::from_translation(glam::Vec3::splat(10.0));
    group.bench_function(
        "1280x720 frame: 50 characters, shadow lookups skipped",
        |b| b.iter(|| renderer.render(&fifty_unshadowed).expect("renders")),
    );
    group.finish();

    // The `render --frames` path: a sequence with frames in flight, each picture written as a
    // PNG, at 640x360 (the figure to compare with 20 frames per second is frames / time).
    let mut sequence_group = c.benchmark_group("render sequence");
    sequence_group.sample_size(10);
    let frames = 30;
    sequence_group.throughput(criterion::Throughput::Elements(frames as u64));
    let mut small = HeadlessRenderer::new(&options, 640, 360).expect("a Vulkan device is required");
    let folder = tempfile::tempdir().expect("a temporary folder");
    let mut walker = Crowd::new(1);
    sequence_group.bench_function("30 frames at 640x360 written as PNG", |b| {
        b.iter(|| {
            small
                .render_sequence(
                    frames,
                    |frame| walker.view(frame, true),
                    |frame, picture| -> Result<(), Box<dyn std::error::Error>> {
                        picture.write_png(&folder.path().join(format!("{frame}.png")))?;
                        Ok(())
                    },
                )
                .expect("renders")
        })
    });
    sequence_group.finish();
}

criterion_group!(benches, rendering);
criterion_main!(benches);

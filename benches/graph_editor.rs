//! The graph editor drawing every channel of a 50 MB CMU-style capture (65 000 frames of 96
//! channels) in a 1280-point-wide panel: the CPU work of one drawn frame, the interface pass
//! and egui's tessellation of what it paints, with the view still (as while paused or
//! playing), while panning (the meshes moved and the columns coming into view added), and
//! after a filter has keyed every channel (the captured curve drawn under each edited one).

mod common;

use bvh_studio::edit::filters::{ButterworthOrder, FilterSettings, Smoothing};
use bvh_studio::session::{CurvesCommand, NewCharacter, Session};
use bvh_studio::viewer::graph_editor::{GraphEditor, ShownJoints};
use criterion::{Criterion, criterion_group, criterion_main};

/// The panel's size in points.
const PANEL: egui::Vec2 = egui::vec2(1280.0, 320.0);

/// One drawn frame: the interface pass and the tessellation of its shapes.
fn draw(
    context: &egui::Context,
    editor: &mut GraphEditor,
    session: &Session,
    events: Vec<egui::Event>,
) -> usize {
    let input = egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, PANEL)),
        focused: true,
        events,
        ..Default::default()
    };
    let mut commands = Vec::new();
    let output = context.run_ui(input, |ui| editor.show(ui, session, &mut commands));
    let meshes = context.tessellate(output.shapes, output.pixels_per_point);
    meshes.len()
}

fn graph_editor(c: &mut Criterion) {
    let loaded =
        bvh_studio::bvh::read_bvh(common::cmu_style_file(50 * 1024 * 1024)).expect("valid");
    let (frames, channels) = (
        loaded.clip.motion.frame_count(),
        loaded.clip.motion.channel_count(),
    );
    let mut session = Session::new(
        vec![NewCharacter::without_file("capture", loaded.clip)],
        4.0,
    );
    let context = egui::Context::default();
    let mut editor = GraphEditor::new(true, PANEL.y);
    editor.joints = ShownJoints::All;
    // The first frame reads every curve; the ones measured work from the cache.
    draw(&context, &mut editor, &session, Vec::new());
    let mut group = c.benchmark_group("graph editor");
    group.sample_size(30);
    let name = format!("{channels} channels x {frames} frames");
    group.bench_function(format!("still view, {name}"), |b| {
        b.iter(|| draw(&context, &mut editor, &session, Vec::new()))
    });
    let mut forth = true;
    group.bench_function(format!("panning, {name}"), |b| {
        b.iter(|| {
            // About three columns a frame, as a slow drag moves it, back and forth so that
            // the view stays on the clip.
            editor.pan_frames(if forth { 150.0 } else { -150.0 });
            forth = !forth;
            let drawn = draw(&context, &mut editor, &session, Vec::new());
            assert!(editor.columns_made_last_frame > 0, "the view did not move");
            drawn
        })
    });
    session.apply(CurvesCommand::Filter {
        character: 0,
        joints: Vec::new(),
        frames: 0..frames,
        settings: FilterSettings {
            euler: false,
            smoothing: Some(Smoothing::Butterworth {
                cutoff_hz: 8.0,
                order: ButterworthOrder::Two,
            }),
            ..Default::default()
        },
    });
    assert!(session.characters()[0].document.key_count() > 0);
    draw(&context, &mut editor, &session, Vec::new());
    group.bench_function(format!("still view, every channel filtered, {name}"), |b| {
        b.iter(|| draw(&context, &mut editor, &session, Vec::new()))
    });
    group.finish();
}

criterion_group!(benches, graph_editor);
criterion_main!(benches);

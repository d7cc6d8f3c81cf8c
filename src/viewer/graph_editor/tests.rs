use super::*;
use crate::demo::demo_clip;
use crate::motion::{Clip, Joint, Motion, Skeleton};
use crate::session::{NewCharacter, SelectionCommand};

/// The screen the tests draw the graph editor on, in points.
const SCREEN: egui::Vec2 = egui::vec2(1000.0, 420.0);

fn demo_session() -> Session {
    Session::new(vec![NewCharacter::without_file("demo", demo_clip())], 1.5)
}

/// A clip of `joints` joints in a chain with three rotations each (the root with positions
/// too), `frames` frames of slow waves.
pub(crate) fn wave_clip(joints: usize, frames: usize) -> Clip {
    let joint_list: Vec<Joint> = (0..joints)
        .map(|index| Joint {
            name: format!("J{index}"),
            parent: index.checked_sub(1).map(|parent| JointId(parent as u32)),
            offset: glam::Vec3::Y,
            channels: if index == 0 {
                vec![
                    Channel::PositionX,
                    Channel::PositionY,
                    Channel::PositionZ,
                    Channel::RotationZ,
                    Channel::RotationX,
                    Channel::RotationY,
                ]
            } else {
                vec![Channel::RotationZ, Channel::RotationX, Channel::RotationY]
            },
            is_end_site: false,
        })
        .collect();
    let skeleton = Skeleton::new(joint_list).expect("a chain");
    let channels = skeleton.channel_count();
    let mut values = Vec::with_capacity(frames * channels);
    for frame in 0..frames {
        for channel in 0..channels {
            let phase = frame as f32 * 0.01 * (1.0 + channel as f32 * 0.1);
            values.push(30.0 * phase.sin() + channel as f32);
        }
    }
    let motion = Motion::new(1.0 / 120.0, channels, values).expect("frames");
    Clip::new(skeleton, motion).expect("a clip")
}

/// One frame of the graph editor alone over the whole screen.
fn run(
    context: &egui::Context,
    editor: &mut GraphEditor,
    session: &Session,
    events: Vec<egui::Event>,
) -> Vec<Command> {
    let mut commands = Vec::new();
    let input = egui::RawInput {
        screen_rect: Some(Rect::from_min_size(Pos2::ZERO, SCREEN)),
        focused: true,
        events,
        ..Default::default()
    };
    let mut output = context.run_ui(input, |ui| editor.show(ui, session, &mut commands));
    output.textures_delta.clear();
    commands
}

fn pointer_events(path: &[Pos2]) -> Vec<Vec<egui::Event>> {
    let button = |pos, pressed| egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    };
    let mut frames = vec![vec![egui::Event::PointerMoved(path[0])]];
    frames.push(vec![button(path[0], true)]);
    for &pos in &path[1..] {
        frames.push(vec![egui::Event::PointerMoved(pos)]);
    }
    let last = *path.last().expect("a path");
    frames.push(vec![button(last, false)]);
    frames.push(Vec::new());
    frames
}

/// Runs the frames of `events` one by one, applying each frame's commands to the session.
fn play(
    context: &egui::Context,
    editor: &mut GraphEditor,
    session: &mut Session,
    frames: Vec<Vec<egui::Event>>,
) {
    for events in frames {
        for command in run(context, editor, session, events) {
            session.apply(command);
        }
    }
}

/// A session showing the demo's LeftUpLeg with its channels keyed at frame 40, and the graph
/// editor drawn once.
fn keyed_thigh() -> (egui::Context, GraphEditor, Session, usize) {
    let mut session = demo_session();
    let document = &session.characters()[0].document;
    let joint = document.find_joint("LeftUpLeg").expect("joint");
    session.apply(SelectionCommand::SelectJoint(Some((0, joint))));
    session.apply(PlaybackCommand::SeekFrame(40));
    session.apply(EditingCommand::KeyJoint {
        character: 0,
        joint,
    });
    let channel = session.characters()[0]
        .document
        .skeleton()
        .first_channel(joint);
    assert_eq!(session.characters()[0].document.keys(channel).len(), 1);
    let context = egui::Context::default();
    let mut editor = GraphEditor::new(true, DEFAULT_HEIGHT);
    for _ in 0..2 {
        run(&context, &mut editor, &session, Vec::new());
    }
    (context, editor, session, channel)
}

fn drawn_key(editor: &GraphEditor, channel: usize) -> DrawnKey {
    *editor
        .last_drawn
        .as_ref()
        .expect("drawn")
        .keys
        .iter()
        .find(|drawn| drawn.key.channel == channel)
        .expect("the key is drawn")
}

#[test]
fn every_channel_of_a_long_capture_is_read_once_and_only_what_changes_again() {
    let clip = wave_clip(32, 65_000);
    assert_eq!(clip.motion.channel_count(), 99);
    let mut session = Session::new(vec![NewCharacter::without_file("waves", clip)], 1.5);
    let context = egui::Context::default();
    let mut editor = GraphEditor::new(true, DEFAULT_HEIGHT);
    editor.joints = ShownJoints::All;
    run(&context, &mut editor, &session, Vec::new());
    let columns = editor
        .last_drawn
        .as_ref()
        .expect("drawn")
        .plot
        .width()
        .round() as usize;
    assert_eq!(editor.curves_read_last_frame, 99);
    assert_eq!(editor.columns_made_last_frame, 99 * columns);
    // A frame with nothing changed reads nothing and makes no columns.
    run(&context, &mut editor, &session, Vec::new());
    assert_eq!(editor.curves_read_last_frame, 0);
    assert_eq!(editor.columns_made_last_frame, 0);
    // A key on one channel reads that curve again, and makes its columns (the edited curve's
    // and, the first time, the captured one's under it).
    session.apply(EditingCommand::Edit {
        character: 0,
        command: EditCommand::SetKey {
            channel: 7,
            frame: 30_000,
            value: 500.0,
            interpolation: Interpolation::Smooth,
        },
    });
    run(&context, &mut editor, &session, Vec::new());
    assert_eq!(editor.curves_read_last_frame, 1);
    assert_eq!(editor.columns_made_last_frame, columns);
    // The envelope holds the key's peak, however many frames a column spans.
    let curve = &editor.cache.curves[&7];
    assert_eq!(
        curve.shown().whole_range().map(|range| range.1),
        Some(500.0)
    );
    // Moving the playhead makes no columns either, and moving the view by a few columns makes
    // only those that come into view.
    session.apply(PlaybackCommand::SeekFrame(100));
    run(&context, &mut editor, &session, Vec::new());
    assert_eq!(editor.columns_made_last_frame, 0);
    let frames_per_column = {
        let drawn = editor.last_drawn.as_ref().expect("drawn");
        drawn.time.frames_across / f64::from(drawn.plot.width().round())
    };
    editor.pan_frames(3.0 * frames_per_column);
    run(&context, &mut editor, &session, Vec::new());
    // Three columns of each curve, and of the captured curve under the edited one.
    assert_eq!(editor.columns_made_last_frame, 3 * 100);
}

#[test]
fn a_dragged_key_moves_in_time_and_value_and_one_undo_puts_it_back() {
    let (context, mut editor, mut session, channel) = keyed_thigh();
    let before = session.characters()[0].document.keys(channel)[0];
    let drawn = drawn_key(&editor, channel);
    let layout = editor.last_drawn.clone().expect("drawn");
    let points_per_frame = layout.plot.width() as f64 / layout.time.frames_across;
    // Right by about 20 frames and up 30 points, in small steps.
    let dx = (20.0 * points_per_frame) as f32;
    let path: Vec<Pos2> = (0..=10)
        .map(|step| drawn.pos + vec2(dx, -30.0) * (step as f32 / 10.0))
        .collect();
    let steps_before = session.characters()[0].document.undo_step_count();
    play(&context, &mut editor, &mut session, pointer_events(&path));
    let document = &session.characters()[0].document;
    let keys = document.keys(channel);
    assert_eq!(keys.len(), 1);
    let moved = keys[0];
    assert!(
        (moved.frame as i64 - before.frame as i64 - 20).abs() <= 1,
        "moved to {}",
        moved.frame
    );
    let lane = layout.lanes[0];
    let expected = f64::from(before.value) + 30.0 * lane.units_per_point();
    assert!(
        (f64::from(moved.value) - expected).abs() < 1e-3 * expected.abs().max(1.0),
        "{} against {expected}",
        moved.value
    );
    assert_eq!(moved.interpolation, before.interpolation);
    // One undo step for the whole drag, and the other channels' keys moved with theirs only
    // if they were selected: they were not.
    assert_eq!(document.undo_step_count(), steps_before + 1);
    assert_eq!(document.keys(channel + 1)[0].frame, before.frame);
    assert_eq!(
        editor.selection.iter().copied().collect::<Vec<_>>(),
        vec![KeyRef {
            channel,
            frame: moved.frame
        }]
    );
    session.apply(EditingCommand::Undo);
    assert_eq!(session.characters()[0].document.keys(channel), [before]);
}

#[test]
fn a_box_selects_keys_and_delete_removes_them_in_one_step() {
    let (context, mut editor, mut session, channel) = keyed_thigh();
    let layout = editor.last_drawn.clone().expect("drawn");
    let drawn_count = layout.keys.len();
    assert_eq!(drawn_count, 3, "the thigh's three rotations are keyed");
    let path = [
        layout.plot.left_top() + vec2(2.0, 2.0),
        layout.plot.center(),
        layout.plot.right_bottom() - vec2(2.0, 2.0),
    ];
    play(&context, &mut editor, &mut session, pointer_events(&path));
    assert_eq!(editor.selection.len(), 3);
    let steps = session.characters()[0].document.undo_step_count();
    let delete = vec![
        egui::Event::PointerMoved(layout.plot.center()),
        egui::Event::Key {
            key: egui::Key::Delete,
            physical_key: None,
            pressed: true,
            repeat: false,
            modifiers: egui::Modifiers::NONE,
        },
    ];
    play(
        &context,
        &mut editor,
        &mut session,
        vec![delete, Vec::new()],
    );
    let document = &session.characters()[0].document;
    assert!(document.keys(channel).is_empty());
    assert_eq!(document.key_count(), 0);
    assert_eq!(document.undo_step_count(), steps + 1);
    assert!(editor.selection.is_empty());
}

#[test]
fn a_double_click_on_a_curve_keys_it_at_that_frame_with_the_value_shown() {
    let (context, mut editor, mut session, channel) = keyed_thigh();
    let layout = editor.last_drawn.clone().expect("drawn");
    let frame = 100;
    let thigh = channel..channel + 3;
    let shown_before: Vec<Vec<f32>> = thigh
        .clone()
        .map(|column| {
            let mut values = Vec::new();
            session.characters()[0]
                .document
                .channel_values(column, true, &mut values);
            values
        })
        .collect();
    let value = shown_before[0][frame];
    let x = layout.plot.left()
        + ((frame as f64 - layout.time.first_frame) / layout.time.frames_across) as f32
            * layout.plot.width();
    let at = pos2(x, layout.lanes[0].y_of(f64::from(value)) + 2.0);
    let click = |pressed| egui::Event::PointerButton {
        pos: at,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    };
    let frames = vec![
        vec![egui::Event::PointerMoved(at)],
        vec![click(true)],
        vec![click(false)],
        vec![click(true)],
        vec![click(false)],
        Vec::new(),
    ];
    play(&context, &mut editor, &mut session, frames);
    let document = &session.characters()[0].document;
    let keyed: Vec<usize> = thigh
        .clone()
        .filter(|&column| document.key_at(column, frame).is_some())
        .collect();
    assert_eq!(keyed.len(), 1, "one curve keyed at frame {frame}");
    // The key holds the value shown there, so no frame of any curve moves.
    for (column, before) in thigh.zip(&shown_before) {
        let mut after = Vec::new();
        document.channel_values(column, true, &mut after);
        assert_eq!(&after, before, "channel {column}");
    }
}

#[test]
fn the_wheel_zooms_time_about_the_pointer_and_the_timeline_follows() {
    let (context, mut editor, session, _) = keyed_thigh();
    let (first, last) = editor.timeline_span(&session).expect("a span");
    let frames = session.clock().frame_count() as f64;
    assert!(first < 0.0 && last > frames - 1.0, "{first}..{last}");
    let layout = editor.last_drawn.clone().expect("drawn");
    let at = layout.plot.center();
    let under_pointer = |editor: &GraphEditor| {
        let drawn = editor.last_drawn.as_ref().expect("drawn");
        drawn.time.first_frame
            + f64::from((at.x - drawn.plot.left()) / drawn.plot.width()) * drawn.time.frames_across
    };
    let frame_under = under_pointer(&editor);
    let wheel = egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: vec2(0.0, 120.0),
        modifiers: egui::Modifiers::NONE,
        phase: egui::TouchPhase::Move,
    };
    for events in [
        vec![egui::Event::PointerMoved(at), wheel],
        Vec::new(),
        Vec::new(),
    ] {
        run(&context, &mut editor, &session, events);
    }
    for _ in 0..30 {
        run(&context, &mut editor, &session, Vec::new());
    }
    let (zoomed_first, zoomed_last) = editor.timeline_span(&session).expect("a span");
    assert!(
        zoomed_last - zoomed_first < 0.8 * (last - first),
        "{zoomed_first}..{zoomed_last}"
    );
    assert!((under_pointer(&editor) - frame_under).abs() < 1.0);
}

/// The frames the graph editor drew last, first and last.
fn drawn_span(editor: &GraphEditor) -> (f64, f64) {
    let time = editor.last_drawn.as_ref().expect("drawn").time;
    (time.first_frame, time.first_frame + time.frames_across)
}

#[test]
fn the_view_pans_to_a_playhead_that_jumps_or_plays_out_of_it_but_not_back_from_a_hand_pan() {
    let clip = wave_clip(2, 2_000);
    let mut session = Session::new(vec![NewCharacter::without_file("waves", clip)], 1.5);
    session.apply(SelectionCommand::SelectJoint(Some((0, JointId::ROOT))));
    let context = egui::Context::default();
    let mut editor = GraphEditor::new(true, DEFAULT_HEIGHT);
    run(&context, &mut editor, &session, Vec::new());
    // A hundred frames in view, the playhead on frame 0 among them.
    editor.time = Some(TimeView {
        first_frame: 0.0,
        frames_across: 100.0,
    });
    run(&context, &mut editor, &session, Vec::new());
    assert_eq!(drawn_span(&editor), (0.0, 100.0));
    let shows = |editor: &GraphEditor, frame: f64| {
        let (first, last) = drawn_span(editor);
        (first..=last).contains(&frame)
    };
    // A jump past the view's right edge (a click on the timeline) pans it on, the frame just
    // inside the edge it crossed; the width stays.
    session.apply(PlaybackCommand::SeekFrame(500));
    run(&context, &mut editor, &session, Vec::new());
    let (first, last) = drawn_span(&editor);
    assert!(shows(&editor, 500.0) && first > 400.0, "{first}..{last}");
    assert!((last - first - 100.0).abs() < 1.0);
    // A step that stays in view moves nothing.
    session.apply(PlaybackCommand::StepFrames(1));
    run(&context, &mut editor, &session, Vec::new());
    assert_eq!(drawn_span(&editor), (first, last));
    // Steps back past the left edge page back.
    session.apply(PlaybackCommand::SeekFrame(480));
    run(&context, &mut editor, &session, Vec::new());
    assert!(shows(&editor, 480.0) && drawn_span(&editor).1 < 500.0);
    // End: the last frame, inside the view, and no more than a margin past the clip's end.
    session.apply(PlaybackCommand::SeekFrame(1_999));
    run(&context, &mut editor, &session, Vec::new());
    let (_, last) = drawn_span(&editor);
    assert!(shows(&editor, 1_999.0) && last < 2_010.0, "..{last}");
    // Home: back to the start.
    session.apply(PlaybackCommand::SeekFrame(0));
    run(&context, &mut editor, &session, Vec::new());
    let (first, _) = drawn_span(&editor);
    assert!(shows(&editor, 0.0) && first > -10.0, "{first}..");
    // A pan by hand (a right drag leftwards) takes the view away from the playhead, and it
    // stays there, frame after frame, while the playhead stays put.
    let plot = editor.last_drawn.as_ref().expect("drawn").plot;
    let (from, to) = (
        pos2(plot.right() - 20.0, plot.center().y),
        pos2(plot.left() + 20.0, plot.center().y),
    );
    let button = |pos, pressed| egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Secondary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    };
    let mut drag = vec![
        vec![egui::Event::PointerMoved(from)],
        vec![button(from, true)],
    ];
    for step in 1..=8 {
        drag.push(vec![egui::Event::PointerMoved(
            from.lerp(to, step as f32 / 8.0),
        )]);
    }
    drag.push(vec![button(to, false)]);
    play(&context, &mut editor, &mut session, drag);
    let panned = drawn_span(&editor);
    assert!(!shows(&editor, 0.0) && panned.0 > 50.0, "{panned:?}");
    for _ in 0..5 {
        run(&context, &mut editor, &session, Vec::new());
    }
    assert_eq!(drawn_span(&editor), panned, "no snap back");
    // Playing on from out of view leaves the panned view alone too.
    session.apply(PlaybackCommand::TogglePlaying);
    session.advance(5.0 / 120.0);
    run(&context, &mut editor, &session, Vec::new());
    assert_eq!(drawn_span(&editor), panned);
    session.apply(PlaybackCommand::TogglePlaying);
    // The next jump out of view brings the view to the playhead again.
    session.apply(PlaybackCommand::SeekFrame(1_000));
    run(&context, &mut editor, &session, Vec::new());
    assert!(shows(&editor, 1_000.0));
    // Playing past the view's right edge pages on with the playhead.
    let (_, last) = drawn_span(&editor);
    session.apply(PlaybackCommand::SeekFrame(last.floor() as usize - 1));
    run(&context, &mut editor, &session, Vec::new());
    assert_eq!(drawn_span(&editor).1, last, "still in view");
    session.apply(PlaybackCommand::TogglePlaying);
    session.advance(4.0 / 120.0);
    run(&context, &mut editor, &session, Vec::new());
    let frame = session.frame() as f64;
    assert!(frame > last, "{frame} past {last}");
    assert!(shows(&editor, frame) && drawn_span(&editor).0 > last - 10.0);
}

#[test]
fn curves_of_the_branch_come_in_skeleton_order_in_their_lanes() {
    let mut session = demo_session();
    session.apply(SelectionCommand::SelectJoint(Some((0, JointId::ROOT))));
    let context = egui::Context::default();
    let mut editor = GraphEditor::new(true, DEFAULT_HEIGHT);
    run(&context, &mut editor, &session, Vec::new());
    let document = &session.characters()[0].document;
    let root_curves = editor.curves(&session, 0, document);
    assert_eq!(
        root_curves.len(),
        document.skeleton().joint(JointId::ROOT).channels.len()
    );
    let scaled = editor.scaled(root_curves);
    // The root's positions go to the second lane, its rotations to the first.
    for curve in &scaled {
        assert_eq!(curve.lane, usize::from(!curve.kind.is_rotation()));
    }
    editor.joints = ShownJoints::Branch;
    let branch = editor.curves(&session, 0, document);
    assert_eq!(branch.len(), document.channel_count());
    assert!(
        branch
            .windows(2)
            .all(|pair| pair[0].channel < pair[1].channel)
    );
    editor.scale = ValueScale::Normalised;
    run(&context, &mut editor, &session, Vec::new());
    for curve in editor.scaled(branch) {
        assert_eq!(curve.lane, 0);
        let (low, high) = editor.cache.curves[&curve.channel]
            .shown()
            .whole_range()
            .expect("values");
        assert!(curve.lane_value(f64::from(low)).abs() < 1e-6);
        if high > low {
            assert!((curve.lane_value(f64::from(high)) - 1.0).abs() < 1e-6);
        }
    }
}

#[test]
fn a_key_drag_cut_short_by_closing_the_panel_still_ends_its_undo_step() {
    let (context, mut editor, mut session, channel) = keyed_thigh();
    let drawn = drawn_key(&editor, channel);
    let press = egui::Event::PointerButton {
        pos: drawn.pos,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers: egui::Modifiers::NONE,
    };
    let frames = vec![
        vec![egui::Event::PointerMoved(drawn.pos)],
        vec![press],
        vec![egui::Event::PointerMoved(drawn.pos + vec2(0.0, -10.0))],
        vec![egui::Event::PointerMoved(drawn.pos + vec2(0.0, -20.0))],
    ];
    play(&context, &mut editor, &mut session, frames);
    assert!(
        session.characters()[0].document.is_grouping(),
        "the drag began"
    );
    // C closes the panel mid-drag: the next frame ends the step.
    editor.shown = false;
    let mut commands = Vec::new();
    let input = egui::RawInput {
        screen_rect: Some(Rect::from_min_size(Pos2::ZERO, SCREEN)),
        ..Default::default()
    };
    let _ = context.run_ui(input, |ui| editor.panel_ui(ui, &session, &mut commands));
    for command in commands {
        session.apply(command);
    }
    let document = &session.characters()[0].document;
    assert!(!document.is_grouping(), "the undo step was left open");
    let steps = document.undo_step_count();
    session.apply(EditingCommand::Undo);
    assert_eq!(
        session.characters()[0].document.undo_step_count(),
        steps - 1
    );
}

#[test]
fn lanes_zoomed_to_nothing_or_far_out_still_draw() {
    let (context, mut editor, session, _) = keyed_thigh();
    for (low, high) in [(1e16, 1e16), (1000.0, 1000.0 + 1e-13), (f64::MAX, f64::MAX)] {
        editor.lanes[0] = Some(LaneView { low, high });
        editor.pan_frames(1e18);
        // Returns (a step too small to move its values would loop for ever).
        run(&context, &mut editor, &session, Vec::new());
        let drawn = editor.last_drawn.as_ref().expect("drawn");
        assert!(drawn.time.first_frame <= session.characters()[0].document.frame_count() as f64);
    }
}

/// The band's top at `x`, straight between the mesh's edges (one run, edges in order).
fn band_top_at(mesh: &egui::Mesh, x: f32) -> f32 {
    let tops: Vec<Pos2> = mesh
        .vertices
        .iter()
        .step_by(2)
        .map(|vertex| vertex.pos)
        .collect();
    let after = tops
        .partition_point(|top| top.x < x)
        .clamp(1, tops.len() - 1);
    let (a, b) = (tops[after - 1], tops[after]);
    a.y + (b.y - a.y) * (x - a.x) / (b.x - a.x)
}

#[test]
fn a_band_leaves_out_the_columns_on_its_way_and_stays_near_every_column() {
    let lane = Rect::from_min_size(Pos2::ZERO, vec2(600.0, 400.0));
    let draw = |columns: &[[f32; 2]]| {
        let mut mesh = egui::Mesh::default();
        paint::ribbon(
            &mut mesh,
            columns,
            0.0,
            lane,
            &|value| value,
            0.0,
            Color32::WHITE,
        );
        mesh
    };
    // A straight line: its two ends.
    let line: Vec<[f32; 2]> = (0..600).map(|x| [x as f32 * 0.3; 2]).collect();
    assert_eq!(draw(&line).vertices.len(), 4);
    // A gentle arc: far fewer edges, and every column within the merge distance.
    let arc: Vec<[f32; 2]> = (0..600)
        .map(|x| {
            let y = 50.0 + 0.001 * (x as f32 - 300.0).powi(2);
            [y, y]
        })
        .collect();
    let mesh = draw(&arc);
    assert!(
        mesh.vertices.len() < 200,
        "{} vertices",
        mesh.vertices.len()
    );
    for (x, column) in arc.iter().enumerate() {
        let off = (band_top_at(&mesh, x as f32 + 0.5) - column[1]).abs();
        assert!(off <= 0.3 + 1e-3, "column {x} is {off} points off");
    }
    // A lone column between gaps still shows: a quad a point wide.
    let lone = [[f32::NAN; 2], [10.0, 20.0], [f32::NAN; 2]];
    let mesh = draw(&lone);
    assert_eq!(mesh.vertices.len(), 4);
    assert_eq!(mesh.indices.len(), 6);
    assert!(
        mesh.indices
            .iter()
            .all(|&index| (index as usize) < mesh.vertices.len())
    );
}

/// For each colour of `mesh`, the lowest and highest point its triangles cover on the
/// vertical line at `x`.
fn coverage_at(mesh: &egui::Mesh, x: f32) -> std::collections::BTreeMap<[u8; 4], (f32, f32)> {
    let mut coverage = std::collections::BTreeMap::new();
    for triangle in mesh.indices.chunks_exact(3) {
        let corners = [0, 1, 2].map(|corner| mesh.vertices[triangle[corner] as usize]);
        let mut hits: Vec<f32> = Vec::new();
        for (a, b) in [(0, 1), (1, 2), (2, 0)] {
            let (a, b) = (corners[a].pos, corners[b].pos);
            if (a.x - x).abs() < 1e-4 {
                hits.push(a.y);
            }
            if (a.x < x && x < b.x) || (b.x < x && x < a.x) {
                hits.push(a.y + (b.y - a.y) * (x - a.x) / (b.x - a.x));
            }
        }
        let (Some(low), Some(high)) = (
            hits.iter().copied().reduce(f32::min),
            hits.iter().copied().reduce(f32::max),
        ) else {
            continue;
        };
        let entry = coverage
            .entry(corners[0].color.to_array())
            .or_insert((low, high));
        *entry = (entry.0.min(low), entry.1.max(high));
    }
    coverage
}

#[test]
fn a_pan_by_whole_columns_draws_what_a_whole_build_draws() {
    let clip = wave_clip(4, 20_000);
    let mut session = Session::new(vec![NewCharacter::without_file("waves", clip)], 1.5);
    // An edited curve, so that the captured one shows beside it where they part.
    session.apply(EditingCommand::Edit {
        character: 0,
        command: EditCommand::SetKey {
            channel: 4,
            frame: 9_000,
            value: 80.0,
            interpolation: Interpolation::Smooth,
        },
    });
    let context = egui::Context::default();
    let mut editor = GraphEditor::new(true, DEFAULT_HEIGHT);
    editor.joints = ShownJoints::All;
    run(&context, &mut editor, &session, Vec::new());
    let (plot, frames_per_column) = {
        let drawn = editor.last_drawn.as_ref().expect("drawn");
        (
            drawn.plot,
            drawn.time.frames_across / f64::from(drawn.plot.width().round()),
        )
    };
    // A view that starts inside the clip.
    editor.pan_frames(4_000.0);
    run(&context, &mut editor, &session, Vec::new());
    for columns in [5.0, -12.0, 40.0] {
        editor.pan_frames(columns * frames_per_column);
        run(&context, &mut editor, &session, Vec::new());
        let shifted: Vec<egui::Mesh> = editor.meshes.lanes().cloned().collect();
        // The view still: built whole.
        run(&context, &mut editor, &session, Vec::new());
        let whole: Vec<egui::Mesh> = editor.meshes.lanes().cloned().collect();
        assert_eq!(shifted.len(), whole.len());
        let mut compared = 0;
        for (shifted, whole) in shifted.iter().zip(&whole) {
            let mut x = plot.left() + 0.5;
            while x < plot.right() - 1.0 {
                let (a, b) = (coverage_at(shifted, x), coverage_at(whole, x));
                assert_eq!(
                    a.keys().collect::<Vec<_>>(),
                    b.keys().collect::<Vec<_>>(),
                    "x {x}"
                );
                for (colour, (low, high)) in &a {
                    let (other_low, other_high) = b[colour];
                    assert!(
                        (low - other_low).abs() <= 0.65 && (high - other_high).abs() <= 0.65,
                        "pan {columns}, x {x}: {low}..{high} against {other_low}..{other_high}"
                    );
                    compared += 1;
                }
                x += 1.0;
            }
        }
        assert!(compared > 1000, "{compared}");
    }
}

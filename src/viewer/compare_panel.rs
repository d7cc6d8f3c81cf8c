//! Take against take in the window: the Characters panel's Compare section (which two takes,
//! aligned roots, the figures and the worst joints) and the error plot under the timeline
//! (the largest and the mean joint error over time, the current frame marked).

use egui::{Color32, Sense, Stroke, Ui, pos2, vec2};

use crate::session::compare::{CompareChoice, CompareWith};
use crate::session::{Command, DisplayCommand, PlaybackCommand, SelectionCommand, Session};
use crate::viewer::labels;
use crate::viewer::timeline::TRACK_MARGIN;

/// How many of the worst joints the section lists.
const WORST_LISTED: usize = 5;
/// Height of the error plot, in points.
pub const PLOT_HEIGHT: f32 = 40.0;
/// The plot's colours: the largest error and the mean.
const MAX_COLOR: Color32 = Color32::from_rgb(235, 80, 60);
const MEAN_COLOR: Color32 = Color32::from_rgb(240, 200, 60);
/// The most points a plotted line has (a long clip is drawn from every few frames' peaks).
const MOST_POINTS: usize = 2000;

/// The Compare section: which takes, and what the comparison found, its labels inside
/// `room`.
pub fn section_ui(ui: &mut Ui, session: &Session, room: labels::Room, commands: &mut Vec<Command>) {
    let characters = session.characters();
    egui::CollapsingHeader::new("Compare takes")
        .id_salt("compare takes")
        .default_open(false)
        .show(ui, |ui| {
            if characters.is_empty() {
                ui.weak("Nothing on stage.");
                return;
            }
            let before = session.compare_choice();
            let mut on = before.is_some();
            let mut choice = before.unwrap_or(CompareChoice {
                a: 0,
                b: if characters.len() > 1 {
                    CompareWith::Character(1)
                } else {
                    CompareWith::AsLoaded
                },
                align_roots: false,
            });
            ui.checkbox(&mut on, "Compare").on_hover_text(
                "Joint by joint, how far one take is from the other (matched by name), \
                     coloured on the limbs and plotted under the timeline",
            );
            let name = |index: usize| characters[index].name.as_str();
            ui.add_enabled_ui(on, |ui| {
                let a_name = name(choice.a.min(characters.len() - 1));
                room.within(ui, |ui| {
                    egui::ComboBox::from_id_salt("compare a")
                        .selected_text(a_name)
                        .truncate()
                        .show_ui(ui, |ui| {
                            for index in 0..characters.len() {
                                ui.selectable_value(&mut choice.a, index, name(index));
                            }
                        })
                        .response
                        .on_hover_text(a_name);
                });
                let b_text = |b: CompareWith| match b {
                    CompareWith::Character(index) if index < characters.len() => {
                        format!("against {}", name(index))
                    }
                    _ => "against itself as loaded".to_owned(),
                };
                room.within(ui, |ui| {
                    egui::ComboBox::from_id_salt("compare b")
                        .selected_text(b_text(choice.b))
                        .truncate()
                        .show_ui(ui, |ui| {
                            ui.selectable_value(
                                &mut choice.b,
                                CompareWith::AsLoaded,
                                b_text(CompareWith::AsLoaded),
                            )
                            .on_hover_text("What its edits changed");
                            for index in (0..characters.len()).filter(|&index| index != choice.a) {
                                let b = CompareWith::Character(index);
                                ui.selectable_value(&mut choice.b, b, b_text(b));
                            }
                        })
                        .response
                        .on_hover_text(b_text(choice.b));
                });
                if choice.b == CompareWith::Character(choice.a) {
                    choice.b = CompareWith::AsLoaded;
                }
                ui.checkbox(&mut choice.align_roots, "Align the roots at frame 0");
            });
            let wanted = on.then_some(choice);
            if wanted != before {
                commands.push(DisplayCommand::SetComparison(wanted).into());
            }
            if let Some(state) = session.comparison() {
                figures_ui(ui, session, state, room, commands);
            }
        });
}

/// A joint's name, or `?` for one the skeleton no longer has (an edit the comparison has not
/// caught up with yet).
fn joint_name(skeleton: &crate::motion::Skeleton, joint: crate::motion::JointId) -> &str {
    skeleton
        .joints()
        .get(joint.index())
        .map_or("?", |joint| joint.name.as_str())
}

/// The comparison's figures, the worst joints (a click selects one and shows its worst
/// frame) and the joints only one take has.
fn figures_ui(
    ui: &mut Ui,
    session: &Session,
    state: &crate::session::compare::ComparisonState,
    room: labels::Room,
    commands: &mut Vec<Command>,
) {
    let result = &state.result;
    let a = &session.characters()[state.choice.a];
    labels::line(
        ui,
        room,
        format!(
            "{} joints over {} frames: mean {:.3}, largest {:.3} (in {}'s units)",
            result.matching.pairs.len(),
            result.frames,
            result.mean,
            result.max,
            a.name
        ),
    );
    let mut worst: Vec<&crate::motion::compare::JointError> = result.joints.iter().collect();
    worst.sort_by(|x, y| y.max.total_cmp(&x.max));
    egui::Grid::new("worst compared joints")
        .striped(true)
        .num_columns(3)
        .show(ui, |ui| {
            ui.weak("joint");
            ui.weak("largest");
            ui.weak("frame");
            ui.end_row();
            for joint in worst
                .iter()
                .take(WORST_LISTED)
                .filter(|joint| joint.max > 0.0)
            {
                let name = joint_name(a.document.skeleton(), joint.a).to_owned();
                if ui.link(name).clicked() {
                    commands.push(
                        SelectionCommand::SelectJoint(Some((state.choice.a, joint.a))).into(),
                    );
                    let scale = a.clip().motion.frame_time_secs() / session.frame_time_secs();
                    commands.push(
                        PlaybackCommand::SeekFrame((joint.frame as f64 * scale).round() as usize)
                            .into(),
                    );
                }
                ui.label(format!("{:.3}", joint.max));
                ui.label(joint.frame.to_string());
                ui.end_row();
            }
        });
    let lists = [
        (
            "only in the first",
            &result.matching.only_in_a,
            state.choice.a,
        ),
        (
            "only in the second",
            &result.matching.only_in_b,
            match state.choice.b {
                CompareWith::Character(index) => index,
                CompareWith::AsLoaded => state.choice.a,
            },
        ),
    ];
    for (label, joints, owner) in lists {
        if joints.is_empty() {
            continue;
        }
        let skeleton = session.characters()[owner].document.skeleton();
        let names: Vec<&str> = joints
            .iter()
            .map(|&joint| joint_name(skeleton, joint))
            .collect();
        ui.add(
            egui::Label::new(
                egui::RichText::new(format!("{} {label}: {}", joints.len(), names.join(", ")))
                    .small(),
            )
            .wrap(),
        );
    }
}

/// The error plot under the timeline, while a comparison is shown: the largest joint error
/// (red) and the mean (yellow) at each frame, the current frame marked; a click or drag seeks.
pub fn plot(ui: &mut Ui, session: &Session, commands: &mut Vec<Command>) {
    let Some(state) = session.comparison() else {
        return;
    };
    let result = &state.result;
    let (outline, response) = ui.allocate_exact_size(
        vec2(ui.available_width(), PLOT_HEIGHT),
        Sense::click_and_drag(),
    );
    let painter = ui.painter_at(outline);
    painter.rect_filled(outline, 2.0, ui.visuals().extreme_bg_color);
    let span = outline.shrink2(vec2(TRACK_MARGIN, 3.0));
    let a = &session.characters()[state.choice.a];
    let clock = session.clock();
    // a's frames on the timeline's.
    let scale = a.clip().motion.frame_time_secs() / session.frame_time_secs();
    let timeline_frames = clock.frame_count().max(1) as f64;
    let x_of =
        |frame: f64| span.left() + span.width() * ((frame * scale + 0.5) / timeline_frames) as f32;
    let top = result.max.max(f32::MIN_POSITIVE);
    let y_of = |error: f32| span.bottom() - span.height() * (error / top).clamp(0.0, 1.0);
    let step = result.frames.div_ceil(MOST_POINTS).max(1);
    for (values, color) in [
        (&result.max_per_frame, MAX_COLOR),
        (&result.mean_per_frame, MEAN_COLOR),
    ] {
        let points: Vec<egui::Pos2> = values
            .chunks(step)
            .enumerate()
            .map(|(index, chunk)| {
                let peak = chunk.iter().copied().fold(0.0f32, f32::max);
                pos2(x_of((index * step) as f64), y_of(peak))
            })
            .collect();
        if points.len() > 1 {
            painter.add(egui::Shape::line(points, Stroke::new(1.2, color)));
        }
    }
    let x = span.left() + span.width() * ((clock.frame() as f64 + 0.5) / timeline_frames) as f32;
    painter.vline(
        x,
        outline.y_range(),
        Stroke::new(1.5, Color32::from_rgb(255, 184, 13)),
    );
    let frame_a = a.frame_at(clock.time_secs());
    let now = match result.max_per_frame.get(result.compared_index(frame_a)) {
        Some(error) if frame_a < result.frames => format!("{error:.3}"),
        _ => "none (past the overlap)".to_owned(),
    };
    // The figures on a backing of their own, readable over the lines.
    let galley = painter.layout_no_wrap(
        format!("error: largest {now} now, {:.3} at most", result.max),
        egui::FontId::proportional(11.0),
        ui.visuals().text_color(),
    );
    let at = outline.left_top() + vec2(TRACK_MARGIN + 2.0, 1.0);
    painter.rect_filled(
        egui::Rect::from_min_size(at, galley.size()).expand(1.0),
        2.0,
        ui.visuals().extreme_bg_color.gamma_multiply(0.85),
    );
    painter.galley(at, galley, ui.visuals().text_color());
    let response = response.on_hover_text(
        "The largest (red) and mean (yellow) joint error at each frame; click to go there",
    );
    if let Some(pointer) = response.interact_pointer_pos()
        && (response.clicked() || response.dragged())
    {
        let frame = crate::viewer::timeline::frame_at_x(
            pointer.x,
            span.left(),
            span.width(),
            clock.frame_count(),
        );
        if frame != clock.frame() {
            commands.push(PlaybackCommand::SeekFrame(frame).into());
        }
    }
}

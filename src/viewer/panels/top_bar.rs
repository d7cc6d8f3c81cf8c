//! The top bar: files (choose, add, new, recent, save), the View menu, the panels' toggles,
//! the camera's reset and follow, and the Controls toggle.

use std::path::PathBuf;

use egui::{RichText, Ui};

use super::dialogs::{DialogPurpose, NewCharacterForm};
use crate::motion::JointId;
use crate::motion::Sampling;
use crate::scene::{FigureStyle, UpAxis};
use crate::session::{CameraCommand, Command, DisplayCommand, Session};
use crate::viewer::export::AnimationFormat;
use crate::viewer::panels::{AppRequest, Interface};

/// The room, in points, the Follow checkbox and its list take in the bar.
const FOLLOW_ROOM: f32 = 80.0 + FOLLOW_LIST_WIDTH;

/// Width of the Follow list's button in points.
const FOLLOW_LIST_WIDTH: f32 = 180.0;

/// Height of the Follow list in points; longer lists scroll.
const FOLLOW_LIST_HEIGHT: f32 = 360.0;

impl Interface {
    /// The top bar: files, the View menu, the panels' toggles (the characters panel's saying
    /// when it is `characters_folded` away for lack of room), Reset view, Follow, Controls.
    pub(super) fn top_bar_ui(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        recent_files: &[PathBuf],
        characters_folded: bool,
        app_requests: &mut Vec<AppRequest>,
        commands: &mut Vec<Command>,
    ) {
        egui::Panel::top("top bar").show(ui, |ui| {
            // A narrow window wraps the bar onto a second row rather than overlapping it.
            ui.horizontal_wrapped(|ui| {
                if ui
                    .button("Choose file…")
                    .on_hover_text(
                        "Open BVH files, replacing the scene (Ctrl or Shift click picks several)",
                    )
                    .clicked()
                {
                    self.open_file_dialog(DialogPurpose::Open, session, recent_files);
                }
                if ui
                    .button("Add file…")
                    .on_hover_text(
                        "Add BVH files as more characters (Ctrl or Shift click picks several)",
                    )
                    .clicked()
                {
                    self.open_file_dialog(DialogPurpose::Add, session, recent_files);
                }
                if ui
                    .button("New…")
                    .on_hover_text("Build a new character from a template")
                    .clicked()
                {
                    self.new_character = Some(NewCharacterForm::default());
                }
                ui.menu_button("Recent", |ui| {
                    if recent_files.is_empty() {
                        ui.weak("No files opened yet");
                    }
                    for file in recent_files {
                        let name = file
                            .file_name()
                            .map(|name| name.to_string_lossy().into_owned())
                            .unwrap_or_default();
                        let response = ui.button(name).on_hover_text(file.display().to_string());
                        if response.clicked() {
                            app_requests.push(AppRequest::Load {
                                paths: vec![file.clone()],
                                replace: true,
                                discard_edits: false,
                            });
                            ui.close();
                        }
                    }
                });
                let active = session
                    .active_character()
                    .map(|character| &session.characters()[character]);
                let dirty = active.is_some_and(|state| state.document.is_dirty());
                let active_name = active.map_or("", |state| state.name.as_str());
                if ui
                    .add_enabled(dirty, egui::Button::new("Save"))
                    .on_hover_text(format!("Save {active_name}, the character edited (Ctrl+S)"))
                    .on_disabled_hover_text(format!(
                        "{active_name}, the character edited, has no unsaved edits"
                    ))
                    .clicked()
                {
                    self.save(session, app_requests);
                }
                if ui
                    .add_enabled(active.is_some(), egui::Button::new("Save as…"))
                    .on_hover_text(format!(
                        "Save {active_name}, the character edited, to a new file (Ctrl+Shift+S)"
                    ))
                    .clicked()
                {
                    self.save_as(session);
                }
                for (format, label, hover) in [
                    (
                        AnimationFormat::Gif,
                        "Export GIF…",
                        "An animated GIF of the playback range as the view shows it, at the \
                         motion's own timing",
                    ),
                    (
                        AnimationFormat::Video,
                        "Export video…",
                        "An MP4 video of the playback range as the view shows it, at the \
                         motion's own rate (through ffmpeg, when it is installed)",
                    ),
                ] {
                    let can_export = !session.characters().is_empty() && !self.exporting;
                    if ui
                        .add_enabled(can_export, egui::Button::new(label))
                        .on_hover_text(hover)
                        .clicked()
                    {
                        self.export_animation(session, format);
                    }
                }
                ui.separator();
                self.view_menu_ui(ui, session, commands);
                let characters = ui.toggle_value(&mut self.show_characters_panel, "Characters");
                if characters_folded {
                    characters.on_hover_text(
                        "Folded away: the window is too narrow for it beside the Edit panel \
                         (widen the window or close Edit)",
                    );
                }
                ui.toggle_value(&mut self.show_editor_panel, "Edit");
                if ui.button("Reset view").clicked() {
                    commands.push(CameraCommand::ResetView.into());
                }
                // Follow and its list go to the next row together rather than the list
                // running off the bar.
                if ui.available_size_before_wrap().x < FOLLOW_ROOM {
                    ui.end_row();
                }
                let mut follow = session.camera().follow;
                if ui
                    .checkbox(&mut follow, "Follow")
                    .on_hover_text("Keep the followed joint as the centre of rotation")
                    .changed()
                {
                    commands.push(CameraCommand::SetFollow(follow).into());
                }
                self.follow_joint_ui(ui, session, commands);
                // At the right end of the row when it has room, else next in the row.
                let label = egui::WidgetText::from("Controls").into_galley(
                    ui,
                    None,
                    f32::INFINITY,
                    egui::TextStyle::Button,
                );
                let button_width = label.size().x + 2.0 * ui.spacing().button_padding.x;
                // A point to spare, so that rounding never wraps it.
                let spare = ui.available_size_before_wrap().x
                    - button_width
                    - ui.spacing().item_spacing.x
                    - 1.0;
                if spare > 0.0 {
                    ui.add_space(spare);
                }
                ui.toggle_value(&mut self.show_controls, "Controls");
            });
        });
    }

    /// The View menu: figure style, joints, End Sites, axes, the up axis, the common height,
    /// in place, frame all, trails, ghosts and the graph editor.
    pub(super) fn view_menu_ui(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        commands: &mut Vec<Command>,
    ) {
        // The menu stays open while options are ticked, until a click outside it.
        let config = egui::containers::menu::MenuConfig::new()
            .close_behavior(egui::PopupCloseBehavior::CloseOnClickOutside);
        egui::containers::menu::MenuButton::new("View")
            .config(config)
            .ui(ui, |ui| {
                let draw = session.draw();
                let mut figure = draw.figure;
                ui.radio_value(&mut figure, FigureStyle::Boxes, "Limb boxes");
                ui.radio_value(&mut figure, FigureStyle::Stick, "Stick figure");
                if figure != draw.figure {
                    commands.push(DisplayCommand::SetFigure(figure).into());
                }
                ui.separator();
                let mut joints = draw.joints;
                if ui.checkbox(&mut joints, "Joints").changed() {
                    commands.push(DisplayCommand::SetShowJoints(joints).into());
                }
                let mut end_sites = draw.end_sites;
                if ui.checkbox(&mut end_sites, "End Sites").changed() {
                    commands.push(DisplayCommand::SetShowEndSites(end_sites).into());
                }
                let mut axes = draw.axes;
                if ui.checkbox(&mut axes, "Joint axes").changed() {
                    commands.push(DisplayCommand::SetShowAxes(axes).into());
                }
                let mut raw_frames = session.sampling() == Sampling::Nearest;
                if ui
                    .checkbox(&mut raw_frames, "Raw frames")
                    .on_hover_text(
                        "While playing, show each frame as captured until the next, instead of \
                     poses interpolated between frames",
                    )
                    .changed()
                {
                    let sampling = if raw_frames {
                        Sampling::Nearest
                    } else {
                        Sampling::Linear
                    };
                    commands.push(DisplayCommand::SetSampling(sampling).into());
                }
                ui.separator();
                ui.label("Up axis");
                let mut up_override = session.up_override();
                ui.radio_value(&mut up_override, None, "Guessed per file")
                    .on_hover_text(
                        "Stand each file up by the axis guessed from its skeleton and motion",
                    );
                ui.radio_value(&mut up_override, Some(UpAxis::Y), "Y up (all files)");
                ui.radio_value(&mut up_override, Some(UpAxis::Z), "Z up (all files)");
                if up_override != session.up_override() {
                    commands.push(DisplayCommand::SetUpOverride(up_override).into());
                }
                ui.separator();
                super::characters::common_height_checkbox(ui, session, commands);
                let mut in_place = session.in_place();
                if ui
                    .checkbox(&mut in_place, "In place")
                    .on_hover_text(
                        "Hide each root's travel across the floor, keeping its height and turning; \
                     display only",
                    )
                    .changed()
                {
                    commands.push(DisplayCommand::SetInPlace(in_place).into());
                }
                if ui.button("Frame all (F)").clicked() {
                    commands.push(CameraCommand::FrameAll.into());
                    ui.close();
                }
                ui.separator();
                trails_ui(ui, session, commands);
                ui.separator();
                ghosts_ui(ui, session, commands);
                ui.separator();
                ui.checkbox(&mut self.graph_editor.shown, "Graph editor (C)")
                    .on_hover_text("The curves of the character edited, under the view");
            });
    }

    /// The list of the joints the camera can follow.
    pub(super) fn follow_joint_ui(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        commands: &mut Vec<Command>,
    ) {
        let (character_index, joint) = session.camera().followed;
        let Some(character) = session.characters().get(character_index) else {
            return;
        };
        let skeleton = &character.clip().skeleton;
        let joint_name = |joint: JointId| skeleton.joint(joint).name.clone();
        let selected = if joint.index() < skeleton.joints().len() {
            format!("{}: {}", character.name, joint_name(joint))
        } else {
            character.name.clone()
        };
        // The list's button keeps its width, however long the names: a long one is cut short
        // with `…` and shown whole on hover.
        let size = egui::vec2(FOLLOW_LIST_WIDTH, ui.spacing().interact_size.y);
        ui.allocate_ui(size, |ui| {
            egui::ComboBox::from_id_salt("followed joint")
                .selected_text(selected.as_str())
                .width(FOLLOW_LIST_WIDTH)
                .truncate()
                .show_ui(ui, |ui| {
                    // Character headings and their joints, as rows: only those in view are laid
                    // out, so a skeleton of 200 000 joints opens the list at once.
                    let rows: Vec<(usize, Option<JointId>)> = session
                        .characters()
                        .iter()
                        .enumerate()
                        .flat_map(|(index, state)| {
                            let skeleton = &state.clip().skeleton;
                            std::iter::once((index, None)).chain(
                                skeleton
                                    .ids()
                                    .filter(|&id| !skeleton.joint(id).is_end_site)
                                    .map(move |id| (index, Some(id))),
                            )
                        })
                        .collect();
                    let row_height = ui.spacing().interact_size.y;
                    egui::ScrollArea::vertical()
                        .max_height(FOLLOW_LIST_HEIGHT)
                        .show_rows(ui, row_height, rows.len(), |ui, visible| {
                            for &(index, joint) in &rows[visible] {
                                let state = &session.characters()[index];
                                let Some(id) = joint else {
                                    ui.label(RichText::new(&state.name).strong());
                                    continue;
                                };
                                let chosen =
                                    (index, id) == (character_index, session.camera().followed.1);
                                let name = &state.clip().skeleton.joint(id).name;
                                if ui.selectable_label(chosen, format!("  {name}")).clicked() {
                                    commands.push(
                                        CameraCommand::SetFollowJoint {
                                            character: index,
                                            joint: id,
                                        }
                                        .into(),
                                    );
                                }
                            }
                        });
                })
                .response
                .on_hover_text(&selected);
        });
    }
}

/// The View menu's trails: shown or not, of which joints, over which frames.
fn trails_ui(ui: &mut Ui, session: &Session, commands: &mut Vec<Command>) {
    use crate::scene::trails::{MAX_TRAIL_FRAMES, TrailJoints};
    let before = session.trail_settings();
    let mut trails = before;
    ui.checkbox(&mut trails.shown, "Trails").on_hover_text(
        "The path of joints through the world around the current frame, fading with \
             time, a tick at each frame (far apart where the joint moves fast)",
    );
    ui.add_enabled_ui(trails.shown, |ui| {
        ui.indent("trail choices", |ui| {
            ui.radio_value(
                &mut trails.joints,
                TrailJoints::HandsAndFeet,
                "Hands and feet",
            );
            ui.radio_value(&mut trails.joints, TrailJoints::Selected, "Selected joint");
            let mut whole = trails.frames_each_side.is_none();
            ui.checkbox(&mut whole, "Whole clip");
            ui.horizontal(|ui| {
                let mut frames = trails.frames_each_side.unwrap_or(30);
                ui.add_enabled(
                    !whole,
                    egui::DragValue::new(&mut frames)
                        .range(1..=MAX_TRAIL_FRAMES)
                        .suffix(" frames"),
                );
                ui.label("each side");
                trails.frames_each_side = (!whole).then_some(frames);
            });
        });
    });
    if trails != before {
        commands.push(DisplayCommand::SetTrails(trails).into());
    }
}

/// The View menu's ghosts: shown or not, around the current frame or over the clip.
fn ghosts_ui(ui: &mut Ui, session: &Session, commands: &mut Vec<Command>) {
    use crate::scene::trails::{GhostSpan, MAX_GHOSTS_EACH_SIDE};
    let before = session.ghost_settings();
    let mut ghosts = before;
    ui.checkbox(&mut ghosts.shown, "Ghosts")
        .on_hover_text("The characters at other frames, see-through and without shadows");
    ui.add_enabled_ui(ghosts.shown, |ui| {
        ui.indent("ghost choices", |ui| {
            let (mut count, mut spacing, mut over_clip) = match ghosts.span {
                GhostSpan::Around { count, spacing } => (count, spacing, false),
                GhostSpan::OverClip { spacing } => (2, spacing, true),
            };
            ui.radio_value(&mut over_clip, false, "Before and after");
            ui.add_enabled_ui(!over_clip, |ui| {
                ui.horizontal(|ui| {
                    ui.add(egui::DragValue::new(&mut count).range(1..=MAX_GHOSTS_EACH_SIDE));
                    ui.label("each side");
                });
            });
            ui.radio_value(&mut over_clip, true, "Over the whole clip");
            ui.horizontal(|ui| {
                ui.label("every");
                ui.add(
                    egui::DragValue::new(&mut spacing)
                        .range(1..=10_000)
                        .suffix(" frames"),
                );
            });
            ghosts.span = if over_clip {
                GhostSpan::OverClip { spacing }
            } else {
                GhostSpan::Around { count, spacing }
            };
        });
    });
    if ghosts != before {
        commands.push(DisplayCommand::SetGhosts(ghosts).into());
    }
}

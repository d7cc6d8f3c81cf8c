//! The viewer's egui interface: a top bar (files, view options), the characters panel, the
//! transport bar with the timeline and a status line, and the windows for errors, warnings,
//! loading and the file dialog. It reads the session and only emits commands and actions.

use std::path::PathBuf;

use egui::{Align, Layout, RichText, Sense, Ui};
use egui_file_dialog::FileDialog;

use crate::edit::{Template, Timing};
use crate::motion::JointId;
use crate::scene::{FigureStyle, UpAxis};
use crate::session::{
    CameraCommand, CharactersCommand, DisplayCommand, EditingCommand, PlaybackCommand,
    SelectionCommand,
};
use crate::session::{Command, Session};
use crate::viewer::input::{self, CameraKey, HeldKeys};
use crate::viewer::shortcuts::{self, ShortcutAction};
use crate::viewer::{handle_overlay, timeline};

/// What the interface asks of the application (things outside the session).
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Load files in the background: replacing the scene (Open) or adding to it (Add).
    Load {
        /// The files.
        paths: Vec<PathBuf>,
        /// Open rather than Add.
        replace: bool,
        /// The user agreed to lose unsaved edits (asked when opening over them).
        discard_edits: bool,
    },
    /// Put a new character from a template on stage.
    Create {
        /// The skeleton to start from.
        template: Template,
        /// Its frames and Frame Time.
        timing: Timing,
        /// Replace the characters on stage rather than add beside them.
        replace: bool,
        /// The user agreed to lose unsaved edits (asked when replacing them).
        discard_edits: bool,
    },
    /// Stop the loading job.
    CancelLoading,
    /// Save a character's document to `path`.
    Save {
        /// Character index.
        character: usize,
        /// Where to write.
        path: PathBuf,
    },
    /// Close the window (the user agreed to lose unsaved edits, or there were none).
    Quit,
}

/// A question the interface is waiting for the user to answer.
#[derive(Clone, Debug, PartialEq)]
pub enum Question {
    /// The window is closing with unsaved edits.
    CloseWithUnsavedEdits,
    /// Files are being opened over unsaved edits.
    OpenOverUnsavedEdits(Vec<PathBuf>),
    /// A new character is replacing unsaved edits.
    CreateOverUnsavedEdits {
        /// The skeleton to start from.
        template: Template,
        /// Its frames and Frame Time.
        timing: Timing,
    },
    /// A save would replace the file the character was read from.
    SaveOverSource {
        /// Character index.
        character: usize,
        /// The source file.
        path: PathBuf,
    },
}

/// What the New character window has chosen so far.
#[derive(Clone, Copy, Debug, PartialEq)]
struct NewCharacterForm {
    template: Template,
    frame_count: usize,
    frames_per_second: f64,
}

impl Default for NewCharacterForm {
    fn default() -> NewCharacterForm {
        let timing = Timing::default();
        NewCharacterForm {
            template: Template::Humanoid,
            frame_count: timing.frame_count,
            frames_per_second: 1.0 / timing.frame_time_secs,
        }
    }
}

/// Figures about the running program that the status line and windows show.
#[derive(Clone, Debug, Default)]
pub struct FrameInfo {
    /// Frames drawn per second, recently.
    pub render_fps: f32,
    /// The loading job: fraction read and the files' names.
    pub loading: Option<(f32, String)>,
    /// The device drawing the window.
    pub device_name: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum DialogPurpose {
    Open,
    Add,
}

/// The interface's own state (what is open, what is held), not the session's.
pub struct Interface {
    dialog: FileDialog,
    dialog_purpose: DialogPurpose,
    /// An error to show until dismissed: its title and message.
    pub error: Option<(String, String)>,
    /// A question waiting for an answer.
    pub question: Option<Question>,
    save_dialog: FileDialog,
    save_dialog_character: usize,
    /// Characters whose source file the user agreed to save over.
    pub confirmed_overwrites: Vec<PathBuf>,
    /// Whether the editor panel is open.
    pub show_editor_panel: bool,
    warnings_of: Option<usize>,
    show_controls: bool,
    /// Whether the characters panel is open.
    pub show_characters_panel: bool,
    /// Its width in points, as the user left it.
    pub characters_panel_width: f32,
    /// Arrow keys held now.
    pub held_keys: HeldKeys,
    /// The New character window's choices, while it is open.
    new_character: Option<NewCharacterForm>,
    /// A drag on the rotation handle going on.
    handle_drag: Option<handle_overlay::ActiveDrag>,
}

/// Height of the Follow list in points; longer lists scroll.
const FOLLOW_LIST_HEIGHT: f32 = 360.0;

fn file_dialog(initial_directory: Option<PathBuf>) -> FileDialog {
    let dialog = FileDialog::new()
        .add_file_filter_extensions("BVH motion capture", vec!["bvh", "BVH", "Bvh"])
        .default_file_filter("BVH motion capture")
        .default_size([720.0, 460.0]);
    match initial_directory {
        Some(directory) if directory.is_dir() => dialog.initial_directory(directory),
        _ => dialog,
    }
}

impl Interface {
    /// The interface, with the file dialog starting in `initial_directory` and the
    /// characters panel as it was left.
    pub fn new(
        initial_directory: Option<PathBuf>,
        show_characters_panel: bool,
        characters_panel_width: f32,
    ) -> Interface {
        Interface {
            characters_panel_width,
            dialog: file_dialog(initial_directory),
            dialog_purpose: DialogPurpose::Open,
            error: None,
            question: None,
            save_dialog: FileDialog::new()
                .add_save_extension("BVH motion capture", "bvh")
                .default_save_extension("BVH motion capture")
                .default_size([720.0, 460.0]),
            save_dialog_character: 0,
            confirmed_overwrites: Vec::new(),
            show_editor_panel: true,
            warnings_of: None,
            show_controls: false,
            show_characters_panel,
            held_keys: HeldKeys::default(),
            handle_drag: None,
            new_character: None,
        }
    }

    /// Draws the interface for `session`, collecting what the user asked for. Returns the
    /// rectangle (in points) left for the 3D view.
    pub fn show(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        info: &FrameInfo,
        recent_files: &[PathBuf],
        commands: &mut Vec<Command>,
        actions: &mut Vec<Action>,
    ) -> egui::Rect {
        self.keyboard(ui, session, commands, actions);
        self.top_bar(ui, session, recent_files, actions, commands);
        self.transport(ui, session, info, commands);
        if self.show_characters_panel {
            self.characters_panel(ui, session, commands);
        }
        if self.show_editor_panel {
            egui::Panel::right("editor")
                .resizable(true)
                .default_size(390.0)
                .show(ui, |ui| {
                    ui.heading("Edit");
                    crate::viewer::editor_panel::show(ui, session, commands);
                });
        }
        let viewport = egui::CentralPanel::no_frame()
            .show(ui, |ui| self.viewport(ui, session, commands))
            .inner;
        self.windows(ui, session, info, actions);
        self.new_character_window(ui, actions);
        self.question_window(ui, session, actions);
        self.dropped_files(ui, actions);
        viewport
    }

    /// Shows `message` under `title` until dismissed.
    pub fn show_error(&mut self, title: &str, message: String) {
        self.error = Some((title.to_owned(), message));
    }

    /// Saves the active character to its file, asking first when that is its source.
    fn save(&mut self, session: &Session, actions: &mut Vec<Action>) {
        let Some(character) = session.active_character() else {
            return;
        };
        match &session.characters()[character].path {
            Some(path) if self.confirmed_overwrites.contains(path) => actions.push(Action::Save {
                character,
                path: path.clone(),
            }),
            Some(path) => {
                self.question = Some(Question::SaveOverSource {
                    character,
                    path: path.clone(),
                })
            }
            None => self.save_as(session),
        }
    }

    /// Asks where to save the active character.
    fn save_as(&mut self, session: &Session) {
        if let Some(character) = session.active_character() {
            self.save_dialog_character = character;
            self.save_dialog.save_file();
        }
    }

    /// The New character window: a template, the frame count and rate, and whether the new
    /// character replaces the scene or joins it.
    fn new_character_window(&mut self, ui: &mut Ui, actions: &mut Vec<Action>) {
        let Some(mut form) = self.new_character else {
            return;
        };
        let mut open = true;
        let mut chosen = None;
        egui::Window::new("New character")
            .collapsible(false)
            .resizable(false)
            .anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0])
            .open(&mut open)
            .show(ui.ctx(), |ui| {
                egui::Grid::new("new character")
                    .num_columns(2)
                    .show(ui, |ui| {
                        ui.label("Start from");
                        ui.horizontal(|ui| {
                            for template in Template::ALL {
                                let text = match template {
                                    Template::Root => "a root joint",
                                    Template::Humanoid => "a humanoid",
                                    Template::Chain => "a chain",
                                };
                                ui.selectable_value(&mut form.template, template, text);
                            }
                        });
                        ui.end_row();
                        ui.label("Frames");
                        ui.add(egui::DragValue::new(&mut form.frame_count).range(1..=1_000_000));
                        ui.end_row();
                        ui.label("Frame rate");
                        ui.add(
                            egui::DragValue::new(&mut form.frames_per_second)
                                .range(0.1..=10_000.0)
                                .max_decimals(3)
                                .suffix(" fps"),
                        );
                        ui.end_row();
                    });
                ui.weak(format!(
                    "{:.2} s, keys held until the next key (falloff: Hold)",
                    form.frame_count as f64 / form.frames_per_second
                ));
                ui.horizontal(|ui| {
                    if ui
                        .button("Create")
                        .on_hover_text("Replace the scene with the new character")
                        .clicked()
                    {
                        chosen = Some(true);
                    }
                    if ui
                        .button("Add beside")
                        .on_hover_text("Put the new character beside the ones on stage")
                        .clicked()
                    {
                        chosen = Some(false);
                    }
                });
            });
        self.new_character = (open && chosen.is_none()).then_some(form);
        if let Some(replace) = chosen {
            actions.push(Action::Create {
                template: form.template,
                timing: Timing {
                    frame_count: form.frame_count.max(1),
                    frame_time_secs: 1.0 / form.frames_per_second.max(0.1),
                },
                replace,
                discard_edits: false,
            });
        }
    }

    fn question_window(&mut self, ui: &mut Ui, session: &Session, actions: &mut Vec<Action>) {
        let Some(question) = self.question.clone() else {
            return;
        };
        let ctx = ui.ctx().clone();
        let unsaved: Vec<&str> = session
            .characters()
            .iter()
            .filter(|character| character.document.is_dirty())
            .map(|character| character.name.as_str())
            .collect();
        let mut answered = false;
        egui::Window::new("Unsaved edits")
            .collapsible(false)
            .resizable(false)
            .anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0])
            .show(&ctx, |ui| match &question {
                Question::CloseWithUnsavedEdits
                | Question::OpenOverUnsavedEdits(_)
                | Question::CreateOverUnsavedEdits { .. } => {
                    ui.label(format!("Unsaved edits in {}.", unsaved.join(", ")));
                    let unnamed = session
                        .characters()
                        .iter()
                        .any(|character| character.document.is_dirty() && character.path.is_none());
                    ui.horizontal(|ui| {
                        let save = ui
                            .add_enabled(!unnamed, egui::Button::new("Save and go on"))
                            .on_disabled_hover_text("A character has no file yet: use Save As");
                        if save.clicked() {
                            for (character, state) in session.characters().iter().enumerate() {
                                if let (true, Some(path)) = (state.document.is_dirty(), &state.path)
                                {
                                    actions.push(Action::Save {
                                        character,
                                        path: path.clone(),
                                    });
                                }
                            }
                            actions.push(self.go_on(&question));
                            answered = true;
                        }
                        if ui.button("Discard edits").clicked() {
                            actions.push(self.go_on(&question));
                            answered = true;
                        }
                        if ui.button("Cancel").clicked() {
                            answered = true;
                        }
                    });
                }
                Question::SaveOverSource { character, path } => {
                    ui.label(format!(
                        "Save over {}? The file will be replaced by the edited motion.",
                        path.display()
                    ));
                    ui.horizontal(|ui| {
                        if ui.button("Save over it").clicked() {
                            self.confirmed_overwrites.push(path.clone());
                            actions.push(Action::Save {
                                character: *character,
                                path: path.clone(),
                            });
                            answered = true;
                        }
                        if ui.button("Cancel").clicked() {
                            answered = true;
                        }
                    });
                }
            });
        if answered {
            self.question = None;
        }
    }

    /// What to do once unsaved edits are saved or given up.
    fn go_on(&self, question: &Question) -> Action {
        match question {
            Question::CreateOverUnsavedEdits { template, timing } => Action::Create {
                template: *template,
                timing: *timing,
                replace: true,
                discard_edits: true,
            },
            Question::OpenOverUnsavedEdits(paths) => Action::Load {
                paths: paths.clone(),
                replace: true,
                discard_edits: true,
            },
            _ => Action::Quit,
        }
    }

    /// Carries out a document shortcut (undo, redo, save, save as, key).
    fn document_shortcut(
        &mut self,
        action: ShortcutAction,
        session: &Session,
        commands: &mut Vec<Command>,
        actions: &mut Vec<Action>,
    ) {
        match action {
            ShortcutAction::Undo => commands.push(EditingCommand::Undo.into()),
            ShortcutAction::Redo => commands.push(EditingCommand::Redo.into()),
            ShortcutAction::Save => self.save(session, actions),
            ShortcutAction::SaveAs => self.save_as(session),
            ShortcutAction::KeyChanges => {
                let has_tweaks = session
                    .tweaks()
                    .is_some_and(|tweaks| !tweaks.values.is_empty());
                if has_tweaks {
                    commands.push(EditingCommand::KeyTweaks.into());
                } else if let Some((character, joint)) = session.selected() {
                    commands.push(EditingCommand::KeyJoint { character, joint }.into());
                }
            }
            // The view's shortcuts go through `input::shortcut` and the held keys.
            _ => {}
        }
    }

    /// Shortcuts, taken out of egui's input so widgets do not also act on them.
    fn keyboard(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        commands: &mut Vec<Command>,
        actions: &mut Vec<Action>,
    ) {
        let typing_text = ui.ctx().egui_wants_keyboard_input();
        if !typing_text {
            // In the table's order, so that Ctrl+Shift+Z is not taken for Ctrl+Z.
            let pressed: Vec<ShortcutAction> = ui.input_mut(|input| {
                let mut pressed = Vec::new();
                for shortcut in shortcuts::SHORTCUTS {
                    if shortcut.action.acts_on_document()
                        && input.consume_key(shortcut.modifiers, shortcut.key)
                        && !pressed.contains(&shortcut.action)
                    {
                        pressed.push(shortcut.action);
                    }
                }
                pressed
            });
            for action in pressed {
                self.document_shortcut(action, session, commands, actions);
            }
        }
        // The file dialog and text fields have the keyboard while they are open.
        let typing = typing_text
            || matches!(self.dialog.state(), egui_file_dialog::DialogState::Open)
            || matches!(
                self.save_dialog.state(),
                egui_file_dialog::DialogState::Open
            );
        let speed = session.clock().speed();
        let error_shown = self.error.is_some();
        let mut dismiss_error = false;
        let held_keys = &mut self.held_keys;
        ui.input_mut(|input| {
            if !input.focused {
                held_keys.release_all();
            }
            let time = input.time;
            input.events.retain(|event| {
                let egui::Event::Key {
                    key,
                    pressed,
                    repeat,
                    modifiers,
                    ..
                } = event
                else {
                    return true;
                };
                if typing || modifiers.ctrl || modifiers.alt || modifiers.command {
                    return true;
                }
                // Escape or Enter dismisses the error message.
                if *pressed && matches!(key, egui::Key::Escape | egui::Key::Enter) && error_shown {
                    dismiss_error = true;
                    return false;
                }
                if let Some(camera_key) = CameraKey::from_key(*key) {
                    commands.extend(held_keys.key_event(camera_key, *pressed, time));
                    return false;
                }
                if *pressed
                    && !*repeat
                    && let Some(command) = input::shortcut(*key, speed)
                {
                    commands.push(command);
                    return false;
                }
                // Releases of shortcut keys go too, so no widget sees half a key press.
                input::shortcut(*key, speed).is_none()
            });
            commands.extend(held_keys.tick(time));
        });
        if dismiss_error {
            self.error = None;
        }
    }

    fn top_bar(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        recent_files: &[PathBuf],
        actions: &mut Vec<Action>,
        commands: &mut Vec<Command>,
    ) {
        egui::Panel::top("top bar").show(ui, |ui| {
            ui.horizontal(|ui| {
                if ui
                    .button("Choose file…")
                    .on_hover_text("Open a BVH file, replacing the scene")
                    .clicked()
                {
                    self.dialog_purpose = DialogPurpose::Open;
                    self.dialog.pick_file();
                }
                if ui
                    .button("Add file…")
                    .on_hover_text("Add a BVH file as another character")
                    .clicked()
                {
                    self.dialog_purpose = DialogPurpose::Add;
                    self.dialog.pick_file();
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
                            actions.push(Action::Load {
                                paths: vec![file.clone()],
                                replace: true,
                                discard_edits: false,
                            });
                            ui.close();
                        }
                    }
                });
                let dirty = session
                    .active_character()
                    .is_some_and(|character| session.characters()[character].document.is_dirty());
                if ui
                    .add_enabled(dirty, egui::Button::new("Save"))
                    .on_hover_text("Save the active character (Ctrl+S)")
                    .clicked()
                {
                    self.save(session, actions);
                }
                if ui
                    .add_enabled(
                        session.active_character().is_some(),
                        egui::Button::new("Save as…"),
                    )
                    .on_hover_text("Save the active character to a new file (Ctrl+Shift+S)")
                    .clicked()
                {
                    self.save_as(session);
                }
                ui.separator();
                self.view_menu(ui, session, commands);
                ui.toggle_value(&mut self.show_characters_panel, "Characters");
                ui.toggle_value(&mut self.show_editor_panel, "Edit");
                if ui.button("Reset view").clicked() {
                    commands.push(Command::Camera(CameraCommand::ResetView));
                }
                let mut follow = session.camera().follow;
                if ui
                    .checkbox(&mut follow, "Follow")
                    .on_hover_text("Keep the followed joint as the centre of rotation")
                    .changed()
                {
                    commands.push(Command::Camera(CameraCommand::SetFollow(follow)));
                }
                self.follow_joint(ui, session, commands);
                ui.with_layout(Layout::right_to_left(Align::Center), |ui| {
                    ui.toggle_value(&mut self.show_controls, "Controls");
                });
            });
        });
    }

    fn view_menu(&mut self, ui: &mut Ui, session: &Session, commands: &mut Vec<Command>) {
        ui.menu_button("View", |ui| {
            let draw = session.draw();
            let mut figure = draw.figure;
            ui.radio_value(&mut figure, FigureStyle::Boxes, "Limb boxes");
            ui.radio_value(&mut figure, FigureStyle::Stick, "Stick figure");
            if figure != draw.figure {
                commands.push(Command::Display(DisplayCommand::SetFigure(figure)));
            }
            ui.separator();
            let mut joints = draw.joints;
            if ui.checkbox(&mut joints, "Joints").changed() {
                commands.push(Command::Display(DisplayCommand::SetShowJoints(joints)));
            }
            let mut end_sites = draw.end_sites;
            if ui.checkbox(&mut end_sites, "End Sites").changed() {
                commands.push(Command::Display(DisplayCommand::SetShowEndSites(end_sites)));
            }
            let mut axes = draw.axes;
            if ui.checkbox(&mut axes, "Joint axes").changed() {
                commands.push(Command::Display(DisplayCommand::SetShowAxes(axes)));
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
                commands.push(Command::Display(DisplayCommand::SetUpOverride(up_override)));
            }
            if ui.button("Frame all (F)").clicked() {
                commands.push(Command::Camera(CameraCommand::FrameAll));
            }
        });
    }

    fn follow_joint(&mut self, ui: &mut Ui, session: &Session, commands: &mut Vec<Command>) {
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
        egui::ComboBox::from_id_salt("followed joint")
            .selected_text(selected)
            .width(180.0)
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
                                commands.push(Command::Camera(CameraCommand::SetFollowJoint {
                                    character: index,
                                    joint: id,
                                }));
                            }
                        }
                    });
            });
    }

    fn transport(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        info: &FrameInfo,
        commands: &mut Vec<Command>,
    ) {
        egui::Panel::bottom("transport").show(ui, |ui| {
            ui.add_space(4.0);
            let clock = &session.clock();
            ui.horizontal(|ui| {
                if ui.button("⏮").on_hover_text("First frame (Home)").clicked() {
                    commands.push(Command::Playback(PlaybackCommand::JumpToStart));
                }
                if ui
                    .button("◀|")
                    .on_hover_text("One frame back (,)")
                    .clicked()
                {
                    commands.push(Command::Playback(PlaybackCommand::StepFrames(-1)));
                }
                let play_label = if clock.is_playing() {
                    "⏸ Pause"
                } else {
                    "▶ Play"
                };
                if ui
                    .add(egui::Button::new(play_label).min_size(egui::vec2(72.0, 0.0)))
                    .on_hover_text("Play or pause (Space)")
                    .clicked()
                {
                    commands.push(Command::Playback(PlaybackCommand::TogglePlaying));
                }
                if ui
                    .button("|▶")
                    .on_hover_text("One frame forward (.)")
                    .clicked()
                {
                    commands.push(Command::Playback(PlaybackCommand::StepFrames(1)));
                }
                if ui.button("⏭").on_hover_text("Last frame (End)").clicked() {
                    commands.push(Command::Playback(PlaybackCommand::JumpToEnd));
                }
                let mut looping = clock.is_looping();
                if ui.toggle_value(&mut looping, "🔁 Loop").changed() {
                    commands.push(Command::Playback(PlaybackCommand::SetLooping(looping)));
                }
                ui.separator();
                ui.label("Speed");
                if ui.small_button("−").on_hover_text("Slower ([)").clicked() {
                    commands.push(Command::Playback(PlaybackCommand::SetSpeed(input::slower(
                        clock.speed(),
                    ))));
                }
                let mut speed = clock.speed();
                let slider = egui::Slider::new(&mut speed, 0.1..=4.0)
                    .logarithmic(true)
                    .max_decimals(2)
                    .suffix("×");
                if ui.add(slider).changed() {
                    commands.push(Command::Playback(PlaybackCommand::SetSpeed(speed)));
                }
                if ui.small_button("+").on_hover_text("Faster (])").clicked() {
                    commands.push(Command::Playback(PlaybackCommand::SetSpeed(input::faster(
                        clock.speed(),
                    ))));
                }
                if ui.small_button("1×").clicked() {
                    commands.push(Command::Playback(PlaybackCommand::SetSpeed(1.0)));
                }
            });
            let markers = key_markers(session);
            timeline::show(ui, clock.frame(), clock.frame_count(), &markers, commands);
            ui.horizontal(|ui| {
                ui.label(status_line(session, info));
            });
        });
    }

    fn characters_panel(&mut self, ui: &mut Ui, session: &Session, commands: &mut Vec<Command>) {
        let panel = egui::Panel::left("characters")
            .resizable(true)
            .default_size(self.characters_panel_width)
            .show(ui, |ui| {
                ui.heading("Characters");
                if session.characters().is_empty() {
                    ui.weak("Nothing on stage. Choose or drop a BVH file.");
                }
                egui::ScrollArea::vertical().show(ui, |ui| {
                    for (index, character) in session.characters().iter().enumerate() {
                        ui.push_id(index, |ui| {
                            ui.horizontal(|ui| {
                                let mut visible = character.visible;
                                if ui
                                    .checkbox(&mut visible, "")
                                    .on_hover_text("Show or hide")
                                    .changed()
                                {
                                    commands.push(Command::Characters(
                                        CharactersCommand::SetVisible(index, visible),
                                    ));
                                }
                                let color = character.color;
                                let mut rgba = egui::Rgba::from_rgb(color.x, color.y, color.z);
                                if egui::color_picker::color_edit_button_rgba(
                                    ui,
                                    &mut rgba,
                                    egui::color_picker::Alpha::Opaque,
                                )
                                .changed()
                                {
                                    commands.push(Command::Characters(
                                        CharactersCommand::SetColor(
                                            index,
                                            glam::Vec4::new(rgba.r(), rgba.g(), rgba.b(), 1.0),
                                        ),
                                    ));
                                }
                                let label = ui.label(RichText::new(&character.name).strong());
                                if let Some(path) = &character.path {
                                    label.on_hover_text(path.display().to_string());
                                }
                            });
                            ui.horizontal(|ui| {
                                ui.label("Offset");
                                let mut offset = character.side_offset;
                                let height = character.height.max(f32::MIN_POSITIVE);
                                let drag = egui::DragValue::new(&mut offset)
                                    .speed(height * 0.01)
                                    .range(-10.0 * height..=10.0 * height)
                                    .max_decimals(2);
                                if ui
                                    .add(drag)
                                    .on_hover_text("Sideways shift, in the file's units")
                                    .changed()
                                {
                                    commands.push(Command::Characters(
                                        CharactersCommand::SetSideOffset(index, offset),
                                    ));
                                }
                                if !character.warnings.is_empty()
                                    && ui
                                        .button(format!("⚠ {}", character.warnings.len()))
                                        .on_hover_text("Show the reader's warnings")
                                        .clicked()
                                {
                                    self.warnings_of = Some(index);
                                }
                                if ui.button("Remove").clicked() {
                                    commands.push(Command::Characters(
                                        CharactersCommand::RemoveCharacter(index),
                                    ));
                                }
                            });
                            let motion = &character.clip().motion;
                            ui.weak(format!(
                                "{} joints · {} frames · {:.0} fps",
                                character
                                    .clip()
                                    .skeleton
                                    .joints()
                                    .iter()
                                    .filter(|joint| !joint.is_end_site)
                                    .count(),
                                motion.frame_count(),
                                1.0 / motion.frame_time_secs()
                            ));
                            ui.weak(character.up_description(session.up_override()));
                            ui.separator();
                        });
                    }
                });
            });
        self.characters_panel_width = panel.response.rect.width();
    }

    /// The 3D view's area: mouse orbit, pan and zoom.
    fn viewport(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        commands: &mut Vec<Command>,
    ) -> egui::Rect {
        let rect = ui.max_rect();
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        let on_handle = handle_overlay::interact(
            ui,
            rect,
            &response,
            session,
            &mut self.handle_drag,
            commands,
        );
        // A click (not a drag, nor on a handle) picks the limb under it, or clears the
        // selection.
        if response.clicked_by(egui::PointerButton::Primary)
            && !on_handle
            && let Some(pointer) = response.interact_pointer_pos()
            && rect.width() > 0.0
            && rect.height() > 0.0
        {
            commands.push(Command::Selection(SelectionCommand::PickAt {
                x: (pointer.x - rect.left()) / rect.width() * 2.0 - 1.0,
                y: (pointer.y - rect.top()) / rect.height() * 2.0 - 1.0,
            }));
        }
        let delta = response.drag_delta();
        if response.dragged_by(egui::PointerButton::Primary)
            && self.handle_drag.is_none()
            && delta != egui::Vec2::ZERO
        {
            commands.push(input::drag_orbit(delta.x, delta.y));
        }
        if (response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle))
            && delta != egui::Vec2::ZERO
        {
            commands.push(input::drag_pan(
                delta.x,
                delta.y,
                rect.height(),
                session.camera().orbit.vertical_fov_degrees,
            ));
        }
        if response.hovered() {
            let scroll = ui.input(|input| input.smooth_scroll_delta.y);
            commands.extend(input::wheel_zoom(scroll));
        }
        if session.characters().is_empty() {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "Choose a BVH file, or drop one here",
                egui::FontId::proportional(18.0),
                ui.visuals().strong_text_color(),
            );
        }
        rect
    }

    fn windows(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        info: &FrameInfo,
        actions: &mut Vec<Action>,
    ) {
        let ctx = ui.ctx().clone();
        if let Some((title, error)) = self.error.clone() {
            let mut open = true;
            egui::Window::new(title)
                .collapsible(false)
                .resizable(true)
                .default_width(560.0)
                .anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0])
                .open(&mut open)
                .show(&ctx, |ui| {
                    ui.label(RichText::new(&error).monospace());
                    if ui.button("OK").clicked() {
                        self.error = None;
                    }
                });
            if !open {
                self.error = None;
            }
        }
        if let Some(index) = self.warnings_of {
            let mut open = true;
            if let Some(character) = session.characters().get(index) {
                egui::Window::new(format!("Warnings: {}", character.name))
                    .open(&mut open)
                    .default_size([560.0, 260.0])
                    .show(&ctx, |ui| {
                        egui::ScrollArea::vertical().show(ui, |ui| {
                            for warning in &character.warnings {
                                ui.label(RichText::new(warning).monospace());
                            }
                        });
                    });
            } else {
                open = false;
            }
            if !open {
                self.warnings_of = None;
            }
        }
        if let Some((fraction, names)) = &info.loading {
            egui::Window::new("Loading")
                .collapsible(false)
                .resizable(false)
                .anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0])
                .show(&ctx, |ui| {
                    ui.label(names);
                    ui.add(
                        egui::ProgressBar::new(*fraction)
                            .show_percentage()
                            .desired_width(280.0),
                    );
                    if ui.button("Cancel").clicked() {
                        actions.push(Action::CancelLoading);
                    }
                });
        }
        if self.show_controls {
            egui::Window::new("Controls")
                .open(&mut self.show_controls)
                .show(&ctx, |ui| {
                    egui::Grid::new("controls").striped(true).show(ui, |ui| {
                        for row in shortcuts::control_rows() {
                            ui.label(RichText::new(row.control).strong());
                            ui.label(row.help);
                            ui.end_row();
                        }
                    });
                    ui.weak(format!("Drawing on {}", info.device_name));
                });
        }
        self.dialog.update(&ctx);
        if let Some(path) = self.dialog.take_picked() {
            actions.push(Action::Load {
                paths: vec![path],
                replace: self.dialog_purpose == DialogPurpose::Open,
                discard_edits: false,
            });
        }
        self.save_dialog.update(&ctx);
        if let Some(path) = self.save_dialog.take_picked() {
            actions.push(Action::Save {
                character: self.save_dialog_character,
                path,
            });
        }
    }

    fn dropped_files(&mut self, ui: &mut Ui, actions: &mut Vec<Action>) {
        let (hovering, dropped, shift) = ui.input(|input| {
            (
                !input.raw.hovered_files.is_empty(),
                input
                    .raw
                    .dropped_files
                    .iter()
                    .map(|file| file.path().to_owned())
                    .filter(|path| !path.as_os_str().is_empty())
                    .collect::<Vec<_>>(),
                input.modifiers.shift,
            )
        });
        if hovering {
            let rect = ui.ctx().content_rect();
            let painter = ui.ctx().layer_painter(egui::LayerId::new(
                egui::Order::Foreground,
                egui::Id::new("drop hint"),
            ));
            painter.rect_filled(rect, 0.0, egui::Color32::from_black_alpha(150));
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "Drop to open · hold Shift to add",
                egui::FontId::proportional(22.0),
                egui::Color32::WHITE,
            );
        }
        if !dropped.is_empty() {
            actions.push(Action::Load {
                paths: dropped,
                replace: !shift,
                discard_edits: false,
            });
        }
    }
}

/// The active character's keys on the timeline (in the timeline's frames): the selected
/// joint's bright, the others' dim.
pub fn key_markers(session: &Session) -> timeline::KeyTrack {
    let Some(character) = session.active_character() else {
        return timeline::KeyTrack::default();
    };
    let state = &session.characters()[character];
    let scale = state.clip().motion.frame_time_secs() / session.frame_time_secs();
    let marker = |key_frame: usize, selected: bool| timeline::KeyMarker {
        frame: (key_frame as f64 * scale).round() as usize,
        key_frame,
        selected,
    };
    let selected_joint = session
        .draw()
        .selected
        .filter(|(index, _)| *index == character)
        .map(|(_, joint)| joint);
    let mut selected_frames = std::collections::BTreeSet::new();
    if let Some(joint) = selected_joint {
        for (_, keys) in state.document.keys_of_joint(joint) {
            selected_frames.extend(keys.keys().iter().map(|key| key.frame));
        }
    }
    let mut markers: Vec<timeline::KeyMarker> = state
        .document
        .keyed_frames()
        .into_iter()
        .filter(|frame| !selected_frames.contains(frame))
        .map(|frame| marker(frame, false))
        .collect();
    markers.extend(selected_frames.into_iter().map(|frame| marker(frame, true)));
    timeline::KeyTrack {
        markers,
        character,
        selected_joint,
        key_frames_per_frame: if scale > 0.0 { 1.0 / scale } else { 1.0 },
        dragging: session
            .key_drag()
            .is_some_and(|drag| drag.character == character),
    }
}

/// `walk.bvh · frame 12 / 360 · 0.20 s / 6.00 s · 60 fps data · 58 fps render · 1×`.
pub fn status_line(session: &Session, info: &FrameInfo) -> String {
    let clock = &session.clock();
    let names: Vec<&str> = session
        .characters()
        .iter()
        .map(|character| character.name.as_str())
        .collect();
    let names = if names.is_empty() {
        "no file".to_owned()
    } else {
        names.join(", ")
    };
    format!(
        "{names} · frame {} / {} · {:.2} s / {:.2} s · {:.0} fps data · {:.0} fps render · {}×",
        clock.frame(),
        clock.frame_count(),
        clock.time_secs(),
        clock.duration_secs(),
        1.0 / clock.frame_time_secs(),
        info.render_fps,
        (clock.speed() * 100.0).round() / 100.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::demo_clip;
    use crate::session::NewCharacter;

    #[derive(Debug)]
    struct DroppedPath(PathBuf);

    impl egui::DroppedFile for DroppedPath {
        fn path(&self) -> &std::path::Path {
            &self.0
        }

        fn bytes(&self) -> Result<Vec<u8>, String> {
            std::fs::read(&self.0).map_err(|error| error.to_string())
        }
    }

    fn demo_session() -> Session {
        Session::new(
            vec![NewCharacter {
                name: "demo".to_owned(),
                path: None,
                clip: demo_clip(),
                source: None,
                warnings: Vec::new(),
            }],
            1.5,
        )
    }

    /// One pass of the interface over `input` on a 1200 x 800 screen.
    fn run(input: egui::RawInput) -> (Vec<Command>, Vec<Action>, egui::Rect) {
        let context = egui::Context::default();
        let session = demo_session();
        let mut interface = Interface::new(None, true, 230.0);
        let mut commands = Vec::new();
        let mut actions = Vec::new();
        let mut viewport = egui::Rect::NOTHING;
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(1200.0, 800.0),
            )),
            focused: true,
            ..input
        };
        let mut output = context.run_ui(input, |ui| {
            viewport = interface.show(
                ui,
                &session,
                &FrameInfo::default(),
                &[],
                &mut commands,
                &mut actions,
            );
        });
        // No renderer takes the textures here.
        output.textures_delta.clear();
        (commands, actions, viewport)
    }

    /// A character whose skeleton is a chain `depth` joints deep, one frame.
    fn chain_character(depth: usize) -> NewCharacter {
        use crate::motion::{Channel, Clip, Joint, Motion, Skeleton};
        let joints = (0..depth)
            .map(|level| Joint {
                name: format!("J{level}"),
                parent: (level > 0).then(|| JointId(level as u32 - 1)),
                offset: glam::Vec3::Y,
                channels: vec![Channel::RotationZ],
                is_end_site: false,
            })
            .collect();
        let skeleton = Skeleton::new(joints).expect("a valid chain");
        let motion = Motion::new(0.1, depth, vec![0.0; depth]).expect("one frame");
        NewCharacter {
            name: "chain".to_owned(),
            path: None,
            clip: Clip::new(skeleton, motion).expect("a clip"),
            source: None,
            warnings: Vec::new(),
        }
    }

    #[test]
    fn a_skeleton_fifty_thousand_deep_draws_a_few_rows_of_its_tree() {
        let session = Session::new(vec![chain_character(50_000)], 1.5);
        let context = egui::Context::default();
        let mut interface = Interface::new(None, true, 230.0);
        for _ in 0..3 {
            let input = egui::RawInput {
                screen_rect: Some(egui::Rect::from_min_size(
                    egui::Pos2::ZERO,
                    egui::vec2(1200.0, 800.0),
                )),
                ..Default::default()
            };
            let mut output = context.run_ui(input, |ui| {
                interface.show(
                    ui,
                    &session,
                    &FrameInfo::default(),
                    &[],
                    &mut Vec::new(),
                    &mut Vec::new(),
                );
            });
            output.textures_delta.clear();
            // The whole interface is a few hundred shapes: the tree lays out only the rows in
            // view, and branches past the default depth start closed.
            assert!(
                output.shapes.len() < 2_000,
                "{} shapes",
                output.shapes.len()
            );
        }
    }

    fn key(key: egui::Key, pressed: bool) -> egui::Event {
        egui::Event::Key {
            key,
            physical_key: None,
            pressed,
            repeat: false,
            modifiers: egui::Modifiers::NONE,
        }
    }

    #[test]
    fn every_shortcut_in_the_table_does_something() {
        for shortcut in shortcuts::SHORTCUTS {
            let context = egui::Context::default();
            let mut session = demo_session();
            session.apply(crate::session::SelectionCommand::SelectJoint(Some((
                0,
                JointId::ROOT,
            ))));
            let mut interface = Interface::new(None, true, 230.0);
            let mut commands = Vec::new();
            let mut actions = Vec::new();
            let event = egui::Event::Key {
                key: shortcut.key,
                physical_key: None,
                pressed: true,
                repeat: false,
                modifiers: shortcut.modifiers,
            };
            let input = egui::RawInput {
                screen_rect: Some(egui::Rect::from_min_size(
                    egui::Pos2::ZERO,
                    egui::vec2(1200.0, 800.0),
                )),
                focused: true,
                events: vec![egui::Event::ModifiersChanged(shortcut.modifiers), event],
                ..Default::default()
            };
            let mut output = context.run_ui(input, |ui| {
                interface.show(
                    ui,
                    &session,
                    &FrameInfo::default(),
                    &[],
                    &mut commands,
                    &mut actions,
                );
            });
            output.textures_delta.clear();
            // Save and Save as ask where to write the demo, which has no file yet.
            let asked_where = matches!(
                interface.save_dialog.state(),
                egui_file_dialog::DialogState::Open
            );
            assert!(
                !commands.is_empty() || !actions.is_empty() || asked_where,
                "{shortcut:?} did nothing"
            );
        }
    }

    #[test]
    fn dropped_files_open_and_with_shift_are_added() {
        let file = PathBuf::from("/clips/walk.bvh");
        let dropped: egui::DroppedFileHandle = std::sync::Arc::new(DroppedPath(file.clone()));
        let (_, actions, _) = run(egui::RawInput {
            dropped_files: vec![dropped.clone()],
            ..Default::default()
        });
        assert_eq!(
            actions,
            vec![Action::Load {
                paths: vec![file.clone()],
                replace: true,
                discard_edits: false
            }]
        );
        let (_, actions, _) = run(egui::RawInput {
            dropped_files: vec![dropped],
            events: vec![egui::Event::ModifiersChanged(egui::Modifiers::SHIFT)],
            ..Default::default()
        });
        assert_eq!(
            actions,
            vec![Action::Load {
                paths: vec![file],
                replace: false,
                discard_edits: false
            }]
        );
    }

    #[test]
    fn keys_become_commands_and_the_view_is_what_the_panels_leave() {
        let (commands, actions, viewport) = run(egui::RawInput {
            events: vec![
                key(egui::Key::Space, true),
                key(egui::Key::Space, false),
                key(egui::Key::ArrowRight, true),
                key(egui::Key::ArrowRight, false),
                key(egui::Key::Period, true),
            ],
            ..Default::default()
        });
        assert!(actions.is_empty());
        assert_eq!(
            commands[0],
            Command::Playback(PlaybackCommand::TogglePlaying)
        );
        assert!(matches!(
            commands[1],
            Command::Camera(CameraCommand::Orbit { azimuth_degrees, .. }) if azimuth_degrees < 0.0
        ));
        assert_eq!(
            commands[2],
            Command::Playback(PlaybackCommand::StepFrames(1))
        );
        assert_eq!(commands.len(), 3);
        // The characters panel on the left, the editor on the right, the bars above and below.
        assert!(
            viewport.left() >= 200.0 && viewport.top() > 10.0 && viewport.bottom() < 800.0,
            "{viewport:?}"
        );
        assert!(
            viewport.right() < 1000.0 && viewport.right() > 600.0,
            "{viewport:?}"
        );
    }

    #[test]
    fn the_status_line_names_the_file_frame_time_and_rates() {
        let mut session = Session::new(
            vec![NewCharacter {
                name: "walk.bvh".to_owned(),
                path: None,
                clip: demo_clip(),
                source: None,
                warnings: Vec::new(),
            }],
            1.0,
        );
        session.apply(PlaybackCommand::SeekFrame(12));
        let info = FrameInfo {
            render_fps: 58.4,
            ..FrameInfo::default()
        };
        assert_eq!(
            status_line(&session, &info),
            "walk.bvh · frame 12 / 360 · 0.20 s / 6.00 s · 60 fps data · 58 fps render · 1×"
        );
    }
}

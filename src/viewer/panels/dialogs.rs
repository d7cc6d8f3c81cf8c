//! The interface's windows and dialogs: the error and warnings windows, loading progress,
//! Controls, the file dialogs, the New character window and the unsaved-edits questions.

use std::path::PathBuf;

use egui::{RichText, Ui};
use egui_file_dialog::FileDialog;

use crate::edit::{Template, Timing};
use crate::session::Session;
use crate::viewer::panels::{AppRequest, FrameInfo, Interface, Question};
use crate::viewer::shortcuts;

/// What the New character window has chosen so far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct NewCharacterForm {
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

/// What the file dialog's pick is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum DialogPurpose {
    /// Open, replacing the scene.
    Open,
    /// Add beside the characters on stage.
    Add,
}

/// The dialog that picks BVH files, starting in `initial_directory` when it exists.
pub(super) fn file_dialog(initial_directory: Option<PathBuf>) -> FileDialog {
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
    /// Saves the active character to its file, asking first when that is its source.
    pub(super) fn save(&mut self, session: &Session, app_requests: &mut Vec<AppRequest>) {
        let Some(character) = session.active_character() else {
            return;
        };
        match &session.characters()[character].path {
            Some(path) if self.confirmed_overwrites.contains(path) => {
                app_requests.push(AppRequest::Save {
                    character,
                    path: path.clone(),
                })
            }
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
    pub(super) fn save_as(&mut self, session: &Session) {
        if let Some(character) = session.active_character() {
            self.save_dialog_character = character;
            self.save_dialog.save_file();
        }
    }

    /// The New character window: a template, the frame count and rate, and whether the new
    /// character replaces the scene or joins it.
    pub(super) fn new_character_window_ui(
        &mut self,
        ui: &mut Ui,
        app_requests: &mut Vec<AppRequest>,
    ) {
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
            app_requests.push(AppRequest::Create {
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

    /// The unsaved-edits question, while one is waiting: save and go on, discard, or cancel.
    pub(super) fn question_window_ui(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        app_requests: &mut Vec<AppRequest>,
    ) {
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
                                    app_requests.push(AppRequest::Save {
                                        character,
                                        path: path.clone(),
                                    });
                                }
                            }
                            app_requests.push(self.go_on(&question));
                            answered = true;
                        }
                        if ui.button("Discard edits").clicked() {
                            app_requests.push(self.go_on(&question));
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
                            app_requests.push(AppRequest::Save {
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
    fn go_on(&self, question: &Question) -> AppRequest {
        match question {
            Question::CreateOverUnsavedEdits { template, timing } => AppRequest::Create {
                template: *template,
                timing: *timing,
                replace: true,
                discard_edits: true,
            },
            Question::OpenOverUnsavedEdits(paths) => AppRequest::Load {
                paths: paths.clone(),
                replace: true,
                discard_edits: true,
            },
            _ => AppRequest::Quit,
        }
    }

    /// The error, warnings, loading and Controls windows, and the file dialogs.
    pub(super) fn windows_ui(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        info: &FrameInfo,
        app_requests: &mut Vec<AppRequest>,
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
                        app_requests.push(AppRequest::CancelLoading);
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
            app_requests.push(AppRequest::Load {
                paths: vec![path],
                replace: self.dialog_purpose == DialogPurpose::Open,
                discard_edits: false,
            });
        }
        self.save_dialog.update(&ctx);
        if let Some(path) = self.save_dialog.take_picked() {
            app_requests.push(AppRequest::Save {
                character: self.save_dialog_character,
                path,
            });
        }
    }
}

//! The interface's windows and dialogs: the error and warnings windows, loading progress,
//! Controls, the file dialogs, the New character window and the unsaved-edits questions.

use std::path::PathBuf;

use egui::{RichText, Ui};
use egui_file_dialog::FileDialog;

use crate::edit::{Template, Timing};
use crate::session::Session;
use crate::viewer::export::AnimationFormat;
use crate::viewer::panels::{AppRequest, FrameInfo, Interface, Question};
use crate::viewer::{numbers, shortcuts};

/// How long a notice stays up, in seconds.
const NOTICE_SECS: f64 = 4.0;

/// The Controls window's width at first, in points (a narrower window gets less).
const CONTROLS_WIDTH: f32 = 640.0;
/// The share of the window's height the Controls window takes at first.
const CONTROLS_HEIGHT_SHARE: f32 = 0.75;
/// The room the Controls window keeps from the window's edges, in points.
const CONTROLS_MARGIN: f32 = 8.0;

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

impl DialogPurpose {
    /// The file dialog's title for this purpose.
    pub(super) fn title(self) -> &'static str {
        match self {
            DialogPurpose::Open => "Open BVH files (they replace the scene)",
            DialogPurpose::Add => "Add BVH files as more characters",
        }
    }
}

/// The folder a file dialog starts in: that of the character edited, else of another
/// character on stage, else of the file opened last; `None` when none is known.
pub(super) fn starting_folder(session: &Session, recent_files: &[PathBuf]) -> Option<PathBuf> {
    let active = session
        .active_character()
        .and_then(|character| session.characters()[character].path.as_ref());
    let others = session
        .characters()
        .iter()
        .filter_map(|character| character.path.as_ref());
    active
        .into_iter()
        .chain(others)
        .chain(recent_files)
        .filter_map(|file| file.parent())
        .find(|folder| folder.is_dir())
        .map(PathBuf::from)
}

/// Makes a dialog start in `folder` when one is known, else where the user picked last.
fn start_in(config: &mut egui_file_dialog::FileDialogConfig, folder: Option<PathBuf>) {
    match folder {
        Some(folder) => {
            config.initial_directory = folder;
            config.opening_mode = egui_file_dialog::OpeningMode::AlwaysInitialDir;
        }
        None => config.opening_mode = egui_file_dialog::OpeningMode::LastPickedDir,
    }
}

/// The name Save As suggests for a character: its file's name, else its name with `.bvh`.
pub(super) fn suggested_file_name(name: &str, path: Option<&std::path::Path>) -> String {
    if let Some(file_name) = path.and_then(|path| path.file_name()) {
        return file_name.to_string_lossy().into_owned();
    }
    let has_extension = std::path::Path::new(name)
        .extension()
        .is_some_and(|extension| extension.eq_ignore_ascii_case("bvh"));
    if has_extension {
        name.to_owned()
    } else {
        format!("{name}.bvh")
    }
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

/// The file whose path the user typed into `dialog`'s path field, when it picks several
/// files: egui-file-dialog then takes any typed path for a folder to list, so the file is
/// taken as the pick here and the dialog closed (made anew with its configuration and what it
/// remembers, in the file's folder). `None` otherwise.
fn typed_file_in_multiple_pick(dialog: &mut FileDialog) -> Option<PathBuf> {
    let typed = dialog.storage_mut().last_visited_dir.clone()?;
    let picking = *dialog.state() == egui_file_dialog::DialogState::Open
        && dialog.mode() == egui_file_dialog::DialogMode::PickMultiple;
    if !picking || !typed.is_file() {
        return None;
    }
    let mut storage = dialog.storage_mut().clone();
    storage.last_visited_dir = typed.parent().map(PathBuf::from);
    storage.last_picked_dir = storage.last_visited_dir.clone();
    let config = dialog.config_mut().clone();
    *dialog = FileDialog::with_config(config);
    *dialog.storage_mut() = storage;
    Some(typed)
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

    /// Asks where to write a GIF or video of the playback range as the view shows it,
    /// suggesting the edited character's name.
    pub(super) fn export_animation(&mut self, session: &Session, format: AnimationFormat) {
        let name = session
            .active_character()
            .map(|character| session.characters()[character].name.as_str())
            .unwrap_or("view");
        let stem = std::path::Path::new(name).file_stem().map_or_else(
            || name.to_owned(),
            |stem| stem.to_string_lossy().into_owned(),
        );
        let (dialog, extension) = match format {
            AnimationFormat::Gif => (&mut self.gif_dialog, "gif"),
            AnimationFormat::Video => (&mut self.video_dialog, "mp4"),
        };
        start_in(dialog.config_mut(), starting_folder(session, &[]));
        let config = dialog.config_mut();
        config.default_file_name = format!("{stem}.{extension}");
        config.title = Some(format!("Export a {} of the playback range", format.noun()));
        dialog.save_file();
    }

    /// Asks where to save the active character, in its file's folder, suggesting its file's
    /// name.
    pub(super) fn save_as(&mut self, session: &Session) {
        let Some(character) = session.active_character() else {
            return;
        };
        let state = &session.characters()[character];
        self.save_dialog_character = character;
        start_in(self.save_dialog.config_mut(), starting_folder(session, &[]));
        let config = self.save_dialog.config_mut();
        config.default_file_name = suggested_file_name(&state.name, state.path.as_deref());
        config.title = Some(format!("Save {} as", state.name));
        self.save_dialog.save_file();
    }

    /// Opens the file dialog for `purpose`, titled for it, in the folder of the character
    /// edited (or of the last file opened).
    pub(super) fn open_file_dialog(
        &mut self,
        purpose: DialogPurpose,
        session: &Session,
        recent_files: &[PathBuf],
    ) {
        self.dialog_purpose = purpose;
        let config = self.dialog.config_mut();
        start_in(config, starting_folder(session, recent_files));
        config.title = Some(purpose.title().to_owned());
        // Several files at once (Ctrl or Shift click), each opening or failing on its own.
        self.dialog.pick_multiple();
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
                        numbers::whole_number_field(
                            ui,
                            egui::DragValue::new(&mut form.frame_count).range(1..=1_000_000),
                        );
                        ui.end_row();
                        ui.label("Frame rate");
                        numbers::whole_number_field(
                            ui,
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

    /// The notice, for [`NOTICE_SECS`] from when it was first drawn, then gone.
    fn notice_ui(&mut self, ctx: &egui::Context) {
        let Some((text, shown_since)) = &mut self.notice else {
            return;
        };
        let now = ctx.input(|input| input.time);
        let since = *shown_since.get_or_insert(now);
        let left_secs = NOTICE_SECS - (now - since);
        if left_secs <= 0.0 {
            self.notice = None;
            return;
        }
        egui::Area::new(egui::Id::new("notice"))
            .anchor(egui::Align2::CENTER_BOTTOM, [0.0, -96.0])
            .interactable(false)
            .order(egui::Order::Foreground)
            .show(ctx, |ui| {
                egui::Frame::popup(ui.style()).show(ui, |ui| {
                    ui.label(RichText::new(text.as_str()).strong());
                });
            });
        ctx.request_repaint_after(std::time::Duration::from_secs_f64(left_secs));
    }

    /// The Controls window, while it is open: every shortcut and gesture, in a window that
    /// fits inside the program's window at any size and scrolls what does not fit. Its close
    /// button and Esc close it.
    fn controls_window_ui(&mut self, ctx: &egui::Context, info: &FrameInfo) {
        if !self.show_controls {
            return;
        }
        let screen = ctx.content_rect();
        let room = (screen.size() - egui::Vec2::splat(2.0 * CONTROLS_MARGIN)).max(egui::Vec2::ZERO);
        let size = egui::vec2(
            CONTROLS_WIDTH.min(room.x),
            (screen.height() * CONTROLS_HEIGHT_SHARE).min(room.y),
        );
        egui::Window::new("Controls")
            .open(&mut self.show_controls)
            .collapsible(false)
            .vscroll(true)
            .default_size(size)
            .max_size(room)
            .pivot(egui::Align2::CENTER_CENTER)
            .default_pos(screen.center())
            .constrain_to(screen.shrink(CONTROLS_MARGIN))
            .show(ctx, |ui| {
                egui::Grid::new("controls")
                    .num_columns(2)
                    .striped(true)
                    .show(ui, |ui| {
                        for row in shortcuts::control_rows() {
                            ui.label(RichText::new(row.control).strong());
                            ui.add(egui::Label::new(row.help).wrap());
                            ui.end_row();
                        }
                    });
                ui.weak(format!("Drawing on {}", info.device_name));
            });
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
                    // Many files' errors scroll, leaving OK in reach.
                    egui::ScrollArea::vertical()
                        .max_height(ctx.content_rect().height() * 0.6)
                        .show(ui, |ui| {
                            ui.label(RichText::new(&error).monospace());
                        });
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
        self.notice_ui(&ctx);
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
        if let Some(export) = &info.export {
            let (written, frames) = (export.written, export.frames);
            egui::Window::new(format!("Exporting a {}", export.format.noun()))
                .collapsible(false)
                .resizable(false)
                .anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0])
                .show(&ctx, |ui| {
                    ui.label(format!("{}: frame {written} of {frames}", export.name));
                    ui.add(
                        egui::ProgressBar::new(written as f32 / frames.max(1) as f32)
                            .show_percentage()
                            .desired_width(280.0),
                    );
                    if ui
                        .button("Cancel")
                        .on_hover_text("Stop; no file is written")
                        .clicked()
                    {
                        app_requests.push(AppRequest::CancelExport);
                    }
                });
        }
        self.controls_window_ui(&ctx, info);
        self.dialog.update(&ctx);
        let typed = typed_file_in_multiple_pick(&mut self.dialog);
        if let Some(paths) = self
            .dialog
            .take_picked_multiple()
            .or(typed.map(|file| vec![file]))
        {
            app_requests.push(AppRequest::Load {
                paths,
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
        for (dialog, format) in [
            (&mut self.gif_dialog, AnimationFormat::Gif),
            (&mut self.video_dialog, AnimationFormat::Video),
        ] {
            dialog.update(&ctx);
            if let Some(path) = dialog.take_picked() {
                app_requests.push(AppRequest::Export { path, format });
            }
        }
    }
}

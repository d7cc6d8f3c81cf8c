//! The viewer's egui interface, split by responsibility: the top bar (`top_bar.rs`), the
//! characters panel (`characters.rs`), the transport bar with the timeline and status line
//! (`transport.rs`), the 3D view's area and dropped files (`view.rs`), the keyboard
//! (`keyboard.rs`) and the windows and dialogs (`dialogs.rs`). It reads the session and emits
//! [`Request`]s only: session commands, and what only the application can do.

mod characters;
mod dialogs;
#[cfg(test)]
mod everyday_tests;
mod keyboard;
#[cfg(test)]
mod layout_tests;
#[cfg(test)]
mod stage_tests;
mod top_bar;
mod transport;
mod view;

use std::path::PathBuf;

use egui::Ui;
use egui_file_dialog::FileDialog;

use crate::edit::{Template, Timing};
use crate::session::{Command, Session};
use crate::viewer::export::AnimationFormat;
use crate::viewer::graph_editor::GraphEditor;
use crate::viewer::handle_overlay;
use crate::viewer::input::HeldKeys;

use dialogs::{DialogPurpose, NewCharacterForm, file_dialog};
pub use transport::{key_markers, orbit_centre_note, status_line};

/// Everything the interface asks for, in the order asked: a change of the session, or
/// something only the application can do.
#[derive(Clone, Debug, PartialEq)]
pub enum Request {
    /// A command for [`Session::apply`].
    Session(Command),
    /// Files, saving, quitting.
    App(AppRequest),
}

/// What the interface asks of the application: what is outside the session (files, saving,
/// quitting).
#[derive(Clone, Debug, PartialEq)]
pub enum AppRequest {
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
    /// Write an animated GIF or a video of the playback range as the view shows it.
    Export {
        /// Where to write.
        path: PathBuf,
        /// As what.
        format: AnimationFormat,
    },
    /// Stop writing the GIF or video (nothing is written).
    CancelExport,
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

/// Figures about the running program that the status line and windows show.
#[derive(Clone, Debug, Default)]
pub struct FrameInfo {
    /// Frames drawn per second, recently, while something moves; none while all is still.
    pub render_fps: Option<f32>,
    /// The loading job: fraction read and the files' names.
    pub loading: Option<(f32, String)>,
    /// The GIF or video being written.
    pub export: Option<ExportProgress>,
    /// The device drawing the window.
    pub device_name: String,
}

/// How far an export has got, for its progress window.
#[derive(Clone, Debug)]
pub struct ExportProgress {
    /// Frames written.
    pub written: usize,
    /// Frames in all.
    pub frames: usize,
    /// The file's name.
    pub name: String,
    /// What it is written as.
    pub format: AnimationFormat,
}

/// Gives a resizable side panel the width the user chose, `preferred`, within `range`, and
/// returns it: a panel that a narrow window (or the first frames, before the window has its
/// size) held narrower widens again when there is room.
pub(crate) fn hold_panel_width(
    ctx: &egui::Context,
    id: egui::Id,
    preferred: f32,
    range: std::ops::RangeInclusive<f32>,
) -> f32 {
    let (low, high) = (*range.start(), *range.end());
    let target = preferred.clamp(low, high.max(low));
    if let Some(mut state) = egui::containers::panel::PanelState::load(ctx, id)
        && (state.size().x - target).abs() > 0.5
    {
        state.outer_rect.set_width(target);
        ctx.data_mut(|data| data.insert_persisted(id, state));
    }
    target
}

/// After a side panel was drawn `drawn` wide where [`hold_panel_width`] gave it `held`: a
/// different width is the user's drag, and becomes the width preferred.
pub(crate) fn remember_panel_width(preferred: &mut f32, held: f32, drawn: f32) {
    if (drawn - held).abs() > 0.5 {
        *preferred = drawn;
    }
}

/// The Edit panel's width at first, in points.
const EDITOR_PANEL_WIDTH: f32 = 390.0;
/// The narrowest the Edit panel gets before the characters panel folds away.
const EDITOR_PANEL_MIN_WIDTH: f32 = 260.0;
/// The narrowest the characters panel gets.
pub(crate) const CHARACTERS_PANEL_MIN_WIDTH: f32 = 150.0;
/// The share of the window the side panels may take together: the view keeps the rest.
const SIDE_PANELS_SHARE: f32 = 0.5;

/// How wide the side panels may be in a window, so that the 3D view keeps at least half of
/// it: the characters panel shrinks first, down to its narrowest, then the Edit panel; when
/// even that leaves the Edit panel too narrow, the characters panel folds away until the
/// window is wider again.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SidePanelLimits {
    /// The characters panel's widest, or `None` when it is not drawn.
    pub characters_max_width: Option<f32>,
    /// Whether the characters panel is open but folded away for lack of room.
    pub characters_folded: bool,
    /// The Edit panel's widest.
    pub editor_max_width: f32,
}

impl SidePanelLimits {
    /// The limits for a window `window_width` points wide, with the characters panel and
    /// the Edit panel shown at these widths (`None`: closed).
    pub fn for_window(
        window_width: f32,
        characters_width: Option<f32>,
        editor_width: Option<f32>,
    ) -> SidePanelLimits {
        let budget = (window_width * SIDE_PANELS_SHARE).max(0.0);
        let (Some(_), Some(editor_width)) = (characters_width, editor_width) else {
            return SidePanelLimits {
                characters_max_width: characters_width.map(|_| budget),
                characters_folded: false,
                editor_max_width: budget,
            };
        };
        if budget < CHARACTERS_PANEL_MIN_WIDTH + EDITOR_PANEL_MIN_WIDTH {
            return SidePanelLimits {
                characters_max_width: None,
                characters_folded: true,
                editor_max_width: budget,
            };
        }
        let editor_max = budget - CHARACTERS_PANEL_MIN_WIDTH;
        let editor = editor_width.clamp(EDITOR_PANEL_MIN_WIDTH, editor_max);
        SidePanelLimits {
            characters_max_width: Some(budget - editor),
            characters_folded: false,
            editor_max_width: editor_max,
        }
    }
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
    /// Asks where to write a GIF of the view.
    gif_dialog: FileDialog,
    /// Asks where to write a video of the view.
    video_dialog: FileDialog,
    /// Whether a GIF or video is being written (one at a time).
    exporting: bool,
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
    /// The Edit panel's width in points, as the user left it (a narrow window may show it
    /// narrower).
    pub editor_panel_width: f32,
    /// Arrow keys held now.
    pub held_keys: HeldKeys,
    /// The New character window's choices, while it is open.
    new_character: Option<NewCharacterForm>,
    /// A drag on the rotation handle going on.
    handle_drag: Option<handle_overlay::ActiveDrag>,
    /// A short notice (a finished save), and the interface's time in seconds when it was
    /// first shown.
    notice: Option<(String, Option<f64>)>,
    /// The graph editor's panel: the curves of the character edited.
    pub graph_editor: GraphEditor,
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
            editor_panel_width: EDITOR_PANEL_WIDTH,
            dialog: file_dialog(initial_directory),
            dialog_purpose: DialogPurpose::Open,
            error: None,
            question: None,
            save_dialog: FileDialog::new()
                .add_save_extension("BVH motion capture", "bvh")
                .default_save_extension("BVH motion capture")
                .default_size([720.0, 460.0]),
            save_dialog_character: 0,
            gif_dialog: FileDialog::new()
                .add_save_extension("Animated GIF", "gif")
                .default_save_extension("Animated GIF")
                .default_size([720.0, 460.0]),
            video_dialog: FileDialog::new()
                .add_save_extension("MP4 video", "mp4")
                .default_save_extension("MP4 video")
                .default_size([720.0, 460.0]),
            exporting: false,
            confirmed_overwrites: Vec::new(),
            show_editor_panel: true,
            warnings_of: None,
            show_controls: false,
            show_characters_panel,
            held_keys: HeldKeys::default(),
            handle_drag: None,
            new_character: None,
            notice: None,
            graph_editor: GraphEditor::new(false, crate::viewer::graph_editor::DEFAULT_HEIGHT),
        }
    }

    /// Draws the interface for `session`, adding what the user asked for to `requests`
    /// (session commands before the application's requests). Returns the rectangle (in
    /// points) left for the 3D view.
    pub fn show(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        info: &FrameInfo,
        recent_files: &[PathBuf],
        requests: &mut Vec<Request>,
    ) -> egui::Rect {
        let mut commands = Vec::new();
        let mut app_requests = Vec::new();
        let viewport = self.panels_ui(
            ui,
            session,
            info,
            recent_files,
            &mut commands,
            &mut app_requests,
        );
        requests.extend(commands.into_iter().map(Request::Session));
        requests.extend(app_requests.into_iter().map(Request::App));
        viewport
    }

    /// Every part of the interface, in the order egui lays them out.
    fn panels_ui(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        info: &FrameInfo,
        recent_files: &[PathBuf],
        commands: &mut Vec<Command>,
        app_requests: &mut Vec<AppRequest>,
    ) -> egui::Rect {
        self.exporting = info.export.is_some();
        self.keyboard_ui(ui, session, commands, app_requests);
        let limits = SidePanelLimits::for_window(
            ui.ctx().content_rect().width(),
            self.show_characters_panel
                .then_some(self.characters_panel_width),
            self.show_editor_panel.then_some(self.editor_panel_width),
        );
        self.top_bar_ui(
            ui,
            session,
            recent_files,
            limits.characters_folded,
            app_requests,
            commands,
        );
        self.transport_ui(ui, session, info, commands);
        if let Some(max_width) = limits.characters_max_width {
            self.characters_panel_ui(ui, session, max_width, commands);
        }
        if self.show_editor_panel {
            let id = egui::Id::new("editor");
            let range =
                EDITOR_PANEL_MIN_WIDTH.min(limits.editor_max_width)..=limits.editor_max_width;
            let held = hold_panel_width(ui.ctx(), id, self.editor_panel_width, range.clone());
            let panel = egui::Panel::right(id)
                .resizable(true)
                .default_size(held)
                .size_range(range)
                .show(ui, |ui| {
                    crate::viewer::editor_panel::show(ui, session, commands);
                });
            remember_panel_width(
                &mut self.editor_panel_width,
                held,
                panel.response.rect.width(),
            );
        }
        self.graph_editor.panel_ui(ui, session, commands);
        let viewport = egui::CentralPanel::no_frame()
            .show(ui, |ui| self.viewport_ui(ui, session, commands))
            .inner;
        self.windows_ui(ui, session, info, app_requests);
        self.new_character_window_ui(ui, app_requests);
        self.question_window_ui(ui, session, app_requests);
        self.dropped_files_ui(ui, app_requests);
        viewport
    }

    /// Shows `message` under `title` until dismissed.
    pub fn show_error(&mut self, title: &str, message: String) {
        self.error = Some((title.to_owned(), message));
    }

    /// Shows `text` for a few seconds above the transport bar (`Saved walk.bvh to …`).
    pub fn show_notice(&mut self, text: String) {
        self.notice = Some((text, None));
    }

    /// The notice shown now, if any.
    pub fn notice(&self) -> Option<&str> {
        self.notice.as_ref().map(|(text, _)| text.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::everyday_tests::key;
    use super::*;
    use crate::demo::demo_clip;
    use crate::motion::JointId;
    use crate::session::{
        CameraCommand, CharactersCommand, DisplayCommand, NewCharacter, PlaybackCommand,
    };
    use crate::viewer::shortcuts;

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
        Session::new(vec![NewCharacter::without_file("demo", demo_clip())], 1.5)
    }

    /// The session's commands and the application's requests, each in order.
    fn split(requests: Vec<Request>) -> (Vec<Command>, Vec<AppRequest>) {
        let mut commands = Vec::new();
        let mut app_requests = Vec::new();
        for request in requests {
            match request {
                Request::Session(command) => commands.push(command),
                Request::App(request) => app_requests.push(request),
            }
        }
        (commands, app_requests)
    }

    /// A focused 1200 x 800 screen's input holding `events`.
    pub(super) fn screen_input(events: Vec<egui::Event>) -> egui::RawInput {
        sized_screen_input(egui::vec2(1200.0, 800.0), events)
    }

    /// A focused screen's input of `size` points holding `events`.
    pub(super) fn sized_screen_input(size: egui::Vec2, events: Vec<egui::Event>) -> egui::RawInput {
        egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, size)),
            focused: true,
            events,
            ..Default::default()
        }
    }

    /// One pass of the interface over `input` on a 1200 x 800 screen.
    fn run(input: egui::RawInput) -> (Vec<Command>, Vec<AppRequest>, egui::Rect) {
        let context = egui::Context::default();
        let session = demo_session();
        let mut interface = Interface::new(None, true, 230.0);
        let mut requests = Vec::new();
        let mut viewport = egui::Rect::NOTHING;
        let input = egui::RawInput {
            screen_rect: screen_input(Vec::new()).screen_rect,
            focused: true,
            ..input
        };
        let mut output = context.run_ui(input, |ui| {
            viewport = interface.show(ui, &session, &FrameInfo::default(), &[], &mut requests);
        });
        // No renderer takes the textures here.
        output.textures_delta.clear();
        let (commands, app_requests) = split(requests);
        (commands, app_requests, viewport)
    }

    /// A character whose skeleton is a chain `depth` joints deep, one frame.
    pub(super) fn chain_character(depth: usize) -> NewCharacter {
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
        NewCharacter::without_file("chain", Clip::new(skeleton, motion).expect("a clip"))
    }

    #[test]
    fn a_skeleton_fifty_thousand_deep_draws_a_few_rows_of_its_tree() {
        let session = Session::new(vec![chain_character(50_000)], 1.5);
        let context = egui::Context::default();
        let mut interface = Interface::new(None, true, 230.0);
        for _ in 0..3 {
            let input = egui::RawInput {
                focused: false,
                ..screen_input(Vec::new())
            };
            let mut output = context.run_ui(input, |ui| {
                interface.show(ui, &session, &FrameInfo::default(), &[], &mut Vec::new());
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
            let mut requests = Vec::new();
            let event = egui::Event::Key {
                key: shortcut.key,
                physical_key: None,
                pressed: true,
                repeat: false,
                modifiers: shortcut.modifiers,
            };
            let input = screen_input(vec![
                egui::Event::ModifiersChanged(shortcut.modifiers),
                event,
            ]);
            let mut output = context.run_ui(input, |ui| {
                interface.show(ui, &session, &FrameInfo::default(), &[], &mut requests);
            });
            output.textures_delta.clear();
            // Save and Save as ask where to write the demo, which has no file yet.
            let asked_where = matches!(
                interface.save_dialog.state(),
                egui_file_dialog::DialogState::Open
            );
            assert!(
                !requests.is_empty() || asked_where || interface.graph_editor.shown,
                "{shortcut:?} did nothing"
            );
        }
    }

    #[test]
    fn dropped_files_open_and_with_shift_are_added() {
        let file = PathBuf::from("/clips/walk.bvh");
        let dropped: egui::DroppedFileHandle = std::sync::Arc::new(DroppedPath(file.clone()));
        let (_, app_requests, _) = run(egui::RawInput {
            dropped_files: vec![dropped.clone()],
            ..Default::default()
        });
        assert_eq!(
            app_requests,
            vec![AppRequest::Load {
                paths: vec![file.clone()],
                replace: true,
                discard_edits: false
            }]
        );
        let (_, app_requests, _) = run(egui::RawInput {
            dropped_files: vec![dropped],
            events: vec![egui::Event::ModifiersChanged(egui::Modifiers::SHIFT)],
            ..Default::default()
        });
        assert_eq!(
            app_requests,
            vec![AppRequest::Load {
                paths: vec![file],
                replace: false,
                discard_edits: false
            }]
        );
    }

    #[test]
    fn keys_become_commands_and_the_view_is_what_the_panels_leave() {
        let (commands, app_requests, viewport) = run(egui::RawInput {
            events: vec![
                key(egui::Key::Space, true),
                key(egui::Key::Space, false),
                key(egui::Key::ArrowRight, true),
                key(egui::Key::ArrowRight, false),
                key(egui::Key::Period, true),
            ],
            ..Default::default()
        });
        assert!(app_requests.is_empty());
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

    /// Where the text that starts with `text` is drawn, if it is.
    fn text_at(output: &egui::FullOutput, text: &str) -> Option<egui::Pos2> {
        fn find(shape: &egui::Shape, text: &str) -> Option<egui::Pos2> {
            match shape {
                egui::Shape::Text(shape) if shape.galley.text().starts_with(text) => {
                    Some(shape.pos + shape.galley.rect.center().to_vec2())
                }
                egui::Shape::Vec(shapes) => shapes.iter().find_map(|shape| find(shape, text)),
                _ => None,
            }
        }
        output
            .shapes
            .iter()
            .find_map(|clipped| find(&clipped.shape, text))
    }

    /// Runs the interface on `session` for each list of events in turn (one frame each) on a
    /// 1200 x 800 screen; the commands of all frames and the last frame's output.
    fn frames(
        session: &Session,
        inputs: Vec<Vec<egui::Event>>,
    ) -> (Vec<Command>, egui::FullOutput) {
        let context = egui::Context::default();
        let mut interface = Interface::new(None, true, 230.0);
        let mut requests = Vec::new();
        let mut last = None;
        for events in inputs {
            let input = screen_input(events);
            let mut output = context.run_ui(input, |ui| {
                interface.show(ui, session, &FrameInfo::default(), &[], &mut requests);
            });
            output.textures_delta.clear();
            last = Some(output);
        }
        (split(requests).0, last.expect("a frame"))
    }

    fn pointer(position: egui::Pos2, pressed: bool) -> egui::Event {
        egui::Event::PointerButton {
            pos: position,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        }
    }

    #[test]
    fn the_characters_panel_shows_each_scale_with_its_unit_and_the_common_height() {
        let mut session = demo_session();
        let (_, output) = frames(&session, vec![Vec::new()]);
        let scale = text_at(&output, "Scale").expect("a Scale");
        let units = text_at(&output, "units: cm").expect("the demo is in centimetres");
        let common = text_at(&output, "Common height").expect("the common-height checkbox");
        // Dragging the Scale to the right makes the character bigger.
        let value = egui::pos2((scale.x + units.x) * 0.5, scale.y);
        let (commands, _) = frames(
            &session,
            vec![
                Vec::new(),
                vec![egui::Event::PointerMoved(value), pointer(value, true)],
                vec![egui::Event::PointerMoved(value + egui::vec2(40.0, 0.0))],
                vec![pointer(value + egui::vec2(40.0, 0.0), false)],
            ],
        );
        assert!(
            commands
                .iter()
                .any(|command| matches!(command, Command::Characters(CharactersCommand::SetScale(0, scale)) if *scale > 1.0)),
            "{commands:?}"
        );
        // A click on the checkbox turns the common height on.
        let (commands, _) = frames(
            &session,
            vec![
                Vec::new(),
                vec![egui::Event::PointerMoved(common), pointer(common, true)],
                vec![pointer(common, false)],
            ],
        );
        assert_eq!(
            commands,
            vec![Command::Display(DisplayCommand::SetCommonHeight(true))]
        );
        // With it on, a character shown at another scale says so.
        session.apply(CharactersCommand::AddCharacters {
            replace: false,
            characters: vec![chain_character(3)],
        });
        let (_, output) = frames(&session, vec![Vec::new()]);
        assert!(text_at(&output, "units: m").is_some());
        assert!(
            text_at(&output, "shown ×").is_some(),
            "the common height's factor"
        );
    }

    #[test]
    fn the_status_line_says_when_the_centre_of_rotation_left_the_origin() {
        let mut session = demo_session();
        let (_, output) = frames(&session, vec![Vec::new(), Vec::new()]);
        assert!(text_at(&output, "· orbit").is_none());
        session.apply(CameraCommand::Pan {
            right: 0.3,
            up: 0.0,
        });
        let (_, output) = frames(&session, vec![Vec::new(), Vec::new()]);
        assert!(text_at(&output, "· orbit centre panned off the origin").is_some());
        session.apply(CameraCommand::SetFollow(true));
        session.update_poses();
        let (_, output) = frames(&session, vec![Vec::new(), Vec::new()]);
        assert!(text_at(&output, "· orbiting about the followed joint").is_some());
    }

    #[test]
    fn the_status_line_reports_the_feet_and_their_sliding_before_and_after_a_fix() {
        use crate::session::FeetCommand;
        let mut session = demo_session();
        assert!(!status_line(&session, &FrameInfo::default()).contains("feet:"));
        session.apply(FeetCommand::FindContacts {
            character: 0,
            settings: Default::default(),
        });
        let line = status_line(&session, &FrameInfo::default());
        assert!(line.contains(" · feet: "), "{line}");
        assert!(line.contains(" contacts, sliding "), "{line}");
        assert!(!line.contains("after the fix"), "{line}");
        super::everyday_tests::fix_all_feet(&mut session);
        let line = status_line(&session, &FrameInfo::default());
        assert!(line.contains(" %/s after the fix"), "{line}");
    }

    #[test]
    fn the_status_line_names_the_file_frame_time_and_rates() {
        let mut session = Session::new(
            vec![NewCharacter::without_file("walk.bvh", demo_clip())],
            1.0,
        );
        session.apply(PlaybackCommand::SeekFrame(12));
        // Still: no drawing rate (nothing is drawn continuously).
        assert_eq!(
            status_line(&session, &FrameInfo::default()),
            "walk.bvh · frame 12 / 360 · 0.20 s / 6.00 s · 60 fps data · 1×"
        );
        // Playing at 0.1×: six frames of data a second, drawn at the rate measured.
        session.apply(PlaybackCommand::SetSpeed(0.1));
        session.apply(PlaybackCommand::TogglePlaying);
        let info = FrameInfo {
            render_fps: Some(6.2),
            ..FrameInfo::default()
        };
        assert_eq!(
            status_line(&session, &info),
            "walk.bvh · frame 12 / 360 · 0.20 s / 6.00 s · 60 fps data · 6 fps shown · 6 fps \
             render · 0.1×"
        );
        session.apply(PlaybackCommand::SetSpeed(0.25));
        assert!(status_line(&session, &info).contains(" · 15 fps shown · "));
    }

    /// The interface over a session on a 1200 x 800 screen, pass after pass, carrying out the
    /// commands it sends.
    struct Harness {
        context: egui::Context,
        interface: Interface,
        session: Session,
    }

    impl Harness {
        fn new(session: Session) -> Harness {
            Harness {
                context: egui::Context::default(),
                interface: Interface::new(None, true, 230.0),
                session,
            }
        }

        /// One pass over `events`; the session's commands are carried out after it.
        fn pass(&mut self, events: Vec<egui::Event>) -> (Vec<Command>, egui::FullOutput) {
            let input = screen_input(events);
            let mut requests = Vec::new();
            let (interface, session) = (&mut self.interface, &self.session);
            let mut output = self.context.run_ui(input, |ui| {
                interface.show(ui, session, &FrameInfo::default(), &[], &mut requests);
            });
            output.textures_delta.clear();
            let (commands, _) = split(requests);
            for command in &commands {
                self.session.apply(command.clone());
            }
            (commands, output)
        }

        /// Clicks the middle of the text `label` as the last pass drew it.
        fn click_text(&mut self, output: &egui::FullOutput, label: &str) -> Vec<Command> {
            let at = text_rect(output, label)
                .unwrap_or_else(|| panic!("no {label:?} drawn"))
                .center();
            let button = |pressed| egui::Event::PointerButton {
                pos: at,
                button: egui::PointerButton::Primary,
                pressed,
                modifiers: egui::Modifiers::NONE,
            };
            let (mut commands, _) = self.pass(vec![egui::Event::PointerMoved(at), button(true)]);
            commands.extend(self.pass(vec![button(false)]).0);
            commands
        }
    }

    /// Where the text `label` was drawn.
    fn text_rect(output: &egui::FullOutput, label: &str) -> Option<egui::Rect> {
        output
            .shapes
            .iter()
            .find_map(|clipped| match &clipped.shape {
                egui::Shape::Text(text) if text.galley.text() == label => {
                    Some(text.visual_bounding_rect())
                }
                _ => None,
            })
    }

    #[test]
    fn four_quick_taps_of_the_speed_keys_each_count() {
        let mut harness = Harness::new(demo_session());
        let taps = |key_name| {
            (0..4)
                .flat_map(|_| [key(key_name, true), key(key_name, false)])
                .collect::<Vec<_>>()
        };
        let (commands, _) = harness.pass(taps(egui::Key::OpenBracket));
        assert_eq!(commands.len(), 4, "{commands:?}");
        assert_eq!(harness.session.clock().speed(), 0.1);
        harness.pass(taps(egui::Key::CloseBracket));
        assert_eq!(harness.session.clock().speed(), 1.0);
    }

    #[test]
    fn i_and_o_and_the_range_buttons_set_and_clear_the_playback_range() {
        use crate::motion::PlaybackRange;
        let mut harness = Harness::new(demo_session());
        harness.session.apply(PlaybackCommand::SeekFrame(30));
        harness.pass(vec![key(egui::Key::I, true), key(egui::Key::I, false)]);
        harness.session.apply(PlaybackCommand::SeekFrame(90));
        harness.pass(vec![key(egui::Key::O, true), key(egui::Key::O, false)]);
        let range = PlaybackRange {
            first: 30,
            last: 90,
        };
        assert_eq!(harness.session.clock().range(), Some(range));
        // The transport shows it and clears it.
        let (_, output) = harness.pass(Vec::new());
        assert!(text_rect(&output, "30–90").is_some());
        let commands = harness.click_text(&output, "Clear");
        assert_eq!(
            commands,
            vec![Command::Playback(PlaybackCommand::ClearRange)]
        );
        assert_eq!(harness.session.clock().range(), None);
        // The buttons set the points at the frame shown.
        harness.session.apply(PlaybackCommand::SeekFrame(200));
        let (_, output) = harness.pass(Vec::new());
        harness.click_text(&output, "Out");
        harness.session.apply(PlaybackCommand::SeekFrame(120));
        let (_, output) = harness.pass(Vec::new());
        harness.click_text(&output, "In");
        assert_eq!(
            harness.session.clock().range(),
            Some(PlaybackRange {
                first: 120,
                last: 200
            })
        );
        // The timeline shades the frames outside it: two dark rectangles over the track.
        let (_, output) = harness.pass(Vec::new());
        let shades = output
            .shapes
            .iter()
            .filter(|clipped| {
                matches!(&clipped.shape, egui::Shape::Rect(rect)
                    if rect.fill == crate::viewer::timeline::OUTSIDE_RANGE_SHADE)
            })
            .count();
        assert_eq!(shades, 2);
    }

    #[test]
    fn a_key_on_frame_zero_is_drawn_whole_above_the_playhead() {
        let mut session = demo_session();
        let skeleton = &session.characters()[0].clip().skeleton;
        let joint = skeleton.find("LeftForeArm").expect("a forearm");
        let channel = skeleton
            .channel_index(joint, crate::motion::Channel::RotationX)
            .expect("an x rotation");
        session.apply(crate::session::EditingCommand::Tweak {
            character: 0,
            channel,
            value: 30.0,
        });
        session.apply(crate::session::EditingCommand::KeyTweaks);
        session.apply(crate::session::SelectionCommand::SelectJoint(Some((
            0, joint,
        ))));
        let mut harness = Harness::new(session);
        let (_, output) = harness.pass(Vec::new());
        let playhead_color = egui::Color32::from_rgb(255, 184, 13);
        let playhead = output
            .shapes
            .iter()
            .position(|clipped| {
                matches!(&clipped.shape, egui::Shape::LineSegment { stroke, .. }
                    if stroke.color == playhead_color)
            })
            .expect("a playhead");
        let key_color = egui::Color32::from_rgb(255, 200, 60);
        let key = output
            .shapes
            .iter()
            .position(|clipped| {
                matches!(&clipped.shape, egui::Shape::Path(path)
                    if path.fill == key_color)
            })
            .expect("the key's marker");
        assert!(key > playhead, "the key is drawn over the playhead");
        let timeline = output.shapes[key].clip_rect;
        let marker = output.shapes[key].shape.visual_bounding_rect();
        assert!(
            marker.left() >= timeline.left() + 1.0 && marker.right() <= timeline.right(),
            "{marker:?} inside {timeline:?}"
        );
        let playhead_x = output.shapes[playhead]
            .shape
            .visual_bounding_rect()
            .center()
            .x;
        assert!(
            (marker.center().x - playhead_x).abs() < 1.0,
            "both on frame 0"
        );
    }
}

//! The interface's keyboard: the shortcuts of [`crate::viewer::shortcuts`] taken out of egui's
//! input, the document's (undo, redo, save, key) and the view's (playback, camera, handles).

use egui::Ui;

use crate::session::{Command, EditingCommand, Session};
use crate::viewer::input::{self, CameraKey};
use crate::viewer::panels::{AppRequest, Interface};
use crate::viewer::shortcuts::{self, ShortcutAction};

impl Interface {
    /// Carries out a document shortcut (undo, redo, save, save as, key).
    fn document_shortcut(
        &mut self,
        action: ShortcutAction,
        session: &Session,
        commands: &mut Vec<Command>,
        app_requests: &mut Vec<AppRequest>,
    ) {
        match action {
            ShortcutAction::Undo => commands.push(EditingCommand::Undo.into()),
            ShortcutAction::Redo => commands.push(EditingCommand::Redo.into()),
            ShortcutAction::Save => self.save(session, app_requests),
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
    pub(super) fn keyboard_ui(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        commands: &mut Vec<Command>,
        app_requests: &mut Vec<AppRequest>,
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
                self.document_shortcut(action, session, commands, app_requests);
            }
        }
        // The file dialog and text fields have the keyboard while they are open.
        let typing = typing_text
            || matches!(self.dialog.state(), egui_file_dialog::DialogState::Open)
            || matches!(
                self.save_dialog.state(),
                egui_file_dialog::DialogState::Open
            );
        let error_shown = self.error.is_some();
        let mut dismiss_error = false;
        let controls_shown = self.show_controls;
        let mut close_controls = false;
        let mut toggle_graph_editor = false;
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
                // Escape closes the Controls window (after the error message, which is on top).
                if *pressed && *key == egui::Key::Escape && controls_shown {
                    close_controls = true;
                    return false;
                }
                if shortcuts::view_action(*key) == Some(ShortcutAction::ToggleGraphEditor) {
                    toggle_graph_editor ^= *pressed && !*repeat;
                    return false;
                }
                if let Some(camera_key) = CameraKey::from_key(*key) {
                    commands.extend(held_keys.key_event(camera_key, *pressed, time));
                    return false;
                }
                if *pressed
                    && !*repeat
                    && let Some(command) = input::shortcut(*key)
                {
                    commands.push(command);
                    return false;
                }
                // Releases of shortcut keys go too, so no widget sees half a key press.
                input::shortcut(*key).is_none()
            });
            commands.extend(held_keys.tick(time));
        });
        if dismiss_error {
            self.error = None;
        }
        if close_controls {
            self.show_controls = false;
        }
        if toggle_graph_editor {
            self.graph_editor.shown = !self.graph_editor.shown;
        }
    }
}

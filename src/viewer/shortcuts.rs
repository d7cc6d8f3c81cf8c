//! The keyboard shortcuts, in one table: each key with its modifiers, what it does and its
//! help text. The interface's key handling looks keys up here, and the Controls window (and
//! the README's controls tables) list these rows.

use egui::{Key, Modifiers};

/// What a shortcut does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShortcutAction {
    /// Play or pause.
    TogglePlaying,
    /// Zoom in while held.
    ZoomIn,
    /// Zoom out while held.
    ZoomOut,
    /// Orbit the camera to its left while held.
    OrbitCameraLeft,
    /// Orbit the camera to its right while held.
    OrbitCameraRight,
    /// The next slower speed step.
    Slower,
    /// The next faster speed step.
    Faster,
    /// One frame back.
    StepBack,
    /// One frame forward.
    StepForward,
    /// The first frame.
    JumpToStart,
    /// The last frame.
    JumpToEnd,
    /// The playback range's in point at the frame shown.
    SetRangeStart,
    /// The playback range's out point at the frame shown.
    SetRangeEnd,
    /// Frame the whole scene.
    FrameAll,
    /// The rotation handle.
    RotateHandle,
    /// The offset handle.
    OffsetHandle,
    /// No handle.
    NoHandle,
    /// Key the changed channels, or every channel of the selected joint.
    KeyChanges,
    /// Show or hide the graph editor.
    ToggleGraphEditor,
    /// Undo.
    Undo,
    /// Redo.
    Redo,
    /// Save the active character.
    Save,
    /// Save the active character to a new file.
    SaveAs,
}

impl ShortcutAction {
    /// Whether it acts on the document: it works while the file dialog is open (only a text
    /// field with the keyboard stops it) and egui sees neither press nor release. The others
    /// work only when no dialog or text field has the keyboard, and take no Ctrl, Alt or
    /// Command.
    pub fn acts_on_document(self) -> bool {
        matches!(
            self,
            ShortcutAction::KeyChanges
                | ShortcutAction::Undo
                | ShortcutAction::Redo
                | ShortcutAction::Save
                | ShortcutAction::SaveAs
        )
    }
}

/// One shortcut: a key with its modifiers, and what it does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shortcut {
    /// The key.
    pub key: Key,
    /// The modifiers held with it (for document shortcuts; the others take none).
    pub modifiers: Modifiers,
    /// What it does.
    pub action: ShortcutAction,
}

/// A row of the controls: the keys as written (`Ctrl+Shift+Z or Ctrl+Y`) and what they do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ControlRow {
    /// The keys or the gesture.
    pub control: &'static str,
    /// What it does.
    pub help: &'static str,
}

const fn plain(key: Key, action: ShortcutAction) -> Shortcut {
    Shortcut {
        key,
        modifiers: Modifiers::NONE,
        action,
    }
}

const fn command(key: Key, shift: bool, action: ShortcutAction) -> Shortcut {
    let modifiers = if shift {
        Modifiers {
            shift: true,
            ..Modifiers::COMMAND
        }
    } else {
        Modifiers::COMMAND
    };
    Shortcut {
        key,
        modifiers,
        action,
    }
}

/// Every shortcut. Document shortcuts are matched in this order with extra Shift ignored, so
/// `Ctrl+Shift+Z` comes before `Ctrl+Z` and `Ctrl+Shift+S` before `Ctrl+S`.
pub const SHORTCUTS: [Shortcut; 24] = [
    plain(Key::Space, ShortcutAction::TogglePlaying),
    plain(Key::ArrowUp, ShortcutAction::ZoomIn),
    plain(Key::ArrowDown, ShortcutAction::ZoomOut),
    plain(Key::ArrowRight, ShortcutAction::OrbitCameraLeft),
    plain(Key::ArrowLeft, ShortcutAction::OrbitCameraRight),
    plain(Key::OpenBracket, ShortcutAction::Slower),
    plain(Key::CloseBracket, ShortcutAction::Faster),
    plain(Key::Comma, ShortcutAction::StepBack),
    plain(Key::Period, ShortcutAction::StepForward),
    plain(Key::Home, ShortcutAction::JumpToStart),
    plain(Key::End, ShortcutAction::JumpToEnd),
    plain(Key::I, ShortcutAction::SetRangeStart),
    plain(Key::O, ShortcutAction::SetRangeEnd),
    plain(Key::F, ShortcutAction::FrameAll),
    plain(Key::R, ShortcutAction::RotateHandle),
    plain(Key::G, ShortcutAction::OffsetHandle),
    plain(Key::H, ShortcutAction::NoHandle),
    plain(Key::K, ShortcutAction::KeyChanges),
    plain(Key::C, ShortcutAction::ToggleGraphEditor),
    command(Key::Z, true, ShortcutAction::Redo),
    command(Key::Y, false, ShortcutAction::Redo),
    command(Key::Z, false, ShortcutAction::Undo),
    command(Key::S, true, ShortcutAction::SaveAs),
    command(Key::S, false, ShortcutAction::Save),
];

/// The keyboard rows of the controls, each naming the shortcuts of its actions, in order.
pub const KEY_ROWS: [(&[ShortcutAction], ControlRow); 15] = [
    (
        &[ShortcutAction::TogglePlaying],
        row("Space", "play / pause"),
    ),
    (
        &[ShortcutAction::ZoomIn, ShortcutAction::ZoomOut],
        row("Up / Down", "zoom in / out"),
    ),
    (
        &[
            ShortcutAction::OrbitCameraLeft,
            ShortcutAction::OrbitCameraRight,
        ],
        row(
            "Right / Left",
            "orbit the camera to its left / right about the y axis, so the scene seems to turn \
             right / left",
        ),
    ),
    (
        &[ShortcutAction::Slower, ShortcutAction::Faster],
        row(
            "[ / ]",
            "slower / faster, from 0.1x to 4x (with the IK handle on a joint: a chain one bone \
             shorter / longer)",
        ),
    ),
    (
        &[ShortcutAction::StepBack, ShortcutAction::StepForward],
        row(", / .", "one frame back / forward"),
    ),
    (
        &[ShortcutAction::JumpToStart, ShortcutAction::JumpToEnd],
        row(
            "Home / End",
            "first / last frame (of the range, when one is set)",
        ),
    ),
    (
        &[ShortcutAction::SetRangeStart, ShortcutAction::SetRangeEnd],
        row("I / O", "playback range: in / out point at the frame shown"),
    ),
    (
        &[ShortcutAction::FrameAll],
        row("F", "frame the whole clip"),
    ),
    (
        &[
            ShortcutAction::RotateHandle,
            ShortcutAction::OffsetHandle,
            ShortcutAction::NoHandle,
        ],
        row("R / G / H", "rotation handle / offset handle / no handle"),
    ),
    (
        &[ShortcutAction::KeyChanges],
        row(
            "K",
            "key the changed channels (or, with none changed, every channel of the selected \
             joint)",
        ),
    ),
    (
        &[ShortcutAction::ToggleGraphEditor],
        row("C", "show / hide the graph editor (the curves)"),
    ),
    (&[ShortcutAction::Undo], row("Ctrl+Z", "undo")),
    (
        &[ShortcutAction::Redo],
        row("Ctrl+Shift+Z or Ctrl+Y", "redo"),
    ),
    (
        &[ShortcutAction::Save],
        row("Ctrl+S", "save the character edited"),
    ),
    (
        &[ShortcutAction::SaveAs],
        row("Ctrl+Shift+S", "save it as a new file"),
    ),
];

/// The mouse and button rows of the controls, after the keys.
pub const POINTER_ROWS: [ControlRow; 26] = [
    row(
        "left click in the view",
        "select the joint whose limb is under the pointer (on nothing: let the joint go; the \
         character edited stays)",
    ),
    row("left drag", "orbit"),
    row(
        "right or middle drag",
        "pan the centre of rotation across the view",
    ),
    row("wheel", "zoom"),
    row(
        "timeline",
        "click or drag to move through the clip, also while playing",
    ),
    row(
        "drag a key on the timeline",
        "move its keys to another frame; right-click: go to it or delete it",
    ),
    row(
        "drag a ring of the handle",
        "turn the selected joint (outer ring: about the line of sight)",
    ),
    row(
        "drag the IK grip",
        "move the selected joint across the view; the chain above it follows",
    ),
    row(
        "graph editor (C)",
        "click or box-select keys and drag them (whole frames in time), Delete deletes them, \
         right-click: interpolation; double-click a curve: key it; wheel / Ctrl+wheel: zoom \
         time / values; right drag: pan",
    ),
    row(
        "click a contact bar",
        "select the foot's contact (under the timeline) and go to its start",
    ),
    row(
        "drag a contact bar's end",
        "trim the contact; right-click: delete it, or add one where there is none",
    ),
    row(
        "📌 Pin selected",
        "hold the selected joint where it is over the playback range (or to the next key)",
    ),
    row("Choose file…", "open files, replacing the scene"),
    row("Add file…", "add files as more characters"),
    row(
        "New…",
        "build a new character from a root joint, a humanoid or a chain",
    ),
    row("Recent", "reopen one of the last ten files opened or saved"),
    row(
        "drop files on the window",
        "open them (hold Shift to add them)",
    ),
    row(
        "Save / Save as…",
        "save the character edited, named in the Edit panel",
    ),
    row(
        "Export GIF…",
        "an animated GIF of the playback range as the view shows it",
    ),
    row(
        "Export video…",
        "the same as an MP4 (H.264, 640 pixels wide, a frame for each of the clip's frames) \
         through `ffmpeg` when it is installed",
    ),
    row(
        "View",
        "limb boxes or stick figure, joints, End Sites, joint axes, raw frames, up axis, \
         common height, in place, frame all, trails, ghosts, the graph editor",
    ),
    row(
        "Characters",
        "the list: hide, recolour, scale, common height, raise or lower (Up) and Drop to floor, \
         offset sideways, warnings, remove",
    ),
    row(
        "a character's name",
        "edit that character: the Edit panel, Save and Undo act on it (• marks unsaved edits)",
    ),
    row(
        "Follow",
        "keep a chosen joint as the centre of rotation while it moves",
    ),
    row("Reset view", "back to the starting view"),
    row("Controls", "this table; Esc or its ✕ closes it"),
];

const fn row(control: &'static str, help: &'static str) -> ControlRow {
    ControlRow { control, help }
}

/// The Controls window's rows: the keys, then the mouse and buttons.
pub fn control_rows() -> impl Iterator<Item = ControlRow> {
    KEY_ROWS.into_iter().map(|(_, row)| row).chain(POINTER_ROWS)
}

/// The key as the controls write it: `Space`, `Up`, `[`, `Ctrl+Shift+Z`.
pub fn label(shortcut: Shortcut) -> String {
    let key = match shortcut.key {
        Key::ArrowUp => "Up",
        Key::ArrowDown => "Down",
        Key::ArrowLeft => "Left",
        Key::ArrowRight => "Right",
        other => other.symbol_or_name(),
    };
    let mut text = String::new();
    if shortcut.modifiers.command || shortcut.modifiers.ctrl {
        text.push_str("Ctrl+");
    }
    if shortcut.modifiers.shift {
        text.push_str("Shift+");
    }
    text.push_str(key);
    text
}

/// The view shortcut of a key pressed without Ctrl, Alt or Command (Shift is ignored).
pub fn view_action(key: Key) -> Option<ShortcutAction> {
    SHORTCUTS
        .iter()
        .find(|shortcut| !shortcut.action.acts_on_document() && shortcut.key == key)
        .map(|shortcut| shortcut.action)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shortcut_has_a_row_of_the_controls_naming_its_key() {
        for shortcut in SHORTCUTS.into_iter() {
            let (_, row) = KEY_ROWS
                .iter()
                .find(|(actions, _)| actions.contains(&shortcut.action))
                .unwrap_or_else(|| panic!("no row for {shortcut:?}"));
            let key = label(shortcut);
            let named = row
                .control
                .split([' ', '/'])
                .filter(|word| !word.is_empty() && *word != "or")
                .any(|word| word == key);
            assert!(named, "{key} is not in the row {:?}", row.control);
        }
        // Each row's actions have a shortcut.
        for (actions, row) in KEY_ROWS {
            for action in actions {
                assert!(
                    SHORTCUTS
                        .into_iter()
                        .any(|shortcut| shortcut.action == *action),
                    "{action:?} of {:?}",
                    row.control
                );
            }
        }
    }

    #[test]
    fn document_shortcuts_are_not_shadowed_by_an_earlier_one() {
        // Matching ignores extra Shift: a shortcut with Shift must come before the same key
        // without it.
        let shortcuts = SHORTCUTS;
        for (index, shortcut) in shortcuts.iter().enumerate() {
            for earlier in &shortcuts[..index] {
                let same_key = earlier.key == shortcut.key
                    && earlier.action.acts_on_document() == shortcut.action.acts_on_document();
                assert!(
                    !(same_key && shortcut.modifiers.matches_logically(earlier.modifiers)),
                    "{earlier:?} shadows {shortcut:?}"
                );
            }
        }
        for shortcut in SHORTCUTS
            .into_iter()
            .filter(|shortcut| !shortcut.action.acts_on_document())
        {
            assert_eq!(view_action(shortcut.key), Some(shortcut.action));
        }
    }

    #[test]
    fn the_readme_lists_every_row_of_the_controls_window() {
        // The README's row starts with the window's words and may say more.
        let readme = include_str!("../../README.md");
        for row in control_rows() {
            let in_table = format!("| {} | {}", row.control, row.help);
            assert!(readme.contains(&in_table), "README lacks {in_table:?}");
        }
    }
}

//! Labels that keep to their panel however narrow it is: a line cut short with `…` that
//! shows the whole of it on hover, and the room a combo box leaves its text. A row that runs
//! past a panel's edge widens the layout of every row after it; [`Room`] remembers where the
//! panel's content ends, so that the labels below still stop there.

use egui::{RichText, Ui};

/// Where a panel's content ends on the right, read at its top before any row has run past
/// it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Room {
    right: f32,
}

impl Room {
    /// The room of `ui` as it is now: its content's right edge.
    pub fn of(ui: &Ui) -> Room {
        Room {
            right: ui.max_rect().right(),
        }
    }

    /// The width left in it from where `ui` places its next widget.
    pub fn width(self, ui: &Ui) -> f32 {
        (self.right - ui.cursor().left())
            .min(ui.available_width())
            .max(0.0)
    }

    /// Runs `add_contents` in a part of `ui` that ends at the room's right edge.
    pub fn within<R>(self, ui: &mut Ui, add_contents: impl FnOnce(&mut Ui) -> R) -> R {
        let width = self.width(ui);
        ui.scope(|ui| {
            ui.set_max_width(width);
            add_contents(ui)
        })
        .inner
    }
}

/// A line of dim text on one row, inside `room`: cut short with `…` when it is too narrow,
/// whole on hover.
pub fn weak_line(ui: &mut Ui, room: Room, text: impl Into<String>) -> egui::Response {
    line(ui, room, RichText::new(text).weak())
}

/// A line of text on one row, inside `room`: cut short with `…` when it is too narrow, whole
/// on hover.
pub fn line(ui: &mut Ui, room: Room, text: impl Into<egui::WidgetText>) -> egui::Response {
    let label = egui::Label::new(text).truncate();
    room.within(ui, |ui| ui.add(label))
}

/// The width a combo box's text has in what is left of the row: the row less the list's
/// arrow and the button's padding.
pub fn combo_text_room(ui: &Ui) -> f32 {
    let spacing = ui.spacing();
    ui.available_width()
        - spacing.icon_width
        - spacing.icon_spacing
        - 2.0 * spacing.button_padding.x
}

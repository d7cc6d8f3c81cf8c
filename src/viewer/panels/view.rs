//! The 3D view's area (orbit, pan, zoom, picking and the joint handles) and files dropped on
//! the window.

use egui::{Sense, Ui};

use crate::session::{Command, SelectionCommand, Session};
use crate::viewer::handle_overlay;
use crate::viewer::input;
use crate::viewer::panels::{AppRequest, Interface};

/// The empty stage's hint: what to do first.
pub(super) const EMPTY_STAGE_HINT: &str = "Choose a BVH file, or drop one here";
/// Its text's colour, and the plate behind it that keeps it readable over the sky and the
/// floor alike.
pub(super) const HINT_TEXT_COLOR: egui::Color32 = egui::Color32::WHITE;
pub(super) const HINT_PLATE_COLOR: egui::Color32 =
    egui::Color32::from_rgba_premultiplied(16, 20, 28, 220);
/// The hint's size in points.
const HINT_FONT_SIZE: f32 = 20.0;

/// The hint on its plate in the middle of the view `rect`, a little above the horizon where
/// the floor is lightest; its text shrinks to fit a narrow view.
fn empty_stage_hint(ui: &Ui, rect: egui::Rect) {
    let padding = egui::vec2(18.0, 10.0);
    let painter = ui.painter_at(rect);
    let mut galley = painter.layout_no_wrap(
        EMPTY_STAGE_HINT.to_owned(),
        egui::FontId::proportional(HINT_FONT_SIZE),
        HINT_TEXT_COLOR,
    );
    let room = rect.width() - 2.0 * padding.x - 8.0;
    if galley.size().x > room && room > 0.0 {
        galley = painter.layout(
            EMPTY_STAGE_HINT.to_owned(),
            egui::FontId::proportional(HINT_FONT_SIZE),
            HINT_TEXT_COLOR,
            room,
        );
    }
    let centre = egui::pos2(rect.center().x, rect.top() + rect.height() * 0.4);
    let plate = egui::Rect::from_center_size(centre, galley.size() + 2.0 * padding);
    painter.rect_filled(plate, 8.0, HINT_PLATE_COLOR);
    painter.galley(plate.min + padding, galley, HINT_TEXT_COLOR);
}

impl Interface {
    /// The 3D view's area: mouse orbit, pan and zoom.
    pub(super) fn viewport_ui(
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
            commands.push(
                SelectionCommand::PickAt {
                    x: (pointer.x - rect.left()) / rect.width() * 2.0 - 1.0,
                    y: (pointer.y - rect.top()) / rect.height() * 2.0 - 1.0,
                }
                .into(),
            );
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
            empty_stage_hint(ui, rect);
        }
        rect
    }

    /// Files dragged over the window: a hint while they hover, a load when dropped.
    pub(super) fn dropped_files_ui(&mut self, ui: &mut Ui, app_requests: &mut Vec<AppRequest>) {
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
            app_requests.push(AppRequest::Load {
                paths: dropped,
                replace: !shift,
                discard_edits: false,
            });
        }
    }
}

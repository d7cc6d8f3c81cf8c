//! The characters panel on the left: each character's visibility, colour, scale (with the
//! unit guess), side offset, warnings, removal and what it is; the common height; and the
//! comparison of two takes.

use egui::Ui;

use crate::scene::placement::{MAX_DISPLAY_SCALE, MIN_DISPLAY_SCALE};
use crate::session::{CharactersCommand, Command, DisplayCommand, SelectionCommand, Session};
use crate::viewer::panels::Interface;
use crate::viewer::{editor_panel, labels, numbers};

/// Width of a character's colour swatch in the list, in points.
const SWATCH_WIDTH: f32 = 26.0;

impl Interface {
    /// The characters panel, at most `max_width` wide, remembering the width the user left
    /// it at.
    pub(super) fn characters_panel_ui(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        max_width: f32,
        commands: &mut Vec<Command>,
    ) {
        let id = egui::Id::new("characters");
        let range = super::CHARACTERS_PANEL_MIN_WIDTH.min(max_width)..=max_width;
        let held =
            super::hold_panel_width(ui.ctx(), id, self.characters_panel_width, range.clone());
        let panel = egui::Panel::left(id)
            .resizable(true)
            .default_size(held)
            .size_range(range)
            .show(ui, |ui| {
                ui.heading("Characters");
                if session.characters().is_empty() {
                    ui.weak("Nothing on stage. Choose or drop a BVH file.");
                }
                common_height_checkbox(ui, session, commands);
                egui::ScrollArea::vertical().show(ui, |ui| {
                    // Labels stop at the panel's edge, whatever row runs past it.
                    let room = labels::Room::of(ui);
                    for (index, character) in session.characters().iter().enumerate() {
                        ui.push_id(index, |ui| {
                            ui.horizontal(|ui| {
                                // A narrow swatch leaves the name room in a narrow panel.
                                ui.spacing_mut().interact_size.x = SWATCH_WIDTH;
                                let mut visible = character.visible;
                                if ui
                                    .checkbox(&mut visible, "")
                                    .on_hover_text("Show or hide")
                                    .changed()
                                {
                                    commands
                                        .push(CharactersCommand::SetVisible(index, visible).into());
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
                                    commands.push(
                                        CharactersCommand::SetColor(
                                            index,
                                            glam::Vec4::new(rgba.r(), rgba.g(), rgba.b(), 1.0),
                                        )
                                        .into(),
                                    );
                                }
                                self.character_name_ui(ui, session, index, room, commands);
                            });
                            scale_ui(ui, session, index, room, commands);
                            vertical_offset_ui(ui, session, index, commands);
                            ui.horizontal(|ui| {
                                ui.label("Offset");
                                let mut offset = character.side_offset;
                                let height = character.shown_height().max(f32::MIN_POSITIVE);
                                let drag = egui::DragValue::new(&mut offset)
                                    .speed(height * 0.01)
                                    .range(-10.0 * height..=10.0 * height);
                                if numbers::number_field(ui, drag, 2)
                                    .on_hover_text(
                                        "Sideways shift, in the view's units (after scaling)",
                                    )
                                    .changed()
                                {
                                    commands.push(
                                        CharactersCommand::SetSideOffset(index, offset).into(),
                                    );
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
                                    commands.push(CharactersCommand::RemoveCharacter(index).into());
                                }
                            });
                            let motion = &character.clip().motion;
                            labels::weak_line(
                                ui,
                                room,
                                format!(
                                    "{} joints · {} frames · {}",
                                    character
                                        .clip()
                                        .skeleton
                                        .joints()
                                        .iter()
                                        .filter(|joint| !joint.is_end_site)
                                        .count(),
                                    motion.frame_count(),
                                    crate::motion::frame_rate_text(motion.frame_time_secs())
                                ),
                            );
                            let up = character.up_description(session.up_override());
                            labels::weak_line(ui, room, up);
                            ui.separator();
                        });
                    }
                    crate::viewer::compare_panel::section_ui(ui, session, room, commands);
                });
            });
        // A panel held narrow by a narrow window keeps the width the user chose for later.
        super::remember_panel_width(
            &mut self.characters_panel_width,
            held,
            panel.response.rect.width(),
        );
    }

    /// A character's name, marked `•` while it has unsaved edits and highlighted while it is
    /// the one edited; a click makes it the one edited.
    fn character_name_ui(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        index: usize,
        room: labels::Room,
        commands: &mut Vec<Command>,
    ) {
        let character = &session.characters()[index];
        let active = session.active_character() == Some(index);
        let mut hover = match &character.path {
            Some(path) => format!("{}\n{}", character.name, path.display()),
            None => format!("{}\nNot saved to a file yet", character.name),
        };
        if character.document.is_dirty() {
            hover.push_str("\n• unsaved edits");
        }
        hover.push_str(if active {
            "\nThe character edited: the Edit panel, Save and Undo act on it"
        } else {
            "\nClick to edit this character"
        });
        let width = room.width(ui) - 2.0 * ui.spacing().button_padding.x;
        let label = editor_panel::fitted_character_label(ui, session, index, false, width);
        if ui
            .add(egui::Button::selectable(active, label))
            .on_hover_text(hover)
            .clicked()
            && !active
        {
            commands.push(SelectionCommand::SetActiveCharacter(index).into());
        }
    }
}

/// The common-height checkbox (also in the View menu).
pub(super) fn common_height_checkbox(ui: &mut Ui, session: &Session, commands: &mut Vec<Command>) {
    let mut common = session.common_height();
    if ui
        .checkbox(&mut common, "Common height")
        .on_hover_text(
            "Show every character as tall as the first (each then at its Scale); display only, \
             saving never rescales. On by itself when the heights differ by more than 3 times.",
        )
        .changed()
    {
        commands.push(DisplayCommand::SetCommonHeight(common).into());
    }
}

/// A character's Scale, the unit its file seems to be in, and the scale it is shown at when
/// the common height changes it.
fn scale_ui(
    ui: &mut Ui,
    session: &Session,
    index: usize,
    room: labels::Room,
    commands: &mut Vec<Command>,
) {
    let character = &session.characters()[index];
    ui.horizontal(|ui| {
        ui.label("Scale");
        let mut scale = character.scale;
        let drag = egui::DragValue::new(&mut scale)
            .speed(character.scale * 0.005)
            .range(MIN_DISPLAY_SCALE..=MAX_DISPLAY_SCALE)
            .max_decimals(4);
        if numbers::whole_number_field(ui, drag)
            .on_hover_text("Display scale; saving never rescales")
            .changed()
        {
            commands.push(CharactersCommand::SetScale(index, scale).into());
        }
        let units = format!("units: {}", character.unit_guess.name());
        labels::weak_line(ui, room, units).on_hover_text(format!(
            "Guessed from its height, {:.3} in the file's units",
            character.height
        ));
    });
    if session.common_height() && character.display_scale() != character.scale {
        labels::weak_line(
            ui,
            room,
            format!(
                "shown ×{:.4} for the common height",
                character.display_scale()
            ),
        );
    }
}

/// A character's vertical offset, which stands it on the floor, and Drop to floor.
fn vertical_offset_ui(ui: &mut Ui, session: &Session, index: usize, commands: &mut Vec<Command>) {
    let character = &session.characters()[index];
    ui.horizontal(|ui| {
        ui.label("Up");
        let mut offset = character.shown_vertical_offset();
        let height = character.shown_height().max(f32::MIN_POSITIVE);
        let drag = egui::DragValue::new(&mut offset)
            .speed(height * 0.005)
            .range(-10.0 * height..=10.0 * height);
        if numbers::number_field(ui, drag, 2)
            .on_hover_text(
                "Vertical offset, in the view's units: what stands it on the floor (where its \
                 feet rest over the clip at y = 0); display only, saving never moves anything",
            )
            .changed()
        {
            commands.push(CharactersCommand::SetVerticalOffset(index, offset).into());
        }
        if ui
            .button("Drop to floor")
            .on_hover_text(
                "Stand it on the floor again: where its feet rest over the clip (its edits \
                 included), or its lowest joint when it has no feet, goes to the floor",
            )
            .clicked()
        {
            commands.push(CharactersCommand::DropToFloor(index).into());
        }
    });
}

//! The Edit panel's Pins section: pinning the selected joint where it is, every pin of the
//! active character with its frames, blends and chain to edit or remove, and baking them
//! into keys.

use egui::Ui;

use crate::edit::EditCommand;
use crate::motion::JointId;
use crate::session::{Command, EditingCommand, Session};
use crate::viewer::numbers;

/// Draws the Pins section for `character`, with `selected` its selected joint.
pub fn show(
    ui: &mut Ui,
    session: &Session,
    character: usize,
    selected: Option<JointId>,
    commands: &mut Vec<Command>,
) {
    let state = &session.characters()[character];
    let document = &state.document;
    let pins = document.pins();
    let title = if pins.is_empty() {
        "Pins".to_owned()
    } else {
        format!("Pins ({})", pins.len())
    };
    egui::CollapsingHeader::new(title)
        .id_salt("pins section")
        .default_open(false)
        .show(ui, |ui| {
            ui.horizontal_wrapped(|ui| {
                let frames = session.playback_range_of(character);
                let pinnable =
                    selected.filter(|&joint| document.skeleton().ancestors(joint).next().is_some());
                let help = if frames.is_some() {
                    "Hold the selected joint where it is now over the playback range, turning \
                     the IK chain above it"
                } else {
                    "Hold the selected joint where it is now from this frame to the next key \
                     (a second when none follows), turning the IK chain above it"
                };
                if ui
                    .add_enabled(pinnable.is_some(), egui::Button::new("📌 Pin selected"))
                    .on_hover_text(help)
                    .on_disabled_hover_text("Select a joint below the root to pin it")
                    .clicked()
                    && let Some(joint) = pinnable
                {
                    commands.push(
                        EditingCommand::PinJoint {
                            character,
                            joint,
                            frames,
                        }
                        .into(),
                    );
                }
                if ui
                    .add_enabled(!pins.is_empty(), egui::Button::new("Bake into keys"))
                    .on_hover_text(
                        "Turn every pin into keys on its chain and remove the pins (one undo \
                         step; saving keeps pins as shown either way)",
                    )
                    .clicked()
                {
                    commands.push(edit(character, EditCommand::BakePins));
                }
            });
            if pins.is_empty() {
                ui.weak("A pinned joint stays put while the body moves; it eases in and out.");
                return;
            }
            let last_frame = document.frame_count().saturating_sub(1);
            egui::Grid::new("pins")
                .num_columns(5)
                .striped(true)
                .show(ui, |ui| {
                    ui.strong("Joint");
                    ui.strong("Frames");
                    ui.strong("Blend in / out");
                    ui.strong("Chain");
                    ui.label("");
                    ui.end_row();
                    for (index, pin) in pins.iter().enumerate() {
                        ui.label(document.joint_name(pin.joint).unwrap_or_default());
                        let mut changed = pin.clone();
                        let mut last = pin.frames.end.saturating_sub(1);
                        let mut first = pin.frames.start;
                        // A drag on any field is one undo step.
                        let mut fields: Vec<egui::Response> = Vec::new();
                        ui.horizontal(|ui| {
                            fields.push(numbers::whole_number_field(
                                ui,
                                egui::DragValue::new(&mut first).range(0..=last),
                            ));
                            ui.label("–");
                            fields.push(numbers::whole_number_field(
                                ui,
                                egui::DragValue::new(&mut last).range(first..=last_frame),
                            ));
                        });
                        changed.frames = first..last + 1;
                        ui.horizontal(|ui| {
                            fields.push(numbers::whole_number_field(
                                ui,
                                egui::DragValue::new(&mut changed.blend_in_frames).range(0..=240),
                            ));
                            ui.label("/");
                            fields.push(numbers::whole_number_field(
                                ui,
                                egui::DragValue::new(&mut changed.blend_out_frames).range(0..=240),
                            ));
                        });
                        let above = document.skeleton().ancestors(pin.joint).count().max(1);
                        fields.push(numbers::whole_number_field(
                            ui,
                            egui::DragValue::new(&mut changed.bones)
                                .range(1..=above.min(crate::edit::ik::MAX_CHAIN_BONES))
                                .suffix(" bones"),
                        ));
                        if fields.iter().any(egui::Response::drag_started) {
                            commands.push(EditingCommand::BeginEditGroup(character).into());
                        }
                        if ui
                            .small_button("🗑")
                            .on_hover_text("Remove this pin")
                            .clicked()
                        {
                            commands.push(edit(character, EditCommand::RemovePin { index }));
                        } else if changed != *pin {
                            commands.push(edit(
                                character,
                                EditCommand::SetPin {
                                    index,
                                    pin: changed,
                                },
                            ));
                        }
                        if fields.iter().any(egui::Response::drag_stopped) {
                            commands.push(EditingCommand::EndEditGroup(character).into());
                        }
                        ui.end_row();
                    }
                });
        });
}

/// `command` on `character`'s document.
fn edit(character: usize, command: EditCommand) -> Command {
    EditingCommand::Edit { character, command }.into()
}

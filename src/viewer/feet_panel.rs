//! The Edit panel's Feet section: finding the active character's foot contacts with their
//! thresholds, choosing the feet, per foot its contacts and sliding (before and after a
//! clean-up), the selected contact's frames, and fixing foot sliding over a choice of feet and
//! frames.

use egui::Ui;

use crate::edit::cleanup::{CleanupSettings, PinAt};
use crate::motion::JointId;
use crate::motion::contacts::ContactSettings;
use crate::session::{
    CharacterFeet, Command, ContactId, FeetCommand, FixSliding, Session, foot_color_srgb,
};
use crate::viewer::numbers;

/// How the next clean-up is asked for: the interface's own choices until the button is
/// pressed.
#[derive(Clone, Copy, Debug, PartialEq)]
struct FixChoices {
    blend_frames: usize,
    pin: PinAt,
    only_selected_foot: bool,
    only_range: bool,
    fix_ground: bool,
}

impl Default for FixChoices {
    fn default() -> FixChoices {
        let defaults = CleanupSettings::default();
        FixChoices {
            blend_frames: defaults.blend_frames,
            pin: defaults.pin,
            only_selected_foot: false,
            only_range: false,
            fix_ground: defaults.fix_ground,
        }
    }
}

/// Draws the Feet section for `character`, with `selected` its selected joint.
pub fn show(
    ui: &mut Ui,
    session: &Session,
    character: usize,
    selected: Option<JointId>,
    commands: &mut Vec<Command>,
) {
    let feet = session.feet(character);
    egui::CollapsingHeader::new("Feet: contacts and sliding")
        .id_salt("feet section")
        .default_open(false)
        .show(ui, |ui| {
            ui.horizontal_wrapped(|ui| {
                let label = if feet.is_some() {
                    "Find again"
                } else {
                    "Find contacts"
                };
                if ui
                    .button(label)
                    .on_hover_text(
                        "Find the frames each foot rests on the ground: low and nearly still",
                    )
                    .clicked()
                {
                    let settings = feet.map_or_else(ContactSettings::default, |feet| feet.settings);
                    commands.push(
                        FeetCommand::FindContacts {
                            character,
                            settings,
                        }
                        .into(),
                    );
                }
                if feet.is_some()
                    && ui
                        .button("Clear")
                        .on_hover_text("Forget the contacts (bars and footprints)")
                        .clicked()
                {
                    commands.push(FeetCommand::ClearContacts(character).into());
                }
                if let Some(joint) = selected {
                    let is_foot = feet.is_some_and(|feet| {
                        feet.contacts.feet.iter().any(|foot| foot.joint == joint)
                    });
                    let text = if is_foot {
                        "Not a foot"
                    } else {
                        "Use as a foot"
                    };
                    if ui
                        .button(text)
                        .on_hover_text("Add the selected joint to the feet, or take it out")
                        .clicked()
                    {
                        commands.push(FeetCommand::ToggleFoot { character, joint }.into());
                    }
                }
            });
            let Some(feet) = feet else {
                ui.weak(
                    "Feet and ankles are found by name; contacts show as bars under the \
                     timeline and footprints on the floor.",
                );
                return;
            };
            thresholds(ui, character, feet, commands);
            foot_table(ui, session, character, feet, commands);
            selected_contact(ui, session, character, feet, commands);
            ui.separator();
            fix_row(ui, session, character, feet, commands);
        });
}

/// The thresholds contacts were found with; changing one finds them again.
fn thresholds(ui: &mut Ui, character: usize, feet: &CharacterFeet, commands: &mut Vec<Command>) {
    let mut settings = feet.settings;
    let mut band_percent = f64::from(settings.height_band) * 100.0;
    let mut speed_percent = f64::from(settings.speed_limit) * 100.0;
    let mut changed = false;
    ui.horizontal_wrapped(|ui| {
        ui.label("Within");
        changed |= numbers::number_field(
            ui,
            egui::DragValue::new(&mut band_percent)
                .range(0.1..=20.0)
                .speed(0.05)
                .suffix(" %"),
            1,
        )
        .on_hover_text("Of the height above the ground (3 %: about 5 cm on a person)")
        .changed();
        ui.label("of the ground, slower than");
        changed |= numbers::number_field(
            ui,
            egui::DragValue::new(&mut speed_percent)
                .range(1.0..=200.0)
                .speed(0.5)
                .suffix(" %"),
            0,
        )
        .on_hover_text("Of the height per second across the floor")
        .changed();
        ui.label("of the height per second");
    });
    if changed {
        settings.height_band = (band_percent / 100.0) as f32;
        settings.speed_limit = (speed_percent / 100.0) as f32;
        commands.push(
            FeetCommand::FindContacts {
                character,
                settings,
            }
            .into(),
        );
    }
}

/// `1.234 (0.73 %)`: a sliding speed in file units per second, and in heights per second.
fn speed_text(speed: f32, height: f32) -> String {
    let share = if height > 0.0 {
        100.0 * speed / height
    } else {
        0.0
    };
    format!(
        "{} ({} %)",
        numbers::fixed(f64::from(speed), 3),
        numbers::fixed(f64::from(share), 2)
    )
}

/// Per foot: its colour and name, contacts, sliding, and after a clean-up what it became;
/// then the same of its toe point.
fn foot_table(
    ui: &mut Ui,
    session: &Session,
    character: usize,
    feet: &CharacterFeet,
    commands: &mut Vec<Command>,
) {
    let document = &session.characters()[character].document;
    let height = feet.contacts.height;
    let frame = session.character_frame(character).unwrap_or(0);
    let sliding_help = "Mean speed across the floor over the contact frames, in file units per \
                        second (and in heights per second)";
    egui::Grid::new("feet table")
        .num_columns(5)
        .striped(true)
        .show(ui, |ui| {
            ui.strong("Foot");
            ui.strong("Contacts");
            ui.strong("Sliding").on_hover_text(sliding_help);
            ui.strong("After fix")
                .on_hover_text("The sliding left after the last Fix foot sliding");
            ui.label("");
            ui.end_row();
            for (index, foot) in feet.contacts.feet.iter().enumerate() {
                let [r, g, b] = foot_color_srgb(index);
                ui.horizontal(|ui| {
                    ui.colored_label(egui::Color32::from_rgb(r, g, b), "■");
                    ui.label(document.joint_name(foot.joint).unwrap_or_default());
                });
                ui.label(foot.spans.len().to_string());
                let fixed = session
                    .last_cleanup(character)
                    .and_then(|report| report.feet.iter().find(|fixed| fixed.joint == foot.joint));
                let before = fixed.map_or(foot.sliding, |fixed| fixed.sliding_before);
                ui.label(speed_text(before, height))
                    .on_hover_text(sliding_help);
                match fixed {
                    Some(fixed) => ui.label(speed_text(fixed.sliding_after, height)),
                    None => ui.weak("–"),
                };
                if ui
                    .small_button("+")
                    .on_hover_text("Add a contact of this foot at the frame shown")
                    .clicked()
                {
                    let length = feet.settings.min_frames.max(1) * 3;
                    commands.push(
                        FeetCommand::AddContact {
                            character,
                            foot: index,
                            frames: frame..frame.saturating_add(length),
                        }
                        .into(),
                    );
                }
                ui.end_row();
                // The foot's toe point: its own contacts, and its sliding before and after.
                if let Some(toe) = &foot.toe {
                    let toe_name = document.joint_name(toe.joint).unwrap_or_default();
                    ui.horizontal(|ui| {
                        ui.add_space(14.0);
                        ui.label(format!("toe {toe_name}"));
                    })
                    .response
                    .on_hover_text(
                        "The foot's toe point (its toe joint, or its End Site): where it rests \
                         and how much it slides then",
                    );
                    ui.label(toe.spans.len().to_string());
                    let fixed_toe = fixed.and_then(|fixed| fixed.toe.as_ref());
                    let before = fixed_toe.map_or(toe.sliding, |fixed| fixed.sliding_before);
                    ui.label(speed_text(before, height))
                        .on_hover_text(sliding_help);
                    match fixed_toe {
                        Some(fixed) => ui.label(speed_text(fixed.sliding_after, height)),
                        None => ui.weak("–"),
                    };
                    ui.label("");
                    ui.end_row();
                }
            }
        });
    ui.weak("Sliding: units per second (% of the height per second).");
    if let Some(ground) = session
        .last_cleanup(character)
        .and_then(|report| report.ground.as_ref())
    {
        ui.label(format!(
            "Below the floor: {} frames before the fix, {} after (the root raised on {})",
            ground.frames_below_before, ground.frames_below_after, ground.root_frames
        ));
    }
}

/// The selected contact's frames, to trim, and Delete.
fn selected_contact(
    ui: &mut Ui,
    session: &Session,
    character: usize,
    feet: &CharacterFeet,
    commands: &mut Vec<Command>,
) {
    let Some((id, span)) = feet.selected.and_then(|id| Some((id, feet.span(id)?))) else {
        ui.weak("Click a bar under the timeline to select a contact; drag its ends to trim it.");
        return;
    };
    let document = &session.characters()[character].document;
    let name = document
        .joint_name(feet.contacts.feet[id.foot].joint)
        .unwrap_or_default();
    let last_frame = document.frame_count().saturating_sub(1);
    ui.horizontal_wrapped(|ui| {
        ui.label(format!("{name} rests on frames"));
        let mut first = span.start;
        let mut last = span.end.saturating_sub(1);
        let first_changed =
            numbers::whole_number_field(ui, egui::DragValue::new(&mut first).range(0..=last))
                .changed();
        ui.label("to");
        let last_changed = numbers::whole_number_field(
            ui,
            egui::DragValue::new(&mut last).range(first..=last_frame),
        )
        .changed();
        if first_changed || last_changed {
            commands.push(
                FeetCommand::SetContactFrames {
                    character,
                    contact: id,
                    frames: first..last + 1,
                }
                .into(),
            );
        }
        if ui
            .button("Delete")
            .on_hover_text("Delete this contact")
            .clicked()
        {
            commands.push(
                FeetCommand::DeleteContact {
                    character,
                    contact: id,
                }
                .into(),
            );
        }
    });
}

/// The clean-up's choices and its button.
fn fix_row(
    ui: &mut Ui,
    session: &Session,
    character: usize,
    feet: &CharacterFeet,
    commands: &mut Vec<Command>,
) {
    let id = ui.id().with("fix choices");
    let mut choices: FixChoices = ui.data(|data| data.get_temp(id)).unwrap_or_default();
    ui.horizontal_wrapped(|ui| {
        ui.label("Blend");
        numbers::whole_number_field(
            ui,
            egui::DragValue::new(&mut choices.blend_frames)
                .range(0..=120)
                .suffix(" frames"),
        )
        .on_hover_text("Frames over which each pin eases in before a contact and out after it");
        ui.label("Pin at");
        ui.selectable_value(&mut choices.pin, PinAt::Average, "average")
            .on_hover_text("Where the foot is on average over the contact");
        ui.selectable_value(&mut choices.pin, PinAt::Start, "start")
            .on_hover_text("Where the foot is when the contact starts");
    });
    let selected_foot = feet.selected.map(|ContactId { foot, .. }| foot);
    let range = session.clock().range();
    ui.horizontal_wrapped(|ui| {
        // A choice that cannot apply shows unticked, as the fix will treat it.
        ui.add_enabled_ui(selected_foot.is_some(), |ui| {
            let mut on = choices.only_selected_foot && selected_foot.is_some();
            if ui
                .checkbox(&mut on, "Selected contact's foot only")
                .changed()
            {
                choices.only_selected_foot = on;
            }
        });
        ui.add_enabled_ui(range.is_some(), |ui| {
            let mut on = choices.only_range && range.is_some();
            if ui
                .checkbox(&mut on, "Playback range only")
                .on_disabled_hover_text("Set a range with I and O first")
                .changed()
            {
                choices.only_range = on;
            }
        });
        ui.checkbox(&mut choices.fix_ground, "Fix the ground")
            .on_hover_text(
                "Also lift feet and toes that go below the floor with the legs (the root only \
             where a leg cannot reach)",
            );
    });
    ui.data_mut(|data| data.insert_temp(id, choices));
    let feet_chosen = selected_foot
        .filter(|_| choices.only_selected_foot)
        .map(|foot| vec![foot]);
    let frames = session
        .playback_range_of(character)
        .filter(|_| choices.only_range);
    if ui
        .button("Fix foot sliding")
        .on_hover_text(
            "Pin each foot where it rests over each contact by leg IK, easing in and out: keys \
             on the legs only, one undo step",
        )
        .clicked()
    {
        commands.push(
            FeetCommand::FixSliding {
                character,
                fix: FixSliding {
                    feet: feet_chosen,
                    frames,
                    settings: CleanupSettings {
                        blend_frames: choices.blend_frames,
                        pin: choices.pin,
                        fix_ground: choices.fix_ground,
                        ..CleanupSettings::default()
                    },
                },
            }
            .into(),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sliding_reads_in_units_and_heights_per_second() {
        assert_eq!(speed_text(1.7, 170.0), "1.700 (1.00 %)");
        assert_eq!(speed_text(0.0, 0.0), "0.000 (0.00 %)");
    }
}

//! The editor's panel on the right: the joint hierarchy of the active character, and an
//! inspector for the selected joint with its channels (captured value, edit, result), keys at
//! the current frame, auto-key, undo and redo, the document's falloff, pins, and the feet's
//! contacts and clean-up.

use egui::Ui;

use crate::edit::keys::{DEFAULT_FALLOFF_SECS, MAX_FALLOFF_SECS};
use crate::edit::{EditCommand, Falloff, FrameFalloff, Interpolation};
use crate::motion::{Channel, JointId};
use crate::session::{Command, HandleMode, Session};
use crate::session::{EditingCommand, PlaybackCommand, SelectionCommand};
use crate::viewer::{curves_panel, feet_panel, joint_tree, numbers, pins_panel, skeleton_panel};

/// Draws the panel for `session`'s active character.
pub fn show(ui: &mut Ui, session: &Session, commands: &mut Vec<Command>) {
    let Some(character) = session.active_character() else {
        ui.heading("Edit");
        ui.weak("Open a file to edit it.");
        return;
    };
    heading(ui, session, character, commands);
    let state = &session.characters()[character];
    let selected = session
        .draw()
        .selected
        .filter(|(index, _)| *index == character)
        .map(|(_, joint)| joint);
    ui.horizontal_wrapped(|ui| {
        let document = &state.document;
        if ui
            .add_enabled(document.can_undo(), egui::Button::new("⟲ Undo"))
            .on_hover_text(format!("Undo the last change to {} (Ctrl+Z)", state.name))
            .on_disabled_hover_text(format!("No change to {} to undo", state.name))
            .clicked()
        {
            commands.push(EditingCommand::Undo.into());
        }
        if ui
            .add_enabled(document.can_redo(), egui::Button::new("⟳ Redo"))
            .on_hover_text(format!(
                "Redo the change to {} undone last (Ctrl+Shift+Z or Ctrl+Y)",
                state.name
            ))
            .on_disabled_hover_text(format!("No change to {} to redo", state.name))
            .clicked()
        {
            commands.push(EditingCommand::Redo.into());
        }
        let mut auto_key = session.auto_key();
        if ui
            .checkbox(&mut auto_key, "Auto-key")
            .on_hover_text("Key every change at once")
            .changed()
        {
            commands.push(EditingCommand::SetAutoKey(auto_key).into());
        }
    });
    ui.horizontal_wrapped(|ui| {
        let mut mirror = session.mirror();
        if ui
            .checkbox(&mut mirror, "Mirror L/R")
            .on_hover_text(
                "Give the joint on the other side (Left/Right names) the same change, mirrored",
            )
            .changed()
        {
            commands.push(EditingCommand::SetMirror(mirror).into());
        }
        ui.separator();
        ui.label("Handle");
        let mut mode = session.handle_mode();
        ui.selectable_value(&mut mode, HandleMode::Rotate, "Rotate")
            .on_hover_text(
                "R: rings on the selected joint; the outer ring turns it about the view, a \
                 coloured ring turns one channel",
            );
        ui.selectable_value(&mut mode, HandleMode::Offset, "Offset")
            .on_hover_text("G: arrows on the selected joint that move its offset along an axis");
        ui.selectable_value(&mut mode, HandleMode::Ik, "IK")
            .on_hover_text(
                "A grip on the selected joint: drag it across the view and the chain above it \
             follows by inverse kinematics (keyed with K, or at once with Auto-key)",
            );
        ui.selectable_value(&mut mode, HandleMode::Off, "Off")
            .on_hover_text("H: no handle");
        if mode != session.handle_mode() {
            commands.push(EditingCommand::SetHandleMode(mode).into());
        }
        if mode == HandleMode::Ik {
            let mut bones = session.ik_bones();
            let unit = if bones == 1 { " bone" } else { " bones" };
            if numbers::whole_number_field(
                ui,
                egui::DragValue::new(&mut bones)
                    .range(1..=crate::edit::ik::MAX_CHAIN_BONES)
                    .prefix("chain ")
                    .suffix(unit),
            )
            .on_hover_text(
                "Bones above the joint that turn: 2 for a leg or an arm (solved exactly), more \
                 for a spine or a tail ([ and ] while the IK handle is on)",
            )
            .changed()
            {
                commands.push(EditingCommand::SetIkBones(bones).into());
            }
            let mut include_root = session.ik_includes_root();
            if ui
                .checkbox(&mut include_root, "Root")
                .on_hover_text(
                    "Let the chain turn the root (the hips) too, so that the whole body swings; \
                     off, it stops at the joint below the root (a knee's 2 bones turn the thigh)",
                )
                .changed()
            {
                commands.push(EditingCommand::SetIkIncludesRoot(include_root).into());
            }
            if let Some(joint) = selected
                && session.ik_chain_bones(character, joint) == 0
            {
                let is_root = state.document.skeleton().joint(joint).parent.is_none();
                ui.weak(if is_root {
                    "A root has no chain above it"
                } else {
                    "Only the root is above it: tick Root to turn it"
                });
            }
        }
    });
    falloff(ui, session, character, commands);
    if let Some(error) = session.last_edit_error() {
        ui.colored_label(ui.visuals().error_fg_color, error);
    }
    ui.separator();
    let tree_height = ui.available_height() * 0.45;
    joint_tree::joint_tree_ui(ui, session, character, selected, tree_height, commands);
    skeleton_panel::clip_row(ui, session, character, commands);
    ui.separator();
    // The inspector, then the pins and the feet, scrolling together below the tree.
    egui::ScrollArea::both()
        .id_salt("inspector")
        .show(ui, |ui| {
            if let Some(joint) = selected {
                inspector(ui, session, character, joint, commands);
            } else {
                ui.weak("Select a joint in the tree to edit its channels.");
            }
            ui.separator();
            pins_panel::show(ui, session, character, selected, commands);
            feet_panel::show(ui, session, character, selected, commands);
            curves_panel::show(ui, session, character, selected, commands);
        });
}

/// `Edit ■ walk.bvh •`: the character edited, in its colour, with `•` while it has unsaved
/// edits; with several on stage, a list to edit another.
fn heading(ui: &mut Ui, session: &Session, character: usize, commands: &mut Vec<Command>) {
    ui.horizontal(|ui| {
        ui.heading("Edit");
        let characters = session.characters();
        if characters.len() > 1 {
            let mut chosen = character;
            let room = crate::viewer::labels::combo_text_room(ui);
            egui::ComboBox::from_id_salt("edited character")
                .selected_text(fitted_character_label(ui, session, character, true, room))
                .show_ui(ui, |ui| {
                    for index in 0..characters.len() {
                        ui.selectable_value(
                            &mut chosen,
                            index,
                            character_label(session, index, true),
                        );
                    }
                })
                .response
                .on_hover_text(format!(
                    "{}\nThe character the Edit panel, Save and Undo act on",
                    characters[character].name
                ));
            if chosen != character {
                commands.push(SelectionCommand::SetActiveCharacter(chosen).into());
            }
        } else {
            let room = ui.available_width();
            ui.label(fitted_character_label(ui, session, character, true, room))
                .on_hover_text(&characters[character].name);
        }
    });
}

/// A character's name, after a square of its colour when `swatch`, with `•` while it has
/// unsaved edits.
pub fn character_label(session: &Session, character: usize, swatch: bool) -> egui::WidgetText {
    let Some(state) = session.characters().get(character) else {
        return egui::WidgetText::default();
    };
    label_job(state, swatch, &state.name).into()
}

/// [`character_label`] in at most `max_width` points: a name too long loses its end to `…`,
/// and the swatch and the unsaved mark stay.
pub fn fitted_character_label(
    ui: &Ui,
    session: &Session,
    character: usize,
    swatch: bool,
    max_width: f32,
) -> egui::WidgetText {
    let Some(state) = session.characters().get(character) else {
        return egui::WidgetText::default();
    };
    let width = |job: egui::text::LayoutJob| ui.fonts_mut(|fonts| fonts.layout_job(job)).size().x;
    let whole = label_job(state, swatch, &state.name);
    if width(whole.clone()) <= max_width {
        return whole.into();
    }
    // The longest start of the name that fits with the ellipsis (found by halving: a few
    // layouts, however long the name).
    let shortened = |count: usize| {
        let end = state
            .name
            .char_indices()
            .nth(count)
            .map_or(state.name.len(), |(at, _)| at);
        label_job(state, swatch, &format!("{}…", &state.name[..end]))
    };
    let (mut fits, mut too_long) = (0, state.name.chars().count());
    while too_long - fits > 1 {
        let middle = (fits + too_long) / 2;
        if width(shortened(middle)) <= max_width {
            fits = middle;
        } else {
            too_long = middle;
        }
    }
    shortened(fits).into()
}

/// The label's text: the swatch in the character's colour, `name`, and the unsaved mark.
fn label_job(
    state: &crate::session::CharacterState,
    swatch: bool,
    name: &str,
) -> egui::text::LayoutJob {
    let color = state.color;
    let own_color = egui::Color32::from(egui::Rgba::from_rgb(color.x, color.y, color.z));
    let mut job = egui::text::LayoutJob::default();
    let style = egui::TextFormat {
        font_id: egui::FontId::proportional(14.0),
        color: own_color,
        ..Default::default()
    };
    if swatch {
        job.append("■ ", 0.0, style.clone());
    }
    let name = if state.document.is_dirty() {
        format!("{name} •")
    } else {
        name.to_owned()
    };
    job.append(
        &name,
        0.0,
        egui::TextFormat {
            color: egui::Color32::PLACEHOLDER,
            ..style
        },
    );
    job
}

/// Decimals of the falloff's time in seconds: a frame at 120 fps is 0.008 s.
const FALLOFF_DECIMALS: usize = 3;

/// The document's falloff as a time in seconds, the frames it covers in this clip beside it, or
/// Hold; a drag on the time is one undo step.
fn falloff(ui: &mut Ui, session: &Session, character: usize, commands: &mut Vec<Command>) {
    let document = &session.characters()[character].document;
    let current = document.falloff();
    let frame_time_secs = document.captured().motion.frame_time_secs();
    ui.horizontal(|ui| {
        ui.label("Falloff").on_hover_text(
            "How a change fades back to the capture before the first and after the last key: \
             over a time (the frames it covers in this clip beside it; at another Frame Time \
             it covers other frames, the same time), or held with Hold",
        );
        let mut hold = current == Falloff::Hold;
        let mut secs = match current {
            Falloff::Seconds(secs) => secs,
            Falloff::Frames(frames) => frames as f64 * frame_time_secs,
            Falloff::Hold => DEFAULT_FALLOFF_SECS,
        };
        let shown_secs = secs;
        let response = ui
            .add_enabled_ui(!hold, |ui| {
                numbers::number_field(
                    ui,
                    egui::DragValue::new(&mut secs)
                        .range(0.0..=MAX_FALLOFF_SECS)
                        .speed(0.005)
                        .suffix(" s")
                        .update_while_editing(false),
                    FALLOFF_DECIMALS,
                )
            })
            .inner;
        if !hold {
            let frames = match document.falloff_frames() {
                FrameFalloff::Frames(frames) => frames,
                FrameFalloff::Hold => 0,
            };
            ui.weak(format!(
                "{frames} {}",
                if frames == 1 { "frame" } else { "frames" }
            ))
            .on_hover_text(format!(
                "The frames the falloff reaches in this clip, at {}",
                crate::motion::frame_rate_text(frame_time_secs)
            ));
        }
        if response.drag_started() {
            commands.push(EditingCommand::BeginEditGroup(character).into());
        }
        // Text typed into the field marks it changed before Enter sets the value.
        let mut changed = response.changed() && secs.to_bits() != shown_secs.to_bits();
        changed |= ui.checkbox(&mut hold, "Hold").changed();
        if changed {
            let falloff = if hold {
                Falloff::Hold
            } else {
                Falloff::Seconds(secs)
            };
            commands.push(
                EditingCommand::Edit {
                    character,
                    command: EditCommand::SetFalloff(falloff),
                }
                .into(),
            );
        }
        if response.drag_stopped() {
            commands.push(EditingCommand::EndEditGroup(character).into());
        }
    });
}

fn inspector(
    ui: &mut Ui,
    session: &Session,
    character: usize,
    joint: JointId,
    commands: &mut Vec<Command>,
) {
    let state = &session.characters()[character];
    let skeleton = &state.clip().skeleton;
    let document = &state.document;
    let Some(frame) = session.character_frame(character) else {
        return;
    };
    let description = skeleton.joint(joint);
    let name = document.joint_name(joint).unwrap_or_default().to_owned();
    ui.heading(&name);
    let parent = description
        .parent
        .and_then(|parent| document.joint_name(parent))
        .unwrap_or("none (a root)");
    ui.label(format!("Parent: {parent}"));
    // A pin turning this joint now shows in the view on top of the values below.
    let pinned_by = document.pins().iter().find(|pin| {
        pin.weight_at(frame) > 0.0
            && skeleton
                .chain_from(pin.joint, pin.bones)
                .any(|chained| chained == joint)
    });
    if let Some(pin) = pinned_by {
        ui.colored_label(
            ui.visuals().warn_fg_color,
            format!(
                "📌 Turned now by the pin on {}: the view shows it on top of these values",
                document.joint_name(pin.joint).unwrap_or_default()
            ),
        );
    }
    let target = skeleton_panel::JointTarget {
        session,
        character,
        joint,
    };
    skeleton_panel::offset_row(ui, target, commands);
    let rename_id = ui.make_persistent_id(("rename", character, joint.0));
    let mut new_name = ui
        .data_mut(|data| data.get_temp::<String>(rename_id))
        .unwrap_or_else(|| name.clone());
    ui.horizontal(|ui| {
        ui.label("Name");
        let response = ui.text_edit_singleline(&mut new_name);
        if response.lost_focus() && new_name != name {
            commands.push(
                EditingCommand::Edit {
                    character,
                    command: EditCommand::RenameJoint {
                        joint,
                        name: new_name.clone(),
                    },
                }
                .into(),
            );
        }
        if response.has_focus() {
            ui.data_mut(|data| data.insert_temp(rename_id, new_name.clone()));
        } else {
            ui.data_mut(|data| data.remove::<String>(rename_id));
        }
    });
    ui.horizontal(|ui| {
        let keyed: Vec<usize> = document
            .keys_of_joint(joint)
            .flat_map(|(_, keys)| keys.keys().iter().map(|key| key.frame))
            .collect();
        let previous = keyed.iter().copied().filter(|&key| key < frame).max();
        let next = keyed.iter().copied().filter(|&key| key > frame).min();
        let to_timeline = |key: usize| {
            let scale = state.clip().motion.frame_time_secs() / session.frame_time_secs();
            (key as f64 * scale).round() as usize
        };
        if ui
            .add_enabled(previous.is_some(), egui::Button::new("◀ key"))
            .on_hover_text("Previous key of this joint")
            .clicked()
            && let Some(key) = previous
        {
            commands.push(PlaybackCommand::SeekFrame(to_timeline(key)).into());
        }
        ui.label(frame_label(session, character, frame));
        if ui
            .add_enabled(next.is_some(), egui::Button::new("key ▶"))
            .on_hover_text("Next key of this joint")
            .clicked()
            && let Some(key) = next
        {
            commands.push(PlaybackCommand::SeekFrame(to_timeline(key)).into());
        }
    });
    let first = skeleton.first_channel(joint);
    egui::Grid::new(("channels", character, joint.0))
        .striped(true)
        .num_columns(5)
        .show(ui, |ui| {
            ui.strong("channel");
            ui.strong("captured");
            ui.strong("edit");
            ui.strong("result");
            ui.strong("key");
            ui.end_row();
            for (offset, channel) in description.channels.iter().enumerate() {
                channel_row(
                    ui,
                    session,
                    character,
                    first + offset,
                    *channel,
                    frame,
                    commands,
                );
            }
        });
    ui.horizontal(|ui| {
        let has_tweaks = session
            .tweaks()
            .is_some_and(|tweaks| tweaks.character == character && !tweaks.values.is_empty());
        if ui
            .add_enabled(has_tweaks, egui::Button::new("Key (K)"))
            .on_hover_text("Key the changed channels at this frame")
            .clicked()
        {
            commands.push(EditingCommand::KeyTweaks.into());
        }
        if ui
            .button("Key all channels")
            .on_hover_text("Key every channel of this joint at this frame")
            .clicked()
        {
            commands.push(EditingCommand::KeyJoint { character, joint }.into());
        }
        if has_tweaks && ui.button("Discard").clicked() {
            commands.push(EditingCommand::DiscardTweaks.into());
        }
    });
    skeleton_panel::section(ui, target, commands);
}

/// `Frame 12`, or when the character's frames are not the timeline's (another Frame Time than
/// the first character's), `Frame 12 of walk.bvh (timeline 24)`.
fn frame_label(session: &Session, character: usize, frame: usize) -> String {
    let state = &session.characters()[character];
    let own_frame_time_secs = state.clip().motion.frame_time_secs();
    if own_frame_time_secs == session.frame_time_secs() {
        format!("Frame {frame}")
    } else {
        format!(
            "Frame {frame} of {} (timeline {})",
            state.name,
            session.frame()
        )
    }
}

fn channel_row(
    ui: &mut Ui,
    session: &Session,
    character: usize,
    channel: usize,
    kind: Channel,
    frame: usize,
    commands: &mut Vec<Command>,
) {
    let document = &session.characters()[character].document;
    let captured = document.captured_value(channel, frame).unwrap_or(0.0);
    let mut shown = session.shown_value(character, channel).unwrap_or(captured);
    let unit = if kind.is_rotation() { "°" } else { "" };
    ui.label(kind.bvh_name());
    let decimals = numbers::VALUE_DECIMALS;
    ui.label(format!(
        "{}{unit}",
        numbers::fixed(f64::from(captured), decimals)
    ));
    ui.label(format!(
        "{}{unit}",
        numbers::signed_fixed(f64::from(shown - captured), decimals)
    ));
    let speed = if kind.is_rotation() { 0.5 } else { 0.01 };
    let response = numbers::number_field(
        ui,
        egui::DragValue::new(&mut shown).speed(speed).suffix(unit),
        decimals,
    );
    if response.drag_started() {
        commands.push(EditingCommand::BeginEditGroup(character).into());
    }
    if response.changed() {
        commands.push(
            EditingCommand::Tweak {
                character,
                channel,
                value: shown,
            }
            .into(),
        );
    }
    if response.drag_stopped() {
        commands.push(EditingCommand::EndEditGroup(character).into());
    }
    match document.key_at(channel, frame) {
        Some(key) => {
            ui.horizontal(|ui| {
                let mut interpolation = key.interpolation;
                egui::ComboBox::from_id_salt(("interpolation", character, channel))
                    .selected_text(interpolation.name())
                    .width(64.0)
                    .show_ui(ui, |ui| {
                        for choice in Interpolation::ALL {
                            ui.selectable_value(&mut interpolation, choice, choice.name());
                        }
                    })
                    .response
                    .on_hover_text("How the change blends from this key to the next");
                if interpolation != key.interpolation {
                    commands.push(
                        EditingCommand::Edit {
                            character,
                            command: EditCommand::SetKeyInterpolation {
                                channel,
                                frame,
                                interpolation,
                            },
                        }
                        .into(),
                    );
                }
                if ui
                    .small_button("delete")
                    .on_hover_text("Delete this channel's key at this frame")
                    .clicked()
                {
                    commands.push(
                        EditingCommand::Edit {
                            character,
                            command: EditCommand::DeleteKey { channel, frame },
                        }
                        .into(),
                    );
                }
            });
        }
        None => {
            ui.weak("–");
        }
    }
    ui.end_row();
}

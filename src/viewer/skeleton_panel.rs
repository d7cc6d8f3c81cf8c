//! The editor panel's skeleton controls: a joint's offset, its channels (positions and
//! rotation order), its End Site, and the commands that add, insert, delete and reorder
//! joints (also offered by right-clicking a joint in the tree), plus the clip's length.

use egui::Ui;
use glam::Vec3;

use crate::edit::EditCommand;
use crate::motion::{ChannelLayout, JointId, RotationOrder};
use crate::session::{Command, Session};
use crate::session::{EditingCommand, SelectionCommand};
use crate::viewer::numbers;

/// Decimals of a joint's offset in its fields.
const OFFSET_DECIMALS: usize = 4;

/// The joint the skeleton controls act on.
#[derive(Clone, Copy)]
pub struct JointTarget<'a> {
    /// The session it is in.
    pub session: &'a Session,
    /// Its character.
    pub character: usize,
    /// The joint.
    pub joint: JointId,
}

impl<'a> JointTarget<'a> {
    /// The character's index, the joint and the character's document.
    fn parts(self) -> (usize, JointId, &'a crate::edit::Document) {
        let document = &self.session.characters()[self.character].document;
        (self.character, self.joint, document)
    }
}

/// Three drag values for a vector; a change sends `command(new vector)`, and a drag is one
/// undo step.
fn vector_editor(
    ui: &mut Ui,
    value: Vec3,
    character: usize,
    command: impl Fn(Vec3) -> EditCommand,
    commands: &mut Vec<Command>,
) {
    for (axis, label) in ["x", "y", "z"].into_iter().enumerate() {
        let mut edited = value;
        let response = numbers::number_field(
            ui,
            egui::DragValue::new(&mut edited[axis])
                .speed(0.05)
                .prefix(format!("{label} ")),
            OFFSET_DECIMALS,
        );
        let edit = edited.is_finite().then(|| command(edited));
        grouped_edit(&response, character, edit, commands);
    }
}

/// The joint's offset from its parent, editable.
pub fn offset_row(ui: &mut Ui, target: JointTarget<'_>, commands: &mut Vec<Command>) {
    let (character, joint, document) = target.parts();
    let offset = document.skeleton().joint(joint).offset;
    ui.horizontal(|ui| {
        ui.label("Offset")
            .on_hover_text("From the parent at rest, in file units (or drag the Offset handle)");
        vector_editor(
            ui,
            offset,
            character,
            |offset| EditCommand::SetOffset { joint, offset },
            commands,
        );
    });
}

/// The skeleton section of the inspector: channels, End Site and the joint commands.
pub fn section(ui: &mut Ui, target: JointTarget<'_>, commands: &mut Vec<Command>) {
    let (character, joint, document) = target.parts();
    egui::CollapsingHeader::new("Skeleton")
        .id_salt(("skeleton", character))
        .default_open(true)
        .show(ui, |ui| {
            channels_row(ui, target, commands);
            if let Some(end_site) = document.end_site_of(joint) {
                let offset = document.skeleton().joint(end_site).offset;
                ui.horizontal(|ui| {
                    ui.label("End Site").on_hover_text(
                        "Where the last bone ends, from this joint (a leaf always has one)",
                    );
                    vector_editor(
                        ui,
                        offset,
                        character,
                        |offset| EditCommand::SetOffset {
                            joint: end_site,
                            offset,
                        },
                        commands,
                    );
                });
            }
            ui.horizontal_wrapped(|ui| {
                joint_commands(ui, target, commands);
            });
        });
}

/// Positions yes or no, and the rotation order.
fn channels_row(ui: &mut Ui, target: JointTarget<'_>, commands: &mut Vec<Command>) {
    let (character, joint, document) = target.parts();
    let current = document.channel_layout(joint);
    let mut layout = current.unwrap_or(ChannelLayout {
        positions: document
            .skeleton()
            .joint(joint)
            .channels
            .iter()
            .any(|channel| !channel.is_rotation()),
        rotation_order: RotationOrder::default(),
    });
    ui.horizontal(|ui| {
        ui.label("Channels");
        let mut changed = ui
            .checkbox(&mut layout.positions, "positions")
            .on_hover_text("Xposition Yposition Zposition before the rotations")
            .changed();
        let order_text = if current.is_some() {
            layout.rotation_order.name()
        } else {
            "other"
        };
        egui::ComboBox::from_id_salt(("rotation order", character, joint.0))
            .selected_text(order_text)
            .width(64.0)
            .show_ui(ui, |ui| {
                for order in RotationOrder::ALL {
                    changed |= ui
                        .selectable_value(&mut layout.rotation_order, order, order.name())
                        .changed();
                }
            })
            .response
            .on_hover_text("The order the rotation channels are listed and applied in");
        if changed && Some(layout) != current {
            commands.push(
                EditingCommand::Edit {
                    character,
                    command: EditCommand::SetChannels {
                        joint,
                        channels: layout,
                    },
                }
                .into(),
            );
        }
    });
}

/// Where a new child of `joint` goes: where its bone ends (its End Site), else as far again
/// as its own offset, else a tenth of the character's height up.
fn new_child_offset(target: JointTarget<'_>) -> Vec3 {
    let (character, joint, document) = target.parts();
    let height = target.session.characters()[character].height;
    let skeleton = document.skeleton();
    if let Some(end_site) = document.end_site_of(joint) {
        let offset = skeleton.joint(end_site).offset;
        if offset != Vec3::ZERO {
            return offset;
        }
    }
    let own = skeleton.joint(joint).offset;
    if own != Vec3::ZERO && skeleton.joint(joint).parent.is_some() {
        return own;
    }
    Vec3::Y * (height * 0.1).max(1e-3)
}

/// Buttons (or menu items) for the joint commands: add a child, insert a joint above, delete,
/// move up and down among the siblings. New joints are selected.
pub fn joint_commands(ui: &mut Ui, target: JointTarget<'_>, commands: &mut Vec<Command>) {
    let (character, joint, document) = target.parts();
    let skeleton = document.skeleton();
    let description = skeleton.joint(joint);
    if description.is_end_site {
        return;
    }
    let mut clicked = false;
    if ui
        .button("Add child")
        .on_hover_text("A new joint under this one, where its bone ends")
        .clicked()
    {
        let name = document.free_joint_name("Joint");
        let rotation_order = document
            .channel_layout(joint)
            .map_or(RotationOrder::default(), |layout| layout.rotation_order);
        commands.push(
            EditingCommand::Edit {
                character,
                command: EditCommand::AddJoint {
                    parent: joint,
                    name: name.clone(),
                    offset: new_child_offset(target),
                    channels: ChannelLayout {
                        positions: false,
                        rotation_order,
                    },
                },
            }
            .into(),
        );
        commands.push(SelectionCommand::SelectJointNamed { character, name }.into());
        clicked = true;
    }
    if ui
        .button("Insert above")
        .on_hover_text("A new joint between this one and its parent, where this one is")
        .clicked()
    {
        let name = document.free_joint_name("Joint");
        commands.push(
            EditingCommand::Edit {
                character,
                command: EditCommand::InsertJoint {
                    above: joint,
                    name: name.clone(),
                },
            }
            .into(),
        );
        commands.push(SelectionCommand::SelectJointNamed { character, name }.into());
        clicked = true;
    }
    if ui
        .button("Delete")
        .on_hover_text("Remove this joint; its children move up to its parent, where they are")
        .clicked()
    {
        commands.push(
            EditingCommand::Edit {
                character,
                command: EditCommand::DeleteJoint { joint },
            }
            .into(),
        );
        clicked = true;
    }
    if let Some((place, count)) = document.sibling_place(joint) {
        if ui
            .add_enabled(place > 0, egui::Button::new("⬆ Up"))
            .on_hover_text("Before the previous sibling")
            .clicked()
        {
            commands.push(
                EditingCommand::Edit {
                    character,
                    command: EditCommand::MoveJoint {
                        joint,
                        to_index: place - 1,
                    },
                }
                .into(),
            );
            clicked = true;
        }
        if ui
            .add_enabled(place + 1 < count, egui::Button::new("⬇ Down"))
            .on_hover_text("After the next sibling")
            .clicked()
        {
            commands.push(
                EditingCommand::Edit {
                    character,
                    command: EditCommand::MoveJoint {
                        joint,
                        to_index: place + 1,
                    },
                }
                .into(),
            );
            clicked = true;
        }
    }
    if clicked {
        ui.close();
    }
}

/// Sends `command` when `response` changed the value, making a whole drag one undo step.
fn grouped_edit(
    response: &egui::Response,
    character: usize,
    command: Option<EditCommand>,
    commands: &mut Vec<Command>,
) {
    if response.drag_started() {
        commands.push(EditingCommand::BeginEditGroup(character).into());
    }
    if response.changed()
        && let Some(command) = command
    {
        commands.push(EditingCommand::Edit { character, command }.into());
    }
    if response.drag_stopped() {
        commands.push(EditingCommand::EndEditGroup(character).into());
    }
}

/// The clip's length: frames and frames per second, editable.
pub fn clip_row(ui: &mut Ui, session: &Session, character: usize, commands: &mut Vec<Command>) {
    let motion = &session.characters()[character].document.captured().motion;
    let mut frames = motion.frame_count();
    let mut fps = 1.0 / motion.frame_time_secs();
    ui.horizontal(|ui| {
        ui.label("Clip").on_hover_text(
            "Frames and frame rate; a longer clip repeats its last frame, a shorter one drops \
             the frames (and keys) past its end",
        );
        let response = numbers::whole_number_field(
            ui,
            egui::DragValue::new(&mut frames)
                .range(1..=10_000_000)
                .suffix(" frames"),
        );
        let command =
            (frames != motion.frame_count()).then_some(EditCommand::SetFrameCount(frames));
        grouped_edit(&response, character, command, commands);
        let response = numbers::whole_number_field(
            ui,
            egui::DragValue::new(&mut fps)
                .range(0.01..=100_000.0)
                .max_decimals(3)
                .speed(0.1)
                .custom_formatter(|fps, _| {
                    crate::motion::frame_rate_number_text(1.0 / fps)
                        .unwrap_or_else(|| fps.to_string())
                })
                .suffix(" fps"),
        );
        let command = (fps.is_finite() && fps > 0.0).then(|| EditCommand::SetFrameTime(1.0 / fps));
        grouped_edit(&response, character, command, commands);
    });
}

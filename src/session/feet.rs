//! Each character's foot contacts as the user sees and edits them (one bar per foot on the
//! timeline, a footprint on the floor per contact), and fixing foot sliding over them: one
//! clean-up command on the character's document, one undo step.
#![forbid(unsafe_code)]

use std::ops::Range;

use glam::{Mat4, Vec3};

use crate::edit::cleanup::{CleanupReport, CleanupSettings, feet_to_lock, lock_contacts};
use crate::motion::contacts::{
    ContactReport, ContactSettings, FootContacts, PointContacts, find_foot_contacts, foot_points_of,
};
use crate::motion::{JointId, Pose, UpAxis};
use crate::scene::LimbInstance;
use crate::session::{CharacterState, Session};

/// The colour of each foot's bar and footprints (sRGB), by the foot's place in the list;
/// feet past the last take the colours again.
pub const FOOT_COLORS_SRGB: [[u8; 3]; 4] = [
    [70, 150, 240],
    [240, 140, 50],
    [90, 200, 120],
    [190, 120, 230],
];

/// The colour of the selected contact's bar and footprint (sRGB).
pub const SELECTED_CONTACT_SRGB: [u8; 3] = [255, 214, 64];

/// The colour of a pin's marker at the point it holds (sRGB).
pub const PIN_MARKER_SRGB: [u8; 3] = [235, 70, 160];
/// A pin marker's diameter, as a share of the character's height.
const PIN_MARKER_FRACTION: f32 = 0.05;

/// Footprints drawn per foot at most: those of the contacts nearest the frame shown, half
/// before and half after it (a long take has thousands), and the selected one.
pub const DRAWN_FOOTPRINTS_PER_FOOT: usize = 256;

/// A footprint's length when the foot has no child to point it, as a share of the height.
const FOOTPRINT_LENGTH_FRACTION: f32 = 0.12;
/// A footprint's thickness, as a share of the character's height.
const FOOTPRINT_THICKNESS_FRACTION: f32 = 0.004;

/// The sRGB colour of foot `foot`'s marks.
pub fn foot_color_srgb(foot: usize) -> [u8; 3] {
    FOOT_COLORS_SRGB[foot % FOOT_COLORS_SRGB.len()]
}

/// A contact of the character's feet: which foot (its place in [`CharacterFeet::contacts`])
/// and which of its spans.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ContactId {
    /// The foot's place in the list.
    pub foot: usize,
    /// The span's place in the foot's spans.
    pub span: usize,
}

/// One contact's footprint on the floor, in the file's space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    /// The contact it marks.
    pub contact: ContactId,
    /// The contact's middle frame, where the foot was posed for it.
    pub middle_frame: usize,
    /// Maps the unit cube to the footprint's flat box, file units and axes.
    pub file_from_box: Mat4,
}

/// A character's feet as the user works on them: the contacts found (and perhaps trimmed,
/// added or deleted), the settings they were found with, the contact selected, and what the
/// last clean-up did.
#[derive(Clone, Debug, PartialEq)]
pub struct CharacterFeet {
    /// Per foot its contacts, spans in order and apart; `sliding` is as found.
    pub contacts: ContactReport,
    /// The settings the contacts were found with.
    pub settings: ContactSettings,
    /// The contact selected for trimming or deleting.
    pub selected: Option<ContactId>,
    /// What the last clean-up did, per foot, and the document's undo step it made
    /// ([`crate::edit::Document::current_step`]): shown while the document is at that step,
    /// so an undo hides it and a redo brings it back. See [`Session::last_cleanup`].
    cleanup: Option<(u64, CleanupReport)>,
    /// The footprints, one per contact, for the document as it was at `footprints_for`.
    footprints: Vec<Footprint>,
    /// The length of the document's journal the footprints were made for (every change of
    /// the document lengthens it).
    footprints_for: Option<usize>,
}

impl CharacterFeet {
    /// The footprints, as of the last drawing.
    pub fn footprints(&self) -> &[Footprint] {
        &self.footprints
    }

    /// The span of contact `id`, if there is one.
    pub fn span(&self, id: ContactId) -> Option<Range<usize>> {
        self.contacts.feet.get(id.foot)?.spans.get(id.span).cloned()
    }

    /// How many contacts there are over all feet.
    pub fn contact_count(&self) -> usize {
        self.contacts.feet.iter().map(|foot| foot.spans.len()).sum()
    }
}

/// What fixing foot sliding is asked to do.
#[derive(Clone, Debug, PartialEq)]
pub struct FixSliding {
    /// The feet to fix, by their place in the list; `None`: every foot.
    pub feet: Option<Vec<usize>>,
    /// Only contacts inside these frames (of the character), cut to them; `None`: all.
    pub frames: Option<Range<usize>>,
    /// How the feet are pinned (its `contacts` settings are not used: the spans are given).
    pub settings: CleanupSettings,
}

/// Orders `spans`, joins those that overlap or touch, and keeps them inside `frame_count`.
fn tidy(spans: &mut Vec<Range<usize>>, frame_count: usize) {
    for span in spans.iter_mut() {
        *span = span.start.min(frame_count)..span.end.min(frame_count);
    }
    spans.retain(|span| !span.is_empty());
    spans.sort_by_key(|span| span.start);
    let mut joined: Vec<Range<usize>> = Vec::with_capacity(spans.len());
    for span in spans.drain(..) {
        match joined.last_mut() {
            Some(last) if span.start <= last.end => last.end = last.end.max(span.end),
            _ => joined.push(span),
        }
    }
    *spans = joined;
}

impl Session {
    /// The feet of `character` as the user works on them, once contacts are found.
    pub fn feet(&self, character: usize) -> Option<&CharacterFeet> {
        self.characters.get(character)?.feet.as_ref()
    }

    /// What the last Fix foot sliding of `character` did, per foot, while its document is as
    /// that clean-up left it: an undo (or any other change) hides it, and the redo that
    /// returns to it shows it again.
    pub fn last_cleanup(&self, character: usize) -> Option<&CleanupReport> {
        let state = self.characters.get(character)?;
        let (step, report) = state.feet.as_ref()?.cleanup.as_ref()?;
        (state.document.current_step() == Some(*step)).then_some(report)
    }

    /// Finds the contacts of `joints` of `character` (none: the joints named like a foot or
    /// an ankle) with `settings`, replacing those found or edited before.
    pub(super) fn find_contacts(
        &mut self,
        character: usize,
        joints: Option<Vec<JointId>>,
        settings: ContactSettings,
    ) {
        let Some(state) = self.characters.get_mut(character) else {
            return;
        };
        let skeleton = state.document.skeleton();
        let joints = joints
            .map(|joints| foot_points_of(skeleton, &joints))
            .unwrap_or_else(|| feet_to_lock(skeleton));
        if joints.is_empty() {
            self.last_edit_error = Some(
                "No joint is named like a foot or an ankle: select one and use it as a foot"
                    .to_owned(),
            );
            return;
        }
        self.last_edit_error = None;
        // Without keys or pins the document is its capture: no copy to bake.
        let contacts = if state.document.key_count() == 0 && state.document.pins().is_empty() {
            find_foot_contacts(state.document.captured(), &joints, state.up, &settings)
        } else {
            find_foot_contacts(&state.document.baked_clip(), &joints, state.up, &settings)
        };
        state.feet = Some(CharacterFeet {
            contacts,
            settings,
            selected: None,
            cleanup: None,
            footprints: Vec::new(),
            footprints_for: None,
        });
    }

    /// Adds `joint` of `character` to its feet and finds their contacts again (with no feet
    /// yet, it becomes the only one), or takes it out when it is one.
    pub(super) fn toggle_foot(&mut self, character: usize, joint: JointId) {
        let Some(state) = self.characters.get(character) else {
            return;
        };
        if joint.index() >= state.document.skeleton().joints().len() {
            return;
        }
        let (mut joints, settings) = match &state.feet {
            Some(feet) => (
                feet.contacts
                    .feet
                    .iter()
                    .map(|foot| foot.joint)
                    .collect::<Vec<_>>(),
                feet.settings,
            ),
            None => (Vec::new(), ContactSettings::default()),
        };
        if let Some(place) = joints.iter().position(|&foot| foot == joint) {
            joints.remove(place);
        } else {
            joints.push(joint);
        }
        if joints.is_empty() {
            self.characters[character].feet = None;
        } else {
            self.find_contacts(character, Some(joints), settings);
        }
    }

    /// Changes the contacts of `character`'s foot `foot` with `change`, then tidies them
    /// (in order, apart, inside the clip) and selects the contact holding `keep_frame`.
    fn change_contacts(
        &mut self,
        character: usize,
        foot: usize,
        keep_frame: Option<usize>,
        change: impl FnOnce(&mut Vec<Range<usize>>),
    ) {
        let Some(state) = self.characters.get_mut(character) else {
            return;
        };
        let frame_count = state.document.frame_count();
        let Some(feet) = state.feet.as_mut() else {
            return;
        };
        let Some(contacts) = feet.contacts.feet.get_mut(foot) else {
            return;
        };
        change(&mut contacts.spans);
        tidy(&mut contacts.spans, frame_count);
        feet.selected = keep_frame.and_then(|frame| {
            let span = contacts
                .spans
                .iter()
                .position(|span| span.contains(&frame))?;
            Some(ContactId { foot, span })
        });
        feet.footprints_for = None;
    }

    /// Sets the frames of contact `id` (joined with any it now overlaps).
    pub(super) fn set_contact_frames(
        &mut self,
        character: usize,
        id: ContactId,
        frames: Range<usize>,
    ) {
        if frames.is_empty() {
            return;
        }
        let start = frames.start;
        self.change_contacts(character, id.foot, Some(start), |spans| {
            if let Some(span) = spans.get_mut(id.span) {
                *span = frames;
            }
        });
    }

    /// Adds a contact of foot `foot` over `frames` (joined with any it overlaps).
    pub(super) fn add_contact(&mut self, character: usize, foot: usize, frames: Range<usize>) {
        if frames.is_empty() {
            return;
        }
        let start = frames.start;
        self.change_contacts(character, foot, Some(start), |spans| spans.push(frames));
    }

    /// Deletes contact `id`.
    pub(super) fn delete_contact(&mut self, character: usize, id: ContactId) {
        self.change_contacts(character, id.foot, None, |spans| {
            if id.span < spans.len() {
                spans.remove(id.span);
            }
        });
    }

    /// Selects contact `id` of `character` (or none).
    pub(super) fn select_contact(&mut self, character: usize, id: Option<ContactId>) {
        if let Some(feet) = self
            .characters
            .get_mut(character)
            .and_then(|state| state.feet.as_mut())
        {
            feet.selected = id.filter(|&id| {
                feet.contacts
                    .feet
                    .get(id.foot)
                    .is_some_and(|foot| id.span < foot.spans.len())
            });
        }
    }

    /// Pins the chosen feet of `character` over their contacts: one command on its document,
    /// one undo step; what it did per foot is kept for the Feet panel.
    pub(super) fn fix_sliding(&mut self, character: usize, fix: FixSliding) {
        let Some(feet) = self.feet(character) else {
            self.last_edit_error = Some("Find the contacts first".to_owned());
            return;
        };
        let chosen = |index: usize| fix.feet.as_ref().is_none_or(|feet| feet.contains(&index));
        let inside = |span: &Range<usize>| match &fix.frames {
            Some(frames) => span.start.max(frames.start)..span.end.min(frames.end),
            None => span.clone(),
        };
        let contacts = ContactReport {
            feet: feet
                .contacts
                .feet
                .iter()
                .enumerate()
                .filter(|&(index, _)| chosen(index))
                .map(|(_, foot)| {
                    let within = |spans: &[Range<usize>]| -> Vec<Range<usize>> {
                        spans
                            .iter()
                            .map(inside)
                            .filter(|span| !span.is_empty())
                            .collect()
                    };
                    FootContacts {
                        spans: within(&foot.spans),
                        toe: foot.toe.as_ref().map(|toe| PointContacts {
                            spans: within(&toe.spans),
                            ..toe.clone()
                        }),
                        ..foot.clone()
                    }
                })
                .collect(),
            ..feet.contacts.clone()
        };
        // The clean-up solves on the keys; a pin on a leg would turn it again on top.
        let skeleton = self.characters[character].document.skeleton();
        let pinned_leg = self.characters[character]
            .document
            .pins()
            .iter()
            .find(|pin| {
                contacts.feet.iter().any(|foot| {
                    skeleton
                        .chain_from(foot.joint, crate::edit::cleanup::LEG_BONES)
                        .any(|leg| {
                            skeleton
                                .chain_from(pin.joint, pin.bones)
                                .any(|held| held == leg)
                        })
                })
            });
        if let Some(pin) = pinned_leg {
            self.last_edit_error = Some(format!(
                "The pin on {} turns a leg: bake or remove it before fixing foot sliding",
                self.characters[character]
                    .document
                    .joint_name(pin.joint)
                    .unwrap_or_default()
            ));
            return;
        }
        if contacts.feet.iter().all(|foot| foot.spans.is_empty()) {
            self.last_edit_error =
                Some("No contact to fix in the feet and frames chosen".to_owned());
            return;
        }
        if self
            .tweaks
            .as_ref()
            .is_some_and(|tweaks| tweaks.character == character)
        {
            self.tweaks = None;
        }
        let up = self.characters[character].up;
        let settings = fix.settings;
        let result = self.change_document(character, |document| {
            lock_contacts(document, &contacts, up, &settings)
        });
        match result {
            Some(Ok(report)) => {
                self.last_edit_error = None;
                let state = &mut self.characters[character];
                let step = state.document.current_step();
                if let Some(feet) = state.feet.as_mut() {
                    feet.cleanup = step.map(|step| (step, report));
                    feet.footprints_for = None;
                }
            }
            Some(Err(error)) => self.last_edit_error = Some(error.to_string()),
            None => {}
        }
    }

    /// Remakes the footprints of every character whose document changed since they were
    /// made: one pose per contact, at its middle frame.
    pub(super) fn refresh_footprints(&mut self) {
        for state in &mut self.characters {
            let journal_length = state.document.journal().entries.len();
            let Some(feet) = state.feet.as_mut() else {
                continue;
            };
            if feet.footprints_for == Some(journal_length) {
                continue;
            }
            feet.footprints_for = Some(journal_length);
            let mut pose = Pose::default();
            let mut row = Vec::new();
            let skeleton = state.document.skeleton();
            let height = feet.contacts.height.max(f32::MIN_POSITIVE);
            feet.footprints.clear();
            for (foot_index, foot) in feet.contacts.feet.iter().enumerate() {
                let toe = skeleton.children(foot.joint).next();
                for (span_index, span) in foot.spans.iter().enumerate() {
                    let middle = span.start + span.len() / 2;
                    state.document.evaluate_frame_with_row(
                        middle,
                        &mut state.kinematics,
                        &mut pose,
                        &mut row,
                    );
                    let at = |joint: JointId| -> Option<Vec3> {
                        pose.world_from_joint
                            .get(joint.index())
                            .map(|transform| transform.translation.into())
                    };
                    let Some(heel) = at(foot.joint) else {
                        continue;
                    };
                    let file_from_box = footprint_box(heel, toe.and_then(at), state.up, height);
                    feet.footprints.push(Footprint {
                        contact: ContactId {
                            foot: foot_index,
                            span: span_index,
                        },
                        middle_frame: middle,
                        file_from_box,
                    });
                }
            }
        }
    }

    /// The footprints of every visible character not shown in place, as flat boxes of the
    /// view's world lying on the floor at `floor_height`, in each foot's colour (the selected
    /// contact's in its own).
    pub(super) fn footprint_instances(&self, floor_height: f32) -> Vec<LimbInstance> {
        let linear = |srgb: [u8; 3]| linear_from_srgb(srgb).extend(1.0);
        let mut instances = Vec::new();
        for (index, state) in self.characters.iter().enumerate() {
            let (true, Some(feet), Some(view_from_file)) =
                (state.visible, &state.feet, state.view_from_file())
            else {
                continue;
            };
            let frame = self.character_frame(index).unwrap_or(0);
            let drawn = drawn_footprints(&feet.footprints, frame, feet.selected);
            for footprint in drawn {
                let srgb = if feet.selected == Some(footprint.contact) {
                    SELECTED_CONTACT_SRGB
                } else {
                    foot_color_srgb(footprint.contact.foot)
                };
                let mut world_from_box = view_from_file * footprint.file_from_box;
                // On the floor drawn, a little above it so that it is not lost in it.
                world_from_box.w_axis.y = floor_height + world_from_box.y_axis.length();
                instances.push(LimbInstance {
                    world_from_box,
                    color: linear(srgb),
                });
            }
        }
        instances
    }
}

impl Session {
    /// A sphere at the point each pin holds, for the pins of visible characters that hold
    /// their joint at the frame shown (in the view's world).
    pub(super) fn pin_markers(&self) -> Vec<LimbInstance> {
        let color = linear_from_srgb(PIN_MARKER_SRGB).extend(1.0);
        let mut markers = Vec::new();
        for (index, state) in self.characters.iter().enumerate() {
            let (true, Some(view_from_file), Some(frame)) = (
                state.visible,
                state.view_from_file(),
                self.character_frame(index),
            ) else {
                continue;
            };
            let diameter = PIN_MARKER_FRACTION * state.height;
            for pin in state.document.pins() {
                if pin.weight_at(frame) > 0.0 {
                    let world_from_box = view_from_file
                        * Mat4::from_scale_rotation_translation(
                            Vec3::splat(diameter),
                            glam::Quat::IDENTITY,
                            pin.target,
                        );
                    markers.push(LimbInstance {
                        world_from_box,
                        color,
                    });
                }
            }
        }
        markers
    }
}

/// The footprints to draw at `frame`: per foot, the [`DRAWN_FOOTPRINTS_PER_FOOT`] of the
/// contacts nearest it, and the `selected` one wherever it is. `footprints` holds each foot's
/// in the order of its contacts, foot after foot.
fn drawn_footprints(
    footprints: &[Footprint],
    frame: usize,
    selected: Option<ContactId>,
) -> Vec<&Footprint> {
    let mut drawn: Vec<&Footprint> = Vec::new();
    for foot in footprints.chunk_by(|a, b| a.contact.foot == b.contact.foot) {
        let near = foot.partition_point(|print| print.middle_frame < frame);
        let half = DRAWN_FOOTPRINTS_PER_FOOT / 2;
        let window = near.saturating_sub(half)..near.saturating_add(half).min(foot.len());
        drawn.extend(&foot[window.clone()]);
        let selected_here = selected
            .filter(|selected| Some(selected.foot) == foot.first().map(|print| print.contact.foot))
            .and_then(|selected| {
                foot.binary_search_by_key(&selected.span, |print| print.contact.span)
                    .ok()
            });
        if let Some(at) = selected_here.filter(|at| !window.contains(at)) {
            drawn.push(&foot[at]);
        }
    }
    drawn
}

/// An sRGB byte colour in linear light.
fn linear_from_srgb(srgb: [u8; 3]) -> Vec3 {
    Vec3::from_array(srgb.map(crate::scene::linear_from_srgb_byte))
}

/// A flat box under `heel`, pointing to `toe` when the foot has one, at height zero (it is
/// laid on the floor where it is drawn).
fn footprint_box(heel: Vec3, toe: Option<Vec3>, up: UpAxis, height: f32) -> Mat4 {
    let vertical = up.up();
    let flat = |point: Vec3| point - vertical * point.dot(vertical);
    let along = toe.map(|toe| flat(toe) - flat(heel));
    let (forward, length) = match along {
        Some(along) if along.length() > height * 0.01 => (
            along.normalize(),
            (along.length() * 1.5).clamp(0.06 * height, 0.2 * height),
        ),
        // No toe to point it: along the file's forward-ish axis.
        _ => (
            flat(Vec3::Z).try_normalize().unwrap_or(Vec3::X),
            FOOTPRINT_LENGTH_FRACTION * height,
        ),
    };
    // Forward, up and side make a right-handed box, so that its faces point outwards.
    let side = forward.cross(vertical);
    let thickness = FOOTPRINT_THICKNESS_FRACTION * height;
    let centre = flat(heel) + forward * (length * 0.3);
    Mat4::from_cols(
        (forward * length).extend(0.0),
        (vertical * thickness).extend(0.0),
        (side * length * 0.42).extend(0.0),
        centre.extend(1.0),
    )
}

impl CharacterState {
    /// Maps the file's space to the view's world as its pose is placed, or `None` when it is
    /// shown in place (its travel hidden, so marks on the floor have no place).
    pub(super) fn view_from_file(&self) -> Option<Mat4> {
        if self.in_place {
            return None;
        }
        let turn = Mat4::from_quat(self.up.display_from_file().rotation);
        let scale = Mat4::from_scale(Vec3::splat(self.display_scale));
        let shift = Mat4::from_translation(self.shift_after_scaling());
        Some(shift * scale * turn)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::demo_clip;
    use crate::session::{CharactersCommand, EditingCommand, FeetCommand, NewCharacter};

    fn demo_with_contacts() -> Session {
        let mut session = Session::new(vec![NewCharacter::without_file("demo", demo_clip())], 1.5);
        session.apply(FeetCommand::FindContacts {
            character: 0,
            settings: ContactSettings::default(),
        });
        session
    }

    #[test]
    fn contacts_are_found_drawn_as_footprints_and_edited_span_by_span() {
        let mut session = demo_with_contacts();
        let feet = session.feet(0).expect("contacts found");
        let names: Vec<&str> = feet
            .contacts
            .feet
            .iter()
            .map(|foot| {
                session.characters[0]
                    .document
                    .skeleton()
                    .joint(foot.joint)
                    .name
                    .as_str()
            })
            .collect();
        assert_eq!(names, ["LeftFoot", "RightFoot"]);
        let count = feet.contact_count();
        assert!(count >= 4, "{count}");
        // One footprint per contact, flat on the ground under its foot, in the view's world
        // (the character shown twice its size and moved aside).
        session.apply(CharactersCommand::SetScale(0, 2.0));
        session.apply(CharactersCommand::SetSideOffset(0, 50.0));
        session.update_poses();
        let view = session.scene_view(1.5);
        let feet = session.feet(0).expect("contacts");
        assert_eq!(feet.footprints().len(), count);
        let prints = session.footprint_instances(view.floor.height);
        assert_eq!(prints.len(), count);
        assert!(view.limbs.len() >= prints.len() + view.shadow_casting_limbs);
        for print in &prints {
            let centre = print.world_from_box.w_axis.truncate();
            assert!(
                (centre.y - view.floor.height).abs() < 2.0,
                "{centre} on the floor"
            );
            assert!(print.world_from_box.y_axis.length() < 2.0, "flat");
            assert!(print.world_from_box.determinant() > 0.0, "faces outwards");
        }
        // Trim the first contact of the left foot, then delete it, then add one.
        let first = ContactId { foot: 0, span: 0 };
        let span = session
            .feet(0)
            .and_then(|feet| feet.span(first))
            .expect("a contact");
        session.apply(FeetCommand::SetContactFrames {
            character: 0,
            contact: first,
            frames: span.start + 1..span.end,
        });
        let feet = session.feet(0).expect("contacts");
        assert_eq!(feet.span(first), Some(span.start + 1..span.end));
        assert_eq!(feet.selected, Some(first));
        // The footprints follow at the next drawing.
        session.scene_view(1.5);
        assert_eq!(session.feet(0).expect("contacts").footprints().len(), count);
        session.apply(FeetCommand::DeleteContact {
            character: 0,
            contact: first,
        });
        assert_eq!(
            session.feet(0).expect("contacts").contact_count(),
            count - 1
        );
        // An added contact overlapping another joins it; one past the clip is cut to it.
        let frame_count = session.characters[0].document.frame_count();
        session.apply(FeetCommand::AddContact {
            character: 0,
            foot: 1,
            frames: frame_count - 3..frame_count + 50,
        });
        let right = &session.feet(0).expect("contacts").contacts.feet[1];
        assert_eq!(right.spans.last().map(|span| span.end), Some(frame_count));
        assert!(
            right
                .spans
                .windows(2)
                .all(|pair| pair[0].end < pair[1].start)
        );
        // Shown in place, the feet leave no footprints.
        session.apply(crate::session::DisplayCommand::SetInPlace(true));
        assert!(session.footprint_instances(0.0).is_empty());
    }

    #[test]
    fn fixing_sliding_is_one_undo_step_and_reports_each_foot() {
        let mut session = demo_with_contacts();
        let before = session.characters[0].saved_bytes();
        session.apply(FeetCommand::FixSliding {
            character: 0,
            fix: FixSliding {
                feet: Some(vec![0]),
                frames: None,
                settings: CleanupSettings::default(),
            },
        });
        assert_eq!(session.last_edit_error(), None);
        let report = session.last_cleanup(0).cloned().expect("a report");
        assert_eq!(report.feet.len(), 1, "only the left foot");
        assert!(report.feet[0].sliding_after < report.feet[0].sliding_before);
        assert!(session.has_unsaved_edits());
        // The right leg's channels are untouched.
        let document = &session.characters[0].document;
        let right_leg = document.skeleton().find("RightUpLeg").expect("a leg");
        assert!(document.keys_of_joint(right_leg).next().is_none());
        session.apply(EditingCommand::Undo);
        assert!(!session.has_unsaved_edits(), "one undo step");
        assert_eq!(session.characters[0].saved_bytes(), before);
        assert_eq!(
            session.last_cleanup(0),
            None,
            "undone: no figures after the fix"
        );
        // Redo shows the figures after the fix again.
        session.apply(EditingCommand::Redo);
        assert_eq!(session.last_cleanup(0), Some(&report));
        session.apply(EditingCommand::Undo);
        assert_eq!(session.characters[0].saved_bytes(), before);
        // A frame range outside every contact fixes nothing and says so.
        let left = session.feet(0).expect("contacts").contacts.feet[0]
            .spans
            .clone();
        let gap = left[0].end..left[1].start;
        session.apply(FeetCommand::FixSliding {
            character: 0,
            fix: FixSliding {
                feet: Some(vec![0]),
                frames: Some(gap),
                settings: CleanupSettings::default(),
            },
        });
        assert!(
            session
                .last_edit_error()
                .is_some_and(|error| error.contains("No contact"))
        );
        assert!(!session.has_unsaved_edits());
        // Fixing the ground too reports the frames below the floor, in the same one step.
        session.apply(FeetCommand::FixSliding {
            character: 0,
            fix: FixSliding {
                feet: None,
                frames: None,
                settings: CleanupSettings {
                    fix_ground: true,
                    ..CleanupSettings::default()
                },
            },
        });
        let report = session.last_cleanup(0).cloned().expect("a report");
        let ground = report.ground.expect("the ground was looked at");
        assert!(ground.frames_below_after <= ground.frames_below_before);
        session.apply(EditingCommand::Undo);
        assert!(
            !session.has_unsaved_edits(),
            "one undo step with the ground"
        );
    }

    #[test]
    fn a_skeleton_change_forgets_the_contacts() {
        let mut session = demo_with_contacts();
        let foot = session.characters[0]
            .document
            .skeleton()
            .find("LeftFoot")
            .expect("a foot");
        session.apply(EditingCommand::Edit {
            character: 0,
            command: crate::edit::EditCommand::DeleteJoint { joint: foot },
        });
        assert!(session.feet(0).is_none());
    }

    #[test]
    fn a_long_take_draws_the_footprints_near_the_frame_shown_and_the_selected_one() {
        // Two feet of 1000 contacts each, ten frames apart.
        let footprints: Vec<Footprint> = (0..2)
            .flat_map(|foot| {
                (0..1000).map(move |span| Footprint {
                    contact: ContactId { foot, span },
                    middle_frame: span * 10 + 5,
                    file_from_box: Mat4::IDENTITY,
                })
            })
            .collect();
        let selected = ContactId { foot: 1, span: 3 };
        let drawn = drawn_footprints(&footprints, 5000, Some(selected));
        assert_eq!(drawn.len(), 2 * DRAWN_FOOTPRINTS_PER_FOOT + 1);
        for print in &drawn {
            let near = print.middle_frame.abs_diff(5000) <= 10 * DRAWN_FOOTPRINTS_PER_FOOT / 2;
            assert!(near || print.contact == selected, "{:?}", print.contact);
        }
        assert!(drawn.iter().any(|print| print.contact == selected));
        // A short take draws them all.
        assert_eq!(drawn_footprints(&footprints[..30], 0, None).len(), 30);
    }

    #[test]
    fn tidy_orders_joins_and_clips_spans() {
        let mut spans = vec![10..20, 0..5, 18..25, 30..30, 40..60];
        tidy(&mut spans, 50);
        assert_eq!(spans, vec![0..5, 10..25, 40..50]);
    }
}

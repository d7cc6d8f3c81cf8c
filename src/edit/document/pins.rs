//! Pins: an end joint held at a point of the world over a range of frames, the chain above
//! it turning by inverse kinematics to keep it there, easing in before and out after. Pins sit
//! on top of the keys: they are applied wherever the document is posed or baked (so a save
//! keeps what the user sees), and baking turns them into keys on their chains.

use std::ops::Range;

use glam::Vec3;

use super::{Change, Document, EditError};
use crate::edit::ik::{self, EndOrientation, IkGoal, MAX_CHAIN_BONES};
use crate::edit::keys::{Interpolation, Key, smoothstep};
use crate::motion::pose::{ForwardKinematics, Pose, PositionChannels};
use crate::motion::skeleton::JointId;

/// Most pins one document holds.
pub const MAX_PINS: usize = 256;

/// The longest blend a pin or a clean-up eases over, in frames.
pub const MAX_BLEND_FRAMES: usize = 1000;

/// An end joint held at `target` over `frames`, easing in over `blend_in_frames` before them
/// and out over `blend_out_frames` after them, by turning the `bones` above it; it keeps its
/// world orientation while held.
#[derive(Clone, Debug, PartialEq)]
pub struct Pin {
    /// The joint held.
    pub joint: JointId,
    /// Bones above it that turn (2 for a leg or an arm).
    pub bones: usize,
    /// The frames over which it is held fully, end exclusive.
    pub frames: Range<usize>,
    /// Frames before `frames` over which the hold eases in.
    pub blend_in_frames: usize,
    /// Frames after `frames` over which it eases out.
    pub blend_out_frames: usize,
    /// Where it is held, in file units and axes.
    pub target: Vec3,
}

impl Pin {
    /// Every frame the pin changes: its frames and both blends, inside `frame_count`.
    pub fn reach(&self, frame_count: usize) -> Range<usize> {
        let start = self.frames.start.saturating_sub(self.blend_in_frames);
        let end = self
            .frames
            .end
            .saturating_add(self.blend_out_frames)
            .min(frame_count);
        start.min(end)..end
    }

    /// How much it holds at `frame`: 1 over its frames, easing to 0 across the blends, 0
    /// beyond.
    pub fn weight_at(&self, frame: usize) -> f32 {
        if self.frames.contains(&frame) {
            return 1.0;
        }
        let eased = |steps_inside: usize, blend: usize| {
            smoothstep(steps_inside as f64 / (blend + 1) as f64) as f32
        };
        if frame < self.frames.start {
            let before = self.frames.start - frame;
            if before <= self.blend_in_frames {
                return eased(self.blend_in_frames + 1 - before, self.blend_in_frames);
            }
        } else {
            let after = frame + 1 - self.frames.end;
            if after <= self.blend_out_frames {
                return eased(self.blend_out_frames + 1 - after, self.blend_out_frames);
            }
        }
        0.0
    }
}

impl Document {
    /// The pins, in the order they were made.
    pub fn pins(&self) -> &[Pin] {
        &self.layer.pins
    }

    /// Every frame a pin reaches, in order, each once.
    pub(super) fn pinned_frames(&self) -> Vec<usize> {
        let frame_count = self.frame_count();
        let mut frames: Vec<usize> = self
            .layer
            .pins
            .iter()
            .flat_map(|pin| pin.reach(frame_count))
            .collect();
        frames.sort_unstable();
        frames.dedup();
        frames
    }

    /// Turns the chains of the pins reaching `frame` in `row` (that frame's values with the
    /// keys applied) so that each pinned joint is where its pin holds it; says whether any
    /// did. `kinematics` must be for [`Document::skeleton`]; `pose` is left posed for a row
    /// before the last pin's change.
    pub fn apply_pins(
        &self,
        frame: usize,
        kinematics: &mut ForwardKinematics,
        pose: &mut Pose,
        row: &mut [f32],
    ) -> bool {
        let mut changed = false;
        for pin in &self.layer.pins {
            let weight = pin.weight_at(frame);
            if weight <= 0.0 {
                continue;
            }
            kinematics.evaluate_row(row, pose);
            let goal = IkGoal {
                end: pin.joint,
                bones: pin.bones,
                target: pin.target,
                pole: None,
                end_orientation: EndOrientation::Keep,
            };
            // A chain the skeleton cannot give (checked when the pin was set) holds nothing.
            // The blends ease the chain's angles towards the held ones, so that a limb held
            // out of reach does not snap back to its bend in one frame.
            if let Ok(solution) = ik::solve(&self.clip.skeleton, pose, row, &goal) {
                for (channel, value) in solution.values {
                    if let Some(slot) = row.get_mut(channel) {
                        *slot += weight * (value - *slot);
                    }
                }
                changed = true;
            }
        }
        changed
    }

    /// Checks a pin against the skeleton and the clip.
    pub(super) fn check_pin(&self, pin: &Pin) -> Result<(), EditError> {
        let skeleton = &self.clip.skeleton;
        let joint_count = skeleton.joints().len();
        if pin.joint.index() >= joint_count {
            return Err(EditError::JointOutOfRange {
                joint: pin.joint,
                joint_count,
            });
        }
        if pin.frames.is_empty() || pin.frames.end > self.frame_count() {
            return Err(EditError::PinFrames {
                start: pin.frames.start,
                end: pin.frames.end,
                frame_count: self.frame_count(),
            });
        }
        let above = skeleton.ancestors(pin.joint).count();
        if pin.bones == 0 || pin.bones > above.min(MAX_CHAIN_BONES) {
            return Err(EditError::PinChain {
                bones: pin.bones,
                above,
            });
        }
        if !pin.target.is_finite() {
            return Err(EditError::PinTarget);
        }
        if pin.blend_in_frames.max(pin.blend_out_frames) > MAX_BLEND_FRAMES {
            return Err(EditError::PinBlend {
                frames: pin.blend_in_frames.max(pin.blend_out_frames),
            });
        }
        Ok(())
    }

    /// [`super::EditCommand::SetPin`].
    pub(super) fn set_pin(
        &mut self,
        index: usize,
        pin: &Pin,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        self.check_pin(pin)?;
        let mut pins = self.layer.pins.clone();
        let count = pins.len();
        match pins.get_mut(index) {
            Some(slot) => *slot = pin.clone(),
            None if index == count && count < MAX_PINS => pins.push(pin.clone()),
            None => {
                return Err(EditError::PinOutOfRange {
                    index,
                    pin_count: pins.len(),
                });
            }
        }
        self.perform(Change::Pins(pins), reverting);
        Ok(())
    }

    /// [`super::EditCommand::RemovePin`].
    pub(super) fn remove_pin(
        &mut self,
        index: usize,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        if index >= self.layer.pins.len() {
            return Err(EditError::PinOutOfRange {
                index,
                pin_count: self.layer.pins.len(),
            });
        }
        let mut pins = self.layer.pins.clone();
        pins.remove(index);
        self.perform(Change::Pins(pins), reverting);
        Ok(())
    }

    /// [`super::EditCommand::BakePins`]: every pin becomes keys on its chain's rotation
    /// channels, on each frame it reaches, with the frames around keyed to what they show
    /// ([`Document::holding_keys`]), so that nothing beyond moves; then the pins go.
    pub(super) fn bake_pins(&mut self, reverting: &mut Vec<Change>) -> Result<(), EditError> {
        if self.layer.pins.is_empty() {
            return Ok(());
        }
        let skeleton = self.clip.skeleton.clone();
        let frame_count = self.frame_count();
        let mut kinematics = ForwardKinematics::new(&skeleton, PositionChannels::Replace);
        let mut pose = Pose::default();
        let mut row = Vec::new();
        let mut keys: std::collections::BTreeMap<(usize, usize), f32> = Default::default();
        let chain_columns =
            |joint: JointId, bones: usize| skeleton.chain_rotation_columns(joint, bones);
        for frame in self.pinned_frames() {
            self.evaluated_row(frame, &mut row);
            self.apply_pins(frame, &mut kinematics, &mut pose, &mut row);
            for pin in self
                .layer
                .pins
                .iter()
                .filter(|pin| pin.weight_at(frame) > 0.0)
            {
                for column in chain_columns(pin.joint, pin.bones) {
                    keys.insert((column, frame), row[column]);
                }
            }
        }
        // Around each reach, the frames that must keep what they show.
        for pin in &self.layer.pins {
            let reach = pin.reach(frame_count);
            for column in chain_columns(pin.joint, pin.bones) {
                for (frame, value) in self.holding_keys(column, reach.clone()) {
                    if let std::collections::btree_map::Entry::Vacant(slot) =
                        keys.entry((column, frame))
                    {
                        slot.insert(value);
                    }
                }
            }
        }
        for ((channel, frame), value) in keys {
            self.perform(
                Change::PutKey {
                    channel,
                    key: Key {
                        frame,
                        value,
                        interpolation: Interpolation::Linear,
                    },
                },
                reverting,
            );
        }
        self.perform(Change::Pins(Vec::new()), reverting);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::demo_clip;
    use crate::edit::document::EditCommand;

    /// The demo's left foot, and where it is at `frame` of `document` as shown.
    fn foot_at(document: &Document, frame: usize) -> (JointId, Vec3) {
        let foot = document.skeleton().find("LeftFoot").expect("a foot");
        let mut kinematics = ForwardKinematics::new(document.skeleton(), PositionChannels::Replace);
        let mut pose = Pose::default();
        let mut row = Vec::new();
        document.evaluate_frame_with_row(frame, &mut kinematics, &mut pose, &mut row);
        (foot, pose.world_from_joint[foot.index()].translation.into())
    }

    /// Frames in the middle of the demo's second left-foot contact, where a pin can hold it.
    fn resting_frames() -> Range<usize> {
        let clip = demo_clip();
        let foot = clip.skeleton.find("LeftFoot").expect("a foot");
        let contacts = crate::motion::contacts::find_contacts(
            &clip,
            &[foot],
            crate::motion::UpAxis::Y,
            &Default::default(),
        );
        let span = contacts.feet[0].spans[1].clone();
        let middle = (span.start + span.end) / 2;
        middle - 6..middle + 6
    }

    fn pin_left_foot(document: &Document, frames: Range<usize>) -> Pin {
        // A little forward of and above where it rests.
        let (joint, resting) = foot_at(document, (frames.start + frames.end) / 2);
        Pin {
            joint,
            bones: 2,
            frames,
            blend_in_frames: 4,
            blend_out_frames: 4,
            target: resting + Vec3::new(0.0, 4.0, 3.0),
        }
    }

    #[test]
    fn a_pin_holds_its_joint_eases_out_and_saves_as_shown() {
        let clip = demo_clip();
        let mut document = Document::new(clip.clone());
        let frames = resting_frames();
        let pin = pin_left_foot(&document, frames.clone());
        let moved_before = foot_at(&document, frames.end - 1).1.distance(pin.target);
        assert!(
            moved_before > 1.0,
            "the foot moves in the capture: {moved_before}"
        );
        document
            .apply(EditCommand::SetPin {
                index: 0,
                pin: pin.clone(),
            })
            .expect("a pin");
        for frame in pin.frames.clone() {
            let held = foot_at(&document, frame).1;
            assert!(held.distance(pin.target) < 1e-2, "frame {frame}: {held}");
        }
        // Halfway through the blend out, about halfway there; nothing past the blends.
        let (start, end) = (pin.frames.start, pin.frames.end);
        let halfway = pin.weight_at(end + 1);
        assert!((halfway - 0.5).abs() < 0.2, "{halfway}");
        assert_eq!(pin.weight_at(end + 4), 0.0);
        assert_eq!(pin.weight_at(start - 5), 0.0);
        assert!(pin.weight_at(start - 4) > 0.0);
        // The save shows the pin; frames past its reach keep their bits.
        let baked = document.baked_clip();
        for frame in 0..clip.motion.frame_count() {
            let same = baked.motion.frame(frame) == clip.motion.frame(frame);
            let reached = pin.reach(clip.motion.frame_count()).contains(&frame);
            assert_eq!(
                same,
                !reached || pin.weight_at(frame) == 0.0,
                "frame {frame}"
            );
        }
        assert!(document.undo());
        assert!(document.pins().is_empty());
        assert_eq!(document.baked_clip().motion, clip.motion);
    }

    #[test]
    fn baking_pins_makes_keys_that_hold_the_same_pose_and_removes_them() {
        let clip = demo_clip();
        let mut document = Document::new(clip.clone());
        let pin = pin_left_foot(&document, resting_frames());
        document
            .apply(EditCommand::SetPin { index: 0, pin })
            .expect("a pin");
        // A key already on the thigh, before the pin's reach: the bake keeps what the frames
        // between show.
        let thigh = document.skeleton().find("LeftUpLeg").expect("a thigh");
        let channel = document.skeleton().first_channel(thigh);
        document
            .apply(EditCommand::SetKey {
                channel,
                frame: 20,
                value: 15.0,
                interpolation: crate::edit::keys::Interpolation::Smooth,
            })
            .expect("a key");
        let pinned = document.baked_clip();
        document.apply(EditCommand::BakePins).expect("baked");
        assert!(document.pins().is_empty());
        assert!(document.key_count() > 0);
        let baked = document.baked_clip();
        for frame in 0..clip.motion.frame_count() {
            for (column, (a, b)) in pinned
                .motion
                .frame(frame)
                .iter()
                .zip(baked.motion.frame(frame))
                .enumerate()
            {
                assert!(
                    (a - b).abs() < 1e-3,
                    "frame {frame} column {column}: {a} {b}"
                );
            }
        }
        // One undo step brings the pin back.
        assert!(document.undo());
        assert_eq!(document.pins().len(), 1);
        assert_eq!(document.key_count(), 1);
    }

    #[test]
    fn bad_pins_are_refused_and_skeleton_changes_keep_pins_on_their_joints() {
        let mut document = Document::new(demo_clip());
        let frames = resting_frames();
        let pin = pin_left_foot(&document, frames.clone());
        let refusals = [
            (
                Pin {
                    frames: 10..10,
                    ..pin.clone()
                },
                "PinFrames",
            ),
            (
                Pin {
                    frames: 10..100_000,
                    ..pin.clone()
                },
                "PinFrames",
            ),
            (
                Pin {
                    bones: 50,
                    ..pin.clone()
                },
                "PinChain",
            ),
            (
                Pin {
                    target: Vec3::NAN,
                    ..pin.clone()
                },
                "PinTarget",
            ),
            (
                Pin {
                    blend_out_frames: MAX_BLEND_FRAMES + 1,
                    ..pin.clone()
                },
                "PinBlend",
            ),
        ];
        for (bad, reason) in refusals {
            let refused = document.apply(EditCommand::SetPin { index: 0, pin: bad });
            assert!(
                format!("{refused:?}").starts_with(&format!("Err({reason}")),
                "{refused:?}, not {reason}"
            );
        }
        assert!(document.pins().is_empty());
        assert!(matches!(
            document.apply(EditCommand::SetPin {
                index: 3,
                pin: pin.clone()
            }),
            Err(EditError::PinOutOfRange { .. })
        ));
        assert!(matches!(
            document.apply(EditCommand::RemovePin { index: 0 }),
            Err(EditError::PinOutOfRange { .. })
        ));
        document
            .apply(EditCommand::SetPin {
                index: 0,
                pin: pin.clone(),
            })
            .expect("a pin");
        // A joint added on the head moves the foot's id; the pin follows it.
        let head = document.skeleton().find("Head").expect("a head");
        document
            .apply(EditCommand::InsertJoint {
                above: head,
                name: "Neck2".to_owned(),
            })
            .expect("inserted");
        let foot = document.skeleton().find("LeftFoot").expect("a foot");
        assert_eq!(document.pins().len(), 1);
        assert_eq!(document.pins()[0].joint, foot);
        assert!(foot_at(&document, frames.start + 1).1.distance(pin.target) < 1e-2);
        document
            .apply(EditCommand::RemovePin { index: 0 })
            .expect("removed");
        assert!(document.pins().is_empty());
    }

    #[test]
    fn a_pin_keeps_its_own_joint_of_two_with_one_name_through_a_skeleton_change() {
        // Two legs named alike (exporters do write such files): the pin is on the second.
        let leg = |side: f32| {
            format!(
                "JOINT Leg {{ OFFSET {side} -1 0 CHANNELS 3 Zrotation Xrotation Yrotation \
                 JOINT Shin {{ OFFSET 0 -4 0 CHANNELS 3 Zrotation Xrotation Yrotation \
                 JOINT Foot {{ OFFSET 0 -4 0 CHANNELS 3 Zrotation Xrotation Yrotation \
                 End Site {{ OFFSET 0 0 1 }} }} }} }}"
            )
        };
        let rows = "0 9 0 0 0 0 0 0 0 0 10 0 0 0 0 0 0 0 0 10 0 0 0 0\n".repeat(20);
        let text = format!(
            "HIERARCHY\nROOT Hips {{ OFFSET 0 0 0 CHANNELS 6 Xposition Yposition Zposition \
             Zrotation Xrotation Yrotation {} {} }}\nMOTION\nFrames: 20\nFrame Time: 0.1\n{rows}",
            leg(1.0),
            leg(-1.0)
        );
        let clip = crate::bvh::read_bvh(text).expect("a valid file").clip;
        let feet: Vec<JointId> = clip
            .skeleton
            .ids()
            .filter(|&id| clip.skeleton.joint(id).name == "Foot")
            .collect();
        assert_eq!(feet.len(), 2);
        let mut document = Document::new(clip);
        let pin = Pin {
            joint: feet[1],
            bones: 2,
            frames: 5..15,
            blend_in_frames: 2,
            blend_out_frames: 2,
            target: Vec3::new(-1.0, 1.5, 0.5),
        };
        document
            .apply(EditCommand::SetPin { index: 0, pin })
            .expect("a pin");
        // A joint added on the first leg moves every joint after it.
        document
            .apply(EditCommand::InsertJoint {
                above: feet[0],
                name: "Ankle".to_owned(),
            })
            .expect("inserted");
        let feet_now: Vec<JointId> = document
            .skeleton()
            .ids()
            .filter(|&id| document.skeleton().joint(id).name == "Foot")
            .collect();
        assert_eq!(feet_now.len(), 2);
        assert_ne!(feet_now[1], feet[1], "the second foot moved");
        assert_eq!(document.pins()[0].joint, feet_now[1]);
        // Deleting the pinned joint drops the pin; undo brings both back.
        document
            .apply(EditCommand::DeleteJoint { joint: feet_now[1] })
            .expect("deleted");
        assert!(document.pins().is_empty());
        assert!(document.undo());
        assert_eq!(document.pins()[0].joint, feet_now[1]);
        // A new frame count keeps the skeleton, and the pin where it is.
        document
            .apply(EditCommand::SetFrameCount(12))
            .expect("shorter");
        assert_eq!(document.pins()[0].joint, feet_now[1]);
        assert_eq!(document.pins()[0].frames, 5..12);
    }
}

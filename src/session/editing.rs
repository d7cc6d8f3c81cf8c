//! The session's editing commands: previewed tweaks and keying them, mirroring an edit to the
//! other side, dragging and deleting keys from the timeline, and the rotation handle of the
//! selected joint.
#![forbid(unsafe_code)]

use glam::{Vec2, Vec3};

use crate::edit::ik::{EndOrientation, IkGoal};
use crate::edit::{Document, EditCommand, Mirror, Template, Timing};
use crate::motion::{JointId, Pose, Skeleton};
use crate::scene::handle::{
    IkHandle, OffsetHandle, RotationChannel, RotationHandle, world_from_parent_rotation,
};
use crate::session::{CharacterState, Session, Tweaks};

/// A key being dragged along the timeline: which character and joint (or every joint), and
/// the frame its keys are on now.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KeyDrag {
    /// Character index.
    pub character: usize,
    /// The joint whose keys move; `None` moves the keys of every channel.
    pub joint: Option<JointId>,
    /// The frame the keys are on now (the character's frames).
    pub frame: usize,
}

/// The handle the selected joint shows in the view.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum HandleMode {
    /// Rings that turn it.
    #[default]
    Rotate,
    /// Arrows that move its offset along its parent's axes (to build or fix a skeleton).
    Offset,
    /// A grip on the joint that drags it across the view, the chain above it turning by
    /// inverse kinematics to follow.
    Ik,
    /// No handle.
    Off,
}

/// Frames a new pin eases in and out over.
pub const DEFAULT_PIN_BLEND_FRAMES: usize = 5;

/// Channel columns of `joint`, or of every joint.
fn columns_of(skeleton: &Skeleton, joint: Option<JointId>) -> std::ops::Range<usize> {
    match joint {
        Some(joint) if joint.index() < skeleton.joints().len() => {
            let first = skeleton.first_channel(joint);
            first..first + skeleton.joint(joint).channels.len()
        }
        Some(_) => 0..0,
        None => 0..skeleton.channel_count(),
    }
}

/// Keys `values` (`(channel, value)`) at `frame` as one command.
fn set_keys(frame: usize, values: impl IntoIterator<Item = (usize, f32)>) -> EditCommand {
    EditCommand::Batch(
        values
            .into_iter()
            .map(|(channel, value)| EditCommand::SetKey {
                channel,
                frame,
                value,
                interpolation: Default::default(),
            })
            .collect(),
    )
}

impl Session {
    /// The value shown for a channel now: a tweak, else the document's.
    pub fn shown_value(&self, character: usize, channel: usize) -> Option<f32> {
        let frame = self.character_frame(character)?;
        if let Some(tweaks) = &self.tweaks
            && tweaks.character == character
            && tweaks.frame == frame
            && let Some(value) = tweaks.values.get(&channel)
        {
            return Some(*value);
        }
        self.characters[character].document.value_at(channel, frame)
    }

    pub(super) fn edit(&mut self, character: usize, command: EditCommand) {
        if let Some(result) = self.change_document(character, |document| document.apply(command)) {
            self.last_edit_error = result.err().map(|error| error.to_string());
        }
    }

    /// Runs `change` on a character's document; when it changed the skeleton or the clip's
    /// length, rebuilds what depends on them and finds the selection again by name.
    pub(super) fn change_document<R>(
        &mut self,
        character: usize,
        change: impl FnOnce(&mut Document) -> R,
    ) -> Option<R> {
        let remembered = self.selection_by_name();
        let state = self.characters.get_mut(character)?;
        let result = change(&mut state.document);
        if state.refresh_structure() {
            self.structure_changed(character, remembered);
        }
        Some(result)
    }

    /// The selected joint as `(character, its name, its parent's name, whether it is an End
    /// Site)`, to find it again once joint ids have moved.
    fn selection_by_name(&self) -> Option<(usize, String, Option<String>, bool)> {
        let (character, joint) = self.draw.selected?;
        let document = &self.characters.get(character)?.document;
        let description = document.skeleton().joints().get(joint.index())?;
        let parent = description
            .parent
            .and_then(|parent| document.joint_name(parent))
            .map(str::to_owned);
        Some((
            character,
            document.joint_name(joint)?.to_owned(),
            parent,
            description.is_end_site,
        ))
    }

    /// After a skeleton change of `character`: previews and key drags on it end, the
    /// selection is found again by name (a deleted joint's parent takes it), the followed
    /// joint is kept in range and the clock spans the clips again.
    fn structure_changed(
        &mut self,
        character: usize,
        remembered: Option<(usize, String, Option<String>, bool)>,
    ) {
        if self
            .tweaks
            .as_ref()
            .is_some_and(|tweaks| tweaks.character == character)
        {
            self.tweaks = None;
        }
        if self
            .key_drag
            .is_some_and(|drag| drag.character == character)
        {
            self.key_drag = None;
        }
        let document = &self.characters[character].document;
        if let Some((selected, name, parent, is_end_site)) = remembered
            && selected == character
        {
            let found = if is_end_site {
                parent
                    .as_deref()
                    .and_then(|parent| document.find_joint(parent))
                    .and_then(|parent| document.end_site_of(parent))
            } else {
                document.find_joint(&name).or_else(|| {
                    parent
                        .as_deref()
                        .and_then(|parent| document.find_joint(parent))
                })
            };
            self.draw.selected = Some((character, found.unwrap_or(JointId::ROOT)));
        }
        let joint_count = document.skeleton().joints().len();
        if self.camera.followed.0 == character && self.camera.followed.1.index() >= joint_count {
            self.camera.followed.1 = JointId::ROOT;
        }
        self.restart_clock(true);
    }

    /// Puts a new character from `template` on stage (beside the others unless `replace`)
    /// and selects its root.
    pub(super) fn create_character(&mut self, template: Template, timing: Timing, replace: bool) {
        let document = match Document::new_character(template, timing) {
            Ok(document) => document,
            Err(error) => {
                self.last_edit_error = Some(error.to_string());
                return;
            }
        };
        let state = CharacterState::with_document(
            format!("new {}", template.name()),
            document,
            self.up_override,
        );
        self.add_states(replace, vec![state]);
        self.last_edit_error = None;
        self.select(Some((self.characters.len() - 1, JointId::ROOT)));
    }

    /// Which joints of `character` mirror which, by their names in the document.
    pub fn mirror_of(&self, character: usize) -> Option<Mirror> {
        let document = &self.characters.get(character)?.document;
        Some(Mirror::new(document.skeleton(), |joint| {
            document.joint_name(joint).unwrap_or_default()
        }))
    }

    /// `(channel, value)` followed, when mirroring is on, by the opposite side's channel with
    /// the same change from the capture, mirrored.
    fn with_mirrored(
        &self,
        character: usize,
        frame: usize,
        channel: usize,
        value: f32,
    ) -> Vec<(usize, f32)> {
        let mut values = vec![(channel, value)];
        if !self.mirror {
            return values;
        }
        let document = &self.characters[character].document;
        let mirrored = self
            .mirror_of(character)
            .and_then(|mirror| mirror.mirrored_column(document.skeleton(), channel));
        if let Some((other, sign)) = mirrored
            && let (Some(captured), Some(other_captured)) = (
                document.captured_value(channel, frame),
                document.captured_value(other, frame),
            )
        {
            values.push((other, other_captured + sign * (value - captured)));
        }
        values
    }

    pub(super) fn tweak(&mut self, character: usize, channel: usize, value: f32) {
        let Some(frame) = self.character_frame(character) else {
            return;
        };
        if !value.is_finite() || channel >= self.characters[character].document.channel_count() {
            return;
        }
        let values = self.with_mirrored(character, frame, channel, value);
        self.preview_or_key(character, frame, values);
    }

    /// Previews `values` at `frame` of `character` on top of the previews there, or keys
    /// them at once with auto-key.
    fn preview_or_key(&mut self, character: usize, frame: usize, values: Vec<(usize, f32)>) {
        if self.auto_key {
            self.edit(character, set_keys(frame, values));
            return;
        }
        let same_place = self
            .tweaks
            .as_ref()
            .is_some_and(|tweaks| tweaks.character == character && tweaks.frame == frame);
        if !same_place {
            self.tweaks = Some(Tweaks {
                character,
                frame,
                values: Default::default(),
            });
        }
        if let Some(tweaks) = &mut self.tweaks {
            tweaks.values.extend(values);
        }
    }

    /// Solves a reach on the pose shown (the view's world: the solution does not depend on
    /// the character's placement, which only turns, shifts and scales it) and previews it
    /// as tweaks, or keys it at once with auto-key.
    pub(super) fn reach(&mut self, character: usize, joint: JointId, target: Vec3, bones: usize) {
        if self.clock.is_playing() {
            self.last_edit_error = Some("Pause to pose with inverse kinematics".to_owned());
            return;
        }
        let Some(frame) = self.character_frame(character) else {
            return;
        };
        // The pose shown must be this frame's with the previews on it, also for a second
        // reach carried out before the next drawing.
        self.update_poses();
        let state = &self.characters[character];
        let mut row = Vec::new();
        state.document.evaluated_row(frame, &mut row);
        if let Some(tweaks) = self
            .tweaks
            .as_ref()
            .filter(|tweaks| tweaks.character == character && tweaks.frame == frame)
        {
            for (&channel, &value) in &tweaks.values {
                if let Some(slot) = row.get_mut(channel) {
                    *slot = value;
                }
            }
        }
        // The row shown: keys, previews, then pins.
        let mut kinematics = state.kinematics.clone();
        state
            .document
            .apply_pins(frame, &mut kinematics, &mut Pose::default(), &mut row);
        let goal = IkGoal {
            end: joint,
            bones,
            target,
            pole: None,
            end_orientation: EndOrientation::Keep,
        };
        let solution =
            match crate::edit::ik::solve(state.document.skeleton(), &state.pose, &row, &goal) {
                Ok(solution) => solution,
                Err(error) => {
                    self.last_edit_error = Some(error.to_string());
                    return;
                }
            };
        self.last_edit_error = None;
        let mut values = solution.values;
        // Mirroring moves the opposite joint by the reflected movement, solved on its own
        // chain when it shares no joint with this one.
        let skeleton = state.document.skeleton();
        let chain_of = |end: JointId| -> Vec<JointId> { skeleton.chain_from(end, bones).collect() };
        if self.mirror
            && let Some(mirror) = self.mirror_of(character)
            && let Some(opposite) = mirror.opposite(joint)
            && opposite != joint
            // Two chains that meet (a long one reaching into the spine) would fight.
            && {
                let ours = chain_of(joint);
                chain_of(opposite).iter().all(|other| !ours.contains(other))
            }
            && let Some(joint_now) = state.pose.world_from_joint.get(joint.index())
            && let Some(opposite_now) = state.pose.world_from_joint.get(opposite.index())
        {
            // Reflect across the file's side axis, seen in the view's world.
            let display_from_file = state.up.display_from_file().rotation;
            let mut movement =
                display_from_file.inverse() * (target - Vec3::from(joint_now.translation));
            movement[mirror.side_axis()] = -movement[mirror.side_axis()];
            let opposite_goal = IkGoal {
                end: opposite,
                target: Vec3::from(opposite_now.translation) + display_from_file * movement,
                ..goal
            };
            if let Ok(opposite_solution) =
                crate::edit::ik::solve(state.document.skeleton(), &state.pose, &row, &opposite_goal)
            {
                values.extend(opposite_solution.values);
            }
        }
        self.preview_or_key(character, frame, values);
    }

    /// Pins `joint` of `character` where it is shown now (keys and pins, not previews).
    pub(super) fn pin_joint(
        &mut self,
        character: usize,
        joint: JointId,
        frames: Option<std::ops::Range<usize>>,
    ) {
        let Some(frame) = self.character_frame(character) else {
            return;
        };
        let state = &self.characters[character];
        let document = &state.document;
        let skeleton = document.skeleton();
        if joint.index() >= skeleton.joints().len() {
            return;
        }
        let bones = self.ik_chain_bones(character, joint);
        if bones == 0 {
            self.last_edit_error = Some(if skeleton.joint(joint).parent.is_none() {
                "A root has no chain above it to pin it by".to_owned()
            } else {
                "Only the root is above this joint: tick Root beside the IK chain to pin it by \
                 the root"
                    .to_owned()
            });
            return;
        }
        let frames = frames.unwrap_or_else(|| {
            let second = (1.0 / document.captured().motion.frame_time_secs()).round() as usize;
            let next_key = document.keyed_frames().into_iter().find(|&key| key > frame);
            let end = next_key.map_or(frame.saturating_add(second.max(1)), |key| key + 1);
            frame..end.min(document.frame_count())
        });
        let mut kinematics = state.kinematics.clone();
        let mut pose = Pose::default();
        let mut row = Vec::new();
        document.evaluate_frame_with_row(frame, &mut kinematics, &mut pose, &mut row);
        let Some(at) = pose.world_from_joint.get(joint.index()) else {
            return;
        };
        let pin = crate::edit::Pin {
            joint,
            bones,
            frames,
            blend_in_frames: DEFAULT_PIN_BLEND_FRAMES,
            blend_out_frames: DEFAULT_PIN_BLEND_FRAMES,
            target: at.translation.into(),
        };
        let index = document.pins().len();
        self.edit(character, EditCommand::SetPin { index, pin });
    }

    pub(super) fn key_tweaks(&mut self) {
        let Some(tweaks) = self.tweaks.take() else {
            return;
        };
        self.edit(tweaks.character, set_keys(tweaks.frame, tweaks.values));
    }

    /// Keys every channel of `joint` with the value shown (and, when mirroring, the opposite
    /// joint's with the mirrored change).
    pub(super) fn key_joint(&mut self, character: usize, joint: JointId) {
        let Some(state) = self.characters.get(character) else {
            return;
        };
        let columns = columns_of(state.document.skeleton(), Some(joint));
        let Some(frame) = self.character_frame(character) else {
            return;
        };
        let values: Vec<(usize, f32)> = columns
            .filter_map(|channel| {
                let value = self.shown_value(character, channel)?;
                Some(self.with_mirrored(character, frame, channel, value))
            })
            .flatten()
            .collect();
        self.tweaks = None;
        self.edit(character, set_keys(frame, values));
    }

    /// Starts dragging the keys on `frame` of `joint` (every joint for `None`) along the
    /// timeline: one undo step until [`Session::end_key_drag`].
    pub(super) fn begin_key_drag(
        &mut self,
        character: usize,
        joint: Option<JointId>,
        frame: usize,
    ) {
        self.end_key_drag();
        let Some(state) = self.characters.get_mut(character) else {
            return;
        };
        state.document.begin_group();
        self.tweaks = None;
        self.key_drag = Some(KeyDrag {
            character,
            joint,
            frame,
        });
    }

    /// Moves the dragged keys to `frame`. Where another key is in the way on any of their
    /// channels they stay where they are.
    pub(super) fn drag_key_to(&mut self, frame: usize) {
        let Some(drag) = self.key_drag else {
            return;
        };
        let Some(state) = self.characters.get_mut(drag.character) else {
            self.key_drag = None;
            return;
        };
        let frame = frame.min(state.document.frame_count().saturating_sub(1));
        if frame == drag.frame {
            return;
        }
        let document = &state.document;
        let columns = columns_of(document.skeleton(), drag.joint);
        let moving: Vec<usize> = columns
            .filter(|&channel| document.key_at(channel, drag.frame).is_some())
            .collect();
        if moving.is_empty()
            || moving
                .iter()
                .any(|&channel| document.key_at(channel, frame).is_some())
        {
            return;
        }
        let commands = moving
            .into_iter()
            .map(|channel| EditCommand::MoveKey {
                channel,
                from_frame: drag.frame,
                to_frame: frame,
            })
            .collect();
        match state.document.apply(EditCommand::Batch(commands)) {
            Ok(()) => {
                self.last_edit_error = None;
                self.key_drag = Some(KeyDrag { frame, ..drag });
            }
            Err(error) => self.last_edit_error = Some(error.to_string()),
        }
    }

    /// Ends a key drag (its moves become one undo step).
    pub(super) fn end_key_drag(&mut self) {
        if let Some(drag) = self.key_drag.take()
            && let Some(state) = self.characters.get_mut(drag.character)
        {
            state.document.end_group();
        }
    }

    /// Deletes the keys on `frame` of `joint` (every joint for `None`), as one undo step.
    pub(super) fn delete_keys(&mut self, character: usize, joint: Option<JointId>, frame: usize) {
        let Some(state) = self.characters.get(character) else {
            return;
        };
        let document = &state.document;
        let commands: Vec<EditCommand> = columns_of(document.skeleton(), joint)
            .filter(|&channel| document.key_at(channel, frame).is_some())
            .map(|channel| EditCommand::DeleteKey { channel, frame })
            .collect();
        if !commands.is_empty() {
            self.tweaks = None;
            self.edit(character, EditCommand::Batch(commands));
        }
    }

    /// The selected joint and its character, when it shows a handle of kind `mode`.
    fn handle_target(&self, mode: HandleMode) -> Option<(usize, JointId, &CharacterState)> {
        if self.handle_mode != mode {
            return None;
        }
        let (character, joint) = self.draw.selected?;
        let state = self.characters.get(character)?;
        (state.visible && joint.index() < state.document.skeleton().joints().len())
            .then_some((character, joint, state))
    }

    /// The inverse-kinematics handle of the selected joint in the last view drawn, which is
    /// `view_size_px` big: the joint and the chain of [`Session::ik_chain_bones`] above it
    /// (stopping below the root unless it is included); `None` unless the handle mode is
    /// [`HandleMode::Ik`] and a joint with a chain to turn is selected.
    pub fn ik_handle(&self, view_size_px: Vec2) -> Option<IkHandle> {
        let (character, joint, state) = self.handle_target(HandleMode::Ik)?;
        let skeleton = state.document.skeleton();
        let bones = self.ik_chain_bones(character, joint);
        let chain = skeleton.chain_above(joint, bones).filter(|_| bones > 0)?;
        let positions: Vec<Vec3> = chain
            .iter()
            .map(|id| {
                state
                    .pose
                    .world_from_joint
                    .get(id.index())
                    .map(|world| Vec3::from(world.translation))
            })
            .collect::<Option<_>>()?;
        let (eye, clip_from_world) = self.last_view?;
        IkHandle::new(positions, eye, clip_from_world, view_size_px)
    }

    /// The offset handle of the selected joint in the last view drawn, which is
    /// `view_size_px` big; `None` unless the handle mode is [`HandleMode::Offset`] and a joint
    /// is selected.
    pub fn offset_handle(&self, view_size_px: Vec2) -> Option<OffsetHandle> {
        let (character, joint, state) = self.handle_target(HandleMode::Offset)?;
        let skeleton = state.document.skeleton();
        let description = skeleton.joints().get(joint.index())?;
        let angles: Vec<(usize, f32)> = skeleton
            .rotation_channels(joint)
            .map(|(column, axis)| Some((axis, self.shown_value(character, column)?)))
            .collect::<Option<_>>()?;
        let world_from_joint = state.pose.world_from_joint.get(joint.index())?;
        let (eye, clip_from_world) = self.last_view?;
        OffsetHandle::new(
            world_from_joint.translation.into(),
            description.offset,
            world_from_parent_rotation(world_from_joint, &angles),
            eye,
            clip_from_world,
            view_size_px,
        )
        .map(|handle| handle.shown_at_scale(state.display_scale()))
    }

    /// The rotation handle of the selected joint in the last view drawn, which is
    /// `view_size_px` big; `None` when it is hidden, nothing is selected, or the joint has no
    /// rotation channel.
    pub fn rotation_handle(&self, view_size_px: Vec2) -> Option<RotationHandle> {
        let (character, joint, state) = self.handle_target(HandleMode::Rotate)?;
        let skeleton = state.document.skeleton();
        let channels: Vec<RotationChannel> = skeleton
            .rotation_channels(joint)
            .map(|(column, axis)| {
                Some(RotationChannel {
                    column,
                    axis,
                    degrees: self.shown_value(character, column)?,
                })
            })
            .collect::<Option<_>>()?;
        let world_from_joint = state.pose.world_from_joint.get(joint.index())?;
        let (eye, clip_from_world) = self.last_view?;
        RotationHandle::new(
            world_from_joint,
            channels,
            eye,
            clip_from_world,
            view_size_px,
        )
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use crate::demo::demo_clip;
    use crate::motion::Channel;
    use crate::session::{
        CharactersCommand, EditingCommand, NewCharacter, PlaybackCommand, SelectionCommand, Session,
    };

    fn demo_session() -> Session {
        let mut session = Session::new(vec![NewCharacter::without_file("demo", demo_clip())], 1.5);
        session.update_poses();
        session
    }

    fn column(session: &Session, joint: &str, channel: Channel) -> usize {
        let skeleton = session.characters[0].document.skeleton();
        let joint = skeleton.find(joint).expect("the joint");
        skeleton.channel_index(joint, channel).expect("the channel")
    }

    #[test]
    fn a_reach_previews_a_leg_at_the_point_shown_and_keys_it_as_one_step() {
        let mut session = demo_session();
        // The view's placement: twice the size and shifted aside.
        session.apply(CharactersCommand::SetScale(0, 2.0));
        session.apply(CharactersCommand::SetSideOffset(0, 50.0));
        session.apply(PlaybackCommand::SeekFrame(40));
        session.update_poses();
        let foot = session.characters[0]
            .document
            .skeleton()
            .find("LeftFoot")
            .expect("a foot");
        let place_of = |session: &Session, name: &str| -> Vec3 {
            let joint = session.characters[0]
                .document
                .skeleton()
                .find(name)
                .expect("a foot");
            session.characters[0].pose().world_from_joint[joint.index()]
                .translation
                .into()
        };
        let shown = |session: &Session| place_of(session, "LeftFoot");
        let other_foot = |session: &Session| place_of(session, "RightFoot");
        let reach = |target: Vec3, bones: usize| EditingCommand::Reach {
            character: 0,
            joint: foot,
            target,
            bones,
        };
        let right_before = other_foot(&session);
        let target = shown(&session) + Vec3::new(8.0, 18.0, 12.0);
        session.apply(reach(target, 2));
        session.update_poses();
        assert!(
            shown(&session).distance(target) < 1e-2,
            "{}",
            shown(&session)
        );
        assert_eq!(other_foot(&session), right_before);
        assert!(!session.has_unsaved_edits(), "a preview, not an edit");
        // A second reach in the same drag starts from the first.
        let further = target + Vec3::new(2.0, 0.0, 0.0);
        session.apply(reach(further, 2));
        session.update_poses();
        assert!(shown(&session).distance(further) < 1e-2);
        session.apply(EditingCommand::KeyTweaks);
        assert!(session.has_unsaved_edits());
        session.update_poses();
        assert!(
            shown(&session).distance(further) < 1e-2,
            "the keys hold the pose"
        );
        session.apply(EditingCommand::Undo);
        assert!(!session.has_unsaved_edits(), "one undo step");
        // While playing, a reach is refused and says why.
        session.apply(PlaybackCommand::TogglePlaying);
        session.apply(reach(target, 2));
        assert!(session.tweaks.is_none());
        assert!(
            session
                .last_edit_error()
                .is_some_and(|error| error.contains("Pause"))
        );
        // With Mirror on, the other leg turns the mirrored way: the right foot moves by the
        // left's movement reflected across the side axis.
        session.apply(PlaybackCommand::TogglePlaying);
        let side = session.mirror_of(0).expect("the demo mirrors").side_axis();
        session.update_poses();
        let (left_before, right_before) = (shown(&session), other_foot(&session));
        session.apply(EditingCommand::SetMirror(true));
        session.apply(reach(target, 2));
        session.update_poses();
        assert!(shown(&session).distance(target) < 1e-2);
        let mut reflected = target - left_before;
        reflected[side] = -reflected[side];
        let right_moved = other_foot(&session) - right_before;
        assert!(
            right_moved.distance(reflected) < 1e-2,
            "{right_moved} against {reflected}"
        );
        session.apply(EditingCommand::DiscardTweaks);
        session.apply(EditingCommand::SetMirror(false));
        // A chain longer than the skeleton says so.
        session.apply(reach(target, 40));
        assert!(
            session
                .last_edit_error()
                .is_some_and(|error| error.contains("a chain of 40 bones"))
        );
    }

    #[test]
    fn a_knee_reach_turns_the_thigh_and_leaves_the_root_alone_unless_the_root_is_included() {
        let mut session = demo_session();
        let _ = session.scene_view(1.5);
        let size = glam::Vec2::new(900.0, 600.0);
        let skeleton = session.characters[0].document.skeleton().clone();
        let knee = skeleton.find("LeftLeg").expect("a knee");
        let root_columns = 0..skeleton.joint(crate::motion::JointId::ROOT).channels.len();
        let thigh_x = column(&session, "LeftUpLeg", Channel::RotationX);
        session.apply(SelectionCommand::SelectJoint(Some((0, knee))));
        session.apply(EditingCommand::SetHandleMode(super::HandleMode::Ik));
        assert_eq!(session.ik_bones(), 2);
        assert!(!session.ik_includes_root());
        // Drags the knee forward and up as the handle would, keys it, and gives the keyed
        // channels.
        let reach_knee = |session: &mut Session| -> Vec<usize> {
            let handle = session.ik_handle(size).expect("a handle on the knee");
            let at: Vec3 = session.characters[0].pose().world_from_joint[knee.index()]
                .translation
                .into();
            session.apply(EditingCommand::Reach {
                character: 0,
                joint: knee,
                target: at + Vec3::new(0.0, 6.0, 8.0),
                bones: handle.bones(),
            });
            session.apply(EditingCommand::KeyTweaks);
            let document = &session.characters[0].document;
            (0..document.channel_count())
                .filter(|&channel| document.key_at(channel, 0).is_some())
                .collect()
        };
        assert_eq!(session.ik_handle(size).expect("a handle").bones(), 1);
        let keyed = reach_knee(&mut session);
        assert!(keyed.contains(&thigh_x), "{keyed:?}");
        let document = &session.characters[0].document;
        for channel in root_columns.clone() {
            assert!(!keyed.contains(&channel), "root channel {channel} keyed");
            assert_eq!(
                document.value_at(channel, 0).map(f32::to_bits),
                document.captured_value(channel, 0).map(f32::to_bits)
            );
        }
        session.apply(EditingCommand::Undo);
        // With the root included the chain's two bones turn the hips as well.
        session.apply(EditingCommand::SetIkIncludesRoot(true));
        session.update_poses();
        assert_eq!(session.ik_handle(size).expect("a handle").bones(), 2);
        let keyed = reach_knee(&mut session);
        let document = &session.characters[0].document;
        let moved = root_columns.filter(|channel| {
            keyed.contains(channel)
                && document.value_at(*channel, 0) != document.captured_value(*channel, 0)
        });
        assert!(moved.count() > 0, "the root did not turn: {keyed:?}");
        // A hand's two bones do not reach the root: the same chain either way.
        let hand = skeleton.find("LeftHand").expect("a hand");
        assert_eq!(session.ik_chain_bones(0, hand), 2);
        session.apply(EditingCommand::SetIkIncludesRoot(false));
        assert_eq!(session.ik_chain_bones(0, hand), 2);
    }

    #[test]
    fn a_pin_takes_the_handles_chain_and_stops_below_the_root_by_the_same_rule() {
        let mut session = demo_session();
        let skeleton = session.characters[0].document.skeleton().clone();
        let pin_bones = |session: &mut Session, name: &str| -> Option<usize> {
            let joint = skeleton.find(name).expect("the joint");
            let pins_before = session.characters[0].document.pins().len();
            session.apply(EditingCommand::PinJoint {
                character: 0,
                joint,
                frames: Some(10..20),
            });
            let pins = session.characters[0].document.pins();
            (pins.len() > pins_before).then(|| pins[pins.len() - 1].bones)
        };
        assert_eq!(pin_bones(&mut session, "LeftLeg"), Some(1));
        assert_eq!(pin_bones(&mut session, "LeftUpLeg"), None);
        assert!(
            session
                .last_edit_error()
                .is_some_and(|error| error.contains("tick Root")),
            "{:?}",
            session.last_edit_error()
        );
        session.apply(EditingCommand::SetIkIncludesRoot(true));
        assert_eq!(pin_bones(&mut session, "LeftLeg"), Some(2));
        assert_eq!(pin_bones(&mut session, "LeftUpLeg"), Some(1));
    }

    #[test]
    fn a_pinned_foot_stays_put_as_the_body_moves_until_the_pin_goes() {
        let mut session = demo_session();
        let foot = session.characters[0]
            .document
            .skeleton()
            .find("LeftFoot")
            .expect("a foot");
        let shown_foot = |session: &mut Session, frame: usize| -> Vec3 {
            session.apply(PlaybackCommand::SeekFrame(frame));
            session.update_poses();
            session.characters[0].pose().world_from_joint[foot.index()]
                .translation
                .into()
        };
        // Frames where the capture's foot travels with the body.
        let (from, to) = (40, 46);
        let travelled = shown_foot(&mut session, from).distance(shown_foot(&mut session, to));
        assert!(travelled > 1.0, "{travelled}");
        session.apply(PlaybackCommand::SeekFrame(from));
        session.apply(EditingCommand::PinJoint {
            character: 0,
            joint: foot,
            frames: Some(from..to + 1),
        });
        assert_eq!(session.last_edit_error(), None);
        let pins = session.characters[0].document.pins().to_vec();
        assert_eq!(pins.len(), 1);
        assert_eq!(pins[0].bones, 2, "the IK handle's chain length");
        let held = shown_foot(&mut session, from);
        for frame in from..=to {
            let now = shown_foot(&mut session, frame);
            assert!(
                now.distance(held) < 1e-2,
                "frame {frame}: {now} from {held}"
            );
        }
        assert!(session.has_unsaved_edits());
        session.apply(EditingCommand::Undo);
        assert!(session.characters[0].document.pins().is_empty());
        let free = shown_foot(&mut session, from).distance(shown_foot(&mut session, to));
        assert!((free - travelled).abs() < 1e-3);
        // A root has nothing above it to pin it by.
        session.apply(EditingCommand::PinJoint {
            character: 0,
            joint: crate::motion::JointId::ROOT,
            frames: None,
        });
        assert!(
            session
                .last_edit_error()
                .is_some_and(|error| error.contains("root"))
        );
    }

    #[test]
    fn skeleton_changes_rebuild_the_character_and_keep_the_selection() {
        use crate::edit::{EditCommand, Falloff, Template, Timing};
        use crate::motion::{ChannelLayout, JointId};
        let mut session = demo_session();
        session.apply(CharactersCommand::CreateCharacter {
            template: Template::Chain,
            timing: Timing::default(),
            replace: false,
        });
        assert_eq!(session.characters.len(), 2);
        assert_eq!(session.draw.selected, Some((1, JointId::ROOT)));
        assert!(
            session.characters[1].side_offset > 0.0,
            "not beside the demo"
        );
        assert_eq!(session.characters[1].document.falloff(), Falloff::Hold);
        let joints_before = session.characters[1].document.skeleton().joints().len();
        let find = |session: &Session, name: &str| {
            session.characters[1]
                .document
                .find_joint(name)
                .expect("the joint")
        };
        let segment = find(&session, "Segment2");
        session.apply(SelectionCommand::SelectJoint(Some((1, segment))));
        let name = session.characters[1].document.free_joint_name("Joint");
        session.apply(EditingCommand::Edit {
            character: 1,
            command: EditCommand::AddJoint {
                parent: segment,
                name: name.clone(),
                offset: Vec3::new(5.0, 0.0, 0.0),
                channels: ChannelLayout::JOINT,
            },
        });
        assert_eq!(session.last_edit_error, None);
        session.update_poses();
        let added = find(&session, &name);
        let segment = find(&session, "Segment2");
        assert_eq!(session.draw.selected, Some((1, segment)));
        let pose = session.characters[1].pose();
        assert_eq!(
            pose.world_from_joint.len(),
            session.characters[1].document.skeleton().joints().len()
        );
        // In the file's units: the chain is shown at the demo's height.
        let apart = Vec3::from(
            pose.world_from_joint[added.index()].translation
                - pose.world_from_joint[segment.index()].translation,
        ) / session.characters[1].display_scale();
        assert!(
            (apart - Vec3::new(5.0, 0.0, 0.0)).length() < 1e-4,
            "{apart}"
        );
        // Deleting the selected joint selects its parent.
        session.apply(EditingCommand::Edit {
            character: 1,
            command: EditCommand::DeleteJoint { joint: segment },
        });
        session.update_poses();
        assert_eq!(session.draw.selected, Some((1, find(&session, "Segment1"))));
        session.apply(EditingCommand::Undo);
        session.apply(EditingCommand::Undo);
        session.update_poses();
        assert_eq!(
            session.characters[1].document.skeleton().joints().len(),
            joints_before
        );
        assert_eq!(session.draw.selected, Some((1, find(&session, "Segment1"))));
        // A longer clip makes the shared clock longer: 300 frames at 30 fps is 10 s, 600 of
        // the demo's 60 fps frames.
        session.apply(EditingCommand::Edit {
            character: 1,
            command: EditCommand::SetFrameCount(300),
        });
        assert_eq!(session.clock.frame_count(), 600);
    }

    #[test]
    fn mirroring_keys_the_opposite_side_with_the_reflected_change() {
        let mut session = demo_session();
        session.apply(EditingCommand::SetMirror(true));
        let left_z = column(&session, "LeftArm", Channel::RotationZ);
        let right_z = column(&session, "RightArm", Channel::RotationZ);
        let left_x = column(&session, "LeftArm", Channel::RotationX);
        let right_x = column(&session, "RightArm", Channel::RotationX);
        let document = &session.characters[0].document;
        let (left_z_before, right_z_before) = (
            document.captured_value(left_z, 0).expect("a value"),
            document.captured_value(right_z, 0).expect("a value"),
        );
        let (left_x_before, right_x_before) = (
            document.captured_value(left_x, 0).expect("a value"),
            document.captured_value(right_x, 0).expect("a value"),
        );
        for (channel, value) in [
            (left_z, left_z_before + 30.0),
            (left_x, left_x_before - 12.0),
        ] {
            session.apply(EditingCommand::Tweak {
                character: 0,
                channel,
                value,
            });
        }
        // The preview shows both sides at once.
        let shown = session.shown_value(0, right_z).expect("a value");
        assert!((shown - (right_z_before - 30.0)).abs() < 1e-4, "{shown}");
        session.apply(EditingCommand::KeyTweaks);
        let document = &session.characters[0].document;
        assert_eq!(document.key_count(), 4);
        let right_z_key = document.key_at(right_z, 0).expect("a mirrored key").value;
        assert!((right_z_key - (right_z_before - 30.0)).abs() < 1e-4);
        let right_x_key = document.key_at(right_x, 0).expect("a mirrored key").value;
        assert!((right_x_key - (right_x_before - 12.0)).abs() < 1e-4);
        // One undo step for both sides.
        session.apply(EditingCommand::Undo);
        assert_eq!(session.characters[0].document.key_count(), 0);
        // Without mirroring only the tweaked side is keyed.
        session.apply(EditingCommand::SetMirror(false));
        session.apply(EditingCommand::Tweak {
            character: 0,
            channel: left_z,
            value: 5.0,
        });
        session.apply(EditingCommand::KeyTweaks);
        assert_eq!(session.characters[0].document.key_count(), 1);
    }

    #[test]
    fn dragging_a_key_moves_it_as_one_step_and_stops_at_other_keys() {
        let mut session = demo_session();
        let skeleton = session.characters[0].document.skeleton().clone();
        let knee = skeleton.find("LeftLeg").expect("LeftLeg");
        let knee_x = column(&session, "LeftLeg", Channel::RotationX);
        let hips_y = column(&session, "Hips", Channel::RotationY);
        session.apply(SelectionCommand::SelectJoint(Some((0, knee))));
        session.apply(EditingCommand::KeyJoint {
            character: 0,
            joint: knee,
        });
        session.apply(PlaybackCommand::SeekFrame(20));
        session.update_poses();
        session.apply(EditingCommand::KeyJoint {
            character: 0,
            joint: knee,
        });
        let keys_per_frame = skeleton.joint(knee).channels.len();
        assert_eq!(
            session.characters[0].document.key_count(),
            2 * keys_per_frame
        );
        session.apply(EditingCommand::Tweak {
            character: 0,
            channel: hips_y,
            value: 10.0,
        });
        session.apply(EditingCommand::KeyTweaks);
        let steps_before = session.characters[0].document.undo_step_count();
        session.apply(EditingCommand::BeginKeyDrag {
            character: 0,
            joint: Some(knee),
            frame: 0,
        });
        for frame in [1, 3, 7] {
            session.apply(EditingCommand::DragKeyTo(frame));
        }
        // Frame 20 holds the knee's other keys: the drag stops short of them.
        session.apply(EditingCommand::DragKeyTo(20));
        assert_eq!(session.key_drag.map(|drag| drag.frame), Some(7));
        session.apply(EditingCommand::EndKeyDrag);
        let document = &session.characters[0].document;
        assert_eq!(document.undo_step_count(), steps_before + 1);
        assert!(document.key_at(knee_x, 0).is_none());
        assert!(document.key_at(knee_x, 7).is_some());
        assert!(document.key_at(knee_x, 20).is_some());
        // The hips' key at frame 20 did not move with the knee's.
        assert!(document.key_at(hips_y, 20).is_some());
        session.apply(EditingCommand::Undo);
        assert!(session.characters[0].document.key_at(knee_x, 0).is_some());
        // Deleting every joint's keys on a frame.
        session.apply(EditingCommand::DeleteKeys {
            character: 0,
            joint: None,
            frame: 20,
        });
        let document = &session.characters[0].document;
        assert!(document.key_at(knee_x, 20).is_none());
        assert!(document.key_at(hips_y, 20).is_none());
        assert_eq!(document.key_count(), keys_per_frame);
    }

    #[test]
    fn the_handle_belongs_to_the_selected_joint_and_turns_it() {
        let mut session = demo_session();
        let _ = session.scene_view(1.5);
        let size = glam::Vec2::new(900.0, 600.0);
        assert!(session.rotation_handle(size).is_none());
        let skeleton = session.characters[0].document.skeleton().clone();
        let shoulder = skeleton.find("LeftArm").expect("LeftArm");
        session.apply(SelectionCommand::SelectJoint(Some((0, shoulder))));
        let handle = session.rotation_handle(size).expect("a handle");
        assert_eq!(handle.channels.len(), 3);
        assert!(handle.has_view_ring());
        let values = handle.turn_about_view(0.4).expect("a view turn");
        for (channel, value) in values {
            session.apply(EditingCommand::Tweak {
                character: 0,
                channel,
                value,
            });
        }
        let before = session.characters[0].pose.world_from_joint[shoulder.index()].rotation;
        session.update_poses();
        let after = session.characters[0].pose.world_from_joint[shoulder.index()].rotation;
        assert!(before.angle_between(after) > 0.3);
        session.apply(EditingCommand::SetHandleMode(super::HandleMode::Off));
        assert!(session.rotation_handle(size).is_none());
        // The offset handle moves the joint along its parent's axes.
        session.apply(EditingCommand::SetHandleMode(super::HandleMode::Offset));
        assert!(session.rotation_handle(size).is_none());
        let handle = session.offset_handle(size).expect("an offset handle");
        let (axis, from, to) = handle.arrows()[1];
        let offset = handle.dragged_offset(axis, from, to);
        session.apply(EditingCommand::Edit {
            character: 0,
            command: crate::edit::EditCommand::SetOffset {
                joint: shoulder,
                offset,
            },
        });
        session.update_poses();
        let moved = session.characters[0].pose.world_from_joint[shoulder.index()].translation;
        let _ = session.scene_view(1.5);
        let moved_px = session
            .offset_handle(size)
            .expect("an offset handle")
            .arrows()[1]
            .1;
        assert!(moved.is_finite());
        assert!(
            moved_px.distance(to) < 2.0,
            "the joint is at {moved_px}, the arrow's tip was at {to}"
        );
    }
}

//! The viewer's session: the characters on stage, the shared playback clock, the camera and
//! what is drawn. It knows nothing of windows, egui or Vulkan; the interface reads it and
//! sends [`Command`]s, which [`Session::apply`] carries out in this one place.
#![forbid(unsafe_code)]

mod camera_rig;
mod character;
mod command;
pub mod compare;
mod curves;
mod editing;
mod feet;
pub mod recovery;
mod stage;
pub mod trails;

use glam::Vec3;

use crate::edit::Document;
use crate::motion::{JointId, PlaybackClock, Sampling};
use crate::scene::{
    Bounds, Character, DrawOptions, OrbitCamera, SceneView, UpAxis, character_color,
};

pub use camera_rig::{CameraRig, CentreMoved};
pub use character::{CharacterState, NewCharacter};
pub use command::{
    CameraCommand, CharactersCommand, Command, DisplayCommand, EditingCommand, FeetCommand,
    PlaybackCommand, SelectionCommand,
};
pub use curves::{CurvePreview, CurvesCommand, CurvesReport};
pub use editing::{HandleMode, KeyDrag};
pub use feet::{
    CharacterFeet, ContactId, FOOT_COLORS_SRGB, FixSliding, Footprint, SELECTED_CONTACT_SRGB,
    foot_color_srgb,
};

/// Bones the inverse-kinematics handle turns at first: a limb's two.
pub const DEFAULT_IK_BONES: usize = 2;

/// Values previewed on one character's channels at one frame, not yet keys.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tweaks {
    /// Character index.
    pub character: usize,
    /// The frame of that character they apply to.
    pub frame: usize,
    /// Channel column to value.
    pub values: std::collections::BTreeMap<usize, f32>,
}

/// The viewer's state.
#[derive(Clone)]
pub struct Session {
    /// The characters on stage, in list order.
    characters: Vec<CharacterState>,
    /// The shared clock, in the first character's frames, spanning the longest clip.
    clock: PlaybackClock,
    /// The camera and its orbit centre.
    camera: CameraRig,
    /// What is drawn of each character.
    draw: DrawOptions,
    /// How poses between frames are shown while playing: interpolated (`Linear`), or the raw
    /// frame shown now (`Nearest`).
    sampling: Sampling,
    /// The up axis every character is shown with, overriding the guess of each; `None`
    /// shows each with its own guess.
    up_override: Option<UpAxis>,
    /// Whether every character is shown as tall as the first, as the user chose; `None`
    /// follows [`Session::heights_differ`].
    common_height_choice: Option<bool>,
    /// Whether each root's travel across the floor is hidden.
    in_place: bool,
    /// Motion trails, a View option.
    trails: crate::scene::trails::TrailSettings,
    /// The joints named trails follow.
    trail_names: Vec<String>,
    /// Ghosts, a View option.
    ghosts: crate::scene::trails::GhostSettings,
    /// Which takes are compared, if any.
    compare_choice: Option<compare::CompareChoice>,
    /// Their comparison, as of the last update.
    comparison: Option<compare::ComparisonState>,
    /// Values previewed but not keyed.
    tweaks: Option<Tweaks>,
    /// Whether every tweak becomes a key at once.
    auto_key: bool,
    /// Whether tweaks and keys are mirrored to the other side.
    mirror: bool,
    /// Which handle the selected joint shows in the view.
    handle_mode: HandleMode,
    /// Bones above the joint that the inverse-kinematics handle turns.
    ik_bones: usize,
    /// Whether the inverse-kinematics chain may turn a root (else it stops below it).
    ik_includes_root: bool,
    /// The keys being dragged along the timeline.
    key_drag: Option<KeyDrag>,
    /// Why the last edit was refused, for the interface to show.
    last_edit_error: Option<String>,
    /// The character the Edit panel, Save and Undo act on (an index into `characters`). A
    /// joint selected on a character makes it active; clearing the selection keeps it.
    active: usize,
    /// Characters added so far, for picking the next colour.
    colors_used: usize,
    row: Vec<f32>,
    /// The next frame's row, when poses are interpolated.
    next_row: Vec<f32>,
    /// The eye and `clip_from_world` of the last view drawn, for picking.
    last_view: Option<(glam::Vec3, glam::Mat4)>,
    /// Filter previews, the flips and jitter measured, and the last curve report.
    curves: curves::CurvesState,
}

impl Session {
    /// A session showing `characters`, paused at frame 0, framed for a view `aspect` wide.
    pub fn new(characters: Vec<NewCharacter>, aspect: f32) -> Session {
        let mut session = Session {
            characters: Vec::new(),
            clock: PlaybackClock::new(1.0 / 30.0, 1),
            camera: CameraRig::new(&Bounds::empty(), aspect),
            draw: DrawOptions::default(),
            sampling: Sampling::Linear,
            up_override: None,
            common_height_choice: None,
            in_place: false,
            trails: Default::default(),
            trail_names: Vec::new(),
            ghosts: Default::default(),
            compare_choice: None,
            comparison: None,
            tweaks: None,
            auto_key: false,
            mirror: false,
            handle_mode: HandleMode::Rotate,
            ik_bones: DEFAULT_IK_BONES,
            ik_includes_root: false,
            key_drag: None,
            last_edit_error: None,
            active: 0,
            colors_used: 0,
            row: Vec::new(),
            next_row: Vec::new(),
            last_view: None,
            curves: curves::CurvesState::default(),
        };
        session.apply(CharactersCommand::AddCharacters {
            replace: true,
            characters,
        });
        session
    }

    /// The characters on stage, in list order.
    pub fn characters(&self) -> &[CharacterState] {
        &self.characters
    }

    /// The shared clock, in the first character's frames, spanning the longest clip.
    pub fn clock(&self) -> &PlaybackClock {
        &self.clock
    }

    /// The camera and its orbit centre.
    pub fn camera(&self) -> &CameraRig {
        &self.camera
    }

    /// What is drawn of each character, and the selected joint.
    pub fn draw(&self) -> &DrawOptions {
        &self.draw
    }

    /// How poses between frames are shown while playing: interpolated (`Linear`), or the raw
    /// frames (`Nearest`).
    pub fn sampling(&self) -> Sampling {
        self.sampling
    }

    /// The selected joint: a character index and one of its joints.
    pub fn selected(&self) -> Option<(usize, JointId)> {
        self.draw.selected
    }

    /// The up axis every character is shown with, or `None` when each has its own guess.
    pub fn up_override(&self) -> Option<UpAxis> {
        self.up_override
    }

    /// Values previewed but not keyed.
    pub fn tweaks(&self) -> Option<&Tweaks> {
        self.tweaks.as_ref()
    }

    /// Whether every tweak becomes a key at once.
    pub fn auto_key(&self) -> bool {
        self.auto_key
    }

    /// Whether tweaks and keys are mirrored to the other side.
    pub fn mirror(&self) -> bool {
        self.mirror
    }

    /// Which handle the selected joint shows in the view.
    pub fn handle_mode(&self) -> HandleMode {
        self.handle_mode
    }

    /// Bones above the selected joint that the inverse-kinematics handle turns (2 for a
    /// limb).
    pub fn ik_bones(&self) -> usize {
        self.ik_bones
    }

    /// Whether the inverse-kinematics handle's chain and new pins may turn a root (the hips);
    /// by default they stop at the joint below it.
    pub fn ik_includes_root(&self) -> bool {
        self.ik_includes_root
    }

    /// The bones above `joint` of `character` that the inverse-kinematics handle and a new pin
    /// turn: [`Session::ik_bones`], fewer where the skeleton has fewer, stopping below the root
    /// unless [`Session::ik_includes_root`]; 0 when there is nothing to turn.
    pub fn ik_chain_bones(&self, character: usize, joint: JointId) -> usize {
        self.characters.get(character).map_or(0, |state| {
            crate::edit::ik::chain_bones(
                state.document.skeleton(),
                joint,
                self.ik_bones,
                self.ik_includes_root,
            )
        })
    }

    /// The keys being dragged along the timeline.
    pub fn key_drag(&self) -> Option<KeyDrag> {
        self.key_drag
    }

    /// Why the last edit was refused, for the interface to show.
    pub fn last_edit_error(&self) -> Option<&str> {
        self.last_edit_error.as_deref()
    }

    /// Bounds over the whole clip of every visible character (all of them when none is).
    pub fn bounds(&self) -> Bounds {
        let visible = self
            .characters
            .iter()
            .filter(|character| character.visible)
            .map(CharacterState::bounds)
            .fold(Bounds::empty(), Bounds::union);
        if visible.is_empty() {
            self.characters
                .iter()
                .map(CharacterState::bounds)
                .fold(Bounds::empty(), Bounds::union)
        } else {
            visible
        }
    }

    /// Seconds between frames of the timeline (the first character's Frame Time).
    pub fn frame_time_secs(&self) -> f64 {
        self.clock.frame_time_secs()
    }

    /// Moves the clock on by real elapsed seconds (when playing).
    pub fn advance(&mut self, elapsed_secs: f64) {
        self.clock.advance(elapsed_secs);
    }

    /// Carries out `command` (a group's command converts into one): the one place the
    /// session changes, each group by its own function.
    pub fn apply(&mut self, command: impl Into<Command>) {
        match command.into() {
            Command::Playback(command) => self.apply_playback(command),
            Command::Camera(command) => self.apply_camera(command),
            Command::Display(command) => self.apply_display(command),
            Command::Characters(command) => self.apply_characters(command),
            Command::Selection(command) => self.apply_selection(command),
            Command::Editing(command) => self.apply_editing(command),
            Command::Feet(command) => self.apply_feet(command),
            Command::Curves(command) => self.apply_curves(command),
        }
        self.refresh_placement();
    }

    fn apply_playback(&mut self, command: PlaybackCommand) {
        match command {
            PlaybackCommand::TogglePlaying => self.clock.toggle_playing(),
            PlaybackCommand::SetSpeed(speed) => self.clock.set_speed(speed),
            PlaybackCommand::StepSpeed(steps) => self.clock.step_speed(steps),
            PlaybackCommand::SetLooping(looping) => self.clock.set_looping(looping),
            PlaybackCommand::StepFrames(frames) => self.clock.step(frames),
            PlaybackCommand::SeekFrame(frame) => self.clock.seek_frame(frame),
            PlaybackCommand::SeekTime(time_secs) => self.clock.seek_time(time_secs),
            PlaybackCommand::JumpToStart => self.clock.seek_frame(self.clock.played_frames().first),
            PlaybackCommand::JumpToEnd => self.clock.seek_frame(self.clock.played_frames().last),
            PlaybackCommand::SetRangeStartHere => self.clock.set_range_start(self.clock.frame()),
            PlaybackCommand::SetRangeEndHere => self.clock.set_range_end(self.clock.frame()),
            PlaybackCommand::ClearRange => self.clock.clear_range(),
        }
    }

    fn apply_camera(&mut self, command: CameraCommand) {
        match command {
            CameraCommand::Orbit {
                azimuth_degrees,
                elevation_degrees,
            } => self.camera.orbit(azimuth_degrees, elevation_degrees),
            CameraCommand::Zoom(factor) => self.camera.zoom(factor),
            CameraCommand::Pan { right, up } => self.camera.pan(right, up),
            CameraCommand::FrameAll => self.frame_all(),
            CameraCommand::ResetView => self.reset_camera(),
            CameraCommand::SetFollow(follow) => self.camera.follow = follow,
            CameraCommand::SetFollowJoint { character, joint } => {
                if self.has_joint(character, joint) {
                    self.camera.followed = (character, joint);
                }
            }
        }
    }

    fn apply_display(&mut self, command: DisplayCommand) {
        match command {
            DisplayCommand::SetFigure(figure) => self.draw.figure = figure,
            DisplayCommand::SetShowJoints(show) => self.draw.joints = show,
            DisplayCommand::SetShowEndSites(show) => self.draw.end_sites = show,
            DisplayCommand::SetShowAxes(show) => self.draw.axes = show,
            DisplayCommand::SetTrails(trails) => self.trails = trails,
            DisplayCommand::SetTrailNames(names) => self.trail_names = names,
            DisplayCommand::SetGhosts(ghosts) => self.ghosts = ghosts,
            DisplayCommand::SetComparison(choice) => {
                self.compare_choice = choice;
                self.comparison = None;
            }
            DisplayCommand::SetSampling(sampling) => self.sampling = sampling,
            DisplayCommand::SetUpOverride(up_override) => {
                if up_override != self.up_override {
                    self.up_override = up_override;
                    for character in &mut self.characters {
                        character.set_up(up_override.unwrap_or(character.up_guess.up));
                    }
                    self.reset_camera();
                }
            }
            DisplayCommand::SetCommonHeight(common) => {
                if common != self.common_height() {
                    self.common_height_choice = Some(common);
                    self.refresh_placement();
                    self.frame_all();
                }
            }
            DisplayCommand::SetInPlace(in_place) => {
                if in_place != self.in_place {
                    self.in_place = in_place;
                    self.refresh_placement();
                    self.frame_all();
                }
            }
        }
    }

    fn apply_characters(&mut self, command: CharactersCommand) {
        match command {
            CharactersCommand::AddCharacters {
                replace,
                characters,
            } => self.add_characters(replace, characters),
            CharactersCommand::CreateCharacter {
                template,
                timing,
                replace,
            } => self.create_character(template, timing, replace),
            CharactersCommand::RemoveCharacter(index) => self.remove_character(index),
            CharactersCommand::SetVisible(index, visible) => {
                if let Some(character) = self.characters.get_mut(index) {
                    character.visible = visible;
                }
            }
            CharactersCommand::SetColor(index, color) => {
                if let Some(character) = self.characters.get_mut(index) {
                    character.color = color;
                }
            }
            CharactersCommand::SetScale(index, scale) => {
                if let Some(character) = self.characters.get_mut(index) {
                    character.scale = crate::scene::sane_display_scale(scale);
                    self.refresh_placement();
                    self.frame_all();
                }
            }
            CharactersCommand::SetSideOffset(index, offset) => {
                if let Some(character) = self.characters.get_mut(index)
                    && offset.is_finite()
                {
                    character.side_offset = offset;
                }
            }
            CharactersCommand::SetVerticalOffset(index, offset) => {
                if let Some(character) = self.characters.get_mut(index) {
                    character.set_shown_vertical_offset(offset);
                }
            }
            CharactersCommand::DropToFloor(index) => {
                if let Some(character) = self.characters.get_mut(index) {
                    character.drop_to_floor();
                }
            }
            CharactersCommand::Restore(restored) => self.restore(*restored),
            CharactersCommand::Saved { character, path } => {
                if let Some(state) = self.characters.get_mut(character) {
                    state.document.mark_saved();
                    if state.path.as_ref() != Some(&path) {
                        state.name = path
                            .file_name()
                            .map(|name| name.to_string_lossy().into_owned())
                            .unwrap_or_else(|| path.display().to_string());
                        state.path = Some(path);
                    }
                }
            }
        }
    }

    fn apply_selection(&mut self, command: SelectionCommand) {
        match command {
            SelectionCommand::SelectJoint(selection) => {
                let selection =
                    selection.filter(|&(character, joint)| self.has_joint(character, joint));
                self.select(selection);
            }
            SelectionCommand::SelectJointNamed { character, name } => {
                if let Some(joint) = self
                    .characters
                    .get(character)
                    .and_then(|state| state.document.find_joint(&name))
                {
                    self.select(Some((character, joint)));
                }
            }
            SelectionCommand::PickAt { x, y } => self.select(self.pick_at(glam::Vec2::new(x, y))),
            SelectionCommand::SetActiveCharacter(character) => {
                if character < self.characters.len() && character != self.active {
                    self.end_key_drag();
                    self.tweaks = None;
                    self.active = character;
                    self.draw.selected = None;
                }
            }
        }
    }

    /// Selects `selection` (a joint known to exist, or nothing); a joint makes its character
    /// the active one, nothing keeps the active character as it is.
    pub(super) fn select(&mut self, selection: Option<(usize, JointId)>) {
        self.draw.selected = selection;
        if let Some((character, _)) = selection {
            self.active = character;
        }
    }

    fn apply_editing(&mut self, command: EditingCommand) {
        match command {
            EditingCommand::Edit { character, command } => self.edit(character, command),
            EditingCommand::Tweak {
                character,
                channel,
                value,
            } => self.tweak(character, channel, value),
            EditingCommand::Reach {
                character,
                joint,
                target,
                bones,
            } => self.reach(character, joint, target, bones),
            EditingCommand::KeyTweaks => self.key_tweaks(),
            EditingCommand::KeyJoint { character, joint } => self.key_joint(character, joint),
            EditingCommand::DiscardTweaks => self.tweaks = None,
            EditingCommand::SetAutoKey(auto_key) => self.auto_key = auto_key,
            EditingCommand::SetMirror(mirror) => self.mirror = mirror,
            EditingCommand::SetHandleMode(mode) => self.handle_mode = mode,
            EditingCommand::SetIkBones(bones) => {
                self.ik_bones = bones.clamp(1, crate::edit::ik::MAX_CHAIN_BONES);
            }
            EditingCommand::SetIkIncludesRoot(include_root) => {
                self.ik_includes_root = include_root;
            }
            EditingCommand::StepChainOrSpeed(steps) => {
                if self.handle_mode == HandleMode::Ik && self.draw.selected.is_some() {
                    let bones = self.ik_bones.saturating_add_signed(steps as isize);
                    self.ik_bones = bones.clamp(1, crate::edit::ik::MAX_CHAIN_BONES);
                } else {
                    self.clock.step_speed(steps);
                }
            }
            EditingCommand::BeginKeyDrag {
                character,
                joint,
                frame,
            } => self.begin_key_drag(character, joint, frame),
            EditingCommand::DragKeyTo(frame) => self.drag_key_to(frame),
            EditingCommand::EndKeyDrag => self.end_key_drag(),
            EditingCommand::DeleteKeys {
                character,
                joint,
                frame,
            } => self.delete_keys(character, joint, frame),
            EditingCommand::PinJoint {
                character,
                joint,
                frames,
            } => self.pin_joint(character, joint, frames),
            EditingCommand::BeginEditGroup(character) => {
                if let Some(state) = self.characters.get_mut(character) {
                    state.document.begin_group();
                }
            }
            EditingCommand::EndEditGroup(character) => {
                if let Some(state) = self.characters.get_mut(character) {
                    state.document.end_group();
                }
            }
            EditingCommand::Undo => self.undo_or_redo(Document::undo),
            EditingCommand::Redo => self.undo_or_redo(Document::redo),
        }
    }

    fn apply_feet(&mut self, command: FeetCommand) {
        match command {
            FeetCommand::FindContacts {
                character,
                settings,
            } => {
                let chosen = self
                    .feet(character)
                    .map(|feet| feet.contacts.feet.iter().map(|foot| foot.joint).collect());
                self.find_contacts(character, chosen, settings);
            }
            FeetCommand::ToggleFoot { character, joint } => self.toggle_foot(character, joint),
            FeetCommand::ClearContacts(character) => {
                if let Some(state) = self.characters.get_mut(character) {
                    state.feet = None;
                }
            }
            FeetCommand::SelectContact { character, contact } => {
                self.select_contact(character, contact);
            }
            FeetCommand::SetContactFrames {
                character,
                contact,
                frames,
            } => self.set_contact_frames(character, contact, frames),
            FeetCommand::AddContact {
                character,
                foot,
                frames,
            } => self.add_contact(character, foot, frames),
            FeetCommand::DeleteContact { character, contact } => {
                self.delete_contact(character, contact);
            }
            FeetCommand::FixSliding { character, fix } => self.fix_sliding(character, fix),
        }
    }

    /// Undoes or redoes the active character's last change; previews and any open group (a
    /// key drag's included) end first.
    fn undo_or_redo(&mut self, step: fn(&mut Document) -> bool) {
        self.tweaks = None;
        self.key_drag = None;
        if let Some(character) = self.active_character() {
            self.change_document(character, step);
        }
    }

    /// Whether `character` is on stage and has `joint`.
    fn has_joint(&self, character: usize, joint: JointId) -> bool {
        self.characters
            .get(character)
            .is_some_and(|state| joint.index() < state.clip().skeleton.joints().len())
    }

    /// The starting view of what is on stage, for the view's aspect now.
    fn reset_camera(&mut self) {
        let bounds = self.bounds();
        let aspect = self.camera.aspect;
        self.camera = CameraRig::new(&bounds, aspect);
    }

    /// Takes a character off stage; the selection and the followed joint stay on the same
    /// characters.
    fn remove_character(&mut self, index: usize) {
        if index >= self.characters.len() {
            return;
        }
        self.end_key_drag();
        self.characters.remove(index);
        self.forget_curves_of(index);
        self.compare_choice = self.compare_choice.and_then(|choice| {
            let shifted = |other: usize| match other.cmp(&index) {
                std::cmp::Ordering::Less => Some(other),
                std::cmp::Ordering::Equal => None,
                std::cmp::Ordering::Greater => Some(other - 1),
            };
            Some(compare::CompareChoice {
                a: shifted(choice.a)?,
                b: match choice.b {
                    compare::CompareWith::Character(b) => {
                        compare::CompareWith::Character(shifted(b)?)
                    }
                    compare::CompareWith::AsLoaded => compare::CompareWith::AsLoaded,
                },
                ..choice
            })
        });
        self.comparison = None;
        self.tweaks = None;
        let (followed, _) = self.camera.followed;
        if followed >= index && followed > 0 {
            self.camera.followed.0 -= 1;
        }
        if followed == index {
            self.camera.followed = (self.camera.followed.0, JointId::ROOT);
        }
        if let Some((selected, _)) = self.draw.selected {
            if selected == index {
                self.draw.selected = None;
            } else if selected > index {
                self.draw.selected = self.draw.selected.map(|(c, j)| (c - 1, j));
            }
        }
        // The active character stays the same one; removing it makes the one before active.
        if self.active >= index && self.active > 0 {
            self.active -= 1;
        }
        self.restart_clock(true);
    }

    /// The joint whose limb is under `ndc` in the last view drawn.
    pub fn pick_at(&self, ndc: glam::Vec2) -> Option<(usize, JointId)> {
        let (eye, clip_from_world) = self.last_view?;
        let ray = crate::scene::pick::Ray::through(eye, clip_from_world, ndc)?;
        let (shown, indices): (Vec<Character<'_>>, Vec<usize>) = self
            .characters
            .iter()
            .enumerate()
            .filter(|(_, character)| character.visible)
            .map(|(index, character)| {
                (
                    Character {
                        skeleton: character.document.skeleton(),
                        pose: &character.pose,
                        height: character.shown_height(),
                        color: character.color,
                        links: &character.links,
                        joint_colors: None,
                    },
                    index,
                )
            })
            .unzip();
        let style = crate::scene::LimbStyle {
            end_sites: self.draw.end_sites,
            ..Default::default()
        };
        crate::scene::pick::pick_joint(&ray, &shown, &style, 0.04)
            .map(|(shown_index, joint, _)| (indices[shown_index], joint))
    }

    /// The character the Edit panel, Save and Undo act on: the one whose joint was selected
    /// last, or chosen in the characters panel; the first at the start.
    pub fn active_character(&self) -> Option<usize> {
        (self.active < self.characters.len()).then_some(self.active)
    }

    /// Whether any character has edits not saved.
    pub fn has_unsaved_edits(&self) -> bool {
        self.characters
            .iter()
            .any(|character| character.document.is_dirty())
    }

    /// The frame of `character` shown now.
    pub fn character_frame(&self, character: usize) -> Option<usize> {
        let state = self.characters.get(character)?;
        Some(state.frame_at(self.clock.time_secs()))
    }

    /// The frames of `character` the playback range covers (end exclusive): from the frame it
    /// shows at the range's in point to the one after the frame it shows at the out point;
    /// `None` without a range.
    pub fn playback_range_of(&self, character: usize) -> Option<std::ops::Range<usize>> {
        let state = self.characters.get(character)?;
        let range = self.clock.range()?;
        let at = |timeline_frame: usize| {
            state.frame_at(timeline_frame as f64 * self.clock.frame_time_secs())
        };
        Some(at(range.first)..at(range.last) + 1)
    }

    /// Puts a recovered document on stage.
    fn restore(&mut self, restored: recovery::RestoredDocument) {
        let only_the_demo = matches!(
            self.characters.as_slice(),
            [only] if only.path.is_none()
                && only.source.is_none()
                && only.name == "demo"
                && only.document.journal().entries.is_empty()
        );
        let mut state =
            CharacterState::with_document(restored.name, restored.document, self.up_override);
        state.path = restored.path;
        state.source = restored.source;
        self.add_states(only_the_demo, vec![state]);
    }

    fn add_characters(&mut self, replace: bool, characters: Vec<NewCharacter>) {
        let up_override = self.up_override;
        let states = characters
            .into_iter()
            .map(|new| CharacterState::new(new, up_override))
            .collect();
        self.add_states(replace, states);
    }

    /// Puts `states` on stage, replacing the characters there (`replace`, each at its own
    /// place, so that a scene split across files stays together) or beside them (each a step
    /// to the right of those there, and the camera reframes to hold them).
    fn add_states(&mut self, replace: bool, states: Vec<CharacterState>) {
        if replace {
            self.end_key_drag();
            self.curves = curves::CurvesState::default();
            self.characters.clear();
            self.colors_used = 0;
            self.draw.selected = None;
            self.active = 0;
            self.tweaks = None;
            self.compare_choice = None;
            self.comparison = None;
        }
        let was_empty = self.characters.is_empty();
        for mut state in states {
            state.color = character_color(self.colors_used);
            self.colors_used += 1;
            self.characters.push(state);
            if !replace && !was_empty {
                self.place_beside_the_others();
            }
        }
        // Framed as shown: at the scales the common height gives.
        self.refresh_placement();
        if replace || was_empty {
            let bounds = self.bounds();
            let aspect = self.camera.aspect;
            self.camera = CameraRig::new(&bounds, aspect);
        } else {
            self.frame_all();
        }
        self.restart_clock(!replace && !was_empty);
    }

    /// A new clock for the characters on stage: paused at frame 0, or (`keep`, when characters
    /// were added or removed) at the same time, speed, looping and playing state.
    fn restart_clock(&mut self, keep: bool) {
        let frame_time_secs = self.characters.first().map_or(1.0 / 30.0, |character| {
            character.clip().motion.frame_time_secs()
        });
        let longest = self
            .characters
            .iter()
            .map(|character| character.clip().motion.duration_secs())
            .fold(0.0f64, f64::max);
        let frame_count = ((longest / frame_time_secs).round() as usize).max(1);
        let old = std::mem::replace(
            &mut self.clock,
            PlaybackClock::new(frame_time_secs, frame_count),
        );
        if keep {
            self.clock.set_speed(old.speed());
            self.clock.set_looping(old.is_looping());
            self.clock.set_range(old.range());
            self.clock.seek_time(old.time_secs());
            if old.is_playing() {
                self.clock.play();
            }
        }
    }

    /// Whether poses between frames are interpolated now: while playing with `Linear`
    /// sampling, except on the timeline's last played frame (the clip's last, or the out
    /// point), which is held until playback wraps or stops, so that the end never blends into
    /// the start. A paused clock always shows whole frames.
    fn shows_between_frames(&self) -> bool {
        self.sampling == Sampling::Linear
            && self.clock.is_playing()
            && self.clock.frame() < self.clock.played_frames().last
    }

    /// Wall-clock seconds until a visible character (or the timeline) shows its next frame
    /// at the present speed; none when paused.
    pub fn secs_until_shown_frame_changes(&self) -> Option<f64> {
        let time_secs = self.clock.time_secs();
        let clock_secs = self
            .characters
            .iter()
            .filter(|character| character.visible)
            .filter_map(|character| character.secs_until_next_frame(time_secs))
            .chain(self.clock.secs_until_next_frame())
            .fold(f64::INFINITY, f64::min);
        (self.clock.is_playing() && clock_secs.is_finite()).then(|| clock_secs / self.clock.speed())
    }

    /// Poses every character at the clock's time (and moves a following camera with them):
    /// whole frames, or while playing with `Linear` sampling the blend of a frame and the
    /// next.
    pub fn update_poses(&mut self) {
        self.refresh_comparison();
        let time_secs = self.clock.time_secs();
        // A preview belongs to its frame: moving on without keying drops it.
        if let Some(tweaks) = &self.tweaks
            && self.character_frame(tweaks.character) != Some(tweaks.frame)
        {
            self.tweaks = None;
        }
        let tweaks = self.tweaks.clone();
        let between_frames = self.shows_between_frames();
        for (index, character) in self.characters.iter_mut().enumerate() {
            let (frame, mut next) = character.frames_at(time_secs, between_frames);
            character.document.evaluated_row(frame, &mut self.row);
            if let Some(tweaks) = &tweaks
                && tweaks.character == index
                && tweaks.frame == frame
            {
                // Tweaks belong to their exact frame.
                next = None;
                for (&channel, &value) in &tweaks.values {
                    if let Some(slot) = self.row.get_mut(channel) {
                        *slot = value;
                    }
                }
            }
            // Pins on top of the keys and the previews, as they will be on the keys made.
            character.document.apply_pins(
                frame,
                &mut character.kinematics,
                &mut character.pose,
                &mut self.row,
            );
            if let Some((next_frame, weight)) = next {
                character
                    .document
                    .evaluated_row(next_frame, &mut self.next_row);
                character.document.apply_pins(
                    next_frame,
                    &mut character.kinematics,
                    &mut character.pose,
                    &mut self.next_row,
                );
                character.kinematics.evaluate_blend(
                    &self.row,
                    &self.next_row,
                    weight,
                    &mut character.pose,
                );
            } else {
                character
                    .kinematics
                    .evaluate_row(&self.row, &mut character.pose);
            }
            character.place_pose();
        }
        let (index, joint) = self.camera.followed;
        let followed = self
            .characters
            .get(index)
            .and_then(|character| character.pose.world_from_joint.get(joint.index()))
            .map(|transform| Vec3::from(transform.translation));
        self.camera.update_follow(followed);
    }

    /// The scene as posed by the last [`Session::update_poses`], for a view `aspect` wide.
    pub fn scene_view(&mut self, aspect: f32) -> SceneView {
        self.camera.aspect = aspect;
        self.refresh_footprints();
        let stage = self.stage();
        let error_colors: Vec<Option<Vec<glam::Vec4>>> = (0..self.characters.len())
            .map(|index| self.error_colors(index))
            .collect();
        let drawn: Vec<Character<'_>> = self
            .characters
            .iter()
            .zip(&error_colors)
            .filter(|(character, _)| character.visible)
            .map(|(character, colors)| Character {
                skeleton: character.document.skeleton(),
                pose: &character.pose,
                height: character.shown_height(),
                color: character.color,
                links: &character.links,
                joint_colors: colors.as_deref(),
            })
            .collect();
        // The selection names a character by its place in the whole list.
        let mut draw = self.draw;
        draw.selected = self.draw.selected.and_then(|(index, joint)| {
            let visible_index = self.characters[..index.min(self.characters.len())]
                .iter()
                .filter(|character| character.visible)
                .count();
            self.characters
                .get(index)
                .filter(|character| character.visible)
                .map(|_| (visible_index, joint))
        });
        let camera: OrbitCamera = self.camera.camera();
        let mut view = SceneView::on_stage(&camera, aspect, &stage, &drawn, &draw);
        // Footprints lie flat on the floor: drawn, casting no shadow.
        view.limbs
            .extend(self.footprint_instances(view.floor.height));
        // Each pin holding its joint now shows where.
        view.spheres.extend(self.pin_markers());
        // Trails and ghosts cast no shadow either.
        self.trail_and_ghost_instances(&mut view.limbs);
        self.last_view = Some((view.camera_position, view.clip_from_world));
        view
    }

    /// The frame of the timeline now.
    pub fn frame(&self) -> usize {
        self.clock.frame()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::demo_clip;
    use crate::edit::EditCommand;
    use crate::motion::Clip;
    use std::path::PathBuf;

    fn demo(name: &str) -> NewCharacter {
        NewCharacter::without_file(name, demo_clip())
    }

    fn shortened(frames: usize, frame_time_secs: f64) -> NewCharacter {
        let clip = demo_clip();
        let mut clip = crate::motion::operations::trim(&clip, 0..frames);
        clip.motion
            .set_frame_time_secs(frame_time_secs)
            .expect("positive");
        NewCharacter::without_file("short", clip)
    }

    #[test]
    fn a_session_opens_paused_at_frame_zero() {
        let session = Session::new(vec![demo("demo")], 16.0 / 9.0);
        assert!(!session.clock.is_playing());
        assert_eq!(session.frame(), 0);
        assert_eq!(session.clock.frame_count(), 360);
    }

    #[test]
    fn space_plays_and_playback_follows_the_frame_time() {
        let mut session = Session::new(vec![demo("demo")], 1.0);
        session.apply(PlaybackCommand::TogglePlaying);
        session.advance(0.5);
        // 60 frames per second: half a second is frame 30.
        assert_eq!(session.frame(), 30);
        session.apply(PlaybackCommand::TogglePlaying);
        session.advance(1.0);
        assert_eq!(session.frame(), 30);
    }

    #[test]
    fn playback_loops_at_the_end() {
        let mut session = Session::new(vec![demo("demo")], 1.0);
        session.apply(PlaybackCommand::TogglePlaying);
        session.advance(6.0 + 0.25);
        assert_eq!(session.frame(), 15);
        assert!(session.clock.is_playing());
    }

    #[test]
    fn characters_share_one_clock_each_at_its_own_frame_time() {
        // The demo at 60 fps for 6 s, and 30 frames at 10 fps (3 s).
        let mut session = Session::new(vec![demo("a"), shortened(30, 0.1)], 1.0);
        assert_eq!(session.clock.frame_count(), 360);
        session.apply(PlaybackCommand::SeekTime(1.05));
        session.update_poses();
        assert_eq!(
            session.characters[0].frame_at(session.clock.time_secs()),
            63
        );
        assert_eq!(
            session.characters[1].frame_at(session.clock.time_secs()),
            10
        );
        // Past the short clip's end it holds its last frame.
        session.apply(PlaybackCommand::SeekTime(5.0));
        assert_eq!(
            session.characters[1].frame_at(session.clock.time_secs()),
            29
        );
    }

    #[test]
    fn the_timeline_spans_the_longest_clip() {
        let session = Session::new(vec![shortened(30, 1.0 / 60.0), demo("long")], 1.0);
        assert_eq!(session.clock.frame_count(), 360);
    }

    #[test]
    fn adding_keeps_the_time_and_opening_restarts_paused() {
        let mut session = Session::new(vec![demo("a")], 1.0);
        session.apply(PlaybackCommand::SeekFrame(100));
        session.apply(PlaybackCommand::TogglePlaying);
        session.apply(CharactersCommand::AddCharacters {
            replace: false,
            characters: vec![demo("b")],
        });
        assert_eq!(session.frame(), 100);
        assert!(session.clock.is_playing());
        assert_ne!(session.characters[0].color, session.characters[1].color);
        session.apply(CharactersCommand::AddCharacters {
            replace: true,
            characters: vec![demo("c")],
        });
        assert_eq!(session.characters.len(), 1);
        assert_eq!(session.frame(), 0);
        assert!(!session.clock.is_playing());
    }

    #[test]
    fn hidden_and_offset_characters_move_the_bounds() {
        let mut session = Session::new(vec![demo("a"), demo("b")], 1.0);
        let together = session.bounds();
        session.apply(CharactersCommand::SetSideOffset(1, 3.0));
        let apart = session.bounds();
        assert!((apart.max.x - (together.max.x + 3.0)).abs() < 1e-4);
        session.apply(CharactersCommand::SetVisible(1, false));
        assert!((session.bounds().max.x - together.max.x).abs() < 1e-4);
        session.update_poses();
        let view = session.scene_view(1.0);
        let one = view.limbs.len();
        session.apply(CharactersCommand::SetVisible(1, true));
        assert_eq!(session.scene_view(1.0).limbs.len(), one * 2);
    }

    #[test]
    fn removing_characters_keeps_the_selection_on_the_same_one() {
        let mut session = Session::new(vec![demo("a"), demo("b"), demo("c")], 1.0);
        session.draw.selected = Some((2, JointId::ROOT));
        session.apply(CharactersCommand::RemoveCharacter(0));
        assert_eq!(session.draw.selected, Some((1, JointId::ROOT)));
        session.apply(CharactersCommand::RemoveCharacter(1));
        assert_eq!(session.draw.selected, None);
        session.apply(CharactersCommand::RemoveCharacter(7));
        assert_eq!(session.characters.len(), 1);
    }

    #[test]
    fn a_click_on_nothing_keeps_the_active_character_and_its_edits_in_reach() {
        let mut session = Session::new(vec![demo("a"), demo("b")], 1.5);
        session.update_poses();
        session.scene_view(1.5);
        assert_eq!(session.active_character(), Some(0));
        // Edit the second character: selecting its joint makes it active.
        let skeleton = &session.characters[1].clip().skeleton;
        let (arm, arm_x) = {
            let joint = skeleton.find("LeftForeArm").expect("a forearm");
            let channel = skeleton
                .channel_index(joint, crate::motion::Channel::RotationX)
                .expect("an x rotation");
            (joint, channel)
        };
        session.apply(SelectionCommand::SelectJoint(Some((1, arm))));
        assert_eq!(session.active_character(), Some(1));
        session.apply(EditingCommand::Tweak {
            character: 1,
            channel: arm_x,
            value: 40.0,
        });
        session.apply(EditingCommand::KeyTweaks);
        assert!(session.characters[1].document.is_dirty());
        // A click on the sky clears the joint but keeps the character being edited.
        session.apply(SelectionCommand::PickAt { x: -0.98, y: -0.98 });
        assert_eq!(session.draw.selected, None);
        assert_eq!(session.active_character(), Some(1));
        session.apply(SelectionCommand::SelectJoint(None));
        assert_eq!(session.active_character(), Some(1));
        // Undo acts on it, not on the first.
        session.apply(EditingCommand::Undo);
        assert!(!session.characters[1].document.is_dirty());
        session.apply(EditingCommand::Redo);
        // Choosing the first in the characters panel lets the other's joint go.
        session.apply(SelectionCommand::SelectJoint(Some((1, arm))));
        session.apply(SelectionCommand::SetActiveCharacter(0));
        assert_eq!(session.active_character(), Some(0));
        assert_eq!(session.draw.selected, None);
        session.apply(SelectionCommand::SetActiveCharacter(9));
        assert_eq!(session.active_character(), Some(0));
        // Removing a character before the active one keeps the same one active.
        session.apply(SelectionCommand::SetActiveCharacter(1));
        session.apply(CharactersCommand::RemoveCharacter(0));
        assert_eq!(session.active_character(), Some(0));
        assert!(session.characters[0].document.is_dirty());
        session.apply(CharactersCommand::RemoveCharacter(0));
        assert_eq!(session.active_character(), None);
    }

    fn left_forearm_x(session: &Session) -> (JointId, usize) {
        let skeleton = &session.characters[0].clip().skeleton;
        let joint = skeleton.find("LeftForeArm").expect("a forearm");
        let channel = skeleton
            .channel_index(joint, crate::motion::Channel::RotationX)
            .expect("an x rotation");
        (joint, channel)
    }

    #[test]
    fn a_tweak_previews_the_pose_and_key_makes_it_one_undo_step() {
        let mut session = Session::new(vec![demo("demo")], 1.0);
        let (joint, channel) = left_forearm_x(&session);
        session.apply(PlaybackCommand::SeekFrame(40));
        session.update_poses();
        let before = session.characters[0].pose().world_from_joint.clone();
        let captured = session.shown_value(0, channel).expect("a value");
        session.apply(EditingCommand::Tweak {
            character: 0,
            channel,
            value: captured + 30.0,
        });
        session.update_poses();
        assert_ne!(session.characters[0].pose().world_from_joint, before);
        assert_eq!(session.shown_value(0, channel), Some(captured + 30.0));
        assert!(!session.has_unsaved_edits(), "a preview is not an edit");
        session.apply(EditingCommand::KeyTweaks);
        assert!(session.tweaks.is_none());
        assert!(session.has_unsaved_edits());
        assert_eq!(session.characters[0].document.key_count(), 1);
        session.apply(SelectionCommand::SelectJoint(Some((0, joint))));
        session.apply(EditingCommand::Undo);
        assert_eq!(session.characters[0].document.key_count(), 0);
        assert!(!session.has_unsaved_edits());
        session.apply(EditingCommand::Redo);
        assert_eq!(session.shown_value(0, channel), Some(captured + 30.0));
    }

    #[test]
    fn a_preview_is_dropped_when_the_frame_changes_and_auto_key_keys_at_once() {
        let mut session = Session::new(vec![demo("demo")], 1.0);
        let (joint, channel) = left_forearm_x(&session);
        session.apply(EditingCommand::Tweak {
            character: 0,
            channel,
            value: 12.0,
        });
        session.apply(PlaybackCommand::StepFrames(1));
        session.update_poses();
        assert!(session.tweaks.is_none());
        session.apply(EditingCommand::SetAutoKey(true));
        session.apply(EditingCommand::BeginEditGroup(0));
        for value in [1.0, 2.0, 3.0] {
            session.apply(EditingCommand::Tweak {
                character: 0,
                channel,
                value,
            });
        }
        session.apply(EditingCommand::EndEditGroup(0));
        let document = &session.characters[0].document;
        assert_eq!(document.key_at(channel, 1).map(|key| key.value), Some(3.0));
        assert_eq!(document.undo_step_count(), 1, "a whole drag is one step");
        session.apply(EditingCommand::KeyJoint {
            character: 0,
            joint,
        });
        let channels = session.characters[0]
            .clip()
            .skeleton
            .joint(joint)
            .channels
            .len();
        assert_eq!(session.characters[0].document.key_count(), channels);
    }

    #[test]
    fn refused_edits_say_why_and_saving_marks_the_document_clean() {
        let mut session = Session::new(vec![demo("demo")], 1.0);
        session.apply(EditingCommand::Edit {
            character: 0,
            command: EditCommand::DeleteKey {
                channel: 0,
                frame: 3,
            },
        });
        assert!(session.last_edit_error.is_some());
        let (_, channel) = left_forearm_x(&session);
        session.apply(EditingCommand::Tweak {
            character: 0,
            channel,
            value: 5.0,
        });
        session.apply(EditingCommand::KeyTweaks);
        assert!(session.last_edit_error.is_none());
        let bytes = session.characters[0].saved_bytes();
        let reread = crate::bvh::read_bvh(bytes).expect("the saved text reads");
        assert_eq!(reread.clip.motion.frame(0)[channel], 5.0);
        session.apply(CharactersCommand::Saved {
            character: 0,
            path: PathBuf::from("/takes/walk-edited.bvh"),
        });
        assert!(!session.has_unsaved_edits());
        assert_eq!(session.characters[0].name, "walk-edited.bvh");
    }

    #[test]
    fn clicking_a_limb_selects_its_joint_and_empty_space_clears_it() {
        let mut session = Session::new(vec![demo("demo")], 1.5);
        session.update_poses();
        let view = session.scene_view(1.5);
        let skeleton = &session.characters[0].clip().skeleton;
        let thigh = skeleton.find("LeftUpLeg").expect("a thigh");
        let knee = skeleton.find("LeftLeg").expect("a knee");
        let pose = session.characters[0].pose();
        let middle = (glam::Vec3::from(pose.world_from_joint[thigh.index()].translation)
            + glam::Vec3::from(pose.world_from_joint[knee.index()].translation))
            * 0.5;
        let ndc = view.clip_from_world.project_point3(middle);
        session.apply(SelectionCommand::PickAt { x: ndc.x, y: ndc.y });
        assert_eq!(session.draw.selected, Some((0, thigh)));
        session.apply(SelectionCommand::PickAt { x: -0.98, y: -0.98 });
        assert_eq!(session.draw.selected, None);
    }

    /// The demo's skeleton turned Z up (+90° about x), in its rest pose for a few frames.
    fn z_up_demo(name: &str) -> NewCharacter {
        let clip = demo_clip();
        let turn = glam::Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
        let joints = clip
            .skeleton
            .joints()
            .iter()
            .map(|joint| crate::motion::Joint {
                offset: turn * joint.offset,
                ..joint.clone()
            })
            .collect();
        let skeleton = crate::motion::Skeleton::new(joints).expect("same structure");
        let channels = skeleton.channel_count();
        let mut values = vec![0.0; channels * 3];
        // Root position: standing 95 units above the floor, Z up.
        for row in values.chunks_mut(channels) {
            row[2] = 95.0;
        }
        let motion = crate::motion::Motion::new(0.1, channels, values).expect("rows");
        NewCharacter::without_file(name, Clip::new(skeleton, motion).expect("fits"))
    }

    #[test]
    fn footprints_lie_on_the_floor_under_the_feet_of_a_z_up_character_as_shown() {
        let mut session = Session::new(vec![z_up_demo("z.bvh")], 1.5);
        session.apply(CharactersCommand::SetSideOffset(0, 30.0));
        session.apply(FeetCommand::FindContacts {
            character: 0,
            settings: Default::default(),
        });
        session.update_poses();
        let view = session.scene_view(1.5);
        let prints = session.footprint_instances(view.floor.height);
        assert_eq!(prints.len(), 2, "one contact per foot, standing");
        let height = session.characters[0].shown_height();
        for (print, name) in prints.iter().zip(["LeftFoot", "RightFoot"]) {
            let joint = session.characters[0]
                .document
                .find_joint(name)
                .expect("a foot");
            let foot = Vec3::from(
                session.characters[0].pose().world_from_joint[joint.index()].translation,
            );
            let centre = print.world_from_box.w_axis.truncate();
            let across = (centre - foot) * Vec3::new(1.0, 0.0, 1.0);
            assert!(
                across.length() < 0.1 * height,
                "{name}: {centre} under {foot}"
            );
            assert!((centre.y - view.floor.height).abs() < 0.01 * height);
        }
    }

    /// The vertical extent of a character's pose as shown.
    fn shown_height(session: &Session, index: usize) -> f32 {
        Bounds::from_points(session.characters[index].pose().positions())
            .size()
            .y
    }

    #[test]
    fn each_character_stands_up_by_its_own_guess_unless_the_view_overrides_it() {
        let mut session = Session::new(vec![demo("y"), z_up_demo("z")], 1.0);
        assert_eq!(session.characters[0].up, UpAxis::Y);
        assert_eq!(session.characters[1].up, UpAxis::Z);
        assert_eq!(
            session.characters[1].up_description(None),
            "Z up, guessed from the legs"
        );
        session.update_poses();
        for index in 0..2 {
            let height = shown_height(&session, index);
            assert!(height > 150.0, "character {index} stands: {height}");
        }
        // The bounds hold the standing figure.
        assert!(session.characters[1].bounds().size().y > 150.0);
        session.apply(DisplayCommand::SetUpOverride(Some(UpAxis::Y)));
        assert_eq!(session.characters[1].up, UpAxis::Y);
        assert_eq!(
            session.characters[1].up_description(session.up_override),
            "Y up (View menu; guessed Z from the legs)"
        );
        session.update_poses();
        assert!(shown_height(&session, 1) < 100.0, "forced Y up, it lies");
        assert!(session.characters[1].bounds().size().y < 100.0);
        session.apply(DisplayCommand::SetUpOverride(None));
        session.update_poses();
        assert!(shown_height(&session, 1) > 150.0);
        // Characters added later follow the override.
        session.apply(DisplayCommand::SetUpOverride(Some(UpAxis::Z)));
        session.apply(CharactersCommand::AddCharacters {
            replace: false,
            characters: vec![demo("added")],
        });
        assert_eq!(session.characters[2].up, UpAxis::Z);
        assert_eq!(session.characters[2].up_guess.up, UpAxis::Y);
    }

    #[test]
    fn a_tracked_object_is_drawn_framed_and_picked_by_its_marker() {
        let text = "HIERARCHY\nROOT Cup\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition \
                    Zposition\n End Site\n {\n  OFFSET 0 0 0\n }\n}\nMOTION\nFrames: 3\n\
                    Frame Time: 0.1\n0 80 0\n50 80 0\n100 90 0\n";
        let loaded = crate::bvh::read_bvh(text).expect("reads");
        let mut session = Session::new(vec![NewCharacter::without_file("cup", loaded.clip)], 1.0);
        session.apply(PlaybackCommand::SeekFrame(1));
        session.update_poses();
        let view = session.scene_view(1.0);
        assert_eq!(view.limbs.len(), 1, "a marker");
        let centre = view.limbs[0].world_from_box.w_axis.truncate();
        // Stood on the floor by its lowest point (80 above the file's zero).
        assert!(
            (centre - Vec3::new(50.0, 0.0, 0.0)).length() < 1e-3,
            "{centre}"
        );
        let bounds = session.bounds();
        assert!(bounds.size().x >= 100.0, "the path is framed: {bounds:?}");
        let ndc = view.clip_from_world.project_point3(centre);
        session.apply(SelectionCommand::PickAt { x: ndc.x, y: ndc.y });
        assert_eq!(session.draw.selected, Some((0, JointId::ROOT)));
    }

    /// The demo moved by `shift` (file units) and scaled by `factor` (its numbers, as a file
    /// in another unit would have them).
    fn demo_moved_and_scaled(name: &str, shift: Vec3, factor: f32) -> NewCharacter {
        let clip = demo_clip();
        let joints = clip
            .skeleton
            .joints()
            .iter()
            .map(|joint| crate::motion::Joint {
                offset: joint.offset * factor,
                ..joint.clone()
            })
            .collect();
        let skeleton = crate::motion::Skeleton::new(joints).expect("same structure");
        let channels = skeleton.channel_count();
        let mut values = Vec::new();
        for frame in 0..clip.motion.frame_count() {
            let mut row = clip.motion.frame(frame).to_vec();
            for (index, channel) in skeleton.joints()[0].channels.iter().take(3).enumerate() {
                if !channel.is_rotation() {
                    row[index] = row[index] * factor + shift[channel.axis()];
                }
            }
            values.extend(row);
        }
        let motion = crate::motion::Motion::new(clip.motion.frame_time_secs(), channels, values)
            .expect("rows");
        NewCharacter::without_file(name, Clip::new(skeleton, motion).expect("fits"))
    }

    #[test]
    fn a_character_s_scale_reaches_its_pose_bounds_limbs_and_picking_but_never_the_save() {
        let mut session = Session::new(vec![demo("a")], 1.5);
        assert_eq!(
            session.characters[0].unit_guess,
            crate::scene::UnitGuess::Centimetres
        );
        session.update_poses();
        let saved = session.characters[0].saved_bytes();
        let height = shown_height(&session, 0);
        let bounds = session.bounds();
        let thickness = session.scene_view(1.5).limbs[0]
            .world_from_box
            .x_axis
            .length();
        session.apply(CharactersCommand::SetScale(0, 0.01));
        session.update_poses();
        assert!((shown_height(&session, 0) - height * 0.01).abs() < 1e-3 * height);
        let scaled = session.bounds();
        assert!((scaled.max - bounds.max * 0.01).length() < 1e-3 * bounds.radius());
        session.apply(CameraCommand::FrameAll);
        let view = session.scene_view(1.5);
        let scaled_thickness = view.limbs[0].world_from_box.x_axis.length();
        assert!((scaled_thickness - thickness * 0.01).abs() < 1e-3 * thickness);
        assert!((view.floor.square_size - session.characters[0].shown_height() * 0.5).abs() < 1e-6);
        // Picking finds the limbs where they are drawn now.
        let skeleton = &session.characters[0].clip().skeleton;
        let thigh = skeleton.find("LeftUpLeg").expect("a thigh");
        let knee = skeleton.find("LeftLeg").expect("a knee");
        let pose = session.characters[0].pose();
        let middle = (Vec3::from(pose.world_from_joint[thigh.index()].translation)
            + Vec3::from(pose.world_from_joint[knee.index()].translation))
            * 0.5;
        let ndc = view.clip_from_world.project_point3(middle);
        session.apply(SelectionCommand::PickAt { x: ndc.x, y: ndc.y });
        assert_eq!(session.draw.selected, Some((0, thigh)));
        // Display only.
        assert_eq!(session.characters[0].saved_bytes(), saved);
        // Nonsense scales are refused.
        session.apply(CharactersCommand::SetScale(0, -1.0));
        assert_eq!(session.characters[0].scale, 1.0);
    }

    #[test]
    fn characters_of_very_different_heights_share_a_common_height_unless_turned_off() {
        // The demo in centimetres beside the same take in metres: 100 times smaller.
        let mut session = Session::new(vec![demo("cm")], 1.5);
        assert!(!session.common_height());
        session.apply(CharactersCommand::AddCharacters {
            replace: false,
            characters: vec![demo_moved_and_scaled("m", Vec3::ZERO, 0.01)],
        });
        assert_eq!(
            session.characters[1].unit_guess,
            crate::scene::UnitGuess::Metres
        );
        assert!(
            session.heights_differ() && session.common_height(),
            "on by default"
        );
        session.update_poses();
        let (cm, m) = (shown_height(&session, 0), shown_height(&session, 1));
        assert!((cm - m).abs() < 1e-3 * cm, "{cm} vs {m}");
        assert!((session.characters[1].display_scale() - 100.0).abs() < 1e-2);
        let saved = session.characters[1].saved_bytes();
        // Each character's own Scale still applies on top.
        session.apply(CharactersCommand::SetScale(1, 0.5));
        session.update_poses();
        assert!((shown_height(&session, 1) - cm * 0.5).abs() < 1e-3 * cm);
        session.apply(DisplayCommand::SetCommonHeight(false));
        session.update_poses();
        assert!(!session.common_height());
        assert!((shown_height(&session, 1) - cm * 0.005).abs() < 1e-3 * cm);
        assert_eq!(
            session.characters[1].saved_bytes(),
            saved,
            "saving never rescales"
        );
        // Similar heights leave it off.
        let session = Session::new(
            vec![demo("a"), demo_moved_and_scaled("b", Vec3::ZERO, 0.5)],
            1.0,
        );
        assert!(!session.common_height());
    }

    #[test]
    fn an_added_character_stands_beside_the_others_and_the_camera_takes_it_in() {
        let mut session = Session::new(vec![demo("a")], 1.5);
        session.apply(CharactersCommand::AddCharacters {
            replace: false,
            characters: vec![demo("b")],
        });
        let (a, b) = (
            session.characters[0].bounds(),
            session.characters[1].bounds(),
        );
        let width = b.size().x;
        assert!(b.min.x > a.max.x, "beside, not inside: {a:?} {b:?}");
        assert!((b.min.x - a.max.x - width * stage::BESIDE_GAP_FRACTION).abs() < 1e-3 * width);
        // Both in view.
        session.update_poses();
        let view = session.scene_view(1.5);
        for point in [a.min, a.max, b.min, b.max] {
            let ndc = view.clip_from_world.project_point3(point);
            assert!(
                ndc.x.abs() < 1.0 && ndc.y.abs() < 1.0,
                "{point} is off screen at {ndc}"
            );
        }
        // A new character from a template goes beside both.
        session.apply(CharactersCommand::CreateCharacter {
            template: crate::edit::Template::Chain,
            timing: crate::edit::Timing::default(),
            replace: false,
        });
        let others = session.characters[0]
            .bounds()
            .union(session.characters[1].bounds());
        assert!(session.characters[2].bounds().min.x > others.max.x);
        // Files opened together keep their own places (a scene split across files).
        let session = Session::new(vec![demo("a"), demo("b")], 1.5);
        assert_eq!(session.characters[1].side_offset, 0.0);
    }

    #[test]
    fn a_capture_far_from_the_origin_starts_in_the_middle_of_the_picture() {
        let far = Vec3::new(4000.0, 0.0, -2500.0);
        let mut session = Session::new(vec![demo_moved_and_scaled("far", far, 1.0)], 1.5);
        session.update_poses();
        let middle = session.bounds().center();
        let centred = |session: &mut Session| {
            let view = session.scene_view(1.5);
            let ndc = view.clip_from_world.project_point3(middle);
            assert!(
                ndc.x.abs() < 1e-3 && ndc.y.abs() < 1e-3,
                "the middle is at {ndc}"
            );
        };
        centred(&mut session);
        // The arrow keys still move the camera about the vertical axis through the origin.
        let eye = session.camera.camera().eye();
        session.apply(CameraCommand::Orbit {
            azimuth_degrees: 40.0,
            elevation_degrees: 0.0,
        });
        let turned = glam::Quat::from_rotation_y(40f32.to_radians()) * eye;
        assert!((session.camera.camera().eye() - turned).length() < 1e-3 * eye.length());
        assert_eq!(session.camera.centre_moved(), None);
        // A pan across moves the centre of rotation off the origin; F brings it back.
        session.apply(CameraCommand::Pan {
            right: 0.2,
            up: 0.0,
        });
        assert_eq!(session.camera.centre_moved(), Some(CentreMoved::Pan));
        session.apply(CameraCommand::FrameAll);
        assert_eq!(session.camera.centre_moved(), None);
        centred(&mut session);
        // Following a joint moves it too.
        session.apply(CameraCommand::SetFollow(true));
        session.update_poses();
        assert_eq!(session.camera.centre_moved(), Some(CentreMoved::Follow));
    }

    #[test]
    fn in_place_hides_the_travel_and_keeps_the_height() {
        let mut session = Session::new(vec![demo("walk")], 1.5);
        let root_at = |session: &mut Session, frame: usize| {
            session.apply(PlaybackCommand::SeekFrame(frame));
            session.update_poses();
            Vec3::from(session.characters[0].pose().world_from_joint[0].translation)
        };
        let (start, later) = (root_at(&mut session, 0), root_at(&mut session, 180));
        assert!(
            start.with_y(0.0).distance(later.with_y(0.0)) > 10.0,
            "the demo walks"
        );
        let saved = session.characters[0].saved_bytes();
        let travelling = session.bounds();
        session.apply(DisplayCommand::SetInPlace(true));
        assert!(session.in_place());
        let still = root_at(&mut session, 180);
        assert!((still.x - start.x).abs() < 1e-3 && (still.z - start.z).abs() < 1e-3);
        assert_eq!(still.y, later.y, "the height is kept");
        let in_place = session.bounds();
        assert!(in_place.size().with_y(0.0).length() < travelling.size().with_y(0.0).length());
        assert_eq!(session.characters[0].saved_bytes(), saved, "display only");
        session.apply(DisplayCommand::SetInPlace(false));
        assert_eq!(root_at(&mut session, 180), later);
    }

    #[test]
    fn hiding_a_character_changes_neither_the_floor_nor_the_horizon() {
        let mut session = Session::new(vec![demo("a")], 1.5);
        session.apply(CharactersCommand::AddCharacters {
            replace: false,
            characters: vec![demo_moved_and_scaled("big", Vec3::ZERO, 3.0)],
        });
        session.apply(DisplayCommand::SetCommonHeight(false));
        session.update_poses();
        let floor = session.scene_view(1.5).floor;
        for hidden in [1, 0] {
            session.apply(CharactersCommand::SetVisible(hidden, false));
            assert_eq!(session.scene_view(1.5).floor, floor, "hiding {hidden}");
            session.apply(CharactersCommand::SetVisible(hidden, true));
        }
        // The checker follows the characters' scale.
        session.apply(CharactersCommand::SetScale(1, 0.1));
        session.apply(CharactersCommand::SetScale(0, 0.1));
        let smaller = session.scene_view(1.5).floor;
        assert!((smaller.square_size - floor.square_size * 0.1).abs() < 1e-3 * floor.square_size);
    }

    /// Per character, how far the lowest resting foot point is above the floor as shown,
    /// over its height as shown: for each joint named like a foot, its mean height over the
    /// frames of its contacts (found in the file), the lowest of those.
    fn resting_feet_above_the_floor(session: &mut Session) -> Vec<f32> {
        session.update_poses();
        let floor = session.scene_view(1.5).floor.height;
        let mut resting: Vec<(f32, usize)> = vec![(f32::INFINITY, 0); session.characters.len()];
        for (index, character) in session.characters.iter().enumerate() {
            let clip = character.clip();
            let feet = crate::motion::contacts::find_feet(&clip.skeleton);
            let report = crate::motion::contacts::find_contacts(
                clip,
                &feet,
                character.up,
                &Default::default(),
            );
            let mut kinematics =
                crate::motion::ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
            let mut pose = crate::motion::Pose::default();
            for foot in &report.feet {
                let (mut sum, mut count) = (0.0f64, 0usize);
                for frame in foot.spans.iter().flat_map(|span| span.clone()) {
                    kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
                    character.place(&mut pose);
                    sum += f64::from(pose.world_from_joint[foot.joint.index()].translation.y);
                    count += 1;
                }
                if count > 0 {
                    let level = (sum / count as f64) as f32 - floor;
                    resting[index].0 = resting[index].0.min(level);
                    resting[index].1 += 1;
                }
            }
        }
        resting
            .iter()
            .zip(&session.characters)
            .map(|(&(level, feet), character)| {
                assert!(feet > 0, "{} has resting feet", character.name);
                level / character.shown_height()
            })
            .collect()
    }

    use crate::motion::PositionChannels;

    #[test]
    fn each_character_stands_on_the_floor_by_its_own_ground() {
        // A walk, the same walk with its ground 95 cm below zero (as a Kinect take has it),
        // one in metres 2 m above zero (shown at the common height), and one Z up.
        let mut session = Session::new(
            vec![
                demo("walk"),
                demo_moved_and_scaled("low", Vec3::new(0.0, -95.0, 0.0), 1.0),
                demo_moved_and_scaled("metres", Vec3::new(0.0, 2.0, 0.0), 0.01),
            ],
            1.5,
        );
        session.apply(CharactersCommand::AddCharacters {
            replace: false,
            characters: vec![z_up_demo("z up")],
        });
        assert!(session.common_height());
        for (index, above) in resting_feet_above_the_floor(&mut session)
            .iter()
            .enumerate()
        {
            assert!(
                above.abs() < 0.01,
                "{} rests {:.2} % of its height off the floor",
                session.characters[index].name,
                above * 100.0
            );
        }
        assert_eq!(session.scene_view(1.5).floor.height, 0.0);
        let low = &session.characters[1];
        assert!(
            (low.shown_vertical_offset() - session.characters[0].shown_vertical_offset() - 95.0)
                .abs()
                < 0.5,
            "the low take is raised by its 95: {}",
            low.shown_vertical_offset()
        );
        // The vertical offset is the character's own, edited in the view's units, and Drop
        // to floor stands it on the floor again; none of it reaches the save.
        let saved = session.characters[1].saved_bytes();
        let standing = session.characters[1].shown_vertical_offset();
        let bounds = session.characters[1].bounds();
        session.apply(CharactersCommand::SetVerticalOffset(1, standing + 30.0));
        let raised = session.characters[1].bounds();
        assert!((raised.min.y - bounds.min.y - 30.0).abs() < 1e-3);
        assert!(resting_feet_above_the_floor(&mut session)[1] > 0.1);
        session.apply(CharactersCommand::SetVerticalOffset(1, f32::NAN));
        assert_eq!(
            session.characters[1].shown_vertical_offset(),
            standing + 30.0
        );
        session.apply(CharactersCommand::DropToFloor(1));
        assert!((session.characters[1].shown_vertical_offset() - standing).abs() < 1e-3);
        assert_eq!(session.characters[1].saved_bytes(), saved, "display only");
        // It scales with the character: a Scale keeps the feet on the floor.
        session.apply(CharactersCommand::SetScale(1, 0.5));
        assert!(resting_feet_above_the_floor(&mut session)[1].abs() < 0.01);
        // An edit that lowers the whole take is stood on the floor by Drop to floor.
        let skeleton = session.characters[1].clip().skeleton.clone();
        let root_y = skeleton
            .channel_index(
                crate::motion::JointId::ROOT,
                crate::motion::Channel::PositionY,
            )
            .expect("a root height");
        let frames = session.characters[1].clip().motion.frame_count();
        let lowered: Vec<(usize, f32)> = (0..frames)
            .map(|frame| {
                (
                    frame,
                    session.characters[1].clip().motion.frame(frame)[root_y] - 40.0,
                )
            })
            .collect();
        session.apply(EditingCommand::Edit {
            character: 1,
            command: EditCommand::SetKeys {
                channel: root_y,
                keys: lowered,
                interpolation: crate::edit::Interpolation::Linear,
            },
        });
        session.apply(CharactersCommand::DropToFloor(1));
        assert!(
            (session.characters[1].shown_vertical_offset() - (standing + 40.0) * 0.5).abs() < 0.5,
            "{}",
            session.characters[1].shown_vertical_offset()
        );
    }

    #[test]
    fn the_view_frames_the_characters_as_shown_on_start_after_adding_and_after_scaling() {
        let framed_as_f_would = |session: &Session| {
            let mut framed = session.camera.clone();
            framed.frame(&session.bounds());
            let camera = &session.camera;
            assert!(
                (camera.orbit.distance - framed.orbit.distance).abs()
                    < 1e-4 * framed.orbit.distance
                    && camera.aim.distance(framed.aim) < 1e-4 * framed.orbit.distance,
                "the view is {camera:?}, F frames {framed:?}"
            );
        };
        // A metre take and a centimetre one: the common height shows both as tall as the
        // first, so the second is shown a hundred times smaller than its file's numbers.
        let mut session = Session::new(
            vec![demo_moved_and_scaled("m", Vec3::ZERO, 0.01), demo("cm")],
            1.5,
        );
        assert!(session.common_height());
        framed_as_f_would(&session);
        session.apply(CharactersCommand::AddCharacters {
            replace: false,
            characters: vec![demo_moved_and_scaled("tiny", Vec3::ZERO, 0.001)],
        });
        framed_as_f_would(&session);
        session.apply(CharactersCommand::SetScale(2, 3.0));
        framed_as_f_would(&session);
        session.apply(DisplayCommand::SetCommonHeight(false));
        framed_as_f_would(&session);
        session.apply(CharactersCommand::AddCharacters {
            replace: true,
            characters: vec![demo("a"), demo_moved_and_scaled("b", Vec3::ZERO, 0.01)],
        });
        framed_as_f_would(&session);
    }

    #[test]
    fn an_empty_stage_still_draws_a_floor() {
        let mut session = Session::new(Vec::new(), 1.0);
        session.update_poses();
        let view = session.scene_view(1.5);
        assert!(view.limbs.is_empty());
        assert!(view.clip_from_world.is_finite());
    }

    /// Each joint's world position in the last pose.
    fn positions(session: &Session, index: usize) -> Vec<Vec3> {
        session.characters[index].pose().positions().collect()
    }

    /// The largest distance between the same joints of two poses.
    fn farthest(a: &[Vec3], b: &[Vec3]) -> f32 {
        a.iter()
            .zip(b)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0, f32::max)
    }

    /// The pose of `frame`, seen paused.
    fn pose_of_frame(session: &mut Session, frame: usize) -> Vec<Vec3> {
        session.apply(PlaybackCommand::SeekFrame(frame));
        session.update_poses();
        positions(session, 0)
    }

    #[test]
    fn playing_interpolates_between_frames_and_raw_frames_or_pausing_show_whole_ones() {
        // Ten frames a second, so that a frame lasts long enough to be seen between.
        let mut session = Session::new(vec![shortened(40, 0.1)], 1.0);
        let frame_3 = pose_of_frame(&mut session, 3);
        let frame_4 = pose_of_frame(&mut session, 4);
        assert!(farthest(&frame_3, &frame_4) > 0.5, "the frames differ");
        session.apply(PlaybackCommand::SeekFrame(3));
        session.apply(PlaybackCommand::TogglePlaying);
        session.advance(0.05);
        session.update_poses();
        assert_eq!(session.frame(), 3, "the timeline stays on whole frames");
        let between = positions(&session, 0);
        let halfway: Vec<Vec3> = frame_3
            .iter()
            .zip(&frame_4)
            .map(|(a, b)| a.lerp(*b, 0.5))
            .collect();
        // Rotations are slerped, so joints move on arcs: close to the chord's middle, and
        // away from both frames.
        assert!(farthest(&between, &halfway) < 0.1 * farthest(&frame_3, &frame_4));
        assert!(farthest(&between, &frame_3) > 0.2 * farthest(&frame_3, &frame_4));
        // The root's position is mixed linearly.
        assert!((between[0] - halfway[0]).length() < 1e-3);
        // Raw frames: the frame shown now, exactly.
        session.apply(DisplayCommand::SetSampling(Sampling::Nearest));
        session.update_poses();
        assert_eq!(positions(&session, 0), frame_3);
        session.apply(DisplayCommand::SetSampling(Sampling::Linear));
        // Paused halfway through a frame: that frame, exactly.
        session.apply(PlaybackCommand::TogglePlaying);
        session.update_poses();
        assert_eq!(positions(&session, 0), frame_3);
    }

    #[test]
    fn the_last_frame_played_is_held_and_never_blends_into_the_first() {
        let mut session = Session::new(vec![shortened(40, 0.1)], 1.0);
        let last = pose_of_frame(&mut session, 39);
        session.apply(PlaybackCommand::TogglePlaying);
        session.advance(0.05);
        session.update_poses();
        assert_eq!(positions(&session, 0), last, "the clip's last frame");
        // With a range, its out point is held the same way.
        session.apply(PlaybackCommand::TogglePlaying);
        let out_point = pose_of_frame(&mut session, 20);
        session.apply(PlaybackCommand::SetRangeEndHere);
        session.apply(PlaybackCommand::SeekFrame(5));
        session.apply(PlaybackCommand::SetRangeStartHere);
        session.apply(PlaybackCommand::SeekFrame(20));
        session.apply(PlaybackCommand::TogglePlaying);
        session.advance(0.08);
        session.update_poses();
        assert_eq!(session.frame(), 20);
        assert_eq!(positions(&session, 0), out_point);
        session.advance(0.04);
        assert_eq!(session.frame(), 5, "it wraps to the in point");
    }

    #[test]
    fn interpolation_shows_the_edits_and_a_tweak_shows_its_exact_frame() {
        let mut session = Session::new(vec![shortened(40, 0.1)], 1.0);
        let (_, channel) = left_forearm_x(&session);
        for frame in [3, 4] {
            session.apply(PlaybackCommand::SeekFrame(frame));
            session.apply(EditingCommand::Tweak {
                character: 0,
                channel,
                value: 80.0,
            });
            session.apply(EditingCommand::KeyTweaks);
        }
        let frame_3 = pose_of_frame(&mut session, 3);
        session.apply(PlaybackCommand::TogglePlaying);
        session.advance(0.05);
        session.update_poses();
        // Both frames keyed to 80 degrees: the interpolated forearm is bent the same way, so
        // the hand sits where the edited frames put it relative to the elbow.
        let shown = session.shown_value(0, channel);
        assert_eq!(
            shown,
            Some(80.0),
            "the inspector shows the whole frame's value"
        );
        let skeleton = &session.characters[0].clip().skeleton;
        let forearm = skeleton.find("LeftForeArm").expect("a forearm");
        let local = |pose: &crate::motion::Pose| {
            let world = pose.world_from_joint[forearm.index()];
            let parent = skeleton.joint(forearm).parent.expect("an elbow's parent");
            pose.world_from_joint[parent.index()].rotation.inverse() * world.rotation
        };
        let bent = local(session.characters[0].pose());
        let (axis, angle) = bent.to_axis_angle();
        let x_part = axis.x.abs() * angle.to_degrees();
        assert!(x_part > 60.0, "{axis} {}", angle.to_degrees());
        // A tweak on the frame shown is its exact frame, not blended away.
        session.apply(EditingCommand::Tweak {
            character: 0,
            channel,
            value: -40.0,
        });
        session.update_poses();
        let tweaked = positions(&session, 0);
        session.apply(EditingCommand::DiscardTweaks);
        session.update_poses();
        assert_ne!(tweaked, positions(&session, 0));
        assert_ne!(tweaked, frame_3);
        // The same tweak seen paused on that frame: the same pose.
        session.apply(PlaybackCommand::TogglePlaying);
        session.apply(EditingCommand::Tweak {
            character: 0,
            channel,
            value: -40.0,
        });
        session.update_poses();
        assert_eq!(positions(&session, 0), tweaked);
    }

    #[test]
    fn the_next_frame_change_is_known_for_every_visible_character() {
        // 60 fps and 10 fps: at 1.005 s the 60 fps clip changes first.
        let mut session = Session::new(vec![demo("a"), shortened(30, 0.1)], 1.0);
        assert_eq!(session.secs_until_shown_frame_changes(), None, "paused");
        session.apply(PlaybackCommand::SeekTime(1.005));
        session.apply(PlaybackCommand::TogglePlaying);
        let secs = session.secs_until_shown_frame_changes().expect("playing");
        assert!((secs - (61.0 / 60.0 - 1.005)).abs() < 1e-9, "{secs}");
        // At 0.1x the wall-clock wait is ten times as long.
        session.apply(PlaybackCommand::SetSpeed(0.1));
        let slow = session.secs_until_shown_frame_changes().expect("playing");
        assert!((slow - secs * 10.0).abs() < 1e-9);
        // Hidden characters do not count; past a clip's end it changes no more, but the
        // timeline does.
        session.apply(CharactersCommand::SetVisible(0, false));
        let secs = session.secs_until_shown_frame_changes().expect("playing");
        assert!(
            (secs - 10.0 * (61.0 / 60.0 - 1.005)).abs() < 1e-9,
            "the timeline's frames"
        );
    }

    #[test]
    fn quick_speed_steps_each_count_and_the_range_survives_adding_a_character() {
        let mut session = Session::new(vec![demo("a")], 1.0);
        for _ in 0..4 {
            session.apply(PlaybackCommand::StepSpeed(-1));
        }
        assert_eq!(session.clock.speed(), 0.1);
        session.apply(PlaybackCommand::SeekFrame(100));
        session.apply(PlaybackCommand::SetRangeStartHere);
        session.apply(PlaybackCommand::SeekFrame(200));
        session.apply(PlaybackCommand::SetRangeEndHere);
        let range = crate::motion::PlaybackRange {
            first: 100,
            last: 200,
        };
        assert_eq!(session.clock.range(), Some(range));
        session.apply(PlaybackCommand::JumpToStart);
        assert_eq!(session.frame(), 100, "Home goes to the in point");
        session.apply(PlaybackCommand::JumpToEnd);
        assert_eq!(session.frame(), 200);
        session.apply(CharactersCommand::AddCharacters {
            replace: false,
            characters: vec![demo("b")],
        });
        assert_eq!(session.clock.range(), Some(range));
        // Saving ignores it: every frame is written.
        let saved = crate::bvh::read_bvh(session.characters[0].saved_bytes()).expect("reads");
        assert_eq!(saved.clip.motion.frame_count(), 360);
        session.apply(PlaybackCommand::ClearRange);
        assert_eq!(session.clock.range(), None);
        session.apply(PlaybackCommand::SetRangeStartHere);
        session.apply(CharactersCommand::AddCharacters {
            replace: true,
            characters: vec![demo("c")],
        });
        assert_eq!(session.clock.range(), None, "a new file plays whole");
    }
}

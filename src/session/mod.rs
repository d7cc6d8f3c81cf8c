//! The viewer's session: the characters on stage, the shared playback clock, the camera and
//! what is drawn. It knows nothing of windows, egui or Vulkan; the interface reads it and
//! sends [`Command`]s, which [`Session::apply`] carries out in this one place.
#![forbid(unsafe_code)]

mod camera_rig;
mod editing;
pub mod recovery;

use std::path::PathBuf;

use glam::{Vec3, Vec4};

use crate::bvh::{FrameOrigin, SourceText, write_bvh};
use crate::edit::{Document, EditCommand, Template, Timing};
use crate::motion::{
    Clip, ForwardKinematics, JointId, PlaybackClock, Pose, PositionChannels, RigidTransform,
    UpGuess, guess_up_axis,
};
use crate::scene::{
    Bounds, Character, ClipFigure, DrawOptions, FigureLinks, FigureStyle, OrbitCamera, SceneView,
    UpAxis, character_color, clip_figure, framed_clip_bounds,
};

pub use camera_rig::CameraRig;
pub use editing::{HandleMode, KeyDrag};

/// One file on stage.
pub struct CharacterState {
    /// What the list shows: the file name, or "demo".
    pub name: String,
    /// Where it was read from (none for the demo).
    pub path: Option<PathBuf>,
    /// The motion as read and the edits on it.
    pub document: Document,
    /// The file's text, so that saving rewrites only what the edits change.
    pub source: Option<std::sync::Arc<SourceText>>,
    /// The reader's warnings, as `LINE:COL: warning: ...` lines.
    pub warnings: Vec<String>,
    /// Linear RGBA colour of its limbs.
    pub color: Vec4,
    /// Whether it is drawn.
    pub visible: bool,
    /// Sideways shift in the file's units, to compare overlapping takes.
    pub side_offset: f32,
    /// Its height in motion, for limb thickness and the offset slider's range.
    pub height: f32,
    /// The up axis guessed from the clip when it came on stage.
    pub up_guess: UpGuess,
    /// The up axis it is shown with: the guess, or the View menu's override.
    pub up: UpAxis,
    /// Which of its links are limbs.
    links: FigureLinks,
    /// Bounds of its body over the whole clip, shown Y up, without the side offset.
    bounds: Bounds,
    kinematics: ForwardKinematics,
    /// The document's structure revision that `kinematics`, `height` and `bounds` were built
    /// for.
    seen_structure_revision: u64,
    pose: Pose,
}

impl CharacterState {
    /// A character for `new`, shown with its guessed up axis, or `up_override`, turned to Y up.
    pub fn new(new: NewCharacter, up_override: Option<UpAxis>) -> CharacterState {
        let mut state =
            CharacterState::with_document(new.name, Document::new(new.clip), up_override);
        state.path = new.path;
        state.source = new.source;
        state.warnings = new.warnings;
        state
    }

    /// A character named `name` for `document` (no file yet), shown with its guessed up axis,
    /// or `up_override`, turned to Y up.
    pub fn with_document(
        name: String,
        document: Document,
        up_override: Option<UpAxis>,
    ) -> CharacterState {
        let clip = document.captured();
        let up_guess = guess_up_axis(clip, PositionChannels::Replace);
        let up = up_override.unwrap_or(up_guess.up);
        let figure = clip_figure(clip, PositionChannels::Replace);
        CharacterState {
            name,
            path: None,
            kinematics: ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace),
            height: figure.height,
            up_guess,
            up,
            bounds: framed_clip_bounds(clip, PositionChannels::Replace, up, &figure),
            links: figure.links,
            seen_structure_revision: document.structure_revision(),
            document,
            source: None,
            warnings: Vec::new(),
            color: Vec4::ONE,
            visible: true,
            side_offset: 0.0,
            pose: Pose::default(),
        }
    }

    /// Rebuilds what depends on the skeleton and the clip's length when the document's
    /// structure changed since the last call; says whether it did. The up axis stays as it
    /// is, so that an edit never turns the character over.
    fn refresh_structure(&mut self) -> bool {
        let revision = self.document.structure_revision();
        if revision == self.seen_structure_revision {
            return false;
        }
        self.seen_structure_revision = revision;
        let clip = self.document.captured();
        self.kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
        let figure = clip_figure(clip, PositionChannels::Replace);
        self.refresh_figure(figure);
        true
    }

    /// Takes on `figure` (height, links and bounds shown with [`CharacterState::up`]).
    fn refresh_figure(&mut self, figure: ClipFigure) {
        let clip = self.document.captured();
        self.height = figure.height;
        self.bounds = framed_clip_bounds(clip, PositionChannels::Replace, self.up, &figure);
        self.links = figure.links;
    }

    /// Shows the character with `up` turned to Y up.
    fn set_up(&mut self, up: UpAxis) {
        if up != self.up {
            self.up = up;
            let figure = ClipFigure {
                height: self.height,
                links: std::mem::take(&mut self.links),
            };
            self.refresh_figure(figure);
        }
    }

    /// What the characters panel says of its up axis: `Z up, guessed from the legs`, or
    /// with `up_override` set, `Y up (View menu; guessed Z from the legs)`.
    pub fn up_description(&self, up_override: Option<UpAxis>) -> String {
        let guess = self.up_guess;
        let guessed = guess.reason.describe();
        match up_override {
            None => format!(
                "{} up, guessed {guessed}",
                guess.up.name().to_ascii_uppercase()
            ),
            Some(up) => format!(
                "{} up (View menu; guessed {} {guessed})",
                up.name().to_ascii_uppercase(),
                guess.up.name().to_ascii_uppercase()
            ),
        }
    }

    /// Which of its links are limbs (a link that changes length is not).
    pub fn links(&self) -> &FigureLinks {
        &self.links
    }

    /// The motion as read (edits not applied).
    pub fn clip(&self) -> &Clip {
        self.document.captured()
    }

    /// The text a save writes: the edits baked into the frames, through the faithful writer
    /// when the file's text is known (so untouched frames keep it).
    pub fn saved_bytes(&self) -> Vec<u8> {
        let baked = self.document.baked_clip();
        match &self.source {
            Some(source) => write_bvh(&baked, Some(source), FrameOrigin::Same),
            None => write_bvh(&baked, None, FrameOrigin::New),
        }
    }

    /// Bounds over the whole clip as shown, side offset included.
    pub fn bounds(&self) -> Bounds {
        if self.bounds.is_empty() {
            return self.bounds;
        }
        let shift = Vec3::X * self.side_offset;
        Bounds {
            min: self.bounds.min + shift,
            max: self.bounds.max + shift,
        }
    }

    /// The frame shown at `time_secs`: frame `n` from `n * frame_time` until the next.
    pub fn frame_at(&self, time_secs: f64) -> usize {
        let motion = &self.clip().motion;
        let last = motion.frame_count().saturating_sub(1);
        let position = time_secs / motion.frame_time_secs();
        if position.is_finite() && position > 0.0 {
            (position.floor() as usize).min(last)
        } else {
            0
        }
    }

    /// The pose last computed by [`Session::update_poses`].
    pub fn pose(&self) -> &Pose {
        &self.pose
    }
}

/// Everything the viewer can be asked to do.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Play if paused, pause if playing.
    TogglePlaying,
    /// Playback speed factor (clamped to 0.1..=4).
    SetSpeed(f64),
    /// Loop at the end, or stop there.
    SetLooping(bool),
    /// Move by whole frames (negative goes back); pauses.
    StepFrames(i64),
    /// Jump to a frame of the timeline.
    SeekFrame(usize),
    /// Jump to a time in seconds.
    SeekTime(f64),
    /// Jump to the first frame.
    JumpToStart,
    /// Jump to the last frame.
    JumpToEnd,
    /// Turn the camera about the orbit centre, in degrees.
    Orbit {
        /// Change of azimuth (positive moves the camera to its right).
        azimuth_degrees: f32,
        /// Change of elevation (positive moves it up).
        elevation_degrees: f32,
    },
    /// Multiply the camera's distance (below 1 zooms in).
    Zoom(f32),
    /// Slide the orbit centre across the view, in fractions of the camera's distance.
    Pan {
        /// To the right of the screen.
        right: f32,
        /// Up the screen.
        up: f32,
    },
    /// Fit the whole scene in view, keeping the direction of view.
    FrameAll,
    /// Back to the starting view.
    ResetView,
    /// Keep the followed joint as the orbit centre while it moves.
    SetFollow(bool),
    /// Which character's joint to follow.
    SetFollowJoint {
        /// Character index.
        character: usize,
        /// The joint.
        joint: JointId,
    },
    /// Put these characters on stage, replacing the current ones (`replace`) or beside them.
    AddCharacters {
        /// Replace what is on stage.
        replace: bool,
        /// The characters, in order.
        characters: Vec<NewCharacter>,
    },
    /// Put a new character built from a template on stage, replacing the characters there
    /// (`replace`) or beside them, and select its root.
    CreateCharacter {
        /// The skeleton to start from.
        template: Template,
        /// Its frame count and Frame Time.
        timing: Timing,
        /// Replace what is on stage.
        replace: bool,
    },
    /// Take a character off stage.
    RemoveCharacter(usize),
    /// Show or hide a character.
    SetVisible(usize, bool),
    /// A character's colour (linear RGBA).
    SetColor(usize, Vec4),
    /// A character's sideways shift in its file's units.
    SetSideOffset(usize, f32),
    /// Boxes or stick figure.
    SetFigure(FigureStyle),
    /// Spheres at the joints.
    SetShowJoints(bool),
    /// Bones to End Sites.
    SetShowEndSites(bool),
    /// Joint axes.
    SetShowAxes(bool),
    /// Show every character with this up axis turned to stand up, or (`None`) each with the
    /// axis guessed from its clip.
    SetUpOverride(Option<UpAxis>),
    /// Select a joint of a character (highlighted, shown in the inspector), or nothing.
    SelectJoint(Option<(usize, JointId)>),
    /// Select a character's joint by its name in the document (a joint just made).
    SelectJointNamed {
        /// Character index.
        character: usize,
        /// The joint's name.
        name: String,
    },
    /// Select the joint whose limb is under this point of the last view drawn (normalised
    /// device coordinates: x -1 left to 1 right, y -1 top to 1 bottom); nothing there clears
    /// the selection.
    PickAt {
        /// Across the view.
        x: f32,
        /// Down the view.
        y: f32,
    },
    /// Change a character's document (keys, falloff, renames).
    Edit {
        /// Character index.
        character: usize,
        /// The change.
        command: EditCommand,
    },
    /// Preview a channel's value at the current frame (or key it at once with auto-key).
    Tweak {
        /// Character index.
        character: usize,
        /// Column of the channel in a motion row.
        channel: usize,
        /// The value to show there.
        value: f32,
    },
    /// Turn the previewed values into keys at their frame, as one undo step.
    KeyTweaks,
    /// Key every channel of a joint at the current frame with the values shown.
    KeyJoint {
        /// Character index.
        character: usize,
        /// The joint.
        joint: JointId,
    },
    /// Forget the previewed values.
    DiscardTweaks,
    /// Key every tweak at once.
    SetAutoKey(bool),
    /// Mirror every tweak and key to the joint on the other side (Left/Right names).
    SetMirror(bool),
    /// Which handle the selected joint shows in the view.
    SetHandleMode(HandleMode),
    /// Start dragging the keys on a frame along the timeline (one undo step until
    /// [`Command::EndKeyDrag`]).
    BeginKeyDrag {
        /// Character index.
        character: usize,
        /// The joint whose keys move; `None` moves every channel's keys on that frame.
        joint: Option<JointId>,
        /// The frame the keys are on (the character's frames).
        frame: usize,
    },
    /// Move the dragged keys to this frame of their character (they stay put where another
    /// key is in the way).
    DragKeyTo(usize),
    /// Finish the key drag.
    EndKeyDrag,
    /// Delete the keys on a frame, as one undo step.
    DeleteKeys {
        /// Character index.
        character: usize,
        /// The joint whose keys go; `None` deletes every channel's keys on that frame.
        joint: Option<JointId>,
        /// The frame (the character's frames).
        frame: usize,
    },
    /// Start one undo step of a character's document (a slider drag begins).
    BeginEditGroup(usize),
    /// End it.
    EndEditGroup(usize),
    /// Undo the last change of the active character (the selected one, else the first).
    Undo,
    /// Redo it.
    Redo,
    /// Put a document brought back from a recovery copy on stage, beside the characters
    /// there (in place of the demo when that is all there is, untouched).
    Restore(Box<recovery::RestoredDocument>),
    /// A character's document was saved to `path` (which becomes its file).
    Saved {
        /// Character index.
        character: usize,
        /// Where it went.
        path: PathBuf,
    },
}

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

/// A character to put on stage: what the loader produced.
#[derive(Clone, Debug)]
pub struct NewCharacter {
    /// List name.
    pub name: String,
    /// Source file.
    pub path: Option<PathBuf>,
    /// Skeleton and motion.
    pub clip: Clip,
    /// The file's text, for faithful saving.
    pub source: Option<std::sync::Arc<SourceText>>,
    /// Reader warnings as text.
    pub warnings: Vec<String>,
}

impl PartialEq for NewCharacter {
    fn eq(&self, other: &NewCharacter) -> bool {
        let same_source = match (&self.source, &other.source) {
            (Some(a), Some(b)) => std::sync::Arc::ptr_eq(a, b),
            (None, None) => true,
            _ => false,
        };
        same_source
            && (&self.name, &self.path, &self.clip, &self.warnings)
                == (&other.name, &other.path, &other.clip, &other.warnings)
    }
}

/// The viewer's state.
pub struct Session {
    /// The characters on stage, in list order.
    pub characters: Vec<CharacterState>,
    /// The shared clock, in the first character's frames, spanning the longest clip.
    pub clock: PlaybackClock,
    /// The camera and its orbit centre.
    pub camera: CameraRig,
    /// What is drawn of each character.
    pub draw: DrawOptions,
    /// The up axis every character is shown with, overriding the guess of each; `None`
    /// shows each with its own guess.
    pub up_override: Option<UpAxis>,
    /// Values previewed but not keyed.
    pub tweaks: Option<Tweaks>,
    /// Whether every tweak becomes a key at once.
    pub auto_key: bool,
    /// Whether tweaks and keys are mirrored to the other side.
    pub mirror: bool,
    /// Which handle the selected joint shows in the view.
    pub handle_mode: HandleMode,
    /// The keys being dragged along the timeline.
    pub key_drag: Option<KeyDrag>,
    /// Why the last edit was refused, for the interface to show.
    pub last_edit_error: Option<String>,
    /// Characters added so far, for picking the next colour.
    colors_used: usize,
    row: Vec<f32>,
    /// The eye and `clip_from_world` of the last view drawn, for picking.
    last_view: Option<(glam::Vec3, glam::Mat4)>,
}

impl Session {
    /// A session showing `characters`, paused at frame 0, framed for a view `aspect` wide.
    pub fn new(characters: Vec<NewCharacter>, aspect: f32) -> Session {
        let mut session = Session {
            characters: Vec::new(),
            clock: PlaybackClock::new(1.0 / 30.0, 1),
            camera: CameraRig::new(&Bounds::empty(), aspect),
            draw: DrawOptions::default(),
            up_override: None,
            tweaks: None,
            auto_key: false,
            mirror: false,
            handle_mode: HandleMode::Rotate,
            key_drag: None,
            last_edit_error: None,
            colors_used: 0,
            row: Vec::new(),
            last_view: None,
        };
        session.apply(Command::AddCharacters {
            replace: true,
            characters,
        });
        session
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

    /// Carries out `command`.
    pub fn apply(&mut self, command: Command) {
        match command {
            Command::TogglePlaying => self.clock.toggle_playing(),
            Command::SetSpeed(speed) => self.clock.set_speed(speed),
            Command::SetLooping(looping) => self.clock.set_looping(looping),
            Command::StepFrames(frames) => self.clock.step(frames),
            Command::SeekFrame(frame) => self.clock.seek_frame(frame),
            Command::SeekTime(time_secs) => self.clock.seek_time(time_secs),
            Command::JumpToStart => self.clock.seek_frame(0),
            Command::JumpToEnd => self.clock.seek_frame(usize::MAX),
            Command::Orbit {
                azimuth_degrees,
                elevation_degrees,
            } => self.camera.orbit(azimuth_degrees, elevation_degrees),
            Command::Zoom(factor) => self.camera.zoom(factor),
            Command::Pan { right, up } => self.camera.pan(right, up),
            Command::FrameAll => {
                let bounds = self.bounds();
                self.camera.frame(&bounds);
            }
            Command::ResetView => {
                let bounds = self.bounds();
                let aspect = self.camera.aspect;
                self.camera = CameraRig::new(&bounds, aspect);
            }
            Command::SetFollow(follow) => self.camera.follow = follow,
            Command::SetFollowJoint { character, joint } => {
                let valid = self
                    .characters
                    .get(character)
                    .is_some_and(|state| joint.index() < state.clip().skeleton.joints().len());
                if valid {
                    self.camera.followed = (character, joint);
                }
            }
            Command::AddCharacters {
                replace,
                characters,
            } => self.add_characters(replace, characters),
            Command::RemoveCharacter(index) => {
                if index < self.characters.len() {
                    self.end_key_drag();
                    self.characters.remove(index);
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
                    self.restart_clock(true);
                }
            }
            Command::SetVisible(index, visible) => {
                if let Some(character) = self.characters.get_mut(index) {
                    character.visible = visible;
                }
            }
            Command::SetColor(index, color) => {
                if let Some(character) = self.characters.get_mut(index) {
                    character.color = color;
                }
            }
            Command::SetSideOffset(index, offset) => {
                if let Some(character) = self.characters.get_mut(index)
                    && offset.is_finite()
                {
                    character.side_offset = offset;
                }
            }
            Command::SetFigure(figure) => self.draw.figure = figure,
            Command::SetShowJoints(show) => self.draw.joints = show,
            Command::SetShowEndSites(show) => self.draw.end_sites = show,
            Command::SetShowAxes(show) => self.draw.axes = show,
            Command::SelectJoint(selection) => {
                self.draw.selected = selection.filter(|(character, joint)| {
                    self.characters
                        .get(*character)
                        .is_some_and(|state| joint.index() < state.clip().skeleton.joints().len())
                });
            }
            Command::SelectJointNamed { character, name } => {
                if let Some(joint) = self
                    .characters
                    .get(character)
                    .and_then(|state| state.document.find_joint(&name))
                {
                    self.draw.selected = Some((character, joint));
                }
            }
            Command::PickAt { x, y } => self.draw.selected = self.pick_at(glam::Vec2::new(x, y)),
            Command::Edit { character, command } => self.edit(character, command),
            Command::Tweak {
                character,
                channel,
                value,
            } => self.tweak(character, channel, value),
            Command::KeyTweaks => self.key_tweaks(),
            Command::KeyJoint { character, joint } => self.key_joint(character, joint),
            Command::DiscardTweaks => self.tweaks = None,
            Command::SetAutoKey(auto_key) => self.auto_key = auto_key,
            Command::SetMirror(mirror) => self.mirror = mirror,
            Command::SetHandleMode(mode) => self.handle_mode = mode,
            Command::BeginKeyDrag {
                character,
                joint,
                frame,
            } => self.begin_key_drag(character, joint, frame),
            Command::DragKeyTo(frame) => self.drag_key_to(frame),
            Command::EndKeyDrag => self.end_key_drag(),
            Command::DeleteKeys {
                character,
                joint,
                frame,
            } => self.delete_keys(character, joint, frame),
            Command::BeginEditGroup(character) => {
                if let Some(state) = self.characters.get_mut(character) {
                    state.document.begin_group();
                }
            }
            Command::EndEditGroup(character) => {
                if let Some(state) = self.characters.get_mut(character) {
                    state.document.end_group();
                }
            }
            Command::CreateCharacter {
                template,
                timing,
                replace,
            } => self.create_character(template, timing, replace),
            Command::Undo => {
                self.tweaks = None;
                // Undo closes any open group, a key drag's included.
                self.key_drag = None;
                if let Some(character) = self.active_character() {
                    self.change_document(character, Document::undo);
                }
            }
            Command::Redo => {
                self.tweaks = None;
                // Undo closes any open group, a key drag's included.
                self.key_drag = None;
                if let Some(character) = self.active_character() {
                    self.change_document(character, Document::redo);
                }
            }
            Command::Restore(restored) => self.restore(*restored),
            Command::Saved { character, path } => {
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
            Command::SetUpOverride(up_override) => {
                if up_override != self.up_override {
                    self.up_override = up_override;
                    for character in &mut self.characters {
                        character.set_up(up_override.unwrap_or(character.up_guess.up));
                    }
                    let bounds = self.bounds();
                    let aspect = self.camera.aspect;
                    self.camera = CameraRig::new(&bounds, aspect);
                }
            }
        }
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
                        height: character.height,
                        color: character.color,
                        links: &character.links,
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

    /// The character undo and redo act on: the selected one, else the first.
    pub fn active_character(&self) -> Option<usize> {
        let index = self.draw.selected.map_or(0, |(character, _)| character);
        (index < self.characters.len()).then_some(index)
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

    /// Puts `states` on stage, replacing the characters there (`replace`) or beside them.
    fn add_states(&mut self, replace: bool, states: Vec<CharacterState>) {
        if replace {
            self.end_key_drag();
            self.characters.clear();
            self.colors_used = 0;
            self.draw.selected = None;
            self.tweaks = None;
        }
        let was_empty = self.characters.is_empty();
        for mut state in states {
            state.color = character_color(self.colors_used);
            self.colors_used += 1;
            self.characters.push(state);
        }
        if replace || was_empty {
            let bounds = self.bounds();
            let aspect = self.camera.aspect;
            self.camera = CameraRig::new(&bounds, aspect);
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
            self.clock.seek_time(old.time_secs());
            if old.is_playing() {
                self.clock.play();
            }
        }
    }

    /// Poses every character at the clock's time (and moves a following camera with them).
    pub fn update_poses(&mut self) {
        let time_secs = self.clock.time_secs();
        // A preview belongs to its frame: moving on without keying drops it.
        if let Some(tweaks) = &self.tweaks
            && self.character_frame(tweaks.character) != Some(tweaks.frame)
        {
            self.tweaks = None;
        }
        let tweaks = self.tweaks.clone();
        for (index, character) in self.characters.iter_mut().enumerate() {
            let frame = character.frame_at(time_secs);
            character.document.evaluated_row(frame, &mut self.row);
            if let Some(tweaks) = &tweaks
                && tweaks.character == index
                && tweaks.frame == frame
            {
                for (&channel, &value) in &tweaks.values {
                    if let Some(slot) = self.row.get_mut(channel) {
                        *slot = value;
                    }
                }
            }
            character
                .kinematics
                .evaluate_row(&self.row, &mut character.pose);
            if character.up != UpAxis::Y {
                character
                    .pose
                    .transform_world(&character.up.display_from_file());
            }
            if character.side_offset != 0.0 {
                let shift = RigidTransform {
                    translation: (Vec3::X * character.side_offset).into(),
                    ..RigidTransform::IDENTITY
                };
                character.pose.transform_world(&shift);
            }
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
        let bounds = self.bounds();
        let drawn: Vec<Character<'_>> = self
            .characters
            .iter()
            .filter(|character| character.visible)
            .map(|character| Character {
                skeleton: character.document.skeleton(),
                pose: &character.pose,
                height: character.height,
                color: character.color,
                links: &character.links,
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
        let view = SceneView::new(&camera, aspect, &bounds, &drawn, &draw);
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

    fn demo(name: &str) -> NewCharacter {
        NewCharacter {
            name: name.to_owned(),
            path: None,
            clip: demo_clip(),
            source: None,
            warnings: Vec::new(),
        }
    }

    fn shortened(frames: usize, frame_time_secs: f64) -> NewCharacter {
        let clip = demo_clip();
        let mut clip = crate::motion::operations::trim(&clip, 0..frames);
        clip.motion
            .set_frame_time_secs(frame_time_secs)
            .expect("positive");
        NewCharacter {
            name: "short".to_owned(),
            path: None,
            clip,
            source: None,
            warnings: Vec::new(),
        }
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
        session.apply(Command::TogglePlaying);
        session.advance(0.5);
        // 60 frames per second: half a second is frame 30.
        assert_eq!(session.frame(), 30);
        session.apply(Command::TogglePlaying);
        session.advance(1.0);
        assert_eq!(session.frame(), 30);
    }

    #[test]
    fn playback_loops_at_the_end() {
        let mut session = Session::new(vec![demo("demo")], 1.0);
        session.apply(Command::TogglePlaying);
        session.advance(6.0 + 0.25);
        assert_eq!(session.frame(), 15);
        assert!(session.clock.is_playing());
    }

    #[test]
    fn characters_share_one_clock_each_at_its_own_frame_time() {
        // The demo at 60 fps for 6 s, and 30 frames at 10 fps (3 s).
        let mut session = Session::new(vec![demo("a"), shortened(30, 0.1)], 1.0);
        assert_eq!(session.clock.frame_count(), 360);
        session.apply(Command::SeekTime(1.05));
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
        session.apply(Command::SeekTime(5.0));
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
        session.apply(Command::SeekFrame(100));
        session.apply(Command::TogglePlaying);
        session.apply(Command::AddCharacters {
            replace: false,
            characters: vec![demo("b")],
        });
        assert_eq!(session.frame(), 100);
        assert!(session.clock.is_playing());
        assert_ne!(session.characters[0].color, session.characters[1].color);
        session.apply(Command::AddCharacters {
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
        session.apply(Command::SetSideOffset(1, 3.0));
        let apart = session.bounds();
        assert!((apart.max.x - (together.max.x + 3.0)).abs() < 1e-4);
        session.apply(Command::SetVisible(1, false));
        assert!((session.bounds().max.x - together.max.x).abs() < 1e-4);
        session.update_poses();
        let view = session.scene_view(1.0);
        let one = view.limbs.len();
        session.apply(Command::SetVisible(1, true));
        assert_eq!(session.scene_view(1.0).limbs.len(), one * 2);
    }

    #[test]
    fn removing_characters_keeps_the_selection_on_the_same_one() {
        let mut session = Session::new(vec![demo("a"), demo("b"), demo("c")], 1.0);
        session.draw.selected = Some((2, JointId::ROOT));
        session.apply(Command::RemoveCharacter(0));
        assert_eq!(session.draw.selected, Some((1, JointId::ROOT)));
        session.apply(Command::RemoveCharacter(1));
        assert_eq!(session.draw.selected, None);
        session.apply(Command::RemoveCharacter(7));
        assert_eq!(session.characters.len(), 1);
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
        session.apply(Command::SeekFrame(40));
        session.update_poses();
        let before = session.characters[0].pose().world_from_joint.clone();
        let captured = session.shown_value(0, channel).expect("a value");
        session.apply(Command::Tweak {
            character: 0,
            channel,
            value: captured + 30.0,
        });
        session.update_poses();
        assert_ne!(session.characters[0].pose().world_from_joint, before);
        assert_eq!(session.shown_value(0, channel), Some(captured + 30.0));
        assert!(!session.has_unsaved_edits(), "a preview is not an edit");
        session.apply(Command::KeyTweaks);
        assert!(session.tweaks.is_none());
        assert!(session.has_unsaved_edits());
        assert_eq!(session.characters[0].document.key_count(), 1);
        session.apply(Command::SelectJoint(Some((0, joint))));
        session.apply(Command::Undo);
        assert_eq!(session.characters[0].document.key_count(), 0);
        assert!(!session.has_unsaved_edits());
        session.apply(Command::Redo);
        assert_eq!(session.shown_value(0, channel), Some(captured + 30.0));
    }

    #[test]
    fn a_preview_is_dropped_when_the_frame_changes_and_auto_key_keys_at_once() {
        let mut session = Session::new(vec![demo("demo")], 1.0);
        let (joint, channel) = left_forearm_x(&session);
        session.apply(Command::Tweak {
            character: 0,
            channel,
            value: 12.0,
        });
        session.apply(Command::StepFrames(1));
        session.update_poses();
        assert!(session.tweaks.is_none());
        session.apply(Command::SetAutoKey(true));
        session.apply(Command::BeginEditGroup(0));
        for value in [1.0, 2.0, 3.0] {
            session.apply(Command::Tweak {
                character: 0,
                channel,
                value,
            });
        }
        session.apply(Command::EndEditGroup(0));
        let document = &session.characters[0].document;
        assert_eq!(document.key_at(channel, 1).map(|key| key.value), Some(3.0));
        assert_eq!(document.undo_step_count(), 1, "a whole drag is one step");
        session.apply(Command::KeyJoint {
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
        session.apply(Command::Edit {
            character: 0,
            command: EditCommand::DeleteKey {
                channel: 0,
                frame: 3,
            },
        });
        assert!(session.last_edit_error.is_some());
        let (_, channel) = left_forearm_x(&session);
        session.apply(Command::Tweak {
            character: 0,
            channel,
            value: 5.0,
        });
        session.apply(Command::KeyTweaks);
        assert!(session.last_edit_error.is_none());
        let bytes = session.characters[0].saved_bytes();
        let reread = crate::bvh::read_bvh(bytes).expect("the saved text reads");
        assert_eq!(reread.clip.motion.frame(0)[channel], 5.0);
        session.apply(Command::Saved {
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
        session.apply(Command::PickAt { x: ndc.x, y: ndc.y });
        assert_eq!(session.draw.selected, Some((0, thigh)));
        session.apply(Command::PickAt { x: -0.98, y: -0.98 });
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
        NewCharacter {
            name: name.to_owned(),
            path: None,
            clip: Clip::new(skeleton, motion).expect("fits"),
            source: None,
            warnings: Vec::new(),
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
        session.apply(Command::SetUpOverride(Some(UpAxis::Y)));
        assert_eq!(session.characters[1].up, UpAxis::Y);
        assert_eq!(
            session.characters[1].up_description(session.up_override),
            "Y up (View menu; guessed Z from the legs)"
        );
        session.update_poses();
        assert!(shown_height(&session, 1) < 100.0, "forced Y up, it lies");
        assert!(session.characters[1].bounds().size().y < 100.0);
        session.apply(Command::SetUpOverride(None));
        session.update_poses();
        assert!(shown_height(&session, 1) > 150.0);
        // Characters added later follow the override.
        session.apply(Command::SetUpOverride(Some(UpAxis::Z)));
        session.apply(Command::AddCharacters {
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
        let mut session = Session::new(
            vec![NewCharacter {
                name: "cup".to_owned(),
                path: None,
                clip: loaded.clip,
                source: None,
                warnings: Vec::new(),
            }],
            1.0,
        );
        session.apply(Command::SeekFrame(1));
        session.update_poses();
        let view = session.scene_view(1.0);
        assert_eq!(view.limbs.len(), 1, "a marker");
        let centre = view.limbs[0].world_from_box.w_axis.truncate();
        assert!((centre - Vec3::new(50.0, 80.0, 0.0)).length() < 1e-3);
        let bounds = session.bounds();
        assert!(bounds.size().x >= 100.0, "the path is framed: {bounds:?}");
        let ndc = view.clip_from_world.project_point3(centre);
        session.apply(Command::PickAt { x: ndc.x, y: ndc.y });
        assert_eq!(session.draw.selected, Some((0, JointId::ROOT)));
    }

    #[test]
    fn an_empty_stage_still_draws_a_floor() {
        let mut session = Session::new(Vec::new(), 1.0);
        session.update_poses();
        let view = session.scene_view(1.5);
        assert!(view.limbs.is_empty());
        assert!(view.clip_from_world.is_finite());
    }
}

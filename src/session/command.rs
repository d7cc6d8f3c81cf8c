//! The session's vocabulary: every change the interface can ask for is a [`Command`], one
//! variant per group of state it changes, each group an enum of its own.
#![forbid(unsafe_code)]

use std::ops::Range;
use std::path::PathBuf;

use glam::Vec4;

use crate::edit::{EditCommand, Template, Timing};
use crate::motion::JointId;
use crate::motion::contacts::ContactSettings;
use crate::scene::{FigureStyle, UpAxis};
use crate::session::{ContactId, FixSliding, HandleMode, NewCharacter, recovery};

/// Everything the session can be asked to do, by the group of state it changes; carried out
/// by [`crate::session::Session::apply`].
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// The shared clock: play, pause, speed, looping and seeking.
    Playback(PlaybackCommand),
    /// The camera: orbit, zoom, pan, framing and following a joint.
    Camera(CameraCommand),
    /// What is drawn of every character: the figure, joints, End Sites, axes and the up axis.
    Display(DisplayCommand),
    /// The characters on stage: adding, creating, removing, restoring, and how each is shown.
    Characters(CharactersCommand),
    /// Which joint is selected.
    Selection(SelectionCommand),
    /// Changes to a character's document: edits, previewed tweaks and keying them, key drags, undo groups, undo and redo, and the editing tools (auto-key, mirror, the handle).
    Editing(EditingCommand),
    /// A character's foot contacts: finding, choosing feet, editing spans, fixing sliding.
    Feet(FeetCommand),
    /// A character's curves: filters and their preview, simplifying to keys, flips and
    /// jitter.
    Curves(crate::session::CurvesCommand),
}

/// The shared clock: play, pause, speed, looping, seeking and the playback range.
#[derive(Clone, Debug, PartialEq)]
pub enum PlaybackCommand {
    /// Play if paused, pause if playing.
    TogglePlaying,
    /// Playback speed factor (clamped to 0.1..=4).
    SetSpeed(f64),
    /// Move the speed by whole steps of [`crate::motion::clock::SPEED_STEPS`] from where it
    /// is when carried out (negative slower), so that quick presses each count.
    StepSpeed(i32),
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
    /// Set the playback range's in point at the frame shown now.
    SetRangeStartHere,
    /// Set the playback range's out point at the frame shown now.
    SetRangeEndHere,
    /// Play the whole clip again.
    ClearRange,
}

impl From<PlaybackCommand> for Command {
    fn from(command: PlaybackCommand) -> Command {
        Command::Playback(command)
    }
}

/// The camera: orbit, zoom, pan, framing and following a joint.
#[derive(Clone, Debug, PartialEq)]
pub enum CameraCommand {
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
}

impl From<CameraCommand> for Command {
    fn from(command: CameraCommand) -> Command {
        Command::Camera(command)
    }
}

/// What is drawn of every character: the figure, joints, End Sites, axes, the up axis, the
/// common height and in place.
#[derive(Clone, Debug, PartialEq)]
pub enum DisplayCommand {
    /// Boxes or stick figure.
    SetFigure(FigureStyle),
    /// Spheres at the joints.
    SetShowJoints(bool),
    /// Bones to End Sites.
    SetShowEndSites(bool),
    /// Joint axes.
    SetShowAxes(bool),
    /// Motion trails: whether, of which joints, over which frames.
    SetTrails(crate::scene::trails::TrailSettings),
    /// The joints, by name, that trails of [`crate::scene::trails::TrailJoints::Named`]
    /// follow.
    SetTrailNames(Vec<String>),
    /// Ghosts: whether, at which frames.
    SetGhosts(crate::scene::trails::GhostSettings),
    /// Compare two takes (or a character with itself as loaded), or (`None`) stop.
    SetComparison(Option<crate::session::compare::CompareChoice>),
    /// While playing, show poses interpolated between frames (`Linear`) or the raw frames
    /// (`Nearest`: each frame until the next starts). A paused view shows whole frames.
    SetSampling(crate::motion::Sampling),
    /// Show every character with this up axis turned to stand up, or (`None`) each with the
    /// axis guessed from its clip.
    SetUpOverride(Option<UpAxis>),
    /// Show every character as tall as the first (each then times its Scale), or each at its
    /// Scale alone; display only.
    SetCommonHeight(bool),
    /// Hide each root's travel across the floor (keeping its height and turning), to watch a
    /// walk on the spot; display only.
    SetInPlace(bool),
}

impl From<DisplayCommand> for Command {
    fn from(command: DisplayCommand) -> Command {
        Command::Display(command)
    }
}

/// The characters on stage: adding, creating, removing, restoring, and how each is shown.
#[derive(Clone, Debug, PartialEq)]
pub enum CharactersCommand {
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
    /// A character's display scale (1 shows the file's numbers as they are); display only,
    /// never saved.
    SetScale(usize, f32),
    /// A character's sideways shift in the view's units.
    SetSideOffset(usize, f32),
    /// A character's upward shift in the view's units (after scaling; kept in its file's
    /// units, so that it scales with the character); display only, never saved.
    SetVerticalOffset(usize, f32),
    /// Stand a character on the floor again: its vertical offset becomes what puts where its
    /// feet rest (its edits included) at y = 0.
    DropToFloor(usize),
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

impl From<CharactersCommand> for Command {
    fn from(command: CharactersCommand) -> Command {
        Command::Characters(command)
    }
}

/// Which joint is selected.
#[derive(Clone, Debug, PartialEq)]
pub enum SelectionCommand {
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
    /// Make a character the one the Edit panel, Save and Undo act on (a selected joint of
    /// another character is let go).
    SetActiveCharacter(usize),
}

impl From<SelectionCommand> for Command {
    fn from(command: SelectionCommand) -> Command {
        Command::Selection(command)
    }
}

/// Changes to a character's document: edits, previewed tweaks and keying them, key drags, undo groups, undo and redo, and the editing tools (auto-key, mirror, the handle).
#[derive(Clone, Debug, PartialEq)]
pub enum EditingCommand {
    /// Change a character's document (keys, falloff, renames).
    Edit {
        /// Character index.
        character: usize,
        /// The change.
        command: EditCommand,
    },
    /// Turn the chain of `bones` above a joint by inverse kinematics so that the joint
    /// reaches `target`, a point of the view's world, at the frame shown (the joint keeps its
    /// world orientation): a preview like a tweak, or keys at once with auto-key. With
    /// Mirror on, the opposite joint reaches the mirrored movement with its own chain.
    /// Refused while playing.
    Reach {
        /// Character index.
        character: usize,
        /// The joint that reaches (a foot, a hand, a chain's tip).
        joint: JointId,
        /// Where it should be, in the view's world.
        target: glam::Vec3,
        /// Bones above it that turn (2 for a limb).
        bones: usize,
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
    /// How many bones above the selected joint the inverse-kinematics handle turns (1 to
    /// [`crate::edit::ik::MAX_CHAIN_BONES`]).
    SetIkBones(usize),
    /// Whether the inverse-kinematics handle's chain and new pins may turn a root (the hips,
    /// swinging the whole body); off, they stop at the joint below it.
    SetIkIncludesRoot(bool),
    /// With the inverse-kinematics handle on a selected joint, a chain `steps` bones longer
    /// (or shorter); otherwise the speed `steps` steps faster (or slower). What `[` and `]`
    /// do.
    StepChainOrSpeed(i32),
    /// Start dragging the keys on a frame along the timeline (one undo step until
    /// [`EditingCommand::EndKeyDrag`]).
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
    /// Pin a joint where it is at the frame shown, over `frames` (the character's, end
    /// exclusive) or, without them, from the frame shown to the next key (a second when no
    /// key follows), turning the IK handle's chain length of bones above it.
    PinJoint {
        /// Character index.
        character: usize,
        /// The joint.
        joint: JointId,
        /// The frames it is held over.
        frames: Option<Range<usize>>,
    },
    /// Start one undo step of a character's document (a slider drag begins).
    BeginEditGroup(usize),
    /// End it.
    EndEditGroup(usize),
    /// Undo the last change of the active character (the selected one, else the first).
    Undo,
    /// Redo it.
    Redo,
}

impl From<EditingCommand> for Command {
    fn from(command: EditingCommand) -> Command {
        Command::Editing(command)
    }
}

/// A character's foot contacts: finding them, choosing the feet, adding, trimming and
/// deleting spans (the session's, not the document's), and fixing foot sliding over them (a
/// command on the document, one undo step).
#[derive(Clone, Debug, PartialEq)]
pub enum FeetCommand {
    /// Find the contacts of a character's feet (those already chosen, else the joints named
    /// like a foot or an ankle) with these settings, replacing any found or edited before.
    FindContacts {
        /// Character index.
        character: usize,
        /// Thresholds.
        settings: ContactSettings,
    },
    /// Make a joint one of the character's feet, or no longer one, and find contacts again.
    ToggleFoot {
        /// Character index.
        character: usize,
        /// The joint.
        joint: JointId,
    },
    /// Forget the character's contacts (bars and footprints go).
    ClearContacts(usize),
    /// Select a contact (or none).
    SelectContact {
        /// Character index.
        character: usize,
        /// The contact.
        contact: Option<ContactId>,
    },
    /// Give a contact new frames (the character's, end exclusive); it joins any it overlaps.
    SetContactFrames {
        /// Character index.
        character: usize,
        /// The contact.
        contact: ContactId,
        /// Its frames.
        frames: Range<usize>,
    },
    /// Add a contact to a foot (the character's frames, end exclusive).
    AddContact {
        /// Character index.
        character: usize,
        /// The foot's place in the list.
        foot: usize,
        /// Its frames.
        frames: Range<usize>,
    },
    /// Delete a contact.
    DeleteContact {
        /// Character index.
        character: usize,
        /// The contact.
        contact: ContactId,
    },
    /// Pin the chosen feet over their contacts, as keys on the legs: one undo step.
    FixSliding {
        /// Character index.
        character: usize,
        /// Which feet, which frames, how.
        fix: FixSliding,
    },
}

impl From<FeetCommand> for Command {
    fn from(command: FeetCommand) -> Command {
        Command::Feet(command)
    }
}

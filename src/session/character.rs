//! One character on stage: its document, the file it came from, how it is shown, and its
//! pose at the clock's time; and what the loader hands over to put one on stage.
#![forbid(unsafe_code)]

use std::path::PathBuf;

use glam::{Vec3, Vec4};

use crate::bvh::{FrameOrigin, SourceText, write_bvh};
use crate::edit::Document;
use crate::motion::{Clip, ForwardKinematics, Pose, PositionChannels, UpGuess, guess_up_axis};
use crate::scene::{Bounds, ClipFigure, FigureLinks, UpAxis, clip_figure, framed_clip_bounds};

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
    pub(super) links: FigureLinks,
    /// Bounds of its body over the whole clip, shown Y up, without the side offset.
    pub(super) bounds: Bounds,
    pub(super) kinematics: ForwardKinematics,
    /// The document's structure revision that `kinematics`, `height` and `bounds` were built
    /// for.
    pub(super) seen_structure_revision: u64,
    pub(super) pose: Pose,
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
    pub(super) fn refresh_structure(&mut self) -> bool {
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
    pub(super) fn set_up(&mut self, up: UpAxis) {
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

    /// The frame shown at `time_secs` and, when `between_frames`, the next frame with how far
    /// the time is towards it (0 to 1); none past the clip's last frame, which is held.
    pub fn frames_at(&self, time_secs: f64, between_frames: bool) -> (usize, Option<(usize, f32)>) {
        let frame = self.frame_at(time_secs);
        if !between_frames {
            return (frame, None);
        }
        let motion = &self.clip().motion;
        let weight = (time_secs / motion.frame_time_secs() - frame as f64) as f32;
        let next = (frame + 1 < motion.frame_count() && weight > 0.0 && weight.is_finite())
            .then(|| (frame + 1, weight.min(1.0)));
        (frame, next)
    }

    /// Clock seconds from `time_secs` until the next of this character's frames starts; none
    /// when it holds its last frame.
    pub fn secs_until_next_frame(&self, time_secs: f64) -> Option<f64> {
        let motion = &self.clip().motion;
        let next = self.frame_at(time_secs) + 1;
        (next < motion.frame_count())
            .then(|| (next as f64 * motion.frame_time_secs() - time_secs).max(0.0))
    }

    /// The pose last computed by [`Session::update_poses`].
    pub fn pose(&self) -> &Pose {
        &self.pose
    }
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

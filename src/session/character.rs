//! One character on stage: its document, the file it came from, how it is shown, and its
//! pose at the clock's time; and what the loader hands over to put one on stage.
#![forbid(unsafe_code)]

use std::path::PathBuf;

use glam::{Vec3, Vec4};

use crate::bvh::{FrameOrigin, SourceText, write_bvh};
use crate::edit::Document;
use crate::motion::contacts::feet_ground_level;
use crate::motion::{
    Clip, ForwardKinematics, Pose, PositionChannels, RigidTransform, UpGuess, guess_up_axis,
};
use crate::scene::{
    Bounds, ClipFigure, FigureLinks, InPlace, UnitGuess, UpAxis, clip_bounds_of_body_in_place,
    clip_figure, framed_clip_bounds_in_place,
};

/// One file on stage.
#[derive(Clone)]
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
    /// Sideways shift in the view's units (after scaling), to compare overlapping takes.
    pub side_offset: f32,
    /// Upward shift in the file's units (so that it scales with the character), shown Y up:
    /// minus its ground level when it came on stage or was last dropped to the floor, so that
    /// its feet rest on the floor at y = 0. See [`CharacterState::shown_vertical_offset`].
    pub(super) vertical_offset: f32,
    /// Its height in motion, in file units.
    pub height: f32,
    /// The display scale the user gave it (1 shows the file's numbers as they are); display
    /// only, never saved.
    pub scale: f32,
    /// The unit its file seems to be in, guessed from [`CharacterState::height`].
    pub unit_guess: UnitGuess,
    /// The scale it is shown at: [`CharacterState::scale`], times the factor that brings it
    /// to the common height when that is on. Set by the session.
    pub(super) display_scale: f32,
    /// Whether it is shown in place (each root's travel hidden). Set by the session.
    pub(super) in_place: bool,
    /// How it is shown in place.
    pub(super) in_place_rule: InPlace,
    /// Bounds of its body over the whole clip shown in place, Y up, unscaled, without the side
    /// offset.
    pub(super) in_place_bounds: Bounds,
    /// The up axis guessed from the clip when it came on stage.
    pub up_guess: UpGuess,
    /// The up axis it is shown with: the guess, or the View menu's override.
    pub up: UpAxis,
    /// Which of its links are limbs.
    pub(super) links: FigureLinks,
    /// Bounds of its body over the whole clip, shown Y up, unscaled, without the side offset.
    pub(super) bounds: Bounds,
    pub(super) kinematics: ForwardKinematics,
    /// The document's structure revision that `kinematics`, `height` and `bounds` were built
    /// for.
    pub(super) seen_structure_revision: u64,
    pub(super) pose: Pose,
    /// Its foot contacts and their clean-up, once found.
    pub(super) feet: Option<crate::session::CharacterFeet>,
    /// The points its trails pass through, kept between frames.
    pub(super) trails: crate::session::trails::TrailCache,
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
        let mut state = CharacterState {
            name,
            path: None,
            kinematics: ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace),
            height: figure.height,
            scale: 1.0,
            unit_guess: UnitGuess::from_height(figure.height),
            display_scale: 1.0,
            in_place: false,
            in_place_rule: InPlace::default(),
            in_place_bounds: Bounds::empty(),
            up_guess,
            up,
            bounds: Bounds::empty(),
            links: FigureLinks::RIGID,
            seen_structure_revision: document.structure_revision(),
            document,
            source: None,
            warnings: Vec::new(),
            color: Vec4::ONE,
            visible: true,
            side_offset: 0.0,
            vertical_offset: 0.0,
            pose: Pose::default(),
            feet: None,
            trails: Default::default(),
        };
        state.refresh_figure(figure);
        state.vertical_offset = -state.ground_level();
        state
    }

    /// Where it stands along the shown up axis, in file units, its edits included: where its
    /// feet rest over the clip ([`feet_ground_level`], what `contacts` and `analyze` report),
    /// or its body's lowest point when no joint is named like a foot; 0 when neither is a
    /// number. Linear in frames (the lowest point from sampled frames).
    pub(super) fn ground_level(&self) -> f32 {
        let baked;
        let clip = if self.document.key_count() == 0 && self.document.pins().is_empty() {
            self.document.captured()
        } else {
            baked = self.document.baked_clip();
            &baked
        };
        let ground = feet_ground_level(clip, self.up).unwrap_or_else(|| {
            let body = clip_bounds_of_body_in_place(
                clip,
                PositionChannels::Replace,
                self.up,
                &self.links,
                None,
            );
            if body.is_empty() { 0.0 } else { body.min.y }
        });
        if ground.is_finite() { ground } else { 0.0 }
    }

    /// Stands it on the floor: its vertical offset becomes minus its ground level.
    pub(super) fn drop_to_floor(&mut self) {
        self.vertical_offset = -self.ground_level();
    }

    /// Its upward shift as shown, in the view's units (after scaling): what stands it on the
    /// floor, and what the characters panel shows and edits.
    pub fn shown_vertical_offset(&self) -> f32 {
        self.vertical_offset * self.display_scale
    }

    /// Shifts it up by `offset` in the view's units (after scaling); ignored when not a number.
    pub(super) fn set_shown_vertical_offset(&mut self, offset: f32) {
        let in_file_units = offset / self.display_scale;
        if in_file_units.is_finite() {
            self.vertical_offset = in_file_units;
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
        // Contacts name joints by id, which a skeleton change moves.
        self.feet = None;
        let clip = self.document.captured();
        self.kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
        let figure = clip_figure(clip, PositionChannels::Replace);
        self.refresh_figure(figure);
        true
    }

    /// Takes on `figure` (height, links, bounds and the in-place rule, shown with
    /// [`CharacterState::up`]).
    fn refresh_figure(&mut self, figure: ClipFigure) {
        let clip = self.document.captured();
        self.height = figure.height;
        self.unit_guess = UnitGuess::from_height(figure.height);
        let mut start = Pose::default();
        self.kinematics.evaluate_frame(&clip.motion, 0, &mut start);
        start.transform_world(&self.up.display_from_file());
        self.in_place_rule = InPlace::new(&clip.skeleton, &figure.links, &start);
        let placed = |in_place| {
            framed_clip_bounds_in_place(clip, PositionChannels::Replace, self.up, &figure, in_place)
        };
        self.bounds = placed(None);
        self.in_place_bounds = placed(Some(&self.in_place_rule));
        self.links = figure.links;
    }

    /// Shows the character with `up` turned to Y up.
    pub(super) fn set_up(&mut self, up: UpAxis) {
        if up != self.up {
            self.up = up;
            // Contacts were found along the old up axis.
            self.feet = None;
            let figure = ClipFigure {
                height: self.height,
                links: std::mem::take(&mut self.links),
            };
            self.refresh_figure(figure);
            // Its ground lies along the new up axis.
            self.drop_to_floor();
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

    /// Bounds over the whole clip as shown: in place or not, scaled, raised by its vertical
    /// offset, side offset included.
    pub fn bounds(&self) -> Bounds {
        self.bounds_without_offset()
            .scaled_and_moved(1.0, Vec3::X * self.side_offset)
    }

    /// [`CharacterState::bounds`] before the side offset.
    pub(super) fn bounds_without_offset(&self) -> Bounds {
        let unscaled = if self.in_place {
            self.in_place_bounds
        } else {
            self.bounds
        };
        unscaled.scaled_and_moved(self.display_scale, self.shift_after_scaling().with_x(0.0))
    }

    /// What moves it after scaling, in the view's units: its side offset along x and its
    /// vertical offset (scaled) along y.
    pub(super) fn shift_after_scaling(&self) -> Vec3 {
        Vec3::new(self.side_offset, self.shown_vertical_offset(), 0.0)
    }

    /// The scale it is shown at: its Scale, times the common height's factor when that is on.
    pub fn display_scale(&self) -> f32 {
        self.display_scale
    }

    /// Its height as shown, in the view's units.
    pub fn shown_height(&self) -> f32 {
        self.height * self.display_scale
    }

    /// Places the pose forward kinematics left in [`CharacterState::pose`] (in the file's
    /// frame) on stage, display only: see [`CharacterState::place`].
    pub(super) fn place_pose(&mut self) {
        let mut pose = std::mem::take(&mut self.pose);
        self.place(&mut pose);
        self.pose = pose;
    }

    /// Places a pose of this character (in the file's frame) on stage, display only: turned Y
    /// up, in place when that is on, scaled about the origin, then raised by its vertical
    /// offset and moved sideways by the side offset.
    pub(super) fn place(&self, pose: &mut Pose) {
        if self.up != UpAxis::Y {
            pose.transform_world(&self.up.display_from_file());
        }
        if self.in_place {
            self.in_place_rule.apply(pose);
        }
        if self.display_scale != 1.0 {
            pose.scale_world(self.display_scale);
        }
        let shift = self.shift_after_scaling();
        if shift != Vec3::ZERO {
            let shift = RigidTransform {
                translation: shift.into(),
                ..RigidTransform::IDENTITY
            };
            pose.transform_world(&shift);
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

impl NewCharacter {
    /// A character named `name` with no file behind it (the demo, or one built in code).
    pub fn without_file(name: impl Into<String>, clip: Clip) -> NewCharacter {
        NewCharacter {
            name: name.into(),
            path: None,
            clip,
            source: None,
            warnings: Vec::new(),
        }
    }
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

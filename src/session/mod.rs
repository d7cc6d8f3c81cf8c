//! The viewer's session: the characters on stage, the shared playback clock, the camera and
//! what is drawn. It knows nothing of windows, egui or Vulkan; the interface reads it and
//! sends [`Command`]s, which [`Session::apply`] carries out in this one place.
#![forbid(unsafe_code)]

mod camera_rig;

use std::path::PathBuf;

use glam::{Vec3, Vec4};

use crate::motion::{
    Clip, ForwardKinematics, JointId, PlaybackClock, Pose, PositionChannels, RigidTransform,
};
use crate::scene::{
    Bounds, Character, DrawOptions, FigureStyle, OrbitCamera, SceneView, UpAxis, character_color,
    clip_bounds_shown, clip_height,
};

pub use camera_rig::CameraRig;

/// One file on stage.
pub struct CharacterState {
    /// What the list shows: the file name, or "demo".
    pub name: String,
    /// Where it was read from (none for the demo).
    pub path: Option<PathBuf>,
    /// Skeleton and motion as read.
    pub clip: Clip,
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
    /// Bounds over the whole clip, shown Y up, without the side offset.
    bounds: Bounds,
    kinematics: ForwardKinematics,
    pose: Pose,
}

impl CharacterState {
    /// A character for `clip`, shown with `file_up` turned to Y up.
    pub fn new(
        name: String,
        path: Option<PathBuf>,
        clip: Clip,
        warnings: Vec<String>,
        file_up: UpAxis,
    ) -> CharacterState {
        let kinematics = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
        let height = clip_height(&clip, PositionChannels::Replace);
        let bounds = clip_bounds_shown(&clip, PositionChannels::Replace, file_up);
        CharacterState {
            name,
            path,
            clip,
            warnings,
            color: Vec4::ONE,
            visible: true,
            side_offset: 0.0,
            height,
            bounds,
            kinematics,
            pose: Pose::default(),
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
        let motion = &self.clip.motion;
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
    /// The files' up axis (Z-up files are turned to stand up).
    SetFileUp(UpAxis),
}

/// A character to put on stage: what the loader produced.
#[derive(Clone, Debug, PartialEq)]
pub struct NewCharacter {
    /// List name.
    pub name: String,
    /// Source file.
    pub path: Option<PathBuf>,
    /// Skeleton and motion.
    pub clip: Clip,
    /// Reader warnings as text.
    pub warnings: Vec<String>,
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
    /// The files' up axis.
    pub file_up: UpAxis,
    /// Characters added so far, for picking the next colour.
    colors_used: usize,
}

impl Session {
    /// A session showing `characters`, paused at frame 0, framed for a view `aspect` wide.
    pub fn new(characters: Vec<NewCharacter>, aspect: f32) -> Session {
        let mut session = Session {
            characters: Vec::new(),
            clock: PlaybackClock::new(1.0 / 30.0, 1),
            camera: CameraRig::new(&Bounds::empty(), aspect),
            draw: DrawOptions::default(),
            file_up: UpAxis::Y,
            colors_used: 0,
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
                    .is_some_and(|state| joint.index() < state.clip.skeleton.joints().len());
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
                    self.characters.remove(index);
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
            Command::SetFileUp(up) => {
                if up != self.file_up {
                    self.file_up = up;
                    for character in &mut self.characters {
                        character.bounds =
                            clip_bounds_shown(&character.clip, PositionChannels::Replace, up);
                    }
                    let bounds = self.bounds();
                    let aspect = self.camera.aspect;
                    self.camera = CameraRig::new(&bounds, aspect);
                }
            }
        }
    }

    fn add_characters(&mut self, replace: bool, characters: Vec<NewCharacter>) {
        if replace {
            self.characters.clear();
            self.colors_used = 0;
            self.draw.selected = None;
        }
        let was_empty = self.characters.is_empty();
        for new in characters {
            let mut state =
                CharacterState::new(new.name, new.path, new.clip, new.warnings, self.file_up);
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
            character.clip.motion.frame_time_secs()
        });
        let longest = self
            .characters
            .iter()
            .map(|character| character.clip.motion.duration_secs())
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
        let display_from_file = self.file_up.display_from_file();
        for character in &mut self.characters {
            let frame = character.frame_at(time_secs);
            character
                .kinematics
                .evaluate_frame(&character.clip.motion, frame, &mut character.pose);
            if self.file_up != UpAxis::Y {
                character.pose.transform_world(&display_from_file);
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
                skeleton: &character.clip.skeleton,
                pose: &character.pose,
                height: character.height,
                color: character.color,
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
        SceneView::new(&camera, aspect, &bounds, &drawn, &draw)
    }

    /// The frame of the timeline now.
    pub fn frame(&self) -> usize {
        self.clock.frame()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::demo::demo_clip;

    fn demo(name: &str) -> NewCharacter {
        NewCharacter {
            name: name.to_owned(),
            path: None,
            clip: demo_clip(),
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

    #[test]
    fn an_empty_stage_still_draws_a_floor() {
        let mut session = Session::new(Vec::new(), 1.0);
        session.update_poses();
        let view = session.scene_view(1.5);
        assert!(view.limbs.is_empty());
        assert!(view.clip_from_world.is_finite());
    }
}

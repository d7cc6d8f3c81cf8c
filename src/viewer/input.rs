//! Keys and mouse to session commands: the arrow keys move the camera at a rate independent
//! of the frame rate (a short tap still moves a visible step), the other shortcuts drive
//! playback and the view, and drags and the wheel orbit, pan and zoom.

use crate::session::{CameraCommand, Command, EditingCommand, HandleMode, PlaybackCommand};
use crate::viewer::shortcuts::{self, ShortcutAction};

/// Degrees the camera turns per second while Left or Right is held.
pub const ORBIT_DEGREES_PER_SEC: f32 = 90.0;
/// Factor the distance is multiplied by per second while Up is held (Down divides by it).
pub const ZOOM_FACTOR_PER_SEC: f32 = 0.5;
/// A key press moves the camera at least as much as holding it this long.
pub const TAP_SECS: f64 = 0.1;
/// Degrees the camera turns per point of a left-button drag.
pub const DRAG_DEGREES_PER_POINT: f32 = 0.4;
/// Zoom per point of mouse wheel scrolling: the distance is multiplied by
/// `exp(-WHEEL_ZOOM_PER_POINT * points)`.
pub const WHEEL_ZOOM_PER_POINT: f32 = 0.0015;

/// A camera movement bound to an arrow key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraKey {
    /// Up arrow: closer to the orbit centre.
    ZoomIn,
    /// Down arrow: further away.
    ZoomOut,
    /// Right arrow: the camera orbits to its left about the vertical axis.
    OrbitCameraLeft,
    /// Left arrow: the camera orbits to its right.
    OrbitCameraRight,
}

impl CameraKey {
    /// All of them, in the order of [`HeldKeys`]'s slots.
    pub const ALL: [CameraKey; 4] = [
        CameraKey::ZoomIn,
        CameraKey::ZoomOut,
        CameraKey::OrbitCameraLeft,
        CameraKey::OrbitCameraRight,
    ];

    /// The movement an egui key is bound to in [`shortcuts::SHORTCUTS`].
    pub fn from_key(key: egui::Key) -> Option<CameraKey> {
        shortcuts::view_action(key).and_then(CameraKey::from_action)
    }

    /// The movement of a shortcut held down.
    pub fn from_action(action: ShortcutAction) -> Option<CameraKey> {
        match action {
            ShortcutAction::ZoomIn => Some(CameraKey::ZoomIn),
            ShortcutAction::ZoomOut => Some(CameraKey::ZoomOut),
            ShortcutAction::OrbitCameraLeft => Some(CameraKey::OrbitCameraLeft),
            ShortcutAction::OrbitCameraRight => Some(CameraKey::OrbitCameraRight),
            _ => None,
        }
    }

    /// The command for holding the key `secs` seconds. Azimuth grows as the camera moves
    /// to its right, so orbiting the camera left lowers it.
    pub fn command(self, secs: f64) -> Command {
        let secs = secs as f32;
        match self {
            CameraKey::ZoomIn => {
                Command::Camera(CameraCommand::Zoom(ZOOM_FACTOR_PER_SEC.powf(secs)))
            }
            CameraKey::ZoomOut => {
                Command::Camera(CameraCommand::Zoom(ZOOM_FACTOR_PER_SEC.powf(-secs)))
            }
            CameraKey::OrbitCameraLeft => Command::Camera(CameraCommand::Orbit {
                azimuth_degrees: -ORBIT_DEGREES_PER_SEC * secs,
                elevation_degrees: 0.0,
            }),
            CameraKey::OrbitCameraRight => Command::Camera(CameraCommand::Orbit {
                azimuth_degrees: ORBIT_DEGREES_PER_SEC * secs,
                elevation_degrees: 0.0,
            }),
        }
    }

    fn slot(self) -> usize {
        self as usize
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Hold {
    pressed_at_secs: f64,
    credited_secs: f64,
}

/// The arrow keys held now. A key held from `t0` to `t1` moves the camera by its rate times
/// `max(t1 - t0, TAP_SECS)`, spread over the frames it was held, whatever the frame rate.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HeldKeys {
    holds: [Option<Hold>; 4],
}

impl HeldKeys {
    /// Whether any key is held (the window keeps drawing while one is).
    pub fn any(&self) -> bool {
        self.holds.iter().any(Option::is_some)
    }

    /// A key went down (`pressed`) or up at `time_secs`; returns what is left to move on
    /// release. Repeated presses of a held key are ignored.
    pub fn key_event(&mut self, key: CameraKey, pressed: bool, time_secs: f64) -> Option<Command> {
        let slot = &mut self.holds[key.slot()];
        match (pressed, *slot) {
            (true, None) => {
                *slot = Some(Hold {
                    pressed_at_secs: time_secs,
                    credited_secs: 0.0,
                });
                None
            }
            (true, Some(_)) => None,
            (false, Some(hold)) => {
                *slot = None;
                let total = (time_secs - hold.pressed_at_secs).max(TAP_SECS);
                let remaining = total - hold.credited_secs;
                (remaining > 0.0).then(|| key.command(remaining))
            }
            (false, None) => None,
        }
    }

    /// The movement of every held key up to `time_secs`.
    pub fn tick(&mut self, time_secs: f64) -> Vec<Command> {
        let mut commands = Vec::new();
        for key in CameraKey::ALL {
            if let Some(hold) = &mut self.holds[key.slot()] {
                let due = (time_secs - hold.pressed_at_secs).max(TAP_SECS);
                let step = due - hold.credited_secs;
                if step > 0.0 {
                    hold.credited_secs = due;
                    commands.push(key.command(step));
                }
            }
        }
        commands
    }

    /// Forgets every held key (the window lost focus: no release will come).
    pub fn release_all(&mut self) {
        self.holds = Default::default();
    }
}

/// The command of a playback, view or handle shortcut key (not the arrows, which are held,
/// nor the document's shortcuts).
pub fn shortcut(key: egui::Key) -> Option<Command> {
    shortcuts::view_action(key).and_then(view_command)
}

/// The command of a view shortcut pressed once. Each is relative to the session as it is
/// when carried out, so that presses in one frame each count.
pub fn view_command(action: ShortcutAction) -> Option<Command> {
    let command: Command = match action {
        ShortcutAction::TogglePlaying => PlaybackCommand::TogglePlaying.into(),
        ShortcutAction::StepBack => PlaybackCommand::StepFrames(-1).into(),
        ShortcutAction::StepForward => PlaybackCommand::StepFrames(1).into(),
        ShortcutAction::JumpToStart => PlaybackCommand::JumpToStart.into(),
        ShortcutAction::JumpToEnd => PlaybackCommand::JumpToEnd.into(),
        ShortcutAction::FrameAll => CameraCommand::FrameAll.into(),
        ShortcutAction::Slower => EditingCommand::StepChainOrSpeed(-1).into(),
        ShortcutAction::Faster => EditingCommand::StepChainOrSpeed(1).into(),
        ShortcutAction::SetRangeStart => PlaybackCommand::SetRangeStartHere.into(),
        ShortcutAction::SetRangeEnd => PlaybackCommand::SetRangeEndHere.into(),
        ShortcutAction::RotateHandle => EditingCommand::SetHandleMode(HandleMode::Rotate).into(),
        ShortcutAction::OffsetHandle => EditingCommand::SetHandleMode(HandleMode::Offset).into(),
        ShortcutAction::NoHandle => EditingCommand::SetHandleMode(HandleMode::Off).into(),
        ShortcutAction::ZoomIn
        | ShortcutAction::ZoomOut
        | ShortcutAction::OrbitCameraLeft
        | ShortcutAction::OrbitCameraRight
        | ShortcutAction::KeyChanges
        | ShortcutAction::ToggleGraphEditor
        | ShortcutAction::Undo
        | ShortcutAction::Redo
        | ShortcutAction::Save
        | ShortcutAction::SaveAs => return None,
    };
    Some(command)
}

/// A left-button drag of `dx`, `dy` points: dragging right turns the scene right (the camera
/// goes left), dragging down raises the camera.
pub fn drag_orbit(dx: f32, dy: f32) -> Command {
    Command::Camera(CameraCommand::Orbit {
        azimuth_degrees: -dx * DRAG_DEGREES_PER_POINT,
        elevation_degrees: dy * DRAG_DEGREES_PER_POINT,
    })
}

/// A right- or middle-button drag of `dx`, `dy` points over a view `height_points` tall with
/// a vertical field of view of `vertical_fov_degrees`: the point under the cursor at the orbit
/// centre's depth stays under the cursor.
pub fn drag_pan(dx: f32, dy: f32, height_points: f32, vertical_fov_degrees: f32) -> Command {
    let per_point = 2.0 * (vertical_fov_degrees.to_radians() * 0.5).tan() / height_points.max(1.0);
    Command::Camera(CameraCommand::Pan {
        right: -dx * per_point,
        up: dy * per_point,
    })
}

/// Scrolling the wheel by `points` (positive away from the user) zooms in.
pub fn wheel_zoom(points: f32) -> Option<Command> {
    (points != 0.0 && points.is_finite())
        .then(|| Command::Camera(CameraCommand::Zoom((-WHEEL_ZOOM_PER_POINT * points).exp())))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Bounds;
    use crate::session::CameraRig;
    use glam::Vec3;

    fn rig() -> CameraRig {
        let bounds = Bounds::from_points([Vec3::new(-0.3, 0.0, -0.3), Vec3::new(0.3, 1.8, 0.3)]);
        CameraRig::new(&bounds, 1.5)
    }

    fn apply(rig: &mut CameraRig, command: Command) {
        match command {
            Command::Camera(CameraCommand::Zoom(factor)) => rig.zoom(factor),
            Command::Camera(CameraCommand::Orbit {
                azimuth_degrees,
                elevation_degrees,
            }) => rig.orbit(azimuth_degrees, elevation_degrees),
            Command::Camera(CameraCommand::Pan { right, up }) => rig.pan(right, up),
            other => panic!("not a camera command: {other:?}"),
        }
    }

    #[test]
    fn each_arrow_key_has_its_exact_effect_on_azimuth_and_distance() {
        let one_second = |key: egui::Key| {
            let mut rig = rig();
            let before = rig.orbit;
            let camera_key = CameraKey::from_key(key).expect("an arrow");
            apply(&mut rig, camera_key.command(1.0));
            (before, rig.orbit)
        };
        let (before, after) = one_second(egui::Key::ArrowUp);
        assert!((after.distance - before.distance * 0.5).abs() < 1e-5);
        assert_eq!(after.azimuth_degrees, before.azimuth_degrees);
        let (before, after) = one_second(egui::Key::ArrowDown);
        assert!((after.distance - before.distance * 2.0).abs() < 1e-4);
        let (before, after) = one_second(egui::Key::ArrowRight);
        assert!(
            (after.azimuth_degrees - (before.azimuth_degrees - 90.0).rem_euclid(360.0)).abs()
                < 1e-4
        );
        assert_eq!(after.distance, before.distance);
        assert_eq!(after.elevation_degrees, before.elevation_degrees);
        let (before, after) = one_second(egui::Key::ArrowLeft);
        assert!((after.azimuth_degrees - (before.azimuth_degrees + 90.0)).abs() < 1e-4);
        assert_eq!(CameraKey::from_key(egui::Key::A), None);
    }

    #[test]
    fn right_arrow_moves_the_camera_to_its_left_about_the_y_axis() {
        let mut rig = rig();
        let camera = rig.camera();
        let eye = camera.eye();
        let right_of_camera = camera.view_from_world().row(0).truncate();
        apply(&mut rig, CameraKey::OrbitCameraLeft.command(0.1));
        let moved = rig.camera().eye() - eye;
        assert!(moved.dot(right_of_camera) < 0.0, "the camera went right");
        // About the vertical axis through the origin: height and distance from it stay.
        let new_eye = rig.camera().eye();
        assert!((new_eye.y - eye.y).abs() < 1e-5);
        assert!((new_eye.with_y(0.0).length() - eye.with_y(0.0).length()).abs() < 1e-4);
    }

    fn total_azimuth(commands: &[Command]) -> f32 {
        commands
            .iter()
            .map(|command| match command {
                Command::Camera(CameraCommand::Orbit {
                    azimuth_degrees, ..
                }) => *azimuth_degrees,
                _ => 0.0,
            })
            .sum()
    }

    #[test]
    fn holding_a_key_moves_by_the_time_held_whatever_the_frame_rate() {
        for frames_per_sec in [7.0, 30.0, 144.0] {
            let mut held = HeldKeys::default();
            let mut commands = Vec::new();
            held.key_event(CameraKey::OrbitCameraRight, true, 10.0);
            let mut time: f64 = 10.0;
            while time < 12.0 {
                time += 1.0 / frames_per_sec;
                commands.extend(held.tick(time.min(12.0)));
            }
            commands.extend(held.key_event(CameraKey::OrbitCameraRight, false, 12.0));
            assert!(
                (total_azimuth(&commands) - 180.0).abs() < 1e-3,
                "{frames_per_sec} fps"
            );
            assert!(!held.any());
        }
    }

    #[test]
    fn a_tap_moves_one_tap_step_and_repeats_are_ignored() {
        let mut held = HeldKeys::default();
        assert_eq!(held.key_event(CameraKey::OrbitCameraLeft, true, 5.0), None);
        assert_eq!(held.key_event(CameraKey::OrbitCameraLeft, true, 5.01), None);
        let released = held.key_event(CameraKey::OrbitCameraLeft, false, 5.02);
        let expected = -ORBIT_DEGREES_PER_SEC * TAP_SECS as f32;
        assert!((total_azimuth(&released.into_iter().collect::<Vec<_>>()) - expected).abs() < 1e-4);
        assert_eq!(
            held.key_event(CameraKey::OrbitCameraLeft, false, 5.03),
            None
        );
    }

    #[test]
    fn shortcuts_drive_playback() {
        assert_eq!(
            shortcut(egui::Key::Space),
            Some(Command::Playback(PlaybackCommand::TogglePlaying))
        );
        assert_eq!(
            shortcut(egui::Key::Period),
            Some(Command::Playback(PlaybackCommand::StepFrames(1)))
        );
        assert_eq!(
            shortcut(egui::Key::Comma),
            Some(Command::Playback(PlaybackCommand::StepFrames(-1)))
        );
        assert_eq!(
            shortcut(egui::Key::Home),
            Some(Command::Playback(PlaybackCommand::JumpToStart))
        );
        assert_eq!(
            shortcut(egui::Key::End),
            Some(Command::Playback(PlaybackCommand::JumpToEnd))
        );
        assert_eq!(
            shortcut(egui::Key::CloseBracket),
            Some(Command::Editing(EditingCommand::StepChainOrSpeed(1)))
        );
        assert_eq!(
            shortcut(egui::Key::OpenBracket),
            Some(Command::Editing(EditingCommand::StepChainOrSpeed(-1)))
        );
        assert_eq!(
            shortcut(egui::Key::R),
            Some(Command::Editing(EditingCommand::SetHandleMode(
                HandleMode::Rotate
            )))
        );
        assert_eq!(
            shortcut(egui::Key::G),
            Some(Command::Editing(EditingCommand::SetHandleMode(
                HandleMode::Offset
            )))
        );
        assert_eq!(
            shortcut(egui::Key::H),
            Some(Command::Editing(EditingCommand::SetHandleMode(
                HandleMode::Off
            )))
        );
        assert_eq!(
            shortcut(egui::Key::I),
            Some(Command::Playback(PlaybackCommand::SetRangeStartHere))
        );
        assert_eq!(
            shortcut(egui::Key::O),
            Some(Command::Playback(PlaybackCommand::SetRangeEndHere))
        );
    }

    #[test]
    fn mouse_drags_orbit_and_pan_and_the_wheel_zooms() {
        let mut rig = rig();
        rig.orbit.azimuth_degrees = 0.0;
        rig.orbit.elevation_degrees = 0.0;
        let before = rig.orbit;
        apply(&mut rig, drag_orbit(10.0, 5.0));
        assert!((rig.orbit.azimuth_degrees - (360.0 - 4.0)).abs() < 1e-4);
        assert!((rig.orbit.elevation_degrees - 2.0).abs() < 1e-4);
        // Dragging the scene right by half the view's height at 90 degrees of field of view
        // moves the centre left by the distance.
        rig.orbit = before;
        apply(&mut rig, drag_pan(50.0, 0.0, 100.0, 90.0));
        let camera = rig.camera();
        assert!((camera.target.x + camera.distance).abs() < 1e-3);
        let Some(Command::Camera(CameraCommand::Zoom(factor))) = wheel_zoom(100.0) else {
            panic!("no zoom")
        };
        assert!(factor < 1.0);
        assert_eq!(wheel_zoom(0.0), None);
    }
}

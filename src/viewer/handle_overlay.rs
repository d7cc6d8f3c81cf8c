//! The rotation handle drawn over the 3D view: its rings painted with egui, and a drag on a
//! ring turned into tweaks of the selected joint's rotation channels (one undo step per drag).

use egui::{Color32, Painter, Rect, Stroke, pos2};
use glam::Vec2;

use crate::scene::handle::{Ring, RotationHandle};
use crate::session::Command;

/// A drag on one ring, from where it started.
#[derive(Clone, Debug)]
pub struct HandleDrag {
    /// The handle as it was when the drag began (its channel values are the starting ones).
    handle: RotationHandle,
    /// The character whose joint turns.
    character: usize,
    ring: Ring,
    start_px: Vec2,
    /// For the view ring: the pointer's last angle about the joint and the turn so far.
    last_angle: Option<f32>,
    turned_radians: f32,
}

impl HandleDrag {
    /// Starts a drag at `start_px` (view pixels) if it is on one of `handle`'s rings; the
    /// commands open an undo group.
    pub fn start(
        handle: &RotationHandle,
        character: usize,
        start_px: Vec2,
        commands: &mut Vec<Command>,
    ) -> Option<HandleDrag> {
        let ring = handle.ring_at(start_px)?;
        commands.push(Command::BeginEditGroup(character));
        Some(HandleDrag {
            handle: handle.clone(),
            character,
            ring,
            start_px,
            last_angle: handle.view_angle(start_px),
            turned_radians: 0.0,
        })
    }

    /// The ring being dragged.
    pub fn ring(&self) -> Ring {
        self.ring
    }

    /// Tweaks for the pointer now at `pointer_px`.
    pub fn drag_to(&mut self, pointer_px: Vec2, commands: &mut Vec<Command>) {
        let values = match self.ring {
            Ring::View => {
                if let (Some(last), Some(now)) =
                    (self.last_angle, self.handle.view_angle(pointer_px))
                {
                    // The short way round from the last angle, so turns add up past half a turn.
                    let step = (now - last + std::f32::consts::PI)
                        .rem_euclid(std::f32::consts::TAU)
                        - std::f32::consts::PI;
                    self.turned_radians += step;
                    self.last_angle = Some(now);
                }
                self.handle
                    .turn_about_view(self.turned_radians)
                    .unwrap_or_default()
            }
            Ring::Channel(index) => {
                let radians = self
                    .handle
                    .channel_drag_radians(index, self.start_px, pointer_px);
                self.handle.turn_channel(index, radians)
            }
        };
        commands.extend(values.into_iter().map(|(channel, value)| Command::Tweak {
            character: self.character,
            channel,
            value,
        }));
    }

    /// Ends the drag: the undo group closes.
    pub fn finish(self, commands: &mut Vec<Command>) {
        commands.push(Command::EndEditGroup(self.character));
    }
}

/// The colour of a ring: the view ring light grey, channel rings by axis (x red, y green,
/// z blue), the hovered or dragged one yellow.
fn ring_color(handle: &RotationHandle, ring: Ring, lit: bool) -> Color32 {
    if lit {
        return Color32::from_rgb(255, 205, 60);
    }
    match ring {
        Ring::View => Color32::from_rgb(225, 225, 225),
        Ring::Channel(index) => match handle.channels.get(index).map(|channel| channel.axis) {
            Some(0) => Color32::from_rgb(235, 75, 75),
            Some(1) => Color32::from_rgb(95, 205, 95),
            _ => Color32::from_rgb(85, 140, 245),
        },
    }
}

/// Paints `handle` in the view `rect`, with `lit` (hovered or dragged) drawn bright. The far
/// half of each channel ring is drawn thin and faint.
pub fn paint(painter: &Painter, rect: Rect, handle: &RotationHandle, lit: Option<Ring>) {
    let to_screen = |point: Vec2| pos2(rect.left() + point.x, rect.top() + point.y);
    for outline in handle.outlines() {
        let is_lit = lit == Some(outline.ring);
        let color = ring_color(handle, outline.ring, is_lit);
        let width = if is_lit { 3.0 } else { 2.0 };
        let count = outline.points.len();
        for index in 0..count {
            let next = (index + 1) % count;
            let near = outline.towards_eye[index] && outline.towards_eye[next];
            let stroke = if near {
                Stroke::new(width, color)
            } else {
                Stroke::new(1.0, color.gamma_multiply(0.45))
            };
            painter.line_segment(
                [
                    to_screen(outline.points[index]),
                    to_screen(outline.points[next]),
                ],
                stroke,
            );
        }
    }
    if let Some(centre) = handle.centre_px() {
        painter.circle_filled(to_screen(centre), 2.5, Color32::from_rgb(255, 205, 60));
    }
}

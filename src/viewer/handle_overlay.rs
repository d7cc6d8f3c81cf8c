//! The handles drawn over the 3D view: the rotation handle's rings, the offset handle's arrows
//! and the inverse-kinematics handle's grip and chain, painted with egui; a drag on a ring
//! becomes tweaks of the selected joint's rotation channels, a drag on an arrow moves its
//! offset, a drag on the grip reaches the joint to where the pointer takes it (one undo step
//! per drag).

use egui::{Color32, Painter, Rect, Stroke, Ui, pos2};
use glam::Vec2;

use crate::edit::EditCommand;
use crate::motion::JointId;
use crate::scene::handle::{
    IK_CHAIN_SRGB, IK_GRIP_RADIUS_PX, IkHandle, OffsetHandle, Ring, RotationHandle,
};
use crate::session::EditingCommand;
use crate::session::{Command, Session};

/// The colour of axis `axis`: x red, y green, z blue.
fn axis_color(axis: usize) -> Color32 {
    match axis {
        0 => Color32::from_rgb(235, 75, 75),
        1 => Color32::from_rgb(95, 205, 95),
        _ => Color32::from_rgb(85, 140, 245),
    }
}

/// The colour of a hovered or dragged ring or arrow.
const LIT_COLOR: Color32 = Color32::from_rgb(255, 205, 60);

/// A drag on an arrow of the offset handle.
#[derive(Clone, Debug)]
pub struct OffsetDrag {
    /// The handle as it was when the drag began.
    handle: OffsetHandle,
    character: usize,
    joint: JointId,
    axis: usize,
    start_px: Vec2,
}

impl OffsetDrag {
    /// Starts a drag at `start_px` if it is on one of `handle`'s arrows; the commands open an
    /// undo group.
    pub fn start(
        handle: &OffsetHandle,
        (character, joint): (usize, JointId),
        start_px: Vec2,
        commands: &mut Vec<Command>,
    ) -> Option<OffsetDrag> {
        let axis = handle.axis_at(start_px)?;
        commands.push(EditingCommand::BeginEditGroup(character).into());
        Some(OffsetDrag {
            handle: handle.clone(),
            character,
            joint,
            axis,
            start_px,
        })
    }

    /// The arrow being dragged.
    pub fn axis(&self) -> usize {
        self.axis
    }

    /// Moves the offset for the pointer now at `pointer_px`.
    pub fn drag_to(&self, pointer_px: Vec2, commands: &mut Vec<Command>) {
        let offset = self
            .handle
            .dragged_offset(self.axis, self.start_px, pointer_px);
        if offset.is_finite() {
            commands.push(
                EditingCommand::Edit {
                    character: self.character,
                    command: EditCommand::SetOffset {
                        joint: self.joint,
                        offset,
                    },
                }
                .into(),
            );
        }
    }

    /// Ends the drag: the undo group closes.
    pub fn finish(self, commands: &mut Vec<Command>) {
        commands.push(EditingCommand::EndEditGroup(self.character).into());
    }
}

/// Paints the offset handle's arrows in the view `rect`, arrow `lit` bright.
pub fn paint_offset(painter: &Painter, rect: Rect, handle: &OffsetHandle, lit: Option<usize>) {
    let to_screen = |point: Vec2| pos2(rect.left() + point.x, rect.top() + point.y);
    for (axis, from, to) in handle.arrows() {
        let color = if lit == Some(axis) {
            LIT_COLOR
        } else {
            axis_color(axis)
        };
        let width = if lit == Some(axis) { 3.5 } else { 2.5 };
        painter.line_segment([to_screen(from), to_screen(to)], Stroke::new(width, color));
        let direction = (to - from).normalize_or_zero();
        if direction != Vec2::ZERO {
            let side = direction.perp() * 5.0;
            let base = to - direction * 12.0;
            painter.add(egui::Shape::convex_polygon(
                vec![
                    to_screen(to),
                    to_screen(base + side),
                    to_screen(base - side),
                ],
                color,
                Stroke::NONE,
            ));
        }
    }
    if let Some((_, from, _)) = handle.arrows().first() {
        painter.circle_filled(to_screen(*from), 3.0, LIT_COLOR);
    }
}

/// A drag on the inverse-kinematics handle's grip.
#[derive(Clone, Debug)]
pub struct IkDrag {
    /// The handle as it was when the drag began.
    handle: IkHandle,
    character: usize,
    joint: JointId,
    start_px: Vec2,
}

impl IkDrag {
    /// Starts a drag at `start_px` if it is on `handle`'s grip; the commands open an undo
    /// group.
    pub fn start(
        handle: &IkHandle,
        (character, joint): (usize, JointId),
        start_px: Vec2,
        commands: &mut Vec<Command>,
    ) -> Option<IkDrag> {
        if !handle.grabbed(start_px) {
            return None;
        }
        commands.push(EditingCommand::BeginEditGroup(character).into());
        Some(IkDrag {
            handle: handle.clone(),
            character,
            joint,
            start_px,
        })
    }

    /// Reaches the joint to where the pointer, now at `pointer_px`, takes it.
    pub fn drag_to(&self, pointer_px: Vec2, commands: &mut Vec<Command>) {
        if let Some(target) = self.handle.target_at(self.start_px, pointer_px) {
            commands.push(
                EditingCommand::Reach {
                    character: self.character,
                    joint: self.joint,
                    target,
                    bones: self.handle.bones(),
                }
                .into(),
            );
        }
    }

    /// Ends the drag: the undo group closes.
    pub fn finish(self, commands: &mut Vec<Command>) {
        commands.push(EditingCommand::EndEditGroup(self.character).into());
    }
}

/// Paints the inverse-kinematics handle in the view `rect`: the chain that turns as lines and
/// dots, and the grip on the dragged joint, bright when `lit`.
pub fn paint_ik(painter: &Painter, rect: Rect, handle: &IkHandle, lit: bool) {
    let to_screen = |point: Vec2| pos2(rect.left() + point.x, rect.top() + point.y);
    let chain = handle.chain_px();
    let [r, g, b] = IK_CHAIN_SRGB;
    let chain_color = Color32::from_rgba_unmultiplied(r, g, b, 200);
    for pair in chain.windows(2) {
        painter.line_segment(
            [to_screen(pair[0]), to_screen(pair[1])],
            Stroke::new(2.0, chain_color),
        );
    }
    // The joints that turn; the top one turns, the one above it does not.
    for point in chain.iter().take(chain.len().saturating_sub(1)) {
        painter.circle_filled(to_screen(*point), 4.0, chain_color);
    }
    if let Some(grip) = handle.grip_px() {
        let (width, color) = if lit {
            (3.0, LIT_COLOR)
        } else {
            (2.0, Color32::WHITE)
        };
        painter.circle_stroke(
            to_screen(grip),
            IK_GRIP_RADIUS_PX,
            Stroke::new(width, color),
        );
        painter.circle_filled(to_screen(grip), 3.0, color);
    }
}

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
        commands.push(EditingCommand::BeginEditGroup(character).into());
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
        commands.extend(values.into_iter().map(|(channel, value)| {
            Command::Editing(EditingCommand::Tweak {
                character: self.character,
                channel,
                value,
            })
        }));
    }

    /// Ends the drag: the undo group closes.
    pub fn finish(self, commands: &mut Vec<Command>) {
        commands.push(EditingCommand::EndEditGroup(self.character).into());
    }
}

/// The colour of a ring: the view ring light grey, channel rings by axis (x red, y green,
/// z blue), the hovered or dragged one yellow.
fn ring_color(handle: &RotationHandle, ring: Ring, lit: bool) -> Color32 {
    if lit {
        return LIT_COLOR;
    }
    match ring {
        Ring::View => Color32::from_rgb(225, 225, 225),
        Ring::Channel(index) => {
            axis_color(handle.channels.get(index).map_or(2, |channel| channel.axis))
        }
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
        painter.circle_filled(to_screen(centre), 2.5, LIT_COLOR);
    }
}

/// A drag on one of the handles.
#[derive(Clone, Debug)]
pub enum ActiveDrag {
    /// On a ring of the rotation handle.
    Rotation(HandleDrag),
    /// On an arrow of the offset handle.
    Offset(OffsetDrag),
    /// On the inverse-kinematics handle's grip.
    Ik(IkDrag),
}

impl ActiveDrag {
    fn drag_to(&mut self, pointer_px: Vec2, commands: &mut Vec<Command>) {
        match self {
            ActiveDrag::Rotation(drag) => drag.drag_to(pointer_px, commands),
            ActiveDrag::Offset(drag) => drag.drag_to(pointer_px, commands),
            ActiveDrag::Ik(drag) => drag.drag_to(pointer_px, commands),
        }
    }

    fn finish(self, commands: &mut Vec<Command>) {
        match self {
            ActiveDrag::Rotation(drag) => drag.finish(commands),
            ActiveDrag::Offset(drag) => drag.finish(commands),
            ActiveDrag::Ik(drag) => drag.finish(commands),
        }
    }
}

/// Draws the selected joint's handle in the view `rect` (whose `response` is the view's) and
/// turns drags on it into commands, keeping the drag in `active`. Returns whether the pointer
/// is on the handle or dragging it, so that the view neither picks nor orbits then.
pub fn interact(
    ui: &Ui,
    rect: Rect,
    response: &egui::Response,
    session: &Session,
    active: &mut Option<ActiveDrag>,
    commands: &mut Vec<Command>,
) -> bool {
    let in_view = |pointer: egui::Pos2| Vec2::new(pointer.x - rect.left(), pointer.y - rect.top());
    let size = Vec2::new(rect.width(), rect.height());
    let rotation = session.rotation_handle(size);
    let offset = session.offset_handle(size);
    let ik = session.ik_handle(size);
    if response.drag_started_by(egui::PointerButton::Primary)
        && let Some(selected) = session.draw().selected
        && let Some(origin) = ui.input(|input| input.pointer.press_origin())
    {
        let start = in_view(origin);
        *active = match (&rotation, &offset, &ik) {
            (Some(handle), _, _) => {
                HandleDrag::start(handle, selected.0, start, commands).map(ActiveDrag::Rotation)
            }
            (_, Some(handle), _) => {
                OffsetDrag::start(handle, selected, start, commands).map(ActiveDrag::Offset)
            }
            (_, _, Some(handle)) => {
                IkDrag::start(handle, selected, start, commands).map(ActiveDrag::Ik)
            }
            _ => None,
        };
    }
    let hovered = response.hover_pos().map(in_view);
    let mut lit_ring = rotation
        .as_ref()
        .zip(hovered)
        .and_then(|(handle, pointer)| handle.ring_at(pointer));
    let mut lit_axis = offset
        .as_ref()
        .zip(hovered)
        .and_then(|(handle, pointer)| handle.axis_at(pointer));
    let mut lit_grip = ik
        .as_ref()
        .zip(hovered)
        .is_some_and(|(handle, pointer)| handle.grabbed(pointer));
    let dragging = active.is_some();
    if let Some(drag) = active {
        match drag {
            ActiveDrag::Rotation(drag) => lit_ring = Some(drag.ring()),
            ActiveDrag::Offset(drag) => lit_axis = Some(drag.axis()),
            ActiveDrag::Ik(_) => lit_grip = true,
        }
        // Only while the button is down: the frame that releases it may already hold the
        // pointer's next position.
        if response.dragged()
            && let Some(pointer) = response.interact_pointer_pos()
        {
            drag.drag_to(in_view(pointer), commands);
        }
        if !response.dragged()
            && let Some(drag) = active.take()
        {
            drag.finish(commands);
        }
    }
    let painter = ui.painter_at(rect);
    if let Some(handle) = &rotation {
        paint(&painter, rect, handle, lit_ring);
    }
    if let Some(handle) = &offset {
        paint_offset(&painter, rect, handle, lit_axis);
    }
    if let Some(handle) = &ik {
        paint_ik(&painter, rect, handle, lit_grip);
    }
    let on_handle = lit_ring.is_some() || lit_axis.is_some() || lit_grip;
    if on_handle {
        ui.ctx().set_cursor_icon(egui::CursorIcon::Grab);
    }
    on_handle || dragging
}

//! The rotation handle of the selected joint: a ring about the view axis and one ring per
//! rotation channel, as outlines in the view's pixels, which ring a pointer is on, and the
//! channel values that a drag on a ring asks for.
//!
//! Pixels are the view's own, from its top-left corner, y down. A channel ring lies in the
//! plane normal to that channel's axis as the joint's earlier channels have turned it, so
//! dragging along it changes that one channel. The view ring turns the joint about the line
//! from the joint to the eye, changing all three of its rotation channels. The offset handle's
//! arrows move a joint's offset along its parent's axes.
#![forbid(unsafe_code)]

use glam::{Mat4, Quat, Vec2, Vec3};

use crate::motion::RigidTransform;
use crate::motion::rotation::{quat_from_rotation_channels, rotation_channels_from_quat};

/// Radius of the channel rings on screen, in pixels.
pub const CHANNEL_RING_RADIUS_PX: f32 = 70.0;
/// Radius of the view ring on screen, in pixels (outside the channel rings).
pub const VIEW_RING_RADIUS_PX: f32 = 88.0;
/// How near a ring the pointer must be to take it, in pixels.
pub const RING_REACH_PX: f32 = 7.0;
/// Points per ring outline.
const RING_POINTS: usize = 72;

/// How world points land in a view: its `clip_from_world` and its size in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewProjection {
    /// The view's projection and camera.
    pub clip_from_world: Mat4,
    /// The view's size in pixels.
    pub size_px: Vec2,
}

impl ViewProjection {
    /// Where a world point shows in the view, in pixels; `None` behind the eye.
    pub fn to_px(&self, world: Vec3) -> Option<Vec2> {
        let clip = self.clip_from_world * world.extend(1.0);
        if clip.w <= 1e-6 || !clip.is_finite() {
            return None;
        }
        let ndc = Vec2::new(clip.x, clip.y) / clip.w;
        Some((ndc + Vec2::ONE) * 0.5 * self.size_px)
    }

    /// Pixels per world unit at `point`, across the line of sight from `eye`.
    fn px_per_unit(&self, point: Vec3, eye: Vec3) -> Option<f32> {
        let towards_eye = (eye - point).normalize_or_zero();
        let across = towards_eye.any_orthonormal_vector();
        let step = (eye - point).length() * 0.01;
        let beside = self.to_px(point + across * step)?;
        let scale = (beside - self.to_px(point)?).length() / step;
        (scale.is_finite() && scale > 0.0).then_some(scale)
    }
}

/// The world rotation of the frame a joint's channels act in (its parent's, and the
/// display's for a root): `world_from_joint`'s rotation without the joint's own rotation
/// `channels` (`(axis, degrees)` in file order).
pub fn world_from_parent_rotation(
    world_from_joint: &RigidTransform,
    channels: &[(usize, f32)],
) -> Quat {
    (world_from_joint.rotation * quat_from_rotation_channels(channels).inverse()).normalize()
}

/// One ring of the handle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Ring {
    /// Turns the joint about the line of sight.
    View,
    /// Turns one rotation channel: the index into [`RotationHandle::channels`].
    Channel(usize),
}

/// One rotation channel of the joint, with its value now.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotationChannel {
    /// Column of the channel in a motion row.
    pub column: usize,
    /// Axis: 0 x, 1 y, 2 z.
    pub axis: usize,
    /// Value now, in degrees.
    pub degrees: f32,
}

/// A ring's outline in view pixels, closed (the last point joins the first).
#[derive(Clone, Debug, PartialEq)]
pub struct RingOutline {
    /// Which ring.
    pub ring: Ring,
    /// The outline.
    pub points: Vec<Vec2>,
    /// For each point, whether it is on the half of the ring towards the eye (channel rings;
    /// always true for the view ring).
    pub towards_eye: Vec<bool>,
}

/// The handle of one joint in one view.
#[derive(Clone, Debug, PartialEq)]
pub struct RotationHandle {
    /// The joint's rotation channels in file order.
    pub channels: Vec<RotationChannel>,
    /// Where the joint is, in world space.
    centre: Vec3,
    /// World rotation of the frame the joint's rotation channels turn in (its parent's, and
    /// the display's for a root).
    world_from_parent_rotation: Quat,
    /// Unit vector from the joint to the eye.
    towards_eye: Vec3,
    view: ViewProjection,
    /// World length that looks [`CHANNEL_RING_RADIUS_PX`] long at the joint.
    channel_ring_radius: f32,
}

impl RotationHandle {
    /// The handle of a joint posed at `world_from_joint`, whose rotation channels are
    /// `channels`, seen from `eye` through `clip_from_world` in a view `view_size_px` big.
    /// `None` when the joint has no rotation channel, or is behind the eye or off the maths.
    pub fn new(
        world_from_joint: &RigidTransform,
        channels: Vec<RotationChannel>,
        eye: Vec3,
        clip_from_world: Mat4,
        view_size_px: Vec2,
    ) -> Option<RotationHandle> {
        if channels.is_empty() || view_size_px.min_element() <= 0.0 {
            return None;
        }
        let angles: Vec<(usize, f32)> = channels
            .iter()
            .map(|channel| (channel.axis, channel.degrees))
            .collect();
        let world_from_parent_rotation = world_from_parent_rotation(world_from_joint, &angles);
        let centre = Vec3::from(world_from_joint.translation);
        let towards_eye = (eye - centre).normalize_or_zero();
        if towards_eye == Vec3::ZERO || !world_from_parent_rotation.is_finite() {
            return None;
        }
        let view = ViewProjection {
            clip_from_world,
            size_px: view_size_px,
        };
        let px_per_unit = view.px_per_unit(centre, eye)?;
        view.to_px(centre)?;
        Some(RotationHandle {
            channels,
            centre,
            world_from_parent_rotation,
            towards_eye,
            view,
            channel_ring_radius: CHANNEL_RING_RADIUS_PX / px_per_unit,
        })
    }

    /// Where a world point shows in the view, in pixels; `None` behind the eye.
    pub fn to_view_px(&self, world: Vec3) -> Option<Vec2> {
        self.view.to_px(world)
    }

    /// The joint's position in view pixels.
    pub fn centre_px(&self) -> Option<Vec2> {
        self.to_view_px(self.centre)
    }

    /// Whether the view ring is offered: it needs three rotation channels on distinct axes.
    pub fn has_view_ring(&self) -> bool {
        let mut axes: Vec<usize> = self.channels.iter().map(|channel| channel.axis).collect();
        axes.sort_unstable();
        axes == [0, 1, 2]
    }

    /// The world axis that channel `index` turns about now.
    pub fn channel_axis(&self, index: usize) -> Vec3 {
        let before = local_rotation(&self.channels[..index.min(self.channels.len())]);
        let axis = self.channels.get(index).map_or(0, |channel| channel.axis);
        (self.world_from_parent_rotation * before) * Vec3::AXES[axis]
    }

    /// Channel ring `index`'s point at `radians` around it, in world space. Increasing
    /// `radians` goes the way a positive change of the channel turns.
    fn channel_ring_point(&self, index: usize, radians: f32) -> Vec3 {
        let axis = self.channel_axis(index);
        let u = axis.any_orthonormal_vector();
        let v = axis.cross(u);
        self.centre + (u * radians.cos() + v * radians.sin()) * self.channel_ring_radius
    }

    /// Every ring's outline: the view ring first (when offered), then one per channel.
    pub fn outlines(&self) -> Vec<RingOutline> {
        let mut outlines = Vec::new();
        let angles =
            (0..RING_POINTS).map(|step| step as f32 / RING_POINTS as f32 * std::f32::consts::TAU);
        if self.has_view_ring()
            && let Some(centre) = self.centre_px()
        {
            let points: Vec<Vec2> = angles
                .clone()
                .map(|angle| centre + Vec2::new(angle.cos(), angle.sin()) * VIEW_RING_RADIUS_PX)
                .collect();
            outlines.push(RingOutline {
                ring: Ring::View,
                towards_eye: vec![true; points.len()],
                points,
            });
        }
        for index in 0..self.channels.len() {
            let world: Vec<Vec3> = angles
                .clone()
                .map(|angle| self.channel_ring_point(index, angle))
                .collect();
            let points: Option<Vec<Vec2>> =
                world.iter().map(|&point| self.to_view_px(point)).collect();
            let Some(points) = points else { continue };
            outlines.push(RingOutline {
                ring: Ring::Channel(index),
                towards_eye: world
                    .iter()
                    .map(|point| (*point - self.centre).dot(self.towards_eye) >= -1e-6)
                    .collect(),
                points,
            });
        }
        outlines
    }

    /// The ring under `pointer_px`, if one is within [`RING_REACH_PX`]; the nearest wins.
    pub fn ring_at(&self, pointer_px: Vec2) -> Option<Ring> {
        self.outlines()
            .into_iter()
            .filter_map(|outline| {
                let distance = closed_polyline_distance(&outline.points, pointer_px);
                (distance <= RING_REACH_PX).then_some((outline.ring, distance))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(ring, _)| ring)
    }

    /// The screen angle of `pointer_px` about the joint, counter-clockwise as seen, in
    /// radians; for dragging the view ring.
    pub fn view_angle(&self, pointer_px: Vec2) -> Option<f32> {
        let offset = pointer_px - self.centre_px()?;
        (offset.length() > 1.0).then(|| (-offset.y).atan2(offset.x))
    }

    /// How far (radians) a drag on channel ring `index` from `start_px` to `now_px` turns it:
    /// the drag's component along the ring where it was grabbed.
    pub fn channel_drag_radians(&self, index: usize, start_px: Vec2, now_px: Vec2) -> f32 {
        if index >= self.channels.len() {
            return 0.0;
        }
        // Where on the ring the drag began.
        let grabbed = (0..RING_POINTS)
            .map(|step| step as f32 / RING_POINTS as f32 * std::f32::consts::TAU)
            .filter_map(|angle| {
                let point = self.to_view_px(self.channel_ring_point(index, angle))?;
                Some((angle, point.distance_squared(start_px)))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(0.0, |(angle, _)| angle);
        let epsilon = 0.01;
        let (Some(before), Some(after)) = (
            self.to_view_px(self.channel_ring_point(index, grabbed - epsilon)),
            self.to_view_px(self.channel_ring_point(index, grabbed + epsilon)),
        ) else {
            return 0.0;
        };
        // Pixels per radian along the ring there; a ring seen edge-on at its ends moves
        // hardly at all, so the drag's gain is capped.
        let tangent = (after - before) / (2.0 * epsilon);
        let least = 0.3 * CHANNEL_RING_RADIUS_PX;
        (now_px - start_px).dot(tangent) / tangent.length_squared().max(least * least)
    }

    /// The channel values after turning channel `index` by `radians`.
    pub fn turn_channel(&self, index: usize, radians: f32) -> Vec<(usize, f32)> {
        self.channels
            .get(index)
            .map(|channel| vec![(channel.column, channel.degrees + radians.to_degrees())])
            .unwrap_or_default()
    }

    /// The channel values after turning the joint by `radians` about the line from it to the
    /// eye (counter-clockwise as seen); `None` without a view ring.
    pub fn turn_about_view(&self, radians: f32) -> Option<Vec<(usize, f32)>> {
        if !self.has_view_ring() {
            return None;
        }
        let turn = Quat::from_axis_angle(self.towards_eye, radians);
        let parent = self.world_from_parent_rotation;
        let new_local =
            (parent.inverse() * turn * parent * local_rotation(&self.channels)).normalize();
        let axes = [
            self.channels[0].axis,
            self.channels[1].axis,
            self.channels[2].axis,
        ];
        let near = [
            self.channels[0].degrees,
            self.channels[1].degrees,
            self.channels[2].degrees,
        ];
        let degrees = rotation_channels_from_quat(axes, new_local, near)?;
        Some(
            self.channels
                .iter()
                .zip(degrees)
                .map(|(channel, degrees)| (channel.column, degrees))
                .filter(|(_, degrees)| degrees.is_finite())
                .collect(),
        )
    }
}

/// Length of the offset handle's arrows on screen, in pixels.
pub const OFFSET_ARROW_LENGTH_PX: f32 = 80.0;

/// The offset handle of a joint: three arrows from the joint along its parent's x, y and z
/// axes; dragging one moves the joint's offset along that axis.
#[derive(Clone, Debug, PartialEq)]
pub struct OffsetHandle {
    /// The joint's offset now, in its parent's frame (file units).
    pub offset: Vec3,
    origin: Vec3,
    /// World directions of the parent frame's x, y and z axes.
    axes: [Vec3; 3],
    view: ViewProjection,
    /// World length that looks [`OFFSET_ARROW_LENGTH_PX`] long at the joint.
    arrow_length: f32,
    /// World units per file unit: the character's display scale.
    world_per_file_unit: f32,
}

impl OffsetHandle {
    /// The handle of a joint at world point `origin` whose offset `offset` is given in a frame
    /// turned `world_from_parent_rotation`, seen from `eye` through `clip_from_world` in a view
    /// `view_size_px` big. `None` when the joint is behind the eye or off the maths.
    pub fn new(
        origin: Vec3,
        offset: Vec3,
        world_from_parent_rotation: Quat,
        eye: Vec3,
        clip_from_world: Mat4,
        view_size_px: Vec2,
    ) -> Option<OffsetHandle> {
        if view_size_px.min_element() <= 0.0 || !world_from_parent_rotation.is_finite() {
            return None;
        }
        let view = ViewProjection {
            clip_from_world,
            size_px: view_size_px,
        };
        let px_per_unit = view.px_per_unit(origin, eye)?;
        view.to_px(origin)?;
        Some(OffsetHandle {
            offset,
            origin,
            axes: Vec3::AXES.map(|axis| world_from_parent_rotation * axis),
            view,
            arrow_length: OFFSET_ARROW_LENGTH_PX / px_per_unit,
            world_per_file_unit: 1.0,
        })
    }

    /// The handle of a character shown `scale` times its file's size (a positive number), so
    /// that a drag moves the offset by the file units it covers on screen.
    pub fn shown_at_scale(self, scale: f32) -> OffsetHandle {
        OffsetHandle {
            world_per_file_unit: crate::scene::placement::sane_display_scale(scale),
            ..self
        }
    }

    /// Each axis's arrow in view pixels: `(axis, from, to)`, x, y and z; an arrow whose tip is
    /// behind the eye is left out.
    pub fn arrows(&self) -> Vec<(usize, Vec2, Vec2)> {
        let Some(from) = self.view.to_px(self.origin) else {
            return Vec::new();
        };
        (0..3)
            .filter_map(|axis| {
                let to = self
                    .view
                    .to_px(self.origin + self.axes[axis] * self.arrow_length)?;
                Some((axis, from, to))
            })
            .collect()
    }

    /// The arrow under `pointer_px`, within [`RING_REACH_PX`]; the nearest wins.
    pub fn axis_at(&self, pointer_px: Vec2) -> Option<usize> {
        self.arrows()
            .into_iter()
            .filter_map(|(axis, from, to)| {
                let distance = closed_polyline_distance(&[from, to], pointer_px);
                (distance <= RING_REACH_PX).then_some((axis, distance))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(axis, _)| axis)
    }

    /// The offset after a drag on arrow `axis` from `start_px` to `now_px`: moved along that
    /// axis by the drag's component along the arrow.
    pub fn dragged_offset(&self, axis: usize, start_px: Vec2, now_px: Vec2) -> Vec3 {
        let Some((_, from, to)) = self
            .arrows()
            .into_iter()
            .find(|(arrow, _, _)| *arrow == axis)
        else {
            return self.offset;
        };
        // Pixels per file unit along the arrow; an arrow seen end-on hardly moves, so the
        // drag's gain is capped.
        let along = (to - from) / self.arrow_length;
        let least = 0.2 * OFFSET_ARROW_LENGTH_PX / self.arrow_length;
        let distance = (now_px - start_px).dot(along) / along.length_squared().max(least * least);
        let mut offset = self.offset;
        offset[axis] += distance / self.world_per_file_unit;
        offset
    }
}

/// The rotation of `channels` composed in order.
fn local_rotation(channels: &[RotationChannel]) -> Quat {
    let angles: Vec<(usize, f32)> = channels
        .iter()
        .map(|channel| (channel.axis, channel.degrees))
        .collect();
    quat_from_rotation_channels(&angles)
}

/// Distance from `point` to a closed polyline.
fn closed_polyline_distance(points: &[Vec2], point: Vec2) -> f32 {
    let mut nearest = f32::INFINITY;
    for (index, &start) in points.iter().enumerate() {
        let end = points[(index + 1) % points.len()];
        let along = end - start;
        let t = if along.length_squared() > 0.0 {
            ((point - start).dot(along) / along.length_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        nearest = nearest.min(point.distance(start + along * t));
    }
    nearest
}

/// Radius, in pixels, of the inverse-kinematics handle's grip on the dragged joint.
pub const IK_GRIP_RADIUS_PX: f32 = 11.0;
/// The colour the IK handle draws the chain that turns in (sRGB): magenta, apart from the
/// selection's yellow, the comparison's green to red and every character's colour.
pub const IK_CHAIN_SRGB: [u8; 3] = [240, 50, 230];

/// The inverse-kinematics handle of a joint: a grip on it that drags it across the view (in
/// the plane through it that faces the eye), and the chain above it that turns to follow,
/// drawn so that the joints that will move show.
#[derive(Clone, Debug, PartialEq)]
pub struct IkHandle {
    /// The chain's joints in the view's world, from the top one down to the dragged joint.
    pub chain: Vec<Vec3>,
    eye: Vec3,
    view: ViewProjection,
}

impl IkHandle {
    /// The handle of the last joint of `chain` (world points, top first) in a view drawn
    /// from `eye` with `clip_from_world`, `view_size_px` big; `None` without a joint, or when
    /// it is behind the eye.
    pub fn new(
        chain: Vec<Vec3>,
        eye: Vec3,
        clip_from_world: Mat4,
        view_size_px: Vec2,
    ) -> Option<IkHandle> {
        let handle = IkHandle {
            chain,
            eye,
            view: ViewProjection {
                clip_from_world,
                size_px: view_size_px,
            },
        };
        handle.grip_px()?;
        Some(handle)
    }

    /// The dragged joint, in the view's world.
    pub fn joint(&self) -> Vec3 {
        self.chain.last().copied().unwrap_or(Vec3::ZERO)
    }

    /// How many bones turn (the chain may be shorter than asked, near a root).
    pub fn bones(&self) -> usize {
        self.chain.len().saturating_sub(1)
    }

    /// Where the grip shows, in view pixels.
    pub fn grip_px(&self) -> Option<Vec2> {
        self.view.to_px(self.joint())
    }

    /// The chain's joints in view pixels (those in front of the eye), top first.
    pub fn chain_px(&self) -> Vec<Vec2> {
        self.chain
            .iter()
            .filter_map(|&point| self.view.to_px(point))
            .collect()
    }

    /// Whether `pointer_px` is on the grip.
    pub fn grabbed(&self, pointer_px: Vec2) -> bool {
        self.grip_px()
            .is_some_and(|grip| grip.distance(pointer_px) <= IK_GRIP_RADIUS_PX)
    }

    /// Where the joint should go for a drag from `start_px` to `pointer_px`: moved as the
    /// pointer moved, in the plane through the joint that faces the eye.
    pub fn target_at(&self, start_px: Vec2, pointer_px: Vec2) -> Option<Vec3> {
        let joint = self.joint();
        let normal = (self.eye - joint).try_normalize()?;
        let on_plane = |px: Vec2| -> Option<Vec3> {
            let ndc = px / self.view.size_px * 2.0 - Vec2::ONE;
            let ray = crate::scene::pick::Ray::through(self.eye, self.view.clip_from_world, ndc)?;
            let along = ray.direction.dot(normal);
            if along.abs() < 1e-6 {
                return None;
            }
            let distance = (joint - ray.origin).dot(normal) / along;
            (distance > 0.0).then(|| ray.origin + ray.direction * distance)
        };
        let moved = on_plane(pointer_px)? - on_plane(start_px)?;
        let target = joint + moved;
        target.is_finite().then_some(target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::camera::OrbitCamera;

    /// A joint at the origin with channels Z, X, Y, seen from +z at 4 units in a square view.
    fn handle_with(degrees: [f32; 3], parent: Quat) -> (RotationHandle, Mat4) {
        let channels: Vec<RotationChannel> = [2, 0, 1]
            .into_iter()
            .zip(degrees)
            .enumerate()
            .map(|(column, (axis, degrees))| RotationChannel {
                column: column + 3,
                axis,
                degrees,
            })
            .collect();
        let world_from_joint = RigidTransform {
            rotation: parent * local_rotation(&channels),
            translation: glam::Vec3A::ZERO,
        };
        let eye = Vec3::new(0.0, 0.0, 4.0);
        let camera = OrbitCamera {
            distance: 4.0,
            azimuth_degrees: 0.0,
            elevation_degrees: 0.0,
            ..OrbitCamera::default()
        };
        assert!(camera.eye().distance(eye) < 1e-4, "{}", camera.eye());
        let clip_from_world = camera.clip_from_world(1.0, 0.1, 100.0);
        let handle = RotationHandle::new(
            &world_from_joint,
            channels,
            eye,
            clip_from_world,
            Vec2::splat(400.0),
        )
        .expect("a handle");
        (handle, clip_from_world)
    }

    #[test]
    fn rings_are_drawn_at_their_radius_around_the_joint() {
        let (handle, _) = handle_with([0.0; 3], Quat::IDENTITY);
        let centre = handle.centre_px().expect("in view");
        assert!(centre.distance(Vec2::splat(200.0)) < 0.5, "{centre}");
        let outlines = handle.outlines();
        assert_eq!(outlines.len(), 4);
        assert_eq!(outlines[0].ring, Ring::View);
        for point in &outlines[0].points {
            assert!((point.distance(centre) - VIEW_RING_RADIUS_PX).abs() < 1e-3);
        }
        // The z ring faces the eye: a circle of the channel radius.
        let z_ring = &outlines[1];
        assert_eq!(z_ring.ring, Ring::Channel(0));
        for point in &z_ring.points {
            assert!(
                (point.distance(centre) - CHANNEL_RING_RADIUS_PX).abs() < 2.0,
                "{}",
                point.distance(centre)
            );
        }
        assert_eq!(
            handle.ring_at(centre + Vec2::new(VIEW_RING_RADIUS_PX + 2.0, 0.0)),
            Some(Ring::View)
        );
        assert_eq!(
            handle.ring_at(centre + Vec2::new(1.0, -1.0).normalize() * CHANNEL_RING_RADIUS_PX),
            Some(Ring::Channel(0))
        );
        assert_eq!(handle.ring_at(centre + Vec2::new(30.0, 20.0)), None);
    }

    #[test]
    fn dragging_a_ring_the_way_it_turns_raises_its_channel() {
        let (handle, _) = handle_with([0.0; 3], Quat::IDENTITY);
        let centre = handle.centre_px().expect("in view");
        // The z axis points at the eye: counter-clockwise as seen is a positive turn. At the
        // ring's right-hand point that is upwards on screen (y down).
        let start = centre + Vec2::new(CHANNEL_RING_RADIUS_PX, 0.0);
        let radians = handle.channel_drag_radians(0, start, start + Vec2::new(0.0, -20.0));
        assert!(
            (radians - 20.0 / CHANNEL_RING_RADIUS_PX).abs() < 0.02,
            "{radians}"
        );
        assert_eq!(handle.turn_channel(0, radians)[0].0, 3);
        assert!(handle.turn_channel(0, radians)[0].1 > 10.0);
        // Across the ring changes nothing.
        let across = handle.channel_drag_radians(0, start, start + Vec2::new(15.0, 0.0));
        assert!(across.abs() < 0.01, "{across}");
    }

    #[test]
    fn turning_about_the_view_turns_the_joint_in_the_world() {
        let parent = Quat::from_euler(glam::EulerRot::YXZ, 0.4, -0.3, 0.2);
        let (handle, _) = handle_with([10.0, -25.0, 40.0], parent);
        let before = parent * local_rotation(&handle.channels);
        let radians = 0.5;
        let values = handle.turn_about_view(radians).expect("three channels");
        assert_eq!(values.len(), 3);
        let turned: Vec<RotationChannel> = handle
            .channels
            .iter()
            .zip(&values)
            .map(|(channel, &(column, degrees))| {
                assert_eq!(channel.column, column);
                RotationChannel {
                    degrees,
                    ..*channel
                }
            })
            .collect();
        let after = parent * local_rotation(&turned);
        let expected = Quat::from_axis_angle(Vec3::Z, radians) * before;
        assert!(after.dot(expected).abs() > 0.9999, "{after} vs {expected}");
        // Counter-clockwise as seen: the pointer going from the right to the top.
        let centre = handle.centre_px().expect("in view");
        let right = handle
            .view_angle(centre + Vec2::new(50.0, 0.0))
            .expect("off centre");
        let top = handle
            .view_angle(centre + Vec2::new(0.0, -50.0))
            .expect("off centre");
        assert!((top - right - std::f32::consts::FRAC_PI_2).abs() < 1e-5);
    }

    #[test]
    fn later_channel_rings_follow_the_earlier_channels() {
        // After Z turns 90 degrees, the X channel turns about world y.
        let (handle, _) = handle_with([90.0, 0.0, 0.0], Quat::IDENTITY);
        assert!(handle.channel_axis(0).distance(Vec3::Z) < 1e-5);
        assert!(handle.channel_axis(1).distance(Vec3::Y) < 1e-5);
        assert!(handle.channel_axis(2).distance(-Vec3::X) < 1e-5);
    }

    #[test]
    fn dragging_an_offset_arrow_moves_the_offset_along_its_axis() {
        let camera = OrbitCamera {
            distance: 4.0,
            azimuth_degrees: 0.0,
            elevation_degrees: 0.0,
            ..OrbitCamera::default()
        };
        let handle = OffsetHandle::new(
            Vec3::ZERO,
            Vec3::new(1.0, 2.0, 3.0),
            Quat::IDENTITY,
            camera.eye(),
            camera.clip_from_world(1.0, 0.1, 100.0),
            Vec2::splat(400.0),
        )
        .expect("a handle");
        let arrows = handle.arrows();
        assert_eq!(arrows.len(), 3);
        let (_, from, to) = arrows[0];
        assert!((to - from).x > OFFSET_ARROW_LENGTH_PX - 1.0, "{from} {to}");
        // The y arrow points up the screen (y down).
        assert!(arrows[1].2.y < arrows[1].1.y);
        assert_eq!(handle.axis_at(from + (to - from) * 0.5), Some(0));
        assert_eq!(handle.axis_at(from + Vec2::new(30.0, 30.0)), None);
        // Dragging the x arrow its own length moves the offset one arrow length along x.
        let moved = handle.dragged_offset(0, from, to);
        assert!(
            (moved.x - (1.0 + handle.arrow_length)).abs() < 1e-3,
            "{moved}"
        );
        assert_eq!((moved.y, moved.z), (2.0, 3.0));
        // Across the y arrow changes nothing.
        let across = handle.dragged_offset(1, from, from + Vec2::new(25.0, 0.0));
        assert!((across - handle.offset).length() < 1e-4);
        // Shown twice its size, the same drag covers half as many file units.
        let arrow_length = handle.arrow_length;
        let moved = handle.shown_at_scale(2.0).dragged_offset(0, from, to);
        assert!(
            (moved.x - (1.0 + arrow_length * 0.5)).abs() < 1e-3,
            "{moved}"
        );
    }

    #[test]
    fn a_joint_with_fewer_channels_has_no_view_ring() {
        let handle = RotationHandle::new(
            &RigidTransform::IDENTITY,
            vec![RotationChannel {
                column: 0,
                axis: 1,
                degrees: 0.0,
            }],
            Vec3::new(0.0, 0.0, 4.0),
            OrbitCamera {
                distance: 4.0,
                ..OrbitCamera::default()
            }
            .clip_from_world(1.0, 0.1, 100.0),
            Vec2::splat(400.0),
        )
        .expect("a handle");
        assert!(!handle.has_view_ring());
        assert_eq!(handle.turn_about_view(0.3), None);
        assert_eq!(handle.outlines().len(), 1);
    }
}

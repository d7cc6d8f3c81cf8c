//! One box per bone: instance transforms of the unit cube, scaled to the skeleton's size so
//! that a figure in metres, centimetres or inches looks the same.

use glam::{Mat4, Quat, Vec3, Vec4};

use crate::motion::{Clip, JointId, Pose, PositionChannels, RigidTransform, Skeleton};
use crate::scene::bounds::Bounds;
use crate::scene::figure::{FigureLinks, clip_figure};

/// What [`skeleton_height`] returns, in file units, for a skeleton whose rest pose has no
/// extent (a single joint, or every offset zero).
pub const FALLBACK_HEIGHT: f32 = 1.0;

/// Bones shorter than this fraction of the height are skipped as zero-length.
pub const NEGLIGIBLE_BONE_FRACTION: f32 = 1e-5;

/// Side of the marker cube drawn at a joint that no bone shows (a lone joint, or one whose
/// bones all have zero length), as a fraction of the height.
pub const MARKER_FRACTION: f32 = 0.05;

/// One box to draw: the unit cube `[-0.5, 0.5]³` mapped onto a box around one bone.
///
/// The box's local y axis runs along the bone, from the parent joint (y = −0.5) to the child
/// (y = +0.5); local x and z span its square cross-section. Laid out as 20 `f32`s (80 bytes,
/// column-major matrix first), ready for an instance buffer.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct LimbInstance {
    /// Maps unit-cube coordinates to world space (file units).
    pub world_from_box: Mat4,
    /// Linear RGBA colour.
    pub color: Vec4,
}

/// A box from `start` to `end` along its y axis, `side` thick across (a thin line of the
/// unit cube), or `None` where the two meet or the numbers are not finite.
pub fn thin_box(start: Vec3, end: Vec3, side: f32) -> Option<Mat4> {
    let link = end - start;
    let along = link.try_normalize()?;
    let across = along.any_orthonormal_vector();
    let across_other = across.cross(along);
    let matrix = Mat4::from_cols(
        (across * side).extend(0.0),
        link.extend(0.0),
        (across_other * side).extend(0.0),
        (start + link * 0.5).extend(1.0),
    );
    matrix.is_finite().then_some(matrix)
}

/// How thick limb boxes are.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimbStyle {
    /// Cross-section side of a long bone as a fraction of the skeleton height.
    pub thickness_fraction: f32,
    /// Cross-section side of a bone at most this fraction of its length, so that short bones
    /// (fingers, toes) taper instead of becoming cubes.
    pub max_thickness_per_length: f32,
    /// Whether bones that end at an End Site are drawn.
    pub end_sites: bool,
}

impl Default for LimbStyle {
    /// 3.5 % of the height, at most 60 % of the bone length.
    fn default() -> LimbStyle {
        LimbStyle {
            thickness_fraction: 0.035,
            max_thickness_per_length: 0.6,
            end_sites: true,
        }
    }
}

/// A size measure of the skeleton in file units: the largest extent of its rest pose along
/// any axis (for a T-pose that is about the standing height or the arm span). Falls back to
/// [`FALLBACK_HEIGHT`] when the rest pose has no extent.
pub fn skeleton_height(skeleton: &Skeleton) -> f32 {
    let extent = Bounds::from_points(skeleton.rest_positions())
        .size()
        .max_element();
    if extent.is_finite() && extent > f32::MIN_POSITIVE {
        extent
    } else {
        FALLBACK_HEIGHT
    }
}

/// Appends to `out` one box per bone of `pose`: from each joint to each of its children
/// (joints and End Sites) that lies a non-negligible distance away.
///
/// A bone's box is centred on its midpoint and as long as the bone; its cross-section side is
/// `min(height * style.thickness_fraction, length * style.max_thickness_per_length)`. The
/// cross-section turns with the parent joint's world rotation, so the box twists with the
/// joint: its x axis is the parent's local axis least aligned with the bone at rest, made
/// perpendicular to the bone.
///
/// `height` is the skeleton's size in file units, usually [`skeleton_height`]; a height that
/// is not positive and finite is replaced by it. Bones shorter than
/// [`NEGLIGIBLE_BONE_FRACTION`] of the height, and joints that `pose` does not cover, give no
/// box. Every matrix appended is finite when the pose is.
pub fn limb_instances(
    skeleton: &Skeleton,
    pose: &Pose,
    height: f32,
    style: &LimbStyle,
    color: Vec4,
    out: &mut Vec<LimbInstance>,
) {
    limb_instances_coloured(
        skeleton,
        pose,
        height,
        style,
        FigureLinks::rigid(),
        &|_| color,
        out,
    );
}

/// A size measure of a character in motion, in file units: [`clip_figure`]'s height, the
/// median largest extent of the body's pose over the clip.
/// Unlike [`skeleton_height`] it ignores stray rest-pose offsets that position channels
/// replace (some exporters park the hips metres away in the hierarchy) and a ground root the
/// performer walks away from. A clip without frames falls back to [`skeleton_height`].
pub fn clip_height(clip: &Clip, position_channels: PositionChannels) -> f32 {
    clip_figure(clip, position_channels).height
}

/// [`limb_instances`] with each bone coloured by `color_of(parent joint)`, so that a selected
/// joint's bones can stand out, and without the links `links` says vary (see
/// [`limb_boxes`]).
pub fn limb_instances_coloured(
    skeleton: &Skeleton,
    pose: &Pose,
    height: f32,
    style: &LimbStyle,
    links: &FigureLinks,
    color_of: &dyn Fn(JointId) -> Vec4,
    out: &mut Vec<LimbInstance>,
) {
    for (joint, world_from_box) in limb_boxes(skeleton, pose, height, style, links) {
        out.push(LimbInstance {
            world_from_box,
            color: color_of(joint),
        });
    }
}

/// Every bone's box as `(the joint that turns it, world_from_box)`: the bone from a joint to
/// each child belongs to the joint, as its rotation moves it.
///
/// Links that `links` says vary in length are not limbs and give no box. A joint (not an End
/// Site) that no box and no varying link touches (a lone joint, such as a tracked object
/// whose End Site has a zero offset, or one whose bones all have zero length) gets a marker
/// instead: a cube of side [`MARKER_FRACTION`] of the height (at least the limb thickness)
/// centred on it and turned with it, belonging to the joint itself. Joints within half a
/// marker of their parent's marker share it, so a chain of negligible bones gets one marker
/// every half marker of its length, however many joints it has.
pub fn limb_boxes(
    skeleton: &Skeleton,
    pose: &Pose,
    height: f32,
    style: &LimbStyle,
    links: &FigureLinks,
) -> Vec<(JointId, Mat4)> {
    let mut out = Vec::new();
    let mut shown = vec![false; skeleton.joints().len()];
    let height = if height.is_finite() && height > 0.0 {
        height
    } else {
        skeleton_height(skeleton)
    };
    // `f32::max` drops a NaN, so a broken style gives flat boxes rather than NaN.
    let thickness = (height * style.thickness_fraction).max(0.0);
    let per_length = style.max_thickness_per_length.max(0.0);
    let negligible = height * NEGLIGIBLE_BONE_FRACTION;
    let transforms = &pose.world_from_joint;
    for (index, joint) in skeleton.joints().iter().enumerate() {
        let Some(parent) = joint.parent else {
            continue;
        };
        if links.is_varying(index) {
            shown[index] = true;
            shown[parent.index()] = true;
            continue;
        }
        if joint.is_end_site && !style.end_sites {
            continue;
        }
        let (Some(parent_transform), Some(child_transform)) =
            (transforms.get(parent.index()), transforms.get(index))
        else {
            continue;
        };
        let bone = BoneShape {
            start: Vec3::from(parent_transform.translation),
            end: Vec3::from(child_transform.translation),
            rest_direction: joint.offset,
        };
        if let Some(world_from_box) =
            bone.world_from_box(parent_transform, thickness, per_length, negligible)
        {
            out.push((parent, world_from_box));
            shown[index] = true;
            shown[parent.index()] = true;
        }
    }
    let marker_side = (height * MARKER_FRACTION).max(thickness);
    // Where the marker that stands for each joint is: a joint within half a marker of its
    // parent's marker shares it, so that a long chain of negligible bones gets a marker every
    // half marker of its length rather than a cube on each of its joints.
    let mut marker_at: Vec<Option<Vec3>> = vec![None; skeleton.joints().len()];
    for ((index, joint), transform) in skeleton.joints().iter().enumerate().zip(transforms) {
        if shown[index] || joint.is_end_site {
            continue;
        }
        let position = Vec3::from(transform.translation);
        let parent_marker = joint.parent.and_then(|parent| marker_at[parent.index()]);
        if let Some(shared) = parent_marker
            && shared.distance(position) < marker_side * 0.5
        {
            marker_at[index] = Some(shared);
            continue;
        }
        marker_at[index] = Some(position);
        let rotation = if transform.rotation.is_finite() {
            transform.rotation.normalize()
        } else {
            Quat::IDENTITY
        };
        let marker =
            Mat4::from_scale_rotation_translation(Vec3::splat(marker_side), rotation, position);
        if marker.is_finite() {
            out.push((JointId(index as u32), marker));
        }
    }
    out
}

/// A bone between two world positions, with its offset in the parent's space at rest.
struct BoneShape {
    start: Vec3,
    end: Vec3,
    rest_direction: Vec3,
}

impl BoneShape {
    /// The box transform, or `None` for a bone no longer than `negligible` (or not finite).
    fn world_from_box(
        &self,
        parent: &RigidTransform,
        thickness: f32,
        per_length: f32,
        negligible: f32,
    ) -> Option<Mat4> {
        let bone = self.end - self.start;
        let length = bone.length();
        if !(length.is_finite() && length > negligible && length > 0.0) {
            return None;
        }
        let along = bone / length;
        let across = cross_section_axis(parent.rotation, along, self.rest_direction);
        // Unit: `across` and `along` are perpendicular unit vectors. x × y = z keeps the box
        // right-handed.
        let across_other = across.cross(along);
        let side = thickness.min(length * per_length);
        Some(Mat4::from_cols(
            (across * side).extend(0.0),
            bone.extend(0.0),
            (across_other * side).extend(0.0),
            (self.start + bone * 0.5).extend(1.0),
        ))
    }
}

/// A unit vector perpendicular to the unit vector `along`, taken from the joint's world
/// `rotation`: the rotated local axis least aligned with `rest_direction` (the bone in the
/// joint's own space at rest, constant over the clip, so the choice never flickers between
/// frames), projected perpendicular to `along`. Falls back to the other axes, then to any
/// perpendicular, when the projection is too short to trust.
fn cross_section_axis(rotation: Quat, along: Vec3, rest_direction: Vec3) -> Vec3 {
    let rotation = if rotation.is_finite() && rotation.length_squared() > 1e-12 {
        rotation.normalize()
    } else {
        Quat::IDENTITY
    };
    let alignment = rest_direction.abs();
    let mut axes = [
        (alignment.x, Vec3::X),
        (alignment.y, Vec3::Y),
        (alignment.z, Vec3::Z),
    ];
    // Stable, and total even for NaN, so ties always resolve to x, then y, then z.
    axes.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (_, axis) in axes {
        let reference = rotation * axis;
        let perpendicular = reference - along * reference.dot(along);
        // At least sqrt(2/3) long when the bone keeps its rest direction.
        let long_enough = perpendicular.length_squared() > 0.25;
        if let Some(unit) = perpendicular.try_normalize().filter(|_| long_enough) {
            return unit;
        }
    }
    along.any_orthonormal_vector()
}

#[cfg(test)]
mod clip_height_tests {
    use super::*;
    use crate::demo::demo_clip;

    #[test]
    fn a_clip_is_as_tall_as_its_poses_not_its_stray_rest_offsets() {
        let clip = demo_clip();
        let height = clip_height(&clip, PositionChannels::Replace);
        assert!((165.0..185.0).contains(&height), "{height}");
        // Park the hips far away at rest: the position channels put them back every frame.
        let mut joints = clip.skeleton.joints().to_vec();
        joints[0].offset = Vec3::new(0.0, 0.0, -450.0);
        let skeleton = Skeleton::new(joints).expect("valid");
        let parked = Clip::new(skeleton, clip.motion.clone()).expect("fits");
        assert!((clip_height(&parked, PositionChannels::Replace) - height).abs() < 1e-3);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::demo_clip;
    use crate::motion::{Channel, ForwardKinematics, Joint, JointId, Motion, PositionChannels};

    const WHITE: Vec4 = Vec4::ONE;

    fn joint(name: &str, parent: Option<u32>, offset: Vec3, channels: Vec<Channel>) -> Joint {
        Joint {
            name: name.into(),
            parent: parent.map(JointId),
            offset,
            channels,
            is_end_site: false,
        }
    }

    fn end_site(name: &str, parent: u32, offset: Vec3) -> Joint {
        Joint {
            is_end_site: true,
            ..joint(name, Some(parent), offset, vec![])
        }
    }

    fn rotations() -> Vec<Channel> {
        vec![Channel::RotationZ, Channel::RotationX, Channel::RotationY]
    }

    /// Evaluates one row of channel values for `skeleton`.
    fn pose_of(skeleton: &Skeleton, row: &[f32]) -> Pose {
        let mut pose = Pose::default();
        ForwardKinematics::new(skeleton, PositionChannels::Replace).evaluate_row(row, &mut pose);
        pose
    }

    fn instances(skeleton: &Skeleton, pose: &Pose, height: f32) -> Vec<LimbInstance> {
        let mut out = Vec::new();
        limb_instances(
            skeleton,
            pose,
            height,
            &LimbStyle::default(),
            WHITE,
            &mut out,
        );
        out
    }

    fn unit_cube_corners() -> [Vec3; 8] {
        std::array::from_fn(|index| {
            Vec3::new(
                if index & 1 == 0 { -0.5 } else { 0.5 },
                if index & 2 == 0 { -0.5 } else { 0.5 },
                if index & 4 == 0 { -0.5 } else { 0.5 },
            )
        })
    }

    fn assert_orthogonal_box(instance: &LimbInstance) {
        let matrix = instance.world_from_box;
        assert!(matrix.is_finite(), "{matrix}");
        let (x, y, z) = (
            matrix.x_axis.truncate(),
            matrix.y_axis.truncate(),
            matrix.z_axis.truncate(),
        );
        let scale = x.length().max(y.length()).max(z.length());
        for (a, b) in [(x, y), (y, z), (z, x)] {
            assert!(a.dot(b).abs() <= 1e-5 * scale * scale, "{matrix}");
        }
        assert!(x.cross(y).dot(z) > 0.0, "left-handed box {matrix}");
    }

    #[test]
    fn a_straight_bone_spans_its_length_along_and_the_thickness_across() {
        let skeleton = Skeleton::new(vec![
            joint("Root", None, Vec3::new(1.0, 2.0, 3.0), rotations()),
            end_site("Root End", 0, Vec3::new(3.0, 4.0, 12.0)),
        ])
        .expect("valid skeleton");
        let pose = pose_of(&skeleton, &[20.0, -35.0, 70.0]);
        let boxes = instances(&skeleton, &pose, 100.0);
        assert_eq!(boxes.len(), 1);
        assert_orthogonal_box(&boxes[0]);
        let start = Vec3::from(pose.world_from_joint[0].translation);
        let end = Vec3::from(pose.world_from_joint[1].translation);
        let along = (end - start).normalize();
        assert!(((end - start).length() - 13.0).abs() < 1e-4);
        let thickness = 100.0 * LimbStyle::default().thickness_fraction;
        let corners =
            unit_cube_corners().map(|corner| boxes[0].world_from_box.transform_point3(corner));
        let distances_along: Vec<f32> = corners.iter().map(|&c| (c - start).dot(along)).collect();
        let lowest = distances_along
            .iter()
            .copied()
            .fold(f32::INFINITY, f32::min);
        let highest = distances_along
            .iter()
            .copied()
            .fold(f32::NEG_INFINITY, f32::max);
        assert!(
            lowest.abs() < 1e-4 && (highest - 13.0).abs() < 1e-4,
            "{lowest}..{highest}"
        );
        for corner in corners {
            let across = (corner - start) - along * (corner - start).dot(along);
            // Half the diagonal of a square of side `thickness`.
            let expected = thickness * std::f32::consts::FRAC_1_SQRT_2;
            assert!((across.length() - expected).abs() < 1e-4, "{across}");
        }
        let matrix = boxes[0].world_from_box;
        assert!((matrix.x_axis.truncate().length() - thickness).abs() < 1e-5);
        assert!((matrix.z_axis.truncate().length() - thickness).abs() < 1e-5);
        assert!((matrix.w_axis.truncate() - (start + end) * 0.5).length() < 1e-5);
    }

    #[test]
    fn short_bones_taper_with_their_length() {
        let skeleton = Skeleton::new(vec![
            joint("Root", None, Vec3::ZERO, vec![]),
            end_site("Root End", 0, Vec3::new(0.0, 0.0, 1.0)),
        ])
        .expect("valid skeleton");
        let boxes = instances(&skeleton, &pose_of(&skeleton, &[]), 100.0);
        let side = boxes[0].world_from_box.x_axis.truncate().length();
        assert!((side - 0.6).abs() < 1e-6, "{side}");
    }

    #[test]
    fn the_cross_section_twists_with_the_parent_joint() {
        let skeleton = Skeleton::new(vec![
            joint("Root", None, Vec3::ZERO, vec![Channel::RotationY]),
            end_site("Root End", 0, Vec3::new(0.0, 10.0, 0.0)),
        ])
        .expect("valid skeleton");
        for degrees in [0.0f32, 30.0, 90.0, 135.0, -170.0] {
            let boxes = instances(&skeleton, &pose_of(&skeleton, &[degrees]), 100.0);
            let across = boxes[0].world_from_box.x_axis.truncate().normalize();
            let expected = Quat::from_rotation_y(degrees.to_radians()) * Vec3::X;
            assert!((across - expected).length() < 1e-5, "{degrees}°: {across}");
        }
    }

    #[test]
    fn bones_along_the_joint_axes_and_zero_length_bones_give_no_nan() {
        let skeleton = Skeleton::new(vec![
            joint("Hips", None, Vec3::ZERO, rotations()),
            // Zero-length bone from Hips: skipped.
            joint("Same", Some(0), Vec3::ZERO, rotations()),
            end_site("Along X", 1, Vec3::new(5.0, 0.0, 0.0)),
            joint("Along Y", Some(0), Vec3::new(0.0, 5.0, 0.0), rotations()),
            end_site("Along -Z", 3, Vec3::new(0.0, 0.0, -5.0)),
            joint("Diagonal", Some(0), Vec3::new(3.0, 3.0, 3.0), rotations()),
            end_site("Tiny", 5, Vec3::new(1e-9, 0.0, 0.0)),
        ])
        .expect("valid skeleton");
        let channel_count = skeleton.channel_count();
        for angles in [
            [0.0, 0.0, 0.0],
            [90.0, 90.0, 90.0],
            [180.0, -90.0, 45.0],
            [0.0, 180.0, 0.0],
        ] {
            let row: Vec<f32> = angles.iter().copied().cycle().take(channel_count).collect();
            let pose = pose_of(&skeleton, &row);
            let boxes = instances(&skeleton, &pose, 10.0);
            // Hips→Same and Diagonal→Tiny are negligible; the other four are drawn.
            assert_eq!(boxes.len(), 4, "{angles:?}");
            for instance in &boxes {
                assert_orthogonal_box(instance);
            }
        }
        // A pose that covers fewer joints than the skeleton draws what it can: the bone
        // Same→Along X, and a marker for Hips, whose only bone it covers has zero length.
        let mut pose = pose_of(&skeleton, &vec![0.0; channel_count]);
        pose.world_from_joint.truncate(3);
        assert_eq!(instances(&skeleton, &pose, 10.0).len(), 2);
        // A bad height is replaced by the skeleton's own.
        let pose = pose_of(&skeleton, &vec![0.0; channel_count]);
        for height in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            let boxes = instances(&skeleton, &pose, height);
            assert!(
                boxes.iter().all(|b| b.world_from_box.is_finite()),
                "{height}"
            );
        }
    }

    #[test]
    fn a_long_chain_of_negligible_bones_gets_a_marker_every_half_marker_not_one_per_joint() {
        let depth = 20_000;
        let mut joints = vec![joint("J0", None, Vec3::ZERO, rotations())];
        for level in 1..depth {
            joints.push(joint(
                &format!("J{level}"),
                Some(level as u32 - 1),
                Vec3::new(0.0, 0.0001, 0.0),
                rotations(),
            ));
        }
        let skeleton = Skeleton::new(joints).expect("valid chain");
        let pose = pose_of(&skeleton, &vec![0.0; 3 * depth]);
        // Two units long in a figure 20 units tall: every bone is negligible, and a marker is
        // a unit.
        let boxes = limb_boxes(
            &skeleton,
            &pose,
            20.0,
            &LimbStyle::default(),
            FigureLinks::rigid(),
        );
        assert!(
            (4..=6).contains(&boxes.len()),
            "{} markers for a chain two markers long",
            boxes.len()
        );
        let top = boxes.iter().map(|(_, m)| m.w_axis.y).fold(0.0, f32::max);
        assert!(top > 1.5, "the markers reach the chain's top: {top}");
    }

    #[test]
    fn a_lone_joint_with_a_zero_end_site_gets_a_marker_cube() {
        let skeleton = Skeleton::new(vec![
            joint("Cup", None, Vec3::new(1.0, 2.0, 3.0), rotations()),
            end_site("Cup End", 0, Vec3::ZERO),
        ])
        .expect("valid skeleton");
        let pose = pose_of(&skeleton, &[0.0, 90.0, 0.0]);
        let boxes = limb_boxes(
            &skeleton,
            &pose,
            40.0,
            &LimbStyle::default(),
            FigureLinks::rigid(),
        );
        assert_eq!(boxes.len(), 1);
        let (joint, marker) = boxes[0];
        assert_eq!(joint, JointId(0));
        let side = 40.0 * MARKER_FRACTION;
        assert!((marker.w_axis.truncate() - Vec3::new(1.0, 2.0, 3.0)).length() < 1e-5);
        for axis in [marker.x_axis, marker.y_axis, marker.z_axis] {
            assert!((axis.truncate().length() - side).abs() < 1e-4, "{marker}");
        }
        // Turned with the joint: 90° about x takes the cube's y axis to z.
        assert!(
            marker.y_axis.truncate().normalize().dot(Vec3::Z) > 0.999,
            "{marker}"
        );
        // A joint that a bone shows gets none.
        let demo = demo_clip();
        let pose = pose_of(&demo.skeleton, demo.motion.frame(0));
        let height = skeleton_height(&demo.skeleton);
        assert_eq!(
            instances(&demo.skeleton, &pose, height).len(),
            demo.skeleton.joints().len() - 1
        );
    }

    #[test]
    fn a_varying_link_gives_no_box_and_no_marker() {
        let skeleton = Skeleton::new(vec![
            joint("Ground", None, Vec3::ZERO, vec![]),
            joint(
                "Hips",
                Some(0),
                Vec3::new(0.0, 90.0, 0.0),
                vec![Channel::PositionX, Channel::PositionY, Channel::PositionZ],
            ),
            end_site("Hips End", 1, Vec3::new(0.0, -90.0, 0.0)),
        ])
        .expect("valid skeleton");
        let values: Vec<f32> = (0..20)
            .flat_map(|frame| [frame as f32 * 20.0, 90.0, 0.0])
            .collect();
        let clip =
            Clip::new(skeleton.clone(), Motion::new(0.1, 3, values).expect("rows")).expect("fits");
        let figure = crate::scene::figure::clip_figure(&clip, PositionChannels::Replace);
        assert!(figure.links.is_varying(1));
        let pose = pose_of(&skeleton, clip.motion.frame(10));
        let boxes = limb_boxes(
            &skeleton,
            &pose,
            figure.height,
            &LimbStyle::default(),
            &figure.links,
        );
        // Only Hips→Hips End: no box from the ground to the hips, nor a marker at the ground.
        assert_eq!(boxes.len(), 1);
        assert_eq!(boxes[0].0, JointId(1));
        let rigid = limb_boxes(
            &skeleton,
            &pose,
            figure.height,
            &LimbStyle::default(),
            FigureLinks::rigid(),
        );
        assert_eq!(rigid.len(), 2);
    }

    #[test]
    fn skeleton_height_is_the_largest_rest_extent_or_a_positive_fallback() {
        let skeleton = demo_clip().skeleton;
        let height = skeleton_height(&skeleton);
        assert!((170.0..=185.0).contains(&height), "{height}");
        let point = Skeleton::new(vec![joint("Root", None, Vec3::new(4.0, 5.0, 6.0), vec![])])
            .expect("valid skeleton");
        assert_eq!(skeleton_height(&point), FALLBACK_HEIGHT);
        let lying = Skeleton::new(vec![
            joint("Root", None, Vec3::ZERO, vec![]),
            end_site("Root End", 0, Vec3::new(0.0, 0.5, -40.0)),
        ])
        .expect("valid skeleton");
        assert_eq!(skeleton_height(&lying), 40.0);
    }

    /// The demo clip with every length multiplied by `scale`.
    fn scaled_demo(scale: f32) -> crate::motion::Clip {
        let clip = demo_clip();
        let joints = clip
            .skeleton
            .joints()
            .iter()
            .map(|joint| Joint {
                offset: joint.offset * scale,
                ..joint.clone()
            })
            .collect();
        let skeleton = Skeleton::new(joints).expect("same structure");
        let mut motion = clip.motion.clone();
        for frame in 0..motion.frame_count() {
            let row = motion.frame_mut(frame);
            for id in skeleton.ids() {
                let first = skeleton.first_channel(id);
                for (position, channel) in skeleton.joint(id).channels.iter().enumerate() {
                    if !channel.is_rotation() {
                        row[first + position] *= scale;
                    }
                }
            }
        }
        let motion = Motion::new(
            motion.frame_time_secs(),
            motion.channel_count(),
            motion.values().to_vec(),
        )
        .expect("finite values");
        crate::motion::Clip::new(skeleton, motion).expect("same channels")
    }

    /// The box transform with every length divided by `height`.
    fn relative_to(world_from_box: Mat4, height: f32) -> Mat4 {
        Mat4::from_scale(Vec3::splat(1.0 / height)) * world_from_box
    }

    #[test]
    fn metres_and_centimetres_give_the_same_proportions() {
        let centimetres = demo_clip();
        let metres = scaled_demo(0.01);
        let cm_height = skeleton_height(&centimetres.skeleton);
        let m_height = skeleton_height(&metres.skeleton);
        assert!((cm_height / m_height - 100.0).abs() < 1e-3);
        let mut cm_kinematics =
            ForwardKinematics::new(&centimetres.skeleton, PositionChannels::Replace);
        let mut m_kinematics = ForwardKinematics::new(&metres.skeleton, PositionChannels::Replace);
        let (mut cm_pose, mut m_pose) = (Pose::default(), Pose::default());
        for frame in [0, 17, 200] {
            cm_kinematics.evaluate_frame(&centimetres.motion, frame, &mut cm_pose);
            m_kinematics.evaluate_frame(&metres.motion, frame, &mut m_pose);
            let cm_boxes = instances(&centimetres.skeleton, &cm_pose, cm_height);
            let m_boxes = instances(&metres.skeleton, &m_pose, m_height);
            assert_eq!(cm_boxes.len(), m_boxes.len());
            assert_eq!(cm_boxes.len(), centimetres.skeleton.joints().len() - 1);
            for (cm, m) in cm_boxes.iter().zip(&m_boxes) {
                let cm_relative = relative_to(cm.world_from_box, cm_height);
                let m_relative = relative_to(m.world_from_box, m_height);
                assert!(
                    cm_relative.abs_diff_eq(m_relative, 1e-4),
                    "frame {frame}: {cm_relative} != {m_relative}"
                );
                assert_orthogonal_box(cm);
            }
        }
    }

    #[test]
    fn an_instance_is_twenty_packed_floats() {
        assert_eq!(std::mem::size_of::<LimbInstance>(), 80);
    }
}

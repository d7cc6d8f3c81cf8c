//! Inverse kinematics: turning the joints of a chain so that its end joint reaches a point in
//! the world, written back as each joint's own rotation channels in its own order. Two bones
//! (a thigh and shin, an upper arm and forearm) are solved exactly, the middle joint bending in
//! the plane the limb already bends in or towards a pole; other chains by FABRIK with a fixed
//! iteration budget. Pure maths over a pose: the document turns the result into keys.
#![forbid(unsafe_code)]

use glam::{Quat, Vec3};
use smallvec::SmallVec;

use crate::motion::rotation::{
    quat_from_rotation_channels, rotation_channels_from_quat, whole_turns,
};
use crate::motion::{JointId, Pose, Skeleton};

/// Iterations FABRIK runs at most for a chain that is not two bones.
pub const FABRIK_ITERATIONS: usize = 64;

/// The longest chain solved, in bones.
pub const MAX_CHAIN_BONES: usize = 256;

/// The share of a limb's full reach a target is held inside of, so that the middle joint
/// never locks straight and a target crossing the limit moves the limb smoothly.
const REACH_MARGIN: f32 = 1e-5;

/// What the end joint's orientation does while the chain turns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EndOrientation {
    /// It keeps its world orientation (a planted foot stays flat).
    #[default]
    Keep,
    /// It turns with the joint above it.
    Follow,
}

/// A chain and the point its end should reach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkGoal {
    /// The joint that should reach the target (a foot, a hand, a chain's tip).
    pub end: JointId,
    /// How many bones above `end` turn: 2 for a limb (the thigh and the shin above a foot).
    pub bones: usize,
    /// Where `end` should be, in the pose's world.
    pub target: Vec3,
    /// For two bones: a point the middle joint bends towards, overriding the limb's own bend.
    pub pole: Option<Vec3>,
    /// What the end joint's own orientation does.
    pub end_orientation: EndOrientation,
}

/// Why a goal cannot be solved.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The end joint is not in the skeleton or the pose.
    #[error("joint {0} is not in the skeleton")]
    NoSuchJoint(usize),
    /// A chain needs at least one bone, and at most [`MAX_CHAIN_BONES`].
    #[error("a chain has 1 to {MAX_CHAIN_BONES} bones, not {0}")]
    BadLength(usize),
    /// The end joint has fewer joints above it than the chain needs.
    #[error("a chain of {bones} bones needs {bones} joints above the end joint; it has {above}")]
    ChainTooLong {
        /// Bones asked for.
        bones: usize,
        /// Joints above the end joint.
        above: usize,
    },
    /// The target or the pole is not a finite point.
    #[error("the target is not a finite point")]
    NotFinite,
    /// The chain's joints are not at finite places in the pose (a file's numbers too large
    /// to compose).
    #[error("the chain's pose is out of range: its joints are not at finite places")]
    PoseNotFinite,
}

/// A solved goal: the rotation channels to set, and where the end joint then is.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolution {
    /// `(channel column, degrees)` for every rotation channel of the chain (and of the end
    /// joint), each the angle nearest its value now.
    pub values: Vec<(usize, f32)>,
    /// Where the end joint is with those values.
    pub end_position: Vec3,
    /// The chain's length: its bones end to end, in the pose's units.
    pub chain_length: f32,
}

impl IkSolution {
    /// How far the end joint stays from `target`.
    pub fn miss(&self, target: Vec3) -> f32 {
        self.end_position.distance(target)
    }
}

/// One joint of the chain: where it is, how it is turned, and its rotation channels.
struct ChainJoint {
    position: Vec3,
    rotation: Quat,
    /// `(axis, column, degrees now)` in the file's order: the first `channel_count` (a joint
    /// lists each channel once, so three at most).
    channels: [(usize, usize, f32); 3],
    channel_count: usize,
}

impl ChainJoint {
    /// The joint's rotation channels, `(axis, column, degrees now)` in the file's order.
    fn channels(&self) -> &[(usize, usize, f32)] {
        &self.channels[..self.channel_count]
    }
}

/// Solves `goal` on `pose`, the forward kinematics of `row` (channel values, as a motion row)
/// for `skeleton`. The joints above the chain and everything outside it stay as they are.
pub fn solve(
    skeleton: &Skeleton,
    pose: &Pose,
    row: &[f32],
    goal: &IkGoal,
) -> Result<IkSolution, IkError> {
    let joints = skeleton.joints();
    let end = goal.end.index();
    if end >= joints.len() || end >= pose.world_from_joint.len() {
        return Err(IkError::NoSuchJoint(end));
    }
    if goal.bones == 0 || goal.bones > MAX_CHAIN_BONES {
        return Err(IkError::BadLength(goal.bones));
    }
    if !goal.target.is_finite() || goal.pole.is_some_and(|pole| !pole.is_finite()) {
        return Err(IkError::NotFinite);
    }
    // The chain from its top joint down to the end, found by walking up the parents (a limb's
    // on the stack: a clean-up solves one for every frame of a contact).
    let mut ids: SmallVec<[JointId; 3]> = skeleton.chain_from(goal.end, goal.bones).collect();
    if ids.len() != goal.bones + 1 {
        return Err(IkError::ChainTooLong {
            bones: goal.bones,
            above: ids.len() - 1,
        });
    }
    ids.reverse();
    let chain: SmallVec<[ChainJoint; 3]> = ids
        .iter()
        .map(|&id| {
            let world = &pose.world_from_joint[id.index()];
            let mut channels = [(0, 0, 0.0); 3];
            let mut channel_count = 0;
            for (slot, (column, axis)) in channels.iter_mut().zip(skeleton.rotation_channels(id)) {
                *slot = (axis, column, row.get(column).copied().unwrap_or(0.0));
                channel_count += 1;
            }
            ChainJoint {
                position: world.translation.into(),
                rotation: world.rotation,
                channels,
                channel_count,
            }
        })
        .collect();
    // A pose out of range (offsets or positions overflowing) has nothing to solve.
    if chain
        .iter()
        .any(|joint| !joint.position.is_finite() || !joint.rotation.is_finite())
    {
        return Err(IkError::PoseNotFinite);
    }
    let parent_rotation = joints[ids[0].index()]
        .parent
        .and_then(|parent| pose.world_from_joint.get(parent.index()))
        .map_or(Quat::IDENTITY, |world| world.rotation);

    // World turns: `turns[i]` takes joint i's world rotation to its new one.
    let bones = goal.bones;
    let mut turns: SmallVec<[Quat; 3]> = if bones == 2 {
        two_bone_turns(&chain, goal.target, goal.pole)
    } else {
        SmallVec::from_vec(fabrik_turns(&chain, goal.target))
    };
    turns.push(match goal.end_orientation {
        EndOrientation::Keep => Quat::IDENTITY,
        EndOrientation::Follow => turns[bones - 1],
    });

    // Each joint's new local rotation in its own channels, from the top down; the positions
    // follow the channels as written, so the end position is what the file will show.
    let mut values = Vec::with_capacity(3 * chain.len());
    let mut parent_world = parent_rotation;
    let mut position = chain[0].position;
    for (index, joint) in chain.iter().enumerate() {
        if index > 0 {
            let above = &chain[index - 1];
            let local_translation = above.rotation.inverse() * (joint.position - above.position);
            position += parent_world * local_translation;
        }
        let wanted_local = (parent_world.inverse() * turns[index] * joint.rotation).normalize();
        let degrees = nearest_channels(joint.channels(), wanted_local);
        let mut written = [(0, 0.0); 3];
        for (slot, (&(axis, _, _), &angle)) in written
            .iter_mut()
            .zip(joint.channels().iter().zip(&degrees))
        {
            *slot = (axis, angle);
        }
        values.extend(
            joint
                .channels()
                .iter()
                .zip(&degrees)
                .map(|(&(_, column, _), &angle)| (column, angle)),
        );
        // Three channels give the wanted rotation itself; fewer give what their axes allow.
        let local = if joint.channel_count == 3 {
            wanted_local
        } else {
            quat_from_rotation_channels(&written[..joint.channel_count])
        };
        parent_world = (parent_world * local).normalize();
    }
    let chain_length = chain
        .windows(2)
        .map(|pair| pair[1].position.distance(pair[0].position))
        .sum();
    Ok(IkSolution {
        values,
        end_position: position,
        chain_length,
    })
}

/// The bones a chain of up to `bones` above `end` turns: as many as asked and as the skeleton
/// has above `end`, stopping at the joint below a root unless `include_root`, so that a knee's
/// two bones turn its thigh and leave the hips (and with them the whole body) alone. 0 for a
/// root, and for a joint right below one without `include_root`: such a chain turns nothing.
pub fn chain_bones(skeleton: &Skeleton, end: JointId, bones: usize, include_root: bool) -> usize {
    skeleton
        .ancestors(end)
        .take(bones)
        .take_while(|&above| include_root || skeleton.joint(above).parent.is_some())
        .count()
}

/// The share of a chain's reach over which [`soften_reach`] eases a target in.
pub const SOFT_REACH_SHARE: f32 = 0.01;

/// `target` brought in so that the chain of `bones` above `end` (posed by `pose`) never
/// straightens with a snap: within [`SOFT_REACH_SHARE`] of its full reach, the distance from
/// the chain's top approaches the reach smoothly instead of hitting it (a target further
/// away still points the chain at it). Foot clean-up uses it, so that a knee nearing full
/// extension unbends gradually; the IK handle and pins, which hold exactly, do not. `target` as it is when the chain is not in the pose.
pub fn soften_reach(
    pose: &Pose,
    skeleton: &Skeleton,
    end: JointId,
    bones: usize,
    target: Vec3,
) -> Vec3 {
    let position = |joint: JointId| -> Option<Vec3> {
        pose.world_from_joint
            .get(joint.index())
            .map(|transform| transform.translation.into())
    };
    let mut reach = 0.0;
    let mut below = end;
    let mut top = None;
    for joint in skeleton.ancestors(end).take(bones) {
        let (Some(from), Some(to)) = (position(joint), position(below)) else {
            return target;
        };
        reach += from.distance(to);
        below = joint;
        top = Some(from);
    }
    let Some(top) = top else {
        return target;
    };
    let soft_from = reach * (1.0 - SOFT_REACH_SHARE);
    let soft_zone = reach - soft_from;
    let distance = target.distance(top);
    if distance <= soft_from || soft_zone <= 0.0 {
        return target;
    }
    let eased = soft_from + soft_zone * (1.0 - (-(distance - soft_from) / soft_zone).exp());
    top + (target - top) * (eased / distance)
}

/// The sine of the bend below which a two-bone limb counts as straight (about 0.06 degrees).
const STRAIGHT_SINE: f32 = 1e-3;

/// The analytic two-bone solution: world turns of the top and middle joints (three joints:
/// top `a`, middle `b`, end `c`).
fn two_bone_turns(chain: &[ChainJoint], target: Vec3, pole: Option<Vec3>) -> SmallVec<[Quat; 3]> {
    let (a, b, c) = (chain[0].position, chain[1].position, chain[2].position);
    let upper = b.distance(a);
    let lower = c.distance(b);
    if upper <= f32::EPSILON || lower <= f32::EPSILON {
        return SmallVec::from_vec(fabrik_turns(chain, target));
    }
    let reach = upper + lower;
    let shortest = (upper - lower).abs();
    // Inside the margins; a bone far shorter than the other leaves no room between them,
    // and then the limb takes the middle of what it can span.
    let (nearest, furthest) = (
        shortest + reach * REACH_MARGIN,
        reach * (1.0 - REACH_MARGIN),
    );
    let to_target = if nearest <= furthest {
        (target - a).length().clamp(nearest, furthest)
    } else {
        0.5 * (shortest + reach)
    };
    let (ac, ab) = (c - a, b - a);
    // The plane the limb bends in now. A limb bent less than this (rounding in the world
    // positions would give its plane any direction) counts as straight: it bends towards the
    // pole, or about its middle joint's x axis the way knees and elbows flex in every
    // exporter's rest pose (a positive turn about x).
    let bent = ac.cross(ab);
    let straight = bent.length() <= STRAIGHT_SINE * ac.length() * ab.length();
    let bend_axis = (!straight)
        .then(|| bent.try_normalize())
        .flatten()
        .or_else(|| ac.cross(pole? - a).try_normalize())
        .or_else(|| perpendicular_part(-(chain[1].rotation * Vec3::X), ac))
        .unwrap_or_else(|| ac.any_orthonormal_vector());
    let angle_at_a_now = angle_between(ac, ab);
    let angle_at_b_now = angle_between(a - b, c - b);
    let angle_at_a = law_of_cosines(upper, to_target, lower);
    let angle_at_b = law_of_cosines(upper, lower, to_target);
    let open_a = Quat::from_axis_angle(bend_axis, angle_at_a - angle_at_a_now);
    let open_b = Quat::from_axis_angle(bend_axis, angle_at_b - angle_at_b_now);
    // Then swing the opened limb so that its end points at the target.
    let end_after_opening = open_a * (b - a) + open_a * open_b * (c - b);
    let aim = match (
        end_after_opening.try_normalize(),
        (target - a).try_normalize(),
    ) {
        (Some(from), Some(to)) => Quat::from_rotation_arc(from, to),
        _ => Quat::IDENTITY,
    };
    let mut top = aim * open_a;
    if let Some(pole) = pole {
        // Twist about the line to the target so that the middle joint faces the pole.
        if let Some(line) = (top * open_b * (c - b) + top * (b - a)).try_normalize()
            && let (Some(middle), Some(towards)) = (
                perpendicular_part(top * (b - a), line),
                perpendicular_part(pole - a, line),
            )
        {
            top = Quat::from_rotation_arc(middle, towards) * top;
        }
    }
    smallvec::smallvec![top.normalize(), (top * open_b).normalize()]
}

/// FABRIK over the chain's joints: world turns of every joint but the end, so that each bone
/// points where FABRIK put it.
fn fabrik_turns(chain: &[ChainJoint], target: Vec3) -> Vec<Quat> {
    let start: Vec<Vec3> = chain.iter().map(|joint| joint.position).collect();
    let lengths: Vec<f32> = start
        .windows(2)
        .map(|pair| pair[1].distance(pair[0]))
        .collect();
    let reach: f32 = lengths.iter().sum();
    let root = start[0];
    let mut points = start.clone();
    let tolerance = reach.max(f32::MIN_POSITIVE) * 1e-6;
    if (target - root).length() >= reach {
        // Out of reach: the chain straightens towards the target.
        let direction = (target - root).try_normalize().unwrap_or(Vec3::Y);
        for index in 1..points.len() {
            points[index] = points[index - 1] + direction * lengths[index - 1];
        }
    } else {
        for _ in 0..FABRIK_ITERATIONS {
            let last = points.len() - 1;
            points[last] = target;
            for index in (0..last).rev() {
                points[index] = towards(points[index + 1], points[index], lengths[index]);
            }
            points[0] = root;
            for index in 0..last {
                points[index + 1] = towards(points[index], points[index + 1], lengths[index]);
            }
            if points[last].distance(target) <= tolerance {
                break;
            }
        }
    }
    // Top down: each bone's turn is on top of the turns of the bones above it.
    let mut turns = Vec::with_capacity(lengths.len());
    let mut turn = Quat::IDENTITY;
    for index in 0..lengths.len() {
        let now = turn * (start[index + 1] - start[index]);
        let wanted = points[index + 1] - points[index];
        if let (Some(from), Some(to)) = (now.try_normalize(), wanted.try_normalize()) {
            turn = (Quat::from_rotation_arc(from, to) * turn).normalize();
        }
        turns.push(turn);
    }
    turns
}

/// The point `length` from `anchor` on the way to `point` (or straight up when they meet).
fn towards(anchor: Vec3, point: Vec3, length: f32) -> Vec3 {
    anchor + (point - anchor).try_normalize().unwrap_or(Vec3::Y) * length
}

/// The angle between two vectors, in radians (0 when one is zero).
fn angle_between(a: Vec3, b: Vec3) -> f32 {
    match (a.try_normalize(), b.try_normalize()) {
        (Some(a), Some(b)) => a.dot(b).clamp(-1.0, 1.0).acos(),
        _ => 0.0,
    }
}

/// The angle between sides `a` and `b` of a triangle whose third side is `c`.
fn law_of_cosines(a: f32, b: f32, c: f32) -> f32 {
    ((a * a + b * b - c * c) / (2.0 * a * b))
        .clamp(-1.0, 1.0)
        .acos()
}

/// The unit part of `vector` perpendicular to the unit `axis`, if it has one.
fn perpendicular_part(vector: Vec3, axis: Vec3) -> Option<Vec3> {
    let axis = axis.try_normalize()?;
    (vector - axis * vector.dot(axis)).try_normalize()
}

/// Angles for `channels` (`(axis, column, degrees now)` in the file's order, at most three:
/// a joint lists each channel once) whose rotation is `local`, or as near it as the axes
/// allow, each nearest its value now: three axes take either of the two angle sets that give
/// the rotation (whichever is nearer), two take the first two angles of the three-axis split,
/// one takes the twist about its axis. The first `channels.len()` angles are the answer.
fn nearest_channels(channels: &[(usize, usize, f32)], local: Quat) -> [f32; 3] {
    let mut now = [0.0f32; 3];
    for (slot, &(_, _, degrees)) in now.iter_mut().zip(channels) {
        *slot = degrees;
    }
    let count = channels.len().min(3);
    let finite_or_now = |angles: [f32; 3]| {
        if angles[..count].iter().all(|angle| angle.is_finite()) {
            angles
        } else {
            now
        }
    };
    match channels {
        [] => now,
        [(axis, _, degrees)] => {
            let components = [local.x, local.y, local.z];
            let twist = 2.0 * components[*axis].atan2(local.w).to_degrees();
            finite_or_now([*degrees + wrap_degrees(twist - *degrees), 0.0, 0.0])
        }
        [(first, _, first_now), (second, _, second_now)] => {
            let third = 3 - first - second;
            let near = [*first_now, *second_now, 0.0];
            let angles = rotation_channels_from_quat([*first, *second, third], local, near)
                .map_or(now, |angles| [angles[0], angles[1], 0.0]);
            finite_or_now(angles)
        }
        [(a, _, a_now), (b, _, b_now), (c, _, c_now), ..] => {
            let near = [*a_now, *b_now, *c_now];
            let Some(one) = rotation_channels_from_quat([*a, *b, *c], local, near) else {
                return now;
            };
            // The other angle set of the same rotation: (a + 180, 180 - b, c + 180) for
            // Tait-Bryan orders, brought near the values now.
            let other = [one[0] + 180.0, 180.0 - one[1], one[2] + 180.0];
            let mut other_near = [0.0f32; 3];
            for ((slot, &angle), near) in other_near.iter_mut().zip(&other).zip(near) {
                *slot = near + wrap_degrees(angle - near);
            }
            let distance = |angles: &[f32; 3]| -> f32 {
                angles
                    .iter()
                    .zip(near)
                    .map(|(angle, near)| (angle - near).powi(2))
                    .sum()
            };
            let best = if distance(&other_near) < distance(&one) {
                other_near
            } else {
                one
            };
            finite_or_now(best)
        }
    }
}

/// `degrees` brought into -180..=180.
fn wrap_degrees(degrees: f32) -> f32 {
    degrees - whole_turns(degrees) * 360.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{Channel, ForwardKinematics, Joint, PositionChannels};
    use proptest::prelude::*;

    const ORDERS: [[Channel; 3]; 6] = [
        [Channel::RotationX, Channel::RotationY, Channel::RotationZ],
        [Channel::RotationX, Channel::RotationZ, Channel::RotationY],
        [Channel::RotationY, Channel::RotationX, Channel::RotationZ],
        [Channel::RotationY, Channel::RotationZ, Channel::RotationX],
        [Channel::RotationZ, Channel::RotationX, Channel::RotationY],
        [Channel::RotationZ, Channel::RotationY, Channel::RotationX],
    ];

    #[test]
    fn a_chain_stops_below_the_root_unless_the_root_is_included() {
        // Root, J1 (a thigh), J2 (a knee), J3 (a foot).
        let offsets = [Vec3::new(0.0, -1.0, 0.0); 3];
        let skeleton = chain(&offsets, &[ORDERS[0].to_vec()]);
        let [root, thigh, knee, foot] = [0, 1, 2, 3].map(JointId);
        // A knee's two bones would reach the root: without it, only the thigh turns.
        assert_eq!(chain_bones(&skeleton, knee, 2, false), 1);
        assert_eq!(chain_bones(&skeleton, knee, 2, true), 2);
        // A foot's two bones end below the root either way.
        assert_eq!(chain_bones(&skeleton, foot, 2, false), 2);
        assert_eq!(chain_bones(&skeleton, foot, 2, true), 2);
        assert_eq!(chain_bones(&skeleton, foot, 9, false), 2);
        assert_eq!(chain_bones(&skeleton, foot, 9, true), 3);
        // Right below the root there is nothing to turn but the root.
        assert_eq!(chain_bones(&skeleton, thigh, 2, false), 0);
        assert_eq!(chain_bones(&skeleton, thigh, 2, true), 1);
        assert_eq!(chain_bones(&skeleton, root, 2, true), 0);
        assert_eq!(chain_bones(&skeleton, JointId(40), 2, true), 0);
    }

    /// A chain hanging down from a root with positions: each joint below offset by `bones`,
    /// each with the rotation channels `orders[i]`, the last one a foot.
    fn chain(bones: &[Vec3], orders: &[Vec<Channel>]) -> Skeleton {
        let mut joints = vec![Joint {
            name: "Root".to_owned(),
            parent: None,
            offset: Vec3::ZERO,
            channels: [
                vec![Channel::PositionX, Channel::PositionY, Channel::PositionZ],
                orders[0].clone(),
            ]
            .concat(),
            is_end_site: false,
        }];
        for (index, offset) in bones.iter().enumerate() {
            joints.push(Joint {
                name: format!("J{}", index + 1),
                parent: Some(JointId(index as u32)),
                offset: *offset,
                channels: orders[(index + 1) % orders.len()].clone(),
                is_end_site: false,
            });
        }
        Skeleton::new(joints).expect("a chain")
    }

    fn pose_of(skeleton: &Skeleton, row: &[f32]) -> Pose {
        let mut kinematics = ForwardKinematics::new(skeleton, PositionChannels::Replace);
        let mut pose = Pose::default();
        kinematics.evaluate_row(row, &mut pose);
        pose
    }

    fn with_values(row: &[f32], values: &[(usize, f32)]) -> Vec<f32> {
        let mut row = row.to_vec();
        for &(column, value) in values {
            row[column] = value;
        }
        row
    }

    fn position(pose: &Pose, joint: usize) -> Vec3 {
        pose.world_from_joint[joint].translation.into()
    }

    /// A leg: hip (the root), knee, ankle, in ZXY, knee bent forward a little.
    fn leg() -> (Skeleton, Vec<f32>) {
        let order = vec![ORDERS[4].to_vec()];
        let skeleton = chain(
            &[Vec3::new(0.0, -45.0, 0.0), Vec3::new(0.0, -42.0, 0.0)],
            &order,
        );
        // Root at 90 high; the knee bent 30 degrees about x.
        let mut row = vec![0.0; skeleton.channel_count()];
        row[1] = 90.0;
        row[3 + 3 + 1] = 30.0;
        (skeleton, row)
    }

    fn leg_goal(target: Vec3) -> IkGoal {
        IkGoal {
            end: JointId(2),
            bones: 2,
            target,
            pole: None,
            end_orientation: EndOrientation::Keep,
        }
    }

    #[test]
    fn a_tiny_bone_or_a_pose_out_of_range_is_solved_or_refused_without_a_panic() {
        // A shin a millionth of the thigh: no room between the reach margins.
        let order = vec![ORDERS[4].to_vec()];
        let skeleton = chain(
            &[Vec3::new(0.0, -45.0, 0.0), Vec3::new(0.0, -45e-6, 0.0)],
            &order,
        );
        let mut row = vec![0.0; skeleton.channel_count()];
        row[1] = 90.0;
        let pose = pose_of(&skeleton, &row);
        let solution = solve(
            &skeleton,
            &pose,
            &row,
            &leg_goal(Vec3::new(10.0, 60.0, 5.0)),
        )
        .expect("solves");
        assert!(solution.values.iter().all(|(_, value)| value.is_finite()));
        assert!(solution.end_position.is_finite());
        // Offsets too large to compose: the pose holds infinities.
        let skeleton = chain(
            &[Vec3::new(0.0, -3e38, 0.0), Vec3::new(0.0, -3e38, 0.0)],
            &order,
        );
        let pose = pose_of(&skeleton, &vec![0.0; skeleton.channel_count()]);
        assert_eq!(
            solve(
                &skeleton,
                &pose,
                &vec![0.0; skeleton.channel_count()],
                &leg_goal(Vec3::ZERO)
            ),
            Err(IkError::PoseNotFinite)
        );
    }

    #[test]
    fn a_leg_reaches_a_target_and_the_knee_bends_the_way_it_did() {
        let (skeleton, row) = leg();
        let pose = pose_of(&skeleton, &row);
        let bend_before = (position(&pose, 2) - position(&pose, 0))
            .cross(position(&pose, 1) - position(&pose, 0))
            .normalize();
        for target in [
            Vec3::new(10.0, 20.0, 15.0),
            Vec3::new(-20.0, 30.0, -10.0),
            Vec3::new(0.0, 50.0, 30.0),
        ] {
            let solution = solve(&skeleton, &pose, &row, &leg_goal(target)).expect("solves");
            let after = pose_of(&skeleton, &with_values(&row, &solution.values));
            let reached = position(&after, 2);
            assert!(
                reached.distance(target) < 1e-4 * 87.0,
                "{reached} for {target}"
            );
            assert!(solution.miss(target) < 1e-4 * 87.0);
            assert!(solution.end_position.distance(reached) < 1e-3);
            // The knee bends in the same sense about the same side.
            let bend_after = (reached - position(&after, 0))
                .cross(position(&after, 1) - position(&after, 0))
                .normalize();
            assert!(
                bend_after.dot(bend_before) > 0.0,
                "the knee flipped for {target}"
            );
            // The foot keeps its world orientation.
            let turn =
                after.world_from_joint[2].rotation * pose.world_from_joint[2].rotation.inverse();
            assert!(turn.xyz().length() < 1e-3, "{turn}");
        }
    }

    #[test]
    fn a_straight_leg_bends_its_knee_forward_about_its_x_axis_and_never_flips() {
        // A leg exactly straight (colinear offsets, knee at 0), far from the origin and
        // turned, so that its world positions carry rounding.
        let order = vec![ORDERS[4].to_vec()];
        let skeleton = chain(
            &[
                Vec3::new(2.49329, -6.85026, 0.0),
                Vec3::new(2.36770, -6.50520, 0.0),
            ],
            &order,
        );
        let knee_x = skeleton
            .channel_index(JointId(1), Channel::RotationX)
            .expect("a knee x");
        let mut last: Option<Vec<(usize, f32)>> = None;
        // Frame after frame the hip turns a little and the target is a little nearer it.
        for step in 0..60 {
            let turn = step as f32 * 0.05;
            let mut row = vec![0.0; skeleton.channel_count()];
            row[..6].copy_from_slice(&[1234.5, 90.0, -777.3, 17.0 + turn, 3.0 - turn, -5.0]);
            let pose = pose_of(&skeleton, &row);
            let (hip, ankle) = (position(&pose, 0), position(&pose, 2));
            let target = ankle + (hip - ankle) * 0.08;
            let solution = solve(&skeleton, &pose, &row, &leg_goal(target)).expect("solves");
            let knee = solution
                .values
                .iter()
                .find(|(column, _)| *column == knee_x)
                .expect("the knee's x")
                .1;
            assert!(
                knee > 5.0,
                "the knee bends forward (positive x): {knee} at {step}"
            );
            if let Some(last) = &last {
                for ((column, before), (_, now)) in last.iter().zip(&solution.values) {
                    assert!(
                        (now - before).abs() < 8.0,
                        "column {column} jumps {before} to {now} at {step}"
                    );
                }
            }
            last = Some(solution.values);
        }
    }

    #[test]
    fn a_softened_reach_keeps_near_targets_and_eases_far_ones_in_smoothly() {
        let (skeleton, row) = leg();
        let pose = pose_of(&skeleton, &row);
        let hip = position(&pose, 0);
        let reach = 87.0;
        let direction = Vec3::new(0.2, -1.0, 0.1).normalize();
        let soften = |distance: f32| {
            let target = hip + direction * distance;
            soften_reach(&pose, &skeleton, JointId(2), 2, target).distance(hip)
        };
        assert!((soften(60.0) - 60.0).abs() < 1e-4, "well inside: as it is");
        assert!((soften(reach * 0.979) - reach * 0.979).abs() < 1e-3);
        let mut last = soften(reach * 0.97);
        for step in 1..400 {
            let distance = reach * 0.97 + step as f32 * 0.05;
            let eased = soften(distance);
            assert!(
                eased <= reach + 1e-4,
                "never past the full reach: {eased} for {distance}"
            );
            assert!(eased >= last - 1e-4, "never back: {eased} after {last}");
            assert!(eased - last <= 0.05 + 1e-3, "never faster than the target");
            last = eased;
        }
    }

    #[test]
    fn out_of_reach_the_leg_straightens_towards_the_target_without_a_jump() {
        let (skeleton, row) = leg();
        let pose = pose_of(&skeleton, &row);
        let hip = position(&pose, 0);
        let direction = Vec3::new(0.3, -1.0, 0.2).normalize();
        let mut last: Option<Vec3> = None;
        // Targets from inside the reach (87) to well past it, in small steps.
        for step in 0..200 {
            let distance = 80.0 + step as f32 * 0.1;
            let target = hip + direction * distance;
            let solution = solve(&skeleton, &pose, &row, &leg_goal(target)).expect("solves");
            let end = solution.end_position;
            let along = (end - hip).normalize();
            assert!(along.dot(direction) > 0.9999, "points at the target");
            if let Some(last) = last {
                assert!(
                    end.distance(last) < 0.2,
                    "a jump at {distance}: {last} to {end}"
                );
            }
            last = Some(end);
        }
        assert!((last.expect("solved") - hip).length() <= 87.0 + 1e-3);
    }

    #[test]
    fn a_pole_turns_the_knee_towards_it() {
        let (skeleton, row) = leg();
        let pose = pose_of(&skeleton, &row);
        let target = Vec3::new(0.0, 20.0, 10.0);
        for pole in [Vec3::new(100.0, 45.0, 0.0), Vec3::new(-100.0, 45.0, 0.0)] {
            let goal = IkGoal {
                pole: Some(pole),
                ..leg_goal(target)
            };
            let solution = solve(&skeleton, &pose, &row, &goal).expect("solves");
            let after = pose_of(&skeleton, &with_values(&row, &solution.values));
            assert!(position(&after, 2).distance(target) < 1e-2);
            let knee = position(&after, 1);
            assert!(knee.x * pole.x > 0.0, "knee {knee} not towards {pole}");
        }
    }

    #[test]
    fn a_longer_chain_reaches_by_fabrik_and_the_end_can_follow() {
        let orders: Vec<Vec<Channel>> = ORDERS.iter().map(|order| order.to_vec()).collect();
        let bones = vec![Vec3::new(0.0, 10.0, 0.0); 5];
        let skeleton = chain(&bones, &orders);
        let row = vec![0.0; skeleton.channel_count()];
        let pose = pose_of(&skeleton, &row);
        let target = Vec3::new(20.0, 35.0, 10.0);
        let goal = IkGoal {
            end: JointId(5),
            bones: 4,
            target,
            pole: None,
            end_orientation: EndOrientation::Follow,
        };
        let solution = solve(&skeleton, &pose, &row, &goal).expect("solves");
        let after = pose_of(&skeleton, &with_values(&row, &solution.values));
        assert!(
            position(&after, 5).distance(target) < 1e-3,
            "{}",
            position(&after, 5)
        );
        // The root and the joint above the chain did not move or turn.
        assert_eq!(position(&after, 0), position(&pose, 0));
        assert_eq!(
            after.world_from_joint[0].rotation,
            pose.world_from_joint[0].rotation
        );
        // Follow: the end turned with the joint above it.
        let end_turn =
            after.world_from_joint[5].rotation * pose.world_from_joint[5].rotation.inverse();
        let above_turn =
            after.world_from_joint[4].rotation * pose.world_from_joint[4].rotation.inverse();
        assert!((end_turn * above_turn.inverse()).xyz().length() < 1e-3);
    }

    #[test]
    fn angles_stay_near_their_values_and_fewer_axes_use_what_they_have() {
        // A knee at 350 degrees stays near 350 rather than jumping to -10.
        let (skeleton, mut row) = leg();
        row[3 + 3 + 1] = 350.0;
        let pose = pose_of(&skeleton, &row);
        let target = position(&pose, 2) + Vec3::new(0.0, 1.0, 0.5);
        let solution = solve(&skeleton, &pose, &row, &leg_goal(target)).expect("solves");
        for &(column, value) in &solution.values {
            assert!(
                (value - row[column]).abs() < 90.0,
                "channel {column}: {} became {value}",
                row[column]
            );
        }
        // A knee with one axis (x) and a hip with two (z, x) still reach a target in their plane.
        let orders = vec![
            vec![Channel::RotationZ, Channel::RotationX],
            vec![Channel::RotationX],
            vec![Channel::RotationX],
        ];
        let skeleton = chain(
            &[Vec3::new(0.0, -45.0, 0.0), Vec3::new(0.0, -42.0, 0.0)],
            &orders,
        );
        let mut row = vec![0.0; skeleton.channel_count()];
        row[1] = 90.0;
        row[3 + 2] = 30.0;
        let pose = pose_of(&skeleton, &row);
        let target = Vec3::new(0.0, 20.0, 25.0);
        let solution = solve(&skeleton, &pose, &row, &leg_goal(target)).expect("solves");
        let after = pose_of(&skeleton, &with_values(&row, &solution.values));
        assert!(
            position(&after, 2).distance(target) < 1e-2,
            "{}",
            position(&after, 2)
        );
    }

    #[test]
    fn goals_that_cannot_be_solved_say_why() {
        let (skeleton, row) = leg();
        let pose = pose_of(&skeleton, &row);
        let goal = leg_goal(Vec3::ZERO);
        let refused = |goal: IkGoal| solve(&skeleton, &pose, &row, &goal).err();
        assert_eq!(
            refused(IkGoal { bones: 3, ..goal }),
            Some(IkError::ChainTooLong { bones: 3, above: 2 })
        );
        assert_eq!(
            refused(IkGoal { bones: 0, ..goal }),
            Some(IkError::BadLength(0))
        );
        let nowhere = JointId(9);
        assert_eq!(
            refused(IkGoal {
                end: nowhere,
                ..goal
            }),
            Some(IkError::NoSuchJoint(9))
        );
        let target = Vec3::NAN;
        assert_eq!(refused(IkGoal { target, ..goal }), Some(IkError::NotFinite));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// Random limbs in random rotation orders reach any target they can reach (the end's
        /// place in another random pose) within 1e-4 of their length.
        #[test]
        fn random_limbs_reach_reachable_targets(
            upper in 5.0f32..60.0,
            lower in 5.0f32..60.0,
            orders in proptest::collection::vec(0usize..6, 3),
            start in proptest::collection::vec(-80.0f32..80.0, 9),
            other in proptest::collection::vec(-80.0f32..80.0, 9),
            sideways in -0.3f32..0.3,
        ) {
            let orders: Vec<Vec<Channel>> = orders.iter().map(|&order| ORDERS[order].to_vec()).collect();
            let skeleton = chain(
                &[Vec3::new(sideways * upper, -upper, 0.0), Vec3::new(0.0, -lower, sideways * lower)],
                &orders,
            );
            let mut row = vec![0.0; skeleton.channel_count()];
            row[3..].copy_from_slice(&start);
            let mut reachable = row.clone();
            reachable[3..].copy_from_slice(&other);
            // The middle joint bent at least a little, so that the target is strictly inside.
            let target = position(&pose_of(&skeleton, &reachable), 2);
            let pose = pose_of(&skeleton, &row);
            let hip = position(&pose, 0);
            let reach = upper.hypot(sideways * upper) + lower.hypot(sideways * lower);
            prop_assume!(target.distance(hip) < reach * 0.999);
            prop_assume!(target.distance(hip) > (upper - lower).abs() * 1.001 + 0.01);
            let solution = solve(&skeleton, &pose, &row, &leg_goal(target)).expect("solves");
            let after = pose_of(&skeleton, &with_values(&row, &solution.values));
            let miss = position(&after, 2).distance(target);
            prop_assert!(miss < 1e-4 * (upper + lower), "missed by {}", miss);
        }
    }
}

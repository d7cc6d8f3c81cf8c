//! The built-in demo clip: a humanoid walking a seamless loop around a circle, generated in
//! code. It is the document the program opens with and the subject of golden-image renders.
//!
//! The walk is built like this, frame by frame:
//! - The pelvis follows a circle of [`RADIUS`] centimetres at constant speed, turning left,
//!   with a vertical bob (lowest at double support), a sideways sway towards the stance foot
//!   and small yaw, roll and tilt oscillations.
//! - Each foot has one footprint per stride on its own concentric circle. In stance the foot
//!   rolls over the heel, lies flat, then rolls over the ball of the foot with the toes staying
//!   flat on the floor; in swing it follows a smooth curve to the next footprint.
//! - Hip and knee come from an analytic two-bone IK towards the ankle, the knee pointing where
//!   the foot points; the ankle and toe joints then give the foot its orientation.
//! - The chest counter-rotates against the pelvis, the arms hang and swing opposite to the
//!   legs with a little elbow bend, and the head is held level, looking along the path.
//!
//! Everything is periodic in the clip length and the strides fit the circle exactly, so the
//! last frame flows into the first. The one channel that cannot be periodic is the root's
//! `Yrotation`: it winds once through 360° on the way round, so frame 0 holds the same
//! rotation as "one frame after the last" but a value 360° less.

use std::f32::consts::TAU;

use glam::{Mat3, Quat, Vec3};

use crate::motion::clip::{Clip, Motion};
use crate::motion::rotation::rotation_channels_from_quat;
use crate::motion::skeleton::{Channel, Joint, JointId, Skeleton};

/// Frames per second of the clip.
const FRAMES_PER_SECOND: usize = 60;
/// Frames in one stride (two steps): one second, 120 steps a minute.
const FRAMES_PER_STRIDE: usize = 60;
/// Strides in one loop round the circle.
const STRIDES: usize = 6;
/// Radius of the circle the pelvis walks along, in centimetres.
pub const RADIUS: f32 = 130.0;
/// Length of one stride along the pelvis circle: the strides close the circle exactly.
const STRIDE_LENGTH: f32 = TAU * RADIUS / STRIDES as f32;

// Skeleton proportions, centimetres: a person of about 177 cm.
/// Sideways distance from the pelvis centre to each hip joint.
const HIP_HALF_WIDTH: f32 = 9.0;
/// Drop from the pelvis centre to the hip joints.
const HIP_DROP: f32 = 5.0;
/// Hip to knee.
const THIGH: f32 = 43.0;
/// Knee to ankle.
const SHIN: f32 = 42.0;
/// Ankle above the sole of a flat foot.
const ANKLE_HEIGHT: f32 = 8.0;
/// Ball of the foot (the toe joint) in front of the ankle.
const BALL_FORWARD: f32 = 14.0;
/// Ball of the foot to the tip of the toes.
const TOE_LENGTH: f32 = 6.0;
/// Back of the heel behind the ankle (a point of the sole, not a joint).
const HEEL_BACK: f32 = 6.0;

// Gait timing as fractions of a stride, from the heel strike of that foot.
/// End of stance (toe off).
const TOE_OFF: f32 = 0.62;
/// The foot is flat from here (end of the roll over the heel).
const FOOT_FLAT: f32 = 0.1;
/// The heel starts to rise here (start of the roll over the ball).
const HEEL_OFF: f32 = 0.36;
/// Stride fraction after its heel strike at which the pelvis passes over a footprint.
const FOOTPRINT_LEAD: f32 = 0.25;

// Foot placement and roll.
/// Sideways distance of each footprint from the pelvis path.
const FOOT_HALF_WIDTH: f32 = 6.0;
/// Toes turned outwards, degrees.
const TOE_OUT_DEGREES: f32 = 6.0;
/// Toes raised at heel strike, degrees.
const HEEL_STRIKE_DEGREES: f32 = 16.0;
/// Heel raised at toe off, degrees.
const TOE_OFF_DEGREES: f32 = 38.0;
/// Extra lift of the ankle in mid swing, centimetres.
const SWING_LIFT: f32 = 6.0;

// Pelvis motion.
/// Mean height of the pelvis centre.
const PELVIS_HEIGHT: f32 = 92.0;
/// Half the vertical bob of the pelvis.
const PELVIS_BOB: f32 = 2.2;
/// Sideways sway of the pelvis towards the stance foot.
const PELVIS_SWAY: f32 = 2.5;
/// Stride fraction of the highest pelvis (mid stance of the left foot).
const MID_STANCE: f32 = 0.3;
/// Pelvis yaw, roll and forward tilt amplitudes, degrees.
const PELVIS_YAW_DEGREES: f32 = 5.0;
const PELVIS_ROLL_DEGREES: f32 = 4.0;
const PELVIS_TILT_DEGREES: f32 = 5.0;

// Arms.
/// Arm swing to either side of its mean, degrees.
const ARM_SWING_DEGREES: f32 = 16.0;
/// Elbow bend in the middle of the swing, and its change over the swing, degrees.
const ELBOW_BEND_DEGREES: f32 = 20.0;
const ELBOW_SWING_DEGREES: f32 = 10.0;

/// Rotation channels of every joint but the root, the common motion-capture order.
const ROTATIONS: [Channel; 3] = [Channel::RotationZ, Channel::RotationX, Channel::RotationY];
/// Axes of [`ROTATIONS`] for the Euler decomposition.
const ROTATION_AXES: [usize; 3] = [2, 0, 1];

/// The built-in demo: a 177 cm humanoid (21 joints and 5 End Sites, Y up, centimetres,
/// facing +Z, T-pose rest) walking a seamless 6 s loop at 60 frames per second: six one-second
/// strides round a circle of 1.3 m radius, starting at the origin facing +Z and turning left.
///
/// Deterministic and quick to build (well under a millisecond of maths per frame).
pub fn demo_clip() -> Clip {
    let (skeleton, rig) = demo_skeleton();
    let frame_count = FRAMES_PER_STRIDE * STRIDES;
    let mut values = Vec::with_capacity(frame_count * skeleton.channel_count());
    let mut near = vec![[0.0f32; 3]; skeleton.joints().len()];
    let mut locals = vec![Quat::IDENTITY; skeleton.joints().len()];
    for frame in 0..frame_count {
        let stride_time = frame as f32 / FRAMES_PER_STRIDE as f32;
        let root_position = pose_frame(&rig, stride_time, &mut locals);
        for id in skeleton.ids() {
            let joint = skeleton.joint(id);
            if joint.channels.is_empty() {
                continue;
            }
            if joint.parent.is_none() {
                values.extend_from_slice(&root_position.to_array());
            }
            let angles =
                rotation_channels_from_quat(ROTATION_AXES, locals[id.index()], near[id.index()])
                    .expect("ZXY is a valid rotation order");
            near[id.index()] = angles;
            values.extend_from_slice(&angles);
        }
    }
    let frame_time = 1.0 / FRAMES_PER_SECOND as f64;
    let motion = Motion::new(frame_time, skeleton.channel_count(), values)
        .expect("the demo motion is whole frames of finite values");
    Clip::new(skeleton, motion).expect("the demo motion is laid out for its skeleton")
}

/// Indices of the demo skeleton's joints.
struct Rig {
    hips: usize,
    spine: usize,
    chest: usize,
    neck: usize,
    head: usize,
    legs: [Limb; 2],
    arms: [Limb; 2],
}

/// The four joints of a leg (hip, knee, ankle, toe) or an arm (clavicle, shoulder, elbow,
/// wrist).
#[derive(Clone, Copy)]
struct Limb([usize; 4]);

/// Left (+1, towards +X) or right (-1).
#[derive(Clone, Copy, PartialEq)]
enum Side {
    Left,
    Right,
}

impl Side {
    const BOTH: [Side; 2] = [Side::Left, Side::Right];

    fn sign(self) -> f32 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }

    /// Stride fraction of this side's heel strike.
    fn phase(self) -> f32 {
        match self {
            Side::Left => 0.0,
            Side::Right => 0.5,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Side::Left => "Left",
            Side::Right => "Right",
        }
    }
}

struct SkeletonBuilder {
    joints: Vec<Joint>,
}

impl SkeletonBuilder {
    fn add(
        &mut self,
        name: String,
        parent: Option<usize>,
        offset: Vec3,
        channels: Vec<Channel>,
    ) -> usize {
        let is_end_site = channels.is_empty();
        self.joints.push(Joint {
            name,
            parent: parent.map(|parent| JointId(parent as u32)),
            offset,
            channels,
            is_end_site,
        });
        self.joints.len() - 1
    }

    fn joint(&mut self, name: String, parent: usize, offset: Vec3) -> usize {
        self.add(name, Some(parent), offset, ROTATIONS.to_vec())
    }

    fn end_site(&mut self, parent: usize, offset: Vec3) {
        let name = format!("{} End", self.joints[parent].name);
        self.add(name, Some(parent), offset, Vec::new());
    }
}

/// The T-pose skeleton: offsets are the bone vectors, x to the character's left.
fn demo_skeleton() -> (Skeleton, Rig) {
    let mut builder = SkeletonBuilder { joints: Vec::new() };
    let hips = builder.add(
        "Hips".to_owned(),
        None,
        Vec3::ZERO,
        vec![
            Channel::PositionX,
            Channel::PositionY,
            Channel::PositionZ,
            Channel::RotationZ,
            Channel::RotationX,
            Channel::RotationY,
        ],
    );
    let legs = Side::BOTH.map(|side| {
        let name = side.name();
        let sign = side.sign();
        let up_leg = builder.joint(
            format!("{name}UpLeg"),
            hips,
            Vec3::new(sign * HIP_HALF_WIDTH, -HIP_DROP, 0.0),
        );
        let leg = builder.joint(format!("{name}Leg"), up_leg, Vec3::new(0.0, -THIGH, 0.0));
        let foot = builder.joint(format!("{name}Foot"), leg, Vec3::new(0.0, -SHIN, 0.0));
        let toe = builder.joint(
            format!("{name}ToeBase"),
            foot,
            Vec3::new(0.0, -ANKLE_HEIGHT, BALL_FORWARD),
        );
        builder.end_site(toe, Vec3::new(0.0, 0.0, TOE_LENGTH));
        Limb([up_leg, leg, foot, toe])
    });
    let spine = builder.joint("Spine".to_owned(), hips, Vec3::new(0.0, 9.0, 0.0));
    let chest = builder.joint("Chest".to_owned(), spine, Vec3::new(0.0, 18.0, 0.0));
    let neck = builder.joint("Neck".to_owned(), chest, Vec3::new(0.0, 25.0, 0.0));
    let head = builder.joint("Head".to_owned(), neck, Vec3::new(0.0, 10.0, 1.5));
    builder.end_site(head, Vec3::new(0.0, 17.0, 0.0));
    let arms = Side::BOTH.map(|side| {
        let name = side.name();
        let sign = side.sign();
        let shoulder = builder.joint(
            format!("{name}Shoulder"),
            chest,
            Vec3::new(sign * 3.0, 19.0, 0.0),
        );
        let arm = builder.joint(
            format!("{name}Arm"),
            shoulder,
            Vec3::new(sign * 14.0, 0.0, 0.0),
        );
        let fore_arm = builder.joint(
            format!("{name}ForeArm"),
            arm,
            Vec3::new(sign * 30.0, 0.0, 0.0),
        );
        let hand = builder.joint(
            format!("{name}Hand"),
            fore_arm,
            Vec3::new(sign * 25.0, 0.0, 0.0),
        );
        builder.end_site(hand, Vec3::new(sign * 19.0, 0.0, 0.0));
        Limb([shoulder, arm, fore_arm, hand])
    });
    let skeleton = Skeleton::new(builder.joints).expect("the demo skeleton is well formed");
    let rig = Rig {
        hips,
        spine,
        chest,
        neck,
        head,
        legs,
        arms,
    };
    (skeleton, rig)
}

/// Smooth 0 to 1 ramp with zero slope at both ends.
fn smoothstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// Cubic Hermite curve from `p0` (slope `v0`) to `p1` (slope `v1`) over `t` in 0..1.
fn hermite<T>(p0: T, v0: T, p1: T, v1: T, t: f32) -> T
where
    T: std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    let t2 = t * t;
    let t3 = t2 * t;
    p0 * (2.0 * t3 - 3.0 * t2 + 1.0)
        + v0 * (t3 - 2.0 * t2 + t)
        + p1 * (-2.0 * t3 + 3.0 * t2)
        + v1 * (t3 - t2)
}

/// A point given along the walk (`along` centimetres of pelvis path, `left` of it, `up`) in
/// the world: the straight walk bent round the circle, whose centre is at +X of the start.
fn bend(along: f32, left: f32, up: f32) -> Vec3 {
    let angle = along / RADIUS;
    let distance_from_centre = RADIUS - left;
    Vec3::new(
        RADIUS - distance_from_centre * angle.cos(),
        up,
        distance_from_centre * angle.sin(),
    )
}

/// The heading (rotation about +Y) of the path at `along`.
fn heading(along: f32) -> Quat {
    Quat::from_rotation_y(along / RADIUS)
}

/// A foot's pose in the frame of its footprint: x left, y up, z along the foot.
#[derive(Clone, Copy)]
struct FootInFootprint {
    /// Ankle position, the footprint's origin being on the floor under the ankle.
    ankle: Vec3,
    /// Foot pitch in radians about x, positive lifting the heel.
    pitch: f32,
    /// Toe pitch in radians, relative to the foot.
    toe_bend: f32,
}

/// The stance foot at stride fraction `p` (0 at heel strike, [`TOE_OFF`] at toe off): rolling
/// over the heel, flat, then rolling over the ball with the toes flat on the floor.
fn stance_foot(p: f32) -> FootInFootprint {
    let ankle_flat = Vec3::new(0.0, ANKLE_HEIGHT, 0.0);
    if p < HEEL_OFF {
        let pitch = -HEEL_STRIKE_DEGREES.to_radians() * (1.0 - smoothstep(p / FOOT_FLAT));
        let heel = Vec3::new(0.0, 0.0, -HEEL_BACK);
        FootInFootprint {
            ankle: heel + Quat::from_rotation_x(pitch) * (ankle_flat - heel),
            pitch,
            toe_bend: 0.0,
        }
    } else {
        let rise = ((p - HEEL_OFF) / (TOE_OFF - HEEL_OFF)).min(1.0);
        let pitch = TOE_OFF_DEGREES.to_radians() * rise * rise;
        let ball = Vec3::new(0.0, 0.0, BALL_FORWARD);
        FootInFootprint {
            ankle: ball + Quat::from_rotation_x(pitch) * (ankle_flat - ball),
            pitch,
            toe_bend: -pitch,
        }
    }
}

/// Rate of change of the stance foot per stride fraction, by central or one-sided differences.
fn stance_foot_rate(p: f32) -> (Vec3, f32) {
    let step = 1e-3;
    let before = stance_foot((p - step).max(0.0));
    let after = stance_foot((p + step).min(TOE_OFF));
    let span = (p + step).min(TOE_OFF) - (p - step).max(0.0);
    (
        (after.ankle - before.ankle) / span,
        (after.pitch - before.pitch) / span,
    )
}

/// A footprint: where on the path, and its world placement.
struct Footprint {
    along: f32,
    left: f32,
    origin: Vec3,
    rotation: Quat,
}

impl Footprint {
    fn new(side: Side, index: f32) -> Footprint {
        let along = STRIDE_LENGTH * (index + side.phase() + FOOTPRINT_LEAD);
        let left = side.sign() * FOOT_HALF_WIDTH;
        Footprint {
            along,
            left,
            origin: bend(along, left, 0.0),
            rotation: heading(along) * toe_out(side),
        }
    }

    /// A point of the footprint frame in the world.
    fn world(&self, local: Vec3) -> Vec3 {
        self.origin + self.rotation * local
    }

    /// A point of the footprint frame in walk coordinates (along, left, up), unbent.
    fn straight(&self, side: Side, local: Vec3) -> Vec3 {
        let local = toe_out(side) * local;
        Vec3::new(self.along + local.z, self.left + local.x, local.y)
    }
}

fn toe_out(side: Side) -> Quat {
    Quat::from_rotation_y(side.sign() * TOE_OUT_DEGREES.to_radians())
}

/// A foot in the world.
struct FootPose {
    ankle: Vec3,
    foot: Quat,
    toe: Quat,
}

/// Where the foot of `side` is at `stride_time` (strides since the start).
fn foot_pose(side: Side, stride_time: f32) -> FootPose {
    let since_strike = stride_time - side.phase();
    let index = since_strike.floor();
    let p = since_strike - index;
    let footprint = Footprint::new(side, index);
    if p < TOE_OFF {
        let foot = stance_foot(p);
        let rotation = footprint.rotation * Quat::from_rotation_x(foot.pitch);
        return FootPose {
            ankle: footprint.world(foot.ankle),
            foot: rotation,
            toe: rotation * Quat::from_rotation_x(foot.toe_bend),
        };
    }
    // Swing from toe off on this footprint to heel strike on the next, along the walk in
    // unbent coordinates, then bent; the bending error at both ends is blended away.
    let next = Footprint::new(side, index + 1.0);
    let q = (p - TOE_OFF) / (1.0 - TOE_OFF);
    let swing_share = 1.0 - TOE_OFF;
    let start = stance_foot(TOE_OFF);
    let end = stance_foot(0.0);
    let (start_rate, start_pitch_rate) = stance_foot_rate(TOE_OFF);
    let (end_rate, end_pitch_rate) = stance_foot_rate(0.0);
    let start_straight = footprint.straight(side, start.ankle);
    let end_straight = next.straight(side, end.ankle);
    let straight = hermite(
        start_straight,
        toe_out(side) * start_rate * swing_share,
        end_straight,
        toe_out(side) * end_rate * swing_share,
        q,
    ) + Vec3::Y * (SWING_LIFT * 16.0 * q * q * (1.0 - q) * (1.0 - q));
    let unbend = |point: Vec3| bend(point.x, point.y, point.z);
    let start_error = footprint.world(start.ankle) - unbend(start_straight);
    let end_error = next.world(end.ankle) - unbend(end_straight);
    let blend = smoothstep(q);
    let ankle = unbend(straight) + start_error.lerp(end_error, blend);
    let pitch = hermite(
        start.pitch,
        start_pitch_rate * swing_share,
        end.pitch,
        end_pitch_rate * swing_share,
        q,
    );
    let toe_bend = start.toe_bend * (1.0 - smoothstep(q / 0.4));
    let along = footprint.along + (next.along - footprint.along) * blend;
    let foot = heading(along) * toe_out(side) * Quat::from_rotation_x(pitch);
    FootPose {
        ankle,
        foot,
        toe: foot * Quat::from_rotation_x(toe_bend),
    }
}

/// World rotations of thigh and shin reaching from `hip` to `ankle`, the knee bending towards
/// `forward`. Bones point down their joint's -Y at rest, with +Z forward.
fn leg_ik(hip: Vec3, ankle: Vec3, forward: Vec3) -> (Quat, Quat) {
    let to_ankle = ankle - hip;
    let reach = to_ankle.length().clamp(1.0, (THIGH + SHIN) * 0.9999);
    let down = to_ankle.normalize_or(Vec3::NEG_Y);
    let knee_way = (forward - down * forward.dot(down)).normalize_or(Vec3::Z);
    let cos_hip =
        ((THIGH * THIGH + reach * reach - SHIN * SHIN) / (2.0 * THIGH * reach)).clamp(-1.0, 1.0);
    let sin_hip = (1.0 - cos_hip * cos_hip).sqrt();
    let knee = hip + (down * cos_hip + knee_way * sin_hip) * THIGH;
    let reached_ankle = hip + down * reach;
    let hinge = knee_way.cross(down).normalize_or(Vec3::X);
    let bone_rotation = |along_bone: Vec3| {
        let y = -along_bone.normalize_or(Vec3::NEG_Y);
        Quat::from_mat3(&Mat3::from_cols(hinge, y, hinge.cross(y))).normalize()
    };
    (
        bone_rotation(knee - hip),
        bone_rotation(reached_ankle - knee),
    )
}

/// Rotation by Euler angles in degrees applied as yaw (y), then pitch (x), then roll (z).
fn yaw_pitch_roll(yaw: f32, pitch: f32, roll: f32) -> Quat {
    Quat::from_rotation_y(yaw.to_radians())
        * Quat::from_rotation_x(pitch.to_radians())
        * Quat::from_rotation_z(roll.to_radians())
}

/// The same rotation seen in a mirror across the x = 0 plane (left to right).
fn mirrored(rotation: Quat) -> Quat {
    Quat::from_xyzw(rotation.x, -rotation.y, -rotation.z, rotation.w)
}

/// Fills `locals` with every joint's local rotation at `stride_time` and returns the root
/// position.
fn pose_frame(rig: &Rig, stride_time: f32, locals: &mut [Quat]) -> Vec3 {
    let cycle = TAU * stride_time;
    let bob = (2.0 * (cycle - TAU * MID_STANCE)).cos();
    let sway = (cycle - TAU * MID_STANCE).cos();

    // Pelvis: along the circle, bobbing and swaying, yawing with the forward leg.
    let along = STRIDE_LENGTH * stride_time;
    let root = bend(along, PELVIS_SWAY * sway, PELVIS_HEIGHT + PELVIS_BOB * bob);
    let pelvis_yaw = -PELVIS_YAW_DEGREES * cycle.cos();
    let pelvis_roll = PELVIS_ROLL_DEGREES * (cycle - TAU * 0.18).cos();
    let pelvis_tilt = PELVIS_TILT_DEGREES + 1.0 * bob;
    let hips = heading(along) * yaw_pitch_roll(pelvis_yaw, pelvis_tilt, pelvis_roll);
    locals[rig.hips] = hips;

    // Legs: IK to where the feet are.
    for (side, limb) in Side::BOTH.into_iter().zip(rig.legs) {
        let [up_leg, leg, ankle_joint, toe_joint] = limb.0;
        let foot = foot_pose(side, stride_time);
        let hip = root + hips * Vec3::new(side.sign() * HIP_HALF_WIDTH, -HIP_DROP, 0.0);
        let (thigh, shin) = leg_ik(hip, foot.ankle, foot.foot * Vec3::Z);
        locals[up_leg] = hips.inverse() * thigh;
        locals[leg] = thigh.inverse() * shin;
        locals[ankle_joint] = shin.inverse() * foot.foot;
        locals[toe_joint] = foot.foot.inverse() * foot.toe;
    }

    // Trunk: counter-rotate the chest, keep the trunk near upright and leaning a little.
    let trunk_yaw = -1.8 * pelvis_yaw;
    let trunk_roll = -0.9 * pelvis_roll;
    let trunk_pitch = 3.0 - pelvis_tilt;
    let half_trunk = yaw_pitch_roll(trunk_yaw * 0.5, trunk_pitch * 0.5, trunk_roll * 0.5);
    locals[rig.spine] = half_trunk;
    locals[rig.chest] = half_trunk;

    // Head: level and looking along the path, the neck taking half of the correction.
    let chest = hips * half_trunk * half_trunk;
    let wanted_head = heading(along) * Quat::from_rotation_x(4f32.to_radians());
    let correction = chest.inverse() * wanted_head;
    let neck = Quat::IDENTITY.slerp(correction, 0.5);
    locals[rig.neck] = neck;
    locals[rig.head] = (chest * neck).inverse() * wanted_head;

    // Arms: hanging, swinging opposite to the legs, elbows bending more in front.
    for (side, limb) in Side::BOTH.into_iter().zip(rig.arms) {
        let [shoulder, arm, fore_arm, hand] = limb.0;
        // 1 when this arm is furthest forward: at the other foot's heel strike, a bit later.
        let forward = -(cycle - TAU * (side.phase() + 0.04)).cos();
        let swing = 4.0 + ARM_SWING_DEGREES * forward;
        let left_side = [
            yaw_pitch_roll(-2.0 * forward, 0.0, -6.0),
            Quat::from_rotation_x(-swing.to_radians()) * Quat::from_rotation_z(-76f32.to_radians()),
            Quat::from_rotation_y(
                -(ELBOW_BEND_DEGREES + ELBOW_SWING_DEGREES * forward).to_radians(),
            ),
            yaw_pitch_roll(-4.0, 0.0, -8.0),
        ];
        for (joint, rotation) in [shoulder, arm, fore_arm, hand].into_iter().zip(left_side) {
            locals[joint] = match side {
                Side::Left => rotation,
                Side::Right => mirrored(rotation),
            };
        }
    }
    root
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::pose::{ForwardKinematics, Pose, PositionChannels};

    fn world_positions(clip: &Clip) -> Vec<Vec<Vec3>> {
        let mut fk = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
        let mut pose = Pose::default();
        (0..clip.motion.frame_count())
            .map(|frame| {
                fk.evaluate_frame(&clip.motion, frame, &mut pose);
                pose.positions().collect()
            })
            .collect()
    }

    fn id(clip: &Clip, name: &str) -> usize {
        clip.skeleton.find(name).expect("demo joint").index()
    }

    #[test]
    fn debug_stats() {
        let clip = demo_clip();
        let positions = world_positions(&clip);
        let mut min_y = f32::INFINITY;
        for frame in &positions {
            for (joint, p) in clip.skeleton.joints().iter().zip(frame) {
                if joint.name.contains("Toe") || joint.name.contains("Foot") {
                    min_y = min_y.min(p.y);
                }
            }
        }
        println!("min foot y {min_y}");
        for side in ["Left", "Right"] {
            let hip = id(&clip, &format!("{side}UpLeg"));
            let ankle = id(&clip, &format!("{side}Foot"));
            let toe = id(&clip, &format!("{side}ToeBase End"));
            let ball = id(&clip, &format!("{side}ToeBase"));
            for f in 0..60 {
                let p = &positions[f];
                let stride = f as f32 / 60.0;
                let target = foot_pose(
                    if side == "Left" {
                        Side::Left
                    } else {
                        Side::Right
                    },
                    stride,
                )
                .ankle;
                println!(
                    "{side} {f:2} reach {:.3} err {:.3} ankle {:.2} ball {:.2} toe {:.2} knee {:.1} ball xz {:.2} {:.2}",
                    (p[ankle] - p[hip]).length() / (THIGH + SHIN),
                    (p[ankle] - target).length(),
                    p[ankle].y,
                    p[ball].y,
                    p[toe].y,
                    clip.motion.frame(f)[clip.skeleton.first_channel(JointId(id(
                        &clip,
                        &format!("{side}Leg")
                    )
                        as u32))
                        + 1],
                    p[ball].x,
                    p[ball].z,
                );
            }
        }
        let row = clip.motion.frame(0);
        println!("{row:?}");
        let row = clip.motion.frame(359);
        println!("{row:?}");
    }
}

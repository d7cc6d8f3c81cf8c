//! The built-in demo clip: a humanoid walking a seamless loop around a circle, generated in
//! code. It is the document the program opens with and the subject of golden-image renders.
//!
//! The walk is built like this, frame by frame:
//! - The pelvis follows a circle of 1.2 m radius at constant speed, turning left,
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
#![forbid(unsafe_code)]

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
const RADIUS: f32 = 120.0;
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
const FOOTPRINT_LEAD: f32 = 0.23;

// Foot placement and roll.
/// Sideways distance of each footprint from the pelvis path.
const FOOT_HALF_WIDTH: f32 = 6.0;
/// Toes turned outwards, degrees.
const TOE_OUT_DEGREES: f32 = 6.0;
/// Toes raised at heel strike, degrees.
const HEEL_STRIKE_DEGREES: f32 = 16.0;
/// Heel raised at toe off, degrees.
const TOE_OFF_DEGREES: f32 = 50.0;
/// Extra lift of the ankle in mid swing, centimetres.
const SWING_LIFT: f32 = 6.0;

// Leg reach, which sets the pelvis height: the longest hip-to-ankle distance of a foot on the
// floor, as a fraction of the leg.
/// Mid stance: knee bent about 7 degrees.
const STANCE_REACH: f32 = 0.998;
/// Landing, and a swinging foot about to land: knee bent about 3 degrees.
const MAX_REACH: f32 = 0.9995;
/// Toe off: knee bent about 28 degrees.
const TOE_OFF_REACH: f32 = 0.97;
/// Stride fraction at which the other foot lands and this knee starts to bend.
const PRE_SWING: f32 = 0.5;
/// Stride fraction after heel strike from which a swinging foot is about to land.
const LANDING: f32 = 0.85;
/// Half width, in frames, of the opening that rounds off the dips of the pelvis height limit.
const HEIGHT_OPENING_FRAMES: isize = 5;
/// Passes of a small blur smoothing the pelvis height.
const HEIGHT_SMOOTHING_PASSES: usize = 6;
/// Half width, in frames, of the dents that keep the smoothed pelvis height under its limit.
const HEIGHT_DENT_FRAMES: isize = 7;

// Pelvis motion.
/// Sideways sway of the pelvis towards the stance foot.
const PELVIS_SWAY: f32 = 2.5;
/// Stride fraction of the left foot's mid stance, when the pelvis sways furthest left.
const MID_STANCE: f32 = 0.3;
/// Pelvis yaw, roll and forward tilt amplitudes, degrees.
const PELVIS_YAW_DEGREES: f32 = 5.0;
const PELVIS_ROLL_DEGREES: f32 = 4.0;
const PELVIS_TILT_DEGREES: f32 = 5.0;

// Arms.
/// Arm swing to either side of its mean, degrees.
const ARM_SWING_DEGREES: f32 = 14.0;
/// Elbow bend in the middle of the swing, and its change over the swing, degrees.
const ELBOW_BEND_DEGREES: f32 = 16.0;
const ELBOW_SWING_DEGREES: f32 = 8.0;

/// Rotation channels of every joint but the root, the common motion-capture order.
const ROTATIONS: [Channel; 3] = [Channel::RotationZ, Channel::RotationX, Channel::RotationY];
/// Axes of [`ROTATIONS`] for the Euler decomposition.
const ROTATION_AXES: [usize; 3] = [2, 0, 1];

/// The built-in demo: a 177 cm humanoid (21 joints and 5 End Sites, Y up, centimetres,
/// facing +Z, T-pose rest) walking a seamless 6 s loop at 60 frames per second: six one-second
/// strides round a circle of 1.2 m radius, starting at the origin facing +Z and turning left.
///
/// Deterministic and quick to build (well under a millisecond of maths per frame).
pub fn demo_clip() -> Clip {
    let (skeleton, rig) = demo_skeleton();
    let frame_count = FRAMES_PER_STRIDE * STRIDES;
    let mut values = Vec::with_capacity(frame_count * skeleton.channel_count());
    let mut near = vec![[0.0f32; 3]; skeleton.joints().len()];
    let mut locals = vec![Quat::IDENTITY; skeleton.joints().len()];
    let pelvis_heights = pelvis_heights();
    for frame in 0..frame_count {
        let stride_time = frame as f32 / FRAMES_PER_STRIDE as f32;
        let pelvis_height = pelvis_heights[frame % FRAMES_PER_STRIDE];
        let root_position = pose_frame(&rig, stride_time, pelvis_height, &mut locals);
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

/// The demo's skeleton alone: the 177 cm humanoid of [`demo_clip`] (21 joints and 5 End
/// Sites, Y up, centimetres, facing +Z), in its T-pose rest with the hips at the origin.
pub fn humanoid_skeleton() -> Skeleton {
    demo_skeleton().0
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

/// The character's left (towards +X at rest) or right.
#[derive(Clone, Copy)]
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

/// Collects joints, parents first.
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

    /// A point of the footprint frame in the unbent walk: x left of the path, y up, z along.
    fn straight(&self, side: Side, local: Vec3) -> Vec3 {
        Vec3::new(self.left, 0.0, self.along) + toe_out(side) * local
    }
}

/// The turn of a foot's toes away from the path.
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
    ) + Vec3::Y * (SWING_LIFT * swing_lift_shape(q));
    let unbend = |point: Vec3| bend(point.z, point.x, point.y);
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
    // The toes leave the floor level and straighten as the foot swings through.
    let toe_bend = -pitch.max(0.0) * (1.0 - smoothstep(q / 0.6));
    let along = footprint.along + (next.along - footprint.along) * blend;
    let foot = heading(along) * toe_out(side) * Quat::from_rotation_x(pitch);
    FootPose {
        ankle,
        foot,
        toe: foot * Quat::from_rotation_x(toe_bend),
    }
}

/// A bump from 0 to 1 and back over the swing, peaking early (at 40%) and flat at both ends.
fn swing_lift_shape(q: f32) -> f32 {
    // q² (1 - q)³ is largest at q = 0.4, where it is 0.16 * 0.216.
    q * q * (1.0 - q).powi(3) / (0.16 * 0.216)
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

/// The pelvis at one moment, all but its height.
struct Pelvis {
    /// Distance walked along the circle.
    along: f32,
    /// Position with height 0.
    ground: Vec3,
    /// World rotation.
    rotation: Quat,
    /// Pelvis yaw, roll and tilt against the path, degrees.
    yaw: f32,
    roll: f32,
    tilt: f32,
}

impl Pelvis {
    fn at(stride_time: f32) -> Pelvis {
        let cycle = TAU * stride_time;
        let along = STRIDE_LENGTH * stride_time;
        let sway = (cycle - TAU * MID_STANCE).cos();
        let yaw = -PELVIS_YAW_DEGREES * cycle.cos();
        let roll = PELVIS_ROLL_DEGREES * (cycle - TAU * 0.18).cos();
        let tilt = PELVIS_TILT_DEGREES + (2.0 * (cycle - TAU * MID_STANCE)).cos();
        Pelvis {
            along,
            ground: bend(along, PELVIS_SWAY * sway, 0.0),
            rotation: heading(along) * yaw_pitch_roll(yaw, tilt, roll),
            yaw,
            roll,
            tilt,
        }
    }

    /// The hip joint of `side` relative to the pelvis centre, in world axes.
    fn hip_offset(&self, side: Side) -> Vec3 {
        self.rotation * Vec3::new(side.sign() * HIP_HALF_WIDTH, -HIP_DROP, 0.0)
    }
}

/// Stride fraction since the last heel strike of `side`.
fn gait_phase(side: Side, stride_time: f32) -> f32 {
    (stride_time - side.phase()).rem_euclid(1.0)
}

/// The longest hip-to-ankle distance allowed for a foot at stride fraction `p`, as a fraction
/// of the leg: just short of straight when landing, a knee bent about 7 degrees in mid
/// stance, and bending towards toe off.
fn leg_reach(p: f32) -> f32 {
    if !(FOOT_FLAT..=TOE_OFF).contains(&p) {
        MAX_REACH
    } else if p < PRE_SWING {
        STANCE_REACH
    } else {
        let bend = smoothstep((p - PRE_SWING) / (TOE_OFF - PRE_SWING));
        STANCE_REACH + (TOE_OFF_REACH - STANCE_REACH) * bend
    }
}

/// Pelvis height for each frame of a stride (every stride is the same, turned).
///
/// For each frame, the limit is the highest pelvis that lets every foot on the floor (and every
/// foot about to land) be reached with the knee bent as [`leg_reach`] says. That limit dips
/// sharply at double support, when both feet are far from under the hips; smoothed round the
/// stride and kept under the limit, it gives a bob that is lowest at double support.
fn pelvis_heights() -> Vec<f32> {
    let limits: Vec<f32> = (0..FRAMES_PER_STRIDE)
        .map(|frame| {
            let stride_time = frame as f32 / FRAMES_PER_STRIDE as f32;
            let pelvis = Pelvis::at(stride_time);
            Side::BOTH
                .into_iter()
                .filter(|&side| {
                    let p = gait_phase(side, stride_time);
                    !(TOE_OFF..=LANDING).contains(&p)
                })
                .map(|side| {
                    let ankle = foot_pose(side, stride_time).ankle;
                    let hip = pelvis.ground + pelvis.hip_offset(side);
                    let horizontal = (ankle - hip).with_y(0.0).length_squared();
                    let p = gait_phase(side, stride_time);
                    let reach = leg_reach(p) * (THIGH + SHIN);
                    ankle.y + (reach * reach - horizontal).max(0.0).sqrt() - hip.y
                })
                .fold(f32::INFINITY, f32::min)
        })
        .collect();
    // A morphological opening keeps the broad highs and rounds off the sharp dips; it is then
    // blurred, and wherever the blur rose above the limits a smooth dent takes it back down.
    let eroded = filter_around(&limits, HEIGHT_OPENING_FRAMES, f32::min);
    let opened = filter_around(&eroded, HEIGHT_OPENING_FRAMES, f32::max);
    let smoothed = blur_around(&opened, HEIGHT_SMOOTHING_PASSES);
    let excess: Vec<f32> = smoothed
        .iter()
        .zip(&limits)
        .map(|(height, limit)| (height - limit).max(0.0))
        .collect();
    let dent = blur_around(
        &filter_around(&excess, HEIGHT_DENT_FRAMES, f32::max),
        HEIGHT_SMOOTHING_PASSES,
    );
    let dented: Vec<f32> = smoothed
        .iter()
        .zip(&dent)
        .map(|(height, dent)| height - dent)
        .collect();
    let left_over = dented
        .iter()
        .zip(&limits)
        .map(|(height, limit)| height - limit)
        .fold(0.0, f32::max);
    dented.iter().map(|height| height - left_over).collect()
}

/// `combine` (min or max) of the values within `reach` frames either side; values wrap round.
fn filter_around(values: &[f32], reach: isize, combine: fn(f32, f32) -> f32) -> Vec<f32> {
    let count = values.len() as isize;
    (0..count)
        .map(|index| {
            (-reach..=reach)
                .map(|shift| values[(index + shift).rem_euclid(count) as usize])
                .reduce(combine)
                .unwrap_or_default()
        })
        .collect()
}

/// `passes` of a small Gaussian blur (standard deviation one frame) of values that wrap round.
fn blur_around(values: &[f32], passes: usize) -> Vec<f32> {
    (0..passes).fold(values.to_vec(), |values, _| blur_once(&values))
}

/// One pass of [`blur_around`].
fn blur_once(values: &[f32]) -> Vec<f32> {
    const WEIGHTS: [f32; 7] = [0.006, 0.061, 0.242, 0.382, 0.242, 0.061, 0.006];
    let count = values.len() as isize;
    (0..count)
        .map(|index| {
            WEIGHTS
                .iter()
                .zip(-3isize..)
                .map(|(weight, shift)| weight * values[(index + shift).rem_euclid(count) as usize])
                .sum()
        })
        .collect()
}

/// Fills `locals` with every joint's local rotation at `stride_time`, the pelvis centre at
/// `pelvis_height`, and returns the root position.
fn pose_frame(rig: &Rig, stride_time: f32, pelvis_height: f32, locals: &mut [Quat]) -> Vec3 {
    let cycle = TAU * stride_time;
    let pelvis = Pelvis::at(stride_time);
    let along = pelvis.along;
    let root = pelvis.ground + Vec3::Y * pelvis_height;
    let hips = pelvis.rotation;
    let (pelvis_yaw, pelvis_roll, pelvis_tilt) = (pelvis.yaw, pelvis.roll, pelvis.tilt);
    locals[rig.hips] = hips;

    // Legs: IK to where the feet are.
    for (side, limb) in Side::BOTH.into_iter().zip(rig.legs) {
        let [up_leg, leg, ankle_joint, toe_joint] = limb.0;
        let foot = foot_pose(side, stride_time);
        let hip = root + pelvis.hip_offset(side);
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
        let swing = 2.0 + ARM_SWING_DEGREES * forward;
        let left_side = [
            yaw_pitch_roll(-2.0 * forward, 0.0, -6.0),
            Quat::from_rotation_x(-swing.to_radians()) * Quat::from_rotation_z(-78f32.to_radians()),
            Quat::from_rotation_y(
                -(ELBOW_BEND_DEGREES + ELBOW_SWING_DEGREES * forward).to_radians(),
            ),
            yaw_pitch_roll(-10.0, 0.0, -3.0),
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

/// The demo walk with its left forearm's first rotation channel a whole turn up from frame 10
/// on (the same poses, one Euler flip), and that channel's column.
#[cfg(test)]
pub(crate) fn demo_with_a_flip() -> (Clip, usize) {
    let clip = demo_clip();
    let channels = clip.motion.channel_count();
    let forearm = clip.skeleton.find("LeftForeArm").expect("a forearm");
    let (column, _) = clip
        .skeleton
        .rotation_channels(forearm)
        .next()
        .expect("a rotation");
    let mut values = clip.motion.values().to_vec();
    for frame in 10..clip.motion.frame_count() {
        values[frame * channels + column] += 360.0;
    }
    let motion = crate::motion::Motion::new(clip.motion.frame_time_secs(), channels, values)
        .expect("whole rows");
    (
        Clip::new(clip.skeleton, motion).expect("the same layout"),
        column,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::pose::{ForwardKinematics, Pose, PositionChannels};

    /// World positions of every joint, frame by frame, and the pelvis' facing (+Z of Hips).
    fn walk(clip: &Clip) -> (Vec<Vec<Vec3>>, Vec<Vec3>) {
        let mut fk = ForwardKinematics::new(&clip.skeleton, PositionChannels::Replace);
        let mut pose = Pose::default();
        (0..clip.motion.frame_count())
            .map(|frame| {
                fk.evaluate_frame(&clip.motion, frame, &mut pose);
                let facing = pose.world_from_joint[0].rotation * Vec3::Z;
                (pose.positions().collect(), facing)
            })
            .unzip()
    }

    fn index(clip: &Clip, name: &str) -> usize {
        clip.skeleton
            .find(name)
            .unwrap_or_else(|| panic!("the demo has a joint {name}"))
            .index()
    }

    /// Largest distance any joint moves between two poses.
    fn largest_move(a: &[Vec3], b: &[Vec3]) -> f32 {
        a.iter()
            .zip(b)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0, f32::max)
    }

    /// Runs of consecutive frames (wrapping round the loop) where `on` holds.
    fn runs_around(on: &[bool]) -> Vec<Vec<usize>> {
        let count = on.len();
        let Some(start) = (0..count).find(|&frame| !on[frame]) else {
            return vec![(0..count).collect()];
        };
        let mut runs: Vec<Vec<usize>> = Vec::new();
        let mut current = Vec::new();
        for frame in (start..count).chain(0..start) {
            if on[frame] {
                current.push(frame);
            } else if !current.is_empty() {
                runs.push(std::mem::take(&mut current));
            }
        }
        if !current.is_empty() {
            runs.push(current);
        }
        runs
    }

    #[test]
    fn the_demo_is_a_humanoid_of_human_height() {
        let clip = demo_clip();
        let skeleton = &clip.skeleton;
        let joints = skeleton.joints();
        let end_sites: Vec<&Joint> = joints.iter().filter(|joint| joint.is_end_site).collect();
        assert_eq!(joints.len() - end_sites.len(), 21);
        assert_eq!(end_sites.len(), 5);
        for end_site in &end_sites {
            let parent = skeleton.joint(end_site.parent.expect("End Sites have parents"));
            assert_eq!(end_site.name, format!("{} End", parent.name));
            assert!(end_site.channels.is_empty());
        }
        let root = skeleton.roots().collect::<Vec<_>>();
        assert_eq!(root, vec![JointId(0)]);
        assert_eq!(joints[0].name, "Hips");
        assert_eq!(joints[0].offset, Vec3::ZERO);
        assert_eq!(joints[0].channels.len(), 6);
        assert_eq!(skeleton.rotation_order(JointId(0)), "ZXY");
        for id in skeleton.ids().skip(1) {
            if !skeleton.joint(id).is_end_site {
                assert_eq!(skeleton.joint(id).channels, ROTATIONS.to_vec());
            }
        }
        let height = skeleton.rest_height();
        assert!((170.0..=180.0).contains(&height), "rest height {height}");
        // Y up, facing +Z, left at +X, in a T-pose.
        let rest = skeleton.rest_positions();
        let at = |name: &str| rest[index(&clip, name)];
        assert!(at("Head End").y > at("Hips").y + 70.0);
        assert!(at("LeftToeBase End").z > at("LeftFoot").z + 15.0);
        assert!(at("LeftHand End").x > 80.0 && at("RightHand End").x < -80.0);
        assert!((at("LeftHand End").y - at("LeftArm").y).abs() < 1e-3);
        // Standing on the floor while walking, about as tall as at rest.
        let (positions, _) = walk(&clip);
        let head_top = positions[0][index(&clip, "Head End")].y;
        assert!(
            (height - 12.0..=height).contains(&head_top),
            "head at {head_top}"
        );
    }

    #[test]
    fn the_demo_is_six_seconds_at_sixty_frames_a_second_and_deterministic() {
        let clip = demo_clip();
        assert_eq!(clip.motion.frame_count(), 360);
        assert!((clip.motion.frame_time_secs() - 1.0 / 60.0).abs() < 1e-12);
        assert!((clip.motion.duration_secs() - 6.0).abs() < 1e-9);
        assert_eq!(clip, demo_clip());
    }

    #[test]
    fn the_demo_walk_loops_without_a_jump() {
        let clip = demo_clip();
        let (positions, _) = walk(&clip);
        let last = positions.len() - 1;
        let seam = largest_move(&positions[last], &positions[0]);
        let middle = largest_move(&positions[last / 2], &positions[last / 2 + 1]);
        let largest = positions
            .windows(2)
            .map(|pair| largest_move(&pair[0], &pair[1]))
            .fold(0.0, f32::max);
        assert!(
            seam <= middle * 1.01 + 0.01,
            "seam {seam} cm, mid-clip {middle} cm"
        );
        assert!(seam <= largest, "seam {seam} cm, largest step {largest} cm");

        // Channel values too: only the root's yaw differs, by exactly one turn.
        let motion = &clip.motion;
        let yaw = clip
            .skeleton
            .channel_index(JointId(0), Channel::RotationY)
            .expect("root yaw");
        for channel in 0..motion.channel_count() {
            let value = |frame: usize| motion.frame(frame)[channel];
            let step = (1..=last)
                .map(|frame| (value(frame) - value(frame - 1)).abs())
                .fold(0.0, f32::max);
            let across = value(0) - value(last);
            let across = if channel == yaw {
                assert!(
                    (across + 360.0).abs() < 5.0,
                    "root yaw from {} to {}",
                    value(last),
                    value(0)
                );
                across + 360.0
            } else {
                across
            };
            assert!(
                across.abs() <= step * 1.01 + 1e-3,
                "channel {channel}: {across} across the seam, {step} at most within"
            );
        }
    }

    #[test]
    fn the_channel_curves_have_no_turn_jumps() {
        let clip = demo_clip();
        let motion = &clip.motion;
        for frame in 1..motion.frame_count() {
            for (channel, (now, before)) in motion
                .frame(frame)
                .iter()
                .zip(motion.frame(frame - 1))
                .enumerate()
            {
                // Knees move fastest, up to about 500 degrees a second; a flip of the Euler
                // angles or a wrap by a turn would be far more.
                assert!(
                    (now - before).abs() < 12.0,
                    "frame {frame} channel {channel}: {before} to {now}"
                );
            }
        }
    }

    #[test]
    fn the_feet_touch_the_floor_and_never_sink() {
        let clip = demo_clip();
        let (positions, _) = walk(&clip);
        let mut lowest_foot = f32::INFINITY;
        for frame in &positions {
            for name in ["Foot", "ToeBase", "ToeBase End"] {
                for side in ["Left", "Right"] {
                    lowest_foot = lowest_foot.min(frame[index(&clip, &format!("{side}{name}"))].y);
                }
            }
            let lowest = frame.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
            assert!(lowest > -0.5, "a joint sinks to {lowest} cm");
        }
        assert!(
            lowest_foot.abs() < 0.5,
            "the lowest foot point is at {lowest_foot} cm"
        );
    }

    #[test]
    fn the_stance_foot_stays_planted() {
        let clip = demo_clip();
        let (positions, _) = walk(&clip);
        for side in ["Left", "Right"] {
            let ball = index(&clip, &format!("{side}ToeBase"));
            let on_floor: Vec<bool> = positions.iter().map(|frame| frame[ball].y < 0.5).collect();
            let plants = runs_around(&on_floor);
            assert_eq!(plants.len(), 6, "{side}: one plant a stride");
            for plant in plants {
                // From foot flat to toe off: more than a quarter of the stride.
                assert!(
                    plant.len() >= 15,
                    "{side}: planted only {} frames",
                    plant.len()
                );
                let first = positions[plant[0]][ball];
                for &frame in &plant {
                    let slide = (positions[frame][ball] - first).with_y(0.0).length();
                    assert!(
                        slide < 1.0,
                        "{side} ball slides {slide} cm by frame {frame}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_demo_walks_once_round_a_circle_facing_along_it() {
        let clip = demo_clip();
        let (positions, facings) = walk(&clip);
        let roots: Vec<Vec3> = positions.iter().map(|frame| frame[0].with_y(0.0)).collect();
        assert!(roots[0].length() < 3.0, "starts at {}", roots[0]);
        assert!(
            facings[0].dot(Vec3::Z) > 0.99,
            "starts facing {}",
            facings[0]
        );
        let centre = roots.iter().sum::<Vec3>() / roots.len() as f32;
        let mut turned = 0.0f32;
        let mut path = 0.0;
        for (frame, root) in roots.iter().enumerate() {
            let radius = root.distance(centre);
            assert!(
                (115.0..=125.0).contains(&radius),
                "frame {frame}: {radius} cm from the centre"
            );
            let next = roots[(frame + 1) % roots.len()];
            let (from, to) = (*root - centre, next - centre);
            turned += from.cross(to).y.atan2(from.dot(to));
            path += root.distance(next);
            let tangent = (next - *root).normalize();
            let facing = facings[frame].with_y(0.0).normalize();
            let along_circle = Vec3::Y.cross(from).normalize();
            let facing_off = facing.cross(along_circle).y.asin().to_degrees().abs();
            assert!(
                facing_off < 8.0,
                "frame {frame} faces {facing_off} degrees off the circle"
            );
            assert!(
                tangent.dot(along_circle) > 0.95,
                "frame {frame} walks off the circle"
            );
        }
        assert!(
            (turned.abs() - TAU).abs() < 0.01,
            "turned {} degrees round the centre",
            turned.to_degrees()
        );
        let circumference = TAU * 120.0;
        assert!(
            (path - circumference).abs() < 0.03 * circumference,
            "walked {path} cm"
        );
    }

    /// Knee flexion in degrees at every frame: the angle between thigh and shin.
    fn knee_flexion(clip: &Clip, positions: &[Vec<Vec3>], side: &str) -> Vec<f32> {
        let [hip, knee, ankle] =
            ["UpLeg", "Leg", "Foot"].map(|name| index(clip, &format!("{side}{name}")));
        positions
            .iter()
            .map(|frame| {
                let thigh = (frame[knee] - frame[hip]).normalize();
                let shin = (frame[ankle] - frame[knee]).normalize();
                thigh.dot(shin).clamp(-1.0, 1.0).acos().to_degrees()
            })
            .collect()
    }

    #[test]
    fn the_knees_bend_in_swing_and_nearly_straighten_in_stance() {
        let clip = demo_clip();
        let (positions, _) = walk(&clip);
        for side in ["Left", "Right"] {
            let flexion = knee_flexion(&clip, &positions, side);
            let most = flexion.iter().copied().fold(0.0, f32::max);
            let least = flexion.iter().copied().fold(f32::INFINITY, f32::min);
            assert!(
                (55.0..=75.0).contains(&most),
                "{side} knee bends at most {most} degrees"
            );
            assert!(
                least < 20.0,
                "{side} knee never straightens below {least} degrees"
            );
        }
    }

    #[test]
    fn the_arms_hang_and_swing_against_the_legs() {
        let clip = demo_clip();
        let (positions, facings) = walk(&clip);
        for side in ["Left", "Right"] {
            let [shoulder, hand, ankle] =
                ["Arm", "Hand", "Foot"].map(|name| index(&clip, &format!("{side}{name}")));
            let (mut hand_ahead, mut foot_ahead) = (Vec::new(), Vec::new());
            for (frame, facing) in positions.iter().zip(&facings) {
                let drop = frame[shoulder].y - frame[hand].y;
                assert!(drop > 45.0, "{side} hand only {drop} cm below the shoulder");
                let forward = facing.with_y(0.0).normalize();
                hand_ahead.push((frame[hand] - frame[0]).dot(forward));
                foot_ahead.push((frame[ankle] - frame[0]).dot(forward));
            }
            let mean = |values: &[f32]| values.iter().sum::<f32>() / values.len() as f32;
            let (hand_mean, foot_mean) = (mean(&hand_ahead), mean(&foot_ahead));
            let covariance: f32 = hand_ahead
                .iter()
                .zip(&foot_ahead)
                .map(|(hand, foot)| (hand - hand_mean) * (foot - foot_mean))
                .sum();
            let spread = |values: &[f32], mean: f32| {
                values
                    .iter()
                    .map(|value| (value - mean).powi(2))
                    .sum::<f32>()
                    .sqrt()
            };
            let correlation =
                covariance / (spread(&hand_ahead, hand_mean) * spread(&foot_ahead, foot_mean));
            assert!(
                correlation < -0.8,
                "{side} hand and foot correlate by {correlation}"
            );
            let swing = hand_ahead.iter().copied().fold(f32::NEG_INFINITY, f32::max)
                - hand_ahead.iter().copied().fold(f32::INFINITY, f32::min);
            assert!(
                (15.0..=45.0).contains(&swing),
                "{side} hand swings {swing} cm"
            );
        }
    }
}

//! Foot clean-up: every contact of a foot pinned where it rests by leg inverse kinematics,
//! blending in and out over a few frames with a smooth ease, written as keys on the leg's
//! channels only (the root and everything else stay as they are), in one undo step.
#![forbid(unsafe_code)]

use glam::Vec3;
use rayon::prelude::*;

use crate::edit::ik::{self, EndOrientation, IkGoal};
use crate::edit::{Document, EditCommand, EditError, Interpolation};
use crate::motion::contacts::{
    ContactReport, ContactSettings, FootContacts, FootPoints, PointContacts,
    find_contacts_and_paths, find_feet, find_foot_points, mean_floor_speed, rest_level,
    vertical_axis,
};
use crate::motion::{ForwardKinematics, JointId, Pose, PositionChannels, Skeleton, UpAxis};

/// Bones above a foot that turn to pin it: the thigh and the shin.
pub const LEG_BONES: usize = 2;

/// Where a contact pins its foot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PinAt {
    /// Where it is on average over the contact.
    #[default]
    Average,
    /// Where it is when the contact starts.
    Start,
}

/// How feet are locked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CleanupSettings {
    /// Frames over which a pin blends in before a contact and out after it (at most
    /// [`crate::edit::MAX_BLEND_FRAMES`]; more counts as that).
    pub blend_frames: usize,
    /// Where each contact pins its foot.
    pub pin: PinAt,
    /// How contacts are found.
    pub contacts: ContactSettings,
    /// After pinning, lift the feet (and their toes) out of the floor by leg inverse
    /// kinematics with the same blends, raising the root where a leg cannot reach. Without
    /// it the root is never touched.
    pub fix_ground: bool,
}

impl Default for CleanupSettings {
    fn default() -> CleanupSettings {
        CleanupSettings {
            blend_frames: 5,
            pin: PinAt::Average,
            contacts: ContactSettings::default(),
            fix_ground: false,
        }
    }
}

/// What locking did to one foot.
#[derive(Clone, Debug, PartialEq)]
pub struct FootCleanup {
    /// The foot.
    pub joint: JointId,
    /// How many contacts it was pinned over.
    pub contacts: usize,
    /// Its mean speed across the floor over its contact frames before, in file units per
    /// second.
    pub sliding_before: f32,
    /// The same after.
    pub sliding_after: f32,
    /// What it did to the foot's toe point, over the toe's own contacts (`None`: no toe
    /// point).
    pub toe: Option<ToeCleanup>,
}

/// What locking a foot did to its toe point.
#[derive(Clone, Debug, PartialEq)]
pub struct ToeCleanup {
    /// The toe point (a toe joint or an End Site).
    pub joint: JointId,
    /// How many contacts it has.
    pub contacts: usize,
    /// Its mean speed across the floor over its contact frames before, in file units per
    /// second.
    pub sliding_before: f32,
    /// The same after.
    pub sliding_after: f32,
}

/// What locking did, per foot.
#[derive(Clone, Debug, PartialEq)]
pub struct CleanupReport {
    /// The character's height, in file units.
    pub height: f32,
    /// Per foot, in the order asked.
    pub feet: Vec<FootCleanup>,
    /// What fixing the ground did, when asked.
    pub ground: Option<GroundFix>,
}

/// What fixing the ground did.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundFix {
    /// The floor's level along the up axis, in file units: the lowest resting level of the
    /// feet and their toes (the report's ground when it has the toes).
    pub floor: f32,
    /// Frames on which a foot or a toe was below the floor before the clean-up (by more than
    /// [`BELOW_FLOOR_SHARE`] of the height).
    pub frames_below_before: usize,
    /// The same after.
    pub frames_below_after: usize,
    /// Frames on which the root was raised because a leg could not lift its foot enough.
    pub root_frames: usize,
}

/// How far under the floor a foot or toe must be to count as below it, as a share of the
/// character's height (0.005: about 1 cm on a person).
pub const BELOW_FLOOR_SHARE: f32 = 0.005;

/// The feet to lock: those found by name, each with its heel and toe point (toes follow
/// their foot, never locked as feet of their own).
pub fn feet_to_lock(skeleton: &Skeleton) -> Vec<FootPoints> {
    find_foot_points(skeleton)
}

/// One foot's pins: per frame, how much the pin holds (0 to 1) and where.
struct FootPins {
    joint: JointId,
    /// `(frame, weight, pinned point)` for every frame a pin reaches, in order, and with
    /// weight 0 the frames just outside each blend, keyed to what they show so that nothing
    /// beyond moves.
    frames: Vec<(usize, f32, Vec3)>,
    /// The rotation channels of the foot and the leg above it.
    channels: Vec<usize>,
}

/// Locks `feet` of the document's character (shown with `up`): every contact pinned, as keys
/// on the legs in one undo step. Frames outside the contacts and their blends keep their
/// values exactly.
pub fn lock_feet(
    document: &mut Document,
    feet: &[FootPoints],
    up: UpAxis,
    settings: &CleanupSettings,
) -> Result<CleanupReport, EditError> {
    // Without keys the document is its capture: no need to bake a copy.
    let (report, paths) = if document.key_count() == 0 && document.pins().is_empty() {
        find_contacts_and_paths(document.captured(), feet, up, &settings.contacts)
    } else {
        find_contacts_and_paths(&document.baked_clip(), feet, up, &settings.contacts)
    };
    lock_spans(document, &report, Some(&paths), up, settings)
}

/// Locks the feet of `report` (contacts found on the document as it is, then perhaps trimmed,
/// added or deleted by the user) over their spans, as keys on the legs in one undo step.
/// `settings.contacts` is not used: the spans are given.
///
/// Poses only the frames the pins reach, and only the feet's chains: forward kinematics of the
/// feet and the joints above them, on the document's rows with its edits.
pub fn lock_contacts(
    document: &mut Document,
    report: &ContactReport,
    up: UpAxis,
    settings: &CleanupSettings,
) -> Result<CleanupReport, EditError> {
    lock_spans(document, report, None, up, settings)
}

/// [`lock_contacts`], with the feet's paths when the contacts were just found on the
/// document as it is (one per foot of `report`, every frame).
fn lock_spans(
    document: &mut Document,
    report: &ContactReport,
    paths: Option<&[Vec<Vec3>]>,
    up: UpAxis,
    settings: &CleanupSettings,
) -> Result<CleanupReport, EditError> {
    let skeleton = document.skeleton().clone();
    let frame_count = document.frame_count();
    // Spans handed in by a user are kept to the clip's frames and its joints.
    let report = ContactReport {
        feet: report
            .feet
            .iter()
            .filter(|foot| foot.joint.index() < skeleton.joints().len())
            .map(|foot| FootContacts {
                spans: within_frames(&foot.spans, frame_count),
                toe: foot
                    .toe
                    .as_ref()
                    .filter(|toe| toe.joint.index() < skeleton.joints().len())
                    .map(|toe| PointContacts {
                        spans: within_frames(&toe.spans, frame_count),
                        ..toe.clone()
                    }),
                ..foot.clone()
            })
            .collect(),
        ..report.clone()
    };
    let joints: Vec<JointId> = report.feet.iter().map(|foot| foot.joint).collect();
    let kinematics = ForwardKinematics::for_joints(&skeleton, PositionChannels::Replace, &joints);
    // Paths found with the contacts serve only if they are the report's, foot for foot.
    let paths = paths.filter(|paths| {
        paths.len() == report.feet.len() && paths.iter().all(|path| path.len() == frame_count)
    });
    let pins = pins_of(document, &kinematics, &report, paths, settings);
    let legs = settings
        .fix_ground
        .then(|| legs_of(document, &skeleton, &report, up));

    // Solve every pinned frame on the clip as it is, in chunks of frames on all cores.
    let mut solved_frames: Vec<usize> = pins
        .iter()
        .flat_map(|foot| foot.frames.iter().map(|&(frame, _, _)| frame))
        .collect();
    // One sorted run a foot: the stable sort merges them.
    solved_frames.sort();
    solved_frames.dedup();
    // Each leg channel's place among the channels keyed.
    let mut slot_of_channel: Vec<Option<usize>> = vec![None; document.channel_count()];
    let mut channels: Vec<(usize, Vec<(usize, f32)>)> = Vec::new();
    for foot in &pins {
        for &channel in &foot.channels {
            slot_of_channel[channel].get_or_insert_with(|| {
                channels.push((channel, Vec::new()));
                channels.len() - 1
            });
        }
    }
    let shared: &Document = document;
    // A few tasks a core: enough to share the work out, few enough to outweigh their set-up.
    let chunk_frames = solved_frames
        .len()
        .div_ceil(4 * rayon::current_num_threads())
        .max(MIN_SOLVE_CHUNK_FRAMES);
    let chunks: Vec<SolvedChunk> = solved_frames
        .par_chunks(chunk_frames)
        .map(|chunk| {
            solve_chunk(
                shared,
                &skeleton,
                kinematics.clone(),
                &pins,
                chunk,
                (&slot_of_channel, channels.len()),
            )
        })
        .collect();
    // Per channel, keys in frame order: the chunks' frames follow each other.
    channels
        .par_iter_mut()
        .enumerate()
        .for_each(|(slot, (_, keys))| {
            keys.reserve_exact(chunks.iter().map(|chunk| chunk.keys[slot].len()).sum());
            for chunk in &chunks {
                keys.extend_from_slice(&chunk.keys[slot]);
            }
        });
    // Where each foot is held, as solved: what the sliding after is measured on, when no foot
    // is above another (whose solve would move it) and nothing moves the legs after.
    let independent = pins.iter().all(|foot| {
        skeleton
            .ancestors(foot.joint)
            .all(|above| pins.iter().all(|other| other.joint != above))
    });
    let held: Option<Vec<Vec<Option<Vec3>>>> = (independent && legs.is_none()).then(|| {
        let mut held: Vec<Vec<Option<Vec3>>> =
            pins.iter().map(|_| vec![None; frame_count]).collect();
        for &(foot, frame, position) in chunks.iter().flat_map(|chunk| &chunk.held) {
            held[foot][frame] = Some(position);
        }
        held
    });
    channels.sort_unstable_by_key(|&(channel, _)| channel);
    let commands: Vec<EditCommand> = channels
        .into_iter()
        .map(|(channel, keys)| EditCommand::SetKeys {
            channel,
            keys: with_holds(document, channel, keys),
            interpolation: Interpolation::Linear,
        })
        .collect();
    let ground = match legs {
        None => {
            if !commands.is_empty() {
                document.apply(EditCommand::Batch(commands))?;
            }
            None
        }
        Some(legs) => {
            // The pins and the lift are one undo step.
            document.begin_group();
            let fixed = if commands.is_empty() {
                Ok(())
            } else {
                document.apply(EditCommand::Batch(commands))
            }
            .and_then(|()| fix_ground(document, &skeleton, &legs, report.height, up, settings));
            document.end_group();
            Some(fixed?)
        }
    };

    // The sliding after, posing only the contact frames and their neighbours.
    let vertical = vertical_axis(up);
    let toes: Vec<JointId> = report
        .feet
        .iter()
        .filter_map(|foot| foot.toe.as_ref().map(|toe| toe.joint))
        .collect();
    let toe_kinematics = ForwardKinematics::for_joints(&skeleton, PositionChannels::Replace, &toes);
    let frame_time_secs = document.captured().motion.frame_time_secs() as f32;
    let shared: &Document = document;
    let feet = report
        .feet
        .par_iter()
        .enumerate()
        .map(|(index, foot)| {
            let mut kinematics = kinematics.clone();
            let mut rows = shared.rows_in_order();
            let (mut row, mut pose) = (Vec::new(), Pose::default());
            let held = held.as_ref().and_then(|held| held.get(index));
            FootCleanup {
                joint: foot.joint,
                contacts: foot.spans.len(),
                sliding_before: foot.sliding,
                sliding_after: mean_floor_speed(
                    |frame| {
                        if let Some(position) =
                            held.and_then(|held| held.get(frame).copied().flatten())
                        {
                            return position;
                        }
                        rows.fill(frame, &mut row);
                        kinematics.evaluate_row(&row, &mut pose);
                        pose.world_from_joint[foot.joint.index()].translation.into()
                    },
                    frame_count,
                    &foot.spans,
                    vertical,
                    frame_time_secs,
                ),
                toe: foot.toe.as_ref().map(|toe| {
                    let mut kinematics = toe_kinematics.clone();
                    ToeCleanup {
                        joint: toe.joint,
                        contacts: toe.spans.len(),
                        sliding_before: toe.sliding,
                        sliding_after: mean_floor_speed(
                            |frame| {
                                rows.fill(frame, &mut row);
                                kinematics.evaluate_row(&row, &mut pose);
                                pose.world_from_joint[toe.joint.index()].translation.into()
                            },
                            frame_count,
                            &toe.spans,
                            vertical,
                            frame_time_secs,
                        ),
                    }
                }),
            }
        })
        .collect();
    Ok(CleanupReport {
        height: report.height,
        feet,
        ground,
    })
}

/// `spans` kept to the first `frame_count` frames, the empty ones left out.
fn within_frames(
    spans: &[std::ops::Range<usize>],
    frame_count: usize,
) -> Vec<std::ops::Range<usize>> {
    spans
        .iter()
        .map(|span| span.start.min(frame_count)..span.end.min(frame_count))
        .filter(|span| !span.is_empty())
        .collect()
}

/// The legs whose feet the ground fix lifts, and the floor, measured before the clean-up.
struct Legs {
    /// Each foot of the report with the toes below it (found by name).
    legs: Vec<(JointId, Vec<JointId>)>,
    /// Forward kinematics of the feet and toes.
    kinematics: ForwardKinematics,
    floor: f32,
    frames_below_before: usize,
}

impl Legs {
    fn joints(&self) -> impl Iterator<Item = JointId> + '_ {
        self.legs
            .iter()
            .flat_map(|(foot, toes)| std::iter::once(*foot).chain(toes.iter().copied()))
    }
}

/// The feet of `report` with their toes, the floor (the lowest resting level of them all, as
/// contacts measure it, and never above the report's ground), and how many frames have one
/// below it.
fn legs_of(document: &Document, skeleton: &Skeleton, report: &ContactReport, up: UpAxis) -> Legs {
    let found = find_feet(skeleton);
    let legs: Vec<(JointId, Vec<JointId>)> = report
        .feet
        .iter()
        .map(|foot| {
            let toes = found
                .iter()
                .copied()
                .filter(|&toe| skeleton.ancestors(toe).any(|above| above == foot.joint))
                .collect();
            (foot.joint, toes)
        })
        .collect();
    let joints: Vec<JointId> = legs
        .iter()
        .flat_map(|(foot, toes)| std::iter::once(*foot).chain(toes.iter().copied()))
        .collect();
    let kinematics = ForwardKinematics::for_joints(skeleton, PositionChannels::Replace, &joints);
    let vertical = vertical_axis(up);
    let paths = heights_of(document, &kinematics, &joints, vertical);
    let floor = paths
        .iter()
        .map(|heights| rest_level_of_heights(heights))
        .fold(report.ground, f32::min);
    let mut legs = Legs {
        legs,
        kinematics,
        floor,
        frames_below_before: 0,
    };
    legs.frames_below_before = count_below(&paths, floor, report.height);
    legs
}

/// Each joint's height along the up axis at every frame of the document.
fn heights_of(
    document: &Document,
    kinematics: &ForwardKinematics,
    joints: &[JointId],
    vertical: usize,
) -> Vec<Vec<f32>> {
    let frame_count = document.frame_count();
    let mut heights: Vec<Vec<f32>> = joints
        .iter()
        .map(|_| Vec::with_capacity(frame_count))
        .collect();
    let mut kinematics = kinematics.clone();
    let mut rows = document.rows_in_order();
    let (mut row, mut pose) = (Vec::new(), Pose::default());
    for frame in 0..frame_count {
        rows.fill(frame, &mut row);
        kinematics.evaluate_row(&row, &mut pose);
        for (path, joint) in heights.iter_mut().zip(joints) {
            path.push(pose.world_from_joint[joint.index()].translation[vertical]);
        }
    }
    heights
}

/// The level heights come down to, as contacts measure it.
fn rest_level_of_heights(heights: &[f32]) -> f32 {
    let points: Vec<Vec3> = heights
        .iter()
        .map(|&height| Vec3::new(0.0, height, 0.0))
        .collect();
    rest_level(&points, 1)
}

/// Frames on which any of the joints is below `floor` by more than [`BELOW_FLOOR_SHARE`].
fn count_below(heights: &[Vec<f32>], floor: f32, height: f32) -> usize {
    let limit = floor - BELOW_FLOOR_SHARE * height;
    let frames = heights.first().map_or(0, Vec::len);
    (0..frames)
        .filter(|&frame| heights.iter().any(|path| path[frame] < limit))
        .count()
}

/// How much of a lift at a frame is kept `distance` frames away with `blend` frames of
/// blending: 1 there, easing to 0 past the blend.
fn lift_weight(distance: usize, blend: usize) -> f32 {
    if distance == 0 {
        1.0
    } else if distance > blend {
        0.0
    } else {
        ease(1.0 - distance as f32 / (blend + 1) as f32)
    }
}

/// The smooth envelope of `need` (per frame, 0 where nothing is needed): at each frame the
/// largest need within the blend, weighted by how far it is.
fn envelope(need: &[f32], blend: usize) -> Vec<f32> {
    let mut lift = vec![0.0f32; need.len()];
    for (frame, &amount) in need.iter().enumerate() {
        if amount <= 0.0 {
            continue;
        }
        let from = frame.saturating_sub(blend);
        let to = (frame + blend + 1).min(need.len());
        for (at, slot) in lift[from..to].iter_mut().enumerate() {
            let weighted = amount * lift_weight((from + at).abs_diff(frame), blend);
            *slot = slot.max(weighted);
        }
    }
    lift
}

/// Lifts the feet and toes of `legs` out of the floor on the document as it is (pinned):
/// each leg by its own inverse kinematics, with a smooth envelope over the blend frames; where
/// a leg cannot reach, the root is raised (its position channel along the up axis) and every
/// leg solved again from there, so that a planted foot stays where it is.
fn fix_ground(
    document: &mut Document,
    skeleton: &Skeleton,
    legs: &Legs,
    height: f32,
    up: UpAxis,
    settings: &CleanupSettings,
) -> Result<GroundFix, EditError> {
    let vertical = vertical_axis(up);
    let up_vector = Vec3::from(match up {
        UpAxis::Y => [0.0, 1.0, 0.0],
        UpAxis::Z => [0.0, 0.0, 1.0],
    });
    let blend = settings.blend_frames.min(crate::edit::MAX_BLEND_FRAMES);
    let frame_count = document.frame_count();
    let joints: Vec<JointId> = legs.joints().collect();
    let heights = heights_of(document, &legs.kinematics, &joints, vertical);
    let limit = legs.floor - BELOW_FLOOR_SHARE * height;
    // Per leg, how far its lowest joint is under the floor where it is below.
    let mut lifts: Vec<Vec<f32>> = Vec::with_capacity(legs.legs.len());
    let mut first = 0;
    for (_, toes) in &legs.legs {
        let own = &heights[first..first + 1 + toes.len()];
        first += 1 + toes.len();
        let need: Vec<f32> = (0..frame_count)
            .map(|frame| {
                let lowest = own
                    .iter()
                    .map(|path| path[frame])
                    .fold(f32::INFINITY, f32::min);
                if lowest < limit {
                    legs.floor - lowest
                } else {
                    0.0
                }
            })
            .collect();
        lifts.push(envelope(&need, blend));
    }
    drop(heights);
    let root_up = skeleton.channel_index(
        JointId::ROOT,
        match up {
            UpAxis::Y => crate::motion::Channel::PositionY,
            UpAxis::Z => crate::motion::Channel::PositionZ,
        },
    );
    // A leg that leaves its foot a quarter of the below-floor margin short (a nearly straight
    // leg's solve misses by a fraction of that) needs the root.
    let reach_tolerance = 0.25 * BELOW_FLOOR_SHARE * height;
    let mut kinematics =
        ForwardKinematics::for_joints(skeleton, PositionChannels::Replace, &joints);
    let (mut row, mut pose) = (Vec::new(), Pose::default());
    let solve_leg = |pose: &Pose, row: &[f32], foot: JointId, target: Vec3| {
        let goal = IkGoal {
            end: foot,
            bones: LEG_BONES,
            target,
            pole: None,
            end_orientation: EndOrientation::Keep,
        };
        ik::solve(skeleton, pose, row, &goal).ok()
    };
    // First the legs alone; what they cannot reach, the root makes up.
    let lifted: Vec<usize> = (0..frame_count)
        .filter(|&frame| lifts.iter().any(|lift| lift[frame] > 0.0))
        .collect();
    let mut keys: Vec<(usize, usize, f32)> = Vec::new();
    let mut root_need = vec![0.0f32; if root_up.is_some() { frame_count } else { 0 }];
    let mut rows = document.rows_in_order();
    for &frame in &lifted {
        rows.fill(frame, &mut row);
        kinematics.evaluate_row(&row, &mut pose);
        for ((foot, _), lift) in legs.legs.iter().zip(&lifts) {
            if lift[frame] <= 0.0 {
                continue;
            }
            let now: Vec3 = pose.world_from_joint[foot.index()].translation.into();
            let target = now + up_vector * lift[frame];
            if let Some(solution) = solve_leg(&pose, &row, *foot, target) {
                let short = (target - solution.end_position)[vertical];
                if short > reach_tolerance && root_up.is_some() {
                    root_need[frame] = root_need[frame].max(short);
                }
                keys.extend(
                    solution
                        .values
                        .into_iter()
                        .map(|(channel, value)| (channel, frame, value)),
                );
            }
        }
    }
    // Where the root rises, every leg is solved again from the raised hips to where its foot
    // should be: lifted, or where it was.
    let root_lift = envelope(&root_need, blend);
    let mut root_frames = 0;
    if let Some(root_channel) = root_up {
        let raised: Vec<usize> = (0..frame_count)
            .filter(|&frame| root_lift[frame] > 0.0)
            .collect();
        root_frames = raised.len();
        let mut rows = document.rows_in_order();
        let mut raised_pose = Pose::default();
        let mut raised_row = Vec::new();
        let mut redone = Vec::new();
        for &frame in &raised {
            rows.fill(frame, &mut row);
            kinematics.evaluate_row(&row, &mut pose);
            raised_row.clone_from(&row);
            raised_row[root_channel] = row[root_channel] + root_lift[frame];
            kinematics.evaluate_row(&raised_row, &mut raised_pose);
            redone.push((root_channel, frame, raised_row[root_channel]));
            for ((foot, _), lift) in legs.legs.iter().zip(&lifts) {
                let now: Vec3 = pose.world_from_joint[foot.index()].translation.into();
                let target = now + up_vector * lift[frame];
                if let Some(solution) = solve_leg(&raised_pose, &raised_row, *foot, target) {
                    redone.extend(
                        solution
                            .values
                            .into_iter()
                            .map(|(channel, value)| (channel, frame, value)),
                    );
                }
            }
        }
        // The raised frames' solutions replace the first ones.
        keys.extend(redone);
    }
    // Edges: the frames just outside each lift keep what they have, so nothing beyond moves.
    let mut edges: Vec<(usize, usize)> = Vec::new();
    let mut edges_of = |lift: &[f32], channels: &[usize]| {
        for frame in 0..lift.len() {
            let inside = lift[frame] > 0.0;
            let before = frame > 0 && lift[frame - 1] > 0.0;
            let after = frame + 1 < lift.len() && lift[frame + 1] > 0.0;
            if !inside && (before || after) {
                edges.extend(channels.iter().map(|&channel| (channel, frame)));
            }
        }
    };
    let leg_channels: Vec<Vec<usize>> = legs
        .legs
        .iter()
        .map(|(foot, _)| skeleton.chain_rotation_columns(*foot, LEG_BONES))
        .collect();
    for (lift, channels) in lifts.iter().zip(&leg_channels) {
        edges_of(lift, channels);
    }
    if let Some(root_channel) = root_up {
        let every: Vec<usize> = std::iter::once(root_channel)
            .chain(leg_channels.iter().flatten().copied())
            .collect();
        edges_of(&root_lift, &every);
    }
    // The last solution for a channel and frame wins; edges only where nothing was solved.
    let mut keyed: std::collections::BTreeMap<(usize, usize), f32> = keys
        .into_iter()
        .map(|(channel, frame, value)| ((channel, frame), value))
        .collect();
    for (channel, frame) in edges {
        if let std::collections::btree_map::Entry::Vacant(entry) = keyed.entry((channel, frame))
            && let Some(value) = document.value_at(channel, frame)
        {
            entry.insert(value);
        }
    }
    // In channel then frame order: one command a channel.
    let mut commands: Vec<EditCommand> = Vec::new();
    for ((channel, frame), value) in keyed {
        match commands.last_mut() {
            Some(EditCommand::SetKeys {
                channel: last,
                keys,
                ..
            }) if *last == channel => keys.push((frame, value)),
            _ => commands.push(EditCommand::SetKeys {
                channel,
                keys: vec![(frame, value)],
                interpolation: Interpolation::Linear,
            }),
        }
    }
    for command in &mut commands {
        if let EditCommand::SetKeys { channel, keys, .. } = command {
            *keys = with_holds(document, *channel, std::mem::take(keys));
        }
    }
    if !commands.is_empty() {
        document.apply(EditCommand::Batch(commands))?;
    }
    let after = heights_of(document, &legs.kinematics, &joints, vertical);
    Ok(GroundFix {
        floor: legs.floor,
        frames_below_before: legs.frames_below_before,
        frames_below_after: count_below(&after, legs.floor, height),
        root_frames,
    })
}

/// The fewest frames one task of the leg solves takes.
const MIN_SOLVE_CHUNK_FRAMES: usize = 1024;

/// Each foot's pins: the pinned point of every contact (from the foot's path over it, one pose
/// per contact frame for all feet) and the weight of every frame the pin reaches.
fn pins_of(
    document: &Document,
    kinematics: &ForwardKinematics,
    report: &ContactReport,
    known_paths: Option<&[Vec<Vec3>]>,
    settings: &CleanupSettings,
) -> Vec<FootPins> {
    let frame_count = document.frame_count();
    let skeleton = document.skeleton();
    let mut found_paths: Vec<Vec<Vec3>>;
    let paths: &[Vec<Vec3>] = match known_paths {
        Some(paths) => paths,
        None => {
            let mut in_contact = vec![false; frame_count];
            for foot in &report.feet {
                for span in &foot.spans {
                    in_contact[span.clone()].fill(true);
                }
            }
            found_paths = report
                .feet
                .iter()
                .map(|_| vec![Vec3::ZERO; frame_count])
                .collect();
            let mut kinematics = kinematics.clone();
            let mut rows = document.rows_in_order();
            let (mut row, mut pose) = (Vec::new(), Pose::default());
            for frame in (0..frame_count).filter(|&frame| in_contact[frame]) {
                rows.fill(frame, &mut row);
                kinematics.evaluate_row(&row, &mut pose);
                for (path, foot) in found_paths.iter_mut().zip(&report.feet) {
                    path[frame] = pose.world_from_joint[foot.joint.index()].translation.into();
                }
            }
            &found_paths
        }
    };
    let blend = settings.blend_frames.min(crate::edit::MAX_BLEND_FRAMES);
    report
        .feet
        .iter()
        .zip(paths)
        .map(|(foot, path)| {
            let mut frames = Vec::new();
            let mut edges = Vec::new();
            for span in &foot.spans {
                let pinned = match settings.pin {
                    PinAt::Start => path[span.start],
                    PinAt::Average => {
                        path[span.clone()].iter().copied().sum::<Vec3>() / span.len() as f32
                    }
                };
                let from = span.start.saturating_sub(blend);
                let to = (span.end + blend).min(frame_count);
                for frame in from..to {
                    let weight = if frame < span.start {
                        ease((frame + 1 - from) as f32 / (span.start - from + 1) as f32)
                    } else if frame >= span.end {
                        ease((to - frame) as f32 / (to - span.end + 1) as f32)
                    } else {
                        1.0
                    };
                    frames.push((frame, weight, pinned));
                }
                if from > 0 {
                    edges.push(from - 1);
                }
                if to < frame_count {
                    edges.push(to);
                }
            }
            // In frame order, one entry a frame: where two contacts' blends meet, the one that
            // holds more. The edges go where no blend reaches.
            frames.sort_by_key(|&(frame, _, _)| frame);
            frames.dedup_by(|later, kept| {
                let same = later.0 == kept.0;
                if same && later.1 > kept.1 {
                    *kept = *later;
                }
                same
            });
            edges.sort_unstable();
            edges.dedup();
            edges.retain(|&edge| {
                frames
                    .binary_search_by_key(&edge, |&(frame, _, _)| frame)
                    .is_err()
            });
            frames.extend(edges.into_iter().map(|edge| (edge, 0.0, Vec3::ZERO)));
            frames.sort_by_key(|&(frame, _, _)| frame);
            FootPins {
                joint: foot.joint,
                frames,
                channels: skeleton.chain_rotation_columns(foot.joint, LEG_BONES),
            }
        })
        .collect()
}

/// The leg solves of the pinned frames in `chunk` (increasing): per keyed channel (its slot
/// in `slot_of_channel`, of `slots`), `(frame, degrees)` in frame order.
fn solve_chunk(
    document: &Document,
    skeleton: &Skeleton,
    mut kinematics: ForwardKinematics,
    pins: &[FootPins],
    chunk: &[usize],
    (slot_of_channel, slots): (&[Option<usize>], usize),
) -> SolvedChunk {
    let mut solved: Vec<Vec<(usize, f32)>> = (0..slots)
        .map(|_| Vec::with_capacity(chunk.len()))
        .collect();
    let mut held = Vec::new();
    let Some(&first) = chunk.first() else {
        return SolvedChunk { keys: solved, held };
    };
    let mut rows = document.rows_in_order();
    let (mut row, mut pose) = (Vec::new(), Pose::default());
    let mut cursors: Vec<usize> = pins
        .iter()
        .map(|foot| foot.frames.partition_point(|&(frame, _, _)| frame < first))
        .collect();
    for &frame in chunk {
        let row = rows.row(frame, &mut row);
        kinematics.evaluate_row(row, &mut pose);
        for (foot_index, (foot, cursor)) in pins.iter().zip(&mut cursors).enumerate() {
            while let Some(&(at, weight, pinned)) = foot.frames.get(*cursor)
                && at == frame
            {
                *cursor += 1;
                let mut put = |channel: usize, value: f32| {
                    if let Some(keys) = slot_of_channel
                        .get(channel)
                        .copied()
                        .flatten()
                        .and_then(|slot| solved.get_mut(slot))
                    {
                        // Later pins of a foot win where two blends overlap.
                        match keys.last_mut() {
                            Some(last) if last.0 == frame => last.1 = value,
                            _ => keys.push((frame, value)),
                        }
                    }
                };
                if weight <= 0.0 {
                    // A blend's outer edge: what the frame shows.
                    for &channel in &foot.channels {
                        put(channel, row[channel]);
                    }
                    continue;
                }
                let goal = IkGoal {
                    end: foot.joint,
                    bones: LEG_BONES,
                    target: ik::soften_reach(&pose, skeleton, foot.joint, LEG_BONES, pinned),
                    pole: None,
                    end_orientation: EndOrientation::Keep,
                };
                // The blends ease the leg's angles from the capture's to the pinned ones (not
                // the target along the way, which would snap a knee straightened out of reach
                // back to its bend in a frame). A foot too near a root to have a leg is left
                // as it is.
                if let Ok(solution) = ik::solve(skeleton, &pose, row, &goal) {
                    if weight >= 1.0 {
                        held.push((foot_index, frame, solution.end_position));
                        for (channel, value) in solution.values {
                            put(channel, value);
                        }
                    } else {
                        for (channel, value) in solution.values {
                            put(channel, row[channel] + weight * (value - row[channel]));
                        }
                    }
                }
            }
        }
    }
    SolvedChunk { keys: solved, held }
}

/// What [`solve_chunk`] found.
struct SolvedChunk {
    /// Per keyed channel, `(frame, degrees)` in frame order.
    keys: Vec<Vec<(usize, f32)>>,
    /// `(foot, frame, position)` of every frame a foot is held fully, where it then is.
    held: Vec<(usize, usize, Vec3)>,
}

/// `keys` (in frame order) of `channel`, with the frames around each run of them keyed to
/// what they show where the channel already has keys, so that the new keys change nothing
/// beyond their runs (the blend edges do that for a channel without keys).
fn with_holds(document: &Document, channel: usize, keys: Vec<(usize, f32)>) -> Vec<(usize, f32)> {
    if document.keys(channel).is_empty() || keys.is_empty() {
        return keys;
    }
    let mut held: Vec<(usize, f32)> = Vec::new();
    let mut run_start = 0;
    for index in 1..=keys.len() {
        let run_ends = index == keys.len() || keys[index].0 != keys[index - 1].0 + 1;
        if run_ends {
            held.extend(document.holding_keys(channel, keys[run_start].0..keys[index - 1].0 + 1));
            run_start = index;
        }
    }
    let mut all = keys;
    all.extend(held);
    // The keys made win over a hold on the same frame: they come first, and the sort is
    // stable.
    all.sort_by_key(|&(frame, _)| frame);
    all.dedup_by_key(|&mut (frame, _)| frame);
    all
}

/// Smooth ease from 0 to 1 (zero slope at both ends).
fn ease(t: f32) -> f32 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::demo_clip;
    use crate::motion::Clip;
    use crate::motion::contacts::find_foot_contacts;

    #[test]
    fn locking_the_demos_feet_changes_only_the_legs_near_their_contacts() {
        let clip = demo_clip();
        let mut document = Document::new(clip.clone());
        let feet = feet_to_lock(&clip.skeleton);
        let names: Vec<&str> = feet
            .iter()
            .map(|foot| clip.skeleton.joint(foot.heel).name.as_str())
            .collect();
        assert_eq!(names, ["LeftFoot", "RightFoot"]);
        let settings = CleanupSettings::default();
        let report = lock_feet(&mut document, &feet, UpAxis::Y, &settings).expect("locks");
        assert!(
            report.feet.iter().all(|foot| foot.contacts >= 2),
            "{report:?}"
        );
        for foot in &report.feet {
            assert!(
                foot.sliding_after <= foot.sliding_before * 0.5 + 1e-3,
                "{foot:?}"
            );
        }
        // Only the legs' rotation channels change, and only on frames a pin reaches.
        let contacts = find_foot_contacts(&clip, &feet, UpAxis::Y, &settings.contacts);
        let reached = |frame: usize| {
            contacts.feet.iter().any(|foot| {
                foot.spans.iter().any(|span| {
                    frame + settings.blend_frames >= span.start
                        && frame < span.end + settings.blend_frames
                })
            })
        };
        let leg_columns: Vec<usize> = [
            "LeftUpLeg",
            "LeftLeg",
            "LeftFoot",
            "RightUpLeg",
            "RightLeg",
            "RightFoot",
        ]
        .iter()
        .flat_map(|name| {
            let joint = clip.skeleton.find(name).expect("a leg joint");
            clip.skeleton
                .rotation_channels(joint)
                .map(|(column, _)| column)
                .collect::<Vec<_>>()
        })
        .collect();
        let after = document.baked_clip();
        let mut changed_frames = 0;
        for frame in 0..clip.motion.frame_count() {
            let (before_row, after_row) = (clip.motion.frame(frame), after.motion.frame(frame));
            for (column, (before, now)) in before_row.iter().zip(after_row).enumerate() {
                if before.to_bits() != now.to_bits() {
                    assert!(
                        leg_columns.contains(&column),
                        "column {column} changed at {frame}"
                    );
                    assert!(
                        reached(frame),
                        "frame {frame} changed, out of every pin's reach"
                    );
                }
            }
            changed_frames += usize::from(before_row != after_row);
        }
        assert!(changed_frames > 0);
        // One undo step gives the capture back.
        assert!(document.undo());
        assert_eq!(
            document.baked_clip().motion.frame(10),
            clip.motion.frame(10)
        );
    }

    /// The demo walk four times over (24 s) with its root lowered by `depth` (centimetres)
    /// over `frames`, so that its feet go through the floor there.
    #[test]
    fn locking_feet_on_keyed_legs_changes_nothing_beyond_the_contacts() {
        let clip = demo_clip();
        let mut document = Document::new(clip.clone());
        let feet = feet_to_lock(&clip.skeleton);
        // Keys already on both thighs, one far from any contact's reach and one near.
        for name in ["LeftUpLeg", "RightUpLeg"] {
            let thigh = clip.skeleton.find(name).expect("a thigh");
            let channel = clip.skeleton.first_channel(thigh);
            for (frame, change) in [(3, 12.0), (47, -9.0), (200, 6.0)] {
                document
                    .apply(EditCommand::SetKey {
                        channel,
                        frame,
                        value: clip.motion.frame(frame)[channel] + change,
                        interpolation: Interpolation::Smooth,
                    })
                    .expect("a key");
            }
        }
        let before = document.baked_clip();
        let settings = CleanupSettings::default();
        let contacts = find_foot_contacts(&before, &feet, UpAxis::Y, &settings.contacts);
        lock_feet(&mut document, &feet, UpAxis::Y, &settings).expect("locks");
        let after = document.baked_clip();
        let reached = |frame: usize| {
            contacts.feet.iter().any(|foot| {
                foot.spans.iter().any(|span| {
                    frame + settings.blend_frames >= span.start
                        && frame < span.end + settings.blend_frames
                })
            })
        };
        let mut kept = 0;
        for frame in (0..clip.motion.frame_count()).filter(|&frame| !reached(frame)) {
            let (was, now) = (before.motion.frame(frame), after.motion.frame(frame));
            for (column, (was, now)) in was.iter().zip(now).enumerate() {
                assert_eq!(
                    was.to_bits(),
                    now.to_bits(),
                    "frame {frame} column {column}"
                );
            }
            kept += 1;
        }
        assert!(kept > 0, "some frames are beyond every contact");
    }

    fn sunk_demo(frames: std::ops::Range<usize>, depth: f32) -> Clip {
        let demo = demo_clip();
        let motion = crate::motion::Motion::new(
            demo.motion.frame_time_secs(),
            demo.motion.channel_count(),
            demo.motion.values().repeat(4),
        )
        .expect("whole frames");
        let mut clip = Clip::new(demo.skeleton, motion).expect("the demo's layout");
        let root_y = clip
            .skeleton
            .channel_index(JointId::ROOT, crate::motion::Channel::PositionY)
            .expect("the demo's root has a height");
        for frame in frames {
            clip.motion.frame_mut(frame)[root_y] -= depth;
        }
        clip
    }

    #[test]
    fn fixing_the_ground_lifts_sunk_feet_by_the_legs_and_leaves_the_root() {
        let clip = sunk_demo(100..114, 6.0);
        let feet = feet_to_lock(&clip.skeleton);
        let root_channels = clip.skeleton.joint(JointId::ROOT).channels.len();
        // Without the fix the root is never touched and nothing reports the floor.
        let mut plain = Document::new(clip.clone());
        let report =
            lock_feet(&mut plain, &feet, UpAxis::Y, &CleanupSettings::default()).expect("locks");
        assert_eq!(report.ground, None);
        let settings = CleanupSettings {
            fix_ground: true,
            ..CleanupSettings::default()
        };
        let mut document = Document::new(clip.clone());
        let report = lock_feet(&mut document, &feet, UpAxis::Y, &settings).expect("locks");
        let ground = report.ground.clone().expect("a ground fix");
        let frames = clip.motion.frame_count();
        assert!(ground.frames_below_before >= 10, "{ground:?}");
        assert!(
            ground.frames_below_after * 50 <= frames,
            "{ground:?} of {frames}"
        );
        assert_eq!(ground.root_frames, 0, "{ground:?}");
        let after = document.baked_clip();
        for frame in 0..frames {
            assert_eq!(
                after.motion.frame(frame)[..root_channels],
                clip.motion.frame(frame)[..root_channels]
            );
        }
        // The feet stay locked.
        for foot in &report.feet {
            assert!(
                foot.sliding_after <= foot.sliding_before * 0.5 + 1e-3,
                "{foot:?}"
            );
        }
        // Pins and lift are one undo step.
        assert!(document.undo());
        assert_eq!(document.key_count(), 0);
    }

    #[test]
    fn a_foot_too_deep_for_its_leg_raises_the_root_there_only() {
        // The hips sunk 110 cm under the floor: more than a leg's 85 cm reach.
        let clip = sunk_demo(200..210, 200.0);
        let feet = feet_to_lock(&clip.skeleton);
        let settings = CleanupSettings {
            fix_ground: true,
            ..CleanupSettings::default()
        };
        let mut document = Document::new(clip.clone());
        let report = lock_feet(&mut document, &feet, UpAxis::Y, &settings).expect("locks");
        let ground = report.ground.expect("a ground fix");
        assert!(ground.root_frames >= 10, "{ground:?}");
        assert!(
            ground.frames_below_after * 50 <= clip.motion.frame_count(),
            "{ground:?}"
        );
        let root_y = clip
            .skeleton
            .channel_index(JointId::ROOT, crate::motion::Channel::PositionY)
            .expect("a root height");
        let after = document.baked_clip();
        let raised: Vec<usize> = (0..clip.motion.frame_count())
            .filter(|&frame| after.motion.frame(frame)[root_y] != clip.motion.frame(frame)[root_y])
            .collect();
        assert!(!raised.is_empty());
        // Only around the sunk frames: the legs' blend, then the root's.
        let blend = settings.blend_frames;
        assert!(
            raised
                .iter()
                .all(|&frame| (200 - 2 * blend..210 + 2 * blend).contains(&frame)),
            "{raised:?}"
        );
    }
}

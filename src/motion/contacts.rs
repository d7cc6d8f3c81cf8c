//! Foot contacts: the frames on which a foot (or a toe) rests on the ground, found from its
//! height above the clip's ground level and its speed across the floor, with thresholds
//! relative to the character's height and in seconds, so that one setting works at any frame
//! rate; and how much each foot slides while it rests. A foot is a heel point (its ankle or
//! foot joint) and a toe point (its toe joint, or its End Site), each with contacts of its own.

use std::ops::Range;

use glam::Vec3;
use rayon::prelude::*;

use crate::motion::{Clip, ForwardKinematics, JointId, Pose, PositionChannels, Skeleton, UpAxis};

/// Frames of forward kinematics one core does at a time when paths are found.
const PATH_CHUNK_FRAMES: usize = 4096;

/// How contacts are found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactSettings {
    /// How high above the ground a resting joint may be, as a share of the character's
    /// height (0.03: about 5 cm on a person).
    pub height_band: f32,
    /// How fast across the floor a resting joint may move, in character heights per second.
    pub speed_limit: f32,
    /// Leaving a contact takes this many times either threshold, so that a joint hovering at
    /// a threshold does not flicker in and out.
    pub hysteresis: f32,
    /// Gaps between two contacts shorter than this are filled, in seconds.
    pub bridge_secs: f64,
    /// Contacts shorter than this many frames are dropped.
    pub min_frames: usize,
}

impl Default for ContactSettings {
    fn default() -> ContactSettings {
        ContactSettings {
            height_band: 0.03,
            speed_limit: 0.15,
            hysteresis: 1.5,
            bridge_secs: 0.05,
            min_frames: 3,
        }
    }
}

/// One foot's contacts: its heel point's, and its toe point's when it has one.
#[derive(Clone, Debug, PartialEq)]
pub struct FootContacts {
    /// The heel point: the ankle or foot joint.
    pub joint: JointId,
    /// The frames it rests on, each a half-open range, in order.
    pub spans: Vec<Range<usize>>,
    /// Its mean speed across the floor over its contact frames, in file units per second
    /// (0 without contacts).
    pub sliding: f32,
    /// The toe point's contacts, found the same way (`None`: the foot has no toe point, or
    /// its toe was not asked for).
    pub toe: Option<PointContacts>,
}

/// The contacts of one point of a foot.
#[derive(Clone, Debug, PartialEq)]
pub struct PointContacts {
    /// The joint (a toe joint or an End Site).
    pub joint: JointId,
    /// The frames it rests on, each a half-open range, in order.
    pub spans: Vec<Range<usize>>,
    /// Its mean speed across the floor over its contact frames, in file units per second.
    pub sliding: f32,
}

impl PointContacts {
    /// How many frames it rests on.
    pub fn contact_frames(&self) -> usize {
        self.spans.iter().map(|span| span.len()).sum()
    }
}

/// A foot as contacts see it: the point it rests on at the back, and the one in front.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FootPoints {
    /// The heel point: the ankle or foot joint, the end of the leg.
    pub heel: JointId,
    /// The toe point: the foot's toe joint, or its End Site when it has no toe joint (as in
    /// Perception Neuron exports); `None` when it has neither.
    pub toe: Option<JointId>,
}

/// Why joints named as feet are not feet.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FootNameError {
    /// No joint has the name.
    #[error("there is no joint named `{0}`")]
    NoJoint(String),
    /// The joint is not named like a foot, an ankle or a toe, nor below one.
    #[error(
        "`{0}` is neither a foot nor a toe (a foot's name holds `foot` or `ankle`, a toe's \
         `toe`, or it lies below a foot)"
    )]
    NotAFoot(String),
}

impl FootContacts {
    /// How many frames it rests on.
    pub fn contact_frames(&self) -> usize {
        self.spans.iter().map(|span| span.len()).sum()
    }

    /// The foot's contacts as a whole (the frames its heel or its toe rests on), each with its
    /// phases in order: heel down, flat (both down), toe down (the heel off). Without a toe
    /// point every contact is one heel phase. Linear in the spans.
    pub fn phases(&self) -> Vec<FootContact> {
        let no_toe = Vec::new();
        let toe = self.toe.as_ref().map_or(&no_toe, |toe| &toe.spans);
        // Walk both sorted span lists at once, frame boundary by frame boundary.
        let mut bounds: Vec<usize> = self
            .spans
            .iter()
            .chain(toe)
            .flat_map(|span| [span.start, span.end])
            .collect();
        bounds.sort_unstable();
        bounds.dedup();
        let (mut heel_at, mut toe_at) = (0, 0);
        let mut contacts: Vec<FootContact> = Vec::new();
        for pair in bounds.windows(2) {
            let (start, end) = (pair[0], pair[1]);
            let down = |spans: &[Range<usize>], at: &mut usize| {
                while *at < spans.len() && spans[*at].end <= start {
                    *at += 1;
                }
                spans.get(*at).is_some_and(|span| span.start <= start)
            };
            let phase = match (down(&self.spans, &mut heel_at), down(toe, &mut toe_at)) {
                (true, true) => FootPhase::Flat,
                (true, false) => FootPhase::Heel,
                (false, true) => FootPhase::Toe,
                (false, false) => continue,
            };
            let joins = contacts
                .last()
                .is_some_and(|contact| contact.frames.end == start);
            if !joins {
                contacts.push(FootContact {
                    frames: start..start,
                    phases: Vec::new(),
                });
            }
            let Some(contact) = contacts.last_mut() else {
                continue;
            };
            contact.frames.end = end;
            match contact.phases.last_mut() {
                Some((last, frames)) if *last == phase => frames.end = end,
                _ => contact.phases.push((phase, start..end)),
            }
        }
        contacts
    }
}

/// Which points of a foot rest on the ground.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FootPhase {
    /// The heel alone: the foot comes down heel first, or has no toe point.
    Heel,
    /// Heel and toe: the foot is flat.
    Flat,
    /// The toe alone: the heel is off, the foot rolls over its toe.
    Toe,
}

/// One contact of a whole foot: the frames its heel or its toe rests on, and its phases.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FootContact {
    /// The frames, a half-open range.
    pub frames: Range<usize>,
    /// Its phases in order, each with its frames; together they cover `frames`.
    pub phases: Vec<(FootPhase, Range<usize>)>,
}

/// The contacts of a clip's feet.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactReport {
    /// The character's height (its rest pose along the up axis), in file units.
    pub height: f32,
    /// The ground's height along the up axis: the lowest level a foot comes down to (each
    /// joint's contacts are measured from its own resting level, an ankle's above a toe's).
    pub ground: f32,
    /// Per foot, in the order asked.
    pub feet: Vec<FootContacts>,
}

/// The feet and toes of `skeleton`, found by name in the styles exporters use (`LeftFoot`,
/// `l_ankle`, `RightToeBase`, `mixamorig:LeftToe_End` is an End Site and left out, `Foot.L`):
/// joints, not End Sites, whose name holds `foot`, `ankle` or `toe` (any case) and not `end`,
/// `nub` or `tip`.
pub fn find_feet(skeleton: &Skeleton) -> Vec<JointId> {
    skeleton
        .ids()
        .filter(|&id| {
            let joint = skeleton.joint(id);
            let name = joint.name.to_ascii_lowercase();
            !joint.is_end_site
                && ["foot", "ankle", "toe"]
                    .iter()
                    .any(|word| name.contains(word))
                && !["end", "nub", "tip"].iter().any(|word| name.contains(word))
        })
        .collect()
}

/// The joints [`find_feet`] finds below the heels of `feet` that are none of their points.
fn other_toes(skeleton: &Skeleton, feet: &[FootPoints]) -> Vec<JointId> {
    let mut is_heel = vec![false; skeleton.joints().len()];
    for foot in feet {
        is_heel[foot.heel.index()] = true;
    }
    let heel_above = nearest_marked_ancestors(skeleton, &is_heel);
    find_feet(skeleton)
        .into_iter()
        .filter(|&id| {
            heel_above[id.index()].is_some() && !feet.iter().any(|foot| foot.toe == Some(id))
        })
        .collect()
}

/// For each joint of `skeleton`, the nearest of its ancestors for which `marked` is true, in
/// one pass over the joints (depth-first order puts each parent first).
fn nearest_marked_ancestors(skeleton: &Skeleton, marked: &[bool]) -> Vec<Option<JointId>> {
    let mut nearest: Vec<Option<JointId>> = vec![None; skeleton.joints().len()];
    for id in skeleton.ids() {
        if let Some(parent) = skeleton.joint(id).parent {
            nearest[id.index()] = if marked[parent.index()] {
                Some(parent)
            } else {
                nearest[parent.index()]
            };
        }
    }
    nearest
}

/// The feet of `skeleton`, each with its heel and toe point, from the joints [`find_feet`]
/// finds: a found joint with no found joint above it is a foot's heel (an ankle, or a foot
/// with no ankle above it); the first found joint below it is its toe point (a toe, or the
/// `Foot` below an `Ankle`), else its first End Site. Linear in joints.
pub fn find_foot_points(skeleton: &Skeleton) -> Vec<FootPoints> {
    let found = find_feet(skeleton);
    let mut marked = vec![false; skeleton.joints().len()];
    for id in &found {
        marked[id.index()] = true;
    }
    let nearest = nearest_marked_ancestors(skeleton, &marked);
    let heels: Vec<JointId> = found
        .iter()
        .copied()
        .filter(|id| nearest[id.index()].is_none())
        .collect();
    toe_points(skeleton, &heels, &found, &nearest)
}

/// Each of `heels` (feet chosen by hand) with its toe point, found as [`find_foot_points`]
/// finds it: the first joint named like a foot or a toe below it, else its first End Site.
pub fn foot_points_of(skeleton: &Skeleton, heels: &[JointId]) -> Vec<FootPoints> {
    let heels: Vec<JointId> = heels
        .iter()
        .copied()
        .filter(|heel| heel.index() < skeleton.joints().len())
        .collect();
    let mut marked = vec![false; skeleton.joints().len()];
    for id in &heels {
        marked[id.index()] = true;
    }
    let nearest = nearest_marked_ancestors(skeleton, &marked);
    toe_points(skeleton, &heels, &find_feet(skeleton), &nearest)
}

/// Each of `heels` with its toe point: the first of `toes` whose nearest marked ancestor (in
/// `nearest`) it is, else the first End Site below it with no other marked joint between.
fn toe_points(
    skeleton: &Skeleton,
    heels: &[JointId],
    toes: &[JointId],
    nearest: &[Option<JointId>],
) -> Vec<FootPoints> {
    let mut toe_of: std::collections::HashMap<JointId, JointId> = Default::default();
    for &toe in toes {
        if let Some(heel) = nearest[toe.index()] {
            toe_of.entry(heel).or_insert(toe);
        }
    }
    for id in skeleton.ids() {
        if skeleton.joint(id).is_end_site
            && let Some(heel) = nearest[id.index()]
        {
            toe_of.entry(heel).or_insert(id);
        }
    }
    heels
        .iter()
        .map(|&heel| FootPoints {
            heel,
            toe: toe_of.get(&heel).copied(),
        })
        .collect()
}

/// The feet named by `names` (as `--feet` gives them), among those [`find_foot_points`]
/// finds: a named heel is that foot with its toe point; a named joint below a heel (a toe, an
/// End Site) is that foot's toe point, never a foot of its own. A name no joint has, or a
/// joint that is neither a foot nor below one, is an error naming it. Feet come in the order
/// first named.
pub fn name_feet(skeleton: &Skeleton, names: &[String]) -> Result<Vec<FootPoints>, FootNameError> {
    let found = find_foot_points(skeleton);
    let mut is_heel = vec![false; skeleton.joints().len()];
    for foot in &found {
        is_heel[foot.heel.index()] = true;
    }
    let heel_above = nearest_marked_ancestors(skeleton, &is_heel);
    // Each foot named, and whether its toe was named.
    let mut feet: Vec<(FootPoints, bool)> = Vec::new();
    for name in names {
        let id = skeleton
            .find(name)
            .ok_or_else(|| FootNameError::NoJoint(name.clone()))?;
        let (heel, toe) = if is_heel[id.index()] {
            (id, None)
        } else if let Some(heel) = heel_above[id.index()] {
            (heel, Some(id))
        } else {
            return Err(FootNameError::NotAFoot(name.clone()));
        };
        let index = match feet.iter().position(|(foot, _)| foot.heel == heel) {
            Some(index) => index,
            None => {
                let points = found.iter().copied().find(|foot| foot.heel == heel);
                feet.push((points.unwrap_or(FootPoints { heel, toe: None }), false));
                feet.len() - 1
            }
        };
        let (foot, toe_named) = &mut feet[index];
        if let Some(toe) = toe
            && !*toe_named
        {
            foot.toe = Some(toe);
            *toe_named = true;
        }
    }
    Ok(feet.into_iter().map(|(foot, _)| foot).collect())
}

/// Where `clip`'s feet rest over the clip, along `up` in file units: the
/// [`ContactReport::ground`] of the joints [`find_feet`] finds, with the default settings;
/// `None` when no joint is named like a foot. What `contacts` and `analyze` report, and what
/// the viewer stands a character on.
pub fn feet_ground_level(clip: &Clip, up: UpAxis) -> Option<f32> {
    let feet = find_foot_points(&clip.skeleton);
    (!feet.is_empty())
        .then(|| find_foot_contacts(clip, &feet, up, &ContactSettings::default()).ground)
}

/// The contacts of `feet` (heel points only) over `clip`, standing it up by `up`. Linear in
/// frames times joints.
pub fn find_contacts(
    clip: &Clip,
    feet: &[JointId],
    up: UpAxis,
    settings: &ContactSettings,
) -> ContactReport {
    let feet: Vec<FootPoints> = feet
        .iter()
        .map(|&heel| FootPoints { heel, toe: None })
        .collect();
    find_foot_contacts(clip, &feet, up, settings)
}

/// The contacts of `feet` over `clip`, heel and toe point each, standing it up by `up`. Linear
/// in frames times joints.
pub fn find_foot_contacts(
    clip: &Clip,
    feet: &[FootPoints],
    up: UpAxis,
    settings: &ContactSettings,
) -> ContactReport {
    find_contacts_and_paths(clip, feet, up, settings).0
}

/// [`find_foot_contacts`], and the path of each foot's heel point of the report (its world
/// position at every frame), for a clean-up that follows.
pub(crate) fn find_contacts_and_paths(
    clip: &Clip,
    feet: &[FootPoints],
    up: UpAxis,
    settings: &ContactSettings,
) -> (ContactReport, Vec<Vec<Vec3>>) {
    let skeleton = &clip.skeleton;
    let motion = &clip.motion;
    let vertical = vertical_axis(up);
    let joint_count = skeleton.joints().len();
    let feet: Vec<FootPoints> = feet
        .iter()
        .filter(|foot| foot.heel.index() < joint_count)
        .map(|foot| FootPoints {
            heel: foot.heel,
            toe: foot.toe.filter(|toe| toe.index() < joint_count),
        })
        .collect();
    // The points followed: every heel, then every toe, then (for the ground only) every
    // other joint below a heel named like a foot or a toe (the other toes of a foot).
    let mut points: Vec<JointId> = feet
        .iter()
        .map(|foot| foot.heel)
        .chain(feet.iter().filter_map(|foot| foot.toe))
        .collect();
    let contact_points = points.len();
    points.extend(other_toes(skeleton, &feet));
    let height = character_height(skeleton, vertical);
    // Every foot's path: one pass of forward kinematics per frame, of the feet and the joints
    // above them only, in chunks of frames on all cores.
    let frames = motion.frame_count();
    let kinematics = ForwardKinematics::for_joints(skeleton, PositionChannels::Replace, &points);
    let chunk_starts: Vec<usize> = (0..frames).step_by(PATH_CHUNK_FRAMES).collect();
    let chunks: Vec<Vec<Vec<Vec3>>> = chunk_starts
        .par_iter()
        .map(|&start| {
            let end = (start + PATH_CHUNK_FRAMES).min(frames);
            let mut kinematics = kinematics.clone();
            let mut pose = Pose::default();
            let mut paths: Vec<Vec<Vec3>> = points
                .iter()
                .map(|_| Vec::with_capacity(end - start))
                .collect();
            for frame in start..end {
                kinematics.evaluate_frame(motion, frame, &mut pose);
                for (path, joint) in paths.iter_mut().zip(&points) {
                    path.push(pose.world_from_joint[joint.index()].translation.into());
                }
            }
            paths
        })
        .collect();
    let mut paths: Vec<Vec<Vec3>> = points.iter().map(|_| Vec::with_capacity(frames)).collect();
    for chunk in chunks {
        for (path, part) in paths.iter_mut().zip(chunk) {
            path.extend_from_slice(&part);
        }
    }
    // Each joint rests at its own level (an ankle above the floor, a toe on it).
    let rest_levels: Vec<f32> = paths
        .par_iter()
        .map(|path| rest_level(path, vertical))
        .collect();
    // The ground is where the joints come down to; an End Site (a toe's tip) is left out,
    // as it is of the joints named like feet.
    let ground = rest_levels
        .iter()
        .zip(&points)
        .filter(|(_, joint)| !skeleton.joint(**joint).is_end_site)
        .map(|(level, _)| *level)
        .fold(f32::INFINITY, f32::min);
    let ground = if ground.is_finite() { ground } else { 0.0 };
    let frame_time_secs = motion.frame_time_secs() as f32;
    let mut points: Vec<Option<PointContacts>> = points[..contact_points]
        .par_iter()
        .zip(&paths)
        .zip(&rest_levels)
        .map(|((&joint, path), &rest)| {
            let speeds = floor_speeds(path, vertical, frame_time_secs);
            let spans = contact_spans(
                path,
                &speeds,
                vertical,
                rest,
                height,
                frame_time_secs,
                settings,
            );
            let sliding = mean_over(&speeds, &spans);
            Some(PointContacts {
                joint,
                spans,
                sliding,
            })
        })
        .collect();
    let mut toes = feet.len()..;
    let feet = feet
        .iter()
        .enumerate()
        .map(|(index, foot)| {
            let heel = points[index].take();
            let toe = foot
                .toe
                .and_then(|_| toes.next())
                .and_then(|at| points[at].take());
            let heel = heel.unwrap_or(PointContacts {
                joint: foot.heel,
                spans: Vec::new(),
                sliding: 0.0,
            });
            FootContacts {
                joint: heel.joint,
                spans: heel.spans,
                sliding: heel.sliding,
                toe,
            }
        })
        .collect();
    let report = ContactReport {
        height,
        ground,
        feet,
    };
    paths.truncate(report.feet.len());
    (report, paths)
}

/// The mean speed across the floor of `joint` over the frames of `spans` of `clip` (shown
/// with `up`), in file units per second: how much it slides while it should rest. Poses only
/// the frames of the spans and their neighbours, and only the joint's chain.
pub fn sliding_over(clip: &Clip, joint: JointId, spans: &[Range<usize>], up: UpAxis) -> f32 {
    let skeleton = &clip.skeleton;
    let motion = &clip.motion;
    if joint.index() >= skeleton.joints().len() || motion.frame_count() == 0 {
        return 0.0;
    }
    let mut kinematics =
        ForwardKinematics::for_joints(skeleton, PositionChannels::Replace, &[joint]);
    let mut pose = Pose::default();
    mean_floor_speed(
        |frame| {
            kinematics.evaluate_frame(motion, frame, &mut pose);
            pose.world_from_joint[joint.index()].translation.into()
        },
        motion.frame_count(),
        spans,
        vertical_axis(up),
        motion.frame_time_secs() as f32,
    )
}

/// The mean speed across the floor over the frames of `spans` (kept to `frame_count`) of a
/// path given by `position_at(frame)`, which is asked only for those frames and their
/// neighbours, in increasing order within each span: the same speeds as the whole path's,
/// central differences inside and one-sided at the ends.
pub(crate) fn mean_floor_speed(
    mut position_at: impl FnMut(usize) -> Vec3,
    frame_count: usize,
    spans: &[Range<usize>],
    vertical: usize,
    frame_time_secs: f32,
) -> f32 {
    let last = frame_count.saturating_sub(1);
    let mut points: Vec<Vec3> = Vec::new();
    let (mut sum, mut count) = (0.0f32, 0usize);
    for span in spans {
        let end = span.end.min(frame_count);
        if span.start >= end {
            continue;
        }
        // The span's frames and one on each side, where there is one.
        let first = span.start.saturating_sub(1);
        points.clear();
        points.extend((first..=end.min(last)).map(&mut position_at));
        for frame in span.start..end {
            let (before, after) = (frame.saturating_sub(1), (frame + 1).min(last));
            let steps = (after - before) as f32;
            sum += if steps == 0.0 || frame_time_secs <= 0.0 {
                0.0
            } else {
                floor_distance(points[before - first], points[after - first], vertical)
                    / (steps * frame_time_secs)
            };
            count += 1;
        }
    }
    if count == 0 { 0.0 } else { sum / count as f32 }
}

/// How far apart two points are across the floor (the up axis left out).
fn floor_distance(a: Vec3, b: Vec3, vertical: usize) -> f32 {
    let mut step = b - a;
    step[vertical] = 0.0;
    step.length()
}

/// The mean of `values` over the frames of `spans` (0 without any).
fn mean_over(values: &[f32], spans: &[Range<usize>]) -> f32 {
    let (sum, count) = spans
        .iter()
        .flat_map(|span| values.get(span.clone()).unwrap_or_default())
        .fold((0.0f32, 0usize), |(sum, count), value| {
            (sum + value, count + 1)
        });
    if count == 0 { 0.0 } else { sum / count as f32 }
}

/// Index of the up axis in a point.
pub(crate) fn vertical_axis(up: UpAxis) -> usize {
    match up {
        UpAxis::Y => 1,
        UpAxis::Z => 2,
    }
}

/// The character's height: its rest pose's extent along the `vertical` axis, in file units
/// (0 for a skeleton without joints).
pub(crate) fn character_height(skeleton: &Skeleton, vertical: usize) -> f32 {
    let rest = skeleton.rest_positions();
    let (low, high) = rest
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(low, high), p| {
            (low.min(p[vertical]), high.max(p[vertical]))
        });
    if rest.is_empty() { 0.0 } else { high - low }
}

/// The level a joint comes down to: a low percentile of its height over the clip, so that one
/// stray frame below the floor does not set it.
pub(crate) fn rest_level(path: &[Vec3], vertical: usize) -> f32 {
    let mut heights: Vec<f32> = path
        .iter()
        .map(|point| point[vertical])
        .filter(|height| height.is_finite())
        .collect();
    if heights.is_empty() {
        return 0.0;
    }
    let index = heights.len() / 50;
    let (_, low, _) = heights.select_nth_unstable_by(index, f32::total_cmp);
    *low
}

/// Speed across the floor at each frame of `path`, in units per second: the central
/// difference inside, one-sided at the ends.
fn floor_speeds(path: &[Vec3], vertical: usize, frame_time_secs: f32) -> Vec<f32> {
    let last = path.len().saturating_sub(1);
    (0..path.len())
        .map(|frame| {
            let (before, after) = (frame.saturating_sub(1), (frame + 1).min(last));
            let steps = (after - before) as f32;
            if steps == 0.0 || frame_time_secs <= 0.0 {
                0.0
            } else {
                floor_distance(path[before], path[after], vertical) / (steps * frame_time_secs)
            }
        })
        .collect()
}

/// The contacts of one joint: in while low and slow enough, out once clearly higher or faster
/// (hysteresis); short gaps filled, short contacts dropped.
fn contact_spans(
    path: &[Vec3],
    speeds: &[f32],
    vertical: usize,
    ground: f32,
    height: f32,
    frame_time_secs: f32,
    settings: &ContactSettings,
) -> Vec<Range<usize>> {
    let band = settings.height_band * height;
    let limit = settings.speed_limit * height;
    let mut spans: Vec<Range<usize>> = Vec::new();
    let mut start: Option<usize> = None;
    for (frame, (point, &speed)) in path.iter().zip(speeds).enumerate() {
        let above = point[vertical] - ground;
        let resting = match start {
            None => above <= band && speed <= limit,
            Some(_) => above <= band * settings.hysteresis && speed <= limit * settings.hysteresis,
        };
        match (resting, start) {
            (true, None) => start = Some(frame),
            (false, Some(from)) => {
                spans.push(from..frame);
                start = None;
            }
            _ => {}
        }
    }
    if let Some(from) = start {
        spans.push(from..path.len());
    }
    let bridge_frames = if frame_time_secs > 0.0 {
        (settings.bridge_secs / f64::from(frame_time_secs)).round() as usize
    } else {
        0
    };
    let mut bridged: Vec<Range<usize>> = Vec::with_capacity(spans.len());
    for span in spans {
        match bridged.last_mut() {
            Some(last) if span.start - last.end <= bridge_frames => last.end = span.end,
            _ => bridged.push(span),
        }
    }
    bridged.retain(|span| span.len() >= settings.min_frames.max(1));
    bridged
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{Channel, Joint, Motion};

    /// A hip 90 up with one foot below it, walking along x in steps: each step rests
    /// `rest_secs` (the foot drifting `drift` units per second) then swings `swing_secs`
    /// (the foot lifted 15 and carried 40 forward), sampled every `frame_time_secs`.
    fn stepping(frame_time_secs: f64, rest_secs: f64, swing_secs: f64, drift: f32) -> Clip {
        let joints = vec![
            Joint {
                name: "Hips".to_owned(),
                parent: None,
                offset: Vec3::ZERO,
                channels: vec![Channel::PositionX, Channel::PositionY, Channel::PositionZ],
                is_end_site: false,
            },
            Joint {
                name: "LeftFoot".to_owned(),
                parent: Some(JointId(0)),
                offset: Vec3::new(0.0, -90.0, 0.0),
                channels: Vec::new(),
                is_end_site: false,
            },
            Joint {
                name: "Head".to_owned(),
                parent: Some(JointId(0)),
                offset: Vec3::new(0.0, 80.0, 0.0),
                channels: Vec::new(),
                is_end_site: false,
            },
        ];
        let skeleton = Skeleton::new(joints).expect("a skeleton");
        let step_secs = rest_secs + swing_secs;
        let duration = step_secs * 4.0;
        let frames = (duration / frame_time_secs).round() as usize;
        let mut values = Vec::with_capacity(frames * 3);
        for frame in 0..frames {
            let time = frame as f64 * frame_time_secs;
            let step = (time / step_secs).floor();
            let into = time - step * step_secs;
            let (x, lift) = if into < rest_secs {
                (step as f32 * 40.0 + drift * into as f32, 0.0)
            } else {
                let swing = ((into - rest_secs) / swing_secs) as f32;
                (
                    step as f32 * 40.0 + drift * rest_secs as f32 + swing * 40.0,
                    15.0 * (swing * std::f32::consts::PI).sin(),
                )
            };
            values.extend([x, 90.0 + lift, 0.0]);
        }
        let motion = Motion::new(frame_time_secs, 3, values).expect("rows");
        Clip::new(skeleton, motion).expect("a clip")
    }

    fn spans_in_secs(report: &ContactReport, frame_time_secs: f64) -> Vec<(f64, f64)> {
        report.feet[0]
            .spans
            .iter()
            .map(|span| {
                (
                    span.start as f64 * frame_time_secs,
                    span.end as f64 * frame_time_secs,
                )
            })
            .collect()
    }

    #[test]
    fn resting_steps_are_contacts_at_any_frame_rate() {
        for frame_time_secs in [1.0 / 30.0, 1.0 / 120.0] {
            let clip = stepping(frame_time_secs, 0.5, 0.5, 0.0);
            let feet = find_feet(&clip.skeleton);
            assert_eq!(feet, vec![JointId(1)]);
            let report = find_contacts(&clip, &feet, UpAxis::Y, &ContactSettings::default());
            assert_eq!(report.height, 170.0);
            assert!(report.ground.abs() < 1e-3);
            let spans = spans_in_secs(&report, frame_time_secs);
            assert_eq!(spans.len(), 4, "{spans:?} at {frame_time_secs}");
            for (index, (start, end)) in spans.iter().enumerate() {
                let rest_start = index as f64;
                assert!((start - rest_start).abs() < 0.1, "{spans:?}");
                assert!((end - (rest_start + 0.5)).abs() < 0.1, "{spans:?}");
            }
            assert!(report.feet[0].sliding < 1.0, "{}", report.feet[0].sliding);
        }
    }

    #[test]
    fn sliding_is_the_mean_speed_over_the_contact_frames() {
        let clip = stepping(1.0 / 60.0, 0.5, 0.5, 12.0);
        let feet = find_feet(&clip.skeleton);
        let report = find_contacts(&clip, &feet, UpAxis::Y, &ContactSettings::default());
        assert_eq!(report.feet[0].spans.len(), 4);
        // 12 units per second, within the speed limit (0.15 x 170 = 25.5).
        assert!(
            (report.feet[0].sliding - 12.0).abs() < 1.5,
            "{}",
            report.feet[0].sliding
        );
    }

    #[test]
    fn a_foot_hovering_at_the_threshold_stays_in_one_contact() {
        // A foot resting, its height jittering around the band's edge (5.1 on 170).
        let mut clip = stepping(1.0 / 60.0, 1.0, 0.5, 0.0);
        let rows = clip.motion.frame_count();
        for frame in 0..60.min(rows) {
            let jitter = if frame % 2 == 0 { 5.0 } else { 5.4 };
            clip.motion.frame_mut(frame)[1] = 90.0 + jitter;
        }
        let feet = find_feet(&clip.skeleton);
        let mut settings = ContactSettings::default();
        let report = find_contacts(&clip, &feet, UpAxis::Y, &settings);
        assert_eq!(report.feet[0].spans[0], 0..report.feet[0].spans[0].end);
        assert!(
            report.feet[0].spans[0].end >= 55,
            "{:?}",
            report.feet[0].spans
        );
        // Without hysteresis the same foot flickers into many short contacts, dropped.
        settings.hysteresis = 1.0;
        settings.bridge_secs = 0.0;
        let flicker = find_contacts(&clip, &feet, UpAxis::Y, &settings);
        assert_ne!(flicker.feet[0].spans, report.feet[0].spans);
    }

    #[test]
    fn feet_and_toes_are_found_by_name_in_every_style() {
        let names = [
            "LeftFoot",
            "mixamorig:RightFoot",
            "l_ankle",
            "RightToeBase",
            "Foot.L",
            "LeftToe_End",
            "LeftHand",
            "toe_nub",
        ];
        let joints = names
            .iter()
            .enumerate()
            .map(|(index, name)| Joint {
                name: (*name).to_owned(),
                parent: (index > 0).then_some(JointId(0)),
                offset: Vec3::Y,
                channels: if index == 0 {
                    vec![Channel::PositionX]
                } else {
                    Vec::new()
                },
                is_end_site: false,
            })
            .collect();
        let skeleton = Skeleton::new(joints).expect("a skeleton");
        let found: Vec<&str> = find_feet(&skeleton)
            .into_iter()
            .map(|id| skeleton.joint(id).name.as_str())
            .collect();
        assert_eq!(
            found,
            [
                "LeftFoot",
                "mixamorig:RightFoot",
                "l_ankle",
                "RightToeBase",
                "Foot.L"
            ]
        );
    }

    /// A skeleton of `(name, parent index)` joints, each with no channels; a name starting
    /// with `End` is an End Site.
    fn skeleton_of(joints: &[(&str, Option<u32>)]) -> Skeleton {
        Skeleton::new(
            joints
                .iter()
                .map(|&(name, parent)| Joint {
                    name: name.to_owned(),
                    parent: parent.map(JointId),
                    offset: Vec3::new(0.0, -10.0, 0.0),
                    channels: Vec::new(),
                    is_end_site: name.starts_with("End"),
                })
                .collect(),
        )
        .expect("a skeleton")
    }

    /// Each foot's heel and toe names.
    fn names(skeleton: &Skeleton, feet: &[FootPoints]) -> Vec<(String, Option<String>)> {
        let name = |id: JointId| skeleton.joint(id).name.clone();
        feet.iter()
            .map(|foot| (name(foot.heel), foot.toe.map(name)))
            .collect()
    }

    fn pair(heel: &str, toe: Option<&str>) -> (String, Option<String>) {
        (heel.to_owned(), toe.map(str::to_owned))
    }

    /// A CMU-style leg (foot, toe, End Site), a Perception Neuron one (a foot with only its
    /// End Site) and a Kinect one (an ankle with a foot below it).
    fn three_styles() -> Skeleton {
        skeleton_of(&[
            ("Hips", None),
            ("LeftUpLeg", Some(0)),
            ("LeftLeg", Some(1)),
            ("LeftFoot", Some(2)),
            ("LeftToeBase", Some(3)),
            ("EndLeftToe", Some(4)),
            ("RightUpLeg", Some(0)),
            ("RightLeg", Some(6)),
            ("RightFoot", Some(7)),
            ("EndRightFoot", Some(8)),
            ("KneeLeft", Some(0)),
            ("AnkleLeft", Some(10)),
            ("FootLeft", Some(11)),
            ("EndFootLeft", Some(12)),
            ("Head", Some(0)),
            ("EndHead", Some(14)),
        ])
    }

    #[test]
    fn each_foot_has_its_heel_and_its_toe_joint_or_end_site() {
        let skeleton = three_styles();
        assert_eq!(
            names(&skeleton, &find_foot_points(&skeleton)),
            [
                pair("LeftFoot", Some("LeftToeBase")),
                pair("RightFoot", Some("EndRightFoot")),
                pair("AnkleLeft", Some("FootLeft")),
            ]
        );
        // Feet chosen by hand get the same toe points; a foot with nothing below has none.
        let heels = [JointId(8), JointId(3), JointId(14)];
        assert_eq!(
            names(&skeleton, &foot_points_of(&skeleton, &heels)),
            [
                pair("RightFoot", Some("EndRightFoot")),
                pair("LeftFoot", Some("LeftToeBase")),
                pair("Head", Some("EndHead")),
            ]
        );
    }

    #[test]
    fn named_toes_are_their_feets_toe_points_and_a_knee_is_an_error() {
        let skeleton = three_styles();
        let named = |list: &[&str]| {
            let list: Vec<String> = list.iter().map(|name| (*name).to_owned()).collect();
            name_feet(&skeleton, &list).map(|feet| names(&skeleton, &feet))
        };
        assert_eq!(
            named(&["LeftFoot", "RightFoot", "LeftToeBase", "EndRightFoot"]),
            Ok(vec![
                pair("LeftFoot", Some("LeftToeBase")),
                pair("RightFoot", Some("EndRightFoot")),
            ])
        );
        // A toe alone brings its foot; a foot alone brings its toe; the End Site below a toe
        // can be named as the toe point instead.
        assert_eq!(
            named(&["FootLeft", "RightFoot", "EndLeftToe"]),
            Ok(vec![
                pair("AnkleLeft", Some("FootLeft")),
                pair("RightFoot", Some("EndRightFoot")),
                pair("LeftFoot", Some("EndLeftToe")),
            ])
        );
        assert_eq!(
            named(&["LeftFoot", "LeftLeg"]),
            Err(FootNameError::NotAFoot("LeftLeg".to_owned()))
        );
        assert_eq!(
            named(&["LeftPaw"]),
            Err(FootNameError::NoJoint("LeftPaw".to_owned()))
        );
    }

    #[test]
    fn a_walks_toes_have_contacts_of_their_own_and_set_the_ground() {
        let clip = crate::demo::demo_clip();
        let feet = find_foot_points(&clip.skeleton);
        let report = find_foot_contacts(&clip, &feet, UpAxis::Y, &ContactSettings::default());
        assert_eq!(report.feet.len(), 2);
        for foot in &report.feet {
            let toe = foot.toe.as_ref().expect("a toe point");
            assert!(toe.spans.len() >= 2, "{toe:?}");
            assert!(toe.contact_frames() > 0 && toe.sliding.is_finite());
        }
        // Asked for the heels alone, the toes are not reported but still set the ground (the
        // level the viewer stands the character on), and the heels' contacts are the same.
        let heels = find_contacts(
            &clip,
            &[feet[0].heel, feet[1].heel],
            UpAxis::Y,
            &ContactSettings::default(),
        );
        assert!(heels.feet.iter().all(|foot| foot.toe.is_none()));
        assert_eq!(report.ground, heels.ground);
        let toe_level = find_contacts(
            &clip,
            &[feet[0].toe.expect("a toe")],
            UpAxis::Y,
            &ContactSettings::default(),
        )
        .ground;
        assert_eq!(report.ground, toe_level.min(report.ground));
        assert_eq!(heels.feet[0].spans, report.feet[0].spans);
    }

    #[test]
    fn a_step_rolls_from_heel_to_flat_to_toe_and_a_foot_without_toe_rests_on_its_heel() {
        let point = |spans: Vec<Range<usize>>| PointContacts {
            joint: JointId(1),
            spans,
            sliding: 0.0,
        };
        let foot = FootContacts {
            joint: JointId(0),
            // Heel down from 10 to 30, then from 60 to 70; the toe from 15 to 40, from 70 to
            // 80 (the next step joins the heel's end), and alone from 90 to 95.
            spans: vec![10..30, 60..70],
            sliding: 0.0,
            toe: Some(point(vec![15..40, 70..80, 90..95])),
        };
        use FootPhase::{Flat, Heel, Toe};
        assert_eq!(
            foot.phases(),
            [
                FootContact {
                    frames: 10..40,
                    phases: vec![(Heel, 10..15), (Flat, 15..30), (Toe, 30..40)],
                },
                FootContact {
                    frames: 60..80,
                    phases: vec![(Heel, 60..70), (Toe, 70..80)],
                },
                FootContact {
                    frames: 90..95,
                    phases: vec![(Toe, 90..95)],
                },
            ]
        );
        let heel_only = FootContacts {
            toe: None,
            ..foot.clone()
        };
        assert_eq!(
            heel_only.phases(),
            [
                FootContact {
                    frames: 10..30,
                    phases: vec![(Heel, 10..30)],
                },
                FootContact {
                    frames: 60..70,
                    phases: vec![(Heel, 60..70)],
                },
            ]
        );
        // A real walk: each contact's phases cover it without gaps.
        let clip = crate::demo::demo_clip();
        let report = find_foot_contacts(
            &clip,
            &find_foot_points(&clip.skeleton),
            UpAxis::Y,
            &ContactSettings::default(),
        );
        for foot in &report.feet {
            let contacts = foot.phases();
            assert!(!contacts.is_empty());
            for contact in &contacts {
                let mut at = contact.frames.start;
                for (_, frames) in &contact.phases {
                    assert_eq!(frames.start, at, "{contact:?}");
                    at = frames.end;
                }
                assert_eq!(at, contact.frames.end, "{contact:?}");
            }
        }
    }
}

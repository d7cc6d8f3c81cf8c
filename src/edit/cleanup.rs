//! Foot clean-up: every contact of a foot pinned where it rests by leg inverse kinematics,
//! blending in and out over a few frames with a smooth ease, written as keys on the leg's
//! channels only (the root and everything else stay as they are), in one undo step.
#![forbid(unsafe_code)]

use glam::Vec3;
use rayon::prelude::*;

use crate::edit::ik::{self, EndOrientation, IkGoal};
use crate::edit::{Document, EditCommand, EditError, Interpolation};
use crate::motion::contacts::{
    ContactReport, ContactSettings, FootContacts, find_contacts_and_paths, find_feet,
    mean_floor_speed, vertical_axis,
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
    /// Frames over which a pin blends in before a contact and out after it.
    pub blend_frames: usize,
    /// Where each contact pins its foot.
    pub pin: PinAt,
    /// How contacts are found.
    pub contacts: ContactSettings,
}

impl Default for CleanupSettings {
    fn default() -> CleanupSettings {
        CleanupSettings {
            blend_frames: 5,
            pin: PinAt::Average,
            contacts: ContactSettings::default(),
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
}

/// What locking did, per foot.
#[derive(Clone, Debug, PartialEq)]
pub struct CleanupReport {
    /// The character's height, in file units.
    pub height: f32,
    /// Per foot, in the order asked.
    pub feet: Vec<FootCleanup>,
}

/// The joints to lock: the feet and ankles found by name (toes follow their foot).
pub fn feet_to_lock(skeleton: &Skeleton) -> Vec<JointId> {
    find_feet(skeleton)
        .into_iter()
        .filter(|&id| !skeleton.joint(id).name.to_ascii_lowercase().contains("toe"))
        .collect()
}

/// One foot's pins: per frame, how much the pin holds (0 to 1) and where.
struct FootPins {
    joint: JointId,
    /// `(frame, weight, pinned point)` for every frame a pin reaches, in order.
    frames: Vec<(usize, f32, Vec3)>,
    /// Frames just outside each blend, keyed back to the capture so that nothing beyond moves.
    edges: Vec<usize>,
}

/// Locks `feet` of the document's character (shown with `up`): every contact pinned, as keys
/// on the legs in one undo step. Frames outside the contacts and their blends keep their
/// values exactly.
pub fn lock_feet(
    document: &mut Document,
    feet: &[JointId],
    up: UpAxis,
    settings: &CleanupSettings,
) -> Result<CleanupReport, EditError> {
    // Without keys the document is its capture: no need to bake a copy.
    let (report, paths) = if document.key_count() == 0 {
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
                spans: foot
                    .spans
                    .iter()
                    .map(|span| span.start.min(frame_count)..span.end.min(frame_count))
                    .filter(|span| !span.is_empty())
                    .collect(),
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

    // Solve every pinned frame on the clip as it is, in chunks of frames on all cores.
    let mut solved_frames: Vec<usize> = pins
        .iter()
        .flat_map(|foot| foot.frames.iter().map(|&(frame, _, _)| frame))
        .collect();
    solved_frames.sort_unstable();
    solved_frames.dedup();
    let shared: &Document = document;
    let chunks: Vec<Vec<(usize, usize, f32)>> = solved_frames
        .par_chunks(SOLVE_CHUNK_FRAMES)
        .map(|chunk| solve_chunk(shared, &skeleton, kinematics.clone(), &pins, chunk))
        .collect();
    // Per channel, keys in frame order; later pins of a foot win where two blends overlap.
    let mut slot_of_channel: Vec<Option<usize>> = vec![None; document.channel_count()];
    let mut channels: Vec<(usize, Vec<(usize, f32)>)> = Vec::new();
    let mut slot = |channel: usize, channels: &mut Vec<(usize, Vec<(usize, f32)>)>| {
        *slot_of_channel[channel].get_or_insert_with(|| {
            channels.push((channel, Vec::new()));
            channels.len() - 1
        })
    };
    for (channel, frame, value) in chunks.into_iter().flatten() {
        let index = slot(channel, &mut channels);
        let keys = &mut channels[index].1;
        match keys.last_mut() {
            Some(last) if last.0 == frame => last.1 = value,
            _ => keys.push((frame, value)),
        }
    }
    // Each blend's outer edges keep the capture, so that nothing past them changes.
    for foot in &pins {
        let leg: Vec<usize> = std::iter::once(foot.joint)
            .chain(skeleton.ancestors(foot.joint))
            .take(LEG_BONES + 1)
            .flat_map(|id| skeleton.rotation_channels(id).map(|(column, _)| column))
            .collect();
        for channel in leg {
            let index = slot(channel, &mut channels);
            let keys = &mut channels[index].1;
            let solved = keys.len();
            for &frame in &foot.edges {
                if keys[..solved]
                    .binary_search_by_key(&frame, |&(at, _)| at)
                    .is_err()
                    && let Some(value) = document.value_at(channel, frame)
                {
                    keys.push((frame, value));
                }
            }
            // Solved keys and the edges added, each in order: one merge.
            keys.sort_by_key(|&(frame, _)| frame);
        }
    }
    channels.sort_unstable_by_key(|&(channel, _)| channel);
    let commands: Vec<EditCommand> = channels
        .into_iter()
        .flat_map(|(channel, keys)| {
            keys.into_iter()
                .map(move |(frame, value)| EditCommand::SetKey {
                    channel,
                    frame,
                    value,
                    interpolation: Interpolation::Linear,
                })
        })
        .collect();
    if !commands.is_empty() {
        document.apply(EditCommand::Batch(commands))?;
    }

    // The sliding after, posing only the contact frames and their neighbours.
    let vertical = vertical_axis(up);
    let frame_time_secs = document.captured().motion.frame_time_secs() as f32;
    let shared: &Document = document;
    let feet = report
        .feet
        .par_iter()
        .map(|foot| {
            let mut kinematics = kinematics.clone();
            let mut rows = shared.rows_in_order();
            let (mut row, mut pose) = (Vec::new(), Pose::default());
            FootCleanup {
                joint: foot.joint,
                contacts: foot.spans.len(),
                sliding_before: foot.sliding,
                sliding_after: mean_floor_speed(
                    |frame| {
                        rows.fill(frame, &mut row);
                        kinematics.evaluate_row(&row, &mut pose);
                        pose.world_from_joint[foot.joint.index()].translation.into()
                    },
                    frame_count,
                    &foot.spans,
                    vertical,
                    frame_time_secs,
                ),
            }
        })
        .collect();
    Ok(CleanupReport {
        height: report.height,
        feet,
    })
}

/// Frames one task of the leg solves takes: enough to outweigh its set-up.
const SOLVE_CHUNK_FRAMES: usize = 2048;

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
    let blend = settings.blend_frames;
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
            // In frame order; where two blends overlap, the later contact's comes last.
            frames.sort_by_key(|&(frame, _, _)| frame);
            edges.sort_unstable();
            edges.dedup();
            FootPins {
                joint: foot.joint,
                frames,
                edges,
            }
        })
        .collect()
}

/// The leg solves of the pinned frames in `chunk` (increasing): `(channel, frame, degrees)`
/// in the order solved.
fn solve_chunk(
    document: &Document,
    skeleton: &Skeleton,
    mut kinematics: ForwardKinematics,
    pins: &[FootPins],
    chunk: &[usize],
) -> Vec<(usize, usize, f32)> {
    let Some(&first) = chunk.first() else {
        return Vec::new();
    };
    let mut rows = document.rows_in_order();
    let (mut row, mut pose) = (Vec::new(), Pose::default());
    let mut cursors: Vec<usize> = pins
        .iter()
        .map(|foot| foot.frames.partition_point(|&(frame, _, _)| frame < first))
        .collect();
    let mut solved = Vec::with_capacity(chunk.len() * pins.len() * 3 * (LEG_BONES + 1));
    for &frame in chunk {
        rows.fill(frame, &mut row);
        kinematics.evaluate_row(&row, &mut pose);
        for (foot, cursor) in pins.iter().zip(&mut cursors) {
            while let Some(&(at, weight, pinned)) = foot.frames.get(*cursor)
                && at == frame
            {
                *cursor += 1;
                let now: Vec3 = pose.world_from_joint[foot.joint.index()].translation.into();
                let goal = IkGoal {
                    end: foot.joint,
                    bones: LEG_BONES,
                    target: now.lerp(pinned, weight),
                    pole: None,
                    end_orientation: EndOrientation::Keep,
                };
                // A foot too near a root to have a leg is left as it is.
                if let Ok(solution) = ik::solve(skeleton, &pose, &row, &goal) {
                    solved.extend(
                        solution
                            .values
                            .into_iter()
                            .map(|(channel, value)| (channel, frame, value)),
                    );
                }
            }
        }
    }
    solved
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
    use crate::motion::contacts::find_contacts;

    #[test]
    fn locking_the_demos_feet_changes_only_the_legs_near_their_contacts() {
        let clip = demo_clip();
        let mut document = Document::new(clip.clone());
        let feet = feet_to_lock(&clip.skeleton);
        let names: Vec<&str> = feet
            .iter()
            .map(|&id| clip.skeleton.joint(id).name.as_str())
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
        let contacts = find_contacts(&clip, &feet, UpAxis::Y, &settings.contacts);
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
}

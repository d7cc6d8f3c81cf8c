//! Foot clean-up: every contact of a foot pinned where it rests by leg inverse kinematics,
//! blending in and out over a few frames with a smooth ease, written as keys on the leg's
//! channels only (the root and everything else stay as they are), in one undo step.
#![forbid(unsafe_code)]

use std::collections::BTreeMap;

use glam::Vec3;

use crate::edit::ik::{self, EndOrientation, IkGoal};
use crate::edit::{Document, EditCommand, EditError, Interpolation};
use crate::motion::contacts::{
    ContactReport, ContactSettings, FootContacts, find_contacts, find_feet, sliding_over,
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
    let report = find_contacts(&document.baked_clip(), feet, up, &settings.contacts);
    lock_contacts(document, &report, up, settings)
}

/// Locks the feet of `report` (contacts found on the document as it is, then perhaps trimmed,
/// added or deleted by the user) over their spans, as keys on the legs in one undo step.
/// `settings.contacts` is not used: the spans are given.
pub fn lock_contacts(
    document: &mut Document,
    report: &ContactReport,
    up: UpAxis,
    settings: &CleanupSettings,
) -> Result<CleanupReport, EditError> {
    let clip = document.baked_clip();
    let skeleton = clip.skeleton.clone();
    let frame_count = clip.motion.frame_count();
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
    let mut kinematics = ForwardKinematics::new(&skeleton, PositionChannels::Replace);
    let mut pose = Pose::default();
    // Each foot's path, for the pinned points.
    let mut paths: Vec<Vec<Vec3>> = report
        .feet
        .iter()
        .map(|_| Vec::with_capacity(frame_count))
        .collect();
    for frame in 0..frame_count {
        kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
        for (path, foot) in paths.iter_mut().zip(&report.feet) {
            path.push(pose.world_from_joint[foot.joint.index()].translation.into());
        }
    }
    let blend = settings.blend_frames;
    let pins: Vec<FootPins> = report
        .feet
        .iter()
        .zip(&paths)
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
            FootPins {
                joint: foot.joint,
                frames,
                edges,
            }
        })
        .collect();

    // Solve every pinned frame on the clip as it is; later pins of a foot win where two
    // blends overlap.
    let mut keys: BTreeMap<(usize, usize), f32> = BTreeMap::new();
    let mut solved_frames: Vec<usize> = pins
        .iter()
        .flat_map(|foot| foot.frames.iter().map(|&(frame, _, _)| frame))
        .collect();
    solved_frames.sort_unstable();
    solved_frames.dedup();
    let mut cursors = vec![0usize; pins.len()];
    for &frame in &solved_frames {
        let row = clip.motion.frame(frame);
        kinematics.evaluate_row(row, &mut pose);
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
                if let Ok(solution) = ik::solve(&skeleton, &pose, row, &goal) {
                    for (channel, value) in solution.values {
                        keys.insert((channel, frame), value);
                    }
                }
            }
        }
    }
    // Each blend's outer edges keep the capture, so that nothing past them changes.
    let leg_channels = |joint: JointId| -> Vec<usize> {
        std::iter::once(joint)
            .chain(skeleton.ancestors(joint))
            .take(LEG_BONES + 1)
            .flat_map(|id| skeleton.rotation_channels(id).map(|(column, _)| column))
            .collect()
    };
    for foot in &pins {
        let channels = leg_channels(foot.joint);
        for &frame in &foot.edges {
            for &channel in &channels {
                keys.entry((channel, frame))
                    .or_insert_with(|| clip.motion.frame(frame)[channel]);
            }
        }
    }
    let commands: Vec<EditCommand> = keys
        .into_iter()
        .map(|((channel, frame), value)| EditCommand::SetKey {
            channel,
            frame,
            value,
            interpolation: Interpolation::Linear,
        })
        .collect();
    if !commands.is_empty() {
        document.apply(EditCommand::Batch(commands))?;
    }

    let after = document.baked_clip();
    let feet = report
        .feet
        .iter()
        .map(|foot| FootCleanup {
            joint: foot.joint,
            contacts: foot.spans.len(),
            sliding_before: foot.sliding,
            sliding_after: sliding_over(&after, foot.joint, &foot.spans, up),
        })
        .collect();
    Ok(CleanupReport {
        height: report.height,
        feet,
    })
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

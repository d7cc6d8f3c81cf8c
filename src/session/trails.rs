//! Trails and ghosts in the session: the View options, the points each character's trails pass
//! through (kept between frames and worked out only for frames not seen yet, or again after an
//! edit or a change in how the character is placed), and the ghosts' poses.
#![forbid(unsafe_code)]

use std::collections::BTreeMap;

use glam::Vec3;

use crate::motion::{ForwardKinematics, JointId, Pose, PositionChannels, Skeleton};
use crate::scene::trails::{
    GhostSettings, TrailJoints, TrailSettings, ghost_color, ghost_frames, trail_frames,
    trail_instances,
};
use crate::scene::{Character, LimbInstance, ghost_limbs};
use crate::session::{CharacterState, Session};

/// The most joints one character's trails follow.
const MAX_TRAIL_JOINTS: usize = 8;

/// Both hands and both feet of `skeleton`, found by name: joints (not End Sites) named like a
/// hand or wrist, or a foot or ankle, with no such joint above them (so a hand's fingers and a
/// foot's toes are left out).
pub fn hands_and_feet(skeleton: &Skeleton) -> Vec<JointId> {
    let is_limb_end = |joint: JointId| {
        let data = skeleton.joint(joint);
        let name = crate::motion::compare::comparable_name(&data.name);
        !data.is_end_site
            && ["hand", "wrist", "foot", "ankle"]
                .iter()
                .any(|word| name.contains(word))
            && !["end", "nub", "tip", "finger", "thumb", "index", "toe"]
                .iter()
                .any(|word| name.contains(word))
    };
    // One pass, parents before children: whether each joint is, or is below, a limb's end.
    let mut at_or_below = vec![false; skeleton.joints().len()];
    let mut found = Vec::new();
    for joint in skeleton.ids() {
        let below = skeleton
            .joint(joint)
            .parent
            .is_some_and(|parent| at_or_below.get(parent.index()).copied().unwrap_or(false));
        let end = is_limb_end(joint);
        if end && !below && found.len() < MAX_TRAIL_JOINTS {
            found.push(joint);
        }
        at_or_below[joint.index()] = below || end;
    }
    found
}

/// What a character's trail points were worked out for: the document and its revision, how
/// the character is placed, and the joints.
#[derive(Clone, Debug, PartialEq)]
struct TrailKey {
    document: u64,
    revision: u64,
    placement: [u32; 4],
    up: crate::scene::UpAxis,
    joints: Vec<JointId>,
}

/// Joints found by name: for which document, skeleton revision and rule, the names asked
/// for, and the joints.
type FoundJoints = ((u64, u64, TrailJoints), Vec<String>, Vec<JointId>);

/// A character's trail points, by frame: each followed joint's position on stage.
#[derive(Clone, Debug, Default)]
pub struct TrailCache {
    key: Option<TrailKey>,
    kinematics: Option<ForwardKinematics>,
    points: BTreeMap<usize, Vec<Vec3>>,
    /// The joints found by name, for the document, skeleton revision and rule (with the
    /// names asked for) they were found with.
    found: Option<FoundJoints>,
    /// How many frames the last call worked out (the others were kept).
    pub(super) frames_worked_out: usize,
}

impl CharacterState {
    /// The joints this character's trails follow under `settings`, with `selected` the joint
    /// selected in it: those found by name are kept in `cache` for the skeleton they were
    /// found in, so that a frame does not search the skeleton again.
    fn trail_joints(
        &self,
        settings: &TrailSettings,
        selected: Option<JointId>,
        names: &[String],
        cache: &mut TrailCache,
    ) -> Vec<JointId> {
        let skeleton = self.document.skeleton();
        let by_name = match settings.joints {
            TrailJoints::Selected => {
                return selected
                    .filter(|joint| joint.index() < skeleton.joints().len())
                    .into_iter()
                    .collect();
            }
            TrailJoints::Named => names,
            TrailJoints::HandsAndFeet => &[],
        };
        let wanted = (
            self.document.id(),
            self.document.structure_revision(),
            settings.joints,
        );
        if let Some((found_for, found_names, found)) = &cache.found
            && *found_for == wanted
            && found_names.as_slice() == by_name
        {
            return found.clone();
        }
        let found: Vec<JointId> = match settings.joints {
            TrailJoints::Named => names
                .iter()
                .filter_map(|name| self.document.find_joint(name))
                .take(MAX_TRAIL_JOINTS)
                .collect(),
            _ => hands_and_feet(skeleton),
        };
        cache.found = Some((wanted, by_name.to_vec(), found.clone()));
        found
    }

    /// Adds this character's trails at `frame` to `out`.
    fn trail_instances(
        &mut self,
        settings: &TrailSettings,
        (selected, names): (Option<JointId>, &[String]),
        frame: usize,
        row: &mut Vec<f32>,
        out: &mut Vec<LimbInstance>,
    ) {
        let mut cache = std::mem::take(&mut self.trails);
        let joints = self.trail_joints(settings, selected, names, &mut cache);
        if joints.is_empty() {
            self.trails = cache;
            return;
        }
        let key = TrailKey {
            document: self.document.id(),
            revision: self.document.revision(),
            placement: [
                self.display_scale.to_bits(),
                self.side_offset.to_bits(),
                self.vertical_offset.to_bits(),
                u32::from(self.in_place),
            ],
            up: self.up,
            joints: joints.clone(),
        };
        if cache.key.as_ref() != Some(&key) {
            cache.points.clear();
            // In place moves a pose by its roots' anchors, which the joints followed may not
            // be below: then every joint is worked out.
            cache.kinematics = Some(if self.in_place {
                ForwardKinematics::new(self.document.skeleton(), PositionChannels::Replace)
            } else {
                ForwardKinematics::for_joints(
                    self.document.skeleton(),
                    PositionChannels::Replace,
                    &joints,
                )
            });
            cache.key = Some(key);
        }
        let frames = trail_frames(
            settings.frames_each_side,
            frame,
            self.document.frame_count(),
        );
        // Only the frames drawn are kept.
        cache
            .points
            .retain(|frame, _| frames.binary_search(frame).is_ok());
        let mut pose = Pose::default();
        cache.frames_worked_out = 0;
        for &shown in &frames {
            if cache.points.contains_key(&shown) {
                continue;
            }
            let Some(kinematics) = cache.kinematics.as_mut() else {
                break;
            };
            self.document.evaluated_row(shown, row);
            kinematics.evaluate_row(row, &mut pose);
            self.place(&mut pose);
            let positions = joints
                .iter()
                .map(|joint| {
                    pose.world_from_joint
                        .get(joint.index())
                        .map_or(Vec3::NAN, |transform| Vec3::from(transform.translation))
                })
                .collect();
            cache.points.insert(shown, positions);
            cache.frames_worked_out += 1;
        }
        let fade_frames = settings
            .frames_each_side
            .unwrap_or(self.document.frame_count() / 2) as f64;
        let mut points = Vec::with_capacity(frames.len());
        for (index, _) in joints.iter().enumerate() {
            points.clear();
            points.extend(frames.iter().filter_map(|shown| {
                let position = cache.points.get(shown)?.get(index)?;
                position.is_finite().then_some((*shown, *position))
            }));
            trail_instances(
                &points,
                frame as f64,
                fade_frames,
                self.color,
                self.shown_height(),
                out,
            );
        }
        self.trails = cache;
    }

    /// Adds this character's ghosts at `frame` under `settings` to `out`.
    fn ghost_instances(
        &mut self,
        settings: &GhostSettings,
        draw: &crate::scene::DrawOptions,
        frame: usize,
        row: &mut Vec<f32>,
        out: &mut Vec<LimbInstance>,
    ) {
        let mut pose = Pose::default();
        for (shown, far) in ghost_frames(settings.span, frame, self.document.frame_count()) {
            self.document.evaluated_row(shown, row);
            self.kinematics.evaluate_row(row, &mut pose);
            self.place(&mut pose);
            let character = Character {
                skeleton: self.document.skeleton(),
                pose: &pose,
                height: self.shown_height(),
                color: ghost_color(self.color, far),
                links: &self.links,
                joint_colors: None,
            };
            ghost_limbs(&character, draw, out);
        }
    }
}

impl Session {
    /// The trails as a View option.
    pub fn trail_settings(&self) -> TrailSettings {
        self.trails
    }

    /// The joints [`TrailJoints::Named`] trails follow, by name.
    pub fn trail_names(&self) -> &[String] {
        &self.trail_names
    }

    /// The ghosts as a View option.
    pub fn ghost_settings(&self) -> GhostSettings {
        self.ghosts
    }

    /// Every shown character's trails and ghosts at the current frame, as limb instances that
    /// cast no shadow.
    pub(super) fn trail_and_ghost_instances(&mut self, out: &mut Vec<LimbInstance>) {
        if !self.trails.shown && !self.ghosts.shown {
            return;
        }
        let time_secs = self.clock.time_secs();
        let (trails, ghosts, draw) = (self.trails, self.ghosts, self.draw);
        let selected = self.draw.selected;
        let mut row = std::mem::take(&mut self.row);
        for (index, character) in self.characters.iter_mut().enumerate() {
            if !character.visible {
                continue;
            }
            let frame = character.frame_at(time_secs);
            if trails.shown {
                let selected_here = selected
                    .filter(|(character, _)| *character == index)
                    .map(|(_, joint)| joint);
                character.trail_instances(
                    &trails,
                    (selected_here, &self.trail_names),
                    frame,
                    &mut row,
                    out,
                );
            }
            if ghosts.shown {
                character.ghost_instances(&ghosts, &draw, frame, &mut row, out);
            }
        }
        self.row = row;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::demo_clip;
    use crate::scene::trails::GhostSpan;
    use crate::session::{DisplayCommand, NewCharacter, PlaybackCommand};

    #[test]
    fn the_hands_and_feet_are_found_without_fingers_or_toes() {
        let clip = demo_clip();
        let names: Vec<&str> = hands_and_feet(&clip.skeleton)
            .into_iter()
            .map(|joint| clip.skeleton.joint(joint).name.as_str())
            .collect();
        assert_eq!(names.len(), 4, "{names:?}");
        for word in ["Left", "Right"] {
            assert!(
                names
                    .iter()
                    .any(|name| name.contains(word) && name.contains("Foot"))
            );
            assert!(
                names
                    .iter()
                    .any(|name| name.contains(word) && name.contains("Hand"))
            );
        }
    }

    #[test]
    fn trails_keep_their_points_as_the_frame_moves_and_follow_an_edit() {
        let mut session = Session::new(vec![NewCharacter::without_file("demo", demo_clip())], 1.0);
        session.apply(DisplayCommand::SetTrails(TrailSettings {
            shown: true,
            joints: TrailJoints::HandsAndFeet,
            frames_each_side: Some(10),
        }));
        session.update_poses();
        let view = session.scene_view(1.0);
        // Four trails of 11 points (frames 0 to 10): 10 segments and 11 ticks each.
        let casting = view.shadow_casting_limbs;
        let drawn = view.limbs.len() - casting;
        assert!(drawn >= 4 * 21, "{drawn}");
        assert_eq!(session.characters[0].trails.frames_worked_out, 11);
        session.apply(PlaybackCommand::StepFrames(1));
        session.update_poses();
        session.scene_view(1.0);
        assert_eq!(session.characters[0].trails.frames_worked_out, 1);
        // An edit works the points out again.
        let hand = hands_and_feet(session.characters[0].document.skeleton())[0];
        let channel = session.characters[0].document.skeleton().first_channel(
            session.characters[0]
                .document
                .skeleton()
                .joint(hand)
                .parent
                .expect("an arm"),
        );
        session.apply(crate::session::EditingCommand::Edit {
            character: 0,
            command: crate::edit::EditCommand::SetKey {
                channel,
                frame: 5,
                value: 45.0,
                interpolation: crate::edit::Interpolation::Smooth,
            },
        });
        session.update_poses();
        session.scene_view(1.0);
        assert_eq!(session.characters[0].trails.frames_worked_out, 12);
    }

    #[test]
    fn ghosts_draw_the_character_at_other_frames_see_through_and_cast_no_shadow() {
        let mut session = Session::new(vec![NewCharacter::without_file("demo", demo_clip())], 1.0);
        session.update_poses();
        let plain = session.scene_view(1.0);
        session.apply(DisplayCommand::SetGhosts(GhostSettings {
            shown: true,
            span: GhostSpan::Around {
                count: 2,
                spacing: 10,
            },
        }));
        session.apply(PlaybackCommand::SeekFrame(50));
        session.update_poses();
        let ghosted = session.scene_view(1.0);
        assert_eq!(ghosted.shadow_casting_limbs, plain.shadow_casting_limbs);
        let ghosts = &ghosted.limbs[ghosted.shadow_casting_limbs..];
        // Four ghosts of the figure's limbs.
        assert_eq!(ghosts.len(), 4 * plain.shadow_casting_limbs);
        assert!(
            ghosts
                .iter()
                .all(|limb| limb.color.w < 1.0 && limb.color.w > 0.0)
        );
    }
}

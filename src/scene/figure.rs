//! What a clip's figure is made of, decided once per clip: which links are limbs, which
//! joints belong to the body, and how big the body is.
//!
//! A link that changes over the clip, in length or in its direction in the parent's frame (a
//! static ground root joined to hips that carry the motion in position channels), is not a
//! limb: it is drawn as a thin line at most, and the piece it cuts off (the ground root) is
//! left out of the framing and the shadows. A bone's child stays where its OFFSET puts it in
//! the parent's frame, so a real bone never changes.

use glam::Vec3;

use crate::motion::{Clip, ForwardKinematics, Pose, PositionChannels};
use crate::scene::bounds::{Bounds, sampled_frames};
use crate::scene::limbs::skeleton_height;

/// A link is varying when the child's place in its parent's frame moves over the clip by more
/// than this fraction of the figure's size (a change of length by as much is one such move).
pub const VARYING_LINK_FRACTION: f32 = 0.05;

/// Most frames [`clip_figure`] evaluates; longer clips are sampled evenly.
pub const FIGURE_SAMPLE_FRAMES: usize = 1024;

/// Which links of a skeleton are limbs and which joints count as the body. Joints beyond the
/// lists are limbs and body, so [`FigureLinks::RIGID`] (empty lists) treats every link as a
/// limb.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FigureLinks {
    /// Per joint: the link from its parent changes length over the clip.
    varying: Vec<bool>,
    /// Per joint: it is cut off from the body by a varying link (left out of framing).
    detached: Vec<bool>,
}

impl FigureLinks {
    /// Every link a limb, every joint the body.
    pub const RIGID: FigureLinks = FigureLinks {
        varying: Vec::new(),
        detached: Vec::new(),
    };

    /// [`FigureLinks::RIGID`], borrowed for as long as needed.
    pub fn rigid() -> &'static FigureLinks {
        static RIGID: FigureLinks = FigureLinks::RIGID;
        &RIGID
    }

    /// Whether the link from the joint at `index` to its parent changes length.
    pub fn is_varying(&self, index: usize) -> bool {
        self.varying.get(index).copied().unwrap_or(false)
    }

    /// Whether the joint at `index` is cut off from the body by a varying link.
    pub fn is_detached(&self, index: usize) -> bool {
        self.detached.get(index).copied().unwrap_or(false)
    }

    /// How many links vary.
    pub fn varying_count(&self) -> usize {
        self.varying.iter().filter(|&&varying| varying).count()
    }
}

/// A clip's figure: its size in motion and its links.
#[derive(Clone, Debug, PartialEq)]
pub struct ClipFigure {
    /// Size in file units (see [`clip_figure`]), positive and finite.
    pub height: f32,
    /// Which links are limbs.
    pub links: FigureLinks,
}

/// The figure of `clip`, from up to [`FIGURE_SAMPLE_FRAMES`] evenly spaced frames (the rest
/// pose for a clip without frames), in O(frames × joints):
///
/// - a link is varying when the child's translation in its parent's frame spans, over those
///   frames, a box whose diagonal exceeds [`VARYING_LINK_FRACTION`] of the median largest
///   extent of a frame's pose;
/// - cutting the varying links splits each tree into pieces; the largest piece (most joints)
///   is the body, the others are detached;
/// - the height is the median, over those frames, of the largest extent of the body's pose
///   (so stray rest offsets that position channels replace do not count, nor does a ground
///   root far from the performer). When every pose is a point (a lone tracked object) it is
///   the extent of the whole path, and when that is a point too, [`skeleton_height`].
pub fn clip_figure(clip: &Clip, position_channels: PositionChannels) -> ClipFigure {
    let skeleton = &clip.skeleton;
    let joints = skeleton.joints();
    let mut kinematics = ForwardKinematics::new(skeleton, position_channels);
    let mut pose = Pose::default();
    let frames: Vec<usize> =
        sampled_frames(clip.motion.frame_count(), FIGURE_SAMPLE_FRAMES).collect();
    // Per joint, the box its translation in the parent's frame moves in.
    let mut lowest = vec![Vec3::INFINITY; joints.len()];
    let mut highest = vec![Vec3::NEG_INFINITY; joints.len()];
    let mut extents = Vec::with_capacity(frames.len());
    let mut path = Bounds::empty();
    for &frame in &frames {
        kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
        let positions = &pose.world_from_joint;
        for (index, joint) in joints.iter().enumerate() {
            let (Some(parent), Some(child)) = (joint.parent, positions.get(index)) else {
                continue;
            };
            let Some(parent) = positions.get(parent.index()) else {
                continue;
            };
            let world = Vec3::from(child.translation) - Vec3::from(parent.translation);
            let rotation = parent.rotation.normalize();
            let local = rotation.inverse() * world;
            if local.is_finite() {
                lowest[index] = lowest[index].min(local);
                highest[index] = highest[index].max(local);
            }
        }
        let frame_bounds = Bounds::from_points(pose.positions());
        path = path.union(frame_bounds);
        extents.push(frame_bounds.size().max_element());
    }
    let overall = median(&mut extents).unwrap_or(0.0);
    let reference = if overall > 0.0 {
        overall
    } else {
        path.size().max_element()
    };
    let threshold = VARYING_LINK_FRACTION * reference;
    let varying: Vec<bool> = lowest
        .iter()
        .zip(&highest)
        .map(|(&low, &high)| {
            low.cmple(high).all() && (high - low).length() > threshold && threshold > 0.0
        })
        .collect();
    let links = if varying.iter().any(|&varying| varying) {
        FigureLinks {
            detached: detached_pieces(clip, &varying),
            varying,
        }
    } else {
        FigureLinks::RIGID
    };
    let body_extent = if links.detached.iter().any(|&detached| detached) {
        let mut body_extents = Vec::with_capacity(frames.len());
        for &frame in &frames {
            kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
            let body = pose
                .positions()
                .enumerate()
                .filter(|&(index, _)| !links.is_detached(index))
                .map(|(_, position)| position);
            body_extents.push(Bounds::from_points(body).size().max_element());
        }
        median(&mut body_extents).unwrap_or(0.0)
    } else {
        overall
    };
    let path_extent = path.size().max_element();
    let height = if body_extent.is_finite() && body_extent > 0.0 {
        body_extent
    } else if path_extent.is_finite() && path_extent > 0.0 {
        path_extent
    } else {
        skeleton_height(skeleton)
    };
    ClipFigure { height, links }
}

/// The middle value of the finite ones (sorting them), or `None` when there are none.
fn median(values: &mut Vec<f32>) -> Option<f32> {
    values.retain(|value| value.is_finite());
    values.sort_by(f32::total_cmp);
    values.get(values.len() / 2).copied()
}

/// Per joint: whether cutting the `varying` links leaves it in a smaller piece of its tree
/// than the largest one.
fn detached_pieces(clip: &Clip, varying: &[bool]) -> Vec<bool> {
    let joints = clip.skeleton.joints();
    // Each joint's piece is named by its topmost joint; its tree by its root.
    let mut piece = vec![0usize; joints.len()];
    let mut tree = vec![0usize; joints.len()];
    let mut piece_size = vec![0usize; joints.len()];
    for (index, joint) in joints.iter().enumerate() {
        match joint.parent {
            Some(parent) => {
                piece[index] = if varying[index] {
                    index
                } else {
                    piece[parent.index()]
                };
                tree[index] = tree[parent.index()];
            }
            None => {
                piece[index] = index;
                tree[index] = index;
            }
        }
        piece_size[piece[index]] += 1;
    }
    // The largest piece of each tree (the first of equals).
    let mut body_of_tree: Vec<Option<usize>> = vec![None; joints.len()];
    for index in 0..joints.len() {
        if piece[index] != index {
            continue;
        }
        let slot = &mut body_of_tree[tree[index]];
        if slot.is_none_or(|body| piece_size[index] > piece_size[body]) {
            *slot = Some(index);
        }
    }
    (0..joints.len())
        .map(|index| body_of_tree[tree[index]] != Some(piece[index]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::demo_clip;
    use crate::motion::{Channel, Joint, JointId, Motion, Skeleton};

    /// A ground root at the origin whose child carries the motion through position channels
    /// and walks `distance` away along x over `frames` frames, with a 10-unit leg below it.
    fn ground_root_walk(frames: usize, distance: f32) -> Clip {
        let skeleton = Skeleton::new(vec![
            Joint {
                name: "Ground".into(),
                parent: None,
                offset: Vec3::ZERO,
                channels: vec![],
                is_end_site: false,
            },
            Joint {
                name: "Hips".into(),
                parent: Some(JointId(0)),
                offset: Vec3::new(0.0, 10.0, 0.0),
                channels: vec![Channel::PositionX, Channel::PositionY, Channel::PositionZ],
                is_end_site: false,
            },
            Joint {
                name: "Hips End".into(),
                parent: Some(JointId(1)),
                offset: Vec3::new(0.0, -10.0, 0.0),
                channels: vec![],
                is_end_site: true,
            },
        ])
        .expect("valid");
        let values = (0..frames)
            .flat_map(|frame| {
                let x = distance * frame as f32 / (frames.max(2) - 1) as f32;
                [x, 10.0, 0.0]
            })
            .collect();
        let motion = Motion::new(0.1, 3, values).expect("rows");
        Clip::new(skeleton, motion).expect("fits")
    }

    #[test]
    fn a_link_that_stretches_is_varying_and_cuts_off_the_ground_root() {
        let figure = clip_figure(&ground_root_walk(50, 300.0), PositionChannels::Replace);
        assert!(figure.links.is_varying(1));
        assert!(!figure.links.is_varying(2));
        assert_eq!(figure.links.varying_count(), 1);
        assert!(figure.links.is_detached(0));
        assert!(!figure.links.is_detached(1) && !figure.links.is_detached(2));
        // The body is the 10-unit leg, not the 300 units to the ground root.
        assert!((figure.height - 10.0).abs() < 1e-3, "{}", figure.height);
    }

    #[test]
    fn a_still_root_link_or_rigid_skeleton_has_no_varying_link() {
        let still = clip_figure(&ground_root_walk(50, 0.0), PositionChannels::Replace);
        assert_eq!(still.links, FigureLinks::RIGID);
        let demo = clip_figure(&demo_clip(), PositionChannels::Replace);
        assert_eq!(demo.links, FigureLinks::RIGID);
        assert!((165.0..185.0).contains(&demo.height), "{}", demo.height);
    }

    #[test]
    fn long_clips_are_sampled() {
        let figure = clip_figure(
            &ground_root_walk(20 * FIGURE_SAMPLE_FRAMES, 300.0),
            PositionChannels::Replace,
        );
        assert!(figure.links.is_varying(1));
    }
}

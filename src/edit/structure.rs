//! Skeleton changes behind the document's joint commands: the skeleton as an editable tree,
//! End Sites kept on the leaves the changes touch, and the motion and keys carried over to
//! the new channel layout. Pure data; it knows nothing of files, Vulkan, egui or winit.
//!
//! The carrying-over rule: a channel of a kept joint keeps its column of values, matched by
//! joint and channel kind (so a new rotation order keeps each axis's angles); a new rotation
//! channel starts at zero and a new position channel at the joint's OFFSET along its axis,
//! so that (position channels replacing the OFFSET, this program's convention) nothing moves.
#![forbid(unsafe_code)]

use std::collections::BTreeMap;

use glam::Vec3;

use crate::edit::keys::ChannelKeys;
use crate::motion::clip::{Clip, Motion};
use crate::motion::skeleton::{Joint, JointId, Skeleton};

/// Length of an End Site made for a joint whose own offset gives no direction, in a skeleton
/// without a single bone to measure (file units: 10 cm in a centimetre file).
const FALLBACK_END_SITE_LENGTH: f32 = 10.0;

/// One joint of the tree.
#[derive(Clone, Debug)]
struct Node {
    /// Name, offset, channels and End Site flag; `parent` is set again when flattened.
    joint: Joint,
    parent: Option<usize>,
    /// Children in file order, End Sites included.
    children: Vec<usize>,
    /// The joint of the old skeleton this one is, if it is not new.
    source: Option<JointId>,
}

/// A skeleton as a tree that joints can be added to, moved in and removed from. Nodes of the
/// old skeleton keep their index (node `i` is `JointId(i)`); new nodes come after them, and
/// removed ones stay in the list, out of the tree.
#[derive(Clone, Debug)]
pub(crate) struct Tree {
    nodes: Vec<Node>,
    roots: Vec<usize>,
}

/// A tree written out in depth-first order.
pub(crate) struct Flattened {
    /// The joints, parents first.
    pub(crate) joints: Vec<Joint>,
    /// For each joint, the old joint it is.
    pub(crate) sources: Vec<Option<JointId>>,
}

impl Tree {
    /// The tree of `skeleton`, each joint named `name(id)`.
    pub(crate) fn new(skeleton: &Skeleton, name: impl Fn(JointId) -> String) -> Tree {
        let mut nodes: Vec<Node> = Vec::with_capacity(skeleton.joints().len() + 2);
        let mut roots = Vec::new();
        for id in skeleton.ids() {
            let joint = skeleton.joint(id);
            let parent = joint.parent.map(JointId::index);
            match parent {
                Some(parent) => nodes[parent].children.push(id.index()),
                None => roots.push(id.index()),
            }
            nodes.push(Node {
                joint: Joint {
                    name: name(id),
                    ..joint.clone()
                },
                parent,
                children: Vec::new(),
                source: Some(id),
            });
        }
        Tree { nodes, roots }
    }

    /// A node's joint, to change its offset or channels.
    pub(crate) fn joint_mut(&mut self, node: usize) -> &mut Joint {
        &mut self.nodes[node].joint
    }

    /// The node's children that are joints, not End Sites.
    pub(crate) fn joint_children(&self, node: usize) -> Vec<usize> {
        self.nodes[node]
            .children
            .iter()
            .copied()
            .filter(|&child| !self.nodes[child].joint.is_end_site)
            .collect()
    }

    /// The node and its siblings that are joints (for a root, the roots), in order.
    pub(crate) fn joint_siblings(&self, node: usize) -> Vec<usize> {
        match self.nodes[node].parent {
            Some(parent) => self.joint_children(parent),
            None => self.roots.clone(),
        }
    }

    fn siblings_mut(&mut self, parent: Option<usize>) -> &mut Vec<usize> {
        match parent {
            Some(parent) => &mut self.nodes[parent].children,
            None => &mut self.roots,
        }
    }

    /// Where the node is in its full sibling list (End Sites counted).
    fn place(&mut self, node: usize) -> usize {
        let parent = self.nodes[node].parent;
        self.siblings_mut(parent)
            .iter()
            .position(|&sibling| sibling == node)
            .unwrap_or(0)
    }

    fn push_node(&mut self, joint: Joint, parent: Option<usize>) -> usize {
        self.nodes.push(Node {
            joint,
            parent,
            children: Vec::new(),
            source: None,
        });
        self.nodes.len() - 1
    }

    /// Adds `joint` as the last child of `parent`, which loses its End Site; the new joint
    /// gets one. Returns the new node.
    pub(crate) fn add_child(&mut self, parent: usize, joint: Joint) -> usize {
        let node = self.push_node(joint, Some(parent));
        self.nodes[parent].children.push(node);
        self.fix_end_sites(parent);
        self.fix_end_sites(node);
        node
    }

    /// Puts `joint` between `above` and its parent, in `above`'s place among its siblings,
    /// with `above` as its only child. Returns the new node.
    pub(crate) fn insert_above(&mut self, above: usize, joint: Joint) -> usize {
        let parent = self.nodes[above].parent;
        let place = self.place(above);
        let node = self.push_node(joint, parent);
        self.siblings_mut(parent)[place] = node;
        self.nodes[node].children.push(above);
        self.nodes[above].parent = Some(node);
        node
    }

    /// Removes a joint: its children (End Sites too) take its place among its siblings, in
    /// order, their offsets gaining its offset so that the rest pose does not move; its parent
    /// then gets or loses an End Site as it now needs. A root must have exactly one joint
    /// child, which becomes the root in its place (the root's End Sites, if any, go with it).
    pub(crate) fn remove(&mut self, node: usize) {
        let parent = self.nodes[node].parent;
        let offset = self.nodes[node].joint.offset;
        let place = self.place(node);
        let moved: Vec<usize> = match parent {
            Some(_) => self.nodes[node].children.clone(),
            None => self.joint_children(node),
        };
        for &child in &moved {
            self.nodes[child].parent = parent;
            self.nodes[child].joint.offset += offset;
        }
        self.nodes[node].children.clear();
        self.nodes[node].parent = None;
        self.siblings_mut(parent).splice(place..=place, moved);
        if let Some(parent) = parent {
            self.fix_end_sites(parent);
        }
    }

    /// Moves the node to `to_index` among its joint siblings (End Sites are not counted and
    /// keep their places).
    pub(crate) fn move_among_siblings(&mut self, node: usize, to_index: usize) {
        let parent = self.nodes[node].parent;
        let place = self.place(node);
        self.siblings_mut(parent).remove(place);
        let joint_places: Vec<usize> = {
            let nodes = &self.nodes;
            let siblings = match parent {
                Some(parent) => &nodes[parent].children,
                None => &self.roots,
            };
            siblings
                .iter()
                .enumerate()
                .filter(|(_, sibling)| !nodes[**sibling].joint.is_end_site)
                .map(|(place, _)| place)
                .collect()
        };
        let siblings = self.siblings_mut(parent);
        let place = match joint_places.get(to_index) {
            Some(&place) => place,
            None => joint_places.last().map_or(siblings.len(), |&last| last + 1),
        };
        siblings.insert(place, node);
    }

    /// Gives a joint without joint children exactly one End Site (making one when it has
    /// none), and takes End Sites from a joint with joint children.
    fn fix_end_sites(&mut self, node: usize) {
        if self.nodes[node].joint.is_end_site {
            return;
        }
        let has_joint_children = !self.joint_children(node).is_empty();
        let mut kept_one = false;
        let mut children = std::mem::take(&mut self.nodes[node].children);
        let nodes = &self.nodes;
        children.retain(|&child| {
            if !nodes[child].joint.is_end_site {
                return true;
            }
            let keep = !has_joint_children && !kept_one;
            kept_one |= keep;
            keep
        });
        self.nodes[node].children = children;
        if !has_joint_children && !kept_one {
            let end_site = Joint {
                name: format!("{} End", self.nodes[node].joint.name),
                parent: None,
                offset: self.end_site_offset(node),
                channels: Vec::new(),
                is_end_site: true,
            };
            let end = self.push_node(end_site, Some(node));
            self.nodes[node].children.push(end);
        }
    }

    /// The offset of an End Site made for a joint: its own offset again (the bone goes on as
    /// far in the same direction), or, for a joint at its parent's place, straight up by the
    /// mean length of the skeleton's bones.
    fn end_site_offset(&self, node: usize) -> Vec3 {
        let offset = self.nodes[node].joint.offset;
        if offset.length_squared() > 0.0 && offset.is_finite() {
            return offset;
        }
        let lengths: Vec<f32> = self
            .nodes
            .iter()
            .map(|node| node.joint.offset.length())
            .filter(|length| *length > 0.0 && length.is_finite())
            .collect();
        let length = if lengths.is_empty() {
            FALLBACK_END_SITE_LENGTH
        } else {
            lengths.iter().sum::<f32>() / lengths.len() as f32
        };
        Vec3::Y * length
    }

    /// The tree in depth-first order (iteratively: skeletons can be very deep). End Sites are
    /// named after their parent.
    pub(crate) fn flatten(self) -> Flattened {
        let mut joints: Vec<Joint> = Vec::with_capacity(self.nodes.len());
        let mut sources = Vec::with_capacity(self.nodes.len());
        let mut new_ids = vec![None; self.nodes.len()];
        let mut stack: Vec<usize> = self.roots.iter().rev().copied().collect();
        while let Some(node) = stack.pop() {
            let mut joint = self.nodes[node].joint.clone();
            joint.parent = self.nodes[node].parent.and_then(|parent| new_ids[parent]);
            if joint.is_end_site
                && let Some(parent) = joint.parent
            {
                let parent_name = &joints[parent.index()].name;
                joint.name = format!("{parent_name} End");
            }
            new_ids[node] = Some(JointId(joints.len() as u32));
            joints.push(joint);
            sources.push(self.nodes[node].source);
            stack.extend(self.nodes[node].children.iter().rev());
        }
        Flattened { joints, sources }
    }
}

/// The clip for a new skeleton, `joints` in depth-first order with `sources[i]` the old joint
/// joint `i` is, with `old`'s motion carried over (see the module notes), and for each column
/// of `old`'s rows the column it went to.
pub(crate) fn carry_over(
    old: &Clip,
    joints: Vec<Joint>,
    sources: &[Option<JointId>],
) -> (Clip, Vec<Option<usize>>) {
    let skeleton = Skeleton::new(joints)
        .expect("the tree keeps parents first, depth first, with checked names and layouts");
    /// Where a new column's values come from.
    enum Fill {
        Column(usize),
        Value(f32),
    }
    let mut fills = Vec::with_capacity(skeleton.channel_count());
    let mut old_to_new = vec![None; old.skeleton.channel_count()];
    for (id, source) in skeleton.ids().zip(sources) {
        let joint = skeleton.joint(id);
        for &channel in &joint.channels {
            let column = source.and_then(|source| old.skeleton.channel_index(source, channel));
            fills.push(match column {
                Some(column) => {
                    old_to_new[column] = Some(fills.len());
                    Fill::Column(column)
                }
                None if channel.is_rotation() => Fill::Value(0.0),
                None => Fill::Value(joint.offset[channel.axis()]),
            });
        }
    }
    let frame_count = old.motion.frame_count();
    let mut values = Vec::with_capacity(frame_count * fills.len());
    for frame in 0..frame_count {
        let row = old.motion.frame(frame);
        values.extend(fills.iter().map(|fill| match *fill {
            Fill::Column(column) => row[column],
            Fill::Value(value) => value,
        }));
    }
    let motion = Motion::new(old.motion.frame_time_secs(), fills.len(), values)
        .expect("whole frames of the old clip's finite values and finite offsets");
    let clip = Clip::new(skeleton, motion).expect("one column per channel");
    (clip, old_to_new)
}

/// The keys of columns that went somewhere, at their new columns.
pub(crate) fn carry_keys(
    keys: &BTreeMap<usize, ChannelKeys>,
    old_to_new: &[Option<usize>],
) -> BTreeMap<usize, ChannelKeys> {
    keys.iter()
        .filter_map(|(&column, keys)| {
            let new_column = old_to_new.get(column).copied().flatten()?;
            Some((new_column, keys.clone()))
        })
        .collect()
}

/// `motion` with `frame_count` frames: cut short, or longer by repeating its last frame
/// (zeros when it has none).
pub(crate) fn with_frame_count(motion: &Motion, frame_count: usize) -> Motion {
    let channel_count = motion.channel_count();
    let kept = frame_count.min(motion.frame_count());
    let mut values = Vec::with_capacity(frame_count * channel_count);
    values.extend_from_slice(&motion.values()[..kept * channel_count]);
    let last: Vec<f32> = match motion.frame_count().checked_sub(1) {
        Some(last) => motion.frame(last).to_vec(),
        None => vec![0.0; channel_count],
    };
    for _ in kept..frame_count {
        values.extend_from_slice(&last);
    }
    Motion::new(motion.frame_time_secs(), channel_count, values)
        .expect("whole frames of finite values")
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use glam::Vec3;

    use crate::edit::document::{Document, EditCommand, EditError};
    use crate::edit::keys::{Falloff, Interpolation};
    use crate::edit::templates::{Template, Timing};
    use crate::motion::clip::{Clip, Motion};
    use crate::motion::pose::{ForwardKinematics, Pose, PositionChannels};
    use crate::motion::skeleton::{
        Channel, ChannelLayout, Joint, JointId, RotationOrder, Skeleton,
    };

    const FRAMES: usize = 40;
    const HIPS: JointId = JointId(0);
    const SPINE: JointId = JointId(1);
    const SPINE_END: JointId = JointId(2);

    /// Hips: PositionX, PositionY, RotationZ (columns 0 to 2); Spine: RotationX, RotationY
    /// (columns 3 and 4); Spine's End Site. Every offset is (0, 10, 0).
    fn captured_clip() -> Clip {
        let joint = |name: &str, parent: Option<u32>, channels: Vec<Channel>| Joint {
            name: name.to_owned(),
            parent: parent.map(JointId),
            offset: Vec3::new(0.0, 10.0, 0.0),
            is_end_site: channels.is_empty(),
            channels,
        };
        let skeleton = Skeleton::new(vec![
            joint(
                "Hips",
                None,
                vec![Channel::PositionX, Channel::PositionY, Channel::RotationZ],
            ),
            joint(
                "Spine",
                Some(0),
                vec![Channel::RotationX, Channel::RotationY],
            ),
            joint("Spine End", Some(1), vec![]),
        ])
        .expect("valid skeleton");
        // Channel c at frame f holds f + 10 c + 0.5: every column differs.
        let values = (0..FRAMES)
            .flat_map(|frame| (0..5).map(move |channel| frame as f32 + 10.0 * channel as f32 + 0.5))
            .collect();
        let motion = Motion::new(1.0 / 30.0, 5, values).expect("whole frames");
        Clip::new(skeleton, motion).expect("matching channels")
    }

    fn document() -> Document {
        Document::new(captured_clip())
    }

    fn add(parent: JointId, name: &str, offset: Vec3, channels: ChannelLayout) -> EditCommand {
        EditCommand::AddJoint {
            parent,
            name: name.to_owned(),
            offset,
            channels,
        }
    }

    fn set_key(channel: usize, frame: usize, value: f32) -> EditCommand {
        EditCommand::SetKey {
            channel,
            frame,
            value,
            interpolation: Interpolation::Linear,
        }
    }

    fn names(document: &Document) -> Vec<String> {
        document
            .skeleton()
            .ids()
            .map(|joint| document.joint_name(joint).expect("joint").to_owned())
            .collect()
    }

    /// A column of the captured motion (keys not applied), by frame.
    fn captured_column(document: &Document, channel: usize) -> Vec<f32> {
        let motion = &document.captured().motion;
        (0..motion.frame_count())
            .map(|frame| motion.frame(frame)[channel])
            .collect()
    }

    /// A column of the evaluated motion, by frame.
    fn column(document: &Document, channel: usize) -> Vec<f32> {
        (0..document.frame_count())
            .map(|frame| document.value_at(channel, frame).expect("inside"))
            .collect()
    }

    fn column_of(document: &Document, joint: &str, channel: Channel) -> usize {
        let joint = document.find_joint(joint).expect("the joint");
        document
            .skeleton()
            .channel_index(joint, channel)
            .expect("the channel")
    }

    /// World positions of the joints (End Sites left out) by document name.
    fn positions(
        document: &Document,
        frame: usize,
        position_channels: PositionChannels,
    ) -> BTreeMap<String, Vec3> {
        let mut kinematics = ForwardKinematics::new(document.skeleton(), position_channels);
        let mut pose = Pose::default();
        let mut row = Vec::new();
        document.evaluate_frame_with_row(frame, &mut kinematics, &mut pose, &mut row);
        document
            .skeleton()
            .ids()
            .filter(|&joint| !document.skeleton().joint(joint).is_end_site)
            .map(|joint| {
                let name = document.joint_name(joint).expect("joint").to_owned();
                (
                    name,
                    Vec3::from(pose.world_from_joint[joint.index()].translation),
                )
            })
            .collect()
    }

    fn assert_same_positions(before: &BTreeMap<String, Vec3>, after: &BTreeMap<String, Vec3>) {
        for (name, position) in before {
            if let Some(now) = after.get(name) {
                assert!(
                    now.distance(*position) < 1e-3,
                    "{name}: {position} became {now}"
                );
            }
        }
    }

    /// The End Site rule: a joint without joint children has exactly one End Site, a joint
    /// with joint children none.
    fn assert_end_sites_on_leaves(skeleton: &Skeleton) {
        for joint in skeleton.ids() {
            if skeleton.joint(joint).is_end_site {
                continue;
            }
            let (end_sites, joints): (Vec<JointId>, Vec<JointId>) = skeleton
                .children(joint)
                .partition(|&child| skeleton.joint(child).is_end_site);
            let expected = usize::from(joints.is_empty());
            assert_eq!(end_sites.len(), expected, "{}", skeleton.joint(joint).name);
        }
    }

    #[test]
    fn adding_a_joint_takes_the_parents_end_site_and_starts_at_rest() {
        let mut document = document();
        document
            .apply(set_key(3, 5, 90.0))
            .expect("a key on Spine's Xrotation");
        let revision = document.structure_revision();
        document
            .apply(add(
                SPINE,
                "Chest",
                Vec3::new(0.0, 5.0, 1.0),
                ChannelLayout::JOINT,
            ))
            .expect("a valid joint");
        assert_ne!(document.structure_revision(), revision);
        assert_eq!(names(&document), ["Hips", "Spine", "Chest", "Chest End"]);
        let skeleton = document.skeleton();
        let chest = document.find_joint("Chest").expect("the new joint");
        assert_eq!(chest, JointId(2));
        assert_eq!(skeleton.joint(chest).parent, Some(SPINE));
        assert_eq!(skeleton.joint(chest).offset, Vec3::new(0.0, 5.0, 1.0));
        assert_eq!(
            skeleton.joint(chest).channels,
            ChannelLayout::JOINT.channels()
        );
        // The End Site continues the new bone.
        let tip = document.end_site_of(chest).expect("an End Site");
        assert_eq!(skeleton.joint(tip).offset, Vec3::new(0.0, 5.0, 1.0));
        assert_eq!(document.end_site_of(SPINE), None);
        assert_end_sites_on_leaves(skeleton);
        // Old columns keep their values and keys, new ones are at rest.
        assert_eq!(document.channel_count(), 8);
        let captured = captured_clip();
        for frame in 0..FRAMES {
            assert_eq!(
                &document.captured().motion.frame(frame)[..5],
                captured.motion.frame(frame)
            );
            assert_eq!(&document.captured().motion.frame(frame)[5..], [0.0; 3]);
        }
        assert_eq!(document.key_at(3, 5).map(|key| key.value), Some(90.0));
        assert_eq!(document.undo_step_count(), 2);
        assert!(document.undo());
        assert_eq!(document.captured(), &captured);
        assert_eq!(document.key_at(3, 5).map(|key| key.value), Some(90.0));
        assert_eq!(document.find_joint("Chest"), None);
        assert!(document.redo());
        assert_eq!(names(&document), ["Hips", "Spine", "Chest", "Chest End"]);
    }

    #[test]
    fn a_new_joint_goes_last_among_its_siblings_and_its_positions_start_at_its_offset() {
        let mut document = document();
        let before = positions(&document, 7, PositionChannels::Replace);
        document
            .apply(add(
                HIPS,
                "Leg",
                Vec3::new(5.0, -10.0, 0.0),
                ChannelLayout::ROOT,
            ))
            .expect("a valid joint");
        assert_eq!(
            names(&document),
            ["Hips", "Spine", "Spine End", "Leg", "Leg End"]
        );
        let leg = document.find_joint("Leg").expect("the leg");
        assert_eq!(document.sibling_place(leg), Some((1, 2)));
        assert_eq!(document.channel_layout(leg), Some(ChannelLayout::ROOT));
        let first = document.skeleton().first_channel(leg);
        assert_eq!(
            document.captured().motion.frame(3)[first..first + 6],
            [5.0, -10.0, 0.0, 0.0, 0.0, 0.0]
        );
        let after = positions(&document, 7, PositionChannels::Replace);
        assert_same_positions(&before, &after);
        // The leg is its offset away from the hips, which are where they were (and turned).
        let bone = after["Leg"].distance(after["Hips"]);
        assert!((bone - Vec3::new(5.0, -10.0, 0.0).length()).abs() < 1e-3);
    }

    #[test]
    fn inserting_a_joint_moves_no_pose() {
        let mut document = document();
        document
            .apply(EditCommand::SetOffset {
                joint: HIPS,
                offset: Vec3::new(1.0, 2.0, 3.0),
            })
            .expect("a valid offset");
        let frames = [0, 13, 39];
        let before: Vec<_> = [PositionChannels::Replace, PositionChannels::Add]
            .into_iter()
            .flat_map(|mode| frames.map(|frame| positions(&document, frame, mode)))
            .collect();
        document
            .apply(EditCommand::InsertJoint {
                above: SPINE,
                name: "Waist".into(),
            })
            .expect("a valid joint");
        document
            .apply(EditCommand::InsertJoint {
                above: HIPS,
                name: "Origin".into(),
            })
            .expect("a valid root");
        assert_eq!(
            names(&document),
            ["Origin", "Hips", "Waist", "Spine", "Spine End"]
        );
        let skeleton = document.skeleton();
        let find = |name| document.find_joint(name).expect("joint");
        // Spine has not all three rotations: the new joint turns in ZXY order.
        assert_eq!(
            skeleton.joint(find("Waist")).channels,
            RotationOrder::Zxy.channels()
        );
        assert_eq!(
            skeleton.joint(find("Waist")).offset,
            Vec3::new(0.0, 10.0, 0.0)
        );
        assert_eq!(skeleton.joint(find("Spine")).offset, Vec3::ZERO);
        // The hips keep the offset along the axes their position channels replace.
        assert_eq!(
            skeleton.joint(find("Origin")).offset,
            Vec3::new(0.0, 0.0, 3.0)
        );
        assert_eq!(
            skeleton.joint(find("Hips")).offset,
            Vec3::new(1.0, 2.0, 0.0)
        );
        assert_eq!(skeleton.joint(find("Hips")).parent, Some(find("Origin")));
        let after: Vec<_> = [PositionChannels::Replace, PositionChannels::Add]
            .into_iter()
            .flat_map(|mode| frames.map(|frame| positions(&document, frame, mode)))
            .collect();
        for (before, after) in before.iter().zip(&after) {
            assert_eq!(after.len(), before.len() + 2);
            assert_same_positions(before, after);
        }
        // Inserting above a joint with three rotations copies its order.
        let xzy = ChannelLayout {
            positions: false,
            rotation_order: RotationOrder::Xzy,
        };
        document
            .apply(EditCommand::SetChannels {
                joint: find("Origin"),
                channels: xzy,
            })
            .expect("a layout");
        document
            .apply(EditCommand::InsertJoint {
                above: document.find_joint("Origin").expect("joint"),
                name: "World".into(),
            })
            .expect("a valid root");
        let world = document.find_joint("World").expect("joint");
        assert_eq!(world, JointId::ROOT);
        assert_eq!(document.channel_layout(world), Some(xzy));
    }

    #[test]
    fn deleting_a_joint_reparents_its_children_and_keeps_the_rest_pose() {
        let mut document = document();
        document
            .apply(add(
                SPINE,
                "Chest",
                Vec3::new(0.0, 5.0, 0.0),
                ChannelLayout::JOINT,
            ))
            .expect("a valid joint");
        document
            .apply(set_key(3, 10, 45.0))
            .expect("a key on Spine");
        let chest_x = column_of(&document, "Chest", Channel::RotationX);
        document
            .apply(set_key(chest_x, 10, 30.0))
            .expect("a key on Chest");
        let rest_before = document.skeleton().rest_positions();
        let steps = document.undo_step_count();
        document
            .apply(EditCommand::DeleteJoint { joint: SPINE })
            .expect("Spine can go");
        assert_eq!(names(&document), ["Hips", "Chest", "Chest End"]);
        let chest = document.find_joint("Chest").expect("chest");
        assert_eq!(document.skeleton().joint(chest).parent, Some(HIPS));
        assert_eq!(
            document.skeleton().joint(chest).offset,
            Vec3::new(0.0, 15.0, 0.0)
        );
        let rest_after = document.skeleton().rest_positions();
        assert_eq!(rest_after[chest.index()], rest_before[2]);
        // Spine's keys went with it; Chest's key moved to Chest's new column.
        let chest_x_now = column_of(&document, "Chest", Channel::RotationX);
        assert_eq!(
            chest_x_now, 4,
            "after Hips' three columns and Chest's Zrotation"
        );
        assert_eq!(document.key_count(), 1);
        assert_eq!(
            document.key_at(chest_x_now, 10).map(|key| key.value),
            Some(30.0)
        );
        assert_eq!(
            column(&document, 0),
            column(&Document::new(captured_clip()), 0)
        );
        assert_eq!(document.undo_step_count(), steps + 1);
        assert!(document.undo());
        assert_eq!(document.key_at(3, 10).map(|key| key.value), Some(45.0));
        assert_eq!(
            document.key_at(chest_x, 10).map(|key| key.value),
            Some(30.0)
        );
        assert_eq!(names(&document), ["Hips", "Spine", "Chest", "Chest End"]);
    }

    #[test]
    fn deleting_a_leaf_hands_its_end_site_to_the_parent() {
        let mut document = document();
        document
            .apply(EditCommand::DeleteJoint { joint: SPINE })
            .expect("Spine can go");
        assert_eq!(names(&document), ["Hips", "Hips End"]);
        let tip = document.end_site_of(HIPS).expect("an End Site");
        // The End Site stays where it was at rest: Spine's offset plus its own.
        assert_eq!(
            document.skeleton().joint(tip).offset,
            Vec3::new(0.0, 20.0, 0.0)
        );
        assert_eq!(document.channel_count(), 3);
        assert_end_sites_on_leaves(document.skeleton());
    }

    #[test]
    fn a_root_is_deleted_only_when_one_joint_child_can_take_its_place() {
        let mut document = document();
        document
            .apply(EditCommand::DeleteJoint { joint: HIPS })
            .expect("the hips have one joint child");
        assert_eq!(names(&document), ["Spine", "Spine End"]);
        assert_eq!(document.skeleton().joint(JointId(0)).parent, None);
        assert_eq!(
            document.skeleton().joint(JointId(0)).offset,
            Vec3::new(0.0, 20.0, 0.0)
        );
        assert_eq!(
            column(&document, 0),
            column(&Document::new(captured_clip()), 3)
        );
        assert!(document.undo());

        document
            .apply(add(HIPS, "Leg", Vec3::X, ChannelLayout::JOINT))
            .expect("a second child");
        let before = document.captured().clone();
        assert_eq!(
            document.apply(EditCommand::DeleteJoint { joint: HIPS }),
            Err(EditError::RootNotDeletable {
                name: "Hips".into(),
                joint_children: 2
            })
        );
        assert_eq!(document.captured(), &before);
        let mut lone = Document::new_character(Template::Root, Timing::default()).expect("valid");
        assert_eq!(
            lone.apply(EditCommand::DeleteJoint {
                joint: JointId::ROOT
            }),
            Err(EditError::RootNotDeletable {
                name: "Root".into(),
                joint_children: 0
            })
        );
        assert!(!lone.can_undo());
    }

    #[test]
    fn end_sites_only_take_a_new_offset() {
        let mut document = document();
        let end_site = || EditError::EndSite {
            name: "Spine End".into(),
        };
        for command in [
            add(SPINE_END, "Tip", Vec3::Y, ChannelLayout::JOINT),
            EditCommand::InsertJoint {
                above: SPINE_END,
                name: "Tip".into(),
            },
            EditCommand::DeleteJoint { joint: SPINE_END },
            EditCommand::SetChannels {
                joint: SPINE_END,
                channels: ChannelLayout::JOINT,
            },
            EditCommand::MoveJoint {
                joint: SPINE_END,
                to_index: 0,
            },
        ] {
            assert_eq!(document.apply(command), Err(end_site()));
        }
        assert!(!document.can_undo());
        let revision = document.structure_revision();
        document
            .apply(EditCommand::SetOffset {
                joint: SPINE_END,
                offset: Vec3::new(0.0, 12.5, 2.0),
            })
            .expect("End Sites have offsets");
        assert_eq!(
            document.skeleton().joint(SPINE_END).offset,
            Vec3::new(0.0, 12.5, 2.0)
        );
        assert!(document.structure_revision() > revision);
        assert!(document.is_dirty());
        // The same offset again is no change.
        document
            .apply(EditCommand::SetOffset {
                joint: SPINE_END,
                offset: Vec3::new(0.0, 12.5, 2.0),
            })
            .expect("the same offset");
        assert_eq!(document.undo_step_count(), 1);
        assert!(document.undo());
        assert_eq!(document.captured(), &captured_clip());
        assert!(!document.is_dirty());
    }

    #[test]
    fn bad_skeleton_commands_are_refused_and_change_nothing() {
        let mut document = document();
        document.apply(set_key(1, 4, 3.0)).expect("a key");
        document.mark_saved();
        let before = document.captured().clone();
        let revision = document.structure_revision();
        let refusals = [
            (
                add(SPINE, "Spine", Vec3::Y, ChannelLayout::JOINT),
                EditError::DuplicateName {
                    name: "Spine".into(),
                },
            ),
            (
                add(SPINE, "", Vec3::Y, ChannelLayout::JOINT),
                EditError::BadName { name: "".into() },
            ),
            (
                add(SPINE, "Arm{", Vec3::Y, ChannelLayout::JOINT),
                EditError::BadName {
                    name: "Arm{".into(),
                },
            ),
            (
                add(
                    SPINE,
                    "Arm",
                    Vec3::new(0.0, f32::NAN, 0.0),
                    ChannelLayout::JOINT,
                ),
                EditError::OffsetNotFinite { name: "Arm".into() },
            ),
            (
                add(JointId(3), "Arm", Vec3::Y, ChannelLayout::JOINT),
                EditError::JointOutOfRange {
                    joint: JointId(3),
                    joint_count: 3,
                },
            ),
            (
                EditCommand::InsertJoint {
                    above: SPINE,
                    name: "Hips".into(),
                },
                EditError::DuplicateName {
                    name: "Hips".into(),
                },
            ),
            (
                EditCommand::DeleteJoint { joint: JointId(9) },
                EditError::JointOutOfRange {
                    joint: JointId(9),
                    joint_count: 3,
                },
            ),
            (
                EditCommand::SetOffset {
                    joint: SPINE,
                    offset: Vec3::new(f32::INFINITY, 0.0, 0.0),
                },
                EditError::OffsetNotFinite {
                    name: "Spine".into(),
                },
            ),
            (
                EditCommand::MoveJoint {
                    joint: SPINE,
                    to_index: 1,
                },
                EditError::SiblingPlaceOutOfRange {
                    index: 1,
                    sibling_count: 1,
                },
            ),
            (EditCommand::SetFrameCount(0), EditError::NoFrames),
            (
                EditCommand::SetFrameCount(usize::MAX),
                EditError::TooManyFrames {
                    frame_count: usize::MAX,
                    channel_count: 5,
                },
            ),
            (
                EditCommand::SetFrameTime(0.0),
                EditError::BadFrameTime { secs: "0".into() },
            ),
            (
                EditCommand::SetFrameTime(f64::NAN),
                EditError::BadFrameTime { secs: "NaN".into() },
            ),
            (
                // A batch fails as a whole: the joint it added is taken out again.
                EditCommand::Batch(vec![
                    add(SPINE, "Chest", Vec3::Y, ChannelLayout::JOINT),
                    EditCommand::SetFrameCount(80),
                    add(SPINE, "Chest", Vec3::Y, ChannelLayout::JOINT),
                ]),
                EditError::DuplicateName {
                    name: "Chest".into(),
                },
            ),
        ];
        for (command, error) in refusals {
            assert_eq!(document.apply(command.clone()), Err(error), "{command:?}");
            assert_eq!(document.captured(), &before, "{command:?}");
        }
        assert_eq!(document.undo_step_count(), 1);
        assert_eq!(document.key_at(1, 4).map(|key| key.value), Some(3.0));
        assert!(!document.is_dirty());
        // Refusals may build and throw away a skeleton, but a batch that is rolled back
        // says that the skeleton went and came back.
        assert!(document.structure_revision() >= revision);
    }

    #[test]
    fn new_channels_keep_each_axis_and_start_at_rest() {
        let mut document = document();
        document
            .apply(set_key(4, 20, -15.0))
            .expect("a key on Spine's Yrotation");
        let layout = ChannelLayout {
            positions: true,
            rotation_order: RotationOrder::Yxz,
        };
        document
            .apply(EditCommand::SetChannels {
                joint: SPINE,
                channels: layout,
            })
            .expect("a layout");
        assert_eq!(document.channel_layout(SPINE), Some(layout));
        assert_eq!(
            document.skeleton().joint(SPINE).channels,
            [
                Channel::PositionX,
                Channel::PositionY,
                Channel::PositionZ,
                Channel::RotationY,
                Channel::RotationX,
                Channel::RotationZ
            ]
        );
        let original = Document::new(captured_clip());
        assert_eq!(
            column(&document, column_of(&document, "Spine", Channel::RotationX)),
            column(&original, 3)
        );
        let spine_y = column_of(&document, "Spine", Channel::RotationY);
        assert_eq!(
            document.key_at(spine_y, 20).map(|key| key.value),
            Some(-15.0)
        );
        assert_eq!(
            captured_column(&document, spine_y),
            captured_column(&original, 4)
        );
        assert_eq!(column(&document, spine_y)[20], -15.0);
        // New positions are the offset (they replace it, so nothing moves); new rotations 0.
        let spine_z = column_of(&document, "Spine", Channel::RotationZ);
        assert!(column(&document, spine_z).iter().all(|&angle| angle == 0.0));
        let spine_py = column_of(&document, "Spine", Channel::PositionY);
        assert!(column(&document, spine_py).iter().all(|&y| y == 10.0));
        // Hips' columns are where they were.
        for channel in 0..3 {
            assert_eq!(column(&document, channel), column(&original, channel));
        }
        // The same layout again changes nothing; removing positions drops their columns.
        document
            .apply(EditCommand::SetChannels {
                joint: SPINE,
                channels: layout,
            })
            .expect("the same layout");
        assert_eq!(document.undo_step_count(), 2);
        document
            .apply(EditCommand::SetChannels {
                joint: SPINE,
                channels: ChannelLayout::JOINT,
            })
            .expect("a layout");
        assert_eq!(document.channel_count(), 6);
        assert_eq!(document.skeleton().rotation_order(SPINE), "ZXY");
        let spine_y = column_of(&document, "Spine", Channel::RotationY);
        assert_eq!(
            document.key_at(spine_y, 20).map(|key| key.value),
            Some(-15.0)
        );
        while document.undo() {}
        assert_eq!(document.captured(), &captured_clip());
    }

    #[test]
    fn moving_a_joint_among_its_siblings_takes_its_subtree_and_columns() {
        let mut document = document();
        document
            .apply(add(
                HIPS,
                "Leg",
                Vec3::new(5.0, -10.0, 0.0),
                ChannelLayout::JOINT,
            ))
            .expect("a valid joint");
        let leg = document.find_joint("Leg").expect("leg");
        document.apply(set_key(5, 2, 7.0)).expect("a key on Leg");
        document
            .apply(EditCommand::MoveJoint {
                joint: leg,
                to_index: 1,
            })
            .expect("already there");
        assert_eq!(document.undo_step_count(), 2);
        document
            .apply(EditCommand::MoveJoint {
                joint: leg,
                to_index: 0,
            })
            .expect("a valid place");
        assert_eq!(
            names(&document),
            ["Hips", "Leg", "Leg End", "Spine", "Spine End"]
        );
        let leg = document.find_joint("Leg").expect("leg");
        let spine = document.find_joint("Spine").expect("spine");
        assert_eq!(document.sibling_place(leg), Some((0, 2)));
        assert_eq!(document.sibling_place(spine), Some((1, 2)));
        assert_eq!(
            document.sibling_place(document.end_site_of(leg).expect("tip")),
            None
        );
        assert_eq!(document.sibling_place(HIPS), Some((0, 1)));
        assert_eq!(document.skeleton().first_channel(leg), 3);
        assert_eq!(document.key_at(3, 2).map(|key| key.value), Some(7.0));
        let original = Document::new(captured_clip());
        assert_eq!(column(&document, 6), column(&original, 3));
        assert_eq!(column(&document, 7), column(&original, 4));
        assert!(document.undo());
        assert_eq!(
            names(&document),
            ["Hips", "Spine", "Spine End", "Leg", "Leg End"]
        );
    }

    #[test]
    fn the_frame_count_and_frame_time_change_with_undo() {
        let mut document = document();
        document
            .apply(EditCommand::Batch(vec![
                set_key(2, 10, 1.0),
                set_key(2, 30, 2.0),
            ]))
            .expect("keys");
        document
            .apply(EditCommand::SetFrameCount(50))
            .expect("longer");
        assert_eq!(document.frame_count(), 50);
        let last = document.captured().motion.frame(FRAMES - 1).to_vec();
        for frame in FRAMES..50 {
            assert_eq!(document.captured().motion.frame(frame), &last[..]);
        }
        document
            .apply(EditCommand::SetFrameCount(20))
            .expect("shorter");
        assert_eq!(document.frame_count(), 20);
        assert_eq!(document.keyed_frames(), [10]);
        document
            .apply(EditCommand::SetFrameTime(0.01))
            .expect("100 fps");
        assert_eq!(document.captured().motion.frame_time_secs(), 0.01);
        assert_eq!(document.baked_clip().motion.frame_time_secs(), 0.01);
        assert!(document.undo());
        assert_eq!(document.captured().motion.frame_time_secs(), 1.0 / 30.0);
        assert!(document.undo());
        assert_eq!(document.keyed_frames(), [10, 30]);
        assert!(document.undo());
        assert_eq!(document.captured(), &captured_clip());
    }

    #[test]
    fn a_drag_is_one_step_that_keeps_one_copy() {
        let mut document = document();
        document.begin_group();
        // Dragging an offset, then the frame count.
        for step in 0..20 {
            document
                .apply(EditCommand::SetOffset {
                    joint: SPINE,
                    offset: Vec3::new(step as f32, 10.0, 0.0),
                })
                .expect("an offset");
        }
        for step in 0..20 {
            document
                .apply(EditCommand::SetFrameCount(41 + step))
                .expect("frames");
        }
        document.end_group();
        assert_eq!(document.undo_step_count(), 1);
        assert_eq!(document.last_undo_step_len(), Some(2));
        assert!(document.undo());
        assert_eq!(document.captured(), &captured_clip());
        assert!(document.redo());
        assert_eq!(document.frame_count(), 60);
        assert_eq!(
            document.skeleton().joint(SPINE).offset,
            Vec3::new(19.0, 10.0, 0.0)
        );

        // Building and keying a joint in one group is one step too.
        let mut document = Document::new(captured_clip());
        document.begin_group();
        document
            .apply(add(SPINE, "Head", Vec3::Y, ChannelLayout::JOINT))
            .expect("a joint");
        let head = column_of(&document, "Head", Channel::RotationY);
        document.apply(set_key(head, 3, 40.0)).expect("a key");
        document
            .apply(EditCommand::SetChannels {
                joint: document.find_joint("Head").expect("head"),
                channels: ChannelLayout::ROOT,
            })
            .expect("a layout");
        document.end_group();
        let head = column_of(&document, "Head", Channel::RotationY);
        assert_eq!(document.key_at(head, 3).map(|key| key.value), Some(40.0));
        assert_eq!(document.undo_step_count(), 1);
        assert!(document.undo());
        assert_eq!(document.captured(), &captured_clip());
        assert_eq!(document.key_count(), 0);
    }

    #[test]
    fn dirty_tracking_follows_skeleton_changes() {
        let mut document = document();
        document
            .apply(add(SPINE, "Head", Vec3::Y, ChannelLayout::JOINT))
            .expect("a joint");
        assert!(document.is_dirty());
        document.mark_saved();
        assert!(!document.is_dirty());
        assert!(document.undo());
        assert!(document.is_dirty());
        assert!(document.redo());
        assert!(!document.is_dirty());
        document
            .apply(EditCommand::SetFrameTime(0.5))
            .expect("a frame time");
        assert!(document.is_dirty());
        assert!(document.undo());
        assert!(!document.is_dirty());
    }

    #[test]
    fn renames_are_taken_into_the_new_skeleton() {
        let mut document = document();
        document
            .apply(EditCommand::RenameJoint {
                joint: SPINE,
                name: "Torso".into(),
            })
            .expect("a name");
        document
            .apply(add(HIPS, "Leg", Vec3::X, ChannelLayout::JOINT))
            .expect("a joint");
        assert_eq!(
            names(&document),
            ["Hips", "Torso", "Torso End", "Leg", "Leg End"]
        );
        assert_eq!(document.skeleton().joint(SPINE).name, "Torso");
        assert_eq!(document.baked_clip().skeleton, *document.skeleton());
        // A rename after the change is one on the new skeleton.
        document
            .apply(EditCommand::RenameJoint {
                joint: document.find_joint("Leg").expect("leg"),
                name: "Tail".into(),
            })
            .expect("a name");
        assert_eq!(document.find_joint("Tail"), Some(JointId(3)));
        assert_eq!(
            document.baked_clip().skeleton.joint(JointId(3)).name,
            "Tail"
        );
        assert!(document.undo());
        assert!(document.undo());
        assert_eq!(names(&document), ["Hips", "Torso", "Spine End"]);
        assert_eq!(document.skeleton().joint(SPINE).name, "Spine");
        assert!(document.undo());
        assert!(!document.is_dirty());
    }

    #[test]
    fn free_names_count_up_from_two() {
        let mut document = document();
        assert_eq!(document.free_joint_name("Arm"), "Arm");
        assert_eq!(document.free_joint_name("Spine"), "Spine2");
        assert_eq!(document.free_joint_name(" bad"), "Joint");
        document
            .apply(add(SPINE, "Spine2", Vec3::Y, ChannelLayout::JOINT))
            .expect("a joint");
        assert_eq!(document.free_joint_name("Spine"), "Spine3");
        assert_eq!(
            document.find_joint("Spine2 End"),
            None,
            "End Sites are not found"
        );
    }

    #[test]
    fn a_new_character_is_a_clean_rest_pose_with_hold() {
        let document = Document::new_character(Template::Chain, Timing::default()).expect("valid");
        assert_eq!(document.falloff(), Falloff::Hold);
        assert!(!document.is_dirty());
        assert!(!document.can_undo());
        assert_eq!(document.frame_count(), 60);
        assert_end_sites_on_leaves(document.skeleton());
        assert_eq!(document.find_joint("Segment4"), Some(JointId(4)));
    }

    #[test]
    fn deleting_a_joint_refuses_offsets_that_would_add_up_to_infinity() {
        let mut document = document();
        let far = Vec3::new(0.0, f32::MAX, 0.0);
        document
            .apply(add(SPINE, "Arm", far, ChannelLayout::JOINT))
            .expect("a finite offset");
        // Deleting Arm would move its End Site to 2 * f32::MAX.
        let arm = document.find_joint("Arm").expect("added");
        let before = document.skeleton().clone();
        assert_eq!(
            document.apply(EditCommand::DeleteJoint { joint: arm }),
            Err(EditError::OffsetNotFinite { name: "Arm".into() })
        );
        assert_eq!(document.skeleton(), &before);
    }
}

//! Joints, their channels and the checks that make a skeleton usable by forward kinematics.

use glam::Vec3;

/// Index of a joint in its [`Skeleton`]; parents always have smaller ids than their children.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct JointId(pub u32);

impl JointId {
    /// The first joint of every skeleton (its first root).
    pub const ROOT: JointId = JointId(0);

    /// The id as an index into [`Skeleton::joints`].
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One animated degree of freedom of a joint, as named in a BVH `CHANNELS` line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Channel {
    /// `Xposition`: translation along x, in file units.
    PositionX,
    /// `Yposition`: translation along y, in file units.
    PositionY,
    /// `Zposition`: translation along z, in file units.
    PositionZ,
    /// `Xrotation`: rotation about x, in degrees.
    RotationX,
    /// `Yrotation`: rotation about y, in degrees.
    RotationY,
    /// `Zrotation`: rotation about z, in degrees.
    RotationZ,
}

impl Channel {
    /// All six channels, positions first.
    pub const ALL: [Channel; 6] = [
        Channel::PositionX,
        Channel::PositionY,
        Channel::PositionZ,
        Channel::RotationX,
        Channel::RotationY,
        Channel::RotationZ,
    ];

    /// The name a BVH file uses for this channel.
    pub fn bvh_name(self) -> &'static str {
        match self {
            Channel::PositionX => "Xposition",
            Channel::PositionY => "Yposition",
            Channel::PositionZ => "Zposition",
            Channel::RotationX => "Xrotation",
            Channel::RotationY => "Yrotation",
            Channel::RotationZ => "Zrotation",
        }
    }

    /// Parses a channel name in any letter case (`Xrotation`, `XROTATION`, `xrotation`).
    pub fn from_bvh_name(name: &str) -> Option<Channel> {
        Channel::ALL
            .into_iter()
            .find(|channel| channel.bvh_name().eq_ignore_ascii_case(name))
    }

    /// The axis this channel moves along or about: 0 for x, 1 for y, 2 for z.
    pub fn axis(self) -> usize {
        match self {
            Channel::PositionX | Channel::RotationX => 0,
            Channel::PositionY | Channel::RotationY => 1,
            Channel::PositionZ | Channel::RotationZ => 2,
        }
    }

    /// Whether this is a rotation (degrees) rather than a position (file units).
    pub fn is_rotation(self) -> bool {
        matches!(
            self,
            Channel::RotationX | Channel::RotationY | Channel::RotationZ
        )
    }
}

/// The order in which a joint's three rotation channels compose, as its `CHANNELS` line lists
/// them: `Zxy` is `Zrotation Xrotation Yrotation`, `R = Rz * Rx * Ry`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum RotationOrder {
    /// `Xrotation Yrotation Zrotation`.
    Xyz,
    /// `Xrotation Zrotation Yrotation`.
    Xzy,
    /// `Yrotation Xrotation Zrotation`.
    Yxz,
    /// `Yrotation Zrotation Xrotation`.
    Yzx,
    /// `Zrotation Xrotation Yrotation`, the common motion-capture order (the demo's).
    #[default]
    Zxy,
    /// `Zrotation Yrotation Xrotation`.
    Zyx,
}

impl RotationOrder {
    /// All six orders.
    pub const ALL: [RotationOrder; 6] = [
        RotationOrder::Xyz,
        RotationOrder::Xzy,
        RotationOrder::Yxz,
        RotationOrder::Yzx,
        RotationOrder::Zxy,
        RotationOrder::Zyx,
    ];

    /// The rotation channels in this order.
    pub fn channels(self) -> [Channel; 3] {
        use Channel::{RotationX as X, RotationY as Y, RotationZ as Z};
        match self {
            RotationOrder::Xyz => [X, Y, Z],
            RotationOrder::Xzy => [X, Z, Y],
            RotationOrder::Yxz => [Y, X, Z],
            RotationOrder::Yzx => [Y, Z, X],
            RotationOrder::Zxy => [Z, X, Y],
            RotationOrder::Zyx => [Z, Y, X],
        }
    }

    /// The order as [`Skeleton::rotation_order`] writes it: `"ZXY"`.
    pub fn name(self) -> &'static str {
        match self {
            RotationOrder::Xyz => "XYZ",
            RotationOrder::Xzy => "XZY",
            RotationOrder::Yxz => "YXZ",
            RotationOrder::Yzx => "YZX",
            RotationOrder::Zxy => "ZXY",
            RotationOrder::Zyx => "ZYX",
        }
    }

    /// The order of a channel list's rotation channels, when it has all three.
    pub fn of_channels(channels: &[Channel]) -> Option<RotationOrder> {
        let rotations: Vec<Channel> = channels
            .iter()
            .copied()
            .filter(|channel| channel.is_rotation())
            .collect();
        RotationOrder::ALL
            .into_iter()
            .find(|order| order.channels()[..] == rotations[..])
    }
}

/// The channels the character creator gives a joint: the three position channels or none,
/// then the three rotation channels in one of the six orders.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ChannelLayout {
    /// Whether the joint has `Xposition Yposition Zposition` (listed first).
    pub positions: bool,
    /// The order of its rotation channels.
    pub rotation_order: RotationOrder,
}

impl ChannelLayout {
    /// A root's channels: positions, then rotations in ZXY order.
    pub const ROOT: ChannelLayout = ChannelLayout {
        positions: true,
        rotation_order: RotationOrder::Zxy,
    };

    /// Any other joint's channels: rotations in ZXY order.
    pub const JOINT: ChannelLayout = ChannelLayout {
        positions: false,
        rotation_order: RotationOrder::Zxy,
    };

    /// The channels in file order.
    pub fn channels(self) -> Vec<Channel> {
        let positions: &[Channel] = if self.positions {
            &[Channel::PositionX, Channel::PositionY, Channel::PositionZ]
        } else {
            &[]
        };
        let mut channels = positions.to_vec();
        channels.extend(self.rotation_order.channels());
        channels
    }

    /// The layout whose [`ChannelLayout::channels`] are exactly `channels`, if there is one
    /// (a captured joint may have channels no layout gives, such as one rotation).
    pub fn of_channels(channels: &[Channel]) -> Option<ChannelLayout> {
        let order = RotationOrder::of_channels(channels)?;
        [false, true]
            .into_iter()
            .map(|positions| ChannelLayout {
                positions,
                rotation_order: order,
            })
            .find(|layout| layout.channels() == channels)
    }
}

/// A joint or End Site of a skeleton.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The name from the file (End Sites are named after their parent, e.g. `Head End`).
    pub name: String,
    /// The parent joint; `None` for a root.
    pub parent: Option<JointId>,
    /// Translation from the parent joint to this one at rest, in file units.
    pub offset: Vec3,
    /// Animated channels in file order; empty for End Sites.
    pub channels: Vec<Channel>,
    /// Whether this is an End Site (a leaf marker with no channels).
    pub is_end_site: bool,
}

/// Why a list of joints does not form a skeleton.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SkeletonError {
    /// A joint's parent comes after it (or is itself).
    #[error("joint {joint} is listed before its parent")]
    ParentAfterChild {
        /// The joint's name.
        joint: String,
    },
    /// An End Site has channels or children.
    #[error("End Site {joint} has channels or children")]
    EndSiteNotALeaf {
        /// The End Site's name.
        joint: String,
    },
    /// A channel appears twice on one joint, or a joint has more than six.
    #[error("joint {joint} lists channel {channel} twice")]
    DuplicateChannel {
        /// The joint's name.
        joint: String,
        /// The repeated channel's BVH name.
        channel: &'static str,
    },
    /// A name that a BVH file cannot hold (empty, or with a line break or brace).
    #[error("joint name {name:?} cannot be written to a BVH file")]
    UnwritableName {
        /// The offending name.
        name: String,
    },
    /// A joint does not directly follow its parent's earlier subtree (the order a BVH file
    /// nests joints in).
    #[error("joint {joint} is not in depth-first order after its parent")]
    NotDepthFirst {
        /// The joint's name.
        joint: String,
    },
    /// A parent's index is past the end of the joint list.
    #[error("joint {joint} names a parent that does not exist")]
    MissingParent {
        /// The joint's name.
        joint: String,
    },
}

/// Joints in depth-first order (each joint's subtree follows it, as a BVH file nests them)
/// with their channel layout.
///
/// The channels of a frame are laid out joint by joint in this order, each joint's channels in
/// the order they are listed, exactly as in a BVH motion row.
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    joints: Vec<Joint>,
    first_channel: Vec<usize>,
    channel_count: usize,
}

impl Skeleton {
    /// Checks the joints and computes the channel layout.
    pub fn new(joints: Vec<Joint>) -> Result<Skeleton, SkeletonError> {
        let mut first_channel = Vec::with_capacity(joints.len());
        let mut channel_count = 0;
        let mut has_child = vec![false; joints.len()];
        // Ancestors of the joint being checked, innermost last.
        let mut open: Vec<usize> = Vec::new();
        for (index, joint) in joints.iter().enumerate() {
            // An End Site's name (`<parent> End`) is never written, so only joints' names count.
            if !joint.is_end_site && !is_writable_name(&joint.name) {
                return Err(SkeletonError::UnwritableName {
                    name: joint.name.clone(),
                });
            }
            if let Some(parent) = joint.parent {
                if parent.index() >= joints.len() {
                    return Err(SkeletonError::MissingParent {
                        joint: joint.name.clone(),
                    });
                }
                if parent.index() >= index {
                    return Err(SkeletonError::ParentAfterChild {
                        joint: joint.name.clone(),
                    });
                }
                has_child[parent.index()] = true;
            }
            let parent = joint.parent.map(JointId::index);
            while open.last().copied() != parent {
                if open.pop().is_none() {
                    return Err(SkeletonError::NotDepthFirst {
                        joint: joint.name.clone(),
                    });
                }
            }
            open.push(index);
            let mut seen = [false; 6];
            for &channel in &joint.channels {
                let slot = channel.axis() + if channel.is_rotation() { 3 } else { 0 };
                if seen[slot] {
                    return Err(SkeletonError::DuplicateChannel {
                        joint: joint.name.clone(),
                        channel: channel.bvh_name(),
                    });
                }
                seen[slot] = true;
            }
            first_channel.push(channel_count);
            channel_count += joint.channels.len();
        }
        for (joint, &has_child) in joints.iter().zip(&has_child) {
            if joint.is_end_site && (has_child || !joint.channels.is_empty()) {
                return Err(SkeletonError::EndSiteNotALeaf {
                    joint: joint.name.clone(),
                });
            }
        }
        Ok(Skeleton {
            joints,
            first_channel,
            channel_count,
        })
    }

    /// All joints and End Sites, parents first.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// One joint.
    pub fn joint(&self, id: JointId) -> &Joint {
        &self.joints[id.index()]
    }

    /// Ids of all joints and End Sites.
    pub fn ids(&self) -> impl Iterator<Item = JointId> + '_ {
        (0..self.joints.len() as u32).map(JointId)
    }

    /// Number of channels in one frame row.
    pub fn channel_count(&self) -> usize {
        self.channel_count
    }

    /// Index in a frame row of the joint's first channel.
    pub fn first_channel(&self, id: JointId) -> usize {
        self.first_channel[id.index()]
    }

    /// The joints that have no parent (a file may hold several skeletons).
    pub fn roots(&self) -> impl Iterator<Item = JointId> + '_ {
        self.ids().filter(|&id| self.joint(id).parent.is_none())
    }

    /// The joint's children (End Sites included), in order.
    pub fn children(&self, id: JointId) -> impl Iterator<Item = JointId> + '_ {
        self.ids()
            .skip(id.index() + 1)
            .filter(move |&child| self.joint(child).parent == Some(id))
    }

    /// Changes a joint's OFFSET; the structure and channel layout stay as they are.
    pub(crate) fn set_offset(&mut self, id: JointId, offset: Vec3) {
        self.joints[id.index()].offset = offset;
    }

    /// The first joint with this name.
    pub fn find(&self, name: &str) -> Option<JointId> {
        self.ids().find(|&id| self.joint(id).name == name)
    }

    /// The row index of `channel` on the joint, if the joint has it.
    pub fn channel_index(&self, id: JointId, channel: Channel) -> Option<usize> {
        let joint = self.joint(id);
        joint
            .channels
            .iter()
            .position(|&c| c == channel)
            .map(|position| self.first_channel(id) + position)
    }

    /// The joints above `id`, nearest first, up to its root (a loop over parents, no
    /// recursion).
    pub fn ancestors(&self, id: JointId) -> impl Iterator<Item = JointId> + '_ {
        std::iter::successors(
            self.joints.get(id.index()).and_then(|joint| joint.parent),
            |parent| {
                self.joints
                    .get(parent.index())
                    .and_then(|joint| joint.parent)
            },
        )
    }

    /// `id` and up to `bones` joints above it, from `id` up: the joints a chain of that many
    /// bones ending at `id` turns, and the end itself.
    pub fn chain_from(&self, id: JointId, bones: usize) -> impl Iterator<Item = JointId> + '_ {
        std::iter::once(id)
            .chain(self.ancestors(id))
            .take(bones.saturating_add(1))
    }

    /// The rotation channels' columns of [`Skeleton::chain_from`]'s joints.
    pub fn chain_rotation_columns(&self, id: JointId, bones: usize) -> Vec<usize> {
        self.chain_from(id, bones)
            .flat_map(|joint| self.rotation_channels(joint).map(|(column, _)| column))
            .collect()
    }

    /// `id` and the `bones` joints above it, top first; `None` when it has fewer above it.
    pub fn chain_above(&self, id: JointId, bones: usize) -> Option<Vec<JointId>> {
        let mut chain: Vec<JointId> = self.chain_from(id, bones).collect();
        (chain.len() == bones.saturating_add(1)).then(|| {
            chain.reverse();
            chain
        })
    }

    /// The joint's rotation channels in file order, each as `(row index, axis)` (axis 0, 1, 2
    /// for x, y, z).
    pub fn rotation_channels(&self, id: JointId) -> impl Iterator<Item = (usize, usize)> + '_ {
        let first = self.first_channel(id);
        self.joint(id)
            .channels
            .iter()
            .enumerate()
            .filter(|(_, channel)| channel.is_rotation())
            .map(move |(offset, channel)| (first + offset, channel.axis()))
    }

    /// The joint's rotation channels as an order string such as `ZXY`; empty when it has none.
    pub fn rotation_order(&self, id: JointId) -> String {
        self.joint(id)
            .channels
            .iter()
            .filter(|channel| channel.is_rotation())
            .map(|channel| ['X', 'Y', 'Z'][channel.axis()])
            .collect()
    }

    /// Rest-pose (all channels zero, offsets only) position of every joint, in file units.
    pub fn rest_positions(&self) -> Vec<Vec3> {
        let mut positions: Vec<Vec3> = Vec::with_capacity(self.joints.len());
        for joint in &self.joints {
            let parent_position = joint
                .parent
                .map_or(Vec3::ZERO, |parent| positions[parent.index()]);
            positions.push(parent_position + joint.offset);
        }
        positions
    }

    /// Vertical (y) extent of the rest pose, in file units.
    pub fn rest_height(&self) -> f32 {
        let positions = self.rest_positions();
        let (low, high) = positions
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(low, high), p| {
                (low.min(p.y), high.max(p.y))
            });
        if positions.is_empty() {
            0.0
        } else {
            high - low
        }
    }

    /// Whether two skeletons have the same joints, parents, End Sites and channel lists
    /// (names and offsets may differ).
    pub fn same_structure(&self, other: &Skeleton) -> bool {
        self.joints.len() == other.joints.len()
            && self.joints.iter().zip(&other.joints).all(|(a, b)| {
                a.parent == b.parent && a.is_end_site == b.is_end_site && a.channels == b.channels
            })
    }
}

/// Longest joint name, in bytes (real names are a few dozen): the reader refuses a longer one,
/// and the editor does not give one, so that a saved file always reads back and a name is
/// never too long to show.
pub const MAX_JOINT_NAME_BYTES: usize = 1024;

/// Whether a BVH file can hold this joint name on its `JOINT` line.
pub fn is_writable_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= MAX_JOINT_NAME_BYTES
        && name.trim() == name
        && !name.contains(['\n', '\r', '{', '}'])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_writable_name_is_one_line_without_braces_and_at_most_a_kibibyte() {
        assert!(is_writable_name("mixamorig:LeftArm"));
        assert!(is_writable_name(&"N".repeat(MAX_JOINT_NAME_BYTES)));
        assert!(!is_writable_name(&"N".repeat(MAX_JOINT_NAME_BYTES + 1)));
        for bad in ["", " Hips", "Hi{ps", "Hips\nJOINT"] {
            assert!(!is_writable_name(bad), "{bad:?}");
        }
    }

    fn joint(name: &str, parent: Option<u32>, channels: Vec<Channel>) -> Joint {
        Joint {
            name: name.to_owned(),
            parent: parent.map(JointId),
            offset: Vec3::Y,
            channels,
            is_end_site: false,
        }
    }

    #[test]
    fn channel_layout_follows_joint_order() {
        let skeleton = Skeleton::new(vec![
            joint("Hips", None, vec![Channel::PositionX, Channel::RotationZ]),
            joint(
                "Spine",
                Some(0),
                vec![Channel::RotationX, Channel::RotationY],
            ),
        ])
        .expect("valid skeleton");
        assert_eq!(skeleton.channel_count(), 4);
        assert_eq!(skeleton.first_channel(JointId(1)), 2);
        assert_eq!(
            skeleton.channel_index(JointId(1), Channel::RotationY),
            Some(3)
        );
        assert_eq!(skeleton.rotation_order(JointId(1)), "XY");
        assert_eq!(skeleton.rest_height(), 1.0);
    }

    #[test]
    fn a_child_before_its_parent_is_rejected() {
        let result = Skeleton::new(vec![joint("A", Some(1), vec![]), joint("B", None, vec![])]);
        assert!(matches!(
            result,
            Err(SkeletonError::ParentAfterChild { .. })
        ));
    }

    #[test]
    fn joints_must_be_in_depth_first_order() {
        let result = Skeleton::new(vec![
            joint("A", None, vec![]),
            joint("B", Some(0), vec![]),
            joint("C", Some(0), vec![]),
            joint("D", Some(1), vec![]),
        ]);
        assert!(matches!(result, Err(SkeletonError::NotDepthFirst { .. })));
        let forest = Skeleton::new(vec![
            joint("A", None, vec![]),
            joint("B", Some(0), vec![]),
            joint("C", None, vec![]),
            joint("D", Some(2), vec![]),
        ]);
        assert!(forest.is_ok());
    }

    #[test]
    fn a_repeated_channel_is_rejected() {
        let result = Skeleton::new(vec![joint(
            "A",
            None,
            vec![Channel::RotationX, Channel::RotationX],
        )]);
        assert!(matches!(
            result,
            Err(SkeletonError::DuplicateChannel { .. })
        ));
    }

    #[test]
    fn channel_layouts_list_positions_then_rotations_and_are_recognised() {
        assert_eq!(
            ChannelLayout::ROOT.channels(),
            [
                Channel::PositionX,
                Channel::PositionY,
                Channel::PositionZ,
                Channel::RotationZ,
                Channel::RotationX,
                Channel::RotationY
            ]
        );
        for order in RotationOrder::ALL {
            let name: String = order
                .channels()
                .iter()
                .map(|channel| ['X', 'Y', 'Z'][channel.axis()])
                .collect();
            assert_eq!(name, order.name());
            for positions in [false, true] {
                let layout = ChannelLayout {
                    positions,
                    rotation_order: order,
                };
                assert_eq!(ChannelLayout::of_channels(&layout.channels()), Some(layout));
            }
        }
        assert_eq!(ChannelLayout::of_channels(&[Channel::RotationX]), None);
        // Positions after the rotations are not a layout.
        assert_eq!(
            ChannelLayout::of_channels(&[
                Channel::RotationZ,
                Channel::RotationX,
                Channel::RotationY,
                Channel::PositionX,
                Channel::PositionY,
                Channel::PositionZ
            ]),
            None
        );
        assert_eq!(
            RotationOrder::of_channels(&[
                Channel::PositionX,
                Channel::RotationY,
                Channel::RotationX,
                Channel::RotationZ
            ]),
            Some(RotationOrder::Yxz)
        );
    }

    #[test]
    fn children_are_listed_in_order() {
        let skeleton = Skeleton::new(vec![
            joint("A", None, vec![]),
            joint("B", Some(0), vec![]),
            joint("C", Some(1), vec![]),
            joint("D", Some(0), vec![]),
        ])
        .expect("valid skeleton");
        let children: Vec<JointId> = skeleton.children(JointId(0)).collect();
        assert_eq!(children, [JointId(1), JointId(3)]);
        assert_eq!(skeleton.children(JointId(3)).count(), 0);
    }

    #[test]
    fn channel_names_parse_in_any_case() {
        assert_eq!(
            Channel::from_bvh_name("XROTATION"),
            Some(Channel::RotationX)
        );
        assert_eq!(
            Channel::from_bvh_name("yposition"),
            Some(Channel::PositionY)
        );
        assert_eq!(Channel::from_bvh_name("Wrotation"), None);
    }
}

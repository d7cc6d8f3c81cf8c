//! The editor panel's joint hierarchy as a flat list of rows: one pass over the skeleton's
//! depth-first order decides which rows an open or closed branch shows, and only the rows in
//! view are laid out, so a skeleton 200 000 joints deep or wide costs one linear pass a frame
//! and no recursion.

use std::collections::HashMap;

use egui::{RichText, Ui};

use crate::motion::{JointId, Skeleton};
use crate::session::SelectionCommand;
use crate::session::{Command, Session};
use crate::viewer::skeleton_panel;

/// Branches deeper than this start closed (every real skeleton's fingers and toes are
/// shallower, so they show whole).
pub const DEFAULT_OPEN_DEPTH: usize = 16;

/// Indentation stops growing past this share of the tree's width; deeper rows say their
/// depth instead.
const MAX_INDENT_SHARE_OF_WIDTH: f32 = 0.6;

/// The least indentation per level, in points.
const MIN_INDENT: f32 = 6.0;

/// One row of the tree: a joint that is not an End Site, with every ancestor open.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TreeRow {
    /// The joint.
    pub joint: JointId,
    /// How many ancestors it has (a root is at depth 0).
    pub depth: usize,
    /// Whether it has children other than End Sites (and so a branch to open or close).
    pub has_children: bool,
}

/// The rows to show for `skeleton`, in its depth-first order, where `is_open(joint, depth)`
/// says whether a joint's branch is open. Linear in the joint count.
pub fn visible_rows(skeleton: &Skeleton, is_open: impl Fn(JointId, usize) -> bool) -> Vec<TreeRow> {
    let joints = skeleton.joints();
    let mut depth = vec![0usize; joints.len()];
    let mut has_children = vec![false; joints.len()];
    for (index, joint) in joints.iter().enumerate() {
        if let Some(parent) = joint.parent {
            // Parents come before their children, so the parent's depth is known.
            depth[index] = depth[parent.index()] + 1;
            if !joint.is_end_site {
                has_children[parent.index()] = true;
            }
        }
    }
    let mut rows = Vec::new();
    // The depth of the closed branch being skipped: its descendants follow it in
    // depth-first order, and the first joint at that depth or above ends them.
    let mut closed_at: Option<usize> = None;
    for (index, joint) in joints.iter().enumerate() {
        let joint_depth = depth[index];
        if closed_at.is_some_and(|closed| joint_depth > closed) {
            continue;
        }
        closed_at = None;
        if joint.is_end_site {
            continue;
        }
        let id = JointId(index as u32);
        rows.push(TreeRow {
            joint: id,
            depth: joint_depth,
            has_children: has_children[index],
        });
        if has_children[index] && !is_open(id, joint_depth) {
            closed_at = Some(joint_depth);
        }
    }
    rows
}

/// Which branches the user opened or closed, per character, remembered by egui between frames.
#[derive(Clone, Default)]
struct OpenBranches {
    /// `(character, joint) -> open`; joints not listed follow [`DEFAULT_OPEN_DEPTH`].
    chosen: HashMap<(usize, u32), bool>,
}

impl OpenBranches {
    fn is_open(&self, character: usize, joint: JointId, depth: usize) -> bool {
        self.chosen
            .get(&(character, joint.0))
            .copied()
            .unwrap_or(depth < DEFAULT_OPEN_DEPTH)
    }

    /// Opens every closed branch above `joint` so that its row shows; says whether any was
    /// closed. Walks up the parents once (no recursion).
    fn open_ancestors(&mut self, skeleton: &Skeleton, character: usize, joint: JointId) -> bool {
        let ancestors: Vec<JointId> = skeleton.ancestors(joint).collect();
        let mut opened = false;
        // The root is at depth 0, its child at 1, and so on.
        for (depth, &id) in ancestors.iter().rev().enumerate() {
            if !self.is_open(character, id, depth) {
                self.chosen.insert((character, id.0), true);
                opened = true;
            }
        }
        opened
    }
}

/// The document and the selected joint the tree showed last frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct TreeShows {
    document_id: u64,
    selected: Option<JointId>,
}

/// Where the tree scrolls to this frame.
#[derive(Clone, Copy, Debug)]
enum ScrollTarget {
    Top,
    Joint(JointId),
}

/// Draws the active character's tree in a scroll area of at most `max_height` points.
pub fn joint_tree_ui(
    ui: &mut Ui,
    session: &Session,
    character: usize,
    selected: Option<JointId>,
    max_height: f32,
    commands: &mut Vec<Command>,
) {
    let memory_id = ui.make_persistent_id("open joint branches");
    let mut branches: OpenBranches = ui.data(|data| data.get_temp(memory_id).unwrap_or_default());
    let state = &session.characters()[character];
    let skeleton = &state.clip().skeleton;
    // What the tree showed last frame: a new document starts at the top, a newly selected
    // joint (picked in the view, say) is brought into view with its branch opened.
    let shown_id = ui.make_persistent_id("joint tree shows");
    let shown_now = TreeShows {
        document_id: state.document.id(),
        selected,
    };
    let shown_before: Option<TreeShows> = ui.data(|data| data.get_temp(shown_id));
    let mut scroll_to: Option<ScrollTarget> = None;
    if shown_before != Some(shown_now) {
        ui.data_mut(|data| data.insert_temp(shown_id, shown_now));
        let new_document =
            shown_before.is_none_or(|before| before.document_id != shown_now.document_id);
        if let Some(joint) = selected {
            if branches.open_ancestors(skeleton, character, joint) {
                ui.data_mut(|data| data.insert_temp(memory_id, branches.clone()));
            }
            scroll_to = Some(ScrollTarget::Joint(joint));
        } else if new_document {
            scroll_to = Some(ScrollTarget::Top);
        }
    }
    let rows = visible_rows(skeleton, |joint, depth| {
        branches.is_open(character, joint, depth)
    });
    let row_height = ui.spacing().interact_size.y;
    let row_pitch = row_height + ui.spacing().item_spacing.y;
    let scroll_id = ui.make_persistent_id("joint tree");
    let offset_now =
        egui::scroll_area::State::load(ui.ctx(), scroll_id).map_or(0.0, |scroll| scroll.offset.y);
    let scroll_offset = scroll_to.and_then(|target| match target {
        ScrollTarget::Top => Some(0.0),
        // A row out of view comes to the middle of the tree's area (the scroll area clamps at
        // its ends); a row in view stays where it is.
        ScrollTarget::Joint(joint) => {
            let top = rows.iter().position(|row| row.joint == joint)? as f32 * row_pitch;
            let in_view = top >= offset_now && top + row_pitch <= offset_now + max_height;
            (!in_view).then(|| (top - 0.5 * (max_height - row_pitch)).max(0.0))
        }
    });
    // Deep trees indent less per level so that the names stay in the panel; past the
    // narrowest indentation, rows say their depth.
    let deepest_row = rows.iter().map(|row| row.depth).max().unwrap_or(0).max(1);
    let indent_room = ui.available_width() * MAX_INDENT_SHARE_OF_WIDTH;
    let indent = (indent_room / deepest_row as f32).clamp(MIN_INDENT, ui.spacing().indent);
    let max_indented_depth = (indent_room / indent).floor().max(1.0) as usize;
    let mut toggled: Option<(JointId, bool)> = None;
    let mut scroll_area = egui::ScrollArea::vertical()
        .id_salt("joint tree")
        .max_height(max_height)
        .auto_shrink([false, true]);
    if let Some(offset) = scroll_offset {
        scroll_area = scroll_area.vertical_scroll_offset(offset);
    }
    scroll_area.show_rows(ui, row_height, rows.len(), |ui, visible| {
        for row in &rows[visible] {
            ui.horizontal(|ui| {
                ui.set_height(row_height);
                ui.add_space(row.depth.min(max_indented_depth) as f32 * indent);
                if row.depth > max_indented_depth {
                    ui.weak(format!("{}", row.depth));
                }
                if row.has_children {
                    let open = branches.is_open(character, row.joint, row.depth);
                    let icon = if open { "⏷" } else { "⏵" };
                    let hint = if open { "Close" } else { "Open" };
                    if ui
                        .add(egui::Button::new(icon).frame(false).small())
                        .on_hover_text(hint)
                        .clicked()
                    {
                        toggled = Some((row.joint, !open));
                    }
                }
                joint_label_ui(ui, session, character, row.joint, selected, commands);
            });
        }
    });
    if let Some((joint, open)) = toggled {
        branches.chosen.insert((character, joint.0), open);
        ui.data_mut(|data| data.insert_temp(memory_id, branches));
    }
}

/// One joint's name, selectable, with the skeleton commands on right-click.
fn joint_label_ui(
    ui: &mut Ui,
    session: &Session,
    character: usize,
    joint: JointId,
    selected: Option<JointId>,
    commands: &mut Vec<Command>,
) {
    let document = &session.characters()[character].document;
    let name = document.joint_name(joint).unwrap_or_default();
    let label = if document.keys_of_joint(joint).next().is_some() {
        RichText::new(format!("{name} (keyed)"))
    } else {
        RichText::new(name)
    };
    let response = ui.selectable_label(selected == Some(joint), label);
    if response.clicked() {
        commands.push(SelectionCommand::SelectJoint(Some((character, joint))).into());
    }
    response.context_menu(|ui| {
        skeleton_panel::joint_commands(
            ui,
            skeleton_panel::JointTarget {
                session,
                character,
                joint,
            },
            commands,
        );
    });
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::motion::{Channel, Joint};

    fn joint(name: &str, parent: Option<u32>, is_end_site: bool) -> Joint {
        Joint {
            name: name.to_owned(),
            parent: parent.map(JointId),
            offset: Vec3::Y,
            channels: if is_end_site {
                Vec::new()
            } else {
                vec![Channel::RotationZ]
            },
            is_end_site,
        }
    }

    /// Hips with two legs of two joints and an End Site each, and a second root.
    fn two_legs() -> Skeleton {
        Skeleton::new(vec![
            joint("Hips", None, false),
            joint("LeftUpLeg", Some(0), false),
            joint("LeftLeg", Some(1), false),
            joint("LeftLeg End", Some(2), true),
            joint("RightUpLeg", Some(0), false),
            joint("RightLeg", Some(4), false),
            joint("RightLeg End", Some(5), true),
            joint("Prop", None, false),
        ])
        .expect("a valid skeleton")
    }

    fn names(skeleton: &Skeleton, rows: &[TreeRow]) -> Vec<String> {
        rows.iter()
            .map(|row| {
                format!(
                    "{}{}",
                    " ".repeat(row.depth),
                    skeleton.joint(row.joint).name
                )
            })
            .collect()
    }

    #[test]
    fn open_branches_show_every_joint_but_end_sites_in_file_order() {
        let skeleton = two_legs();
        let rows = visible_rows(&skeleton, |_, _| true);
        assert_eq!(
            names(&skeleton, &rows),
            [
                "Hips",
                " LeftUpLeg",
                "  LeftLeg",
                " RightUpLeg",
                "  RightLeg",
                "Prop"
            ]
        );
        let branching: Vec<bool> = rows.iter().map(|row| row.has_children).collect();
        assert_eq!(branching, [true, true, false, true, false, false]);
    }

    #[test]
    fn a_closed_branch_hides_its_descendants_and_only_them() {
        let skeleton = two_legs();
        let rows = visible_rows(&skeleton, |joint, _| joint != JointId(1));
        assert_eq!(
            names(&skeleton, &rows),
            ["Hips", " LeftUpLeg", " RightUpLeg", "  RightLeg", "Prop"]
        );
        let rows = visible_rows(&skeleton, |joint, _| joint != JointId(0));
        assert_eq!(names(&skeleton, &rows), ["Hips", "Prop"]);
    }

    #[test]
    fn a_chain_two_hundred_thousand_deep_shows_its_open_depths_without_recursion() {
        let depth = 200_000;
        let joints: Vec<Joint> = (0..depth)
            .map(|level| {
                joint(
                    &format!("J{level}"),
                    (level > 0).then(|| level as u32 - 1),
                    false,
                )
            })
            .collect();
        let skeleton = Skeleton::new(joints).expect("a valid chain");
        let branches = OpenBranches::default();
        let rows = visible_rows(&skeleton, |joint, depth| branches.is_open(0, joint, depth));
        assert_eq!(rows.len(), DEFAULT_OPEN_DEPTH + 1);
        assert_eq!(rows.last().map(|row| row.depth), Some(DEFAULT_OPEN_DEPTH));
        let all = visible_rows(&skeleton, |_, _| true);
        assert_eq!(all.len(), depth);
        assert_eq!(all[depth - 1].depth, depth - 1);
    }
}

//! Undo, redo, groups, dirty tracking and the journal: every change a command makes is
//! recorded as the change that reverts it, in undo steps, and every call that changes a
//! document is written down in its [`Journal`].

use super::{Change, Document, EditCommand, EditError};
use crate::edit::keys::Falloff;
use crate::edit::templates::{Template, Timing};

/// One call that changed a document, in the order it was made.
#[derive(Clone, Debug, PartialEq)]
pub enum JournalEntry {
    /// [`Document::apply`] that was not refused.
    Apply(EditCommand),
    /// [`Document::begin_group`].
    BeginGroup,
    /// [`Document::end_group`] with a group open.
    EndGroup,
    /// [`Document::undo`] that changed something (or closed an open group).
    Undo,
    /// [`Document::redo`] that changed something (or closed an open group).
    Redo,
    /// [`Document::mark_saved`].
    MarkSaved,
}

/// What a document was made from, besides a clip given to it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DocumentOrigin {
    /// A clip given to [`Document::new`] or [`Document::with_falloff`] (a file, the demo).
    Clip,
    /// [`Document::new_character`] from this template and timing.
    Template {
        /// The skeleton it started from.
        template: Template,
        /// Its frames and frame time.
        timing: Timing,
    },
}

/// How a document started and every change made to it since, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Journal {
    /// What it was made from.
    pub origin: DocumentOrigin,
    /// Its falloff when it was made.
    pub initial_falloff: Falloff,
    /// The changes, first to last.
    pub entries: Vec<JournalEntry>,
}

/// One undo (or redo) step: reverting changes, performed last to first, and the step's
/// number, which it keeps between the undo and redo stacks.
#[derive(Clone, Debug, Default)]
pub(super) struct Step {
    pub(super) number: u64,
    pub(super) changes: Vec<Change>,
}

/// Which way [`Document::undo`] and [`Document::redo`] move through the history.
#[derive(Clone, Copy)]
enum HistoryDirection {
    Back,
    Forward,
}

impl Document {
    /// How the document started and every change since.
    pub fn journal(&self) -> &Journal {
        &self.journal
    }

    /// Makes the call `entry` records, as it was made: replaying a document's journal
    /// entries in order on a document made the same way (same clip, origin and initial
    /// falloff) rebuilds it exactly, undo and redo history included. A refused command is an
    /// error, and means the journal belongs to another document.
    pub fn replay(&mut self, entry: &JournalEntry) -> Result<(), EditError> {
        match entry {
            JournalEntry::Apply(command) => self.apply(command.clone()),
            JournalEntry::BeginGroup => {
                self.begin_group();
                Ok(())
            }
            JournalEntry::EndGroup => {
                self.end_group();
                Ok(())
            }
            JournalEntry::Undo => {
                self.undo();
                Ok(())
            }
            JournalEntry::Redo => {
                self.redo();
                Ok(())
            }
            JournalEntry::MarkSaved => {
                self.mark_saved();
                Ok(())
            }
        }
    }

    /// Records the changes that revert an applied `command` as one undo step (or as part of
    /// the open group), with the command in the journal. Nothing is recorded when nothing
    /// changed; anything else clears the redo steps.
    pub(super) fn record(&mut self, command: EditCommand, reverting: Vec<Change>) {
        if reverting.is_empty() {
            return;
        }
        self.journal.entries.push(JournalEntry::Apply(command));
        self.redo_steps.clear();
        if self.group_depth > 0 {
            for change in reverting {
                // A drag records one copy of what it started from, not one per movement: an
                // earlier snapshot right before this one already reverts it.
                let superseded = match (&change, self.group_changes.last()) {
                    (Change::Base(_), Some(Change::Base(_))) => true,
                    (Change::Offset { joint, .. }, Some(Change::Offset { joint: last, .. })) => {
                        joint == last
                    }
                    (Change::FrameTime { .. }, Some(Change::FrameTime { .. })) => true,
                    _ => false,
                };
                if !superseded {
                    self.group_changes.push(change);
                }
            }
        } else {
            self.push_new_step(reverting);
        }
    }

    /// Puts `changes` on the undo stack as a new step with a number of its own.
    fn push_new_step(&mut self, changes: Vec<Change>) {
        self.last_step_number += 1;
        self.undo_steps.push(Step {
            number: self.last_step_number,
            changes,
        });
    }

    /// The number of the undo step that made the document as it is now (the one
    /// [`Document::undo`] would revert), or `None` before any step or while a group is being
    /// recorded. A redo brings back the number the undo took away, so that what was worked out
    /// for a state (a clean-up's report) can be shown again when redo returns to it; a new
    /// change gets a number never given before.
    pub fn current_step(&self) -> Option<u64> {
        if self.group_changes.is_empty() {
            self.undo_steps.last().map(|step| step.number)
        } else {
            None
        }
    }

    /// Starts a group: everything applied until the matching [`Document::end_group`] is one
    /// undo step (a whole slider drag). Groups nest; the outermost one makes the step.
    pub fn begin_group(&mut self) {
        self.group_depth += 1;
        self.journal.entries.push(JournalEntry::BeginGroup);
    }

    /// Ends the innermost open group; ending the outermost records its changes as one undo
    /// step (none when nothing changed). Without an open group it does nothing.
    pub fn end_group(&mut self) {
        match self.group_depth {
            0 => return,
            1 => self.close_groups(),
            _ => self.group_depth -= 1,
        }
        self.journal.entries.push(JournalEntry::EndGroup);
    }

    /// Whether a group is open.
    pub fn is_grouping(&self) -> bool {
        self.group_depth > 0
    }

    /// Reverts the last undo step, closing any open group first. False when there is none.
    pub fn undo(&mut self) -> bool {
        self.step_through_history(HistoryDirection::Back)
    }

    /// Performs the last undone step again, closing any open group first. False when there is
    /// none.
    pub fn redo(&mut self) -> bool {
        self.step_through_history(HistoryDirection::Forward)
    }

    /// Undo (back) or redo (forward): replays the step on top of one stack and puts its
    /// reverse on the other, journalled either way (an open group closed is a change too).
    fn step_through_history(&mut self, direction: HistoryDirection) -> bool {
        let was_grouping = self.is_grouping();
        self.close_groups();
        let (entry, step) = match direction {
            HistoryDirection::Back => (JournalEntry::Undo, self.undo_steps.pop()),
            HistoryDirection::Forward => (JournalEntry::Redo, self.redo_steps.pop()),
        };
        let Some(step) = step else {
            if was_grouping {
                self.journal.entries.push(entry);
            }
            return false;
        };
        let reverse = self.replay_step(step);
        match direction {
            HistoryDirection::Back => self.redo_steps.push(reverse),
            HistoryDirection::Forward => self.undo_steps.push(reverse),
        }
        self.journal.entries.push(entry);
        true
    }

    /// Whether [`Document::undo`] would change something (an open group counts).
    pub fn can_undo(&self) -> bool {
        !self.undo_steps.is_empty() || !self.group_changes.is_empty()
    }

    /// Whether [`Document::redo`] would change something.
    pub fn can_redo(&self) -> bool {
        !self.redo_steps.is_empty()
    }

    /// Number of steps [`Document::undo`] can revert (an open group is not counted yet).
    pub fn undo_step_count(&self) -> usize {
        self.undo_steps.len()
    }

    /// Number of steps [`Document::redo`] can perform again.
    pub fn redo_step_count(&self) -> usize {
        self.redo_steps.len()
    }

    /// Whether the keys, falloff, names or skeleton differ from the last
    /// [`Document::mark_saved`] (or from the loaded clip before any save). Undoing back to the
    /// saved state is clean again. A skeleton change is compared by which change made it, not
    /// by content: changing an offset back by hand, rather than by undo, still counts as a
    /// change.
    pub fn is_dirty(&self) -> bool {
        self.layer != self.saved || self.clip_version != self.saved_clip_version
    }

    /// Records the current state as saved.
    pub fn mark_saved(&mut self) {
        self.saved = self.layer.clone();
        self.saved_clip_version = self.clip_version;
        self.journal.entries.push(JournalEntry::MarkSaved);
    }

    /// Records the open group, if any, as one undo step and closes every level of it.
    fn close_groups(&mut self) {
        self.group_depth = 0;
        if !self.group_changes.is_empty() {
            let changes = std::mem::take(&mut self.group_changes);
            self.push_new_step(changes);
        }
    }

    /// Performs a step's changes last to first, returning the step that reverts that.
    fn replay_step(&mut self, step: Step) -> Step {
        let mut reverting = Vec::with_capacity(step.changes.len());
        for change in step.changes.into_iter().rev() {
            if let Some(reverse) = self.perform_change(change) {
                reverting.push(reverse);
            }
        }
        Step {
            number: step.number,
            changes: reverting,
        }
    }

    /// Changes recorded in the last undo step (tests check that drags keep few).
    #[cfg(test)]
    pub(crate) fn last_undo_step_len(&self) -> Option<usize> {
        self.undo_steps.last().map(|step| step.changes.len())
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::*;
    use crate::edit::document::{Document, EditCommand};
    use crate::edit::keys::{Falloff, Interpolation};

    #[test]
    fn undo_and_redo_walk_the_history_both_ways() {
        let mut document = Document::new(captured_clip());
        let mut states = vec![snapshot(&document)];
        let commands = [
            set_key(0, 10, 5.0, Interpolation::Smooth),
            set_key(0, 20, 6.0, Interpolation::Linear),
            EditCommand::MoveKey {
                channel: 0,
                from_frame: 20,
                to_frame: 25,
            },
            EditCommand::SetFalloff(Falloff::Hold),
            EditCommand::SetKeyInterpolation {
                channel: 0,
                frame: 10,
                interpolation: Interpolation::Linear,
            },
            EditCommand::RenameJoint {
                joint: SPINE,
                name: "Chest".into(),
            },
            EditCommand::DeleteKey {
                channel: 0,
                frame: 10,
            },
        ];
        for command in commands {
            document.apply(command).expect("valid command");
            states.push(snapshot(&document));
        }
        assert_eq!(document.undo_step_count(), 7);
        for expected in states.iter().rev().skip(1) {
            assert!(document.undo());
            assert_eq!(&snapshot(&document), expected);
        }
        assert!(!document.undo());
        assert!(!document.can_undo());
        assert_eq!(document.redo_step_count(), 7);
        for expected in states.iter().skip(1) {
            assert!(document.redo());
            assert_eq!(&snapshot(&document), expected);
        }
        assert!(!document.redo());
    }

    #[test]
    fn redo_brings_back_the_step_number_undo_took_and_a_new_change_gets_a_new_one() {
        let mut document = Document::new(captured_clip());
        assert_eq!(document.current_step(), None);
        document
            .apply(set_key(0, 10, 5.0, Interpolation::Smooth))
            .expect("valid key");
        let first = document.current_step().expect("a step");
        document
            .apply(set_key(0, 20, 6.0, Interpolation::Smooth))
            .expect("valid key");
        let second = document.current_step().expect("a step");
        assert_ne!(first, second);
        document.undo();
        assert_eq!(document.current_step(), Some(first));
        document.redo();
        assert_eq!(document.current_step(), Some(second), "redo returns to it");
        // Saving changes nothing the step says.
        document.mark_saved();
        assert_eq!(document.current_step(), Some(second));
        // A group being recorded is no step yet, then one of its own.
        document.begin_group();
        document
            .apply(set_key(0, 15, 7.0, Interpolation::Smooth))
            .expect("valid key");
        assert_eq!(document.current_step(), None);
        document.end_group();
        let grouped = document.current_step().expect("the group's step");
        // Undone and replaced by another change: that change's number is new.
        document.undo();
        document
            .apply(set_key(0, 5, 8.0, Interpolation::Smooth))
            .expect("valid key");
        let replaced = document.current_step().expect("a step");
        assert!(![first, second, grouped].contains(&replaced));
        document.undo();
        document.undo();
        document.undo();
        assert_eq!(document.current_step(), None, "back to the start");
    }

    #[test]
    fn a_new_change_after_undo_clears_redo() {
        let mut document = Document::new(captured_clip());
        document
            .apply(set_key(0, 10, 5.0, Interpolation::Smooth))
            .expect("valid key");
        document
            .apply(set_key(0, 20, 5.0, Interpolation::Smooth))
            .expect("valid key");
        assert!(document.undo());
        assert!(document.can_redo());
        // A refused command or one that changes nothing keeps the redo step.
        assert!(
            document
                .apply(set_key(9, 0, 0.0, Interpolation::Smooth))
                .is_err()
        );
        document
            .apply(set_key(0, 10, 5.0, Interpolation::Smooth))
            .expect("the same key");
        assert!(document.can_redo());
        document
            .apply(set_key(1, 10, 5.0, Interpolation::Smooth))
            .expect("valid key");
        assert!(!document.can_redo());
        assert!(!document.redo());
        assert_eq!(document.keyed_frames(), [10]);
    }

    #[test]
    fn a_group_is_one_undo_step() {
        let mut document = Document::new(captured_clip());
        document
            .apply(set_key(4, 0, 1.0, Interpolation::Smooth))
            .expect("valid key");
        let before = snapshot(&document);
        // A slider drag: one key set to many values.
        document.begin_group();
        assert!(document.is_grouping());
        for step in 0..20 {
            document
                .apply(set_key(4, 15, step as f32, Interpolation::Smooth))
                .expect("valid key");
        }
        document
            .apply(EditCommand::SetFalloff(Falloff::Frames(2)))
            .expect("valid");
        assert!(document.can_undo());
        assert!(document.is_dirty());
        document.end_group();
        assert!(!document.is_grouping());
        let after = snapshot(&document);
        assert_eq!(document.undo_step_count(), 2);
        assert!(document.undo());
        assert_eq!(snapshot(&document), before);
        assert!(document.redo());
        assert_eq!(snapshot(&document), after);
        assert_eq!(document.keys(4)[1].value, 19.0);
    }

    #[test]
    fn groups_nest_and_the_outermost_makes_the_step() {
        let mut document = Document::new(captured_clip());
        document.begin_group();
        document
            .apply(set_key(0, 1, 1.0, Interpolation::Smooth))
            .expect("valid key");
        document.begin_group();
        document
            .apply(set_key(0, 2, 1.0, Interpolation::Smooth))
            .expect("valid key");
        document.end_group();
        assert!(document.is_grouping());
        assert_eq!(document.undo_step_count(), 0);
        document.end_group();
        assert_eq!(document.undo_step_count(), 1);
        // An extra end, or a group with no change, records nothing.
        document.end_group();
        document.begin_group();
        document.end_group();
        assert_eq!(document.undo_step_count(), 1);
        assert!(document.undo());
        assert_eq!(document.key_count(), 0);
    }

    #[test]
    fn undo_during_a_group_closes_it_first() {
        let mut document = Document::new(captured_clip());
        document
            .apply(set_key(0, 1, 1.0, Interpolation::Smooth))
            .expect("valid key");
        document.begin_group();
        document
            .apply(set_key(0, 2, 1.0, Interpolation::Smooth))
            .expect("valid key");
        document
            .apply(set_key(0, 3, 1.0, Interpolation::Smooth))
            .expect("valid key");
        assert!(document.undo());
        assert!(!document.is_grouping());
        assert_eq!(document.keyed_frames(), [1]);
        // The group's end after that has nothing left to close.
        document.end_group();
        assert_eq!(document.undo_step_count(), 1);
        assert!(document.redo());
        assert_eq!(document.keyed_frames(), [1, 2, 3]);
    }

    #[test]
    fn dirty_follows_the_saved_state_through_undo_and_redo() {
        let mut document = Document::new(captured_clip());
        assert!(!document.is_dirty());
        document
            .apply(set_key(0, 1, 1.0, Interpolation::Smooth))
            .expect("valid key");
        assert!(document.is_dirty());
        document.mark_saved();
        assert!(!document.is_dirty());
        document
            .apply(EditCommand::SetFalloff(Falloff::Hold))
            .expect("valid falloff");
        assert!(document.is_dirty());
        assert!(document.undo());
        assert!(!document.is_dirty());
        assert!(document.undo());
        assert!(document.is_dirty());
        assert!(document.redo());
        assert!(!document.is_dirty());
        assert!(document.redo());
        assert!(document.is_dirty());
        // Undoing and making the same change by hand is the same state.
        assert!(document.undo());
        document
            .apply(EditCommand::SetFalloff(Falloff::Hold))
            .expect("valid falloff");
        document
            .apply(EditCommand::SetFalloff(Falloff::default()))
            .expect("valid falloff");
        assert!(!document.is_dirty());
    }

    #[test]
    fn commands_that_change_nothing_record_no_step() {
        let mut document = Document::new(captured_clip());
        document
            .apply(EditCommand::SetFalloff(Falloff::default()))
            .expect("valid falloff");
        document
            .apply(EditCommand::Batch(vec![]))
            .expect("empty batch");
        document
            .apply(EditCommand::RenameJoint {
                joint: SPINE,
                name: "Spine".into(),
            })
            .expect("its own name");
        assert_eq!(document.undo_step_count(), 0);
        document
            .apply(set_key(0, 1, -0.0, Interpolation::Smooth))
            .expect("valid key");
        // 0.0 is a different value from -0.0 (it is written differently).
        document
            .apply(set_key(0, 1, 0.0, Interpolation::Smooth))
            .expect("valid key");
        document
            .apply(set_key(0, 1, 0.0, Interpolation::Smooth))
            .expect("valid key");
        assert_eq!(document.undo_step_count(), 2);
    }
}

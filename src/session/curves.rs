//! A character's curves in the session: filtering them (one undo step), previewing a filter
//! on a copy of the document before applying it, simplifying them to keys, and finding the
//! joints with Euler flips and jitter. Each works through the document, as the command line
//! does.
#![forbid(unsafe_code)]

use std::ops::Range;

use crate::edit::filters::{FilterReport, FilterSettings, filter_document};
use crate::edit::simplify::{SimplifyReport, SimplifyTolerance, simplify_document};
use crate::edit::{ChannelChoice, Document};
use crate::motion::JointId;
use crate::motion::analysis::{ClipAnalysis, analyze};
use crate::motion::clip::Clip;
use crate::session::Session;

/// What is asked of a character's curves.
#[derive(Clone, Debug, PartialEq)]
pub enum CurvesCommand {
    /// Filter the channels of `joints` (every joint when empty) over `frames` (the
    /// character's, end exclusive), as one undo step.
    Filter {
        /// Character index.
        character: usize,
        /// The joints whose channels are filtered.
        joints: Vec<JointId>,
        /// The frames.
        frames: Range<usize>,
        /// Which filters.
        settings: FilterSettings,
    },
    /// Work out what that filter would make, on a copy of the document, to show before it
    /// is applied.
    PreviewFilter {
        /// Character index.
        character: usize,
        /// The joints whose channels are filtered.
        joints: Vec<JointId>,
        /// The frames.
        frames: Range<usize>,
        /// Which filters.
        settings: FilterSettings,
    },
    /// Forget the preview.
    ClearPreview,
    /// Turn the `channels` of `joints` (every joint when empty) over `frames` into curve keys
    /// within `tolerance`, as one undo step.
    Simplify {
        /// Character index.
        character: usize,
        /// The joints whose channels are simplified.
        joints: Vec<JointId>,
        /// The frames.
        frames: Range<usize>,
        /// The kinds of channel simplified.
        channels: ChannelChoice,
        /// How close the keys must stay.
        tolerance: SimplifyTolerance,
    },
    /// Count each joint's Euler flips and measure its jitter, on the document as it is.
    Analyze(usize),
}

impl From<CurvesCommand> for crate::session::Command {
    fn from(command: CurvesCommand) -> crate::session::Command {
        crate::session::Command::Curves(command)
    }
}

/// A filter worked out on a copy of a character's document, not applied.
#[derive(Clone, Debug)]
pub struct CurvePreview {
    /// Character index.
    pub character: usize,
    /// A number of its own, new for every preview.
    pub serial: u64,
    /// The document with the filter applied.
    pub document: Document,
    /// What the filter did there.
    pub report: FilterReport,
    /// The document's id and journal length it was worked out from: when they differ from
    /// the character's, the preview is out of date.
    source: (u64, usize),
}

/// A character's flips and jitter, and the document state they were measured on.
#[derive(Clone, Debug)]
pub struct CurveAnalysis {
    /// Character index.
    pub character: usize,
    /// The figures.
    pub analysis: ClipAnalysis,
    source: (u64, usize),
}

/// What the last curve command on a character made.
#[derive(Clone, Debug, PartialEq)]
pub enum CurvesReport {
    /// A filter was applied.
    Filtered(FilterReport),
    /// Channels were simplified to keys.
    Simplified(SimplifyReport),
    /// The command was refused.
    Refused(String),
}

/// The session's curve state: the preview, the analysis and the last report.
#[derive(Clone, Debug, Default)]
pub struct CurvesState {
    preview: Option<CurvePreview>,
    analysis: Option<CurveAnalysis>,
    report: Option<(usize, CurvesReport)>,
    last_serial: u64,
}

/// The document's id and how many changes it has had (undo and redo included).
fn source_of(document: &Document) -> (u64, usize) {
    (document.id(), document.journal().entries.len())
}

/// The document as it is, keys applied, as a clip (the captured clip itself without keys).
pub(crate) fn shown_clip(document: &Document) -> std::borrow::Cow<'_, Clip> {
    if document.key_count() == 0 {
        std::borrow::Cow::Borrowed(document.captured())
    } else {
        std::borrow::Cow::Owned(Clip {
            skeleton: document.renamed_skeleton(),
            motion: document.keyed_motion(),
        })
    }
}

impl Session {
    pub(super) fn apply_curves(&mut self, command: CurvesCommand) {
        match command {
            CurvesCommand::Filter {
                character,
                joints,
                frames,
                settings,
            } => {
                let result = self.change_document(character, |document| {
                    filter_document(document, &joints, frames, &settings)
                });
                if let Some(result) = result {
                    self.curves.preview = None;
                    self.curves.report = Some((
                        character,
                        match result {
                            Ok(report) => CurvesReport::Filtered(report),
                            Err(error) => CurvesReport::Refused(error.to_string()),
                        },
                    ));
                }
            }
            CurvesCommand::PreviewFilter {
                character,
                joints,
                frames,
                settings,
            } => {
                let Some(state) = self.characters.get(character) else {
                    return;
                };
                let mut document = state.document.clone();
                let source = source_of(&document);
                match filter_document(&mut document, &joints, frames, &settings) {
                    Ok(report) => {
                        self.curves.last_serial += 1;
                        self.curves.preview = Some(CurvePreview {
                            character,
                            serial: self.curves.last_serial,
                            document,
                            report,
                            source,
                        });
                    }
                    Err(error) => {
                        self.curves.preview = None;
                        self.curves.report =
                            Some((character, CurvesReport::Refused(error.to_string())));
                    }
                }
            }
            CurvesCommand::ClearPreview => self.curves.preview = None,
            CurvesCommand::Simplify {
                character,
                joints,
                frames,
                channels,
                tolerance,
            } => {
                let result = self.change_document(character, |document| {
                    simplify_document(document, &joints, frames, channels, tolerance)
                });
                if let Some(result) = result {
                    self.curves.preview = None;
                    self.curves.report = Some((
                        character,
                        match result {
                            Ok(report) => CurvesReport::Simplified(report),
                            Err(error) => CurvesReport::Refused(error.to_string()),
                        },
                    ));
                }
            }
            CurvesCommand::Analyze(character) => {
                let Some(state) = self.characters.get(character) else {
                    return;
                };
                let analysis = analyze(&shown_clip(&state.document), state.up);
                self.curves.analysis = Some(CurveAnalysis {
                    character,
                    analysis,
                    source: source_of(&state.document),
                });
            }
        }
    }

    /// The filter preview of `character`, while its document is as it was when the preview
    /// was worked out.
    pub fn curve_preview(&self, character: usize) -> Option<&CurvePreview> {
        let preview = self.curves.preview.as_ref()?;
        let document = &self.characters.get(character)?.document;
        (preview.character == character && preview.source == source_of(document)).then_some(preview)
    }

    /// The flips and jitter last measured on `character`, and whether its document has
    /// changed since.
    pub fn curve_analysis(&self, character: usize) -> Option<(&ClipAnalysis, bool)> {
        let analysis = self.curves.analysis.as_ref()?;
        let document = &self.characters.get(character)?.document;
        (analysis.character == character)
            .then(|| (&analysis.analysis, analysis.source != source_of(document)))
    }

    /// What the last filter or simplification of `character` made.
    pub fn curves_report(&self, character: usize) -> Option<&CurvesReport> {
        self.curves
            .report
            .as_ref()
            .filter(|(owner, _)| *owner == character)
            .map(|(_, report)| report)
    }

    /// Forgets the curve state of a character leaving the stage (indices after it move down
    /// one).
    pub(super) fn forget_curves_of(&mut self, removed: usize) {
        let curves = &mut self.curves;
        let keep = |character: &mut usize| match (*character).cmp(&removed) {
            std::cmp::Ordering::Less => true,
            std::cmp::Ordering::Equal => false,
            std::cmp::Ordering::Greater => {
                *character -= 1;
                true
            }
        };
        if let Some(preview) = &mut curves.preview
            && !keep(&mut preview.character)
        {
            curves.preview = None;
        }
        if let Some(analysis) = &mut curves.analysis
            && !keep(&mut analysis.character)
        {
            curves.analysis = None;
        }
        if let Some((character, _)) = &mut curves.report
            && !keep(character)
        {
            curves.report = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::demo_clip;
    use crate::edit::filters::Smoothing;
    use crate::session::{EditingCommand, NewCharacter};

    fn session() -> Session {
        Session::new(vec![NewCharacter::without_file("demo", demo_clip())], 1.5)
    }

    fn smoothing() -> FilterSettings {
        FilterSettings {
            euler: true,
            smoothing: Some(Smoothing::Gaussian { sigma_frames: 3.0 }),
            ..Default::default()
        }
    }

    #[test]
    fn a_preview_changes_nothing_until_applied_and_goes_out_of_date_with_an_edit() {
        let mut session = session();
        let frames = 0..session.characters()[0].document.frame_count();
        session.apply(CurvesCommand::PreviewFilter {
            character: 0,
            joints: Vec::new(),
            frames: frames.clone(),
            settings: smoothing(),
        });
        let preview = session.curve_preview(0).expect("a preview");
        assert!(preview.report.channels > 0);
        assert!(preview.document.key_count() > 0);
        assert_eq!(session.characters()[0].document.key_count(), 0);
        // Applying it makes the same keys, in one undo step, and the preview goes.
        session.apply(CurvesCommand::Filter {
            character: 0,
            joints: Vec::new(),
            frames: frames.clone(),
            settings: smoothing(),
        });
        let document = &session.characters()[0].document;
        assert!(document.key_count() > 0);
        assert_eq!(document.undo_step_count(), 1);
        assert!(session.curve_preview(0).is_none());
        assert!(matches!(
            session.curves_report(0),
            Some(CurvesReport::Filtered(report)) if report.channels > 0
        ));
        // A preview made, then an undo: out of date.
        session.apply(CurvesCommand::PreviewFilter {
            character: 0,
            joints: Vec::new(),
            frames,
            settings: smoothing(),
        });
        assert!(session.curve_preview(0).is_some());
        session.apply(EditingCommand::Undo);
        assert!(session.curve_preview(0).is_none());
        assert_eq!(session.characters()[0].document.key_count(), 0);
    }

    #[test]
    fn analysis_lists_every_joint_and_knows_when_it_is_out_of_date() {
        let mut session = session();
        session.apply(CurvesCommand::Analyze(0));
        let (analysis, stale) = session.curve_analysis(0).expect("measured");
        assert!(!stale);
        let joints = session.characters()[0].document.skeleton().joints().len();
        assert!(analysis.joints.len() <= joints && !analysis.joints.is_empty());
        session.apply(CurvesCommand::Simplify {
            character: 0,
            joints: Vec::new(),
            frames: 0..60,
            channels: ChannelChoice::ALL,
            tolerance: SimplifyTolerance {
                degrees: 1.0,
                units: 0.1,
            },
        });
        assert!(matches!(
            session.curves_report(0),
            Some(CurvesReport::Simplified(report)) if report.keys_made > 0
        ));
        assert!(
            session.curve_analysis(0).expect("kept").1,
            "not marked out of date"
        );
        session.forget_curves_of(0);
        assert!(session.curve_analysis(0).is_none() && session.curves_report(0).is_none());
    }
}

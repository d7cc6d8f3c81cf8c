//! The Edit panel's Curves section: which joints and frames, the filters (Euler filter,
//! Butterworth or Gaussian smoothing) with a preview drawn in the graph editor before they are
//! applied, simplifying the curves to keys with a tolerance, and the joints with the most
//! Euler flips and jitter.

use egui::Ui;

use crate::edit::ChannelChoice;
use crate::edit::filters::{
    ButterworthOrder, DEFAULT_CUTOFF_HZ, FilterSettings, MAX_GAUSSIAN_SIGMA_FRAMES, Smoothing,
    clamped_cutoff_hz,
};
use crate::edit::simplify::{
    DEFAULT_TOLERANCE_DEGREES, DEFAULT_TOLERANCE_HEIGHT_SHARE, SimplifyTolerance,
};
use crate::motion::{Channel, JointId};
use crate::session::{Command, CurvesCommand, CurvesReport, SelectionCommand, Session};
use crate::viewer::graph_editor::{ShownJoints, shown_joints};

/// How the channel choice reads in its menu.
fn channels_label(choice: ChannelChoice) -> String {
    match choice {
        ChannelChoice::ALL => "all channels".to_owned(),
        other => other.describe(),
    }
}

/// How many of the worst joints the analysis lists.
const WORST_LISTED: usize = 8;

/// Which smoothing the section has chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum SmoothingChoice {
    #[default]
    None,
    Butterworth,
    Gaussian,
}

/// The section's choices, kept by the interface until a button is pressed.
#[derive(Clone, Debug, PartialEq)]
struct CurveChoices {
    joints: ShownJoints,
    channels: ChannelChoice,
    euler: bool,
    smoothing: SmoothingChoice,
    cutoff_hz: f64,
    order: ButterworthOrder,
    sigma_frames: f64,
    preview: bool,
    tolerance_degrees: f32,
    /// `None` until set: a share of the character's height.
    tolerance_units: Option<f32>,
    /// What the preview shown was asked for.
    previewed: Option<PreviewAsked>,
}

/// What a preview was asked for with: the filter, the joints, the frames, and the document's
/// id and change count then.
type PreviewAsked = (
    FilterSettings,
    Vec<JointId>,
    std::ops::Range<usize>,
    (u64, usize),
);

impl Default for CurveChoices {
    fn default() -> CurveChoices {
        CurveChoices {
            joints: ShownJoints::All,
            channels: ChannelChoice::ALL,
            euler: true,
            smoothing: SmoothingChoice::None,
            cutoff_hz: DEFAULT_CUTOFF_HZ,
            order: ButterworthOrder::Two,
            sigma_frames: 2.0,
            preview: false,
            tolerance_degrees: DEFAULT_TOLERANCE_DEGREES,
            tolerance_units: None,
            previewed: None,
        }
    }
}

impl CurveChoices {
    fn settings(&self) -> FilterSettings {
        FilterSettings {
            euler: self.euler,
            smoothing: match self.smoothing {
                SmoothingChoice::None => None,
                SmoothingChoice::Butterworth => Some(Smoothing::Butterworth {
                    cutoff_hz: self.cutoff_hz,
                    order: self.order,
                }),
                SmoothingChoice::Gaussian => Some(Smoothing::Gaussian {
                    sigma_frames: self.sigma_frames,
                }),
            },
            channels: self.channels,
        }
    }
}

/// Draws the Curves section for `character`, with `selected` its selected joint.
pub fn show(
    ui: &mut Ui,
    session: &Session,
    character: usize,
    selected: Option<JointId>,
    commands: &mut Vec<Command>,
) {
    // Each character's own choices (a tolerance in its units).
    let document_id = session.characters()[character].document.id();
    let id = ui.make_persistent_id(("curve choices", document_id));
    let mut choices: CurveChoices = ui.data(|data| data.get_temp(id)).unwrap_or_default();
    egui::CollapsingHeader::new("Curves: filters, keys, flips and jitter")
        .id_salt("curves section")
        .default_open(false)
        .show(ui, |ui| {
            section_ui(ui, session, character, selected, &mut choices, commands);
        });
    ui.data_mut(|data| data.insert_temp(id, choices));
}

fn section_ui(
    ui: &mut Ui,
    session: &Session,
    character: usize,
    selected: Option<JointId>,
    choices: &mut CurveChoices,
    commands: &mut Vec<Command>,
) {
    let state = &session.characters()[character];
    let document = &state.document;
    let frame_count = document.frame_count();
    let frames = session
        .playback_range_of(character)
        .unwrap_or(0..frame_count);
    ui.horizontal_wrapped(|ui| {
        ui.label("Joints");
        egui::ComboBox::from_id_salt("curve joints")
            .selected_text(choices.joints.label())
            .show_ui(ui, |ui| {
                for choice in [ShownJoints::Selected, ShownJoints::Branch, ShownJoints::All] {
                    ui.selectable_value(&mut choices.joints, choice, choice.label());
                }
            });
        egui::ComboBox::from_id_salt("curve channels")
            .selected_text(channels_label(choices.channels))
            .show_ui(ui, |ui| {
                let groups = [
                    ChannelChoice::ALL,
                    ChannelChoice::ROTATIONS,
                    ChannelChoice::POSITIONS,
                ];
                let single = Channel::ALL
                    .into_iter()
                    .map(|channel| ChannelChoice::NONE.with(channel, true));
                for choice in groups.into_iter().chain(single) {
                    ui.selectable_value(&mut choices.channels, choice, channels_label(choice));
                }
            })
            .response
            .on_hover_text("The kinds of channel the filter and the simplification reach");
        let span = if frames.len() == frame_count {
            format!("all {frame_count} frames")
        } else {
            format!(
                "frames {}–{} (the playback range)",
                frames.start,
                frames.end.saturating_sub(1)
            )
        };
        ui.weak(span);
    });
    let joints = match choices.joints {
        ShownJoints::All => Some(Vec::new()),
        other => selected.map(|joint| shown_joints(document.skeleton(), other, Some(joint))),
    };
    let Some(joints) = joints else {
        ui.weak("Select a joint, or choose all joints.");
        return;
    };
    filter_ui(
        ui,
        session,
        character,
        &joints,
        frames.clone(),
        choices,
        commands,
    );
    ui.separator();
    simplify_ui(ui, session, character, &joints, frames, choices, commands);
    if let Some(report) = session.curves_report(character) {
        let text = match report {
            CurvesReport::Filtered(report) => format!(
                "Filtered {} channels over frames {}–{}: {} jumps over 180° before, {} after.",
                report.channels,
                report.frames.start,
                report.frames.end.saturating_sub(1),
                report.jumps_before,
                report.jumps_after
            ),
            CurvesReport::Simplified(report) => {
                let height = state.height.max(f32::MIN_POSITIVE);
                format!(
                    "Simplified {} channels over frames {}–{}: {} keys from {} keyed frames; \
                     largest difference {:.3}° and {:.4} units; joints moved at most {:.4} \
                     units ({:.3}% of the height).",
                    report.channels,
                    report.frames.start,
                    report.frames.end.saturating_sub(1),
                    report.keys_made,
                    report.keys_before,
                    report.largest_rotation_error_degrees,
                    report.largest_position_error,
                    report.largest_joint_movement,
                    100.0 * report.largest_joint_movement / height,
                )
            }
            CurvesReport::Refused(error) => error.clone(),
        };
        ui.add(egui::Label::new(egui::RichText::new(text).small()).wrap());
    }
    ui.separator();
    analysis_ui(ui, session, character, commands);
}

fn filter_ui(
    ui: &mut Ui,
    session: &Session,
    character: usize,
    joints: &[JointId],
    frames: std::ops::Range<usize>,
    choices: &mut CurveChoices,
    commands: &mut Vec<Command>,
) {
    let document = &session.characters()[character].document;
    let rate_hz = 1.0 / document.captured().motion.frame_time_secs();
    ui.strong("Filter");
    ui.checkbox(&mut choices.euler, "Euler filter")
        .on_hover_text(
            "Remove jumps of more than 180° in rotations by choosing equivalent angles; every \
             pose stays as it is",
        );
    ui.horizontal_wrapped(|ui| {
        ui.label("Smoothing");
        ui.radio_value(&mut choices.smoothing, SmoothingChoice::None, "none");
        ui.radio_value(
            &mut choices.smoothing,
            SmoothingChoice::Butterworth,
            "Butterworth",
        )
        .on_hover_text("Zero-phase low-pass: forward and backward, ends padded");
        ui.radio_value(
            &mut choices.smoothing,
            SmoothingChoice::Gaussian,
            "Gaussian",
        );
    });
    match choices.smoothing {
        SmoothingChoice::None => {}
        SmoothingChoice::Butterworth => {
            ui.horizontal_wrapped(|ui| {
                ui.label("cutoff");
                ui.add(
                    egui::DragValue::new(&mut choices.cutoff_hz)
                        .range(0.1..=200.0)
                        .speed(0.1)
                        .suffix(" Hz"),
                );
                ui.label("order");
                ui.radio_value(&mut choices.order, ButterworthOrder::Two, "2");
                ui.radio_value(&mut choices.order, ButterworthOrder::Four, "4");
                let used = clamped_cutoff_hz(choices.cutoff_hz, rate_hz);
                if (used - choices.cutoff_hz).abs() > 1e-9 {
                    ui.weak(format!("({used:.1} Hz at {rate_hz:.0} fps)"));
                }
            });
        }
        SmoothingChoice::Gaussian => {
            ui.horizontal_wrapped(|ui| {
                ui.label("sigma");
                ui.add(
                    egui::DragValue::new(&mut choices.sigma_frames)
                        .range(0.1..=MAX_GAUSSIAN_SIGMA_FRAMES)
                        .speed(0.05)
                        .suffix(" frames"),
                );
            });
        }
    }
    let settings = choices.settings();
    let nothing_chosen = !settings.euler && settings.smoothing.is_none();
    let source = (document.id(), document.journal().entries.len());
    let wanted = (settings, joints.to_vec(), frames.clone(), source);
    ui.horizontal_wrapped(|ui| {
        let preview = ui
            .add_enabled(
                !nothing_chosen,
                egui::Button::new("Preview").selected(choices.preview),
            )
            .on_hover_text("Show the filtered curves in the graph editor (white), unapplied");
        if preview.clicked() {
            choices.preview = !choices.preview;
        }
        if ui
            .add_enabled(!nothing_chosen, egui::Button::new("Apply filter"))
            .on_hover_text("Filter the curves: one undo step")
            .clicked()
        {
            commands.push(
                CurvesCommand::Filter {
                    character,
                    joints: joints.to_vec(),
                    frames: frames.clone(),
                    settings,
                }
                .into(),
            );
            choices.preview = false;
            choices.previewed = None;
        }
    });
    if choices.preview && !nothing_chosen {
        // While a drag edits the document, the preview waits for it to end.
        if choices.previewed.as_ref() != Some(&wanted) && !document.is_grouping() {
            commands.push(
                CurvesCommand::PreviewFilter {
                    character,
                    joints: joints.to_vec(),
                    frames,
                    settings,
                }
                .into(),
            );
            choices.previewed = Some(wanted);
        } else if let Some(preview) = session.curve_preview(character) {
            ui.add(
                egui::Label::new(
                    egui::RichText::new(format!(
                        "Preview (white in the graph editor): {} channels change; {} jumps \
                         over 180° before, {} after.",
                        preview.report.channels,
                        preview.report.jumps_before,
                        preview.report.jumps_after
                    ))
                    .small(),
                )
                .wrap(),
            );
        }
    } else if choices.previewed.take().is_some() {
        commands.push(CurvesCommand::ClearPreview.into());
    }
}

fn simplify_ui(
    ui: &mut Ui,
    session: &Session,
    character: usize,
    joints: &[JointId],
    frames: std::ops::Range<usize>,
    choices: &mut CurveChoices,
    commands: &mut Vec<Command>,
) {
    let height = session.characters()[character].height;
    let units = choices
        .tolerance_units
        .get_or_insert(height * DEFAULT_TOLERANCE_HEIGHT_SHARE);
    ui.strong("Simplify to keys");
    ui.horizontal_wrapped(|ui| {
        ui.label("within");
        ui.add(
            egui::DragValue::new(&mut choices.tolerance_degrees)
                .range(0.001..=45.0)
                .speed(0.01)
                .suffix("°"),
        );
        ui.label("and");
        ui.add(
            egui::DragValue::new(units)
                .range(0.0..=f32::MAX)
                .speed(f64::from(height.max(1e-3)) * 1e-4)
                .max_decimals(4)
                .suffix(" units"),
        );
    });
    if ui
        .button("Simplify to keys")
        .on_hover_text(
            "Turn the curves over the frames into the fewest curve keys within the tolerance, \
             to edit the move through them (one undo step brings the dense curves back)",
        )
        .clicked()
    {
        commands.push(
            CurvesCommand::Simplify {
                character,
                joints: joints.to_vec(),
                frames,
                channels: choices.channels,
                tolerance: SimplifyTolerance {
                    degrees: choices.tolerance_degrees,
                    units: *units,
                },
            }
            .into(),
        );
    }
}

fn analysis_ui(ui: &mut Ui, session: &Session, character: usize, commands: &mut Vec<Command>) {
    ui.horizontal_wrapped(|ui| {
        ui.strong("Flips and jitter");
        let stale = session
            .curve_analysis(character)
            .is_some_and(|(_, stale)| stale);
        let label = if session.curve_analysis(character).is_some() {
            "Measure again"
        } else {
            "Find flips and jitter"
        };
        if ui
            .button(label)
            .on_hover_text(
                "Per joint: frames where a rotation jumps more than 180°, and the jitter (mean \
                 squared second difference of its world position over the height squared)",
            )
            .clicked()
        {
            commands.push(CurvesCommand::Analyze(character).into());
        }
        if stale {
            ui.weak("(edited since)");
        }
    });
    let Some((analysis, _)) = session.curve_analysis(character) else {
        return;
    };
    let document = &session.characters()[character].document;
    egui::Grid::new("worst joints")
        .striped(true)
        .num_columns(3)
        .show(ui, |ui| {
            ui.weak("joint");
            ui.weak("flips");
            ui.weak("jitter");
            ui.end_row();
            for joint in analysis.worst(WORST_LISTED) {
                let name = document.joint_name(joint.joint).unwrap_or("?");
                if ui
                    .link(name)
                    .on_hover_text("Select it (its curves show in the graph editor)")
                    .clicked()
                {
                    commands
                        .push(SelectionCommand::SelectJoint(Some((character, joint.joint))).into());
                }
                ui.label(joint.flips.to_string());
                ui.label(format!("{:.2e}", joint.jitter));
                ui.end_row();
            }
        });
}

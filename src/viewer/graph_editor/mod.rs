//! The graph editor: a panel under the view with the edited character's channels over time,
//! the captured curve and the edited one in their axis colours, rotations (degrees) and
//! positions (file units) in lanes of their own or every curve on a normalised scale, the
//! current frame as a line and keys as points. Keys are clicked or box-selected, dragged in
//! time (to whole frames) and value, deleted, given an interpolation, or inserted with a
//! double click; each action is a document command and one undo step. Wheel, drag and the
//! Frame buttons pan and zoom, and the timeline shows the frames in view.
//!
//! Curves are drawn from per-column min/max envelopes ([`envelope`]): a curve is read from the
//! document again only when its [`Document::curve_revision`] changes, and its columns only
//! when the view moves, so a 65 000-frame capture draws every channel at display rate.

pub mod envelope;
mod paint;

use std::collections::{BTreeSet, HashMap};

use egui::{Color32, Pos2, Rect, Sense, Ui, pos2, vec2};
use rayon::prelude::*;

use crate::edit::document::Document;
use crate::edit::{EditCommand, Interpolation};
use crate::motion::{Channel, JointId};
use crate::session::{Command, EditingCommand, PlaybackCommand, Session};
use envelope::{CachedColumns, CurveEnvelope};

/// The panel's height at first, in points.
pub const DEFAULT_HEIGHT: f32 = 240.0;
/// Width of the value labels at the plot's left, in points.
const GUTTER_WIDTH: f32 = 52.0;
/// Height of the frame ruler at the plot's top, in points.
const RULER_HEIGHT: f32 = 16.0;
/// How near a key the pointer must be to take it, in points.
const KEY_REACH: f32 = 6.0;
/// How near a curve a double click must be to put a key on it, in points.
const CURVE_REACH: f32 = 8.0;
/// Keys are drawn only where they are at least this far apart on average, in points.
const MIN_KEY_SPACING: f32 = 3.0;
/// Most keys drawn at once; past it the curves show without their keys until zoomed in.
const MAX_DRAWN_KEYS: usize = 6_000;
/// The fewest frames the view spans.
const MIN_FRAMES_ACROSS: f64 = 4.0;
/// How far inside the view's edge a playhead the view pans to lands, as a share of the
/// frames across.
const FOLLOW_MARGIN_SHARE: f64 = 0.05;

/// Whose channels the graph shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ShownJoints {
    /// The selected joint's.
    #[default]
    Selected,
    /// The selected joint's and every joint's below it.
    Branch,
    /// Every joint's.
    All,
}

impl ShownJoints {
    /// What menus call it.
    pub fn label(self) -> &'static str {
        match self {
            ShownJoints::Selected => "Selected joint",
            ShownJoints::Branch => "Selected and below",
            ShownJoints::All => "All joints",
        }
    }
}

/// How values map to height.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ValueScale {
    /// Rotations (degrees) and positions (file units) each in a lane of their own.
    #[default]
    Separate,
    /// Every curve stretched to its own lowest and highest value, in one lane.
    Normalised,
}

/// A key of the edited character: its channel and frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct KeyRef {
    /// Channel column.
    pub channel: usize,
    /// The character's frame.
    pub frame: usize,
}

/// One curve drawn: a channel and how it maps into its lane.
#[derive(Clone, Copy, Debug)]
struct Curve {
    channel: usize,
    kind: Channel,
    /// 0: rotations (or every curve when normalised), 1: positions.
    lane: usize,
    /// Lane units per channel unit, and the lane unit of value 0 (normalised curves).
    scale: f64,
    offset: f64,
    color: Color32,
}

impl Curve {
    fn lane_value(&self, value: f64) -> f64 {
        value * self.scale + self.offset
    }
}

/// The frames across the plot, in the character's frames.
#[derive(Clone, Copy, Debug, PartialEq)]
struct TimeView {
    first_frame: f64,
    frames_across: f64,
}

impl TimeView {
    /// Whether `frame` is in view.
    fn shows(&self, frame: f64) -> bool {
        (self.first_frame..=self.first_frame + self.frames_across).contains(&frame)
    }
}

/// The view `time` after the playhead moved from `before` (its frame, and whether it was in
/// view) to `frame`, of a clip of `frame_count` frames. A jump out of view (Home or End, a
/// click on the timeline, a step; any move back while playing, as a loop) and playing on
/// past the view's edge pan the view to show the frame, just inside the edge it crossed (or
/// within the clip, when the view is narrower than it). A playhead that did not move, or
/// plays on outside a view the user panned away from it, leaves the view where it is.
fn followed(
    time: TimeView,
    before: Option<(f64, bool)>,
    frame: f64,
    playing: bool,
    frame_count: usize,
) -> TimeView {
    let Some((before_frame, was_in_view)) = before else {
        return time;
    };
    if frame == before_frame || time.shows(frame) || !frame.is_finite() {
        return time;
    }
    let jumped = !playing || frame < before_frame;
    if !jumped && !was_in_view {
        return time;
    }
    let across = time.frames_across;
    let margin = FOLLOW_MARGIN_SHARE * across;
    let mut first_frame = if frame > time.first_frame {
        frame - margin
    } else {
        frame - across + margin
    };
    let last = frame_count.saturating_sub(1) as f64;
    if across < last {
        first_frame = first_frame.clamp(-margin, last - across + margin);
    }
    TimeView {
        first_frame,
        ..time
    }
}

/// A lane's values from bottom to top, in lane units.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LaneView {
    low: f64,
    high: f64,
}

/// A lane on screen.
#[derive(Clone, Copy, Debug)]
struct Lane {
    rect: Rect,
    view: LaneView,
}

impl Lane {
    fn y_of(&self, lane_value: f64) -> f32 {
        let t = (lane_value - self.view.low) / (self.view.high - self.view.low);
        self.rect.bottom() - (t as f32) * self.rect.height()
    }

    fn lane_value_of(&self, y: f32) -> f64 {
        let t = f64::from((self.rect.bottom() - y) / self.rect.height());
        self.view.low + t * (self.view.high - self.view.low)
    }

    /// Lane units per point of height.
    fn units_per_point(&self) -> f64 {
        (self.view.high - self.view.low) / f64::from(self.rect.height().max(1.0))
    }
}

/// A key drag going on: the keys as they were when it began, and how far they have moved.
#[derive(Clone, Debug)]
struct KeyDrag {
    character: usize,
    origin: Pos2,
    keys: Vec<DraggedKey>,
    frame_shift: i64,
    /// In lane units of the lane the drag began in (points times its scale).
    value_shift: f64,
    lane_units_per_point: f64,
}

#[derive(Clone, Copy, Debug)]
struct DraggedKey {
    channel: usize,
    frame: usize,
    value: f32,
    interpolation: Interpolation,
    /// Channel units per lane unit.
    units_per_lane_unit: f64,
}

/// What a drag on the plot does.
#[derive(Clone, Debug)]
enum Drag {
    Keys(KeyDrag),
    Box { origin: Pos2 },
    Pan { last: Pos2, lane: usize },
    Scrub,
}

/// A curve's samples read from the document and their columns in view.
#[derive(Debug, Default)]
struct CachedCurve {
    captured: CurveEnvelope,
    captured_columns: CachedColumns,
    /// The edited curve, when the channel has keys, and the revision it was read at.
    edited: Option<(u64, CurveEnvelope)>,
    edited_columns: CachedColumns,
}

impl CachedCurve {
    /// The curve with the edits (the captured one when there are none).
    fn shown(&self) -> &CurveEnvelope {
        self.edited
            .as_ref()
            .map_or(&self.captured, |(_, envelope)| envelope)
    }
}

/// Every curve read from one document, by channel.
#[derive(Debug, Default)]
pub struct CurveCache {
    /// The document's id and structure revision the curves were read from.
    source: Option<(u64, u64)>,
    curves: HashMap<usize, CachedCurve>,
}

impl CurveCache {
    /// Reads again what changed of `channels` in `document` (every curve when it is another
    /// document or its skeleton changed), on all cores: the captured curves unless
    /// `edited_only`, and the edited ones of channels with keys. Returns how many curves were
    /// read.
    pub fn refresh(&mut self, document: &Document, channels: &[usize], edited_only: bool) -> usize {
        let source = (document.id(), document.motion_revision());
        if self.source != Some(source) {
            self.curves.clear();
            self.source = Some(source);
        }
        let missing: Vec<usize> = channels
            .iter()
            .copied()
            .filter(|channel| !self.curves.contains_key(channel))
            .collect();
        let read: Vec<(usize, CachedCurve)> = missing
            .par_iter()
            .map(|&channel| {
                let mut values = Vec::new();
                if !edited_only {
                    document.channel_values(channel, false, &mut values);
                }
                let curve = CachedCurve {
                    captured: CurveEnvelope::new(values),
                    ..CachedCurve::default()
                };
                (channel, curve)
            })
            .collect();
        let mut count = if edited_only { 0 } else { read.len() };
        self.curves.extend(read);
        let stale: Vec<usize> = channels
            .iter()
            .copied()
            .filter(|&channel| {
                let keyed = !document.keys(channel).is_empty();
                let revision = document.curve_revision(channel);
                match &self.curves[&channel].edited {
                    Some((read_at, _)) => !keyed || *read_at != revision,
                    None => keyed,
                }
            })
            .collect();
        let edited: Vec<(usize, Option<(u64, CurveEnvelope)>)> = stale
            .par_iter()
            .map(|&channel| {
                if document.keys(channel).is_empty() {
                    return (channel, None);
                }
                let mut values = Vec::new();
                document.channel_values(channel, true, &mut values);
                let revision = document.curve_revision(channel);
                (channel, Some((revision, CurveEnvelope::new(values))))
            })
            .collect();
        count += edited.len();
        for (channel, edited) in edited {
            if let Some(curve) = self.curves.get_mut(&channel) {
                curve.edited = edited;
            }
        }
        count
    }
}

/// The graph editor's state: what it shows, the view, the selected keys and the drag.
#[derive(Debug, Default)]
pub struct GraphEditor {
    /// Whether the panel is open.
    pub shown: bool,
    /// Its height in points.
    pub height: f32,
    /// Whose channels it shows.
    pub joints: ShownJoints,
    /// How values map to height.
    pub scale: ValueScale,
    /// Whether the captured curve is drawn under an edited one.
    pub show_captured: bool,
    time: Option<TimeView>,
    lanes: [Option<LaneView>; 2],
    /// What the view was fitted to: the character, its structure revision and the channels.
    fitted_to: Option<(usize, u64, Vec<usize>, ValueScale)>,
    /// The character frame the playhead was on when the panel last drew, and whether the
    /// view showed it then (after any pan by hand).
    playhead: Option<(f64, bool)>,
    /// The selected keys (of the character the graph shows).
    pub selection: BTreeSet<KeyRef>,
    selection_owner: Option<(u64, u64)>,
    drag: Option<Drag>,
    cache: CurveCache,
    /// The curves of the filter preview shown, and its serial number.
    preview_cache: CurveCache,
    preview_serial: Option<u64>,
    /// The lanes' meshes of the curves and of the preview, kept while nothing they show
    /// changes.
    meshes: paint::LaneMeshes,
    preview_meshes: paint::LaneMeshes,
    /// Curves read from the document in the last drawn frame (for tests and figures).
    pub curves_read_last_frame: usize,
    /// Columns of curves made again in the last drawn frame (a column of each curve counts
    /// one).
    pub columns_made_last_frame: usize,
    /// Where the last frame drew its plot, lanes and keys (what tests point at).
    #[cfg(test)]
    last_drawn: Option<Drawn>,
}

/// Where a frame drew the plot, its lanes and the keys.
#[cfg(test)]
#[derive(Clone, Debug)]
struct Drawn {
    plot: Rect,
    lanes: Vec<Lane>,
    time: TimeView,
    keys: Vec<DrawnKey>,
}

/// Everything the panel works from in one frame.
struct Frame<'a> {
    character: usize,
    document: &'a Document,
    curves: Vec<Curve>,
    plot: Rect,
    lanes: Vec<Lane>,
    time: TimeView,
    /// The character frame shown now.
    current_frame: f64,
    /// Character frames per timeline frame.
    frames_per_timeline_frame: f64,
    /// Whether every curve is on a normalised scale.
    normalised: bool,
}

impl Frame<'_> {
    fn x_of(&self, frame: f64) -> f32 {
        self.plot.left()
            + ((frame - self.time.first_frame) / self.time.frames_across) as f32 * self.plot.width()
    }

    fn frame_of(&self, x: f32) -> f64 {
        self.time.first_frame
            + f64::from((x - self.plot.left()) / self.plot.width().max(1.0))
                * self.time.frames_across
    }

    fn curve_of(&self, channel: usize) -> Option<&Curve> {
        self.curves.iter().find(|curve| curve.channel == channel)
    }

    fn lane_at(&self, pos: Pos2) -> Option<usize> {
        self.lanes
            .iter()
            .position(|lane| lane.rect.y_range().contains(pos.y))
    }
}

/// A key as drawn: where, and which.
#[derive(Clone, Copy, Debug)]
struct DrawnKey {
    key: KeyRef,
    pos: Pos2,
    color: Color32,
}

/// The colour of a channel's axis.
fn axis_color(kind: Channel) -> Color32 {
    match kind {
        Channel::PositionX | Channel::RotationX => Color32::from_rgb(235, 85, 80),
        Channel::PositionY | Channel::RotationY => Color32::from_rgb(100, 205, 95),
        Channel::PositionZ | Channel::RotationZ => Color32::from_rgb(95, 150, 245),
    }
}

/// A value range padded by a twentieth each way (and at least `minimum_span` wide).
fn padded(low: f64, high: f64, minimum_span: f64) -> LaneView {
    let middle = 0.5 * (low + high);
    let half = (0.5 * (high - low)).max(0.5 * minimum_span) * 1.05;
    kept_open(LaneView {
        low: middle - half,
        high: middle + half,
    })
}

/// `view` at least wide enough for its values to differ from one point to the next (a
/// millionth, or a billionth of its size for large values).
fn kept_open(view: LaneView) -> LaneView {
    let middle = 0.5 * (view.low + view.high);
    if !middle.is_finite() {
        return LaneView {
            low: -1.0,
            high: 1.0,
        };
    }
    let half = (0.5 * (view.high - view.low)).max((middle.abs() * 1e-9).max(1e-6));
    LaneView {
        low: middle - half,
        high: middle + half,
    }
}

impl GraphEditor {
    /// A closed graph editor with the default height.
    pub fn new(shown: bool, height: f32) -> GraphEditor {
        GraphEditor {
            shown,
            height: if height.is_finite() && height >= 80.0 {
                height
            } else {
                DEFAULT_HEIGHT
            },
            show_captured: true,
            ..GraphEditor::default()
        }
    }

    /// The frames in view, in timeline frames, for the timeline to mark; `None` while closed
    /// or before it has drawn.
    pub fn timeline_span(&self, session: &Session) -> Option<(f64, f64)> {
        if !self.shown {
            return None;
        }
        let character = session.active_character()?;
        let time = self.time?;
        let per_timeline_frame = frames_per_timeline_frame(session, character);
        Some((
            time.first_frame / per_timeline_frame,
            (time.first_frame + time.frames_across) / per_timeline_frame,
        ))
    }

    /// Moves the view along the clip by `frames` (negative: back), as a drag or Shift+wheel
    /// does.
    pub fn pan_frames(&mut self, frames: f64) {
        if let Some(time) = &mut self.time
            && frames.is_finite()
        {
            time.first_frame += frames;
        }
    }

    /// The panel, when open: at the bottom of the window, above the transport bar.
    pub fn panel_ui(&mut self, ui: &mut Ui, session: &Session, commands: &mut Vec<Command>) {
        if !self.shown {
            self.end_drag(commands);
            return;
        }
        let panel = egui::Panel::bottom("graph editor")
            .resizable(true)
            .default_size(self.height)
            .size_range(100.0..=(ui.available_height() * 0.6).max(120.0))
            .show(ui, |ui| self.show(ui, session, commands));
        self.height = panel.response.rect.height();
    }

    /// The toolbar and the plot.
    pub fn show(&mut self, ui: &mut Ui, session: &Session, commands: &mut Vec<Command>) {
        self.curves_read_last_frame = 0;
        self.columns_made_last_frame = 0;
        let Some(character) = session.active_character() else {
            self.end_drag(commands);
            ui.weak("No character to show.");
            return;
        };
        let document = &session.characters()[character].document;
        let owner = (document.id(), document.motion_revision());
        if self.selection_owner != Some(owner) {
            self.selection.clear();
            self.end_drag(commands);
            self.selection_owner = Some(owner);
        }
        let curves = self.curves(session, character, document);
        self.toolbar_ui(ui, document, &curves);
        let channels: Vec<usize> = curves.iter().map(|curve| curve.channel).collect();
        self.curves_read_last_frame = self.cache.refresh(document, &channels, false);
        let preview = session.curve_preview(character);
        // A preview's values are fitted into view when it first shows.
        let mut refit = false;
        match preview {
            Some(preview) => {
                if self.preview_serial != Some(preview.serial) {
                    refit = self.preview_serial.is_none();
                    self.preview_cache = CurveCache::default();
                    self.preview_meshes = paint::LaneMeshes::default();
                    self.preview_serial = Some(preview.serial);
                }
                self.curves_read_last_frame +=
                    self.preview_cache
                        .refresh(&preview.document, &channels, true);
            }
            None => {
                if self.preview_serial.take().is_some() {
                    self.preview_cache = CurveCache::default();
                    self.preview_meshes = paint::LaneMeshes::default();
                }
            }
        }
        let curves = self.scaled(curves);
        if refit {
            self.fit_values(&curves, None);
        }
        if curves.is_empty() {
            self.end_drag(commands);
            ui.centered_and_justified(|ui| {
                ui.weak(match self.joints {
                    ShownJoints::All => "This character has no channels.",
                    _ => "Select a joint (or show all joints) to see its curves.",
                });
            });
            return;
        }
        let (outline, response) =
            ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());

        let plot = Rect::from_min_max(
            pos2(outline.left() + GUTTER_WIDTH, outline.top() + RULER_HEIGHT),
            outline.max,
        );
        let frame_count = document.frame_count();
        let fit_key = (
            character,
            document.motion_revision(),
            channels.clone(),
            self.scale,
        );
        if self.fitted_to.as_ref() != Some(&fit_key) {
            self.fit_values(&curves, None);
            if self.time.is_none() || self.fitted_to.as_ref().map(|fit| fit.0) != Some(character) {
                self.time = Some(whole_clip(frame_count));
            }
            self.fitted_to = Some(fit_key);
        }
        let per_timeline_frame = frames_per_timeline_frame(session, character);
        let current_frame = session.frame() as f64 * per_timeline_frame;
        let mut time = followed(
            self.time.unwrap_or_else(|| whole_clip(frame_count)),
            self.playhead,
            current_frame,
            session.clock().is_playing(),
            frame_count,
        );
        // Some of the clip stays in view, however far it is panned.
        time.first_frame = time
            .first_frame
            .clamp(-time.frames_across, frame_count.saturating_sub(1) as f64);
        self.time = Some(time);
        // Drawn from a whole column, so that moving the view reuses the columns still in it.
        let frames_per_column = time.frames_across / f64::from(plot.width().round().max(1.0));
        let time = TimeView {
            first_frame: (time.first_frame / frames_per_column).round() * frames_per_column,
            ..time
        };
        let lane_count = curves.iter().map(|curve| curve.lane + 1).max().unwrap_or(1);
        let lane_height = plot.height() / lane_count as f32;
        let lanes: Vec<Lane> = (0..lane_count)
            .map(|index| Lane {
                rect: Rect::from_min_size(
                    pos2(plot.left(), plot.top() + index as f32 * lane_height),
                    vec2(plot.width(), lane_height),
                ),
                view: self.lanes[index].unwrap_or(LaneView {
                    low: -1.0,
                    high: 1.0,
                }),
            })
            .collect();
        let frame = Frame {
            character,
            document,
            curves,
            plot,
            lanes,
            time,
            current_frame,
            frames_per_timeline_frame: per_timeline_frame,
            normalised: self.scale == ValueScale::Normalised,
        };
        let drawn_keys = self.drawn_keys(&frame);
        self.interact(ui, &response, &frame, &drawn_keys, commands);
        // Whether the playhead is in view as the user left the view (panned by hand or not).
        let in_view = self.time.is_some_and(|time| time.shows(current_frame));
        self.playhead = Some((current_frame, in_view));
        let painter = ui.painter_at(outline);
        self.columns_made_last_frame = paint::plot(
            &painter,
            ui.visuals(),
            outline,
            &frame,
            &mut self.cache,
            &mut self.meshes,
            self.show_captured,
        );
        if preview.is_some() {
            self.columns_made_last_frame += paint::preview(
                &painter,
                &frame,
                &mut self.preview_cache,
                &mut self.preview_meshes,
            );
        }
        // The current frame, then the keys over it, so that a key under it stays in view.
        paint::current_frame(&painter, &frame);
        paint::keys(&painter, &drawn_keys, &self.selection);
        paint::selection_count(&painter, &frame, self.selection.len(), ui.visuals());
        if let (Some(Drag::Box { origin }), Some(pointer)) =
            (&self.drag, response.interact_pointer_pos())
        {
            paint::selection_box(&painter, Rect::from_two_pos(*origin, pointer));
        }
        #[cfg(test)]
        {
            self.last_drawn = Some(Drawn {
                plot: frame.plot,
                lanes: frame.lanes,
                time: frame.time,
                keys: drawn_keys,
            });
        }
    }

    /// The toolbar: whose curves, the scale, what is drawn, and framing.
    fn toolbar_ui(&mut self, ui: &mut Ui, document: &Document, curves: &[Curve]) {
        ui.horizontal_wrapped(|ui| {
            ui.strong("Curves");
            egui::ComboBox::from_id_salt("graph joints")
                .selected_text(self.joints.label())
                .show_ui(ui, |ui| {
                    for choice in [ShownJoints::Selected, ShownJoints::Branch, ShownJoints::All] {
                        ui.selectable_value(&mut self.joints, choice, choice.label());
                    }
                });
            egui::ComboBox::from_id_salt("graph scale")
                .selected_text(match self.scale {
                    ValueScale::Separate => "Degrees | units",
                    ValueScale::Normalised => "Normalised",
                })
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut self.scale, ValueScale::Separate, "Degrees | units")
                        .on_hover_text("Rotations and positions each in a lane of their own");
                    ui.selectable_value(&mut self.scale, ValueScale::Normalised, "Normalised")
                        .on_hover_text("Every curve stretched to its own range, in one lane");
                });
            ui.checkbox(&mut self.show_captured, "Captured")
                .on_hover_text("Draw the captured curve, dim, under an edited one");
            if ui
                .button("Frame all")
                .on_hover_text("Show the whole clip and every curve's values")
                .clicked()
            {
                self.time = Some(whole_clip(document.frame_count()));
                let scaled = self.scaled(curves.to_vec());
                self.fit_values(&scaled, None);
            }
            if ui
                .add_enabled(
                    !self.selection.is_empty(),
                    egui::Button::new("Frame selected"),
                )
                .on_hover_text("Fit the view to the selected keys")
                .clicked()
            {
                self.frame_selected(document, curves);
            }
            ui.weak("(?)").on_hover_text(
                "Click or drag a box to select keys (Shift adds), drag them to move them (whole \
                 frames in time), right-click for their menu, Delete to delete them, \
                 double-click a curve to key it. Wheel: zoom in time; Ctrl+wheel: zoom the \
                 values; right or middle drag: pan; click or drag the ruler: go to a frame.",
            );
        });
    }

    /// The curves of the joints shown, in skeleton order, unscaled.
    fn curves(&self, session: &Session, character: usize, document: &Document) -> Vec<Curve> {
        let skeleton = document.skeleton();
        let selected = session
            .selected()
            .filter(|(owner, _)| *owner == character)
            .map(|(_, joint)| joint);
        let joints = shown_joints(skeleton, self.joints, selected);
        let mut curves = Vec::new();
        for joint in joints {
            if joint.index() >= skeleton.joints().len() {
                continue;
            }
            let first = skeleton.first_channel(joint);
            for (index, &kind) in skeleton.joint(joint).channels.iter().enumerate() {
                curves.push(Curve {
                    channel: first + index,
                    kind,
                    lane: 0,
                    scale: 1.0,
                    offset: 0.0,
                    color: axis_color(kind),
                });
            }
        }
        curves
    }

    /// The curves given their lanes and their mapping into them for the scale chosen.
    fn scaled(&self, mut curves: Vec<Curve>) -> Vec<Curve> {
        let has_rotations = curves.iter().any(|curve| curve.kind.is_rotation());
        for curve in &mut curves {
            match self.scale {
                ValueScale::Separate => {
                    curve.lane = usize::from(has_rotations && !curve.kind.is_rotation());
                }
                ValueScale::Normalised => {
                    curve.lane = 0;
                    if let Some(cached) = self.cache.curves.get(&curve.channel) {
                        let mut range = cached.shown().whole_range();
                        if let (Some((low, high)), Some((captured_low, captured_high))) =
                            (range, cached.captured.whole_range())
                        {
                            range = Some((low.min(captured_low), high.max(captured_high)));
                        }
                        if let Some((low, high)) = range {
                            let span = f64::from(high - low).max(1e-6);
                            curve.scale = 1.0 / span;
                            curve.offset = -f64::from(low) / span;
                        }
                    }
                }
            }
        }
        curves
    }

    /// Fits each lane's values to its curves (over `frames` only, when given).
    fn fit_values(&mut self, curves: &[Curve], frames: Option<std::ops::Range<usize>>) {
        let mut ranges: [Option<(f64, f64)>; 2] = [None, None];
        for curve in curves {
            // The curve with its edits, the captured one and the preview's, when there are.
            let envelopes = [&self.cache, &self.preview_cache]
                .into_iter()
                .filter_map(|cache| cache.curves.get(&curve.channel))
                .flat_map(|cached| {
                    [
                        Some(&cached.captured),
                        cached.edited.as_ref().map(|(_, edited)| edited),
                    ]
                })
                .flatten();
            for envelope in envelopes {
                let found = match &frames {
                    Some(frames) => envelope.min_max(frames.clone()),
                    None => envelope.whole_range(),
                };
                let Some((low, high)) = found else {
                    continue;
                };
                let (low, high) = (
                    curve.lane_value(f64::from(low)),
                    curve.lane_value(f64::from(high)),
                );
                let range = &mut ranges[curve.lane.min(1)];
                *range = Some(match *range {
                    Some((a, b)) => (a.min(low), b.max(high)),
                    None => (low, high),
                });
            }
        }
        let minimum_span = match self.scale {
            ValueScale::Separate => 1.0,
            ValueScale::Normalised => 0.1,
        };
        for (lane, range) in ranges.into_iter().enumerate() {
            self.lanes[lane] = Some(match range {
                Some((low, high)) => padded(low, high, minimum_span),
                None => padded(-1.0, 1.0, minimum_span),
            });
        }
    }

    /// Fits the view to the selected keys.
    fn frame_selected(&mut self, document: &Document, curves: &[Curve]) {
        let (Some(first), Some(last)) = (
            self.selection.iter().map(|key| key.frame).min(),
            self.selection.iter().map(|key| key.frame).max(),
        ) else {
            return;
        };
        let span = ((last - first) as f64).max(MIN_FRAMES_ACROSS * 2.0);
        self.time = Some(TimeView {
            first_frame: first as f64 - 0.1 * span,
            frames_across: span * 1.2,
        });
        let selected_channels: BTreeSet<usize> =
            self.selection.iter().map(|key| key.channel).collect();
        let chosen: Vec<Curve> = self
            .scaled(curves.to_vec())
            .into_iter()
            .filter(|curve| selected_channels.contains(&curve.channel))
            .collect();
        let end = (last + 1).min(document.frame_count());
        self.fit_values(&chosen, Some(first..end));
    }

    /// The keys of the curves shown that lie in view, where they are drawn; none of a curve
    /// whose keys would crowd closer than [`MIN_KEY_SPACING`].
    fn drawn_keys(&self, frame: &Frame) -> Vec<DrawnKey> {
        let mut drawn = Vec::new();
        let first = frame.time.first_frame.floor().max(0.0) as usize;
        let end = (frame.time.first_frame + frame.time.frames_across)
            .ceil()
            .max(0.0) as usize
            + 1;
        for curve in &frame.curves {
            let keys = frame.document.keys(curve.channel);
            let start = keys.partition_point(|key| key.frame < first);
            let stop = keys.partition_point(|key| key.frame < end);
            let count = stop - start;
            if count == 0 || count as f32 * MIN_KEY_SPACING > frame.plot.width() {
                continue;
            }
            if drawn.len() + count > MAX_DRAWN_KEYS {
                break;
            }
            let lane = &frame.lanes[curve.lane.min(frame.lanes.len() - 1)];
            for key in &keys[start..stop] {
                drawn.push(DrawnKey {
                    key: KeyRef {
                        channel: curve.channel,
                        frame: key.frame,
                    },
                    pos: pos2(
                        frame.x_of(key.frame as f64),
                        lane.y_of(curve.lane_value(f64::from(key.value))),
                    ),
                    color: curve.color,
                });
            }
        }
        drawn
    }

    /// The pointer's work: selecting, dragging keys, box selection, panning, zooming,
    /// scrubbing the ruler, inserting and deleting keys, and the keys' menu.
    fn interact(
        &mut self,
        ui: &Ui,
        response: &egui::Response,
        frame: &Frame,
        drawn_keys: &[DrawnKey],
        commands: &mut Vec<Command>,
    ) {
        let key_under = |pos: Pos2| {
            drawn_keys
                .iter()
                .filter(|drawn| drawn.pos.distance(pos) <= KEY_REACH)
                .min_by(|a, b| a.pos.distance(pos).total_cmp(&b.pos.distance(pos)))
                .map(|drawn| drawn.key)
        };
        let shift = ui.input(|input| input.modifiers.shift);
        let hovered = response.hover_pos();
        // Zoom and pan with the wheel, about the pointer.
        if let Some(pointer) = hovered {
            let (scroll, zoom) = ui.input(|input| (input.smooth_scroll_delta, input.zoom_delta()));
            if let Some(time) = &mut self.time {
                if scroll.y != 0.0 {
                    let factor = (-f64::from(scroll.y) / 200.0).exp();
                    let at = frame.frame_of(pointer.x);
                    let across = (time.frames_across * factor).clamp(
                        MIN_FRAMES_ACROSS,
                        (frame.document.frame_count() as f64 * 1.5).max(MIN_FRAMES_ACROSS * 2.0),
                    );
                    time.first_frame = at - (at - time.first_frame) * across / time.frames_across;
                    time.frames_across = across;
                }
                if scroll.x != 0.0 {
                    time.first_frame -=
                        f64::from(scroll.x) / f64::from(frame.plot.width()) * time.frames_across;
                }
            }
            if zoom != 1.0
                && let Some(lane_index) = frame.lane_at(pointer)
                && let Some(view) = &mut self.lanes[lane_index]
            {
                let lane = &frame.lanes[lane_index];
                let at = lane.lane_value_of(pointer.y);
                let factor = 1.0 / f64::from(zoom);
                *view = kept_open(LaneView {
                    low: at - (at - view.low) * factor,
                    high: at + (view.high - at) * factor,
                });
            }
            if !self.selection.is_empty()
                && ui.input(|input| {
                    input.key_pressed(egui::Key::Delete) || input.key_pressed(egui::Key::Backspace)
                })
            {
                self.delete_selected(frame.document, frame.character, commands);
            }
        }
        // A double click on a curve keys it there.
        if response.double_clicked()
            && let Some(pointer) = response.interact_pointer_pos()
            && frame.plot.contains(pointer)
            && key_under(pointer).is_none()
            && let Some(key) = self.key_on_curve(frame, pointer)
        {
            commands.push(edit(frame.character, key));
            return;
        }
        let origin = ui.input(|input| input.pointer.press_origin());
        if response.drag_started() {
            self.end_drag(commands);
            let Some(origin) = origin else {
                return;
            };
            let secondary = response.dragged_by(egui::PointerButton::Secondary)
                || response.dragged_by(egui::PointerButton::Middle);
            self.drag = if secondary {
                frame
                    .lane_at(origin)
                    .map(|lane| Drag::Pan { last: origin, lane })
            } else if origin.y < frame.plot.top() {
                Some(Drag::Scrub)
            } else if let Some(key) = key_under(origin) {
                if !self.selection.contains(&key) {
                    if !shift {
                        self.selection.clear();
                    }
                    self.selection.insert(key);
                }
                self.begin_key_drag(frame, origin, commands)
            } else {
                Some(Drag::Box { origin })
            };
        }
        let pointer = response.interact_pointer_pos();
        match (&mut self.drag, pointer) {
            (Some(Drag::Keys(drag)), Some(pointer)) if response.dragged() => {
                let drag = drag.clone();
                self.drag_keys_to(frame, drag, pointer, commands);
            }
            (Some(Drag::Pan { last, lane }), Some(pointer)) if response.dragged() => {
                let delta = pointer - *last;
                *last = pointer;
                if let Some(time) = &mut self.time {
                    time.first_frame -=
                        f64::from(delta.x / frame.plot.width().max(1.0)) * time.frames_across;
                }
                if let (Some(view), Some(shown)) = (&mut self.lanes[*lane], frame.lanes.get(*lane))
                {
                    let shift = f64::from(delta.y) * shown.units_per_point();
                    view.low += shift;
                    view.high += shift;
                }
            }
            (Some(Drag::Scrub), Some(pointer)) if response.dragged() => {
                seek(frame, frame.frame_of(pointer.x), commands);
            }
            _ => {}
        }
        // A drag egui no longer reports (its pointer went elsewhere) ends too.
        if self.drag.is_some() && !response.dragged() && !response.drag_stopped() {
            self.end_drag(commands);
        }
        if response.drag_stopped() {
            match self.drag.take() {
                Some(Drag::Keys(drag)) => {
                    commands.push(EditingCommand::EndEditGroup(drag.character).into());
                }
                Some(Drag::Box { origin }) => {
                    if let Some(pointer) = pointer.or(hovered) {
                        let area = Rect::from_two_pos(origin, pointer);
                        if !shift {
                            self.selection.clear();
                        }
                        self.selection.extend(
                            drawn_keys
                                .iter()
                                .filter(|drawn| area.contains(drawn.pos))
                                .map(|drawn| drawn.key),
                        );
                    }
                }
                _ => {}
            }
        }
        if response.clicked()
            && let Some(pointer) = pointer
        {
            if pointer.y < frame.plot.top() {
                seek(frame, frame.frame_of(pointer.x), commands);
            } else {
                match key_under(pointer) {
                    Some(key) if shift && !self.selection.remove(&key) => {
                        self.selection.insert(key);
                    }
                    Some(_) if shift => {}
                    Some(key) => {
                        self.selection.clear();
                        self.selection.insert(key);
                    }
                    None if !shift => self.selection.clear(),
                    None => {}
                }
            }
        }
        if response.secondary_clicked()
            && let Some(pointer) = pointer
            && let Some(key) = key_under(pointer)
            && !self.selection.contains(&key)
        {
            self.selection.clear();
            self.selection.insert(key);
        }
        let selection_empty = self.selection.is_empty();
        response.context_menu(|ui| {
            if selection_empty {
                ui.weak("Right-click a key for its menu");
                return;
            }
            ui.label("Interpolation to the next key");
            for interpolation in Interpolation::ALL {
                if ui.button(interpolation.name()).clicked() {
                    let changes = self
                        .selection
                        .iter()
                        .filter(|key| frame.document.key_at(key.channel, key.frame).is_some())
                        .map(|key| EditCommand::SetKeyInterpolation {
                            channel: key.channel,
                            frame: key.frame,
                            interpolation,
                        })
                        .collect();
                    commands.push(edit(frame.character, EditCommand::Batch(changes)));
                    ui.close();
                }
            }
            ui.separator();
            if ui.button("Delete keys").clicked() {
                self.delete_selected(frame.document, frame.character, commands);
                ui.close();
            }
        });
    }

    /// A key on the curve nearest `pointer` at its frame, within [`CURVE_REACH`].
    fn key_on_curve(&self, frame: &Frame, pointer: Pos2) -> Option<EditCommand> {
        let at = frame
            .frame_of(pointer.x)
            .round()
            .clamp(0.0, frame.document.frame_count().checked_sub(1)? as f64)
            as usize;
        let lane_index = frame.lane_at(pointer)?;
        let lane = &frame.lanes[lane_index];
        let (curve, value, distance) = frame
            .curves
            .iter()
            .filter(|curve| curve.lane == lane_index)
            .filter_map(|curve| {
                let value = frame.document.value_at(curve.channel, at)?;
                let y = lane.y_of(curve.lane_value(f64::from(value)));
                Some((curve, value, (y - pointer.y).abs()))
            })
            .min_by(|a, b| a.2.total_cmp(&b.2))?;
        // Nothing to insert where the curve has a key already (too crowded to be drawn).
        if distance > CURVE_REACH || frame.document.key_at(curve.channel, at).is_some() {
            return None;
        }
        let keys = frame.document.keys(curve.channel);
        let before = keys.partition_point(|key| key.frame < at);
        let interpolation = before
            .checked_sub(1)
            .map_or_else(Interpolation::default, |index| keys[index].interpolation);
        Some(EditCommand::SetKey {
            channel: curve.channel,
            frame: at,
            value,
            interpolation,
        })
    }

    /// Starts moving the selected keys: one undo step until the drag ends.
    fn begin_key_drag(
        &mut self,
        frame: &Frame,
        origin: Pos2,
        commands: &mut Vec<Command>,
    ) -> Option<Drag> {
        let lane = frame.lane_at(origin).map(|lane| frame.lanes[lane])?;
        let keys: Vec<DraggedKey> = self
            .selection
            .iter()
            .filter_map(|selected| {
                let key = frame.document.key_at(selected.channel, selected.frame)?;
                let curve = frame.curve_of(selected.channel)?;
                Some(DraggedKey {
                    channel: selected.channel,
                    frame: selected.frame,
                    value: key.value,
                    interpolation: key.interpolation,
                    units_per_lane_unit: 1.0 / curve.scale,
                })
            })
            .collect();
        if keys.is_empty() {
            return None;
        }
        commands.push(EditingCommand::BeginEditGroup(frame.character).into());
        Some(Drag::Keys(KeyDrag {
            character: frame.character,
            origin,
            keys,
            frame_shift: 0,
            value_shift: 0.0,
            lane_units_per_point: lane.units_per_point(),
        }))
    }

    /// Moves the dragged keys to follow the pointer: to whole frames in time (they stay put
    /// in time where another key or the clip's end is in the way), freely in value.
    fn drag_keys_to(
        &mut self,
        frame: &Frame,
        mut drag: KeyDrag,
        pointer: Pos2,
        commands: &mut Vec<Command>,
    ) {
        let points_per_frame = f64::from(frame.plot.width()) / frame.time.frames_across;
        let mut frame_shift =
            (f64::from(pointer.x - drag.origin.x) / points_per_frame).round() as i64;
        let value_shift = -f64::from(pointer.y - drag.origin.y) * drag.lane_units_per_point;
        let frame_count = frame.document.frame_count() as i64;
        let moved_now: BTreeSet<KeyRef> = drag
            .keys
            .iter()
            .map(|key| KeyRef {
                channel: key.channel,
                frame: (key.frame as i64 + drag.frame_shift) as usize,
            })
            .collect();
        let fits = |shift: i64| {
            drag.keys.iter().all(|key| {
                let target = key.frame as i64 + shift;
                (0..frame_count).contains(&target) && {
                    let target = target as usize;
                    frame.document.key_at(key.channel, target).is_none()
                        || moved_now.contains(&KeyRef {
                            channel: key.channel,
                            frame: target,
                        })
                }
            })
        };
        if !fits(frame_shift) {
            frame_shift = drag.frame_shift;
        }
        if frame_shift == drag.frame_shift && value_shift == drag.value_shift {
            return;
        }
        let mut changes: Vec<EditCommand> = moved_now
            .iter()
            .map(|key| EditCommand::DeleteKey {
                channel: key.channel,
                frame: key.frame,
            })
            .collect();
        let mut selection = BTreeSet::new();
        for key in &drag.keys {
            let target = (key.frame as i64 + frame_shift) as usize;
            let value = (f64::from(key.value) + value_shift * key.units_per_lane_unit) as f32;
            changes.push(EditCommand::SetKey {
                channel: key.channel,
                frame: target,
                value,
                interpolation: key.interpolation,
            });
            selection.insert(KeyRef {
                channel: key.channel,
                frame: target,
            });
        }
        commands.push(edit(frame.character, EditCommand::Batch(changes)));
        drag.frame_shift = frame_shift;
        drag.value_shift = value_shift;
        self.selection = selection;
        self.drag = Some(Drag::Keys(drag));
    }

    /// Ends the drag going on; a key drag's undo step closes.
    fn end_drag(&mut self, commands: &mut Vec<Command>) {
        if let Some(Drag::Keys(drag)) = self.drag.take() {
            commands.push(EditingCommand::EndEditGroup(drag.character).into());
        }
    }

    /// Deletes the selected keys that are there, as one undo step.
    fn delete_selected(
        &mut self,
        document: &Document,
        character: usize,
        commands: &mut Vec<Command>,
    ) {
        let deletions: Vec<EditCommand> = self
            .selection
            .iter()
            .filter(|key| document.key_at(key.channel, key.frame).is_some())
            .map(|key| EditCommand::DeleteKey {
                channel: key.channel,
                frame: key.frame,
            })
            .collect();
        if !deletions.is_empty() {
            commands.push(edit(character, EditCommand::Batch(deletions)));
        }
        self.selection.clear();
    }
}

/// The joints `shown` names, in skeleton order (depth first, without recursion): every
/// joint, or the `selected` one, or it and every joint below it (none without a selection).
pub fn shown_joints(
    skeleton: &crate::motion::Skeleton,
    shown: ShownJoints,
    selected: Option<JointId>,
) -> Vec<JointId> {
    match (shown, selected) {
        (ShownJoints::All, _) => skeleton.ids().collect(),
        (_, Some(joint)) if joint.index() >= skeleton.joints().len() => Vec::new(),
        (ShownJoints::Selected, Some(joint)) => vec![joint],
        (ShownJoints::Branch, Some(joint)) => {
            // Each joint's children listed once, so the walk is linear in the joints.
            let mut children: Vec<Vec<JointId>> = vec![Vec::new(); skeleton.joints().len()];
            for id in skeleton.ids() {
                if let Some(parent) = skeleton.joint(id).parent {
                    children[parent.index()].push(id);
                }
            }
            let mut branch = Vec::new();
            let mut stack = vec![joint];
            while let Some(joint) = stack.pop() {
                branch.push(joint);
                stack.extend(children[joint.index()].iter().rev());
            }
            branch
        }
        (_, None) => Vec::new(),
    }
}

/// A document command for a character.
fn edit(character: usize, command: EditCommand) -> Command {
    EditingCommand::Edit { character, command }.into()
}

/// Seeks the clock to a character frame.
fn seek(frame: &Frame, character_frame: f64, commands: &mut Vec<Command>) {
    let timeline_frame = (character_frame / frame.frames_per_timeline_frame)
        .round()
        .max(0.0);
    commands.push(PlaybackCommand::SeekFrame(timeline_frame as usize).into());
}

/// The character's frames per timeline frame.
fn frames_per_timeline_frame(session: &Session, character: usize) -> f64 {
    let character_secs = session.characters()[character]
        .clip()
        .motion
        .frame_time_secs();
    let ratio = session.frame_time_secs() / character_secs;
    if ratio.is_finite() && ratio > 0.0 {
        ratio
    } else {
        1.0
    }
}

/// The whole clip with a little room at both ends.
fn whole_clip(frame_count: usize) -> TimeView {
    let frames = (frame_count.max(2) - 1) as f64;
    let frames = frames.max(MIN_FRAMES_ACROSS);
    TimeView {
        first_frame: -0.02 * frames,
        frames_across: frames * 1.04,
    }
}

#[cfg(test)]
mod tests;

//! Painting the graph editor: the ruler, the lanes with their value grid, the curves as
//! meshes built from the columns' envelopes, the keys, the selection box and the current
//! frame.

use std::collections::BTreeSet;
use std::sync::Arc;

use egui::epaint::{Mesh, Vertex, WHITE_UV};
use egui::{Align2, Color32, FontId, Painter, Pos2, Rect, Shape, Stroke, Visuals, pos2, vec2};

use super::envelope::ColumnsKey;
use super::{CachedCurve, Curve, CurveCache, DrawnKey, Frame, KeyRef};
use crate::viewer::timeline;

/// Half the thickness of an edited (or unedited) curve, in points.
const CURVE_HALF_THICKNESS: f32 = 0.8;
/// Half the thickness of a captured curve under an edited one, in points.
const CAPTURED_HALF_THICKNESS: f32 = 0.6;
/// How near the captured curve must be to the edited one, in points, to be hidden under it.
const SAME_POINTS: f32 = 0.75;
/// The current frame's colour, as on the timeline.
const PLAYHEAD: Color32 = Color32::from_rgb(255, 184, 13);

/// A round step of 1, 2 or 5 times a power of ten, at least `rough`.
pub(super) fn nice_step(rough: f64) -> f64 {
    if !rough.is_finite() || rough <= 0.0 {
        return 1.0;
    }
    let power = 10f64.powf(rough.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|factor| factor * power)
        .find(|step| *step >= rough)
        .unwrap_or(10.0 * power)
}

/// The background, ruler, lanes and curves. Returns how many curves' columns were made
/// again (the others came from the cache).
pub(super) fn plot(
    painter: &Painter,
    visuals: &Visuals,
    outline: Rect,
    frame: &Frame,
    cache: &mut CurveCache,
    meshes: &mut LaneMeshes,
    show_captured: bool,
) -> usize {
    painter.rect_filled(outline, 2.0, visuals.extreme_bg_color);
    let text_color = visuals.weak_text_color();
    ruler(painter, outline, frame, text_color);
    // Beyond the clip's ends.
    let last_frame = frame.document.frame_count().saturating_sub(1) as f64;
    for (from, to) in [
        (frame.plot.left(), frame.x_of(0.0)),
        (frame.x_of(last_frame), frame.plot.right()),
    ] {
        let (from, to) = (from.max(frame.plot.left()), to.min(frame.plot.right()));
        if to > from {
            painter.rect_filled(
                Rect::from_x_y_ranges(from..=to, frame.plot.y_range()),
                0.0,
                timeline::OUTSIDE_RANGE_SHADE,
            );
        }
    }
    let rotations = frame.curves.iter().any(|curve| curve.kind.is_rotation());
    for (index, lane) in frame.lanes.iter().enumerate() {
        let unit = if !frame.normalised && index == 0 && rotations {
            "°"
        } else {
            ""
        };
        value_grid(painter, lane, frame.plot, unit, text_color);
        if index > 0 {
            painter.hline(
                frame.plot.x_range(),
                lane.rect.top(),
                Stroke::new(1.0, visuals.widgets.noninteractive.bg_stroke.color),
            );
        }
    }
    meshes_of(
        painter,
        frame,
        cache,
        meshes,
        Style::Curves { show_captured },
    )
}

/// Which curves of a cache are drawn, and how.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Style {
    /// Each curve in its colour, over its captured curve where they part (`show_captured`).
    Curves { show_captured: bool },
    /// The edited curves only, in white: a filter's preview.
    Preview,
}

/// Paints the lanes' meshes of `cache`'s curves in `style`, built again only when something
/// they show changed. A pan by a few whole columns moves the meshes and adds only the columns
/// coming into view (the ones leaving are clipped away); the meshes are built whole again once
/// the view stops, or when the pans have left half a plot of columns out of view. Returns how
/// many columns were made again.
fn meshes_of(
    painter: &Painter,
    frame: &Frame,
    cache: &mut CurveCache,
    meshes: &mut LaneMeshes,
    style: Style,
) -> usize {
    let columns = frame.plot.width().round().max(1.0) as usize;
    let frames_per_column = frame.time.frames_across / columns as f64;
    let first_column = (frame.time.first_frame / frames_per_column).round() as i64;
    let key = mesh_key(frame, columns, style, |channel| {
        cache.curves.get(&channel).map(|cached| {
            (
                cached.edited.as_ref().map(|(revision, _)| *revision),
                cached.captured.len(),
            )
        })
    });
    let same_view = meshes.key == Some(key) && meshes.lanes.len() == frame.lanes.len();
    let shift = first_column.saturating_sub(meshes.first_column);
    let build = if !same_view {
        Build::Whole
    } else if shift == 0 {
        if meshes.columns_out_of_view > 0 {
            // The view has stopped: the whole build leaves nothing out of view.
            Build::Whole
        } else {
            Build::Kept
        }
    } else if shift.unsigned_abs() as usize + meshes.columns_out_of_view <= columns / 2
        && meshes
            .lanes
            .iter_mut()
            .all(|mesh| Arc::get_mut(mesh).is_some())
    {
        Build::Shifted(shift)
    } else {
        Build::Whole
    };
    let mut made = 0;
    match build {
        Build::Kept => {}
        Build::Whole => {
            // One mesh per lane, the curves in order (egui paints one large mesh faster than
            // many small ones). The last build's meshes are filled again where egui has let
            // them go, which keeps their memory.
            let mut spare: Vec<Mesh> = std::mem::take(&mut meshes.lanes)
                .into_iter()
                .filter_map(|mesh| Arc::try_unwrap(mesh).ok())
                .collect();
            let mut lanes: Vec<Mesh> = frame
                .lanes
                .iter()
                .map(|_| {
                    let mut mesh = spare.pop().unwrap_or_default();
                    mesh.clear();
                    mesh
                })
                .collect();
            let per_lane = frame.curves.len().div_ceil(frame.lanes.len().max(1));
            for mesh in &mut lanes {
                mesh.vertices.reserve(per_lane * columns * 2);
                mesh.indices.reserve(per_lane * columns * 6);
            }
            for curve in &frame.curves {
                if let Some(cached) = cache.curves.get_mut(&curve.channel) {
                    let lane = curve.lane.min(frame.lanes.len() - 1);
                    made += curve_mesh(
                        frame,
                        curve,
                        cached,
                        columns,
                        0..columns,
                        style,
                        &mut lanes[lane],
                    );
                }
            }
            meshes.lanes = lanes.into_iter().map(Arc::new).collect();
            meshes.columns_out_of_view = 0;
        }
        Build::Shifted(shift) => {
            let moved = shift.unsigned_abs() as usize;
            for mesh in &mut meshes.lanes {
                if let Some(mesh) = Arc::get_mut(mesh) {
                    mesh.translate(vec2(-(shift as f32), 0.0));
                }
            }
            // The columns coming into view, and the one beside them that the bands join.
            let entering = if shift > 0 {
                columns.saturating_sub(moved + 1)..columns
            } else {
                0..(moved + 1).min(columns)
            };
            for curve in &frame.curves {
                if let Some(cached) = cache.curves.get_mut(&curve.channel) {
                    let lane = curve.lane.min(frame.lanes.len() - 1);
                    if let Some(mesh) = Arc::get_mut(&mut meshes.lanes[lane]) {
                        made += curve_mesh(
                            frame,
                            curve,
                            cached,
                            columns,
                            entering.clone(),
                            style,
                            mesh,
                        );
                    }
                }
            }
            meshes.columns_out_of_view += moved;
        }
    }
    meshes.key = Some(key);
    meshes.first_column = first_column;
    meshes.made = made;
    for (lane, mesh) in frame.lanes.iter().zip(&meshes.lanes) {
        if !mesh.is_empty() {
            let clip = lane.rect.intersect(painter.clip_rect());
            painter
                .with_clip_rect(clip)
                .add(Shape::Mesh(Arc::clone(mesh)));
        }
    }
    meshes.made
}

/// How [`meshes_of`] makes a frame's meshes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Build {
    /// As they are.
    Kept,
    /// Moved this many columns to the left (to the right when negative), with the columns
    /// coming into view added.
    Shifted(i64),
    /// Built whole.
    Whole,
}

/// Adds the bands of one curve's `span` of columns in `style` to `mesh`; returns how many of
/// its columns were made again.
fn curve_mesh(
    frame: &Frame,
    curve: &Curve,
    cached: &mut CachedCurve,
    columns: usize,
    span: std::ops::Range<usize>,
    style: Style,
    mesh: &mut Mesh,
) -> usize {
    let frames_per_column = frame.time.frames_across / columns as f64;
    let lane = &frame.lanes[curve.lane.min(frame.lanes.len() - 1)];
    let key = |revision| ColumnsKey {
        first_column: (frame.time.first_frame / frames_per_column).round() as i64,
        frames_per_column,
        count: columns,
        revision,
    };
    let map = |value: f32| lane.y_of(curve.lane_value(f64::from(value)));
    let mut made = 0;
    let left = frame.plot.left() + span.start as f32;
    let band = |mesh: &mut Mesh, columns: &[[f32; 2]], half_thickness, color| {
        ribbon(
            mesh,
            columns.get(span.clone()).unwrap_or_default(),
            left,
            lane.rect,
            &map,
            half_thickness,
            color,
        );
    };
    match (style, &cached.edited) {
        (Style::Preview, None) => {}
        (Style::Preview, Some((revision, edited))) => {
            let (edited_columns, fresh) = cached.edited_columns.get(edited, key(*revision));
            made += fresh;
            band(
                mesh,
                edited_columns,
                CAPTURED_HALF_THICKNESS,
                Color32::from_white_alpha(220),
            );
        }
        (Style::Curves { show_captured }, Some((revision, edited))) => {
            let (edited_columns, fresh) = cached.edited_columns.get(edited, key(*revision));
            made += fresh;
            if show_captured {
                let (captured_columns, fresh) =
                    cached.captured_columns.get(&cached.captured, key(0));
                made += fresh;
                // The captured curve shows only where it parts from the edited one.
                let apart: Vec<[f32; 2]> = captured_columns
                    .iter()
                    .zip(edited_columns)
                    .enumerate()
                    .map(|(index, (&[low, high], &[edited_low, edited_high]))| {
                        let near = |a: f32, b: f32| (map(a) - map(b)).abs() < SAME_POINTS;
                        if !span.contains(&index)
                            || (near(low, edited_low) && near(high, edited_high))
                        {
                            [f32::NAN; 2]
                        } else {
                            [low, high]
                        }
                    })
                    .collect();
                band(
                    mesh,
                    &apart,
                    CAPTURED_HALF_THICKNESS,
                    curve.color.gamma_multiply(0.35),
                );
            }
            band(mesh, edited_columns, CURVE_HALF_THICKNESS, curve.color);
        }
        (Style::Curves { .. }, None) => {
            let (captured_columns, fresh) = cached.captured_columns.get(&cached.captured, key(0));
            made += fresh;
            band(mesh, captured_columns, CURVE_HALF_THICKNESS, curve.color);
        }
    }
    made
}

/// The curves' meshes last built, one per lane, and what they were built for.
#[derive(Debug, Default)]
pub(super) struct LaneMeshes {
    /// [`mesh_key`] of the view they show (where it starts aside).
    key: Option<u64>,
    /// The view's first column when last drawn.
    first_column: i64,
    /// Columns that pans since the last whole build have moved out of view (still in the
    /// meshes, clipped away).
    columns_out_of_view: usize,
    lanes: Vec<Arc<Mesh>>,
    /// Columns made for the last frame.
    made: usize,
}

impl LaneMeshes {
    /// The lanes' meshes as last drawn.
    #[cfg(test)]
    pub(super) fn lanes(&self) -> impl Iterator<Item = &Mesh> {
        self.lanes.iter().map(|mesh| &**mesh)
    }
}

/// A number for everything the meshes are built from but where the view starts: its span,
/// the lanes, the style, and each curve's channel, mapping, colour and revision
/// (`revision_of`: the edited curve's revision and the captured curve's length, `None` for a
/// curve not read).
fn mesh_key(
    frame: &Frame,
    columns: usize,
    style: Style,
    revision_of: impl Fn(usize) -> Option<(Option<u64>, usize)>,
) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    frame.time.frames_across.to_bits().hash(&mut hasher);
    columns.hash(&mut hasher);
    frame.plot.left().to_bits().hash(&mut hasher);
    style.hash(&mut hasher);
    frame.document.id().hash(&mut hasher);
    frame.document.motion_revision().hash(&mut hasher);
    for lane in &frame.lanes {
        for value in [lane.rect.top(), lane.rect.bottom()] {
            value.to_bits().hash(&mut hasher);
        }
        lane.view.low.to_bits().hash(&mut hasher);
        lane.view.high.to_bits().hash(&mut hasher);
    }
    for curve in &frame.curves {
        curve.channel.hash(&mut hasher);
        curve.lane.hash(&mut hasher);
        curve.scale.to_bits().hash(&mut hasher);
        curve.offset.to_bits().hash(&mut hasher);
        curve.color.to_array().hash(&mut hasher);
        revision_of(curve.channel).hash(&mut hasher);
    }
    hasher.finish()
}

/// The filter preview's curves, over the others: white, where the filter changes them.
/// Returns how many columns were made again.
pub(super) fn preview(
    painter: &Painter,
    frame: &Frame,
    cache: &mut CurveCache,
    meshes: &mut LaneMeshes,
) -> usize {
    meshes_of(painter, frame, cache, meshes, Style::Preview)
}

/// How far a column may be from the straight band between its neighbours and still be left
/// out of the mesh, in points.
const MERGE_POINTS: f32 = 0.3;

/// One column's edge of a band: its x, top and bottom.
#[derive(Clone, Copy, Debug)]
struct Edge {
    x: f32,
    top: f32,
    bottom: f32,
}

/// Builds one band of a mesh, edge by edge, joining each edge to the one before.
struct Band<'a> {
    mesh: &'a mut Mesh,
    color: Color32,
    /// The vertex index of the last edge added in this run, and how many edges the run has.
    last: Option<(u32, usize)>,
}

impl Band<'_> {
    fn push(&mut self, edge: Edge) {
        let first = self.mesh.vertices.len() as u32;
        for y in [edge.top, edge.bottom] {
            self.mesh.vertices.push(Vertex {
                pos: pos2(edge.x, y),
                uv: WHITE_UV,
                color: self.color,
            });
        }
        if let Some((previous, _)) = self.last {
            self.mesh.indices.extend_from_slice(&[
                previous,
                first,
                previous + 1,
                previous + 1,
                first,
                first + 1,
            ]);
        }
        self.last = Some((first, self.last.map_or(1, |(_, count)| count + 1)));
    }

    /// Ends a run; a run of one edge still shows, one point wide.
    fn end_run(&mut self) {
        if let Some((only, 1)) = self.last {
            let edge = self.mesh.vertices[only as usize].pos;
            let bottom = self.mesh.vertices[only as usize + 1].pos.y;
            self.push(Edge {
                x: edge.x + 1.0,
                top: edge.y,
                bottom,
            });
        }
        self.last = None;
    }
}

/// The slopes (points of height per point across) a straight band from an edge may take and
/// still pass within [`MERGE_POINTS`] of every edge left out since it.
#[derive(Clone, Copy, Debug)]
struct Cone {
    from: Edge,
    top: (f32, f32),
    bottom: (f32, f32),
}

impl Cone {
    fn new(from: Edge) -> Cone {
        Cone {
            from,
            top: (f32::NEG_INFINITY, f32::INFINITY),
            bottom: (f32::NEG_INFINITY, f32::INFINITY),
        }
    }

    /// Whether the band straight from the cone's edge to `edge` passes near every edge left
    /// out so far.
    fn holds(&self, edge: Edge) -> bool {
        let across = edge.x - self.from.x;
        let top = (edge.top - self.from.top) / across;
        let bottom = (edge.bottom - self.from.bottom) / across;
        (self.top.0..=self.top.1).contains(&top)
            && (self.bottom.0..=self.bottom.1).contains(&bottom)
    }

    /// Narrows the cone to pass near `edge` too.
    fn narrow(&mut self, edge: Edge) {
        let across = edge.x - self.from.x;
        let slopes = |from: f32, to: f32| {
            (
                (to - MERGE_POINTS - from) / across,
                (to + MERGE_POINTS - from) / across,
            )
        };
        let (low, high) = slopes(self.from.top, edge.top);
        self.top = (self.top.0.max(low), self.top.1.min(high));
        let (low, high) = slopes(self.from.bottom, edge.bottom);
        self.bottom = (self.bottom.0.max(low), self.bottom.1.min(high));
    }
}

/// Adds a curve's columns to `mesh` as one band: each column from its highest to its lowest
/// point (padded by `half_thickness`), joined to the next; a column on the straight way
/// between its neighbours is left out, and columns beyond the curve break the band.
pub(super) fn ribbon(
    mesh: &mut Mesh,
    columns: &[[f32; 2]],
    left: f32,
    lane: Rect,
    y_of: &impl Fn(f32) -> f32,
    half_thickness: f32,
    color: Color32,
) {
    let (top_limit, bottom_limit) = (lane.top() - 4.0, lane.bottom() + 4.0);
    let mut band = Band {
        mesh,
        color,
        last: None,
    };
    // The last edge added and the cone of bands from it that pass near the edges left out
    // since, and the edge after them still waiting to be added or left out.
    let mut cone: Option<Cone> = None;
    let mut waiting: Option<Edge> = None;
    for (index, &[low, high]) in columns.iter().enumerate() {
        if !(low.is_finite() && high.is_finite()) {
            if let Some(edge) = waiting.take() {
                band.push(edge);
            }
            band.end_run();
            cone = None;
            continue;
        }
        let edge = Edge {
            x: left + index as f32 + 0.5,
            top: (y_of(high) - half_thickness).clamp(top_limit, bottom_limit),
            bottom: (y_of(low) + half_thickness).clamp(top_limit, bottom_limit),
        };
        let Some(open) = cone else {
            band.push(edge);
            cone = Some(Cone::new(edge));
            continue;
        };
        if let Some(middle) = waiting {
            let mut narrowed = open;
            narrowed.narrow(middle);
            if narrowed.holds(edge) {
                // The band can go straight on to this edge, near every edge left out: the
                // one waiting is left out too.
                cone = Some(narrowed);
            } else {
                band.push(middle);
                cone = Some(Cone::new(middle));
            }
        }
        waiting = Some(edge);
    }
    if let Some(edge) = waiting {
        band.push(edge);
    }
    band.end_run();
}

/// The frame ruler along the top.
fn ruler(painter: &Painter, outline: Rect, frame: &Frame, color: Color32) {
    let ruler = Rect::from_min_max(
        pos2(frame.plot.left(), outline.top()),
        pos2(frame.plot.right(), frame.plot.top()),
    );
    let points_per_frame = f64::from(frame.plot.width()) / frame.time.frames_across;
    let step = nice_step(60.0 / points_per_frame).max(1.0);
    let first = (frame.time.first_frame / step).ceil();
    let end = frame.time.first_frame + frame.time.frames_across;
    let most = (frame.plot.width() / 60.0) as usize + 3;
    for index in 0..most {
        let tick = (first + index as f64) * step;
        if tick > end || !tick.is_finite() {
            break;
        }
        let x = frame.x_of(tick);
        painter.line_segment(
            [pos2(x, ruler.bottom() - 5.0), pos2(x, ruler.bottom())],
            Stroke::new(1.0, color),
        );
        painter.line_segment(
            [pos2(x, frame.plot.top()), pos2(x, frame.plot.bottom())],
            Stroke::new(1.0, color.gamma_multiply(0.15)),
        );
        painter.text(
            pos2(x + 2.0, ruler.top()),
            Align2::LEFT_TOP,
            format!("{tick:.0}"),
            FontId::proportional(10.0),
            color,
        );
    }
}

/// A lane's value lines and their labels in the gutter.
fn value_grid(painter: &Painter, lane: &super::Lane, plot: Rect, unit: &str, color: Color32) {
    let rows = (lane.rect.height() / 28.0).max(1.0);
    let step = nice_step((lane.view.high - lane.view.low) / f64::from(rows));
    let first = (lane.view.low / step).ceil();
    // Counted, so that a step too small to move a large value still ends.
    for row in 0..(rows as usize * 3 + 4) {
        let value = (first + row as f64) * step;
        if value > lane.view.high || !value.is_finite() {
            break;
        }
        let y = lane.y_of(value);
        let strength = if value.abs() < step * 1e-6 {
            0.45
        } else {
            0.15
        };
        painter.hline(
            plot.x_range(),
            y,
            Stroke::new(1.0, color.gamma_multiply(strength)),
        );
        let decimals = if step >= 1.0 {
            0
        } else {
            (-step.log10().floor()) as usize
        };
        // The line at zero reads "0", never "-0".
        let shown = if strength > 0.2 { 0.0 } else { value };
        painter.text(
            pos2(plot.left() - 4.0, y),
            Align2::RIGHT_CENTER,
            format!("{shown:.decimals$}{unit}"),
            FontId::proportional(10.0),
            color,
        );
    }
}

/// The keys: a dark square with the curve's colour inside, white when selected.
pub(super) fn keys(painter: &Painter, drawn: &[DrawnKey], selection: &BTreeSet<KeyRef>) {
    let mut mesh = Mesh::default();
    for key in drawn {
        let selected = selection.contains(&key.key);
        let (outer, inner) = if selected { (5.0, 3.5) } else { (4.0, 2.5) };
        let fill = if selected { Color32::WHITE } else { key.color };
        mesh.add_colored_rect(
            Rect::from_center_size(key.pos, vec2(outer, outer) * 2.0),
            Color32::from_black_alpha(220),
        );
        mesh.add_colored_rect(
            Rect::from_center_size(key.pos, vec2(inner, inner) * 2.0),
            fill,
        );
    }
    painter.add(Shape::mesh(mesh));
}

/// How many keys are selected, in the plot's top right corner (nothing when none is).
pub(super) fn selection_count(painter: &Painter, frame: &Frame, count: usize, visuals: &Visuals) {
    if count == 0 {
        return;
    }
    let plural = if count == 1 { "" } else { "s" };
    painter.text(
        frame.plot.right_top() + vec2(-6.0, 4.0),
        Align2::RIGHT_TOP,
        format!("{count} key{plural} selected · Delete deletes · right-click: interpolation"),
        FontId::proportional(11.0),
        visuals.strong_text_color(),
    );
}

/// The box a drag on empty plot draws to select keys.
pub(super) fn selection_box(painter: &Painter, area: Rect) {
    painter.rect_filled(area, 0.0, Color32::from_white_alpha(18));
    painter.rect_stroke(
        area,
        0.0,
        Stroke::new(1.0, Color32::from_white_alpha(120)),
        egui::StrokeKind::Inside,
    );
}

/// The current frame: a line over the plot and a mark on the ruler.
pub(super) fn current_frame(painter: &Painter, frame: &Frame) {
    let x = frame.x_of(frame.current_frame);
    if !(frame.plot.left()..=frame.plot.right()).contains(&x) {
        return;
    }
    painter.line_segment(
        [
            pos2(x, frame.plot.top() - 6.0),
            pos2(x, frame.plot.bottom()),
        ],
        Stroke::new(1.5, PLAYHEAD),
    );
    let top = frame.plot.top() - 6.0;
    painter.add(Shape::convex_polygon(
        vec![
            Pos2::new(x - 4.0, top - 4.0),
            Pos2::new(x + 4.0, top - 4.0),
            Pos2::new(x, top + 2.0),
        ],
        PLAYHEAD,
        Stroke::NONE,
    ));
}

//! The timeline scrubber: a track across the bottom of the window with the playhead, frame
//! ticks and the playback range; clicking or dragging anywhere on it seeks, while playing too.
//! Key markers on it can be dragged to move their keys in time, and right-clicked to delete
//! them.

use egui::{Color32, CursorIcon, Rect, Sense, Stroke, StrokeKind, Ui, pos2, vec2};

use crate::motion::{JointId, PlaybackRange};
use crate::session::Command;
use crate::session::{EditingCommand, PlaybackCommand};

/// Height of the track in points.
pub const TRACK_HEIGHT: f32 = 26.0;
/// Space between the track's ends and the first and last frames, in points, so that a key
/// on either end is drawn whole.
pub const TRACK_MARGIN: f32 = 7.0;

/// The frame under `x` on a track from `left` spanning `width` points, for `frame_count`
/// frames (each frame owns an equal slice; outside the track clamps to the ends).
pub fn frame_at_x(x: f32, left: f32, width: f32, frame_count: usize) -> usize {
    if frame_count <= 1 || width <= 0.0 || !x.is_finite() {
        return 0;
    }
    let fraction = ((x - left) / width).clamp(0.0, 1.0);
    ((fraction * frame_count as f32) as usize).min(frame_count - 1)
}

/// The x of the middle of `frame`'s slice.
pub fn x_of_frame(frame: usize, left: f32, width: f32, frame_count: usize) -> f32 {
    if frame_count == 0 {
        return left;
    }
    left + width * (frame as f32 + 0.5) / frame_count as f32
}

/// A tick spacing in frames that keeps ticks at least `min_points` apart.
pub fn tick_step(width: f32, frame_count: usize, min_points: f32) -> usize {
    let per_frame = width / frame_count.max(1) as f32;
    [
        1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10_000, 50_000, 100_000,
    ]
    .into_iter()
    .find(|&step| step as f32 * per_frame >= min_points)
    .unwrap_or(1_000_000)
}

/// What covers the frames outside the playback range.
pub const OUTSIDE_RANGE_SHADE: Color32 = Color32::from_black_alpha(120);

/// How near a key marker the pointer must be to take it, in points.
const MARKER_REACH: f32 = 5.0;

/// A key shown on the timeline: where, and whether it belongs to the selected joint (drawn
/// bright) or another (dim).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KeyMarker {
    /// Frame of the timeline.
    pub frame: usize,
    /// Frame of the character the key is on.
    pub key_frame: usize,
    /// On the selected joint.
    pub selected: bool,
}

/// The keys of one character on the timeline, and what dragging them moves.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct KeyTrack {
    /// The markers, dim ones first.
    pub markers: Vec<KeyMarker>,
    /// The character the keys belong to.
    pub character: usize,
    /// Its selected joint: a bright marker moves this joint's keys, a dim one every joint's.
    pub selected_joint: Option<JointId>,
    /// The character's frames per timeline frame.
    pub key_frames_per_frame: f64,
    /// Whether a key drag is going on.
    pub dragging: bool,
    /// The frames the graph editor shows (timeline frames, fractional), marked along the
    /// track's top.
    pub graph_span: Option<(f64, f64)>,
}

impl KeyTrack {
    /// The joint a marker's keys belong to: the selected joint for a bright marker, every
    /// joint for a dim one.
    fn joint_of(&self, marker: &KeyMarker) -> Option<JointId> {
        self.selected_joint.filter(|_| marker.selected)
    }

    /// The character frame under timeline frame `frame`.
    fn key_frame_at(&self, frame: usize) -> usize {
        (frame as f64 * self.key_frames_per_frame).round().max(0.0) as usize
    }
}

/// The marker nearest `x` within [`MARKER_REACH`], bright ones first.
fn marker_at(x: f32, rect: Rect, frame_count: usize, track: &KeyTrack) -> Option<KeyMarker> {
    let distance = |marker: &KeyMarker| {
        (x_of_frame(marker.frame, rect.left(), rect.width(), frame_count) - x).abs()
    };
    track
        .markers
        .iter()
        .filter(|marker| distance(marker) <= MARKER_REACH)
        .min_by(|a, b| {
            b.selected
                .cmp(&a.selected)
                .then(distance(a).total_cmp(&distance(b)))
        })
        .copied()
}

/// Draws the timeline for `frame` of `frame_count` with the key `track`, shading the frames
/// outside the playback `range`. A click or drag seeks; a drag that starts on a marker moves
/// its keys; a right-click on one offers to delete them.
pub fn show(
    ui: &mut Ui,
    frame: usize,
    frame_count: usize,
    range: Option<PlaybackRange>,
    track: &KeyTrack,
    commands: &mut Vec<Command>,
) {
    let width = ui.available_width();
    let (outline, response) =
        ui.allocate_exact_size(vec2(width, TRACK_HEIGHT), Sense::click_and_drag());
    // Frames span the track inside its margins.
    let frame_span = outline.shrink2(vec2(TRACK_MARGIN, 0.0));
    let hovered_marker = response
        .hover_pos()
        .and_then(|pointer| marker_at(pointer.x, frame_span, frame_count, track));
    let response = if track.dragging || hovered_marker.is_some() {
        response
            .on_hover_cursor(CursorIcon::ResizeHorizontal)
            .on_hover_text("Drag to move the key; right-click to delete it")
    } else {
        response.on_hover_text("Click or drag to move through the clip")
    };
    if response.drag_started_by(egui::PointerButton::Primary)
        && let Some(origin) = ui.input(|input| input.pointer.press_origin())
        && let Some(marker) = marker_at(origin.x, frame_span, frame_count, track)
    {
        commands.push(
            EditingCommand::BeginKeyDrag {
                character: track.character,
                joint: track.joint_of(&marker),
                frame: marker.key_frame,
            }
            .into(),
        );
    } else if track.dragging {
        if response.dragged()
            && let Some(pointer) = response.interact_pointer_pos()
        {
            let target = frame_at_x(
                pointer.x,
                frame_span.left(),
                frame_span.width(),
                frame_count,
            );
            commands.push(EditingCommand::DragKeyTo(track.key_frame_at(target)).into());
        }
        if response.drag_stopped() || !response.dragged() {
            commands.push(EditingCommand::EndKeyDrag.into());
        }
    } else if (response.dragged_by(egui::PointerButton::Primary) || response.clicked())
        && let Some(pointer) = response.interact_pointer_pos()
    {
        let target = frame_at_x(
            pointer.x,
            frame_span.left(),
            frame_span.width(),
            frame_count,
        );
        if target != frame {
            commands.push(PlaybackCommand::SeekFrame(target).into());
        }
    }
    let menu_id = response.id.with("key menu");
    if response.secondary_clicked() {
        let marker = response
            .interact_pointer_pos()
            .and_then(|pointer| marker_at(pointer.x, frame_span, frame_count, track));
        ui.data_mut(|data| data.insert_temp(menu_id, marker));
    }
    let menu_marker: Option<KeyMarker> = ui.data(|data| data.get_temp(menu_id)).flatten();
    if let Some(marker) = menu_marker {
        response.context_menu(|ui| {
            let whose = if track.joint_of(&marker).is_some() {
                "the selected joint's keys"
            } else {
                "every joint's keys"
            };
            ui.label(format!("Frame {}: {whose}", marker.key_frame));
            if ui.button("Go to the keys").clicked() {
                commands.push(PlaybackCommand::SeekFrame(marker.frame).into());
                ui.close();
            }
            if ui.button("Delete the keys").clicked() {
                commands.push(
                    EditingCommand::DeleteKeys {
                        character: track.character,
                        joint: track.joint_of(&marker),
                        frame: marker.key_frame,
                    }
                    .into(),
                );
                ui.close();
            }
        });
    }
    let painter = ui.painter_at(outline);
    let visuals = ui.visuals();
    painter.rect_filled(outline, 3.0, visuals.extreme_bg_color);
    // The playback range (the whole clip when none is set), lighter when one is set.
    let (first, last) = range.map_or((0, frame_count.saturating_sub(1)), |range| {
        (range.first, range.last)
    });
    let edge_x = |frame: usize| {
        frame_span.left() + frame_span.width() * frame as f32 / frame_count.max(1) as f32
    };
    let (start_x, end_x) = (edge_x(first), edge_x(last + 1));
    if range.is_some() {
        let played_area = Rect::from_x_y_ranges(start_x..=end_x, outline.y_range());
        painter.rect_filled(played_area, 0.0, visuals.widgets.inactive.bg_fill);
    }
    let played = Rect::from_min_max(
        pos2(start_x, frame_span.bottom() - 5.0),
        pos2(end_x, frame_span.bottom() - 2.0),
    );
    painter.rect_filled(played, 1.0, visuals.selection.bg_fill.gamma_multiply(0.6));
    let step = tick_step(frame_span.width(), frame_count, 60.0);
    let tick_color = visuals.weak_text_color();
    let mut tick = 0;
    while tick < frame_count {
        let x = x_of_frame(tick, frame_span.left(), frame_span.width(), frame_count);
        painter.line_segment(
            [pos2(x, frame_span.top()), pos2(x, frame_span.top() + 6.0)],
            Stroke::new(1.0, tick_color),
        );
        painter.text(
            pos2(x + 2.0, frame_span.top() + 5.0),
            egui::Align2::LEFT_TOP,
            tick.to_string(),
            egui::FontId::proportional(10.0),
            tick_color,
        );
        tick += step;
    }
    // The graph editor's frames, as a bracket along the top.
    if let Some((first, last)) = track.graph_span {
        let x = |frame: f64| {
            (frame_span.left()
                + frame_span.width() * (frame as f32 + 0.5) / frame_count.max(1) as f32)
                .clamp(outline.left(), outline.right())
        };
        let (from, to) = (x(first), x(last));
        if to > from {
            painter.rect_filled(
                Rect::from_min_max(pos2(from, outline.top()), pos2(to, outline.top() + 3.0)),
                1.0,
                Color32::from_rgb(120, 170, 255).gamma_multiply(0.8),
            );
        }
    }
    // Over the ticks, under the playhead and the keys: the frames outside the range.
    if range.is_some() {
        for (from_x, to_x) in [(outline.left(), start_x), (end_x, outline.right())] {
            if to_x > from_x {
                let outside = Rect::from_x_y_ranges(from_x..=to_x, outline.y_range());
                painter.rect_filled(outside, 0.0, OUTSIDE_RANGE_SHADE);
            }
        }
    }
    // The playhead, then the keys over it, so that a key under it stays in view.
    let x = x_of_frame(frame, frame_span.left(), frame_span.width(), frame_count);
    painter.line_segment(
        [pos2(x, frame_span.top()), pos2(x, frame_span.bottom())],
        Stroke::new(2.0, Color32::from_rgb(255, 184, 13)),
    );
    for marker in &track.markers {
        let x = x_of_frame(
            marker.frame,
            frame_span.left(),
            frame_span.width(),
            frame_count,
        );
        let (color, size) = if marker.selected {
            (Color32::from_rgb(255, 200, 60), 4.5)
        } else {
            (visuals.weak_text_color(), 3.0)
        };
        let center = pos2(x, frame_span.center().y + 3.0);
        painter.add(egui::Shape::convex_polygon(
            vec![
                center + vec2(0.0, -size),
                center + vec2(size, 0.0),
                center + vec2(0.0, size),
                center + vec2(-size, 0.0),
            ],
            color,
            Stroke::NONE,
        ));
    }
    painter.rect_stroke(
        outline,
        3.0,
        Stroke::new(1.0, visuals.widgets.noninteractive.bg_stroke.color),
        StrokeKind::Inside,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_map_to_frames_and_back() {
        assert_eq!(frame_at_x(100.0, 100.0, 360.0, 360), 0);
        assert_eq!(frame_at_x(100.5, 100.0, 360.0, 360), 0);
        assert_eq!(frame_at_x(101.0, 100.0, 360.0, 360), 1);
        assert_eq!(frame_at_x(459.9, 100.0, 360.0, 360), 359);
        assert_eq!(frame_at_x(1000.0, 100.0, 360.0, 360), 359);
        assert_eq!(frame_at_x(-5.0, 100.0, 360.0, 360), 0);
        assert_eq!(frame_at_x(300.0, 100.0, 360.0, 1), 0);
        for frame in [0, 17, 359] {
            let x = x_of_frame(frame, 100.0, 360.0, 360);
            assert_eq!(frame_at_x(x, 100.0, 360.0, 360), frame);
        }
    }

    #[test]
    fn ticks_stay_apart() {
        assert_eq!(tick_step(600.0, 60, 60.0), 10);
        assert_eq!(tick_step(600.0, 100_000, 60.0), 10_000);
        assert_eq!(tick_step(600.0, 5, 60.0), 1);
    }
}

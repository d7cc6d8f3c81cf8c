//! The contact bars under the timeline: one row per foot of the active character, a bar over
//! the frames each contact lasts, in the foot's colour (the selected one in yellow). A click
//! selects a contact, dragging either end trims it, and a right-click deletes one or adds one.

use egui::{Color32, CursorIcon, Rect, Sense, Stroke, Ui, pos2, vec2};

use crate::session::{
    Command, ContactId, FeetCommand, PlaybackCommand, SELECTED_CONTACT_SRGB, Session,
    foot_color_srgb,
};
use crate::viewer::timeline::TRACK_MARGIN;

/// Height of one foot's row, in points.
pub const ROW_HEIGHT: f32 = 10.0;
/// How near an end of a bar, in points, a drag trims it.
const END_REACH: f32 = 5.0;
/// How long a contact added from the menu lasts, in seconds (at least three frames).
const ADDED_CONTACT_SECS: f64 = 0.25;

/// The end of a contact being dragged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum End {
    Start,
    End,
}

/// Where on the rows the pointer is.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Place {
    foot: usize,
    /// The character's frame under the pointer.
    frame: usize,
    /// The contact under it, and the end within reach if any.
    contact: Option<(ContactId, Option<End>)>,
}

/// Maps the active character's frames to x across the timeline's frame span.
struct Frames {
    left: f32,
    width: f32,
    /// The timeline's frames per character frame.
    scale: f64,
    timeline_frames: usize,
    character_frames: usize,
}

impl Frames {
    /// The x of the start of a character frame's slice.
    fn edge_x(&self, frame: usize) -> f32 {
        let timeline = frame as f64 * self.scale;
        self.left + self.width * (timeline / self.timeline_frames.max(1) as f64) as f32
    }

    /// The character frame under `x`, and the frame edge nearest it (for trimming).
    fn frame_at(&self, x: f32) -> (usize, usize) {
        let fraction = if self.width > 0.0 && x.is_finite() {
            f64::from(((x - self.left) / self.width).clamp(0.0, 1.0))
        } else {
            0.0
        };
        let position = fraction * self.timeline_frames as f64 / self.scale;
        let frame = (position.floor() as usize).min(self.character_frames.saturating_sub(1));
        let edge = (position.round() as usize).min(self.character_frames);
        (frame, edge)
    }
}

/// Draws the bars of the active character's contacts, if it has any.
pub fn show(ui: &mut Ui, session: &Session, commands: &mut Vec<Command>) {
    let Some(character) = session.active_character() else {
        return;
    };
    let Some(feet) = session.feet(character) else {
        return;
    };
    let state = &session.characters()[character];
    let rows = feet.contacts.feet.len();
    if rows == 0 {
        return;
    }
    let width = ui.available_width();
    let (outline, response) = ui.allocate_exact_size(
        vec2(width, ROW_HEIGHT * rows as f32),
        Sense::click_and_drag(),
    );
    let span = outline.shrink2(vec2(TRACK_MARGIN, 0.0));
    let clock = session.clock();
    let frames = Frames {
        left: span.left(),
        width: span.width(),
        scale: state.clip().motion.frame_time_secs() / session.frame_time_secs(),
        timeline_frames: clock.frame_count(),
        character_frames: state.document.frame_count(),
    };
    let place_at = |pointer: egui::Pos2| -> Option<Place> {
        if !outline.contains(pointer) {
            return None;
        }
        let foot = (((pointer.y - outline.top()) / ROW_HEIGHT) as usize).min(rows - 1);
        let (frame, _) = frames.frame_at(pointer.x);
        // Only the contacts within reach of the pointer: those ending at or after the frame
        // an end's reach to the left (the spans are in order and apart).
        let spans = &feet.contacts.feet[foot].spans;
        let (reach_from, _) = frames.frame_at(pointer.x - END_REACH);
        let (_, reach_to) = frames.frame_at(pointer.x + END_REACH);
        let first = spans.partition_point(|span| span.end < reach_from);
        let contact = spans[first..]
            .iter()
            .take_while(|span| span.start <= reach_to)
            .enumerate()
            .map(|(index, span)| (first + index, span))
            .find_map(|(index, contact)| {
                let (start_x, end_x) = (frames.edge_x(contact.start), frames.edge_x(contact.end));
                let id = ContactId { foot, span: index };
                if (pointer.x - start_x).abs() <= END_REACH {
                    Some((id, Some(End::Start)))
                } else if (pointer.x - end_x).abs() <= END_REACH {
                    Some((id, Some(End::End)))
                } else {
                    (start_x..=end_x).contains(&pointer.x).then_some((id, None))
                }
            });
        Some(Place {
            foot,
            frame,
            contact,
        })
    };
    let hovered = response.hover_pos().and_then(place_at);
    let drag_id = response.id.with("trimmed end");
    let dragging: Option<End> = ui.data(|data| data.get_temp(drag_id)).flatten();
    let name_of = |foot: usize| {
        state
            .document
            .joint_name(feet.contacts.feet[foot].joint)
            .unwrap_or_default()
            .to_owned()
    };
    let response = match hovered {
        Some(Place {
            contact: Some((_, Some(_))),
            ..
        }) => response.on_hover_cursor(CursorIcon::ResizeHorizontal),
        _ if dragging.is_some() => response.on_hover_cursor(CursorIcon::ResizeHorizontal),
        _ => response,
    };
    let response = match hovered {
        Some(place) => {
            let text = match place.contact.and_then(|(id, _)| Some((id, feet.span(id)?))) {
                Some((_, frames)) => format!(
                    "{} rests on frames {}–{}: click to select, drag an end to trim, \
                     right-click to delete",
                    name_of(place.foot),
                    frames.start,
                    frames.end.saturating_sub(1)
                ),
                None => format!(
                    "{}: no contact here (right-click to add one)",
                    name_of(place.foot)
                ),
            };
            response.on_hover_text(text)
        }
        None => response,
    };

    if response.drag_started_by(egui::PointerButton::Primary)
        && let Some(origin) = ui.input(|input| input.pointer.press_origin())
        && let Some(Place {
            contact: Some((id, Some(end))),
            ..
        }) = place_at(origin)
    {
        ui.data_mut(|data| data.insert_temp(drag_id, Some(end)));
        commands.push(
            FeetCommand::SelectContact {
                character,
                contact: Some(id),
            }
            .into(),
        );
    } else if let Some(end) = dragging {
        if let (Some(pointer), Some(id)) = (response.interact_pointer_pos(), feet.selected)
            && let Some(contact) = feet.span(id)
        {
            let (_, edge) = frames.frame_at(pointer.x);
            let trimmed = match end {
                End::Start => edge.min(contact.end.saturating_sub(1))..contact.end,
                End::End => contact.start..edge.max(contact.start + 1),
            };
            if trimmed != contact {
                commands.push(
                    FeetCommand::SetContactFrames {
                        character,
                        contact: id,
                        frames: trimmed,
                    }
                    .into(),
                );
            }
        }
        if response.drag_stopped() || !response.dragged() {
            ui.data_mut(|data| data.insert_temp::<Option<End>>(drag_id, None));
        }
    } else if response.clicked()
        && let Some(place) = response.interact_pointer_pos().and_then(place_at)
    {
        let contact = place.contact.map(|(id, _)| id);
        commands.push(FeetCommand::SelectContact { character, contact }.into());
        if let Some(start) = contact.and_then(|id| feet.span(id)).map(|span| span.start) {
            let timeline_frame = (start as f64 * frames.scale).round() as usize;
            commands.push(PlaybackCommand::SeekFrame(timeline_frame).into());
        }
    }

    let menu_id = response.id.with("contact menu");
    if response.secondary_clicked() {
        let place = response.interact_pointer_pos().and_then(place_at);
        ui.data_mut(|data| data.insert_temp(menu_id, place));
    }
    let menu_place: Option<Place> = ui.data(|data| data.get_temp(menu_id)).flatten();
    if let Some(place) = menu_place {
        response.context_menu(|ui| {
            ui.label(name_of(place.foot));
            match place.contact {
                Some((id, _)) => {
                    if ui.button("Delete this contact").clicked() {
                        commands.push(
                            FeetCommand::DeleteContact {
                                character,
                                contact: id,
                            }
                            .into(),
                        );
                        ui.close();
                    }
                }
                None => {
                    if ui.button("Add a contact here").clicked() {
                        let frame_time_secs = state.clip().motion.frame_time_secs();
                        let length = ((ADDED_CONTACT_SECS / frame_time_secs).round() as usize)
                            .max(feet.settings.min_frames.max(1));
                        commands.push(
                            FeetCommand::AddContact {
                                character,
                                foot: place.foot,
                                frames: place.frame..place.frame.saturating_add(length),
                            }
                            .into(),
                        );
                        ui.close();
                    }
                }
            }
        });
    }

    let painter = ui.painter_at(outline);
    let visuals = ui.visuals();
    painter.rect_filled(outline, 2.0, visuals.extreme_bg_color);
    for (foot, contacts) in feet.contacts.feet.iter().enumerate() {
        let top = outline.top() + foot as f32 * ROW_HEIGHT;
        let [r, g, b] = foot_color_srgb(foot);
        let color = Color32::from_rgb(r, g, b);
        let bar_of = |contact: &std::ops::Range<usize>| {
            let (start_x, end_x) = (frames.edge_x(contact.start), frames.edge_x(contact.end));
            Rect::from_min_max(
                pos2(start_x, top + 2.0),
                pos2(end_x.max(start_x + 1.0), top + ROW_HEIGHT - 2.0),
            )
        };
        // Contacts closer than a point join one bar, so that a long take paints at most a
        // bar per point of the track.
        let mut bar: Option<Rect> = None;
        for contact in &contacts.spans {
            let next = bar_of(contact);
            match &mut bar {
                Some(last) if next.left() <= last.right() + 1.0 => {
                    last.max.x = last.max.x.max(next.right());
                }
                _ => {
                    if let Some(done) = bar.replace(next) {
                        painter.rect_filled(done, 1.5, color);
                    }
                }
            }
        }
        if let Some(done) = bar {
            painter.rect_filled(done, 1.5, color);
        }
        if let Some(selected) = feet
            .selected
            .filter(|selected| selected.foot == foot)
            .and_then(|selected| contacts.spans.get(selected.span))
        {
            let [r, g, b] = SELECTED_CONTACT_SRGB;
            painter.rect_filled(bar_of(selected), 1.5, Color32::from_rgb(r, g, b));
        }
    }
    let x = frames.left
        + frames.width * (clock.frame() as f32 + 0.5) / clock.frame_count().max(1) as f32;
    painter.line_segment(
        [pos2(x, outline.top()), pos2(x, outline.bottom())],
        Stroke::new(1.0, Color32::from_rgb(255, 184, 13)),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn character_frames_map_across_a_timeline_at_another_rate() {
        // A 60 fps character on a 30 fps timeline of 100 frames: 200 of its frames.
        let frames = Frames {
            left: 10.0,
            width: 400.0,
            scale: 0.5,
            timeline_frames: 100,
            character_frames: 200,
        };
        assert_eq!(frames.edge_x(0), 10.0);
        assert_eq!(frames.edge_x(200), 410.0);
        assert_eq!(frames.edge_x(100), 210.0);
        assert_eq!(frames.frame_at(210.0).1, 100);
        assert_eq!(frames.frame_at(409.0).0, 199);
        assert_eq!(frames.frame_at(9999.0), (199, 200));
    }
}

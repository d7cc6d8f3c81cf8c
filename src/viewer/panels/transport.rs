//! The transport bar at the bottom: play, step, loop and speed, the timeline with the active
//! character's keys, and the status line.

use egui::Ui;

use crate::session::{CentreMoved, Command, PlaybackCommand, Session};
use crate::viewer::panels::{FrameInfo, Interface};
use crate::viewer::{contact_bars, timeline};

impl Interface {
    /// The transport bar: buttons, speed, the timeline and the status line.
    pub(super) fn transport_ui(
        &mut self,
        ui: &mut Ui,
        session: &Session,
        info: &FrameInfo,
        commands: &mut Vec<Command>,
    ) {
        egui::Panel::bottom("transport").show(ui, |ui| {
            ui.add_space(4.0);
            let clock = &session.clock();
            ui.horizontal_wrapped(|ui| {
                if ui.button("⏮").on_hover_text("First frame (Home)").clicked() {
                    commands.push(PlaybackCommand::JumpToStart.into());
                }
                if ui
                    .button("◀|")
                    .on_hover_text("One frame back (,)")
                    .clicked()
                {
                    commands.push(PlaybackCommand::StepFrames(-1).into());
                }
                let play_label = if clock.is_playing() {
                    "⏸ Pause"
                } else {
                    "▶ Play"
                };
                if ui
                    .add(egui::Button::new(play_label).min_size(egui::vec2(72.0, 0.0)))
                    .on_hover_text("Play or pause (Space)")
                    .clicked()
                {
                    commands.push(PlaybackCommand::TogglePlaying.into());
                }
                if ui
                    .button("|▶")
                    .on_hover_text("One frame forward (.)")
                    .clicked()
                {
                    commands.push(PlaybackCommand::StepFrames(1).into());
                }
                if ui.button("⏭").on_hover_text("Last frame (End)").clicked() {
                    commands.push(PlaybackCommand::JumpToEnd.into());
                }
                let mut looping = clock.is_looping();
                if ui.toggle_value(&mut looping, "🔁 Loop").changed() {
                    commands.push(PlaybackCommand::SetLooping(looping).into());
                }
                ui.separator();
                ui.label("Speed");
                if ui.small_button("−").on_hover_text("Slower ([)").clicked() {
                    commands.push(PlaybackCommand::StepSpeed(-1).into());
                }
                let mut speed = clock.speed();
                let slider = egui::Slider::new(&mut speed, 0.1..=4.0)
                    .logarithmic(true)
                    .max_decimals(2)
                    .suffix("×");
                if ui.add(slider).changed() {
                    commands.push(PlaybackCommand::SetSpeed(speed).into());
                }
                if ui.small_button("+").on_hover_text("Faster (])").clicked() {
                    commands.push(PlaybackCommand::StepSpeed(1).into());
                }
                if ui.small_button("1×").clicked() {
                    commands.push(PlaybackCommand::SetSpeed(1.0).into());
                }
                ui.separator();
                range_buttons_ui(ui, session, commands);
            });
            let mut markers = key_markers(session);
            markers.graph_span = self.graph_editor.timeline_span(session);
            timeline::show(
                ui,
                clock.frame(),
                clock.frame_count(),
                clock.range(),
                &markers,
                commands,
            );
            contact_bars::show(ui, session, commands);
            crate::viewer::compare_panel::plot(ui, session, commands);
            ui.horizontal_wrapped(|ui| {
                ui.label(status_line(session, info));
                if let Some(note) = orbit_centre_note(session) {
                    ui.label(egui::RichText::new(note).strong());
                }
            });
        });
    }
}

/// What the status line says when the centre of rotation is off the vertical axis through
/// the origin (the arrow keys then orbit about it), and how to bring it back.
pub fn orbit_centre_note(session: &Session) -> Option<&'static str> {
    match session.camera().centre_moved()? {
        CentreMoved::Follow => {
            Some("· orbiting about the followed joint, not the origin (Follow off to return)")
        }
        CentreMoved::Pan => Some("· orbit centre panned off the origin (F to return)"),
    }
}

/// The playback range's buttons: the in and out points at the frame shown, and clearing it.
fn range_buttons_ui(ui: &mut Ui, session: &Session, commands: &mut Vec<Command>) {
    let clock = session.clock();
    ui.label("Range");
    if ui
        .small_button("In")
        .on_hover_text("Play from the frame shown (I)")
        .clicked()
    {
        commands.push(PlaybackCommand::SetRangeStartHere.into());
    }
    if ui
        .small_button("Out")
        .on_hover_text("Play up to the frame shown (O)")
        .clicked()
    {
        commands.push(PlaybackCommand::SetRangeEndHere.into());
    }
    if let Some(range) = clock.range() {
        ui.weak(format!("{}–{}", range.first, range.last));
    }
    if ui
        .add_enabled(clock.range().is_some(), egui::Button::new("Clear").small())
        .on_hover_text("Play the whole clip")
        .clicked()
    {
        commands.push(PlaybackCommand::ClearRange.into());
    }
}

/// The most key markers the timeline shows of each kind (dim and bright).
const MARKER_SPANS: usize = 2048;

/// The active character's keys on the timeline (in the timeline's frames): the selected
/// joint's bright, the others' dim.
pub fn key_markers(session: &Session) -> timeline::KeyTrack {
    let Some(character) = session.active_character() else {
        return timeline::KeyTrack::default();
    };
    let state = &session.characters()[character];
    let scale = state.clip().motion.frame_time_secs() / session.frame_time_secs();
    let marker = |key_frame: usize, selected: bool| timeline::KeyMarker {
        frame: (key_frame as f64 * scale).round() as usize,
        key_frame,
        selected,
    };
    let selected_joint = session
        .draw()
        .selected
        .filter(|(index, _)| *index == character)
        .map(|(_, joint)| joint);
    // However dense the keys (a filter keys every frame), a marker per span of the clip at
    // most: more than a track has points.
    let document = &state.document;
    let selected_frames: std::collections::BTreeSet<usize> = selected_joint
        .map(|joint| {
            let skeleton = document.skeleton();
            let first = skeleton.first_channel(joint);
            let count = skeleton
                .joints()
                .get(joint.index())
                .map_or(0, |joint| joint.channels.len());
            document.keyed_frames_in_spans(first..first + count, MARKER_SPANS)
        })
        .unwrap_or_default()
        .into_iter()
        .collect();
    let mut markers: Vec<timeline::KeyMarker> = document
        .keyed_frames_in_spans(0..document.channel_count(), MARKER_SPANS)
        .into_iter()
        .filter(|frame| !selected_frames.contains(frame))
        .map(|frame| marker(frame, false))
        .collect();
    markers.extend(selected_frames.into_iter().map(|frame| marker(frame, true)));
    timeline::KeyTrack {
        markers,
        character,
        selected_joint,
        key_frames_per_frame: if scale > 0.0 { 1.0 / scale } else { 1.0 },
        dragging: session
            .key_drag()
            .is_some_and(|drag| drag.character == character),
        graph_span: None,
    }
}

/// `walk.bvh · frame 12 / 360 · 0.20 s / 6.00 s · 60 fps data · 1×` when still; while
/// playing it adds the frames of data shown per second (`· 6 fps shown` at 0.1×), and while
/// something moves the drawing rate (`· 58 fps render`).
pub fn status_line(session: &Session, info: &FrameInfo) -> String {
    let clock = &session.clock();
    let names: Vec<&str> = session
        .characters()
        .iter()
        .map(|character| character.name.as_str())
        .collect();
    let names = if names.is_empty() {
        "no file".to_owned()
    } else {
        names.join(", ")
    };
    let data_fps = 1.0 / clock.frame_time_secs();
    let mut line = format!(
        "{names} · frame {} / {} · {:.2} s / {:.2} s · {} data",
        clock.frame(),
        clock.frame_count(),
        clock.time_secs(),
        clock.duration_secs(),
        crate::motion::frame_rate_text(clock.frame_time_secs()),
    );
    if clock.is_playing() {
        line.push_str(&format!(
            " · {} fps shown",
            shown_rate(data_fps * clock.speed())
        ));
    }
    if let Some(render_fps) = info.render_fps {
        line.push_str(&format!(" · {render_fps:.0} fps render"));
    }
    line.push_str(&format!(" · {}×", (clock.speed() * 100.0).round() / 100.0));
    if let Some(feet) = feet_summary(session) {
        line.push_str(" · ");
        line.push_str(&feet);
    }
    line
}

/// The active character's feet, once contacts are found: how many, and how much they slide
/// (the mean over the feet, as a share of the height per second), before and after the last
/// fix.
pub fn feet_summary(session: &Session) -> Option<String> {
    let character = session.active_character()?;
    let feet = session.feet(character)?;
    let height = feet.contacts.height;
    let mean_share = |speeds: &mut dyn Iterator<Item = f32>| {
        let (sum, count) = speeds.fold((0.0, 0usize), |(sum, count), speed| {
            (sum + speed, count + 1)
        });
        if count == 0 || height <= 0.0 {
            0.0
        } else {
            100.0 * sum / count as f32 / height
        }
    };
    let mut text = format!(
        "feet: {} contacts, sliding {:.2} %/s",
        feet.contact_count(),
        mean_share(&mut feet.contacts.feet.iter().map(|foot| foot.sliding))
    );
    if let Some(report) = session.last_cleanup(character) {
        text.push_str(&format!(
            ", {:.2} %/s after the fix",
            mean_share(&mut report.feet.iter().map(|foot| foot.sliding_after))
        ));
    }
    Some(text)
}

/// A rate of frames shown per second: whole above 10, one decimal below (`3`, `2.5`, `0.8`).
fn shown_rate(per_sec: f64) -> String {
    if per_sec >= 10.0 {
        format!("{per_sec:.0}")
    } else {
        let tenths = (per_sec * 10.0).round() / 10.0;
        format!("{tenths}")
    }
}

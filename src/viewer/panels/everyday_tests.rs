//! Interface tests of the everyday details: which character the Edit panel edits and says it
//! does, the hierarchy tree's scrolling, the file dialogs, the save notice and a narrow window.

use std::path::PathBuf;

use super::*;
use crate::demo::demo_clip;
use crate::edit::EditCommand;
use crate::motion::JointId;
use crate::session::{
    CharactersCommand, EditingCommand, NewCharacter, PlaybackCommand, SelectionCommand,
};
use crate::viewer::export::AnimationFormat;

/// An interface on one egui context, run frame by frame on a screen of a given size.
pub(super) struct Screen {
    pub(super) context: egui::Context,
    pub(super) interface: Interface,
    size: egui::Vec2,
    time_secs: f64,
}

/// What one frame painted: each text with its rectangle, each filled rectangle with its
/// colour, the lines' bounding rectangles, and the view's rectangle.
pub(super) struct Painted {
    /// Each text's whole (not elided) text and its rectangle.
    pub(super) texts: Vec<(String, egui::Rect)>,
    /// Each text as it shows.
    pub(super) shown: Vec<ShownText>,
    pub(super) filled: Vec<(egui::Color32, egui::Rect)>,
    pub(super) lines: Vec<egui::Rect>,
    pub(super) viewport: egui::Rect,
    pub(super) requests: Vec<Request>,
}

/// A text as it shows: the characters drawn (a text cut short ends in `…`), where, and the
/// rectangle it is clipped to.
#[derive(Clone, Debug)]
pub(super) struct ShownText {
    /// The whole text, before any was cut.
    pub(super) whole: String,
    pub(super) text: String,
    pub(super) rect: egui::Rect,
    pub(super) clip: egui::Rect,
}

impl ShownText {
    /// The part of it that can be seen.
    pub(super) fn visible(&self) -> egui::Rect {
        self.rect.intersect(self.clip)
    }
}

impl Painted {
    pub(super) fn find(&self, text: &str) -> Option<egui::Rect> {
        self.texts
            .iter()
            .find(|(painted, _)| painted == text)
            .map(|(_, rect)| *rect)
    }

    pub(super) fn contains(&self, text: &str) -> bool {
        self.texts.iter().any(|(painted, _)| painted.contains(text))
    }
}

impl Screen {
    pub(super) fn new(width: f32, height: f32) -> Screen {
        Screen {
            context: egui::Context::default(),
            interface: Interface::new(None, true, 230.0),
            size: egui::vec2(width, height),
            time_secs: 0.0,
        }
    }

    /// One frame a tenth of a second after the last, over `events`.
    pub(super) fn frame(&mut self, session: &Session, events: Vec<egui::Event>) -> Painted {
        self.time_secs += 0.1;
        let input = egui::RawInput {
            time: Some(self.time_secs),
            ..super::tests::sized_screen_input(self.size, events)
        };
        let mut requests = Vec::new();
        let mut viewport = egui::Rect::NOTHING;
        let interface = &mut self.interface;
        let mut output = self.context.run_ui(input, |ui| {
            viewport = interface.show(ui, session, &FrameInfo::default(), &[], &mut requests);
        });
        output.textures_delta.clear();
        let mut texts = Vec::new();
        let mut shown = Vec::new();
        let mut filled = Vec::new();
        let mut lines = Vec::new();
        let mut shapes: Vec<(egui::Shape, egui::Rect)> = output
            .shapes
            .into_iter()
            .map(|clipped| (clipped.shape, clipped.clip_rect))
            .collect();
        while let Some((shape, clip)) = shapes.pop() {
            match shape {
                egui::Shape::Vec(inner) => {
                    shapes.extend(inner.into_iter().map(|shape| (shape, clip)));
                }
                egui::Shape::Text(text) => {
                    let rect = text.visual_bounding_rect();
                    texts.push((text.galley.text().to_owned(), rect));
                    let rows: Vec<String> = text.galley.rows.iter().map(|row| row.text()).collect();
                    shown.push(ShownText {
                        whole: text.galley.text().to_owned(),
                        text: rows.join("\n"),
                        rect,
                        clip,
                    });
                }
                egui::Shape::Rect(rect) => filled.push((rect.fill, rect.rect)),
                egui::Shape::LineSegment { points, .. } => {
                    lines.push(egui::Rect::from_two_pos(points[0], points[1]));
                }
                _ => {}
            }
        }
        Painted {
            texts,
            shown,
            filled,
            lines,
            viewport,
            requests,
        }
    }

    /// A click at the middle of `rect`.
    pub(super) fn click(&mut self, session: &Session, rect: egui::Rect) -> Painted {
        let at = rect.center();
        let button = |pressed| egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        };
        self.frame(session, vec![egui::Event::PointerMoved(at)]);
        self.frame(session, vec![button(true), button(false)])
    }
}

/// A key pressed (or let go) with no modifiers.
pub(super) fn key(key: egui::Key, pressed: bool) -> egui::Event {
    egui::Event::Key {
        key,
        physical_key: None,
        pressed,
        repeat: false,
        modifiers: egui::Modifiers::NONE,
    }
}

/// The demo walk as `walk.bvh`, its feet's contacts found.
pub(super) fn walk_with_contacts() -> Session {
    let mut session = Session::new(vec![character("walk.bvh", None)], 1.5);
    session.apply(crate::session::FeetCommand::FindContacts {
        character: 0,
        settings: Default::default(),
    });
    session
}

/// Fixes the foot sliding of `session`'s first character, every foot over the whole clip.
pub(super) fn fix_all_feet(session: &mut Session) {
    session.apply(crate::session::FeetCommand::FixSliding {
        character: 0,
        fix: crate::session::FixSliding {
            feet: None,
            frames: None,
            settings: Default::default(),
        },
    });
}

pub(super) fn character(name: &str, path: Option<PathBuf>) -> NewCharacter {
    NewCharacter {
        path,
        ..NewCharacter::without_file(name, demo_clip())
    }
}

/// Two characters, the second edited (a key on its forearm) and active.
fn second_edited() -> Session {
    let mut session = Session::new(
        vec![character("walk.bvh", None), character("run.bvh", None)],
        1.5,
    );
    let skeleton = &session.characters()[1].clip().skeleton;
    let arm = skeleton.find("LeftForeArm").expect("a forearm");
    let channel = skeleton.first_channel(arm);
    session.apply(SelectionCommand::SelectJoint(Some((1, arm))));
    session.apply(EditingCommand::Edit {
        character: 1,
        command: EditCommand::SetKey {
            channel,
            frame: 0,
            value: 25.0,
            interpolation: crate::edit::Interpolation::Smooth,
        },
    });
    session.apply(SelectionCommand::SelectJoint(None));
    session
}

#[test]
fn the_edit_panel_names_the_character_it_edits_and_the_list_marks_unsaved_ones() {
    let session = second_edited();
    assert_eq!(session.active_character(), Some(1));
    let mut screen = Screen::new(1280.0, 800.0);
    screen.frame(&session, Vec::new());
    let painted = screen.frame(&session, Vec::new());
    let edit = painted.find("Edit").expect("the Edit heading");
    // The heading names the character edited, with its colour swatch and unsaved mark.
    let named = painted
        .texts
        .iter()
        .find(|(text, rect)| {
            text == "■ run.bvh •" && (rect.center().y - edit.center().y).abs() < 12.0
        })
        .map(|(_, rect)| *rect);
    assert!(named.is_some(), "{:?}", painted.texts);
    // The characters panel marks the unsaved one and not the other.
    assert!(painted.find("run.bvh •").is_some());
    assert!(painted.find("walk.bvh").is_some());
    assert!(!painted.contains("walk.bvh •"));
    // Clicking the first's name in the characters panel makes it the one edited.
    let walk = painted.find("walk.bvh").expect("the first's name");
    let painted = screen.click(&session, walk);
    assert!(
        painted.requests.contains(&Request::Session(
            SelectionCommand::SetActiveCharacter(0).into()
        )),
        "{:?}",
        painted.requests
    );
}

#[test]
fn the_tree_scrolls_to_a_joint_picked_in_the_view_and_a_new_file_starts_at_the_top() {
    let chain = super::tests::chain_character;
    let mut session = Session::new(vec![chain(400)], 1.5);
    let mut screen = Screen::new(1280.0, 800.0);
    let painted = screen.frame(&session, Vec::new());
    assert!(painted.find("J0").is_some());
    assert!(painted.find("J300").is_none(), "deep in a closed branch");
    // A pick in the view selects a joint far down (and inside a branch that starts closed).
    session.apply(SelectionCommand::SelectJoint(Some((0, JointId(300)))));
    screen.frame(&session, Vec::new());
    let painted = screen.frame(&session, Vec::new());
    assert!(
        painted.find("J300").is_some(),
        "the picked joint is in view: {:?}",
        painted
            .texts
            .iter()
            .map(|(text, _)| text)
            .collect::<Vec<_>>()
    );
    assert!(painted.find("J0").is_none(), "scrolled down to it");
    // A new file starts at its top.
    let session = Session::new(vec![chain(400)], 1.5);
    screen.frame(&session, Vec::new());
    let painted = screen.frame(&session, Vec::new());
    assert!(
        painted.find("J0").is_some(),
        "a new file's tree starts at the top"
    );
}

#[test]
fn file_dialogs_start_in_the_files_folder_with_their_purpose_and_name() {
    let folder = tempfile::tempdir().expect("a folder");
    let walk = folder.path().join("walk.bvh");
    let mut session = Session::new(vec![character("walk.bvh", Some(walk.clone()))], 1.5);
    session.apply(CharactersCommand::CreateCharacter {
        template: crate::edit::Template::Humanoid,
        timing: crate::edit::Timing::default(),
        replace: false,
    });
    let mut screen = Screen::new(1280.0, 800.0);
    let painted = screen.frame(&session, Vec::new());
    let add = painted.find("Add file…").expect("the Add file button");
    screen.click(&session, add);
    let config = screen.interface.dialog.config_mut();
    assert_eq!(
        config.title.as_deref(),
        Some("Add BVH files as more characters")
    );
    assert_eq!(config.initial_directory, folder.path());
    // Save As of the new character (the one edited) suggests its name, in the folder of
    // the other file on stage.
    assert_eq!(session.active_character(), Some(1));
    screen.interface.save_as(&session);
    let config = screen.interface.save_dialog.config_mut();
    assert_eq!(config.default_file_name, "new humanoid.bvh");
    assert_eq!(config.initial_directory, folder.path());
    // Save As of a character read from a file suggests that file's name.
    session.apply(SelectionCommand::SetActiveCharacter(0));
    screen.interface.save_as(&session);
    assert_eq!(
        screen.interface.save_dialog.config_mut().default_file_name,
        "walk.bvh"
    );
}

#[test]
fn export_video_asks_where_beside_the_file_and_sends_a_video_request() {
    let folder = tempfile::tempdir().expect("a folder");
    let walk = folder.path().join("walk.bvh");
    let session = Session::new(vec![character("walk.bvh", Some(walk))], 1.5);
    let mut screen = Screen::new(1280.0, 800.0);
    let painted = screen.frame(&session, Vec::new());
    assert!(painted.find("Export GIF…").is_some());
    let button = painted
        .find("Export video…")
        .expect("Export video… beside Export GIF…");
    screen.click(&session, button);
    let config = screen.interface.video_dialog.config_mut();
    assert_eq!(
        config.title.as_deref(),
        Some("Export a video of the playback range")
    );
    assert_eq!(config.default_file_name, "walk.mp4");
    assert_eq!(config.initial_directory, folder.path());
    // The dialog's Save (once it has read the folder) asks for a video at the name suggested.
    let mut save = None;
    for _ in 0..50 {
        save = screen.frame(&session, Vec::new()).find("📥  Save");
        if save.is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let painted = screen.click(&session, save.expect("the dialog's Save button"));
    assert_eq!(
        painted.requests,
        vec![Request::App(AppRequest::Export {
            path: folder.path().join("walk.mp4"),
            format: AnimationFormat::Video,
        })]
    );
}

#[test]
fn a_finished_save_shows_a_notice_for_a_few_seconds() {
    let session = second_edited();
    let mut screen = Screen::new(1280.0, 800.0);
    screen
        .interface
        .show_notice("Saved run.bvh to /takes/run.bvh".to_owned());
    // A new area is laid out unseen on its first frame.
    screen.frame(&session, Vec::new());
    let painted = screen.frame(&session, Vec::new());
    assert!(painted.find("Saved run.bvh to /takes/run.bvh").is_some());
    for _ in 0..45 {
        screen.frame(&session, Vec::new());
    }
    let painted = screen.frame(&session, Vec::new());
    assert!(!painted.contains("Saved run.bvh"));
    assert_eq!(screen.interface.notice(), None);
}

#[test]
fn at_900_by_600_the_bar_does_not_overlap_and_the_view_keeps_half_the_window() {
    let session = second_edited();
    let mut screen = Screen::new(900.0, 600.0);
    screen.frame(&session, Vec::new());
    let painted = screen.frame(&session, Vec::new());
    assert!(
        painted.viewport.width() >= 450.0,
        "the view is {} wide",
        painted.viewport.width()
    );
    let follow = painted.find("Follow").expect("Follow");
    let controls = painted.find("Controls").expect("Controls");
    assert!(!follow.intersects(controls), "{follow:?} {controls:?}");
    for (text, rect) in &painted.texts {
        if rect.top() < painted.viewport.top() {
            assert!(
                rect.right() <= 900.5,
                "{text:?} runs off the bar at {rect:?}"
            );
        }
    }
    // Both panels are still there, narrower.
    assert!(painted.contains("Characters"));
    assert!(painted.find("walk.bvh").is_some(), "the characters panel");
    // At 640 x 420 the bars wrap rather than run off the window.
    let mut screen = Screen::new(640.0, 420.0);
    screen.frame(&session, Vec::new());
    let painted = screen.frame(&session, Vec::new());
    for (text, rect) in &painted.texts {
        let in_a_bar =
            rect.top() < painted.viewport.top() || rect.top() > painted.viewport.bottom();
        if in_a_bar {
            assert!(
                rect.right() <= 640.5,
                "{text:?} runs off the window at {rect:?}"
            );
        }
    }
    assert!(
        painted.find("Clear").is_some(),
        "the range buttons are on screen"
    );
    // Narrower still, the characters panel folds away before the view gets smaller.
    let mut screen = Screen::new(700.0, 500.0);
    screen.frame(&session, Vec::new());
    let painted = screen.frame(&session, Vec::new());
    assert!(painted.viewport.width() >= 350.0, "{:?}", painted.viewport);
}

#[test]
fn side_panels_shrink_then_fold_to_leave_the_view_half_the_window() {
    // Wide: both as they are.
    let wide = SidePanelLimits::for_window(1600.0, Some(230.0), Some(390.0));
    assert_eq!(wide.characters_max_width, Some(800.0 - 390.0));
    assert!(wide.editor_max_width >= 390.0);
    // The characters panel gives way first...
    let narrower = SidePanelLimits::for_window(1200.0, Some(230.0), Some(390.0));
    assert_eq!(narrower.characters_max_width, Some(210.0));
    // ...down to its narrowest, then the Edit panel.
    let narrow = SidePanelLimits::for_window(900.0, Some(230.0), Some(390.0));
    assert_eq!(narrow.editor_max_width, 300.0);
    assert_eq!(narrow.characters_max_width, Some(150.0));
    // Too narrow for both: the characters panel folds away.
    let folded = SidePanelLimits::for_window(700.0, Some(230.0), Some(390.0));
    assert_eq!(folded.characters_max_width, None);
    assert!(folded.characters_folded);
    assert_eq!(folded.editor_max_width, 350.0);
    let alone = SidePanelLimits::for_window(700.0, Some(230.0), None);
    assert_eq!(alone.characters_max_width, Some(350.0));
}

#[test]
fn with_characters_at_other_rates_the_inspector_says_whose_frame_it_shows() {
    let mut half_rate = character("run.bvh", None);
    half_rate
        .clip
        .motion
        .set_frame_time_secs(2.0 / 60.0)
        .expect("a frame time");
    let mut session = Session::new(vec![character("walk.bvh", None), half_rate], 1.5);
    session.apply(PlaybackCommand::SeekFrame(48));
    session.apply(SelectionCommand::SelectJoint(Some((1, JointId::ROOT))));
    let mut screen = Screen::new(1280.0, 800.0);
    screen.frame(&session, Vec::new());
    let painted = screen.frame(&session, Vec::new());
    assert!(
        painted.find("Frame 24 of run.bvh (timeline 48)").is_some(),
        "{:?}",
        painted
            .texts
            .iter()
            .map(|(text, _)| text)
            .collect::<Vec<_>>()
    );
    // At the timeline's own rate it is just the frame.
    session.apply(SelectionCommand::SelectJoint(Some((0, JointId::ROOT))));
    let painted = screen.frame(&session, Vec::new());
    assert!(painted.find("Frame 48").is_some());
}

#[test]
fn dragging_the_ik_grip_reaches_the_foot_across_the_view_as_one_undo_step() {
    let mut session = Session::new(vec![character("walk.bvh", None)], 1.5);
    let foot = session.characters()[0]
        .clip()
        .skeleton
        .find("LeftFoot")
        .expect("a foot");
    session.apply(SelectionCommand::SelectJoint(Some((0, foot))));
    session.apply(EditingCommand::SetHandleMode(
        crate::session::HandleMode::Ik,
    ));
    let mut screen = Screen::new(1280.0, 800.0);
    let viewport = screen.frame(&session, Vec::new()).viewport;
    session.update_poses();
    session.scene_view(viewport.width() / viewport.height());
    let size = glam::Vec2::new(viewport.width(), viewport.height());
    let handle = session.ik_handle(size).expect("the IK handle on the foot");
    assert_eq!(handle.bones(), 2, "a leg: thigh and shin");
    let grip = handle.grip_px().expect("in view");
    let at = |px: glam::Vec2| egui::pos2(viewport.left() + px.x, viewport.top() + px.y);
    let button = |pos: egui::Pos2, pressed| egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    };
    let mut requests = Vec::new();
    requests.extend(
        screen
            .frame(&session, vec![egui::Event::PointerMoved(at(grip))])
            .requests,
    );
    requests.extend(
        screen
            .frame(&session, vec![button(at(grip), true)])
            .requests,
    );
    for step in 1..=6 {
        let pointer = at(grip + glam::Vec2::new(0.0, -6.0 * step as f32));
        requests.extend(
            screen
                .frame(&session, vec![egui::Event::PointerMoved(pointer)])
                .requests,
        );
    }
    let end = at(grip + glam::Vec2::new(0.0, -36.0));
    requests.extend(screen.frame(&session, vec![button(end, false)]).requests);
    let commands: Vec<Command> = requests
        .into_iter()
        .filter_map(|request| match request {
            Request::Session(command) => Some(command),
            Request::App(_) => None,
        })
        .collect();
    let reaches = commands
        .iter()
        .filter(|command| {
            matches!(
                command,
                Command::Editing(EditingCommand::Reach { bones: 2, .. })
            )
        })
        .count();
    assert!(reaches >= 3, "{commands:?}");
    assert!(matches!(
        commands.first(),
        Some(Command::Editing(EditingCommand::BeginEditGroup(0)))
    ));
    assert!(matches!(
        commands.last(),
        Some(Command::Editing(EditingCommand::EndEditGroup(0)))
    ));
    // Carried out, the foot rose on the screen by the drag, and K keys it as one step.
    let before = session.characters()[0].pose().world_from_joint[foot.index()].translation;
    for command in commands {
        session.apply(command);
    }
    session.update_poses();
    let after = session.characters()[0].pose().world_from_joint[foot.index()].translation;
    assert!(after.y > before.y + 1.0, "{before} to {after}");
    let shown = session
        .ik_handle(size)
        .expect("still")
        .grip_px()
        .expect("in view");
    assert!(
        shown.distance(grip + glam::Vec2::new(0.0, -36.0)) < 2.0,
        "the foot follows the pointer: {shown} for {}",
        grip + glam::Vec2::new(0.0, -36.0)
    );
    session.apply(EditingCommand::KeyTweaks);
    assert!(session.has_unsaved_edits());
    session.apply(EditingCommand::Undo);
    assert!(!session.has_unsaved_edits());
    // [ and ] change the chain while the IK handle is on.
    session.apply(EditingCommand::StepChainOrSpeed(1));
    assert_eq!(session.ik_bones(), 3);
    assert_eq!(session.clock().speed(), 1.0);
    session.apply(SelectionCommand::SelectJoint(None));
    session.apply(EditingCommand::StepChainOrSpeed(1));
    assert_eq!(session.ik_bones(), 3, "no joint: the speed");
    assert!(session.clock().speed() > 1.0);
}

/// The first text painted that starts with `start`, and its rectangle.
fn text_starting(painted: &Painted, start: &str) -> Option<(String, egui::Rect)> {
    painted
        .texts
        .iter()
        .find(|(text, _)| text.starts_with(start))
        .cloned()
}

/// The `SetFalloff` commands among `requests`.
fn falloffs_set(requests: &[Request]) -> Vec<crate::edit::Falloff> {
    requests
        .iter()
        .filter_map(|request| match request {
            Request::Session(Command::Editing(EditingCommand::Edit {
                command: EditCommand::SetFalloff(falloff),
                ..
            })) => Some(*falloff),
            _ => None,
        })
        .collect()
}

#[test]
fn the_falloff_is_edited_in_seconds_beside_the_frames_it_reaches_in_the_clip() {
    use crate::edit::Falloff;
    let mut session = Session::new(vec![character("walk.bvh", None)], 1.5);
    let mut screen = Screen::new(1280.0, 800.0);
    screen.frame(&session, Vec::new());
    let painted = screen.frame(&session, Vec::new());
    // A new document fades over 0.2 s: 12 frames of the demo's 60 fps.
    let (_, field) = text_starting(&painted, "0.200").expect("the falloff's time");
    assert!(painted.find("12 frames").is_some());
    // A time typed into the field is set in seconds once, when Enter ends the typing.
    screen.click(&session, field);
    let typed = screen.frame(&session, vec![egui::Event::Text("0.5".to_owned())]);
    assert!(
        falloffs_set(&typed.requests).is_empty(),
        "{:?}",
        typed.requests
    );
    let enter = |pressed| egui::Event::Key {
        key: egui::Key::Enter,
        physical_key: None,
        pressed,
        repeat: false,
        modifiers: egui::Modifiers::NONE,
    };
    let entered = screen.frame(&session, vec![enter(true), enter(false)]);
    assert_eq!(falloffs_set(&entered.requests), [Falloff::Seconds(0.5)]);
    for request in entered.requests {
        if let Request::Session(command) = request {
            session.apply(command);
        }
    }
    let painted = screen.frame(&session, Vec::new());
    assert!(text_starting(&painted, "0.500").is_some());
    assert!(painted.find("30 frames").is_some());
    // The same time at 120 fps (a Frame Time change) reaches twice the frames.
    session.apply(EditingCommand::Edit {
        character: 0,
        command: EditCommand::SetFrameTime(1.0 / 120.0),
    });
    let painted = screen.frame(&session, Vec::new());
    assert!(text_starting(&painted, "0.500").is_some());
    assert!(painted.find("60 frames").is_some());
    // Hold keeps the change, and the frames go.
    let hold = painted.find("Hold").expect("the Hold box");
    let clicked = screen.click(&session, hold);
    assert_eq!(falloffs_set(&clicked.requests), [Falloff::Hold]);
    session.apply(EditingCommand::Edit {
        character: 0,
        command: EditCommand::SetFalloff(Falloff::Hold),
    });
    let painted = screen.frame(&session, Vec::new());
    assert!(painted.find("60 frames").is_none());
}

#[test]
fn the_ik_chain_has_a_root_box_and_says_when_only_the_root_is_above() {
    let mut session = Session::new(vec![character("walk.bvh", None)], 1.5);
    let skeleton = session.characters()[0].clip().skeleton.clone();
    let knee = skeleton.find("LeftLeg").expect("a knee");
    session.apply(SelectionCommand::SelectJoint(Some((0, knee))));
    session.apply(EditingCommand::SetHandleMode(
        crate::session::HandleMode::Ik,
    ));
    let mut screen = Screen::new(1280.0, 800.0);
    screen.frame(&session, Vec::new());
    let painted = screen.frame(&session, Vec::new());
    assert!(!painted.contains("tick Root"), "a knee has a thigh to turn");
    let root_box = painted.find("Root").expect("the Root box");
    let clicked = screen.click(&session, root_box);
    assert!(
        clicked.requests.contains(&Request::Session(
            EditingCommand::SetIkIncludesRoot(true).into()
        )),
        "{:?}",
        clicked.requests
    );
    // A thigh has only the root above it.
    let thigh = skeleton.find("LeftUpLeg").expect("a thigh");
    session.apply(SelectionCommand::SelectJoint(Some((0, thigh))));
    let painted = screen.frame(&session, Vec::new());
    assert!(
        painted
            .find("Only the root is above it: tick Root to turn it")
            .is_some(),
        "{:?}",
        painted.texts
    );
    session.apply(EditingCommand::SetIkIncludesRoot(true));
    let painted = screen.frame(&session, Vec::new());
    assert!(!painted.contains("tick Root"));
}

/// The session commands among `requests`.
pub(super) fn session_commands(requests: Vec<Request>) -> Vec<Command> {
    requests
        .into_iter()
        .filter_map(|request| match request {
            Request::Session(command) => Some(command),
            Request::App(_) => None,
        })
        .collect()
}

#[test]
fn contact_bars_select_a_contact_on_a_click_and_trim_it_by_a_dragged_end() {
    use crate::session::{ContactId, FeetCommand, foot_color_srgb};
    let mut session = Session::new(vec![character("walk.bvh", None)], 1.5);
    session.apply(FeetCommand::FindContacts {
        character: 0,
        settings: Default::default(),
    });
    let mut screen = Screen::new(1280.0, 800.0);
    screen.frame(&session, Vec::new());
    let painted = screen.frame(&session, Vec::new());
    let [r, g, b] = foot_color_srgb(0);
    let mut bars: Vec<egui::Rect> = painted
        .filled
        .iter()
        .filter(|(color, _)| *color == egui::Color32::from_rgb(r, g, b))
        .map(|(_, rect)| *rect)
        .collect();
    bars.sort_by(|a, b| a.left().total_cmp(&b.left()));
    let spans = session.feet(0).expect("contacts").contacts.feet[0]
        .spans
        .clone();
    assert_eq!(
        bars.len(),
        spans.len(),
        "one bar per contact of the left foot"
    );
    // A click in the middle of the second bar selects that contact and goes to its start.
    let painted = screen.click(&session, bars[1]);
    let commands = session_commands(painted.requests);
    let second = ContactId { foot: 0, span: 1 };
    assert!(
        commands.contains(&Command::Feet(FeetCommand::SelectContact {
            character: 0,
            contact: Some(second),
        })),
        "{commands:?}"
    );
    assert!(commands.contains(&PlaybackCommand::SeekFrame(spans[1].start).into()));
    for command in commands {
        session.apply(command);
    }
    // Dragging its end to the left trims it.
    let end = egui::pos2(bars[1].right() - 1.0, bars[1].center().y);
    let button = |pos: egui::Pos2, pressed| egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    };
    let mut requests = screen
        .frame(&session, vec![egui::Event::PointerMoved(end)])
        .requests;
    requests.extend(screen.frame(&session, vec![button(end, true)]).requests);
    let to = end - egui::vec2(bars[1].width() * 0.5, 0.0);
    for step in 1..=5 {
        let pointer = end.lerp(to, step as f32 / 5.0);
        let commands = session_commands(
            screen
                .frame(&session, vec![egui::Event::PointerMoved(pointer)])
                .requests,
        );
        for command in commands {
            session.apply(command);
        }
    }
    requests.extend(screen.frame(&session, vec![button(to, false)]).requests);
    for command in session_commands(requests) {
        session.apply(command);
    }
    let trimmed = session
        .feet(0)
        .and_then(|feet| feet.span(second))
        .expect("still there");
    assert_eq!(trimmed.start, spans[1].start);
    assert!(
        trimmed.end < spans[1].end && trimmed.end > spans[1].start,
        "{trimmed:?} from {:?}",
        spans[1]
    );
}

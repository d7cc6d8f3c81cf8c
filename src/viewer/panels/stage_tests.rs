//! Interface tests of several characters on one stage: each one's vertical offset and Drop
//! to floor in the characters panel, the clean-up's figures coming back with redo, and the
//! Feet section's rows per toe point.

use super::everyday_tests::{
    Screen, character, fix_all_feet, session_commands, walk_with_contacts,
};
use crate::session::{CharactersCommand, Command, EditingCommand, NewCharacter, Session};

/// The demo walk with its ground `drop` units below the file's zero.
fn lowered(name: &str, drop: f32) -> NewCharacter {
    let walk = character(name, None);
    let mut clip = walk.clip.clone();
    let root_y = clip
        .skeleton
        .channel_index(
            crate::motion::JointId::ROOT,
            crate::motion::Channel::PositionY,
        )
        .expect("a root height");
    let frames = clip.motion.frame_count();
    for frame in 0..frames {
        clip.motion.frame_mut(frame)[root_y] -= drop;
    }
    NewCharacter { clip, ..walk }
}

#[test]
fn the_characters_panel_shows_each_vertical_offset_and_drops_a_character_to_the_floor() {
    let mut session = Session::new(
        vec![character("walk.bvh", None), lowered("kinect.bvh", 95.0)],
        1.5,
    );
    let walk_offset = session.characters()[0].shown_vertical_offset();
    let low_offset = session.characters()[1].shown_vertical_offset();
    assert!(
        (low_offset - walk_offset - 95.0).abs() < 0.5,
        "{low_offset}"
    );
    let mut screen = Screen::new(1280.0, 800.0);
    screen.frame(&session, Vec::new());
    let painted = screen.frame(&session, Vec::new());
    // Each character shows its offset (two decimals, the view's units) beside "Up".
    for offset in [walk_offset, low_offset] {
        let text = format!("{offset:.2}");
        assert!(
            painted.find(&text).is_some(),
            "{text} in {:?}",
            painted.texts
        );
    }
    let drops: Vec<egui::Rect> = painted
        .texts
        .iter()
        .filter(|(text, _)| text == "Drop to floor")
        .map(|(_, rect)| *rect)
        .collect();
    assert_eq!(drops.len(), 2, "one Drop to floor per character");
    let second = drops
        .iter()
        .copied()
        .max_by(|a, b| a.top().total_cmp(&b.top()));
    // Raised by hand, then dropped back by the button.
    session.apply(CharactersCommand::SetVerticalOffset(1, low_offset + 40.0));
    let painted = screen.click(&session, second.expect("the second's button"));
    let commands = session_commands(painted.requests);
    assert!(
        commands.contains(&Command::from(CharactersCommand::DropToFloor(1))),
        "{commands:?}"
    );
    for command in commands {
        session.apply(command);
    }
    assert!((session.characters()[1].shown_vertical_offset() - low_offset).abs() < 1e-3);
}

#[test]
fn the_status_line_shows_the_figures_after_a_fix_again_after_redo() {
    let mut session = walk_with_contacts();
    fix_all_feet(&mut session);
    let mut screen = Screen::new(1280.0, 800.0);
    let after_the_fix = |screen: &mut Screen, session: &Session| {
        screen.frame(session, Vec::new());
        screen.frame(session, Vec::new()).contains("after the fix")
    };
    assert!(after_the_fix(&mut screen, &session));
    session.apply(EditingCommand::Undo);
    assert!(!after_the_fix(&mut screen, &session), "undone");
    session.apply(EditingCommand::Redo);
    assert!(after_the_fix(&mut screen, &session), "redone");
}

#[test]
fn the_feet_section_lists_each_feet_toe_with_its_sliding_before_and_after_a_fix() {
    let mut session = walk_with_contacts();
    let mut screen = Screen::new(1400.0, 900.0);
    screen.frame(&session, Vec::new());
    let painted = screen.frame(&session, Vec::new());
    let header = painted
        .find("Feet: contacts and sliding")
        .expect("the Feet section");
    screen.click(&session, header);
    screen.frame(&session, Vec::new());
    // The row of each text (the grid's texts at its height) in the table.
    let row_of = |painted: &super::everyday_tests::Painted, name: &str| -> Vec<String> {
        let rect = painted.find(name).unwrap_or_else(|| {
            let texts: Vec<&String> = painted.texts.iter().map(|(text, _)| text).collect();
            panic!("no {name} row: {texts:?}")
        });
        let mut row: Vec<(f32, String)> = painted
            .texts
            .iter()
            .filter(|(_, other)| (other.center().y - rect.center().y).abs() < 2.0)
            .map(|(text, other)| (other.left(), text.clone()))
            .collect();
        row.sort_by(|a, b| a.0.total_cmp(&b.0));
        row.into_iter().map(|(_, text)| text).collect()
    };
    let painted = screen.frame(&session, Vec::new());
    for toe in ["toe LeftToeBase", "toe RightToeBase"] {
        let row = row_of(&painted, toe);
        // Name, contacts, sliding, and no figure after a fix yet.
        assert_eq!(row.len(), 4, "{row:?}");
        assert!(row[1].parse::<usize>().expect("a count") >= 2, "{row:?}");
        assert!(row[2].ends_with(" %)") && row[3] == "–", "{row:?}");
    }
    fix_all_feet(&mut session);
    screen.frame(&session, Vec::new());
    let painted = screen.frame(&session, Vec::new());
    let report = session.last_cleanup(0).expect("a fix");
    for (toe, fixed) in ["toe LeftToeBase", "toe RightToeBase"]
        .into_iter()
        .zip(&report.feet)
    {
        let row = row_of(&painted, toe);
        let fixed = fixed.toe.as_ref().expect("the toe's figures");
        let share = 100.0 * fixed.sliding_after / report.height;
        assert_eq!(row.len(), 4, "{row:?}");
        assert!(
            row[3].contains(&format!("({share:.2} %)")),
            "{row:?} after {fixed:?}"
        );
    }
}

/// The texts painted that end in `name` (the dialog puts an icon before a file's name).
fn ending_in(painted: &super::everyday_tests::Painted, name: &str) -> Option<egui::Rect> {
    painted
        .texts
        .iter()
        .find(|(text, _)| text.ends_with(name))
        .map(|(_, rect)| *rect)
}

#[test]
fn the_file_dialog_opens_several_files_at_once_and_a_typed_file_path() {
    use crate::viewer::panels::{AppRequest, Request};
    let folder = tempfile::tempdir().expect("a folder");
    for name in ["walk.bvh", "run.bvh", "jump.bvh"] {
        std::fs::write(folder.path().join(name), "HIERARCHY\n").expect("written");
    }
    let walk = folder.path().join("walk.bvh");
    let session = Session::new(vec![character("walk.bvh", Some(walk))], 1.5);
    let mut screen = Screen::new(1280.0, 800.0);
    let painted = screen.frame(&session, Vec::new());
    let add = painted.find("Add file…").expect("the Add file button");
    screen.click(&session, add);
    // The folder is read on a thread: wait until its files are listed.
    let mut listed = None;
    for _ in 0..100 {
        let painted = screen.frame(&session, Vec::new());
        if let (Some(run), Some(jump)) = (
            ending_in(&painted, "run.bvh"),
            ending_in(&painted, "jump.bvh"),
        ) {
            listed = Some((run, jump, painted));
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let (run, jump, _) = listed.expect("the dialog lists the folder");
    // A click on one, a Ctrl click on another, then the dialog's button.
    let click = |screen: &mut Screen, at: egui::Pos2, modifiers: egui::Modifiers| {
        let button = |pressed| egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers,
        };
        screen.frame(&session, vec![egui::Event::PointerMoved(at)]);
        screen.frame(
            &session,
            vec![
                egui::Event::ModifiersChanged(modifiers),
                button(true),
                button(false),
            ],
        );
        screen.frame(
            &session,
            vec![egui::Event::ModifiersChanged(egui::Modifiers::NONE)],
        )
    };
    click(&mut screen, run.center(), egui::Modifiers::NONE);
    let painted = click(&mut screen, jump.center(), egui::Modifiers::COMMAND);
    let open = painted
        .texts
        .iter()
        .filter(|(text, _)| text.contains("Open"))
        .map(|(_, rect)| *rect)
        .max_by(|a, b| a.bottom().total_cmp(&b.bottom()))
        .expect("the dialog's Open button");
    let painted = screen.click(&session, open);
    let mut picked: Vec<_> = painted
        .requests
        .iter()
        .filter_map(|request| match request {
            Request::App(AppRequest::Load { paths, replace, .. }) => {
                Some((paths.clone(), *replace))
            }
            _ => None,
        })
        .collect();
    let (mut paths, replace) = picked.pop().expect("a load of the files picked");
    paths.sort();
    assert_eq!(
        paths,
        [
            folder.path().join("jump.bvh"),
            folder.path().join("run.bvh")
        ]
    );
    assert!(!replace, "Add file adds them");
    // A file's path typed into the dialog's path field opens that file.
    let painted = screen.frame(&session, Vec::new());
    let choose = painted
        .find("Choose file…")
        .expect("the Choose file button");
    screen.click(&session, choose);
    for _ in 0..100 {
        if ending_in(&screen.frame(&session, Vec::new()), "run.bvh").is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let key = |key: egui::Key, modifiers: egui::Modifiers| egui::Event::Key {
        key,
        physical_key: None,
        pressed: true,
        repeat: false,
        modifiers,
    };
    screen.frame(&session, vec![key(egui::Key::Slash, egui::Modifiers::NONE)]);
    screen.frame(&session, vec![key(egui::Key::A, egui::Modifiers::COMMAND)]);
    let typed = folder.path().join("walk.bvh");
    screen.frame(
        &session,
        vec![egui::Event::Text(typed.display().to_string())],
    );
    let painted = screen.frame(&session, vec![key(egui::Key::Enter, egui::Modifiers::NONE)]);
    let mut requests = painted.requests;
    requests.extend(screen.frame(&session, Vec::new()).requests);
    assert!(
        requests.contains(&Request::App(AppRequest::Load {
            paths: vec![typed],
            replace: true,
            discard_edits: false,
        })),
        "{requests:?}"
    );
    let painted = screen.frame(&session, Vec::new());
    assert!(
        ending_in(&painted, "run.bvh").is_none(),
        "the dialog closed"
    );
}

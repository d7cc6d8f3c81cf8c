//! Interface tests of the interface at every size: the Controls window inside the window,
//! scrolling and closing; labels too long for a narrow panel cut short with `…` and whole on
//! hover; and the empty stage's hint.

use super::everyday_tests::{Painted, Screen, ShownText, character, key};
use super::*;
use crate::session::DisplayCommand;
use crate::session::compare::{CompareChoice, CompareWith};
use crate::viewer::shortcuts;

/// A file name 60 characters long.
const LONG_NAME: &str = "walk_cycle_take_0042_performer_anna_marker_cleanup_final.bvh";

fn demo_session() -> Session {
    Session::new(vec![character("walk.bvh", None)], 1.5)
}

/// Whether `inner` lies inside `outer`, to half a point.
fn inside(inner: egui::Rect, outer: egui::Rect) -> bool {
    outer.expand(0.5).contains_rect(inner)
}

/// The Controls window's frame, as the last frame painted it: the window-coloured rectangle
/// around its first row.
fn controls_window(screen: &Screen, painted: &Painted) -> Option<egui::Rect> {
    let fill = screen.context.global_style().visuals.window_fill();
    let first_row = painted.find("play / pause")?;
    painted
        .filled
        .iter()
        .filter(|(color, rect)| *color == fill && rect.contains_rect(first_row))
        .map(|(_, rect)| *rect)
        .min_by(|a, b| a.area().total_cmp(&b.area()))
}

/// Opens the Controls window with its button in the top bar and lets it settle.
fn open_controls(screen: &mut Screen, session: &Session) -> Painted {
    let painted = screen.frame(session, Vec::new());
    let button = painted.find("Controls").expect("the Controls button");
    screen.click(session, button);
    screen.frame(session, Vec::new());
    screen.frame(session, Vec::new())
}

/// Where the text `text` can be seen over `area` (painted there, and not scrolled out of
/// its clip).
fn visible(painted: &Painted, text: &str, area: egui::Rect) -> Option<egui::Rect> {
    painted
        .shown
        .iter()
        .map(|shown| (shown, shown.visible().intersect(area)))
        .find(|(shown, seen)| shown.whole == text && seen.height() > 1.0 && seen.width() > 1.0)
        .map(|(shown, _)| shown.visible())
}

#[test]
fn the_controls_window_fits_inside_the_window_at_any_size_and_scrolls_to_its_last_row() {
    let session = demo_session();
    let last_row = shortcuts::control_rows().last().expect("rows").help;
    for (width, height) in [(1200.0, 760.0), (640.0, 480.0)] {
        let mut screen = Screen::new(width, height);
        let painted = open_controls(&mut screen, &session);
        let whole = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(width, height));
        let window = controls_window(&screen, &painted).expect("the Controls window");
        assert!(inside(window, whole), "{window:?} in {width} x {height}");
        // Every row that shows over the window is inside it, the help wrapped rather than
        // cut.
        for row in shortcuts::control_rows() {
            for text in [row.control, row.help] {
                if let Some(rect) = visible(&painted, text, window) {
                    assert!(inside(rect, window), "{text:?} at {rect:?} in {window:?}");
                }
            }
        }
        assert!(visible(&painted, "play / pause", window).is_some());
        assert!(
            visible(&painted, last_row, window).is_none(),
            "at {width} x {height} the last row needs a scroll"
        );
        // The wheel over the window scrolls down to the last row, still inside the window.
        let over = egui::Event::PointerMoved(window.center());
        let wheel = egui::Event::MouseWheel {
            unit: egui::MouseWheelUnit::Point,
            delta: egui::vec2(0.0, -400.0),
            modifiers: egui::Modifiers::NONE,
            phase: egui::TouchPhase::Move,
        };
        screen.frame(&session, vec![over]);
        for _ in 0..10 {
            screen.frame(&session, vec![wheel.clone()]);
        }
        let painted = screen.frame(&session, Vec::new());
        let window = controls_window(&screen, &painted).unwrap_or(window);
        let last = visible(&painted, last_row, window).expect("the last row, scrolled to");
        assert!(inside(last, window) && inside(window, whole), "{last:?}");
        assert!(
            visible(&painted, "play / pause", window).is_none(),
            "scrolled past"
        );
    }
}

#[test]
fn esc_and_the_close_button_close_the_controls_window() {
    let session = demo_session();
    let mut screen = Screen::new(1200.0, 760.0);
    let painted = open_controls(&mut screen, &session);
    assert!(painted.find("play / pause").is_some(), "open");
    let painted = screen.frame(
        &session,
        vec![key(egui::Key::Escape, true), key(egui::Key::Escape, false)],
    );
    assert!(painted.requests.is_empty(), "Esc only closes the window");
    for _ in 0..4 {
        screen.frame(&session, Vec::new());
    }
    let painted = screen.frame(&session, Vec::new());
    assert!(!screen.interface.show_controls);
    assert!(painted.find("play / pause").is_none(), "closed by Esc");
    // Opened again, its close button (the cross at the right of its title) closes it.
    let painted = open_controls(&mut screen, &session);
    let window = controls_window(&screen, &painted).expect("open again");
    let title_height = painted.find("play / pause").expect("a row").top() - window.top();
    let cross = painted
        .lines
        .iter()
        .copied()
        .filter(|line| {
            window.contains_rect(*line)
                && line.center().x > window.right() - 40.0
                && line.center().y < window.top() + title_height
        })
        .reduce(|a, b| a.union(b))
        .expect("the close button's cross");
    screen.click(&session, cross);
    for _ in 0..4 {
        screen.frame(&session, Vec::new());
    }
    let painted = screen.frame(&session, Vec::new());
    assert!(!screen.interface.show_controls);
    assert!(
        painted.find("play / pause").is_none(),
        "closed by its button"
    );
}

/// The texts shown in `panel` that start with `start` (at least one): each cut short,
/// ending in `…`, and inside the panel.
fn cut_short_inside(painted: &Painted, start: &str, panel: egui::Rect) -> Vec<egui::Rect> {
    let found: Vec<&ShownText> = painted
        .shown
        .iter()
        .filter(|shown| shown.text.starts_with(start) && panel.contains(shown.rect.center()))
        .collect();
    assert!(
        !found.is_empty(),
        "no {start:?} in {:?}",
        shown_texts(painted)
    );
    for shown in &found {
        assert!(
            shown.text.ends_with('…'),
            "{:?} is not cut short",
            shown.text
        );
        assert!(
            inside(shown.rect, panel),
            "{:?} at {:?} runs out of {panel:?}",
            shown.text,
            shown.rect
        );
    }
    found.iter().map(|shown| shown.rect).collect()
}

fn shown_texts(painted: &Painted) -> Vec<&str> {
    painted
        .shown
        .iter()
        .map(|shown| shown.text.as_str())
        .collect()
}

/// Rests the pointer on `rect` until its tooltip shows; the last frame.
fn hover(screen: &mut Screen, session: &Session, rect: egui::Rect) -> Painted {
    screen.frame(session, vec![egui::Event::PointerMoved(rect.center())]);
    for _ in 0..10 {
        screen.frame(session, Vec::new());
    }
    screen.frame(session, Vec::new())
}

#[test]
fn long_names_and_the_comparison_summary_end_in_an_ellipsis_inside_their_panels() {
    let mut session = Session::new(
        vec![character(LONG_NAME, None), character("run.bvh", None)],
        1.5,
    );
    session.apply(DisplayCommand::SetComparison(Some(CompareChoice {
        a: 0,
        b: CompareWith::Character(1),
        align_roots: false,
    })));
    session.update_poses();
    let (width, height) = (900.0, 600.0);
    let mut screen = Screen::new(width, height);
    screen.frame(&session, Vec::new());
    let painted = screen.frame(&session, Vec::new());
    let compare = painted.find("Compare takes").expect("the Compare section");
    screen.click(&session, compare);
    screen.frame(&session, Vec::new());
    let painted = screen.frame(&session, Vec::new());
    let view = painted.viewport;
    let characters_panel = egui::Rect::from_x_y_ranges(0.0..=view.left(), view.y_range());
    let edit_panel = egui::Rect::from_x_y_ranges(view.right()..=width, view.y_range());
    assert!(characters_panel.width() < 200.0, "a narrow panel");
    // In the characters panel: the name in the list and in the Compare section's first list,
    // the comparison's summary, and the lines about each character.
    let names = cut_short_inside(&painted, "walk_", characters_panel);
    assert_eq!(names.len(), 2, "the list's name and the Compare section's");
    let pairs = session
        .comparison()
        .expect("a comparison")
        .result
        .matching
        .pairs
        .len();
    let summary_start = format!("{pairs} joints over");
    let summary = cut_short_inside(&painted, &summary_start, characters_panel)[0];
    for start in ["21 joints · ", "Y up, guessed", "units: "] {
        assert_eq!(cut_short_inside(&painted, start, characters_panel).len(), 2);
    }
    // The Edit panel's heading keeps the swatch; the Follow list in the bar keeps its width.
    cut_short_inside(&painted, "■ walk_cycle_take", edit_panel);
    let bar = egui::Rect::from_x_y_ranges(0.0..=width, 0.0..=view.top());
    cut_short_inside(&painted, "walk_cycle_take_0042", bar);
    // On hover the name and the summary show whole.
    let painted = hover(&mut screen, &session, names[0]);
    assert!(
        painted
            .shown
            .iter()
            .any(|shown| shown.text.starts_with(LONG_NAME)),
        "{:?}",
        shown_texts(&painted)
    );
    let painted = hover(&mut screen, &session, summary);
    let whole = painted
        .shown
        .iter()
        .map(|shown| shown.text.replace('\n', " "))
        .any(|text| text.starts_with(&summary_start) && text.ends_with("'s units)"));
    assert!(whole, "{:?}", shown_texts(&painted));
}

/// WCAG's contrast ratio of two opaque colours.
fn contrast_ratio(a: egui::Color32, b: egui::Color32) -> f32 {
    let luminance = |color: egui::Color32| {
        let rgba = egui::Rgba::from(color);
        0.2126 * rgba.r() + 0.7152 * rgba.g() + 0.0722 * rgba.b()
    };
    let (a, b) = (luminance(a), luminance(b));
    (a.max(b) + 0.05) / (a.min(b) + 0.05)
}

/// `over` (premultiplied) laid over the opaque `under`.
fn blend(over: egui::Color32, under: egui::Color32) -> egui::Color32 {
    let keep = 1.0 - f32::from(over.a()) / 255.0;
    let channel = |top: u8, bottom: u8| (f32::from(top) + keep * f32::from(bottom)).round() as u8;
    egui::Color32::from_rgb(
        channel(over.r(), under.r()),
        channel(over.g(), under.g()),
        channel(over.b(), under.b()),
    )
}

#[test]
fn with_nothing_on_stage_the_hint_is_large_on_a_dark_plate_in_the_view() {
    use super::view::{EMPTY_STAGE_HINT, HINT_PLATE_COLOR, HINT_TEXT_COLOR};
    let session = Session::new(Vec::new(), 1.5);
    for (width, height) in [(1200.0, 760.0), (640.0, 480.0)] {
        let mut screen = Screen::new(width, height);
        screen.frame(&session, Vec::new());
        let painted = screen.frame(&session, Vec::new());
        let hint = painted.find(EMPTY_STAGE_HINT).expect("the hint");
        assert!(inside(hint, painted.viewport), "{hint:?}");
        assert!(hint.height() >= 14.0, "large enough to read: {hint:?}");
        let plate = painted
            .filled
            .iter()
            .find(|(color, rect)| *color == HINT_PLATE_COLOR && rect.contains_rect(hint))
            .map(|(_, rect)| *rect)
            .expect("a plate behind the hint");
        assert!(inside(plate, painted.viewport));
    }
    // Readable over white and over the floor's grey squares alike: past WCAG's 7:1.
    for under in [egui::Color32::WHITE, egui::Color32::from_gray(150)] {
        let ratio = contrast_ratio(HINT_TEXT_COLOR, blend(HINT_PLATE_COLOR, under));
        assert!(ratio > 7.0, "{ratio} over {under:?}");
    }
}

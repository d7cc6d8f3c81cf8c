//! Numbers as the interface shows and edits them: a fixed number of decimals with no `-0.000`,
//! and number fields where a double click selects the whole number.

use egui::{Response, Ui};

/// Decimals of every channel value the inspector shows (captured, edit and result alike).
pub const VALUE_DECIMALS: usize = 3;

/// `value` with `decimals` decimals; a value that rounds to zero is `0.000`, never `-0.000`.
pub fn fixed(value: f64, decimals: usize) -> String {
    let text = format!("{value:.decimals$}");
    match text.strip_prefix('-') {
        Some(unsigned) if unsigned.bytes().all(|byte| byte == b'0' || byte == b'.') => {
            unsigned.to_owned()
        }
        _ => text,
    }
}

/// `value` with a sign and `decimals` decimals (`+1.500`, `-0.250`); a value that rounds to
/// zero is `0.000`, with no sign.
pub fn signed_fixed(value: f64, decimals: usize) -> String {
    let unsigned = fixed(value, decimals);
    if unsigned.starts_with('-') || unsigned.bytes().all(|byte| byte == b'0' || byte == b'.') {
        unsigned
    } else {
        format!("+{unsigned}")
    }
}

/// Adds `drag`, showing `decimals` decimals (never `-0.000`), so that a double click on the
/// number selects all of it rather than the digits on one side of the point.
pub fn number_field(ui: &mut Ui, drag: egui::DragValue<'_>, decimals: usize) -> Response {
    let drag = drag
        .min_decimals(decimals)
        .max_decimals(decimals)
        .custom_formatter(move |value, _| fixed(value, decimals));
    let response = ui.add(drag);
    select_all_on_double_click(ui, &response);
    response
}

/// Adds `drag` as it is configured (whole numbers, its own decimals), with a double click
/// selecting the whole number.
pub fn whole_number_field(ui: &mut Ui, drag: egui::DragValue<'_>) -> Response {
    let response = ui.add(drag);
    select_all_on_double_click(ui, &response);
    response
}

/// A double (or triple) click in the text of a number field selects all of it: egui's
/// word selection stops at the decimal point and the sign.
fn select_all_on_double_click(ui: &Ui, response: &Response) {
    if !(response.double_clicked() || response.triple_clicked()) {
        return;
    }
    if let Some(mut state) = egui::TextEdit::load_state(ui.ctx(), response.id) {
        // Past the end is clamped to the text's length when the field is drawn.
        state
            .cursor
            .set_char_range(Some(egui::text::CCursorRange::two(
                egui::text::CCursor::new(0),
                egui::text::CCursor::new(usize::MAX),
            )));
        state.store(ui.ctx(), response.id);
        ui.ctx().request_repaint();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_that_round_to_zero_have_no_sign() {
        assert_eq!(fixed(-0.0001, 3), "0.000");
        assert_eq!(fixed(-0.0, 3), "0.000");
        assert_eq!(fixed(-0.0006, 3), "-0.001");
        assert_eq!(fixed(12.3456, 3), "12.346");
        assert_eq!(signed_fixed(-0.0004, 3), "0.000");
        assert_eq!(signed_fixed(0.0, 3), "0.000");
        assert_eq!(signed_fixed(2.5, 3), "+2.500");
        assert_eq!(signed_fixed(-2.5, 3), "-2.500");
        assert_eq!(fixed(-0.4, 0), "0");
    }

    /// One frame of a window holding only a number field at the top left.
    fn field_frame(context: &egui::Context, value: &mut f64, events: Vec<egui::Event>) {
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(400.0, 200.0),
            )),
            events,
            ..Default::default()
        };
        let mut output = context.run_ui(input, |ui| {
            egui::CentralPanel::default().show(ui, |ui| {
                number_field(ui, egui::DragValue::new(value), 3);
            });
        });
        output.textures_delta.clear();
    }

    fn click(at: egui::Pos2) -> Vec<egui::Event> {
        let button = |pressed| egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        };
        vec![egui::Event::PointerMoved(at), button(true), button(false)]
    }

    #[test]
    fn a_double_click_on_a_number_selects_all_of_it() {
        let context = egui::Context::default();
        let mut value = -12.345;
        field_frame(&context, &mut value, Vec::new());
        // The field sits at the panel's top left; click inside it, on the digits after the
        // point, twice.
        let at = egui::pos2(40.0, 18.0);
        field_frame(&context, &mut value, click(at));
        field_frame(&context, &mut value, click(at));
        field_frame(&context, &mut value, Vec::new());
        let id = context
            .memory(|memory| memory.focused())
            .expect("the number is being edited");
        let state = egui::TextEdit::load_state(&context, id).expect("a text state");
        let range = state.cursor.char_range().expect("a selection");
        let (start, end) = (
            range.primary.index.0.min(range.secondary.index.0),
            range.primary.index.0.max(range.secondary.index.0),
        );
        assert_eq!(start, 0, "the selection starts at the sign");
        assert!(
            end >= "-12.345".len(),
            "the whole number is selected, not one word: {start}..{end}"
        );
        assert_eq!(value, -12.345, "selecting changes nothing");
    }
}

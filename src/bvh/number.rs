//! Scanning the numbers of a BVH file: exponents, `-0`, `.5`, and numbers glued together
//! without a space (`0.0-7.5`).

/// What the text at a position holds.
pub(crate) enum Scanned {
    /// A finite number ending at the given byte offset.
    Number(f32, usize),
    /// `nan`, `inf` or a number too large for `f32`, ending at the given offset.
    NotFinite(usize),
    /// Not a number; the word ends at the given offset.
    NotANumber(usize),
}

/// Whether a number may end right before this byte: whitespace, a brace, or the sign that
/// starts the next number of a glued pair.
#[inline(always)]
pub(crate) fn ends_number(byte: u8) -> bool {
    matches!(
        byte,
        b' ' | b'\t' | b'\r' | b'\n' | b'-' | b'+' | b'{' | b'}' | 0x0b | 0x0c
    )
}

/// Scans the number starting at `start` (which must not be whitespace) in `bytes[..end]`.
#[inline(always)]
pub(crate) fn scan_number(bytes: &[u8], start: usize, end: usize) -> Scanned {
    match fast_float2::parse_partial::<f32, _>(&bytes[start..end]) {
        Ok((value, length)) if length > 0 => {
            let number_end = start + length;
            if number_end < end && !ends_number(bytes[number_end]) {
                Scanned::NotANumber(word_end(bytes, start, end))
            } else if value.is_finite() {
                Scanned::Number(value, number_end)
            } else {
                Scanned::NotFinite(number_end)
            }
        }
        _ => Scanned::NotANumber(word_end(bytes, start, end)),
    }
}

/// The end of the whitespace-delimited word starting at `start`.
pub(crate) fn word_end(bytes: &[u8], start: usize, end: usize) -> usize {
    bytes[start..end]
        .iter()
        .position(|byte| byte.is_ascii_whitespace())
        .map_or(end, |length| start + length)
}

/// Whether a byte is whitespace inside a line.
#[inline(always)]
pub(crate) fn is_inline_space(byte: u8) -> bool {
    matches!(byte, b' ' | b'\t' | 0x0b | 0x0c)
}

/// The shortest text that reads back as exactly this `f32`.
pub(crate) fn format_f32(value: f32) -> String {
    format!("{value}")
}

/// The shortest text that reads back as exactly this `f64`.
pub(crate) fn format_f64(value: f64) -> String {
    format!("{value}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan_all(text: &str) -> Vec<f32> {
        let bytes = text.as_bytes();
        let mut position = 0;
        let mut values = Vec::new();
        while position < bytes.len() {
            if bytes[position].is_ascii_whitespace() {
                position += 1;
                continue;
            }
            match scan_number(bytes, position, bytes.len()) {
                Scanned::Number(value, end) => {
                    values.push(value);
                    position = end;
                }
                _ => panic!("not a number at {position} in {text:?}"),
            }
        }
        values
    }

    #[test]
    fn glued_exponent_and_short_forms_scan() {
        assert_eq!(
            scan_all("0.0-7.5 .5 -0 1e-3 2E+2 +4"),
            vec![0.0, -7.5, 0.5, -0.0, 0.001, 200.0, 4.0]
        );
        assert!(scan_all("-0")[0].is_sign_negative());
    }

    #[test]
    fn nan_infinity_and_words_are_not_numbers() {
        assert!(matches!(scan_number(b"nan 1", 0, 5), Scanned::NotFinite(3)));
        assert!(matches!(scan_number(b"-inf", 0, 4), Scanned::NotFinite(4)));
        assert!(matches!(scan_number(b"1e39", 0, 4), Scanned::NotFinite(4)));
        assert!(matches!(
            scan_number(b"1.5x 2", 0, 6),
            Scanned::NotANumber(4)
        ));
        assert!(matches!(
            scan_number(b"1.#QNAN", 0, 7),
            Scanned::NotANumber(7)
        ));
        assert!(matches!(
            scan_number(b"Frames", 0, 6),
            Scanned::NotANumber(6)
        ));
    }

    #[test]
    fn formatted_values_read_back_exactly() {
        for value in [0.1f32, -0.0, 1e-7, 123456.79, f32::MAX, f32::MIN_POSITIVE] {
            let text = format_f32(value);
            assert_eq!(
                text.parse::<f32>().ok().map(f32::to_bits),
                Some(value.to_bits()),
                "{text}"
            );
        }
    }
}

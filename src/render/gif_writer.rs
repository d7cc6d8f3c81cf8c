//! Animated GIF writing: rendered pictures, each shown for as long as the motion's own timing
//! says, quantised to one palette made from the first picture (so colours do not flicker) with
//! a light ordered dither, and looped.

use std::io::Write;

use crate::render::Picture;

/// The most frames a second a GIF plays reliably: viewers slow down delays under 2/100 s.
pub const MAX_GIF_FPS: f64 = 50.0;

/// Bits kept of each colour channel to find a pixel's palette entry in the lookup table.
const LOOKUP_BITS: u32 = 5;

/// Why a GIF could not be written.
#[derive(Debug, thiserror::Error)]
pub enum GifError {
    /// The pictures are too large for a GIF, or not all the same size.
    #[error("a GIF frame must be at most 65535 pixels a side and all frames one size")]
    Size,
    /// Writing failed.
    #[error("cannot write the GIF: {0}")]
    Encoding(#[from] gif::EncodingError),
}

/// Writes pictures as the frames of a looping GIF into `W`.
pub struct GifWriter<W: Write> {
    output: Option<W>,
    encoder: Option<gif::Encoder<W>>,
    size: (u16, u16),
    /// Palette index of each colour, by its top [`LOOKUP_BITS`] bits per channel.
    lookup: Vec<u8>,
    /// The last picture pushed, as palette indices, with its time in hundredths of a second.
    waiting: Option<(Vec<u8>, i64)>,
    /// The interval between the last two frames, in hundredths (the last frame's delay).
    last_delay: i64,
}

impl<W: Write> GifWriter<W> {
    /// A GIF of `width` by `height` pictures, written into `output`.
    pub fn new(output: W, width: u32, height: u32) -> Result<GifWriter<W>, GifError> {
        let size = (
            u16::try_from(width).map_err(|_| GifError::Size)?,
            u16::try_from(height).map_err(|_| GifError::Size)?,
        );
        Ok(GifWriter {
            output: Some(output),
            encoder: None,
            size,
            lookup: Vec::new(),
            waiting: None,
            last_delay: 4,
        })
    }

    /// Adds `picture`, shown from `time_secs` (times increasing) until the next one's.
    pub fn push(&mut self, picture: &Picture, time_secs: f64) -> Result<(), GifError> {
        if (picture.width, picture.height) != (u32::from(self.size.0), u32::from(self.size.1)) {
            return Err(GifError::Size);
        }
        if self.encoder.is_none() {
            let palette = color_quant::NeuQuant::new(10, 256, &picture.rgba).color_map_rgb();
            self.lookup = lookup_table(&palette);
            let output = self.output.take().ok_or(GifError::Size)?;
            let mut encoder = gif::Encoder::new(output, self.size.0, self.size.1, &palette)?;
            encoder.set_repeat(gif::Repeat::Infinite)?;
            self.encoder = Some(encoder);
        }
        let indices = self.indices_of(picture);
        let hundredths = (time_secs * 100.0).round() as i64;
        if let Some((previous, previous_hundredths)) = self.waiting.take() {
            let delay = (hundredths - previous_hundredths).max(1);
            self.last_delay = delay;
            self.write(previous, delay)?;
        }
        self.waiting = Some((indices, hundredths));
        Ok(())
    }

    /// Writes the last frame and ends the GIF, handing back the output.
    pub fn finish(mut self) -> Result<Option<W>, GifError> {
        if let Some((last, _)) = self.waiting.take() {
            self.write(last, self.last_delay)?;
        }
        match self.encoder.take() {
            Some(encoder) => Ok(Some(encoder.into_inner()?)),
            None => Ok(self.output.take()),
        }
    }

    fn write(&mut self, indices: Vec<u8>, delay: i64) -> Result<(), GifError> {
        let Some(encoder) = self.encoder.as_mut() else {
            return Ok(());
        };
        let frame = gif::Frame {
            width: self.size.0,
            height: self.size.1,
            delay: u16::try_from(delay).unwrap_or(u16::MAX),
            buffer: std::borrow::Cow::Owned(indices),
            ..gif::Frame::default()
        };
        encoder.write_frame(&frame)?;
        Ok(())
    }

    /// The palette index of every pixel, with a 4x4 ordered dither of a few levels so that
    /// the sky's gradient does not band.
    fn indices_of(&self, picture: &Picture) -> Vec<u8> {
        const BAYER: [i32; 16] = [0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5];
        let width = picture.width as usize;
        picture
            .rgba
            .chunks_exact(4)
            .enumerate()
            .map(|(index, pixel)| {
                let (x, y) = (index % width, index / width);
                let offset = (BAYER[(y % 4) * 4 + x % 4] - 8) / 2;
                let channel = |value: u8| {
                    ((i32::from(value) + offset).clamp(0, 255) as usize) >> (8 - LOOKUP_BITS)
                };
                let key = (channel(pixel[0]) << (2 * LOOKUP_BITS))
                    | (channel(pixel[1]) << LOOKUP_BITS)
                    | channel(pixel[2]);
                self.lookup[key]
            })
            .collect()
    }
}

/// For every colour of [`LOOKUP_BITS`] bits a channel, the nearest entry of `palette` (RGB
/// triples).
fn lookup_table(palette: &[u8]) -> Vec<u8> {
    let side = 1usize << LOOKUP_BITS;
    let entries: Vec<[i32; 3]> = palette
        .chunks_exact(3)
        .map(|rgb| [i32::from(rgb[0]), i32::from(rgb[1]), i32::from(rgb[2])])
        .collect();
    let centre = |level: usize| ((level << (8 - LOOKUP_BITS)) + (1 << (7 - LOOKUP_BITS))) as i32;
    (0..side * side * side)
        .map(|key| {
            let colour = [
                centre(key >> (2 * LOOKUP_BITS)),
                centre((key >> LOOKUP_BITS) & (side - 1)),
                centre(key & (side - 1)),
            ];
            entries
                .iter()
                .enumerate()
                .min_by_key(|(_, entry)| {
                    (0..3)
                        .map(|channel| (entry[channel] - colour[channel]).pow(2))
                        .sum::<i32>()
                })
                .map_or(0, |(index, _)| index as u8)
        })
        .collect()
}

/// The frames a second a GIF of motion at `clip_fps` plays at when not asked otherwise: the
/// clip's own rate, or a whole fraction of it at most [`MAX_GIF_FPS`].
pub fn gif_fps_for(clip_fps: f64) -> f64 {
    if !(clip_fps.is_finite() && clip_fps > 0.0) {
        return 30.0;
    }
    clip_fps / (clip_fps / MAX_GIF_FPS).ceil().max(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A picture of three stripes of red, green and blue, `first` of them at the left.
    fn picture(width: u32, height: u32, first: usize) -> Picture {
        let colours = [[255, 0, 0], [0, 255, 0], [0, 0, 255]];
        Picture {
            width,
            height,
            rgba: (0..width * height)
                .flat_map(|index| {
                    let stripe = ((index % width) * 3 / width) as usize;
                    let rgb: [u8; 3] = colours[(first + stripe) % 3];
                    [rgb[0], rgb[1], rgb[2], 255]
                })
                .collect(),
        }
    }

    #[test]
    fn a_gif_plays_each_picture_for_its_time_and_loops() {
        let mut writer = GifWriter::new(Vec::new(), 9, 4).expect("a writer");
        // Three pictures at 0, 1/30 and 2/30 s: delays of 3, 4 and (the last) 4 hundredths.
        for first in 0..3 {
            writer
                .push(&picture(9, 4, first), first as f64 / 30.0)
                .expect("pushed");
        }
        let bytes = writer.finish().expect("finished").expect("the output");
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::RGBA);
        let mut decoder = options.read_info(&bytes[..]).expect("a GIF");
        let mut delays = Vec::new();
        let mut firsts = Vec::new();
        while let Some(frame) = decoder.read_next_frame().expect("a frame") {
            delays.push(frame.delay);
            firsts.push([frame.buffer[0], frame.buffer[1], frame.buffer[2]]);
        }
        assert_eq!(delays, vec![3, 4, 4]);
        // Each frame's first pixel comes back near the colour it was.
        for (first, wanted) in firsts.iter().zip([[255, 0, 0], [0, 255, 0], [0, 0, 255]]) {
            for channel in 0..3 {
                assert!(
                    (i32::from(first[channel]) - wanted[channel]).abs() < 60,
                    "{first:?} for {wanted:?}"
                );
            }
        }
        assert!(
            GifWriter::new(Vec::new(), 8, 4)
                .expect("a writer")
                .push(&picture(4, 4, 0), 0.0)
                .is_err()
        );
        assert!(GifWriter::new(Vec::new(), 70_000, 4).is_err());
    }

    #[test]
    fn fast_clips_play_at_a_whole_fraction_of_their_rate() {
        assert_eq!(gif_fps_for(30.0), 30.0);
        assert_eq!(gif_fps_for(50.0), 50.0);
        assert_eq!(gif_fps_for(60.0), 30.0);
        assert_eq!(gif_fps_for(120.0), 40.0);
        assert_eq!(gif_fps_for(f64::NAN), 30.0);
    }
}

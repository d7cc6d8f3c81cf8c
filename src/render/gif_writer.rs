//! Animated GIF writing: rendered pictures, each shown for as long as the motion's own timing
//! says, quantised to one palette (so colours do not flicker) made from pictures sampled across
//! the clip (so a colour that only comes late has entries of its own), with a light ordered
//! dither, and looped. After the first, each frame is only the rectangle that changed, with what
//! stayed the same inside it left transparent; the dither depends only on a pixel's place, so a
//! pixel that did not change keeps its palette entry.

use std::io::Write;

use crate::render::Picture;

/// The most frames a second a GIF plays reliably: viewers slow down delays under 2/100 s.
pub const MAX_GIF_FPS: f64 = 50.0;

/// How many pictures spread over a clip its GIF's palette is made from.
pub const PALETTE_SAMPLE_PICTURES: usize = 8;

/// The most pixels of one picture the palette is made from (a larger picture gives every few).
const MOST_SAMPLED_PIXELS_PER_PICTURE: usize = 1 << 18;

/// Colours the palette is made of: the 256th entry is kept for "unchanged" (transparent).
const PALETTE_COLOURS: usize = 255;

/// The palette entry of a pixel that is as the frame before showed it.
const UNCHANGED: u8 = 255;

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

/// Pixels of pictures taken across a clip, at most [`MOST_SAMPLED_PIXELS_PER_PICTURE`] of each,
/// that a GIF's palette is made from.
#[derive(Clone, Debug, Default)]
pub struct PaletteSamples {
    rgba: Vec<u8>,
}

impl PaletteSamples {
    /// Adds the colours of `picture` (every few pixels of a large one).
    pub fn add(&mut self, picture: &Picture) {
        let pixels = picture.rgba.len() / 4;
        let stride = pixels.div_ceil(MOST_SAMPLED_PIXELS_PER_PICTURE).max(1);
        self.rgba
            .extend(picture.rgba.chunks_exact(4).step_by(stride).flatten());
    }

    /// Whether no picture was added.
    fn is_empty(&self) -> bool {
        self.rgba.is_empty()
    }
}

/// The frames, of `count`, whose pictures a GIF's palette is made from: at most
/// [`PALETTE_SAMPLE_PICTURES`], spread evenly from the first to the last.
pub fn palette_sample_frames(count: usize) -> Vec<usize> {
    let samples = count.min(PALETTE_SAMPLE_PICTURES);
    if samples <= 1 {
        return (0..samples).collect();
    }
    (0..samples)
        .map(|sample| sample * (count - 1) / (samples - 1))
        .collect()
}

/// A frame waiting for the next picture's time, which gives its delay.
struct Waiting {
    frame: gif::Frame<'static>,
    hundredths: i64,
}

/// Writes pictures as the frames of a looping GIF into `W`.
pub struct GifWriter<W: Write> {
    output: Option<W>,
    encoder: Option<gif::Encoder<W>>,
    size: (u16, u16),
    samples: PaletteSamples,
    /// Palette index of each colour, by its top [`LOOKUP_BITS`] bits per channel.
    lookup: Lookup,
    /// The palette index of every pixel of the last picture pushed (what the GIF shows once
    /// its frame is drawn); empty before the first.
    shown: Vec<u8>,
    /// The last frame made.
    waiting: Option<Waiting>,
    /// The interval between the last two frames, in hundredths (the last frame's delay).
    last_delay: i64,
}

impl<W: Write> GifWriter<W> {
    /// A GIF of `width` by `height` pictures, written into `output`, with a palette made from
    /// `samples` (from the first picture when empty).
    pub fn new(
        output: W,
        width: u32,
        height: u32,
        samples: PaletteSamples,
    ) -> Result<GifWriter<W>, GifError> {
        let size = (
            u16::try_from(width).map_err(|_| GifError::Size)?,
            u16::try_from(height).map_err(|_| GifError::Size)?,
        );
        Ok(GifWriter {
            output: Some(output),
            encoder: None,
            size,
            samples,
            lookup: Lookup::new(&[]),
            shown: Vec::new(),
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
            if self.samples.is_empty() {
                self.samples.add(picture);
            }
            let samples = std::mem::take(&mut self.samples);
            let mut palette =
                color_quant::NeuQuant::new(10, PALETTE_COLOURS, &samples.rgba).color_map_rgb();
            self.lookup = Lookup::new(&palette);
            palette.extend_from_slice(&[0, 0, 0]);
            let output = self.output.take().ok_or(GifError::Size)?;
            let mut encoder = gif::Encoder::new(output, self.size.0, self.size.1, &palette)?;
            encoder.set_repeat(gif::Repeat::Infinite)?;
            self.encoder = Some(encoder);
        }
        let indices = self.indices_of(picture);
        let frame = self.changed_part(&indices);
        self.shown = indices;
        let hundredths = (time_secs * 100.0).round() as i64;
        if let Some(previous) = self.waiting.take() {
            let delay = (hundredths - previous.hundredths).max(1);
            self.last_delay = delay;
            self.write(previous.frame, delay)?;
        }
        self.waiting = Some(Waiting { frame, hundredths });
        Ok(())
    }

    /// Writes the last frame and ends the GIF, handing back the output.
    pub fn finish(mut self) -> Result<Option<W>, GifError> {
        if let Some(last) = self.waiting.take() {
            self.write(last.frame, self.last_delay)?;
        }
        match self.encoder.take() {
            Some(encoder) => Ok(Some(encoder.into_inner()?)),
            None => Ok(self.output.take()),
        }
    }

    fn write(&mut self, mut frame: gif::Frame<'static>, delay: i64) -> Result<(), GifError> {
        let Some(encoder) = self.encoder.as_mut() else {
            return Ok(());
        };
        frame.delay = u16::try_from(delay).unwrap_or(u16::MAX);
        encoder.write_frame(&frame)?;
        Ok(())
    }

    /// The frame that turns what the GIF shows into `indices`: the whole picture first, then
    /// the rectangle around the pixels that changed, the others in it [`UNCHANGED`] (one
    /// unchanged pixel when nothing changed).
    fn changed_part(&self, indices: &[u8]) -> gif::Frame<'static> {
        let (width, height) = (usize::from(self.size.0), usize::from(self.size.1));
        let whole = gif::Frame {
            width: self.size.0,
            height: self.size.1,
            buffer: std::borrow::Cow::Owned(indices.to_vec()),
            ..gif::Frame::default()
        };
        if self.shown.len() != indices.len() || width == 0 {
            return whole;
        }
        // The changed rows, and the changed columns within them.
        let (mut top, mut bottom, mut left, mut right) = (height, 0, width, 0);
        for (y, (row, shown_row)) in indices
            .chunks_exact(width)
            .zip(self.shown.chunks_exact(width))
            .enumerate()
        {
            if row == shown_row {
                continue;
            }
            let changed = |x: &usize| row[*x] != shown_row[*x];
            let first = (0..width).find(changed).unwrap_or(0);
            let last = (0..width).rev().find(changed).unwrap_or(width - 1);
            (top, bottom) = (top.min(y), y);
            (left, right) = (left.min(first), right.max(last));
        }
        if top > bottom {
            return gif::Frame {
                width: 1,
                height: 1,
                transparent: Some(UNCHANGED),
                buffer: std::borrow::Cow::Owned(vec![UNCHANGED]),
                ..gif::Frame::default()
            };
        }
        let mut buffer = Vec::with_capacity((right - left + 1) * (bottom - top + 1));
        for y in top..=bottom {
            let span = y * width + left..=y * width + right;
            buffer.extend(
                indices[span.clone()]
                    .iter()
                    .zip(&self.shown[span])
                    .map(|(&now, &before)| if now == before { UNCHANGED } else { now }),
            );
        }
        // Within the 65535-pixel sides checked when the writer was made.
        let side = |pixels: usize| u16::try_from(pixels).unwrap_or(u16::MAX);
        gif::Frame {
            left: side(left),
            top: side(top),
            width: side(right - left + 1),
            height: side(bottom - top + 1),
            transparent: Some(UNCHANGED),
            buffer: std::borrow::Cow::Owned(buffer),
            ..gif::Frame::default()
        }
    }

    /// The palette index of every pixel, with a 4x4 ordered dither of a few levels so that
    /// the sky's gradient does not band. The dither is a function of the pixel's place only.
    fn indices_of(&mut self, picture: &Picture) -> Vec<u8> {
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
                self.lookup.entry(key)
            })
            .collect()
    }
}

/// The nearest palette entry of each colour of [`LOOKUP_BITS`] bits a channel, found when a
/// picture first has that colour (a picture has few of the 32 768).
struct Lookup {
    /// The palette's colours.
    entries: Vec<[i32; 3]>,
    /// The entry of each colour, [`Lookup::UNKNOWN`] until found.
    nearest: Vec<u16>,
}

impl Lookup {
    /// Not found yet.
    const UNKNOWN: u16 = u16::MAX;

    /// A lookup into `palette` (RGB triples).
    fn new(palette: &[u8]) -> Lookup {
        Lookup {
            entries: palette
                .chunks_exact(3)
                .map(|rgb| [i32::from(rgb[0]), i32::from(rgb[1]), i32::from(rgb[2])])
                .collect(),
            nearest: vec![Lookup::UNKNOWN; 1 << (3 * LOOKUP_BITS)],
        }
    }

    /// The entry nearest the middle of colour `key` (red, green and blue bits, red highest).
    fn entry(&mut self, key: usize) -> u8 {
        let known = self.nearest[key];
        if known != Lookup::UNKNOWN {
            return known as u8;
        }
        let mask = (1 << LOOKUP_BITS) - 1;
        let centre =
            |level: usize| ((level << (8 - LOOKUP_BITS)) + (1 << (7 - LOOKUP_BITS))) as i32;
        let colour = [
            centre(key >> (2 * LOOKUP_BITS)),
            centre((key >> LOOKUP_BITS) & mask),
            centre(key & mask),
        ];
        let nearest = self
            .entries
            .iter()
            .enumerate()
            .min_by_key(|(_, entry)| {
                (0..3)
                    .map(|channel| (entry[channel] - colour[channel]).pow(2))
                    .sum::<i32>()
            })
            .map_or(0, |(index, _)| index as u8);
        self.nearest[key] = u16::from(nearest);
        nearest
    }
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

    /// How far a channel may come back from what was drawn: the dither's offset and the
    /// lookup's steps.
    const DITHER_TOLERANCE: u8 = 24;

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
        let mut writer =
            GifWriter::new(Vec::new(), 9, 4, PaletteSamples::default()).expect("a writer");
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
            GifWriter::new(Vec::new(), 8, 4, PaletteSamples::default())
                .expect("a writer")
                .push(&picture(4, 4, 0), 0.0)
                .is_err()
        );
        assert!(GifWriter::new(Vec::new(), 70_000, 4, PaletteSamples::default()).is_err());
    }

    /// A picture like the viewer's: a sky gradient over a checker floor, with a figure (a
    /// bar of `figure` colour) `step` pixels from the left.
    fn scene(width: u32, height: u32, step: u32, figure: [u8; 3]) -> Picture {
        let horizon = height / 3;
        let mut rgba = Vec::with_capacity((width * height * 4) as usize);
        for y in 0..height {
            for x in 0..width {
                let rgb = if x.abs_diff(width / 4 + step) < 4 && (horizon..height - 4).contains(&y)
                {
                    figure
                } else if y < horizon {
                    let t = y as f32 / horizon as f32;
                    [(110.0 + 110.0 * t) as u8, (150.0 + 80.0 * t) as u8, 230]
                } else if (x / 16 + y / 8) % 2 == 0 {
                    [225, 225, 225]
                } else {
                    [165, 165, 165]
                };
                rgba.extend_from_slice(&[rgb[0], rgb[1], rgb[2], 255]);
            }
        }
        Picture {
            width,
            height,
            rgba,
        }
    }

    /// `pictures` written as a GIF at 30 frames a second.
    fn encoded(pictures: &[Picture]) -> Vec<u8> {
        let mut samples = PaletteSamples::default();
        for frame in palette_sample_frames(pictures.len()) {
            samples.add(&pictures[frame]);
        }
        let mut writer = GifWriter::new(Vec::new(), pictures[0].width, pictures[0].height, samples)
            .expect("a writer");
        for (index, picture) in pictures.iter().enumerate() {
            writer.push(picture, index as f64 / 30.0).expect("pushed");
        }
        writer.finish().expect("finished").expect("the output")
    }

    /// A frame's rectangle in its GIF: left, top, width and height.
    type FrameRect = (u16, u16, u16, u16);

    /// The pictures a GIF shows, each frame drawn over the last as a viewer does, with its
    /// frames' rectangles and delays.
    fn decoded(bytes: &[u8]) -> (Vec<Picture>, Vec<FrameRect>, Vec<u16>) {
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::Indexed);
        let mut decoder = options.read_info(bytes).expect("a GIF");
        let palette = decoder.global_palette().expect("a palette").to_vec();
        let (width, height) = (u32::from(decoder.width()), u32::from(decoder.height()));
        let mut canvas = vec![0u8; (width * height * 4) as usize];
        let (mut shown, mut rects, mut delays) = (Vec::new(), Vec::new(), Vec::new());
        while let Some(frame) = decoder.read_next_frame().expect("a frame") {
            for row in 0..frame.height {
                for column in 0..frame.width {
                    let index = frame.buffer
                        [usize::from(row) * usize::from(frame.width) + usize::from(column)];
                    if Some(index) == frame.transparent {
                        continue;
                    }
                    let (x, y) = (u32::from(frame.left + column), u32::from(frame.top + row));
                    let at = ((y * width + x) * 4) as usize;
                    let rgb = &palette[usize::from(index) * 3..usize::from(index) * 3 + 3];
                    canvas[at..at + 3].copy_from_slice(rgb);
                    canvas[at + 3] = 255;
                }
            }
            rects.push((frame.left, frame.top, frame.width, frame.height));
            delays.push(frame.delay);
            shown.push(Picture {
                width,
                height,
                rgba: canvas.clone(),
            });
        }
        (shown, rects, delays)
    }

    /// The largest difference of any channel of any pixel between two pictures.
    fn largest_difference(a: &Picture, b: &Picture) -> u8 {
        a.rgba
            .iter()
            .zip(&b.rgba)
            .map(|(a, b)| a.abs_diff(*b))
            .max()
            .unwrap_or(0)
    }

    /// `pictures` written whole, every frame, with the palette of `bytes` (a GIF of them).
    fn written_whole(bytes: &[u8], pictures: &[Picture]) -> usize {
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::Indexed);
        let decoder = options.read_info(bytes).expect("a GIF");
        let palette = decoder.global_palette().expect("a palette").to_vec();
        let (width, height) = (pictures[0].width as u16, pictures[0].height as u16);
        let mut output = Vec::new();
        let mut encoder =
            gif::Encoder::new(&mut output, width, height, &palette).expect("an encoder");
        // The nearest entry of each colour (the pictures have few).
        let mut nearest = std::collections::HashMap::new();
        for picture in pictures {
            let indices: Vec<u8> = picture
                .rgba
                .chunks_exact(4)
                .map(|pixel| {
                    *nearest
                        .entry([pixel[0], pixel[1], pixel[2]])
                        .or_insert_with(|| {
                            (0..palette.len() / 3)
                                .min_by_key(|&entry| {
                                    (0..3)
                                        .map(|channel| {
                                            (i32::from(palette[entry * 3 + channel])
                                                - i32::from(pixel[channel]))
                                            .pow(2)
                                        })
                                        .sum::<i32>()
                                })
                                .unwrap_or(0) as u8
                        })
                })
                .collect();
            let frame = gif::Frame {
                width,
                height,
                delay: 3,
                buffer: std::borrow::Cow::Owned(indices),
                ..gif::Frame::default()
            };
            encoder.write_frame(&frame).expect("a frame");
        }
        drop(encoder);
        output.len()
    }

    #[test]
    fn only_what_changed_is_written_and_a_moving_figure_takes_a_third_of_whole_frames() {
        let blue = [50, 90, 200];
        let pictures: Vec<Picture> = (0..24)
            .map(|step| scene(192, 108, step * 2, blue))
            .collect();
        let bytes = encoded(&pictures);
        let (shown, rects, delays) = decoded(&bytes);
        assert_eq!(shown.len(), pictures.len());
        // The delays add up to the clip's time (the last frame shown as long as the one
        // before).
        let delays: Vec<u32> = delays.into_iter().map(u32::from).collect();
        assert_eq!(delays[..23].iter().sum::<u32>(), 77);
        // After the first, each frame is the rectangle the figure moved over.
        assert_eq!(rects[0], (0, 0, 192, 108));
        for rect in &rects[1..] {
            assert!(rect.2 <= 12 && rect.3 <= 108 - 36 - 4, "{rect:?}");
        }
        let whole = written_whole(&bytes, &pictures);
        assert!(
            bytes.len() * 3 <= whole,
            "{} bytes against {whole} for whole frames",
            bytes.len()
        );
    }

    #[test]
    fn decoded_frames_drawn_over_each_other_are_the_pictures_within_the_dither() {
        let pictures: Vec<Picture> = (0..12)
            .map(|step| scene(160, 90, step * 3, [50, 90, 200]))
            .collect();
        let (shown, _, _) = decoded(&encoded(&pictures));
        for (picture, shown) in pictures.iter().zip(&shown) {
            let difference = largest_difference(picture, shown);
            assert!(difference <= DITHER_TOLERANCE, "{difference}");
        }
    }

    #[test]
    fn a_colour_seen_only_late_in_the_clip_comes_back_as_itself() {
        // The figure turns red in the last frames (as a comparison colours a limb).
        let pictures: Vec<Picture> = (0..12)
            .map(|step| {
                let figure = if step < 9 {
                    [50, 90, 200]
                } else {
                    [220, 30, 30]
                };
                scene(160, 90, step * 3, figure)
            })
            .collect();
        let (shown, _, _) = decoded(&encoded(&pictures));
        let difference = largest_difference(&pictures[11], &shown[11]);
        assert!(difference <= DITHER_TOLERANCE, "{difference}");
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

//! An RGBA image in memory, with PNG reading and writing and a tolerant comparison for golden
//! images.

use std::path::Path;

/// Rows of RGBA8 pixels, top row first.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Picture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba: Vec<u8>,
}

/// Why a PNG could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum PictureError {
    /// The file system refused.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// Not a PNG this reader handles.
    #[error("PNG decoding: {0}")]
    Decoding(#[from] png::DecodingError),
    /// The encoder failed.
    #[error("PNG encoding: {0}")]
    Encoding(#[from] png::EncodingError),
    /// A PNG that is not 8-bit RGBA.
    #[error("the PNG is not 8-bit RGBA")]
    Format,
}

impl Picture {
    /// The pixel at (x, y) as RGBA.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let start = ((y * self.width + x) * 4) as usize;
        [
            self.rgba[start],
            self.rgba[start + 1],
            self.rgba[start + 2],
            self.rgba[start + 3],
        ]
    }

    /// Writes an 8-bit RGBA PNG.
    pub fn write_png(&self, path: &Path) -> Result<(), PictureError> {
        let file = std::io::BufWriter::new(std::fs::File::create(path)?);
        let mut encoder = png::Encoder::new(file, self.width, self.height);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Fast);
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&self.rgba)?;
        writer.finish()?;
        Ok(())
    }

    /// Reads an 8-bit RGBA PNG.
    pub fn read_png(path: &Path) -> Result<Picture, PictureError> {
        let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path)?));
        let mut reader = decoder.read_info()?;
        let mut rgba = vec![0; reader.output_buffer_size().ok_or(PictureError::Format)?];
        let info = reader.next_frame(&mut rgba)?;
        if info.color_type != png::ColorType::Rgba || info.bit_depth != png::BitDepth::Eight {
            return Err(PictureError::Format);
        }
        rgba.truncate(info.buffer_size());
        Ok(Picture {
            width: info.width,
            height: info.height,
            rgba,
        })
    }

    /// How different `other` is: the share of pixels whose largest channel difference exceeds
    /// `per_channel_tolerance`, and a picture showing those pixels in red over a grey copy.
    pub fn difference(&self, other: &Picture, per_channel_tolerance: u8) -> (f64, Picture) {
        let mut diff = Picture {
            width: self.width,
            height: self.height,
            rgba: vec![0; self.rgba.len()],
        };
        if self.width != other.width || self.height != other.height {
            return (1.0, diff);
        }
        let mut differing = 0usize;
        for ((a, b), out) in self
            .rgba
            .chunks_exact(4)
            .zip(other.rgba.chunks_exact(4))
            .zip(diff.rgba.chunks_exact_mut(4))
        {
            let largest = (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap_or(0);
            if largest > per_channel_tolerance {
                differing += 1;
                out.copy_from_slice(&[255, 0, 0, 255]);
            } else {
                let grey = ((u16::from(a[0]) + u16::from(a[1]) + u16::from(a[2])) / 6) as u8;
                out.copy_from_slice(&[grey, grey, grey, 255]);
            }
        }
        let total = (self.width as usize * self.height as usize).max(1);
        (differing as f64 / total as f64, diff)
    }
}

//! Writing an animated GIF: quantising and encoding one 640x360 picture of the viewer's kind
//! (a sky gradient over a checker floor with a figure) after the palette is made from the
//! first; with `benches/render.rs`'s headless frame rate it gives the time a GIF of 300
//! frames takes.

use bvh_studio::render::{GifWriter, Picture};
use criterion::{Criterion, criterion_group, criterion_main};

/// A picture like the viewer's at 640x360, shifted `step` pixels (so frames differ).
fn picture(step: u32) -> Picture {
    let (width, height) = (640u32, 360u32);
    let mut rgba = Vec::with_capacity((width * height * 4) as usize);
    for y in 0..height {
        for x in 0..width {
            let pixel = if y < height / 3 {
                let t = y as f32 / (height / 3) as f32;
                [
                    (110.0 + 110.0 * t) as u8,
                    (150.0 + 80.0 * t) as u8,
                    230,
                    255,
                ]
            } else if (x + step).abs_diff(320) < 12 && y < 300 {
                [50, 90, 200, 255]
            } else {
                let checker = ((x + step) / 40 + y / 20) % 2 == 0;
                let shade = if checker { 225 } else { 165 };
                [shade, shade, shade, 255]
            };
            rgba.extend_from_slice(&pixel);
        }
    }
    Picture {
        width,
        height,
        rgba,
    }
}

fn gif(c: &mut Criterion) {
    let frames: Vec<Picture> = (0..8).map(|step| picture(step * 3)).collect();
    let mut writer = GifWriter::new(std::io::sink(), 640, 360).expect("a writer");
    writer.push(&frames[0], 0.0).expect("the first frame");
    let mut time = 0.0;
    let mut index = 0;
    c.bench_function("gif: one 640x360 frame quantised and encoded", |b| {
        b.iter(|| {
            index = (index + 1) % frames.len();
            time += 1.0 / 30.0;
            writer.push(&frames[index], time).expect("pushed");
        })
    });
}

criterion_group!(benches, gif);
criterion_main!(benches);

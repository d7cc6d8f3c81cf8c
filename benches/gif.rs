//! Writing an animated GIF: quantising and encoding one 640x360 picture of the viewer's kind
//! (a sky gradient over a checker floor with a figure that moves) after the palette is made
//! from pictures sampled across the clip; only the rectangle the figure moved over is encoded.
//! With `benches/render.rs`'s headless frame rate it gives the time a GIF of 300 frames takes.
//!
//! Size, measured with `bvh-studio render` of CMU 01_01 (`cmu_cgspeed_mb_01_01.bvh` in the
//! corpus) `--frames 0..1200 --fps 30 --size 640x360`, 300 frames over 10 s, release builds
//! run by turns on the same machine: 10 966 678 bytes with every frame whole and one palette
//! from the first picture, 295 456 bytes with the changed rectangles
//! and a palette from 8 pictures (2.7%); the Bandai elderly walk's first 300 frames (30 fps)
//! 13 688 547 against 141 703 bytes (1.0%). The delays are the same in both (3 or 4 hundredths,
//! 10.01 s in all), and the frames decoded match the old ones to a PSNR of 44 dB or more.
//!
//! Each run also checks the target on that walk (the demo clip when the corpus is not
//! there): the window's export of 300 frames at 640x360 over 10 s against the same frames, in
//! the same palette, written whole, at most a third of the size, with the delays adding up to
//! the 10 s.

use bvh_studio::render::{ContextOptions, GifWriter, HeadlessRenderer, PaletteSamples, Picture};
use bvh_studio::session::{NewCharacter, Session};
use bvh_studio::viewer::export::{Animation, AnimationFormat, animation_times, write_animation};
use criterion::{Criterion, criterion_group, criterion_main};

/// A picture like the viewer's at 640x360, the figure `step` pixels from the middle.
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
            } else if x.abs_diff(320 + step) < 12 && y < 300 {
                [50, 90, 200, 255]
            } else {
                let checker = (x / 40 + y / 20) % 2 == 0;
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

/// The CMU walk from the corpus when it is there, else the demo clip.
fn walk() -> bvh_studio::motion::Clip {
    let corpus = std::env::var_os("BVH_CORPUS")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus")
        });
    bvh_studio::bvh::read_file(&corpus.join("assimp/cmu_cgspeed_mb_01_01.bvh"))
        .map(|loaded| loaded.clip)
        .unwrap_or_else(|_| bvh_studio::demo::demo_clip())
}

/// A GIF's frames drawn over each other and written again whole, each in the GIF's one
/// palette: its size, and the delays of its frames added up (hundredths of a second).
fn written_whole(bytes: &[u8]) -> (usize, u32) {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = options.read_info(bytes).expect("a GIF");
    let palette = decoder.global_palette().expect("a palette").to_vec();
    let (width, height) = (decoder.width(), decoder.height());
    let mut canvas = vec![0u8; usize::from(width) * usize::from(height)];
    let mut output = Vec::new();
    let mut encoder = gif::Encoder::new(&mut output, width, height, &palette).expect("an encoder");
    let mut delays = 0;
    while let Some(frame) = decoder.read_next_frame().expect("a frame") {
        for (row, line) in frame
            .buffer
            .chunks_exact(usize::from(frame.width))
            .enumerate()
        {
            let start =
                (usize::from(frame.top) + row) * usize::from(width) + usize::from(frame.left);
            for (at, &index) in canvas[start..start + line.len()].iter_mut().zip(line) {
                if Some(index) != frame.transparent {
                    *at = index;
                }
            }
        }
        delays += u32::from(frame.delay);
        let whole = gif::Frame {
            width,
            height,
            delay: frame.delay,
            buffer: std::borrow::Cow::Borrowed(&canvas),
            ..gif::Frame::default()
        };
        encoder.write_frame(&whole).expect("written");
    }
    drop(encoder);
    (output.len(), delays)
}

/// The window's GIF export of 300 frames of a walk at 640x360 over 10 s: at most a third of
/// the same frames written whole, its timing kept.
fn check_the_size_of_a_walk() {
    let folder = tempfile::tempdir().expect("a folder");
    let session_of_walk = || {
        Session::new(
            vec![NewCharacter::without_file("walk", walk())],
            640.0 / 360.0,
        )
    };
    let mut session = session_of_walk();
    let animation = Animation {
        path: folder.path().join("walk.gif"),
        format: AnimationFormat::Gif,
        size: (640, 360),
        times_secs: animation_times(0.0, 299.0 / 30.0, 30.0, 300),
        fps: 30.0,
    };
    let mut renderer = HeadlessRenderer::new(&ContextOptions::default(), 640, 360)
        .expect("a Vulkan device is required");
    let started = std::time::Instant::now();
    write_animation(&mut session, &mut renderer, &animation, |_| true).expect("written");
    let took = started.elapsed();
    let bytes = std::fs::read(&animation.path).expect("the GIF");
    let (whole, delays) = written_whole(&bytes);
    eprintln!(
        "gif: 300 frames of a walk at 640x360 in {:.1} s: {} bytes, {} written whole ({:.1}%), \
         {delays} hundredths in all",
        took.as_secs_f64(),
        bytes.len(),
        whole,
        100.0 * bytes.len() as f64 / whole as f64
    );
    assert!(
        bytes.len() * 3 <= whole,
        "more than a third of whole frames"
    );
    assert!(
        (999..=1001).contains(&delays),
        "the timing changed: {delays}"
    );
}

fn gif(c: &mut Criterion) {
    check_the_size_of_a_walk();
    let frames: Vec<Picture> = (0..8).map(|step| picture(step * 3)).collect();
    let mut samples = PaletteSamples::default();
    for frame in &frames {
        samples.add(frame);
    }
    let mut writer = GifWriter::new(std::io::sink(), 640, 360, samples).expect("a writer");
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

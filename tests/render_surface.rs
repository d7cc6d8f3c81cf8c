//! The renderer's public surface stays small: `src/render/mod.rs` declares no public module
//! and re-exports exactly the types and functions below, and no file of the renderer declares
//! a public module of its own. Everything else in the renderer (buffers, images, the frame
//! ring, the pipelines, the swapchain, the overlay's egui renderer, the device handle) carries
//! GPU-lifetime rules that only the renderer can keep, and cannot be named outside it.

use std::path::{Path, PathBuf};

/// What `render` re-exports, as `module::Item`.
const EXPECTED_REEXPORTS: &[&str] = &[
    "context::ContextOptions",
    "context::GpuContext",
    "context::SurfaceSource",
    "context::ValidationLog",
    "context::validation_layer_installed",
    // Plain pixels into a GIF file: no GPU object behind them.
    "gif_writer::GifError",
    "gif_writer::GifWriter",
    "gif_writer::MAX_GIF_FPS",
    "gif_writer::PaletteSamples",
    "gif_writer::gif_fps_for",
    "gif_writer::palette_sample_frames",
    "headless::HeadlessRenderer",
    "overlay::OverlayFrame",
    "picture::Picture",
    "picture::PictureError",
    // Plain pixels piped into `ffmpeg`: no GPU object behind them either.
    "video_writer::VideoError",
    "video_writer::VideoWriter",
    "window::FrameOutcome",
    "window::PixelRect",
    "window::WindowRenderer",
];

/// What `render/mod.rs` itself defines in public: the error type and its check.
const EXPECTED_OWN_ITEMS: &[&str] = &["enum RenderError", "fn validation_failure"];

fn render_folder() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src/render")
}

/// The file's code without its comment lines.
fn code(path: &Path) -> String {
    std::fs::read_to_string(path)
        .expect("a source file")
        .lines()
        .filter(|line| !line.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The items of every `pub use` statement in `code`, as `module::Item`.
fn reexports(code: &str) -> Vec<String> {
    let mut items = Vec::new();
    for (start, _) in code.match_indices("pub use ") {
        let rest = &code[start + "pub use ".len()..];
        let statement = &rest[..rest.find(';').expect("a `pub use` ends with `;`")];
        let statement: String = statement.chars().filter(|c| !c.is_whitespace()).collect();
        match statement.split_once("::{") {
            Some((module, list)) => {
                for item in list.trim_end_matches('}').split(',') {
                    if !item.is_empty() {
                        items.push(format!("{module}::{item}"));
                    }
                }
            }
            None => items.push(statement),
        }
    }
    items.sort();
    items
}

#[test]
fn the_renderer_exposes_no_module_and_only_the_expected_items() {
    let module = code(&render_folder().join("mod.rs"));
    let public_modules: Vec<&str> = module
        .lines()
        .filter(|line| line.trim_start().starts_with("pub mod "))
        .collect();
    assert!(
        public_modules.is_empty(),
        "render/mod.rs declares public modules: {public_modules:?}"
    );
    let mut expected: Vec<String> = EXPECTED_REEXPORTS.iter().map(|s| s.to_string()).collect();
    expected.sort();
    assert_eq!(reexports(&module), expected, "render's re-exports");
    let own: Vec<String> = module
        .lines()
        .filter_map(|line| line.strip_prefix("pub "))
        .filter(|rest| !rest.starts_with("use ") && !rest.starts_with("mod "))
        .map(|rest| {
            rest.split(['(', '<', ' ', '{'])
                .take(2)
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect();
    assert_eq!(own, EXPECTED_OWN_ITEMS, "render/mod.rs's own public items");
}

#[test]
fn no_file_of_the_renderer_declares_a_public_module_or_re_exports() {
    for entry in std::fs::read_dir(render_folder()).expect("src/render") {
        let path = entry.expect("an entry").path();
        assert!(
            !path.is_dir(),
            "{} is a folder: check it too",
            path.display()
        );
        if path.file_name().is_some_and(|name| name == "mod.rs") {
            continue;
        }
        let code = code(&path);
        for declaration in ["pub mod ", "pub use ", "pub(crate) mod ", "pub(crate) use "] {
            assert!(
                !code.contains(declaration),
                "{} has `{declaration}`",
                path.display()
            );
        }
    }
}

#[test]
fn the_re_export_reader_reads_lists_and_single_items() {
    let code = "pub use a::{B, c};\npub use d::E;\nuse f::G;\npub use h::{\n    I,\n    J,\n};";
    assert_eq!(reexports(code), ["a::B", "a::c", "d::E", "h::I", "h::J"]);
}

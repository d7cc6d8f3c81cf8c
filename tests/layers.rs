//! The layers' dependencies point one way: each folder under `src/` may name only the layers
//! below it (read from every `crate::LAYER` path in its code, its own test modules aside, which
//! may borrow fixtures such as the demo clip from anywhere), the model and editing layers
//! forbid `unsafe`, and none of the layers below the window names Vulkan, egui or winit.

use std::path::{Path, PathBuf};

/// Each layer and the layers it may use, from the bottom up.
const ALLOWED: &[(&str, &[&str])] = &[
    ("motion", &[]),
    ("bvh", &["motion"]),
    ("demo", &["motion"]),
    ("edit", &["motion", "demo"]),
    ("scene", &["motion"]),
    ("render", &["motion", "scene"]),
    ("session", &["motion", "bvh", "demo", "edit", "scene"]),
    (
        "viewer",
        &[
            "motion", "bvh", "demo", "edit", "scene", "render", "session",
        ],
    ),
    (
        "cli",
        &[
            "motion", "bvh", "demo", "edit", "scene", "render", "session", "viewer",
        ],
    ),
];

/// Layers that know nothing of the GPU or the window.
const WITHOUT_GPU_OR_WINDOW: &[&str] = &["motion", "bvh", "demo", "edit", "scene", "session"];

/// Layers whose module forbids `unsafe` outright.
const FORBIDDING_UNSAFE: &[&str] = &["motion", "bvh", "demo", "edit", "scene", "session", "cli"];

fn source_folder() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every `.rs` file under `folder`, found without recursion.
fn rust_files(folder: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let mut pending = vec![folder.to_owned()];
    while let Some(next) = pending.pop() {
        for entry in std::fs::read_dir(&next).expect("a source folder") {
            let path = entry.expect("a folder entry").path();
            if path.is_dir() {
                pending.push(path);
            } else if path.extension().is_some_and(|extension| extension == "rs") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

/// The file's code before its top-level `#[cfg(test)]` module, without its comment lines.
fn code_outside_tests(path: &Path) -> String {
    let text = std::fs::read_to_string(path).expect("a source file");
    let end = text.find("\n#[cfg(test)]").unwrap_or(text.len());
    text[..end]
        .lines()
        .filter(|line| !line.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The layers `code` names through `crate::LAYER`.
fn named_layers(code: &str) -> Vec<String> {
    let mut layers = Vec::new();
    for (start, _) in code.match_indices("crate::") {
        let before = code[..start].chars().next_back();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let rest = &code[start + "crate::".len()..];
        let name: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if !layers.contains(&name) {
            layers.push(name);
        }
    }
    layers
}

#[test]
fn no_layer_names_a_layer_above_it() {
    let mut wrong = Vec::new();
    for (layer, allowed) in ALLOWED {
        let folder = source_folder().join(layer);
        assert!(folder.is_dir(), "the layer `{layer}` has a folder");
        for file in rust_files(&folder) {
            for named in named_layers(&code_outside_tests(&file)) {
                let known = ALLOWED.iter().any(|(name, _)| *name == named);
                if known && named != *layer && !allowed.contains(&named.as_str()) {
                    wrong.push(format!("{} uses crate::{named}", file.display()));
                }
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "upward dependencies:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn every_folder_under_src_is_a_known_layer() {
    for entry in std::fs::read_dir(source_folder()).expect("src") {
        let path = entry.expect("an entry").path();
        if path.is_dir() {
            let name = path
                .file_name()
                .expect("a name")
                .to_string_lossy()
                .into_owned();
            assert!(
                ALLOWED.iter().any(|(layer, _)| *layer == name),
                "src/{name} is not in the layer table of this test (and the README's)"
            );
        }
    }
}

#[test]
fn the_lower_layers_know_nothing_of_the_gpu_or_the_window_and_forbid_unsafe() {
    for layer in WITHOUT_GPU_OR_WINDOW {
        for file in rust_files(&source_folder().join(layer)) {
            let code = code_outside_tests(&file);
            for crate_name in [
                "ash::",
                "egui",
                "winit",
                "gpu_allocator",
                "raw_window_handle",
            ] {
                assert!(
                    !code.contains(crate_name),
                    "{} names `{crate_name}`",
                    file.display()
                );
            }
        }
    }
    for layer in FORBIDDING_UNSAFE {
        let module = source_folder().join(layer).join("mod.rs");
        let text = std::fs::read_to_string(&module).expect("the layer's mod.rs");
        assert!(
            text.contains("#![forbid(unsafe_code)]"),
            "{} does not forbid unsafe code",
            module.display()
        );
    }
}

//! Compiles `shaders/*.vert` and `shaders/*.frag` to SPIR-V in `OUT_DIR` with shaderc's
//! compiler, `glslc`, so the binary embeds them. A shader error fails the build with shaderc's
//! own message, which names `shaders/FILE:LINE`.
//!
//! (The system's shaderc library cannot be linked into a build script on Debian without
//! glslang's static libraries and extra link flags, so the compiler is run as a program.)

use std::path::Path;
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=shaders");
    let out_dir = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
    let mut sources: Vec<_> = std::fs::read_dir("shaders")
        .expect("the shaders folder exists")
        .filter_map(Result::ok)
        .map(|entry| entry.path())
        .collect();
    sources.sort();
    let mut failed = false;
    for path in sources {
        println!("cargo:rerun-if-changed={}", path.display());
        let is_stage = matches!(
            path.extension().and_then(|extension| extension.to_str()),
            Some("vert" | "frag")
        );
        if !is_stage {
            continue; // Included files such as frame.glsl.
        }
        let file_name = path
            .file_name()
            .expect("a file")
            .to_string_lossy()
            .into_owned();
        let target = Path::new(&out_dir).join(format!("{file_name}.spv"));
        let result = Command::new("glslc")
            .args(["--target-env=vulkan1.1", "-O", "-Werror", "-Ishaders", "-o"])
            .arg(&target)
            .arg(format!("shaders/{file_name}"))
            .output();
        match result {
            Ok(output) if output.status.success() => {}
            Ok(output) => {
                // glslc's message already reads `shaders/x.frag:LINE: error: ...`.
                eprint!("{}", String::from_utf8_lossy(&output.stderr));
                failed = true;
            }
            Err(error) => {
                eprintln!(
                    "error: cannot run glslc ({error}); install shaderc's compiler, the `glslc` \
                     package listed in the README"
                );
                std::process::exit(1);
            }
        }
    }
    if failed {
        std::process::exit(1);
    }
}

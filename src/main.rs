//! The `bvh-studio` program: the command line, and (later) the viewer window.

fn main() -> std::process::ExitCode {
    bvh_studio::cli::run()
}

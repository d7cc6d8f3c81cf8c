//! The viewer under Xvfb on lavapipe with faults injected into its renderer: a start that
//! fails at any of its steps (including the window surface and the swapchain) exits with a
//! clear error and leaves no Vulkan object behind, and a frame that fails after acquiring its
//! swapchain image costs only that frame: drawing goes on and validation stays silent.

mod desktop;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use desktop::{Display, Viewer, changed_fraction, test_device};

/// How a run with `BVH_STUDIO_FAIL_AT_STEP=step` went.
enum Start {
    /// It exited with this status and stderr.
    Failed(std::process::ExitStatus, String),
    /// It was still running well after its window appeared: its renderer started.
    Started,
}

/// Whether the program's window is on `display` (xdotool's search fails when it is not).
fn window_shown(display: &Display) -> bool {
    Command::new("xdotool")
        .args(["search", "--onlyvisible", "--name", "^bvh-studio"])
        .env("DISPLAY", display.name())
        .output()
        .is_ok_and(|output| !String::from_utf8_lossy(&output.stdout).trim().is_empty())
}

fn start_failing_at(display: &Display, step: u64) -> Start {
    let config = tempfile::tempdir().expect("temp folder");
    let stderr_path = config.path().join("stderr.txt");
    let mut child = Command::new(env!("CARGO_BIN_EXE_bvh-studio"))
        .env("DISPLAY", display.name())
        .env_remove("WAYLAND_DISPLAY")
        .env("XDG_CONFIG_HOME", config.path())
        .env("BVH_STUDIO_VALIDATION", "1")
        .env("BVH_STUDIO_GPU", test_device())
        .env("BVH_STUDIO_FAIL_AT_STEP", step.to_string())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&stderr_path).expect("stderr file"))
        .spawn()
        .expect("the program starts");
    let started = Instant::now();
    let mut window_seen: Option<Instant> = None;
    loop {
        if let Ok(Some(status)) = child.try_wait() {
            let stderr = std::fs::read_to_string(&stderr_path).unwrap_or_default();
            return Start::Failed(status, stderr);
        }
        if window_seen.is_none() && window_shown(display) {
            window_seen = Some(Instant::now());
        }
        // The renderer starts right after the window opens; a failed start exits at once.
        if window_seen.is_some_and(|seen| seen.elapsed() > Duration::from_secs(12)) {
            let _ = child.kill();
            let _ = child.wait();
            return Start::Started;
        }
        assert!(
            started.elapsed() < desktop::START_TIMEOUT,
            "step {step}: no window and no exit"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Asserts that the run failing at `step` exited 1 saying so, with nothing from validation,
/// and returns its stderr; `None` when the renderer started instead (the step is past its
/// construction).
fn check_failed_start(display: &Display, step: u64) -> Option<String> {
    match start_failing_at(display, step) {
        Start::Started => None,
        Start::Failed(status, stderr) => {
            assert_eq!(status.code(), Some(1), "step {step}: {stderr}");
            assert!(
                stderr.contains(&format!("simulated failure of step {step} (")),
                "step {step}: {stderr}"
            );
            assert!(!stderr.contains("validation"), "step {step}: {stderr}");
            assert!(!stderr.contains("panicked"), "step {step}: {stderr}");
            Some(stderr)
        }
    }
}

#[test]
fn a_renderer_start_that_fails_at_any_step_says_why_and_leaks_nothing() {
    let display = Display::start(1024, 768);
    // Every tenth step, then each of the last ones (the swapchain's and what is sized with
    // it) one by one.
    const STRIDE: u64 = 10;
    let mut step = 1;
    while check_failed_start(&display, step).is_some() {
        step += STRIDE;
    }
    assert!(step > 40, "the renderer started after {step} steps");
    // Back from the last step that failed, every step down to the swapchain's creation.
    let mut last = step - STRIDE;
    loop {
        let stderr = check_failed_start(&display, last).expect("a step of the start fails");
        if stderr.contains("(creating the swapchain)") {
            break;
        }
        assert!(
            last > step - 6 * STRIDE,
            "no swapchain among the last steps"
        );
        last -= 1;
    }
    // The window surface is step 5: loader, layers, instance, messenger, surface.
    let surface = check_failed_start(&display, 5).expect("step 5 fails");
    assert!(
        surface.contains("(creating the window surface)"),
        "{surface}"
    );
}

#[test]
fn a_frame_that_fails_after_acquiring_its_image_costs_only_that_frame() {
    let display = Display::start(1024, 768);
    let config = tempfile::tempdir().expect("temp folder");
    let folder = config.path().join("bvh-studio");
    std::fs::create_dir_all(&folder).expect("settings folder");
    std::fs::write(
        folder.join("settings.json"),
        r#"{"window_size": [800, 600], "show_editor_panel": false}"#,
    )
    .expect("settings written");
    let viewer = Viewer::start_with_env(
        &display,
        &[],
        config,
        &[("BVH_STUDIO_SIMULATE_FRAME_FAILURE", "10")],
    );
    // Playing draws frame after frame; the eleventh fails between acquire and submit.
    viewer.key("space");
    let started = Instant::now();
    while !viewer.stderr().contains("a frame could not be drawn") {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "no frame failed: {}",
            viewer.stderr()
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    std::thread::sleep(Duration::from_millis(500));
    let a = viewer.screenshot();
    std::thread::sleep(Duration::from_millis(800));
    let b = viewer.screenshot();
    assert!(
        changed_fraction(&a, &b, 8) > 0.001,
        "playback stopped after the failed frame"
    );
    let (stderr, _config) = viewer.close();
    // The same renderer went on: the next frames reused the failed frame's semaphore.
    assert!(!stderr.contains("starting the renderer again"), "{stderr}");
    assert!(
        !stderr.contains("validation"),
        "validation messages:\n{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

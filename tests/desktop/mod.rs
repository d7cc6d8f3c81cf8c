//! A desktop for end-to-end tests: a private Xvfb display, the real program started on it,
//! real key and mouse events sent with xdotool, and screenshots read back from the X server.
//! Xvfb has no window manager, so the harness focuses the window itself before typing.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use bvh_studio::render::Picture;
use x11rb::connection::Connection;
use x11rb::protocol::xproto::{self, ConnectionExt};
use x11rb::rust_connection::RustConnection;

/// How long the program may take to show its first frame (debug build, validation, lavapipe).
pub const START_TIMEOUT: Duration = Duration::from_secs(90);

/// The device the window tests draw on: `BVH_STUDIO_GPU`, or lavapipe (`llvmpipe`), where
/// the screenshots' expectations were measured.
pub fn test_device() -> String {
    std::env::var("BVH_STUDIO_GPU").unwrap_or_else(|_| "llvmpipe".to_owned())
}

/// How many window tests run at once: each runs the program under lavapipe, which wants
/// both cores, but most of a test is waiting for the window to settle, so two share them.
const WINDOWS_AT_ONCE: usize = 2;
/// How many window tests hold a turn now, and the signal that one has ended.
static WINDOWS_OPEN: std::sync::Mutex<usize> = std::sync::Mutex::new(0);
static WINDOW_CLOSED: std::sync::Condvar = std::sync::Condvar::new();

/// A window test's turn among the [`WINDOWS_AT_ONCE`], given back on drop.
struct Turn;

impl Turn {
    /// Waits until fewer than [`WINDOWS_AT_ONCE`] tests hold a turn and takes one. A test that
    /// failed while holding the lock poisons it; the next may go on.
    fn take() -> Turn {
        let mut open = WINDOWS_OPEN
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        while *open >= WINDOWS_AT_ONCE {
            open = WINDOW_CLOSED
                .wait(open)
                .unwrap_or_else(std::sync::PoisonError::into_inner);
        }
        *open += 1;
        Turn
    }
}

impl Drop for Turn {
    fn drop(&mut self) {
        let mut open = WINDOWS_OPEN
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        *open -= 1;
        WINDOW_CLOSED.notify_one();
    }
}
/// Display numbers already tried by this process.
static NEXT_DISPLAY: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);

/// A private X display, stopped on drop. At most [`WINDOWS_AT_ONCE`] exist at a time in a
/// test process.
pub struct Display {
    pub number: u32,
    xvfb: Child,
    _turn: Turn,
}

impl Display {
    /// Starts Xvfb on a free display number with a `width` x `height` screen.
    pub fn start(width: u32, height: u32) -> Display {
        let turn = Turn::take();
        let base = 100 + (std::process::id() % 300) * 3;
        for _ in 0..200 {
            let offset = NEXT_DISPLAY.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let number = base + offset % 1000;
            if Path::new(&format!("/tmp/.X{number}-lock")).exists()
                || Path::new(&format!("/tmp/.X11-unix/X{number}")).exists()
            {
                continue;
            }
            let xvfb = Command::new("Xvfb")
                .arg(format!(":{number}"))
                .args(["-screen", "0", &format!("{width}x{height}x24")])
                .args(["-nolisten", "tcp", "-noreset"])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("Xvfb is required for window tests (package xvfb)");
            let mut xvfb = xvfb;
            let started = Instant::now();
            let mut ready = false;
            while started.elapsed() < Duration::from_secs(10) {
                if let Ok(Some(_)) = xvfb.try_wait() {
                    break;
                }
                if Path::new(&format!("/tmp/.X11-unix/X{number}")).exists()
                    && RustConnection::connect(Some(&format!(":{number}"))).is_ok()
                {
                    // Ours, not another process's that took the number first.
                    ready = matches!(xvfb.try_wait(), Ok(None));
                    break;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            if ready {
                return Display {
                    number,
                    xvfb,
                    _turn: turn,
                };
            }
            let _ = xvfb.kill();
            let _ = xvfb.wait();
        }
        panic!("could not start Xvfb on any display number");
    }

    /// `:N`.
    pub fn name(&self) -> String {
        format!(":{}", self.number)
    }

    /// Runs xdotool on this display and returns its output.
    pub fn xdotool(&self, args: &[&str]) -> String {
        let output = Command::new("xdotool")
            .args(args)
            .env("DISPLAY", self.name())
            .output()
            .expect("xdotool is required for window tests (package xdotool)");
        assert!(
            output.status.success(),
            "xdotool {args:?} failed: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        String::from_utf8_lossy(&output.stdout).into_owned()
    }
}

impl Drop for Display {
    fn drop(&mut self) {
        let _ = self.xvfb.kill();
        let _ = self.xvfb.wait();
    }
}

/// The program running on a [`Display`], killed on drop if still running.
pub struct Viewer<'a> {
    pub display: &'a Display,
    pub window: u32,
    child: Child,
    stderr_path: PathBuf,
    pub config: tempfile::TempDir,
    connection: RustConnection,
}

impl<'a> Viewer<'a> {
    /// Starts `bvh-studio ARGS...` with a fresh settings folder and waits for its window to
    /// show a drawn frame.
    pub fn start(display: &'a Display, args: &[&str]) -> Viewer<'a> {
        let config = tempfile::tempdir().expect("temp folder");
        Self::start_with_config(display, args, config)
    }

    /// As [`Viewer::start`], with the settings in `config`.
    pub fn start_with_config(
        display: &'a Display,
        args: &[&str],
        config: tempfile::TempDir,
    ) -> Viewer<'a> {
        Self::start_with_env(display, args, config, &[])
    }

    /// As [`Viewer::start_with_config`], with more environment variables.
    pub fn start_with_env(
        display: &'a Display,
        args: &[&str],
        config: tempfile::TempDir,
        environment: &[(&str, &str)],
    ) -> Viewer<'a> {
        Self::start_command(
            display,
            Command::new(env!("CARGO_BIN_EXE_bvh-studio")).args(args),
            config,
            environment,
        )
    }

    /// As [`Viewer::start_with_config`], with the program's address space limited to
    /// `limit_kib` KiB (the shell's `ulimit -v`), so that an allocation past it fails.
    pub fn start_with_memory_limit(
        display: &'a Display,
        args: &[&str],
        config: tempfile::TempDir,
        limit_kib: u64,
    ) -> Viewer<'a> {
        let mut command = Command::new("sh");
        command
            .arg("-c")
            .arg(format!("ulimit -v {limit_kib} && exec \"$0\" \"$@\""))
            .arg(env!("CARGO_BIN_EXE_bvh-studio"))
            .args(args);
        Self::start_command(display, &mut command, config, &[])
    }

    /// Starts `command` (the program, or a shell that becomes it) as a viewer.
    fn start_command(
        display: &'a Display,
        command: &mut Command,
        config: tempfile::TempDir,
        environment: &[(&str, &str)],
    ) -> Viewer<'a> {
        let stderr_path = config.path().join("stderr.txt");
        let stderr = std::fs::File::create(&stderr_path).expect("stderr file");
        let child = command
            .env("DISPLAY", display.name())
            .env_remove("WAYLAND_DISPLAY")
            .env("XDG_CONFIG_HOME", config.path())
            // Recovery copies go to the state folder (the data folder where there is none).
            .env("XDG_STATE_HOME", config.path().join("state"))
            .env("XDG_DATA_HOME", config.path().join("data"))
            .env("BVH_STUDIO_VALIDATION", "1")
            .env("BVH_STUDIO_GPU", test_device())
            .envs(environment.iter().copied())
            .stdout(Stdio::null())
            .stderr(stderr)
            .spawn()
            .expect("the program starts");
        let connection = RustConnection::connect(Some(&display.name()))
            .expect("connect to Xvfb")
            .0;
        let mut viewer = Viewer {
            display,
            window: 0,
            child,
            stderr_path,
            config,
            connection,
        };
        viewer.window = viewer.wait_for_window();
        viewer.wait_for_drawing();
        viewer
    }

    fn wait_for_window(&mut self) -> u32 {
        let started = Instant::now();
        while started.elapsed() < START_TIMEOUT {
            if let Ok(Some(status)) = self.child.try_wait() {
                panic!("the program exited early ({status}): {}", self.stderr());
            }
            let output = Command::new("xdotool")
                .args(["search", "--onlyvisible", "--name", "^bvh-studio"])
                .env("DISPLAY", self.display.name())
                .output()
                .expect("xdotool runs");
            if let Some(id) = String::from_utf8_lossy(&output.stdout)
                .lines()
                .filter_map(|line| line.trim().parse::<u32>().ok())
                .next()
            {
                return id;
            }
            std::thread::sleep(Duration::from_millis(200));
        }
        panic!("no window appeared: {}", self.stderr());
    }

    /// Waits until the window shows a frame: some of it is the sky's blue.
    fn wait_for_drawing(&mut self) {
        let started = Instant::now();
        let mut last = None;
        while started.elapsed() < START_TIMEOUT {
            let picture = self.screenshot();
            let sky = picture
                .rgba
                .chunks_exact(4)
                .filter(|pixel| pixel[2] > 150 && pixel[2] as u32 > pixel[0] as u32 + 20)
                .count();
            if sky > (picture.width * picture.height / 50) as usize {
                return;
            }
            last = Some(picture);
            std::thread::sleep(Duration::from_millis(200));
        }
        if let Some(picture) = &last {
            self.keep(picture, "never_drawn");
        }
        panic!(
            "window {} never showed a frame: {}",
            self.window,
            self.stderr()
        );
    }

    /// What the program wrote to stderr so far.
    pub fn stderr(&self) -> String {
        std::fs::read_to_string(&self.stderr_path).unwrap_or_default()
    }

    /// The window's pixels now.
    pub fn screenshot(&self) -> Picture {
        let geometry = self
            .connection
            .get_geometry(self.window)
            .expect("geometry request")
            .reply()
            .expect("geometry");
        let image = self
            .connection
            .get_image(
                xproto::ImageFormat::Z_PIXMAP,
                self.window,
                0,
                0,
                geometry.width,
                geometry.height,
                !0,
            )
            .expect("image request")
            .reply()
            .expect("image");
        let (width, height) = (u32::from(geometry.width), u32::from(geometry.height));
        // 24-bit depth comes as 32 bits per pixel, blue first.
        let rgba = image
            .data
            .chunks_exact(4)
            .take((width * height) as usize)
            .flat_map(|pixel| [pixel[2], pixel[1], pixel[0], 255])
            .collect();
        Picture {
            width,
            height,
            rgba,
        }
    }

    /// Saves `picture` as `NAME.png` in `$BVH_STUDIO_SCREENSHOTS` when that is set.
    pub fn keep(&self, picture: &Picture, name: &str) {
        if let Some(folder) = std::env::var_os("BVH_STUDIO_SCREENSHOTS") {
            let folder = PathBuf::from(folder);
            std::fs::create_dir_all(&folder).expect("screenshot folder");
            picture
                .write_png(&folder.join(format!("{name}.png")))
                .expect("screenshot written");
        }
    }

    /// A screenshot once the picture has stopped changing (two in a row, `gap` apart, equal).
    pub fn settled_screenshot(&self, gap: Duration) -> Picture {
        let started = Instant::now();
        let mut last = self.screenshot();
        while started.elapsed() < Duration::from_secs(30) {
            std::thread::sleep(gap);
            let now = self.screenshot();
            if now.rgba == last.rgba {
                return now;
            }
            last = now;
        }
        panic!("the window never settled");
    }

    /// Waits until more than `fraction` of the window differs from `before`, and returns the
    /// settled picture.
    pub fn wait_for_change(&self, before: &Picture, fraction: f64) -> Picture {
        let started = Instant::now();
        loop {
            let now = self.settled_screenshot(Duration::from_millis(300));
            if changed_fraction(before, &now, 8) > fraction {
                return now;
            }
            assert!(
                started.elapsed() < Duration::from_secs(30),
                "the window did not change: {}",
                self.stderr()
            );
        }
    }

    /// Gives the window the keyboard focus.
    pub fn focus(&self) {
        let id = self.window.to_string();
        self.display.xdotool(&["windowfocus", "--sync", &id]);
    }

    /// Presses and releases a key (xdotool's names: `space`, `Up`, `bracketright`...).
    pub fn key(&self, key: &str) {
        self.focus();
        self.display.xdotool(&["key", "--delay", "30", key]);
    }

    /// Holds a key down for `held`.
    pub fn hold_key(&self, key: &str, held: Duration) {
        self.focus();
        self.display.xdotool(&["keydown", key]);
        std::thread::sleep(held);
        self.display.xdotool(&["keyup", key]);
    }

    /// Types text into the focused widget.
    pub fn type_text(&self, text: &str) {
        self.focus();
        self.display.xdotool(&["type", "--delay", "20", text]);
    }

    /// Moves the mouse to window coordinates and clicks `button` (1 left, 3 right).
    pub fn click(&self, x: u32, y: u32, button: u32) {
        let id = self.window.to_string();
        self.display.xdotool(&[
            "mousemove",
            "--window",
            &id,
            "--sync",
            &x.to_string(),
            &y.to_string(),
        ]);
        std::thread::sleep(Duration::from_millis(100));
        self.display.xdotool(&["click", &button.to_string()]);
    }

    /// Drags with `button` from one window point to another in small slow steps.
    pub fn drag(&self, from: (u32, u32), to: (u32, u32), button: u32) {
        let steps = 20;
        let path: Vec<(f32, f32)> = (0..=steps)
            .map(|step| {
                let t = step as f32 / steps as f32;
                (
                    from.0 as f32 + (to.0 as f32 - from.0 as f32) * t,
                    from.1 as f32 + (to.1 as f32 - from.1 as f32) * t,
                )
            })
            .collect();
        self.drag_along(&path, button);
    }

    /// Presses `button` at the first point of `path`, moves through the others slowly and
    /// releases it at the last.
    pub fn drag_along(&self, path: &[(f32, f32)], button: u32) {
        let id = self.window.to_string();
        let move_to = |(x, y): (f32, f32)| {
            self.display.xdotool(&[
                "mousemove",
                "--window",
                &id,
                "--sync",
                &(x.round().max(0.0) as u32).to_string(),
                &(y.round().max(0.0) as u32).to_string(),
            ]);
            std::thread::sleep(Duration::from_millis(40));
        };
        let Some((&first, rest)) = path.split_first() else {
            return;
        };
        move_to(first);
        self.display.xdotool(&["mousedown", &button.to_string()]);
        std::thread::sleep(Duration::from_millis(100));
        for &point in rest {
            move_to(point);
        }
        self.display.xdotool(&["mouseup", &button.to_string()]);
    }

    /// Resizes the window.
    pub fn resize(&self, width: u32, height: u32) {
        let id = self.window.to_string();
        self.display
            .xdotool(&["windowsize", &id, &width.to_string(), &height.to_string()]);
    }

    /// Whether the program is still running.
    pub fn is_running(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }

    /// Asks the window to close as a window manager would (WM_DELETE_WINDOW).
    pub fn request_close(&self) {
        let intern = |name: &str| {
            self.connection
                .intern_atom(false, name.as_bytes())
                .expect("intern request")
                .reply()
                .expect("atom")
                .atom
        };
        let protocols = intern("WM_PROTOCOLS");
        let delete = intern("WM_DELETE_WINDOW");
        let event =
            xproto::ClientMessageEvent::new(32, self.window, protocols, [delete, 0, 0, 0, 0]);
        self.connection
            .send_event(false, self.window, xproto::EventMask::NO_EVENT, event)
            .expect("send close");
        self.connection.flush().expect("flush");
    }

    /// Asks the window to close and waits for the program to exit; returns its stderr and
    /// its settings folder, and fails on a non-zero exit.
    pub fn close(self) -> (String, tempfile::TempDir) {
        self.request_close();
        self.wait_for_exit()
    }

    /// Kills the program at once (SIGKILL, as a crash would stop it) and returns its stderr and
    /// its settings folder.
    pub fn kill(mut self) -> (String, tempfile::TempDir) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let stderr = self.stderr();
        let config = std::mem::replace(&mut self.config, tempfile::tempdir().expect("temp"));
        (stderr, config)
    }

    /// Waits for the program to exit on its own; returns its stderr and its settings folder,
    /// and fails on a non-zero exit.
    pub fn wait_for_exit(mut self) -> (String, tempfile::TempDir) {
        let started = Instant::now();
        let status = loop {
            if let Ok(Some(status)) = self.child.try_wait() {
                break status;
            }
            assert!(
                started.elapsed() < Duration::from_secs(30),
                "the program did not exit when its window was closed: {}",
                self.stderr()
            );
            std::thread::sleep(Duration::from_millis(100));
        };
        let stderr = self.stderr();
        assert!(status.success(), "the program failed ({status}): {stderr}");
        let config = std::mem::replace(&mut self.config, tempfile::tempdir().expect("temp"));
        (stderr, config)
    }
}

impl Drop for Viewer<'_> {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Fraction of pixels that differ by more than `tolerance` in some channel.
pub fn changed_fraction(a: &Picture, b: &Picture, tolerance: u8) -> f64 {
    if (a.width, a.height) != (b.width, b.height) {
        return 1.0;
    }
    a.difference(b, tolerance).0
}

/// Pixels inside `rect` (x, y, width, height) of the first character's blue, which is darker
/// and bluer than the sky and unlike the grey floor.
pub fn character_pixels(picture: &Picture, rect: (u32, u32, u32, u32)) -> usize {
    let (x0, y0, width, height) = rect;
    let mut count = 0;
    for y in y0..(y0 + height).min(picture.height) {
        for x in x0..(x0 + width).min(picture.width) {
            let [r, _, b, _] = picture.pixel(x, y);
            if r < 115 && b as i32 > r as i32 + 30 {
                count += 1;
            }
        }
    }
    count
}

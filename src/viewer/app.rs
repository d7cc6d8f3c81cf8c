//! The window's event loop: winit events go to egui, each frame advances the clock, runs the
//! interface, applies the commands it sent, and draws the scene with the interface on top.
//! A lost GPU device is rebuilt, a frame that fails is reported and drawing goes on, a window
//! without area asks for no redraws; settings are saved when the window closes. Recovery
//! copies of unsaved work are kept as documents change and offered after a crash
//! ([`crate::viewer::recovery`]); a save that panics is an error in the window.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow};
use winit::window::{Window, WindowId};

use crate::motion::Sampling;
use crate::render::{
    ContextOptions, FrameOutcome, OverlayFrame, PixelRect, RenderError, SurfaceSource,
    ValidationLog, WindowRenderer,
};
use crate::session::{NewCharacter, Session};

/// Width of an exported GIF or video, in pixels (its height follows the view's shape).
const EXPORT_WIDTH: u32 = 640;
/// The most frames an exported GIF or video has (a longer range is drawn at a lower rate).
const EXPORT_MOST_FRAMES: usize = 3000;
use crate::viewer::ViewerOptions;
use crate::viewer::export::{Animation, AnimationFormat, Export};
use crate::viewer::loading::{LoadJob, LoadOutcome};
use crate::viewer::panels::{AppRequest, ExportProgress, FrameInfo, Interface, Question, Request};
use crate::viewer::recovery::{Choice, RecoveryKeeper};
use crate::viewer::redraw::{self, NextRedraw, RateMeter, RedrawState};
use crate::viewer::settings::Settings;

/// How long to wait before trying again to start a renderer after the device was lost.
const RENDERER_RETRY: Duration = Duration::from_secs(1);

/// The running viewer.
pub struct App {
    options: ViewerOptions,
    settings: Settings,
    settings_path: Option<PathBuf>,
    window: Option<Arc<Window>>,
    renderer: Option<WindowRenderer>,
    renderer_retry_at: Option<Instant>,
    /// Frames in a row the renderer failed to draw (not counting a lost device).
    failed_frames: u32,
    validation_logs: Vec<ValidationLog>,
    egui_context: egui::Context,
    egui_state: Option<egui_winit::State>,
    session: Session,
    interface: Interface,
    loading: Option<LoadJob>,
    /// The GIF or video being written, if any.
    export: Option<Export>,
    /// The view's width over its height when last drawn.
    view_aspect: f32,
    last_frame: Option<Instant>,
    /// Frames drawn while something moves (cleared when nothing does).
    render_rate: RateMeter,
    next_repaint: Option<Instant>,
    stopping: bool,
    save_failed: bool,
    /// Recovery copies of unsaved work (none without a folder for them).
    recovery: Option<RecoveryKeeper>,
    /// Whether a problem with recovery copies was shown already (later ones go to stderr).
    recovery_problem_shown: bool,
    title: String,
    /// Why the program stopped, when it stopped on an error.
    pub fatal: Option<anyhow::Error>,
}

impl App {
    /// A viewer for `options`, with the settings from `settings_path`, keeping recovery
    /// copies in `recovery_folder`.
    pub fn new(
        options: ViewerOptions,
        settings_path: Option<PathBuf>,
        recovery_folder: Option<PathBuf>,
    ) -> App {
        let settings = settings_path
            .as_deref()
            .map(Settings::load)
            .unwrap_or_default();
        let initial = if options.files.is_empty() {
            vec![NewCharacter::without_file("demo", crate::demo::demo_clip())]
        } else {
            Vec::new()
        };
        let [width, height] = settings.window_size;
        let mut session = Session::new(initial, width / height.max(1.0));
        session.apply(crate::session::DisplayCommand::SetTrails(settings.trails));
        session.apply(crate::session::DisplayCommand::SetGhosts(settings.ghosts));
        let initial_directory = settings
            .recent_files
            .first()
            .and_then(|file| file.parent().map(PathBuf::from));
        let mut interface = Interface::new(
            initial_directory,
            settings.show_characters_panel,
            settings.characters_panel_width,
        );
        interface.show_editor_panel = settings.show_editor_panel;
        interface.graph_editor = crate::viewer::graph_editor::GraphEditor::new(
            settings.show_graph_editor,
            settings.graph_editor_height,
        );
        interface.editor_panel_width = settings.editor_panel_width;
        let loading =
            (!options.files.is_empty()).then(|| LoadJob::start(options.files.clone(), true));
        let egui_context = egui::Context::default();
        App {
            options,
            settings,
            settings_path,
            window: None,
            renderer: None,
            renderer_retry_at: None,
            failed_frames: 0,
            validation_logs: Vec::new(),
            egui_context,
            egui_state: None,
            session,
            interface,
            loading,
            export: None,
            view_aspect: 16.0 / 9.0,
            last_frame: None,
            render_rate: RateMeter::default(),
            next_repaint: None,
            stopping: false,
            save_failed: false,
            recovery: recovery_folder.map(RecoveryKeeper::start),
            recovery_problem_shown: false,
            title: String::new(),
            fatal: None,
        }
    }

    /// Every validation message the renderers reported (their logs outlive them).
    pub fn validation_messages(&self) -> Vec<String> {
        self.validation_logs
            .iter()
            .flat_map(ValidationLog::messages)
            .collect()
    }

    /// Options for a new renderer, whose validation messages go to a new log kept here
    /// (also when it fails to start).
    fn context_options(&mut self) -> ContextOptions {
        let log = ValidationLog::default();
        self.validation_logs.push(log.clone());
        ContextOptions {
            validation: self.options.validation,
            preferred_device: self.options.preferred_device.clone(),
            validation_log: Some(log),
            // Only the first renderer fails, so that a restarted one can draw.
            fail_at_step: self.options.fail_at_step.take(),
        }
    }

    /// Starts writing a GIF or video of the playback range at `path`, as the view shows it
    /// now, on a worker with a renderer of its own (the window goes on drawing).
    fn start_export(&mut self, path: PathBuf, format: AnimationFormat) {
        if self.export.is_some() {
            return;
        }
        if let Some(folder) = path
            .parent()
            .filter(|folder| !folder.as_os_str().is_empty())
            && !folder.is_dir()
        {
            self.interface.show_error(
                &format!("Cannot export the {}", format.noun()),
                format!("{}: error: the folder does not exist", path.display()),
            );
            return;
        }
        let clock = self.session.clock();
        let frame_time_secs = self.session.frame_time_secs();
        let range = clock.played_frames();
        let (first_secs, last_secs) = (
            range.first as f64 * frame_time_secs,
            range.last as f64 * frame_time_secs,
        );
        let clip_fps = 1.0 / frame_time_secs;
        let own_fps = match format {
            AnimationFormat::Gif => crate::render::gif_fps_for(clip_fps),
            AnimationFormat::Video => clip_fps,
        };
        // A long range plays at a lower rate rather than being cut short.
        let fps = own_fps.min((EXPORT_MOST_FRAMES - 1) as f64 / (last_secs - first_secs).max(1e-9));
        let times_secs =
            crate::viewer::export::animation_times(first_secs, last_secs, fps, EXPORT_MOST_FRAMES);
        let aspect = if self.view_aspect.is_finite() && self.view_aspect > 0.0 {
            self.view_aspect.clamp(0.25, 4.0)
        } else {
            16.0 / 9.0
        };
        let height = ((EXPORT_WIDTH as f32 / aspect).round() as u32).max(2) & !1;
        let mut options = self.context_options();
        options.fail_at_step = None;
        let mut session = self.session.clone();
        session.apply(crate::session::PlaybackCommand::SetLooping(false));
        self.export = Some(Export::start(
            session,
            options,
            Animation {
                path,
                format,
                size: (EXPORT_WIDTH, height),
                times_secs,
                fps,
            },
        ));
    }

    /// Reports an export that has ended: a notice when written, an error when it failed.
    fn poll_export(&mut self) {
        let Some(export) = self.export.as_mut() else {
            return;
        };
        let Some(outcome) = export.finished() else {
            return;
        };
        let (path, noun) = (export.path.clone(), export.format.noun());
        let cancelled = export.is_cancelling();
        self.export = None;
        match outcome {
            Ok(()) => self
                .interface
                .show_notice(format!("Wrote the {noun} {}", path.display())),
            Err(_) if cancelled => self
                .interface
                .show_notice(format!("Export of the {noun} cancelled")),
            Err(error) => self.interface.show_error(
                &format!("Cannot export the {noun}"),
                format!("{}: {error}", path.display()),
            ),
        }
    }

    fn start_renderer(&mut self) -> Result<(), RenderError> {
        let Some(window) = &self.window else {
            return Ok(());
        };
        let size = window.inner_size();
        let surface_source: Arc<dyn SurfaceSource> = window.clone();
        let options = self.context_options();
        let mut renderer = WindowRenderer::new(&options, surface_source, size.width, size.height)?;
        if let Some(frames) = self.options.simulate_device_loss_after_frames.take() {
            renderer.simulate_device_loss_after(frames);
        }
        if let Some(frames) = self.options.simulate_frame_failure_after_frames.take() {
            renderer.simulate_frame_failure_after(frames);
        }
        self.renderer = Some(renderer);
        Ok(())
    }

    fn stop(&mut self, event_loop: &ActiveEventLoop, error: Option<anyhow::Error>) {
        if self.fatal.is_none() {
            self.fatal = error;
        }
        self.save_settings();
        if let Some(keeper) = self.recovery.as_mut() {
            // Copies go only when the program stops of the user's accord: every document
            // saved, or its edits given up.
            keeper.finish(self.fatal.is_none());
        }
        // The renderer goes before the window it draws into, and no frame follows.
        self.renderer = None;
        self.stopping = true;
        event_loop.exit();
    }

    fn save_settings(&mut self) {
        self.settings.show_characters_panel = self.interface.show_characters_panel;
        self.settings.characters_panel_width = self.interface.characters_panel_width;
        self.settings.show_editor_panel = self.interface.show_editor_panel;
        self.settings.editor_panel_width = self.interface.editor_panel_width;
        self.settings.show_graph_editor = self.interface.graph_editor.shown;
        self.settings.graph_editor_height = self.interface.graph_editor.height;
        self.settings.trails = self.session.trail_settings();
        self.settings.ghosts = self.session.ghost_settings();
        if let Some(path) = &self.settings_path
            && let Err(error) = self.settings.save(path)
        {
            eprintln!(
                "{}: warning: cannot save the settings: {error}",
                path.display()
            );
        }
    }

    fn poll_loading(&mut self) {
        let Some(job) = &self.loading else {
            return;
        };
        let Some(outcome) = job.poll() else {
            return;
        };
        let replace = job.replace;
        let paths = job.paths.clone();
        self.loading = None;
        let LoadOutcome::Loaded { characters, errors } = outcome else {
            return;
        };
        for error in &errors {
            eprintln!("{error}");
        }
        if !errors.is_empty() {
            let (title, outcome) = match (errors.len(), characters.len()) {
                (1, 0) => ("Could not open the file", "The scene was left as it was."),
                (_, 0) => ("Could not open the files", "The scene was left as it was."),
                (1, _) => ("Could not open a file", "The other files were opened."),
                (_, _) => ("Could not open some files", "The other files were opened."),
            };
            self.interface
                .show_error(title, format!("{}\n{outcome}", errors.join("\n")));
        }
        if characters.is_empty() {
            return;
        }
        // Only the files that opened go into Recent.
        for path in paths
            .iter()
            .filter(|path| characters.iter().any(|c| c.path.as_ref() == Some(*path)))
        {
            self.settings.remember(path);
        }
        for character in &characters {
            for warning in &character.warnings {
                eprintln!("{warning}");
            }
        }
        self.session
            .apply(crate::session::CharactersCommand::AddCharacters {
                replace,
                characters,
            });
        self.save_settings();
    }

    /// The one place the interface's requests are carried out: the session's commands in
    /// order, then the recovery window's choices, then the application's requests (so a save
    /// or a quit sees the session as the commands left it).
    fn carry_out_requests(
        &mut self,
        requests: Vec<Request>,
        choices: Vec<Choice>,
        now: Instant,
        event_loop: &ActiveEventLoop,
    ) {
        let mut app_requests = Vec::new();
        for request in requests {
            match request {
                Request::Session(command) => self.session.apply(command),
                Request::App(request) => app_requests.push(request),
            }
        }
        self.carry_out_recovery(choices, now);
        self.save_failed = false;
        for request in app_requests {
            self.carry_out(request, event_loop);
            if self.stopping {
                return;
            }
        }
    }

    fn carry_out(&mut self, request: AppRequest, event_loop: &ActiveEventLoop) {
        match request {
            AppRequest::Load {
                paths,
                replace,
                discard_edits,
            } => {
                if replace && !discard_edits && self.session.has_unsaved_edits() {
                    self.interface.question = Some(Question::OpenOverUnsavedEdits(paths));
                    return;
                }
                if let Some(job) = self.loading.take() {
                    job.cancel();
                }
                if !paths.is_empty() {
                    self.loading = Some(LoadJob::start(paths, replace));
                }
            }
            AppRequest::Create {
                template,
                timing,
                replace,
                discard_edits,
            } => {
                if replace && !discard_edits && self.session.has_unsaved_edits() {
                    self.interface.question =
                        Some(Question::CreateOverUnsavedEdits { template, timing });
                    return;
                }
                self.session
                    .apply(crate::session::CharactersCommand::CreateCharacter {
                        template,
                        timing,
                        replace,
                    });
            }
            AppRequest::CancelLoading => {
                if let Some(job) = self.loading.take() {
                    job.cancel();
                }
            }
            AppRequest::Save { character, path } => self.save(character, path),
            AppRequest::Export { path, format } => self.start_export(path, format),
            AppRequest::CancelExport => {
                if let Some(export) = &self.export {
                    export.cancel();
                }
            }
            AppRequest::Quit => {
                // Only when every save asked for with it went through.
                if !self.save_failed {
                    self.stop(event_loop, None);
                }
            }
        }
    }

    /// Writes a character's edited motion to `path` (atomically), or shows why it could not.
    fn save(&mut self, character: usize, path: PathBuf) {
        let Some(state) = self.session.characters().get(character) else {
            return;
        };
        let saved =
            crate::viewer::loading::run_guarded(&format!("saving {}", path.display()), || {
                crate::bvh::save_atomically(&path, &state.saved_bytes())
            })
            .unwrap_or_else(|message| Err(std::io::Error::other(message)));
        match saved {
            Ok(()) => {
                self.interface
                    .show_notice(format!("Saved {} to {}", state.name, path.display()));
                // Into Recent, kept at once (not only when the window closes).
                self.settings.remember(&path);
                self.save_settings();
                self.session
                    .apply(crate::session::CharactersCommand::Saved { character, path });
            }
            Err(error) => {
                self.save_failed = true;
                let message = format!("{}: error: cannot write the file: {error}", path.display());
                eprintln!("{message}");
                self.interface.show_error(
                    "Could not save",
                    format!("{message}\nNothing was lost: the edits are still here."),
                );
            }
        }
    }

    fn update_title(&mut self, window: &Window) {
        let names: Vec<&str> = self
            .session
            .characters()
            .iter()
            .map(|character| character.name.as_str())
            .collect();
        let dirty = if self.session.has_unsaved_edits() {
            " •"
        } else {
            ""
        };
        let title = if names.is_empty() {
            "bvh-studio".to_owned()
        } else {
            format!("bvh-studio — {}{dirty}", names.join(", "))
        };
        if title != self.title {
            window.set_title(&title);
            self.title = title;
        }
    }

    /// One frame: clock, interface, commands, scene, drawing.
    fn frame(&mut self, event_loop: &ActiveEventLoop) {
        let Some(window) = self.window.clone() else {
            return;
        };
        if self.stopping {
            return;
        }
        let now = Instant::now();
        let elapsed = self
            .last_frame
            .map_or(Duration::ZERO, |last| now.duration_since(last));
        self.last_frame = Some(now);
        // Real time: a slow frame skips data frames rather than slowing playback.
        self.session.advance(elapsed.as_secs_f64());
        self.poll_loading();
        if self.renderer.is_none() && self.renderer_retry_at.is_none_or(|at| now >= at) {
            if let Err(error) = self.start_renderer() {
                eprintln!("error: cannot start the renderer again: {error}");
                self.renderer_retry_at = Some(now + RENDERER_RETRY);
            } else {
                self.renderer_retry_at = None;
            }
        }
        let Some(mut egui_state) = self.egui_state.take() else {
            return;
        };
        let input = egui_state.take_egui_input(&window);
        // The drawing rate is shown while something moves: playback, a held key, a drag.
        let moving = self.session.clock().is_playing()
            || self.interface.held_keys.any()
            || self.egui_context.input(|input| input.pointer.any_down());
        if moving {
            self.render_rate.record(now);
        } else {
            self.render_rate.clear();
        }
        self.poll_export();
        let info = FrameInfo {
            render_fps: self.render_rate.per_sec(),
            loading: self.loading.as_ref().map(|job| {
                let names: Vec<String> = job
                    .paths
                    .iter()
                    .map(|path| path.display().to_string())
                    .collect();
                (job.fraction(), names.join("\n"))
            }),
            export: self.export.as_ref().map(|export| ExportProgress {
                written: export.written(),
                frames: export.frames,
                name: export
                    .path
                    .file_name()
                    .map_or_else(String::new, |name| name.to_string_lossy().into_owned()),
                format: export.format,
            }),
            device_name: self
                .renderer
                .as_ref()
                .map(|renderer| renderer.context().device_name().to_owned())
                .unwrap_or_default(),
        };
        let mut requests = Vec::new();
        let mut viewport_points = egui::Rect::NOTHING;
        let interface = &mut self.interface;
        let session = &self.session;
        let recent_files = &self.settings.recent_files;
        let recovery = &self.recovery;
        let mut choices = Vec::new();
        let mut output = self.egui_context.run_ui(input, |ui| {
            viewport_points = interface.show(ui, session, &info, recent_files, &mut requests);
            if let Some(keeper) = recovery {
                keeper.show(ui.ctx(), &mut choices);
            }
        });
        self.carry_out_requests(requests, choices, now, event_loop);
        if self.stopping {
            return;
        }
        egui_state.handle_platform_output(&window, std::mem::take(&mut output.platform_output));
        self.egui_state = Some(egui_state);
        let repaint_delay = output
            .viewport_output
            .get(&egui::ViewportId::ROOT)
            .map_or(Duration::MAX, |viewport| viewport.repaint_delay);
        self.update_title(&window);

        self.session.update_poses();
        let pixels_per_point = output.pixels_per_point;
        let viewport = PixelRect {
            x: (viewport_points.left() * pixels_per_point).round().max(0.0) as u32,
            y: (viewport_points.top() * pixels_per_point).round().max(0.0) as u32,
            width: (viewport_points.width() * pixels_per_point)
                .round()
                .max(1.0) as u32,
            height: (viewport_points.height() * pixels_per_point)
                .round()
                .max(1.0) as u32,
        };
        let aspect = viewport.width as f32 / viewport.height as f32;
        self.view_aspect = aspect;
        let view = self.session.scene_view(aspect);
        let mut overlay = OverlayFrame::from_output(&self.egui_context, output);
        let mut no_area = false;
        if let Some(renderer) = self.renderer.as_mut() {
            let outcome = renderer.render(&view, viewport, &mut overlay);
            let failed_before = std::mem::take(&mut self.failed_frames);
            match outcome {
                Ok(FrameOutcome::Presented | FrameOutcome::Skipped) => {}
                Ok(FrameOutcome::NoArea) => no_area = true,
                Err(RenderError::DeviceLost) => {
                    eprintln!("warning: the GPU device was lost; starting the renderer again");
                    self.restart_renderer(&window);
                }
                // A frame that failed costs nothing but that frame; the edits stay.
                Err(error) if failed_before == 0 => {
                    eprintln!("error: a frame could not be drawn: {error}");
                    self.failed_frames = 1;
                }
                Err(error) => {
                    eprintln!(
                        "error: frames cannot be drawn ({error}); starting the renderer again"
                    );
                    self.restart_renderer(&window);
                }
            }
        }

        let playing = self.session.clock().is_playing();
        let interpolating = playing && self.session.sampling() == Sampling::Linear;
        let state = RedrawState {
            no_area,
            renderer_missing: self.renderer.is_none(),
            changes_every_frame: interpolating || self.interface.held_keys.any(),
            secs_until_shown_frame_changes: self.session.secs_until_shown_frame_changes(),
            loading: self.loading.is_some() || self.export.is_some(),
            egui_repaint_delay: repaint_delay,
            // A copy due is written on time even when nothing else wakes the window.
            recovery_due: self
                .recovery
                .as_ref()
                .and_then(|keeper| keeper.next_due(now)),
        };
        self.next_repaint = match redraw::next_redraw(now, &state) {
            NextRedraw::Now => {
                window.request_redraw();
                None
            }
            NextRedraw::At(at) => Some(at),
            NextRedraw::WhenWoken => None,
        };
    }

    /// Recovers or discards what the recovery window was answered with, then writes or
    /// removes the copies whose documents changed.
    fn carry_out_recovery(&mut self, choices: Vec<Choice>, now: Instant) {
        let Some(keeper) = self.recovery.as_mut() else {
            return;
        };
        // Later choices name offers by their place before earlier ones were taken.
        for choice in choices.into_iter().take(1) {
            if let Some(restored) = keeper.choose(choice) {
                self.session
                    .apply(crate::session::CharactersCommand::Restore(Box::new(
                        restored,
                    )));
            }
        }
        for message in keeper.tick(&self.session, now) {
            eprintln!("{message}");
            if !self.recovery_problem_shown {
                self.recovery_problem_shown = true;
                self.interface.show_error(
                    "Recovery copies",
                    format!(
                        "{message}
The edits are still here; save them to be safe."
                    ),
                );
            }
        }
    }
}

impl App {
    /// Drops the renderer (a new one starts on the next frame) and egui's textures with it.
    fn restart_renderer(&mut self, window: &Window) {
        self.renderer = None;
        // egui must upload its font texture again to the new device.
        self.egui_context = egui::Context::default();
        self.egui_state = Some(new_egui_state(&self.egui_context, window));
    }
}

fn new_egui_state(context: &egui::Context, window: &Window) -> egui_winit::State {
    // Panels and windows change at once: no animation (and still pictures for tests).
    context.all_styles_mut(|style| style.animation_time = 0.0);
    egui_winit::State::new(
        context.clone(),
        egui::ViewportId::ROOT,
        window,
        Some(window.scale_factor() as f32),
        window.theme(),
        None,
    )
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        let [width, height] = self.settings.window_size;
        let attributes = Window::default_attributes()
            .with_title("bvh-studio")
            .with_inner_size(winit::dpi::LogicalSize::new(width, height))
            .with_min_inner_size(winit::dpi::LogicalSize::new(320.0, 240.0));
        let window = match event_loop
            .create_window(attributes)
            .context("cannot open the window")
        {
            Ok(window) => Arc::new(window),
            Err(error) => {
                self.stop(event_loop, Some(error));
                return;
            }
        };
        self.egui_state = Some(new_egui_state(&self.egui_context, &window));
        self.window = Some(window.clone());
        if let Err(error) = self.start_renderer() {
            self.stop(
                event_loop,
                Some(anyhow::Error::new(error).context("cannot start the renderer")),
            );
            return;
        }
        window.request_redraw();
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(window) = self.window.clone() else {
            return;
        };
        // egui asks for a repaint after every redraw: drawing is decided in `frame` instead.
        if !matches!(event, WindowEvent::RedrawRequested)
            && let Some(egui_state) = self.egui_state.as_mut()
        {
            let response = egui_state.on_window_event(&window, &event);
            if response.repaint {
                window.request_redraw();
            }
        }
        match event {
            WindowEvent::CloseRequested => {
                if self.session.has_unsaved_edits() {
                    self.interface.question = Some(Question::CloseWithUnsavedEdits);
                    window.request_redraw();
                } else {
                    self.stop(event_loop, None);
                }
            }
            WindowEvent::Resized(size) => {
                if let Some(renderer) = self.renderer.as_mut() {
                    renderer.resize(size.width, size.height);
                }
                let logical = size.to_logical::<f32>(window.scale_factor());
                if size.width > 0 && size.height > 0 {
                    self.settings.window_size = [logical.width, logical.height];
                }
                window.request_redraw();
            }
            WindowEvent::Focused(false) => self.interface.held_keys.release_all(),
            WindowEvent::RedrawRequested => self.frame(event_loop),
            _ => {}
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        event_loop.set_control_flow(match self.next_repaint {
            Some(at) => ControlFlow::WaitUntil(at),
            None => ControlFlow::Wait,
        });
        if let (Some(at), Some(window)) = (self.next_repaint, &self.window)
            && Instant::now() >= at
        {
            self.next_repaint = None;
            window.request_redraw();
        }
    }

    fn new_events(&mut self, _event_loop: &ActiveEventLoop, cause: winit::event::StartCause) {
        if let winit::event::StartCause::ResumeTimeReached { .. } = cause
            && let Some(window) = &self.window
        {
            self.next_repaint = None;
            window.request_redraw();
        }
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        self.renderer = None;
    }
}

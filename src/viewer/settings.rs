//! What the viewer remembers between runs: recently opened files, the window's size and which
//! panels are shown, as JSON in the platform's state folder for the program (found with the
//! `directories` crate: `$XDG_STATE_HOME/bvh-studio/settings.json` on Linux, the local data
//! folder on platforms without one), and beside it the recovery copies of unsaved work. A
//! settings file where earlier versions kept it (`$XDG_CONFIG_HOME/bvh-studio/`) is moved
//! there on the first start.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// How many recent files are kept.
pub const MAX_RECENT_FILES: usize = 10;

/// The remembered settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// Most recent first.
    pub recent_files: Vec<PathBuf>,
    /// Inner size of the window in logical pixels.
    pub window_size: [f32; 2],
    /// Whether the characters panel is open.
    pub show_characters_panel: bool,
    /// Width of the characters panel in points.
    pub characters_panel_width: f32,
    /// Whether the editor panel is open.
    pub show_editor_panel: bool,
    /// Width of the editor panel in points, as the user left it.
    pub editor_panel_width: f32,
    /// Whether the graph editor is open.
    pub show_graph_editor: bool,
    /// Its height in points.
    pub graph_editor_height: f32,
    /// Motion trails, as the View menu left them.
    pub trails: crate::scene::trails::TrailSettings,
    /// Ghosts, as the View menu left them.
    pub ghosts: crate::scene::trails::GhostSettings,
}

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            recent_files: Vec::new(),
            window_size: [1280.0, 800.0],
            show_characters_panel: true,
            characters_panel_width: 230.0,
            show_editor_panel: true,
            editor_panel_width: 390.0,
            show_graph_editor: false,
            graph_editor_height: crate::viewer::graph_editor::DEFAULT_HEIGHT,
            trails: Default::default(),
            ghosts: Default::default(),
        }
    }
}

/// The program's folders on this platform, if a home folder can be found.
fn project_folders() -> Option<directories::ProjectDirs> {
    directories::ProjectDirs::from("org", "bvh-studio", "bvh-studio")
}

/// The program's state folder: `$XDG_STATE_HOME/bvh-studio` on Linux (what the program
/// remembers and the copies of unsaved work are state, not configuration), else its local data
/// folder.
fn state_folder() -> Option<PathBuf> {
    let folders = project_folders()?;
    Some(
        folders
            .state_dir()
            .unwrap_or_else(|| folders.data_local_dir())
            .to_owned(),
    )
}

/// Where recovery copies of unsaved work are kept: `recovery` beside the settings.
pub fn recovery_folder() -> Option<PathBuf> {
    Some(state_folder()?.join("recovery"))
}

impl Settings {
    /// Where the settings live, if a home folder can be found.
    pub fn default_path() -> Option<PathBuf> {
        Some(state_folder()?.join("settings.json"))
    }

    /// Where earlier versions kept the settings: `$XDG_CONFIG_HOME/bvh-studio/settings.json`,
    /// else `~/.config/bvh-studio/settings.json`.
    pub fn legacy_path() -> Option<PathBuf> {
        let base = std::env::var_os("XDG_CONFIG_HOME")
            .filter(|value| !value.is_empty())
            .map(PathBuf::from)
            .or_else(|| std::env::var_os("HOME").map(|home| PathBuf::from(home).join(".config")))?;
        Some(base.join("bvh-studio").join("settings.json"))
    }

    /// Moves the settings file at `legacy` to `path` when there is none at `path` yet (the
    /// first start of a version that keeps them there); says whether it moved one. The same
    /// path, or no legacy file, moves nothing.
    pub fn migrate(legacy: &Path, path: &Path) -> std::io::Result<bool> {
        if legacy == path || path.exists() || !legacy.is_file() {
            return Ok(false);
        }
        let bytes = std::fs::read(legacy)?;
        if let Some(folder) = path.parent() {
            std::fs::create_dir_all(folder)?;
        }
        crate::bvh::save_atomically(path, &bytes)?;
        // The settings are safe in their new place; an old copy left behind is harmless.
        let _ = std::fs::remove_file(legacy);
        Ok(true)
    }

    /// [`Settings::default_path`], after moving a settings file from
    /// [`Settings::legacy_path`] there (a failed move is reported and the old file kept).
    pub fn migrated_path() -> Option<PathBuf> {
        let path = Settings::default_path()?;
        if let Some(legacy) = Settings::legacy_path()
            && let Err(error) = Settings::migrate(&legacy, &path)
        {
            eprintln!(
                "{}: warning: cannot move the settings to {}: {error}",
                legacy.display(),
                path.display()
            );
        }
        Some(path)
    }

    /// The settings in `path`; defaults when it is missing or unreadable (a damaged file is
    /// replaced on the next save rather than stopping the program).
    pub fn load(path: &Path) -> Settings {
        std::fs::read(path)
            .ok()
            .and_then(|bytes| serde_json::from_slice::<Settings>(&bytes).ok())
            .map(Settings::sanitised)
            .unwrap_or_default()
    }

    fn sanitised(mut self) -> Settings {
        let [width, height] = self.window_size;
        if !(width.is_finite() && height.is_finite() && width >= 200.0 && height >= 150.0) {
            self.window_size = Settings::default().window_size;
        }
        self.window_size = self.window_size.map(|side| side.min(16384.0));
        if !self.characters_panel_width.is_finite() || self.characters_panel_width < 50.0 {
            self.characters_panel_width = Settings::default().characters_panel_width;
        }
        if !self.editor_panel_width.is_finite() || self.editor_panel_width < 50.0 {
            self.editor_panel_width = Settings::default().editor_panel_width;
        }
        self.recent_files.truncate(MAX_RECENT_FILES);
        self
    }

    /// Writes the settings to `path` atomically, making its folder if needed.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        if let Some(folder) = path.parent() {
            std::fs::create_dir_all(folder)?;
        }
        let json = serde_json::to_vec_pretty(self).map_err(std::io::Error::other)?;
        crate::bvh::save_atomically(path, &json)
    }

    /// Puts `file` first in the recent files.
    pub fn remember(&mut self, file: &Path) {
        let file = std::path::absolute(file).unwrap_or_else(|_| file.to_owned());
        self.recent_files.retain(|known| *known != file);
        self.recent_files.insert(0, file);
        self.recent_files.truncate(MAX_RECENT_FILES);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_survive_a_save_and_a_load() {
        let folder = tempfile::tempdir().expect("temp");
        let path = folder.path().join("nested").join("settings.json");
        let mut settings = Settings {
            window_size: [900.0, 600.0],
            show_characters_panel: false,
            editor_panel_width: 320.0,
            trails: crate::scene::trails::TrailSettings {
                shown: true,
                joints: crate::scene::trails::TrailJoints::Selected,
                frames_each_side: None,
            },
            ghosts: crate::scene::trails::GhostSettings {
                shown: true,
                span: crate::scene::trails::GhostSpan::OverClip { spacing: 40 },
            },
            ..Settings::default()
        };
        settings.remember(Path::new("/a/walk.bvh"));
        settings.remember(Path::new("/b/run.bvh"));
        settings.remember(Path::new("/a/walk.bvh"));
        settings.save(&path).expect("saved");
        let loaded = Settings::load(&path);
        assert_eq!(loaded, settings);
        assert_eq!(
            loaded.recent_files,
            vec![PathBuf::from("/a/walk.bvh"), PathBuf::from("/b/run.bvh")]
        );
    }

    #[test]
    fn a_damaged_or_strange_file_gives_usable_settings() {
        let folder = tempfile::tempdir().expect("temp");
        let path = folder.path().join("settings.json");
        std::fs::write(&path, b"{ not json").expect("written");
        assert_eq!(Settings::load(&path), Settings::default());
        std::fs::write(&path, br#"{"window_size": [1, 1e30], "recent_files": []}"#)
            .expect("written");
        assert_eq!(
            Settings::load(&path).window_size,
            Settings::default().window_size
        );
        assert_eq!(
            Settings::load(&folder.path().join("missing")),
            Settings::default()
        );
    }

    #[test]
    fn settings_move_from_the_old_place_once() {
        let folder = tempfile::tempdir().expect("temp");
        let legacy = folder.path().join("old").join("settings.json");
        let path = folder
            .path()
            .join("new")
            .join("bvh-studio")
            .join("settings.json");
        let settings = Settings {
            window_size: [900.0, 700.0],
            ..Settings::default()
        };
        settings.save(&legacy).expect("saved");
        assert!(Settings::migrate(&legacy, &path).expect("moved"));
        assert_eq!(Settings::load(&path), settings);
        assert!(!legacy.exists(), "the old file stayed");
        // Settings already in the new place are not replaced by an old file.
        Settings::default().save(&legacy).expect("saved");
        assert!(!Settings::migrate(&legacy, &path).expect("nothing to do"));
        assert_eq!(Settings::load(&path), settings);
        // The same place, or nothing to move, moves nothing.
        assert!(!Settings::migrate(&path, &path).expect("same"));
        let nowhere = folder.path().join("missing.json");
        assert!(!Settings::migrate(&nowhere, &folder.path().join("x.json")).expect("none"));
    }

    #[test]
    fn only_the_last_ten_files_are_remembered() {
        let mut settings = Settings::default();
        for index in 0..15 {
            settings.remember(Path::new(&format!("/clips/{index}.bvh")));
        }
        assert_eq!(settings.recent_files.len(), MAX_RECENT_FILES);
        assert_eq!(settings.recent_files[0], PathBuf::from("/clips/14.bvh"));
    }
}

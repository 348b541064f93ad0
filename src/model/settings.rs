//! Settings that persist between runs (window size, panel, view, last parameters), as RON in
//! the user's config directory. A corrupt file is reported, kept as `.bak`, and defaults used.

use super::viewer::DragMode;
use super::{OrbitCamera, ViewMode};
use crate::sim::Params;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Everything the viewer remembers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// Window inner size, logical pixels.
    pub window_size: (u32, u32),
    /// The side panel is open.
    pub panel_open: bool,
    /// The last parameters.
    pub params: Params,
    /// The camera.
    pub camera: OrbitCamera,
    /// View mode.
    pub view: ViewMode,
    /// Wireframe overlay.
    pub wireframe: bool,
    /// Pole drag mode.
    pub drag_mode: DragMode,
    /// Force-mode gain, N/m.
    pub force_gain: f32,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            window_size: (1280, 760),
            panel_open: true,
            params: Params::default(),
            camera: OrbitCamera::default(),
            view: ViewMode::Shaded,
            wireframe: false,
            drag_mode: DragMode::Follow,
            force_gain: crate::model::viewer::DEFAULT_FORCE_GAIN,
        }
    }
}

/// The settings file: `$DRAPE_CONFIG_DIR/settings.ron`, else the platform's config directory.
pub fn settings_path() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("DRAPE_CONFIG_DIR") {
        return Some(PathBuf::from(dir).join("settings.ron"));
    }
    directories::ProjectDirs::from("", "", "drape").map(|d| d.config_dir().join("settings.ron"))
}

/// Load settings from `path`: defaults when there is none; when it is corrupt (or holds
/// out-of-range parameters), defaults plus a warning, with the file moved to `.bak`.
pub fn load(path: &Path) -> (Settings, Option<String>) {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(_) => return (Settings::default(), None),
    };
    let parsed = ron::from_str::<Settings>(&text)
        .map_err(|e| ron_error(path, &e))
        .and_then(|s| {
            s.params
                .validate()
                .map(|()| s)
                .map_err(|e| format!("{}: {e}", path.display()))
        });
    match parsed {
        Ok(s) => (s, None),
        Err(e) => {
            let backup = path.with_extension("ron.bak");
            let kept = std::fs::rename(path, &backup).is_ok();
            let warning = format!(
                "settings were corrupt ({e}); using defaults{}",
                if kept {
                    format!(", old file kept as {}", backup.display())
                } else {
                    String::new()
                }
            );
            (Settings::default(), Some(warning))
        }
    }
}

/// Write settings to `path`, creating its directory.
pub fn save(settings: &Settings, path: &Path) -> Result<(), String> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let text = ron::ser::to_string_pretty(settings, ron::ser::PrettyConfig::default())
        .map_err(|e| e.to_string())?;
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// A RON parse error as `file:line:column: what was expected`, one line.
pub fn ron_error(path: &Path, e: &ron::error::SpannedError) -> String {
    format!(
        "{}:{}:{}: {}",
        path.display(),
        e.span.start.line,
        e.span.start.col,
        e.code
    )
}

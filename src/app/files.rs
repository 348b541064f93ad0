//! What the viewer writes beside its screenshots: screenshots, recordings and exports,
//! numbered so that none overwrites another.

use super::export_job::Progress;
use crate::export::{write_glb, ClipRate, GifClip, Take};
use crate::model::scenario::{Player, Scenario};
use crate::model::{FrameOptions, SceneView};
use crate::render::headless::Headless;
use crate::sim::{Params, Simulation};
use std::path::{Path, PathBuf};

/// Where the viewer writes its files: `DRAPE_SCREENSHOT_DIR`, else the working directory.
pub fn output_dir() -> PathBuf {
    std::env::var_os("DRAPE_SCREENSHOT_DIR").map_or_else(|| PathBuf::from("."), PathBuf::from)
}

/// `dir/stem_0001.ext`, or the first number not taken.
pub fn next_free(dir: &Path, stem: &str, ext: &str) -> PathBuf {
    (1..)
        .map(|n| dir.join(format!("{stem}_{n:04}.{ext}")))
        .find(|p| !p.exists())
        .expect("some number is free")
}

/// Save a screenshot; the message for the panel.
pub fn save_screenshot(dir: &Path, image: &image::RgbaImage) -> String {
    let path = next_free(dir, "screenshot", "png");
    match image.save_with_format(&path, image::ImageFormat::Png) {
        Ok(()) => format!("screenshot saved to {}", path.display()),
        Err(e) => format!("cannot save screenshot {}: {e}", path.display()),
    }
}

/// Save a recording as `recording_0001.ron`, ...; its path, or the message saying why not.
pub fn save_recording(dir: &Path, scenario: &Scenario) -> Result<PathBuf, String> {
    if scenario.frames == 0 {
        return Err("nothing recorded: no frame was stepped".into());
    }
    let path = next_free(dir, "recording", "ron");
    let text = format!(
        "// Recorded in the drape viewer: replay with drape run --scenario or drape render \
         --scenario.\n{}\n",
        scenario.to_ron()
    );
    std::fs::write(&path, text)
        .map(|()| path.clone())
        .map_err(|e| format!("cannot save recording {}: {e}", path.display()))
}

/// Export the simulation's current state as `frame_0001.glb`, ...; the panel's message.
pub fn export_frame(dir: &Path, sim: &Simulation, texture_png: &[u8]) -> String {
    let path = next_free(dir, "frame", "glb");
    match write_glb(&Take::still(sim), texture_png, &path) {
        Ok(()) => format!("frame exported to {}", path.display()),
        Err(e) => e.to_string(),
    }
}

/// Replay `scenario` from rest, capturing every frame: what a recording exports.
pub fn replay_take(scenario: &Scenario) -> Result<Take, String> {
    replay_take_with(scenario, &Progress::default())
}

/// [`replay_take`], counting its frames in `progress` and stopping (with an error) when
/// it is cancelled.
fn replay_take_with(scenario: &Scenario, progress: &Progress) -> Result<Take, String> {
    let (sim, player) = from_rest(scenario)?;
    let mut take = Take::new(&sim);
    replay_frames(sim, player, scenario.frames, progress, |_, sim| {
        take.capture(sim).map_err(|e| e.to_string())
    })?;
    Ok(take)
}

/// The simulation a recording starts from, at rest with its initial settings, and the
/// player of its events.
fn from_rest(scenario: &Scenario) -> Result<(Simulation, Player), String> {
    let mut params = Params::default();
    scenario
        .apply_initial(&mut params)
        .map_err(|e| e.to_string())?;
    let sim = Simulation::new(params).map_err(|e| e.to_string())?;
    Ok((sim, Player::new(scenario.clone())))
}

/// Step `frames` frames, handing `each` the frame number (1-based) and the state after it,
/// counting them in `progress` and stopping with [`CANCELLED`] when it is cancelled.
fn replay_frames(
    mut sim: Simulation,
    mut player: Player,
    frames: u32,
    progress: &Progress,
    mut each: impl FnMut(u32, &Simulation) -> Result<(), String>,
) -> Result<(), String> {
    progress.start(frames);
    for frame in 1..=frames {
        if progress.cancelled() {
            return Err(CANCELLED.into());
        }
        player.step(&mut sim).map_err(|e| e.to_string())?;
        progress.tick();
        each(frame, &sim)?;
    }
    Ok(())
}

/// What a cancelled export says.
const CANCELLED: &str = "cancelled; nothing was written";

/// Export a recording, replayed, as `stem.glb` (the recording's own name when it was
/// saved); the panel's message.
pub fn export_recording(
    dir: &Path,
    saved_as: Option<&Path>,
    scenario: &Scenario,
    texture_png: &[u8],
) -> String {
    export_recording_with(dir, saved_as, scenario, texture_png, &Progress::default())
}

/// [`export_recording`], counting its frames in `progress` and writing nothing when it is
/// cancelled.
pub fn export_recording_with(
    dir: &Path,
    saved_as: Option<&Path>,
    scenario: &Scenario,
    texture_png: &[u8],
    progress: &Progress,
) -> String {
    let path = saved_as.map_or_else(
        || next_free(dir, "recording", "glb"),
        |p| p.with_extension("glb"),
    );
    match replay_take_with(scenario, progress)
        .and_then(|take| write_glb(&take, texture_png, &path).map_err(|e| e.to_string()))
    {
        Ok(()) => format!("recording exported to {}", path.display()),
        Err(e) if e == CANCELLED => format!("export {e}"),
        Err(e) => format!("cannot export the recording: {e}"),
    }
}

/// The size of a recording's GIF, pixels: small enough to share, big enough to see the folds.
pub const RECORDING_GIF_SIZE: (u32, u32) = (640, 360);
/// A recording's GIF's frames a second.
pub const RECORDING_GIF_FPS: u32 = 15;

/// Replay `scenario` from rest and write it as a looping GIF, `stem.gif` beside where the
/// recording was saved (or `recording_0001.gif`, ...), drawn shaded with `flag` from the
/// recording's camera; the panel's message.
pub fn export_recording_gif(
    dir: &Path,
    saved_as: Option<&Path>,
    scenario: &Scenario,
    flag: &image::RgbaImage,
) -> String {
    export_recording_gif_with(dir, saved_as, scenario, flag, &Progress::default())
}

/// [`export_recording_gif`], counting its frames in `progress` and writing nothing when it
/// is cancelled.
pub fn export_recording_gif_with(
    dir: &Path,
    saved_as: Option<&Path>,
    scenario: &Scenario,
    flag: &image::RgbaImage,
    progress: &Progress,
) -> String {
    let path = saved_as.map_or_else(
        || next_free(dir, "recording", "gif"),
        |p| p.with_extension("gif"),
    );
    match write_recording_gif(&path, scenario, flag, progress) {
        Ok(frames) => format!(
            "recording saved as a {frames}-frame GIF to {}",
            path.display()
        ),
        Err(e) if e == CANCELLED => format!("GIF {e}"),
        Err(e) => format!("cannot save the recording as a GIF: {e}"),
    }
}

fn write_recording_gif(
    path: &Path,
    scenario: &Scenario,
    flag: &image::RgbaImage,
    progress: &Progress,
) -> Result<u32, String> {
    let (sim, player) = from_rest(scenario)?;
    let rate = ClipRate::new(RECORDING_GIF_FPS, sim.params().time_step);
    let (w, h) = RECORDING_GIF_SIZE;
    let mut clip = GifClip::create(path, (w, h), rate.frames_of(scenario.frames), rate)
        .map_err(|e| e.to_string())?;
    let mut renderer = Headless::new(w, h, flag).map_err(|e| e.to_string())?;
    let options = FrameOptions {
        camera: scenario.camera.unwrap_or_default(),
        ..FrameOptions::default()
    };
    // Cancelled, the clip is dropped unfinished and removes its file.
    replay_frames(sim, player, scenario.frames, progress, |frame, sim| {
        if !rate.takes(frame) {
            return Ok(());
        }
        let image = renderer
            .render(&SceneView::of(sim), &options)
            .map_err(|e| e.to_string())?;
        clip.push(&image).map_err(|e| e.to_string())
    })?;
    clip.finish().map_err(|e| e.to_string())
}

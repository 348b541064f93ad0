//! A recording's export (glTF or GIF) on a worker thread, so the window stays interactive
//! while it replays: how far it is, Cancel, and the panel's message when it ends.

use super::files;
use crate::model::scenario::Scenario;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

/// What a recording is exported as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportKind {
    /// An animated glTF binary.
    Gltf,
    /// A looping animated GIF.
    Gif,
}

/// How far an export is, and whether it was asked to stop: shared by the worker, which
/// counts its frames and looks for Cancel between them, and the window, which shows them.
#[derive(Debug, Default)]
pub struct Progress {
    done: AtomicU32,
    total: AtomicU32,
    cancelled: AtomicBool,
}

impl Progress {
    /// Frames done and frames in all.
    pub fn frames(&self) -> (u32, u32) {
        (
            self.done.load(Ordering::Relaxed),
            self.total.load(Ordering::Relaxed),
        )
    }

    /// Ask the export to stop at its next frame; it then writes nothing.
    pub fn cancel(&self) {
        self.cancelled.store(true, Ordering::Relaxed);
    }

    /// Whether Cancel was asked for.
    pub fn cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }

    pub(crate) fn start(&self, total: u32) {
        self.total.store(total, Ordering::Relaxed);
        self.done.store(0, Ordering::Relaxed);
    }

    pub(crate) fn tick(&self) {
        self.done.fetch_add(1, Ordering::Relaxed);
    }
}

/// An export running on its own thread.
pub struct ExportJob {
    kind: ExportKind,
    progress: Arc<Progress>,
    worker: Option<JoinHandle<String>>,
}

/// What an export needs of the window: where to write, the recording and the flag's
/// texture (as PNG bytes for glTF, as pixels for the GIF).
pub struct ExportInput {
    /// The folder the viewer writes its files to.
    pub dir: PathBuf,
    /// Where the recording was saved: its export takes the same name.
    pub saved_as: Option<PathBuf>,
    /// The recording.
    pub scenario: Scenario,
    /// The flag's texture as PNG.
    pub texture_png: Vec<u8>,
    /// The flag's texture.
    pub flag: image::RgbaImage,
}

impl ExportJob {
    /// Start exporting `input` as `kind`, reporting to `progress`.
    pub fn start(kind: ExportKind, input: ExportInput, progress: Arc<Progress>) -> ExportJob {
        let shared = Arc::clone(&progress);
        let worker = std::thread::spawn(move || {
            let ExportInput {
                dir,
                saved_as,
                scenario,
                texture_png,
                flag,
            } = input;
            let saved_as = saved_as.as_deref();
            match kind {
                ExportKind::Gltf => {
                    files::export_recording_with(&dir, saved_as, &scenario, &texture_png, &shared)
                }
                ExportKind::Gif => {
                    files::export_recording_gif_with(&dir, saved_as, &scenario, &flag, &shared)
                }
            }
        });
        ExportJob {
            kind,
            progress,
            worker: Some(worker),
        }
    }

    /// What is being written, for the panel.
    pub fn kind(&self) -> ExportKind {
        self.kind
    }

    /// Frames done and frames in all.
    pub fn frames(&self) -> (u32, u32) {
        self.progress.frames()
    }

    /// Ask it to stop; it writes nothing.
    pub fn cancel(&self) {
        self.progress.cancel();
    }

    /// The panel's message once the export has ended, else `None` (it is still running).
    pub fn finished(&mut self) -> Option<String> {
        if !self.worker.as_ref().is_some_and(JoinHandle::is_finished) {
            return None;
        }
        self.worker.take().map(joined)
    }

    /// Wait for the export to end and return its message.
    pub fn wait(mut self) -> String {
        self.worker.take().map(joined).unwrap_or_default()
    }
}

/// The message of an export's ended worker.
fn joined(worker: JoinHandle<String>) -> String {
    worker
        .join()
        .unwrap_or_else(|_| "the export stopped on an internal error".into())
}

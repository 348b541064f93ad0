//! Helpers the viewer's tests share.

use drape::model::viewer::{Button, InputEvent, Viewer};
use glam::Vec2;

/// A left press at `pos` in the scene (not over the panel).
pub fn press(v: &mut Viewer, pos: Vec2) {
    v.handle(InputEvent::Press {
        button: Button::Left,
        pos,
        shift: false,
        over_panel: false,
    });
}

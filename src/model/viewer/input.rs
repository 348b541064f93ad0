//! Input: the events the window (or a test) feeds the viewer, and how presses, moves and
//! keys become pole drags, cloth grabs, camera moves and commands.

use super::{DragMode, Viewer, POLE_PICK_PIXELS};
use crate::model::camera::{pick_cylinder, pick_triangle, OrbitCamera, Ray};
use crate::model::compare::map_point;
use crate::model::view::ViewMode;
use crate::sim::{FrameInput, Grab, PoleDrive, POLE_LENGTH};
use glam::{Vec2, Vec3};

/// A mouse button.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Button {
    /// Drags the pole or the cloth (with Shift: pans).
    Left,
    /// Orbits.
    Right,
    /// Pans.
    Middle,
}

/// A key the viewer reacts to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Key {
    /// Pause or resume.
    Space,
    /// One step.
    N,
    /// Reset the cloth.
    R,
    /// Let the cloth go of the pole (L).
    L,
    /// Wireframe on or off.
    W,
    /// Next view mode.
    V,
    /// Reset the view.
    F,
    /// Screenshot.
    F12,
    /// Start or stop recording a scenario.
    F5,
    /// Export the current frame as glTF.
    F6,
    /// The controls overlay (H or ?).
    H,
    /// Quit.
    Escape,
}

/// One input event in screen coordinates (pixels, origin top-left).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InputEvent {
    /// A button went down at `pos`; `over_panel` when the UI panel is under the pointer.
    Press {
        /// Which button.
        button: Button,
        /// Where.
        pos: Vec2,
        /// Shift held.
        shift: bool,
        /// The pointer is over the side panel.
        over_panel: bool,
    },
    /// The pointer moved to `pos`.
    Move {
        /// Where.
        pos: Vec2,
    },
    /// A button went up.
    Release {
        /// Which button.
        button: Button,
    },
    /// The wheel turned by `lines` notches (positive away from the user).
    Wheel {
        /// Notches.
        lines: f32,
        /// The pointer is over the side panel.
        over_panel: bool,
    },
    /// A double click at `pos`.
    DoubleClick {
        /// Where.
        pos: Vec2,
        /// The pointer is over the side panel.
        over_panel: bool,
    },
    /// A key was pressed.
    Key(Key),
}

/// Something the window must do in answer to an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// Close the window.
    Quit,
    /// Save a screenshot.
    Screenshot,
    /// Start recording, or stop and save the recording.
    Record,
    /// Export the current frame.
    Export,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Drag {
    None,
    /// Dragging the pole: the grabbed point's offset from the pole, and the drag plane.
    Pole {
        grab_offset: Vec3,
        normal: Vec3,
        anchor: Vec3,
    },
    /// Dragging a cloth point on a plane through it facing the camera.
    Cloth {
        point: u32,
        plane_point: Vec3,
        normal: Vec3,
    },
    Orbit,
    Pan,
}

impl Viewer {
    /// The user's input for the next solver step.
    pub fn frame_input(&self) -> FrameInput {
        let pole = match (self.drag, self.pole_force()) {
            (Drag::Pole { .. }, Some(f)) => PoleDrive::Force(f),
            (Drag::Pole { .. }, None) => PoleDrive::Follow(self.pole_target),
            _ => PoleDrive::Hold,
        };
        FrameInput {
            pole,
            grab: self.grab,
        }
    }

    /// The force-mode push on the pole now: `gain` N per metre from the grabbed point to the
    /// cursor, critically damped against the pole's velocity (for the cloth's mass, which
    /// carries the push once distribution shares it), so the pole settles under the cursor
    /// instead of swinging past it.
    pub fn pole_force(&self) -> Option<Vec3> {
        let (Drag::Pole { grab_offset, .. }, Some(target)) = (self.drag, self.force_target) else {
            return None;
        };
        let pole = self.sim.pole();
        let damping = 2.0 * (self.force_gain * self.sim.params().mass).sqrt();
        Some((target - (pole.offset + grab_offset)) * self.force_gain - pole.velocity * damping)
    }

    /// The force arrow to draw in force mode: from (screen), to (screen), force in N.
    pub fn force_arrow(&self) -> Option<(Vec2, Vec2, Vec3)> {
        let (Drag::Pole { grab_offset, .. }, Some(f)) = (self.drag, self.pole_force()) else {
            return None;
        };
        let from = self
            .camera
            .project(self.sim.pole().offset + grab_offset, self.scene_viewport())?;
        let shift = self.cursor - self.local(self.cursor);
        Some((from + shift, self.cursor, f))
    }

    /// True while the user drags something in the scene (pole, cloth or camera).
    pub fn dragging(&self) -> bool {
        self.drag != Drag::None
    }

    /// The cloth point being pulled, if any.
    pub fn grabbed_point(&self) -> Option<u32> {
        self.grab.map(|g| g.point)
    }

    fn ray(&self, pos: Vec2) -> Ray {
        self.camera.pick_ray(pos, self.scene_viewport())
    }

    fn plane_hit(ray: &Ray, point: Vec3, normal: Vec3) -> Option<Vec3> {
        let denom = ray.direction.dot(normal);
        if denom.abs() < 1e-6 {
            return None;
        }
        let t = (point - ray.origin).dot(normal) / denom;
        (t > 0.0).then(|| ray.at(t))
    }

    /// The point on the pole under the cursor, if the cursor is near the pole on screen.
    fn pick_pole(&self, pos: Vec2) -> Option<Vec3> {
        let capsule = self.sim.pole_capsule();
        let ray = self.ray(pos);
        if let Some(t) = pick_cylinder(&ray, capsule.foot, POLE_LENGTH, capsule.radius) {
            return Some(ray.at(t));
        }
        let viewport = self.scene_viewport();
        let foot = self.camera.project(capsule.foot, viewport)?;
        let top = self
            .camera
            .project(capsule.foot + Vec3::Y * POLE_LENGTH, viewport)?;
        let seg = top - foot;
        let s = ((pos - foot).dot(seg) / seg.length_squared().max(1e-6)).clamp(0.0, 1.0);
        if (foot + seg * s).distance(pos) > POLE_PICK_PIXELS {
            return None;
        }
        Some(capsule.foot + Vec3::Y * (POLE_LENGTH * s))
    }

    fn start_drag(&mut self, pos: Vec2) {
        let forward = (self.camera.target - self.camera.eye()).normalize();
        let ray = self.ray(pos);
        // The flag under the cursor: the right one when the press is on its half.
        let picked = match &self.compare {
            Some(side) if self.drag_right => &side.sim,
            _ => &self.sim,
        };
        let cloth_hit = pick_triangle(&ray, picked.positions(), &picked.grid().triangles);
        let pole_hit = self.pick_pole(pos).map(|p| (p, p.distance(ray.origin)));
        match (cloth_hit, pole_hit) {
            (Some((t, tri, u, v)), pole) if pole.is_none_or(|(_, d)| t < d) => {
                let tri = picked.grid().triangles[tri];
                // The triangle's corner nearest the hit: the largest barycentric weight.
                let weights = [1.0 - u - v, u, v];
                let corner = (0..3).fold(
                    0,
                    |best, i| if weights[i] > weights[best] { i } else { best },
                );
                let plane_point = picked.positions()[tri[corner] as usize];
                let point = map_point(picked.grid(), self.sim.grid(), tri[corner]);
                if self.sim.grid().attached.contains(&point) {
                    return self.start_pole_drag(ray.at(t), forward);
                }
                self.drag = Drag::Cloth {
                    point,
                    plane_point,
                    normal: forward,
                };
                self.grab = Some(Grab {
                    point,
                    target: plane_point,
                });
            }
            (_, Some((p, _))) => self.start_pole_drag(p, forward),
            _ => {}
        }
    }

    fn start_pole_drag(&mut self, hit: Vec3, normal: Vec3) {
        let offset = self.sim.pole().offset;
        self.drag = Drag::Pole {
            grab_offset: hit - offset,
            normal,
            anchor: hit,
        };
        self.pole_target = offset;
        self.force_target = (self.drag_mode == DragMode::Force).then_some(hit);
    }

    fn drag_to(&mut self, pos: Vec2, delta: Vec2) {
        match self.drag {
            Drag::Pole {
                grab_offset,
                normal,
                anchor,
            } => {
                let ray = self.ray(pos);
                if let Some(hit) = Self::plane_hit(&ray, anchor, normal) {
                    match self.drag_mode {
                        DragMode::Follow => self.pole_target = hit - grab_offset,
                        DragMode::Force => self.force_target = Some(hit),
                    }
                }
            }
            Drag::Cloth {
                point,
                plane_point,
                normal,
            } => {
                if let Some(hit) = Self::plane_hit(&self.ray(pos), plane_point, normal) {
                    self.grab = Some(Grab { point, target: hit });
                }
            }
            Drag::Orbit => self.camera.orbit(delta),
            Drag::Pan => self.camera.pan(delta, self.viewport.y),
            Drag::None => {}
        }
    }

    /// Feed one input event; returns what the window must do, if anything.
    pub fn handle(&mut self, event: InputEvent) -> Option<Command> {
        match event {
            InputEvent::Press {
                button,
                pos,
                shift,
                over_panel,
            } => {
                self.cursor = pos;
                if over_panel || self.drag != Drag::None {
                    return None;
                }
                self.drag_right = self.compare.is_some() && pos.x >= self.scene_viewport().x;
                let pos = self.local(pos);
                match (button, shift) {
                    (Button::Left, false) => self.start_drag(pos),
                    (Button::Left, true) | (Button::Middle, _) => self.drag = Drag::Pan,
                    (Button::Right, _) => self.drag = Drag::Orbit,
                }
            }
            InputEvent::Move { pos } => {
                let delta = pos - self.cursor;
                self.cursor = pos;
                self.drag_to(self.local(pos), delta);
            }
            InputEvent::Release { .. } => {
                if let Drag::Pole { .. } = self.drag {
                    // The pole stays where it is.
                    self.pole_target = self.sim.pole().offset;
                }
                self.drag = Drag::None;
                self.grab = None;
                self.force_target = None;
            }
            InputEvent::Wheel { lines, over_panel } => {
                if !over_panel {
                    self.camera.zoom(lines);
                }
            }
            InputEvent::DoubleClick { over_panel, .. } => {
                if !over_panel {
                    self.camera = OrbitCamera::default();
                }
            }
            InputEvent::Key(key) => match key {
                Key::Space => self.paused = !self.paused,
                Key::N => self.step_once = true,
                Key::R => self.reset(),
                Key::L => self.release(),
                Key::W => self.wireframe = !self.wireframe,
                Key::V => {
                    self.view = match self.view {
                        ViewMode::Shaded => ViewMode::Strain,
                        _ => ViewMode::Shaded,
                    }
                }
                Key::F => self.camera = OrbitCamera::default(),
                Key::F12 => return Some(Command::Screenshot),
                Key::F5 => return Some(Command::Record),
                Key::F6 => return Some(Command::Export),
                Key::H => self.show_help = !self.show_help,
                Key::Escape => return Some(Command::Quit),
            },
        }
        None
    }
}

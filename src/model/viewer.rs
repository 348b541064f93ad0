//! The viewer's state and input mapping, free of any window: screen-space pointer and key
//! events in, pole drags, cloth grabs, camera moves and commands out. The window feeds it
//! winit's events; tests feed it synthetic ones.

use super::view::{FrameOptions, SceneView, ViewMode};
use crate::model::camera::{pick_cylinder, pick_triangle, OrbitCamera, Ray};
use crate::model::compare::{map_point, CompareError, Side};
use crate::model::recorder::Recorder;
use crate::model::scenario::{Action, Player, Scenario, ScenarioError};
use crate::sim::POLE_LENGTH;
use crate::sim::{
    FrameInput, Grab, Metrics, ParamError, Params, PoleDrive, Simulation, StepReport,
};
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// Frames kept for the stats plots (about 8 s at 60 fps).
pub const HISTORY: usize = 480;
/// Most solver steps one displayed frame may catch up on.
pub const MAX_CATCH_UP_STEPS: usize = 4;
/// Solver time per displayed frame beyond which the viewer drops time (slow motion) rather
/// than freeze.
pub const SOLVER_BUDGET: Duration = Duration::from_millis(30);
/// Force-mode newtons per metre of drag: a 0.1 m pull carries the default flag's 2 N weight,
/// which a stiff cloth hangs on the pole in full.
pub const DEFAULT_FORCE_GAIN: f32 = 20.0;
/// How close (pixels) the cursor must come to the pole on screen to grab it.
pub const POLE_PICK_PIXELS: f32 = 12.0;

/// What a left-drag on the pole does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DragMode {
    /// The pole follows the cursor (inverse dynamics on S).
    #[default]
    Follow,
    /// The drag vector is a force on S, as in the paper's Fig. 3.
    Force,
}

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
enum Drag {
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

/// Rolling statistics for the panel.
#[derive(Debug, Clone, Default)]
pub struct Stats {
    /// Display frame times, ms.
    pub frame_ms: VecDeque<f32>,
    /// Max structural strain per displayed frame.
    pub max_strain: VecDeque<f32>,
    /// The last solver step's report.
    pub report: StepReport,
    /// The cloth's metrics after the last step.
    pub metrics: Metrics,
    /// Solver steps taken in the last displayed frame.
    pub steps_last_frame: usize,
    /// Smoothed display frames per second.
    pub fps: f32,
}

/// The viewer: simulation, camera, view options and the state of the current drag.
pub struct Viewer {
    /// The simulation, whose parameters are the only ones: the panel edits a copy and
    /// hands it to [`Viewer::set_params`].
    pub sim: Simulation,
    /// The camera.
    pub camera: OrbitCamera,
    /// How the cloth is coloured.
    pub view: ViewMode,
    /// Grid lines over the cloth.
    pub wireframe: bool,
    /// Paused: the solver does not step (except with N).
    pub paused: bool,
    /// Follow or force mode for pole drags.
    pub drag_mode: DragMode,
    /// Force per metre of drag in force mode, N/m.
    pub force_gain: f32,
    /// The controls overlay is shown.
    pub show_help: bool,
    /// The scene's viewport size in pixels.
    pub viewport: Vec2,
    /// A message for the panel (errors, screenshot paths).
    pub message: Option<String>,
    /// True while the solver cannot keep up and simulated time runs slower than real time.
    pub slow_motion: bool,
    /// The frame at which the exact intersection counts are next taken.
    counts_due: u64,
    /// Rolling statistics.
    pub stats: Stats,
    /// A scenario being played, if any.
    pub player: Option<Player>,
    /// What the user does, being recorded as a scenario.
    recorder: Option<Recorder>,
    /// The last recording made, for export.
    pub last_recording: Option<Scenario>,
    /// The right flag while Compare is on: other settings, the same input.
    pub compare: Option<Side>,
    /// The current drag began on the right half (Compare).
    drag_right: bool,
    drag: Drag,
    cursor: Vec2,
    pole_target: Vec3,
    /// In force mode: the point on the drag plane under the cursor.
    force_target: Option<Vec3>,
    grab: Option<Grab>,
    step_once: bool,
    accumulator: f64,
    /// The solver state before the last step, for drawing between the last two states.
    previous: Vec<Vec3>,
    previous_pole: Vec3,
    /// The interpolated positions last drawn.
    display: Vec<Vec3>,
}

impl Viewer {
    /// A viewer of a new simulation with `params`.
    pub fn new(params: Params) -> Result<Viewer, ParamError> {
        let mut sim = Simulation::new(params)?;
        // The panel shows each stage's share of the solver's time.
        sim.set_stage_timing(true);
        Ok(Viewer {
            sim,
            camera: OrbitCamera::default(),
            view: ViewMode::Shaded,
            wireframe: false,
            paused: false,
            drag_mode: DragMode::Follow,
            force_gain: crate::model::viewer::DEFAULT_FORCE_GAIN,
            show_help: false,
            viewport: Vec2::new(1280.0, 720.0),
            message: None,
            slow_motion: false,
            counts_due: 0,
            stats: Stats::default(),
            player: None,
            recorder: None,
            last_recording: None,
            compare: None,
            drag_right: false,
            drag: Drag::None,
            cursor: Vec2::ZERO,
            pole_target: Vec3::ZERO,
            force_target: None,
            grab: None,
            step_once: false,
            accumulator: 0.0,
            previous: Vec::new(),
            previous_pole: Vec3::ZERO,
            display: Vec::new(),
        })
    }

    /// How far the display is between the last two solver states: the accumulator's share
    /// of a solver step (1 when paused: the last state as it is).
    pub fn interpolation(&self) -> f32 {
        let h = f64::from(self.sim.params().time_step);
        if self.paused || self.previous.len() != self.sim.positions().len() {
            1.0
        } else {
            (self.accumulator / h).clamp(0.0, 1.0) as f32
        }
    }

    /// What to draw now: the cloth and pole interpolated between the last two solver states
    /// at [`Viewer::interpolation`], so any display rate shows smooth motion on the fixed
    /// solver step (the usual fixed step with interpolation).
    pub fn display_scene(&mut self) -> SceneView<'_> {
        let t = self.interpolation();
        let current = self.sim.positions();
        self.display.clear();
        if t >= 1.0 {
            self.display.extend_from_slice(current);
        } else {
            self.display.extend(
                self.previous
                    .iter()
                    .zip(current)
                    .map(|(a, b)| a.lerp(*b, t)),
            );
        }
        let mut scene = SceneView::of(&self.sim);
        let offset = self.sim.pole().offset;
        let pole_offset = if t >= 1.0 {
            offset
        } else {
            self.previous_pole.lerp(offset, t)
        };
        scene.pole.foot += pole_offset - offset;
        scene.positions = &self.display;
        scene
    }

    /// Play `scenario` from its first frame (its `set` list applied first). A scenario that
    /// does not fit the cloth (a grab outside the grid) is an error and changes nothing.
    pub fn play(&mut self, scenario: Scenario) -> Result<(), ScenarioError> {
        let mut params = self.sim.params().clone();
        let param = |source| ScenarioError::Param {
            path: scenario.origin.path.clone(),
            source,
        };
        scenario.apply_initial(&mut params).map_err(param)?;
        scenario.check_grid((params.nx, params.ny))?;
        if let Some(camera) = scenario.camera {
            self.camera = camera;
        }
        self.set_params(params).map_err(param)?;
        self.sim.reset();
        self.player = Some(Player::new(scenario));
        Ok(())
    }

    /// Give the simulation new parameters (no jump; a new mesh size rebuilds). On error
    /// nothing changes.
    pub fn set_params(&mut self, params: Params) -> Result<(), ParamError> {
        let rebuild = self.sim.params().needs_rebuild(&params);
        self.sim.set_params(params)?;
        if rebuild {
            self.counts_due = 0;
            self.previous.clear();
        }
        if self
            .grab
            .is_some_and(|g| g.point as usize >= self.sim.positions().len())
        {
            self.grab = None;
            self.drag = Drag::None;
        }
        Ok(())
    }

    /// Put the cloth back at rest and end any drag.
    pub fn reset(&mut self) {
        if let Some(r) = &mut self.recorder {
            r.instant(Action::Reset, self.sim.params());
        }
        self.sim.reset();
        if let Some(side) = &mut self.compare {
            side.reset();
        }
        self.counts_due = 0;
        self.previous.clear();
        self.drag = Drag::None;
        self.grab = None;
        self.force_target = None;
        self.pole_target = Vec3::ZERO;
        if let Some(p) = &self.player {
            self.player = Some(Player::new(p.scenario().clone()));
        }
    }

    /// Let the cloth go of the pole (until the next reset).
    pub fn release(&mut self) {
        if let Some(r) = &mut self.recorder {
            r.instant(Action::Release, self.sim.params());
        }
        self.sim.release();
        if let Some(side) = &mut self.compare {
            side.sim.release();
        }
    }

    /// Compare on with the right flag's settings `text` (`method=paper,alpha=1`, over the
    /// current parameters), or off with `None`. Both flags start again from rest; on error
    /// nothing changes.
    pub fn set_compare(&mut self, text: Option<&str>) -> Result<(), CompareError> {
        self.compare = match text {
            Some(text) => Some(Side::new(self.sim.params(), text)?),
            None => None,
        };
        self.reset();
        Ok(())
    }

    /// The size of the viewport one flag is drawn in: the scene's, or half of it while
    /// comparing.
    pub fn scene_viewport(&self) -> Vec2 {
        if self.compare.is_some() {
            Vec2::new((self.viewport.x * 0.5).floor().max(1.0), self.viewport.y)
        } else {
            self.viewport
        }
    }

    /// A screen position in the viewport of the flag the drag is on.
    fn local(&self, pos: Vec2) -> Vec2 {
        if self.drag_right {
            pos - Vec2::new(self.scene_viewport().x, 0.0)
        } else {
            pos
        }
    }

    /// The right flag to draw, interpolated as the left is, on the left's strain scale.
    pub fn display_compare_scene(&mut self) -> Option<SceneView<'_>> {
        let t = self.interpolation();
        let tau_c = self.sim.params().tau_c;
        Some(self.compare.as_mut()?.scene(t, tau_c))
    }

    /// Start recording: the cloth starts again from rest (a new simulation of the current
    /// parameters, as a replay starts), and from now on every step is recorded.
    pub fn start_recording(&mut self) {
        let params = self.sim.params().clone();
        self.reset();
        match Simulation::new(params.clone()) {
            Ok(sim) => {
                self.sim = sim;
                self.sim.set_stage_timing(true);
            }
            Err(e) => {
                self.message = Some(format!("cannot record: {e}"));
                return;
            }
        }
        self.recorder = Some(Recorder::start(&params, self.camera));
        self.message = Some("recording from rest: F5 or Stop to save it".into());
    }

    /// Stop recording and return the scenario recorded (also kept for export).
    pub fn stop_recording(&mut self) -> Option<Scenario> {
        let scenario = self.recorder.take()?.finish();
        self.last_recording = Some(scenario.clone());
        Some(scenario)
    }

    /// Frames recorded so far while recording, else `None`.
    pub fn recording(&self) -> Option<u32> {
        self.recorder.as_ref().map(Recorder::frames)
    }

    /// What to draw this frame.
    pub fn frame_options(&self) -> FrameOptions {
        FrameOptions {
            camera: self.camera,
            view: self.view,
            wireframe: self.wireframe,
            show_attachments: true,
        }
    }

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

    /// Step the solver one frame now (whatever the clock), as N does.
    pub fn step_now(&mut self) -> StepReport {
        self.previous.clear();
        self.previous.extend_from_slice(self.sim.positions());
        self.previous_pole = self.sim.pole().offset;
        if let Some(r) = &mut self.recorder {
            r.params(self.sim.params());
        }
        let played = match &mut self.player {
            Some(p) if p.frame() <= p.scenario().frames && self.drag == Drag::None => {
                let frame = p.frame();
                let instants: Vec<Action> = p
                    .scenario()
                    .events
                    .iter()
                    .filter(|e| e.start == frame && e.action.is_instant())
                    .map(|e| e.action.clone())
                    .collect();
                match p.prepare(&mut self.sim) {
                    Ok(input) => {
                        if let Some(r) = &mut self.recorder {
                            r.replayed(&instants, self.sim.params());
                        }
                        Some(input)
                    }
                    Err(e) => {
                        self.message = Some(format!("scenario stopped: {e}"));
                        self.player = None;
                        Some(FrameInput::default())
                    }
                }
            }
            _ => None,
        };
        let input = played.unwrap_or_else(|| self.frame_input());
        if let Some(r) = &mut self.recorder {
            let nx = self.sim.grid().nx as u32;
            r.step(&input, |i| (i % nx, i / nx));
        }
        if let Some(side) = &mut self.compare {
            if let Err(e) = side.step_beside(&self.sim, &input) {
                self.message = Some(e.to_string());
            }
        }
        let report = self.sim.step(&input);
        self.stats.report = report;
        report
    }

    /// Advance by `dt` seconds of real time on the fixed solver step (accumulator with a cap
    /// on catch-up steps and a time budget), so the cloth behaves the same at 30 or 144 fps.
    /// Returns the number of solver steps taken.
    pub fn advance(&mut self, dt: f64) -> usize {
        let h = f64::from(self.sim.params().time_step);
        let mut steps = 0;
        if self.paused {
            self.accumulator = 0.0;
            if std::mem::take(&mut self.step_once) {
                self.step_now();
                steps = 1;
            }
        } else {
            self.accumulator += dt.clamp(0.0, 0.25);
            let started = Instant::now();
            self.slow_motion = false;
            while self.accumulator >= h {
                if steps == MAX_CATCH_UP_STEPS || started.elapsed() > SOLVER_BUDGET {
                    // Drop the time we cannot simulate: slow motion, not a frozen window.
                    self.slow_motion = true;
                    self.accumulator = 0.0;
                    break;
                }
                self.step_now();
                self.accumulator -= h;
                steps += 1;
            }
        }
        if steps > 0 {
            self.update_metrics();
        }
        self.stats.steps_last_frame = steps;
        push_capped(&mut self.stats.frame_ms, (dt * 1000.0) as f32);
        push_capped(&mut self.stats.max_strain, self.stats.metrics.max_strain);
        if dt > 0.0 {
            let fps = (1.0 / dt) as f32;
            self.stats.fps = if self.stats.fps == 0.0 {
                fps
            } else {
                self.stats.fps * 0.9 + fps * 0.1
            };
        }
        steps
    }
}

/// Fewest frames between the viewer's exact intersection counts.
const COUNTS_EVERY: u64 = 10;

/// Share of the frame time the exact counts may take on average (their stride grows with
/// their cost, which is milliseconds at 50 x 50 and half a second at 512 x 512).
const COUNTS_SHARE_S_PER_FRAME: f64 = 0.0005;

impl Viewer {
    /// The metrics after a step: the cheap ones every time, the exact intersection counts
    /// when they are due (kept from the last count in between).
    fn update_metrics(&mut self) {
        let frame = self.sim.frame();
        if frame < self.counts_due {
            if let Some(side) = &mut self.compare {
                let last = side.metrics;
                side.metrics = Metrics {
                    self_intersections: last.self_intersections,
                    pole_crossings: last.pole_crossings,
                    ..side.sim.strain_metrics()
                };
            }
            let last = self.stats.metrics;
            self.stats.metrics = Metrics {
                self_intersections: last.self_intersections,
                pole_crossings: last.pole_crossings,
                ..self.sim.strain_metrics()
            };
            return;
        }
        let started = Instant::now();
        self.stats.metrics = self.sim.metrics();
        if let Some(side) = &mut self.compare {
            side.metrics = side.sim.metrics();
        }
        let stride = (started.elapsed().as_secs_f64() / COUNTS_SHARE_S_PER_FRAME).ceil() as u64;
        self.counts_due = frame + stride.clamp(COUNTS_EVERY, 1000);
    }
}

fn push_capped(q: &mut VecDeque<f32>, v: f32) {
    if q.len() == HISTORY {
        q.pop_front();
    }
    q.push_back(v);
}

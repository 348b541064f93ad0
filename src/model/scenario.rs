//! Scenario files (RON): what happens over time in a headless render or a viewer session:
//! pole drags, waves and forces over frame ranges, grabs, parameter changes, and the camera.

use crate::model::camera::OrbitCamera;
use crate::sim::{FrameInput, Grab, ParamError, Params, PoleDrive, Simulation};
use glam::Vec3;
use serde::Deserialize;
use std::path::Path;

/// Errors from reading or applying a scenario.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario {path}: {message}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
    /// The file is not a valid scenario.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What was wrong or expected.
        message: String,
    },
    /// A `set` entry named a bad parameter or value.
    #[error("{path}: {source}")]
    Param {
        /// The file.
        path: String,
        /// The parameter error.
        source: ParamError,
    },
    /// An event that cannot mean anything: it ends before it starts, or grabs a point the
    /// grid does not have.
    #[error("{path}:{line}: {message}")]
    Event {
        /// The file.
        path: String,
        /// 1-based line of the event.
        line: usize,
        /// What is wrong, with the value and what is allowed.
        message: String,
    },
}

/// What an event does while it is active.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub enum Action {
    /// Move the pole in a straight line to offset `to` (m from home), arriving at `end`.
    Follow {
        /// Target offset.
        to: [f32; 3],
    },
    /// Swing the pole: offset = `axis · amplitude · sin(2π (frame − start) / period)`.
    Wave {
        /// Direction of the swing.
        axis: [f32; 3],
        /// Amplitude, m.
        amplitude: f32,
        /// Period in frames.
        period: f32,
    },
    /// Whip the pole round a horizontal circle from its home: offset =
    /// `radius · (cos φ − 1, 0, sin φ)`, φ = 2π (frame − start) / period.
    Circle {
        /// Radius, m.
        radius: f32,
        /// Frames per turn.
        period: f32,
    },
    /// Push the pole's points with this total force, N (force mode).
    Force([f32; 3]),
    /// Pull cloth point (column, row) toward `to` (world coordinates).
    Grab {
        /// Column (0 at the hoist) and row (0 at the top).
        point: (u32, u32),
        /// Target, world coordinates.
        to: [f32; 3],
    },
    /// Set a parameter at `start`, as `--set name=value` does.
    Set(String, String),
    /// Let the cloth go of the pole at `start`: it falls (until the next reset).
    Release,
}

/// One action over the frames `start..end` (1-based frame numbers as in `frame_0001.png`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Event {
    /// First frame of the action.
    pub start: u32,
    /// Frame after the last (for `Set`, ignored).
    #[serde(default)]
    pub end: u32,
    /// The action.
    pub action: Action,
}

fn default_frames() -> u32 {
    90
}

/// A scripted run.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Frames to run when the command line does not say.
    #[serde(default = "default_frames")]
    pub frames: u32,
    /// Parameter changes before the first frame, `(name, value)` as for `--set`.
    #[serde(default)]
    pub set: Vec<(String, String)>,
    /// The camera, if not the default.
    #[serde(default)]
    pub camera: Option<OrbitCamera>,
    /// The timeline.
    #[serde(default)]
    pub events: Vec<Event>,
    /// The file it was read from and its text, for errors found later (empty when built in
    /// code).
    #[serde(skip)]
    pub origin: Origin,
}

/// Where a scenario came from: the name errors give it and its text (for line numbers).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Origin {
    /// The file's name as errors write it.
    pub path: String,
    /// The file's text.
    pub text: String,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            frames: default_frames(),
            set: Vec::new(),
            camera: None,
            events: Vec::new(),
            origin: Origin::default(),
        }
    }
}

impl Scenario {
    /// Parse scenario text; `path` names it in errors (file:line:column: what was expected).
    pub fn parse(text: &str, path: &str) -> Result<Scenario, ScenarioError> {
        let mut scenario: Scenario = ron::from_str(text).map_err(|e| ScenarioError::Parse {
            path: path.to_string(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })?;
        scenario.origin = Origin {
            path: path.to_string(),
            text: text.to_string(),
        };
        scenario.check_frames()?;
        let mut probe = Params::default();
        for (name, value) in
            scenario
                .set
                .iter()
                .map(|(n, v)| (n, v))
                .chain(scenario.events.iter().filter_map(|e| match &e.action {
                    Action::Set(n, v) => Some((n, v)),
                    _ => None,
                }))
        {
            probe
                .set(name, value)
                .map_err(|source| ScenarioError::Param {
                    path: path.to_string(),
                    source,
                })?;
        }
        Ok(scenario)
    }

    /// Read and parse a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Read {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Scenario::parse(&text, &path.display().to_string())
    }

    /// Each event's frames in order: `end` at or after `start` (but for `Set` and `Release`,
    /// which act at `start` alone).
    fn check_frames(&self) -> Result<(), ScenarioError> {
        let Origin { path, text } = &self.origin;
        for (i, e) in self.events.iter().enumerate() {
            let instant = matches!(e.action, Action::Set(..) | Action::Release);
            if !instant && e.end < e.start {
                return Err(ScenarioError::Event {
                    path: path.to_string(),
                    line: event_line(text, i),
                    message: format!(
                        "the event ends at frame {} before it starts at frame {}; end must be \
                         at least start",
                        e.end, e.start
                    ),
                });
            }
        }
        Ok(())
    }

    /// Check the scenario against the cloth it will drive: every `Grab` names a point of an
    /// `nx × ny` grid.
    pub fn check_grid(&self, (nx, ny): (usize, usize)) -> Result<(), ScenarioError> {
        let Origin { path, text } = &self.origin;
        for (i, e) in self.events.iter().enumerate() {
            if let Action::Grab { point, .. } = e.action {
                if point.0 as usize >= nx || point.1 as usize >= ny {
                    return Err(ScenarioError::Event {
                        path: path.to_string(),
                        line: event_line(text, i),
                        message: grab_outside(point, (nx, ny)),
                    });
                }
            }
        }
        Ok(())
    }

    /// Apply the scenario's initial `set` list to `params`.
    pub fn apply_initial(&self, params: &mut Params) -> Result<(), ParamError> {
        for (name, value) in &self.set {
            params.set(name, value)?;
        }
        Ok(())
    }
}

/// Plays a scenario against a simulation, frame by frame.
#[derive(Debug, Clone)]
pub struct Player {
    scenario: Scenario,
    frame: u32,
    follow_from: Vec<Option<Vec3>>,
}

impl Player {
    /// A player at frame 1.
    pub fn new(scenario: Scenario) -> Player {
        let n = scenario.events.len();
        Player {
            scenario,
            frame: 1,
            follow_from: vec![None; n],
        }
    }

    /// The scenario being played.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The frame about to be stepped (1-based).
    pub fn frame(&self) -> u32 {
        self.frame
    }

    /// Step `sim` one frame as the scenario says, then advance.
    pub fn step(&mut self, sim: &mut Simulation) -> Result<crate::sim::StepReport, ScenarioError> {
        let origin = &self.scenario.origin;
        let path = if origin.path.is_empty() {
            "the scenario".to_string()
        } else {
            origin.path.clone()
        };
        let param = |source| ScenarioError::Param {
            path: path.clone(),
            source,
        };
        let f = self.frame;
        let mut input = FrameInput::default();
        let mut params = sim.params().clone();
        let mut changed = false;
        for (i, e) in self.scenario.events.iter().enumerate() {
            if let Action::Set(name, value) = &e.action {
                if e.start == f {
                    params.set(name, value).map_err(param)?;
                    changed = true;
                }
                continue;
            }
            if e.action == Action::Release {
                if e.start == f {
                    sim.release();
                }
                continue;
            }
            if f < e.start || f >= e.end.max(e.start + 1) {
                continue;
            }
            match &e.action {
                Action::Follow { to } => {
                    let from = *self.follow_from[i].get_or_insert(sim.pole().offset);
                    let span = (e.end.max(e.start + 1) - e.start) as f32;
                    let t = (f + 1 - e.start) as f32 / span;
                    input.pole = PoleDrive::Follow(from.lerp(Vec3::from(*to), t.min(1.0)));
                }
                Action::Wave {
                    axis,
                    amplitude,
                    period,
                } => {
                    let phase = (f + 1 - e.start) as f32 / period.max(1.0) * std::f32::consts::TAU;
                    input.pole = PoleDrive::Follow(
                        Vec3::from(*axis).normalize_or_zero() * (amplitude * phase.sin()),
                    );
                }
                Action::Circle { radius, period } => {
                    let phase = (f + 1 - e.start) as f32 / period.max(1.0) * std::f32::consts::TAU;
                    input.pole =
                        PoleDrive::Follow(Vec3::new(phase.cos() - 1.0, 0.0, phase.sin()) * *radius);
                }
                Action::Force(force) => input.pole = PoleDrive::Force(Vec3::from(*force)),
                Action::Grab { point, to } => {
                    let g = sim.grid();
                    let (c, r) = (point.0 as usize, point.1 as usize);
                    if c >= g.nx || r >= g.ny {
                        // The mesh was changed under a playing scenario.
                        return Err(ScenarioError::Event {
                            path,
                            line: event_line(&origin.text, i),
                            message: grab_outside(*point, (g.nx, g.ny)),
                        });
                    }
                    input.grab = Some(Grab {
                        point: g.index(c, r) as u32,
                        target: Vec3::from(*to),
                    });
                }
                Action::Set(..) | Action::Release => {}
            }
        }
        if changed {
            sim.set_params(params).map_err(param)?;
        }
        self.frame += 1;
        Ok(sim.step(&input))
    }
}

/// The 1-based line where event `i` starts: its `Event(`, or the line of `events` when the
/// file writes events another way.
fn event_line(text: &str, i: usize) -> usize {
    let at = text
        .match_indices("Event(")
        .nth(i)
        .map(|(at, _)| at)
        .or_else(|| text.find("events"))
        .unwrap_or(0);
    text[..at].lines().count().max(1) + usize::from(text[..at].ends_with('\n'))
}

fn grab_outside(point: (u32, u32), (nx, ny): (usize, usize)) -> String {
    format!(
        "Grab point ({}, {}) is outside the {nx} x {ny} grid; columns 0 ..= {}, rows 0 ..= {}",
        point.0,
        point.1,
        nx - 1,
        ny - 1
    )
}

//! The solver's parameters: one serde struct, each field with a documented range, plus the
//! method presets of the paper and its baselines.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::ops::RangeInclusive;

/// A parameter that was rejected: which one, the value given and the range it must lie in.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// The value is a number but lies outside the field's range (or is NaN / infinite).
    #[error("{field} = {value} is out of range; allowed {range}")]
    OutOfRange {
        /// The parameter's field name, as written in scenario files and `--set`.
        field: &'static str,
        /// The rejected value as text.
        value: String,
        /// The allowed range, as text.
        range: String,
    },
    /// No parameter has this name.
    #[error("unknown parameter '{name}'; valid names: {valid}")]
    UnknownName {
        /// The name that was given.
        name: String,
        /// Every valid name, comma separated.
        valid: String,
    },
    /// The value could not be read as the field's type.
    #[error("{field} = '{value}' is not valid; expected {expected}")]
    BadValue {
        /// The parameter's field name.
        field: &'static str,
        /// The text that was given.
        value: String,
        /// What the field accepts.
        expected: String,
    },
}

/// Which time integrator advances velocities and positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Kang et al.'s approximate implicit step (paper eq. 4): stable at large steps.
    #[default]
    Kang,
    /// Symplectic (semi-implicit) Euler: the explicit baseline.
    Explicit,
    /// XPBD: external forces explicitly, then every spring as a compliant distance
    /// constraint (Macklin et al. 2016); springs exert no force.
    Xpbd,
}

/// Which points of the hoist edge are tied to the pole (the set S).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Attachment {
    /// The top and bottom points of the hoist edge, as in the paper's figures.
    #[default]
    Corners,
    /// Every point of the hoist edge.
    Edge,
}

/// The ways of running the frame: the paper's method and its baselines, drape's default built
/// on the paper's stages, and XPBD for comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The viewer's default: the paper's four stages in small steps, tuned by measurement
    /// (README, "The drape preset").
    Drape,
    /// Force distribution + Kang + Provot capped at 10 iterations + angle smoothing.
    Paper,
    /// Kang + Provot iterated to convergence (cap 200); no distribution, no smoothing.
    Provot,
    /// Symplectic Euler + Provot to convergence; shows what the implicit step buys.
    Explicit,
    /// XPBD with small steps (one iteration per sub-step): today's real-time cloth.
    Xpbd,
}

impl Method {
    /// All methods: drape's default first, then the paper's three, then XPBD.
    pub const ALL: [Method; 5] = [
        Method::Drape,
        Method::Paper,
        Method::Provot,
        Method::Explicit,
        Method::Xpbd,
    ];

    /// The method's name as used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Method::Drape => "drape",
            Method::Paper => "paper",
            Method::Provot => "provot",
            Method::Explicit => "explicit",
            Method::Xpbd => "xpbd",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!("unknown method '{s}'; allowed: drape, paper, provot, explicit, xpbd")
            })
    }
}

/// Default cloth thickness, m: about half a cell of the default 50 x 50 flag, 1 m wide.
pub const DEFAULT_THICKNESS: f32 = 0.01;

/// Sub-steps per frame of the `drape` preset at 50 points across (README, "The drape preset").
pub const DRAPE_SUBSTEPS: u32 = 30;
/// Constraint iterations per sub-step of the `drape` preset.
pub const DRAPE_ITERATIONS: u32 = 1;
/// Structural stiffness (stretch modulus) of the `drape` preset, N/m.
pub const DRAPE_K: f32 = 1.0;
/// Sub-steps between the `drape` preset's wind updates.
pub const DRAPE_WIND_EVERY: u32 = 3;
/// Share of τc the `drape` preset's pass keeps in reserve.
pub const DRAPE_PASS_MARGIN: f32 = 0.2;
/// Whether the `drape` preset's pass takes row springs from the hoist out.
pub const DRAPE_OUTWARD: bool = true;
/// Sub-steps per frame of the `xpbd` preset at 50 points across.
pub const XPBD_SUBSTEPS: u32 = 20;

/// A cloth's material, derived from the spring constants and the mesh.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Material {
    /// Stretch modulus, N per metre of width (force per width per unit strain).
    pub stretch_modulus: f32,
    /// Bending modulus, N·m.
    pub bending_modulus: f32,
    /// Mass per area, kg/m².
    pub area_density: f32,
}

/// Every tunable of the simulation. Units are SI (metres, kilograms, seconds).
///
/// Ranges are enforced by [`Params::validate`]; see the README for what each does to the cloth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Mass points along the flag's width (hoist to fly), 2..=512.
    pub nx: usize,
    /// Mass points along the flag's height, 2..=512.
    pub ny: usize,
    /// Width of the flag in metres (cells are square, so height = width·(ny−1)/(nx−1)).
    pub width: f32,
    /// Total mass of the cloth in kilograms, shared equally by the points.
    pub mass: f32,
    /// Structural spring stiffness k in N/m. On square cells this is also the cloth's stretch
    /// modulus in N per metre of width, whatever the mesh.
    pub k: f32,
    /// Shear spring stiffness as a fraction of k.
    pub shear_fraction: f32,
    /// Bend spring stiffness as a fraction of k (unless `mesh_scaling` derives it from
    /// `bend_modulus`).
    pub bend_fraction: f32,
    /// Bending modulus in N·m: with `mesh_scaling`, each bend spring gets `bend_modulus / d²`
    /// for cells `d` wide, so refining the mesh keeps the cloth's stiffness to folding.
    pub bend_modulus: f32,
    /// Sub-steps, passes and bend springs follow the mesh: `substeps` and `max_iterations`
    /// are the counts for 50 points across and grow with the points across, and bend springs
    /// take `bend_modulus`. Off, every number is literal (the paper's presets).
    pub mesh_scaling: bool,
    /// XPBD's stretch compliance in m/N for structural springs (shear springs: this over
    /// `shear_fraction`); 0 is inextensible.
    pub compliance: f32,
    /// XPBD's bending compliance, 1/(N·m): each bend spring gets `bend_compliance · d²`.
    pub bend_compliance: f32,
    /// Spring damping coefficient in N·s/m (along each spring, treated implicitly).
    pub damping: f32,
    /// Gravitational acceleration in m/s², pointing down.
    pub gravity: f32,
    /// Linear air drag on every point, in 1/s (fraction of velocity lost per second).
    pub air_drag: f32,
    /// Mean wind speed in m/s.
    pub wind_speed: f32,
    /// Wind heading in degrees around the vertical axis; 0 blows along +x (away from the pole).
    pub wind_direction: f32,
    /// Gust strength: relative variation of the wind speed, 0 = steady.
    pub wind_gust: f32,
    /// Seed of the deterministic gust pattern.
    pub wind_seed: u64,
    /// Aerodynamic coefficient ½ρC of the quadratic air drag, kg/m³ (air is about 0.6).
    pub aero: f32,
    /// Time between frames h in seconds (the paper steps once per frame).
    pub time_step: f32,
    /// Sub-steps per frame; 1 reproduces the paper's one step per frame.
    pub substeps: u32,
    /// The time integrator.
    pub integrator: Integrator,
    /// Force distribution (paper §3.1) on or off.
    pub distribution: bool,
    /// Minimum acceleration μ in m/s²: force on S beyond m·μ is shared by the whole cloth.
    pub mu: f32,
    /// Provot's deformation-constraint pass on or off.
    pub constraints: bool,
    /// Critical deformation rate τc: springs may stretch at most this fraction past rest length.
    pub tau_c: f32,
    /// Share of τc the constraint pass and tethers keep in reserve: they limit springs to
    /// `τc · (1 − pass_margin)`, so what a capped pass leaves over still sits under τc.
    pub pass_margin: f32,
    /// Cap on the constraint pass's iterations per step.
    pub max_iterations: u32,
    /// Tethers (long-range attachments) before the constraint pass: an addition to the paper
    /// that keeps a hanging flag from sagging past τc; presets leave it as it is.
    pub tethers: bool,
    /// Angle smoothing (paper eq. 7) on or off.
    pub smoothing: bool,
    /// Smoothing weight α of eq. 7: the share a point keeps of itself; 1 = no smoothing.
    pub alpha: f32,
    /// Which hoist-edge points are tied to the pole.
    pub attachment: Attachment,
    /// Radius of the flagpole in metres (a capsule the cloth cannot enter).
    pub pole_radius: f32,
    /// Height of the ground plane in metres (the pole's foot stands on it).
    pub ground_height: f32,
    /// Kang's step treats only the springs; gravity, air, wind and the pole's push are added
    /// explicitly. The paper's step divides them by `1 + h²Σk/m` too, which is what makes a
    /// stiff flag fall in slow motion.
    pub explicit_external: bool,
    /// Sub-steps between updates of the air and wind forces, which are held in between (they
    /// change slowly, and the triangles' wind is a fifth of a sub-step's work); 1 = every
    /// sub-step.
    pub wind_every: u32,
    /// The constraint pass takes the springs along rows column by column from the hoist out
    /// (Gauss–Seidel across the width) instead of in two colours.
    pub outward: bool,
    /// The constraint pass runs last in each sub-step, after smoothing and the contacts, so the
    /// strain limit holds in the frame that is drawn (the paper's order ends with smoothing).
    pub pass_last: bool,
    /// Self-collision: points keep `thickness` from the triangles of other layers, against
    /// the cloth passing through itself (an addition to the paper; off in every preset until
    /// it holds the layers apart in all scenes: README, "Self-collision").
    pub self_collision: bool,
    /// The cloth's thickness in metres: the least distance kept between layers.
    pub thickness: f32,
    /// Coulomb friction coefficient of the cloth on itself and on the ground.
    pub friction: f32,
    /// The pole is a solid for the cloth's edges too, not only its points, with friction
    /// `pole_friction` on the pole and `friction` on the ground (off in every preset, where
    /// only points are held out, without friction).
    pub solid_pole: bool,
    /// Coulomb friction coefficient of the cloth on the pole; low lets a wrapped flag unwind.
    pub pole_friction: f32,
    /// Solver threads; 0 picks automatically (one below 256 x 256 points, else one per
    /// core). Results are bit-identical for any value; only speed changes.
    pub threads: u32,
}

impl Default for Params {
    /// The viewer's default: the `drape` preset on drape's default flag.
    fn default() -> Self {
        Params::preset(Method::Drape)
    }
}

/// Numeric ranges, shared by validation, `--set`, and the UI's sliders.
pub mod range {
    use std::ops::RangeInclusive;
    /// Grid points per side.
    pub const GRID: RangeInclusive<usize> = 2..=512;
    /// Flag width, m.
    pub const WIDTH: RangeInclusive<f32> = 0.05..=20.0;
    /// Total mass, kg.
    pub const MASS: RangeInclusive<f32> = 0.001..=100.0;
    /// Structural stiffness, N/m.
    pub const K: RangeInclusive<f32> = 0.0..=1.0e6;
    /// Shear and bend fractions.
    pub const FRACTION: RangeInclusive<f32> = 0.0..=1.0;
    /// Bending modulus, N·m.
    pub const BEND_MODULUS: RangeInclusive<f32> = 0.0..=1.0;
    /// XPBD stretch compliance, m/N.
    pub const COMPLIANCE: RangeInclusive<f32> = 0.0..=10.0;
    /// XPBD bending compliance, 1/(N·m).
    pub const BEND_COMPLIANCE: RangeInclusive<f32> = 0.0..=1.0e9;
    /// Spring damping, N·s/m.
    pub const DAMPING: RangeInclusive<f32> = 0.0..=1.0e3;
    /// Gravity, m/s².
    pub const GRAVITY: RangeInclusive<f32> = 0.0..=100.0;
    /// Air drag, 1/s.
    pub const AIR_DRAG: RangeInclusive<f32> = 0.0..=10.0;
    /// Wind speed, m/s.
    pub const WIND_SPEED: RangeInclusive<f32> = 0.0..=50.0;
    /// Wind heading, degrees.
    pub const WIND_DIRECTION: RangeInclusive<f32> = -360.0..=360.0;
    /// Gust strength.
    pub const WIND_GUST: RangeInclusive<f32> = 0.0..=1.0;
    /// Aerodynamic coefficient.
    pub const AERO: RangeInclusive<f32> = 0.0..=10.0;
    /// Frame time h, s.
    pub const TIME_STEP: RangeInclusive<f32> = 1.0e-4..=0.1;
    /// Sub-steps per frame.
    pub const SUBSTEPS: RangeInclusive<u32> = 1..=64;
    /// Minimum acceleration μ, m/s².
    pub const MU: RangeInclusive<f32> = 0.0..=1.0e4;
    /// Critical deformation rate τc.
    pub const TAU_C: RangeInclusive<f32> = 0.001..=1.0;
    /// Share of τc the pass keeps in reserve.
    pub const PASS_MARGIN: RangeInclusive<f32> = 0.0..=0.9;
    /// Constraint iteration cap.
    pub const MAX_ITERATIONS: RangeInclusive<u32> = 1..=1000;
    /// Smoothing weight α.
    pub const ALPHA: RangeInclusive<f32> = 0.0..=1.0;
    /// Pole radius, m.
    pub const POLE_RADIUS: RangeInclusive<f32> = 0.001..=0.5;
    /// Ground height, m.
    pub const GROUND_HEIGHT: RangeInclusive<f32> = -100.0..=100.0;
    /// Most sub-steps a frame takes once `mesh_scaling` has grown them.
    pub const EFFECTIVE_SUBSTEPS_MAX: u32 = 1024;
    /// Cloth thickness, m.
    pub const THICKNESS: RangeInclusive<f32> = 0.0005..=0.1;
    /// Friction coefficients.
    pub const FRICTION: RangeInclusive<f32> = 0.0..=2.0;
    /// Solver threads (0 = automatic).
    pub const THREADS: RangeInclusive<u32> = 0..=256;
}

fn check_f32(field: &'static str, value: f32, r: RangeInclusive<f32>) -> Result<(), ParamError> {
    if value.is_finite() && r.contains(&value) {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            field,
            value: value.to_string(),
            range: format!("{} ..= {}", r.start(), r.end()),
        })
    }
}

fn check_int<T: PartialOrd + fmt::Display>(
    field: &'static str,
    value: T,
    r: RangeInclusive<T>,
) -> Result<(), ParamError> {
    if r.contains(&value) {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            field,
            value: value.to_string(),
            range: format!("{} ..= {}", r.start(), r.end()),
        })
    }
}

/// Every field name `Params::set` accepts, in declaration order.
pub const PARAM_NAMES: &[&str] = &[
    "nx",
    "ny",
    "width",
    "mass",
    "k",
    "shear_fraction",
    "bend_fraction",
    "bend_modulus",
    "mesh_scaling",
    "compliance",
    "bend_compliance",
    "damping",
    "gravity",
    "air_drag",
    "wind_speed",
    "wind_direction",
    "wind_gust",
    "wind_seed",
    "aero",
    "time_step",
    "substeps",
    "integrator",
    "distribution",
    "mu",
    "constraints",
    "tau_c",
    "pass_margin",
    "max_iterations",
    "tethers",
    "smoothing",
    "alpha",
    "attachment",
    "pole_radius",
    "ground_height",
    "explicit_external",
    "wind_every",
    "pass_last",
    "outward",
    "self_collision",
    "thickness",
    "friction",
    "solid_pole",
    "pole_friction",
    "threads",
    "method",
];

fn parse<T: std::str::FromStr>(
    field: &'static str,
    value: &str,
    expected: &str,
) -> Result<T, ParamError> {
    value.trim().parse().map_err(|_| ParamError::BadValue {
        field,
        value: value.to_string(),
        expected: expected.to_string(),
    })
}

impl Params {
    /// The parameters of one of the paper's methods, with drape's default scene.
    pub fn preset(method: Method) -> Params {
        let mut p = Params {
            nx: 50,
            ny: 50,
            width: 1.0,
            mass: 0.2,
            k: 0.05,
            shear_fraction: 0.5,
            bend_fraction: 0.2,
            bend_modulus: 4.0e-6,
            mesh_scaling: false,
            compliance: 0.0,
            bend_compliance: 2.5e5,
            damping: 2.0e-5,
            gravity: 9.81,
            air_drag: 0.2,
            wind_speed: 6.0,
            wind_direction: 10.0,
            wind_gust: 0.3,
            wind_seed: 1,
            aero: 0.6,
            time_step: 1.0 / 30.0,
            substeps: 1,
            integrator: Integrator::Kang,
            distribution: true,
            mu: 20.0,
            constraints: true,
            tau_c: 0.1,
            pass_margin: 0.0,
            max_iterations: 10,
            tethers: true,
            smoothing: true,
            alpha: 0.9,
            attachment: Attachment::Corners,
            pole_radius: 0.008,
            ground_height: 0.0,
            explicit_external: false,
            wind_every: 1,
            pass_last: false,
            outward: false,
            self_collision: false,
            thickness: DEFAULT_THICKNESS,
            friction: 0.3,
            solid_pole: false,
            pole_friction: 0.1,
            threads: 0,
        };
        p.apply_method(method);
        p
    }

    /// Switch the stages to those of `method`, keeping the scene (mesh, mass, wind, pole, ...).
    ///
    /// The paper's presets set every solver knob to the paper's (one step per frame, literal
    /// spring constants); `drape` and `xpbd` set their own documented defaults.
    pub fn apply_method(&mut self, method: Method) {
        // The solver knobs every preset sets, at the paper's values.
        self.substeps = 1;
        self.k = 0.05;
        self.damping = 2.0e-5;
        self.mesh_scaling = false;
        self.explicit_external = false;
        self.wind_every = 1;
        self.pass_last = false;
        self.outward = false;
        self.pass_margin = 0.0;
        self.alpha = 0.9;
        self.mu = 20.0;
        self.self_collision = false;
        self.solid_pole = false;
        match method {
            Method::Paper => {
                self.integrator = Integrator::Kang;
                self.distribution = true;
                self.constraints = true;
                self.max_iterations = 10;
                self.smoothing = true;
            }
            Method::Provot | Method::Explicit => {
                self.integrator = if method == Method::Provot {
                    Integrator::Kang
                } else {
                    Integrator::Explicit
                };
                self.distribution = false;
                self.constraints = true;
                self.max_iterations = 200;
                self.smoothing = false;
            }
            Method::Drape => {
                self.integrator = Integrator::Kang;
                self.distribution = true;
                self.constraints = true;
                self.smoothing = true;
                self.tethers = true;
                self.explicit_external = true;
                self.pass_last = true;
                self.mesh_scaling = true;
                self.substeps = DRAPE_SUBSTEPS;
                self.max_iterations = DRAPE_ITERATIONS;
                self.k = DRAPE_K;
                self.pass_margin = DRAPE_PASS_MARGIN;
                self.outward = DRAPE_OUTWARD;
                self.wind_every = DRAPE_WIND_EVERY;
            }
            Method::Xpbd => {
                self.integrator = Integrator::Xpbd;
                self.distribution = false;
                self.constraints = false;
                self.smoothing = false;
                self.tethers = false;
                self.mesh_scaling = true;
                self.substeps = XPBD_SUBSTEPS;
                self.max_iterations = 1;
            }
        }
    }

    /// Whether gravity, air, wind and the pole's push are kept apart from the spring forces
    /// and applied explicitly (`explicit_external`, and always in XPBD).
    pub fn splits_external(&self) -> bool {
        self.explicit_external || self.integrator == Integrator::Xpbd
    }

    /// The strain the constraint pass and tethers hold springs to: `τc · (1 − pass_margin)`.
    pub fn pass_tau(&self) -> f32 {
        self.tau_c * (1.0 - self.pass_margin)
    }

    /// Sub-steps this frame really takes: `substeps`, times the points across over 50 with
    /// `mesh_scaling` (so each sub-step's stretch and Kang's damping stay the same as cells
    /// shrink).
    pub fn effective_substeps(&self) -> u32 {
        if !self.mesh_scaling {
            return self.substeps;
        }
        let across = self.nx.max(self.ny).saturating_sub(1) as f32 / 49.0;
        ((self.substeps as f32 * across).ceil() as u32).clamp(1, range::EFFECTIVE_SUBSTEPS_MAX)
    }

    /// Constraint iterations per sub-step really taken: `max_iterations`, times
    /// ⌈√(points across / 50)⌉ with `mesh_scaling` (1 up to 50 points, 2 at 128, 3 at 256),
    /// as a finer mesh has more cells for a sweep to cross against its order.
    pub fn effective_iterations(&self) -> u32 {
        if !self.mesh_scaling {
            return self.max_iterations;
        }
        let across = self.nx.max(self.ny).saturating_sub(1) as f32 / 49.0;
        let factor = across.max(1.0).sqrt().ceil() as u32;
        self.max_iterations
            .saturating_mul(factor)
            .min(*range::MAX_ITERATIONS.end())
    }

    /// Bend spring stiffness in N/m: `bend_fraction · k`, or `bend_modulus / d²` with
    /// `mesh_scaling`.
    pub fn bend_stiffness(&self) -> f32 {
        if self.mesh_scaling {
            self.bend_modulus / (self.cell_size() * self.cell_size())
        } else {
            self.k * self.bend_fraction
        }
    }

    /// The material these springs amount to: stretch modulus N/m, bending modulus N·m and
    /// area density kg/m² (shown next to the paper's literal constants).
    pub fn material(&self) -> Material {
        let d = self.cell_size();
        Material {
            stretch_modulus: self.k,
            bending_modulus: self.bend_stiffness() * d * d,
            area_density: self.mass / (self.width * self.height()),
        }
    }

    /// The preset these stages match, if any.
    pub fn method(&self) -> Option<Method> {
        Method::ALL.into_iter().find(|&m| {
            let mut p = self.clone();
            p.apply_method(m);
            p == *self
        })
    }

    /// Check every field against its range; the error names the first bad field.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_int("nx", self.nx, range::GRID)?;
        check_int("ny", self.ny, range::GRID)?;
        check_f32("width", self.width, range::WIDTH)?;
        check_f32("mass", self.mass, range::MASS)?;
        check_f32("k", self.k, range::K)?;
        check_f32("shear_fraction", self.shear_fraction, range::FRACTION)?;
        check_f32("bend_fraction", self.bend_fraction, range::FRACTION)?;
        check_f32("bend_modulus", self.bend_modulus, range::BEND_MODULUS)?;
        check_f32("compliance", self.compliance, range::COMPLIANCE)?;
        check_f32(
            "bend_compliance",
            self.bend_compliance,
            range::BEND_COMPLIANCE,
        )?;
        check_f32("damping", self.damping, range::DAMPING)?;
        check_f32("gravity", self.gravity, range::GRAVITY)?;
        check_f32("air_drag", self.air_drag, range::AIR_DRAG)?;
        check_f32("wind_speed", self.wind_speed, range::WIND_SPEED)?;
        check_f32("wind_direction", self.wind_direction, range::WIND_DIRECTION)?;
        check_f32("wind_gust", self.wind_gust, range::WIND_GUST)?;
        check_f32("aero", self.aero, range::AERO)?;
        check_f32("time_step", self.time_step, range::TIME_STEP)?;
        check_int("substeps", self.substeps, range::SUBSTEPS)?;
        check_int("wind_every", self.wind_every, range::SUBSTEPS)?;
        check_f32("mu", self.mu, range::MU)?;
        check_f32("tau_c", self.tau_c, range::TAU_C)?;
        check_f32("pass_margin", self.pass_margin, range::PASS_MARGIN)?;
        check_int("max_iterations", self.max_iterations, range::MAX_ITERATIONS)?;
        check_f32("alpha", self.alpha, range::ALPHA)?;
        check_f32("pole_radius", self.pole_radius, range::POLE_RADIUS)?;
        check_f32("ground_height", self.ground_height, range::GROUND_HEIGHT)?;
        check_f32("thickness", self.thickness, range::THICKNESS)?;
        check_f32("friction", self.friction, range::FRICTION)?;
        check_f32("pole_friction", self.pole_friction, range::FRICTION)?;
        check_int("threads", self.threads, range::THREADS)?;
        Ok(())
    }

    /// Set one field from text by its name (as `--set name=value` does), validating the result.
    ///
    /// `method` is accepted too and applies a preset's stages. On error nothing changes.
    pub fn set(&mut self, name: &str, value: &str) -> Result<(), ParamError> {
        let mut p = self.clone();
        const NUM: &str = "a number";
        const INT: &str = "a whole number";
        const BOOL: &str = "true or false";
        match name {
            "nx" => p.nx = parse("nx", value, INT)?,
            "ny" => p.ny = parse("ny", value, INT)?,
            "width" => p.width = parse("width", value, NUM)?,
            "mass" => p.mass = parse("mass", value, NUM)?,
            "k" => p.k = parse("k", value, NUM)?,
            "shear_fraction" => p.shear_fraction = parse("shear_fraction", value, NUM)?,
            "bend_fraction" => p.bend_fraction = parse("bend_fraction", value, NUM)?,
            "bend_modulus" => p.bend_modulus = parse("bend_modulus", value, NUM)?,
            "mesh_scaling" => p.mesh_scaling = parse("mesh_scaling", value, BOOL)?,
            "compliance" => p.compliance = parse("compliance", value, NUM)?,
            "bend_compliance" => p.bend_compliance = parse("bend_compliance", value, NUM)?,
            "damping" => p.damping = parse("damping", value, NUM)?,
            "gravity" => p.gravity = parse("gravity", value, NUM)?,
            "air_drag" => p.air_drag = parse("air_drag", value, NUM)?,
            "wind_speed" => p.wind_speed = parse("wind_speed", value, NUM)?,
            "wind_direction" => p.wind_direction = parse("wind_direction", value, NUM)?,
            "wind_gust" => p.wind_gust = parse("wind_gust", value, NUM)?,
            "wind_seed" => p.wind_seed = parse("wind_seed", value, INT)?,
            "aero" => p.aero = parse("aero", value, NUM)?,
            "time_step" => p.time_step = parse("time_step", value, NUM)?,
            "substeps" => p.substeps = parse("substeps", value, INT)?,
            "integrator" => {
                p.integrator = match value.trim() {
                    "kang" => Integrator::Kang,
                    "explicit" => Integrator::Explicit,
                    "xpbd" => Integrator::Xpbd,
                    _ => {
                        return Err(ParamError::BadValue {
                            field: "integrator",
                            value: value.into(),
                            expected: "kang, explicit or xpbd".into(),
                        })
                    }
                }
            }
            "distribution" => p.distribution = parse("distribution", value, BOOL)?,
            "mu" => p.mu = parse("mu", value, NUM)?,
            "constraints" => p.constraints = parse("constraints", value, BOOL)?,
            "tau_c" => p.tau_c = parse("tau_c", value, NUM)?,
            "pass_margin" => p.pass_margin = parse("pass_margin", value, NUM)?,
            "max_iterations" => p.max_iterations = parse("max_iterations", value, INT)?,
            "tethers" => p.tethers = parse("tethers", value, BOOL)?,
            "smoothing" => p.smoothing = parse("smoothing", value, BOOL)?,
            "alpha" => p.alpha = parse("alpha", value, NUM)?,
            "attachment" => {
                p.attachment = match value.trim() {
                    "corners" => Attachment::Corners,
                    "edge" => Attachment::Edge,
                    _ => {
                        return Err(ParamError::BadValue {
                            field: "attachment",
                            value: value.into(),
                            expected: "corners or edge".into(),
                        })
                    }
                }
            }
            "pole_radius" => p.pole_radius = parse("pole_radius", value, NUM)?,
            "ground_height" => p.ground_height = parse("ground_height", value, NUM)?,
            "explicit_external" => p.explicit_external = parse("explicit_external", value, BOOL)?,
            "wind_every" => p.wind_every = parse("wind_every", value, INT)?,
            "pass_last" => p.pass_last = parse("pass_last", value, BOOL)?,
            "outward" => p.outward = parse("outward", value, BOOL)?,
            "self_collision" => p.self_collision = parse("self_collision", value, BOOL)?,
            "thickness" => p.thickness = parse("thickness", value, NUM)?,
            "friction" => p.friction = parse("friction", value, NUM)?,
            "solid_pole" => p.solid_pole = parse("solid_pole", value, BOOL)?,
            "pole_friction" => p.pole_friction = parse("pole_friction", value, NUM)?,
            "threads" => p.threads = parse("threads", value, INT)?,
            "method" => {
                let m: Method = value.trim().parse().map_err(|_| ParamError::BadValue {
                    field: "method",
                    value: value.into(),
                    expected: "drape, paper, provot, explicit or xpbd".into(),
                })?;
                p.apply_method(m);
            }
            _ => {
                return Err(ParamError::UnknownName {
                    name: name.to_string(),
                    valid: PARAM_NAMES.join(", "),
                })
            }
        }
        p.validate()?;
        *self = p;
        Ok(())
    }

    /// Whether going from `self` to `other` needs the cloth rebuilt (the grid's shape changed).
    pub fn needs_rebuild(&self, other: &Params) -> bool {
        self.nx != other.nx
            || self.ny != other.ny
            || self.width != other.width
            || self.attachment != other.attachment
    }

    /// Height of the flag in metres, from the width and the square cells.
    pub fn height(&self) -> f32 {
        self.cell_size() * (self.ny - 1) as f32
    }

    /// Rest distance between grid neighbours in metres.
    pub fn cell_size(&self) -> f32 {
        self.width / (self.nx - 1) as f32
    }
}

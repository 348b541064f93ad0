//! The solver's parameters, declared once in a table (each field with its doc, default,
//! range and panel widget), plus the method presets of the paper and its baselines.

#[macro_use]
mod table;

use serde::{Deserialize, Serialize};
use std::fmt;
pub use table::{
    check_range, number_text, parse_value, range_text, FieldMut, Group, ParamSpec, ParamValue,
    Place, Ranged, Widget,
};

fn with_effort(p: &Params) -> bool {
    p.effort_follows_load
}

fn with_mesh_scaling(p: &Params) -> bool {
    p.mesh_scaling
}

fn with_xpbd(p: &Params) -> bool {
    p.integrator == Integrator::Xpbd
}

fn with_contact(p: &Params) -> bool {
    p.self_collision || p.solid_pole
}

fn with_self_collision(p: &Params) -> bool {
    p.self_collision
}

fn with_friction(p: &Params) -> bool {
    p.self_collision || p.solid_pole || p.ground_friction
}

fn with_solid_pole(p: &Params) -> bool {
    p.solid_pole
}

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

/// A name that is none of an enum's variants, as `FromStr` reports it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {kind} '{value}'; allowed: {allowed}")]
pub struct UnknownVariant {
    /// What was being named ("method").
    pub kind: &'static str,
    /// The text given.
    pub value: String,
    /// The valid names, comma separated.
    pub allowed: String,
}

/// Names for an enum's variants, one place for `Display`, `FromStr` and the README.
macro_rules! named_enum {
    ($ty:ident, $kind:literal, [$($variant:ident => $name:literal),+ $(,)?]) => {
        impl $ty {
            /// Every variant, in declaration order.
            pub const ALL: &'static [$ty] = &[$($ty::$variant),+];

            /// The variant's name as used on the command line and in files.
            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name),+
                }
            }
        }

        impl fmt::Display for $ty {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }

        impl std::str::FromStr for $ty {
            type Err = UnknownVariant;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                $ty::ALL
                    .iter()
                    .copied()
                    .find(|v| v.name() == s.trim())
                    .ok_or_else(|| UnknownVariant {
                        kind: $kind,
                        value: s.to_string(),
                        allowed: [$($name),+].join(", "),
                    })
            }
        }
    };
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
    /// (docs/how-it-works.md, "The drape preset").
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

named_enum!(Integrator, "integrator", [Kang => "kang", Explicit => "explicit", Xpbd => "xpbd"]);
named_enum!(Attachment, "attachment", [Corners => "corners", Edge => "edge"]);
named_enum!(
    Method,
    "method",
    [
        Drape => "drape",
        Paper => "paper",
        Provot => "provot",
        Explicit => "explicit",
        Xpbd => "xpbd",
    ]
);

/// Effort levels when effort follows the load, in halves of `substeps`: 1, 1.5, 2, 3 and
/// 4 times.
pub const EFFORT_LEVELS: [u32; 5] = [2, 3, 4, 6, 8];

/// Default cloth thickness, m: about half a cell of the default 50 x 50 flag, 1 m wide.
pub const DEFAULT_THICKNESS: f32 = 0.01;

/// Sub-steps per frame of the `drape` preset at 50 points across (docs/how-it-works.md, "The drape preset").
pub const DRAPE_SUBSTEPS: u32 = 12;
/// Most sub-steps a frame of the `drape` preset at 50 points across, as effort follows the
/// load: a 20 m/s gale holds τc at 36.
pub const DRAPE_SUBSTEPS_MAX: u32 = 48;
/// Constraint iterations per sub-step of the `drape` preset.
pub const DRAPE_ITERATIONS: u32 = 2;
/// Least sub-steps of the `drape` preset while the contact stages are on.
pub const DRAPE_CONTACT_SUBSTEPS: u32 = 30;
/// Times the `drape` preset's pass and the solid pole's contacts run again after the
/// contacts.
pub const DRAPE_POLE_PASSES: u32 = 3;
/// Extra constraint passes of the `drape` preset, taken while a spring is past τc.
pub const DRAPE_EXTRA_ITERATIONS: u32 = 1;
/// Structural stiffness (stretch modulus) of the `drape` preset, N/m.
pub const DRAPE_K: f32 = 1.0;
/// Sub-steps between the `drape` preset's wind updates.
pub const DRAPE_WIND_EVERY: u32 = 3;
/// Share of τc the `drape` preset's pass keeps in reserve.
pub const DRAPE_PASS_MARGIN: f32 = 0.5;
/// Eq. 7's α in the `drape` preset, applied every sub-step.
pub const DRAPE_ALPHA: f32 = 0.7;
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

declare_params! {
    /// Every tunable of the simulation. Units are SI (metres, kilograms, seconds).
    ///
    /// Declared once in this table: ranges are enforced by [`Params::validate`], and the
    /// README's table and the panel's controls are made from the same entries.
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(default, deny_unknown_fields)]
    pub struct Params {
        /// Grid points along the flag's width (hoist to fly); changing it rebuilds the cloth.
        [Mesh] nx: usize = 50, range range::GRID,
            widget Widget::new("mesh nx", "Mass points along the width; changing it rebuilds the cloth").log().at(Place::Paper);
        /// Grid points along the flag's height; changing it rebuilds the cloth.
        [Mesh] ny: usize = 50, range range::GRID,
            widget Widget::new("mesh ny", "Mass points along the height; changing it rebuilds the cloth").log().at(Place::Paper);
        /// Flag width in m (cells are square, so the height is width·(ny − 1)/(nx − 1)).
        [Mesh] width: f32 = 1.0, range range::WIDTH;
        /// Total mass in kg, shared equally by the points (0.2 kg/m² on the default flag);
        /// heavier cloth needs more force to move.
        [Material] mass: f32 = 0.2, range range::MASS,
            widget Widget::new("mass (kg)", "Total mass of the flag: heavier cloth hangs lower and needs more force to move").span(0.01, 5.0).log().at(Place::Cloth);
        /// Structural spring stiffness, N/m. On square cells it is also the cloth's stretch
        /// modulus in N per metre of width, at any mesh. Higher resists stretch, but Kang's
        /// step grows sluggish once `h²·Σk` exceeds a point's mass.
        [Material] k: f32 = 0.05, range range::K,
            widget Widget::new("k (N/m)", "Spring stiffness: higher resists stretch, but Kang's step grows sluggish when h²k outweighs a point's mass").span(0.001, 100.0).log().at(Place::Paper);
        /// Shear spring stiffness as a fraction of `k`.
        [Material] shear_fraction: f32 = 0.5, range range::FRACTION;
        /// Bend spring stiffness as a fraction of `k` (without `mesh_scaling`); resists
        /// folding.
        [Material] bend_fraction: f32 = 0.2, range range::FRACTION;
        /// Bending modulus in N·m: with `mesh_scaling`, each bend spring gets
        /// `bend_modulus / d²` for cells `d` wide, so a finer mesh folds as stiffly (4e-6 is
        /// what the paper's constants give at 50 x 50).
        [Material] bend_modulus: f32 = 4.0e-6, range range::BEND_MODULUS,
            widget Widget::new("bending (N·m)", "Bending modulus: each bend spring gets it over the cell size squared, so folds keep their stiffness at any mesh").span(1.0e-8, 1.0e-2).log().at(Place::Advanced).shown_if(with_mesh_scaling);
        /// The mesh slider changes resolution, not the cloth: sub-steps grow with the points
        /// across (`substeps` is the count at 50), passes with its square root
        /// (⌈√(n/50)⌉ times `max_iterations`), and bend springs take `bend_modulus`. Off,
        /// every number is literal (the paper's presets).
        [Solver] mesh_scaling: bool = false,
            widget Widget::new("mesh scaling", "Sub-steps and bend springs follow the mesh, so a finer mesh is the same cloth, not a softer one").at(Place::Advanced);
        /// XPBD's stretch compliance, m/N per structural spring (shear: over
        /// `shear_fraction`); 0 is inextensible.
        [Material] compliance: f32 = 0.0, range range::COMPLIANCE,
            widget Widget::new("compliance (m/N)", "XPBD stretch compliance: 0 is inextensible").span(0.0, 0.1).at(Place::Advanced).shown_if(with_xpbd);
        /// XPBD's bending compliance, 1/(N·m): each bend spring gets `bend_compliance · d²`
        /// (2.5e5 matches `bend_modulus`).
        [Material] bend_compliance: f32 = 2.5e5, range range::BEND_COMPLIANCE,
            widget Widget::new("bend compliance (1/N·m)", "XPBD bending compliance: higher folds more easily").span(1.0, 1.0e8).log().at(Place::Advanced).shown_if(with_xpbd);
        /// Spring damping, N·s/m, along each spring (treated implicitly); calms oscillation
        /// along springs.
        [Material] damping: f32 = 2.0e-5, range range::DAMPING,
            widget Widget::new("damping", "Spring damping (N·s/m): calms oscillation along the springs").span(0.0, 0.01).at(Place::Cloth);
        /// Gravitational acceleration, m/s², downward.
        [Air] gravity: f32 = 9.81, range range::GRAVITY,
            widget Widget::new("gravity (m/s²)", "Pulls every point down").at(Place::Cloth);
        /// Linear air drag on every point, 1/s; slows every point.
        [Air] air_drag: f32 = 0.2, range range::AIR_DRAG,
            widget Widget::new("air drag (1/s)", "Slows every point, as thick air would").at(Place::Cloth);
        /// Mean wind speed, m/s.
        [Air] wind_speed: f32 = 6.0, range range::WIND_SPEED,
            widget Widget::new("wind (m/s)", "Mean wind speed: the flag streams out and flutters").span(0.0, 20.0).at(Place::Cloth);
        /// Wind heading in degrees about the vertical; 0 blows along +x, away from the pole.
        [Air] wind_direction: f32 = 10.0, range range::WIND_DIRECTION,
            widget Widget::new("wind heading (°)", "Where the wind blows: 0 is straight away from the pole").span(-180.0, 180.0).at(Place::Cloth);
        /// Relative gust strength; 0 is steady.
        [Air] wind_gust: f32 = 0.3, range range::WIND_GUST,
            widget Widget::new("gusts", "How much the wind varies: 0 is steady").at(Place::Cloth);
        /// Seed of the deterministic gust pattern.
        [Air] wind_seed: u64 = 1;
        /// ½ρC of the quadratic air drag, kg/m³ (air: about 0.6); how hard air pushes the
        /// cloth.
        [Air] aero: f32 = 0.6, range range::AERO,
            widget Widget::new("aero (½ρC)", "How hard the air pushes on the cloth").at(Place::Cloth);
        /// Frame time h, s (the paper steps once per frame).
        [Solver] time_step: f32 = 1.0 / 30.0, range range::TIME_STEP,
            widget Widget::new("time step (ms)", "Frame time h: the paper steps once per frame; larger is cheaper and less accurate").span(5.0, 100.0).scaled(1000.0);
        /// Steps per frame (at 50 points across with `mesh_scaling`); 1 is the paper's one
        /// step per frame. More is stiffer and more accurate, and costs more.
        [Solver] substeps: u32 = 1, range range::SUBSTEPS,
            widget Widget::new("substeps", "Steps per frame (at 50 points across with mesh scaling): more is stiffer and more accurate, and costs time");
        /// Sub-steps follow the load: while the cloth's worst spring ends a frame past τc the
        /// next takes more sub-steps (1.5, 2, 3, 4 times `substeps`, at most
        /// `substeps_max`), and a second within τc takes one level back. The choice depends
        /// only on the cloth's state, so it is the same on any machine and thread count.
        [Solver] effort_follows_load: bool = false,
            widget Widget::new("effort follows load", "More sub-steps while springs are past τc (a gale, a fast pole), back to the set count once the cloth is calm");
        /// Most sub-steps a frame when effort follows the load (at 50 points across with
        /// mesh scaling, like `substeps`): the budget of time a frame may take.
        [Solver] substeps_max: u32 = 48, range range::SUBSTEPS,
            widget Widget::new("sub-step budget", "Most sub-steps a frame may take when effort follows the load: the frame's time budget").shown_if(with_effort);
        /// The time integrator: Kang's approximate implicit step (paper eq. 4), symplectic
        /// Euler, or XPBD.
        [Solver] integrator: Integrator = Integrator::Kang;
        /// Force distribution (paper §3.1) on or off.
        [Solver] distribution: bool = true,
            widget Widget::new("distribution", "Share strong forces on the pole with the whole cloth (paper §3.1)").at(Place::Advanced);
        /// Minimum acceleration μ, m/s². Force on S beyond `m·μ` moves the whole cloth;
        /// smaller μ makes the flag follow the pole more rigidly.
        [Solver] mu: f32 = 20.0, range range::MU,
            widget Widget::new("μ (m/s²)", "Minimum acceleration: force on the pole beyond m·μ is shared by the whole cloth, so a lower μ makes the flag follow the pole more rigidly").span(0.0, 500.0).at(Place::Paper);
        /// Provot's deformation-constraint pass on or off.
        [Solver] constraints: bool = true,
            widget Widget::new("constraints", "Provot's pass: no spring stretches more than τc").at(Place::Advanced);
        /// Critical deformation rate τc: springs stretch at most this fraction past their
        /// rest length.
        [Solver] tau_c: f32 = 0.1, range range::TAU_C,
            widget Widget::new("τc", "Critical deformation rate: springs may stretch at most this fraction");
        /// Share of τc the pass and tethers keep in reserve: they hold springs to
        /// `τc·(1 − margin)`, so what one capped sweep leaves over stays under τc.
        [Solver] pass_margin: f32 = 0.0, range range::PASS_MARGIN,
            widget Widget::new("pass margin", "Share of τc the constraint pass keeps in reserve: it holds springs to τc·(1 − margin), so what a capped pass leaves over stays under τc");
        /// Cap on constraint passes per sub-step (XPBD: its iterations).
        [Solver] max_iterations: u32 = 10, range range::MAX_ITERATIONS,
            widget Widget::new("iteration cap", "Most constraint passes per step: more holds the flag tighter, and costs time").log();
        /// Constraint passes more per sub-step, taken only while the last one met a spring
        /// past τc: the pass works harder only while the cloth is torn at (a fast pole), so a
        /// hanging flag pays nothing for them. Scaled with the mesh like `max_iterations`.
        [Solver] extra_iterations: u32 = 0, range range::EXTRA_ITERATIONS,
            widget Widget::new("extra passes", "More constraint passes, taken only while a spring is past τc (a fast pole): strain held where it is torn at, free while the flag just hangs").span(0.0, 8.0);
        /// Tethers (long-range attachments) before the constraint pass: an addition to the
        /// paper that keeps a hanging flag from sagging past τc.
        [Solver] tethers: bool = true,
            widget Widget::new("tethers", "Long-range attachments: the flag cannot sag further than τc from the pole (an addition)").at(Place::Advanced);
        /// Angle smoothing (paper eq. 7) on or off.
        [Solver] smoothing: bool = true,
            widget Widget::new("smoothing", "Angle smoothing against zigzags (paper eq. 7)").at(Place::Advanced);
        /// Smoothing keeps a free cloth's momentum: once nothing holds the cloth (released,
        /// no grab), the mean of smoothing's displacements is taken out of the positions and
        /// of the velocity it makes, so it cannot push the whole cloth. Off (the paper's),
        /// smoothing every sub-step sends a dropped flag skating metres across the ground.
        [Solver] smoothing_keeps_momentum: bool = false,
            widget Widget::new("smoothing keeps momentum", "Smoothing damps zigzags without pushing the whole cloth along (off: a dropped flag skates across the ground)").at(Place::Advanced);
        /// Smoothing never speeds a point up: it moves points as eq. 7 says, but the
        /// velocity it makes may only turn or slow a point. Off (the paper's), it feeds a
        /// hanging flag energy, and in still air the flag swings on and never rests.
        [Solver] smoothing_never_speeds: bool = false,
            widget Widget::new("smoothing never speeds", "Smoothing may slow or turn a point, never speed it up (off: it keeps a hanging flag swinging in still air)").at(Place::Advanced);
        /// Eq. 7's α: the weight a point keeps of itself. 1 is no smoothing; smaller is
        /// smoother.
        [Solver] alpha: f32 = 0.9, range range::ALPHA,
            widget Widget::new("α (smoothing)", "Eq. 7: the weight a point keeps of itself. 1 = no smoothing; lower smooths zigzags harder").at(Place::Paper);
        /// Which hoist-edge points are tied to the pole: the two corners, or the whole edge.
        [Mesh] attachment: Attachment = Attachment::Corners;
        /// The pole's radius, m; the cloth cannot enter it.
        [Contact] pole_radius: f32 = 0.008, range range::POLE_RADIUS;
        /// Height of the ground plane, m (the pole's foot stands on it).
        [Contact] ground_height: f32 = 0.0, range range::GROUND_HEIGHT;
        /// Kang's step takes only the springs; gravity, air and the pole's push act in full.
        /// Off, Kang divides them by `1 + h²Σk/m` too, and a stiff flag falls in slow motion.
        [Solver] explicit_external: bool = false,
            widget Widget::new("explicit forces", "Kang's step treats only the springs; gravity, air and the pole's push act in full (without this a stiff flag falls in slow motion)").at(Place::Advanced);
        /// Sub-steps between updates of the air's forces, held in between (they change
        /// slowly); fewer updates cost less.
        [Solver] wind_every: u32 = 1, range range::SUBSTEPS,
            widget Widget::new("wind every", "Sub-steps between updates of the air's forces, held in between: fewer updates cost less").span(1.0, 8.0);
        /// The pass runs after smoothing and contacts, so the strain limit holds in the frame
        /// that is drawn (the paper's order ends with smoothing).
        [Solver] pass_last: bool = false,
            widget Widget::new("pass last", "The constraint pass runs after smoothing and contacts, so the strain limit holds in the drawn frame").at(Place::Advanced);
        /// The pass takes the springs along rows column by column from the hoist out, so a
        /// correction crosses the width in one sweep (instead of two colours).
        [Solver] outward: bool = false,
            widget Widget::new("outward", "The pass takes the springs along rows from the hoist out, so a correction crosses the width in one sweep").at(Place::Advanced);
        /// Sub-steps a frame at least while self-collision or the solid pole is on (at 50
        /// points across with mesh scaling; 0: no minimum): the contact stages hold layers
        /// apart only while a sub-step moves a point less than about the thickness.
        [Solver] contact_substeps: u32 = 0, range range::CONTACT_SUBSTEPS,
            widget Widget::new("contact substeps", "Steps per frame at least while self-collision or the solid pole is on: contact holds layers apart only in small steps").span(0.0, 64.0).at(Place::Advanced).shown_if(with_contact);
        /// Layers keep `thickness` apart, against the cloth passing through itself (an
        /// addition; experimental, off in every preset: docs/how-it-works.md).
        [Contact] self_collision: bool = false,
            widget Widget::new("self-collision", "Layers keep the thickness apart, so the cloth does not pass through itself (an addition; off in every preset: it costs 4 to 45 ms a frame)").at(Place::Advanced);
        /// The cloth's thickness, m (half a cell of the default flag): the least distance
        /// between layers, at most half a cell of the mesh.
        [Contact] thickness: f32 = DEFAULT_THICKNESS, range range::THICKNESS,
            widget Widget::new("thickness (m)", "The least distance kept between two layers of cloth (at most half a cell: finer meshes are thinner)").log().at(Place::Advanced).shown_if(with_self_collision);
        /// Coulomb friction of the cloth on itself and, with `solid_pole`, on the ground.
        [Contact] friction: f32 = 0.3, range range::FRICTION,
            widget Widget::new("friction", "Coulomb friction of the cloth on itself and on the ground: higher makes layers stick").at(Place::Advanced).shown_if(with_friction);
        /// The paper's point contact takes `friction` on the ground too, so cloth lying on
        /// the ground grips it (an addition; the paper's ground is frictionless, and a
        /// dropped flag slides on it as on ice).
        [Contact] ground_friction: bool = false,
            widget Widget::new("ground friction", "Cloth on the ground grips it with the friction below, instead of sliding as on ice (an addition)").at(Place::Advanced);
        /// The cloth's edges are held out of the pole too, not only its points; pole and
        /// ground get friction.
        [Contact] solid_pole: bool = false,
            widget Widget::new("solid pole", "The cloth's edges are held out of the pole too, not only its points; pole and ground get friction").at(Place::Advanced);
        /// Times Provot's pass and the solid pole's contacts run again after the contacts
        /// (with `solid_pole`): the pole's push stretches the springs wrapped round it, and
        /// another pass, with the pole holding again after it, lets them settle within τc.
        [Contact] pole_passes: u32 = 0, range range::POLE_PASSES,
            widget Widget::new("pole passes", "Times the constraint pass and the solid pole run again after the contacts: springs wrapped round the pole settle within τc instead of staying stretched by its push").span(0.0, 4.0).at(Place::Advanced).shown_if(with_solid_pole);
        /// Coulomb friction on the pole (with `solid_pole`): low lets a wrapped flag unwind.
        [Contact] pole_friction: f32 = 0.1, range range::FRICTION,
            widget Widget::new("pole friction", "Coulomb friction on the pole: low lets a flag wrapped round the pole unwind in the wind").at(Place::Advanced).shown_if(with_solid_pole);
        /// The fastest a grabbed point moves toward where it is pulled, m/s: a hand, not a
        /// jump. A corner dragged a metre in one frame (30 m/s) flings the cloth through
        /// itself faster than any contact can hold it.
        [Contact] grab_speed: f32 = 4.0, range range::GRAB_SPEED,
            widget Widget::new("grab speed (m/s)", "The fastest a grabbed point follows the cursor: a hand, not a jump (a faster drag flings the cloth through itself)").span(0.5, 50.0).log().at(Place::Mouse);
        /// Solver threads; 0 is automatic (one below 256 x 256 points, else one per core).
        /// Only speed changes: the cloth moves the same, bit for bit.
        [Solver] threads: u32 = 0, range range::THREADS;
    }
}

/// Every name `Params::set` accepts: the fields in declaration order, then `method`.
pub fn param_names() -> Vec<&'static str> {
    PARAM_SPECS
        .iter()
        .map(|s| s.name)
        .chain(std::iter::once("method"))
        .collect()
}

/// The table's entry for the field `name`.
pub fn spec(name: &str) -> Option<&'static ParamSpec> {
    PARAM_SPECS.iter().find(|s| s.name == name)
}

/// The README's parameter table, made from the declarations: name, the `drape` default
/// (with the paper's where it differs), the range and what the field does to the cloth.
pub fn markdown_table() -> String {
    let drape = Params::default();
    let paper = Params::preset(Method::Paper);
    let mut out = String::from(
        "| name | default (`drape`) | range | what it does to the cloth |\n|---|---|---|---|\n",
    );
    let methods: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
    out.push_str(&format!(
        "| `method` | {} | {} | sets a preset's solver knobs (below), keeping the scene: mesh, mass, wind, pole |\n",
        Method::Drape,
        methods.join(", ")
    ));
    for s in PARAM_SPECS {
        let value = drape.field_text(s.name).unwrap_or_default();
        let theirs = paper.field_text(s.name).unwrap_or_default();
        let default = if value == theirs {
            value
        } else {
            format!("{value} (paper's: {theirs})")
        };
        let range = Params::range_text(s.name).unwrap_or_else(|| match s.name {
            "integrator" => names(Integrator::ALL.iter().map(|v| v.name())),
            "attachment" => names(Attachment::ALL.iter().map(|v| v.name())),
            "wind_seed" => "any u64".into(),
            _ => "true, false".into(),
        });
        out.push_str(&format!(
            "| `{}` | {default} | {range} | {} |\n",
            s.name,
            s.description()
        ));
    }
    out
}

fn names<'a>(it: impl Iterator<Item = &'a str>) -> String {
    it.collect::<Vec<_>>().join(", ")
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
    /// Least sub-steps per frame with the contact stages (0: no minimum).
    pub const CONTACT_SUBSTEPS: RangeInclusive<u32> = 0..=64;
    /// Passes of the constraint pass and the solid pole after the contacts.
    pub const POLE_PASSES: RangeInclusive<u32> = 0..=8;
    /// Extra constraint passes per sub-step.
    pub const EXTRA_ITERATIONS: RangeInclusive<u32> = 0..=100;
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
    /// Grab speed, m/s.
    pub const GRAB_SPEED: RangeInclusive<f32> = 0.1..=1000.0;
    /// Solver threads (0 = automatic).
    pub const THREADS: RangeInclusive<u32> = 0..=256;
}

impl Params {
    /// The parameters of one of the methods, on drape's default scene.
    pub fn preset(method: Method) -> Params {
        let mut p = Params::table_defaults();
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
        self.smoothing_keeps_momentum = false;
        self.smoothing_never_speeds = false;
        self.extra_iterations = 0;
        self.ground_friction = false;
        self.effort_follows_load = false;
        self.contact_substeps = 0;
        self.pole_passes = 0;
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
                self.smoothing_keeps_momentum = true;
                self.smoothing_never_speeds = true;
                self.extra_iterations = DRAPE_EXTRA_ITERATIONS;
                self.alpha = DRAPE_ALPHA;
                self.ground_friction = true;
                self.contact_substeps = DRAPE_CONTACT_SUBSTEPS;
                self.effort_follows_load = true;
                self.substeps_max = DRAPE_SUBSTEPS_MAX;
                self.pole_passes = DRAPE_POLE_PASSES;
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

    /// Sub-steps this frame really takes: `substeps` (at least `contact_substeps` with a
    /// contact stage on), times the points across over 50 with `mesh_scaling` (so each
    /// sub-step's stretch and Kang's damping stay the same as cells shrink).
    pub fn effective_substeps(&self) -> u32 {
        let substeps = if self.self_collision || self.solid_pole {
            self.substeps.max(self.contact_substeps)
        } else {
            self.substeps
        };
        self.scaled_substeps(substeps)
    }

    /// `substeps` times the points across over 50 with `mesh_scaling`.
    fn scaled_substeps(&self, substeps: u32) -> u32 {
        if !self.mesh_scaling {
            return substeps;
        }
        let across = self.nx.max(self.ny).saturating_sub(1) as f32 / 49.0;
        ((substeps as f32 * across).ceil() as u32).clamp(1, range::EFFECTIVE_SUBSTEPS_MAX)
    }

    /// Sub-steps a frame at effort `level` (0 is [`Params::effective_substeps`]; each level
    /// up is the next of [`EFFORT_LEVELS`] times `substeps`, at most `substeps_max`), and
    /// the highest level the budget allows.
    pub fn effort_substeps(&self, level: usize) -> (u32, usize) {
        let base = self.effective_substeps();
        if !self.effort_follows_load {
            return (base, 0);
        }
        let cap = self.scaled_substeps(self.substeps_max).max(base);
        let at = |l: usize| {
            self.scaled_substeps(self.substeps * EFFORT_LEVELS[l] / 2)
                .max(base)
        };
        let top = (0..EFFORT_LEVELS.len())
            .rev()
            .find(|&l| at(l) <= cap)
            .unwrap_or(0);
        let level = level.min(top);
        (at(level), top)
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

    /// Extra constraint passes per sub-step really allowed: `extra_iterations`, times
    /// ⌈points across / 50⌉ with `mesh_scaling` (3 at 128): what one sweep leaves past τc
    /// in a fast pole's pull grows with the cells along the hoist.
    pub fn effective_extra_iterations(&self) -> u32 {
        if !self.mesh_scaling {
            return self.extra_iterations;
        }
        let across = self.nx.max(self.ny).saturating_sub(1) as f32 / 49.0;
        let factor = across.max(1.0).ceil() as u32;
        self.extra_iterations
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
        Method::ALL.iter().copied().find(|&m| {
            let mut p = self.clone();
            p.apply_method(m);
            p == *self
        })
    }

    /// Set one field from text by its name (as `--set name=value` does), validating the result.
    ///
    /// `method` is accepted too and applies a preset's stages. On error nothing changes.
    pub fn set(&mut self, name: &str, value: &str) -> Result<(), ParamError> {
        let mut p = self.clone();
        if name == "method" {
            let m: Method = value
                .parse()
                .map_err(|e: UnknownVariant| ParamError::BadValue {
                    field: "method",
                    value: value.into(),
                    expected: e.allowed,
                })?;
            p.apply_method(m);
        } else if !p.set_field(name, value)? {
            return Err(ParamError::UnknownName {
                name: name.to_string(),
                valid: param_names().join(", "),
            });
        }
        p.validate()?;
        *self = p;
        Ok(())
    }

    /// Height of the flag in metres, from the width and the square cells.
    pub fn height(&self) -> f32 {
        self.cell_size() * (self.ny - 1) as f32
    }

    /// Rest distance between grid neighbours in metres.
    pub fn cell_size(&self) -> f32 {
        self.width / (self.nx - 1) as f32
    }

    /// The least distance self-collision keeps between layers: `thickness`, but at most
    /// half a cell. The contacts skip only a point's own ring of cells, so past two cells a
    /// gently curving sheet touches itself, and the tests grow with the cells the thickness
    /// spans (the default 1 cm is 2.5 cells at 256 x 256 and five at 512 x 512, where a
    /// frame then took seconds and minutes).
    pub fn contact_thickness(&self) -> f32 {
        self.thickness.min(0.5 * self.cell_size())
    }
}

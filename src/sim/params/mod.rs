//! The solver's parameters, declared once in a table (each field with its doc, default,
//! range and panel widget), plus the method presets of the paper and its baselines.

#[macro_use]
mod table;
mod derived;
mod presets;

pub use presets::*;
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
        /// across (`substeps` is the count at 50; not with `coarse_levels`), passes with its
        /// square root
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
        /// Coarse levels before the constraint pass (hierarchical position-based dynamics
        /// on the grid, past 50 points across): a stretch spread over the whole flag is taken
        /// out on every 2nd, 4th, 8th, ... point at once, which a fine sweep does only a cell
        /// at a time, so the sub-steps stay at `substeps` instead of growing with the points
        /// across.
        [Solver] coarse_levels: bool = false,
            widget Widget::new("coarse levels", "Hold the whole flag's stretch on coarse grids before the fine pass, so a fine mesh needs no more sweeps than a coarse one (an addition)").at(Place::Advanced);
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
        /// A grab yields to the cloth (an addition): the grabbed point stops where the taut
        /// cloth can follow it (with `tethers`, within τc of its tethers to the pole) and
        /// follows the cursor again when it comes back, and every point is tethered to the
        /// grab, so its pull crosses the cloth within the sub-step. Off (the paper's), a grab pulls its point
        /// wherever the cursor goes, out of the flag as a spike.
        [Contact] grab_yields: bool = false,
            widget Widget::new("grab yields", "A grab stops where the taut cloth stops and pulls the whole cloth along at once, instead of pulling its point out of the flag (an addition)").at(Place::Mouse);
        /// Solver threads; 0 is automatic (one below 256 x 256 points, else one per core).
        /// Only speed changes: the cloth moves the same, bit for bit.
        [Solver] threads: u32 = 0, range range::THREADS;
    }
}

/// Every name `Params::set` accepts: the fields in declaration order, then `method` and
/// `fabric`.
pub fn param_names() -> Vec<&'static str> {
    PARAM_SPECS
        .iter()
        .map(|s| s.name)
        .chain(["method", "fabric"])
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
    let fabrics: Vec<&str> = Fabric::ALL.iter().map(|f| f.name()).collect();
    out.push_str(&format!(
        "| `fabric` | custom | {} | sets `mass`, `bend_modulus`, `bend_compliance` and `tau_c` from a real fabric's measurements (docs/fabrics.md), keeping the method and the scene |\n",
        fabrics.join(", ")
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

/// Numeric ranges, shared by validation, `--set`, and the UI's sliders.
pub mod range;

mod fabrics;
pub use fabrics::{Fabric, FabricData};

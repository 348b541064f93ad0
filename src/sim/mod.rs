//! The cloth solver of Jeong, Kim, Baek and Ryu (2005): pure Rust on glam, knowing nothing of
//! windows or GPUs, so it can be tested, benchmarked and reused alone.
//!
//! One frame runs, per sub-step: forces → force distribution → Kang's implicit step →
//! Provot's constraint pass → angle smoothing → contacts → velocities made consistent.

// Folders by phase, each private: `frame/` (the loop, the stage order, rollback),
// `params/` (the table, presets, ranges), `mesh/` (the grid's topology), `kernels/` (point
// layout, SIMD, threads), `dynamics/` (forces, distribution, Kang, XPBD, the pass, tethers,
// smoothing, velocities), `collide/` (everything of contact) and `judge/` (metrics and
// the exact intersection counts, sharing no code with `collide/`).
mod collide;
mod dynamics;
mod frame;
mod judge;
mod kernels;
mod mesh;
pub mod params;
pub mod reference;

use collide::CollisionScratch;
use dynamics::constraints::ConstraintScratch;
use dynamics::distribute::DrivenForce;
use dynamics::forces::ForceScratch;
use dynamics::integrate::{KangScratch, Prescribed};
use glam::Vec3;
use kernels::lanes::{Exec, Points};
use mesh::cloth::stiffness_by_kind;
use serde::Serialize;

pub use collide::PoleCapsule;
pub use frame::step::{Snapshot, StageTimes, StepReport};
pub use judge::metrics::Metrics;
pub use mesh::cloth::{ClothGrid, SpringKind, Springs, POLE_LENGTH};
pub use params::{Attachment, Fabric, FabricData, Integrator, Method, ParamError, Params};

/// The stages' kernels and scratch, for the tests, benchmarks and examples that hold them
/// to [`reference`] or time them alone: a testing surface, not the solver's API.
#[doc(hidden)]
pub mod testing {
    pub use super::collide::{
        repel_layers, repel_pole, resolve_contacts, resolve_contacts_gripping,
        resolve_self_collisions, resolve_solid_contacts, untangle, CollisionScratch, PoleCapsule,
        Reach, Response, SelfContact, SolidContact, UntangleCounts, UntangleScratch, Window,
        ZoneLimits, ZoneSprings, BOUND_SHARE, POLE_BOUND_SHARE,
    };
    pub use super::dynamics::constraints::{
        strain_limit, strain_limit_budget, strain_limit_ordered, tether, transpose_plane, Budget,
        ConstraintReport, ConstraintScratch, Hierarchy, RowOrder, STRAIN_TOLERANCE,
    };
    pub use super::dynamics::distribute::{distribute_force, DrivenForce};
    pub use super::dynamics::forces::{
        add_external_forces, add_spring_forces, wind_at, ForceScratch,
    };
    pub use super::dynamics::integrate::{
        explicit_step, kang_step, velocity_from_positions, KangScratch, Prescribed,
    };
    pub use super::dynamics::smoothing::{
        hold_centre, keep_momentum, never_speed_up, smooth_angles,
    };
    pub use super::dynamics::xpbd::{xpbd_project, XpbdScratch};
    pub use super::frame::context::StepContext;
    pub use super::judge::intersect::{
        intersecting_pairs, pole_crossings, segment_crosses_pole, segment_hits_triangle,
        self_intersections,
    };
    pub use super::judge::metrics::{strain_stats, zigzag_score};
    pub use super::kernels::lanes::{
        constrained_count, simd_level, spring_count, use_portable_kernels, Exec, Points, SimdLevel,
    };
    pub use super::mesh::cloth::stiffness_by_kind;
}

/// Positions farther than this from the origin (m) count as a blown-up simulation.
pub const BLOWUP_DISTANCE: f32 = 1.0e4;

/// How the user drives the pole this frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PoleDrive {
    /// Keep the pole where it is (follow mode with the target at the pole).
    #[default]
    Hold,
    /// Follow mode: move the pole so it reaches this offset from its home by the frame's end.
    Follow(Vec3),
    /// Force mode: push the pole's points S with this total force, N (the paper's Fig. 3).
    Force(Vec3),
}

/// A grabbed cloth point pulled toward a target (the viewer's "pull the cloth" drag).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Grab {
    /// The grabbed point's index.
    pub point: u32,
    /// Where the point is pulled, world coordinates: it gets there at the frame's end, or
    /// as far toward it as `grab_speed` allows.
    pub target: Vec3,
}

/// The user's input for one frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameInput {
    /// What the pole does.
    pub pole: PoleDrive,
    /// A grabbed cloth point, if any.
    pub grab: Option<Grab>,
}

/// The rigid pole: S moves with it as one.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Pole {
    /// Displacement from the pole's home position, m.
    pub offset: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
}

/// The solver's scratch: the state in the kernels' layout during a frame, and every buffer
/// the stages reuse. It holds nothing between frames that cannot be rebuilt.
#[derive(Debug, Clone, Default)]
struct Workspace {
    x: Points,
    v: Points,
    forces: Points,
    /// Gravity, air, wind and driven forces when Kang's step takes them explicitly.
    external: Points,
    /// The frame's air and wind forces when they are held over the sub-steps.
    held_external: Points,
    substep_start: Points,
    /// 0 for a held point (S unless released, a grabbed point), 1 for a free one.
    weights: Vec<f32>,
    /// What a stage hands to a later one within the sub-step.
    signals: frame::context::Signals,
    smooth: Points,
    force_scratch: ForceScratch,
    kang: KangScratch,
    constraints: ConstraintScratch,
    driven: Vec<DrivenForce>,
    prescribed: Vec<Prescribed>,
    xpbd: dynamics::xpbd::XpbdScratch,
    collision: CollisionScratch,
    /// The positions at the sub-step's start, untouched by the stages (with self-collision).
    untangle_start: Points,
    untangle: collide::UntangleScratch,
    /// Weights a stage takes instead of the sub-step's: the settling passes' under a grab
    /// (0 also where self-collision pushed), and XPBD's under a pushed pole (1 on S).
    stage_weights: Vec<f32>,
    /// The pole's offset at the sub-step's start.
    pole_start: Vec3,
    /// The pole's prescribed velocity this sub-step in follow mode.
    pole_velocity: Option<Vec3>,
    /// The pass's coarse levels (with `coarse_levels`).
    hierarchy: dynamics::constraints::Hierarchy,
    /// Positions copied out for the diagnostics stage timing adds.
    diagnostic: Vec<Vec3>,
    /// Every point's rest distance to the grabbed point, and which point that is (with
    /// `grab_yields`).
    grab_rest: Vec<f32>,
    grab_rest_of: Option<u32>,
}

/// A flag on a pole: the cloth's state, its parameters and the stepping loop.
#[derive(Debug, Clone)]
pub struct Simulation {
    params: Params,
    grid: ClothGrid,
    positions: Vec<Vec3>,
    velocities: Vec<Vec3>,
    pole: Pole,
    time: f64,
    frame: u64,
    recoveries: u64,
    exec: Exec,
    ws: Workspace,
    last_good: Snapshot,
    released: bool,
    stage_timing: bool,
    pre_pass_strain: bool,
    effort: Effort,
}

/// How hard the solver works this frame when effort follows the load: a level of
/// [`params::EFFORT_LEVELS`], and the frames in a row the cloth has stayed within τc.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct Effort {
    level: usize,
    calm: u32,
    /// Frames left in which a load would show the level last stepped down to cannot hold.
    trial: u32,
    /// The least level the effort may step down to, and for how many frames more: a level
    /// stepped down into that soon had to be left again cannot hold this load.
    floor: usize,
    floor_frames: u32,
    /// The last frame was taken again a level up.
    retaken: bool,
}

impl Simulation {
    /// A flag at rest in its starting pose (flat, straight out from the pole).
    pub fn new(params: Params) -> Result<Simulation, ParamError> {
        params.validate()?;
        let grid = ClothGrid::new(&params);
        let n = grid.len();
        let params_threads = params.threads;
        let mut sim = Simulation {
            params,
            positions: grid.rest_positions.clone(),
            velocities: vec![Vec3::ZERO; n],
            grid,
            pole: Pole::default(),
            time: 0.0,
            frame: 0,
            recoveries: 0,
            exec: Exec::for_mesh(params_threads, n),
            ws: Workspace::default(),
            last_good: Snapshot::default(),
            released: false,
            stage_timing: false,
            pre_pass_strain: false,
            effort: Effort::default(),
        };
        sim.reset();
        Ok(sim)
    }

    /// Put the cloth back in its starting pose at rest, with the pole at home.
    pub fn reset(&mut self) {
        self.positions.clone_from(&self.grid.rest_positions);
        self.velocities.iter_mut().for_each(|v| *v = Vec3::ZERO);
        self.pole = Pole::default();
        self.time = 0.0;
        self.frame = 0;
        self.released = false;
        self.effort = Effort::default();
    }

    /// Let go of the cloth: S leaves the pole and falls with the rest (until `reset`).
    pub fn release(&mut self) {
        self.released = true;
    }

    /// Time each stage of every step ([`StepReport::times`]); off by default, as the clock
    /// reads cost a little in every sub-step.
    pub fn set_stage_timing(&mut self, on: bool) {
        self.stage_timing = on;
    }

    /// Measure the worst strain each constraint pass begins with
    /// ([`StepReport::pre_pass_strain`]); off by default, as it reads every spring in every
    /// sub-step (a tenth of a 128 x 128 frame).
    pub fn set_pre_pass_strain(&mut self, on: bool) {
        self.pre_pass_strain = on;
    }

    /// Drop the solver's scratch buffers (they are rebuilt by the next step), to free their
    /// memory while the simulation waits.
    pub fn drop_workspace(&mut self) {
        self.ws = Workspace::default();
    }

    /// Whether the cloth has been let go of the pole.
    pub fn released(&self) -> bool {
        self.released
    }

    /// Replace the parameters between frames. A new grid shape rebuilds the cloth (at rest,
    /// the pole where it was); anything else takes effect next step with no jump.
    pub fn set_params(&mut self, params: Params) -> Result<(), ParamError> {
        params.validate()?;
        let rebuild = self.params.needs_rebuild(&params);
        if params.threads != self.params.threads {
            self.exec = Exec::for_mesh(params.threads, self.grid.len());
        }
        self.params = params;
        if rebuild {
            let (pole, timing, pre_pass) =
                (self.pole.offset, self.stage_timing, self.pre_pass_strain);
            *self = Simulation::new(self.params.clone())?;
            self.pole.offset = pole;
            self.stage_timing = timing;
            self.pre_pass_strain = pre_pass;
            for (x, r) in self.positions.iter_mut().zip(&self.grid.rest_positions) {
                *x = *r + pole;
            }
        }
        Ok(())
    }

    /// The current parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The grid's structure (springs, triangles, UVs, S).
    pub fn grid(&self) -> &ClothGrid {
        &self.grid
    }

    /// Positions of every mass point, m.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Velocities of every mass point, m/s.
    pub fn velocities(&self) -> &[Vec3] {
        &self.velocities
    }

    /// The pole's state.
    pub fn pole(&self) -> Pole {
        self.pole
    }

    /// The pole's capsule in world coordinates.
    pub fn pole_capsule(&self) -> PoleCapsule {
        PoleCapsule {
            foot: Vec3::new(0.0, self.params.ground_height, 0.0) + self.pole.offset,
            length: POLE_LENGTH,
            radius: self.params.pole_radius,
        }
    }

    /// Simulated time since the last reset, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Frames stepped since the last reset.
    pub fn frame(&self) -> u64 {
        self.frame
    }

    /// How many times a non-finite state was caught and the last good state restored.
    pub fn recoveries(&self) -> u64 {
        self.recoveries
    }

    /// Mass of one point, kg.
    pub fn point_mass(&self) -> f32 {
        self.params.mass / self.grid.len() as f32
    }

    /// Sub-steps the next frame takes, and the most the budget allows (the same unless
    /// effort follows the load).
    pub fn substep_budget(&self) -> (u32, u32) {
        let (now, top) = self.params.effort_substeps(self.effort.level);
        (now, self.params.effort_substeps(top).0)
    }

    /// Threads the solver's kernels run on.
    pub fn threads(&self) -> usize {
        self.exec.threads()
    }

    /// The cloth's quality measures now, the exact intersection counts included (those cost
    /// a few ms at 50 x 50).
    pub fn metrics(&self) -> Metrics {
        let mut m = self.strain_metrics();
        m.self_intersections = judge::intersect::self_intersections(&self.grid, &self.positions);
        m.pole_crossings =
            judge::intersect::pole_crossings(&self.grid, &self.positions, &self.pole_capsule());
        m
    }

    /// The quality measures without the intersection counts (left at 0): cheap enough for
    /// every frame.
    pub fn strain_metrics(&self) -> Metrics {
        // On the solver's pool, so the threads that step the cloth keep its data warm.
        self.exec.install(|| self.compute_metrics())
    }

    fn compute_metrics(&self) -> Metrics {
        let (max_strain, superelastic_fraction) =
            judge::metrics::strain_stats(&self.grid, &self.positions, self.params.tau_c);
        let (kinetic_energy, spring_energy, gravity_energy) = judge::metrics::energies(
            &self.grid,
            stiffness_by_kind(&self.params),
            self.point_mass(),
            self.params.gravity,
            self.params.ground_height,
            &self.positions,
            &self.velocities,
        );
        Metrics {
            max_strain,
            superelastic_fraction,
            zigzag: judge::metrics::zigzag_score(&self.grid, &self.positions),
            kinetic_energy,
            spring_energy,
            gravity_energy,
            self_intersections: 0,
            pole_crossings: 0,
        }
    }
}

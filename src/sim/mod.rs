//! The cloth solver of Jeong, Kim, Baek and Ryu (2005): pure Rust on glam, knowing nothing of
//! windows or GPUs, so it can be tested, benchmarked and reused alone.
//!
//! One frame runs, per sub-step: forces → force distribution → Kang's implicit step →
//! Provot's constraint pass → angle smoothing → contacts → velocities made consistent.

pub mod cloth;
pub mod collision;
pub mod constraints;
pub mod contact;
pub mod distribute;
pub mod forces;
pub mod integrate;
pub mod intersect;
pub mod lanes;
pub mod metrics;
#[macro_use]
pub mod param_table;
pub mod params;
pub mod reference;
pub mod smoothing;
pub mod xpbd;

use cloth::{stiffness_by_kind, ClothGrid, POLE_LENGTH};
use collision::{resolve_self_collisions, CollisionScratch, SelfContact};
use constraints::{strain_limit_ordered, ConstraintReport, ConstraintScratch, RowOrder};
use contact::{resolve_contacts, resolve_solid_contacts, PoleCapsule, SolidContact};
use distribute::{distribute_force, Distribution, DrivenForce};
use forces::ForceScratch;
use glam::Vec3;
use integrate::{explicit_step, kang_step_split, KangScratch, Prescribed};
use lanes::{banded_points, Exec, Points};
pub use metrics::Metrics;
pub use params::{Attachment, Integrator, Method, ParamError, Params};
use serde::Serialize;
use std::time::Instant;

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
    /// Where the point should be at the frame's end, world coordinates.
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

/// Wall-clock seconds each stage took in the last frame (summed over sub-steps).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageTimes {
    /// Spring, gravity, drag and wind forces.
    pub forces: f64,
    /// Force distribution (eq. 5–6), including the pole's inverse dynamics.
    pub distribution: f64,
    /// The time integrator.
    pub integration: f64,
    /// Provot's constraint pass.
    pub constraints: f64,
    /// Angle smoothing (eq. 7).
    pub smoothing: f64,
    /// Contacts and velocity update.
    pub contacts: f64,
    /// Self-collision.
    pub self_collision: f64,
}

impl StageTimes {
    /// Add another frame's times to these.
    pub fn add(&mut self, other: &StageTimes) {
        self.forces += other.forces;
        self.distribution += other.distribution;
        self.integration += other.integration;
        self.constraints += other.constraints;
        self.smoothing += other.smoothing;
        self.contacts += other.contacts;
        self.self_collision += other.self_collision;
    }

    /// Sum of all stages, s.
    pub fn total(&self) -> f64 {
        self.forces
            + self.distribution
            + self.integration
            + self.constraints
            + self.smoothing
            + self.contacts
            + self.self_collision
    }
}

/// What one frame did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StepReport {
    /// Constraint iterations summed over the frame's sub-steps.
    pub constraint_iterations: u32,
    /// Sweeps over all constrained springs summed over the sub-steps (each iteration, plus
    /// the sweep that finds nothing left or checks the capped result).
    pub constraint_sweeps: u32,
    /// True when every sub-step's constraint pass converged (or the pass is off).
    pub converged: bool,
    /// The acceleration the distribution shared out in the last sub-step, m/s².
    pub distributed_acceleration: Vec3,
    /// Time per stage.
    pub times: StageTimes,
    /// True when the frame went non-finite and the last good state was restored.
    pub recovered: bool,
    /// Self-contacts resolved, summed over the sub-steps.
    pub self_contacts: u32,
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
    weights: Vec<f32>,
    smooth: Points,
    force_scratch: ForceScratch,
    kang: KangScratch,
    constraints: ConstraintScratch,
    driven: Vec<DrivenForce>,
    prescribed: Vec<Prescribed>,
    xpbd: xpbd::XpbdScratch,
    collision: CollisionScratch,
    /// The pole's offset at the sub-step's start.
    pole_start: Vec3,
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
    good: (Vec<Vec3>, Vec<Vec3>, Pole),
    released: bool,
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
            good: (
                Vec::with_capacity(n),
                Vec::with_capacity(n),
                Pole::default(),
            ),
            released: false,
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
    }

    /// Let go of the cloth: S leaves the pole and falls with the rest (until `reset`).
    pub fn release(&mut self) {
        self.released = true;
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
            let pole = self.pole.offset;
            *self = Simulation::new(self.params.clone())?;
            self.pole.offset = pole;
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

    /// Threads the solver's kernels run on.
    pub fn threads(&self) -> usize {
        self.exec.threads()
    }

    /// The cloth's quality measures now, the exact intersection counts included (those cost
    /// a few ms at 50 x 50).
    pub fn metrics(&self) -> Metrics {
        let mut m = self.strain_metrics();
        m.self_intersections = intersect::self_intersections(&self.grid, &self.positions);
        m.pole_crossings =
            intersect::pole_crossings(&self.grid, &self.positions, &self.pole_capsule());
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
            metrics::strain_stats(&self.grid, &self.positions, self.params.tau_c);
        let (kinetic_energy, spring_energy, gravity_energy) = metrics::energies(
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
            zigzag: metrics::zigzag_score(&self.grid, &self.positions),
            kinetic_energy,
            spring_energy,
            gravity_energy,
            self_intersections: 0,
            pole_crossings: 0,
        }
    }

    /// Advance one frame of length `time_step` (in `substeps` equal sub-steps).
    pub fn step(&mut self, input: &FrameInput) -> StepReport {
        self.good.0.clone_from(&self.positions);
        self.good.1.clone_from(&self.velocities);
        self.good.2 = self.pole;

        let n = self.params.effective_substeps();
        let h = self.params.time_step / n as f32;
        let start_offset = self.pole.offset;
        let mut report = StepReport {
            converged: true,
            ..StepReport::default()
        };
        // A grab must name a cloth point off the pole (the pole holds S) and a finite target.
        let grab = input.grab.filter(|g| {
            (g.point as usize) < self.positions.len()
                && g.target.is_finite()
                && !self.grid.attached.contains(&g.point)
        });
        self.ws.x.load(&self.positions);
        self.ws.v.load(&self.velocities);
        let exec = self.exec.clone();
        exec.install(|| self.substeps(n, h, start_offset, input, grab, &mut report));
        self.ws.x.store(&mut self.positions);
        self.ws.v.store(&mut self.velocities);
        self.frame += 1;

        let finite = lanes::all_within(&self.ws.x, BLOWUP_DISTANCE)
            && lanes::all_finite(&self.ws.v)
            && self.pole.offset.is_finite()
            && self.pole.velocity.is_finite();
        if !finite {
            std::mem::swap(&mut self.positions, &mut self.good.0);
            self.velocities.iter_mut().for_each(|v| *v = Vec3::ZERO);
            self.pole = Pole {
                offset: self.good.2.offset,
                velocity: Vec3::ZERO,
            };
            self.recoveries += 1;
            report.recovered = true;
            log::warn!(
                "simulation went non-finite at frame {}; restored the last good state",
                self.frame
            );
        }
        report
    }

    /// The frame's sub-steps, each with its share of the pole's motion and the grab.
    fn substeps(
        &mut self,
        n: u32,
        h: f32,
        start_offset: Vec3,
        input: &FrameInput,
        grab: Option<Grab>,
        report: &mut StepReport,
    ) {
        for s in 0..n {
            let fraction = (s + 1) as f32 / n as f32;
            let drive = match input.pole {
                PoleDrive::Hold => PoleDrive::Follow(start_offset),
                PoleDrive::Follow(target) if target.is_finite() => {
                    PoleDrive::Follow(start_offset.lerp(target, fraction))
                }
                PoleDrive::Follow(_) => PoleDrive::Follow(start_offset),
                PoleDrive::Force(f) if f.is_finite() => PoleDrive::Force(f),
                PoleDrive::Force(_) => PoleDrive::Force(Vec3::ZERO),
            };
            let sub_grab = grab.map(|g| {
                let from = self.good.0[g.point as usize];
                Grab {
                    point: g.point,
                    target: from.lerp(g.target, fraction),
                }
            });
            self.substep(h, s, drive, sub_grab, report);
        }
    }

    /// The force on the whole pole that gives S the acceleration `a` once distribution has
    /// shared its excess (inverse dynamics for follow mode and grabs).
    fn inverse_dynamics(&self, a: Vec3, driven_mass: f32) -> Vec3 {
        let mu = self.params.mu;
        let magnitude = a.length();
        if self.params.distribution && magnitude > mu {
            let dir = a / magnitude;
            dir * (driven_mass * mu + self.params.mass * (magnitude - mu))
        } else {
            a * driven_mass
        }
    }

    fn substep(
        &mut self,
        h: f32,
        index: u32,
        drive: PoleDrive,
        grab: Option<Grab>,
        report: &mut StepReport,
    ) {
        let m = self.point_mass();
        let n = self.grid.len();
        let ws = &mut self.ws;
        ws.substep_start.copy_from(&ws.x);
        ws.weights.clear();
        ws.weights.resize(n, 1.0);
        if !self.released {
            for &s in &self.grid.attached {
                ws.weights[s as usize] = 0.0;
            }
        }
        ws.pole_start = self.pole.offset;
        if let Some(g) = grab {
            ws.weights[g.point as usize] = 0.0;
        }

        let t0 = Instant::now();
        self.stage_forces(h, m, index);
        let t1 = Instant::now();
        let pole_velocity = self.stage_driven_forces(h, m, drive, grab, report);
        let t2 = Instant::now();
        self.stage_integrate(h, m, drive, pole_velocity, grab);
        let t3 = Instant::now();
        let smooth_now = self.params.smoothing;
        let (mut constraints, mut smoothing, mut contacts) = (0.0, 0.0, 0.0);
        let solid = self.params.solid_pole;
        let mut collision = 0.0;
        if self.params.pass_last {
            // Smoothing (and the paper's contacts) first: the pass has the last word on every
            // spring, but for the layers and the solid pole, which must hold in every frame.
            if smooth_now {
                smoothing += self.stage_smoothing();
            }
            if !solid {
                contacts += self.stage_contacts(h, grab, false);
            }
            constraints += self.stage_constraints(h, drive, report);
            collision += self.stage_self_collision(report);
            if solid {
                contacts += self.stage_contacts(h, grab, false);
            }
            contacts += self.stage_velocities(h, grab);
        } else {
            constraints += self.stage_constraints(h, drive, report);
            if smooth_now {
                smoothing += self.stage_smoothing();
            }
            collision += self.stage_self_collision(report);
            contacts += self.stage_contacts(h, grab, true);
        }
        self.time += f64::from(h);

        let t = &mut report.times;
        t.forces += (t1 - t0).as_secs_f64();
        t.distribution += (t2 - t1).as_secs_f64();
        t.integration += (t3 - t2).as_secs_f64();
        t.constraints += constraints;
        t.smoothing += smoothing;
        t.contacts += contacts;
        t.self_collision += collision;
    }

    /// Self-collision (with `self_collision`). Returns the seconds it took.
    fn stage_self_collision(&mut self, report: &mut StepReport) -> f64 {
        if !self.params.self_collision {
            return 0.0;
        }
        let t = Instant::now();
        let ws = &mut self.ws;
        let counts = resolve_self_collisions(
            (self.grid.nx, self.grid.ny),
            &mut ws.x,
            &mut ws.substep_start,
            &ws.weights,
            SelfContact {
                thickness: self.params.thickness,
                friction: self.params.friction,
            },
            &mut ws.collision,
        );
        report.self_contacts += counts.contacts;
        t.elapsed().as_secs_f64()
    }

    /// Stage 2b: angle smoothing (eq. 7). Returns the seconds it took.
    fn stage_smoothing(&mut self) -> f64 {
        let t = Instant::now();
        let ws = &mut self.ws;
        smoothing::smooth_angles(
            &self.exec,
            &self.grid,
            &mut ws.x,
            &ws.weights,
            self.params.alpha,
            &mut ws.smooth,
        );
        t.elapsed().as_secs_f64()
    }

    /// Stage 0: springs, gravity, drag and wind. With `explicit_external` the springs go to
    /// `forces` and the rest to `external`; with `wind_every` above 1 the air's forces are
    /// computed every that many sub-steps and held.
    fn stage_forces(&mut self, h: f32, m: f32, substep: u32) {
        let (params, grid, ws) = (&self.params, &self.grid, &mut self.ws);
        ws.forces.resize(grid.len());
        ws.forces.fill_zero();
        if params.integrator != Integrator::Xpbd {
            forces::add_spring_forces(
                &self.exec,
                grid,
                stiffness_by_kind(params),
                params.damping,
                &ws.x,
                &ws.v,
                &mut ws.forces,
                &mut ws.force_scratch,
            );
        }
        let wind = forces::wind_at(params, self.time as f32);
        if !params.splits_external() {
            forces::add_external_forces(
                &self.exec,
                grid,
                params,
                wind,
                h,
                m,
                &ws.weights,
                &ws.x,
                &ws.v,
                &mut ws.forces,
                &mut ws.force_scratch,
            );
            return;
        }
        ws.external.resize(grid.len());
        let every = params.wind_every.max(1);
        if every > 1 && substep % every != 0 {
            ws.external.copy_from(&ws.held_external);
            return;
        }
        // Held forces act for `every` sub-steps, so the air's cap uses that span.
        let span = h * every as f32;
        ws.external.fill_zero();
        forces::add_external_forces(
            &self.exec,
            grid,
            params,
            wind,
            span,
            m,
            &ws.weights,
            &ws.x,
            &ws.v,
            &mut ws.external,
            &mut ws.force_scratch,
        );
        if every > 1 {
            ws.held_external.copy_from(&ws.external);
        }
    }

    /// Stage 1a: the driven forces (pole, grab) and their distribution. Returns the pole's
    /// prescribed velocity in follow mode.
    fn stage_driven_forces(
        &mut self,
        h: f32,
        m: f32,
        drive: PoleDrive,
        grab: Option<Grab>,
        report: &mut StepReport,
    ) -> Option<Vec3> {
        let attached = &self.grid.attached;
        let s_mass = m * attached.len() as f32;
        let mut pole_velocity = None;
        let pole_force = match drive {
            PoleDrive::Follow(target) => {
                let v_req = (target - self.pole.offset) / h;
                let a_req = (v_req - self.pole.velocity) / h;
                pole_velocity = Some(v_req);
                self.inverse_dynamics(a_req, s_mass)
            }
            PoleDrive::Force(f) => f,
            PoleDrive::Hold => Vec3::ZERO,
        };
        let grab_force = grab.map(|g| {
            let i = g.point as usize;
            let v_req = (g.target - self.ws.x.get(i)) / h;
            let a_req = (v_req - self.ws.v.get(i)) / h;
            (self.inverse_dynamics(a_req, m), v_req)
        });
        let ws = &mut self.ws;
        ws.driven.clear();
        ws.prescribed.clear();
        let per_point = pole_force / attached.len() as f32;
        let held: &[u32] = if self.released { &[] } else { attached };
        for &s in held {
            ws.driven.push(DrivenForce {
                point: s,
                force: per_point,
            });
            if let Some(v) = pole_velocity {
                ws.prescribed.push(Prescribed {
                    point: s,
                    velocity: v,
                });
            }
        }
        if let (Some(g), Some((force, velocity))) = (grab, grab_force) {
            ws.driven.push(DrivenForce {
                point: g.point,
                force,
            });
            ws.prescribed.push(Prescribed {
                point: g.point,
                velocity,
            });
        }
        let target = if self.params.splits_external() {
            &mut ws.external
        } else {
            &mut ws.forces
        };
        let distribution: Distribution = distribute_force(
            target,
            m,
            &ws.driven,
            self.params.mu,
            self.params.distribution,
        );
        report.distributed_acceleration = distribution.acceleration;
        pole_velocity
    }

    /// Stage 1b: integrate, then move S rigidly with the pole and a grabbed point to its
    /// target.
    fn stage_integrate(
        &mut self,
        h: f32,
        m: f32,
        drive: PoleDrive,
        pole_velocity: Option<Vec3>,
        grab: Option<Grab>,
    ) {
        let (params, grid, ws) = (&self.params, &self.grid, &mut self.ws);
        if params.splits_external() && params.integrator == Integrator::Explicit {
            let e = &ws.external;
            banded_points(&self.exec, grid.nx, grid.ny, &mut ws.forces, |part, r| {
                forces::add_scaled(part, e.slice(r), 1.0)
            });
        }
        let external = params.splits_external().then_some(&ws.external);
        match params.integrator {
            Integrator::Kang => kang_step_split(
                &self.exec,
                grid,
                stiffness_by_kind(params),
                params.damping,
                m,
                h,
                &ws.forces,
                external,
                &ws.prescribed,
                &mut ws.x,
                &mut ws.v,
                &mut ws.kang,
            ),
            Integrator::Explicit => explicit_step(
                &self.exec,
                grid,
                m,
                h,
                &ws.forces,
                &ws.prescribed,
                &mut ws.x,
                &mut ws.v,
            ),
            // XPBD's prediction: the springs act later, as constraints.
            Integrator::Xpbd => explicit_step(
                &self.exec,
                grid,
                m,
                h,
                &ws.external,
                &ws.prescribed,
                &mut ws.x,
                &mut ws.v,
            ),
        }
        // The pole is rigid: S moves as one, exactly with it (until the cloth is let go).
        let attached = &grid.attached;
        if self.released {
            if let PoleDrive::Follow(target) = drive {
                self.pole.velocity = pole_velocity.unwrap_or(Vec3::ZERO);
                self.pole.offset = target;
            } else {
                self.pole.velocity = Vec3::ZERO;
            }
            if let Some(g) = grab {
                ws.x.set(g.point as usize, g.target);
            }
            return;
        }
        match drive {
            PoleDrive::Follow(target) => {
                self.pole.velocity = pole_velocity.unwrap_or(Vec3::ZERO);
                self.pole.offset = target;
            }
            _ => {
                let mean = attached.iter().map(|&s| ws.v.get(s as usize)).sum::<Vec3>()
                    / attached.len() as f32;
                self.pole.velocity = mean;
                self.pole.offset += mean * h;
            }
        }
        for &s in attached {
            let s = s as usize;
            ws.x.set(s, grid.rest_positions[s] + self.pole.offset);
            ws.v.set(s, self.pole.velocity);
        }
        if let Some(g) = grab {
            ws.x.set(g.point as usize, g.target);
        }
    }

    /// Stage 2a: XPBD's constraints (with that integrator), then tethers and Provot's
    /// constraint pass. Returns the seconds it took.
    fn stage_constraints(&mut self, h: f32, drive: PoleDrive, report: &mut StepReport) -> f64 {
        let t = Instant::now();
        if self.params.integrator == Integrator::Xpbd {
            self.stage_xpbd(h, drive);
        }
        let (params, grid, ws) = (&self.params, &self.grid, &mut self.ws);
        if !params.constraints {
            return t.elapsed().as_secs_f64();
        }
        if params.tethers && !self.released {
            constraints::tether(grid, &mut ws.x, &ws.weights, params.pass_tau());
        }
        let order = if params.outward {
            RowOrder::Outward
        } else {
            RowOrder::Banded
        };
        let c: ConstraintReport = strain_limit_ordered(
            &self.exec,
            grid,
            &mut ws.x,
            &ws.weights,
            params.pass_tau(),
            params.effective_iterations(),
            &mut ws.constraints,
            order,
        );
        report.constraint_iterations += c.iterations;
        report.constraint_sweeps += c.sweeps;
        report.converged &= c.converged;
        t.elapsed().as_secs_f64()
    }

    /// XPBD's distance constraints. In force mode the pole's points take part as free points
    /// (so the cloth pulls back on the pole), then move on together by their mean
    /// correction: the pole stays rigid.
    fn stage_xpbd(&mut self, h: f32, drive: PoleDrive) {
        let (params, grid, ws) = (&self.params, &self.grid, &mut self.ws);
        let pushed = matches!(drive, PoleDrive::Force(_)) && !self.released;
        if pushed {
            for &s in &grid.attached {
                ws.weights[s as usize] = 1.0;
            }
        }
        let d = grid.cell;
        let shear = if params.shear_fraction > 0.0 {
            params.compliance / params.shear_fraction
        } else {
            f32::INFINITY
        };
        xpbd::xpbd_project(
            grid,
            &mut ws.x,
            &ws.weights,
            [params.compliance, shear, params.bend_compliance * d * d],
            params.mass / grid.len() as f32,
            h,
            params.effective_iterations(),
            &mut ws.xpbd,
        );
        if pushed {
            let attached = &grid.attached;
            let mean = attached
                .iter()
                .map(|&s| {
                    ws.x.get(s as usize) - (grid.rest_positions[s as usize] + self.pole.offset)
                })
                .sum::<Vec3>()
                / attached.len() as f32;
            self.pole.offset += mean;
            self.pole.velocity += mean / h;
            for &s in attached {
                let s = s as usize;
                ws.x.set(s, grid.rest_positions[s] + self.pole.offset);
                ws.v.set(s, self.pole.velocity);
                ws.weights[s] = 0.0;
            }
        }
    }

    /// Contacts, then (with `velocities`) velocities consistent with the corrected positions.
    /// Returns the seconds it took.
    fn stage_contacts(&mut self, h: f32, grab: Option<Grab>, velocities: bool) -> f64 {
        let t = Instant::now();
        let capsule = self.pole_capsule();
        let ws = &mut self.ws;
        if self.params.solid_pole {
            resolve_solid_contacts(
                &mut ws.x,
                &ws.substep_start,
                &ws.weights,
                &self.grid.edges,
                self.params.ground_height,
                &capsule,
                SolidContact {
                    ground_friction: self.params.friction,
                    pole_friction: self.params.pole_friction,
                    pole_shift: self.pole.offset - ws.pole_start,
                    // An edge longer than three cells (a diagonal at 112 % strain) is a
                    // blown-up cloth, which recovery catches.
                    edge_reach: self.params.pole_radius + 3.0 * self.grid.cell,
                },
            );
        } else {
            resolve_contacts(
                &mut ws.x,
                &ws.substep_start,
                &ws.weights,
                self.params.ground_height,
                &capsule,
            );
        }
        let spent = t.elapsed().as_secs_f64();
        if velocities {
            spent + self.stage_velocities(h, grab)
        } else {
            spent
        }
    }

    /// Velocities consistent with the sub-step's corrected positions. Returns the seconds it
    /// took.
    fn stage_velocities(&mut self, h: f32, grab: Option<Grab>) -> f64 {
        let t = Instant::now();
        let (grid, ws) = (&self.grid, &mut self.ws);
        let inv_h = 1.0 / h;
        let (x, x0, w) = (&ws.x, &ws.substep_start, &ws.weights);
        banded_points(&self.exec, grid.nx, grid.ny, &mut ws.v, |part, r| {
            contact::velocity_from_positions(
                part,
                x.slice(r.clone()),
                x0.slice(r.clone()),
                &w[r],
                inv_h,
            )
        });
        if let Some(g) = grab {
            let i = g.point as usize;
            ws.v.set(i, (g.target - ws.substep_start.get(i)) * inv_h);
        }
        t.elapsed().as_secs_f64()
    }
}

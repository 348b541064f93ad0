//! The cloth solver of Jeong, Kim, Baek and Ryu (2005): pure Rust on glam, knowing nothing of
//! windows or GPUs, so it can be tested, benchmarked and reused alone.
//!
//! One frame runs, per sub-step: forces → force distribution → Kang's implicit step →
//! Provot's constraint pass → angle smoothing → contacts → velocities made consistent.

pub mod cloth;
pub mod constraints;
pub mod contact;
pub mod distribute;
pub mod forces;
pub mod integrate;
pub mod metrics;
pub mod params;
pub mod smoothing;

use cloth::{stiffness_by_kind, ClothGrid, POLE_LENGTH};
use constraints::{strain_limit, ConstraintReport};
use contact::{resolve_contacts, PoleCapsule};
use distribute::{distribute_force, Distribution, DrivenForce};
use glam::Vec3;
use integrate::{explicit_step, kang_step, KangScratch, Prescribed};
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
}

impl StageTimes {
    /// Sum of all stages, s.
    pub fn total(&self) -> f64 {
        self.forces
            + self.distribution
            + self.integration
            + self.constraints
            + self.smoothing
            + self.contacts
    }
}

/// What one frame did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StepReport {
    /// Constraint iterations summed over the frame's sub-steps.
    pub constraint_iterations: u32,
    /// True when every sub-step's constraint pass converged (or the pass is off).
    pub converged: bool,
    /// The acceleration the distribution shared out in the last sub-step, m/s².
    pub distributed_acceleration: Vec3,
    /// Time per stage.
    pub times: StageTimes,
    /// True when the frame went non-finite and the last good state was restored.
    pub recovered: bool,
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
    held: Vec<bool>,
    forces: Vec<Vec3>,
    substep_start: Vec<Vec3>,
    smooth_scratch: Vec<Vec3>,
    kang_scratch: KangScratch,
    driven: Vec<DrivenForce>,
    prescribed: Vec<Prescribed>,
    good: (Vec<Vec3>, Vec<Vec3>, Pole),
}

impl Simulation {
    /// A flag at rest in its starting pose (flat, straight out from the pole).
    pub fn new(params: Params) -> Result<Simulation, ParamError> {
        params.validate()?;
        let grid = ClothGrid::new(&params);
        let n = grid.len();
        let mut sim = Simulation {
            params,
            positions: grid.rest_positions.clone(),
            velocities: vec![Vec3::ZERO; n],
            grid,
            pole: Pole::default(),
            time: 0.0,
            frame: 0,
            recoveries: 0,
            held: vec![false; n],
            forces: vec![Vec3::ZERO; n],
            substep_start: Vec::with_capacity(n),
            smooth_scratch: Vec::with_capacity(n),
            kang_scratch: KangScratch::default(),
            driven: Vec::new(),
            prescribed: Vec::new(),
            good: (
                Vec::with_capacity(n),
                Vec::with_capacity(n),
                Pole::default(),
            ),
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
    }

    /// Replace the parameters between frames. A new grid shape rebuilds the cloth (at rest,
    /// the pole where it was); anything else takes effect next step with no jump.
    pub fn set_params(&mut self, params: Params) -> Result<(), ParamError> {
        params.validate()?;
        let rebuild = self.params.needs_rebuild(&params);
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

    /// The cloth's quality measures now.
    pub fn metrics(&self) -> Metrics {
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
        }
    }

    /// Advance one frame of length `time_step` (in `substeps` equal sub-steps).
    pub fn step(&mut self, input: &FrameInput) -> StepReport {
        self.good.0.clone_from(&self.positions);
        self.good.1.clone_from(&self.velocities);
        self.good.2 = self.pole;

        let n = self.params.substeps;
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
            self.substep(h, drive, sub_grab, &mut report);
        }
        self.frame += 1;

        let finite = self
            .positions
            .iter()
            .all(|x| x.is_finite() && x.length_squared() < BLOWUP_DISTANCE * BLOWUP_DISTANCE)
            && self.velocities.iter().all(|v| v.is_finite())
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

    fn substep(&mut self, h: f32, drive: PoleDrive, grab: Option<Grab>, report: &mut StepReport) {
        let params = &self.params;
        let grid = &self.grid;
        let m = params.mass / grid.len() as f32;
        let stiffness = stiffness_by_kind(params);
        let attached = &grid.attached;

        self.substep_start.clone_from(&self.positions);
        self.held.iter_mut().for_each(|h| *h = false);
        for &s in attached {
            self.held[s as usize] = true;
        }
        if let Some(g) = grab {
            self.held[g.point as usize] = true;
        }

        // Stage 0: forces.
        let t0 = Instant::now();
        self.forces.iter_mut().for_each(|f| *f = Vec3::ZERO);
        forces::add_spring_forces(
            grid,
            stiffness,
            params.damping,
            &self.positions,
            &self.velocities,
            &mut self.forces,
        );
        let wind = forces::wind_at(params, self.time as f32);
        forces::add_external_forces(
            grid,
            params,
            wind,
            h,
            m,
            &self.held,
            &self.positions,
            &self.velocities,
            &mut self.forces,
        );

        // Stage 1a: the driven forces (pole, grab) and their distribution.
        let t1 = Instant::now();
        self.driven.clear();
        self.prescribed.clear();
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
        let per_point = pole_force / attached.len() as f32;
        for &s in attached {
            self.driven.push(DrivenForce {
                point: s,
                force: per_point,
            });
            if let Some(v) = pole_velocity {
                self.prescribed.push(Prescribed {
                    point: s,
                    velocity: v,
                });
            }
        }
        if let Some(g) = grab {
            let i = g.point as usize;
            let v_req = (g.target - self.positions[i]) / h;
            let a_req = (v_req - self.velocities[i]) / h;
            let force = self.inverse_dynamics(a_req, m);
            self.driven.push(DrivenForce {
                point: g.point,
                force,
            });
            self.prescribed.push(Prescribed {
                point: g.point,
                velocity: v_req,
            });
        }
        let params = &self.params;
        let grid = &self.grid;
        let distribution: Distribution = distribute_force(
            &mut self.forces,
            m,
            &self.driven,
            params.mu,
            params.distribution,
        );
        report.distributed_acceleration = distribution.acceleration;

        // Stage 1b: integrate.
        let t2 = Instant::now();
        match params.integrator {
            Integrator::Kang => kang_step(
                grid,
                stiffness,
                params.damping,
                m,
                h,
                &self.forces,
                &self.prescribed,
                &mut self.positions,
                &mut self.velocities,
                &mut self.kang_scratch,
            ),
            Integrator::Explicit => explicit_step(
                m,
                h,
                &self.forces,
                &self.prescribed,
                &mut self.positions,
                &mut self.velocities,
            ),
        }
        // The pole is rigid: S moves as one, exactly with it.
        match drive {
            PoleDrive::Follow(target) => {
                self.pole.velocity = pole_velocity.unwrap_or(Vec3::ZERO);
                self.pole.offset = target;
            }
            _ => {
                let mean = attached
                    .iter()
                    .map(|&s| self.velocities[s as usize])
                    .sum::<Vec3>()
                    / attached.len() as f32;
                self.pole.velocity = mean;
                self.pole.offset += mean * h;
            }
        }
        for &s in attached {
            let s = s as usize;
            self.positions[s] = grid.rest_positions[s] + self.pole.offset;
            self.velocities[s] = self.pole.velocity;
        }
        if let Some(g) = grab {
            self.positions[g.point as usize] = g.target;
        }

        // Stage 2a: Provot's constraint pass.
        let t3 = Instant::now();
        let constraint = if params.constraints {
            if params.tethers {
                constraints::tether(grid, &mut self.positions, &self.held, params.tau_c);
            }
            strain_limit(
                grid,
                &mut self.positions,
                &self.held,
                params.tau_c,
                params.max_iterations,
            )
        } else {
            ConstraintReport {
                iterations: 0,
                converged: true,
            }
        };
        report.constraint_iterations += constraint.iterations;
        report.converged &= constraint.converged;

        // Stage 2b: angle smoothing.
        let t4 = Instant::now();
        if params.smoothing {
            smoothing::smooth_angles(
                grid,
                &mut self.positions,
                &self.held,
                params.alpha,
                &mut self.smooth_scratch,
            );
        }

        // Contacts, then velocities consistent with the corrected positions.
        let t5 = Instant::now();
        let capsule = self.pole_capsule();
        resolve_contacts(
            &mut self.positions,
            &self.substep_start,
            &self.held,
            self.params.ground_height,
            &capsule,
        );
        let inv_h = 1.0 / h;
        for ((v, x), (x0, &held)) in self
            .velocities
            .iter_mut()
            .zip(&self.positions)
            .zip(self.substep_start.iter().zip(&self.held))
        {
            if !held {
                *v = (*x - *x0) * inv_h;
            }
        }
        if let Some(g) = grab {
            let i = g.point as usize;
            self.velocities[i] = (g.target - self.substep_start[i]) * inv_h;
        }
        let t6 = Instant::now();
        self.time += f64::from(h);

        let t = &mut report.times;
        t.forces += (t1 - t0).as_secs_f64();
        t.distribution += (t2 - t1).as_secs_f64();
        t.integration += (t3 - t2).as_secs_f64();
        t.constraints += (t4 - t3).as_secs_f64();
        t.smoothing += (t5 - t4).as_secs_f64();
        t.contacts += (t6 - t5).as_secs_f64();
    }
}

//! What a frame reports (its stages' times, the pass's work, contacts, recoveries) and the
//! state a frame gone non-finite is rolled back to.

use super::step::Stage;
use crate::sim::Pole;
use glam::Vec3;
use serde::Serialize;

/// Wall-clock seconds each stage took in the last frame (summed over sub-steps), when stage
/// timing is on ([`crate::sim::Simulation::set_stage_timing`]); all zero otherwise.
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

    pub(super) fn slot(&mut self, stage: Stage) -> &mut f64 {
        match stage {
            Stage::Forces => &mut self.forces,
            Stage::Driven => &mut self.distribution,
            Stage::Integrate => &mut self.integration,
            Stage::Constraints => &mut self.constraints,
            Stage::Smoothing => &mut self.smoothing,
            Stage::SelfCollision | Stage::Untangle => &mut self.self_collision,
            Stage::Contacts | Stage::Velocities => &mut self.contacts,
        }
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
    /// Time per stage (zero unless stage timing is on).
    pub times: StageTimes,
    /// True when the frame went non-finite and the last good state was restored.
    pub recovered: bool,
    /// Self-contacts resolved, summed over the sub-steps.
    pub self_contacts: u32,
    /// Points untangling put in impact zones, summed over the sub-steps.
    pub untangle_zoned: u32,
    /// Sub-steps the frame took to the end: fewer than it has when one blew the cloth up,
    /// since the frame stops there and is rolled back.
    pub substeps_completed: u32,
    /// Sub-steps the frame had (more than `substeps` while effort follows the load).
    pub substeps: u32,
    /// Sub-steps of a first try of the frame that ended loaded past τc and was taken again
    /// a level up (`substeps` is the second's; the passes and stage times count both); 0
    /// when it held at once.
    pub retaken_substeps: u32,
    /// The worst structural strain a constraint pass began with this frame: what the
    /// integrator left for it (measured only with
    /// [`crate::sim::Simulation::set_pre_pass_strain`]; 0 otherwise).
    pub pre_pass_strain: f32,
}

/// The state a frame started from: what a frame that goes non-finite is rolled back to.
#[derive(Debug, Clone, Default)]
pub struct Snapshot {
    /// Positions, m.
    pub positions: Vec<Vec3>,
    /// Velocities, m/s.
    pub velocities: Vec<Vec3>,
    /// The pole.
    pub pole: Pole,
}

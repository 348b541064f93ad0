//! One frame of the solver: its sub-steps, each the stages called in a fixed order, with
//! the frame's input shared out over them and a non-finite frame undone.

use crate::sim::kernels::lanes;
use crate::sim::{FrameInput, Grab, Pole, PoleDrive, Simulation, BLOWUP_DISTANCE};
use glam::Vec3;
use std::time::Instant;

pub use super::report::{Snapshot, StageTimes, StepReport};

/// The stages of a sub-step, in the names the orders below use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Stage {
    /// Springs, gravity, air, wind.
    Forces,
    /// The pole's and the grab's forces, and their distribution.
    Driven,
    /// The time integrator, then S and a grabbed point moved to their targets.
    Integrate,
    /// XPBD's constraints, tethers and Provot's pass.
    Constraints,
    /// Angle smoothing.
    Smoothing,
    /// Cloth against cloth.
    SelfCollision,
    /// Self-collision's fail-safe: no new crossing of the cloth through itself.
    Untangle,
    /// Ground and pole.
    Contacts,
    /// Velocities consistent with the corrected positions.
    Velocities,
}

use Stage::*;

/// The paper's order: the pass, then smoothing, then contacts.
const PAPER_ORDER: [Stage; 9] = [
    Forces,
    Driven,
    Integrate,
    Constraints,
    Smoothing,
    SelfCollision,
    Contacts,
    Untangle,
    Velocities,
];
/// `pass_last`: the pass has the last word on every spring (after smoothing and the paper's
/// point contacts), but for the layers, which must hold in every frame.
const PASS_LAST_ORDER: [Stage; 9] = [
    Forces,
    Driven,
    Integrate,
    Smoothing,
    Contacts,
    Constraints,
    SelfCollision,
    Untangle,
    Velocities,
];
/// `pass_last` with `solid_pole`: the solid pole too must hold in every frame. In every
/// order, with `solid_pole`, the contacts are followed by `pole_passes` rounds of the pass
/// and the contacts, which settle the springs the pole pushed long.
const PASS_LAST_SOLID_ORDER: [Stage; 9] = [
    Forces,
    Driven,
    Integrate,
    Smoothing,
    Constraints,
    SelfCollision,
    Contacts,
    Untangle,
    Velocities,
];

/// Worst strain, in τc, past which the next frame takes a level more effort while more
/// than [`EFFORT_SHARE`] of the springs are past τc; past [`EFFORT_SURGE`] it does so
/// whatever the share (a few springs of a flag hanging in still air sit at 1.1 τc).
const EFFORT_UP: f32 = 1.1;
/// Share of the structural springs past τc that, with a strain past [`EFFORT_UP`], asks
/// for more effort.
const EFFORT_SHARE: f32 = 0.002;
/// Worst strain, in τc, that asks for more effort on its own.
const EFFORT_SURGE: f32 = 1.3;
/// Worst strain, in τc, within which a frame counts as calm.
const EFFORT_CALM: f32 = 1.05;
/// Calm frames in a row before the effort takes a level back (a second at 30 frames/s).
const CALM_FRAMES: u32 = 30;
/// A level stepped down into that is loaded within this many frames cannot hold the load.
const FAILED_WITHIN: u32 = 30;
/// Frames the effort stays above a level that could not hold (three seconds): a steady load
/// tries the level below a third as often, and the effort still comes back soon after the
/// wind drops.
const FLOOR_FRAMES: u32 = 90;

/// How loaded a frame's structural springs end: the worst strain in τc, and the share past τc.
#[derive(Debug, Clone, Copy)]
struct Load {
    strain: f32,
    share: f32,
}

impl Load {
    /// Loaded enough to ask for more effort (see [`EFFORT_UP`] and [`EFFORT_SURGE`]).
    fn loaded(&self) -> bool {
        (self.strain > EFFORT_UP && self.share > EFFORT_SHARE) || self.strain > EFFORT_SURGE
    }
}

/// One sub-step's share of the frame's input: what every stage takes.
#[derive(Debug, Clone, Copy)]
pub(super) struct SubstepInput {
    /// The sub-step's length, s.
    pub(super) h: f32,
    /// Its index in the frame.
    pub(super) index: u32,
    /// What the pole does.
    pub(super) drive: PoleDrive,
    /// Where a grabbed point is at the sub-step's end.
    pub(super) grab: Option<Grab>,
}

/// Adds each stage's wall-clock time to its slot, or does nothing when timing is off.
pub(super) struct StageClock(Option<Instant>);

/// A stage of a sub-step: every stage takes the same arguments.
type StageFn = fn(&mut Simulation, &SubstepInput, &mut StepReport);

impl StageClock {
    pub(super) fn start(on: bool) -> StageClock {
        StageClock(on.then(Instant::now))
    }

    pub(super) fn lap(&mut self, slot: &mut f64) {
        if let Some(then) = self.0 {
            let now = Instant::now();
            *slot += (now - then).as_secs_f64();
            self.0 = Some(now);
        }
    }
}

impl Simulation {
    /// Advance one frame of length `time_step` (in `substeps` equal sub-steps). With
    /// `effort_follows_load`, a frame that ends loaded past τc (see [`EFFORT_UP`]) below the
    /// top level is taken again from its start at the next level, so that no frame shows
    /// the stretch of a level that could not hold.
    pub fn step(&mut self, input: &FrameInput) -> StepReport {
        self.last_good.positions.clone_from(&self.positions);
        self.last_good.velocities.clone_from(&self.velocities);
        self.last_good.pole = self.pole;
        let start_time = self.time;
        let level = self.effort.level;
        let mut report = self.frame_at(level, input);
        let mut load = self.load();
        let retake = self.params.effort_follows_load && !report.recovered && load.loaded();
        if let Some(up) = retake.then(|| self.level_above(level)).flatten() {
            self.positions.clone_from(&self.last_good.positions);
            self.velocities.clone_from(&self.last_good.velocities);
            self.pole = self.last_good.pole;
            self.time = start_time;
            let first = report;
            report = self.frame_at(up, input);
            // The report counts the work of both tries.
            report.retaken_substeps = first.substeps;
            report.constraint_iterations += first.constraint_iterations;
            report.constraint_sweeps += first.constraint_sweeps;
            report.times.add(&first.times);
            load = self.load();
            // The frame was held at that level: that is where the effort goes on.
            self.effort.level = up;
            self.effort.retaken = true;
        }
        self.frame += 1;
        self.follow_load(load);
        report
    }

    /// The first effort level above `level` that takes more sub-steps, if any: the levels
    /// below a contact floor or at the budget take the same count, and would only repeat a
    /// frame.
    fn level_above(&self, level: usize) -> Option<usize> {
        let (here, top) = self.params.effort_substeps(level);
        (level + 1..=top).find(|&l| self.params.effort_substeps(l).0 > here)
    }

    /// One frame at effort `level`, rolled back if it went non-finite.
    fn frame_at(&mut self, level: usize, input: &FrameInput) -> StepReport {
        let n = self.params.effort_substeps(level).0;
        let h = self.params.time_step / n as f32;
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
        exec.install(|| self.substeps(n, h, input.pole, grab, &mut report));
        self.ws.x.store(&mut self.positions);
        self.ws.v.store(&mut self.velocities);
        // A frame that stopped short blew the cloth up in its last sub-step.
        if report.substeps_completed < n || !self.is_finite() {
            self.roll_back();
            report.recovered = true;
        }
        report.substeps = n;
        report
    }

    /// How loaded the structural springs are as the frame ends.
    fn load(&self) -> Load {
        let tau_c = self.params.tau_c;
        let (strain, share) =
            crate::sim::judge::metrics::strain_stats(&self.grid, &self.positions, tau_c);
        Load {
            strain: strain / tau_c,
            share,
        }
    }

    /// With `effort_follows_load`, the next frame's effort from how this one ended: a level
    /// up while its structural springs are loaded past τc (see [`EFFORT_UP`]), one back
    /// after [`CALM_FRAMES`] frames in a row within [`EFFORT_CALM`] times τc, but never
    /// back into a level that was just found not to hold (see [`FAILED_WITHIN`]).
    fn follow_load(&mut self, load: Load) {
        if !self.params.effort_follows_load {
            self.effort = Default::default();
            return;
        }
        let (_, top) = self.params.effort_substeps(usize::MAX);
        let e = &mut self.effort;
        e.level = e.level.min(top);
        let retaken = std::mem::take(&mut e.retaken);
        let on_trial = e.trial > 0;
        e.trial = e.trial.saturating_sub(1);
        e.floor_frames = e.floor_frames.saturating_sub(1);
        if e.floor_frames == 0 {
            e.floor = 0;
        }
        if retaken && on_trial {
            // The level stepped down to could not hold: the one the frame was retaken at is
            // the floor.
            e.floor = e.level;
            e.floor_frames = FLOOR_FRAMES;
            e.trial = 0;
        }
        if load.loaded() {
            if on_trial {
                e.floor = e.level + 1;
                e.floor_frames = FLOOR_FRAMES;
            }
            e.level = (e.level + 1).min(top);
            e.calm = 0;
        } else if load.strain <= EFFORT_CALM && !retaken {
            e.calm += 1;
            if e.calm >= CALM_FRAMES && e.level > e.floor {
                e.level -= 1;
                e.calm = 0;
                e.trial = FAILED_WITHIN;
            }
        } else {
            e.calm = 0;
        }
    }

    fn is_finite(&self) -> bool {
        lanes::all_within(&self.ws.x, BLOWUP_DISTANCE)
            && lanes::all_finite(&self.ws.v)
            && self.pole.offset.is_finite()
            && self.pole.velocity.is_finite()
    }

    /// Back to the frame's start, at rest.
    fn roll_back(&mut self) {
        std::mem::swap(&mut self.positions, &mut self.last_good.positions);
        self.velocities.iter_mut().for_each(|v| *v = Vec3::ZERO);
        self.pole = Pole {
            offset: self.last_good.pole.offset,
            velocity: Vec3::ZERO,
        };
        self.recoveries += 1;
        log::warn!(
            "simulation went non-finite at frame {}; restored the last good state",
            self.frame + 1
        );
    }

    /// The frame's sub-steps, each with its share of the pole's motion and the grab.
    fn substeps(
        &mut self,
        n: u32,
        h: f32,
        pole: PoleDrive,
        grab: Option<Grab>,
        report: &mut StepReport,
    ) {
        let start_offset = self.pole.offset;
        // A grabbed point heads for its target at most `grab_speed` over the frame.
        let grab = grab.map(|g| {
            let from = self.last_good.positions[g.point as usize];
            let reach = self.params.grab_speed * h * n as f32;
            let pull = g.target - from;
            let length = pull.length();
            let target = if length > reach {
                from + pull * (reach / length)
            } else {
                g.target
            };
            (from, Grab { target, ..g })
        });
        for index in 0..n {
            let fraction = (index + 1) as f32 / n as f32;
            let drive = match pole {
                PoleDrive::Hold => PoleDrive::Follow(start_offset),
                PoleDrive::Follow(target) if target.is_finite() => {
                    PoleDrive::Follow(start_offset.lerp(target, fraction))
                }
                PoleDrive::Follow(_) => PoleDrive::Follow(start_offset),
                PoleDrive::Force(f) if f.is_finite() => PoleDrive::Force(f),
                PoleDrive::Force(_) => PoleDrive::Force(Vec3::ZERO),
            };
            let grab = grab.map(|(from, g)| Grab {
                point: g.point,
                target: from.lerp(g.target, fraction),
            });
            let sub = SubstepInput {
                h,
                index,
                drive,
                grab,
            };
            if !self.substep(&sub, report) {
                // The frame is rolled back: the rest of its work would be spent on garbage.
                // The clock (the wind's gusts) still moves on by the whole frame.
                for _ in index..n {
                    self.time += f64::from(h);
                }
                break;
            }
        }
    }

    /// One sub-step: the stages in their order, each timed when asked. False when, with a
    /// contact stage on, the integrator blew the cloth up (non-finite, or a point past
    /// [`BLOWUP_DISTANCE`]): the stages after it are skipped, since contacts and untangling
    /// on such a cloth cost minutes a frame at 512 x 512, and the frame is rolled back.
    fn substep(&mut self, sub: &SubstepInput, report: &mut StepReport) -> bool {
        self.begin_substep(sub.grab);
        let order = match (self.params.pass_last, self.params.solid_pole) {
            (false, _) => &PAPER_ORDER,
            (true, false) => &PASS_LAST_ORDER,
            (true, true) => &PASS_LAST_SOLID_ORDER,
        };
        let contacts = self.params.self_collision || self.params.solid_pole;
        let mut clock = StageClock::start(self.stage_timing);
        let mut times = StageTimes::default();
        for &stage in order {
            self.run_stage(stage, sub, report);
            clock.lap(times.slot(stage));
            if stage == Integrate && contacts && !self.is_finite() {
                return false;
            }
            if stage == Contacts {
                self.settle_on_pole(sub, report, &mut clock, &mut times);
            }
        }
        self.time += f64::from(sub.h);
        report.times.add(&times);
        report.substeps_completed += 1;
        true
    }

    /// Run one stage: every stage takes the sub-step's input and adds to its report.
    fn run_stage(&mut self, stage: Stage, sub: &SubstepInput, report: &mut StepReport) {
        let run: StageFn = match stage {
            Forces => Simulation::stage_forces,
            Driven => Simulation::stage_driven_forces,
            Integrate => Simulation::stage_integrate,
            Constraints => Simulation::stage_constraints,
            Smoothing => Simulation::stage_smoothing,
            SelfCollision => Simulation::stage_self_collision,
            Untangle => Simulation::stage_untangle,
            Contacts => Simulation::stage_contacts,
            Velocities => Simulation::stage_velocities,
        };
        run(self, sub, report);
    }

    /// The sub-step's start: positions kept for the contacts and velocities, and the held
    /// points' weights (S unless released, and a grabbed point) set to 0.
    fn begin_substep(&mut self, grab: Option<Grab>) {
        let ws = &mut self.ws;
        ws.substep_start.copy_from(&ws.x);
        if self.params.self_collision {
            ws.untangle_start.copy_from(&ws.x);
        }
        ws.weights.clear();
        ws.weights.resize(self.grid.len(), 1.0);
        if !self.released {
            for &s in &self.grid.attached {
                ws.weights[s as usize] = 0.0;
            }
        }
        ws.pole_start = self.pole.offset;
        if let Some(g) = grab {
            ws.weights[g.point as usize] = 0.0;
        }
    }
}

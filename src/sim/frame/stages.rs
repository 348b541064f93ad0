//! The stages of a sub-step, each a method that reads the [`StepContext`] of its part of the
//! workspace and writes its results back: forces, distribution, integration, the pass,
//! smoothing, self-collision, untangling, contacts and velocities.

use super::report::{StageTimes, StepReport};
use super::step::{Stage::*, StageClock, SubstepInput};
use crate::sim::collide::{
    resolve_contacts_gripping, resolve_self_collisions, resolve_solid_contacts, untangle,
    PoleGuard, SelfContact, SolidContact, ZoneLimits, ZoneSprings,
};
use crate::sim::dynamics::constraints::{
    grab_rest, strain_limit_budget, tether, tether_to_grab, within_reach, Budget, RowOrder,
};
use crate::sim::dynamics::distribute::{distribute_force, DrivenForce};
use crate::sim::dynamics::forces;
use crate::sim::dynamics::integrate::{
    explicit_step, kang_step_split, velocity_from_positions, Prescribed,
};
use crate::sim::dynamics::xpbd;
use crate::sim::frame::context::StepContext;
use crate::sim::kernels::lanes::banded_points;
use crate::sim::params::Integrator;
use crate::sim::{PoleDrive, Simulation};
use glam::Vec3;

/// Sweeps of each coarse level a pass takes (with `coarse_levels`): four hold a 20 m/s gale
/// at 256 x 256 within 48 sub-steps (one needed 106), and cost less than a fine sweep.
const COARSE_SWEEPS: u32 = 4;

impl Simulation {
    /// The force on the whole pole that gives S the acceleration `a` once distribution has
    /// shared its excess (inverse dynamics for follow mode and grabs).
    pub(super) fn inverse_dynamics(&self, a: Vec3, driven_mass: f32) -> Vec3 {
        let mu = self.params.mu;
        let magnitude = a.length();
        if self.params.distribution && magnitude > mu {
            let dir = a / magnitude;
            dir * (driven_mass * mu + self.params.mass * (magnitude - mu))
        } else {
            a * driven_mass
        }
    }

    /// Springs, gravity, drag and wind. With `explicit_external` the springs go to `forces`
    /// and the rest to `external`; with `wind_every` above 1 the air's forces are computed
    /// every that many sub-steps and held.
    pub(super) fn stage_forces(&mut self, sub: &SubstepInput, _report: &mut StepReport) {
        let (h, substep) = (sub.h, sub.index);
        let ws = &mut self.ws;
        let ctx = StepContext::new(&self.exec, &self.grid, &self.params, h, &ws.weights);
        let params = ctx.params;
        ws.forces.resize(ctx.grid.len());
        ws.forces.fill_zero();
        if params.integrator != Integrator::Xpbd {
            let scratch = &mut ws.force_scratch;
            forces::add_spring_forces(&ctx, &ws.x, &ws.v, &mut ws.forces, scratch);
        }
        let wind = forces::wind_at(params, self.time as f32);
        if !params.splits_external() {
            let scratch = &mut ws.force_scratch;
            forces::add_external_forces(&ctx, wind, &ws.x, &ws.v, &mut ws.forces, scratch);
            return;
        }
        ws.external.resize(ctx.grid.len());
        let every = params.wind_every.max(1);
        if every > 1 && substep % every != 0 {
            ws.external.copy_from(&ws.held_external);
            return;
        }
        // Held forces act for `every` sub-steps, so the air's cap uses that span.
        let held = ctx.over(h * every as f32);
        ws.external.fill_zero();
        let scratch = &mut ws.force_scratch;
        forces::add_external_forces(&held, wind, &ws.x, &ws.v, &mut ws.external, scratch);
        if every > 1 {
            ws.held_external.copy_from(&ws.external);
        }
    }

    /// The driven forces (pole, grab) and their distribution; in follow mode the pole's
    /// prescribed velocity is kept for the integrator.
    pub(super) fn stage_driven_forces(&mut self, sub: &SubstepInput, report: &mut StepReport) {
        let h = sub.h;
        let m = self.point_mass();
        let attached = &self.grid.attached;
        let s_mass = m * attached.len() as f32;
        let mut pole_velocity = None;
        let pole_force = match sub.drive {
            PoleDrive::Follow(target) => {
                let v_req = (target - self.pole.offset) / h;
                let a_req = (v_req - self.pole.velocity) / h;
                pole_velocity = Some(v_req);
                self.inverse_dynamics(a_req, s_mass)
            }
            PoleDrive::Force(f) => f,
            PoleDrive::Hold => Vec3::ZERO,
        };
        let grab = sub.grab.map(|g| {
            let i = g.point as usize;
            // Driven toward where it may go, not past the cloth's reach.
            let target = self.grab_reach(i, g.target);
            let v_req = (target - self.ws.x.get(i)) / h;
            let a_req = (v_req - self.ws.v.get(i)) / h;
            (g.point, self.inverse_dynamics(a_req, m), v_req)
        });
        let ws = &mut self.ws;
        ws.driven.clear();
        ws.prescribed.clear();
        let per_point = pole_force / attached.len() as f32;
        let held: &[u32] = if self.released { &[] } else { attached };
        for &point in held {
            ws.driven.push(DrivenForce {
                point,
                force: per_point,
            });
            if let Some(velocity) = pole_velocity {
                ws.prescribed.push(Prescribed { point, velocity });
            }
        }
        if let Some((point, force, velocity)) = grab {
            ws.driven.push(DrivenForce { point, force });
            ws.prescribed.push(Prescribed { point, velocity });
        }
        let target = if self.params.splits_external() {
            &mut ws.external
        } else {
            &mut ws.forces
        };
        let (mu, on) = (self.params.mu, self.params.distribution);
        report.distributed_acceleration =
            distribute_force(target, m, &ws.driven, mu, on).acceleration;
        ws.pole_velocity = pole_velocity;
    }

    /// Integrate, then move S rigidly with the pole and a grabbed point to its target.
    pub(super) fn stage_integrate(&mut self, sub: &SubstepInput, _report: &mut StepReport) {
        let h = sub.h;
        let ws = &mut self.ws;
        let ctx = StepContext::new(&self.exec, &self.grid, &self.params, h, &ws.weights);
        let params = ctx.params;
        if params.splits_external() && params.integrator == Integrator::Explicit {
            let e = &ws.external;
            banded_points(
                ctx.exec,
                ctx.grid.nx,
                ctx.grid.ny,
                &mut ws.forces,
                |part, r| forces::add_scaled(part, e.slice(r), 1.0),
            );
        }
        let external = params.splits_external().then_some(&ws.external);
        let (x, v, prescribed) = (&mut ws.x, &mut ws.v, &ws.prescribed);
        match params.integrator {
            Integrator::Kang => {
                kang_step_split(&ctx, &ws.forces, external, prescribed, x, v, &mut ws.kang)
            }
            Integrator::Explicit => explicit_step(&ctx, &ws.forces, prescribed, x, v),
            // XPBD's prediction: the springs act later, as constraints.
            Integrator::Xpbd => explicit_step(&ctx, &ws.external, prescribed, x, v),
        }
        self.move_pole(h, sub.drive);
        if let Some(g) = sub.grab {
            let target = self.grab_reach(g.point as usize, g.target);
            self.ws.x.set(g.point as usize, target);
        }
    }

    /// Where a grab of `point` toward `target` puts it: the target, or with `grab_yields`
    /// the nearest place within the pass's limit of its tethers to the pole (S is where the
    /// pole has just put it), so a grab dragged past the cloth's reach stops where the cloth
    /// is taut.
    fn grab_reach(&self, point: usize, target: Vec3) -> Vec3 {
        let p = &self.params;
        if !(p.grab_yields && p.tethers && p.constraints) || self.released {
            return target;
        }
        let (x, grid) = (&self.ws.x, &self.grid);
        // The point's tethers, in the order of `grid.tethers`, without a scan of them all.
        let anchors = grid
            .tether_passes
            .iter()
            .filter(|pass| pass.rest[point] >= 0.0)
            .map(|pass| {
                let anchor = pass.anchor[point / grid.nx] as usize;
                (x.get(anchor), pass.rest[point])
            });
        within_reach(target, anchors, p.pass_tau())
    }

    /// The pole after the integrator: where follow mode puts it, or carried by S's mean
    /// velocity in force mode; S moves with it as one, exactly (until the cloth is let go).
    pub(super) fn move_pole(&mut self, h: f32, drive: PoleDrive) {
        let ws = &mut self.ws;
        let attached = &self.grid.attached;
        match drive {
            PoleDrive::Follow(target) => {
                self.pole.velocity = ws.pole_velocity.unwrap_or(Vec3::ZERO);
                self.pole.offset = target;
            }
            _ if self.released => self.pole.velocity = Vec3::ZERO,
            _ => {
                let mean = attached.iter().map(|&s| ws.v.get(s as usize)).sum::<Vec3>()
                    / attached.len() as f32;
                self.pole.velocity = mean;
                self.pole.offset += mean * h;
            }
        }
        if self.released {
            return;
        }
        for &s in attached {
            let s = s as usize;
            ws.x.set(s, self.grid.rest_positions[s] + self.pole.offset);
            ws.v.set(s, self.pole.velocity);
        }
    }

    /// XPBD's constraints (with that integrator), then tethers and Provot's pass.
    pub(super) fn stage_constraints(&mut self, sub: &SubstepInput, report: &mut StepReport) {
        let (h, drive) = (sub.h, sub.drive);
        if self.params.integrator == Integrator::Xpbd {
            self.stage_xpbd(h, drive);
        }
        self.provot_pass(h, sub.grab.map(|g| g.point), false, report);
    }

    /// Whether the solid pole's contacts are followed by settling passes.
    pub(super) fn settles_on_pole(&self) -> bool {
        self.params.solid_pole && self.params.constraints && self.params.pole_passes > 0
    }

    /// With the solid pole, Provot's pass and the solid contacts again, `pole_passes`
    /// times: the pole pushes the springs wrapped round it long, the pass takes them back
    /// (pulling them into the pole), and the pole holds again, until the two agree.
    ///
    /// While a point is `grabbed`, the points self-collision pushed this sub-step stay
    /// where it put them in these passes: the pass would drag the cloth round the grab back
    /// through the layer it was just held off, and untangling's zones would grow over the
    /// whole cloth and tear it.
    pub(super) fn settle_on_pole(
        &mut self,
        sub: &SubstepInput,
        report: &mut StepReport,
        clock: &mut StageClock,
        times: &mut StageTimes,
    ) {
        let (h, grabbed) = (sub.h, sub.grab.is_some());
        if !self.settles_on_pole() {
            return;
        }
        let hold_pressed = grabbed && self.params.self_collision;
        if hold_pressed {
            let ws = &mut self.ws;
            ws.stage_weights.clone_from(&ws.weights);
            for (i, w) in ws.stage_weights.iter_mut().enumerate() {
                if ws.x.get(i) != ws.signals.before_collision.get(i) {
                    *w = 0.0;
                }
            }
        }
        for _ in 0..self.params.pole_passes {
            // Nothing pushed, nothing to settle.
            if self.ws.signals.pole_moved == 0 {
                break;
            }
            self.provot_pass(h, sub.grab.map(|g| g.point), hold_pressed, report);
            clock.lap(times.slot(Constraints));
            self.stage_contacts(sub, report);
            clock.lap(times.slot(Contacts));
        }
    }

    /// Tethers and Provot's pass (with `constraints`), with the sub-step's held points, or
    /// with the settling passes' (`pressed`: also the points self-collision pushed); with
    /// `grab_yields`, tethers to the `grabbed` point first.
    pub(super) fn provot_pass(
        &mut self,
        h: f32,
        grabbed: Option<u32>,
        pressed: bool,
        report: &mut StepReport,
    ) {
        let ws = &mut self.ws;
        let weights = if pressed {
            &ws.stage_weights
        } else {
            &ws.weights
        };
        let ctx = StepContext::new(&self.exec, &self.grid, &self.params, h, weights);
        let params = ctx.params;
        if !params.constraints {
            return;
        }
        if self.pre_pass_strain {
            ws.diagnostic.resize(ws.x.len(), Vec3::ZERO);
            ws.x.store(&mut ws.diagnostic);
            let (strain, _) =
                crate::sim::judge::metrics::strain_stats(ctx.grid, &ws.diagnostic, params.tau_c);
            report.pre_pass_strain = report.pre_pass_strain.max(strain);
        }
        if params.tethers && !self.released {
            tether(
                ctx.exec,
                ctx.grid,
                &mut ws.x,
                ctx.weights,
                params.pass_tau(),
            );
        }
        if let (Some(g), true) = (grabbed, params.grab_yields) {
            if ws.grab_rest_of != Some(g) || ws.grab_rest.len() != ctx.grid.len() {
                grab_rest(ctx.grid, g as usize, &mut ws.grab_rest);
                ws.grab_rest_of = Some(g);
            }
            let rest = &ws.grab_rest;
            tether_to_grab(
                ctx.grid,
                &mut ws.x,
                ctx.weights,
                g as usize,
                rest,
                params.pass_tau(),
            );
        }
        if params.coarse_levels {
            let levels = &mut ws.hierarchy;
            levels.limit(
                ctx.exec,
                ctx.grid,
                &mut ws.x,
                ctx.weights,
                params.pass_tau(),
                COARSE_SWEEPS,
            );
        }
        let order = if params.outward {
            RowOrder::Outward
        } else {
            RowOrder::Banded
        };
        let budget = Budget {
            iterations: params.effective_iterations(),
            extra: params.effective_extra_iterations(),
            hold: params.tau_c,
        };
        let tau = params.pass_tau();
        let c = strain_limit_budget(&ctx, &mut ws.x, tau, budget, &mut ws.constraints, order);
        report.constraint_iterations += c.iterations;
        report.constraint_sweeps += c.sweeps;
        report.converged &= c.converged;
    }

    /// XPBD's distance constraints. In force mode the pole's points take part as free points
    /// (so the cloth pulls back on the pole), then move on together by their mean
    /// correction: the pole stays rigid.
    pub(super) fn stage_xpbd(&mut self, h: f32, drive: PoleDrive) {
        let (params, grid, ws) = (&self.params, &self.grid, &mut self.ws);
        // Pushed, the pole's points take part as free points.
        let pushed = matches!(drive, PoleDrive::Force(_)) && !self.released;
        if pushed {
            ws.stage_weights.clone_from(&ws.weights);
            for &s in &grid.attached {
                ws.stage_weights[s as usize] = 1.0;
            }
        }
        let weights = if pushed {
            &ws.stage_weights
        } else {
            &ws.weights
        };
        let d = grid.cell;
        let shear = if params.shear_fraction > 0.0 {
            params.compliance / params.shear_fraction
        } else {
            f32::INFINITY
        };
        let compliance = [params.compliance, shear, params.bend_compliance * d * d];
        let ctx = StepContext::new(&self.exec, grid, params, h, weights);
        let iterations = params.effective_iterations();
        xpbd::xpbd_project(&ctx, &mut ws.x, compliance, iterations, &mut ws.xpbd);
        if !pushed {
            return;
        }
        let attached = &grid.attached;
        let mean = attached
            .iter()
            .map(|&s| ws.x.get(s as usize) - (grid.rest_positions[s as usize] + self.pole.offset))
            .sum::<Vec3>()
            / attached.len() as f32;
        self.pole.offset += mean;
        self.pole.velocity += mean / h;
        for &s in attached {
            let s = s as usize;
            ws.x.set(s, grid.rest_positions[s] + self.pole.offset);
            ws.v.set(s, self.pole.velocity);
        }
    }

    /// Angle smoothing (eq. 7); `ungrabbed` when no point is pulled this sub-step.
    pub(super) fn stage_smoothing(&mut self, sub: &SubstepInput, _report: &mut StepReport) {
        let ungrabbed = sub.grab.is_none();
        if !self.params.smoothing {
            return;
        }
        let ws = &mut self.ws;
        let alpha = self.params.alpha;
        let ctx = StepContext::new(&self.exec, &self.grid, &self.params, sub.h, &ws.weights);
        let (x, scratch) = (&mut ws.x, &mut ws.smooth);
        crate::sim::dynamics::smoothing::smooth_angles(&ctx, x, alpha, scratch);
        // A held point anchors the cloth (the pole takes up any push); a free cloth, let go
        // of the pole and not grabbed, has nothing to take it up.
        let free = self.released && ungrabbed;
        let never = self.params.smoothing_never_speeds && alpha < 1.0;
        let keep = self.params.smoothing_keeps_momentum && alpha < 1.0 && free;
        if keep {
            crate::sim::dynamics::smoothing::hold_centre(&mut ws.x, &ws.smooth, &ws.weights);
        }
        if !(never || keep) {
            return;
        }
        // What smoothing's velocities lose is a shift of the sub-step's start, applied only
        // when the velocities are taken: the contacts in between sweep from the true start.
        ws.signals.start_shift.resize(self.grid.len());
        if !never {
            // The cap writes every point's shift; the mean alone adds to zeros.
            ws.signals.start_shift.fill_zero();
        }
        ws.signals.start_shifted = true;
        let (shift, after, before) = (&mut ws.signals.start_shift, &ws.x, &ws.smooth);
        if never {
            let start = &ws.substep_start;
            crate::sim::dynamics::smoothing::never_speed_up(
                &self.exec, &self.grid, shift, start, after, before,
            );
        }
        if keep {
            crate::sim::dynamics::smoothing::keep_momentum(shift, after, before, &ws.weights);
        }
    }

    /// Self-collision (with `self_collision`).
    pub(super) fn stage_self_collision(&mut self, sub: &SubstepInput, report: &mut StepReport) {
        let grab = sub.grab;
        if !self.params.self_collision {
            return;
        }
        let settles = self.settles_on_pole();
        let ws = &mut self.ws;
        if grab.is_some() && settles {
            ws.signals.before_collision.copy_from(&ws.x);
        }
        let contact = SelfContact {
            thickness: self.params.contact_thickness(),
            friction: self.params.friction,
            yielding: grab.map(|g| g.point),
        };
        let ctx = StepContext::new(&self.exec, &self.grid, &self.params, sub.h, &ws.weights);
        let counts = resolve_self_collisions(
            &ctx,
            &mut ws.x,
            &mut ws.substep_start,
            contact,
            &mut ws.collision,
        );
        report.self_contacts += counts.contacts;
    }

    /// Untangling (with `self_collision`): the points of each new crossing moved as one
    /// impact zone, so the sub-step ends with no crossing its start did not have.
    pub(super) fn stage_untangle(&mut self, sub: &SubstepInput, report: &mut StepReport) {
        let grab = sub.grab;
        self.ws.untangle.clear_zones();
        if !self.params.self_collision {
            return;
        }
        let limits = ZoneLimits {
            ground: self.params.ground_height,
            pole: self.params.solid_pole.then(|| PoleGuard {
                capsule: self.pole_capsule(),
                shift: self.pole.offset - self.ws.pole_start,
            }),
            // The limit is Provot's pass's: XPBD's springs have none.
            springs: (self.params.constraints && self.params.integrator != Integrator::Xpbd)
                .then_some(ZoneSprings {
                    cell: self.grid.cell,
                    stretch: 1.0 + self.params.tau_c,
                }),
            // A grab gives way to the cloth it would drag through itself.
            yielding: grab.map(|g| g.point),
        };
        let ws = &mut self.ws;
        let ctx = StepContext::new(&self.exec, &self.grid, &self.params, sub.h, &ws.weights);
        let counts = untangle(
            &ctx,
            &mut ws.x,
            &ws.untangle_start,
            &limits,
            &ws.collision,
            &mut ws.untangle,
        );
        report.untangle_zoned += counts.zoned;
    }

    /// The ground and the pole: the paper's point contact, or the solid pole's (which
    /// keeps what it moved for the settling passes).
    pub(super) fn stage_contacts(&mut self, _sub: &SubstepInput, _report: &mut StepReport) {
        let capsule = self.pole_capsule();
        let (params, ws) = (&self.params, &mut self.ws);
        if !params.solid_pole {
            let ground = params.ground_height;
            let grip = if params.ground_friction {
                params.friction
            } else {
                0.0
            };
            let (x, x0, w) = (&mut ws.x, &ws.substep_start, &ws.weights);
            resolve_contacts_gripping(x, x0, w, ground, grip, &capsule);
            return;
        }
        let solid = SolidContact {
            ground_friction: params.friction,
            pole_friction: params.pole_friction,
            pole_shift: self.pole.offset - ws.pole_start,
            // An edge longer than three cells (a diagonal at 112 % strain) is a blown-up
            // cloth, which recovery catches.
            edge_reach: params.pole_radius + 3.0 * self.grid.cell,
        };
        ws.signals.pole_moved = resolve_solid_contacts(
            &mut ws.x,
            &ws.substep_start,
            &ws.weights,
            &self.grid.edges,
            params.ground_height,
            &capsule,
            solid,
        );
    }

    /// Velocities consistent with the sub-step's corrected positions.
    pub(super) fn stage_velocities(&mut self, sub: &SubstepInput, _report: &mut StepReport) {
        let (h, grab) = (sub.h, sub.grab);
        let (grid, ws) = (&self.grid, &mut self.ws);
        if std::mem::take(&mut ws.signals.start_shifted) {
            ws.substep_start.add(&ws.signals.start_shift);
        }
        let inv_h = 1.0 / h;
        let (x, x0, w) = (&ws.x, &ws.substep_start, &ws.weights);
        banded_points(&self.exec, grid.nx, grid.ny, &mut ws.v, |part, r| {
            velocity_from_positions(part, x.slice(r.clone()), x0.slice(r.clone()), &w[r], inv_h)
        });
        if let Some(g) = grab {
            // Where the grab put it: its target, or short of it with `grab_yields`.
            let i = g.point as usize;
            ws.v.set(i, (ws.x.get(i) - ws.substep_start.get(i)) * inv_h);
        }
        // A point in an impact zone moves with its zone.
        for &k in ws.untangle.zoned_points() {
            let k = k as usize;
            ws.v.set(k, (ws.x.get(k) - ws.untangle_start.get(k)) * inv_h);
        }
    }
}

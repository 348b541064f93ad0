//! What the solver reads off the parameters (the effective sub-steps and sweeps, the pass's
//! limit, the material, the method, the mesh's sizes), and a parameter set by name.

use super::*;
use crate::sim::dynamics::constraints::LEVELS_ABOVE;

impl Params {
    /// Whether gravity, air, wind and the pole's push are kept apart from the spring forces
    /// and applied explicitly (`explicit_external`, and always in XPBD).
    pub fn splits_external(&self) -> bool {
        self.explicit_external || self.integrator == Integrator::Xpbd
    }

    /// The strain the constraint pass and tethers hold springs to: `τc · (1 − pass_margin)`.
    pub fn pass_tau(&self) -> f32 {
        self.tau_c * (1.0 - self.pass_margin)
    }

    /// Sub-steps this frame really takes: `substeps` times the points across over 50 with
    /// `mesh_scaling` (so each sub-step's stretch and Kang's damping stay the same as cells
    /// shrink) unless the coarse levels are on; with a contact stage on, at least
    /// [`Params::contact_floor`].
    pub fn effective_substeps(&self) -> u32 {
        let own = self.scaled_substeps(self.substeps);
        if self.self_collision || self.solid_pole {
            own.max(self.contact_floor())
        } else {
            own
        }
    }

    /// `contact_substeps` times the points across over 50 with `mesh_scaling`, levels or
    /// not: the contacts hold only while a sub-step moves a point less than about the
    /// contact thickness, which shrinks with the cells.
    pub fn contact_floor(&self) -> u32 {
        if !self.mesh_scaling {
            return self.contact_substeps;
        }
        let across = self.nx.max(self.ny).saturating_sub(1) as f32 / 49.0;
        ((self.contact_substeps as f32 * across).ceil() as u32)
            .clamp(1, range::EFFECTIVE_SUBSTEPS_MAX)
    }

    /// `substeps` times the points across over 50 with `mesh_scaling`, but not past 50 with
    /// `coarse_levels` (the levels hold the whole flag's stretch, which is what made finer
    /// meshes need shorter steps).
    fn scaled_substeps(&self, substeps: u32) -> u32 {
        if !self.mesh_scaling || (self.coarse_levels && self.nx.max(self.ny) > LEVELS_ABOVE) {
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
    /// `method` is accepted too and applies a preset's stages, and `fabric` a fabric's
    /// measured material. On error nothing changes.
    pub fn set(&mut self, name: &str, value: &str) -> Result<(), ParamError> {
        let mut p = self.clone();
        if name == "method" {
            p.apply_method(named("method", value)?);
        } else if name == "fabric" {
            p.apply_fabric(named("fabric", value)?);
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
    /// spans (the default 1 cm is 2.5 cells at 256 x 256 and five at 512 x 512).
    pub fn contact_thickness(&self) -> f32 {
        self.thickness.min(0.5 * self.cell_size())
    }
}

/// `value` read as one of an enum's names, or the error naming `field` and the names allowed.
fn named<T: std::str::FromStr<Err = UnknownVariant>>(
    field: &'static str,
    value: &str,
) -> Result<T, ParamError> {
    value
        .parse()
        .map_err(|e: UnknownVariant| ParamError::BadValue {
            field,
            value: value.into(),
            expected: e.allowed,
        })
}

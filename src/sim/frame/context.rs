//! What the stages of one sub-step share: the mesh, the knobs, the step length, the point
//! mass and the held points, in one value instead of long argument lists.

use crate::sim::kernels::lanes::{Exec, Points};
use crate::sim::mesh::cloth::{stiffness_by_kind, ClothGrid};
use crate::sim::params::Params;

/// The read-only inputs of a sub-step's stages. Cheap to copy; built for each stage from the
/// simulation's parts (tests and benches build their own).
#[derive(Debug, Clone, Copy)]
pub struct StepContext<'a> {
    /// The threads the kernels run on.
    pub exec: &'a Exec,
    /// The mesh: springs, triangles, rows.
    pub grid: &'a ClothGrid,
    /// Every knob.
    pub params: &'a Params,
    /// The sub-step's length, s.
    pub h: f32,
    /// Mass of one point, kg.
    pub point_mass: f32,
    /// Per point: 0 for a held point (S, a grabbed point), 1 for a free one.
    pub weights: &'a [f32],
}

impl<'a> StepContext<'a> {
    /// A context whose point mass shares `params.mass` equally over the grid's points.
    pub fn new(
        exec: &'a Exec,
        grid: &'a ClothGrid,
        params: &'a Params,
        h: f32,
        weights: &'a [f32],
    ) -> StepContext<'a> {
        StepContext {
            exec,
            grid,
            params,
            h,
            point_mass: params.mass / grid.len() as f32,
            weights,
        }
    }

    /// The same context over a step of `h` (held forces act over several sub-steps).
    pub fn over(self, h: f32) -> StepContext<'a> {
        StepContext { h, ..self }
    }

    /// Spring stiffness per kind: structural, shear, bend, N/m.
    pub fn stiffness(&self) -> [f32; 3] {
        stiffness_by_kind(self.params)
    }

    /// Spring damping, N·s/m.
    pub fn damping(&self) -> f32 {
        self.params.damping
    }

    /// Whether point `i` is held (moves only as its holder prescribes).
    pub fn held(&self, i: usize) -> bool {
        self.weights[i] == 0.0
    }
}

/// What a stage hands to a later stage of the same sub-step: every hand-off between stages
/// is named here, so no stage reads another's scratch.
#[derive(Debug, Clone, Default)]
pub(crate) struct Signals {
    /// Smoothing to the velocities: where smoothing's velocities move the sub-step's start,
    /// when `start_shifted`.
    pub start_shift: Points,
    /// Whether `start_shift` holds this sub-step's shift.
    pub start_shifted: bool,
    /// The solid contacts to the settling passes: what the last call moved (points and
    /// edges); the passes stop once it is nothing.
    pub pole_moved: usize,
    /// Self-collision to the settling passes under a grab: the positions before
    /// self-collision, which tell the points it pushed.
    pub before_collision: Points,
}

//! The cloth as a grid of mass points joined by structural, shear and bend springs
//! (Provot 1995), with the triangles and texture coordinates the renderer needs.

use crate::sim::params::{Attachment, Params};
use glam::{Vec2, Vec3};

/// Height of the top of the flag above the pole's foot, in metres.
pub const FLAG_TOP: f32 = 2.4;
/// Length of the pole from its foot to its top, in metres.
pub const POLE_LENGTH: f32 = 2.6;

/// Amplitude of the starting pose's ripple out of the flag's plane, as a fraction of its width.
pub const START_RIPPLE: f32 = 0.03;

/// The kind of a spring; each kind has its own stiffness.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpringKind {
    /// Between grid neighbours along rows and columns.
    Structural,
    /// Along the diagonals of each cell.
    Shear,
    /// Between points two apart along rows and columns; resists folding.
    Bend,
}

/// Springs of one cloth, stored as parallel arrays sorted by kind so each stage loops tightly.
#[derive(Debug, Clone, Default)]
pub struct Springs {
    /// First end point of each spring.
    pub a: Vec<u32>,
    /// Second end point of each spring.
    pub b: Vec<u32>,
    /// Rest length of each spring in metres.
    pub rest: Vec<f32>,
    /// Springs `0..structural_end` are structural.
    pub structural_end: usize,
    /// Springs `structural_end..shear_end` are shear; the rest are bend springs.
    pub shear_end: usize,
}

impl Springs {
    /// Number of springs of all kinds.
    pub fn len(&self) -> usize {
        self.a.len()
    }

    /// True when the cloth has no springs at all.
    pub fn is_empty(&self) -> bool {
        self.a.is_empty()
    }

    /// The kind of spring `s`.
    pub fn kind(&self, s: usize) -> SpringKind {
        if s < self.structural_end {
            SpringKind::Structural
        } else if s < self.shear_end {
            SpringKind::Shear
        } else {
            SpringKind::Bend
        }
    }

    /// Number of springs the deformation constraint acts on (structural and shear).
    pub fn constrained_len(&self) -> usize {
        self.shear_end
    }

    fn push(&mut self, a: usize, b: usize, rest: f32) {
        self.a.push(a as u32);
        self.b.push(b as u32);
        self.rest.push(rest);
    }
}

/// The grid's fixed structure: springs, triangles, UVs, the set S and per-point spring counts.
#[derive(Debug, Clone)]
pub struct ClothGrid {
    /// Points along the width.
    pub nx: usize,
    /// Points along the height.
    pub ny: usize,
    /// Rest distance between neighbours, m.
    pub cell: f32,
    /// All springs.
    pub springs: Springs,
    /// Triangles as index triples, counter-clockwise seen from +z.
    pub triangles: Vec<[u32; 3]>,
    /// Texture coordinates per point: u from hoist (0) to fly (1), v from top (0) to bottom (1).
    pub uvs: Vec<Vec2>,
    /// Rest positions of every point, with the pole at its home position.
    pub rest_positions: Vec<Vec3>,
    /// Indices of the points tied to the pole (the set S).
    pub attached: Vec<u32>,
    /// Per point: number of structural, shear and bend springs meeting there.
    pub spring_counts: Vec<[u8; 3]>,
    /// Long-range attachments: `(point, anchor in S, rest distance)`.
    pub tethers: Vec<(u32, u32, f32)>,
    /// The same tethers as whole-grid passes, one per anchor of a point, so a vector loop can
    /// run each pass over the rows.
    pub tether_passes: Vec<TetherPass>,
    /// Every triangle edge once (`a < b`): what the pole's edge contact and the crossing
    /// counts test.
    pub edges: Vec<[u32; 2]>,
}

/// One tether per point, all to the same anchor within a row: the layout the vectorised
/// tether kernel reads.
#[derive(Debug, Clone, Default)]
pub struct TetherPass {
    /// The anchor (a point of S) of each row's points.
    pub anchor: Vec<u32>,
    /// Each point's rest distance to its anchor, m; negative where the point has no tether.
    pub rest: Vec<f32>,
}

impl ClothGrid {
    /// Index of the point in column `i` (0 at the hoist) and row `j` (0 at the top).
    #[inline]
    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.nx + i
    }

    /// Number of mass points.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// True for a grid with no points (never, for valid parameters).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Build the grid for `params`; the flag hangs in the plane z = 0 from a pole at the origin.
    pub fn new(params: &Params) -> ClothGrid {
        let (nx, ny) = (params.nx, params.ny);
        let cell = params.cell_size();
        let (rest_positions, uvs) = starting_pose(params);
        let springs = grid_springs(nx, ny, cell);
        let spring_counts = springs_per_point(&springs, nx * ny);
        let triangles = grid_triangles(nx, ny);
        let attached: Vec<u32> = match params.attachment {
            Attachment::Corners => vec![0, ((ny - 1) * nx) as u32],
            Attachment::Edge => (0..ny).map(|j| (j * nx) as u32).collect(),
        };
        let (tethers, tether_passes) = tethers_of(params, &attached, &rest_positions);
        let edges = edges_of(&triangles);
        ClothGrid {
            edges,
            tethers,
            tether_passes,
            nx,
            ny,
            cell,
            springs,
            triangles,
            uvs,
            rest_positions,
            attached,
            spring_counts,
        }
    }
}

/// The flag's starting pose, flat out from the pole with a gentle ripple, and its UVs.
fn starting_pose(params: &Params) -> (Vec<Vec3>, Vec<Vec2>) {
    let (nx, ny) = (params.nx, params.ny);
    let cell = params.cell_size();
    let hoist_x = params.pole_radius * 1.5;
    let top = params.ground_height + FLAG_TOP;
    let mut rest_positions = Vec::with_capacity(nx * ny);
    let mut uvs = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            // A gentle ripple out of the plane: a perfectly flat flag in the plane of the
            // pole's axis would fall edge-on onto the pole and never find its way around.
            let (u, v) = (i as f32 / (nx - 1) as f32, j as f32 / (ny - 1) as f32);
            let z = START_RIPPLE
                * params.width
                * (std::f32::consts::PI * u).sin()
                * (std::f32::consts::PI * v).cos();
            rest_positions.push(Vec3::new(
                hoist_x + i as f32 * cell,
                top - j as f32 * cell,
                z,
            ));
            uvs.push(Vec2::new(u, v));
        }
    }
    (rest_positions, uvs)
}

/// Structural springs (rows, then columns), shear, then bend, at their rest lengths.
fn grid_springs(nx: usize, ny: usize, cell: f32) -> Springs {
    let idx = |i: usize, j: usize| j * nx + i;
    let mut springs = Springs::default();
    let diag = cell * std::f32::consts::SQRT_2;
    for j in 0..ny {
        for i in 0..nx - 1 {
            springs.push(idx(i, j), idx(i + 1, j), cell);
        }
    }
    for j in 0..ny - 1 {
        for i in 0..nx {
            springs.push(idx(i, j), idx(i, j + 1), cell);
        }
    }
    springs.structural_end = springs.len();
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            springs.push(idx(i, j), idx(i + 1, j + 1), diag);
            springs.push(idx(i + 1, j), idx(i, j + 1), diag);
        }
    }
    springs.shear_end = springs.len();
    for j in 0..ny {
        for i in 0..nx.saturating_sub(2) {
            springs.push(idx(i, j), idx(i + 2, j), 2.0 * cell);
        }
    }
    for j in 0..ny.saturating_sub(2) {
        for i in 0..nx {
            springs.push(idx(i, j), idx(i, j + 2), 2.0 * cell);
        }
    }
    springs
}

/// Each point's springs of each kind.
fn springs_per_point(springs: &Springs, n: usize) -> Vec<[u8; 3]> {
    let mut spring_counts = vec![[0u8; 3]; n];
    for s in 0..springs.len() {
        let kind = springs.kind(s) as usize;
        spring_counts[springs.a[s] as usize][kind] += 1;
        spring_counts[springs.b[s] as usize][kind] += 1;
    }
    spring_counts
}

/// The two triangles of the cell with top-left point `q` on a grid `nx` wide,
/// counter-clockwise from +z (rows go down, −y, as they grow): the grid's one definition of
/// its triangles, behind the mesh's triangle list (the renderer's) and the contact stages.
pub(crate) fn cell_triangles(nx: usize, q: usize) -> [[usize; 3]; 2] {
    [[q, q + nx, q + 1], [q + 1, q + nx, q + nx + 1]]
}

/// The edges of the cell with top-left point `q`: top, left, diagonal, right, bottom.
pub(crate) fn cell_edges(nx: usize, q: usize) -> [[usize; 2]; 5] {
    [
        [q, q + 1],
        [q, q + nx],
        [q + 1, q + nx],
        [q + 1, q + nx + 1],
        [q + nx, q + nx + 1],
    ]
}

/// Every edge of these triangles once, as point pairs with `a < b` (for the grid: the rows,
/// the columns and each cell's diagonal).
pub fn edges_of(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut edges: Vec<[u32; 2]> = triangles
        .iter()
        .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
        .map(|[a, b]| [a.min(b), a.max(b)])
        .collect();
    edges.sort_unstable();
    edges.dedup();
    edges
}

/// Two triangles per cell, as [`cell_triangles`] gives them.
fn grid_triangles(nx: usize, ny: usize) -> Vec<[u32; 3]> {
    let mut triangles = Vec::with_capacity(2 * (nx - 1) * (ny - 1));
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            for tri in cell_triangles(nx, j * nx + i) {
                triangles.push(tri.map(|k| k as u32));
            }
        }
    }
    triangles
}

/// Every free point's tethers to its anchors in S, and the same tethers in passes that the
/// kernel runs point by point.
fn tethers_of(
    params: &Params,
    attached: &[u32],
    rest_positions: &[Vec3],
) -> (Vec<(u32, u32, f32)>, Vec<TetherPass>) {
    let (nx, ny) = (params.nx, params.ny);
    let is_attached = |p: usize| attached.contains(&(p as u32));
    let mut tethers = Vec::new();
    for p in (0..nx * ny).filter(|&p| !is_attached(p)) {
        let anchors: Vec<u32> = match params.attachment {
            Attachment::Corners => attached.to_vec(),
            Attachment::Edge => vec![(p / nx * nx) as u32],
        };
        for s in anchors {
            let d = rest_positions[p].distance(rest_positions[s as usize]);
            tethers.push((p as u32, s, d));
        }
    }
    // Each point's k-th tether (in the order of `tethers`) goes into pass k.
    let passes = match params.attachment {
        Attachment::Corners => attached.len(),
        Attachment::Edge => 1,
    };
    let mut tether_passes = vec![
        TetherPass {
            anchor: vec![0; ny],
            rest: vec![-1.0; nx * ny],
        };
        passes
    ];
    let mut seen = vec![0usize; nx * ny];
    for &(p, s, d) in &tethers {
        let (p, k) = (p as usize, seen[p as usize]);
        tether_passes[k].anchor[p / nx] = s;
        tether_passes[k].rest[p] = d;
        seen[p] += 1;
    }
    for pass in &mut tether_passes {
        // Rows whose points are all held keep anchor 0; fill them with a real anchor.
        for j in 0..ny {
            if pass.rest[j * nx..(j + 1) * nx].iter().all(|&r| r < 0.0) {
                pass.anchor[j] = attached[0];
            }
        }
    }
    (tethers, tether_passes)
}

/// Per-kind stiffness `[structural, shear, bend]` from the parameters.
pub fn stiffness_by_kind(params: &Params) -> [f32; 3] {
    [
        params.k,
        params.k * params.shear_fraction,
        params.bend_stiffness(),
    ]
}

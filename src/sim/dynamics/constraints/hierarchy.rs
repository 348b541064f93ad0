//! Coarse levels for Provot's pass (hierarchical position-based dynamics, Müller 2008, on
//! the grid): level `l` is every `2^l`-th point across and down (the last row and column
//! always kept), joined to its level neighbours along rows, columns and diagonals by
//! one-sided caps at `(1 + τc)` times their straight rest distance. The levels run coarsest
//! first; each passes its nodes' corrections down to the next finer level by fixed bilinear
//! weights, and the finest coarse level to every point. A stretch spread over the whole
//! flag, which a fine sweep removes only a cell's worth at a time, is taken out in a few
//! coarse sweeps; the fine pass that follows does the local work. Caps that stay slack
//! while the cloth is wrinkled, and held points pinned on every level, keep it from
//! fighting the fine pass. Serial and in a fixed order, so the same on any thread count.

use crate::sim::kernels::lanes::Points;
use crate::sim::mesh::cloth::ClothGrid;
use glam::Vec3;

/// Fewest nodes a level keeps along each side.
const LEAST_NODES: usize = 3;

/// Most points across a grid may have and take no levels: at the `drape` preset's own 50 the
/// fine pass holds τc alone, and levels there cost time and left a flag in still air more
/// restless (kinetic energy after 5 s 0.031 J against 0.004 J).
pub const LEVELS_ABOVE: usize = 50;

/// One coarse level: its nodes' grid columns and rows, and where each node of the level
/// below it lies between this level's nodes.
#[derive(Debug, Clone, Default)]
struct Level {
    /// Grid columns of the nodes, increasing, `0` and `nx − 1` included.
    cols: Vec<usize>,
    /// Grid rows of the nodes.
    rows: Vec<usize>,
    /// Per column of the finer level: the two bracketing columns here and the weight of
    /// the second.
    down_cols: Vec<(usize, usize, f32)>,
    /// The same per row.
    down_rows: Vec<(usize, usize, f32)>,
}

/// The coarse levels of one grid, with the buffers a pass reuses.
#[derive(Debug, Clone, Default)]
pub struct Hierarchy {
    nx: usize,
    ny: usize,
    /// The grid's cell the rest distances were taken with (a new width keeps the points).
    cell: f32,
    /// Finest first.
    levels: Vec<Level>,
    /// Each level's node positions during a pass, and where they started.
    x: Vec<Vec<Vec3>>,
    start: Vec<Vec<Vec3>>,
    /// Each level's nodes' rest positions and weights.
    rest: Vec<Vec<Vec3>>,
    weight: Vec<Vec<f32>>,
    /// Per level and node, the squared cap of its spans right, down, down-right and
    /// down-left, for the stretch `limits_for`.
    limits: Vec<Vec<[f32; 4]>>,
    limits_for: f32,
    /// One level's corrections, and one row of them between two of its rows.
    delta: Vec<Vec3>,
    row: Vec<Vec3>,
}

/// Every `stride`-th of `0..n`, with `n − 1` kept.
fn take_every(n: usize, stride: usize) -> Vec<usize> {
    let mut out: Vec<usize> = (0..n).step_by(stride).collect();
    if *out.last().expect("n > 0") != n - 1 {
        out.push(n - 1);
    }
    out
}

/// For each of `fine` (a superset of `coarse`, both increasing), its bracket in `coarse`.
fn brackets(fine: &[usize], coarse: &[usize]) -> Vec<(usize, usize, f32)> {
    let mut k = 0;
    fine.iter()
        .map(|&f| {
            while k + 2 < coarse.len() && coarse[k + 1] < f {
                k += 1;
            }
            let (a, b) = (coarse[k], coarse[k + 1]);
            let t = (f.saturating_sub(a)) as f32 / (b - a) as f32;
            (k, k + 1, t.clamp(0.0, 1.0))
        })
        .collect()
}

impl Hierarchy {
    /// The levels of `grid` (none up to [`LEVELS_ABOVE`] points across).
    fn build(grid: &ClothGrid) -> Hierarchy {
        let (nx, ny) = (grid.nx, grid.ny);
        let mut levels: Vec<Level> = Vec::new();
        let mut stride = 2;
        while nx.max(ny) > LEVELS_ABOVE
            && nx.div_ceil(stride) >= LEAST_NODES
            && ny.div_ceil(stride) >= LEAST_NODES
        {
            levels.push(Level {
                cols: take_every(nx, stride),
                rows: take_every(ny, stride),
                ..Level::default()
            });
            stride *= 2;
        }
        // Each level's brackets for the nodes of the level below it (the grid for the first).
        for l in 0..levels.len() {
            let (fine_cols, fine_rows) = if l == 0 {
                ((0..nx).collect::<Vec<_>>(), (0..ny).collect::<Vec<_>>())
            } else {
                (levels[l - 1].cols.clone(), levels[l - 1].rows.clone())
            };
            levels[l].down_cols = brackets(&fine_cols, &levels[l].cols);
            levels[l].down_rows = brackets(&fine_rows, &levels[l].rows);
        }
        let rest = levels
            .iter()
            .map(|lv| {
                let mut r = Vec::with_capacity(lv.cols.len() * lv.rows.len());
                // Flat: the starting pose's ripple is not the cloth's rest shape.
                for &j in &lv.rows {
                    for &i in &lv.cols {
                        r.push(Vec3::new(i as f32, j as f32, 0.0) * grid.cell);
                    }
                }
                r
            })
            .collect();
        Hierarchy {
            nx,
            ny,
            cell: grid.cell,
            x: vec![Vec::new(); levels.len()],
            start: vec![Vec::new(); levels.len()],
            weight: vec![Vec::new(); levels.len()],
            levels,
            rest,
            ..Hierarchy::default()
        }
    }

    /// The squared caps of every span for `stretch`.
    fn set_limits(&mut self, stretch: f32) {
        self.limits_for = stretch;
        self.limits = self
            .levels
            .iter()
            .zip(&self.rest)
            .map(|(lv, rest)| {
                let (nc, nr) = (lv.cols.len(), lv.rows.len());
                let cap = |a: usize, b: usize| (stretch * rest[a].distance(rest[b])).powi(2);
                let mut out = vec![[-1.0; 4]; nc * nr];
                for j in 0..nr {
                    for i in 0..nc {
                        let k = j * nc + i;
                        let o = &mut out[k];
                        if i + 1 < nc {
                            o[0] = cap(k, k + 1);
                        }
                        if j + 1 < nr {
                            o[1] = cap(k, k + nc);
                            if i + 1 < nc {
                                o[2] = cap(k, k + nc + 1);
                            }
                            if i > 0 {
                                o[3] = cap(k, k + nc - 1);
                            }
                        }
                    }
                }
                out
            })
            .collect();
    }

    /// Shorten the coarse spans of `x` past `(1 + tau_c)` times their rest distance,
    /// `sweeps` times a level, coarsest first, and carry the corrections down to every point
    /// with weight 1 (`weights` 0 holds a point). Returns the spans shortened.
    pub fn limit(
        &mut self,
        grid: &ClothGrid,
        x: &mut Points,
        weights: &[f32],
        tau_c: f32,
        sweeps: u32,
    ) -> usize {
        if self.nx != grid.nx || self.ny != grid.ny || self.cell != grid.cell {
            *self = Hierarchy::build(grid);
        }
        if self.levels.is_empty() {
            return 0;
        }
        let stretch = 1.0 + tau_c;
        if self.limits_for != stretch || self.limits.len() != self.levels.len() {
            self.set_limits(stretch);
        }
        let mut shortened = 0;
        for l in 0..self.levels.len() {
            let lv = &self.levels[l];
            let (xs, ss, ws) = (&mut self.x[l], &mut self.start[l], &mut self.weight[l]);
            xs.clear();
            ws.clear();
            for &j in &lv.rows {
                for &i in &lv.cols {
                    let k = grid.index(i, j);
                    xs.push(x.get(k));
                    ws.push(weights[k]);
                }
            }
            ss.clone_from(xs);
        }
        self.pin_around_held(weights);
        // Whether any correction has reached the current level.
        let mut moved = false;
        for l in (0..self.levels.len()).rev() {
            for _ in 0..sweeps {
                let n = sweep(
                    &self.levels[l],
                    &mut self.x[l],
                    &self.limits[l],
                    &self.weight[l],
                );
                shortened += n;
                moved |= n > 0;
            }
            if !moved {
                continue;
            }
            // The corrections, carried to the level below (or to the grid), a row at a time.
            let lv = &self.levels[l];
            let w = lv.cols.len();
            let delta = &mut self.delta;
            delta.clear();
            delta.extend(self.x[l].iter().zip(&self.start[l]).map(|(a, b)| *a - *b));
            let (delta, row) = (&*delta, &mut self.row);
            let mut rows_down = |add: &mut dyn FnMut(usize, &[Vec3])| {
                for (j, &(c, e, t)) in lv.down_rows.iter().enumerate() {
                    let (top, bottom) = (&delta[c * w..(c + 1) * w], &delta[e * w..(e + 1) * w]);
                    if top.iter().chain(bottom).all(|d| *d == Vec3::ZERO) {
                        continue;
                    }
                    row.clear();
                    row.extend(top.iter().zip(bottom).map(|(a, b)| a.lerp(*b, t)));
                    add(j, row);
                }
            };
            if l == 0 {
                let nx = self.nx;
                rows_down(&mut |j, row| {
                    let r = j * nx..(j + 1) * nx;
                    let (px, py, pz) = (
                        &mut x.x[r.clone()],
                        &mut x.y[r.clone()],
                        &mut x.z[r.clone()],
                    );
                    for (i, &(a, b, t)) in lv.down_cols.iter().enumerate() {
                        if weights[j * nx + i] != 0.0 {
                            let d = row[a].lerp(row[b], t);
                            px[i] += d.x;
                            py[i] += d.y;
                            pz[i] += d.z;
                        }
                    }
                });
            } else {
                let below = &mut self.x[l - 1];
                let bw = &self.weight[l - 1];
                let fine_w = self.levels[l - 1].cols.len();
                rows_down(&mut |j, row| {
                    for (i, &(a, b, t)) in lv.down_cols.iter().enumerate() {
                        let k = j * fine_w + i;
                        if bw[k] != 0.0 {
                            below[k] += row[a].lerp(row[b], t);
                        }
                    }
                });
            }
        }
        shortened
    }
}

impl Hierarchy {
    /// A node is held on its level when a held point lies in a cell next to it: its
    /// correction would otherwise be spread over the held point's neighbours while the point
    /// itself stays, tearing them from it (a grab between nodes).
    fn pin_around_held(&mut self, weights: &[f32]) {
        let nx = self.nx;
        for (k, _) in weights.iter().enumerate().filter(|(_, &w)| w == 0.0) {
            let (i, j) = (k % nx, k / nx);
            for (lv, w) in self.levels.iter().zip(&mut self.weight) {
                let cols = bracket(&lv.cols, i);
                let rows = bracket(&lv.rows, j);
                let nc = lv.cols.len();
                for r in rows {
                    for c in cols.clone() {
                        w[r * nc + c] = 0.0;
                    }
                }
            }
        }
    }
}

/// The nodes of `nodes` (increasing) next to grid line `i`: itself if a node, else the two
/// around it.
fn bracket(nodes: &[usize], i: usize) -> std::ops::RangeInclusive<usize> {
    match nodes.binary_search(&i) {
        Ok(k) => k..=k,
        Err(k) => k - 1..=k,
    }
}

/// One Gauss–Seidel sweep over a level's spans, row by row: each node to its right, lower,
/// lower-right and lower-left neighbours, each span shortened to its cap in `limits`.
fn sweep(lv: &Level, x: &mut [Vec3], limits: &[[f32; 4]], w: &[f32]) -> usize {
    let nc = lv.cols.len();
    let mut shortened = 0;
    let offsets = [1, nc, nc + 1, nc.wrapping_sub(1)];
    for (k, caps) in limits.iter().enumerate() {
        for (&cap2, &off) in caps.iter().zip(&offsets) {
            if cap2 < 0.0 {
                continue;
            }
            let b = k.wrapping_add(off);
            let d = x[b] - x[k];
            let len2 = d.length_squared();
            if len2 <= cap2 {
                continue;
            }
            let (wa, wb) = (w[k], w[b]);
            let total = wa + wb;
            if total == 0.0 {
                continue;
            }
            let len = len2.sqrt();
            let c = d * ((len - cap2.sqrt()) / (len * total));
            x[k] += c * wa;
            x[b] -= c * wb;
            shortened += 1;
        }
    }
    shortened
}

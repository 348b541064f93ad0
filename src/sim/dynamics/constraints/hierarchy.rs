//! Coarse levels for Provot's pass (hierarchical position-based dynamics, Müller 2008, on
//! the grid): level `l` is every `2^l`-th point across and down (the last row and column
//! always kept), joined to its level neighbours along rows, columns and diagonals by
//! one-sided caps at `(1 + τc)` times their straight rest distance. The levels run coarsest
//! first; each passes its nodes' corrections down to the next finer level by fixed bilinear
//! weights, and the finest coarse level to every point. A stretch spread over the whole
//! flag, which a fine sweep removes only a cell's worth at a time, is taken out in a few
//! coarse sweeps; the fine pass that follows does the local work. Caps that stay slack
//! while the cloth is wrinkled, and held points pinned on every level, keep it from
//! fighting the fine pass. The sweeps run in a fixed order on one thread and the corrections
//! reach the grid in bands of rows, each point's its own, so the same on any thread count.

use super::kernels::shorten_spans;
use crate::sim::kernels::lanes::{banded_points, Exec, Points};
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
    x: Vec<Points>,
    start: Vec<Points>,
    /// Each level's nodes' rest positions and weights.
    rest: Vec<Vec<Vec3>>,
    weight: Vec<Vec<f32>>,
    /// Per level, family (right, down, down-right, down-left) and node, the cap of the span
    /// from the node for the stretch `caps_for` (infinite where there is none).
    caps: Vec<[Vec<f32>; 4]>,
    caps_for: f32,
    /// One row's nodes at even and odd places, with their weights and caps.
    rows: RowHalves,
    /// One level's corrections, and one row of them between two of its rows.
    delta: Vec<Vec3>,
    row: Vec<Vec3>,
}

/// A level's row split into its nodes at even and at odd places, so that the spans right
/// of one colour lie in two contiguous windows.
#[derive(Debug, Clone, Default)]
struct RowHalves {
    even: Points,
    odd: Points,
    w_even: Vec<f32>,
    w_odd: Vec<f32>,
    cap_even: Vec<f32>,
    cap_odd: Vec<f32>,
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
            x: vec![Points::default(); levels.len()],
            start: vec![Points::default(); levels.len()],
            weight: vec![Vec::new(); levels.len()],
            levels,
            rest,
            ..Hierarchy::default()
        }
    }

    /// The caps of every span for `stretch`.
    fn set_caps(&mut self, stretch: f32) {
        self.caps_for = stretch;
        self.caps = self
            .levels
            .iter()
            .zip(&self.rest)
            .map(|(lv, rest)| {
                let (nc, nr) = (lv.cols.len(), lv.rows.len());
                let cap = |a: usize, b: usize| stretch * rest[a].distance(rest[b]);
                let mut out: [Vec<f32>; 4] = Default::default();
                for (family, o) in out.iter_mut().enumerate() {
                    o.resize(nc * nr, f32::INFINITY);
                    for j in 0..nr {
                        for i in 0..nc {
                            let k = j * nc + i;
                            let to = match family {
                                0 if i + 1 < nc => Some(k + 1),
                                1 if j + 1 < nr => Some(k + nc),
                                2 if i + 1 < nc && j + 1 < nr => Some(k + nc + 1),
                                3 if i > 0 && j + 1 < nr => Some(k + nc - 1),
                                _ => None,
                            };
                            if let Some(b) = to {
                                o[k] = cap(k, b);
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
        exec: &Exec,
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
        if self.caps_for != stretch || self.caps.len() != self.levels.len() {
            self.set_caps(stretch);
        }
        let mut shortened = 0;
        for l in 0..self.levels.len() {
            let lv = &self.levels[l];
            let (xs, ss, ws) = (&mut self.x[l], &mut self.start[l], &mut self.weight[l]);
            xs.resize(lv.cols.len() * lv.rows.len());
            ws.clear();
            let mut k = 0;
            for &j in &lv.rows {
                for &i in &lv.cols {
                    let g = grid.index(i, j);
                    xs.set(k, x.get(g));
                    ws.push(weights[g]);
                    k += 1;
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
                    &self.caps[l],
                    &self.weight[l],
                    &mut self.rows,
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
            let (xs, ss, delta) = (&self.x[l], &self.start[l], &mut self.delta);
            delta.clear();
            delta.extend((0..xs.len()).map(|k| xs.get(k) - ss.get(k)));
            let delta = &*delta;
            // Row `j` of the finer level, between two of this level's rows, or None if
            // neither moved.
            let between = |j: usize, row: &mut Vec<Vec3>| {
                let (c, e, t) = lv.down_rows[j];
                let (top, bottom) = (&delta[c * w..(c + 1) * w], &delta[e * w..(e + 1) * w]);
                if top.iter().chain(bottom).all(|d| *d == Vec3::ZERO) {
                    return false;
                }
                row.clear();
                row.extend(top.iter().zip(bottom).map(|(a, b)| a.lerp(*b, t)));
                true
            };
            if l == 0 {
                // Every point's correction is its own, so bands of rows share the work.
                let nx = self.nx;
                banded_points(exec, nx, self.ny, x, |part, range| {
                    let mut row = Vec::with_capacity(w);
                    for j in range.start / nx..range.end / nx {
                        if !between(j, &mut row) {
                            continue;
                        }
                        let r = j * nx - range.start..(j + 1) * nx - range.start;
                        let (px, py, pz) = (
                            &mut part.x[r.clone()],
                            &mut part.y[r.clone()],
                            &mut part.z[r],
                        );
                        for (i, &(a, b, t)) in lv.down_cols.iter().enumerate() {
                            if weights[j * nx + i] != 0.0 {
                                let d = row[a].lerp(row[b], t);
                                px[i] += d.x;
                                py[i] += d.y;
                                pz[i] += d.z;
                            }
                        }
                    }
                });
            } else {
                let (below, bw, row) = (&mut self.x[l - 1], &self.weight[l - 1], &mut self.row);
                let fine_w = self.levels[l - 1].cols.len();
                for j in 0..lv.down_rows.len() {
                    if !between(j, row) {
                        continue;
                    }
                    for (i, &(a, b, t)) in lv.down_cols.iter().enumerate() {
                        let k = j * fine_w + i;
                        if bw[k] != 0.0 {
                            let d = row[a].lerp(row[b], t);
                            below.x[k] += d.x;
                            below.y[k] += d.y;
                            below.z[k] += d.z;
                        }
                    }
                }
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

/// One sweep over a level's spans in eight colours: its spans right, down, down-right and
/// down-left, each family in two halves (by column for the spans right, by row for the
/// rest) whose spans share no node, so that a colour's spans along a row are shortened as
/// one vector. Each span is shortened to its cap in `caps`.
fn sweep(lv: &Level, x: &mut Points, caps: &[Vec<f32>; 4], w: &[f32], h: &mut RowHalves) -> usize {
    let (nc, nr) = (lv.cols.len(), lv.rows.len());
    let mut shortened = 0;
    // Right: the spans from even places, then from odd ones (rows share no span).
    let (m_even, m_odd) = (nc / 2, (nc - 1) / 2);
    for j in 0..nr {
        let r = j * nc..(j + 1) * nc;
        h.split(x, &w[r.clone()], &caps[0][r.clone()], r.start);
        let (wo, we) = (&h.w_odd[..], &h.w_even[..]);
        shortened += shorten_spans(
            h.even.slice_mut(0..m_even),
            h.odd.slice_mut(0..m_even),
            &we[..m_even],
            &wo[..m_even],
            &h.cap_even[..m_even],
        );
        shortened += shorten_spans(
            h.odd.slice_mut(0..m_odd),
            h.even.slice_mut(1..m_odd + 1),
            &wo[..m_odd],
            &we[1..m_odd + 1],
            &h.cap_odd[..m_odd],
        );
        h.join(x, r.start);
    }
    // Down, down-right and down-left: the row pairs from even rows, then from odd ones; each
    // span from place `i + from` of its upper row to place `i + to` of the lower.
    for (family, from, to) in [(1, 0, 0), (2, 0, 1), (3, 1, 0)] {
        let m = nc - (from | to);
        for parity in 0..2 {
            for j in (parity..nr - 1).step_by(2) {
                let (upper, lower) = x.all_mut().split_at((j + 1) * nc);
                let (a, b) = (j * nc + from, (j + 1) * nc + to);
                shortened += shorten_spans(
                    upper.into_sub(a..a + m),
                    lower.into_sub(to..to + m),
                    &w[a..a + m],
                    &w[b..b + m],
                    &caps[family][a..a + m],
                );
            }
        }
    }
    shortened as usize
}

impl RowHalves {
    /// The row of `x` from `first` (`w.len()` nodes) split into its halves.
    fn split(&mut self, x: &Points, w: &[f32], cap: &[f32], first: usize) {
        let n = w.len();
        let (ne, no) = (n.div_ceil(2), n / 2);
        for (half, len, parity) in [(&mut self.even, ne, 0), (&mut self.odd, no, 1)] {
            half.resize(len);
            for t in 0..len {
                half.set(t, x.get(first + 2 * t + parity));
            }
        }
        fn halves(v: &[f32], parity: usize) -> impl Iterator<Item = f32> + '_ {
            v.iter().skip(parity).step_by(2).copied()
        }
        self.w_even.clear();
        self.w_even.extend(halves(w, 0));
        self.w_odd.clear();
        self.w_odd.extend(halves(w, 1));
        self.cap_even.clear();
        self.cap_even.extend(halves(cap, 0));
        self.cap_odd.clear();
        self.cap_odd.extend(halves(cap, 1));
    }

    /// The halves written back into the row of `x` from `first`.
    fn join(&self, x: &mut Points, first: usize) {
        for (half, parity) in [(&self.even, 0), (&self.odd, 1)] {
            for t in 0..half.len() {
                x.set(first + 2 * t + parity, half.get(t));
            }
        }
    }
}

//! The grid's spring families as constant index offsets, so the kernels reach a point's
//! springs without index lists, and their counts.

use crate::sim::mesh::cloth::SpringKind;
use std::ops::Range;

/// One family of springs on the regular grid: each joins point `(i, j)` to `(i + di, j + dj)`.
/// Springs are keyed by their first end `a`; the second end is `a + offset`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Family {
    /// Column step from the first end to the second.
    pub di: isize,
    /// Row step from the first end to the second.
    pub dj: usize,
    /// Which stiffness the family uses.
    pub kind: SpringKind,
}

/// Structural springs along rows, (i, j)–(i + 1, j).
pub const HORIZONTAL: Family = Family {
    di: 1,
    dj: 0,
    kind: SpringKind::Structural,
};
/// Structural springs along columns, (i, j)–(i, j + 1).
pub const VERTICAL: Family = Family {
    di: 0,
    dj: 1,
    kind: SpringKind::Structural,
};
/// Shear springs on the falling diagonal, (i, j)–(i + 1, j + 1).
pub const DIAGONAL: Family = Family {
    di: 1,
    dj: 1,
    kind: SpringKind::Shear,
};
/// Shear springs on the rising diagonal, (i + 1, j)–(i, j + 1).
pub const ANTI_DIAGONAL: Family = Family {
    di: -1,
    dj: 1,
    kind: SpringKind::Shear,
};
/// Bend springs along rows, (i, j)–(i + 2, j).
pub const BEND_HORIZONTAL: Family = Family {
    di: 2,
    dj: 0,
    kind: SpringKind::Bend,
};
/// Bend springs along columns, (i, j)–(i, j + 2).
pub const BEND_VERTICAL: Family = Family {
    di: 0,
    dj: 2,
    kind: SpringKind::Bend,
};

impl Family {
    /// The index step from a spring's first end to its second on a grid `nx` wide.
    #[inline]
    pub fn offset(self, nx: usize) -> usize {
        ((self.dj * nx) as isize + self.di) as usize
    }

    /// Columns of the first ends.
    #[inline]
    pub fn columns(self, nx: usize) -> Range<usize> {
        let lo = (-self.di).max(0) as usize;
        let hi = nx.saturating_sub(self.di.max(0) as usize);
        lo..hi.max(lo)
    }

    /// Rows of the first ends.
    #[inline]
    pub fn rows(self, ny: usize) -> Range<usize> {
        0..ny.saturating_sub(self.dj)
    }

    /// Rest length on a grid of square cells `cell` wide.
    pub fn rest(self, cell: f32) -> f32 {
        let (di, dj) = (self.di.unsigned_abs() as f32, self.dj as f32);
        if di != 0.0 && dj != 0.0 {
            cell * std::f32::consts::SQRT_2
        } else {
            cell * (di + dj)
        }
    }

    /// Number of springs in this family on an `nx × ny` grid.
    pub fn count(self, nx: usize, ny: usize) -> usize {
        self.columns(nx).len() * self.rows(ny).len()
    }
}

/// Every spring family, in the order the reference's spring list stores them.
pub const FAMILIES: [Family; 6] = [
    HORIZONTAL,
    VERTICAL,
    DIAGONAL,
    ANTI_DIAGONAL,
    BEND_HORIZONTAL,
    BEND_VERTICAL,
];

/// The order in which each point receives its springs' contributions, the same as the
/// reference's spring list (rows, columns, shear by cell, bend rows, bend columns), so sums
/// agree bit for bit. `true` marks the second end of the family's springs.
pub const SPRING_ORDER: [(Family, bool); 12] = [
    (HORIZONTAL, true),
    (HORIZONTAL, false),
    (VERTICAL, true),
    (VERTICAL, false),
    (DIAGONAL, true),
    (ANTI_DIAGONAL, true),
    (ANTI_DIAGONAL, false),
    (DIAGONAL, false),
    (BEND_HORIZONTAL, true),
    (BEND_HORIZONTAL, false),
    (BEND_VERTICAL, true),
    (BEND_VERTICAL, false),
];

/// Springs of all kinds on an `nx × ny` grid.
pub fn spring_count(nx: usize, ny: usize) -> usize {
    FAMILIES.iter().map(|f| f.count(nx, ny)).sum()
}

/// Structural and shear springs (those the constraint pass visits) on an `nx × ny` grid.
pub fn constrained_count(nx: usize, ny: usize) -> usize {
    FAMILIES[..4].iter().map(|f| f.count(nx, ny)).sum()
}

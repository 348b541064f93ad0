//! Tests of untangling.

use super::*;

#[test]
fn crossing_test_sees_a_segment_through_a_triangle_and_not_beside_it() {
    let tri = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let through = (Vec3::new(0.2, 0.2, -1.0), Vec3::new(0.2, 0.2, 1.0));
    let beside = (Vec3::new(0.8, 0.8, -1.0), Vec3::new(0.8, 0.8, 1.0));
    let above = (Vec3::new(0.2, 0.2, 0.5), Vec3::new(0.2, 0.2, 1.0));
    assert!(crosses(through.0, through.1, tri));
    assert!(crosses(through.1, through.0, tri));
    assert!(!crosses(beside.0, beside.1, tri));
    assert!(!crosses(above.0, above.1, tri));
}

/// Whether cells `a` and `b` of a 4 x 4 grid laid at `at` count as gently curved.
fn gentle(at: &[Vec3], a: (usize, usize), b: (usize, usize)) -> bool {
    let mut x = Points::zeros(at.len());
    x.load(at);
    let cells = 9;
    let (mut normals, mut seen) = (vec![[Vec3::ZERO; 2]; cells], vec![0; cells]);
    gently_curved(4, &x, (a, b), 1, &mut normals, &mut seen)
}

#[test]
fn only_neighbouring_cells_whose_block_turns_little_are_spared() {
    let flat: Vec<Vec3> = (0..16)
        .map(|k| Vec3::new((k % 4) as f32, -((k / 4) as f32), 0.0) * 0.1)
        .collect();
    // Flat: cells sharing a side or a corner are spared, cells further apart are not.
    assert!(gentle(&flat, (0, 0), (1, 0)));
    assert!(gentle(&flat, (0, 0), (1, 1)));
    assert!(gentle(&flat, (1, 0), (0, 1)));
    assert!(!gentle(&flat, (0, 0), (2, 0)));
    assert!(!gentle(&flat, (0, 0), (2, 2)));
    // Folded back over itself between columns 1 and 2: the cells across the fold are
    // tested, the cells on one side still spared.
    let mut folded = flat.clone();
    for k in [2, 3, 6, 7, 10, 11, 14, 15] {
        let p = flat[k];
        folded[k] = Vec3::new(0.2 - (p.x - 0.2), p.y, 0.01 * (p.x - 0.1));
    }
    assert!(!gentle(&folded, (1, 0), (2, 0)));
    assert!(gentle(&folded, (0, 0), (1, 0)));
    assert!(gentle(&folded, (0, 0), (0, 1)));
    // A corner pair counts the two cells round their corner: one of them turned over
    // (its corner (2, 0) pulled across to the far side of (1, 1)-(2, 1)) is tested,
    // though the pair itself lies flat.
    let mut pleat = flat.clone();
    pleat[2] = Vec3::new(0.15, -0.15, 0.0);
    assert!(!gentle(&pleat, (0, 0), (1, 1)));
    assert!(gentle(&pleat, (0, 1), (1, 1)));
}

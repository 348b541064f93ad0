//! Tests of the self-collision stage's parts.

use super::*;
use crate::sim::kernels::lanes::Exec;
use crate::sim::mesh::cloth::ClothGrid;
use crate::sim::Params;

/// The broad phase's two ways (sweep and hash) on one cloth.
fn both_ways(nx: usize, ny: usize, at: impl Fn(usize, usize) -> Vec3) -> [Vec<[u32; 2]>; 2] {
    let positions: Vec<Vec3> = (0..nx * ny).map(|p| at(p % nx, p / nx)).collect();
    let mut x = Points::default();
    x.load(&positions);
    let mut scratch = CollisionScratch {
        patches: patches_of(nx, ny),
        ..CollisionScratch::default()
    };
    refit(
        (nx, ny),
        (&x, &x),
        (0.01, 0.0),
        &mut scratch.patches,
        &mut scratch.refit,
    );
    swept_pairs(&mut scratch);
    let swept = scratch.pairs.clone();
    hashed_pairs(&mut scratch);
    [swept, scratch.pairs.clone()]
}

#[test]
fn a_kept_broad_phase_holds_every_pair_while_points_stay_within_its_margin() {
    let (nx, ny, cell, t) = (50, 50, 0.02, 0.01);
    let crumpled = |i: usize, j: usize| {
        let (u, v) = (i as f32 * cell, j as f32 * cell);
        Vec3::new(
            u + 0.03 * (v * 23.0).sin(),
            v + 0.03 * (u * 19.0).cos(),
            0.05 * (u * 31.0).sin() * (v * 17.0).cos(),
        )
    };
    let at: Vec<Vec3> = (0..nx * ny).map(|p| crumpled(p % nx, p / nx)).collect();
    let mut x = Points::default();
    x.load(&at);
    for margin in [REUSE_MARGIN * t, WIDE_REUSE_MARGIN * t] {
        let mut kept = CollisionScratch::default();
        patch_pairs((nx, ny), (&x, &x), (t, margin), &mut kept);
        kept.seen.copy_from(&x);
        kept.seen_grid = (nx, ny);
        let kept_pairs = kept.pairs.clone();
        // Each point moved in its own direction, by 0.99 of the margin at the end and by
        // a little less at the start: a cloth that has crept the most a kept broad phase allows.
        let moved = |reach: f32, seed: f32| {
            let shifted: Vec<Vec3> = at
                .iter()
                .enumerate()
                .map(|(k, &p)| {
                    let a = k as f32 * seed;
                    let dir = Vec3::new(a.sin(), (a * 1.7).cos(), (a * 2.3).sin()).normalize();
                    p + dir * reach
                })
                .collect();
            let mut out = Points::default();
            out.load(&shifted);
            out
        };
        let (now, then) = (moved(0.99 * margin, 0.37), moved(0.8 * margin, 0.91));
        assert!(kept.covers((nx, ny), &[&now, &then]));
        let mut fresh = CollisionScratch::default();
        patch_pairs((nx, ny), (&now, &then), (t, 0.0), &mut fresh);
        assert!(fresh.pairs.len() > 20, "only {} pairs", fresh.pairs.len());
        let missed: Vec<_> = fresh
            .pairs
            .iter()
            .filter(|p| kept_pairs.binary_search(p).is_err())
            .collect();
        assert!(missed.is_empty(), "the kept pairs miss {missed:?}");
        // Past the margin the broad phase is made again.
        let far = moved(1.01 * margin, 0.37);
        assert!(!kept.covers((nx, ny), &[&far, &then]));
        assert!(!kept.covers((nx, ny + 1), &[&now, &then]));
    }
}

/// A `nx` x `ny` sheet of cells `cell` wide: gently waved, folded across its middle row onto
/// itself 6 mm apart, and waved hard.
fn flat_folded_waved(nx: usize, ny: usize, cell: f32) -> [Vec<Vec3>; 3] {
    let wave = |amplitude: f32, k: f32| -> Vec<Vec3> {
        (0..nx * ny)
            .map(|p| {
                let (u, v) = ((p % nx) as f32 * cell, (p / nx) as f32 * cell);
                Vec3::new(u, v, amplitude * (u * k).sin())
            })
            .collect()
    };
    let folded = (0..nx * ny)
        .map(|p| {
            let (i, j) = (p % nx, p / nx);
            let u = i as f32 * cell;
            match j.checked_sub(ny / 2) {
                None => Vec3::new(u, j as f32 * cell, 0.0),
                Some(k) => Vec3::new(u, (ny / 2 - 1 - k) as f32 * cell, 0.006),
            }
        })
        .collect();
    [wave(0.01, 4.0), folded, wave(0.03, 20.0)]
}

#[test]
fn a_broad_phase_keeps_the_wide_margin_only_while_it_meets_nothing() {
    let (nx, ny, cell, t) = (20, 20, 0.02, 0.01);
    let (usual, wide) = (REUSE_MARGIN * t, WIDE_REUSE_MARGIN * t);
    let weights = vec![1.0; nx * ny];
    let params = Params {
        nx,
        ny,
        ..Params::default()
    };
    let (grid, exec) = (ClothGrid::new(&params), Exec::serial());
    let ctx = StepContext::new(&exec, &grid, &params, params.time_step, &weights);
    let contact = SelfContact {
        thickness: t,
        friction: 0.0,
        yielding: None,
    };
    // One sub-step of self-collision on `at` moved by `shift` along x, at rest.
    let step = |at: &[Vec3], shift: f32, scratch: &mut CollisionScratch| {
        let moved: Vec<Vec3> = at.iter().map(|&p| p + Vec3::X * shift).collect();
        let (mut x, mut x0) = (Points::default(), Points::default());
        x.load(&moved);
        x0.load(&moved);
        resolve_self_collisions(&ctx, &mut x, &mut x0, contact, scratch)
    };
    let [flat, folded, waved] = flat_folded_waved(nx, ny, cell);
    let mut s = CollisionScratch::default();
    let first = step(&flat, 0.0, &mut s);
    assert!(!first.reused && first.patch_pairs == 0);
    assert_eq!(first.broad_phases, 1);
    let held = step(&flat, 0.5 * usual, &mut s);
    assert!(held.reused && held.broad_phases == 0);
    // Past the usual margin it is made again, with the wide one since nothing met.
    let wide_one = step(&flat, 1.5 * usual, &mut s);
    assert!(!wide_one.reused && wide_one.broad_phases == 1);
    assert!(step(&flat, 1.5 * usual + 0.9 * wide, &mut s).reused);
    assert!(!step(&flat, 1.5 * usual + 1.1 * wide, &mut s).reused);
    // Waved so that the wide margin's cones pass the limit but the usual's do not: the
    // wide try meets something, the usual margin nothing, and the next broad phase
    // skips the try.
    let mut s = CollisionScratch::default();
    assert_eq!(step(&flat, 0.0, &mut s).broad_phases, 1);
    let failed = step(&waved, 0.0, &mut s);
    assert!(failed.broad_phases == 2 && failed.patch_pairs == 0);
    assert_eq!(step(&waved, 1.5 * usual, &mut s).broad_phases, 1);
    assert_eq!(step(&waved, 3.0 * usual, &mut s).broad_phases, 2);
    // Failing again in a row, it waits twice as long, then four times.
    let made: Vec<u32> = (0..8)
        .map(|k| step(&waved, (4.5 + 1.5 * k as f32) * usual, &mut s).broad_phases)
        .collect();
    assert_eq!(made, [1, 1, 2, 1, 1, 1, 1, 2]);
    // A cloth that then meets itself is found by the wide try, and gets the broad phase
    // of the usual margin: the pairs one made afresh finds, kept over that margin.
    let mut x = Points::default();
    x.load(&folded);
    let mut fresh = CollisionScratch::default();
    patch_pairs((nx, ny), (&x, &x), (t, usual), &mut fresh);
    assert!(!fresh.pairs.is_empty());
    let met = step(&folded, 0.0, &mut s);
    assert!(!met.reused);
    assert_eq!(met.patch_pairs as usize, fresh.pairs.len());
    assert_eq!(s.pairs, fresh.pairs);
    assert!(step(&folded, 0.5 * usual, &mut s).reused);
    assert!(!step(&folded, 1.5 * usual, &mut s).reused);
}

#[test]
fn hashed_and_swept_broad_phases_find_the_same_pairs() {
    let cell = 0.02;
    // Crumpled: waves in every direction, so many patches turn and meet.
    let crumpled = |i: usize, j: usize| {
        let (u, v) = (i as f32 * cell, j as f32 * cell);
        Vec3::new(
            u + 0.03 * (v * 23.0).sin(),
            v + 0.03 * (u * 19.0).cos(),
            0.05 * (u * 31.0).sin() * (v * 17.0).cos(),
        )
    };
    // Folded flat onto itself along the middle, 5 mm apart.
    let folded = |i: usize, j: usize| {
        let (u, v) = (i as f32 * cell, j as f32 * cell);
        if u < 0.4 {
            Vec3::new(u, v, 0.0)
        } else {
            Vec3::new(0.8 - u, v, 0.005)
        }
    };
    for (name, nx, ny) in [("50", 50, 50), ("81 x 37", 81, 37)] {
        let [swept, hashed] = both_ways(nx, ny, crumpled);
        assert!(
            swept.len() > 20,
            "{name} crumpled: only {} pairs",
            swept.len()
        );
        assert_eq!(swept, hashed, "{name} crumpled");
        let [swept, hashed] = both_ways(nx, ny, folded);
        assert!(!swept.is_empty(), "{name} folded: no pairs");
        assert_eq!(swept, hashed, "{name} folded");
    }
}

#[test]
fn path_boxes_kept_up_to_date_match_boxes_made_anew() {
    let (nx, ny) = (7, 5);
    let at = |k: usize, lift: f32| Vec3::new((k % nx) as f32, (k / nx) as f32, lift);
    let (mut x, mut x0) = (Points::default(), Points::default());
    x.load(&(0..nx * ny).map(|k| at(k, 0.1)).collect::<Vec<_>>());
    x0.load(&(0..nx * ny).map(|k| at(k, 0.0)).collect::<Vec<_>>());
    let patches = patches_of(nx, ny);
    let mut kept = PathBoxes::default();
    kept.fill((nx, ny), &x, &x0, 0.1);
    // Every patch's lanes made before the move but one's, which is made after it.
    let late = 1;
    for (k, patch) in patches.iter().enumerate().filter(|&(k, _)| k != late) {
        kept.patch_lanes(k, patch);
    }
    let before = kept.cell.clone();
    // A contact's four points, a corner and an edge among them, moved in x and x0.
    let points = [0, 9, 10, 34];
    for (m, &k) in points.iter().enumerate() {
        x.set(k, x.get(k) + Vec3::new(0.3, -0.2, 0.5 * m as f32));
        x0.set(k, x0.get(k) - Vec3::splat(0.25));
    }
    kept.moved((nx, ny), &x, &x0, points);
    let mut anew = PathBoxes::default();
    anew.fill((nx, ny), &x, &x0, 0.1);
    assert_eq!(kept.point, anew.point);
    assert_eq!(kept.cell, anew.cell);
    for (k, patch) in patches.iter().enumerate() {
        let fresh = *anew.patch_lanes(k, patch);
        assert_eq!(*kept.patch_lanes(k, patch), fresh, "patch {k}");
    }
    // The moves did change the boxes (so the two agree on new values).
    assert_ne!(kept.cell, before);
}

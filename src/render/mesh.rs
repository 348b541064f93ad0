//! CPU-side geometry: the cloth's vertices (positions, normals recomputed every frame, UVs,
//! local strain) and the static meshes of the pole, its finial and the markers of S.

use crate::sim::ClothGrid;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// One cloth vertex as the GPU reads it.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct ClothVertex {
    /// World position.
    pub position: [f32; 3],
    /// Unit normal, area-weighted over the incident triangles.
    pub normal: [f32; 3],
    /// Texture coordinate.
    pub uv: [f32; 2],
    /// Largest `l/l0 − 1` of the structural springs at this vertex.
    pub strain: f32,
}

/// A vertex of a static lit mesh (pole, spheres).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct SolidVertex {
    /// Model-space position.
    pub position: [f32; 3],
    /// Model-space normal.
    pub normal: [f32; 3],
}

/// An indexed mesh of solid vertices.
#[derive(Debug, Clone, Default)]
pub struct SolidMesh {
    /// The vertices.
    pub vertices: Vec<SolidVertex>,
    /// Triangle indices.
    pub indices: Vec<u32>,
}

/// Fill `out` with the cloth's vertices for `positions`, reusing its allocation.
pub fn cloth_vertices(
    grid: &ClothGrid,
    positions: &[Vec3],
    out: &mut Vec<ClothVertex>,
    normals: &mut Vec<Vec3>,
) {
    let n = positions.len();
    crate::model::view::vertex_normals(&grid.triangles, positions, normals);
    out.clear();
    out.extend((0..n).map(|i| ClothVertex {
        position: positions[i].to_array(),
        normal: normals[i].to_array(),
        uv: grid.uvs[i].to_array(),
        strain: 0.0,
    }));
    let s = &grid.springs;
    for i in 0..s.structural_end {
        let (a, b) = (s.a[i] as usize, s.b[i] as usize);
        let strain = positions[a].distance(positions[b]) / s.rest[i] - 1.0;
        out[a].strain = out[a].strain.max(strain);
        out[b].strain = out[b].strain.max(strain);
    }
}

/// Index pairs of the grid's rows and columns, for the wireframe overlay.
pub fn grid_lines(grid: &ClothGrid) -> Vec<u32> {
    let s = &grid.springs;
    (0..s.structural_end)
        .flat_map(|i| [s.a[i], s.b[i]])
        .collect()
}

/// A unit cylinder along +y from 0 to 1 with radius 1, capped, with `segments` sides.
pub fn cylinder(segments: u32) -> SolidMesh {
    let mut m = SolidMesh::default();
    for i in 0..=segments {
        let a = i as f32 / segments as f32 * std::f32::consts::TAU;
        let (s, c) = a.sin_cos();
        for y in [0.0, 1.0] {
            m.vertices.push(SolidVertex {
                position: [c, y, s],
                normal: [c, 0.0, s],
            });
        }
    }
    for i in 0..segments {
        let b = i * 2;
        m.indices.extend([b, b + 1, b + 2, b + 2, b + 1, b + 3]);
    }
    for (y, ny) in [(0.0f32, -1.0f32), (1.0, 1.0)] {
        let centre = m.vertices.len() as u32;
        m.vertices.push(SolidVertex {
            position: [0.0, y, 0.0],
            normal: [0.0, ny, 0.0],
        });
        for i in 0..=segments {
            let a = i as f32 / segments as f32 * std::f32::consts::TAU;
            let (s, c) = a.sin_cos();
            m.vertices.push(SolidVertex {
                position: [c, y, s],
                normal: [0.0, ny, 0.0],
            });
        }
        for i in 0..segments {
            let (p, q) = (centre + 1 + i, centre + 2 + i);
            if ny > 0.0 {
                m.indices.extend([centre, q, p]);
            } else {
                m.indices.extend([centre, p, q]);
            }
        }
    }
    m
}

/// A unit sphere with `rings` latitude bands.
pub fn sphere(rings: u32) -> SolidMesh {
    let mut m = SolidMesh::default();
    let sectors = rings * 2;
    for r in 0..=rings {
        let phi = r as f32 / rings as f32 * std::f32::consts::PI;
        for s in 0..=sectors {
            let theta = s as f32 / sectors as f32 * std::f32::consts::TAU;
            let p = [phi.sin() * theta.cos(), phi.cos(), phi.sin() * theta.sin()];
            m.vertices.push(SolidVertex {
                position: p,
                normal: p,
            });
        }
    }
    let row = sectors + 1;
    for r in 0..rings {
        for s in 0..sectors {
            let (a, b) = (r * row + s, (r + 1) * row + s);
            m.indices.extend([a, a + 1, b, b, a + 1, b + 1]);
        }
    }
    m
}

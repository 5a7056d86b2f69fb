//! `FaceGeometry`: what the GPU draws for one frame — the face with per-vertex normals recomputed
//! from the animated positions and a colour per vertex, plus dark caps closing every hole of the
//! mesh (the mouth and eye openings), set back behind the opening, so an open mouth shows a dark
//! interior and never the background.

use gdp_core::mesh::vertex_normals;

#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub color: [f32; 3],
}

pub const SKIN: [f32; 3] = [0.56, 0.37, 0.29];
const INTERIOR: [f32; 3] = [0.09, 0.02, 0.03];
/// How far behind a hole's rim its cap's apex sits, as a fraction of the hole's width.
const CAP_DEPTH: f32 = 0.6;

/// Topology shared by every frame: triangles, the boundary loops of holes, line edges.
#[derive(Debug, Clone)]
pub struct FaceGeometry {
    pub triangles: Vec<[u32; 3]>,
    /// Vertex loops of the holes (all boundary loops but the longest, the outer rim).
    pub holes: Vec<Vec<u32>>,
    /// Unique edges for the wireframe overlay.
    pub edges: Vec<[u32; 2]>,
    num_vertices: usize,
}

/// Boundary loops: edges used by exactly one triangle, chained.
fn boundary_loops(triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    use std::collections::HashMap;
    let mut count: HashMap<(u32, u32), i32> = HashMap::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    // Directed boundary edges a → b in triangle order.
    let mut next: HashMap<u32, u32> = HashMap::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if count[&(a.min(b), a.max(b))] == 1 {
                next.insert(a, b);
            }
        }
    }
    let mut loops = Vec::new();
    let mut starts: Vec<u32> = next.keys().copied().collect();
    starts.sort_unstable();
    let mut used = std::collections::HashSet::new();
    for start in starts {
        if used.contains(&start) {
            continue;
        }
        let mut lp = vec![start];
        used.insert(start);
        let mut cur = start;
        while let Some(&n) = next.get(&cur) {
            if n == start || used.contains(&n) {
                break;
            }
            lp.push(n);
            used.insert(n);
            cur = n;
        }
        if lp.len() >= 3 {
            loops.push(lp);
        }
    }
    loops
}

impl FaceGeometry {
    /// A face mesh whose holes (mouth, eyes) get dark caps.
    pub fn new(triangles: &[[u32; 3]], num_vertices: usize) -> Self {
        Self::with_caps_from(triangles, num_vertices, triangles)
    }

    /// A mesh drawn as it is, its holes left open (a character's eye sockets hold its own eyes).
    pub fn without_caps(triangles: &[[u32; 3]], num_vertices: usize) -> Self {
        Self::with_caps_from(triangles, num_vertices, &[])
    }

    /// `triangles` with caps over the holes of the part `capped` (a subset of them: the face among
    /// its eyes and teeth, whose own open edges must stay open).
    pub fn with_caps_from(
        triangles: &[[u32; 3]],
        num_vertices: usize,
        capped: &[[u32; 3]],
    ) -> Self {
        let mut loops = boundary_loops(capped);
        loops.sort_by_key(|l| std::cmp::Reverse(l.len()));
        let holes = loops.into_iter().skip(1).collect();
        let mut edges: Vec<[u32; 2]> = triangles
            .iter()
            .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
            .map(|[a, b]| [a.min(b), a.max(b)])
            .collect();
        edges.sort_unstable();
        edges.dedup();
        Self {
            triangles: triangles.to_vec(),
            holes,
            edges,
            num_vertices,
        }
    }

    /// Triangle indices: the face, then one fan per hole over the cap vertices appended after it.
    pub fn indices(&self) -> Vec<u32> {
        let mut out: Vec<u32> = self.triangles.iter().flatten().copied().collect();
        let mut base = self.num_vertices as u32;
        for hole in &self.holes {
            let apex = base + hole.len() as u32;
            for k in 0..hole.len() as u32 {
                out.extend([base + k, base + (k + 1) % hole.len() as u32, apex]);
            }
            base = apex + 1;
        }
        out
    }

    pub fn line_indices(&self) -> Vec<u32> {
        self.edges.iter().flatten().copied().collect()
    }

    /// Vertices for one frame: `positions` `[N]`, optional per-vertex colours (else skin).
    pub fn vertices(&self, positions: &[[f32; 3]], colors: Option<&[[f32; 3]]>) -> Vec<Vertex> {
        let normals = vertex_normals(positions, &self.triangles);
        let mut out: Vec<Vertex> = positions
            .iter()
            .zip(&normals)
            .enumerate()
            .map(|(i, (&position, &normal))| Vertex {
                position,
                normal,
                color: colors.map_or(SKIN, |c| c[i]),
            })
            .collect();
        for hole in &self.holes {
            let rim: Vec<[f32; 3]> = hole.iter().map(|&i| positions[i as usize]).collect();
            let n = rim.len() as f32;
            let centre = rim.iter().fold([0.0; 3], |a, p| {
                [a[0] + p[0] / n, a[1] + p[1] / n, a[2] + p[2] / n]
            });
            let normal = hole.iter().fold([0.0; 3], |a, &i| {
                let v = normals[i as usize];
                [a[0] + v[0], a[1] + v[1], a[2] + v[2]]
            });
            let len = (normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2])
                .sqrt()
                .max(1e-6);
            let width = rim
                .iter()
                .map(|p| {
                    ((p[0] - centre[0]).powi(2)
                        + (p[1] - centre[1]).powi(2)
                        + (p[2] - centre[2]).powi(2))
                    .sqrt()
                })
                .fold(0.0, f32::max);
            let depth = CAP_DEPTH * width;
            let apex = [
                centre[0] - normal[0] / len * depth,
                centre[1] - normal[1] / len * depth,
                centre[2] - normal[2] / len * depth,
            ];
            let facing = [normal[0] / len, normal[1] / len, normal[2] / len];
            out.extend(rim.iter().map(|&position| Vertex {
                position,
                normal: facing,
                color: INTERIOR,
            }));
            out.push(Vertex {
                position: apex,
                normal: facing,
                color: INTERIOR,
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_with_a_square_hole_gets_one_cap() {
        // Outer 4×4 grid boundary and an inner hole made by leaving out the centre quad of a 3×3 grid.
        let idx = |x: u32, y: u32| y * 4 + x;
        let mut tris = Vec::new();
        for y in 0..3 {
            for x in 0..3 {
                if (x, y) == (1, 1) {
                    continue;
                }
                tris.push([idx(x, y), idx(x + 1, y), idx(x + 1, y + 1)]);
                tris.push([idx(x, y), idx(x + 1, y + 1), idx(x, y + 1)]);
            }
        }
        let g = FaceGeometry::new(&tris, 16);
        assert_eq!(g.holes.len(), 1);
        assert_eq!(g.holes[0].len(), 4);
        let positions: Vec<[f32; 3]> = (0..16)
            .map(|i| [(i % 4) as f32, (i / 4) as f32, 0.0])
            .collect();
        let v = g.vertices(&positions, None);
        assert_eq!(v.len(), 16 + 5);
        assert!(
            v[20].position[2] < 0.0,
            "the cap's apex sits behind the face"
        );
        assert_eq!(g.indices().len(), tris.len() * 3 + 4 * 3);
    }
}

//! Whether a mesh is a closed 2-manifold, counted independently of the
//! mesher: every edge in exactly two triangles, and the triangles around
//! every vertex one fan (a vertex where two sheets touch has two).

use crate::mesh::SurfaceMesh;
use std::collections::HashMap;

/// What keeps a mesh from being a closed 2-manifold.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Topology {
    pub edges: usize,
    /// Edges in one triangle only: holes.
    pub boundary_edges: usize,
    /// Edges in three or more triangles.
    pub non_manifold_edges: usize,
    /// Vertices whose triangles form more than one fan.
    pub non_manifold_vertices: usize,
    /// Triangles with a repeated vertex.
    pub degenerate_triangles: usize,
}

impl Topology {
    pub fn of(mesh: &SurfaceMesh) -> Self {
        let mut edge_use: HashMap<(u32, u32), u32> = HashMap::new();
        let mut around: Vec<Vec<usize>> = vec![Vec::new(); mesh.vertices.len()];
        let mut degenerate_triangles = 0;
        for (t, tri) in mesh.triangles.iter().enumerate() {
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                degenerate_triangles += 1;
                continue;
            }
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                *edge_use.entry((a.min(b), a.max(b))).or_default() += 1;
                around[tri[k] as usize].push(t);
            }
        }
        let boundary_edges = edge_use.values().filter(|&&n| n == 1).count();
        let non_manifold_edges = edge_use.values().filter(|&&n| n > 2).count();
        let non_manifold_vertices = (0..around.len()).filter(|&v| fans(mesh, v as u32, &around[v]) > 1).count();
        Self { edges: edge_use.len(), boundary_edges, non_manifold_edges, non_manifold_vertices, degenerate_triangles }
    }

    /// Every edge in exactly two triangles, every vertex one fan, no degenerate triangle.
    pub fn is_closed_manifold(&self) -> bool {
        self.boundary_edges == 0
            && self.non_manifold_edges == 0
            && self.non_manifold_vertices == 0
            && self.degenerate_triangles == 0
    }
}

/// The number of fans the triangles `incident` around vertex `v` form:
/// groups connected through the edges they share at `v`.
fn fans(mesh: &SurfaceMesh, v: u32, incident: &[usize]) -> usize {
    if incident.is_empty() {
        return 0;
    }
    // The two other corners of each triangle: triangles sharing one share an edge at v.
    let others: Vec<[u32; 2]> = incident
        .iter()
        .map(|&t| {
            let tri = mesh.triangles[t];
            let k = tri.iter().position(|&c| c == v).expect("v is a corner");
            [tri[(k + 1) % 3], tri[(k + 2) % 3]]
        })
        .collect();
    let mut group: Vec<usize> = (0..incident.len()).collect();
    fn root(group: &mut [usize], mut i: usize) -> usize {
        while group[i] != i {
            group[i] = group[group[i]];
            i = group[i];
        }
        i
    }
    let mut by_corner: HashMap<u32, usize> = HashMap::new();
    for (k, pair) in others.iter().enumerate() {
        for &corner in pair {
            if let Some(&j) = by_corner.get(&corner) {
                let (a, b) = (root(&mut group, j), root(&mut group, k));
                group[a] = b;
            } else {
                by_corner.insert(corner, k);
            }
        }
    }
    (0..incident.len()).filter(|&k| root(&mut group, k) == k).count()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::tests::unit_cube;

    #[test]
    fn a_cube_is_a_closed_manifold() {
        let t = Topology::of(&unit_cube());
        assert_eq!(t.edges, 18);
        assert!(t.is_closed_manifold(), "{t:?}");
    }

    #[test]
    fn a_missing_triangle_leaves_three_boundary_edges() {
        let mut cube = unit_cube();
        cube.triangles.pop();
        let t = Topology::of(&cube);
        assert_eq!(t.boundary_edges, 3);
        assert!(!t.is_closed_manifold());
    }

    #[test]
    fn two_cubes_touching_at_a_corner_make_a_non_manifold_vertex() {
        let mut two = unit_cube();
        let second = unit_cube();
        // The second cube's vertex 0 is the first's vertex 7 (1, 1, 1).
        let offset = two.vertices.len() as u32;
        two.vertices.extend(second.vertices.iter().map(|v| v.map(|c| c + 1.0)));
        let map = |i: u32| if i == 0 { 7 } else { i + offset };
        two.triangles.extend(second.triangles.iter().map(|t| t.map(map)));
        let t = Topology::of(&two);
        assert_eq!(t.boundary_edges, 0);
        assert_eq!(t.non_manifold_edges, 0);
        assert_eq!(t.non_manifold_vertices, 1, "{t:?}");
    }
}

//! A material's surface mesh: vertices with normals and colours, and
//! triangles, wound so that their normals point out of the material.

/// One material's surface in one frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SurfaceMesh {
    /// The material's name.
    pub material: String,
    pub vertices: Vec<[f32; 3]>,
    /// Unit vertex normals, out of the material.
    pub normals: Vec<[f32; 3]>,
    /// sRGB and alpha per vertex (Eq 6.14); alpha < 255 where sand is only moist.
    pub colours: Vec<[u8; 4]>,
    pub triangles: Vec<[u32; 3]>,
}

impl SurfaceMesh {
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The volume the mesh encloses (m³), by the divergence theorem: the sum
    /// over triangles of the signed volumes of the tetrahedra they span with
    /// the origin. Exact for a closed mesh; positive when outward-wound.
    pub fn enclosed_volume(&self) -> f64 {
        let v = |i: u32| self.vertices[i as usize].map(f64::from);
        self.triangles
            .iter()
            .map(|t| {
                let (a, b, c) = (v(t[0]), v(t[1]), v(t[2]));
                let cross = [b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0]];
                (a[0] * cross[0] + a[1] * cross[1] + a[2] * cross[2]) / 6.0
            })
            .sum()
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A unit cube as 12 outward triangles.
    pub(crate) fn unit_cube() -> SurfaceMesh {
        let vertices = (0..8).map(|k| [(k & 1) as f32, (k >> 1 & 1) as f32, (k >> 2 & 1) as f32]).collect();
        let triangles = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        SurfaceMesh { vertices, triangles, ..Default::default() }
    }

    #[test]
    fn a_unit_cube_encloses_one_cubic_metre() {
        let mut cube = unit_cube();
        assert!((cube.enclosed_volume() - 1.0).abs() < 1e-12, "{}", cube.enclosed_volume());
        for v in &mut cube.vertices {
            *v = v.map(|c| 2.0 * c + 5.0);
        }
        assert!((cube.enclosed_volume() - 8.0).abs() < 1e-9, "moved and scaled: {}", cube.enclosed_volume());
    }
}

//! `/soak/surface`: a frame's meshes as a visualization_msgs/MarkerArray, one
//! TRIANGLE_LIST marker per material (ns = the material, id 0, frame
//! `world`, stamped with the frame's simulation time), three points and three
//! colours per triangle, as RViz and Foxglove draw them. A material without a
//! surface in this frame gets a DELETE marker, so viewers clear it.

use soak_msgs::geometry_msgs::{Point, Vector3};
use soak_msgs::std_msgs::{ColorRGBA, Header};
use soak_msgs::visualization_msgs::{Marker, MarkerArray};
use soak_surface::SurfaceMesh;

/// The markers of one frame's meshes, with the frame's header.
pub fn marker_array(meshes: &[SurfaceMesh], header: &Header) -> MarkerArray {
    MarkerArray { markers: meshes.iter().map(|m| marker(m, header)).collect() }
}

fn marker(mesh: &SurfaceMesh, header: &Header) -> Marker {
    let mut marker = Marker {
        header: header.clone(),
        ns: mesh.material.clone(),
        id: 0,
        kind: Marker::TRIANGLE_LIST,
        action: if mesh.is_empty() { Marker::DELETE } else { Marker::ADD },
        scale: Vector3 { x: 1.0, y: 1.0, z: 1.0 },
        color: ColorRGBA { r: 1.0, g: 1.0, b: 1.0, a: 1.0 },
        ..Default::default()
    };
    let corners = mesh.triangles.iter().flat_map(|t| t.iter().map(|&i| i as usize));
    for i in corners {
        let [x, y, z] = mesh.vertices[i].map(f64::from);
        marker.points.push(Point { x, y, z });
        let [r, g, b, a] = mesh.colours[i].map(|c| c as f32 / 255.0);
        marker.colors.push(ColorRGBA { r, g, b, a });
    }
    marker
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_triangle_becomes_three_coloured_points_and_an_empty_mesh_a_delete() {
        let mesh = SurfaceMesh {
            material: "water".into(),
            vertices: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            normals: vec![[0.0, 0.0, 1.0]; 3],
            colours: vec![[255, 0, 0, 255], [0, 255, 0, 255], [0, 0, 255, 128]],
            triangles: vec![[0, 1, 2]],
        };
        let empty = SurfaceMesh { material: "sand".into(), ..Default::default() };
        let header = Header { frame_id: "world".into(), ..Default::default() };
        let array = marker_array(&[mesh, empty], &header);
        let (water, sand) = (&array.markers[0], &array.markers[1]);
        assert_eq!((water.ns.as_str(), water.kind, water.action), ("water", Marker::TRIANGLE_LIST, Marker::ADD));
        assert_eq!(water.points.len(), 3);
        assert_eq!(water.points[1], Point { x: 1.0, y: 0.0, z: 0.0 });
        assert_eq!(water.colors[2], ColorRGBA { r: 0.0, g: 0.0, b: 1.0, a: 128.0 / 255.0 });
        assert_eq!(water.header.frame_id, "world");
        assert_eq!((sand.action, sand.points.len()), (Marker::DELETE, 0));
    }
}

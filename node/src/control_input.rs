//! Control particles from other nodes (`/soak/control_particles`, PointCloud2):
//! `x y z` required, `vx vy vz strength radius` optional, all float32. A cloud
//! that breaks any rule is refused whole with the reason, and the simulation
//! keeps the control particles it had.

use soak_core::control::ControlParticles;
use soak_core::{Real, Vec3};
use soak_msgs::sensor_msgs::PointCloud2;
use soak_msgs::CloudReader;

/// Default bound on the points of one control cloud.
pub const DEFAULT_MAX_CONTROL_PARTICLES: usize = 10_000;

pub fn parse(cloud: &PointCloud2, max_points: usize) -> Result<ControlParticles, String> {
    let r = CloudReader::new(cloud, max_points).map_err(|e| e.to_string())?;
    let (x, y, z) = (r.required_f32("x"), r.required_f32("y"), r.required_f32("z"));
    let (x, y, z) = (x.map_err(|e| e.to_string())?, y.map_err(|e| e.to_string())?, z.map_err(|e| e.to_string())?);
    let optional = |name: &str| r.f32_column(name).map_err(|e| e.to_string());
    let (vx, vy, vz) = (optional("vx")?, optional("vy")?, optional("vz")?);
    let (strength, radius) = (optional("strength")?, optional("radius")?);
    let mut out = ControlParticles::default();
    for k in 0..r.len() {
        let at = |c: &Option<Vec<f32>>| c.as_ref().map(|v| v[k] as Real);
        let position = Vec3::new(x[k] as Real, y[k] as Real, z[k] as Real);
        let velocity = Vec3::new(at(&vx).unwrap_or(0.0), at(&vy).unwrap_or(0.0), at(&vz).unwrap_or(0.0));
        if !position.iter().chain(velocity.iter()).all(|c| c.is_finite()) {
            return Err(format!("point {k} has a non-finite position or velocity"));
        }
        let s = at(&strength);
        if s.is_some_and(|s| !(s.is_finite() && s >= 0.0)) {
            return Err(format!(
                "point {k}: strength {} is out of range, allowed [0, inf) m/s²",
                s.unwrap_or_default()
            ));
        }
        let rad = at(&radius);
        if rad.is_some_and(|r| !(r.is_finite() && r > 0.0)) {
            return Err(format!("point {k}: radius {} is out of range, allowed (0, inf) m", rad.unwrap_or_default()));
        }
        out.push(position, velocity, s, rad);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use soak_msgs::std_msgs::Header;
    use soak_msgs::{CloudWriter, FieldType};

    fn cloud(fields: &[(&str, FieldType)], values: &[f32]) -> PointCloud2 {
        let mut w = CloudWriter::new(fields, 1);
        for ((name, _), v) in fields.iter().zip(values) {
            w.column_f32(name, [*v]);
        }
        w.finish(Header::default())
    }

    #[test]
    fn good_clouds_are_read_with_defaults() {
        let c =
            parse(&cloud(&[("x", FieldType::F32), ("y", FieldType::F32), ("z", FieldType::F32)], &[1.0, 2.0, 3.0]), 10)
                .unwrap();
        assert_eq!(c.len(), 1);
        assert_eq!(c.x[0], Vec3::new(1.0, 2.0, 3.0));
        assert_eq!((c.strength_m_s2[0], c.radius_m[0]), (None, None));
        let xyz_r = [("x", FieldType::F32), ("y", FieldType::F32), ("z", FieldType::F32), ("radius", FieldType::F32)];
        assert_eq!(parse(&cloud(&xyz_r, &[0.0, 0.0, 0.0, 0.2]), 10).unwrap().radius_m[0], Some(0.2f32 as Real));
    }

    #[test]
    fn bad_clouds_are_refused_with_a_reason() {
        let xy = [("x", FieldType::F32), ("y", FieldType::F32)];
        assert!(parse(&cloud(&xy, &[1.0, 2.0]), 10).unwrap_err().contains("required field z"));
        let xyz = [("x", FieldType::F32), ("y", FieldType::F32), ("z", FieldType::F32)];
        assert!(parse(&cloud(&xyz, &[f32::NAN, 0.0, 0.0]), 10).unwrap_err().contains("non-finite"));
        let xyz_r = [("x", FieldType::F32), ("y", FieldType::F32), ("z", FieldType::F32), ("radius", FieldType::F32)];
        assert!(parse(&cloud(&xyz_r, &[0.0, 0.0, 0.0, -1.0]), 10).unwrap_err().contains("radius"));
        let mut wrong_step = cloud(&xyz, &[0.0, 0.0, 0.0]);
        wrong_step.point_step = 8;
        assert!(parse(&wrong_step, 10).is_err());
        let mut short = cloud(&xyz, &[0.0, 0.0, 0.0]);
        short.width = 2;
        short.row_step = 24;
        assert!(parse(&short, 10).unwrap_err().contains("bytes"));
        assert!(parse(&cloud(&xyz, &[0.0, 0.0, 0.0]), 0).unwrap_err().contains("maximum"));
    }
}

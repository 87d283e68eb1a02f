//! Control particles from other nodes (`/soak/control_particles`, PointCloud2):
//! `x y z` required, `vx vy vz strength radius weight` optional, all float32
//! (`weight` in [0, 1] fades a point's pull in and out, thesis 7.2.3). A cloud
//! that breaks any rule is refused whole with the reason, and the simulation
//! keeps the control particles it had. Points outside the scene's domain are
//! refused, not clamped: a clamped point would pull the water somewhere its
//! sender never asked for.

use crate::refusal::{Kind, Refusal};
use soak_core::geometry::domain::Domain;
use soak_core::sources::control::ControlParticles;
use soak_core::{Real, Vec3};
use soak_msgs::sensor_msgs::PointCloud2;
use soak_msgs::CloudReader;

/// Default bound on the points of one control cloud.
pub const DEFAULT_MAX_CONTROL_PARTICLES: usize = 10_000;

/// The control particles of `cloud`; `domain`: where points may be (`None`: anywhere).
pub fn parse(cloud: &PointCloud2, max_points: usize, domain: Option<&Domain>) -> Result<ControlParticles, Refusal> {
    let r = CloudReader::new(cloud, max_points)?;
    let (x, y, z) = (r.required_f32("x")?, r.required_f32("y")?, r.required_f32("z")?);
    let optional = |name: &str| r.f32_column(name);
    let (vx, vy, vz) = (optional("vx")?, optional("vy")?, optional("vz")?);
    let (strength, radius, weight) = (optional("strength")?, optional("radius")?, optional("weight")?);
    let mut out = ControlParticles::default();
    for k in 0..r.len() {
        let at = |c: &Option<Vec<f32>>| c.as_ref().map(|v| v[k] as Real);
        let position = Vec3::new(x[k] as Real, y[k] as Real, z[k] as Real);
        let velocity = Vec3::new(at(&vx).unwrap_or(0.0), at(&vy).unwrap_or(0.0), at(&vz).unwrap_or(0.0));
        if !position.iter().chain(velocity.iter()).all(|c| c.is_finite()) {
            return Err(Refusal::new(Kind::NonFinite, format!("point {k} has a non-finite position or velocity")));
        }
        if let Some(d) = domain.filter(|d| !d.contains(&position)) {
            return Err(Refusal::new(
                Kind::OutsideDomain,
                format!(
                    "point {k} at ({}, {}, {}) m is outside the scene's domain, allowed [{:.3}, {:.3}] × [{:.3}, {:.3}] × [{:.3}, {:.3}] m",
                    position.x, position.y, position.z, d.min.x, d.max.x, d.min.y, d.max.y, d.min.z, d.max.z
                ),
            ));
        }
        let s = at(&strength);
        if s.is_some_and(|s| !s.is_finite()) || at(&radius).is_some_and(|r| !r.is_finite()) {
            return Err(Refusal::new(Kind::NonFinite, format!("point {k} has a non-finite strength or radius")));
        }
        if s.is_some_and(|s| s < 0.0) {
            let reason =
                format!("point {k}: strength {} is out of range, allowed [0, inf) m/s²", s.unwrap_or_default());
            return Err(Refusal::new(Kind::OutOfRange, reason));
        }
        let rad = at(&radius);
        if rad.is_some_and(|r| r <= 0.0) {
            let reason = format!("point {k}: radius {} is out of range, allowed (0, inf) m", rad.unwrap_or_default());
            return Err(Refusal::new(Kind::OutOfRange, reason));
        }
        let w = at(&weight).unwrap_or(1.0);
        if !(0.0..=1.0).contains(&w) {
            let kind = if w.is_finite() { Kind::OutOfRange } else { Kind::NonFinite };
            return Err(Refusal::new(kind, format!("point {k}: weight {w} is out of range, allowed [0, 1]")));
        }
        out.push_weighted(position, velocity, s, rad, w);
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
        let xyz = [("x", FieldType::F32), ("y", FieldType::F32), ("z", FieldType::F32)];
        let c = parse(&cloud(&xyz, &[1.0, 2.0, 3.0]), 10, None).unwrap();
        assert_eq!(c.len(), 1);
        assert_eq!(c.x[0], Vec3::new(1.0, 2.0, 3.0));
        assert_eq!((c.strength_m_s2[0], c.radius_m[0]), (None, None));
        let xyz_r = [("x", FieldType::F32), ("y", FieldType::F32), ("z", FieldType::F32), ("radius", FieldType::F32)];
        assert_eq!(parse(&cloud(&xyz_r, &[0.0, 0.0, 0.0, 0.2]), 10, None).unwrap().radius_m[0], Some(0.2f32 as Real));
        assert_eq!(c.weight[0], 1.0, "no weight field: full pull");
        let xyz_w = [("x", FieldType::F32), ("y", FieldType::F32), ("z", FieldType::F32), ("weight", FieldType::F32)];
        assert_eq!(parse(&cloud(&xyz_w, &[0.0, 0.0, 0.0, 0.25]), 10, None).unwrap().weight[0], 0.25);
        let e = parse(&cloud(&xyz_w, &[0.0, 0.0, 0.0, 1.5]), 10, None).unwrap_err();
        assert!(e.reason.contains("[0, 1]") && e.kind == Kind::OutOfRange, "{e}");
        let e = parse(&cloud(&xyz_w, &[0.0, 0.0, 0.0, f32::NAN]), 10, None).unwrap_err();
        assert_eq!(e.kind, Kind::NonFinite);
    }

    #[test]
    fn bad_clouds_are_refused_with_a_reason_and_a_kind() {
        let refused = |c: &PointCloud2, max: usize| parse(c, max, None).unwrap_err();
        let xy = [("x", FieldType::F32), ("y", FieldType::F32)];
        let e = refused(&cloud(&xy, &[1.0, 2.0]), 10);
        assert!(e.reason.contains("required field z") && e.kind == Kind::Layout, "{e}");
        let xyz = [("x", FieldType::F32), ("y", FieldType::F32), ("z", FieldType::F32)];
        let e = refused(&cloud(&xyz, &[f32::NAN, 0.0, 0.0]), 10);
        assert!(e.reason.contains("non-finite") && e.kind == Kind::NonFinite, "{e}");
        let xyz_r = [("x", FieldType::F32), ("y", FieldType::F32), ("z", FieldType::F32), ("radius", FieldType::F32)];
        let e = refused(&cloud(&xyz_r, &[0.0, 0.0, 0.0, -1.0]), 10);
        assert!(e.reason.contains("radius") && e.kind == Kind::OutOfRange, "{e}");
        let mut wrong_step = cloud(&xyz, &[0.0, 0.0, 0.0]);
        wrong_step.point_step = 8;
        assert_eq!(refused(&wrong_step, 10).kind, Kind::Layout);
        let mut short = cloud(&xyz, &[0.0, 0.0, 0.0]);
        short.width = 2;
        short.row_step = 24;
        assert!(refused(&short, 10).reason.contains("bytes"));
        let e = refused(&cloud(&xyz, &[0.0, 0.0, 0.0]), 0);
        assert!(e.reason.contains("maximum") && e.kind == Kind::TooManyPoints, "{e}");
    }

    #[test]
    fn points_outside_the_domain_are_refused_not_clamped() {
        let xyz = [("x", FieldType::F32), ("y", FieldType::F32), ("z", FieldType::F32)];
        let domain = Domain::around([Vec3::zeros(), Vec3::new(1.0, 1.0, 1.0)]);
        assert!(parse(&cloud(&xyz, &[0.5, 1.9, -0.9]), 10, Some(&domain)).is_ok());
        let e = parse(&cloud(&xyz, &[1e30, 0.0, 0.0]), 10, Some(&domain)).unwrap_err();
        assert_eq!(e.kind, Kind::OutsideDomain);
        assert!(e.reason.contains("outside the scene's domain") && e.reason.contains("[-1.000, 2.000]"), "{e}");
    }
}

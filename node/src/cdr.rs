//! CDR encoding of ROS 2 messages: the 4-byte encapsulation header
//! `00 01 00 00` (CDR, little-endian) followed by the plain CDR body.

use anyhow::Result;
use byteorder::LittleEndian;
use serde::{de::DeserializeOwned, Serialize};
use soak_msgs::sensor_msgs::PointCloud2;

const LITTLE_ENDIAN_CDR: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

pub fn encode<T: Serialize>(message: &T) -> Result<Vec<u8>> {
    let mut out = LITTLE_ENDIAN_CDR.to_vec();
    out.extend(cdr_encoding::to_vec::<T, LittleEndian>(message)?);
    Ok(out)
}

/// Decodes a little-endian CDR payload (as recorded or received).
pub fn decode<T: DeserializeOwned>(payload: &[u8]) -> Result<T> {
    match payload {
        [0x00, 0x01, _, _, body @ ..] => Ok(cdr_encoding::from_bytes::<T, LittleEndian>(body)?.0),
        [a, b, ..] => {
            Err(anyhow::anyhow!("unsupported CDR encapsulation {a:02x} {b:02x} (expected 00 01, little-endian CDR)"))
        }
        _ => Err(anyhow::anyhow!("CDR payload of {} bytes is too short", payload.len())),
    }
}

/// CDR of a PointCloud2, written directly: the generic serializer handles its
/// `data` byte by byte, which costs tens of milliseconds for a large cloud.
pub fn encode_point_cloud(cloud: &PointCloud2) -> Vec<u8> {
    let mut w = Body { out: Vec::with_capacity(cloud.data.len() + 64 + 32 * cloud.fields.len()) };
    w.out.extend_from_slice(&LITTLE_ENDIAN_CDR);
    w.u32(cloud.header.stamp.sec as u32);
    w.u32(cloud.header.stamp.nanosec);
    w.string(&cloud.header.frame_id);
    w.u32(cloud.height);
    w.u32(cloud.width);
    w.u32(cloud.fields.len() as u32);
    for f in &cloud.fields {
        w.string(&f.name);
        w.u32(f.offset);
        w.out.push(f.datatype);
        w.u32(f.count);
    }
    w.out.push(cloud.is_bigendian as u8);
    w.u32(cloud.point_step);
    w.u32(cloud.row_step);
    w.u32(cloud.data.len() as u32);
    w.out.extend_from_slice(&cloud.data);
    w.out.push(cloud.is_dense as u8);
    w.out
}

/// A CDR body after the 4-byte encapsulation header (alignment counts from the body's start).
struct Body {
    out: Vec<u8>,
}

impl Body {
    fn align(&mut self, n: usize) {
        while !(self.out.len() - 4).is_multiple_of(n) {
            self.out.push(0);
        }
    }

    fn u32(&mut self, v: u32) {
        self.align(4);
        self.out.extend_from_slice(&v.to_le_bytes());
    }

    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.out.extend_from_slice(s.as_bytes());
        self.out.push(0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use soak_msgs::builtin_interfaces::Time;
    use soak_msgs::rosgraph_msgs::Clock;

    #[test]
    fn clock_encodes_as_ros_does() {
        let bytes = encode(&Clock { clock: Time { sec: 3, nanosec: 5 } }).unwrap();
        assert_eq!(bytes, vec![0, 1, 0, 0, 3, 0, 0, 0, 5, 0, 0, 0]);
        let back: Clock = decode(&bytes).unwrap();
        assert_eq!(back.clock.sec, 3);
        assert!(decode::<Clock>(&[1, 0, 0, 0, 3]).is_err());
    }

    #[test]
    fn fast_point_cloud_encoding_equals_the_generic_one() {
        use soak_msgs::{CloudWriter, FieldType};
        let mut w = CloudWriter::new(&[("x", FieldType::F32), ("phase", FieldType::U8), ("id", FieldType::U32)], 5);
        w.column_f32("x", [1.0, 2.0, 3.0, 4.0, 5.0]);
        w.column_u8("phase", [0, 1, 2, 3, 4]);
        w.column_u32("id", [9, 8, 7, 6, 5]);
        let mut cloud =
            w.finish(soak_msgs::std_msgs::Header { stamp: Time { sec: 1, nanosec: 2 }, frame_id: "world".into() });
        cloud.is_dense = true;
        let fast = encode_point_cloud(&cloud);
        assert_eq!(fast, encode(&cloud).unwrap());
        let back: PointCloud2 = decode(&fast).unwrap();
        assert_eq!(back, cloud);
        // By the CDR rules themselves: row_step, one length, the bytes, is_dense last.
        let n = cloud.data.len();
        let tail = &fast[fast.len() - (n + 9)..];
        assert_eq!(tail[..4], cloud.row_step.to_le_bytes());
        assert_eq!(tail[4..8], (n as u32).to_le_bytes());
        assert_eq!(tail[8..8 + n], cloud.data[..]);
        assert_eq!(tail[8 + n], 1, "is_dense");
    }

    #[test]
    fn a_bounded_cloud_keeps_small_clouds_and_only_measures_large_ones() {
        use soak_msgs::{BoundedCloud, CloudWriter, FieldType};
        let xyz = [("x", FieldType::F32), ("y", FieldType::F32), ("z", FieldType::F32)];
        let small = CloudWriter::new(&xyz, 10).finish(Default::default());
        assert_eq!(decode::<BoundedCloud<10>>(&encode_point_cloud(&small)).unwrap(), BoundedCloud::Kept(small.clone()));
        let large = CloudWriter::new(&xyz, 11).finish(Default::default());
        assert_eq!(
            decode::<BoundedCloud<10>>(&encode_point_cloud(&large)).unwrap(),
            BoundedCloud::Oversized { points: 11, data_bytes: 132 }
        );
        // A header that claims 10 M points over a short buffer is refused, not trusted.
        let mut lying = CloudWriter::new(&xyz, 1).finish(Default::default());
        lying.width = 10_000_000;
        assert!(matches!(
            decode::<BoundedCloud<10>>(&encode_point_cloud(&lying)).unwrap(),
            BoundedCloud::Oversized { points: 10_000_000, data_bytes: 12 }
        ));
        let mut bytes = encode_point_cloud(&small);
        bytes.truncate(bytes.len() - 5);
        assert!(decode::<BoundedCloud<10>>(&bytes).is_err());
    }
}

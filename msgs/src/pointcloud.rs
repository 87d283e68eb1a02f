//! Typed PointCloud2 writing and reading: fields by name and datatype, every
//! offset and length checked, so a malformed cloud from the network is an error
//! and never a panic or an out-of-bounds read.

use crate::sensor_msgs::{PointCloud2, PointField};
use crate::std_msgs::Header;

/// The datatypes of `sensor_msgs/PointField`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldType {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl FieldType {
    pub fn code(self) -> u8 {
        match self {
            FieldType::I8 => PointField::INT8,
            FieldType::U8 => PointField::UINT8,
            FieldType::I16 => PointField::INT16,
            FieldType::U16 => PointField::UINT16,
            FieldType::I32 => PointField::INT32,
            FieldType::U32 => PointField::UINT32,
            FieldType::F32 => PointField::FLOAT32,
            FieldType::F64 => PointField::FLOAT64,
        }
    }

    pub fn from_code(code: u8) -> Option<Self> {
        Some(match code {
            PointField::INT8 => FieldType::I8,
            PointField::UINT8 => FieldType::U8,
            PointField::INT16 => FieldType::I16,
            PointField::UINT16 => FieldType::U16,
            PointField::INT32 => FieldType::I32,
            PointField::UINT32 => FieldType::U32,
            PointField::FLOAT32 => FieldType::F32,
            PointField::FLOAT64 => FieldType::F64,
            _ => return None,
        })
    }

    pub const fn size(self) -> usize {
        match self {
            FieldType::I8 | FieldType::U8 => 1,
            FieldType::I16 | FieldType::U16 => 2,
            FieldType::I32 | FieldType::U32 | FieldType::F32 => 4,
            FieldType::F64 => 8,
        }
    }
}

/// Why a cloud cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CloudError {
    #[error("big-endian point clouds are not supported")]
    BigEndian,
    #[error("width {width} × height {height} overflows")]
    SizeOverflow { width: u32, height: u32 },
    #[error("{points} points exceed the configured maximum of {max}")]
    TooManyPoints { points: usize, max: usize },
    #[error("point_step is 0 for a non-empty cloud")]
    ZeroPointStep,
    #[error("row_step {row_step} is less than width {width} × point_step {point_step}")]
    RowStepTooSmall { row_step: u32, width: u32, point_step: u32 },
    #[error("data holds {actual} bytes, but height {height} × row_step {row_step} = {expected}")]
    DataLength { actual: usize, expected: usize, height: u32, row_step: u32 },
    #[error("field {name}: unknown datatype {datatype} (allowed 1–8)")]
    UnknownDatatype { name: String, datatype: u8 },
    #[error("field {name}: offset {offset} + {size} bytes × count {count} passes point_step {point_step}")]
    FieldOutOfPoint { name: String, offset: u32, size: usize, count: u32, point_step: u32 },
    #[error("required field {name} is missing (fields present: {present})")]
    MissingField { name: String, present: String },
    #[error("field {name} has datatype {actual:?}, expected {expected:?}")]
    WrongType { name: String, actual: FieldType, expected: FieldType },
}

/// Builds a dense little-endian cloud column by column.
pub struct CloudWriter {
    fields: Vec<PointField>,
    point_step: usize,
    points: usize,
    data: Vec<u8>,
}

impl CloudWriter {
    /// A cloud of `points` points with the fields packed in the given order.
    pub fn new(fields: &[(&str, FieldType)], points: usize) -> Self {
        let mut offset = 0usize;
        let fields: Vec<PointField> = fields
            .iter()
            .map(|(name, ty)| {
                let f = PointField { name: name.to_string(), offset: offset as u32, datatype: ty.code(), count: 1 };
                offset += ty.size();
                f
            })
            .collect();
        Self { fields, point_step: offset, points, data: vec![0; offset * points] }
    }

    fn column(&self, name: &str, ty: FieldType) -> usize {
        let f = self
            .fields
            .iter()
            .find(|f| f.name == name)
            .unwrap_or_else(|| panic!("CloudWriter has no field {name} (a programming error)"));
        assert_eq!(f.datatype, ty.code(), "CloudWriter field {name} written with the wrong type");
        f.offset as usize
    }

    fn fill<const N: usize>(&mut self, offset: usize, values: impl IntoIterator<Item = [u8; N]>) {
        for (chunk, bytes) in self.data.chunks_exact_mut(self.point_step).zip(values) {
            chunk[offset..offset + N].copy_from_slice(&bytes);
        }
    }

    /// Bytes per point.
    pub fn point_step(&self) -> usize {
        self.point_step
    }

    /// Byte offset of field `name` within a point (panics on an unknown name: a programming error).
    pub fn offset_of(&self, name: &str) -> usize {
        self.fields
            .iter()
            .find(|f| f.name == name)
            .map(|f| f.offset as usize)
            .unwrap_or_else(|| panic!("CloudWriter has no field {name}"))
    }

    /// The raw point data, `point_step` bytes per point, for writing whole rows at
    /// once (one pass over memory instead of one per column).
    pub fn data_mut(&mut self) -> &mut [u8] {
        &mut self.data
    }

    pub fn column_f32(&mut self, name: &str, values: impl IntoIterator<Item = f32>) {
        let at = self.column(name, FieldType::F32);
        self.fill(at, values.into_iter().map(f32::to_le_bytes));
    }

    pub fn column_u32(&mut self, name: &str, values: impl IntoIterator<Item = u32>) {
        let at = self.column(name, FieldType::U32);
        self.fill(at, values.into_iter().map(u32::to_le_bytes));
    }

    pub fn column_u16(&mut self, name: &str, values: impl IntoIterator<Item = u16>) {
        let at = self.column(name, FieldType::U16);
        self.fill(at, values.into_iter().map(u16::to_le_bytes));
    }

    pub fn column_u8(&mut self, name: &str, values: impl IntoIterator<Item = u8>) {
        let at = self.column(name, FieldType::U8);
        self.fill(at, values.into_iter().map(|v| [v]));
    }

    /// The finished message: one row, `width` = number of points.
    pub fn finish(self, header: Header) -> PointCloud2 {
        PointCloud2 {
            header,
            height: 1,
            width: self.points as u32,
            fields: self.fields,
            is_bigendian: false,
            point_step: self.point_step as u32,
            row_step: (self.point_step * self.points) as u32,
            data: self.data,
            is_dense: true,
        }
    }
}

/// A validated view of a cloud.
pub struct CloudReader<'a> {
    cloud: &'a PointCloud2,
    points: usize,
}

impl<'a> CloudReader<'a> {
    /// Checks the cloud's layout; `max_points` bounds what the caller will accept.
    pub fn new(cloud: &'a PointCloud2, max_points: usize) -> Result<Self, CloudError> {
        if cloud.is_bigendian {
            return Err(CloudError::BigEndian);
        }
        let (w, h) = (cloud.width, cloud.height);
        let points = (w as usize).checked_mul(h as usize).ok_or(CloudError::SizeOverflow { width: w, height: h })?;
        if points > max_points {
            return Err(CloudError::TooManyPoints { points, max: max_points });
        }
        if points > 0 && cloud.point_step == 0 {
            return Err(CloudError::ZeroPointStep);
        }
        let min_row = (w as u64) * cloud.point_step as u64;
        if (cloud.row_step as u64) < min_row {
            return Err(CloudError::RowStepTooSmall {
                row_step: cloud.row_step,
                width: w,
                point_step: cloud.point_step,
            });
        }
        let expected = (h as u64) * cloud.row_step as u64;
        if cloud.data.len() as u64 != expected {
            return Err(CloudError::DataLength {
                actual: cloud.data.len(),
                expected: expected as usize,
                height: h,
                row_step: cloud.row_step,
            });
        }
        for f in &cloud.fields {
            let ty = FieldType::from_code(f.datatype)
                .ok_or_else(|| CloudError::UnknownDatatype { name: f.name.clone(), datatype: f.datatype })?;
            let end = f.offset as u64 + ty.size() as u64 * f.count.max(1) as u64;
            if end > cloud.point_step as u64 {
                return Err(CloudError::FieldOutOfPoint {
                    name: f.name.clone(),
                    offset: f.offset,
                    size: ty.size(),
                    count: f.count,
                    point_step: cloud.point_step,
                });
            }
        }
        Ok(Self { cloud, points })
    }

    pub fn len(&self) -> usize {
        self.points
    }

    pub fn is_empty(&self) -> bool {
        self.points == 0
    }

    /// The field `name` if present; an error if present with another datatype.
    fn field(&self, name: &str, ty: FieldType) -> Result<Option<usize>, CloudError> {
        let Some(f) = self.cloud.fields.iter().find(|f| f.name == name) else { return Ok(None) };
        let actual = FieldType::from_code(f.datatype).unwrap_or(FieldType::U8);
        if actual != ty {
            return Err(CloudError::WrongType { name: name.into(), actual, expected: ty });
        }
        Ok(Some(f.offset as usize))
    }

    fn bytes<const N: usize>(&self, offset: usize) -> impl Iterator<Item = [u8; N]> + '_ {
        let (step, row_step, width) =
            (self.cloud.point_step as usize, self.cloud.row_step as usize, self.cloud.width as usize);
        (0..self.points).map(move |k| {
            let at = (k / width) * row_step + (k % width) * step + offset;
            let mut out = [0u8; N];
            out.copy_from_slice(&self.cloud.data[at..at + N]);
            out
        })
    }

    /// A float32 column, or `None` when the cloud lacks the field.
    pub fn f32_column(&self, name: &str) -> Result<Option<Vec<f32>>, CloudError> {
        Ok(self.field(name, FieldType::F32)?.map(|at| self.bytes::<4>(at).map(f32::from_le_bytes).collect()))
    }

    /// A float32 column that must be present.
    pub fn required_f32(&self, name: &str) -> Result<Vec<f32>, CloudError> {
        self.f32_column(name)?.ok_or_else(|| CloudError::MissingField {
            name: name.into(),
            present: self.cloud.fields.iter().map(|f| f.name.as_str()).collect::<Vec<_>>().join(", "),
        })
    }

    pub fn u32_column(&self, name: &str) -> Result<Option<Vec<u32>>, CloudError> {
        Ok(self.field(name, FieldType::U32)?.map(|at| self.bytes::<4>(at).map(u32::from_le_bytes).collect()))
    }

    pub fn u16_column(&self, name: &str) -> Result<Option<Vec<u16>>, CloudError> {
        Ok(self.field(name, FieldType::U16)?.map(|at| self.bytes::<2>(at).map(u16::from_le_bytes).collect()))
    }

    pub fn u8_column(&self, name: &str) -> Result<Option<Vec<u8>>, CloudError> {
        Ok(self.field(name, FieldType::U8)?.map(|at| self.bytes::<1>(at).map(|b| b[0]).collect()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> PointCloud2 {
        let mut w = CloudWriter::new(
            &[("x", FieldType::F32), ("y", FieldType::F32), ("id", FieldType::U32), ("phase", FieldType::U8)],
            3,
        );
        w.column_f32("x", [1.0, 2.0, 3.0]);
        w.column_f32("y", [-1.0, -2.0, -3.0]);
        w.column_u32("id", [7, 8, 9]);
        w.column_u8("phase", [0, 1, 6]);
        w.finish(Header::default())
    }

    #[test]
    fn written_columns_read_back() {
        let cloud = sample();
        assert_eq!(cloud.point_step, 13);
        let r = CloudReader::new(&cloud, 10).unwrap();
        assert_eq!(r.required_f32("x").unwrap(), vec![1.0, 2.0, 3.0]);
        assert_eq!(r.required_f32("y").unwrap(), vec![-1.0, -2.0, -3.0]);
        assert_eq!(r.u32_column("id").unwrap().unwrap(), vec![7, 8, 9]);
        assert_eq!(r.u8_column("phase").unwrap().unwrap(), vec![0, 1, 6]);
        assert_eq!(r.f32_column("z").unwrap(), None);
    }

    #[test]
    fn malformed_clouds_are_errors_not_panics() {
        let bad = |f: &dyn Fn(&mut PointCloud2)| {
            let mut c = sample();
            f(&mut c);
            CloudReader::new(&c, 10).err()
        };
        assert!(matches!(bad(&|c| c.is_bigendian = true), Some(CloudError::BigEndian)));
        assert!(matches!(bad(&|c| c.width = 20), Some(CloudError::TooManyPoints { .. })));
        assert!(matches!(
            bad(&|c| c.point_step = 12),
            Some(CloudError::RowStepTooSmall { .. }) | Some(CloudError::FieldOutOfPoint { .. })
        ));
        assert!(matches!(
            bad(&|c| {
                c.point_step = 12;
                c.row_step = 36
            }),
            Some(CloudError::DataLength { .. })
        ));
        assert!(matches!(bad(&|c| c.data.pop().map(|_| ()).unwrap_or(())), Some(CloudError::DataLength { .. })));
        assert!(matches!(bad(&|c| c.fields[0].datatype = 42), Some(CloudError::UnknownDatatype { .. })));
        assert!(matches!(bad(&|c| c.fields[1].offset = 12), Some(CloudError::FieldOutOfPoint { .. })));
        assert!(matches!(
            bad(&|c| {
                c.width = u32::MAX;
                c.height = u32::MAX
            }),
            Some(CloudError::SizeOverflow { .. }) | Some(CloudError::TooManyPoints { .. })
        ));
        assert!(matches!(
            bad(&|c| {
                c.point_step = 0;
                c.row_step = 0;
                c.data.clear()
            }),
            Some(CloudError::ZeroPointStep)
        ));
        let c = sample();
        let r = CloudReader::new(&c, 10).unwrap();
        assert!(matches!(r.required_f32("z"), Err(CloudError::MissingField { .. })));
        assert!(matches!(r.required_f32("id"), Err(CloudError::WrongType { .. })));
    }
}

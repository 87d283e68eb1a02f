//! Numbers with an allowed range, checked while the scene file is read so that
//! an out-of-range value is reported at its own line and column.

use crate::{Real, Vec3};
use serde::{de::Error, Deserialize, Deserializer, Serialize, Serializer};
use std::marker::PhantomData;

/// An allowed range of a scene number.
pub trait Bound {
    const LO: Real;
    const HI: Real;
    const LO_OPEN: bool;
    const HI_OPEN: bool;
    /// The range as people write it, e.g. "(0, 1]".
    const TEXT: &'static str;

    fn contains(v: Real) -> bool {
        let above = if Self::LO_OPEN { v > Self::LO } else { v >= Self::LO };
        let below = if Self::HI_OPEN { v < Self::HI } else { v <= Self::HI };
        v.is_finite() && above && below
    }
}

macro_rules! bound {
    ($(#[$doc:meta])* $name:ident, $lo:expr, $hi:expr, $lo_open:expr, $hi_open:expr, $text:expr) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct $name;
        impl Bound for $name {
            const LO: Real = $lo;
            const HI: Real = $hi;
            const LO_OPEN: bool = $lo_open;
            const HI_OPEN: bool = $hi_open;
            const TEXT: &'static str = $text;
        }
    };
}

bound!(/// (0, ∞)
    Positive, 0.0, Real::INFINITY, true, true, "(0, inf)");
bound!(/// [0, ∞)
    NonNegative, 0.0, Real::INFINITY, false, true, "[0, inf)");
bound!(/// (0, 1]
    UnitInterval, 0.0, 1.0, true, false, "(0, 1]");
bound!(/// [0, 1]
    Fraction, 0.0, 1.0, false, false, "[0, 1]");
bound!(/// ε of Eq 3.19: [1, 4]
    SmoothingRatio, 1.0, 4.0, false, false, "[1, 4]");
bound!(/// Poisson's ratio: [0, 0.5)
    PoissonRatio, 0.0, 0.5, false, true, "[0, 0.5)");
bound!(/// A share in percent: (0, 100]
    Percent, 0.0, 100.0, true, false, "(0, 100]");
bound!(/// Any finite number.
    AnyFinite, Real::NEG_INFINITY, Real::INFINITY, true, true, "any finite number");

/// An iteration count: a whole number in [1, 10000].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterationCount;
impl Bound for IterationCount {
    const LO: Real = 1.0;
    const HI: Real = 10000.0;
    const LO_OPEN: bool = false;
    const HI_OPEN: bool = false;
    const TEXT: &'static str = "whole numbers in [1, 10000]";

    fn contains(v: Real) -> bool {
        v.fract() == 0.0 && (Self::LO..=Self::HI).contains(&v)
    }
}

/// A `Real` that deserialises only inside the range `B`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ranged<B: Bound>(Real, PhantomData<B>);

impl<B: Bound> Ranged<B> {
    /// Wraps a value known to be in range (panics otherwise: for literals in code).
    pub fn new(v: Real) -> Self {
        Self::checked(v).unwrap_or_else(|e| panic!("{e}"))
    }

    /// Wraps `v` or explains why it is out of range.
    pub fn checked(v: Real) -> Result<Self, String> {
        if B::contains(v) {
            Ok(Self(v, PhantomData))
        } else {
            Err(format!("{v} is out of range, allowed {}", B::TEXT))
        }
    }

    #[inline]
    pub fn get(self) -> Real {
        self.0
    }
}

impl<'de, B: Bound> Deserialize<'de> for Ranged<B> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Real::deserialize(d)?;
        Self::checked(v).map_err(D::Error::custom)
    }
}

impl<B: Bound> Serialize for Ranged<B> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

/// Three finite numbers: a point, direction or velocity.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Finite3(pub [Real; 3]);

impl Finite3 {
    pub fn vec(self) -> Vec3 {
        Vec3::from(self.0)
    }
}

impl<'de> Deserialize<'de> for Finite3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = <[Real; 3]>::deserialize(d)?;
        if v.iter().all(|c| c.is_finite()) {
            Ok(Self(v))
        } else {
            Err(D::Error::custom(format!("{v:?} has a non-finite component, allowed finite numbers")))
        }
    }
}

impl Serialize for Finite3 {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

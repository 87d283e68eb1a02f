//! Numbers with an allowed range, checked while the scene file is read so that
//! an out-of-range value is reported at its own line and column.

use crate::{Real, Vec3};
use serde::{de::Error, Deserialize, Deserializer, Serialize, Serializer};
use std::marker::PhantomData;

/// An allowed range of a scene number or live parameter.
pub trait Bound {
    /// The range as a value (live parameters carry it, [`ParameterBound`]).
    const BOUND: ParameterBound;
    /// The range as people write it, e.g. "(0, 1]".
    const TEXT: &'static str = Self::BOUND.text();

    fn contains(v: Real) -> bool {
        Self::BOUND.contains(v)
    }
}

/// The one table of ranges: each row makes a type for `Ranged<…>` and a
/// variant of [`ParameterBound`], so the two cannot disagree.
macro_rules! bounds {
    ($($(#[$doc:meta])* $name:ident: $lo:expr, $hi:expr, lo_open $lo_open:expr, hi_open $hi_open:expr, whole $whole:expr, $text:expr;)*) => {
        $(
            $(#[$doc])*
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct $name;
            impl Bound for $name {
                const BOUND: ParameterBound = ParameterBound::$name;
            }
        )*

        /// The allowed range of a number, as a value.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum ParameterBound {
            $($(#[$doc])* $name,)*
        }

        impl ParameterBound {
            pub const ALL: &'static [ParameterBound] = &[$(ParameterBound::$name),*];

            /// The range as people write it, e.g. "(0, 1]".
            pub const fn text(self) -> &'static str {
                match self {
                    $(ParameterBound::$name => $text,)*
                }
            }

            /// The type's name (`Positive`): how a `Ranged` value names its range when serialised.
            pub const fn name(self) -> &'static str {
                match self {
                    $(ParameterBound::$name => stringify!($name),)*
                }
            }

            pub fn contains(self, v: Real) -> bool {
                let (lo, hi, lo_open, hi_open, whole): (Real, Real, bool, bool, bool) = match self {
                    $(ParameterBound::$name => ($lo, $hi, $lo_open, $hi_open, $whole),)*
                };
                let above = if lo_open { v > lo } else { v >= lo };
                let below = if hi_open { v < hi } else { v <= hi };
                v.is_finite() && above && below && (!whole || v.fract() == 0.0)
            }

            /// The range named `name` ([`Self::name`]).
            pub fn named(name: &str) -> Option<ParameterBound> {
                Self::ALL.iter().copied().find(|b| b.name() == name)
            }
        }
    };
}

bounds! {
    /// (0, ∞)
    Positive: 0.0, Real::INFINITY, lo_open true, hi_open true, whole false, "(0, inf)";
    /// [0, ∞)
    NonNegative: 0.0, Real::INFINITY, lo_open false, hi_open true, whole false, "[0, inf)";
    /// (0, 1]
    UnitInterval: 0.0, 1.0, lo_open true, hi_open false, whole false, "(0, 1]";
    /// [0, 1]
    Fraction: 0.0, 1.0, lo_open false, hi_open false, whole false, "[0, 1]";
    /// ε of Eq 3.19: [1, 4]
    SmoothingRatio: 1.0, 4.0, lo_open false, hi_open false, whole false, "[1, 4]";
    /// Poisson's ratio: [0, 0.5)
    PoissonRatio: 0.0, 0.5, lo_open false, hi_open true, whole false, "[0, 0.5)";
    /// A share of a stability limit: (0, 0.9]
    StableShare: 0.0, 0.9, lo_open true, hi_open false, whole false, "(0, 0.9]";
    /// (0, 1)
    OpenUnit: 0.0, 1.0, lo_open true, hi_open true, whole false, "(0, 1)";
    /// An angle in degrees: [0, 90)
    AcuteAngle: 0.0, 90.0, lo_open false, hi_open true, whole false, "[0, 90)";
    /// A share in percent: (0, 100]
    Percent: 0.0, 100.0, lo_open true, hi_open false, whole false, "(0, 100]";
    /// Any finite number.
    AnyFinite: Real::NEG_INFINITY, Real::INFINITY, lo_open true, hi_open true, whole false, "any finite number";
    /// An iteration count: a whole number in [1, 10000].
    IterationCount: 1.0, 10000.0, lo_open false, hi_open false, whole true, "whole numbers in [1, 10000]";
    /// A count that may be zero: a whole number in [0, 1000].
    SmallCount: 0.0, 1000.0, lo_open false, hi_open false, whole true, "whole numbers in [0, 1000]";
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

/// A newtype named after its range, so that [`crate::params::live`] finds the
/// live parameters in a serialised parameter table (TOML writes it as the bare number).
impl<B: Bound> Serialize for Ranged<B> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_newtype_struct(B::BOUND.name(), &self.0)
    }
}

/// A ranged value used only when the scene is built (an initial state, a
/// sampling choice): checked like [`Ranged`], but not a live parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Initial<B: Bound>(pub Ranged<B>);

impl<B: Bound> Initial<B> {
    pub fn new(v: Real) -> Self {
        Self(Ranged::new(v))
    }

    #[inline]
    pub fn get(self) -> Real {
        self.0.get()
    }
}

impl<'de, B: Bound> Deserialize<'de> for Initial<B> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ranged::deserialize(d).map(Self)
    }
}

impl<B: Bound> Serialize for Initial<B> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0 .0.serialize(s)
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

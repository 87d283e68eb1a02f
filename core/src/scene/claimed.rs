//! Tables whose keys are partly a struct's own and partly the registry's: a
//! material's method tables, a body's method keys, the solver's tables. The
//! struct's own fields are read by serde from the file's map, so their errors
//! keep their line and column; a key the registry claims goes to whoever
//! claims it, as it passes.

use serde::de::{DeserializeSeed, Error, MapAccess};
use serde::Deserialize;

/// The keys of a table that belong to registered methods.
pub(super) trait Claims<'de> {
    fn claims(&self, key: &str) -> bool;
    /// What else a key may be, for an unknown key's error ("a method table: a, b").
    fn listed(&self) -> String;
    /// Reads the value of the claimed `key`.
    fn take<A: MapAccess<'de>>(&mut self, key: String, map: &mut A) -> Result<(), A::Error>;
}

/// Reads the struct `B` from `map`, handing every claimed key to `claims`.
pub(super) fn read_with_claims<'de, B, A, C>(map: A, claims: &mut C) -> Result<B, A::Error>
where
    B: Deserialize<'de>,
    A: MapAccess<'de>,
    C: Claims<'de>,
{
    B::deserialize(serde::de::value::MapAccessDeserializer::new(Unclaimed { map, claims }))
}

/// A table's map with the claimed keys taken out as they pass.
struct Unclaimed<'c, A, C> {
    map: A,
    claims: &'c mut C,
}

impl<'de, A: MapAccess<'de>, C: Claims<'de>> MapAccess<'de> for Unclaimed<'_, A, C> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, seed: K) -> Result<Option<K::Value>, A::Error> {
        let mut seed = Some(seed);
        loop {
            match self.map.next_key_seed(KeySeed { seed: &mut seed, claims: &*self.claims })? {
                None => return Ok(None),
                Some(Key::Field(field)) => return Ok(Some(field)),
                Some(Key::Claimed(name)) => self.claims.take(name, &mut self.map)?,
            }
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, A::Error> {
        self.map.next_value_seed(seed)
    }
}

enum Key<F> {
    Field(F),
    Claimed(String),
}

/// Reads a key: a claimed one, or else one of the struct's fields (the field
/// seed is used only then, so it is kept for the next key until a field comes).
struct KeySeed<'s, K, C> {
    seed: &'s mut Option<K>,
    claims: &'s C,
}

impl<'de, K: DeserializeSeed<'de>, C: Claims<'de>> DeserializeSeed<'de> for KeySeed<'_, K, C> {
    type Value = Key<K::Value>;

    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        let name = String::deserialize(d)?;
        if self.claims.claims(&name) {
            return Ok(Key::Claimed(name));
        }
        let seed = self.seed.take().ok_or_else(|| D::Error::custom("a key was read twice"))?;
        seed.deserialize(serde::de::value::StringDeserializer::<D::Error>::new(name))
            .map(Key::Field)
            .map_err(|e| D::Error::custom(format!("{e}, or {}", self.claims.listed())))
    }
}

//! Keys a method adds to a scene's `[[bodies]]` table: the rigid bodies'
//! `motion`, the holds' `pinned` and `grips`, the porous regions. A method
//! declares them as one struct ([`super::Method::BODY_KEYS`]); the scene
//! reader hands it the keys its struct names and keeps the struct with the
//! body, and the method reads it back when it is built
//! ([`super::BuildContext::body_params`]). Two methods may declare the same
//! struct (elastic and cloth bodies are both held): it is read once.

use crate::params::live::Described;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::any::{Any, TypeId};
use std::fmt::Debug;

/// How to read one method's keys on a body.
#[derive(Clone, Copy)]
pub struct BodyKeys {
    type_id: fn() -> TypeId,
    fields: fn() -> &'static [&'static str],
    docs: fn() -> Vec<crate::params::live::KeyDoc>,
    read: fn(toml::Table) -> Result<Box<dyn BodyParams>, String>,
}

impl BodyKeys {
    /// The keys of the struct `T` (`#[serde(deny_unknown_fields)]`, every field defaulted).
    pub const fn of<T: Serialize + DeserializeOwned + Described + Clone + Debug + Send + Sync + 'static>() -> Self {
        Self {
            type_id: TypeId::of::<T>,
            fields: crate::params::live::serde_fields::<T>,
            docs: crate::params::live::key_docs::<T>,
            read: read_as::<T>,
        }
    }

    /// The keys it reads.
    pub fn fields(&self) -> &'static [&'static str] {
        (self.fields)()
    }

    /// Its keys with their defaults and descriptions.
    pub fn docs(&self) -> Vec<crate::params::live::KeyDoc> {
        (self.docs)()
    }

    /// Whether both read the same struct.
    pub fn same_as(&self, other: &BodyKeys) -> bool {
        (self.type_id)() == (other.type_id)()
    }

    /// Checks one key's value alone (the others at their defaults), so that
    /// its error can be placed at the key.
    pub fn check_one(&self, key: &str, value: &toml::Value) -> Result<(), String> {
        let table = toml::Table::from_iter([(key.to_string(), value.clone())]);
        (self.read)(table).map(drop)
    }

    /// Reads the struct from the keys a body gives; `read_by`: the methods that declare it.
    pub fn read(&self, table: toml::Table, read_by: Vec<&'static str>) -> Result<BodyTable, String> {
        let keys = table.keys().cloned().collect();
        Ok(BodyTable { keys, read_by, params: (self.read)(table)? })
    }
}

fn read_as<T: DeserializeOwned + Clone + Debug + Send + Sync + 'static>(
    table: toml::Table,
) -> Result<Box<dyn BodyParams>, String> {
    let params: T = toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| e.message().to_string())?;
    Ok(Box::new(params))
}

/// One method's keys on one body, read into its struct.
#[derive(Debug)]
pub struct BodyTable {
    /// The keys the body gives.
    pub keys: Vec<String>,
    /// The methods that read the struct (any of them makes the keys apply).
    pub read_by: Vec<&'static str>,
    params: Box<dyn BodyParams>,
}

impl BodyTable {
    /// The struct, if it is a `T`.
    pub fn get<T: 'static>(&self) -> Option<&T> {
        self.params.as_any().downcast_ref()
    }

    pub fn get_mut<T: 'static>(&mut self) -> Option<&mut T> {
        self.params.as_any_mut().downcast_mut()
    }
}

impl Clone for BodyTable {
    fn clone(&self) -> Self {
        Self { keys: self.keys.clone(), read_by: self.read_by.clone(), params: self.params.clone_box() }
    }
}

/// A body struct with its type erased.
trait BodyParams: Any + Debug + Send + Sync {
    fn as_any(&self) -> &dyn Any;
    fn as_any_mut(&mut self) -> &mut dyn Any;
    fn clone_box(&self) -> Box<dyn BodyParams>;
}

impl<T: Clone + Debug + Send + Sync + 'static> BodyParams for T {
    fn as_any(&self) -> &dyn Any {
        self
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }

    fn clone_box(&self) -> Box<dyn BodyParams> {
        Box::new(self.clone())
    }
}

//! The shape check of a request payload: a map whose keys are field names. Serde's derived
//! structs also take a sequence (`[0.05, 1200]`) or integer keys (`{0: 0.05}`) as positional
//! fields, which would skip the named-field and unknown-field checks the contract promises, so
//! a request is walked once as a map of named fields before it is read as its message.

use std::fmt;

use serde::de::{self, Deserialize, Deserializer, IgnoredAny, MapAccess, Visitor};

/// The word both shape refusals carry, so the caller can tell them from syntax errors.
pub(super) const POSITIONAL: &str = "positional";

/// The request's top level, read only for its shape: every key a string, values skipped.
pub(super) struct NamedFields;

/// One key, refused unless it is a string.
struct FieldName;

impl<'de> Deserialize<'de> for FieldName {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_str(FieldNameVisitor)
    }
}

struct FieldNameVisitor;

impl Visitor<'_> for FieldNameVisitor {
    type Value = FieldName;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a field name (a string key; positional keys are refused)")
    }

    fn visit_str<E: de::Error>(self, _: &str) -> Result<FieldName, E> {
        Ok(FieldName)
    }
}

impl<'de> Deserialize<'de> for NamedFields {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(NamedFieldsVisitor)
    }
}

struct NamedFieldsVisitor;

impl<'de> Visitor<'de> for NamedFieldsVisitor {
    type Value = NamedFields;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a map with named fields (positional arrays are refused)")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<NamedFields, A::Error> {
        while map.next_key::<FieldName>()?.is_some() {
            map.next_value::<IgnoredAny>()?;
        }
        Ok(NamedFields)
    }
}

//! Damper elements from their tables: each model's table builds itself
//! (`schema::DamperSpec::build`, registered in `schema::damper_types!`).

use crate::element::DamperElement;
use crate::error::Result;
use crate::scenario::schema::DamperSpec;
use std::sync::Arc;

/// Builds a damper element from its table; `path` names the table in errors.
pub fn damper(d: &DamperSpec, path: &str) -> Result<Arc<dyn DamperElement>> {
    d.build(path)
}

//! Physical constraints of a maglev parameter set that span several parameters (checked by
//! the scene, the sweep specs and the commands before any run).

use super::{Derived, Params, Variant};
use crate::error::{Error, Result};

/// Physical constraints that span several parameters; `field` names the value that set ka
/// (or the varied parameter) in errors.
pub fn check_model(p: &Params, variant: Variant, field: &str) -> Result<()> {
    let d = Derived::new(p);
    let ka = p.get("ka")?;
    if d.me <= 0.0 {
        return Err(Error::OutOfRange {
            field: field.into(),
            value: format!("ka = {ka}"),
            allowed: format!(
                "ka > -m1/ki = {:.6} A s^2/m (the apparent frame mass m1 + ki*ka must stay positive)",
                -p.get("m1")? / d.ki
            ),
        });
    }
    if variant == Variant::Full && ka < 0.0 {
        return Err(Error::OutOfRange {
            field: field.into(),
            value: format!("ka = {ka}"),
            allowed: "ka >= 0 for model = \"full\" (MODEL.md §2.6)".into(),
        });
    }
    Ok(())
}

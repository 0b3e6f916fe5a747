//! Physical constraints of a maglev parameter set that span several parameters (checked by
//! the scene, the sweep specs and the commands before any run).

use super::{Params, Variant};
use crate::error::{Error, Result};

/// Physical constraints that span several parameters; `field` names the value that set ka
/// (or the varied parameter) in errors. The apparent mass `Me` and the current gain `ki`
/// come from the model files' `[derived]` group.
pub fn check_model(p: &Params, variant: Variant, field: &str) -> Result<()> {
    let ka = p.get("ka")?;
    if p.derived("Me") <= 0.0 {
        return Err(Error::OutOfRange {
            field: field.into(),
            value: format!("ka = {ka}"),
            allowed: format!(
                "ka > -m1/ki = {:.6} A s^2/m (the apparent frame mass m1 + ki*ka must stay positive)",
                -p.get("m1")? / p.derived("ki")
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

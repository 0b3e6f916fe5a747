//! `vary`: one curve or series per value of a model parameter, shared by the kinds that draw
//! families (time responses, amplitude-frequency curves).

use super::axis::{param_at, symbol};
use crate::analysis::hopf::hopf;
use crate::error::{Error, Result};
use crate::model::{check_model, check_range, param_index, Model, Params, Variant};
use serde::{Deserialize, Serialize};

/// One series per value of a parameter: `vary = { param = "kd", values = [...] }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vary {
    /// Parameter name (see `maglev-bif model show NAME`).
    pub param: String,
    /// Values, in the parameter's unit (offsets when `relative_to` is set).
    pub values: Vec<f64>,
    /// `"kd_crit"`: the values are offsets from the critical velocity gain computed by the
    /// stability analysis (the generic Hopf finder, MODEL.md §5) for the scene's other
    /// parameters (needs param = "kd").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relative_to: Option<Reference>,
}

/// A computed reference value for [`Vary::relative_to`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reference {
    /// The Hopf value of kd where D3 = 0.
    KdCrit,
}

/// The parameter sets of a family with their legend labels (`None` for a lone set).
pub type Family = Vec<(Vec<f64>, Option<String>)>;

impl Vary {
    /// Checks the name against `model`, the number of values (1..=`max`) and each resolved
    /// value against the parameter's range (`maglev`: also the suspension's constraints);
    /// errors name `{field}.param`, `{field}.values[k]`.
    pub fn validate(
        &self,
        field: &str,
        model: &Model,
        base: &[f64],
        maglev: Option<(&Params, Variant)>,
        max: usize,
    ) -> Result<()> {
        let i = param_at(field, model, &self.param)?;
        if self.relative_to == Some(Reference::KdCrit) && self.param != "kd" {
            return Err(Error::invalid(
                format!("{field}.relative_to"),
                format!("\"kd_crit\" needs param = \"kd\", not \"{}\"", self.param),
            ));
        }
        check_range(
            &format!("{field}.values (count)"),
            self.values.len() as f64,
            1.0,
            max as f64,
        )?;
        let spec = &model.params()[i];
        for (k, (x, _)) in self.resolved(model, base)?.into_iter().enumerate() {
            let at = format!("{field}.values[{k}]");
            check_range(
                &format!("{at} ({} = {x})", self.param),
                x,
                spec.min,
                spec.max,
            )?;
            if let (Some((params, variant)), Ok(j)) = (maglev, param_index(&self.param)) {
                check_model(&params.with(j, x), variant, &at)?;
            }
        }
        Ok(())
    }

    /// The absolute parameter values with their legend labels (`base`: the values of
    /// `model` that the family starts from).
    pub fn resolved(&self, model: &Model, base: &[f64]) -> Result<Vec<(f64, String)>> {
        let p = &self.param;
        let Some(Reference::KdCrit) = self.relative_to else {
            return Ok(self
                .values
                .iter()
                .map(|&v| (v, format!("{p} = {}", short(v))))
                .collect());
        };
        let origin = hopf(model, base, model.param_index("kd")?)
            .ok()
            .flatten()
            .map(|h| h.value)
            .ok_or_else(|| {
                Error::invalid(
                    "plot.vary.relative_to",
                    "these parameters have no kd_crit (see `maglev-bif stability`)",
                )
            })?;
        Ok(self
            .values
            .iter()
            .map(|&d| {
                let rel = match d {
                    d if d > 0.0 => format!("kd_crit + {d}"),
                    d if d < 0.0 => format!("kd_crit - {}", -d),
                    _ => "kd_crit".to_string(),
                };
                (origin + d, format!("kd = {rel} = {:.4}", origin + d))
            })
            .collect())
    }

    /// The figure text of a label of [`resolved`](Self::resolved): the parameter as its
    /// math symbol and the value with its unit in `model` ("kd = 20" -> "$k_d$ = 20 A s/m").
    pub fn legend(&self, model: &Model, label: &str) -> String {
        let unit = model
            .param_index(&self.param)
            .map_or("", |i| model.params()[i].unit.as_str());
        let body = label
            .strip_prefix(&format!("{} = ", self.param))
            .unwrap_or(label)
            .replace("kd_crit", "$k_{d,crit}$");
        let unit = if unit == "-" || unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        format!("{} = {body}{unit}", symbol(&self.param))
    }

    /// The parameter values of the family with their legend labels.
    pub fn sets(&self, model: &Model, base: &[f64]) -> Result<Family> {
        let i = model.param_index(&self.param)?;
        Ok(self
            .resolved(model, base)?
            .into_iter()
            .map(|(x, l)| {
                let mut v = base.to_vec();
                v[i] = x;
                (v, Some(l))
            })
            .collect())
    }
}

/// The family of `vary` over `model` from values `base`, or the base set alone.
pub fn family(vary: Option<&Vary>, model: &Model, base: &[f64]) -> Result<Family> {
    match vary {
        None => Ok(vec![(base.to_vec(), None)]),
        Some(v) => v.sets(model, base),
    }
}

/// A short legend number: exponent form for large or tiny magnitudes (1.5e6, not 1500000).
fn short(v: f64) -> String {
    crate::number::shortest(v, 1e-3..1e5)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: kd_crit = -3.150358 A s/m for the default set (MODEL.md §7.1) and labels by hand.
    #[test]
    fn resolves_offsets_from_kd_crit_and_names_bad_fields() {
        let params = Params::default();
        let model = Variant::Linearized.model();
        let base = params.values_for(model);
        let maglev = Some((&params, Variant::Linearized));
        let v = Vary {
            param: "kd".into(),
            values: vec![-0.5, 0.0],
            relative_to: Some(Reference::KdCrit),
        };
        let r = v.resolved(model, &base).unwrap();
        assert!((r[0].0 - (-3.650358)).abs() < 1e-5, "{}", r[0].0);
        assert_eq!(r[1].1, "kd = kd_crit = -3.1504");
        assert_eq!(
            v.legend(model, &r[1].1),
            "$k_d$ = $k_{d,crit}$ = -3.1504 A s/m"
        );
        let k1 = Vary {
            param: "k1".into(),
            values: vec![1.5e6],
            relative_to: None,
        };
        assert_eq!(k1.resolved(model, &base).unwrap()[0].1, "k1 = 1.5e6");
        let bad = Vary {
            param: "kq".into(),
            values: vec![1.0],
            relative_to: None,
        };
        let e = bad
            .validate("plot.vary", model, &base, maglev, 4)
            .unwrap_err();
        assert!(e.to_string().contains("plot.vary.param = kq"), "{e}");
        let bad = Vary {
            param: "kp".into(),
            values: vec![1.0, -5.0],
            relative_to: None,
        };
        let e = bad
            .validate("plot.vary", model, &base, maglev, 4)
            .unwrap_err();
        assert!(e.to_string().contains("plot.vary.values[1]"), "{e}");
        let bad = Vary {
            param: "ka".into(),
            values: vec![-0.5],
            relative_to: None,
        };
        let e = bad
            .validate("plot.vary", model, &base, maglev, 4)
            .unwrap_err();
        assert!(e.to_string().contains("plot.vary.values[0]"), "{e}");
    }
}

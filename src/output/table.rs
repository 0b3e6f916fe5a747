//! `Table`: named columns with units, the raw data written as CSV beside every figure.

use crate::model::PARAMS;

/// One column: a name, a unit, a long name and its values (all columns of a table have equal
/// length).
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Column name, e.g. "kp".
    pub name: String,
    /// Unit, e.g. "A/m" ("-" for dimensionless or categorical codes).
    pub unit: String,
    /// What the column holds, in words (the data file's `long_name`).
    pub long_name: String,
    /// Values; NaN is written as an empty cell.
    pub values: Vec<f64>,
}

impl Column {
    /// The CSV header cell: the name as an identifier with the unit appended, e.g.
    /// `kp_A_per_m`, `lle_per_s`, `D3_kg6_per_s6`; no suffix for dimensionless columns.
    pub fn header(&self) -> String {
        let name = identifier(&self.name);
        match unit_suffix(&self.unit) {
            Some(u) => format!("{name}_{u}"),
            None => name,
        }
    }
}

/// Named columns of equal length, plus notes that explain them (written as attributes of the
/// data file, not into the CSV).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Sentences about the columns (legend of codes, protocol).
    pub notes: Vec<String>,
    /// The columns.
    pub columns: Vec<Column>,
}

impl Table {
    /// Adds a column; its long name is the parameter's meaning for a model parameter, else
    /// the name (see [`Table::long_name`]). Returns `self` for chaining.
    pub fn with(mut self, name: &str, unit: &str, values: Vec<f64>) -> Table {
        let long_name = PARAMS
            .iter()
            .find(|p| p.name == name)
            .map_or(name.to_string(), |p| p.doc.to_string());
        self.columns.push(Column {
            name: name.into(),
            unit: unit.into(),
            long_name,
            values,
        });
        self
    }

    /// Sets the long name of the last column added; returns `self` for chaining.
    pub fn long_name(mut self, text: &str) -> Table {
        if let Some(c) = self.columns.last_mut() {
            c.long_name = text.into();
        }
        self
    }

    /// The CSV text: exactly one header line of [`Column::header`] cells (made unique), then
    /// one row per index, so that `numpy.genfromtxt(f, delimiter=',', names=True)` and
    /// `pandas.read_csv(f)` read it as it is. Values use Rust's shortest round-trip
    /// formatting, so the CSV reproduces the data exactly.
    pub fn to_csv(&self) -> String {
        let mut out = Vec::new();
        self.write_csv(&mut out).expect("writing into memory");
        String::from_utf8(out).expect("the CSV is ASCII")
    }

    /// Writes [`Table::to_csv`]'s text into `w` row by row (a large table is never held as
    /// text).
    ///
    /// # Errors
    /// Those of `w`.
    pub fn write_csv(&self, w: &mut dyn std::io::Write) -> std::io::Result<()> {
        let mut line = unique(self.columns.iter().map(Column::header)).join(",");
        line.push('\n');
        w.write_all(line.as_bytes())?;
        let rows = self
            .columns
            .iter()
            .map(|c| c.values.len())
            .max()
            .unwrap_or(0);
        for r in 0..rows {
            line.clear();
            for (k, c) in self.columns.iter().enumerate() {
                if k > 0 {
                    line.push(',');
                }
                match c.values.get(r) {
                    Some(v) if v.is_finite() => line.push_str(&number(*v)),
                    _ => {}
                }
            }
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        Ok(())
    }
}

/// `text` as an identifier: every run of characters other than ASCII letters, digits and
/// '_' becomes one '_', none at either end; "-" is dropped and "1/x" reads "per_x".
pub fn identifier(text: &str) -> String {
    let mut out = String::new();
    for c in text.chars() {
        if c.is_ascii_alphanumeric() || c == '_' {
            out.push(c);
        } else if !out.ends_with('_') {
            out.push('_');
        }
    }
    let out = out.trim_matches('_');
    if out.is_empty() {
        "value".into()
    } else {
        out.into()
    }
}

/// The unit as a name suffix ("A/m" -> "A_per_m", "kg^6/s^6" -> "kg6_per_s6", "1/s" ->
/// "per_s"); `None` for dimensionless ("-" or empty).
fn unit_suffix(unit: &str) -> Option<String> {
    let unit = unit.trim();
    if unit.is_empty() || unit == "-" {
        return None;
    }
    let spelled = unit.replace('^', "").replace('/', " per ");
    let spelled = spelled
        .strip_prefix("1 per ")
        .map_or(spelled.clone(), |s| format!("per {s}"));
    Some(identifier(&spelled))
}

/// `names` with a numeric suffix `_2`, `_3`, ... on repeats.
pub fn unique(names: impl IntoIterator<Item = String>) -> Vec<String> {
    let mut seen = std::collections::HashSet::<String>::new();
    let mut out = Vec::new();
    for n in names {
        let mut name = n.clone();
        let mut k = 1;
        while seen.contains(&name) {
            k += 1;
            name = format!("{n}_{k}");
        }
        seen.insert(name.clone());
        out.push(name);
    }
    out
}

/// Shortest round-trip text of `v`, in exponent form for very large or small magnitudes.
fn number(v: f64) -> String {
    crate::number::shortest(v, 1e-6..1e16)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the CSV text written out by hand.
    #[test]
    fn csv_has_one_header_line_with_units_and_empty_nan_cells() {
        let t = Table {
            notes: vec!["code 0 = ok".into()],
            columns: vec![],
        }
        .with("t", "s", vec![0.0, 0.5])
        .with("x", "m", vec![1e-3, f64::NAN])
        .with("code", "-", vec![1.0, 2.0]);
        assert_eq!(t.to_csv(), "t_s,x_m,code\n0,0.001,1\n0.5,,2\n");
    }

    /// Oracle: the header cells spelled out by hand for every unit the tool writes.
    #[test]
    fn header_cells_spell_the_unit() {
        let cases = [
            ("kp", "A/m", "kp_A_per_m"),
            ("kd", "A s/m", "kd_A_s_per_m"),
            ("ka", "A s^2/m", "ka_A_s2_per_m"),
            ("lle", "1/s", "lle_per_s"),
            ("lle_tau", "1/tau", "lle_tau_per_tau"),
            ("D3", "kg^6/s^6", "D3_kg6_per_s6"),
            ("frame_x (kd = -3.2)", "mm", "frame_x_kd_3_2_mm"),
            ("ic", "-", "ic"),
        ];
        for (name, unit, want) in cases {
            let t = Table::default().with(name, unit, vec![]);
            assert_eq!(t.columns[0].header(), want);
        }
        assert_eq!(
            unique(["a".into(), "a".into(), "a_2".into()]),
            ["a", "a_2", "a_2_2"]
        );
    }

    /// Oracle: the parameter table's own text for kp.
    #[test]
    fn parameter_columns_take_the_parameter_meaning_as_long_name() {
        let t = Table::default()
            .with("kp", "A/m", vec![])
            .with("ok", "-", vec![])
            .long_name("bounded instances");
        let kp = PARAMS.iter().find(|p| p.name == "kp").unwrap();
        assert_eq!(t.columns[0].long_name, kp.doc);
        assert_eq!(t.columns[1].long_name, "bounded instances");
    }
}

//! `Table`: named columns with units, the raw data written as CSV beside every figure.

/// One column: a name, a unit and its values (all columns of a table have equal length).
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Column name, e.g. "kp".
    pub name: String,
    /// Unit, e.g. "A/m" ("-" for dimensionless or categorical codes).
    pub unit: String,
    /// Values; NaN is written as an empty cell.
    pub values: Vec<f64>,
}

/// Named columns of equal length, plus comment lines written before the header.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Lines written as `# ...` before the header (legend of codes, notes).
    pub notes: Vec<String>,
    /// The columns.
    pub columns: Vec<Column>,
}

impl Table {
    /// Adds a column; returns `self` for chaining.
    pub fn with(mut self, name: &str, unit: &str, values: Vec<f64>) -> Table {
        self.columns.push(Column {
            name: name.into(),
            unit: unit.into(),
            values,
        });
        self
    }

    /// The CSV text: `# notes`, a header `name [unit],...`, then one row per index.
    /// Values use Rust's shortest round-trip formatting, so the CSV reproduces the data
    /// exactly.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        for n in &self.notes {
            out.push_str("# ");
            out.push_str(n);
            out.push('\n');
        }
        let header: Vec<String> = self
            .columns
            .iter()
            .map(|c| format!("{} [{}]", c.name, c.unit))
            .collect();
        out.push_str(&header.join(","));
        out.push('\n');
        let rows = self
            .columns
            .iter()
            .map(|c| c.values.len())
            .max()
            .unwrap_or(0);
        for r in 0..rows {
            let cells: Vec<String> = self
                .columns
                .iter()
                .map(|c| match c.values.get(r) {
                    Some(v) if v.is_finite() => number(*v),
                    _ => String::new(),
                })
                .collect();
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        out
    }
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
    fn csv_has_notes_header_units_and_empty_nan_cells() {
        let t = Table {
            notes: vec!["code 0 = ok".into()],
            columns: vec![],
        }
        .with("t", "s", vec![0.0, 0.5])
        .with("x", "m", vec![1e-3, f64::NAN]);
        assert_eq!(t.to_csv(), "# code 0 = ok\nt [s],x [m]\n0,0.001\n0.5,\n");
    }
}

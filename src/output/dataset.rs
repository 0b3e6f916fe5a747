//! `Dataset`: the self-describing data of a figure in xarray's model: named variables over
//! named dimensions, a coordinate variable per dimension, units and long names on every
//! variable and the scene as attributes. Encoded by [`crate::output::zarr_store`].

use super::table::{identifier, unique, Table};
use serde_json::{Map, Value};

/// The values of a variable, in C order.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// 64-bit floats (NaN where there is no value).
    F64(Vec<f64>),
    /// Unsigned 32-bit counts.
    U32(Vec<u32>),
    /// The 64-bit floats of column `k` of the figure's table, written from the table rather
    /// than copied (a grid's data file holds the table's columns; see
    /// [`Dataset::from_grid`]).
    Column(usize),
}

/// One array: its dimensions (outermost first), values and attributes.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Name (an identifier); a 1-D variable named after its dimension is that dimension's
    /// coordinate.
    pub name: String,
    /// Dimension names, outermost first.
    pub dims: Vec<String>,
    /// Length of each dimension.
    pub shape: Vec<usize>,
    /// `shape.iter().product()` values, C order.
    pub values: Values,
    /// `units`, `long_name` and any others.
    pub attrs: Map<String, Value>,
}

impl Variable {
    /// A variable with `units` (dimensionless "-" is written as "1", as CF does) and
    /// `long_name` attributes.
    pub fn new(
        name: &str,
        dims: &[&str],
        shape: &[usize],
        values: Values,
        unit: &str,
        long_name: &str,
    ) -> Variable {
        let mut attrs = Map::new();
        let unit = if unit == "-" || unit.is_empty() {
            "1"
        } else {
            unit
        };
        attrs.insert("units".into(), unit.into());
        attrs.insert("long_name".into(), long_name.into());
        Variable {
            name: name.into(),
            dims: dims.iter().map(|d| d.to_string()).collect(),
            shape: shape.to_vec(),
            values,
            attrs,
        }
    }
}

/// Variables and global attributes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Dataset {
    /// The arrays, coordinates included.
    pub variables: Vec<Variable>,
    /// Global attributes (scene settings, parameters, notes).
    pub attrs: Map<String, Value>,
}

impl Dataset {
    /// A table's columns as 1-D variables over one dimension: the first column when its
    /// values are finite and strictly increasing (a time axis, a swept parameter), which
    /// becomes the coordinate; otherwise a dimension `row` with the row number as coordinate.
    /// The table's notes become the attribute `notes`.
    pub fn from_table(table: &Table) -> Dataset {
        let names = column_names(table);
        let first = table.columns.first();
        let rows = table
            .columns
            .iter()
            .map(|c| c.values.len())
            .max()
            .unwrap_or(0);
        let increasing = first.is_some_and(|c| {
            c.values.len() == rows
                && c.values.iter().all(|v| v.is_finite())
                && c.values.windows(2).all(|w| w[0] < w[1])
        });
        let mut ds = Dataset::default();
        let dim = if increasing {
            names[0].clone()
        } else {
            let index = (0..rows).map(|r| r as f64).collect();
            ds.variables.push(Variable::new(
                "row",
                &["row"],
                &[rows],
                Values::F64(index),
                "1",
                "row number of the CSV table",
            ));
            "row".into()
        };
        for (c, name) in table.columns.iter().zip(&names) {
            let mut values = c.values.clone();
            values.resize(rows, f64::NAN);
            ds.variables.push(Variable::new(
                name,
                &[&dim],
                &[rows],
                Values::F64(values),
                &c.unit,
                &c.long_name,
            ));
        }
        ds.add_notes("notes", &table.notes);
        ds
    }

    /// A table over a `nx` x `ny` grid (rows ordered by y, then x; the first two columns the
    /// x and y values) as variables over the dimensions (y, x), named after those columns,
    /// with 1-D coordinates. The table's notes become the attribute `notes`. The grids
    /// refer to the table's columns ([`Values::Column`]), so the data file of a large map
    /// costs no second copy of its values.
    ///
    /// # Panics
    /// If the table has fewer than two columns or a column does not hold `nx * ny` values
    /// (a builder's bug).
    pub fn from_grid(table: &Table, nx: usize, ny: usize) -> Dataset {
        let names = column_names(table);
        let (cx, cy) = (&table.columns[0], &table.columns[1]);
        assert!(table.columns.iter().all(|c| c.values.len() == nx * ny));
        let xs: Vec<f64> = cx.values[..nx].to_vec();
        let ys: Vec<f64> = (0..ny).map(|j| cy.values[j * nx]).collect();
        let (dx, dy) = (names[0].as_str(), names[1].as_str());
        let mut ds = Dataset::default();
        ds.variables.push(Variable::new(
            dx,
            &[dx],
            &[nx],
            Values::F64(xs),
            &cx.unit,
            &cx.long_name,
        ));
        ds.variables.push(Variable::new(
            dy,
            &[dy],
            &[ny],
            Values::F64(ys),
            &cy.unit,
            &cy.long_name,
        ));
        for (k, (c, name)) in table.columns.iter().zip(&names).enumerate().skip(2) {
            ds.variables.push(Variable::new(
                name,
                &[dy, dx],
                &[ny, nx],
                Values::Column(k),
                &c.unit,
                &c.long_name,
            ));
        }
        ds.add_notes("notes", &table.notes);
        ds
    }

    /// Sets attribute `key` to `notes` (a list of sentences) unless there are none.
    pub fn add_notes(&mut self, key: &str, notes: &[String]) {
        if !notes.is_empty() {
            let list = notes.iter().map(|n| Value::from(n.as_str())).collect();
            self.attrs.insert(key.into(), Value::Array(list));
        }
    }

    /// The names of the variables, in order.
    pub fn names(&self) -> Vec<&str> {
        self.variables.iter().map(|v| v.name.as_str()).collect()
    }
}

/// The table's column names as unique identifiers (the CSV headers without their units).
fn column_names(table: &Table) -> Vec<String> {
    unique(table.columns.iter().map(|c| identifier(&c.name)))
}

/// The resolved scene (TOML) as flat attributes: every leaf under its dotted path
/// (`params.kp`, `plot.x.range`, `provenance.backend_used`), arrays as lists; parameters get
/// their unit under `<path>.units`. The whole text is kept under `scene`.
pub fn scene_attrs(resolved: &str) -> Map<String, Value> {
    let mut attrs = Map::new();
    if let Ok(table) = resolved.parse::<toml::Table>() {
        for (k, v) in &table {
            flatten(k, v, &mut attrs);
        }
    }
    for p in crate::model::PARAMS {
        attrs.insert(format!("params.{}.units", p.name), p.unit.into());
    }
    attrs.insert("scene".into(), resolved.into());
    attrs
}

fn flatten(path: &str, v: &toml::Value, out: &mut Map<String, Value>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                flatten(&format!("{path}.{k}"), v, out);
            }
        }
        other => {
            out.insert(path.into(), json(other));
        }
    }
}

fn json(v: &toml::Value) -> Value {
    match v {
        toml::Value::String(s) => s.as_str().into(),
        toml::Value::Integer(i) => (*i).into(),
        toml::Value::Float(f) => {
            serde_json::Number::from_f64(*f).map_or(Value::Null, Value::Number)
        }
        toml::Value::Boolean(b) => (*b).into(),
        toml::Value::Datetime(d) => d.to_string().into(),
        toml::Value::Array(a) => Value::Array(a.iter().map(json).collect()),
        toml::Value::Table(t) => {
            Value::Object(t.iter().map(|(k, v)| (k.clone(), json(v))).collect())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the table written by hand and the expected layout worked out by hand.
    #[test]
    fn increasing_first_column_becomes_the_coordinate() {
        let t = Table::default().with("t", "s", vec![0.0, 1.0]).with(
            "gap (kd = 1)",
            "mm",
            vec![3.0, f64::NAN],
        );
        let ds = Dataset::from_table(&t);
        assert_eq!(ds.names(), ["t", "gap_kd_1"]);
        assert_eq!(ds.variables[1].dims, ["t"]);
        assert_eq!(ds.variables[1].attrs["units"], "mm");
        let t = Table::default().with("curve", "-", vec![1.0, 0.0]);
        let ds = Dataset::from_table(&t);
        assert_eq!(ds.names(), ["row", "curve"]);
        assert_eq!(ds.variables[1].attrs["units"], "1");
    }

    /// Oracle: a 3 x 2 grid laid out by hand (rows by y, then x).
    #[test]
    fn grid_tables_become_two_dimensional() {
        let t = Table::default()
            .with("kp", "A/m", vec![1.0, 2.0, 3.0, 1.0, 2.0, 3.0])
            .with("kd", "A s/m", vec![5.0, 5.0, 5.0, 6.0, 6.0, 6.0])
            .with("lle", "1/s", (0..6).map(f64::from).collect());
        let ds = Dataset::from_grid(&t, 3, 2);
        assert_eq!(ds.variables[0].values, Values::F64(vec![1.0, 2.0, 3.0]));
        assert_eq!(ds.variables[1].values, Values::F64(vec![5.0, 6.0]));
        assert_eq!(ds.variables[2].dims, ["kd", "kp"]);
        assert_eq!(ds.variables[2].values, Values::Column(2));
        assert_eq!(ds.variables[2].shape, [2, 3]);
    }

    /// Oracle: the dotted paths of a small TOML text written by hand.
    #[test]
    fn scene_attributes_are_flat_dotted_paths() {
        let a =
            scene_attrs("title = 't'\n[params]\nkp = 7600.0\n[plot]\nx = { range = [1.0, 2.0] }\n");
        assert_eq!(a["title"], "t");
        assert_eq!(a["params.kp"], 7600.0);
        assert_eq!(a["params.kp.units"], "A/m");
        assert_eq!(a["plot.x.range"], serde_json::json!([1.0, 2.0]));
        assert!(a["scene"].as_str().unwrap().contains("kp = 7600.0"));
    }
}

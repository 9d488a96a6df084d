//! Input tables (CSV with a header row): pose tables and design tables of CLI.md, read with
//! errors that name the file, row and column.

use crate::design::{Design, Var};
use crate::error::TableError;
use crate::kinematics::Pose;
use std::path::Path;

/// Columns of a pose table.
pub const POSE_COLUMNS: [&str; 6] = ["x", "y", "z", "theta", "psi", "phi"];
/// Required columns of a design table.
pub const DESIGN_COLUMNS: [&str; 6] = ["h", "beta", "psi", "l", "r_b", "alpha"];
/// Optional columns of a design table.
pub const DESIGN_OPTIONAL: [&str; 2] = ["r_a", "lambda_max"];

/// A table as header and rows of strings.
pub struct Table {
    pub file: String,
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Read a CSV file.
    pub fn read(path: &Path) -> Result<Table, TableError> {
        let file = path.display().to_string();
        let io = |source| TableError::Io {
            file: file.clone(),
            source,
        };
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .flexible(true)
            .comment(Some(b'#'))
            .from_path(path)
            .map_err(io)?;
        let header: Vec<String> = rdr
            .headers()
            .map_err(io)?
            .iter()
            .map(|h| h.to_string())
            .collect();
        let mut rows = Vec::new();
        for (k, rec) in rdr.records().enumerate() {
            let rec = rec.map_err(|error| TableError::BadRecord {
                file: file.clone(),
                row: k + 1,
                error,
            })?;
            if rec.len() != header.len() {
                return Err(TableError::RowLength {
                    file: file.clone(),
                    row: k + 1,
                    fields: rec.len(),
                    header: header.len(),
                });
            }
            rows.push(rec.iter().map(|s| s.to_string()).collect());
        }
        Ok(Table { file, header, rows })
    }

    fn check_header(&self, required: &[&str], optional: &[&str]) -> Result<(), TableError> {
        let expected = required
            .iter()
            .chain(optional)
            .copied()
            .collect::<Vec<_>>()
            .join(",");
        for c in required {
            if !self.header.iter().any(|h| h == c) {
                return Err(TableError::MissingColumn {
                    file: self.file.clone(),
                    column: c.to_string(),
                    expected,
                });
            }
        }
        for h in &self.header {
            if !required.contains(&h.as_str()) && !optional.contains(&h.as_str()) {
                return Err(TableError::UnknownColumn {
                    file: self.file.clone(),
                    column: h.clone(),
                    expected,
                });
            }
        }
        Ok(())
    }

    fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The number in row `r` (0-based), column `name`, finite.
    fn number(&self, r: usize, name: &str) -> Result<Option<f64>, TableError> {
        let Some(c) = self.column(name) else {
            return Ok(None);
        };
        let text = &self.rows[r][c];
        let bad = |reason: String| TableError::BadField {
            file: self.file.clone(),
            row: r + 1,
            column: name.to_string(),
            reason,
        };
        let v: f64 = text
            .parse()
            .map_err(|_| bad(format!("`{text}` is not a number")))?;
        if !v.is_finite() {
            return Err(bad(format!("`{text}` is not a finite number")));
        }
        Ok(Some(v))
    }
}

/// Read a pose table (mm, degrees).
pub fn read_poses(path: &Path) -> Result<(Table, Vec<Pose>), TableError> {
    let t = Table::read(path)?;
    t.check_header(&POSE_COLUMNS, &[])?;
    let mut poses = Vec::with_capacity(t.rows.len());
    for r in 0..t.rows.len() {
        let mut v = [0.0; 6];
        for (k, c) in POSE_COLUMNS.iter().enumerate() {
            v[k] = t.number(r, c)?.expect("checked header");
        }
        poses.push(Pose::from_degrees(v[0], v[1], v[2], v[3], v[4], v[5]));
    }
    Ok((t, poses))
}

/// Read a design table; `base` gives r_a and lambda_max where the table has no such columns.
/// Rows are returned as designs; their validity (Design::validate) is the caller's to report
/// per row.
pub fn read_designs(path: &Path, base: &Design) -> Result<(Table, Vec<Design>), TableError> {
    let t = Table::read(path)?;
    t.check_header(&DESIGN_COLUMNS, &DESIGN_OPTIONAL)?;
    let mut designs = Vec::with_capacity(t.rows.len());
    for r in 0..t.rows.len() {
        let mut d = *base;
        for v in Var::ALL {
            d.set(v, t.number(r, v.name())?.expect("checked header"));
        }
        if let Some(x) = t.number(r, "r_a")? {
            d.r_a = x;
        }
        if let Some(x) = t.number(r, "lambda_max")? {
            d.lambda_max = x;
        }
        designs.push(d);
    }
    Ok((t, designs))
}

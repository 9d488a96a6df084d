//! Input tables (CSV with a header row): pose tables and design tables of docs/formats.md, read with
//! errors that name the file, row and column. [`PoseTable`] and [`DesignTable`] read a table
//! in chunks of rows (memory bounded by the chunk, not the table); [`read_poses`] and
//! [`read_designs`] read a whole table.
//!
//! Every number must be finite; pose coordinates are bounded by [`MAX_POSE_MM`] and pose angles
//! by [`MAX_POSE_DEG`], so that no computation on them overflows. A header must not name a
//! column twice.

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
/// Result columns that commands write beside a design table (`geaf --designs`, `pareto`'s
/// front.csv): a design table may carry them, so that every table a command writes loads
/// again; they are not read.
pub const DESIGN_RESULTS: [&str; 5] = [
    "feasible",
    "geaf",
    "violations",
    "volume_m3",
    "volume_accurate_m3",
];
/// Largest |x|, |y|, |z| of a pose (mm): [`crate::design::MAX_LENGTH_MM`].
pub const MAX_POSE_MM: f64 = crate::design::MAX_LENGTH_MM;
/// Largest |theta|, |psi|, |phi| of a pose (degrees).
pub const MAX_POSE_DEG: f64 = 360.0;

/// Why the value `v` of pose component `k` (in [`POSE_COLUMNS`] order) cannot be used, if it
/// cannot: not finite, or beyond [`MAX_POSE_MM`] / [`MAX_POSE_DEG`].
pub fn pose_component_error(k: usize, v: f64) -> Option<String> {
    let (limit, unit) = if k < 3 {
        (MAX_POSE_MM, "mm")
    } else {
        (MAX_POSE_DEG, "degrees")
    };
    if !v.is_finite() {
        Some(format!("`{v}` is not a finite number"))
    } else if v.abs() > limit {
        Some(format!("{v} is beyond the limit of +-{limit} {unit}"))
    } else {
        None
    }
}

/// A table as header and rows of strings.
pub struct Table {
    pub file: String,
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Read a CSV file.
    pub fn read(path: &Path) -> Result<Table, TableError> {
        let mut r = TableReader::open(path)?;
        let mut rows = Vec::new();
        let mut chunk = Vec::new();
        while r.next_rows(1 << 16, &mut chunk)? > 0 {
            rows.extend(
                chunk
                    .iter()
                    .map(|rec| rec.iter().map(String::from).collect()),
            );
        }
        Ok(Table {
            file: r.file,
            header: r.header,
            rows,
        })
    }
}

/// A CSV table read row by row: the header first, then the records in chunks.
pub struct TableReader {
    file: String,
    header: Vec<String>,
    rdr: csv::Reader<std::fs::File>,
    /// Rows read so far.
    rows: usize,
}

impl TableReader {
    /// Open a CSV file and read its header (a column named twice is an error).
    pub fn open(path: &Path) -> Result<TableReader, TableError> {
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
        for (k, h) in header.iter().enumerate() {
            if header[..k].contains(h) {
                return Err(TableError::DuplicateColumn {
                    file: file.clone(),
                    column: h.clone(),
                });
            }
        }
        Ok(TableReader {
            file,
            header,
            rdr,
            rows: 0,
        })
    }

    /// The file name, as in error messages.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The header row.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Read up to `max` rows into `out` (cleared first); returns how many (0 at the end).
    pub fn next_rows(
        &mut self,
        max: usize,
        out: &mut Vec<csv::StringRecord>,
    ) -> Result<usize, TableError> {
        out.clear();
        while out.len() < max {
            let mut rec = csv::StringRecord::new();
            let more = self
                .rdr
                .read_record(&mut rec)
                .map_err(|error| TableError::BadRecord {
                    file: self.file.clone(),
                    row: self.rows + 1,
                    error,
                })?;
            if !more {
                break;
            }
            self.rows += 1;
            if rec.len() != self.header.len() {
                return Err(TableError::RowLength {
                    file: self.file.clone(),
                    row: self.rows,
                    fields: rec.len(),
                    header: self.header.len(),
                });
            }
            out.push(rec);
        }
        Ok(out.len())
    }

    /// Rows read so far.
    pub fn rows_read(&self) -> usize {
        self.rows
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

    fn bad_field(&self, row: usize, column: &str, reason: String) -> TableError {
        TableError::BadField {
            file: self.file.clone(),
            row,
            column: column.to_string(),
            reason,
        }
    }

    /// The finite number in field `c` of `rec`, the table's row `row` (1-based).
    fn number(
        &self,
        rec: &csv::StringRecord,
        row: usize,
        c: usize,
        name: &str,
    ) -> Result<f64, TableError> {
        let text = &rec[c];
        let v: f64 = text.parse().map_err(|_| {
            self.bad_field(
                row,
                name,
                format!("`{}` is not a number", crate::error::cut(text, 40)),
            )
        })?;
        if !v.is_finite() {
            return Err(self.bad_field(
                row,
                name,
                format!("`{}` is not a finite number", crate::error::cut(text, 40)),
            ));
        }
        Ok(v)
    }
}

/// A pose table (mm, degrees), read in chunks.
pub struct PoseTable {
    reader: TableReader,
    columns: [usize; 6],
}

impl PoseTable {
    /// Open a pose table and check its header.
    pub fn open(path: &Path) -> Result<PoseTable, TableError> {
        let reader = TableReader::open(path)?;
        reader.check_header(&POSE_COLUMNS, &[])?;
        let columns = POSE_COLUMNS.map(|c| reader.column(c).expect("checked header"));
        Ok(PoseTable { reader, columns })
    }

    /// The header row.
    pub fn header(&self) -> &[String] {
        self.reader.header()
    }

    /// Read up to `max` rows into `rows` and their poses into `poses` (both cleared first);
    /// returns how many (0 at the end).
    pub fn next_chunk(
        &mut self,
        max: usize,
        rows: &mut Vec<csv::StringRecord>,
        poses: &mut Vec<Pose>,
    ) -> Result<usize, TableError> {
        let first = self.reader.rows_read() + 1;
        self.reader.next_rows(max, rows)?;
        poses.clear();
        for (k, rec) in rows.iter().enumerate() {
            let mut v = [0.0; 6];
            for (i, c) in POSE_COLUMNS.iter().enumerate() {
                v[i] = self.reader.number(rec, first + k, self.columns[i], c)?;
                if let Some(why) = pose_component_error(i, v[i]) {
                    return Err(self.reader.bad_field(first + k, c, why));
                }
            }
            poses.push(Pose::from_degrees(v[0], v[1], v[2], v[3], v[4], v[5]));
        }
        Ok(rows.len())
    }
}

/// A design table, read in chunks; `base` gives r_a and lambda_max where the table has no such
/// columns. Rows are returned as designs; their validity (Design::validate) is the caller's
/// to report per row.
pub struct DesignTable {
    reader: TableReader,
    columns: [usize; 6],
    r_a: Option<usize>,
    lambda_max: Option<usize>,
    base: Design,
}

impl DesignTable {
    /// Open a design table and check its header.
    pub fn open(path: &Path, base: &Design) -> Result<DesignTable, TableError> {
        let reader = TableReader::open(path)?;
        let optional: Vec<&str> = DESIGN_OPTIONAL
            .iter()
            .chain(&DESIGN_RESULTS)
            .copied()
            .collect();
        reader.check_header(&DESIGN_COLUMNS, &optional)?;
        let columns = Var::ALL.map(|v| reader.column(v.name()).expect("checked header"));
        Ok(DesignTable {
            r_a: reader.column("r_a"),
            lambda_max: reader.column("lambda_max"),
            reader,
            columns,
            base: *base,
        })
    }

    /// The header row.
    pub fn header(&self) -> &[String] {
        self.reader.header()
    }
    /// The indices of the header's input columns (all but [`DESIGN_RESULTS`]).
    pub fn input_columns(&self) -> Vec<usize> {
        (0..self.header().len())
            .filter(|&k| !DESIGN_RESULTS.contains(&self.header()[k].as_str()))
            .collect()
    }

    /// Read up to `max` rows into `rows` and their designs into `designs` (both cleared
    /// first); returns how many (0 at the end).
    pub fn next_chunk(
        &mut self,
        max: usize,
        rows: &mut Vec<csv::StringRecord>,
        designs: &mut Vec<Design>,
    ) -> Result<usize, TableError> {
        let first = self.reader.rows_read() + 1;
        self.reader.next_rows(max, rows)?;
        designs.clear();
        for (k, rec) in rows.iter().enumerate() {
            let row = first + k;
            let mut d = self.base;
            for (i, v) in Var::ALL.into_iter().enumerate() {
                d.set(v, self.reader.number(rec, row, self.columns[i], v.name())?);
            }
            if let Some(c) = self.r_a {
                d.r_a = self.reader.number(rec, row, c, "r_a")?;
            }
            if let Some(c) = self.lambda_max {
                d.lambda_max = self.reader.number(rec, row, c, "lambda_max")?;
            }
            designs.push(d);
        }
        Ok(rows.len())
    }
}

fn to_table(reader: &TableReader, records: Vec<csv::StringRecord>) -> Table {
    Table {
        file: reader.file.clone(),
        header: reader.header.clone(),
        rows: records
            .iter()
            .map(|r| r.iter().map(String::from).collect())
            .collect(),
    }
}

/// Read a whole pose table (mm, degrees).
pub fn read_poses(path: &Path) -> Result<(Table, Vec<Pose>), TableError> {
    let mut t = PoseTable::open(path)?;
    let (mut records, mut poses) = (Vec::new(), Vec::new());
    t.next_chunk(usize::MAX, &mut records, &mut poses)?;
    Ok((to_table(&t.reader, records), poses))
}

/// Read a whole design table; `base` gives r_a and lambda_max where the table has no such
/// columns. Rows are returned as designs; their validity (Design::validate) is the caller's
/// to report per row.
pub fn read_designs(path: &Path, base: &Design) -> Result<(Table, Vec<Design>), TableError> {
    let mut t = DesignTable::open(path, base)?;
    let (mut records, mut designs) = (Vec::new(), Vec::new());
    t.next_chunk(usize::MAX, &mut records, &mut designs)?;
    Ok((to_table(&t.reader, records), designs))
}

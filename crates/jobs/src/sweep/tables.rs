//! The CSV tables of a sweep: the cells of a map (written and read back), the best designs and
//! the marginal statistics of the full grid.
//!
//! The `csv` crate joins, quotes and splits the records; every number is formatted here, with
//! Rust's shortest round-trip `Display` (`{}`) for levels and `{:e}` for GEAF, so a table reads
//! back exactly. The byte layout is that of the hand-written writers these replaced (a test
//! compares them).

use super::args::parse_var;
use super::cell::Cell;
use super::error::{input, SweepError};
use super::full::FullResult;
use super::map::MapResult;

/// A CSV writer into memory: `,` between fields, `\n` after each record, fields quoted only
/// where they must be (none of ours need it).
fn writer() -> csv::Writer<Vec<u8>> {
    csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .quote_style(csv::QuoteStyle::Necessary)
        .from_writer(Vec::new())
}

/// Write one record. Writing into memory cannot fail.
fn record<I, T>(w: &mut csv::Writer<Vec<u8>>, fields: I)
where
    I: IntoIterator<Item = T>,
    T: AsRef<[u8]>,
{
    w.write_record(fields)
        .expect("writing a CSV record into memory");
}

/// The text of a table written by [`writer`].
fn finish(w: csv::Writer<Vec<u8>>) -> String {
    let bytes = w.into_inner().expect("flushing a CSV table into memory");
    String::from_utf8(bytes).expect("CSV of UTF-8 fields is UTF-8")
}

/// `{:e}` of a value, empty for none.
fn sci(v: Option<f64>) -> String {
    v.map(|x| format!("{x:e}")).unwrap_or_default()
}

impl MapResult {
    /// The CSV table: `<x>,<y>,geaf,feasible,violations`, y slowest (values printed so that
    /// they read back exactly; geaf empty where undefined).
    pub fn to_csv(&self) -> String {
        let n = self.n();
        let mut w = writer();
        record(
            &mut w,
            [
                self.x.name(),
                self.y.name(),
                "geaf",
                "feasible",
                "violations",
            ],
        );
        let mut names = String::new();
        for (j, y) in self.ys.iter().enumerate() {
            for (i, x) in self.xs.iter().enumerate() {
                let c = &self.cells[j * n + i];
                names.clear();
                c.violation_names(&mut names);
                let geaf = sci(c.geaf.is_finite().then_some(c.geaf));
                let feasible = if c.feasible() { "true" } else { "false" };
                record(
                    &mut w,
                    [
                        x.to_string().as_str(),
                        y.to_string().as_str(),
                        geaf.as_str(),
                        feasible,
                        names.as_str(),
                    ],
                );
            }
        }
        finish(w)
    }

    /// Read a map back from its CSV table.
    pub fn from_csv(text: &str, origin: &str) -> Result<MapResult, SweepError> {
        let bad = |row: usize, why: &str| input(format!("{origin}: row {row}: {why}"));
        let mut rows = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .from_reader(text.as_bytes())
            .into_records();
        let header = rows
            .next()
            .ok_or_else(|| bad(0, "empty file"))?
            .map_err(|e| bad(0, &e.to_string()))?;
        if header.len() != 5 || header.iter().skip(2).ne(["geaf", "feasible", "violations"]) {
            return Err(bad(0, "not a sweep map table"));
        }
        let x = parse_var(&header[0])?;
        let y = parse_var(&header[1])?;
        let mut xs = Vec::new();
        let mut ys: Vec<f64> = Vec::new();
        let mut cells = Vec::new();
        for (k, row) in rows.enumerate() {
            let f = row.map_err(|e| bad(k + 1, &e.to_string()))?;
            if f.len() != 5 {
                return Err(bad(k + 1, "expected 5 fields"));
            }
            let num = |t: &str| t.parse::<f64>().map_err(|_| bad(k + 1, "bad number"));
            let (xv, yv) = (num(&f[0])?, num(&f[1])?);
            if ys.last() != Some(&yv) {
                ys.push(yv);
            }
            if ys.len() == 1 {
                xs.push(xv);
            }
            let geaf = if f[2].is_empty() {
                f64::INFINITY
            } else {
                num(&f[2])?
            };
            let (violations, first) =
                Cell::parse_violations(&f[4]).ok_or_else(|| bad(k + 1, "unknown constraint"))?;
            cells.push(Cell {
                geaf,
                violations,
                first,
            });
        }
        let n = xs.len();
        if n < 2 || ys.len() != n || cells.len() != n * n {
            return Err(bad(0, "the table is not a complete square grid"));
        }
        Ok(MapResult {
            x,
            y,
            xs,
            ys,
            cells,
        })
    }
}

/// The CSV of the best designs.
pub fn top_csv(r: &FullResult) -> String {
    let mut w = writer();
    record(
        &mut w,
        [
            "rank", "index", "h", "beta", "psi", "l", "r_b", "alpha", "geaf",
        ],
    );
    for (k, t) in r.best.iter().enumerate() {
        let d = &t.design;
        record(
            &mut w,
            [
                (k + 1).to_string(),
                t.index.to_string(),
                d.h.to_string(),
                d.beta.to_string(),
                d.psi.to_string(),
                d.l.to_string(),
                d.r_b.to_string(),
                d.alpha.to_string(),
                format!("{:e}", t.geaf),
            ],
        );
    }
    finish(w)
}

/// The CSV of the marginal statistics.
pub fn marginals_csv(r: &FullResult) -> String {
    let mut w = writer();
    record(
        &mut w,
        [
            "var",
            "level",
            "value",
            "evaluated",
            "feasible",
            "share_feasible",
            "min_geaf",
            "mean_geaf",
        ],
    );
    for m in &r.marginals {
        for l in &m.levels {
            let share = if l.evaluated > 0 {
                l.feasible as f64 / l.evaluated as f64
            } else {
                0.0
            };
            record(
                &mut w,
                [
                    m.var.clone(),
                    l.level.to_string(),
                    l.value.to_string(),
                    l.evaluated.to_string(),
                    l.feasible.to_string(),
                    share.to_string(),
                    sci(l.min_geaf),
                    sci(l.mean_geaf),
                ],
            );
        }
    }
    finish(w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::fingerprint::EngineTag;
    use crate::sweep::full::FullHeader;
    use crate::sweep::full_state::FullState;
    use crate::sweep::grid::full_levels;
    use crate::sweep::shard::Shard;
    use hsm_model::constraints::ConstraintKind;
    use hsm_model::design::{Design, Problem, Var};

    /// The hand-written writers and parser of the tables, as they were before the `csv` crate
    /// took over: the byte-identity reference.
    mod legacy {
        use super::super::*;
        use std::fmt::Write as _;

        /// The CSV table: `<x>,<y>,geaf,feasible,violations`, y slowest (values printed so that
        /// they read back exactly; geaf empty where undefined).
        pub fn map_to_csv(m: &MapResult) -> String {
            let this = m;
            let n = this.n();
            let mut s = String::with_capacity(this.cells.len() * 48 + 64);
            let _ = writeln!(
                s,
                "{},{},geaf,feasible,violations",
                this.x.name(),
                this.y.name()
            );
            for (j, y) in this.ys.iter().enumerate() {
                for (i, x) in this.xs.iter().enumerate() {
                    let c = &this.cells[j * n + i];
                    let _ = write!(s, "{x},{y},");
                    if c.geaf.is_finite() {
                        let _ = write!(s, "{:e}", c.geaf);
                    }
                    s.push_str(if c.feasible() { ",true," } else { ",false," });
                    c.violation_names(&mut s);
                    s.push('\n');
                }
            }
            s
        }

        /// Read a map back from its CSV table.
        pub fn map_from_csv(text: &str, origin: &str) -> Result<MapResult, SweepError> {
            let bad = |row: usize, why: &str| input(format!("{origin}: row {row}: {why}"));
            let mut lines = text.lines();
            let header = lines.next().ok_or_else(|| bad(0, "empty file"))?;
            let cols: Vec<&str> = header.split(',').collect();
            if cols.len() != 5 || cols[2..] != ["geaf", "feasible", "violations"] {
                return Err(bad(0, "not a sweep map table"));
            }
            let x = parse_var(cols[0])?;
            let y = parse_var(cols[1])?;
            let mut xs = Vec::new();
            let mut ys: Vec<f64> = Vec::new();
            let mut cells = Vec::new();
            for (k, line) in lines.enumerate() {
                let f: Vec<&str> = line.split(',').collect();
                if f.len() != 5 {
                    return Err(bad(k + 1, "expected 5 fields"));
                }
                let num = |t: &str| t.parse::<f64>().map_err(|_| bad(k + 1, "bad number"));
                let (xv, yv) = (num(f[0])?, num(f[1])?);
                if ys.last() != Some(&yv) {
                    ys.push(yv);
                }
                if ys.len() == 1 {
                    xs.push(xv);
                }
                let geaf = if f[2].is_empty() {
                    f64::INFINITY
                } else {
                    num(f[2])?
                };
                let (violations, first) =
                    Cell::parse_violations(f[4]).ok_or_else(|| bad(k + 1, "unknown constraint"))?;
                cells.push(Cell {
                    geaf,
                    violations,
                    first,
                });
            }
            let n = xs.len();
            if n < 2 || ys.len() != n || cells.len() != n * n {
                return Err(bad(0, "the table is not a complete square grid"));
            }
            Ok(MapResult {
                x,
                y,
                xs,
                ys,
                cells,
            })
        }

        /// The CSV of the best designs.
        pub fn top_csv(r: &FullResult) -> String {
            let mut s = String::from("rank,index,h,beta,psi,l,r_b,alpha,geaf\n");
            for (k, t) in r.best.iter().enumerate() {
                let d = &t.design;
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{},{},{},{:e}",
                    k + 1,
                    t.index,
                    d.h,
                    d.beta,
                    d.psi,
                    d.l,
                    d.r_b,
                    d.alpha,
                    t.geaf
                );
            }
            s
        }

        /// The CSV of the marginal statistics.
        pub fn marginals_csv(r: &FullResult) -> String {
            let mut s = String::from(
                "var,level,value,evaluated,feasible,share_feasible,min_geaf,mean_geaf\n",
            );
            let opt = |v: Option<f64>| v.map(|x| format!("{x:e}")).unwrap_or_default();
            for m in &r.marginals {
                for l in &m.levels {
                    let share = if l.evaluated > 0 {
                        l.feasible as f64 / l.evaluated as f64
                    } else {
                        0.0
                    };
                    let _ = writeln!(
                        s,
                        "{},{},{},{},{},{},{},{}",
                        m.var,
                        l.level,
                        l.value,
                        l.evaluated,
                        l.feasible,
                        share,
                        opt(l.min_geaf),
                        opt(l.mean_geaf)
                    );
                }
            }
            s
        }
    }

    /// A small deterministic generator (SplitMix64).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        }
    }

    /// A cell of every kind: feasible, infeasible with one or several violations (the first
    /// not always the lowest code), undefined GEAF.
    fn cell(rng: &mut Rng) -> Cell {
        let r = rng.next();
        let geaf = match r % 5 {
            0 => f64::INFINITY,
            1 => 1e-7,
            _ => f64::from_bits(0x3e40_0000_0000_0000 + (r >> 20)),
        };
        if r.is_multiple_of(3) {
            return Cell {
                geaf,
                violations: 0,
                first: Cell::FEASIBLE,
            };
        }
        let mask = ((r >> 8) as u16 & ((1 << ConstraintKind::COUNT) - 1)).max(1);
        let set: Vec<u16> = (0..ConstraintKind::COUNT as u16)
            .filter(|k| mask & (1 << k) != 0)
            .collect();
        let first = set[(r >> 40) as usize % set.len()] as u8;
        Cell {
            geaf,
            violations: mask,
            first,
        }
    }

    /// Maps whose levels take every shape of `{}`: fractions, huge and tiny values, signs.
    fn maps() -> Vec<MapResult> {
        let mut rng = Rng(7);
        let map = |x, y, xs: Vec<f64>, ys: Vec<f64>, rng: &mut Rng| MapResult {
            x,
            y,
            cells: (0..xs.len() * ys.len()).map(|_| cell(rng)).collect(),
            xs,
            ys,
        };
        vec![
            map(
                Var::H,
                Var::Beta,
                vec![0.1, 1.0 / 3.0, 2.5, 1e21, 7e-8],
                vec![-1.5, 0.0, 0.30000000000000004, 120.0, 1e-300],
                &mut rng,
            ),
            map(
                Var::Psi,
                Var::Alpha,
                vec![1.0, 2.0],
                vec![-3.0, 45.0],
                &mut rng,
            ),
        ]
    }

    #[test]
    fn map_tables_are_byte_identical_to_the_hand_written_ones() {
        for m in maps() {
            let new = m.to_csv();
            assert_eq!(new, legacy::map_to_csv(&m));
            // both parsers read it back to the same map, cell for cell
            let back = MapResult::from_csv(&new, "t.csv").unwrap();
            assert_eq!(back, legacy::map_from_csv(&new, "t.csv").unwrap());
            assert_eq!(back.xs, m.xs);
            assert_eq!(back.ys, m.ys);
            for (a, b) in back.cells.iter().zip(&m.cells) {
                assert_eq!((a.violations, a.first), (b.violations, b.first));
                assert!(a.geaf == b.geaf, "{} {}", a.geaf, b.geaf);
            }
        }
    }

    #[test]
    fn map_table_errors_read_as_before() {
        let good = maps()[0].to_csv();
        let mut lines: Vec<&str> = good.lines().collect();
        let short = lines[..4].join("\n");
        lines[2] = "0.1,x,1e-7,true,";
        let bad_number = lines.join("\n");
        lines[2] = "0.1,-1.5,1e-7,false,no_such_constraint";
        let unknown = lines.join("\n");
        lines[2] = "0.1,-1.5,1e-7,false";
        let fields = lines.join("\n");
        for text in [
            "",
            "a,b,c\n",
            "h,zeta,geaf,feasible,violations\n",
            &short,
            &bad_number,
            &unknown,
            &fields,
        ] {
            let new = MapResult::from_csv(text, "t.csv").unwrap_err().to_string();
            let old = legacy::map_from_csv(text, "t.csv").unwrap_err().to_string();
            assert_eq!(new, old, "{text:?}");
        }
    }

    fn full_result() -> FullResult {
        let base = Problem::new(Design::paper_optimum());
        let n = 3;
        let mut state = FullState::new(n, 7);
        let mut rng = Rng(11);
        for k in 0..(n as u64).pow(6) {
            state.add(k, &cell(&mut rng));
        }
        let header = FullHeader {
            fingerprint: "0123456789abcdef".into(),
            grid: n,
            top_k: 7,
            chunk: 100,
            base: base.design,
            levels: full_levels(&base, n),
            engine: EngineTag {
                name: "test".into(),
                precision: "f64".into(),
            },
            designs_total: 729,
            chunks_total: 8,
        };
        header.result(&state, Shard::WHOLE, 8)
    }

    #[test]
    fn full_tables_are_byte_identical_to_the_hand_written_ones() {
        let mut r = full_result();
        assert!(r.best.len() == 7 && r.marginals.len() == 6);
        assert_eq!(top_csv(&r), legacy::top_csv(&r));
        assert_eq!(marginals_csv(&r), legacy::marginals_csv(&r));
        // levels with no feasible design leave min and mean empty
        r.marginals[0].levels[1].min_geaf = None;
        r.marginals[0].levels[1].mean_geaf = None;
        r.marginals[0].levels[2].evaluated = 0;
        assert_eq!(marginals_csv(&r), legacy::marginals_csv(&r));
        assert!(marginals_csv(&r).contains(",,\n"));
        r.best.clear();
        assert_eq!(top_csv(&r), legacy::top_csv(&r));
    }
}

//! The design file (docs/formats.md): the eight [`DesignValues`] at the top level and the optional
//! `[region]`, `[budget]`, `[bounds]`, `[limits]`, `[cost]`, `[tolerance_limits]` and `[task]` tables, read with errors that name the file
//! and the key, and written with only the tables that differ from the defaults.

use super::problem::{Bounds, BoundsTable, ErrorBudget, Limits, Problem, RegionSpec};
use super::{DesignValues, TaskSpace};
use crate::error::DesignError;
use crate::error_groups::{CostTable, ToleranceLimits};
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::ser::{SerializeStruct, Serializer};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

/// The on-disk layout of a design file: the design values (file units) at the top level, the
/// tables beside them.
///
/// Its serde implementations are written out (not derived with `#[serde(flatten)]`, which
/// cannot deny unknown keys with the list of expected ones): the keys, their order, the error
/// messages and the written text are those of a plain derived struct with the eight values as
/// its first fields.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignFile {
    pub design: DesignValues,
    pub region: Option<RegionSpec>,
    pub budget: Option<ErrorBudget>,
    pub bounds: Option<BoundsTable>,
    pub limits: Option<Limits>,
    pub cost: Option<CostTable>,
    pub tolerance_limits: Option<ToleranceLimits>,
    pub task: Option<TaskSpace>,
}

/// Every top-level key, in file order.
const KEYS: [&str; 15] = [
    "r_a",
    "lambda_max",
    "h",
    "beta",
    "psi",
    "l",
    "r_b",
    "alpha",
    "region",
    "budget",
    "bounds",
    "limits",
    "cost",
    "tolerance_limits",
    "task",
];

/// A top-level key: one of the design values (by its index in [`DesignValues::FIELDS`]) or a
/// table.
#[derive(Deserialize)]
#[serde(field_identifier, rename_all = "snake_case")]
enum Key {
    #[serde(rename = "r_a")]
    RA,
    LambdaMax,
    H,
    Beta,
    Psi,
    L,
    #[serde(rename = "r_b")]
    RB,
    Alpha,
    Region,
    Budget,
    Bounds,
    Limits,
    Cost,
    ToleranceLimits,
    Task,
}

impl Key {
    /// The index in [`DesignValues::FIELDS`] of a design value.
    fn value_index(&self) -> Option<usize> {
        Some(match self {
            Key::RA => 0,
            Key::LambdaMax => 1,
            Key::H => 2,
            Key::Beta => 3,
            Key::Psi => 4,
            Key::L => 5,
            Key::RB => 6,
            Key::Alpha => 7,
            Key::Region
            | Key::Budget
            | Key::Bounds
            | Key::Limits
            | Key::Cost
            | Key::ToleranceLimits
            | Key::Task => return None,
        })
    }
}

struct DesignFileVisitor;

impl<'de> Visitor<'de> for DesignFileVisitor {
    type Value = DesignFile;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("struct DesignFile")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<DesignFile, A::Error> {
        let mut values: [Option<f64>; 8] = [None; 8];
        let mut region = None;
        let mut budget = None;
        let mut bounds = None;
        let mut limits = None;
        let mut cost = None;
        let mut tolerance_limits = None;
        let mut task = None;
        fn once<T, E: de::Error>(slot: &mut Option<T>, key: &'static str, v: T) -> Result<(), E> {
            if slot.is_some() {
                return Err(E::duplicate_field(key));
            }
            *slot = Some(v);
            Ok(())
        }
        while let Some(key) = map.next_key::<Key>()? {
            if let Some(i) = key.value_index() {
                let v = map.next_value::<f64>()?;
                once(&mut values[i], DesignValues::FIELDS[i], v)?;
                continue;
            }
            match key {
                Key::Region => once(&mut region, "region", map.next_value::<Option<_>>()?)?,
                Key::Budget => once(&mut budget, "budget", map.next_value::<Option<_>>()?)?,
                Key::Bounds => once(&mut bounds, "bounds", map.next_value::<Option<_>>()?)?,
                Key::Limits => once(&mut limits, "limits", map.next_value::<Option<_>>()?)?,
                Key::Cost => once(&mut cost, "cost", map.next_value::<Option<_>>()?)?,
                Key::ToleranceLimits => once(
                    &mut tolerance_limits,
                    "tolerance_limits",
                    map.next_value::<Option<_>>()?,
                )?,
                Key::Task => once(&mut task, "task", map.next_value::<Option<_>>()?)?,
                _ => unreachable!("design values are handled above"),
            }
        }
        let mut design = [0.0; 8];
        for (i, v) in values.into_iter().enumerate() {
            design[i] =
                v.ok_or_else(|| <A::Error as de::Error>::missing_field(DesignValues::FIELDS[i]))?;
        }
        Ok(DesignFile {
            design: DesignValues::from_array(design),
            region: region.flatten(),
            budget: budget.flatten(),
            bounds: bounds.flatten(),
            limits: limits.flatten(),
            cost: cost.flatten(),
            tolerance_limits: tolerance_limits.flatten(),
            task: task.flatten(),
        })
    }
}

impl<'de> Deserialize<'de> for DesignFile {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<DesignFile, D::Error> {
        d.deserialize_struct("DesignFile", &KEYS, DesignFileVisitor)
    }
}

impl Serialize for DesignFile {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let tables = [
            self.region.is_some(),
            self.budget.is_some(),
            self.bounds.is_some(),
            self.limits.is_some(),
            self.cost.is_some(),
            self.tolerance_limits.is_some(),
            self.task.is_some(),
        ];
        let n = DesignValues::FIELDS.len() + tables.iter().filter(|t| **t).count();
        let mut st = s.serialize_struct("DesignFile", n)?;
        for (name, v) in DesignValues::FIELDS.iter().zip(self.design.to_array()) {
            st.serialize_field(name, &v)?;
        }
        fn table<T: Serialize, S: SerializeStruct>(
            st: &mut S,
            key: &'static str,
            t: &Option<T>,
        ) -> Result<(), S::Error> {
            match t {
                Some(t) => st.serialize_field(key, t),
                None => st.skip_field(key),
            }
        }
        table(&mut st, "region", &self.region)?;
        table(&mut st, "budget", &self.budget)?;
        table(&mut st, "bounds", &self.bounds)?;
        table(&mut st, "limits", &self.limits)?;
        table(&mut st, "cost", &self.cost)?;
        table(&mut st, "tolerance_limits", &self.tolerance_limits)?;
        table(&mut st, "task", &self.task)?;
        st.end()
    }
}

impl DesignFile {
    /// The problem this file describes (defaults for the tables it leaves out); not validated.
    pub fn into_problem(self) -> Problem {
        let design = self.design.to_design();
        Problem {
            design,
            region: self.region.unwrap_or_default(),
            budget: self.budget.unwrap_or_default(),
            bounds: self
                .bounds
                .unwrap_or_default()
                .resolve(design.r_a, design.lambda_max),
            limits: self.limits.unwrap_or_default(),
            cost: self.cost.unwrap_or_default(),
            tolerance_limits: self.tolerance_limits.unwrap_or_default(),
            task: self.task,
        }
    }

    /// The file of a problem: its design values, and each table that is not the default.
    pub fn from_problem(p: &Problem) -> DesignFile {
        DesignFile {
            design: DesignValues::from(&p.design),
            region: (p.region != RegionSpec::default()).then_some(p.region),
            budget: (p.budget != ErrorBudget::default()).then_some(p.budget),
            bounds: (p.bounds != Bounds::for_machine(p.design.r_a, p.design.lambda_max))
                .then(|| BoundsTable::from(p.bounds)),
            limits: (p.limits != Limits::default()).then_some(p.limits),
            cost: (p.cost != CostTable::default()).then_some(p.cost),
            tolerance_limits: (p.tolerance_limits != ToleranceLimits::default())
                .then_some(p.tolerance_limits),
            task: p.task,
        }
    }
}

impl Problem {
    /// Parse a design file's text. `origin` names the file in error messages.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Problem, DesignError> {
        let raw: DesignFile = toml::from_str(text).map_err(|e| DesignError::Parse {
            file: origin.to_string(),
            error: Box::new(e),
        })?;
        let p = raw.into_problem();
        p.validate().map_err(|e| e.in_file(origin))?;
        Ok(p)
    }

    /// Read and validate a design file.
    pub fn load(path: &Path) -> Result<Problem, DesignError> {
        let text = std::fs::read_to_string(path).map_err(|source| DesignError::Io {
            file: path.display().to_string(),
            source,
        })?;
        Problem::from_toml_str(&text, &path.display().to_string())
    }

    /// The design file text (TOML) of this problem; non-default tables are written too.
    pub fn to_toml(&self) -> String {
        let f = DesignFile::from_problem(self);
        toml::to_string(&f).expect("a design file always serialises")
    }
}

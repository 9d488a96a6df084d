//! One design's result, compactly: its GEAF and the constraints it violates (a bit mask in
//! [`ConstraintKind`] code order, and the first violated one).

use hsm_engines::engine::Assessment;
use hsm_model::constraints::ConstraintKind;

/// The result of one design, compactly: GEAF and the violated constraints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// GEAF; +infinity where undefined.
    pub geaf: f64,
    /// Bit k set when the constraint of code k ([`ConstraintKind::code`]) is violated.
    pub violations: u16,
    /// Code of the first violated constraint ([`Cell::FEASIBLE`] when none).
    pub first: u8,
}

impl Cell {
    /// `first` of a feasible cell.
    pub const FEASIBLE: u8 = u8::MAX;

    /// Compress an assessment.
    pub fn from_assessment(a: &Assessment) -> Cell {
        let violations = hsm_model::constraints::violation_bits(&a.violations);
        let first = a
            .violations
            .first()
            .map_or(Cell::FEASIBLE, |v| v.kind().code() as u8);
        let geaf = if a.geaf.geaf.is_finite() {
            a.geaf.geaf
        } else {
            f64::INFINITY
        };
        Cell {
            geaf,
            violations,
            first,
        }
    }

    /// Whether every constraint holds (and so GEAF is finite).
    pub fn feasible(&self) -> bool {
        self.violations == 0 && self.geaf.is_finite()
    }

    /// The first violated constraint's code.
    pub fn first_violation(&self) -> Option<usize> {
        (self.first != Cell::FEASIBLE).then_some(self.first as usize)
    }

    /// The first violated constraint.
    pub fn first_kind(&self) -> Option<ConstraintKind> {
        self.first_violation().and_then(ConstraintKind::from_code)
    }

    /// The violated constraints, `;`-separated: the first one, then the others in code order.
    pub fn violation_names(&self, out: &mut String) {
        if let Some(f) = self.first_violation() {
            out.push_str(ConstraintKind::ALL[f].name());
            for kind in ConstraintKind::ALL {
                let k = kind.code();
                if k != f && self.violations & (1 << k) != 0 {
                    out.push(';');
                    out.push_str(kind.name());
                }
            }
        }
    }

    /// Parse [`Cell::violation_names`]: (mask, first); None for an unknown name.
    pub(super) fn parse_violations(text: &str) -> Option<(u16, u8)> {
        let mut mask = 0u16;
        let mut first = Cell::FEASIBLE;
        for (k, name) in text.split(';').filter(|t| !t.is_empty()).enumerate() {
            let code = ConstraintKind::from_name(name)?.code();
            if k == 0 {
                first = code as u8;
            }
            mask |= 1 << code;
        }
        Some((mask, first))
    }
}

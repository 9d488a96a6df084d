//! The command-line parameters of a sweep, parsed and checked: `--grid`, `--vars`, the levels
//! of a map axis and of the full grid.

use super::error::{input, SweepError};
use hsm_model::design::Var;

/// Levels per variable of `--grid coarse`.
pub const COARSE: usize = 64;
/// Levels per variable of `--grid dense`.
pub const DENSE: usize = 256;
/// Designs per engine call (and, for the full grid, per chunk) unless told otherwise.
pub const DEFAULT_CHUNK: usize = 16384;
/// Largest number of levels of a map axis.
pub const MAX_MAP_LEVELS: usize = 4096;

/// Parse `--grid`: `coarse` (64), `dense` (256) or a number of levels N >= 2.
pub fn parse_grid(s: &str) -> Result<usize, SweepError> {
    let n = match s.trim() {
        "coarse" => COARSE,
        "dense" => DENSE,
        t => t.parse::<usize>().map_err(|_| {
            input(format!(
                "--grid must be coarse, dense or a number of levels N >= 2, got `{s}`"
            ))
        })?,
    };
    check_map_levels(n)?;
    Ok(n)
}

/// Check the levels of a map axis.
pub fn check_map_levels(n: usize) -> Result<(), SweepError> {
    if n < 2 {
        return Err(input(format!("--grid needs N >= 2 levels, got {n}")));
    }
    if n > MAX_MAP_LEVELS {
        return Err(input(format!(
            "--grid allows at most {MAX_MAP_LEVELS} levels, got {n}"
        )));
    }
    Ok(())
}

/// Check the levels of the full grid: N >= 2 and N^6 designs countable.
pub fn check_full_levels(n: usize) -> Result<u64, SweepError> {
    if n < 2 {
        return Err(input(format!("--full needs N >= 2 levels, got {n}")));
    }
    (n as u64)
        .checked_pow(6)
        .ok_or_else(|| input(format!("--full {n}: {n}^6 designs is too many to count")))
}

/// Parse one variable name.
pub fn parse_var(name: &str) -> Result<Var, SweepError> {
    Var::from_name(name.trim()).ok_or_else(|| {
        input(format!(
            "unknown variable `{}` (expected one of {})",
            name.trim(),
            Var::ALL.map(|v| v.name()).join(", ")
        ))
    })
}

/// All pairs (x before y in [`Var::ALL`] order) of a set of variables.
pub fn all_pairs(vars: &[Var]) -> Vec<(Var, Var)> {
    let mut v: Vec<Var> = vars.to_vec();
    v.sort();
    v.dedup();
    let mut out = Vec::new();
    for (a, &x) in v.iter().enumerate() {
        for &y in &v[a + 1..] {
            out.push((x, y));
        }
    }
    out
}

/// Parse `--vars`. Two forms:
/// * a list of variables, `h,beta,psi`: every pair of them is mapped (`h,beta` is one map);
/// * a list of pairs, `h:beta,l:r_b`: exactly those maps.
///
/// Pairs are ordered with x before y in the file order h, beta, psi, l, r_b, alpha.
pub fn parse_vars(s: &str) -> Result<Vec<(Var, Var)>, SweepError> {
    let items: Vec<&str> = s
        .split(',')
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .collect();
    if items.is_empty() {
        return Err(input(
            "--vars is empty: give variables like h,beta or pairs like h:beta",
        ));
    }
    if items.iter().any(|t| t.contains(':')) {
        let mut pairs = Vec::new();
        for t in &items {
            let parts: Vec<&str> = t.split(':').collect();
            if parts.len() != 2 {
                return Err(input(format!(
                    "--vars: `{t}` is not a pair like h:beta (do not mix variables and pairs)"
                )));
            }
            let (a, b) = (parse_var(parts[0])?, parse_var(parts[1])?);
            if a == b {
                return Err(input(format!(
                    "--vars: the pair `{t}` names the same variable twice"
                )));
            }
            let p = if a < b { (a, b) } else { (b, a) };
            if !pairs.contains(&p) {
                pairs.push(p);
            }
        }
        pairs.sort();
        return Ok(pairs);
    }
    let mut vars = Vec::new();
    for t in &items {
        let v = parse_var(t)?;
        if vars.contains(&v) {
            return Err(input(format!("--vars names `{t}` twice")));
        }
        vars.push(v);
    }
    if vars.len() < 2 {
        return Err(input(format!(
            "--vars needs at least two variables (a pair to map), got `{s}`"
        )));
    }
    Ok(all_pairs(&vars))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_inputs() {
        assert_eq!(parse_grid("coarse").unwrap(), 64);
        assert_eq!(parse_grid("dense").unwrap(), 256);
        assert_eq!(parse_grid("8").unwrap(), 8);
        assert!(parse_grid("1").is_err());
        assert!(parse_grid("x").is_err());
        assert_eq!(parse_vars("h,beta").unwrap(), vec![(Var::H, Var::Beta)]);
        assert_eq!(parse_vars("beta,h").unwrap(), vec![(Var::H, Var::Beta)]);
        assert_eq!(parse_vars("h,beta,psi").unwrap().len(), 3);
        assert_eq!(
            parse_vars("r_b:l,h:alpha").unwrap(),
            vec![(Var::H, Var::Alpha), (Var::L, Var::RB)]
        );
        assert!(parse_vars("h").is_err());
        assert!(parse_vars("h,zeta").is_err());
        assert!(parse_vars("h:h").is_err());
        assert!(parse_vars("h,h").is_err());
    }
}

//! An exact sum of non-negative f64 values whose result does not depend on the order of the
//! additions: the full grid's means come out bit-identical however the grid is sharded or
//! resumed.

use std::fmt::Write as _;

const LIMBS: usize = 36;

/// An exact sum of non-negative finite f64 values (a fixed-point superaccumulator covering the
/// whole f64 range): the result does not depend on the order of the additions, so shards and
/// resumed runs give bit-identical means.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExactSum([u64; LIMBS]);

impl Default for ExactSum {
    fn default() -> Self {
        ExactSum([0; LIMBS])
    }
}

fn ldexp(x: f64, mut e: i32) -> f64 {
    let mut x = x;
    while e > 1000 {
        x *= f64::from_bits(((1000 + 1023) as u64) << 52);
        e -= 1000;
    }
    while e < -1000 {
        x *= f64::from_bits(((-1000 + 1023) as u64) << 52);
        e += 1000;
    }
    x * f64::from_bits(((e + 1023) as u64) << 52)
}

impl ExactSum {
    fn add_at(&mut self, mut k: usize, v: u64) {
        let (s, mut carry) = self.0[k].overflowing_add(v);
        self.0[k] = s;
        while carry {
            k += 1;
            let (s, c) = self.0[k].overflowing_add(1);
            self.0[k] = s;
            carry = c;
        }
    }

    /// Add a non-negative finite value (others are ignored).
    pub fn add(&mut self, x: f64) {
        if !(x.is_finite() && x > 0.0) {
            return;
        }
        let bits = x.to_bits();
        let e = ((bits >> 52) & 0x7ff) as usize;
        let frac = bits & ((1u64 << 52) - 1);
        // x = m * 2^(shift - 1074)
        let (m, shift) = if e == 0 {
            (frac, 0)
        } else {
            (frac | (1u64 << 52), e - 1)
        };
        let (k, off) = (shift / 64, shift % 64);
        self.add_at(k, m << off);
        if off > 0 {
            let hi = m >> (64 - off);
            if hi != 0 {
                self.add_at(k + 1, hi);
            }
        }
    }

    /// Add another sum.
    pub fn add_sum(&mut self, o: &ExactSum) {
        let mut carry = 0u64;
        for k in 0..LIMBS {
            let (s1, c1) = self.0[k].overflowing_add(o.0[k]);
            let (s2, c2) = s1.overflowing_add(carry);
            self.0[k] = s2;
            carry = (c1 as u64) + (c2 as u64);
        }
    }

    /// The sum, rounded to f64.
    pub fn to_f64(&self) -> f64 {
        let Some(t) = (0..LIMBS).rev().find(|&k| self.0[k] != 0) else {
            return 0.0;
        };
        if t == 0 {
            return ldexp(self.0[0] as f64, -1074);
        }
        let mut u = ((self.0[t] as u128) << 64) | self.0[t - 1] as u128;
        if self.0[..t - 1].iter().any(|&l| l != 0) {
            u |= 1; // sticky bit: below the f64 rounding position
        }
        ldexp(u as f64, (t as i32 - 1) * 64 - 1074)
    }

    /// Exact text: `HEXpE`, the hexadecimal integer HEX times 2^E (`0` for zero).
    pub fn to_hex(&self) -> String {
        let Some(t) = (0..LIMBS).rev().find(|&k| self.0[k] != 0) else {
            return "0".into();
        };
        let mut s = format!("{:x}", self.0[t]);
        for k in (0..t).rev() {
            let _ = write!(s, "{:016x}", self.0[k]);
        }
        let digits = s.trim_end_matches('0').len();
        let zeros = s.len() - digits;
        s.truncate(digits);
        let _ = write!(s, "p{}", 4 * zeros as i64 - 1074);
        s
    }

    /// Parse [`ExactSum::to_hex`].
    pub fn from_hex(s: &str) -> Option<ExactSum> {
        let s = s.trim();
        if s == "0" {
            return Some(ExactSum::default());
        }
        let (digits, exp) = s.split_once('p')?;
        let shift = exp.parse::<i64>().ok()? + 1074;
        if digits.is_empty()
            || !digits.bytes().all(|b| b.is_ascii_hexdigit())
            || shift < 0
            || shift % 4 != 0
            || digits.len() as i64 + shift / 4 > (LIMBS * 16) as i64
        {
            return None;
        }
        let mut full = digits.to_string();
        full.extend(std::iter::repeat_n('0', (shift / 4) as usize));
        let mut out = ExactSum::default();
        let bytes = full.as_bytes();
        let mut end = bytes.len();
        let mut k = 0;
        while end > 0 {
            let start = end.saturating_sub(16);
            let part = std::str::from_utf8(&bytes[start..end]).ok()?;
            out.0[k] = u64::from_str_radix(part, 16).ok()?;
            k += 1;
            end = start;
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_sum_is_order_independent_and_accurate() {
        let xs: Vec<f64> = (1..2000)
            .map(|k| (k as f64).sqrt() * 10f64.powi((k % 13) - 9))
            .collect();
        let mut a = ExactSum::default();
        for &x in &xs {
            a.add(x);
        }
        let mut b = ExactSum::default();
        let mut c = ExactSum::default();
        for (k, &x) in xs.iter().rev().enumerate() {
            if k % 2 == 0 {
                b.add(x)
            } else {
                c.add(x)
            }
        }
        b.add_sum(&c);
        assert_eq!(a, b);
        let naive: f64 = xs.iter().sum();
        assert!((a.to_f64() - naive).abs() <= 1e-12 * naive);
        assert_eq!(ExactSum::from_hex(&a.to_hex()), Some(a.clone()));
        let mut t = ExactSum::default();
        t.add(0.1);
        assert_eq!(t.to_f64(), 0.1);
        t.add(f64::MIN_POSITIVE / 8.0);
        assert_eq!(ExactSum::from_hex(&t.to_hex()), Some(t));
        assert_eq!(ExactSum::default().to_f64(), 0.0);
    }
}

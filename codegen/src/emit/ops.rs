//! Operation counts of generated functions, as printed.

use std::collections::BTreeMap;
use std::fmt;

/// Operations of one generated function after CSE, counted as written in the emitted code:
/// each `+`/`-` is an add, each binary `*` a mul, `/` a div, unary `-` a neg, and each math
/// call once (`sin_cos` is one call).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Additions and subtractions.
    pub add: usize,
    /// Multiplications.
    pub mul: usize,
    /// Divisions.
    pub div: usize,
    /// Negations not absorbed by a subtraction.
    pub neg: usize,
    /// Calls of math functions, by name.
    pub calls: BTreeMap<&'static str, usize>,
}

impl OpCount {
    /// Counts one call of `name`.
    pub fn call(&mut self, name: &'static str) {
        *self.calls.entry(name).or_default() += 1;
    }

    /// Every operation, math calls included.
    pub fn total(&self) -> usize {
        self.add + self.mul + self.div + self.neg + self.calls.values().sum::<usize>()
    }
}

impl fmt::Display for OpCount {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ops: {} add, {} mul, {} div, {} neg", self.total(), self.add, self.mul, self.div, self.neg)?;
        for (name, n) in &self.calls {
            write!(f, ", {n} {name}")?;
        }
        Ok(())
    }
}

/// The operation counts of a module's functions as `nmm ops` prints them: one row per
/// function (total, adds, muls, divs, negations, then each math function called).
pub fn listing(ops: &[(&str, OpCount)]) -> String {
    let mut calls: Vec<&str> = ops.iter().flat_map(|(_, o)| o.calls.keys().copied()).collect();
    calls.sort_unstable();
    calls.dedup();
    let mut out = format!("{:<20} {:>6} {:>5} {:>5} {:>5} {:>5}", "function", "total", "add", "mul", "div", "neg");
    for c in &calls {
        out.push_str(&format!(" {c:>8}"));
    }
    out.push('\n');
    for (name, o) in ops {
        out.push_str(&format!("{name:<20} {:>6} {:>5} {:>5} {:>5} {:>5}", o.total(), o.add, o.mul, o.div, o.neg));
        for c in &calls {
            out.push_str(&format!(" {:>8}", o.calls.get(c).copied().unwrap_or(0)));
        }
        out.push('\n');
    }
    out
}

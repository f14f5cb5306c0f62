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

//! Stage 3: scheduling a function's outputs for emission.
//!
//! Hash-consing already made equal subexpressions one node, so common-subexpression
//! elimination here is a decision per node: a node used more than once (over all outputs of
//! the function) gets a `let`; a node used once is written inline where it is used.
//! `sin x` and `cos x` needed together become one `sin_cos` call.

use std::collections::{HashMap, HashSet};

use crate::expr::{Func, Graph, Id, Node};

/// What the emitter needs to know about a function's nodes.
#[derive(Debug)]
pub struct Schedule {
    /// Every node the outputs depend on, in topological order.
    pub cone: Vec<Id>,
    /// Nodes that get a `let` binding.
    pub bound: HashSet<Id>,
    /// `(sin x, cos x)` pairs computed by one `sin_cos` call, keyed by either member.
    pub sincos: HashMap<Id, (Id, Id)>,
}

/// Deepest nesting of an inline (unbound) expression in generated code.
pub const MAX_INLINE_DEPTH: usize = 24;

fn is_atom(node: &Node) -> bool {
    matches!(node, Node::Const(_) | Node::Sym(_))
}

/// Plans the evaluation of `roots` (with multiplicity: a root listed twice counts twice).
pub fn schedule(g: &Graph, roots: &[Id]) -> Schedule {
    let cone = g.cone(roots);
    let mut uses: HashMap<Id, usize> = HashMap::new();
    for &id in &cone {
        for c in g.node(id).children() {
            *uses.entry(c).or_default() += 1;
        }
    }
    for &r in roots {
        *uses.entry(r).or_default() += 1;
    }
    let mut sines: HashMap<Id, Id> = HashMap::new();
    let mut cosines: HashMap<Id, Id> = HashMap::new();
    for &id in &cone {
        match *g.node(id) {
            Node::Call(Func::Sin, x) => {
                sines.insert(x, id);
            }
            Node::Call(Func::Cos, x) => {
                cosines.insert(x, id);
            }
            _ => {}
        }
    }
    let mut sincos = HashMap::new();
    for (x, s) in sines {
        if let Some(&c) = cosines.get(&x) {
            sincos.insert(s, (s, c));
            sincos.insert(c, (s, c));
        }
    }
    let mut bound = HashSet::new();
    for &id in &cone {
        let node = g.node(id);
        if is_atom(node) {
            continue;
        }
        let used = uses.get(&id).copied().unwrap_or(0);
        let bind = match node {
            // Negations are free where a sum absorbs them; they are never bound themselves,
            // but a shared negation binds its operand.
            Node::Neg(_) => false,
            // sin and cos of one angle come from one `sin_cos`, which needs names.
            Node::Call(..) => used >= 2 || sincos.contains_key(&id),
            _ => used >= 2,
        };
        if bind {
            bound.insert(id);
        }
        match *node {
            Node::Neg(x) if used >= 2 && !is_atom(g.node(x)) => {
                bound.insert(x);
            }
            // x² is printed as x * x, which needs x named.
            Node::PowI(x, 2) if !is_atom(g.node(x)) => {
                bound.insert(x);
            }
            _ => {}
        }
    }
    // Inline expressions are printed recursively; bind any node whose inline expression
    // would nest deeper than MAX_INLINE_DEPTH, so printing (and rustc) never recurse deeply,
    // however long a chain of single-use nodes a model builds.
    let mut depth: HashMap<Id, usize> = HashMap::with_capacity(cone.len());
    for &id in &cone {
        let node = g.node(id);
        if is_atom(node) {
            continue;
        }
        let d = 1 + node.children().map(|c| depth.get(&c).copied().unwrap_or(0)).max().unwrap_or(0);
        if bound.contains(&id) || d > MAX_INLINE_DEPTH {
            bound.insert(id);
            depth.insert(id, 0);
        } else {
            depth.insert(id, d);
        }
    }
    Schedule { cone, bound, sincos }
}

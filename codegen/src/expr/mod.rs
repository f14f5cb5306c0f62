//! The symbolic core: arena, parser, differentiation, evaluation.

pub mod dag;
pub mod diff;
pub mod eval;
pub mod parse;
pub mod subst;

pub use dag::{Func, Graph, Id, Node, Sym, SymKind, Symbol};

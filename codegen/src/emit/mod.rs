//! Stage 4: Rust emission with proc-macro2 + quote, formatted by prettyplease.

pub mod function;
pub mod module;
pub mod ops;
pub mod printer;
pub mod rebase;

pub use module::module;
pub use ops::OpCount;

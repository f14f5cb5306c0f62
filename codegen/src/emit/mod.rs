//! Stage 4: Rust emission: the module's items as proc-macro2 + quote tokens formatted by
//! prettyplease, the function bodies written as text by [`layout`] (the same lines).

pub mod format;
pub mod function;
pub mod layout;
pub mod module;
pub mod ops;
pub mod printer;
pub mod rebase;
pub mod syntax;

pub use module::module;
pub use ops::OpCount;

//! One generated function: signature, body and doc comment with its operation count.

use proc_macro2::{Literal, TokenStream};
use quote::quote;

use super::ops::OpCount;
use super::printer::{ident, Printer};
use super::rebase::DEFAULT_RUNTIME;
use super::syntax::{Expr, Stmt};
use crate::derive::Mat;
use crate::expr::{Graph, Id, SymKind};
use crate::optimize::schedule;
use crate::Trig;

/// The shape of what a function returns, with the expressions of its entries.
pub enum Value {
    /// One expression.
    Scalar(Id),
    /// A column vector.
    Vector(Vec<Id>),
    /// A matrix.
    Matrix(Mat),
    /// A fixed-size array of values (e.g. one matrix per steering angle).
    Array(Vec<Value>),
    /// A struct literal of one of the runtime's types: its name and fields.
    Struct(&'static str, Vec<(&'static str, Value)>),
    /// A geometric pose: position (3) and rotation matrix by rows (9), returned as the
    /// position and the rotation vector (`nmm_runtime::so3::pose`).
    Pose(Vec<Id>),
    /// `Some(value)` of an optional field.
    Some(Box<Value>),
    /// `None` of an optional field.
    None,
}

impl Value {
    /// Whether the value holds a geometric pose (whose rotation vector the runtime computes).
    pub fn has_pose(&self) -> bool {
        match self {
            Value::Pose(_) => true,
            Value::Array(items) => items.iter().any(Value::has_pose),
            Value::Struct(_, fields) => fields.iter().any(|(_, v)| v.has_pose()),
            Value::Some(v) => v.has_pose(),
            _ => false,
        }
    }

    /// Every expression of the value, in the order the generated function returns them.
    pub fn entries(&self, out: &mut Vec<Id>) {
        match self {
            Value::Scalar(id) => out.push(*id),
            Value::Vector(v) | Value::Pose(v) => out.extend(v),
            Value::Matrix(m) => out.extend(&m.data),
            Value::Array(items) => items.iter().for_each(|v| v.entries(out)),
            Value::Struct(_, fields) => fields.iter().for_each(|(_, v)| v.entries(out)),
            Value::Some(v) => v.entries(out),
            Value::None => {}
        }
    }
}

/// The vector arguments a function may take, besides `params`.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Arg {
    /// q, the configuration.
    Q,
    /// u_m, the arm joint velocities.
    ArmInputs,
    /// u_p, the driving velocities.
    DriveInputs,
    /// u_φ, the steering velocities.
    SteeringInputs,
    /// u̇_p, the driving accelerations.
    DriveRates,
    /// ψ, the castor angles.
    Castors,
}

/// A function to generate.
pub struct Function {
    /// The function name in the generated module.
    pub name: &'static str,
    /// First doc paragraph: which mathematical object it returns, with its shape.
    pub doc: String,
    /// Vector arguments it takes, besides `params`.
    pub args: Vec<Arg>,
    /// Its return type.
    pub ret: TokenStream,
    /// What it returns, as expressions.
    pub value: Value,
}

/// Generated code of one function and its operation count.
pub struct Emitted {
    /// The function name.
    pub name: &'static str,
    /// Its code, with the body after the arguments' unpacking left as a placeholder
    /// statement `__nmm_body!(name)` for [`Emitted::body`].
    pub tokens: TokenStream,
    /// The body's statements: constants, bindings and the value.
    pub body: Vec<Stmt>,
    /// Its operation count after CSE.
    pub ops: OpCount,
}

fn print_value(p: &mut Printer<'_>, v: &Value) -> Expr {
    let array = |p: &mut Printer<'_>, ids: &[Id]| Expr::Array(ids.iter().map(|&id| p.entry(id)).collect());
    match v {
        Value::Scalar(id) => p.entry(*id),
        Value::Vector(items) => {
            let items = array(p, items);
            Expr::Call(p.runtime_path("nalgebra::SVector::from"), vec![items])
        }
        Value::Matrix(m) => {
            let rows: Vec<Expr> =
                (0..m.rows).map(|i| Expr::Array((0..m.cols).map(|j| p.entry(m.at(i, j))).collect())).collect();
            Expr::Call(p.runtime_path("matrix"), vec![Expr::Array(rows)])
        }
        Value::Pose(items) => {
            let pos = array(p, &items[..3]);
            let rows = items[3..].chunks(3).map(|row| array(p, row)).collect();
            Expr::Call(p.runtime_path("so3::pose"), vec![pos, Expr::Array(rows)])
        }
        Value::Array(items) => Expr::Array(items.iter().map(|v| print_value(p, v)).collect()),
        Value::Struct(name, fields) => {
            let fields = fields.iter().map(|(field, v)| (*field, print_value(p, v))).collect();
            Expr::Struct(p.runtime_path(name), fields)
        }
        Value::Some(v) => Expr::Call("Some".to_string(), vec![print_value(p, v)]),
        Value::None => Expr::Word("None".to_string()),
    }
}

/// `let [a, _, c] = v.data.0[0];` for the symbols of one vector argument that are used.
fn destructure(
    p: &Printer<'_>,
    arg: &TokenStream,
    len: usize,
    pick: impl Fn(SymKind) -> Option<usize>,
) -> Option<TokenStream> {
    let used = p.symbols_used(pick);
    if used.is_empty() {
        return None;
    }
    let names: Vec<TokenStream> = (0..len)
        .map(|i| match used.get(&i) {
            Some(name) => {
                let n = ident(name);
                quote!(#n)
            }
            None => quote!(_),
        })
        .collect();
    Some(quote! { let [#(#names),*] = #arg.data.0[0]; })
}

/// Emits `f` over the graph `g`; `lens` are the lengths of q, u_m, u_p, u_φ and ψ; generated
/// code reaches the runtime crate through the path `runtime`.
pub fn emit(g: &Graph, f: &Function, lens: [usize; 5], params: &[String], trig: Trig, runtime: &str) -> Emitted {
    let mut roots = Vec::new();
    f.value.entries(&mut roots);
    let mut p = Printer::new(g, schedule(g, &roots), trig, runtime);
    let bindings = p.bindings();
    let value = print_value(&mut p, &f.value);
    let mut body = p.preamble();
    body.extend(bindings);
    body.push(Stmt { pat: None, value });

    let mut inputs = Vec::new();
    let mut unpack = Vec::new();
    for &arg in &f.args {
        type Pick = fn(SymKind) -> Option<usize>;
        let (name, len, ty, pick): (&str, usize, TokenStream, Pick) = match arg {
            Arg::Q => ("q", lens[0], quote!(NQ), |k| if let SymKind::Config(i) = k { Some(i) } else { None }),
            Arg::ArmInputs => {
                ("u_m", lens[1], quote!(NM), |k| if let SymKind::ArmInput(i) = k { Some(i) } else { None })
            }
            Arg::DriveInputs => {
                ("u_p", lens[2], quote!(MP), |k| if let SymKind::DriveInput(i) = k { Some(i) } else { None })
            }
            Arg::SteeringInputs => {
                ("u_phi", lens[3], quote!(NPHI), |k| if let SymKind::SteerInput(i) = k { Some(i) } else { None })
            }
            Arg::DriveRates => {
                ("u_p_dot", lens[2], quote!(MP), |k| if let SymKind::DriveRate(i) = k { Some(i) } else { None })
            }
            Arg::Castors => {
                ("psi", lens[4], quote!(NCASTORS), |k| if let SymKind::Castor(i) = k { Some(i) } else { None })
            }
        };
        let var = ident(name);
        match destructure(&p, &quote!(#var), len, pick) {
            Some(stmt) => {
                unpack.push(stmt);
                inputs.push(quote! { #var: &::nmm_runtime::nalgebra::SVector<T, #ty> });
            }
            None => {
                let unused = ident(&format!("_{name}"));
                inputs.push(quote! { #unused: &::nmm_runtime::nalgebra::SVector<T, #ty> });
            }
        }
    }
    let used_params = p.symbols_used(|k| if let SymKind::Param(i) = k { Some(i) } else { None });
    let params_arg = if used_params.is_empty() { ident("_params") } else { ident("params") };
    for i in used_params.keys() {
        let n = ident(&params[*i]);
        unpack.push(quote! { let #n = params.#n; });
    }

    if f.value.has_pose() {
        // The rotation vector of R, computed by nmm-runtime (`so3::pose`); on its common
        // branch 8 add, 11 mul, 2 div, 2 sqrt and 1 atan2.
        p.ops.call("so3_log");
    }
    let doc = [format!(" {}", f.doc), String::new(), format!(" Operation count after CSE: {}.", p.ops)];
    let name = ident(f.name);
    let ret = &f.ret;
    // The fused functions are what the laws call. Where nmm-runtime builds a copy of each law
    // step for AVX (nmm_runtime::isa: x86-64 without AVX enabled) they are always inlined, so
    // that they are part of that copy instead of a call into baseline code; elsewhere the
    // compiler decides.
    let inline = match f.value {
        Value::Struct(..) => quote! {
            #[cfg_attr(all(target_arch = "x86_64", not(target_feature = "avx")), inline(always))]
            #[cfg_attr(not(all(target_arch = "x86_64", not(target_feature = "avx"))), inline)]
        },
        _ => quote!(#[inline]),
    };
    let tokens = quote! {
        #(#[doc = #doc])*
        #inline
        pub fn #name<T: ::nmm_runtime::nalgebra::RealField + Copy>(#(#inputs,)* #params_arg: &Params<T>) -> #ret {
            #(#unpack)*
            __nmm_body!(#name)
        }
    };
    Emitted { name: f.name, tokens, body, ops: p.ops }
}

/// The operation count `roots` would print with as one function's outputs: the measure by
/// which derivation picks between equal forms of an object.
pub fn op_total(g: &Graph, roots: &[Id]) -> usize {
    let mut p = Printer::new(g, schedule(g, roots), Trig::Inline, DEFAULT_RUNTIME);
    p.bindings();
    print_value(&mut p, &Value::Vector(roots.to_vec()));
    p.ops.total()
}

/// A `usize` literal.
pub fn usize_lit(n: usize) -> Literal {
    Literal::usize_unsuffixed(n)
}

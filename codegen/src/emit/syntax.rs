//! The few constructs a generated body is made of, as a small tree that is written as text:
//! laid out into lines ([`Stmt::layout`], the boxes prettyplease builds for each construct)
//! or on one line ([`Stmt::flat`], for prettyplease to parse and format instead).

use super::layout::{Doc, INDENT};

/// An expression of a generated body.
#[derive(Clone)]
pub enum Expr {
    /// An identifier, a path or a literal.
    Word(String),
    /// `-x`.
    Neg(Box<Expr>),
    /// `l op r`.
    Binary(Box<Expr>, &'static str, Box<Expr>),
    /// `(x)`.
    Paren(Box<Expr>),
    /// `receiver.method(args)`.
    Method(Box<Expr>, &'static str, Vec<Expr>),
    /// `path(args)`.
    Call(String, Vec<Expr>),
    /// `[elements]`.
    Array(Vec<Expr>),
    /// `Path { field: value, .. }`.
    Struct(String, Vec<(&'static str, Expr)>),
}

/// A pattern of a `let`.
pub enum Pat {
    /// A binding.
    Name(String),
    /// `_`.
    Wild,
    /// `(a, b)`.
    Tuple(Vec<Pat>),
    /// `[a, b]`.
    Slice(Vec<Pat>),
    /// `pattern: Type`.
    Typed(Box<Pat>, &'static str),
}

/// A statement of a body: `let pat = value;`, or the body's value when `pat` is `None`.
pub struct Stmt {
    /// What the value is bound to.
    pub pat: Option<Pat>,
    /// The value.
    pub value: Expr,
}

impl Expr {
    /// `l op r`.
    pub fn binary(l: Expr, op: &'static str, r: Expr) -> Expr {
        Expr::Binary(Box::new(l), op, Box::new(r))
    }

    /// `x.method(args)`.
    pub fn method(x: Expr, method: &'static str, args: Vec<Expr>) -> Expr {
        Expr::Method(Box::new(x), method, args)
    }

    fn flat(&self, out: &mut String) {
        match self {
            Expr::Word(w) => out.push_str(w),
            Expr::Neg(x) => {
                out.push('-');
                x.flat(out);
            }
            Expr::Binary(l, op, r) => {
                l.flat(out);
                out.push(' ');
                out.push_str(op);
                out.push(' ');
                r.flat(out);
            }
            Expr::Paren(x) => {
                out.push('(');
                x.flat(out);
                out.push(')');
            }
            Expr::Method(x, m, args) => {
                x.flat(out);
                out.push('.');
                out.push_str(m);
                flat_list(args, "(", ")", out, Expr::flat);
            }
            Expr::Call(path, args) => {
                out.push_str(path);
                flat_list(args, "(", ")", out, Expr::flat);
            }
            Expr::Array(items) => flat_list(items, "[", "]", out, Expr::flat),
            Expr::Struct(path, fields) => {
                out.push_str(path);
                out.push_str(" {");
                for (i, (name, v)) in fields.iter().enumerate() {
                    out.push_str(if i == 0 { " " } else { ", " });
                    out.push_str(name);
                    out.push_str(": ");
                    v.flat(out);
                }
                out.push_str(" }");
            }
        }
    }

    /// prettyplease's `expr`.
    fn layout(&self, d: &mut Doc) {
        match self {
            Expr::Word(w) => d.word(w),
            Expr::Neg(x) => {
                d.word("-");
                x.layout(d);
            }
            Expr::Binary(l, op, r) => {
                d.ibox(INDENT);
                d.ibox(-INDENT);
                l.layout(d);
                d.end();
                d.space();
                d.word(op);
                d.word(" ");
                r.layout(d);
                d.end();
            }
            Expr::Paren(x) => {
                d.word("(");
                x.layout(d);
                d.word(")");
            }
            Expr::Method(..) => {
                d.cbox(INDENT);
                self.method_chain(false, false, d);
                d.end();
            }
            Expr::Call(path, args) => {
                d.word(path);
                d.word("(");
                call_args(args, d);
                d.word(")");
            }
            Expr::Array(items) => {
                d.word("[");
                d.cbox(INDENT);
                d.zerobreak();
                for (i, item) in items.iter().enumerate() {
                    item.layout(d);
                    d.trailing_comma(i + 1 == items.len());
                }
                d.offset(-INDENT);
                d.end();
                d.word("]");
            }
            Expr::Struct(path, fields) => {
                d.cbox(INDENT);
                d.ibox(-INDENT);
                d.word(path);
                d.end();
                d.word(" {");
                d.space_if_nonempty();
                for (i, (name, v)) in fields.iter().enumerate() {
                    d.word(name);
                    d.word(": ");
                    d.ibox(0);
                    v.layout(d);
                    d.end();
                    d.trailing_comma_or_space(i + 1 == fields.len());
                }
                d.offset(-INDENT);
                d.end_with_max_width(34);
                d.word("}");
            }
        }
    }

    /// The expression at the start of a line (a body's value): a method call on a short
    /// name does not break before its dot there.
    fn layout_line_start(&self, d: &mut Doc) {
        match self {
            Expr::Method(receiver, ..) => {
                d.cbox(INDENT);
                let unindent = receiver.is_short_name();
                self.method_chain(true, unindent, d);
                d.end();
            }
            _ => self.layout(d),
        }
    }

    fn is_short_name(&self) -> bool {
        matches!(self, Expr::Word(w) if w.len() <= INDENT as usize && !w.contains(':') && !w.starts_with(|c: char| c.is_ascii_digit()))
    }

    /// prettyplease's `prefix_subexpr` of a method's receiver.
    fn receiver(&self, line_start: bool, d: &mut Doc) {
        match self {
            Expr::Method(..) => self.method_chain(line_start, false, d),
            Expr::Call(path, args) => {
                d.cbox(-INDENT);
                d.word(path);
                d.end();
                d.word("(");
                call_args(args, d);
                d.word(")");
            }
            _ => {
                d.cbox(-INDENT);
                self.layout(d);
                d.end();
            }
        }
    }

    /// prettyplease's `prefix_subexpr_method_call`.
    fn method_chain(&self, line_start: bool, unindent_args: bool, d: &mut Doc) {
        let Expr::Method(receiver, method, args) = self else { return };
        receiver.receiver(line_start, d);
        if !(line_start && receiver.is_short_name()) {
            d.zerobreak();
        }
        d.word(".");
        d.word(method);
        d.cbox(if unindent_args { -INDENT } else { 0 });
        d.word("(");
        call_args(args, d);
        d.word(")");
        d.end();
    }
}

fn call_args(args: &[Expr], d: &mut Doc) {
    if let [arg @ (Expr::Array(_) | Expr::Struct(..))] = args {
        arg.layout(d);
        return;
    }
    d.cbox(INDENT);
    d.zerobreak();
    for (i, arg) in args.iter().enumerate() {
        arg.layout(d);
        d.trailing_comma(i + 1 == args.len());
    }
    d.offset(-INDENT);
    d.end();
}

/// `open a, b, c close`, each item written by `flat`.
fn flat_list<T>(items: &[T], open: &str, close: &str, out: &mut String, flat: impl Fn(&T, &mut String)) {
    out.push_str(open);
    for (i, item) in items.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        flat(item, out);
    }
    out.push_str(close);
}

impl Pat {
    fn flat(&self, out: &mut String) {
        match self {
            Pat::Name(n) => out.push_str(n),
            Pat::Wild => out.push('_'),
            Pat::Tuple(items) => flat_list(items, "(", ")", out, Pat::flat),
            Pat::Slice(items) => flat_list(items, "[", "]", out, Pat::flat),
            Pat::Typed(p, ty) => {
                p.flat(out);
                out.push_str(": ");
                out.push_str(ty);
            }
        }
    }

    fn layout(&self, d: &mut Doc) {
        match self {
            Pat::Name(n) => d.word(n),
            Pat::Wild => d.word("_"),
            Pat::Tuple(items) => {
                d.word("(");
                d.cbox(INDENT);
                d.zerobreak();
                for (i, p) in items.iter().enumerate() {
                    p.layout(d);
                    if items.len() == 1 {
                        d.zerobreak();
                    } else {
                        d.trailing_comma(i + 1 == items.len());
                    }
                }
                d.offset(-INDENT);
                d.end();
                d.word(")");
            }
            Pat::Slice(items) => {
                d.word("[");
                for (i, p) in items.iter().enumerate() {
                    p.layout(d);
                    d.trailing_comma(i + 1 == items.len());
                }
                d.word("]");
            }
            Pat::Typed(p, ty) => {
                p.layout(d);
                d.word(": ");
                d.word(ty);
            }
        }
    }
}

impl Stmt {
    /// The statement on one line, unformatted.
    pub fn flat(&self, out: &mut String) {
        if let Some(pat) = &self.pat {
            out.push_str("let ");
            pat.flat(out);
            out.push_str(" = ");
            self.value.flat(out);
            out.push_str(";\n");
        } else {
            self.value.flat(out);
            out.push('\n');
        }
    }

    /// The statement laid out in lines starting `indent` spaces in, as prettyplease prints it.
    pub fn layout(&self, indent: usize, out: &mut String) {
        let mut d = Doc::new();
        d.ibox(0);
        match &self.pat {
            Some(pat) => {
                d.word("let ");
                pat.layout(&mut d);
                d.word(" = ");
                d.neverbreak();
                self.value.layout(&mut d);
                d.end();
                d.word(";");
            }
            None => {
                self.value.layout_line_start(&mut d);
                d.end();
            }
        }
        d.print(indent, out);
    }
}

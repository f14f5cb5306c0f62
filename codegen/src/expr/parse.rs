//! Parser for expression strings in model files.
//!
//! Grammar (precedence from low to high): `+ -`, `* /`, unary minus, `^` (right
//! associative, so `-x^2 = -(x^2)` and `a^b^c = a^(b^c)`), then numbers, names,
//! parenthesised expressions and calls `sin cos tan sqrt exp ln abs` (one argument) and
//! `atan2(y, x)`. Errors carry the 1-based character column where the problem is.

use std::fmt;

use super::dag::{Func, Graph, Id};

/// A parse error at a 1-based character column.
#[derive(Clone, Debug, PartialEq)]
pub struct ParseError {
    /// Column (1-based, in characters) where the problem is.
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "column {}: {}", self.column, self.message)
    }
}

/// Nesting deeper than this is refused rather than risking the stack.
pub const MAX_DEPTH: usize = 256;

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Op(char),
    End,
}

struct Lexed {
    tok: Tok,
    column: usize,
}

fn lex(src: &str) -> Result<Vec<Lexed>, ParseError> {
    let chars: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let column = i + 1;
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    i = j;
                    while i < chars.len() && chars[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let text: String = chars[start..i].iter().collect();
            let value: f64 =
                text.parse().map_err(|_| ParseError { column, message: format!("malformed number `{text}`") })?;
            if !value.is_finite() {
                return Err(ParseError { column, message: format!("number `{text}` is out of range") });
            }
            out.push(Lexed { tok: Tok::Num(value), column });
        } else if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            out.push(Lexed { tok: Tok::Name(chars[start..i].iter().collect()), column });
        } else if "+-*/^(),".contains(c) {
            out.push(Lexed { tok: Tok::Op(c), column });
            i += 1;
        } else {
            return Err(ParseError { column, message: format!("unexpected character `{c}`") });
        }
    }
    out.push(Lexed { tok: Tok::End, column: chars.len() + 1 });
    Ok(out)
}

struct Parser<'a> {
    toks: Vec<Lexed>,
    pos: usize,
    depth: usize,
    g: &'a mut Graph,
    resolve: &'a dyn Fn(&str) -> Option<Id>,
}

/// Parses `src` into `g`, resolving names with `resolve`.
pub fn parse(src: &str, g: &mut Graph, resolve: &dyn Fn(&str) -> Option<Id>) -> Result<Id, ParseError> {
    let toks = lex(src)?;
    let mut p = Parser { toks, pos: 0, depth: 0, g, resolve };
    let e = p.sum()?;
    match p.peek() {
        Tok::End => Ok(e),
        tok => Err(p.error(format!("unexpected {} after a complete expression", describe(tok)))),
    }
}

fn describe(tok: &Tok) -> String {
    match tok {
        Tok::Num(v) => format!("number `{v}`"),
        Tok::Name(n) => format!("name `{n}`"),
        Tok::Op(c) => format!("`{c}`"),
        Tok::End => "end of expression".to_string(),
    }
}

impl Parser<'_> {
    fn peek(&self) -> &Tok {
        &self.toks[self.pos].tok
    }

    fn column(&self) -> usize {
        self.toks[self.pos].column
    }

    fn error(&self, message: String) -> ParseError {
        ParseError { column: self.column(), message }
    }

    fn eat(&mut self, op: char) -> bool {
        if *self.peek() == Tok::Op(op) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn expect(&mut self, op: char) -> Result<(), ParseError> {
        if self.eat(op) {
            Ok(())
        } else {
            Err(self.error(format!("expected `{op}`, found {}", describe(self.peek()))))
        }
    }

    fn enter(&mut self) -> Result<(), ParseError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self.error(format!("expression nested deeper than {MAX_DEPTH} levels")));
        }
        Ok(())
    }

    fn sum(&mut self) -> Result<Id, ParseError> {
        let mut acc = self.product()?;
        loop {
            if self.eat('+') {
                let r = self.product()?;
                acc = self.g.add(acc, r);
            } else if self.eat('-') {
                let r = self.product()?;
                acc = self.g.sub(acc, r);
            } else {
                return Ok(acc);
            }
        }
    }

    fn product(&mut self) -> Result<Id, ParseError> {
        let mut acc = self.unary()?;
        loop {
            if self.eat('*') {
                let r = self.unary()?;
                acc = self.g.mul(acc, r);
            } else if self.eat('/') {
                let r = self.unary()?;
                acc = self.g.div(acc, r);
            } else {
                return Ok(acc);
            }
        }
    }

    fn unary(&mut self) -> Result<Id, ParseError> {
        self.enter()?;
        let e = if self.eat('-') {
            let x = self.unary()?;
            self.g.neg(x)
        } else if self.eat('+') {
            self.unary()?
        } else {
            self.power()?
        };
        self.depth -= 1;
        Ok(e)
    }

    fn power(&mut self) -> Result<Id, ParseError> {
        let base = self.atom()?;
        if self.eat('^') {
            // The exponent may carry its own sign: x^-2.
            let exponent = self.unary()?;
            Ok(self.g.pow(base, exponent))
        } else {
            Ok(base)
        }
    }

    fn atom(&mut self) -> Result<Id, ParseError> {
        let column = self.column();
        match self.peek().clone() {
            Tok::Num(v) => {
                self.pos += 1;
                Ok(self.g.constant(v))
            }
            Tok::Op('(') => {
                self.pos += 1;
                self.enter()?;
                let e = self.sum()?;
                self.depth -= 1;
                self.expect(')')?;
                Ok(e)
            }
            Tok::Name(name) => {
                self.pos += 1;
                if *self.peek() == Tok::Op('(') {
                    self.call(&name, column)
                } else if let Some(id) = (self.resolve)(&name) {
                    Ok(id)
                } else if name == "pi" {
                    Ok(self.g.constant(std::f64::consts::PI))
                } else {
                    Err(ParseError { column, message: format!("unknown name `{name}`") })
                }
            }
            tok => Err(self.error(format!("expected a number, a name or `(`, found {}", describe(&tok)))),
        }
    }

    fn call(&mut self, name: &str, column: usize) -> Result<Id, ParseError> {
        self.expect('(')?;
        self.enter()?;
        let first = self.sum()?;
        let e = if name == "atan2" {
            self.expect(',')?;
            let x = self.sum()?;
            self.g.atan2(first, x)
        } else if let Some(f) = Func::from_name(name) {
            self.g.call(f, first)
        } else {
            return Err(ParseError {
                column,
                message: format!("unknown function `{name}` (known: sin cos tan sqrt exp ln abs atan2)"),
            });
        };
        self.depth -= 1;
        self.expect(')')?;
        Ok(e)
    }
}

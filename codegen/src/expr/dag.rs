//! The expression arena: a hash-consed, topologically ordered DAG.
//!
//! Every node is interned, so structurally equal subexpressions are one [`Id`] from the
//! moment they are built; children always have smaller ids than their parents. The
//! constructors simplify as they build (constant folding, 0/1 identities, `x - x`, double
//! negation, sign normalisation), which keeps derivatives small without a separate pass.

use std::collections::HashMap;

/// Index of a node in a [`Graph`]. Children always have smaller ids than parents.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(u32);

impl Id {
    /// Position of the node in the arena.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Index of a symbol (configuration variable, input or parameter) in a [`Graph`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Sym(pub u32);

/// What a symbol stands for in the generated code.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SymKind {
    /// Configuration variable `q[i]`.
    Config(usize),
    /// Arm joint velocity `u_m[i]`.
    ArmInput(usize),
    /// Driving velocity `u_p[i]`.
    DriveInput(usize),
    /// Steering velocity `u_phi[i]`.
    SteerInput(usize),
    /// Driving acceleration `u_p_dot[i]` (u̇_p).
    DriveRate(usize),
    /// Castor angle `psi[i]`.
    Castor(usize),
    /// Model parameter `params.<name>`.
    Param(usize),
}

/// A named symbol.
#[derive(Clone, Debug, PartialEq)]
pub struct Symbol {
    /// Name in model expressions and generated code.
    pub name: String,
    /// What the symbol stands for.
    pub kind: SymKind,
}

/// Unary math functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Func {
    /// sin x.
    Sin,
    /// cos x.
    Cos,
    /// tan x.
    Tan,
    /// √x.
    Sqrt,
    /// eˣ.
    Exp,
    /// ln x.
    Ln,
    /// |x|.
    Abs,
}

impl Func {
    /// The name used in model expressions and in generated code.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Sqrt => "sqrt",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Abs => "abs",
        }
    }

    /// Looks a function up by its expression-string name.
    pub fn from_name(name: &str) -> Option<Func> {
        [Func::Sin, Func::Cos, Func::Tan, Func::Sqrt, Func::Exp, Func::Ln, Func::Abs]
            .into_iter()
            .find(|f| f.name() == name)
    }

    pub(crate) fn apply(self, x: f64) -> f64 {
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Sqrt => x.sqrt(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Abs => x.abs(),
        }
    }
}

/// One node of the DAG. Commutative operands are stored in id order; a constant factor
/// `Mul(c, x)` is always positive and first, signs live in `Neg`.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A finite constant, stored as its bit pattern (never `-0.0`).
    Const(u64),
    /// A symbol.
    Sym(Sym),
    /// a + b.
    Add(Id, Id),
    /// a · b.
    Mul(Id, Id),
    /// a / b.
    Div(Id, Id),
    /// −a.
    Neg(Id),
    /// Integer power, exponent not 0 or 1.
    PowI(Id, i32),
    /// Real power `a^b` with a non-constant-integer exponent.
    Pow(Id, Id),
    /// f(a).
    Call(Func, Id),
    /// `atan2(y, x)`.
    Atan2(Id, Id),
}

impl Node {
    /// The children of the node, in order.
    pub fn children(&self) -> impl Iterator<Item = Id> {
        let (a, b) = match *self {
            Node::Const(_) | Node::Sym(_) => (None, None),
            Node::Neg(a) | Node::PowI(a, _) | Node::Call(_, a) => (Some(a), None),
            Node::Add(a, b) | Node::Mul(a, b) | Node::Div(a, b) | Node::Pow(a, b) | Node::Atan2(a, b) => {
                (Some(a), Some(b))
            }
        };
        a.into_iter().chain(b)
    }
}

/// Arena of interned nodes plus the symbol table.
#[derive(Clone, Debug, Default)]
pub struct Graph {
    nodes: Vec<Node>,
    /// Per node: whether it depends on parameters and constants only.
    constant_in_q: Vec<bool>,
    interned: HashMap<Node, Id>,
    symbols: Vec<Symbol>,
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Graph {
        Graph::default()
    }

    /// The node behind an id.
    pub fn node(&self, id: Id) -> &Node {
        &self.nodes[id.index()]
    }

    /// Number of nodes in the arena.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the arena is empty.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The symbol table entry of a symbol.
    pub fn symbol(&self, sym: Sym) -> &Symbol {
        &self.symbols[sym.0 as usize]
    }

    /// All symbols, in declaration order.
    pub fn symbols(&self) -> impl Iterator<Item = (Sym, &Symbol)> {
        self.symbols.iter().enumerate().map(|(i, s)| (Sym(i as u32), s))
    }

    /// Declares a symbol and returns its node.
    pub fn declare(&mut self, name: &str, kind: SymKind) -> Id {
        let sym = Sym(self.symbols.len() as u32);
        self.symbols.push(Symbol { name: name.to_string(), kind });
        self.intern(Node::Sym(sym))
    }

    /// Whether a node depends on parameters and constants only (not on q or the inputs).
    pub fn is_parametric(&self, id: Id) -> bool {
        self.constant_in_q[id.index()]
    }

    /// The value of a constant node, if it is one.
    pub fn as_const(&self, id: Id) -> Option<f64> {
        match self.nodes[id.index()] {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    fn intern(&mut self, node: Node) -> Id {
        if let Some(&id) = self.interned.get(&node) {
            return id;
        }
        debug_assert!(node.children().all(|c| c.index() < self.nodes.len()));
        let id = Id(self.nodes.len() as u32);
        let fixed = match node {
            Node::Const(_) => true,
            Node::Sym(s) => matches!(self.symbols[s.0 as usize].kind, SymKind::Param(_)),
            _ => node.children().all(|c| self.constant_in_q[c.index()]),
        };
        self.constant_in_q.push(fixed);
        self.nodes.push(node.clone());
        self.interned.insert(node, id);
        id
    }

    /// A constant. Non-finite results of folding are kept unfolded by the callers.
    pub fn constant(&mut self, value: f64) -> Id {
        debug_assert!(value.is_finite());
        let value = if value == 0.0 { 0.0 } else { value };
        self.intern(Node::Const(value.to_bits()))
    }

    /// The constant 0.
    pub fn zero(&mut self) -> Id {
        self.constant(0.0)
    }

    /// The constant 1.
    pub fn one(&mut self) -> Id {
        self.constant(1.0)
    }

    fn folded(&mut self, value: f64) -> Option<Id> {
        value.is_finite().then(|| self.constant(value))
    }

    /// Splits `c * x` into `(c, x)`; anything else is `(1, x)`.
    fn coefficient(&self, id: Id) -> (f64, Option<Id>) {
        match self.nodes[id.index()] {
            Node::Const(bits) => (f64::from_bits(bits), None),
            Node::Mul(a, b) => match self.as_const(a) {
                Some(c) => (c, Some(b)),
                None => (1.0, Some(id)),
            },
            Node::Neg(a) => {
                let (c, x) = self.coefficient(a);
                (-c, x)
            }
            _ => (1.0, Some(id)),
        }
    }

    /// a + b, simplified.
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => {
                if let Some(id) = self.folded(x + y) {
                    return id;
                }
            }
            (Some(0.0), None) => return b,
            (None, Some(0.0)) => return a,
            _ => {}
        }
        // Like terms: c1*x + c2*x = (c1 + c2)*x, which also covers x - x = 0 and x + x = 2x.
        if let ((ca, Some(xa)), (cb, Some(xb))) = (self.coefficient(a), self.coefficient(b)) {
            if xa == xb && (ca + cb).is_finite() {
                let c = self.constant(ca + cb);
                return self.mul(c, xa);
            }
        }
        // -a + -b = -(a + b): keeps signs outermost, where a parent sum absorbs them.
        if let (Node::Neg(x), Node::Neg(y)) = (self.node(a).clone(), self.node(b).clone()) {
            let s = self.add(x, y);
            return self.neg(s);
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Add(a, b))
    }

    /// a − b, simplified.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        let nb = self.neg(b);
        self.add(a, nb)
    }

    /// −a, simplified.
    pub fn neg(&mut self, a: Id) -> Id {
        match self.nodes[a.index()].clone() {
            Node::Const(bits) => self.constant(-f64::from_bits(bits)),
            Node::Neg(x) => x,
            _ => self.intern(Node::Neg(a)),
        }
    }

    /// a · b, simplified.
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => {
                if let Some(id) = self.folded(x * y) {
                    return id;
                }
            }
            (Some(c), None) | (None, Some(c)) => {
                let x = if self.as_const(a).is_some() { b } else { a };
                if c == 0.0 {
                    return self.zero();
                }
                if c == 1.0 {
                    return x;
                }
                if c == -1.0 {
                    return self.neg(x);
                }
                return self.scale(c, x);
            }
            _ => {}
        }
        // Signs move outwards: (-a) * b = -(a * b).
        if let Node::Neg(x) = *self.node(a) {
            let p = self.mul(x, b);
            return self.neg(p);
        }
        if let Node::Neg(y) = *self.node(b) {
            let p = self.mul(a, y);
            return self.neg(p);
        }
        // Constant factors move outwards too: (c*x) * y = c * (x*y).
        if let (c, Some(x)) = self.coefficient(a) {
            if c != 1.0 {
                let p = self.mul(x, b);
                return self.scale(c, p);
            }
        }
        if let (c, Some(y)) = self.coefficient(b) {
            if c != 1.0 {
                let p = self.mul(a, y);
                return self.scale(c, p);
            }
        }
        if a == b {
            return self.powi(a, 2);
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Mul(a, b))
    }

    /// `c * x` for a constant `c` not in {0, 1, -1} and a non-constant `x`.
    fn scale(&mut self, c: f64, x: Id) -> Id {
        match self.nodes[x.index()].clone() {
            // Fold c * (k * y) into (c k) * y unless c k overflows.
            Node::Mul(k, y) if self.as_const(k).is_some_and(|k| (c * k).is_finite()) => {
                let k = self.as_const(k).unwrap_or(1.0);
                let ck = self.constant(c * k);
                self.mul(ck, y)
            }
            Node::Neg(y) => self.scale(-c, y),
            _ if c < 0.0 => {
                let p = self.scale(-c, x);
                self.neg(p)
            }
            _ if c == 1.0 => x,
            _ => {
                let k = self.constant(c);
                self.intern(Node::Mul(k, x))
            }
        }
    }

    /// a / b, simplified.
    pub fn div(&mut self, a: Id, b: Id) -> Id {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) if y != 0.0 => {
                if let Some(id) = self.folded(x / y) {
                    return id;
                }
            }
            (Some(0.0), _) => return self.zero(),
            (_, Some(1.0)) => return a,
            (_, Some(-1.0)) => return self.neg(a),
            (_, Some(y)) if y != 0.0 => {
                // Division by a constant is a multiplication by its reciprocal.
                if let Some(r) = self.folded(1.0 / y) {
                    return self.mul(r, a);
                }
            }
            _ => {}
        }
        if a == b {
            return self.one();
        }
        if let Node::Neg(x) = *self.node(a) {
            let q = self.div(x, b);
            return self.neg(q);
        }
        if let Node::Neg(y) = *self.node(b) {
            let q = self.div(a, y);
            return self.neg(q);
        }
        if let (c, Some(x)) = self.coefficient(a) {
            if c != 1.0 {
                let q = self.div(x, b);
                return self.scale(c, q);
            }
        }
        // Division by a parameter expression is a multiplication by its reciprocal, so that
        // a function dividing by ℓ several times divides once; the printer writes a
        // reciprocal used only once back as a division.
        if self.is_parametric(b) && self.as_const(a) != Some(1.0) {
            let one = self.one();
            let r = self.intern(Node::Div(one, b));
            return self.mul(a, r);
        }
        self.intern(Node::Div(a, b))
    }

    /// aⁿ, simplified.
    pub fn powi(&mut self, a: Id, n: i32) -> Id {
        if let Some(x) = self.as_const(a) {
            if let Some(id) = self.folded(x.powi(n)) {
                return id;
            }
        }
        match n {
            0 => return self.one(),
            1 => return a,
            _ => {}
        }
        match self.nodes[a.index()].clone() {
            Node::PowI(x, m) => match m.checked_mul(n) {
                Some(mn) => self.powi(x, mn),
                None => self.intern(Node::PowI(a, n)),
            },
            Node::Neg(x) if n % 2 == 0 => self.powi(x, n),
            Node::Neg(x) => {
                let p = self.powi(x, n);
                self.neg(p)
            }
            _ => self.intern(Node::PowI(a, n)),
        }
    }

    /// a^b, simplified.
    pub fn pow(&mut self, a: Id, b: Id) -> Id {
        if let Some(e) = self.as_const(b) {
            if e.fract() == 0.0 && e.abs() <= 64.0 {
                return self.powi(a, e as i32);
            }
            if e == 0.5 {
                return self.call(Func::Sqrt, a);
            }
        }
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            if let Some(id) = self.folded(x.powf(y)) {
                return id;
            }
        }
        self.intern(Node::Pow(a, b))
    }

    /// f(a), folded where a is constant.
    pub fn call(&mut self, f: Func, a: Id) -> Id {
        if let Some(x) = self.as_const(a) {
            if let Some(id) = self.folded(f.apply(x)) {
                return id;
            }
        }
        match (f, self.nodes[a.index()].clone()) {
            // Odd functions pull the sign out, even ones drop it.
            (Func::Sin | Func::Tan, Node::Neg(x)) => {
                let y = self.call(f, x);
                self.neg(y)
            }
            (Func::Cos | Func::Abs, Node::Neg(x)) => self.call(f, x),
            (Func::Sqrt, Node::PowI(x, 2)) => self.call(Func::Abs, x),
            (Func::Ln, Node::Call(Func::Exp, x)) => x,
            (Func::Abs, Node::Call(Func::Abs | Func::Sqrt | Func::Exp, _)) => a,
            _ => self.intern(Node::Call(f, a)),
        }
    }

    /// atan2(y, x), simplified.
    pub fn atan2(&mut self, y: Id, x: Id) -> Id {
        if let (Some(a), Some(b)) = (self.as_const(y), self.as_const(x)) {
            if let Some(id) = self.folded(a.atan2(b)) {
                return id;
            }
        }
        self.intern(Node::Atan2(y, x))
    }

    /// Every node `roots` depend on, in topological (id) order.
    pub fn cone(&self, roots: &[Id]) -> Vec<Id> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<Id> = roots.to_vec();
        let mut out = Vec::new();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut seen[id.index()], true) {
                continue;
            }
            out.push(id);
            stack.extend(self.nodes[id.index()].children());
        }
        out.sort_unstable();
        out
    }

    /// Whether any of `roots` depends on a symbol for which `pred` holds.
    pub fn depends_on(&self, roots: &[Id], pred: impl Fn(&Symbol) -> bool) -> bool {
        self.cone(roots).into_iter().any(|id| match self.nodes[id.index()] {
            Node::Sym(s) => pred(self.symbol(s)),
            _ => false,
        })
    }
}

//! Compilation of a tree to a flat postfix program over a fixed stack:
//! names are resolved once to state slots or constants, constant
//! sub-expressions are folded, and evaluation allocates nothing.

use super::ast::{BinOp, Expr, ExprKind, Func, Type};
use super::span::Span;
use crate::automaton::{Cmp, eq_margin};
use std::fmt;

/// What a name stands for when an expression is compiled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Slot {
    /// The `i`-th real of the state.
    Var(usize),
    /// A fixed value (a parameter).
    Const(f64),
}

/// The names an expression may use. One required method.
pub trait Scope {
    /// What `name` stands for, `None` if it is unknown.
    fn lookup(&self, name: &str) -> Option<Slot>;

    /// The known names, listed in "unknown name" errors.
    fn known(&self) -> Vec<String> {
        Vec::new()
    }
}

/// A [`Scope`] of named state variables (slots in declaration order) and
/// named parameters with their values.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Names {
    variables: Vec<String>,
    parameters: Vec<(String, f64)>,
}

impl Names {
    /// Variables `vars`, slot `i` for `vars[i]`, and no parameter.
    pub fn new<S: AsRef<str>>(vars: &[S]) -> Names {
        Names {
            variables: vars.iter().map(|s| s.as_ref().to_string()).collect(),
            parameters: Vec::new(),
        }
    }

    /// Adds the parameter `name` with value `value` (a later one of the same
    /// name replaces it).
    #[must_use]
    pub fn parameter(mut self, name: &str, value: f64) -> Names {
        self.parameters.retain(|(n, _)| n != name);
        self.parameters.push((name.to_string(), value));
        self
    }

    /// The variables, in slot order.
    pub fn variables(&self) -> &[String] {
        &self.variables
    }
}

impl Scope for Names {
    fn lookup(&self, name: &str) -> Option<Slot> {
        if let Some(i) = self.variables.iter().position(|v| v == name) {
            return Some(Slot::Var(i));
        }
        self.parameters
            .iter()
            .find(|(n, _)| n == name)
            .map(|&(_, v)| Slot::Const(v))
    }

    fn known(&self) -> Vec<String> {
        self.variables
            .iter()
            .cloned()
            .chain(self.parameters.iter().map(|(n, _)| n.clone()))
            .collect()
    }
}

/// Looks `name` up in `scope`, then among the constants of the language
/// (`pi`); the error lists what is known.
pub(crate) fn resolve(scope: &dyn Scope, name: &str, span: Span) -> Result<Slot, CompileError> {
    if let Some(s) = scope.lookup(name) {
        return Ok(s);
    }
    if name == "pi" {
        return Ok(Slot::Const(std::f64::consts::PI));
    }
    Err(CompileError {
        kind: CompileErrorKind::UnknownName {
            name: name.to_string(),
            known: scope.known().join(", "),
        },
        span,
    })
}

/// Why a tree could not be compiled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CompileErrorKind {
    /// A name that is neither a variable nor a parameter.
    #[error("unknown name `{name}` (known: {known})")]
    UnknownName {
        /// The name.
        name: String,
        /// The names the scope knows, comma-separated.
        known: String,
    },
    /// `x'` outside the left of a flow equation.
    #[error("`{name}'` is only allowed on the left of a flow equation `{name}' = ...`")]
    Primed {
        /// The name.
        name: String,
    },
    /// An atom, `\` or `g(..)`: conditions over named atoms are guards of
    /// the automaton ([`Expr::skeleton`]), not programs.
    #[error("`{text}` is a condition over named atoms, which only a guard can hold")]
    NotCompilable {
        /// The node, printed.
        text: String,
    },
    /// The program would need more than [`STACK`] intermediate values.
    #[error("expression needs more than {max} intermediate values")]
    TooLarge {
        /// The limit.
        max: usize,
    },
}

/// An error while compiling, with the span of the node concerned.
#[derive(Debug, Clone, PartialEq)]
pub struct CompileError {
    /// What is wrong.
    pub kind: CompileErrorKind,
    /// Where, in bytes of the text the tree was parsed from.
    pub span: Span,
}

impl fmt::Display for CompileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.kind.fmt(f)
    }
}

impl std::error::Error for CompileError {}

/// Size of the evaluation stack: a program that would need more is refused
/// at compile time, so evaluation needs no allocation and no bounds growth.
pub const STACK: usize = 64;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Const(f64),
    Var(u32),
    Neg,
    Bin(BinOp),
    F1(Func),
    F2(Func),
    Cmp(Cmp),
    Not,
    And,
    Or,
}

/// A compiled expression: postfix code over a fixed stack of [`STACK`]
/// reals. Conditions evaluate to `1.0` (true) or `0.0` (false).
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    ops: Box<[Op]>,
    ty: Type,
    /// One more than the largest state slot read, 0 when none is.
    arity: usize,
}

/// Truth of `a cmp b`; `==` within `δ(b)` ([`eq_margin`]), as linear
/// atoms do.
pub(crate) fn compare(c: Cmp, a: f64, b: f64) -> bool {
    match c {
        Cmp::Le => a <= b,
        Cmp::Lt => a < b,
        Cmp::Ge => a >= b,
        Cmp::Gt => a > b,
        Cmp::Eq => (a - b).abs() <= eq_margin(b),
    }
}

fn truth(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

impl Program {
    /// Compiles `e`, resolving names in `scope` (and `pi`).
    pub fn compile(e: &Expr, scope: &dyn Scope) -> Result<Program, CompileError> {
        let mut ops = Vec::new();
        let mut arity = 0;
        emit(e, scope, &mut ops, &mut arity)?;
        let need = stack_need(&ops);
        if need > STACK {
            return Err(CompileError {
                kind: CompileErrorKind::TooLarge { max: STACK },
                span: e.span,
            });
        }
        Ok(Program {
            ops: ops.into_boxed_slice(),
            ty: e.ty(),
            arity,
        })
    }

    /// Its type.
    pub fn ty(&self) -> Type {
        self.ty
    }

    /// How many reals of the state it reads: one more than the largest slot.
    pub fn arity(&self) -> usize {
        self.arity
    }

    /// The value when it reads no variable (everything folded).
    pub fn constant(&self) -> Option<f64> {
        match *self.ops {
            [Op::Const(v)] => Some(v),
            _ => None,
        }
    }

    /// Evaluates on the state `x` (a slot past the end of `x` reads `NaN`).
    /// Allocates nothing.
    pub fn eval(&self, x: &[f64]) -> f64 {
        let mut s = [0.0f64; STACK];
        let mut n = 0usize;
        for op in self.ops.iter() {
            match *op {
                Op::Const(v) => {
                    s[n] = v;
                    n += 1;
                }
                Op::Var(i) => {
                    s[n] = x.get(i as usize).copied().unwrap_or(f64::NAN);
                    n += 1;
                }
                Op::Neg => s[n - 1] = -s[n - 1],
                Op::F1(f) => s[n - 1] = f.apply1(s[n - 1]),
                Op::Not => s[n - 1] = truth(s[n - 1] == 0.0),
                Op::Bin(b) => {
                    n -= 1;
                    s[n - 1] = b.apply(s[n - 1], s[n]);
                }
                Op::F2(f) => {
                    n -= 1;
                    s[n - 1] = f.apply2(s[n - 1], s[n]);
                }
                Op::Cmp(c) => {
                    n -= 1;
                    s[n - 1] = truth(compare(c, s[n - 1], s[n]));
                }
                Op::And => {
                    n -= 1;
                    s[n - 1] = truth(s[n - 1] != 0.0 && s[n] != 0.0);
                }
                Op::Or => {
                    n -= 1;
                    s[n - 1] = truth(s[n - 1] != 0.0 || s[n] != 0.0);
                }
            }
        }
        s[0]
    }

    /// Evaluates a condition on `x`.
    pub fn holds(&self, x: &[f64]) -> bool {
        self.eval(x) != 0.0
    }
}

/// The most values on the stack while running `ops`.
fn stack_need(ops: &[Op]) -> usize {
    let (mut n, mut max) = (0usize, 0usize);
    for op in ops {
        match op {
            Op::Const(_) | Op::Var(_) => {
                n += 1;
                max = max.max(n);
            }
            Op::Neg | Op::F1(_) | Op::Not => {}
            _ => n -= 1,
        }
    }
    max
}

/// Appends the code of `e` to `ops`; a node whose operands all folded to
/// constants folds too.
fn emit(
    e: &Expr,
    scope: &dyn Scope,
    ops: &mut Vec<Op>,
    arity: &mut usize,
) -> Result<(), CompileError> {
    let start = ops.len();
    let op = match &e.kind {
        ExprKind::Num(v) => {
            ops.push(Op::Const(*v));
            return Ok(());
        }
        ExprKind::Bool(b) => {
            ops.push(Op::Const(truth(*b)));
            return Ok(());
        }
        ExprKind::Name(n) => {
            ops.push(match resolve(scope, n, e.span)? {
                Slot::Var(i) => {
                    *arity = (*arity).max(i + 1);
                    Op::Var(i as u32)
                }
                Slot::Const(v) => Op::Const(v),
            });
            return Ok(());
        }
        ExprKind::Primed(n) => {
            return Err(CompileError {
                kind: CompileErrorKind::Primed { name: n.clone() },
                span: e.span,
            });
        }
        ExprKind::Atom(_) | ExprKind::GuardRef { .. } | ExprKind::Diff(..) => {
            return Err(CompileError {
                kind: CompileErrorKind::NotCompilable {
                    text: e.to_string(),
                },
                span: e.span,
            });
        }
        ExprKind::Neg(a) => {
            emit(a, scope, ops, arity)?;
            Op::Neg
        }
        ExprKind::Not(a) => {
            emit(a, scope, ops, arity)?;
            Op::Not
        }
        ExprKind::Binary(op, a, b) => {
            emit(a, scope, ops, arity)?;
            emit(b, scope, ops, arity)?;
            Op::Bin(*op)
        }
        ExprKind::Compare(c, a, b) => {
            emit(a, scope, ops, arity)?;
            emit(b, scope, ops, arity)?;
            Op::Cmp(*c)
        }
        ExprKind::And(a, b) => {
            emit(a, scope, ops, arity)?;
            emit(b, scope, ops, arity)?;
            Op::And
        }
        ExprKind::Or(a, b) => {
            emit(a, scope, ops, arity)?;
            emit(b, scope, ops, arity)?;
            Op::Or
        }
        ExprKind::Call(f, args) => {
            emit(&args[0], scope, ops, arity)?;
            if args.len() == 1 {
                Op::F1(*f)
            } else {
                // `min(a, b, c)` is `min(min(a, b), c)`.
                for a in &args[1..args.len() - 1] {
                    emit(a, scope, ops, arity)?;
                    ops.push(Op::F2(*f));
                }
                emit(&args[args.len() - 1], scope, ops, arity)?;
                Op::F2(*f)
            }
        }
    };
    ops.push(op);
    if ops[start..].iter().all(|o| !matches!(o, Op::Var(_))) {
        let p = Program {
            ops: ops[start..].to_vec().into_boxed_slice(),
            ty: e.ty(),
            arity: 0,
        };
        let v = p.eval(&[]);
        ops.truncate(start);
        ops.push(Op::Const(v));
    }
    Ok(())
}

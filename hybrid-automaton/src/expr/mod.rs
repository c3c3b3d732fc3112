//! The expression language of model files: real expressions over named
//! variables and parameters, conditions (comparisons joined by `&`, `|`,
//! `!`), flow equations `x' = e` and assignments `x := e`.
//!
//! | step | here |
//! |---|---|
//! | text → tree, with byte spans | [`Expr::parse`], [`Expr::parse_real`], [`Expr::parse_condition`], [`Assignment::parse`]; [`Expr::parse_with`] a [`Dialect`] that also knows atom names and `g(source, target)`; errors are [`ParseError`] with a [`Span`] ([`Span::line_col`] gives line:column) |
//! | tree → text | `Display`, with the fewest parentheses that parse back to the same tree |
//! | tree → evaluator | [`Program::compile`] against a [`Scope`] (e.g. [`Names`]): names resolved to state slots or constants, constants folded, evaluation without allocation |
//! | tree → linear constraint | [`Affine::of`] and [`AffineComparison::of`]: exact coefficients per variable, so the verifier's LP checks apply |
//! | tree → tree | [`Expr::substitute`] (a reset's right-hand sides for the names) |
//! | condition → guard | [`Expr::skeleton`]: the `&`/`|`/`!` structure as a [`Guard`](crate::Guard) over atoms the caller names |
//!
//! The grammar and the decisions behind it are in `docs/design/expressions.md`.
//!
//! ```
//! use hybrid_automaton::automaton::Cmp;
//! use hybrid_automaton::expr::{AffineComparison, Expr, Names, Program};
//!
//! let names = Names::new(&["theta", "phi"]).parameter("slope", 0.009);
//! let g = Expr::parse_condition("phi - 2*theta <= 0 & theta < 0").unwrap();
//! let p = Program::compile(&g, &names).unwrap();
//! assert!(p.holds(&[-0.2, -0.5]));
//!
//! // Each comparison is affine: coefficients per variable and a constant.
//! let first = Expr::parse_condition("phi - 2*theta <= slope").unwrap();
//! let Some(AffineComparison::Linear(c)) = AffineComparison::of(&first, &names, 2).unwrap() else {
//!     panic!("affine");
//! };
//! assert_eq!((c.a, c.cmp, c.b), (vec![-2.0, 1.0], Cmp::Le, 0.009));
//!
//! // Errors carry a span: line and column in the text.
//! let e = Expr::parse_condition("theta +").unwrap_err();
//! assert_eq!(e.line_col("theta +").to_string(), "1:8");
//! ```

mod affine;
mod ast;
mod compile;
mod condition;
mod dialect;
mod error;
mod lexer;
mod parser;
mod print;
mod span;
mod transform;

pub use affine::{Affine, AffineComparison};
pub use ast::{Arity, Assignment, AssignmentKind, BinOp, Expr, ExprKind, Func, Type};
pub use compile::{CompileError, CompileErrorKind, Names, Program, STACK, Scope, Slot};
pub use dialect::Dialect;
pub use error::{ParseError, ParseErrorKind};
pub use parser::MAX_EXPR_DEPTH;
pub use span::{LineCol, Span};
pub(crate) use transform::{Bound, PrimedConstant, and_all, conjuncts, rebind, value};

#[cfg(test)]
mod tests;

//! The parser: a hand-written precedence-climbing (Pratt) parser over the
//! tokens of [`super::lexer`], which types the tree as it builds it and
//! bounds its nesting. Why not a parser crate: `docs/design/expressions.md`.

use super::ast::{Arity, Assignment, AssignmentKind, BinOp, Expr, ExprKind, Func, Type};
use super::dialect::{Dialect, Mode};
use super::error::{ParseError, ParseErrorKind};
use super::lexer::{Token, lex};
use super::span::Span;
use crate::automaton::Cmp;

/// Deepest nesting the parser accepts, so that compiling, printing and
/// dropping a tree never exhausts the stack.
pub const MAX_EXPR_DEPTH: usize = 200;

/// A sum of at least this many `+`/`-` links is built as a balanced tree
/// (depth about `log2` of its terms), so that the long linear sums of
/// SpaceEx models (`a1*x1 + ... + a5000*x5000`) stay far below
/// [`MAX_EXPR_DEPTH`]; shorter ones stay left-associative, as written.
pub const BALANCE_SUMS_FROM: usize = 32;

impl Expr {
    /// Parses an expression of either type in the plain grammar.
    pub fn parse(text: &str) -> Result<Expr, ParseError> {
        Expr::parse_with(text, &Dialect::new())
    }

    /// Parses an expression of either type in `dialect`.
    pub fn parse_with(text: &str, dialect: &Dialect) -> Result<Expr, ParseError> {
        let mut p = Parser::new(text, dialect)?;
        let (e, _) = p.or(0)?;
        p.finish()?;
        Ok(e)
    }

    /// Parses a real expression (a condition is an error).
    pub fn parse_real(text: &str) -> Result<Expr, ParseError> {
        let e = Expr::parse(text)?;
        expect(&e, Type::Real)?;
        Ok(e)
    }

    /// Parses a condition (a real expression is an error: "a guard that is
    /// not a comparison").
    pub fn parse_condition(text: &str) -> Result<Expr, ParseError> {
        let e = Expr::parse(text)?;
        expect(&e, Type::Condition)?;
        Ok(e)
    }
}

impl Assignment {
    /// Parses `x := e` ([`AssignmentKind::Set`]) or `x' = e` / `x' == e`
    /// ([`AssignmentKind::Derivative`]); `e` must be real.
    pub fn parse(text: &str) -> Result<Assignment, ParseError> {
        let plain = Dialect::new();
        let mut p = Parser::new(text, &plain)?;
        let (span, tok) = p.next("`x := expression` or `x' = expression`")?;
        let (target, kind) = match tok {
            Token::Ident(n) => {
                p.expect_token(&Token::Assign, "`:=`")?;
                (n, AssignmentKind::Set)
            }
            Token::Primed(n) => {
                match p.next("`=`")? {
                    (_, Token::Eq | Token::EqEq) => {}
                    (s, t) => return Err(unexpected(s, "`=`", &t)),
                }
                (n, AssignmentKind::Derivative)
            }
            t => {
                return Err(unexpected(
                    span,
                    "a name (`x := expression` or `x' = expression`)",
                    &t,
                ));
            }
        };
        let (value, _) = p.or(0)?;
        p.finish()?;
        expect(&value, Type::Real)?;
        Ok(Assignment {
            target,
            target_span: span,
            kind,
            value,
        })
    }
}

impl Assignment {
    /// Parses assignments `x := e` separated by `;` (a trailing `;` is
    /// allowed, and the empty text is no assignment) in `dialect`, usually
    /// [`Dialect::affine`] (where `;` is a token). Each `e` must be real.
    pub fn parse_list_with(text: &str, dialect: &Dialect) -> Result<Vec<Assignment>, ParseError> {
        const WHAT: &str = "`variable := expression`";
        let mut p = Parser::new(text, dialect)?;
        let mut out = Vec::new();
        while p.peek().is_some() {
            let (span, tok) = p.next(WHAT)?;
            let Token::Ident(target) = tok else {
                return Err(unexpected(span, WHAT, &tok));
            };
            p.expect_token(&Token::Assign, "`:=`")?;
            let (value, _) = p.or(0)?;
            expect(&value, Type::Real)?;
            out.push(Assignment {
                target,
                target_span: span,
                kind: AssignmentKind::Set,
                value,
            });
            match p.next("`;` or the end") {
                Ok((_, Token::Semi)) | Err(_) => {}
                Ok((s, t)) => return Err(unexpected(s, "`;` between assignments", &t)),
            }
        }
        Ok(out)
    }
}

fn expect(e: &Expr, ty: Type) -> Result<(), ParseError> {
    if e.ty() == ty {
        return Ok(());
    }
    Err(ParseError {
        kind: match ty {
            Type::Real => ParseErrorKind::NotAReal,
            Type::Condition => ParseErrorKind::NotACondition,
        },
        span: e.span,
    })
}

fn unexpected(span: Span, expected: &'static str, found: &Token) -> ParseError {
    ParseError {
        kind: ParseErrorKind::Unexpected {
            expected,
            found: found.to_string(),
        },
        span,
    }
}

/// A parsed sub-expression and the depth of its tree.
type Parsed = (Expr, usize);

struct Parser<'d> {
    tokens: Vec<(Span, Token)>,
    at: usize,
    end: usize,
    dialect: &'d Dialect,
}

impl<'d> Parser<'d> {
    fn new(text: &str, dialect: &'d Dialect) -> Result<Parser<'d>, ParseError> {
        Ok(Parser {
            tokens: lex(text, dialect)?,
            at: 0,
            end: text.len(),
            dialect,
        })
    }

    fn peek(&self) -> Option<&Token> {
        self.tokens.get(self.at).map(|(_, t)| t)
    }

    fn next(&mut self, expected: &'static str) -> Result<(Span, Token), ParseError> {
        match self.tokens.get(self.at) {
            Some(t) => {
                self.at += 1;
                Ok(t.clone())
            }
            None => Err(ParseError {
                kind: ParseErrorKind::UnexpectedEnd { expected },
                span: Span::new(self.end, self.end),
            }),
        }
    }

    fn eat(&mut self, t: &Token) -> Option<Span> {
        match self.tokens.get(self.at) {
            Some((s, k)) if k == t => {
                self.at += 1;
                Some(*s)
            }
            _ => None,
        }
    }

    fn expect_token(&mut self, t: &Token, what: &'static str) -> Result<Span, ParseError> {
        match self.next(what)? {
            (s, k) if &k == t => Ok(s),
            (s, k) => Err(unexpected(s, what, &k)),
        }
    }

    fn finish(&self) -> Result<(), ParseError> {
        match self.tokens.get(self.at) {
            None => Ok(()),
            Some((s, t)) => Err(unexpected(*s, "an operator or the end", t)),
        }
    }

    fn deeper(&self, depth: usize, span: Span) -> Result<usize, ParseError> {
        if depth > MAX_EXPR_DEPTH {
            Err(ParseError {
                kind: ParseErrorKind::TooDeep {
                    max: MAX_EXPR_DEPTH,
                },
                span,
            })
        } else {
            Ok(depth)
        }
    }

    fn typed(&self, p: &Parsed, ty: Type) -> Result<(), ParseError> {
        expect(&p.0, ty)
    }

    /// `diff ('|' diff)*`; `nest` counts the parentheses, `!` and `-`
    /// around the current position, which bounds the parser's own recursion.
    fn or(&mut self, nest: usize) -> Result<Parsed, ParseError> {
        self.logic(nest, &Token::Or, Self::diff, ExprKind::Or)
    }

    /// `and ('\\' and)*`.
    fn diff(&mut self, nest: usize) -> Result<Parsed, ParseError> {
        self.logic(nest, &Token::Diff, Self::and, ExprKind::Diff)
    }

    fn and(&mut self, nest: usize) -> Result<Parsed, ParseError> {
        self.logic(nest, &Token::And, Self::not, ExprKind::And)
    }

    fn logic(
        &mut self,
        nest: usize,
        op: &Token,
        next: fn(&mut Self, usize) -> Result<Parsed, ParseError>,
        make: fn(Box<Expr>, Box<Expr>) -> ExprKind,
    ) -> Result<Parsed, ParseError> {
        let mut left = next(self, nest)?;
        while self.eat(op).is_some() {
            self.typed(&left, Type::Condition)?;
            let right = next(self, nest)?;
            self.typed(&right, Type::Condition)?;
            let span = left.0.span.to(right.0.span);
            let depth = self.deeper(1 + left.1.max(right.1), span)?;
            left = (
                Expr {
                    kind: make(Box::new(left.0), Box::new(right.0)),
                    span,
                },
                depth,
            );
        }
        Ok(left)
    }

    /// `'!' not | compare`.
    fn not(&mut self, nest: usize) -> Result<Parsed, ParseError> {
        if let Some(s) = self.eat(&Token::Bang) {
            self.deeper(nest + 1, s)?;
            let inner = self.not(nest + 1)?;
            self.typed(&inner, Type::Condition)?;
            let span = s.to(inner.0.span);
            let depth = self.deeper(inner.1 + 1, span)?;
            return Ok((
                Expr {
                    kind: ExprKind::Not(Box::new(inner.0)),
                    span,
                },
                depth,
            ));
        }
        self.compare(nest)
    }

    /// `sum (cmp sum)*`, a chain read as the conjunction of its links.
    fn compare(&mut self, nest: usize) -> Result<Parsed, ParseError> {
        let first = self.sum(nest)?;
        let mut links: Vec<Parsed> = Vec::new();
        let mut left = first;
        while let Some(cmp) = self.peek().and_then(cmp_of) {
            self.at += 1;
            self.typed(&left, Type::Real)?;
            let right = self.sum(nest)?;
            self.typed(&right, Type::Real)?;
            let span = left.0.span.to(right.0.span);
            let depth = self.deeper(1 + left.1.max(right.1), span)?;
            links.push((
                Expr {
                    kind: ExprKind::Compare(
                        cmp,
                        Box::new(left.0.clone()),
                        Box::new(right.0.clone()),
                    ),
                    span,
                },
                depth,
            ));
            left = right;
        }
        let mut links = links.into_iter();
        let Some(mut acc) = links.next() else {
            return Ok(left);
        };
        for link in links {
            let span = acc.0.span.to(link.0.span);
            let depth = self.deeper(1 + acc.1.max(link.1), span)?;
            acc = (
                Expr {
                    kind: ExprKind::And(Box::new(acc.0), Box::new(link.0)),
                    span,
                },
                depth,
            );
        }
        Ok(acc)
    }

    fn sum(&mut self, nest: usize) -> Result<Parsed, ParseError> {
        self.arith(
            nest,
            &[(Token::Plus, BinOp::Add), (Token::Minus, BinOp::Sub)],
            Self::product,
        )
    }

    fn product(&mut self, nest: usize) -> Result<Parsed, ParseError> {
        self.arith(
            nest,
            &[(Token::Star, BinOp::Mul), (Token::Slash, BinOp::Div)],
            Self::unary,
        )
    }

    /// One left-associative arithmetic level.
    fn arith(
        &mut self,
        nest: usize,
        ops: &[(Token, BinOp)],
        next: fn(&mut Self, usize) -> Result<Parsed, ParseError>,
    ) -> Result<Parsed, ParseError> {
        let first = next(self, nest)?;
        let mut items: Vec<(BinOp, Parsed)> = Vec::new();
        while let Some(op) = ops
            .iter()
            .find(|(t, _)| self.peek() == Some(t))
            .map(|(_, op)| *op)
        {
            self.at += 1;
            if items.is_empty() {
                self.typed(&first, Type::Real)?;
            }
            let right = next(self, nest)?;
            self.typed(&right, Type::Real)?;
            items.push((op, right));
        }
        let additive = items
            .iter()
            .all(|(op, _)| matches!(op, BinOp::Add | BinOp::Sub));
        if additive && items.len() >= BALANCE_SUMS_FROM {
            let mut all = Vec::with_capacity(items.len() + 1);
            all.push((BinOp::Add, first));
            all.extend(items);
            return self.balanced(all);
        }
        let mut left = first;
        for (op, right) in items {
            left = self.binary(op, left, right)?;
        }
        Ok(left)
    }

    /// The sum `t0 op1 t1 op2 t2 ...` of `items` (the first operator is
    /// ignored) as a balanced tree of depth about `log2(len)`: the right
    /// half after a `-` has its operators flipped (`a - b + c` is
    /// `a - (b - c)`), so the value is the same real number.
    fn balanced(&self, mut items: Vec<(BinOp, Parsed)>) -> Result<Parsed, ParseError> {
        if items.len() == 1 {
            return Ok(items.pop().expect("one item").1);
        }
        let mid = items.len() / 2;
        let mut right = items.split_off(mid);
        let op = right[0].0;
        if op == BinOp::Sub {
            for (o, _) in right.iter_mut().skip(1) {
                *o = if *o == BinOp::Add {
                    BinOp::Sub
                } else {
                    BinOp::Add
                };
            }
        }
        let left = self.balanced(items)?;
        let right = self.balanced(right)?;
        self.binary(op, left, right)
    }

    fn binary(&self, op: BinOp, left: Parsed, right: Parsed) -> Result<Parsed, ParseError> {
        let span = left.0.span.to(right.0.span);
        let depth = self.deeper(1 + left.1.max(right.1), span)?;
        Ok((
            Expr {
                kind: ExprKind::Binary(op, Box::new(left.0), Box::new(right.0)),
                span,
            },
            depth,
        ))
    }

    /// `'-' unary | power`: `-x^2` is `-(x^2)`. [`Dialect::affine`] also
    /// reads `'+' unary`, as the same tree as the operand.
    fn unary(&mut self, nest: usize) -> Result<Parsed, ParseError> {
        if self.dialect.mode == Mode::Affine
            && let Some(s) = self.eat(&Token::Plus)
        {
            self.deeper(nest + 1, s)?;
            let mut inner = self.unary(nest + 1)?;
            self.typed(&inner, Type::Real)?;
            inner.0.span = s.to(inner.0.span);
            return Ok(inner);
        }
        if let Some(s) = self.eat(&Token::Minus) {
            self.deeper(nest + 1, s)?;
            let inner = self.unary(nest + 1)?;
            self.typed(&inner, Type::Real)?;
            let span = s.to(inner.0.span);
            let depth = self.deeper(inner.1 + 1, span)?;
            return Ok((
                Expr {
                    kind: ExprKind::Neg(Box::new(inner.0)),
                    span,
                },
                depth,
            ));
        }
        self.power(nest)
    }

    /// `atom ['^' unary]`, right-associative: `a^b^c` is `a^(b^c)`, and
    /// `x^-2` is `x^(-2)`.
    fn power(&mut self, nest: usize) -> Result<Parsed, ParseError> {
        let base = self.atom(nest)?;
        if let Some(s) = self.eat(&Token::Caret) {
            self.typed(&base, Type::Real)?;
            self.deeper(nest + 1, s)?;
            let exp = self.unary(nest + 1)?;
            self.typed(&exp, Type::Real)?;
            return self.binary(BinOp::Pow, base, exp);
        }
        Ok(base)
    }

    fn atom(&mut self, nest: usize) -> Result<Parsed, ParseError> {
        let operand = self.dialect.operand();
        let (span, tok) = self.next(operand)?;
        let leaf = |kind| Ok((Expr { kind, span }, 1));
        match tok {
            Token::Num(v) => leaf(ExprKind::Num(v)),
            Token::Primed(n) => leaf(ExprKind::Primed(n)),
            Token::GuardRef(source, target) => leaf(ExprKind::GuardRef { source, target }),
            Token::Ident(n) if self.dialect.mode == Mode::Affine => leaf(ExprKind::Name(n)),
            Token::Ident(n) if n == "true" => leaf(ExprKind::Bool(true)),
            Token::Ident(n) if n == "false" => leaf(ExprKind::Bool(false)),
            Token::Ident(n) if self.dialect.mode == Mode::Guards => leaf(ExprKind::Atom(n)),
            Token::Ident(n) => {
                if self.peek() == Some(&Token::Open) {
                    if n == "g" && self.dialect.guard_refs {
                        return self.guard_ref(span);
                    }
                    self.call(n, span, nest)
                } else if self.dialect.atoms.contains(&n) {
                    leaf(ExprKind::Atom(n))
                } else {
                    leaf(ExprKind::Name(n))
                }
            }
            Token::Open => {
                self.deeper(nest + 1, span)?;
                let (mut inner, depth) = self.or(nest + 1)?;
                if self.dialect.mode == Mode::Affine {
                    // Parentheses group arithmetic there, never a comparison.
                    expect(&inner, Type::Real)?;
                }
                let close = self.expect_token(&Token::Close, "`)`")?;
                inner.span = span.to(close);
                Ok((inner, depth))
            }
            t => Err(unexpected(span, operand, &t)),
        }
    }

    /// `g '(' NAME ',' NAME ')'` after the `g`.
    fn guard_ref(&mut self, start: Span) -> Result<Parsed, ParseError> {
        const WHAT: &str = "`g(source, target)` with two mode names";
        self.at += 1; // `(`
        let name = |p: &mut Self| match p.next(WHAT)? {
            (_, Token::Ident(n)) => Ok(n),
            (s, t) => Err(unexpected(s, WHAT, &t)),
        };
        let source = name(self)?;
        self.expect_token(&Token::Comma, "`,`")?;
        let target = name(self)?;
        let close = self.expect_token(&Token::Close, "`)`")?;
        Ok((
            Expr {
                kind: ExprKind::GuardRef { source, target },
                span: start.to(close),
            },
            1,
        ))
    }

    fn call(&mut self, name: String, span: Span, nest: usize) -> Result<Parsed, ParseError> {
        let Some(f) = Func::from_name(&name) else {
            let known: Vec<&str> = Func::ALL.iter().map(|f| f.name()).collect();
            return Err(ParseError {
                kind: ParseErrorKind::UnknownFunction {
                    name,
                    known: known.join(", "),
                },
                span,
            });
        };
        self.at += 1; // `(`
        self.deeper(nest + 1, span)?;
        let mut args = Vec::new();
        let mut depth = 1;
        if self.eat(&Token::Close).is_none() {
            loop {
                let arg = self.or(nest + 1)?;
                self.typed(&arg, Type::Real)?;
                depth = depth.max(arg.1 + 1);
                args.push(arg.0);
                match self.next("`,` or `)`")? {
                    (_, Token::Comma) => continue,
                    (_, Token::Close) => break,
                    (s, t) => return Err(unexpected(s, "`,` or `)`", &t)),
                }
            }
        }
        let end = self.tokens[self.at - 1].0;
        let span = span.to(end);
        let ok = match f.arity() {
            Arity::Exactly(n) => args.len() == n,
            Arity::AtLeast(n) => args.len() >= n,
        };
        if !ok {
            return Err(ParseError {
                kind: ParseErrorKind::Arity {
                    function: f.name(),
                    expected: match f.arity() {
                        Arity::Exactly(n) => n.to_string(),
                        Arity::AtLeast(n) => format!("at least {n}"),
                    },
                    found: args.len(),
                },
                span,
            });
        }
        let depth = self.deeper(depth, span)?;
        Ok((
            Expr {
                kind: ExprKind::Call(f, args),
                span,
            },
            depth,
        ))
    }
}

fn cmp_of(t: &Token) -> Option<Cmp> {
    Some(match t {
        Token::Le => Cmp::Le,
        Token::Lt => Cmp::Lt,
        Token::Ge => Cmp::Ge,
        Token::Gt => Cmp::Gt,
        Token::EqEq => Cmp::Eq,
        _ => return None,
    })
}

use super::*;
use crate::automaton::{Cmp, Guard, LinearConstraint};

fn p(s: &str) -> Expr {
    Expr::parse(s).unwrap_or_else(|e| panic!("{s}: {e}"))
}

fn err(s: &str) -> ParseError {
    Expr::parse(s).unwrap_err()
}

fn eval(s: &str, x: &[f64]) -> f64 {
    let names = Names::new(&["x", "y", "z"]).parameter("k", 2.0);
    Program::compile(&p(s), &names).unwrap().eval(x)
}

#[test]
fn precedence_and_associativity() {
    for (text, printed) in [
        ("1 + 2 * 3", "1 + 2 * 3"),
        ("(1 + 2) * 3", "(1 + 2) * 3"),
        ("a - b - c", "a - b - c"),
        ("a - (b - c)", "a - (b - c)"),
        ("a / b / c", "a / b / c"),
        ("-x^2", "-x^2"),
        ("(-x)^2", "(-x)^2"),
        ("a^b^c", "a^b^c"),
        ("(a^b)^c", "(a^b)^c"),
        ("x^-2", "x^-2"),
        ("2*-x", "2 * -x"),
        ("--x", "-(-x)"),
        ("!x < 1", "!(x < 1)"),
        ("!!(a > 0)", "!!(a > 0)"),
        ("a < 1 & b < 2 | c < 3", "a < 1 & b < 2 | c < 3"),
        ("a < 1 & (b < 2 | c < 3)", "a < 1 & (b < 2 | c < 3)"),
        ("a < 1 && b < 2 || c == 3", "a < 1 & b < 2 | c == 3"),
        ("0 <= x < 1", "0 <= x & x < 1"),
        ("max(a, b, c) >= min(1, 2)", "max(a, b, c) >= min(1, 2)"),
        ("atan2(y, x)", "atan2(y, x)"),
        ("1e-7 + 2.5E20 + .5", "1e-7 + 2.5e20 + 0.5"),
        (
            "theta_dot' == sin(theta - slope)",
            "theta_dot' == sin(theta - slope)",
        ),
        ("true & !false", "true & !false"),
    ] {
        let e = p(text);
        assert_eq!(e.to_string(), printed, "{text}");
        assert_eq!(p(printed), e, "{text} re-parses to the same tree");
    }
}

#[test]
fn the_tree_is_the_expected_one() {
    use ExprKind as K;
    let b = |e: Expr| Box::new(e);
    let x = || Expr::name("x");
    assert_eq!(
        p("-x^2"),
        Expr::new(K::Neg(b(Expr::new(K::Binary(
            BinOp::Pow,
            b(x()),
            b(Expr::num(2.0))
        )))))
    );
    assert_eq!(
        p("1 - x - 2"),
        Expr::new(K::Binary(
            BinOp::Sub,
            b(Expr::new(K::Binary(BinOp::Sub, b(Expr::num(1.0)), b(x())))),
            b(Expr::num(2.0))
        ))
    );
}

#[test]
fn spans_point_into_the_text() {
    let e = p("  sin(x) + y");
    assert_eq!(e.span, Span::new(2, 12));
    let ExprKind::Binary(_, a, b) = &e.kind else {
        panic!()
    };
    assert_eq!((a.span, b.span), (Span::new(2, 8), Span::new(11, 12)));
    let a = Assignment::parse("v := -c * v").unwrap();
    assert_eq!(
        (a.target.as_str(), a.kind, a.target_span),
        ("v", AssignmentKind::Set, Span::new(0, 1))
    );
    assert_eq!(a.to_string(), "v := -c * v");
    let d = Assignment::parse("theta' = theta_dot").unwrap();
    assert_eq!(d.kind, AssignmentKind::Derivative);
    assert_eq!(d.to_string(), "theta' = theta_dot");
    assert_eq!(Assignment::parse(&d.to_string()).unwrap(), d);
}

#[test]
fn errors_name_what_and_where() {
    let cases: &[(&str, &str, (usize, usize))] = &[
        (
            "x +",
            "expected a number, a name, a function call, `-`, `!` or `(`, found the end of the text",
            (3, 3),
        ),
        (
            "x + )",
            "expected a number, a name, a function call, `-`, `!` or `(`, found `)`",
            (4, 5),
        ),
        ("(x", "expected `)`, found the end of the text", (2, 2)),
        ("x y", "expected an operator or the end, found `y`", (2, 3)),
        ("x # 1", "unexpected character `#`", (2, 3)),
        ("foo(x)", "unknown function `foo`", (0, 3)),
        ("atan2(x)", "`atan2` takes 2 argument(s), found 1", (0, 8)),
        (
            "min(x)",
            "`min` takes at least 2 argument(s), found 1",
            (0, 6),
        ),
        (
            "x + (y < 1)",
            "expected a real expression, found a condition",
            (4, 11),
        ),
        ("x < 1 & y", "expected a condition", (8, 9)),
        ("1e400", "`1e400` is not a finite number", (0, 5)),
    ];
    for (text, msg, (s, e)) in cases {
        let got = err(text);
        assert!(got.to_string().starts_with(msg), "{text}: {got}");
        assert_eq!(got.span, Span::new(*s, *e), "{text}: {got}");
    }
    let e = Expr::parse_condition("x + 1").unwrap_err();
    assert_eq!(e.kind, ParseErrorKind::NotACondition);
    assert_eq!(
        Expr::parse_real("x < 1").unwrap_err().kind,
        ParseErrorKind::NotAReal
    );
    let text = "x <= 1 &\n  y <";
    let e = Expr::parse(text).unwrap_err();
    assert_eq!(e.line_col(text).to_string(), "2:6");
    for bad in ["x = 1", "x' := 1", ":= 1", "x :=", "x := y < 1"] {
        assert!(Assignment::parse(bad).is_err(), "{bad}");
    }
}

#[test]
fn nesting_is_bounded() {
    let deep = |open: &str, close: &str, n| format!("{}x{}", open.repeat(n), close.repeat(n));
    for text in [
        deep("(", ")", 500),
        deep("-", "", 500),
        deep("sin(", ")", 500),
        vec!["x"; 500].join(" ^ "),
        deep("!", "", 500) + " < 1",
    ] {
        assert!(
            matches!(err(&text).kind, ParseErrorKind::TooDeep { .. }),
            "{}",
            &text[..20]
        );
    }
    assert!(Expr::parse(&vec!["x"; 150].join(" + ")).is_ok());
}

#[test]
fn long_flat_sums_have_no_depth_limit_and_keep_their_value() {
    // 5,000 terms with both signs: a balanced tree, the same value.
    let terms: Vec<String> = (0..5000)
        .map(|k| format!("{}*x{}", k % 7 + 1, k % 3))
        .collect();
    let mut text = terms[0].clone();
    let mut want = 0.0f64;
    let x = [0.5, -0.25, 2.0];
    want += 1.0 * x[0];
    for (k, t) in terms.iter().enumerate().skip(1) {
        let minus = k % 3 == 1;
        text.push_str(if minus { " - " } else { " + " });
        text.push_str(t);
        let v = ((k % 7) + 1) as f64 * x[k % 3];
        want += if minus { -v } else { v };
    }
    let text = text
        .replace("x0", "x")
        .replace("x1", "y")
        .replace("x2", "z");
    let e = Expr::parse(&text).unwrap();
    assert!(e.depth() < 30, "depth {}", e.depth());
    assert!((eval(&text, &x) - want).abs() < 1e-9 * want.abs().max(1.0));
    // It prints back to the same tree.
    assert_eq!(Expr::parse(&e.to_string()).unwrap(), e);
    // Parentheses nested deeper than the limit still get the clear error.
    let deep = format!("{}x{}", "(".repeat(300), ")".repeat(300));
    assert!(matches!(err(&deep).kind, ParseErrorKind::TooDeep { .. }));
}

#[test]
fn evaluation_matches_f64_arithmetic() {
    let x = [0.3, -1.2, 4.0];
    assert_eq!(eval("x + y * z", &x), 0.3 + -1.2 * 4.0);
    assert_eq!(eval("-x^2", &x), -(0.3f64.powi(2)));
    assert_eq!(eval("z^0.5^2", &x), 4.0f64.powf(0.25));
    assert_eq!(
        eval("k * sin(x - pi)", &x),
        2.0 * (0.3 - std::f64::consts::PI).sin()
    );
    assert_eq!(eval("atan2(y, x)", &x), (-1.2f64).atan2(0.3));
    assert_eq!(eval("max(x, y, z, 1)", &x), 4.0);
    assert_eq!(eval("min(x, y)", &x), -1.2);
    assert_eq!(eval("hypot(3, z)", &x), 5.0);
    assert_eq!(
        eval("abs(y) + sign(y) + floor(y) + ceil(y)", &x),
        1.2 - 1.0 - 2.0 - 1.0
    );
    assert_eq!(eval("exp(log(z)) - ln(1)", &x), 4.0f64.ln().exp());
    assert_eq!(eval("sqrt(z) + cbrt(-8) + log10(100)", &x), 2.0 - 2.0 + 2.0);
    assert_eq!(eval("x < y | z >= 4 & !(x == 0.3)", &x), 0.0);
    assert_eq!(eval("x == 0.3 + 1e-12", &x), 1.0, "== within the tolerance");
    assert_eq!(eval("0 <= x < 1", &x), 1.0);
    assert_eq!(eval("0 <= y < 1", &x), 0.0);
    assert!(eval("x", &[]).is_nan(), "a slot past the end reads NaN");
}

#[test]
fn constants_fold_and_names_resolve() {
    let names = Names::new(&["x"]).parameter("k", 2.0).parameter("k", 3.0);
    let c = Program::compile(&p("k * cos(0) + pi - pi"), &names).unwrap();
    assert_eq!(c.constant(), Some(3.0));
    assert_eq!(c.arity(), 0);
    let v = Program::compile(&p("k * x"), &names).unwrap();
    assert_eq!((v.constant(), v.arity(), v.ty()), (None, 1, Type::Real));
    let e = Program::compile(&p("x + thta"), &names).unwrap_err();
    assert_eq!(e.to_string(), "unknown name `thta` (known: x, k)");
    assert_eq!(e.span, Span::new(4, 8));
    let e = Program::compile(&p("x' + 1"), &names).unwrap_err();
    assert!(matches!(e.kind, CompileErrorKind::Primed { .. }));
    // A right-nested chain deeper than the stack is refused, not overflowed.
    let chain = format!("{}x{}", "x + (".repeat(70), ")".repeat(70));
    let e = Program::compile(&p(&chain), &names).unwrap_err();
    assert!(matches!(e.kind, CompileErrorKind::TooLarge { .. }));
}

#[test]
fn affine_forms_are_exact() {
    let names = Names::new(&["theta", "phi"]).parameter("slope", 0.5);
    let lin = |s: &str| AffineComparison::of(&p(s), &names, 2).unwrap();
    assert_eq!(
        lin("phi - 2*theta <= 0"),
        Some(AffineComparison::Linear(LinearConstraint {
            a: vec![-2.0, 1.0],
            cmp: Cmp::Le,
            b: 0.0
        }))
    );
    assert_eq!(
        lin("3*(theta + 1)/2 > phi*sin(slope) - 1"),
        Some(AffineComparison::Linear(LinearConstraint {
            a: vec![1.5, -(0.5f64.sin())],
            cmp: Cmp::Gt,
            b: -1.0 - 1.5
        }))
    );
    assert_eq!(lin("theta^1 - -phi == slope^2"), {
        Some(AffineComparison::Linear(LinearConstraint {
            a: vec![1.0, 1.0],
            cmp: Cmp::Eq,
            b: 0.25,
        }))
    });
    // Folded in exact decimals, rounded once: 0.1 + 0.2 is 0.3 here (in
    // doubles it is 0.30000000000000004), and the verifier reads 3/10 back.
    let Some(AffineComparison::Linear(c)) = lin("0.1*theta + 0.2*theta - 0.7 <= 0.3 - 1.1*phi")
    else {
        panic!("linear")
    };
    assert_eq!((c.a.clone(), c.b), (vec![0.3, 1.1], 1.0));
    let (a, b) = c.exact().unwrap();
    let r = |s: &str| crate::certificate::parse_rational(s).unwrap();
    assert_eq!((a, b), (vec![r("3/10"), r("11/10")], r("1")));
    // In doubles 0.1 * 3 is 0.30000000000000004.
    assert_eq!(lin("3 * theta <= 0.1 * 3"), lin("3 * theta <= 0.3"));
    assert_eq!(lin("2^-2 * theta <= 0"), lin("0.25 * theta <= 0"));
    assert_eq!(lin("slope > 0"), Some(AffineComparison::Constant(true)));
    assert_eq!(
        lin("theta - theta > 0"),
        Some(AffineComparison::Constant(false))
    );
    for non_affine in [
        "theta * phi <= 0",
        "sin(theta) <= 0",
        "theta / phi <= 0",
        "theta^2 <= 1",
        "theta / 0 <= 1",
        "abs(theta) <= 1",
    ] {
        assert_eq!(lin(non_affine), None, "{non_affine}");
    }
    assert_eq!(lin("theta + 1"), None, "not a comparison");
    let f = Affine::of(&p("2*phi - slope"), &names, 2).unwrap().unwrap();
    assert_eq!((f.coeffs, f.constant), (vec![0.0, 2.0], -0.5));
    assert!(Affine::of(&p("nope"), &names, 2).is_err());
    // A slot outside the affine form's length is not affine.
    assert_eq!(Affine::of(&p("phi"), &names, 1).unwrap(), None);
}

#[test]
fn skeleton_keeps_the_boolean_structure() {
    let e = p("(x < 1 | !(y >= 2)) & true");
    let mut seen = Vec::new();
    let g = e
        .skeleton::<()>(&mut |c| {
            seen.push(c.to_string());
            Ok(Guard::atom(&format!("c{}", seen.len())))
        })
        .unwrap();
    assert_eq!(g.to_string(), "(c1 | !c2) & true");
    assert_eq!(seen, ["x < 1", "y >= 2"]);
}

#[test]
fn primed_definitions_read_spaceex_flows() {
    let d = p("x' == v & v' == -g").primed_definitions().unwrap();
    let shown: Vec<String> = d.iter().map(|a| a.to_string()).collect();
    assert_eq!(shown, ["x' = v", "v' = -g"]);
    let bad = p("x' == v & v <= 1").primed_definitions().unwrap_err();
    assert_eq!(bad, Span::new(10, 16));
}

#[test]
fn a_dialect_reads_guards_over_atoms() {
    let d = Dialect::new().atoms(["FAR", "Q1", "Q2"]).guard_refs(true);
    let e = Expr::parse_with("(Q1 | Q2) \\ g(q1, q6) & !FAR | x < 1", &d).unwrap();
    assert_eq!(e.ty(), Type::Condition);
    assert_eq!(e.to_string(), "(Q1 | Q2) \\ g(q1,q6) & !FAR | x < 1");
    assert_eq!(Expr::parse_with(&e.to_string(), &d).unwrap(), e);
    let mut refs = Vec::new();
    let g = e
        .skeleton::<()>(&mut |c| {
            refs.push(c.to_string());
            Ok(Guard::atom(&format!("L{}", refs.len())))
        })
        .unwrap();
    assert_eq!(g.to_string(), "(L1 | L2) \\ L3 & !L4 | L5");
    assert_eq!(refs, ["Q1", "Q2", "g(q1,q6)", "FAR", "x < 1"]);
    // Without the dialect `FAR` is a real and `g` an unknown function.
    assert_eq!(err("FAR | x < 1").kind, ParseErrorKind::NotACondition);
    assert!(matches!(
        err("g(a, b)").kind,
        ParseErrorKind::UnknownFunction { .. }
    ));
    let e = Expr::parse_with("g(a + 1, b)", &d).unwrap_err();
    assert_eq!(e.span, Span::new(4, 5));
    // Atoms do not compile: they are guards' business.
    let p = Program::compile(&Expr::parse_with("FAR", &d).unwrap(), &Names::new(&["x"]));
    assert!(matches!(
        p.unwrap_err().kind,
        CompileErrorKind::NotCompilable { .. }
    ));
}

#[test]
fn the_guard_dialect_reads_references_whole() {
    let d = Dialect::guards().guard_refs(true);
    let e = Expr::parse_with("!g(q 1, q-2) & A", &d).unwrap();
    let ExprKind::And(r, a) = &e.kind else {
        panic!("{e:?}");
    };
    assert_eq!(a.kind, ExprKind::Atom("A".into()));
    let ExprKind::Not(r) = &r.kind else {
        panic!("{r:?}");
    };
    assert_eq!(
        r.kind,
        ExprKind::GuardRef {
            source: "q1".into(),
            target: "q-2".into()
        }
    );
    assert_eq!(r.span, Span::new(1, 12));
    let bad = |t: &str| Expr::parse_with(t, &d).unwrap_err();
    assert_eq!(bad("A | g(a").kind, ParseErrorKind::UnclosedGuardRef);
    assert_eq!(bad("A | g(a").span.start, 4);
    assert_eq!(
        bad("g( a )").kind,
        ParseErrorKind::GuardRefModes { inner: "a".into() }
    );
    assert_eq!(
        bad("g( a )").to_string(),
        "`g(a)` needs two modes, `g(source,target)`"
    );
    assert!(matches!(
        bad("g(,b)").kind,
        ParseErrorKind::GuardRefModes { .. }
    ));
    // With a space `g` is an atom, followed by a stray `(`.
    assert!(matches!(
        bad("g (a,b)").kind,
        ParseErrorKind::UnexpectedChar { ch: ',' }
    ));
    // Every name is an atom, whether declared or not.
    let e = Expr::parse_with("x | true", &Dialect::guards()).unwrap();
    assert_eq!(e.to_string(), "x | true");
    assert!(matches!(
        Expr::parse_with("x", &Dialect::guards()).unwrap().kind,
        ExprKind::Atom(_)
    ));
}

#[test]
fn the_affine_dialect_reads_assignment_lists() {
    let d = Dialect::affine();
    let list = Assignment::parse_list_with("a := +b - 1; c := 2 * (a + 1);", &d).unwrap();
    let shown: Vec<String> = list.iter().map(|a| a.to_string()).collect();
    assert_eq!(shown, ["a := b - 1", "c := 2 * (a + 1)"]);
    assert_eq!(list[1].target_span, Span::new(13, 14));
    assert!(Assignment::parse_list_with("", &d).unwrap().is_empty());
    assert!(Assignment::parse_list_with(" ; ", &d).is_err());
    assert_eq!(
        Assignment::parse_list_with("a := b < 1", &d)
            .unwrap_err()
            .kind,
        ParseErrorKind::NotAReal
    );
    // The full grammar has no `;` and no unary `+`.
    assert!(matches!(
        err("a; b").kind,
        ParseErrorKind::UnexpectedChar { ch: ';' }
    ));
    assert!(err("+a").to_string().contains("expected"));
    // Affine names are names, even `true` and function names.
    let e = Expr::parse_with("true + sin", &d).unwrap();
    assert_eq!(e.names().len(), 2);
}

//! Tests of the SMT-LIB text of decided questions.

use super::*;
use crate::certificate::Row;

fn r(n: i64, d: i64) -> Rational {
    Rational::new(n.into(), d.into())
}

fn row(coeffs: &[(usize, Rational)], rel: Rel, rhs: Rational) -> Row {
    Row {
        coeffs: coeffs.to_vec(),
        rel,
        rhs,
    }
}

fn reals(names: &[&str], rows: Vec<Row>) -> Question {
    Question {
        vars: names.iter().map(|s| s.to_string()).collect(),
        integer: vec![false; names.len()],
        rows,
    }
}

#[test]
fn strict_and_thirds_over_reals() {
    // x + 2y < 1/3, -x <= -5.
    let q = reals(
        &["x", "y"],
        vec![
            row(&[(0, r(1, 1)), (1, r(2, 1))], Rel::Lt, r(1, 3)),
            row(&[(0, r(-1, 1))], Rel::Le, r(-5, 1)),
        ],
    );
    assert_eq!(
        script(&q, true, "disjointness, mode `a`\nliterals: A, B"),
        "; disjointness, mode `a`\n\
             ; literals: A, B\n\
             (set-info :smt-lib-version 2.6)\n\
             (set-logic QF_LRA)\n\
             (set-info :status sat)\n\
             (declare-fun x () Real)\n\
             (declare-fun y () Real)\n\
             (assert (< (+ x (* 2 y)) (/ 1 3)))\n\
             (assert (<= (- x) (- 5)))\n\
             (check-sat)\n\
             (exit)\n"
    );
}

#[test]
fn equality_and_negative_thirds() {
    let q = reals(
        &["t"],
        vec![
            row(&[(0, r(-2, 3))], Rel::Eq, r(-7, 3)),
            row(&[], Rel::Le, r(0, 1)),
        ],
    );
    assert_eq!(
        script(&q, false, ""),
        "(set-info :smt-lib-version 2.6)\n\
             (set-logic QF_LRA)\n\
             (set-info :status unsat)\n\
             (declare-fun t () Real)\n\
             (assert (= (* (- (/ 2 3)) t) (- (/ 7 3))))\n\
             (assert (<= 0 0))\n\
             (check-sat)\n\
             (exit)\n"
    );
}

#[test]
fn integers_clear_denominators() {
    // n/2 + m/3 <= 5/4 over integers: 6n + 4m <= 15.
    let q = Question {
        vars: vec!["n".into(), "m".into()],
        integer: vec![true, true],
        rows: vec![
            row(&[(0, r(1, 2)), (1, r(1, 3))], Rel::Le, r(5, 4)),
            row(&[(0, r(1, 1))], Rel::Lt, r(-1, 1)),
        ],
    };
    assert_eq!(logic(&q), "QF_LIA");
    assert_eq!(
        script(&q, true, ""),
        "(set-info :smt-lib-version 2.6)\n\
             (set-logic QF_LIA)\n\
             (set-info :status sat)\n\
             (declare-fun n () Int)\n\
             (declare-fun m () Int)\n\
             (assert (<= (+ (* 6 n) (* 4 m)) 15))\n\
             (assert (< n (- 1)))\n\
             (check-sat)\n\
             (exit)\n"
    );
}

#[test]
fn mixed_integers_and_reals_are_well_sorted() {
    let q = Question {
        vars: vec!["x".into(), "k".into()],
        integer: vec![false, true],
        rows: vec![row(&[(0, r(1, 3)), (1, r(-1, 1))], Rel::Lt, r(2, 1))],
    };
    assert_eq!(
        script(&q, false, ""),
        "(set-info :smt-lib-version 2.6)\n\
             (set-logic QF_LIRA)\n\
             (set-info :status unsat)\n\
             (declare-fun x () Real)\n\
             (declare-fun k () Int)\n\
             (assert (< (+ (* (/ 1.0 3.0) x) (- (to_real k))) 2.0))\n\
             (check-sat)\n\
             (exit)\n"
    );
}

#[test]
fn names_are_quoted_or_replaced() {
    let q = reals(
        &["x'", "tank.level", "abs", "a|b", "v_abs", "2x", ""],
        vec![],
    );
    let syms: Vec<String> = symbols(&q).into_iter().map(|(s, _)| s).collect();
    assert_eq!(
        syms,
        [
            "|x'|",
            "tank.level",
            "v_abs",
            "v_a_b",
            "v_abs!1",
            "|2x|",
            "v_"
        ]
    );
    let text = script(&q, true, "");
    assert!(text.contains("; v_abs is the variable \"abs\"\n"), "{text}");
    assert!(text.contains("(declare-fun |x'| () Real)\n"), "{text}");
    assert!(!text.contains("; |x'| is"), "{text}");
}

/// A reader for the scripts [`script`] writes (not for SMT-LIB at
/// large): the status, the declarations and the asserted rows.
mod reader {
    use super::*;

    #[derive(Debug, Clone)]
    pub enum Sexp {
        Atom(String),
        List(Vec<Sexp>),
    }

    pub fn parse(text: &str) -> Vec<Sexp> {
        let mut tokens = Vec::new();
        let mut chars = text.chars().peekable();
        while let Some(c) = chars.next() {
            match c {
                ';' => {
                    for c in chars.by_ref() {
                        if c == '\n' {
                            break;
                        }
                    }
                }
                '(' | ')' => tokens.push(c.to_string()),
                '|' => {
                    let mut t = String::from("|");
                    for c in chars.by_ref() {
                        t.push(c);
                        if c == '|' {
                            break;
                        }
                    }
                    tokens.push(t);
                }
                c if c.is_whitespace() => {}
                c => {
                    let mut t = c.to_string();
                    while let Some(&n) = chars.peek() {
                        if n.is_whitespace() || n == '(' || n == ')' {
                            break;
                        }
                        t.push(n);
                        chars.next();
                    }
                    tokens.push(t);
                }
            }
        }
        let mut stack: Vec<Vec<Sexp>> = vec![Vec::new()];
        for t in tokens {
            match t.as_str() {
                "(" => stack.push(Vec::new()),
                ")" => {
                    let list = stack.pop().expect("balanced");
                    stack.last_mut().expect("balanced").push(Sexp::List(list));
                }
                _ => stack.last_mut().unwrap().push(Sexp::Atom(t)),
            }
        }
        assert_eq!(stack.len(), 1, "unbalanced parentheses");
        stack.pop().unwrap()
    }

    fn constant(e: &Sexp) -> Option<Rational> {
        match e {
            Sexp::Atom(a) => {
                let digits = a.strip_suffix(".0").unwrap_or(a);
                digits.parse::<BigInt>().ok().map(Rational::from_integer)
            }
            Sexp::List(l) => match l.as_slice() {
                [Sexp::Atom(op), x] if op == "-" => constant(x).map(|v| -v),
                [Sexp::Atom(op), a, b] if op == "/" => Some(constant(a)? / constant(b)?),
                _ => None,
            },
        }
    }

    /// `(coefficient, symbol)` of one term.
    fn term(e: &Sexp) -> (Rational, String) {
        match e {
            Sexp::Atom(a) => (Rational::one(), a.clone()),
            Sexp::List(l) => match l.as_slice() {
                [Sexp::Atom(op), x] if op == "to_real" => term(x),
                [Sexp::Atom(op), x] if op == "-" => {
                    let (c, v) = term(x);
                    (-c, v)
                }
                [Sexp::Atom(op), c, x] if op == "*" => {
                    let (k, v) = term(x);
                    (constant(c).expect("a constant factor") * k, v)
                }
                _ => panic!("not a term: {e:?}"),
            },
        }
    }

    pub struct Read {
        pub logic: String,
        pub status: String,
        pub symbols: Vec<String>,
        pub integer: Vec<bool>,
        pub rows: Vec<Row>,
    }

    pub fn read(text: &str) -> Read {
        let mut out = Read {
            logic: String::new(),
            status: String::new(),
            symbols: Vec::new(),
            integer: Vec::new(),
            rows: Vec::new(),
        };
        let atom = |e: &Sexp| match e {
            Sexp::Atom(a) => a.clone(),
            Sexp::List(_) => panic!("expected an atom: {e:?}"),
        };
        for cmd in parse(text) {
            let Sexp::List(l) = cmd else {
                panic!("a command outside parentheses")
            };
            match atom(&l[0]).as_str() {
                "set-logic" => out.logic = atom(&l[1]),
                "set-info" if atom(&l[1]) == ":status" => out.status = atom(&l[2]),
                "declare-fun" => {
                    out.symbols.push(atom(&l[1]));
                    out.integer.push(atom(&l[3]) == "Int");
                }
                "assert" => {
                    let Sexp::List(cmp) = &l[1] else {
                        panic!("an assertion that is not a comparison")
                    };
                    let rel = match atom(&cmp[0]).as_str() {
                        "<=" => Rel::Le,
                        "<" => Rel::Lt,
                        "=" => Rel::Eq,
                        other => panic!("unexpected relation {other}"),
                    };
                    let terms: Vec<Sexp> = match &cmp[1] {
                        Sexp::List(s) if matches!(&s[0], Sexp::Atom(p) if p == "+") => {
                            s[1..].to_vec()
                        }
                        e if constant(e).is_some_and(|c| c.is_zero()) => Vec::new(),
                        e => vec![e.clone()],
                    };
                    let coeffs = terms
                        .iter()
                        .map(|t| {
                            let (c, v) = term(t);
                            let i = out.symbols.iter().position(|s| *s == v);
                            (i.expect("a declared symbol"), c)
                        })
                        .collect();
                    let rhs = constant(&cmp[2]).expect("a constant right-hand side");
                    out.rows.push(Row { coeffs, rel, rhs });
                }
                _ => {}
            }
        }
        out
    }
}

/// Each row read back is the row written, multiplied by one positive
/// factor (1 except over the integers).
fn assert_reads_back(q: &Question, sat: bool) {
    let text = script(q, sat, "subject\nliterals");
    let back = reader::read(&text);
    assert_eq!(back.logic, logic(q), "{text}");
    assert_eq!(back.status, if sat { "sat" } else { "unsat" });
    assert_eq!(back.integer, q.integer, "{text}");
    let syms: Vec<String> = symbols(q).into_iter().map(|(s, _)| s).collect();
    assert_eq!(back.symbols, syms);
    assert_eq!(back.rows.len(), q.rows.len(), "{text}");
    for (got, want) in back.rows.iter().zip(&q.rows) {
        let nonzero: Vec<&(usize, Rational)> =
            want.coeffs.iter().filter(|(_, c)| !c.is_zero()).collect();
        assert_eq!(got.rel, want.rel, "{text}");
        assert_eq!(got.coeffs.len(), nonzero.len(), "{text}");
        let factor = match nonzero.first() {
            Some((_, c)) => &got.coeffs[0].1 / c,
            None if want.rhs.is_zero() => Rational::one(),
            None => &got.rhs / &want.rhs,
        };
        assert!(factor.is_positive(), "{text}");
        if logic(q) != "QF_LIA" {
            assert!(factor.is_one(), "{text}");
        }
        for ((gi, gc), (wi, wc)) in got.coeffs.iter().zip(&nonzero) {
            assert_eq!((gi, gc), (wi, &(wc * &factor)), "{text}");
        }
        assert_eq!(got.rhs, &want.rhs * &factor, "{text}");
    }
}

#[test]
fn scripts_read_back_into_the_same_rows() {
    let thirds = reals(
        &["x", "y", "z"],
        vec![
            row(&[(0, r(1, 3)), (2, r(-2, 7))], Rel::Lt, r(-1, 3)),
            row(&[(1, r(5, 1)), (0, r(0, 1))], Rel::Eq, r(0, 1)),
            row(&[], Rel::Le, r(3, 2)),
            row(&[(2, r(-1, 1))], Rel::Le, r(10, 1)),
        ],
    );
    assert_reads_back(&thirds, true);
    assert_reads_back(&thirds, false);
    let quoted = reals(
        &["x'", "true", "a b"],
        vec![row(
            &[(0, r(1, 1)), (1, r(1, 1)), (2, r(-1, 1))],
            Rel::Lt,
            r(1, 1),
        )],
    );
    assert_reads_back(&quoted, true);
    let ints = Question {
        vars: vec!["n".into(), "m".into()],
        integer: vec![true, true],
        rows: vec![
            row(&[(0, r(1, 2)), (1, r(-1, 3))], Rel::Le, r(5, 4)),
            row(&[(1, r(3, 1))], Rel::Eq, r(-3, 5)),
        ],
    };
    assert_reads_back(&ints, false);
    let mixed = Question {
        vars: vec!["x".into(), "k".into()],
        integer: vec![false, true],
        rows: vec![row(&[(0, r(-4, 3)), (1, r(2, 1))], Rel::Lt, r(-7, 2))],
    };
    assert_reads_back(&mixed, true);
}

/// The questions a verification collects are the LP's conjunctions
/// with their answers, and their scripts say so exactly.
#[test]
fn verify_collects_its_questions_with_their_answers() {
    use crate::automaton::{Cmp, Edge, Guard, HybridAutomaton, Step};
    use crate::certificate::Answer;
    use crate::verify::{self, VerifyOptions};
    // Three guards out of `idle`: x <= 2 and x >= 1 overlap; x <= 2 and
    // x > 3 do not.
    let h: HybridAutomaton<&str, [f64; 1]> = HybridAutomaton::builder("overlap")
        .variables(&["x"])
        .mode("idle", |_: &mut [f64; 1]| Step::Advanced { dt: 1.0 })
        .terminal("a")
        .terminal("b")
        .initial("idle")
        .linear_atom("BELOW_2", None, vec![1.0], Cmp::Le, 2.0)
        .linear_atom("ABOVE_1", None, vec![1.0], Cmp::Ge, 1.0)
        .linear_atom("ABOVE_3", None, vec![1.0], Cmp::Gt, 3.0)
        .edge(Edge::new("to_a", "idle", "a").guard(Guard::atom("BELOW_2")))
        .edge(Edge::new("to_b", "idle", "b").guard(Guard::atom("ABOVE_1")))
        .edge(Edge::new("far", "idle", "b").guard(Guard::atom("ABOVE_3")))
        .build()
        .unwrap();
    let off = verify::verify(&h, &VerifyOptions::new());
    assert!(off.questions.is_empty());
    let report = verify::verify(&h, &VerifyOptions::new().collect_questions(true));
    let overlap = Question {
        vars: vec!["x".into()],
        integer: vec![false],
        rows: vec![
            row(&[(0, r(1, 1))], Rel::Le, r(2, 1)),
            row(&[(0, r(-1, 1))], Rel::Le, r(-1, 1)),
        ],
    };
    let found = report
        .questions
        .iter()
        .find(|d| d.question == overlap)
        .unwrap_or_else(|| panic!("{:#?}", report.questions));
    assert_eq!(found.answer, Answer::Sat);
    assert!(
        found.context.starts_with("disjointness of mode `idle`"),
        "{}",
        found.context
    );
    // x <= 2 and x > 3: no point.
    let gap = Question {
        vars: vec!["x".into()],
        integer: vec![false],
        rows: vec![
            row(&[(0, r(1, 1))], Rel::Le, r(2, 1)),
            row(&[(0, r(-1, 1))], Rel::Lt, r(-3, 1)),
        ],
    };
    let found = report
        .questions
        .iter()
        .find(|d| d.question == gap)
        .unwrap_or_else(|| panic!("{:#?}", report.questions));
    assert_eq!(found.answer, Answer::Unsat);
    assert_eq!(
        script(&found.question, false, ""),
        "(set-info :smt-lib-version 2.6)\n\
             (set-logic QF_LRA)\n\
             (set-info :status unsat)\n\
             (declare-fun x () Real)\n\
             (assert (<= x 2))\n\
             (assert (< (- x) (- 3)))\n\
             (check-sat)\n\
             (exit)\n"
    );
}

/// `x == 0` is asked as the band `|x| <= 1/10^9` with exact constants,
/// so an outside judge decides the same question the executor's
/// semantics poses: beside `x > 1e-10` it has a point.
#[test]
fn an_equality_is_written_as_its_band() {
    use crate::automaton::{Cmp, Edge, Guard, HybridAutomaton, Step};
    use crate::certificate::Answer;
    use crate::verify::{self, VerifyOptions};
    let h: HybridAutomaton<&str, [f64; 1]> = HybridAutomaton::builder("band")
        .variables(&["x"])
        .mode("idle", |_: &mut [f64; 1]| Step::Advanced { dt: 1.0 })
        .terminal("a")
        .terminal("b")
        .initial("idle")
        .linear_atom("ZERO", None, vec![1.0], Cmp::Eq, 0.0)
        .linear_atom("TINY", None, vec![1.0], Cmp::Gt, 1e-10)
        .edge(Edge::new("to_a", "idle", "a").guard(Guard::atom("ZERO")))
        .edge(Edge::new("to_b", "idle", "b").guard(Guard::atom("TINY")))
        .build()
        .unwrap();
    let report = verify::verify(&h, &VerifyOptions::new().collect_questions(true));
    let both = report
        .questions
        .iter()
        .find(|d| d.context.starts_with("disjointness") && d.question.rows.len() == 3)
        .unwrap_or_else(|| panic!("{:#?}", report.questions));
    assert_eq!(both.answer, Answer::Sat);
    let text = script(&both.question, true, "");
    assert!(text.contains("(assert (<= x (/ 1 1000000000)))"), "{text}");
    assert!(
        text.contains("(assert (<= (- x) (/ 1 1000000000)))"),
        "{text}"
    );
    assert!(!text.contains("(assert (= "), "{text}");
}

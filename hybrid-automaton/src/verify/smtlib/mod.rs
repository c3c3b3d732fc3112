//! Every decided [`Question`] written as an SMT-LIB 2 script with the answer
//! the verifier gave, for an outside judge (z3 in CI) to decide again.
//!
//! The script declares every variable of the question (`Real`, or `Int`
//! where the question declares an integer), asserts every row and ends in
//! `(check-sat)`; `(set-info :status sat|unsat)` carries the verifier's
//! answer. The logic is `QF_LRA` over reals only, `QF_LIA` over integers
//! only and `QF_LIRA` when both occur. Constants are exact: `(/ 1 3)`,
//! `(- 5)`; over integers a row is first multiplied by the least common
//! multiple of its denominators (a positive factor, so the same set), since
//! `QF_LIA` has no division; in `QF_LIRA` real constants are decimals
//! (`2.0`, `(/ 1.0 3.0)`) and integers enter a row as `(to_real n)`, so that
//! every term is well sorted without relying on a solver's coercions.
//!
//! Names: a name that is an SMT-LIB simple symbol is written as it is;
//! another one is quoted (`|x'|`); a name that no symbol can spell
//! (empty, with `|` or `\`, a reserved word or a symbol of the arithmetic
//! theories, starting with `@` or `.`) is replaced by a sanitised one, and a
//! comment gives the original. Distinct variables always get distinct
//! symbols.

#[cfg(test)]
mod tests;

use crate::certificate::{Question, Rational, Rel};
use num_bigint::BigInt;
use num_traits::{One, Signed, Zero};
use std::collections::BTreeSet;
use std::fmt::Write as _;

/// The SMT-LIB logic of `q`: `QF_LRA`, `QF_LIA` or `QF_LIRA`.
pub fn logic(q: &Question) -> &'static str {
    let ints = (0..q.vars.len()).filter(|&i| is_integer(q, i)).count();
    match (ints, q.vars.len() - ints) {
        (0, _) => "QF_LRA",
        (_, 0) => "QF_LIA",
        _ => "QF_LIRA",
    }
}

fn is_integer(q: &Question, i: usize) -> bool {
    q.integer.get(i).copied().unwrap_or(false)
}

/// Words that a variable's symbol must not be: SMT-LIB's reserved words and
/// commands, and the function symbols of the Core, Ints, Reals and
/// Reals_Ints theories (quoting does not help: `|abs|` is the symbol `abs`).
const TAKEN: &[&str] = &[
    "!",
    "_",
    "as",
    "BINARY",
    "DECIMAL",
    "exists",
    "forall",
    "HEXADECIMAL",
    "let",
    "match",
    "NUMERAL",
    "par",
    "STRING",
    "assert",
    "check-sat",
    "check-sat-assuming",
    "declare-const",
    "declare-datatype",
    "declare-datatypes",
    "declare-fun",
    "declare-sort",
    "define-fun",
    "define-fun-rec",
    "define-funs-rec",
    "define-sort",
    "echo",
    "exit",
    "get-assertions",
    "get-assignment",
    "get-info",
    "get-model",
    "get-option",
    "get-proof",
    "get-unsat-assumptions",
    "get-unsat-core",
    "get-value",
    "pop",
    "push",
    "reset",
    "reset-assertions",
    "set-info",
    "set-logic",
    "set-option",
    "true",
    "false",
    "not",
    "and",
    "or",
    "xor",
    "=>",
    "=",
    "distinct",
    "ite",
    "+",
    "-",
    "*",
    "/",
    "div",
    "mod",
    "abs",
    "<",
    "<=",
    ">",
    ">=",
    "to_real",
    "to_int",
    "is_int",
    "Int",
    "Real",
    "Bool",
];

/// Characters a simple symbol may hold besides letters and digits.
const SYMBOL_PUNCTUATION: &str = "~!@$%^&*_-+=<>.?/";

fn is_simple_symbol(s: &str) -> bool {
    !s.is_empty()
        && !s.starts_with(|c: char| c.is_ascii_digit())
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || SYMBOL_PUNCTUATION.contains(c))
}

/// Whether `s` can be written quoted: printable ASCII or space, no `|` or
/// `\`.
fn is_quotable(s: &str) -> bool {
    s.chars()
        .all(|c| (c == ' ' || c.is_ascii_graphic()) && c != '|' && c != '\\')
}

/// The symbol `name` is declared as, and whether it differs from the name
/// (up to quotes).
fn symbol_of(name: &str) -> (String, bool) {
    let usable = !name.is_empty()
        && !TAKEN.contains(&name)
        && !name.starts_with(['@', '.'])
        && is_quotable(name);
    if usable {
        return if is_simple_symbol(name) {
            (name.to_string(), false)
        } else {
            (format!("|{name}|"), false)
        };
    }
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || SYMBOL_PUNCTUATION.contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    s.insert_str(0, "v_");
    (s, true)
}

/// One symbol per variable of `q`, all distinct; `true` where the symbol is
/// not the variable's name.
pub fn symbols(q: &Question) -> Vec<(String, bool)> {
    let mut used = BTreeSet::new();
    q.vars
        .iter()
        .map(|name| {
            let (base, mut renamed) = symbol_of(name);
            let mut sym = base.clone();
            let mut k = 1;
            // Quoted and simple spellings of one symbol are the same symbol.
            while !used.insert(sym.trim_matches('|').to_string()) {
                renamed = true;
                sym = match base.strip_suffix('|') {
                    Some(b) => format!("{b}!{k}|"),
                    None => format!("{base}!{k}"),
                };
                k += 1;
            }
            (sym, renamed)
        })
        .collect()
}

/// An integer numeral, `(- 5)` when negative; `5.0` in the decimal form.
fn integer(n: &BigInt, decimal: bool) -> String {
    let dot = if decimal { ".0" } else { "" };
    if n.is_negative() {
        format!("(- {}{dot})", -n)
    } else {
        format!("{n}{dot}")
    }
}

/// An exact rational constant: `3`, `(- 5)`, `(/ 1 3)`, `(- (/ 1 3))`; in
/// the decimal form `3.0`, `(/ 1.0 3.0)`.
pub fn constant(r: &Rational, decimal: bool) -> String {
    if r.denom().is_one() {
        return integer(r.numer(), decimal);
    }
    let dot = if decimal { ".0" } else { "" };
    let frac = format!("(/ {}{dot} {}{dot})", r.numer().abs(), r.denom());
    if r.is_negative() {
        format!("(- {frac})")
    } else {
        frac
    }
}

fn lcm(a: &BigInt, b: &BigInt) -> BigInt {
    let g = gcd(a, b);
    (a / &g) * b
}

fn gcd(a: &BigInt, b: &BigInt) -> BigInt {
    let (mut a, mut b) = (a.abs(), b.abs());
    while !b.is_zero() {
        let r = &a % &b;
        a = b;
        b = r;
    }
    a
}

/// The whole script for `q`, answered `sat` (a point exists) or not, with
/// each line of `comment` as a leading `;` comment: [`question`] and
/// `(exit)`.
pub fn script(q: &Question, sat: bool, comment: &str) -> String {
    let mut s = question(q, sat, comment);
    s.push_str("(exit)\n");
    s
}

/// The script for `q` up to its `(check-sat)`, without `(exit)`: a stream
/// of several questions joins these with `(reset)`.
pub fn question(q: &Question, sat: bool, comment: &str) -> String {
    let logic = logic(q);
    let syms = symbols(q);
    let mut s = String::new();
    for line in comment.lines() {
        let _ = writeln!(s, "; {line}");
    }
    let _ = writeln!(s, "(set-info :smt-lib-version 2.6)");
    let _ = writeln!(s, "(set-logic {logic})");
    let status = if sat { "sat" } else { "unsat" };
    let _ = writeln!(s, "(set-info :status {status})");
    for (i, (sym, renamed)) in syms.iter().enumerate() {
        let int = is_integer(q, i);
        if *renamed {
            let _ = writeln!(s, "; {sym} is the variable {:?}", q.vars[i]);
        }
        let sort = if int { "Int" } else { "Real" };
        let _ = writeln!(s, "(declare-fun {sym} () {sort})");
    }
    for row in &q.rows {
        let _ = writeln!(s, "(assert {})", row_text(q, &syms, logic, row));
    }
    let _ = writeln!(s, "(check-sat)");
    s
}

fn row_text(
    q: &Question,
    syms: &[(String, bool)],
    logic: &str,
    row: &crate::certificate::Row,
) -> String {
    let (coeffs, rhs) = if logic == "QF_LIA" {
        // No division over the integers: clear the denominators.
        let l = row
            .coeffs
            .iter()
            .map(|(_, c)| c.denom().clone())
            .fold(row.rhs.denom().clone(), |a, b| lcm(&a, &b));
        let l = Rational::from_integer(l);
        (
            row.coeffs
                .iter()
                .map(|(i, c)| (*i, c * &l))
                .collect::<Vec<_>>(),
            &row.rhs * &l,
        )
    } else {
        (row.coeffs.clone(), row.rhs.clone())
    };
    let decimal = logic == "QF_LIRA";
    let terms: Vec<String> = coeffs
        .iter()
        .filter(|(_, c)| !c.is_zero())
        .map(|(i, c)| {
            let var = if decimal && is_integer(q, *i) {
                format!("(to_real {})", syms[*i].0)
            } else {
                syms[*i].0.clone()
            };
            if c.is_one() {
                var
            } else if (-c).is_one() {
                format!("(- {var})")
            } else {
                format!("(* {} {var})", constant(c, decimal))
            }
        })
        .collect();
    let lhs = match terms.len() {
        0 => constant(&Rational::zero(), decimal),
        1 => terms[0].clone(),
        _ => format!("(+ {})", terms.join(" ")),
    };
    let op = match row.rel {
        Rel::Le => "<=",
        Rel::Lt => "<",
        Rel::Eq => "=",
    };
    format!("({op} {lhs} {})", constant(&rhs, decimal))
}

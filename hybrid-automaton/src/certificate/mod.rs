//! The trusted kernel of the verifier: the questions it asks, in exact
//! rational arithmetic, and the certificates that answer them.
//!
//! A [`Question`] is a conjunction of linear rows `Σ cᵢ·xᵢ (≤ | < | =) r`
//! over named reals, some of them declared integers. The verifier answers
//! it "a point exists" only with a [`Certificate::Point`] and "no point
//! exists" only with a [`Certificate::Farkas`]; both are checked by
//! [`check`] (in `check.rs`, with no floating-point number on the path).
//!
//! In JSON every rational is a string, `"1/3"` or `"-5"`, so that no
//! reader rounds it.

mod check;
mod solve;

pub use check::{CheckError, check};
pub(crate) use solve::solve_with_defaults;

use num_rational::BigRational;
use serde::{Deserialize, Serialize};

/// An exact rational number.
pub type Rational = BigRational;

/// How a row compares its left-hand side with its right-hand side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rel {
    /// `≤`
    Le,
    /// `<`
    Lt,
    /// `=`
    Eq,
}

/// One linear row `Σ coeffs · x (rel) rhs`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// `(variable index, coefficient)`, each index at most once.
    #[serde(with = "text::pairs")]
    pub coeffs: Vec<(usize, Rational)>,
    /// The comparison.
    pub rel: Rel,
    /// Right-hand side.
    #[serde(with = "text::one")]
    pub rhs: Rational,
}

/// A conjunction of rows over named reals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Question {
    /// The reals' names, in index order.
    pub vars: Vec<String>,
    /// Which reals are declared integers (same length as `vars`).
    pub integer: Vec<bool>,
    /// The rows, all of which must hold.
    pub rows: Vec<Row>,
}

/// Evidence for an answer to a [`Question`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Certificate {
    /// A point (one value per variable) at which every row holds exactly,
    /// integers where declared: the question has a point.
    Point(#[serde(with = "text::many")] Vec<Rational>),
    /// One multiplier per row, `y ≥ 0` on `≤` and `<` rows and free on `=`
    /// rows, with `yᵀA = 0` and either `yᵀb < 0`, or `yᵀb ≤ 0` and `y > 0`
    /// on some `<` row (Motzkin's transposition theorem): the rows have no
    /// real point, hence no integer one.
    Farkas {
        /// `y`, in the order of the rows.
        #[serde(with = "text::many")]
        multipliers: Vec<Rational>,
    },
}

/// What was decided about a question.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Answer {
    /// A point exists (certified by a [`Certificate::Point`]).
    Sat,
    /// No point exists (certified by a [`Certificate::Farkas`]).
    Unsat,
    /// Not decided: no certificate was found or none checked.
    Unknown,
}

/// A question the verifier asked, its answer and the certificate the
/// answer rests on (`None` exactly when the answer is
/// [`Answer::Unknown`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decided {
    /// The question.
    pub question: Question,
    /// The answer.
    pub answer: Answer,
    /// The evidence, checked by [`check`] before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certificate: Option<Certificate>,
    /// Which check asked it and, for an unknown answer, why it stayed
    /// unknown.
    pub context: String,
}

/// How `Σ c·x` compares with `r`, in exact arithmetic: the sum is kept
/// over one denominator and reduced never (a product of small integers
/// costs less than the greatest common divisor each rational operation
/// takes to stay in lowest terms).
pub fn compare_dot<'a>(
    terms: impl IntoIterator<Item = (&'a Rational, &'a Rational)>,
    r: &Rational,
) -> std::cmp::Ordering {
    use num_bigint::BigInt;
    use num_traits::One;
    let mut num = BigInt::from(0);
    let mut den = BigInt::one();
    for (c, x) in terms {
        if c.numer().sign() == num_bigint::Sign::NoSign
            || x.numer().sign() == num_bigint::Sign::NoSign
        {
            continue;
        }
        let d = c.denom() * x.denom();
        num = num * &d + c.numer() * x.numer() * &den;
        den *= d;
    }
    // Denominators are positive: compare num / den with r.numer / r.denom.
    (num * r.denom()).cmp(&(r.numer() * den))
}

/// The exact rational value of a finite `f64` (every double is a dyadic
/// rational); `None` for NaN and infinities.
pub fn rational_of_f64(v: f64) -> Option<Rational> {
    Rational::from_float(v)
}

/// The shortest decimal that rounds to the finite `v` (what `{v:e}`
/// prints), as an exact rational; `None` for NaN and infinities.
///
/// This is how the verifier reads a model's constants. A decimal written
/// with at most 15 significant digits is the only decimal of that length
/// in its double's rounding interval, so it comes back exactly as written:
/// `0.1` is read as `1/10`, not as the double's dyadic value
/// `0.1000000000000000055511151231257827…`. A constant that is no such
/// decimal (`1/3` folded to a double, `pi`) is read as the shortest decimal
/// of its double, within half an ulp of it.
pub fn rational_of_decimal(v: f64) -> Option<Rational> {
    if !v.is_finite() {
        return None;
    }
    // An integral double below 2^53 is its own shortest decimal (every
    // decimal with fewer digits is another integer, and one with a
    // fraction has more), and converts exactly: no printing and parsing.
    if v.trunc() == v && v.abs() < 9_007_199_254_740_992.0 {
        return Some(Rational::from_integer(num_bigint::BigInt::from(v as i64)));
    }
    parse_rational(&format!("{v:e}"))
}

/// The double nearest to `r` (within one rounding of each of numerator and
/// denominator and of their quotient: for display only, never for a
/// decision).
pub fn f64_of_rational(r: &Rational) -> f64 {
    use num_traits::ToPrimitive;
    r.to_f64().unwrap_or(f64::NAN)
}

/// Parses `"-5"`, `"1/3"` or a decimal such as `"0.1"`, `"-2.5e-8"`
/// exactly.
pub fn parse_rational(s: &str) -> Option<Rational> {
    use num_bigint::BigInt;
    let s = s.trim();
    if let Some((n, d)) = s.split_once('/') {
        let n: BigInt = n.trim().parse().ok()?;
        let d: BigInt = d.trim().parse().ok()?;
        if d == BigInt::from(0) {
            return None;
        }
        return Some(Rational::new(n, d));
    }
    let (mantissa, exp) = match s.find(['e', 'E']) {
        Some(i) => (&s[..i], s[i + 1..].parse::<i32>().ok()?),
        None => (s, 0),
    };
    let (neg, digits) = match mantissa.strip_prefix('-') {
        Some(m) => (true, m),
        None => (false, mantissa.strip_prefix('+').unwrap_or(mantissa)),
    };
    let (int, frac) = digits.split_once('.').unwrap_or((digits, ""));
    if int.is_empty() && frac.is_empty() {
        return None;
    }
    if !int.chars().chain(frac.chars()).all(|c| c.is_ascii_digit()) {
        return None;
    }
    let all = format!("{int}{frac}");
    let n: BigInt = if all.is_empty() {
        BigInt::from(0)
    } else {
        all.parse().ok()?
    };
    let scale = exp - i32::try_from(frac.len()).ok()?;
    let ten = BigInt::from(10);
    let p = num_traits::pow(ten, scale.unsigned_abs() as usize);
    let mut r = if scale >= 0 {
        Rational::from_integer(n * p)
    } else {
        Rational::new(n, p)
    };
    if neg {
        r = -r;
    }
    Some(r)
}

/// Rationals in JSON as strings.
mod text {
    use super::{Rational, parse_rational};
    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serializer};

    fn parse<E: Error>(s: &str) -> Result<Rational, E> {
        parse_rational(s).ok_or_else(|| E::custom(format!("`{s}` is not a rational number")))
    }

    pub mod one {
        use super::*;
        pub fn serialize<S: Serializer>(r: &Rational, s: S) -> Result<S::Ok, S::Error> {
            s.serialize_str(&r.to_string())
        }
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Rational, D::Error> {
            parse(&String::deserialize(d)?)
        }
    }

    pub mod many {
        use super::*;
        pub fn serialize<S: Serializer>(v: &[Rational], s: S) -> Result<S::Ok, S::Error> {
            s.collect_seq(v.iter().map(|r| r.to_string()))
        }
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Rational>, D::Error> {
            Vec::<String>::deserialize(d)?
                .iter()
                .map(|s| parse(s))
                .collect()
        }
    }

    pub mod pairs {
        use super::*;
        pub fn serialize<S: Serializer>(v: &[(usize, Rational)], s: S) -> Result<S::Ok, S::Error> {
            s.collect_seq(v.iter().map(|(i, r)| (i, r.to_string())))
        }
        pub fn deserialize<'de, D: Deserializer<'de>>(
            d: D,
        ) -> Result<Vec<(usize, Rational)>, D::Error> {
            Vec::<(usize, String)>::deserialize(d)?
                .iter()
                .map(|(i, s)| Ok((*i, parse(s)?)))
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn integral_doubles_read_as_their_printed_decimal() {
        // The shortcut for integers agrees with printing and parsing,
        // up to 2^53 and at its edge; past it, the printed decimal decides.
        let mut vals = vec![0.0, -0.0, 1.0, -1.0, 3.0, 1e15, 123_456_789.0];
        vals.extend([
            2f64.powi(53) - 1.0,
            -(2f64.powi(53) - 1.0),
            2f64.powi(53),
            1e22,
        ]);
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..2000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            vals.push(((x >> 11) as f64) * if x & 1 == 0 { 1.0 } else { -1.0 });
            vals.push(((x >> 40) as f64) - 8_000_000.0);
        }
        for v in vals {
            assert_eq!(
                rational_of_decimal(v),
                parse_rational(&format!("{v:e}")),
                "{v:e}"
            );
        }
    }

    use super::*;

    fn r(s: &str) -> Rational {
        parse_rational(s).unwrap()
    }

    #[test]
    fn decimals_parse_to_the_rational_written() {
        assert_eq!(r("0.1"), Rational::new(1.into(), 10.into()));
        assert_eq!(r("-5"), Rational::from_integer((-5).into()));
        assert_eq!(r("1/3"), Rational::new(1.into(), 3.into()));
        assert_eq!(r("5e-8"), Rational::new(1.into(), 20_000_000.into()));
        assert_eq!(r("-2.5E2"), Rational::from_integer((-250).into()));
        assert_eq!(r(".5"), Rational::new(1.into(), 2.into()));
        for bad in ["", "x", "1/0", "1.2.3", "-", "e5", "1e"] {
            assert_eq!(parse_rational(bad), None, "{bad}");
        }
        // fl(0.1) is not 1/10.
        assert_ne!(rational_of_f64(0.1).unwrap(), r("0.1"));
    }

    #[test]
    fn a_double_is_read_as_the_decimal_written() {
        assert_eq!(rational_of_decimal(0.1).unwrap(), r("1/10"));
        assert_eq!(rational_of_decimal(-2.5e-8).unwrap(), r("-25/1000000000"));
        assert_eq!(rational_of_decimal(0.0).unwrap(), r("0"));
        assert_eq!(rational_of_decimal(1e300).unwrap(), r("1e300"));
        // 1/3 is no decimal: its double's shortest decimal.
        assert_eq!(
            rational_of_decimal(1.0 / 3.0).unwrap(),
            r("0.3333333333333333")
        );
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(rational_of_decimal(bad), None);
        }
        // Every decimal of at most 15 significant digits comes back as
        // written, over many magnitudes (a fixed pseudo-random sample).
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..20_000 {
            let digits = 1 + (next() % 15) as u32;
            let mantissa = next() % 10u64.pow(digits);
            let exp = (next() % 80) as i32 - 40;
            let text = format!("{mantissa}e{exp}");
            let v: f64 = text.parse().unwrap();
            assert_eq!(rational_of_decimal(v).unwrap(), r(&text), "{text}");
            // And the nearest double of the rational is the double.
            assert_eq!(f64_of_rational(&r(&text)), v, "{text}");
        }
    }

    #[test]
    fn json_carries_rationals_as_strings() {
        let d = Decided {
            question: Question {
                vars: vec!["x".into()],
                integer: vec![false],
                rows: vec![Row {
                    coeffs: vec![(0, r("3"))],
                    rel: Rel::Le,
                    rhs: r("1"),
                }],
            },
            answer: Answer::Sat,
            certificate: Some(Certificate::Point(vec![r("1/3")])),
            context: "test".into(),
        };
        let j = serde_json::to_value(&d).unwrap();
        assert_eq!(j["certificate"], serde_json::json!({"point": ["1/3"]}));
        assert_eq!(
            j["question"]["rows"][0]["coeffs"],
            serde_json::json!([[0, "3"]])
        );
        let back: Decided = serde_json::from_value(j).unwrap();
        assert_eq!(back, d);
        let f: Certificate =
            serde_json::from_str(r#"{"farkas": {"multipliers": ["1", "-1/2"]}}"#).unwrap();
        assert_eq!(
            f,
            Certificate::Farkas {
                multipliers: vec![r("1"), r("-1/2")]
            }
        );
        assert!(serde_json::from_str::<Certificate>(r#"{"point": [0.5]}"#).is_err());
    }
}

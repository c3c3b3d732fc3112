//! What the concrete search draws states from: a [`Sampler`] of states,
//! drawing from the search's own seeded generator [`SearchRng`]. The core
//! names no foreign type here, so that it needs no property-testing crate;
//! with the `proptest` feature, the `Proptest` adapter turns any proptest
//! strategy into a sampler, drawing exactly what a proptest `TestRunner`
//! seeded from [`VerifyConfig::seed`](super::VerifyConfig::seed) draws.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use std::fmt;
use std::ops::{Range, RangeInclusive};

/// The deterministic random number generator of one concrete search,
/// seeded from [`VerifyConfig::seed`](super::VerifyConfig::seed): the
/// samplers of one [`verify`](super::verify) draw from it in the order
/// they were added, so the same seed draws the same states.
pub struct SearchRng {
    seed: u64,
    rng: ChaCha8Rng,
    /// The proptest runner the `Proptest` adapter draws from, made from the
    /// same seed when first asked; apart from `rng`, so that the plain
    /// samplers and the adapter do not change each other's draws.
    #[cfg(feature = "proptest")]
    runner: Option<proptest::test_runner::TestRunner>,
}

/// The 32-byte seed of both generators: `seed` in its first eight bytes
/// (little-endian), zeros after.
fn seed_bytes(seed: u64) -> [u8; 32] {
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    bytes
}

impl SearchRng {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        SearchRng {
            seed,
            rng: ChaCha8Rng::from_seed(seed_bytes(seed)),
            #[cfg(feature = "proptest")]
            runner: None,
        }
    }

    /// The seed it was made with.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The next 64 uniformly random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.rng.next_u64()
    }

    /// An integer uniform in `0..n` (exactly uniform: rejection, no bias
    /// towards small values).
    ///
    /// # Panics
    ///
    /// When `n` is 0 (the range is empty).
    pub fn below(&mut self, n: u64) -> u64 {
        assert!(n > 0, "SearchRng::below(0): the range 0..0 is empty");
        // Lemire's multiply-and-shift, rejecting the low products that
        // would favour some values.
        let threshold = n.wrapping_neg() % n;
        loop {
            let m = u128::from(self.next_u64()) * u128::from(n);
            if (m as u64) >= threshold {
                return (m >> 64) as u64;
            }
        }
    }

    /// A float uniform in `[lo, hi)`, or `lo` when `lo == hi`: one of the
    /// 2^53 evenly spaced fractions of the width, added to `lo`.
    ///
    /// # Panics
    ///
    /// When `lo` or `hi` is not finite, or `lo > hi`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        assert!(
            lo.is_finite() && hi.is_finite() && lo <= hi,
            "SearchRng::uniform({lo}, {hi}): not a finite interval"
        );
        let u = (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        let width = hi - lo;
        let x = if width.is_finite() {
            lo + width * u
        } else {
            // Wider than the largest double: weigh the ends instead.
            lo * (1.0 - u) + hi * u
        };
        // Rounding may reach `hi`; the interval is half-open.
        if x < hi { x } else { lo.max(hi.next_down()) }
    }

    /// The proptest runner of this search: the one `TestRunner` every
    /// `Proptest` sampler of a search shares, seeded as the verifier's
    /// search always was (ChaCha, [`seed`](Self::seed) in the first eight
    /// bytes of the seed).
    #[cfg(feature = "proptest")]
    pub(crate) fn runner(&mut self) -> &mut proptest::test_runner::TestRunner {
        use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
        let seed = self.seed;
        self.runner.get_or_insert_with(|| {
            TestRunner::new_with_rng(
                Config::default(),
                TestRng::from_seed(RngAlgorithm::ChaCha, &seed_bytes(seed)),
            )
        })
    }
}

impl fmt::Debug for SearchRng {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SearchRng")
            .field("seed", &self.seed)
            .finish_non_exhaustive()
    }
}

/// Where the concrete search draws states `X` from (see
/// [`VerifyOptions::search`](super::VerifyOptions::search)): one state per
/// call, from the search's generator, so that a seed fixes every state
/// drawn.
///
/// Implemented for integer ranges (`0u8..16`, `0u32..=63`, …: a uniform
/// integer), float ranges (`-1.0..10.0`: a uniform float), a box
/// `Vec<RangeInclusive<f64>>` (one uniform float per coordinate, in
/// order), and closures `Fn(&mut SearchRng) -> Option<X>`. With the crate's
/// `proptest` feature, `Proptest(strategy)` draws from a proptest strategy.
///
/// # Examples
///
/// A state of two reals, drawn in a box by a closure, and the same box as
/// a plain sampler:
///
/// ```
/// use hybrid_automaton::verify::{SearchRng, Sampler, VerifyOptions};
///
/// let state = |rng: &mut SearchRng| Some([rng.uniform(-2.0, 2.0), rng.uniform(-5.0, 5.0)]);
/// let mut rng = SearchRng::new(7);
/// let [y, v] = state.draw(&mut rng).unwrap();
/// assert!((-2.0..2.0).contains(&y) && (-5.0..5.0).contains(&v));
///
/// // The same seed draws the same states.
/// let boxed = vec![-2.0..=2.0, -5.0..=5.0];
/// let a = boxed.draw(&mut SearchRng::new(7)).unwrap();
/// assert_eq!(a, vec![y, v]);
///
/// // 400 states of `state` are drawn for the opaque atoms of a model.
/// let opts: VerifyOptions<[f64; 2]> = VerifyOptions::new().search(state, 400);
/// # let _ = opts;
/// ```
pub trait Sampler<X> {
    /// One state drawn with `rng`, or `None` when this draw gives none (an
    /// empty range, a strategy that rejected): the case still counts
    /// towards the search's cases, with no state tried.
    fn draw(&self, rng: &mut SearchRng) -> Option<X>;
}

impl<X, F> Sampler<X> for F
where
    F: Fn(&mut SearchRng) -> Option<X>,
{
    fn draw(&self, rng: &mut SearchRng) -> Option<X> {
        self(rng)
    }
}

/// Integer ranges: a value uniform in the range, `None` when it is empty.
macro_rules! integer_samplers {
    ($($t:ty),*) => {$(
        impl Sampler<$t> for Range<$t> {
            fn draw(&self, rng: &mut SearchRng) -> Option<$t> {
                if self.start >= self.end {
                    return None;
                }
                // At most 2^64 - 1 values: the width fits a u64.
                let width = (self.end as i128 - self.start as i128) as u64;
                Some((self.start as i128 + i128::from(rng.below(width))) as $t)
            }
        }

        impl Sampler<$t> for RangeInclusive<$t> {
            fn draw(&self, rng: &mut SearchRng) -> Option<$t> {
                let (lo, hi) = (*self.start(), *self.end());
                if lo > hi {
                    return None;
                }
                let last = (hi as i128 - lo as i128) as u64;
                let k = if last == u64::MAX { rng.next_u64() } else { rng.below(last + 1) };
                Some((lo as i128 + i128::from(k)) as $t)
            }
        }
    )*};
}

integer_samplers!(u8, u16, u32, u64, usize, i8, i16, i32, i64, isize);

/// `lo..hi`: a float uniform in `[lo, hi)`; `None` unless `lo < hi`, both
/// finite.
impl Sampler<f64> for Range<f64> {
    fn draw(&self, rng: &mut SearchRng) -> Option<f64> {
        let (lo, hi) = (self.start, self.end);
        (lo.is_finite() && hi.is_finite() && lo < hi).then(|| rng.uniform(lo, hi))
    }
}

/// `lo..=hi`: a float uniform in `[lo, hi)` (`lo` when `lo == hi`; the end
/// `hi` has probability zero either way); `None` unless `lo <= hi`, both
/// finite.
impl Sampler<f64> for RangeInclusive<f64> {
    fn draw(&self, rng: &mut SearchRng) -> Option<f64> {
        let (lo, hi) = (*self.start(), *self.end());
        (lo.is_finite() && hi.is_finite() && lo <= hi).then(|| rng.uniform(lo, hi))
    }
}

/// A box, one interval per coordinate: a point with each coordinate
/// uniform in its interval (drawn in order, as `lo..=hi` draws it);
/// `None` when some interval is empty or not finite.
impl Sampler<Vec<f64>> for Vec<RangeInclusive<f64>> {
    fn draw(&self, rng: &mut SearchRng) -> Option<Vec<f64>> {
        self.iter().map(|r| r.draw(rng)).collect()
    }
}

/// A proptest strategy as a [`Sampler`] (with the `proptest` feature): each
/// draw is the current value of a new value tree, from the one proptest
/// runner of the search, seeded from
/// [`VerifyConfig::seed`](super::VerifyConfig::seed) (ChaCha, the seed in
/// its first eight bytes), which every `Proptest` sampler of a search
/// shares in the order the samplers were added. A strategy's draws
/// therefore do not depend on plain samplers added beside it; `None` when
/// the strategy rejects.
///
/// ```
/// use hybrid_automaton::verify::{Proptest, VerifyOptions};
/// use proptest::prelude::*;
///
/// let levels = (-1.0f64..10.0).prop_map(|l| [l]);
/// let opts: VerifyOptions<[f64; 1]> = VerifyOptions::new().search(Proptest(levels), 500);
/// # let _ = opts;
/// ```
#[cfg(feature = "proptest")]
#[derive(Debug, Clone)]
pub struct Proptest<S>(pub S);

#[cfg(feature = "proptest")]
impl<S: proptest::strategy::Strategy> Sampler<S::Value> for Proptest<S> {
    fn draw(&self, rng: &mut SearchRng) -> Option<S::Value> {
        use proptest::strategy::ValueTree;
        self.0.new_tree(rng.runner()).ok().map(|t| t.current())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_is_drawn_inside_and_the_seed_decides_the_points() {
        let cube = vec![-2.0..=2.0, 0.0..=0.0, 10.0..=1e6];
        let points = |seed| {
            let mut rng = SearchRng::new(seed);
            (0..500)
                .map(|_| cube.draw(&mut rng).unwrap())
                .collect::<Vec<_>>()
        };
        let a = points(0x5eed);
        for p in &a {
            assert_eq!(p.len(), 3);
            for (x, r) in p.iter().zip(&cube) {
                assert!(r.contains(x), "{x} outside {r:?}");
            }
            assert_eq!(p[1], 0.0);
        }
        // Not a constant: the points spread over the box.
        assert!(a.iter().any(|p| p[0] < -1.0) && a.iter().any(|p| p[0] > 1.0));
        assert_eq!(a, points(0x5eed), "one seed, one sequence");
        let b = points(0x5eee);
        assert!(
            a.iter().zip(&b).all(|(p, q)| p[0] != q[0]),
            "another seed draws other points"
        );
        // An empty interval draws nothing.
        let empty = vec![0.0..=1.0, 1.0..=0.0];
        assert_eq!(empty.draw(&mut SearchRng::new(1)), None);
        assert_eq!((1.0..1.0).draw(&mut SearchRng::new(1)), None);
    }

    #[test]
    fn integer_ranges_draw_every_value_and_nothing_outside() {
        let mut rng = SearchRng::new(3);
        let mut seen = [0u32; 16];
        for _ in 0..1600 {
            let k = (0u8..16).draw(&mut rng).unwrap();
            seen[usize::from(k)] += 1;
        }
        assert!(seen.iter().all(|&n| n > 50), "{seen:?}");
        for _ in 0..200 {
            let k = (-3i32..=3).draw(&mut rng).unwrap();
            assert!((-3..=3).contains(&k));
            let big = (u64::MAX - 1..=u64::MAX).draw(&mut rng).unwrap();
            assert!(big >= u64::MAX - 1);
        }
        assert!((0..=u64::MAX).draw(&mut rng).is_some());
        assert!((i64::MIN..i64::MAX).draw(&mut rng).is_some());
        assert_eq!((5u32..5).draw(&mut rng), None);
        #[allow(clippy::reversed_empty_ranges)]
        let reversed = 2u8..=1;
        assert_eq!(reversed.draw(&mut rng), None);
    }

    #[test]
    fn uniform_stays_below_its_end() {
        let mut rng = SearchRng::new(9);
        for _ in 0..1000 {
            let x = rng.uniform(1.0, 1.0 + f64::EPSILON);
            assert!((1.0..1.0 + f64::EPSILON).contains(&x));
            let y = rng.uniform(-f64::MAX, f64::MAX);
            assert!(y.is_finite());
        }
        assert_eq!(rng.uniform(4.0, 4.0), 4.0);
    }

    #[test]
    #[should_panic(expected = "empty")]
    fn below_zero_is_refused() {
        SearchRng::new(0).below(0);
    }

    /// The adapter draws what the verifier drew before it existed: one
    /// proptest `TestRunner` seeded with ChaCha from the seed's eight
    /// little-endian bytes, shared by the strategies in their order; a
    /// plain sampler between them changes none of their draws.
    #[cfg(feature = "proptest")]
    #[test]
    fn the_adapter_draws_what_the_seeded_test_runner_draws() {
        use proptest::prelude::*;
        use proptest::strategy::ValueTree;
        use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

        let seed = 0x5eedu64;
        let first = (-1.0f64..10.0, prop::collection::vec(0u32..9, 0..4));
        let second = prop_oneof![Just(None), (0u8..200).prop_map(Some)];

        let mut bytes = [0u8; 32];
        bytes[..8].copy_from_slice(&seed.to_le_bytes());
        let mut runner = TestRunner::new_with_rng(
            Config::default(),
            TestRng::from_seed(RngAlgorithm::ChaCha, &bytes),
        );
        let old_first: Vec<_> = (0..50)
            .map(|_| first.new_tree(&mut runner).unwrap().current())
            .collect();
        let old_second: Vec<_> = (0..50)
            .map(|_| second.new_tree(&mut runner).unwrap().current())
            .collect();

        let (a, b) = (Proptest(first), Proptest(second));
        let mut rng = SearchRng::new(seed);
        let new_first: Vec<_> = (0..50)
            .map(|_| {
                let _ = (0.0..=1.0).draw(&mut rng);
                a.draw(&mut rng).unwrap()
            })
            .collect();
        let new_second: Vec<_> = (0..50).map(|_| b.draw(&mut rng).unwrap()).collect();
        assert_eq!(new_first, old_first);
        assert_eq!(new_second, old_second);
        // And another seed, other draws.
        let mut other = SearchRng::new(seed + 1);
        let c: Vec<_> = (0..50).map(|_| a.draw(&mut other).unwrap()).collect();
        assert_ne!(c, old_first);
    }
}

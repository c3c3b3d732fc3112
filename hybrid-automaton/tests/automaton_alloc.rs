//! With `TraceLevel::Off` a step allocates nothing: the allocations of a
//! run do not grow with its length. Counted per thread by a wrapping
//! allocator (this file holds one test so that nothing else runs beside it).

use hybrid_automaton::automaton::{
    Cmp, Edge, Executor, Guard, HybridAutomaton, Limits, Ode, Reset, Step, Termination, TraceLevel,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

fn allocations_of(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(|c| c.get());
    f();
    ALLOCATIONS.with(|c| c.get()) - before
}

#[test]
fn runs_without_trace_allocate_independently_of_their_length() {
    // Discrete flows, opaque and linear atoms, jumps with resets and a budget.
    let h: HybridAutomaton<u8, [f64; 2]> = HybridAutomaton::builder("ping-pong")
        .mode(0, |x: &mut [f64; 2]| {
            x[0] += 1.0;
            x[1] += 0.01;
            Step::Advanced { dt: 0.1 }
        })
        .mode(1, |x: &mut [f64; 2]| {
            x[0] -= 1.0;
            Step::Advanced { dt: 0.1 }
        })
        .ode_mode(
            2,
            Ode::new(0.1, |_: &[f64], dx: &mut [f64]| {
                dx[0] = 0.0;
                dx[1] = -1.0;
            }),
        )
        .initial(0)
        .linear_atom("HIGH", None, vec![1.0, 0.0], Cmp::Ge, 5.0)
        .atom("LOW", None, "x0 <= 0", |x: &[f64; 2]| x[0] <= 0.0)
        .linear_atom("LATE", None, vec![0.0, 1.0], Cmp::Ge, 0.5)
        .edge(
            Edge::new("down", 0, 1)
                .guard(Guard::atom("HIGH"))
                .priority(1),
        )
        .edge(Edge::new("up", 1, 0).guard(Guard::parse("LOW \\ LATE").unwrap()))
        .edge(Edge::new("rest", 1, 2).guard(Guard::parse("LOW & LATE").unwrap()))
        .edge(
            Edge::new("back", 2, 0)
                .guard(Guard::atom("LATE").not())
                .reset(Reset::new("t := 0", |x: &mut [f64; 2]| x[1] = 0.0)),
        )
        .budget("laps", &["up"], u64::MAX)
        .build()
        .unwrap();
    let run = |steps: u64| {
        let mut end = None;
        let n = allocations_of(|| {
            let r = Executor::new(&h)
                .trace(TraceLevel::Off)
                .monitor(false)
                .limits(Limits {
                    max_steps: steps,
                    max_jumps: u64::MAX,
                })
                .run(0, [0.0, 0.0], |_| ());
            end = Some((r.count("back"), r.jumps, r.termination));
        });
        (n, end.unwrap())
    };
    let (short, (_, j1, t1)) = run(1_000);
    let (long, (back, j2, t2)) = run(100_000);
    assert!(back.unwrap() > 100, "the ode mode is visited");
    assert_eq!(t1, Termination::StepBudget);
    assert_eq!(t2, Termination::StepBudget);
    assert!(j2 > 10_000 && j2 > 50 * j1, "jumps {j1} and {j2}");
    assert_eq!(short, long, "allocations grew with the run length");
    // And with the monitor on, too.
    let n = |steps: u64| {
        let mut end = None;
        let n = allocations_of(|| {
            let r = Executor::new(&h)
                .trace(TraceLevel::Off)
                .monitor(true)
                .limits(Limits {
                    max_steps: steps,
                    max_jumps: u64::MAX,
                })
                .run(0, [0.0, 0.0], |_| ());
            end = Some(r.termination);
        });
        assert_eq!(end, Some(Termination::StepBudget));
        n
    };
    assert_eq!(n(1_000), n(100_000));

    // A compiled expression evaluates without allocating at all.
    let names = hybrid_automaton::expr::Names::new(&["x", "y"]).parameter("k", 0.5);
    let e =
        hybrid_automaton::expr::Expr::parse("max(x, y) * sin(x - k)^2 <= atan2(y, x) | !(x == y)")
            .unwrap();
    let p = hybrid_automaton::expr::Program::compile(&e, &names).unwrap();
    let mut truths = 0;
    let n = allocations_of(|| {
        for i in 0..10_000 {
            let x = [f64::from(i) * 1e-3, 0.5];
            truths += usize::from(p.holds(&x));
        }
    });
    assert!(truths > 0);
    assert_eq!(n, 0, "evaluating a compiled expression allocated");
}

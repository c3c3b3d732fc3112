//! The decided questions collected, with variable names and context, for the SMT-LIB export.

use crate::certificate::{Answer, Certificate, Decided, Question};
use std::cell::RefCell;

thread_local! {
    static COLLECT: RefCell<Option<Collector>> = const { RefCell::new(None) };
}

struct Collector {
    names: Vec<String>,
    context: String,
    decided: Vec<Decided>,
}

/// Starts recording every question decided on this thread, its reals
/// named by `names`.
pub(crate) fn collect_start(names: &[String]) {
    COLLECT.with(|c| {
        *c.borrow_mut() = Some(Collector {
            names: names.to_vec(),
            context: String::new(),
            decided: Vec::new(),
        })
    });
}

/// Names the check that asks the questions from now on.
pub(crate) fn collect_context(context: &str) {
    COLLECT.with(|c| {
        if let Some(c) = c.borrow_mut().as_mut() {
            c.context = context.to_string();
        }
    });
}

/// Runs `f` with the reals of the questions it records named by `names`
/// (those past its end keep `x{i}`), the names before restored after.
pub(crate) fn with_names<T>(names: &[String], f: impl FnOnce() -> T) -> T {
    let before = COLLECT.with(|c| {
        c.borrow_mut()
            .as_mut()
            .map(|c| std::mem::replace(&mut c.names, names.to_vec()))
    });
    let out = f();
    if let Some(before) = before {
        COLLECT.with(|c| {
            if let Some(c) = c.borrow_mut().as_mut() {
                c.names = before;
            }
        });
    }
    out
}

/// Stops recording and returns what was recorded.
pub(crate) fn collect_take() -> Vec<Decided> {
    COLLECT.with(|c| c.borrow_mut().take().map(|c| c.decided).unwrap_or_default())
}

pub(super) fn record(
    question: &Question,
    answer: Answer,
    certificate: Option<&Certificate>,
    why: &str,
) {
    COLLECT.with(|c| {
        if let Some(c) = c.borrow_mut().as_mut() {
            let mut q = question.clone();
            let certificate = certificate.cloned();
            for (i, v) in q.vars.iter_mut().enumerate() {
                match c.names.get(i) {
                    Some(n) => v.clone_from(n),
                    None => *v = format!("x{i}"),
                }
            }
            let context = if why.is_empty() {
                c.context.clone()
            } else {
                format!("{}: {why}", c.context)
            };
            c.decided.push(Decided {
                question: q,
                answer,
                certificate,
                context,
            });
        }
    });
}

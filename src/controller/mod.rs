//! The kinematic-free controller of section III as an instance of the
//! generic automaton (being written).

pub mod report;

pub use report::{
    BendCause, BendRecord, JumpRecord, PeriodRecord, RunReport, Summary, TraceRecord,
};

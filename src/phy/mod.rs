//! The modem (DESIGN.md §4): frame airtime, source level, link budget,
//! half-duplex, reception with SINR over the whole interval or the
//! textbook "any overlap destroys both" model, and a reason for every loss.

mod modem;
mod reception;

pub use modem::{LinkBudget, ModemParams, PerBrackets};
pub use reception::{decide, decide_with, needs_draw, CollisionModel, LossReason, Reception, RxOutcome, RxState};

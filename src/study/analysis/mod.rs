//! What the studies conclude from their records: statistics as data, computed here and
//! rendered by `report`, which only formats them.

pub mod answers;
pub mod cost;
pub mod gci;
pub mod temporal;
pub mod verdicts;

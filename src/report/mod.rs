//! What a trial leaves behind for people: its trace from the bus ([`collect`]), the figures
//! ([`plots`]) and `summary.json` ([`summary`]).

pub mod collect;
pub mod plots;
pub mod summary;
pub mod trace;

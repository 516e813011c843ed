//! What a trial leaves behind for people: its trace from the bus ([`collect`]), the figures
//! ([`plots`]), `summary.json` ([`summary`]) and `frames.csv` ([`csv`]), written together by [`outputs`].

pub mod collect;
pub mod csv;
pub mod outputs;
pub mod plots;
pub mod summary;
pub mod trace;

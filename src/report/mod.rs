//! What a trial leaves behind for people: its trace from the bus ([`collect`]), the figures
//! ([`plots`], and which blob is me: [`blobs`]), `summary.json` ([`summary`]) and `frames.csv` ([`csv`]), written together by [`outputs`];
//! and what an experiment's many trials leave: their figures ([`sweeps`]).

pub mod blobs;
pub mod collect;
pub mod csv;
pub mod outputs;
pub mod plots;
pub mod summary;
pub mod sweeps;
pub mod trace;
pub mod truth;

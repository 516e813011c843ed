//! Small shared pieces of the paper's two networks (the MDN of Sec. 2.3.2 and the contingency
//! classifier of Sec. 2.3.3): fixed-size dense layers, activations, Adam, seeded initialisation.
//!
//! Everything works on `f64` arrays whose sizes are const generics, so the tiny networks of the
//! paper (7 -> 20 -> 16) compile to straight loops without allocation.

pub mod activation;
pub mod adam;
pub mod dense;
pub mod init;
pub mod lanes;

/// The seeded generator (xoshiro256**) shared with the simulator: reproducible shuffles and
/// initialisations from one seed.
pub use sim::rng::Rng;

pub use adam::{Adam, AdamConfig};
pub use dense::Dense;

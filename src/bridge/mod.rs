//! Robot bridges, each its own process and a client of `orbitrig-ipc` like any other
//! language's, and the simulators of the hardware protocols they speak; a bridge never
//! reaches into `runtime` (the daemon): what they share is the model, `motion::limits`
//! and `rt`.

pub mod kuka;
pub mod mock;
pub mod sim;

//! Simulators of the two hardware protocols, for tests, the demo and commissioning dry
//! runs: a KR C4 with RSI ([`krc`], `orbitrig sim-krc`) and an ATI Net F/T sensor
//! speaking RDT ([`netft`], `orbitrig sim-netft`). Both are written from the vendors'
//! protocol descriptions, not from orbitrig's bridge, so the two cannot share a
//! misreading. `sim-krc` tells `sim-netft` where the robot is over a private
//! [`motion_feed`], and the sensor reads the wrench the dynamics model predicts for that
//! measured motion.

pub mod drives;
pub mod feed_reader;
pub mod krc;
pub mod motion_feed;
pub mod netft;
pub mod rdt;
pub mod robot_axes;
pub mod rsi_doc;
pub mod wrench_source;
pub mod xml;

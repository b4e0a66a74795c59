//! The controller daemon: a planner/control thread, a fixed-rate servo thread, monitors
//! and the servo state machine.
//!
//! `servo` is pure logic (unit-tested with a mock clock); `daemon` wires it to threads,
//! the clock ([`crate::rt`]) and iceoryx2. The robot side (the mock the demo and the tests
//! use, the KUKA bridge) lives in [`crate::bridge`].

pub mod config;
pub mod daemon;
pub mod event_log;
pub mod iox_config;
pub mod monitors;
pub mod notify;
pub mod plan;
pub mod record;
pub mod servo;
#[cfg(test)]
mod servo_tests;

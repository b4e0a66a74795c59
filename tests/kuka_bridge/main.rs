//! The KUKA bridge (`orbitrig-bridge-kuka`) as a real process: real UDP on 127.0.0.1 against
//! scripted KRC and Net F/T peers, the real iceoryx2 transport against a scripted daemon.

mod e2e;
mod faults;
mod netft;
mod protocol;
#[path = "../runtime_support/mod.rs"]
mod runtime_support;
mod sim_faults;
mod support;

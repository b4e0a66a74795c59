//! `orbitrig-bridge-kuka`: the real robot bridge. A KR C4 with KUKA.RobotSensorInterface
//! (RSI, UDP/XML, absolute axis correction) and an ATI Net F/T or Axia sensor (RDT, UDP) on
//! one side, the daemon's iceoryx2 services (`ipc/README.md`) on the other: the bridge is one
//! more client of that contract, like a bridge written in C or Python.
//!
//! Files: [`rsi_xml`] the two RSI documents, [`session`] the KRC's session and measured state,
//! [`follow`] the correction sent each cycle, [`netft`] the RDT client, [`tare`] the F/T bias,
//! [`ft_shared`] the lock-free F/T slot, [`events`] the log, [`config`] the bridge file,
//! [`run`] the process, [`args`] the command line.

pub mod args;
pub mod config;
pub mod events;
pub mod follow;
pub mod ft_shared;
pub mod netft;
pub mod os;
pub mod playout;
pub mod rsi_xml;
pub mod run;
pub mod session;
pub mod setpoints;
pub mod tare;

pub use config::{KukaConfig, load_kuka_config};
pub use run::{KukaError, KukaOptions, KukaReport, run};

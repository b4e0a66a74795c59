#![doc = include_str!("../README.md")]

pub mod bridge;
pub mod config;
pub mod model;
pub mod motion;
pub mod plan;
pub mod report;
pub mod rt;
pub mod runtime;

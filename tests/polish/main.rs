//! Issue 14's polish, tested with the real binaries: the systemd units (start limits, failure
//! report, OOM score, no autostart, the mock's rate from the daemon's file), error messages
//! (each cause once, plain words for whole-file problems, replies cut at a word), logs
//! without colour codes off a terminal, the number formats of `report` and `singular`, the
//! figures, and the README's commands (each parses; the ones that can run here do).

mod figures;
mod logs;
mod messages;
mod output;
mod readme;
#[path = "../runtime_support/mod.rs"]
mod runtime_support;
mod support;
mod systemd;

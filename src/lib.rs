//! shaker: a dense vibrofluidized granular bed in a shaken cylinder with a conical floor,
//! after Plati & Puglisi, "Slow time scales in a dense vibrofluidized granular material".
//!
//! The library behind the `shaker` binary; modules follow the data flow of
//! `shared/spec/architecture.md`.

pub mod audit;
pub mod cli;
pub mod config;
pub mod deck;
pub mod dem;
pub mod dump;
pub mod engine;
pub mod fit;
pub mod langevin;
pub mod report;
pub mod series;
pub mod spawn;
pub mod spectra;
pub mod store;
pub mod workflow;

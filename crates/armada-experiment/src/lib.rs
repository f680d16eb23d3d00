//! armada-experiment: the paper's evaluation (section V) reproduced and extended, as
//! experiments anyone can re-run (`armada experiment NAME`).
//!
//! It owns:
//! - the statistics: means with 95% Student's t intervals, proportions with Wilson intervals
//!   ([`stats`]);
//! - the run harness: conditions x trials in parallel on rayon, deterministic for a seed
//!   whatever the thread count, each run's seed derived from the experiment's seed and the
//!   run's stream, results in run order ([`harness`]);
//! - the experiments: `allocation-quality` ([`allocation`]), `goms` ([`goms`]) and
//!   `runtime-vs-lesioned` ([`runtime_vs_lesioned`]), each giving a [`report::Report`]
//!   (tables, a CSV of every run, charts, a JSON summary);
//! - the charts, drawn with plotters as SVG and PNG ([`plot`]), and the writing of a report
//!   into a directory ([`output`]);
//! - the repository's example files, compiled in ([`examples`]).
//!
//! It is an edge crate: [`output`] writes files and [`plot::font`] reads a font; the rest is
//! values in, values out. Allocation timings read the clock ([`allocation`]); nothing else does,
//! and no figure but a timing depends on it. It must not hold simulator, allocator or planner
//! logic: it calls armada-sim, armada-cnp and armada-cbr, and the simulator stays free of
//! rayon and plotters.

pub mod allocation;
pub mod examples;
pub mod goms;
pub mod harness;
pub mod output;
pub mod plot;
pub mod report;
pub mod runtime_vs_lesioned;
pub mod stats;

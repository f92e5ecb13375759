//! Writing results: atomic files, CSV tables, plots. Physics modules never touch files; the
//! `app` layer calls these with finished results.

pub mod atomic;
pub mod plot;
pub mod report;
pub mod run_plots;
pub mod spectra_csv;

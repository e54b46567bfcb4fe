//! Pictures and reports for people: plots of stiffness, responses and spectra.

pub mod plot;
pub mod reproduction;

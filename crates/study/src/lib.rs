//! The seed paper's study and pictures for people: [`reproduction`] runs the study (pure),
//! [`claims`] checks the paper's claims against it (one function per claim), [`figures`] turns
//! it into figures as data (charts and tables), [`plot`] draws charts as PNG or SVG.

pub mod claims;
pub mod faults;
pub mod figures;
pub mod housing;
pub mod plot;
pub mod reproduction;

//! The micro-robot as FMI 2.0 co-simulation FMUs: the packager that builds the `.fmu` files,
//! and (see `master`) the co-simulation master that composes them.

pub mod package;
pub mod registry;

//! The micro-robot as FMI 2.0 co-simulation FMUs: the packager that builds the `.fmu` files,
//! the characterisation of the plant, and the co-simulation master that composes the FMUs.

pub mod atomic;
pub mod characterise;
pub mod ls_ref;
pub mod master;
pub mod package;
pub mod registry;

//! The one crate that holds our FFI: it turns a safe [`FmuModel`] into a complete FMI 2.0 and
//! FMI 3.0 co-simulation shared library (`export_fmu!`), and writes its `modelDescription.xml`
//! (both versions) and documentation from the same variable declarations (`fmu_variables!`).

mod description;
mod description3;
mod documentation;
pub mod ffi;
pub mod ffi3;
mod model;
mod real_fields;
pub mod units;
#[doc(hidden)]
pub mod variables;

pub use description::{check_declarations, guid, model_description};
pub use description3::{model_description_3, time_value_reference};
pub use documentation::{
    documentation_html, finish_page, readable, Packaging, PACKAGING_MARKER, PAPER_CITATION, REFERENCE_MARKER,
};
pub use ffi::ALLOWED_STATES;
pub use model::{
    ContinuousState, DefaultExperiment, EventUpdate, FmuModel, InstanceContext, Messages, ModelInfo, LOG_CATEGORIES,
};
#[doc(hidden)]
pub use model_params::__display_unit;
pub use variables::{
    index_of, Causality, ParamDecl, Params, Range, VarType, VarValue, Variability, VariableDecl, Variables,
};

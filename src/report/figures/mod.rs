//! The paper's figures, one function each, drawn from a built workflow's records (see
//! [`crate::report`]); [`model`] holds the model curves from given parameters.

pub mod model;
pub mod paper;

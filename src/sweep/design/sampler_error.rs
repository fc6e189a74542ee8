//! The error of the method-specific samplers (eFAST curves, finite differences,
//! fractional factorial): which parameter is wrong and what would be valid.

use thiserror::Error;

/// A sampler parameter out of its valid range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SamplerError {
    #[error("{method}: {key} = {value} is not valid: {valid}")]
    Parameter {
        method: &'static str,
        key: &'static str,
        value: String,
        valid: String,
    },
}

impl From<SamplerError> for crate::error::Error {
    fn from(e: SamplerError) -> Self {
        crate::error::Error::Input(Box::new(e))
    }
}

impl SamplerError {
    pub(crate) fn parameter(
        method: &'static str,
        key: &'static str,
        value: impl ToString,
        valid: impl Into<String>,
    ) -> SamplerError {
        SamplerError::Parameter {
            method,
            key,
            value: value.to_string(),
            valid: valid.into(),
        }
    }
}

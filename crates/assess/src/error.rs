use thiserror::Error;

/// Why an assessment could not be computed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum AssessError {
    /// A history or list a metric reads is empty, ragged or not finite.
    #[error(transparent)]
    Structure(#[from] plumb_structure::StructureError),
    /// The spectral acceleration of a record could not be computed.
    #[error("spectral acceleration: {0}")]
    Spectrum(#[from] plumb_excitation::ParameterError),
    /// An actuator story outside the building.
    #[error("actuator story {story} is not one of the building's {stories} stories")]
    Story { story: usize, stories: usize },
    /// An intensity measure that cannot scale a record.
    #[error("its intensity is {0} g: it cannot be scaled to the IDA's intensities")]
    Intensity(f64),
}

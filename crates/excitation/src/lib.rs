//! plumb-excitation

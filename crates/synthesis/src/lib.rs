//! plumb-synthesis

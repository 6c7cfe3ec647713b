//! plumb-structure

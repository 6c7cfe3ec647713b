//! plumb-sync

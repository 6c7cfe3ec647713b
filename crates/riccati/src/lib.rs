//! plumb-riccati

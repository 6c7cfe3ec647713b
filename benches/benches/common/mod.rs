// Shared criterion configuration: modest defaults (the whole run takes minutes); the command
// line (`--warm-up-time`, `--measurement-time`, `--sample-size`) overrides them.
use std::time::Duration;

use criterion::Criterion;

pub fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
}

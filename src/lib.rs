//! The throwcell workspace's root package: it holds the end-to-end tests (`tests/`) and the
//! benchmarks (`benches/`). The code lives in `shared/` (libraries) and `services/` (processes).

//! Integrators on slices with caller-provided workspace (being written).

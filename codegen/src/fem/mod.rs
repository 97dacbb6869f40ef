//! Finite elements: materials, meshes, constant-strain triangles, assembly (being written).

//! Pure physics: involute geometry, mesh stiffness, gear dynamics.

"""The MuJoCo twin of the bin task: scene description from the SDFs, MJCF, backend, cross-check."""

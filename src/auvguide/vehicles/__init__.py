"""Vehicle models: REMUS 100 6-DOF (MSS-equal) and the kinematic amplitude-phase model."""

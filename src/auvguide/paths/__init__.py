"""Path geometry: waypoints, straight segments and path-frame errors, switching, 3-D Dubins."""

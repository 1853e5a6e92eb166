"""Pure core (numpy + numba, no rclpy): dynamics, NMPCF solver, estimators, scenarios, simulator, metrics."""

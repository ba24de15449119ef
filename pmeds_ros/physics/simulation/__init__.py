"""Time integration: the linear part exactly discretised with the nonlinear remainder held
per block (integrator), and the whole run in one process (monolithic), the reference the
node graph must equal."""
